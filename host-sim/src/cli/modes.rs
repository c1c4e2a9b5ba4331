//! `railmon modes` and `railmon preset`: a vehicle's modes, and a built-in
//! vehicle as a file to start one's own.

use crate::cli::args::VehicleArgs;
use crate::error::Failure;
use crate::vehicle::modes;
use crate::vehicle::preset_file::to_toml;
use crate::vehicle::preset_named;
use clap::Args;

/// Options of `railmon modes`.
#[derive(Args)]
pub struct ModesArgs {
    #[command(flatten)]
    vehicle: VehicleArgs,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    json: bool,
    /// Draw the mode shapes to a PNG (default modes.png).
    #[arg(long, value_name = "FILE", num_args = 0..=1, default_missing_value = "modes.png")]
    plot: Option<std::path::PathBuf>,
}

/// Runs `railmon modes`.
pub fn run_modes(args: &ModesArgs) -> Result<(), Failure> {
    if let (Some(plot), Some(input)) = (&args.plot, &args.vehicle.vehicle) {
        crate::io::output::not_an_input(plot, "--plot", &[input])?;
    }
    let (vehicle, kind) = args.vehicle.choice().resolve()?;
    let report = modes::report(&vehicle, kind)?;
    if args.json {
        let text = serde_json::to_string(&report).map_err(|e| Failure::Other(e.to_string()))?;
        crate::say!("{text}\n");
    } else {
        crate::say!("{}", modes::table(&report));
    }
    if let Some(path) = &args.plot {
        modes::plot(&report, path)?;
        if !args.json {
            crate::say!("\nMode shapes drawn to {}\n", path.display());
        }
    }
    Ok(())
}

/// Runs `railmon preset NAME`.
pub fn run_preset(name: &str) -> Result<(), Failure> {
    let preset = preset_named(name)?;
    crate::say!("{}", to_toml(preset));
    Ok(())
}
