//! The tram's drive: its speed sample by sample, at a cruising speed or
//! stopping at regular intervals with limited acceleration and jerk.

use crate::error::InputError;

/// A tram's stops along the run: every `every_m` it brakes at
/// `accel_m_s2` to rest, waits `dwell_s`, and accelerates back at the same
/// rate (light rail in service: about 1.0–1.3 m/s²), its jerk limited to
/// [`JERK_M_S3`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stops {
    pub every_m: f64,
    pub dwell_s: f64,
    pub accel_m_s2: f64,
}

/// `--stops EVERY_M[:DWELL_S[:ACCEL_M_S2]]`.
pub fn parse_stops(text: &str) -> Result<Stops, InputError> {
    let mut parts = text.split(':');
    let mut field = |name: &str, default: Option<f64>, ok: fn(f64) -> bool| {
        let value = match (parts.next(), default) {
            (Some(p), _) => p.trim().parse::<f64>().ok(),
            (None, d) => d,
        };
        value.filter(|v| v.is_finite() && ok(*v)).ok_or_else(|| {
            InputError::option(
                "--stops",
                format!("{name} in '{text}' is missing or out of range"),
            )
        })
    };
    let stops = Stops {
        every_m: field("EVERY_M (> 50 m)", None, |v| v > 50.0)?,
        dwell_s: field("DWELL_S (0 to 600 s)", Some(20.0), |v| {
            (0.0..=600.0).contains(&v)
        })?,
        accel_m_s2: field("ACCEL (0.1 to 3 m/s²)", Some(1.0), |v| {
            (0.1..=3.0).contains(&v)
        })?,
    };
    if parts.next().is_some() {
        return Err(InputError::option(
            "--stops",
            format!("'{text}' has more than three fields"),
        ));
    }
    Ok(stops)
}

/// The jerk a tram's traction and brake control allow, m/s³ (passenger
/// comfort; light-rail specifications ask about 1.0–1.5).
pub const JERK_M_S3: f64 = 1.0;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    Cruising,
    Braking,
    Dwelling { until_s: f64 },
    Accelerating,
}

/// The train's speed, sample by sample: the cruising speed throughout, or
/// with [`Stops`]. Its distance is the sum of speed × period, as the
/// monitor sums it.
#[derive(Debug, Clone)]
pub struct Drive {
    cruise_m_s: f64,
    stops: Option<Stops>,
    phase: Phase,
    /// Distance run, m.
    pub run_m: f64,
    /// Speed, m/s.
    pub speed_m_s: f64,
    accel_m_s2: f64,
    next_stop_m: f64,
    /// Where to stop instead of every `every_m` (a line's stations), m run.
    schedule: Vec<f64>,
    stops_made: usize,
}

impl Drive {
    pub fn new(cruise_m_s: f64, stops: Option<Stops>) -> Self {
        Self {
            cruise_m_s,
            stops,
            phase: Phase::Cruising,
            run_m: 0.0,
            speed_m_s: cruise_m_s,
            accel_m_s2: 0.0,
            next_stop_m: stops.map_or(f64::INFINITY, |s| s.every_m),
            schedule: Vec::new(),
            stops_made: 0,
        }
    }

    /// Stops at `at_m` (ascending, m run), a line's stations, instead of
    /// every `every_m`; the stops' dwell and acceleration stay.
    pub fn with_schedule(mut self, at_m: Vec<f64>) -> Self {
        if let (Some(_), Some(&first)) = (self.stops, at_m.first()) {
            self.next_stop_m = first;
            self.schedule = at_m;
        }
        self
    }

    /// The distance from cruising to rest (or back), m: full acceleration
    /// and the jerk's ramps.
    pub fn braking_m(&self, accel_m_s2: f64) -> f64 {
        let v = self.cruise_m_s;
        v * v / (2.0 * accel_m_s2) + v * accel_m_s2 / (2.0 * JERK_M_S3)
    }

    /// The longest a run of `distance_m` can take, s.
    pub fn duration_bound_s(&self, distance_m: f64) -> f64 {
        let cruise = distance_m / self.cruise_m_s;
        match self.stops {
            None => cruise,
            Some(s) => {
                // (A stop just past the end is braked for within the run.)
                let reach = distance_m + self.braking_m(s.accel_m_s2);
                let count = if self.schedule.is_empty() {
                    (reach / s.every_m).floor()
                } else {
                    self.schedule.iter().filter(|&&x| x <= reach).count() as f64
                };
                let jerk = s.accel_m_s2 / JERK_M_S3;
                cruise + count * (s.dwell_s + self.cruise_m_s / s.accel_m_s2 + 2.0 * jerk) + 1.0
            }
        }
    }

    /// How long a run of `distance_m` lasts at samples of `period`, s: the
    /// drive stepped as a run steps it, until it has passed the distance.
    pub fn duration_s(&self, distance_m: f64, period: f64) -> f64 {
        let mut drive = self.clone();
        let bound = (self.duration_bound_s(distance_m) / period).ceil() as usize;
        let mut k = 0;
        while drive.run_m <= distance_m && k < bound {
            drive.step(k, period);
            k += 1;
        }
        k as f64 * period
    }

    /// Advances from sample `k` (time `k · period`) to the next; the train's
    /// acceleration over it, m/s².
    pub fn step(&mut self, k: usize, period: f64) -> f64 {
        let (v, t) = (self.speed_m_s, k as f64 * period);
        let Some(stops) = self.stops else {
            // (At one speed, `v t` as a product: runs without stops stay
            // what they were.)
            self.run_m = v * ((k + 1) as f64 * period);
            return 0.0;
        };
        self.run_m += v * period;
        let a_max = stops.accel_m_s2;
        // Brake so as to stop near the stop: the distance at full braking
        // plus the jerk's ramps.
        let braking_m = v * v / (2.0 * a_max) + v * a_max / (2.0 * JERK_M_S3);
        if matches!(self.phase, Phase::Cruising | Phase::Accelerating)
            && self.next_stop_m - self.run_m <= braking_m
        {
            self.phase = Phase::Braking;
        }
        // The acceleration aimed at: full, easing off (`√(2 J Δv)`) so that
        // it reaches 0 with the speed.
        let target = match self.phase {
            Phase::Cruising => 0.0,
            Phase::Braking => -a_max.min((2.0 * JERK_M_S3 * v).sqrt()),
            Phase::Accelerating => a_max.min((2.0 * JERK_M_S3 * (self.cruise_m_s - v)).sqrt()),
            Phase::Dwelling { until_s } => {
                if t >= until_s {
                    self.phase = Phase::Accelerating;
                }
                0.0
            }
        };
        let change = (target - self.accel_m_s2).clamp(-JERK_M_S3 * period, JERK_M_S3 * period);
        self.accel_m_s2 += change;
        self.speed_m_s = v + self.accel_m_s2 * period;
        // At rest, or back at the cruise, within the period: the last
        // step is the part of it that gets there.
        match self.phase {
            Phase::Braking if self.speed_m_s <= 1e-6 => {
                self.speed_m_s = 0.0;
                self.accel_m_s2 = 0.0;
                self.phase = Phase::Dwelling {
                    until_s: t + stops.dwell_s,
                };
                self.stops_made += 1;
                self.next_stop_m = if self.schedule.is_empty() {
                    self.next_stop_m + stops.every_m
                } else {
                    self.schedule
                        .get(self.stops_made)
                        .copied()
                        .unwrap_or(f64::INFINITY)
                };
            }
            Phase::Accelerating if self.speed_m_s >= self.cruise_m_s - 1e-6 => {
                self.speed_m_s = self.cruise_m_s;
                self.accel_m_s2 = 0.0;
                self.phase = Phase::Cruising;
            }
            _ => {}
        }
        (self.speed_m_s - v) / period
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Stops every 300 m at 40 km/h (10 s, 1 m/s², jerk 1 m/s³): the speed
    /// comes to rest near each stop and back to the cruise, the
    /// acceleration never past 1 m/s² nor changing faster than the jerk
    /// (but for the last 0.03 m/s² as it comes to rest), the run within
    /// `duration_bound_s`.
    #[test]
    fn a_tram_brakes_to_each_stop_and_back() {
        let stops = Stops {
            every_m: 300.0,
            dwell_s: 10.0,
            accel_m_s2: 1.0,
        };
        let cruise = 40.0 / 3.6;
        let mut drive = Drive::new(cruise, Some(stops));
        let period = 1e-3;
        let bound = drive.duration_bound_s(1000.0);
        let (mut last_a, mut rests) = (0.0f64, Vec::new());
        let mut k = 0;
        while drive.run_m < 1000.0 {
            let was = drive.speed_m_s;
            let a = drive.step(k, period);
            assert!(a.abs() <= 1.0 + 1e-9, "{a} at {k}");
            // (The last step to rest or to the cruise ends what is left
            // of the ramp, some 0.03 m/s².)
            let ending = drive.speed_m_s == 0.0 || drive.speed_m_s == cruise;
            let jerk = if ending {
                0.05
            } else {
                JERK_M_S3 * period + 1e-9
            };
            assert!((a - last_a).abs() <= jerk, "jerk at {k}: {last_a} to {a}");
            assert!((0.0..=cruise).contains(&drive.speed_m_s));
            if was > 0.0 && drive.speed_m_s == 0.0 {
                rests.push(drive.run_m);
            }
            last_a = a;
            k += 1;
        }
        assert!(
            (k as f64 * period) < bound,
            "{} s over {bound}",
            k as f64 * period
        );
        assert_eq!(rests.len(), 3, "{rests:?}");
        for (r, want) in rests.iter().zip([300.0, 600.0, 900.0]) {
            assert!(
                (r - want).abs() < 0.5,
                "at rest at {r} m, the stop at {want}"
            );
        }
        assert_eq!(drive.speed_m_s, cruise);
    }

    /// Without stops the run is `v t` as before.
    #[test]
    fn without_stops_the_speed_is_constant() {
        let mut drive = Drive::new(10.0, None);
        for k in 0..1000 {
            assert_eq!(drive.step(k, 1e-3), 0.0);
        }
        assert_eq!(drive.run_m, 10.0 * (1000.0 * 1e-3));
    }
}
