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
    /// Finite values whose mean, spread or median is beyond the range of a double.
    #[error("the sample's {what} is beyond the range of a double (largest value {largest:e})")]
    Overflow {
        /// "mean", "median" or "standard deviation".
        what: &'static str,
        /// The largest magnitude in the sample.
        largest: f64,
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
        let direct = Self::moments(values, 1.0);
        if direct.first_non_finite().is_none() {
            return Ok(direct);
        }
        // Sums of large values overflow although the statistics need not: compute on the values
        // divided by a power of two near the largest magnitude (an exact scaling) and scale back.
        let largest = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        // The binary exponent of the largest magnitude (a normal number, or the sums could not
        // have overflowed), read from its bits: `log2` rounds f64::MAX up to 1024.
        let exponent = ((largest.to_bits() >> 52) & 0x7ff) as i32 - 1023;
        let scaled = Self::moments(values, 2f64.powi(exponent));
        match scaled.first_non_finite() {
            None => Ok(scaled),
            Some(what) => Err(StatsError::Overflow { what, largest }),
        }
    }

    /// The statistics of `values / scale`, multiplied back by `scale`; the median from the values
    /// themselves (scaling would flush tiny values to zero).
    fn moments(values: &[f64], scale: f64) -> Self {
        let n = values.len();
        let scaled: Vec<f64> = values.iter().map(|v| v / scale).collect();
        let mean = scaled.iter().sum::<f64>() / n as f64 * scale;
        let var = if n > 1 {
            scaled.iter().map(|v| (v - mean / scale).powi(2)).sum::<f64>() / (n - 1) as f64
        } else {
            f64::NAN
        };
        let std = var.sqrt() * scale;
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let median = if n % 2 == 1 {
            sorted[n / 2]
        } else {
            let (a, b) = (sorted[n / 2 - 1], sorted[n / 2]);
            let midpoint = (a + b) / 2.0;
            if midpoint.is_finite() {
                midpoint
            } else {
                a / 2.0 + b / 2.0
            }
        };
        Self { mean, median, std, se: std / (n as f64).sqrt(), n }
    }

    /// The first statistic that is not finite, by name.
    fn first_non_finite(&self) -> Option<&'static str> {
        if !self.mean.is_finite() {
            Some("mean")
        } else if !self.median.is_finite() {
            Some("median")
        } else if self.has_spread() && !(self.std.is_finite() && self.se.is_finite()) {
            Some("standard deviation")
        } else {
            None
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_values_whose_sums_overflow_keep_finite_statistics() {
        let s = Stats::of(&[1e308, 1e308, 1.5e308]).unwrap();
        assert_eq!(s.median, 1e308);
        assert!((s.mean / (3.5e307 / 3.0 * 10.0) - 1.0).abs() < 1e-15, "{}", s.mean);
        let direct_std = (0.25f64 / 3.0).sqrt() * 1e308;
        assert!((s.std / direct_std - 1.0).abs() < 1e-12, "{} vs {direct_std}", s.std);
        assert_eq!(Stats::of(&[1e308, 1e308]).unwrap().median, 1e308);
    }

    #[test]
    fn a_spread_beyond_the_range_of_a_double_is_refused() {
        let err = Stats::of(&[f64::MAX, -f64::MAX]).unwrap_err();
        assert_eq!(err, StatsError::Overflow { what: "standard deviation", largest: f64::MAX });
    }

    #[test]
    fn ordinary_values_take_the_direct_path_bit_for_bit() {
        let values = [0.1, 0.7, 0.3, 1e-3];
        let s = Stats::of(&values).unwrap();
        assert_eq!(s.mean.to_bits(), (values.iter().sum::<f64>() / 4.0).to_bits());
        assert_eq!(s.median, (0.1 + 0.3) / 2.0);
    }
}
