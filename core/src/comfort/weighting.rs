//! The frequency weightings as analog transfer functions.
//!
//! Every weighting is the product of up to four second-order factors and a
//! gain (ISO 2631-1:1997 Annex A; the same form and parameters in ISO 8041,
//! whose table also adds Wb), with `s = j 2 pi f` and `w_i = 2 pi f_i`:
//!
//! ```text
//! band-limiting high-pass  Hh(s) = s^2 / (s^2 + s w1/Q1 + w1^2)
//! band-limiting low-pass   Hl(s) = w2^2 / (s^2 + s w2/Q2 + w2^2)
//! a-v transition           Ht(s) = (1 + s/w3) / (1 + s/(w4 Q4) + s^2/w4^2)
//! upward step              Hs(s) = (w5/w6)^2 (1 + s/(w5 Q5) + s^2/w5^2)
//!                                            / (1 + s/(w6 Q6) + s^2/w6^2)
//! weighting                W(s)  = K Hh Hl Ht Hs
//! ```
//!
//! A factor whose frequencies are infinite ("∞" in the tables) is 1. The step
//! is normalised to unity gain at high frequency (its low-frequency gain is
//! `(f5/f6)^2`), which is the normalisation in which the tables give K.

use crate::linalg::Complex;
use core::f64::consts::{PI, SQRT_2};
use core::fmt;

/// `1/sqrt(2)`: Q1 and Q2 of every band-limiting filter here (ISO 2631-1
/// Table A.2; ISO 8041 gives it as the exact value, ISO 2631-4 rounds it to
/// 0.71).
pub const Q_BUTTERWORTH: f64 = 1.0 / SQRT_2;

/// A frequency weighting of ISO 2631-1 / ISO 8041.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "bake", derive(databake::Bake), databake(path = railmon_core::comfort))]
pub enum Weighting {
    /// Vertical (z) whole-body vibration, seated/standing/recumbent (ISO 2631-1
    /// Table 3 principal weighting).
    Wk,
    /// Horizontal (x, y) whole-body vibration (ISO 2631-1 Table 3); EN 12299
    /// uses it for the x and y axes.
    Wd,
    /// Vertical vibration for railway comfort: ISO 2631-4:2001 Table A.1 and
    /// ISO 8041 (Q4 = 0.55, Q5 = 0.90, Q6 = 0.95, K = 1.024). See the module
    /// documentation of [`crate::comfort`] for the second set in circulation.
    Wb,
    /// Seat-back x-axis (ISO 2631-1 Table 4).
    Wc,
    /// Rotational vibration, all axes (ISO 2631-1 Table 4); input in rad/s².
    We,
    /// The other published Wb: Q4 = 0.63, Q5 = Q6 = 0.80 (K = 0.4 with the
    /// step at unit DC gain, i.e. 1.024 here), the set used by open-source
    /// EN 12299 evaluations (it descends from UIC 513). Provided for
    /// comparison and for users whose reference uses it; up to 13 % different
    /// from [`Weighting::Wb`] (at 16 Hz).
    WbUic,
}

/// The parameters of one weighting, frequencies in Hz; `f64::INFINITY` marks a
/// factor that is absent, as "∞" does in the tables.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct WeightingParams {
    pub f1: f64,
    pub q1: f64,
    pub f2: f64,
    pub q2: f64,
    pub f3: f64,
    pub f4: f64,
    pub q4: f64,
    pub f5: f64,
    pub q5: f64,
    pub f6: f64,
    pub q6: f64,
    pub k: f64,
}

const INF: f64 = f64::INFINITY;

impl Weighting {
    /// Every weighting, in declaration order.
    pub const ALL: [Weighting; 6] = [
        Weighting::Wk,
        Weighting::Wd,
        Weighting::Wb,
        Weighting::Wc,
        Weighting::We,
        Weighting::WbUic,
    ];

    /// The analog parameters.
    pub const fn params(self) -> WeightingParams {
        // Band limiting is the same for all of these: f1 = 0.4 Hz, f2 = 100 Hz,
        // Q1 = Q2 = 1/sqrt(2) (ISO 2631-1:1997 Table A.2; ISO 8041 table;
        // ISO 2631-4:2001 Table A.1 for Wb).
        let band = WeightingParams {
            f1: 0.4,
            q1: Q_BUTTERWORTH,
            f2: 100.0,
            q2: Q_BUTTERWORTH,
            f3: INF,
            f4: INF,
            q4: 1.0,
            f5: INF,
            q5: 1.0,
            f6: INF,
            q6: 1.0,
            k: 1.0,
        };
        match self {
            // ISO 2631-1:1997 Table A.2 / ISO 8041: f3 = f4 = 12.5 Hz,
            // Q4 = 0.63, f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91, K = 1.
            Weighting::Wk => WeightingParams {
                f3: 12.5,
                f4: 12.5,
                q4: 0.63,
                f5: 2.37,
                q5: 0.91,
                f6: 3.35,
                q6: 0.91,
                ..band
            },
            // ISO 2631-1:1997 Table A.2 / ISO 8041: f3 = f4 = 2 Hz, Q4 = 0.63,
            // no step, K = 1.
            Weighting::Wd => WeightingParams {
                f3: 2.0,
                f4: 2.0,
                q4: 0.63,
                ..band
            },
            // ISO 2631-4:2001 Table A.1 / ISO 8041: f3 = f4 = 16 Hz, Q4 = 0.55,
            // f5 = 2.5 Hz, Q5 = 0.9, f6 = 4 Hz, Q6 = 0.95, K = 1.024 (BS 6841:1987
            // has the same Qs with K = 0.4 = 1.024 (2.5/4)^2 for a unit-DC step).
            Weighting::Wb => WeightingParams {
                f3: 16.0,
                f4: 16.0,
                q4: 0.55,
                f5: 2.5,
                q5: 0.90,
                f6: 4.0,
                q6: 0.95,
                k: 1.024,
                ..band
            },
            // ISO 2631-1:1997 Table A.2 / ISO 8041: f3 = f4 = 8 Hz, Q4 = 0.63,
            // no step, K = 1.
            Weighting::Wc => WeightingParams {
                f3: 8.0,
                f4: 8.0,
                q4: 0.63,
                ..band
            },
            // ISO 2631-1:1997 Table A.2 / ISO 8041: f3 = f4 = 1 Hz, Q4 = 0.63,
            // no step, K = 1.
            Weighting::We => WeightingParams {
                f3: 1.0,
                f4: 1.0,
                q4: 0.63,
                ..band
            },
            // The UIC 513 / EN 12299-implementation set: f3 = f4 = 16 Hz,
            // Q4 = 0.63, f5 = 2.5 Hz, Q5 = 0.8, f6 = 4 Hz, Q6 = 0.8, K = 0.4 for
            // a unit-DC step, i.e. 0.4 (4/2.5)^2 = 1.024 in the form used here.
            Weighting::WbUic => WeightingParams {
                f3: 16.0,
                f4: 16.0,
                q4: 0.63,
                f5: 2.5,
                q5: 0.80,
                f6: 4.0,
                q6: 0.80,
                k: 1.024,
                ..band
            },
        }
    }

    /// The analog weighting's magnitude and phase (rad) at `f_hz`, evaluated
    /// directly from the transfer function in `f64`. Negative frequencies give
    /// the conjugate response; a non-finite `f_hz` gives NaNs.
    pub fn analog_response(self, f_hz: f64) -> (f64, f64) {
        let h = self.analog_complex(f_hz);
        (h.abs(), libm::atan2(h.im, h.re))
    }

    /// The analog transfer function at `s = j 2 pi f`.
    pub(crate) fn analog_complex(self, f_hz: f64) -> Complex {
        let mut h = Complex::real(self.params().k);
        for sec in self.analog_sections().iter().flatten() {
            h = h * sec.eval(f_hz);
        }
        h
    }

    /// The factors present in this weighting, in cascade order.
    pub(crate) fn analog_sections(self) -> [Option<AnalogSection>; 4] {
        let p = self.params();
        let w1 = 2.0 * PI * p.f1;
        let w2 = 2.0 * PI * p.f2;
        let hp = AnalogSection {
            kind: SectionKind::HighPass,
            b: [0.0, 0.0, 1.0],
            a: [w1 * w1, w1 / p.q1, 1.0],
        };
        let lp = AnalogSection {
            kind: SectionKind::LowPass,
            b: [w2 * w2, 0.0, 0.0],
            a: [w2 * w2, w2 / p.q2, 1.0],
        };
        let av = (p.f4.is_finite()).then(|| {
            let w3 = 2.0 * PI * p.f3;
            let w4 = 2.0 * PI * p.f4;
            AnalogSection {
                kind: SectionKind::Transition,
                // f3 = ∞ with finite f4 (Wf) would make the zero vanish.
                b: [1.0, if p.f3.is_finite() { 1.0 / w3 } else { 0.0 }, 0.0],
                a: [1.0, 1.0 / (w4 * p.q4), 1.0 / (w4 * w4)],
            }
        });
        let step = (p.f5.is_finite() && p.f6.is_finite()).then(|| {
            let w5 = 2.0 * PI * p.f5;
            let w6 = 2.0 * PI * p.f6;
            // (w5/w6)^2 (1 + s/(w5 Q5) + s^2/w5^2) / (1 + s/(w6 Q6) + s^2/w6^2)
            // = (w5^2 + s w5/Q5 + s^2) / (w6^2 + s w6/Q6 + s^2).
            AnalogSection {
                kind: SectionKind::Step,
                b: [w5 * w5, w5 / p.q5, 1.0],
                a: [w6 * w6, w6 / p.q6, 1.0],
            }
        });
        [Some(hp), Some(lp), av, step]
    }
}

impl Weighting {
    /// The weighting's name as reports print it.
    pub const fn name(self) -> &'static str {
        match self {
            Weighting::Wk => "Wk",
            Weighting::Wd => "Wd",
            Weighting::Wb => "Wb",
            Weighting::Wc => "Wc",
            Weighting::We => "We",
            Weighting::WbUic => "Wb (UIC 513 set)",
        }
    }
}

impl fmt::Display for Weighting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which factor of the weighting a section is; the digital design differs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SectionKind {
    HighPass,
    LowPass,
    Transition,
    Step,
}

/// `H(s) = (b0 + b1 s + b2 s^2) / (a0 + a1 s + a2 s^2)`, `s` in rad/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct AnalogSection {
    pub kind: SectionKind,
    pub b: [f64; 3],
    pub a: [f64; 3],
}

impl AnalogSection {
    pub fn eval(&self, f_hz: f64) -> Complex {
        let s = Complex::new(0.0, 2.0 * PI * f_hz);
        poly(self.b, s) / poly(self.a, s)
    }
}

/// `c0 + c1 x + c2 x^2`.
pub(crate) fn poly(c: [f64; 3], x: Complex) -> Complex {
    Complex::real(c[0]) + x * (Complex::real(c[1]) + x.scale(c[2]))
}
