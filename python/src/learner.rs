//! Active policy iteration on a Gymnasium environment written in Python (docs/python.md §7.5): the
//! library's comparison (`experiments::compare`, the runner of every experiment, docs/method.md
//! §1.7) drives a Python object one step at a time through the [`Environment`] trait. With
//! `library.rs`, this is the only file that calls the activepi library.
//!
//! The Python side hands over an adapter with `reset(seed) -> obs` and `step(action) -> (obs,
//! reward, terminated, truncated)`, obs a float64 vector. The trait's methods cannot fail, so the
//! first Python exception or bad value is kept, every later call returns a terminal state without
//! calling Python, and [`compare`] raises the kept error once the comparison returns: no number
//! computed after it is reported.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, PoisonError};

use activepi::experiments::batting::fig6::Fig6Config;
use activepi::experiments::compare::{compare_in, Compared, Comparison, Metric};
use activepi::experiments::config::learning::{IterationConfig, LearningConfig};
use activepi::experiments::results::rows::TrialRow;
use activepi::learning::basis::{Basis, GaussianBasis};
use activepi::learning::environment::{Environment, State, Step};
use activepi::learning::iteration::{Learner, Strategy};
use activepi::learning::policy::{CandidateSpec, Policy};
use numpy::PyReadonlyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::library::Cancel;

/// An observation of the Python environment, divided coordinate-wise by the basis widths (so a
/// Gaussian of per-coordinate widths σ_d is one of width 1 on the scaled state), and keyed by the
/// exact bit pattern of the observation (docs/method.md §1.3: ψ̂ pools exactly equal states).
#[derive(Clone, Debug)]
pub struct Observation {
    scaled: Vec<f64>,
    key: u64,
}

impl State for Observation {
    type Key = u64;
    fn key(&self) -> u64 {
        self.key
    }
}

impl AsRef<[f64]> for Observation {
    fn as_ref(&self) -> &[f64] {
        &self.scaled
    }
}

/// The Python environment as the learner sees it.
struct PythonEnv {
    adapter: Py<PyAny>,
    num_actions: usize,
    widths: Vec<f64>,
    steps: usize,
    /// Exact observations seen so far → their key.
    keys: HashMap<Vec<u64>, u64>,
    step_in_episode: usize,
    seed: u64,
    /// The first failure of any of the run's environments (they share the adapter).
    error: Arc<Mutex<Option<PyErr>>>,
    /// Told of a failure, so that the run starts no further job.
    cancel: Arc<Cancel>,
}

impl PythonEnv {
    /// The observation `obs` after `call`, checked: float64 of the basis's dimension, finite.
    fn observation(&mut self, obs: &Bound<'_, PyAny>, call: &str) -> PyResult<Observation> {
        let array: PyReadonlyArray1<'_, f64> = obs.extract().map_err(|e| {
            PyValueError::new_err(format!("compare: {call} did not return a 1-d float64 observation ({e})"))
        })?;
        let values = array.as_slice()?.to_vec();
        if values.len() != self.widths.len() {
            return Err(PyValueError::new_err(format!(
                "compare: {call} returned an observation of {} values; the basis centres have {}",
                values.len(),
                self.widths.len()
            )));
        }
        if let Some((i, x)) = values.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "compare: {call} returned a non-finite observation: coordinate {i} is {x} (obs = {values:?})"
            )));
        }
        let next = self.keys.len() as u64;
        let key = *self.keys.entry(values.iter().map(|x| x.to_bits()).collect()).or_insert(next);
        Ok(Observation { scaled: values.iter().zip(&self.widths).map(|(x, w)| x / w).collect(), key })
    }

    fn failed(&self) -> bool {
        self.error.lock().unwrap_or_else(PoisonError::into_inner).is_some()
    }

    fn fail(&self, e: PyErr) {
        self.error.lock().unwrap_or_else(PoisonError::into_inner).get_or_insert(e);
        self.cancel.cancel();
    }

    /// The state every call returns once one has failed: terminal, never looked at (the run is
    /// discarded and the kept error raised).
    fn placeholder(&self) -> Observation {
        Observation { scaled: vec![0.0; self.widths.len()], key: u64::MAX }
    }

    fn try_reset(&mut self, seed: u64) -> PyResult<Observation> {
        Python::attach(|py| {
            let obs = self.adapter.bind(py).call_method1("reset", (seed,))?;
            self.observation(&obs, &format!("env.reset(seed={seed})"))
        })
    }

    fn try_step(&mut self, action: usize) -> PyResult<Step<Observation>> {
        Python::attach(|py| {
            let out = self.adapter.bind(py).call_method1("step", (action,))?;
            let (obs, reward, terminated, truncated): (Bound<'_, PyAny>, f64, bool, bool) = out.extract()?;
            self.step_in_episode += 1;
            let call = format!(
                "env.step({action}) at step {} of the episode reset with seed {}",
                self.step_in_episode, self.seed
            );
            let state = self.observation(&obs, &call)?;
            if !reward.is_finite() {
                return Err(PyValueError::new_err(format!("compare: {call} returned a non-finite reward {reward}")));
            }
            if truncated && !terminated && self.step_in_episode < self.steps {
                return Err(PyValueError::new_err(format!(
                    "compare: {call} truncated the episode before steps = {}; give steps <= the environment's time limit",
                    self.steps
                )));
            }
            Ok(Step { state, reward, terminated })
        })
    }
}

impl Environment for PythonEnv {
    type State = Observation;

    fn num_actions(&self) -> usize {
        self.num_actions
    }

    fn reset(&mut self, seed: u64, _observe_rewards: bool) -> Observation {
        self.step_in_episode = 0;
        self.seed = seed;
        if !self.failed() {
            match self.try_reset(seed) {
                Ok(obs) => return obs,
                Err(e) => self.fail(e),
            }
        }
        self.placeholder()
    }

    fn step(&mut self, action: usize) -> Step<Observation> {
        if !self.failed() {
            match self.try_step(action) {
                Ok(step) => return step,
                Err(e) => self.fail(e),
            }
        }
        Step { state: self.placeholder(), reward: 0.0, terminated: true }
    }
}

/// What [`compare`] runs: the loop of docs/method.md §1.7 with a Gaussian basis, from the
/// uniform policy.
pub struct CompareSpec {
    /// |A| of the `Discrete` action space.
    pub num_actions: usize,
    /// The Gaussian centres, one row per centre.
    pub centres: Vec<Vec<f64>>,
    /// σ_d per observation coordinate.
    pub widths: Vec<f64>,
    /// (ε, α, μ) per candidate; α an action index or `None`.
    pub candidates: Vec<(f64, Option<usize>, f64)>,
    /// Strategy labels: `AL`, `k=1`, …, `on-policy`, `random`.
    pub strategies: Vec<String>,
    /// Trials per strategy.
    pub trials: usize,
    /// The master seed of every random stream (docs/choices.md §4 "Determinism").
    pub seed: u64,
    /// L.
    pub iterations: usize,
    /// M.
    pub episodes: usize,
    /// N.
    pub steps: usize,
    /// R_J.
    pub criterion_repeats: usize,
    /// γ.
    pub gamma: f64,
    /// Test episodes (of N steps each) per measurement.
    pub test_episodes: usize,
    /// `candidate` or `cumulative`.
    pub j_mode: String,
}

/// Per strategy, trial and iteration (0..=L): the mean undiscounted return and the mean
/// discounted return of the test episodes, and the chosen candidate (1-based, 0 for none).
pub struct CompareResult {
    /// The strategies' labels, in the order given.
    pub labels: Vec<String>,
    /// `[strategy][trial][iteration]`.
    pub returns: Vec<Vec<Vec<f64>>>,
    /// `[strategy][trial][iteration]`.
    pub discounted: Vec<Vec<Vec<f64>>>,
    /// `[strategy][trial][iteration]`.
    pub chosen: Vec<Vec<Vec<usize>>>,
}

fn invalid(e: impl ToString) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Runs every strategy on every trial through the library's comparison
/// (`activepi::experiments::compare`, the runner of every experiment) on the Python environment
/// `adapter`, on the calling thread (one worker: the environments share the adapter, and Python
/// delivers Ctrl-C to this thread).
pub fn compare(adapter: Py<PyAny>, spec: &CompareSpec) -> PyResult<CompareResult> {
    if spec.widths.is_empty() || spec.widths.iter().any(|w| !(w.is_finite() && *w > 0.0)) {
        return Err(invalid(format!(
            "invalid value for `basis.widths`: {:?} (allowed: finite numbers > 0, one per observation coordinate)",
            spec.widths
        )));
    }
    if let Some((i, c)) = spec.centres.iter().enumerate().find(|(_, c)| c.len() != spec.widths.len()) {
        return Err(invalid(format!(
            "invalid value for `basis.centres`: centre {i} has {} coordinates, the widths {}",
            c.len(),
            spec.widths.len()
        )));
    }
    let scaled: Vec<Vec<f64>> =
        spec.centres.iter().map(|c| c.iter().zip(&spec.widths).map(|(x, w)| x / w).collect()).collect();
    let basis: Arc<dyn Basis<Observation>> =
        Arc::new(GaussianBasis::new(scaled, 1.0, spec.num_actions).map_err(|e| invalid(format!("basis: {e}")))?);
    let strategies: Vec<Strategy> =
        spec.strategies.iter().map(|s| s.parse().map_err(invalid)).collect::<Result<_, _>>()?;
    // Figure 6's learning defaults (the fit, the improvement) with the call's values.
    let defaults = Fig6Config::default();
    let learning = LearningConfig {
        episodes: spec.episodes,
        steps: spec.steps,
        gamma: spec.gamma,
        criterion_repeats: spec.criterion_repeats,
        ..defaults.learning
    };
    let iteration = IterationConfig {
        iterations: spec.iterations,
        j_mode: spec.j_mode.parse().map_err(|e| invalid(format!("j_mode: {e}")))?,
    };
    let candidates: Vec<CandidateSpec> =
        spec.candidates.iter().map(|&(epsilon, alpha, mu)| CandidateSpec { epsilon, alpha, mu }).collect();
    let params = learning.api_params(&iteration, &candidates, defaults.improvement);
    let learner = Learner::new(basis, Policy::Uniform { num_actions: spec.num_actions }, params).map_err(invalid)?;
    let comparison = Comparison {
        strategies: strategies.clone(),
        trials: spec.trials,
        seed: spec.seed,
        test_episodes: spec.test_episodes,
        test_steps: None,
        test_gamma: None,
    };
    let (error, cancel) = (Arc::new(Mutex::new(None)), Arc::new(Cancel::default()));
    let (num_actions, widths, steps) = (spec.num_actions, spec.widths.clone(), spec.steps);
    let (shared, stop) = (Arc::clone(&error), Arc::clone(&cancel));
    let make_env = move || PythonEnv {
        adapter: Python::attach(|py| adapter.clone_ref(py)),
        num_actions,
        widths: widths.clone(),
        steps,
        keys: HashMap::new(),
        step_in_episode: 0,
        seed: 0,
        error: Arc::clone(&shared),
        cancel: Arc::clone(&stop),
    };
    let compared = on_this_thread(|| compare_in(make_env, &learner, &comparison, &*cancel))?;
    // A Python exception inside the environment comes first: the learning core only saw the
    // placeholder it left behind.
    if let Some(e) = error.lock().unwrap_or_else(PoisonError::into_inner).take() {
        return Err(e);
    }
    let compared = compared.map_err(invalid)?;
    let test_episodes = spec.test_episodes as f64;
    Ok(CompareResult {
        labels: strategies.iter().map(Strategy::label).collect(),
        returns: cube(&compared, spec, |r| r.metrics[Metric::Total.column()] / test_episodes),
        discounted: cube(&compared, spec, |r| r.metrics[Metric::Return.column()]),
        chosen: cube(&compared, spec, |r| r.log.chosen.map_or(0, |k| k + 1)),
    })
}

/// `value` of every row, indexed `[strategy][trial][iteration]` in the order the spec gives.
fn cube<T: Copy + Default>(
    compared: &Compared,
    spec: &CompareSpec,
    value: impl Fn(&TrialRow) -> T,
) -> Vec<Vec<Vec<T>>> {
    compared
        .strategies
        .iter()
        .map(|&s| {
            let mut trials = vec![vec![T::default(); spec.iterations + 1]; spec.trials];
            for r in compared.rows.iter().filter(|r| r.strategy == s) {
                trials[r.trial][r.iteration] = value(r);
            }
            trials
        })
        .collect()
}

thread_local! {
    /// A one-worker rayon pool whose worker is this thread (rayon registers a thread in one pool
    /// for good, so each thread builds its pool once).
    static POOL: Result<rayon::ThreadPool, String> = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .use_current_thread()
        .build()
        .map_err(|e| format!("cannot start the run's worker: {e}"));
}

/// Runs `job` on this thread's one-worker pool, so that the library's parallel runner calls
/// Python only from this thread.
fn on_this_thread<T: Send>(job: impl FnOnce() -> T + Send) -> PyResult<T> {
    POOL.with(|pool| pool.as_ref().map(|pool| pool.install(job)).map_err(invalid))
}
