//! The active-learning criterion J (docs/method.md §1.5): `L̂ = (XᵀWX + nλI)⁻¹XᵀW`,
//! `Û = (1/n) Σ w ψ̂ψ̂ᵀ` over reward-free samples, `J = tr(Û L̂ L̂ᵀ)`.
//!
//! J estimates the variance term of the generalisation error up to the unknown noise variance, so
//! only its ordering across candidate sampling policies matters. It needs no reward. It is
//! evaluated as the weighted sum of squares `J = (1/n) Σ_i w_i ‖L̂ᵀψ̂_i‖²` ([`JForm::Norm`], the
//! default), which cannot be negative; the elementwise trace of the two B × B matrices
//! ([`JForm::Trace`]) is kept as a choice for comparison (docs/method.md §1.5, docs/choices.md).
//!
//! This module holds all of J: its parameters ([`CriterionParams`], [`JMode`], [`JForm`]), the
//! reward-free draws of every candidate ([`mean_criterion`]), their pooled ψ̂ and weighted designs
//! ([`CriterionBlocks`]), J of one draw ([`criterion_draw`]) and the argmin that picks the
//! candidate ([`argmin_lowest`]).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::basis::Basis;
use super::dataset::{collect, Dataset};
use super::environment::Environment;
use super::error::{check_result, LearningError, NumericalFault, Quantity, Stage};
use super::evaluation::FitParams;
use super::least_squares::{weighted_stack, Regression, Regularisation, Solver, WeightedBlock};
use super::params::InvalidParameter;
use super::policy::Policy;
use super::psi::PsiHat;
use super::rng::Stream;
use super::weights::ruled_weights;

/// Which estimator J scores (docs/method.md §1.7, a choice).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JMode {
    /// The estimator actually fitted at this iteration: the stored rewarded sets plus candidate k's
    /// new reward-free samples.
    Cumulative,
    /// Only candidate k's new samples: the paper's one-step design applied at every iteration, as
    /// its text describes it (default; docs/method.md §1.7).
    Candidate,
}

impl std::str::FromStr for JMode {
    type Err = InvalidParameter;
    fn from_str(s: &str) -> Result<Self, InvalidParameter> {
        super::params::parse_variant("j_mode", s)
    }
}

/// What J needs of the loop's parameters (docs/method.md §1.5, §1.7):
/// [`ApiParams::criterion`](super::iteration::ApiParams::criterion) gives them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CriterionParams {
    /// M, episodes per reward-free draw of each candidate.
    pub episodes: usize,
    /// N, steps per episode.
    pub steps: usize,
    /// R_J, reward-free draws averaged in J̄.
    pub repeats: usize,
    /// Which estimator J scores.
    pub j_mode: JMode,
    /// How J is evaluated.
    pub j_form: JForm,
    /// γ, the estimator's ψ̂ pooling, the weight rule, the ridge and the cut-off.
    pub fit: FitParams,
}

/// How J is evaluated (docs/method.md §1.5, a choice): both are `tr(Û L̂ L̂ᵀ)` in exact arithmetic.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JForm {
    /// `(1/n) ‖R_U L̂‖²_F` with `R_Uᵀ R_U = Σ w ψ̂ψ̂ᵀ` the QR triangle of the rows `√w ψ̂ᵀ`: the sum
    /// `(1/n) Σ_i w_i ‖L̂ᵀψ̂_i‖²`, a sum of squares that is never negative (default).
    #[default]
    Norm,
    /// `Σ_ij Û_ij (L̂L̂ᵀ)_ij`, the elementwise trace of the two B × B matrices: it cancels when
    /// `L̂L̂ᵀ` is large along directions that Û nearly lacks, and can then be negative.
    Trace,
}

impl JForm {
    /// Every form.
    pub const ALL: [JForm; 2] = [JForm::Norm, JForm::Trace];
}

impl std::str::FromStr for JForm {
    type Err = InvalidParameter;
    fn from_str(s: &str) -> Result<Self, InvalidParameter> {
        super::params::parse_variant("j_form", s)
    }
}

/// Û of a reward-free pool, held in the form its [`JForm`] uses.
#[derive(Clone, Debug)]
pub enum SecondMoment {
    /// `R_U` (at most B × B) with `R_Uᵀ R_U = Σ w ψ̂ψ̂ᵀ`, and the pool's size n: `Û = R_UᵀR_U / n`.
    Factor {
        /// The triangle of the Householder QR of the stacked rows `√w_i ψ̂_iᵀ`.
        r: DMatrix<f64>,
        /// n, the pooled samples.
        n: usize,
    },
    /// Û itself, `(1/n) Σ w ψ̂ψ̂ᵀ`.
    Matrix(DMatrix<f64>),
}

impl SecondMoment {
    /// Û over the stacked `blocks` (each row weighted against its own sampling policy), in `form`'s
    /// representation.
    pub fn new(blocks: &[&WeightedBlock], form: JForm) -> Self {
        match form {
            JForm::Trace => SecondMoment::Matrix(second_moment(blocks)),
            JForm::Norm => {
                let (s, sqrt_w) = weighted_stack(blocks, 0);
                SecondMoment::Factor { r: s.qr().r(), n: sqrt_w.len() }
            }
        }
    }
}

/// Û = (1/n) Σ w ψ̂ψ̂ᵀ over the stacked blocks (each row weighted against its own sampling policy).
pub fn second_moment(blocks: &[&WeightedBlock]) -> DMatrix<f64> {
    let b = blocks[0].x.ncols();
    let n: usize = blocks.iter().map(|blk| blk.len()).sum();
    let mut u = DMatrix::<f64>::zeros(b, b);
    for blk in blocks {
        u += blk.xtwx();
    }
    u / n as f64
}

/// `J = tr(Û L̂ L̂ᵀ)` for the estimator fitted on the stacked `blocks`, in the form `u` holds, with
/// the branch that factorised it: `(1/n) ‖R_U L̂‖²_F` from the factor, the elementwise trace from
/// the matrix. A design that [`Regression::new`] refuses (non-finite, rank 0) and a J that
/// overflows are errors, never a J that the argmin would pick (docs/method.md §1.9).
pub fn generalization_error_estimate(
    u: &SecondMoment,
    blocks: &[&WeightedBlock],
    reg: Regularisation,
) -> Result<(f64, Solver), NumericalFault> {
    let regression = Regression::new(blocks, reg)?;
    let j = match u {
        SecondMoment::Factor { r, n } => (r * regression.lhat(blocks)).norm_squared() / *n as f64,
        SecondMoment::Matrix(u) => u.component_mul(&regression.lhat_lhat_t(blocks)).sum(),
    };
    check_result(&[j], Quantity::Criterion)?;
    Ok((j, regression.solver()))
}

/// J̄_k averaged over `repeats` reward-free draws (docs/method.md §1.5 steps 2–5), with candidate k's draws
/// taken one after another from each draw's stream. `stored` are the rewarded sets H (used only in
/// cumulative mode). Returns J̄ and the number of reward-free transitions simulated; a fault of
/// the environment comes back named by its draw and candidate (iteration `iteration`).
#[allow(clippy::too_many_arguments)]
pub fn mean_criterion<E: Environment>(
    env: &mut E,
    basis: &dyn Basis<E::State>,
    pi: &Policy<E::State>,
    candidates: &[Policy<E::State>],
    stored: &[&Dataset<E::State>],
    params: &CriterionParams,
    iteration: usize,
    mut draw_stream: impl FnMut(usize) -> Stream,
) -> Result<(Vec<f64>, usize), LearningError>
where
    E::State: 'static,
{
    let mut total = vec![0.0; candidates.len()];
    let mut transitions = 0;
    for r in 0..params.repeats {
        let mut rng = draw_stream(r);
        let mut fresh = Vec::with_capacity(candidates.len());
        for (k, c) in candidates.iter().enumerate() {
            let stage = Stage::Criterion { draw: r, candidate: k };
            let set = collect(env, c, params.episodes, params.steps, false, &mut rng)
                .and_then(|set| set.check(basis).map(|()| set))
                .map_err(|f| f.at(stage, iteration))?;
            fresh.push(set);
        }
        transitions += fresh.iter().map(Dataset::transitions).sum::<usize>();
        for (k, set) in fresh.iter().enumerate() {
            set.check_policy(pi).map_err(|f| f.at(Stage::Criterion { draw: r, candidate: k }, iteration))?;
        }
        let j = criterion_draw(basis, pi, &fresh, stored, params).map_err(|(candidate, fault)| {
            LearningError::Numerical { stage: Stage::Criterion { draw: r, candidate }, iteration, fault }
        })?;
        total.iter_mut().zip(j).for_each(|(t, j)| *t += j);
    }
    Ok((total.into_iter().map(|t| t / params.repeats as f64).collect(), transitions))
}

/// The weighted designs of one reward-free draw (docs/method.md §1.5 steps 3–4): one block per
/// candidate's fresh set, and in cumulative mode one per stored rewarded set, all with ψ̂ pooled
/// over the draw (and the stored sets) and weights against each set's own sampling policy.
pub struct CriterionBlocks {
    /// One block per candidate, in candidate order: together they are Û's pool.
    pub fresh: Vec<WeightedBlock>,
    /// The stored rewarded sets' blocks (cumulative mode; empty in candidate mode).
    pub stored: Vec<WeightedBlock>,
}

impl CriterionBlocks {
    /// The blocks of the draw `fresh` (one set per candidate) under `params`' J-mode.
    pub fn new<S: super::environment::State + 'static>(
        basis: &dyn Basis<S>,
        pi: &Policy<S>,
        fresh: &[Dataset<S>],
        stored: &[&Dataset<S>],
        params: &CriterionParams,
    ) -> Self {
        let cumulative = params.j_mode == JMode::Cumulative;
        let mut pool: Vec<&Dataset<S>> = fresh.iter().collect();
        if cumulative {
            pool.extend_from_slice(stored);
        }
        let psi = PsiHat::pool(basis, params.fit.gamma, pi, &pool, params.fit.estimator.pooling());
        let rule = params.fit.weights;
        let block = |d: &Dataset<S>| WeightedBlock::new(psi.design_matrix(d), ruled_weights(d, pi, rule));
        CriterionBlocks {
            fresh: fresh.iter().map(block).collect(),
            stored: if cumulative { stored.iter().map(|d| block(d)).collect() } else { Vec::new() },
        }
    }

    /// The blocks candidate `k`'s estimator is fitted on: the stored ones, then its own.
    pub fn fitted(&self, k: usize) -> Vec<&WeightedBlock> {
        self.stored.iter().chain([&self.fresh[k]]).collect()
    }

    /// Û's pool: every candidate's fresh block.
    pub fn pool(&self) -> Vec<&WeightedBlock> {
        self.fresh.iter().collect()
    }
}

/// J_k for one reward-free draw `fresh` (one set per candidate, docs/method.md §1.5 steps 3–4 and §1.7).
/// A J that cannot be computed comes back with its 0-based candidate.
pub fn criterion_draw<S: super::environment::State + 'static>(
    basis: &dyn Basis<S>,
    pi: &Policy<S>,
    fresh: &[Dataset<S>],
    stored: &[&Dataset<S>],
    params: &CriterionParams,
) -> Result<Vec<f64>, (usize, NumericalFault)> {
    let blocks = CriterionBlocks::new(basis, pi, fresh, stored, params);
    let u = SecondMoment::new(&blocks.pool(), params.j_form);
    (0..blocks.fresh.len())
        .map(|k| {
            generalization_error_estimate(&u, &blocks.fitted(k), params.fit.regularisation())
                .map(|(j, _)| j)
                .map_err(|f| (k, f))
        })
        .collect()
}

/// Index of the smallest value (ties to the lowest index): k* = argmin_k J̄_k.
pub fn argmin_lowest(values: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in values.iter().enumerate().skip(1) {
        if v < values[best] {
            best = i;
        }
    }
    best
}
