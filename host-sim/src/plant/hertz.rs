//! The reference plant: the vertical model with nonlinear Hertz contact.
//!
//! Each wheel presses on its rail with `F = C_H δ^{3/2}` for compression
//! `δ > 0` and `F = 0` when the wheel lifts (Hertz; Esveld, *Modern Railway
//! Track*, §9; Knothe & Stichel §3). `C_H` is chosen so that the law's
//! tangent at the static wheel load `P₀` is the vehicle's linearised contact
//! stiffness `k`: from `C δ₀^{3/2} = P₀` and `1.5 C δ₀^{1/2} = k`,
//! `δ₀ = 1.5 P₀ / k` and `C_H = P₀ / δ₀^{3/2}`. So for small motions the plant
//! is exactly `vertical10`, and the two must agree (tested).
//!
//! Coordinates are measured from the static equilibrium, as in the linear
//! models; the compression of contact i is `δ₀ + w_i − z_wi`, and the
//! generalised contact force enters as `F − P₀` (the preload balances the
//! weight). Integration: classical 4th-order Runge–Kutta on the first-order
//! state with `n` substeps per output step, `n` chosen so `h ω_max ≤ 0.25`
//! where `ω_max` is the fastest linear mode: RK4's global error is O(h⁴); at
//! `h ω = 0.25` its amplification factor on an undamped oscillation is
//! `1 − (hω)⁶/144 ≈ 1 − 1.7e-6` per step and its phase error `(hω)⁵/120 ≈
//! 8e-6` rad per step for that mode, less for all slower ones (tested by
//! step halving against the exact linear run).

// Matrix code reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use super::record::{Recorder, Recording};
use super::{resting_state, run_length, wheel_inputs, RailProfile, RunSpec};
use crate::error::Failure;
use railmon_core::linalg::{Lu, Mat};
use railmon_core::vehicle::model::{ElementKind, Vertical10};

const N: usize = 10;
const W: usize = 4;
const S: usize = 20;
const U: usize = 8;

/// Loss-of-contact report for one wheelset.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct ContactLoss {
    /// Time with no contact force, s.
    pub time_lifted_s: f64,
    /// When the wheel first lifted, s.
    pub first_lift_s: Option<f64>,
    /// Smallest contact force seen, N.
    pub min_force_n: f64,
}

/// The result of a reference-plant run.
#[derive(Debug, Clone)]
pub struct HertzRun {
    pub recording: Recording,
    pub contact: [ContactLoss; W],
    pub substeps: usize,
}

/// The plant's fixed data: matrices without the contact, and the contacts.
pub struct HertzPlant {
    m_inv: Mat<N, N>,
    k: Mat<N, N>,
    c: Mat<N, N>,
    /// Wheelset coordinate of each contact.
    wheel_coord: [usize; W],
    preload_n: [f64; W],
    static_compression_m: [f64; W],
    c_hertz: [f64; W],
    contact_damping: [f64; W],
    omega_max: f64,
}

impl HertzPlant {
    pub fn new(model: &Vertical10) -> Result<Self, Failure> {
        let fail = |e: &dyn std::fmt::Display| Failure::Other(format!("reference plant: {e}"));
        let forces = model.static_element_forces().map_err(|e| fail(&e))?;
        let mut structure = model.clone();
        structure
            .elements
            .retain(|e| e.kind != ElementKind::Contact);
        let mut wheel_coord = [0; W];
        let mut preload_n = [0.0; W];
        let mut static_compression_m = [0.0; W];
        let mut c_hertz = [0.0; W];
        let mut contact_damping = [0.0; W];
        for (e, f) in model.elements.iter().zip(&forces) {
            if e.kind != ElementKind::Contact {
                continue;
            }
            let i = usize::from(e.index) - 1;
            wheel_coord[i] = e.g.iter().position(|&g| g != 0.0).unwrap_or(6 + i);
            let p0 = *f;
            if p0 <= 0.0 {
                return Err(fail(&"a wheel carries no static load"));
            }
            let d0 = 1.5 * p0 / e.stiffness;
            preload_n[i] = p0;
            static_compression_m[i] = d0;
            c_hertz[i] = p0 / d0.powf(1.5);
            contact_damping[i] = e.damping;
        }
        let freqs =
            railmon_core::dynamics::modal::natural_frequencies_hz(model).map_err(|e| fail(&e))?;
        let omega_max = 2.0 * std::f64::consts::PI * freqs.iter().copied().fold(0.0, f64::max);
        let m_inv = Lu::new(&model.mass).map_err(|e| fail(&e))?.inverse();
        Ok(Self {
            m_inv,
            k: structure.stiffness(),
            c: structure.damping(),
            wheel_coord,
            preload_n,
            static_compression_m,
            c_hertz,
            contact_damping,
            omega_max,
        })
    }

    /// Contact forces (N, ≥ 0) at state `x` with rail inputs `u`.
    pub fn contact_forces(&self, x: &[f64; S], u: &[f64; U]) -> [f64; W] {
        core::array::from_fn(|i| {
            let j = self.wheel_coord[i];
            let delta = self.static_compression_m[i] + u[i] - x[j];
            if delta <= 0.0 {
                return 0.0;
            }
            let rate = u[W + i] - x[N + j];
            (self.c_hertz[i] * delta.powf(1.5) + self.contact_damping[i] * rate).max(0.0)
        })
    }

    /// `ẋ` at state `x` with inputs `u`.
    pub fn derivative(&self, x: &[f64; S], u: &[f64; U]) -> [f64; S] {
        let f = self.contact_forces(x, u);
        let mut force = [0.0; N];
        for i in 0..N {
            force[i] = -(0..N)
                .map(|j| self.k[i][j] * x[j] + self.c[i][j] * x[N + j])
                .sum::<f64>();
        }
        for i in 0..W {
            force[self.wheel_coord[i]] += f[i] - self.preload_n[i];
        }
        let mut dx = [0.0; S];
        for i in 0..N {
            dx[i] = x[N + i];
            dx[N + i] = (0..N).map(|j| self.m_inv[i][j] * force[j]).sum();
        }
        dx
    }

    /// One classical RK4 step of `h` from `x`, with the rail inputs at the
    /// step's start, middle and end.
    pub fn rk4_step(&self, x: &[f64; S], h: f64, [u0, um, u1]: [&[f64; U]; 3]) -> [f64; S] {
        let k1 = self.derivative(x, u0);
        let k2 = self.derivative(&axpy(x, 0.5 * h, &k1), um);
        let k3 = self.derivative(&axpy(x, 0.5 * h, &k2), um);
        let k4 = self.derivative(&axpy(x, h, &k3), u1);
        core::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
    }

    /// Substeps per step of `dt` for `h ω_max ≤ h_omega`.
    pub fn substeps(&self, dt: f64, h_omega: f64) -> usize {
        ((dt * self.omega_max / h_omega).ceil() as usize).max(1)
    }
}

fn axpy(x: &[f64; S], a: f64, d: &[f64; S]) -> [f64; S] {
    core::array::from_fn(|i| x[i] + a * d[i])
}

/// The accuracy the plant runs at: substeps with `h ω_max` at most this.
pub const H_OMEGA: f64 = 0.25;

/// Runs the reference plant along `track` at the stated accuracy.
pub fn run_hertz(
    model: &Vertical10,
    track: &dyn RailProfile,
    spec: &RunSpec,
) -> Result<HertzRun, Failure> {
    let n = HertzPlant::new(model)?.substeps(spec.dt, H_OMEGA);
    run_hertz_with(model, track, spec, n)
}

/// Runs the reference plant with `n` RK4 substeps per step.
pub fn run_hertz_with(
    model: &Vertical10,
    track: &dyn RailProfile,
    spec: &RunSpec,
    n: usize,
) -> Result<HertzRun, Failure> {
    let plant = HertzPlant::new(model)?;
    let (distance, steps) = run_length(model, track, spec)?;
    let n = n.max(1);
    let h = spec.dt / n as f64;
    let mut rec = Recorder::new(model, steps, spec.record_every);
    let mut contact = [ContactLoss {
        min_force_n: f64::INFINITY,
        ..Default::default()
    }; W];
    let mut s = track.extent_m().0;
    let start = s;
    let inputs = |s: f64| wheel_inputs::<W, U>(&model.wheel_x, track, s, spec.speed.at(s));
    // At rest on the rail where it starts (the linearised contact's rest:
    // the contact force there is the static load's, to first order).
    let mut x = resting_state::<N, W, S>(model, &inputs(s));
    // Counted in substeps: the work, whatever the step.
    let progress = crate::io::progress::Progress::new("simulate (Hertz)", (steps * n) as u64);
    for k in 0..=steps {
        progress.at((k * n) as u64);
        let t = k as f64 * spec.dt;
        let u = inputs(s);
        let dx = plant.derivative(&x, &u);
        rec.push(t, s, spec.speed.at(s), &x[..N], &x[N..], &dx[N..], &u);
        for (c, &f) in contact.iter_mut().zip(&plant.contact_forces(&x, &u)) {
            c.min_force_n = c.min_force_n.min(f);
            if f == 0.0 {
                c.time_lifted_s += spec.dt;
                c.first_lift_s.get_or_insert(t);
            }
        }
        if s - start >= distance {
            break;
        }
        for _ in 0..n {
            // The rail inputs move with the vehicle through the substep.
            let s_mid = spec.speed.advance(s, 0.5 * h);
            let s_end = spec.speed.advance(s, h);
            let (u0, um, u1) = (inputs(s), inputs(s_mid), inputs(s_end));
            x = plant.rk4_step(&x, h, [&u0, &um, &u1]);
            s = s_end;
        }
    }
    Ok(HertzRun {
        recording: rec.finish(),
        contact,
        substeps: n,
    })
}
