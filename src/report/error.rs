//! The report layer's errors: a result file that cannot be read or parsed, or a figure that
//! cannot be drawn.

use std::path::PathBuf;
use std::sync::Arc;

use thiserror::Error;

/// Why a result file could not be read, parsed or drawn.
#[derive(Clone, Debug, Error)]
pub enum ReportError {
    /// The file cannot be read.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: Arc<std::io::Error>,
    },
    /// The text is not the table it should be.
    #[error("{what}: {reason}")]
    Table {
        /// The file (or `CSV text`).
        what: String,
        /// Why.
        reason: String,
    },
    /// A figure could not be drawn or encoded.
    #[error("cannot draw the figure: {0}")]
    Plot(String),
}

impl ReportError {
    /// A table error about `what`.
    pub fn table(what: impl Into<String>, reason: impl ToString) -> Self {
        ReportError::Table { what: what.into(), reason: reason.to_string() }
    }
}
