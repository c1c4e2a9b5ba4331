//! One simulation: a vehicle and model along a track, its statistics, ride
//! comfort, files and plots (`railmon simulate`, sweeps, the main job).

use crate::comfort::vertical::{comfort_table, vertical_comfort, VerticalComfort};
use crate::error::{Failure, InputError};
use crate::io::output::{create_dir, write_file, write_json};
use crate::plant::faults::Fault;
use crate::plant::hertz::{run_hertz, ContactLoss};
use crate::plant::record::{Recorder, Recording, Stats};
use crate::plant::speed::Speed;
use crate::plant::{
    check_dt, default_dt, linear_system, run_linear, RailProfile, RunSpec, Stop, TrackRail,
    FLOOR_NAMES,
};
use crate::plot::{write_png, Chart};
use crate::signal::welch::welch_psd;
use crate::track::{TrackProfile, TrackSource};
use crate::vehicle::{AnyModel, Vehicle, VehicleChoice};
use indexmap::IndexMap;
use railmon_core::dynamics::modal::natural_frequencies_hz;
use railmon_core::vehicle::model::{Model, ModelKind};
use railmon_core::vehicle::params::Param;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One simulation: a vehicle and model along a track at a speed, and the
/// files to write. Option names in errors are `railmon simulate`'s.
#[derive(Debug, Clone)]
pub struct SimulationSpec {
    pub track: TrackSource,
    /// Constant speed, km/h.
    pub speed: Option<f64>,
    /// Speed against distance instead: CSV `distance_m,speed_kmh`.
    pub speed_profile: Option<PathBuf>,
    pub vehicle: VehicleChoice,
    /// Wheelset 1's run, m.
    pub distance: Option<f64>,
    /// Or the run's duration, s.
    pub duration: Option<f64>,
    /// Time step, s.
    pub dt: Option<f64>,
    /// Scaled suspension elements, `ELEMENT=SCALE`.
    pub fault: Vec<String>,
    /// vertical10 with nonlinear Hertz contact.
    pub hertz: bool,
    /// Where the time series, summary.json and plots go.
    pub out: Option<PathBuf>,
    /// Where the systems and inputs go as CSV.
    pub export_model: Option<PathBuf>,
}

/// The machine-readable summary (`summary.json`).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub model: &'static str,
    pub vehicle: String,
    pub track: TrackInfo,
    pub speed_kmh: SpeedInfo,
    pub dt_s: f64,
    pub steps: usize,
    pub duration_s: f64,
    pub faults: Vec<String>,
    pub plant: &'static str,
    /// Per coordinate, in model order: peak and r.m.s. of displacement, velocity, acceleration
    /// (m, m/s, m/s² or rad, rad/s, rad/s²), over every step.
    pub coordinates: IndexMap<String, CoordStats>,
    /// Carbody vertical acceleration at the floor above each bogie (or axle)
    /// and at the centre, m/s².
    pub floor_acceleration: IndexMap<String, FloorStats>,
    /// Hertz plant only: per wheelset.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact: Option<Vec<ContactLoss>>,
    /// Ride comfort of the carbody floor's vertical acceleration at each
    /// point (ISO 2631-1, EN 12299 vertical only, Sperling), when the run is
    /// long enough (filters' settling plus one 5 s window).
    #[serde(skip_serializing_if = "IndexMap::is_empty")]
    pub comfort: IndexMap<String, VerticalComfort>,
    /// Why comfort is missing, when it is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub comfort_note: Option<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct TrackInfo {
    pub source: String,
    pub length_m: f64,
    pub rms_m: f64,
    pub peak_m: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct SpeedInfo {
    pub min: f64,
    pub max: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct CoordStats {
    pub displacement: Stats,
    pub velocity: Stats,
    pub acceleration: Stats,
}

#[derive(Debug, Clone, Serialize)]
pub struct FloorStats {
    /// m ahead of the carbody centre.
    pub position_m: f64,
    pub acceleration_m_s2: Stats,
}

/// What `railmon simulate` produced, for callers like the main job.
pub struct SimulationOutput {
    pub summary: Summary,
    pub recording: Recording,
}

/// Validates the options, runs the model and writes the requested files.
pub fn simulate(spec: &SimulationSpec) -> Result<SimulationOutput, Failure> {
    simulate_with(spec, &[])
}

/// [`simulate`] with some vehicle parameters replaced (for sweeps).
pub fn simulate_with(
    spec: &SimulationSpec,
    overrides: &[(Param, f64)],
) -> Result<SimulationOutput, Failure> {
    let (mut vehicle, kind) = spec.vehicle.resolve()?;
    for &(param, value) in overrides {
        vehicle.params.set(param, Some(value));
    }
    let faults = Fault::parse_all(&spec.fault)?;
    if spec.hertz && kind != ModelKind::Vertical10 {
        return Err(InputError::option(
            "--hertz",
            "the Hertz reference plant is the vertical10 model: add --model vertical10",
        )
        .into());
    }
    let speed = match (&spec.speed, &spec.speed_profile) {
        (_, Some(path)) => Speed::read_profile(path)?,
        (Some(kmh), None) => Speed::constant_kmh(*kmh)?,
        (None, None) => {
            return Err(
                InputError::option("--speed", "give --speed KMH or --speed-profile FILE").into(),
            )
        }
    };
    let stop = Stop::from_options(spec.distance, spec.duration)?;
    let (track, track_source) = spec.track.load("--synthetic")?;
    let mut any = AnyModel::build(kind, &vehicle)?;
    crate::with_model!(&mut any, |m, N, W, S, U| {
        for f in &faults {
            f.apply(&mut **m)?;
        }
        let setup = Setup {
            vehicle: &vehicle,
            track: &track,
            track_source: &track_source,
            speed,
            stop,
            faults: &faults,
        };
        run_model::<N, W, S, U>(&**m, &setup, spec)
    })
}

struct Setup<'a> {
    vehicle: &'a Vehicle,
    track: &'a TrackProfile,
    track_source: &'a str,
    speed: Speed,
    stop: Stop,
    faults: &'a [Fault],
}

fn run_model<const N: usize, const W: usize, const S: usize, const U: usize>(
    m: &Model<N, W>,
    setup: &Setup,
    sim: &SimulationSpec,
) -> Result<SimulationOutput, Failure> {
    let f_max = natural_frequencies_hz(m)
        .map_err(|e| Failure::Other(format!("modal analysis failed: {e}")))?
        .iter()
        .copied()
        .fold(0.0, f64::max);
    let dt = sim.dt.unwrap_or_else(|| default_dt(f_max));
    check_dt(dt, f_max)?;
    // Files and plots at 1 ms or coarser (rows only when files are written);
    // statistics and floor accelerations at every step.
    let record_every = if sim.out.is_some() {
        ((1e-3 / dt).round() as usize).max(1)
    } else {
        usize::MAX
    };
    let rail = TrackRail::new(setup.track);
    let spec = RunSpec {
        dt,
        speed: setup.speed.clone(),
        stop: setup.stop,
        record_every,
    };
    if sim.out.is_some() {
        // timeseries.csv: every kept row's values in e-notation, ≤ 24 bytes.
        let (_, steps) = crate::plant::run_length(m, &rail, &spec)?;
        let rows = (steps / record_every + 2) as f64;
        crate::limits::check_output(
            crate::plant::length_option(spec.stop),
            rows * (Recorder::width::<N, W>() * 24) as f64,
            "timeseries.csv",
        )?;
    }
    let (recording, contact, plant) = if sim.hertz {
        let vertical = railmon_core::vehicle::model::vertical10(&setup.vehicle.params)
            .map_err(|e| setup.vehicle.param_error(&e))?;
        let mut vertical = vertical;
        for f in setup.faults {
            f.apply(&mut vertical)?;
        }
        let run = run_hertz(&vertical, &rail, &spec)?;
        (
            run.recording,
            Some(run.contact.to_vec()),
            "vertical10 with nonlinear Hertz contact (RK4)",
        )
    } else {
        (
            run_linear::<N, W, S, U>(m, &rail, &spec)?,
            None,
            "linear, exact zero-order hold",
        )
    };
    let summary = summarise(m, setup, &spec, &recording, contact, plant);
    if let Some(dir) = &sim.out {
        create_dir(dir)?;
        write_timeseries(&dir.join("timeseries.csv"), &recording, &summary)?;
        write_json(&dir.join("summary.json"), &summary)?;
        write_plots(dir, &recording, &summary)?;
    }
    if let Some(dir) = &sim.export_model {
        export_model::<N, W, S, U>(dir, m, &rail, &spec)?;
    }
    Ok(SimulationOutput { summary, recording })
}

fn summarise<const N: usize, const W: usize>(
    m: &Model<N, W>,
    setup: &Setup,
    spec: &RunSpec,
    rec: &Recording,
    contact: Option<Vec<ContactLoss>>,
    plant: &'static str,
) -> Summary {
    let stats = |name: &str| rec.stats_of(name).unwrap_or_default();
    let coordinates = m
        .coords
        .iter()
        .map(|c| {
            let n = c.name();
            (
                n.to_owned(),
                CoordStats {
                    displacement: stats(n),
                    velocity: stats(&format!("{n}_vel")),
                    acceleration: stats(&format!("{n}_acc")),
                },
            )
        })
        .collect();
    let floor_x = crate::plant::floor_points(m);
    let floor_acceleration = FLOOR_NAMES
        .iter()
        .zip(floor_x)
        .map(|(name, x)| {
            (
                name.trim_start_matches("floor_").to_owned(),
                FloorStats {
                    position_m: x,
                    acceleration_m_s2: stats(&format!("{name}_acc")),
                },
            )
        })
        .collect();
    let v = &setup.track.vertical_m;
    let track = TrackInfo {
        source: setup.track_source.to_owned(),
        length_m: setup.track.length_m(),
        rms_m: (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt(),
        peak_m: v.iter().fold(0.0, |p: f64, x| p.max(x.abs())),
    };
    let last_time = rec.stats_of("time").map_or(0.0, |s| s.peak);
    let mut comfort = IndexMap::new();
    let mut comfort_note = None;
    for (name, series) in FLOOR_NAMES.iter().zip(&rec.floor_acc) {
        match vertical_comfort(series, 1.0 / spec.dt) {
            Ok(c) => {
                comfort.insert(name.trim_start_matches("floor_").to_owned(), c);
            }
            Err(e) => comfort_note = Some(e.to_string()),
        }
    }
    Summary {
        model: m.kind.name(),
        vehicle: setup.vehicle.name.clone(),
        track,
        speed_kmh: SpeedInfo {
            min: spec.speed.min() * 3.6,
            max: spec.speed.max() * 3.6,
        },
        dt_s: spec.dt,
        steps: rec.steps,
        duration_s: last_time,
        faults: setup
            .faults
            .iter()
            .map(|f| format!("{}={}", f.name, f.scale))
            .collect(),
        plant,
        coordinates,
        floor_acceleration,
        contact,
        comfort,
        comfort_note,
    }
}

fn write_timeseries(path: &Path, rec: &Recording, summary: &Summary) -> Result<(), Failure> {
    write_file(path, |w| {
        writeln!(
            w,
            "# railmon simulate: {} on {}, {}",
            summary.model, summary.vehicle, summary.track.source
        )?;
        writeln!(w, "# units: SI; each column name ends with its unit (m, m_s = m/s, m_s2 = m/s^2, rad, rad_s, rad_s2, s)")?;
        writeln!(w, "# coordinates are measured from the static equilibrium; rail = irregularity under each wheelset")?;
        let header: Vec<String> = rec.columns.iter().map(|c| c.header()).collect();
        writeln!(w, "{}", header.join(","))?;
        let width = rec.columns.len();
        for row in rec.data.chunks(width) {
            let mut first = true;
            for v in row {
                if !first {
                    w.write_all(b",")?;
                }
                first = false;
                write!(w, "{v:e}")?;
            }
            w.write_all(b"\n")?;
        }
        Ok(())
    })
}

/// A chart against time `t` with one series per `(name, values)`, in order.
fn time_chart<'a>(
    title: &'a str,
    y_label: &'a str,
    t: &'a [f64],
    series: &'a [(String, Vec<f64>)],
) -> Chart<'a> {
    series
        .iter()
        .fold(Chart::new(title, "Time (s)", y_label), |chart, (n, v)| {
            chart.with_series(n, t, v)
        })
}

fn write_plots(dir: &Path, rec: &Recording, summary: &Summary) -> Result<(), Failure> {
    let col = |name: &str| rec.column(name).map(|j| rec.series(j)).unwrap_or_default();
    let t = col("time");
    let s = col("distance");
    let displacement: Vec<(String, Vec<f64>)> = ["carbody_z", "bogie1_z", "bogie2_z"]
        .iter()
        .filter(|n| rec.column(n).is_some())
        .map(|n| (n.to_string(), col(n).iter().map(|v| v * 1e3).collect()))
        .collect();
    let floors: Vec<(String, Vec<f64>)> = FLOOR_NAMES
        .iter()
        .map(|n| (n.replace('_', " "), col(&format!("{n}_acc"))))
        .collect();
    let rail: Vec<f64> = col("rail1").iter().map(|v| v * 1e3).collect();
    let title = format!(
        "{} on {}: {}",
        summary.model, summary.vehicle, summary.track.source
    );
    let disp = time_chart(&title, "Vertical displacement (mm)", &t, &displacement);
    let acc = time_chart(
        "Carbody floor vertical acceleration",
        "Acceleration (m/s²)",
        &t,
        &floors,
    );
    let bogie_acc: Vec<(String, Vec<f64>)> = ["bogie1_z", "bogie2_z"]
        .iter()
        .filter(|n| rec.column(n).is_some())
        .map(|n| (n.to_string(), col(&format!("{n}_acc"))))
        .collect();
    let bogies = time_chart(
        "Bogie vertical acceleration",
        "Acceleration (m/s²)",
        &t,
        &bogie_acc,
    );
    let input = Chart::new(
        "Rail irregularity under wheelset 1",
        "Distance travelled (m)",
        "Irregularity (mm)",
    )
    .with_series("rail under wheelset 1", &s, &rail);
    let mut charts = vec![disp, acc];
    if !bogie_acc.is_empty() {
        charts.push(bogies);
    }
    charts.push(input);
    write_png(&dir.join("response.png"), &charts, 1200, 340)?;

    let fs = 1.0 / (t.get(1).copied().unwrap_or(1e-3) - t.first().copied().unwrap_or(0.0));
    let centre = col("floor_centre_acc");
    let segment = (centre.len() / 4)
        .clamp(16, 8192)
        .next_power_of_two()
        .min(centre.len().max(16));
    let (f, psd) = welch_psd(&centre, fs, segment);
    let spectrum = Chart::new(
        "Spectrum of carbody acceleration (floor centre)",
        "Frequency (Hz)",
        "PSD ((m/s²)²/Hz)",
    )
    .with_series("floor centre", &f, &psd)
    .log_x()
    .log_y();
    write_png(&dir.join("spectrum.png"), &[spectrum], 1200, 500)
        .map_err(crate::error::Failure::from)
}

/// `--export-model DIR`: A.csv, B.csv (continuous), Ad.csv, Bd.csv (the
/// zero-order hold at dt), inputs.csv (the input sequence, one row per step)
/// and model.json (sizes, names, dt, hold), so another tool can rerun
/// `x[k+1] = Ad x[k] + Bd u[k]` from x[0] = 0.
fn export_model<const N: usize, const W: usize, const S: usize, const U: usize>(
    dir: &Path,
    m: &Model<N, W>,
    track: &dyn RailProfile,
    spec: &RunSpec,
) -> Result<(), Failure> {
    create_dir(dir)?;
    let (ss, d) = linear_system::<N, W, S, U>(m, spec.dt)?;
    fn matrix<const R: usize, const C: usize>(
        path: &Path,
        a: &[[f64; C]; R],
    ) -> Result<(), Failure> {
        write_file(path, |w| {
            for row in a {
                let cells: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
                writeln!(w, "{}", cells.join(","))?;
            }
            Ok(())
        })
    }
    matrix(&dir.join("A.csv"), &ss.a)?;
    matrix(&dir.join("B.csv"), &ss.b)?;
    matrix(&dir.join("Ad.csv"), &d.ad)?;
    matrix(&dir.join("Bd.csv"), &d.bd)?;
    let (distance, steps) = crate::plant::run_length(m, track, spec)?;
    let start = track.extent_m().0;
    write_file(&dir.join("inputs.csv"), |w| {
        let names: Vec<String> = (1..=W)
            .map(|i| format!("rail{i}_m"))
            .chain((1..=W).map(|i| format!("rail{i}_rate_m_s")))
            .collect();
        writeln!(w, "time_s,{}", names.join(","))?;
        let mut s = start;
        for k in 0..=steps {
            let v = spec.speed.at(s);
            let u = crate::plant::wheel_inputs::<W, U>(&m.wheel_x, track, s, v);
            let cells: Vec<String> = u.iter().map(|x| format!("{x:e}")).collect();
            writeln!(w, "{:e},{}", k as f64 * spec.dt, cells.join(","))?;
            if s - start >= distance {
                break;
            }
            s = spec.speed.advance(s, spec.dt);
        }
        Ok(())
    })?;
    let states: Vec<String> = m
        .coords
        .iter()
        .map(|c| c.name().to_owned())
        .chain(m.coords.iter().map(|c| format!("{}_vel", c.name())))
        .collect();
    let info = serde_json::json!({
        "model": m.kind.name(),
        "dt_s": spec.dt,
        "hold": "zero-order: u[k] held over [k dt, (k+1) dt)",
        "states": states,
        "inputs": (1..=W).map(|i| format!("rail{i}_m")).chain((1..=W).map(|i| format!("rail{i}_rate_m_s"))).collect::<Vec<_>>(),
        "x0": crate::plant::resting_state::<N, W, S>(
            m,
            &crate::plant::wheel_inputs::<W, U>(&m.wheel_x, track, start, spec.speed.at(start)),
        )
        .to_vec(),
        "equations": "x' = A x + B u (A.csv, B.csv); x[k+1] = Ad x[k] + Bd u[k] (Ad.csv, Bd.csv)",
    });
    write_json(&dir.join("model.json"), &info)
}

/// The human-readable summary.
pub fn summary_table(s: &Summary) -> String {
    use std::fmt::Write as _;
    let mut t = String::new();
    let _ = writeln!(t, "Simulation: {} ({}), {}", s.vehicle, s.model, s.plant);
    let _ = writeln!(
        t,
        "Track: {} ({:.1} m, r.m.s. {:.2} mm, peak {:.2} mm)",
        s.track.source,
        s.track.length_m,
        s.track.rms_m * 1e3,
        s.track.peak_m * 1e3
    );
    let _ = writeln!(
        t,
        "Speed {:.1}–{:.1} km/h, dt {} s, {} steps, {:.2} s",
        s.speed_kmh.min, s.speed_kmh.max, s.dt_s, s.steps, s.duration_s
    );
    if !s.faults.is_empty() {
        let _ = writeln!(t, "Faults: {}", s.faults.join(", "));
    }
    let _ = writeln!(
        t,
        "\n{:<16} {:>12} {:>12} {:>12} {:>12}",
        "coordinate", "peak disp", "rms disp", "peak acc", "rms acc"
    );
    for (name, c) in &s.coordinates {
        let (scale, unit, aunit) = if name.contains("pitch") {
            (1e3, "mrad", "rad/s²")
        } else {
            (1e3, "mm", "m/s²")
        };
        let _ = writeln!(
            t,
            "{:<16} {:>9.3} {:<4}{:>7.3} {:<4}{:>8.4} {:<8}{:>8.4}",
            name,
            c.displacement.peak * scale,
            unit,
            c.displacement.rms * scale,
            unit,
            c.acceleration.peak,
            aunit,
            c.acceleration.rms
        );
    }
    let _ = writeln!(t, "\nCarbody floor vertical acceleration (m/s²):");
    for (name, f) in &s.floor_acceleration {
        let _ = writeln!(
            t,
            "  {:<7} at {:>6.2} m: peak {:.4}, r.m.s. {:.4}",
            name, f.position_m, f.acceleration_m_s2.peak, f.acceleration_m_s2.rms
        );
    }
    if !s.comfort.is_empty() {
        let rows: Vec<(&str, &VerticalComfort)> =
            s.comfort.iter().map(|(k, v)| (k.as_str(), v)).collect();
        let _ = writeln!(t, "\nRide comfort at the carbody floor (vertical):");
        t.push_str(&comfort_table(&rows));
    } else if let Some(note) = &s.comfort_note {
        let _ = writeln!(t, "\nRide comfort not computed: {note}");
    }
    if let Some(contact) = &s.contact {
        for (i, c) in contact.iter().enumerate() {
            match c.first_lift_s {
                Some(t0) => {
                    let _ = writeln!(
                        t,
                        "Wheelset {} lost contact at {:.3} s, {:.4} s in all",
                        i + 1,
                        t0,
                        c.time_lifted_s
                    );
                }
                None => {
                    let _ = writeln!(
                        t,
                        "Wheelset {} kept contact (least force {:.0} N)",
                        i + 1,
                        c.min_force_n
                    );
                }
            }
        }
    }
    t
}
