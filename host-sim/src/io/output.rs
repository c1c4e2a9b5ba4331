//! Writing output files so that a failure never leaves a half-written one:
//! everything goes to a temporary file in the same directory, which is
//! flushed, synced and then renamed over the target.

use crate::error::{Failure, InputError};
use serde::Serialize;
use std::io::{self, BufWriter, Write};
use std::path::Path;

/// Why `path` (an output the user named) cannot be written: the user's to
/// fix (exit 2) when the path is wrong — a directory, a directory that does
/// not exist, no permission, a read-only file system — else exit 1. Names
/// the path given, never a temporary one.
pub fn output_error(path: &Path, e: &io::Error) -> Failure {
    use io::ErrorKind::*;
    let why = match e.kind() {
        IsADirectory => "is a directory: give a file name",
        NotADirectory => "a part of the path is a file, not a directory",
        NotFound => "cannot write: its directory does not exist",
        PermissionDenied => "cannot write: permission denied",
        ReadOnlyFilesystem => "cannot write: the file system is read-only",
        Unsupported => "is a device or a pipe: this output goes to a file",
        _ => {
            return Failure::Other(format!(
                "{}: cannot write: {}",
                path.display(),
                io::Error::from(e.kind())
            ))
        }
    };
    InputError::new(path, None, None, why).into()
}

/// Writes `path` through `write`, atomically.
pub fn write_file(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), Failure> {
    let mut file = StreamedFile::create(path)?;
    write(file.writer()).map_err(|e| output_error(path, &e))?;
    file.commit()
}

/// A file written as a run goes (a stream too long to hold), atomically:
/// into a temporary file beside `path`, renamed over it by
/// [`StreamedFile::commit`]; dropped uncommitted, it leaves nothing. A
/// `path` that is a device or a pipe (`/dev/null`, `/dev/stdout`) is written
/// straight to: a rename would replace the device with a file.
pub struct StreamedFile {
    path: std::path::PathBuf,
    out: BufWriter<Sink>,
    _registered: Option<super::output_set::Staged>,
}

enum Sink {
    Temporary(tempfile::NamedTempFile),
    Device(std::fs::File),
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Sink::Temporary(f) => f.write(buf),
            Sink::Device(f) => f.write(buf),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match self {
            Sink::Temporary(f) => f.flush(),
            Sink::Device(f) => f.flush(),
        }
    }
}

impl Write for StreamedFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.out.write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

/// Whether `path` exists and is neither a file nor a directory.
pub fn is_device(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

impl StreamedFile {
    pub fn create(path: &Path) -> Result<Self, Failure> {
        if path.is_dir() {
            return Err(output_error(path, &io::ErrorKind::IsADirectory.into()));
        }
        if is_device(path) {
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .map_err(|e| output_error(path, &e))?;
            return Ok(Self {
                path: path.to_owned(),
                out: BufWriter::new(Sink::Device(f)),
                _registered: None,
            });
        }
        let tmp = temp_beside(path, ".tmp").map_err(|e| output_error(path, &e))?;
        Ok(Self {
            path: path.to_owned(),
            _registered: Some(super::output_set::staged(tmp.path())),
            out: BufWriter::new(Sink::Temporary(tmp)),
        })
    }

    pub fn writer(&mut self) -> &mut dyn Write {
        &mut self.out
    }

    /// Flushes, syncs and renames the file into place.
    pub fn commit(self) -> Result<(), Failure> {
        let fail = |e: io::Error| output_error(&self.path, &e);
        let tmp = match self.out.into_inner().map_err(|e| fail(e.into_error()))? {
            Sink::Device(_) => return Ok(()),
            Sink::Temporary(tmp) => tmp,
        };
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::Permissions::from_mode(0o644);
            tmp.as_file().set_permissions(mode).map_err(fail)?;
        }
        tmp.as_file().sync_all().map_err(fail)?;
        tmp.persist(&self.path).map_err(|e| fail(e.error))?;
        Ok(())
    }
}

/// A new temporary file in `path`'s directory, named `.NAME.` + random +
/// `suffix`, to be renamed over `path` once it is complete (a rename within
/// one directory is atomic).
pub fn temp_beside(path: &Path, suffix: &str) -> io::Result<tempfile::NamedTempFile> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(suffix)
        .tempfile_in(dir)
}

/// Refuses an output `out` (named by `option`) that is one of `inputs`:
/// written atomically, it would replace the input it is read from.
pub fn not_an_input(out: &Path, option: &str, inputs: &[&Path]) -> Result<(), InputError> {
    let canonical = |p: &Path| std::fs::canonicalize(p).ok();
    let Some(target) = canonical(out) else {
        return Ok(()); // a new file is no input
    };
    match inputs
        .iter()
        .find(|p| canonical(p).as_ref() == Some(&target))
    {
        Some(input) => Err(InputError::option(
            option,
            format!(
                "'{}' is an input of this run ({}): choose another output",
                out.display(),
                input.display()
            ),
        )),
        None => Ok(()),
    }
}

/// Writes `value` as pretty JSON.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<(), Failure> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Failure::Other(e.to_string()))?;
    write_file(path, |w| w.write_all(text.as_bytes()))
}

/// `print!` without its panic: through [`print_stdout`], so a closed pipe
/// ends the output quietly and a full disk is an error; `?` in the caller.
#[macro_export]
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::io::output::print_stdout(&format!($($arg)*))?
    };
}

/// Prints `text` to stdout; a closed pipe (`| head`) is not an error.
pub fn print_stdout(text: &str) -> Result<(), Failure> {
    let mut stdout = std::io::stdout().lock();
    match stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        Err(e) if e.kind() != io::ErrorKind::BrokenPipe => {
            Err(Failure::Other(format!("cannot write to stdout: {e}")))
        }
        _ => Ok(()),
    }
}

/// Creates the output directory `dir` (and its parents).
pub fn create_dir(dir: &Path) -> Result<(), Failure> {
    std::fs::create_dir_all(dir).map_err(|e| output_error(dir, &e))
}

/// Prints a command's result: its summary as JSON with `--json`, else its
/// table and then the `wrote` line (the files written), if any.
pub fn print_summary(
    summary: &impl serde::Serialize,
    json: bool,
    table: impl FnOnce() -> String,
    wrote: Option<String>,
) -> Result<(), Failure> {
    if json {
        let text =
            serde_json::to_string_pretty(summary).map_err(|e| Failure::Other(e.to_string()))?;
        say!("{text}\n");
    } else {
        say!("{}", table());
        if let Some(line) = wrote {
            say!("{line}\n");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.csv");
        write_file(&p, |w| w.write_all(b"first")).unwrap();
        let e = write_file(&p, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("disk full"))
        });
        assert!(e.is_err());
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "first");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
