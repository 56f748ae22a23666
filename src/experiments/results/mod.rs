//! The result model (docs/choices.md §4): per-trial rows and the files that hold them, curves,
//! the paper's claims, and the tables and summary a run writes.

pub(crate) mod claims;
pub(crate) mod curves;
pub mod rows;
pub(crate) mod summary;
pub(crate) mod trial_files;
