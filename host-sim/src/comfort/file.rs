//! Acceleration files: CSV records of a triaxial accelerometer.
//!
//! ```text
//! # source: carbody floor above bogie 1, run 3
//! time_s,ax_m_s2,ay_m_s2,az_m_s2
//! 0.000,0.012,-0.003,9.807
//! 0.001,0.011,-0.002,9.815
//! ```
//!
//! * Read by [`crate::io::numeric_csv`]: lines starting with `#` are comments,
//!   anywhere in the file; blank lines are skipped. Both count for line
//!   numbers.
//! * Then a header row naming the four columns, in any order: `time_s`,
//!   `ax_m_s2`, `ay_m_s2`, `az_m_s2` (the units are part of the names:
//!   seconds and m/s²; x longitudinal, y lateral, z vertical). No other
//!   column is accepted, so typos and other units (`az_g`) are caught.
//! * Every row has one field per column, each a finite number (fields are
//!   trimmed). Accelerations may include gravity (the weighting
//!   filters' 0.4 Hz high-pass removes it) and are at most
//!   [`MAX_ACCELERATION_M_S2`] in magnitude, a guard against wrong units.
//! * `time_s` increases strictly, and the sampling is uniform: every step
//!   is within [`SAMPLING_TOLERANCE`] (relative) of the median step, and no
//!   sample is more than half a step off the uniform grid through the first
//!   sample at the mean rate (so gaps, dropped samples and a drifting rate
//!   are caught, and the line named).
//!
//! Errors name the file, the 1-based line, the column and what is wrong.

use crate::error::InputError;
use crate::io::numeric_csv;
use std::path::Path;

/// The time column.
pub const TIME: &str = "time_s";
/// The acceleration columns, x (longitudinal), y (lateral), z (vertical).
pub const AXES: [&str; 3] = ["ax_m_s2", "ay_m_s2", "az_m_s2"];
const COLUMNS: [&str; 4] = [TIME, AXES[0], AXES[1], AXES[2]];

/// Largest acceleration magnitude accepted, m/s² (about 1000 g): a guard
/// against values in other units, and it keeps fourth powers finite in `f32`.
pub const MAX_ACCELERATION_M_S2: f64 = 1.0e4;

/// Relative tolerance of the sampling check: each time step within 1 % of
/// the median step, and `--fs` within 1 % of the rate from the time column.
pub const SAMPLING_TOLERANCE: f64 = 0.01;

/// A rate within this relative distance of a whole number of Hz is taken as
/// that number (time columns printed with a few decimals give
/// 999.9999999 Hz).
const SNAP_TO_WHOLE_HZ: f64 = 1e-6;

/// A parsed acceleration file.
#[derive(Debug, Clone, PartialEq)]
pub struct AccelerationRecord {
    pub time_s: Vec<f64>,
    /// x, y, z accelerations, m/s².
    pub acc: [Vec<f64>; 3],
    /// 1-based file line of each row.
    pub lines: Vec<usize>,
    /// Line of the header row.
    pub header_line: usize,
}

impl AccelerationRecord {
    /// Reads and parses an acceleration file (not the sampling check: see
    /// [`Self::sample_rate`]).
    pub fn read(path: &Path) -> Result<Self, InputError> {
        crate::limits::check_input_file(path)?;
        let bytes = std::fs::read(path)
            .map_err(|e| InputError::new(path, None, None, format!("cannot read: {e}")))?;
        Self::parse(path, &bytes)
    }

    /// Parses the bytes of an acceleration file as if read from `path`.
    pub fn parse(path: &Path, bytes: &[u8]) -> Result<Self, InputError> {
        let t = numeric_csv::parse(path, bytes, &COLUMNS, &COLUMNS)?;
        let time_s = t.column(0).to_vec();
        numeric_csv::check_increasing(path, &t, &time_s, TIME, "s")?;
        for (i, name) in AXES.iter().enumerate() {
            if let Some(row) = t
                .column(i + 1)
                .iter()
                .position(|v| v.abs() > MAX_ACCELERATION_M_S2)
            {
                return Err(InputError::new(
                    path,
                    Some(t.lines[row]),
                    Some(name),
                    format!(
                        "{} m/s² is over the {MAX_ACCELERATION_M_S2} m/s² limit on an acceleration (values are m/s²; other units?)",
                        t.column(i + 1)[row]
                    ),
                ));
            }
        }
        if time_s.len() < 2 {
            return Err(InputError::new(
                path,
                Some(t.lines.last().copied().unwrap_or(t.header_line)),
                None,
                format!(
                    "{} row(s) of data: too short (at least two rows are needed for the sample rate, and enough to settle the filters)",
                    time_s.len()
                ),
            ));
        }
        Ok(Self {
            time_s,
            acc: core::array::from_fn(|i| t.column(i + 1).to_vec()),
            lines: t.lines,
            header_line: t.header_line,
        })
    }

    /// Checks that the sampling is uniform and returns the sample rate, Hz:
    /// `fs_hz` if given (it must agree with the time column within
    /// [`SAMPLING_TOLERANCE`]), otherwise the mean rate of the time column.
    pub fn sample_rate(&self, path: &Path, fs_hz: Option<f64>) -> Result<f64, InputError> {
        let err = |line: usize, why: String| InputError::new(path, Some(line), Some(TIME), why);
        let t = &self.time_s;
        let n = t.len();
        let (Some(&first), Some(&last)) = (t.first(), t.last()) else {
            return Err(InputError::new(path, None, None, "no rows of data"));
        };
        if n < 2 {
            return Err(InputError::new(
                path,
                None,
                None,
                "one row of data: too short",
            ));
        }
        let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        let line_of = |i: usize| self.lines.get(i).copied().unwrap_or(0);
        // Median step: robust to a few gaps, so the gap itself is named.
        let mut sorted = steps.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted[sorted.len() / 2];
        let pct = SAMPLING_TOLERANCE * 100.0;
        for (i, &s) in steps.iter().enumerate() {
            if (s - median).abs() > SAMPLING_TOLERANCE * median {
                return Err(err(
                    line_of(i + 1),
                    format!(
                        "time step {s:.6e} s (from line {}) differs from the record's interval {median:.6e} s ({:.6} Hz) by more than {pct} %: sampling must be uniform (a gap, a dropped sample or a rate change?)",
                        line_of(i),
                        1.0 / median
                    ),
                ));
            }
        }
        steps.clear();
        let dt = (last - first) / (n - 1) as f64;
        // No sample more than half a step off the grid (catches drift).
        for (i, &ti) in t.iter().enumerate() {
            let off = (ti - (first + i as f64 * dt)) / dt;
            if off.abs() > 0.5 {
                return Err(err(
                    line_of(i),
                    format!(
                        "time {ti} s is {off:+.2} samples off the uniform grid at the record's mean rate {:.6} Hz: sampling must be uniform (the rate drifts or changes)",
                        1.0 / dt
                    ),
                ));
            }
        }
        let mut fs_time = 1.0 / dt;
        let whole = fs_time.round();
        if (fs_time - whole).abs() <= SNAP_TO_WHOLE_HZ * fs_time {
            fs_time = whole;
        }
        match fs_hz {
            None => Ok(fs_time),
            Some(fs) => {
                if (fs / fs_time - 1.0).abs() > SAMPLING_TOLERANCE {
                    return Err(InputError::new(
                        path,
                        None,
                        Some("--fs"),
                        format!(
                            "{fs} Hz disagrees with the time column's rate {fs_time:.6} Hz by more than {pct} %"
                        ),
                    ));
                }
                Ok(fs)
            }
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<AccelerationRecord, InputError> {
        AccelerationRecord::parse(Path::new("a.csv"), text.as_bytes())
    }

    const HEADER: &str = "time_s,ax_m_s2,ay_m_s2,az_m_s2";

    fn uniform(n: usize, dt: f64) -> String {
        let mut s = format!("# c\n{HEADER}\n");
        for i in 0..n {
            s.push_str(&format!("{},0,0,9.81\n", i as f64 * dt));
        }
        s
    }

    #[test]
    fn comfort_file_line_numbers_count_comments_and_blank_lines() {
        let e = parse(&format!("# a\n\n{HEADER}\n0,0,0,0\n# mid\n\n0.1,0,x,0\n")).unwrap_err();
        assert_eq!(e.line, Some(7), "{e}");
        assert_eq!(e.key.as_deref(), Some("ay_m_s2"));
        let e = parse(&format!("{HEADER}\r\n0,0,0,0\r\n0.1,0,0\r\n")).unwrap_err();
        assert_eq!(e.line, Some(3), "{e}");
        let e = parse(&format!("{HEADER}\r0,0,0,0\r0.1,0,0,inf\r")).unwrap_err();
        assert_eq!(e.line, Some(3), "{e}");
        assert!(e.reason.contains("not a finite number"), "{e}");
    }

    #[test]
    fn comfort_file_header_errors() {
        let e = parse("time_s,ax_m_s2,ay_m_s2\n0,0,0\n").unwrap_err();
        assert_eq!(
            (e.line, e.key.as_deref()),
            (Some(1), Some("az_m_s2")),
            "{e}"
        );
        let e = parse("time_s,ax_m_s2,ay_m_s2,az_g\n").unwrap_err();
        assert!(e.reason.contains("unknown column 'az_g'"), "{e}");
        let e = parse("time_s,ax_m_s2,ax_m_s2,az_m_s2\n").unwrap_err();
        assert_eq!(e.key.as_deref(), Some("ax_m_s2"));
        assert!(parse("# only\n\n").unwrap_err().reason.contains("empty"));
        assert!(parse("").unwrap_err().reason.contains("empty"));
        // Columns in any order.
        let r = parse("az_m_s2,time_s,ay_m_s2,ax_m_s2\n1,0,2,3\n4,0.5,5,6\n").unwrap();
        assert_eq!(r.acc[2], vec![1.0, 4.0]);
        assert_eq!(r.acc[0], vec![3.0, 6.0]);
        assert_eq!(r.time_s, vec![0.0, 0.5]);
    }

    #[test]
    fn comfort_file_sampling_check_names_the_line() {
        let p = Path::new("a.csv");
        let r = parse(&uniform(1000, 0.001)).unwrap();
        assert_eq!(r.sample_rate(p, None).unwrap(), 1000.0);
        assert_eq!(r.sample_rate(p, Some(1000.0)).unwrap(), 1000.0);
        let e = r.sample_rate(p, Some(1020.0)).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("--fs"));
        // A gap: one sample missing after row 500 (line 2 + 501).
        let mut text = format!("{HEADER}\n");
        for i in (0..1000).filter(|&i| i != 500) {
            text.push_str(&format!("{},0,0,0\n", i as f64 * 0.001));
        }
        let e = parse(&text).unwrap().sample_rate(p, None).unwrap_err();
        assert_eq!(e.line, Some(502), "{e}");
        // A rate change half way: each step within 1 % but the grid drifts.
        let mut text = format!("{HEADER}\n");
        let mut t = 0.0;
        for i in 0..2000 {
            text.push_str(&format!("{t},0,0,0\n"));
            t += if i < 1000 { 0.001 } else { 0.000995 };
        }
        let e = parse(&text).unwrap().sample_rate(p, None).unwrap_err();
        assert!(e.reason.contains("off the uniform grid"), "{e}");
    }

    #[test]
    fn comfort_file_never_panics_on_random_text() {
        // A small LCG: random files from a header-ish alphabet.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 33) as usize
        };
        let pieces: [&[u8]; 14] = [
            b"time_s", b"ax_m_s2", b"ay_m_s2", b"az_m_s2", b",", b"\n", b"\r", b"#", b"0.001",
            b"-1e308", b"nan", b"1e-320", b"\xff", b" ",
        ];
        let p = Path::new("r.csv");
        for _ in 0..2000 {
            let mut text = b"time_s,ax_m_s2,ay_m_s2,az_m_s2\n".to_vec();
            for _ in 0..next() % 60 {
                text.extend_from_slice(pieces[next() % pieces.len()]);
            }
            if let Ok(r) = AccelerationRecord::parse(p, &text) {
                let _ = r.sample_rate(p, None);
                let _ = r.sample_rate(p, Some(1000.0));
            }
        }
    }

    #[test]
    fn comfort_file_never_panics_on_odd_bytes() {
        for text in [
            &b"\xff\xfe"[..],
            b"\n\n\r\r",
            b"time_s,ax_m_s2,ay_m_s2,az_m_s2\n,,,\n",
            b"time_s,ax_m_s2,ay_m_s2,az_m_s2\n0,0,0,0\n",
            b"time_s,ax_m_s2,ay_m_s2,az_m_s2\n0,0,0,0\n0,0,0,0\n",
            b"time_s,ax_m_s2,ay_m_s2,az_m_s2\n0,0,0,1e300\n",
            b",\n",
        ] {
            let r = AccelerationRecord::parse(Path::new("a.csv"), text);
            assert!(r.is_err(), "{text:?}");
        }
    }
}
