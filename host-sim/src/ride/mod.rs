//! Measured rides: the monitor on recorded data (`railmon analyse`). A ride
//! file ([`ride_csv`]) streams through the core monitor ([`analyse`]); its
//! findings are written as `railmon monitor` writes a simulated ride's,
//! with no truth to score against ([`files`]).

pub mod analyse;
pub mod files;
pub mod ride_csv;
