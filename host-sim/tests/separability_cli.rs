//! `railmon separability` as a user runs it, on the AALRT car.

use railmon_core::model::vertical6;
use railmon_core::observer::ObserverConfig;
use railmon_core::presets::AALRT;
use railmon_core::response::{sensor_response, Mount};
use railmon_core::spectral::{BANDS, BAND_BINS, FIRST_BIN, SEGMENT};
use railmon_core::suspension;
use serde_json::Value;
use std::f64::consts::PI;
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

/// Per km, the vertical channel's expected evidence for hypothesis `h` over
/// healthy at `kmh`, by a second route: the whole car's rail-driven
/// spectrum (core `sensor_response`, all four wheelsets coherent, times the
/// prior's rail spectrum in time, plus the ADXL355's noise) smoothed by the
/// Hann window's `|W(ν)|²` summed directly, at each bin; the level free in
/// each band (`B ln mean r − Σ ln r`, `r` the ratio of the two spectra).
/// The command builds its spectra from each wheelset's half-bin table and
/// takes the two bogies' cross term as the window's autocorrelation.
fn vertical_evidence_by_convolution(h: usize, kmh: f64) -> f64 {
    let (rate, v) = (250.0, kmh / 3.6);
    let bin_hz = rate / SEGMENT as f64;
    let prior = ObserverConfig::DEFAULT;
    let noise = prior.noise_density * prior.noise_density;
    let mount = Mount {
        x_m: 0.95,
        h_m: 0.0,
    };
    // |W(δ)|² at offsets of `step` bins to ±4.5 bins.
    let (step, reach) = (0.02, 225i32);
    let kernel: Vec<f64> = (-reach..=reach)
        .map(|j| {
            let nu = f64::from(j) * step;
            let (mut re, mut im) = (0.0, 0.0);
            for n in 0..SEGMENT {
                let w = (PI * n as f64 / SEGMENT as f64).sin().powi(2);
                let phase = -2.0 * PI * nu * n as f64 / SEGMENT as f64;
                re += w * phase.cos();
                im += w * phase.sin();
            }
            re * re + im * im
        })
        .collect();
    let total: f64 = kernel.iter().sum();
    let healthy = vertical6(&AALRT.params).unwrap();
    let spectrum = |h: usize| -> Vec<f64> {
        let m = suspension::hypothesis_model(&healthy, h);
        (FIRST_BIN..FIRST_BIN + BANDS * BAND_BINS)
            .map(|b| {
                let smoothed: f64 = kernel
                    .iter()
                    .enumerate()
                    .map(|(j, k)| {
                        let f = (b as f64 + (j as f64 - f64::from(reach)) * step) * bin_hz;
                        let omega = 2.0 * PI * f;
                        let [z, _] = sensor_response::<6, 4, 12>(&m, mount, omega, v).unwrap();
                        let o2 = (omega / v).powi(2);
                        let rail = prior.track_level
                            / ((o2 + prior.omega_r.powi(2)) * (o2 + prior.omega_c.powi(2)))
                            * prior.omega_s.powi(2)
                            / (o2 + prior.omega_s.powi(2))
                            * 2.0
                            * PI
                            / v;
                        k * z.abs().powi(2) * rail
                    })
                    .sum();
                smoothed / total + noise
            })
            .collect()
    };
    let (faulted, healthy) = (spectrum(h), spectrum(0));
    let per_km = 1000.0 / (SEGMENT as f64 / rate * v);
    let per_segment: f64 = faulted
        .chunks(BAND_BINS)
        .zip(healthy.chunks(BAND_BINS))
        .map(|(f, h)| {
            let r: Vec<f64> = f.iter().zip(h).map(|(f, h)| f / h).collect();
            let mean = r.iter().sum::<f64>() / r.len() as f64;
            r.len() as f64 * mean.ln() - r.iter().map(|r| r.ln()).sum::<f64>()
        })
        .sum();
    per_segment * per_km
}

/// Measured: 814.5 / 811.7, 82.20 / 81.98, 39.89 / 39.77 nats/km (within
/// 0.35 %).
#[test]
fn the_vertical_evidence_agrees_with_a_direct_convolution() {
    let rows = rows(&[
        "separability",
        "--speeds",
        "40",
        "--tolerance",
        "0",
        "--json",
    ]);
    // Broken damper 1, spring 2 and the secondary damper (hypotheses in
    // `suspension::ELEMENTS` order, broken second).
    for (h, element) in [
        (4, "primary.damper.1"),
        (6, "primary.spring.2"),
        (12, "secondary.damper.1"),
    ] {
        let command = num(row(&rows, element, 0.05), "vertical_only_nats_per_km");
        let direct = vertical_evidence_by_convolution(h, 40.0);
        eprintln!("{element}: command {command:.2} nats/km, direct {direct:.2}");
        assert!(
            (command - direct).abs() < 0.01 * direct,
            "{element}: {command} nats/km against {direct}"
        );
    }
}
