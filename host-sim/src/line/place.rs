//! Placing a ride's findings on the line: core's [`Locator`] runs along the
//! ride's motion (time, odometry, speed) and every event takes the
//! chainage of its odometry as the locator knew it at the event's time —
//! what a board running the same locator would report.

use super::file::Line;
use railmon_core::line::{Direction, Locator, STOP_SIGMA_M};
use railmon_core::messages::event::{Event, EventKind};
use serde::Serialize;

/// Where a ride runs: the line, its track and direction, where it starts.
#[derive(Debug, Clone)]
pub struct Run<'l> {
    pub line: &'l Line,
    pub track: String,
    pub direction: Direction,
    /// Chainage of the ride's first sample, m (a station's, to 1 m).
    pub start_m: f64,
}

/// An event's place on the line.
#[derive(Debug, Clone, Serialize)]
pub struct Place {
    pub line: String,
    pub track: String,
    pub chainage_m: f64,
    /// 1σ, m.
    pub chainage_uncertainty_m: f64,
    /// A section's start, m.
    pub start_chainage_m: Option<f64>,
    pub lat_deg: Option<f64>,
    pub lon_deg: Option<f64>,
}

/// Position fixes of a ride: time (s), latitude and longitude (degrees),
/// each known to `sigma_m` (1σ, m).
#[derive(Debug, Clone, Default)]
pub struct Fixes {
    pub at: Vec<(f64, f64, f64)>,
    pub sigma_m: f64,
}

/// How far around its prediction a fix is matched to the line, m.
const FIX_WINDOW_M: f64 = 200.0;

/// The place of each of `events` (in order), along `motion` (time s,
/// odometry m, speed m/s; in time order), with `fixes` map-matched to the
/// line where its positions are known.
pub fn place(run: &Run, motion: &[(f64, f64, f32)], fixes: &Fixes, events: &[Event]) -> Vec<Place> {
    let stations = run.line.chainages();
    let mut loc = Locator::new(&stations, run.start_m, STOP_SIGMA_M, run.direction);
    let (mut next, mut next_fix) = (0, 0);
    // The odometry at time `t`, between the motion's samples.
    let odo_at = |t: f64| {
        let i = motion.partition_point(|m| m.0 <= t);
        match (i.checked_sub(1).map(|j| motion[j]), motion.get(i)) {
            (Some(a), Some(b)) if b.0 > a.0 => a.1 + (t - a.0) / (b.0 - a.0) * (b.1 - a.1),
            (Some(a), _) => a.1,
            (None, Some(b)) => b.1,
            (None, None) => 0.0,
        }
    };
    events
        .iter()
        .map(|e| {
            loop {
                let t_motion = motion.get(next).map_or(f64::INFINITY, |m| m.0);
                let t_fix = fixes.at.get(next_fix).map_or(f64::INFINITY, |f| f.0);
                if t_motion.min(t_fix) > e.time_s {
                    break;
                }
                if t_motion <= t_fix {
                    let (t, odo, v) = motion[next];
                    loc.update(t, odo, v);
                    next += 1;
                } else {
                    let (t, lat, lon) = fixes.at[next_fix];
                    let odo = odo_at(t);
                    let near = loc.chainage(odo).0;
                    if let Some((c, _)) = run.line.chainage_of(lat, lon, near, FIX_WINDOW_M) {
                        loc.fix(odo, c, fixes.sigma_m);
                    }
                    next_fix += 1;
                }
            }
            let (c, sigma) = loc.chainage(e.distance_m);
            let start = match e.kind {
                EventKind::Section { start_m, .. } => Some(loc.chainage(start_m).0),
                _ => None,
            };
            let pos = run.line.position(c);
            Place {
                line: run.line.name.clone(),
                track: run.track.clone(),
                chainage_m: c,
                chainage_uncertainty_m: sigma,
                start_chainage_m: start,
                lat_deg: pos.map(|p| p.0),
                lon_deg: pos.map(|p| p.1),
            }
        })
        .collect()
}
