//! The empirical ψ̂ with next-state averaging (docs/method.md §1.3):
//! `ψ̂(s,a;D) = φ(s,a) − γ · (1/|D(s,a)|) Σ_{s'∈D(s,a)} Σ_{a'} π(a'|s') φ(s',a')`,
//! where D(s,a) pools every transition of every given data set that starts at exactly (s, a), and
//! the inner expectation uses the current evaluation policy π. Without pooling
//! ([`Pooling::None`]), each transition's row uses its own successor alone.

use std::collections::HashMap;

use nalgebra::DMatrix;

use super::basis::Basis;
use super::dataset::Dataset;
use super::environment::State;
use super::policy::Policy;

/// `E_{π(a'|s')}[φ(s', a')] = Σ_{a'} π(a'|s') φ(s', a')`, written into `out` (length B).
pub fn expected_features<S>(basis: &dyn Basis<S>, pi: &Policy<S>, s: &S, out: &mut [f64]) {
    let mut buffer = [0.0; super::environment::MAX_ACTIONS];
    let probs = &mut buffer[..pi.num_actions()];
    pi.probs(s, probs);
    basis.expected_features(s, probs, out);
}

/// How ψ̂ groups transitions (docs/method.md §1.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pooling {
    /// D(s, a): every transition that starts at exactly (s, a) (the paper's ψ̂).
    Exact,
    /// Each transition alone: its row of the design uses its own successor only.
    None,
}

/// The pooled next-state averages that define ψ̂ on a pool of data sets. A transition into a
/// terminal state has no future: its next-state features are zero.
pub struct PsiHat<'b, S: State> {
    basis: &'b dyn Basis<S>,
    gamma: f64,
    /// (key(s), a) → mean over D(s,a) of E_π[φ(s', ·)].
    next_mean: HashMap<(S::Key, usize), Vec<f64>>,
    /// With [`Pooling::None`], the evaluation policy the design rows take their successors' E_π
    /// under (the pool is kept for [`PsiHat::psi`]).
    unpooled: Option<Policy<S>>,
}

impl<'b, S: State> PsiHat<'b, S> {
    /// Pools every transition of `sets` under the evaluation policy `pi` (docs/method.md §1.3);
    /// with [`Pooling::None`], [`PsiHat::design_matrix`] uses each transition's own successor.
    pub fn pool(basis: &'b dyn Basis<S>, gamma: f64, pi: &Policy<S>, sets: &[&Dataset<S>], pooling: Pooling) -> Self {
        let b = basis.len();
        let mut sums: HashMap<(S::Key, usize), (Vec<f64>, usize)> = HashMap::new();
        let mut next = vec![0.0; b];
        for set in sets {
            for (s, a, s_next, terminal) in set.samples() {
                if terminal {
                    next.fill(0.0);
                } else {
                    expected_features(basis, pi, s_next, &mut next);
                }
                let (sum, count) = sums.entry((s.key(), a)).or_insert_with(|| (vec![0.0; b], 0));
                sum.iter_mut().zip(&next).for_each(|(acc, x)| *acc += x);
                *count += 1;
            }
        }
        let next_mean = sums
            .into_iter()
            .map(|(k, (mut sum, count))| {
                let inv = 1.0 / count as f64;
                sum.iter_mut().for_each(|x| *x *= inv);
                (k, sum)
            })
            .collect();
        let unpooled = (pooling == Pooling::None).then(|| pi.clone());
        Self { basis, gamma, next_mean, unpooled }
    }

    /// True when (s, a) occurs in the pool.
    pub fn contains(&self, s: &S, a: usize) -> bool {
        self.next_mean.contains_key(&(s.key(), a))
    }

    /// The pooled ψ̂(s, a) written into `out`; `None` when (s, a) never occurs in the pool.
    pub fn psi(&self, s: &S, a: usize, out: &mut [f64]) -> Option<()> {
        let mean = self.next_mean.get(&(s.key(), a))?;
        self.basis.features(s, a, out);
        out.iter_mut().zip(mean).for_each(|(o, m)| *o -= self.gamma * m);
        Some(())
    }

    /// The design matrix X: one row ψ̂(s, a) per transition of `set` (every transition of `set` must
    /// be in the pool); without pooling, the row of its own successor.
    pub fn design_matrix(&self, set: &Dataset<S>) -> DMatrix<f64> {
        let b = self.basis.len();
        let n = set.transitions();
        let mut x = DMatrix::zeros(n, b);
        let mut row = vec![0.0; b];
        let mut next = vec![0.0; b];
        for (i, (s, a, s_next, terminal)) in set.samples().enumerate() {
            match &self.unpooled {
                None => self.psi(s, a, &mut row).expect("every transition of a pooled data set is in the pool"),
                Some(pi) => {
                    self.basis.features(s, a, &mut row);
                    if !terminal {
                        expected_features(self.basis, pi, s_next, &mut next);
                        row.iter_mut().zip(&next).for_each(|(o, m)| *o -= self.gamma * m);
                    }
                }
            }
            for (j, v) in row.iter().enumerate() {
                x[(i, j)] = *v;
            }
        }
        x
    }
}

/// The LSTD-Q inputs of `set` (docs/method.md §1.4): rows φ(s, a) and rows E_π[φ(s', ·)], unpooled.
pub fn feature_matrices<S>(basis: &dyn Basis<S>, pi: &Policy<S>, set: &Dataset<S>) -> (DMatrix<f64>, DMatrix<f64>) {
    let b = basis.len();
    let n = set.transitions();
    let mut phi = DMatrix::zeros(n, b);
    let mut next = DMatrix::zeros(n, b);
    let mut row = vec![0.0; b];
    for (i, (s, a, s_next, terminal)) in set.samples().enumerate() {
        basis.features(s, a, &mut row);
        phi.row_mut(i).copy_from_slice(&row);
        if !terminal {
            expected_features(basis, pi, s_next, &mut row);
            next.row_mut(i).copy_from_slice(&row);
        }
    }
    (phi, next)
}
