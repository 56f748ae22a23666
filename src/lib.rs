//! # activepi — Active Policy Iteration
//!
//! A reference implementation of *Active Policy Iteration* (Akiyama, Hachiya & Sugiyama, IJCAI-09):
//! least-squares policy iteration that reuses earlier samples through importance weights, and
//! chooses each iteration's sampling policy with a reward-free active-learning criterion J.
//! The project's `docs/` state every equation and every choice the paper leaves open; each module says
//! which section it implements.
//!
//! The modules read like the method:
//! - `physics` (feature `physics`): the Open Dynamics Engine binding and its safe wrapper;
//! - [`environments`]: the chain walk (docs/chain-walk.md §2) and the ball-batting robot (docs/batting-scene.md §3);
//! - [`learning`]: basis, policies, data sets, importance-weighted least squares, the criterion J
//!   and (active) policy iteration (docs/method.md §1);
//! - [`experiments`] and [`report`]: the paper's figures, the run store, merging, statistics and
//!   result files (the `activepi` binary, feature `cli`, only parses, prints and calls them);
//! - [`keys`]: dotted keys (`scene.ball.distance`) over any serialised configuration;
//! - [`prelude`]: one import for running the method on an MDP of your own (see
//!   `examples/custom_mdp.rs`).
//!
//! ## Quick start
//!
//! Compare active learning with the fixed sampling policies and the two passive baselines on the
//! paper's chain walk, with standard errors and paired differences (docs/method.md §1.7):
//!
//! ```
//! use std::sync::Arc;
//! use activepi::environments::chain_walk::{ChainBasis, ChainModel, ChainWalk, LEFT, RIGHT};
//! use activepi::prelude::*;
//!
//! let candidates = vec![
//!     CandidateSpec { epsilon: 0.1, alpha: Some(RIGHT), mu: 0.8 }, // k=1
//!     CandidateSpec { epsilon: 0.1, alpha: Some(LEFT), mu: 0.8 },  // k=2
//! ];
//! let params = ApiParams { iterations: 3, ..ApiParams::paper(candidates) };
//! let learner = Learner::new(Arc::new(ChainBasis::paper()), Policy::Uniform { num_actions: 2 }, params)?;
//! let strategies = ["k=1", "k=2", "AL", "on-policy", "random"].map(|s| s.parse().unwrap()).to_vec();
//! let cfg = Comparison { strategies, trials: 8, test_episodes: 20, test_steps: Some(20), ..Comparison::default() };
//! let model = Arc::new(ChainModel::paper());
//! let result = compare(move || ChainWalk::new(Arc::clone(&model)), &learner, &cfg)?;
//! let last = result.last_iteration();
//! let al = result.stats(Strategy::Active, last)?;
//! let versus_k1 = result.paired(Strategy::Active, Strategy::Fixed(0), last)?;
//! assert_eq!((al.n, versus_k1.n), (8, 8));
//! println!("AL {:.2} ± {:.2}; AL − k=1 {:+.2} ± {:.2}", al.mean, al.se, versus_k1.mean, versus_k1.se);
//! # Ok::<(), ExperimentError>(())
//! ```
//!
//! Your own MDP implements [`learning::environment::Environment`] (`examples/custom_mdp.rs` is a
//! grid world in under a hundred lines); a continuous state space takes a
//! [`learning::basis::GaussianBasis`]. Every mistake — a NaN reward, a state of the wrong
//! dimension, a basis for another number of actions, zero trials — comes back as a typed error
//! that names its place (docs/method.md §1.9).
//!
//! The paper's experiments are library calls too: a checked configuration
//! ([`experiments::config::checked::Checked`]) goes into an experiment's `Protocol::rows` and
//! `Protocol::output` (`experiments::chain::fig4::Fig4`, `experiments::batting::fig6::Fig6`); the
//! result directories of the command
//! line are [`experiments::runs::store`]'s, and [`experiments::standard::registry`] reaches every
//! experiment by its name (docs/adding-an-experiment.md).
//!
//! Cargo features (all on by default): `physics` (the batting robot; needs Debian's `libode-dev`
//! and libclang at build time), `plots` (SVG and PNG figures through plotters) and `cli` (the
//! `activepi` binary; implies both). With `default-features = false` the learning core, the chain
//! walk and its experiments build with no system package.

pub mod environments;
pub mod experiments;
pub mod keys;
pub mod learning;
#[cfg(feature = "physics")]
pub mod physics;
pub mod prelude;
pub mod report;
