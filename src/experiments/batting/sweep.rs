//! Parameter sweeps of the batting experiment (docs/choices.md §5): the cartesian grid over any
//! numeric key of Figure 6's configuration (scene, learning, basis), every grid point running
//! the run's strategies on the same trial seeds (common random numbers across points and
//! strategies). Besides the curves, a sweep reports per point the scene's reference levels, the
//! final performance and rise of each strategy, and AL against the best fixed strategy (paired).

use serde::{Deserialize, Serialize};

use crate::experiments::batting::fig6::{Fig6Config, References, METRICS, PERFORMANCE, SHORT_FORMS};
use crate::experiments::config::checked::{Check, Checked, ConfigError, SweepError};
use crate::experiments::config::file::{layered, ConfigFileError, Layered};
use crate::experiments::error::ExperimentError;
use crate::experiments::results::file::ResultFile;
use crate::experiments::results::rows::{paired, per_trial, point_curves, TrialRow};
use crate::experiments::results::summary::{totals, Summary};
use crate::experiments::results::trial_files::{PolicyRow, TrialColumns};
use crate::experiments::runs::job::Shard;
use crate::experiments::runs::protocol::{Plan, Protocol};
use crate::experiments::runs::runner::run_jobs;
use crate::experiments::runs::store::JobStore;
use crate::experiments::Experiment;
use crate::experiments::RunOutput;
use crate::keys;
use crate::learning::iteration::Strategy;
use crate::report::columns::{Cell, Columns, Kind};
use crate::report::figure::figure_files;
use crate::report::plot::{Heatmap, Line, Panel};
use crate::report::progress::Progress;
use crate::report::stats::Stats;

/// One swept parameter and its values, in the order given, with any parameters that move
/// together with it (`--set "pin.height=0.3,0.6;arm.height=0.4,0.7"`: the i-th grid value sets
/// the i-th value of every linked key).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// A dotted key of Figure 6's configuration as the user spelled it (`ball.distance`,
    /// `scene.noise.std`, `episodes`, `basis.sigma`, `candidates.1.mu`, …).
    pub key: String,
    /// Its values.
    pub values: Vec<f64>,
    /// Keys set together with this one, each with as many values.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub linked: Vec<Axis>,
}

/// A sweep: Figure 6's configuration and the grid axes (the first axis varies slowest).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SweepConfig {
    /// The learning parameters and the base scene (a `[base]` table over Figure 6's defaults).
    #[serde(deserialize_with = "layered")]
    pub base: Fig6Config,
    /// The grid.
    pub axes: Vec<Axis>,
}

/// Keys whose value is shared by the whole grid: they define the jobs.
const NOT_SWEEPABLE: [&str; 2] = ["seed", "trials"];

impl Axis {
    /// The key's canonical spelling in `base`.
    fn canonical(&self, base: &Fig6Config) -> Result<String, SweepError> {
        let key = keys::resolve(base, &self.key, &SHORT_FORMS)?;
        if NOT_SWEEPABLE.contains(&key.as_str()) {
            return Err(SweepError::NotSweepable(key));
        }
        Ok(key)
    }

    /// Parses `KEY=V1,V2,...`, or several such joined by `;` for keys that move together; each
    /// value is checked against its key's type and range on `base`.
    pub fn parse(base: &Fig6Config, text: &str) -> Result<Axis, SweepError> {
        let mut parts = text.split(';').map(|part| Self::parse_one(base, part));
        let mut axis = parts.next().expect("split yields one part")?;
        axis.linked = parts.collect::<Result<_, _>>()?;
        axis.check_linked()?;
        Ok(axis)
    }

    /// Every linked key has one value per value of the axis.
    fn check_linked(&self) -> Result<(), SweepError> {
        match self.linked.iter().find(|l| l.values.len() != self.values.len()) {
            Some(l) => Err(SweepError::LinkedLength {
                key: l.key.clone(),
                got: l.values.len(),
                axis: self.key.clone(),
                expected: self.values.len(),
            }),
            None => Ok(()),
        }
    }

    fn parse_one(base: &Fig6Config, text: &str) -> Result<Axis, SweepError> {
        let (key, values) = keys::split_assignment(text).ok_or_else(|| SweepError::Malformed(text.to_string()))?;
        let axis = Axis { key: key.to_string(), values: Vec::new(), linked: Vec::new() };
        let canonical = axis.canonical(base)?;
        let values = values
            .split(',')
            .map(|v| {
                let cfg = keys::set(base, &canonical, v)?;
                cfg.check()?;
                Ok(keys::get(&cfg, &canonical).expect("the key was just set"))
            })
            .collect::<Result<Vec<f64>, SweepError>>()?;
        Ok(Axis { values, ..axis })
    }

    /// This axis and its linked keys, in column order.
    pub fn members(&self) -> impl Iterator<Item = &Axis> {
        std::iter::once(self).chain(&self.linked)
    }
}

impl Layered for SweepConfig {}

impl Check for SweepConfig {
    /// The checked configuration of every grid point.
    type Derived = Vec<Checked<Fig6Config>>;
    /// The grid has at least one axis, and every grid point is a valid Figure 6 configuration.
    fn check(&self) -> Result<Self::Derived, ConfigError> {
        if self.axes.is_empty() {
            let e = crate::learning::params::invalid("axes", "[]", "at least one KEY=V1,V2,... axis");
            return Err(e.into());
        }
        self.configs().map_err(|e| ConfigError::Sweep(Box::new(e)))
    }
}

impl Checked<SweepConfig> {
    /// The checked configuration of every grid point, in grid order (first axis slowest).
    pub fn points(&self) -> &[Checked<Fig6Config>] {
        self.derived()
    }
}

/// A physics sweep of Figure 6 (docs/choices.md §5).
pub struct Sweep;

impl Protocol for Sweep {
    type Config = SweepConfig;
    const EXPERIMENT: Experiment = Experiment::named("batting-sweep");
    const ABOUT: &'static str = "a physics sweep of Figure 6 over any numeric key (docs/choices.md §5)";
    const COMMAND: &'static str = "batting sweep";
    fn ci_config() -> SweepConfig {
        let mut base = Fig6Config::default();
        (base.learning.seed, base.learning.trials, base.iteration.iterations) = (14, 2, 1);
        base.learning.criterion_repeats = 2;
        let axes = vec![Axis { key: "ball.distance".into(), values: vec![0.9, 1.0], linked: Vec::new() }];
        SweepConfig { base, axes }
    }
    fn plan(cfg: &Checked<SweepConfig>) -> Result<Plan, ExperimentError> {
        let points = cfg.points();
        Ok(Plan {
            seed: cfg.base.learning.seed,
            strategies: vec![cfg.base.strategies.clone(); points.len()],
            trials: cfg.base.learning.trials,
            iterations: points.iter().map(|p| p.iteration.iterations).collect(),
            metrics: METRICS.to_vec(),
            candidates: cfg.base.candidates.len(),
        })
    }
    /// Runs the jobs of `shard` of the sweep that `store` has not finished and returns the shard's
    /// rows.
    fn rows(
        cfg: &Checked<SweepConfig>,
        shard: Shard,
        store: &dyn JobStore,
        progress: &Progress,
    ) -> Result<Vec<TrialRow>, ExperimentError> {
        let points = cfg.points().iter().map(Checked::<Fig6Config>::point).collect::<Result<Vec<_>, _>>()?;
        run_jobs(&points, cfg.base.learning.seed, cfg.base.learning.trials, shard, store, progress)
    }
    /// The files of a whole sweep from its rows (also used to merge shards):
    /// - `sweep.csv`: grid values, strategy, iteration, mean, std, se, n of the performance;
    /// - `grid.csv`: per point its values, the scene's reference levels, the best fixed strategy and
    ///   AL minus it (paired over trials);
    /// - `finals.csv`: per point and strategy the final performance and its rise from iteration 1;
    /// - `trials.csv`, `policies.csv`;
    /// - `sweep.svg`/`.png`: final performance against each swept parameter (mean over the other
    ///   axes, standard-error bars), and for a two-axis grid `heatmap.svg`/`.png`: the final
    ///   performance per strategy and AL minus the best fixed strategy, significant cells starred.
    ///
    /// Computes the reference levels of every distinct scene on the current rayon pool.
    fn output(cfg: &Checked<SweepConfig>, rows: &[TrialRow]) -> Result<RunOutput, ExperimentError> {
        let points = cfg.points();
        let grid = cfg.grid();
        let cells_of = cfg.grid_cells();
        let keys: Vec<&str> = cfg.axes.iter().flat_map(Axis::members).map(|a| a.key.as_str()).collect();
        let strategies = &cfg.base.strategies;
        let mut header = vec![("point", Kind::Int)];
        header.extend(keys.iter().map(|&k| (k, Kind::Float)));
        let with = |more: &[(&'static str, Kind)]| header.iter().chain(more).copied().collect::<Vec<_>>();
        let mut grid_table = Columns::new(with(&[
            ("ceiling_actions", Kind::Text),
            ("ceiling_carry", Kind::Float),
            ("ceiling_performance", Kind::Float),
            ("random_performance", Kind::Float),
            ("best_fixed", Kind::Text),
            ("al_minus_best_fixed_mean", Kind::Float),
            ("al_minus_best_fixed_se", Kind::Float),
        ]))
        .expect("distinct axis keys, none a fixed column name");
        let mut finals_table = Columns::new(with(&[
            ("strategy", Kind::Text),
            ("final_mean", Kind::Float),
            ("final_se", Kind::Float),
            ("rise_mean", Kind::Float),
            ("rise_se", Kind::Float),
            ("n", Kind::Int),
        ]))
        .expect("distinct axis keys, none a fixed column name");
        let mut sweep = Columns::new(with(&[
            ("strategy", Kind::Text),
            ("iteration", Kind::Int),
            ("mean", Kind::Float),
            ("std", Kind::Float),
            ("se", Kind::Float),
            ("n", Kind::Int),
        ]))
        .expect("distinct axis keys, none a fixed column name");
        let mut references: Vec<(&Fig6Config, References)> = Vec::new();
        let mut all_finals = Vec::new();
        for (p, (values, point)) in cells_of.iter().zip(points).enumerate() {
            let cells: Vec<Cell> = std::iter::once(p.into()).chain(values.iter().map(|&v| v.into())).collect();
            let last = point.iteration.iterations;
            let curves = point_curves(rows, p);
            for s in strategies {
                for l in 0..=last {
                    if let Some(st) = curves.stats(&s.label(), l, PERFORMANCE) {
                        let mut row = cells.clone();
                        row.extend([
                            s.label().into(),
                            l.into(),
                            st.mean.into(),
                            st.std.into(),
                            st.se.into(),
                            st.n.into(),
                        ]);
                        sweep.push(row).expect("cells of the declared kinds");
                    }
                }
            }
            let same_scene = |c: &Fig6Config| {
                c.scene == point.scene
                    && c.learning.steps == point.learning.steps
                    && c.test_episodes == point.test_episodes
                    && c.learning.gamma == point.learning.gamma
            };
            if !references.iter().any(|(c, _)| same_scene(c)) {
                references.push((point, References::of(point)?));
            }
            let refs = &references.iter().find(|(c, _)| same_scene(c)).expect("just added").1;
            let finals = point_finals(rows, p, last, strategies);
            let mut row = cells.clone();
            row.extend([
                refs.ceiling.as_ref().map(|c| c.action_string()).into(),
                refs.ceiling.as_ref().map(|c| c.carry).into(),
                refs.ceiling_performance.into(),
                refs.random_policy.into(),
                finals.best_fixed.as_ref().map(|b| b.0.label()).into(),
            ]);
            row.extend(mean_se(&finals.best_fixed.as_ref().and_then(|b| b.1)));
            grid_table.push(row).expect("cells of the declared kinds");
            for (s, fin, rise) in &finals.strategies {
                let mut row = cells.clone();
                row.push(s.label().into());
                row.extend(mean_se(fin));
                row.extend(mean_se(rise));
                row.push(fin.as_ref().map_or(0, |f| f.n).into());
                finals_table.push(row).expect("cells of the declared kinds");
            }
            all_finals.push(finals);
        }

        let summary = Summary { grid_points: Some(grid.len()), ..totals(rows) };
        let rollouts = rows.iter().any(|r| r.rollout.is_some());
        let mut out = RunOutput::new(summary);
        out.push_table(ResultFile::Sweep, sweep);
        out.push_table(ResultFile::Grid, grid_table);
        out.push_table(ResultFile::Finals, finals_table);
        out.push_table(
            ResultFile::Trials,
            TrialColumns { names: &METRICS, candidates: cfg.base.candidates.len(), rollouts }.table(rows),
        );
        out.push_table(ResultFile::Policies, PolicyRow::table(&PolicyRow::of(rows, |p| points[p].test_episodes)));
        out.extend_files(figure_files(
            "sweep",
            "Batting sweep: final performance",
            &marginals(cfg, &grid, &all_finals),
        ));
        if let Some(maps) = heatmaps(cfg, &all_finals) {
            out.extend_files(figure_files("heatmap", "Batting sweep: final performance per grid point", &maps));
        }
        Ok(out)
    }
}

impl SweepConfig {
    /// A sweep's TOML text with its `[base]` read over `base` (a preset) instead of Figure 6's
    /// defaults.
    pub fn from_toml_with_base(text: &str, base: Fig6Config) -> Result<SweepConfig, ConfigFileError> {
        let mut table: toml::Table =
            text.parse().map_err(|e: toml::de::Error| ConfigFileError::Syntax(e.to_string().trim().to_string()))?;
        let base = match table.remove("base") {
            Some(toml::Value::Table(t)) => Fig6Config::from_table_over(t, base)
                .map_err(|e| ConfigFileError::Table { table: "base", source: Box::new(e) })?,
            Some(_) => {
                return Err(ConfigFileError::Value { key: Some("base".into()), reason: "expected a table".into() })
            }
            None => base,
        };
        let rest = SweepConfig::from_table(table)?;
        Ok(SweepConfig { base, axes: rest.axes })
    }

    /// This sweep with the axes `given` (the command line's `--set`) added after its own: a given
    /// axis replaces the sweep's axis of the same key.
    pub fn with_axes(mut self, given: Vec<Axis>) -> SweepConfig {
        self.axes.retain(|a| !given.iter().any(|g| g.key == a.key));
        self.axes.extend(given);
        self
    }

    /// The grid points in order (first axis slowest), each as its values, one per axis.
    pub fn grid(&self) -> Vec<Vec<f64>> {
        self.grid_indices().iter().map(|ix| self.axes.iter().zip(ix).map(|(a, &i)| a.values[i]).collect()).collect()
    }

    /// The configuration of every grid point, each validated as a whole (relations between
    /// parameters included) before anything runs.
    pub fn configs(&self) -> Result<Vec<Checked<Fig6Config>>, SweepError> {
        let members: Vec<&Axis> = self.axes.iter().flat_map(Axis::members).collect();
        let canonical = members.iter().map(|a| a.canonical(&self.base)).collect::<Result<Vec<_>, _>>()?;
        if let Some(i) = (0..canonical.len()).find(|&i| canonical[..i].contains(&canonical[i])) {
            return Err(SweepError::Twice(canonical[i].clone()));
        }
        self.axes.iter().try_for_each(Axis::check_linked)?;
        self.grid_indices()
            .iter()
            .map(|indices| {
                let mut cfg = self.base.clone();
                let mut key = canonical.iter();
                for (axis, &i) in self.axes.iter().zip(indices) {
                    for member in axis.members() {
                        cfg = keys::set(&cfg, key.next().expect("one key per member"), &member.values[i].to_string())?;
                    }
                }
                Ok(Checked::new(cfg)?)
            })
            .collect()
    }

    /// The grid points as value indices, one per axis (first axis slowest).
    fn grid_indices(&self) -> Vec<Vec<usize>> {
        self.axes.iter().fold(vec![Vec::new()], |points, axis| {
            points
                .into_iter()
                .flat_map(|p| {
                    (0..axis.values.len()).map(move |i| {
                        let mut q = p.clone();
                        q.push(i);
                        q
                    })
                })
                .collect()
        })
    }

    /// The value columns of every grid point: each axis's value followed by its linked keys'.
    fn grid_cells(&self) -> Vec<Vec<f64>> {
        self.grid_indices()
            .iter()
            .map(|indices| {
                self.axes.iter().zip(indices).flat_map(|(a, &i)| a.members().map(move |m| m.values[i])).collect()
            })
            .collect()
    }

    /// The number of jobs of the whole sweep.
    pub fn jobs(&self) -> usize {
        self.grid().len() * self.base.learning.trials * self.base.strategies.len()
    }
}

/// What one grid point shows at its last iteration.
struct PointFinals {
    /// Per strategy: final performance, and its rise from iteration 1 (paired), if present.
    strategies: Vec<(Strategy, Option<Stats>, Option<Stats>)>,
    /// The fixed strategy with the highest final mean, and AL minus it (paired).
    best_fixed: Option<(Strategy, Option<Stats>)>,
}

fn point_finals(rows: &[TrialRow], point: usize, last: usize, strategies: &[Strategy]) -> PointFinals {
    let stats = |s: Strategy| {
        let v: Vec<f64> = per_trial(rows, point, s, last, PERFORMANCE).iter().map(|x| x.1).collect();
        Stats::of(&v).ok()
    };
    let list: Vec<_> = strategies
        .iter()
        .map(|&s| {
            (
                s,
                stats(s),
                paired(&per_trial(rows, point, s, last, PERFORMANCE), &per_trial(rows, point, s, 1, PERFORMANCE)),
            )
        })
        .collect();
    let best = list
        .iter()
        .filter(|(s, f, _)| s.is_fixed() && f.is_some())
        .max_by(|a, b| {
            a.1.as_ref()
                .map(|x| x.mean)
                .partial_cmp(&b.1.as_ref().map(|x| x.mean))
                .expect("finite means: Stats::of refuses the rest")
        })
        .map(|(s, _, _)| *s);
    let best_fixed = best.filter(|_| strategies.contains(&Strategy::Active)).map(|b| {
        (
            b,
            paired(
                &per_trial(rows, point, Strategy::Active, last, PERFORMANCE),
                &per_trial(rows, point, b, last, PERFORMANCE),
            ),
        )
    });
    PointFinals { strategies: list, best_fixed }
}

/// The cells of a statistic: mean and standard error, or two empty cells.
fn mean_se(s: &Option<Stats>) -> [Cell; 2] {
    [s.as_ref().map(|s| s.mean).into(), s.as_ref().map(|s| s.se).into()]
}

/// A difference is marked significant beyond this many standard errors.
pub const SIGNIFICANT_SE: f64 = 2.0;

/// One panel per axis: each strategy's final performance against the axis's values, averaged
/// over the other axes, with standard-error bars (the points' SEs combined).
fn marginals(cfg: &SweepConfig, grid: &[Vec<f64>], finals: &[PointFinals]) -> Vec<Panel> {
    cfg.axes
        .iter()
        .enumerate()
        .map(|(a, axis)| Panel {
            title: format!("final performance vs {}", axis.key),
            x_label: axis.key.clone(),
            y_label: "performance".into(),
            lines: cfg
                .base
                .strategies
                .iter()
                .enumerate()
                .map(|(k, s)| Line {
                    label: s.label(),
                    dashed: s.is_fixed(),
                    points: axis
                        .values
                        .iter()
                        .filter_map(|&v| {
                            let at: Vec<&Stats> = grid
                                .iter()
                                .zip(finals)
                                .filter(|(g, _)| g[a] == v)
                                .filter_map(|(_, f)| f.strategies[k].1.as_ref())
                                .collect();
                            let n = at.len() as f64;
                            let mean = at.iter().map(|s| s.mean).sum::<f64>() / n;
                            let se = at.iter().map(|s| s.se * s.se).sum::<f64>().sqrt() / n;
                            (!at.is_empty()).then_some((v, mean, se))
                        })
                        .collect(),
                })
                .collect(),
            references: Vec::new(),
        })
        .collect()
}

/// For a grid with exactly two axes of several values (other axes hold one value each): one
/// heatmap of the final performance per strategy, and one of AL minus the best fixed strategy
/// (paired), starred where it is beyond [`SIGNIFICANT_SE`] SEs.
fn heatmaps(cfg: &SweepConfig, finals: &[PointFinals]) -> Option<Vec<Heatmap>> {
    let varied: Vec<usize> = (0..cfg.axes.len()).filter(|&a| cfg.axes[a].values.len() > 1).collect();
    let &[ya, xa] = varied.as_slice() else { return None };
    let (ys, xs) = (&cfg.axes[ya].values, &cfg.axes[xa].values);
    let cell = |i: usize, j: usize| &finals[i * xs.len() + j];
    let map = |title: String, value: &dyn Fn(&PointFinals) -> Option<Stats>, diverging: bool| Heatmap {
        title,
        x_label: cfg.axes[xa].key.clone(),
        y_label: cfg.axes[ya].key.clone(),
        xs: xs.clone(),
        ys: ys.clone(),
        cells: (0..ys.len())
            .map(|i| (0..xs.len()).map(|j| value(cell(i, j)).map_or(f64::NAN, |s| s.mean)).collect())
            .collect(),
        marked: (0..ys.len())
            .map(|i| {
                (0..xs.len())
                    .map(|j| diverging && value(cell(i, j)).is_some_and(|s| s.mean.abs() > SIGNIFICANT_SE * s.se))
                    .collect()
            })
            .collect(),
        diverging,
    };
    let mut maps: Vec<Heatmap> = cfg
        .base
        .strategies
        .iter()
        .enumerate()
        .map(|(k, s)| map(format!("{s}: final"), &|f: &PointFinals| f.strategies[k].1, false))
        .collect();
    if cfg.base.strategies.contains(&Strategy::Active) && cfg.base.strategies.iter().any(Strategy::is_fixed) {
        maps.push(map(
            format!("AL − best fixed (* beyond {SIGNIFICANT_SE} SE)"),
            &|f: &PointFinals| f.best_fixed.as_ref().and_then(|b| b.1),
            true,
        ));
    }
    Some(maps)
}
