//! Zero-noise rollouts from the initial state (docs/batting-scene.md §3.2): what a learned
//! policy's greedy actions do, and the ceiling, the best of all 2^N open-loop action sequences.

use rayon::prelude::*;

use super::{Batting, BattingState};
use crate::learning::environment::Environment;
pub use crate::learning::performance::Rollout;
use crate::physics::scene_config::{SceneConfig, SceneError};

/// Sequences longer than this are not searched exhaustively by [`ceiling`] (2^20 episodes).
pub const MAX_CEILING_STEPS: usize = 20;

/// `steps` decision steps of `env` from its initial state with no torque noise, each action
/// chosen by `choose` from the current state (an action other than 0 or 1 counts as a1); the
/// flight is simulated to the landing.
pub fn zero_noise_rollout(env: &mut Batting, steps: usize, mut choose: impl FnMut(&BattingState) -> usize) -> Rollout {
    let mut state = env.reset(0, true);
    let mut actions = Vec::with_capacity(steps);
    for _ in 0..steps {
        let action = choose(&state).min(1);
        actions.push(action);
        if let Ok((_, next)) = env.step_with_noise(action, [0.0, 0.0]) {
            state = next;
        }
    }
    let finished = env.finish_episode();
    Rollout { actions, hit_step: finished.map(|(hit, _)| hit.decision_step), carry: finished.map_or(0.0, |(_, c)| c) }
}

/// Every one of the 2^`steps` open-loop action sequences on `config` with no noise, best carry
/// first (ties: the sequence with more a1 early first). Runs on the current rayon pool.
pub fn ceiling(config: &SceneConfig, steps: usize) -> Result<Vec<Rollout>, SceneError> {
    if steps > MAX_CEILING_STEPS {
        return Err(SceneError::CeilingSteps { steps, max: MAX_CEILING_STEPS });
    }
    Batting::new(config.clone())?;
    let mut all: Vec<Rollout> = (0..1u64 << steps)
        .into_par_iter()
        .map_init(
            || Batting::new(config.clone()).expect("the scene was validated above"),
            |env, code| {
                let mut n = 0;
                zero_noise_rollout(env, steps, |_| {
                    n += 1;
                    ((code >> (steps - n)) & 1) as usize
                })
            },
        )
        .collect();
    all.sort_by(|a, b| b.carry.total_cmp(&a.carry).then_with(|| a.actions.cmp(&b.actions)));
    Ok(all)
}
