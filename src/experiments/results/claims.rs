//! The paper's claims as paired tests on a run's trials (docs/batting-study.md §5,
//! docs/chain-walk.md §2.2): each claim is a per-trial difference with its mean, standard error,
//! 95 % interval (normal approximation, `mean ± 1.96 se`) and a verdict — holds, fails, or
//! undecided at this power, with the trials it would take.
//!
//! Two rules keep the tests honest. "The best fixed strategy" is chosen on the even-numbered
//! trials (trial index 0, 2, …) and AL is tested against it on the odd ones only, so the choice
//! cannot flatter AL. Claims made of several comparisons (k = 2 beats each other fixed strategy,
//! AL against each fixed strategy) adjust their p-values with Holm's method.

use serde::Serialize;

use crate::experiments::results::metric::Metric;
use crate::experiments::results::rows::{paired_differences, per_trial, TrialRow};
use crate::learning::iteration::Strategy;
use crate::report::columns::{Columns, Kind};
use crate::report::files::Num;
use crate::report::stats::Stats;

/// The two-sided 95 % normal quantile.
const Z95: f64 = 1.959_963_984_540_054;

#[cfg(feature = "physics")]
/// "Comparable" means AL is at most this fraction of the best fixed strategy's mean below it
/// (a non-inferiority margin).
pub const COMPARABLE_MARGIN: f64 = 0.05;

/// The outcome of one test.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(into = "&'static str")]
pub enum Verdict {
    /// The interval (or Holm-adjusted test) supports the claim.
    Holds,
    /// The interval (or Holm-adjusted test) contradicts it.
    Fails,
    /// Neither, at this number of trials.
    Undecided,
}

impl Verdict {
    /// Its name in `claims.csv` and `summary.json` (serde writes it).
    pub const fn name(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::Fails => "fails",
            Verdict::Undecided => "undecided",
        }
    }
}

impl From<Verdict> for &'static str {
    fn from(v: Verdict) -> Self {
        v.name()
    }
}

/// One row of `claims.csv`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ClaimRow {
    /// The claim, e.g. `curves rise`.
    pub claim: &'static str,
    /// What is compared, e.g. `AL@4 - AL@1` or `k=2 - k=1 @4`.
    pub comparison: String,
    /// Mean of the per-trial values (differences, or the level itself for a range).
    pub mean: Num,
    /// Its standard error.
    pub se: Num,
    /// The 95 % interval.
    pub ci_low: Num,
    /// The 95 % interval.
    pub ci_high: Num,
    /// Trials in the test.
    pub n: usize,
    /// The two-sided p-value against 0 (Holm-adjusted where the claim has several comparisons;
    /// empty for ranges).
    pub p: Option<f64>,
    /// The verdict.
    pub verdict: Verdict,
    /// For an undecided test: the trials of the whole run at which the same mean and spread would
    /// decide it (twice the test half's for the split-half test).
    pub trials_needed: Option<usize>,
}

struct Test {
    stats: Stats,
    lo: f64,
    hi: f64,
    /// The normal quantile of the interval (and of the trials needed): [`Z95`], or a Holm
    /// comparison's adjusted quantile ([`Test::holm_adjusted`]).
    z: f64,
}

impl Test {
    /// The test of `values`; `None` for an empty sample (the claim is then left out).
    fn of(values: &[f64]) -> Option<Self> {
        let stats = Stats::of(values).ok()?;
        Some(Test { stats, lo: stats.mean - Z95 * stats.se, hi: stats.mean + Z95 * stats.se, z: Z95 })
    }

    /// The same test with the interval of a Holm-adjusted comparison whose raw p-value `self.p()`
    /// became `adjusted`: the `1 − 0.05 · p/adjusted` interval (for the smallest p of m comparisons
    /// the Bonferroni `1 − 0.05/m` one), which excludes 0 exactly when `adjusted < 0.05`, so that
    /// the interval and the Holm verdict never disagree (docs/batting-study.md §5). A p that
    /// underflows to 0 takes its step's multiplier `step` (m − rank).
    fn holm_adjusted(self, adjusted: f64, step: usize) -> Self {
        let raw = self.p();
        let factor = if raw > 0.0 { (adjusted / raw).max(1.0) } else { step.max(1) as f64 };
        let z = normal_quantile(1.0 - 0.025 / factor);
        let (mean, se) = (self.stats.mean, self.stats.se);
        Test { lo: mean - z * se, hi: mean + z * se, z, ..self }
    }

    fn p(&self) -> f64 {
        if self.stats.se == 0.0 {
            return if self.stats.mean == 0.0 { 1.0 } else { 0.0 };
        }
        libm::erfc((self.stats.mean / self.stats.se).abs() / std::f64::consts::SQRT_2)
    }

    /// Trials at which the interval would clear `threshold` with the same mean and spread.
    fn trials_to_clear(&self, threshold: f64) -> Option<usize> {
        let gap = (self.stats.mean - threshold).abs();
        // One trial has no spread (std NaN) to project from.
        (gap > 0.0 && self.stats.has_spread()).then(|| ((self.z * self.stats.std / gap).powi(2)).ceil() as usize)
    }

    /// Holds above `threshold`, fails below it, undecided across it.
    fn above(&self, threshold: f64) -> (Verdict, Option<usize>) {
        if self.lo > threshold {
            (Verdict::Holds, None)
        } else if self.hi < threshold {
            (Verdict::Fails, None)
        } else {
            (Verdict::Undecided, self.trials_to_clear(threshold))
        }
    }

    fn row(
        &self,
        claim: &'static str,
        comparison: String,
        p: Option<f64>,
        verdict: (Verdict, Option<usize>),
    ) -> ClaimRow {
        ClaimRow {
            claim,
            comparison,
            mean: Num(self.stats.mean),
            se: Num(self.stats.se),
            ci_low: Num(self.lo),
            ci_high: Num(self.hi),
            n: self.stats.n,
            p,
            verdict: verdict.0,
            trials_needed: verdict.1,
        }
    }
}

/// The standard normal quantile of `probability` in (0, 1).
fn normal_quantile(probability: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, Normal};
    Normal::standard().inverse_cdf(probability)
}

/// Each comparison's Holm step multiplier m − rank, rank 0 for the smallest p (same order as `p`).
fn holm_steps(p: &[f64]) -> Vec<usize> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let mut steps = vec![0; m];
    for (rank, &i) in order.iter().enumerate() {
        steps[i] = m - rank;
    }
    steps
}

/// Holm's step-down adjustment of `p` (same order).
pub fn holm(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let mut adjusted = vec![0.0; m];
    let mut running: f64 = 0.0;
    for (rank, &i) in order.iter().enumerate() {
        running = running.max(((m - rank) as f64 * p[i]).min(1.0));
        adjusted[i] = running;
    }
    adjusted
}

/// Per-trial differences `a@ia − b@ib` over the trials both have, optionally only those `keep`s.
fn differences(
    rows: &[TrialRow],
    metric: Metric,
    (a, ia): (Strategy, usize),
    (b, ib): (Strategy, usize),
    keep: impl Fn(usize) -> bool,
) -> Vec<f64> {
    let mut xs = per_trial(rows, 0, a, ia, metric);
    xs.retain(|(t, _)| keep(*t));
    paired_differences(&xs, &per_trial(rows, 0, b, ib, metric))
}

/// Holm-adjusted tests of `first` against each of `others` at iteration `at`: the claim holds
/// when every adjusted test is positive, fails when any is significantly negative.
fn beats_each(
    rows: &[TrialRow],
    metric: Metric,
    claim: &'static str,
    first: Strategy,
    others: &[Strategy],
    at: usize,
) -> Vec<ClaimRow> {
    let (tests, others): (Vec<Test>, Vec<Strategy>) = others
        .iter()
        .filter_map(|&o| Some((Test::of(&differences(rows, metric, (first, at), (o, at), |_| true))?, o)))
        .unzip();
    let raw: Vec<f64> = tests.iter().map(Test::p).collect();
    let (p, steps) = (holm(&raw), holm_steps(&raw));
    tests
        .into_iter()
        .zip(&others)
        .zip(p.iter().zip(steps))
        .map(|((t, o), (&p, step))| {
            let t = t.holm_adjusted(p, step);
            let verdict = if p < 0.05 && t.stats.mean > 0.0 {
                (Verdict::Holds, None)
            } else if p < 0.05 {
                (Verdict::Fails, None)
            } else {
                (Verdict::Undecided, t.trials_to_clear(0.0).map(|n| n.max(t.stats.n + 1)))
            };
            t.row(claim, format!("{first} - {o} @{at}"), Some(p), verdict)
        })
        .collect()
}

#[cfg(feature = "physics")]
/// Which trials choose "the best fixed strategy" and which test AL against it.
#[derive(Clone, Copy, PartialEq, Eq)]
enum BestFixed {
    /// Chosen on the even trials, tested on the odd ones: the choice cannot flatter AL.
    HeldOut,
    /// Chosen and tested on all trials: the strategy with the highest final mean, which the
    /// held-out choice can miss (and then flatter AL).
    AllTrials,
}

#[cfg(feature = "physics")]
/// AL against the best fixed strategy, chosen by its final mean (on the trials `rule` names):
/// comparable when AL is at most [`COMPARABLE_MARGIN`] of the best's mean below it.
fn active_against_best_fixed(
    rows: &[TrialRow],
    metric: Metric,
    fixed: &[Strategy],
    last: usize,
    rule: BestFixed,
) -> Option<ClaimRow> {
    let chooses = |t: usize| rule == BestFixed::AllTrials || t.is_multiple_of(2);
    let tests = move |t: usize| rule == BestFixed::AllTrials || t % 2 == 1;
    let mean_on = |s: Strategy, keep: &dyn Fn(usize) -> bool| {
        let v: Vec<f64> =
            per_trial(rows, 0, s, last, metric).into_iter().filter(|(t, _)| keep(*t)).map(|(_, x)| x).collect();
        Stats::of(&v).ok().map(|s| s.mean)
    };
    let best = *fixed
        .iter()
        .filter(|s| mean_on(**s, &chooses).is_some())
        .max_by(|a, b| mean_on(**a, &chooses).unwrap().total_cmp(&mean_on(**b, &chooses).unwrap()))?;
    let diffs = differences(rows, metric, (Strategy::Active, last), (best, last), tests);
    if diffs.len() < 2 {
        return None;
    }
    let t = Test::of(&diffs)?;
    let margin = -COMPARABLE_MARGIN * mean_on(best, &tests)?.abs();
    let p = t.p();
    let (verdict, needed) = t.above(margin);
    let (claim, scale) = match rule {
        BestFixed::HeldOut => {
            ("AL comparable to or better than the best fixed (chosen on even trials, tested on odd)", 2)
        }
        BestFixed::AllTrials => ("AL comparable to or better than the best fixed (chosen and tested on all trials)", 1),
    };
    Some(t.row(claim, format!("AL - {best} @{last}"), Some(p), (verdict, needed.map(|n| scale * n))))
}

#[cfg(feature = "physics")]
/// The claims of Figure 6 (the paper's §5): every paper strategy's curve rises from iteration 1 to
/// the last; AL is comparable to or better than the best fixed strategy; k = 2 is the best fixed
/// strategy; the final levels lie in `range` (the paper's 30–90); and, not in the paper, AL
/// against the passive baselines where they ran.
pub fn figure6(rows: &[TrialRow], metric: Metric, strategies: &[Strategy], range: (f64, f64)) -> Vec<ClaimRow> {
    let last = rows.iter().map(|r| r.iteration).max().unwrap_or(0);
    let paper: Vec<Strategy> = strategies.iter().copied().filter(|s| s.is_fixed() || *s == Strategy::Active).collect();
    let fixed: Vec<Strategy> = paper.iter().copied().filter(Strategy::is_fixed).collect();
    let mut out = Vec::new();
    if last >= 2 {
        for &s in &paper {
            let Some(t) = Test::of(&differences(rows, metric, (s, last), (s, 1), |_| true)) else { continue };
            let p = t.p();
            out.push(t.row("curves rise", format!("{s}@{last} - {s}@1"), Some(p), t.above(0.0)));
        }
    }
    if paper.contains(&Strategy::Active) {
        out.extend(active_against_best_fixed(rows, metric, &fixed, last, BestFixed::HeldOut));
        out.extend(active_against_best_fixed(rows, metric, &fixed, last, BestFixed::AllTrials));
        out.extend(beats_each(rows, metric, "AL against each fixed strategy (Holm)", Strategy::Active, &fixed, last));
    }
    let k2 = Strategy::Fixed(1);
    if fixed.contains(&k2) {
        let others: Vec<Strategy> = fixed.iter().copied().filter(|s| *s != k2).collect();
        out.extend(beats_each(rows, metric, "k=2 is the best fixed strategy (Holm)", k2, &others, last));
    }
    for &s in &paper {
        let values: Vec<f64> = per_trial(rows, 0, s, last, metric).into_iter().map(|(_, x)| x).collect();
        let Some(t) = Test::of(&values) else { continue };
        let verdict = match (t.above(range.0), t.above(range.1)) {
            ((Verdict::Holds, _), (Verdict::Fails, _)) => (Verdict::Holds, None),
            ((Verdict::Fails, _), _) | (_, (Verdict::Holds, _)) => (Verdict::Fails, None),
            ((Verdict::Undecided, n), _) | (_, (Verdict::Undecided, n)) => (Verdict::Undecided, n),
        };
        out.push(t.row(
            "final level in the paper's range",
            format!("{s}@{last} in [{}, {}]", range.0, range.1),
            None,
            verdict,
        ));
    }
    out.extend(controls(rows, metric, strategies, last));
    out
}

/// The controls' claims, not in the paper (docs/method.md §1.7), for the strategies that ran: AL
/// beats each passive baseline (on-policy, random, random among a subset); AL beats anti-AL and
/// anti-AL does worse than each random strategy, which both hold if J carries information.
pub fn controls(rows: &[TrialRow], metric: Metric, strategies: &[Strategy], last: usize) -> Vec<ClaimRow> {
    let ran = |s: &Strategy| strategies.contains(s);
    let random: Vec<Strategy> =
        strategies.iter().copied().filter(|s| matches!(s, Strategy::Random | Strategy::RandomAmong(_))).collect();
    let mut pairs: Vec<(&'static str, Strategy, Strategy)> = Vec::new();
    if ran(&Strategy::Active) {
        let passive = strategies.iter().filter(|s| matches!(s, Strategy::OnPolicy) || random.contains(s));
        pairs.extend(passive.map(|&b| ("AL beats a passive baseline", Strategy::Active, b)));
    }
    if ran(&Strategy::AntiActive) {
        if ran(&Strategy::Active) {
            pairs.push(("J carries information: AL beats anti-AL", Strategy::Active, Strategy::AntiActive));
        }
        pairs.extend(
            random.iter().map(|&r| ("J carries information: anti-AL is worse than random", r, Strategy::AntiActive)),
        );
    }
    pairs
        .into_iter()
        .filter_map(|(claim, a, b)| {
            let t = Test::of(&differences(rows, metric, (a, last), (b, last), |_| true))?;
            let p = t.p();
            Some(t.row(claim, format!("{a} - {b} @{last}"), Some(p), t.above(0.0)))
        })
        .collect()
}

/// The claims of Figure 4 (the paper's §4): k = 2 beats k = 1, and AL beats every fixed strategy
/// (Holm), at the last iteration.
pub fn figure4(rows: &[TrialRow], metric: Metric, strategies: &[Strategy]) -> Vec<ClaimRow> {
    let last = rows.iter().map(|r| r.iteration).max().unwrap_or(0);
    let fixed: Vec<Strategy> = strategies.iter().copied().filter(Strategy::is_fixed).collect();
    let mut out = Vec::new();
    if fixed.contains(&Strategy::Fixed(1)) && fixed.contains(&Strategy::Fixed(0)) {
        let diffs = differences(rows, metric, (Strategy::Fixed(1), last), (Strategy::Fixed(0), last), |_| true);
        if let Some(t) = Test::of(&diffs) {
            let p = t.p();
            out.push(t.row("k=2 beats k=1", format!("k=2 - k=1 @{last}"), Some(p), t.above(0.0)));
        }
    }
    if strategies.contains(&Strategy::Active) {
        out.extend(beats_each(rows, metric, "AL beats every fixed strategy (Holm)", Strategy::Active, &fixed, last));
    }
    out.extend(controls(rows, metric, strategies, last));
    out
}

/// `claims.csv`.
pub fn table(rows: &[ClaimRow]) -> Columns {
    let mut t = Columns::new([
        ("claim", Kind::Text),
        ("comparison", Kind::Text),
        ("mean", Kind::Float),
        ("se", Kind::Float),
        ("ci_low", Kind::Float),
        ("ci_high", Kind::Float),
        ("n", Kind::Int),
        ("p", Kind::RyuFloat),
        ("verdict", Kind::Text),
        ("trials_needed", Kind::OptInt),
    ])
    .expect("fixed column names");
    for r in rows {
        t.push(vec![
            r.claim.into(),
            r.comparison.as_str().into(),
            r.mean.0.into(),
            r.se.0.into(),
            r.ci_low.0.into(),
            r.ci_high.0.into(),
            r.n.into(),
            r.p.into(),
            r.verdict.name().into(),
            r.trials_needed.into(),
        ])
        .expect("cells of the declared kinds");
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_verdict_serialises_as_its_name() {
        for v in [Verdict::Holds, Verdict::Fails, Verdict::Undecided] {
            assert_eq!(serde_json::to_string(&v).unwrap(), format!("\"{}\"", v.name()));
        }
        assert_eq!(Verdict::Undecided.name(), "undecided");
    }

    #[test]
    fn holm_adjusts_step_down_and_keeps_order() {
        let adj = holm(&[0.01, 0.04, 0.03]);
        assert_eq!(adj, vec![0.03, 0.06, 0.06]);
        assert_eq!(holm(&[0.5]), vec![0.5]);
    }

    #[test]
    fn a_test_decides_by_its_interval_and_says_how_many_trials_would_decide() {
        let clear = Test::of(&[1.0, 1.2, 0.8, 1.1, 0.9]).unwrap();
        assert_eq!(clear.above(0.0).0, Verdict::Holds);
        assert_eq!(clear.above(2.0).0, Verdict::Fails);
        let noisy = Test::of(&[3.0, -2.0, 2.5, -1.5, 0.5, -0.5]).unwrap();
        assert!(Test::of(&[]).is_none());
        let (verdict, needed) = noisy.above(0.0);
        assert_eq!(verdict, Verdict::Undecided);
        assert!(needed.unwrap() > 6, "{needed:?}");
        assert!((clear.p() - libm::erfc((1.0 / clear.stats.se) / std::f64::consts::SQRT_2)).abs() < 1e-15);
    }
}
