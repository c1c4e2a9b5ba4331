//! The sensor board on QEMU's `mps2-an386` (Cortex-M4F), with a replayed
//! ADXL355: reads a `railmon record` recording from the host (semihosting),
//! serves it through `railmon_firmware::replay::spi::ReplaySpi` to the firmware's
//! own ADXL355 driver (reset, IDs, configuration, self test, then the
//! samples through the part's FIFO; with `--cost` converted at 1 kHz on the
//! board's clock), and runs the board's loop
//! (`railmon_firmware::board::run`) on the baked monitor design: the core
//! monitor, telemetry frames (to `--frames FILE` on the host), the event log
//! in (emulated) NOR flash, and the CMSDK watchdog, whose expiry fails the
//! run. At the end it prints what happened, the event log read back from
//! flash, and with `--cost` the instruction counts; it exits 0, or with a
//! failure status on any error, panic or fault.
//!
//! `cargo qemu` runs it on the committed recording
//! (`firmware/recordings/aalrt-40kmh-carbody.rmrec`, or `aalrt-40kmh.rmrec` built without the `carbody-head` feature); the command line is described
//! in `railmon_firmware::replay::args`. On the host it builds to a stub.
#![cfg_attr(target_os = "none", no_std, no_main)]

#[cfg(target_os = "none")]
mod board {
    use core::fmt::Write;

    use cortex_m_rt::entry;
    use railmon_core::messages::frame::{FrameBody, FrameDecoder, FrameEncoder, MAX_FRAME_LEN};
    use railmon_core::monitor::Monitor;
    use railmon_firmware::adxl355::{Adxl355, SelfTestConfig};
    use railmon_firmware::board::config as board_config;
    use railmon_firmware::board::design::DESIGN;
    use railmon_firmware::board::line::{BoardLine, LearntScale};
    use railmon_firmware::board::run::{CarbodyHead, Reporter, SensorLoop, StepOutcome, Watchdog};
    use railmon_firmware::event_log::{BlockingFlash, EventLog};
    use railmon_firmware::links::telemetry::Telemetry;
    use railmon_firmware::modes::Line;
    use railmon_firmware::qemu::host::File;
    use railmon_firmware::qemu::{
        eprintln, exit_failure, exit_success, known_instructions, paint_stack, println, stack_used,
        CmsdkWatchdog, Ticks,
    };
    use railmon_firmware::replay::args::ReplayArgs;
    use railmon_firmware::replay::ram_flash::RamFlash;
    use railmon_firmware::replay::recording::Recording;
    use railmon_firmware::replay::spi::{ClockDelay, ReplaySpi, ReplayStamps};

    railmon_firmware::fault_handlers!();
    railmon_firmware::watchdog_nmi!();
    railmon_firmware::systick_wraps!();

    /// The recording `cargo qemu` replays when given none: the AALRT ride
    /// with the board's heads.
    const DEFAULT_RECORDING: &str = if cfg!(feature = "carbody-head") {
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/recordings/aalrt-40kmh-carbody.rmrec"
        )
    } else {
        concat!(env!("CARGO_MANIFEST_DIR"), "/recordings/aalrt-40kmh.rmrec")
    };
    /// Watchdog period, ms of QEMU's virtual time. Generous: without
    /// `-icount` that is host time, and a loaded CI machine may stall QEMU.
    const WATCHDOG_MS: u32 = 10_000;
    /// Size of the emulated NOR flash for the event log: 8 sectors of 4 KiB.
    const LOG_BYTES: usize = 32 * 1024;
    /// Largest recording, bytes (the REPLAY region of memory.x).
    const REPLAY_BYTES: usize = 3328 * 1024;
    /// Largest board line file, bytes (64 stations of a dozen characters).
    const LINE_BYTES: usize = 2048;
    /// Iterations of the calibration loop (2 instructions each).
    const CALIBRATION_ITERATIONS: u32 = 100_000;

    #[link_section = ".replay"]
    static mut REPLAY: [u8; REPLAY_BYTES] = [0; REPLAY_BYTES];
    #[link_section = ".logflash"]
    static mut LOG_FLASH: [u8; LOG_BYTES] = [0; LOG_BYTES];

    /// Where frames go: a host file, or nowhere (counted all the same).
    enum Port {
        File(File),
        Sink,
    }

    impl embedded_io::ErrorType for Port {
        type Error = embedded_io::ErrorKind;
    }

    impl embedded_io::Write for Port {
        fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
            match self {
                Port::File(f) => f.write(buf),
                Port::Sink => Ok(buf.len()),
            }
        }

        fn flush(&mut self) -> Result<(), Self::Error> {
            Ok(())
        }
    }

    /// The board's core clock, Hz: with `--cost` the replayed sensor
    /// converts on a clock of the instructions run at one a cycle at this
    /// rate (plus the driver's waits), as on the NUCLEO-F411RE.
    const BOARD_HZ: u64 = 84_000_000;

    /// Ticks of the loop's steps that brought samples.
    #[derive(Default)]
    struct Cost {
        samples: u64,
        total: u64,
        worst: u64,
        /// Most samples one step took from the FIFO.
        most_sets: u32,
    }

    fn fail(args: core::fmt::Arguments<'_>) -> ! {
        eprintln(format_args!("railmon-firmware: {args}"));
        exit_failure()
    }

    fn line(args: core::fmt::Arguments<'_>) {
        let mut l = Line::new();
        // A line that does not fit is cut, not lost.
        let _ = l.write_fmt(args);
        println(&l);
    }

    #[entry]
    fn main() -> ! {
        paint_stack();
        let Some(cp) = cortex_m::Peripherals::take() else {
            fail(format_args!("core peripherals taken twice"))
        };
        let ticks = Ticks::start(cp.SYST);
        let boot_start = ticks.now();
        let mut watchdog = CmsdkWatchdog::start(WATCHDOG_MS);

        let mut cmdline = [0u8; 512];
        let cmdline = railmon_firmware::qemu::host::cmdline(&mut cmdline).unwrap_or("");
        let args = match ReplayArgs::parse(cmdline) {
            Ok(a) => a,
            Err(e) => fail(format_args!("{e}")),
        };
        let path = args.recording.unwrap_or(DEFAULT_RECORDING);

        // Loading the recording stands in for the sensor: not boot time.
        let load_start = ticks.now();
        // SAFETY: the only reference ever made to REPLAY, made once here.
        let buffer = unsafe { &mut *core::ptr::addr_of_mut!(REPLAY) };
        let bytes = match File::open_read(path).and_then(|mut f| f.read_all(buffer)) {
            Ok(b) => b,
            Err(e) => fail(format_args!("{path}: {e}")),
        };
        let recording = match Recording::parse(bytes) {
            Ok(r) => r,
            Err(e) => fail(format_args!("{path}: {e}")),
        };
        let load_ticks = ticks.now() - load_start;
        let header = *recording.header();
        if let Err(e) = board_config::check_recording(&header) {
            fail(format_args!("{path}: {e}"));
        }
        let replay = match ReplaySpi::new(recording).with_faults(&args.faults) {
            Ok(r) => r,
            Err(e) => fail(format_args!("{e}")),
        };

        // With --cost, the board's clock: the instructions run (SysTick
        // ticks under -icount, calibrated now) at BOARD_HZ, plus the waits
        // the driver asked for, which cost no instructions here.
        let waited_ns = core::cell::Cell::new(0u64);
        // Board ns per tick, 16.16 fixed point (no float maths).
        let ns_per_tick_q16 = if args.cost {
            let t0 = ticks.now();
            let insns = known_instructions(CALIBRATION_ITERATIONS);
            let calib = (ticks.now() - t0).max(1);
            (insns * 1_000_000_000 / BOARD_HZ) * 65_536 / calib
        } else {
            0
        };
        let clock_start = ticks.now();
        let board_clock =
            || (((ticks.now() - clock_start) * ns_per_tick_q16) >> 16) + waited_ns.get();
        let replay = if args.cost {
            replay.with_clock(&board_clock)
        } else {
            replay
        };
        let config = board_config::sensor_config(header.mounting);
        let mut driver = Adxl355::new(&replay, ClockDelay(&waited_ns), config);
        if let Err(e) = driver.init() {
            fail(format_args!("ADXL355 init: {e}"));
        }
        if let Err(e) = driver.self_test(&SelfTestConfig::default()) {
            fail(format_args!("ADXL355 self test: {e}"));
        }
        watchdog.feed();
        // The carbody-floor head, when the board reads one: the recording's
        // second head, converting in step with the first (one sync).
        let floor_replay = match (
            board_config::SENSOR_SET.has_carbody_head(),
            ReplaySpi::carbody(&replay),
        ) {
            (true, Some(r)) => Some(r),
            // (A recording without it: the board runs as one whose floor
            // head does not answer, on the bogie head alone.)
            (true, None) => None,
            (false, _) => None,
        };
        let floor_head = floor_replay.as_ref().map(|r| {
            let mounting = header.carbody.unwrap_or(header.mounting);
            let config = board_config::sensor_config(mounting);
            let mut driver = Adxl355::new(r, ClockDelay(&waited_ns), config);
            if let Err(e) = driver.init() {
                fail(format_args!("carbody ADXL355 init: {e}"));
            }
            if let Err(e) = driver.self_test(&SelfTestConfig::default()) {
                fail(format_args!("carbody ADXL355 self test: {e}"));
            }
            CarbodyHead::new(driver)
        });
        watchdog.feed();

        // SAFETY: the only reference ever made to LOG_FLASH, made once here.
        let log_memory = unsafe { &mut *core::ptr::addr_of_mut!(LOG_FLASH) };
        let log_range = 0..LOG_BYTES as u32;
        // A real board opens its log; this one's "flash" comes up as zeros
        // at every boot, which the log refuses as corrupted: format it.
        let flash = BlockingFlash(RamFlash::new(log_memory));
        let mut log = match EventLog::format(flash, log_range) {
            Ok(l) => l,
            Err(e) => fail(format_args!("event log: {e}")),
        };
        let port = match args.frames {
            Some(p) => match File::create(p) {
                Ok(f) => Port::File(f),
                Err(e) => fail(format_args!("{p}: {e}")),
            },
            None => Port::Sink,
        };
        let mut telemetry = Telemetry::new(port, Some(1));
        let board_line = args.line.map(|p| {
            let mut buf = [0u8; LINE_BYTES];
            let text = match File::open_read(p).and_then(|mut f| f.read_all(&mut buf)) {
                Ok(b) => core::str::from_utf8(b).unwrap_or(""),
                Err(e) => fail(format_args!("{p}: {e}")),
            };
            match BoardLine::parse(text) {
                Ok(l) => l,
                Err(e) => fail(format_args!("{p}: {e}")),
            }
        });
        let checked = match Monitor::check(&DESIGN) {
            Ok(c) => c,
            // Not expected: the build script designed it from the same
            // configuration. (Its reason is not printed: the float
            // formatting that takes would cost 20 KiB of flash.)
            Err(_) => fail(format_args!("the monitor refuses the baked design")),
        };
        let mut reporter = Reporter::from_checked(checked);
        if let Some(l) = &board_line {
            // The scale learnt on earlier rides, from the log (this
            // emulated flash comes up empty: none).
            let mut learnt = LearntScale::default();
            if let Ok(entries) = log.iter() {
                for e in entries.flatten() {
                    learnt.push(&e.data);
                }
            }
            reporter.set_line(l, learnt.scale());
        }
        let mut sensor = SensorLoop::with_second_head(driver, floor_head);
        let mut log_encoder = FrameEncoder::new(Some(1));
        let mut log_errors = 0u32;
        let mut emit = |body: &FrameBody| {
            // Errors are counted by telemetry itself; the loop goes on.
            let _ = telemetry.send(body);
            if body.logged() {
                let mut buf = [0u8; MAX_FRAME_LEN];
                let appended = match log_encoder.encode(body, &mut buf) {
                    Ok(frame) => log.append(frame).is_ok(),
                    Err(_) => false,
                };
                if !appended {
                    log_errors = log_errors.saturating_add(1);
                }
            }
        };

        replay.start();
        if let Some(r) = &floor_replay {
            r.start();
        }
        let mut stamps = ReplayStamps(&replay);
        let mut boot_ticks = None;
        let mut cost = Cost::default();
        while !replay.finished() {
            // Idle until data: not the loop's work.
            sensor.wait_for_data();
            let t0 = ticks.now();
            let outcome = sensor.step(&mut reporter, &mut stamps, &mut watchdog, &mut emit);
            let dt = ticks.now() - t0;
            if let StepOutcome::Samples(n @ 1..) = outcome {
                if boot_ticks.is_none() {
                    boot_ticks = Some(ticks.now() - boot_start - load_ticks);
                }
                cost.samples += u64::from(n);
                cost.total += dt;
                cost.worst = cost.worst.max(dt);
                cost.most_sets = cost.most_sets.max(n);
            }
        }
        // The recording's end is the run's end.
        reporter.finish(&mut emit);
        reporter.emit_status(&mut emit);

        let stats = sensor.stats();
        let sent = telemetry.stats();
        line(format_args!(
            "replay {} records: samples {} bus_errors {} timeouts {} invalid_frames {} \
             outages {} reinits {} reinit_failures {}",
            replay.recording().len(),
            stats.samples,
            stats.bus_errors,
            stats.timeouts,
            stats.invalid_frames,
            stats.outages,
            stats.reinits,
            stats.reinit_failures
        ));
        line(format_args!(
            "telemetry frames_sent {} frames_dropped {}",
            sent.frames_sent, sent.frames_dropped
        ));
        line(format_args!(
            "log events {} dropped {} errors {}",
            log.len(),
            log.dropped(),
            log_errors
        ));
        match log.iter() {
            Ok(events) => {
                for event in events {
                    match event {
                        Ok(e) => print_logged(e.seq, &e.data),
                        Err(e) => fail(format_args!("event log read: {e}")),
                    }
                }
            }
            Err(e) => fail(format_args!("event log read: {e}")),
        }
        if args.cost {
            report_cost(&ticks, &cost, boot_ticks.unwrap_or(0));
            line(format_args!(
                "cost fifo_most_sets={} samples_lost={} fifo_overruns={}",
                cost.most_sets,
                replay.stats().lost,
                stats.overruns
            ));
        }
        let telemetry_ok = sent.frames_dropped == 0;
        if !telemetry_ok || log_errors > 0 {
            fail(format_args!("frames were lost"));
        }
        exit_success()
    }

    /// One logged frame as a line: `logged SEQ KIND t=MS ms d=CM cm`, and
    /// ` chainage=CM cm` when placed; `logged SEQ position t=MS ms
    /// chainage=CM cm` for a station anchor.
    fn print_logged(seq: u32, frame: &[u8]) {
        let mut decoder = FrameDecoder::new();
        let body = decoder.feed(frame).find_map(|f| f.ok()).map(|f| f.body);
        if let Some(FrameBody::Position(p)) = body {
            return line(format_args!(
                "logged {seq} position t={} ms chainage={} cm",
                (p.time_s * 1e3) as i64,
                (p.location.chainage_m * 1e2) as i64
            ));
        }
        let Some(e) = body.as_ref().and_then(FrameBody::event) else {
            return line(format_args!("logged {seq} unreadable"));
        };
        let mut l = Line::new();
        let _ = write!(
            l,
            "logged {seq} {} t={} ms d={} cm",
            e.kind.name(),
            (e.time_s * 1e3) as i64,
            (e.distance_m * 1e2) as i64
        );
        if let Some(FrameBody::Placed(_, at)) = body {
            let _ = write!(l, " chainage={} cm", (at.chainage_m * 1e2) as i64);
        }
        println(&l);
    }

    /// Converts ticks to instructions with a loop of known length run now,
    /// and prints `cost` lines.
    fn report_cost(ticks: &Ticks, cost: &Cost, boot_ticks: u64) {
        let empty = {
            let a = ticks.now();
            ticks.now() - a
        };
        let t0 = ticks.now();
        let insns = known_instructions(CALIBRATION_ITERATIONS);
        let calib = ticks.now() - t0;
        // Instructions per tick, as a ratio of integers (no float maths).
        let to_insns = |t: u64| t.saturating_sub(empty) * insns / calib.max(1);
        let avg = cost.total.checked_div(cost.samples).map_or(0, to_insns);
        line(format_args!(
            "cost calibration_ticks={calib} calibration_instructions={insns} timer_overhead_ticks={empty}"
        ));
        line(format_args!(
            "cost samples={} instructions_per_sample_avg={avg} instructions_per_step_worst={}",
            cost.samples,
            to_insns(cost.worst),
        ));
        line(format_args!(
            "cost boot_instructions={} stack_bytes={}",
            to_insns(boot_ticks),
            stack_used()
        ));
    }
}

railmon_firmware::host_stub!("qemu");
