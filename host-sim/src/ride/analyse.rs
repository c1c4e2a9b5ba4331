//! The core monitor on a measured ride: the samples of a ride file (or a
//! board recording) go through the same [`Monitor`] the board runs, as the
//! board would give them — a missing sample is a tick of the sampling timer
//! with nothing to read (`poll`), so a gap is bridged or reset exactly as on
//! the board. Streaming: memory is the monitor's estimates (one per
//! observer step) and its events, whatever the ride's length.

use super::ride_csv::{RideReader, Row};
use crate::error::{Failure, InputError};
use crate::evaluation::closed_loop::Point;
use crate::io::progress::Progress;
use crate::vehicle::Vehicle;
use railmon_core::messages::event::Event;
use railmon_core::messages::sample::{Sample, Validity};
use railmon_core::monitor::{Counters, Monitor, MonitorConfig, MonitorDesign};
use railmon_core::units::GRAVITY;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The sample rates a ride may have, Hz (the design is made for the
/// file's own rate).
pub const RATE_HZ: crate::limits::Range = crate::limits::Range::new(200.0, 4000.0, "Hz");
/// Time steps more than this many sample periods long are a gap.
pub const GAP_PERIODS: f64 = 1.5;
/// How much of a gap the board's timer is ticked through, s: the monitor
/// has reset for a blind stretch long before.
pub const GAP_TICKS_S: f64 = 30.0;
/// How far a stated rate and the time stamps' may differ.
const RATE_TOLERANCE: f64 = 0.01;
/// Rows the rate is found from when the file does not state it.
const RATE_ROWS: usize = 101;
/// The vertical reading averaged over the first second must be gravity
/// within this, m/s² (a tilted, inverted or mis-scaled sensor is not).
const GRAVITY_TOLERANCE_M_S2: f64 = 1.5;

/// The vehicle the monitor is designed for: given on the command line, or
/// the file's `# vehicle:` (a preset's name, or a vehicle file's path
/// relative to the ride file).
#[derive(Debug, Clone, Default)]
pub struct VehicleOption {
    pub preset: Option<String>,
    pub vehicle: Option<PathBuf>,
}

/// Time stamps further apart than [`GAP_PERIODS`] sample periods.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Gaps {
    pub count: usize,
    /// Samples missing in all, and in the longest gap.
    pub samples_missing: u64,
    pub longest_s: f64,
    /// The first few: (line of the row after the gap, time before it, s,
    /// its length, s).
    pub first: Vec<(usize, f64, f64)>,
}

/// Where the analysis stopped before the file's end: a tail that is no
/// longer rows (writing stopped mid-line, a power loss).
#[derive(Debug, Clone, Serialize)]
pub struct Stopped {
    pub line: usize,
    pub why: String,
}

/// A ride, analysed.
pub struct AnalysedRide {
    pub path: PathBuf,
    pub vehicle: String,
    pub sample_rate_hz: f64,
    pub observer_rate_hz: f64,
    pub metadata: Vec<(String, String)>,
    pub points: Vec<Point>,
    pub events: Vec<Event>,
    pub samples: usize,
    pub first_time_s: f64,
    pub last_time_s: f64,
    pub gaps: Gaps,
    pub speed_unknown_samples: usize,
    pub stopped: Option<Stopped>,
    pub counters: Counters,
    pub suspension_scored_m: f32,
    /// The train's motion every [`MOTION_STEP_S`]: time, the monitor's
    /// odometry and the speed (what placing on the line runs on).
    pub motion: Vec<(f64, f64, f32)>,
    /// The rows' position fixes (time, lat, lon), one per
    /// [`MOTION_STEP_S`] at most.
    pub fixes: Vec<(f64, f64, f64)>,
}

/// How often the motion is kept, s (a stop lasts seconds).
pub const MOTION_STEP_S: f64 = 0.5;

/// Analyses the ride file at `path`.
pub fn analyse(
    path: &Path,
    vehicle: &VehicleOption,
    progress: bool,
) -> Result<AnalysedRide, Failure> {
    if path.extension().is_some_and(|x| x == "rmrec") {
        return analyse_recording(path, vehicle, progress);
    }
    let mut reader = RideReader::open(path)?;
    let vehicle = choose_vehicle(path, &reader, vehicle)?;
    // The first rows, for the rate when the file does not state it.
    let mut head: Vec<Row> = Vec::with_capacity(RATE_ROWS);
    let mut tail_error = None;
    while head.len() < RATE_ROWS {
        match reader.next_row() {
            Ok(Some(r)) => head.push(r),
            Ok(None) => break,
            // A row that breaks a rule is refused now; one that is not a
            // row may be the file's tail (seen below).
            Err(e) if !e.malformed => return Err(e.error.into()),
            Err(e) => {
                tail_error = Some(e);
                break;
            }
        }
    }
    let fs = sample_rate(path, &reader, &head)?;
    let design = MonitorDesign::new(&MonitorConfig::new(vehicle.params, fs))
        .map_err(|e| design_error(path, &vehicle, e))?;
    let mut monitor =
        Monitor::new(&design).map_err(|e| Failure::Other(format!("the monitor: {e}")))?;
    let size = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    // About 40 bytes a row: the bar counts rows.
    let bar = Progress::with("analyse", size / 40, progress && size > 8_000_000);
    let mut run = Run::new(&mut monitor, fs, reader.meta.header_line);
    let mut stopped = None;
    for row in head {
        run.push(path, &row)?;
    }
    loop {
        let row = match tail_error.take() {
            Some(e) => Err(e),
            None => reader.next_row(),
        };
        match row {
            Ok(Some(row)) => {
                run.push(path, &row)?;
                bar.at(run.samples as u64);
            }
            Ok(None) => break,
            Err(e) => {
                // Not a row, and no row after it: the file's writing
                // stopped there, analysed up to it. Anything else is bad
                // input.
                if e.malformed && run.samples > 0 && reader.rest_is_corrupt()? {
                    stopped = Some(Stopped {
                        line: e.error.line.unwrap_or(0),
                        why: e.error.to_string(),
                    });
                    break;
                }
                return Err(e.error.into());
            }
        }
    }
    drop(bar);
    run.finish(
        path,
        &vehicle.name,
        &design,
        reader.meta.metadata.clone(),
        stopped,
    )
}

/// Refuses a recording the board could not have made: no records, a time
/// that is not finite or does not increase, a speed (where known) that is
/// not finite or outside 0 to [`crate::limits::SPEED_KMH`]'s top. The error
/// names the record (1-based).
pub fn check_records(
    path: &Path,
    recording: &railmon_firmware::replay::recording::Recording,
) -> Result<(), InputError> {
    if recording.is_empty() {
        return Err(InputError::new(
            path,
            None,
            None,
            "no records: nothing to replay",
        ));
    }
    let top = crate::limits::SPEED_KMH.max / 3.6;
    let mut prev = f64::NEG_INFINITY;
    for (i, r) in recording.iter().enumerate() {
        let bad = |key, why: String| {
            InputError::new(path, None, Some(key), format!("record {}: {why}", i + 1))
        };
        if !(r.time_s.is_finite() && r.time_s > prev) {
            return Err(bad(
                "time_s",
                format!("{} s after {prev} s: time must increase", r.time_s),
            ));
        }
        let v = r.speed_m_s;
        let believable = v.is_finite() && (0.0..=top as f32).contains(&v);
        if !(r.speed_unknown || believable) {
            return Err(bad("speed_m_s", format!("{v} m/s is not a tram's speed")));
        }
        prev = r.time_s;
    }
    Ok(())
}

/// Analyses a board recording (`railmon record`, `.rmrec`): its samples as
/// the board's driver gave them, through the board's own monitor design
/// (or one for `vehicle`, if given), as `railmon replay` runs them.
fn analyse_recording(
    path: &Path,
    vehicle: &VehicleOption,
    progress: bool,
) -> Result<AnalysedRide, Failure> {
    use railmon_firmware::board::config as board;
    use railmon_firmware::replay::recording::Recording;
    crate::limits::check_input_file(path)?;
    let bytes = std::fs::read(path)
        .map_err(|e| InputError::new(path, None, None, format!("cannot read: {e}")))?;
    let recording =
        Recording::parse(&bytes).map_err(|e| InputError::new(path, None, None, e.to_string()))?;
    let header = *recording.header();
    board::check_recording(&header)
        .map_err(|e| InputError::new(path, None, Some("header"), e.to_string()))?;
    check_records(path, &recording)?;
    let mut config = board::monitor_config();
    let mut name = railmon_core::vehicle::presets::AALRT.name.to_owned();
    if vehicle.preset.is_some() || vehicle.vehicle.is_some() {
        let v = Vehicle::choose(vehicle.preset.as_deref(), vehicle.vehicle.as_ref())?;
        config.params = v.params;
        name = v.name;
    }
    let design = MonitorDesign::new(&config)
        .map_err(|e| Failure::Other(format!("{}: the monitor's design: {e}", path.display())))?;
    let mut monitor =
        Monitor::new(&design).map_err(|e| Failure::Other(format!("the monitor: {e}")))?;
    let bar = Progress::with("analyse", u64::from(recording.len()), progress);
    let mut run = Run::new(&mut monitor, config.sample_rate_hz, 0);
    for (i, record) in recording.iter().enumerate() {
        run.push_sample(path, i + 1, &record.sample(&header))?;
        bar.at(i as u64);
    }
    drop(bar);
    let metadata = vec![("recording_seed".to_owned(), header.seed.to_string())];
    run.finish(path, &name, &design, metadata, None)
}

/// Why the monitor cannot be designed: a vehicle value is the vehicle's
/// (file, line, key; exit 2), anything else the ride's.
fn design_error(path: &Path, vehicle: &Vehicle, e: railmon_core::monitor::ConfigError) -> Failure {
    match e {
        railmon_core::monitor::ConfigError::Param(p) => vehicle.param_error(&p),
        other => Failure::Other(format!("{}: the monitor's design: {other}", path.display())),
    }
}

fn choose_vehicle(
    path: &Path,
    reader: &RideReader,
    opt: &VehicleOption,
) -> Result<Vehicle, Failure> {
    if opt.preset.is_some() || opt.vehicle.is_some() {
        return Ok(Vehicle::choose(
            opt.preset.as_deref(),
            opt.vehicle.as_ref(),
        )?);
    }
    let Some(named) = &reader.meta.vehicle else {
        return Err(InputError::new(
            path,
            None,
            Some("vehicle"),
            "no '# vehicle:' line: name the vehicle there (a preset, or a vehicle file) or give --preset or --vehicle",
        )
        .into());
    };
    if railmon_core::vehicle::presets::ALL
        .iter()
        .any(|p| p.name == named)
    {
        return Ok(Vehicle::choose(Some(named), None)?);
    }
    let file = path.parent().unwrap_or(Path::new(".")).join(named);
    Ok(Vehicle::choose(None, Some(&file))?)
}

/// The stated rate, checked against the time stamps, or the time stamps'
/// (median step of the first rows).
fn sample_rate(path: &Path, reader: &RideReader, head: &[Row]) -> Result<f64, InputError> {
    let mut steps: Vec<f64> = head.windows(2).map(|w| w[1].time_s - w[0].time_s).collect();
    steps.sort_by(f64::total_cmp);
    // A whole number of Hz where the stamps' rounding is all that is off.
    let measured = steps.get(steps.len() / 2).map(|dt| {
        let hz = 1.0 / dt;
        if (hz - hz.round()).abs() < 1e-9 * hz {
            hz.round()
        } else {
            hz
        }
    });
    let line = Some(reader.meta.header_line);
    let rate = match (reader.meta.sample_rate_hz, measured) {
        (Some(stated), Some(m)) if (m / stated - 1.0).abs() > RATE_TOLERANCE => {
            return Err(InputError::new(
                path,
                line,
                Some("sample_rate_hz"),
                format!("{stated} Hz stated, but the time stamps are {m:.3} Hz apart (time in s?)"),
            ))
        }
        (Some(stated), _) => stated,
        (None, Some(m)) => m,
        (None, None) => {
            return Err(InputError::new(
                path,
                None,
                None,
                "fewer than two rows and no '# sample_rate_hz:' line: no rate to analyse at",
            ))
        }
    };
    RATE_HZ.check(rate).map_err(|why| {
        InputError::new(
            path,
            line,
            Some("sample_rate_hz"),
            format!("{why} (the monitor's range)"),
        )
    })
}

/// The monitor fed row by row.
struct Run<'m, 'd> {
    monitor: &'m mut Monitor<'d>,
    period: f64,
    points: Vec<Point>,
    events: Vec<Event>,
    samples: usize,
    first: Option<f64>,
    last: Option<f64>,
    gaps: Gaps,
    speed_m_s: f32,
    speed_unknown: usize,
    /// Sum of z over the first second, and its count.
    gravity: (f64, usize),
    header_line: usize,
    motion: Vec<(f64, f64, f32)>,
    fixes: Vec<(f64, f64, f64)>,
}

impl<'m, 'd> Run<'m, 'd> {
    fn new(monitor: &'m mut Monitor<'d>, sample_rate_hz: f64, header_line: usize) -> Self {
        Self {
            monitor,
            period: 1.0 / sample_rate_hz,
            points: Vec::new(),
            events: Vec::new(),
            samples: 0,
            first: None,
            last: None,
            gaps: Gaps::default(),
            speed_m_s: 0.0,
            speed_unknown: 0,
            gravity: (0.0, 0),
            header_line,
            motion: Vec::new(),
            fixes: Vec::new(),
        }
    }

    /// The end of the ride: the monitor finishes (the zero-phase D1 held
    /// for its far end is reported).
    fn finish(
        mut self,
        path: &Path,
        vehicle: &str,
        design: &MonitorDesign,
        metadata: Vec<(String, String)>,
        stopped: Option<Stopped>,
    ) -> Result<AnalysedRide, Failure> {
        self.check_gravity(path)?;
        let (Some(first), Some(last)) = (self.first, self.last) else {
            return Err(InputError::new(path, None, None, "no rows of data").into());
        };
        // Under its settling and one comfort interval nothing is judged:
        // every figure would be empty (exit 0 on nothing).
        let need_s = railmon_core::monitor::RESETTLE_S + design.config.comfort_interval_s;
        if last - first < need_s {
            return Err(InputError::new(
                path,
                None,
                None,
                format!(
                    "a ride of {:.2} s is too short to analyse: the monitor needs {need_s} s (its settling, then one comfort interval)",
                    last - first
                ),
            )
            .into());
        }
        let observer_rate_hz = design.observer_rate_hz;
        while self.monitor.finish(last) {
            self.drain();
        }
        self.drain();
        Ok(AnalysedRide {
            path: path.to_owned(),
            vehicle: vehicle.to_owned(),
            sample_rate_hz: 1.0 / self.period,
            observer_rate_hz,
            metadata,
            counters: self.monitor.counters(),
            suspension_scored_m: self.monitor.suspension_scored_m(),
            points: self.points,
            events: self.events,
            samples: self.samples,
            first_time_s: first,
            last_time_s: last,
            gaps: self.gaps,
            speed_unknown_samples: self.speed_unknown,
            stopped,
            motion: self.motion,
            fixes: self.fixes,
        })
    }

    /// A row of a ride file: the speed held where it is unknown.
    fn push(&mut self, path: &Path, row: &Row) -> Result<(), Failure> {
        if let Some((lat, lon)) = row.fix {
            if self
                .fixes
                .last()
                .is_none_or(|f| row.time_s - f.0 >= MOTION_STEP_S)
            {
                self.fixes.push((row.time_s, lat, lon));
            }
        }
        if let Some(v) = row.speed_km_h {
            self.speed_m_s = (v / 3.6) as f32;
        }
        let sample = Sample {
            time_s: row.time_s,
            accel_m_s2: row.accel_m_s2,
            speed_m_s: self.speed_m_s,
            validity: Validity {
                speed_unknown: row.speed_km_h.is_none(),
                ..Validity::OK
            },
            carbody_z_m_s2: None,
        };
        self.push_sample(path, row.line, &sample)
    }

    /// One sample (from `line`, or a recording's record number), after the
    /// board's timer has ticked through any gap before it.
    fn push_sample(&mut self, path: &Path, line: usize, sample: &Sample) -> Result<(), Failure> {
        let t = sample.time_s;
        self.first.get_or_insert(t);
        if let Some(prev) = self.last {
            let dt = t - prev;
            if dt > crate::limits::DURATION_S.max {
                return Err(InputError::new(
                    path,
                    Some(line),
                    Some("time_s"),
                    format!(
                        "{} s after the row before: a gap longer than a day (time in other units?)",
                        crate::limits::shown(dt)
                    ),
                )
                .into());
            }
            if dt > GAP_PERIODS * self.period {
                // The board's timer ticks through the gap and finds nothing,
                // on the sampling grid from the first sample.
                let missing = ((dt / self.period).round() as u64).saturating_sub(1).max(1);
                let first = self.first.unwrap_or(prev);
                let k = ((prev - first) / self.period).round() as u64;
                // The board has reset long before the end of a long gap: its
                // first GAP_TICKS_S are ticked, the rest is time.
                let ticks = missing.min((GAP_TICKS_S / self.period) as u64);
                for j in 1..=ticks {
                    self.monitor.poll(first + (k + j) as f64 * self.period);
                    self.drain();
                }
                let g = &mut self.gaps;
                g.count += 1;
                g.samples_missing += missing;
                g.longest_s = g.longest_s.max(dt);
                if g.first.len() < 10 {
                    g.first.push((line, prev, dt));
                }
            }
        }
        self.last = Some(t);
        if sample.validity.speed_unknown {
            self.speed_unknown += 1;
        }
        if t - self.first.unwrap_or(t) < 1.0 {
            self.gravity.0 += f64::from(sample.accel_m_s2[2]);
            self.gravity.1 += 1;
        } else {
            self.check_gravity(path)?;
        }
        self.samples += 1;
        let estimated = self.monitor.push(sample).estimated;
        if self.motion.last().is_none_or(|m| t - m.0 >= MOTION_STEP_S) {
            self.motion
                .push((t, self.monitor.distance_m(), sample.speed_m_s));
        }
        if estimated {
            self.points.push(Point::new(self.monitor.estimate(), None));
        }
        self.drain();
        Ok(())
    }

    fn drain(&mut self) {
        while let Some(e) = self.monitor.pop_event() {
            self.events.push(e);
        }
    }

    /// Refuses a ride whose vertical axis does not read gravity over its
    /// first second (once; the count is cleared after).
    fn check_gravity(&mut self, path: &Path) -> Result<(), InputError> {
        let (sum, n) = std::mem::take(&mut self.gravity);
        if n == 0 {
            return Ok(());
        }
        let mean = sum / n as f64;
        if (mean - GRAVITY).abs() > GRAVITY_TOLERANCE_M_S2 {
            let hint = if (mean - 1.0).abs() < 0.2 {
                "values in g? they must be m/s²"
            } else if (mean + GRAVITY).abs() < GRAVITY_TOLERANCE_M_S2 {
                "the sensor reads upside down: give '# mounting:' (e.g. +x,-y,-z)"
            } else if mean.abs() < 1.0 {
                "gravity removed? the accelerometer's reading includes it; or z is another axis: give '# mounting:'"
            } else {
                "wrong units, or z is another axis: give '# mounting:'"
            };
            return Err(InputError::new(
                path,
                Some(self.header_line),
                Some("az_m_s2"),
                format!(
                    "averages {mean:.3} m/s² over the first second where the vertical axis reads gravity, {GRAVITY} m/s² ({hint})"
                ),
            ));
        }
        Ok(())
    }
}
