//! `railmon track generate` and `railmon track info` as a user runs them.

use railmon_sim::track::TrackProfile;
use std::process::{Command, Output};

fn railmon(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_railmon"))
        .args(args)
        .output()
        .expect("railmon runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn track_cli_generate_writes_a_track_file() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&[&str], usize); 5] = [
        (
            &[
                "sine",
                "wavelength=12",
                "amplitude=0.003",
                "--length",
                "120",
                "--spacing",
                "0.5",
            ],
            241,
        ),
        (
            &[
                "joints",
                "amplitude=0.002",
                "rail_length=12",
                "--length",
                "100",
            ],
            401,
        ),
        (
            &["dip", "depth=0.005", "length=2", "at=50", "--length", "100"],
            801,
        ),
        (&["fra", "5", "--seed", "7", "--length", "2000"], 160001),
        (
            &[
                "german:low,min_wavelength=2",
                "--length",
                "300",
                "--spacing",
                "0.5",
            ],
            601,
        ),
    ];
    for (i, (args, points)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("t{i}.csv"));
        let mut all = vec!["track", "generate"];
        all.extend_from_slice(args);
        all.extend(["--out", path.to_str().unwrap()]);
        let out = railmon(&all);
        assert!(out.status.success(), "{args:?}: {}", stderr(&out));
        let p = TrackProfile::read(&path).unwrap();
        assert_eq!(p.distance_m.len(), *points, "{args:?}");
        assert!(p.meta("synthetic").is_some());
    }
    // Same seed, same file; the spec on the command line is the spec in the file.
    let a = dir.path().join("a.csv");
    let b = dir.path().join("b.csv");
    for f in [&a, &b] {
        let out = railmon(&[
            "track",
            "generate",
            "fra",
            "class=2",
            "--seed",
            "3",
            "--length",
            "500",
            "--out",
            f.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let p = TrackProfile::read(&a).unwrap();
    assert_eq!(
        p.meta("synthetic"),
        Some("fra:class=2,min_wavelength=0.05,max_wavelength=120,length=500,spacing=0.0125,seed=3")
    );
    // info reads it back.
    let out = railmon(&["track", "info", a.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("points      40001"));
    let out = railmon(&["track", "info", "aalrt"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("0 to 115 m"));
}

#[test]
fn track_cli_bad_options_give_one_line_and_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let out_file = dir.path().join("never.csv");
    let out_path = out_file.to_str().unwrap();
    for (args, says) in [
        (vec!["wavy"], "unknown kind 'wavy'"),
        (vec!["fra", "7"], "FRA classes are 1 to 6"),
        (vec!["fra", "class=0"], "FRA classes are 1 to 6"),
        (
            vec!["sine", "wavelength=-3"],
            "wavelength=-3: -3 m is outside the accepted 0.01 to 1000 m",
        ),
        (
            vec!["sine", "--length", "-100"],
            "track_length=-100: -100 m is outside the accepted 0.01 to 1e6 m",
        ),
        (
            vec!["sine", "--spacing", "0"],
            "spacing=0: 0 m is outside the accepted 0.001 to 100 m",
        ),
        (
            vec!["joints", "amplitude=0.5", "rail_length=12"],
            "amplitude=0.5: must be from 0 to 0.1 m",
        ),
        (vec!["dip", "depth=0.2", "length=2"], "depth=0.2"),
        (vec!["fra", "3", "--seed", "x"], "seed=x"),
        (
            vec!["german", "low", "--length", "10", "--length", "20"],
            "",
        ),
    ] {
        let mut all = vec!["track", "generate"];
        all.extend(&args);
        all.extend(["--out", out_path]);
        let out = railmon(&all);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        let err = stderr(&out);
        if !says.is_empty() {
            assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
            assert!(err.starts_with("railmon: track generate: "), "{err}");
            assert!(err.contains(says), "{args:?}: {err}");
        }
        assert!(!out_file.exists());
    }
    // A bad track file for info: its own one-line error, status 2.
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "distance_m,vertical_m\n0,0\n5,oops\n").unwrap();
    let out = railmon(&["track", "info", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("bad.csv:3: vertical_m: 'oops' is not a number"),
        "{err}"
    );
    // An output in a directory that does not exist: the user's, status 2.
    let out = railmon(&[
        "track",
        "generate",
        "sine",
        "--out",
        "/nonexistent/dir/t.csv",
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("t.csv: cannot write: its directory does not exist"));
}
