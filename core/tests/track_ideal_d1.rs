//! The zero-phase D1 of EN 13848-1 (the ideal 3–25 m band-pass, truncated)
//! against its closed form: the D1 of a sum of sines is the sum of the sines
//! inside the band. Bridges over stops, a long hole, settling flags, the
//! end of a run, alerts.

use railmon_core::track::{
    SectionStats, TrackConfig, TrackEvent, TrackQuality, IDEAL_D1_BRIDGE_M, IDEAL_D1_EDGE_M,
    IDEAL_D1_HOLE_M, MAX_IRREGULARITY_M,
};
use std::f64::consts::PI;
use std::vec::Vec;

/// Sines (wavelength m, amplitude m, phase rad) across and beyond the band,
/// amplitudes rising with the wavelength as a rail's do.
const WAVES: [(f64, f64, f64); 13] = [
    (1.5, 0.0002, 0.3),
    (2.2, 0.0004, 1.1),
    (3.6, 0.0006, 2.0),
    (5.0, 0.0008, 0.7),
    (8.3, 0.0012, 4.0),
    (12.0, 0.0016, 5.1),
    (17.0, 0.0020, 2.9),
    (21.0, 0.0024, 0.1),
    (29.0, 0.0030, 3.3),
    (37.0, 0.0040, 1.7),
    (60.0, 0.0060, 0.9),
    (150.0, 0.0100, 2.4),
    (400.0, 0.0200, 4.4),
];

/// The rail: the sines plus a wander of 0.3 m over 3 km (an estimate's
/// level is not observable and drifts so).
fn rail(s: f64) -> f64 {
    WAVES
        .iter()
        .map(|&(l, a, p)| a * (2.0 * PI * s / l + p).sin())
        .sum::<f64>()
        + 0.3 * (s / 3000.0).powi(2)
}

/// Its D1 by definition: the sines between 3 m and 25 m.
fn d1(s: f64) -> f64 {
    WAVES
        .iter()
        .filter(|w| (3.0..=25.0).contains(&w.0))
        .map(|&(l, a, p)| a * (2.0 * PI * s / l + p).sin())
        .sum()
}

/// The exact peak and standard deviation of `d1` over a section, on the
/// analysis' 0.25 m grid.
fn exact(start: f64, len: f64) -> (f64, f64) {
    let n = (len / 0.25).round() as usize;
    let v: Vec<f64> = (0..n).map(|i| d1(start + i as f64 * 0.25)).collect();
    let peak = v.iter().fold(0.0f64, |p, x| p.max(x.abs()));
    let mean = v.iter().sum::<f64>() / n as f64;
    let std = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    (peak, std)
}

/// What a run is: the train at `v` m/s and `fs` Hz over `[from, to)` m of
/// the rail with `lift` m added to it (an estimate restarted at another
/// level), trusted or settling.
struct Leg {
    to: f64,
    v: f64,
    lift: f64,
    kind: Kind,
}

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Trusted,
    Settling,
    /// Too slow: the distance runs on with no rail (`advance`).
    Blind,
}

/// Drives the legs from 0 m; every event, the run finished.
fn drive(t: &mut TrackQuality, fs: f64, legs: &[Leg]) -> Vec<TrackEvent> {
    let mut events = Vec::new();
    let (mut s, mut time) = (0.0, 0.0);
    let mut previous = Kind::Trusted;
    for leg in legs {
        if previous == Kind::Blind && leg.kind != Kind::Blind {
            t.break_stretch();
        }
        previous = leg.kind;
        while s < leg.to {
            match leg.kind {
                Kind::Blind => t.advance(time, leg.v as f32),
                kind => {
                    t.set_settling(kind == Kind::Settling);
                    t.push(time, leg.v as f32, (rail(s) + leg.lift) as f32);
                }
            }
            while let Some(e) = t.pop_event() {
                events.push(e);
            }
            time += 1.0 / fs;
            s += leg.v / fs;
        }
    }
    while t.finish() {
        while let Some(e) = t.pop_event() {
            events.push(e);
        }
    }
    while let Some(e) = t.pop_event() {
        events.push(e);
    }
    events
}

fn zero_phase(events: &[TrackEvent], len: f64) -> Vec<SectionStats> {
    events
        .iter()
        .filter_map(|e| match e {
            TrackEvent::Section(s) if s.zero_phase && s.length_m == len => Some(*s),
            _ => None,
        })
        .collect()
}

/// Every section not flagged against the closed form, its peak within
/// `bound(start).0` m and its peak and standard deviation within
/// `bound(start).1` of the truth's. Returns how many.
fn check_against_closed_form(
    events: &[TrackEvent],
    len: f64,
    bound: impl Fn(f64) -> (f64, f64),
) -> usize {
    let mut n = 0;
    for s in zero_phase(events, len).iter().filter(|s| !s.settling) {
        let (peak, std) = exact(s.start_m, len);
        let (metres, ratio) = bound(s.start_m);
        let got = f64::from(s.peak_m);
        assert!(
            (got - peak).abs() < metres && (got / peak - 1.0).abs() < ratio,
            "{len} m at {}: peak {got} against {peak}",
            s.start_m
        );
        assert!(
            (f64::from(s.std_m) / std - 1.0).abs() < ratio,
            "{len} m at {}: std {} against {std}",
            s.start_m,
            s.std_m
        );
        n += 1;
    }
    n
}

/// Inside a stretch the truncation at ±800 m leaves 0.1 mm and 1 % of this
/// rail (measured 0.05 mm, 0.4 %); within 400 m of an end, where the
/// reflection stands in for the rail, 0.35 mm and 6 % (measured 0.30 mm,
/// 5 %); within 75 m of a bridged 15 m hole, whose rail the cubic cannot
/// know (this one's waves of 2–3 mm at 17–29 m), 1 mm and 20 % (measured
/// 0.62 mm and 17 % in a 25 m section 35 m before a hole; beyond
/// [`IDEAL_D1_HOLE_M`] a section is not flagged, and a rail this rough
/// shows what a guessed 15 m does to its neighbours).
const INSIDE: (f64, f64) = (1e-4, 0.01);
const NEAR: (f64, f64) = (3.5e-4, 0.06);
const BRIDGED: (f64, f64) = (1e-3, 0.20);

#[test]
fn zero_phase_d1_is_the_band_of_a_sum_of_sines() {
    let mut t = TrackQuality::new(&TrackConfig::default()).unwrap();
    let legs = [Leg {
        to: 3000.0,
        v: 11.0,
        lift: 0.0,
        kind: Kind::Trusted,
    }];
    let events = drive(&mut t, 200.0, &legs);
    let bound = |a: f64| {
        if (400.0..2600.0 - 200.0).contains(&a) {
            INSIDE
        } else {
            NEAR
        }
    };
    for len in [25.0, 100.0, 200.0] {
        let n = check_against_closed_form(&events, len, bound);
        // All but the first and last IDEAL_D1_EDGE_M.
        let inner = (3000.0 - 2.0 * IDEAL_D1_EDGE_M) / len;
        assert!(n as f64 >= inner - 2.0, "{len} m: {n} sections");
    }
    // The flagged ones are those ends.
    for s in zero_phase(&events, 25.0) {
        let near_end = s.start_m < IDEAL_D1_EDGE_M || s.start_m + 25.0 > 3000.0 - IDEAL_D1_EDGE_M;
        assert_eq!(s.settling, near_end, "at {}", s.start_m);
    }
}

/// A 10 m sine passes whole (its crests where they are); a 2 m and a
/// 60 m sine do not (to 1 %: a pure sine's reflection at the run's end
/// rings by 0.5 % 400 m into it).
#[test]
fn the_band_passes_10_m_and_stops_2_m_and_60_m() {
    for (lambda, gain) in [(10.0, 1.0), (2.0, 0.0), (60.0, 0.0)] {
        let a = 0.003;
        let mut t = TrackQuality::new(&TrackConfig::default()).unwrap();
        let mut events = Vec::new();
        let (v, fs) = (10.0, 100.0);
        for i in 0..(2000.0 / v * fs) as usize {
            let time = i as f64 / fs;
            t.push(
                time,
                v as f32,
                (a * (2.0 * PI * v * time / lambda).sin()) as f32,
            );
            while let Some(e) = t.pop_event() {
                events.push(e);
            }
        }
        while t.finish() {
            events.extend(std::iter::from_fn(|| t.pop_event()));
        }
        events.extend(std::iter::from_fn(|| t.pop_event()));
        let secs: Vec<_> = zero_phase(&events, 100.0)
            .into_iter()
            .filter(|s| !s.settling)
            .collect();
        assert!(secs.len() >= 14, "{lambda} m: {} sections", secs.len());
        for s in secs {
            let peak = f64::from(s.peak_m);
            assert!(
                (peak - gain * a).abs() < 0.01 * a,
                "{lambda} m at {}: peak {peak}",
                s.start_m
            );
            if gain > 0.0 {
                // |sin| is largest at 2.5 m + k 5 m: on the 0.25 m grid.
                let off = (s.peak_at_m - 2.5).rem_euclid(5.0);
                assert!(off.min(5.0 - off) < 0.13, "crest at {}", s.peak_at_m);
            }
        }
    }
}

/// Stops every 400 m (a crawl with no estimate, a restart at another
/// level, the estimate settling): one stretch, bridged, and the sections
/// clear of each hole by [`IDEAL_D1_HOLE_M`] are still the closed form's.
#[test]
fn stops_are_bridged_and_the_sections_between_them_hold() {
    let mut legs = Vec::new();
    let mut s = 0.0;
    for k in 0..8 {
        s += 385.0;
        legs.push(Leg {
            to: s,
            v: 11.0,
            lift: 0.05 * k as f64,
            kind: Kind::Trusted,
        });
        s += 8.0;
        legs.push(Leg {
            to: s,
            v: 2.0,
            lift: 0.0,
            kind: Kind::Blind,
        });
        s += 7.0;
        legs.push(Leg {
            to: s,
            v: 4.0,
            lift: 0.05 * (k + 1) as f64,
            kind: Kind::Settling,
        });
    }
    legs.push(Leg {
        to: s + 400.0,
        v: 11.0,
        lift: 0.4,
        kind: Kind::Trusted,
    });
    let end = s + 400.0;
    let mut t = TrackQuality::new(&TrackConfig::default()).unwrap();
    let events = drive(&mut t, 200.0, &legs);
    // Holes at 385 + 400 k .. 400 + 400 k m.
    let near_hole = |a: f64, b: f64| {
        (0..8).any(|k| {
            let h = 385.0 + 400.0 * k as f64;
            b > h - IDEAL_D1_HOLE_M - 0.5 && a < h + 15.0 + IDEAL_D1_HOLE_M + 0.5
        })
    };
    for len in [25.0, 100.0] {
        for s in zero_phase(&events, len) {
            let (a, b) = (s.start_m, s.start_m + len);
            let edge = a < IDEAL_D1_EDGE_M || b > end - IDEAL_D1_EDGE_M;
            if near_hole(a, b) || edge {
                continue;
            }
            // (Bridged, not ended: no stretch edge at any stop.)
            assert!(!s.settling, "{len} m at {a} flagged");
        }
        let bound = |a: f64| {
            if near_hole(a - 50.0, a + len + 50.0) {
                BRIDGED
            } else {
                NEAR
            }
        };
        // (Every section clear of holes and ends is among them: above.)
        let n = check_against_closed_form(&events, len, bound);
        assert!(n as f64 >= 0.4 * end / len, "{len} m: {n} sections");
    }
    // A section over a hole is flagged.
    for s in zero_phase(&events, 25.0) {
        if (0..8).any(|k| {
            let h = 385.0 + 400.0 * k as f64;
            s.start_m < h + 15.0 && s.start_m + 25.0 > h
        }) {
            assert!(s.settling, "section over a hole at {}", s.start_m);
        }
    }
}

/// A blind stretch longer than [`IDEAL_D1_BRIDGE_M`] ends the stretch: the
/// last and the first [`IDEAL_D1_EDGE_M`] each side are flagged, the rest
/// holds; the flush of the end takes a few steps a push, not one push.
#[test]
fn a_long_hole_ends_the_stretch() {
    let legs = [
        Leg {
            to: 1500.0,
            v: 11.0,
            lift: 0.0,
            kind: Kind::Trusted,
        },
        Leg {
            to: 1500.0 + 2.0 * IDEAL_D1_BRIDGE_M,
            v: 11.0,
            lift: 0.0,
            kind: Kind::Blind,
        },
        Leg {
            to: 3500.0,
            v: 11.0,
            lift: 0.2,
            kind: Kind::Trusted,
        },
    ];
    let mut t = TrackQuality::new(&TrackConfig::default()).unwrap();
    let events = drive(&mut t, 200.0, &legs);
    let resume = 1500.0 + 2.0 * IDEAL_D1_BRIDGE_M;
    for s in zero_phase(&events, 25.0) {
        let (a, b) = (s.start_m, s.start_m + 25.0);
        let flagged = a < IDEAL_D1_EDGE_M
            || (b > 1500.0 - IDEAL_D1_EDGE_M && a < resume + IDEAL_D1_EDGE_M)
            || b > 3500.0 - IDEAL_D1_EDGE_M;
        if !flagged {
            assert!(!s.settling, "at {a}");
        } else if a > 10.0 && (a - 1500.0).abs() > 30.0 && (a - resume).abs() > 30.0 {
            assert!(s.settling, "at {a}");
        }
    }
    let n = check_against_closed_form(&events, 25.0, |_| NEAR);
    assert!(n >= 80, "{n} sections");
}

/// The end of a run reports as many events as the queue takes and says
/// whether more are to come; none is dropped.
#[test]
fn the_end_of_a_run_comes_out_in_queue_loads() {
    let mut t = TrackQuality::new(&TrackConfig::default()).unwrap();
    let (v, fs) = (10.0, 100.0);
    let mut n = 0;
    for i in 0..(1500.0 / v * fs) as usize {
        let time = i as f64 / fs;
        t.push(time, v as f32, rail(v * time) as f32);
        while t.pop_event().is_some() {}
    }
    let mut calls = 0;
    let mut sections = 0;
    loop {
        let more = t.finish();
        calls += 1;
        while let Some(e) = t.pop_event() {
            if matches!(e, TrackEvent::Section(s) if s.zero_phase && s.length_m == 25.0) {
                sections += 1;
            }
            n += 1;
        }
        if !more {
            break;
        }
    }
    assert!(calls > 1, "{calls} calls");
    assert!(n > 32, "{n} events");
    assert_eq!(t.counters().events_dropped, 0);
    // The 25 m sections still held at the end: those of the last ~860 m.
    assert!(sections >= 30, "{sections}");
}

/// A 6 mm dip raises a causal alert at once and a zero-phase one when its
/// far end is in (here, the run's end); a 2 mm one neither.
#[test]
fn a_dip_raises_a_causal_and_a_zero_phase_alert() {
    for (depth, alerts) in [(0.006, 2), (0.002, 0)] {
        let mut t = TrackQuality::new(&TrackConfig::default()).unwrap();
        // An 8 m cosine trough under a 16 m Hann window, at 290 m.
        let dip = move |s: f64| {
            let u = s - 290.0;
            if u.abs() < 8.0 {
                -depth * (2.0 * PI * u / 8.0).cos() * 0.5 * (1.0 + (2.0 * PI * u / 16.0).cos())
            } else {
                0.0
            }
        };
        let mut events = Vec::new();
        let (v, fs) = (15.0, 200.0);
        for i in 0..(600.0 / v * fs) as usize {
            let time = i as f64 / fs;
            t.push(time, v as f32, dip(v * time) as f32);
            events.extend(std::iter::from_fn(|| t.pop_event()));
        }
        while t.finish() {
            events.extend(std::iter::from_fn(|| t.pop_event()));
        }
        events.extend(std::iter::from_fn(|| t.pop_event()));
        let found: Vec<_> = events
            .iter()
            .filter_map(|e| match e {
                TrackEvent::Alert(a) => Some(*a),
                _ => None,
            })
            .collect();
        assert_eq!(found.len(), alerts, "{depth}: {found:?}");
        if alerts > 0 {
            assert!(!found[0].zero_phase && found[1].zero_phase, "{found:?}");
            assert!((found[1].at_m - 290.0).abs() < 1.0, "{found:?}");
            assert!(found[1].peak_m < -0.004, "{found:?}");
        }
    }
}

/// A stretch's very last values are flagged too: the step that gives them
/// ends the stretch (found in review: a 25 m section holding the last value
/// alone was reported unflagged).
#[test]
fn the_last_values_of_a_stretch_are_flagged() {
    let mut t = TrackQuality::new(&TrackConfig::default()).unwrap();
    let (v, fs) = (10.0, 40.0); // a grid mark a push
    let mut events = Vec::new();
    let mut time = 0.0;
    for i in 0..=4000 {
        time = i as f64 / fs;
        t.push(time, v as f32, rail(v * time) as f32);
        events.extend(std::iter::from_fn(|| t.pop_event()));
    }
    while t.finish() {
        events.extend(std::iter::from_fn(|| t.pop_event()));
    }
    // A later stretch, 100 m on, closes the last open sections of the first.
    for i in 1..=400 {
        t.advance(time + i as f64 / fs, v as f32);
    }
    t.break_stretch();
    let start = time + 400.0 / fs;
    for i in 1..=4000 {
        let time = start + i as f64 / fs;
        t.push(time, v as f32, rail(v * time) as f32);
        events.extend(std::iter::from_fn(|| t.pop_event()));
    }
    while t.finish() {
        events.extend(std::iter::from_fn(|| t.pop_event()));
    }
    let last = zero_phase(&events, 25.0)
        .into_iter()
        .rfind(|s| s.start_m < 1000.5)
        .unwrap();
    assert!((last.start_m - 1000.0).abs() < 1e-9, "{last:?}");
    assert!(last.settling, "{last:?}");
}

/// A hole just short of [`IDEAL_D1_BRIDGE_M`] is bridged: the values held
/// after it for its far slope are not hole (found in review: holes of
/// 75–80 m ended the stretch).
#[test]
fn a_hole_just_short_of_the_limit_is_bridged() {
    let hole = IDEAL_D1_BRIDGE_M - 2.0;
    let legs = [
        Leg {
            to: 1000.0,
            v: 11.0,
            lift: 0.0,
            kind: Kind::Trusted,
        },
        Leg {
            to: 1000.0 + hole,
            v: 11.0,
            lift: 0.0,
            kind: Kind::Blind,
        },
        Leg {
            to: 2200.0,
            v: 11.0,
            lift: 0.1,
            kind: Kind::Trusted,
        },
    ];
    let mut t = TrackQuality::new(&TrackConfig::default()).unwrap();
    let events = drive(&mut t, 200.0, &legs);
    for s in zero_phase(&events, 25.0) {
        let (a, b) = (s.start_m, s.start_m + 25.0);
        let near = b > 1000.0 - IDEAL_D1_HOLE_M - 0.5 && a < 1000.0 + hole + IDEAL_D1_HOLE_M + 0.5;
        let edge = a < IDEAL_D1_EDGE_M || b > 2200.0 - IDEAL_D1_EDGE_M;
        assert_eq!(s.settling, near || edge, "at {a}");
    }
}

/// A value no rail has (beyond [`MAX_IRREGULARITY_M`]) is rejected, not
/// filtered (found in review: 3e38 overflowed the reflections).
#[test]
fn an_absurd_value_is_rejected() {
    let mut t = TrackQuality::new(&TrackConfig::default()).unwrap();
    assert!(!t.push(0.0, 10.0, 0.0).rejected);
    assert!(t.push(0.1, 10.0, 3e38).rejected);
    assert!(t.push(0.15, 10.0, 2.0 * MAX_IRREGULARITY_M).rejected);
    assert!(!t.push(0.2, 10.0, 0.001).rejected);
    assert_eq!(t.counters().rejected, 2);
}
