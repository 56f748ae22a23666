//! The registry of experiments (docs/adding-an-experiment.md): one entry per experiment, by
//! its name, through which every front end runs it from a configuration, merges its shards and
//! reruns its CI-scale regression run. A [`Protocol`] experiment is registered with
//! [`Registry::with`]; an experiment of another shape implements [`Entry`] itself.
//! `crate::experiments::standard::registry` holds the paper's experiments.

use std::path::{Path, PathBuf};

use crate::experiments::config::checked::Checked;
use crate::experiments::config::layers::{layered, Layers};
use crate::experiments::error::ExperimentError;
use crate::experiments::results::summary::InMemory;
use crate::experiments::runs::merge::{load_as, merge_as, Inputs};
use crate::experiments::runs::protocol::{self, Outcome, Protocol, Target};
use crate::experiments::runs::regression::CiRun;
use crate::experiments::runs::store::{config_toml, JobStore};
use crate::experiments::runs::store::{Manifest, Role, StoreError};
use crate::experiments::Experiment;
use crate::report::progress::Progress;

/// How a run reports progress: given the number of jobs it runs, the [`Progress`] it ticks.
pub type MakeProgress<'a> = &'a dyn Fn(&Experiment, usize) -> Progress;

/// One registered experiment, as the front ends reach it.
pub trait Entry: Send + Sync {
    /// Its name in manifests and result directories.
    fn experiment(&self) -> Experiment;
    /// One line on what it is.
    fn about(&self) -> &'static str;
    /// The command line that runs it (`batting fig6`).
    fn command(&self) -> &'static str;
    /// The presets it starts from, if any.
    fn presets(&self) -> Vec<&'static str>;
    /// Runs it into `target` from its base (the defaults, or `preset`) with `layers` over it,
    /// checked once: the one path by which the command line runs an experiment.
    fn run_in(
        &self,
        preset: Option<&str>,
        layers: &Layers<'_>,
        target: &Target,
        progress: MakeProgress<'_>,
    ) -> Result<Outcome, ExperimentError>;
    /// Runs it with the configuration `config` (TOML keys over its defaults; `""` is the
    /// defaults) into `target`.
    fn run(&self, config: &str, target: &Target, progress: MakeProgress<'_>) -> Result<Outcome, ExperimentError> {
        self.run_in(None, &Layers { file: Some(config), ..Layers::default() }, target, progress)
    }
    /// Runs it whole in memory, writing nothing: its base (the defaults, or `preset`), `layers`
    /// over it, checked once; every job on the current rayon pool until `store` refuses one.
    fn run_layered(
        &self,
        preset: Option<&str>,
        layers: &Layers<'_>,
        store: &dyn JobStore,
        progress: MakeProgress<'_>,
    ) -> Result<InMemory, ExperimentError>;
    /// The configuration text `config` (a run's `config.toml`) read over its defaults and
    /// checked, as this build writes it: a key the text lacks (one added after the run) comes
    /// at its default.
    fn resolve(&self, config: &str) -> Result<String, ExperimentError>;
    /// The run of `inputs` (one whole run of it, or all its shards) rebuilt in memory from its
    /// rows, writing nothing.
    fn load(&self, inputs: &Inputs) -> Result<InMemory, ExperimentError>;
    /// Merges `inputs`, shards of one run of it, into `out` (`force`: replace results there).
    fn merge(&self, inputs: &Inputs, out: &Path, force: bool) -> Result<Manifest, ExperimentError>;
    /// Its CI-scale regression run.
    fn ci_run(&self) -> Result<CiRun, ExperimentError>;
}

/// The entry of a [`Protocol`] experiment: running, resuming, sharding and merging come from
/// the protocol.
struct Registered<P>(std::marker::PhantomData<fn() -> P>);

impl<P: Protocol> Registered<P> {
    /// Its configuration from `preset` (or the defaults) and `layers`, checked.
    fn checked(preset: Option<&str>, layers: &Layers<'_>) -> Result<Checked<P::Config>, ExperimentError> {
        Ok(Checked::new(layered(P::base(preset)?, layers, P::SHORT_FORMS)?)?)
    }
}

impl<P: Protocol + 'static> Entry for Registered<P>
where
    P::Config: 'static,
{
    fn experiment(&self) -> Experiment {
        P::EXPERIMENT
    }
    fn about(&self) -> &'static str {
        P::ABOUT
    }
    fn command(&self) -> &'static str {
        P::COMMAND
    }
    fn presets(&self) -> Vec<&'static str> {
        P::preset_names()
    }
    fn run_in(
        &self,
        preset: Option<&str>,
        layers: &Layers<'_>,
        target: &Target,
        progress: MakeProgress<'_>,
    ) -> Result<Outcome, ExperimentError> {
        let cfg = Self::checked(preset, layers)?;
        protocol::run::<P>(&cfg, target, |jobs| progress(&P::EXPERIMENT, jobs))
    }
    fn run_layered(
        &self,
        preset: Option<&str>,
        layers: &Layers<'_>,
        store: &dyn JobStore,
        progress: MakeProgress<'_>,
    ) -> Result<InMemory, ExperimentError> {
        protocol::in_memory::<P>(&Self::checked(preset, layers)?, store, |jobs| progress(&P::EXPERIMENT, jobs))
    }
    fn resolve(&self, config: &str) -> Result<String, ExperimentError> {
        Ok(config_toml(&Self::checked(None, &Layers { file: Some(config), ..Layers::default() })?)?)
    }
    fn load(&self, inputs: &Inputs) -> Result<InMemory, ExperimentError> {
        load_as::<P>(inputs)
    }
    fn merge(&self, inputs: &Inputs, out: &Path, force: bool) -> Result<Manifest, ExperimentError> {
        merge_as::<P>(inputs, out, force)
    }
    fn ci_run(&self) -> Result<CiRun, ExperimentError> {
        CiRun::of::<P>()
    }
}

/// The experiments a front end knows, by name.
#[derive(Default)]
pub struct Registry {
    entries: Vec<Box<dyn Entry>>,
}

/// What a merge wrote.
pub struct Merged {
    /// The experiment of the shards.
    pub experiment: Experiment,
    /// The complete manifest of the merged directory.
    pub manifest: Manifest,
}

impl Registry {
    /// No experiment.
    pub fn new() -> Self {
        Self::default()
    }

    /// This registry and the [`Protocol`] experiment `P`.
    ///
    /// # Panics
    /// When an experiment of `P`'s name is registered already (a programming error, caught by
    /// the first test that builds the registry).
    pub fn with<P: Protocol + 'static>(self) -> Self
    where
        P::Config: 'static,
    {
        self.with_entry(Box::new(Registered::<P>(std::marker::PhantomData)))
    }

    /// This registry and `entry`.
    ///
    /// # Panics
    /// As [`Registry::with`].
    pub fn with_entry(mut self, entry: Box<dyn Entry>) -> Self {
        let name = entry.experiment();
        assert!(self.get(&name).is_none(), "experiment {name} is registered twice");
        self.entries.push(entry);
        self
    }

    /// The entry of `experiment`, if registered.
    pub fn get(&self, experiment: &Experiment) -> Option<&dyn Entry> {
        self.entries.iter().find(|e| e.experiment() == *experiment).map(|e| e.as_ref())
    }

    /// The entry called `name` (as a front end gives it), or a refusal that lists the names.
    pub fn named(&self, name: &str) -> Result<&dyn Entry, ExperimentError> {
        self.entries()
            .find(|e| e.experiment().name() == name.trim())
            .ok_or_else(|| crate::learning::params::invalid("experiment", name, &self.names()).into())
    }

    /// Every entry, in registration order.
    pub fn entries(&self) -> impl Iterator<Item = &dyn Entry> {
        self.entries.iter().map(|e| e.as_ref())
    }

    /// The registered names, comma-separated (for messages).
    pub fn names(&self) -> String {
        self.entries().map(|e| e.experiment().to_string()).collect::<Vec<_>>().join(", ")
    }

    /// Merges the shard directories `shards` (all N of one run, or one whole run) into `out`
    /// through the entry of their experiment.
    pub fn merge(&self, shards: &[PathBuf], out: &Path, force: bool) -> Result<Merged, ExperimentError> {
        let inputs = Inputs::read(shards, out)?;
        let manifest = self.entry_of(&inputs)?.merge(&inputs, out, force)?;
        Ok(Merged { experiment: inputs.experiment().clone(), manifest })
    }

    /// The run in the directories `dirs` (one whole run, or all N shards of one), rebuilt in
    /// memory through the entry of its experiment: the result tables a front end reads
    /// (docs/python.md §7.4), from the run's rows rather than its CSV text.
    pub fn load(&self, dirs: &[PathBuf]) -> Result<InMemory, ExperimentError> {
        let inputs = Inputs::of(dirs)?;
        self.entry_of(&inputs)?.load(&inputs)
    }

    /// The entry of the experiment of `inputs`, or a refusal that names it and the registered ones.
    fn entry_of(&self, inputs: &Inputs) -> Result<&dyn Entry, StoreError> {
        let experiment = inputs.experiment();
        self.get(experiment).ok_or_else(|| StoreError::Refused {
            role: Role::Shard,
            dir: inputs.first_dir().to_path_buf(),
            reason: format!(
                "it holds experiment {experiment}, which this build does not have (allowed: {})",
                self.names()
            ),
        })
    }

    /// The CI-scale regression run of every entry, in registration order.
    pub fn ci_runs(&self) -> Result<Vec<CiRun>, ExperimentError> {
        self.entries().map(|e| e.ci_run()).collect()
    }
}
