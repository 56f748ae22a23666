//! Reading an experiment's configuration: the file of `--config` over the experiment's defaults.
//! The learning flags that override it are [`crate::experiments::learning_config::LearningFlags`]
//! and [`crate::experiments::learning_config::IterationFlags`].

use super::output::{read_config, RunOptions};
use super::CliError;
use crate::experiments::config_file::Layered;

/// The configuration file of `--config`, or the defaults.
pub fn load<T: Layered>(run: &RunOptions) -> Result<T, CliError> {
    run.config.as_deref().map_or_else(|| Ok(T::default()), read_config)
}
