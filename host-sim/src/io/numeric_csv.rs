//! The numeric CSV files railmon reads (track profiles, acceleration
//! records, speed profiles), on the `csv` crate: `#` comment lines anywhere
//! (`# key: value` ones are metadata), a header row naming known columns
//! (units are part of the names), then rows of finite numbers. Errors name
//! the file, the 1-based line (comment and blank lines count) and the column.

use crate::error::InputError;
use std::path::Path;

/// A parsed file: the values of each known column (`None` when the header
/// did not name it), the file line of each row, and the metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct NumericTable {
    pub values: Vec<Option<Vec<f64>>>,
    /// 1-based line of each row.
    pub lines: Vec<usize>,
    pub header_line: usize,
    /// `# key: value` comments, in order; other comments with an empty key.
    pub metadata: Vec<(String, String)>,
}

impl NumericTable {
    /// The values of column `i` of the `columns` given to [`parse`]; empty if
    /// the file does not have it.
    pub fn column(&self, i: usize) -> &[f64] {
        self.values[i].as_deref().unwrap_or(&[])
    }

    pub fn rows(&self) -> usize {
        self.lines.len()
    }
}

/// Reads `path` as a table of the known `columns`, of which `required`
/// must be present.
pub fn read(path: &Path, columns: &[&str], required: &[&str]) -> Result<NumericTable, InputError> {
    crate::limits::check_input_file(path)?;
    let bytes = std::fs::read(path)
        .map_err(|e| InputError::new(path, None, None, format!("cannot read: {e}")))?;
    parse(path, &bytes, columns, required)
}

/// Parses `bytes` as if read from `path` (see [`read`]).
pub fn parse(
    path: &Path,
    bytes: &[u8],
    columns: &[&str],
    required: &[&str],
) -> Result<NumericTable, InputError> {
    let err =
        |line: Option<usize>, key: Option<&str>, why: String| InputError::new(path, line, key, why);
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes); // UTF-8 BOM
    let normalised = lone_cr_as_newline(bytes);
    let bytes: &[u8] = &normalised;
    let metadata = metadata_of(bytes);
    let lines = LineIndex::new(bytes);
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .flexible(false)
        .has_headers(false)
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let mut records = rdr.byte_records();
    let expected = required.join(",");
    let (header, header_line) = match records.next() {
        None => {
            return Err(err(
                None,
                None,
                format!("empty file: expected a header row naming {expected} and rows of numbers"),
            ))
        }
        Some(Err(e)) => return Err(csv_error(path, &lines, e)),
        Some(Ok(r)) => {
            let line = r.position().map_or(1, |p| lines.line_of(p.byte()));
            (r, line)
        }
    };
    let mut cols: Vec<usize> = Vec::with_capacity(header.len());
    for field in header.iter() {
        let name = std::str::from_utf8(field).map_err(|_| {
            err(
                Some(header_line),
                None,
                "header is not valid UTF-8 text".to_owned(),
            )
        })?;
        let Some(idx) = columns.iter().position(|c| *c == name) else {
            let shown = if name.is_empty() {
                "an empty column name".to_owned()
            } else {
                format!("unknown column '{}'", printable(name))
            };
            return Err(err(
                Some(header_line),
                None,
                format!(
                    "{shown} in the header (known: {}; the first non-comment line must be the header)",
                    columns.join(", ")
                ),
            ));
        };
        if cols.contains(&idx) {
            return Err(err(
                Some(header_line),
                Some(columns[idx]),
                "column given twice".to_owned(),
            ));
        }
        cols.push(idx);
    }
    for name in required {
        if !cols.iter().any(|&i| columns[i] == *name) {
            return Err(err(
                Some(header_line),
                Some(name),
                format!("missing column (the header must name {expected})"),
            ));
        }
    }
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); columns.len()];
    let mut row_lines = Vec::new();
    for rec in records {
        let rec = rec.map_err(|e| csv_error(path, &lines, e))?;
        let line = rec.position().map_or(0, |p| lines.line_of(p.byte()));
        for (field, &idx) in rec.iter().zip(&cols) {
            let name = columns[idx];
            let text = std::str::from_utf8(field)
                .map_err(|_| err(Some(line), Some(name), "not valid UTF-8 text".to_owned()))?;
            if text.is_empty() {
                return Err(err(
                    Some(line),
                    Some(name),
                    "empty field: expected a number".to_owned(),
                ));
            }
            let v: f64 = text.parse().map_err(|_| {
                err(
                    Some(line),
                    Some(name),
                    format!("'{}' is not a number", printable(text)),
                )
            })?;
            if !v.is_finite() {
                return Err(err(
                    Some(line),
                    Some(name),
                    format!("'{}' is not a finite number", printable(text)),
                ));
            }
            values[idx].push(v);
        }
        row_lines.push(line);
    }
    Ok(NumericTable {
        values: values
            .into_iter()
            .enumerate()
            .map(|(i, v)| cols.contains(&i).then_some(v))
            .collect(),
        lines: row_lines,
        header_line,
        metadata,
    })
}

/// Checks that column `values` increases strictly; the error names the row.
pub fn check_increasing(
    path: &Path,
    table: &NumericTable,
    values: &[f64],
    column: &str,
    unit: &str,
) -> Result<(), InputError> {
    for (i, w) in values.windows(2).enumerate() {
        if w[1] <= w[0] {
            return Err(InputError::new(
                path,
                Some(table.lines[i + 1]),
                Some(column),
                format!(
                    "{} {unit} does not increase (the previous row, line {}, has {} {unit}); values must increase strictly",
                    w[1], table.lines[i], w[0]
                ),
            ));
        }
    }
    Ok(())
}

/// `bytes` with each lone `\r` (a line end of its own) made `\n`, so that
/// the csv crate, which ends a comment only at `\n`, ends it there too (a
/// comment ended by a lone `\r` took the next line with it: a header or a
/// row lost unseen). Same length: byte offsets and line numbers stay.
fn lone_cr_as_newline(bytes: &[u8]) -> std::borrow::Cow<'_, [u8]> {
    let lone = |i: usize| bytes[i] == b'\r' && bytes.get(i + 1) != Some(&b'\n');
    if !(0..bytes.len()).any(lone) {
        return std::borrow::Cow::Borrowed(bytes);
    }
    let mut out = bytes.to_vec();
    for (i, b) in out.iter_mut().enumerate() {
        if lone(i) {
            *b = b'\n';
        }
    }
    std::borrow::Cow::Owned(out)
}

fn metadata_of(bytes: &[u8]) -> Vec<(String, String)> {
    let text = String::from_utf8_lossy(bytes);
    text.lines()
        .filter_map(|l| l.trim_start().strip_prefix('#'))
        .map(|c| {
            let c = c.trim();
            // A key is one word (letters, digits, `_`, `-`, `.`); "# see: x"
            // is metadata, "# see https://x" and "# a note" are not.
            match c.split_once(':') {
                Some((k, v))
                    if !k.is_empty()
                        && k.chars()
                            .all(|ch| ch.is_alphanumeric() || "_-.".contains(ch))
                        && !v.starts_with("//") =>
                {
                    (k.to_owned(), v.trim().to_owned())
                }
                _ => (String::new(), c.to_owned()),
            }
        })
        .collect()
}

/// Text safe to show on one line (no control characters, not too long).
pub fn printable(s: &str) -> String {
    let mut out: String = s
        .chars()
        .map(|c| if c.is_control() { '?' } else { c })
        .take(40)
        .collect();
    if s.chars().count() > 40 {
        out.push('…');
    }
    out
}

/// 1-based line numbers of records from csv's byte offsets. (csv's own
/// line count misses comment lines, and a record's offset is where csv began
/// reading it, before any comment or empty lines it skipped; railmon counts
/// from there. A line ends at `\n`, `\r\n` or a lone `\r`, as csv's
/// terminators do.)
struct LineIndex<'a> {
    bytes: &'a [u8],
    starts: Vec<usize>,
}

impl<'a> LineIndex<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        let mut starts = vec![0];
        for (i, &b) in bytes.iter().enumerate() {
            if b == b'\n' || (b == b'\r' && bytes.get(i + 1) != Some(&b'\n')) {
                starts.push(i + 1);
            }
        }
        Self { bytes, starts }
    }

    /// The line of the record csv started reading at `byte`.
    fn line_of(&self, byte: u64) -> usize {
        let mut byte = usize::try_from(byte).unwrap_or(usize::MAX);
        // csv may start a record at the `\n` of a `\r\n` it split: that
        // byte still ends the previous line.
        if byte > 0 && self.bytes.get(byte) == Some(&b'\n') && self.bytes[byte - 1] == b'\r' {
            byte += 1;
        }
        let mut l = self.starts.partition_point(|&s| s <= byte).max(1); // 1-based
        while l < self.starts.len() {
            let skipped = matches!(
                self.bytes.get(self.starts[l - 1]),
                Some(b'#' | b'\n' | b'\r')
            );
            if !skipped {
                break;
            }
            l += 1;
        }
        l
    }
}

fn csv_error(path: &Path, lines: &LineIndex<'_>, e: csv::Error) -> InputError {
    let line = e.position().map(|p| lines.line_of(p.byte()));
    let why = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => {
            format!("{len} field(s) where the header has {expected_len}")
        }
        csv::ErrorKind::Utf8 { .. } => "not valid UTF-8 text".to_owned(),
        csv::ErrorKind::Io(io) => format!("cannot read: {io}"),
        _ => format!("not valid CSV: {e}"),
    };
    InputError::new(path, line, None, why)
}

#[cfg(test)]
mod tests {
    use super::*;

    const COLUMNS: [&str; 2] = ["distance_m", "vertical_m"];

    fn parse_text(text: &str) -> Result<NumericTable, InputError> {
        parse(Path::new("t.csv"), text.as_bytes(), &COLUMNS, &COLUMNS)
    }

    /// A comment ended by a lone CR ends there, as a line does: it hid the
    /// next line, a header or a row, which was lost unseen (the csv crate
    /// ends a comment at `\n` only). Found by the fuzz targets
    /// (tests/fuzz_parsers.rs).
    #[test]
    fn a_comment_ended_by_a_lone_cr_hides_no_line() {
        let t = parse_text("distance_m,vertical_m\n0,0\n# a note\r5,0.001\n10,0\n").unwrap();
        assert_eq!(t.column(0), [0.0, 5.0, 10.0]);
        assert_eq!(t.lines, [2, 4, 5]);
        let t = parse_text("# spacing: 5 m\rdistance_m,vertical_m\r0,0\r5,x\r");
        let e = t.unwrap_err();
        assert_eq!(
            (e.line, e.key.as_deref()),
            (Some(4), Some("vertical_m")),
            "{e}"
        );
        let t = parse_text("# spacing: 5 m\rdistance_m,vertical_m\r0,0\r").unwrap();
        assert_eq!(t.metadata, [("spacing".to_owned(), "5 m".to_owned())]);
    }
}
