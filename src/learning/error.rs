//! The learning core's errors (docs/method.md §1.9): a bad parameter, parts that do not fit
//! together, or an environment that returned a value no estimator can use. Every one names the
//! place, so that no run of the method turns a mistake into a silently wrong number.

use std::fmt;

use thiserror::Error;

use super::params::InvalidParameter;

/// Why the learning core refused to go on.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum LearningError {
    /// A parameter outside its allowed range, named by its configuration key.
    #[error(transparent)]
    Invalid(#[from] InvalidParameter),
    /// A part (basis, initial policy, candidate) made for another number of actions.
    #[error("{part} has {found} actions, but {against} has {expected}")]
    ActionCount {
        /// The part that does not fit.
        part: Part,
        /// Its number of actions.
        found: usize,
        /// What it was compared with.
        against: Part,
        /// That part's number of actions.
        expected: usize,
    },
    /// The environment changed its number of actions during a run.
    #[error("the environment has {found} actions at iteration {iteration}, but had {expected} when the run started")]
    ActionsChanged {
        /// l, the iteration about to start (or the test measurement's).
        iteration: usize,
        /// The number of actions it reports now.
        found: usize,
        /// The number it reported when the run was checked.
        expected: usize,
    },
    /// A fit, J or a measured total could not be computed as a finite number (docs/method.md §1.9).
    #[error("{fault} in the {stage} of iteration {iteration}")]
    Numerical {
        /// What the run was computing.
        stage: Stage,
        /// l (0: the initial policy's test).
        iteration: usize,
        /// What went wrong.
        fault: NumericalFault,
    },
    /// The environment produced an observation the method cannot use.
    #[error("{fault} at {place}")]
    Environment {
        /// Where in the run.
        place: Place,
        /// What was wrong.
        fault: Fault,
    },
}

/// A component of a run, as error messages name it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// The environment.
    Environment,
    /// The basis φ.
    Basis,
    /// The initial policy π₁.
    InitialPolicy,
    /// A policy being measured on test episodes.
    Policy,
}

impl fmt::Display for Part {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Part::Environment => "the environment",
            Part::Basis => "the basis",
            Part::InitialPolicy => "the initial policy",
            Part::Policy => "the measured policy",
        })
    }
}

/// What was wrong with one observation of the environment.
#[derive(Clone, Debug, PartialEq)]
pub enum Fault {
    /// A reward that is NaN or infinite.
    NonFiniteReward(f64),
    /// A state with a NaN or infinite coordinate (shown as `Debug` prints it).
    NonFiniteState(String),
    /// A state whose number of coordinates is not the basis's.
    StateDimension {
        /// Coordinates of the state.
        found: usize,
        /// Coordinates the basis's centres have.
        expected: usize,
    },
    /// Action probabilities of a policy at a state that are not a distribution over its actions
    /// (a negative or non-finite entry, a sum other than 1, or a greedy or fixed action outside
    /// the action set), shown as `Debug` prints them.
    NotADistribution(String),
    /// A discrete state outside the tabular basis's `0..states`.
    StateOutside {
        /// The state's index.
        index: usize,
        /// The basis's number of states.
        states: usize,
    },
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Fault::NonFiniteReward(r) => write!(f, "the environment returned a non-finite reward {r}"),
            Fault::NonFiniteState(s) => write!(f, "the environment returned a non-finite state {s}"),
            Fault::StateDimension { found, expected } => write!(
                f,
                "the environment returned a state with {found} coordinates, but the basis's centres have {expected}"
            ),
            Fault::NotADistribution(p) => {
                write!(f, "the policy's action probabilities {p} are not a distribution over its actions")
            }
            Fault::StateOutside { index, states } => {
                write!(f, "the environment returned state {index}, outside the tabular basis's states 0..{states}")
            }
        }
    }
}

/// Where a fault was found: the stage of an iteration and the 1-based episode and step
/// (step n is the transition from s_n; a state fault at step N + 1 is the episode's last state).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Place {
    /// What the run was doing.
    pub stage: Stage,
    /// l (0: the initial policy's test).
    pub iteration: usize,
    /// 1-based episode of the data set.
    pub episode: usize,
    /// 1-based step of the episode.
    pub step: usize,
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "iteration {}, {}, episode {}, step {}", self.iteration, self.stage, self.episode, self.step)
    }
}

/// The phases of an iteration that run episodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// Collecting the rewarded data set.
    Collect,
    /// Fitting θ̂ (policy evaluation, with IWCV's fits when ν = `iwcv`).
    Fit,
    /// Collecting reward-free draws for J (0-based draw r of R_J, candidate k 0-based).
    Criterion {
        /// The draw.
        draw: usize,
        /// The candidate.
        candidate: usize,
    },
    /// Test episodes measuring a policy.
    Test,
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Stage::Collect => write!(f, "rewarded collection"),
            Stage::Fit => write!(f, "fit of θ̂"),
            Stage::Criterion { draw, candidate } => {
                write!(f, "reward-free draw {} of candidate k={}", draw + 1, candidate + 1)
            }
            Stage::Test => write!(f, "test episodes"),
        }
    }
}

/// A fault found inside one data set, before the run says which stage and iteration it was in.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("{fault} at episode {episode}, step {step}")]
pub struct DataFault {
    /// 1-based episode.
    pub episode: usize,
    /// 1-based step.
    pub step: usize,
    /// What was wrong.
    pub fault: Fault,
}

impl DataFault {
    /// The error of this fault at `stage` of iteration `iteration`.
    pub fn at(self, stage: Stage, iteration: usize) -> LearningError {
        LearningError::Environment {
            place: Place { stage, iteration, episode: self.episode, step: self.step },
            fault: self.fault,
        }
    }
}

/// Why a least-squares fit, J or a measured total has no finite value (docs/method.md §1.9).
/// Nothing non-finite reaches a factorisation, and every factorisation has an iteration limit, so
/// each of these is reported instead of a hang or a silently wrong number.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum NumericalFault {
    /// An input of a computation holds a NaN or an infinity.
    #[error("the {quantity} holds a non-finite value {value}")]
    NonFiniteInput {
        /// Which input.
        quantity: Quantity,
        /// The first non-finite value.
        value: f64,
    },
    /// The SVD did not converge within its iteration limit.
    #[error("the SVD of the {quantity} did not converge within {iterations} iterations")]
    NoConvergence {
        /// Which matrix.
        quantity: Quantity,
        /// The limit.
        iterations: usize,
    },
    /// A result came out NaN or infinite (from finite inputs: an overflow).
    #[error("the {quantity} came out non-finite ({value}); the inputs overflow a double")]
    NonFiniteResult {
        /// Which result.
        quantity: Quantity,
        /// The first non-finite value.
        value: f64,
    },
    /// A weighted design of numerical rank 0 (every feature or every weight zero): its fit is 0
    /// and its J is 0 whatever the data, so neither is an estimate.
    #[error("the weighted design has numerical rank 0 (every feature or importance weight is zero)")]
    RankZero,
    /// A combination of fit parameters the estimator does not support (boxed: errors stay small).
    #[error(transparent)]
    Invalid(Box<super::params::InvalidParameter>),
}

impl From<super::params::InvalidParameter> for NumericalFault {
    fn from(e: super::params::InvalidParameter) -> Self {
        NumericalFault::Invalid(Box::new(e))
    }
}

/// The quantity a [`NumericalFault`] names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// The (weighted) design matrix ψ̂ or φ.
    Design,
    /// The importance weights of the regression.
    Weights,
    /// The rewards of the regression.
    Rewards,
    /// The triangle R of the design's QR factorisation.
    Triangle,
    /// The LSTD-Q system matrix A.
    LstdSystem,
    /// θ̂.
    Theta,
    /// J, the criterion's estimate.
    Criterion,
    /// A total of test rewards.
    TestTotal,
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Quantity::Design => "design matrix",
            Quantity::Weights => "importance weights",
            Quantity::Rewards => "rewards",
            Quantity::Triangle => "design's QR triangle",
            Quantity::LstdSystem => "LSTD-Q system matrix",
            Quantity::Theta => "fitted θ̂",
            Quantity::Criterion => "criterion J",
            Quantity::TestTotal => "total test reward",
        })
    }
}

/// Refuses inputs with a NaN or an infinity before they are computed with
/// ([`NumericalFault::NonFiniteInput`], naming the first).
pub(crate) fn check_input(values: &[f64], quantity: Quantity) -> Result<(), NumericalFault> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(NumericalFault::NonFiniteInput { quantity, value }),
        None => Ok(()),
    }
}

/// Refuses a result with a NaN or an infinity ([`NumericalFault::NonFiniteResult`], naming the
/// first).
pub(crate) fn check_result(values: &[f64], quantity: Quantity) -> Result<(), NumericalFault> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(NumericalFault::NonFiniteResult { quantity, value }),
        None => Ok(()),
    }
}
