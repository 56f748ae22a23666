//! J in double-double precision (faer's `fx128`: an unevaluated sum of two f64, a 106-bit
//! significand; faer's SVD over it). For one candidate design: the thin SVD of the weighted design
//! `Z = W^½X` itself (never of `ZᵀZ`), the kept set by the library's cut-off rule
//! `σ > cutoff · σ_max · (rows + B) · ε` (ε = f64::EPSILON: the rule defines the estimator, it is not
//! the arithmetic's precision) evaluated on the double-double σ, and
//! `J = (1/n_u) ‖S_U L̂‖²_F` with `L̂ = V_r Σ_r⁻¹ U_rᵀ W^½` and `S_U` the pool's rows `√w ψ̂ᵀ`: a sum
//! of squares, so the double-double value cannot cancel.

use faer::linalg::matmul::matmul;
use faer::{fx128, Accum, Mat, Par};
use nalgebra::DMatrix;

/// A double-double number as its two f64 parts (hi + lo).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dd {
    /// The leading part (the f64 nearest the value).
    pub hi: f64,
    /// The trailing part.
    pub lo: f64,
}

impl From<fx128> for Dd {
    fn from(q: fx128) -> Self {
        Dd { hi: q.0, lo: q.1 }
    }
}

/// J at one cut-off multiplier.
#[derive(Clone, Debug)]
pub struct AtCutoff {
    /// The multiplier.
    pub cutoff: f64,
    /// The tolerance `cutoff · σ_max · (rows + B) · ε` (double-double).
    pub tol: Dd,
    /// σ_max over the smallest kept σ: the condition number of the truncated design, whose
    /// product with ε is the first-order relative error scale of an f64 J.
    pub kappa: f64,
    /// The number of singular values above it.
    pub rank: usize,
    /// Singular values within a factor 10 of the tolerance: `tol/10 ≤ σ ≤ 10 tol`.
    pub near: usize,
    /// min over j of |log10(σ_j / tol)|: how close the closest truncation decision is.
    pub margin_decades: f64,
    /// J (double-double).
    pub j: Dd,
}

/// Everything the double-double path gives for one design.
#[derive(Clone, Debug)]
pub struct Extended {
    /// The singular values of `W^½X`, nonincreasing (leading parts).
    pub sigma: Vec<f64>,
    /// One entry per cut-off, in the order asked.
    pub cuts: Vec<AtCutoff>,
    /// `‖Z − UΣVᵀ‖_F / ‖Z‖_F` of the double-double SVD (its backward error).
    pub svd_residual: f64,
    /// `max(‖UᵀU − I‖_max, ‖VᵀV − I‖_max)`.
    pub orthogonality: f64,
}

fn dd(x: f64) -> fx128 {
    fx128::from(x)
}

/// `diag(√w) X` in double-double (√w in double-double).
fn weighted(x: &DMatrix<f64>, w: &[f64]) -> Mat<fx128> {
    let sw: Vec<fx128> = w.iter().map(|&wi| dd(wi).sqrt()).collect();
    Mat::from_fn(x.nrows(), x.ncols(), |i, j| dd(x[(i, j)]) * sw[i])
}

fn sum_squares(m: &Mat<fx128>) -> fx128 {
    let mut s = fx128::from(0.0);
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let v = m[(i, j)];
            s += v * v;
        }
    }
    s
}

/// The double-double J of the estimator fitted on `(x, w)` (one block, λ = 0), with Û over the
/// `pool` blocks `(ψ̂ rows, weights)`, at each multiplier of `cutoffs`.
pub fn criterion(x: &DMatrix<f64>, w: &[f64], pool: &[(&DMatrix<f64>, &[f64])], cutoffs: &[f64]) -> Extended {
    let (n, b) = x.shape();
    let z = weighted(x, w);
    let svd = z.thin_svd().expect("the double-double SVD converges");
    let (u, v) = (svd.U(), svd.V());
    let p = n.min(b);
    let s: Vec<fx128> = (0..p).map(|j| svd.S().column_vector()[j]).collect();
    for pair in s.windows(2) {
        assert!(pair[0] >= pair[1], "faer's singular values come nonincreasing");
    }

    // Backward error and orthogonality of the factorisation, in double-double.
    let mut us = u.to_owned();
    for j in 0..p {
        for i in 0..n {
            us[(i, j)] *= s[j];
        }
    }
    let mut recon = Mat::<fx128>::zeros(n, b);
    matmul(recon.as_mut(), Accum::Replace, us.as_ref(), v.transpose(), dd(1.0), Par::Seq);
    let diff = Mat::from_fn(n, b, |i, j| recon[(i, j)] - z[(i, j)]);
    let svd_residual = (sum_squares(&diff).0 / sum_squares(&z).0).sqrt();
    let mut orthogonality = 0.0f64;
    for f in [u, v] {
        let mut g = Mat::<fx128>::zeros(p, p);
        matmul(g.as_mut(), Accum::Replace, f.transpose(), f, dd(1.0), Par::Seq);
        for i in 0..p {
            for j in 0..p {
                let e = if i == j { g[(i, j)] - dd(1.0) } else { g[(i, j)] };
                orthogonality = orthogonality.max(e.0.abs());
            }
        }
    }

    // The pool's rows √w ψ̂ᵀ, stacked.
    let n_u: usize = pool.iter().map(|(x, _)| x.nrows()).sum();
    let mut su = Mat::<fx128>::zeros(n_u, b);
    let mut offset = 0;
    for (px, pw) in pool {
        let blk = weighted(px, pw);
        for j in 0..b {
            for i in 0..px.nrows() {
                su[(offset + i, j)] = blk[(i, j)];
            }
        }
        offset += px.nrows();
    }
    // A = S_U V Σ⁻¹ (n_u × p) and C = Uᵀ W^½ (p × n): S_U L̂ = A_r C_r over the kept columns.
    let mut a = Mat::<fx128>::zeros(n_u, p);
    matmul(a.as_mut(), Accum::Replace, su.as_ref(), v, dd(1.0), Par::Seq);
    for j in 0..p {
        let inv = dd(1.0) / s[j];
        for i in 0..n_u {
            a[(i, j)] *= inv;
        }
    }
    let sw: Vec<fx128> = w.iter().map(|&wi| dd(wi).sqrt()).collect();
    let c = Mat::from_fn(p, n, |j, i| u[(i, j)] * sw[i]);

    let eps = dd(f64::EPSILON);
    let scale = s[0] * dd((n + b) as f64) * eps;
    let ranks: Vec<(fx128, usize)> = cutoffs
        .iter()
        .map(|&c| {
            let tol = dd(c) * scale;
            (tol, s.iter().filter(|&&sj| sj > tol).count())
        })
        .collect();
    // Nested kept sets: accumulate A_r C_r from the smallest rank up.
    let mut order: Vec<usize> = (0..cutoffs.len()).collect();
    order.sort_by_key(|&i| ranks[i].1);
    let mut m = Mat::<fx128>::zeros(n_u, n);
    let mut done = 0;
    let mut js = vec![dd(0.0); cutoffs.len()];
    for &i in &order {
        let r = ranks[i].1;
        if r > done {
            matmul(
                m.as_mut(),
                Accum::Add,
                a.as_ref().subcols(done, r - done),
                c.as_ref().subrows(done, r - done),
                dd(1.0),
                Par::Seq,
            );
            done = r;
        }
        js[i] = sum_squares(&m) / dd(n_u as f64);
    }

    let cuts = cutoffs
        .iter()
        .enumerate()
        .map(|(i, &cutoff)| {
            let (tol, rank) = ranks[i];
            let ten = dd(10.0);
            let near = s.iter().filter(|&&sj| sj >= tol / ten && sj <= tol * ten).count();
            let margin_decades = s
                .iter()
                .map(|&sj| if sj.0 > 0.0 { (sj / tol).0.log10().abs() } else { f64::INFINITY })
                .fold(f64::INFINITY, f64::min);
            let kappa = (s[0] / s[rank - 1]).0;
            AtCutoff { cutoff, tol: tol.into(), kappa, rank, near, margin_decades, j: js[i].into() }
        })
        .collect();
    Extended { sigma: s.iter().map(|q| q.0).collect(), cuts, svd_residual, orthogonality }
}
