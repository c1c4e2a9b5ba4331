//! The on-board observer: a steady-state Kalman filter on the [`vertical6`]
//! model, augmented with track-input states (a shaping filter fitted to track
//! spectra) and accelerometer biases, its gains scheduled by speed.
//!
//! # State, inputs, measurements
//!
//! ```text
//! x = [q (6); q̇ (6); w₁, ẇ₁, w₂, ẇ₂; b_z, b_x]          (18 states)
//! u = [w₃, ẇ₃, w₄, ẇ₄]                                    (known inputs)
//! y = [f_z − g, f_x]                                       (2 measurements)
//! ```
//!
//! `q` are the vertical6 coordinates (carbody z, pitch, bogie 1 z, pitch,
//! bogie 2 z, pitch), `w_i` the rail height under wheelset `i`. The board sees
//! bogie 1, so the rail under its two wheelsets is estimated as states, while
//! the rail under bogie 2 is the rail bogie 1 ran over `2a/v` earlier: the
//! monitor feeds it back from its own past estimates ([`RearInputs`]) as a
//! known input. `b_z`, `b_x` are accelerometer biases (random walks).
//!
//! The accelerometer at `x_s` ahead of and `h_s` below bogie 1's centre reads,
//! to first order in the pitch `θ` (see host-sim's `sensor_model` for the
//! projection), `f_z − g = z̈_b + x_s θ̈_b + b_z` and `f_x = h_s θ̈_b + g θ_b +
//! b_x`, where the accelerations come from the model's equations of motion
//! `q̈ = −M⁻¹(K q + C q̇) + M⁻¹(K_w w + C_w ẇ)`: the rows are exact linear
//! functions of state and input.
//!
//! # Track shaping filter
//!
//! The German/ORE vertical spectrum form (Zhai, *Vehicle–Track Coupled
//! Dynamics*, 2020, §2.4; the same spectra host-sim generates) is exactly a
//! second-order shaping filter in distance `s`:
//!
//! ```text
//! S(Ω) = A Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²))   one-sided, m²/(rad/m)
//! w'' + (Ω_r + Ω_c) w' + Ω_r Ω_c w = ξ(s),   E ξ(s)ξ(s') = π A Ω_c² δ(s − s')
//! ```
//!
//! (one-sided `S = 2 Φ₂` and `Φ₂ = q |H|²/2π` for white noise of intensity
//! `q`). At speed `v` the time form is `ẅ = −(Ω_r + Ω_c) v ẇ − Ω_r Ω_c v² w +
//! ν(t)` with `E ν ν' = q v³ δ(t − t')`. The level `A Ω_c²` is a design
//! choice ([`ObserverConfig::DEFAULT`]: FRA class 5, in the middle of the
//! classes the monitor is judged on); `Ω_r` keeps the process stationary,
//! which the filter needs (a random walk in `w` would be undetectable from
//! accelerations).
//!
//! # Discretisation
//!
//! The vehicle block is discretised exactly over a step for inputs that are
//! linear in time over the step: spring inputs `w_i + ẇ_i τ`, damper inputs
//! `ẇ_i` held (a first-order hold on `w`, a zero-order hold on `ẇ`), by the
//! exponential of the block matrix `[[A, B, 0], [0, 0, E], [0, 0, 0]]`
//! (Van Loan, IEEE TAC 23(3), 1978). The shaping block is `exp(A_t dt)` per
//! speed point. The process noise uses the white-noise-acceleration form
//! `q v³ [[dt³/3, dt²/2], [dt²/2, dt]]` on each wheel's `(w, ẇ)`, and
//! `σ_b² dt` on each bias. These are the matrices the runtime propagates, so
//! the gains are those of the filter that actually runs.
//!
//! # Scheduling
//!
//! Gains, innovation covariances and shaping transitions are designed at
//! [`SPEED_POINTS`] speeds ([`SPEED_GRID_M_S`], 10–80 km/h) and linearly
//! interpolated between them at run time; the interpolation is recomputed
//! only when the speed moves by more than [`RESCHEDULE_M_S`].

use crate::kalman::{dare, KalmanError};
use crate::linalg::{cholesky, expm, zeros, LinalgError, Lu, Mat};
use crate::model::{Coord, ModelError, Vertical6};
use crate::statespace::state_space;

/// Vertical6 coordinates.
pub const COORDS: usize = 6;
/// Vehicle states `[q; q̇]`.
pub const VEHICLE: usize = 2 * COORDS;
/// Wheelsets.
pub const WHEELS: usize = 4;
/// Model inputs `[w₁..w₄, ẇ₁..ẇ₄]`.
pub const INPUTS: usize = 2 * WHEELS;
/// Track states per estimated wheel: `w, ẇ, ẅ`.
pub const TRACK_ORDER: usize = 3;
/// Observer states.
pub const STATES: usize = VEHICLE + TRACK_ORDER + 2;
/// Measurements `[f_z − g, f_x]`.
pub const MEASUREMENTS: usize = 2;
/// Known inputs `[w₃, ẇ₃, w₄, ẇ₄]`.
pub const KNOWN: usize = 6;
/// Speeds the gains are designed at.
pub const SPEED_POINTS: usize = 8;
/// The design speeds, m/s: 10, 20, …, 80 km/h.
pub const SPEED_GRID_M_S: [f32; SPEED_POINTS] = [
    10.0 / 3.6,
    20.0 / 3.6,
    30.0 / 3.6,
    40.0 / 3.6,
    50.0 / 3.6,
    60.0 / 3.6,
    70.0 / 3.6,
    80.0 / 3.6,
];
/// Re-interpolate the schedule when the speed has moved this much, m/s.
pub const RESCHEDULE_M_S: f32 = 0.05;

/// Index of `w₁` in the state.
pub const W1: usize = VEHICLE;
/// Index of `ẇ₁`.
pub const W1_RATE: usize = VEHICLE + 1;
/// Index of `ẅ₁`.
pub const W1_ACC: usize = VEHICLE + 2;
/// Index of the z bias.
pub const BIAS_Z: usize = VEHICLE + TRACK_ORDER;
/// Index of the x bias.
pub const BIAS_X: usize = BIAS_Z + 1;

/// Floor points for the comfort estimate: above bogie 1, centre, above bogie 2.
pub const FLOOR_POINTS: usize = 3;

/// Standard gravity, m/s².
const G: f64 = crate::GRAVITY;

/// What the observer is designed for.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "bake", derive(databake::Bake), databake(path = railmon_core::observer))]
pub struct ObserverConfig {
    /// Accelerometer ahead of bogie 1's centre, m.
    pub mount_x_m: f64,
    /// Accelerometer below bogie 1's centre, m.
    pub mount_h_m: f64,
    /// Observer update rate, Hz.
    pub rate_hz: f64,
    /// Accelerometer noise density, m/s²/√Hz (ADXL355: 25 µg/√Hz).
    pub noise_density: f64,
    /// Bandwidth of the averaged measurement noise, Hz (half the observer
    /// rate for a block average).
    pub noise_bandwidth_hz: f64,
    /// Model-error floor added to the measurement noise, m/s² r.m.s.: what
    /// the bogie frame feels that vertical6 does not model (wheelset and
    /// contact modes, the bogie's longitudinal motion). Default 0.01 m/s².
    pub model_error_m_s2: f64,
    /// Bias random walk, m/s²/√s.
    pub bias_walk: f64,
    /// Shaping spectrum numerator `A Ω_c²`, m²·(rad/m)³.
    pub track_level: f64,
    /// `Ω_r`, rad/m.
    pub omega_r: f64,
    /// `Ω_c`, rad/m.
    pub omega_c: f64,
    /// Short-wave roll-off `Ω_s`, rad/m: the spectrum times
    /// `Ω_s² / (Ω² + Ω_s²)`.
    pub omega_s: f64,
}

impl ObserverConfig {
    /// ADXL355 noise, FRA class 5 track level (`k A_v Ω_c²` with `k = 0.25`,
    /// `A_v = 0.2095 cm²·rad/m`, `Ω_c = 0.8245 rad/m`), German `Ω_r`, `Ω_c`.
    ///
    /// The model-error floor, 0.01 m/s², is measured, not assumed: on a
    /// half12 plant (bogie and wheelsets free longitudinally, primary
    /// longitudinal modes at 12.7 and 17.2 Hz) the forward axis carries
    /// 0.06 m/s² r.m.s. of longitudinal acceleration that vertical6 cannot
    /// explain; with a 1 mm/s² floor its normalised innovation squared
    /// averaged 392 and the filter reset as diverged every 2 s (FRA 5,
    /// 40 km/h). At 0.01 it runs through, and on the issue's vertical10
    /// grid D1 and comfort errors fell too (worst D1 r.m.s. error 21 % →
    /// 17 %); 0.03 was worse again (25 %).
    pub const DEFAULT: Self = Self {
        mount_x_m: 0.0,
        mount_h_m: 0.0,
        rate_hz: 250.0,
        noise_density: 25e-6 * G,
        noise_bandwidth_hz: 125.0,
        model_error_m_s2: 0.01,
        bias_walk: 1e-5,
        track_level: 0.25 * 0.2095e-4 * 0.8245 * 0.8245,
        omega_r: 0.0206,
        omega_c: 0.8246,
        omega_s: 4.0,
    };
}

/// Why an observer could not be designed.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum DesignError {
    /// A configuration value is non-finite or out of range.
    Config(&'static str),
    Model(ModelError),
    Linalg(LinalgError),
    /// The Riccati equation at one design speed had no stabilising solution.
    Kalman {
        speed_point: u8,
        error: KalmanError,
    },
}

impl core::fmt::Display for DesignError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Config(what) => write!(f, "observer configuration: {what}"),
            Self::Model(e) => write!(f, "observer model: {e}"),
            Self::Linalg(e) => write!(f, "observer discretisation: {e}"),
            Self::Kalman { speed_point, error } => write!(
                f,
                "observer gain at {:.0} km/h: {error}",
                SPEED_GRID_M_S[usize::from(*speed_point)] * 3.6
            ),
        }
    }
}

impl core::error::Error for DesignError {}

impl From<ModelError> for DesignError {
    fn from(e: ModelError) -> Self {
        Self::Model(e)
    }
}

impl From<LinalgError> for DesignError {
    fn from(e: LinalgError) -> Self {
        Self::Linalg(e)
    }
}

/// The discretised vehicle part of one model (one hypothesis), `f32`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "bake", derive(databake::Bake), databake(path = railmon_core::observer))]
pub struct VehicleBlock {
    /// `x_v[k+1] = Φ x_v + Γ u + Γ_r ẇ`.
    pub phi: [[f32; VEHICLE]; VEHICLE],
    pub gamma: [[f32; INPUTS]; VEHICLE],
    /// Coefficient of the inputs' rates (`ẇ` for springs, `ẅ` for dampers)
    /// over the step.
    pub gamma_rate: [[f32; INPUTS]; VEHICLE],
    /// Measurement rows on the vehicle states and on the inputs.
    pub c_v: [[f32; VEHICLE]; MEASUREMENTS],
    pub c_u: [[f32; INPUTS]; MEASUREMENTS],
}

/// The filter constants at one design speed, `f32`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "bake", derive(databake::Bake), databake(path = railmon_core::observer))]
pub struct GainPoint {
    /// `K`, measurement-update gain.
    pub k: [[f32; MEASUREMENTS]; STATES],
    /// `L⁻¹` with `S = L Lᵀ`, lower triangular.
    pub whiten: [[f32; MEASUREMENTS]; MEASUREMENTS],
    /// `S_ii`.
    pub variance: [f32; MEASUREMENTS],
    /// `ln det S`.
    pub log_det: f32,
    /// Shaping transition `exp(A_t dt)` of one wheel's `(w, ẇ, ẅ)`.
    pub shaping: [[f32; TRACK_ORDER]; TRACK_ORDER],
}

/// One model's observer: its vehicle block and its scheduled gains.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "bake", derive(databake::Bake), databake(path = railmon_core::observer))]
pub struct FilterDesign {
    pub vehicle: VehicleBlock,
    pub gains: [GainPoint; SPEED_POINTS],
    /// Largest spectral radius of `(I − K C) A` over the design speeds.
    pub spectral_radius: f32,
}

/// Carbody floor vertical accelerations `a = F_v x_v + F_u u`, at
/// `FLOOR_POINTS` positions (above bogie 1, centre, above bogie 2).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "bake", derive(databake::Bake), databake(path = railmon_core::observer))]
pub struct FloorRows {
    pub v: [[f32; VEHICLE]; FLOOR_POINTS],
    pub u: [[f32; INPUTS]; FLOOR_POINTS],
}

fn f32m<const R: usize, const C: usize>(a: &Mat<R, C>) -> [[f32; C]; R] {
    a.map(|row| row.map(|v| v as f32))
}

fn check(ok: bool, what: &'static str) -> Result<(), DesignError> {
    if ok {
        Ok(())
    } else {
        Err(DesignError::Config(what))
    }
}

impl ObserverConfig {
    fn validate(&self) -> Result<(), DesignError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let nonneg = |v: f64| v.is_finite() && v >= 0.0;
        check(self.mount_x_m.is_finite(), "mounting x is not finite")?;
        check(self.mount_h_m.is_finite(), "mounting h is not finite")?;
        check(
            pos(self.rate_hz) && self.rate_hz <= 10_000.0,
            "rate must be in (0, 10 kHz]",
        )?;
        check(pos(self.noise_density), "noise density must be > 0")?;
        check(pos(self.noise_bandwidth_hz), "noise bandwidth must be > 0")?;
        check(nonneg(self.model_error_m_s2), "model error must be ≥ 0")?;
        check(pos(self.bias_walk), "bias walk must be > 0")?;
        check(pos(self.track_level), "track level must be > 0")?;
        check(pos(self.omega_r), "Ω_r must be > 0")?;
        check(
            pos(self.omega_c) && self.omega_c > self.omega_r,
            "Ω_c must exceed Ω_r",
        )?;
        check(
            pos(self.omega_s) && self.omega_s > self.omega_c,
            "Ω_s must exceed Ω_c",
        )
    }

    fn dt(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// Process noise intensity of the shaping filter in distance,
    /// `π A Ω_c² Ω_s²`.
    fn spatial_intensity(&self) -> f64 {
        core::f64::consts::PI * self.track_level * self.omega_s * self.omega_s
    }
}

/// The acceleration rows of `model`: `q̈ = a_v x_v + a_u u`.
struct Accelerations {
    a_v: Mat<COORDS, VEHICLE>,
    a_u: Mat<COORDS, INPUTS>,
}

fn accelerations(ss_a: &Mat<VEHICLE, VEHICLE>, ss_b: &Mat<VEHICLE, INPUTS>) -> Accelerations {
    let mut a_v = zeros::<COORDS, VEHICLE>();
    let mut a_u = zeros::<COORDS, INPUTS>();
    a_v.copy_from_slice(&ss_a[COORDS..]);
    a_u.copy_from_slice(&ss_b[COORDS..]);
    Accelerations { a_v, a_u }
}

fn coord(model: &Vertical6, c: Coord) -> Result<usize, DesignError> {
    model
        .index_of(c)
        .ok_or(DesignError::Config("model lacks a coordinate"))
}

/// Carbody floor accelerations above each bogie and at the centre.
pub fn floor_rows(model: &Vertical6) -> Result<FloorRows, DesignError> {
    let ss = state_space::<6, 4, 12, 8>(model)?;
    let acc = accelerations(&ss.a, &ss.b);
    let (cz, cp) = (
        coord(model, Coord::CarbodyZ)?,
        coord(model, Coord::CarbodyPitch)?,
    );
    let bogie_x = [
        0.5 * (model.wheel_x[0] + model.wheel_x[1]),
        0.0,
        0.5 * (model.wheel_x[2] + model.wheel_x[3]),
    ];
    let mut v = [[0.0f32; VEHICLE]; FLOOR_POINTS];
    let mut u = [[0.0f32; INPUTS]; FLOOR_POINTS];
    for (p, &x) in bogie_x.iter().enumerate() {
        for j in 0..VEHICLE {
            v[p][j] = (acc.a_v[cz][j] + x * acc.a_v[cp][j]) as f32;
        }
        for j in 0..INPUTS {
            u[p][j] = (acc.a_u[cz][j] + x * acc.a_u[cp][j]) as f32;
        }
    }
    Ok(FloorRows { v, u })
}

/// The f64 vehicle block and measurement rows, before rounding.
struct VehicleBlock64 {
    phi: Mat<VEHICLE, VEHICLE>,
    gamma: Mat<VEHICLE, INPUTS>,
    gamma_rate: Mat<VEHICLE, INPUTS>,
    c_v: Mat<MEASUREMENTS, VEHICLE>,
    c_u: Mat<MEASUREMENTS, INPUTS>,
}

/// Size of the block matrix for the first-order hold: states, inputs, rates.
const HOLD: usize = VEHICLE + 2 * INPUTS;

fn vehicle_block(model: &Vertical6, cfg: &ObserverConfig) -> Result<VehicleBlock64, DesignError> {
    let ss = state_space::<6, 4, 12, 8>(model)?;
    let dt = cfg.dt();
    // d/dt [x; u; r] = [[A, B, 0], [0, 0, I], [0, 0, 0]] [x; u; r]: every
    // input moves at its rate over the step (w at ẇ, ẇ at ẅ).
    let mut m = zeros::<HOLD, HOLD>();
    for i in 0..VEHICLE {
        for j in 0..VEHICLE {
            m[i][j] = ss.a[i][j] * dt;
        }
        for j in 0..INPUTS {
            m[i][VEHICLE + j] = ss.b[i][j] * dt;
        }
    }
    for i in 0..INPUTS {
        m[VEHICLE + i][VEHICLE + INPUTS + i] = dt;
    }
    let e = expm(&m)?;
    let mut phi = zeros::<VEHICLE, VEHICLE>();
    let mut gamma = zeros::<VEHICLE, INPUTS>();
    let mut gamma_rate = zeros::<VEHICLE, INPUTS>();
    for i in 0..VEHICLE {
        phi[i].copy_from_slice(&e[i][..VEHICLE]);
        gamma[i].copy_from_slice(&e[i][VEHICLE..VEHICLE + INPUTS]);
        gamma_rate[i].copy_from_slice(&e[i][VEHICLE + INPUTS..]);
    }
    let acc = accelerations(&ss.a, &ss.b);
    let (bz, bp) = (
        coord(model, Coord::BogieZ(1))?,
        coord(model, Coord::BogiePitch(1))?,
    );
    let (xs, hs) = (cfg.mount_x_m, cfg.mount_h_m);
    let mut c_v = zeros::<MEASUREMENTS, VEHICLE>();
    let mut c_u = zeros::<MEASUREMENTS, INPUTS>();
    for j in 0..VEHICLE {
        c_v[0][j] = acc.a_v[bz][j] + xs * acc.a_v[bp][j];
        c_v[1][j] = hs * acc.a_v[bp][j];
    }
    // Nose-up tilt makes the forward axis read +g θ (sensor_model's projection).
    c_v[1][bp] += G;
    for j in 0..INPUTS {
        c_u[0][j] = acc.a_u[bz][j] + xs * acc.a_u[bp][j];
        c_u[1][j] = hs * acc.a_u[bp][j];
    }
    Ok(VehicleBlock64 {
        phi,
        gamma,
        gamma_rate,
        c_v,
        c_u,
    })
}

/// The shaping filter's continuous matrix at speed `v`: companion form of
/// `(s + Ω_r v)(s + Ω_c v)(s + Ω_s v)`.
fn shaping_matrix(cfg: &ObserverConfig, v: f64) -> Mat<TRACK_ORDER, TRACK_ORDER> {
    let (p1, p2, p3) = (cfg.omega_r * v, cfg.omega_c * v, cfg.omega_s * v);
    [
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [
            -p1 * p2 * p3,
            -(p1 * p2 + p1 * p3 + p2 * p3),
            -(p1 + p2 + p3),
        ],
    ]
}

/// The augmented `(A, C)` at one speed from the f64 blocks.
fn augmented(
    b: &VehicleBlock64,
    shaping: &Mat<TRACK_ORDER, TRACK_ORDER>,
) -> (Mat<STATES, STATES>, Mat<MEASUREMENTS, STATES>) {
    let mut a = zeros::<STATES, STATES>();
    let mut c = zeros::<MEASUREMENTS, STATES>();
    // Track state j (w₁, ẇ₁, w₂, ẇ₂) enters through these input columns.
    for i in 0..VEHICLE {
        a[i][..VEHICLE].copy_from_slice(&b.phi[i]);
        for wheel in 0..1 {
            let o = W1 + TRACK_ORDER * wheel;
            a[i][o] = b.gamma[i][wheel];
            a[i][o + 1] = b.gamma[i][WHEELS + wheel] + b.gamma_rate[i][wheel];
            a[i][o + 2] = b.gamma_rate[i][WHEELS + wheel];
        }
    }
    for wheel in 0..1 {
        let o = W1 + TRACK_ORDER * wheel;
        for r in 0..TRACK_ORDER {
            for s in 0..TRACK_ORDER {
                a[o + r][o + s] = shaping[r][s];
            }
        }
    }
    a[BIAS_Z][BIAS_Z] = 1.0;
    a[BIAS_X][BIAS_X] = 1.0;
    for m in 0..MEASUREMENTS {
        c[m][..VEHICLE].copy_from_slice(&b.c_v[m]);
        for wheel in 0..1 {
            let o = W1 + TRACK_ORDER * wheel;
            c[m][o] = b.c_u[m][wheel];
            c[m][o + 1] = b.c_u[m][WHEELS + wheel];
        }
    }
    c[0][BIAS_Z] = 1.0;
    c[1][BIAS_X] = 1.0;
    (a, c)
}

/// Designs the scheduled observer of `model` (design-time, f64).
pub fn design(model: &Vertical6, cfg: &ObserverConfig) -> Result<FilterDesign, DesignError> {
    cfg.validate()?;
    let block = vehicle_block(model, cfg)?;
    let dt = cfg.dt();
    let sigma2 = cfg.noise_density * cfg.noise_density * cfg.noise_bandwidth_hz
        + cfg.model_error_m_s2 * cfg.model_error_m_s2;
    let r: Mat<2, 2> = [[sigma2, 0.0], [0.0, sigma2]];
    let mut gains = [GainPoint {
        k: [[0.0; MEASUREMENTS]; STATES],
        whiten: [[0.0; MEASUREMENTS]; MEASUREMENTS],
        variance: [0.0; MEASUREMENTS],
        log_det: 0.0,
        shaping: [[0.0; TRACK_ORDER]; TRACK_ORDER],
    }; SPEED_POINTS];
    let mut spectral_radius = 0.0f64;
    for (p, gain) in gains.iter_mut().enumerate() {
        let v = f64::from(SPEED_GRID_M_S[p]);
        let mut at = shaping_matrix(cfg, v);
        for row in &mut at {
            for x in row.iter_mut() {
                *x *= dt;
            }
        }
        let shaping = expm(&at)?;
        let (a, c) = augmented(&block, &shaping);
        let mut q = zeros::<STATES, STATES>();
        // White jerk of intensity q v⁵ through a triple integrator over dt.
        let qt = cfg.spatial_intensity() * libm::pow(v, 5.0);
        let (d2, d3) = (dt * dt, dt * dt * dt);
        let (d4, d5) = (d3 * dt, d3 * d2);
        let block = [
            [d5 / 20.0, d4 / 8.0, d3 / 6.0],
            [d4 / 8.0, d3 / 3.0, d2 / 2.0],
            [d3 / 6.0, d2 / 2.0, dt],
        ];
        for wheel in 0..1 {
            let o = W1 + TRACK_ORDER * wheel;
            for r in 0..TRACK_ORDER {
                for c in 0..TRACK_ORDER {
                    q[o + r][o + c] = qt * block[r][c];
                }
            }
        }
        q[BIAS_Z][BIAS_Z] = cfg.bias_walk * cfg.bias_walk * dt;
        q[BIAS_X][BIAS_X] = cfg.bias_walk * cfg.bias_walk * dt;
        let sol = dare(&a, &c, &q, &r).map_err(|error| DesignError::Kalman {
            speed_point: p as u8,
            error,
        })?;
        spectral_radius = spectral_radius.max(sol.spectral_radius);
        let l = cholesky(&sol.s)?;
        let l_inv = Lu::new(&l)?.inverse();
        let det = sol.s[0][0] * sol.s[1][1] - sol.s[0][1] * sol.s[1][0];
        *gain = GainPoint {
            k: f32m(&sol.k),
            whiten: [
                [l_inv[0][0] as f32, 0.0],
                [l_inv[1][0] as f32, l_inv[1][1] as f32],
            ],
            variance: [sol.s[0][0] as f32, sol.s[1][1] as f32],
            log_det: libm::log(det) as f32,
            shaping: f32m(&shaping),
        };
    }
    Ok(FilterDesign {
        vehicle: VehicleBlock {
            phi: f32m(&block.phi),
            gamma: f32m(&block.gamma),
            gamma_rate: f32m(&block.gamma_rate),
            c_v: f32m(&block.c_v),
            c_u: f32m(&block.c_u),
        },
        gains,
        spectral_radius: spectral_radius as f32,
    })
}

/// Where `speed` falls in the schedule: lower point and weight of the upper.
pub fn schedule_position(speed_m_s: f32) -> (usize, f32) {
    let grid = &SPEED_GRID_M_S;
    if speed_m_s.is_nan() || speed_m_s <= grid[0] {
        return (0, 0.0);
    }
    if speed_m_s >= grid[SPEED_POINTS - 1] {
        return (SPEED_POINTS - 2, 1.0);
    }
    let mut i = 0;
    while i + 2 < SPEED_POINTS && speed_m_s >= grid[i + 1] {
        i += 1;
    }
    (i, (speed_m_s - grid[i]) / (grid[i + 1] - grid[i]))
}

fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t
}

fn lerp_gain(a: &GainPoint, b: &GainPoint, t: f32) -> GainPoint {
    GainPoint {
        k: core::array::from_fn(|i| core::array::from_fn(|j| lerp(a.k[i][j], b.k[i][j], t))),
        whiten: core::array::from_fn(|i| {
            core::array::from_fn(|j| lerp(a.whiten[i][j], b.whiten[i][j], t))
        }),
        variance: core::array::from_fn(|i| lerp(a.variance[i], b.variance[i], t)),
        log_det: lerp(a.log_det, b.log_det, t),
        shaping: core::array::from_fn(|i| {
            core::array::from_fn(|j| lerp(a.shaping[i][j], b.shaping[i][j], t))
        }),
    }
}

/// What one observer update saw.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Update {
    /// `ν = y − ŷ`.
    pub nu: [f32; MEASUREMENTS],
    /// `ν_i / √S_ii`.
    pub normalised: [f32; MEASUREMENTS],
    /// `S_ii`.
    pub variance: [f32; MEASUREMENTS],
    /// `νᵀ S⁻¹ ν`.
    pub nis: f32,
    /// `−½ (NIS + ln det S)`, the Gaussian log-likelihood of `ν` (without
    /// the constant `−ln 2π`).
    pub log_likelihood: f32,
}

/// The runtime filter of one [`FilterDesign`]: `f32`, fixed cost, no
/// allocation. Cost per update: `VEHICLE·(VEHICLE + INPUTS + WHEELS)` +
/// `MEASUREMENTS·(VEHICLE + INPUTS)` + `STATES·MEASUREMENTS` + a few,
/// about 390 multiply-adds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Filter {
    /// `x̂[k|k−1]`.
    x: [f32; STATES],
    /// `x̂[k−1|k−1]`, the last corrected estimate.
    filtered: [f32; STATES],
    gain: GainPoint,
    /// `1/√S_ii` of `gain`, kept off the per-step path.
    inv_sd: [f32; MEASUREMENTS],
    scheduled_at: f32,
}

impl Filter {
    /// A filter at rest (`x̂ = 0`), scheduled for `speed_m_s`.
    pub fn new(design: &FilterDesign, speed_m_s: f32) -> Self {
        let mut f = Self {
            x: [0.0; STATES],
            filtered: [0.0; STATES],
            gain: design.gains[0],
            inv_sd: [0.0; MEASUREMENTS],
            scheduled_at: f32::NAN,
        };
        f.schedule(design, speed_m_s);
        f
    }

    /// Re-interpolates the gains if the speed moved by more than
    /// [`RESCHEDULE_M_S`] since the last time.
    pub fn schedule(&mut self, design: &FilterDesign, speed_m_s: f32) {
        let moved = libm::fabsf(speed_m_s - self.scheduled_at);
        if moved.is_nan() || moved > RESCHEDULE_M_S {
            let (i, t) = schedule_position(speed_m_s);
            self.gain = lerp_gain(&design.gains[i], &design.gains[i + 1], t);
            self.inv_sd = self.gain.variance.map(|v| 1.0 / libm::sqrtf(v));
            self.scheduled_at = speed_m_s;
        }
    }

    /// The predicted state `x̂[k|k−1]`.
    pub fn state(&self) -> &[f32; STATES] {
        &self.x
    }

    /// The corrected state of the last step, `x̂[k|k]` (or the prediction,
    /// when that step had no measurement).
    pub fn filtered(&self) -> &[f32; STATES] {
        &self.filtered
    }

    /// Starts the bias estimates at `bias` (`[z, x]`, m/s²): at rest the
    /// first measurement is all bias, which saves the slow bias states a
    /// long transient.
    pub fn start_bias(&mut self, bias: &[f32; MEASUREMENTS]) {
        self.x[BIAS_Z] = bias[0];
        self.x[BIAS_X] = bias[1];
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.x = [0.0; STATES];
        self.filtered = [0.0; STATES];
    }

    /// The full input vector `[w₁..w₄, ẇ₁..ẇ₄]` from the state and the known
    /// rear inputs `[w₃, ẇ₃, w₄, ẇ₄]`.
    pub fn inputs(x: &[f32; STATES], known: &[f32; KNOWN]) -> [f32; INPUTS] {
        [
            x[W1], known[0], known[2], known[4], x[W1_RATE], known[1], known[3], known[5],
        ]
    }

    fn predicted_measurement(&self, v: &VehicleBlock, known: &[f32; KNOWN]) -> [f32; MEASUREMENTS] {
        let u = Self::inputs(&self.x, known);
        let bias = [self.x[BIAS_Z], self.x[BIAS_X]];
        core::array::from_fn(|m| dot(&v.c_v[m], &self.x[..VEHICLE]) + dot(&v.c_u[m], &u) + bias[m])
    }

    /// Measurement update with `y` (when `Some`), then prediction to the next
    /// step. Returns the innovation statistics of the update, or `None` when
    /// there was no measurement (prediction only).
    pub fn step(
        &mut self,
        design: &FilterDesign,
        y: Option<&[f32; MEASUREMENTS]>,
        known: &[f32; KNOWN],
    ) -> Option<Update> {
        let vb = &design.vehicle;
        let update = y.map(|y| {
            let yhat = self.predicted_measurement(vb, known);
            let nu: [f32; MEASUREMENTS] = core::array::from_fn(|m| y[m] - yhat[m]);
            let g = &self.gain;
            let z0 = g.whiten[0][0] * nu[0];
            let z1 = g.whiten[1][0] * nu[0] + g.whiten[1][1] * nu[1];
            let nis = z0 * z0 + z1 * z1;
            for (xi, ki) in self.x.iter_mut().zip(&g.k) {
                *xi += ki[0] * nu[0] + ki[1] * nu[1];
            }
            Update {
                nu,
                normalised: core::array::from_fn(|m| nu[m] * self.inv_sd[m]),
                variance: g.variance,
                nis,
                log_likelihood: -0.5 * (nis + g.log_det),
            }
        });
        self.filtered = self.x;
        self.predict(vb, known);
        update
    }

    fn predict(&mut self, vb: &VehicleBlock, known: &[f32; KNOWN]) {
        let x = self.x;
        let u = Self::inputs(&x, known);
        let rates = [
            x[W1_RATE], known[1], known[3], known[5], x[W1_ACC], 0.0, 0.0, 0.0,
        ];
        for i in 0..VEHICLE {
            self.x[i] = dot(&vb.phi[i], &x[..VEHICLE])
                + dot(&vb.gamma[i], &u)
                + dot(&vb.gamma_rate[i], &rates);
        }
        let s = &self.gain.shaping;
        {
            let o = W1;
            for r in 0..TRACK_ORDER {
                self.x[o + r] = dot(&s[r], &x[o..o + TRACK_ORDER]);
            }
        }
    }

    /// Whether every state is finite.
    pub fn is_finite(&self) -> bool {
        self.x.iter().all(|v| v.is_finite())
    }
}

fn dot(a: &[f32], x: &[f32]) -> f32 {
    a.iter().zip(x).map(|(a, x)| a * x).sum()
}

/// Carbody floor accelerations from a filter state and the known inputs.
pub fn floor_accelerations(
    rows: &FloorRows,
    x: &[f32; STATES],
    known: &[f32; KNOWN],
) -> [f32; FLOOR_POINTS] {
    let u = Filter::inputs(x, known);
    core::array::from_fn(|p| dot(&rows.v[p], &x[..VEHICLE]) + dot(&rows.u[p], &u))
}

/// Wheelsets fed from the delay line: 2, 3 and 4.
pub const LAGS: usize = 3;

/// Capacity of the [`RearInputs`] delay line, points.
pub const REAR_CAPACITY: usize = 256;
/// Points of a faulted hypothesis's own line for wheelset 2 (4.6 m at
/// [`REAR_STEP_M`]: more than any light-rail bogie's wheelbase, 1.8–2.6 m).
pub const BOGIE_LINE_CAPACITY: usize = 48;
/// Spacing of the delay line, m.
pub const REAR_STEP_M: f32 = 0.1;

/// The rail bogie 2 runs over, from bogie 1's past estimates: a ring of the
/// estimated rail height and slope under wheelset 1 every [`REAR_STEP_M`],
/// read back `lag` metres later by linear interpolation. Reads before the
/// line has filled give 0 (the rail's mean).
#[derive(Clone, Debug, PartialEq)]
pub struct RearInputs<const N: usize = REAR_CAPACITY> {
    height: [f32; N],
    slope: [f32; N],
    /// Points written (total).
    written: u32,
    /// Distance of the next point to write, m.
    next_m: f64,
    /// Lags of wheelsets 3 and 4 behind wheelset 1, m.
    lags_m: [f32; LAGS],
    last: Option<(f64, f32, f32)>,
}

impl<const N: usize> RearInputs<N> {
    /// Whether the lags fit in the line.
    pub fn fits(lags_m: [f32; LAGS]) -> bool {
        lags_m
            .iter()
            .all(|&l| l.is_finite() && l > 0.0 && l < REAR_STEP_M * (N as f32 - 2.0))
    }

    pub fn new(lags_m: [f32; LAGS]) -> Self {
        Self {
            height: [0.0; N],
            slope: [0.0; N],
            written: 0,
            next_m: 0.0,
            lags_m,
            last: None,
        }
    }

    /// Forgets everything (after a reset of the estimator).
    pub fn clear(&mut self) {
        *self = Self::new(self.lags_m);
    }

    /// Records wheelset 1's estimated rail height `w` (m) and rate `ẇ` (m/s)
    /// at distance `s` (m) and speed `v` (m/s).
    pub fn push(&mut self, s: f64, w: f32, w_rate: f32, v: f32) {
        let slope = if v > 0.1 { w_rate / v } else { 0.0 };
        if self.written == 0 && self.last.is_none() {
            self.next_m = s;
        }
        if let Some((s0, w0, k0)) = self.last {
            // Write every grid point passed since the last estimate.
            let mut guard = 0;
            while self.next_m <= s && s > s0 && guard < N {
                let t = ((self.next_m - s0) / (s - s0)) as f32;
                let i = self.written as usize % N;
                self.height[i] = lerp(w0, w, t);
                self.slope[i] = lerp(k0, slope, t);
                self.written = self.written.wrapping_add(1);
                self.next_m += f64::from(REAR_STEP_M);
                guard += 1;
            }
            if guard == N {
                // A jump longer than the line: start over from here.
                self.next_m = s;
            }
        }
        self.last = Some((s, w, slope));
    }

    /// `[w₂, ẇ₂, w₃, ẇ₃, w₄, ẇ₄]` at speed `v`.
    pub fn known(&self, v: f32) -> [f32; KNOWN] {
        let mut out = [0.0; KNOWN];
        for (pair, &lag) in out.chunks_exact_mut(2).zip(self.lags_m.iter()) {
            pair.copy_from_slice(&self.at(lag, v));
        }
        out
    }

    /// `[w, ẇ]` of the first lag only (a faulted hypothesis's wheelset 2).
    pub fn first(&self, v: f32) -> [f32; 2] {
        self.at(self.lags_m[0], v)
    }

    /// `[w, ẇ]` `lag` metres back at speed `v` (0 before the line holds it).
    fn at(&self, lag: f32, v: f32) -> [f32; 2] {
        // Newest point is written − 1 at next_m − step.
        let back = lag / REAR_STEP_M;
        let newest = self.written as f32 - 1.0;
        let pos = newest - back + (self.since_newest() / REAR_STEP_M);
        if pos < 0.0 || pos > newest {
            return [0.0; 2];
        }
        let i0 = pos as u32;
        let t = pos - i0 as f32;
        let i1 = (i0 + 1).min(self.written - 1);
        let (a, b) = (i0 as usize % N, i1 as usize % N);
        [
            lerp(self.height[a], self.height[b], t),
            lerp(self.slope[a], self.slope[b], t) * v,
        ]
    }

    /// Distance run past the newest point written, m.
    fn since_newest(&self) -> f32 {
        match self.last {
            Some((s, _, _)) if self.written > 0 => {
                let newest_m = self.next_m - f64::from(REAR_STEP_M);
                (s - newest_m).clamp(0.0, f64::from(REAR_STEP_M)) as f32
            }
            _ => 0.0,
        }
    }
}
