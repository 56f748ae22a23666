//! The minimum-norm least-squares solver of the λ = 0 default (docs/method.md §1.4): it agrees with
//! the SVD of the whole design; its answer does not depend on the cut-off that defines "minimum
//! norm" where the spectrum has a gap, and does on the paper's batting basis, whose spectrum has
//! none; it is the minimum-norm solution where the design is rank-deficient; λ = 0 always takes it. The designs are those the experiments meet: the paper's wide Gaussians on batting-like
//! states (condition number about 1e7), and tabular chain-walk designs with unvisited pairs.

use activepi::learning::basis::GaussianBasis;
use activepi::learning::least_squares::{
    iw_least_squares, reference_min_norm, MinNorm, Regression, Regularisation, Solver, WeightedBlock,
};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};

/// The paper's batting basis (54 centres × 2 actions + 2 constants, σ = 3π/2) evaluated on `n`
/// random states spread over a swing's range, each with a random action.
fn batting_like_design(n: usize, seed: u64) -> DMatrix<f64> {
    use std::f64::consts::{FRAC_PI_4, PI};
    let axes = vec![vec![-FRAC_PI_4, 0.0], vec![-PI, 0.0, PI], vec![-FRAC_PI_4, 0.0, FRAC_PI_4], vec![-PI, 0.0, PI]];
    let basis = GaussianBasis::grid(&axes, 1.5 * PI, 2).unwrap();
    let b = 2 * (basis.num_centres() + 1);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut x = DMatrix::zeros(n, b);
    let mut row = vec![0.0; b];
    for i in 0..n {
        let s = [
            rng.random_range(0.0..0.8),
            rng.random_range(-4.0..3.0),
            rng.random_range(-0.8..0.8),
            rng.random_range(-18.0..13.0),
        ];
        basis.eval(&s, rng.random_range(0..2), &mut row);
        x.row_mut(i).copy_from_slice(&row);
    }
    x
}

/// A tabular design of 10 states × 2 actions in which some pairs never occur (zero columns) and
/// two columns are equal: rank-deficient, as the chain walk's 50-sample fits often are.
fn rank_deficient_design(seed: u64) -> DMatrix<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut x = DMatrix::zeros(50, 21);
    for i in 0..50 {
        let col = rng.random_range(0..14); // columns 14..20 never occur
        x[(i, col)] = 1.0;
        x[(i, 20)] = x[(i, 3)]; // column 20 repeats column 3
    }
    x
}

fn rewards(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| rng.random_range(-1.0..2.0)).collect()
}

fn max_rel_diff(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1e-300)
}

#[test]
fn min_norm_agrees_with_the_svd_of_the_whole_design() {
    // Tolerance: the designs' condition numbers times a few ε (1e7 × 1e-16 here), with margin.
    for seed in 0..4 {
        let z = batting_like_design(240, seed);
        let y = rewards(240, seed + 100);
        let fast = MinNorm::new(z.clone()).unwrap();
        let (reference, rank) = reference_min_norm(z.clone(), &y, 1.0).unwrap();
        assert_eq!(fast.rank(), rank, "seed {seed}");
        let theta = fast.solve(&y);
        assert!(max_rel_diff(&theta, &reference) < 1e-6, "seed {seed}: {}", max_rel_diff(&theta, &reference));
        // Both fit the data equally well: the residuals agree to rounding.
        let (r_fast, r_ref) =
            ((&z * &theta) - DVector::from_column_slice(&y), (&z * &reference) - DVector::from_column_slice(&y));
        assert!((r_fast.norm() - r_ref.norm()).abs() <= 1e-9 * r_ref.norm(), "seed {seed}");
    }
    let z = rank_deficient_design(5);
    let y = rewards(50, 6);
    let (reference, rank) = reference_min_norm(z.clone(), &y, 1.0).unwrap();
    let fast = MinNorm::new(z).unwrap();
    assert_eq!((fast.rank(), rank), (14, 14), "14 occurring columns, one of them repeated");
    assert!(max_rel_diff(&fast.solve(&y), &reference) < 1e-12);
}

#[test]
fn where_the_spectrum_has_a_gap_the_cut_off_does_not_matter() {
    // The chain walk's rank-deficient designs: exact zeros, then a gap of many decades.
    let (z, y) = (rank_deficient_design(13), rewards(50, 14));
    let at_default = MinNorm::new(z.clone()).unwrap();
    let theta = at_default.solve(&y);
    // Below × 0.1 the cut-off reaches the rounding noise of the exactly-zero directions (about ε
    // σ_max); above the gap it reaches real ones.
    for cutoff in [0.1, 10.0, 1e3, 1e5, 1e8] {
        let other = MinNorm::with_cutoff(z.clone(), cutoff).unwrap();
        assert_eq!(other.rank(), at_default.rank(), "rank at cut-off × {cutoff}");
        assert!(max_rel_diff(&other.solve(&y), &theta) < 1e-12, "θ moves at cut-off × {cutoff}");
    }
    // A cut-off above the gap does change it: the test can fail.
    assert!(MinNorm::with_cutoff(z, 1e15).unwrap().rank() < at_default.rank());
}

#[test]
fn on_the_paper_batting_basis_the_spectrum_has_no_gap() {
    // docs/method.md §1.4: the singular values of W^½X fall steadily, about a decade per eight,
    // from σ_max to the bottom of the spectrum (about 1e-13 σ_max on the designs of a Figure 6
    // trial, 1e-11 on these uniformly spread states). The default cut-off (σ_max · (rows + B) · ε,
    // about 8e-14 σ_max) sits at that bottom, and every larger one drops directions: θ̂ depends on
    // it, and the fit of the data worsens as directions go.
    let (z, y) = (batting_like_design(240, 11), rewards(240, 12));
    let at_default = MinNorm::new(z.clone()).unwrap();
    let residual = |m: &MinNorm| ((&z * m.solve(&y)) - DVector::from_column_slice(&y)).norm();
    let ranks: Vec<usize> =
        [1e2, 1e4, 1e6, 1e8].iter().map(|&c| MinNorm::with_cutoff(z.clone(), c).unwrap().rank()).collect();
    assert!(ranks.windows(2).all(|w| w[1] < w[0]), "ranks {ranks:?} fall with every 100× of the cut-off");
    // Dropping directions can only worsen the fit: the residual grows with the cut-off.
    let residuals: Vec<f64> =
        [1.0, 1e4, 1e6, 1e8].iter().map(|&c| residual(&MinNorm::with_cutoff(z.clone(), c).unwrap())).collect();
    assert!(residuals.windows(2).all(|w| w[1] >= w[0] * (1.0 - 1e-12)), "residuals {residuals:?}");
    assert!(residuals[0] <= residual(&at_default) * (1.0 + 1e-12));
}

#[test]
fn a_rank_deficient_fit_is_the_minimum_norm_solution() {
    let z = rank_deficient_design(21);
    let y = rewards(50, 22);
    let theta = MinNorm::new(z.clone()).unwrap().solve(&y);
    // Columns that never occur get 0, and two equal columns share their weight equally.
    assert!((14..20).all(|j| theta[j] == 0.0 || theta[j].abs() < 1e-14), "{theta}");
    assert!((theta[3] - theta[20]).abs() < 1e-12, "{} vs {}", theta[3], theta[20]);
    // The residual is orthogonal to every column (a least-squares solution).
    let residual = &z * &theta - DVector::from_column_slice(&y);
    assert!((z.transpose() * residual).amax() < 1e-12);
}

#[test]
fn lambda_zero_always_takes_the_minimum_norm_path_and_j_uses_it() {
    // A well-conditioned design: λ > 0 takes Cholesky, λ = 0 still the minimum-norm path.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let x = DMatrix::from_fn(60, 4, |_, _| rng.random_range(-1.0..1.0));
    let w: Vec<f64> = (0..60).map(|i| 0.5 + (i % 3) as f64 * 0.25).collect();
    let y = rewards(60, 4);
    let block = WeightedBlock::new(x.clone(), w.clone());
    assert_eq!(iw_least_squares(&[&block], &y, Regularisation::ridge(1e-3)).unwrap().solver, Solver::Cholesky);
    let fit = iw_least_squares(&[&block], &y, Regularisation::ridge(0.0)).unwrap();
    assert_eq!((fit.solver, fit.rank), (Solver::Svd, 4));
    // θ̂ = (XᵀWX)⁻¹XᵀWr for a full-rank design, and L̂L̂ᵀ = (XᵀWX)⁻¹XᵀW²X(XᵀWX)⁻¹.
    let wm = DMatrix::from_diagonal(&DVector::from_vec(w));
    let gram_inv = (x.transpose() * &wm * &x).try_inverse().unwrap();
    let normal = &gram_inv * x.transpose() * &wm * DVector::from_column_slice(&y);
    assert!(max_rel_diff(&DVector::from_vec(fit.theta), &normal) < 1e-12);
    let lhat_lhat_t = Regression::new(&[&block], Regularisation::ridge(0.0)).unwrap().lhat_lhat_t(&[&block]);
    let expected = &gram_inv * x.transpose() * &wm * &wm * &x * &gram_inv;
    assert!((lhat_lhat_t - &expected).amax() < 1e-12 * expected.amax());
}

#[test]
fn a_solver_is_written_and_read_by_its_one_name_and_an_unknown_name_is_refused() {
    for solver in Solver::ALL {
        let json = serde_json::to_string(&solver).unwrap();
        assert_eq!(json, format!("\"{}\"", solver.name()));
        assert_eq!(serde_json::from_str::<Solver>(&json).unwrap(), solver);
    }
    let e = serde_json::from_str::<Solver>("\"qr\"").unwrap_err().to_string();
    assert!(e.contains("`solver`") && e.contains("qr") && e.contains("cholesky, lu, svd"), "{e}");
}

/// `(1/n) Σ_i w_i ‖L̂ᵀψ_i‖²` over the rows of `u_block`, with `L̂` formed the textbook way:
/// `(XᵀWX + nλI)⁻¹XᵀW` (full rank, so this is also the minimum-norm `L̂` at λ = 0).
fn literal_j(blocks: &[&WeightedBlock], u_block: &WeightedBlock, ridge: f64) -> f64 {
    let x = DMatrix::from_rows(&blocks.iter().flat_map(|b| b.x.row_iter().map(|r| r.into_owned())).collect::<Vec<_>>());
    let w: Vec<f64> = blocks.iter().flat_map(|b| b.w.iter().copied()).collect();
    let n = x.nrows();
    let wm = DMatrix::from_diagonal(&DVector::from_vec(w));
    let a = x.transpose() * &wm * &x + DMatrix::identity(x.ncols(), x.ncols()) * (n as f64 * ridge);
    let lhat = a.try_inverse().unwrap() * x.transpose() * &wm;
    let sum: f64 = u_block
        .x
        .row_iter()
        .zip(&u_block.w)
        .map(|(psi, wi)| wi * (lhat.transpose() * psi.transpose()).norm_squared())
        .sum();
    sum / u_block.len() as f64
}

#[test]
fn j_norm_is_the_weighted_sum_of_squares_on_every_branch_and_equals_the_trace_where_both_are_accurate() {
    use activepi::learning::criterion::{generalization_error_estimate, JForm, SecondMoment};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut block = |rows: usize| {
        let x = DMatrix::from_fn(rows, 5, |_, _| rng.random_range(-1.0..1.0));
        let w: Vec<f64> = (0..rows).map(|_| rng.random_range(0.2..3.0)).collect();
        WeightedBlock::new(x, w)
    };
    let (stored, fresh, pool) = (block(40), block(30), block(90));
    // λ = 0 (minimum norm), λ > 0 well conditioned (Cholesky), one block and two stacked.
    for (ridge, solver) in [(0.0, Solver::Svd), (1e-2, Solver::Cholesky)] {
        for blocks in [vec![&fresh], vec![&stored, &fresh]] {
            let want = literal_j(&blocks, &pool, ridge);
            for form in JForm::ALL {
                let u = SecondMoment::new(&[&pool], form);
                let (j, used) = generalization_error_estimate(&u, &blocks, Regularisation::ridge(ridge)).unwrap();
                assert_eq!(used, solver);
                assert!(
                    (j - want).abs() < 1e-10 * want,
                    "{form:?} λ = {ridge}, {} blocks: {j} against {want}",
                    blocks.len()
                );
            }
        }
    }
    // The λ > 0 fallback to the augmented minimum-norm design (an ill-conditioned normal matrix).
    let x = DMatrix::from_fn(
        30,
        5,
        |i, j| if j == 4 { (i as f64 * 0.1).sin() * 1e-3 } else { ((i * (j + 1)) as f64).cos() },
    );
    let thin = WeightedBlock::new(x, vec![1.0; 30]);
    let reg = Regularisation::ridge(1e-9);
    assert_eq!(Regression::new(&[&thin], reg).unwrap().solver(), Solver::Svd);
    let want = literal_j(&[&thin], &pool, 1e-9);
    let (j, _) = generalization_error_estimate(&SecondMoment::new(&[&pool], JForm::Norm), &[&thin], reg).unwrap();
    assert!((j - want).abs() < 1e-6 * want, "{j} against {want}");
}

#[test]
fn j_norm_is_never_negative_on_the_batting_designs_whose_trace_cancels_below_zero() {
    use activepi::learning::criterion::{generalization_error_estimate, JForm, SecondMoment};
    let (mut negative_traces, mut designs) = (0, 0);
    for seed in 0..12 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(100 + seed);
        // A candidate's 240 rows and the pool of three candidates' 720 reward-free rows, with
        // importance weights spread as the batting experiment's are.
        let mut weights = |n: usize| (0..n).map(|_| 2f64.powf(rng.random_range(-4.0..4.0))).collect::<Vec<f64>>();
        let candidate = WeightedBlock::new(batting_like_design(240, seed), weights(240));
        let pool = WeightedBlock::new(batting_like_design(720, 1000 + seed), weights(720));
        let j = |form| {
            generalization_error_estimate(&SecondMoment::new(&[&pool], form), &[&candidate], Regularisation::ridge(0.0))
                .unwrap()
                .0
        };
        let (norm, trace) = (j(JForm::Norm), j(JForm::Trace));
        assert!(norm >= 0.0, "seed {seed}: J = {norm}");
        negative_traces += usize::from(trace < 0.0);
        designs += 1;
    }
    // The fixture is one where the old form fails: some of its traces are negative.
    assert!(negative_traces >= 1, "no trace below zero in {designs} designs");
}
