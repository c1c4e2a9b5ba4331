//! railmon's sensor board on real hardware: a NUCLEO-F411RE (STM32F411RE,
//! Cortex-M4F, 512 KiB flash, 128 KiB RAM) with an ADXL355 on SPI1, the
//! telemetry on USART2 (which the board's ST-LINK carries to the host as a
//! USB virtual COM port) and the TCMS speed message on USART1. Chosen
//! because its on-board ST-LINK/V2-1 flashes and debugs it with `probe-rs`
//! over one USB cable, and its Arduino header has SPI1 and a spare UART.
//! Wiring and flashing: docs/firmware.md, "The real board".
//!
//! Start-up: clocks (HSE 8 MHz from the ST-LINK's MCO, bypass; SYSCLK
//! 84 MHz), the independent watchdog, SPI1 (mode 0, 5 MHz; the ADXL355
//! takes up to 10 MHz), USART2 (115 200 baud, 8N1), USART1 RX (9600 baud),
//! the event log in flash sectors 6 and 7, then the ADXL355 driver's `init`
//! and self test, retried until they pass (the watchdog is fed between
//! tries, so a board whose sensor never answers keeps reporting it rather
//! than resetting in a loop).
//!
//! The loop is the firmware library's (`board_loop`, the same code the QEMU
//! board and the host's `railmon replay` run): read what the sensor's FIFO
//! holds (1 kHz data, up to 32 samples a step), push it to the core monitor on the
//! design baked at build time, send every event and a status each second
//! as telemetry frames, append every event to the flash log, log it over
//! defmt (RTT), feed the watchdog. A sensor error becomes a `sensor_fault`
//! event and retries with recovery (set up again if it lost its set-up). No path in the loop panics;
//! a panic anywhere stops feeding the watchdog, which resets the chip.
//!
//! Timing: each sample is stamped 1 ms after the previous one (the
//! ADXL355's own clock paces the data), re-synchronised to the cycle
//! counter whenever the two disagree by more than half a period, so a real
//! gap (a bus outage, a flash erase) shows as one.
//!
//! The flash log's price: STM32F411 sectors 6 and 7 are 128 KiB, and
//! erasing one stalls the CPU for 1-2 s (datasheet DS10314, t_ERASE128KB).
//! That happens when the log moves to the other sector, about every 1 500
//! events; the watchdog period is set to survive it, and the monitor sees
//! and reports the gap.
#![cfg_attr(target_os = "none", no_std, no_main)]

#[cfg(target_os = "none")]
mod board {
    use core::panic::PanicInfo;

    use cortex_m::peripheral::DWT;
    use cortex_m_rt::entry;
    use defmt_rtt as _;
    use embedded_hal::delay::DelayNs;
    use embedded_hal_bus::spi::RefCellDevice;
    use railmon_core::messages::frame::{FrameBody, FrameEncoder, MAX_FRAME_LEN};
    use railmon_core::monitor::Monitor;
    use railmon_firmware::adxl355::{Adxl355, Mounting, OutputDataRate, SelfTestConfig};
    use railmon_firmware::board::config as board_config;
    use railmon_firmware::board::design::DESIGN;
    use railmon_firmware::board::line::{BoardLine, LearntScale};

    /// The board's line, baked in by build.rs (empty: none).
    const BOARD_LINE: &str = include_str!(concat!(env!("OUT_DIR"), "/board-line.txt"));
    use railmon_firmware::board::run::{
        CarbodyHead, Reporter, SensorLoop, Stamp, StampSource, Watchdog,
    };
    use railmon_firmware::event_log::{BlockingFlash, EventLog};
    use railmon_firmware::links::speed::{SerialSpeed, SpeedSource};
    use railmon_firmware::links::telemetry::Telemetry;
    use stm32f4xx_hal::{
        flash::{FlashExt, LockedFlash},
        pac,
        prelude::*,
        rcc::Config as RccConfig,
        serial::{self, Serial},
        spi::{Mode, Phase, Polarity, Spi},
        watchdog::IndependentWatchdog,
    };

    /// Core clock, Hz.
    const SYSCLK_HZ: u32 = 84_000_000;
    /// The sensor's data rate.
    const ODR: OutputDataRate = board_config::ODR;
    /// How the sensor sits on the bogie frame: its axes are the vehicle's
    /// (x forward, y left, z up). Change for another mounting.
    const MOUNTING: Mounting = Mounting::IDENTITY;
    /// How the carbody-floor head sits on the floor (the `carbody-head` set).
    const FLOOR_MOUNTING: Mounting = Mounting::IDENTITY;
    /// Start-ups of the carbody head tried before the board runs without it.
    const FLOOR_START_TRIES: u32 = 5;
    /// The independent watchdog's period, ms: longer than a 128 KiB sector
    /// erase (2 s at most).
    const WATCHDOG_MS: u32 = 4_000;
    /// The event log: flash sectors 6 and 7 (offsets from 0x0800_0000; the
    /// program stays below 256 KiB, see memory.x).
    const LOG_RANGE: core::ops::Range<u32> = 0x4_0000..0x8_0000;
    /// Speed-line bytes read per loop step at most (9600 baud brings about
    /// one per millisecond).
    const SPEED_BYTES_PER_STEP: usize = 16;
    /// Spins of [`UartPort::write`] waiting for the transmitter (one byte at
    /// 115 200 baud is 87 µs, ~7 300 cycles at 84 MHz; a few spins each).
    const TX_SPINS: u32 = 20_000;

    /// USART2's transmitter as an `embedded_io::Write` that waits, boundedly,
    /// for room. The HAL's `write` returns `Ok(0)` whenever the transmit
    /// register is busy, which embedded-io forbids (`Ok(0)` means the port
    /// takes no more) and which telemetry would count as a dropped frame.
    struct UartPort<W> {
        tx: W,
    }

    impl<W: embedded_io::Write> embedded_io::ErrorType for UartPort<W> {
        type Error = W::Error;
    }

    impl<W: embedded_io::Write> embedded_io::Write for UartPort<W> {
        fn write(&mut self, buf: &[u8]) -> Result<usize, W::Error> {
            for _ in 0..TX_SPINS {
                let n = self.tx.write(buf)?;
                if n > 0 || buf.is_empty() {
                    return Ok(n);
                }
            }
            // Still busy: let telemetry drop the frame rather than stall.
            Ok(0)
        }

        fn flush(&mut self) -> Result<(), W::Error> {
            self.tx.flush()
        }
    }

    /// The cycle counter, extended to 64 bits (read at least every 51 s:
    /// the loop reads it every sample).
    struct Clock {
        last: u32,
        high: u64,
    }

    impl Clock {
        fn now_cycles(&mut self) -> u64 {
            let c = DWT::cycle_count();
            if c < self.last {
                self.high += 1 << 32;
            }
            self.last = c;
            self.high | u64::from(c)
        }

        fn now_s(&mut self) -> f64 {
            self.now_cycles() as f64 / f64::from(SYSCLK_HZ)
        }
    }

    /// Sample times (see the module docs) and the speed line.
    struct BoardStamps<R> {
        clock: Clock,
        last_s: Option<f64>,
        speed: SerialSpeed,
        rx: R,
        speed_line_errors: u32,
    }

    impl<R: embedded_hal_nb::serial::Read<u8>> BoardStamps<R> {
        /// Takes what the speed line has, boundedly.
        fn poll_speed(&mut self) {
            let now_ms = (self.clock.now_s() * 1e3) as u64;
            for _ in 0..SPEED_BYTES_PER_STEP {
                match self.rx.read() {
                    Ok(b) => {
                        self.speed.push(b, now_ms);
                    }
                    Err(nb::Error::WouldBlock) => break,
                    Err(nb::Error::Other(_)) => {
                        // Overrun or framing: the line's parser resyncs at
                        // the next `$`.
                        self.speed_line_errors = self.speed_line_errors.wrapping_add(1);
                        break;
                    }
                }
            }
        }
    }

    impl<R> StampSource for BoardStamps<R> {
        fn stamp(&mut self, age: u32) -> Stamp {
            let period = 1.0 / f64::from(ODR.hz());
            // Converted `age` periods before the newest sample of this read.
            let now = self.clock.now_s() - f64::from(age) * period;
            let time_s = match self.last_s {
                Some(last) if (now - (last + period)).abs() <= 0.5 * period => last + period,
                _ => now,
            };
            self.last_s = Some(time_s);
            let reading = self.speed.speed_at((now * 1e3) as u64);
            Stamp {
                time_s,
                speed_m_s: reading.speed_m_s().unwrap_or(f32::NAN),
                speed_unknown: reading.is_unknown(),
            }
        }
    }

    struct Iwdg(IndependentWatchdog);

    impl Watchdog for Iwdg {
        fn feed(&mut self) {
            self.0.feed();
        }
    }

    #[entry]
    fn main() -> ! {
        // Both exist exactly once at reset; if not, the watchdog (not yet
        // started) cannot help, so park and let a debugger see it.
        let (Some(dp), Some(mut cp)) = (pac::Peripherals::take(), cortex_m::Peripherals::take())
        else {
            loop {
                cortex_m::asm::wfi();
            }
        };
        let mut rcc = dp.RCC.freeze(
            RccConfig::hse(8.MHz())
                .bypass_hse_oscillator()
                .sysclk(SYSCLK_HZ.Hz()),
        );
        let mut watchdog = Iwdg(IndependentWatchdog::new(dp.IWDG));
        watchdog.0.start(WATCHDOG_MS.millis());
        cp.DCB.enable_trace();
        cp.DWT.enable_cycle_counter();

        let gpioa = dp.GPIOA.split(&mut rcc);
        let gpiob = dp.GPIOB.split(&mut rcc);
        let mut delay = cp.SYST.delay(&rcc.clocks);

        // SPI1 on the Arduino header: SCK PA5 (D13), MISO PA6 (D12), MOSI
        // PA7 (D11); chip select PB6 (D10), high when idle.
        let mode = Mode {
            polarity: Polarity::IdleLow,
            phase: Phase::CaptureOnFirstTransition,
        };
        let spi = Spi::new(
            dp.SPI1,
            (
                Some(
                    gpioa
                        .pa5
                        .into_alternate()
                        .speed(stm32f4xx_hal::gpio::Speed::High),
                ),
                Some(gpioa.pa6.into_alternate()),
                Some(
                    gpioa
                        .pa7
                        .into_alternate()
                        .speed(stm32f4xx_hal::gpio::Speed::High),
                ),
            ),
            mode,
            5.MHz(),
            &mut rcc,
        );
        // (Both chip selects erased to one type: one copy of the driver for
        // the two heads, 1.5 KB of flash.)
        let mut cs = gpiob.pb6.into_push_pull_output().erase();
        cs.set_high();
        // The carbody-floor head (the `carbody-head` set) on the same bus,
        // chip select PC7 (D9): each head its own device on the shared bus.
        let bus = core::cell::RefCell::new(spi);
        let Ok(spi) = RefCellDevice::new_no_delay(&bus, cs);
        let gpioc = dp.GPIOC.split(&mut rcc);
        let mut floor_cs = gpioc.pc7.into_push_pull_output().erase();
        floor_cs.set_high();
        let Ok(floor_spi) = RefCellDevice::new_no_delay(&bus, floor_cs);

        // USART2 TX PA2 / RX PA3: the ST-LINK's virtual COM port.
        let uart: Result<Serial<pac::USART2>, _> = Serial::new(
            dp.USART2,
            (gpioa.pa2.into_alternate(), gpioa.pa3.into_alternate()),
            serial::Config::default().baudrate(115_200.bps()),
            &mut rcc,
        );
        // USART1 RX PA10 (D2): the TCMS speed message, 9600 baud 8N1.
        let speed_rx = Serial::<pac::USART1, u8>::rx(
            dp.USART1,
            gpioa.pa10.into_alternate(),
            serial::Config::default().baudrate(9_600.bps()),
            &mut rcc,
        );
        let (Ok(uart), Ok(speed_rx)) = (uart, speed_rx) else {
            defmt::error!("serial ports refused their configuration");
            loop {
                cortex_m::asm::wfi();
            }
        };
        let (tx, _rx) = uart.split();
        let mut telemetry = Telemetry::new(UartPort { tx }, Some(1));

        // Open the log where the last run left it; start afresh only if
        // the sectors hold something else (first boot after flashing). The
        // flash stays unlocked for the log from here on.
        let mut flash = LockedFlash::new(dp.FLASH);
        let readable = EventLog::new(BlockingFlash(flash.unlocked()), LOG_RANGE).is_ok();
        let mut log = if readable {
            EventLog::new(BlockingFlash(flash.unlocked()), LOG_RANGE).ok()
        } else {
            defmt::warn!("event log unreadable: formatting it");
            EventLog::format(BlockingFlash(flash.unlocked()), LOG_RANGE).ok()
        };
        if let Some(l) = &log {
            defmt::info!(
                "event log: {} events kept, {} dropped so far",
                l.len(),
                l.dropped()
            );
        }

        let config = board_config::sensor_config(MOUNTING);
        let mut sensor = Adxl355::new(spi, SpiDelay, config);
        start_sensor(&mut sensor, &mut watchdog, &mut delay);
        // The carbody head is not the board's reason to run: after a few
        // failed start-ups the board runs on the bogie head alone (the
        // secondary elements are then never judged).
        let floor_head = board_config::SENSOR_SET
            .has_carbody_head()
            .then(|| {
                let mut floor = Adxl355::new(
                    floor_spi,
                    SpiDelay,
                    board_config::sensor_config(FLOOR_MOUNTING),
                );
                (0..FLOOR_START_TRIES)
                    .any(|_| {
                        watchdog.feed();
                        let ok = floor.init().is_ok()
                            && floor.self_test(&SelfTestConfig::default()).is_ok();
                        if !ok {
                            defmt::warn!("carbody ADXL355 init or self test failed");
                            delay.delay_ms(100);
                        }
                        ok
                    })
                    .then(|| CarbodyHead::new(floor))
            })
            .flatten();

        let Ok(checked) = Monitor::check(&DESIGN) else {
            // The build script designed it from the same configuration.
            defmt::error!("the monitor refuses the baked design");
            loop {
                cortex_m::asm::wfi();
            }
        };
        let mut reporter = Reporter::from_checked(checked);
        // The line baked in (RAILMON_BOARD_LINE at build time), with the
        // odometer scale of the last station anchor in the log.
        let line = match BoardLine::parse(BOARD_LINE) {
            Ok(l) => Some(l),
            Err(_) if BOARD_LINE.is_empty() => None,
            Err(e) => {
                defmt::error!("the baked line: {}: running without it", e);
                None
            }
        };
        if let Some(l) = &line {
            let mut learnt = LearntScale::default();
            if let Some(entries) = log.as_mut().and_then(|log| log.iter().ok()) {
                for e in entries.flatten() {
                    learnt.push(&e.data);
                }
            }
            reporter.set_line(l, learnt.scale());
        }
        let mut stamps = BoardStamps {
            clock: Clock { last: 0, high: 0 },
            last_s: None,
            speed: SerialSpeed::default(),
            rx: speed_rx,
            speed_line_errors: 0,
        };
        let mut log_encoder = FrameEncoder::new(Some(1));
        let mut emit = |body: &FrameBody| {
            // Telemetry counts its own failures; the loop goes on.
            let _ = telemetry.send(body);
            if let Some(e) = body.event() {
                defmt::info!("event {} at {} s", e.kind.name(), e.time_s);
            }
            if body.logged() {
                let mut buf = [0u8; MAX_FRAME_LEN];
                if let (Some(log), Ok(frame)) = (log.as_mut(), log_encoder.encode(body, &mut buf)) {
                    if log.append(frame).is_err() {
                        defmt::warn!("event log append failed");
                    }
                }
            }
        };
        let mut sensor = SensorLoop::with_second_head(sensor, floor_head);
        loop {
            stamps.poll_speed();
            sensor.step(&mut reporter, &mut stamps, &mut watchdog, &mut emit);
        }
    }

    /// The driver's delay: SysTick belongs to the start-up waits, so the
    /// driver busy-waits on the cycle counter's nominal rate instead.
    struct SpiDelay;

    impl DelayNs for SpiDelay {
        fn delay_ns(&mut self, ns: u32) {
            // 84 cycles per µs; asm::delay waits at least that many cycles.
            cortex_m::asm::delay(ns.div_ceil(1000).saturating_mul(SYSCLK_HZ / 1_000_000));
        }
    }

    /// `init` and the self test until both pass, 100 ms apart, logging each
    /// failure.
    fn start_sensor<S>(
        sensor: &mut Adxl355<S, SpiDelay>,
        watchdog: &mut Iwdg,
        delay: &mut impl DelayNs,
    ) where
        S: embedded_hal::spi::SpiDevice,
    {
        loop {
            watchdog.feed();
            let ok = sensor.init().is_ok() && sensor.self_test(&SelfTestConfig::default()).is_ok();
            if ok {
                defmt::info!("ADXL355 up");
                return;
            }
            defmt::warn!("ADXL355 init or self test failed; retrying");
            delay.delay_ms(100);
        }
    }

    /// Stops feeding the watchdog: it resets the chip within
    /// [`WATCHDOG_MS`].
    #[panic_handler]
    fn panic(_: &PanicInfo<'_>) -> ! {
        cortex_m::interrupt::disable();
        loop {
            cortex_m::asm::nop();
        }
    }
}

#[cfg(not(target_os = "none"))]
fn main() -> std::process::ExitCode {
    eprintln!(
        "railmon-stm32f4 runs only on the NUCLEO-F411RE: \
         cargo flash-stm32f4 (see docs/firmware.md, \"The real board\")"
    );
    std::process::ExitCode::FAILURE
}
