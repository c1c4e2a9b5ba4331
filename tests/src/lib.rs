//! Shared helpers for railmon's cross-crate tests (see `tests/tests/`) and
//! for the firmware cost report (`src/bin/firmware-cost.rs`).

pub mod qemu;
