//! Named, version-stable random streams (docs/choices.md §4: every stream derives from
//! (master seed, trial, purpose) with a named generator).
//!
//! A stream is ChaCha8 keyed directly by the 32-byte path `[master, trial, purpose, index]`
//! (little-endian words): no hashing, no global state, identical on every platform and thread.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The generator every stream uses.
pub type Stream = ChaCha8Rng;

/// The stream at `path` below `master` (at most three path words; missing words are zero).
pub fn stream(master: u64, path: &[u64]) -> Stream {
    assert!(path.len() <= 3, "a stream path has at most three words");
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&master.to_le_bytes());
    for (i, word) in path.iter().enumerate() {
        key[8 * (i + 1)..8 * (i + 2)].copy_from_slice(&word.to_le_bytes());
    }
    ChaCha8Rng::from_seed(key)
}

/// The stream an environment uses for an episode seeded with `seed` (see
/// [`crate::learning::environment::Environment::reset`]).
pub fn episode_stream(seed: u64) -> Stream {
    stream(seed, &[])
}

/// What a stream is for: the second word of a stream path, so that streams of different purposes
/// never overlap and every strategy of a trial draws the same numbers (common random numbers).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u64)]
pub enum Purpose {
    /// The rewarded data set of an iteration (docs/method.md §1.7 step 7).
    Collect = 1,
    /// The reward-free draws of the criterion J (docs/method.md §1.5 steps 2–5).
    Criterion = 2,
    /// The test episodes that measure a policy's performance.
    Test = 3,
    /// The `random` strategy's choice of candidate (docs/batting-scene.md §3.2).
    StrategyChoice = 4,
    /// Reference levels of a run's scene: the uniformly random policy's performance.
    Reference = 5,
    /// The uniform policy's episodes whose states give a task basis its bounds (docs/bases.md).
    BasisBounds = 6,
    /// Held-out test episodes, on which a front end chooses an iteration that the test episodes
    /// then score (docs/python.md §7.5).
    HeldOut = 7,
}

/// One trial of a run: the run's master seed and the trial's index, named so that the two cannot
/// be swapped. Every stream of the trial derives from them.
///
/// ```
/// use activepi::learning::rng::{Purpose, TrialSeed};
/// use rand::Rng;
/// let seed = TrialSeed { master: 1, trial: 0 };
/// let (a, b): (u64, u64) = (seed.stream(Purpose::Test, 0).random(), seed.stream(Purpose::Test, 1).random());
/// assert_ne!(a, b);
/// assert_ne!(a, TrialSeed { master: 0, trial: 1 }.stream(Purpose::Test, 0).random::<u64>());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TrialSeed {
    /// The run's master seed.
    pub master: u64,
    /// The trial's index.
    pub trial: u64,
}

impl TrialSeed {
    /// The stream of `purpose` for this trial, item `index` (iteration, draw, …).
    pub fn stream(self, purpose: Purpose, index: u64) -> Stream {
        stream(self.master, &[self.trial, purpose as u64, index])
    }
}
