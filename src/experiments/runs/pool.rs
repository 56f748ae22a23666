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
    /// A [`Background`] job panicked (a fault of the library, never of the input).
    #[error("the job on thread `{thread}` panicked: {message}")]
    Panicked {
        /// The thread's name.
        thread: String,
        /// The panic's message.
        message: String,
    },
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

thread_local! {
    /// A one-worker pool whose worker is this thread (rayon registers a thread in one pool for
    /// good, so each thread builds its pool once).
    static THIS_THREAD: Result<rayon::ThreadPool, String> =
        rayon::ThreadPoolBuilder::new().num_threads(1).use_current_thread().build().map_err(|e| e.to_string());
}

/// Runs `job` on a one-worker pool whose worker is the calling thread, so that every job of a
/// parallel run inside it runs on this thread: for a front end whose environment may be called
/// only from the thread that made it (Python's, docs/python.md §7.5).
pub fn on_this_thread<T: Send>(job: impl FnOnce() -> T + Send) -> Result<T, PoolError> {
    THIS_THREAD.with(|pool| match pool {
        Ok(pool) => Ok(pool.install(job)),
        Err(e) => Err(PoolError::Start(e.clone())),
    })
}

/// A job on a thread of its own, its panic caught: what a front end waits for while it watches
/// for Ctrl-C (docs/python.md §7.4).
pub struct Background<T> {
    handle: std::thread::JoinHandle<std::thread::Result<T>>,
    name: String,
}

impl<T: Send + 'static> Background<T> {
    /// Starts `job` on a thread called `name`; `done` runs on that thread once the job ended
    /// (returned or panicked), to wake the waiter.
    pub fn spawn(
        name: &str,
        done: impl FnOnce() + Send + 'static,
        job: impl FnOnce() -> T + Send + 'static,
    ) -> Result<Self, PoolError> {
        let handle = std::thread::Builder::new()
            .name(name.to_string())
            .spawn(move || {
                let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(job));
                done();
                result
            })
            .map_err(|e| PoolError::Start(e.to_string()))?;
        Ok(Self { handle, name: name.to_string() })
    }

    /// Whether the job ended.
    pub fn is_finished(&self) -> bool {
        self.handle.is_finished()
    }

    /// The job's result, or [`PoolError::Panicked`] with the message of its panic.
    pub fn join(self) -> Result<T, PoolError> {
        let thread = self.name;
        self.handle
            .join()
            .unwrap_or_else(Err)
            .map_err(|payload| PoolError::Panicked { thread, message: panic_message(&*payload) })
    }
}

/// The text of a panic's payload (`panic!` with a message gives a `&str` or a `String`).
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    match (payload.downcast_ref::<&str>(), payload.downcast_ref::<String>()) {
        (Some(s), _) => (*s).to_string(),
        (_, Some(s)) => s.clone(),
        _ => "a panic without a message".to_string(),
    }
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

    #[test]
    fn a_pool_on_this_thread_runs_every_parallel_job_here() {
        use rayon::prelude::*;
        let here = std::thread::current().id();
        let ran = std::thread::spawn(move || {
            let me = std::thread::current().id();
            let ids =
                on_this_thread(|| (0..64).into_par_iter().map(|_| std::thread::current().id()).collect::<Vec<_>>());
            (me, ids.unwrap(), on_this_thread(rayon::current_num_threads).unwrap())
        })
        .join()
        .unwrap();
        assert!(ran.1.iter().all(|id| *id == ran.0) && ran.0 != here, "every job on the calling thread");
        assert_eq!(ran.2, 1);
    }

    #[test]
    fn a_background_job_gives_its_result_or_its_panic_message() {
        let (tx, rx) = std::sync::mpsc::channel();
        let job = Background::spawn("test", move || tx.send(()).unwrap(), || 6 * 7).unwrap();
        rx.recv().unwrap();
        assert_eq!(job.join().unwrap(), 42);
        let failed = Background::spawn("test", || {}, || -> u8 { panic!("dt = {:e} is absurd", 1e300) }).unwrap();
        match failed.join() {
            Err(PoolError::Panicked { thread, message }) => {
                assert_eq!((thread.as_str(), message.as_str()), ("test", "dt = 1e300 is absurd"))
            }
            other => panic!("{:?}", other.map(|_| ())),
        }
        let payload = std::panic::catch_unwind(|| std::panic::panic_any(7_u8)).unwrap_err();
        assert_eq!(panic_message(&*payload), "a panic without a message");
    }
}
