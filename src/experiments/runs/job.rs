//! The jobs of a run (docs/choices.md §4): every (grid point, trial, strategy) of a
//! policy-iteration experiment is one job, numbered in the whole run's order, and a shard
//! (`--shard I/N`) takes every N-th trial with all its strategies.

use crate::learning::iteration::Strategy;

/// A shard `index` of `count` (1-based index, as `--shard I/N` spells it), checked: N ≥ 1 and
/// 1 ≤ I ≤ N, whether made by [`Shard::new`] or read from a manifest.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "ShardFields", into = "ShardFields")]
pub struct Shard {
    index: usize,
    count: usize,
}

/// A shard as a manifest spells it, before it is checked.
#[derive(Clone, Copy, serde::Serialize, serde::Deserialize)]
struct ShardFields {
    index: usize,
    count: usize,
}

/// A shard that does not exist.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("shard {index}/{count} does not exist (allowed: I/N with N >= 1 and 1 <= I <= N)")]
pub struct ShardError {
    /// The index given.
    pub index: usize,
    /// The count given.
    pub count: usize,
}

impl TryFrom<ShardFields> for Shard {
    type Error = ShardError;
    fn try_from(f: ShardFields) -> Result<Self, ShardError> {
        Shard::new(f.index, f.count)
    }
}

impl From<Shard> for ShardFields {
    fn from(s: Shard) -> Self {
        ShardFields { index: s.index, count: s.count }
    }
}

impl Shard {
    /// The whole run.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Shard `index` of `count`: refused unless `count` ≥ 1 and 1 ≤ `index` ≤ `count`.
    pub fn new(index: usize, count: usize) -> Result<Shard, ShardError> {
        if count == 0 || index == 0 || index > count {
            return Err(ShardError { index, count });
        }
        Ok(Shard { index, count })
    }

    /// I, 1..=N.
    pub fn index(&self) -> usize {
        self.index
    }

    /// N ≥ 1.
    pub fn count(&self) -> usize {
        self.count
    }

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shard_exists_only_for_one_to_n_of_n_at_least_one() {
        assert_eq!(Shard::new(2, 3).map(|s| (s.index(), s.count())), Ok((2, 3)));
        for (index, count) in [(1, 0), (0, 0), (0, 2), (3, 2)] {
            assert_eq!(Shard::new(index, count), Err(ShardError { index, count }));
        }
        // A manifest holding a shard that cannot exist does not read.
        assert!(serde_json::from_str::<Shard>(r#"{"index": 3, "count": 2}"#).is_err());
        assert_eq!(serde_json::from_str::<Shard>(r#"{"index": 2, "count": 2}"#).unwrap(), Shard::new(2, 2).unwrap());
        assert_eq!(serde_json::to_string(&Shard::ALL).unwrap(), r#"{"index":1,"count":1}"#);
    }
}
