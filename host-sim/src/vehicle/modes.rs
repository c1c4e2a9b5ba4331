//! A model's undamped modes and damped poles, as a report, a table and a plot.

use crate::error::Failure;
use crate::vehicle::{AnyModel, Vehicle};
use railmon_core::dynamics::modal::analyse;
use railmon_core::vehicle::model::{Model, ModelKind};
use serde::Serialize;
use std::fmt::Write as _;

/// The machine-readable report (`--json`).
#[derive(Debug, Clone, Serialize)]
pub struct ModesReport {
    pub model: &'static str,
    pub vehicle: String,
    /// Coordinate names, in the order of each mode's `shape`.
    pub coordinates: Vec<&'static str>,
    /// Longitudinal positions of the wheelsets ahead of the carbody centre, m.
    pub wheel_x_m: Vec<f64>,
    pub modes: Vec<ModeRow>,
    pub poles: Vec<PoleRow>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ModeRow {
    pub frequency_hz: f64,
    pub dominant: &'static str,
    /// Share of the modal kinetic energy in the dominant coordinate.
    pub dominant_share: f64,
    /// Damping ratio of the damped pole that belongs to the mode; `null`
    /// for a rigid-body mode, whose pole at 0 has none.
    pub damping_ratio: Option<f64>,
    pub rigid: bool,
    /// Mass-normalised mode shape (`φᵀ M φ = 1`), per coordinate.
    pub shape: Vec<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct PoleRow {
    pub natural_frequency_hz: f64,
    /// `null` for a pole at the origin.
    pub damping_ratio: Option<f64>,
    pub real_rad_s: f64,
    pub imag_rad_s: f64,
}

/// Analyses `kind` of `vehicle`.
pub fn report(vehicle: &Vehicle, kind: ModelKind) -> Result<ModesReport, Failure> {
    let any = AnyModel::build(kind, vehicle)?;
    crate::with_model!(&any, |m, N, W, S, U| rows::<N, W, S, U>(m, vehicle))
}

fn rows<const N: usize, const W: usize, const S: usize, const U: usize>(
    m: &Model<N, W>,
    vehicle: &Vehicle,
) -> Result<ModesReport, Failure> {
    let a = analyse::<N, W, S, U>(m)
        .map_err(|e| Failure::Other(format!("modal analysis of {} failed: {e}", vehicle.name)))?;
    Ok(ModesReport {
        model: m.kind.name(),
        vehicle: vehicle.name.clone(),
        coordinates: m.coords.iter().map(|c| c.name()).collect(),
        wheel_x_m: m.wheel_x.to_vec(),
        modes: a
            .modes
            .iter()
            .map(|md| ModeRow {
                frequency_hz: md.frequency_hz,
                dominant: m.coords[md.dominant].name(),
                dominant_share: md.dominant_share,
                damping_ratio: md.damping_ratio,
                rigid: md.rigid,
                shape: md.shape.to_vec(),
            })
            .collect(),
        poles: a
            .poles
            .iter()
            .map(|p| PoleRow {
                natural_frequency_hz: p.natural_frequency_hz,
                damping_ratio: p.damping_ratio,
                real_rad_s: p.s.re,
                imag_rad_s: p.s.im,
            })
            .collect(),
    })
}

/// The human-readable table.
pub fn table(r: &ModesReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Undamped modes of {} ({}, {} coordinates)",
        r.vehicle,
        r.model,
        r.modes.len()
    );
    let _ = writeln!(
        s,
        "{:>3}  {:>12}  {:<15} {:>6}  {:>13}",
        "#", "frequency Hz", "dominant", "share", "damping ratio"
    );
    for (i, m) in r.modes.iter().enumerate() {
        let zeta = match m.damping_ratio {
            Some(z) => format!("{z:.4}"),
            None => "rigid".into(),
        };
        let _ = writeln!(
            s,
            "{:>3}  {:>12.4}  {:<15} {:>6.2}  {:>13}",
            i + 1,
            m.frequency_hz,
            m.dominant,
            m.dominant_share,
            zeta
        );
    }
    let _ = writeln!(s, "\nDamped poles (eigenvalues of the state matrix)");
    let _ = writeln!(
        s,
        "{:>3}  {:>12}  {:>13}  {:>13}  {:>13}",
        "#", "natural Hz", "damping ratio", "real rad/s", "imag rad/s"
    );
    for (i, p) in r.poles.iter().enumerate() {
        let zeta = p
            .damping_ratio
            .map_or_else(|| "-".into(), |z| format!("{z:.4}"));
        let _ = writeln!(
            s,
            "{:>3}  {:>12.4}  {:>13}  {:>13.4}  {:>13.4}",
            i + 1,
            p.natural_frequency_hz,
            zeta,
            p.real_rad_s,
            p.imag_rad_s
        );
    }
    s
}

/// Draws every elastic mode's shape in side view, one chart per mode:
/// carbody, bogies and wheelsets displaced by the (scaled) mode, with the
/// vehicle at rest for reference. Heights are schematic (carbody 2 m, bogie
/// frames 0.7 m, axles at 0.33 m above rail); the largest displacement of
/// any body end is drawn as 0.4 m.
pub fn plot(report: &ModesReport, path: &std::path::Path) -> Result<(), Failure> {
    use crate::plot::{write_png, Chart};
    let coord = |shape: &[f64], name: &str| {
        report
            .coordinates
            .iter()
            .position(|c| *c == name)
            .map_or(0.0, |i| shape[i])
    };
    let wx = &report.wheel_x_m;
    let span = wx.iter().fold(0.0f64, |m, x| m.max(x.abs())) + 1.5;
    let bogies: Vec<(usize, f64, f64)> = if wx.len() == 4 {
        (0..2)
            .map(|j| {
                let centre = 0.5 * (wx[2 * j] + wx[2 * j + 1]);
                (j + 1, centre, 0.5 * (wx[2 * j] - wx[2 * j + 1]) + 0.4)
            })
            .collect()
    } else {
        Vec::new()
    };
    struct Drawn {
        title: String,
        lines: Vec<(&'static str, Vec<f64>, Vec<f64>)>,
    }
    let mut drawn = Vec::new();
    for (i, mode) in report.modes.iter().enumerate().filter(|(_, m)| !m.rigid) {
        let sh = &mode.shape;
        // The largest displacement of any drawn point (body ends move by
        // z ± a θ and x), so pitch and bounce modes are drawn alike.
        let moved = |x: f64, z: f64, th: f64, half: f64| x.abs().max(z.abs() + half * th.abs());
        let mut largest = moved(
            coord(sh, "carbody_x"),
            coord(sh, "carbody_z"),
            coord(sh, "carbody_pitch"),
            span,
        );
        for &(j, _, half) in &bogies {
            let b = |q: &str| coord(sh, &format!("bogie{j}_{q}"));
            largest = largest.max(moved(b("x"), b("z"), b("pitch"), half));
        }
        for n in 1..=wx.len() {
            let w = |q: &str| coord(sh, &format!("wheelset{n}_{q}"));
            largest = largest.max(moved(w("x"), w("z"), 0.0, 0.0));
        }
        let k = if largest > 0.0 { 0.4 / largest } else { 0.0 };
        // A body's outline: points along x at height h, moved by (x, z, θ).
        let body = |x0: f64,
                    half: f64,
                    h: f64,
                    x: f64,
                    z: f64,
                    th: f64,
                    xs: &mut Vec<f64>,
                    ys: &mut Vec<f64>| {
            for a in [-half, half] {
                xs.push(x0 + a + k * x);
                ys.push(h + k * (z + a * th));
            }
            xs.push(f64::NAN);
            ys.push(f64::NAN);
        };
        let (mut cx, mut cy, mut rx, mut ry) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        body(
            0.0,
            span,
            2.0,
            coord(sh, "carbody_x"),
            coord(sh, "carbody_z"),
            coord(sh, "carbody_pitch"),
            &mut cx,
            &mut cy,
        );
        body(0.0, span, 2.0, 0.0, 0.0, 0.0, &mut rx, &mut ry);
        let (mut bx, mut by) = (Vec::new(), Vec::new());
        for &(j, centre, half) in &bogies {
            body(
                centre,
                half,
                0.7,
                coord(sh, &format!("bogie{j}_x")),
                coord(sh, &format!("bogie{j}_z")),
                coord(sh, &format!("bogie{j}_pitch")),
                &mut bx,
                &mut by,
            );
            body(centre, half, 0.7, 0.0, 0.0, 0.0, &mut rx, &mut ry);
        }
        let (mut wxs, mut wys) = (Vec::new(), Vec::new());
        for (n, &x) in wx.iter().enumerate() {
            let name = format!("wheelset{}", n + 1);
            body(
                x,
                0.33,
                0.33,
                coord(sh, &format!("{name}_x")),
                coord(sh, &format!("{name}_z")),
                0.0,
                &mut wxs,
                &mut wys,
            );
            body(x, 0.33, 0.33, 0.0, 0.0, 0.0, &mut rx, &mut ry);
        }
        let zeta = mode
            .damping_ratio
            .map_or_else(String::new, |z| format!(", ζ = {z:.3}"));
        drawn.push(Drawn {
            title: format!(
                "Mode {}: {:.3} Hz, {}{zeta}",
                i + 1,
                mode.frequency_hz,
                mode.dominant
            ),
            lines: vec![
                ("at rest", rx, ry),
                ("carbody", cx, cy),
                ("bogies", bx, by),
                ("wheelsets", wxs, wys),
            ],
        });
    }
    let charts: Vec<Chart> = drawn
        .iter()
        .map(|d| {
            let mut c = Chart::new(
                &d.title,
                "Position ahead of the carbody centre (m)",
                "Height, schematic (m)",
            );
            for (label, x, y) in &d.lines {
                if !x.is_empty() {
                    c = c.with_series(label, x, y);
                }
            }
            c
        })
        .collect();
    if charts.is_empty() {
        return Err(Failure::Other("no elastic modes to draw".into()));
    }
    write_png(path, &charts, 1000, 300).map_err(Failure::from)
}
