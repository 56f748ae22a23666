//! The ball-batting robot (docs/batting-scene.md §3): a two-link arm that must hit a ball off a pin as far as
//! possible, on the canonical ODE scene of docs/batting-scene.md §3.1.
//!
//! State (φ1, φ̇1, φ2, φ̇2); actions a1 (index 0) and a2 (index 1), each held for `step.hold`
//! sub-steps with torque noise δ ~ N(0, 1) per joint drawn once per action from the episode's own
//! stream; reward = the carry, on the decision step of the first arm–ball contact, written back by
//! [`Environment::settle_rewards`] after the flight. By default ball and pin follow the
//! configuration's pre-hit track until the arm first touches either ([`PreHit`]), and
//! leave the dynamics after the hit once they provably cannot reach the arm again ([`PostHit`]);
//! neither changes a bit of any result.

mod bench;
mod replay;
mod rollout;
mod stepwise;

use std::sync::Arc;
use std::time::Duration;

use nalgebra::{Vector2, Vector3};
use rand::Rng;
use rand_distr::StandardNormal;

use crate::learning::environment::{Environment, State, Step};
use crate::learning::rng::{episode_stream, Stream};
use crate::physics::phases::PhaseLog;
use crate::physics::scene::{Hit, PreHitTrack, Scene, TrackError};
use crate::physics::scene_config::{SceneConfig, SceneError};

pub use bench::{bench, BenchReport, BenchRun, PathRuns, SimulationPath};
pub use replay::{parse_paper_actions, replay, replay_with_pre_hit, Noise, Replay, ReplayInputError, ReplayStep};
pub use rollout::{ceiling, zero_noise_rollout, Rollout, MAX_CEILING_STEPS};
pub use stepwise::{time_episodes, Picture, Stepwise};

/// N, decision steps per episode of the paper's batting task (docs/batting-scene.md §3): the
/// length the pre-hit track covers.
pub const EPISODE_STEPS: usize = crate::physics::scene::TRACK_DECISION_STEPS as usize;

/// The number of actions |A| = 2 (docs/batting-scene.md §3).
pub const NUM_ACTIONS: usize = 2;

/// A batting state s = (φ1, φ̇1, φ2, φ̇2) (docs/batting-scene.md §3), grouped by its bit pattern (docs/method.md §1.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BattingState(pub [f64; 4]);

impl State for BattingState {
    type Key = [u64; 4];
    fn key(&self) -> [u64; 4] {
        self.0.map(f64::to_bits)
    }
}

impl AsRef<[f64]> for BattingState {
    fn as_ref(&self) -> &[f64] {
        &self.0
    }
}

/// How an episode simulates ball and pin before the arm first touches either.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PreHit {
    /// In the dynamics from the first sub-step, as docs/batting-scene.md §3.1 builds the scene.
    Simulated,
    /// On the configuration's shared [`PreHitTrack`] until the first touch; bit-identical
    /// results, faster (tests/it/batting_fast_path.rs proves the identity).
    Tabulated,
}

/// How an episode simulates ball and pin after the first hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PostHit {
    /// In the dynamics with the arm until the episode ends, as docs/batting-scene.md §3.1 builds the scene.
    Attached,
    /// Out of the dynamics once the bound of [`crate::physics::reach`] proves they cannot reach
    /// the arm before the episode ends, or for good (a rewarded episode before its landing only
    /// for good, and then it flies the ball alone when the reward is asked for), and a flight
    /// after the last decision step without the arm; an episode whose bound check fails is
    /// simulated again attached. Bit-identical results, less physics (tests/it/batting_detach.rs
    /// proves the identity). A traced episode stays attached: the trace draws the ball every
    /// sub-step.
    Detached,
}

/// The batting environment (docs/batting-scene.md §3). A fresh ODE scene is built for every episode.
///
/// ```
/// use activepi::environments::batting::{replay, Batting, Noise};
/// use activepi::learning::environment::Environment;
/// use activepi::physics::scene_config::SceneConfig;
///
/// // The canonical scene's best zero-noise swing: a2 four times, then a1 (0-based actions).
/// let actions = [1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0];
/// let r = replay(&SceneConfig::default(), &actions, &Noise::Zero).unwrap();
/// assert_eq!(r.hit.map(|h| h.decision_step), Some(4)); // the fifth decision (0-based index 4)
/// assert!((r.carry - 6.68).abs() < 0.01);
/// // The same episode driven step by step; the carry is settled after the last step.
/// let mut env = Batting::new(SceneConfig::default()).unwrap();
/// env.reset(0, true);
/// for &a in &actions {
///     env.step_with_noise(a, [0.0, 0.0]).unwrap();
/// }
/// let mut rewards = vec![0.0; actions.len()];
/// env.settle_rewards(&mut rewards);
/// assert_eq!(rewards[4], r.carry);
/// // An action other than a1/a2 is refused before it reaches ODE.
/// assert!(replay(&SceneConfig::default(), &[2], &Noise::Zero).is_err());
/// ```
pub struct Batting {
    config: SceneConfig,
    track: Option<Arc<PreHitTrack>>,
    post_hit: PostHit,
    scene: Option<Scene>,
    rng: Stream,
    decision_steps: usize,
    /// The torques of the current episode's sub-steps, to simulate it again.
    torques: Vec<[f64; 2]>,
    finished_physics_steps: u64,
    finished_step_time: Option<Duration>,
    finished_phases: PhaseLog,
    simulated_again: u64,
    trace: Option<Trace>,
}

/// The swing seen from above, one entry per sub-step (flight included), for drawing.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// [`Scene::arm_top_view`] after each sub-step.
    pub arm: Vec<[Vector2<f64>; 4]>,
    /// The ball's centre after each sub-step.
    pub ball: Vec<Vector3<f64>>,
}

impl Trace {
    fn record(&mut self, scene: &Scene) {
        self.arm.push(scene.arm_top_view());
        self.ball.push(scene.ball_position());
    }
}

impl Batting {
    /// A batting environment on the scene `config`, validated here (docs/batting-scene.md §3.1), with the pre-hit
    /// phase [`PreHit::Tabulated`] and the post-hit phase [`PostHit::Detached`].
    pub fn new(config: SceneConfig) -> Result<Self, SceneError> {
        Self::with_paths(config, PreHit::Tabulated, PostHit::Detached)
    }

    /// A batting environment on `config` with the given pre-hit simulation and ball and pin
    /// [`PostHit::Attached`] after the hit.
    pub fn with_pre_hit(config: SceneConfig, pre_hit: PreHit) -> Result<Self, SceneError> {
        Self::with_paths(config, pre_hit, PostHit::Attached)
    }

    /// A batting environment on `config` with the given pre-hit and post-hit simulations.
    /// `Tabulated` falls back to `Simulated` when the configuration's states cannot be restored
    /// bit for bit, and under the iterative stepper, which also keeps ball and pin `Attached`: its
    /// islands share ODE's generator, so taking one out of the dynamics would change the others.
    pub fn with_paths(config: SceneConfig, pre_hit: PreHit, post_hit: PostHit) -> Result<Self, SceneError> {
        config.validate()?;
        let track = match pre_hit {
            PreHit::Simulated => None,
            PreHit::Tabulated => match PreHitTrack::shared(&config) {
                Ok(track) => Some(track),
                Err(TrackError::InexactRestore { .. } | TrackError::QuickStep) => None,
                Err(TrackError::Scene(e)) => return Err(e),
            },
        };
        let post_hit = if config.step.quick_iterations > 0 { PostHit::Attached } else { post_hit };
        Ok(Batting {
            config,
            track,
            post_hit,
            scene: None,
            rng: episode_stream(0),
            decision_steps: 0,
            torques: Vec::new(),
            finished_physics_steps: 0,
            finished_step_time: None,
            finished_phases: PhaseLog::default(),
            simulated_again: 0,
            trace: None,
        })
    }

    /// The post-hit simulation episodes use.
    pub fn post_hit(&self) -> PostHit {
        self.post_hit
    }

    /// Sub-steps per phase over all episodes so far, episodes simulated again included (with
    /// their wall time once [`Batting::enable_step_timing`] was called).
    pub fn phases(&self) -> PhaseLog {
        let mut log = self.finished_phases;
        if let Some(scene) = &self.scene {
            log += scene.phases();
        }
        log
    }

    /// Episodes simulated again without detachment because a check of its bound failed.
    pub fn simulated_again(&self) -> u64 {
        self.simulated_again
    }

    /// A fresh scene on the pre-hit path, timed when timing is on.
    fn fresh_scene(&self) -> Scene {
        let scene = match &self.track {
            Some(track) => Scene::on_track(track),
            None => Scene::new(&self.config),
        };
        let mut scene = scene.expect("the configuration was validated in Batting::new");
        if self.finished_step_time.is_some() {
            scene.enable_step_timing();
        }
        scene
    }

    /// Ends the current scene's life: its sub-steps, phases and time join the totals (its
    /// `dWorldStep` calls only when `counted`, i.e. when it stood for the full simulation).
    fn retire_scene(&mut self, counted: bool) {
        if let Some(old) = self.scene.take() {
            if counted {
                self.finished_physics_steps += old.world_steps();
            }
            self.finished_phases += old.phases();
            if let (Some(total), Some(t)) = (self.finished_step_time.as_mut(), old.step_time()) {
                *total += t;
            }
        }
    }

    /// Simulates the current episode again from its start with ball and pin attached, replaying
    /// its torques: a check of the detachment bound failed.
    fn simulate_again(&mut self) {
        self.retire_scene(false);
        let mut scene = self.fresh_scene();
        for torques in &self.torques {
            scene.substep(*torques);
        }
        self.scene = Some(scene);
        self.simulated_again += 1;
    }

    /// The scene parameters.
    pub fn config(&self) -> &SceneConfig {
        &self.config
    }

    /// The pre-hit simulation episodes actually use.
    pub fn pre_hit(&self) -> PreHit {
        if self.track.is_some() {
            PreHit::Tabulated
        } else {
            PreHit::Simulated
        }
    }

    /// Times every `dWorldStep` call from the next episode on (benchmark).
    pub fn enable_step_timing(&mut self) {
        self.finished_step_time.get_or_insert(Duration::ZERO);
    }

    /// Wall time inside `dWorldStep` over all episodes since timing was enabled.
    pub fn step_time(&self) -> Option<Duration> {
        let current = self.scene.as_ref().and_then(Scene::step_time).unwrap_or_default();
        self.finished_step_time.map(|t| t + current)
    }

    /// Records a [`Trace`] of every sub-step from now on (replay and drawing).
    pub fn record_trace(&mut self) {
        self.trace.get_or_insert_with(Trace::default);
    }

    /// The trace of the current episode so far, from its initial pose (empty unless
    /// [`Batting::record_trace`] was called).
    pub fn take_trace(&mut self) -> Trace {
        self.trace.as_mut().map(std::mem::take).unwrap_or_default()
    }

    /// The current episode's scene (`None` before the first reset).
    pub fn scene(&self) -> Option<&Scene> {
        self.scene.as_ref()
    }

    /// The first arm–ball contact of the current episode.
    pub fn first_hit(&self) -> Option<Hit> {
        self.scene.as_ref().and_then(Scene::first_hit)
    }

    /// The commanded torques (f1, f2) of `action` (docs/batting-scene.md §3 "actions"); `None`
    /// for an action that is neither a1 (0) nor a2 (1).
    pub fn commanded_torques(&self, action: usize) -> Option<[f64; 2]> {
        let a = match action {
            0 => &self.config.actions.a1,
            1 => &self.config.actions.a2,
            _ => return None,
        };
        Some([a.torque1, a.torque2])
    }

    /// One decision step with the given standard-normal noise `delta`: the torques
    /// fᵢ + std·δᵢ held for `step.hold` sub-steps. Returns the applied torques and the next state;
    /// refuses an action other than 0 or 1, noise that is not finite, and a step before
    /// [`Environment::reset`], before anything reaches the physics.
    pub fn step_with_noise(&mut self, action: usize, delta: [f64; 2]) -> Result<([f64; 2], BattingState), SceneError> {
        self.step_with_noises(action, &[delta])
    }

    /// One decision step with one noise pair held over its sub-steps (`deltas.len() == 1`) or one
    /// pair per sub-step (`deltas.len() == step.hold`, `noise.per_substep = 1`). Returns the
    /// torques applied, averaged over the sub-steps, and the next state.
    fn step_with_noises(&mut self, action: usize, deltas: &[[f64; 2]]) -> Result<([f64; 2], BattingState), SceneError> {
        let step = self.decision_steps + 1;
        let f = self.commanded_torques(action).ok_or(SceneError::Action { step, action })?;
        if let Some(delta) = deltas.iter().find(|d| !d.iter().all(|x| x.is_finite())) {
            return Err(SceneError::Noise { step, value: *delta });
        }
        let (std, hold) = (self.config.noise.std, self.config.step.hold);
        let torques_of = |d: &[f64; 2]| [f[0] + std * d[0], f[1] + std * d[1]];
        let scene = self.scene.as_mut().ok_or(SceneError::NotReset)?;
        let mut sum = [0.0; 2];
        for substep in 0..hold as usize {
            let torques = torques_of(&deltas[substep.min(deltas.len() - 1)]);
            scene.substep(torques);
            if let Some(trace) = self.trace.as_mut() {
                trace.record(scene);
            }
            self.torques.push(torques);
            sum = [sum[0] + torques[0], sum[1] + torques[1]];
        }
        if scene.needs_full_simulation() {
            self.simulate_again();
        }
        self.decision_steps += 1;
        let scene = self.scene.as_ref().ok_or(SceneError::NotReset)?;
        if scene.diverged() {
            return Err(SceneError::Diverged { step });
        }
        let applied = if deltas.len() == 1 { torques_of(&deltas[0]) } else { sum.map(|t| t / f64::from(hold)) };
        Ok((applied, BattingState(scene.arm_state())))
    }

    /// [`Environment::step`] as a `Result`, for a caller outside the learning core: refuses an
    /// action other than 0 or 1 and a step before [`Environment::reset`] before any noise is
    /// drawn from the episode stream; a simulation that diverged gives the state NaN.
    pub fn checked_step(&mut self, action: usize) -> Result<BattingState, SceneError> {
        let step = self.decision_steps + 1;
        self.commanded_torques(action).ok_or(SceneError::Action { step, action })?;
        if self.scene.is_none() {
            return Err(SceneError::NotReset);
        }
        let deltas = self.draw_step_noise();
        match self.step_with_noises(action, &deltas) {
            Ok((_, state)) => Ok(state),
            Err(SceneError::Diverged { .. }) => Ok(BattingState([f64::NAN; 4])),
            Err(e) => Err(e),
        }
    }

    /// Draws one decision step's noise from the episode stream: one pair (δ1, δ2), or with
    /// `noise.per_substep = 1` one pair per sub-step, in sub-step order.
    fn draw_step_noise(&mut self) -> Vec<[f64; 2]> {
        let pairs = if self.config.noise.per_substep == 1 { self.config.step.hold as usize } else { 1 };
        (0..pairs).map(|_| self.draw_noise()).collect()
    }

    /// Draws this action's noise (δ1, δ2) from the episode stream, joint 1 first.
    fn draw_noise(&mut self) -> [f64; 2] {
        let d1: f64 = self.rng.sample(StandardNormal);
        let d2: f64 = self.rng.sample(StandardNormal);
        [d1, d2]
    }

    /// The flight after the last decision step and the carry (docs/batting-scene.md §3.1 "after step 12"):
    /// the hit's decision step and the carry, or `None` without a hit.
    pub fn finish_episode(&mut self) -> Option<(Hit, f64)> {
        let hit = self.scene.as_ref()?.first_hit()?;
        self.fly();
        if self.scene.as_ref().is_some_and(Scene::needs_full_simulation) {
            self.simulate_again();
            self.fly();
        }
        let scene = self.scene.as_ref().expect("the episode has a scene");
        Some((hit, scene.carry().expect("a hit scene has a carry")))
    }

    /// The current scene's flight, traced when tracing.
    fn fly(&mut self) {
        let scene = self.scene.as_mut().expect("the episode has a scene");
        match self.trace.as_mut() {
            Some(trace) => scene.finish_flight(|s| trace.record(s)),
            None => scene.finish_flight(|_| {}),
        }
    }
}

impl Environment for Batting {
    type State = BattingState;

    fn num_actions(&self) -> usize {
        NUM_ACTIONS
    }

    /// A fresh scene in the initial state (π/4, 0, 0, 0) and the episode stream of `seed`. A
    /// reward-free episode never simulates the flight (only `settle_rewards` does), and with
    /// [`PostHit::Detached`] lets ball and pin go as soon as the bound allows (a rewarded one
    /// before its landing only for good).
    fn reset(&mut self, seed: u64, observe_rewards: bool) -> BattingState {
        self.retire_scene(true);
        let mut scene = self.fresh_scene();
        if self.post_hit == PostHit::Detached && self.trace.is_none() {
            scene.allow_detachment(observe_rewards);
        }
        let state = BattingState(scene.arm_state());
        if let Some(trace) = self.trace.as_mut() {
            *trace = Trace::default();
            trace.record(&scene);
        }
        self.scene = Some(scene);
        self.rng = episode_stream(seed);
        self.decision_steps = 0;
        self.torques.clear();
        state
    }

    /// Draws δ ~ N(0, 1) for joints 1 and 2 and holds the noisy torques for `step.hold`
    /// sub-steps (with `noise.per_substep = 1`, draws a new δ at every sub-step); the reward is reported 0 here and settled after the episode.
    ///
    /// A simulation that diverged returns the state NaN, which the learning core reports as a
    /// non-finite state with its place (docs/method.md §1.9).
    ///
    /// # Panics
    /// On an action outside `0..num_actions()` or a step before `reset`: the `Environment`
    /// contract, which the learning core keeps (use [`Batting::checked_step`] for a `Result`).
    fn step(&mut self, action: usize) -> Step<BattingState> {
        match self.checked_step(action) {
            Ok(state) => Step { state, reward: 0.0, terminated: false },
            Err(e) => panic!("{e}"),
        }
    }

    /// Simulates the flight when the ball was hit but has not landed, then writes the carry into
    /// `rewards[hit decision step]` (docs/batting-scene.md §3 "reward").
    fn settle_rewards(&mut self, rewards: &mut [f64]) {
        if let Some((hit, carry)) = self.finish_episode() {
            if let Some(r) = rewards.get_mut(hit.decision_step) {
                *r = carry;
            }
        }
    }

    /// The episodes' `dWorldStep` calls as the full simulation makes them (the same on every
    /// pre-hit and post-hit path: a detached sub-step is one `dWorldStep` too, and an episode
    /// simulated again counts once; building a configuration's track once per process is counted
    /// by [`PreHitTrack::world_steps`]).
    fn physics_steps(&self) -> u64 {
        self.finished_physics_steps + self.scene.as_ref().map_or(0, Scene::world_steps)
    }
}
