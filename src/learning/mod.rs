//! The learning core (SPEC §1): everything here is generic over [`environment::Environment`].
//!
//! In the paper's order: the basis φ, policies, episodic data sets, the empirical ψ̂, importance
//! weights, the importance-weighted least-squares fit, the reward-free criterion J, and
//! (active) sample-reuse policy iteration.

pub mod basis;
pub mod criterion;
pub mod dataset;
pub mod environment;
pub mod least_squares;
pub mod policy;
pub mod psi;
pub mod rng;
pub mod weights;
