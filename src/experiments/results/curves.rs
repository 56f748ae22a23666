//! Tidy result tables (docs/choices.md §4): `curves.csv` holds one row per series × x × metric with mean,
//! std, standard error and n over trials, built from per-trial values.

use std::collections::BTreeMap;

use crate::experiments::results::metric::Metric;
use crate::report::columns::{Columns, Kind};
use crate::report::plot::{Line, Panel};
use crate::report::stats::Stats;

/// The columns of `curves.csv`.
pub const CURVE_COLUMNS: [(&str, Kind); 8] = [
    ("series", Kind::Text),
    ("x", Kind::Int),
    ("metric", Kind::Text),
    ("mean", Kind::Float),
    ("median", Kind::Float),
    ("std", Kind::Float),
    ("se", Kind::Float),
    ("n", Kind::Int),
];

/// What a panel draws at each x.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Band {
    /// The mean with the standard deviation as error bars (the paper's Figures 2–3).
    MeanStd,
    /// The mean with the standard error as error bars (the curves of Figures 4 and 6).
    MeanSe,
    /// The median alone (Figures 2–3 at λ = 0, where a few near-singular fits dominate the mean).
    Median,
}

/// One point of a curve: its series (a strategy's label, or Figures 2–3's base policy), its x
/// (the iteration, or the candidate k) and its metric.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct CurvePoint {
    /// The series.
    pub series: String,
    /// x.
    pub x: usize,
    /// The metric.
    pub metric: Metric,
}

/// Per-trial values grouped by curve point, kept in first-seen order.
#[derive(Clone, Debug, Default)]
pub struct Curves {
    order: Vec<CurvePoint>,
    values: BTreeMap<CurvePoint, Vec<f64>>,
}

impl Curves {
    /// Adds one trial's value.
    pub fn add(&mut self, series: &str, x: usize, metric: Metric, value: f64) {
        let key = CurvePoint { series: series.to_string(), x, metric };
        let entry = self.values.entry(key.clone()).or_default();
        if entry.is_empty() {
            self.order.push(key);
        }
        entry.push(value);
    }

    /// The statistics of one curve point.
    pub fn stats(&self, series: &str, x: usize, metric: Metric) -> Option<Stats> {
        let key = CurvePoint { series: series.to_string(), x, metric };
        self.values.get(&key).and_then(|v| Stats::of(v).ok())
    }

    /// `curves.csv`.
    pub fn table(&self) -> Columns {
        let mut t = Columns::new(CURVE_COLUMNS).expect("fixed column names");
        for key in &self.order {
            // Every key holds at least the value that created it.
            let Ok(s) = Stats::of(&self.values[key]) else { continue };
            t.push(vec![
                key.series.as_str().into(),
                key.x.into(),
                key.metric.column().into(),
                s.mean.into(),
                s.median.into(),
                s.std.into(),
                s.se.into(),
                s.n.into(),
            ])
            .expect("cells of the declared kinds");
        }
        t
    }

    /// A plot panel of `metric` against x, one line per series in `series` (name, drawn dashed:
    /// the paper dashes its fixed strategies), drawn as `band` says.
    pub fn panel(
        &self,
        title: &str,
        x_label: &str,
        y_label: &str,
        metric: Metric,
        series: &[(String, bool)],
        band: Band,
    ) -> Panel {
        let lines = series
            .iter()
            .map(|(name, dashed)| {
                let points = self
                    .order
                    .iter()
                    .filter(|k| &k.series == name && k.metric == metric)
                    .filter_map(|k| {
                        let s = Stats::of(&self.values[k]).ok()?;
                        let x = k.x as f64;
                        Some(match band {
                            Band::MeanStd => (x, s.mean, s.std),
                            Band::MeanSe => (x, s.mean, s.se),
                            Band::Median => (x, s.median, 0.0),
                        })
                    })
                    .collect();
                Line { label: name.clone(), points, dashed: *dashed }
            })
            .collect();
        Panel { title: title.into(), x_label: x_label.into(), y_label: y_label.into(), lines, references: Vec::new() }
    }
}
