//! How a sensor's axes sit in the vehicle, as `railmon record --mounting`
//! and ride files' `# mounting:` write it.

use railmon_firmware::adxl355::{Mounting as AxisMounting, MountingError, SignedAxis};

/// `x,y,z`: the signed sensor axis (`+x`, `-Y`, `z`...) each vehicle axis
/// is read from; the reason if it is not one.
pub fn parse_mounting(text: &str) -> Result<AxisMounting, String> {
    let axes: Vec<&str> = text.split(',').map(str::trim).collect();
    let [x, y, z] = axes[..] else {
        return Err(format!(
            "'{text}': give three signed sensor axes for vehicle x, y, z, e.g. +x,+y,+z"
        ));
    };
    let one = |s: &str| -> Result<SignedAxis, String> {
        let (minus, letter) = match s.as_bytes() {
            [b'-', l] => (true, *l),
            [b'+', l] | [l] => (false, *l),
            _ => return Err(format!("'{s}' is not a signed axis (+x, -y, z...)")),
        };
        Ok(match (letter.to_ascii_lowercase(), minus) {
            (b'x', false) => SignedAxis::PlusX,
            (b'x', true) => SignedAxis::MinusX,
            (b'y', false) => SignedAxis::PlusY,
            (b'y', true) => SignedAxis::MinusY,
            (b'z', false) => SignedAxis::PlusZ,
            (b'z', true) => SignedAxis::MinusZ,
            _ => return Err(format!("'{s}' is not a signed axis (+x, -y, z...)")),
        })
    };
    AxisMounting::new(one(x)?, one(y)?, one(z)?)
        .map_err(|MountingError::RepeatedAxis(a)| format!("'{text}' reads sensor axis {a} twice"))
}
