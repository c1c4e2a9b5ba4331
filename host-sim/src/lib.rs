//! railmon-sim: the `railmon` desktop tool around railmon-core.
//!
//! [`cli`] has one module per subcommand and calls only downward: into
//! [`evaluation`] (the monitor on a simulated ride, scored against the
//! truth; separability), [`plant`] (the simulated car), [`sensor`] (the
//! accelerometer model), [`track`], [`vehicle`], [`comfort`], [`plot`],
//! [`signal`] (spectral estimation) and [`io`] (CSV input, output files);
//! [`limits`] says what physical input and how much work is accepted.

pub mod cli;
pub mod comfort;
pub mod error;
pub mod evaluation;
pub mod io;
pub mod limits;
pub mod line;
pub mod plant;
pub mod plot;
pub mod ride;
pub mod sensor;
pub mod signal;
pub mod simulation;
pub mod track;
pub mod vehicle;
