//! Tidy result tables (docs/choices.md §4): `curves.csv` holds one row per series × x × metric with mean,
//! std, standard error and n over trials, built from per-trial values.

use std::collections::BTreeMap;

use crate::report::files::{num, Table};
use crate::report::plot::{Line, Panel};
use crate::report::stats::Stats;

/// The columns of `curves.csv`.
pub const CURVE_COLUMNS: [&str; 8] = ["series", "x", "metric", "mean", "median", "std", "se", "n"];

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

/// Per-trial values grouped by (series, x, metric), kept in first-seen order.
#[derive(Clone, Debug, Default)]
pub struct Curves {
    order: Vec<(String, usize, String)>,
    values: BTreeMap<(String, usize, String), Vec<f64>>,
}

impl Curves {
    /// Adds one trial's value.
    pub fn add(&mut self, series: &str, x: usize, metric: &str, value: f64) {
        let key = (series.to_string(), x, metric.to_string());
        let entry = self.values.entry(key.clone()).or_default();
        if entry.is_empty() {
            self.order.push(key);
        }
        entry.push(value);
    }

    /// The statistics of one curve point.
    pub fn stats(&self, series: &str, x: usize, metric: &str) -> Option<Stats> {
        self.values.get(&(series.to_string(), x, metric.to_string())).and_then(|v| Stats::of(v).ok())
    }

    /// `curves.csv`.
    pub fn table(&self) -> Table {
        let mut t = Table::new(&CURVE_COLUMNS);
        for key in &self.order {
            // Every key holds at least the value that created it.
            let Ok(s) = Stats::of(&self.values[key]) else { continue };
            t.push(vec![
                key.0.clone(),
                key.1.to_string(),
                key.2.clone(),
                num(s.mean),
                num(s.median),
                num(s.std),
                num(s.se),
                s.n.to_string(),
            ]);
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
        metric: &str,
        series: &[(String, bool)],
        band: Band,
    ) -> Panel {
        let lines = series
            .iter()
            .map(|(name, dashed)| {
                let points = self
                    .order
                    .iter()
                    .filter(|k| &k.0 == name && k.2 == metric)
                    .filter_map(|k| {
                        let s = Stats::of(&self.values[k]).ok()?;
                        Some(match band {
                            Band::MeanStd => (k.1 as f64, s.mean, s.std),
                            Band::MeanSe => (k.1 as f64, s.mean, s.se),
                            Band::Median => (k.1 as f64, s.median, 0.0),
                        })
                    })
                    .collect();
                Line { label: name.clone(), points, dashed: *dashed }
            })
            .collect();
        Panel { title: title.into(), x_label: x_label.into(), y_label: y_label.into(), lines, references: Vec::new() }
    }
}
