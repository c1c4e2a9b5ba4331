//! Which of bogie 1's suspension faults the board can tell from a healthy
//! car, and how soon, before any ride (`railmon separability`).
//!
//! For each hypothesised fault ([`railmon_core::health::suspension`]) and speed, the
//! evidence per kilometre that the monitor's spectral comparison
//! ([`railmon_core::health::suspension::spectral`]) expects for it over the healthy hypothesis:
//! its log-likelihoods of the expected periodogram matrix (Whittle's
//! likelihood is linear in the periodogram once the band levels are put
//! in, so in a long average the data is its expectation) of
//!
//! - the faulted vehicle itself: the detection rate, and the distance the
//!   forgotten evidence (`e ← e^{−Δ/W} e + ℓ`, window `W`) takes to reach
//!   the threshold `T`, `−W ln(1 − T/(rW))` if `rW > T` (else never);
//! - every healthy vehicle whose parameters are off the design's by the
//!   tolerance (each corner of the box over the parameters the monitor's
//!   model depends on): the largest rate is what a healthy car that is not
//!   the design gives the same fault; `rW ≥ T` is a false alarm in waiting,
//!   and no threshold then separates the fault from tolerance;
//!
//! and, for comparison, the Kullback-Leibler rate of the faulted vehicle's
//! two channels against the healthy one's with the rail's spectrum known
//! and the models exact (`tr(A⁻¹T) − ln det(A⁻¹T) − d` per bin, Whittle
//! 1953; Brockwell & Davis 1991, §10.8): what the likelihood ratio of the
//! true models would gather. (The monitor's likelihood, its level free per
//! band and a model error on its diagonal, is not that ratio and can gather
//! more or less.)
//!
//! `--second carbody` asks what a second accelerometer on the carbody floor
//! above bogie 1 would give in place of the tilt: the same likelihood on
//! the pair (board vertical, floor vertical), the expected spectra computed
//! from the whole car's response smoothed by the window directly;
//! `--second bogie-rear` the same with the second head on bogie 1's frame
//! above wheelset 2, scored in every band (a bogie frame's first bending
//! mode lies well above the 60 Hz scored).
//!
//! `--min-wavelength M` takes the truths' rail without waves shorter than
//! `M` (as the generator's `min_wavelength` makes it, and as the track
//! spectra's band stops at about 1 m): their bins above `v / M` hold the
//! sensors' noise alone (a sharp cut per bin: the window's leakage across
//! the cut, a bin or so, is left out); the hypotheses stay the monitor's,
//! which does not know the cut.
//!
//! The rail is the monitor's prior (FRA class 5's level, see
//! [`railmon_core::estimator::observer::ObserverConfig`]); the sensor the ADXL355's
//! noise at 1 kHz.

use crate::error::Failure;
use crate::sensor::model::ADXL355_DEFAULT_ODR_HZ;
use crate::signal::window::hann_power_kernel;
use crate::vehicle::mismatch::is_physical;
use clap::ValueEnum;
use railmon_core::dynamics::response::coordinates;
use railmon_core::estimator::observer::ObserverConfig;
use railmon_core::health::suspension::spectral::{
    profile_log_likelihood, SpectralDesign, Spectrum, BAND_BINS, BINS, FIRST_BIN, SEGMENT,
};
use railmon_core::health::suspension::{self, HYPOTHESES};
use railmon_core::monitor::{MonitorConfig, MonitorDesign};
use railmon_core::vehicle::model::{self, Coord, Vertical6};
use railmon_core::vehicle::params::{Param, VehicleParams};
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;

/// The bands a carbody-floor channel is scored in (to 9.8 Hz): the model's
/// carbody is rigid, a light-rail carbody's first vertical bending mode
/// sits at about 8–12 Hz.
pub const CARBODY_BANDS: usize = 2;

/// The channel scored with the board's vertical axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Second {
    /// The bogie's tilt, `g θ` (the monitor's own design).
    Tilt,
    /// The carbody floor's vertical acceleration above bogie 1.
    Carbody,
    /// A second head on bogie 1's frame at its other end, above wheelset
    /// 2: its vertical acceleration (the two heads give the frame's bounce
    /// and pitch directly, without the tilt's leak).
    BogieRear,
}

/// One fault at one speed.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Row {
    pub speed_kmh: f64,
    /// Named as in `--fault`.
    pub element: String,
    pub fraction: f32,
    /// Expected evidence for the fault over healthy when it is there, nats/km.
    pub detection_nats_per_km: f64,
    /// The same when the tilt is not scored (its leak unmeasured, or a board
    /// off the bogie's centre height), nats/km.
    pub vertical_only_nats_per_km: f64,
    /// The true models' likelihood ratio with the rail's spectrum known, nats/km.
    pub known_rail_nats_per_km: f64,
    /// Where the forgotten evidence reaches the threshold, m (`None`: never).
    pub detected_at_m: Option<f64>,
    /// The most a healthy vehicle at a corner of the tolerance box gives
    /// the fault, nats/km (the box's inside is not searched).
    pub healthy_worst_nats_per_km: f64,
    /// The threshold separates the fault from every such corner vehicle.
    pub separable: bool,
}

/// The masses, inertias, stiffnesses and dampings the monitor's model
/// (vertical6) changes with.
fn model_params(params: &VehicleParams) -> Result<Vec<Param>, Failure> {
    let nominal = model::vertical6(params).map_err(|e| Failure::Other(e.to_string()))?;
    let mut out = Vec::new();
    for p in Param::ALL {
        if !is_physical(p) || params.get(p).is_none() {
            continue;
        }
        let m =
            model::vertical6(&params.scaled(p, 1.1)).map_err(|e| Failure::Other(e.to_string()))?;
        if m.mass != nominal.mass
            || m.stiffness() != nominal.stiffness()
            || m.damping() != nominal.damping()
        {
            out.push(p);
        }
    }
    Ok(out)
}

fn design(params: VehicleParams) -> Result<SpectralDesign, Failure> {
    let config = MonitorConfig::new(params, ADXL355_DEFAULT_ODR_HZ);
    MonitorDesign::spectral_only(&config)
        .map_err(|e| Failure::Other(format!("monitor design: {e}")))
}

/// The expected periodogram matrix from a response per unit rail level:
/// the rail's level in time times it, plus the sensors' noise.
fn expected(response: &[Spectrum; BINS], level: f32, noise: f32) -> [Spectrum; BINS] {
    response.map(|[zz, xx, re, im]| {
        [
            level * zz + noise,
            level * xx + noise,
            level * re,
            level * im,
        ]
    })
}

/// What-if: the spectral matrix of the board's vertical axis and a second
/// vertical accelerometer on the body whose bounce and pitch are
/// `second`'s first two, `second.2` ahead of its centre (`z̈ + x θ̈`: the
/// carbody floor above bogie 1's centre, or bogie 1's frame at its other
/// end) of `model`, per unit rail level: the whole car's response to one
/// rail under all four wheelsets ([`coordinates`]) times the prior's rail
/// shape (the monitor's, see
/// [`railmon_core::health::suspension::spectral`]), smoothed by `kernel`
/// around each bin.
fn two_point_response(
    model: &Vertical6,
    prior: &ObserverConfig,
    board_x_m: f64,
    second: (Coord, Coord, f64),
    speed: f64,
    bin_hz: f64,
    kernel: &[f64],
) -> Result<[Spectrum; BINS], Failure> {
    let index = |c| {
        model
            .index_of(c)
            .ok_or_else(|| Failure::Other(format!("vertical6 has no {c:?}")))
    };
    let (bz, bp) = (index(Coord::BogieZ(1))?, index(Coord::BogiePitch(1))?);
    let (cz, cp, floor_x_m) = (index(second.0)?, index(second.1)?, second.2);
    let reach = (kernel.len() / 2) as f64;
    let mut out = [[0.0f32; 4]; BINS];
    for (i, bin) in out.iter_mut().enumerate() {
        let mut sum = [0.0f64; 4];
        for (j, k) in kernel.iter().enumerate() {
            let f = ((FIRST_BIN + i) as f64 + (j as f64 - reach) / 10.0) * bin_hz;
            let omega = 2.0 * PI * f;
            let q = coordinates::<6, 4, 12>(model, omega, speed)
                .map_err(|e| Failure::Other(e.to_string()))?;
            let w2 = -omega * omega;
            let z = (q[bz] + q[bp].scale(board_x_m)).scale(w2);
            let x = (q[cz] + q[cp].scale(floor_x_m)).scale(w2);
            let o2 = (omega / speed).powi(2);
            let rail = 1.0 / ((o2 + prior.omega_r.powi(2)) * (o2 + prior.omega_c.powi(2)))
                * prior.omega_s.powi(2)
                / (o2 + prior.omega_s.powi(2));
            let zx = z * x.conj();
            for (s, v) in sum
                .iter_mut()
                .zip([z.abs().powi(2), x.abs().powi(2), zx.re, zx.im])
            {
                *s += k * v * rail;
            }
        }
        *bin = sum.map(|v| v as f32);
    }
    Ok(out)
}

/// Each hypothesis's response per unit rail level (`[speed][hypothesis]`)
/// of the vehicle `params` (the first `hypotheses` of
/// [`railmon_core::health::suspension`]'s), with the board's `second` channel, at
/// the periodogram's bins `bin_hz` apart.
fn responses(
    params: &VehicleParams,
    second: Second,
    hypotheses: usize,
    speeds_m_s: &[f64],
    (bin_hz, kernel): (f64, &[f64]),
) -> Result<Vec<Vec<[Spectrum; BINS]>>, Failure> {
    match second {
        Second::Tilt => {
            let d = design(*params)?;
            Ok(speeds_m_s
                .iter()
                .map(|&v| {
                    (0..hypotheses)
                        .map(|h| d.expected_response(h, v as f32))
                        .collect()
                })
                .collect())
        }
        Second::Carbody | Second::BogieRear => {
            let config = MonitorConfig::new(*params, ADXL355_DEFAULT_ODR_HZ);
            let half_wheelbase = params
                .require(Param::BogieHalfWheelbase)
                .map_err(|e| Failure::Other(e.to_string()))?;
            let board_x = config.mount_x_m.unwrap_or(half_wheelbase);
            let healthy = model::vertical6(params).map_err(|e| Failure::Other(e.to_string()))?;
            speeds_m_s
                .iter()
                .map(|&v| {
                    (0..hypotheses)
                        .map(|h| {
                            let m = suspension::hypothesis_model(&healthy, h);
                            let point = match second {
                                // The floor above bogie 1's centre.
                                Second::Carbody => (
                                    Coord::CarbodyZ,
                                    Coord::CarbodyPitch,
                                    0.5 * (m.wheel_x[0] + m.wheel_x[1]),
                                ),
                                // The frame's other end.
                                _ => (Coord::BogieZ(1), Coord::BogiePitch(1), -board_x),
                            };
                            two_point_response(
                                &m,
                                &config.observer,
                                board_x,
                                point,
                                v,
                                bin_hz,
                                kernel,
                            )
                        })
                        .collect()
                })
                .collect()
        }
    }
}

/// The Kullback-Leibler divergence per periodogram of `t` from `a` (both
/// expected periodogram matrices), the tilt in the first `forward` bands.
fn divergence(t: &[Spectrum; BINS], a: &[Spectrum; BINS], forward: usize) -> f64 {
    let mut total = 0.0;
    for (k, (t, a)) in t.iter().zip(a).enumerate() {
        let [tz, tx, tr, ti] = t.map(f64::from);
        let [az, ax, ar, ai] = a.map(f64::from);
        if k >= forward * BAND_BINS {
            total += tz / az - (tz / az).ln() - 1.0;
            continue;
        }
        // 2×2 Hermitian: A⁻¹ = adj(A)/det A; tr(A⁻¹T) and det T / det A.
        let det_a = az * ax - (ar * ar + ai * ai);
        let det_t = tz * tx - (tr * tr + ti * ti);
        let trace = (ax * tz + az * tx - 2.0 * (ar * tr + ai * ti)) / det_a;
        total += trace - (det_t / det_a).ln() - 2.0;
    }
    total
}

/// `response` on a rail without waves shorter than `min_wavelength_m` at
/// `speed` (m/s): nothing in the bins above `v / M`.
fn cut(
    response: &[Spectrum; BINS],
    min_wavelength_m: Option<f64>,
    speed: f64,
    bin_hz: f64,
) -> [Spectrum; BINS] {
    let Some(m) = min_wavelength_m else {
        return *response;
    };
    core::array::from_fn(|i| {
        let f = (FIRST_BIN + i) as f64 * bin_hz;
        if f > speed / m {
            [0.0; 4]
        } else {
            response[i]
        }
    })
}

/// Every row, speed by speed; the truths on a rail without waves shorter
/// than `min_wavelength_m`, if given.
pub fn rows(
    params: &VehicleParams,
    speeds_kmh: &[f64],
    tolerance_pct: f64,
    second: Second,
    min_wavelength_m: Option<f64>,
) -> Result<Vec<Row>, Failure> {
    let nominal = design(*params)?;
    let (noise, config) = (nominal.noise_psd, nominal.config);
    // The bands the second channel is scored in.
    let forward = match second {
        Second::Tilt => nominal.forward_bands,
        Second::Carbody => CARBODY_BANDS,
        Second::BogieRear => railmon_core::health::suspension::spectral::BANDS,
    };
    let speeds: Vec<f64> = speeds_kmh.iter().map(|k| k / 3.6).collect();
    let kernel = hann_power_kernel(SEGMENT, 10, 45);
    let bins = (f64::from(nominal.bin_hz), kernel.as_slice());
    let hypotheses = responses(params, second, HYPOTHESES, &speeds, bins)?;
    let varied = model_params(params)?;
    // (A box of no width has one corner.)
    let count = if tolerance_pct > 0.0 {
        1u32 << varied.len()
    } else {
        1
    };
    let corners = (0..count)
        .into_par_iter()
        .map(|corner| {
            let mut p = *params;
            for (i, &param) in varied.iter().enumerate() {
                let sign = if corner >> i & 1 == 1 { 1.0 } else { -1.0 };
                p = p.scaled(param, 1.0 + sign * tolerance_pct / 100.0);
            }
            responses(&p, second, 1, &speeds, bins)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let prior = MonitorConfig::new(*params, ADXL355_DEFAULT_ODR_HZ).observer;
    let window_km = f64::from(config.window_m) / 1000.0;
    let threshold = f64::from(config.threshold);
    let mut out = Vec::new();
    for (s, (&kmh, &v)) in speeds_kmh.iter().zip(&speeds).enumerate() {
        let level = (prior.track_level * 2.0 * PI / v) as f32;
        let per_km = 1000.0 / (SEGMENT as f64 / f64::from(nominal.rate_hz) * v);
        let models = &hypotheses[s];
        // Hypothesis h's evidence over healthy on `periodogram`, per km.
        let evidence = |periodogram: &[Spectrum; BINS], h: usize, forward: usize| {
            let l = |h: usize| profile_log_likelihood(periodogram, &models[h], noise, forward);
            f64::from(l(h) - l(0)) * per_km
        };
        let truth =
            |r: &[Spectrum; BINS]| expected(&cut(r, min_wavelength_m, v, bins.0), level, noise);
        let healthy = truth(&models[0]);
        let healthy_corners: Vec<_> = corners.iter().map(|c| truth(&c[s][0])).collect();
        for (h, model) in models.iter().enumerate().skip(1) {
            let Some((element, fraction)) = suspension::hypothesis(h) else {
                continue;
            };
            let faulted = truth(model);
            let rate = evidence(&faulted, h, forward);
            let worst = healthy_corners
                .iter()
                .map(|c| evidence(c, h, forward))
                .fold(f64::NEG_INFINITY, f64::max);
            let detected_at_m = (rate * window_km > threshold)
                .then(|| -f64::from(config.window_m) * (1.0 - threshold / (rate * window_km)).ln());
            out.push(Row {
                speed_kmh: kmh,
                element: element.name().to_string(),
                fraction,
                detection_nats_per_km: rate,
                vertical_only_nats_per_km: evidence(&faulted, h, 0),
                known_rail_nats_per_km: divergence(&faulted, &healthy, forward) * per_km,
                detected_at_m,
                healthy_worst_nats_per_km: worst,
                separable: detected_at_m.is_some() && worst * window_km < threshold,
            });
        }
    }
    Ok(out)
}

/// The rows as a table.
pub fn table(rows: &[Row], tolerance_pct: f64) -> String {
    let mut s = format!(
        "Expected evidence for each fault over healthy, nats/km (the monitor's comparison; known rail: the \
         true models' likelihood ratio with the rail's spectrum known); detected: where it passes the threshold; healthy ±{tolerance_pct} %: the most a \
         healthy vehicle within tolerance gives the same fault.\n\n\
         {:>6}  {:<20} {:>8} {:>10} {:>10} {:>10} {:>10} {:>12}  {}\n",
        "km/h", "element", "fraction", "detection", "vertical", "known rail", "detected", "healthy±", "separable"
    );
    for r in rows {
        let at = r
            .detected_at_m
            .map_or("never".to_string(), |m| format!("{m:.0} m"));
        s += &format!(
            "{:>6.0}  {:<20} {:>8.2} {:>10.1} {:>10.1} {:>10.1} {:>10} {:>12.1}  {}\n",
            r.speed_kmh,
            r.element,
            r.fraction,
            r.detection_nats_per_km,
            r.vertical_only_nats_per_km,
            r.known_rail_nats_per_km,
            at,
            r.healthy_worst_nats_per_km,
            if r.separable { "yes" } else { "no" }
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(zz: f32, xx: f32, re: f32, im: f32) -> [Spectrum; BINS] {
        [[zz, xx, re, im]; BINS]
    }

    #[test]
    fn divergence_is_zero_between_equal_spectra() {
        let a = flat(2.0, 3.0, 0.5, -0.7);
        assert!(divergence(&a, &a, 2).abs() < 1e-9);
    }

    #[test]
    fn divergence_of_independent_channels_is_each_channels_own() {
        // Scalar exponential periodograms: r − 1 − ln r per channel.
        let (t, a) = (flat(3.0, 0.5, 0.0, 0.0), flat(1.0, 1.0, 0.0, 0.0));
        let per_bin = |r: f64| r - 1.0 - r.ln();
        let forward = 2 * BAND_BINS;
        let expected = BINS as f64 * per_bin(3.0) + forward as f64 * per_bin(0.5);
        assert!((divergence(&t, &a, 2) - expected).abs() < 1e-6 * expected);
    }

    #[test]
    fn divergence_counts_a_coherence_the_other_lacks() {
        // Unit channels with a complex correlation ρ against independent
        // ones: tr T − ln det T − 2 = −ln(1 − |ρ|²).
        let (re, im) = (0.6f32, -0.3f32);
        let t = flat(1.0, 1.0, re, im);
        let a = flat(1.0, 1.0, 0.0, 0.0);
        let rho2 = f64::from(re * re + im * im);
        let expected = -(1.0 - rho2).ln() * BAND_BINS as f64;
        assert!((divergence(&t, &a, 1) - expected).abs() < 1e-6);
    }

    /// The floor above bogie 1 is the end whose secondary suspension it
    /// rides on: a broken secondary spring 1 changes its spectrum (2–10 Hz)
    /// far more than the floor's above bogie 2 (the position's sign).
    /// Measured: a mean |ln| change of 0.56 against 0.047.
    #[test]
    fn a_broken_secondary_spring_1_shows_most_above_bogie_1() {
        let params = railmon_core::vehicle::presets::AALRT.params;
        let healthy = model::vertical6(&params).unwrap();
        // Secondary spring 1 broken (suspension::ELEMENTS order).
        let broken = suspension::hypothesis_model(&healthy, 10);
        let prior = MonitorConfig::new(params, ADXL355_DEFAULT_ODR_HZ).observer;
        let kernel = hann_power_kernel(SEGMENT, 10, 45);
        let bogie_1 = 0.5 * (healthy.wheel_x[0] + healthy.wheel_x[1]);
        let change = |floor_x: f64| {
            let floor = |m: &Vertical6| {
                let point = (Coord::CarbodyZ, Coord::CarbodyPitch, floor_x);
                two_point_response(m, &prior, 0.95, point, 40.0 / 3.6, 250.0 / 256.0, &kernel)
                    .unwrap()
            };
            let (h, b) = (floor(&healthy), floor(&broken));
            // Mean |ln| ratio of the floor channel over the first eight bins.
            (0..8).map(|k| (b[k][1] / h[k][1]).ln().abs()).sum::<f32>() / 8.0
        };
        let (front, rear) = (change(bogie_1), change(-bogie_1));
        assert!(
            front > 5.0 * rear,
            "above bogie 1 {front}, above bogie 2 {rear}"
        );
    }

    #[test]
    fn the_parameters_varied_are_the_models_own() {
        let keys: Vec<_> = model_params(&railmon_core::vehicle::presets::AALRT.params)
            .unwrap()
            .iter()
            .map(|p| p.key())
            .collect();
        // vertical6: carbody and bogies (bounce, pitch) on the primary and
        // secondary vertical elements; the wheelsets are its inputs.
        assert_eq!(keys.len(), 8, "{keys:?}");
        assert!(keys
            .iter()
            .all(|k| !k.contains("wheelset") && !k.contains("longitudinal")));
    }
}
