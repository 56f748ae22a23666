//! Basis functions φ(s, a) of the linear model Q̂(s, a; θ) = θᵀφ(s, a) (SPEC §1.1, §2, §3).
//!
//! The paper's basis for both experiments is a set of Gaussian radial basis functions times action
//! indicators, plus one constant per action. Feature `|A|·i + a` is the i-th Gaussian for action a
//! and feature `|A|·C + a` the constant for action a (C centres): with two actions this is SPEC's
//! 1-based `b = 2(i−1)+j`.

use thiserror::Error;

/// A fixed feature map φ(s, a) ∈ ℝᴮ.
pub trait Basis<S>: Send + Sync {
    /// B, the number of basis functions.
    fn len(&self) -> usize;
    /// |A|, the number of actions the features are indicator-coded for.
    fn num_actions(&self) -> usize;
    /// Writes φ(s, a) into `out` (length B; every entry is written).
    fn features(&self, s: &S, a: usize, out: &mut [f64]);
    /// θᵀφ(s, a), without materialising φ.
    fn dot(&self, s: &S, a: usize, theta: &[f64]) -> f64;
    /// Q̂(s, a) = θᵀφ(s, a) for every action a, written into `q` (length |A|).
    fn q_values(&self, s: &S, theta: &[f64], q: &mut [f64]) {
        for (a, qa) in q.iter_mut().enumerate() {
            *qa = self.dot(s, a, theta);
        }
    }
    /// `Σ_a p(a) φ(s, a)` for action probabilities `p` (length |A|), written into `out`.
    fn expected_features(&self, s: &S, p: &[f64], out: &mut [f64]) {
        let mut phi = vec![0.0; self.len()];
        out.fill(0.0);
        for (a, pa) in p.iter().enumerate() {
            if *pa != 0.0 {
                self.features(s, a, &mut phi);
                out.iter_mut().zip(&phi).for_each(|(o, f)| *o += pa * f);
            }
        }
    }
}

/// Invalid basis parameters.
#[derive(Debug, Error, PartialEq)]
pub enum BasisError {
    #[error("basis width sigma = {0} must be finite and > 0")]
    Sigma(f64),
    #[error("basis needs at least one centre and one action (got {centres} centres, {actions} actions)")]
    Empty { centres: usize, actions: usize },
    #[error("basis centre {index} has dimension {got}, expected {expected}")]
    Dimension { index: usize, got: usize, expected: usize },
}

/// Gaussian RBFs `exp(−‖s − cᵢ‖²/(2σ²))` times action indicators, plus per-action constants, for
/// states of any dimension (SPEC §2 for the chain walk, §3 for batting).
#[derive(Clone, Debug, PartialEq)]
pub struct GaussianBasis {
    centres: Vec<Vec<f64>>,
    inv_two_sigma_sq: f64,
    num_actions: usize,
}

impl GaussianBasis {
    /// A basis with explicit centres, common width σ and |A| actions.
    pub fn new(centres: Vec<Vec<f64>>, sigma: f64, num_actions: usize) -> Result<Self, BasisError> {
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(BasisError::Sigma(sigma));
        }
        if centres.is_empty() || num_actions == 0 {
            return Err(BasisError::Empty { centres: centres.len(), actions: num_actions });
        }
        let dim = centres[0].len();
        if let Some((index, c)) = centres.iter().enumerate().find(|(_, c)| c.len() != dim) {
            return Err(BasisError::Dimension { index, got: c.len(), expected: dim });
        }
        Ok(Self { centres, inv_two_sigma_sq: 1.0 / (2.0 * sigma * sigma), num_actions })
    }

    /// Centres on the cartesian grid of `axes` (the first axis is the first state coordinate; the
    /// last coordinate varies fastest, as SPEC §3 orders the batting centres).
    pub fn grid(axes: &[Vec<f64>], sigma: f64, num_actions: usize) -> Result<Self, BasisError> {
        let mut centres: Vec<Vec<f64>> = vec![Vec::new()];
        for axis in axes {
            centres = centres
                .into_iter()
                .flat_map(|prefix| {
                    axis.iter().map(move |&x| {
                        let mut c = prefix.clone();
                        c.push(x);
                        c
                    })
                })
                .collect();
        }
        Self::new(centres, sigma, num_actions)
    }

    /// The number of Gaussian centres C.
    pub fn num_centres(&self) -> usize {
        self.centres.len()
    }

    /// φ(s, a) for a state given as a coordinate slice.
    pub fn eval(&self, s: &[f64], a: usize, out: &mut [f64]) {
        debug_assert!(a < self.num_actions);
        out.fill(0.0);
        let na = self.num_actions;
        for (i, c) in self.centres.iter().enumerate() {
            let d2: f64 = c.iter().zip(s).map(|(ci, si)| (si - ci) * (si - ci)).sum();
            out[na * i + a] = (-d2 * self.inv_two_sigma_sq).exp();
        }
        out[na * self.centres.len() + a] = 1.0;
    }

    /// The Gaussians `exp(−‖s − cᵢ‖²/(2σ²))` of state `s`, one per centre (shared by all actions).
    fn gaussians<'o>(&self, s: &[f64], out: &'o mut [f64; MAX_CENTRES_ON_STACK]) -> &'o [f64] {
        let g = &mut out[..self.centres.len()];
        for (gi, c) in g.iter_mut().zip(&self.centres) {
            let d2: f64 = c.iter().zip(s).map(|(ci, si)| (si - ci) * (si - ci)).sum();
            *gi = (-d2 * self.inv_two_sigma_sq).exp();
        }
        g
    }

    /// θᵀφ(s, a) for a state given as a coordinate slice.
    pub fn dot_slice(&self, s: &[f64], a: usize, theta: &[f64]) -> f64 {
        let na = self.num_actions;
        let gaussians: f64 = self
            .centres
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let d2: f64 = c.iter().zip(s).map(|(ci, si)| (si - ci) * (si - ci)).sum();
                theta[na * i + a] * (-d2 * self.inv_two_sigma_sq).exp()
            })
            .sum();
        gaussians + theta[na * self.centres.len() + a]
    }
}

/// Bases with at most this many centres evaluate all actions from one pass over the Gaussians.
const MAX_CENTRES_ON_STACK: usize = 256;

impl<S: AsRef<[f64]>> Basis<S> for GaussianBasis {
    fn len(&self) -> usize {
        self.num_actions * (self.centres.len() + 1)
    }
    fn num_actions(&self) -> usize {
        self.num_actions
    }
    fn features(&self, s: &S, a: usize, out: &mut [f64]) {
        self.eval(s.as_ref(), a, out);
    }
    fn dot(&self, s: &S, a: usize, theta: &[f64]) -> f64 {
        self.dot_slice(s.as_ref(), a, theta)
    }
    fn q_values(&self, s: &S, theta: &[f64], q: &mut [f64]) {
        if self.centres.len() > MAX_CENTRES_ON_STACK {
            q.iter_mut().enumerate().for_each(|(a, qa)| *qa = self.dot_slice(s.as_ref(), a, theta));
            return;
        }
        let mut buffer = [0.0; MAX_CENTRES_ON_STACK];
        let g = self.gaussians(s.as_ref(), &mut buffer);
        let na = self.num_actions;
        for (a, qa) in q.iter_mut().enumerate() {
            let gaussians: f64 = g.iter().enumerate().map(|(i, gi)| theta[na * i + a] * gi).sum();
            *qa = gaussians + theta[na * g.len() + a];
        }
    }
    fn expected_features(&self, s: &S, p: &[f64], out: &mut [f64]) {
        if self.centres.len() > MAX_CENTRES_ON_STACK {
            out.fill(0.0);
            let mut phi = vec![0.0; out.len()];
            for (a, pa) in p.iter().enumerate() {
                self.eval(s.as_ref(), a, &mut phi);
                out.iter_mut().zip(&phi).for_each(|(o, f)| *o += pa * f);
            }
            return;
        }
        let mut buffer = [0.0; MAX_CENTRES_ON_STACK];
        let g = self.gaussians(s.as_ref(), &mut buffer);
        let na = self.num_actions;
        for (i, gi) in g.iter().enumerate() {
            for (a, pa) in p.iter().enumerate() {
                out[na * i + a] = pa * gi;
            }
        }
        out[na * g.len()..].copy_from_slice(p);
    }
}
