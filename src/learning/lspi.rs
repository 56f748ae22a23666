//! Least-squares policy iteration, LSPI (Lagoudakis & Parr 2003; docs/pendulum.md §1): the method
//! this crate's sample-reuse policy iteration extends, with neither importance weights nor active
//! sampling. On one fixed batch of transitions from any source, LSTD-Q
//! ([`crate::learning::least_squares::lstd_q`]) evaluates the greedy policy of the current θ;
//! the loop repeats until θ moves by less than a tolerance (Euclidean norm) or an iteration cap
//! is reached. It starts from θ = 0, whose greedy policy takes the lowest action everywhere.

use nalgebra::DMatrix;

use crate::learning::basis::Basis;
use crate::learning::dataset::Episode;
use crate::learning::environment::{State, MAX_ACTIONS};
use crate::learning::error::{LearningError, Stage};
use crate::learning::least_squares::lstd_q;
use crate::learning::params::{invalid, InvalidParameter, MAX_COUNT};
use crate::learning::policy::argmax_lowest;

/// LSPI's parameters.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LspiParams {
    /// γ, in (0, 1).
    pub gamma: f64,
    /// The loop stops once ‖θ_{i+1} − θ_i‖₂ falls below this (> 0).
    pub tolerance: f64,
    /// At most this many policy evaluations (1 to [`MAX_COUNT`]).
    pub max_iterations: usize,
}

impl Default for LspiParams {
    /// Lagoudakis & Parr's pendulum: γ = 0.95; tolerance 1e-5 and at most 20 iterations \[choice\].
    fn default() -> Self {
        LspiParams { gamma: 0.95, tolerance: 1e-5, max_iterations: 20 }
    }
}

impl LspiParams {
    /// Checks every value's range, naming the first one outside it.
    pub fn check(&self) -> Result<(), InvalidParameter> {
        if !(self.gamma > 0.0 && self.gamma < 1.0) {
            return Err(invalid("gamma", self.gamma, "a number in (0, 1)"));
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(invalid("tolerance", self.tolerance, "a finite number > 0"));
        }
        if !(1..=MAX_COUNT).contains(&self.max_iterations) {
            return Err(invalid("max_iterations", self.max_iterations, &format!("an integer from 1 to {MAX_COUNT}")));
        }
        Ok(())
    }
}

/// What LSPI returns.
#[derive(Clone, Debug, PartialEq)]
pub struct LspiOutcome {
    /// The last θ.
    pub theta: Vec<f64>,
    /// Policy evaluations run.
    pub iterations: usize,
    /// θ moved by less than the tolerance at the last one.
    pub converged: bool,
}

/// The greedy action of θ at `s` (ties to the lowest action); for a basis of at most
/// [`MAX_ACTIONS`] actions and a θ of its length, which [`lspi`] checks.
pub(crate) fn greedy_action<S, B: Basis<S> + ?Sized>(basis: &B, theta: &[f64], s: &S) -> usize {
    let mut q = [0.0; MAX_ACTIONS];
    let q = &mut q[..basis.num_actions()];
    basis.q_values(s, theta, q);
    argmax_lowest(q)
}

/// LSPI on the rewarded `episodes` (every transition of every episode; the last state of a
/// terminated episode has no future). Refuses parameters out of range, a basis of more than
/// [`MAX_ACTIONS`] actions, a reward-free episode, an episode whose states, actions and rewards do
/// not line up, an action the basis does not have, a state it cannot evaluate (non-finite, or of
/// another dimension) and a batch without transitions, each named by its episode; non-finite
/// rewards and a system LSTD-Q cannot solve are numerical errors of the iteration.
pub fn lspi<S: State, B: Basis<S> + ?Sized>(
    basis: &B,
    episodes: &[Episode<S>],
    params: &LspiParams,
) -> Result<LspiOutcome, LearningError> {
    params.check()?;
    let actions = basis.num_actions();
    if actions > MAX_ACTIONS {
        return Err(invalid("basis", format!("{actions} actions"), &format!("at most {MAX_ACTIONS} actions")).into());
    }
    let b = basis.len();
    // (s, a, r, s' or None when s' is terminal), over the whole batch.
    let mut transitions: Vec<(&S, usize, f64, Option<&S>)> = Vec::new();
    for (e, episode) in episodes.iter().enumerate() {
        let refused = |what: String, allowed: &str| invalid("episodes", format!("episode {}: {what}", e + 1), allowed);
        let rewards = episode.rewards.as_ref().ok_or_else(|| refused("no rewards".into(), "rewarded episodes"))?;
        let (n, states) = (episode.len(), episode.states.len());
        if states != n + 1 || rewards.len() != n {
            let what = format!("{states} states, {n} actions and {} rewards", rewards.len());
            return Err(refused(what, "N + 1 states, N actions and N rewards").into());
        }
        if let Some(&a) = episode.actions.iter().find(|&&a| a >= actions) {
            return Err(refused(format!("action {a}"), &format!("actions 0..{actions} of the basis")).into());
        }
        if let Some(fault) = episode.states.iter().find_map(|s| basis.check_state(s).err()) {
            return Err(refused(fault.to_string(), "states the basis can evaluate").into());
        }
        for (n, (&a, &r)) in episode.actions.iter().zip(rewards).enumerate() {
            let last = n + 1 == episode.len();
            let next = (!(last && episode.terminated)).then(|| &episode.states[n + 1]);
            transitions.push((&episode.states[n], a, r, next));
        }
    }
    if transitions.is_empty() {
        return Err(invalid("episodes", "no transition", "at least one transition").into());
    }
    let mut phi = DMatrix::zeros(transitions.len(), b);
    let mut row = vec![0.0; b];
    for (i, (s, a, _, _)) in transitions.iter().enumerate() {
        basis.features(s, *a, &mut row);
        phi.row_mut(i).copy_from_slice(&row);
    }
    let rewards: Vec<f64> = transitions.iter().map(|t| t.2).collect();
    let weights = vec![1.0; transitions.len()];
    let mut theta = vec![0.0; b];
    for iteration in 1..=params.max_iterations {
        let mut next = DMatrix::zeros(transitions.len(), b);
        for (i, (_, _, _, s2)) in transitions.iter().enumerate() {
            if let Some(s2) = s2 {
                basis.features(s2, greedy_action(basis, &theta, *s2), &mut row);
                next.row_mut(i).copy_from_slice(&row);
            }
        }
        let fit = lstd_q(&phi, &next, &weights, &rewards, params.gamma, 0.0)
            .map_err(|fault| LearningError::Numerical { stage: Stage::Fit, iteration, fault })?;
        let moved = fit.theta.iter().zip(&theta).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt();
        theta = fit.theta;
        if moved < params.tolerance {
            return Ok(LspiOutcome { theta, iterations: iteration, converged: true });
        }
    }
    Ok(LspiOutcome { theta, iterations: params.max_iterations, converged: false })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::environments::chain_walk::ChainState;
    use crate::environments::inverted_pendulum::PoleState;
    use crate::learning::basis::{GaussianBasis, TabularBasis};

    fn episode(rewards: Option<Vec<f64>>) -> Episode<ChainState> {
        Episode { states: vec![ChainState(0), ChainState(1)], actions: vec![1], rewards, terminated: false }
    }

    #[test]
    fn a_reward_free_episode_an_empty_batch_and_parameters_out_of_range_are_refused() {
        let basis = TabularBasis::new(10, 2);
        let e = lspi(&basis, &[episode(None)], &LspiParams::default()).unwrap_err().to_string();
        assert!(e.contains("`episodes`") && e.contains("episode 1: no rewards"), "{e}");
        let e = lspi(&basis, &[] as &[Episode<ChainState>], &LspiParams::default()).unwrap_err().to_string();
        assert!(e.contains("no transition"), "{e}");
        let e = lspi(&basis, &[episode(Some(vec![1.0]))], &LspiParams { gamma: 1.0, ..LspiParams::default() });
        assert!(e.unwrap_err().to_string().contains("`gamma`: 1"));
        let e = lspi(&basis, &[episode(Some(vec![1.0]))], &LspiParams { max_iterations: 0, ..LspiParams::default() });
        assert!(e.unwrap_err().to_string().contains("`max_iterations`"));
    }

    #[test]
    fn episodes_that_do_not_line_up_or_that_the_basis_cannot_evaluate_are_refused_by_episode() {
        let tabular = TabularBasis::new(10, 2);
        let good = episode(Some(vec![1.0]));
        let short = Episode { rewards: Some(vec![]), ..good.clone() };
        let e = lspi(&tabular, &[good.clone(), short], &LspiParams::default()).unwrap_err().to_string();
        assert!(e.contains("episode 2: 2 states, 1 actions and 0 rewards"), "{e}");
        let foreign = Episode { actions: vec![2], ..good.clone() };
        let e = lspi(&tabular, &[foreign], &LspiParams::default()).unwrap_err().to_string();
        assert!(e.contains("episode 1: action 2") && e.contains("0..2"), "{e}");
        let outside = Episode { states: vec![ChainState(0), ChainState(10)], ..good };
        assert!(lspi(&tabular, &[outside], &LspiParams::default()).unwrap_err().to_string().contains("episode 1: "));
        // A Gaussian basis refuses a state of another dimension, and a NaN.
        let pole = |s: [f64; 2]| Episode {
            states: vec![PoleState(s), PoleState([0.0; 2])],
            actions: vec![0],
            rewards: Some(vec![0.0]),
            terminated: false,
        };
        let three = GaussianBasis::grid(&[vec![0.0], vec![0.0], vec![0.0]], 1.0, 3).unwrap();
        let e = lspi(&three, &[pole([0.0; 2])], &LspiParams::default()).unwrap_err().to_string();
        assert!(e.contains("episode 1: ") && e.contains('2') && e.contains('3'), "{e}");
        let two = GaussianBasis::grid(&[vec![0.0], vec![0.0]], 1.0, 3).unwrap();
        assert!(lspi(&two, &[pole([0.0; 2])], &LspiParams::default()).is_ok());
        let e = lspi(&two, &[pole([f64::NAN, 0.0])], &LspiParams::default()).unwrap_err().to_string();
        assert!(e.contains("episode 1: ") && e.contains("NaN"), "{e}");
        let basis = TabularBasis::new(10, MAX_ACTIONS + 1);
        let e = lspi(&basis, &[episode(Some(vec![1.0]))], &LspiParams::default()).unwrap_err().to_string();
        assert!(e.contains("`basis`") && e.contains("at most 16 actions"), "{e}");
    }

    #[test]
    fn on_a_two_state_loop_lspi_finds_the_rewarding_action_and_converges() {
        // State 0: action 1 pays 1 and stays, action 0 pays 0 and stays; both actions are sampled.
        let basis = TabularBasis::new(10, 2);
        let data: Vec<Episode<ChainState>> = (0..2)
            .map(|a| Episode {
                states: vec![ChainState(0), ChainState(0)],
                actions: vec![a],
                rewards: Some(vec![a as f64]),
                terminated: false,
            })
            .collect();
        let out = lspi(&basis, &data, &LspiParams { gamma: 0.5, ..LspiParams::default() }).unwrap();
        assert!(out.converged && out.iterations <= 3, "{out:?}");
        assert_eq!(greedy_action(&basis, &out.theta, &ChainState(0)), 1);
        // Q(0, 1) = 1 / (1 − γ) = 2, Q(0, 0) = γ · 2 = 1.
        let q = |a| out.theta[basis_index(a)];
        assert!((q(1) - 2.0).abs() < 1e-9 && (q(0) - 1.0).abs() < 1e-9, "{:?}", out.theta);
    }

    fn basis_index(a: usize) -> usize {
        let basis = TabularBasis::new(10, 2);
        let mut phi = vec![0.0; Basis::<ChainState>::len(&basis)];
        basis.features(&ChainState(0), a, &mut phi);
        phi.iter().position(|&x| x == 1.0).unwrap()
    }
}
