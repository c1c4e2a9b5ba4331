//! The onboard monitor: the pipeline a board or the simulator feeds sample by
//! sample, and the events it emits.
//!
//! ```text
//! Sample ─▶ sensor health ─▶ block average (1/D) ─┬─ observer ─┬─ rail under wheelset 1 ─▶ track quality
//!                                                 │            ├─ carbody floor accel.   ─▶ comfort
//!                                                 │            └─ own past estimates     ─▶ rail under bogie 2
//!                                                 └─ z and x: periodograms ─▶ spectral comparison
//!                                                      (13 hypotheses)      ─▶ suspension health
//! ```
//!
//! Design ([`MonitorDesign::new`], f64, heavy: the observer's Riccati
//! solutions at 8 speeds, the 13 hypotheses' responses to the rail) is separate from running ([`Monitor::new`] borrows a
//! design), so a board can keep a design computed off-line in flash, and a
//! host computes the same design at start-up: the per-sample code is the same
//! `f32` arithmetic on both.
//!
//! The observers run at the sample rate divided by [`MonitorDesign::decimation`]
//! (about 250 Hz), on the mean of each block of samples: the velocity
//! difference over the block, with the state at the block's end (see
//! [`observer`]). A block with any sample that
//! is unusable (a data-poisoning sensor fault, or missing) is not used: the
//! observers only predict through it.
//!
//! Every capacity is a constant: [`EVENT_CAPACITY`] events queued (oldest
//! dropped first, counted), [`MAX_FILL_SAMPLES`] samples bridged over a gap.

use crate::comfort::{ComfortError, Weighting, WeightingDesign, WeightingFilter};
use crate::event::{Event, EventKind, FloorPoint, ResetReason, SensorFaultKind};
use crate::model::{self, ModelError, Vertical6};
use crate::observer::{
    self, DesignError, Filter, FilterDesign, FloorRows, ObserverConfig, RearInputs, Update, BIAS_X,
    BIAS_Z, FLOOR_POINTS, KNOWN, MEASUREMENTS, STATES, W1, W1_RATE,
};
use crate::params::{Param, ParamError, VehicleParams};
use crate::response::Mount;
use crate::sample::Sample;
use crate::sensor_health::{self, HealthEvent, SensorHealth, SensorHealthConfig};
use crate::spectral::{SpectralConfig, SpectralDesign, SpectralError, SpectralHealth};
use crate::suspension::HYPOTHESES;
use crate::track::{self, TrackConfig, TrackDesign, TrackEvent, TrackQuality};

/// Events the queue holds before the oldest is dropped.
pub const EVENT_CAPACITY: usize = 64;
/// Longest run of missing samples bridged by prediction; a longer gap resets
/// the estimator.
pub const MAX_FILL_SAMPLES: u32 = 2000;
/// Target observer rate, Hz.
pub const OBSERVER_RATE_HZ: f64 = 250.0;
/// Mean normalised innovation squared (over about a second) above which the
/// healthy observer counts as diverged (χ²(2) has mean 2).
pub const DIVERGED_NIS: f32 = 200.0;
/// Each step's NIS enters that mean clipped at this. A diverging filter's
/// NIS grows without bound, so every step then counts 400 and the mean still
/// crosses [`DIVERGED_NIS`] after `ln 2 × 250` steps (0.7 s at 250 Hz); but one
/// step of a healthy filter on rough track, where short waves beyond the
/// shaping filter's roll-off give innovations of up to 46 σ (NIS 2100:
/// measured on FRA 4 at 20 km/h with `--mismatch 10`, where the unclipped
/// mean crossed 200 and reset a healthy filter twice in 390 m), moves the
/// mean by at most 400/250 = 1.6. A bias step, the fast way a sensor makes
/// the innovations jump, is caught by the sensor checks within 0.6 s anyway.
pub const NIS_CLIP: f32 = 2.0 * DIVERGED_NIS;
/// After a reset or a sensor fault, estimates are held back from the
/// comfort and suspension analyses for this long, s.
pub const RESETTLE_S: f64 = 3.0;

/// A blind stretch (observer steps with no usable measurement) longer than
/// this ends in a restart from the prior mean that keeps the learnt bias
/// and the suspension evidence, s. Five observer steps: a dropped block or
/// two is bridged by prediction.
///
/// Why not predict through: the rail estimate's *level* is unobserved,
/// because the rear wheelsets' rails are the filter's own delayed
/// estimates, so a level or slope error of wheelset 1 is one of all four
/// and no measurement sees it. With the former bias walk (1e-5, see
/// [`ObserverConfig::bias_walk`]) it drifted −1.9 m in 1 km of FRA 5 at
/// 70 km/h (now within ±65 mm). Outside the D1 band that does no harm; but
/// in a prediction the prior pulls the level back unopposed, at up to
/// 20 mm/m, and a blind stretch of only 0.1 s (a non-finite sample and the
/// check's 0.1 s to clear) kept the D1 error over issue 5's tolerance for
/// 5.8 s at 70 km/h on FRA 5; the restart is within it in 0.9 s. Measured
/// then over short faults (nan 4 ms / 50 ms / 0.3 s, missing 10 / 50 /
/// 200 ms, FRA 4, 5, German low, 20 / 40 / 70 km/h): worst 4.13 s (bridged
/// 6.07 s, 3 over 5 s; with 0.25 s here, 5.99 s, 2 over); with the bias
/// walk now, 3.90 s (`scripts/evaluate_sensor_faults.py`).
pub const BLIND_RESTART_S: f64 = 0.02;

/// Measurements averaged to start the bias estimates after a (re)start, s.
pub const BIAS_WARMUP_S: f64 = 2.0;

/// While the speed is unknown, the last known speed is held for this long
/// (distance, observer schedule and the rear-rail delay line go on with it);
/// past it the observers stop, s.
///
/// Stopping loses the position for good (the distance then lags by `v·t`,
/// 22 m after 2 s at 40 km/h), holding only errs by the speed change over
/// the hold: `½·a·t²`, 2.6 m after 2 s of an LRV's service braking of about
/// 1.3 m/s² (an assumed typical figure, not from the thesis) and nothing at
/// constant speed. A longer outage needs the train's odometer to re-anchor
/// the position, which is outside the monitor.
pub const SPEED_HOLD_S: f64 = 2.0;

/// Time constant of the train's own acceleration as the monitor takes it
/// from the speed signal (a low-passed derivative), s. The forward axis
/// reads it beside the bogie's tilt: a tram braking at 1 m/s² is a tilt of
/// 0.1 rad to the observer, which diverged at every stop (14 resets in
/// 1.5 km with a stop every 300 m at 40 km/h). Its lag leaves `τ j` of a
/// jerk `j` on the forward axis, which the observer reads as the bogie's
/// pitch (0.01 m/s² is 1 mrad, 2 mm of rail over the wheelbase): on that
/// run the 100 m D1 peak error was 4.1 mm at τ = 50 ms, 1.7 at 20, 0.9 at
/// 10, 0.5 at 5. A shorter one passes more of a coarse speed signal's steps
/// (a step `Δv` adds `Δv/τ` for about `τ`): at 5 ms the board wants the
/// speed to 0.001 km/h (0.03 m/s² of ripple; 0.01 km/h steps leave 0.3).
pub const TRAIN_ACCEL_TAU_S: f64 = 0.005;

/// The slowest speed whose rail estimate the track analysis takes, m/s (15
/// km/h). D1's 3–25 m waves come at 0.04–0.33 Hz per m/s of speed (at
/// 2 m/s 0.08–0.67 Hz), where a rail's acceleration is too faint for the
/// accelerometer's noise and bias: on a tram stopping every 200 m (20 s)
/// the 100 m D1 peak error was 2.7 / 1.8 / 1.0 mm at 20 / 40 / 70 km/h
/// with every speed taken, 1.8 / 1.5 / 0.5 without those under 15 km/h.
pub const TRACK_MIN_SPEED_M_S: f32 = 15.0 / 3.6;

/// The most a train's speed is believed to change, m/s²: a light-rail
/// vehicle's emergency braking with track brakes is about 2.5–3. A speed
/// signal that jumps faster (a glitch, a stop signalled at once, a sliding
/// axle) is taken at this.
pub const TRAIN_ACCEL_MAX_M_S2: f32 = 3.0;

/// The train's longitudinal acceleration from its speed, m/s²: the change
/// of the speed over the time since it last changed (bounded by
/// [`TRAIN_ACCEL_MAX_M_S2`]), low-passed over [`TRAIN_ACCEL_TAU_S`]. A
/// board's speed may come as a message held between updates (the
/// firmware's serial speed: 10 Hz), so the derivative is taken between the
/// speed's changes, not between samples, and held until the next change
/// is overdue (half as long again as the last interval): then the speed is
/// steady and the acceleration 0. Also 0 until two speeds less than
/// [`SPEED_HOLD_S`] apart are known. (f32 throughout, on the
/// sample steps the monitor already takes: a board runs it every sample,
/// and f64 is software on its FPU.)
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct TrainAcceleration {
    /// The speed at its last change.
    last_speed: Option<f32>,
    /// Time since `last_speed` changed, s.
    since_s: f32,
    /// The time between its last two changes, s.
    interval_s: f32,
    value: f32,
}

impl TrainAcceleration {
    /// Takes a sample `dt` s after the last one, with the train's speed if
    /// known (m/s); the acceleration.
    fn update(&mut self, dt: f32, speed: Option<f32>) -> f32 {
        if dt.is_finite() && dt > 0.0 {
            self.since_s += dt;
        }
        let dt = self.since_s;
        let changed = match (speed, self.last_speed) {
            (Some(v), Some(v0)) => v != v0,
            (Some(_), None) => true,
            (None, _) => false,
        };
        if !changed {
            if dt > 1.5 * self.interval_s || dt > SPEED_HOLD_S as f32 {
                self.value = 0.0;
            }
            return self.value;
        }
        let (Some(v), Some(v0)) = (speed, self.last_speed) else {
            // The first speed known.
            self.last_speed = speed;
            self.since_s = 0.0;
            return self.value;
        };
        if dt > 0.0 && dt <= SPEED_HOLD_S as f32 {
            let bound = TRAIN_ACCEL_MAX_M_S2 * dt;
            let dv = (v - v0).clamp(-bound, bound);
            let tau = TRAIN_ACCEL_TAU_S as f32;
            self.value = if dt < tau {
                // a += (dt/τ)(Δv/dt − a)
                self.value + (dv - dt * self.value) * (1.0 / tau)
            } else {
                dv / dt
            };
        } else if dt > 0.0 {
            self.value = 0.0;
        } else {
            return self.value;
        }
        if !self.value.is_finite() {
            self.value = 0.0;
        }
        self.last_speed = Some(v);
        self.interval_s = dt;
        self.since_s = 0.0;
        self.value
    }
}

/// What the monitor is set up with.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "bake", derive(databake::Bake), databake(path = railmon_core::monitor))]
pub struct MonitorConfig {
    pub params: VehicleParams,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Observer settings; its mounting, rate and noise bandwidth are set by
    /// [`MonitorDesign::new`] from the fields below.
    pub observer: ObserverConfig,
    /// Accelerometer ahead of bogie 1's centre, m (default: above the
    /// leading wheelset).
    pub mount_x_m: Option<f64>,
    /// Accelerometer below bogie 1's centre, m.
    pub mount_h_m: f64,
    pub track: TrackConfig,
    pub health: SensorHealthConfig,
    /// The spectral comparison's decisions (see [`crate::spectral`]).
    pub suspension: SpectralConfig,
    /// Comfort reporting interval, s (EN 12299's 5 s).
    pub comfort_interval_s: f64,
    /// Below this speed the observers stop (and restart above it), m/s.
    pub min_speed_m_s: f32,
}

impl MonitorConfig {
    /// Defaults for `params` sampled at `sample_rate_hz`.
    pub fn new(params: VehicleParams, sample_rate_hz: f64) -> Self {
        let mut health = SensorHealthConfig::DEFAULT;
        health.sample_period_s = (1.0 / sample_rate_hz) as f32;
        Self {
            params,
            sample_rate_hz,
            observer: ObserverConfig::DEFAULT,
            mount_x_m: None,
            mount_h_m: 0.0,
            track: TrackConfig::default(),
            health,
            suspension: SpectralConfig::DEFAULT,
            comfort_interval_s: 5.0,
            min_speed_m_s: 2.0,
        }
    }
}

/// Why a monitor could not be set up.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ConfigError {
    SampleRate,
    Param(ParamError),
    Model(ModelError),
    Observer(DesignError),
    Suspension(SpectralError),
    Track(track::TrackConfigError),
    Health(sensor_health::ConfigError),
    Comfort(ComfortError),
    /// Bogie 2 is further behind wheelset 1 than the delay line holds.
    VehicleTooLong,
    ComfortInterval,
    MinSpeed,
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::SampleRate => f.write_str("sample rate must be in [100 Hz, 10 kHz]"),
            Self::Param(e) => e.fmt(f),
            Self::Model(e) => e.fmt(f),
            Self::Observer(e) => e.fmt(f),
            Self::Suspension(e) => e.fmt(f),
            Self::Track(e) => write!(f, "track: {e:?}"),
            Self::Health(e) => write!(f, "sensor health: {e:?}"),
            Self::Comfort(e) => write!(f, "comfort: {e:?}"),
            Self::VehicleTooLong => f.write_str("bogie 2 is too far behind wheelset 1"),
            Self::ComfortInterval => f.write_str("comfort interval must be in [1 s, 600 s]"),
            Self::MinSpeed => f.write_str("minimum speed must be in (0, 10 m/s]"),
        }
    }
}

impl core::error::Error for ConfigError {}

/// Everything computed from a [`MonitorConfig`] before the first sample.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "bake", derive(databake::Bake), databake(path = railmon_core::monitor))]
pub struct MonitorDesign {
    pub config: MonitorConfig,
    /// Samples per observer step.
    pub decimation: u32,
    /// Observer rate, Hz.
    pub observer_rate_hz: f64,
    /// The observer of the healthy vehicle.
    pub observer: FilterDesign,
    /// The suspension hypotheses' responses (see [`crate::suspension`]).
    pub spectral: SpectralDesign,
    pub floor: FloorRows,
    /// Wheelsets 3 and 4 behind wheelset 1, m.
    pub rear_lags_m: [f32; observer::LAGS],
    /// Floor positions ahead of the carbody centre, m.
    pub floor_x_m: [f32; FLOOR_POINTS],
    /// The track analysis' band-pass, for its resampling step.
    pub track: TrackDesign,
    /// The comfort weightings (Wb, Wk) at the observer rate.
    pub wb: WeightingDesign,
    pub wk: WeightingDesign,
}

impl MonitorDesign {
    /// Designs the monitor (f64; heavy).
    pub fn new(config: &MonitorConfig) -> Result<Self, ConfigError> {
        if !(1.0..=600.0).contains(&config.comfort_interval_s) {
            return Err(ConfigError::ComfortInterval);
        }
        if !(config.min_speed_m_s > 0.0 && config.min_speed_m_s <= 10.0) {
            return Err(ConfigError::MinSpeed);
        }
        config.health.validate().map_err(ConfigError::Health)?;
        let track = TrackDesign::new(&config.track).map_err(ConfigError::Track)?;
        let (m, oc, decimation) = observer_setup(config)?;
        let rate = oc.rate_hz;
        let observer = observer::design(&m, &oc).map_err(ConfigError::Observer)?;
        let spectral = spectral_design(&m, &oc, config)?;
        let floor = observer::floor_rows(&m).map_err(ConfigError::Observer)?;
        let rear_lags_m = [
            (m.wheel_x[0] - m.wheel_x[1]) as f32,
            (m.wheel_x[0] - m.wheel_x[2]) as f32,
            (m.wheel_x[0] - m.wheel_x[3]) as f32,
        ];
        if !RearInputs::<{ observer::REAR_CAPACITY }>::fits(rear_lags_m) {
            return Err(ConfigError::VehicleTooLong);
        }
        let bogie_x = 0.5 * (m.wheel_x[0] + m.wheel_x[1]);
        let wb = WeightingDesign::new(Weighting::Wb, rate).map_err(ConfigError::Comfort)?;
        let wk = WeightingDesign::new(Weighting::Wk, rate).map_err(ConfigError::Comfort)?;
        let mut config = *config;
        config.observer = oc;
        Ok(Self {
            config,
            decimation,
            observer_rate_hz: rate,
            observer,
            spectral,
            floor,
            rear_lags_m,
            floor_x_m: [bogie_x as f32, 0.0, -bogie_x as f32],
            track,
            wb,
            wk,
        })
    }

    /// The suspension comparison's design alone, as [`MonitorDesign::new`]
    /// makes it (a fraction of its cost), for studies that need only it.
    pub fn spectral_only(config: &MonitorConfig) -> Result<SpectralDesign, ConfigError> {
        let (m, oc, _) = observer_setup(config)?;
        spectral_design(&m, &oc, config)
    }
}

/// The monitor's model of `config`'s vehicle and its observer's settings,
/// the board's mounting and the observer's rate filled in, and the
/// decimation to that rate.
fn observer_setup(config: &MonitorConfig) -> Result<(Vertical6, ObserverConfig, u32), ConfigError> {
    let fs = config.sample_rate_hz;
    if !(100.0..=10_000.0).contains(&fs) {
        return Err(ConfigError::SampleRate);
    }
    let m = model::vertical6(&config.params).map_err(ConfigError::Param)?;
    let half_wheelbase = config
        .params
        .require(Param::BogieHalfWheelbase)
        .map_err(ConfigError::Param)?;
    let decimation = libm::round(fs / OBSERVER_RATE_HZ).max(1.0) as u32;
    let rate = fs / f64::from(decimation);
    let mut oc = config.observer;
    oc.mount_x_m = config.mount_x_m.unwrap_or(half_wheelbase);
    oc.mount_h_m = config.mount_h_m;
    oc.rate_hz = rate;
    oc.noise_bandwidth_hz = 0.5 * rate;
    Ok((m, oc, decimation))
}

/// The suspension comparison's design on `m` with the observer's settings.
fn spectral_design(
    m: &Vertical6,
    oc: &ObserverConfig,
    config: &MonitorConfig,
) -> Result<SpectralDesign, ConfigError> {
    // The sensor's own noise over the observer's band (the spectral
    // comparison has no use for the observer's model-error floor: what
    // vertical6 misses is in every hypothesis alike).
    let noise = oc.noise_density * libm::sqrt(oc.noise_bandwidth_hz);
    let mount = Mount {
        x_m: oc.mount_x_m,
        h_m: oc.mount_h_m,
    };
    SpectralDesign::new(m, oc, mount, oc.rate_hz, noise, &config.suspension)
        .map_err(ConfigError::Suspension)
}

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
    /// The first estimate since the observers (re)started from the prior:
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
    /// Samples inserted as missing to bridge time gaps.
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
}

impl Block {
    /// Adds one sample's measurements `y = [f_z − g, f_x]`, the biases
    /// `bias = [b_z, b_x]` (the observer's) taken off, to the tilt's sums.
    fn add_tilt(&mut self, y: &[f32; MEASUREMENTS], bias: [f32; MEASUREMENTS]) {
        let vertical = y[0] + crate::GRAVITY as f32 - bias[0];
        self.tilt[0] += (y[1] - bias[1]) * vertical;
        self.tilt[1] += vertical * vertical;
    }

    /// The bogie's pitch `θ` over the block as `g θ`, m/s².
    ///
    /// The board's forward axis reads `f_x = a_x cos θ + F sin θ` with
    /// `F = a_z + g` (`crate::response`, the simulator's sensor model):
    /// besides `g θ` it takes up the fraction `θ` of the vertical
    /// acceleration, which on a rough rail is a sizeable part of `g`, and
    /// whose spectrum the linear model has not (a healthy car on FRA 4 at
    /// 70 km/h looked like a broken spring 1 by 9000 nats). The vertical
    /// axis reads `−a_x sin θ + F cos θ ≈ F`, so with `a_x = 0` (the board
    /// at the bogie's height) `f_x ≈ θ F`; `θ` is its least-squares fit over
    /// the block, `Σ f_x F / Σ F²`, which a sample with `F` near 0 (a bogie
    /// falling away on a dip: the axis has lost its reference) cannot upset
    /// as a per-sample ratio would. A board `h` below the centre keeps
    /// `h θ̈ g/F` for `h θ̈`. `None` if the vertical reading's r.m.s. over the
    /// block is under g/10.
    fn tilt(&self, count: u32) -> Option<f32> {
        let g = crate::GRAVITY as f32;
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
/// by [`MAX_FILL_SAMPLES`]).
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

impl<'d> Monitor<'d> {
    /// A monitor running `design`, at rest; queues a `filter_reset`
    /// (`startup`) event. Inlined so that a board builds it in place: the
    /// monitor is 13 KB, and each copy on the way out cost that much stack.
    #[inline(always)]
    pub fn new(design: &'d MonitorDesign) -> Result<Self, ConfigError> {
        let c = &design.config;
        let comfort = || FloorComfort {
            wb: WeightingFilter::from_design(&design.wb),
            wk: WeightingFilter::from_design(&design.wk),
            sum_wb2: 0.0,
            sum_wk2: 0.0,
        };
        let mut m = Self {
            design,
            health: SensorHealth::new(&c.health).map_err(ConfigError::Health)?,
            filter: Filter::new(observer::SPEED_GRID_M_S[0]),
            rear: RearInputs::new(design.rear_lags_m),
            track: TrackQuality::from_design(&design.track),
            track_origin_m: None,
            comfort: [comfort(), comfort(), comfort()],
            comfort_samples: 0,
            comfort_start_s: 0.0,
            suspension: SpectralHealth::new(),
            events: heapless::Deque::new(),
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
        };
        m.emit(
            0.0,
            0.0,
            EventKind::FilterReset {
                reason: ResetReason::Startup,
            },
        );
        Ok(m)
    }

    pub fn design(&self) -> &MonitorDesign {
        self.design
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
        // observers have fitted that half window as motion (and the bias
        // warm-up may have averaged it), so they restart; their bias is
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
                    for k in 0..missing as u32 {
                        let tk = last + f64::from(k + 1) * period;
                        let v = speed_used.unwrap_or(f32::NAN);
                        estimated |= self.accumulate(tk, None, v);
                        self.counters.filled = self.counters.filled.saturating_add(1);
                    }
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
        let y = if verdict.usable && speed_used.is_some() {
            let g = crate::GRAVITY as f32;
            // The forward axis less the train's own acceleration.
            let forward = sample.accel_m_s2[0] - self.train_accel.value;
            Some([sample.accel_m_s2[2] - g, forward])
        } else {
            None
        };
        let speed = speed_used.unwrap_or(f32::NAN);
        estimated |= self.accumulate(t, y, speed);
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
    fn accumulate(&mut self, t: f64, y: Option<[f32; MEASUREMENTS]>, speed: f32) -> bool {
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
        // The state sits at the block's end (see `observer`'s measurement
        // rows): half a sample period after the last sample.
        let half = 0.5 / self.design.config.sample_rate_hz;
        let te = t + half;
        let se = self.distance_m + half * f64::from(speed);
        self.observer_step(te, se, y, tilted, speed)
    }

    /// The forward axis's bias the tilt fit takes off, m/s² (telemetry:
    /// once measured, the part's own offset).
    ///
    /// The fit divides by the vertical reading `F = g + a_z`, so a bias
    /// error `δ` leaves `δ g/F ≈ δ (1 − a_z/g + a_z²/g² …)`: a copy of the
    /// vertical acceleration, `−(δ/g) a_z`, which the comparison measures
    /// (above the forward bands, [`SpectralHealth::take_leak`]) and removes,
    /// and its square, which it cannot and which spreads the vertical
    /// spectrum over the forward one (the observer's bias, which wanders by
    /// some 0.04 m/s² on FRA 4 at 70 km/h, gave a healthy car a broken
    /// spring 1 by 400 nats). So the bias is held from the comparison's
    /// first tilt on, and each leak it knows corrects it. A
    /// grade or a tilted mounting does not leak (the fit divides it out);
    /// the part's offset does, and so does the train's own longitudinal
    /// acceleration: an average whose segments' mean speed moves by more
    /// than 0.018 m/s over its 7.2 s (0.0025 m/s², half the leak
    /// precision's 0.005) is scored with its own leak and corrects nothing
    /// (see
    /// [`crate::spectral`]'s leak estimate).
    pub fn tilt_bias(&self) -> f32 {
        self.tilt_bias
            .unwrap_or_else(|| self.filter.filtered()[BIAS_X])
    }

    fn reset(&mut self, t: f64, reason: ResetReason) {
        self.restart(t, reason, None);
    }

    /// Every observer back to the prior mean; the bias states at `bias`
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
    }

    /// One observer step on the block means `y` (and the bogie's tilt,
    /// `g θ`, for the suspension comparison); whether it produced an estimate.
    fn observer_step(
        &mut self,
        t: f64,
        s: f64,
        y: Option<[f32; MEASUREMENTS]>,
        tilt: Option<f32>,
        speed: f32,
    ) -> bool {
        self.counters.observer_steps = self.counters.observer_steps.saturating_add(1);
        let c = &self.design.config;
        // NaN (unknown) speed stops the observers too.
        if speed.is_nan() || speed < c.min_speed_m_s {
            // (The tilt's pooled leak ages at a stop too, and the track
            // analysis' distance follows the train.)
            self.suspension
                .elapse((1.0 / self.design.observer_rate_hz) as f32);
            self.track.advance(t, speed);
            if self.running {
                self.running = false;
                self.reset(t, ResetReason::SpeedRange);
            }
            return false;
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
            // extrapolates the rail's slope (a 1 s stuck sensor at 70 km/h on
            // FRA 5 gave 37 mm D1 r.m.s. against a true 3.7 mm, and alerts for
            // track nobody saw). The analysis interpolates over short blind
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
            .push(&self.design.spectral, channels, speed, dt);
        if let Some(c) = self.suspension.take_leak() {
            // The leak `c z` is what a bias error δ leaves, c = −δ/g.
            self.tilt_bias = Some(self.tilt_bias() - c * crate::GRAVITY as f32);
        }
        if let Some(f) = finding {
            self.emit(
                t,
                s,
                EventKind::SuspensionFault {
                    element: f.element,
                    fraction: f.fraction,
                },
            );
        }
        true
    }

    fn track_step(&mut self, t: f64, s: f64, speed: f32, rail: f32) {
        // Section and alert positions are the track analysis' own, shifted to the monitor's distance.
        let origin = *self.track_origin_m.get_or_insert(s);
        self.track.push(t, speed, rail);
        while let Some(e) = self.track.pop_event() {
            let kind = match e {
                TrackEvent::Section(st) => EventKind::Section {
                    start_m: origin + st.start_m,
                    length_m: st.length_m as f32,
                    std_m: st.std_m,
                    peak_m: st.peak_m,
                },
                TrackEvent::Alert(a) => EventKind::TrackAlert {
                    peak_m: a.peak_m,
                    limit_m: a.limit_m,
                },
            };
            let at = match e {
                TrackEvent::Section(st) => origin + st.start_m + st.length_m,
                TrackEvent::Alert(a) => origin + a.at_m,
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

    /// The train's acceleration from its speed: a 1 m/s² ramp at 1 kHz is
    /// followed to 1 % after 5 τ; time that does not advance changes
    /// nothing; a jump is bounded; a steady or long unknown speed gives 0; a
    /// speed held between 10 Hz messages is differentiated between them;
    /// a speed signal in 0.001 km/h steps stays within 0.04 m/s² of it
    /// (0.034 here in f32; 0.027 by the same filter in f64 numpy).
    #[test]
    fn the_trains_acceleration_follows_its_speed() {
        let mut a = TrainAcceleration::default();
        let mut got = a.update(0.0, Some(5.0));
        for k in 1..1000 {
            let t = k as f32 * 1e-3;
            got = a.update(1e-3, Some(5.0 + t));
            if t >= 5.0 * TRAIN_ACCEL_TAU_S as f32 {
                assert!((got - 1.0).abs() < 0.01, "{got} at {t} s");
            }
        }
        // Time that does not pass changes nothing; an unknown speed holds.
        assert_eq!(a.update(0.0, Some(99.0)), got);
        assert_eq!(a.update(1e-3, None), got);
        // A speed that jumps by 94 m/s over those 2 ms is taken at 3 m/s².
        let share = (2e-3 / TRAIN_ACCEL_TAU_S) as f32;
        let jumped = a.update(1e-3, Some(99.0));
        let want = got + share * (TRAIN_ACCEL_MAX_M_S2 - got);
        assert!((jumped - want).abs() < 1e-4, "{jumped} against {want}");
        // A speed unknown, or unchanged, past 1.5 times its last interval
        // (2 ms here) is a train at constant speed; one known again after
        // the hold starts again from 0.
        assert_eq!(a.update(2e-3, None), jumped);
        assert_eq!(a.update(2e-3, None), 0.0);
        assert_eq!(a.update(SPEED_HOLD_S as f32, None), 0.0);
        assert_eq!(a.update(1e-3, Some(6.0)), 0.0);
        // The firmware's speed: a 10 Hz message held for every 1 kHz sample,
        // braking at 1 m/s² to rest and standing: -1 from the first change
        // on (each change over the 0.1 s since the last), 0 once standing.
        let mut held = TrainAcceleration::default();
        for k in 0..4000 {
            let t = k as f32 * 1e-3;
            let message = (t / 0.1).floor() * 0.1;
            let v = (2.0 - message).max(0.0);
            let got = held.update(1e-3, Some(v));
            if (0.1..2.0).contains(&t) {
                assert!((got + 1.0).abs() < 1e-3, "{got} at {t} s");
            }
            if t > 2.0 + 0.15 + 0.01 {
                assert_eq!(got, 0.0, "at {t} s");
            }
        }
        let step = 0.001 / 3.6;
        let mut q = TrainAcceleration::default();
        for k in 0..2000 {
            let t = k as f32 * 1e-3;
            let v = (5.0 + 0.5 * t) / step;
            let got = q.update(1e-3, Some(v.floor() * step));
            if t > 0.5 {
                assert!((got - 0.5).abs() < 0.04, "{got} at {t} s");
            }
        }
    }

    #[test]
    fn the_spectral_design_alone_is_the_monitors() {
        let mut config = MonitorConfig::new(crate::presets::AALRT.params, 1000.0);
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
        let g = crate::GRAVITY as f32;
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
        let g = crate::GRAVITY as f32;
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
