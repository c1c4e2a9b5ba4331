//! The simulated accelerometer: what the ADXL355 (or an ideal sensor) reads
//! of the plant's motion, and the faults injected into its samples.

pub mod axes;
pub mod faults;
pub mod model;
