//! railmon's sensor board on real hardware: a NUCLEO-F411RE (STM32F411RE,
//! Cortex-M4F, 512 KiB flash, 128 KiB RAM) with an ADXL355 on SPI1 and the
//! telemetry on USART2, which the board's ST-LINK carries to the host as a
//! USB virtual COM port. Chosen because its on-board ST-LINK/V2-1 flashes
//! and debugs it with `probe-rs` over one USB cable, and its Arduino header
//! has SPI1 and a spare UART for the vehicle's speed message. Wiring and
//! flashing: README, "Real board".
//!
//! Start-up: clocks (HSE 8 MHz from the ST-LINK's MCO, bypass; SYSCLK
//! 84 MHz), the independent watchdog (IWDG, 500 ms), SPI1 (mode 0, 5 MHz;
//! the ADXL355 takes up to 10 MHz), USART2 (115 200 baud, 8N1), then the
//! ADXL355 driver's `init` and self test, retried until they pass (the
//! watchdog is fed between tries, so a board whose sensor never answers
//! keeps reporting it rather than resetting in a loop).
//!
//! The loop reads a sample at the sensor's data rate (1 kHz, DATA_RDY
//! polled), hands it to [`process_sample`], where the monitor is to be
//! plugged in (`Monitor::push`, not written yet: today it only counts), and
//! sends a `Status` frame once a second. A sensor error becomes a
//! `sensor_fault` event frame and a re-initialisation. No path in the loop
//! panics; a panic anywhere else stops feeding the watchdog, which resets
//! the chip.
//!
//! Not yet on this board: the speed message (USART1 RX on PA10, parsed by
//! `railmon_firmware::speed::SerialSpeed`), the flash event log, the
//! monitor itself.
#![cfg_attr(target_os = "none", no_std, no_main)]

#[cfg(target_os = "none")]
mod board {
    use core::panic::PanicInfo;

    use cortex_m_rt::entry;
    use embedded_hal::delay::DelayNs;
    use embedded_hal_bus::spi::ExclusiveDevice;
    use railmon_core::event::{Event, SensorFaultKind};
    use railmon_core::frame::Status;
    use railmon_core::sample::{Sample, Validity};
    use railmon_firmware::adxl355::{
        Acceleration, Adxl355, Adxl355Error, Config, OutputDataRate, Range, SelfTestConfig,
    };
    use railmon_firmware::telemetry::Telemetry;
    use stm32f4xx_hal::{
        pac,
        prelude::*,
        rcc::Config as RccConfig,
        serial::{self, Serial},
        spi::{Mode, Phase, Polarity, Spi},
        watchdog::IndependentWatchdog,
    };

    /// Samples per second (the ADXL355's data rate).
    const ODR: OutputDataRate = OutputDataRate::Hz1000;
    /// A status frame every this many samples (1 s).
    const STATUS_EVERY: u32 = 1000;
    /// The independent watchdog's period, ms.
    const WATCHDOG_MS: u32 = 500;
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

    /// Where the monitor goes: `Monitor::push(sample)` and the draining of
    /// its events to telemetry belong here. Until the core monitor exists,
    /// this only counts the samples it is given; it invents nothing.
    fn process_sample(sample: &Sample, processed: &mut u32) {
        let _ = sample;
        *processed = processed.wrapping_add(1);
    }

    #[entry]
    fn main() -> ! {
        // Both exist exactly once at reset; if not, the watchdog (not yet
        // started) cannot help, so park and let a debugger see it.
        let (Some(dp), Some(cp)) = (pac::Peripherals::take(), cortex_m::Peripherals::take()) else {
            loop {
                cortex_m::asm::wfi();
            }
        };
        let mut rcc = dp.RCC.freeze(
            RccConfig::hse(8.MHz())
                .bypass_hse_oscillator()
                .sysclk(84.MHz()),
        );
        let mut watchdog = IndependentWatchdog::new(dp.IWDG);
        watchdog.start(WATCHDOG_MS.millis());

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
        let mut cs = gpiob.pb6.into_push_pull_output();
        cs.set_high();
        let Ok(spi) = ExclusiveDevice::new_no_delay(spi, cs);

        // USART2 TX PA2 / RX PA3: the ST-LINK's virtual COM port.
        let uart: Result<Serial<pac::USART2>, _> = Serial::new(
            dp.USART2,
            (gpioa.pa2.into_alternate(), gpioa.pa3.into_alternate()),
            serial::Config::default().baudrate(115_200.bps()),
            &mut rcc,
        );
        let Ok(uart) = uart else {
            loop {
                cortex_m::asm::wfi();
            }
        };
        let (tx, _rx) = uart.split();
        let mut telemetry = Telemetry::new(UartPort { tx }, Some(1));

        let config = Config::new(Range::G2, ODR);
        let mut sensor = Adxl355::new(spi, SpiDelay, config);
        start_sensor(&mut sensor, &mut telemetry, &mut watchdog, &mut delay, 0.0);

        let dt = 1.0 / f64::from(ODR.hz());
        // `samples` counts up to the next status frame.
        let (mut time_s, mut samples, mut processed, mut faults) = (0.0f64, 0u32, 0u32, 0u32);
        loop {
            watchdog.feed();
            match sensor.read() {
                Ok(a) => {
                    let sample = to_sample(time_s, a, Validity::OK);
                    process_sample(&sample, &mut processed);
                }
                Err(e) => {
                    faults = faults.wrapping_add(1);
                    let kind = fault_kind(&e);
                    let _ = telemetry.send_event(&Event::new(
                        time_s,
                        0.0,
                        railmon_core::event::EventKind::SensorFault { kind },
                    ));
                    let missing = Validity {
                        missing: true,
                        saturated: kind == SensorFaultKind::Saturation,
                        ..Validity::OK
                    };
                    process_sample(
                        &to_sample(time_s, Acceleration::default(), missing),
                        &mut processed,
                    );
                    if kind == SensorFaultKind::BusError || matches!(e, Adxl355Error::NotReady) {
                        start_sensor(
                            &mut sensor,
                            &mut telemetry,
                            &mut watchdog,
                            &mut delay,
                            time_s,
                        );
                    }
                }
            }
            time_s += dt;
            samples += 1;
            if samples >= STATUS_EVERY {
                samples = 0;
                let _ = telemetry.send_status(&Status {
                    time_s,
                    distance_m: 0.0,
                    speed_m_s: 0.0,
                    samples: processed,
                    events: 0,
                    sensor_faults: faults,
                    estimating: false,
                });
            }
        }
    }

    /// The driver's delay: SysTick belongs to the start-up waits, so the
    /// driver busy-waits on the cycle counter's nominal rate instead.
    struct SpiDelay;

    impl DelayNs for SpiDelay {
        fn delay_ns(&mut self, ns: u32) {
            // 84 cycles per µs; asm::delay waits at least that many cycles.
            cortex_m::asm::delay(ns.div_ceil(1000).saturating_mul(84));
        }
    }

    fn to_sample(time_s: f64, a: Acceleration, validity: Validity) -> Sample {
        Sample {
            time_s,
            accel_m_s2: [a.x, a.y, a.z],
            speed_m_s: 0.0,
            validity: Validity {
                // No speed source on this board yet.
                speed_unknown: true,
                ..validity
            },
        }
    }

    fn fault_kind<E>(e: &Adxl355Error<E>) -> SensorFaultKind {
        match e {
            Adxl355Error::Saturated { .. } => SensorFaultKind::Saturation,
            Adxl355Error::Stuck { .. } => SensorFaultKind::Stuck,
            Adxl355Error::NotReady => SensorFaultKind::MissingSamples,
            _ => SensorFaultKind::BusError,
        }
    }

    /// `init` and the self test until both pass, 100 ms apart, reporting
    /// each failure as a `sensor_fault` event.
    fn start_sensor<S, W>(
        sensor: &mut Adxl355<S, SpiDelay>,
        telemetry: &mut Telemetry<W>,
        watchdog: &mut IndependentWatchdog,
        delay: &mut impl DelayNs,
        time_s: f64,
    ) where
        S: embedded_hal::spi::SpiDevice,
        W: embedded_io::Write,
    {
        loop {
            watchdog.feed();
            let ok = sensor.init().is_ok() && sensor.self_test(&SelfTestConfig::default()).is_ok();
            if ok {
                return;
            }
            let _ = telemetry.send_event(&Event::new(
                time_s,
                0.0,
                railmon_core::event::EventKind::SensorFault {
                    kind: SensorFaultKind::BusError,
                },
            ));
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
         `cargo flash-stm32f4` builds it for thumbv7em-none-eabihf and flashes it with probe-rs"
    );
    std::process::ExitCode::FAILURE
}
