//! The invariants of a run's rows (docs/choices.md §4, "What a run trusts"): every job dealt has
//! one row for each iteration `0..=L` of its grid point, in order, and nothing else; every number
//! is finite. One function checks them wherever rows are kept or read back: a resumed run's job
//! files, a run's rows before its final write, and the shards a merge (and so `load` and the
//! equivalence gate) reads. A run therefore never writes a directory its own merge refuses.

use std::collections::BTreeMap;

use thiserror::Error;

use crate::experiments::results::rows::TrialRow;
use crate::experiments::runs::job::Job;
use crate::learning::iteration::Strategy;

/// What is wrong with a set of rows.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum RowFault {
    /// A row of no job dealt, of an iteration past L, or a second row of one iteration.
    #[error("an extra or repeated row for point {point} trial {trial} strategy {strategy} iteration {iteration}")]
    Extra {
        /// Grid point.
        point: usize,
        /// Trial.
        trial: usize,
        /// Strategy.
        strategy: Strategy,
        /// Iteration.
        iteration: usize,
    },
    /// Rows missing, the first of them named.
    #[error(
        "{missing} of its {expected} rows missing, the first for point {point} trial {trial} strategy {strategy} iteration {iteration}"
    )]
    Missing {
        /// Rows missing.
        missing: usize,
        /// Rows expected.
        expected: usize,
        /// Grid point of the first missing row.
        point: usize,
        /// Trial of the first missing row.
        trial: usize,
        /// Strategy of the first missing row.
        strategy: Strategy,
        /// Iteration of the first missing row.
        iteration: usize,
    },
    /// A job's rows out of iteration order.
    #[error("the rows of point {point} trial {trial} strategy {strategy} are out of order: iteration {iteration} after {after}")]
    Order {
        /// Grid point.
        point: usize,
        /// Trial.
        trial: usize,
        /// Strategy.
        strategy: Strategy,
        /// The iteration found.
        iteration: usize,
        /// The iteration of the job's previous row.
        after: usize,
    },
    /// A number that is NaN or infinite.
    #[error(
        "{column} is {value} (not finite) at point {point} trial {trial} strategy {strategy} iteration {iteration}"
    )]
    NotFinite {
        /// The column.
        column: String,
        /// The value.
        value: f64,
        /// Grid point.
        point: usize,
        /// Trial.
        trial: usize,
        /// Strategy.
        strategy: Strategy,
        /// Iteration.
        iteration: usize,
    },
}

/// A job by its (point, trial, strategy), as its rows name it.
type JobKey = (usize, usize, Strategy);

/// The first non-finite number of `row`, by its `trials.csv` column.
fn non_finite(row: &TrialRow) -> Option<(String, f64)> {
    let metrics = row.metrics.iter().map(|(m, v)| (m.column().to_string(), v));
    let criterion = row.log.criterion.iter().enumerate().map(|(k, &v)| (format!("J_{}", k + 1), v));
    let nu = row.log.nu.map(|v| ("nu".to_string(), v));
    let carry = row.rollout.as_ref().map(|g| ("greedy_carry".to_string(), g.carry));
    metrics.chain(criterion).chain(nu).chain(carry).find(|(_, v)| !v.is_finite())
}

/// Checks that `rows` are exactly the rows of `jobs`: for each job one row per iteration
/// `0..=iterations[job.point]`, each job's rows in iteration order (jobs may interleave), no other
/// row, and every number finite.
pub fn check_rows(jobs: &[Job], iterations: &[usize], rows: &[TrialRow]) -> Result<(), RowFault> {
    // Per job: which of its iterations 0..=L were seen, and the last one seen.
    let mut seen: BTreeMap<JobKey, (Vec<bool>, Option<usize>)> = jobs
        .iter()
        .map(|j| ((j.point, j.trial, j.strategy), (vec![false; iterations.get(j.point).map_or(1, |l| l + 1)], None)))
        .collect();
    for r in rows {
        let extra = RowFault::Extra { point: r.point, trial: r.trial, strategy: r.strategy, iteration: r.iteration };
        let (present, previous) = seen.get_mut(&(r.point, r.trial, r.strategy)).ok_or_else(|| extra.clone())?;
        match present.get(r.iteration) {
            None | Some(true) => return Err(extra),
            Some(false) => {}
        }
        if let Some(after) = previous.filter(|&p| p > r.iteration) {
            let (point, trial, strategy, iteration) = (r.point, r.trial, r.strategy, r.iteration);
            return Err(RowFault::Order { point, trial, strategy, iteration, after });
        }
        present[r.iteration] = true;
        *previous = Some(r.iteration);
        if let Some((column, value)) = non_finite(r) {
            return Err(RowFault::NotFinite {
                column,
                value,
                point: r.point,
                trial: r.trial,
                strategy: r.strategy,
                iteration: r.iteration,
            });
        }
    }
    let expected: usize = seen.values().map(|(present, _)| present.len()).sum();
    let found: usize = seen.values().map(|(present, _)| present.iter().filter(|&&p| p).count()).sum();
    // In job order, the first job with an iteration missing.
    for j in jobs {
        let (present, _) = &seen[&(j.point, j.trial, j.strategy)];
        if let Some(iteration) = present.iter().position(|&p| !p) {
            let (point, trial, strategy, missing) = (j.point, j.trial, j.strategy, expected - found);
            return Err(RowFault::Missing { missing, expected, point, trial, strategy, iteration });
        }
    }
    Ok(())
}
