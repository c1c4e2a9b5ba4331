//! Driver for the Analog Devices ADXL355 3-axis MEMS accelerometer over SPI.
//!
//! Generic over embedded-hal 1.0's [`SpiDevice`] (SPI mode 0, at most 10 MHz;
//! the device handles chip select) and [`DelayNs`]. Register map, bit fields
//! and numbers are from the ADXL354/ADXL355 data sheet (Analog Devices,
//! Rev. D); [`regs`] lists what is used.
//!
//! # Protocol
//! Each access is one SPI transaction: a command byte `(register << 1) | R/W`
//! (R/W = 1 to read), then data. Multi-byte reads auto-increment the address,
//! except at FIFO_DATA, where every 3 bytes pop the next FIFO entry. A sample
//! is one 9-byte burst read of XDATA3..ZDATA1 (so the three axes come from the
//! same conversion); each axis is 20-bit two's complement, left-justified in 3
//! bytes ([`decode_axis`]).
//!
//! # Use
//! [`Adxl355::init`] resets the device, checks its identity, writes range,
//! data rate (with its low-pass filter; high-pass off) and starts measuring.
//! [`Adxl355::self_test`] then runs the data sheet's electrostatic self test.
//! [`Adxl355::read`] polls DATA_RDY and returns one sample in m/s² in the
//! vehicle's axes ([`Mounting`]); [`Adxl355::read_fifo`] empties the FIFO.
//!
//! # Checks on the data
//! Nothing here panics, whatever the bus returns. Detected and reported as
//! [`Adxl355Error`]:
//! - a bus error, on every transaction ([`Adxl355Error::Bus`]);
//! - wrong ID registers, a reset that never ends, a configuration register
//!   that does not read back what was written;
//! - a STATUS byte with reserved bits set, as a MISO line stuck high reads
//!   (0xFF) ([`Adxl355Error::InvalidStatus`]); a line stuck low reads "never
//!   ready" ([`Adxl355Error::NotReady`]);
//! - a data frame of all ones or all zeros ([`Adxl355Error::InvalidFrame`]):
//!   a powered sensor always sees gravity and noise, so a real frame is never
//!   exactly zero on all three axes, nor −1 LSB with the reserved bits set;
//! - a reading at full scale on any axis ([`Adxl355Error::Saturated`], which
//!   carries the sample): the true acceleration is unknown there;
//! - optionally, the same frame repeated [`Config::stuck_limit`] times
//!   ([`Adxl355Error::Stuck`]). Off by default: at low data rates and with
//!   filtering, the monitor is better placed to judge a frozen signal (e.g.
//!   zero variance over a window); the driver only offers the blunt check.
//! - FIFO entries whose axis markers are inconsistent ([`FifoRead::corrupt`]).
//!
//! Not detectable here: plausible but wrong values (a single bit flip in a
//! data byte). That is left to the monitor's signal checks.

pub mod regs;
mod types;

use core::fmt;

use embedded_hal::delay::DelayNs;
use embedded_hal::spi::{Operation, SpiDevice};

pub use types::*;

use regs as r;

/// Default [`Config::saturation_lsb`]: within 256 LSB of full scale.
pub const DEFAULT_SATURATION_LSB: i32 = RAW_MAX - 255;

/// Time given to the device after a reset before STATUS is polled, µs.
pub const RESET_WAIT_US: u32 = 1_000;
/// STATUS polls (1 ms apart) for the NVM load after a reset to end.
pub const RESET_POLLS: u16 = 50;

/// Driver settings.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Config {
    /// Measurement range.
    pub range: Range,
    /// Output data rate (and its low-pass filter).
    pub odr: OutputDataRate,
    /// Sensor axes to vehicle axes.
    pub mounting: Mounting,
    /// A reading whose magnitude on any axis is at least this, LSB, is
    /// saturated.
    pub saturation_lsb: i32,
    /// STATUS reads before [`Adxl355Error::NotReady`] (at least 1).
    pub ready_polls: u16,
    /// Wait between two STATUS reads, ns.
    pub poll_interval_ns: u32,
    /// Identical consecutive frames that make [`Adxl355Error::Stuck`];
    /// 0 turns the check off.
    pub stuck_limit: u16,
}

impl Config {
    /// `range` and `odr`, identity mounting, saturation within 256 LSB of full
    /// scale, data-ready polling every quarter period for up to four periods,
    /// no stuck check.
    pub const fn new(range: Range, odr: OutputDataRate) -> Config {
        Config {
            range,
            odr,
            mounting: Mounting::IDENTITY,
            saturation_lsb: DEFAULT_SATURATION_LSB,
            ready_polls: 16,
            poll_interval_ns: odr.period_ns() / 4,
            stuck_limit: 0,
        }
    }

    /// The same with `mounting`.
    pub const fn with_mounting(mut self, mounting: Mounting) -> Config {
        self.mounting = mounting;
        self
    }
}

/// What a frame's bytes say is wrong with it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum FrameFault {
    /// All nine bytes 0xFF.
    AllOnes,
    /// All nine bytes 0x00.
    AllZeros,
}

/// Driver errors; `E` is the SPI device's error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Adxl355Error<E> {
    /// The SPI transaction failed.
    Bus(E),
    /// The ID registers do not read 0xAD, 0x1D, 0xED.
    WrongDevice {
        /// DEVID_AD as read.
        devid_ad: u8,
        /// DEVID_MST as read.
        devid_mst: u8,
        /// PARTID as read.
        partid: u8,
    },
    /// NVM_BUSY did not clear after a reset.
    ResetTimeout,
    /// A register did not read back what was written.
    ConfigMismatch {
        /// The register.
        register: u8,
        /// The value written (under the register's mask).
        wrote: u8,
        /// The value read back (same mask).
        read: u8,
    },
    /// The self-test response on `axis` is outside the limits.
    SelfTestFailed {
        /// The axis (sensor frame).
        axis: Axis,
        /// Measured response, µg.
        delta_ug: i32,
        /// Lower limit, µg.
        min_ug: i32,
        /// Upper limit, µg.
        max_ug: i32,
    },
    /// DATA_RDY did not come up within [`Config::ready_polls`] reads.
    NotReady,
    /// At least one axis is at full scale.
    Saturated {
        /// The sample as read (sensor frame).
        sample: RawSample,
        /// The saturated axes.
        axes: AxisSet,
    },
    /// STATUS read with reserved bits set.
    InvalidStatus(u8),
    /// The data frame cannot be a reading.
    InvalidFrame(FrameFault),
    /// The same frame came [`Config::stuck_limit`] times in a row.
    Stuck {
        /// The repeated sample.
        sample: RawSample,
        /// How many times in a row.
        repeats: u16,
    },
    /// FIFO_ENTRIES read more than 96, or with its reserved bit set.
    InvalidFifoEntries(u8),
}

impl<E: fmt::Debug> fmt::Display for Adxl355Error<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Adxl355Error::Bus(e) => write!(f, "ADXL355 SPI error: {e:?}"),
            Adxl355Error::WrongDevice {
                devid_ad,
                devid_mst,
                partid,
            } => write!(
                f,
                "not an ADXL355: IDs {devid_ad:#04x} {devid_mst:#04x} {partid:#04x}, \
                 expected 0xad 0x1d 0xed"
            ),
            Adxl355Error::ResetTimeout => f.write_str("ADXL355 reset did not complete"),
            Adxl355Error::ConfigMismatch {
                register,
                wrote,
                read,
            } => write!(
                f,
                "ADXL355 register {register:#04x} reads {read:#04x} after writing {wrote:#04x}"
            ),
            Adxl355Error::SelfTestFailed {
                axis,
                delta_ug,
                min_ug,
                max_ug,
            } => write!(
                f,
                "ADXL355 self test failed on {axis}: {delta_ug} µg, limits {min_ug}..{max_ug} µg"
            ),
            Adxl355Error::NotReady => f.write_str("ADXL355 data not ready in time"),
            Adxl355Error::Saturated { sample, axes } => write!(
                f,
                "ADXL355 saturated (axes {:#05b}): {} {} {} LSB",
                axes.0, sample.x, sample.y, sample.z
            ),
            Adxl355Error::InvalidStatus(s) => {
                write!(f, "ADXL355 STATUS {s:#04x} has reserved bits set")
            }
            Adxl355Error::InvalidFrame(fault) => write!(f, "ADXL355 data frame is {fault:?}"),
            Adxl355Error::Stuck { sample, repeats } => write!(
                f,
                "ADXL355 output stuck at {} {} {} LSB for {repeats} frames",
                sample.x, sample.y, sample.z
            ),
            Adxl355Error::InvalidFifoEntries(n) => {
                write!(f, "ADXL355 FIFO_ENTRIES reads {n}, more than 96")
            }
        }
    }
}

impl<E: fmt::Debug> core::error::Error for Adxl355Error<E> {}

/// A decoded STATUS byte (reserved bits already checked clear).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Status(pub u8);

impl Status {
    /// A new X, Y, Z sample can be read.
    pub const fn data_ready(self) -> bool {
        self.0 & r::STATUS_DATA_RDY != 0
    }
    /// The FIFO watermark is reached.
    pub const fn fifo_full(self) -> bool {
        self.0 & r::STATUS_FIFO_FULL != 0
    }
    /// The FIFO overran: the oldest entries were lost.
    pub const fn fifo_overrun(self) -> bool {
        self.0 & r::STATUS_FIFO_OVR != 0
    }
    /// The NVM controller is busy.
    pub const fn nvm_busy(self) -> bool {
        self.0 & r::STATUS_NVM_BUSY != 0
    }
}

/// What [`Adxl355::init`] found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct DeviceInfo {
    /// REVID.
    pub revision: u8,
}

/// Self-test acceptance limits on the response (output with ST1 and ST2 set
/// minus output with ST1 only), µg, per sensor axis X, Y, Z.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SelfTestLimits {
    /// Lower limits, µg.
    pub min_ug: [i32; 3],
    /// Upper limits, µg.
    pub max_ug: [i32; 3],
}

/// The data sheet's self-test response (Table 1, "Self Test Response"):
/// X and Y 0.1 g min, 0.3 g typ, 0.6 g max; Z 0.5 g min, 1.5 g typ,
/// 3.0 g max. The sign of the response is not checked, only its magnitude.
pub const DATASHEET_SELF_TEST_LIMITS: SelfTestLimits = SelfTestLimits {
    min_ug: [100_000, 100_000, 500_000],
    max_ug: [600_000, 600_000, 3_000_000],
};

/// How [`Adxl355::self_test`] samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SelfTestConfig {
    /// Samples discarded after each change (filter settling).
    pub settle_samples: u16,
    /// Samples averaged for each of the two levels (at least 1).
    pub average_samples: u16,
    /// Acceptance limits.
    pub limits: SelfTestLimits,
}

impl Default for SelfTestConfig {
    /// 16 samples to settle, 16 averaged, the data sheet's limits.
    fn default() -> Self {
        SelfTestConfig {
            settle_samples: 16,
            average_samples: 16,
            limits: DATASHEET_SELF_TEST_LIMITS,
        }
    }
}

/// A passed self test.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SelfTestReport {
    /// Response per sensor axis X, Y, Z, µg (signed).
    pub delta_ug: [i32; 3],
}

/// What [`Adxl355::read_fifo`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FifoRead {
    /// Samples written to the front of the output slice.
    pub samples: usize,
    /// STATUS said the FIFO had overrun (data were lost before this read).
    pub overrun: bool,
    /// Entries read and thrown away to get back in step with X.
    pub skipped_entries: u8,
    /// How many of the samples have an axis at full scale.
    pub saturated: usize,
    /// The axis markers made no sense; reading stopped there.
    pub corrupt: bool,
    /// A bus error stopped the read after the samples it returns (a read
    /// that fails before its first sample is an error instead): the
    /// samples already taken from the FIFO are kept.
    pub interrupted: bool,
}

/// The ADXL355 on an SPI device.
pub struct Adxl355<SPI, D> {
    spi: SPI,
    delay: D,
    config: Config,
    last: Option<RawSample>,
    repeats: u16,
}

type Result<T, SPI> =
    core::result::Result<T, Adxl355Error<<SPI as embedded_hal::spi::ErrorType>::Error>>;

impl<SPI: SpiDevice, D: DelayNs> Adxl355<SPI, D> {
    /// The driver; no bus traffic until [`Self::init`].
    pub fn new(spi: SPI, delay: D, config: Config) -> Self {
        Adxl355 {
            spi,
            delay,
            config,
            last: None,
            repeats: 0,
        }
    }

    /// The settings.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The SPI device and the delay back.
    pub fn release(self) -> (SPI, D) {
        (self.spi, self.delay)
    }

    /// Resets the device, waits for its NVM load, checks DEVID_AD, DEVID_MST
    /// and PARTID, writes FILTER (data rate, high-pass off) and RANGE in
    /// standby, reading each back, then starts measuring.
    pub fn init(&mut self) -> Result<DeviceInfo, SPI> {
        self.write_register(r::RESET, r::RESET_CODE)?;
        self.delay.delay_us(RESET_WAIT_US);
        let mut done = false;
        for i in 0..RESET_POLLS {
            if !self.status()?.nvm_busy() {
                done = true;
                break;
            }
            if i + 1 < RESET_POLLS {
                self.delay.delay_ms(1);
            }
        }
        if !done {
            return Err(Adxl355Error::ResetTimeout);
        }

        let mut id = [0u8; 4];
        self.read_registers(r::DEVID_AD, &mut id)?;
        if id[..3] != [r::DEVID_AD_VALUE, r::DEVID_MST_VALUE, r::PARTID_VALUE] {
            return Err(Adxl355Error::WrongDevice {
                devid_ad: id[0],
                devid_mst: id[1],
                partid: id[2],
            });
        }

        self.standby()?;
        self.write_verified(r::FILTER, self.config.odr.bits(), 0x7F)?;
        self.write_range(self.config.range)?;
        self.measure()?;
        self.last = None;
        self.repeats = 0;
        Ok(DeviceInfo { revision: id[3] })
    }

    /// After failed reads: when the part still reads as this driver set it
    /// up (its IDs, FILTER, RANGE, and POWER_CTL measuring), nothing is
    /// written and its FIFO, with the samples converted meanwhile, is kept;
    /// otherwise (a brown-out puts it back in standby at its reset values)
    /// it is set up again by [`Self::init`], whose reset empties the FIFO.
    /// Returns whether it was reset.
    pub fn recover(&mut self) -> Result<bool, SPI> {
        let mut id = [0u8; 3];
        self.read_registers(r::DEVID_AD, &mut id)?;
        let mut filter = [0u8];
        self.read_registers(r::FILTER, &mut filter)?;
        let mut range = [0u8];
        self.read_registers(r::RANGE, &mut range)?;
        let mut power = [0u8];
        self.read_registers(r::POWER_CTL, &mut power)?;
        let intact = id == [r::DEVID_AD_VALUE, r::DEVID_MST_VALUE, r::PARTID_VALUE]
            && filter[0] & 0x7F == self.config.odr.bits() & 0x7F
            && range[0] & r::RANGE_MASK == self.config.range.bits()
            && power[0] & 0x07 == 0;
        if intact {
            return Ok(false);
        }
        self.init().map(|_| true)
    }

    /// Reads STATUS.
    pub fn status(&mut self) -> Result<Status, SPI> {
        let mut b = [0u8];
        self.read_registers(r::STATUS, &mut b)?;
        check_status(b[0])
    }

    /// Stops measuring (POWER_CTL standby; configuration is only written in
    /// standby).
    pub fn standby(&mut self) -> Result<(), SPI> {
        self.write_verified(r::POWER_CTL, r::POWER_CTL_STANDBY, 0x07)
    }

    /// Starts measuring (POWER_CTL 0: measurement, temperature on, DRDY on).
    pub fn measure(&mut self) -> Result<(), SPI> {
        self.write_verified(r::POWER_CTL, 0, 0x07)
    }

    /// One sample if DATA_RDY is set (one STATUS read), else `None`.
    pub fn try_read_raw(&mut self) -> Result<Option<RawSample>, SPI> {
        if self.status()?.data_ready() {
            self.read_frame().map(Some)
        } else {
            Ok(None)
        }
    }

    /// Polls DATA_RDY (up to [`Config::ready_polls`] reads,
    /// [`Config::poll_interval_ns`] apart), then reads the sample, in the
    /// sensor's axes.
    pub fn read_raw(&mut self) -> Result<RawSample, SPI> {
        let polls = self.config.ready_polls.max(1);
        for i in 0..polls {
            if let Some(s) = self.try_read_raw()? {
                return Ok(s);
            }
            if i + 1 < polls {
                self.delay.delay_ns(self.config.poll_interval_ns);
            }
        }
        Err(Adxl355Error::NotReady)
    }

    /// [`Self::read_raw`] in the vehicle's axes, m/s².
    pub fn read(&mut self) -> Result<Acceleration, SPI> {
        let raw = self.read_raw()?;
        Ok(self.convert(&raw))
    }

    /// A raw sample (sensor axes, configured range) in vehicle axes, m/s².
    pub fn convert(&self, raw: &RawSample) -> Acceleration {
        Acceleration::from_raw(raw, self.config.range, &self.config.mounting)
    }

    /// Reads whole X, Y, Z sets from the FIFO into `out`, oldest first, until
    /// `out` is full or fewer than three entries are left. Entries before the
    /// first X-marked one are skipped (at most two per set). Samples are not
    /// checked for repeats; saturated ones are counted, not refused.
    pub fn read_fifo(&mut self, out: &mut [RawSample]) -> Result<FifoRead, SPI> {
        let mut head = [0u8; 2];
        self.read_registers(r::STATUS, &mut head)?;
        let status = check_status(head[0])?;
        let entries = head[1];
        if entries > r::FIFO_DEPTH {
            return Err(Adxl355Error::InvalidFifoEntries(entries));
        }
        let mut result = FifoRead {
            overrun: status.fifo_overrun(),
            ..FifoRead::default()
        };
        let mut remaining = entries;
        let mut window = [0u8; 9];
        'sets: for slot in out.iter_mut() {
            if remaining < 3 {
                break;
            }
            if let Err(e) = self.read_registers(r::FIFO_DATA, &mut window) {
                if result.samples == 0 {
                    return Err(e);
                }
                result.interrupted = true;
                break;
            }
            remaining -= 3;
            let mut shifted = false;
            loop {
                let third = [window[2], window[5], window[8]];
                if third.iter().any(|b| b & r::FIFO_EMPTY_MARKER != 0) {
                    // Read past the end: nothing more to take.
                    break 'sets;
                }
                let marks = third.map(|b| b & r::FIFO_X_MARKER != 0);
                let pos: u8 = match marks {
                    [true, false, false] => break,
                    [false, true, false] => 1,
                    [false, false, true] => 2,
                    // No X among three consecutive entries, or two: not a
                    // FIFO of X, Y, Z sets.
                    _ => {
                        result.corrupt = true;
                        break 'sets;
                    }
                };
                if shifted {
                    result.corrupt = true;
                    break 'sets;
                }
                if remaining < pos {
                    break 'sets;
                }
                let keep = 3 * pos as usize;
                window.copy_within(keep..9, 0);
                if let Err(e) = self.read_registers(r::FIFO_DATA, &mut window[9 - keep..]) {
                    if result.samples == 0 {
                        return Err(e);
                    }
                    result.interrupted = true;
                    break 'sets;
                }
                remaining -= pos;
                result.skipped_entries = result.skipped_entries.saturating_add(pos);
                shifted = true;
            }
            let sample = decode_frame(&window);
            if !sample.saturated_axes(self.config.saturation_lsb).is_empty() {
                result.saturated += 1;
            }
            *slot = sample;
            result.samples += 1;
        }
        Ok(result)
    }

    /// Polls FIFO_ENTRIES as [`Self::read_fifo_waiting`] does, without
    /// reading the FIFO: whether a whole set came within the polls.
    pub fn wait_fifo(&mut self) -> Result<bool, SPI> {
        let polls = self.config.ready_polls.max(1);
        for i in 0..polls {
            let mut entries = [0u8; 1];
            self.read_registers(r::FIFO_ENTRIES, &mut entries)?;
            if entries[0] >= 3 {
                return Ok(true);
            }
            if i + 1 < polls {
                self.delay.delay_ns(self.config.poll_interval_ns);
            }
        }
        Ok(false)
    }

    /// [`Self::read_fifo`], waiting for data as [`Self::read_raw`] does:
    /// FIFO_ENTRIES is polled up to [`Config::ready_polls`] times,
    /// [`Config::poll_interval_ns`] apart, until a whole set is in
    /// ([`Adxl355Error::NotReady`] if none comes), then the FIFO is read.
    pub fn read_fifo_waiting(&mut self, out: &mut [RawSample]) -> Result<FifoRead, SPI> {
        let polls = self.config.ready_polls.max(1);
        for i in 0..polls {
            let read = self.read_fifo(out)?;
            if read.samples > 0 || read.corrupt || read.overrun {
                return Ok(read);
            }
            if i + 1 < polls {
                self.delay.delay_ns(self.config.poll_interval_ns);
            }
        }
        Err(Adxl355Error::NotReady)
    }

    /// The data sheet's self test: at ±8 g (so that the largest allowed Z
    /// response on top of 1 g of gravity cannot saturate), set ST1, let the
    /// output settle and average it; set ST2 as well (the electrostatic
    /// force), settle and average again; the difference on each axis must lie
    /// within `cfg.limits` in magnitude. ST1/ST2 are then cleared and the
    /// configured range restored (also after a failure, as far as the bus
    /// allows). Hold the sensor still while it runs: vibration adds to the
    /// measured response.
    pub fn self_test(&mut self, cfg: &SelfTestConfig) -> Result<SelfTestReport, SPI> {
        let outcome = self.self_test_levels(cfg);
        let cleanup = self.self_test_cleanup(cfg);
        let (base, forced) = outcome?;
        cleanup?;
        let lsb_per_g = Range::G8.lsb_per_g() as i64;
        let mut delta_ug = [0i32; 3];
        for axis in Axis::ALL {
            let i = axis.index();
            let d = (forced[i] - base[i]) * 1_000_000 / lsb_per_g;
            // |d| ≤ 2^20 · 10^6 / 64000 fits easily in i32.
            delta_ug[i] = d.clamp(i32::MIN as i64, i32::MAX as i64) as i32;
            let magnitude = delta_ug[i].saturating_abs();
            if magnitude < cfg.limits.min_ug[i] || magnitude > cfg.limits.max_ug[i] {
                return Err(Adxl355Error::SelfTestFailed {
                    axis,
                    delta_ug: delta_ug[i],
                    min_ug: cfg.limits.min_ug[i],
                    max_ug: cfg.limits.max_ug[i],
                });
            }
        }
        Ok(SelfTestReport { delta_ug })
    }

    fn self_test_levels(&mut self, cfg: &SelfTestConfig) -> Result<([i64; 3], [i64; 3]), SPI> {
        self.standby()?;
        self.write_range(Range::G8)?;
        self.measure()?;
        self.write_verified(r::SELF_TEST, r::SELF_TEST_ST1, 0x03)?;
        let base = self.settled_average(cfg)?;
        self.write_verified(r::SELF_TEST, r::SELF_TEST_ST1 | r::SELF_TEST_ST2, 0x03)?;
        let forced = self.settled_average(cfg)?;
        Ok((base, forced))
    }

    fn self_test_cleanup(&mut self, cfg: &SelfTestConfig) -> Result<(), SPI> {
        self.write_verified(r::SELF_TEST, 0, 0x03)?;
        self.standby()?;
        self.write_range(self.config.range)?;
        self.measure()?;
        for _ in 0..cfg.settle_samples {
            self.read_raw_unchecked_repeats()?;
        }
        self.last = None;
        self.repeats = 0;
        Ok(())
    }

    fn settled_average(&mut self, cfg: &SelfTestConfig) -> Result<[i64; 3], SPI> {
        for _ in 0..cfg.settle_samples {
            self.read_raw_unchecked_repeats()?;
        }
        let n = cfg.average_samples.max(1);
        let mut sum = [0i64; 3];
        for _ in 0..n {
            let s = self.read_raw_unchecked_repeats()?;
            for axis in Axis::ALL {
                sum[axis.index()] += s.axis(axis) as i64;
            }
        }
        Ok(sum.map(|v| v / n as i64))
    }

    /// `read_raw` without the stuck check (the self test holds the output
    /// deliberately steady).
    fn read_raw_unchecked_repeats(&mut self) -> Result<RawSample, SPI> {
        let limit = self.config.stuck_limit;
        self.config.stuck_limit = 0;
        let r = self.read_raw();
        self.config.stuck_limit = limit;
        r
    }

    fn read_frame(&mut self) -> Result<RawSample, SPI> {
        let mut b = [0u8; 9];
        self.read_registers(r::XDATA3, &mut b)?;
        if b == [0xFF; 9] {
            return Err(Adxl355Error::InvalidFrame(FrameFault::AllOnes));
        }
        if b == [0; 9] {
            return Err(Adxl355Error::InvalidFrame(FrameFault::AllZeros));
        }
        let sample = decode_frame(&b);
        if self.last == Some(sample) {
            self.repeats = self.repeats.saturating_add(1);
        } else {
            self.last = Some(sample);
            self.repeats = 1;
        }
        if self.config.stuck_limit > 0 && self.repeats >= self.config.stuck_limit {
            return Err(Adxl355Error::Stuck {
                sample,
                repeats: self.repeats,
            });
        }
        let axes = sample.saturated_axes(self.config.saturation_lsb);
        if !axes.is_empty() {
            return Err(Adxl355Error::Saturated { sample, axes });
        }
        Ok(sample)
    }

    /// Read-modify-write of RANGE's range field (keeps I2C_HS and INT_POL).
    /// Call in standby.
    fn write_range(&mut self, range: Range) -> Result<(), SPI> {
        let mut b = [0u8];
        self.read_registers(r::RANGE, &mut b)?;
        let value = (b[0] & !r::RANGE_MASK) | range.bits();
        self.write_verified(r::RANGE, value, 0xC3)
    }

    fn write_verified(&mut self, register: u8, value: u8, mask: u8) -> Result<(), SPI> {
        self.write_register(register, value)?;
        let mut b = [0u8];
        self.read_registers(register, &mut b)?;
        if b[0] & mask != value & mask {
            return Err(Adxl355Error::ConfigMismatch {
                register,
                wrote: value & mask,
                read: b[0] & mask,
            });
        }
        Ok(())
    }

    fn read_registers(&mut self, start: u8, buf: &mut [u8]) -> Result<(), SPI> {
        self.spi
            .transaction(&mut [
                Operation::Write(&[r::command(start, true)]),
                Operation::Read(buf),
            ])
            .map_err(Adxl355Error::Bus)
    }

    fn write_register(&mut self, register: u8, value: u8) -> Result<(), SPI> {
        self.spi
            .write(&[r::command(register, false), value])
            .map_err(Adxl355Error::Bus)
    }
}

fn check_status<E>(b: u8) -> core::result::Result<Status, Adxl355Error<E>> {
    if b & r::STATUS_RESERVED != 0 {
        Err(Adxl355Error::InvalidStatus(b))
    } else {
        Ok(Status(b))
    }
}
