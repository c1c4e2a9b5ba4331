//! ADXL355 driver against scripted SPI transactions (embedded-hal-mock),
//! including corrupted and out-of-range data and bus errors.

use embedded_hal::spi::{self, ErrorKind, ErrorType, Operation, SpiDevice};
use embedded_hal_mock::eh1::delay::NoopDelay;
use embedded_hal_mock::eh1::spi::{Mock, Transaction as T};
use railmon_firmware::adxl355::regs::*;
use railmon_firmware::adxl355::*;

// ---------------------------------------------------------------- scripts

fn rd(reg: u8, response: &[u8]) -> Vec<T<u8>> {
    vec![
        T::transaction_start(),
        T::write((reg << 1) | 1),
        T::read_vec(response.to_vec()),
        T::transaction_end(),
    ]
}

fn wr(reg: u8, value: u8) -> Vec<T<u8>> {
    vec![
        T::transaction_start(),
        T::write_vec(vec![reg << 1, value]),
        T::transaction_end(),
    ]
}

/// A write and its read-back.
fn wrv(reg: u8, value: u8) -> Vec<T<u8>> {
    [wr(reg, value), rd(reg, &[value])].concat()
}

fn enc(v: i32) -> [u8; 3] {
    let u = (v as u32) & 0xF_FFFF;
    [(u >> 12) as u8, (u >> 4) as u8, ((u & 0xF) << 4) as u8]
}

fn frame(x: i32, y: i32, z: i32) -> [u8; 9] {
    let mut f = [0u8; 9];
    f[..3].copy_from_slice(&enc(x));
    f[3..6].copy_from_slice(&enc(y));
    f[6..].copy_from_slice(&enc(z));
    f
}

/// DATA_RDY set, then the frame.
fn sample(x: i32, y: i32, z: i32) -> Vec<T<u8>> {
    [rd(STATUS, &[STATUS_DATA_RDY]), rd(XDATA3, &frame(x, y, z))].concat()
}

/// `init` with RANGE reading back its reset value 0x81 first.
fn init_script(config: &Config) -> Vec<T<u8>> {
    [
        wr(RESET, RESET_CODE),
        rd(STATUS, &[0]),
        rd(DEVID_AD, &[0xAD, 0x1D, 0xED, 0x01]),
        wrv(POWER_CTL, 1),
        wrv(FILTER, config.odr.bits()),
        rd(RANGE, &[0x81]),
        wrv(RANGE, 0x80 | config.range.bits()),
        wrv(POWER_CTL, 0),
    ]
    .concat()
}

fn config() -> Config {
    Config::new(Range::G2, OutputDataRate::Hz500)
}

type Dev = Adxl355<Mock<u8>, NoopDelay>;

fn device(config: Config, script: &[T<u8>]) -> Dev {
    Adxl355::new(Mock::new(script), NoopDelay::new(), config)
}

fn done(dev: Dev) {
    let (mut spi, _) = dev.release();
    spi.done();
}

/// An initialised device whose next transactions are `then`.
fn ready(config: Config, then: &[T<u8>]) -> Dev {
    let script = [init_script(&config), then.to_vec()].concat();
    let mut dev = device(config, &script);
    assert_eq!(dev.init(), Ok(DeviceInfo { revision: 1 }));
    dev
}

// ---------------------------------------------------------- bus errors

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct BusFault;

impl spi::Error for BusFault {
    fn kind(&self) -> ErrorKind {
        ErrorKind::Other
    }
}

/// Passes transactions to the mock, except that number `fail_at` fails
/// (without reaching the mock).
struct Faulty {
    inner: Mock<u8>,
    count: usize,
    fail_at: usize,
}

impl ErrorType for Faulty {
    type Error = BusFault;
}

impl SpiDevice for Faulty {
    fn transaction(&mut self, ops: &mut [Operation<'_, u8>]) -> Result<(), BusFault> {
        let n = self.count;
        self.count += 1;
        if n == self.fail_at {
            return Err(BusFault);
        }
        self.inner.transaction(ops).map_err(|_| BusFault)
    }
}

/// Transactions in a script (each starts with `transaction_start`).
fn transactions(script: &[T<u8>]) -> Vec<Vec<T<u8>>> {
    let mut out: Vec<Vec<T<u8>>> = Vec::new();
    for t in script {
        if *t == T::transaction_start() {
            out.push(Vec::new());
        }
        out.last_mut()
            .expect("script starts a transaction")
            .push(t.clone());
    }
    out
}

// ---------------------------------------------------------------- tests

#[test]
fn twenty_bit_values_decode_with_sign() {
    assert_eq!(decode_axis(0x7F, 0xFF, 0xF0), RAW_MAX);
    assert_eq!(decode_axis(0x80, 0x00, 0x00), RAW_MIN);
    assert_eq!(decode_axis(0xFF, 0xFF, 0xF0), -1);
    assert_eq!(decode_axis(0x00, 0x00, 0x10), 1);
    assert_eq!(decode_axis(0x12, 0x34, 0x56), 0x12345);
    // The low nibble (reserved, or FIFO markers) does not count.
    assert_eq!(decode_axis(0x12, 0x34, 0x5F), 0x12345);
    for v in [
        0, 1, -1, 256_000, -256_000, RAW_MAX, RAW_MIN, 12_345, -98_765,
    ] {
        let b = enc(v);
        assert_eq!(decode_axis(b[0], b[1], b[2]), v);
    }
    assert_eq!(
        decode_frame(&frame(5, -6, 7)),
        RawSample { x: 5, y: -6, z: 7 }
    );
}

#[test]
fn command_byte_is_address_shifted_with_read_bit() {
    assert_eq!(command(STATUS, true), 0x09);
    assert_eq!(command(RESET, false), 0x5E);
    assert_eq!(command(XDATA3, true), 0x11);
    assert_eq!(command(FIFO_DATA, true), 0x23);
}

#[test]
fn settings_encode_as_in_the_data_sheet() {
    assert_eq!(
        (Range::G2.bits(), Range::G4.bits(), Range::G8.bits()),
        (1, 2, 3)
    );
    assert_eq!(Range::from_bits(0x81), Some(Range::G2));
    assert_eq!(Range::from_bits(0x00), None);
    assert_eq!(OutputDataRate::Hz4000.bits(), 0);
    assert_eq!(OutputDataRate::Hz3_906.bits(), 10);
    assert_eq!(OutputDataRate::from_bits(11), None);
    assert_eq!(OutputDataRate::from_bits(6), Some(OutputDataRate::Hz62_5));
    assert!((OutputDataRate::Hz3_906.hz() - 3.906).abs() < 1e-3);
    assert!((OutputDataRate::Hz125.low_pass_hz() - 31.25).abs() < 1e-4);
    assert_eq!(OutputDataRate::Hz4000.period_ns(), 250_000);
    assert_eq!(OutputDataRate::Hz62_5.period_ns(), 16_000_000);
}

#[test]
fn init_resets_checks_identity_and_configures() {
    let cfg = Config::new(Range::G4, OutputDataRate::Hz1000);
    let mut dev = device(cfg, &init_script(&cfg));
    assert_eq!(dev.init(), Ok(DeviceInfo { revision: 1 }));
    done(dev);
}

#[test]
fn init_waits_for_the_nvm_load_then_gives_up() {
    let cfg = config();
    let busy = [
        wr(RESET, RESET_CODE),
        rd(STATUS, &[STATUS_NVM_BUSY]),
        rd(STATUS, &[STATUS_NVM_BUSY]),
    ]
    .concat();
    let rest: Vec<T<u8>> = init_script(&cfg)
        .into_iter()
        .skip(wr(RESET, 0).len())
        .collect();
    let mut dev = device(cfg, &[busy.clone(), rest].concat());
    assert!(dev.init().is_ok());
    done(dev);

    let mut script = wr(RESET, RESET_CODE);
    for _ in 0..RESET_POLLS {
        script.extend(rd(STATUS, &[STATUS_NVM_BUSY]));
    }
    let mut dev = device(cfg, &script);
    assert_eq!(dev.init(), Err(Adxl355Error::ResetTimeout));
    done(dev);
}

#[test]
fn wrong_or_absent_devices_are_named() {
    let cfg = config();
    for id in [
        [0x00; 4],
        [0xAD, 0x1D, 0xE9, 0x01],
        [0xE5, 0x00, 0x00, 0x00],
    ] {
        let script = [wr(RESET, RESET_CODE), rd(STATUS, &[0]), rd(DEVID_AD, &id)].concat();
        let mut dev = device(cfg, &script);
        assert_eq!(
            dev.init(),
            Err(Adxl355Error::WrongDevice {
                devid_ad: id[0],
                devid_mst: id[1],
                partid: id[2]
            })
        );
        done(dev);
    }
    // MISO stuck high: STATUS reads 0xFF, whose reserved bits give it away.
    let script = [wr(RESET, RESET_CODE), rd(STATUS, &[0xFF])].concat();
    let mut dev = device(cfg, &script);
    assert_eq!(dev.init(), Err(Adxl355Error::InvalidStatus(0xFF)));
    done(dev);
}

#[test]
fn a_register_that_does_not_take_the_write_is_reported() {
    let cfg = config();
    let script = [
        wr(RESET, RESET_CODE),
        rd(STATUS, &[0]),
        rd(DEVID_AD, &[0xAD, 0x1D, 0xED, 0x01]),
        wrv(POWER_CTL, 1),
        wr(FILTER, cfg.odr.bits()),
        rd(FILTER, &[0x00]),
    ]
    .concat();
    let mut dev = device(cfg, &script);
    assert_eq!(
        dev.init(),
        Err(Adxl355Error::ConfigMismatch {
            register: FILTER,
            wrote: cfg.odr.bits(),
            read: 0
        })
    );
    done(dev);
}

#[test]
fn range_write_keeps_the_other_range_register_bits() {
    let cfg = Config::new(Range::G8, OutputDataRate::Hz250);
    let script = [
        wr(RESET, RESET_CODE),
        rd(STATUS, &[0]),
        rd(DEVID_AD, &[0xAD, 0x1D, 0xED, 0x02]),
        wrv(POWER_CTL, 1),
        wrv(FILTER, 4),
        // I2C_HS clear, INT_POL set, range ±2 g.
        rd(RANGE, &[0x41]),
        wrv(RANGE, 0x43),
        wrv(POWER_CTL, 0),
    ]
    .concat();
    let mut dev = device(cfg, &script);
    assert_eq!(dev.init(), Ok(DeviceInfo { revision: 2 }));
    done(dev);
}

#[test]
fn a_polled_read_converts_to_vehicle_axes_in_m_per_s2() {
    // Sensor upside down: its Y forward, X to the left, Z down (vehicle x
    // forward, y left, z up).
    let mounting = Mounting::new(SignedAxis::PlusY, SignedAxis::PlusX, SignedAxis::MinusZ).unwrap();
    assert_eq!(mounting.handedness(), 1);
    let cfg = config().with_mounting(mounting);
    let then = [
        rd(STATUS, &[0]),
        rd(STATUS, &[STATUS_FIFO_FULL]),
        // 0.5 g on X, −0.25 g on Y, −1 g on Z (sensor frame, ±2 g).
        sample(128_000, -64_000, -256_000),
    ]
    .concat();
    let mut dev = ready(cfg, &then);
    let a = dev.read().unwrap();
    let g = STANDARD_GRAVITY;
    assert!((a.x - (-0.25 * g)).abs() < 1e-5, "{a:?}");
    assert!((a.y - 0.5 * g).abs() < 1e-5, "{a:?}");
    assert!((a.z - g).abs() < 1e-5, "{a:?}");
    done(dev);
}

#[test]
fn scale_follows_the_range() {
    let raw = RawSample {
        x: 64_000,
        y: -128_000,
        z: 256_000,
    };
    let g = STANDARD_GRAVITY;
    let a = Acceleration::from_raw(&raw, Range::G2, &Mounting::IDENTITY);
    assert!(
        (a.x - 0.25 * g).abs() < 1e-5 && (a.y + 0.5 * g).abs() < 1e-5 && (a.z - g).abs() < 1e-5
    );
    let a = Acceleration::from_raw(&raw, Range::G4, &Mounting::IDENTITY);
    assert!((a.z - 2.0 * g).abs() < 1e-5);
    let a = Acceleration::from_raw(&raw, Range::G8, &Mounting::IDENTITY);
    assert!((a.z - 4.0 * g).abs() < 1e-4);
    // 3.9 µg/LSB at ±2 g (1/256000 g).
    let one = Acceleration::from_raw(
        &RawSample { x: 1, y: 0, z: 0 },
        Range::G2,
        &Mounting::IDENTITY,
    );
    assert!((one.x / g - 3.906e-6).abs() < 1e-9);
}

#[test]
fn no_data_ready_within_the_polls_is_not_ready() {
    let mut cfg = config();
    cfg.ready_polls = 3;
    let then = [
        rd(STATUS, &[0]),
        rd(STATUS, &[0]),
        rd(STATUS, &[STATUS_FIFO_OVR]),
    ]
    .concat();
    let mut dev = ready(cfg, &then);
    assert_eq!(dev.read(), Err(Adxl355Error::NotReady));
    done(dev);
}

#[test]
fn full_scale_readings_are_saturation() {
    let then = [
        sample(RAW_MAX, 0, 256_000),
        sample(10, 20, RAW_MIN),
        sample(DEFAULT_SATURATION_LSB, -DEFAULT_SATURATION_LSB, 5),
        sample(DEFAULT_SATURATION_LSB - 1, -(DEFAULT_SATURATION_LSB - 1), 5),
    ]
    .concat();
    let mut dev = ready(config(), &then);
    assert_eq!(
        dev.read_raw(),
        Err(Adxl355Error::Saturated {
            sample: RawSample {
                x: RAW_MAX,
                y: 0,
                z: 256_000
            },
            axes: AxisSet(0b001)
        })
    );
    match dev.read() {
        Err(Adxl355Error::Saturated { axes, .. }) => {
            assert!(axes.contains(Axis::Z) && !axes.contains(Axis::X))
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        dev.read_raw(),
        Err(Adxl355Error::Saturated {
            axes: AxisSet(0b011),
            ..
        })
    ));
    assert!(dev.read_raw().is_ok());
    done(dev);
}

#[test]
fn all_ones_and_all_zeros_frames_are_refused() {
    let then = [
        rd(STATUS, &[STATUS_DATA_RDY]),
        rd(XDATA3, &[0xFF; 9]),
        rd(STATUS, &[STATUS_DATA_RDY]),
        rd(XDATA3, &[0x00; 9]),
        rd(STATUS, &[0xFF]),
        rd(STATUS, &[0x21]),
        // A frame that is −1 LSB everywhere but with clean reserved bits is
        // (in principle) a reading.
        sample(-1, -1, -1),
    ]
    .concat();
    let mut dev = ready(config(), &then);
    assert_eq!(
        dev.read_raw(),
        Err(Adxl355Error::InvalidFrame(FrameFault::AllOnes))
    );
    assert_eq!(
        dev.read_raw(),
        Err(Adxl355Error::InvalidFrame(FrameFault::AllZeros))
    );
    assert_eq!(dev.read_raw(), Err(Adxl355Error::InvalidStatus(0xFF)));
    assert_eq!(dev.read_raw(), Err(Adxl355Error::InvalidStatus(0x21)));
    assert_eq!(
        dev.read_raw(),
        Ok(RawSample {
            x: -1,
            y: -1,
            z: -1
        })
    );
    done(dev);
}

#[test]
fn a_repeated_frame_is_stuck_when_the_check_is_on() {
    let mut cfg = config();
    cfg.stuck_limit = 3;
    let then = [
        sample(1, 2, 3),
        sample(1, 2, 3),
        sample(1, 2, 3),
        sample(1, 2, 4),
        sample(1, 2, 4),
    ]
    .concat();
    let mut dev = ready(cfg, &then);
    assert!(dev.read_raw().is_ok());
    assert!(dev.read_raw().is_ok());
    assert_eq!(
        dev.read_raw(),
        Err(Adxl355Error::Stuck {
            sample: RawSample { x: 1, y: 2, z: 3 },
            repeats: 3
        })
    );
    assert!(dev.read_raw().is_ok());
    assert!(dev.read_raw().is_ok());
    done(dev);

    // Off by default.
    let then = [
        sample(1, 2, 3),
        sample(1, 2, 3),
        sample(1, 2, 3),
        sample(1, 2, 3),
    ]
    .concat();
    let mut dev = ready(config(), &then);
    for _ in 0..4 {
        assert!(dev.read_raw().is_ok());
    }
    done(dev);
}

#[test]
fn a_bus_error_at_any_transaction_is_returned() {
    let cfg = config();
    let script = [init_script(&cfg), sample(1, 2, 3)].concat();
    let all = transactions(&script);
    for fail_at in 0..all.len() {
        let before: Vec<T<u8>> = all[..fail_at].concat();
        let spi = Faulty {
            inner: Mock::new(&before),
            count: 0,
            fail_at,
        };
        let mut dev = Adxl355::new(spi, NoopDelay::new(), cfg);
        let result = dev
            .init()
            .and_then(|_| dev.read().map(|_| DeviceInfo { revision: 0 }));
        assert_eq!(
            result,
            Err(Adxl355Error::Bus(BusFault)),
            "failing transaction {fail_at}"
        );
        let (mut spi, _) = dev.release();
        assert_eq!(spi.count, fail_at + 1, "stopped at the failure");
        spi.inner.done();
    }
}

fn self_test_script(
    cfg: &Config,
    st: &SelfTestConfig,
    base: [i32; 3],
    forced: [i32; 3],
) -> Vec<T<u8>> {
    let samples = |v: [i32; 3], n: u16| -> Vec<T<u8>> {
        (0..n).flat_map(|_| sample(v[0], v[1], v[2])).collect()
    };
    let range = 0x80 | cfg.range.bits();
    [
        wrv(POWER_CTL, 1),
        rd(RANGE, &[range]),
        wrv(RANGE, 0x83),
        wrv(POWER_CTL, 0),
        wrv(SELF_TEST, SELF_TEST_ST1),
        samples(base, st.settle_samples + st.average_samples),
        wrv(SELF_TEST, SELF_TEST_ST1 | SELF_TEST_ST2),
        samples(forced, st.settle_samples + st.average_samples),
        // Clean-up.
        wrv(SELF_TEST, 0),
        wrv(POWER_CTL, 1),
        rd(RANGE, &[0x83]),
        wrv(RANGE, range),
        wrv(POWER_CTL, 0),
        samples(base, st.settle_samples),
    ]
    .concat()
}

const ST: SelfTestConfig = SelfTestConfig {
    settle_samples: 2,
    average_samples: 4,
    limits: DATASHEET_SELF_TEST_LIMITS,
};

#[test]
fn self_test_passes_on_typical_response() {
    let cfg = config();
    // ±8 g: 64 000 LSB/g. Gravity on Z; typical response 0.3, 0.3, 1.5 g.
    let base = [1_000, -2_000, 64_000];
    let forced = [1_000 + 19_200, -2_000 + 19_200, 64_000 + 96_000];
    let mut dev = ready(cfg, &self_test_script(&cfg, &ST, base, forced));
    assert_eq!(
        dev.self_test(&ST),
        Ok(SelfTestReport {
            delta_ug: [300_000, 300_000, 1_500_000]
        })
    );
    done(dev);

    // Only the magnitude of the response is checked, not its sign.
    let forced = [1_000 - 19_200, -2_000 - 19_200, 64_000 - 96_000];
    let mut dev = ready(cfg, &self_test_script(&cfg, &ST, base, forced));
    assert_eq!(
        dev.self_test(&ST),
        Ok(SelfTestReport {
            delta_ug: [-300_000, -300_000, -1_500_000]
        })
    );
    done(dev);
}

#[test]
fn self_test_fails_outside_the_limits_and_still_cleans_up() {
    let cfg = config();
    let base = [0, 0, 64_000];
    for (forced, axis, delta) in [
        // Z moves only 0.25 g (min 0.5 g).
        ([19_200, 19_200, 64_000 + 16_000], Axis::Z, 250_000),
        // X moves 0.05 g (min 0.1 g).
        ([3_200, 19_200, 64_000 + 96_000], Axis::X, 50_000),
        // Y moves 0.8 g (max 0.6 g).
        ([19_200, 51_200, 64_000 + 96_000], Axis::Y, 800_000),
        // Nothing moves: a dead sensor.
        ([0, 0, 64_000], Axis::X, 0),
    ] {
        let mut dev = ready(cfg, &self_test_script(&cfg, &ST, base, forced));
        let i = axis.index();
        assert_eq!(
            dev.self_test(&ST),
            Err(Adxl355Error::SelfTestFailed {
                axis,
                delta_ug: delta,
                min_ug: DATASHEET_SELF_TEST_LIMITS.min_ug[i],
                max_ug: DATASHEET_SELF_TEST_LIMITS.max_ug[i],
            })
        );
        done(dev);
    }
}

#[test]
fn self_test_interrupted_by_a_bad_reading_restores_the_device() {
    let cfg = config();
    let range = 0x80 | cfg.range.bits();
    let then = [
        wrv(POWER_CTL, 1),
        rd(RANGE, &[range]),
        wrv(RANGE, 0x83),
        wrv(POWER_CTL, 0),
        wrv(SELF_TEST, SELF_TEST_ST1),
        rd(STATUS, &[STATUS_DATA_RDY]),
        rd(XDATA3, &[0xFF; 9]),
        // Clean-up runs anyway.
        wrv(SELF_TEST, 0),
        wrv(POWER_CTL, 1),
        rd(RANGE, &[0x83]),
        wrv(RANGE, range),
        wrv(POWER_CTL, 0),
        sample(0, 0, 64_000),
        sample(0, 0, 64_000),
    ]
    .concat();
    let mut dev = ready(cfg, &then);
    assert_eq!(
        dev.self_test(&ST),
        Err(Adxl355Error::InvalidFrame(FrameFault::AllOnes))
    );
    done(dev);
}

fn fifo_entry(v: i32, x: bool) -> [u8; 3] {
    let mut e = enc(v);
    e[2] |= x as u8;
    e
}

fn fifo_set(x: i32, y: i32, z: i32) -> Vec<u8> {
    [
        fifo_entry(x, true),
        fifo_entry(y, false),
        fifo_entry(z, false),
    ]
    .concat()
}

#[test]
fn fifo_sets_are_read_and_realigned() {
    let then = [
        // Two sets and one stray entry; overrun flagged.
        rd(STATUS, &[STATUS_FIFO_OVR, 7]),
        rd(FIFO_DATA, &fifo_set(1, 2, 3)),
        rd(FIFO_DATA, &fifo_set(4, 5, RAW_MAX)),
        // One set, preceded by a Y and a Z entry (the oldest X was lost).
        rd(STATUS, &[0, 5]),
        rd(
            FIFO_DATA,
            &[
                fifo_entry(8, false),
                fifo_entry(9, false),
                fifo_entry(7, true),
            ]
            .concat(),
        ),
        rd(
            FIFO_DATA,
            &[fifo_entry(8, false), fifo_entry(9, false)].concat(),
        ),
        // Empty.
        rd(STATUS, &[0, 0]),
    ]
    .concat();
    let mut dev = ready(config(), &then);
    let mut out = [RawSample::default(); 4];
    let r = dev.read_fifo(&mut out).unwrap();
    assert_eq!(
        r,
        FifoRead {
            samples: 2,
            overrun: true,
            skipped_entries: 0,
            saturated: 1,
            corrupt: false,
            interrupted: false,
        }
    );
    assert_eq!(out[0], RawSample { x: 1, y: 2, z: 3 });
    assert_eq!(
        out[1],
        RawSample {
            x: 4,
            y: 5,
            z: RAW_MAX
        }
    );
    let r = dev.read_fifo(&mut out).unwrap();
    assert_eq!((r.samples, r.skipped_entries, r.corrupt), (1, 2, false));
    assert_eq!(out[0], RawSample { x: 7, y: 8, z: 9 });
    assert_eq!(dev.read_fifo(&mut out).unwrap().samples, 0);
    done(dev);
}

#[test]
fn fifo_garbage_is_flagged_not_trusted() {
    let then = [
        // FIFO_ENTRIES beyond 96 (MISO high reads 0xFF; 0x7F too).
        rd(STATUS, &[0, 0x7F]),
        // Two X markers in one window.
        rd(STATUS, &[0, 6]),
        rd(
            FIFO_DATA,
            &[
                fifo_entry(1, true),
                fifo_entry(2, true),
                fifo_entry(3, false),
            ]
            .concat(),
        ),
        // All-ones entries carry the empty marker: stop.
        rd(STATUS, &[0, 3]),
        rd(FIFO_DATA, &[0xFF; 9]),
        // All zeros: no X marker at all.
        rd(STATUS, &[0, 3]),
        rd(FIFO_DATA, &[0x00; 9]),
        // Output slice smaller than the FIFO: stop when full.
        rd(STATUS, &[0, 9]),
        rd(FIFO_DATA, &fifo_set(1, 1, 1)),
        // Nowhere to put samples: nothing popped.
        rd(STATUS, &[0, 9]),
    ]
    .concat();
    let mut dev = ready(config(), &then);
    let mut out = [RawSample::default(); 1];
    assert_eq!(
        dev.read_fifo(&mut out),
        Err(Adxl355Error::InvalidFifoEntries(0x7F))
    );
    let r = dev.read_fifo(&mut out).unwrap();
    assert_eq!((r.samples, r.corrupt), (0, true));
    let r = dev.read_fifo(&mut out).unwrap();
    assert_eq!((r.samples, r.corrupt), (0, false));
    let r = dev.read_fifo(&mut out).unwrap();
    assert_eq!((r.samples, r.corrupt), (0, true));
    let r = dev.read_fifo(&mut out).unwrap();
    assert_eq!(r.samples, 1);
    assert_eq!(dev.read_fifo(&mut []).map(|r| r.samples), Ok(0));
    done(dev);
}

#[test]
fn mountings_must_use_each_axis_once() {
    assert_eq!(
        Mounting::new(SignedAxis::PlusX, SignedAxis::MinusX, SignedAxis::PlusZ),
        Err(MountingError::RepeatedAxis(Axis::X))
    );
    assert_eq!(Mounting::IDENTITY.handedness(), 1);
    let mirror = Mounting::new(SignedAxis::PlusX, SignedAxis::PlusY, SignedAxis::MinusZ).unwrap();
    assert_eq!(mirror.handedness(), -1);
    let swap = Mounting::new(SignedAxis::PlusY, SignedAxis::PlusX, SignedAxis::PlusZ).unwrap();
    assert_eq!(swap.handedness(), -1);
    let turned = Mounting::new(SignedAxis::PlusY, SignedAxis::MinusX, SignedAxis::PlusZ).unwrap();
    assert_eq!(turned.handedness(), 1);
    assert_eq!(turned.apply(&RawSample { x: 1, y: 2, z: 3 }), [2, -1, 3]);
}

/// Answers every read with pseudo-random bytes, and fails now and then.
struct RandomSpi(u64);

impl RandomSpi {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

impl ErrorType for RandomSpi {
    type Error = ErrorKind;
}

impl SpiDevice for RandomSpi {
    fn transaction(&mut self, ops: &mut [Operation<'_, u8>]) -> Result<(), ErrorKind> {
        if self.next().is_multiple_of(97) {
            return Err(ErrorKind::Other);
        }
        let bias = self.next();
        for op in ops {
            if let Operation::Read(buf) = op {
                for b in buf.iter_mut() {
                    let r = self.next() as u8;
                    // Mix in runs of 0x00 and 0xFF, the usual stuck lines.
                    *b = match bias % 4 {
                        0 => 0x00,
                        1 => 0xFF,
                        _ => r,
                    };
                }
            }
        }
        Ok(())
    }
}

#[test]
fn arbitrary_bus_data_never_panics() {
    for seed in 1..400u64 {
        let mut cfg = Config::new(Range::G2, OutputDataRate::Hz4000);
        cfg.stuck_limit = 2;
        cfg.ready_polls = 4;
        let mut dev = Adxl355::new(
            RandomSpi(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15)),
            NoopDelay::new(),
            cfg,
        );
        let _ = dev.init();
        let _ = dev.self_test(&ST);
        for _ in 0..20 {
            if let Ok(raw) = dev.read_raw() {
                let a = dev.convert(&raw);
                assert!(a.x.is_finite() && a.y.is_finite() && a.z.is_finite());
                for axis in Axis::ALL {
                    assert!((RAW_MIN..=RAW_MAX).contains(&raw.axis(axis)));
                }
            }
            let mut out = [RawSample::default(); 40];
            if let Ok(r) = dev.read_fifo(&mut out) {
                assert!(r.samples <= 32);
            }
            let _ = dev.status();
        }
    }
}
