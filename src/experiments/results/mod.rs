//! The result model (docs/choices.md §4): per-trial rows and the files that hold them, curves,
//! the paper's claims, and the tables and summary a run writes.

pub mod claims;
pub mod curves;
pub mod file;
pub mod metric;
pub mod rows;
pub mod summary;
pub mod trial_files;
