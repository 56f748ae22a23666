//! The tools the batting study is made of: the passive baselines, the greedy rollouts of
//! `policies.csv`, the ceiling, and `--set`/`sweep` over learning and basis keys.

use std::process::Command;
use std::sync::Arc;

use activepi::environments::batting::{ceiling, BattingState, NUM_ACTIONS};
use activepi::environments::chain_walk::{ChainBasis, ChainModel, ChainState, ChainWalk};
use activepi::experiments::batting::fig6::Fig6Config;
use activepi::experiments::config::checked::Checked;
use activepi::learning::basis::Basis;
use activepi::learning::criterion::JForm;
use activepi::learning::criterion::JMode;
use activepi::learning::dataset::collect;
use activepi::learning::evaluation::{evaluate_policy, Estimator, FitParams, Nu};
use activepi::learning::iteration::{ApiParams, Improvement, Learner, Strategy};
use activepi::learning::policy::{CandidateSpec, Greedy, LinearQ, Policy, Ties};
use activepi::learning::rng::{Purpose, TrialSeed};

fn chain_params() -> ApiParams {
    ApiParams {
        iterations: 1,
        episodes: 5,
        steps: 5,
        criterion_repeats: 2,
        j_mode: JMode::Cumulative,
        j_form: JForm::Norm,
        fit: FitParams::paper(0.9),
        candidates: vec![
            CandidateSpec { epsilon: 0.4, alpha: Some(1), mu: 0.8 },
            CandidateSpec { epsilon: 0.4, alpha: Some(0), mu: 0.8 },
            CandidateSpec { epsilon: 0.1, alpha: None, mu: 0.0 },
        ],
        improvement: Improvement::EpsilonGreedy { offset: 0, ties: Ties::Lowest },
    }
}

/// θ after one iteration of `strategy` on the chain walk, and the candidate it chose.
fn first_fit(strategy: Strategy, initial: &Policy<ChainState>) -> (Vec<f64>, Option<usize>) {
    let mut env = ChainWalk::new(Arc::new(ChainModel::paper()));
    let basis: Arc<dyn Basis<ChainState>> = Arc::new(ChainBasis::paper());
    let learner = Learner::new(basis, initial.clone(), chain_params()).expect("valid parameters");
    let records =
        learner.run_trial(&mut env, strategy, TrialSeed { master: 5, trial: 3 }, |_, _| Ok(())).expect("a valid trial");
    match &records[1].policy {
        Policy::EpsilonGreedy { greedy: Greedy::Linear(q), .. } => (q.theta.clone(), records[1].log.chosen),
        other => panic!("iteration 1 gives an ε-greedy policy on Q̂, not {other:?}"),
    }
}

fn chain_initial() -> Policy<ChainState> {
    let basis: Arc<dyn Basis<ChainState>> = Arc::new(ChainBasis::paper());
    let theta: Vec<f64> = (0..12).map(|i| 0.1 * i as f64).collect();
    Policy::EpsilonGreedy { greedy: Greedy::Linear(LinearQ { theta, basis }), epsilon: 0.3, num_actions: 2 }
}

#[test]
fn on_policy_samples_with_exactly_the_evaluation_policy_on_the_shared_stream() {
    let initial = chain_initial();
    let (theta, chosen) = first_fit(Strategy::OnPolicy, &initial);
    assert_eq!(chosen, None, "no candidate is chosen");
    // The same fit by hand: the evaluation policy's own rewarded set from the trial's Collect stream.
    let mut env = ChainWalk::new(Arc::new(ChainModel::paper()));
    let data =
        collect(&mut env, &initial, 5, 5, true, &mut TrialSeed { master: 5, trial: 3 }.stream(Purpose::Collect, 1))
            .expect("the chain walk's rewards are finite");
    let basis = ChainBasis::paper();
    let (eval, _) = evaluate_policy(&basis, &initial, &[&data], &chain_params().fit).unwrap();
    assert_eq!(theta, eval.fit.theta);
}

#[test]
fn random_draws_its_candidate_from_its_own_stream_and_then_shares_that_fixed_strategys_data() {
    let initial = chain_initial();
    let (theta, chosen) = first_fit(Strategy::Random, &initial);
    let k = chosen.expect("random chooses a candidate");
    let mut rng = TrialSeed { master: 5, trial: 3 }.stream(Purpose::StrategyChoice, 1);
    assert_eq!(k, rand::Rng::random_range(&mut rng, 0..3));
    let (fixed_theta, fixed_chosen) = first_fit(Strategy::Fixed(k), &initial);
    assert_eq!(fixed_chosen, Some(k));
    assert_eq!(theta, fixed_theta, "common random numbers: the same data as fixed k={}", k + 1);
}

#[test]
fn strategies_print_and_parse_with_one_based_fixed_indices() {
    for (text, s) in [
        ("AL", Strategy::Active),
        ("k=1", Strategy::Fixed(0)),
        ("k=3", Strategy::Fixed(2)),
        ("on-policy", Strategy::OnPolicy),
        ("random", Strategy::Random),
    ] {
        assert_eq!(s.to_string(), text);
        assert_eq!(text.parse::<Strategy>().unwrap(), s);
    }
    for bad in ["k=0", "k=", "al", "fixed"] {
        assert!(bad.parse::<Strategy>().is_err(), "{bad}");
    }
}

#[test]
fn the_greedy_rollout_of_a_policy_that_always_prefers_a2_swings_a2_twelve_times_and_hits_at_step_5() {
    let cfg = Checked::new(Fig6Config::default()).unwrap();
    let point = cfg.point().unwrap();
    // Only a2's constant feature (index 109) carries weight: Q(s, a2) = 1 > Q(s, a1) = 0 everywhere.
    let mut theta = vec![0.0; point.learner.basis().len()];
    theta[108 + 1] = 1.0;
    let q = LinearQ { theta, basis: Arc::clone(point.learner.basis()) };
    let pi: Policy<BattingState> =
        Policy::EpsilonGreedy { greedy: Greedy::Linear(q), epsilon: 0.5, num_actions: NUM_ACTIONS };
    let rollout = (point.measurement.rollout.as_ref().expect("batting records rollouts"))(&pi);
    assert_eq!(rollout.action_string(), "222222222222");
    assert_eq!(rollout.hit_step, Some(5));
    assert!((rollout.carry - 1.8203).abs() < 1e-4, "carry {}", rollout.carry);
    // π₁ prefers a1 by the tie rule and never reaches the ball.
    let r1 = (point.measurement.rollout.as_ref().unwrap())(point.learner.initial());
    assert_eq!((r1.action_string().as_str(), r1.hit_step, r1.carry), ("111111111111", None, 0.0));
}

#[test]
fn the_ceiling_of_the_canonical_scene_is_a2_four_times_then_a1() {
    let all = ceiling(&Fig6Config::default().scene, 12).unwrap();
    assert_eq!(all.len(), 4096);
    assert_eq!(&all[0].action_string()[..5], "22221");
    assert_eq!(all[0].hit_step, Some(4));
    assert!((all[0].carry - 6.6798).abs() < 5e-5, "carry {}", all[0].carry);
    assert!(all.windows(2).all(|w| w[0].carry >= w[1].carry), "sorted best first");
}

fn activepi(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_activepi")).args(args).output().expect("the binary runs")
}

/// The smallest batting run: one trial of one iteration, one J draw, two test episodes.
const TINY: [&str; 8] = ["--trials", "1", "--iterations", "1", "--criterion-repeats", "1", "--test-episodes", "2"];

/// `activepi batting COMMAND` with [`TINY`] and `args`.
fn tiny_batting(command: &str, args: &[&str]) -> std::process::Output {
    let all: Vec<&str> = ["batting", command].into_iter().chain(TINY).chain(args.iter().copied()).collect();
    activepi(&all)
}

#[test]
fn set_reaches_learning_and_basis_keys_and_refuses_unknown_keys_and_zero_widths() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = tiny_batting(
        "fig6",
        &[
            "--set",
            "episodes=3",
            "--set",
            "basis.sigma=2",
            "--set",
            "candidates.1.mu=0.5",
            "--set",
            "scene.ball.distance=0.9",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cfg: Fig6Config = toml::from_str(&std::fs::read_to_string(out.join("config.toml")).unwrap()).unwrap();
    assert_eq!(cfg.learning.episodes, 3);
    assert_eq!(cfg.basis.sigma, activepi::experiments::batting::basis::Width::Common(2.0));
    assert_eq!(cfg.candidates[0].mu, 0.5);
    assert_eq!(cfg.scene.ball.distance, 0.9);
    let policies = std::fs::read_to_string(out.join("policies.csv")).unwrap();
    assert_eq!(policies.lines().count(), 1 + 4 * 2, "one row per strategy and iteration");

    for (set, key) in [
        ("basis.sigma=0", "basis.sigma"),
        ("episodes=0", "episodes"),
        ("no.such.key=1", "no.such.key"),
        ("gamma=nan", "gamma"),
    ] {
        let bad = dir.path().join("bad");
        let o =
            activepi(&["batting", "fig6", "--trials", "1", "--set", set, "--quiet", "--out", bad.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(key), "{set}: {err}");
        assert!(!bad.exists(), "{set}: nothing is written");
    }
}

#[test]
fn a_sweep_over_a_learning_key_has_its_column_and_runs_each_point_with_its_value() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let o = tiny_batting(
        "sweep",
        &["--set", "episodes=2,3", "--strategies", "k=2,on-policy", "--quiet", "--out", out.to_str().unwrap()],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let sweep = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert!(sweep.starts_with("point,episodes,strategy,iteration,"), "{sweep}");
    let trials = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    let header: Vec<&str> = trials.lines().next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let rewards: Vec<(String, String, String)> = trials
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(String::from).collect::<Vec<_>>())
        .filter(|c| c[col("iteration")] == "1")
        .map(|c| (c[col("point")].clone(), c[col("strategy")].clone(), c[col("reward_samples")].clone()))
        .collect();
    // M episodes of N = 12 steps per iteration: 24 reward samples at M = 2, 36 at M = 3.
    assert_eq!(
        rewards,
        [("0", "k=2", "24"), ("0", "on-policy", "24"), ("1", "k=2", "36"), ("1", "on-policy", "36")]
            .map(|(a, b, c)| (a.to_string(), b.to_string(), c.to_string()))
    );
}

#[test]
fn with_a_ridge_a_basis_that_covers_the_visited_states_lifts_active_learning_above_the_papers_basis() {
    use activepi::experiments::batting::fig6::Fig6;
    use activepi::experiments::runs::job::Shard;
    use activepi::experiments::runs::protocol::Protocol;
    use activepi::experiments::runs::store::NoStore;
    use activepi::report::progress::Progress;
    use activepi::report::stats::Stats;
    // The earlier study's main finding at reduced scale (docs/batting-study-archive.md §6), under its own
    // settings: λ = 1e-3, J cumulative, the arm plane at 0.40 m. AL only, 12 trials. (At λ = 0 the
    // paper's basis needs no such help: §2.)
    use activepi::experiments::batting::presets::Preset;
    let [paper, visited] = [Preset::Arm040, Preset::VisitedBasis].map(|preset| {
        let mut cfg = preset.fig6();
        cfg.scene.arm.height = activepi::physics::scene_config::EARLIER_ARM_HEIGHT;
        cfg.learning.ridge = 1e-3;
        cfg.iteration.j_mode = JMode::Cumulative;
        cfg.learning.trials = 12;
        cfg.strategies = vec![Strategy::Active];
        cfg
    });
    let [paper, visited] = [paper, visited].map(|cfg| Checked::new(cfg).unwrap());
    let finals = |cfg: &Checked<Fig6Config>| -> Vec<f64> {
        Fig6::rows(cfg, Shard::ALL, &NoStore, &Progress::hidden())
            .expect("no store, no failure")
            .iter()
            .filter(|r| r.iteration == cfg.iteration.iterations)
            .filter_map(|r| r.metrics.get(activepi::experiments::batting::fig6::PERFORMANCE))
            .collect()
    };
    let (a, b) = (finals(&paper), finals(&visited));
    let diff: Vec<f64> = b.iter().zip(&a).map(|(v, p)| v - p).collect();
    let s = Stats::of(&diff).unwrap();
    assert!(s.mean > 2.0 * s.se && s.mean > 5.0, "visited − paper basis = {} ± {}", s.mean, s.se);
}

#[test]
fn run_trial_refuses_bad_parameters_with_a_named_error_instead_of_panicking() {
    let initial = chain_initial();
    let basis: Arc<dyn Basis<ChainState>> = Arc::new(ChainBasis::paper());
    let refused = |params: ApiParams, strategy: Strategy| {
        let mut env = ChainWalk::new(Arc::new(ChainModel::paper()));
        let error = Learner::new(Arc::clone(&basis), initial.clone(), params)
            .and_then(|l| l.run_trial(&mut env, strategy, TrialSeed { master: 1, trial: 0 }, |_, _| Ok(())))
            .expect_err("refused");
        match error {
            activepi::learning::error::LearningError::Invalid(p) => p.param,
            other => panic!("not a parameter error: {other}"),
        }
    };
    let iwcv = Nu::Iwcv(activepi::learning::evaluation::IwcvTag::Iwcv);
    let lstd_iwcv =
        ApiParams { fit: FitParams { nu: iwcv, estimator: Estimator::LstdQ, ..chain_params().fit }, ..chain_params() };
    assert_eq!(refused(lstd_iwcv, Strategy::Active), "nu");
    assert_eq!(refused(chain_params(), Strategy::Fixed(3)), "strategy");
    assert_eq!(refused(ApiParams { episodes: 0, ..chain_params() }, Strategy::Active), "episodes");
    let softmax = ApiParams { improvement: Improvement::Softmax { tau: 0.0 }, ..chain_params() };
    assert_eq!(refused(softmax, Strategy::OnPolicy), "improvement.tau");
    assert_eq!(ApiParams::paper(chain_params().candidates).check(17).unwrap_err().param, "num_actions");
}
