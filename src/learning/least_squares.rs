//! Importance-weighted, ridge-regularised least squares (docs/method.md §1.4):
//! `θ̂ = (XᵀWX + nλI)⁻¹ XᵀW r = L̂ r`, solved by Cholesky of the normal matrix when it is well
//! conditioned, otherwise by the SVD of the weighted, augmented design `[√W X; √(nλ) I]`
//! (minimum-norm least squares for λ = 0). The branch taken is recorded. LSTD-Q is offered beside
//! it as an alternative estimator.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Largest condition-number estimate (squared ratio of Cholesky pivots) for which the normal
/// equations are trusted; beyond it the SVD of the design keeps about nine more digits.
const MAX_NORMAL_CONDITION: f64 = 1e3;

/// Which factorisation solved a system.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Solver {
    /// Cholesky of the regularised normal matrix `XᵀWX + nλI`.
    Cholesky,
    /// LU of a non-symmetric system (LSTD-Q).
    Lu,
    /// SVD (pseudo-inverse, minimum-norm least squares), used when the fast path is unsafe.
    Svd,
}

/// A fitted parameter vector θ̂ with the branch that produced it.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    /// θ̂.
    pub theta: Vec<f64>,
    /// The factorisation used.
    pub solver: Solver,
    /// The numerical rank of the system (B when the fast path succeeded).
    pub rank: usize,
}

/// One block of rows of a weighted regression: the design X (rows ψ̂), the weights w, and its
/// cached normal moments `XᵀWX` and `XᵀW²X`. Blocks are stacked to form the regression of a
/// sample-reuse iteration, so shared blocks are multiplied out once.
#[derive(Clone, Debug)]
pub struct WeightedBlock {
    /// X, n × B.
    pub x: DMatrix<f64>,
    /// w, length n.
    pub w: Vec<f64>,
    xtwx: DMatrix<f64>,
    /// `XᵀW²X`, computed on first use (only the criterion J needs it).
    xtw2x: std::sync::OnceLock<DMatrix<f64>>,
}

impl WeightedBlock {
    /// The block of design `x` with weights `w`.
    pub fn new(x: DMatrix<f64>, w: Vec<f64>) -> Self {
        assert_eq!(x.nrows(), w.len(), "one weight per row");
        let wx = scale_rows(&x, &w);
        // `transpose() *` goes through the blocked matrix product (tr_mul is a loop of dots).
        let xtwx = wx.transpose() * &x;
        Self { x, w, xtwx, xtw2x: std::sync::OnceLock::new() }
    }

    /// n, the number of rows.
    pub fn len(&self) -> usize {
        self.x.nrows()
    }

    /// `XᵀW²X` of this block.
    pub fn xtw2x(&self) -> &DMatrix<f64> {
        self.xtw2x.get_or_init(|| {
            let wx = scale_rows(&self.x, &self.w);
            wx.transpose() * &wx
        })
    }

    /// `XᵀWX` of this block.
    pub fn xtwx(&self) -> &DMatrix<f64> {
        &self.xtwx
    }

    /// True when the block has no rows.
    pub fn is_empty(&self) -> bool {
        self.x.nrows() == 0
    }
}

/// `diag(w) · x`.
pub fn scale_rows(x: &DMatrix<f64>, w: &[f64]) -> DMatrix<f64> {
    let mut wx = x.clone();
    for (mut row, wi) in wx.row_iter_mut().zip(w) {
        row *= *wi;
    }
    wx
}

/// The factorised regularised regression over stacked blocks: `L̂ = (XᵀWX + nλI)⁻¹XᵀW`.
pub enum Regression {
    /// The fast path: Cholesky of `A = XᵀWX + nλI`.
    Cholesky(nalgebra::Cholesky<f64, nalgebra::Dyn>),
    /// The fallback: thin SVD `U Σ Vᵀ` of `[√W X; √(nλ) I]`, the singular-value cut-off, √w and
    /// n (the first n rows of U belong to the data).
    Svd {
        /// The SVD of the weighted, augmented design.
        svd: nalgebra::SVD<f64, nalgebra::Dyn, nalgebra::Dyn>,
        /// Singular values at or below this are treated as zero.
        tol: f64,
        /// √w of every row.
        sqrt_w: Vec<f64>,
        /// Rows in the fit.
        n: usize,
    },
}

impl Regression {
    /// Factorises the regression of the stacked `blocks` with ridge λ (docs/method.md §1.4).
    pub fn new(blocks: &[&WeightedBlock], ridge: f64) -> Self {
        let b = blocks[0].x.ncols();
        let n: usize = blocks.iter().map(|blk| blk.len()).sum();
        let mut a = DMatrix::<f64>::zeros(b, b);
        for blk in blocks {
            a += &blk.xtwx;
        }
        for i in 0..b {
            a[(i, i)] += n as f64 * ridge;
        }
        if let Some(chol) = well_conditioned_cholesky(a) {
            return Regression::Cholesky(chol);
        }
        let sqrt_w: Vec<f64> = blocks.iter().flat_map(|blk| blk.w.iter().map(|w| w.sqrt())).collect();
        let mut z = DMatrix::<f64>::zeros(n + b, b);
        let mut row = 0;
        for blk in blocks {
            for i in 0..blk.len() {
                for j in 0..b {
                    z[(row, j)] = blk.x[(i, j)] * sqrt_w[row];
                }
                row += 1;
            }
        }
        let root_ridge = (n as f64 * ridge).sqrt();
        for i in 0..b {
            z[(n + i, i)] = root_ridge;
        }
        let svd = z.svd(true, true);
        let tol = svd.singular_values.max() * (n + b) as f64 * f64::EPSILON;
        Regression::Svd { svd, tol, sqrt_w, n }
    }

    /// The branch taken.
    pub fn solver(&self) -> Solver {
        match self {
            Regression::Cholesky(_) => Solver::Cholesky,
            Regression::Svd { .. } => Solver::Svd,
        }
    }

    /// The numerical rank.
    pub fn rank(&self) -> usize {
        match self {
            Regression::Cholesky(chol) => chol.l_dirty().nrows(),
            Regression::Svd { svd, tol, .. } => svd.singular_values.iter().filter(|&&s| s > *tol).count(),
        }
    }

    /// `V Σ⁺` and `U₁ᵀ` of the SVD branch (U₁: the data rows of U).
    fn svd_factors(
        svd: &nalgebra::SVD<f64, nalgebra::Dyn, nalgebra::Dyn>,
        tol: f64,
        n: usize,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        let mut v_sigma = svd.v_t.as_ref().expect("SVD computed with Vᵀ").transpose();
        for (j, s) in svd.singular_values.iter().enumerate() {
            let inv = if *s > tol { 1.0 / s } else { 0.0 };
            v_sigma.column_mut(j).scale_mut(inv);
        }
        let u1_t = svd.u.as_ref().expect("SVD computed with U").rows(0, n).transpose();
        (v_sigma, u1_t)
    }

    /// `L̂ L̂ᵀ = A⁻¹ (XᵀW²X) A⁻¹` (B × B), the variance operator of the criterion J, for the
    /// `blocks` this regression was built from.
    pub fn lhat_lhat_t(&self, blocks: &[&WeightedBlock]) -> DMatrix<f64> {
        match self {
            Regression::Cholesky(chol) => {
                let b = blocks[0].x.ncols();
                let mut xtw2x = DMatrix::<f64>::zeros(b, b);
                for blk in blocks {
                    xtw2x += blk.xtw2x();
                }
                let a_inv = chol.inverse();
                &a_inv * xtw2x * &a_inv
            }
            Regression::Svd { svd, tol, sqrt_w, n } => {
                let (v_sigma, u1_t) = Self::svd_factors(svd, *tol, *n);
                let lhat = v_sigma * scale_columns(&u1_t, sqrt_w);
                &lhat * lhat.transpose()
            }
        }
    }
}

fn scale_columns(x: &DMatrix<f64>, w: &[f64]) -> DMatrix<f64> {
    let mut out = x.clone();
    for (mut col, wi) in out.column_iter_mut().zip(w) {
        col *= *wi;
    }
    out
}

/// Cholesky of `a`, accepted only when it exists and its pivots bound the condition number below
/// [`MAX_NORMAL_CONDITION`].
fn well_conditioned_cholesky(a: DMatrix<f64>) -> Option<nalgebra::Cholesky<f64, nalgebra::Dyn>> {
    let chol = nalgebra::Cholesky::new(a)?;
    let l = chol.l_dirty();
    let pivots = (0..l.nrows()).map(|i| l[(i, i)] * l[(i, i)]);
    let (min, max) = pivots.fold((f64::INFINITY, 0.0f64), |(lo, hi), p| (lo.min(p), hi.max(p)));
    (min > 0.0 && max / min < MAX_NORMAL_CONDITION).then_some(chol)
}

/// θ̂ = (XᵀWX + nλI)⁻¹ XᵀW r over the stacked `blocks` with stacked rewards `r` (docs/method.md §1.4).
pub fn iw_least_squares(blocks: &[&WeightedBlock], r: &[f64], ridge: f64) -> Fit {
    let regression = Regression::new(blocks, ridge);
    let theta = match &regression {
        Regression::Cholesky(chol) => {
            let b = blocks[0].x.ncols();
            let mut xtwr = DVector::<f64>::zeros(b);
            let mut offset = 0;
            for blk in blocks {
                let wr = DVector::from_iterator(
                    blk.len(),
                    blk.w.iter().zip(&r[offset..offset + blk.len()]).map(|(w, ri)| w * ri),
                );
                xtwr += blk.x.tr_mul(&wr);
                offset += blk.len();
            }
            chol.solve(&xtwr).iter().copied().collect()
        }
        Regression::Svd { svd, tol, sqrt_w, n } => {
            let (v_sigma, u1_t) = Regression::svd_factors(svd, *tol, *n);
            let wr = DVector::from_iterator(r.len(), r.iter().zip(sqrt_w).map(|(ri, sw)| ri * sw));
            (v_sigma * (u1_t * wr)).iter().copied().collect()
        }
    };
    Fit { theta, solver: regression.solver(), rank: regression.rank() }
}

/// LSTD-Q (docs/method.md §1.4): `A = Σ w φ(φ − γφ̄')ᵀ`, `b = Σ w φ r`, θ̂ = (A + nλI)⁻¹ b; `phi` holds
/// φ(s, a) and `next` holds E_π[φ(s', ·)] row by row. LU, with an SVD fallback when singular.
pub fn lstd_q(phi: &DMatrix<f64>, next: &DMatrix<f64>, w: &[f64], r: &[f64], gamma: f64, ridge: f64) -> Fit {
    let n = phi.nrows();
    let b = phi.ncols();
    let wphi = scale_rows(phi, w);
    let mut a = wphi.tr_mul(&(phi - next * gamma));
    for i in 0..b {
        a[(i, i)] += n as f64 * ridge;
    }
    let rhs = wphi.tr_mul(&DVector::from_column_slice(r));
    let lu = a.clone().lu();
    let min_pivot = (0..b).map(|i| lu.u()[(i, i)].abs()).fold(f64::INFINITY, f64::min);
    if min_pivot > a.amax() * b as f64 * f64::EPSILON * 1e3 {
        if let Some(theta) = lu.solve(&rhs) {
            return Fit { theta: theta.iter().copied().collect(), solver: Solver::Lu, rank: b };
        }
    }
    let svd = a.svd(true, true);
    let tol = svd.singular_values.max() * b as f64 * f64::EPSILON;
    let rank = svd.singular_values.iter().filter(|&&s| s > tol).count();
    let theta = svd.solve(&rhs, tol).expect("SVD computed with both U and Vᵀ");
    Fit { theta: theta.iter().copied().collect(), solver: Solver::Svd, rank }
}
