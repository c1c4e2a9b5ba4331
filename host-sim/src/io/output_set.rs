//! Output directories that appear whole or not at all.
//!
//! A command that writes several files writes them into a hidden staging
//! directory beside its target (`.NAME.railmon-XXXXXX`, same file system) and
//! moves them into place only when every file is complete: a failure, or a
//! Ctrl-C, before that leaves the previous results as they were. An absent
//! target is the staging directory renamed (atomic); an existing one gets the
//! staged files renamed over their namesakes, after a check that every one
//! can be (no directory in a file's way, no input among them), so other files
//! a user keeps there are never touched.
//!
//! Every staging path is registered with [`staged`]; the Ctrl-C handler
//! ([`install_interrupt_handler`]) removes what is registered and exits 130.
//! It takes the registry's lock, which a commit holds: an interrupted commit
//! finishes first.

use crate::error::{Failure, InputError};
use crate::io::output::output_error;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// Staging paths alive now: what a Ctrl-C must remove.
static STAGED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn registry() -> MutexGuard<'static, Vec<PathBuf>> {
    // A panic elsewhere while holding it leaves the list itself valid.
    STAGED.lock().unwrap_or_else(|e| e.into_inner())
}

/// Keeps `path` registered for removal on Ctrl-C while the guard lives.
pub struct Staged(PathBuf);

/// Registers `path` (a temporary file or directory) for removal on Ctrl-C.
pub fn staged(path: &Path) -> Staged {
    registry().push(path.to_owned());
    Staged(path.to_owned())
}

impl Drop for Staged {
    fn drop(&mut self) {
        let mut list = registry();
        if let Some(i) = list.iter().position(|p| *p == self.0) {
            list.swap_remove(i);
        }
    }
}

/// On Ctrl-C (or SIGTERM): removes every staged output, says so, exits 130.
/// Installed once by `main`; a second install is a no-op.
pub fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| {
        let list = registry();
        for p in list.iter() {
            // The run goes on while this runs: a file it creates in a
            // staging directory as it is removed fails the removal, so
            // again (its next registration waits on the lock held here).
            for _ in 0..100 {
                let _ = std::fs::remove_dir_all(p).or_else(|_| std::fs::remove_file(p));
                if std::fs::symlink_metadata(p).is_err() {
                    break;
                }
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
        }
        eprintln!("railmon: interrupted; no output of this run was written");
        std::process::exit(130);
    });
}

/// The input files among a command's optional path options.
pub fn given<'a>(options: &[&'a Option<PathBuf>]) -> Vec<&'a Path> {
    options.iter().filter_map(|o| o.as_deref()).collect()
}

/// An output directory being written: files go to [`OutputSet::path`], and
/// [`OutputSet::commit`] puts them in place. Dropped uncommitted, it leaves
/// no trace.
pub struct OutputSet {
    target: PathBuf,
    staging: PathBuf,
    inputs: Vec<PathBuf>,
    _registered: Staged,
}

impl OutputSet {
    /// Starts writing the directory `target`, named by `option` in errors;
    /// `inputs` are the run's input files, which no output may replace.
    /// Checked before any work: `target` must be a directory or absent.
    pub fn begin(target: &Path, option: &str, inputs: &[&Path]) -> Result<Self, Failure> {
        if target.exists() && !target.is_dir() {
            return Err(InputError::option(
                option,
                format!(
                    "'{}' is a file; the output is a directory",
                    target.display()
                ),
            )
            .into());
        }
        let parent = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        std::fs::create_dir_all(parent).map_err(|e| output_error(parent, &e))?;
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        // (The staging directory's name is no concern of the user's: errors
        // name the target.)
        let staging = tempfile::Builder::new()
            .prefix(&format!(".{name}.railmon-"))
            .tempdir_in(parent)
            .map_err(|e| output_error(target, &e))?
            .keep();
        Ok(Self {
            target: target.to_owned(),
            _registered: staged(&staging),
            staging,
            inputs: inputs
                .iter()
                .filter_map(|p| std::fs::canonicalize(p).ok())
                .collect(),
        })
    }

    /// Where the files are written until the commit.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// The directory the files will be in.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Moves every staged file into the target, or none: each destination
    /// is checked first.
    pub fn commit(self) -> Result<(), Failure> {
        let _lock = registry(); // a Ctrl-C now waits for the commit
        let fail = |what: &Path, e: std::io::Error| output_error(what, &e);
        if !self.target.exists() {
            return std::fs::rename(&self.staging, &self.target).map_err(|e| fail(&self.target, e));
        }
        let mut files = Vec::new();
        list_files(&self.staging, Path::new(""), &mut files).map_err(|e| fail(&self.staging, e))?;
        for rel in &files {
            let dest = self.target.join(rel);
            if dest.is_dir() {
                return Err(InputError::new(
                    &dest,
                    None,
                    None,
                    "a directory is in the way of an output file; nothing was written",
                )
                .into());
            }
            if let Some(parent) = rel.parent().filter(|p| !p.as_os_str().is_empty()) {
                let dir = self.target.join(parent);
                if dir.exists() && !dir.is_dir() {
                    return Err(InputError::new(
                        &dir,
                        None,
                        None,
                        "a file is in the way of an output directory; nothing was written",
                    )
                    .into());
                }
            }
            if let Ok(canonical) = std::fs::canonicalize(&dest) {
                if self.inputs.contains(&canonical) {
                    return Err(InputError::new(
                        &dest,
                        None,
                        None,
                        "is an input of this run and would be replaced by an output: choose another output directory",
                    )
                    .into());
                }
            }
        }
        for rel in &files {
            let dest = self.target.join(rel);
            if let Some(parent) = dest.parent() {
                std::fs::create_dir_all(parent).map_err(|e| fail(parent, e))?;
            }
            std::fs::rename(self.staging.join(rel), &dest).map_err(|e| fail(&dest, e))?;
        }
        Ok(())
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        // After a commit by rename the staging path no longer exists.
        let _ = std::fs::remove_dir_all(&self.staging);
    }
}

/// The files under `dir`, as paths relative to it (`prefix` so far).
fn list_files(dir: &Path, prefix: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let rel = prefix.join(entry.file_name());
        if entry.file_type()?.is_dir() {
            list_files(&entry.path(), &rel, out)?;
        } else {
            out.push(rel);
        }
    }
    out.sort();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(p: &Path, text: &str) {
        std::fs::write(p, text).unwrap();
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_new_directory_appears_whole_at_commit() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("out");
        let set = OutputSet::begin(&target, "--out", &[]).unwrap();
        write(&set.path().join("a.csv"), "a");
        std::fs::create_dir(set.path().join("sub")).unwrap();
        write(&set.path().join("sub/b.csv"), "b");
        assert!(!target.exists(), "nothing in place before the commit");
        set.commit().unwrap();
        assert_eq!(entries(&target), ["a.csv", "sub"]);
        assert_eq!(
            std::fs::read_to_string(target.join("sub/b.csv")).unwrap(),
            "b"
        );
        assert_eq!(entries(root.path()), ["out"], "no staging directory left");
    }

    #[test]
    fn a_failed_run_leaves_the_previous_results_and_no_staging() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("out");
        std::fs::create_dir(&target).unwrap();
        write(&target.join("a.csv"), "old");
        {
            let set = OutputSet::begin(&target, "--out", &[]).unwrap();
            write(&set.path().join("a.csv"), "new, but the run fails");
        } // dropped uncommitted
        assert_eq!(
            std::fs::read_to_string(target.join("a.csv")).unwrap(),
            "old"
        );
        assert_eq!(entries(root.path()), ["out"]);
    }

    #[test]
    fn a_commit_replaces_namesakes_and_keeps_other_files() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("out");
        std::fs::create_dir(&target).unwrap();
        write(&target.join("a.csv"), "old");
        write(&target.join("notes.txt"), "mine");
        let set = OutputSet::begin(&target, "--out", &[]).unwrap();
        write(&set.path().join("a.csv"), "new");
        set.commit().unwrap();
        assert_eq!(
            std::fs::read_to_string(target.join("a.csv")).unwrap(),
            "new"
        );
        assert_eq!(
            std::fs::read_to_string(target.join("notes.txt")).unwrap(),
            "mine"
        );
        assert_eq!(entries(root.path()), ["out"]);
    }

    #[test]
    fn a_directory_in_the_way_of_one_file_writes_none() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("out");
        std::fs::create_dir_all(target.join("b.csv")).unwrap();
        write(&target.join("a.csv"), "old");
        let set = OutputSet::begin(&target, "--out", &[]).unwrap();
        write(&set.path().join("a.csv"), "new");
        write(&set.path().join("b.csv"), "new");
        let e = set.commit().unwrap_err().to_string();
        assert!(e.contains("b.csv") && e.contains("in the way"), "{e}");
        assert_eq!(
            std::fs::read_to_string(target.join("a.csv")).unwrap(),
            "old"
        );
        assert_eq!(entries(root.path()), ["out"]);
    }

    #[test]
    fn an_output_that_would_replace_an_input_is_refused_and_writes_none() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("out");
        std::fs::create_dir(&target).unwrap();
        let input = target.join("summary.json");
        write(&input, "the input");
        let set = OutputSet::begin(&target, "--out", &[&input]).unwrap();
        write(&set.path().join("comfort.csv"), "new");
        write(&set.path().join("summary.json"), "new");
        let e = set.commit().unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("summary.json"), "{e}");
        assert_eq!(std::fs::read_to_string(&input).unwrap(), "the input");
        assert_eq!(entries(&target), ["summary.json"]);
    }

    #[test]
    fn a_file_as_the_target_is_refused_before_any_work() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("out");
        write(&target, "a file");
        let e = OutputSet::begin(&target, "--out", &[]).err().unwrap();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().starts_with("--out:"), "{e}");
    }

    #[test]
    fn staging_paths_are_registered_while_they_live() {
        let root = tempfile::tempdir().unwrap();
        let set = OutputSet::begin(&root.path().join("out"), "--out", &[]).unwrap();
        let staging = set.path().to_owned();
        assert!(registry().contains(&staging));
        drop(set);
        assert!(!registry().contains(&staging));
        assert!(!staging.exists());
    }
}
