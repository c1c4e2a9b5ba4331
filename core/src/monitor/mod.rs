//! The onboard monitor: the pipeline a board or the simulator feeds sample by
//! sample, and the events it emits.
//!
//! ```text
//! Sample ─▶ sensor health ─▶ block average (1/D) ─┬─ observer ─┬─ rail under wheelset 1 ─▶ track quality
//!                                                 │            ├─ carbody floor accel.   ─▶ comfort
//!                                                 │            └─ own past estimates     ─▶ rail under wheelsets 2–4
//!                                                 └─ z and x: periodograms ─▶ spectral comparison
//!                                                      (13 hypotheses)      ─▶ suspension health
//! ```
//!
//! Design ([`MonitorDesign::new`], f64, heavy: the observer's Riccati
//! solutions at 8 speeds, the 13 hypotheses' responses to the rail) is
//! separate from running ([`Monitor::new`] borrows a design), so a board can
//! keep a design computed off-line in flash, and a host computes the same
//! design at start-up: the per-sample code is the same `f32` arithmetic on
//! both.
//!
//! The observer runs at the sample rate divided by [`MonitorDesign::decimation`]
//! (about 250 Hz), on the mean of each block of samples: the velocity
//! difference over the block, with the state at the block's end (see
//! [`observer`]). A block with any sample that
//! is unusable (a data-poisoning sensor fault, or missing) is not used: the
//! observer only predicts through it.
//!
//! Every capacity is a constant: [`EVENT_CAPACITY`] events queued (oldest
//! dropped first, counted), [`MAX_FILL_SAMPLES`] samples bridged over a gap.
//!
//! # Example
//!
//! Five seconds of a sensor on a car running at 40 km/h on perfect track:
//! gravity on z and a little noise (a reading that never changes is a stuck
//! sensor). The monitor learns the biases over [`BIAS_WARMUP_S`], then
//! estimates at the observer rate. Track sections are reported from the
//! zero-phase D1, once its far end (860 m on) is in: at the end of this short run
//! [`Monitor::finish`] reports the one complete 25 m section, as level as
//! the rail was, and flagged settling (a run this short is all edges).
//! Every suspension element has a verdict from the start: here, after
//! 56 m, none is judged yet, and the secondary suspension is not seen by a
//! bogie-frame sensor.
//!
//! ```
//! use railmon_core::messages::event::{EventKind, NotJudged, ResetReason, Verdict};
//! use railmon_core::messages::sample::{Sample, Validity};
//! use railmon_core::monitor::{Monitor, MonitorConfig, MonitorDesign};
//! use railmon_core::vehicle::presets::AALRT;
//!
//! let config = MonitorConfig::new(AALRT.params, 1000.0);
//! let design = MonitorDesign::new(&config)?;
//! let mut monitor = Monitor::new(&design)?;
//!
//! let speed = 40.0 / 3.6;
//! let (mut events, mut estimates, mut seed) = (Vec::new(), 0, 1u32);
//! for k in 0..5000 {
//!     seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
//!     let noise = (seed >> 8) as f32 / (1 << 24) as f32 * 2e-3 - 1e-3;
//!     let sample = Sample {
//!         time_s: f64::from(k) * 1e-3,
//!         accel_m_s2: [noise, -noise, 9.80665 + noise],
//!         speed_m_s: speed,
//!         validity: Validity::OK,
//!         carbody_z_m_s2: None,
//!     };
//!     if monitor.push(&sample).estimated {
//!         estimates += 1;
//!     }
//!     while let Some(event) = monitor.pop_event() {
//!         events.push(event.kind);
//!     }
//! }
//! while monitor.finish(5.0) {
//!     while let Some(event) = monitor.pop_event() {
//!         events.push(event.kind);
//!     }
//! }
//! while let Some(event) = monitor.pop_event() {
//!     events.push(event.kind);
//! }
//!
//! assert_eq!(events.len(), 8, "{events:?}");
//! assert_eq!(events[0], EventKind::FilterReset { reason: ResetReason::Startup });
//! for e in &events[1..7] {
//!     assert!(matches!(e, EventKind::SuspensionState {
//!         verdict: Verdict::NotJudged(NotJudged::Distance) | Verdict::NotObservable, .. }));
//! }
//! assert!(matches!(events[7], EventKind::Section { length_m, peak_m, settling: true, .. }
//!     if length_m == 25.0 && peak_m < 1e-4));
//! assert!(estimates > 700, "{estimates} estimates");
//! let estimate = monitor.estimate();
//! assert!(estimate.settled);
//! assert!(estimate.rail_m.abs() < 1e-3, "rail {} m", estimate.rail_m);
//! assert!((monitor.distance_m() - 5.0 * f64::from(speed)).abs() < 0.1);
//! # Ok::<(), railmon_core::monitor::ConfigError>(())
//! ```

mod design;
mod train_accel;

pub use design::{ConfigError, MonitorConfig, MonitorDesign, SensorSet};
pub use train_accel::{TRAIN_ACCEL_MAX_M_S2, TRAIN_ACCEL_TAU_S};

use crate::comfort::WeightingFilter;
use crate::estimator::observer::{
    self, Filter, RearInputs, Update, BIAS_X, BIAS_Z, FLOOR_POINTS, KNOWN, MEASUREMENTS, STATES,
    W1, W1_RATE,
};
use crate::health::sensor::{HealthEvent, SensorHealth};
use crate::health::suspension::spectral::SpectralHealth;
use crate::health::suspension::verdict::{Evidence, Verdicts};
use crate::health::suspension::{ELEMENTS, HYPOTHESES};
use crate::messages::event::{Event, EventKind, FloorPoint, ResetReason, SensorFaultKind};
use crate::messages::sample::Sample;
use crate::track::{self, TrackEvent, TrackQuality};
use train_accel::TrainAcceleration;

/// Events the queue holds before the oldest is dropped.
pub const EVENT_CAPACITY: usize = 64;
/// Longest run of missing samples bridged; a longer gap resets the
/// estimator.
pub const MAX_FILL_SAMPLES: u32 = 2000;
/// Missing samples of one gap bridged by prediction; the rest of a longer
/// gap only counts its time ([`Monitor::push`]'s `skip_blind`). It bounds
/// the work of the push that ends a gap (about 3 500 instructions a
/// predicted sample on the board's Cortex-M4F, so 0.5 s of gap is 21 ms at
/// 84 MHz), which the board must do before its sensor's 32-sample FIFO
/// overflows; any gap over [`BLIND_RESTART_S`] ends in a restart of the
/// observer, which drops the prediction.
pub const MAX_PREDICTED_FILL_SAMPLES: u32 = 500;
/// Target observer rate, Hz.
pub const OBSERVER_RATE_HZ: f64 = 250.0;
/// Mean normalised innovation squared (over about a second) above which the
/// healthy observer counts as diverged (χ²(2) has mean 2).
pub const DIVERGED_NIS: f32 = 200.0;
/// Each step's NIS enters that mean clipped at this. A diverging filter
/// still crosses [`DIVERGED_NIS`] after `ln 2 × 250` steps (0.7 s at 250 Hz),
/// while one outlier step of a healthy filter on rough track moves the mean
/// by at most 400/250 = 1.6 (see docs/decisions.md).
pub const NIS_CLIP: f32 = 2.0 * DIVERGED_NIS;
/// After a reset or a sensor fault, estimates are held back from the
/// comfort and suspension analyses for this long, s.
pub const RESETTLE_S: f64 = 3.0;

/// A blind stretch (observer steps with no usable measurement) longer than
/// this ends in a restart from the prior mean that keeps the learnt bias
/// and the suspension evidence, s. Five observer steps: a dropped block or
/// two is bridged by prediction.
///
/// Not predicted through: the rail estimate's level is unobserved (the rear
/// wheelsets' rails are the filter's own delayed estimates), and in a
/// prediction the prior pulls it back unopposed, which keeps the D1 error up
/// for seconds after even a short blind stretch (see docs/decisions.md).
pub const BLIND_RESTART_S: f64 = 0.02;

/// Measurements averaged to start the bias estimates after a (re)start, s.
pub const BIAS_WARMUP_S: f64 = 2.0;

/// While the speed is unknown, the last known speed is held for this long
/// (distance, observer schedule and the rear-rail delay line go on with it);
/// past it the observer stops, s.
///
/// Stopping loses the position for good (the distance then lags by `v·t`);
/// holding errs only by the speed change over the hold, `½·a·t²`. A longer
/// outage needs the train's odometer, outside the monitor.
pub const SPEED_HOLD_S: f64 = 2.0;

/// The slowest speed whose rail estimate the track analysis takes, m/s (15
/// km/h). D1's 3–25 m waves come at 0.04–0.33 Hz per m/s of speed, where at
/// low speed a rail's acceleration is too faint for the accelerometer's
/// noise and bias (see docs/decisions.md).
pub const TRACK_MIN_SPEED_M_S: f32 = 15.0 / 3.6;

/// The monitor's latest model-based estimate (one per observer step).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Estimate {
    /// Centre of the block, s.
    pub time_s: f64,
    /// Distance run at that time, m.
    pub distance_m: f64,
    pub speed_m_s: f32,
    /// Estimated rail height under wheelset 1, m (unfiltered).
    pub rail_m: f32,
    /// Estimated carbody floor vertical acceleration (front, centre, rear), m/s².
    pub floor_m_s2: [f32; FLOOR_POINTS],
    /// The healthy observer's innovation, when the block was measured.
    pub innovation: Option<Update>,
    /// The estimate is past its settling time.
    pub settled: bool,
    /// The first estimate since the observer (re)started from the prior:
    /// the rail estimate's level jumps here, so a filter of it starts again
    /// (the monitor's own track analysis does).
    pub fresh: bool,
    /// The rail estimate went to the track analysis: measured, and at
    /// [`TRACK_MIN_SPEED_M_S`] or faster.
    pub tracked: bool,
}

/// Robustness counters (saturating).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    pub samples: u32,
    pub observer_steps: u32,
    /// Observer steps without a usable measurement (prediction only).
    pub predicted_only: u32,
    pub resets: u32,
    pub events_dropped: u32,
    /// Samples of time gaps bridged (predicted through as missing, or past
    /// [`MAX_PREDICTED_FILL_SAMPLES`] only counted).
    pub filled: u32,
}

/// What one [`Monitor::push`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PushOutput {
    /// An observer step ran: [`Monitor::estimate`] is new.
    pub estimated: bool,
    /// Events now queued.
    pub pending_events: usize,
}

struct FloorComfort {
    wb: WeightingFilter,
    wk: WeightingFilter,
    sum_wb2: f64,
    sum_wk2: f64,
}

#[derive(Clone, Copy, Default)]
struct Block {
    count: u32,
    usable: u32,
    sum: [f32; MEASUREMENTS],
    /// The bogie's tilt as the board reads it, `Σ f_x F` and `Σ F²` (see
    /// [`Block::tilt`]).
    tilt: [f32; 2],
    speed_sum: f32,
    /// The carbody-floor head's vertical readings less g, and how many.
    floor_sum: f32,
    floor_count: u32,
}

impl Block {
    /// Adds one sample's measurements `y = [f_z − g, f_x]`, the biases
    /// `bias = [b_z, b_x]` (the observer's) taken off, to the tilt's sums.
    fn add_tilt(&mut self, y: &[f32; MEASUREMENTS], bias: [f32; MEASUREMENTS]) {
        let vertical = y[0] + crate::units::GRAVITY as f32 - bias[0];
        self.tilt[0] += (y[1] - bias[1]) * vertical;
        self.tilt[1] += vertical * vertical;
    }

    /// The bogie's pitch `θ` over the block as `g θ`, m/s².
    ///
    /// The board's forward axis reads `f_x = a_x cos θ + F sin θ` with
    /// `F = a_z + g` (`crate::dynamics::response`, the simulator's sensor model):
    /// besides `g θ` it takes up the fraction `θ` of the vertical
    /// acceleration, which on a rough rail is a sizeable part of `g`, and
    /// whose spectrum the linear model has not. The vertical
    /// axis reads `−a_x sin θ + F cos θ ≈ F`, so with `a_x = 0` (the board
    /// at the bogie's height) `f_x ≈ θ F`; `θ` is its least-squares fit over
    /// the block, `Σ f_x F / Σ F²`, which a sample with `F` near 0 (a bogie
    /// falling away on a dip: the axis has lost its reference) cannot upset
    /// as a per-sample ratio would. A board `h` below the centre keeps
    /// `h θ̈ g/F` for `h θ̈`. `None` if the vertical reading's r.m.s. over the
    /// block is under g/10.
    fn tilt(&self, count: u32) -> Option<f32> {
        let g = crate::units::GRAVITY as f32;
        let [fit, power] = self.tilt;
        let least = count as f32 * (0.1 * g) * (0.1 * g);
        (power > least)
            .then(|| g * fit / power)
            .filter(|t| t.is_finite())
    }
}

/// The monitor. Fixed size, no allocation; `push` has a bounded cost (the
/// observer and one step of the spectral comparison at most every
/// [`MonitorDesign::decimation`] samples, apart from gap bridging, bounded
/// by [`MAX_PREDICTED_FILL_SAMPLES`]).
/// A design [`Monitor::check`] found a monitor can run.
#[derive(Clone, Copy, Debug)]
pub struct Checked<'d>(&'d MonitorDesign);

pub struct Monitor<'d> {
    design: &'d MonitorDesign,
    health: SensorHealth,
    filter: Filter,
    rear: RearInputs,
    track: TrackQuality,
    /// Monitor distance at the track analysis' first sample.
    track_origin_m: Option<f64>,
    comfort: [FloorComfort; FLOOR_POINTS],
    comfort_samples: u32,
    comfort_start_s: f64,
    suspension: SpectralHealth,
    /// Every watched element's verdict.
    verdicts: Verdicts,
    /// The suspension evidence was forgotten for bad data and is not yet
    /// rebuilt (a warm-up scored since).
    evidence_lost: bool,
    /// What the verdicts were last decided on: the run scored, the last
    /// finding, too slow, a sensor fault (the margins move only with the
    /// run scored).
    judged_on: Option<(u32, Option<crate::health::suspension::Finding>, bool, bool)>,
    events: heapless::Deque<Event, EVENT_CAPACITY>,
    block: Block,
    last_time_s: Option<f64>,
    distance_m: f64,
    /// Estimates before this time are not settled.
    settle_until_s: f64,
    nis_mean: f32,
    running: bool,
    /// The bias states still wait for their start: the mean of the
    /// measurements over the first [`BIAS_WARMUP_S`] (sum, count).
    bias_unset: bool,
    bias_sum: [f64; MEASUREMENTS],
    bias_count: u32,
    estimate: Estimate,
    counters: Counters,
    /// The last known speed and its time (see [`SPEED_HOLD_S`]).
    last_speed: Option<(f64, f32)>,
    /// The train's own acceleration, which the forward axis reads.
    train_accel: TrainAcceleration,
    /// The sensor checks had a bias step raised at the last sample.
    bias_step: bool,
    /// The forward axis's bias as the tilt fit takes it off, m/s²: the
    /// observer's until the suspension comparison takes the tilt, then
    /// fixed but for the leaks it measures (see [`Monitor::tilt_bias`]).
    tilt_bias: Option<f32>,
    /// Observer steps in a row without a usable measurement.
    blind_steps: u32,
    /// No estimate yet since the last (re)start.
    fresh: bool,
}

/// The `suspension_state` event of element `e` (of [`ELEMENTS`]).
fn verdict_event(verdicts: &Verdicts, e: usize) -> EventKind {
    EventKind::SuspensionState {
        element: ELEMENTS[e],
        verdict: verdicts.verdicts()[e],
        fraction: verdicts.fraction(e),
    }
}

impl<'d> Monitor<'d> {
    /// A monitor running `design`, at rest; queues a `filter_reset`
    /// (`startup`) event.
    pub fn new(design: &'d MonitorDesign) -> Result<Self, ConfigError> {
        Ok(Self::from_checked(Self::check(design)?))
    }

    /// `design` checked for a monitor to run it: a board checks first and
    /// then builds with [`Self::from_checked`], which returns no `Result`,
    /// so that the monitor (15 KB) is built where it is kept rather than
    /// copied out of one.
    pub fn check(design: &'d MonitorDesign) -> Result<Checked<'d>, ConfigError> {
        design
            .config
            .health
            .validate()
            .map_err(ConfigError::Health)?;
        Ok(Checked(design))
    }

    /// [`Self::new`] of a design [`Self::check`] took. Inlined so that a
    /// board builds it in place.
    #[inline(always)]
    pub fn from_checked(checked: Checked<'d>) -> Self {
        let design = checked.0;
        let c = &design.config;
        let comfort = || FloorComfort {
            wb: WeightingFilter::from_design(&design.wb),
            wk: WeightingFilter::from_design(&design.wk),
            sum_wb2: 0.0,
            sum_wk2: 0.0,
        };
        // The start-up events queued before the monitor is made (its last
        // expression, so that it is made in place): the reset, and every
        // element's verdict from the start (what the board cannot see, and
        // that nothing is judged yet).
        let verdicts = Verdicts::new(&design.spectral.config);
        let mut events = heapless::Deque::new();
        let startup = EventKind::FilterReset {
            reason: ResetReason::Startup,
        };
        let verdict_events = (0..ELEMENTS.len()).map(|e| verdict_event(&verdicts, e));
        for kind in core::iter::once(startup).chain(verdict_events) {
            // (Fewer than EVENT_CAPACITY: none refused.)
            let _ = events.push_back(Event::new(0.0, 0.0, kind));
        }
        Self {
            design,
            health: SensorHealth::from_valid(&c.health),
            filter: Filter::new(observer::SPEED_GRID_M_S[0]),
            rear: RearInputs::new(design.rear_lags_m),
            track: TrackQuality::from_design(&design.track),
            track_origin_m: None,
            comfort: [comfort(), comfort(), comfort()],
            comfort_samples: 0,
            comfort_start_s: 0.0,
            suspension: SpectralHealth::new(),
            verdicts,
            evidence_lost: false,
            judged_on: None,
            events,
            block: Block::default(),
            last_time_s: None,
            distance_m: 0.0,
            settle_until_s: RESETTLE_S,
            nis_mean: 2.0,
            running: false,
            bias_unset: true,
            bias_sum: [0.0; MEASUREMENTS],
            bias_count: 0,
            estimate: Estimate::default(),
            counters: Counters::default(),
            last_speed: None,
            train_accel: TrainAcceleration::default(),
            bias_step: false,
            tilt_bias: None,
            blind_steps: 0,
            fresh: true,
        }
    }

    pub fn design(&self) -> &MonitorDesign {
        self.design
    }

    /// Ends the run at `t`: the track analysis' zero-phase D1 still held
    /// for its far end is reported with what there is (its last sections
    /// flagged settling), as many events as the queue takes: `true` while
    /// more are to come (take the events and call again). For a
    /// recording's or a simulation's end; a board never ends.
    pub fn finish(&mut self, t: f64) -> bool {
        let origin = *self.track_origin_m.get_or_insert(self.distance_m);
        loop {
            let more = self.track.finish();
            self.drain_track(t, origin);
            if !more {
                return false;
            }
            if EVENT_CAPACITY - self.events.len() < crate::track::EVENT_QUEUE_CAPACITY {
                return true;
            }
        }
    }

    /// The next queued event, oldest first.
    pub fn pop_event(&mut self) -> Option<Event> {
        self.events.pop_front()
    }

    /// The latest estimate.
    pub fn estimate(&self) -> &Estimate {
        &self.estimate
    }

    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// The track analysis' own counters: its gaps are the blind stretches
    /// longer than `TrackConfig::max_gap_s`, which it was not fed.
    pub fn track_counters(&self) -> track::TrackCounters {
        self.track.counters()
    }

    /// Distance run since the first sample, m.
    pub fn distance_m(&self) -> f64 {
        self.distance_m
    }

    /// The healthy observer's corrected state (see [`observer`] for the layout).
    pub fn state(&self) -> &[f32; STATES] {
        self.filter.filtered()
    }

    /// Each hypothesis's windowed evidence over the healthy one, nats
    /// (healthy first, 0; see [`SpectralHealth::margins`]).
    pub fn suspension_margins(&self) -> [f32; HYPOTHESES] {
        self.suspension.margins()
    }

    /// Every watched element's verdict now.
    pub fn suspension_verdicts(&self) -> &Verdicts {
        &self.verdicts
    }

    /// Run the suspension comparison has scored since it (re)started, m.
    pub fn suspension_scored_m(&self) -> f32 {
        self.suspension.scored_m()
    }

    /// The sensor checks' state.
    pub fn sensor_health(&self) -> &SensorHealth {
        &self.health
    }

    fn emit(&mut self, time_s: f64, distance_m: f64, kind: EventKind) {
        if self.events.is_full() {
            self.events.pop_front();
            self.counters.events_dropped = self.counters.events_dropped.saturating_add(1);
        }
        // Cannot fail: room was made above.
        let _ = self.events.push_back(Event::new(time_s, distance_m, kind));
    }

    /// One sample. Never panics, never allocates.
    pub fn push(&mut self, sample: &Sample) -> PushOutput {
        // (The train's acceleration as of the last sample: a sample's lag.)
        self.health.set_train_acceleration(self.train_accel.value());
        let verdict = self.health.check(sample);
        let (t, s) = (sample.time_s, self.distance_m);
        for e in verdict.events.iter() {
            if let HealthEvent::Onset(kind) = e {
                self.emit(t, s, EventKind::SensorFault { kind });
            }
            // Any fault episode (onset or clear) makes the estimates resettle.
            self.settle_until_s = self.settle_until_s.max(t + RESETTLE_S);
        }
        if !verdict.active.is_empty() {
            self.settle_until_s = self.settle_until_s.max(t + RESETTLE_S);
        }
        self.counters.samples = self.counters.samples.saturating_add(1);
        // A bias step is seen about half a window after it starts: the
        // observer has fitted that half window as motion (and the bias
        // warm-up may have averaged it), so it restarts; its bias is
        // re-learnt from data once the step has gone or been accepted.
        let step = self.health.bias_step_raised();
        if step && !self.bias_step {
            self.reset(t, ResetReason::SensorFault);
        }
        self.bias_step = step;
        let speed_ok = sample.speed_m_s.is_finite()
            && sample.speed_m_s >= 0.0
            && !verdict.active.contains(SensorFaultKind::SpeedUnknown);
        // The speed used: this sample's, or the last known one held for up
        // to SPEED_HOLD_S.
        let speed_used = if speed_ok {
            if t.is_finite() {
                self.last_speed = Some((t, sample.speed_m_s));
            }
            Some(sample.speed_m_s)
        } else {
            match self.last_speed {
                Some((t0, v0)) if t - t0 <= SPEED_HOLD_S => Some(v0),
                _ => None,
            }
        };
        let period = 1.0 / self.design.config.sample_rate_hz;
        let mut estimated = false;
        let known_speed = speed_ok.then_some(sample.speed_m_s);
        match self.last_time_s {
            Some(last) if t.is_finite() && t > last => {
                let dt = t - last;
                self.train_accel.update(dt as f32, known_speed);
                if let Some(v) = speed_used {
                    self.distance_m += f64::from(v) * dt;
                }
                let missing = libm::round(dt / period) - 1.0;
                if missing > f64::from(MAX_FILL_SAMPLES) {
                    self.reset(t, ResetReason::SensorFault);
                } else if missing >= 1.0 {
                    let missing = missing as u32;
                    let predicted = missing.min(MAX_PREDICTED_FILL_SAMPLES);
                    let v = speed_used.unwrap_or(f32::NAN);
                    for k in 0..predicted {
                        let tk = last + f64::from(k + 1) * period;
                        estimated |= self.accumulate(tk, None, None, v);
                    }
                    if missing > predicted {
                        self.skip_blind(missing - predicted);
                    }
                    self.counters.filled = self.counters.filled.saturating_add(missing);
                }
            }
            Some(_) => {
                // Time did not advance (or is not finite): the sample is not used.
                return self.output(false);
            }
            None => {
                self.train_accel.update(0.0, known_speed);
            }
        }
        if t.is_finite() {
            self.last_time_s = Some(t);
        }
        let g = crate::units::GRAVITY as f32;
        let y = if verdict.usable && speed_used.is_some() {
            // The forward axis less the train's own acceleration.
            let forward = sample.accel_m_s2[0] - self.train_accel.value();
            Some([sample.accel_m_s2[2] - g, forward])
        } else {
            None
        };
        // The floor head's vertical axis where the board's sample is used
        // and its own reading is plausible (within the board head's range).
        let range = self.design.config.health.full_scale_m_s2;
        let carbody_z = sample
            .carbody_z_m_s2
            .filter(|_| y.is_some() && self.design.config.sensor_set.has_carbody_head())
            .map(|c| c - g)
            .filter(|c| c.abs() < range);
        let speed = speed_used.unwrap_or(f32::NAN);
        estimated |= self.accumulate(t, y, carbody_z, speed);
        self.output(estimated)
    }

    /// No sample has come by `time_s` (the board's clock, the samples' time
    /// base): call it from a timer or a data-ready timeout. Reports a
    /// `time_gap` sensor fault as soon as the silence exceeds the longest
    /// allowed step (see [`SensorHealth::poll`]), instead of when the next
    /// sample finally arrives; the gap itself is bridged by that sample as
    /// usual. Returns the events now queued. Never panics.
    pub fn poll(&mut self, time_s: f64) -> usize {
        let events = self.health.poll(time_s);
        let s = self.distance_m;
        for e in events.iter() {
            if let HealthEvent::Onset(kind) = e {
                self.emit(time_s, s, EventKind::SensorFault { kind });
                self.settle_until_s = self.settle_until_s.max(time_s + RESETTLE_S);
            }
        }
        self.events.len()
    }

    fn output(&self, estimated: bool) -> PushOutput {
        PushOutput {
            estimated,
            pending_events: self.events.len(),
        }
    }

    /// Adds one sample (or a missing one) to the block; runs an observer
    /// step when the block is full. Returns whether a step ran.
    fn accumulate(
        &mut self,
        t: f64,
        y: Option<[f32; MEASUREMENTS]>,
        carbody_z: Option<f32>,
        speed: f32,
    ) -> bool {
        let bias = [self.filter.filtered()[BIAS_Z], self.tilt_bias()];
        let b = &mut self.block;
        b.count += 1;
        if let Some(y) = y {
            if y.iter().all(|v| v.is_finite()) && speed.is_finite() {
                b.usable += 1;
                b.sum[0] += y[0];
                b.sum[1] += y[1];
                b.add_tilt(&y, bias);
                b.speed_sum += speed;
                if let Some(c) = carbody_z {
                    b.floor_sum += c;
                    b.floor_count += 1;
                }
            }
        }
        if b.count < self.design.decimation {
            return false;
        }
        let block = core::mem::take(&mut self.block);
        let n = block.count as f32;
        let measured = block.usable == block.count;
        let speed = if block.usable > 0 {
            block.speed_sum / block.usable as f32
        } else {
            speed
        };
        let y = measured.then(|| [block.sum[0] / n, block.sum[1] / n]);
        let tilted = block.tilt(block.count).filter(|_| measured);
        let carbody_z = (measured && block.floor_count == block.count).then(|| block.floor_sum / n);
        // The state sits at the block's end (see `observer`'s measurement
        // rows): half a sample period after the last sample.
        let half = 0.5 / self.design.config.sample_rate_hz;
        let te = t + half;
        // (An unknown speed moves nothing: its events sit at the odometry.)
        let ahead = if speed.is_finite() {
            half * f64::from(speed)
        } else {
            0.0
        };
        let se = self.distance_m + ahead;
        self.observer_step(te, se, y, tilted, carbody_z, speed)
    }

    /// The rest of a gap past [`MAX_PREDICTED_FILL_SAMPLES`], `samples`
    /// long, not predicted: the observer is blind for that long and
    /// restarts when data return ([`BLIND_RESTART_S`]), which drops its
    /// prediction, so this only keeps the time the blind stretch took: its
    /// steps count as blind, the suspension comparison's leak ages, and the
    /// block in progress is dropped (it holds no measurement).
    fn skip_blind(&mut self, samples: u32) {
        let steps = samples / self.design.decimation.max(1);
        self.blind_steps = self.blind_steps.saturating_add(steps);
        self.counters.predicted_only = self.counters.predicted_only.saturating_add(steps);
        self.block = Block::default();
        let rate = self.design.config.sample_rate_hz;
        self.suspension.elapse((f64::from(samples) / rate) as f32);
    }

    /// The forward axis's bias the tilt fit takes off, m/s² (telemetry:
    /// once measured, the part's own offset).
    ///
    /// The fit divides by the vertical reading `F = g + a_z`, so a bias
    /// error `δ` leaves `δ g/F ≈ δ (1 − a_z/g + a_z²/g² …)`: a copy of the
    /// vertical acceleration, `−(δ/g) a_z`, which the comparison measures
    /// (above the forward bands, [`SpectralHealth::take_leak`]) and removes,
    /// and its square, which it cannot and which spreads the vertical
    /// spectrum over the forward one. So the bias is held from the
    /// comparison's first tilt on, not the observer's wandering one, and each
    /// leak it knows corrects it. A grade or a tilted mounting does not leak
    /// (the fit divides it out); the part's offset does, and so does the
    /// train's own longitudinal acceleration: an average whose speed moved is
    /// scored with its own leak and corrects nothing (see
    /// [`crate::health::suspension::spectral`]'s leak estimate).
    pub fn tilt_bias(&self) -> f32 {
        self.tilt_bias
            .unwrap_or_else(|| self.filter.filtered()[BIAS_X])
    }

    fn reset(&mut self, t: f64, reason: ResetReason) {
        self.restart(t, reason, None);
    }

    /// The observer back to the prior mean; the bias states at `bias`
    /// (`[z, x]`, m/s²) with the suspension evidence kept, or the bias learnt
    /// again over [`BIAS_WARMUP_S`] and the evidence forgotten when `None`.
    fn restart(&mut self, t: f64, reason: ResetReason, bias: Option<[f32; MEASUREMENTS]>) {
        self.filter.reset();
        if let Some(b) = &bias {
            self.filter.start_bias(b);
        }
        self.rear.clear();
        let data_were_good = bias.is_some() || reason == ResetReason::SpeedRange;
        if data_were_good {
            // A blind stretch's restart or a stop keeps the suspension
            // evidence gathered before it (a segment in progress ends; new
            // evidence waits RESETTLE_S): a tram stops every few hundred
            // metres, and findings take 200 m to several km. After a reset
            // the data before it may have been bad already.
            self.suspension.break_segment();
        } else {
            // (A bias step or bad data may have moved the forward axis's
            // bias too: the tilt's is learnt again.)
            self.suspension.restart();
            self.tilt_bias = None;
            self.evidence_lost = true;
        }
        self.nis_mean = 2.0;
        self.blind_steps = 0;
        self.fresh = true;
        self.track.break_stretch();
        self.bias_unset = bias.is_none();
        self.bias_sum = [0.0; MEASUREMENTS];
        self.bias_count = 0;
        self.block = Block::default();
        self.settle_until_s = self.settle_until_s.max(t + RESETTLE_S);
        self.counters.resets = self.counters.resets.saturating_add(1);
        let s = self.distance_m;
        self.emit(t, s, EventKind::FilterReset { reason });
        // Evidence forgotten: the verdicts say so now, not at the next
        // estimate (a bias warm-up away).
        self.judge(t, s, false);
    }

    /// One observer step on the block means `y` (and the bogie's tilt,
    /// `g θ`, for the suspension comparison); whether it produced an estimate.
    fn observer_step(
        &mut self,
        t: f64,
        s: f64,
        y: Option<[f32; MEASUREMENTS]>,
        tilt: Option<f32>,
        carbody_z: Option<f32>,
        speed: f32,
    ) -> bool {
        self.counters.observer_steps = self.counters.observer_steps.saturating_add(1);
        let c = &self.design.config;
        // NaN (unknown) speed stops the observer too.
        if speed.is_nan() || speed < c.min_speed_m_s {
            // (The tilt's pooled leak ages at a stop too, and the track
            // analysis' distance follows the train. An unknown speed, past
            // SPEED_HOLD_S, moves the monitor's odometry no more, nor the
            // analysis': one odometry for every event, whose blind run the
            // line's locator bridges. Taken as unknown, the analysis would
            // bridge the outage by the trapezoid of the speeds at its ends.)
            self.suspension
                .elapse((1.0 / self.design.observer_rate_hz) as f32);
            self.track
                .advance(t, if speed.is_nan() { 0.0 } else { speed });
            if self.running {
                self.running = false;
                self.reset(t, ResetReason::SpeedRange);
            }
            self.judge(t, s, true);
            return false;
        }
        if !self.running {
            // Moving again after a stop: the observer starts afresh (its
            // bias warm-up first), so its estimates settle as at start-up.
            self.settle_until_s = self.settle_until_s.max(t + RESETTLE_S);
        }
        self.running = true;
        if y.is_none() {
            self.counters.predicted_only = self.counters.predicted_only.saturating_add(1);
            self.blind_steps = self.blind_steps.saturating_add(1);
        } else {
            let limit = BLIND_RESTART_S * self.design.observer_rate_hz;
            if !self.bias_unset && f64::from(self.blind_steps) > limit {
                let x = self.filter.filtered();
                let bias = [x[BIAS_Z], x[BIAS_X]];
                self.restart(t, ResetReason::Blind, Some(bias));
            }
            self.blind_steps = 0;
        }
        if self.bias_unset {
            // A vehicle cannot accelerate vertically on average, nor stay
            // pitched: the mean reading over a couple of seconds is the bias.
            if let Some(y) = y {
                self.bias_sum[0] += f64::from(y[0]);
                self.bias_sum[1] += f64::from(y[1]);
                self.bias_count += 1;
            }
            let needed = BIAS_WARMUP_S * self.design.observer_rate_hz;
            if f64::from(self.bias_count) < needed {
                return false;
            }
            let n = f64::from(self.bias_count);
            let bias = [(self.bias_sum[0] / n) as f32, (self.bias_sum[1] / n) as f32];
            self.filter.reset();
            self.filter.start_bias(&bias);
            self.bias_unset = false;
        }
        // The rear rails now and one step on, which bogie 1 has already
        // passed: the filters move them by the secant over the step.
        let dt = (1.0 / self.design.observer_rate_hz) as f32;
        let ahead = s + f64::from(speed) / self.design.observer_rate_hz;
        let known = self.rear.known(s, speed);
        let next = self.rear.known(ahead, speed);
        let secant = |now: &[f32], next: &[f32], out: &mut [f32]| {
            for ((o, a), b) in out.iter_mut().zip(now).zip(next) {
                *o = (b - a) / dt;
            }
        };
        let mut known_rate = [0.0; KNOWN];
        secant(&known, &next, &mut known_rate);
        let f = &mut self.filter;
        f.schedule(speed);
        let update = f.step(&self.design.observer, y.as_ref(), &known, &known_rate);
        let finite = self.filter.is_finite() && update.is_none_or(|u| u.nis.is_finite());
        if !finite {
            self.reset(t, ResetReason::NotFinite);
            return false;
        }
        if let Some(u) = update {
            // About one second of memory at the observer rate.
            let a = (1.0 / self.design.observer_rate_hz) as f32;
            self.nis_mean += a * (u.nis.min(NIS_CLIP) - self.nis_mean);
            if self.nis_mean > DIVERGED_NIS {
                self.reset(t, ResetReason::Diverged);
                return false;
            }
        }
        let x: [f32; STATES] = *self.filter.filtered();
        let rail = x[W1];
        self.rear.push(s, rail, x[W1_RATE], speed);
        let floor = observer::floor_accelerations(&self.design.floor, &x, &known);
        let settled = t >= self.settle_until_s;
        self.estimate = Estimate {
            time_s: t,
            distance_m: s,
            speed_m_s: speed,
            rail_m: rail,
            floor_m_s2: floor,
            innovation: update,
            settled,
            fresh: core::mem::take(&mut self.fresh),
            tracked: update.is_some() && speed >= TRACK_MIN_SPEED_M_S,
        };
        if self.estimate.tracked {
            // Measured rails only: a prediction through a blind stretch
            // extrapolates the rail's slope, which would raise alerts for
            // track nobody saw. The analysis interpolates over short blind
            // stretches and re-primes its band-pass after long ones
            // (`TrackConfig::max_gap_s`).
            self.track_step(t, s, speed, rail);
        } else if update.is_some() {
            // Too slow: the analysis' distance runs on without the rail.
            self.track.advance(t, speed);
        }
        self.comfort_step(t, s, &floor, settled);
        // The vertical block mean and the tilt to the suspension comparison,
        // settled stretches only (an unsettled or unmeasured block, or one
        // without a tilt, ends its segment).
        let channels = y
            .zip(tilt)
            .filter(|_| settled)
            .map(|(y, tilt)| [y[0], tilt]);
        if channels.is_some() && self.tilt_bias.is_none() && self.design.spectral.forward_bands > 0
        {
            // Fixed from the comparison's first tilt on, so that the leaks
            // it measures over many averages are one bias's.
            self.tilt_bias = Some(self.filter.filtered()[BIAS_X]);
        }
        let finding = self
            .suspension
            .push(&self.design.spectral, channels, carbody_z, speed, dt);
        if let Some(c) = self.suspension.take_leak() {
            // The leak `c z` is what a bias error δ leaves, c = −δ/g.
            self.tilt_bias = Some(self.tilt_bias() - c * crate::units::GRAVITY as f32);
        }
        let config = &self.design.spectral.config;
        let seen = |f: &crate::health::suspension::Finding| {
            ELEMENTS
                .iter()
                .zip(config.observable)
                .any(|(&e, o)| o && e == f.element)
        };
        if let Some(f) = finding.filter(seen) {
            self.emit(
                t,
                s,
                EventKind::SuspensionFault {
                    element: f.element,
                    fraction: f.fraction,
                },
            );
        }
        self.judge(t, s, false);
        true
    }

    /// Every element's verdict again (see
    /// [`crate::health::suspension::verdict`]); a `suspension_state` event
    /// for each that changed. `too_slow`: the train stands or crawls.
    fn judge(&mut self, t: f64, s: f64, too_slow: bool) {
        let config = &self.design.spectral.config;
        let scored_m = self.suspension.scored_m();
        if scored_m >= config.warmup_m {
            self.evidence_lost = false;
        }
        let sensor_fault = self.evidence_lost || self.health.active().any_poisoning();
        let finding = self.suspension.reported();
        let on = Some((scored_m.to_bits(), finding, too_slow, sensor_fault));
        if on == self.judged_on {
            return; // nothing the verdicts depend on moved
        }
        self.judged_on = on;
        let evidence = Evidence {
            margins: self.suspension.margins(),
            healthy_margins: self.suspension.healthy_margins(),
            scored_m,
            finding,
            sensor_fault,
            too_slow,
        };
        let changed = self.verdicts.update(config, &evidence);
        if changed != 0 {
            self.emit_verdicts(t, s, changed);
        }
    }

    /// `suspension_state` events for the elements whose bit is set.
    fn emit_verdicts(&mut self, t: f64, s: f64, elements: u8) {
        for e in 0..ELEMENTS.len() {
            if elements & (1 << e) != 0 {
                self.emit(t, s, verdict_event(&self.verdicts, e));
            }
        }
    }

    fn track_step(&mut self, t: f64, s: f64, speed: f32, rail: f32) {
        // Section and alert positions are the track analysis' own, shifted to the monitor's distance.
        let origin = *self.track_origin_m.get_or_insert(s);
        self.track.set_settling(t < self.settle_until_s);
        self.track.push(t, speed, rail);
        self.drain_track(t, origin);
    }

    /// The track analysis' events as the monitor's, at time `t`, positions
    /// shifted by `origin` to the monitor's distance.
    fn drain_track(&mut self, t: f64, origin: f64) {
        while let Some(e) = self.track.pop_event() {
            // Sections as EN 13848 has them (zero-phase); alerts of both
            // kinds, the causal at once.
            let (kind, at) = match e {
                TrackEvent::Section(st) if st.zero_phase => (
                    EventKind::Section {
                        start_m: origin + st.start_m,
                        length_m: st.length_m as f32,
                        std_m: st.std_m,
                        peak_m: st.peak_m,
                        settling: st.settling,
                    },
                    origin + st.start_m + st.length_m,
                ),
                TrackEvent::Section(_) => continue,
                TrackEvent::Alert(a) => (
                    EventKind::TrackAlert {
                        peak_m: a.peak_m,
                        limit_m: a.limit_m,
                        zero_phase: a.zero_phase,
                    },
                    origin + a.at_m,
                ),
            };
            self.emit(t, at, kind);
        }
    }

    fn comfort_step(&mut self, t: f64, s: f64, floor: &[f32; FLOOR_POINTS], settled: bool) {
        let mut weighted = [(0.0f32, 0.0f32); FLOOR_POINTS];
        for (w, (c, &a)) in weighted.iter_mut().zip(self.comfort.iter_mut().zip(floor)) {
            *w = (c.wb.process(a), c.wk.process(a));
        }
        let warm = self
            .comfort
            .iter()
            .all(|c| c.wb.is_settled() && c.wk.is_settled());
        if !(settled && warm) {
            // Restart the interval: nothing unsettled enters a figure.
            for c in &mut self.comfort {
                c.sum_wb2 = 0.0;
                c.sum_wk2 = 0.0;
            }
            self.comfort_samples = 0;
            return;
        }
        if self.comfort_samples == 0 {
            self.comfort_start_s = t;
        }
        for (c, &(wb, wk)) in self.comfort.iter_mut().zip(&weighted) {
            c.sum_wb2 += f64::from(wb * wb);
            c.sum_wk2 += f64::from(wk * wk);
        }
        self.comfort_samples += 1;
        let interval = self.design.config.comfort_interval_s * self.design.observer_rate_hz;
        if f64::from(self.comfort_samples) + 0.5 < interval {
            return;
        }
        let n = f64::from(self.comfort_samples);
        const POINTS: [FloorPoint; FLOOR_POINTS] =
            [FloorPoint::Front, FloorPoint::Centre, FloorPoint::Rear];
        for p in 0..FLOOR_POINTS {
            let c = &mut self.comfort[p];
            let wb = libm::sqrt(c.sum_wb2 / n) as f32;
            let wk = libm::sqrt(c.sum_wk2 / n) as f32;
            c.sum_wb2 = 0.0;
            c.sum_wk2 = 0.0;
            self.emit(
                t,
                s,
                EventKind::Comfort {
                    point: POINTS[p],
                    wb_rms_m_s2: wb,
                    wk_rms_m_s2: wk,
                    n_mv: None,
                    // EN 12299 §5: C_Cz = 2 · a_wb,rms over 5 s.
                    cc_z: 2.0 * wb,
                },
            );
        }
        self.comfort_samples = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A gap of 1.9 s: bridged (no estimator reset for a sensor fault), its
    /// first [`MAX_PREDICTED_FILL_SAMPLES`] predicted and the rest only
    /// counted, so that the push ending it runs a bounded number of observer
    /// steps; the observer restarts blind and estimates again after it.
    #[test]
    fn a_long_gap_is_bridged_with_bounded_work() {
        use crate::messages::sample::{Sample, Validity};
        let config = MonitorConfig::new(crate::vehicle::presets::AALRT.params, 1000.0);
        let design = MonitorDesign::new(&config).unwrap();
        let mut monitor = Monitor::new(&design).unwrap();
        let mut seed = 1u32;
        let mut sample = |k: u32| {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let noise = (seed >> 8) as f32 / (1 << 24) as f32 * 2e-3 - 1e-3;
            Sample {
                time_s: f64::from(k) * 1e-3,
                accel_m_s2: [noise, -noise, 9.80665 + noise],
                speed_m_s: 40.0 / 3.6,
                validity: Validity::OK,
                carbody_z_m_s2: None,
            }
        };
        let mut reasons = heapless::Vec::<ResetReason, 16>::new();
        let drain = |m: &mut Monitor<'_>, reasons: &mut heapless::Vec<ResetReason, 16>| {
            while let Some(e) = m.pop_event() {
                if let EventKind::FilterReset { reason } = e.kind {
                    reasons.push(reason).expect("a few resets");
                }
            }
        };
        for k in 0..5000 {
            monitor.push(&sample(k));
        }
        drain(&mut monitor, &mut reasons);
        let gap = 1900;
        let before = monitor.counters();
        monitor.push(&sample(5000 + gap));
        let after = monitor.counters();
        drain(&mut monitor, &mut reasons);
        assert_eq!(after.filled - before.filled, gap);
        let steps = after.observer_steps - before.observer_steps;
        let bound = MAX_PREDICTED_FILL_SAMPLES / design.decimation + 2;
        assert!(
            steps <= bound,
            "{steps} observer steps in one push (at most {bound})"
        );
        for k in 5001 + gap..9000 + gap {
            monitor.push(&sample(k));
        }
        drain(&mut monitor, &mut reasons);
        assert!(
            !reasons.contains(&ResetReason::SensorFault),
            "bridged, not reset: {reasons:?}"
        );
        assert!(reasons.contains(&ResetReason::Blind), "{reasons:?}");
        let e = monitor.estimate();
        assert!(e.time_s > 8.8 && e.settled, "estimating again: {e:?}");
    }

    /// A 20 s outage of the speed signal: the monitor's odometry stops
    /// after [`SPEED_HOLD_S`], and so does the track analysis' (one odometry
    /// for every event): no section is placed beyond the distance the
    /// monitor has run. Taking the outage as unknown, the analysis bridged
    /// it by the trapezoid of the speeds at its two ends, 200 m ahead.
    /// The sections' largest end so far, which is never beyond the
    /// monitor's distance.
    fn take_sections(monitor: &mut Monitor, last_end: &mut f64) {
        while let Some(e) = monitor.pop_event() {
            if let EventKind::Section {
                start_m, length_m, ..
            } = e.kind
            {
                *last_end = last_end.max(start_m + f64::from(length_m));
                assert!(
                    *last_end <= monitor.distance_m(),
                    "a section ends at {last_end} m, the monitor has run {} m",
                    monitor.distance_m()
                );
            }
        }
    }

    #[test]
    fn track_sections_keep_the_monitors_odometry_through_a_speed_outage() {
        use crate::messages::sample::{Sample, Validity};
        let config = MonitorConfig::new(crate::vehicle::presets::AALRT.params, 1000.0);
        let design = MonitorDesign::new(&config).unwrap();
        let mut monitor = Monitor::new(&design).unwrap();
        let (mut seed, speed) = (7u32, 40.0 / 3.6);
        let mut last_end = 0.0f64;
        for k in 0..80_000u32 {
            let t = f64::from(k) * 1e-3;
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let noise = (seed >> 8) as f32 / (1 << 24) as f32 * 2e-3 - 1e-3;
            // A rail wave of 10 m, 1 mm: sections with something in them.
            let z = 2e-3 * (core::f64::consts::TAU * speed * t / 10.0).sin() as f32;
            let unknown = (20.0..40.0).contains(&t);
            let sample = Sample {
                time_s: t,
                accel_m_s2: [noise, -noise, 9.80665 + noise + z],
                speed_m_s: if unknown { f32::NAN } else { speed as f32 },
                validity: Validity {
                    speed_unknown: unknown,
                    ..Validity::OK
                },
                carbody_z_m_s2: None,
            };
            monitor.push(&sample);
            take_sections(&mut monitor, &mut last_end);
        }
        // (The zero-phase D1 waits 860 m for its far end: the run's end
        // reports it.)
        while monitor.finish(80.0) {
            take_sections(&mut monitor, &mut last_end);
        }
        take_sections(&mut monitor, &mut last_end);
        // It ran 80 s at 11.1 m/s, 18 s of them blind to the odometry.
        let run = monitor.distance_m();
        assert!((run - 62.0 * speed).abs() < 2.0, "{run} m");
        assert!(last_end > run - 120.0, "sections reported to {last_end} m");
    }

    #[test]
    fn the_spectral_design_alone_is_the_monitors() {
        let mut config = MonitorConfig::new(crate::vehicle::presets::AALRT.params, 1000.0);
        config.mount_h_m = 0.05;
        let design = MonitorDesign::new(&config).unwrap();
        assert_eq!(
            MonitorDesign::spectral_only(&config).unwrap(),
            design.spectral
        );
        config.sample_rate_hz = 50.0;
        assert_eq!(
            MonitorDesign::spectral_only(&config),
            Err(ConfigError::SampleRate)
        );
    }

    /// The tilt fit against the board's exact projection (`f_x = F sin θ`,
    /// `f_z = F cos θ`): a bogie pitched by θ, its vertical acceleration
    /// swinging by ±0.9 g within the block, biases on both axes. The fit is
    /// `g tan θ`; the forward axis's plain mean carries `θ ā` besides.
    #[test]
    fn the_tilt_fit_divides_out_the_vertical_acceleration() {
        let g = crate::units::GRAVITY as f32;
        let (theta, bias) = (2e-3f32, [0.05f32, -0.2]);
        let accels = [0.9 * g, -0.9 * g, 0.3 * g, -0.1 * g];
        let mut block = Block::default();
        let mut plain = 0.0;
        for a in accels {
            let f = g + a;
            let y = [f * theta.cos() - g + bias[0], f * theta.sin() + bias[1]];
            block.add_tilt(&y, bias);
            plain += (y[1] - bias[1]) / accels.len() as f32;
        }
        let want = g * theta.tan();
        let got = block.tilt(accels.len() as u32).unwrap();
        assert!((got - want).abs() < 1e-4 * want, "{got} against {want}");
        assert!((plain - want).abs() > 0.04 * want, "{plain} against {want}");
    }

    /// A block whose vertical axis reads under g/10 r.m.s. (a bogie
    /// falling away) has no tilt; just over, it has.
    #[test]
    fn a_block_without_gravity_has_no_tilt() {
        let g = crate::units::GRAVITY as f32;
        let tilt = |f: f32| {
            let mut block = Block::default();
            for _ in 0..4 {
                block.add_tilt(&[f - g, 1e-3 * f], [0.0; MEASUREMENTS]);
            }
            block.tilt(4)
        };
        assert_eq!(tilt(0.0), None);
        assert_eq!(tilt(0.09 * g), None);
        let just_over = tilt(0.11 * g).unwrap();
        assert!((just_over - 1e-3 * g).abs() < 1e-6 * g, "{just_over}");
    }
}
