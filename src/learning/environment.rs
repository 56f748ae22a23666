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

/// The largest action set an environment may have: policies keep their action buffers on the
/// stack (docs/method.md §1.9).
pub const MAX_ACTIONS: usize = 16;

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
///
/// A coin that pays 1 when the action guesses it, on a one-coordinate state; episodes end at the
/// horizon (truncation), never at a terminal state (docs/method.md §1.8):
///
/// ```
/// use activepi::prelude::*;
///
/// #[derive(Clone, Copy, Debug, PartialEq)]
/// struct Side([f64; 1]);
/// impl State for Side {
///     type Key = u64;
///     fn key(&self) -> u64 { self.0[0].to_bits() }
/// }
/// impl AsRef<[f64]> for Side {
///     fn as_ref(&self) -> &[f64] { &self.0 }
/// }
///
/// struct Coin { side: usize, rng: Stream }
/// impl Environment for Coin {
///     type State = Side;
///     fn num_actions(&self) -> usize { 2 }
///     fn reset(&mut self, seed: u64, _observe_rewards: bool) -> Side {
///         self.rng = episode_stream(seed); // the episode's own stream, from the seed it is given
///         self.side = self.rng.random_range(0..2);
///         Side([self.side as f64])
///     }
///     fn step(&mut self, action: usize) -> Step<Side> {
///         let reward = if action == self.side { 1.0 } else { 0.0 };
///         self.side = self.rng.random_range(0..2);
///         Step { state: Side([self.side as f64]), reward, terminated: false }
///     }
/// }
///
/// let basis = std::sync::Arc::new(GaussianBasis::new(vec![vec![0.0], vec![1.0]], 0.5, 2).unwrap());
/// let candidates = vec![CandidateSpec { epsilon: 0.5, alpha: None, mu: 0.0 }];
/// let params = ApiParams { iterations: 2, ..ApiParams::paper(candidates) };
/// let learner = Learner::new(basis, Policy::Uniform { num_actions: 2 }, params).unwrap();
/// let mut coin = Coin { side: 0, rng: episode_stream(0) };
/// let records = learner.run_trial(&mut coin, Strategy::Fixed(0), TrialSeed { master: 1, trial: 0 }, |_, _| Ok(()));
/// assert_eq!(records.unwrap().len(), 3);
/// ```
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
}
