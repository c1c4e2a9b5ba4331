//! What railmon accepts as physical input, and how much work it takes on.
//!
//! The ranges are what a light-rail car and its track can be, with an order
//! of magnitude to spare where designs differ: a value outside is a typo or
//! wrong units, never a vehicle. Every command checks its inputs against
//! them at its boundary (exit 2, naming the file, line, key or option), and
//! sizes a run before it starts: steps, memory and output are refused up
//! front, with the limit named, when over the limits here.
//!
//! Vehicle ranges bracket the AALRT car (thesis Tables 3-1 to 3-8), the
//! thesis code's numbers and the light-rail and tram values of Iwnicki (ed.),
//! *Handbook of Railway Vehicle Dynamics*, 2006, ch. 4 and 8 (a carbody of
//! 10–40 t, bogies of 2–7 t, wheels of 0.25–0.45 m radius, primary
//! stiffness 0.5–5 MN/m and secondary 0.2–2 MN/m per bogie side pair).

use crate::error::InputError;
use railmon_core::vehicle::params::Param;

/// A closed range of acceptable values, in `unit`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub min: f64,
    pub max: f64,
    pub unit: &'static str,
}

impl Range {
    pub const fn new(min: f64, max: f64, unit: &'static str) -> Self {
        Self { min, max, unit }
    }

    pub fn contains(&self, v: f64) -> bool {
        v.is_finite() && (self.min..=self.max).contains(&v)
    }

    /// `v`, or why it is refused (for a message that names its source).
    pub fn check(&self, v: f64) -> Result<f64, String> {
        if self.contains(v) {
            Ok(v)
        } else {
            Err(format!(
                "{} {} is outside the accepted {} to {} {}",
                shown(v),
                self.unit,
                shown(self.min),
                shown(self.max),
                self.unit
            ))
        }
    }

    /// `v`, or an error naming `option`.
    pub fn option(&self, option: &str, v: f64) -> Result<f64, InputError> {
        self.check(v).map_err(|why| InputError::option(option, why))
    }
}

/// `v` as a person writes it: plain, or in e-notation when very large or
/// small (1e300, not 301 digits).
pub fn shown(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-3..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The accepted range of a vehicle parameter (SI, per the key's unit).
pub const fn vehicle(param: Param) -> Range {
    use Param::*;
    match param {
        CarbodyMass => Range::new(1e3, 1e5, "kg"),
        CarbodyPitchInertia => Range::new(1e3, 1e7, "kg m²"),
        BogieMass => Range::new(100.0, 2e4, "kg"),
        BogiePitchInertia => Range::new(10.0, 1e5, "kg m²"),
        BogieHalfWheelbase => Range::new(0.3, 2.0, "m"),
        BogieLongitudinalSpringHeight | TwoAxleLongitudinalSpringHeight => {
            Range::new(0.0, 3.0, "m")
        }
        WheelsetMass => Range::new(100.0, 5e3, "kg"),
        WheelsetSpinInertia => Range::new(1.0, 1e3, "kg m²"),
        WheelsetRadius => Range::new(0.15, 0.6, "m"),
        PrimaryVerticalStiffness => Range::new(1e4, 1e9, "N/m"),
        PrimaryLongitudinalStiffness => Range::new(1e4, 1e10, "N/m"),
        SecondaryVerticalStiffness => Range::new(1e4, 1e8, "N/m"),
        PrimaryVerticalDamping
        | PrimaryLongitudinalDamping
        | SecondaryVerticalDamping
        | ContactDamping => Range::new(0.0, 1e7, "N s/m"),
        HalfBogieSpacing | TwoAxleHalfWheelbase => Range::new(1.0, 20.0, "m"),
        ContactStiffness => Range::new(1e7, 1e11, "N/m"),
    }
}

/// A constant running speed (light rail runs at up to 70–100 km/h).
pub const SPEED_KMH: Range = Range::new(1.0, 150.0, "km/h");
/// A point of a speed profile: slower, as a tram creeps into a stop; the
/// run is sized by the profile's real duration.
pub const PROFILE_SPEED_KMH: Range = Range::new(0.1, 150.0, "km/h");
/// A run's `--distance` (a long line is tens of km).
pub const DISTANCE_M: Range = Range::new(0.01, 1e6, "m");
/// A run's `--duration` (a day of service at most).
pub const DURATION_S: Range = Range::new(1e-3, 86_400.0, "s");
/// A time step (above it, the model's fastest mode is the limit).
pub const MIN_DT_S: f64 = 1e-6;
/// The step between a track file's points.
pub const TRACK_SPACING_M: Range = Range::new(1e-3, 100.0, "m");
/// A wave of a synthetic track (corrugation's centimetres to the D3 band's
/// 200 m, with margin), or a dip's or hump's length.
pub const WAVELENGTH_M: Range = Range::new(0.01, 1000.0, "m");
/// A synthetic sine's phase: one turn either way.
pub const PHASE_RAD: Range = Range::new(-core::f64::consts::TAU, core::f64::consts::TAU, "rad");
/// A jointed rail's length (12 to 120 m rolled, with margin).
pub const RAIL_LENGTH_M: Range = Range::new(1.0, 200.0, "m");
/// A position fix's uncertainty (1σ): a survey receiver's centimetres to a
/// poor phone's tens of metres.
pub const GPS_SIGMA_M: Range = Range::new(0.01, 100.0, "m");
/// A track file's distances (chainage of a network), in magnitude.
pub const MAX_TRACK_DISTANCE_M: f64 = 1e7;

/// Steps one run may take.
pub const MAX_RUN_STEPS: f64 = 5e8;
/// Memory one run may hold (its recording and series), bytes.
pub const MAX_RUN_MEMORY_BYTES: f64 = 4.0 * 1024.0 * 1024.0 * 1024.0;
/// One output file's size, bytes.
pub const MAX_OUTPUT_FILE_BYTES: f64 = 4.0e9;

/// An input file railmon reads whole into memory, bytes.
pub const MAX_INPUT_FILE_BYTES: u64 = 256 * 1024 * 1024;

/// Refuses a file to be read whole that is over [`MAX_INPUT_FILE_BYTES`].
/// A device, a pipe or a directory (which may never end, or block) is
/// refused too.
pub fn check_input_file(path: &std::path::Path) -> Result<(), InputError> {
    check_input_file_kind(path)?;
    match std::fs::metadata(path) {
        Ok(m) if m.len() > MAX_INPUT_FILE_BYTES => Err(InputError::new(
            path,
            None,
            None,
            format!(
                "{:.0} MiB is over the {} MiB railmon reads into memory",
                m.len() as f64 / 1024f64.powi(2),
                MAX_INPUT_FILE_BYTES / 1024 / 1024
            ),
        )),
        _ => Ok(()), // absent or not a file: the read says why
    }
}

/// Refuses a file read as a stream that is not a regular file (a device or
/// a pipe may never end).
pub fn check_input_file_kind(path: &std::path::Path) -> Result<(), InputError> {
    match std::fs::metadata(path) {
        Ok(m) if !m.is_file() => Err(InputError::new(
            path,
            None,
            None,
            "is not a regular file (a directory, a device or a pipe): give a file",
        )),
        _ => Ok(()),
    }
}

/// Refuses a run that would hold `bytes` in memory, blaming `option`.
pub fn check_memory(option: &str, bytes: f64, what: &str) -> Result<(), InputError> {
    if bytes <= MAX_RUN_MEMORY_BYTES {
        return Ok(());
    }
    Err(InputError::option(
        option,
        format!(
            "the run would hold {:.2} GiB of {what} in memory; at most {:.0} GiB: shorten the run",
            bytes / 1024f64.powi(3),
            MAX_RUN_MEMORY_BYTES / 1024f64.powi(3)
        ),
    ))
}

/// Refuses an output file of about `bytes`, blaming `option`.
pub fn check_output(option: &str, bytes: f64, file: &str) -> Result<(), InputError> {
    if bytes <= MAX_OUTPUT_FILE_BYTES {
        return Ok(());
    }
    Err(InputError::option(
        option,
        format!(
            "{file} would be about {:.1} GB; at most {:.0} GB: shorten the run",
            bytes / 1e9,
            MAX_OUTPUT_FILE_BYTES / 1e9
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_is_inside_the_ranges() {
        for preset in railmon_core::vehicle::presets::ALL {
            for p in Param::ALL {
                if let Some(v) = preset.params.get(p) {
                    assert!(vehicle(p).contains(v), "{}: {p} = {v}", preset.name);
                }
            }
        }
    }

    #[test]
    fn a_range_refuses_what_is_not_a_finite_value_inside() {
        let r = vehicle(Param::CarbodyMass);
        assert_eq!(r.check(17_500.0), Ok(17_500.0));
        for v in [f64::NAN, f64::INFINITY, -1.0, 0.0, 1e300, 999.0, 1e5 + 1.0] {
            let e = r.check(v).unwrap_err();
            assert!(e.contains("1000 to 100000 kg"), "{e}");
        }
    }
}
