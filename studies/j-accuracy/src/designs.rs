//! The real designs: a trial of the Learner with `Strategy::Active`, then every reward-free draw of
//! every iteration rebuilt exactly as `mean_criterion` makes it (the same stream
//! `seed.stream(Purpose::Criterion, l · R_J + r)`, the candidates' `collect` calls one after
//! another on it), its `CriterionBlocks`, and for each candidate J by the library in both f64 forms
//! and by the double-double path, at each cut-off multiplier. The library's own J̄ (norm form, the
//! run's cut-off) must equal the trial's recorded `log.criterion` bit for bit, or the study stops.

use std::io::Write;
use std::path::Path;

use activepi::learning::basis::Basis;
use activepi::learning::criterion::{generalization_error_estimate, JForm, SecondMoment};
use activepi::learning::criterion::{CriterionBlocks, JMode};
use activepi::learning::dataset::{collect, Dataset};
use activepi::learning::environment::{Environment, State};
use activepi::learning::iteration::{Learner, Strategy};
use activepi::learning::least_squares::{Regression, Regularisation};
use activepi::learning::policy::Policy;
use activepi::learning::rng::{Purpose, TrialSeed};

use crate::extended::{self, Extended};

/// The cut-off multipliers studied (the first is the library's default, 1).
pub const CUTOFFS: [f64; 3] = [1.0, 1e2, 1e4];

/// J of one candidate design at one cut-off, by every path.
#[derive(Clone, Debug)]
pub struct Cut {
    /// The double-double J, its rank and how close its truncation decisions are.
    pub ext: extended::AtCutoff,
    /// The library's f64 norm form `(1/n)‖R_U L̂‖²_F`.
    pub norm: f64,
    /// The library's f64 elementwise trace `Σ Û∘L̂L̂ᵀ`.
    pub trace: f64,
    /// The f64 fit's numerical rank.
    pub rank_f64: usize,
}

/// One candidate design of one draw.
#[derive(Clone, Debug)]
pub struct Design {
    /// `batting` or `chain`.
    pub task: &'static str,
    /// The trial index (below the task's master seed).
    pub trial: u64,
    /// l, 1-based.
    pub iteration: usize,
    /// r, 0-based.
    pub draw: usize,
    /// k, 0-based.
    pub candidate: usize,
    /// Rows of the fitted design and B.
    pub rows: usize,
    /// B.
    pub b: usize,
    /// σ_max / σ_min of `W^½X` (double-double σ).
    pub condition: f64,
    /// One entry per [`CUTOFFS`].
    pub cuts: Vec<Cut>,
    /// The double-double SVD's backward error and orthogonality.
    pub svd_residual: f64,
    /// See [`Extended::orthogonality`].
    pub orthogonality: f64,
    /// `‖R − UΣVᵀ‖_F / ‖R‖_F` of the f64 SVD that the library's minimum-norm path takes of the
    /// design's QR triangle (nalgebra's `try_svd` with the library's tolerance 5ε), rebuilt here.
    pub triangle_svd_residual: f64,
}

/// The backward error of the f64 SVD of the Householder QR triangle of `W^½X`, as
/// `least_squares::MinNorm` computes it (nalgebra's QR, `try_svd` with tolerance 5ε and the
/// library's iteration limit).
pub fn triangle_svd_residual(x: &nalgebra::DMatrix<f64>, w: &[f64]) -> f64 {
    let mut z = x.clone();
    for (mut row, wi) in z.row_iter_mut().zip(w) {
        row *= wi.sqrt();
    }
    let r = z.qr().r();
    let limit = activepi::learning::least_squares::svd_iteration_limit(r.nrows().min(r.ncols()));
    let svd = r.clone().try_svd(true, true, 5.0 * f64::EPSILON, limit).expect("the f64 SVD converges");
    (svd.recompose().expect("U and Vᵀ") - &r).norm() / r.norm()
}

/// One task's trial: its designs, in (iteration, draw, candidate) order.
pub struct TrialDesigns {
    /// The designs.
    pub designs: Vec<Design>,
    /// Seconds the Learner's trial took, and seconds the rebuild and evaluation took.
    pub seconds: (f64, f64),
}

/// Runs trial `seed` of `learner` on `env` with `Strategy::Active` and evaluates every candidate
/// design of every reward-free draw (docs/j-accuracy.md §2). Panics, naming the draw, when the
/// library's recomputed J̄ differs in any bit from the recorded one. With `dump`, writes each draw's
/// blocks and double-double results under it.
pub fn trial<E: Environment>(
    task: &'static str,
    env: &mut E,
    learner: &Learner<E::State>,
    seed: TrialSeed,
    dump: Option<&Path>,
) -> TrialDesigns
where
    E::State: State + 'static,
{
    let start = std::time::Instant::now();
    let records = learner
        .run_trial(env, Strategy::Active, seed, |_, _| Ok(()))
        .unwrap_or_else(|e| panic!("{task} trial {}: the Learner failed: {e}", seed.trial));
    let learn = start.elapsed().as_secs_f64();
    let params = learner.params();
    assert_eq!(params.j_mode, JMode::Candidate, "the study rebuilds candidate-mode draws only");
    let basis: &dyn Basis<E::State> = learner.basis().as_ref();
    let run_reg = params.fit.regularisation();
    assert_eq!(run_reg.ridge, 0.0, "the study is of the minimum-norm estimator (λ = 0)");
    assert_eq!(run_reg.cutoff, CUTOFFS[0], "the run's cut-off is the first studied");
    let mut designs = Vec::new();
    for l in 1..=params.iterations {
        let pi: &Policy<E::State> = &records[l - 1].policy;
        let candidates: Vec<Policy<E::State>> = params.candidates.iter().map(|c| pi.candidate(c)).collect();
        let mut total = vec![0.0; candidates.len()];
        for r in 0..params.criterion_repeats {
            let mut rng = seed.stream(Purpose::Criterion, (l * params.criterion_repeats + r) as u64);
            let fresh: Vec<Dataset<E::State>> = candidates
                .iter()
                .map(|c| {
                    collect(env, c, params.episodes, params.steps, false, &mut rng)
                        .unwrap_or_else(|f| panic!("{task} trial {} l={l} r={r}: collect failed: {f:?}", seed.trial))
                })
                .collect();
            let blocks = CriterionBlocks::new(basis, pi, &fresh, &[], &params.criterion());
            let pool = blocks.pool();
            let u_norm = SecondMoment::new(&pool, JForm::Norm);
            let u_trace = SecondMoment::new(&pool, JForm::Trace);
            let pool_ext: Vec<(&nalgebra::DMatrix<f64>, &[f64])> =
                pool.iter().map(|blk| (&blk.x, blk.w.as_slice())).collect();
            // `k` names the candidate in `blocks`, `total` and the design alike.
            #[allow(clippy::needless_range_loop)]
            for k in 0..candidates.len() {
                let fitted = blocks.fitted(k);
                let j_at = |u: &SecondMoment, reg: Regularisation| {
                    generalization_error_estimate(u, &fitted, reg)
                        .unwrap_or_else(|f| panic!("{task} trial {} l={l} r={r} k={k}: J failed: {f}", seed.trial))
                        .0
                };
                total[k] += j_at(&u_norm, run_reg);
                let blk = &blocks.fresh[k];
                let ext: Extended = extended::criterion(&blk.x, &blk.w, &pool_ext, &CUTOFFS);
                let cuts = CUTOFFS
                    .iter()
                    .zip(&ext.cuts)
                    .map(|(&cutoff, e)| {
                        let reg = Regularisation { ridge: 0.0, cutoff };
                        let rank_f64 = Regression::new(&fitted, reg).expect("the fit factorises").rank();
                        Cut { ext: e.clone(), norm: j_at(&u_norm, reg), trace: j_at(&u_trace, reg), rank_f64 }
                    })
                    .collect();
                let smallest = ext.sigma.last().copied().unwrap_or(0.0);
                designs.push(Design {
                    task,
                    trial: seed.trial,
                    iteration: l,
                    draw: r,
                    candidate: k,
                    rows: blk.x.nrows(),
                    b: blk.x.ncols(),
                    condition: ext.sigma[0] / smallest,
                    cuts,
                    svd_residual: ext.svd_residual,
                    orthogonality: ext.orthogonality,
                    triangle_svd_residual: triangle_svd_residual(&blk.x, &blk.w),
                });
            }
            if let Some(dir) = dump {
                dump_draw(dir, task, seed, l, r, &pool_ext, &designs[designs.len() - candidates.len()..])
                    .unwrap_or_else(|e| panic!("writing the dump under {}: {e}", dir.display()));
            }
        }
        let mean: Vec<f64> = total.iter().map(|t| t / params.criterion_repeats as f64).collect();
        let recorded = &records[l].log.criterion;
        let same = mean.len() == recorded.len() && mean.iter().zip(recorded).all(|(a, b)| a.to_bits() == b.to_bits());
        if !same {
            eprintln!(
                "SELF-CHECK FAILED: {task} trial {} iteration {l}: recomputed J̄ {mean:?} != recorded {recorded:?}",
                seed.trial
            );
            panic!("the rebuilt draws do not reproduce the run's J̄ bit for bit");
        }
    }
    TrialDesigns { designs, seconds: (learn, start.elapsed().as_secs_f64() - learn) }
}

/// One draw's blocks and results under `dir/<task>/`: a little-endian binary of the blocks
/// (`u64` count of blocks, then per block `u64` rows, `u64` B, the rows × B design column-major,
/// the rows weights, all f64) and a text line per candidate and cut-off with the double-double J
/// (hi, lo), for `check_mpmath.py`.
fn dump_draw(
    dir: &Path,
    task: &str,
    seed: TrialSeed,
    l: usize,
    r: usize,
    pool: &[(&nalgebra::DMatrix<f64>, &[f64])],
    designs: &[Design],
) -> std::io::Result<()> {
    let dir = dir.join(task);
    std::fs::create_dir_all(&dir)?;
    let stem = format!("s{}-t{:03}-l{l}-r{r}", seed.master, seed.trial);
    let mut bin = std::io::BufWriter::new(std::fs::File::create(dir.join(format!("{stem}.bin")))?);
    bin.write_all(&(pool.len() as u64).to_le_bytes())?;
    for (x, w) in pool {
        bin.write_all(&(x.nrows() as u64).to_le_bytes())?;
        bin.write_all(&(x.ncols() as u64).to_le_bytes())?;
        for v in x.as_slice().iter().chain(w.iter()) {
            bin.write_all(&v.to_le_bytes())?;
        }
    }
    bin.flush()?;
    let mut txt = std::io::BufWriter::new(std::fs::File::create(dir.join(format!("{stem}.txt")))?);
    writeln!(txt, "candidate,cutoff,rank,j_hi,j_lo,norm_f64,trace_f64")?;
    for d in designs {
        for c in &d.cuts {
            writeln!(
                txt,
                "{},{:?},{},{:?},{:?},{:?},{:?}",
                d.candidate, c.ext.cutoff, c.ext.rank, c.ext.j.hi, c.ext.j.lo, c.norm, c.trace
            )?;
        }
    }
    txt.flush()
}
