//! Sample-reuse policy evaluation (docs/method.md §1.4, §1.7): fit θ̂ of the current evaluation policy π on
//! every rewarded data set gathered so far, each set weighted against its own behaviour policy,
//! with ψ̂ pooled over all of them. Also IWCV for the flattening ν, and LSTD-Q.

use serde::{Deserialize, Serialize};

use super::basis::Basis;
use super::dataset::Dataset;
use super::environment::State;
use super::error::NumericalFault;
use super::least_squares::{iw_least_squares, lstd_q, Fit, Regularisation, WeightedBlock, DEFAULT_CUTOFF};
use super::params::{in_range, invalid, InvalidParameter};
use super::policy::Policy;
use super::psi::{feature_matrices, Pooling, PsiHat};
use super::weights::{effective_sample_size, flatten, ruled_weights, WeightRule};

/// The estimator of θ (docs/method.md §1.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Estimator {
    /// The paper's importance-weighted Bellman-residual regression on ψ̂ (default), ψ̂ pooling
    /// the transitions that start at exactly the same (s, a) (docs/method.md §1.3).
    Bellman,
    /// The same regression with ψ̂ of each transition from its own successor alone, no pooling
    /// (docs/method.md §1.3, a choice varied in docs/batting-study-archive.md §8).
    BellmanUnpooled,
    /// LSTD-Q's fixed point, for comparison.
    LstdQ,
}

impl Estimator {
    /// How ψ̂ groups transitions for this estimator (LSTD-Q does not use ψ̂).
    pub fn pooling(self) -> Pooling {
        match self {
            Estimator::BellmanUnpooled => Pooling::None,
            Estimator::Bellman | Estimator::LstdQ => Pooling::Exact,
        }
    }
}

/// The flattening parameter ν of the importance weights (docs/method.md §1.4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Nu {
    /// A fixed ν ∈ [0, 1] (default 1, the literal paper).
    Fixed(f64),
    /// Chosen by importance-weighted cross-validation on the grid {0, 0.1, …, 1}.
    Iwcv(IwcvTag),
}

/// The spelling `"iwcv"` of [`Nu::Iwcv`] in configuration files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IwcvTag {
    /// Importance-weighted cross-validation.
    Iwcv,
}

impl std::str::FromStr for Estimator {
    type Err = super::params::InvalidParameter;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        super::params::parse_variant("estimator", s)
    }
}

impl std::str::FromStr for Nu {
    type Err = super::params::InvalidParameter;
    /// A number (checked later against [0, 1]) or `iwcv`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim() {
            "iwcv" => Ok(Nu::Iwcv(IwcvTag::Iwcv)),
            t => t
                .parse::<f64>()
                .map(Nu::Fixed)
                .map_err(|_| super::params::invalid("nu", s, "a number in [0, 1], or iwcv")),
        }
    }
}

/// Folds of the importance-weighted cross-validation for ν (over episodes).
pub const IWCV_FOLDS: usize = 5;

/// The fitting parameters shared by evaluation and the criterion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitParams {
    /// γ.
    pub gamma: f64,
    /// Ridge λ on the per-sample objective.
    pub ridge: f64,
    /// The multiple of the minimum-norm path's default singular-value cut-off (1 by default).
    pub cutoff: f64,
    /// Flattening ν.
    pub nu: Nu,
    /// The estimator.
    pub estimator: Estimator,
    /// What is done to the per-decision weights before ν (the paper's weights unchanged by default).
    pub weights: WeightRule,
}

impl FitParams {
    /// The paper's fit with discount `gamma`: the Bellman-residual estimator with no ridge
    /// (λ = 0, minimum-norm least squares) and unflattened weights (ν = 1) (docs/method.md §1.4).
    pub fn paper(gamma: f64) -> Self {
        FitParams {
            gamma,
            ridge: 0.0,
            cutoff: DEFAULT_CUTOFF,
            nu: Nu::Fixed(1.0),
            estimator: Estimator::Bellman,
            weights: WeightRule::PerDecision,
        }
    }

    /// The ridge and cut-off the least squares take.
    pub fn regularisation(&self) -> Regularisation {
        Regularisation { ridge: self.ridge, cutoff: self.cutoff }
    }
}

/// The outcome of one policy evaluation.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// θ̂ with its solver branch.
    pub fit: Fit,
    /// The ν actually used.
    pub nu: f64,
    /// Kish's effective sample size of the weights the fit used (after the rule and ν; docs/method.md §1.4).
    pub ess: f64,
}

/// Fits θ̂ of `pi` on all rewarded `sets` (docs/method.md §1.7). Returns the evaluation and the ψ̂
/// pool; a fit that cannot be computed as a finite θ̂ is a [`NumericalFault`], and so is ν = `iwcv`
/// with LSTD-Q, which [`ApiParams::check`](super::iteration::ApiParams) refuses beforehand.
pub fn evaluate_policy<'b, S: State + 'static>(
    basis: &'b dyn Basis<S>,
    pi: &Policy<S>,
    sets: &[&Dataset<S>],
    params: &FitParams,
) -> Result<(Evaluation, PsiHat<'b, S>), NumericalFault> {
    check_nu_for_estimator(params.nu, params.estimator)?;
    params.weights.check("weights")?;
    if sets.is_empty() || sets.iter().flat_map(|d| &d.episodes).any(|e| e.rewards.is_none()) {
        return Err(
            super::params::invalid("sets", "none, or a reward-free set", "one or more rewarded data sets").into()
        );
    }
    let psi = PsiHat::pool(basis, params.gamma, pi, sets, params.estimator.pooling());
    let rewards: Vec<f64> =
        sets.iter().flat_map(|d| d.episodes.iter()).flat_map(|e| e.rewards.iter().flatten().copied()).collect();
    let weights: Vec<Vec<f64>> = sets.iter().map(|d| ruled_weights(d, pi, params.weights)).collect();
    let evaluation = match params.estimator {
        Estimator::Bellman | Estimator::BellmanUnpooled => {
            let designs: Vec<_> = sets.iter().map(|d| psi.design_matrix(d)).collect();
            let nu = match params.nu {
                Nu::Fixed(nu) => nu,
                Nu::Iwcv(_) => iwcv_nu(sets, &designs, &weights, &rewards, params.regularisation())?,
            };
            let flat: Vec<Vec<f64>> = weights.iter().map(|w| flatten(w, nu)).collect();
            let ess = effective_sample_size(&flat.concat());
            let blocks: Vec<WeightedBlock> =
                designs.into_iter().zip(flat).map(|(x, w)| WeightedBlock::new(x, w)).collect();
            let refs: Vec<&WeightedBlock> = blocks.iter().collect();
            Evaluation { fit: iw_least_squares(&refs, &rewards, params.regularisation())?, nu, ess }
        }
        Estimator::LstdQ => {
            let Nu::Fixed(nu) = params.nu else { unreachable!("nu_for_estimator refused iwcv with LSTD-Q above") };
            let (phis, nexts): (Vec<_>, Vec<_>) = sets.iter().map(|d| feature_matrices(basis, pi, d)).unzip();
            let phi = stack(&phis);
            let next = stack(&nexts);
            let w: Vec<f64> = weights.iter().flat_map(|w| flatten(w, nu)).collect();
            let ess = effective_sample_size(&w);
            Evaluation { fit: lstd_q(&phi, &next, &w, &rewards, params.gamma, params.ridge)?, nu, ess }
        }
    };
    Ok((evaluation, psi))
}

fn stack(blocks: &[nalgebra::DMatrix<f64>]) -> nalgebra::DMatrix<f64> {
    let cols = blocks[0].ncols();
    let rows: usize = blocks.iter().map(|b| b.nrows()).sum();
    let mut out = nalgebra::DMatrix::zeros(rows, cols);
    let mut offset = 0;
    for b in blocks {
        out.rows_mut(offset, b.nrows()).copy_from(b);
        offset += b.nrows();
    }
    out
}

/// ν by importance-weighted cross-validation (docs/method.md §1.4): k-fold over episodes (episode e of the
/// stacked sets goes to fold e mod k), fit with `w^ν` on the other folds, score the held-out fold by
/// its importance-weighted squared residual with unflattened weights, and pick the ν of the grid
/// {0, 0.1, …, 1} with the lowest mean score (ties to the smaller ν). ψ̂ comes from the whole pool.
pub fn iwcv_nu<S>(
    sets: &[&Dataset<S>],
    designs: &[nalgebra::DMatrix<f64>],
    weights: &[Vec<f64>],
    rewards: &[f64],
    reg: Regularisation,
) -> Result<f64, NumericalFault> {
    let x = stack(designs);
    let w: Vec<f64> = weights.concat();
    let episode_of_row: Vec<usize> = sets
        .iter()
        .flat_map(|d| d.episodes.iter())
        .enumerate()
        .flat_map(|(e, ep)| std::iter::repeat_n(e, ep.len()))
        .collect();
    let episodes = episode_of_row.last().map_or(0, |e| e + 1);
    let folds = IWCV_FOLDS.min(episodes);
    if folds < 2 {
        return Ok(1.0);
    }
    let mut best = (f64::INFINITY, 1.0);
    for step in 0..=10 {
        let nu = step as f64 / 10.0;
        let mut score = 0.0;
        for fold in 0..folds {
            let (train, test): (Vec<usize>, Vec<usize>) =
                (0..x.nrows()).partition(|&i| episode_of_row[i] % folds != fold);
            let block = WeightedBlock::new(x.select_rows(&train), train.iter().map(|&i| w[i].powf(nu)).collect());
            let r: Vec<f64> = train.iter().map(|&i| rewards[i]).collect();
            let fit = iw_least_squares(&[&block], &r, reg)?;
            let residual: f64 = test
                .iter()
                .map(|&i| {
                    let pred: f64 = x.row(i).iter().zip(&fit.theta).map(|(a, b)| a * b).sum();
                    w[i] * (pred - rewards[i]).powi(2)
                })
                .sum();
            score += residual / test.len() as f64;
        }
        score /= folds as f64;
        if score < best.0 {
            best = (score, nu);
        }
    }
    Ok(best.1)
}

/// ν ∈ [0, 1] or `iwcv`.
pub fn check_nu(param: &str, value: Nu) -> Result<(), InvalidParameter> {
    match value {
        Nu::Fixed(v) => in_range(param, v, 0.0, 1.0),
        Nu::Iwcv(_) => Ok(()),
    }
}

/// IWCV chooses ν for the paper's estimator only: LSTD-Q takes a fixed ν.
pub fn check_nu_for_estimator(nu: Nu, estimator: Estimator) -> Result<(), InvalidParameter> {
    if matches!(nu, Nu::Iwcv(_)) && estimator == Estimator::LstdQ {
        return Err(invalid(
            "nu",
            "iwcv",
            "a number in [0, 1] with estimator = lstd-q (iwcv needs estimator = bellman)",
        ));
    }
    Ok(())
}
