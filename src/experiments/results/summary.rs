//! The summary of a policy-iteration run (`summary.json`, docs/choices.md §4) and the files of a
//! single-point experiment: totals, final means, paired differences, the greedy rollouts and the
//! figure.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::experiments::results::curves::Band;
use crate::experiments::results::file::ResultFile;
use crate::experiments::results::rows::{paired, per_trial, point_curves, TrialRow};
use crate::experiments::results::trial_files::TrialColumns;
use crate::learning::iteration::Strategy;
#[cfg(feature = "physics")]
use crate::learning::performance::Rollout;
use crate::report::stats::Stats;

/// The typed part of every policy-iteration run's `summary.json`: what the run cost, and the
/// final means and paired differences of a single-point run. An experiment adds its own fields
/// (claims, reference levels, rollouts, the sweep's grid) to the JSON it becomes.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Summary {
    /// Reward samples used, summed over the jobs' last iterations.
    pub reward_samples: usize,
    /// Transitions simulated (rewarded and reward-free), summed likewise.
    pub transitions: usize,
    /// Physics steps (training and test environments), summed likewise.
    pub physics_steps: u64,
    /// Test episodes with a non-zero reward, per strategy label, over every measurement.
    pub scoring_test_episodes: BTreeMap<String, u64>,
    /// The final mean of the figure's metric per strategy (single-point runs).
    #[serde(rename = "final", skip_serializing_if = "Option::is_none")]
    pub final_means: Option<BTreeMap<String, MeanSe>>,
    /// AL − strategy at the last iteration, paired over trials (single-point runs).
    #[serde(rename = "paired_final_AL_minus_fixed", skip_serializing_if = "Option::is_none")]
    pub paired_final: Option<BTreeMap<String, MeanSe>>,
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
    /// The summary as the JSON object an experiment extends.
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
        physics_steps: finals.iter().map(|r| r.log.physics_steps).sum(),
        scoring_test_episodes,
        final_means: None,
        paired_final: None,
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
    pub panels: Vec<(&'static str, String, &'static str)>,
    /// Reference levels (label, value) drawn across the first panel.
    pub references: Vec<(String, f64)>,
}

#[cfg(feature = "physics")]
/// How many rollouts [`rollout_summary`] lists per strategy.
const ROLLOUTS_LISTED: usize = 5;

#[cfg(feature = "physics")]
/// The distribution of greedy rollouts per strategy at the last iteration of `point`: the most
/// common action strings with their share of trials, hit step and carry.
pub fn rollout_summary(rows: &[TrialRow], point: usize) -> serde_json::Value {
    let last = rows.iter().filter(|r| r.point == point).map(|r| r.iteration).max().unwrap_or(0);
    let finals: Vec<&TrialRow> =
        rows.iter().filter(|r| r.point == point && r.iteration == last && r.rollout.is_some()).collect();
    let mut out = serde_json::Map::new();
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
        let listed: Vec<serde_json::Value> = kinds
            .iter()
            .take(ROLLOUTS_LISTED)
            .map(|(g, n)| {
                serde_json::json!({
                    "actions": g.action_string(),
                    "share": *n as f64 / mine.len() as f64,
                    "hit_step": g.hit_step,
                    "carry": g.carry,
                })
            })
            .collect();
        let hits = mine.iter().filter(|g| g.hit_step.is_some()).count();
        out.insert(
            strategy.label(),
            serde_json::json!({
                "trials": mine.len(),
                "distinct": kinds.len(),
                "hitting_share": hits as f64 / mine.len() as f64,
                "mean_carry": mine.iter().map(|g| g.carry).sum::<f64>() / mine.len() as f64,
                "most_common": listed,
            }),
        );
    }
    serde_json::Value::Object(out)
}

/// Paired comparison at the last iteration: for every other strategy, the mean and standard
/// error of the per-trial difference AL − strategy in `metric` (common random numbers make it
/// paired).
pub fn paired_final(rows: &[TrialRow], metric: usize, point: usize) -> BTreeMap<String, MeanSe> {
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
    names: &[&str],
    candidates: usize,
    strategies: &[Strategy],
    figure: &FigureSpec,
) -> crate::experiments::RunOutput {
    let curves = point_curves(rows, 0, names);
    let labels: Vec<String> = strategies.iter().map(Strategy::label).collect();
    let series: Vec<(String, bool)> = strategies.iter().map(|s| (s.label(), s.is_fixed())).collect();
    let last = rows.iter().map(|r| r.iteration).max().unwrap_or(0);
    let final_means: BTreeMap<String, MeanSe> =
        labels.iter().filter_map(|l| Some((l.clone(), curves.stats(l, last, names[0])?.into()))).collect();
    let mut panels: Vec<_> = figure
        .panels
        .iter()
        .map(|(metric, title, y)| curves.panel(title, "iteration", y, metric, &series, Band::MeanSe))
        .collect();
    if let Some(first) = panels.first_mut() {
        first.references = figure.references.clone();
    }

    let summary =
        Summary { final_means: Some(final_means), paired_final: Some(paired_final(rows, 0, 0)), ..totals(rows) }.json();
    let rollouts = rows.iter().any(|r| r.rollout.is_some());
    let mut files = vec![
        (ResultFile::Curves.name().to_string(), curves.table().to_csv().into_bytes()),
        (ResultFile::Trials.name().to_string(), TrialColumns { names, candidates, rollouts }.write(rows).into_bytes()),
    ];
    files.extend(crate::report::figure::figure_files(figure.file, figure.title, &panels));
    crate::experiments::RunOutput { files, summary }
}
