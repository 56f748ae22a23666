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
//! - [`experiments`], [`report`] and `cli` (feature `cli`): the paper's figures, result files and
//!   the command line;
//! - [`keys`]: dotted keys (`scene.ball.distance`) over any serialised configuration;
//! - [`prelude`]: one import for running the method on an MDP of your own (see
//!   `examples/custom_mdp.rs`).
//!
//! Cargo features (all on by default): `physics` (the batting robot; needs Debian's `libode-dev`
//! and libclang at build time), `plots` (SVG and PNG figures through plotters) and `cli` (the
//! `activepi` binary; implies both). With `default-features = false` the learning core, the chain
//! walk and its experiments build with no system package.

#[cfg(feature = "cli")]
pub mod cli;
pub mod environments;
pub mod experiments;
pub mod keys;
pub mod learning;
#[cfg(feature = "physics")]
pub mod physics;
pub mod prelude;
pub mod report;
