//! The 10-state chain walk of the paper's §3–4 and Figure 1 (docs/chain-walk.md §2), with its exact tools: the
//! transition tensor, the expected reward, state–action visitation, exact Q^π, exact expected
//! performance and the exact true generalisation error G of a fitted θ̂.

use std::sync::Arc;

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::learning::basis::{Basis, GaussianBasis};
use crate::learning::environment::{Environment, State, Step};
use crate::learning::policy::Policy;
use crate::learning::psi::PsiHat;
use crate::learning::rng::{episode_stream, Stream};

/// Number of states; states are 0-based indices here (the paper's state `s` is `index + 1`).
pub const NUM_STATES: usize = 10;
/// Actions: `L` = 0, `R` = 1.
pub const NUM_ACTIONS: usize = 2;
/// Action L (move towards state 1).
pub const LEFT: usize = 0;
/// Action R (move towards state 10).
pub const RIGHT: usize = 1;

/// A chain-walk state: the 0-based index of the paper's state `index + 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ChainState(pub usize);

impl State for ChainState {
    type Key = usize;
    fn key(&self) -> usize {
        self.0
    }
}

/// Where a failed move goes (docs/chain-walk.md §2, a choice).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FailedMove {
    /// One step the opposite way (the default).
    Opposite,
    /// Stay in place.
    Stay,
}

/// Which ψ the true generalisation error G uses (docs/chain-walk.md §2.1, a choice).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrueErrorPsi {
    /// ψ̂(s,a;D) of the training pool where (s, a) occurs in D, the exact ψ elsewhere (default).
    Empirical,
    /// The exact ψ everywhere.
    Exact,
}

/// The chain walk's dynamics and reward: `P_T(s'|s,a)` and `R(s,a,s') = 0.3·(7 − |s' − 7|)`.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainModel {
    /// `P_T[s][a][s']`.
    pub transition: Vec<[[f64; NUM_STATES]; NUM_ACTIONS]>,
    /// `R̄(s, a) = E_{P_T(s'|s,a)} R(s, a, s')`.
    pub expected_reward: Vec<[f64; NUM_ACTIONS]>,
}

/// `R(s, a, s')` for the 0-based next state (docs/chain-walk.md §2, a choice: the reward depends on s').
pub fn reward(next: usize) -> f64 {
    0.3 * (7.0 - ((next as f64 + 1.0) - 7.0).abs())
}

impl ChainModel {
    /// The model with intended-move probability `success` and failed moves as `failed`.
    pub fn new(success: f64, failed: FailedMove) -> Self {
        let last = NUM_STATES - 1;
        let mut transition = vec![[[0.0; NUM_STATES]; NUM_ACTIONS]; NUM_STATES];
        for (s, rows) in transition.iter_mut().enumerate() {
            let left = s.saturating_sub(1);
            let right = (s + 1).min(last);
            for (a, row) in rows.iter_mut().enumerate() {
                let (intended, opposite) = if a == LEFT { (left, right) } else { (right, left) };
                row[intended] += success;
                row[if failed == FailedMove::Opposite { opposite } else { s }] += 1.0 - success;
            }
        }
        let expected_reward = transition
            .iter()
            .map(|rows| rows.map(|row| row.iter().enumerate().map(|(s2, p)| p * reward(s2)).sum()))
            .collect();
        Self { transition, expected_reward }
    }

    /// The model of a user's `success` (in [0, 1]) and `failed_move` (`opposite` or `stay`),
    /// checked as `chain fig4` checks them.
    pub fn checked(success: f64, failed_move: &str) -> Result<Self, crate::learning::params::InvalidParameter> {
        crate::learning::params::in_range("success", success, 0.0, 1.0)?;
        Ok(Self::new(success, crate::learning::params::parse_variant("failed_move", failed_move)?))
    }

    /// The paper's chain walk (success 0.9, failed moves go the opposite way).
    pub fn paper() -> Self {
        Self::new(0.9, FailedMove::Opposite)
    }

    /// π(·|s) for every state, as a table.
    pub fn policy_table(pi: &Policy<ChainState>) -> Vec<[f64; NUM_ACTIONS]> {
        (0..NUM_STATES)
            .map(|s| {
                let mut p = [0.0; NUM_ACTIONS];
                pi.probs(&ChainState(s), &mut p);
                p
            })
            .collect()
    }

    /// π as a table policy: the same probabilities, looked up instead of recomputed (for long
    /// test runs).
    pub fn tabulated(pi: &Policy<ChainState>) -> Policy<ChainState> {
        let table = Self::policy_table(pi);
        Policy::Fixed {
            probs: Arc::new(move |s: &ChainState, out: &mut [f64]| out.copy_from_slice(&table[s.0])),
            num_actions: NUM_ACTIONS,
        }
    }

    /// The state–action distributions p₁..p_N of N steps following π from the uniform P_I:
    /// `p₁ = P_I·π`, `p_{n+1}(s',a') = Σ p_n(s,a) P_T(s'|s,a) π(a'|s')` (docs/chain-walk.md §2.1).
    pub fn visitation(&self, pi: &Policy<ChainState>, steps: usize) -> Vec<Vec<[f64; NUM_ACTIONS]>> {
        let table = Self::policy_table(pi);
        let mut p: Vec<[f64; NUM_ACTIONS]> = table.iter().map(|pa| pa.map(|x| x / NUM_STATES as f64)).collect();
        let mut all = Vec::with_capacity(steps);
        for _ in 0..steps {
            let mut next_state = [0.0; NUM_STATES];
            for (s, pa) in p.iter().enumerate() {
                for (a, &mass) in pa.iter().enumerate() {
                    for (s2, &pt) in self.transition[s][a].iter().enumerate() {
                        next_state[s2] += mass * pt;
                    }
                }
            }
            let next = table.iter().zip(next_state).map(|(pa, m)| pa.map(|x| x * m)).collect();
            all.push(std::mem::replace(&mut p, next));
        }
        all
    }

    /// The exact expected performance `Σ_{n=1}^{N} γ^{n−1} E[r_n]` of following π for N steps
    /// from the uniform start (docs/chain-walk.md §2.2).
    pub fn expected_performance(&self, pi: &Policy<ChainState>, steps: usize, gamma: f64) -> f64 {
        self.visitation(pi, steps).iter().enumerate().map(|(n, p)| gamma.powi(n as i32) * self.expected_value(p)).sum()
    }

    fn expected_value(&self, p: &[[f64; NUM_ACTIONS]]) -> f64 {
        p.iter().zip(&self.expected_reward).map(|(pa, ra)| pa[0] * ra[0] + pa[1] * ra[1]).sum()
    }

    /// Exact Q^π: the solution of the Bellman equation `Q = R̄ + γ P^π Q` (docs/chain-walk.md §2).
    pub fn exact_q(&self, pi: &Policy<ChainState>, gamma: f64) -> Vec<[f64; NUM_ACTIONS]> {
        let table = Self::policy_table(pi);
        let n = NUM_STATES * NUM_ACTIONS;
        let mut a = nalgebra::DMatrix::<f64>::identity(n, n);
        let mut b = nalgebra::DVector::<f64>::zeros(n);
        for s in 0..NUM_STATES {
            for act in 0..NUM_ACTIONS {
                let row = s * NUM_ACTIONS + act;
                b[row] = self.expected_reward[s][act];
                for s2 in 0..NUM_STATES {
                    for a2 in 0..NUM_ACTIONS {
                        a[(row, s2 * NUM_ACTIONS + a2)] -= gamma * self.transition[s][act][s2] * table[s2][a2];
                    }
                }
            }
        }
        let q = a.lu().solve(&b).expect("I − γP^π is invertible for γ < 1");
        (0..NUM_STATES).map(|s| [q[s * NUM_ACTIONS], q[s * NUM_ACTIONS + 1]]).collect()
    }

    /// The exact ψ(s, a) = φ(s, a) − γ E_{P_T} E_π φ(s', a') (docs/method.md §1.3, docs/chain-walk.md §2.1).
    pub fn exact_psi(&self, basis: &ChainBasis, pi: &Policy<ChainState>, gamma: f64, s: usize, a: usize) -> Vec<f64> {
        let mut psi = vec![0.0; basis.len()];
        basis.features(&ChainState(s), a, &mut psi);
        let mut next = vec![0.0; basis.len()];
        for (s2, &pt) in self.transition[s][a].iter().enumerate() {
            if pt != 0.0 {
                crate::learning::psi::expected_features(basis, pi, &ChainState(s2), &mut next);
                psi.iter_mut().zip(&next).for_each(|(x, f)| *x -= gamma * pt * f);
            }
        }
        psi
    }

    /// The exact true generalisation error of a fitted θ̂ (docs/chain-walk.md §2.1, a choice):
    /// `G = (1/N) Σ_n Σ_{s,a} p_n(s,a) (θ̂ᵀψ(s,a) − R̄(s,a))²`. With [`TrueErrorPsi::Empirical`]
    /// (the default) ψ is ψ̂(s,a;D) of the training pool, and the exact ψ where (s, a) never
    /// occurs in D; with [`TrueErrorPsi::Exact`] it is the exact ψ everywhere (the paper's G(θ)).
    #[allow(clippy::too_many_arguments)]
    pub fn true_generalization_error(
        &self,
        basis: &ChainBasis,
        pi: &Policy<ChainState>,
        gamma: f64,
        psi_hat: &PsiHat<'_, ChainState>,
        psi_source: TrueErrorPsi,
        theta: &[f64],
        steps: usize,
    ) -> f64 {
        let d = self.mean_visitation(pi, steps);
        let mut psi = vec![0.0; basis.len()];
        let mut g = 0.0;
        for (s, da) in d.iter().enumerate() {
            for (a, &mass) in da.iter().enumerate() {
                let empirical =
                    psi_source == TrueErrorPsi::Empirical && psi_hat.psi(&ChainState(s), a, &mut psi).is_some();
                if !empirical {
                    psi = self.exact_psi(basis, pi, gamma, s, a);
                }
                let residual: f64 = psi.iter().zip(theta).map(|(p, t)| p * t).sum::<f64>() - self.expected_reward[s][a];
                g += mass * residual * residual;
            }
        }
        g
    }

    /// The mean visitation `d = (1/N) Σ_n p_n` of N steps following π.
    pub fn mean_visitation(&self, pi: &Policy<ChainState>, steps: usize) -> Vec<[f64; NUM_ACTIONS]> {
        let mut d = vec![[0.0; NUM_ACTIONS]; NUM_STATES];
        for p in self.visitation(pi, steps) {
            for (acc, pa) in d.iter_mut().zip(p) {
                acc[0] += pa[0] / steps as f64;
                acc[1] += pa[1] / steps as f64;
            }
        }
        d
    }

    /// The weighted projection of the exact solution:
    /// `θ* = argmin_θ Σ d(s,a) (θᵀψ(s,a) − R̄(s,a))²` with the exact ψ and π's mean visitation d,
    /// the limit of θ̂ for unlimited data (λ = 0), and the model error `C` it leaves: the part of
    /// G no amount of data removes. A policy whose visitation or ψ is not finite is a
    /// [`NumericalFault`](crate::learning::error::NumericalFault).
    pub fn projection(
        &self,
        basis: &ChainBasis,
        pi: &Policy<ChainState>,
        gamma: f64,
        steps: usize,
    ) -> Result<(Vec<f64>, f64), crate::learning::error::NumericalFault> {
        let d = self.mean_visitation(pi, steps);
        let rows = NUM_STATES * NUM_ACTIONS;
        let mut x = nalgebra::DMatrix::<f64>::zeros(rows, basis.len());
        let mut w = Vec::with_capacity(rows);
        let mut r = Vec::with_capacity(rows);
        for (s, visits) in d.iter().enumerate() {
            for (a, &visit) in visits.iter().enumerate() {
                let psi = self.exact_psi(basis, pi, gamma, s, a);
                x.row_mut(s * NUM_ACTIONS + a).copy_from_slice(&psi);
                w.push(visit);
                r.push(self.expected_reward[s][a]);
            }
        }
        let block = crate::learning::least_squares::WeightedBlock::new(x.clone(), w.clone());
        let theta = crate::learning::least_squares::iw_least_squares(
            &[&block],
            &r,
            crate::learning::least_squares::Regularisation::ridge(0.0),
        )?
        .theta;
        let c = (0..rows)
            .map(|i| {
                let residual: f64 = x.row(i).iter().zip(&theta).map(|(p, t)| p * t).sum::<f64>() - r[i];
                w[i] * residual * residual
            })
            .sum();
        Ok((theta, c))
    }

    /// The model error C of [`ChainModel::projection`].
    pub fn model_error(
        &self,
        basis: &ChainBasis,
        pi: &Policy<ChainState>,
        gamma: f64,
        steps: usize,
    ) -> Result<f64, crate::learning::error::NumericalFault> {
        Ok(self.projection(basis, pi, gamma, steps)?.1)
    }
}

/// The chain walk's 12 basis functions (docs/chain-walk.md §2): Gaussians with centres 1, 3, 5, 7, 9 and σ = 3
/// times action indicators, plus one constant per action, tabulated over the ten states.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainBasis {
    table: Vec<[Vec<f64>; NUM_ACTIONS]>,
}

impl ChainBasis {
    /// The paper's basis.
    pub fn paper() -> Self {
        Self::from_gaussian(
            &GaussianBasis::new(vec![vec![1.0], vec![3.0], vec![5.0], vec![7.0], vec![9.0]], 3.0, NUM_ACTIONS)
                .expect("the paper's chain basis is valid"),
        )
    }

    /// Tabulates a Gaussian basis over the paper's 1-based state coordinates.
    pub fn from_gaussian(basis: &GaussianBasis) -> Self {
        let b = Basis::<[f64; 1]>::len(basis);
        let table = (0..NUM_STATES)
            .map(|s| {
                std::array::from_fn(|a| {
                    let mut phi = vec![0.0; b];
                    basis.eval(&[s as f64 + 1.0], a, &mut phi);
                    phi
                })
            })
            .collect();
        Self { table }
    }
}

impl Basis<ChainState> for ChainBasis {
    fn len(&self) -> usize {
        self.table[0][0].len()
    }
    fn num_actions(&self) -> usize {
        NUM_ACTIONS
    }
    fn check_state(&self, s: &ChainState) -> Result<(), crate::learning::error::Fault> {
        match s.0 < self.table.len() {
            true => Ok(()),
            false => Err(crate::learning::error::Fault::StateOutside { index: s.0, states: self.table.len() }),
        }
    }
    fn features(&self, s: &ChainState, a: usize, out: &mut [f64]) {
        out.copy_from_slice(&self.table[s.0][a]);
    }
    fn dot(&self, s: &ChainState, a: usize, theta: &[f64]) -> f64 {
        self.table[s.0][a].iter().zip(theta).map(|(p, t)| p * t).sum()
    }
}

/// The chain walk as an environment: uniform start, the model's transitions, its own stream.
pub struct ChainWalk {
    model: Arc<ChainModel>,
    state: usize,
    rng: Stream,
}

impl ChainWalk {
    /// A chain walk following `model`.
    pub fn new(model: Arc<ChainModel>) -> Self {
        Self { model, state: 0, rng: episode_stream(0) }
    }

    /// [`Environment::step`] for a caller outside the learning core: an action other than L (0)
    /// or R (1) is refused instead of a panic.
    pub fn checked_step(
        &mut self,
        action: usize,
    ) -> Result<Step<ChainState>, crate::learning::params::InvalidParameter> {
        if action >= NUM_ACTIONS {
            return Err(crate::learning::params::invalid("action", action, "0 (L) or 1 (R)"));
        }
        Ok(self.step(action))
    }
}

impl Environment for ChainWalk {
    type State = ChainState;

    fn num_actions(&self) -> usize {
        NUM_ACTIONS
    }

    fn reset(&mut self, seed: u64, _observe_rewards: bool) -> ChainState {
        self.rng = episode_stream(seed);
        self.state = self.rng.random_range(0..NUM_STATES);
        ChainState(self.state)
    }

    fn step(&mut self, action: usize) -> Step<ChainState> {
        let row = &self.model.transition[self.state][action];
        let u: f64 = self.rng.random();
        let mut acc = 0.0;
        let mut next = NUM_STATES - 1;
        for (s2, &p) in row.iter().enumerate() {
            acc += p;
            if u < acc {
                next = s2;
                break;
            }
        }
        self.state = next;
        Step { state: ChainState(next), reward: reward(next), terminated: false }
    }
}

/// Parses a base policy such as `RRRLLLRRRR` (letter i = action at state i) into a greedy rule.
pub fn parse_base_policy(letters: &str) -> Result<Vec<usize>, crate::learning::params::InvalidParameter> {
    let refused =
        || crate::learning::params::invalid("base_policies", letters, &format!("{NUM_STATES} letters L or R"));
    if letters.chars().count() != NUM_STATES {
        return Err(refused());
    }
    letters
        .chars()
        .map(|c| match c {
            'L' | 'l' => Ok(LEFT),
            'R' | 'r' => Ok(RIGHT),
            _ => Err(refused()),
        })
        .collect()
}
