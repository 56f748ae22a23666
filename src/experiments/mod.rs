//! The paper's experiments: the chain walk's Figures 2, 3 (one-step sampling-policy selection)
//! and 4 (active policy iteration), docs/chain-walk.md §2.

pub mod api_runner;
pub mod batting_basis;
pub mod batting_fig6;
pub mod batting_sweep;
pub mod chain_fig23;
pub mod chain_fig4;
pub mod config_file;
pub mod curves;
pub mod learning_config;
pub mod regression;
pub mod validate;

/// What an experiment produces (docs/choices.md §4): its result files (name, contents) — tidy curves, the
/// per-trial rows, figures — and the experiment-specific part of `summary.json`. The command line
/// adds the resolved configuration, seed, version and timing when it writes them.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// Result files (name, bytes) in writing order.
    pub files: Vec<(String, Vec<u8>)>,
    /// Experiment-specific summary fields.
    pub summary: serde_json::Value,
}
