//! Replaying one batting episode with given actions and noise, for `activepi batting simulate`
//! and the scene-fact tests (docs/batting-scene.md §3.1 "What this scene does").

use nalgebra::Vector3;

use super::{Batting, BattingState, PreHit, Trace, EPISODE_STEPS};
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

/// Why a replay's actions or noise, as the command line and Python give them, are refused.
#[derive(Clone, Debug, thiserror::Error, PartialEq)]
pub enum ReplayInputError {
    /// An action other than the paper's 1 or 2.
    #[error("action {0:?} is not allowed: each action is 1 or 2")]
    Action(String),
    /// Not one action per decision step.
    #[error("got {got} actions ({text:?}), need exactly {EPISODE_STEPS} comma-separated values, each 1 or 2")]
    ActionCount {
        /// How many were given.
        got: usize,
        /// The text.
        text: String,
    },
    /// A noise file that cannot be read or is not 12 lines of two finite numbers.
    #[error("{text:?}: {reason}; allowed: `zero`, a seed (0..={max}) or a file of {EPISODE_STEPS} lines \"δ1 δ2\"", max = u64::MAX)]
    Noise {
        /// The argument.
        text: String,
        /// What is wrong with it.
        reason: String,
    },
}

/// The paper's action numbers (1 = a1, 2 = a2), comma-separated, one per decision step, as
/// action indices (0 or 1; docs/README.md "Conventions").
pub fn parse_paper_actions(text: &str) -> Result<Vec<usize>, ReplayInputError> {
    let actions = text
        .split(',')
        .map(|a| match a.trim() {
            "1" => Ok(0),
            "2" => Ok(1),
            other => Err(ReplayInputError::Action(other.to_string())),
        })
        .collect::<Result<Vec<_>, _>>()?;
    if actions.len() != EPISODE_STEPS {
        return Err(ReplayInputError::ActionCount { got: actions.len(), text: text.to_string() });
    }
    Ok(actions)
}

impl Noise {
    /// `zero`, a seed, or the path of a file of 12 lines `δ1 δ2` (one per decision step; blank
    /// lines are skipped).
    pub fn parse(text: &str) -> Result<Noise, ReplayInputError> {
        if text == "zero" {
            return Ok(Noise::Zero);
        }
        if let Ok(seed) = text.parse::<u64>() {
            return Ok(Noise::Seed(seed));
        }
        let bad = |reason: String| ReplayInputError::Noise { text: text.to_string(), reason };
        let content = std::fs::read_to_string(text).map_err(|e| bad(format!("cannot read the file ({e})")))?;
        let lines: Vec<&str> = content.lines().filter(|l| !l.trim().is_empty()).collect();
        if lines.len() != EPISODE_STEPS {
            return Err(bad(format!("{} lines", lines.len())));
        }
        let deltas = lines
            .iter()
            .enumerate()
            .map(|(i, line)| {
                let values: Vec<f64> = line.split_whitespace().filter_map(|v| v.parse().ok()).collect();
                match values[..] {
                    [d1, d2] if d1.is_finite() && d2.is_finite() && line.split_whitespace().count() == 2 => {
                        Ok([d1, d2])
                    }
                    _ => Err(bad(format!("line {} = {line:?} is not two finite numbers \"δ1 δ2\"", i + 1))),
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Noise::Given(deltas))
    }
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

impl Replay {
    /// The replay as `activepi batting simulate --json` prints it: per decision step its index,
    /// state, paper action number (1 or 2), applied torques, reward and next state; then the
    /// hit's sub-step and decision step (0-based), the landing point, the carry, the ball's start
    /// and the physics steps.
    pub fn json(&self) -> serde_json::Value {
        let steps: Vec<_> = self
            .steps
            .iter()
            .enumerate()
            .map(|(n, s)| {
                serde_json::json!({
                    "step": n,
                    "state": s.state.0,
                    "action": s.action + 1,
                    "torques": s.torques,
                    "reward": s.reward,
                    "next_state": s.next_state.0,
                })
            })
            .collect();
        serde_json::json!({
            "steps": steps,
            "hit_substep": self.hit.map(|h| h.substep),
            "hit_step": self.hit.map(|h| h.decision_step),
            "landing": self.landing.map(|p| [p.x, p.y, p.z]),
            "carry": self.carry,
            "ball_start": [self.ball_start.x, self.ball_start.y, self.ball_start.z],
            "physics_steps": self.physics_steps,
        })
    }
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
