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
use crate::observer::{
    self, DesignError, FilterDesign, ObserverConfig, Update, LEVELS, NOMINAL_LEVEL,
};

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

/// Hypotheses whose evidence is their best over every track level (a
/// generalised likelihood ratio over the level), healthy first: a weaker
/// primary damper 1 reads less of the rail's velocity through the sensor
/// above wheelset 1, which a lower level also explains, so their ranking
/// is only right at each model's own best level. Measured on FRA 5 at
/// 40 km/h (rail to 0.04 m), the healthy vehicle's best level is 3× the
/// prior's; at the prior's level the broken-damper-1 hypotheses lose to
/// secondary.damper.1 on a broken damper 1. Every other hypothesis runs at
/// the healthy model's best level and is compared with it there.
pub const LEVEL_HYPOTHESES: [usize; 3] = [0, 3, 4];
/// Level filters of each [`LEVEL_HYPOTHESES`] entry besides its own at
/// [`NOMINAL_LEVEL`].
pub const OTHER_LEVELS: usize = LEVELS - 1;
/// The track level of level filter `j`.
pub const fn other_level(j: usize) -> usize {
    if j < NOMINAL_LEVEL {
        j
    } else {
        j + 1
    }
}
/// Evidence a best level must gain over the current one to take over, nats.
pub const LEVEL_HYSTERESIS: f32 = 20.0;

/// Whether hypothesis `h` reads the rail under wheelset 2 from its own past
/// estimate. The healthy one is the rail itself; the broken-damper-1 one
/// ties its rail to the sensor so weakly that its own estimate, fed back
/// 2.5 m later, diverged (1750 resets in 3 km on FRA 5 at 40 km/h): it
/// reads the healthy rail.
pub const fn reads_own_rail(h: usize) -> bool {
    h != 0 && h != 4
}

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
    /// The same for the [`LEVEL_HYPOTHESES`] (primary damper 1). Default
    /// 1500, as the others: over the 45 healthy runs of
    /// `scripts/evaluate_suspension.py` (210 km, `--mismatch 10`) damper 1's
    /// largest margin is 429 nats. It was 3000 while the rail estimate's
    /// level drifted with the bias warm-up's error (`ObserverConfig::bias_walk`),
    /// which gave damper 1 up to 9970 nats on healthy runs; at 1500 broken
    /// damper 1 is named at 348 m instead of 817 m.
    pub level_threshold: f32,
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
        window_m: 1000.0,
        warmup_m: 100.0,
        threshold: 1500.0,
        level_threshold: 1500.0,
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
    /// Windowed log-likelihood of each bank filter (the level hypotheses'
    /// at [`NOMINAL_LEVEL`], the others' at the followed level).
    log_likelihood: [f32; HYPOTHESES],
    /// The level hypotheses' at their other levels.
    level_log_likelihood: [[f32; OTHER_LEVELS]; LEVEL_HYPOTHESES.len()],
    /// The healthy model's, summed at the level the others followed.
    followed: f32,
    /// The level the others follow.
    level: usize,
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
            level_log_likelihood: [[0.0; OTHER_LEVELS]; LEVEL_HYPOTHESES.len()],
            followed: 0.0,
            level: NOMINAL_LEVEL,
            usable_m: 0.0,
            reported: None,
        }
    }

    /// Forgets the evidence (after a filter reset or a sensor fault); a
    /// reported finding stays reported, and the followed level stays.
    pub fn restart(&mut self) {
        self.log_likelihood = [0.0; HYPOTHESES];
        self.level_log_likelihood = [[0.0; OTHER_LEVELS]; LEVEL_HYPOTHESES.len()];
        self.followed = 0.0;
        self.usable_m = 0.0;
    }

    /// The track level the non-level hypotheses should run at.
    pub fn level(&self) -> usize {
        self.level
    }

    /// Level hypothesis `g`'s windowed log-likelihood at track level `l`.
    fn at_level(&self, g: usize, l: usize) -> f32 {
        if l == NOMINAL_LEVEL {
            self.log_likelihood[LEVEL_HYPOTHESES[g]]
        } else {
            let j = if l < NOMINAL_LEVEL { l } else { l - 1 };
            self.level_log_likelihood[g][j]
        }
    }

    /// Level hypothesis `g`'s best level and log-likelihood there.
    fn best_level(&self, g: usize) -> (usize, f32) {
        (0..LEVELS).fold((NOMINAL_LEVEL, f32::NEG_INFINITY), |(bl, bv), l| {
            let v = self.at_level(g, l);
            if v > bv {
                (l, v)
            } else {
                (bl, bv)
            }
        })
    }

    /// Each hypothesis's evidence over the healthy one, nats (healthy: 0):
    /// a level hypothesis's best over levels against the healthy best, any
    /// other's against the healthy model at the same, followed, levels.
    pub fn margins(&self) -> [f32; HYPOTHESES] {
        self.margins_over(self.best_level(0).1)
    }

    /// [`Self::margins`] given the healthy model's best log-likelihood.
    fn margins_over(&self, healthy_best: f32) -> [f32; HYPOTHESES] {
        let mut m = [0.0; HYPOTHESES];
        for (h, out) in m.iter_mut().enumerate().skip(1) {
            *out = match LEVEL_HYPOTHESES.iter().position(|&g| g == h) {
                Some(g) => self.best_level(g).1 - healthy_best,
                None => self.log_likelihood[h] - self.followed,
            };
        }
        m
    }

    /// The last finding reported.
    pub fn reported(&self) -> Option<Finding> {
        self.reported
    }

    /// The current best explanation, if it is a fault.
    pub fn assess(&self) -> Option<Finding> {
        self.assess_over(self.best_level(0).1)
    }

    /// [`Self::assess`] given the healthy model's best log-likelihood.
    fn assess_over(&self, healthy_best: f32) -> Option<Finding> {
        if self.usable_m < self.config.warmup_m {
            return None;
        }
        let m = self.margins_over(healthy_best);
        let (best, margin) =
            m.iter()
                .enumerate()
                .skip(1)
                .fold((0, f32::NEG_INFINITY), |(bi, bv), (i, &v)| {
                    if v > bv {
                        (i, v)
                    } else {
                        (bi, bv)
                    }
                });
        let threshold = if LEVEL_HYPOTHESES.contains(&best) {
            self.config.level_threshold
        } else {
            self.config.threshold
        };
        if best == 0 || margin.is_nan() || margin <= threshold {
            return None;
        }
        let e = (best - 1) / FRACTIONS.len();
        let base = 1 + e * FRACTIONS.len();
        // Isolation: the runner-up among the other elements.
        let runner_up = m
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(i, _)| (i - 1) / FRACTIONS.len() != e)
            .map(|(_, &v)| v)
            .fold(f32::NEG_INFINITY, f32::max);
        let separation = margin - runner_up;
        if separation.is_nan() || separation <= self.config.isolation {
            return None;
        }
        let fraction = interpolate_fraction(0.0, m[base], m[base + 1]);
        (fraction < self.config.fault_fraction).then_some(Finding {
            element: ELEMENTS[e],
            fraction,
        })
    }

    fn clipped(&self, u: &Update) -> f32 {
        if u.log_likelihood.is_finite() {
            u.log_likelihood.max(self.config.min_step_log_likelihood)
        } else {
            self.config.min_step_log_likelihood
        }
    }

    /// Adds one bank step run `distance_m` since the last: `bank` from the
    /// bank's filters, `levels` from the level hypotheses' other levels.
    /// Returns a new finding to report: a first fault, another element, or
    /// a fraction that moved by more than 0.2 from the last report.
    pub fn update(
        &mut self,
        bank: &[Option<Update>; HYPOTHESES],
        levels: &[[Option<Update>; OTHER_LEVELS]; LEVEL_HYPOTHESES.len()],
        distance_m: f32,
    ) -> Option<Finding> {
        let complete = bank
            .iter()
            .chain(levels.iter().flatten())
            .all(|u| u.is_some());
        if !complete || distance_m.is_nan() || distance_m < 0.0 {
            return None;
        }
        let forget = libm::expf(-distance_m / self.config.window_m);
        // The healthy step at the level the others ran at this step.
        let healthy_here = if self.level == NOMINAL_LEVEL {
            bank[0]
        } else {
            let j = if self.level < NOMINAL_LEVEL {
                self.level
            } else {
                self.level - 1
            };
            levels[0][j]
        };
        let step = healthy_here.map_or(self.config.min_step_log_likelihood, |u| self.clipped(&u));
        self.followed = forget * self.followed + step;
        for h in 0..HYPOTHESES {
            let step = bank[h].map_or(self.config.min_step_log_likelihood, |u| self.clipped(&u));
            self.log_likelihood[h] = forget * self.log_likelihood[h] + step;
        }
        for g in 0..LEVEL_HYPOTHESES.len() {
            for j in 0..OTHER_LEVELS {
                let step =
                    levels[g][j].map_or(self.config.min_step_log_likelihood, |u| self.clipped(&u));
                self.level_log_likelihood[g][j] = forget * self.level_log_likelihood[g][j] + step;
            }
        }
        self.usable_m += distance_m;
        let (best, value) = self.best_level(0);
        if best != self.level && value > self.at_level(0, self.level) + LEVEL_HYSTERESIS {
            self.level = best;
        }
        let finding = self.assess_over(value)?;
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
