//! `railmon monitor` end to end: loose versions of issue 5's accuracy
//! figures, so a regression fails (the full figures come from
//! `scripts/evaluate_monitor.py`).

use clap::Parser;
use railmon_sim::monitor_cmd::{monitor, MonitorArgs};

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: MonitorArgs,
}

fn args(extra: &[&str]) -> MonitorArgs {
    let mut v = vec![
        "railmon",
        "--synthetic",
        "fra:5,track_length=1200,seed=3",
        "--speed",
        "40",
        "--seed",
        "3",
    ];
    v.extend_from_slice(extra);
    Cli::parse_from(v).args
}

#[test]
fn healthy_run_meets_loose_track_and_comfort_figures() {
    let out = monitor(&args(&[]), false).unwrap();
    let s = &out.summary;
    let t = &s.track_d1;
    assert!(t.correlation > 0.95, "correlation {}", t.correlation);
    assert!(t.rms_error_ratio < 0.15, "rms error {}", t.rms_error_ratio);
    assert!(t.section_peak_error_max_m.unwrap() < 1.5e-3);
    for c in &s.comfort {
        assert!(c.intervals >= 10, "{}: {} intervals", c.point, c.intervals);
        assert!(
            c.wb_error.abs() < 0.15,
            "{}: Wb error {}",
            c.point,
            c.wb_error
        );
    }
    assert!(s.suspension_fault.is_none(), "{:?}", s.suspension_fault);
    assert_eq!(s.resets, 0);
}

#[test]
fn injected_sensor_faults_are_reported_within_a_second_and_the_track_recovers() {
    let out = monitor(
        &args(&[
            "--sensor-fault",
            "stuck@30",
            "--sensor-fault",
            "nan@60+0.5",
            "--sensor-fault",
            "missing@80+0.3",
        ]),
        false,
    )
    .unwrap();
    for f in &out.summary.sensor_fault_scores {
        let d = f.detected_after_s.unwrap_or(f64::INFINITY);
        assert!(d <= 1.0, "{} detected after {d} s", f.kind);
        let after = f.track_error_ratio_after.unwrap();
        assert!(after < 0.25, "{}: D1 error {after} after recovery", f.kind);
    }
    assert!(out.summary.track_d1.correlation > 0.9);
}
