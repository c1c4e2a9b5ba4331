//! `railmon replay RECORDING --frames FILE`: the sensor board's loop on the
//! host, on a `railmon record` recording. It computes the board's monitor
//! design here (`MonitorDesign::new` on `railmon_firmware::board::config`,
//! which the firmware bakes into flash at build time), drives the firmware
//! library's own `board_loop::Reporter` with each record's sample
//! (`Record::sample`: the driver's arithmetic) and writes the telemetry
//! frames the board would send. The QEMU board (`cargo qemu -- ...`) must
//! emit exactly these bytes from the same recording.
//!
//! With `--line`, the board knows its line (`board::line`, written for the
//! QEMU board with `--board-line FILE`): its events are placed at their
//! chainage and a position follows each status.
//!
//! With `--fault`, the samples come the board's way instead: the firmware's
//! replayed ADXL355 (`replay::ReplaySpi`) with the faults injected, read by
//! its driver inside `board_loop::SensorLoop`, bus errors, retries and
//! re-initialisations included.
//!
//! The board has the default sensor set, the bogie-frame and carbody-floor
//! heads (`--sensors bogie` for the bogie head alone): a recording's
//! carbody-floor head is read through the loop as a second replayed part on
//! its own driver (`CarbodyHead`), the faults injected into the bogie head
//! only; a recording without one runs as a board whose floor head does not
//! answer.

use crate::error::{Failure, InputError};
use crate::evaluation::ride::Sensors;
use clap::Args;
use railmon_core::messages::frame::FrameBody;
use railmon_core::monitor::{MonitorDesign, SensorSet};
use railmon_firmware::adxl355::{Adxl355, SelfTestConfig};
use railmon_firmware::board::config as board_config;
use railmon_firmware::board::line::BoardLine;
use railmon_firmware::board::run::{CarbodyHead, NoWatchdog, Reporter, SensorLoop};
use railmon_firmware::links::telemetry::Telemetry;
use railmon_firmware::replay::args::parse_fault;
use railmon_firmware::replay::recording::{Header, Recording};
use railmon_firmware::replay::spi::{Fault, NoDelay, ReplaySpi, ReplayStamps};
use std::path::PathBuf;

/// Options of `railmon replay`.
#[derive(Args, Debug, Clone)]
pub struct ReplayArgs {
    /// The recording (`railmon record --out FILE`), 1000 Hz, ±8 g.
    #[arg(value_name = "RECORDING")]
    pub recording: PathBuf,
    /// Write the telemetry frames here (COBS, 0x00-delimited; `railmon
    /// decode FILE` reads them).
    #[arg(long, value_name = "FILE")]
    pub frames: Option<PathBuf>,
    /// A replay fault, as the QEMU board takes it: `bus@R+T` (T SPI
    /// transactions fail from record R), `stuck@R+N`, `saturation@R+N`,
    /// `missing@R+N` (N records). Repeatable.
    #[arg(long = "fault", value_name = "KIND@R+N")]
    pub faults: Vec<String>,
    #[command(flatten)]
    pub on_line: super::line_args::LineArgs,
    /// Write the line as the board keeps it (the QEMU board's `--line
    /// FILE`).
    #[arg(long, value_name = "FILE", requires = "line")]
    pub board_line: Option<PathBuf>,
    /// The board's accelerometer heads (its build: `carbody-head` or not).
    #[arg(long, value_enum, default_value_t = Sensors::BogieCarbody)]
    pub sensors: Sensors,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// What a replay produced.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ReplaySummary {
    pub records: u32,
    pub samples: u32,
    pub frames: u32,
    pub frame_bytes: usize,
    pub events: u32,
    pub sensor_faults: u32,
}

/// Refuses a recording the board would refuse.
pub fn check_header(path: &std::path::Path, h: &Header) -> Result<(), InputError> {
    board_config::check_recording(h)
        .map_err(|e| InputError::new(path, None, Some("header"), e.to_string()))
}

/// Replays `bytes` (a recording read from `path`) on a board with the heads
/// `sensors` that knows `line`, if given; returns the frames and the summary.
pub fn replay(
    path: &std::path::Path,
    bytes: &[u8],
    faults: &[Fault],
    line: Option<&BoardLine>,
    sensors: Sensors,
) -> Result<(Vec<u8>, ReplaySummary), Failure> {
    let recording =
        Recording::parse(bytes).map_err(|e| InputError::new(path, None, None, e.to_string()))?;
    let header = *recording.header();
    check_header(path, &header)?;
    crate::ride::analyse::check_records(path, &recording)?;
    let set = SensorSet::from(sensors);
    let config = board_config::monitor_config_for(set);
    let design = MonitorDesign::new(&config)
        .map_err(|e| Failure::Other(format!("the board's monitor design: {e}")))?;
    let mut reporter =
        Reporter::new(&design).map_err(|e| Failure::Other(format!("the monitor: {e}")))?;
    if let Some(l) = line {
        reporter.set_line(l, None);
    }
    let mut telemetry = Telemetry::new(Vec::new(), Some(1));
    let mut emit = |body: &FrameBody| {
        // Writing to a Vec cannot fail.
        let _ = telemetry.send(body);
    };
    let mut samples = 0u32;
    let progress = crate::io::progress::Progress::new("replay", u64::from(header.records));
    if faults.is_empty() {
        for record in recording.iter() {
            reporter.push(&record.sample(&header), &mut emit);
            samples += 1;
            progress.at(u64::from(samples));
        }
    } else {
        let spi = ReplaySpi::new(recording)
            .with_faults(faults)
            .map_err(|e| InputError::option("--fault", e.to_string()))?;
        let config = board_config::sensor_config(header.mounting);
        let mut driver = Adxl355::new(&spi, NoDelay, config);
        driver
            .init()
            .and_then(|_| driver.self_test(&SelfTestConfig::default()))
            .map_err(|e| Failure::Other(format!("the replayed ADXL355: {e}")))?;
        let started = |spi: &ReplaySpi, driver: &mut Adxl355<&ReplaySpi, NoDelay>| {
            driver
                .init()
                .and_then(|_| driver.self_test(&SelfTestConfig::default()))
                .map(|_| ())
                .map_err(|e| Failure::Other(format!("the replayed ADXL355: {e}")))?;
            spi.start();
            Ok::<_, Failure>(())
        };
        let floor_spi = ReplaySpi::carbody(&spi).filter(|_| set.has_carbody_head());
        let mut stamps = ReplayStamps(&spi);
        match (&floor_spi, header.carbody) {
            (Some(floor_spi), Some(mounting)) => {
                let config = board_config::sensor_config(mounting);
                let mut floor = Adxl355::new(floor_spi, NoDelay, config);
                started(floor_spi, &mut floor)?;
                spi.start();
                let mut sensor = SensorLoop::with_second_head(driver, CarbodyHead::new(floor));
                while !spi.finished() {
                    sensor.step(&mut reporter, &mut stamps, &mut NoWatchdog, &mut emit);
                    progress.at(u64::from(spi.position()));
                }
                samples = sensor.stats().samples;
            }
            _ => {
                spi.start();
                let mut sensor = SensorLoop::new(driver);
                while !spi.finished() {
                    sensor.step(&mut reporter, &mut stamps, &mut NoWatchdog, &mut emit);
                    progress.at(u64::from(spi.position()));
                }
                samples = sensor.stats().samples;
            }
        }
    }
    // The recording's end is the run's end, as on the QEMU board.
    reporter.finish(&mut emit);
    let status = reporter.status();
    reporter.emit_status(&mut emit);
    let stats = telemetry.stats();
    let frames = telemetry.release();
    let summary = ReplaySummary {
        records: header.records,
        samples,
        frames: stats.frames_sent,
        frame_bytes: frames.len(),
        events: status.events,
        sensor_faults: status.sensor_faults,
    };
    Ok((frames, summary))
}

pub fn run(args: &ReplayArgs) -> Result<(), Failure> {
    let path = &args.recording;
    let line_file = args.on_line.on.line.as_deref();
    let inputs: Vec<&std::path::Path> = std::iter::once(path.as_path()).chain(line_file).collect();
    if let Some(frames) = &args.frames {
        crate::io::output::not_an_input(frames, "--frames", &inputs)?;
    }
    if let Some(out) = &args.board_line {
        crate::io::output::not_an_input(out, "--board-line", &inputs)?;
        let same = |a: &std::path::Path, b: &std::path::Path| {
            a == b
                || std::fs::canonicalize(a)
                    .ok()
                    .is_some_and(|a| std::fs::canonicalize(b).ok() == Some(a))
        };
        if args.frames.as_deref().is_some_and(|f| same(f, out)) {
            return Err(InputError::option(
                "--board-line",
                format!(
                    "{} is --frames too: give the two outputs two files",
                    out.display()
                ),
            )
            .into());
        }
    }
    let board_line = match line_file {
        Some(file) => {
            let network = crate::line::file::Network::read(file)?;
            let text = super::line_args::board_line_text(&args.on_line.run(&network)?);
            let board = BoardLine::parse(&text).map_err(|e| {
                InputError::new(file, None, None, format!("as the board's line: {e}"))
            })?;
            Some((text, board))
        }
        None => None,
    };
    crate::limits::check_input_file(path)?;
    let bytes = std::fs::read(path)
        .map_err(|e| InputError::new(path, None, None, format!("cannot read: {e}")))?;
    let faults = args
        .faults
        .iter()
        .map(|f| {
            parse_fault(f).ok_or_else(|| {
                InputError::option(
                    "--fault",
                    format!("'{f}': expected bus@R+T, stuck@R+N, saturation@R+N or missing@R+N"),
                )
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let line = board_line.as_ref().map(|b| &b.1);
    let (frames, summary) = replay(path, &bytes, &faults, line, args.sensors)?;
    if let Some(out) = &args.frames {
        crate::io::output::write_file(out, |w| w.write_all(&frames))?;
    }
    if let (Some(out), Some((text, _))) = (&args.board_line, &board_line) {
        crate::io::output::write_file(out, |w| w.write_all(text.as_bytes()))?;
    }
    let text = if args.json {
        serde_json::to_string_pretty(&summary).map_err(|e| Failure::Other(format!("JSON: {e}")))?
    } else {
        format!(
            "replayed {} records of {}: {} samples, {} events ({} sensor faults), {} frames, {} bytes",
            summary.records,
            path.display(),
            summary.samples,
            summary.events,
            summary.sensor_faults,
            summary.frames,
            summary.frame_bytes
        )
    };
    crate::io::output::print_stdout(&(text + "\n"))
}
