//! The experiments' configurations (docs/choices.md §4.1): reading a file over an experiment's
//! defaults, the learning parameters every experiment shares, and the checks a configuration
//! passes once before it runs.

pub mod checked;
pub mod file;
pub mod layers;
pub mod learning;
