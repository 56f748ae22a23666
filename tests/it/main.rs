//! The integration tests, linked once (one binary, one link of ODE): a module per job, from the
//! physics and the learning core through the experiments, the command line and bad input to the
//! property suites. `cargo test --test it MODULE::` runs one of them.

mod bad_input;
mod batting_abi;
mod batting_basis;
mod batting_cli;
mod batting_detach;
mod batting_determinism;
mod batting_fast_path;
mod batting_safety;
mod batting_scene;
mod chain_formulas;
mod cli;
mod compare;
mod config_layers;
mod decisive_files;
mod equivalence_gate;
mod learning_properties;
mod min_norm;
mod misuse;
mod open_choices;
mod pendulum;
mod properties;
mod registry;
mod regression;
mod study_tools;
mod sweep_grid;
mod trial_files;
