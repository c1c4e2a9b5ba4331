//! Sensor-health checks: a per-sample state machine that decides whether a
//! [`Sample`] may be used by the estimator and reports sensor faults once at
//! onset and once when cleared.
//!
//! # Checks
//!
//! | kind | condition on a sample | poisons the data |
//! |---|---|---|
//! | [`Saturation`] | `validity.saturated`, or a finite axis with `|a| ≥ full_scale − margin` | yes |
//! | [`Stuck`] | an axis holds exactly the same value for more than `stuck_samples` samples in a row | yes |
//! | [`MissingSamples`] | `validity.missing` | yes |
//! | [`NotFinite`] | NaN/inf in the time, the accelerations (unless `missing`) or the speed (unless `speed_unknown`) | yes |
//! | [`TimeGap`] | time step `> max_step_ratio ×` the nominal period, or `≤ 0` (time standing still or going backwards) | no |
//! | [`BiasDrift`] | the slow mean of an axis is off its expected static value by more than the tolerance | no |
//! | [`SpeedUnknown`] | `validity.speed_unknown` | no |
//!
//! [`Verdict::usable`] is `false` while any *poisoning* fault is active
//! (including its clearing period). The informational kinds leave the
//! accelerations themselves trustworthy: after a [`TimeGap`] the estimator
//! should re-initialise or propagate over the gap itself, [`BiasDrift`] is a
//! gross plausibility check whose remedy is recalibration, and
//! [`SpeedUnknown`] only affects speed-dependent processing.
//!
//! # Debouncing
//!
//! Every kind runs the same debouncer: the first bad sample while the kind is
//! inactive raises it ([`HealthEvent::Onset`]), any further bad sample keeps
//! it raised, and it clears ([`HealthEvent::Cleared`]) only after
//! `clear_samples` consecutive good samples. So each kind produces at most one
//! onset per `clear_samples + 1` samples, however intermittent the fault:
//! never an event storm. Onset latency is one sample for every kind except
//! [`Stuck`] (`stuck_samples + 1` samples, 51 ms by default at 1 kHz) and
//! [`BiasDrift`] (see below).
//!
//! # Stuck: false-alarm reasoning
//!
//! The ADXL355 at ±8 g has a 20-bit output, LSB = 16 g / 2²⁰ ≈ 15.3 µg
//! ≈ 1.5·10⁻⁴ m/s², and a noise density of 25 µg/√Hz; at 1 kHz output rate
//! (≈ 250 Hz bandwidth) the noise is ≈ 400 µg rms ≈ 25 LSB even on a
//! perfectly still car, more with vibration. Two successive independent
//! readings are then exactly equal with probability ≈ 1/(2√π·25) ≈ 1 %, so a
//! run of 51 equal readings has probability ≈ 10⁻¹⁰⁰: a real sensor never
//! does it, and a repeating value means a frozen register, a driver returning
//! a stale buffer, or a dead axis. `f32` represents every 20-bit code at ±8 g
//! exactly, so the conversion does not create repeats. If the driver polls
//! faster than the output data rate (repeating each reading `r` times),
//! `stuck_samples` must be well above `r`. Samples that are saturated on the
//! axis (a clipped axis legitimately repeats the rail value), missing or
//! non-finite break the run.
//!
//! # Bias drift
//!
//! Each axis is block-averaged over [`BIAS_BLOCK_SAMPLES`] usable samples and
//! the block means feed an exponential average with time constant
//! `bias_time_constant_s` (default 60 s). Blocking keeps the `f32` update
//! well above rounding (a per-sample gain of `1/60000` would be comparable to
//! one ulp of `g`). For the first blocks the gain is `1/n` (a plain running
//! mean) so the average starts from the data rather than from a guess; the
//! check is armed after [`BIAS_WARMUP_BLOCKS`] blocks (0.51 s at 1 kHz), which
//! catches a grossly wrong sensor at power-up. Expected values: `x, y = 0`,
//! `z = g·cos(tilt)`. The kind raises when an axis deviates by more than its
//! tolerance and is cleared when every axis is back within
//! [`BIAS_CLEAR_FRACTION`] × tolerance (hysteresis), plus the usual
//! `clear_samples`.
//!
//! This is the coarse gross check only: the real bias estimate comes from the
//! observer later. Because of the long time constant its latency is that of
//! the average, not one sample: a step `d` in an axis's mean is reported
//! after `τ·ln(d / (d − tol))` (17 s for `d = 2`, `tol = 0.5`, `τ = 60 s`),
//! within one block of the average crossing the tolerance. Sustained grades
//! and track cant show up as static x/y components (g·sin θ, 0.59 m/s² on a
//! 6 % grade): the tolerances must allow for the route.
//!
//! # Cost
//!
//! Constant work per sample, no allocation, no panics on any input.
//!
//! [`Saturation`]: SensorFaultKind::Saturation
//! [`Stuck`]: SensorFaultKind::Stuck
//! [`MissingSamples`]: SensorFaultKind::MissingSamples
//! [`TimeGap`]: SensorFaultKind::TimeGap
//! [`NotFinite`]: SensorFaultKind::NotFinite
//! [`BiasDrift`]: SensorFaultKind::BiasDrift
//! [`SpeedUnknown`]: SensorFaultKind::SpeedUnknown

use core::fmt;

use crate::sample::Sample;

/// Samples per block of the bias-drift average (64 ms at 1 kHz).
pub const BIAS_BLOCK_SAMPLES: u32 = 64;

/// Blocks averaged before the bias-drift check is armed (0.51 s at 1 kHz).
pub const BIAS_WARMUP_BLOCKS: u32 = 8;

/// A raised bias-drift fault clears only when every axis is within this
/// fraction of its tolerance (hysteresis against chatter at the threshold).
pub const BIAS_CLEAR_FRACTION: f32 = 0.8;

/// Standard gravity as `f32`, m/s².
const G: f32 = crate::GRAVITY as f32;

pub use crate::event::SensorFaultKind;

/// The bit of a kind in a [`FaultSet`].
const fn bit(kind: SensorFaultKind) -> u8 {
    1 << (kind as u8)
}

/// A change in a fault's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum HealthEvent {
    /// The fault became active.
    Onset(SensorFaultKind),
    /// The fault is no longer active (after the clearing period).
    Cleared(SensorFaultKind),
}

impl HealthEvent {
    /// The fault kind the event is about.
    pub const fn kind(self) -> SensorFaultKind {
        match self {
            Self::Onset(k) | Self::Cleared(k) => k,
        }
    }
}

impl fmt::Display for HealthEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Onset(k) => write!(f, "onset: {k}"),
            Self::Cleared(k) => write!(f, "cleared: {k}"),
        }
    }
}

/// The events of one sample: at most one per kind, in [`SensorFaultKind::ALL`]
/// order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct HealthEvents {
    slots: [Option<HealthEvent>; SensorFaultKind::COUNT],
    len: u8,
}

impl HealthEvents {
    /// Capacity: one event per kind.
    pub const CAPACITY: usize = SensorFaultKind::COUNT;

    /// Number of events.
    pub fn len(&self) -> usize {
        usize::from(self.len)
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The events in order.
    pub fn iter(&self) -> impl Iterator<Item = HealthEvent> + '_ {
        self.slots.iter().flatten().copied()
    }

    /// Whether `event` is among them.
    pub fn contains(&self, event: HealthEvent) -> bool {
        self.iter().any(|e| e == event)
    }

    fn push(&mut self, event: HealthEvent) {
        let i = self.len();
        if let Some(slot) = self.slots.get_mut(i) {
            *slot = Some(event);
            self.len += 1;
        }
    }
}

/// A set of fault kinds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FaultSet(u8);

impl FaultSet {
    /// No faults.
    pub const EMPTY: Self = Self(0);

    /// Whether `kind` is in the set.
    pub const fn contains(self, kind: SensorFaultKind) -> bool {
        self.0 & bit(kind) != 0
    }

    /// Whether the set is empty.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// Whether any kind in the set poisons the data.
    pub fn any_poisoning(self) -> bool {
        self.iter().any(SensorFaultKind::poisons_data)
    }

    /// The kinds in the set.
    pub fn iter(self) -> impl Iterator<Item = SensorFaultKind> {
        SensorFaultKind::ALL
            .into_iter()
            .filter(move |k| self.contains(*k))
    }

    fn insert(&mut self, kind: SensorFaultKind) {
        self.0 |= bit(kind);
    }
}

/// What [`SensorHealth::check`] says about one sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Verdict {
    /// The estimator may use the sample: no data-poisoning fault is active.
    pub usable: bool,
    /// The faults active after this sample.
    pub active: FaultSet,
    /// Onsets and recoveries at this sample.
    pub events: HealthEvents,
}

/// Per-kind counters (saturating).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FaultCounters {
    /// Onsets reported.
    pub onsets: u32,
    /// Samples on which the kind's condition held.
    pub bad_samples: u32,
}

/// Thresholds of the checks. [`Default`] suits an ADXL355 at ±8 g sampled at
/// 1 kHz.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "bake", derive(databake::Bake), databake(path = railmon_core::sensor_health))]
pub struct SensorHealthConfig {
    /// Nominal sample period, s. Default 1 ms.
    pub sample_period_s: f32,
    /// Full-scale range of the accelerometer, m/s². Default 8 g.
    pub full_scale_m_s2: f32,
    /// An axis with `|a| ≥ full_scale − margin` counts as saturated, m/s².
    /// Default 2 % of full scale (1.57 m/s²): more than the ADXL355's zero-g
    /// offset (±75 mg) plus sensitivity tolerance, so a clipped axis whose
    /// rail reads short of nominal after calibration is still caught.
    pub saturation_margin_m_s2: f32,
    /// Stuck when an axis repeats one value for more than this many samples.
    /// Default 50 (see the module docs for the false-alarm reasoning).
    pub stuck_samples: u32,
    /// A time step longer than this multiple of the period is a gap.
    /// Default 1.5 (tolerates clock jitter, catches one dropped sample).
    pub max_step_ratio: f32,
    /// Time constant of the bias-drift average, s. Default 60 s.
    pub bias_time_constant_s: f32,
    /// Residual tilt of the mounting from level, rad: the expected static
    /// z is `g·cos(tilt)`. Default 0.
    pub tilt_rad: f32,
    /// Allowed deviation of each axis's slow mean (x, y, z) from its
    /// expected static value, m/s². Default 0.5 on each.
    pub bias_tolerance_m_s2: [f32; 3],
    /// Consecutive good samples before a fault is reported cleared.
    /// Default 100 (0.1 s at 1 kHz).
    pub clear_samples: u32,
}

impl SensorHealthConfig {
    /// The defaults, as a constant.
    pub const DEFAULT: Self = Self {
        sample_period_s: 1e-3,
        full_scale_m_s2: 8.0 * G,
        saturation_margin_m_s2: 0.02 * 8.0 * G,
        stuck_samples: 50,
        max_step_ratio: 1.5,
        bias_time_constant_s: 60.0,
        tilt_rad: 0.0,
        bias_tolerance_m_s2: [0.5; 3],
        clear_samples: 100,
    };

    /// Checks every field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positive = |v: f32| v.is_finite() && v > 0.0;
        if !positive(self.sample_period_s) {
            return Err(ConfigError::SamplePeriod);
        }
        if !positive(self.full_scale_m_s2) {
            return Err(ConfigError::FullScale);
        }
        let m = self.saturation_margin_m_s2;
        if !(m.is_finite() && m >= 0.0 && m < self.full_scale_m_s2) {
            return Err(ConfigError::SaturationMargin);
        }
        if self.stuck_samples == 0 {
            return Err(ConfigError::StuckSamples);
        }
        if !(self.max_step_ratio.is_finite() && self.max_step_ratio > 1.0) {
            return Err(ConfigError::MaxStepRatio);
        }
        if !positive(self.bias_time_constant_s) {
            return Err(ConfigError::BiasTimeConstant);
        }
        let t = self.tilt_rad;
        if !(t.is_finite() && libm::fabsf(t) < core::f32::consts::FRAC_PI_2) {
            return Err(ConfigError::Tilt);
        }
        if !self.bias_tolerance_m_s2.iter().all(|&v| positive(v)) {
            return Err(ConfigError::BiasTolerance);
        }
        if self.clear_samples == 0 {
            return Err(ConfigError::ClearSamples);
        }
        Ok(())
    }
}

impl Default for SensorHealthConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A [`SensorHealthConfig`] field that is out of range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ConfigError {
    /// `sample_period_s` is not finite and positive.
    SamplePeriod,
    /// `full_scale_m_s2` is not finite and positive.
    FullScale,
    /// `saturation_margin_m_s2` is not in `[0, full_scale)`.
    SaturationMargin,
    /// `stuck_samples` is zero.
    StuckSamples,
    /// `max_step_ratio` is not finite and greater than 1.
    MaxStepRatio,
    /// `bias_time_constant_s` is not finite and positive.
    BiasTimeConstant,
    /// `tilt_rad` is not finite with `|tilt| < π/2`.
    Tilt,
    /// A `bias_tolerance_m_s2` entry is not finite and positive.
    BiasTolerance,
    /// `clear_samples` is zero.
    ClearSamples,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::SamplePeriod => "sample period must be finite and positive",
            Self::FullScale => "full-scale range must be finite and positive",
            Self::SaturationMargin => "saturation margin must be in [0, full scale)",
            Self::StuckSamples => "stuck sample count must be at least 1",
            Self::MaxStepRatio => "maximum time-step ratio must be finite and above 1",
            Self::BiasTimeConstant => "bias time constant must be finite and positive",
            Self::Tilt => "tilt must be finite and less than pi/2 in magnitude",
            Self::BiasTolerance => "bias tolerances must be finite and positive",
            Self::ClearSamples => "clear sample count must be at least 1",
        })
    }
}

impl core::error::Error for ConfigError {}

/// One kind's debouncer and counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Track {
    active: bool,
    good_run: u32,
    counters: FaultCounters,
}

impl Track {
    /// `Some(true)` on onset, `Some(false)` on clearing.
    fn step(&mut self, bad: bool, clear_after: u32) -> Option<bool> {
        if bad {
            self.counters.bad_samples = self.counters.bad_samples.saturating_add(1);
            self.good_run = 0;
            if !self.active {
                self.active = true;
                self.counters.onsets = self.counters.onsets.saturating_add(1);
                return Some(true);
            }
        } else if self.active {
            self.good_run = self.good_run.saturating_add(1);
            if self.good_run >= clear_after {
                self.active = false;
                self.good_run = 0;
                return Some(false);
            }
        }
        None
    }
}

/// The sensor-health state machine. See the module docs.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorHealth {
    max_step_s: f64,
    saturation_threshold: f32,
    stuck_samples: u32,
    clear_samples: u32,
    expected: [f32; 3],
    bias_tolerance: [f32; 3],
    bias_gain: f32,

    tracks: [Track; SensorFaultKind::COUNT],
    prev_time_s: Option<f64>,
    last_value: [f32; 3],
    run: [u32; 3],
    block_sum: [f32; 3],
    block_len: u32,
    blocks: u32,
    slow_mean: [f32; 3],
    bias_out: bool,
}

impl SensorHealth {
    /// A checker in the all-healthy state.
    pub fn new(config: &SensorHealthConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        let block_s = config.sample_period_s * BIAS_BLOCK_SAMPLES as f32;
        Ok(Self {
            max_step_s: f64::from(config.sample_period_s) * f64::from(config.max_step_ratio),
            saturation_threshold: config.full_scale_m_s2 - config.saturation_margin_m_s2,
            stuck_samples: config.stuck_samples,
            clear_samples: config.clear_samples,
            expected: [0.0, 0.0, G * libm::cosf(config.tilt_rad)],
            bias_tolerance: config.bias_tolerance_m_s2,
            bias_gain: (block_s / config.bias_time_constant_s).min(1.0),
            tracks: [Track::default(); SensorFaultKind::COUNT],
            prev_time_s: None,
            last_value: [0.0; 3],
            run: [0; 3],
            block_sum: [0.0; 3],
            block_len: 0,
            blocks: 0,
            slow_mean: [0.0; 3],
            bias_out: false,
        })
    }

    /// Checks one sample, updates the state, and says whether the sample
    /// may be used and which faults started or ended.
    pub fn check(&mut self, s: &Sample) -> Verdict {
        use SensorFaultKind as K;
        let v = s.validity;
        let a = s.accel_m_s2;
        let measured = !v.missing;

        let accel_finite = a.iter().all(|x| x.is_finite());
        let not_finite = !s.time_s.is_finite()
            || (measured && !accel_finite)
            || (!v.speed_unknown && !s.speed_m_s.is_finite());

        let thr = self.saturation_threshold;
        let axis_saturated = |x: f32| x.is_finite() && libm::fabsf(x) >= thr;
        let saturation = v.saturated || (measured && a.iter().any(|&x| axis_saturated(x)));

        // Stuck: run length of exactly equal values per axis.
        for i in 0..3 {
            let x = a[i];
            if !measured || v.saturated || !x.is_finite() || axis_saturated(x) {
                self.run[i] = 0;
            } else if self.run[i] > 0 && x == self.last_value[i] {
                self.run[i] = self.run[i].saturating_add(1);
            } else {
                self.run[i] = 1;
                self.last_value[i] = x;
            }
        }
        let stuck = self.run.iter().any(|&r| r > self.stuck_samples);

        // Time: compare with the last finite time stamp, whatever it was, so
        // that a single wild stamp costs two bad steps, not a long fault.
        let mut time_gap = false;
        if s.time_s.is_finite() {
            if let Some(prev) = self.prev_time_s {
                let dt = s.time_s - prev;
                let in_step = dt > 0.0 && dt <= self.max_step_s; // false for NaN
                time_gap = !in_step;
            }
            self.prev_time_s = Some(s.time_s);
        }

        // Bias drift is decided below from the slow mean; bus errors are the
        // driver's to report (a sample it could not read arrives `missing`).
        let mut bad = [false; K::COUNT];
        bad[K::Saturation.index()] = saturation;
        bad[K::Stuck.index()] = stuck;
        bad[K::MissingSamples.index()] = v.missing;
        bad[K::TimeGap.index()] = time_gap;
        bad[K::NotFinite.index()] = not_finite;
        bad[K::SpeedUnknown.index()] = v.speed_unknown;

        let mut events = HealthEvents::default();
        let mut active = FaultSet::EMPTY;
        let clear = self.clear_samples;
        let poisoned_now = K::ALL.iter().any(|k| k.poisons_data() && bad[k.index()]);

        // The slow mean takes only samples that are good themselves and not
        // inside a poisoning fault.
        let poisoned_before = K::ALL
            .iter()
            .any(|k| k.poisons_data() && self.tracks[k.index()].active);
        if !poisoned_now && !poisoned_before {
            self.feed_bias(a);
        }

        for kind in K::ALL {
            let i = kind.index();
            let b = if kind == K::BiasDrift {
                self.bias_out
            } else {
                bad[i]
            };
            match self.tracks[i].step(b, clear) {
                Some(true) => events.push(HealthEvent::Onset(kind)),
                Some(false) => events.push(HealthEvent::Cleared(kind)),
                None => {}
            }
            if self.tracks[i].active {
                active.insert(kind);
            }
        }

        Verdict {
            usable: !active.any_poisoning(),
            active,
            events,
        }
    }

    fn feed_bias(&mut self, a: [f32; 3]) {
        for i in 0..3 {
            self.block_sum[i] += a[i];
        }
        self.block_len += 1;
        if self.block_len < BIAS_BLOCK_SAMPLES {
            return;
        }
        self.blocks = self.blocks.saturating_add(1);
        let gain = (1.0 / self.blocks as f32).max(self.bias_gain);
        for i in 0..3 {
            let block_mean = self.block_sum[i] / BIAS_BLOCK_SAMPLES as f32;
            self.slow_mean[i] += gain * (block_mean - self.slow_mean[i]);
            self.block_sum[i] = 0.0;
        }
        self.block_len = 0;
        if self.blocks >= BIAS_WARMUP_BLOCKS {
            let scale = if self.tracks[SensorFaultKind::BiasDrift.index()].active {
                BIAS_CLEAR_FRACTION
            } else {
                1.0
            };
            self.bias_out = (0..3).any(|i| {
                libm::fabsf(self.slow_mean[i] - self.expected[i]) > scale * self.bias_tolerance[i]
            });
        }
    }

    /// Whether `kind` is active.
    pub fn is_active(&self, kind: SensorFaultKind) -> bool {
        self.tracks[kind.index()].active
    }

    /// The active faults.
    pub fn active(&self) -> FaultSet {
        let mut set = FaultSet::EMPTY;
        for kind in SensorFaultKind::ALL {
            if self.is_active(kind) {
                set.insert(kind);
            }
        }
        set
    }

    /// Counters of `kind` since construction.
    pub fn counters(&self, kind: SensorFaultKind) -> FaultCounters {
        self.tracks[kind.index()].counters
    }

    /// The slow (bias-drift) mean of each axis, m/s², once armed.
    pub fn slow_mean(&self) -> Option<[f32; 3]> {
        (self.blocks >= BIAS_WARMUP_BLOCKS).then_some(self.slow_mean)
    }
}
