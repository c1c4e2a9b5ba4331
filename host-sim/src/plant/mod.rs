//! Time responses of a model running along a track.
//!
//! Wheelset 1 starts at the start of the profile; every other wheelset is
//! where the vehicle's geometry puts it, behind, on the level track that
//! precedes the profile. Each wheel's input is the profile's height under it
//! and that height's rate, slope × speed. The linear models run their exact
//! zero-order-hold discretisation in f64; the vertical model also runs as a
//! reference plant with nonlinear Hertz contact ([`hertz`]).

pub mod drive;
pub mod faults;
pub mod hertz;
pub mod record;
pub mod speed;

use crate::error::{Failure, InputError};
use crate::io::progress::Progress;
use crate::limits;
use railmon_core::dynamics::statespace::{state_space, Discrete, StateSpace};
use railmon_core::linalg::{generalized_symmetric_eigen, ColumnMajor};
use railmon_core::vehicle::model::{Coord, Model, RIGID_EIGENVALUE_RATIO};
use record::{Recorder, Recording};
use speed::Speed;

/// A rail profile the simulator can run on: height (m, up) and slope
/// against distance (m).
pub trait RailProfile {
    fn height_m(&self, x_m: f64) -> f64;
    fn slope(&self, x_m: f64) -> f64;
    /// Where the profile starts and ends, m.
    fn extent_m(&self) -> (f64, f64);
    /// Height and slope together (one lookup where the profile can share it).
    fn sample(&self, x_m: f64) -> (f64, f64) {
        (self.height_m(x_m), self.slope(x_m))
    }
}

/// How long to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stop {
    /// Until wheelset 1 has travelled this far, m.
    Distance(f64),
    /// For this long, s.
    Duration(f64),
    /// Until the last wheelset has left the profile.
    ProfileEnd,
}

impl Stop {
    /// From the `--distance M` and `--duration S` options (at most one is
    /// given; neither means the profile's end).
    pub fn from_options(distance: Option<f64>, duration: Option<f64>) -> Result<Self, InputError> {
        match (distance, duration) {
            (Some(d), _) => limits::DISTANCE_M
                .option("--distance", d)
                .map(Stop::Distance),
            (_, Some(t)) => limits::DURATION_S
                .option("--duration", t)
                .map(Stop::Duration),
            _ => Ok(Stop::ProfileEnd),
        }
    }
}

/// Everything a run needs besides the model and the track.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// Step, s.
    pub dt: f64,
    pub speed: Speed,
    pub stop: Stop,
    /// Keep every n-th step in the recording (statistics use every step).
    pub record_every: usize,
}

/// Longest step for a model whose fastest mode is `f_max_hz`: half its
/// period (its Nyquist limit). The exact hold is stable for any step, but
/// beyond this the fastest motion cannot be represented and aliases; at
/// 1/20 of the period it is resolved well, which is the default.
pub fn max_dt(f_max_hz: f64) -> f64 {
    0.5 / f_max_hz
}

/// The default step: 1 ms, or 1/20 of the fastest mode's period if shorter.
pub fn default_dt(f_max_hz: f64) -> f64 {
    let fine = 0.05 / f_max_hz;
    if fine >= 1e-3 {
        1e-3
    } else {
        // Round down to 1, 2 or 5 × 10^k s for readable outputs.
        let decade = 10f64.powf(fine.log10().floor());
        [5.0, 2.0, 1.0]
            .iter()
            .map(|m| m * decade)
            .find(|&d| d <= fine)
            .unwrap_or(decade)
    }
}

/// Checks `dt` against the model's fastest mode.
pub fn check_dt(dt: f64, f_max_hz: f64) -> Result<(), InputError> {
    if !dt.is_finite() || dt < limits::MIN_DT_S {
        return Err(InputError::option(
            "--dt",
            format!(
                "{} s is not a step railmon takes: at least {:e} s",
                limits::shown(dt),
                limits::MIN_DT_S
            ),
        ));
    }
    if dt > max_dt(f_max_hz) {
        return Err(InputError::option(
            "--dt",
            format!(
                "{dt} s is longer than half the period of the model's fastest mode ({f_max_hz:.1} Hz): \
                 use at most {:.3e} s (default {:.0e} s)",
                max_dt(f_max_hz),
                default_dt(f_max_hz)
            ),
        ));
    }
    Ok(())
}

/// Where on the carbody floor accelerations are reported: above bogie 1
/// (or axle 1), the centre, above bogie 2 (or axle 2); m ahead of the centre.
pub fn floor_points<const N: usize, const W: usize>(model: &Model<N, W>) -> [f64; 3] {
    let x = &model.wheel_x;
    if W == 4 {
        [0.5 * (x[0] + x[1]), 0.0, 0.5 * (x[2] + x[3])]
    } else {
        [x[0], 0.0, x[W - 1]]
    }
}

/// Names of the floor points, in [`floor_points`] order.
pub const FLOOR_NAMES: [&str; 3] = ["floor_front", "floor_centre", "floor_rear"];

/// Rail inputs `[w; ẇ]` for wheelset 1 at distance `s` moving at `v`.
pub fn wheel_inputs<const W: usize, const U: usize>(
    wheel_x: &[f64; W],
    track: &dyn RailProfile,
    s: f64,
    v: f64,
) -> [f64; U] {
    let mut u = [0.0; U];
    for i in 0..W {
        let (h, slope) = track.sample(s - (wheel_x[0] - wheel_x[i]));
        u[i] = h;
        u[W + i] = slope * v;
    }
    u
}

/// The option that sets a run's length, for messages.
pub fn length_option(stop: Stop) -> &'static str {
    match stop {
        Stop::Distance(_) => "--distance",
        Stop::Duration(_) => "--duration",
        Stop::ProfileEnd => "--track/--synthetic",
    }
}

/// Distance wheelset 1 covers before the run stops, m, and the step count;
/// refused up front when the steps or the memory the recording needs are
/// over [`limits`].
pub fn run_length<const N: usize, const W: usize>(
    model: &Model<N, W>,
    track: &dyn RailProfile,
    spec: &RunSpec,
) -> Result<(f64, usize), InputError> {
    let (start, end) = track.extent_m();
    let spread = model.wheel_x[0] - model.wheel_x[W - 1];
    let distance = match spec.stop {
        Stop::Distance(d) => d,
        Stop::Duration(_) => f64::INFINITY,
        Stop::ProfileEnd => end - start + spread,
    };
    let (duration, steps) = match (spec.stop, &spec.speed) {
        (Stop::Duration(t), _) => (t, (t / spec.dt).ceil()),
        (_, Speed::Constant(v)) => (distance / v, (distance / v / spec.dt).ceil()),
        // The plant's midpoint rule covers the distance within O(dt²) of
        // the exact time: a margin of steps, the loop stops on distance.
        (_, profile) => {
            let t = profile.time_between(start, start + distance);
            (t, (t * (1.0 + 1e-3) / spec.dt).ceil() + 2.0)
        }
    };
    let option = length_option(spec.stop);
    if !(1.0..=limits::MAX_RUN_STEPS).contains(&steps) {
        return Err(InputError::option(
            option,
            format!(
                "the run would take {steps:.3e} steps of {} s ({duration:.3e} s); allowed 1 to \
                 {:e}: shorten the run or lengthen --dt",
                spec.dt,
                limits::MAX_RUN_STEPS
            ),
        ));
    }
    let steps = steps as usize;
    limits::check_memory(
        option,
        Recorder::bytes::<N, W>(steps, spec.record_every),
        "time series",
    )?;
    Ok((distance, steps))
}

/// The state space of a model, or a numerical failure.
pub fn linear_system<const N: usize, const W: usize, const S: usize, const U: usize>(
    model: &Model<N, W>,
    dt: f64,
) -> Result<(StateSpace<S, U>, Discrete<S, U>), Failure> {
    let ss = state_space::<N, W, S, U>(model).map_err(|e| Failure::Other(e.to_string()))?;
    let d = ss
        .discretise(dt)
        .map_err(|e| Failure::Other(e.to_string()))?;
    Ok((ss, d))
}

/// The state `[q; q̇]` of `model` at rest on its rail: `K q = Kw w` for the
/// rail heights `w` under its wheels and `K q̇ = Kw ẇ` for their rates
/// (the quasi-static motion: on a grade it rises with the rail), so a run
/// starts without a shock wherever its rail starts. Solved by modal
/// superposition (Clough & Penzien, *Dynamics of Structures*, static
/// response of the modes): `q = Σ φ_i φ_iᵀ Kw w / ω_i²` over the modes the
/// springs hold, `φ` mass normalised; a rigid mode (the half-car's
/// longitudinal ones, a bogie free to pitch on a broken spring) has no rest
/// position and stays at 0. `inputs` is a run's input vector: the `W`
/// heights, then the `W` rates.
pub fn resting_state<const N: usize, const W: usize, const S: usize>(
    model: &Model<N, W>,
    inputs: &[f64],
) -> [f64; S] {
    let mut x = [0.0; S];
    let Ok(modes) = generalized_symmetric_eigen(&model.stiffness(), &model.mass) else {
        return x;
    };
    let kw = model.input_stiffness();
    let largest = modes.values.iter().copied().fold(0.0, f64::max);
    for (half, w) in [&inputs[..W], &inputs[W..2 * W]].into_iter().enumerate() {
        let force: [f64; N] = core::array::from_fn(|i| (0..W).map(|j| kw[i][j] * w[j]).sum());
        for (k, &lambda) in modes.values.iter().enumerate() {
            if lambda.is_nan() || lambda <= RIGID_EIGENVALUE_RATIO * largest {
                continue;
            }
            let phi = |i: usize| modes.vectors[i][k];
            let modal_force: f64 = (0..N).map(|i| phi(i) * force[i]).sum();
            for i in 0..N {
                x[half * N + i] += phi(i) * modal_force / lambda;
            }
        }
    }
    x
}

/// Runs a linear model along `track`.
pub fn run_linear<const N: usize, const W: usize, const S: usize, const U: usize>(
    model: &Model<N, W>,
    track: &dyn RailProfile,
    spec: &RunSpec,
) -> Result<Recording, Failure> {
    let (ss, d) = linear_system::<N, W, S, U>(model, spec.dt)?;
    let (distance, steps) = run_length(model, track, spec)?;
    let mut rec = Recorder::new(model, steps, spec.record_every);
    // The matrices of the loop, by columns (see `ColumnMajor`): the step,
    // and the acceleration rows of A and B.
    let (ad, bd) = (ColumnMajor::new(&d.ad), ColumnMajor::new(&d.bd));
    let acc_a: [[f64; S]; N] = core::array::from_fn(|i| ss.a[N + i]);
    let acc_b: [[f64; U]; N] = core::array::from_fn(|i| ss.b[N + i]);
    let (acc_a, acc_b) = (ColumnMajor::new(&acc_a), ColumnMajor::new(&acc_b));
    let mut s = track.extent_m().0;
    let start = s;
    let start_inputs = wheel_inputs::<W, U>(&model.wheel_x, track, s, spec.speed.at(s));
    let mut x = resting_state::<N, W, S>(model, &start_inputs);
    let progress = Progress::new("simulate", steps as u64);
    for k in 0..=steps {
        progress.at(k as u64);
        let t = k as f64 * spec.dt;
        let v = spec.speed.at(s);
        let u = wheel_inputs::<W, U>(&model.wheel_x, track, s, v);
        let mut acc = [0.0; N];
        acc_a.mul_add(&x, &mut acc);
        acc_b.mul_add(&u, &mut acc);
        rec.push(t, s, v, &x[..N], &x[N..], &acc, &u);
        if s - start >= distance {
            break;
        }
        let mut next = [0.0; S];
        ad.mul_add(&x, &mut next);
        bd.mul_add(&u, &mut next);
        x = next;
        s = spec.speed.advance(s, spec.dt);
    }
    Ok(rec.finish())
}

/// Index of carbody bounce and pitch in a model.
pub fn carbody_indices<const N: usize, const W: usize>(model: &Model<N, W>) -> (usize, usize) {
    (
        model.index_of(Coord::CarbodyZ).unwrap_or(0),
        model.index_of(Coord::CarbodyPitch).unwrap_or(0),
    )
}

/// How the rail runs between a profile's points.
///
/// Straight lines put a kink at every point, a step in every primary
/// damper's force: on FRA 5 at 40 km/h with 0.25 m points the healthy
/// observer's z innovation carries 0.17 m/s² r.m.s. above 20 Hz (ideal
/// sensor), 0.016 m/s² with the same waves at 0.05 m points. The spline is
/// the natural cubic one (de Boor, *A Practical Guide to Splines*, 2001,
/// ch. IV), the default: a rail has no kinks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum RailInterpolation {
    /// Straight lines: the slope steps at every point.
    Linear,
    /// The natural cubic spline through the points: slope and curvature
    /// continuous.
    #[default]
    Spline,
}

/// A track profile prepared for the time loop: height and slope in one
/// lookup, O(1) for evenly spaced profiles (every generated one, and the
/// shipped AALRT files), a binary search otherwise. Beyond its ends the rail
/// runs level at the end heights, so the vehicle meets no step the profile
/// does not contain. Between points it follows [`RailInterpolation`].
pub struct TrackRail<'a> {
    distance: &'a [f64],
    vertical: &'a [f64],
    /// The spline's second derivative at each point, 1/m (empty: straight
    /// lines).
    curvature: Vec<f64>,
    /// First distance and spacing, when evenly spaced (to 1e-9 relative).
    uniform: Option<(f64, f64)>,
}

impl<'a> TrackRail<'a> {
    pub fn new(profile: &'a crate::track::TrackProfile) -> Self {
        let d = &profile.distance_m;
        let n = d.len();
        let uniform = (n >= 2)
            .then(|| (d[0], (d[n - 1] - d[0]) / (n - 1) as f64))
            .filter(|&(x0, dx)| {
                d.iter()
                    .enumerate()
                    .all(|(i, &x)| (x - (x0 + dx * i as f64)).abs() <= 1e-9 * dx.max(x.abs()))
            });
        Self {
            distance: d,
            vertical: &profile.vertical_m,
            curvature: Vec::new(),
            uniform,
        }
    }

    /// [`TrackRail::new`] with the rail between points as `interpolation`.
    pub fn interpolated(
        profile: &'a crate::track::TrackProfile,
        interpolation: RailInterpolation,
    ) -> Self {
        let mut rail = Self::new(profile);
        if interpolation == RailInterpolation::Spline {
            rail.curvature = natural_spline_curvature(rail.distance, rail.vertical);
        }
        rail
    }

    /// Index of the segment `[d_i, d_{i+1})` holding `x`, inside the profile.
    fn segment(&self, x: f64) -> usize {
        let last = self.distance.len() - 2;
        match self.uniform {
            Some((x0, dx)) => (((x - x0) / dx) as usize).min(last),
            None => self
                .distance
                .partition_point(|&d| d <= x)
                .saturating_sub(1)
                .min(last),
        }
    }
}

impl RailProfile for TrackRail<'_> {
    fn height_m(&self, x_m: f64) -> f64 {
        self.sample(x_m).0
    }
    fn slope(&self, x_m: f64) -> f64 {
        self.sample(x_m).1
    }
    fn extent_m(&self) -> (f64, f64) {
        (self.distance[0], self.distance[self.distance.len() - 1])
    }
    fn sample(&self, x_m: f64) -> (f64, f64) {
        let (start, end) = self.extent_m();
        if x_m.is_nan() || x_m < start {
            return (self.vertical[0], 0.0);
        }
        if x_m >= end {
            return (self.vertical[self.vertical.len() - 1], 0.0);
        }
        let i = self.segment(x_m);
        let (x0, x1) = (self.distance[i], self.distance[i + 1]);
        let (y0, y1) = (self.vertical[i], self.vertical[i + 1]);
        if self.curvature.is_empty() {
            let slope = (y1 - y0) / (x1 - x0);
            return (y0 + slope * (x_m - x0), slope);
        }
        let (m0, m1) = (self.curvature[i], self.curvature[i + 1]);
        let h = x1 - x0;
        let (a, b) = (x1 - x_m, x_m - x0);
        let height = (m0 * a * a * a + m1 * b * b * b) / (6.0 * h)
            + (y0 - m0 * h * h / 6.0) * a / h
            + (y1 - m1 * h * h / 6.0) * b / h;
        let slope = (m1 * b * b - m0 * a * a) / (2.0 * h) + (y1 - y0) / h - (m1 - m0) * h / 6.0;
        (height, slope)
    }
}

/// Second derivatives `M_i` of the natural cubic spline through `(x_i, y_i)`
/// (`M` = 0 at both ends): the tridiagonal system
/// `h_{i−1} M_{i−1} + 2 (h_{i−1} + h_i) M_i + h_i M_{i+1} = 6 (Δ_i − Δ_{i−1})`
/// with `Δ_i = (y_{i+1} − y_i)/h_i`, solved by elimination (Thomas; the
/// matrix is diagonally dominant, so no pivoting is needed).
fn natural_spline_curvature(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len().min(y.len());
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    let h = |i: usize| x[i + 1] - x[i];
    let delta = |i: usize| (y[i + 1] - y[i]) / h(i);
    let mut diag = vec![0.0; n];
    let mut rhs = vec![0.0; n];
    for i in 1..n - 1 {
        diag[i] = 2.0 * (h(i - 1) + h(i));
        rhs[i] = 6.0 * (delta(i) - delta(i - 1));
        if i > 1 {
            let w = h(i - 1) / diag[i - 1];
            diag[i] -= w * h(i - 1);
            rhs[i] -= w * rhs[i - 1];
        }
    }
    for i in (1..n - 1).rev() {
        let next = if i + 1 < n - 1 { h(i) * m[i + 1] } else { 0.0 };
        m[i] = (rhs[i] - next) / diag[i];
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::TrackProfile;

    #[test]
    fn rail_matches_the_profile_inside_and_is_level_outside() {
        for d in [vec![0.0, 1.0, 2.0, 3.0, 4.0], vec![0.0, 0.5, 2.0, 2.1, 4.0]] {
            let p = TrackProfile::new(d.clone(), vec![0.0, 1e-3, -2e-3, 0.5e-3, 1e-3]);
            let rail = TrackRail::new(&p);
            assert_eq!(rail.uniform.is_some(), d[1] == 1.0);
            for k in 0..400 {
                let x = k as f64 * 0.01;
                let (h, s) = rail.sample(x);
                assert!((h - p.height_at(x)).abs() < 1e-15, "{x}");
                assert!((s - p.slope_at(x)).abs() < 1e-12, "{x}");
            }
            assert_eq!(rail.sample(-1.0), (0.0, 0.0));
            assert_eq!(rail.sample(9.0), (1e-3, 0.0));
        }
    }

    #[test]
    fn spline_rail_passes_every_point_without_a_kink() {
        let d = vec![0.0, 0.5, 2.0, 2.1, 4.0];
        let p = TrackProfile::new(d.clone(), vec![0.0, 1e-3, -2e-3, 0.5e-3, 1e-3]);
        let rail = TrackRail::interpolated(&p, RailInterpolation::Spline);
        for (&x, &y) in d.iter().zip(&p.vertical_m) {
            assert!((rail.height_m(x) - y).abs() < 1e-15, "{x}");
        }
        for &x in &d[1..d.len() - 1] {
            let (left, right) = (rail.slope(x - 1e-9), rail.slope(x + 1e-9));
            assert!(
                (left - right).abs() < 1e-9,
                "slope kink at {x}: {left} {right}"
            );
        }
        assert_eq!(rail.sample(-1.0), (0.0, 0.0));
        assert_eq!(rail.sample(9.0), (1e-3, 0.0));
    }

    #[test]
    fn spline_rail_reproduces_a_straight_rail_exactly() {
        let d: Vec<f64> = vec![0.0, 0.3, 1.0, 1.2, 2.5, 3.0];
        let p = TrackProfile::new(d.clone(), d.iter().map(|x| 2e-3 * x - 1e-3).collect());
        let rail = TrackRail::interpolated(&p, RailInterpolation::Spline);
        for k in 0..300 {
            let x = k as f64 * 0.01;
            let (h, s) = rail.sample(x);
            assert!((h - (2e-3 * x - 1e-3)).abs() < 1e-15, "{x}");
            assert!((s - 2e-3).abs() < 1e-13, "{x}");
        }
    }

    #[test]
    fn spline_rail_of_a_sampled_wave_is_within_the_cubic_error_bounds() {
        // A 4 m wave at 0.5 m points (8 per wavelength), away from the ends
        // where the natural end condition matters. A cubic spline's error is
        // at most 5/384 h⁴ max|f⁗| and its slope's 1/24 h³ max|f⁗| (Hall &
        // Meyer, J. Approx. Theory 16, 1976): 4.9e-3 and 2.6e-2 of the
        // amplitude (times k for the slope) here.
        let (lambda, h, amp) = (4.0, 0.5, 1e-3);
        let k = 2.0 * std::f64::consts::PI / lambda;
        let d: Vec<f64> = (0..=80).map(|i| i as f64 * h).collect();
        let p = TrackProfile::new(d.clone(), d.iter().map(|x| amp * (k * x).sin()).collect());
        let rail = TrackRail::interpolated(&p, RailInterpolation::Spline);
        let f4 = amp * k.powi(4);
        let (mut worst_h, mut worst_s) = (0.0f64, 0.0f64);
        for i in 0..=1000 {
            let x = 10.0 + i as f64 * 0.02;
            let (hh, s) = rail.sample(x);
            worst_h = worst_h.max((hh - amp * (k * x).sin()).abs());
            worst_s = worst_s.max((s - amp * k * (k * x).cos()).abs());
        }
        assert!(
            worst_h <= 5.0 / 384.0 * h.powi(4) * f4,
            "height error {worst_h}"
        );
        assert!(worst_s <= h.powi(3) / 24.0 * f4, "slope error {worst_s}");
        // Straight lines miss by up to h²/8 max|f''|, 30 times more.
        assert!(worst_h < 0.1 * h * h / 8.0 * amp * k * k);
    }
}
