//! `--inspect STEM`: one dumped draw in detail (docs/j-accuracy.md §4): per candidate, the
//! double-double J, the library's two f64 forms, J from an f64 SVD of the whole weighted design
//! (nalgebra, no QR first) and from the f64 SVD with the double-double kept set, the weights'
//! range and the singular values of both paths.

use activepi::learning::criterion::{generalization_error_estimate, JForm, SecondMoment};
use activepi::learning::least_squares::{Regularisation, WeightedBlock};
use nalgebra::DMatrix;

use crate::extended;

fn read(stem: &str) -> Vec<WeightedBlock> {
    let bytes = std::fs::read(format!("{stem}.bin")).unwrap_or_else(|e| panic!("{stem}.bin: {e}"));
    let mut at = 0;
    let mut word = || {
        let v = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
        at += 8;
        v
    };
    let count = word();
    let mut blocks = Vec::new();
    for _ in 0..count {
        let (rows, cols) = (word() as usize, word() as usize);
        let mut vals: Vec<f64> = (0..rows * cols + rows).map(|_| f64::from_bits(word())).collect();
        let w = vals.split_off(rows * cols);
        blocks.push(WeightedBlock::new(DMatrix::from_column_slice(rows, cols, &vals), w));
    }
    blocks
}

/// `(1/n_u) ‖S_U Z⁺ W^½‖²_F` with `Z⁺` from nalgebra's SVD of the whole `Z`, keeping the
/// directions `keep` says.
fn direct(blk: &WeightedBlock, pool: &[WeightedBlock], keep: impl Fn(usize, f64) -> bool) -> (f64, Vec<f64>) {
    let sw: Vec<f64> = blk.w.iter().map(|w| w.sqrt()).collect();
    let mut z = blk.x.clone();
    for (mut row, s) in z.row_iter_mut().zip(&sw) {
        row *= *s;
    }
    let svd = z.svd(true, true);
    let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let mut pinv = DMatrix::<f64>::zeros(blk.x.ncols(), blk.x.nrows());
    for (rank, &j) in order.iter().enumerate() {
        let s = svd.singular_values[j];
        if keep(rank, s) {
            pinv += vt.row(j).transpose() * u.column(j).transpose() / s;
        }
    }
    for (mut col, s) in pinv.column_iter_mut().zip(&sw) {
        col *= *s;
    }
    let n_u: usize = pool.iter().map(|b| b.len()).sum();
    let mut j = 0.0;
    for p in pool {
        for (row, w) in p.x.row_iter().zip(&p.w) {
            j += w * (row * &pinv).norm_squared();
        }
    }
    (j / n_u as f64, order.iter().map(|&j| svd.singular_values[j]).collect())
}

/// The same through the Householder QR `Z = QR` and an SVD of the triangle (`try_svd` with
/// `eps`), keeping σ above the rule's tolerance: the library's route, rebuilt from nalgebra.
fn via_qr(blk: &WeightedBlock, pool: &[WeightedBlock], eps: f64) -> (f64, usize, Vec<f64>, f64) {
    let sw: Vec<f64> = blk.w.iter().map(|w| w.sqrt()).collect();
    let mut z = blk.x.clone();
    for (mut row, s) in z.row_iter_mut().zip(&sw) {
        row *= *s;
    }
    let (rows, b) = z.shape();
    let qr = z.qr();
    let (q, r) = (qr.q(), qr.r());
    let m = r.nrows();
    let r_norm = r.norm();
    let r_copy = r.clone();
    let svd = r.try_svd(true, true, eps, 100_000).expect("converges");
    let back = (svd.clone().recompose().expect("U and V^T") - r_copy).norm() / r_norm;
    let smax = svd.singular_values.max();
    let tol = smax * (rows + b) as f64 * f64::EPSILON;
    let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
    let mut pinv_r = DMatrix::<f64>::zeros(b, m);
    let mut rank = 0;
    for (j, &s) in svd.singular_values.iter().enumerate() {
        if s > tol {
            rank += 1;
            pinv_r += vt.row(j).transpose() * u.column(j).transpose() / s;
        }
    }
    let mut lhat = pinv_r * q.transpose();
    for (mut col, s) in lhat.column_iter_mut().zip(&sw) {
        col *= *s;
    }
    let n_u: usize = pool.iter().map(|b| b.len()).sum();
    let mut j = 0.0;
    for p in pool {
        for (row, w) in p.x.row_iter().zip(&p.w) {
            j += w * (row * &lhat).norm_squared();
        }
    }
    let mut sv: Vec<f64> = svd.singular_values.iter().copied().collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    (j / n_u as f64, rank, sv, back)
}

/// Prints the diagnosis of the draw at `stem`.
pub fn inspect(stem: &str) {
    let pool = read(stem);
    let refs: Vec<&WeightedBlock> = pool.iter().collect();
    let pool_ext: Vec<(&DMatrix<f64>, &[f64])> = pool.iter().map(|b| (&b.x, b.w.as_slice())).collect();
    let reg = Regularisation { ridge: 0.0, cutoff: 1.0 };
    for (k, blk) in pool.iter().enumerate() {
        let ext = extended::criterion(&blk.x, &blk.w, &pool_ext, &[1.0]);
        let j_ext = ext.cuts[0].j.hi;
        let lib = |form| generalization_error_estimate(&SecondMoment::new(&refs, form), &[blk], reg).unwrap().0;
        let (rows, b) = blk.x.shape();
        let rank = ext.cuts[0].rank;
        let (j_direct, sigma_f64) = direct(blk, &pool, |_, s| s > 0.0);
        let tol = |s: &[f64]| s[0] * (rows + b) as f64 * f64::EPSILON;
        let t = tol(&sigma_f64);
        let (j_direct_rule, _) = direct(blk, &pool, |_, s| s > t);
        let (j_direct_ext_rank, _) = direct(blk, &pool, |r, _| r < rank);
        let rel = |x: f64| (x - j_ext).abs() / j_ext;
        let (j_qr, rank_qr, sigma_r, back) = via_qr(blk, &pool, 5.0 * f64::EPSILON);
        let (j_qr_tight, rank_qr_tight, _, back_tight) = via_qr(blk, &pool, f64::EPSILON);
        let (wmin, wmax) = blk.w.iter().fold((f64::INFINITY, 0.0f64), |(a, c), &w| (a.min(w), c.max(w)));
        println!("candidate {}: {rows} x {b}, weights {wmin:.3e} .. {wmax:.3e}, rank (ext) {rank}", k + 1);
        println!("  J ext                     {j_ext:.15e}");
        println!("  J library norm            {:.15e}  rel {:.2e}", lib(JForm::Norm), rel(lib(JForm::Norm)));
        println!("  J library trace           {:.15e}  rel {:.2e}", lib(JForm::Trace), rel(lib(JForm::Trace)));
        println!("  J f64 SVD of Z, the rule  {j_direct_rule:.15e}  rel {:.2e}", rel(j_direct_rule));
        println!("  J f64 SVD of Z, ext rank  {j_direct_ext_rank:.15e}  rel {:.2e}", rel(j_direct_ext_rank));
        println!("  J f64 SVD of Z, all σ > 0 {j_direct:.15e}  rel {:.2e}", rel(j_direct));
        println!(
            "  J f64 QR + SVD(R) 5ε      {j_qr:.15e}  rel {:.2e}  rank {rank_qr}  ||R - U S V^T|| / ||R|| = {back:.1e}",
            rel(j_qr)
        );
        println!("  J f64 QR + SVD(R) 1ε      {j_qr_tight:.15e}  rel {:.2e}  rank {rank_qr_tight}  ||R - U S V^T|| / ||R|| = {back_tight:.1e}", rel(j_qr_tight));
        println!(
            "  σ / σ_max (f64 R): {:?}",
            sigma_r.iter().map(|s| format!("{:.3e}", s / sigma_r[0])).collect::<Vec<_>>()
        );
        println!(
            "  σ / σ_max (ext): {:?}",
            ext.sigma.iter().map(|s| format!("{:.3e}", s / ext.sigma[0])).collect::<Vec<_>>()
        );
        println!(
            "  σ / σ_max (f64): {:?}",
            sigma_f64.iter().map(|s| format!("{:.3e}", s / sigma_f64[0])).collect::<Vec<_>>()
        );
    }
}
