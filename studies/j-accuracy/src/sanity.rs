//! Checks of the double-double path before it is trusted (docs/j-accuracy.md §2.3): on random
//! well-conditioned designs it must equal the textbook `L̂ = (XᵀWX)⁻¹XᵀW`, `J = tr(Û L̂L̂ᵀ)`
//! computed in f64 and the library's f64 norm form; on a design with an exactly repeated column
//! (a spectrum with a gap far below every cut-off) it must drop one direction at every cut-off and
//! equal the textbook J of the design without the repeated column (the fitted values, and so J,
//! do not depend on how the minimum-norm solution splits weight between equal columns); and its
//! SVD must reconstruct the design and be orthogonal to double-double rounding.

use activepi::learning::criterion::{generalization_error_estimate, JForm, SecondMoment};
use activepi::learning::least_squares::{Regularisation, WeightedBlock};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::designs::CUTOFFS;
use crate::extended;

/// One check: its name, the measured value, the bound it must stay below.
pub struct Check {
    /// What was checked.
    pub name: String,
    /// The measured value.
    pub value: f64,
    /// The bound.
    pub bound: f64,
}

impl Check {
    /// True when the value is within the bound.
    pub fn passed(&self) -> bool {
        self.value <= self.bound
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The textbook J in f64: `L̂ = (XᵀWX)⁻¹XᵀW` by Cholesky, `Û = (1/n_u) Σ_pool XᵀWX`, `Σ Û∘L̂L̂ᵀ`.
fn textbook(x: &DMatrix<f64>, w: &[f64], pool: &[(DMatrix<f64>, Vec<f64>)]) -> f64 {
    let xtw = DMatrix::from_fn(x.ncols(), x.nrows(), |i, j| x[(j, i)] * w[j]);
    let a = &xtw * x;
    let lhat = a.cholesky().expect("a well-conditioned normal matrix").solve(&xtw);
    let b = x.ncols();
    let mut u = DMatrix::<f64>::zeros(b, b);
    let mut n_u = 0;
    for (px, pw) in pool {
        let ptw = DMatrix::from_fn(b, px.nrows(), |i, j| px[(j, i)] * pw[j]);
        u += ptw * px;
        n_u += px.nrows();
    }
    u /= n_u as f64;
    u.component_mul(&(&lhat * lhat.transpose())).sum()
}

fn random_blocks(rng: &mut ChaCha8Rng, blocks: usize, n: usize, b: usize) -> Vec<(DMatrix<f64>, Vec<f64>)> {
    (0..blocks)
        .map(|_| {
            let x = DMatrix::from_fn(n, b, |_, _| rng.random_range(-1.0..1.0));
            let w = (0..n).map(|_| rng.random_range(0.2..3.0)).collect();
            (x, w)
        })
        .collect()
}

fn library_norm(x: &DMatrix<f64>, w: &[f64], pool: &[(DMatrix<f64>, Vec<f64>)]) -> f64 {
    let pool_blocks: Vec<WeightedBlock> = pool.iter().map(|(x, w)| WeightedBlock::new(x.clone(), w.clone())).collect();
    let refs: Vec<&WeightedBlock> = pool_blocks.iter().collect();
    let u = SecondMoment::new(&refs, JForm::Norm);
    let fitted = WeightedBlock::new(x.clone(), w.to_vec());
    generalization_error_estimate(&u, &[&fitted], Regularisation { ridge: 0.0, cutoff: 1.0 }).expect("J").0
}

/// Every check, in order.
pub fn checks() -> Vec<Check> {
    let mut out = Vec::new();
    let mut rng = ChaCha8Rng::seed_from_u64(32);
    for (i, (n, b, blocks)) in [(240, 110, 3), (25, 12, 2), (60, 20, 3), (240, 110, 3)].into_iter().enumerate() {
        let pool = random_blocks(&mut rng, blocks, n, b);
        let (x, w) = (&pool[0].0, &pool[0].1);
        let refs: Vec<(&DMatrix<f64>, &[f64])> = pool.iter().map(|(x, w)| (x, w.as_slice())).collect();
        let ext = extended::criterion(x, w, &refs, &CUTOFFS);
        let j = ext.cuts[0].j.hi;
        let cond = ext.sigma[0] / ext.sigma.last().unwrap();
        let tag = format!("random design {}: {n}x{b}, condition {cond:.1}", i + 1);
        out.push(Check {
            name: format!("{tag}: |J_ext - J_textbook_f64| / J"),
            value: rel(j, textbook(x, w, &pool)),
            bound: 1e-12,
        });
        out.push(Check {
            name: format!("{tag}: |J_ext - J_library_norm_f64| / J"),
            value: rel(j, library_norm(x, w, &pool)),
            bound: 1e-12,
        });
        out.push(Check {
            name: format!("{tag}: full rank at every cut-off (B - rank)"),
            value: ext.cuts.iter().map(|c| (b - c.rank) as f64).sum(),
            bound: 0.0,
        });
        out.push(Check {
            name: format!("{tag}: SVD backward error ||Z - U S V^T|| / ||Z||"),
            value: ext.svd_residual,
            bound: 1e-28,
        });
        out.push(Check {
            name: format!("{tag}: SVD orthogonality max |U^T U - I|, |V^T V - I|"),
            value: ext.orthogonality,
            bound: 1e-28,
        });
    }
    // A repeated column: rank B - 1 with a gap far below every cut-off.
    let (n, b) = (120, 30);
    let mut pool = random_blocks(&mut rng, 3, n, b);
    for (x, _) in pool.iter_mut() {
        let first = x.column(0).into_owned();
        x.set_column(b - 1, &first);
    }
    let refs: Vec<(&DMatrix<f64>, &[f64])> = pool.iter().map(|(x, w)| (x, w.as_slice())).collect();
    let ext = extended::criterion(&pool[0].0, &pool[0].1, &refs, &CUTOFFS);
    let reduced: Vec<(DMatrix<f64>, Vec<f64>)> =
        pool.iter().map(|(x, w)| (x.columns(0, b - 1).into_owned(), w.clone())).collect();
    let j0 = ext.cuts[0].j.hi;
    let tag = format!("repeated column {n}x{b}");
    out.push(Check {
        name: format!("{tag}: |J_ext - J_textbook_f64(without the repeat)| / J"),
        value: rel(j0, textbook(&reduced[0].0, &reduced[0].1, &reduced)),
        bound: 1e-12,
    });
    out.push(Check {
        name: format!("{tag}: rank B - 1 at every cut-off (|rank - (B - 1)| summed)"),
        value: ext.cuts.iter().map(|c| (c.rank as f64 - (b - 1) as f64).abs()).sum(),
        bound: 0.0,
    });
    out.push(Check {
        name: format!("{tag}: J_ext the same at every cut-off (max rel. difference)"),
        value: ext.cuts.iter().map(|c| ((c.j.hi - j0) + (c.j.lo - ext.cuts[0].j.lo)).abs() / j0).fold(0.0, f64::max),
        bound: 1e-25,
    });
    out.push(Check {
        name: format!("{tag}: |J_ext - J_library_norm_f64| / J"),
        value: rel(j0, library_norm(&pool[0].0, &pool[0].1, &pool)),
        bound: 1e-10,
    });
    out
}
