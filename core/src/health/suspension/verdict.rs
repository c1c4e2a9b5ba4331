//! Every watched element's [`Verdict`] at all times, from the spectral
//! comparison's evidence (see [`super::spectral`]).
//!
//! - `fault`: the comparison reported the element (latched: a spring does
//!   not mend itself; maintenance resets the board).
//! - `healthy`: the element's broken hypothesis is beaten by the healthy one
//!   by the fault threshold (the evidence would have found it broken as
//!   firmly as a fault is declared), none of its hypotheses (half, broken)
//!   is favoured over the healthy one at all, and the warm-up is run. Kept
//!   while the broken hypothesis stays below half the threshold
//!   (hysteresis: the evidence is forgotten over
//!   [`SpectralConfig::window_m`]) and none is favoured.
//! - `not_observable`: the sensor set cannot see it
//!   ([`SpectralConfig::observable`]).
//! - `healthy` also needs no hypothesis of any element to lead the healthy
//!   one by [`SpectralConfig::isolation`]: beside another fault the healthy
//!   car is no reference (a broken spring 2 was first put down to damper 2,
//!   and spring 2 itself then called healthy).
//! - otherwise `not_judged`, with the first reason that holds: a sensor
//!   fault (now, or the evidence forgotten for one), another element's
//!   fault leading, the speed (standing or
//!   too slow to score, with less than [`SpectralConfig::judge_m`] scored),
//!   the distance (less than that scored), the rail's excitation (run
//!   enough, the evidence still undecided).
//!
//! This is the multiple-model test's own decision rule (Magill, 1965) read
//! both ways: a sequential test accepts either hypothesis at a threshold on
//! the log-likelihood ratio (Wald, *Sequential Analysis*, 1947) and is
//! undecided in between.

use super::spectral::SpectralConfig;
use super::{Finding, ELEMENTS, FRACTIONS, HYPOTHESES};
use crate::messages::event::{NotJudged, Verdict};

/// Number of elements with a verdict.
pub const COUNT: usize = ELEMENTS.len();

/// What the verdicts are decided on, each time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evidence {
    /// Each hypothesis's margin over the healthy one, nats
    /// ([`super::spectral::SpectralHealth::margins`]).
    pub margins: [f32; HYPOTHESES],
    /// The margins a healthy verdict must also pass
    /// ([`super::spectral::SpectralHealth::healthy_margins`]).
    pub healthy_margins: [f32; HYPOTHESES],
    /// Run scored since the evidence (re)started, m.
    pub scored_m: f32,
    /// The comparison's last reported finding, if any.
    pub finding: Option<Finding>,
    /// A sensor fault is active, or the evidence was forgotten for one and
    /// has not been rebuilt ([`SpectralConfig::warmup_m`] scored since).
    pub sensor_fault: bool,
    /// The train stands or runs too slowly for the monitor to estimate
    /// (no evidence can be gathered).
    pub too_slow: bool,
}

/// Every element's verdict and its fault fraction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Verdicts {
    verdicts: [Verdict; COUNT],
    fractions: [Option<f32>; COUNT],
}

impl Verdicts {
    /// At start: nothing scored, observable elements not judged for the
    /// distance.
    pub fn new(config: &SpectralConfig) -> Self {
        Self {
            verdicts: core::array::from_fn(|e| {
                if config.observable[e] {
                    Verdict::NotJudged(NotJudged::Distance)
                } else {
                    Verdict::NotObservable
                }
            }),
            fractions: [None; COUNT],
        }
    }

    /// The verdicts, in [`ELEMENTS`]' order.
    pub fn verdicts(&self) -> &[Verdict; COUNT] {
        &self.verdicts
    }

    /// Element `e`'s fault fraction, when it is a fault.
    pub fn fraction(&self, e: usize) -> Option<f32> {
        self.fractions.get(e).copied().flatten()
    }

    /// Decides again on `evidence`; returns a bit per element whose
    /// verdict (or fault fraction) changed.
    pub fn update(&mut self, config: &SpectralConfig, evidence: &Evidence) -> u8 {
        let mut changed = 0u8;
        for e in 0..COUNT {
            let (verdict, fraction) = self.decide(config, evidence, e);
            if verdict != self.verdicts[e] || fraction != self.fractions[e] {
                self.verdicts[e] = verdict;
                self.fractions[e] = fraction;
                changed |= 1 << e;
            }
        }
        changed
    }

    fn decide(
        &self,
        config: &SpectralConfig,
        evidence: &Evidence,
        e: usize,
    ) -> (Verdict, Option<f32>) {
        if !config.observable[e] {
            return (Verdict::NotObservable, None);
        }
        if let Some(f) = evidence.finding.filter(|f| f.element == ELEMENTS[e]) {
            return (Verdict::Fault, Some(f.fraction));
        }
        if self.verdicts[e] == Verdict::Fault {
            return (Verdict::Fault, self.fractions[e]);
        }
        let base = 1 + e * FRACTIONS.len();
        let bar = if self.verdicts[e] == Verdict::Healthy {
            0.5 * config.threshold
        } else {
            config.threshold
        };
        // Health must show in both evidences (see `healthy_margins`).
        let beaten = [&evidence.margins, &evidence.healthy_margins]
            .iter()
            .all(|m| {
                let own = &m[base..base + FRACTIONS.len()];
                // Any evidence for a weakened element is no health (a damper at
                // half led healthy by 59 nats and was called healthy); the
                // last fraction is the broken one.
                !own.iter().any(|&m| m.is_nan() || m >= 0.0) && own[FRACTIONS.len() - 1] <= -bar
            });
        let others = (base..base + FRACTIONS.len()).collect::<heapless::Vec<usize, 4>>();
        let masked = (1..HYPOTHESES).filter(|h| !others.contains(h)).any(|h| {
            let m = evidence.margins[h];
            m.is_nan() || m >= config.isolation
        });
        let warm = evidence.scored_m >= config.warmup_m;
        if warm && !evidence.sensor_fault && beaten && !masked {
            return (Verdict::Healthy, None);
        }
        let why = if evidence.sensor_fault {
            NotJudged::SensorFault
        } else if masked && evidence.scored_m >= config.warmup_m {
            NotJudged::OtherFault
        } else if evidence.scored_m >= config.judge_m {
            NotJudged::Excitation
        } else if evidence.too_slow {
            NotJudged::Speed
        } else {
            NotJudged::Distance
        };
        (Verdict::NotJudged(why), None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::event::{ElementId, ElementKind, ElementPart};

    fn evidence(margins: [f32; HYPOTHESES], scored_m: f32) -> Evidence {
        Evidence {
            margins,
            healthy_margins: margins,
            scored_m,
            finding: None,
            sensor_fault: false,
            too_slow: false,
        }
    }

    /// Health must show in the evidence with a measured leak too: a lead
    /// there for the element's broken hypothesis keeps it not judged, as a
    /// profiled leak can stand in for a broken rear spring.
    #[test]
    fn health_must_show_with_the_measured_leak_too() {
        let mut v = Verdicts::new(&C);
        let mut ev = evidence([-3.0 * C.threshold; HYPOTHESES], 2000.0);
        ev.margins[0] = 0.0;
        ev.healthy_margins[0] = 0.0;
        // Spring 2 (element 2)'s hypotheses, in the measured evidence only.
        let base = 1 + 2 * FRACTIONS.len();
        ev.healthy_margins[base + 1] = 5.0;
        v.update(&C, &ev);
        assert_eq!(v.verdicts()[0], Verdict::Healthy);
        assert_eq!(v.verdicts()[2], Verdict::NotJudged(NotJudged::Excitation));
        ev.healthy_margins[base + 1] = -3.0 * C.threshold;
        v.update(&C, &ev);
        assert_eq!(v.verdicts()[2], Verdict::Healthy);
    }

    /// Margins with element `e`'s hypotheses at `half` and `broken`, the
    /// others far below the healthy one.
    fn with(e: usize, half: f32, broken: f32) -> [f32; HYPOTHESES] {
        let mut m = [-500.0; HYPOTHESES];
        m[0] = 0.0;
        m[1 + 2 * e] = half;
        m[2 + 2 * e] = broken;
        m
    }

    const C: SpectralConfig = SpectralConfig::DEFAULT;

    #[test]
    fn at_start_every_observable_element_is_not_judged_for_the_distance() {
        let v = Verdicts::new(&C);
        for (e, verdict) in v.verdicts().iter().enumerate() {
            let want = if C.observable[e] {
                Verdict::NotJudged(NotJudged::Distance)
            } else {
                Verdict::NotObservable
            };
            assert_eq!(*verdict, want, "{}", ELEMENTS[e]);
        }
        assert!(
            !C.observable[4] && !C.observable[5],
            "secondary: no carbody head"
        );
    }

    #[test]
    fn healthy_needs_the_warm_up_and_the_broken_hypothesis_beaten_by_the_threshold() {
        let mut v = Verdicts::new(&C);
        let t = C.threshold;
        // Beaten, but not yet warm.
        v.update(&C, &evidence(with(0, -10.0, -2.0 * t), C.warmup_m - 1.0));
        assert_eq!(v.verdicts()[0], Verdict::NotJudged(NotJudged::Distance));
        // Warm, beaten by less than the threshold (the other primary
        // elements, far below, are healthy).
        let changed = v.update(&C, &evidence(with(0, -10.0, -0.9 * t), C.warmup_m));
        assert_eq!(v.verdicts()[0], Verdict::NotJudged(NotJudged::Distance));
        assert_eq!(changed, 0b1110, "{changed:b}");
        let changed = v.update(&C, &evidence(with(0, -10.0, -1.01 * t), C.warmup_m));
        assert_eq!(v.verdicts()[0], Verdict::Healthy);
        assert_eq!(changed, 0b1, "{changed:b}");
        // Kept down to half the threshold, lost beyond.
        assert_eq!(
            v.update(&C, &evidence(with(0, -10.0, -0.6 * t), 2000.0)) & 1,
            0
        );
        assert_eq!(v.verdicts()[0], Verdict::Healthy);
        v.update(&C, &evidence(with(0, -10.0, -0.4 * t), 2000.0));
        assert_eq!(v.verdicts()[0], Verdict::NotJudged(NotJudged::Excitation));
        // A weakened hypothesis favoured at all is no health, and loses it.
        let mut v = Verdicts::new(&C);
        v.update(&C, &evidence(with(0, 1.0, -2.0 * t), 2000.0));
        assert_eq!(v.verdicts()[0], Verdict::NotJudged(NotJudged::Excitation));
        v.update(&C, &evidence(with(0, -1.0, -2.0 * t), 2000.0));
        assert_eq!(v.verdicts()[0], Verdict::Healthy);
        v.update(&C, &evidence(with(0, 0.5, -2.0 * t), 2000.0));
        assert_eq!(v.verdicts()[0], Verdict::NotJudged(NotJudged::Excitation));
        // NaN margins decide nothing.
        v.update(&C, &evidence(with(0, f32::NAN, f32::NAN), 2000.0));
        assert_eq!(v.verdicts()[0], Verdict::NotJudged(NotJudged::Excitation));
    }

    #[test]
    fn another_elements_lead_leaves_the_rest_not_judged() {
        let mut v = Verdicts::new(&C);
        // Element 0 clear of its faults; element 3's broken hypothesis
        // leads healthy by the isolation margin.
        let mut m = with(0, -10.0, -2.0 * C.threshold);
        m[2 + 2 * 3] = C.isolation;
        v.update(&C, &evidence(m, 1000.0));
        assert_eq!(v.verdicts()[0], Verdict::NotJudged(NotJudged::OtherFault));
        m[2 + 2 * 3] = 0.9 * C.isolation;
        v.update(&C, &evidence(m, 1000.0));
        assert_eq!(v.verdicts()[0], Verdict::Healthy);
    }

    #[test]
    fn a_fault_is_reported_and_latched() {
        let mut v = Verdicts::new(&C);
        let damper = ElementId::new(ElementKind::Primary, ElementPart::Damper, 1);
        let mut margins = [0.0; HYPOTHESES];
        margins[4] = 3.0 * C.threshold;
        let mut ev = evidence(margins, 800.0);
        ev.finding = Some(Finding {
            element: damper,
            fraction: 0.1,
        });
        // (The others: not judged beside it.)
        assert_eq!(v.update(&C, &ev), 0b1111);
        assert_eq!(
            (v.verdicts()[1], v.fraction(1)),
            (Verdict::Fault, Some(0.1))
        );
        assert_eq!(v.verdicts()[0], Verdict::NotJudged(NotJudged::OtherFault));
        // The evidence forgotten (a sensor fault): the fault stays.
        let mut ev = evidence([0.0; HYPOTHESES], 0.0);
        ev.sensor_fault = true;
        v.update(&C, &ev);
        assert_eq!(
            (v.verdicts()[1], v.fraction(1)),
            (Verdict::Fault, Some(0.1))
        );
        assert_eq!(v.verdicts()[0], Verdict::NotJudged(NotJudged::SensorFault));
    }

    #[test]
    fn the_reason_names_what_is_missing() {
        let mut v = Verdicts::new(&C);
        let mut ev = evidence([0.0; HYPOTHESES], 50.0);
        ev.too_slow = true;
        v.update(&C, &ev);
        assert_eq!(v.verdicts()[2], Verdict::NotJudged(NotJudged::Speed));
        ev.too_slow = false;
        v.update(&C, &ev);
        assert_eq!(v.verdicts()[2], Verdict::NotJudged(NotJudged::Distance));
        ev.scored_m = C.judge_m;
        ev.too_slow = true;
        v.update(&C, &ev);
        assert_eq!(v.verdicts()[2], Verdict::NotJudged(NotJudged::Excitation));
        // Not observable whatever the evidence says.
        ev.finding = Some(Finding {
            element: ELEMENTS[5],
            fraction: 0.0,
        });
        v.update(&C, &ev);
        assert_eq!(v.verdicts()[5], Verdict::NotObservable);
    }
}
