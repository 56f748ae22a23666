//! The paper's experiments: the chain walk's Figures 2, 3 (one-step sampling-policy selection)
//! and 4 (active policy iteration), docs/chain-walk.md §2.

pub mod api_runner;
#[cfg(feature = "physics")]
pub mod batting_basis;
#[cfg(feature = "physics")]
pub mod batting_bench;
#[cfg(feature = "physics")]
pub mod batting_fig6;
#[cfg(feature = "physics")]
pub mod batting_sweep;
pub mod chain_fig23;
pub mod chain_fig4;
pub(crate) mod claims;
pub mod compare;
pub mod config_file;
pub(crate) mod curves;
pub mod equivalence;
pub mod error;
pub mod learning_config;
#[cfg(feature = "physics")]
pub mod merge;
#[cfg(feature = "physics")]
pub mod presets;
pub mod protocol;
pub mod provenance;
#[cfg(feature = "physics")]
pub mod regression;
pub mod rows;
pub mod store;
pub(crate) mod summary;
pub mod timing;
pub(crate) mod trial_files;
pub mod validate;

/// The experiments, as result directories and manifests name them (docs/choices.md §4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Experiment {
    /// Figures 2 and 3 (`activepi chain fig23`).
    ChainFig23,
    /// Figure 4 (`activepi chain fig4`).
    ChainFig4,
    /// Figure 6 (`activepi batting fig6`).
    BattingFig6,
    /// A physics sweep (`activepi batting sweep`).
    BattingSweep,
}

impl Experiment {
    /// The name of result files: `chain-fig23`, `chain-fig4`, `batting-fig6`, `batting-sweep`.
    pub fn name(self) -> &'static str {
        match self {
            Experiment::ChainFig23 => "chain-fig23",
            Experiment::ChainFig4 => "chain-fig4",
            Experiment::BattingFig6 => "batting-fig6",
            Experiment::BattingSweep => "batting-sweep",
        }
    }
}

impl std::fmt::Display for Experiment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What an experiment produces (docs/choices.md §4): its result files (name, contents) — tidy curves, the
/// per-trial rows, figures — and the experiment-specific part of `summary.json`. The run store
/// adds the resolved configuration, seed, version and timing when it writes them.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// Result files (name, bytes) in writing order.
    pub files: Vec<(String, Vec<u8>)>,
    /// Experiment-specific summary fields.
    pub summary: serde_json::Value,
}

#[cfg(test)]
mod tests {
    use super::Experiment;

    #[test]
    fn an_experiment_is_written_by_its_name_in_manifests() {
        use Experiment::*;
        for e in [ChainFig23, ChainFig4, BattingFig6, BattingSweep] {
            assert_eq!(serde_json::to_value(e).unwrap(), serde_json::json!(e.name()));
            assert_eq!(serde_json::from_value::<Experiment>(serde_json::json!(e.name())).unwrap(), e);
        }
        assert!(serde_json::from_value::<Experiment>(serde_json::json!("chain-fig5")).is_err());
    }
}
