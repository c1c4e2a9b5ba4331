//! Synthetic profiles: exact shapes, and random profiles that follow their
//! spectra (one-sided PSD in m²/(rad/m) over rad/m).

use railmon_sim::track::welch::{band_rms, profile_psd};
use railmon_sim::track::{generate, SyntheticSpec, TrackProfile, TrackSpectrum};
use std::f64::consts::{PI, TAU};

fn make(spec: &str) -> TrackProfile {
    generate(&SyntheticSpec::parse(spec).unwrap())
}

/// Spectral tolerance (±15 %; measured worst 9 %): the Welch estimate's mean over each octave band of
/// wavelengths (3–6, 6–12, 12–24, 24–48 m) is within this of the target's.
const OCTAVE_TOLERANCE: f64 = 0.15;
/// Band r.m.s. (3–25 m) tolerance against sqrt(∫ S dΩ): ±5 % (measured worst 1.7 %).
const RMS_TOLERANCE: f64 = 0.05;

const RANDOM_SPECS: [&str; 4] = ["fra:1", "fra:4", "fra:6", "german:low"];

fn spec_of(text: &str) -> TrackSpectrum {
    match SyntheticSpec::parse(text).unwrap().kind {
        railmon_sim::track::SyntheticKind::Random { spectrum, .. } => spectrum,
        _ => unreachable!(),
    }
}

#[test]
fn track_random_profiles_follow_their_spectrum_in_octave_bands() {
    let mut worst: f64 = 0.0;
    for base in RANDOM_SPECS.iter().chain(&["german:high"]) {
        for seed in [1u64, 2, 3] {
            let text = format!("{base},length=20000,min_wavelength=1,spacing=0.25,seed={seed}");
            let p = make(&text);
            let s = spec_of(base);
            let psd = profile_psd(&p.vertical_m, 0.25, 1024).unwrap(); // 256 m segments
            let mut lambda = 3.0;
            while lambda < 48.0 + 1e-9 {
                let (hi, lo) = (TAU / lambda, TAU / (2.0 * lambda));
                let target: Vec<f64> = psd
                    .omega
                    .iter()
                    .filter(|o| **o >= lo && **o < hi)
                    .map(|o| s.psd(*o))
                    .collect();
                let target = target.iter().sum::<f64>() / target.len() as f64;
                let got = psd.band_mean(lo, hi).unwrap();
                let ratio = got / target;
                worst = worst.max((ratio - 1.0).abs());
                assert!(
                    (ratio - 1.0).abs() <= OCTAVE_TOLERANCE,
                    "{text}: {lambda}-{} m octave: estimate/target = {ratio:.3}",
                    2.0 * lambda
                );
                lambda *= 2.0;
            }
        }
    }
    eprintln!("worst octave-band deviation: {:.1} %", worst * 100.0);
}

#[test]
fn track_random_profiles_band_rms_matches_the_spectrum() {
    let mut worst: f64 = 0.0;
    for base in RANDOM_SPECS {
        for seed in [1u64, 5, 9] {
            let text = format!("{base},length=20000,min_wavelength=1,spacing=0.25,seed={seed}");
            let p = make(&text);
            let s = spec_of(base);
            let (lo, hi) = (TAU / 25.0, TAU / 3.0);
            let want = s.variance(lo, hi).sqrt();
            let got = band_rms(&p.vertical_m, 0.25, lo, hi);
            let err = got / want - 1.0;
            worst = worst.max(err.abs());
            assert!(
                err.abs() <= RMS_TOLERANCE,
                "{text}: 3-25 m r.m.s. {got:.4e} m, target {want:.4e} m ({:+.1} %)",
                err * 100.0
            );
        }
    }
    eprintln!("worst 3-25 m r.m.s. error: {:.2} %", worst * 100.0);
}

#[test]
fn track_random_profiles_are_seeded_reproducible_and_zero_mean() {
    let a = make("fra:5,length=2000,seed=42");
    let b = make("fra:5,length=2000,seed=42");
    let c = make("fra:5,length=2000,seed=43");
    assert_eq!(a, b);
    assert_ne!(a.vertical_m, c.vertical_m);
    assert_eq!(a.distance_m, c.distance_m);
    let diff = a
        .vertical_m
        .iter()
        .zip(&c.vertical_m)
        .filter(|(x, y)| x != y)
        .count();
    assert!(diff > a.vertical_m.len() * 9 / 10);
    for p in [&a, &c, &make("german:high,length=500")] {
        let mean = p.vertical_m.iter().sum::<f64>() / p.vertical_m.len() as f64;
        assert!(mean.abs() < 1e-15, "{mean}");
        assert!(p.validate().is_ok());
    }
    assert_eq!(a.meta("seed"), Some("42"));
    assert_eq!(
        a.meta("synthetic"),
        Some(
            "fra:class=5,min_wavelength=0.05,max_wavelength=120,length=2000,spacing=0.0125,seed=42"
        )
    );
    assert!(a.meta("spectrum").unwrap().contains("one-sided"));
    // Default seed, length and spacing.
    let d = make("german:low");
    assert_eq!(d.meta("seed"), Some("1"));
    assert_eq!(d.distance_m.len(), 80001);
    assert_eq!(d.length_m(), 1000.0);
}

#[test]
fn track_sine_amplitude_and_wavelength_are_exact() {
    let p = make("sine:wavelength=12,amplitude=0.003,phase=0,length=120,spacing=0.25");
    assert_eq!(p.distance_m.len(), 481);
    for (x, z) in p.distance_m.iter().zip(&p.vertical_m) {
        assert!((z - 0.003 * (TAU * x / 12.0).sin()).abs() < 1e-15);
    }
    // Peaks of exactly the amplitude at x = 3 + 12 n; period 12 m = 48 samples.
    assert_eq!(p.vertical_m[12], 0.003);
    let max = p.vertical_m.iter().copied().fold(f64::MIN, f64::max);
    let min = p.vertical_m.iter().copied().fold(f64::MAX, f64::min);
    assert_eq!((max, min), (0.003, -0.003));
    for i in 0..p.vertical_m.len() - 48 {
        assert!((p.vertical_m[i + 48] - p.vertical_m[i]).abs() < 1e-15);
    }
    // The thesis's code's defaults: lbd = 0.6 m, ha = 0.001 m, beta = 0.001 rad.
    let t = SyntheticSpec::parse("sine").unwrap();
    assert_eq!(
        t.to_string(),
        "sine:wavelength=0.6,amplitude=0.001,phase=0.001,length=1000,spacing=0.0375"
    );
    let p = generate(&t);
    assert!((p.height_at(0.0) - 0.001 * (-0.001f64).sin()).abs() < 1e-18);
}

#[test]
fn track_joints_period_and_peak_are_exact() {
    let p = make("joints:amplitude=0.002,rail_length=12,length=120,spacing=0.5");
    // 0 at the joints (every 12 m = 24 samples), 0.002 mid-rail.
    for (i, (x, z)) in p.distance_m.iter().zip(&p.vertical_m).enumerate() {
        assert!((z - 0.002 * (PI * x / 12.0).sin().abs()).abs() < 1e-15);
        assert!(*z >= 0.0);
        if i % 24 == 0 {
            assert!(z.abs() < 1e-15, "joint at {x}: {z}");
        }
        if i % 24 == 12 {
            assert!((z - 0.002).abs() < 1e-18, "mid-rail at {x}: {z}");
        }
    }
    let max = p.vertical_m.iter().copied().fold(f64::MIN, f64::max);
    assert_eq!(max, 0.002);
    for i in 0..p.vertical_m.len() - 24 {
        assert!((p.vertical_m[i + 24] - p.vertical_m[i]).abs() < 1e-15);
    }
}

#[test]
fn track_dip_and_hump_depth_are_exact() {
    let p = make("dip:depth=0.005,length=2,at=50,track_length=100,spacing=0.25");
    assert_eq!(p.length_m(), 100.0);
    assert_eq!(p.height_at(50.0), -0.005);
    let min = p.vertical_m.iter().copied().fold(f64::MAX, f64::min);
    assert_eq!(min, -0.005);
    assert_eq!(p.height_at(49.0), 0.0);
    assert_eq!(p.height_at(51.0), 0.0);
    assert!((p.height_at(49.5) + 0.0025).abs() < 1e-15);
    // Zero, exactly, away from the dip.
    let nonzero: Vec<f64> = p
        .distance_m
        .iter()
        .zip(&p.vertical_m)
        .filter(|(_, z)| **z != 0.0)
        .map(|(x, _)| *x)
        .collect();
    assert!(
        nonzero.iter().all(|x| (49.0..=51.0).contains(x)),
        "{nonzero:?}"
    );
    let h = make("hump:height=0.004,length=3,track_length=30");
    assert_eq!(h.height_at(15.0), 0.004); // at defaults to the middle
    assert!(h.vertical_m.iter().all(|z| *z >= 0.0));
}

#[test]
fn track_spec_errors_are_one_clear_line() {
    for (text, says) in [
        ("wavy:amplitude=0.001", "unknown kind 'wavy'"),
        ("fra:7", "class 7: FRA classes are 1 to 6"),
        ("fra:0", "FRA classes are 1 to 6"),
        ("fra", "missing the class"),
        ("german:medium", "level 'medium'"),
        (
            "sine:amplitude=0.2",
            "amplitude=0.2: must be from 0 to 0.1 m",
        ),
        ("sine:amplitude=-0.001", "amplitude=-0.001"),
        (
            "sine:wavelength=0",
            "wavelength=0: 0 m is outside the accepted 0.01 to 1000 m",
        ),
        (
            "sine:wavelength=0.1,spacing=0.25",
            "shorter than twice spacing",
        ),
        (
            "sine:length=-5",
            "length=-5: -5 m is outside the accepted 0.01 to 1e6 m",
        ),
        (
            "sine:spacing=0",
            "spacing=0: 0 m is outside the accepted 0.001 to 100 m",
        ),
        ("sine:wavelength=abc", "wavelength=abc: not a finite number"),
        ("sine:wavelength=inf", "not a finite number"),
        ("sine:color=red", "unknown key 'color'"),
        ("sine:12", "'12' is not KEY=VALUE"),
        ("sine:wavelength=", "has no value"),
        ("joints:amplitude=0.002", "missing rail_length="),
        ("joints:amplitude=0.002,rail_length=-12", "rail_length=-12"),
        (
            "dip:depth=0.5,length=2",
            "depth=0.5: must be from 0 to 0.1 m",
        ),
        (
            "dip:depth=0.005,length=2,at=0.5",
            "must lie within the profile",
        ),
        ("dip:depth=0.005", "missing length="),
        (
            "fra:3,min_wavelength=30,max_wavelength=20",
            "must be longer than",
        ),
        ("fra:3,max_wavelength=5000", "at most 1000 m"),
        ("fra:3,seed=-1", "seed=-1: must be a whole number"),
        ("fra:3,length=1e9", "length=1e9: 1e9 m is outside"),
        ("fra:3,length=1e6", "over railmon's"),
        ("fra:3,spacing=2000", "spacing=2000: 2000 m is outside"),
        ("fra:3,spacing=90,length=50", "fewer than two points"),
    ] {
        let e = SyntheticSpec::parse(text).expect_err(text);
        let shown = e.to_string();
        assert!(shown.contains(says), "{text}: {shown}");
        assert!(shown.starts_with("--synthetic: "), "{shown}");
        assert_eq!(shown.lines().count(), 1);
    }
}
