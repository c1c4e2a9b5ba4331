//! Scores a closed-loop run (`monitor_run`) against its truth: the figures
//! issue 5 judges the monitor by.
//!
//! - Track: the estimated and the true rail under wheelset 1 go through two
//!   identical core [`TrackQuality`] analyses fed the same times and speeds,
//!   so their D1 (3–25 m) samples fall on the same distance grid with the
//!   same causal filter; correlation and r.m.s. error are over the settled
//!   part (after [`TRACK_WARMUP_M`], outside injected sensor faults and the
//!   5 s after them), and each 100 m section's peak is compared.
//! - Comfort: each `comfort` event's Wb and Wk r.m.s. against the true floor
//!   acceleration, weighted by the same core filters at the sample rate, over
//!   the same interval; the overall figure is the r.m.s. over all intervals.
//! - Suspension: the first `suspension_fault` event (element, fraction,
//!   distance).
//! - Sensor faults: for each injected fault, the delay to the first matching
//!   `sensor_fault` event, the D1 error ratio in the 5 s..25 s after it, and
//!   the time after its end from which the D1 error stays within tolerance
//!   ([`recovery_time`]).

use crate::evaluation::closed_loop::{Point, RunOutput};
use crate::sensor::faults::InjectedFault;
use railmon_core::messages::event::{EventKind, FloorPoint};
use railmon_core::track::{TrackConfig, TrackEvent, TrackQuality};
use serde::Serialize;

/// Distance excluded at the start of a run from the track figures, m.
pub const TRACK_WARMUP_M: f64 = 50.0;
/// Time after an injected fault excluded from the main track figures, s.
pub const RECOVERY_S: f64 = 5.0;
/// Issue 5's D1 r.m.s. error tolerance, as a fraction of the truth's D1
/// r.m.s.: the yardstick of "back within tolerance" after a sensor fault.
pub const RECOVERY_TOLERANCE: f64 = 0.25;
/// Window of the rolling D1 error r.m.s. that judges recovery, s.
pub const RECOVERY_WINDOW_S: f64 = 1.0;
/// How long after a fault's end recovery is watched, s.
pub const RECOVERY_HORIZON_S: f64 = 25.0;
/// A pause this long in the D1 output (no estimate: the monitor stopped or
/// restarts) counts as out of tolerance, s (the D1 grid at 20 km/h is a
/// sample every 45 ms).
pub const RECOVERY_MAX_GAP_S: f64 = 0.2;

#[derive(Debug, Clone, Serialize)]
pub struct TrackScore {
    /// D1 samples compared.
    pub samples: usize,
    pub correlation: f64,
    /// r.m.s. of (estimate − truth) over the truth's D1 r.m.s.
    pub rms_error_ratio: f64,
    pub true_rms_m: f64,
    pub estimated_rms_m: f64,
    /// Largest |peak error| over the settled 100 m sections of the
    /// zero-phase D1 (EN 13848-1), estimate against truth through the same
    /// filter, m.
    pub section_peak_error_max_m: Option<f64>,
    pub sections_100m: usize,
    /// Time, grid position, estimated D1 and true D1 (s, m, m, m), for
    /// plots and `track_d1.csv`.
    #[serde(skip)]
    pub series: Vec<(f64, f64, f64, f64)>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ComfortScore {
    pub point: &'static str,
    pub intervals: usize,
    pub true_wb_rms_m_s2: f64,
    pub estimated_wb_rms_m_s2: f64,
    /// estimated / true − 1.
    pub wb_error: f64,
    pub true_wk_rms_m_s2: f64,
    pub estimated_wk_rms_m_s2: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct ComfortRow {
    pub time_s: f64,
    pub point: &'static str,
    pub true_wb: f64,
    pub estimated_wb: f64,
    pub true_wk: f64,
    pub estimated_wk: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct SuspensionScore {
    pub element: String,
    pub fraction: f32,
    pub time_s: f64,
    pub distance_m: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct SensorFaultScore {
    pub kind: &'static str,
    pub start_s: f64,
    pub duration_s: f64,
    /// Delay to the first matching `sensor_fault` event, s.
    pub detected_after_s: Option<f64>,
    pub reported_as: Option<&'static str>,
    /// D1 r.m.s. error ratio from 5 s to 25 s after the fault ended.
    pub track_error_ratio_after: Option<f64>,
    /// Time after the fault's end from which the D1 error stays within
    /// tolerance up to the horizon, s ([`recovery_time`]); `None` when it
    /// never settles or the run ends too soon.
    pub recovered_after_s: Option<f64>,
}

/// Time after `end_s` from which the D1 error, as an r.m.s. over a centred
/// window of [`RECOVERY_WINDOW_S`], stays at or below
/// [`RECOVERY_TOLERANCE`] × `true_rms` until `end_s + ` [`RECOVERY_HORIZON_S`],
/// with no pause in the output longer than [`RECOVERY_MAX_GAP_S`] (a monitor
/// that says nothing has not recovered). `points` are `(time_s, error)` in
/// time order. 0 when the error never
/// leaves the tolerance after the end; `None` when the run does not reach
/// the horizon or the error is still out at the horizon.
pub fn recovery_time(points: &[(f64, f64)], end_s: f64, true_rms: f64) -> Option<f64> {
    let horizon = end_s + RECOVERY_HORIZON_S;
    if points.last().is_none_or(|p| p.0 < horizon) || true_rms.is_nan() || true_rms <= 0.0 {
        return None;
    }
    let limit = RECOVERY_TOLERANCE * true_rms;
    let half = 0.5 * RECOVERY_WINDOW_S;
    // Prefix sums of error² for O(1) windows.
    let mut prefix = Vec::with_capacity(points.len() + 1);
    prefix.push(0.0);
    for p in points {
        let last = *prefix.last().unwrap_or(&0.0);
        prefix.push(last + p.1 * p.1);
    }
    let lower = |t: f64| points.partition_point(|p| p.0 < t);
    let mut last_bad: Option<f64> = None;
    let (first, stop) = (lower(end_s), lower(horizon));
    let mut prev_t = end_s;
    for (i, p) in points.iter().enumerate().take(stop).skip(first) {
        if p.0 - prev_t > RECOVERY_MAX_GAP_S {
            last_bad = Some(p.0);
        }
        prev_t = p.0;
        let (a, b) = (lower(p.0 - half), lower(p.0 + half).max(i + 1));
        let n = (b - a) as f64;
        let r = ((prefix[b] - prefix[a]) / n).sqrt();
        if r > limit {
            last_bad = Some(p.0);
        }
    }
    match last_bad {
        None => Some(0.0),
        Some(t) if t + half >= horizon => None,
        Some(t) => Some(t - end_s),
    }
}

fn in_fault_window(t: f64, faults: &[InjectedFault]) -> bool {
    faults
        .iter()
        .any(|f| t >= f.start_s && t < f.start_s + f.duration_s + RECOVERY_S)
}

struct D1Pair {
    grid_m: f64,
    time_s: f64,
    est: f64,
    truth: f64,
}

/// The causal D1 samples of estimate and truth on one grid, and the
/// zero-phase D1 peaks of each 100 m section (estimate, truth, whether it
/// is settling): computed once per run.
pub struct D1Comparison {
    pairs: Vec<D1Pair>,
    peaks: Vec<(f32, f32, bool)>,
}

/// Runs the estimate and the truth through two identical track analyses.
pub fn compare_d1(run: &RunOutput, config: &TrackConfig) -> D1Comparison {
    let (pairs, peaks) = d1_pairs(&run.points, config);
    D1Comparison { pairs, peaks }
}

/// The zero-phase 100 m sections `q` reported (start, peak, settling), to `v`.
fn zero_phase_peaks(q: &mut TrackQuality, v: &mut Vec<(f64, f32, bool)>) {
    while let Some(ev) = q.pop_event() {
        if let TrackEvent::Section(s) = ev {
            if s.zero_phase && (s.length_m - 100.0).abs() < 1e-9 {
                v.push((s.start_m, s.peak_m, s.settling));
            }
        }
    }
}

fn d1_pairs(points: &[Point], config: &TrackConfig) -> (Vec<D1Pair>, Vec<(f32, f32, bool)>) {
    let (Ok(mut est), Ok(mut tru)) = (TrackQuality::new(config), TrackQuality::new(config)) else {
        return (Vec::new(), Vec::new());
    };
    let mut pairs = Vec::new();
    let (mut e_peaks, mut t_peaks) = (Vec::new(), Vec::new());
    let mut e_buf = Vec::new();
    let mut t_buf = Vec::new();
    // As the monitor's own analysis: tracked steps only (measured, fast enough), and a new stretch
    // at each restart, so both analyses bridge or re-prime where it does.
    let mut broken = false;
    for p in points {
        broken |= p.fresh;
        if !p.tracked {
            if p.measured {
                est.advance(p.time_s, p.speed_m_s);
                tru.advance(p.time_s, p.speed_m_s);
            }
            continue;
        }
        if core::mem::take(&mut broken) {
            est.break_stretch();
            tru.break_stretch();
        }
        e_buf.clear();
        t_buf.clear();
        est.push_with(p.time_s, p.speed_m_s, p.rail_est_m, |d| e_buf.push(*d));
        let truth = p.rail_true_m.unwrap_or(f64::NAN) as f32;
        tru.push_with(p.time_s, p.speed_m_s, truth, |d| t_buf.push(*d));
        for (e, t) in e_buf.iter().zip(&t_buf) {
            pairs.push(D1Pair {
                grid_m: e.grid_m,
                time_s: p.time_s,
                est: f64::from(e.d1_m),
                truth: f64::from(t.d1_m),
            });
        }
        zero_phase_peaks(&mut est, &mut e_peaks);
        zero_phase_peaks(&mut tru, &mut t_peaks);
    }
    loop {
        let more = est.finish() | tru.finish();
        zero_phase_peaks(&mut est, &mut e_peaks);
        zero_phase_peaks(&mut tru, &mut t_peaks);
        if !more {
            break;
        }
    }
    // The same section of each (both analyses see the same stretches).
    let peaks = e_peaks
        .iter()
        .filter_map(|&(start, a, settling)| {
            t_peaks
                .iter()
                .find(|t| t.0 == start)
                .map(|&(_, b, _)| (a, b, settling))
        })
        .collect();
    (pairs, peaks)
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    crate::signal::rms(v).unwrap_or(f64::NAN)
}

/// The track figures.
pub fn track_score(d1: &D1Comparison, faults: &[InjectedFault]) -> TrackScore {
    let (pairs, peaks) = (&d1.pairs, &d1.peaks);
    let kept: Vec<&D1Pair> = pairs
        .iter()
        .filter(|p| p.grid_m >= TRACK_WARMUP_M && !in_fault_window(p.time_s, faults))
        .collect();
    let est: Vec<f64> = kept.iter().map(|p| p.est).collect();
    let tru: Vec<f64> = kept.iter().map(|p| p.truth).collect();
    let true_rms = rms(tru.iter().copied());
    let err = rms(kept.iter().map(|p| p.est - p.truth));
    // Settling sections (a stretch's edges) are left out.
    let section_errors: Vec<f64> = peaks
        .iter()
        .filter(|p| !p.2)
        .map(|(a, b, _)| f64::from(a - b).abs())
        .collect();
    TrackScore {
        samples: kept.len(),
        correlation: if kept.len() > 2 {
            correlation(&est, &tru)
        } else {
            f64::NAN
        },
        rms_error_ratio: err / true_rms,
        true_rms_m: true_rms,
        estimated_rms_m: rms(est.iter().copied()),
        section_peak_error_max_m: section_errors.iter().copied().reduce(f64::max),
        sections_100m: section_errors.len(),
        series: pairs
            .iter()
            .map(|p| (p.time_s, p.grid_m, p.est, p.truth))
            .collect(),
    }
}

fn point_index(p: FloorPoint) -> usize {
    match p {
        FloorPoint::Front => 0,
        FloorPoint::Centre => 1,
        FloorPoint::Rear => 2,
    }
}

/// Per-interval comfort rows and the overall figures per floor point.
pub fn comfort_score(run: &RunOutput, interval_s: f64) -> (Vec<ComfortRow>, Vec<ComfortScore>) {
    let fs = run.sample_rate_hz;
    let window_rms = |series: &[f32], t_end: f64| -> f64 {
        let end = ((t_end * fs).round() as usize).min(series.len());
        let start = end.saturating_sub((interval_s * fs).round() as usize);
        rms(series[start..end].iter().map(|&v| f64::from(v)))
    };
    let mut rows = Vec::new();
    for e in &run.events {
        if let EventKind::Comfort {
            point,
            wb_rms_m_s2,
            wk_rms_m_s2,
            ..
        } = e.kind
        {
            let i = point_index(point);
            rows.push(ComfortRow {
                time_s: e.time_s,
                point: point.name(),
                true_wb: window_rms(&run.true_wb[i], e.time_s),
                estimated_wb: f64::from(wb_rms_m_s2),
                true_wk: window_rms(&run.true_wk[i], e.time_s),
                estimated_wk: f64::from(wk_rms_m_s2),
            });
        }
    }
    let scores = [FloorPoint::Front, FloorPoint::Centre, FloorPoint::Rear]
        .iter()
        .map(|p| {
            let r: Vec<&ComfortRow> = rows.iter().filter(|r| r.point == p.name()).collect();
            let t = rms(r.iter().map(|r| r.true_wb));
            let e = rms(r.iter().map(|r| r.estimated_wb));
            ComfortScore {
                point: p.name(),
                intervals: r.len(),
                true_wb_rms_m_s2: t,
                estimated_wb_rms_m_s2: e,
                wb_error: e / t - 1.0,
                true_wk_rms_m_s2: rms(r.iter().map(|r| r.true_wk)),
                estimated_wk_rms_m_s2: rms(r.iter().map(|r| r.estimated_wk)),
            }
        })
        .collect();
    (rows, scores)
}

/// The first suspension fault reported.
pub fn suspension_score(run: &RunOutput) -> Option<SuspensionScore> {
    run.events.iter().find_map(|e| match e.kind {
        EventKind::SuspensionFault { element, fraction } => Some(SuspensionScore {
            element: element.to_string(),
            fraction,
            time_s: e.time_s,
            distance_m: e.distance_m,
        }),
        _ => None,
    })
}

/// Detection delay and recovery of each injected fault.
pub fn sensor_fault_scores(
    run: &RunOutput,
    d1: &D1Comparison,
    faults: &[InjectedFault],
    true_rms: f64,
) -> Vec<SensorFaultScore> {
    let pairs = &d1.pairs;
    faults
        .iter()
        .map(|f| {
            let detected = run.events.iter().find_map(|e| match e.kind {
                EventKind::SensorFault { kind }
                    if e.time_s >= f.start_s - 1e-9 && f.kind.expected().contains(&kind) =>
                {
                    Some((e.time_s - f.start_s, kind.name()))
                }
                _ => None,
            });
            let end = f.start_s + f.duration_s;
            let after: Vec<f64> = pairs
                .iter()
                .filter(|p| p.time_s >= end + RECOVERY_S && p.time_s < end + RECOVERY_S + 20.0)
                .map(|p| p.est - p.truth)
                .collect();
            let errors: Vec<(f64, f64)> = pairs
                .iter()
                .filter(|p| p.time_s >= f.start_s)
                .map(|p| (p.time_s, p.est - p.truth))
                .collect();
            SensorFaultScore {
                recovered_after_s: recovery_time(&errors, end, true_rms),
                kind: f.kind.name(),
                start_s: f.start_s,
                duration_s: f.duration_s,
                detected_after_s: detected.map(|d| d.0),
                reported_as: detected.map(|d| d.1),
                track_error_ratio_after: (!after.is_empty())
                    .then(|| rms(after.iter().copied()) / true_rms),
            }
        })
        .collect()
}
