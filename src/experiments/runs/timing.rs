//! Wall time of experiment runs, for `activepi bench` (docs/choices.md §4): repeated runs of one
//! experiment (minimum and median, since the machine is shared), and runs of several variants
//! measured side by side in alternating parts of their jobs, so that a change in the machine's
//! load falls on all of them alike. Written once against [`Protocol`]; nothing here prints.

use std::time::{Duration, Instant};

use crate::experiments::config::checked::Checked;
use crate::experiments::config::layers::Layers;
use crate::experiments::error::ExperimentError;
use crate::experiments::results::rows::TrialRow;
use crate::experiments::runs::job::Shard;
use crate::experiments::runs::protocol::Protocol;
use crate::experiments::runs::registry::Entry;
use crate::experiments::runs::store::NoStore;
use crate::learning::params::count;
use crate::report::progress::Progress;

/// The wall times of repeated runs of one job.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// The fastest run.
    pub min: Duration,
    /// The median run (the upper one of an even count).
    pub median: Duration,
}

/// Runs `job` once to warm up, then `repeats` times, timing each; refuses zero repeats
/// (`repeats`, 1 to 10⁶), which have no minimum.
pub fn repeated(
    repeats: usize,
    mut job: impl FnMut() -> Result<(), ExperimentError>,
) -> Result<Timing, ExperimentError> {
    count("repeats", repeats)?;
    job()?;
    let mut times = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let start = Instant::now();
        job()?;
        times.push(start.elapsed());
    }
    times.sort();
    Ok(Timing { min: times[0], median: times[times.len() / 2] })
}

/// Repeated whole runs in memory of the registered `entry` with `layers` over its defaults:
/// every job, then its result files.
pub fn repeated_entry(entry: &dyn Entry, layers: &Layers<'_>, repeats: usize) -> Result<Timing, ExperimentError> {
    let hidden = |_: &crate::experiments::Experiment, _: usize| Progress::hidden();
    repeated(repeats, || entry.run_layered(None, layers, &NoStore, &hidden).map(drop))
}

/// One variant's share of a side-by-side run: its rows in job order and its wall time.
#[derive(Clone, Debug)]
pub struct Alternated {
    /// The rows of all parts, in job order.
    pub rows: Vec<TrialRow>,
    /// Σ wall time over its parts.
    pub wall: Duration,
}

/// Runs every variant on the jobs of shard 1 of `parts`, then every variant on shard 2, and so
/// on; `run(v, shard)` runs variant `v`'s jobs of `shard`. The variants take turns within each
/// part, so each sees the machine in the same states. Refuses zero parts (`parts`, 1 to 10⁶).
pub fn alternate(
    variants: usize,
    parts: usize,
    mut run: impl FnMut(usize, Shard) -> Result<Vec<TrialRow>, ExperimentError>,
) -> Result<Vec<Alternated>, ExperimentError> {
    count("parts", parts)?;
    let mut out = vec![Alternated { rows: Vec::new(), wall: Duration::ZERO }; variants];
    for index in 1..=parts {
        let shard = Shard::new(index, parts).expect("1 <= index <= parts, parts >= 1");
        for (v, variant) in out.iter_mut().enumerate() {
            let start = Instant::now();
            let rows = run(v, shard)?;
            variant.wall += start.elapsed();
            variant.rows.extend(rows);
        }
    }
    Ok(out)
}

/// Several configurations of one protocol's experiment side by side ([`alternate`]).
pub fn alternate_protocol<P: Protocol>(
    cfgs: &[&Checked<P::Config>],
    parts: usize,
) -> Result<Vec<Alternated>, ExperimentError> {
    let quiet = Progress::hidden();
    alternate(cfgs.len(), parts, |v, shard| P::rows(cfgs[v], shard, &NoStore, &quiet))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::chain::fig4::Fig4;
    use crate::experiments::chain::fig4::Fig4Config;

    fn small() -> Checked<Fig4Config> {
        let mut cfg = Fig4Config::default();
        (cfg.learning.trials, cfg.iteration.iterations) = (6, 2);
        Checked::new(cfg).unwrap()
    }

    #[test]
    fn alternating_parts_gives_every_variant_the_rows_of_one_whole_run() {
        let (a, mut b) = (small(), small().into_inner());
        b.learning.seed += 1;
        let b = Checked::new(b).unwrap();
        let runs = alternate_protocol::<Fig4>(&[&a, &b], 4).unwrap();
        let quiet = Progress::hidden();
        for (run, cfg) in runs.iter().zip([&a, &b]) {
            let untimed = |rows: Vec<TrialRow>| -> Vec<TrialRow> {
                rows.into_iter().map(|r| TrialRow { job_time: Duration::ZERO, ..r }).collect()
            };
            let mut whole = untimed(Fig4::rows(cfg, Shard::ALL, &NoStore, &quiet).unwrap());
            let mut parts = untimed(run.rows.clone());
            let key = |r: &TrialRow| (r.trial, r.strategy.label(), r.iteration);
            whole.sort_by_key(key);
            parts.sort_by_key(key);
            assert_eq!(parts, whole);
        }
        assert_ne!(runs[0].rows, runs[1].rows, "the two seeds give other rows");
        assert!(runs.iter().all(|r| r.rows.iter().any(|row| row.job_time > Duration::ZERO)), "each job is timed");
    }

    #[test]
    fn the_minimum_and_median_are_of_the_timed_repeats_after_one_warm_up_and_errors_stop_the_timing() {
        let registry = crate::experiments::runs::registry::Registry::new().with::<Fig4>();
        let keys = toml::from_str("trials = 3\niterations = 2").unwrap();
        let t =
            repeated_entry(registry.named("chain-fig4").unwrap(), &Layers { keys, ..Layers::default() }, 3).unwrap();
        assert!(t.min > Duration::ZERO);
        // A warm-up call (untimed, 300 ms), then repeats of 30, 10 and 20 ms: the minimum is at
        // least 10 ms and the median at least 20 ms, and neither includes the warm-up.
        let sleeps = [300, 30, 10, 20];
        let mut call = 0;
        let t = repeated(3, || {
            std::thread::sleep(Duration::from_millis(sleeps[call]));
            call += 1;
            Ok(())
        })
        .unwrap();
        assert_eq!(call, 4);
        assert!(t.min >= Duration::from_millis(10), "{t:?}");
        assert!(t.median >= Duration::from_millis(20) && t.median < Duration::from_millis(300), "{t:?}");
        let mut zero_trials = Fig4Config::default();
        zero_trials.learning.trials = 0;
        let mut calls = 0;
        let failed = repeated(3, || {
            calls += 1;
            match calls {
                2 => Checked::new(zero_trials.clone()).map(drop).map_err(ExperimentError::from),
                _ => Ok(()),
            }
        });
        assert!(failed.is_err());
        assert_eq!(calls, 2);
    }

    #[test]
    fn zero_repeats_or_parts_are_refused_by_name_before_anything_runs() {
        let mut calls = 0;
        let refused = |e: ExperimentError| match e {
            ExperimentError::Config(c) => c.to_string(),
            other => panic!("not a configuration error: {other}"),
        };
        let e = repeated(0, || {
            calls += 1;
            Ok(())
        })
        .unwrap_err();
        assert!(refused(e).contains("repeats"));
        let e = alternate(2, 0, |_, _| {
            calls += 1;
            Ok(Vec::new())
        })
        .unwrap_err();
        assert!(refused(e).contains("parts"));
        assert_eq!(calls, 0);
    }
}
