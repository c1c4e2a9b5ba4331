//! The fuzz targets' machinery (`tests/fuzz_parsers.rs`): mutations of a
//! seed corpus of valid inputs, a watchdog and an allocation bound around
//! each case, the checks every refusal must pass, and the replay of kept
//! crash inputs.
//!
//! Stable Rust only: proptest generates the mutations and shrinks a failing
//! one; its failure seeds persist in `fuzz_parsers.proptest-regressions`,
//! and a crash input found is also kept as a file under
//! `tests/fuzz-regressions/TARGET/`, replayed by every run.

#![allow(dead_code)] // each helper is used by some targets, not all

use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, FileFailurePersistence, TestRunner};
use railmon_sim::error::InputError;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Cases per target from `RAILMON_FUZZ_CASES`, else the target's default
/// (chosen so that all targets together take about 20 s in a debug build
/// on two cores).
pub fn cases(default: u32) -> u32 {
    std::env::var("RAILMON_FUZZ_CASES")
        .ok()
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(default)
}

/// A case that takes longer than this, in any build, is a hang.
pub const CASE_LIMIT: Duration = Duration::from_secs(20);

/// Mutated inputs are cut to this size, so that every case is bounded.
pub const MAX_INPUT: usize = 1 << 18;

/// The largest single allocation a parser may make for an input of `len`
/// bytes: a fixed allowance and a few dozen bytes per input byte (a row of
/// text becomes a few f64 in several vectors).
pub fn allocation_bound(len: usize) -> usize {
    (8 << 20) + 64 * len
}

// ---------------------------------------------------------------------------
// Allocation tracking: the largest single request of the calling thread.

struct Tracking;

thread_local! {
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

fn note(size: usize) {
    // During thread teardown the cell may be gone; those are not ours.
    let _ = LARGEST.try_with(|m| m.set(m.get().max(size)));
}

unsafe impl GlobalAlloc for Tracking {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size);
        System.realloc(ptr, layout, new_size)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: Tracking = Tracking;

/// `f`'s result and the largest single allocation it made on this thread.
pub fn largest_allocation<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let before = LARGEST.with(|m| m.replace(0));
    let out = f();
    let largest = LARGEST.with(|m| m.replace(before.max(m.get())));
    (out, largest)
}

/// Runs `f` on its own thread: a panic in it is resumed here (so proptest
/// sees it and shrinks), a case that runs past [`CASE_LIMIT`] is a hang, and
/// an allocation over [`allocation_bound`]`(input_len)` is unbounded.
pub fn bounded<T: Send + 'static>(input_len: usize, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    let worker = std::thread::spawn(move || {
        LARGEST.with(|m| m.set(0));
        let out = f();
        let largest = LARGEST.with(Cell::get);
        let _ = tx.send(largest);
        out
    });
    match rx.recv_timeout(CASE_LIMIT) {
        Ok(largest) => {
            let out = worker
                .join()
                .unwrap_or_else(|p| std::panic::resume_unwind(p));
            let bound = allocation_bound(input_len);
            assert!(
                largest <= bound,
                "one allocation of {largest} bytes for an input of {input_len} bytes (bound {bound}): unbounded"
            );
            out
        }
        Err(mpsc::RecvTimeoutError::Disconnected) => match worker.join() {
            Err(p) => std::panic::resume_unwind(p),
            Ok(_) => unreachable!("the worker sends before it returns"),
        },
        Err(mpsc::RecvTimeoutError::Timeout) => {
            panic!("no result in {CASE_LIMIT:?}: a hang (the worker is left running)")
        }
    }
}

// ---------------------------------------------------------------------------
// The checks on a refusal.

/// Lines in `bytes`, each ended by `\n` (a last line without one counts).
pub fn line_count(bytes: &[u8]) -> usize {
    let newlines = bytes.iter().filter(|&&b| b == b'\n').count();
    newlines + usize::from(!bytes.ends_with(b"\n"))
}

/// Lines in CSV `bytes`, each ended by `\n`, `\r\n` or a lone `\r`, as
/// the csv crate (and so railmon's line numbers) counts them.
pub fn csv_line_count(bytes: &[u8]) -> usize {
    let lone_cr = bytes
        .windows(2)
        .filter(|w| w[0] == b'\r' && w[1] != b'\n')
        .count()
        + usize::from(bytes.ends_with(b"\r"));
    let ends = line_count(bytes) + lone_cr;
    // A file ending in a lone `\r` has no last line without its end.
    ends - usize::from(bytes.ends_with(b"\r"))
}

/// The lines of CSV `bytes` by numeric_csv's rules: each ends at `\n`,
/// `\r\n` or a lone `\r`; a BOM before the first (railmon strips one, the
/// csv crate one more) is not part of it.
pub fn csv_lines(bytes: &[u8]) -> Vec<&[u8]> {
    let mut bytes = bytes;
    for _ in 0..2 {
        bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    }
    let mut lines = Vec::new();
    let mut start = 0;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'\n' => {
                lines.push(&bytes[start..i]);
                start = i + 1;
            }
            b'\r' => {
                lines.push(&bytes[start..i]);
                if bytes.get(i + 1) == Some(&b'\n') {
                    i += 1;
                }
                start = i + 1;
            }
            _ => {}
        }
        i += 1;
    }
    lines.push(&bytes[start..]);
    lines
}

/// The data lines of a numeric CSV file by its documented rules (`#` lines
/// are comments, blank lines are skipped, the first other line is the
/// header): the rows a file read must have. `None` for a file with quotes
/// (a quoted field may span lines).
pub fn csv_data_lines(bytes: &[u8]) -> Option<usize> {
    if bytes.contains(&b'"') {
        return None;
    }
    let mut records = csv_lines(bytes)
        .into_iter()
        .filter(|l| !l.is_empty() && !l.starts_with(b"#"));
    records.next()?; // the header
    Some(records.count())
}

/// When `e` quotes a field (`'x' is not a number`) at a line, that line of
/// the CSV `bytes` holds it: the line named is the right one.
pub fn quoted_field_is_on_its_line(e: &InputError, bytes: &[u8]) {
    let (Some(line), Some((_, rest))) = (e.line, e.reason.split_once('\'')) else {
        return;
    };
    let Some((quoted, _)) = rest.split_once('\'') else {
        return;
    };
    // (Shortened or with control characters replaced: not comparable.)
    if quoted.is_empty() || quoted.contains(['…', '?']) || bytes.contains(&b'"') {
        return;
    }
    let lines = csv_lines(bytes);
    let text = lines.get(line - 1).map(|l| String::from_utf8_lossy(l));
    assert!(
        text.as_deref().is_some_and(|t| t.contains(quoted)),
        "line {line} does not hold '{quoted}': {text:?} ({e})"
    );
}

/// `e` is one non-empty line that starts with the file `path` and, when it
/// names a line, a line of the input (`lines` of them; one past the end for
/// a last line cut short); when it names a column or key that is there, also
/// its line if `lines` is given (a format with lines).
pub fn refused_at_its_line(e: &InputError, path: &Path, lines: Option<usize>) -> String {
    let s = one_line(&e.to_string());
    assert_eq!(e.file.as_deref(), Some(path), "does not name the file: {s}");
    assert!(
        s.starts_with(&path.display().to_string()),
        "does not start with the file: {s}"
    );
    if let Some(n) = lines {
        // (A key that is missing from the file has no line.)
        if e.key.is_some() && !e.reason.starts_with("missing") {
            assert!(e.line.is_some(), "names a key or column but no line: {s}");
        }
        if let Some(l) = e.line {
            assert!((1..=n + 1).contains(&l), "line {l} of {n}: {s}");
        }
    }
    s
}

/// `e` is one non-empty line that names `option`.
pub fn refused_naming(e: &InputError, option: &str) -> String {
    let s = one_line(&e.to_string());
    assert_eq!(e.file, None, "an option's error names a file: {s}");
    assert_eq!(
        e.key.as_deref(),
        Some(option),
        "does not name {option}: {s}"
    );
    s
}

/// `s` is one line of text, and not empty.
pub fn one_line(s: &str) -> String {
    assert!(!s.trim().is_empty(), "an empty message");
    assert_eq!(s.lines().count(), 1, "not one line: {s:?}");
    assert!(!s.contains('\r'), "a carriage return: {s:?}");
    s.to_owned()
}

// ---------------------------------------------------------------------------
// Mutations.

/// Values that break number parsing and range checks.
pub const EXTREMES: [&str; 30] = [
    "1e300",
    "-1e300",
    "-0",
    "0",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "+inf",
    "infinity",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "18446744073709551616",
    "-9223372036854775808",
    "1e99999",
    "1e-99999",
    "5e-324",
    "2.2250738585072014e-308",
    "1.7976931348623157e308",
    "1.8e308",
    "3.4028236e38",
    "",
    "0x1F",
    "1_000",
    "00001",
    "1.",
    ".5",
    "1e",
    "99999999999999999999999999999999999999999999999999999999999999999999999999999999",
];

/// Integers for binary fields: lengths, counts, codes at their edges.
pub const INT_EXTREMES: [u64; 20] = [
    0,
    1,
    2,
    3,
    23,
    24,
    31,
    32,
    33,
    0x7F,
    0x80,
    0xFF,
    0x7FFF,
    0x8000,
    0xFFFF,
    0x7FFF_FFFF,
    0x8000_0000,
    0xFFFF_FFFF,
    i64::MAX as u64,
    u64::MAX,
];

/// Floats for binary fields.
pub const FLOAT_EXTREMES: [f64; 12] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    -0.0,
    0.0,
    -1.0,
    1e300,
    1e-300,
    5e-324,
    f64::MAX,
    f32::MAX as f64,
    1e38,
];

/// One change to an input.
#[derive(Clone, Debug)]
pub enum Edit {
    /// Flip one bit of a byte.
    Flip(Index, u8),
    /// Set a byte.
    Byte(Index, u8),
    /// Insert bytes.
    Insert(Index, Vec<u8>),
    /// Insert a token (syntax, a key name, an extreme value).
    Token(Index, &'static str),
    /// Delete up to this many bytes.
    Delete(Index, usize),
    /// Cut the input there.
    Truncate(Index),
    /// Repeat a line.
    DupLine(Index),
    /// Remove a line.
    DelLine(Index),
    /// Swap two lines.
    SwapLines(Index, Index),
    /// Replace a number (a run of digits with its sign, point and exponent).
    Number(Index, &'static str),
    /// Repeat a span (start, length up to 64 bytes) this many times.
    Repeat(Index, usize, usize),
    /// Write an integer of 1, 2, 4 or 8 bytes, little-endian.
    Int(Index, usize, u64),
    /// Write an f32 (false) or f64 (true), little-endian.
    Float(Index, bool, f64),
}

/// A seed and the edits made to it, and the result.
#[derive(Clone)]
pub struct Mutant {
    pub seed: &'static str,
    pub edits: Vec<Edit>,
    pub bytes: Vec<u8>,
}

impl std::fmt::Debug for Mutant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let shown: String = self.bytes.escape_ascii().to_string();
        let cut = shown.chars().take(4000).collect::<String>();
        write!(
            f,
            "seed {} with {:?}: {} bytes b\"{cut}{}\"",
            self.seed,
            self.edits,
            self.bytes.len(),
            if cut.len() < shown.len() { "…" } else { "" }
        )
    }
}

impl Mutant {
    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.bytes).into_owned()
    }
}

fn at(i: &Index, len: usize) -> usize {
    if len == 0 {
        0
    } else {
        i.index(len)
    }
}

/// Byte ranges of whole lines, each with its `\n`.
fn lines_of(b: &[u8]) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    let mut start = 0;
    for (i, &c) in b.iter().enumerate() {
        if c == b'\n' {
            v.push((start, i + 1));
            start = i + 1;
        }
    }
    if start < b.len() {
        v.push((start, b.len()));
    }
    v
}

/// Byte ranges of number-like runs: a digit, or a sign or point before
/// one, and what follows of digits, points, signs, exponents and `_`.
fn numbers_of(b: &[u8]) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            || (matches!(b[i], b'-' | b'+' | b'.') && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        if !starts {
            i += 1;
            continue;
        }
        let mut j = i + 1;
        while j < b.len() && matches!(b[j], b'0'..=b'9' | b'.' | b'e' | b'E' | b'+' | b'-' | b'_') {
            j += 1;
        }
        v.push((i, j));
        i = j;
    }
    v
}

impl Edit {
    pub fn apply(&self, b: &mut Vec<u8>) {
        let len = b.len();
        match self {
            Edit::Flip(i, bit) if len > 0 => b[at(i, len)] ^= 1 << (bit % 8),
            Edit::Byte(i, v) if len > 0 => b[at(i, len)] = *v,
            Edit::Insert(i, bytes) => {
                let p = at(i, len + 1);
                b.splice(p..p, bytes.iter().copied());
            }
            Edit::Token(i, t) => {
                let p = at(i, len + 1);
                b.splice(p..p, t.bytes());
            }
            Edit::Delete(i, n) if len > 0 => {
                let p = at(i, len);
                b.drain(p..(p + n).min(len));
            }
            Edit::Truncate(i) => b.truncate(at(i, len + 1)),
            Edit::DupLine(i) => {
                let lines = lines_of(b);
                if !lines.is_empty() {
                    let (s, e) = lines[at(i, lines.len())];
                    let mut line = b[s..e].to_vec();
                    if !line.ends_with(b"\n") {
                        line.insert(0, b'\n');
                    }
                    b.splice(e..e, line);
                }
            }
            Edit::DelLine(i) => {
                let lines = lines_of(b);
                if !lines.is_empty() {
                    let (s, e) = lines[at(i, lines.len())];
                    b.drain(s..e);
                }
            }
            Edit::SwapLines(i, j) => {
                let lines = lines_of(b);
                let (x, y) = (at(i, lines.len()), at(j, lines.len()));
                if x != y && !lines.is_empty() {
                    let (x, y) = (x.min(y), x.max(y));
                    let ((s1, e1), (s2, e2)) = (lines[x], lines[y]);
                    let mut out = b[..s1].to_vec();
                    out.extend_from_slice(&b[s2..e2]);
                    out.extend_from_slice(&b[e1..s2]);
                    out.extend_from_slice(&b[s1..e1]);
                    out.extend_from_slice(&b[e2..]);
                    *b = out;
                }
            }
            Edit::Number(i, with) => {
                let numbers = numbers_of(b);
                if !numbers.is_empty() {
                    let (s, e) = numbers[at(i, numbers.len())];
                    b.splice(s..e, with.bytes());
                }
            }
            Edit::Repeat(i, n, times) if len > 0 => {
                let s = at(i, len);
                let span = b[s..(s + n.max(&1)).min(len)].to_vec();
                let end = s + span.len();
                for _ in 0..*times {
                    b.splice(end..end, span.iter().copied());
                    if b.len() > MAX_INPUT {
                        break;
                    }
                }
            }
            Edit::Int(i, width, v) if len > 0 => {
                let p = at(i, len);
                for (k, byte) in v.to_le_bytes().iter().take(*width).enumerate() {
                    if let Some(slot) = b.get_mut(p + k) {
                        *slot = *byte;
                    }
                }
            }
            Edit::Float(i, wide, v) if len > 0 => {
                let p = at(i, len);
                let bytes = if *wide {
                    v.to_le_bytes().to_vec()
                } else {
                    (*v as f32).to_le_bytes().to_vec()
                };
                for (k, byte) in bytes.iter().enumerate() {
                    if let Some(slot) = b.get_mut(p + k) {
                        *slot = *byte;
                    }
                }
            }
            _ => {}
        }
        b.truncate(MAX_INPUT);
    }
}

/// Bytes worth inserting anywhere in text.
const SYNTAX: [&str; 24] = [
    "\n", "\r\n", "\r", ",", "#", "=", ":", "@", "+", ".", "-", "\"", "'", "[", "]", "{", "}",
    "\t", " ", "\0", "\u{feff}", "\u{2028}", "é", "\\",
];

fn edit(tokens: &'static [&'static str]) -> impl Strategy<Value = Edit> {
    let tokens = if tokens.is_empty() {
        &SYNTAX[..]
    } else {
        tokens
    };
    let token = prop_oneof![
        prop::sample::select(&SYNTAX[..]),
        prop::sample::select(&EXTREMES[..]),
        prop::sample::select(tokens),
    ];
    prop_oneof![
        2 => (any::<Index>(), any::<u8>()).prop_map(|(i, b)| Edit::Flip(i, b)),
        2 => (any::<Index>(), any::<u8>()).prop_map(|(i, b)| Edit::Byte(i, b)),
        1 => (any::<Index>(), prop::collection::vec(any::<u8>(), 1..8))
            .prop_map(|(i, v)| Edit::Insert(i, v)),
        3 => (any::<Index>(), token).prop_map(|(i, t)| Edit::Token(i, t)),
        2 => (any::<Index>(), 1usize..16).prop_map(|(i, n)| Edit::Delete(i, n)),
        1 => any::<Index>().prop_map(Edit::Truncate),
        2 => any::<Index>().prop_map(Edit::DupLine),
        2 => any::<Index>().prop_map(Edit::DelLine),
        2 => (any::<Index>(), any::<Index>()).prop_map(|(i, j)| Edit::SwapLines(i, j)),
        5 => (any::<Index>(), prop::sample::select(&EXTREMES[..]))
            .prop_map(|(i, t)| Edit::Number(i, t)),
        1 => (any::<Index>(), 1usize..64, 1usize..64).prop_map(|(i, n, t)| Edit::Repeat(i, n, t)),
        2 => (
            any::<Index>(),
            prop::sample::select(&[1usize, 2, 4, 8][..]),
            prop::sample::select(&INT_EXTREMES[..])
        )
            .prop_map(|(i, w, v)| Edit::Int(i, w, v)),
        1 => (
            any::<Index>(),
            any::<bool>(),
            prop::sample::select(&FLOAT_EXTREMES[..])
        )
            .prop_map(|(i, w, v)| Edit::Float(i, w, v)),
    ]
}

/// Mutants of the named `seeds`: up to 8 edits each (none, now and then:
/// the seed itself), with `tokens` (the format's keys, kinds, names) among
/// the insertions.
pub fn mutants(
    seeds: Vec<(&'static str, Vec<u8>)>,
    tokens: &'static [&'static str],
) -> impl Strategy<Value = Mutant> {
    assert!(!seeds.is_empty(), "a target needs seeds");
    let n = seeds.len();
    // Mostly one or two edits (more of the mutants get past the first
    // check), sometimes up to eight.
    let edits = prop_oneof![
        3 => prop::collection::vec(edit(tokens), 0..=2),
        1 => prop::collection::vec(edit(tokens), 3..=8),
    ];
    (0..n, edits).prop_map(move |(i, edits)| {
        let (name, seed) = &seeds[i];
        let mut bytes = seed.clone();
        for e in &edits {
            e.apply(&mut bytes);
        }
        Mutant {
            seed: name,
            edits,
            bytes,
        }
    })
}

/// Runs `check` on `cases` values of `strategy` (proptest shrinks a
/// failure and keeps its seed in `source`'s `.proptest-regressions`), and
/// prints the count, how many were accepted (`check` returned true), the
/// time and the slowest case (`--nocapture`).
pub fn run<S: Strategy>(
    source: &'static str,
    target: &str,
    cases: u32,
    strategy: S,
    check: impl Fn(S::Value) -> bool,
) {
    let config = Config {
        cases,
        source_file: Some(source),
        // `TARGET.proptest-regressions` beside the test file (the default
        // looks for a src/ first, and says so on every run).
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        max_shrink_time: 60_000,
        ..Config::default()
    };
    let mut runner = TestRunner::new(config);
    let start = Instant::now();
    let slowest = Cell::new(Duration::ZERO);
    let count = Cell::new(0u32);
    let accepted = Cell::new(0u32);
    let result = runner.run(&strategy, |v| {
        let t = Instant::now();
        let ok = check(v);
        slowest.set(slowest.get().max(t.elapsed()));
        count.set(count.get() + 1);
        accepted.set(accepted.get() + u32::from(ok));
        Ok(())
    });
    if let Err(e) = result {
        panic!("{target}: {e}");
    }
    eprintln!(
        "fuzz {target}: {} cases ({} accepted) in {:.2} s, slowest {:.1} ms",
        count.get(),
        accepted.get(),
        start.elapsed().as_secs_f64(),
        slowest.get().as_secs_f64() * 1e3
    );
}

// ---------------------------------------------------------------------------
// Corpus and kept regressions.

/// `host-sim/tests/DIR`.
pub fn tests_dir(dir: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join(dir)
}

/// The files of `tests/fuzz-corpus/TARGET/`, by name.
pub fn corpus(target: &str) -> Vec<(&'static str, Vec<u8>)> {
    files_in(&tests_dir("fuzz-corpus").join(target))
}

/// The kept crash inputs of `tests/fuzz-regressions/TARGET/`, by name
/// (none is fine: a target that never crashed).
pub fn regressions(target: &str) -> Vec<(&'static str, Vec<u8>)> {
    let dir = tests_dir("fuzz-regressions").join(target);
    if dir.exists() {
        files_in(&dir)
    } else {
        Vec::new()
    }
}

fn files_in(dir: &Path) -> Vec<(&'static str, Vec<u8>)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (&*Box::leak(name.into_boxed_str()), bytes)
        })
        .collect()
}

/// The named inputs as [`Mutant`]s with no edits, for a target's checks.
pub fn as_is(files: Vec<(&'static str, Vec<u8>)>) -> Vec<Mutant> {
    files
        .into_iter()
        .map(|(seed, bytes)| Mutant {
            seed,
            edits: Vec::new(),
            bytes,
        })
        .collect()
}
