//! Ride comfort: the ISO 2631-1 / ISO 8041 frequency weightings and the
//! indices built on them — ISO 2631-1 §6 (r.m.s., running r.m.s., MTVV,
//! VDV, crest factor), EN 12299 (continuous comfort, simplified mean comfort
//! N_MV) and Sperling's Wz.
//!
//! # Weightings
//!
//! [`Weighting`] holds the analog definitions (ISO 2631-1:1997 Annex A,
//! parameters of its Table A.2, identical in ISO 8041; Wb from ISO 2631-4:2001
//! Table A.1 / ISO 8041), each the product of a band-limiting high-pass
//! (f1 = 0.4 Hz) and low-pass (f2 = 100 Hz), both Butterworth
//! (Q1 = Q2 = 1/√2), an acceleration–velocity transition (f3, f4, Q4), an
//! upward step (f5, Q5, f6, Q6) and a gain K:
//!
//! | | f3 = f4 Hz | Q4 | f5 Hz | Q5 | f6 Hz | Q6 | K |
//! |---|---|---|---|---|---|---|---|
//! | Wk | 12.5 | 0.63 | 2.37 | 0.91 | 3.35 | 0.91 | 1 |
//! | Wd | 2 | 0.63 | ∞ | | ∞ | | 1 |
//! | Wb | 16 | 0.55 | 2.5 | 0.90 | 4 | 0.95 | 1.024 |
//! | Wc | 8 | 0.63 | ∞ | | ∞ | | 1 |
//! | We | 1 | 0.63 | ∞ | | ∞ | | 1 |
//! | WbUic | 16 | 0.63 | 2.5 | 0.80 | 4 | 0.80 | 1.024 |
//!
//! (Wf, for motion sickness, is not provided.) The analog responses
//! reproduce ISO 2631-1 Table 3 (Wk, Wd) to its printed rounding. Note that
//! Wk is 0.967 at 4 Hz and peaks at 1.054 at 6.3 Hz.
//!
//! **Wb has two parameter sets in circulation.** ISO 2631-4:2001 and
//! ISO 8041 (whose table states its values as exact) give Q4 = 0.55,
//! Q5 = 0.90, Q6 = 0.95, K = 1.024; BS 6841:1987 gives the same Qs with
//! K = 0.4 for a step normalised to unit DC gain, which is the same gain
//! (1.024 (2.5/4)² = 0.4). The other set, Q4 = 0.63, Q5 = Q6 = 0.80 (K = 0.4
//! in the unit-DC form), is what open-source EN 12299 evaluations use and
//! descends from UIC 513; it differs from the first by up to 13 % (at
//! 16 Hz). [`Weighting::Wb`] is the ISO 2631-4 / ISO 8041 / BS 6841 set,
//! because three standards agree on it, one of them the instrumentation
//! standard; [`Weighting::WbUic`] is the other, and [`En12299Meter`] takes the
//! vertical weighting as a parameter. Which set the EN 12299:2009 text
//! prints has not been checked against the document itself.
//!
//! # Digital realisation
//!
//! [`WeightingFilter`] designs one biquad per factor in `f64` (module
//! `design`): the high-pass and the step by the bilinear transform pre-warped
//! at f1 and √(f5 f6) (far below Nyquist, so warping costs < 1e-4, and the
//! high-pass keeps its exact double zero at DC); the low-pass and the
//! a–v transition with impulse-invariant poles (`z = e^{sT}`), the
//! transition's real zero matched (`z = e^{-w3 T}`) and the remaining
//! numerator chosen to match the analog magnitude at DC, Nyquist (low-pass)
//! and at min(0.2 fs, 80 Hz) (M. Vicanek, *Matched Second Order Digital
//! Filters*, 2016). The bilinear transform alone misses the accuracy target
//! near 80 Hz: pre-warped at f2 and f4 it is 1.4 % off at fs = 1 kHz and 9 %
//! at 400 Hz, and at 200 Hz the 100 Hz low-pass (Nyquist itself) cannot be
//! pre-warped — unwarped it is 88 % off — while the matched design is 1.2 %
//! off at 200 Hz (test `bilinear_alone_would_miss_the_target`).
//!
//! Each section runs as a topology-preserving (trapezoidal) state-variable
//! filter in `f32`, coefficients designed in `f64` and stored in `f32`. The
//! usual direct form with `f32` coefficients fails: its 0.4 Hz poles sit
//! within 1e-3 of z = 1 and rounding moves them, giving 1.9 % error at
//! 4 kHz and 21 % at 10 kHz (test
//! `direct_form_with_f32_coefficients_would_fail`); the state-variable
//! form's coefficients (g = tan(w T/2), 1/Q) keep their relative precision
//! and the `f32` filter is within 2e-6 of the `f64` design at every rate
//! (test `design_sections_match_realised_sections`), so `f64` coefficients
//! are not needed.
//! [`WeightingFilter::digital_response`] evaluates the transfer function of
//! the stored `f32` coefficients exactly (as a state-space system at
//! `z = e^{jwT}`).
//!
//! Measured worst |digital/analog − 1| over 0.5–80 Hz (a 200-per-decade grid
//! and the one-third-octave centres, all six weightings; test
//! `accuracy_by_sample_rate`, asserted bound in brackets):
//!
//! | fs | 200 Hz | 400 Hz | 1 kHz | 4 kHz | 10 kHz |
//! |---|---|---|---|---|---|
//! | error | 1.2e-2 (1.5e-2) | 1.9e-3 (2.5e-3) | 4.2e-5 (1e-4) | 2.0e-6 (1e-5) | 3.4e-7 (1e-5) |
//!
//! and below 2 % at every rate from [`MIN_SAMPLE_RATE_HZ`] (200 Hz) to
//! [`MAX_SAMPLE_RATE_HZ`] (10 kHz) (worst 1.6 %, near 243 Hz). Phase: the
//! impulse-invariant sections lead the analog weighting by a near-constant
//! time, 0.84 samples at 200 Hz rising to 1.13 at 10 kHz, which no
//! single-axis quantity here depends on; after removing that lead the phase
//! error is below 0.17 rad at 200 Hz, 0.013 rad at 400 Hz and 0.001 rad from
//! 1 kHz up.
//!
//! **Settling.** Filters start from rest. The slowest transient is the
//! 0.4 Hz high-pass's, envelope `√2 e^{-w1 t/√2}` for a unit step: below 1 %
//! after 2.79 s. Measured (fs = 1 kHz, all weightings): a step's response
//! stays below 1 % of the step after 2.13 s, and a sine of 0.5–80 Hz is
//! within 1 % of its steady-state amplitude after 2.28 s.
//! [`SETTLING_TIME_S`] = 3 s; [`WeightingFilter::is_settled`] and
//! [`WeightingFilter::settling_samples`] give it per filter, and
//! [`VibrationMeter`] and [`En12299Meter`] exclude it.
//!
//! # ISO 2631-1 quantities
//!
//! [`VibrationMeter`] takes weighted samples and gives a
//! [`VibrationSummary`]: overall r.m.s. a_w, peak and crest factor (§6.2.1),
//! VDV = (∫ a_w⁴ dt)^¼ (§6.3.2), MTVV as the maximum of the running r.m.s.
//! with τ = 1 s in both forms of §6.3.1 — linear ([`RunningRms`], a moving
//! window in block-sum form: 100 sub-block sums instead of a τ·fs sample
//! ring, updated every τ/100) and exponential ([`ExpRunningRms`]) — and the
//! ratios MTVV/a_w (limit 1.5) and VDV/(a_w T^¼) (limit 1.75) of §6.3.3.
//!
//! # EN 12299
//!
//! Continuous comfort ([`ContinuousComfort`]): `C_Cx(t) = 2 a_x,5s^Wd(t)`,
//! `C_Cy(t) = 2 a_y,5s^Wd(t)`, `C_Cz(t) = 2 a_z,5s^Wb(t)`, with a 5 s moving
//! r.m.s. updated every 50 ms. Simplified mean comfort ([`MeanComfort`],
//! [`n_mv`]): `N_MV = 6 √((a_XP95^Wd)² + (a_YP95^Wd)² + (a_ZP95^Wb)²)` over a
//! 5 min zone of 60 consecutive, non-overlapping 5 s r.m.s. values per axis.
//!
//! **Percentile rule:** [`PercentileRule::NearestRank`] by default — sort
//! ascending and take 1-based rank ⌈0.95 n⌉, i.e. rank 57 of 60 (the fourth
//! largest value). It returns a measured value and is the smallest value
//! that 95 % of the intervals do not exceed. [`PercentileRule::Linear`]
//! (Hyndman–Fan type 7, numpy's default: `x[56] + 0.05 (x[57] − x[56])` for
//! n = 60) is available for comparison with tools that use it.
//!
//! # Sperling
//!
//! [`sperling_index`] over `(frequency Hz, peak amplitude m/s²)` components
//! of a one-sided amplitude spectrum of the unweighted acceleration;
//! see module `sperling` for F(f) and the spectrum it expects.
//!
//! # Sources not checked against the documents
//!
//! The EN 12299 factor 2 of continuous comfort, the Wb set it prints, and
//! Sperling's F(f) are as widely reproduced in the literature; clause
//! numbers are cited only where known.

mod design;
mod en12299;
mod filter;
mod metrics;
mod sperling;
mod weighting;

#[cfg(test)]
mod tests;

pub use en12299::{
    n_mv, percentile, ContinuousComfort, ContinuousComfortValue, En12299Meter, En12299Output,
    MeanComfort, MeanComfortZone, PercentileRule, COMFORT_INTERVAL_S, CONTINUOUS_COMFORT_FACTOR,
    N_MV_FACTOR, N_MV_PERCENTILE, ZONE_INTERVALS,
};
pub use filter::{
    WeightingDesign, WeightingFilter, MAX_SAMPLE_RATE_HZ, MIN_SAMPLE_RATE_HZ, SETTLING_TIME_S,
};
pub use metrics::{
    ExpRunningRms, RunningRms, VibrationMeter, VibrationSummary, CREST_FACTOR_LIMIT,
    MTVV_RATIO_LIMIT, RUNNING_RMS_BLOCKS, RUNNING_RMS_TAU_S, SUM_BLOCK, VDV_RATIO_LIMIT,
};
pub use sperling::{
    sperling_component, sperling_frequency_factor, sperling_index, SperlingDirection,
    SPERLING_CONSTANT,
};
pub use weighting::{Weighting, WeightingParams, Q_BUTTERWORTH};

use core::fmt;

/// Why a comfort computation gave no answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ComfortError {
    /// The sample rate is outside the supported range (or not a positive
    /// finite number).
    SampleRateOutOfRange,
    /// A duration is negative, not finite, or too long to count in samples.
    InvalidDuration,
    /// A list that needs at least one value is empty.
    Empty,
    /// An input value is NaN or infinite.
    NonFinite,
    /// A frequency or amplitude that must be non-negative is negative.
    Negative,
    /// A percentile outside (0, 100].
    PercentileOutOfRange,
}

impl fmt::Display for ComfortError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::SampleRateOutOfRange => "sample rate outside the supported range",
            Self::InvalidDuration => "duration is negative, not finite or too long",
            Self::Empty => "no values given",
            Self::NonFinite => "value is NaN or infinite",
            Self::Negative => "frequency or amplitude is negative",
            Self::PercentileOutOfRange => "percentile outside (0, 100]",
        })
    }
}

impl core::error::Error for ComfortError {}
