//! The experiments (docs/choices.md §4), in folders by job: `runs` is the machinery of runs
//! (jobs and shards, the runner, the run store, merge, timing, the CI regression suite, the
//! equivalence gate), `config` the configurations (files, the learning parameters, checks),
//! `results` the result model (rows, curves, claims, summaries, result files), and `chain` and
//! `batting` the experiments themselves (the chain walk's Figures 2–3 and 4, docs/chain-walk.md
//! §2; the batting Figure 6, sweeps and the bench, docs/batting-scene.md §3). `compare` runs the
//! paper's protocol on a user's own environment.

#[cfg(feature = "physics")]
pub mod batting;
pub mod chain;
pub mod compare;
pub mod config;
pub mod error;
pub mod pendulum;
pub mod results;
pub mod runs;
pub mod standard;

/// An experiment's name, as result directories and manifests give it (`chain-fig4`,
/// `batting-fig6`, ...; docs/choices.md §4). The [`runs::registry::Registry`] maps a name to
/// the experiment; a name no registry holds is refused where a directory is read.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
pub struct Experiment(std::borrow::Cow<'static, str>);

impl Experiment {
    /// The experiment called `name`.
    pub const fn named(name: &'static str) -> Self {
        Experiment(std::borrow::Cow::Borrowed(name))
    }

    /// Its name.
    pub fn name(&self) -> &str {
        &self.0
    }
}

impl std::fmt::Display for Experiment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

pub use results::summary::RunOutput;
