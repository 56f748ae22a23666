//! Why sample reuse collapses on long horizons, measured (docs/pendulum.md §3): active policy
//! iteration on Lagoudakis & Parr's inverted pendulum with episodes of N = 10 to 200 steps, for
//! each weight rule (docs/method.md §1.4) and ν = 1 or IWCV. Per cell it prints the fits'
//! effective sample size as a share of their rewarded samples, and the share of 3,000-step test
//! episodes the final policy's greedy version balances throughout, for the paper's Bellman-residual fit and
//! for LSTD-Q with reuse (ν = 1 only: IWCV is defined for the paper's estimator).
//!
//!   cargo run --release --example long_horizon -- [TRIALS] [EPISODES] > results/studies/long-horizon/cells.csv
//!
//! Every cell runs the same trials (seed 1) on common random numbers; the strategies are
//! on-policy, the ε = 0.05 candidate (k=1) and AL over the task's candidates (docs/bases.md §3).

use std::sync::Arc;

use activepi::environments::inverted_pendulum::InvertedPendulum;
use activepi::experiments::compare::{compare, Comparison, UNDISCOUNTED};
use activepi::experiments::pendulum::PendulumConfig;
use activepi::experiments::runs::runner::TestPolicy;
use activepi::learning::criterion::JForm;
use activepi::learning::criterion::JMode;
use activepi::learning::evaluation::{Estimator, FitParams, IwcvTag, Nu};
use activepi::learning::iteration::{ApiParams, Improvement, Learner, Strategy};
use activepi::learning::policy::{task_candidates, Policy, Ties};
use activepi::learning::weights::WeightRule;

const STEPS: [usize; 4] = [10, 50, 100, 200];
const ITERATIONS: usize = 6;
const TEST_STEPS: usize = 3000;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let trials: usize = std::env::args().nth(1).map_or(Ok(20), |t| t.parse())?;
    let episodes: usize = std::env::args().nth(2).map_or(Ok(20), |t| t.parse())?;
    let basis = Arc::new(PendulumConfig::default().basis()?);
    let rules = [WeightRule::PerDecision, WeightRule::Truncated(10.0), WeightRule::SelfNormalised];
    let nus = [Nu::Fixed(1.0), Nu::Iwcv(IwcvTag::Iwcv)];
    let strategies = vec![Strategy::OnPolicy, Strategy::Fixed(0), Strategy::Active];
    println!("episodes,steps,estimator,weights,nu,strategy,trials,ess_share_last,ess_share_first,nu_mean_last,balanced_share,balanced_se");
    let fits = [Estimator::Bellman, Estimator::LstdQ];
    for steps in STEPS {
        for estimator in fits {
            for rule in rules {
                for nu in nus {
                    if estimator == Estimator::LstdQ && nu != Nu::Fixed(1.0) {
                        continue;
                    }
                    let params = ApiParams {
                        iterations: ITERATIONS,
                        episodes,
                        steps,
                        criterion_repeats: 3,
                        j_mode: JMode::Candidate,
                        j_form: JForm::Norm,
                        fit: FitParams { gamma: 0.95, nu, weights: rule, estimator, ..FitParams::paper(0.95) },
                        candidates: task_candidates(3),
                        improvement: Improvement::EpsilonGreedy { offset: 1, ties: Ties::Lowest },
                    };
                    let learner = Learner::new(basis.clone(), Policy::Uniform { num_actions: 3 }, params)?;
                    let cfg = Comparison {
                        strategies: strategies.clone(),
                        trials,
                        seed: 1,
                        test_episodes: 10,
                        test_steps: Some(TEST_STEPS),
                        test_gamma: None,
                        test_policy: TestPolicy::Greedy,
                        held_out_episodes: 0,
                    };
                    let compared = compare(InvertedPendulum::default, &learner, &cfg)?;
                    for &s in &strategies {
                        let rows: Vec<_> = compared.rows.iter().filter(|r| r.strategy == s).collect();
                        let share = |l: usize| {
                            let at: Vec<f64> = rows
                                .iter()
                                .filter(|r| r.iteration == l)
                                .map(|r| r.log.ess.unwrap_or(f64::NAN) / r.log.reward_samples as f64)
                                .collect();
                            at.iter().sum::<f64>() / at.len() as f64
                        };
                        let nu_last: Vec<f64> =
                            rows.iter().filter(|r| r.iteration == ITERATIONS).filter_map(|r| r.log.nu).collect();
                        // The undiscounted return is −P(fall within the test episode): 1 + it balances.
                        let last = compared.stats_of(UNDISCOUNTED, s, ITERATIONS)?;
                        println!(
                            "{episodes},{steps},{},{rule},{},{s},{trials},{:.4},{:.4},{:.3},{:.4},{:.4}",
                            serde_json::to_value(estimator)?.as_str().unwrap_or_default(),
                            match nu {
                                Nu::Fixed(v) => v.to_string(),
                                Nu::Iwcv(_) => "iwcv".into(),
                            },
                            share(ITERATIONS),
                            share(1),
                            nu_last.iter().sum::<f64>() / nu_last.len() as f64,
                            1.0 + last.mean,
                            last.se,
                        );
                    }
                }
            }
        }
    }
    Ok(())
}
