//! Suspension health: which of bogie 1's elements is weak or broken, by
//! comparing hypotheses (multiple-model adaptive estimation: Magill, IEEE TAC
//! 10(4), 1965; for suspension monitoring e.g. Li, Goodall et al., "Estimation
//! of railway vehicle suspension parameters for condition monitoring",
//! Control Engineering Practice 15(1), 2007).
//!
//! A bank of observers ([`crate::observer`]) runs side by side: the healthy
//! vehicle and, for each of the six elements the board watches (primary
//! spring and damper of wheelsets 1 and 2, secondary spring and damper of
//! bogie 1), the vehicle with that element at [`FRACTIONS`] of its nominal
//! value. Each observer's innovations give a Gaussian log-likelihood per step;
//! their sums, forgotten over a distance window, rank the hypotheses. A fault
//! is declared when a faulted hypothesis beats the healthy one by
//! [`SuspensionConfig::threshold`] and the fraction interpolated through the
//! three likelihoods of its element (healthy, half, broken) is below
//! [`SuspensionConfig::fault_fraction`].
//!
//! "Broken" is modelled as [`BROKEN_FRACTION`] rather than 0: with the
//! secondary spring at 0 the carbody has a rigid pitch mode that no
//! accelerometer can see, and the filter design needs a detectable model.

use crate::event::{ElementId, ElementKind, ElementPart};
use crate::model::{self, Vertical6};
use crate::observer::{self, DesignError, FilterDesign, ObserverConfig, Update};

/// The fraction that stands for a broken element.
pub const BROKEN_FRACTION: f32 = 0.05;
/// The fractions each element is hypothesised at.
pub const FRACTIONS: [f32; 2] = [0.5, BROKEN_FRACTION];
/// Elements watched: bogie 1's primary (wheelsets 1, 2) and secondary ones.
pub const ELEMENTS: [ElementId; 6] = [
    ElementId::new(ElementKind::Primary, ElementPart::Spring, 1),
    ElementId::new(ElementKind::Primary, ElementPart::Damper, 1),
    ElementId::new(ElementKind::Primary, ElementPart::Spring, 2),
    ElementId::new(ElementKind::Primary, ElementPart::Damper, 2),
    ElementId::new(ElementKind::Secondary, ElementPart::Spring, 1),
    ElementId::new(ElementKind::Secondary, ElementPart::Damper, 1),
];
/// Observers in the bank: healthy first, then each element at each fraction.
pub const HYPOTHESES: usize = 1 + ELEMENTS.len() * FRACTIONS.len();

/// The element and fraction of hypothesis `h` (`None` for the healthy one).
pub fn hypothesis(h: usize) -> Option<(ElementId, f32)> {
    if h == 0 || h >= HYPOTHESES {
        return None;
    }
    let i = h - 1;
    Some((
        ELEMENTS[i / FRACTIONS.len()],
        FRACTIONS[i % FRACTIONS.len()],
    ))
}

fn model_kind(kind: ElementKind) -> model::ElementKind {
    match kind {
        ElementKind::Primary => model::ElementKind::Primary,
        ElementKind::PrimaryLongitudinal => model::ElementKind::PrimaryLongitudinal,
        ElementKind::Secondary => model::ElementKind::Secondary,
    }
}

/// `model` with element `id` scaled to `fraction` of its nominal value.
pub fn faulted(model: &Vertical6, id: ElementId, fraction: f32) -> Vertical6 {
    let mut m = model.clone();
    let f = f64::from(fraction);
    let (spring, damper) = match id.part {
        ElementPart::Spring => (f, 1.0),
        ElementPart::Damper => (1.0, f),
    };
    m.scale_element(model_kind(id.kind), id.index, spring, damper);
    m
}

/// Designs the whole bank (design-time, f64).
pub fn design_bank(
    model: &Vertical6,
    cfg: &ObserverConfig,
) -> Result<[FilterDesign; HYPOTHESES], DesignError> {
    let healthy = observer::design(model, cfg)?;
    let mut bank = [healthy; HYPOTHESES];
    for (h, slot) in bank.iter_mut().enumerate().skip(1) {
        if let Some((id, fraction)) = hypothesis(h) {
            *slot = observer::design(&faulted(model, id, fraction), cfg)?;
        }
    }
    Ok(bank)
}

/// Decision settings.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "bake", derive(databake::Bake), databake(path = railmon_core::suspension))]
pub struct SuspensionConfig {
    /// Forgetting distance of the log-likelihood sums, m.
    pub window_m: f32,
    /// Distance of usable data needed before any decision, m.
    pub warmup_m: f32,
    /// Log-likelihood margin of the best faulted hypothesis over the
    /// healthy one that declares a fault.
    pub threshold: f32,
    /// A fault needs an estimated fraction below this.
    pub fault_fraction: f32,
    /// Each step's log-likelihood is clipped below at this, so one outlier
    /// cannot decide.
    pub min_step_log_likelihood: f32,
    /// The best element's best hypothesis must also beat every other
    /// element's best by this margin (isolation), nats.
    pub isolation: f32,
}

impl SuspensionConfig {
    pub const DEFAULT: Self = Self {
        window_m: 300.0,
        warmup_m: 100.0,
        threshold: 300.0,
        fault_fraction: 0.75,
        min_step_log_likelihood: -25.0,
        isolation: 1000.0,
    };
}

/// A finding of [`SuspensionHealth`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Finding {
    pub element: ElementId,
    /// Estimated remaining fraction, 0..1.
    pub fraction: f32,
}

/// The hypothesis comparison over the bank's updates.
#[derive(Clone, Debug, PartialEq)]
pub struct SuspensionHealth {
    config: SuspensionConfig,
    log_likelihood: [f32; HYPOTHESES],
    usable_m: f32,
    reported: Option<Finding>,
}

/// The maximum on [0, 1] of the parabola through `(1, l1)`, `(0.5, lh)`,
/// `(b, lb)` with `b` = [`BROKEN_FRACTION`]: the fraction that the three
/// likelihoods favour (the best of the three points when the parabola opens
/// upwards).
pub fn interpolate_fraction(l1: f32, lh: f32, lb: f32) -> f32 {
    let (x0, x1, x2) = (1.0f32, FRACTIONS[0], BROKEN_FRACTION);
    // Newton form: L = l1 + d1 (x − x0) + d2 (x − x0)(x − x1).
    let d1 = (lh - l1) / (x1 - x0);
    let d12 = (lb - lh) / (x2 - x1);
    let d2 = (d12 - d1) / (x2 - x0);
    let best_point = if l1 >= lh && l1 >= lb {
        x0
    } else if lh >= lb {
        x1
    } else {
        x2
    };
    if d2.is_nan() || d2 >= 0.0 {
        return if best_point == x2 { 0.0 } else { best_point };
    }
    // dL/dx = d1 + d2 (2x − x0 − x1) = 0.
    let x = (0.5 * (x0 + x1 - d1 / d2)).clamp(0.0, 1.0);
    if x <= BROKEN_FRACTION {
        0.0
    } else {
        x
    }
}

impl SuspensionHealth {
    pub fn new(config: &SuspensionConfig) -> Self {
        Self {
            config: *config,
            log_likelihood: [0.0; HYPOTHESES],
            usable_m: 0.0,
            reported: None,
        }
    }

    /// Forgets the evidence (after a filter reset or a sensor fault); a
    /// reported finding stays reported.
    pub fn restart(&mut self) {
        self.log_likelihood = [0.0; HYPOTHESES];
        self.usable_m = 0.0;
    }

    /// The log-likelihood sums, healthy first.
    pub fn log_likelihoods(&self) -> &[f32; HYPOTHESES] {
        &self.log_likelihood
    }

    /// The last finding reported.
    pub fn reported(&self) -> Option<Finding> {
        self.reported
    }

    /// The current best explanation, if it is a fault.
    pub fn assess(&self) -> Option<Finding> {
        if self.usable_m < self.config.warmup_m {
            return None;
        }
        let l = &self.log_likelihood;
        let (best, _) = l
            .iter()
            .enumerate()
            .fold((0, f32::NEG_INFINITY), |(bi, bv), (i, &v)| {
                if v > bv {
                    (i, v)
                } else {
                    (bi, bv)
                }
            });
        let margin = l[best] - l[0];
        if best == 0 || margin.is_nan() || margin <= self.config.threshold {
            return None;
        }
        let e = (best - 1) / FRACTIONS.len();
        let base = 1 + e * FRACTIONS.len();
        // Isolation: the runner-up among the other elements.
        let runner_up = l
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(i, _)| (i - 1) / FRACTIONS.len() != e)
            .map(|(_, &v)| v)
            .fold(f32::NEG_INFINITY, f32::max);
        let separation = l[best] - runner_up;
        if separation.is_nan() || separation <= self.config.isolation {
            return None;
        }
        let fraction = interpolate_fraction(l[0], l[base], l[base + 1]);
        (fraction < self.config.fault_fraction).then_some(Finding {
            element: ELEMENTS[e],
            fraction,
        })
    }

    /// Adds one bank step run `distance_m` since the last. Returns a new
    /// finding to report: a first fault, another element, or a fraction that
    /// moved by more than 0.2 from the last report.
    pub fn update(
        &mut self,
        updates: &[Option<Update>; HYPOTHESES],
        distance_m: f32,
    ) -> Option<Finding> {
        if updates.iter().any(|u| u.is_none()) || distance_m.is_nan() || distance_m < 0.0 {
            return None;
        }
        let forget = libm::expf(-distance_m / self.config.window_m);
        for (l, u) in self.log_likelihood.iter_mut().zip(updates) {
            if let Some(u) = u {
                let step = if u.log_likelihood.is_finite() {
                    u.log_likelihood.max(self.config.min_step_log_likelihood)
                } else {
                    self.config.min_step_log_likelihood
                };
                *l = forget * *l + step;
            }
        }
        self.usable_m += distance_m;
        let finding = self.assess()?;
        let new = match self.reported {
            None => true,
            Some(r) => {
                r.element != finding.element || libm::fabsf(r.fraction - finding.fraction) > 0.2
            }
        };
        if new {
            self.reported = Some(finding);
            Some(finding)
        } else {
            None
        }
    }
}
