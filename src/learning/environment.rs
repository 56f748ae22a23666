//! The environment interface the learning core is generic over (docs/method.md §1.1, §1.2).
//!
//! An environment owns its random stream: [`Environment::reset`] seeds it, and
//! [`Environment::step`] advances the world by one decision step. The two ways an episode ends are
//! kept apart: the environment reports a terminal state ([`Step::terminated`]: no future, so ψ̂ uses
//! no next-state features), while the horizon N is a truncation decided by the data collector
//! (the episode's last state still has a future). [`crate::learning::dataset::Episode::terminated`]
//! records which one ended an episode.

use std::fmt::Debug;
use std::hash::Hash;

/// A state the learning core can group by exact equality (docs/method.md §1.3: ψ̂ pools the transitions that
/// start at exactly the same (s, a)).
pub trait State: Clone + Debug + Send + Sync {
    /// Equality key: the state index for a discrete MDP, the bit pattern of the state vector for a
    /// continuous one.
    type Key: Copy + Eq + Hash + Send + Sync + Debug;
    /// The exact-equality key of this state.
    fn key(&self) -> Self::Key;
}

/// What one decision step returns.
#[derive(Clone, Debug, PartialEq)]
pub struct Step<S> {
    /// The state observed after the step (s').
    pub state: S,
    /// The immediate reward r known at this step (environments with delayed rewards report 0 here
    /// and fill the episode's rewards in [`Environment::settle_rewards`]).
    pub reward: f64,
    /// The environment reached a terminal state; no further step is meaningful.
    pub terminated: bool,
}

/// An episodic MDP with a discrete action set (docs/method.md §1.1).
pub trait Environment: Send {
    /// The state type s.
    type State: State;

    /// |A|: actions are `0..num_actions()`.
    fn num_actions(&self) -> usize;

    /// Starts an episode drawn from P_I with the environment's own random stream seeded by `seed`.
    /// `observe_rewards` is false for reward-free episodes (docs/method.md §1.2); an environment may then skip
    /// work that only the rewards need.
    fn reset(&mut self, seed: u64, observe_rewards: bool) -> Self::State;

    /// Takes action `action` in the current state.
    fn step(&mut self, action: usize) -> Step<Self::State>;

    /// Called once after the last step of a rewarded episode with the rewards reported so far
    /// (one per step). An environment whose reward is known only later (the batting carry, docs/batting-scene.md §3)
    /// finishes the episode here and writes the reward back to the step it belongs to.
    fn settle_rewards(&mut self, _rewards: &mut [f64]) {}

    /// Physics steps simulated so far by this environment (0 for environments without physics);
    /// counted for the run summary (docs/choices.md §4).
    fn physics_steps(&self) -> u64 {
        0
    }

    /// Wall time spent inside the physics step function so far, when the environment times it
    /// (benchmarks only; it never enters a result file).
    fn physics_time(&self) -> std::time::Duration {
        std::time::Duration::ZERO
    }
}
