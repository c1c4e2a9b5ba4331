//! Vehicle files: TOML, whole vehicle in side view, SI units.
//!
//! The accepted keys are exactly railmon-core's `Param` keys (`table.field`)
//! plus the top-level strings `name` and `source`; anything else is an error,
//! so typos are caught. Values are numbers (integers are accepted). Errors
//! name the file, the line and the key.

use crate::error::InputError;
use railmon_core::vehicle::params::{Param, ParamError, VehicleParams};
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml_edit::{ImDocument, Item, TableLike};

/// A parsed vehicle file: its parameters, and where each key stood.
#[derive(Debug, Clone)]
pub struct VehicleFile {
    pub path: PathBuf,
    pub name: String,
    pub source: Option<String>,
    pub params: VehicleParams,
    text: String,
    spans: BTreeMap<Param, Range<usize>>,
}

impl VehicleFile {
    /// Reads and parses `path`.
    pub fn read(path: &Path) -> Result<Self, InputError> {
        crate::limits::check_input_file(path)?;
        let text = std::fs::read_to_string(path)
            .map_err(|e| InputError::new(path, None, None, format!("cannot read: {e}")))?;
        Self::parse(path, text)
    }

    /// Parses `text` as if read from `path`.
    pub fn parse(path: &Path, text: String) -> Result<Self, InputError> {
        let err = |span: Option<Range<usize>>, key: Option<&str>, why: String| {
            InputError::new(path, span.map(|s| line_of(&text, s.start)), key, why)
        };
        let doc = ImDocument::parse(text.as_str()).map_err(|e| {
            err(
                e.span(),
                None,
                format!("not valid TOML: {}", e.message().trim()),
            )
        })?;
        let mut name = None;
        let mut source = None;
        let mut params = VehicleParams::new();
        let mut spans = BTreeMap::new();
        for (key, item) in doc.as_table().iter() {
            let span = doc
                .as_table()
                .key(key)
                .and_then(|k| k.span())
                .or_else(|| item.span());
            match key {
                "name" | "source" => {
                    let s = item.as_str().ok_or_else(|| {
                        err(
                            span.clone(),
                            Some(key),
                            format!("expected a string, found {}", item.type_name()),
                        )
                    })?;
                    if key == "name" {
                        name = Some(s.to_owned());
                    } else {
                        source = Some(s.to_owned());
                    }
                }
                table_name => {
                    let table = table_of(item).ok_or_else(|| {
                        let known = known_tables().join(", ");
                        if known_tables().contains(&table_name) {
                            err(
                                span.clone(),
                                Some(key),
                                format!("expected a table, found {}", item.type_name()),
                            )
                        } else {
                            err(
                                span.clone(),
                                Some(key),
                                format!("unknown key (known: name, source, {known})"),
                            )
                        }
                    })?;
                    if !known_tables().contains(&table_name) {
                        let known = known_tables().join(", ");
                        return Err(err(
                            span,
                            Some(key),
                            format!("unknown table (known: {known})"),
                        ));
                    }
                    for (field, value) in table.iter() {
                        let full = format!("{table_name}.{field}");
                        let span = table
                            .key(field)
                            .and_then(|k| k.span())
                            .or_else(|| value.span());
                        let param = Param::from_key(&full).ok_or_else(|| {
                            err(
                                span.clone(),
                                Some(&full),
                                format!(
                                    "unknown key (known in [{table_name}]: {})",
                                    known_fields(table_name).join(", ")
                                ),
                            )
                        })?;
                        let v = number_of(value).ok_or_else(|| {
                            err(
                                span.clone(),
                                Some(&full),
                                format!("expected a number, found {}", value.type_name()),
                            )
                        })?;
                        let v = crate::limits::vehicle(param)
                            .check(v)
                            .map_err(|why| err(span.clone(), Some(&full), why))?;
                        params.set(param, Some(v));
                        if let Some(s) = span {
                            spans.insert(param, s);
                        }
                    }
                }
            }
        }
        let name = name.unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "vehicle".into())
        });
        Ok(Self {
            path: path.to_owned(),
            name,
            source,
            params,
            text,
            spans,
        })
    }

    /// Turns a model's parameter complaint into an error at the key's line.
    pub fn locate(&self, e: &ParamError) -> InputError {
        let line = self
            .spans
            .get(&e.param)
            .map(|s| line_of(&self.text, s.start));
        let why = e.to_string();
        // ParamError's text starts with the key; keep only the reason.
        let reason = why
            .strip_prefix(e.param.key())
            .map(|r| r.trim_start_matches(':').trim())
            .unwrap_or(&why)
            .to_owned();
        InputError::new(&self.path, line, Some(e.param.key()), reason)
    }
}

fn table_of(item: &Item) -> Option<&dyn TableLike> {
    item.as_table_like()
}

fn number_of(item: &Item) -> Option<f64> {
    item.as_float()
        .or_else(|| item.as_integer().map(|i| i as f64))
}

fn known_tables() -> Vec<&'static str> {
    let mut v: Vec<&str> = Param::ALL
        .iter()
        .map(|p| p.key().split('.').next().unwrap_or_default())
        .collect();
    v.dedup();
    v
}

fn known_fields(table: &str) -> Vec<&'static str> {
    Param::ALL
        .iter()
        .filter_map(|p| p.key().strip_prefix(table)?.strip_prefix('.'))
        .collect()
}

/// 1-based line number of byte offset `at`.
fn line_of(text: &str, at: usize) -> usize {
    text.as_bytes()[..at.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<VehicleFile, InputError> {
        VehicleFile::parse(Path::new("car.toml"), text.to_owned())
    }

    #[test]
    fn reads_the_documented_keys() {
        let f = parse(
            "name = \"x\"\n[carbody]\nmass_kg = 17500\npitch_inertia_kgm2 = 1.2e6\n[geometry]\nhalf_bogie_spacing_m = 5.9\n",
        )
        .unwrap();
        assert_eq!(f.name, "x");
        assert_eq!(f.params.get(Param::CarbodyMass), Some(17500.0));
        assert_eq!(f.params.get(Param::HalfBogieSpacing), Some(5.9));
        assert_eq!(f.params.get(Param::BogieMass), None);
    }

    #[test]
    fn unknown_key_names_line_and_key() {
        let e = parse("[carbody]\nmass_kg = 17500.0\nmas_kg = 2.0\n").unwrap_err();
        let s = e.to_string();
        assert!(
            s.starts_with("car.toml:3: carbody.mas_kg: unknown key"),
            "{s}"
        );
    }

    #[test]
    fn unknown_table_and_wrong_type() {
        let e = parse("[carbdy]\nmass_kg = 1.0\n").unwrap_err().to_string();
        assert!(e.starts_with("car.toml:1: carbdy: unknown table"), "{e}");
        let e = parse("[carbody]\nmass_kg = \"heavy\"\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("car.toml:2: carbody.mass_kg: expected a number, found string"),
            "{e}"
        );
    }

    #[test]
    fn bad_toml_names_the_line() {
        let e = parse("[carbody]\nmass_kg = = 3\n").unwrap_err().to_string();
        assert!(e.starts_with("car.toml:2: not valid TOML"), "{e}");
        assert_eq!(e.lines().count(), 1, "one line: {e}");
    }

    #[test]
    fn a_value_outside_its_range_is_refused_at_its_line() {
        for (value, shown) in [("-5.0", "-5"), ("1e300", "1e300"), ("nan", "NaN")] {
            let text = format!("[carbody]\npitch_inertia_kgm2 = 320000.0\nmass_kg = {value}\n");
            let e = parse(&text).unwrap_err().to_string();
            assert_eq!(
                e,
                format!(
                    "car.toml:3: carbody.mass_kg: {shown} kg is outside the accepted 1000 to 100000 kg"
                )
            );
        }
    }

    #[test]
    fn parameter_errors_point_at_their_line() {
        let f = parse("[carbody]\npitch_inertia_kgm2 = 320000.0\nmass_kg = 17500.0\n").unwrap();
        let err = f.params.require(Param::BogieMass).unwrap_err();
        let s = f.locate(&err).to_string();
        assert_eq!(
            s,
            "car.toml: bogie.mass_kg: missing, and the model needs it"
        );
        let err = railmon_core::vehicle::params::ParamError {
            param: Param::CarbodyMass,
            problem: railmon_core::vehicle::params::Problem::NotFinite,
        };
        assert_eq!(
            f.locate(&err).to_string(),
            "car.toml:3: carbody.mass_kg: must be a finite number"
        );
    }
}
