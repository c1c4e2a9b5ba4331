//! `railmon simulate`: a model running along a track, with its outputs.

use crate::cli::args::{TrackArgs, VehicleArgs};
use crate::error::Failure;
use crate::io::output_set::{given, OutputSet};
use crate::plant::faults::FAULT_NAMES;
use crate::simulation::{simulate, summary_table, SimulationSpec};
use clap::Args;
use std::path::PathBuf;

/// Options of `railmon simulate`.
#[derive(Args, Debug, Clone)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub track: TrackArgs,
    /// Constant speed, km/h (1 to 150).
    #[arg(long, value_name = "KMH", required_unless_present = "speed_profile")]
    pub speed: Option<f64>,
    /// Speed against distance instead: CSV `distance_m,speed_kmh`.
    #[arg(long, value_name = "FILE", conflicts_with = "speed")]
    pub speed_profile: Option<PathBuf>,
    #[command(flatten)]
    pub vehicle: VehicleArgs,
    /// Stop after wheelset 1 has travelled this far, m (default: until the
    /// last wheelset has left the track).
    #[arg(long, value_name = "M", conflicts_with = "duration")]
    pub distance: Option<f64>,
    /// Stop after this long, s.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Time step, s (default 1 ms, finer for models with faster modes; at
    /// most half the period of the fastest mode).
    #[arg(long, value_name = "S")]
    pub dt: Option<f64>,
    /// Scale one suspension element, e.g. `primary.damper.1=0` (repeatable).
    #[arg(long, value_name = "ELEMENT=SCALE", long_help = format!("Scale one suspension element (repeatable). Elements: {FAULT_NAMES}"))]
    pub fault: Vec<String>,
    /// vertical10 only: run the reference plant with nonlinear Hertz contact
    /// (wheels may lift) instead of the linearised contact.
    #[arg(long)]
    pub hertz: bool,
    /// Write the time series, summary.json and plots here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print summary.json on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write the discrete and continuous systems and the input sequence as
    /// CSV, so another tool can rerun the same computation.
    #[arg(long, value_name = "DIR")]
    pub export_model: Option<PathBuf>,
}

impl SimulateArgs {
    pub fn spec(&self) -> SimulationSpec {
        SimulationSpec {
            track: self.track.source(),
            speed: self.speed,
            speed_profile: self.speed_profile.clone(),
            vehicle: self.vehicle.choice(),
            distance: self.distance,
            duration: self.duration,
            dt: self.dt,
            fault: self.fault.clone(),
            hertz: self.hertz,
            out: self.out.clone(),
            export_model: self.export_model.clone(),
        }
    }
}

/// Runs `railmon simulate`.
pub fn run(args: &SimulateArgs) -> Result<(), Failure> {
    let inputs = given(&[
        &args.track.track,
        &args.vehicle.vehicle,
        &args.speed_profile,
    ]);
    // Both directories appear at the end, whole, or not at all.
    let stage = |dir: &Option<PathBuf>, option| {
        dir.as_deref()
            .map(|d| OutputSet::begin(d, option, &inputs))
            .transpose()
    };
    let out_set = stage(&args.out, "--out")?;
    let model_set = stage(&args.export_model, "--export-model")?;
    let mut spec = args.spec();
    spec.out = out_set.as_ref().map(|s| s.path().to_owned());
    spec.export_model = model_set.as_ref().map(|s| s.path().to_owned());
    let out = simulate(&spec)?;
    for set in [out_set, model_set].into_iter().flatten() {
        set.commit()?;
    }
    let wrote = args.out.as_ref().map(|dir| {
        format!(
            "\nWrote {}/timeseries.csv, summary.json, response.png, spectrum.png",
            dir.display()
        )
    });
    crate::io::output::print_summary(
        &out.summary,
        args.json,
        || summary_table(&out.summary),
        wrote,
    )
}
