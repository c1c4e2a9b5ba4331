//! A recorded sensor served to the firmware's own driver: the recording
//! format, the replayed ADXL355 on SPI with injected faults, the QEMU
//! binary's arguments, and a RAM-backed flash for the event log.

pub mod args;
pub mod fifo;
pub mod ram_flash;
pub mod recording;
pub mod spi;
