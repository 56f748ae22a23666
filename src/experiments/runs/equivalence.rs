//! The equivalence gate (docs/choices.md §4 "equivalence gate"): two runs of one configuration
//! and seed, made by two builds, agree in their science when, for every strategy and iteration,
//! a two one-sided test (TOST, α = 0.05 each side) puts the mean paired difference new − old
//! within ± the margin, and every verdict of `claims.csv` is the same. The trials pair by trial
//! index (shared seeds); when the runs hold different numbers of trials, the common ones pair.
//!
//! The margin is the larger of [`MARGIN_ABSOLUTE`] and [`MARGIN_RELATIVE`] of the old mean: below
//! the smallest effect any claim of the paper rests on (AL − k=3 ≈ +3.2 at 2,400 trials), above
//! the drift a reordered floating-point sum causes (a few flipped greedy actions or J argmins
//! in a thousand trials). Requiring every cell to pass is an intersection–union test: no
//! multiplicity adjustment is needed for its level.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde::Serialize;
use thiserror::Error;

use crate::experiments::results::file::ResultFile;
use crate::experiments::runs::provenance::Provenance;
use crate::experiments::runs::registry::Registry;
use crate::experiments::runs::store::{config_difference, Manifest, Role, StoreError};
use crate::experiments::Experiment;
use crate::report::error::ReportError;
use crate::report::files::{Num, Table};
use crate::report::stats::{Stats, StatsError};

/// The margin's floor, in the performance's units (the total carry of the test episodes).
pub const MARGIN_ABSOLUTE: f64 = 1.0;
/// The margin as a share of the old mean.
pub const MARGIN_RELATIVE: f64 = 0.015;
/// The one-sided 5 % normal quantile: TOST at α = 0.05 is the 90 % interval inside the margin.
const Z90: f64 = 1.644_853_626_951_472_2;
/// The paired trials a gate needs before it may pass (docs/choices.md §4 "equivalence gate").
pub const MIN_TRIALS: usize = 1000;

/// Why two runs cannot be compared.
#[derive(Debug, Error)]
pub enum EquivalenceError {
    /// A file of a run cannot be read.
    #[error(transparent)]
    Read(#[from] ReportError),
    /// A run's directory is not a complete run.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// The two runs are not runs of one configuration, or lack what the gate compares.
    #[error("{0}")]
    Runs(String),
    /// A cell has no statistics.
    #[error("strategy {strategy}, iteration {iteration}: {source}")]
    Statistics {
        /// The strategy.
        strategy: String,
        /// The iteration.
        iteration: usize,
        /// Why.
        source: StatsError,
    },
}

/// One strategy and iteration of the gate.
#[derive(Clone, Debug, Serialize)]
pub struct Cell {
    /// The strategy label.
    pub strategy: String,
    /// The iteration.
    pub iteration: usize,
    /// Paired trials.
    pub n: usize,
    /// Trials whose performance is bit-identical in both runs.
    pub identical: usize,
    /// Mean performance of the old run (on the paired trials).
    pub old_mean: Num,
    /// Mean performance of the new run.
    pub new_mean: Num,
    /// Mean paired difference new − old.
    pub difference: Num,
    /// Its standard error.
    pub se: Num,
    /// The 90 % interval of the difference.
    pub ci_low: Num,
    /// Its upper end.
    pub ci_high: Num,
    /// The margin.
    pub margin: Num,
    /// TOST's p-value (the larger of the two one-sided tests).
    pub p: f64,
    /// The interval lies inside ± the margin.
    pub equivalent: bool,
}

/// One claim row whose verdict the two runs give.
#[derive(Clone, Debug, Serialize)]
pub struct ClaimCheck {
    /// The claim.
    pub claim: String,
    /// Its comparison.
    pub comparison: String,
    /// The old run's verdict.
    pub old: String,
    /// The new run's verdict.
    pub new: String,
}

/// The gate's report.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The old run's directory.
    pub old: PathBuf,
    /// The new run's directory.
    pub new: PathBuf,
    /// The old run's build, where it was recorded.
    pub old_build: Option<Provenance>,
    /// The new run's build.
    pub new_build: Option<Provenance>,
    /// Every strategy and iteration.
    pub cells: Vec<Cell>,
    /// Every claim, with both verdicts.
    pub claims: Vec<ClaimCheck>,
    /// Paired trials per cell.
    pub trials: usize,
    /// The keys each run's `config.toml` lacks (added after it was made), compared at this
    /// build's defaults: [old, new].
    pub defaulted: [Vec<String>; 2],
    /// Under [`Scope::Common`], the strategies and the claims (`claim / comparison`) that only
    /// one run holds and the gate left out: [old only, new only]. Empty under [`Scope::Whole`].
    pub left_out: [Vec<String>; 2],
}

/// What the gate compares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scope {
    /// Both runs must hold the same strategies and claims, and every one is compared.
    Whole,
    /// The runs may differ in their strategy lists (the `strategies` key): the strategies both
    /// hold, and the claims both list, are compared, and the rest is named in
    /// [`Report::left_out`]. For a new build whose run added strategies to an old run's.
    Common,
}

impl Report {
    /// Every cell equivalent, every verdict unchanged, and at least [`MIN_TRIALS`] paired trials.
    pub fn passes(&self) -> bool {
        self.trials >= MIN_TRIALS
            && self.cells.iter().all(|c| c.equivalent)
            && self.claims.iter().all(|c| c.old == c.new)
    }

    /// The cells as CSV (`equivalence.csv`).
    pub fn cells_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        for cell in &self.cells {
            w.serialize(cell).expect("plain values serialise");
        }
        String::from_utf8(w.into_inner().expect("in memory")).expect("UTF-8")
    }
}

/// A run's performance per (strategy, iteration, trial), its claims and its configuration.
struct RunFiles {
    performance: BTreeMap<(String, usize), BTreeMap<usize, f64>>,
    claims: Vec<(String, String, String)>,
    config: String,
    experiment: Experiment,
    build: Option<Provenance>,
}

fn column(table: &Table, name: &str, what: &Path) -> Result<usize, EquivalenceError> {
    table
        .header
        .iter()
        .position(|h| h == name)
        .ok_or_else(|| EquivalenceError::Runs(format!("{} has no column `{name}`", what.display())))
}

/// The manifest of the run in `dir` (whether it is complete, [`read_texts`] checks).
fn run_manifest(dir: &Path) -> Result<Manifest, EquivalenceError> {
    Manifest::read(dir, Role::Input)?
        .ok_or_else(|| EquivalenceError::Runs(format!("{} holds no run (no manifest.json)", dir.display())))
}

/// Refuses two runs that cannot be compared, before their tables are read: one directory given
/// twice, or runs of two experiments.
fn check_pair(old: (&Path, &Manifest), new: (&Path, &Manifest)) -> Result<(), EquivalenceError> {
    let (what_a, what_b) = (old.0.display(), new.0.display());
    if let (Ok(a), Ok(b)) = (old.0.canonicalize(), new.0.canonicalize()) {
        if a == b {
            return Err(EquivalenceError::Runs(format!(
                "{what_a} is given as both OLD and NEW; the gate compares the runs of two builds"
            )));
        }
    }
    if old.1.experiment != new.1.experiment {
        return Err(EquivalenceError::Runs(format!(
            "the runs are of two experiments: {} in {what_a}, {} in {what_b}",
            old.1.experiment, new.1.experiment
        )));
    }
    Ok(())
}

/// Refuses one run under two names, once both were checked against their manifests: the same
/// build wrote both, and their `trials.csv` have the same digest (a copy).
fn check_copy(old: (&Path, &Manifest), new: (&Path, &Manifest)) -> Result<(), EquivalenceError> {
    let trials = |m: &Manifest| m.files.get(ResultFile::Trials.name()).map(|e| e.digest.clone());
    if old.1.provenance == new.1.provenance && trials(old.1).is_some() && trials(old.1) == trials(new.1) {
        return Err(EquivalenceError::Runs(format!(
            "{} and {} hold one run: the same build wrote both, and their trials.csv have the same digest {}; the gate compares the runs of two builds",
            old.0.display(),
            new.0.display(),
            trials(old.1).unwrap_or_default()
        )));
    }
    Ok(())
}

/// The texts of the files the gate reads (`trials.csv`, `claims.csv`, `config.toml`) of the run
/// in `dir`, each checked against `manifest` as `merge` and `load` check them.
fn read_texts(dir: &Path, manifest: &Manifest) -> Result<[String; 3], EquivalenceError> {
    let names = [ResultFile::Trials.name(), ResultFile::Claims.name(), ResultFile::Config.name()];
    Ok(manifest.read_files(dir, Role::Input, &names)?.try_into().expect("one text per name"))
}

/// The run in `dir` from its checked texts ([`read_texts`]).
fn read_run(dir: &Path, manifest: Manifest, texts: [String; 3]) -> Result<RunFiles, EquivalenceError> {
    let [trials, claims, config] = texts;
    let trials_path = dir.join(ResultFile::Trials.name());
    let trials = Table::parse_file(&trials_path, &trials)?;
    let [strategy, iteration, trial, performance, point] =
        ["strategy", "iteration", "trial", "performance", "point"].map(|c| column(&trials, c, &trials_path));
    let (strategy, iteration, trial, performance, point) = (strategy?, iteration?, trial?, performance?, point?);
    let bad =
        |row: usize, what: &str| EquivalenceError::Runs(format!("{} row {}: {what}", trials_path.display(), row + 2));
    let mut by_cell: BTreeMap<(String, usize), BTreeMap<usize, f64>> = BTreeMap::new();
    for (i, row) in trials.rows.iter().enumerate() {
        if row[point] != "0" {
            return Err(EquivalenceError::Runs(format!(
                "{} holds several grid points; the gate compares single-point runs",
                dir.display()
            )));
        }
        let it: usize = row[iteration].parse().map_err(|_| bad(i, "iteration is not a count"))?;
        let t: usize = row[trial].parse().map_err(|_| bad(i, "trial is not a count"))?;
        let perf: f64 = row[performance].parse().map_err(|_| bad(i, "performance is not a number"))?;
        by_cell.entry((row[strategy].clone(), it)).or_default().insert(t, perf);
    }
    let claims_path = dir.join(ResultFile::Claims.name());
    let claims = Table::parse_file(&claims_path, &claims)?;
    let [claim, comparison, verdict] = ["claim", "comparison", "verdict"].map(|c| column(&claims, c, &claims_path));
    let (claim, comparison, verdict) = (claim?, comparison?, verdict?);
    let claims = claims.rows.iter().map(|r| (r[claim].clone(), r[comparison].clone(), r[verdict].clone())).collect();
    Ok(RunFiles { performance: by_cell, claims, config, experiment: manifest.experiment, build: manifest.provenance })
}

/// A configuration text with its top-level `keys` removed (the gate pairs the common trials, and
/// under [`Scope::Common`] the common strategies).
fn without(config: &str, keys: &[&str]) -> String {
    let mut value: toml::Value = config.parse().unwrap_or(toml::Value::String(config.to_string()));
    if let Some(table) = value.as_table_mut() {
        for key in keys {
            table.remove(*key);
        }
    }
    toml::to_string(&value).unwrap_or_else(|_| config.to_string())
}

/// The dotted keys of tables in `resolved` that `original` lacks.
fn added_keys(original: &str, resolved: &str) -> Vec<String> {
    fn walk(original: &toml::Table, resolved: &toml::Table, prefix: &str, out: &mut Vec<String>) {
        for (key, value) in resolved {
            let path = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
            match (original.get(key), value) {
                (None, _) => out.push(path),
                (Some(toml::Value::Table(o)), toml::Value::Table(r)) => walk(o, r, &path, out),
                _ => {}
            }
        }
    }
    let mut out = Vec::new();
    if let (Ok(o), Ok(r)) = (original.parse::<toml::Table>(), resolved.parse::<toml::Table>()) {
        walk(&o, &r, "", &mut out);
    }
    out
}

/// The TOST of the paired differences `d` with `margin`.
fn tost(d: &Stats, margin: f64) -> (f64, f64, f64, bool) {
    let (lo, hi) = (d.mean - Z90 * d.se, d.mean + Z90 * d.se);
    let upper_tail = |z: f64| 0.5 * libm::erfc(z / std::f64::consts::SQRT_2);
    let p = if d.se == 0.0 {
        if d.mean.abs() < margin {
            0.0
        } else {
            1.0
        }
    } else {
        upper_tail((d.mean + margin) / d.se).max(upper_tail((margin - d.mean) / d.se))
    };
    (lo, hi, p, -margin < lo && hi < margin)
}

/// Compares the run in `old` with the run in `new` (each a complete run directory of one grid
/// point, with `trials.csv` or `trials.csv.gz` and `claims.csv`) of an experiment of `registry`.
/// Both configurations are read over this build's defaults ([`crate::experiments::runs::registry::Entry::resolve`]), so a key added
/// after a run was made counts at its default; the report names such keys.
pub fn gate(registry: &Registry, old: &Path, new: &Path, scope: Scope) -> Result<Report, EquivalenceError> {
    let (manifest_a, manifest_b) = (run_manifest(old)?, run_manifest(new)?);
    check_pair((old, &manifest_a), (new, &manifest_b))?;
    let (texts_a, texts_b) = (read_texts(old, &manifest_a)?, read_texts(new, &manifest_b)?);
    check_copy((old, &manifest_a), (new, &manifest_b))?;
    let (mut a, mut b) = (read_run(old, manifest_a, texts_a)?, read_run(new, manifest_b, texts_b)?);
    let (what_a, what_b) = (old.display().to_string(), new.display().to_string());
    let entry = registry.get(&a.experiment).ok_or_else(|| {
        EquivalenceError::Runs(format!("{what_a} holds experiment {}, which this build does not have", a.experiment))
    })?;
    let resolve = |run: &RunFiles, what: &str| {
        entry.resolve(&run.config).map_err(|e| EquivalenceError::Runs(format!("{what}/config.toml: {e}")))
    };
    let (config_a, config_b) = (resolve(&a, &what_a)?, resolve(&b, &what_b)?);
    let ignored: &[&str] = if scope == Scope::Common { &["trials", "strategies"] } else { &["trials"] };
    if let Some(why) = config_difference(&without(&config_a, ignored), &what_a, &without(&config_b, ignored), &what_b) {
        return Err(EquivalenceError::Runs(format!("the runs are not of one configuration: {why}")));
    }
    let defaulted = [added_keys(&a.config, &config_a), added_keys(&b.config, &config_b)];
    let mut left_out = [Vec::new(), Vec::new()];
    if scope == Scope::Common {
        let strategies = |run: &RunFiles| run.performance.keys().map(|(s, _)| s.clone()).collect::<BTreeSet<_>>();
        let (in_a, in_b) = (strategies(&a), strategies(&b));
        left_out[0].extend(in_a.difference(&in_b).cloned());
        left_out[1].extend(in_b.difference(&in_a).cloned());
        a.performance.retain(|(s, _), _| in_b.contains(s));
        b.performance.retain(|(s, _), _| in_a.contains(s));
        let claims =
            |run: &RunFiles| run.claims.iter().map(|(c, k, _)| (c.clone(), k.clone())).collect::<BTreeSet<_>>();
        let (claims_a, claims_b) = (claims(&a), claims(&b));
        let name = |(c, k): &(String, String)| format!("{c} / {k}");
        left_out[0].extend(claims_a.difference(&claims_b).map(name));
        left_out[1].extend(claims_b.difference(&claims_a).map(name));
        a.claims.retain(|(c, k, _)| claims_b.contains(&(c.clone(), k.clone())));
        b.claims.retain(|(c, k, _)| claims_a.contains(&(c.clone(), k.clone())));
        b.claims.sort_by_key(|(c, k, _)| a.claims.iter().position(|(c2, k2, _)| c2 == c && k2 == k));
    }
    if a.performance.keys().ne(b.performance.keys()) {
        return Err(EquivalenceError::Runs("the runs hold different strategies or iterations".into()));
    }
    if a.performance.is_empty() {
        return Err(EquivalenceError::Runs("the runs hold no strategy in common".into()));
    }
    let mut cells = Vec::new();
    let mut trials = usize::MAX;
    for ((strategy, iteration), old_trials) in &a.performance {
        let new_trials = &b.performance[&(strategy.clone(), *iteration)];
        let pairs: Vec<(f64, f64)> =
            old_trials.iter().filter_map(|(t, &x)| new_trials.get(t).map(|&y| (x, y))).collect();
        trials = trials.min(pairs.len());
        let stats = |values: Vec<f64>| {
            Stats::of(&values).map_err(|source| EquivalenceError::Statistics {
                strategy: strategy.clone(),
                iteration: *iteration,
                source,
            })
        };
        let old_stats = stats(pairs.iter().map(|p| p.0).collect())?;
        let new_stats = stats(pairs.iter().map(|p| p.1).collect())?;
        let d = stats(pairs.iter().map(|(x, y)| y - x).collect())?;
        let margin = MARGIN_ABSOLUTE.max(MARGIN_RELATIVE * old_stats.mean.abs());
        let (lo, hi, p, equivalent) = tost(&d, margin);
        cells.push(Cell {
            strategy: strategy.clone(),
            iteration: *iteration,
            n: pairs.len(),
            identical: pairs.iter().filter(|(x, y)| x.to_bits() == y.to_bits()).count(),
            old_mean: Num(old_stats.mean),
            new_mean: Num(new_stats.mean),
            difference: Num(d.mean),
            se: Num(d.se),
            ci_low: Num(lo),
            ci_high: Num(hi),
            margin: Num(margin),
            p,
            equivalent,
        });
    }
    let keys = |run: &RunFiles| run.claims.iter().map(|(c, k, _)| (c.clone(), k.clone())).collect::<Vec<_>>();
    if keys(&a) != keys(&b) {
        return Err(EquivalenceError::Runs("the runs' claims.csv list different claims".into()));
    }
    let claims = a
        .claims
        .iter()
        .zip(&b.claims)
        .map(|((claim, comparison, old), (_, _, new))| ClaimCheck {
            claim: claim.clone(),
            comparison: comparison.clone(),
            old: old.clone(),
            new: new.clone(),
        })
        .collect();
    Ok(Report {
        old: old.to_path_buf(),
        new: new.to_path_buf(),
        old_build: a.build,
        new_build: b.build,
        cells,
        claims,
        trials: if trials == usize::MAX { 0 } else { trials },
        defaulted,
        left_out,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(values: &[f64]) -> Stats {
        Stats::of(values).unwrap()
    }

    #[test]
    fn tost_passes_inside_the_margin_and_fails_at_its_edge_or_with_too_much_spread() {
        let zero = stats(&[0.0; 10]);
        assert!(tost(&zero, 1.0).3);
        // Mean 0.5, tiny spread: inside ±1.
        let near: Vec<f64> = (0..1000).map(|i| 0.5 + 1e-3 * ((i % 7) as f64 - 3.0)).collect();
        let (lo, hi, p, ok) = tost(&stats(&near), 1.0);
        assert!(ok && lo > 0.49 && hi < 0.51 && p < 1e-10, "{lo} {hi} {p}");
        // Mean 0.95 with se 0.1: the upper end crosses +1.
        let wide: Vec<f64> = (0..100).map(|i| 0.95 + if i % 2 == 0 { 1.0 } else { -1.0 }).collect();
        let (_, hi, p, ok) = tost(&stats(&wide), 1.0);
        assert!(!ok && hi > 1.0 && p > 0.05, "{hi} {p}");
        // A constant shift beyond the margin.
        assert!(!tost(&stats(&[1.5; 10]), 1.0).3);
    }

    #[test]
    fn the_margin_is_the_larger_of_one_and_one_and_a_half_percent() {
        assert_eq!(MARGIN_ABSOLUTE.max(MARGIN_RELATIVE * 40.0), 1.0);
        assert!((MARGIN_ABSOLUTE.max(MARGIN_RELATIVE * 90.0) - 1.35).abs() < 1e-12);
    }
}
