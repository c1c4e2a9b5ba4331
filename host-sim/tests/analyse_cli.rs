//! `railmon analyse` end to end: a simulated ride exported as a ride file
//! and analysed gives the simulated run's own events and sections; bad
//! rides are refused with their file, line and column; a corrupt tail is
//! analysed up to it; one bad ride of several stops none of the others.

use std::path::Path;
use std::process::{Command, Output};

fn railmon(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_railmon"))
        .args(args)
        .output()
        .expect("railmon runs")
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn refused(o: &Output, what: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(what), "{what:?} not in {err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// The board recording the firmware tests replay.
const BOARD_RECORDING: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../firmware/recordings/aalrt-40kmh.rmrec"
);

/// `railmon decode FILE`'s lines.
fn decoded(frames: &Path) -> Vec<serde_json::Value> {
    let out = railmon(&["decode", frames.to_str().unwrap()]);
    ok(&out);
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn events(path: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            // The simulated run's position on its track file; the analysed
            // ride has only its own distance.
            v.as_object_mut().unwrap().remove("track_position_m");
            v
        })
        .collect()
}

/// A simulated ride with stops and a lost half second, exported.
fn exported(dir: &Path) -> std::path::PathBuf {
    let ride = dir.join("ride.csv");
    ok(&railmon(&[
        "monitor",
        // (A ride file carries the bogie-frame head's samples: the run it
        // is compared with has that head alone.)
        "--sensors",
        "bogie",
        "--synthetic",
        "fra:5,track_length=700,seed=3",
        "--speed",
        "40",
        "--stops",
        "300:10",
        "--sensor-fault",
        "missing@12+0.5",
        "--export-ride",
        ride.to_str().unwrap(),
        "--out",
        dir.join("m").to_str().unwrap(),
    ]));
    ride
}

#[test]
fn an_exported_ride_analysed_gives_the_simulated_runs_events_and_sections() {
    let dir = tempfile::tempdir().unwrap();
    let ride = exported(dir.path());
    let a = dir.path().join("a");
    ok(&railmon(&[
        "analyse",
        ride.to_str().unwrap(),
        "--out",
        a.to_str().unwrap(),
    ]));
    let (sim, meas) = (
        events(&dir.path().join("m/events.jsonl")),
        events(&a.join("events.jsonl")),
    );
    let kinds = |v: &[serde_json::Value], k: &str| v.iter().filter(|e| e["kind"] == k).count();
    assert!(kinds(&sim, "section") >= 20, "{sim:?}");
    assert!(
        kinds(&sim, "filter_reset") >= 3,
        "a reset per stop and the gap"
    );
    assert_eq!(sim, meas);
    let segments = |p: &Path| {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .skip(1)
            .map(str::to_owned)
            .collect::<Vec<_>>()
    };
    assert_eq!(
        segments(&dir.path().join("m/segments.csv")),
        segments(&a.join("segments.csv"))
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["gaps"]["count"], 1);
    assert_eq!(s["gaps"]["samples_missing"], 500);
    assert_eq!(s["vehicle"], "aalrt");
    assert!(s["stopped"].is_null());
    for f in [
        "estimated_profile.csv",
        "sections.csv",
        "comfort.csv",
        "analyse.png",
    ] {
        assert!(a.join(f).is_file(), "{f}");
    }
}

/// The header of a ride file at 1 kHz for the AALRT car.
const HEAD: &str =
    "# sample_rate_hz: 1000\n# vehicle: aalrt\ntime_s,ax_m_s2,ay_m_s2,az_m_s2,speed_km_h\n";

/// `seconds` of a tram at 40 km/h on smooth track at `hz`, in `unit` of
/// m/s² (1/9.80665 for g).
fn still_ride(seconds: f64, hz: f64, unit: f64) -> String {
    let mut s = String::new();
    let n = (seconds * hz) as usize;
    // Sensor noise of about 0.01 m/s² (xorshift; the same every run).
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut noise = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 * 0.02 - 0.01
    };
    for i in 0..n {
        let t = i as f64 / hz;
        let w = 2.0 * std::f64::consts::PI * t;
        let x = (0.01 + noise()) * unit;
        let y = (0.02 * (w * 1.3).sin() + noise()) * unit;
        let z = (9.80665 + 0.05 * (w * 7.0).sin() + noise()) * unit;
        s += &format!("{t},{x},{y},{z},40\n");
    }
    s
}

#[test]
fn bad_rides_are_refused_naming_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let good = still_ride(12.0, 1000.0, 1.0);
    let lines: Vec<&str> = good.lines().collect();
    let swapped = format!("{HEAD}{}\n{}\n{}\n", lines[0], lines[2], lines[1]);
    let duplicated = format!("{HEAD}{}\n{}\n{}\n", lines[0], lines[1], lines[1]);
    let nan = format!("{HEAD}{}\n0.001,NaN,0,9.8,40\n{}\n", lines[0], lines[2]);
    for (text, want) in [
        (swapped, "r.csv:6: time_s: 0.001 s is before line 5's 0.002 s"),
        (duplicated, "r.csv:6: time_s: 0.001 s again (line 5): a duplicated row"),
        (nan, "r.csv:5: ax_m_s2: 'NaN' is not a finite number"),
        ("time_s,ax,ay,az,speed_km_h\n".into(), "r.csv:1: unknown column 'ax' (units are part of the names"),
        ("time_s,ax_m_s2,ay_m_s2,az_m_s2\n".into(), "r.csv:1: no 'speed_km_h' column"),
        (
            format!("{HEAD}{}", still_ride(3.0, 1000.0, 1.0 / 9.80665)),
            "r.csv:3: az_m_s2: averages 1.000 m/s² over the first second where the vertical axis reads gravity, 9.80665 m/s² (values in g?",
        ),
        (
            format!("# sample_rate_hz: 100\n# vehicle: aalrt\ntime_s,ax_m_s2,ay_m_s2,az_m_s2,speed_km_h\n{}", still_ride(3.0, 100.0, 1.0)),
            "r.csv:3: sample_rate_hz: 100 Hz is outside the accepted 200 to 4000 Hz",
        ),
        (
            format!("{HEAD}{}", still_ride(3.0, 500.0, 1.0)),
            "r.csv:3: sample_rate_hz: 1000 Hz stated, but the time stamps are 500.000 Hz apart",
        ),
        (
            format!("time_s,ax_m_s2,ay_m_s2,az_m_s2,speed_km_h\n{}", still_ride(3.0, 1000.0, 1.0)),
            "r.csv: vehicle: no '# vehicle:' line",
        ),
    ] {
        let ride = dir.path().join("r.csv");
        std::fs::write(&ride, &text).unwrap();
        let out = dir.path().join("out");
        refused(&railmon(&["analyse", ride.to_str().unwrap(), "--out", out.to_str().unwrap()]), want);
        assert!(!out.exists(), "nothing written for {want}");
    }
}

#[test]
fn a_corrupt_tail_is_analysed_up_to_it_and_one_bad_ride_stops_no_other() {
    let dir = tempfile::tempdir().unwrap();
    let rides = dir.path().join("rides");
    std::fs::create_dir(&rides).unwrap();
    let good = format!("{HEAD}{}", still_ride(12.0, 1000.0, 1.0));
    std::fs::write(rides.join("a.csv"), &good).unwrap();
    // Writing stopped mid-row, then garbage (a power loss).
    std::fs::write(
        rides.join("b.csv"),
        format!("{good}12.0,0.01,0.0,9.8\n\0\0\0\0"),
    )
    .unwrap();
    std::fs::write(rides.join("c.csv"), "time_s,nonsense\n").unwrap();
    let out = dir.path().join("out");
    let o = railmon(&[
        "analyse",
        rides.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("b.csv: analysed up to line 12004, where the rows end"),
        "{err}"
    );
    assert!(err.contains("c.csv:1: unknown column 'nonsense'"), "{err}");
    assert!(err.contains("1 of 3 rides could not be analysed"), "{err}");
    let summary = |name: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join(name).join("summary.json")).unwrap())
            .unwrap()
    };
    let (a, b) = (summary("a"), summary("b"));
    assert_eq!(a["samples"], 12_000);
    assert_eq!(b["samples"], 12_000);
    assert_eq!(b["stopped"]["line"], 12004);
    assert!(!out.join("c").exists());
}

#[test]
fn any_rate_the_monitor_takes_is_analysed_at_its_own_rate() {
    let dir = tempfile::tempdir().unwrap();
    for hz in [200.0, 4000.0] {
        let ride = dir.path().join(format!("r{hz}.csv"));
        // No stated rate: found from the time stamps.
        std::fs::write(
            &ride,
            format!(
                "# vehicle: aalrt\ntime_s,ax_m_s2,ay_m_s2,az_m_s2,speed_km_h\n{}",
                still_ride(10.0, hz, 1.0)
            ),
        )
        .unwrap();
        let out = dir.path().join(format!("o{hz}"));
        let o = railmon(&[
            "analyse",
            ride.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ]);
        ok(&o);
        let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert!(
            (s["sample_rate_hz"].as_f64().unwrap() / hz - 1.0).abs() < 1e-9,
            "{s}"
        );
        assert_eq!(s["samples"], (10.0 * hz) as u64);
        // 40 km/h for 10 s, by the monitor's odometry.
        assert!(
            (s["distance_m"].as_f64().unwrap() - 111.1).abs() < 1.0,
            "{s}"
        );
        assert!(s["comfort"].as_array().unwrap().len() == 3, "{s}");
    }
}

/// A board recording analysed gives what the board's loop reports of it
/// (`railmon replay`): every event the board sent is among the analysis's,
/// at the same time and place; the analysis also reports what the board
/// holds at the end of its recording (the zero-phase sections' last 860 m).
#[test]
fn a_board_recording_analysed_gives_what_the_board_reports() {
    let dir = tempfile::tempdir().unwrap();
    let rec = BOARD_RECORDING;
    let frames = dir.path().join("f.bin");
    ok(&railmon(&[
        "replay",
        rec,
        "--frames",
        frames.to_str().unwrap(),
    ]));
    let board: Vec<serde_json::Value> = decoded(&frames)
        .into_iter()
        .filter(|v| !["status", "suspension"].contains(&v["kind"].as_str().unwrap()))
        .collect();
    let out = dir.path().join("a");
    ok(&railmon(&["analyse", rec, "--out", out.to_str().unwrap()]));
    let analysed = events(&out.join("events.jsonl"));
    assert!(board.len() >= 4, "{board:?}");
    for b in &board {
        assert!(
            analysed.iter().any(|a| a["kind"] == b["kind"]
                && a["time_s"] == b["time_s"]
                && a["distance_m"] == b["distance_m"]),
            "the board's {b} is not among the analysis's events"
        );
    }
}

/// Findings placed on the line: a ride with stops every 300 m analysed on
/// a line whose stations are 300 m apart; every event carries the line,
/// the track, its chainage (here the distance run, within the stop's
/// metre and the locator's σ) and a position between the stations'.
#[test]
fn every_finding_of_a_ride_is_placed_on_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let ride = exported(dir.path());
    let line = dir.path().join("line.toml");
    let mut text = String::from(
        "name = \"test\"\n[[line]]\nname = \"a\"\ntracks = [\"up\", \"down\"]\nstations = [\n",
    );
    for k in 0..4 {
        text += &format!(
            "  {{ name = \"S{k}\", chainage_m = {}, lat_deg = {}, lon_deg = 38.0 }},\n",
            1000.0 + 300.0 * f64::from(k),
            9.0 + 0.001 * f64::from(k)
        );
    }
    text += "]\n";
    std::fs::write(&line, text).unwrap();
    let out = dir.path().join("a");
    ok(&railmon(&[
        "analyse",
        ride.to_str().unwrap(),
        "--line",
        line.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    let placed = events(&out.join("events.jsonl"));
    let sections: Vec<&serde_json::Value> =
        placed.iter().filter(|e| e["kind"] == "section").collect();
    assert!(sections.len() >= 20);
    for e in &placed {
        assert_eq!(e["line"], "a", "{e}");
        assert_eq!(e["track"], "up");
        let c = e["chainage_m"].as_f64().unwrap();
        let d = e["distance_m"].as_f64().unwrap();
        let sigma = e["chainage_uncertainty_m"].as_f64().unwrap();
        assert!((c - (1000.0 + d)).abs() <= 3.0 + 3.0 * sigma, "{e}");
        assert!(sigma < 10.0, "{e}");
        if (1000.0..1900.0).contains(&c) {
            assert!(e["lat_deg"].as_f64().is_some(), "{e}");
        }
    }
    let csv = std::fs::read_to_string(out.join("sections.csv")).unwrap();
    assert!(csv.contains("time_s,start_m,length_m,std_m,peak_m,settling,line,track,start_chainage_m,chainage_uncertainty_m"));
    refused(
        &railmon(&[
            "analyse",
            ride.to_str().unwrap(),
            "--line",
            line.to_str().unwrap(),
            "--start",
            "S9",
            "--out",
            out.to_str().unwrap(),
        ]),
        "--start: no station 'S9' on line 'a'",
    );
}

/// A tram driven along a line (stopping at its stations) with a 1 % speed
/// error: every event placed, within 1 % of the first leg before the first
/// stop and within 1 m after it, scored against the true chainage.
#[test]
fn a_tram_driven_along_a_line_is_placed_against_its_true_chainage() {
    let dir = tempfile::tempdir().unwrap();
    let line = dir.path().join("line.toml");
    std::fs::write(
        &line,
        "name = \"t\"\n[[line]]\nname = \"a\"\nstations = [\n  { name = \"A\", chainage_m = 500.0 },\n  { name = \"B\", chainage_m = 820.0 },\n  { name = \"C\", chainage_m = 1150.0 },\n]\n",
    )
    .unwrap();
    let out = dir.path().join("m");
    let o = railmon(&[
        "monitor",
        "--synthetic",
        "fra:5,track_length=700,seed=3",
        "--speed",
        "40",
        "--line",
        line.to_str().unwrap(),
        "--speed-scale-error",
        "1",
        "--stops",
        "300:10",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    ok(&o);
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let p = &s["line_placement"];
    assert!(p["events"].as_u64().unwrap() >= 20, "{p}");
    assert!(
        p["max_error_m"].as_f64().unwrap() <= 0.01 * 320.0 + 0.5,
        "{p}"
    );
    assert!(
        p["max_error_after_first_stop_m"].as_f64().unwrap() <= 1.0,
        "{p}"
    );
    assert!(p["max_error_sigmas"].as_f64().unwrap() <= 3.0, "{p}");
    assert!(
        s["sensor_fault_events"].as_array().unwrap().is_empty(),
        "{s}"
    );
    for e in events(&out.join("events.jsonl")) {
        // Smoothed: the start too is a measurement (σ 1 m), weighed with
        // the stops after it.
        let (c, sigma) = (
            e["chainage_m"].as_f64().unwrap(),
            e["chainage_uncertainty_m"].as_f64().unwrap(),
        );
        assert!((500.0 - 3.0 * sigma..=1200.0).contains(&c), "{e}");
    }
}

/// What no ride can be is refused: a gap of more than a day (time in
/// other units: it ran without end), a ride too short to judge anything
/// (exit 0 on nothing), a line file the outputs would replace.
#[test]
fn a_ride_that_cannot_be_judged_or_would_destroy_an_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let o = out.to_str().unwrap();
    let ride = dir.path().join("r.csv");
    let mut text = format!("{HEAD}{}", still_ride(12.0, 1000.0, 1.0));
    text += "1000000012,0.01,0,9.8,40\n";
    std::fs::write(&ride, &text).unwrap();
    refused(
        &railmon(&["analyse", ride.to_str().unwrap(), "--out", o]),
        "r.csv:12004: time_s: 1.000000000001e9 s after the row before: a gap longer than a day",
    );
    std::fs::write(&ride, format!("{HEAD}{}", still_ride(3.0, 1000.0, 1.0))).unwrap();
    refused(
        &railmon(&["analyse", ride.to_str().unwrap(), "--out", o]),
        "a ride of 3.00 s is too short to analyse: the monitor needs 8 s",
    );
    std::fs::write(&ride, format!("{HEAD}{}", still_ride(12.0, 1000.0, 1.0))).unwrap();
    std::fs::create_dir(&out).unwrap();
    let line = out.join("events.jsonl");
    let network = include_str!("../data/lines/aalrt-illustrative.toml");
    std::fs::write(&line, network).unwrap();
    refused(
        &railmon(&[
            "analyse",
            ride.to_str().unwrap(),
            "--line",
            line.to_str().unwrap(),
            "--line-name",
            "east-west",
            "--out",
            o,
        ]),
        "events.jsonl: is an input of this run",
    );
    assert_eq!(std::fs::read_to_string(&line).unwrap(), network);
}

/// With a fix a second of 5 m noise the first leg is held too (2 % of the
/// leg without): the fixes are map-matched to the line and weighed against
/// the odometry. The ride ends 640 m along, before the next station: no
/// stop after it to smooth the leg with.
#[test]
fn position_fixes_hold_the_first_leg() {
    let dir = tempfile::tempdir().unwrap();
    let line = dir.path().join("line.toml");
    std::fs::write(
        &line,
        "name = \"t\"\n[[line]]\nname = \"a\"\nstations = [\n  { name = \"A\", chainage_m = 0.0, lat_deg = 9.0, lon_deg = 38.0 },\n  { name = \"B\", chainage_m = 2000.0, lat_deg = 9.0, lon_deg = 38.01819 },\n]\n",
    )
    .unwrap();
    let run = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec![
            "monitor",
            "--synthetic",
            "fra:5,track_length=700,seed=3",
            "--speed",
            "40",
            "--line",
            line.to_str().unwrap(),
            "--distance",
            "640",
            "--speed-scale-error",
            "2",
            "--json",
        ];
        args.extend_from_slice(extra);
        let o = railmon(&args);
        ok(&o);
        let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        s["line_placement"].clone()
    };
    let (without, with) = (run(&[]), run(&["--gps-noise", "5"]));
    let max = |p: &serde_json::Value| p["max_error_m"].as_f64().unwrap();
    assert!(max(&without) > 10.0, "{without}");
    assert!(max(&with) < 6.0, "{with}");
}

#[test]
fn a_board_on_a_line_places_every_event_as_analyse_does() {
    // The committed recording runs at 40 km/h without a stop: the board's
    // chainage is the line's first station plus its odometry, as analyse's.
    let dir = tempfile::tempdir().unwrap();
    let rec = BOARD_RECORDING;
    let line = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/lines/aalrt-illustrative.toml"
    );
    let (frames, board_line) = (dir.path().join("f.bin"), dir.path().join("line.txt"));
    let (frames_s, board_line_s) = (frames.to_str().unwrap(), board_line.to_str().unwrap());
    let on_line = [
        "--line",
        line,
        "--line-name",
        "north-south",
        "--track",
        "down",
    ];
    let replay = [
        "replay",
        rec,
        "--frames",
        frames_s,
        "--board-line",
        board_line_s,
    ];
    ok(&railmon(&[&replay[..], &on_line].concat()));
    let text = std::fs::read_to_string(&board_line).unwrap();
    assert!(
        text.starts_with("# railmon board line 1: north-south, track down\ndirection down\n"),
        "{text}"
    );
    let lines = decoded(&frames);
    // With the line file, decode names the line and the track, and gives
    // lat/lon where the line's positions are known.
    let out = railmon(&[&["decode", frames_s][..], &on_line].concat());
    ok(&out);
    let named: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(named.len(), lines.len());
    let kind = |v: &serde_json::Value| v["kind"].as_str().unwrap().to_string();
    let board: Vec<_> = lines
        .iter()
        .filter(|v| !["status", "position", "suspension"].contains(&kind(v).as_str()))
        .collect();
    let positions = lines.iter().filter(|v| kind(v) == "position").count();
    assert_eq!(
        positions,
        lines.iter().filter(|v| kind(v) == "status").count()
    );
    let out = dir.path().join("a");
    let analyse = ["analyse", rec, "--out", out.to_str().unwrap()];
    ok(&railmon(&[&analyse[..], &on_line].concat()));
    let analysed = events(&out.join("events.jsonl"));
    // One event: its kind, time and place (the run's end reports several
    // sections at one time).
    let same = |a: &serde_json::Value, b: &serde_json::Value| {
        a["kind"] == b["kind"] && a["time_s"] == b["time_s"] && a["distance_m"] == b["distance_m"]
    };
    assert!(board.len() >= 4, "{board:?}");
    for b in &board {
        let c = b["chainage_m"].as_f64().unwrap();
        assert!(b["chainage_sigma_m"].as_f64().unwrap() > 0.0, "{b}");
        let a = analysed
            .iter()
            .find(|a| same(a, b))
            .unwrap_or_else(|| panic!("the board's {b} is not among the analysis's events"));
        let want = a["chainage_m"].as_f64().unwrap();
        // Down the line from its last station; f32 on the wire.
        assert!((c - want).abs() < 0.01, "{b} against {a}");
        let n = named.iter().find(|n| same(n, b)).unwrap();
        assert_eq!((&n["line"], &n["track"]), (&a["line"], &a["track"]), "{n}");
        let lat = n["lat_deg"].as_f64().unwrap();
        assert!(
            (lat - a["lat_deg"].as_f64().unwrap()).abs() < 1e-6,
            "{n} against {a}"
        );
        assert!(c <= 16_584.0 && c > 16_400.0, "{b}");
    }
}

#[test]
fn a_board_line_is_refused_where_it_would_run_off_the_line_or_overwrite_the_frames() {
    let dir = tempfile::tempdir().unwrap();
    let line = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/lines/aalrt-illustrative.toml"
    );
    let out = dir.path().join("same.bin");
    let out = out.to_str().unwrap();
    let base = [
        "replay",
        BOARD_RECORDING,
        "--line",
        line,
        "--line-name",
        "east-west",
    ];
    let same = [&base[..], &["--frames", out, "--board-line", out]].concat();
    refused(&railmon(&same), "--board-line");
    assert!(!Path::new(out).exists(), "nothing written");
    let off = [
        &base[..],
        &["--track", "down", "--start", "EW00", "--board-line", out],
    ]
    .concat();
    refused(&railmon(&off), "is where track 'down' ends");
}
