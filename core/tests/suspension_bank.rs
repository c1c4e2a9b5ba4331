//! The suspension bank on its own model. The vehicle is the observer's own
//! vertical6 equations (exact zero-order-hold steps at 1 kHz), the sensor is
//! exact, the rail under wheelsets 2–4 is given to the filters exactly, and
//! the rail is a sum of sines drawn from a stated spectrum. Then a Kalman
//! filter on the true model is the conditional-mean predictor, and the
//! multiple-model ranking (Magill, IEEE TAC 10(4), 1965) must put the true
//! hypothesis first: nothing else in the chain (plant, sensor model, delay
//! line) can be blamed.
//!
//! The rail's spectrum is the variable. Drawn from the observer's own prior
//! (`ObserverConfig::DEFAULT`'s shaping spectrum, waves to 300 rad/m) the
//! ranking is right. Drawn from the same spectrum cut at 1 m wavelength, as
//! railmon's generators made track until they ran to 5 cm, it is not: the
//! sensor above wheelset 1
//! reads the rail's velocity through primary damper 1 (feedthrough
//! `c₁ (1/m_b + a²/I_b)` = 29 s⁻¹ on the AALRT car), the prior expects
//! short-wave rail velocity the cut rail lacks, and the hypotheses with a
//! weak damper 1, which expect less of it, predict the healthy vehicle
//! better than the healthy model does. That is the ignored test below: the
//! bank needs the rail's short waves, and the monitor's level search (see
//! `suspension::LEVEL_HYPOTHESES`) does not make up for a hole in them.
// Matrix assembly reads best with the indices of the equations.
#![allow(clippy::needless_range_loop)]

use railmon_core::event::{ElementId, ElementKind, ElementPart};
use railmon_core::model::vertical6;
use railmon_core::monitor::{MonitorConfig, MonitorDesign};
use railmon_core::observer::{Filter, KNOWN, NOMINAL_LEVEL};
use railmon_core::presets::AALRT;
use railmon_core::statespace::state_space;
use railmon_core::suspension::{self, HYPOTHESES};

const FS: f64 = 1000.0;
const SPEED_M_S: f64 = 40.0 / 3.6;
const RUN_M: f64 = 1500.0;
/// Evidence is counted after this, s (the filters' start-up).
const WARMUP_S: f64 = 20.0;

/// The rail: sines `(k rad/m, amplitude m, phase)` with amplitudes
/// `√(2 S(Ω) ΔΩ)` from the one-sided shaping spectrum of the default
/// observer, log-spaced over `[0.005, omega_max]` rad/m.
fn rail_waves(omega_max: f64) -> Vec<(f64, f64, f64)> {
    let oc = railmon_core::observer::ObserverConfig::DEFAULT;
    let (r, c, s) = (oc.omega_r, oc.omega_c, oc.omega_s);
    let spectrum = |om: f64| {
        let o2 = om * om;
        oc.track_level * s * s / ((o2 + r * r) * (o2 + c * c) * (o2 + s * s))
    };
    let mut seed = 12345u64;
    let mut uniform = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let n = 400;
    let (lo, hi) = (0.005f64, omega_max);
    let ratio = (hi / lo).ln();
    (0..n)
        .map(|i| {
            let om = lo * (ratio * (i as f64 + uniform()) / n as f64).exp();
            let d_om = om * ratio / n as f64;
            let phase = 2.0 * std::f64::consts::PI * uniform();
            (om, (2.0 * spectrum(om) * d_om).sqrt(), phase)
        })
        .collect()
}

/// Each hypothesis's log-likelihood gain over the healthy one, nats per
/// metre, with the vehicle's `fault` (element, fraction) on `waves`.
fn evidence(fault: Option<(ElementId, f32)>, waves: &[(f64, f64, f64)]) -> [f64; HYPOTHESES] {
    let healthy = vertical6(&AALRT.params).unwrap();
    let m = match fault {
        Some((id, f)) => suspension::faulted(&healthy, id, f),
        None => healthy.clone(),
    };
    let ss = state_space::<6, 4, 12, 8>(&m).unwrap();
    let step = ss.discretise(1.0 / FS).unwrap();
    let design = MonitorDesign::new(&MonitorConfig::new(AALRT.params, FS)).unwrap();
    let (bank, oc) = (&design.bank, design.config.observer);
    let decimation = design.decimation as usize;
    let v = SPEED_M_S;
    let mut filters: Vec<Filter> = bank
        .iter()
        .map(|_| Filter::new(NOMINAL_LEVEL, v as f32))
        .collect();
    // Each wheel's sines as phasors, advanced by k v / fs per sample.
    let lags: Vec<f64> = (0..4).map(|w| m.wheel_x[0] - m.wheel_x[w]).collect();
    let mut phasors: Vec<Vec<(f64, f64)>> = lags
        .iter()
        .map(|lag| {
            waves
                .iter()
                .map(|&(k, _, p)| ((p - k * lag).cos(), (p - k * lag).sin()))
                .collect()
        })
        .collect();
    let turns: Vec<(f64, f64)> = waves
        .iter()
        .map(|&(k, _, _)| ((k * v / FS).cos(), (k * v / FS).sin()))
        .collect();
    let (bz, bp) = (2, 3);
    let mut x = [0.0; 12];
    let mut y_sum = [0.0f64; 2];
    let mut log_likelihood = [0.0f64; HYPOTHESES];
    let samples = (RUN_M / v * FS) as usize;
    for i in 0..samples {
        let mut u = [0.0; 8];
        for w in 0..4 {
            let (mut h, mut slope) = (0.0, 0.0);
            for ((c, s), &(k, a, _)) in phasors[w].iter().zip(waves) {
                h += a * s;
                slope += a * k * c;
            }
            u[w] = h;
            u[4 + w] = slope * v;
            for ((c, s), &(tc, ts)) in phasors[w].iter_mut().zip(&turns) {
                (*c, *s) = (*c * tc - *s * ts, *s * tc + *c * ts);
            }
        }
        let dx = ss.derivative(&x, &u);
        y_sum[0] += dx[6 + bz] + oc.mount_x_m * dx[6 + bp];
        y_sum[1] += railmon_core::GRAVITY * x[bp];
        if (i + 1) % decimation == 0 {
            let n = decimation as f64;
            let y = y_sum.map(|s| (s / n) as f32);
            y_sum = [0.0; 2];
            // The rear rails at the state's time, the block's end (half a
            // sample after sample i; the phasors are already at i + 1), and
            // their secants over the next step, as the monitor feeds them.
            let at = |w: usize, d: f64| {
                let (mut h, mut slope) = (0.0, 0.0);
                for ((c, s), &(k, a, _)) in phasors[w].iter().zip(waves) {
                    let (cd, sd) = ((k * v * d).cos(), (k * v * d).sin());
                    h += a * (s * cd + c * sd);
                    slope += a * k * (c * cd - s * sd);
                }
                (h, slope * v)
            };
            let dt = n / FS;
            let (d0, d1) = (-0.5 / FS, -0.5 / FS + dt);
            let mut known = [0.0f32; KNOWN];
            let mut known_rate = [0.0f32; KNOWN];
            for j in 0..3 {
                let ((h0, r0), (h1, r1)) = (at(j + 1, d0), at(j + 1, d1));
                known[2 * j] = h0 as f32;
                known[2 * j + 1] = r0 as f32;
                known_rate[2 * j] = ((h1 - h0) / dt) as f32;
                known_rate[2 * j + 1] = ((r1 - r0) / dt) as f32;
            }
            let counted = i as f64 / FS > WARMUP_S;
            for (h, f) in filters.iter_mut().enumerate() {
                let update = f.step(&bank[h], Some(&y), &known, &known_rate).unwrap();
                if counted {
                    log_likelihood[h] += f64::from(update.log_likelihood);
                }
            }
        }
        x = step.step(&x, &u);
    }
    let counted_m = RUN_M - WARMUP_S * v;
    log_likelihood.map(|l| (l - log_likelihood[0]) / counted_m)
}

const DAMPER_1: ElementId = ElementId::new(ElementKind::Primary, ElementPart::Damper, 1);

fn check_ranking(waves: &[(f64, f64, f64)]) {
    let healthy = evidence(None, waves);
    let broken = evidence(Some((DAMPER_1, 0.05)), waves);
    eprintln!("healthy vehicle: {healthy:.2?}\ndamper 1 at 5 %: {broken:.2?}");
    // Measured on the prior's rail: at most +0.02 nats/m for any faulted
    // hypothesis on the healthy vehicle (primary spring 2 at 50 %); +13.3
    // for damper 1 at 5 % on the faulted one (+9.9 for its 50 %
    // hypothesis). On the rail cut at 1 m: +26.6 and +27.8, the same either
    // way. (Before the observer's exact step, velocity-difference rows and
    // secant rear inputs: +0.16, +7.8; +8.8, +9.8 with the prior's roll-off
    // at 4 rad/m.)
    let worst = healthy[1..].iter().copied().fold(f64::MIN, f64::max);
    assert!(
        worst < 0.5,
        "a faulted hypothesis gains {worst} nats/m on the healthy vehicle"
    );
    let best = (1..HYPOTHESES)
        .max_by(|&a, &b| broken[a].total_cmp(&broken[b]))
        .unwrap();
    let (element, _) = suspension::hypothesis(best).unwrap();
    assert_eq!(element, DAMPER_1, "best hypothesis {best}: {broken:?}");
    assert!(broken[best] > 3.0, "only {} nats/m", broken[best]);
}

#[test]
fn bank_ranks_the_true_hypothesis_first_on_a_rail_with_the_priors_spectrum() {
    check_ranking(&rail_waves(300.0));
}

#[test]
#[ignore = "on rail without waves under 1 m the weak-damper-1 hypotheses win on the healthy vehicle (+27 nats/m): the bank needs the short waves"]
fn bank_ranks_the_true_hypothesis_first_on_a_rail_without_short_waves() {
    check_ranking(&rail_waves(2.0 * std::f64::consts::PI));
}

/// Every other broken element of bogie 1 on the prior's rail: the bank names
/// it first on its own model. Its gain is the most any detector gets from
/// this sensor at 40 km/h (the true model's innovations are the data's own):
/// measured +22.1 nats/m for spring 2, +1.30 damper 2, +1.21 spring 1,
/// +0.47 secondary damper and +0.05 secondary spring (damper 1: +13.3,
/// above), so damper 2 and the secondary elements give 25 to 650 nats over
/// 500 m, far below what parameter mismatch alone gives a healthy vehicle.
#[test]
fn bank_names_every_broken_element_first_on_its_own_model() {
    use ElementKind::{Primary, Secondary};
    use ElementPart::{Damper, Spring};
    let waves = rail_waves(300.0);
    let elements = [
        ElementId::new(Primary, Spring, 1),
        ElementId::new(Primary, Spring, 2),
        ElementId::new(Primary, Damper, 2),
        ElementId::new(Secondary, Spring, 1),
        ElementId::new(Secondary, Damper, 1),
    ];
    let gains: Vec<[f64; HYPOTHESES]> = std::thread::scope(|scope| {
        let runs: Vec<_> = elements
            .iter()
            .map(|&e| {
                let waves = &waves;
                scope.spawn(move || evidence(Some((e, 0.05)), waves))
            })
            .collect();
        runs.into_iter().map(|r| r.join().unwrap()).collect()
    });
    for (e, g) in elements.iter().zip(&gains) {
        eprintln!("{e} broken: {g:.2?}");
        let best = (1..HYPOTHESES)
            .max_by(|&a, &b| g[a].total_cmp(&g[b]))
            .unwrap();
        let (named, _) = suspension::hypothesis(best).unwrap();
        assert_eq!(named, *e, "best hypothesis {best}: {g:?}");
        assert!(g[best] > 0.0, "{e}: its own hypothesis gains {}", g[best]);
    }
}
