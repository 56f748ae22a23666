//! A Gymnasium environment written in Python as the learning core's [`Environment`]
//! (docs/python.md §7.5). The Python side hands over an adapter with `reset(seed) -> obs` and
//! `step(action) -> (obs, reward, terminated, truncated)`, obs a list of floats. The trait's methods
//! cannot fail, so the first Python exception or bad value is kept and tells the run's
//! [`Cancel`] to start no further job; every later call returns a terminal placeholder without
//! calling Python, and the caller raises the kept error once the comparison returns: no number
//! computed after it is reported.

use std::sync::{Arc, Mutex, PoisonError};

use activepi::experiments::compare::TaskComparison;
use activepi::learning::environment::{Environment, Step};
use activepi::learning::observation::{Observation, ObservationError, Observations};
use activepi::report::progress::Cancel;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// The first failure of any of a run's environments (they share the adapter).
pub type Failure = Arc<Mutex<Option<PyErr>>>;

/// The Python environment as the learner sees it.
pub struct PythonEnv {
    adapter: Py<PyAny>,
    num_actions: usize,
    steps: usize,
    observations: Observations,
    step_in_episode: usize,
    seed: u64,
    failure: Failure,
    cancel: Arc<Cancel>,
}

impl PythonEnv {
    /// An environment of `spec`'s actions, episode length and observations on the adapter that
    /// `make_adapter()` returns (a new Python environment for each, so that parallel trials never
    /// share one). An exception of `make_adapter` is kept as the run's failure.
    pub fn new(make_adapter: &Py<PyAny>, spec: &TaskComparison, failure: Failure, cancel: Arc<Cancel>) -> Self {
        let (adapter, failed) = Python::attach(|py| match make_adapter.call0(py) {
            Ok(adapter) => (adapter, None),
            Err(e) => (py.None(), Some(e)),
        });
        let (num_actions, steps, observations) = (spec.num_actions, spec.steps, spec.observations());
        let env = Self { adapter, num_actions, steps, observations, step_in_episode: 0, seed: 0, failure, cancel };
        if let Some(e) = failed {
            env.fail(e);
        }
        env
    }

    /// True once any environment of the run failed or the run was cancelled (Ctrl-C): no Python
    /// code is called after that.
    fn failed(&self) -> bool {
        self.cancel.cancelled() || self.failure.lock().unwrap_or_else(PoisonError::into_inner).is_some()
    }

    fn fail(&self, e: PyErr) {
        self.failure.lock().unwrap_or_else(PoisonError::into_inner).get_or_insert(e);
        self.cancel.cancel();
    }

    fn try_reset(&mut self, seed: u64) -> PyResult<Observation> {
        let call = format!("env.reset(seed={seed})");
        let values: Vec<f64> = Python::attach(|py| self.adapter.bind(py).call_method1("reset", (seed,))?.extract())?;
        self.observations.observe(&values).map_err(|e| refused(&call, e))
    }

    fn try_step(&mut self, action: usize) -> PyResult<Step<Observation>> {
        self.step_in_episode += 1;
        let call =
            format!("env.step({action}) at step {} of the episode reset with seed {}", self.step_in_episode, self.seed);
        let (values, reward, terminated, truncated): (Vec<f64>, f64, bool, bool) =
            Python::attach(|py| self.adapter.bind(py).call_method1("step", (action,))?.extract())?;
        let at = (self.step_in_episode, self.steps);
        self.observations.step(&values, reward, (terminated, truncated), at).map_err(|e| refused(&call, e))
    }
}

fn refused(call: &str, e: ObservationError) -> PyErr {
    PyValueError::new_err(format!("compare: {call} {e}"))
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
        self.observations.placeholder()
    }

    fn step(&mut self, action: usize) -> Step<Observation> {
        if !self.failed() {
            match self.try_step(action) {
                Ok(step) => return step,
                Err(e) => self.fail(e),
            }
        }
        Step { state: self.observations.placeholder(), reward: 0.0, terminated: true }
    }
}
