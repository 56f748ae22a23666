//! `activepi._activepi`, the extension module under the Python package `activepi`
//! (docs/python.md): the batting robot and the chain walk one step at a time, the paper's
//! experiments, and active policy iteration on a Python environment. This file converts between
//! Python and Rust; `library.rs` and `learner.rs` hold every call into the activepi library.
//! Library errors are raised as `ValueError` with the library's message; a panic of the library
//! never crosses into Python: [`guarded`] raises it as `RuntimeError` (docs/python.md §7.1). The
//! experiments run on a thread of their own while the caller watches for Ctrl-C
//! ([`interruptible`], docs/python.md §7.4).

mod learner;
mod library;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use numpy::{PyArray1, PyArray3};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn value_error(message: String) -> PyErr {
    PyValueError::new_err(message)
}

/// The `RuntimeError` a panic of the library becomes: `what` failed, with the panic's message.
fn panic_error(what: &str, payload: Box<dyn std::any::Any + Send>) -> PyErr {
    PyRuntimeError::new_err(format!(
        "{what}: internal error of the activepi library: {}",
        library::panic_message(&*payload)
    ))
}

/// `call`, with a panic inside it raised as `RuntimeError` naming `what` instead of pyo3's
/// `PanicException` (a `BaseException`, which `except Exception` does not catch).
fn guarded<T>(what: &str, call: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(call)).unwrap_or_else(|payload| Err(panic_error(what, payload)))
}

/// How often a running experiment looks for Ctrl-C.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Runs `job` on a thread of its own and waits for it with the GIL released, checking for
/// signals every [`SIGNAL_POLL`]. On Ctrl-C (or any signal handler that raises) its exception is
/// raised at once and `cancel`, when given, tells the run to start no further job; the run's
/// thread then ends in the background after the jobs it is running, and its result is dropped.
/// `what` names the call in the message of a panic.
fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    what: &str,
    cancel: Option<Arc<library::Cancel>>,
    job: impl FnOnce() -> Result<T, String> + Send + 'static,
) -> PyResult<T> {
    let caller = std::thread::current();
    let run = std::thread::Builder::new()
        .name(format!("activepi {what}"))
        .spawn(move || {
            let result = catch_unwind(AssertUnwindSafe(job));
            caller.unpark();
            result
        })
        .map_err(|e| PyRuntimeError::new_err(format!("{what}: cannot start the run's thread: {e}")))?;
    while !run.is_finished() {
        py.detach(|| std::thread::park_timeout(SIGNAL_POLL));
        if let Err(e) = py.check_signals() {
            if let Some(cancel) = cancel {
                cancel.cancel();
            }
            return Err(e);
        }
    }
    match run.join() {
        Ok(Ok(result)) => result.map_err(value_error),
        Ok(Err(payload)) | Err(payload) => Err(panic_error(what, payload)),
    }
}

fn locked<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The batting robot, one decision step at a time (docs/batting-scene.md §3); `Batting-v0` in
/// `activepi/envs.py` wraps it.
#[pyclass(module = "activepi._activepi")]
struct BattingCore {
    episode: Mutex<library::BattingEpisode>,
}

#[pymethods]
impl BattingCore {
    /// `scene`: (key, value text) pairs in the CLI's dotted form; `zero_noise`: δ = 0.
    #[new]
    fn new(scene: Vec<(String, String)>, zero_noise: bool) -> PyResult<Self> {
        guarded("BattingEnv()", || {
            let config = library::scene_config(&scene).map_err(value_error)?;
            let episode = library::BattingEpisode::new(config, zero_noise).map_err(value_error)?;
            Ok(Self { episode: Mutex::new(episode) })
        })
    }

    /// Starts an episode on the episode stream of `seed`; returns the state.
    fn reset<'py>(&self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guarded("BattingEnv.reset", || Ok(PyArray1::from_slice(py, &locked(&self.episode).reset(seed))))
    }

    /// One decision step (0 = a1, 1 = a2); returns the next state.
    fn step<'py>(&self, py: Python<'py>, action: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if action > 1 {
            return Err(value_error(format!("invalid action {action} (allowed: 0 = a1 or 1 = a2)")));
        }
        guarded("BattingEnv.step", || {
            let state = locked(&self.episode).step(action).map_err(PyValueError::new_err)?;
            Ok(PyArray1::from_slice(py, &state))
        })
    }

    /// The 0-based decision step of the first hit so far, or None.
    fn hit_step(&self) -> PyResult<Option<usize>> {
        guarded("BattingEnv.step", || Ok(locked(&self.episode).hit_step()))
    }

    /// Simulates the flight and returns (hit step, carry), or None without a hit.
    fn finish(&self) -> PyResult<Option<(usize, f64)>> {
        guarded("BattingEnv.step", || Ok(locked(&self.episode).finish()))
    }

    /// The current pose seen from above: arm (4 × 2), link radii, ball (x, y, z, r), pin
    /// (x, y, z, width, depth); None before the first reset.
    fn picture<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(p) = guarded("BattingEnv.render", || Ok(locked(&self.episode).picture()))? else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item("arm", p.arm.to_vec())?;
        d.set_item("link_radii", p.link_radii.to_vec())?;
        d.set_item("ball", p.ball.to_vec())?;
        d.set_item("pin", p.pin.to_vec())?;
        Ok(Some(d))
    }
}

/// The chain walk, one step at a time (docs/chain-walk.md §2); `ChainWalk-v0` wraps it.
#[pyclass(module = "activepi._activepi")]
struct ChainCore {
    episode: Mutex<library::ChainEpisode>,
}

#[pymethods]
impl ChainCore {
    #[new]
    fn new(success: f64, failed_move: &str) -> PyResult<Self> {
        guarded("ChainWalkEnv()", || {
            Ok(Self { episode: Mutex::new(library::ChainEpisode::new(success, failed_move).map_err(value_error)?) })
        })
    }

    /// Starts an episode on the episode stream of `seed`; returns the 0-based state.
    fn reset(&self, seed: u64) -> PyResult<usize> {
        guarded("ChainWalkEnv.reset", || Ok(locked(&self.episode).reset(seed)))
    }

    /// One step (0 = L, 1 = R): (next state, reward).
    fn step(&self, action: usize) -> PyResult<(usize, f64)> {
        if action > 1 {
            return Err(value_error(format!("invalid action {action} (allowed: 0 = L or 1 = R)")));
        }
        guarded("ChainWalkEnv.step", || Ok(locked(&self.episode).step(action)))
    }
}

type Files = (Vec<(String, String)>, String, String);

fn files(run: library::RunFiles) -> Files {
    let files = run.files.into_iter().map(|(n, b)| (n, String::from_utf8_lossy(&b).into_owned())).collect();
    (files, run.config_toml, run.summary_json)
}

/// Figure 6: (files, config.toml, summary JSON) of `activepi batting fig6`; Ctrl-C interrupts it.
#[pyfunction]
#[pyo3(signature = (preset, config, keys_json, sets, threads))]
fn fig6(
    py: Python<'_>,
    preset: Option<String>,
    config: Option<String>,
    keys_json: String,
    sets: Vec<(String, String)>,
    threads: Option<usize>,
) -> PyResult<Files> {
    let cancel = Arc::new(library::Cancel::default());
    let run = Arc::clone(&cancel);
    interruptible(py, "fig6", Some(cancel), move || {
        library::fig6(preset.as_deref(), config.as_deref(), &keys_json, &sets, threads, &run)
    })
    .map(files)
}

/// Figure 4: (files, config.toml, summary JSON) of `activepi chain fig4`; Ctrl-C interrupts it.
#[pyfunction]
fn fig4(py: Python<'_>, config: Option<String>, keys_json: String, threads: Option<usize>) -> PyResult<Files> {
    let cancel = Arc::new(library::Cancel::default());
    let run = Arc::clone(&cancel);
    interruptible(py, "fig4", Some(cancel), move || library::fig4(config.as_deref(), &keys_json, threads, &run))
        .map(files)
}

/// Figures 2 and 3: (files, config.toml, summary JSON) of `activepi chain fig23`; Ctrl-C
/// interrupts the call (the run itself has no job store to stop it: it ends in the background).
#[pyfunction]
fn fig23(py: Python<'_>, config: Option<String>, keys_json: String, threads: Option<usize>) -> PyResult<Files> {
    interruptible(py, "fig23", None, move || library::fig23(config.as_deref(), &keys_json, threads)).map(files)
}

/// Active policy iteration on a Python environment adapter (docs/python.md §7.5); returns a dict of
/// numpy arrays indexed [strategy, trial, iteration].
#[pyfunction]
#[pyo3(signature = (adapter, *, num_actions, centres, widths, candidates, strategies, trials, seed, iterations, episodes, steps, criterion_repeats, gamma, test_episodes, j_mode))]
#[allow(clippy::too_many_arguments)]
fn compare<'py>(
    py: Python<'py>,
    adapter: Py<PyAny>,
    num_actions: usize,
    centres: Vec<Vec<f64>>,
    widths: Vec<f64>,
    candidates: Vec<(f64, Option<usize>, f64)>,
    strategies: Vec<String>,
    trials: usize,
    seed: u64,
    iterations: usize,
    episodes: usize,
    steps: usize,
    criterion_repeats: usize,
    gamma: f64,
    test_episodes: usize,
    j_mode: String,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = learner::CompareSpec {
        num_actions,
        centres,
        widths,
        candidates,
        strategies,
        trials,
        seed,
        iterations,
        episodes,
        steps,
        criterion_repeats,
        gamma,
        test_episodes,
        j_mode,
    };
    let result = guarded("compare", || learner::compare(adapter, &spec))?;
    let cube = |v: Vec<Vec<Vec<f64>>>| PyArray3::from_vec3(py, &v);
    let d = PyDict::new(py);
    d.set_item("strategies", result.labels)?;
    d.set_item("returns", cube(result.returns)?)?;
    d.set_item("discounted", cube(result.discounted)?)?;
    d.set_item("chosen", PyArray3::from_vec3(py, &result.chosen)?)?;
    Ok(d)
}

/// The benchmark's Rust loop: wall seconds of the episodes `actions` (episode e seeded e) on the
/// canonical scene, with the environment's fast paths or (`full_simulation`) without them.
#[pyfunction]
fn rust_loop(py: Python<'_>, actions: Vec<Vec<usize>>, full_simulation: bool) -> PyResult<f64> {
    if let Some(a) = actions.iter().flatten().find(|&&a| a > 1) {
        return Err(value_error(format!("invalid action {a} (allowed: 0 = a1 or 1 = a2)")));
    }
    guarded("rust_loop", || {
        py.detach(|| library::rust_loop(&actions, full_simulation)).map(|t| t.as_secs_f64()).map_err(value_error)
    })
}

/// Every scene key of `activepi batting simulate --set list`.
#[pyfunction]
fn scene_keys() -> Vec<String> {
    library::scene_keys()
}

/// The built-in Figure 6 configurations: (name, description).
#[pyfunction]
fn presets() -> Vec<(String, String)> {
    library::presets()
}

#[pymodule]
fn _activepi(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<BattingCore>()?;
    m.add_class::<ChainCore>()?;
    m.add_function(wrap_pyfunction!(fig6, m)?)?;
    m.add_function(wrap_pyfunction!(fig4, m)?)?;
    m.add_function(wrap_pyfunction!(fig23, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(scene_keys, m)?)?;
    m.add_function(wrap_pyfunction!(rust_loop, m)?)?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add("BATTING_STEPS", library::BATTING_STEPS)?;
    m.add("CHAIN_STATES", library::CHAIN_STATES)?;
    Ok(())
}
