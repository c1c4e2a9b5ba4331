//! `railmon separability` as a user runs it, on the AALRT car.

use serde_json::Value;
use std::process::{Command, Output};

fn railmon(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_railmon"))
        .args(args)
        .output()
        .expect("railmon runs")
}

fn rows(args: &[&str]) -> Vec<Value> {
    let out = railmon(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn row<'a>(rows: &'a [Value], element: &str, fraction: f64) -> &'a Value {
    rows.iter()
        .find(|r| {
            r["element"] == element && (r["fraction"].as_f64().unwrap() - fraction).abs() < 1e-6
        })
        .unwrap_or_else(|| panic!("{element} at {fraction}"))
}

fn num(r: &Value, key: &str) -> f64 {
    r[key].as_f64().unwrap_or_else(|| panic!("{key} in {r}"))
}

/// 40 km/h, the design's parameters exactly (no tolerance box), JSON.
const AT_40_EXACT: [&str; 6] = [
    "separability",
    "--speeds",
    "40",
    "--tolerance",
    "0",
    "--json",
];

const PRIMARY: [&str; 4] = [
    "primary.spring.1",
    "primary.damper.1",
    "primary.spring.2",
    "primary.damper.2",
];

#[test]
fn the_bogie_board_tells_the_primary_elements_but_not_the_secondary_spring() {
    let rows = rows(&["separability", "--speeds", "40", "--json"]);
    assert_eq!(rows.len(), 12, "six elements at two fractions");
    for r in &rows {
        // A fault gives itself evidence, and a broken element more than a
        // half one.
        assert!(num(r, "detection_nats_per_km") > 0.0, "{r}");
        assert!(num(r, "known_rail_nats_per_km") > 0.0, "{r}");
    }
    for element in PRIMARY
        .iter()
        .chain(&["secondary.spring.1", "secondary.damper.1"])
    {
        let (half, broken) = (row(&rows, element, 0.5), row(&rows, element, 0.05));
        assert!(
            num(broken, "detection_nats_per_km") > num(half, "detection_nats_per_km"),
            "{element}"
        );
    }
    // Issue 5's figure in expectation: each broken primary element within
    // 500 m at 40 km/h, and no healthy car within ±10 % looks like it.
    for element in PRIMARY {
        let r = row(&rows, element, 0.05);
        assert!(r["separable"].as_bool().unwrap(), "{r}");
        assert!(num(r, "detected_at_m") < 500.0, "{r}");
        assert!(num(r, "healthy_worst_nats_per_km") < 0.0, "{r}");
    }
    // The secondary spring acts at the bogie's centre, where at the bogie
    // modes its force is small beside the primary's: some healthy car
    // within ±10 % gives its broken hypothesis as much as the fault itself
    // does, and even the true models with the rail known gather little.
    let spring = row(&rows, "secondary.spring.1", 0.05);
    assert!(!spring["separable"].as_bool().unwrap(), "{spring}");
    assert!(
        num(spring, "healthy_worst_nats_per_km") > 0.5 * num(spring, "detection_nats_per_km"),
        "{spring}"
    );
    assert!(num(spring, "known_rail_nats_per_km") < 100.0, "{spring}");
}

#[test]
fn a_healthy_car_that_is_the_design_gives_no_fault_evidence() {
    // Tolerance 0: the healthy car is the design; the comparison's own
    // hypothesis fits its expected periodogram best.
    let rows = rows(&[
        "separability",
        "--speeds",
        "70",
        "--tolerance",
        "0",
        "--json",
    ]);
    for r in &rows {
        assert!(num(r, "healthy_worst_nats_per_km") < 0.0, "{r}");
    }
}

#[test]
fn bad_options_are_named() {
    for (args, option) in [
        (&["separability", "--speeds", "40,fast"][..], "--speeds"),
        (&["separability", "--tolerance", "60"][..], "--tolerance"),
    ] {
        let out = railmon(args);
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(option), "{err}");
    }
}

/// The what-if: a carbody-floor accelerometer above bogie 1 as the second
/// channel (scored to 9.8 Hz, the rigid carbody's range). The secondary
/// elements then tell: a broken secondary spring within 500 m at 40 km/h
/// (measured 309 m, 376 nats/km against the tilt's 22).
///
/// And a second route to the vertical channel's evidence: the what-if
/// builds its spectra from the whole car's response (all four wheelsets
/// coherent) smoothed by the Hann window's `|W(ν)|²` summed directly; the
/// monitor's design from each wheelset's half-bin table, the bogies' cross
/// term as the window's autocorrelation. Measured within 0.5 % (e.g. broken
/// damper 1 814.5 / 811.5, secondary damper 39.89 / 39.77 nats/km; a numpy
/// version of the direct route agreed to 1 %).
#[test]
fn a_carbody_sensor_would_tell_the_secondary_spring() {
    let args = AT_40_EXACT;
    let tilt = rows(&args);
    let carbody = rows(&[&args[..], &["--second", "carbody"]].concat());
    let (t, c) = (
        row(&tilt, "secondary.spring.1", 0.05),
        row(&carbody, "secondary.spring.1", 0.05),
    );
    assert!(num(c, "detected_at_m") < 500.0, "{c}");
    assert!(
        num(c, "detection_nats_per_km") > 10.0 * num(t, "detection_nats_per_km"),
        "{c} against {t}"
    );
    for (t, c) in tilt.iter().zip(&carbody) {
        assert_eq!(t["element"], c["element"]);
        let (vt, vc) = (
            num(t, "vertical_only_nats_per_km"),
            num(c, "vertical_only_nats_per_km"),
        );
        assert!((vt - vc).abs() < 0.01 * vt, "{t} against {c}");
    }
}

/// A rail without waves under 1 m excites nothing above `v / 1 m`: at
/// 20 km/h (5.6 Hz) a broken primary damper gives under a tenth of what
/// it gives on the prior's rail and is never found, while at 40 km/h the
/// broken primary elements stay separable (the tilt's comb lies below
/// 11 Hz).
#[test]
fn a_rail_without_short_waves_hides_the_dampers_at_20_km_h() {
    let base = ["separability", "--speeds", "20,40", "--json"];
    let prior = rows(&base);
    let cut = rows(&[&base[..], &["--min-wavelength", "1"]].concat());
    let at = |rows: &[Value], kmh: f64, element: &str| {
        rows.iter()
            .find(|r| {
                r["element"] == element
                    && num(r, "speed_kmh") == kmh
                    && (num(r, "fraction") - 0.05).abs() < 1e-6
            })
            .unwrap_or_else(|| panic!("{element} at {kmh}"))
            .clone()
    };
    for damper in ["primary.damper.1", "primary.damper.2"] {
        let (p, c) = (at(&prior, 20.0, damper), at(&cut, 20.0, damper));
        assert!(
            num(&c, "detection_nats_per_km") < 0.1 * num(&p, "detection_nats_per_km"),
            "{c} against {p}"
        );
        assert!(c["detected_at_m"].is_null(), "{c}");
    }
    for element in PRIMARY {
        let c = at(&cut, 40.0, element);
        assert_eq!(c["separable"], true, "{c}");
        assert!(num(&c, "detected_at_m") < 500.0, "{c}");
    }
    let bad = railmon(&["separability", "--min-wavelength", "0"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--min-wavelength"));
}

/// A second head on bogie 1's frame above wheelset 2 gives the frame's
/// bounce and pitch directly: every primary element several times the
/// tilt's evidence, while the secondary spring stays out of reach (only a
/// carbody head sees it). Its vertical channel is the board's own.
#[test]
fn a_rear_bogie_head_speeds_the_primary_elements_not_the_secondary_spring() {
    let args = AT_40_EXACT;
    let tilt = rows(&args);
    let rear = rows(&[&args[..], &["--second", "bogie-rear"]].concat());
    for element in PRIMARY {
        let (t, r) = (row(&tilt, element, 0.05), row(&rear, element, 0.05));
        assert!(
            num(r, "detection_nats_per_km") > 2.0 * num(t, "detection_nats_per_km"),
            "{r} against {t}"
        );
        let (vt, vr) = (
            num(t, "vertical_only_nats_per_km"),
            num(r, "vertical_only_nats_per_km"),
        );
        assert!((vt - vr).abs() < 0.01 * vt.abs(), "{t} against {r}");
    }
    let s = row(&rear, "secondary.spring.1", 0.05);
    assert!(s["detected_at_m"].is_null(), "{s}");
}
