//! `railmon simulate` as a user runs it.

use std::path::Path;
use std::process::{Command, Output};

fn railmon(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_railmon"))
        .args(args)
        .output()
        .expect("railmon runs")
}

fn summary(args: &[&str]) -> serde_json::Value {
    let mut all = vec!["simulate", "--json"];
    all.extend_from_slice(args);
    let out = railmon(&all);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn floor_rms(s: &serde_json::Value, at: &str) -> f64 {
    s["floor_acceleration"][at]["acceleration_m_s2"]["rms"]
        .as_f64()
        .unwrap()
}

fn read_matrix(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

#[test]
fn writes_series_summary_and_plots_with_units() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = railmon(&[
        "simulate",
        "--synthetic",
        "sine:wavelength=12,amplitude=0.003,track_length=200",
        "--speed",
        "40",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "timeseries.csv",
        "summary.json",
        "response.png",
        "spectrum.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header = csv.lines().find(|l| !l.starts_with('#')).unwrap();
    for col in [
        "time_s",
        "distance_m",
        "carbody_z_m",
        "carbody_pitch_rad",
        "carbody_z_acc_m_s2",
        "rail1_m",
        "rail1_rate_m_s",
        "floor_front_acc_m_s2",
    ] {
        assert!(
            header.split(',').any(|h| h == col),
            "{col} missing from {header}"
        );
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["coordinates"].as_object().unwrap().len(), 12);
    // 3 mm at 12 m and 40 km/h: 0.93 Hz, below carbody bounce, so the body
    // follows the rail roughly: displacement of the order of the input.
    let peak = s["coordinates"]["carbody_z"]["displacement"]["peak"]
        .as_f64()
        .unwrap();
    assert!((1e-3..1e-2).contains(&peak), "carbody peak {peak} m");
}

#[test]
fn removing_the_dampers_raises_the_response() {
    // The thesis's with/without damping comparison, at carbody-bounce
    // resonance: a 6.8 m sine at 40 km/h excites 1.63 Hz.
    let sine = "sine:wavelength=6.8,amplitude=0.002,track_length=300";
    let healthy = summary(&["--speed", "40", "--synthetic", sine]);
    let undamped = summary(&[
        "--speed",
        "40",
        "--synthetic",
        sine,
        "--fault",
        "secondary.damper.1=0",
        "--fault",
        "secondary.damper.2=0",
        "--fault",
        "primary.damper.1=0",
        "--fault",
        "primary.damper.2=0",
        "--fault",
        "primary.damper.3=0",
        "--fault",
        "primary.damper.4=0",
    ]);
    assert_eq!(undamped["faults"].as_array().unwrap().len(), 6);
    let disp = |s: &serde_json::Value| {
        s["coordinates"]["carbody_z"]["displacement"]["rms"]
            .as_f64()
            .unwrap()
    };
    assert!(
        disp(&undamped) > 2.0 * disp(&healthy),
        "{} vs {}",
        disp(&undamped),
        disp(&healthy)
    );
    // A weak secondary spring lowers the floor acceleration (softer ride).
    let soft = summary(&[
        "--speed",
        "40",
        "--fault",
        "secondary.spring.1=0.5",
        "--fault",
        "secondary.spring.2=0.5",
    ]);
    let healthy = summary(&["--speed", "40"]);
    assert!(floor_rms(&soft, "centre") < floor_rms(&healthy, "centre"));
}

#[test]
fn exported_model_reruns_to_the_same_states() {
    let dir = tempfile::tempdir().unwrap();
    let (out, model) = (dir.path().join("run"), dir.path().join("model"));
    let o = railmon(&[
        "simulate",
        "--synthetic",
        "fra:5,track_length=60,seed=3",
        "--speed",
        "50",
        "--model",
        "two-axle5",
        "--out",
        out.to_str().unwrap(),
        "--export-model",
        model.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ad = read_matrix(&model.join("Ad.csv"));
    let bd = read_matrix(&model.join("Bd.csv"));
    assert_eq!((ad.len(), ad[0].len(), bd[0].len()), (10, 10, 4));
    let inputs = std::fs::read_to_string(model.join("inputs.csv")).unwrap();
    let u: Vec<Vec<f64>> = inputs
        .lines()
        .skip(1)
        .map(|l| l.split(',').skip(1).map(|v| v.parse().unwrap()).collect())
        .collect();
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let z = header.iter().position(|h| *h == "carbody_z_m").unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), u.len());
    // From the state it starts in: at rest on its rail.
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(model.join("model.json")).unwrap()).unwrap();
    let mut x: Vec<f64> = info["x0"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(x.len(), 10);
    let mut worst = 0.0f64;
    let scale = rows.iter().fold(0.0f64, |m, r| m.max(r[z].abs()));
    for (k, uk) in u.iter().enumerate() {
        worst = worst.max((x[1] - rows[k][z]).abs());
        x = (0..10)
            .map(|i| {
                (0..10).map(|j| ad[i][j] * x[j]).sum::<f64>()
                    + (0..4).map(|j| bd[i][j] * uk[j]).sum::<f64>()
            })
            .collect();
    }
    assert!(
        worst <= 1e-9 * scale.max(1e-6),
        "rerun differs by {worst} (scale {scale})"
    );
}

#[test]
fn hertz_plant_and_speed_profile_run() {
    let dir = tempfile::tempdir().unwrap();
    let profile = dir.path().join("speed.csv");
    std::fs::write(&profile, "distance_m,speed_kmh\n0,60\n100,20\n").unwrap();
    let s = summary(&[
        "--model",
        "vertical10",
        "--hertz",
        "--speed-profile",
        profile.to_str().unwrap(),
    ]);
    assert!(s["plant"].as_str().unwrap().contains("Hertz"));
    assert_eq!(s["contact"].as_array().unwrap().len(), 4);
    assert!((s["speed_kmh"]["min"].as_f64().unwrap() - 20.0).abs() < 1e-9);
    assert!((s["speed_kmh"]["max"].as_f64().unwrap() - 60.0).abs() < 1e-9);
}

/// Checks the one-line error and exit status 2.
fn assert_rejected(args: &[&str], expect: &str) {
    let mut all = vec!["simulate"];
    all.extend_from_slice(args);
    let out = railmon(&all);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        err.contains(expect),
        "{args:?}: expected {expect:?} in {err}"
    );
}

#[test]
fn bad_options_are_one_clear_line() {
    assert_rejected(
        &["--speed", "0"],
        "speed 0 km/h is outside the accepted 1 to 150 km/h",
    );
    assert_rejected(&["--speed", "250"], "speed 250 km/h is outside");
    assert_rejected(&["--speed", "40", "--dt", "0.05"], "fastest mode");
    assert_rejected(
        &["--speed", "40", "--dt=-1"],
        "-1 s is not a step railmon takes",
    );
    assert_rejected(&["--speed", "40", "--bogus"], "unexpected argument");
    assert_rejected(
        &["--speed", "40", "--distance=-5"],
        "--distance: -5 m is outside",
    );
    assert_rejected(&["--speed", "40", "--fault", "primary.damper.9=0"], "index");
    assert_rejected(
        &["--speed", "40", "--fault", "primary.damper.1=20"],
        "outside [0, 10]",
    );
    assert_rejected(
        &[
            "--speed",
            "40",
            "--fault",
            "primary_longitudinal.spring.1=0",
            "--model",
            "vertical10",
        ],
        "no element",
    );
    assert_rejected(&["--speed", "40", "--hertz"], "vertical10");
    assert_rejected(
        &["--speed", "40", "--track", "/nonexistent/track.csv"],
        "/nonexistent/track.csv",
    );
    assert_rejected(&["--speed", "40", "--synthetic", "fra:9"], "--synthetic");
}

#[test]
fn sweep_writes_a_table_and_a_plot_and_rejects_bad_ranges() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sw");
    let o = railmon(&[
        "sweep",
        "--speeds",
        "20,50,70",
        "--fault-scale",
        "secondary.damper.1=0:1:2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("speed"))
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 6);
    // Faster is rougher, at each damper scale.
    for scale in [0.0, 1.0] {
        let rms: Vec<f64> = rows
            .iter()
            .filter(|r| r[1] == scale)
            .map(|r| r[3])
            .collect();
        assert!(
            rms.windows(2).all(|w| w[0] < w[1]),
            "scale {scale}: {rms:?}"
        );
    }
    assert!(out.join("sweep.png").exists());
    let bad = railmon(&[
        "sweep",
        "--speeds",
        "70:20:5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(bad.status.code(), Some(2));
    let bad = railmon(&[
        "sweep",
        "--param",
        "carbody.mass=1:2:3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn mode_shapes_are_drawn() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("modes.png");
    let o = railmon(&[
        "modes",
        "--model",
        "vertical10",
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
}
