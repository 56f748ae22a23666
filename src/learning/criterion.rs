//! The active-learning criterion J (docs/method.md §1.5): `L̂ = (XᵀWX + nλI)⁻¹XᵀW`,
//! `Û = (1/n) Σ w ψ̂ψ̂ᵀ` over reward-free samples, `J = tr(Û L̂ L̂ᵀ)`.
//!
//! J estimates the variance term of the generalisation error up to the unknown noise variance, so
//! only its ordering across candidate sampling policies matters. It needs no reward. It is
//! evaluated as the weighted sum of squares `J = (1/n) Σ_i w_i ‖L̂ᵀψ̂_i‖²` ([`JForm::Norm`], the
//! default), which cannot be negative; the elementwise trace of the two B × B matrices
//! ([`JForm::Trace`]) is kept as a choice for comparison (docs/method.md §1.5, docs/choices.md).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::error::{check_result, NumericalFault, Quantity};
use super::least_squares::{weighted_stack, Regression, Regularisation, Solver, WeightedBlock};
use super::params::InvalidParameter;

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
