//! Physics parameter sweeps of the batting experiment: the cartesian grid over any scene or noise
//! parameter (the dotted keys of [`SceneConfig`]), every grid point running Figure 6's strategies
//! on the same trial seeds (common random numbers across points and strategies).

use serde::{Deserialize, Serialize};

use super::api_runner::{point_curves, run_jobs, strategies, totals, Shard, TrialRow, trial_table};
use super::batting_fig6::{Fig6Config, METRICS};
use super::RunOutput;
use crate::learning::iteration::Strategy;
use crate::physics::scene_config::{SceneConfig, SceneError};
use crate::report::files::{num, Table};
use crate::report::plot::{figure_files, Line, Panel};
use crate::report::progress::Progress;
use crate::report::stats::Stats;

/// One swept parameter and its values, in the order given.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// A dotted scene key (`ball.distance`, `noise.std`, …).
    pub key: String,
    /// Its values.
    pub values: Vec<f64>,
}

/// A sweep: Figure 6's configuration and the grid axes (the first axis varies slowest).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepConfig {
    /// The learning parameters and the base scene.
    pub base: Fig6Config,
    /// The grid.
    pub axes: Vec<Axis>,
}

/// Parses one `KEY=V1,V2,...` into an axis (values checked against the key's range).
pub fn parse_axis(text: &str) -> Result<Axis, SceneError> {
    let unknown = || SceneError::UnknownKey { key: text.to_string(), valid: SceneConfig::keys().join(", ") };
    let (key, values) = text.split_once('=').ok_or_else(unknown)?;
    let key = key.trim();
    let mut probe = SceneConfig::default();
    let values = values
        .split(',')
        .map(|v| {
            probe.set(key, v)?;
            Ok(v.trim().parse::<f64>().expect("set() parsed it"))
        })
        .collect::<Result<Vec<f64>, SceneError>>()?;
    Ok(Axis { key: key.to_string(), values })
}

impl SweepConfig {
    /// The grid points in order (first axis slowest), each as its values, one per axis.
    pub fn grid(&self) -> Vec<Vec<f64>> {
        self.axes.iter().fold(vec![Vec::new()], |points, axis| {
            points
                .into_iter()
                .flat_map(|p| {
                    axis.values.iter().map(move |&v| {
                        let mut q = p.clone();
                        q.push(v);
                        q
                    })
                })
                .collect()
        })
    }

    /// The scene of every grid point, each validated as a whole (relations between parameters
    /// included) before anything runs.
    pub fn scenes(&self) -> Result<Vec<SceneConfig>, SceneError> {
        self.grid()
            .iter()
            .map(|values| {
                let mut scene = self.base.scene.clone();
                for (axis, v) in self.axes.iter().zip(values) {
                    scene.set(&axis.key, &v.to_string())?;
                }
                scene.validate()?;
                Ok(scene)
            })
            .collect()
    }

    /// The number of jobs of the whole sweep.
    pub fn jobs(&self) -> usize {
        self.grid().len() * self.base.trials * (self.base.candidates.len() + 1)
    }
}

/// Runs `shard` of the sweep (scenes from [`SweepConfig::scenes`]) and returns its rows.
pub fn run_rows(cfg: &SweepConfig, scenes: &[SceneConfig], shard: Shard, progress: &Progress) -> Vec<TrialRow> {
    let points: Vec<_> = scenes.iter().map(|s| cfg.base.point(s)).collect();
    run_jobs(&points, &cfg.base.measurement(), cfg.base.seed, cfg.base.trials, shard, progress)
}

/// The files of a whole sweep from its rows (also used to merge shards): `sweep.csv` (grid
/// values, strategy, iteration, mean, std, se, n of the performance), `grid.csv`, `trials.csv`,
/// and `sweep.svg` (final performance against each swept parameter, averaged over the others).
pub fn output(cfg: &SweepConfig, rows: &[TrialRow]) -> RunOutput {
    let grid = cfg.grid();
    let keys: Vec<&str> = cfg.axes.iter().map(|a| a.key.as_str()).collect();
    let labels: Vec<String> = strategies(cfg.base.candidates.len()).iter().map(Strategy::label).collect();
    let mut header = vec!["point"];
    header.extend(&keys);
    let mut grid_table = Table::new(&header);
    header.extend(["strategy", "iteration", "mean", "std", "se", "n"]);
    let mut sweep = Table::new(&header);
    let last = cfg.base.iterations;
    let mut finals: Vec<Vec<f64>> = Vec::new();
    for (p, values) in grid.iter().enumerate() {
        let cells: Vec<String> = std::iter::once(p.to_string()).chain(values.iter().map(|&v| num(v))).collect();
        grid_table.push(cells.clone());
        let curves = point_curves(rows, p, &METRICS);
        let mut point_finals = Vec::new();
        for label in &labels {
            for l in 0..=last {
                if let Some(s) = curves.stats(label, l, METRICS[0]) {
                    let mut row = cells.clone();
                    row.extend([label.clone(), l.to_string(), num(s.mean), num(s.std), num(s.se), s.n.to_string()]);
                    sweep.push(row);
                }
            }
            point_finals.push(curves.stats(label, last, METRICS[0]).map_or(f64::NAN, |s| s.mean));
        }
        finals.push(point_finals);
    }
    let panels: Vec<Panel> = cfg
        .axes
        .iter()
        .enumerate()
        .map(|(a, axis)| Panel {
            title: format!("final performance vs {}", axis.key),
            x_label: axis.key.clone(),
            y_label: "performance".into(),
            lines: labels
                .iter()
                .enumerate()
                .map(|(k, label)| Line {
                    label: label.clone(),
                    dashed: label.starts_with("k="),
                    points: axis
                        .values
                        .iter()
                        .map(|&v| {
                            let at: Vec<f64> = grid
                                .iter()
                                .zip(&finals)
                                .filter(|(g, _)| g[a] == v)
                                .map(|(_, f)| f[k])
                                .filter(|x| x.is_finite())
                                .collect();
                            let s = Stats::of(if at.is_empty() { &[f64::NAN] } else { &at });
                            (v, s.mean, 0.0)
                        })
                        .collect(),
                })
                .collect(),
        })
        .collect();

    let mut summary = totals(rows);
    summary["grid_points"] = serde_json::json!(grid.len());
    let mut files = vec![
        ("sweep.csv".to_string(), sweep.to_csv().into_bytes()),
        ("grid.csv".to_string(), grid_table.to_csv().into_bytes()),
        ("trials.csv".to_string(), trial_table(rows, &METRICS, cfg.base.candidates.len()).to_csv().into_bytes()),
    ];
    files.extend(figure_files("sweep", "Batting sweep: final performance", &panels));
    RunOutput { files, summary }
}
