//! `railmon separability`: which of bogie 1's suspension faults the board
//! can tell from a healthy car, and how soon (see
//! [`crate::evaluation::separability`]).

use crate::error::{Failure, InputError};
use crate::evaluation::separability::{rows, table, Second};
use crate::io::output::print_stdout;
use crate::vehicle::Vehicle;
use clap::Args;
use std::path::PathBuf;

/// Options of `railmon separability`.
#[derive(Args, Debug, Clone)]
pub struct SeparabilityArgs {
    /// Built-in vehicle (aalrt, thesis).
    #[arg(long, value_name = "NAME", conflicts_with = "vehicle")]
    pub preset: Option<String>,
    /// Vehicle file (TOML, SI units).
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
    /// Speeds, km/h, comma-separated.
    #[arg(long, default_value = "20,40,70", value_name = "LIST")]
    pub speeds: String,
    /// How far a healthy vehicle's masses, inertias, stiffnesses and
    /// dampings may be off the design's, percent.
    #[arg(long, default_value_t = 10.0, value_name = "PCT")]
    pub tolerance: f64,
    /// The board's second channel: `tilt` (the monitor as built: the
    /// bogie's tilt from the forward axis) or, as a what-if, `carbody` (an
    /// accelerometer on the carbody floor above bogie 1) or `bogie-rear` (a
    /// second head on bogie 1's frame above wheelset 2).
    #[arg(long, value_enum, default_value = "tilt")]
    pub second: Second,
    /// The rail without waves shorter than this, m (the track spectra's
    /// band stops at about 1 m; the generator's `min_wavelength`).
    #[arg(long, value_name = "M")]
    pub min_wavelength: Option<f64>,
    /// Print JSON lines instead of a table.
    #[arg(long)]
    pub json: bool,
}

fn parse_speeds(text: &str) -> Result<Vec<f64>, InputError> {
    text.split(',')
        .map(|s| {
            let v: f64 = s
                .trim()
                .parse()
                .map_err(|_| InputError::option("--speeds", format!("'{s}' is not a number")))?;
            // (Below 10 km/h the what-if's tenth-bin kernel, periodic over
            // 10.24 s of lag, would alias the bogies' cross term back in.)
            if v.is_finite() && (10.0..=200.0).contains(&v) {
                Ok(v)
            } else {
                Err(InputError::option(
                    "--speeds",
                    format!("{v} km/h is not in [10, 200]"),
                ))
            }
        })
        .collect()
}

/// Runs `railmon separability`.
pub fn run(args: &SeparabilityArgs) -> Result<(), Failure> {
    let vehicle = Vehicle::choose(args.preset.as_deref(), args.vehicle.as_ref())?;
    // The monitor's model, checked where its values came from.
    railmon_core::vehicle::model::vertical6(&vehicle.params)
        .map_err(|e| vehicle.param_error(&e))?;
    let speeds = parse_speeds(&args.speeds)?;
    if !(args.tolerance.is_finite() && (0.0..=50.0).contains(&args.tolerance)) {
        return Err(InputError::option("--tolerance", "must be in [0, 50] percent").into());
    }
    if let Some(m) = args.min_wavelength {
        if !(m.is_finite() && (0.01..=25.0).contains(&m)) {
            return Err(InputError::option("--min-wavelength", "must be in [0.01, 25] m").into());
        }
    }
    let rows = rows(
        &vehicle.params,
        &speeds,
        args.tolerance,
        args.second,
        args.min_wavelength,
    )?;
    if args.json {
        let mut text = String::new();
        for r in &rows {
            text += &serde_json::to_string(r).map_err(|e| Failure::Other(e.to_string()))?;
            text.push('\n');
        }
        print_stdout(&text)
    } else {
        print_stdout(&table(&rows, args.tolerance))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speeds_are_checked() {
        assert_eq!(parse_speeds("20, 40").unwrap(), vec![20.0, 40.0]);
        for bad in ["", "forty", "0", "5", "40,nan", "500"] {
            assert!(parse_speeds(bad).is_err(), "{bad}");
        }
    }
}
