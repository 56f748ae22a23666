//! The paper's experiments: the chain walk's Figures 2, 3 (one-step sampling-policy selection)
//! and 4 (active policy iteration), SPEC §2.

pub mod chain_fig23;
pub mod chain_fig4;
pub mod curves;
pub mod validate;

use crate::report::files::Table;

/// What an experiment produces (SPEC §4): the tidy curves, the per-trial rows, its figures (file
/// name, SVG) and the experiment-specific part of `summary.json`. The command line adds the
/// resolved configuration, seed, version and timing when it writes them.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// `curves.csv`.
    pub curves: Table,
    /// `trials.csv`.
    pub trials: Table,
    /// Figures.
    pub figures: Vec<(String, String)>,
    /// Experiment-specific summary fields.
    pub summary: serde_json::Value,
}
