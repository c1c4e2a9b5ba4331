//! `railmon sweep`: many simulations over a grid of speeds and one
//! parameter or fault scale, in parallel on all cores.

use crate::cli::args::{TrackArgs, VehicleArgs};
use crate::error::{Failure, InputError};
use crate::io::output::write_file;
use crate::io::output_set::{given, OutputSet};
use crate::plot::{write_png, Chart};
use crate::simulation::{simulate_with, SimulationSpec};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use railmon_core::vehicle::params::Param;
use rayon::prelude::*;
use std::path::PathBuf;

/// Options of `railmon sweep`.
#[derive(Args, Debug, Clone)]
pub struct SweepArgs {
    /// Speeds, km/h: FROM:TO:STEP (e.g. 20:70:5) or a list (20,40,70).
    #[arg(long, default_value = "20:70:5", value_name = "RANGE")]
    pub speeds: String,
    /// Also vary one vehicle parameter: KEY=FROM:TO:COUNT, e.g.
    /// `secondary.vertical_damping_ns_per_m=2e4:8e4:4`.
    #[arg(long, value_name = "KEY=RANGE", conflicts_with = "fault_scale")]
    pub param: Option<String>,
    /// Or vary one element's fault scale: ELEMENT=FROM:TO:COUNT, e.g.
    /// `primary.damper.1=0:1:5`.
    #[arg(long, value_name = "ELEMENT=RANGE")]
    pub fault_scale: Option<String>,
    /// Where sweep.csv and sweep.png go.
    #[arg(long, value_name = "DIR", default_value = "railmon-sweep")]
    pub out: PathBuf,
    /// The simulation every grid point runs (its --speed is replaced).
    #[command(flatten)]
    pub sim: SweepSimArgs,
}

/// The simulate options a sweep passes through.
#[derive(Args, Debug, Clone)]
pub struct SweepSimArgs {
    #[command(flatten)]
    pub track: TrackArgs,
    #[command(flatten)]
    pub vehicle: VehicleArgs,
    /// Fixed faults applied at every point (repeatable).
    #[arg(long, value_name = "ELEMENT=SCALE")]
    pub fault: Vec<String>,
    /// Time step, s.
    #[arg(long, value_name = "S")]
    pub dt: Option<f64>,
}

/// The varied quantity besides speed.
#[derive(Debug, Clone)]
enum Axis {
    None,
    Param(Param, Vec<f64>),
    Fault(String, Vec<f64>),
}

/// The most values a sweep's axis takes.
const MAX_VALUES: usize = 1000;

fn parse_range(text: &str, option: &str, counted: bool) -> Result<Vec<f64>, InputError> {
    let bad = |why: &str| InputError::option(option, format!("'{text}': {why}"));
    let num = |s: &str| {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad("not a number"))
    };
    if text.contains(',') {
        let values: Vec<f64> = text.split(',').map(num).collect::<Result<_, _>>()?;
        if values.len() > MAX_VALUES {
            return Err(bad("more than 1000 values"));
        }
        return Ok(values);
    }
    let parts: Vec<&str> = text.split(':').collect();
    match parts.as_slice() {
        [one] => Ok(vec![num(one)?]),
        [from, to, third] => {
            let (from, to, third) = (num(from)?, num(to)?, num(third)?);
            let values: Vec<f64> = if counted {
                if third < 1.0 || third.fract() != 0.0 || third > MAX_VALUES as f64 {
                    return Err(bad("COUNT must be a whole number from 1 to 1000"));
                }
                let n = third as usize;
                (0..n)
                    .map(|i| {
                        if n == 1 {
                            from
                        } else {
                            from + (to - from) * i as f64 / (n - 1) as f64
                        }
                    })
                    .collect()
            } else {
                if third <= 0.0 || to < from {
                    return Err(bad("need FROM ≤ TO and STEP > 0"));
                }
                // Counted in f64: a step of 1e-300 is no overflow.
                let n = ((to - from) / third + 1e-9).floor() + 1.0;
                if n.is_nan() || n > MAX_VALUES as f64 {
                    return Err(bad("more than 1000 values"));
                }
                let n = n as usize;
                (0..n).map(|i| from + third * i as f64).collect()
            };
            Ok(values)
        }
        _ => Err(bad(if counted {
            "expected FROM:TO:COUNT or a list"
        } else {
            "expected FROM:TO:STEP or a list"
        })),
    }
}

/// One grid point's result.
#[derive(Debug, Clone)]
struct Point {
    speed_kmh: f64,
    value: f64,
    floor_rms: [f64; 3],
    floor_peak: [f64; 3],
    carbody_z_rms: f64,
}

/// Runs `railmon sweep`.
pub fn run(args: &SweepArgs) -> Result<(), Failure> {
    let speeds = parse_range(&args.speeds, "--speeds", false)?;
    for &v in &speeds {
        crate::plant::speed::speed_from_kmh(v, "speed")
            .map_err(|e| InputError::option("--speeds", e.to_string()))?;
    }
    let axis = match (&args.param, &args.fault_scale) {
        (Some(p), _) => {
            let (key, range) = p
                .split_once('=')
                .ok_or_else(|| InputError::option("--param", "expected KEY=FROM:TO:COUNT"))?;
            let param = Param::from_key(key.trim()).ok_or_else(|| {
                let keys: Vec<_> = Param::ALL.iter().map(|p| p.key()).collect();
                InputError::option(
                    "--param",
                    format!("unknown key '{key}' (keys: {})", keys.join(", ")),
                )
            })?;
            let values = parse_range(range, "--param", true)?;
            // Each value checked as the option's, not the vehicle's.
            let (vehicle, kind) = args.sim.vehicle.choice().resolve()?;
            for &v in &values {
                crate::limits::vehicle(param).check(v).map_err(|why| {
                    InputError::option(
                        "--param",
                        format!("{}={}: {why}", param.key(), crate::limits::shown(v)),
                    )
                })?;
                let mut p = vehicle.params;
                p.set(param, Some(v));
                crate::vehicle::AnyModel::from_params(kind, &p).map_err(|e| {
                    InputError::option("--param", format!("{}={v}: {e}", param.key()))
                })?;
            }
            Axis::Param(param, values)
        }
        (None, Some(f)) => {
            let (name, range) = f.split_once('=').ok_or_else(|| {
                InputError::option("--fault-scale", "expected ELEMENT=FROM:TO:COUNT")
            })?;
            let values = parse_range(range, "--fault-scale", true)?;
            for v in &values {
                crate::plant::faults::Fault::parse(&format!("{name}={v}"))?;
            }
            Axis::Fault(name.trim().to_owned(), values)
        }
        (None, None) => Axis::None,
    };
    let values: Vec<f64> = match &axis {
        Axis::None => vec![f64::NAN],
        Axis::Param(_, v) | Axis::Fault(_, v) => v.clone(),
    };
    let grid: Vec<(f64, f64)> = values
        .iter()
        .flat_map(|&x| speeds.iter().map(move |&v| (v, x)))
        .collect();
    // Check the setup once, serially, so a bad option is one clear error.
    run_point(args, &axis, grid[0])?;
    let inputs = given(&[&args.sim.track.track, &args.sim.vehicle.vehicle]);
    let set = OutputSet::begin(&args.out, "--out", &inputs)?;

    let bar = ProgressBar::new(grid.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} sweep [{bar:40}] {pos}/{len} runs, {eta} left")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let points: Vec<Point> = grid
        .par_iter()
        .map(|&g| {
            let p = run_point(args, &axis, g);
            bar.inc(1);
            p
        })
        .collect::<Result<_, _>>()?;
    bar.finish_and_clear();

    let value_name = match &axis {
        Axis::None => "none".to_owned(),
        Axis::Param(p, _) => p.key().to_owned(),
        Axis::Fault(n, _) => format!("{n} scale"),
    };
    write_file(&set.path().join("sweep.csv"), |w| {
        writeln!(
            w,
            "# railmon sweep: carbody floor vertical acceleration over speed; varied: {value_name}"
        )?;
        writeln!(w, "speed_kmh,value,floor_front_rms_m_s2,floor_centre_rms_m_s2,floor_rear_rms_m_s2,floor_front_peak_m_s2,floor_centre_peak_m_s2,floor_rear_peak_m_s2,carbody_z_rms_m")?;
        for p in &points {
            writeln!(
                w,
                "{},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
                p.speed_kmh,
                p.value,
                p.floor_rms[0],
                p.floor_rms[1],
                p.floor_rms[2],
                p.floor_peak[0],
                p.floor_peak[1],
                p.floor_peak[2],
                p.carbody_z_rms
            )?;
        }
        Ok(())
    })?;
    let labels: Vec<String> = values
        .iter()
        .map(|v| {
            if v.is_nan() {
                "floor centre".into()
            } else {
                format!("{value_name} = {v}")
            }
        })
        .collect();
    let series: Vec<(Vec<f64>, Vec<f64>)> = values
        .iter()
        .map(|&x| {
            let pts: Vec<&Point> = points
                .iter()
                .filter(|p| p.value.to_bits() == x.to_bits())
                .collect();
            (
                pts.iter().map(|p| p.speed_kmh).collect(),
                pts.iter().map(|p| p.floor_rms[1]).collect(),
            )
        })
        .collect();
    let mut chart = Chart::new(
        "Carbody r.m.s. vertical acceleration (floor centre)",
        "Speed (km/h)",
        "r.m.s. acceleration (m/s²)",
    );
    for (label, (x, y)) in labels.iter().zip(&series) {
        chart = chart.with_series(label, x, y);
    }
    write_png(&set.path().join("sweep.png"), &[chart], 1000, 600)?;
    set.commit()?;
    crate::say!(
        "{:>10} {:>14} {:>14} {:>14} {:>14}\n",
        "speed km/h",
        "value",
        "front m/s²",
        "centre m/s²",
        "rear m/s²"
    );
    for p in &points {
        crate::say!(
            "{:>10.1} {:>14.4} {:>14.4} {:>14.4} {:>14.4}\n",
            p.speed_kmh,
            p.value,
            p.floor_rms[0],
            p.floor_rms[1],
            p.floor_rms[2]
        );
    }
    crate::say!(
        "\nWrote {}/sweep.csv and sweep.png ({} runs)\n",
        args.out.display(),
        points.len()
    );
    Ok(())
}

fn run_point(args: &SweepArgs, axis: &Axis, (speed, value): (f64, f64)) -> Result<Point, Failure> {
    let mut faults = args.sim.fault.clone();
    let mut overrides = Vec::new();
    match axis {
        Axis::None => {}
        Axis::Param(p, _) => overrides.push((*p, value)),
        Axis::Fault(name, _) => faults.push(format!("{name}={value}")),
    }
    let sim = SimulationSpec {
        track: args.sim.track.source(),
        speed: Some(speed),
        speed_profile: None,
        vehicle: args.sim.vehicle.choice(),
        distance: None,
        duration: None,
        dt: args.sim.dt,
        fault: faults,
        hertz: false,
        out: None,
        export_model: None,
    };
    let out = simulate_with(&sim, &overrides)?;
    let floor = |i: usize| {
        let name = ["front", "centre", "rear"][i];
        out.summary
            .floor_acceleration
            .get(name)
            .map(|f| f.acceleration_m_s2)
            .unwrap_or_default()
    };
    Ok(Point {
        speed_kmh: speed,
        value,
        floor_rms: [floor(0).rms, floor(1).rms, floor(2).rms],
        floor_peak: [floor(0).peak, floor(1).peak, floor(2).peak],
        carbody_z_rms: out
            .summary
            .coordinates
            .get("carbody_z")
            .map_or(0.0, |c| c.displacement.rms),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_parse() {
        assert_eq!(
            parse_range("20:70:25", "--speeds", false).unwrap(),
            vec![20.0, 45.0, 70.0]
        );
        assert_eq!(
            parse_range("20,40", "--speeds", false).unwrap(),
            vec![20.0, 40.0]
        );
        assert_eq!(
            parse_range("0:1:3", "--fault-scale", true).unwrap(),
            vec![0.0, 0.5, 1.0]
        );
        assert!(parse_range("70:20:5", "--speeds", false).is_err());
        assert!(parse_range("a:b:c", "--speeds", false).is_err());
        assert!(parse_range("0:1:0", "--param", true).is_err());
    }
}
