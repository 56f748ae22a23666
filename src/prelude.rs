//! Everything a library user needs to run active policy iteration on an MDP of their own, in one
//! import: the environment interface, bases, policies, the loop's parameters, the loop itself,
//! the performance measure, the named random streams and the `Rng` trait they are drawn with
//! (docs/method.md §1).
//!
//! ```
//! use activepi::prelude::*;
//! let params = ApiParams { episodes: 10, ..ApiParams::paper(vec![CandidateSpec { epsilon: 0.3, alpha: None, mu: 0.0 }]) };
//! assert_eq!(params.fit, FitParams::paper(0.9));
//! let x: f64 = TrialSeed { master: 1, trial: 0 }.stream(Purpose::Test, 0).random();
//! assert!((0.0..1.0).contains(&x));
//! ```

pub use crate::experiments::compare::{self, compare, Compared, Comparison};
pub use crate::experiments::error::ExperimentError;
pub use crate::experiments::results::metric::Metric;
pub use crate::learning::basis::{Basis, GaussianBasis, TabularBasis};
pub use crate::learning::criterion::JMode;
pub use crate::learning::environment::{Environment, State, Step};
pub use crate::learning::error::{Fault, LearningError, NumericalFault, Place, Stage};
pub use crate::learning::evaluation::{Estimator, FitParams, Nu};
pub use crate::learning::iteration::{ApiParams, Improvement, IterationLog, IterationRecord, Learner, Strategy};
pub use crate::learning::performance::{measure, MeasureError, Performance, TestEpisodes};
pub use crate::learning::policy::{CandidateSpec, Greedy, LinearQ, Policy, Ties};
pub use crate::learning::rng::{episode_stream, stream, Purpose, Stream, TrialSeed};
pub use crate::report::stats::{Stats, StatsError};
pub use rand::Rng;
