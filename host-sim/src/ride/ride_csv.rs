//! Ride files: what the accelerometer on bogie 1 read over a ride, with the
//! train's speed, for `railmon analyse` (and written by `railmon monitor
//! --export-ride`).
//!
//! ```text
//! # sample_rate_hz: 1000
//! # mounting: +x,+y,+z
//! # vehicle: aalrt
//! # sensor: bogie1
//! time_s,ax_m_s2,ay_m_s2,az_m_s2,speed_km_h,lat_deg,lon_deg
//! 0.000,0.012,-0.003,9.807,40.0,,
//! ```
//!
//! - `#` lines are comments, anywhere; before the header, `# key: value`
//!   ones are metadata: `sample_rate_hz` (else found from the time stamps),
//!   `mounting` (the signed sensor axis each vehicle axis x, y, z is read
//!   from; default `+x,+y,+z`: the columns are vehicle axes), `vehicle` (a
//!   preset name, or a vehicle file's path relative to the ride file),
//!   `sensor` (`bogie1`, the one head there is today); other keys are kept.
//! - The header names the columns, in any order: `time_s`, `ax_m_s2`,
//!   `ay_m_s2`, `az_m_s2`, `speed_km_h` are required, `lat_deg` and
//!   `lon_deg` optional (together). Units are part of the names.
//! - Rows: time in s from any origin, strictly increasing; accelerations in
//!   m/s² as the accelerometer reads them, gravity included (z ≈ +9.81 at
//!   rest on level track once mounted); speed in km/h, empty where unknown;
//!   latitude and longitude in degrees, empty where there is no fix.
//!
//! Read line by line (numbers only, no quoting), so memory does not grow
//! with the file and every error names its line and column.

use crate::error::InputError;
use crate::io::numeric_csv::printable;
use railmon_firmware::adxl355::Mounting as AxisMounting;
use std::io::{BufRead, Read};
use std::path::{Path, PathBuf};

/// The columns, in their canonical order.
pub const COLUMNS: [&str; 7] = [
    "time_s",
    "ax_m_s2",
    "ay_m_s2",
    "az_m_s2",
    "speed_km_h",
    "lat_deg",
    "lon_deg",
];
const REQUIRED: usize = 5;
/// The largest acceleration a row may hold, m/s² (a guard against units).
pub const MAX_ACCEL_M_S2: f32 = 1.0e4;
/// The longest line read, bytes (a row is under 200).
pub const MAX_LINE_BYTES: usize = 4096;
/// What an over-long line reads as: no row (a NUL starts no number).
const OVERLONG: &str = "\u{0}";
/// The highest speed a row may hold, km/h.
pub const MAX_SPEED_KMH: f64 = crate::limits::SPEED_KMH.max;

/// What the lines before the header say.
#[derive(Debug, Clone)]
pub struct RideMeta {
    /// `# key: value` lines, in order.
    pub metadata: Vec<(String, String)>,
    pub sample_rate_hz: Option<f64>,
    pub mounting: AxisMounting,
    pub vehicle: Option<String>,
    pub sensor: String,
    /// The file has lat/lon columns.
    pub has_fix: bool,
    pub header_line: usize,
}

/// One row: a sample and, where known, the speed and a position fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    pub line: usize,
    pub time_s: f64,
    /// Vehicle axes (the mounting applied), m/s².
    pub accel_m_s2: [f32; 3],
    pub speed_km_h: Option<f64>,
    /// Latitude and longitude, degrees.
    pub fix: Option<(f64, f64)>,
}

/// A row that could not be taken.
#[derive(Debug, Clone, PartialEq)]
pub struct RowError {
    pub error: InputError,
    /// Not a row at all (fields missing, not numbers): what a file whose
    /// writing stopped ends with. A row of numbers that breaks a rule (time
    /// order, a range) is not.
    pub malformed: bool,
}

/// Reads a ride file row by row.
pub struct RideReader {
    path: PathBuf,
    input: Box<dyn BufRead + Send>,
    line: usize,
    text: String,
    /// Index in the row of each of [`COLUMNS`], if present.
    index: [Option<usize>; 7],
    fields: usize,
    pub meta: RideMeta,
    last: Option<(f64, usize)>,
}

impl RideReader {
    /// Opens `path` and reads its metadata and header.
    pub fn open(path: &Path) -> Result<Self, InputError> {
        crate::limits::check_input_file_kind(path)?;
        let file = std::fs::File::open(path)
            .map_err(|e| InputError::new(path, None, None, format!("cannot read: {e}")))?;
        Self::new(path, Box::new(std::io::BufReader::new(file)))
    }

    /// Reads a ride from `input` as if from `path`.
    pub fn new(path: &Path, input: Box<dyn BufRead + Send>) -> Result<Self, InputError> {
        let mut r = Self {
            path: path.to_owned(),
            input,
            line: 0,
            text: String::new(),
            index: [None; 7],
            fields: 0,
            meta: RideMeta {
                metadata: Vec::new(),
                sample_rate_hz: None,
                mounting: AxisMounting::IDENTITY,
                vehicle: None,
                sensor: "bogie1".into(),
                has_fix: false,
                header_line: 0,
            },
            last: None,
        };
        loop {
            if !r.read_line()? {
                return Err(r.error(None, None, "empty file: expected a header naming time_s,ax_m_s2,ay_m_s2,az_m_s2,speed_km_h and rows of numbers".into()));
            }
            let t = r.text.trim().to_owned();
            if t.is_empty() {
                continue;
            }
            if let Some(c) = t.strip_prefix('#') {
                r.metadata_line(c.trim())?;
                continue;
            }
            r.header(&t)?;
            return Ok(r);
        }
    }

    /// The file, for messages.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn error(&self, line: Option<usize>, key: Option<&str>, why: String) -> InputError {
        InputError::new(&self.path, line, key, why)
    }

    /// The next line into `text`; false at the end.
    fn read_line(&mut self) -> Result<bool, InputError> {
        self.text.clear();
        let mut bytes = Vec::new();
        // At most a line's worth: a file with no newlines is not held whole.
        let n = (&mut self.input)
            .take(MAX_LINE_BYTES as u64 + 1)
            .read_until(b'\n', &mut bytes)
            .map_err(|e| self.error(None, None, format!("cannot read: {e}")))?;
        if n == 0 {
            return Ok(false);
        }
        self.line += 1;
        if bytes.len() > MAX_LINE_BYTES {
            // The rest of the line is skipped; the text kept is no row.
            let mut sink = Vec::new();
            loop {
                sink.clear();
                let m = (&mut self.input)
                    .take(MAX_LINE_BYTES as u64)
                    .read_until(b'\n', &mut sink)
                    .map_err(|e| self.error(None, None, format!("cannot read: {e}")))?;
                if m == 0 || sink.last() == Some(&b'\n') {
                    break;
                }
            }
            self.text = OVERLONG.to_owned();
            return Ok(true);
        }
        if self.line == 1 && bytes.starts_with(b"\xEF\xBB\xBF") {
            bytes.drain(..3); // UTF-8 byte order mark
        }
        // Not text: kept as replacement characters, refused as a row.
        self.text = String::from_utf8_lossy(&bytes).into_owned();
        Ok(true)
    }

    fn metadata_line(&mut self, c: &str) -> Result<(), InputError> {
        let Some((k, v)) = c.split_once(':') else {
            return Ok(()); // a comment
        };
        let (k, v) = (k.trim(), v.trim());
        if k.is_empty()
            || !k
                .chars()
                .all(|ch| ch.is_alphanumeric() || "_-.".contains(ch))
        {
            return Ok(());
        }
        let line = Some(self.line);
        match k {
            "sample_rate_hz" => {
                let hz: f64 = v.parse().map_err(|_| {
                    self.error(
                        line,
                        Some(k),
                        format!("'{}' is not a number of Hz", printable(v)),
                    )
                })?;
                self.meta.sample_rate_hz = Some(hz);
            }
            "mounting" => {
                self.meta.mounting = crate::sensor::axes::parse_mounting(v)
                    .map_err(|why| self.error(line, Some(k), why))?;
            }
            "vehicle" => self.meta.vehicle = Some(v.to_owned()),
            "sensor" => {
                if v != "bogie1" {
                    return Err(self.error(
                        line,
                        Some(k),
                        format!(
                            "'{}': the sensor heads railmon knows are: bogie1",
                            printable(v)
                        ),
                    ));
                }
                self.meta.sensor = v.to_owned();
            }
            _ => {}
        }
        self.meta.metadata.push((k.to_owned(), v.to_owned()));
        Ok(())
    }

    fn header(&mut self, t: &str) -> Result<(), InputError> {
        let line = Some(self.line);
        self.meta.header_line = self.line;
        let names: Vec<&str> = t.split(',').map(str::trim).collect();
        for (i, name) in names.iter().enumerate() {
            let Some(c) = COLUMNS.iter().position(|c| c == name) else {
                let hint = match *name {
                    "time" | "t" | "ax" | "ay" | "az" | "speed" | "lat" | "lon" => {
                        " (units are part of the names: time_s, ax_m_s2, speed_km_h, ...)"
                    }
                    _ => "",
                };
                return Err(self.error(
                    line,
                    None,
                    format!(
                        "unknown column '{}'{hint}; the columns are {}",
                        printable(name),
                        COLUMNS.join(", ")
                    ),
                ));
            };
            if self.index[c].replace(i).is_some() {
                return Err(self.error(line, Some(name), "column named twice".into()));
            }
        }
        if let Some(c) = (0..REQUIRED).find(|&c| self.index[c].is_none()) {
            return Err(self.error(
                line,
                None,
                format!(
                    "no '{}' column: a ride needs {}",
                    COLUMNS[c],
                    COLUMNS[..REQUIRED].join(", ")
                ),
            ));
        }
        match (self.index[5], self.index[6]) {
            (Some(_), Some(_)) => self.meta.has_fix = true,
            (None, None) => {}
            _ => return Err(self.error(line, None, "lat_deg and lon_deg come together".into())),
        }
        self.fields = names.len();
        Ok(())
    }

    /// The next row, checked, or `None` at the end of the file.
    pub fn next_row(&mut self) -> Result<Option<Row>, RowError> {
        loop {
            if !self.read_line().map_err(invalid)? {
                return Ok(None);
            }
            let t = self.text.trim();
            if t.is_empty() || t.starts_with('#') {
                continue;
            }
            let row = self.parse_row(t.to_owned())?;
            if let Some((prev, prev_line)) = self.last {
                let why = if row.time_s == prev {
                    format!(
                        "{} s again (line {prev_line}): a duplicated row",
                        row.time_s
                    )
                } else if row.time_s < prev {
                    format!(
                        "{} s is before line {prev_line}'s {prev} s: time must increase",
                        row.time_s
                    )
                } else {
                    String::new()
                };
                if !why.is_empty() {
                    return Err(invalid(self.error(Some(row.line), Some("time_s"), why)));
                }
            }
            self.last = Some((row.time_s, row.line));
            return Ok(Some(row));
        }
    }

    /// Whether nothing after the current line is a row (the tail of a file
    /// whose writing stopped): reads to the end.
    pub fn rest_is_corrupt(&mut self) -> Result<bool, InputError> {
        let mut corrupt = true;
        while self.read_line()? {
            let t = self.text.trim().to_owned();
            if !(t.is_empty() || t.starts_with('#')) && self.parse_row(t).is_ok() {
                corrupt = false;
            }
        }
        Ok(corrupt)
    }

    fn parse_row(&self, t: String) -> Result<Row, RowError> {
        let line = Some(self.line);
        if t == OVERLONG {
            return Err(malformed(self.error(
                line,
                None,
                format!("a line of over {MAX_LINE_BYTES} bytes: not a row"),
            )));
        }
        let fields: Vec<&str> = t.split(',').map(str::trim).collect();
        if fields.len() != self.fields {
            return Err(malformed(self.error(
                line,
                None,
                format!(
                    "{} fields where the header (line {}) has {}",
                    fields.len(),
                    self.meta.header_line,
                    self.fields
                ),
            )));
        }
        let field = |c: usize| self.index[c].map_or("", |i| fields[i]);
        let bad = |c: usize, why: String| self.error(line, Some(COLUMNS[c]), why);
        let not_a_number = |c: usize, text: &str| {
            malformed(bad(
                c,
                format!("'{}' is not a finite number", printable(text)),
            ))
        };
        let number = |c: usize| -> Result<Option<f64>, RowError> {
            let text = field(c);
            if text.is_empty() {
                return Ok(None);
            }
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(Some(v)),
                _ => Err(not_a_number(c, text)),
            }
        };
        let time_s = number(0)?.ok_or_else(|| malformed(bad(0, "empty".into())))?;
        let mut raw = [0.0f32; 3];
        for (k, a) in raw.iter_mut().enumerate() {
            let text = field(1 + k);
            // f32, as the monitor takes them: parsed once, exactly rounded.
            *a = match text.parse::<f32>() {
                Ok(v) if v.is_finite() && v.abs() <= MAX_ACCEL_M_S2 => v,
                Ok(v) if v.is_finite() => {
                    return Err(invalid(bad(
                        1 + k,
                        format!(
                        "{v} m/s² is over {MAX_ACCEL_M_S2} m/s² (values are m/s²; other units?)"
                    ),
                    )))
                }
                _ => return Err(not_a_number(1 + k, text)),
            };
        }
        let speed_km_h = number(4)?;
        if let Some(v) = speed_km_h.filter(|v| !(0.0..=MAX_SPEED_KMH).contains(v)) {
            return Err(invalid(bad(
                4,
                format!("{v} km/h is outside 0 to {MAX_SPEED_KMH} km/h"),
            )));
        }
        let fix = match (number(5)?, number(6)?) {
            (Some(lat), _) if !(-90.0..=90.0).contains(&lat) => {
                return Err(invalid(bad(5, format!("{lat}° is not a latitude"))))
            }
            (_, Some(lon)) if !(-180.0..=180.0).contains(&lon) => {
                return Err(invalid(bad(6, format!("{lon}° is not a longitude"))))
            }
            (Some(lat), Some(lon)) => Some((lat, lon)),
            (None, None) => None,
            _ => {
                return Err(invalid(bad(
                    5,
                    "a fix needs both lat_deg and lon_deg".into(),
                )))
            }
        };
        let map = self.meta.mounting.map();
        let accel_m_s2 = map.map(|s| raw[s.axis().index()] * s.sign() as f32);
        Ok(Row {
            line: self.line,
            time_s,
            accel_m_s2,
            speed_km_h,
            fix,
        })
    }
}

/// Not a row at all.
fn malformed(error: InputError) -> RowError {
    RowError {
        error,
        malformed: true,
    }
}

/// A row that breaks a rule.
fn invalid(error: InputError) -> RowError {
    RowError {
        error,
        malformed: false,
    }
}

/// Writes a ride file row by row (`railmon monitor --export-ride`): each
/// value printed so that it reads back exactly.
pub struct RideWriter<W: std::io::Write> {
    out: W,
}

impl<W: std::io::Write> RideWriter<W> {
    /// Writes the metadata and the header.
    pub fn new(
        mut out: W,
        sample_rate_hz: f64,
        vehicle: &str,
        comment: &str,
    ) -> std::io::Result<Self> {
        writeln!(out, "# {comment}")?;
        writeln!(out, "# sample_rate_hz: {sample_rate_hz}")?;
        writeln!(out, "# mounting: +x,+y,+z")?;
        writeln!(out, "# vehicle: {vehicle}")?;
        writeln!(out, "# sensor: bogie1")?;
        writeln!(out, "{}", COLUMNS[..REQUIRED].join(","))?;
        Ok(Self { out })
    }

    /// One sample; `speed_m_s` `None` where unknown.
    pub fn row(
        &mut self,
        time_s: f64,
        accel_m_s2: [f32; 3],
        speed_m_s: Option<f32>,
    ) -> std::io::Result<()> {
        let [x, y, z] = accel_m_s2;
        write!(self.out, "{time_s},{x},{y},{z},")?;
        if let Some(v) = speed_m_s {
            // km/h that give back the same f32 m/s.
            write!(self.out, "{}", f64::from(v) * 3.6)?;
        }
        writeln!(self.out)
    }

    pub fn into_inner(self) -> W {
        self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reader(text: &str) -> Result<RideReader, InputError> {
        RideReader::new(
            Path::new("r.csv"),
            Box::new(std::io::Cursor::new(text.as_bytes().to_vec())),
        )
    }

    fn rows(text: &str) -> Result<Vec<Row>, InputError> {
        let mut r = reader(text)?;
        let mut v = Vec::new();
        while let Some(row) = r.next_row().map_err(|e| e.error)? {
            v.push(row);
        }
        Ok(v)
    }

    const HEAD: &str =
        "# sample_rate_hz: 1000\n# vehicle: aalrt\ntime_s,ax_m_s2,ay_m_s2,az_m_s2,speed_km_h\n";

    #[test]
    fn a_ride_reads_with_its_metadata_and_empty_speeds() {
        let text = format!("{HEAD}0,0.1,-0.2,9.81,40\n# a note\n0.001,0.1,-0.2,9.8,\n");
        let mut r = reader(&text).unwrap();
        assert_eq!(r.meta.sample_rate_hz, Some(1000.0));
        assert_eq!(r.meta.vehicle.as_deref(), Some("aalrt"));
        assert_eq!(r.meta.header_line, 3);
        let a = r.next_row().unwrap().unwrap();
        assert_eq!(
            (a.line, a.accel_m_s2, a.speed_km_h),
            (4, [0.1, -0.2, 9.81], Some(40.0))
        );
        let b = r.next_row().unwrap().unwrap();
        assert_eq!((b.line, b.speed_km_h), (6, None));
        assert!(r.next_row().unwrap().is_none());
    }

    #[test]
    fn the_mounting_maps_sensor_axes_to_vehicle_axes() {
        let text =
            "# mounting: -y,+x,+z\ntime_s,ax_m_s2,ay_m_s2,az_m_s2,speed_km_h\n0,1,2,9.8,10\n";
        assert_eq!(rows(text).unwrap()[0].accel_m_s2, [-2.0, 1.0, 9.8]);
    }

    #[test]
    fn bad_rows_name_their_line_and_column() {
        for (body, want) in [
            (
                "0,0,0,9.8,40\n0,0,0,9.8,40\n",
                "r.csv:5: time_s: 0 s again (line 4): a duplicated row",
            ),
            (
                "1,0,0,9.8,40\n0.5,0,0,9.8,40\n",
                "r.csv:5: time_s: 0.5 s is before line 4's 1 s",
            ),
            (
                "0,NaN,0,9.8,40\n",
                "r.csv:4: ax_m_s2: 'NaN' is not a finite number",
            ),
            (
                "0,0,0,9800000,40\n",
                "r.csv:4: az_m_s2: 9800000 m/s² is over",
            ),
            (
                "0,0,0,9.8\n",
                "r.csv:4: 4 fields where the header (line 3) has 5",
            ),
            (
                "0,0,0,9.8,900\n",
                "r.csv:4: speed_km_h: 900 km/h is outside",
            ),
        ] {
            let e = rows(&format!("{HEAD}{body}")).unwrap_err().to_string();
            assert!(e.starts_with(want), "{e}");
        }
    }

    #[test]
    fn bad_headers_are_named() {
        for (text, want) in [
            ("", "r.csv: empty file"),
            (
                "time,ax,ay,az,speed\n",
                "r.csv:1: unknown column 'time' (units are part of the names",
            ),
            (
                "time_s,ax_m_s2,ay_m_s2,az_m_s2\n",
                "r.csv:1: no 'speed_km_h' column",
            ),
            (
                "time_s,ax_m_s2,ay_m_s2,az_m_s2,speed_km_h,lat_deg\n",
                "r.csv:1: lat_deg and lon_deg come together",
            ),
            (
                "# mounting: +x,+x,+z\ntime_s\n",
                "r.csv:1: mounting: '+x,+x,+z' reads sensor axis",
            ),
            ("# sensor: roof\ntime_s\n", "r.csv:1: sensor: 'roof'"),
        ] {
            let e = reader(text).err().unwrap().to_string();
            assert!(e.starts_with(want), "{e}");
        }
    }

    #[test]
    fn a_corrupt_tail_is_told_from_a_bad_row_in_the_middle() {
        let mut r = reader(&format!(
            "{HEAD}0,0,0,9.8,40\n0.001,0,0,9.8,40\n0.002,0,0,\x00\x00"
        ))
        .unwrap();
        r.next_row().unwrap();
        r.next_row().unwrap();
        assert!(r.next_row().is_err());
        assert!(r.rest_is_corrupt().unwrap());
        let mut r = reader(&format!(
            "{HEAD}0,0,0,9.8,40\n0.001,x,0,9.8,40\n0.002,0,0,9.8,40\n"
        ))
        .unwrap();
        r.next_row().unwrap();
        assert!(r.next_row().is_err());
        assert!(!r.rest_is_corrupt().unwrap());
    }

    #[test]
    fn a_line_without_an_end_is_not_held_whole() {
        let long = "1".repeat(20 * MAX_LINE_BYTES);
        let e = rows(&format!("{HEAD}0,0,0,9.8,40\n{long}\n0.001,0,0,9.8,40\n")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "r.csv:5: a line of over 4096 bytes: not a row"
        );
    }

    #[test]
    fn what_the_writer_writes_reads_back_exactly() {
        let mut w = RideWriter::new(Vec::new(), 1000.0, "aalrt", "test").unwrap();
        let samples = [
            (0.001f64, [0.1f32, -1.0e-7, 9.806_65], Some(11.111_111f32)),
            (0.002, [f32::MIN_POSITIVE, 3.0e-3, 9.9], None),
            (1234.567, [-0.333_333_34, 0.0, 10.0], Some(19.444_445)),
        ];
        for (t, a, v) in samples {
            w.row(t, a, v).unwrap();
        }
        let text = String::from_utf8(w.into_inner()).unwrap();
        let back = rows(&text).unwrap();
        for ((t, a, v), r) in samples.iter().zip(&back) {
            assert_eq!(r.time_s, *t);
            assert_eq!(r.accel_m_s2, *a);
            assert_eq!(r.speed_km_h.map(|k| (k / 3.6) as f32), *v);
        }
    }
}
