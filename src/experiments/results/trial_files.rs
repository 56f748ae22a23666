//! `trials.csv` and `policies.csv` (docs/choices.md §4, "Result files"), written and read through
//! serde with the csv crate. A `trials.csv` has fixed columns around two groups whose width depends
//! on the experiment, the metrics and `J_1 … J_K`; [`TrialColumns`] names them, rows are written
//! in that order and read back by column name. Numbers round-trip exactly.

use serde::Deserialize;

use crate::experiments::results::file::ResultFile;
use crate::experiments::results::metric::{Metric, Metrics};
use crate::experiments::results::rows::TrialRow;
use crate::learning::iteration::{IterationLog, Strategy};
use crate::learning::least_squares::Solver;
use crate::learning::performance::Rollout;
use crate::report::columns::{Cell, Columns, Kind};
use crate::report::error::ReportError;

/// The columns of one `trials.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialColumns<'a> {
    /// The measurement's metrics, one column each after `iteration`.
    pub names: &'a [Metric],
    /// The number of candidates: columns `J_1 … J_K`.
    pub candidates: usize,
    /// Whether the rows carry the greedy rollout's three columns at the end.
    pub rollouts: bool,
}

/// The fixed columns of a row as read, by name (the metric and J columns are read by name too).
#[derive(Deserialize)]
struct FixedColumns {
    point: usize,
    trial: usize,
    strategy: Strategy,
    iteration: usize,
    scoring_episodes: usize,
    chosen_k: Option<usize>,
    solver: Option<Solver>,
    #[serde(default)]
    rank: Option<usize>,
    nu: Option<f64>,
    #[serde(default)]
    ess: Option<f64>,
    reward_samples: usize,
    transitions: usize,
    physics_steps: u64,
    greedy_actions: Option<String>,
    greedy_hit_step: Option<usize>,
    greedy_carry: Option<f64>,
}

impl TrialColumns<'_> {
    fn j_column(k: usize) -> String {
        format!("J_{k}")
    }

    /// The columns that files written before them lack: such files are read with the column
    /// empty (no rank, no effective sample size).
    const ADDED_LATER: [&'static str; 2] = ["rank", "ess"];

    /// The header, in column order.
    pub fn header(&self) -> Vec<String> {
        self.columns().into_iter().map(|(name, _)| name).collect()
    }

    /// Whether `header` is this header, possibly without some of the columns added later.
    fn accepts(&self, header: &csv::StringRecord) -> bool {
        let present = |name: &str| header.iter().any(|h| h == name);
        let expected = self.header().into_iter().filter(|n| present(n) || !Self::ADDED_LATER.contains(&n.as_str()));
        header.iter().eq(expected)
    }

    /// The columns with their kinds, in order.
    fn columns(&self) -> Vec<(String, Kind)> {
        let named = |names: &[&str], kind: Kind| names.iter().map(move |n| (n.to_string(), kind)).collect::<Vec<_>>();
        let mut columns = named(&["point", "trial"], Kind::Int);
        columns.push(("strategy".into(), Kind::Text));
        columns.push(("iteration".into(), Kind::Int));
        columns.extend(self.names.iter().map(|n| (n.column().to_string(), Kind::Float)));
        columns.push(("scoring_episodes".into(), Kind::Int));
        columns.push(("chosen_k".into(), Kind::OptInt));
        columns.extend((1..=self.candidates).map(|k| (Self::j_column(k), Kind::Float)));
        columns.push(("solver".into(), Kind::Text));
        columns.push(("rank".into(), Kind::OptInt));
        columns.push(("nu".into(), Kind::Float));
        columns.push(("ess".into(), Kind::Float));
        columns.extend(named(&["reward_samples", "transitions", "physics_steps"], Kind::Int));
        if self.rollouts {
            columns.push(("greedy_actions".into(), Kind::Text));
            columns.push(("greedy_hit_step".into(), Kind::OptInt));
            columns.push(("greedy_carry".into(), Kind::Float));
        }
        columns
    }

    /// `rows` as the table of `trials.csv`.
    pub fn table(&self, rows: &[TrialRow]) -> Columns {
        let mut t = Columns::new(self.columns()).expect("distinct metric and fixed column names");
        for r in rows {
            let mut row: Vec<Cell> =
                vec![r.point.into(), r.trial.into(), r.strategy.label().into(), r.iteration.into()];
            row.extend(self.names.iter().map(|&m| r.metrics.get(m).into()));
            row.push(r.scoring_episodes.into());
            row.push(r.log.chosen.map(|k| k + 1).into());
            row.extend((0..self.candidates).map(|i| r.log.criterion.get(i).copied().into()));
            row.push(r.log.solver.map(Solver::name).into());
            row.push(r.log.rank.into());
            row.push(r.log.nu.into());
            row.push(r.log.ess.into());
            row.extend([r.log.reward_samples.into(), r.log.transitions.into(), r.log.physics_steps.into()]);
            if self.rollouts {
                let g = r.rollout.as_ref();
                row.push(g.map(Rollout::action_string).into());
                row.push(g.and_then(|g| g.hit_step).into());
                row.push(g.map(|g| g.carry).into());
            }
            t.push(row).expect("cells of the declared kinds");
        }
        t
    }

    /// Reads the rows of a `trials.csv` written with these metric names and candidates (with or
    /// without rollouts); the header must be exactly the one [`TrialColumns::table`] gives.
    pub fn read(names: &[Metric], candidates: usize, text: &str) -> Result<Vec<TrialRow>, ReportError> {
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let header = reader.headers().map_err(|e| ReportError::table(ResultFile::Trials.name(), e))?.clone();
        let rollouts = header.iter().any(|h| h == "greedy_actions");
        let columns = TrialColumns { names, candidates, rollouts };
        if !columns.accepts(&header) {
            return Err(ReportError::table(
                ResultFile::Trials.name(),
                format!("unexpected columns {:?} (expected {:?})", header.iter().collect::<Vec<_>>(), columns.header()),
            ));
        }
        let column = |name: &str| header.iter().position(|h| h == name).expect("the header was checked");
        let metric_columns: Vec<(Metric, usize)> = names.iter().map(|&n| (n, column(n.column()))).collect();
        let j_columns: Vec<usize> = (1..=candidates).map(|k| column(&Self::j_column(k))).collect();
        reader
            .records()
            .enumerate()
            .map(|(i, record)| {
                let bad = |what: String| ReportError::table(format!("{} row {}", ResultFile::Trials, i + 2), what);
                let record = record.map_err(|e| bad(e.to_string()))?;
                let fixed: FixedColumns = record.deserialize(Some(&header)).map_err(|e| bad(e.to_string()))?;
                let number = |c: usize| record[c].parse::<f64>().map_err(|_| bad(format!("bad {}", &header[c])));
                // A row without a rollout has all three columns empty (what `write` gives it).
                let none = fixed.greedy_actions.as_deref().unwrap_or_default().is_empty()
                    && fixed.greedy_hit_step.is_none()
                    && fixed.greedy_carry.is_none();
                let rollout = if rollouts && !none {
                    let text = fixed.greedy_actions.unwrap_or_default();
                    Some(Rollout {
                        actions: Rollout::parse_actions(&text)
                            .ok_or_else(|| bad(format!("greedy_actions {text:?} are not digits 1-9")))?,
                        hit_step: fixed.greedy_hit_step,
                        carry: fixed.greedy_carry.ok_or_else(|| bad("no greedy_carry".into()))?,
                    })
                } else {
                    None
                };
                Ok(TrialRow {
                    point: fixed.point,
                    trial: fixed.trial,
                    strategy: fixed.strategy,
                    iteration: fixed.iteration,
                    metrics: Metrics::of(
                        metric_columns.iter().map(|&(m, c)| Ok((m, number(c)?))).collect::<Result<Vec<_>, _>>()?,
                    ),
                    scoring_episodes: fixed.scoring_episodes,
                    rollout,
                    log: IterationLog {
                        chosen: match fixed.chosen_k {
                            Some(0) => return Err(bad("chosen_k 0 (candidates are numbered from 1)".into())),
                            k => k.map(|k| k - 1),
                        },
                        criterion: j_columns
                            .iter()
                            .filter(|&&c| !record[c].is_empty())
                            .map(|&c| number(c))
                            .collect::<Result<_, _>>()?,
                        solver: fixed.solver,
                        rank: fixed.rank,
                        nu: fixed.nu,
                        ess: fixed.ess,
                        reward_samples: fixed.reward_samples,
                        transitions: fixed.transitions,
                        physics_steps: fixed.physics_steps,
                    },
                    theta: None,
                    job_time: std::time::Duration::ZERO,
                })
            })
            .collect()
    }
}

#[cfg(feature = "physics")]
/// One row of `policies.csv`: per trial × strategy × iteration, the greedy policy's zero-noise
/// rollout and the share of scoring test episodes.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct PolicyRow {
    /// Grid point index.
    pub point: usize,
    /// Trial index.
    pub trial: usize,
    /// The strategy.
    pub strategy: Strategy,
    /// l (0: the initial policy).
    pub iteration: usize,
    /// The greedy action sequence, one digit (1-based action) per step.
    pub greedy_actions: String,
    /// The step of the first hit, if any.
    pub greedy_hit_step: Option<usize>,
    /// The rollout's carry.
    pub greedy_carry: f64,
    /// Scoring test episodes / test episodes.
    pub scoring_fraction: f64,
}

#[cfg(feature = "physics")]
impl PolicyRow {
    /// The rows of every `rows` entry with a rollout (`test_episodes(point)` per measurement).
    pub fn of(rows: &[TrialRow], test_episodes: impl Fn(usize) -> usize) -> Vec<PolicyRow> {
        rows.iter()
            .filter_map(|r| {
                let g = r.rollout.as_ref()?;
                Some(PolicyRow {
                    point: r.point,
                    trial: r.trial,
                    strategy: r.strategy,
                    iteration: r.iteration,
                    greedy_actions: g.action_string(),
                    greedy_hit_step: g.hit_step,
                    greedy_carry: g.carry,
                    scoring_fraction: r.scoring_episodes as f64 / test_episodes(r.point) as f64,
                })
            })
            .collect()
    }

    /// `rows` as the table of `policies.csv`.
    pub fn table(rows: &[PolicyRow]) -> Columns {
        let mut t = Columns::new([
            ("point", Kind::Int),
            ("trial", Kind::Int),
            ("strategy", Kind::Text),
            ("iteration", Kind::Int),
            ("greedy_actions", Kind::Text),
            ("greedy_hit_step", Kind::OptInt),
            ("greedy_carry", Kind::Float),
            ("scoring_fraction", Kind::Float),
        ])
        .expect("distinct metric and fixed column names");
        for r in rows {
            t.push(vec![
                r.point.into(),
                r.trial.into(),
                r.strategy.label().into(),
                r.iteration.into(),
                r.greedy_actions.as_str().into(),
                r.greedy_hit_step.into(),
                r.greedy_carry.into(),
                r.scoring_fraction.into(),
            ])
            .expect("cells of the declared kinds");
        }
        t
    }
}
