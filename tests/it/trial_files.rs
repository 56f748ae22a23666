//! `trials.csv` and `policies.csv` (docs/choices.md §4, "Result files") on the stored CI runs:
//! they read back and rewrite byte for byte, and a file of other columns is refused.

use activepi::experiments::batting::fig6::METRICS;
use activepi::experiments::results::trial_files::{PolicyRow, TrialColumns};
use activepi::learning::iteration::Strategy;
use activepi::learning::least_squares::Solver;

fn stored(path: &str) -> String {
    std::fs::read_to_string(format!("{}/results/ci/{path}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

#[test]
fn stored_trials_and_policies_read_back_and_rewrite_byte_for_byte() {
    let text = stored("batting-sweep/trials.csv");
    let rows = TrialColumns::read(&METRICS, 3, &text).unwrap();
    assert!(rows.iter().any(|r| r.log.solver == Some(Solver::Svd) && r.log.chosen.is_some()));
    assert!(rows.iter().any(|r| r.strategy == Strategy::Active && r.log.criterion.len() == 3));
    assert_eq!(TrialColumns { names: &METRICS, candidates: 3, rollouts: true }.table(&rows).to_csv(), text);
    let policies = stored("batting-sweep/policies.csv");
    let read: Vec<PolicyRow> =
        csv::Reader::from_reader(policies.as_bytes()).deserialize().collect::<Result<_, _>>().unwrap();
    assert_eq!(PolicyRow::table(&read).to_csv(), policies);
}

#[test]
fn a_trials_file_with_other_columns_is_refused() {
    let text = stored("batting-fig6/trials.csv");
    let err = TrialColumns::read(&activepi::experiments::chain::fig4::METRICS, 3, &text).unwrap_err().to_string();
    assert!(err.starts_with("trials.csv: unexpected columns"), "{err}");
    let bad = text.replacen("\n0,0,k=1,0,", "\n0,0,k=9x,0,", 1);
    let err = TrialColumns::read(&METRICS, 3, &bad).unwrap_err().to_string();
    assert!(err.starts_with("trials.csv row 2: ") && err.contains("k=9x"), "{err}");
}

#[test]
fn a_trials_file_written_before_the_rank_and_ess_columns_reads_with_them_empty() {
    let text = stored("batting-sweep/trials.csv");
    let rows = TrialColumns::read(&METRICS, 3, &text).unwrap();
    assert!(rows.iter().filter(|r| r.iteration > 0).all(|r| r.log.ess.is_some_and(|e| e > 0.0)));
    // Drop the two columns (header and cells) as an older build wrote the file.
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len()).filter(|&i| !["rank", "ess"].contains(&header[i])).collect();
    let old: String = std::iter::once(header.join(","))
        .chain(lines.map(|l| l.to_string()))
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| cells[i]).collect::<Vec<_>>().join(",") + "\n"
        })
        .collect();
    let read = TrialColumns::read(&METRICS, 3, &old).unwrap();
    assert_eq!(read.len(), rows.len());
    assert!(read.iter().all(|r| r.log.ess.is_none() && r.log.rank.is_none()));
    assert!(read.iter().zip(&rows).all(|(a, b)| a.metrics == b.metrics && a.log.nu == b.log.nu));
    // Without `nu` (a column that was always written) the file is refused.
    let no_nu = old.replacen(",nu,", ",nu2,", 1);
    assert!(TrialColumns::read(&METRICS, 3, &no_nu).is_err());
}
