//! Mean, median, standard deviation, standard error and count of a sample (docs/choices.md §4 curve rows).

use serde::Serialize;
use thiserror::Error;

/// A sample that has no statistics.
#[derive(Clone, Copy, Debug, Error, PartialEq)]
pub enum StatsError {
    /// No value.
    #[error("the sample is empty")]
    Empty,
    /// A NaN or an infinity, which would make the mean and the median disagree silently.
    #[error("value {index} of the sample is not finite ({value})")]
    NonFinite {
        /// Its 0-based position.
        index: usize,
        /// The value.
        value: f64,
    },
}

/// Summary statistics of n values.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Stats {
    /// Sample mean.
    pub mean: f64,
    /// Sample median (the mean of the two middle values for even n): robust where a few
    /// near-singular fits make the mean explode (docs/chain-walk.md §2.1).
    pub median: f64,
    /// Sample standard deviation (n − 1 in the denominator; undefined, NaN, for n = 1).
    pub std: f64,
    /// Standard error of the mean, std/√n (undefined, NaN, for n = 1: one value says nothing of
    /// its spread).
    pub se: f64,
    /// n.
    pub n: usize,
}

impl Stats {
    /// The statistics of `values`: an error for an empty sample or one with a non-finite value.
    pub fn of(values: &[f64]) -> Result<Self, StatsError> {
        let n = values.len();
        if n == 0 {
            return Err(StatsError::Empty);
        }
        if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(StatsError::NonFinite { index, value });
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let var =
            if n > 1 { values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64 } else { f64::NAN };
        let std = var.sqrt();
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let median = if n % 2 == 1 { sorted[n / 2] } else { (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0 };
        Ok(Self { mean, median, std, se: std / (n as f64).sqrt(), n })
    }

    /// True when the spread is defined (n ≥ 2).
    pub fn has_spread(&self) -> bool {
        self.n >= 2
    }
}

/// Spearman's rank correlation of two equally long samples (average ranks for ties); `None` when
/// the lengths differ or the samples are empty.
pub fn spearman(a: &[f64], b: &[f64]) -> Option<f64> {
    if a.len() != b.len() {
        return None;
    }
    let (ra, rb) = (ranks(a), ranks(b));
    let (ma, mb) = (Stats::of(&ra).ok()?.mean, Stats::of(&rb).ok()?.mean);
    let cov: f64 = ra.iter().zip(&rb).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = ra.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = rb.iter().map(|y| (y - mb).powi(2)).sum();
    Some(cov / (va * vb).sqrt())
}

fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&i, &j| values[i].total_cmp(&values[j]));
    let mut ranks = vec![0.0; values.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && values[order[j + 1]] == values[order[i]] {
            j += 1;
        }
        let rank = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            ranks[k] = rank;
        }
        i = j + 1;
    }
    ranks
}
