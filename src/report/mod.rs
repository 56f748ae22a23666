//! Reporting (docs/choices.md §4): summary statistics, tidy CSV files written atomically, the JSON summary,
//! plots of the curves with error bars, and progress on long runs. The experiments never print;
//! the command line hands them a [`progress::Progress`] and writes their outcome with this module.

pub mod columns;
pub mod diff;
pub mod error;
pub mod figure;
pub mod files;
pub mod plot;
pub mod progress;
#[cfg(feature = "plots")]
pub(crate) mod render;
pub mod stats;
#[cfg(feature = "physics")]
pub mod swing;
