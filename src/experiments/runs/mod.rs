//! The machinery of runs (docs/choices.md §4): the jobs of a run and its shards, the runner that
//! executes them, the run store that keeps them, the protocol every policy-iteration experiment
//! implements, merging shards, timing, the CI-scale regression suite, the equivalence gate, and the invariants
//! every kept row satisfies.

pub mod equivalence;
pub mod job;
pub mod lock;
pub mod merge;
pub mod pool;
pub mod protocol;
pub mod provenance;
pub mod registry;
pub mod regression;
pub mod runner;
pub mod store;
pub mod timing;
pub mod verify;
