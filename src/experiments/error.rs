//! The experiments' errors (docs/choices.md §4): a configuration that is refused, a trial the
//! learning core stopped, or the run store. The command line maps a refused configuration or
//! directory to exit code 2 and every other failure to 1.

use thiserror::Error;

use crate::experiments::config::checked::ConfigError;
use crate::experiments::runs::store::StoreError;
use crate::learning::error::LearningError;
use crate::learning::iteration::Strategy;
use crate::learning::params::InvalidParameter;

/// Why an experiment did not produce its results.
#[derive(Debug, Error)]
pub enum ExperimentError {
    /// A configuration value outside its range, named by its key.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A configuration file that cannot be read as the experiment's configuration.
    #[error(transparent)]
    File(#[from] crate::experiments::config::file::ConfigFileError),
    /// A layer of a front end's configuration (file, keys, `--set`) is refused.
    #[error(transparent)]
    Layer(#[from] crate::experiments::config::layers::LayerError),
    /// A basis that cannot be built.
    #[error("basis: {0}")]
    Basis(#[from] crate::learning::basis::BasisError),
    /// A task basis (docs/bases.md) that cannot be built.
    #[error("basis: {0}")]
    Features(#[from] crate::learning::features::FeatureError),
    /// A sweep's axes or grid points are refused.
    #[error(transparent)]
    Sweep(#[from] crate::experiments::config::checked::SweepError),
    /// One job's trial was stopped by the learning core.
    #[error("grid point {point}, trial {trial}, strategy {strategy}: {source}")]
    Trial {
        /// The grid point (0 for a single-point experiment).
        point: usize,
        /// The trial (0-based).
        trial: usize,
        /// The strategy.
        strategy: Strategy,
        /// What stopped it.
        source: LearningError,
    },
    /// One trial of Figures 2 and 3 (a base policy's one-step design) was stopped.
    #[error("base policy {base_policy}, trial {trial}: {source}")]
    Design {
        /// The base policy (`RRRRRLLLLL`).
        base_policy: String,
        /// The trial (0-based).
        trial: usize,
        /// What stopped it.
        source: LearningError,
    },
    /// The parts of an experiment do not fit together (basis, initial policy, environment).
    #[error(transparent)]
    Parts(LearningError),
    /// A statistic of a result that has none: a strategy or iteration that did not run.
    #[error("no statistics of {what}: {source}")]
    Statistics {
        /// What was asked for.
        what: String,
        /// Why there are none.
        source: crate::report::stats::StatsError,
    },
    /// A run's rows break the invariants of its result files (a fault of this build, never of
    /// the input: the run writes nothing).
    #[error("the run's rows break an invariant of its result files: {0}")]
    Rows(#[from] crate::experiments::runs::verify::RowFault),
    /// The run store refused a directory or could not write it.
    #[error(transparent)]
    Store(#[from] StoreError),
}

impl From<InvalidParameter> for ExperimentError {
    fn from(e: InvalidParameter) -> Self {
        ExperimentError::Config(e.into())
    }
}

impl From<LearningError> for ExperimentError {
    /// A learning error outside any trial: the parts of an experiment refused while building it.
    fn from(e: LearningError) -> Self {
        match e {
            LearningError::Invalid(p) => p.into(),
            other => ExperimentError::Parts(other),
        }
    }
}
