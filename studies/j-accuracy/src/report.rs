//! The tables: per task and cut-off, the relative error of each f64 form against the
//! double-double J, the truncation decisions, and the AL decisions (argmin over the candidates of
//! J̄ over the draws).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use faer::fx128;

use crate::designs::{Design, CUTOFFS};

/// The two f64 forms.
pub const FORMS: [&str; 2] = ["norm", "trace"];

fn rel(f64_value: f64, ext: f64) -> f64 {
    (f64_value - ext).abs() / ext.abs()
}

fn form_value(c: &crate::designs::Cut, form: &str) -> f64 {
    match form {
        "norm" => c.norm,
        _ => c.trace,
    }
}

/// Order statistics of a sample: the median (mean of the middle two for an even count), the 95th
/// percentile by the nearest rank (the ⌈0.95 n⌉-th smallest), the maximum.
pub fn quantiles(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) };
    let p95 = v[((0.95 * n as f64).ceil() as usize).clamp(1, n) - 1];
    (median, p95, v[n - 1])
}

/// Index of the smallest value, ties to the lowest (as the library's `argmin_lowest`).
fn argmin<T: PartialOrd + Copy>(v: &[T]) -> usize {
    let mut best = 0;
    for (i, x) in v.iter().enumerate().skip(1) {
        if *x < v[best] {
            best = i;
        }
    }
    best
}

/// One AL decision: a (trial, iteration) of a task at one cut-off.
pub struct Decision {
    /// Task, trial, iteration.
    pub key: (&'static str, u64, usize),
    /// The cut-off multiplier.
    pub cutoff: f64,
    /// argmin_k J̄_k (0-based) by the double-double J, the f64 norm form, the f64 trace form.
    pub choice: [usize; 3],
    /// (second smallest − smallest) / smallest of the double-double J̄.
    pub gap: f64,
    /// The double-double J̄_k (leading parts).
    pub jbar_ext: Vec<f64>,
}

/// The decisions of every (task, trial, iteration) at every cut-off. J̄ of an f64 form is summed
/// over the draws in draw order and divided by R_J, as the library does; the double-double J̄ is
/// summed in double-double.
pub fn decisions(designs: &[Design]) -> Vec<Decision> {
    let mut groups: BTreeMap<(&'static str, u64, usize), Vec<&Design>> = BTreeMap::new();
    for d in designs {
        groups.entry((d.task, d.trial, d.iteration)).or_default().push(d);
    }
    let mut out = Vec::new();
    for (key, ds) in groups {
        let candidates = ds.iter().map(|d| d.candidate).max().unwrap() + 1;
        let draws = ds.iter().map(|d| d.draw).max().unwrap() + 1;
        for (ci, &cutoff) in CUTOFFS.iter().enumerate() {
            let mut ext = vec![fx128::from(0.0); candidates];
            let mut norm = vec![0.0; candidates];
            let mut trace = vec![0.0; candidates];
            for r in 0..draws {
                for d in ds.iter().filter(|d| d.draw == r) {
                    let c = &d.cuts[ci];
                    ext[d.candidate] += fx128::from(c.ext.j.hi) + fx128::from(c.ext.j.lo);
                    norm[d.candidate] += c.norm;
                    trace[d.candidate] += c.trace;
                }
            }
            let rj = draws as f64;
            let ext: Vec<fx128> = ext.into_iter().map(|e| e / fx128::from(rj)).collect();
            norm.iter_mut().chain(trace.iter_mut()).for_each(|v| *v /= rj);
            let best = argmin(&ext);
            let second = (0..candidates).filter(|&k| k != best).map(|k| ext[k].0).fold(f64::INFINITY, f64::min);
            out.push(Decision {
                key,
                cutoff,
                choice: [best, argmin(&norm), argmin(&trace)],
                gap: (second - ext[best].0) / ext[best].0,
                jbar_ext: ext.iter().map(|e| e.0).collect(),
            });
        }
    }
    out
}

/// A CSV table: a header and rows of cells.
pub struct Table {
    /// The file name.
    pub file: &'static str,
    /// The column names.
    pub header: Vec<&'static str>,
    /// The rows.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// The CSV text.
    pub fn csv(&self) -> String {
        let mut s = self.header.join(",");
        s.push('\n');
        for r in &self.rows {
            s.push_str(&r.join(","));
            s.push('\n');
        }
        s
    }
}

/// A number in short scientific notation (3 significant digits).
pub fn sci(x: f64) -> String {
    if x == 0.0 {
        "0".to_string()
    } else {
        format!("{x:.2e}")
    }
}

fn cutoff_label(c: f64) -> String {
    format!("{c:e}")
}

/// `accuracy.csv`: per task, cut-off and f64 form, the relative error against the double-double
/// J (median, 95th percentile, maximum), the count above 1e-6, the negative values, and the AL
/// decisions that agree with the double-double argmin.
pub fn accuracy(designs: &[Design], decisions: &[Decision], tasks: &[&'static str]) -> Table {
    let mut rows = Vec::new();
    for &task in tasks {
        let ds: Vec<&Design> = designs.iter().filter(|d| d.task == task).collect();
        for (ci, &cutoff) in CUTOFFS.iter().enumerate() {
            let dec: Vec<&Decision> = decisions.iter().filter(|d| d.key.0 == task && d.cutoff == cutoff).collect();
            for (fi, form) in FORMS.iter().enumerate() {
                let errs: Vec<f64> =
                    ds.iter().map(|d| rel(form_value(&d.cuts[ci], form), d.cuts[ci].ext.j.hi)).collect();
                let negative = ds.iter().filter(|d| form_value(&d.cuts[ci], form) < 0.0).count();
                let over = errs.iter().filter(|&&e| e > 1e-6).count();
                let (median, p95, max) = quantiles(errs);
                let agree = dec.iter().filter(|d| d.choice[fi + 1] == d.choice[0]).count();
                rows.push(vec![
                    task.to_string(),
                    cutoff_label(cutoff),
                    form.to_string(),
                    ds.len().to_string(),
                    sci(median),
                    sci(p95),
                    sci(max),
                    over.to_string(),
                    negative.to_string(),
                    dec.len().to_string(),
                    agree.to_string(),
                ]);
            }
        }
    }
    Table {
        file: "accuracy.csv",
        header: vec![
            "task",
            "cutoff",
            "form",
            "designs",
            "rel_err_median",
            "rel_err_p95",
            "rel_err_max",
            "rel_err_over_1e-6",
            "negative",
            "decisions",
            "decisions_agree",
        ],
        rows,
    }
}

/// `truncation.csv`: per task and cut-off, how close the truncation decisions are (singular values
/// within a factor 10 of the tolerance, and the designs with at least one), the designs whose f64
/// and double-double ranks differ, the double-double rank's range, and the decisions whose
/// double-double J̄ has its two smallest candidates within 1e-6 of each other.
pub fn truncation(designs: &[Design], decisions: &[Decision], tasks: &[&'static str]) -> Table {
    let mut rows = Vec::new();
    for &task in tasks {
        let ds: Vec<&Design> = designs.iter().filter(|d| d.task == task).collect();
        for (ci, &cutoff) in CUTOFFS.iter().enumerate() {
            let near: usize = ds.iter().map(|d| d.cuts[ci].ext.near).sum();
            let designs_near = ds.iter().filter(|d| d.cuts[ci].ext.near > 0).count();
            let differ = ds.iter().filter(|d| d.cuts[ci].rank_f64 != d.cuts[ci].ext.rank).count();
            let ranks: Vec<usize> = ds.iter().map(|d| d.cuts[ci].ext.rank).collect();
            let (lo, hi) = (ranks.iter().min().unwrap(), ranks.iter().max().unwrap());
            let b = ds[0].b.min(ds[0].rows);
            let full = ranks.iter().filter(|&&r| r == b).count();
            let margin = quantiles(ds.iter().map(|d| d.cuts[ci].ext.margin_decades).collect());
            let eps_kappa = quantiles(ds.iter().map(|d| f64::EPSILON * d.cuts[ci].ext.kappa).collect());
            let bad_svd = ds.iter().filter(|d| d.triangle_svd_residual > 1e-12).count();
            let close = decisions.iter().filter(|d| d.key.0 == task && d.cutoff == cutoff && d.gap < 1e-6).count();
            rows.push(vec![
                task.to_string(),
                cutoff_label(cutoff),
                ds.len().to_string(),
                near.to_string(),
                designs_near.to_string(),
                differ.to_string(),
                format!("{lo}"),
                format!("{hi}"),
                full.to_string(),
                format!("{:.3}", margin.0),
                sci(ds.iter().map(|d| d.cuts[ci].ext.margin_decades).fold(f64::INFINITY, f64::min)),
                sci(eps_kappa.0),
                sci(eps_kappa.2),
                bad_svd.to_string(),
                close.to_string(),
            ]);
        }
    }
    Table {
        file: "truncation.csv",
        header: vec![
            "task",
            "cutoff",
            "designs",
            "sigma_within_10x_tol",
            "designs_with_sigma_within_10x",
            "designs_rank_f64_differs",
            "rank_min",
            "rank_max",
            "designs_full_rank",
            "margin_decades_median",
            "margin_decades_min",
            "eps_kappa_median",
            "eps_kappa_max",
            "designs_triangle_svd_residual_over_1e-12",
            "decisions_gap_below_1e-6",
        ],
        rows,
    }
}

/// `decisions.csv`: every AL decision with each path's choice (1-based k) and the double-double J̄.
pub fn decision_table(decisions: &[Decision]) -> Table {
    let rows = decisions
        .iter()
        .map(|d| {
            let mut row = vec![
                d.key.0.to_string(),
                d.key.1.to_string(),
                d.key.2.to_string(),
                cutoff_label(d.cutoff),
                (d.choice[0] + 1).to_string(),
                (d.choice[1] + 1).to_string(),
                (d.choice[2] + 1).to_string(),
                sci(d.gap),
            ];
            let j: Vec<String> = d.jbar_ext.iter().map(|v| format!("{v:.6e}")).collect();
            row.push(j.join(" "));
            row
        })
        .collect();
    Table {
        file: "decisions.csv",
        header: vec!["task", "trial", "iteration", "cutoff", "k_ext", "k_norm", "k_trace", "gap_ext", "jbar_ext"],
        rows,
    }
}

/// `worst.csv`: per task, cut-off and form, the five designs furthest from the double-double J,
/// with their ranks and truncation margin.
pub fn worst(designs: &[Design], tasks: &[&'static str]) -> Table {
    let mut rows = Vec::new();
    for &task in tasks {
        for (ci, &cutoff) in CUTOFFS.iter().enumerate() {
            for form in FORMS {
                let mut ds: Vec<(&Design, f64)> = designs
                    .iter()
                    .filter(|d| d.task == task)
                    .map(|d| (d, rel(form_value(&d.cuts[ci], form), d.cuts[ci].ext.j.hi)))
                    .collect();
                ds.sort_by(|a, b| b.1.total_cmp(&a.1));
                for (d, e) in ds.into_iter().take(5) {
                    let c = &d.cuts[ci];
                    rows.push(vec![
                        task.to_string(),
                        cutoff_label(cutoff),
                        form.to_string(),
                        d.trial.to_string(),
                        d.iteration.to_string(),
                        d.draw.to_string(),
                        (d.candidate + 1).to_string(),
                        sci(e),
                        format!("{:.6e}", c.ext.j.hi),
                        format!("{:.6e}", form_value(c, form)),
                        c.ext.rank.to_string(),
                        c.rank_f64.to_string(),
                        c.ext.near.to_string(),
                        format!("{:.3}", c.ext.margin_decades),
                        sci(f64::EPSILON * c.ext.kappa),
                        sci(d.triangle_svd_residual),
                    ]);
                }
            }
        }
    }
    Table {
        file: "worst.csv",
        header: vec![
            "task",
            "cutoff",
            "form",
            "trial",
            "iteration",
            "draw",
            "k",
            "rel_err",
            "j_ext",
            "j_f64",
            "rank_ext",
            "rank_f64",
            "sigma_within_10x_tol",
            "margin_decades",
            "eps_kappa",
            "triangle_svd_residual_f64",
        ],
        rows,
    }
}

/// The per-design table (not committed: written beside the dump).
pub fn design_table(designs: &[Design]) -> Table {
    let mut rows = Vec::new();
    for d in designs {
        for c in &d.cuts {
            rows.push(vec![
                d.task.to_string(),
                d.trial.to_string(),
                d.iteration.to_string(),
                d.draw.to_string(),
                (d.candidate + 1).to_string(),
                d.rows.to_string(),
                d.b.to_string(),
                sci(d.condition),
                cutoff_label(c.ext.cutoff),
                sci(c.ext.tol.hi),
                c.ext.rank.to_string(),
                c.rank_f64.to_string(),
                c.ext.near.to_string(),
                format!("{:.3}", c.ext.margin_decades),
                sci(c.ext.kappa),
                format!("{:?}", c.ext.j.hi),
                format!("{:?}", c.ext.j.lo),
                format!("{:?}", c.norm),
                format!("{:?}", c.trace),
                sci(d.svd_residual),
                sci(d.orthogonality),
                sci(d.triangle_svd_residual),
            ]);
        }
    }
    Table {
        file: "designs.csv",
        header: vec![
            "task",
            "trial",
            "iteration",
            "draw",
            "k",
            "rows",
            "b",
            "condition",
            "cutoff",
            "tol",
            "rank_ext",
            "rank_f64",
            "sigma_within_10x_tol",
            "margin_decades",
            "kappa_kept",
            "j_ext_hi",
            "j_ext_lo",
            "j_norm",
            "j_trace",
            "svd_residual",
            "svd_orthogonality",
            "triangle_svd_residual_f64",
        ],
        rows,
    }
}

/// The accuracy table as markdown, for stdout and the page.
pub fn markdown(acc: &Table, trunc: &Table) -> String {
    let mut s = String::new();
    writeln!(s, "| task | cut-off | form | designs | rel. err. median | 95th pct | max | > 1e-6 | negative | AL decisions agreeing |").unwrap();
    writeln!(s, "|---|---|---|---|---|---|---|---|---|---|").unwrap();
    for r in &acc.rows {
        writeln!(
            s,
            "| {} | ×{} | {} | {} | {} | {} | {} | {} | {} | {}/{} |",
            r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[10], r[9]
        )
        .unwrap();
    }
    writeln!(s).unwrap();
    writeln!(s, "| task | cut-off | designs | σ within 10× of tol | designs with one | f64 rank differs | rank range (ext) | full rank | margin median (decades) | margin min | ε·κ_r median | ε·κ_r max | f64 triangle SVD residual > 1e-12 | decisions with gap < 1e-6 |").unwrap();
    writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|").unwrap();
    for r in &trunc.rows {
        writeln!(
            s,
            "| {} | ×{} | {} | {} | {} | {} | {}–{} | {} | {} | {} | {} | {} | {} | {} |",
            r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9], r[10], r[11], r[12], r[13], r[14]
        )
        .unwrap();
    }
    s
}
