//! The batting robot driven one decision step at a time from outside the learning core, as a
//! Gymnasium environment drives it (docs/python.md §7.2): every call is checked and returns a
//! `Result`, where the [`Environment`] contract panics; and the benchmark loop that times such
//! episodes (docs/python.md §7.6).

use std::time::{Duration, Instant};

use super::{Batting, PostHit, PreHit};
use crate::learning::environment::Environment;
use crate::physics::scene_config::{SceneConfig, SceneError};

/// What a picture of the current pose shows, seen from above (docs/batting-scene.md §3.1).
#[derive(Clone, Debug, PartialEq)]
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

/// One batting episode at a time, a decision step per call.
pub struct Stepwise {
    env: Batting,
    zero_noise: bool,
}

impl Stepwise {
    /// The environment on `config`, validated; `zero_noise` replaces the torque noise δ by 0 (the
    /// CLI's `--noise zero`), otherwise δ comes from the episode stream of `reset`'s seed.
    pub fn new(config: SceneConfig, zero_noise: bool) -> Result<Self, SceneError> {
        Ok(Self { env: Batting::new(config)?, zero_noise })
    }

    /// The environment on `config` with ball and pin in the dynamics at every sub-step (no
    /// pre-hit track, no detachment; bit-identical results, more physics): the plain simulation
    /// the benchmark compares with other implementations.
    pub fn full_simulation(config: SceneConfig, zero_noise: bool) -> Result<Self, SceneError> {
        Ok(Self { env: Batting::with_paths(config, PreHit::Simulated, PostHit::Attached)?, zero_noise })
    }

    /// A fresh scene in the initial state, with the episode stream of `seed` (the CLI's `--noise
    /// SEED`); returns s = (φ1, φ̇1, φ2, φ̇2).
    pub fn reset(&mut self, seed: u64) -> [f64; 4] {
        self.env.reset(seed, true).0
    }

    /// One decision step of `action` (0 = a1, 1 = a2); returns s' (NaN once the simulation
    /// diverged). Refuses another action and a step before [`Stepwise::reset`] before anything
    /// reaches the physics.
    pub fn step(&mut self, action: usize) -> Result<[f64; 4], SceneError> {
        if self.zero_noise {
            return self.env.step_with_noise(action, [0.0, 0.0]).map(|(_, s)| s.0);
        }
        self.env.checked_step(action).map(|s| s.0)
    }

    /// The decision step (0-based) of the first arm–ball contact so far.
    pub fn hit_step(&self) -> Option<usize> {
        self.env.first_hit().map(|h| h.decision_step)
    }

    /// Ends the episode: the flight to the landing, and the hit step and carry
    /// (docs/batting-scene.md §3 "reward and carry"), or `None` without a hit.
    pub fn finish(&mut self) -> Option<(usize, f64)> {
        self.env.finish_episode().map(|(hit, carry)| (hit.decision_step, carry))
    }

    /// The current pose (`None` before the first reset).
    pub fn picture(&self) -> Option<Picture> {
        let scene = self.env.scene()?;
        let config = self.env.config();
        let (ball, pin) = (scene.ball_position(), scene.pin_position());
        Some(Picture {
            arm: scene.arm_top_view().map(|p| [p.x, p.y]),
            link_radii: [config.link1.radius, config.link2.radius],
            ball: [ball.x, ball.y, ball.z, config.ball.radius],
            pin: [pin.x, pin.y, pin.z, config.pin.width, config.pin.depth],
        })
    }
}

/// The benchmark loop of docs/python.md §7.6 on the canonical scene: episode `e` is reset with
/// seed `e` and plays `actions[e]`, flight included, with the environment's fast paths or
/// (`full_simulation`) without them; returns the wall time of all episodes. Refuses an action
/// other than 0 or 1 before any episode runs.
pub fn time_episodes(actions: &[Vec<usize>], full_simulation: bool) -> Result<Duration, SceneError> {
    let config = SceneConfig::default();
    let mut episode =
        if full_simulation { Stepwise::full_simulation(config, false)? } else { Stepwise::new(config, false)? };
    for list in actions {
        if let Some((n, &action)) = list.iter().enumerate().find(|(_, &a)| a > 1) {
            return Err(SceneError::Action { step: n + 1, action });
        }
    }
    let started = Instant::now();
    for (seed, actions) in actions.iter().enumerate() {
        episode.reset(seed as u64);
        for &a in actions {
            std::hint::black_box(episode.step(a)?);
        }
        std::hint::black_box(episode.finish());
    }
    Ok(started.elapsed())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_noise_episodes_do_not_depend_on_the_seed_and_noisy_ones_do() {
        let run = |zero: bool, seed: u64| {
            let mut ep = Stepwise::new(SceneConfig::default(), zero).unwrap();
            ep.reset(seed);
            (0..super::super::EPISODE_STEPS).map(|n| ep.step(usize::from(n < 4)).unwrap()).last().unwrap()
        };
        assert_eq!(run(true, 1), run(true, 2));
        assert_ne!(run(false, 1), run(false, 2));
    }

    #[test]
    fn a_bad_action_or_a_step_before_reset_is_refused_not_a_panic() {
        for zero in [true, false] {
            let mut ep = Stepwise::new(SceneConfig::default(), zero).unwrap();
            assert!(matches!(ep.step(0), Err(SceneError::NotReset)), "zero noise {zero}");
            ep.reset(3);
            assert!(matches!(ep.step(2), Err(SceneError::Action { action: 2, .. })), "zero noise {zero}");
            assert!(ep.step(1).is_ok());
        }
        assert!(matches!(time_episodes(&[vec![0, 1], vec![0, 7]], false), Err(SceneError::Action { action: 7, .. })));
    }
}
