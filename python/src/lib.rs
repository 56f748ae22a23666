//! `activepi._activepi`, the extension module under the Python package `activepi`
//! (docs/python.md): the batting robot and the chain walk one step at a time, the paper's
//! experiments through the library's registry, and active policy iteration on a Python
//! environment (`env.rs` adapts it). This crate only converts between Python and Rust: every
//! check, loop and statistic is the library's. Library errors are raised as `ValueError` with the
//! library's message; a panic of the library never crosses into Python: [`guarded`] raises it as
//! `RuntimeError` (docs/python.md §7.1). The experiments run on a thread of their own while the
//! caller watches for Ctrl-C ([`interruptible`], docs/python.md §7.4).

mod env;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use activepi::environments::batting::{time_episodes, Stepwise, EPISODE_STEPS};
use activepi::environments::chain_walk::{ChainModel, ChainWalk, NUM_STATES};
use activepi::environments::inverted_pendulum::{InvertedPendulum, FORCES};
use activepi::experiments::batting::presets::Preset;
use activepi::experiments::compare::{
    compare_in, Actor, BasisSpec, Bounds, Comparison, LearnedPolicy, TaskComparison, DISCOUNTED, UNDISCOUNTED,
};
use activepi::experiments::config::layers::Layers;
use activepi::experiments::config::learning::IterationConfig;
use activepi::experiments::results::summary::InMemory;
use activepi::experiments::runs::pool::{self, Background};
use activepi::experiments::runs::store::NoStore;
use activepi::experiments::standard::registry;
use activepi::learning::environment::Environment;
use activepi::learning::evaluation::FitParams;
use activepi::learning::policy::{task_candidates, CandidateSpec};
use activepi::physics::scene_config::SceneConfig;
use activepi::report::columns::Values;
use activepi::report::progress::{Cancel, Observer, Progress};
use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

fn value_error(message: impl ToString) -> PyErr {
    PyValueError::new_err(message.to_string())
}

/// The `RuntimeError` a panic of the library becomes: `what` failed, with the panic's message.
fn panic_error(what: &str, message: String) -> PyErr {
    PyRuntimeError::new_err(format!("{what}: internal error of the activepi library: {message}"))
}

/// `call`, with a panic inside it raised as `RuntimeError` naming `what` instead of pyo3's
/// `PanicException` (a `BaseException`, which `except Exception` does not catch).
fn guarded<T>(what: &str, call: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(call))
        .unwrap_or_else(|payload| Err(panic_error(what, pool::panic_message(&*payload))))
}

/// How often a running experiment looks for Ctrl-C.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Runs `job` on a thread of its own and waits for it with the GIL released, checking for
/// signals every [`SIGNAL_POLL`]. On Ctrl-C (or any signal handler that raises) its exception is
/// raised at once and `cancel` tells the run to start no further job; the run's thread then ends
/// in the background after the jobs it is running, and its result is dropped. `what` names the
/// call in the message of a panic.
fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    what: &str,
    cancel: Arc<Cancel>,
    job: impl FnOnce() -> Result<T, String> + Send + 'static,
) -> PyResult<T> {
    let caller = std::thread::current();
    let run = Background::spawn(&format!("activepi {what}"), move || caller.unpark(), job)
        .map_err(|e| PyRuntimeError::new_err(format!("{what}: {e}")))?;
    while !run.is_finished() {
        py.detach(|| std::thread::park_timeout(SIGNAL_POLL));
        if let Err(e) = py.check_signals() {
            cancel.cancel();
            return Err(e);
        }
    }
    run.join()
        .map_err(|e| match e {
            pool::PoolError::Panicked { message, .. } => panic_error(what, message),
            other => PyRuntimeError::new_err(format!("{what}: {other}")),
        })?
        .map_err(value_error)
}

fn locked<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

type Picture = ([[f64; 2]; 4], [f64; 2], [f64; 4], [f64; 5]);

/// The batting robot, one decision step at a time (docs/batting-scene.md §3); `Batting-v0` in
/// `activepi/envs.py` wraps it.
#[pyclass(module = "activepi._activepi")]
struct BattingCore {
    episode: Mutex<Stepwise>,
}

#[pymethods]
impl BattingCore {
    /// `scene`: (key, value text) pairs in the CLI's dotted form; `zero_noise`: δ = 0.
    #[new]
    fn new(scene: Vec<(String, String)>, zero_noise: bool) -> PyResult<Self> {
        guarded("BattingEnv()", || {
            let config = SceneConfig::with_given(&scene).map_err(value_error)?;
            Ok(Self { episode: Mutex::new(Stepwise::new(config, zero_noise).map_err(value_error)?) })
        })
    }

    /// Starts an episode on the episode stream of `seed`; returns the state.
    fn reset<'py>(&self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guarded("BattingEnv.reset", || Ok(PyArray1::from_slice(py, &locked(&self.episode).reset(seed))))
    }

    /// One decision step (0 = a1, 1 = a2); returns the next state.
    fn step<'py>(&self, py: Python<'py>, action: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guarded("BattingEnv.step", || {
            Ok(PyArray1::from_slice(py, &locked(&self.episode).step(action).map_err(value_error)?))
        })
    }

    /// The 0-based decision step of the first hit so far, or None.
    fn hit_step(&self) -> PyResult<Option<usize>> {
        guarded("BattingEnv info[\"hit_step\"]", || Ok(locked(&self.episode).hit_step()))
    }

    /// Simulates the flight and returns (hit step, carry), or None without a hit.
    fn finish(&self) -> PyResult<Option<(usize, f64)>> {
        guarded("BattingEnv.step", || Ok(locked(&self.episode).finish()))
    }

    /// The current pose seen from above: (arm (4 × 2), link radii, ball (x, y, z, r), pin (x, y,
    /// z, width, depth)); None before the first reset.
    fn picture(&self) -> PyResult<Option<Picture>> {
        guarded("BattingEnv.render", || {
            Ok(locked(&self.episode).picture().map(|p| (p.arm, p.link_radii, p.ball, p.pin)))
        })
    }
}

/// The chain walk, one step at a time (docs/chain-walk.md §2); `ChainWalk-v0` wraps it.
#[pyclass(module = "activepi._activepi")]
struct ChainCore {
    walk: Mutex<ChainWalk>,
}

#[pymethods]
impl ChainCore {
    #[new]
    fn new(success: f64, failed_move: &str) -> PyResult<Self> {
        let model = ChainModel::checked(success, failed_move).map_err(value_error)?;
        Ok(Self { walk: Mutex::new(ChainWalk::new(Arc::new(model))) })
    }

    /// Starts an episode on the episode stream of `seed`; returns the 0-based state.
    fn reset(&self, seed: u64) -> PyResult<usize> {
        guarded("ChainWalkEnv.reset", || Ok(locked(&self.walk).reset(seed, true).0))
    }

    /// One step (0 = L, 1 = R): (next state, reward).
    fn step(&self, action: usize) -> PyResult<(usize, f64)> {
        guarded("ChainWalkEnv.step", || {
            let step = locked(&self.walk).checked_step(action).map_err(value_error)?;
            Ok((step.state.0, step.reward))
        })
    }
}

/// Lagoudakis & Parr's inverted pendulum, one step at a time (docs/pendulum.md §2);
/// `InvertedPendulum-v0` wraps it.
#[pyclass(module = "activepi._activepi")]
struct PendulumCore {
    env: Mutex<InvertedPendulum>,
}

#[pymethods]
impl PendulumCore {
    #[new]
    fn new() -> Self {
        Self { env: Mutex::new(InvertedPendulum::default()) }
    }

    /// Starts an episode on the episode stream of `seed`; returns (θ, θ̇).
    fn reset(&self, seed: u64) -> PyResult<(f64, f64)> {
        guarded("InvertedPendulumEnv.reset", || {
            let s = locked(&self.env).reset(seed, true);
            Ok((s.0[0], s.0[1]))
        })
    }

    /// One step (0: −50 N, 1: 0 N, 2: +50 N): (θ, θ̇, reward, fallen).
    fn step(&self, action: usize) -> PyResult<(f64, f64, f64, bool)> {
        guarded("InvertedPendulumEnv.step", || {
            if action >= FORCES.len() {
                return Err(value_error(format!("invalid action {action} (allowed: 0, 1 or 2)")));
            }
            let step = locked(&self.env).step(action);
            Ok((step.state.0[0], step.state.0[1], step.reward, step.terminated))
        })
    }
}

/// A run as Python gets it: the CSV files (name, text), their tables (name, columns), the
/// resolved `config.toml` and the summary JSON.
type Files<'py> = (Vec<(String, String)>, Vec<(String, Vec<Column<'py>>)>, String, String);

/// A table's column: its name and its cells as a numpy array (int64; float64 for numbers and for
/// counts that may be missing, a missing cell NaN) or, for labels, a list of str ("" if missing).
type Column<'py> = (String, Bound<'py, PyAny>);

fn files<'py>(py: Python<'py>, run: InMemory) -> PyResult<Files<'py>> {
    let column = |c: &activepi::report::columns::Column| -> PyResult<Column<'py>> {
        let cells = match (&c.values, c.values.numbers()) {
            (Values::Int(v), _) => PyArray1::from_slice(py, v).into_any(),
            (Values::Text(v), _) => PyList::new(py, v.iter().map(|s| s.as_deref().unwrap_or("")))?.into_any(),
            (_, numbers) => PyArray1::from_vec(py, numbers.unwrap_or_default()).into_any(),
        };
        Ok((c.name.clone(), cells))
    };
    let out = &run.output;
    let tables = out
        .tables()
        .iter()
        .map(|(file, t)| Ok((file.name().to_string(), t.columns().iter().map(column).collect::<PyResult<_>>()?)))
        .collect::<PyResult<_>>()?;
    Ok((out.csv_texts(), tables, run.config_toml, out.summary.json().to_string()))
}

/// A registered experiment (`batting-fig6`, `chain-fig4`, `chain-fig23`, ...) run in memory as
/// `activepi` runs it: its base (the defaults, or `preset`), then the `config` file's text, then
/// top-level keys (a JSON object), then `sets` (dotted KEY, value text). Ctrl-C interrupts it.
#[pyfunction]
#[pyo3(signature = (experiment, preset, config, keys_json, sets, threads))]
fn run<'py>(
    py: Python<'py>,
    experiment: String,
    preset: Option<String>,
    config: Option<String>,
    keys_json: String,
    sets: Vec<(String, String)>,
    threads: Option<usize>,
) -> PyResult<Files<'py>> {
    let cancel = Arc::new(Cancel::default());
    let stop = Arc::clone(&cancel);
    let run = interruptible(py, &experiment.clone(), cancel, move || {
        let keys: toml::Table = serde_json::from_str(&keys_json).map_err(|e| format!("config keys: {e}"))?;
        let layers = Layers { file: config.as_deref(), keys, sets: &sets };
        let registry = registry();
        let entry = registry.named(&experiment).map_err(|e| e.to_string())?;
        let run = pool::in_pool(threads, || {
            entry.run_layered(preset.as_deref(), &layers, &NoStore, &|_, _| {
                Progress::hidden().with_cancel(Arc::clone(&stop))
            })
        });
        run.map_err(|e| e.to_string())?.map_err(|e| e.to_string())
    })?;
    files(py, run)
}

/// The run written to the directories `dirs` (one whole run, or all shards of one) by `activepi`
/// or `run`, rebuilt from its rows through the registry, as `run` returns it.
#[pyfunction]
#[pyo3(signature = (dirs, threads))]
fn load<'py>(py: Python<'py>, dirs: Vec<PathBuf>, threads: Option<usize>) -> PyResult<Files<'py>> {
    let run = interruptible(py, "load", Arc::new(Cancel::default()), move || {
        let run = pool::in_pool(threads, || registry().load(&dirs));
        run.map_err(|e| e.to_string())?.map_err(|e| e.to_string())
    })?;
    files(py, run)
}

/// What `compare.py` hands over, as a dict: the fields of [`TaskComparison`] in Python's types.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct Spec {
    num_actions: usize,
    dim: usize,
    /// `None`: the Gaussian basis of `centres` and `widths`; otherwise the JSON of a
    /// `FeatureKind` (`{"kind": "fourier", "order": 3}`).
    features: Option<String>,
    centres: Vec<Vec<f64>>,
    widths: Vec<f64>,
    /// A task basis's given bounds (low, high); `None`: sampled.
    bounds: Option<(Vec<f64>, Vec<f64>)>,
    sample_episodes: usize,
    quantile: f64,
    candidates: Vec<(f64, Option<usize>, f64)>,
    strategies: Vec<String>,
    trials: usize,
    seed: u64,
    iterations: usize,
    episodes: usize,
    steps: usize,
    criterion_repeats: usize,
    gamma: f64,
    ridge: f64,
    cutoff: f64,
    nu: String,
    estimator: String,
    weights: String,
    test_episodes: usize,
    test_steps: Option<usize>,
    test_gamma: Option<f64>,
    test_policy: String,
    held_out_episodes: usize,
    j_mode: String,
    j_form: String,
}

impl Spec {
    fn comparison(self) -> PyResult<TaskComparison> {
        let strategies =
            self.strategies.iter().map(|s| s.parse()).collect::<Result<Vec<_>, _>>().map_err(value_error)?;
        let basis = match self.features {
            None => BasisSpec::Gaussian { centres: self.centres, widths: self.widths },
            Some(json) => BasisSpec::Task {
                kind: serde_json::from_str(&json)
                    .map_err(|e| value_error(format!("invalid value for `basis`: {json} ({e})")))?,
                bounds: match self.bounds {
                    Some((lo, hi)) => Bounds::Given { lo, hi },
                    None => Bounds::Sampled { episodes: self.sample_episodes, quantile: self.quantile },
                },
            },
        };
        Ok(TaskComparison {
            num_actions: self.num_actions,
            dim: self.dim,
            basis,
            candidates: self.candidates.into_iter().map(CandidateSpec::from).collect(),
            iteration: IterationConfig {
                iterations: self.iterations,
                j_mode: self.j_mode.parse().map_err(value_error)?,
            },
            j_form: self.j_form.parse().map_err(value_error)?,
            episodes: self.episodes,
            steps: self.steps,
            criterion_repeats: self.criterion_repeats,
            fit: FitParams {
                gamma: self.gamma,
                ridge: self.ridge,
                cutoff: self.cutoff,
                nu: self.nu.parse().map_err(value_error)?,
                estimator: self.estimator.parse().map_err(value_error)?,
                weights: self.weights.parse().map_err(value_error)?,
            },
            comparison: Comparison {
                strategies,
                trials: self.trials,
                seed: self.seed,
                test_episodes: self.test_episodes,
                test_steps: self.test_steps,
                test_gamma: self.test_gamma,
                test_policy: self.test_policy.parse().map_err(value_error)?,
                held_out_episodes: self.held_out_episodes,
            },
        })
    }
}

/// The progress of a comparison told to a Python callable `(done, total)`, from whichever thread
/// finished the job; an exception of the callable is kept as the run's failure and stops it.
struct Callback {
    call: Py<PyAny>,
    failure: env::Failure,
    cancel: Arc<Cancel>,
}

impl Observer for Callback {
    fn advanced(&self, done: u64, total: u64) {
        if self.cancel.cancelled() {
            return;
        }
        if let Err(e) = Python::attach(|py| self.call.call1(py, (done, total)).map(drop)) {
            locked(&self.failure).get_or_insert(e);
            self.cancel.cancel();
        }
    }
}

/// Active policy iteration on Python environments (docs/python.md §7.5): `make_adapter()` gives
/// one adapter per environment the run needs. With `threads` = 1 every trial runs on the calling
/// thread; with more, on a pool of worker threads that take the GIL only to call the environments
/// (the fits run without it). `progress(done, total)` is called once per finished job. Returns a
/// dict of numpy arrays: `returns`, `discounted`, `chosen`, `ess`, `reward_samples` and
/// `transitions` indexed [strategy, trial, iteration], and the mean and standard error of
/// `returns` indexed [strategy, iteration].
#[pyfunction]
#[pyo3(signature = (make_adapter, spec, threads, progress))]
fn compare<'py>(
    py: Python<'py>,
    make_adapter: Py<PyAny>,
    spec: Spec,
    threads: usize,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = spec.comparison()?;
    pool::check_threads(threads).map_err(value_error)?;
    let failure = env::Failure::default();
    let cancel = Arc::new(Cancel::default());
    let (shared, stop, of) = (Arc::clone(&failure), Arc::clone(&cancel), spec.clone());
    let make_env = move || env::PythonEnv::new(&make_adapter, &of, Arc::clone(&shared), Arc::clone(&stop));
    let learner = guarded("compare", || Ok(spec.learner(&mut make_env())))?;
    if let Some(e) = locked(&failure).take() {
        return Err(e);
    }
    let (learner, learned) = learner.map_err(value_error)?;
    let jobs = (spec.comparison.trials * spec.comparison.strategies.len()) as u64;
    let progress = match progress {
        Some(call) => {
            Progress::new(jobs, Box::new(Callback { call, failure: Arc::clone(&failure), cancel: Arc::clone(&cancel) }))
        }
        None => Progress::hidden(),
    }
    .with_cancel(Arc::clone(&cancel));
    let compared = if threads == 1 {
        guarded("compare", || {
            pool::on_this_thread(|| compare_in(make_env, &learner, &spec.comparison, &NoStore, &progress))
                .map_err(value_error)
        })?
    } else {
        let comparison = spec.comparison.clone();
        interruptible(py, "compare", Arc::clone(&cancel), move || {
            pool::in_pool(Some(threads), || compare_in(make_env, &learner, &comparison, &NoStore, &progress))
                .map_err(|e| e.to_string())
        })?
    };
    // A Python exception inside the environment comes first: the learning core only saw the
    // placeholder it left behind.
    if let Some(e) = locked(&failure).take() {
        return Err(e);
    }
    let compared = compared.map_err(value_error)?;
    let stats = compared.stats_table(UNDISCOUNTED).map_err(value_error)?;
    let table = |f: fn(&activepi::report::stats::Stats) -> f64| {
        PyArray2::from_vec2(py, &stats.iter().map(|row| row.iter().map(f).collect()).collect::<Vec<Vec<f64>>>())
    };
    let d = PyDict::new(py);
    d.set_item("strategies", compared.strategies.iter().map(|s| s.label()).collect::<Vec<_>>())?;
    d.set_item("returns", PyArray3::from_vec3(py, &compared.metric_cube(UNDISCOUNTED))?)?;
    d.set_item("discounted", PyArray3::from_vec3(py, &compared.metric_cube(DISCOUNTED))?)?;
    d.set_item("chosen", PyArray3::from_vec3(py, &compared.chosen_cube())?)?;
    let best: Vec<Vec<(usize, f64)>> = compared.strategies.iter().map(|&s| compared.best(s, UNDISCOUNTED)).collect();
    d.set_item("best_iteration", best.iter().map(|b| b.iter().map(|p| p.0).collect()).collect::<Vec<Vec<usize>>>())?;
    d.set_item("best_return", best.iter().map(|b| b.iter().map(|p| p.1).collect()).collect::<Vec<Vec<f64>>>())?;
    d.set_item("basis", serde_json::to_string(&learned).map_err(value_error)?)?;
    d.set_item("theta", compared.cube(|r| r.theta.as_deref().map(<[f64]>::to_vec)))?;
    d.set_item("ess", PyArray3::from_vec3(py, &compared.cube(|r| r.log.ess.unwrap_or(f64::NAN)))?)?;
    d.set_item("reward_samples", PyArray3::from_vec3(py, &compared.cube(|r| r.log.reward_samples))?)?;
    d.set_item("transitions", PyArray3::from_vec3(py, &compared.cube(|r| r.log.transitions))?)?;
    d.set_item("mean", table(|s| s.mean)?)?;
    d.set_item("se", table(|s| s.se)?)?;
    Ok(d)
}

/// The benchmark's Rust loop: wall seconds of the episodes `actions` (episode e seeded e) on the
/// canonical scene, with the environment's fast paths or (`full_simulation`) without them.
#[pyfunction]
fn rust_loop(py: Python<'_>, actions: Vec<Vec<usize>>, full_simulation: bool) -> PyResult<f64> {
    guarded("rust_loop", || {
        py.detach(|| time_episodes(&actions, full_simulation)).map(|t| t.as_secs_f64()).map_err(value_error)
    })
}

/// Every scene key of `activepi batting simulate --set list`.
/// A greedy policy a comparison learned (`LearnedPolicy` in the library), built from its JSON.
#[pyclass(module = "activepi._activepi", frozen)]
struct Policy(Actor);

#[pymethods]
impl Policy {
    #[new]
    fn new(json: &str) -> PyResult<Self> {
        let policy: LearnedPolicy =
            serde_json::from_str(json).map_err(|e| value_error(format!("invalid value for `policy`: {e}")))?;
        Ok(Policy(policy.actor().map_err(value_error)?))
    }

    /// Q̂(obs, a) for every action.
    fn q(&self, obs: Vec<f64>) -> PyResult<Vec<f64>> {
        self.0.q_values(&obs).map_err(value_error)
    }

    /// The greedy action.
    fn act(&self, obs: Vec<f64>) -> PyResult<usize> {
        self.0.act(&obs).map_err(value_error)
    }

    /// The policy as JSON (its basis with resolved bounds, and θ̂).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(self.0.policy()).map_err(value_error)
    }
}

/// The default candidates (ε, α, μ) of a task with `num_actions` actions (docs/bases.md §3).
#[pyfunction]
#[pyo3(name = "task_candidates")]
fn default_candidates(num_actions: usize) -> Vec<(f64, Option<usize>, f64)> {
    task_candidates(num_actions).into_iter().map(|c| (c.epsilon, c.alpha, c.mu)).collect()
}

#[pyfunction]
fn scene_keys() -> Vec<String> {
    SceneConfig::keys()
}

/// The built-in Figure 6 configurations: (name, description).
#[pyfunction]
fn presets() -> Vec<(String, String)> {
    Preset::ALL.iter().map(|p| (p.name().to_string(), p.about().to_string())).collect()
}

#[pymodule]
fn _activepi(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<BattingCore>()?;
    m.add_class::<ChainCore>()?;
    m.add_class::<PendulumCore>()?;
    m.add_class::<Policy>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(scene_keys, m)?)?;
    m.add_function(wrap_pyfunction!(rust_loop, m)?)?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(default_candidates, m)?)?;
    m.add("BATTING_STEPS", EPISODE_STEPS)?;
    m.add("CHAIN_STATES", NUM_STATES)?;
    Ok(())
}
