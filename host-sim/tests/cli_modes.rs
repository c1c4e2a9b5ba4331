//! `railmon modes` and `railmon preset` as a user runs them.

use railmon_core::dynamics::modal::natural_frequencies_hz;
use railmon_core::vehicle::model::half12;
use railmon_core::vehicle::presets::AALRT;
use std::path::Path;
use std::process::{Command, Output};

fn railmon(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_railmon"))
        .args(args)
        .output()
        .expect("railmon runs")
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    assert_eq!(
        text.trim().lines().count(),
        1,
        "exactly one JSON object: {text}"
    );
    serde_json::from_str(&text).unwrap()
}

#[test]
fn modes_json_has_one_sorted_entry_per_coordinate() {
    for (model, n, rigid) in [
        ("half12", 12, 2),
        ("vertical10", 10, 0),
        ("two-axle5", 5, 1),
    ] {
        let v = json(&railmon(&[
            "modes", "--preset", "aalrt", "--model", model, "--json",
        ]));
        assert_eq!(v["model"], model);
        assert_eq!(v["vehicle"], "aalrt");
        let modes = v["modes"].as_array().unwrap();
        assert_eq!(modes.len(), n, "{model}");
        let f: Vec<f64> = modes
            .iter()
            .map(|m| m["frequency_hz"].as_f64().unwrap())
            .collect();
        assert!(f.windows(2).all(|w| w[0] <= w[1]), "sorted: {f:?}");
        assert_eq!(
            f.iter().filter(|x| **x == 0.0).count(),
            rigid,
            "{model}: {f:?}"
        );
        for m in modes {
            assert!(m["dominant"].is_string());
            let rigid = m["rigid"].as_bool().unwrap();
            assert_eq!(m["damping_ratio"].is_null(), rigid, "{m}");
        }
        assert_eq!(v["poles"].as_array().unwrap().len(), 2 * n);
    }
}

#[test]
fn modes_json_matches_the_core_computation() {
    let v = json(&railmon(&["modes", "--json"]));
    let want = natural_frequencies_hz(&half12(&AALRT.params).unwrap()).unwrap();
    for (m, w) in v["modes"].as_array().unwrap().iter().zip(want) {
        assert_eq!(m["frequency_hz"].as_f64().unwrap(), w);
    }
    // The carbody bounces first among the elastic modes, near 1.6 Hz.
    let first = &v["modes"][2];
    assert_eq!(first["dominant"], "carbody_z");
    assert!((first["frequency_hz"].as_f64().unwrap() - 1.64).abs() < 0.01);
}

#[test]
fn no_arguments_runs_the_aalrt_job() {
    let out = railmon(&[]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("aalrt") && text.contains("carbody_z"),
        "{text}"
    );
}

#[test]
fn a_preset_written_as_a_file_gives_the_same_modes() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("aalrt.toml");
    let out = railmon(&["preset", "aalrt"]);
    assert!(out.status.success());
    std::fs::write(&file, out.stdout).unwrap();
    let from_file = json(&railmon(&[
        "modes",
        "--vehicle",
        file.to_str().unwrap(),
        "--json",
    ]));
    let from_preset = json(&railmon(&["modes", "--preset", "aalrt", "--json"]));
    assert_eq!(from_file["modes"], from_preset["modes"]);
}

/// Writes `text` to a file, runs `modes` on it, and checks the one-line
/// error: exit status 2, the file named, `expect` in the message, no panic.
fn assert_rejected(text: Option<&str>, expect: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("car.toml");
    if let Some(t) = text {
        std::fs::write(&file, t).unwrap();
    }
    let out = railmon(&["modes", "--vehicle", file.to_str().unwrap()]);
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        err.contains(file.to_str().unwrap()),
        "names the file: {err}"
    );
    for e in expect {
        assert!(err.contains(e), "expected {e:?} in {err}");
    }
    assert!(out.stdout.is_empty());
}

fn aalrt_file() -> String {
    let out = railmon(&["preset", "aalrt"]);
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn bad_vehicle_files_are_rejected_with_one_clear_line() {
    let good = aalrt_file();
    // Missing key the model needs.
    let missing = good.replace("half_bogie_spacing_m = 5.9\n", "");
    assert_rejected(
        Some(&missing),
        &["geometry.half_bogie_spacing_m", "missing"],
    );
    // Unknown key (a typo), with its line.
    let typo = good.replace("mass_kg = 17500.0", "mass_kgg = 17500.0");
    assert_rejected(
        Some(&typo),
        &["car.toml:5:", "carbody.mass_kgg", "unknown key"],
    );
    // Wrong type.
    let wrong = good.replace("radius_m = 0.33", "radius_m = \"0.33\"");
    assert_rejected(Some(&wrong), &["wheelset.radius_m", "expected a number"]);
    // Negative mass.
    let negative = good.replace("mass_kg = 4200.0", "mass_kg = -4200.0");
    assert_rejected(
        Some(&negative),
        &[
            "bogie.mass_kg",
            "is outside the accepted 100 to 20000 kg",
            "-4200",
        ],
    );
    // Geometry that does not fit: wheelbase longer than the bogie spacing.
    let long = good
        .replace("half_wheelbase_m = 0.95", "half_wheelbase_m = 1.9")
        .replace("half_bogie_spacing_m = 5.9", "half_bogie_spacing_m = 1.5");
    assert_rejected(
        Some(&long),
        &["bogie.half_wheelbase_m", "half bogie spacing"],
    );
    // Unparsable TOML.
    assert_rejected(
        Some("[carbody\nmass_kg = 1\n"),
        &["car.toml:1:", "not valid TOML"],
    );
    // Missing file.
    assert_rejected(None, &["cannot read"]);
}

#[test]
fn keys_a_model_does_not_use_may_be_left_out() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("v.toml");
    // vertical10 needs no longitudinal elements, wheel radius or two_axle keys.
    let text = aalrt_file();
    let kept: String = text
        .lines()
        .filter(|l| {
            !l.starts_with("longitudinal_") && !l.starts_with("radius_m") && !l.starts_with("spin_")
        })
        .filter(|l| !l.contains("two_axle") && !l.starts_with("half_wheelbase_m = 5.9"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&file, &kept).unwrap();
    let out = railmon(&[
        "modes",
        "--vehicle",
        file.to_str().unwrap(),
        "--model",
        "vertical10",
        "--json",
    ]);
    json(&out);
    let out = railmon(&[
        "modes",
        "--vehicle",
        file.to_str().unwrap(),
        "--model",
        "half12",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(Path::new(&file).exists());
}

#[test]
fn bad_options_exit_with_status_2() {
    let out = railmon(&["modes", "--model", "full3d"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown model"));
    let out = railmon(&["modes", "--preset", "tgv"]);
    assert_eq!(out.status.code(), Some(2));
}
