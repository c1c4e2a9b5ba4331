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

/// The place of each of `events` (in order), along `motion` (time s,
/// odometry m, speed m/s; in time order).
pub fn place(run: &Run, motion: &[(f64, f64, f32)], events: &[Event]) -> Vec<Place> {
    let stations = run.line.chainages();
    let mut loc = Locator::new(&stations, run.start_m, STOP_SIGMA_M, run.direction);
    let mut next = 0;
    events
        .iter()
        .map(|e| {
            while next < motion.len() && motion[next].0 <= e.time_s {
                let (t, odo, v) = motion[next];
                loc.update(t, odo, v);
                next += 1;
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
