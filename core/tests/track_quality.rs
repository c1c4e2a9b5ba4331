//! Track-quality analysis: D1 band-pass, time→distance resampling, sections
//! and alerts, robustness.

use railmon_core::track::{
    DistanceSample, SectionStats, TrackConfig, TrackEvent, TrackQuality, MAX_SAMPLES_PER_PUSH,
};
use std::f64::consts::PI;
use std::vec::Vec;

fn db(x: f64) -> f64 {
    20.0 * x.log10()
}

/// Analog 4th-order Butterworth band-pass (2nd-order HP at 25 m, 2nd-order LP
/// at 3 m) magnitude at `wavelength` (m).
fn analog(wavelength: f64) -> f64 {
    let xh = 25.0 / wavelength; // k / k_hp
    let xl = 3.0 / wavelength; // k / k_lp
    (xh * xh / (1.0 + xh.powi(4)).sqrt()) / (1.0 + xl.powi(4)).sqrt()
}

/// The same analog prototype seen through the pre-warped bilinear transform
/// (frequency axis `tan(pi k ds)`): what the digital filter must match.
fn warped(wavelength: f64, ds: f64) -> f64 {
    let w = |l: f64| (PI * ds / l).tan();
    let xh = w(wavelength) / w(25.0);
    let xl = w(wavelength) / w(3.0);
    (xh * xh / (1.0 + xh.powi(4)).sqrt()) / (1.0 + xl.powi(4)).sqrt()
}

fn tq() -> TrackQuality {
    TrackQuality::new(&TrackConfig::default()).unwrap()
}

/// Drives `t` at constant speed `v`, sample rate `fs`, over `dist` metres with
/// a spatial signal `f(s)`; collects distance samples and events.
fn run_const(
    t: &mut TrackQuality,
    v: f64,
    fs: f64,
    dist: f64,
    f: impl Fn(f64) -> f64,
) -> (Vec<DistanceSample>, Vec<TrackEvent>) {
    let mut samples = Vec::new();
    let mut events = Vec::new();
    let n = (dist / v * fs) as usize;
    for i in 0..=n {
        let time = i as f64 / fs;
        t.push_with(time, v as f32, f(v * time) as f32, |d| samples.push(*d));
        while let Some(e) = t.pop_event() {
            events.push(e);
        }
    }
    (samples, events)
}

/// The causal D1's sections of length `len`.
fn sections(events: &[TrackEvent], len: f64) -> Vec<SectionStats> {
    events
        .iter()
        .filter_map(|e| match e {
            TrackEvent::Section(s) if s.length_m == len && !s.zero_phase => Some(*s),
            _ => None,
        })
        .collect()
}

/// Upward zero crossings of the raw distance signal, by interpolation.
fn up_crossings(s: &[DistanceSample]) -> Vec<f64> {
    s.windows(2)
        .filter(|w| w[0].raw_m < 0.0 && w[1].raw_m >= 0.0)
        .map(|w| {
            let (a, b) = (w[0].raw_m as f64, w[1].raw_m as f64);
            w[0].grid_m + (w[1].grid_m - w[0].grid_m) * (-a / (b - a))
        })
        .collect()
}

#[test]
fn band_pass_magnitude_matches_analog_butterworth() {
    let t = tq();
    for &(l, tol_db) in &[
        (2.0, 0.6),
        (3.0, 0.05),
        (10.0, 0.05),
        (25.0, 0.05),
        (40.0, 0.05),
    ] {
        let h = t.response(l);
        let err_analog = db(h) - db(analog(l));
        let err_warped = db(h) - db(warped(l, 0.25));
        println!(
            "lambda {l:5.1} m: |H| = {h:.5} ({:+.3} dB), analog {:.5}, vs analog {err_analog:+.4} dB, vs warped {err_warped:+.2e} dB",
            db(h),
            analog(l)
        );
        assert!(err_analog.abs() < tol_db, "{l} m: {err_analog} dB");
        // Against the pre-warped prototype: only f32 coefficient rounding.
        assert!(err_warped.abs() < 1e-4, "{l} m: {err_warped} dB");
    }
    // -3 dB points at the band edges (the other section adds < 0.002 dB).
    for l in [3.0, 25.0] {
        let g = db(t.response(l));
        assert!((g + 3.0103).abs() < 0.01, "{l} m: {g} dB");
    }
    // In-band flat, out-of-band rolling off at 40 dB/decade.
    assert!(db(t.response(8.66)).abs() < 0.15);
    assert!(t.response(250.0) < 0.011);
}

#[test]
fn group_delay_is_documented_value() {
    let t = tq();
    let d = t.delay_m();
    println!(
        "group delay: centre {d:.3} m, 3 m {:.3} m, 25 m {:.3} m",
        t.group_delay_m(3.0),
        t.group_delay_m(25.0)
    );
    assert!((d - 1.48).abs() < 0.01, "{d}");
    // Measured: the energy centroid of a narrow-band wave packet at the band
    // centre (8.66 m, Gaussian envelope sigma 30 m) is delayed by it.
    let mut t = tq();
    let l = 75f64.sqrt();
    let packet = |x: f64| 0.001 * (-((x - 300.0) / 30.0).powi(2)).exp() * (2.0 * PI * x / l).sin();
    let (s, _) = run_const(&mut t, 10.0, 200.0, 600.0, packet);
    let centroid = |f: &dyn Fn(&DistanceSample) -> f32| {
        let w: f64 = s.iter().map(|d| (f(d) as f64).powi(2)).sum();
        s.iter()
            .map(|d| d.grid_m * (f(d) as f64).powi(2))
            .sum::<f64>()
            / w
    };
    let lag = centroid(&|d| d.d1_m) - centroid(&|d| d.raw_m);
    println!("measured envelope lag at 8.66 m: {lag:.3} m");
    assert!((lag - d).abs() < 0.1, "{lag} vs {d}");
    // The attributed positions undo it.
    let at: f64 = {
        let w: f64 = s.iter().map(|d| (d.d1_m as f64).powi(2)).sum();
        s.iter()
            .map(|d| d.at_m * (d.d1_m as f64).powi(2))
            .sum::<f64>()
            / w
    };
    assert!((at - 300.0).abs() < 0.1, "{at}");
}

#[test]
fn in_band_sine_passes_with_expected_std() {
    let a = 0.003;
    let mut t = tq();
    let (_, ev) = run_const(&mut t, 10.0, 200.0, 1000.0, |s| {
        a * (2.0 * PI * s / 10.0).sin()
    });
    let secs = sections(&ev, 100.0);
    assert!(secs.len() >= 8);
    let want = a / 2f64.sqrt();
    for s in &secs[2..] {
        let rel = s.std_m as f64 / want - 1.0;
        println!("10 m: section {} std/(A/sqrt2) - 1 = {rel:+.4}", s.start_m);
        assert!(rel.abs() < 0.02, "{rel}");
        assert_eq!(s.samples, 400);
    }
}

#[test]
fn out_of_band_sines_are_attenuated() {
    let a = 0.003;
    for (l, expect_analog) in [(60.0, analog(60.0)), (1.5, analog(1.5))] {
        let mut t = tq();
        let expect = t.response(l);
        let (_, ev) = run_const(&mut t, 10.0, 400.0, 1300.0, |s| {
            a * (2.0 * PI * s / l).sin()
        });
        // 300 m sections hold whole periods of both wavelengths.
        let secs = sections(&ev, 100.0);
        // Average the last 9 sections' variance (600 m = 10 periods of 60 m).
        let tail = &secs[secs.len() - 9..];
        let var: f64 = tail.iter().map(|s| (s.std_m as f64).powi(2)).sum::<f64>() / 9.0;
        let got = var.sqrt() / (a / 2f64.sqrt());
        println!("{l} m: gain {got:.4}, designed {expect:.4}, analog {expect_analog:.4}");
        assert!((got / expect - 1.0).abs() < 0.03, "{l}: {got} vs {expect}");
        assert!(got < 0.25);
    }
}

#[test]
fn constant_speed_gives_right_spatial_period() {
    for v in [2.0, 10.0, 25.0] {
        let mut t = tq();
        let (s, _) = run_const(&mut t, v, 100.0, 300.0, |x| {
            0.002 * (2.0 * PI * x / 10.0).sin()
        });
        // Grid positions are exact multiples of the step.
        for (i, d) in s.iter().enumerate() {
            assert_eq!(d.grid_m, i as f64 * 0.25);
        }
        let c = up_crossings(&s);
        let period = (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64;
        println!("v = {v}: period {period:.5} m over {} periods", c.len() - 1);
        assert!((period - 10.0).abs() < 1e-3, "{period}");
    }
}

#[test]
fn speed_ramp_preserves_wavelength() {
    // v(t) = 5 + 1.5 t (5 -> 20 m/s in 10 s), s(t) = 5 t + 0.75 t^2.
    let mut t = tq();
    let fs = 100.0;
    let mut out = Vec::new();
    for i in 0..=1000 {
        let time = i as f64 / fs;
        let v = 5.0 + 1.5 * time;
        let s = 5.0 * time + 0.75 * time * time;
        t.push_with(
            time,
            v as f32,
            (0.002 * (2.0 * PI * s / 10.0).sin()) as f32,
            |d| out.push(*d),
        );
    }
    assert!((t.distance_m() - 125.0).abs() < 1e-3, "{}", t.distance_m());
    let c = up_crossings(&out);
    for w in c.windows(2) {
        assert!((w[1] - w[0] - 10.0).abs() < 0.02, "{:?}", w);
    }
    let worst = out
        .iter()
        .map(|d| (d.raw_m as f64 - 0.002 * (2.0 * PI * d.grid_m / 10.0).sin()).abs())
        .fold(0.0, f64::max);
    println!(
        "ramp: {} periods, worst interpolation error {worst:.2e} m",
        c.len() - 1
    );
    assert!(worst < 2e-5);
}

#[test]
fn standstill_produces_nothing_and_resumes() {
    let mut t = tq();
    let mut n = 0;
    // Move 10 m, stop for 60 s with noisy irregularity, move again.
    let mut time = 0.0;
    for _ in 0..100 {
        n += t.push(time, 10.0, 0.001).samples;
        time += 0.01;
    }
    // First stopped sample: the trapezoid still covers the deceleration.
    n += t.push(time, 0.0, 0.001).samples;
    time += 0.01;
    let d0 = t.distance_m();
    let before = n;
    for i in 0..6000 {
        let v = if i % 7 == 0 { -0.0 } else { 0.0 };
        let out = t.push(time, v, ((i % 13) as f32 - 6.0) * 1e-3);
        assert_eq!(out.samples, 0);
        assert_eq!(out.events, 0);
        time += 0.01;
    }
    assert_eq!(t.distance_m(), d0);
    assert_eq!(n, before);
    // A very low speed creeps forward one grid mark at a time.
    for _ in 0..1000 {
        n += t.push(time, 0.01, 0.001).samples;
        time += 0.01;
    }
    assert!(t.last_d1_m().unwrap().is_finite());
    assert_eq!(t.counters().rejected, 0);
    assert!(n > before);
}

/// A tram too slow for the rail estimate, and standing, for 30 s between
/// two stretches at 4 m/s: `advance` keeps the distance to the train's
/// (the trapezoid over its own speeds: 10 m of creeping, 0 standing), and
/// the next stretch starts afresh on the grid there. Fed nothing in the
/// hole, the next value's step would take 4 m/s over all of it (120 m).
#[test]
fn a_stretch_without_values_advances_the_distance() {
    let mut t = tq();
    let mut time = 0.0;
    for _ in 0..=100 {
        t.push(time, 4.0, 0.001);
        time += 0.1;
    }
    let before = t.distance_m();
    assert!((before - 40.0).abs() < 1e-9, "{before}");
    // 10 s creeping at 1 m/s, 20 s standing.
    for k in 0..300 {
        t.advance(time, if k < 100 { 1.0 } else { 0.0 });
        time += 0.1;
    }
    let gaps = t.counters().gap_samples;
    assert!(gaps > 0, "the marks crossed without a value are skipped");
    let mut first = None;
    t.push_with(time, 4.0, 0.001, |d| first = first.or(Some(d.grid_m)));
    for _ in 0..20 {
        time += 0.1;
        t.push_with(time, 4.0, 0.001, |d| first = first.or(Some(d.grid_m)));
    }
    let after = t.distance_m();
    // 40 m; 4 → 1 m/s, 99 steps at 1, 1 → 0 (0.25 + 9.9 + 0.05); 0 → 4
    // m/s (0.2); 20 steps at 4 (8).
    let want = 40.0 + 0.25 + 9.9 + 0.05 + 0.2 + 8.0;
    assert!((after - want).abs() < 1e-9, "{after} m against {want}");
    // The first value after the hole starts the stretch (50.4 m); the
    // next crosses the marks from 50.5 on.
    let first = first.expect("the next stretch emits");
    assert!(
        (first - 50.5).abs() < 1e-9,
        "first mark after the hole at {first} m"
    );
    assert_eq!(t.counters().rejected, 0);
}

#[test]
fn section_boundaries_are_exact_multiples() {
    let mut t = tq();
    let (_, ev) = run_const(&mut t, 12.5, 100.0, 420.0, |s| 0.001 * (s / 7.0).sin());
    for len in [25.0, 100.0] {
        let secs = sections(&ev, len);
        let want = (420.0 - t.delay_m() - 0.25) / len;
        assert_eq!(secs.len(), want.floor() as usize, "{len}");
        for (k, s) in secs.iter().enumerate() {
            assert_eq!(s.start_m, k as f64 * len);
            assert_eq!(s.length_m, len);
            assert_eq!(s.samples, (len / 0.25) as u32, "{len} {k}");
            assert!(s.peak_at_m >= s.start_m && s.peak_at_m < s.start_m + len);
        }
    }
}

/// A D1-band dip of `depth` at 290 m (inside one 25 m section): an 8 m wavelength cosine trough under
/// a 16 m Hann window (a lone cosine bell is partly cut by the band edges: a
/// 6 m bell keeps 60 % of its depth, a 12 m one 41 %).
fn dip(depth: f64) -> impl Fn(f64) -> f64 {
    move |s| {
        let u = s - 290.0;
        if u.abs() < 8.0 {
            -depth * (2.0 * PI * u / 8.0).cos() * 0.5 * (1.0 + (2.0 * PI * u / 16.0).cos())
        } else {
            0.0
        }
    }
}

/// The causal D1's alert (the zero-phase one is in track_ideal_d1.rs).
#[test]
fn alert_on_6mm_dip_not_on_2mm() {
    let mut t = tq();
    let (_, ev) = run_const(&mut t, 15.0, 200.0, 500.0, dip(0.006));
    let alerts: Vec<_> = ev
        .iter()
        .filter_map(|e| match e {
            TrackEvent::Alert(a) if !a.zero_phase => Some(*a),
            _ => None,
        })
        .collect();
    let peak = sections(&ev, 100.0)[2];
    println!("6 mm dip: alerts {alerts:?}, section {peak:?}");
    assert_eq!(alerts.len(), 1);
    assert!(alerts[0].peak_m < -0.004 && alerts[0].limit_m == 0.004);
    assert!((alerts[0].at_m - 290.0).abs() < 2.0, "{}", alerts[0].at_m);
    let s = sections(&ev, 100.0);
    assert!((s[2].peak_at_m - 290.0).abs() < 1.5, "{}", s[2].peak_at_m);

    let mut t = tq();
    let (_, ev) = run_const(&mut t, 15.0, 200.0, 500.0, dip(0.002));
    assert!(!ev.iter().any(|e| matches!(e, TrackEvent::Alert(_))));
    let p = sections(&ev, 100.0)[2].peak_m;
    println!("2 mm dip: section peak {p:.5} m");
    assert!(p > 0.001 && p < 0.004);
}

#[test]
fn non_finite_inputs_are_skipped_and_counted() {
    let mut t = tq();
    let mut time = 0.0;
    let bad = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY];
    let mut n = 0;
    for i in 0..20_000u32 {
        let (tt, v, x) = match i % 10 {
            3 => (time, bad[(i / 10 % 3) as usize], 0.001),
            5 => (time, 10.0, bad[(i / 10 % 3) as usize]),
            7 => (f64::NAN, 10.0, 0.001),
            8 => (time - 1.0, 10.0, 0.001), // time going backwards
            9 => (time, 1e9, 0.001),        // absurd speed
            _ => (time, 10.0, 0.001 * (time as f32).sin()),
        };
        let out = t.push(tt, v, x);
        n += out.samples;
        time += 0.01;
    }
    let c = t.counters();
    assert_eq!(c.rejected, 10_000);
    assert!(n > 0 && t.last_d1_m().unwrap().is_finite());
    // Distance bridges the rejected samples: 200 s at 10 m/s.
    assert!((t.distance_m() - 1999.6).abs() < 0.01, "{}", t.distance_m());
    // Extreme finite values don't panic either.
    for &(tt, v, x) in &[
        (1e300, 149.0, 1.0),
        (f64::MAX, 149.0, f32::MAX),
        (1e300 + 1e290, 0.0, -f32::MAX),
    ] {
        t.push(tt, v, x);
    }
    t.reset();
    assert_eq!(t.distance_m(), 0.0);
    assert!(t.pop_event().is_none());
}

#[test]
fn gaps_and_overflow_are_counted() {
    let mut t = tq();
    t.push(0.0, 10.0, 0.0);
    t.push(0.01, 10.0, 0.0);
    // A 2 s gap: 20 m travelled, marks skipped, nothing invented.
    let out = t.push(2.01, 10.0, 0.0);
    assert_eq!(out.samples, 0);
    assert_eq!(t.counters().gaps, 1);
    assert_eq!(t.counters().gap_samples, 80);
    assert!((t.distance_m() - 20.1).abs() < 1e-9);
    // 0.4 s at 40 m/s = 16 m = 64 marks: capped.
    let out = t.push(2.41, 40.0, 0.0);
    assert_eq!(out.samples as usize, MAX_SAMPLES_PER_PUSH);
    assert!(t.counters().overflow_samples > 0);
    let out = t.push(2.42, 40.0, 0.0);
    assert!(out.samples >= 1);
    assert!(t.last_d1_m().unwrap().is_finite());
}

/// A level jump of 10 mm (a restarted estimator) with the step marked as a
/// break: no mark interpolated across it and the band-pass primed at the
/// new level, so the D1 output stays at 0 (a constant has no D1); the same
/// jump unmarked passes the high-pass as a step and rings (peak 7.3 mm:
/// over half the jump).
#[test]
fn a_marked_break_primes_the_band_pass_at_the_new_level() {
    for marked in [true, false] {
        let mut t = tq();
        let (v, fs) = (10.0f64, 250.0f64);
        let mut d1 = Vec::new();
        for i in 0..=2500u32 {
            let time = f64::from(i) / fs;
            if i == 1250 && marked {
                t.break_stretch();
            }
            let level = if i >= 1250 { 0.01 } else { 0.0 };
            t.push_with(time, v as f32, level, |d| d1.push((d.grid_m, d.d1_m)));
        }
        let after: Vec<f32> = d1.iter().filter(|d| d.0 >= 50.0).map(|d| d.1).collect();
        let peak = after.iter().fold(0.0f32, |m, x| m.max(x.abs()));
        eprintln!(
            "marked {marked}: peak D1 after the jump {peak:e} m, gaps {}",
            t.counters().gaps
        );
        if marked {
            assert!(peak < 1e-6, "{peak}");
            assert_eq!(t.counters().gaps, 1);
            // The one step's 0.04 m holds no mark; the next mark is 50.0.
            assert!(d1.iter().any(|d| (d.0 - 50.0).abs() < 1e-9));
        } else {
            assert!(peak > 0.005, "{peak}");
            assert_eq!(t.counters().gaps, 0);
        }
    }
}

#[test]
fn config_is_validated() {
    use railmon_core::track::TrackConfigError as E;
    let d = TrackConfig::default();
    let bad = |c: TrackConfig| TrackQuality::new(&c).err();
    assert_eq!(
        bad(TrackConfig { step_m: 0.8, ..d }),
        Some(E::StepOutOfRange)
    );
    assert_eq!(
        bad(TrackConfig { step_m: 0.0, ..d }),
        Some(E::StepOutOfRange)
    );
    assert_eq!(
        bad(TrackConfig {
            step_m: f64::NAN,
            ..d
        }),
        Some(E::StepOutOfRange)
    );
    assert!(bad(TrackConfig { step_m: 0.75, ..d }).is_none());
    assert_eq!(
        bad(TrackConfig {
            long_wavelength_m: 2.0,
            ..d
        }),
        Some(E::BandInvalid)
    );
    assert_eq!(
        bad(TrackConfig {
            section_lengths_m: [None; 4],
            ..d
        }),
        Some(E::NoSections)
    );
    assert_eq!(
        bad(TrackConfig {
            section_lengths_m: [Some(0.1), None, None, None],
            ..d
        }),
        Some(E::SectionLengthInvalid)
    );
    assert_eq!(
        bad(TrackConfig {
            alert_limit_m: -1.0,
            ..d
        }),
        Some(E::LimitInvalid)
    );
    assert_eq!(
        bad(TrackConfig {
            max_gap_s: 0.0,
            ..d
        }),
        Some(E::GapInvalid)
    );
    let e: &dyn core::error::Error = &E::NoSections;
    assert!(!e.to_string().is_empty());
}
