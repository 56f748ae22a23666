//! Every call this crate makes into the activepi library for the two environments and the
//! paper's experiments (docs/python.md §7.2, §7.4), in one file: a change of the library's API is
//! adapted here (and in `learner.rs`, the learner on a Python environment) and nowhere else.
//! Nothing here knows Python; errors are the library's messages, which the pyo3 layer raises as
//! `ValueError`.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use activepi::environments::batting::{Batting, PostHit, PreHit, EPISODE_STEPS};
use activepi::environments::chain_walk::{ChainModel, ChainWalk, FailedMove, NUM_STATES};
use activepi::experiments::batting::fig6::{self, Fig6Config};
use activepi::experiments::batting::presets::Preset;
use activepi::experiments::batting::sweep::SHORT_FORMS;
use activepi::experiments::chain::fig23::{self, Fig23Config};
use activepi::experiments::chain::fig4::{self, Fig4Config};
use activepi::experiments::config::checked::{self, Checked};
use activepi::experiments::config::file::Layered;
use activepi::experiments::config::layers::{self, LayerError, Layers};
use activepi::experiments::results::rows::TrialRow;
use activepi::experiments::runs::job::{Job, Shard};
use activepi::experiments::runs::pool;
use activepi::experiments::runs::store::JobStore;
use activepi::experiments::runs::store::StoreError;
use activepi::experiments::RunOutput;
use activepi::learning::environment::Environment;
use activepi::physics::scene_config::SceneConfig;
use activepi::report::progress::Progress;

/// N of the batting task (docs/batting-scene.md §3): the default episode length of `Batting-v0`.
pub const BATTING_STEPS: usize = EPISODE_STEPS;

/// States of the chain walk (docs/chain-walk.md §2).
pub const CHAIN_STATES: usize = NUM_STATES;

/// Every scene key, as `activepi batting simulate --set list` prints them.
pub fn scene_keys() -> Vec<String> {
    SceneConfig::keys()
}

/// The canonical scene with every `(key, value)` applied and the whole scene validated, by the
/// rules of the CLI's `--set KEY=VALUE` (docs/batting-scene.md §3.1 "validate each"); a key may
/// carry the `scene.` prefix of a run's `config.toml`.
pub fn scene_config(sets: &[(String, String)]) -> Result<SceneConfig, String> {
    let mut config = SceneConfig::default();
    for (key, value) in sets {
        config.set_given(key, value).map_err(|e| e.to_string())?;
    }
    config.validate().map_err(|e| e.to_string())?;
    Ok(config)
}

/// What `render()` draws of the current pose, seen from above (docs/batting-scene.md §3.1).
pub struct Picture {
    /// `[link 1 start, link 1 end, link 2 start, link 2 end]`, (x, y) in m.
    pub arm: [[f64; 2]; 4],
    /// Link radii, m.
    pub link_radii: [f64; 2],
    /// The ball's centre (x, y, z) and radius, m.
    pub ball: [f64; 4],
    /// The pin's centre (x, y, z) at creation and its width and depth, m.
    pub pin: [f64; 5],
}

/// One batting episode at a time, driven a decision step at a time (docs/python.md §7.2).
pub struct BattingEpisode {
    env: Batting,
    zero_noise: bool,
}

impl BattingEpisode {
    /// The environment on `config`; `zero_noise` replaces the torque noise δ by 0 (the CLI's
    /// `--noise zero`), otherwise δ comes from the episode stream of `reset`'s seed.
    pub fn new(config: SceneConfig, zero_noise: bool) -> Result<Self, String> {
        Ok(Self { env: Batting::new(config).map_err(|e| e.to_string())?, zero_noise })
    }

    /// The environment on `config` with ball and pin in the dynamics at every sub-step (no pre-hit
    /// track, no detachment; bit-identical results, more physics): the plain simulation the
    /// benchmark compares with a pyode implementation (docs/python.md §7.6).
    pub fn full_simulation(config: SceneConfig, zero_noise: bool) -> Result<Self, String> {
        let env = Batting::with_paths(config, PreHit::Simulated, PostHit::Attached).map_err(|e| e.to_string())?;
        Ok(Self { env, zero_noise })
    }

    /// A fresh scene in the initial state, with the episode stream of `seed` (the CLI's
    /// `--noise SEED`); returns s = (φ1, φ̇1, φ2, φ̇2).
    pub fn reset(&mut self, seed: u64) -> [f64; 4] {
        self.env.reset(seed, true).0
    }

    /// One decision step of `action` (0 = a1, 1 = a2); returns s'. An action other than 0 or 1
    /// is refused before it reaches the physics.
    pub fn step(&mut self, action: usize) -> Result<[f64; 4], String> {
        if self.zero_noise {
            self.env.step_with_noise(action, [0.0, 0.0]).map(|(_, s)| s.0).map_err(|e| e.to_string())
        } else if action > 1 {
            Err(format!("invalid value for `action`: {action} (allowed: 0 (a1) or 1 (a2))"))
        } else {
            Ok(self.env.step(action).state.0)
        }
    }

    /// The decision step (0-based) of the first arm–ball contact so far.
    pub fn hit_step(&self) -> Option<usize> {
        self.env.first_hit().map(|h| h.decision_step)
    }

    /// Ends the episode: the flight to the landing, and the hit step and carry (docs/batting-scene.md
    /// §3 "reward and carry"), or `None` without a hit.
    pub fn finish(&mut self) -> Option<(usize, f64)> {
        self.env.finish_episode().map(|(hit, carry)| (hit.decision_step, carry))
    }

    /// The current pose, for drawing (`None` before the first reset).
    pub fn picture(&self) -> Option<Picture> {
        let scene = self.env.scene()?;
        let config = self.env.config();
        let arm = scene.arm_top_view().map(|p| [p.x, p.y]);
        let ball = scene.ball_position();
        let pin = scene.pin_position();
        Some(Picture {
            arm,
            link_radii: [config.link1.radius, config.link2.radius],
            ball: [ball.x, ball.y, ball.z, config.ball.radius],
            pin: [pin.x, pin.y, pin.z, config.pin.width, config.pin.depth],
        })
    }
}

/// The benchmark's Rust loop (docs/python.md §7.6): episode `e` is reset with seed `e` and plays
/// `actions[e]`, flight included; returns the wall time of all episodes.
pub fn rust_loop(actions: &[Vec<usize>], full_simulation: bool) -> Result<std::time::Duration, String> {
    let config = SceneConfig::default();
    let mut episode = if full_simulation {
        BattingEpisode::full_simulation(config, false)?
    } else {
        BattingEpisode::new(config, false)?
    };
    let started = std::time::Instant::now();
    for (seed, actions) in actions.iter().enumerate() {
        episode.reset(seed as u64);
        for &a in actions {
            std::hint::black_box(episode.step(a)?);
        }
        std::hint::black_box(episode.finish());
    }
    Ok(started.elapsed())
}

/// One chain-walk episode at a time (docs/chain-walk.md §2).
pub struct ChainEpisode {
    env: ChainWalk,
}

impl ChainEpisode {
    /// The chain walk whose intended move succeeds with probability `success` and whose failed
    /// moves go as `failed_move` says (`"opposite"` or `"stay"`), checked as `chain fig4` checks them.
    pub fn new(success: f64, failed_move: &str) -> Result<Self, String> {
        checked::in_range("success", success, 0.0, 1.0).map_err(|e| e.to_string())?;
        let failed: FailedMove = checked::parse_variant("failed_move", failed_move).map_err(|_| {
            format!("invalid value for `failed_move`: {failed_move:?} (allowed: \"opposite\", \"stay\")")
        })?;
        Ok(Self { env: ChainWalk::new(Arc::new(ChainModel::new(success, failed))) })
    }

    /// The initial state (0-based) drawn from the episode stream of `seed`.
    pub fn reset(&mut self, seed: u64) -> usize {
        self.env.reset(seed, true).0
    }

    /// One step: the next state (0-based) and its reward.
    pub fn step(&mut self, action: usize) -> (usize, f64) {
        let step = self.env.step(action);
        (step.state.0, step.reward)
    }
}

/// A run's files as the CLI writes them (figures excepted), its resolved `config.toml` and the
/// experiment's part of `summary.json`.
pub struct RunFiles {
    /// (name, contents): `curves.csv`, `trials.csv`, and `policies.csv`, `claims.csv` where the
    /// experiment writes them.
    pub files: Vec<(String, Vec<u8>)>,
    /// The resolved configuration, a valid `--config` file for the same command.
    pub config_toml: String,
    /// The experiment's summary fields, JSON.
    pub summary_json: String,
}

/// The built-in Figure 6 configurations: (name, what it is), as `--preset list` prints them.
pub fn presets() -> Vec<(String, String)> {
    Preset::ALL.iter().map(|p| (p.name().to_string(), p.about().to_string())).collect()
}

/// The text of a panic's payload (`panic!` with a message gives a `&str` or a `String`).
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    match (payload.downcast_ref::<&str>(), payload.downcast_ref::<String>()) {
        (Some(s), _) => (*s).to_string(),
        (_, Some(s)) => s.clone(),
        _ => "a panic without a message".to_string(),
    }
}

/// The message of a run stopped by [`Cancel::cancel`].
pub const INTERRUPTED: &str = "interrupted";

/// Stops a run of the job runner: a [`JobStore`](JobStore) that keeps nothing, as
/// `NoStore`, and refuses every job that finishes once [`Cancel::cancel`] was called, so that the
/// runner starts no further job (docs/python.md §7.4 "Ctrl-C").
#[derive(Default)]
pub struct Cancel {
    cancelled: AtomicBool,
}

impl Cancel {
    /// From now on every finishing job fails, and the run with it.
    pub fn cancel(&self) {
        self.cancelled.store(true, Ordering::Relaxed);
    }

    fn check(&self) -> Result<(), String> {
        if self.cancelled.load(Ordering::Relaxed) {
            Err(INTERRUPTED.to_string())
        } else {
            Ok(())
        }
    }
}

impl JobStore for Cancel {
    fn finished(&self, _: &Job) -> Option<Vec<TrialRow>> {
        None
    }

    fn record(&self, _: &Job, _: &[TrialRow], _: f64) -> Result<(), StoreError> {
        self.check().map_err(|_| StoreError::Io {
            action: "keep a job of",
            path: "the interrupted run".into(),
            source: Arc::new(std::io::Error::from(std::io::ErrorKind::Interrupted)),
        })
    }
}

/// `base` with a `--config` file's text, then top-level keys as a JSON object (what the flags
/// set), then `set` pairs, by the library's one layering (docs/choices.md §4.1).
fn layered<T: Layered>(base: T, file: Option<&str>, keys_json: &str, sets: &[(String, String)]) -> Result<T, String> {
    let keys: toml::Table = serde_json::from_str(keys_json).map_err(|e| format!("config keys: {e}"))?;
    layers::layered(base, &Layers { file, keys, sets }, &SHORT_FORMS).map_err(|e| match e {
        LayerError::File(e) => format!("config: {e}"),
        LayerError::Keys(e) => e.to_string(),
        LayerError::Set { key, value, source } => format!("set {key}={value}: {source}"),
    })
}

fn in_pool<T: Send>(threads: Option<usize>, job: impl FnOnce() -> T + Send) -> Result<T, String> {
    pool::in_pool(threads, job).map_err(|e| e.to_string())
}

fn run_files<C: serde::Serialize>(cfg: &C, out: RunOutput) -> RunFiles {
    RunFiles {
        files: out.files.into_iter().filter(|(name, _)| name.ends_with(".csv")).collect(),
        config_toml: toml::to_string(cfg).expect("configurations serialise to TOML"),
        summary_json: out.summary.to_string(),
    }
}

/// `activepi batting fig6` (docs/batting-scene.md §3): `preset` (default `paper`), then the
/// `--config` text, then top-level keys (JSON), then `--set KEY=VALUE` pairs, validated as the
/// CLI validates them; runs every trial on `threads` workers until `cancel` stops it.
pub fn fig6(
    preset: Option<&str>,
    file: Option<&str>,
    keys_json: &str,
    sets: &[(String, String)],
    threads: Option<usize>,
    cancel: &Cancel,
) -> Result<RunFiles, String> {
    let preset: Preset = preset.unwrap_or("paper").parse().map_err(|e: checked::InvalidParameter| e.to_string())?;
    let cfg = layered(preset.fig6(), file, keys_json, sets)?;
    let cfg: Checked<Fig6Config> = Checked::new(cfg).map_err(|e| e.to_string())?;
    in_pool(threads, || {
        let progress = Progress::new("batting-fig6", 0, true);
        let rows = fig6::run_rows(&cfg, Shard::ALL, cancel, &progress);
        cancel.check()?;
        let rows = rows.map_err(|e| e.to_string())?;
        Ok(run_files(&*cfg, fig6::output(&cfg, &rows).map_err(|e| e.to_string())?))
    })?
}

/// `activepi chain fig4` (docs/chain-walk.md §2.2): the `--config` text, then top-level keys;
/// runs until `cancel` stops it.
pub fn fig4(file: Option<&str>, keys_json: &str, threads: Option<usize>, cancel: &Cancel) -> Result<RunFiles, String> {
    let cfg: Fig4Config = layered(Fig4Config::default(), file, keys_json, &[])?;
    let cfg = Checked::new(cfg).map_err(|e| e.to_string())?;
    in_pool(threads, || {
        let rows = fig4::run_rows(&cfg, Shard::ALL, cancel, &Progress::new("chain-fig4", 0, true));
        cancel.check()?;
        let rows = rows.map_err(|e| e.to_string())?;
        Ok(run_files(&*cfg, fig4::output(&cfg, &rows)))
    })?
}

/// `activepi chain fig23` (docs/chain-walk.md §2.1): the `--config` text, then top-level keys.
pub fn fig23(file: Option<&str>, keys_json: &str, threads: Option<usize>) -> Result<RunFiles, String> {
    let cfg: Fig23Config = layered(Fig23Config::default(), file, keys_json, &[])?;
    let cfg = Checked::new(cfg).map_err(|e| e.to_string())?;
    in_pool(threads, || {
        let out = fig23::run(&cfg, &Progress::new("chain-fig23", 0, true)).map_err(|e| e.to_string())?;
        Ok(run_files(&*cfg, out))
    })?
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scene_key_outside_its_range_is_refused_with_its_name_and_range() {
        let e = scene_config(&[("ball.distance".into(), "-1".into())]).err().unwrap();
        assert!(e.contains("ball.distance") && e.contains("[0, 5] m"), "{e}");
        let e = scene_config(&[("ball.colour".into(), "1".into())]).err().unwrap();
        assert!(e.contains("ball.colour") && e.contains("ball.distance"), "{e}");
    }

    #[test]
    fn the_scene_prefix_of_a_run_config_is_accepted() {
        let cfg = scene_config(&[("scene.ball.distance".into(), "1.05".into())]).unwrap();
        assert_eq!(cfg.ball.distance, 1.05);
    }

    #[test]
    fn zero_noise_episodes_do_not_depend_on_the_seed_and_noisy_ones_do() {
        let run = |zero: bool, seed: u64| {
            let mut ep = BattingEpisode::new(SceneConfig::default(), zero).unwrap();
            ep.reset(seed);
            (0..BATTING_STEPS).map(|n| ep.step(usize::from(n < 4))).last().unwrap()
        };
        assert_eq!(run(true, 1), run(true, 2));
        assert_ne!(run(false, 1), run(false, 2));
    }

    #[test]
    fn a_chain_success_probability_outside_0_1_is_refused() {
        let e = ChainEpisode::new(1.5, "opposite").err().unwrap();
        assert!(e.contains("success") && e.contains("1.5"), "{e}");
        assert!(ChainEpisode::new(0.9, "sideways").err().unwrap().contains("failed_move"));
    }

    #[test]
    fn unknown_experiment_keys_and_presets_are_named() {
        let e = fig4(None, r#"{"gama": 0.8}"#, Some(1), &Cancel::default()).err().unwrap();
        assert!(e.contains("gama") && e.contains("gamma"), "{e}");
        let e = fig6(Some("nope"), None, "{}", &[], Some(1), &Cancel::default()).err().unwrap();
        assert!(e.contains("nope") && e.contains("paper"), "{e}");
    }

    #[test]
    fn a_cancelled_run_stops_after_the_jobs_it_is_running_and_reports_nothing() {
        let keys = r#"{"trials": 50, "iterations": 2}"#;
        let whole = fig4(None, keys, Some(1), &Cancel::default()).unwrap();
        assert!(whole.files.iter().any(|(name, _)| name == "curves.csv"));
        let cancel = Cancel::default();
        cancel.cancel();
        let started = std::time::Instant::now();
        assert_eq!(fig4(None, keys, Some(1), &cancel).err().unwrap(), INTERRUPTED);
        let progress = Progress::hidden();
        let cfg = Checked::new(layered(Fig4Config::default(), None, keys, &[]).unwrap()).unwrap();
        // One job (the first) runs and is refused; the 149 after it never start.
        let rows = in_pool(Some(1), || fig4::run_rows(&cfg, Shard::ALL, &cancel, &progress)).unwrap();
        assert!(rows.is_err() && progress.done() == 0, "{:?}", progress.done());
        assert!(started.elapsed() < std::time::Duration::from_secs(5));
    }

    #[test]
    fn a_panic_message_is_recovered_from_its_payload() {
        let payload = std::panic::catch_unwind(|| panic!("dt = {:e} is absurd", 1e300)).unwrap_err();
        assert_eq!(panic_message(&*payload), "dt = 1e300 is absurd");
        let payload = std::panic::catch_unwind(|| std::panic::panic_any(7_u8)).unwrap_err();
        assert_eq!(panic_message(&*payload), "a panic without a message");
    }
}
