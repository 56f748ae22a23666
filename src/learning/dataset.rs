//! Episodic data sets (docs/method.md §1.2): M episodes × N steps of (s, a, r, s') collected with a sampling
//! policy π̃, with or without rewards. Rewards are the expensive resource, so a data set counts its
//! reward samples separately from its transitions.

use rand::Rng;

use super::basis::Basis;
use super::environment::Environment;
use super::error::{DataFault, Fault};
use super::policy::Policy;

/// One episode: states s₁..s_{N+1}, actions a₁..a_N and, for a rewarded episode, r₁..r_N.
#[derive(Clone, Debug)]
pub struct Episode<S> {
    /// N + 1 states: the next state of step n is the state of step n + 1.
    pub states: Vec<S>,
    /// N actions.
    pub actions: Vec<usize>,
    /// N rewards, or `None` for a reward-free episode.
    pub rewards: Option<Vec<f64>>,
    /// The last state is terminal (the episode ended early); otherwise the horizon truncated it.
    pub terminated: bool,
}

impl<S> Episode<S> {
    /// N, the number of transitions.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// True when the episode has no transition.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }
}

/// A data set D collected with one sampling (behaviour) policy π̃.
#[derive(Clone, Debug)]
pub struct Dataset<S> {
    /// The episodes.
    pub episodes: Vec<Episode<S>>,
    /// π̃, the policy that collected them (the denominator of the importance weights).
    pub behaviour: Policy<S>,
}

impl<S> Dataset<S> {
    /// Number of transitions (s, a, s').
    pub fn transitions(&self) -> usize {
        self.episodes.iter().map(Episode::len).sum()
    }

    /// Number of reward samples r (0 for a reward-free set).
    pub fn reward_samples(&self) -> usize {
        self.episodes.iter().filter_map(|e| e.rewards.as_ref()).map(Vec::len).sum()
    }

    /// Checks every state of the set against `basis` ([`Basis::check_state`]) and every reward for
    /// being finite; the first fault comes back with its 1-based episode and step.
    pub fn check(&self, basis: &dyn Basis<S>) -> Result<(), DataFault> {
        for (e, episode) in self.episodes.iter().enumerate() {
            let at = |step: usize, fault: Fault| DataFault { episode: e + 1, step: step + 1, fault };
            if let Some((n, s)) =
                episode.states.iter().enumerate().find_map(|(n, s)| basis.check_state(s).err().map(|f| (n, f)))
            {
                return Err(at(n, s));
            }
            if let Some((n, &r)) = episode.rewards.iter().flatten().enumerate().find(|(_, r)| !r.is_finite()) {
                return Err(at(n, Fault::NonFiniteReward(r)));
            }
        }
        Ok(())
    }

    /// Checks that `pi`, whose probabilities the importance weights and ψ̂ use, is a distribution
    /// at every state of the set where it is evaluated ([`Policy::checked_probs`]).
    pub fn check_policy(&self, pi: &Policy<S>) -> Result<(), DataFault> {
        let mut buffer = [0.0; super::environment::MAX_ACTIONS];
        let probs = &mut buffer[..pi.num_actions().min(super::environment::MAX_ACTIONS)];
        for (e, episode) in self.episodes.iter().enumerate() {
            for (n, s) in episode.states.iter().enumerate() {
                pi.checked_probs(s, probs).map_err(|fault| DataFault { episode: e + 1, step: n + 1, fault })?;
            }
        }
        Ok(())
    }

    /// Every transition as (s, a, s', s' is terminal), episode by episode.
    pub fn samples(&self) -> impl Iterator<Item = (&S, usize, &S, bool)> {
        self.episodes.iter().flat_map(|e| {
            let last = e.actions.len().saturating_sub(1);
            e.actions
                .iter()
                .enumerate()
                .map(move |(n, &a)| (&e.states[n], a, &e.states[n + 1], e.terminated && n == last))
        })
    }
}

/// Collects `episodes` × `steps` transitions following `policy` (docs/method.md §1.2). Each episode's
/// environment stream is seeded from `rng`, and the actions are drawn from `rng` too, so the data
/// set is a pure function of the stream. `with_rewards = false` gives a reward-free set. Stops at
/// the first fault [`run_episode`] finds.
pub fn collect<E: Environment>(
    env: &mut E,
    policy: &Policy<E::State>,
    episodes: usize,
    steps: usize,
    with_rewards: bool,
    rng: &mut impl Rng,
) -> Result<Dataset<E::State>, DataFault> {
    let episodes = (0..episodes)
        .map(|e| run_episode(env, policy, steps, with_rewards, rng).map_err(|f| DataFault { episode: e + 1, ..f }))
        .collect::<Result<_, _>>()?;
    Ok(Dataset { episodes, behaviour: policy.clone() })
}

/// Runs one episode of at most `steps` decisions (it ends early only at a terminal state). A
/// policy with a basis sees only states its basis accepts, its probabilities must be a
/// distribution at every state ([`Policy::checked_sample`]), and every reward must be finite: the
/// first fault comes back (episode 1, its 1-based step) instead of the episode.
pub fn run_episode<E: Environment>(
    env: &mut E,
    policy: &Policy<E::State>,
    steps: usize,
    with_rewards: bool,
    rng: &mut impl Rng,
) -> Result<Episode<E::State>, DataFault> {
    let basis = policy.basis();
    let check = |state: &E::State, step: usize| match basis {
        Some(b) => b.check_state(state).map_err(|fault| DataFault { episode: 1, step, fault }),
        None => Ok(()),
    };
    let mut state = env.reset(rng.next_u64(), with_rewards);
    let mut states = Vec::with_capacity(steps + 1);
    let mut actions = Vec::with_capacity(steps);
    let mut rewards = Vec::with_capacity(if with_rewards { steps } else { 0 });
    let mut terminated = false;
    for n in 0..steps {
        check(&state, n + 1)?;
        let action =
            policy.checked_sample(&state, rng).map_err(|fault| DataFault { episode: 1, step: n + 1, fault })?;
        let step = env.step(action);
        states.push(std::mem::replace(&mut state, step.state));
        actions.push(action);
        if with_rewards {
            rewards.push(step.reward);
        }
        if step.terminated {
            terminated = true;
            break;
        }
    }
    check(&state, states.len() + 1)?;
    states.push(state);
    let rewards = with_rewards.then(|| {
        env.settle_rewards(&mut rewards);
        rewards
    });
    if let Some((n, &r)) = rewards.iter().flatten().enumerate().find(|(_, r)| !r.is_finite()) {
        return Err(DataFault { episode: 1, step: n + 1, fault: Fault::NonFiniteReward(r) });
    }
    Ok(Episode { states, actions, rewards, terminated })
}
