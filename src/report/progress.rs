//! Progress on long runs: a bar on a terminal (with the `cli` feature), a few plain lines
//! otherwise, nothing when quiet.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};

#[cfg(feature = "cli")]
use indicatif::{ProgressBar, ProgressStyle};

/// A thread-safe progress counter over a known number of units of work.
pub struct Progress {
    #[cfg(feature = "cli")]
    bar: Option<ProgressBar>,
    plain: bool,
    total: u64,
    done: AtomicU64,
    label: String,
}

impl Progress {
    /// Progress over `total` units; `quiet` silences it.
    pub fn new(label: &str, total: u64, quiet: bool) -> Self {
        let bar_here = cfg!(feature = "cli") && std::io::stderr().is_terminal();
        #[cfg(feature = "cli")]
        let bar = (!quiet && bar_here).then(|| {
            let bar = ProgressBar::new(total);
            bar.set_style(
                ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} {elapsed_precise} (eta {eta})")
                    .expect("valid template")
                    .progress_chars("=> "),
            );
            bar.set_message(label.to_string());
            bar
        });
        Self {
            #[cfg(feature = "cli")]
            bar,
            plain: !quiet && !bar_here,
            total,
            done: AtomicU64::new(0),
            label: label.to_string(),
        }
    }

    /// No output at all (library use, tests).
    pub fn hidden() -> Self {
        Self::new("", 0, true)
    }

    /// One more unit done.
    pub fn tick(&self) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        #[cfg(feature = "cli")]
        if let Some(bar) = &self.bar {
            bar.inc(1);
            return;
        }
        if self.plain && self.total > 0 {
            let step = self.total.div_ceil(10);
            if done.is_multiple_of(step) || done == self.total {
                eprintln!("{}: {done}/{} ({}%)", self.label, self.total, 100 * done / self.total);
            }
        }
    }

    /// Units done so far.
    pub fn done(&self) -> u64 {
        self.done.load(Ordering::Relaxed)
    }

    /// Ends the bar.
    pub fn finish(&self) {
        #[cfg(feature = "cli")]
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
