//! Replaying one batting episode with given actions and noise, for `activepi batting simulate`
//! and the scene-fact tests (docs/batting-scene.md §3.1 "What this scene does").

use nalgebra::Vector3;

use super::{Batting, BattingState, PreHit, Trace};
use crate::learning::environment::Environment;
use crate::physics::scene::Hit;
use crate::physics::scene_config::{SceneConfig, SceneError};

/// Where an episode's torque noise δ comes from (docs/batting-scene.md §3: actual torques fᵢ + std·δᵢ).
#[derive(Clone, Debug, PartialEq)]
pub enum Noise {
    /// δ = 0 on every step.
    Zero,
    /// δ ~ N(0, 1) from the episode stream of this seed, exactly as [`Batting`] draws it.
    Seed(u64),
    /// δ given per decision step, (δ1, δ2); at least one pair per action.
    Given(Vec<[f64; 2]>),
}

/// One decision step of a replay.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayStep {
    /// The state s the step starts from.
    pub state: BattingState,
    /// The action index (0 = a1, 1 = a2).
    pub action: usize,
    /// The torques actually applied on joints 1 and 2 (commanded + noise; averaged over the
    /// sub-steps with `noise.per_substep = 1`).
    pub torques: [f64; 2],
    /// The reward r of the step (the carry on the hit step, 0 elsewhere).
    pub reward: f64,
    /// The state s' the step ends in.
    pub next_state: BattingState,
}

/// A replayed episode: its decision steps, the hit, the landing, the carry and the swing.
#[derive(Clone, Debug, PartialEq)]
pub struct Replay {
    /// One record per decision step.
    pub steps: Vec<ReplayStep>,
    /// The first arm–ball contact, if any.
    pub hit: Option<Hit>,
    /// The ball's centre at the landing (first ball–ground contact after the hit), if it landed.
    pub landing: Option<Vector3<f64>>,
    /// The carry (0 without a hit).
    pub carry: f64,
    /// The ball's centre at creation.
    pub ball_start: Vector3<f64>,
    /// The pin's centre at creation.
    pub pin: Vector3<f64>,
    /// Every sub-step's arm pose and ball position, from the initial pose.
    pub trace: Trace,
    /// `dWorldStep` calls, flight included.
    pub physics_steps: u64,
}

/// Replays one rewarded episode of `actions` (0 = a1, 1 = a2) on the scene `config` with
/// `noise`, flight included (docs/batting-scene.md §3, §3.1). Refuses, before anything is
/// simulated, an action other than 0 or 1, fewer noise pairs than actions, and noise that is not
/// finite.
pub fn replay(config: &SceneConfig, actions: &[usize], noise: &Noise) -> Result<Replay, SceneError> {
    replay_with_pre_hit(config, PreHit::Tabulated, actions, noise)
}

/// [`replay`] with the given pre-hit simulation (proof compares both).
pub fn replay_with_pre_hit(
    config: &SceneConfig,
    pre_hit: PreHit,
    actions: &[usize],
    noise: &Noise,
) -> Result<Replay, SceneError> {
    if let Some((n, &action)) = actions.iter().enumerate().find(|(_, &a)| a > 1) {
        return Err(SceneError::Action { step: n + 1, action });
    }
    if let Noise::Given(deltas) = noise {
        if deltas.len() < actions.len() {
            return Err(SceneError::MissingNoise { actions: actions.len(), given: deltas.len() });
        }
        if let Some((n, d)) = deltas.iter().enumerate().find(|(_, d)| !d.iter().all(|x| x.is_finite())) {
            return Err(SceneError::Noise { step: n + 1, value: *d });
        }
    }
    if let (Noise::Given(_), 1) = (noise, config.noise.per_substep) {
        return Err(SceneError::OutOfRange {
            key: "noise.per_substep".into(),
            value: 1.0,
            allowed: "0 when the noise is given per decision step (a seed or zero noise takes 1)".into(),
        });
    }
    let mut env = Batting::with_pre_hit(config.clone(), pre_hit)?;
    env.record_trace();
    let seed = match noise {
        Noise::Seed(seed) => *seed,
        Noise::Zero | Noise::Given(_) => 0,
    };
    let mut state = env.reset(seed, true);
    let mut steps = Vec::with_capacity(actions.len());
    for (n, &action) in actions.iter().enumerate() {
        let deltas = match noise {
            Noise::Zero => vec![[0.0, 0.0]],
            Noise::Seed(_) => env.draw_step_noise(),
            Noise::Given(deltas) => vec![deltas[n]],
        };
        let (torques, next_state) = env.step_with_noises(action, &deltas)?;
        steps.push(ReplayStep { state, action, torques, reward: 0.0, next_state });
        state = next_state;
    }
    let mut rewards = vec![0.0; steps.len()];
    env.settle_rewards(&mut rewards);
    for (step, r) in steps.iter_mut().zip(rewards) {
        step.reward = r;
    }
    let scene = env.scene().ok_or(SceneError::NotReset)?;
    Ok(Replay {
        hit: scene.first_hit(),
        landing: scene.landing(),
        carry: scene.carry().unwrap_or(0.0),
        ball_start: scene.ball_start(),
        pin: scene.pin_position(),
        physics_steps: env.physics_steps(),
        trace: env.take_trace(),
        steps,
    })
}
