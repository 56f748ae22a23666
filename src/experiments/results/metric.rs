//! Metrics of a measured policy (docs/choices.md §4, "Result files"): each is named once, as its
//! column of `trials.csv` and its `metric` in `curves.csv`, and a row holds its values by metric,
//! not by position.

/// One metric. An experiment declares its metrics as constants (`fig6::PERFORMANCE`, ...); an
/// experiment outside the crate declares its own the same way.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Metric(&'static str);

impl Metric {
    /// The metric whose column is `column`.
    pub const fn named(column: &'static str) -> Self {
        Metric(column)
    }

    /// Its column name.
    pub fn column(self) -> &'static str {
        self.0
    }
}

impl std::fmt::Display for Metric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.0)
    }
}

/// A row's metric values, in the order its measurement gives them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Metrics(Vec<(Metric, f64)>);

impl Metrics {
    /// The values `values`, each with its metric.
    pub fn of(values: impl IntoIterator<Item = (Metric, f64)>) -> Self {
        Metrics(values.into_iter().collect())
    }

    /// The value of `metric`, if the row has it.
    pub fn get(&self, metric: Metric) -> Option<f64> {
        self.0.iter().find(|(m, _)| *m == metric).map(|(_, v)| *v)
    }

    /// Every (metric, value), in order.
    pub fn iter(&self) -> impl Iterator<Item = (Metric, f64)> + '_ {
        self.0.iter().copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_found_by_their_metric_whatever_the_order() {
        const A: Metric = Metric::named("a");
        const B: Metric = Metric::named("b");
        let m = Metrics::of([(B, 2.0), (A, 1.0)]);
        assert_eq!((m.get(A), m.get(B), m.get(Metric::named("c"))), (Some(1.0), Some(2.0), None));
        assert_eq!(m.iter().map(|(m, _)| m.column()).collect::<Vec<_>>(), ["b", "a"]);
    }
}
