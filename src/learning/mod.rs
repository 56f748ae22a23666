//! The learning core (docs/method.md §1): everything here is generic over [`environment::Environment`].
//!
//! In the paper's order: the basis φ, policies, episodic data sets, the empirical ψ̂, importance
//! weights, the importance-weighted least-squares fit, sample-reuse policy evaluation, the
//! reward-free criterion J, active policy iteration, and the performance measure; and plain LSPI,
//! the method it extends.

pub mod basis;
pub mod criterion;
pub mod dataset;
pub mod environment;
pub mod error;
pub mod evaluation;
pub mod features;
pub mod iteration;
pub mod least_squares;
pub mod lspi;
pub mod observation;
pub mod params;
pub mod performance;
pub mod policy;
pub mod psi;
pub mod rng;
pub mod weights;
