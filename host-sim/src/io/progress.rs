//! A progress bar on stderr for a long run, shown only on a terminal (never
//! in pipes, files or tests), updated every hundredth of the work so that
//! the loop it counts stays as fast as without it.

use indicatif::{ProgressBar, ProgressStyle};

/// Work shorter than this many steps finishes before a bar is worth it.
pub const MIN_STEPS_SHOWN: u64 = 200_000;

/// Counts `total` steps of the work named `label`.
pub struct Progress {
    bar: Option<ProgressBar>,
    every: u64,
}

impl Progress {
    /// A bar when stderr is a terminal and the work is long, else nothing.
    pub fn new(label: &str, total: u64) -> Self {
        let shown = std::io::IsTerminal::is_terminal(&std::io::stderr());
        Self::with(label, total, shown && total >= MIN_STEPS_SHOWN)
    }

    /// A bar if `shown`.
    pub fn with(label: &str, total: u64, shown: bool) -> Self {
        let bar = shown.then(|| {
            let b = ProgressBar::new(total);
            b.set_style(
                ProgressStyle::with_template(&format!(
                    "{label} {{bar:40}} {{percent:>3}}% {{eta}} left"
                ))
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            b
        });
        Self {
            bar,
            every: (total / 100).max(1),
        }
    }

    /// Step `k` of the total is reached.
    #[inline]
    pub fn at(&self, k: u64) {
        if k.is_multiple_of(self.every) {
            if let Some(b) = &self.bar {
                b.set_position(k);
            }
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
