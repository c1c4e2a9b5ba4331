//! The board's loop, written once for every board and for the host:
//!
//! - [`Reporter`]: sample in, frame bodies out. It runs the core monitor and
//!   turns what it raises into telemetry: each event, and a status report
//!   every [`STATUS_EVERY_SAMPLES`] samples. Given its line
//!   ([`Reporter::set_line`]) it places each event at its chainage and sends
//!   its position with each status. The host's `railmon replay` drives the
//!   very same type, so the firmware and the host emit the same frames from
//!   the same samples.
//! - [`SensorLoop`]: one step of the board: read what the ADXL355's FIFO
//!   holds through its driver (up to its 32 sets: a step that takes longer
//!   than a sample period loses nothing while the FIFO has room), stamp each
//!   sample with time and speed, hand them to the reporter in order, feed
//!   the watchdog. A FIFO overrun (samples lost) is a `missing_samples`
//!   sensor fault. A bus error, a data timeout or a frame that cannot
//!   be a reading becomes a `sensor_fault` event (once per outage), then
//!   bounded retries and a recovery of the sensor (set up again when it lost
//!   its set-up, [`Adxl355::recover`]); nothing in a
//!   step panics, and every step ends by feeding the watchdog.
//!
//! What the driver reads becomes a [`Sample`] through [`sample_of`], which
//! `recording::Record::sample` uses as well.

use embedded_hal::delay::DelayNs;
use embedded_hal::spi::SpiDevice;
use railmon_core::line::Locator;
use railmon_core::messages::event::{Event, EventKind, SensorFaultKind};
use railmon_core::messages::frame::{FrameBody, Location, Position, Status, SuspensionStatus};
use railmon_core::messages::sample::{Sample, Validity};
use railmon_core::monitor::{Checked, ConfigError, Monitor, MonitorDesign};

use crate::adxl355::{Acceleration, Adxl355, Adxl355Error, Config, RawSample};
use crate::board::line::BoardLine;

/// Samples between two status frames (1 s at the board's 1 kHz).
pub const STATUS_EVERY_SAMPLES: u32 = 1000;

/// Consecutive failed reads after which the sensor is recovered (set up
/// again by [`Adxl355::recover`] if it lost its set-up; and
/// again after as many more while it keeps failing). At 1 kHz, 3 reads is
/// 3 ms: long enough to ride over one disturbed transaction, short enough
/// that a sensor that lost its configuration (a brown-out resets the
/// ADXL355 to standby) is back within a few samples.
pub const RETRIES_BEFORE_REINIT: u32 = 3;

/// Time and speed of the sample just read.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stamp {
    /// Sample time, s.
    pub time_s: f64,
    /// Train speed, m/s (NaN or anything when unknown).
    pub speed_m_s: f32,
    pub speed_unknown: bool,
}

/// Where a board's samples get their time and speed: a timer and the
/// speed input on hardware, the recording's own stamps in a replay.
pub trait StampSource {
    /// The stamp of a sample the driver has just read from the FIFO: `age`
    /// is how many samples newer than it the same read brought (0: the
    /// newest, converted about now).
    fn stamp(&mut self, age: u32) -> Stamp;
}

/// Sets the loop reads from the FIFO in one step at most: all it holds.
pub const FIFO_SETS: usize = 32;

/// The board's watchdog: the loop feeds it once per step.
pub trait Watchdog {
    fn feed(&mut self);
}

/// No watchdog (host runs and tests).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoWatchdog;

impl Watchdog for NoWatchdog {
    fn feed(&mut self) {}
}

/// `raw` as the monitor's sample: converted by the driver's arithmetic to
/// m/s² in the vehicle's axes, saturated when an axis is within
/// `config.saturation_lsb` of full scale.
pub fn sample_of(raw: &RawSample, config: &Config, stamp: Stamp) -> Sample {
    let a = Acceleration::from_raw(raw, config.range, &config.mounting);
    Sample {
        time_s: stamp.time_s,
        accel_m_s2: [a.x, a.y, a.z],
        speed_m_s: stamp.speed_m_s,
        validity: Validity {
            saturated: !raw.saturated_axes(config.saturation_lsb).is_empty(),
            missing: false,
            speed_unknown: stamp.speed_unknown,
        },
        // (The board reads its bogie-frame head alone so far.)
        carbody_z_m_s2: None,
    }
}

/// The carbody-floor head's vertical reading of `raw`, m/s² (gravity
/// included, z up once `config.mounting` is applied), by the driver's
/// arithmetic as [`sample_of`]; `None` when an axis is within
/// `config.saturation_lsb` of full scale (a clipped reading is no
/// measurement of the floor).
pub fn carbody_z(raw: &RawSample, config: &Config) -> Option<f32> {
    let a = Acceleration::from_raw(raw, config.range, &config.mounting);
    raw.saturated_axes(config.saturation_lsb)
        .is_empty()
        .then_some(a.z)
}

/// The core monitor with its telemetry: see the [module docs](self).
pub struct Reporter<'d> {
    monitor: Monitor<'d>,
    samples: u32,
    events: u32,
    sensor_faults: u32,
    last: Stamp,
    /// Where on its line the board is, when it knows its line.
    locator: Option<Locator<'d>>,
}

impl<'d> Reporter<'d> {
    /// A reporter running `design`; the monitor's start-up event is handed
    /// out with the first sample's frames.
    pub fn new(design: &'d MonitorDesign) -> Result<Self, ConfigError> {
        Ok(Self::from_checked(Monitor::check(design)?))
    }

    /// [`Self::new`] of a design [`Monitor::check`] took: no `Result`, so
    /// that a board builds its reporter (15 KB) where it keeps it instead
    /// of copying it out of one (each copy was that much of its stack).
    #[inline(always)]
    pub fn from_checked(design: Checked<'d>) -> Self {
        Reporter {
            monitor: Monitor::from_checked(design),
            samples: 0,
            events: 0,
            sensor_faults: 0,
            last: Stamp::default(),
            locator: None,
        }
    }

    /// Puts the board on `line`, standing at its start: its events become
    /// [`FrameBody::Placed`], and a [`FrameBody::Position`] follows each
    /// status and each station anchor. `learnt` is the odometer scale learnt
    /// on an earlier ride (see [`crate::board::line::LearntScale`]), if there
    /// is one. In place: a reporter is 15 KB, and each move of it by value
    /// is a copy on the board's stack.
    pub fn set_line(&mut self, line: &'d BoardLine, learnt: Option<(f64, f64)>) {
        let locator = line.locator();
        self.locator = Some(match learnt {
            Some((scale, sigma)) => locator.with_scale(scale, sigma),
            None => locator,
        });
    }

    /// The monitor, for its estimate and counters.
    pub fn monitor(&self) -> &Monitor<'d> {
        &self.monitor
    }

    /// Pushes one sample; hands `emit` the events it raised, oldest first,
    /// then, every [`STATUS_EVERY_SAMPLES`] samples, a status.
    pub fn push(&mut self, sample: &Sample, emit: &mut impl FnMut(&FrameBody)) {
        self.monitor.push(sample);
        // (An unknown speed is no speed to the locator, whatever the value.)
        let speed = if sample.validity.speed_unknown {
            f32::NAN
        } else {
            sample.speed_m_s
        };
        let anchored = self.locator.as_mut().is_some_and(|l| {
            l.update(sample.time_s, self.monitor.distance_m(), speed)
                .is_some()
        });
        self.samples = self.samples.saturating_add(1);
        self.last = Stamp {
            time_s: sample.time_s,
            speed_m_s: sample.speed_m_s,
            speed_unknown: sample.validity.speed_unknown,
        };
        self.drain(emit);
        if anchored {
            if let Some(position) = self.position(true) {
                emit(&FrameBody::Position(position));
            }
        }
        if self.samples.is_multiple_of(STATUS_EVERY_SAMPLES) {
            self.emit_status(emit);
        }
    }

    /// The end of a recording (a replay's: a board in service never ends):
    /// what the monitor holds for its far end (the zero-phase D1's last
    /// sections) is handed to `emit`.
    pub fn finish(&mut self, emit: &mut impl FnMut(&FrameBody)) {
        while self.monitor.finish(self.last.time_s) {
            self.drain(emit);
        }
        self.drain(emit);
    }

    /// Hands `emit` the status now, every element's verdict, and the
    /// position if the board knows its line.
    pub fn emit_status(&self, emit: &mut impl FnMut(&FrameBody)) {
        emit(&FrameBody::Status(self.status()));
        emit(&FrameBody::Suspension(SuspensionStatus {
            time_s: self.last.time_s,
            verdicts: *self.monitor.suspension_verdicts().verdicts(),
        }));
        if let Some(position) = self.position(false) {
            emit(&FrameBody::Position(position));
        }
    }

    /// Where on its line the board is now, if it knows its line
    /// (`anchored`: just anchored at a station).
    pub fn position(&self, anchored: bool) -> Option<Position> {
        let locator = self.locator.as_ref()?;
        let distance_m = self.monitor.distance_m();
        let (scale, sigma) = locator.scale();
        Some(Position {
            time_s: self.last.time_s,
            distance_m,
            location: location(locator, distance_m),
            anchors: locator.anchors(),
            scale: scale as f32,
            scale_sigma: sigma as f32,
            anchored,
        })
    }

    /// A fault the driver saw (the monitor cannot: no sample came), stamped
    /// with the last sample's time and the distance run.
    pub fn driver_fault(&mut self, kind: SensorFaultKind, emit: &mut impl FnMut(&FrameBody)) {
        let event = Event::new(
            self.last.time_s,
            self.monitor.distance_m(),
            EventKind::SensorFault { kind },
        );
        self.send(event, emit);
    }

    /// The status now.
    pub fn status(&self) -> Status {
        Status {
            time_s: self.last.time_s,
            distance_m: self.monitor.distance_m(),
            speed_m_s: self.last.speed_m_s,
            samples: self.samples,
            events: self.events,
            sensor_faults: self.sensor_faults,
            estimating: self.monitor.estimate().settled,
        }
    }

    fn drain(&mut self, emit: &mut impl FnMut(&FrameBody)) {
        while let Some(event) = self.monitor.pop_event() {
            self.send(event, emit);
        }
    }

    fn send(&mut self, event: Event, emit: &mut impl FnMut(&FrameBody)) {
        self.count(&event);
        match &self.locator {
            Some(locator) => emit(&FrameBody::Placed(
                event,
                location(locator, event.distance_m),
            )),
            None => emit(&FrameBody::Event(event)),
        }
    }

    fn count(&mut self, event: &Event) {
        self.events = self.events.saturating_add(1);
        if matches!(event.kind, EventKind::SensorFault { .. }) {
            self.sensor_faults = self.sensor_faults.saturating_add(1);
        }
    }
}

/// The chainage `locator` gives the odometry `distance_m`.
fn location(locator: &Locator<'_>, distance_m: f64) -> Location {
    let (chainage_m, sigma_m) = locator.chainage(distance_m);
    Location {
        chainage_m: chainage_m as f32,
        sigma_m: sigma_m as f32,
    }
}

/// What one [`SensorLoop::step`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum StepOutcome {
    /// This many samples went to the monitor (at least one, unless the
    /// read found the FIFO overrun or out of step and nothing whole in it).
    Samples(u32),
    /// The read failed (`kind`); `reinitialised` when the sensor was set up
    /// again in this step, `Some(false)` when that failed too.
    Failed {
        kind: SensorFaultKind,
        reinitialised: Option<bool>,
    },
}

/// The loop's counters (saturating).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct LoopStats {
    pub samples: u32,
    /// Reads that found the FIFO overrun: samples were lost before them.
    pub overruns: u32,
    /// Reads whose axis markers were out of step (the rest of that read
    /// thrown away).
    pub corrupt_reads: u32,
    pub bus_errors: u32,
    pub timeouts: u32,
    pub invalid_frames: u32,
    pub outages: u32,
    pub reinits: u32,
    pub reinit_failures: u32,
}

/// A second accelerometer head read in step with the bogie-frame head:
/// the carbody-floor head of a sensor set that has one
/// ([`railmon_core::monitor::SensorSet`]).
pub trait SecondHead {
    /// The head's vertical readings for the `n` sets the bogie-frame head
    /// just gave (oldest first) into `out[..n]`, m/s² (see
    /// [`carbody_z`]); `None` for each set it could not match.
    fn read(&mut self, n: usize, out: &mut [Option<f32>; FIFO_SETS]);
}

/// No second head: the bogie-frame head alone.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoSecondHead;

impl SecondHead for NoSecondHead {
    fn read(&mut self, n: usize, out: &mut [Option<f32>; FIFO_SETS]) {
        out.iter_mut().take(n).for_each(|o| *o = None);
    }
}

/// A second head the set may have: none, or the one given.
impl<H: SecondHead> SecondHead for Option<H> {
    fn read(&mut self, n: usize, out: &mut [Option<f32>; FIFO_SETS]) {
        match self {
            Some(head) => head.read(n, out),
            None => NoSecondHead.read(n, out),
        }
    }
}

/// The carbody-floor head's counters (saturating).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct HeadStats {
    /// Sets matched to the bogie head's.
    pub sets: u32,
    /// Steps whose sets could not be matched (another count, an overrun,
    /// markers out of step): the head's FIFO emptied, its sets dropped.
    pub unmatched: u32,
    /// Failed reads (bus errors, a FIFO count out of range).
    pub errors: u32,
    /// Set-ups checked after [`RETRIES_BEFORE_REINIT`] failed reads.
    pub recoveries: u32,
}

/// The carbody-floor head on its own driver (its own chip select on the
/// board's SPI bus). Both parts convert on one clock (the ADXL355's
/// external sync, or one data rate started together), so a step's sets
/// pair up one for one; when the counts differ the head's FIFO is read
/// empty and its sets dropped for that step, so the next step starts in
/// step again. A failed read drops the step's readings; the head is set up
/// again when it lost its set-up, as the bogie head is.
pub struct CarbodyHead<SPI, D> {
    driver: Adxl355<SPI, D>,
    failures: u32,
    stats: HeadStats,
}

impl<SPI: SpiDevice, D: DelayNs> CarbodyHead<SPI, D> {
    /// The head on a driver that has been initialised (and self-tested).
    pub fn new(driver: Adxl355<SPI, D>) -> Self {
        Self {
            driver,
            failures: 0,
            stats: HeadStats::default(),
        }
    }

    pub fn stats(&self) -> HeadStats {
        self.stats
    }
}

impl<SPI: SpiDevice, D: DelayNs> SecondHead for CarbodyHead<SPI, D> {
    fn read(&mut self, n: usize, out: &mut [Option<f32>; FIFO_SETS]) {
        NoSecondHead.read(n, out);
        let mut sets = [RawSample::default(); FIFO_SETS];
        match self.driver.read_fifo(&mut sets) {
            Ok(read) => {
                self.failures = 0;
                let matched =
                    read.samples == n && !(read.overrun || read.corrupt || read.interrupted);
                if !matched {
                    self.stats.unmatched = self.stats.unmatched.saturating_add(1);
                    return;
                }
                let config = self.driver.config();
                for (o, raw) in out.iter_mut().zip(&sets).take(n) {
                    *o = carbody_z(raw, config);
                }
                self.stats.sets = self.stats.sets.saturating_add(n as u32);
            }
            Err(_) => {
                self.stats.errors = self.stats.errors.saturating_add(1);
                self.failures = self.failures.saturating_add(1);
                if self.failures.is_multiple_of(RETRIES_BEFORE_REINIT) {
                    // (Its readings are dropped until it answers again.)
                    let _ = self.driver.recover();
                    self.stats.recoveries = self.stats.recoveries.saturating_add(1);
                }
            }
        }
    }
}

/// The sensor side of the loop: see the [module docs](self).
pub struct SensorLoop<SPI, D, H = NoSecondHead> {
    driver: Adxl355<SPI, D>,
    /// The carbody-floor head, if the sensor set has one.
    second: H,
    /// Consecutive failed reads.
    failures: u32,
    stats: LoopStats,
}

impl<SPI: SpiDevice, D: DelayNs> SensorLoop<SPI, D> {
    /// The loop over a driver that has been initialised (and self-tested).
    pub fn new(driver: Adxl355<SPI, D>) -> Self {
        Self::with_second_head(driver, NoSecondHead)
    }
}

impl<SPI: SpiDevice, D: DelayNs, H: SecondHead> SensorLoop<SPI, D, H> {
    /// The loop over the bogie-frame head's driver and a second head read
    /// in step with it ([`CarbodyHead`]).
    pub fn with_second_head(driver: Adxl355<SPI, D>, second: H) -> Self {
        SensorLoop {
            driver,
            second,
            failures: 0,
            stats: LoopStats::default(),
        }
    }

    /// The second head.
    pub fn second_head(&self) -> &H {
        &self.second
    }

    pub fn stats(&self) -> LoopStats {
        self.stats
    }

    pub fn driver(&self) -> &Adxl355<SPI, D> {
        &self.driver
    }

    /// Waits, as the driver's configuration says, until the FIFO holds a
    /// whole set: whether it does (a bus error counts as no). Optional: a
    /// step waits by itself. A loop that measures its work calls it first,
    /// so that the idle polling is not counted as work (a board with the
    /// data-ready pin wired would sleep there).
    pub fn wait_for_data(&mut self) -> bool {
        self.driver.wait_fifo().unwrap_or(false)
    }

    /// Reads what the FIFO holds (waiting for data as the driver's
    /// configuration says), pushes it, and feeds `watchdog`. A saturated
    /// reading is a sample like any other (flagged); an overrun FIFO is
    /// reported as `missing_samples` (the monitor bridges the gap in the
    /// samples' times), a read out of step as a `bus_error`; a failed read is
    /// counted, reported as the outage's first `sensor_fault` and retried by
    /// the next step, with a re-initialisation every
    /// [`RETRIES_BEFORE_REINIT`] failures.
    pub fn step(
        &mut self,
        reporter: &mut Reporter<'_>,
        stamps: &mut impl StampSource,
        watchdog: &mut impl Watchdog,
        emit: &mut impl FnMut(&FrameBody),
    ) -> StepOutcome {
        let mut sets = [RawSample::default(); FIFO_SETS];
        let outcome = match self.driver.read_fifo_waiting(&mut sets) {
            Ok(read) => {
                let in_outage = self.failures > 0;
                self.failures = 0;
                if read.interrupted {
                    // The outage starts after these samples; the next
                    // step's failure is its second read.
                    self.stats.bus_errors = self.stats.bus_errors.saturating_add(1);
                    if !in_outage {
                        self.stats.outages = self.stats.outages.saturating_add(1);
                        reporter.driver_fault(SensorFaultKind::BusError, emit);
                    }
                    self.failures = 1;
                }
                if read.overrun {
                    self.stats.overruns = self.stats.overruns.saturating_add(1);
                    reporter.driver_fault(SensorFaultKind::MissingSamples, emit);
                }
                if read.corrupt {
                    self.stats.corrupt_reads = self.stats.corrupt_reads.saturating_add(1);
                    reporter.driver_fault(SensorFaultKind::BusError, emit);
                }
                let n = read.samples.min(FIFO_SETS);
                let mut floor = [None; FIFO_SETS];
                self.second.read(n, &mut floor);
                for (k, (raw, floor)) in sets.iter().zip(floor).take(n).enumerate() {
                    let age = (n - 1 - k) as u32;
                    let mut sample = sample_of(raw, self.driver.config(), stamps.stamp(age));
                    sample.carbody_z_m_s2 = floor;
                    reporter.push(&sample, emit);
                }
                self.stats.samples = self.stats.samples.saturating_add(n as u32);
                StepOutcome::Samples(n as u32)
            }
            Err(e) => self.failed(&e, reporter, emit),
        };
        watchdog.feed();
        outcome
    }

    fn failed<E>(
        &mut self,
        e: &Adxl355Error<E>,
        reporter: &mut Reporter<'_>,
        emit: &mut impl FnMut(&FrameBody),
    ) -> StepOutcome {
        let kind = match e {
            Adxl355Error::NotReady => {
                self.stats.timeouts = self.stats.timeouts.saturating_add(1);
                SensorFaultKind::MissingSamples
            }
            Adxl355Error::InvalidFrame(_) => {
                self.stats.invalid_frames = self.stats.invalid_frames.saturating_add(1);
                SensorFaultKind::BusError
            }
            _ => {
                self.stats.bus_errors = self.stats.bus_errors.saturating_add(1);
                SensorFaultKind::BusError
            }
        };
        if self.failures == 0 {
            self.stats.outages = self.stats.outages.saturating_add(1);
            reporter.driver_fault(kind, emit);
        }
        self.failures = self.failures.saturating_add(1);
        let mut reinitialised = None;
        if self.failures.is_multiple_of(RETRIES_BEFORE_REINIT) {
            // Set up again only if the part lost its set-up: a reset would
            // empty its FIFO of the samples converted during the outage.
            let ok = self.driver.recover().is_ok();
            self.stats.reinits = self.stats.reinits.saturating_add(1);
            if !ok {
                self.stats.reinit_failures = self.stats.reinit_failures.saturating_add(1);
            }
            reinitialised = Some(ok);
        }
        StepOutcome::Failed {
            kind,
            reinitialised,
        }
    }
}
