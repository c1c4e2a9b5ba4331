//! `railmon rerun --model DIR`: reruns a system exported with
//! `railmon simulate --export-model DIR` — `x[k+1] = Ad x[k] + Bd u[k]` from
//! `x[0]` over `inputs.csv` — and times the loop. It is the computation
//! another tool (SciPy's `dlsim`, `lsim`) reruns from the same files, so
//! `scripts/bench_scipy.py` can compare them side by side.

use crate::error::{Failure, InputError};
use crate::io::output::{not_an_input, write_file};
use clap::Args;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Most timed repeats of the loop.
pub const MAX_REPEAT: usize = 1000;
/// Most steps × repeats one rerun runs (about a minute at 200 ns a step).
pub const MAX_STEPS: usize = 300_000_000;
/// Most state values one rerun keeps, 8 bytes each (400 MB).
pub const MAX_STATE_VALUES: usize = 50_000_000;

/// Options of `railmon rerun`.
#[derive(Args, Debug, Clone)]
pub struct RerunArgs {
    /// Directory written by `railmon simulate --export-model`.
    #[arg(long, value_name = "DIR")]
    pub model: PathBuf,
    /// Write the states (one row per step, model.json's state order) here.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Time the loop this many times and report the fastest.
    #[arg(long, default_value_t = 5, value_name = "N")]
    pub repeat: usize,
    /// Print the timing as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// A numeric CSV: rows of numbers, an optional header line skipped.
fn read_numbers(path: &Path, header: bool) -> Result<Vec<Vec<f64>>, InputError> {
    crate::limits::check_input_file(path)?;
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::new(path, None, None, format!("cannot read: {e}")))?;
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate().skip(usize::from(header)) {
        if line.trim().is_empty() {
            continue;
        }
        let row = line
            .split(',')
            .enumerate()
            .map(|(j, v)| {
                v.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        InputError::new(
                            path,
                            Some(i + 1),
                            Some(&format!("column {}", j + 1)),
                            format!("'{v}' is not a finite number"),
                        )
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        rows.push(row);
    }
    Ok(rows)
}

/// A dense matrix stored by columns (see `railmon_core::linalg::ColumnMajor`,
/// here with sizes known only at run time).
struct Columns {
    rows: usize,
    data: Vec<f64>,
}

impl Columns {
    fn new(path: &Path, m: &[Vec<f64>], rows: usize, cols: usize) -> Result<Self, InputError> {
        if m.len() != rows || m.iter().any(|r| r.len() != cols) {
            return Err(InputError::new(
                path,
                None,
                None,
                format!("expected a {rows}×{cols} matrix"),
            ));
        }
        let data = (0..cols)
            .flat_map(|j| m.iter().map(move |r| r[j]))
            .collect();
        Ok(Self { rows, data })
    }

    /// `y += A x`.
    fn mul_add(&self, x: &[f64], y: &mut [f64]) {
        for (column, &xj) in self.data.chunks_exact(self.rows).zip(x) {
            for (yi, &a) in y.iter_mut().zip(column) {
                *yi += a * xj;
            }
        }
    }
}

/// Runs `railmon rerun`.
pub fn run(args: &RerunArgs) -> Result<(), Failure> {
    let dir = &args.model;
    let info_path = dir.join("model.json");
    crate::limits::check_input_file(&info_path)?;
    let info: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&info_path)
            .map_err(|e| InputError::new(&info_path, None, None, format!("cannot read: {e}")))?,
    )
    .map_err(|e| {
        InputError::new(
            &info_path,
            Some(e.line()),
            None,
            format!("not valid JSON: {e}"),
        )
    })?;
    // The names of the states and inputs: lists of strings.
    let names = |key: &str| -> Result<Vec<String>, InputError> {
        let bad = |why: &str| InputError::new(&info_path, None, Some(key), why);
        info[key]
            .as_array()
            .ok_or_else(|| bad("missing list"))?
            .iter()
            .map(|v| {
                v.as_str()
                    .map(str::to_owned)
                    .ok_or_else(|| bad("every name must be a string"))
            })
            .collect()
    };
    let (state_names, input_names) = (names("states")?, names("inputs")?);
    let (s, m) = (state_names.len(), input_names.len());
    for (key, n) in [("states", s), ("inputs", m)] {
        if n == 0 {
            return Err(
                InputError::new(&info_path, None, Some(key), "needs at least one name").into(),
            );
        }
    }
    if !(1..=MAX_REPEAT).contains(&args.repeat) {
        return Err(InputError::option(
            "--repeat",
            format!("{} is not in [1, {MAX_REPEAT}]", args.repeat),
        )
        .into());
    }
    let x0: Vec<f64> = info["x0"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|v| v.as_f64().filter(|x| x.is_finite()))
                .collect()
        })
        .unwrap_or(Some(Vec::new()))
        .filter(|x0: &Vec<f64>| x0.len() == s)
        .ok_or_else(|| {
            InputError::new(
                &info_path,
                None,
                Some("x0"),
                format!("needs {s} finite numbers"),
            )
        })?;
    let ad_path = dir.join("Ad.csv");
    let bd_path = dir.join("Bd.csv");
    let in_path = dir.join("inputs.csv");
    let ad = Columns::new(&ad_path, &read_numbers(&ad_path, false)?, s, s)?;
    let bd = Columns::new(&bd_path, &read_numbers(&bd_path, false)?, s, m)?;
    // The header names the time and the inputs, as the export writes it
    // (a file that lost it would lose its first row unread).
    let mut header = String::new();
    if let Ok(f) = std::fs::File::open(&in_path) {
        use std::io::BufRead;
        let _ = std::io::BufReader::new(f).read_line(&mut header);
    }
    let expected = format!("time_s,{}", input_names.join(","));
    if header.trim() != expected {
        return Err(InputError::new(
            &in_path,
            Some(1),
            None,
            format!("the header must be '{expected}' (the export's; is it missing?)"),
        )
        .into());
    }
    let inputs = read_numbers(&in_path, true)?;
    if let Some((i, _)) = inputs.iter().enumerate().find(|(_, r)| r.len() != m + 1) {
        return Err(InputError::new(
            &in_path,
            Some(i + 2),
            None,
            format!("expected time and {m} inputs"),
        )
        .into());
    }
    let u: Vec<f64> = inputs.iter().flat_map(|r| r[1..].iter().copied()).collect();
    let steps = inputs.len();
    if steps == 0 {
        return Err(InputError::new(&in_path, None, None, "no input rows: nothing to run").into());
    }
    if steps.saturating_mul(s) > MAX_STATE_VALUES {
        return Err(InputError::new(
            &in_path,
            None,
            None,
            format!("{steps} steps of {s} states is over {MAX_STATE_VALUES} values"),
        )
        .into());
    }
    if steps.saturating_mul(args.repeat) > MAX_STEPS {
        return Err(InputError::option(
            "--repeat",
            format!(
                "{steps} steps × {} repeats is over {MAX_STEPS} steps",
                args.repeat
            ),
        )
        .into());
    }
    if let Some(out) = &args.out {
        not_an_input(out, "--out", &[&info_path, &ad_path, &bd_path, &in_path])?;
    }

    // The loop: states into one preallocated buffer, nothing allocated per step.
    let mut states = vec![0.0; steps * s];
    let mut best = f64::INFINITY;
    // Counted between repeats, outside the timed loop.
    let progress = crate::io::progress::Progress::new(
        "rerun",
        (steps as u64).saturating_mul(args.repeat as u64),
    );
    for r in 0..args.repeat {
        progress.at((r * steps) as u64);
        let start = Instant::now();
        states[..s].copy_from_slice(&x0);
        for k in 0..steps - 1 {
            let (done, rest) = states.split_at_mut((k + 1) * s);
            let (x, next) = (&done[k * s..], &mut rest[..s]);
            next.fill(0.0);
            ad.mul_add(x, next);
            bd.mul_add(&u[k * m..(k + 1) * m], next);
        }
        best = best.min(start.elapsed().as_secs_f64());
    }
    // An unstable or overflowing system is no result (it wrote inf, exit 0).
    if let Some(i) = states.iter().position(|v| !v.is_finite()) {
        return Err(InputError::new(
            &ad_path,
            None,
            None,
            format!(
                "the system diverged: state {} is not finite at step {} (Ad unstable, or values too large)",
                i % s + 1,
                i / s
            ),
        )
        .into());
    }
    let per_step_ns = best / (steps.max(2) - 1) as f64 * 1e9;
    if let Some(path) = &args.out {
        write_file(path, |w| {
            writeln!(w, "{}", state_names.join(","))?;
            for row in states.chunks_exact(s) {
                let cells: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
                writeln!(w, "{}", cells.join(","))?;
            }
            Ok(())
        })?;
    }
    if args.json {
        crate::say!(
            "{}\n",
            serde_json::json!({"states": s, "inputs": m, "steps": steps, "per_step_ns": per_step_ns, "repeats": args.repeat})
        );
    } else {
        crate::say!("{steps} steps of a {s}-state, {m}-input system: {per_step_ns:.1} ns per step (fastest of {})\n", args.repeat);
    }
    Ok(())
}
