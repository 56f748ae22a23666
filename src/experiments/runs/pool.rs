//! The worker pool a run uses (docs/choices.md §4 "Parallel trials"): `threads` workers, 1 to
//! [`MAX_THREADS`], or all cores. Results do not depend on it.

use thiserror::Error;

use crate::learning::params::{invalid, InvalidParameter};

/// The most worker threads a run takes.
pub const MAX_THREADS: usize = 1024;

/// Why no pool could be made.
#[derive(Debug, Error)]
pub enum PoolError {
    /// A thread count outside 1..=[`MAX_THREADS`].
    #[error(transparent)]
    Threads(#[from] InvalidParameter),
    /// The operating system refused the threads.
    #[error("cannot start worker threads: {0}")]
    Start(String),
}

/// Checks a thread count: 1..=[`MAX_THREADS`].
pub fn check_threads(n: usize) -> Result<(), InvalidParameter> {
    match (1..=MAX_THREADS).contains(&n) {
        true => Ok(()),
        false => Err(invalid("threads", n, &format!("an integer from 1 to {MAX_THREADS}"))),
    }
}

/// Runs `job` on a new pool of `threads` workers (`None`: all cores).
pub fn in_pool<T: Send>(threads: Option<usize>, job: impl FnOnce() -> T + Send) -> Result<T, PoolError> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        check_threads(n)?;
        builder = builder.num_threads(n);
    }
    let pool = builder.build().map_err(|e| PoolError::Start(e.to_string()))?;
    Ok(pool.install(job))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pool_has_the_threads_asked_for_and_refuses_counts_outside_the_range() {
        assert_eq!(in_pool(Some(3), rayon::current_num_threads).unwrap(), 3);
        for bad in [0, MAX_THREADS + 1] {
            let e = in_pool(Some(bad), || ()).unwrap_err().to_string();
            assert!(e.contains("`threads`") && e.contains(&bad.to_string()) && e.contains("1 to 1024"), "{e}");
        }
    }
}
