//! The train's speed along the track: constant, or a profile against
//! distance for acceleration and braking.

use crate::error::InputError;
use crate::limits::{self, Range};
use std::path::Path;

/// Speed against distance travelled by wheelset 1.
#[derive(Debug, Clone, PartialEq)]
pub enum Speed {
    /// m/s.
    Constant(f64),
    /// Piecewise linear in distance; constant before the first and after the
    /// last point. Distances m, speeds m/s.
    Profile {
        distance_m: Vec<f64>,
        speed_m_s: Vec<f64>,
    },
}

/// A speed that is not one a tram runs at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedError {
    /// What the speed is, in the message ("speed", an option's name).
    pub what: &'static str,
    pub kmh: f64,
    /// The range it is outside.
    pub range: Range,
}

impl std::fmt::Display for SpeedError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let why = self.range.check(self.kmh).err().unwrap_or_default();
        write!(f, "{} {why}", self.what)
    }
}

impl std::error::Error for SpeedError {}

/// Checks a constant speed in km/h ([`limits::SPEED_KMH`]) and converts it
/// to m/s.
pub fn speed_from_kmh(kmh: f64, what: &'static str) -> Result<f64, SpeedError> {
    in_range(kmh, what, limits::SPEED_KMH)
}

fn in_range(kmh: f64, what: &'static str, range: Range) -> Result<f64, SpeedError> {
    if !range.contains(kmh) {
        return Err(SpeedError { what, kmh, range });
    }
    Ok(kmh / 3.6)
}

impl Speed {
    /// Constant speed from km/h, validated.
    pub fn constant_kmh(kmh: f64) -> Result<Self, InputError> {
        speed_from_kmh(kmh, "speed")
            .map(Speed::Constant)
            .map_err(|e| InputError::option("--speed", e.to_string()))
    }

    /// Reads a speed profile: CSV with `#` comments and the header
    /// `distance_m,speed_kmh`; distances strictly increasing, speeds in
    /// [`limits::PROFILE_SPEED_KMH`].
    pub fn read_profile(path: &Path) -> Result<Self, InputError> {
        const COLUMNS: [&str; 2] = ["distance_m", "speed_kmh"];
        let t = crate::io::numeric_csv::read(path, &COLUMNS, &COLUMNS)?;
        if t.rows() == 0 {
            return Err(InputError::new(path, None, None, "no speed points"));
        }
        let distance_m = t.column(0).to_vec();
        crate::io::numeric_csv::check_increasing(path, &t, &distance_m, COLUMNS[0], "m")?;
        if let Some(i) = distance_m
            .iter()
            .position(|d| d.abs() > limits::MAX_TRACK_DISTANCE_M)
        {
            return Err(InputError::new(
                path,
                Some(t.lines[i]),
                Some(COLUMNS[0]),
                format!(
                    "{} m is beyond the {} m a line's chainage reaches",
                    limits::shown(distance_m[i]),
                    limits::shown(limits::MAX_TRACK_DISTANCE_M)
                ),
            ));
        }
        let speed_m_s = t
            .column(1)
            .iter()
            .zip(&t.lines)
            .map(|(&kmh, &line)| {
                in_range(kmh, "speed", limits::PROFILE_SPEED_KMH)
                    .map_err(|e| InputError::new(path, Some(line), Some(COLUMNS[1]), e.to_string()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Speed::Profile {
            distance_m,
            speed_m_s,
        })
    }

    /// Speed at distance `s`, m/s.
    pub fn at(&self, s: f64) -> f64 {
        match self {
            Speed::Constant(v) => *v,
            Speed::Profile {
                distance_m,
                speed_m_s,
            } => interpolate(distance_m, speed_m_s, s),
        }
    }

    /// The lowest speed anywhere, m/s (bounds the run's duration).
    pub fn min(&self) -> f64 {
        match self {
            Speed::Constant(v) => *v,
            Speed::Profile { speed_m_s, .. } => {
                speed_m_s.iter().copied().fold(f64::INFINITY, f64::min)
            }
        }
    }

    /// The time wheelset 1 takes from `from` to `to` (m, `from ≤ to`), s:
    /// exact for the piecewise linear profile, where `dt = ds / v` gives
    /// `Δs ln(v₁/v₀) / (v₁ − v₀)` over each piece (`Δs / v` where flat).
    pub fn time_between(&self, from: f64, to: f64) -> f64 {
        let xs = match self {
            Speed::Constant(v) => return (to - from) / v,
            Speed::Profile { distance_m, .. } => distance_m,
        };
        // The pieces: before the first point, between points, after the last.
        let mut knots = vec![from];
        knots.extend(xs.iter().copied().filter(|&x| x > from && x < to));
        knots.push(to);
        knots
            .windows(2)
            .map(|w| {
                let (v0, v1) = (self.at(w[0]), self.at(w[1]));
                let ds = w[1] - w[0];
                if (v1 - v0).abs() <= 1e-12 * v0.max(v1) {
                    ds / v0
                } else {
                    ds * (v1 / v0).ln() / (v1 - v0)
                }
            })
            .sum()
    }

    /// The highest speed anywhere, m/s.
    pub fn max(&self) -> f64 {
        match self {
            Speed::Constant(v) => *v,
            Speed::Profile { speed_m_s, .. } => speed_m_s.iter().copied().fold(0.0, f64::max),
        }
    }

    /// Advances distance `s` by one step `dt` (explicit midpoint rule, exact
    /// for constant speed; second order in dt otherwise).
    pub fn advance(&self, s: f64, dt: f64) -> f64 {
        match self {
            Speed::Constant(v) => s + v * dt,
            Speed::Profile { .. } => {
                let mid = s + 0.5 * dt * self.at(s);
                s + dt * self.at(mid)
            }
        }
    }
}

/// Linear interpolation in sorted `xs`, clamped to the end values.
fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    match xs.iter().position(|&p| p > x) {
        None => ys[ys.len() - 1],
        Some(0) => ys[0],
        Some(i) => {
            let t = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
            ys[i - 1] + t * (ys[i] - ys[i - 1])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_reads_interpolates_and_advances() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("v.csv");
        std::fs::write(&p, "# braking\ndistance_m,speed_kmh\n0,36\n100,18\n").unwrap();
        let s = Speed::read_profile(&p).unwrap();
        assert_eq!(s.at(-5.0), 10.0);
        assert!((s.at(50.0) - 7.5).abs() < 1e-12);
        assert_eq!(s.at(500.0), 5.0);
        // Constant deceleration in distance: v(s) = 10 − 0.05 s, so
        // ds/dt = v gives s(t) = 200 (1 − e^{−0.05 t}).
        let mut x = 0.0;
        let dt = 1e-3;
        for _ in 0..5000 {
            x = s.advance(x, dt);
        }
        let exact = 200.0 * (1.0 - (-0.05f64 * 5.0).exp());
        assert!((x - exact).abs() < 1e-6, "{x} vs {exact}");
    }

    #[test]
    fn the_time_between_two_points_is_the_integral_of_ds_over_v() {
        let s = Speed::Profile {
            distance_m: vec![0.0, 100.0, 200.0],
            speed_m_s: vec![10.0, 5.0, 5.0],
        };
        // Flat before 0 and after 200; v = 10 − 0.05 s in between, whose
        // time from 0 to 100 is ∫ ds / (10 − 0.05 s) = 20 ln 2.
        let exact = 1.0 + 20.0 * 2f64.ln() + 100.0 / 5.0 + 10.0;
        assert!((s.time_between(-10.0, 250.0) - exact).abs() < 1e-9);
        // The integration the plant runs takes the same time to cover it.
        let (mut x, mut t, dt) = (-10.0, 0.0, 1e-3);
        while x < 250.0 {
            x = s.advance(x, dt);
            t += dt;
        }
        assert!((t - exact).abs() < 2.0 * dt, "{t} vs {exact}");
        assert_eq!(Speed::Constant(8.0).time_between(0.0, 100.0), 12.5);
    }

    #[test]
    fn bad_profiles_name_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("v.csv");
        for (text, want) in [
            (
                "distance_m,speed_kmh\n0,36\n0,20\n",
                "v.csv:3: distance_m: 0 m does not increase",
            ),
            (
                "distance_m,speed_kmh\n0,0\n",
                "v.csv:2: speed_kmh: speed 0 km/h is outside the accepted 0.1 to 150 km/h",
            ),
            (
                "distance_m,speed_kmh\n0,250\n",
                "v.csv:2: speed_kmh: speed 250 km/h is outside",
            ),
            (
                "distance_m,speed_kmh\n0,fast\n",
                "v.csv:2: speed_kmh: 'fast' is not",
            ),
            (
                "distance,speed\n0,1\n",
                "v.csv:1: unknown column 'distance'",
            ),
            ("# nothing\n", "empty file"),
            ("distance_m,speed_kmh\n", "no speed points"),
        ] {
            std::fs::write(&p, text).unwrap();
            let e = Speed::read_profile(&p).unwrap_err().to_string();
            assert!(e.contains(want), "{e} should contain {want}");
        }
    }
}
