//! The jobs of a run (docs/choices.md §4): every (grid point, trial, strategy) of a
//! policy-iteration experiment is one job, numbered in the whole run's order, and a shard
//! (`--shard I/N`) takes every N-th trial with all its strategies.

use crate::learning::iteration::Strategy;

/// A shard `index` of `count` (1-based index, as `--shard I/N` spells it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// I, 1..=N.
    pub index: usize,
    /// N ≥ 1.
    pub count: usize,
}

impl Shard {
    /// The whole run.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// True when `job` belongs to this shard. Trials are dealt round-robin over (point × trial),
    /// point-major, with all the strategies of a trial in one shard: every shard holds the same
    /// mix of strategies (AL costs several fixed-strategy jobs), and when N divides the trials,
    /// the same number of trials of every point.
    pub fn owns(&self, job: &Job, trials: usize) -> bool {
        (job.point * trials + job.trial) % self.count == self.index - 1
    }
}

/// One job: a strategy's whole run of one trial at one grid point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Job {
    /// Its position in the whole run's job order (point, trial, strategy), whatever the shard.
    pub id: usize,
    /// Grid point index.
    pub point: usize,
    /// Trial index.
    pub trial: usize,
    /// The strategy.
    pub strategy: Strategy,
}

/// The jobs of `shard`, in job order, for `trials` trials at points running `strategies[p]`.
pub fn shard_jobs(strategies: &[Vec<Strategy>], trials: usize, shard: Shard) -> Vec<Job> {
    let mut jobs = Vec::new();
    for (point, list) in strategies.iter().enumerate() {
        for trial in 0..trials {
            for &strategy in list {
                jobs.push(Job { id: jobs.len(), point, trial, strategy });
            }
        }
    }
    jobs.retain(|j| shard.owns(j, trials));
    jobs
}
