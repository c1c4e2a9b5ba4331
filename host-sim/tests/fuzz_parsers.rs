//! Fuzz targets for every parser railmon has (issue 18): mutations of a
//! seed corpus of valid inputs (`tests/fuzz-corpus/TARGET/`), each of which
//! must be read, or refused with a one-line error that names its file and
//! line (or its option), never a panic, a hang, an unbounded allocation or a
//! silent acceptance of nonsense where that can be checked. The machinery is
//! in `fuzz/`; docs/validation/fuzzing.md has the targets and findings.
//!
//! Cases per target: `RAILMON_FUZZ_CASES` (defaults keep the whole file to
//! about 20 s in a debug build), e.g.
//! `RAILMON_FUZZ_CASES=100000 cargo test -p railmon-sim --test fuzz_parsers`.
//! Crash inputs found are kept under `tests/fuzz-regressions/TARGET/` and
//! replayed by [`kept_crash_inputs_stay_fixed`].

mod fuzz;

use fuzz::{
    bounded, cases, corpus, csv_line_count, line_count, mutants, one_line, refused_at_its_line,
    refused_naming, regressions, run, Mutant,
};
use proptest::prelude::*;
use railmon_core::messages::frame::{encode_frame, FrameBody, FrameDecoder, MAX_FRAME_LEN};
use railmon_core::monitor::MonitorDesign;
use railmon_core::vehicle::model::{vertical10, ModelKind};
use railmon_core::vehicle::presets::AALRT;
use railmon_firmware::adxl355::{Adxl355, SelfTestConfig};
use railmon_firmware::board::config as board_config;
use railmon_firmware::board::run::{NoWatchdog, Reporter, SensorLoop};
use railmon_firmware::links::speed::SerialSpeed;
use railmon_firmware::replay::args::parse_fault;
use railmon_firmware::replay::recording::{Header, Recording, HEADER_LEN};
use railmon_firmware::replay::spi::{Fault as ReplayFault, NoDelay, ReplaySpi, ReplayStamps};
use railmon_sim::comfort::analyse;
use railmon_sim::comfort::file::AccelerationRecord;
use railmon_sim::error::{Failure, InputError};
use railmon_sim::plant::drive::{parse_stops, Drive};
use railmon_sim::plant::faults::Fault;
use railmon_sim::plant::speed::Speed;
use railmon_sim::ride::ride_csv::RideReader;
use railmon_sim::sensor::faults::InjectedFault;
use railmon_sim::track::{
    generate, SyntheticKind, SyntheticSpec, TrackProfile, MAX_IRREGULARITY_M,
};
use railmon_sim::vehicle::file::VehicleFile;
use railmon_sim::vehicle::{modes, Vehicle, VehicleSource};
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const SOURCE: &str = file!();

/// A CSV file's refusal: one line naming the file, and the line that holds
/// what it quotes. False: not accepted.
fn refused_csv(e: &InputError, path: &Path, bytes: &[u8]) -> bool {
    refused_at_its_line(e, path, Some(csv_line_count(bytes)));
    fuzz::quoted_field_is_on_its_line(e, bytes);
    false
}

/// An option's refusal: one line naming it. False: not accepted.
fn refused_option(e: &InputError, option: &str) -> bool {
    refused_naming(e, option);
    false
}

/// A refusal with no file or option of its own: one line. False.
fn refused_message(message: &str) -> bool {
    one_line(message);
    false
}

/// Whether `text` has a NaN or an infinity where a Debug print shows
/// numbers (a figure that should be finite).
fn has_non_finite(debug: &str) -> bool {
    debug
        .split(|c: char| !c.is_ascii_alphabetic())
        .any(|w| w == "NaN" || w == "inf")
}

// ---------------------------------------------------------------------------
// Vehicle files (TOML) and the models built from them.

const VEHICLE_TOKENS: &[&str] = &[
    "[carbody]",
    "[[bogie]]",
    "[geometry]",
    "mass_kg = ",
    "radius_m = 1e-300",
    "stiffness_n_per_m = 1e300",
    "name = 1",
    "= nan",
    "= inf",
    "= -inf",
    "= 0",
    "= true",
    "= [1, 2]",
    "= { a = 1 }",
    "= 1979-05-27",
    "'''",
    "\"\"\"",
    "x.y.z = 1",
];

fn check_vehicle(m: Mutant) -> bool {
    let len = m.bytes.len();
    bounded(len, move || {
        let path = Path::new("fuzz/car.toml");
        let lines = Some(line_count(&m.bytes));
        let text = match String::from_utf8(m.bytes.clone()) {
            Ok(t) => t,
            // `VehicleFile::read` refuses it on reading; nothing to parse.
            Err(_) => return false,
        };
        let f = match VehicleFile::parse(path, text) {
            Ok(f) => f,
            Err(e) => {
                refused_at_its_line(&e, path, lines);
                assert!(e.line.is_some(), "a TOML error without its line: {e}");
                return false;
            }
        };
        let vehicle = Vehicle {
            name: f.name.clone(),
            params: f.params,
            source: VehicleSource::File(Box::new(f)),
        };
        let mut built = false;
        for kind in ModelKind::ALL {
            match modes::report(&vehicle, kind) {
                Ok(r) => {
                    built = true;
                    let shown = format!("{:?}", (&r.modes, &r.poles));
                    assert!(
                        !has_non_finite(&shown),
                        "{}: modes that are not finite: {shown}",
                        kind.name()
                    );
                }
                Err(Failure::Input(e)) => {
                    refused_at_its_line(&e, path, lines);
                }
                Err(Failure::Other(s)) => panic!(
                    "{}: a vehicle file's values fail as something other than bad input: {s}",
                    kind.name()
                ),
            }
        }
        built
    })
}

// ---------------------------------------------------------------------------
// Track files (CSV, through io::numeric_csv).

/// A CSV file read has a row for each of its data lines: none is lost.
fn rows_are_its_data_lines(bytes: &[u8], rows: usize) {
    if let Some(lines) = fuzz::csv_data_lines(bytes) {
        assert_eq!(rows, lines, "rows read for the data lines of the file");
    }
}

const TRACK_TOKENS: &[&str] = &[
    "distance_m",
    "vertical_m",
    "left_m",
    "right_m",
    "distance_m,vertical_m\n",
    "# key: value\n",
    "#",
    "\"",
    "\"a,b\"",
    ",,",
    "0.1000001",
];

/// The shipped AALRT profiles, and the corpus.
fn track_seeds() -> Vec<(&'static str, Vec<u8>)> {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("data");
    let mut seeds = corpus("track");
    for name in ["aalrt_appendix_g.csv", "aalrt_table_4_1.csv"] {
        seeds.push((name, std::fs::read(data.join(name)).expect("shipped data")));
    }
    seeds
}

fn check_track(m: Mutant) -> bool {
    let len = m.bytes.len();
    bounded(len, move || {
        let path = Path::new("fuzz/track.csv");
        match TrackProfile::parse(path, &m.bytes) {
            Ok(p) => {
                p.validate().expect("a track read is a valid profile");
                rows_are_its_data_lines(&m.bytes, p.distance_m.len());
                for (k, v) in &p.metadata {
                    one_line(&format!("{k}: {v}"));
                }
                // What railmon writes of it reads back the same.
                let again = TrackProfile::parse(path, p.to_csv().as_bytes())
                    .unwrap_or_else(|e| panic!("the track as written does not read back: {e}"));
                assert_eq!(
                    (
                        &again.distance_m,
                        &again.vertical_m,
                        &again.left_m,
                        &again.right_m
                    ),
                    (&p.distance_m, &p.vertical_m, &p.left_m, &p.right_m),
                    "the track as written reads back different"
                );
                for x in [p.distance_m[0], p.length_m() / 3.0, f64::MAX] {
                    let h = p.height_at(x);
                    assert!(h.is_finite() && h.abs() <= MAX_IRREGULARITY_M, "{h} at {x}");
                    assert!(p.slope_at(x).is_finite(), "slope at {x}");
                }
                true
            }
            Err(e) => refused_csv(&e, path, &m.bytes),
        }
    })
}

// ---------------------------------------------------------------------------
// Speed profiles (CSV, read from a file).

const SPEED_TOKENS: &[&str] = &["distance_m", "speed_kmh", "200", "200.0000001", "0", "-40"];

fn check_speed(m: Mutant) -> bool {
    let len = m.bytes.len();
    bounded(len, move || {
        let dir = tempfile::tempdir().expect("a temporary directory");
        let path = dir.path().join("speed.csv");
        std::fs::write(&path, &m.bytes).expect("writes the input");
        match Speed::read_profile(&path) {
            Ok(Speed::Profile {
                distance_m,
                speed_m_s,
            }) => {
                assert!(!distance_m.is_empty() && distance_m.len() == speed_m_s.len());
                rows_are_its_data_lines(&m.bytes, distance_m.len());
                assert!(distance_m.windows(2).all(|w| w[0] < w[1]));
                assert!(distance_m.iter().all(|d| d.is_finite()));
                // (A tram's speeds: positive, and not that of a plane.)
                assert!(speed_m_s.iter().all(|v| *v > 0.0 && *v <= 1000.0 / 3.6));
                let s = Speed::Profile {
                    distance_m: distance_m.clone(),
                    speed_m_s,
                };
                for x in [distance_m[0] - 1.0, distance_m[distance_m.len() / 2], 1e300] {
                    assert!(s.at(x) > 0.0 && s.advance(x, 1e-3).is_finite(), "at {x}");
                }
                true
            }
            Ok(other) => panic!("a profile read as {other:?}"),
            Err(e) => refused_csv(&e, &path, &m.bytes),
        }
    })
}

// ---------------------------------------------------------------------------
// Acceleration files (CSV) and the comfort evaluation of them.

const ACCELERATION_TOKENS: &[&str] = &[
    "time_s",
    "ax_m_s2",
    "ay_m_s2",
    "az_m_s2",
    "az_g",
    "10000",
    "10000.000001",
    "0.0051",
];

fn check_acceleration(m: Mutant) -> bool {
    let len = m.bytes.len();
    bounded(len, move || {
        let path = Path::new("fuzz/acc.csv");
        let record = match AccelerationRecord::parse(path, &m.bytes) {
            Ok(r) => r,
            Err(e) => return refused_csv(&e, path, &m.bytes),
        };
        rows_are_its_data_lines(&m.bytes, record.len());
        let fs = match record.sample_rate(path, None) {
            Ok(fs) => fs,
            Err(e) => return refused_csv(&e, path, &m.bytes),
        };
        assert!(fs.is_finite() && fs > 0.0, "sample rate {fs}");
        let [x, y, z] = &record.acc;
        match analyse([x, y, z], fs) {
            Ok(a) => {
                let shown = format!("{a:?}");
                assert!(!has_non_finite(&shown), "figures not finite: {shown}");
                true
            }
            Err(e) => refused_message(&e.to_string()),
        }
    })
}

// ---------------------------------------------------------------------------
// Command-line specs: --synthetic, --fault, --sensor-fault, --stops,
// replay --fault.

const SPEC_TOKENS: &[&str] = &[
    "sine",
    "joints",
    "dip",
    "hump",
    "fra",
    "german",
    "low",
    "high",
    ":",
    ",",
    "=",
    "@",
    "+",
    "length=",
    "track_length=",
    "spacing=",
    "seed=",
    "wavelength=",
    "amplitude=",
    "phase=",
    "rail_length=",
    "depth=",
    "height=",
    "at=",
    "class=",
    "level=",
    "min_wavelength=",
    "max_wavelength=",
    "primary",
    "secondary",
    "primary_longitudinal",
    "spring",
    "damper",
    ".1",
    ".2",
    ".4",
    ".5",
    "=0",
    "=10",
    "stuck",
    "saturation",
    "missing",
    "nan",
    "bus",
    "bias",
    "speed",
    "\n",
];

fn text_of(m: &Mutant) -> String {
    // Command-line arguments reach the parsers as text (clap refuses
    // arguments that are not UTF-8).
    m.text()
}

fn check_synthetic(m: Mutant) -> bool {
    let len = m.bytes.len();
    bounded(len, move || {
        let text = text_of(&m);
        let spec = match SyntheticSpec::parse(&text) {
            Ok(s) => s,
            Err(e) => return refused_option(&e, "--synthetic"),
        };
        let canonical = spec.to_string();
        let again = SyntheticSpec::parse(&canonical)
            .unwrap_or_else(|e| panic!("the canonical text {canonical} does not parse: {e}"));
        assert_eq!(again, spec, "{canonical} parses to another spec");
        // Generate the small ones (a random profile's FFT is sized by its
        // longest wave, up to 2^22 points: bounded, but slow in debug).
        let fft = match spec.kind {
            SyntheticKind::Random {
                max_wavelength_m, ..
            } => 32.0 * max_wavelength_m / spec.spacing_m,
            _ => 0.0,
        };
        if spec.points() <= 1 << 14 && fft <= (1 << 16) as f64 {
            let p = generate(&spec);
            p.validate().unwrap_or_else(|e| {
                panic!("{canonical} generates a profile that is not valid: {e}")
            });
        }
        true
    })
}

fn check_fault(m: Mutant) -> bool {
    let len = m.bytes.len();
    bounded(len, move || {
        let texts: Vec<String> = text_of(&m).split('\n').map(str::to_owned).collect();
        let faults = match Fault::parse_all(&texts) {
            Ok(f) => f,
            Err(e) => return refused_option(&e, "--fault"),
        };
        let mut model = vertical10(&AALRT.params).expect("the AALRT vertical10");
        for (i, f) in faults.iter().enumerate() {
            assert!((0.0..=10.0).contains(&f.scale), "scale {}", f.scale);
            assert!(
                faults[..i]
                    .iter()
                    .all(|g| (g.kind, g.part, g.index) != (f.kind, f.part, f.index)),
                "{} given twice",
                f.name
            );
            if let Err(e) = f.apply(&mut model) {
                refused_naming(&e, "--fault");
            }
        }
        true
    })
}

fn check_sensor_fault(m: Mutant) -> bool {
    let len = m.bytes.len();
    bounded(len, move || match InjectedFault::parse(&text_of(&m)) {
        Ok(f) => {
            assert!(f.start_s.is_finite() && f.start_s >= 0.0, "{f:?}");
            assert!(f.duration_s.is_finite() && f.duration_s > 0.0, "{f:?}");
            // Within the longest ride (a day), it happens at its start.
            assert!(f.start_s > 86_400.0 || f.active(f.start_s), "{f:?}");
            true
        }
        Err(e) => refused_option(&e, "--sensor-fault"),
    })
}

fn check_stops(m: Mutant) -> bool {
    let len = m.bytes.len();
    bounded(len, move || match parse_stops(&text_of(&m)) {
        Ok(s) => {
            assert!(s.every_m.is_finite() && s.every_m > 50.0, "{s:?}");
            assert!((0.0..=600.0).contains(&s.dwell_s), "{s:?}");
            assert!((0.1..=3.0).contains(&s.accel_m_s2), "{s:?}");
            // A tram at 70 km/h with these stops: a bounded, finite drive
            // (where the ride takes them: stops farther apart than
            // starting plus braking).
            let mut drive = Drive::new(70.0 / 3.6, Some(s));
            assert!(drive.duration_bound_s(2000.0).is_finite(), "{s:?}");
            if s.every_m < 2.0 * drive.braking_m(s.accel_m_s2) {
                return true;
            }
            // (120 s at the monitor's 1 kHz: past the first stop.)
            for k in 0..120_000 {
                let a = drive.step(k, 1e-3);
                assert!(a.is_finite() && drive.speed_m_s.is_finite(), "{s:?} at {k}");
                assert!(
                    (0.0..=70.0 / 3.6).contains(&drive.speed_m_s),
                    "{s:?}: speed {} m/s at step {k}, {} m",
                    drive.speed_m_s,
                    drive.run_m
                );
            }
            true
        }
        Err(e) => refused_option(&e, "--stops"),
    })
}

/// A small recording the board replays (1000 Hz, ±8 g).
fn board_recording() -> Vec<u8> {
    std::fs::read(fuzz::tests_dir("fuzz-corpus").join("recording/fra5-60kmh-51.rmrec"))
        .expect("the corpus recording")
}

fn check_replay_fault(m: Mutant) -> bool {
    let len = m.bytes.len();
    bounded(len, move || {
        let text = text_of(&m);
        let faults: Option<Vec<ReplayFault>> = text.split('\n').map(parse_fault).collect();
        let Some(faults) = faults else {
            return false;
        };
        let bytes = board_recording();
        let recording = Recording::parse(&bytes).expect("the corpus recording");
        // Too many faults, or one outside the recording, are refused.
        let spi = match ReplaySpi::new(recording).with_faults(&faults) {
            Ok(spi) => spi,
            Err(e) => return refused_message(&e.to_string()),
        };
        // The board's loop on the faulty sensor, as `railmon replay --fault`
        // runs it (with the design computed once).
        let config = board_config::sensor_config(recording.header().mounting);
        let mut driver = Adxl355::new(&spi, NoDelay, config);
        if let Err(e) = driver
            .init()
            .and_then(|_| driver.self_test(&SelfTestConfig::default()))
        {
            // A sensor that fails from the start: the replay says so.
            one_line(&e.to_string());
            return false;
        }
        spi.start();
        let mut reporter = Reporter::new(design()).expect("the board's monitor");
        let mut sensor = SensorLoop::new(driver);
        let mut stamps = ReplayStamps(&spi);
        let bound = 100 * (recording.len() as usize + 10);
        for step in 0.. {
            if spi.finished() {
                break;
            }
            assert!(step < bound, "{text:?}: the replay does not end");
            sensor.step(&mut reporter, &mut stamps, &mut NoWatchdog, &mut |_| {});
        }
        assert!(sensor.stats().samples <= recording.len());
        true
    })
}

// ---------------------------------------------------------------------------
// Exported models, read by `railmon rerun` (through the binary: the reader
// is inside cli/rerun.rs).

const EXPORT_FILES: [&str; 4] = ["model.json", "Ad.csv", "Bd.csv", "inputs.csv"];

const EXPORT_TOKENS: &[&str] = &[
    "\"states\"",
    "\"inputs\"",
    "\"x0\"",
    "[]",
    "null",
    "\"a\"",
    "[0.0]",
    "1e400",
    "time_s",
];

/// Runs `railmon ARGS`, killed after [`fuzz::CASE_LIMIT`]: status code
/// (None: killed by a signal), stdout, stderr.
fn railmon(args: &[&std::ffi::OsStr]) -> (Option<i32>, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_railmon"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("railmon starts");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("waits").is_some() {
            break;
        }
        if start.elapsed() > fuzz::CASE_LIMIT {
            let _ = child.kill();
            panic!(
                "railmon {args:?}: no exit in {:?}: a hang",
                fuzz::CASE_LIMIT
            );
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let out = child.wait_with_output().expect("its output");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The exported model with one of its files replaced by the mutant (the
/// seed's name says which).
fn export_with(m: &Mutant) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("a temporary directory");
    for name in EXPORT_FILES {
        let bytes = if m.seed == name {
            m.bytes.clone()
        } else {
            std::fs::read(
                fuzz::tests_dir("fuzz-corpus")
                    .join("model-export")
                    .join(name),
            )
            .expect("the exported model")
        };
        std::fs::write(dir.path().join(name), bytes).expect("writes the model");
    }
    dir
}

fn check_export(m: Mutant) -> bool {
    let dir = export_with(&m);
    let (code, stdout, stderr) = railmon(&[
        "rerun".as_ref(),
        "--model".as_ref(),
        dir.path().as_os_str(),
        "--repeat".as_ref(),
        "1".as_ref(),
        "--json".as_ref(),
    ]);
    assert!(!stderr.contains("panicked"), "a panic: {stderr}");
    match code {
        Some(0) => {
            let v: serde_json::Value = serde_json::from_str(stdout.trim())
                .unwrap_or_else(|e| panic!("exit 0 without its JSON line ({e}): {stdout}"));
            assert!(v["steps"].as_u64().is_some_and(|s| s > 0), "{stdout}");
            true
        }
        Some(2) => {
            let line = one_line(stderr.trim_end());
            assert!(
                EXPORT_FILES.iter().any(|f| line.contains(f)) || line.contains("--"),
                "names neither a model file nor an option: {line}"
            );
            false
        }
        other => panic!("exit {other:?}: {stderr}"),
    }
}

// ---------------------------------------------------------------------------
// Sensor recordings (binary), and the board's loop over them.

/// The board's monitor design, computed once for every case.
fn design() -> &'static MonitorDesign {
    static DESIGN: OnceLock<MonitorDesign> = OnceLock::new();
    DESIGN.get_or_init(|| {
        MonitorDesign::new(&board_config::monitor_config()).expect("the board's design")
    })
}

/// A mutant whose header's record count is set to what its length holds,
/// now and then, so that the records themselves are reached.
fn recording_mutants() -> impl Strategy<Value = Mutant> {
    (mutants(corpus("recording"), &[]), any::<bool>()).prop_map(|(mut m, fix)| {
        if let (true, Ok((_, header_len, record_len))) = (fix, Header::decode(&m.bytes)) {
            let n = m.bytes.len().saturating_sub(header_len) / record_len;
            m.bytes.truncate(header_len + n * record_len);
            m.bytes[20..24].copy_from_slice(&(n as u32).to_le_bytes());
        }
        m
    })
}

fn check_recording(m: Mutant) -> bool {
    let len = m.bytes.len();
    let design = design();
    bounded(len, move || {
        let recording = match Recording::parse(&m.bytes) {
            Ok(r) => r,
            Err(e) => return refused_message(&e.to_string()),
        };
        let header = *recording.header();
        // The header is what it says (its lengths may be a later version's).
        let encoded = header.encode();
        assert_eq!(encoded[..10], m.bytes[..10], "the header");
        assert_eq!(encoded[14..], m.bytes[14..HEADER_LEN], "the header");
        assert_eq!(recording.iter().count(), recording.len() as usize);
        if board_config::check_recording(&header).is_err() {
            return true;
        }
        // The board's loop, as `railmon replay` runs it.
        let mut reporter = Reporter::new(design).expect("the board's monitor");
        let mut frames = 0usize;
        let mut emit = |body: &FrameBody| {
            let mut buf = [0u8; MAX_FRAME_LEN];
            encode_frame(0, Some(1), body, &mut buf)
                .unwrap_or_else(|e| panic!("a frame of {body:?} does not encode: {e}"));
            frames += 1;
        };
        for record in recording.iter() {
            let sample = record.sample(&header);
            assert!(
                sample.accel_m_s2.iter().all(|a| a.is_finite()),
                "{sample:?}"
            );
            reporter.push(&sample, &mut emit);
        }
        assert_eq!(reporter.status().samples, recording.len());
        true
    })
}

// ---------------------------------------------------------------------------
// Telemetry frames (COBS, CRC-32), as `railmon decode` reads them.

/// CRC-32/ISO-HDLC, bit by bit (the frames' CRC).
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// COBS-encodes `raw` (no delimiter).
fn cobs_encode(raw: &[u8]) -> Vec<u8> {
    let mut out = vec![0];
    let mut code_at = 0;
    for &b in raw {
        if b != 0 {
            out.push(b);
        }
        if b == 0 || out.len() - code_at == 255 {
            out[code_at] = (out.len() - code_at) as u8;
            code_at = out.len();
            out.push(0);
        }
    }
    out[code_at] = (out.len() - code_at) as u8;
    out
}

/// COBS-decodes one frame's bytes; `None` if they are not valid COBS.
fn cobs_decode(stuffed: &[u8]) -> Option<Vec<u8>> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < stuffed.len() {
        let code = stuffed[i] as usize;
        if code == 0 || i + code > stuffed.len() {
            return None;
        }
        out.extend_from_slice(&stuffed[i + 1..i + code]);
        i += code;
        if code < 255 && i < stuffed.len() {
            out.push(0);
        }
    }
    Some(out)
}

/// The raw (un-stuffed) frames of the corpus streams, each a seed.
fn raw_frames() -> Vec<(&'static str, Vec<u8>)> {
    corpus("frames")
        .into_iter()
        .flat_map(|(name, stream)| {
            stream
                .split(|&b| b == 0)
                .filter(|c| !c.is_empty())
                .map(|c| (name, cobs_decode(c).expect("corpus frames are valid COBS")))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// A raw frame mutated, its CRC made good again (or not), stuffed and put
/// between two good frames.
fn body_mutants() -> impl Strategy<Value = Mutant> {
    let good = corpus("frames")[0].1.clone();
    let first = good.iter().position(|&b| b == 0).expect("a delimiter") + 1;
    (mutants(raw_frames(), &[]), any::<bool>()).prop_map(move |(mut m, fix_crc)| {
        if fix_crc && m.bytes.len() > 4 {
            let n = m.bytes.len() - 4;
            let crc = crc32(&m.bytes[..n]);
            m.bytes[n..].copy_from_slice(&crc.to_le_bytes());
        }
        let mut stream = good[..first].to_vec();
        stream.extend(cobs_encode(&m.bytes));
        stream.push(0);
        stream.extend_from_slice(&good[..first]);
        m.bytes = stream;
        m
    })
}

fn check_frames(m: Mutant) -> bool {
    let len = m.bytes.len();
    bounded(len, move || {
        let mut decoder = FrameDecoder::new();
        let results: Vec<_> = decoder.feed(&m.bytes).collect();
        let stats = decoder.finish();
        // One result per delimited frame, in order.
        let mut chunks: Vec<&[u8]> = m.bytes.split(|&b| b == 0).collect();
        let pending = chunks.pop().is_some_and(|c| !c.is_empty());
        let frames: Vec<&[u8]> = chunks.into_iter().filter(|c| !c.is_empty()).collect();
        assert_eq!(results.len(), frames.len(), "a result per frame");
        let counted = stats.good + stats.corrupted + stats.truncated;
        assert_eq!(counted as usize, frames.len() + usize::from(pending));
        let mut good = 0;
        for (result, stuffed) in results.iter().zip(&frames) {
            let Ok(frame) = result else { continue };
            good += 1;
            // A frame accepted encodes again, to a frame that decodes to
            // the same fields (its bytes may differ: postcard reads an
            // overlong varint, which only a CRC-computing writer can send).
            let mut buf = [0u8; MAX_FRAME_LEN];
            let again = encode_frame(
                frame.header.counter,
                frame.header.board,
                &frame.body,
                &mut buf,
            )
            .expect("an accepted frame encodes");
            let mut twice = FrameDecoder::new();
            let back: Vec<_> = twice.feed(again).collect();
            assert!(
                matches!(&back[..], [Ok(f)] if f.header == frame.header && format!("{f:?}") == format!("{frame:?}")),
                "{frame:?} (from {stuffed:?}) encodes to {back:?}"
            );
            let line = one_line(&railmon_sim::cli::decode::json_line(frame));
            let v: serde_json::Value = serde_json::from_str(&line).expect("a JSON line");
            assert!(v["kind"].is_string(), "{line}");
        }
        assert_eq!(good, stats.good);
        // `railmon decode`'s reader agrees.
        let dir = tempfile::tempdir().expect("a temporary directory");
        let path = dir.path().join("frames.bin");
        std::fs::write(&path, &m.bytes).expect("writes the frames");
        let mut out = Vec::new();
        let from_file =
            railmon_sim::cli::decode::decode_file(&path, &mut out).expect("decodes the file");
        assert_eq!(from_file, stats);
        assert_eq!(
            line_count(&out) - usize::from(out.is_empty()),
            good as usize
        );
        // Accepted: every frame in it was good.
        stats.good as usize == frames.len() && !pending
    })
}

// ---------------------------------------------------------------------------
// Measured ride files (`railmon analyse`), read line by line.

const RIDE_TOKENS: &[&str] = &[
    "time_s",
    "ax_m_s2",
    "speed_km_h",
    "lat_deg",
    "lon_deg",
    "# sample_rate_hz: ",
    "# mounting: ",
    "-z,+z,+z",
    "# vehicle: ",
    "# sensor: ",
    ",,",
    "151",
];

fn check_ride(m: Mutant) -> bool {
    let len = m.bytes.len();
    bounded(len, move || {
        let path = Path::new("fuzz/ride.csv");
        let lines = line_count(&m.bytes);
        let input = Box::new(std::io::Cursor::new(m.bytes.clone()));
        let mut reader = match RideReader::new(path, input) {
            Ok(r) => r,
            Err(e) => {
                refused_at_its_line(&e, path, Some(lines));
                return false;
            }
        };
        let mut last: Option<f64> = None;
        loop {
            match reader.next_row() {
                Ok(None) => return true,
                Ok(Some(row)) => {
                    assert!(row.line <= lines, "{row:?}");
                    assert!(row.time_s.is_finite(), "{row:?}");
                    assert!(
                        last.is_none_or(|t| row.time_s > t),
                        "{row:?} after {last:?}"
                    );
                    last = Some(row.time_s);
                    assert!(row.accel_m_s2.iter().all(|a| a.abs() <= 1e4), "{row:?}");
                    assert!(
                        row.speed_km_h.is_none_or(|v| (0.0..=150.0).contains(&v)),
                        "{row:?}"
                    );
                }
                Err(e) => {
                    refused_at_its_line(&e.error, path, Some(lines));
                    if e.malformed {
                        // What `railmon analyse` asks next of a file cut short.
                        if let Err(e) = reader.rest_is_corrupt() {
                            refused_at_its_line(&e, path, Some(lines));
                        }
                    }
                    return false;
                }
            }
        }
    })
}

// ---------------------------------------------------------------------------
// The TCMS speed message on the board's serial line.

/// What a line (`$` to its `\n`, excluded) means by the documented format:
/// `$RMSPD,<speed>,<A|V>*<hex hex>`, an optional `\r`, the speed 1 to 3
/// digits and optionally `.` and 1 to 3 more, the checksum the XOR between
/// `$` and `*`, at most 32 bytes with the `\n`, at most 100 m/s.
fn speed_line_oracle(line: &[u8]) -> Option<(u32, bool)> {
    if line.len() + 1 > 32 {
        return None; // `$` to `\n`, the `\r` and the `\n` counted
    }
    let line = line.strip_suffix(b"\r").unwrap_or(line);
    let body = line.strip_prefix(b"$")?;
    let (body, sum) = (
        body.get(..body.len().checked_sub(3)?)?,
        &body[body.len() - 3..],
    );
    let hex = std::str::from_utf8(sum.strip_prefix(b"*")?).ok()?;
    if !hex.bytes().all(|b| b.is_ascii_hexdigit())
        || u8::from_str_radix(hex, 16).ok()? != body.iter().fold(0, |a, b| a ^ b)
    {
        return None;
    }
    let text = std::str::from_utf8(body.strip_prefix(b"RMSPD,")?).ok()?;
    let (speed, status) = text.split_once(',')?;
    let valid = match status {
        "A" => true,
        "V" => false,
        _ => return None,
    };
    let (whole, frac) = speed.split_once('.').unwrap_or((speed, "0"));
    let digits = |s: &str, n: std::ops::RangeInclusive<usize>| {
        n.contains(&s.len()) && s.bytes().all(|b| b.is_ascii_digit())
    };
    if !digits(whole, 1..=3) || !digits(frac, 1..=3) {
        return None;
    }
    let mm_s = whole.parse::<u32>().ok()? * 1000 + format!("{frac:0<3}").parse::<u32>().ok()?;
    (mm_s <= 100_000).then_some((mm_s, valid))
}

fn check_speed_message(m: Mutant) -> bool {
    let len = m.bytes.len();
    bounded(len, move || {
        let mut parser = SerialSpeed::new(500);
        let mut good = 0;
        for (i, &b) in m.bytes.iter().enumerate() {
            let Some(result) = parser.push(b, i as u64) else {
                continue;
            };
            // The line this `\n` ends: from the last `$` before it.
            let start = m.bytes[..i]
                .iter()
                .rposition(|&c| c == b'$')
                .expect("a line starts at $");
            let expected = speed_line_oracle(&m.bytes[start..i]);
            let got = result.as_ref().ok().map(|msg| (msg.speed_mm_s, msg.valid));
            assert_eq!(
                got,
                expected,
                "line {:?}: {result:?}",
                m.bytes[start..i].escape_ascii().to_string()
            );
            if let Err(e) = result {
                one_line(&e.to_string());
            } else {
                good += 1;
            }
        }
        let stats = parser.stats();
        assert_eq!(stats.good, good);
        good > 0
    })
}

// ---------------------------------------------------------------------------
// The targets: one test each, named as the rule it checks, with its default
// number of cases (`RAILMON_FUZZ_CASES` overrides them all).

/// `#[test] fn NAME` running `check` on `cases` values of `strategy`, under
/// the target's name (`--nocapture` prints its count and time).
macro_rules! fuzz_targets {
    ($($(#[doc = $doc:literal])* $name:ident: $target:literal, $cases:literal, $strategy:expr, $check:ident;)*) => {
        $(
            $(#[doc = $doc])*
            #[test]
            fn $name() {
                run(SOURCE, $target, cases($cases), $strategy, $check);
            }
        )*
    };
}

fuzz_targets! {
    /// Vehicle files: parsed, or refused at their line; the modes of every
    /// model of what parses are finite, or the value at fault is named.
    every_vehicle_file_mutation_is_parsed_or_refused_with_its_line:
        "vehicle", 1000, mutants(corpus("vehicle"), VEHICLE_TOKENS), check_vehicle;
    /// Track files: a valid profile that writes and reads back the same,
    /// every data line a row, or refused at the line that holds the fault.
    every_track_file_mutation_is_parsed_or_refused_with_its_line:
        "track", 1500, mutants(track_seeds(), TRACK_TOKENS), check_track;
    /// Speed profiles: speeds positive, distances increasing, every data
    /// line a row, or refused at its line.
    every_speed_profile_mutation_is_read_or_refused_with_its_line:
        "speed", 1000, mutants(corpus("speed"), SPEED_TOKENS), check_speed;
    /// Acceleration files: read and evaluated to finite figures, or refused
    /// at their line (or as too short, on one line).
    every_acceleration_file_mutation_is_evaluated_or_refused_with_its_line:
        "acceleration", 800, mutants(corpus("acceleration"), ACCELERATION_TOKENS), check_acceleration;
    /// `--synthetic`: a spec whose canonical text parses back to it and
    /// generates a valid profile, or refused naming the option.
    every_synthetic_spec_mutation_is_parsed_or_refused_naming_the_option:
        "synthetic", 1500, mutants(corpus("synthetic"), SPEC_TOKENS), check_synthetic;
    /// `--fault` (one a line): scales in [0, 10], each element once, or
    /// refused naming the option.
    every_fault_mutation_is_parsed_or_refused_naming_the_option:
        "fault", 1500, mutants(corpus("fault"), SPEC_TOKENS), check_fault;
    /// `--sensor-fault`: a finite start and a positive duration, or refused
    /// naming the option.
    every_sensor_fault_mutation_is_parsed_or_refused_naming_the_option:
        "sensor-fault", 1500, mutants(corpus("sensor-fault"), SPEC_TOKENS), check_sensor_fault;
    /// `--stops`: in range, and a drive through them that stays finite and
    /// under the cruise, or refused naming the option.
    every_stops_mutation_is_parsed_or_refused_naming_the_option:
        "stops", 1000, mutants(corpus("stops"), SPEC_TOKENS), check_stops;
    /// `replay --fault` (one a line): the board's loop runs them to the end
    /// of the recording, or they are refused on one line.
    every_replay_fault_mutation_is_parsed_and_replayed_or_refused:
        "replay-fault", 1000, mutants(corpus("replay-fault"), SPEC_TOKENS), check_replay_fault;
    /// Exported models: `railmon rerun` exits 0 with its JSON, or 2 with one
    /// line naming the file or option; never a panic or a hang.
    every_model_export_mutation_is_rerun_or_refused_with_exit_2:
        "model-export", 1000, mutants(corpus("model-export"), EXPORT_TOKENS), check_export;
    /// Recordings: refused on one line, or every record decodes and the
    /// board's loop runs them, its frames encodable.
    every_recording_mutation_is_replayed_or_refused:
        "recording", 1500, recording_mutants(), check_recording;
    /// Frame streams: one result per frame, the counts add up, every good
    /// frame re-encodes to itself and prints as one JSON line; `railmon
    /// decode`'s reader agrees.
    every_frame_stream_mutation_is_decoded_or_counted_as_bad:
        "frames", 1000, mutants(corpus("frames"), &[]), check_frames;
    /// As the streams, with the mutated frame's CRC made good again, so that
    /// the header and body decoding is reached.
    every_frame_mutation_with_a_good_crc_is_decoded_exactly_or_counted_as_bad:
        "frame-bodies", 1000, body_mutants(), check_frames;
    /// Measured ride files: every row read is in order and in range, or the
    /// first bad one is refused at its line (a file cut short asked no more
    /// than its tail).
    every_ride_file_mutation_is_read_or_refused_with_its_line:
        "ride", 1000, mutants(corpus("ride"), RIDE_TOKENS), check_ride;
    /// The TCMS speed message: a line's speed is believed exactly when the
    /// line is one by the documented format, checksum and length.
    every_speed_message_mutation_is_believed_only_as_documented:
        "speed-message", 1500, mutants(corpus("speed-message"), SPEC_TOKENS), check_speed_message;
}

// ---------------------------------------------------------------------------
// Findings, one test each.

/// Found by fuzzing, fixed (lines are read 4 KiB at most): a ride
/// file is "read line by line, so memory does not grow with the file", but
/// a line without its `\n` is read whole first: a 16 MiB one takes a
/// 16 MiB buffer, a corrupt multi-GB file with no newline all of memory
/// (a row is under 200 bytes; a cap of a few KiB would refuse it at its
/// line).
#[test]
fn a_ride_line_longer_than_any_row_is_refused_before_it_fills_memory() {
    let mut bytes = corpus("ride")[0].1.clone();
    bytes.extend(std::iter::repeat_n(b'7', 16 << 20));
    let (_, largest) = fuzz::largest_allocation(|| {
        let mut r = RideReader::new(Path::new("r.csv"), Box::new(std::io::Cursor::new(bytes)))
            .expect("the header");
        while let Ok(Some(_)) = r.next_row() {}
    });
    assert!(
        largest < 1 << 20,
        "one allocation of {largest} bytes for a line"
    );
}

/// The rows of an exported model a rerun reads: the corpus export with
/// `file` replaced by `text`.
fn rerun_with(file: &'static str, text: &str) -> (Option<i32>, String, String) {
    let m = Mutant {
        seed: file,
        edits: Vec::new(),
        bytes: text.as_bytes().to_vec(),
    };
    let dir = export_with(&m);
    railmon(&[
        "rerun".as_ref(),
        "--model".as_ref(),
        dir.path().as_os_str(),
        "--repeat".as_ref(),
        "1".as_ref(),
        "--json".as_ref(),
    ])
}

fn corpus_text(target: &str, name: &str) -> String {
    std::fs::read_to_string(fuzz::tests_dir("fuzz-corpus").join(target).join(name))
        .expect("the corpus file")
}

/// Found by fuzzing, fixed (the header must be the export's): `rerun` skipped
/// inputs.csv's first line unread, so a file without its header loses its
/// first step and exits 0 (41 rows, 40 steps).
#[test]
fn a_model_export_whose_inputs_have_no_header_is_refused() {
    let inputs = corpus_text("model-export", "inputs.csv");
    let rows = inputs.split_once('\n').expect("a header").1;
    let (code, _, stderr) = rerun_with("inputs.csv", rows);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("inputs.csv:1"), "{stderr}");
}

/// Found by fuzzing, fixed: model.json's `x0` dropped what is
/// not a number, so `[0, "zero", 0, ...]` with one number more passes as
/// the start state, shifted, and exits 0.
#[test]
fn a_model_export_whose_x0_holds_a_non_number_is_refused() {
    let mut info: serde_json::Value =
        serde_json::from_str(&corpus_text("model-export", "model.json")).expect("JSON");
    let x0 = info["x0"].as_array_mut().expect("x0");
    x0[2] = serde_json::json!("zero");
    x0.push(serde_json::json!(0.5));
    let (code, _, stderr) = rerun_with("model.json", &info.to_string());
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("x0"), "{stderr}");
}

/// Found by fuzzing, fixed: the `states` and `inputs` lists
/// are only counted, so names that are numbers or null pass (and `--out`
/// then writes a header with fewer names than columns).
#[test]
fn a_model_export_whose_names_are_not_text_is_refused() {
    let mut info: serde_json::Value =
        serde_json::from_str(&corpus_text("model-export", "model.json")).expect("JSON");
    info["states"][0] = serde_json::json!(5);
    info["inputs"][3] = serde_json::Value::Null;
    let (code, _, stderr) = rerun_with("model.json", &info.to_string());
    assert_eq!(code, Some(2), "{stderr}");
}

// ---------------------------------------------------------------------------
// The corpus and the kept crash inputs.

/// Every seed is valid, so the mutations start from real inputs.
#[test]
fn every_seed_is_a_valid_input() {
    let path = Path::new("seed");
    for (name, b) in corpus("vehicle") {
        VehicleFile::parse(path, String::from_utf8(b).unwrap()).expect(name);
    }
    for (name, b) in track_seeds() {
        TrackProfile::parse(path, &b).expect(name);
    }
    for (name, b) in corpus("acceleration") {
        AccelerationRecord::parse(path, &b)
            .and_then(|r| r.sample_rate(path, None))
            .expect(name);
    }
    let dir = tempfile::tempdir().unwrap();
    for (name, b) in corpus("speed") {
        let p = dir.path().join(name);
        std::fs::write(&p, b).unwrap();
        Speed::read_profile(&p).expect(name);
    }
    let text = |b: Vec<u8>| String::from_utf8(b).unwrap();
    for (name, b) in corpus("synthetic") {
        SyntheticSpec::parse(&text(b)).expect(name);
    }
    for (name, b) in corpus("fault") {
        let list: Vec<String> = text(b).split('\n').map(str::to_owned).collect();
        Fault::parse_all(&list).expect(name);
    }
    for (name, b) in corpus("sensor-fault") {
        for line in text(b).split('\n') {
            InjectedFault::parse(line).expect(name);
        }
    }
    for (name, b) in corpus("stops") {
        parse_stops(&text(b)).expect(name);
    }
    for (name, b) in corpus("replay-fault") {
        for line in text(b).split('\n') {
            parse_fault(line).expect(name);
        }
    }
    for (name, b) in corpus("recording") {
        Recording::parse(&b).expect(name);
    }
    for (name, b) in corpus("frames") {
        let mut d = FrameDecoder::new();
        assert!(d.feed(&b).all(|r| r.is_ok()), "{name}");
        assert_eq!(d.finish().corrupted, 0, "{name}");
    }
    let export = corpus("model-export");
    assert_eq!(
        export.len(),
        EXPORT_FILES.len(),
        "the four files of an export"
    );
    let m = fuzz::as_is(export).remove(0);
    let (code, _, stderr) = railmon(&[
        "rerun".as_ref(),
        "--model".as_ref(),
        export_with(&m).path().as_os_str(),
        "--repeat".as_ref(),
        "1".as_ref(),
    ]);
    assert_eq!(code, Some(0), "{stderr}");
}

/// Each target's kept crash inputs (`tests/fuzz-regressions/TARGET/`),
/// through the target's own checks.
#[test]
fn kept_crash_inputs_stay_fixed() {
    type Check = fn(Mutant) -> bool;
    let mut targets: Vec<(String, Check)> = [
        ("vehicle", check_vehicle as Check),
        ("track", check_track),
        ("speed", check_speed),
        ("acceleration", check_acceleration),
        ("synthetic", check_synthetic),
        ("fault", check_fault),
        ("sensor-fault", check_sensor_fault),
        ("stops", check_stops),
        ("replay-fault", check_replay_fault),
        ("recording", check_recording),
        ("frames", check_frames),
        ("ride", check_ride),
        ("speed-message", check_speed_message),
    ]
    .map(|(t, c)| (t.to_owned(), c))
    .into();
    // An export's kept input is one of its files: model-export/FILE/NAME.
    targets.extend(EXPORT_FILES.map(|f| (format!("model-export/{f}"), check_export as Check)));
    let mut kept = 0;
    for (target, check) in targets {
        for mut m in fuzz::as_is(regressions(&target)) {
            let name = format!("{target}/{}", m.seed);
            if let Some((_, file)) = target.split_once('/') {
                m.seed = EXPORT_FILES
                    .into_iter()
                    .find(|f| *f == file)
                    .expect("a file");
            }
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| check(m)));
            assert!(r.is_ok(), "kept crash input {name} crashes again");
            kept += 1;
        }
    }
    eprintln!("{kept} kept crash inputs replayed");
}
