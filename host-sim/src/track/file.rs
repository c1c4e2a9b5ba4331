//! Track files: CSV profiles of the track's vertical irregularity.
//!
//! ```text
//! # source: where the numbers come from
//! # spacing: 5 m
//! distance_m,vertical_m
//! 0,0.0
//! 5,0.001
//! ```
//!
//! * Lines whose first character is `#` are comments, anywhere in the file;
//!   those of the form `# key: value` are kept as metadata (`source`, `line`,
//!   `direction`, `date`, `spacing`, `axis`, ... — free keys), others as
//!   metadata with an empty key.
//! * Then a header row naming the columns, in any order: `distance_m` and
//!   `vertical_m` are required, `left_m` and `right_m` (the two rails'
//!   vertical profiles) are optional; no other column is accepted, so typos
//!   are caught. Fields are trimmed.
//! * Every row has one field per column; all values are finite numbers.
//!   `distance_m` (metres along the track) increases strictly; the
//!   irregularities are metres, positive up, and no larger than
//!   [`MAX_IRREGULARITY_M`] in magnitude (a guard against millimetres).
//! * At least two rows.
//!
//! Errors name the file, the 1-based line (comment lines counted), the column
//! and what is wrong.

use super::MAX_IRREGULARITY_M;
use crate::error::{Failure, InputError};
use crate::io::numeric_csv;
use crate::limits;
use std::path::Path;

const DISTANCE: &str = "distance_m";
const VERTICAL: &str = "vertical_m";
const LEFT: &str = "left_m";
const RIGHT: &str = "right_m";
const COLUMNS: [&str; 4] = [DISTANCE, VERTICAL, LEFT, RIGHT];

const APPENDIX_G: &str = include_str!("../../data/aalrt_appendix_g.csv");
const TABLE_4_1: &str = include_str!("../../data/aalrt_table_4_1.csv");

/// Why a profile is not a valid track profile.
#[derive(Debug, Clone, PartialEq)]
pub enum ProfileError {
    TooFewPoints(usize),
    /// A column's length differs from the distances'.
    Length {
        column: &'static str,
        values: usize,
        distances: usize,
    },
    /// A height, m, is not finite or over [`MAX_IRREGULARITY_M`].
    Value {
        column: &'static str,
        value_m: f64,
        at_m: f64,
    },
    /// A distance, m, is not finite.
    Distance(f64),
    /// A distance, m, does not increase.
    NotIncreasing {
        after_m: f64,
        got_m: f64,
    },
}

impl std::fmt::Display for ProfileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::TooFewPoints(n) => write!(f, "{n} points: a profile needs at least two"),
            Self::Length {
                column,
                values,
                distances,
            } => write!(f, "{column} has {values} values for {distances} distances"),
            Self::Value {
                column,
                value_m,
                at_m,
            } => write!(
                f,
                "{column} = {value_m} m at {at_m} m is not finite or is over the {MAX_IRREGULARITY_M} m limit"
            ),
            Self::Distance(d) => write!(f, "distance {d} is not finite"),
            Self::NotIncreasing { after_m, got_m } => {
                write!(f, "distance {got_m} m does not increase after {after_m} m")
            }
        }
    }
}

impl std::error::Error for ProfileError {}

/// A track's vertical irregularity profile, sampled along its length.
///
/// Outside `distance_m[0] ..= distance_m[last]` the track is taken as
/// **perfect**: [`height_at`](Self::height_at) and
/// [`slope_at`](Self::slope_at) return 0 there, so a vehicle runs onto the
/// profile from a straight, level track and off it onto one (with a step if
/// the profile does not start or end at 0).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackProfile {
    /// Metres along the track, strictly increasing.
    pub distance_m: Vec<f64>,
    /// Mean vertical profile of the two rails, metres, positive up.
    pub vertical_m: Vec<f64>,
    /// Left rail's vertical profile, if known.
    pub left_m: Option<Vec<f64>>,
    /// Right rail's vertical profile, if known.
    pub right_m: Option<Vec<f64>>,
    /// `# key: value` comments, in file order.
    pub metadata: Vec<(String, String)>,
}

impl TrackProfile {
    /// A profile with only the vertical column and no metadata (unchecked;
    /// see [`validate`](Self::validate)).
    pub fn new(distance_m: Vec<f64>, vertical_m: Vec<f64>) -> Self {
        Self {
            distance_m,
            vertical_m,
            left_m: None,
            right_m: None,
            metadata: Vec::new(),
        }
    }

    /// Reads and checks a track file.
    pub fn read(path: &Path) -> Result<Self, InputError> {
        crate::limits::check_input_file(path)?;
        let bytes = std::fs::read(path)
            .map_err(|e| InputError::new(path, None, None, format!("cannot read: {e}")))?;
        Self::parse(path, &bytes)
    }

    /// Parses the bytes of a track file as if read from `path`.
    pub fn parse(path: &Path, bytes: &[u8]) -> Result<Self, InputError> {
        let t = numeric_csv::parse(path, bytes, &COLUMNS, &[DISTANCE, VERTICAL])?;
        let distance_m = t.column(0).to_vec();
        numeric_csv::check_increasing(path, &t, &distance_m, DISTANCE, "m")?;
        check_distances(path, &t, &distance_m)?;
        for (i, name) in COLUMNS.iter().enumerate().skip(1) {
            if let Some(row) = t
                .column(i)
                .iter()
                .position(|v| v.abs() > MAX_IRREGULARITY_M)
            {
                let v = t.column(i)[row];
                return Err(InputError::new(
                    path,
                    Some(t.lines[row]),
                    Some(name),
                    format!(
                        "{v} m is over the {MAX_IRREGULARITY_M} m limit on an irregularity's size (values are metres; millimetres?)"
                    ),
                ));
            }
        }
        if distance_m.len() < 2 {
            return Err(InputError::new(
                path,
                None,
                None,
                format!(
                    "{} row{} of data: a profile needs at least two points",
                    distance_m.len(),
                    if distance_m.len() == 1 { "" } else { "s" }
                ),
            ));
        }
        let [_, vertical, left, right]: [Option<Vec<f64>>; 4] =
            t.values.clone().try_into().unwrap_or_default();
        Ok(Self {
            distance_m,
            vertical_m: vertical.unwrap_or_default(),
            left_m: left,
            right_m: right,
            metadata: t.metadata,
        })
    }

    /// railmon's built-in track: the thesis's Appendix G profile (signed,
    /// "correct code of AALRT irregularities on 22 May 2019"), 24 points at an
    /// assumed 5 m spacing, 0–115 m. See `host-sim/data/aalrt_appendix_g.csv`.
    pub fn aalrt_default() -> Self {
        Self::parse(
            Path::new("<built-in aalrt_appendix_g.csv>"),
            APPENDIX_G.as_bytes(),
        )
        .expect("the shipped Appendix G track file is valid")
    }

    /// The thesis's Table 4-1 (24 unsigned values, as printed), at an assumed
    /// 5 m spacing, 0–115 m. See `host-sim/data/aalrt_table_4_1.csv`.
    pub fn aalrt_table_4_1() -> Self {
        Self::parse(
            Path::new("<built-in aalrt_table_4_1.csv>"),
            TABLE_4_1.as_bytes(),
        )
        .expect("the shipped Table 4-1 track file is valid")
    }

    /// The first metadata value under `key`.
    pub fn meta(&self, key: &str) -> Option<&str> {
        self.metadata
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// Sets (replaces, or appends) the metadata `key`.
    pub fn set_meta(&mut self, key: &str, value: impl Into<String>) {
        let value = value.into();
        match self.metadata.iter_mut().find(|(k, _)| k == key) {
            Some(entry) => entry.1 = value,
            None => self.metadata.push((key.to_owned(), value)),
        }
    }

    /// Checks what [`read`](Self::read) checks: the reason if invalid.
    pub fn validate(&self) -> Result<(), ProfileError> {
        let n = self.distance_m.len();
        if n < 2 {
            return Err(ProfileError::TooFewPoints(n));
        }
        let columns = [
            (VERTICAL, Some(&self.vertical_m)),
            (LEFT, self.left_m.as_ref()),
            (RIGHT, self.right_m.as_ref()),
        ];
        for (name, col) in columns {
            let Some(col) = col else { continue };
            if col.len() != n {
                return Err(ProfileError::Length {
                    column: name,
                    values: col.len(),
                    distances: n,
                });
            }
            if let Some((i, v)) = col
                .iter()
                .enumerate()
                .find(|(_, v)| !v.is_finite() || v.abs() > MAX_IRREGULARITY_M)
            {
                return Err(ProfileError::Value {
                    column: name,
                    value_m: *v,
                    at_m: self.distance_m[i],
                });
            }
        }
        if let Some(i) = (0..n).find(|&i| !self.distance_m[i].is_finite()) {
            return Err(ProfileError::Distance(self.distance_m[i]));
        }
        if let Some(w) = self.distance_m.windows(2).find(|w| w[1] <= w[0]) {
            return Err(ProfileError::NotIncreasing {
                after_m: w[0],
                got_m: w[1],
            });
        }
        Ok(())
    }

    /// Writes the profile as a track file: to a temporary file in the same
    /// directory, then renamed over `path`, so no half-written file is left.
    /// Values are written in Rust's shortest round-trip form, so reading the
    /// file back gives the same numbers.
    pub fn write(&self, path: &Path) -> Result<(), Failure> {
        self.validate().map_err(|e| {
            Failure::Other(format!(
                "{}: not a valid track profile: {e}",
                path.display()
            ))
        })?;
        let text = self.to_csv();
        crate::io::output::write_file(path, |w| w.write_all(text.as_bytes()))
    }

    /// The profile as track-file text.
    pub fn to_csv(&self) -> String {
        let mut s = String::new();
        for (k, v) in &self.metadata {
            let one_line = |t: &str| t.split_whitespace().collect::<Vec<_>>().join(" ");
            if k.is_empty() {
                s.push_str(&format!("# {}\n", one_line(v)));
            } else {
                s.push_str(&format!("# {}: {}\n", one_line(k), one_line(v)));
            }
        }
        let mut header = vec![DISTANCE, VERTICAL];
        if self.left_m.is_some() {
            header.push(LEFT);
        }
        if self.right_m.is_some() {
            header.push(RIGHT);
        }
        s.push_str(&header.join(","));
        s.push('\n');
        for i in 0..self.distance_m.len() {
            s.push_str(&format!("{},{}", self.distance_m[i], self.vertical_m[i]));
            for col in [&self.left_m, &self.right_m].into_iter().flatten() {
                s.push_str(&format!(",{}", col[i]));
            }
            s.push('\n');
        }
        s
    }

    /// First to last distance, m.
    pub fn length_m(&self) -> f64 {
        match (self.distance_m.first(), self.distance_m.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// Index `i` of the segment `[x_i, x_{i+1})` holding `x`, if inside.
    fn segment(&self, x: f64) -> Option<usize> {
        let d = &self.distance_m;
        if d.len() < 2 || !(x >= d[0] && x <= d[d.len() - 1]) {
            return None;
        }
        let i = d.partition_point(|&v| v <= x); // first index with d > x
        Some(i.saturating_sub(1).min(d.len() - 2))
    }

    fn interpolate(&self, col: &[f64], x: f64) -> f64 {
        if x.is_nan() {
            return f64::NAN;
        }
        match self.segment(x) {
            None => 0.0,
            Some(i) => {
                let (x0, x1) = (self.distance_m[i], self.distance_m[i + 1]);
                let t = (x - x0) / (x1 - x0);
                col[i] + t * (col[i + 1] - col[i])
            }
        }
    }

    /// Vertical irregularity (m, positive up) at `x_m`, linearly interpolated;
    /// **0 before the first and after the last point** (a perfect track
    /// there). NaN for a NaN `x_m`.
    pub fn height_at(&self, x_m: f64) -> f64 {
        self.interpolate(&self.vertical_m, x_m)
    }

    /// Left rail at `x_m` (as [`height_at`](Self::height_at)); the vertical
    /// profile if the file has no left column.
    pub fn left_at(&self, x_m: f64) -> f64 {
        self.interpolate(self.left_m.as_deref().unwrap_or(&self.vertical_m), x_m)
    }

    /// Right rail at `x_m`; the vertical profile if the file has no right column.
    pub fn right_at(&self, x_m: f64) -> f64 {
        self.interpolate(self.right_m.as_deref().unwrap_or(&self.vertical_m), x_m)
    }

    /// Slope d(vertical)/dx (m/m) of the piecewise-linear profile at `x_m`:
    /// the slope of the segment `[x_i, x_{i+1})` holding `x_m` (so
    /// right-continuous at the points); **0 before the first point and from
    /// the last point on**, where the track is perfect. The steps at the ends
    /// (if the profile does not start or end at 0) are not in the slope.
    pub fn slope_at(&self, x_m: f64) -> f64 {
        if x_m.is_nan() {
            return f64::NAN;
        }
        let d = &self.distance_m;
        match self.segment(x_m) {
            Some(i) if x_m < d[d.len() - 1] => {
                (self.vertical_m[i + 1] - self.vertical_m[i]) / (d[i + 1] - d[i])
            }
            _ => 0.0,
        }
    }

    /// The profile resampled by linear interpolation at `first + i·spacing_m`
    /// for every such point up to the last distance (a tail shorter than
    /// `spacing_m` is dropped; if `spacing_m` exceeds the length, the two end
    /// points are kept). Metadata is kept, with `spacing` updated.
    ///
    /// # Panics
    /// If `spacing_m` is not finite and positive, or if the result would
    /// have more than [`super::MAX_POINTS`] points (check first).
    pub fn resample(&self, spacing_m: f64) -> TrackProfile {
        assert!(
            spacing_m.is_finite() && spacing_m > 0.0,
            "resample: spacing must be finite and positive, got {spacing_m}"
        );
        let first = self.distance_m.first().copied().unwrap_or(0.0);
        let length = self.length_m();
        let steps = (length / spacing_m * (1.0 + 1e-12)).floor();
        assert!(
            steps < super::MAX_POINTS as f64,
            "resample: {spacing_m} m over {length} m is too many points"
        );
        let distance_m: Vec<f64> = if steps < 1.0 {
            vec![first, first + length]
        } else {
            (0..=steps as usize)
                .map(|i| first + i as f64 * spacing_m)
                .collect()
        };
        // Keep the last point exactly on the profile despite rounding.
        let last = *self.distance_m.last().unwrap_or(&0.0);
        let distance_m: Vec<f64> = distance_m.into_iter().map(|x| x.min(last)).collect();
        let at = |col: &[f64]| -> Vec<f64> {
            distance_m
                .iter()
                .map(|&x| self.interpolate(col, x))
                .collect()
        };
        let mut out = TrackProfile {
            vertical_m: at(&self.vertical_m),
            left_m: self.left_m.as_deref().map(at),
            right_m: self.right_m.as_deref().map(at),
            distance_m,
            metadata: self.metadata.clone(),
        };
        out.set_meta(
            "spacing",
            format!("{spacing_m} m (resampled by railmon, linear interpolation)"),
        );
        out
    }
}

/// Distances within [`limits::MAX_TRACK_DISTANCE_M`] and spaced by
/// [`limits::TRACK_SPACING_M`] (a survey's points; closer or sparser is
/// wrong units or a broken file); the error names the row.
fn check_distances(
    path: &Path,
    t: &numeric_csv::NumericTable,
    distance_m: &[f64],
) -> Result<(), InputError> {
    let at = |i: usize, why: String| InputError::new(path, Some(t.lines[i]), Some(DISTANCE), why);
    if let Some(i) = distance_m
        .iter()
        .position(|d| d.abs() > limits::MAX_TRACK_DISTANCE_M)
    {
        return Err(at(
            i,
            format!(
                "{} m is beyond the {} m a line's chainage reaches",
                limits::shown(distance_m[i]),
                limits::shown(limits::MAX_TRACK_DISTANCE_M)
            ),
        ));
    }
    for (i, w) in distance_m.windows(2).enumerate() {
        limits::TRACK_SPACING_M
            .check(w[1] - w[0])
            .map_err(|why| at(i + 1, format!("the step from the previous point: {why}")))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<TrackProfile, InputError> {
        TrackProfile::parse(Path::new("t.csv"), text.as_bytes())
    }

    #[test]
    fn points_too_close_too_far_apart_or_too_far_out_are_refused_at_their_row() {
        for (text, want) in [
            (
                "distance_m,vertical_m\n0,0\n0.0001,0\n",
                "t.csv:3: distance_m: the step from the previous point: 1e-4 m is outside the accepted 0.001 to 100 m",
            ),
            (
                "distance_m,vertical_m\n0,0\n5,0\n505,0\n",
                "t.csv:4: distance_m: the step from the previous point: 500 m is outside",
            ),
            (
                "distance_m,vertical_m\n1e300,0\n1e301,0\n",
                "t.csv:2: distance_m: 1e300 m is beyond the 1e7 m",
            ),
        ] {
            let e = parse(text).unwrap_err().to_string();
            assert!(e.starts_with(want), "{e}");
        }
        assert!(parse("distance_m,vertical_m\n0,0\n0.001,0\n100.001,0\n").is_ok());
    }

    #[test]
    fn track_file_line_numbers_count_comment_lines() {
        let e = parse("# a: b\n# c\ndistance_m,vertical_m\n0,0\n# mid\n1,x\n").unwrap_err();
        assert_eq!(e.line, Some(6), "{e}");
        assert_eq!(e.key.as_deref(), Some("vertical_m"));
        let e = parse("# a: b\ndistance_m,vertical_m\n0,0\n1,0,3\n").unwrap_err();
        assert_eq!(e.line, Some(4), "{e}");
    }

    #[test]
    fn track_file_interpolation_and_outside() {
        let p = TrackProfile::new(vec![10.0, 12.0, 16.0], vec![0.002, 0.004, 0.0]);
        assert_eq!(p.height_at(9.99), 0.0);
        assert_eq!(p.height_at(10.0), 0.002);
        assert!((p.height_at(11.0) - 0.003).abs() < 1e-15);
        assert_eq!(p.height_at(12.0), 0.004);
        assert!((p.height_at(14.0) - 0.002).abs() < 1e-15);
        assert_eq!(p.height_at(16.0), 0.0);
        assert_eq!(p.height_at(16.01), 0.0);
        assert_eq!(p.height_at(f64::INFINITY), 0.0);
        assert!(p.height_at(f64::NAN).is_nan());
        assert_eq!(p.slope_at(9.0), 0.0);
        assert!((p.slope_at(10.0) - 0.001).abs() < 1e-15);
        assert!((p.slope_at(12.0) + 0.001).abs() < 1e-15); // right-continuous
        assert!((p.slope_at(15.9) + 0.001).abs() < 1e-15);
        assert_eq!(p.slope_at(16.0), 0.0);
        assert_eq!(p.length_m(), 6.0);
    }

    #[test]
    fn track_file_resample() {
        let p = TrackProfile::new(vec![0.0, 5.0, 10.0], vec![0.0, 0.005, 0.0]);
        let r = p.resample(2.0);
        assert_eq!(r.distance_m, vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert!((r.vertical_m[1] - 0.002).abs() < 1e-15);
        assert!((r.vertical_m[3] - 0.004).abs() < 1e-15);
        let r = p.resample(3.0);
        assert_eq!(r.distance_m, vec![0.0, 3.0, 6.0, 9.0]);
        let r = p.resample(0.1);
        assert_eq!(r.distance_m.len(), 101);
        assert_eq!(*r.distance_m.last().unwrap(), 10.0);
        let r = p.resample(50.0);
        assert_eq!(r.distance_m, vec![0.0, 10.0]);
        assert!(r.meta("spacing").unwrap().starts_with("50 m"));
    }
}
