//! railmon-core: the railcar models, their design numerics and the onboard
//! monitor, shared by the sensor board and the desktop simulator.
//!
//! `#![no_std]`, no heap, no clocks, no I/O: time, samples and speed are passed
//! in. Design computations (assembly, modal analysis, discretisation) run in
//! `f64`; the per-sample code runs in `f32`. Units are SI throughout.
#![no_std]
#![forbid(unsafe_code)]
// Matrix algorithms read best with the indices of the textbooks they follow.
#![allow(clippy::needless_range_loop)]

#[cfg(test)]
extern crate std;

pub mod comfort;
pub mod event;
pub mod frame;
pub mod kalman;
pub mod linalg;
pub mod modal;
pub mod model;
pub mod monitor;
pub mod observer;
pub mod params;
pub mod presets;
pub mod response;
pub mod sample;
pub mod sensor_health;
pub mod spectral;
pub mod statespace;
pub mod suspension;
pub mod track;

pub use model::{Model, ModelKind};
pub use params::{Param, ParamError, VehicleParams};

/// Standard gravity, m/s^2 (ISO 80000-3 / CGPM 1901).
pub const GRAVITY: f64 = 9.80665;
