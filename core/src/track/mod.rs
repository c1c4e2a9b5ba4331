//! Track-quality analysis: longitudinal level in the EN 13848 D1 band.
//!
//! Input is a stream of estimated vertical irregularity values in *time* (one
//! per observer sample, m) with the vehicle speed (m/s) and the sample time
//! (s). [`TrackQuality`] turns it into the irregularity against *distance*,
//! band-passes it to the D1 wavelength band (3–25 m, EN 13848-1/-5,
//! longitudinal level), and reports per-section standard deviation and peak
//! of the D1 signal plus an alert when the peak exceeds a limit.
//!
//! # Resampling (time → distance)
//!
//! Distance is integrated with the trapezoidal rule,
//! `s += (v_prev + v) / 2 · dt`, in `f64` (a run of 100 km must still resolve
//! millimetres; `f32` would not). A distance-domain sample is emitted at every
//! grid mark `n · step_m` (`n = 0, 1, …`, exact multiples of the step) by
//! linear interpolation of the irregularity between the two time samples
//! straddling the mark. Robustness rules:
//!
//! * **Standstill** (`v = 0` for both samples of a step): the distance does
//!   not move, no grid mark is crossed, nothing is emitted; the interpolation
//!   anchor takes the newest value. There is never a division by the distance
//!   step: interpolation only happens when the step is strictly positive.
//! * **Negative speed** is taken as standstill (distance counts forward
//!   only); speeds above [`MAX_SPEED_M_S`] are rejected as non-physical.
//! * **Very low speed**: many time samples fall between two grid marks; only
//!   the two straddling each mark are used (no averaging).
//! * **Speed jumps**: the trapezoid treats the speed as linear between two
//!   samples, so a jump costs at most `|Δv| · dt / 2` of distance.
//! * **Non-finite input, non-increasing time, an irregularity beyond
//!   [`MAX_IRREGULARITY_M`]**: the sample is skipped and
//!   counted in [`TrackCounters::rejected`]; the next valid sample's `dt`
//!   bridges it (so distance stays right).
//! * **Gaps** (`dt > max_gap_s`): distance still advances by the trapezoid
//!   estimate, but the grid marks inside the gap are skipped (not invented by
//!   interpolation across the gap), counted in [`TrackCounters::gaps`], and
//!   the band-pass is re-primed at the first sample after the gap. A caller
//!   whose input restarts (a level jump) marks the step as a gap with
//!   [`TrackQuality::break_stretch`].
//! * **Cost bound**: at most [`MAX_SAMPLES_PER_PUSH`] distance samples are
//!   produced per time sample (enough for 32 m/s at 0.25 s with the default
//!   0.25 m step: `ceil(v_max · dt / step)`). Marks beyond are skipped,
//!   counted in [`TrackCounters::overflow_samples`], and the band-pass is
//!   re-primed as after a gap.
//!
//! # D1 band-pass
//!
//! A 4th-order Butterworth band-pass built as the cascade of a 2nd-order
//! Butterworth high-pass at `1/25 m⁻¹` and a 2nd-order Butterworth low-pass at
//! `1/3 m⁻¹`, each by the bilinear transform pre-warped to its cut-off, so the
//! −3 dB points of each section sit exactly at 25 m and 3 m wavelength (the
//! cascade's are within 0.001 dB of −3 dB there). Designed in `f64` for the
//! chosen step, run in `f32` as transposed direct-form II biquads.
//!
//! **Difference from EN 13848.** The standard prescribes the band and a
//! filter whose phase does not distort the defect shape (recorded data are
//! filtered symmetrically / zero-phase, forward and backward). An onboard
//! monitor must be causal, so this is a causal IIR with phase lag: the defect
//! shape is slightly distorted and delayed. The group delay at the band centre
//! (`sqrt(3 · 25)` = 8.66 m wavelength) is computed at construction
//! ([`TrackQuality::delay_m`], ≈ 1.48 m for the default band and 0.25 m step)
//! and, with [`TrackConfig::compensate_delay`] (default), every D1 value is
//! attributed to `grid position − delay`. This is the *group* (envelope)
//! delay; the phase delay at the band centre is ≈ 0 (the band-pass phase
//! crosses zero there). The group delay varies across the band (0.79 m at
//! 3 m, 6.3 m at 25 m wavelength), so a single defect's attributed position
//! is good to a metre or two depending on its shape; section statistics over
//! 25 m and 100 m are barely affected.
//!
//! **Start-up.** The filter is primed at its first sample (and after each gap
//! or overflow) with the steady state for a constant input, so an offset in
//! the irregularity estimate gives no step transient; a slope or curvature
//! still gives a transient of a few long wavelengths (≈ 50 m).
//!
//! # Sections and alerts
//!
//! For each configured section length `L` (25 m and 100 m by default),
//! section `k` covers attributed positions `[k·L, (k+1)·L)` counted from the
//! start. Its [`SectionStats`] are queued when the first D1 value beyond it
//! arrives (sections that receive no sample, e.g. inside a gap, are not
//! reported; values attributed to negative positions are discarded). An
//! [`Alert`] is queued the first time `|D1|` exceeds the limit within a
//! section of the *shortest* configured length: at most one alert per such
//! section, no storm.
//!
//! Events go to a fixed-capacity queue ([`EVENT_QUEUE_CAPACITY`]) that the
//! caller drains with [`TrackQuality::pop_event`]; when it is full, new events
//! are dropped and counted. Nothing allocates.

mod ideal_d1;

use ideal_d1::{IdealD1, RATIO_MAX};
pub use ideal_d1::{LONG_HALF as IDEAL_D1_LONG_HALF, SHORT_HALF_M as IDEAL_D1_SHORT_HALF_M};

use core::f64::consts::{PI, SQRT_2};
use core::fmt;
use heapless::Deque;

/// Most section lengths analysed at once.
pub const MAX_SECTION_SCALES: usize = 4;

/// Most distance-domain samples produced for one time sample; the per-sample
/// cost bound (see the module docs for what happens beyond it).
pub const MAX_SAMPLES_PER_PUSH: usize = 32;

/// Capacity of the event queue (section reports and alerts).
pub const EVENT_QUEUE_CAPACITY: usize = 32;

/// Smallest accepted distance step, m: the zero-phase D1's short stage
/// holds [`IDEAL_D1_SHORT_HALF_M`] each side at it.
pub const MIN_STEP_M: f64 = 0.25;

/// Largest accepted ratio of the long band-edge wavelength to the step (the
/// high-pass poles approach 1 as it grows; `f32` conditioning).
pub const MAX_WAVELENGTH_STEPS: f64 = 4000.0;

/// The zero-phase D1's first and last metres of a stretch are flagged
/// settling: the point reflection that stands in for the rail beyond an
/// end rings there (measured: docs/validation/track-quality.md).
pub const IDEAL_D1_EDGE_M: f64 = 200.0;

/// Longest hole in a stretch that the zero-phase D1 bridges, m: a stop (the
/// crawl, the standstill and the estimate's resettling), a short blind
/// stretch. A longer one ends the stretch.
pub const IDEAL_D1_BRIDGE_M: f64 = 80.0;

/// The zero-phase D1 within this of a bridged hole is flagged settling, m:
/// the bridge is a guess and the estimate after a restart is poorer.
pub const IDEAL_D1_HOLE_M: f64 = 25.0;

/// Length over which the slopes each side of a hole are taken, m.
const BRIDGE_SLOPE_M: f64 = 5.0;

/// Most values held after a hole for its far slope.
const RESUME_CAPACITY: usize = 20;

/// Most bridged holes a stretch's pending D1 may hold (a stop every 100 m
/// over the zero-phase D1's lag).
const HOLE_CAPACITY: usize = 12;

/// Most steps of the zero-phase D1's filtering per push (about 8 k
/// instructions each on a Cortex-M4F): a steady run needs one per coarse
/// metre, a bridge's backlog and a stretch's end (its last 860 m) come out
/// over some pushes. (Beyond it only when the ring of values not yet
/// filtered is full: at a few pushes a metre or fewer, which the monitor's
/// 250 Hz does not come near; and values arriving while a stretch's end
/// comes out are not taken: 13 m at 30 m/s and 250 Hz.)
const IDEAL_STEPS_PER_PUSH: usize = 8;

/// The first metres of a stretch are flagged settling: the causal
/// band-pass's start transient (primed for a constant, not for a slope)
/// lasts about two of its longest wavelengths, m.
pub const STRETCH_SETTLE_M: f64 = 50.0;

/// Longest accepted section, m.
pub const MAX_SECTION_M: f64 = 100_000.0;

/// Speeds above this are rejected as non-physical, m/s.
pub const MAX_SPEED_M_S: f32 = 150.0;

/// Irregularities larger than this are rejected as non-physical, m (an
/// estimate's level wanders by metres over a long run at most; a value near
/// `f32::MAX` would overflow the zero-phase D1's reflections).
pub const MAX_IRREGULARITY_M: f32 = 1000.0;

/// EN 13848 D1 band: shortest wavelength, m.
pub const D1_SHORT_WAVELENGTH_M: f64 = 3.0;

/// EN 13848 D1 band: longest wavelength, m.
pub const D1_LONG_WAVELENGTH_M: f64 = 25.0;

/// Configuration of a [`TrackQuality`] analysis.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "bake", derive(databake::Bake), databake(path = railmon_core::track))]
pub struct TrackConfig {
    /// Distance step of the resampled signal, m; in
    /// [[`MIN_STEP_M`], `short_wavelength_m / 4`] (0.75 m for D1). Default
    /// 0.25 m.
    pub step_m: f64,
    /// Short band edge (low-pass −3 dB point), m. Default 3 m.
    pub short_wavelength_m: f64,
    /// Long band edge (high-pass −3 dB point), m. Default 25 m.
    pub long_wavelength_m: f64,
    /// Section lengths, m (`None` = unused slot; at least one). Each must be
    /// at least `step_m`. Default 25 m and 100 m (EN 13848-5's peaks) and
    /// 200 m (its standard deviation).
    pub section_lengths_m: [Option<f64>; MAX_SECTION_SCALES],
    /// Alert limit on `|D1|`, m. Default 4 mm (AALRT acceptance limit).
    pub alert_limit_m: f32,
    /// A time step longer than this is a gap, s. Default 0.5 s.
    pub max_gap_s: f64,
    /// Attribute each D1 value to its position minus the band-centre group
    /// delay (default `true`).
    pub compensate_delay: bool,
}

impl Default for TrackConfig {
    fn default() -> Self {
        TrackConfig {
            step_m: 0.25,
            short_wavelength_m: D1_SHORT_WAVELENGTH_M,
            long_wavelength_m: D1_LONG_WAVELENGTH_M,
            section_lengths_m: [Some(25.0), Some(100.0), Some(200.0), None],
            alert_limit_m: 0.004,
            max_gap_s: 0.5,
            compensate_delay: true,
        }
    }
}

/// Why a [`TrackConfig`] was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum TrackConfigError {
    /// `step_m` is not finite, below [`MIN_STEP_M`] or above a quarter of the
    /// short band edge.
    StepOutOfRange,
    /// The band edges are not finite, not increasing, or the long edge is
    /// more than [`MAX_WAVELENGTH_STEPS`] steps.
    BandInvalid,
    /// A section length is not finite, shorter than the step or longer than
    /// [`MAX_SECTION_M`].
    SectionLengthInvalid,
    /// No section length is configured.
    NoSections,
    /// The alert limit is not a positive finite number.
    LimitInvalid,
    /// `max_gap_s` is not a positive finite number.
    GapInvalid,
}

impl fmt::Display for TrackConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::StepOutOfRange => "distance step out of range",
            Self::BandInvalid => "wavelength band invalid",
            Self::SectionLengthInvalid => "section length invalid",
            Self::NoSections => "no section length configured",
            Self::LimitInvalid => "alert limit must be positive and finite",
            Self::GapInvalid => "gap time must be positive and finite",
        })
    }
}

impl core::error::Error for TrackConfigError {}

/// Statistics of the D1 signal over one section.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SectionStats {
    /// Start of the section, m from the start of the run (`k · length_m`).
    pub start_m: f64,
    /// Section length, m.
    pub length_m: f64,
    /// Standard deviation (population, about the section mean) of D1, m.
    pub std_m: f32,
    /// Largest `|D1|` in the section, m (non-negative).
    pub peak_m: f32,
    /// Attributed position of that peak, m.
    pub peak_at_m: f64,
    /// Number of D1 values in the section.
    pub samples: u32,
    /// From the zero-phase D1 (EN 13848-1), else the causal one.
    pub zero_phase: bool,
    /// Some of it is not trustworthy: the estimate was settling or the
    /// band-pass starting (causal); within [`IDEAL_D1_EDGE_M`] of a
    /// stretch's end or [`IDEAL_D1_HOLE_M`] of a bridged hole
    /// (zero-phase).
    pub settling: bool,
}

/// `|D1|` exceeded the limit.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Alert {
    /// Attributed position of the first value beyond the limit, m.
    pub at_m: f64,
    /// That D1 value, m (signed: negative for a dip).
    pub peak_m: f32,
    /// The configured limit, m.
    pub limit_m: f32,
    /// Found in the zero-phase D1 (reported once its far end is in, some
    /// 860 m on), else in the causal one (at once).
    pub zero_phase: bool,
}

/// An output of the analysis.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum TrackEvent {
    /// A section was completed.
    Section(SectionStats),
    /// The alert limit was exceeded.
    Alert(Alert),
}

/// One distance-domain sample, handed to the callback of
/// [`TrackQuality::push_with`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct DistanceSample {
    /// Grid position `n · step_m`, m.
    pub grid_m: f64,
    /// Position the D1 value is attributed to (grid minus delay if
    /// compensated), m.
    pub at_m: f64,
    /// Interpolated (unfiltered) irregularity, m.
    pub raw_m: f32,
    /// Band-passed (D1) irregularity, m.
    pub d1_m: f32,
}

/// What one [`TrackQuality::push`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TrackOutput {
    /// Distance-domain samples produced.
    pub samples: u32,
    /// Events queued.
    pub events: u32,
    /// The time sample was rejected (non-finite, time not increasing, speed
    /// out of range).
    pub rejected: bool,
}

/// Robustness counters since construction or [`TrackQuality::reset`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TrackCounters {
    /// Time samples skipped (non-finite, non-increasing time, bad speed).
    pub rejected: u32,
    /// Gaps (`dt > max_gap_s`, or a break the caller marked with
    /// [`TrackQuality::break_stretch`]).
    pub gaps: u32,
    /// Grid marks skipped inside gaps.
    pub gap_samples: u32,
    /// Grid marks skipped because of [`MAX_SAMPLES_PER_PUSH`].
    pub overflow_samples: u32,
    /// Events dropped because the queue was full.
    pub events_dropped: u32,
}

/// A transposed direct-form II biquad in `f32`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Biquad {
    b: [f32; 3],
    a: [f32; 2],
    z1: f32,
    z2: f32,
}

impl Biquad {
    /// 2nd-order Butterworth, bilinear transform pre-warped to the cut-off
    /// `k_c` (cycles per metre) for step `ds`.
    fn butterworth(k_c: f64, ds: f64, high_pass: bool) -> Self {
        let k = libm::tan(PI * k_c * ds);
        let k2 = k * k;
        let norm = 1.0 / (1.0 + SQRT_2 * k + k2);
        let b = if high_pass {
            [norm, -2.0 * norm, norm]
        } else {
            [k2 * norm, 2.0 * k2 * norm, k2 * norm]
        };
        let a = [2.0 * (k2 - 1.0) * norm, (1.0 - SQRT_2 * k + k2) * norm];
        Biquad {
            b: [b[0] as f32, b[1] as f32, b[2] as f32],
            a: [a[0] as f32, a[1] as f32],
            z1: 0.0,
            z2: 0.0,
        }
    }

    /// `[b0, b1, b2, a1, a2]`.
    fn coefs(&self) -> [f32; 5] {
        [self.b[0], self.b[1], self.b[2], self.a[0], self.a[1]]
    }

    /// The biquad of `[b0, b1, b2, a1, a2]`, at rest.
    fn from_coefs(c: &[f32; 5]) -> Self {
        Biquad {
            b: [c[0], c[1], c[2]],
            a: [c[3], c[4]],
            z1: 0.0,
            z2: 0.0,
        }
    }

    #[inline]
    fn process(&mut self, x: f32) -> f32 {
        let y = self.b[0] * x + self.z1;
        self.z1 = self.b[1] * x - self.a[0] * y + self.z2;
        self.z2 = self.b[2] * x - self.a[1] * y;
        y
    }

    /// Steady state for a constant input `x`; returns the steady output.
    fn prime(&mut self, x: f32) -> f32 {
        let b = self.b;
        let a = self.a;
        let g = (b[0] + b[1] + b[2]) / (1.0 + a[0] + a[1]);
        let y = g * x;
        self.z2 = b[2] * x - a[1] * y;
        self.z1 = y - b[0] * x;
        y
    }

    /// Complex response at normalised angle `theta` (rad/sample), from the
    /// `f32` coefficients actually run.
    fn response(&self, theta: f64) -> (f64, f64) {
        let (c1, s1) = (libm::cos(theta), -libm::sin(theta));
        let (c2, s2) = (libm::cos(2.0 * theta), -libm::sin(2.0 * theta));
        let b = self.b.map(f64::from);
        let a = self.a.map(f64::from);
        let nr = b[0] + b[1] * c1 + b[2] * c2;
        let ni = b[1] * s1 + b[2] * s2;
        let dr = 1.0 + a[0] * c1 + a[1] * c2;
        let di = a[0] * s1 + a[1] * s2;
        let den = dr * dr + di * di;
        ((nr * dr + ni * di) / den, (ni * dr - nr * di) / den)
    }
}

fn cmul(x: (f64, f64), y: (f64, f64)) -> (f64, f64) {
    (x.0 * y.0 - x.1 * y.1, x.0 * y.1 + x.1 * y.0)
}

/// Running statistics of one section.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SectionAcc {
    length_m: f64,
    index: Option<u64>,
    n: u32,
    mean: f32,
    m2: f32,
    peak: f32,
    peak_at: f64,
    settling: bool,
    /// Positions safely inside the current section (see [`Bounds`]).
    inside: Bounds,
}

impl SectionAcc {
    fn new(length_m: f64) -> Self {
        SectionAcc {
            length_m,
            index: None,
            n: 0,
            mean: 0.0,
            m2: 0.0,
            peak: 0.0,
            peak_at: 0.0,
            settling: false,
            inside: Bounds::NONE,
        }
    }

    fn clear(&mut self, index: Option<u64>) {
        *self = SectionAcc {
            index,
            inside: index.map_or(Bounds::NONE, |k| Bounds::of(k, self.length_m)),
            ..SectionAcc::new(self.length_m)
        };
    }

    fn stats(&self, zero_phase: bool) -> Option<SectionStats> {
        let k = self.index?;
        if self.n == 0 {
            return None;
        }
        Some(SectionStats {
            start_m: k as f64 * self.length_m,
            length_m: self.length_m,
            std_m: libm::sqrtf(self.m2 / self.n as f32),
            peak_m: self.peak,
            peak_at_m: self.peak_at,
            samples: self.n,
            zero_phase,
            settling: self.settling,
        })
    }

    fn add(&mut self, x: f32, at: f64, settling: bool) {
        self.settling |= settling;
        self.n = self.n.saturating_add(1);
        let d = x - self.mean;
        self.mean += d / self.n as f32;
        self.m2 += d * (x - self.mean);
        let ax = libm::fabsf(x);
        if self.n == 1 || ax > self.peak {
            self.peak = ax;
            self.peak_at = at;
        }
    }
}

/// The positions safely inside section `k` of length `len`: those whose
/// [`section_index`] is `k` for certain without computing it (a division
/// and a floor, software `f64` on a board's FPU, for every value and
/// section length); near a boundary the index is computed.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Bounds {
    above: f64,
    below: f64,
}

impl Bounds {
    const NONE: Bounds = Bounds {
        above: f64::INFINITY,
        below: f64::NEG_INFINITY,
    };

    fn of(k: u64, len: f64) -> Self {
        let margin = 1e-9 * len;
        Bounds {
            above: k as f64 * len + margin,
            below: (k as f64 + 1.0) * len - margin,
        }
    }

    fn holds(&self, at: f64) -> bool {
        at > self.above && at < self.below
    }
}

/// Section index of attributed position `at` for length `len` (saturating).
fn section_index(at: f64, len: f64) -> u64 {
    libm::floor(at / len) as u64
}

/// A [`TrackConfig`] validated and its band-pass designed (`f64`: the
/// pre-warped Butterworth sections as `[b0, b1, b2, a1, a2]`, and the
/// band-centre group delay). Plain data, so a board can keep it precomputed
/// ([`crate::monitor::MonitorDesign`]) and start its [`TrackQuality`]
/// without the design maths.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "bake", derive(databake::Bake), databake(path = railmon_core::track))]
pub struct TrackDesign {
    pub config: TrackConfig,
    pub high_pass: [f32; 5],
    pub low_pass: [f32; 5],
    /// Group delay at the band centre, m.
    pub delay_m: f64,
}

impl TrackDesign {
    /// Validates `config` and designs the band-pass for its step.
    pub fn new(config: &TrackConfig) -> Result<Self, TrackConfigError> {
        let c = *config;
        let fin = |x: f64| x.is_finite();
        if !(fin(c.short_wavelength_m)
            && fin(c.long_wavelength_m)
            && c.short_wavelength_m > 0.0
            && c.long_wavelength_m > c.short_wavelength_m)
        {
            return Err(TrackConfigError::BandInvalid);
        }
        if !(fin(c.step_m) && c.step_m >= MIN_STEP_M && c.step_m <= c.short_wavelength_m / 4.0) {
            return Err(TrackConfigError::StepOutOfRange);
        }
        if !IdealD1::fits(c.step_m) {
            return Err(TrackConfigError::StepOutOfRange);
        }
        if c.long_wavelength_m / c.step_m > MAX_WAVELENGTH_STEPS {
            return Err(TrackConfigError::BandInvalid);
        }
        if !(c.alert_limit_m.is_finite() && c.alert_limit_m > 0.0) {
            return Err(TrackConfigError::LimitInvalid);
        }
        if !(fin(c.max_gap_s) && c.max_gap_s > 0.0) {
            return Err(TrackConfigError::GapInvalid);
        }
        let mut alert_len = f64::INFINITY;
        for len in c.section_lengths_m.iter().flatten() {
            if !(fin(*len) && *len >= c.step_m && *len <= MAX_SECTION_M) {
                return Err(TrackConfigError::SectionLengthInvalid);
            }
            alert_len = alert_len.min(*len);
        }
        if !alert_len.is_finite() {
            return Err(TrackConfigError::NoSections);
        }
        let hp = Biquad::butterworth(1.0 / c.long_wavelength_m, c.step_m, true);
        let lp = Biquad::butterworth(1.0 / c.short_wavelength_m, c.step_m, false);
        let mut design = TrackDesign {
            config: c,
            high_pass: hp.coefs(),
            low_pass: lp.coefs(),
            delay_m: 0.0,
        };
        let centre = libm::sqrt(c.short_wavelength_m * c.long_wavelength_m);
        design.delay_m = TrackQuality::from_design(&design).group_delay_m(centre);
        Ok(design)
    }
}

/// Onboard track-quality analysis (see the module documentation).
#[derive(Clone, Debug)]
pub struct TrackQuality {
    config: TrackConfig,
    hp: Biquad,
    lp: Biquad,
    delay_m: f64,
    /// Section statistics of the causal D1 (`[0]`) and the zero-phase one
    /// (`[1]`, from [`IdealD1`]), and the alert state of each.
    sections: [[Option<SectionAcc>; MAX_SECTION_SCALES]; 2],
    alert_len: f64,
    alert_section: [Option<u64>; 2],
    alert_inside: [Bounds; 2],
    alerted: [bool; 2],
    ideal: IdealD1,
    /// Bridging the zero-phase D1's stretch over holes.
    bridge: Bridge,
    /// The caller says its estimate is settling ([`Self::set_settling`]).
    settling: bool,
    /// Grid position where the current stretch started, m.
    stretch_start_m: f64,
    /// Last accepted time sample: (time, speed, distance, irregularity).
    prev: Option<(f64, f32, f64, f32)>,
    next_mark: u64,
    prime_pending: bool,
    /// The caller marked a break: the next step is a gap.
    break_pending: bool,
    last_d1: Option<f32>,
    counters: TrackCounters,
    events: Deque<TrackEvent, EVENT_QUEUE_CAPACITY>,
}

impl TrackQuality {
    /// Validates `config` and designs the band-pass for its step.
    pub fn new(config: &TrackConfig) -> Result<Self, TrackConfigError> {
        TrackDesign::new(config).map(|d| Self::from_design(&d))
    }

    /// The analysis of a finished design, at rest: what [`Self::new`] gives
    /// for `design.config`, without its `f64` maths.
    pub fn from_design(design: &TrackDesign) -> Self {
        let c = design.config;
        let mut sections = [None; MAX_SECTION_SCALES];
        let mut alert_len = f64::INFINITY;
        for (slot, len) in sections.iter_mut().zip(c.section_lengths_m.iter()) {
            if let Some(len) = *len {
                *slot = Some(SectionAcc::new(len));
                alert_len = alert_len.min(len);
            }
        }
        TrackQuality {
            config: c,
            hp: Biquad::from_coefs(&design.high_pass),
            lp: Biquad::from_coefs(&design.low_pass),
            delay_m: design.delay_m,
            sections: [sections; 2],
            alert_len,
            alert_section: [None; 2],
            alert_inside: [Bounds::NONE; 2],
            alerted: [false; 2],
            ideal: IdealD1::new(c.step_m),
            bridge: Bridge::default(),
            settling: false,
            stretch_start_m: 0.0,
            prev: None,
            next_mark: 0,
            prime_pending: true,
            break_pending: false,
            last_d1: None,
            counters: TrackCounters::default(),
            events: Deque::new(),
        }
    }

    /// The configuration in use.
    pub fn config(&self) -> &TrackConfig {
        &self.config
    }

    /// Group delay at the band centre, m (what positions are shifted by when
    /// [`TrackConfig::compensate_delay`] is set).
    pub fn delay_m(&self) -> f64 {
        self.delay_m
    }

    /// Complex response of the band-pass at `wavelength_m`.
    fn complex_response(&self, wavelength_m: f64) -> (f64, f64) {
        let theta = 2.0 * PI * self.config.step_m / wavelength_m;
        cmul(self.hp.response(theta), self.lp.response(theta))
    }

    /// Magnitude of the band-pass (as run, `f32` coefficients) at
    /// `wavelength_m`.
    pub fn response(&self, wavelength_m: f64) -> f64 {
        let (r, i) = self.complex_response(wavelength_m);
        libm::sqrt(r * r + i * i)
    }

    /// Group delay of the band-pass at `wavelength_m`, m (central difference
    /// of the phase).
    pub fn group_delay_m(&self, wavelength_m: f64) -> f64 {
        let ds = self.config.step_m;
        let theta = 2.0 * PI * ds / wavelength_m;
        let h = theta * 1e-4;
        let wl = |t: f64| 2.0 * PI * ds / t;
        let p = self.complex_response(wl(theta + h));
        let m = self.complex_response(wl(theta - h));
        let d = cmul(p, (m.0, -m.1));
        let dphi = libm::atan2(d.1, d.0);
        -dphi / (2.0 * h) * ds
    }

    /// Distance travelled since the start, m.
    pub fn distance_m(&self) -> f64 {
        self.prev.map_or(0.0, |p| p.2)
    }

    /// The most recent D1 value, m.
    pub fn last_d1_m(&self) -> Option<f32> {
        self.last_d1
    }

    /// Robustness counters.
    pub fn counters(&self) -> TrackCounters {
        self.counters
    }

    /// Takes the oldest queued event.
    pub fn pop_event(&mut self) -> Option<TrackEvent> {
        self.events.pop_front()
    }

    /// Events waiting in the queue.
    pub fn pending_events(&self) -> usize {
        self.events.len()
    }

    /// Back to the just-constructed state (distance 0, filter unprimed,
    /// sections, queue and counters cleared).
    pub fn reset(&mut self) {
        self.hp.z1 = 0.0;
        self.hp.z2 = 0.0;
        self.lp.z1 = 0.0;
        self.lp.z2 = 0.0;
        for s in self.sections.iter_mut().flatten().flatten() {
            s.clear(None);
        }
        self.alert_section = [None; 2];
        self.alert_inside = [Bounds::NONE; 2];
        self.alerted = [false; 2];
        self.ideal.clear();
        self.bridge = Bridge::default();
        self.settling = false;
        self.stretch_start_m = 0.0;
        self.prev = None;
        self.next_mark = 0;
        self.prime_pending = true;
        self.break_pending = false;
        self.last_d1 = None;
        self.counters = TrackCounters::default();
        self.events.clear();
    }

    /// The input breaks here (its source restarted, so its level jumps):
    /// the step to the next sample is handled as a gap, with no
    /// interpolation across it and the band-pass primed again after it.
    pub fn break_stretch(&mut self) {
        self.break_pending = true;
        self.bridge.broken = true;
    }

    /// Whether the values pushed from now on are of a settling estimate
    /// (after a start or a reset): the sections holding them are flagged.
    pub fn set_settling(&mut self, settling: bool) {
        self.settling = settling;
    }

    /// Ends the stretch: the zero-phase D1 still held is computed with the
    /// rail beyond the end reflected (its last [`IDEAL_D1_EDGE_M`] flagged
    /// settling) and its sections queued, as many as the queue takes:
    /// `true` while more are to come (take the events and call again). The
    /// next value starts a new stretch. For the end of a run (a board never
    /// ends; a hole longer than [`IDEAL_D1_BRIDGE_M`] ends a stretch a few
    /// steps a push).
    pub fn finish(&mut self) -> bool {
        let mut out = TrackOutput::default();
        if !self.ideal.flushing() {
            self.end_ideal();
        }
        // One step queues at most four values' sections and alerts.
        let room = RATIO_MAX * (MAX_SECTION_SCALES + 1);
        while self.ideal.flushing() && EVENT_QUEUE_CAPACITY - self.events.len() >= room {
            self.step_ideal(&mut out);
        }
        self.break_pending = true;
        self.ideal.flushing()
    }

    /// The vehicle ran on at `speed_m_s` to `time_s` without a value for
    /// the rail (too slow to estimate it, or standing): the distance
    /// advances by the trapezoid as in [`Self::push`], the grid marks it
    /// crosses are skipped as in a gap, and the next value starts a new
    /// stretch. Without it the next value's step would take the last speed
    /// over the whole hole: 37 m a stop for a tram waiting 10 s. Ignored
    /// before the first value and when not finite.
    pub fn advance(&mut self, time_s: f64, speed_m_s: f32) {
        let Some((t0, v0, s0, x0)) = self.prev else {
            return;
        };
        let dt = time_s - t0;
        if !(speed_m_s.is_finite() && speed_m_s <= MAX_SPEED_M_S && dt > 0.0) {
            return;
        }
        let v = speed_m_s.max(0.0);
        let s1 = s0 + 0.5 * (f64::from(v0) + f64::from(v)) * dt;
        self.prev = Some((time_s, v, s1, x0));
        let last = libm::floor(s1 / self.config.step_m) as u64;
        if last >= self.next_mark {
            let marks = (last - self.next_mark).saturating_add(1);
            self.counters.gap_samples = self.counters.gap_samples.saturating_add(sat32(marks));
            self.next_mark = last.saturating_add(1);
        }
        self.break_pending = true;
        let mut out = TrackOutput::default();
        self.miss_ideal(self.next_mark);
        self.catch_up(&mut out);
    }

    /// Feeds one time sample; events go to the queue.
    pub fn push(&mut self, time_s: f64, speed_m_s: f32, irregularity_m: f32) -> TrackOutput {
        self.push_with(time_s, speed_m_s, irregularity_m, |_| {})
    }

    /// Like [`Self::push`], and calls `on_sample` for every distance-domain
    /// sample produced (at most [`MAX_SAMPLES_PER_PUSH`]).
    pub fn push_with(
        &mut self,
        time_s: f64,
        speed_m_s: f32,
        irregularity_m: f32,
        mut on_sample: impl FnMut(&DistanceSample),
    ) -> TrackOutput {
        let mut out = TrackOutput::default();
        if !(time_s.is_finite()
            && speed_m_s.is_finite()
            && irregularity_m.is_finite()
            && libm::fabsf(irregularity_m) <= MAX_IRREGULARITY_M
            && speed_m_s <= MAX_SPEED_M_S)
        {
            return self.reject(out);
        }
        let v = speed_m_s.max(0.0);
        let Some((t0, v0, s0, x0)) = self.prev else {
            // First sample: distance 0, grid mark 0 sits on it.
            self.prev = Some((time_s, v, 0.0, irregularity_m));
            self.next_mark = 1;
            self.emit(0.0, irregularity_m, &mut out, &mut on_sample);
            return out;
        };
        let dt = time_s - t0;
        if dt.is_nan() || dt <= 0.0 {
            return self.reject(out);
        }
        let s1 = s0 + 0.5 * (f64::from(v0) + f64::from(v)) * dt;
        self.prev = Some((time_s, v, s1, irregularity_m));
        // A marked break takes effect at this step: the new stretch starts
        // at this sample.
        let broken = core::mem::take(&mut self.break_pending);
        let step = self.config.step_m;
        // Last grid mark at or before s1 (saturating conversion).
        let last = libm::floor(s1 / step) as u64;
        if last < self.next_mark {
            self.catch_up(&mut out);
            if broken {
                self.counters.gaps = self.counters.gaps.saturating_add(1);
                self.prime_pending = true;
            }
            return out; // standstill or no mark crossed
        }
        let marks = (last - self.next_mark).saturating_add(1);
        if dt > self.config.max_gap_s || broken {
            self.counters.gaps = self.counters.gaps.saturating_add(1);
            self.counters.gap_samples = self.counters.gap_samples.saturating_add(sat32(marks));
            self.next_mark = last.saturating_add(1);
            self.prime_pending = true;
            self.miss_ideal(self.next_mark);
            self.catch_up(&mut out);
            return out;
        }
        let span = s1 - s0; // > 0 here: a mark was crossed
        let mut n = 0;
        while self.next_mark <= last && n < MAX_SAMPLES_PER_PUSH {
            let grid = self.next_mark as f64 * step;
            let frac = ((grid - s0) / span).clamp(0.0, 1.0) as f32;
            let x = x0 + (irregularity_m - x0) * frac;
            self.emit(grid, x, &mut out, &mut on_sample);
            n += 1;
            if self.next_mark == u64::MAX {
                break;
            }
            self.next_mark += 1;
        }
        if self.next_mark <= last {
            let skipped = (last - self.next_mark).saturating_add(1);
            self.counters.overflow_samples = self
                .counters
                .overflow_samples
                .saturating_add(sat32(skipped));
            self.next_mark = last.saturating_add(1);
            self.prime_pending = true;
            self.miss_ideal(self.next_mark);
        }
        self.catch_up(&mut out);
        out
    }

    fn reject(&mut self, mut out: TrackOutput) -> TrackOutput {
        self.counters.rejected = self.counters.rejected.saturating_add(1);
        out.rejected = true;
        out
    }

    fn queue(&mut self, e: TrackEvent, out: &mut TrackOutput) {
        if self.events.push_back(e).is_ok() {
            out.events += 1;
        } else {
            self.counters.events_dropped = self.counters.events_dropped.saturating_add(1);
        }
    }

    /// Filters one distance-domain sample and updates sections and alerts.
    fn emit(
        &mut self,
        grid: f64,
        raw: f32,
        out: &mut TrackOutput,
        on_sample: &mut impl FnMut(&DistanceSample),
    ) {
        let d1 = if self.prime_pending {
            self.prime_pending = false;
            self.stretch_start_m = grid;
            let y = self.hp.prime(raw);
            self.lp.prime(y)
        } else {
            self.lp.process(self.hp.process(raw))
        };
        let d1 = if d1.is_finite() {
            d1
        } else {
            // Cannot happen for finite, bounded input; recover anyway.
            self.prime_pending = true;
            0.0
        };
        out.samples += 1;
        self.last_d1 = Some(d1);
        let at = if self.config.compensate_delay {
            grid - self.delay_m
        } else {
            grid
        };
        on_sample(&DistanceSample {
            grid_m: grid,
            at_m: at,
            raw_m: raw,
            d1_m: d1,
        });
        let settling = self.settling || grid - self.stretch_start_m < STRETCH_SETTLE_M;
        self.account(CAUSAL, d1, at, settling, out);
        let mark = libm::round(grid / self.config.step_m) as u64;
        self.take_ideal(mark, raw, out);
    }

    /// The zero-phase D1's share of grid value `raw` at `mark`: fed, held
    /// after a hole until the bridge over it is known, or (the estimate
    /// settling, the stretch ending) left out as a hole.
    fn take_ideal(&mut self, mark: u64, raw: f32, out: &mut TrackOutput) {
        if self.ideal.flushing() {
            return; // the next stretch starts when this one is out
        }
        if self.settling {
            self.miss_ideal(mark.saturating_add(1));
            return;
        }
        if self.ideal.idle() {
            self.bridge = Bridge {
                first: mark,
                ..Bridge::default()
            };
            self.feed_ideal(raw, out);
            return;
        }
        let next = self.bridge.first + u64::from(self.ideal.fed());
        if !self.bridge.in_hole && (mark != next || self.bridge.broken) {
            self.bridge.in_hole = true;
        }
        if !self.bridge.in_hole {
            self.feed_ideal(raw + self.bridge.offset, out);
            return;
        }
        let b = &mut self.bridge;
        if b.resume_first + b.resume.len() as u64 != mark {
            b.resume.clear();
        }
        if b.resume.is_empty() {
            // The hole ends here (the values held after it are not hole).
            if self.hole_too_long(mark) {
                self.end_ideal();
                return;
            }
            self.bridge.resume_first = mark;
        }
        let b = &mut self.bridge;
        // (Never full here: it is bridged when it has `needed` values.)
        let _ = b.resume.push(raw);
        if b.resume.len() > self.slope_marks() {
            self.bridge_hole(out);
        }
    }

    /// Marks before `upto` were not fed: a hole in the zero-phase D1's
    /// stretch, ended when it grows beyond [`IDEAL_D1_BRIDGE_M`].
    fn miss_ideal(&mut self, upto: u64) {
        if self.ideal.idle() || self.ideal.flushing() {
            return;
        }
        let next = self.bridge.first + u64::from(self.ideal.fed());
        if upto > next {
            self.bridge.in_hole = true;
        }
        if self.bridge.in_hole {
            let r = &self.bridge;
            if r.resume_first + r.resume.len() as u64 != upto {
                self.bridge.resume.clear();
            }
            if self.hole_too_long(upto) {
                self.end_ideal();
            }
        }
    }

    /// Whether the hole reaches past its longest bridge at `mark`.
    fn hole_too_long(&self, mark: u64) -> bool {
        let last = self.bridge.first + u64::from(self.ideal.last());
        (mark.saturating_sub(last) as f64) * self.config.step_m > IDEAL_D1_BRIDGE_M
    }

    /// Values over which a bridge's slopes are taken.
    fn slope_marks(&self) -> usize {
        (libm::round(BRIDGE_SLOPE_M / self.config.step_m) as usize).clamp(1, RESUME_CAPACITY - 1)
    }

    /// Fills the hole before the held values with a cubic (Hermite) from the
    /// level and slope before it to those after, the values after it
    /// lifted, when the estimate restarted in it, to continue the level
    /// (the level is not observable, so the trapezoid of the two slopes
    /// over the hole is the best guess), and feeds it all.
    #[inline(never)]
    fn bridge_hole(&mut self, out: &mut TrackOutput) {
        let step = self.config.step_m as f32;
        let a = self.ideal.last();
        let y0 = self.ideal.value(a);
        let n = (self.slope_marks() as u32).min(a);
        let s0 = if n > 0 {
            (y0 - self.ideal.value(a - n)) / (n as f32 * step)
        } else {
            0.0
        };
        let b = &self.bridge;
        let held = b.resume.len();
        if held < 2 || self.bridge.holes.is_full() {
            // Too little to bridge with, or too many bridges in flight.
            self.end_ideal();
            return;
        }
        let s1 = (b.resume[held - 1] - b.resume[0]) / ((held - 1) as f32 * step);
        let gap = b.resume_first - (b.first + u64::from(a));
        let span = gap as f32 * step;
        let offset = if b.broken {
            y0 + 0.5 * (s0 + s1) * span - b.resume[0]
        } else {
            b.offset
        };
        let y1 = b.resume[0] + offset;
        for k in 1..gap {
            let t = k as f32 / gap as f32;
            let (t2, t3) = (t * t, t * t * t);
            let v = (2.0 * t3 - 3.0 * t2 + 1.0) * y0
                + (t3 - 2.0 * t2 + t) * span * s0
                + (3.0 * t2 - 2.0 * t3) * y1
                + (t3 - t2) * span * s1;
            self.feed_ideal(v, out);
        }
        let resume = core::mem::take(&mut self.bridge.resume);
        let _ = self
            .bridge
            .holes
            .push_back((a, a.saturating_add(sat32(gap))));
        self.bridge.offset = offset;
        self.bridge.broken = false;
        self.bridge.in_hole = false;
        for x in resume {
            self.feed_ideal(x + offset, out);
        }
    }

    /// Feeds one value of the stretch (filtered by [`Self::catch_up`]).
    fn feed_ideal(&mut self, x: f32, out: &mut TrackOutput) {
        while self.ideal.full() {
            self.step_ideal(out);
        }
        self.ideal.feed(x);
    }

    /// The zero-phase D1's filtering, a few steps a push: one a value in a
    /// steady run, the backlog of a bridge over some pushes, the end of a
    /// stretch ([`IDEAL_STEPS_PER_PUSH`]).
    fn catch_up(&mut self, out: &mut TrackOutput) {
        for _ in 0..IDEAL_STEPS_PER_PUSH {
            if !self.ideal.busy() {
                break;
            }
            self.step_ideal(out);
        }
    }

    /// Ends the zero-phase D1's stretch (values held after a hole, too few
    /// for a bridge, are left out); its last values come out of
    /// [`Self::catch_up`], a few steps a push, or [`Self::finish`].
    fn end_ideal(&mut self) {
        self.bridge.resume.clear();
        self.bridge.in_hole = false;
        self.ideal.end();
    }

    /// One step of the zero-phase D1; its outputs to the sections.
    fn step_ideal(&mut self, out: &mut TrackOutput) {
        for (i, d1) in self.ideal.step() {
            let settling = self.ideal_settling(i);
            let at = (self.bridge.first + u64::from(i)) as f64 * self.config.step_m;
            self.account(ZERO_PHASE, d1, at, settling, out);
        }
    }

    /// Whether the zero-phase D1 at index `i` of the stretch is flagged:
    /// near its ends or a bridged hole.
    fn ideal_settling(&mut self, i: u32) -> bool {
        let step = self.config.step_m;
        let edge = libm::ceil(IDEAL_D1_EDGE_M / step) as u32;
        let near = libm::ceil(IDEAL_D1_HOLE_M / step) as u32;
        while let Some(&(_, b)) = self.bridge.holes.front() {
            if b.saturating_add(near) < i {
                self.bridge.holes.pop_front();
            } else {
                break;
            }
        }
        // (`ended`, not `flushing`: the step that gives the last values has
        // already made the stretch idle.)
        let ended = self.ideal.ended() && self.ideal.last() - i < edge;
        i < edge
            || ended
            || self
                .bridge
                .holes
                .iter()
                .any(|&(a, b)| i.saturating_add(near) >= a && i <= b.saturating_add(near))
    }

    /// Adds the D1 value `x` at `at` of `family` ([`CAUSAL`] or
    /// [`ZERO_PHASE`]) to its sections and alerts.
    fn account(&mut self, family: usize, x: f32, at: f64, settling: bool, out: &mut TrackOutput) {
        if at < 0.0 {
            return;
        }
        let zero_phase = family == ZERO_PHASE;
        for i in 0..MAX_SECTION_SCALES {
            let Some(acc) = self.sections[family][i].as_mut() else {
                continue;
            };
            if acc.inside.holds(at) {
                acc.add(x, at, settling);
                continue;
            }
            let k = section_index(at, acc.length_m);
            if acc.index != Some(k) {
                let done = acc.stats(zero_phase);
                acc.clear(Some(k));
                if let Some(st) = done {
                    self.queue(TrackEvent::Section(st), out);
                }
            }
            if let Some(acc) = self.sections[family][i].as_mut() {
                acc.add(x, at, settling);
            }
        }
        if !self.alert_inside[family].holds(at) {
            let k = section_index(at, self.alert_len);
            if self.alert_section[family] != Some(k) {
                self.alert_section[family] = Some(k);
                self.alerted[family] = false;
            }
            self.alert_inside[family] = Bounds::of(k, self.alert_len);
        }
        let limit = self.config.alert_limit_m;
        if !self.alerted[family] && libm::fabsf(x) > limit {
            self.alerted[family] = true;
            self.queue(
                TrackEvent::Alert(Alert {
                    at_m: at,
                    peak_m: x,
                    limit_m: limit,
                    zero_phase,
                }),
                out,
            );
        }
    }
}

/// The zero-phase D1's stretch over holes (see [`TrackQuality::bridge_hole`]).
#[derive(Clone, Debug, Default)]
struct Bridge {
    /// Grid mark of the stretch's value 0.
    first: u64,
    /// Level added to the estimate since the last restart bridged.
    offset: f32,
    /// Marks were missed since the last value fed (a hole, which starts
    /// at `first` + the values fed).
    in_hole: bool,
    /// The estimate restarted (its level jumped) since the last value fed.
    broken: bool,
    /// Values after a hole, held for the slope there, from grid mark
    /// `resume_first`.
    resume: heapless::Vec<f32, RESUME_CAPACITY>,
    resume_first: u64,
    /// Bridged holes still in reach of the values to come (stretch indices
    /// of the values each side).
    holes: Deque<(u32, u32), HOLE_CAPACITY>,
}

/// The section families of [`TrackQuality`].
const CAUSAL: usize = 0;
const ZERO_PHASE: usize = 1;

fn sat32(x: u64) -> u32 {
    u32::try_from(x).unwrap_or(u32::MAX)
}
