//! The active-learning criterion J (docs/method.md §1.5): `L̂ = (XᵀWX + nλI)⁻¹XᵀW`,
//! `Û = (1/n) Σ w ψ̂ψ̂ᵀ` over reward-free samples, `J = tr(Û L̂ L̂ᵀ)`.
//!
//! J estimates the variance term of the generalisation error up to the unknown noise variance, so
//! only its ordering across candidate sampling policies matters. It needs no reward.

use nalgebra::DMatrix;

use super::error::{check_result, NumericalFault, Quantity};
use super::least_squares::{Regression, Regularisation, Solver, WeightedBlock};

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

/// `J = tr(Û L̂ L̂ᵀ)` for the estimator fitted on the stacked `blocks`, with the branch that
/// factorised it. A design that [`Regression::new`] refuses (non-finite, rank 0) and a J that
/// overflows are errors, never a J that the argmin would pick (docs/method.md §1.9).
pub fn generalization_error_estimate(
    u: &DMatrix<f64>,
    blocks: &[&WeightedBlock],
    reg: Regularisation,
) -> Result<(f64, Solver), NumericalFault> {
    let regression = Regression::new(blocks, reg)?;
    let j = u.component_mul(&regression.lhat_lhat_t(blocks)).sum();
    check_result(&[j], Quantity::Criterion)?;
    Ok((j, regression.solver()))
}
