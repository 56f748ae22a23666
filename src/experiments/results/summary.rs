//! The summary of a policy-iteration run (`summary.json`, docs/choices.md §4) and the files of a
//! single-point experiment: totals, final means, paired differences, the greedy rollouts and the
//! figure.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::experiments::results::curves::Band;
use crate::experiments::results::file::ResultFile;
use crate::experiments::results::metric::Metric;
use crate::experiments::results::rows::{paired, per_trial, point_curves, TrialRow};
use crate::experiments::results::trial_files::TrialColumns;
use crate::learning::iteration::Strategy;
#[cfg(feature = "physics")]
use crate::learning::performance::Rollout;
use crate::report::columns::Columns;
use crate::report::stats::Stats;

/// What an experiment produces (docs/choices.md §4): its result files (name, contents) — tidy curves, the
/// per-trial rows, figures — and the experiment-specific part of `summary.json`. The run store
/// adds the resolved configuration, seed, version and timing when it writes them. A CSV file is
/// added as a typed table ([`RunOutput::push_table`]), which a front end can read column by
/// column; its bytes are written from it.
#[derive(Clone, Debug)]
pub struct RunOutput {
    files: Vec<(String, Vec<u8>)>,
    tables: Vec<(ResultFile, Columns)>,
    /// The experiment's part of `summary.json`.
    pub summary: Summary,
}

impl RunOutput {
    /// No file yet, and `summary`.
    pub fn new(summary: Summary) -> Self {
        Self { files: Vec::new(), tables: Vec::new(), summary }
    }

    /// Adds the CSV file `file`, written from `table`.
    pub fn push_table(&mut self, file: ResultFile, table: Columns) {
        self.files.push((file.name().to_string(), table.to_csv().into_bytes()));
        self.tables.push((file, table));
    }

    /// Adds files that are not tables (figures).
    pub fn extend_files(&mut self, files: impl IntoIterator<Item = (String, Vec<u8>)>) {
        self.files.extend(files);
    }

    /// Result files (name, bytes) in writing order.
    pub fn files(&self) -> &[(String, Vec<u8>)] {
        &self.files
    }

    /// The CSV files as typed tables, in writing order.
    pub fn tables(&self) -> &[(ResultFile, Columns)] {
        &self.tables
    }

    /// The typed table of `file`, if the run wrote it.
    pub fn table(&self, file: ResultFile) -> Option<&Columns> {
        self.tables.iter().find(|(f, _)| *f == file).map(|(_, t)| t)
    }

    /// The CSV files among [`RunOutput::files`] as (name, text).
    pub fn csv_texts(&self) -> Vec<(String, String)> {
        let csv = self.files.iter().filter(|(name, _)| name.ends_with(".csv"));
        csv.map(|(name, body)| (name.clone(), String::from_utf8_lossy(body).into_owned())).collect()
    }
}

/// What a run in memory gives a front end (docs/python.md §7.4): the resolved configuration, a
/// valid configuration file for the same run, and the run's output.
pub struct InMemory {
    /// The resolved configuration as TOML.
    pub config_toml: String,
    /// The result files and the experiment's part of `summary.json`.
    pub output: RunOutput,
}

/// The experiment's part of `summary.json` (docs/choices.md §4, "Result files"), typed end to
/// end: what the run cost, and what each experiment adds (final means, paired differences,
/// claims, greedy rollouts, reference levels, the sweep's grid, a merge's timing). A field an
/// experiment does not give is left out of the file. The run store puts the run's header
/// (`runs::store::SummaryFile`) in front of it.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Summary {
    /// Reward samples used, summed over the jobs' last iterations.
    pub reward_samples: usize,
    /// Transitions simulated (rewarded and reward-free), summed likewise.
    pub transitions: usize,
    /// Physics steps (training and test environments), summed likewise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub physics_steps: Option<u64>,
    /// Test episodes with a non-zero reward, per strategy label, over every measurement.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scoring_test_episodes: Option<BTreeMap<String, u64>>,
    /// The final mean of the figure's metric per strategy (single-point runs).
    #[serde(rename = "final", skip_serializing_if = "Option::is_none")]
    pub final_means: Option<BTreeMap<String, MeanSe>>,
    /// AL − strategy at the last iteration, paired over trials (single-point runs).
    #[serde(rename = "paired_final_AL_minus_fixed", skip_serializing_if = "Option::is_none")]
    pub paired_final: Option<BTreeMap<String, MeanSe>>,
    /// The paper's claims, tested.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub claims: Option<Claims>,
    /// The greedy rollouts of the last iteration, per strategy.
    #[serde(rename = "greedy_rollouts_final", skip_serializing_if = "Option::is_none")]
    pub greedy_rollouts: Option<BTreeMap<String, Rollouts>>,
    /// The scene's reference levels (Figure 6).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<ReferenceLevels>,
    /// The grid points of a sweep.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grid_points: Option<usize>,
    /// A merge's timing, in place of the run's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timing: Option<MergedTiming>,
}

/// The claims of a run: paired tests (Figures 4 and 6, `claims.csv`), or per base policy the
/// one-step design's agreement of J with G (Figures 2–3).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Claims {
    /// One row per comparison.
    Paired(Vec<crate::experiments::results::claims::ClaimRow>),
    /// Per base policy.
    Design(BTreeMap<String, DesignClaim>),
}

/// How well J̄ picks the candidate G would pick, for one base policy (docs/chain-walk.md §2.1),
/// on the means over trials and on the medians. Candidates are numbered from 1.
#[allow(non_snake_case)]
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DesignClaim {
    /// Spearman's ρ of the mean J̄ and the mean G over the candidates.
    pub spearman_J_G: f64,
    /// The candidate of the least mean J̄.
    pub argmin_J: usize,
    /// The mean G of that candidate.
    pub G_at_argmin_J: f64,
    /// The candidate of the least mean G.
    pub argmin_G: usize,
    /// That least mean G.
    pub min_G: f64,
    /// ρ of the medians.
    pub spearman_median_J_G: f64,
    /// The candidate of the least median J̄.
    pub argmin_median_J: usize,
    /// The median G of that candidate.
    pub median_G_at_argmin_median_J: f64,
    /// The candidate of the least median G.
    pub argmin_median_G: usize,
    /// That least median G.
    pub min_median_G: f64,
}

/// One strategy's greedy rollouts at the last iteration.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Rollouts {
    /// Trials with a rollout.
    pub trials: usize,
    /// Distinct action strings.
    pub distinct: usize,
    /// The share of rollouts that hit the ball.
    pub hitting_share: f64,
    /// Their mean carry.
    pub mean_carry: f64,
    /// The most common action strings, most common first.
    pub most_common: Vec<RolloutKind>,
}

/// One action string of the greedy rollouts.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RolloutKind {
    /// The actions (`1` = a1, `2` = a2).
    pub actions: String,
    /// The share of trials that gave it.
    pub share: f64,
    /// The decision step of the hit, if any.
    pub hit_step: Option<usize>,
    /// The carry.
    pub carry: f64,
}

/// The scene's reference levels in `summary.json` (docs/batting-scene.md §3.2).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReferenceLevels {
    /// The best zero-noise action sequence, where computed.
    pub ceiling: Option<Ceiling>,
    /// The uniformly random policy's performance.
    pub random_policy_performance: f64,
    /// The episodes that estimate it.
    pub random_policy_episodes: usize,
}

/// The ceiling: the best zero-noise action sequence and what it scores.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Ceiling {
    /// Its actions.
    pub actions: String,
    /// The decision step of its hit.
    pub hit_step: Option<usize>,
    /// Its carry.
    pub carry: f64,
    /// The performance of repeating it in every test episode.
    pub performance: Option<f64>,
}

/// The timing of a merged run: the merge's own wall time, and the shards' wall and compute
/// (summed job) times.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MergedTiming {
    /// The merge's wall time.
    pub merge_wall_time_s: f64,
    /// Shards merged.
    pub shards: usize,
    /// Each shard's wall time, in shard order.
    pub shard_wall_time_s: Vec<f64>,
    /// Each shard's compute time.
    pub shard_compute_time_s: Vec<f64>,
    /// Their sum.
    pub compute_time_s: f64,
    /// The largest shard compute time over the mean (1: balanced).
    pub max_over_mean_shard_compute: f64,
}

/// A mean with its standard error and n.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MeanSe {
    /// The mean.
    pub mean: f64,
    /// Its standard error.
    pub se: f64,
    /// The number of values.
    pub n: usize,
}

impl From<Stats> for MeanSe {
    fn from(s: Stats) -> Self {
        MeanSe { mean: s.mean, se: s.se, n: s.n }
    }
}

impl Summary {
    /// The summary as a JSON object (keys sorted).
    pub fn json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }
}

/// Totals over the last iteration of every job: reward samples, transitions, physics steps, and
/// scoring test episodes per strategy.
pub fn totals(rows: &[TrialRow]) -> Summary {
    // Each job's totals are those of its own last iteration: grid points may differ in L.
    let mut last: std::collections::BTreeMap<(usize, usize, Strategy), &TrialRow> = std::collections::BTreeMap::new();
    for r in rows {
        let entry = last.entry((r.point, r.trial, r.strategy)).or_insert(r);
        if r.iteration > entry.iteration {
            *entry = r;
        }
    }
    let finals: Vec<&TrialRow> = last.into_values().collect();
    let mut scoring_test_episodes = BTreeMap::new();
    for r in rows {
        *scoring_test_episodes.entry(r.strategy.label()).or_insert(0) += r.scoring_episodes as u64;
    }
    Summary {
        reward_samples: finals.iter().map(|r| r.log.reward_samples).sum(),
        transitions: finals.iter().map(|r| r.log.transitions).sum(),
        physics_steps: Some(finals.iter().map(|r| r.log.physics_steps).sum()),
        scoring_test_episodes: Some(scoring_test_episodes),
        ..Summary::default()
    }
}

/// How a single-point experiment draws its figure: file name, title, one panel per
/// (metric, panel title, y label), and horizontal reference levels on the first panel.
pub struct FigureSpec {
    /// File stem (`figure4`: `figure4.svg` and `figure4.png`).
    pub file: &'static str,
    /// Figure title.
    pub title: &'static str,
    /// Panels.
    pub panels: Vec<(Metric, String, &'static str)>,
    /// Reference levels (label, value) drawn across the first panel.
    pub references: Vec<(String, f64)>,
}

#[cfg(feature = "physics")]
/// How many rollouts [`rollout_summary`] lists per strategy.
const ROLLOUTS_LISTED: usize = 5;

#[cfg(feature = "physics")]
/// The distribution of greedy rollouts per strategy at the last iteration of `point`: the most
/// common action strings with their share of trials, hit step and carry.
pub fn rollout_summary(rows: &[TrialRow], point: usize) -> BTreeMap<String, Rollouts> {
    let last = rows.iter().filter(|r| r.point == point).map(|r| r.iteration).max().unwrap_or(0);
    let finals: Vec<&TrialRow> =
        rows.iter().filter(|r| r.point == point && r.iteration == last && r.rollout.is_some()).collect();
    let mut out = BTreeMap::new();
    let mut order: Vec<Strategy> = Vec::new();
    for r in &finals {
        if !order.contains(&r.strategy) {
            order.push(r.strategy);
        }
    }
    for strategy in order {
        let mine: Vec<&Rollout> =
            finals.iter().filter(|r| r.strategy == strategy).filter_map(|r| r.rollout.as_ref()).collect();
        let mut kinds: Vec<(&Rollout, usize)> = Vec::new();
        for g in &mine {
            match kinds.iter_mut().find(|(k, _)| k.actions == g.actions) {
                Some((_, n)) => *n += 1,
                None => kinds.push((g, 1)),
            }
        }
        kinds.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.actions.cmp(&b.0.actions)));
        let most_common = kinds
            .iter()
            .take(ROLLOUTS_LISTED)
            .map(|(g, n)| RolloutKind {
                actions: g.action_string(),
                share: *n as f64 / mine.len() as f64,
                hit_step: g.hit_step,
                carry: g.carry,
            })
            .collect();
        let hits = mine.iter().filter(|g| g.hit_step.is_some()).count();
        out.insert(
            strategy.label(),
            Rollouts {
                trials: mine.len(),
                distinct: kinds.len(),
                hitting_share: hits as f64 / mine.len() as f64,
                mean_carry: mine.iter().map(|g| g.carry).sum::<f64>() / mine.len() as f64,
                most_common,
            },
        );
    }
    out
}

/// Paired comparison at the last iteration: for every other strategy, the mean and standard
/// error of the per-trial difference AL − strategy in `metric` (common random numbers make it
/// paired).
pub fn paired_final(rows: &[TrialRow], metric: Metric, point: usize) -> BTreeMap<String, MeanSe> {
    let last = rows.iter().filter(|r| r.point == point).map(|r| r.iteration).max().unwrap_or(0);
    let mut others: Vec<Strategy> = Vec::new();
    for r in rows.iter().filter(|r| r.point == point && r.iteration == last && r.strategy != Strategy::Active) {
        if !others.contains(&r.strategy) {
            others.push(r.strategy);
        }
    }
    let active = per_trial(rows, point, Strategy::Active, last, metric);
    others
        .into_iter()
        .filter_map(|other| {
            let s = paired(&active, &per_trial(rows, point, other, last, metric))?;
            Some((format!("AL-{other}"), s.into()))
        })
        .collect()
}

/// The output files of a single-point experiment from its rows: curves, trials, figure and the
/// summary (totals, final means, paired comparisons). Also used by `merge`.
pub fn single_point_output(
    rows: &[TrialRow],
    names: &[Metric],
    candidates: usize,
    strategies: &[Strategy],
    figure: &FigureSpec,
) -> RunOutput {
    let curves = point_curves(rows, 0);
    let labels: Vec<String> = strategies.iter().map(Strategy::label).collect();
    let series: Vec<(String, bool)> = strategies.iter().map(|s| (s.label(), s.is_fixed())).collect();
    let last = rows.iter().map(|r| r.iteration).max().unwrap_or(0);
    let final_means: BTreeMap<String, MeanSe> =
        labels.iter().filter_map(|l| Some((l.clone(), curves.stats(l, last, names[0])?.into()))).collect();
    let mut panels: Vec<_> = figure
        .panels
        .iter()
        .map(|(metric, title, y)| curves.panel(title, "iteration", y, *metric, &series, Band::MeanSe))
        .collect();
    if let Some(first) = panels.first_mut() {
        first.references = figure.references.clone();
    }

    let summary =
        Summary { final_means: Some(final_means), paired_final: Some(paired_final(rows, names[0], 0)), ..totals(rows) };
    let rollouts = rows.iter().any(|r| r.rollout.is_some());
    let mut out = RunOutput::new(summary);
    out.push_table(ResultFile::Curves, curves.table());
    out.push_table(ResultFile::Trials, TrialColumns { names, candidates, rollouts }.table(rows));
    out.extend_files(crate::report::figure::figure_files(figure.file, figure.title, &panels));
    out
}
