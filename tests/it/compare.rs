//! `experiments::compare` (docs/python.md §7.5): the best iteration chosen on held-out rollouts,
//! and the learned policies it returns, on the chain walk.

use std::sync::Arc;

use activepi::environments::chain_walk::{ChainBasis, ChainModel, ChainWalk, LEFT, NUM_ACTIONS, RIGHT};
use activepi::experiments::compare::{compare, Comparison, UNDISCOUNTED};
use activepi::experiments::runs::runner::HELD_OUT;
use activepi::learning::iteration::{ApiParams, Learner, Strategy};
use activepi::learning::policy::{CandidateSpec, Policy};

fn chain_comparison(held_out_episodes: usize) -> activepi::experiments::compare::Compared {
    let candidates = vec![
        CandidateSpec { epsilon: 0.4, alpha: Some(RIGHT), mu: 0.8 },
        CandidateSpec { epsilon: 0.4, alpha: Some(LEFT), mu: 0.8 },
    ];
    let params = ApiParams { iterations: 4, ..ApiParams::paper(candidates) };
    let learner =
        Learner::new(Arc::new(ChainBasis::paper()), Policy::Uniform { num_actions: NUM_ACTIONS }, params).unwrap();
    let cfg = Comparison {
        strategies: vec![Strategy::Active, Strategy::Fixed(0)],
        trials: 6,
        held_out_episodes,
        ..Comparison::default()
    };
    let model = Arc::new(ChainModel::paper());
    compare(move || ChainWalk::new(Arc::clone(&model)), &learner, &cfg).unwrap()
}

#[test]
fn the_best_iteration_is_chosen_on_held_out_episodes_and_scored_on_the_test_ones() {
    let c = chain_comparison(10);
    for s in [Strategy::Active, Strategy::Fixed(0)] {
        let best = c.best(s, UNDISCOUNTED);
        assert_eq!(best.len(), 6);
        for (trial, (l, score)) in best.into_iter().enumerate() {
            let rows: Vec<_> = c.rows.iter().filter(|r| r.strategy == s && r.trial == trial).collect();
            let held: Vec<f64> = rows.iter().map(|r| r.metrics.get(HELD_OUT).unwrap()).collect();
            let top = held[1..].iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            // The earliest iteration ≥ 1 of the highest held-out return, scored by its test episodes.
            assert_eq!(l, 1 + held[1..].iter().position(|&h| h == top).unwrap());
            assert_eq!(score, rows[l].metrics.get(UNDISCOUNTED).unwrap());
            // The held-out episodes are their own: they do not repeat the test episodes' numbers.
            assert!(rows.iter().any(|r| r.metrics.get(HELD_OUT) != r.metrics.get(UNDISCOUNTED)));
            // Each fitted row keeps its θ̂ (the chain basis's 2 · (5 + 1) functions); iteration 0 has none.
            assert!(
                rows[0].theta.is_none() && rows[1..].iter().all(|r| r.theta.as_ref().is_some_and(|t| t.len() == 12))
            );
        }
    }
    // Without held-out episodes nothing is chosen, and the test rows are the same.
    let plain = chain_comparison(0);
    assert!(plain.best(Strategy::Active, UNDISCOUNTED).is_empty());
    let same = |a: &activepi::experiments::compare::Compared, b: &activepi::experiments::compare::Compared| {
        a.metric_cube(UNDISCOUNTED) == b.metric_cube(UNDISCOUNTED)
    };
    assert!(same(&c, &plain));
}

#[test]
fn the_lspi_strategy_is_plain_lspi_on_the_uniform_policys_episodes_at_equal_rewarded_samples() {
    use activepi::environments::inverted_pendulum::InvertedPendulum;
    use activepi::experiments::pendulum::PendulumConfig;
    use activepi::learning::dataset::collect;
    use activepi::learning::lspi::{lspi, LspiParams};
    use activepi::learning::policy::task_candidates;
    use activepi::learning::rng::{Purpose, TrialSeed};

    let basis = Arc::new(PendulumConfig::default().basis().unwrap());
    let params = ApiParams {
        iterations: 3,
        episodes: 10,
        steps: 50,
        criterion_repeats: 1,
        fit: activepi::learning::evaluation::FitParams::paper(0.95),
        improvement: activepi::learning::iteration::Improvement::BATTING,
        ..ApiParams::paper(task_candidates(3))
    };
    let learner = Learner::new(basis.clone(), Policy::Uniform { num_actions: 3 }, params).unwrap();
    let cfg = Comparison {
        strategies: vec![Strategy::Lspi, Strategy::OnPolicy],
        trials: 2,
        test_steps: Some(100),
        ..Comparison::default()
    };
    let c = compare(InvertedPendulum::default, &learner, &cfg).unwrap();
    for trial in 0..2 {
        let seed = TrialSeed { master: cfg.seed, trial: trial as u64 };
        let mut env = InvertedPendulum::default();
        let mut batch = Vec::new();
        for l in 1..=3 {
            let set = collect(
                &mut env,
                &Policy::Uniform { num_actions: 3 },
                10,
                50,
                true,
                &mut seed.stream(Purpose::Collect, l),
            )
            .unwrap();
            batch.extend(set.episodes);
            let theta =
                lspi(basis.as_ref(), &batch, &LspiParams { gamma: 0.95, ..LspiParams::default() }).unwrap().theta;
            let row = c
                .rows
                .iter()
                .find(|r| r.strategy == Strategy::Lspi && r.trial == trial && r.iteration == l as usize)
                .unwrap();
            assert_eq!(row.theta.as_deref(), Some(theta.as_slice()), "trial {trial}, iteration {l}");
            // Unweighted samples, no candidate, no solver branch of the paper's fit.
            let n = batch.iter().map(|e| e.len()).sum::<usize>();
            assert_eq!(
                (row.log.reward_samples, row.log.ess, row.log.chosen, row.log.solver),
                (n, Some(n as f64), None, None)
            );
        }
    }
    assert_eq!("LSPI".parse::<Strategy>(), Ok(Strategy::Lspi));
    assert_eq!(Strategy::Lspi.to_string(), "LSPI");
}

#[test]
fn a_learned_policy_refuses_a_theta_that_does_not_fit_its_basis_and_an_observation_of_the_wrong_size() {
    use activepi::experiments::compare::{LearnedBasis, LearnedPolicy};
    use activepi::learning::features::FeatureKind;
    let basis = LearnedBasis::Task {
        features: FeatureKind::Fourier { order: 1 },
        lo: vec![0.0; 2],
        hi: vec![1.0; 2],
        num_actions: 2,
    };
    let policy = |theta: Vec<f64>| LearnedPolicy { basis: basis.clone(), theta };
    // 2 actions × (1 + 1)² features: 8 weights.
    for bad in [vec![1.0; 7], vec![f64::NAN; 8]] {
        let Err(e) = policy(bad).actor() else { panic!("a theta that does not fit was taken") };
        assert!(e.to_string().contains("`theta`") && e.to_string().contains("8 finite weights"), "{e}");
    }
    let mut theta = vec![0.0; 8];
    theta[4] = 1.0; // action 1's constant
    let actor = policy(theta).actor().unwrap();
    assert_eq!(actor.act(&[0.3, 0.7]).unwrap(), 1);
    assert!(actor.act(&[0.3]).unwrap_err().to_string().contains("`obs`"));
    assert!(actor.q_values(&[f64::NAN, 0.0]).is_err());
}
