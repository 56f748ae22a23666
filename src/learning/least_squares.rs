//! Importance-weighted least squares (docs/method.md §1.4): `θ̂ = (XᵀWX + nλI)⁻¹ XᵀW r = L̂ r`.
//! At λ = 0 (the paper's estimator, the default) it is the minimum-norm least-squares solution,
//! computed from the SVD of the weighted design `W^½X` ([`MinNorm`]). For λ > 0 it is solved by
//! Cholesky of the normal matrix when that is well conditioned, otherwise by [`MinNorm`] of the
//! augmented design `[√W X; √(nλ) I]`. The branch taken is recorded. LSTD-Q is offered beside it
//! as an alternative estimator.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::error::{check_input, check_result, NumericalFault, Quantity};

/// The numerical path of every fit, as result files record it (docs/choices.md §4 "provenance"):
/// a change to it may move numbers in their last digits, so a result names the path that made it.
pub const NUMERICAL_PATH: &str = "minimum-norm least squares by Householder QR of the weighted design and SVD of its \
triangle (lambda = 0, and lambda > 0 when ill conditioned), the SVD skipped for the triangle's inverse when norm bounds \
certify every singular value above twice the cut-off; Cholesky of the normal matrix for lambda > 0 when its \
squared-pivot ratio is below 1e3; LU for LSTD-Q; J (j_form = norm) as (1/n) ||R_U Lhat||_F^2 with R_U the Householder QR \
triangle of the reward-free rows sqrt(w) psi and Lhat = R+ (W^1/2 Q)^T or, on the Cholesky branch, A^-1 X^T W by triangular solves";

/// The most iterations an SVD of a `dim`-column matrix may take before it is reported as not
/// converging (docs/method.md §1.9). The implicit-shift QR iteration takes about two per singular
/// value; a limit of hundreds per value changes no result that converges and ends every one that
/// would not (nalgebra's own `svd` has no limit).
pub fn svd_iteration_limit(dim: usize) -> usize {
    1_000 + 200 * dim
}

/// nalgebra's convergence tolerance for `svd` (5 ε), kept so that the limited SVD gives the same
/// bits as the unlimited one whenever that converges.
const SVD_EPS: f64 = 5.0 * f64::EPSILON;

/// The SVD of `m` with U and Vᵀ, within [`svd_iteration_limit`]; a finite `m` is the caller's
/// promise, a non-convergence the error.
fn limited_svd(
    m: DMatrix<f64>,
    quantity: Quantity,
) -> Result<nalgebra::SVD<f64, nalgebra::Dyn, nalgebra::Dyn>, NumericalFault> {
    let iterations = svd_iteration_limit(m.ncols().min(m.nrows()));
    m.try_svd(true, true, SVD_EPS, iterations).ok_or(NumericalFault::NoConvergence { quantity, iterations })
}

/// Largest condition-number estimate (squared ratio of Cholesky pivots) for which the normal
/// equations are trusted; beyond it the SVD of the design keeps about nine more digits.
const MAX_NORMAL_CONDITION: f64 = 1e3;

/// Which factorisation solved a system.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(into = "&'static str", try_from = "String")]
pub enum Solver {
    /// Cholesky of the regularised normal matrix `XᵀWX + nλI`.
    Cholesky,
    /// LU of a non-symmetric system (LSTD-Q).
    Lu,
    /// Minimum-norm least squares through the SVD of the weighted design ([`MinNorm`]): always
    /// at λ = 0, and for λ > 0 when the normal matrix is ill conditioned.
    Svd,
}

impl Solver {
    /// Every branch.
    pub const ALL: [Solver; 3] = [Solver::Cholesky, Solver::Lu, Solver::Svd];

    /// Its name in result files, the one serde reads and writes.
    pub const fn name(self) -> &'static str {
        match self {
            Solver::Cholesky => "cholesky",
            Solver::Lu => "lu",
            Solver::Svd => "svd",
        }
    }
}

impl From<Solver> for &'static str {
    fn from(s: Solver) -> Self {
        s.name()
    }
}

impl TryFrom<String> for Solver {
    type Error = crate::learning::params::InvalidParameter;
    fn try_from(name: String) -> Result<Self, Self::Error> {
        Solver::ALL
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| crate::learning::params::invalid("solver", &name, &Solver::ALL.map(Solver::name).join(", ")))
    }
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
/// normal moments `XᵀWX` and `XᵀW²X`, each computed on first use and kept. Blocks are stacked to
/// form the regression of a sample-reuse iteration, so shared blocks are multiplied out once; the
/// minimum-norm path needs neither moment for its fit.
#[derive(Clone, Debug)]
pub struct WeightedBlock {
    /// X, n × B.
    pub x: DMatrix<f64>,
    /// w, length n.
    pub w: Vec<f64>,
    /// `XᵀWX` (the criterion's Û and the Cholesky path).
    xtwx: std::sync::OnceLock<DMatrix<f64>>,
    /// `XᵀW²X` (the criterion's Cholesky path).
    xtw2x: std::sync::OnceLock<DMatrix<f64>>,
}

impl WeightedBlock {
    /// The block of design `x` with weights `w`.
    pub fn new(x: DMatrix<f64>, w: Vec<f64>) -> Self {
        assert_eq!(x.nrows(), w.len(), "one weight per row");
        Self { x, w, xtwx: std::sync::OnceLock::new(), xtw2x: std::sync::OnceLock::new() }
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
        // `transpose() *` goes through the blocked matrix product (tr_mul is a loop of dots).
        self.xtwx.get_or_init(|| scale_rows(&self.x, &self.w).transpose() * &self.x)
    }

    /// True when the block has no rows.
    pub fn is_empty(&self) -> bool {
        self.x.nrows() == 0
    }
}

/// `diag(w) · x`.
pub fn scale_rows(x: &DMatrix<f64>, w: &[f64]) -> DMatrix<f64> {
    let mut wx = x.clone();
    scale_rows_in_place(&mut wx, w);
    wx
}

/// `x ← diag(w) · x` over the first `w.len()` rows.
fn scale_rows_in_place(x: &mut DMatrix<f64>, w: &[f64]) {
    for (mut row, wi) in x.row_iter_mut().zip(w) {
        row *= *wi;
    }
}

/// The multiple of `σ_max · (rows + B) · ε` below which a singular value of the weighted design
/// counts as zero: the cut-off that defines the minimum-norm solution (docs/method.md §1.4). Where
/// the design's spectrum has a gap (exactly rank-deficient designs) the solution does not depend on
/// it; the paper's batting designs have none, so there it does (tests/it/min_norm.rs).
pub const DEFAULT_CUTOFF: f64 = 1.0;

/// The singular value at or below which a direction of a `rows` × `b` design counts as zero:
/// `cutoff · σ_max · (rows + b) · ε`, the one statement of the rule.
fn cutoff_tolerance(sigma_max: f64, rows: usize, b: usize, cutoff: f64) -> f64 {
    cutoff * sigma_max * (rows + b) as f64 * f64::EPSILON
}

/// How a regression is regularised (docs/method.md §1.4): the ridge λ, and the multiple of the
/// default singular-value cut-off of the minimum-norm path (1 is [`DEFAULT_CUTOFF`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Regularisation {
    /// λ ≥ 0 on the per-sample objective.
    pub ridge: f64,
    /// The cut-off multiplier (> 0).
    pub cutoff: f64,
}

impl Regularisation {
    /// Ridge λ with the default cut-off; `ridge(0.0)` is the paper's unregularised estimator.
    pub fn ridge(ridge: f64) -> Self {
        Regularisation { ridge, cutoff: DEFAULT_CUTOFF }
    }
}

/// Minimum-norm least squares of a weighted design `Z` (docs/method.md §1.4): `Z⁺ = R⁺ Qᵀ` from
/// the Householder QR `Z = Q R` and the SVD of the small triangle `R = U Σ Vᵀ`, so
/// `R⁺ = V Σ⁺ Uᵀ` with every singular value at or below the cut-off treated as zero. The singular
/// values are those of `Z` itself (Q has orthonormal columns), never of `ZᵀZ`, whose condition
/// number is the square. Deterministic: no threads, no random pivoting.
pub struct MinNorm {
    qr: nalgebra::QR<f64, nalgebra::Dyn, nalgebra::Dyn>,
    /// `R⁺`, B × min(rows, B).
    pinv_r: DMatrix<f64>,
    rank: usize,
}

impl MinNorm {
    /// Factorises `z` with the default cut-off.
    pub fn new(z: DMatrix<f64>) -> Result<Self, NumericalFault> {
        Self::with_cutoff(z, DEFAULT_CUTOFF)
    }

    /// Factorises `z`; singular values at or below `cutoff · σ_max · (rows + B) · ε` count as zero.
    /// A design with a NaN or an infinity, or one whose QR triangle overflows, is refused before
    /// the SVD, which runs within [`svd_iteration_limit`].
    pub fn with_cutoff(z: DMatrix<f64>, cutoff: f64) -> Result<Self, NumericalFault> {
        check_input(z.as_slice(), Quantity::Design)?;
        let (rows, b) = z.shape();
        let qr = z.qr();
        let r = qr.r();
        check_result(r.as_slice(), Quantity::Triangle)?;
        if let Some(pinv_r) = certified_inverse(&r, rows, b, cutoff) {
            return Ok(MinNorm { qr, pinv_r, rank: b });
        }
        let svd = limited_svd(r, Quantity::Design)?;
        let tol = cutoff_tolerance(svd.singular_values.max(), rows, b, cutoff);
        let mut v_sigma = svd.v_t.as_ref().expect("SVD computed with Vᵀ").transpose();
        let mut rank = 0;
        for (j, s) in svd.singular_values.iter().enumerate() {
            let inv = if *s > tol {
                rank += 1;
                1.0 / s
            } else {
                0.0
            };
            v_sigma.column_mut(j).scale_mut(inv);
        }
        let pinv_r = v_sigma * svd.u.as_ref().expect("SVD computed with U").transpose();
        Ok(MinNorm { qr, pinv_r, rank })
    }

    /// The numerical rank of the design.
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// `Z⁺ y` for a right-hand side `y` of one entry per design row.
    pub fn solve(&self, y: &[f64]) -> DVector<f64> {
        let mut qty = DVector::from_column_slice(y);
        self.qr.q_tr_mul(&mut qty);
        let m = self.pinv_r.ncols();
        &self.pinv_r * qty.rows(0, m)
    }

    /// `D^½ Q₁` with `D^½ = diag(sqrt_d)` and `Q₁` the first `sqrt_d.len()` rows of Q.
    fn scaled_q(&self, sqrt_d: &[f64]) -> DMatrix<f64> {
        let mut p = self.qr.q();
        if p.nrows() > sqrt_d.len() {
            p = p.rows(0, sqrt_d.len()).into_owned();
        }
        scale_rows_in_place(&mut p, sqrt_d);
        p
    }

    /// `Z⁺ D Z⁺ᵀ` with `D = diag(sqrt_d)²` over the first `sqrt_d.len()` design rows (the other rows
    /// get 0): `R⁺ (Q₁ᵀ D Q₁) R⁺ᵀ` with `Q₁` those rows of Q.
    fn pinv_diag_pinv_t(&self, sqrt_d: &[f64]) -> DMatrix<f64> {
        let p = self.scaled_q(sqrt_d);
        let c = p.transpose() * &p;
        &self.pinv_r * c * self.pinv_r.transpose()
    }

    /// The first `sqrt_d.len()` columns of `Z⁺`, each scaled by its `sqrt_d`: `R⁺ (D^½ Q₁)ᵀ`.
    fn pinv_diag(&self, sqrt_d: &[f64]) -> DMatrix<f64> {
        &self.pinv_r * self.scaled_q(sqrt_d).transpose()
    }
}

/// How far inside the cut-off a triangle's certified smallest singular value must lie for
/// [`certified_inverse`] to skip the SVD: every singular value is then at least this many times the
/// cut-off tolerance, far beyond the SVD's own rounding (about ε · σ_max), so the SVD would keep
/// every direction and `R⁺ = R⁻¹`.
const CERTIFIED_MARGIN: f64 = 2.0;

/// An upper bound on the spectral norm of `m`: the smaller of ‖m‖_F and √(‖m‖₁ ‖m‖_∞).
fn spectral_norm_bound(m: &DMatrix<f64>) -> f64 {
    let mut row_sums = vec![0.0; m.nrows()];
    let (mut one, mut frobenius) = (0.0f64, 0.0);
    for c in m.column_iter() {
        let mut column = 0.0;
        for (x, r) in c.iter().zip(row_sums.iter_mut()) {
            column += x.abs();
            *r += x.abs();
            frobenius += x * x;
        }
        one = one.max(column);
    }
    let inf = row_sums.into_iter().fold(0.0, f64::max);
    frobenius.sqrt().min((one * inf).sqrt())
}

/// `R⁻¹` of the square upper triangle `r` of a `rows` × `b` design when the cut-off rule provably
/// keeps every singular value (docs/method.md §1.4): `σ_min ≥ 1/‖R⁻¹‖₂` and `σ_max ≤ ‖R‖₂`, each
/// bounded above by [`spectral_norm_bound`], so `‖R‖ ‖R⁻¹‖ · cutoff · (rows + b) ε ≤ 1/`[`CERTIFIED_MARGIN`]
/// means `σ_min` exceeds the tolerance by that margin. The minimum-norm solution is then `R⁻¹Qᵀ`, the
/// same (to rounding) as the SVD's `VΣ⁻¹UᵀQᵀ`. `None` (take the SVD) otherwise.
fn certified_inverse(r: &DMatrix<f64>, rows: usize, b: usize, cutoff: f64) -> Option<DMatrix<f64>> {
    if r.nrows() != b || b == 0 {
        return None;
    }
    // σ_max ≥ max |r_ii| and σ_min ≤ min |r_ii|: a diagonal this spread cannot be certified, and
    // the inverse is not worth computing.
    let limit = 1.0 / (CERTIFIED_MARGIN * cutoff * (rows + b) as f64 * f64::EPSILON);
    let (lo, hi) = r.diagonal().iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), d| (lo.min(d.abs()), hi.max(d.abs())));
    if !(lo > 0.0 && hi <= limit * lo) {
        return None;
    }
    let inv = r.solve_upper_triangular(&DMatrix::identity(b, b))?;
    let bound = spectral_norm_bound(r) * spectral_norm_bound(&inv) * cutoff * (rows + b) as f64 * f64::EPSILON;
    (bound.is_finite() && bound * CERTIFIED_MARGIN <= 1.0).then_some(inv)
}

/// Minimum-norm least squares through the SVD of the whole design, the path before
/// [`MinNorm`] (docs/method.md §1.4): kept as the reference that `MinNorm` is tested and
/// benchmarked against. Returns `Z⁺ y` and the rank, with the same cut-off rule.
pub fn reference_min_norm(z: DMatrix<f64>, y: &[f64], cutoff: f64) -> Result<(DVector<f64>, usize), NumericalFault> {
    check_input(z.as_slice(), Quantity::Design)?;
    let (rows, b) = z.shape();
    let svd = limited_svd(z, Quantity::Design)?;
    let tol = cutoff_tolerance(svd.singular_values.max(), rows, b, cutoff);
    let rank = svd.singular_values.iter().filter(|&&s| s > tol).count();
    Ok((svd.solve(&DVector::from_column_slice(y), tol).expect("SVD computed with both U and Vᵀ"), rank))
}

/// The factorised regression over stacked blocks: `L̂ = (XᵀWX + nλI)⁻¹XᵀW`, or for λ = 0 the
/// minimum-norm `L̂ = (W^½X)⁺ W^½` (docs/method.md §1.4).
pub enum Regression {
    /// λ > 0, well conditioned: Cholesky of `A = XᵀWX + nλI`.
    Cholesky(nalgebra::Cholesky<f64, nalgebra::Dyn>),
    /// λ = 0 always, and λ > 0 when the normal matrix is ill conditioned: minimum-norm least
    /// squares of the weighted (for λ > 0, augmented) design `[√W X; √(nλ) I]`.
    MinNorm {
        /// The factorised design.
        design: MinNorm,
        /// √w of every data row (the first n rows of the design).
        sqrt_w: Vec<f64>,
    },
}

impl Regression {
    /// Factorises the regression of the stacked `blocks` (docs/method.md §1.4). A design or weight
    /// that is not finite is refused before any factorisation, and a design of rank 0 is refused
    /// after it ([`NumericalFault::RankZero`]).
    pub fn new(blocks: &[&WeightedBlock], reg: Regularisation) -> Result<Self, NumericalFault> {
        for blk in blocks {
            check_input(blk.x.as_slice(), Quantity::Design)?;
            check_input(&blk.w, Quantity::Weights)?;
        }
        let regression = Self::factorise(blocks, reg)?;
        if regression.rank() == 0 {
            return Err(NumericalFault::RankZero);
        }
        Ok(regression)
    }

    fn factorise(blocks: &[&WeightedBlock], reg: Regularisation) -> Result<Self, NumericalFault> {
        let ridge = reg.ridge;
        let b = blocks[0].x.ncols();
        let n: usize = blocks.iter().map(|blk| blk.len()).sum();
        if ridge > 0.0 {
            let mut a = DMatrix::<f64>::zeros(b, b);
            for blk in blocks {
                a += blk.xtwx();
            }
            for i in 0..b {
                a[(i, i)] += n as f64 * ridge;
            }
            if let Some(chol) = well_conditioned_cholesky(a) {
                return Ok(Regression::Cholesky(chol));
            }
        }
        let extra = if ridge > 0.0 { b } else { 0 };
        let (mut z, sqrt_w) = weighted_stack(blocks, extra);
        if ridge > 0.0 {
            let root_ridge = (n as f64 * ridge).sqrt();
            for i in 0..b {
                z[(n + i, i)] = root_ridge;
            }
        }
        Ok(Regression::MinNorm { design: MinNorm::with_cutoff(z, reg.cutoff)?, sqrt_w })
    }

    /// The branch taken.
    pub fn solver(&self) -> Solver {
        match self {
            Regression::Cholesky(_) => Solver::Cholesky,
            Regression::MinNorm { .. } => Solver::Svd,
        }
    }

    /// The numerical rank.
    pub fn rank(&self) -> usize {
        match self {
            Regression::Cholesky(chol) => chol.l_dirty().nrows(),
            Regression::MinNorm { design, .. } => design.rank(),
        }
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
            Regression::MinNorm { design, sqrt_w } => design.pinv_diag_pinv_t(sqrt_w),
        }
    }

    /// `L̂` itself (B × n), the map from the n stacked rewards to θ̂: `A⁻¹ XᵀW` by the Cholesky
    /// factor's triangular solves, or `R⁺ Q₁ᵀ W^½` from the minimum-norm factorisation
    /// (docs/method.md §1.5). The criterion's [`JForm::Norm`](super::criterion::JForm::Norm) needs it.
    pub fn lhat(&self, blocks: &[&WeightedBlock]) -> DMatrix<f64> {
        match self {
            Regression::Cholesky(chol) => {
                let b = blocks[0].x.ncols();
                let n: usize = blocks.iter().map(|blk| blk.len()).sum();
                let mut xtw = DMatrix::<f64>::zeros(b, n);
                let mut offset = 0;
                for blk in blocks {
                    for (i, (row, w)) in blk.x.row_iter().zip(&blk.w).enumerate() {
                        xtw.column_mut(offset + i).copy_from(&(row.transpose() * *w));
                    }
                    offset += blk.len();
                }
                chol.solve(&xtw)
            }
            Regression::MinNorm { design, sqrt_w } => design.pinv_diag(sqrt_w),
        }
    }

    /// θ̂ for the stacked rewards `r`.
    fn theta(&self, blocks: &[&WeightedBlock], r: &[f64]) -> Vec<f64> {
        match self {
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
            Regression::MinNorm { design, sqrt_w } => {
                let rows = design.qr.qr_internal().nrows();
                let mut y = vec![0.0; rows];
                for ((yi, ri), sw) in y.iter_mut().zip(r).zip(sqrt_w) {
                    *yi = ri * sw;
                }
                design.solve(&y).iter().copied().collect()
            }
        }
    }
}

/// The stacked weighted design `W^½X` of `blocks` (row i is `√w_i x_iᵀ`) followed by `extra` zero
/// rows, and the `√w_i`: the minimum-norm path's design, and the criterion's reward-free rows.
pub fn weighted_stack(blocks: &[&WeightedBlock], extra: usize) -> (DMatrix<f64>, Vec<f64>) {
    let b = blocks[0].x.ncols();
    let sqrt_w: Vec<f64> = blocks.iter().flat_map(|blk| blk.w.iter().map(|w| w.sqrt())).collect();
    let mut z = DMatrix::<f64>::zeros(sqrt_w.len() + extra, b);
    let mut offset = 0;
    for blk in blocks {
        let sw = &sqrt_w[offset..offset + blk.len()];
        for (mut z_col, x_col) in z.rows_mut(offset, blk.len()).column_iter_mut().zip(blk.x.column_iter()) {
            for ((zi, xi), swi) in z_col.iter_mut().zip(x_col.iter()).zip(sw) {
                *zi = xi * swi;
            }
        }
        offset += blk.len();
    }
    (z, sqrt_w)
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
/// Non-finite inputs, a design of rank 0 and a θ̂ that overflows are errors ([`NumericalFault`]).
pub fn iw_least_squares(blocks: &[&WeightedBlock], r: &[f64], reg: Regularisation) -> Result<Fit, NumericalFault> {
    check_input(r, Quantity::Rewards)?;
    let regression = Regression::new(blocks, reg)?;
    let theta = regression.theta(blocks, r);
    check_result(&theta, Quantity::Theta)?;
    Ok(Fit { theta, solver: regression.solver(), rank: regression.rank() })
}

/// LSTD-Q (docs/method.md §1.4): `A = Σ w φ(φ − γφ̄')ᵀ`, `b = Σ w φ r`, θ̂ = (A + nλI)⁻¹ b; `phi` holds
/// φ(s, a) and `next` holds E_π[φ(s', ·)] row by row. LU, with an SVD fallback when singular.
/// Non-finite inputs or system, a system of rank 0 and a θ̂ that overflows are errors.
pub fn lstd_q(
    phi: &DMatrix<f64>,
    next: &DMatrix<f64>,
    w: &[f64],
    r: &[f64],
    gamma: f64,
    ridge: f64,
) -> Result<Fit, NumericalFault> {
    check_input(phi.as_slice(), Quantity::Design)?;
    check_input(next.as_slice(), Quantity::Design)?;
    check_input(w, Quantity::Weights)?;
    check_input(r, Quantity::Rewards)?;
    let n = phi.nrows();
    let b = phi.ncols();
    let wphi = scale_rows(phi, w);
    let mut a = wphi.tr_mul(&(phi - next * gamma));
    for i in 0..b {
        a[(i, i)] += n as f64 * ridge;
    }
    let rhs = wphi.tr_mul(&DVector::from_column_slice(r));
    check_result(a.as_slice(), Quantity::LstdSystem)?;
    let lu = a.clone().lu();
    let min_pivot = (0..b).map(|i| lu.u()[(i, i)].abs()).fold(f64::INFINITY, f64::min);
    let lu_theta = if min_pivot > a.amax() * b as f64 * f64::EPSILON * 1e3 { lu.solve(&rhs) } else { None };
    let fit = match lu_theta {
        Some(theta) => Fit { theta: theta.iter().copied().collect(), solver: Solver::Lu, rank: b },
        None => {
            let svd = limited_svd(a, Quantity::LstdSystem)?;
            let tol = svd.singular_values.max() * b as f64 * f64::EPSILON;
            let rank = svd.singular_values.iter().filter(|&&s| s > tol).count();
            if rank == 0 {
                return Err(NumericalFault::RankZero);
            }
            let theta = svd.solve(&rhs, tol).expect("SVD computed with both U and Vᵀ");
            Fit { theta: theta.iter().copied().collect(), solver: Solver::Svd, rank }
        }
    };
    check_result(&fit.theta, Quantity::Theta)?;
    Ok(fit)
}
