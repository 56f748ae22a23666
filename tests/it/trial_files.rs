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
