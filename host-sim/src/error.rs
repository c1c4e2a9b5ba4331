//! Errors the `railmon` command reports on one line and exits with.

use std::fmt;
use std::path::{Path, PathBuf};

/// Bad input: a file, option or value the user can fix. Exit status 2.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputError {
    pub file: Option<PathBuf>,
    pub line: Option<usize>,
    pub key: Option<String>,
    pub reason: String,
}

impl InputError {
    pub fn new(
        file: &Path,
        line: Option<usize>,
        key: Option<&str>,
        reason: impl Into<String>,
    ) -> Self {
        Self {
            file: Some(file.to_owned()),
            line,
            key: key.map(str::to_owned),
            reason: reason.into(),
        }
    }

    /// An error in a command-line option rather than a file.
    pub fn option(option: &str, reason: impl Into<String>) -> Self {
        Self {
            file: None,
            line: None,
            key: Some(option.to_owned()),
            reason: reason.into(),
        }
    }
}

/// `text` on one line (control characters, a newline in a file name, as
/// `?`), its very long or very small numbers in e-notation (`1e300`, not
/// 301 digits).
fn one_line(text: &str) -> String {
    let text: String = text
        .chars()
        .map(|c| if c.is_control() { '?' } else { c })
        .collect();
    let mut out = String::with_capacity(text.len());
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        let digit = |j: usize| bytes.get(j).is_some_and(u8::is_ascii_digit);
        if !digit(i) || (i > 0 && (bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'.')) {
            let c = text[i..].chars().next().unwrap_or(' ');
            out.push(c);
            i += c.len_utf8();
            continue;
        }
        let start = i;
        while digit(i) {
            i += 1;
        }
        let int_end = i;
        if bytes.get(i) == Some(&b'.') && digit(i + 1) {
            i += 1;
            while digit(i) {
                i += 1;
            }
        }
        let number = &text[start..i];
        let int_digits = int_end - start;
        let tiny = number.starts_with("0.000000") && number.len() > 15;
        match number.parse::<f64>() {
            Ok(v) if int_digits > 15 || tiny => out += &format!("{v:e}"),
            _ => out += number,
        }
    }
    out
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{}", one_line(&file.display().to_string()))?;
            if let Some(line) = self.line {
                write!(f, ":{line}")?;
            }
            f.write_str(": ")?;
        }
        if let Some(key) = &self.key {
            write!(f, "{key}: ")?;
        }
        // One line, whatever the cause's text held.
        let reason = self.reason.split_whitespace().collect::<Vec<_>>().join(" ");
        f.write_str(&one_line(&reason))
    }
}

impl std::error::Error for InputError {}

/// What a command can fail with.
#[derive(Debug)]
pub enum Failure {
    /// The user's input is wrong: exit status 2.
    Input(InputError),
    /// Something else went wrong (I/O on output, numerics): exit status 1.
    Other(String),
}

impl Failure {
    pub fn exit_code(&self) -> u8 {
        match self {
            Failure::Input(_) => 2,
            Failure::Other(_) => 1,
        }
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::Input(e) => e.fmt(f),
            Failure::Other(s) => f.write_str(s),
        }
    }
}

impl From<InputError> for Failure {
    fn from(e: InputError) -> Self {
        Failure::Input(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_message_is_one_line_with_long_numbers_in_e_notation() {
        let huge = format!("{}", 1e300);
        let e = InputError::new(
            Path::new("a\nb.toml"),
            Some(3),
            Some("--dt"),
            format!(
                "{huge} s is over 0.5 s; 0.000000000000000001 is tiny; 12.5 stays, so does x1e300"
            ),
        );
        assert_eq!(
            e.to_string(),
            "a?b.toml:3: --dt: 1e300 s is over 0.5 s; 1e-18 is tiny; 12.5 stays, so does x1e300"
        );
    }
}
