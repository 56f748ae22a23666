//! Progress on long runs: a thread-safe counter over a known number of units of work that tells
//! an [`Observer`] of each unit done, and the [`Cancel`] switch a front end stops the run with.
//! The library draws nothing itself beyond [`PlainLines`]; the command line draws a bar
//! (`src/cli/progress.rs`) and Python calls back (docs/python.md §7.5).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

/// What sees a run's progress (from any worker thread, once per unit of work done).
pub trait Observer: Send + Sync {
    /// `done` of `total` units are finished.
    fn advanced(&self, done: u64, total: u64);
    /// The run is over (its last unit may not have been reached, if it failed).
    fn finished(&self) {}
}

/// A few plain lines on stderr, one per tenth of the work: `label: done/total (p%)`.
pub struct PlainLines {
    /// The run's name, at the start of each line.
    pub label: String,
}

impl Observer for PlainLines {
    fn advanced(&self, done: u64, total: u64) {
        let step = total.div_ceil(10).max(1);
        if done.is_multiple_of(step) || done == total {
            eprintln!("{}: {done}/{total} ({}%)", self.label, 100 * done / total.max(1));
        }
    }
}

/// A run's stop switch: once [`Cancel::cancel`] is called, the runner starts no further job and
/// the run fails as interrupted (Ctrl-C in Python, docs/python.md §7.4; an environment that
/// failed).
#[derive(Debug, Default)]
pub struct Cancel {
    cancelled: AtomicBool,
}

impl Cancel {
    /// Stops the run: no job starts after this, and no finishing job is kept.
    pub fn cancel(&self) {
        self.cancelled.store(true, Ordering::Relaxed);
    }

    /// Whether [`Cancel::cancel`] was called.
    pub fn cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }
}

/// A thread-safe progress counter over a known number of units of work, with the run's
/// [`Cancel`] switch where a front end holds one.
pub struct Progress {
    observer: Option<Box<dyn Observer>>,
    total: u64,
    done: AtomicU64,
    cancel: Option<Arc<Cancel>>,
}

impl Progress {
    /// Progress over `total` units, told to `observer`.
    pub fn new(total: u64, observer: Box<dyn Observer>) -> Self {
        Self { observer: Some(observer), total, done: AtomicU64::new(0), cancel: None }
    }

    /// Progress over `total` units in [`PlainLines`] labelled `label`, or none when `quiet`.
    pub fn plain(label: &str, total: u64, quiet: bool) -> Self {
        if quiet {
            Self::hidden()
        } else {
            Self::new(total, Box::new(PlainLines { label: label.to_string() }))
        }
    }

    /// No output at all (library use, tests).
    pub fn hidden() -> Self {
        Self { observer: None, total: 0, done: AtomicU64::new(0), cancel: None }
    }

    /// This progress, stopped by `cancel`.
    pub fn with_cancel(self, cancel: Arc<Cancel>) -> Self {
        Self { cancel: Some(cancel), ..self }
    }

    /// Whether the run was cancelled.
    pub fn cancelled(&self) -> bool {
        self.cancel.as_ref().is_some_and(|c| c.cancelled())
    }

    /// One more unit done.
    pub fn tick(&self) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(observer) = &self.observer {
            if self.total > 0 {
                observer.advanced(done, self.total);
            }
        }
    }

    /// Units done so far.
    pub fn done(&self) -> u64 {
        self.done.load(Ordering::Relaxed)
    }

    /// The units of work in all.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// Ends the run's progress.
    pub fn finish(&self) {
        if let Some(observer) = &self.observer {
            observer.finished();
        }
    }
}
