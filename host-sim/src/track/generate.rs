//! Synthetic track profiles: deterministic shapes and random profiles from
//! the spectra of [`super::spectra`].
//!
//! # Spec grammar (`railmon simulate --synthetic SPEC`, `railmon track generate`)
//!
//! ```text
//! SPEC  = KIND [ ":" ITEM { "," ITEM } ]
//! ITEM  = KEY "=" VALUE
//!       | VALUE                 (only first, only fra's class and german's level)
//! ```
//!
//! Blanks around items are ignored; a key may be given once; unknown keys are
//! errors. Lengths are metres, angles radians. Kinds and their keys:
//!
//! | kind | keys (default) | profile, `x` from 0 |
//! |---|---|---|
//! | `sine` | `wavelength` (0.6), `amplitude` (0.001), `phase` (0.001) | `A sin(2πx/λ − phase)`: thesis eq. 4-69 with `x = v₀t`; defaults are the thesis code's `lbd`, `ha`, `beta` |
//! | `joints` | `amplitude`, `rail_length` (both required) | `A |sin(πx/L_R)|`: thesis eq. 2-1 (`A₀|sin ωt|`, `ω = 2πV/(2L_R)`) in distance; 0 at the joints `x = nL_R`, `A` mid-rail |
//! | `dip` | `depth`, `length` (required), `at` (middle) | `−(d/2)(1 + cos(2π(x − at)/ℓ))` for `|x − at| ≤ ℓ/2`, else 0 |
//! | `hump` | `height`, `length` (required), `at` (middle) | as `dip`, upwards |
//! | `fra` | `class` 1–6 (required), `min_wavelength` (0.05), `max_wavelength` (120) | random, FRA spectrum |
//! | `german` | `level` `low`/`high` (required), `min_wavelength` (0.05), `max_wavelength` (120) | random, German spectrum |
//!
//! Common keys: `length` (the profile's, 1000 m; for `dip` and `hump`, whose
//! `length` is the dip's, the profile's is `track_length`, a name every kind
//! accepts), `spacing` (the smaller of 0.25 m and a
//! sixteenth of the shortest feature: wavelength, rail length, dip length;
//! for random profiles a quarter of `min_wavelength`), `seed` (1; used by the
//! random kinds only). Samples are at `x = i·spacing`, `0 ≤ x ≤ length`.
//!
//! Examples: `sine:wavelength=12,amplitude=0.003`,
//! `joints:amplitude=0.002,rail_length=12`, `dip:depth=0.005,length=2,at=50`,
//! `fra:5`, `fra:class=5,seed=7,length=5000`, `german:low`.
//!
//! # Random profiles
//!
//! Harmonic superposition with random phases (Shinozuka's method):
//! `z(x) = Σ_k √(2 S(Ω_k) ΔΩ) cos(Ω_k x + φ_k)` over the `Ω_k = kΔΩ` inside
//! `2π/max_wavelength ≤ Ω ≤ 2π/min_wavelength`, `φ_k` uniform on `[0, 2π)`
//! from ChaCha8 seeded with `seed`. The sum is evaluated exactly at the
//! samples by one inverse FFT of `N ≥ n` points (`ΔΩ = 2π/(NΔx)`, with `N`
//! also large enough that `ΔΩ ≤ Ω_min/32`); the first `n` samples are kept
//! and their mean removed. Its variance is `Σ S ΔΩ ≈ ∫ S dΩ` over the band.
//! The same spec (including length and spacing) gives the same profile.

use super::file::TrackProfile;
use super::spectra::{GermanLevel, TrackSpectrum};
use super::{MAX_IRREGULARITY_M, MAX_POINTS};
use crate::error::InputError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rustfft::num_complex::Complex;
use rustfft::FftPlanner;
use std::f64::consts::{PI, TAU};
use std::fmt;

const DEFAULT_LENGTH_M: f64 = 1000.0;
const DEFAULT_SEED: u64 = 1;
/// The formulae are fitted to waves of 1.5–300 m, but a rail has shorter
/// ones (roughness, welds); their level continued to 5 cm is a few µm
/// (FRA 5: 2 µm r.m.s. per third octave at 0.1 m), and a profile cut at
/// 1 m leaves a hole in the band the monitor's observers see (at 40 km/h
/// 1 m is 11 Hz, under the bogie's modes), which decides the damper-1
/// hypotheses (docs/monitor.md, "Why the spectral comparison, not a bank of
/// observers").
const DEFAULT_MIN_WAVELENGTH_M: f64 = 0.05;
const DEFAULT_MAX_WAVELENGTH_M: f64 = 120.0;
/// Longest wavelength a random profile may contain, m.
pub const MAX_WAVELENGTH_LIMIT_M: f64 = 1000.0;
const KINDS: [&str; 6] = ["sine", "joints", "dip", "hump", "fra", "german"];
const COMMON: [&str; 4] = ["length", "track_length", "spacing", "seed"];

/// What to generate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SyntheticKind {
    /// `A sin(2πx/λ − phase)` (thesis eq. 4-69).
    Sine {
        wavelength_m: f64,
        amplitude_m: f64,
        phase_rad: f64,
    },
    /// `A |sin(πx/L_R)|` (thesis eq. 2-1 in distance).
    Joints {
        amplitude_m: f64,
        rail_length_m: f64,
    },
    /// A raised-cosine dip of `depth_m`, `length_m` long, centred `at_m`.
    Dip {
        depth_m: f64,
        length_m: f64,
        at_m: f64,
    },
    /// A raised-cosine hump of `height_m`, `length_m` long, centred `at_m`.
    Hump {
        height_m: f64,
        length_m: f64,
        at_m: f64,
    },
    /// A random profile from `spectrum` over a wavelength band.
    Random {
        spectrum: TrackSpectrum,
        min_wavelength_m: f64,
        max_wavelength_m: f64,
    },
}

/// A parsed, checked synthetic-profile spec; [`fmt::Display`] gives its
/// canonical text (every key), which parses back to the same spec.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SyntheticSpec {
    pub kind: SyntheticKind,
    pub length_m: f64,
    pub spacing_m: f64,
    pub seed: u64,
}

struct Items<'a> {
    option: &'a str,
    kind: &'a str,
    items: Vec<(&'a str, &'a str)>,
    used: Vec<&'static str>,
}

impl<'a> Items<'a> {
    fn err(&self, why: impl Into<String>) -> InputError {
        InputError::option(self.option, format!("{}: {}", self.kind, why.into()))
    }

    fn raw(&mut self, key: &'static str) -> Option<&'a str> {
        self.used.push(key);
        self.items.iter().find(|(k, _)| *k == key).map(|(_, v)| *v)
    }

    fn number(&mut self, key: &'static str) -> Result<Option<f64>, InputError> {
        let Some(v) = self.raw(key) else {
            return Ok(None);
        };
        match v.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(Some(x)),
            _ => Err(self.err(format!("{key}={v}: not a finite number"))),
        }
    }

    fn required(&mut self, key: &'static str, what: &str) -> Result<f64, InputError> {
        self.number(key)?
            .ok_or_else(|| self.err(format!("missing {key}=… ({what})")))
    }

    fn positive(&self, key: &str, v: f64) -> Result<f64, InputError> {
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(format!("{key}={v}: must be a positive number of metres")))
        }
    }

    /// `v` within `range` (from [`crate::limits`]), or an error naming `key`.
    fn within(&self, key: &str, v: f64, range: crate::limits::Range) -> Result<f64, InputError> {
        range
            .check(v)
            .map_err(|why| self.err(format!("{key}={}: {why}", crate::limits::shown(v))))
    }

    fn size(&self, key: &str, v: f64) -> Result<f64, InputError> {
        if !(0.0..=MAX_IRREGULARITY_M).contains(&v) {
            return Err(self.err(format!(
                "{key}={v}: must be from 0 to {MAX_IRREGULARITY_M} m (values are metres; millimetres?)"
            )));
        }
        Ok(v)
    }
}

impl SyntheticSpec {
    /// Parses a spec (grammar in the [module docs](self)); errors are keyed
    /// `--synthetic`.
    pub fn parse(text: &str) -> Result<SyntheticSpec, InputError> {
        Self::parse_as(text, "--synthetic")
    }

    /// As [`parse`](Self::parse), with errors keyed `option`.
    pub fn parse_as(text: &str, option: &str) -> Result<SyntheticSpec, InputError> {
        let text = text.trim();
        let (kind, rest) = text.split_once(':').unwrap_or((text, ""));
        let kind = kind.trim();
        let top = |why: String| InputError::option(option, why);
        if !KINDS.contains(&kind) {
            return Err(top(format!(
                "unknown kind '{kind}' in '{text}' (known: {})",
                KINDS.join(", ")
            )));
        }
        let mut items: Vec<(&str, &str)> = Vec::new();
        let rest = rest.trim();
        if !rest.is_empty() {
            for (i, item) in rest.split(',').map(str::trim).enumerate() {
                let (k, v) = match item.split_once('=') {
                    Some((k, v)) => (k.trim(), v.trim()),
                    None if i == 0 && kind == "fra" => ("class", item),
                    None if i == 0 && kind == "german" => ("level", item),
                    None if item.is_empty() => {
                        return Err(top(format!("{kind}: empty item in '{text}'")))
                    }
                    None => {
                        return Err(top(format!(
                            "{kind}: '{item}' is not KEY=VALUE (in '{text}')"
                        )))
                    }
                };
                if v.is_empty() {
                    return Err(top(format!("{kind}: {k}= has no value")));
                }
                if items.iter().any(|(kk, _)| *kk == k) {
                    return Err(top(format!("{kind}: {k} is given twice")));
                }
                items.push((k, v));
            }
        }
        let mut it = Items {
            option,
            kind,
            items,
            used: Vec::new(),
        };
        // Kind-specific keys; also the shortest feature, for the default spacing.
        let (kind_v, feature) = match kind {
            "sine" => {
                let wavelength_m = it.number("wavelength")?.unwrap_or(0.6);
                let amplitude_m = it.number("amplitude")?.unwrap_or(0.001);
                let phase_rad = it.number("phase")?.unwrap_or(0.001);
                it.within("wavelength", wavelength_m, crate::limits::WAVELENGTH_M)?;
                it.size("amplitude", amplitude_m)?;
                it.within("phase", phase_rad, crate::limits::PHASE_RAD)?;
                (
                    SyntheticKind::Sine {
                        wavelength_m,
                        amplitude_m,
                        phase_rad,
                    },
                    wavelength_m / 16.0,
                )
            }
            "joints" => {
                let amplitude_m = it.required("amplitude", "m")?;
                let rail_length_m = it.required("rail_length", "m")?;
                it.size("amplitude", amplitude_m)?;
                it.within("rail_length", rail_length_m, crate::limits::RAIL_LENGTH_M)?;
                (
                    SyntheticKind::Joints {
                        amplitude_m,
                        rail_length_m,
                    },
                    rail_length_m / 16.0,
                )
            }
            "dip" | "hump" => {
                let size_key = if kind == "dip" { "depth" } else { "height" };
                let size = it.required(size_key, "m")?;
                let length_m = it.required("length", "m, of the dip or hump")?;
                let at = it.number("at")?;
                it.size(size_key, size)?;
                it.within("length", length_m, crate::limits::WAVELENGTH_M)?;
                // `at` is resolved once the profile length is known.
                let at_m = at.unwrap_or(f64::NAN);
                let k = if kind == "dip" {
                    SyntheticKind::Dip {
                        depth_m: size,
                        length_m,
                        at_m,
                    }
                } else {
                    SyntheticKind::Hump {
                        height_m: size,
                        length_m,
                        at_m,
                    }
                };
                (k, length_m / 16.0)
            }
            _ => {
                let spectrum = if kind == "fra" {
                    let v = it
                        .raw("class")
                        .ok_or_else(|| it.err("missing the class, 1 to 6 (e.g. fra:5)"))?;
                    v.parse::<u8>()
                        .ok()
                        .and_then(TrackSpectrum::fra)
                        .ok_or_else(|| it.err(format!("class {v}: FRA classes are 1 to 6")))?
                } else {
                    let v = it.raw("level").ok_or_else(|| {
                        it.err("missing the level, low or high (e.g. german:low)")
                    })?;
                    TrackSpectrum::German(GermanLevel::from_name(v).ok_or_else(|| {
                        it.err(format!("level '{v}': German spectra are low or high"))
                    })?)
                };
                let lo = it
                    .number("min_wavelength")?
                    .unwrap_or(DEFAULT_MIN_WAVELENGTH_M);
                let hi = it
                    .number("max_wavelength")?
                    .unwrap_or(DEFAULT_MAX_WAVELENGTH_M);
                it.positive("min_wavelength", lo)?;
                it.positive("max_wavelength", hi)?;
                if hi <= lo {
                    return Err(it.err(format!(
                        "max_wavelength={hi} must be longer than min_wavelength={lo}"
                    )));
                }
                if hi > MAX_WAVELENGTH_LIMIT_M {
                    return Err(it.err(format!(
                        "max_wavelength={hi}: at most {MAX_WAVELENGTH_LIMIT_M} m"
                    )));
                }
                (
                    SyntheticKind::Random {
                        spectrum,
                        min_wavelength_m: lo,
                        max_wavelength_m: hi,
                    },
                    lo / 4.0,
                )
            }
        };
        // The profile's length: `track_length` always, `length` too unless
        // the kind has a `length` of its own (dip, hump).
        let bump_kind = matches!(kind, "dip" | "hump");
        let track_length = it.number("track_length")?;
        let length_key = if bump_kind {
            None
        } else {
            it.number("length")?
        };
        if track_length.is_some() && length_key.is_some() {
            return Err(it.err("length and track_length are the same key: give one"));
        }
        let (length_name, length_m) = match (track_length, length_key) {
            (Some(v), _) => ("track_length", v),
            (None, Some(v)) => ("length", v),
            (None, None) => ("length", DEFAULT_LENGTH_M),
        };
        it.within(length_name, length_m, crate::limits::DISTANCE_M)?;
        let spacing_m = it.number("spacing")?.unwrap_or(feature.min(0.25));
        it.within("spacing", spacing_m, crate::limits::TRACK_SPACING_M)?;
        let seed = match it.raw("seed") {
            None => DEFAULT_SEED,
            Some(v) => v.parse::<u64>().map_err(|_| {
                it.err(format!(
                    "seed={v}: must be a whole number from 0 to {}",
                    u64::MAX
                ))
            })?,
        };
        if let Some((k, _)) = it.items.iter().find(|(k, _)| !it.used.contains(k)) {
            let mut known: Vec<&str> = it
                .used
                .iter()
                .copied()
                .filter(|k| !COMMON.contains(k))
                .collect();
            known.extend(COMMON);
            return Err(it.err(format!("unknown key '{k}' (known: {})", known.join(", "))));
        }
        let points = steps(length_m, spacing_m) + 1.0;
        if points < 2.0 {
            return Err(it.err(format!(
                "spacing={spacing_m} is longer than length={length_m}: fewer than two points"
            )));
        }
        if points > MAX_POINTS as f64 {
            return Err(it.err(format!(
                "length={length_m} at spacing={spacing_m} is {points} points, over railmon's {MAX_POINTS}"
            )));
        }
        // Features must be resolved by the samples (two or more per cycle).
        let nyquist = |key: &str, v: f64| {
            if v < 2.0 * spacing_m {
                Err(it.err(format!(
                    "{key}={v} is shorter than twice spacing={spacing_m}: the samples cannot show it"
                )))
            } else {
                Ok(())
            }
        };
        let mut kind_v = kind_v;
        match &mut kind_v {
            SyntheticKind::Sine { wavelength_m, .. } => nyquist("wavelength", *wavelength_m)?,
            SyntheticKind::Joints { rail_length_m, .. } => nyquist("rail_length", *rail_length_m)?,
            SyntheticKind::Dip {
                length_m: l, at_m, ..
            }
            | SyntheticKind::Hump {
                length_m: l, at_m, ..
            } => {
                nyquist("length", *l)?;
                if at_m.is_nan() {
                    *at_m = length_m / 2.0;
                }
                if *at_m - *l / 2.0 < 0.0 || *at_m + *l / 2.0 > length_m {
                    return Err(it.err(format!(
                        "at={} with length={}: the {kind} must lie within the profile, 0 to {length_m} m",
                        *at_m, *l
                    )));
                }
            }
            SyntheticKind::Random {
                min_wavelength_m, ..
            } => nyquist("min_wavelength", *min_wavelength_m)?,
        }
        Ok(SyntheticSpec {
            kind: kind_v,
            length_m,
            spacing_m,
            seed,
        })
    }

    /// Number of samples: `floor(length/spacing) + 1`.
    pub fn points(&self) -> usize {
        steps(self.length_m, self.spacing_m) as usize + 1
    }
}

/// Whole spacings in a length, forgiving rounding (0.3/0.1 is 3).
fn steps(length_m: f64, spacing_m: f64) -> f64 {
    (length_m / spacing_m + 1e-9).floor()
}

impl fmt::Display for SyntheticSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.kind {
            SyntheticKind::Sine {
                wavelength_m,
                amplitude_m,
                phase_rad,
            } => write!(
                f,
                "sine:wavelength={wavelength_m},amplitude={amplitude_m},phase={phase_rad}"
            )?,
            SyntheticKind::Joints {
                amplitude_m,
                rail_length_m,
            } => write!(
                f,
                "joints:amplitude={amplitude_m},rail_length={rail_length_m}"
            )?,
            SyntheticKind::Dip {
                depth_m,
                length_m,
                at_m,
            } => write!(f, "dip:depth={depth_m},length={length_m},at={at_m}")?,
            SyntheticKind::Hump {
                height_m,
                length_m,
                at_m,
            } => write!(f, "hump:height={height_m},length={length_m},at={at_m}")?,
            SyntheticKind::Random {
                spectrum,
                min_wavelength_m,
                max_wavelength_m,
            } => {
                match spectrum {
                    TrackSpectrum::Fra { class } => write!(f, "fra:class={class}")?,
                    TrackSpectrum::German(level) => write!(f, "german:level={}", level.name())?,
                }
                write!(
                    f,
                    ",min_wavelength={min_wavelength_m},max_wavelength={max_wavelength_m}"
                )?
            }
        }
        let length_key = match self.kind {
            SyntheticKind::Dip { .. } | SyntheticKind::Hump { .. } => "track_length",
            _ => "length",
        };
        write!(
            f,
            ",{length_key}={},spacing={}",
            self.length_m, self.spacing_m
        )?;
        if matches!(self.kind, SyntheticKind::Random { .. }) {
            write!(f, ",seed={}", self.seed)?;
        }
        Ok(())
    }
}

/// A raised-cosine bump of `height` (negative: a dip), `len` long, centred `at`.
fn bump(x: f64, height: f64, len: f64, at: f64) -> f64 {
    let u = (x - at) / len;
    if u.abs() <= 0.5 {
        0.5 * height * (1.0 + (TAU * u).cos())
    } else {
        0.0
    }
}

/// Generates the profile `spec` describes. Metadata records the spec
/// (canonical text), the seed, the method and, for random profiles, the
/// spectrum, its convention and the band's target r.m.s.
pub fn generate(spec: &SyntheticSpec) -> TrackProfile {
    let n = spec.points();
    let dx = spec.spacing_m;
    let distance_m: Vec<f64> = (0..n).map(|i| i as f64 * dx).collect();
    let mut meta: Vec<(String, String)> = vec![
        ("source".into(), "railmon synthetic profile".into()),
        ("synthetic".into(), spec.to_string()),
    ];
    let vertical_m: Vec<f64> = match spec.kind {
        SyntheticKind::Sine {
            wavelength_m,
            amplitude_m,
            phase_rad,
        } => {
            meta.push((
                "shape".into(),
                "A sin(2 pi x / wavelength - phase) (thesis eq. 4-69 with x = v0 t)".into(),
            ));
            distance_m
                .iter()
                .map(|&x| amplitude_m * (TAU * x / wavelength_m - phase_rad).sin())
                .collect()
        }
        SyntheticKind::Joints {
            amplitude_m,
            rail_length_m,
        } => {
            meta.push((
                "shape".into(),
                "A |sin(pi x / rail_length)|: thesis eq. 2-1 in distance; 0 at the joints x = n rail_length".into(),
            ));
            distance_m
                .iter()
                .map(|&x| amplitude_m * (PI * x / rail_length_m).sin().abs())
                .collect()
        }
        SyntheticKind::Dip {
            depth_m,
            length_m,
            at_m,
        } => {
            meta.push((
                "shape".into(),
                "raised-cosine dip -(depth/2)(1 + cos(2 pi (x - at)/length)), |x - at| <= length/2"
                    .into(),
            ));
            distance_m
                .iter()
                .map(|&x| bump(x, -depth_m, length_m, at_m))
                .collect()
        }
        SyntheticKind::Hump {
            height_m,
            length_m,
            at_m,
        } => {
            meta.push((
                "shape".into(),
                "raised-cosine hump (height/2)(1 + cos(2 pi (x - at)/length)), |x - at| <= length/2".into(),
            ));
            distance_m
                .iter()
                .map(|&x| bump(x, height_m, length_m, at_m))
                .collect()
        }
        SyntheticKind::Random {
            spectrum,
            min_wavelength_m,
            max_wavelength_m,
        } => {
            let (z, d_omega) = random_profile(
                &spectrum,
                n,
                dx,
                min_wavelength_m,
                max_wavelength_m,
                spec.seed,
            );
            let sigma = spectrum
                .variance_between_wavelengths(min_wavelength_m, max_wavelength_m)
                .sqrt();
            meta.push(("seed".into(), spec.seed.to_string()));
            meta.push((
                "spectrum".into(),
                format!("{spectrum}, vertical profile; one-sided S(Omega) in m^2/(rad/m), variance = integral of S over Omega in rad/m"),
            ));
            meta.push((
                "method".into(),
                format!(
                    "harmonic superposition, random phases (ChaCha8, seed {}), amplitudes sqrt(2 S dOmega), dOmega = {d_omega:.6e} rad/m, wavelengths {min_wavelength_m} to {max_wavelength_m} m, by inverse FFT; mean removed",
                    spec.seed
                ),
            ));
            meta.push((
                "target_rms".into(),
                format!(
                    "{:.6e} m over {min_wavelength_m} to {max_wavelength_m} m",
                    sigma
                ),
            ));
            z
        }
    };
    meta.push(("spacing".into(), format!("{dx} m")));
    meta.push(("axis".into(), "distance_m from 0, i * spacing".into()));
    let mut p = TrackProfile::new(distance_m, vertical_m);
    p.metadata = meta;
    p
}

/// `n` samples at `dx` of a random profile with spectrum `s` over the band;
/// also returns ΔΩ. See the module docs.
fn random_profile(
    s: &TrackSpectrum,
    n: usize,
    dx: f64,
    min_wavelength_m: f64,
    max_wavelength_m: f64,
    seed: u64,
) -> (Vec<f64>, f64) {
    let omega_lo = TAU / max_wavelength_m;
    let omega_hi = TAU / min_wavelength_m;
    // ΔΩ ≤ Ω_lo/32, i.e. N·Δx ≥ 32 λ_max (capped: 2^22 points).
    let want = ((32.0 * max_wavelength_m / dx).ceil() as usize).min(1 << 22);
    let n_fft = n.max(want).next_power_of_two();
    let d_omega = TAU / (n_fft as f64 * dx);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut buf = vec![Complex::new(0.0, 0.0); n_fft];
    for (k, b) in buf.iter_mut().enumerate().take(n_fft / 2).skip(1) {
        // A phase for every k, in or out of band, so that the band's edges
        // do not shift the phases of the other harmonics.
        let phase = rng.gen::<f64>() * TAU;
        let omega = k as f64 * d_omega;
        if (omega_lo..=omega_hi).contains(&omega) {
            let a = (2.0 * s.psd(omega) * d_omega).sqrt();
            *b = Complex::from_polar(a, phase);
        }
    }
    // Unnormalised inverse: Σ_k X_k e^{+2πi kj/N}; the real part is Σ a_k cos(Ω_k x_j + φ_k).
    FftPlanner::new().plan_fft_inverse(n_fft).process(&mut buf);
    let mut z: Vec<f64> = buf[..n].iter().map(|c| c.re).collect();
    let mean = z.iter().sum::<f64>() / n as f64;
    for v in &mut z {
        *v -= mean;
    }
    (z, d_omega)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn track_spec_canonical_text_round_trips() {
        for text in [
            "sine",
            "sine:wavelength=12,amplitude=0.003",
            "joints:amplitude=0.002,rail_length=12",
            "dip:depth=0.005,length=2,at=50",
            "hump:height=0.004,length=3",
            "fra:5",
            " fra : class=2 , seed=9, length=300 ",
            "german:low",
            "german:level=high,min_wavelength=2,max_wavelength=100,spacing=0.5",
        ] {
            let s = SyntheticSpec::parse(text).unwrap();
            let again = SyntheticSpec::parse(&s.to_string()).unwrap();
            assert_eq!(s, again, "{text} -> {s}");
        }
        let s = SyntheticSpec::parse("hump:height=0.004,length=3,length=40").unwrap_err();
        assert!(s.to_string().contains("twice"), "{s}");
        let s = SyntheticSpec::parse("dip:depth=0.004,length=3").unwrap();
        assert!(s.to_string().contains("at=500,track_length=1000"), "{s}");
        let s = SyntheticSpec::parse("dip:depth=0.004,length=3,track_length=60").unwrap();
        assert_eq!((s.length_m, s.points()), (60.0, 321)); // spacing 3/16 m
        let e = SyntheticSpec::parse("fra:5,length=3,track_length=60").unwrap_err();
        assert!(e.to_string().contains("same key"), "{e}");
    }
}
