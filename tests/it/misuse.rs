//! Library misuses: every one comes back as a typed error that names its place, never as `Ok`
//! with a silently wrong number and never as a panic (docs/method.md §1.9).

use std::sync::Arc;

use activepi::environments::chain_walk::{ChainBasis, ChainModel, ChainState, ChainWalk};
use activepi::experiments::chain::fig23::Fig23Config;
use activepi::experiments::chain::fig4::Fig4Config;
use activepi::experiments::compare;
use activepi::experiments::config::checked::Checked;
use activepi::learning::basis::BasisError;
use activepi::learning::dataset::collect;
use activepi::learning::error::{NumericalFault, Part};
use activepi::learning::params::InvalidParameter;
use activepi::learning::performance::MeasureError;
use activepi::prelude::*;
use activepi::report::stats::{spearman, StatsError};

/// A point on a line of `DIM` coordinates that drifts with the action; it pays 1 near the origin.
/// `fault` makes it misbehave from decision step `at` (1-based) of every episode on.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Point<const DIM: usize>([f64; DIM]);

impl<const DIM: usize> State for Point<DIM> {
    type Key = [u64; DIM];
    fn key(&self) -> [u64; DIM] {
        self.0.map(f64::to_bits)
    }
}

impl<const DIM: usize> AsRef<[f64]> for Point<DIM> {
    fn as_ref(&self) -> &[f64] {
        &self.0
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Fault {
    None,
    NanReward,
    InfiniteReward,
    NanState,
}

struct Line<const DIM: usize> {
    x: [f64; DIM],
    step: usize,
    rng: Stream,
    fault: Fault,
    at: usize,
    actions: usize,
}

fn line<const DIM: usize>(fault: Fault, at: usize) -> Line<DIM> {
    Line { x: [0.0; DIM], step: 0, rng: episode_stream(0), fault, at, actions: 2 }
}

impl<const DIM: usize> Environment for Line<DIM> {
    type State = Point<DIM>;
    fn num_actions(&self) -> usize {
        self.actions
    }
    fn reset(&mut self, seed: u64, _: bool) -> Point<DIM> {
        self.rng = episode_stream(seed);
        self.step = 0;
        self.x = [self.rng.random_range(-1.0..1.0); DIM];
        Point(self.x)
    }
    fn step(&mut self, action: usize) -> Step<Point<DIM>> {
        self.step += 1;
        let push = if action == 0 { -0.3 } else { 0.3 };
        for x in &mut self.x {
            *x += push + 0.1 * self.rng.random_range(-1.0..1.0);
        }
        let mut reward = if self.x[0].abs() < 0.5 { 1.0 } else { 0.0 };
        let mut state = Point(self.x);
        if self.step >= self.at {
            match self.fault {
                Fault::None => {}
                Fault::NanReward => reward = f64::NAN,
                Fault::InfiniteReward => reward = f64::INFINITY,
                Fault::NanState => state.0[0] = f64::NAN,
            }
        }
        Step { state, reward, terminated: false }
    }
}

fn candidates() -> Vec<CandidateSpec> {
    vec![
        CandidateSpec { epsilon: 0.3, alpha: Some(0), mu: 0.5 },
        CandidateSpec { epsilon: 0.3, alpha: Some(1), mu: 0.5 },
    ]
}

fn params() -> ApiParams {
    ApiParams { iterations: 2, episodes: 4, steps: 4, criterion_repeats: 2, ..ApiParams::paper(candidates()) }
}

fn gaussian(dim: usize) -> Arc<dyn Basis<Point<1>>> {
    Arc::new(GaussianBasis::new(vec![vec![0.0; dim], vec![1.0; dim]], 1.0, 2).unwrap())
}

fn learner() -> Learner<Point<1>> {
    Learner::new(gaussian(1), Policy::Uniform { num_actions: 2 }, params()).unwrap()
}

const SEED: TrialSeed = TrialSeed { master: 3, trial: 1 };

/// The parameter a refusal names.
fn param(e: LearningError) -> String {
    match e {
        LearningError::Invalid(InvalidParameter { param, .. }) => param,
        other => panic!("expected a parameter error, got {other}"),
    }
}

/// The place and fault of an environment error.
fn place(e: LearningError) -> (Place, activepi::learning::error::Fault) {
    match e {
        LearningError::Environment { place, fault } => (place, fault),
        other => panic!("expected an environment error, got {other}"),
    }
}

fn run(strategy: Strategy, env: &mut Line<1>) -> Result<Vec<IterationRecord<Point<1>>>, LearningError> {
    learner().run_trial(env, strategy, SEED, |_, _| Ok(()))
}

#[test]
fn a_well_behaved_environment_runs() {
    let records = run(Strategy::Active, &mut line(Fault::None, 0)).unwrap();
    assert_eq!(records.len(), 3);
}

#[test]
fn a_nan_reward_in_the_rewarded_collection_is_named_with_its_iteration_episode_and_step() {
    let (p, f) = place(run(Strategy::Fixed(0), &mut line(Fault::NanReward, 3)).unwrap_err());
    assert_eq!((p.stage, p.iteration, p.episode, p.step), (Stage::Collect, 1, 1, 3));
    assert!(matches!(f, activepi::learning::error::Fault::NonFiniteReward(r) if r.is_nan()));
}

#[test]
fn an_infinite_reward_is_refused_too() {
    let (_, f) = place(run(Strategy::OnPolicy, &mut line(Fault::InfiniteReward, 1)).unwrap_err());
    assert_eq!(f, activepi::learning::error::Fault::NonFiniteReward(f64::INFINITY));
}

#[test]
fn a_nan_state_in_the_reward_free_draws_of_j_is_named_with_its_draw_and_candidate() {
    let (p, f) = place(run(Strategy::Active, &mut line(Fault::NanState, 2)).unwrap_err());
    assert_eq!(p.stage, Stage::Criterion { draw: 0, candidate: 0 });
    // State s_3 is the one after step 2.
    assert_eq!((p.iteration, p.episode, p.step), (1, 1, 3));
    assert!(matches!(f, activepi::learning::error::Fault::NonFiniteState(_)));
}

#[test]
fn a_nan_reward_in_the_test_episodes_is_named_with_phase_test() {
    let test = TestEpisodes { episodes: 3, steps: 4, gamma: 0.9 };
    let mut env = line::<1>(Fault::NanReward, 4);
    let err = test.measure(&mut env, &Policy::Uniform { num_actions: 2 }, SEED, 0).unwrap_err();
    let (p, _) = place(err);
    assert_eq!((p.stage, p.iteration, p.episode, p.step), (Stage::Test, 0, 1, 4));
}

#[test]
fn an_observer_that_measures_a_faulty_environment_ends_the_trial_with_its_error() {
    let test = TestEpisodes { episodes: 2, steps: 4, gamma: 0.9 };
    let mut env = line::<1>(Fault::InfiniteReward, 1);
    let err = learner()
        .run_trial(&mut env, Strategy::Fixed(1), SEED, |rec, env| {
            test.measure(env, &rec.policy, SEED, rec.iteration).map(|_| ())
        })
        .unwrap_err();
    assert_eq!(place(err).0.stage, Stage::Test);
}

#[test]
fn states_with_more_coordinates_than_the_basis_centres_are_refused() {
    let basis: Arc<dyn Basis<Point<3>>> = Arc::new(GaussianBasis::new(vec![vec![0.0; 2]], 1.0, 2).unwrap());
    let learner = Learner::new(basis, Policy::Uniform { num_actions: 2 }, params()).unwrap();
    let err = learner.run_trial(&mut line::<3>(Fault::None, 0), Strategy::Fixed(0), SEED, |_, _| Ok(())).unwrap_err();
    assert_eq!(place(err).1, activepi::learning::error::Fault::StateDimension { found: 3, expected: 2 });
}

#[test]
fn states_with_fewer_coordinates_than_the_basis_centres_are_refused() {
    let basis: Arc<dyn Basis<Point<1>>> = gaussian(4);
    let learner = Learner::new(basis, Policy::Uniform { num_actions: 2 }, params()).unwrap();
    let err = learner.run_trial(&mut line::<1>(Fault::None, 0), Strategy::Active, SEED, |_, _| Ok(())).unwrap_err();
    assert_eq!(place(err).1, activepi::learning::error::Fault::StateDimension { found: 1, expected: 4 });
}

#[test]
fn a_state_outside_a_tabular_basis_is_refused() {
    // The chain walk has 10 states; a tabular basis over 4 of them cannot evaluate the rest.
    let basis: Arc<dyn Basis<ChainState>> = Arc::new(TabularBasis::new(4, 2));
    let learner = Learner::new(basis, Policy::Uniform { num_actions: 2 }, params()).unwrap();
    let mut env = ChainWalk::new(Arc::new(ChainModel::paper()));
    let err = learner.run_trial(&mut env, Strategy::Fixed(0), SEED, |_, _| Ok(())).unwrap_err();
    assert!(matches!(place(err).1, activepi::learning::error::Fault::StateOutside { states: 4, .. }));
}

#[test]
fn a_basis_for_three_actions_on_a_two_action_environment_is_refused() {
    let basis: Arc<dyn Basis<Point<1>>> = Arc::new(GaussianBasis::new(vec![vec![0.0]], 1.0, 3).unwrap());
    let learner = Learner::new(basis, Policy::Uniform { num_actions: 3 }, params()).unwrap();
    let err = learner.run_trial(&mut line::<1>(Fault::None, 0), Strategy::Active, SEED, |_, _| Ok(())).unwrap_err();
    assert!(matches!(err, LearningError::ActionCount { found: 3, expected: 2, .. }), "{err}");
}

#[test]
fn an_environment_with_more_actions_than_the_basis_is_refused() {
    let mut env = line::<1>(Fault::None, 0);
    env.actions = 4;
    assert!(matches!(run(Strategy::Active, &mut env).unwrap_err(), LearningError::ActionCount { expected: 4, .. }));
}

#[test]
fn an_initial_policy_over_another_number_of_actions_is_refused() {
    let err = Learner::new(gaussian(1), Policy::Uniform { num_actions: 3 }, params()).err().unwrap();
    assert!(matches!(err, LearningError::ActionCount { found: 3, expected: 2, .. }), "{err}");
}

#[test]
fn a_candidate_whose_fixed_action_is_not_an_action_is_refused() {
    let bad = vec![CandidateSpec { epsilon: 0.1, alpha: Some(2), mu: 0.5 }];
    let err = Learner::new(gaussian(1), Policy::Uniform { num_actions: 2 }, ApiParams::paper(bad)).err().unwrap();
    assert_eq!(param(err), "candidates.1.alpha");
}

#[test]
fn a_fixed_strategy_naming_no_candidate_is_refused() {
    assert_eq!(param(run(Strategy::Fixed(2), &mut line(Fault::None, 0)).unwrap_err()), "strategy");
}

#[test]
fn out_of_range_loop_parameters_are_refused_by_name() {
    let refused = |p: ApiParams| param(Learner::new(gaussian(1), Policy::Uniform { num_actions: 2 }, p).err().unwrap());
    assert_eq!(refused(ApiParams { episodes: 0, ..params() }), "episodes");
    assert_eq!(refused(ApiParams { iterations: 0, ..params() }), "iterations");
    assert_eq!(refused(ApiParams { steps: 0, ..params() }), "steps");
    assert_eq!(refused(ApiParams { criterion_repeats: 0, ..params() }), "criterion_repeats");
    assert_eq!(refused(ApiParams { candidates: Vec::new(), ..params() }), "candidates");
    let fit = |f: FitParams| ApiParams { fit: f, ..params() };
    assert_eq!(refused(fit(FitParams { gamma: 1.0, ..params().fit })), "gamma");
    assert_eq!(refused(fit(FitParams { gamma: f64::NAN, ..params().fit })), "gamma");
    assert_eq!(refused(fit(FitParams { ridge: -1.0, ..params().fit })), "ridge");
    assert_eq!(refused(fit(FitParams { ridge: f64::NAN, ..params().fit })), "ridge");
    assert_eq!(refused(fit(FitParams { cutoff: 0.0, ..params().fit })), "cutoff");
    assert_eq!(refused(fit(FitParams { nu: Nu::Fixed(2.0), ..params().fit })), "nu");
    let softmax = ApiParams { improvement: Improvement::Softmax { tau: 0.0 }, ..params() };
    assert_eq!(refused(softmax), "improvement.tau");
}

#[test]
fn a_basis_without_functions_is_refused() {
    let empty: Arc<dyn Basis<ChainState>> = Arc::new(TabularBasis::new(0, 2));
    let err = Learner::new(empty, Policy::Uniform { num_actions: 2 }, params()).err().unwrap();
    assert_eq!(param(err), "basis");
}

#[test]
fn zero_test_episodes_zero_test_steps_and_a_bad_discount_are_refused() {
    let mut env = line::<1>(Fault::None, 0);
    let pi = Policy::Uniform { num_actions: 2 };
    for (test, name) in [
        (TestEpisodes { episodes: 0, steps: 4, gamma: 0.9 }, "test_episodes"),
        (TestEpisodes { episodes: 2, steps: 0, gamma: 0.9 }, "test_steps"),
        (TestEpisodes { episodes: 2, steps: 4, gamma: f64::NAN }, "gamma"),
    ] {
        assert_eq!(param(test.measure(&mut env, &pi, SEED, 0).unwrap_err()), name);
    }
}

#[test]
fn collect_reports_the_first_fault_with_its_episode_and_step() {
    let mut env = line::<1>(Fault::NanReward, 2);
    let fault =
        collect(&mut env, &Policy::Uniform { num_actions: 2 }, 3, 4, true, &mut SEED.stream(Purpose::Collect, 1))
            .unwrap_err();
    assert_eq!((fault.episode, fault.step), (1, 2));
    // Reward-free sets carry no reward to check.
    let mut env = line::<1>(Fault::NanReward, 2);
    assert!(collect(&mut env, &Policy::Uniform { num_actions: 2 }, 3, 4, false, &mut SEED.stream(Purpose::Collect, 1))
        .is_ok());
}

#[test]
fn statistics_of_an_empty_or_non_finite_sample_are_refused_and_one_value_has_no_spread() {
    assert_eq!(Stats::of(&[]), Err(StatsError::Empty));
    assert!(matches!(Stats::of(&[1.0, f64::NAN, 2.0]), Err(StatsError::NonFinite { index: 1, .. })));
    assert!(matches!(Stats::of(&[f64::INFINITY]), Err(StatsError::NonFinite { index: 0, .. })));
    let one = Stats::of(&[2.0]).unwrap();
    assert_eq!((one.mean, one.median, one.n), (2.0, 2.0, 1));
    // One trial says nothing of the spread: its standard error is undefined, not 0.
    assert!(one.se.is_nan() && one.std.is_nan() && !one.has_spread());
    assert_eq!(spearman(&[1.0, 2.0], &[1.0]), None);
    assert_eq!(spearman(&[], &[]), None);
}

#[test]
fn gaussian_bases_without_centres_axes_or_widths_are_refused() {
    assert!(matches!(GaussianBasis::new(Vec::new(), 1.0, 2), Err(BasisError::Empty { .. })));
    assert!(matches!(GaussianBasis::new(vec![vec![0.0]], 1.0, 0), Err(BasisError::Empty { .. })));
    assert!(matches!(GaussianBasis::grid_with_widths(&[], &[], 2), Err(BasisError::Empty { .. })));
    assert!(matches!(GaussianBasis::grid_with_widths(&[vec![0.0]], &[], 2), Err(BasisError::Widths { .. })));
    assert!(matches!(GaussianBasis::grid(&[vec![0.0], Vec::new()], 1.0, 2), Err(BasisError::Empty { .. })));
    assert!(matches!(GaussianBasis::new(vec![vec![0.0]], f64::NAN, 2), Err(BasisError::Sigma(_))));
    assert!(matches!(GaussianBasis::new(vec![vec![0.0], vec![0.0, 1.0]], 1.0, 2), Err(BasisError::Dimension { .. })));
    let b = GaussianBasis::new(vec![vec![0.0, 1.0]], 1.0, 2).unwrap();
    assert_eq!(Basis::<Point<2>>::state_dim(&b), Some(2));
}

fn comparison() -> Comparison {
    Comparison {
        strategies: vec![Strategy::Active, Strategy::Fixed(0)],
        trials: 2,
        test_episodes: 3,
        test_steps: Some(4),
        ..Comparison::default()
    }
}

fn compare_error(cfg: &Comparison, fault: Fault) -> ExperimentError {
    compare(move || line::<1>(fault, 2), &learner(), cfg).expect_err("refused")
}

#[test]
fn a_comparison_runs_and_pairs_its_strategies() {
    let result = compare(|| line::<1>(Fault::None, 0), &learner(), &comparison()).unwrap();
    let last = result.last_iteration();
    assert_eq!(last, 2);
    let (al, k1) = (result.stats(Strategy::Active, last).unwrap(), result.stats(Strategy::Fixed(0), last).unwrap());
    let d = result.paired(Strategy::Active, Strategy::Fixed(0), last).unwrap();
    assert_eq!((al.n, k1.n, d.n), (2, 2, 2));
    assert!((d.mean - (al.mean - k1.mean)).abs() < 1e-12);
    let missing = result.stats(Strategy::Random, last).unwrap_err().to_string();
    assert!(missing.contains("random") && missing.contains("empty"), "{missing}");
    // Totals beside the discounted returns, and the shared iteration-0 baseline.
    let total = result.stats_of(compare::TOTAL, Strategy::Active, last).unwrap();
    assert!(total.mean >= 0.0 && total.mean <= 3.0 * 4.0, "at most one per step of the 3 × 4 test steps");
    let base = result.baseline(compare::DISCOUNTED).unwrap();
    assert_eq!(base, result.stats(Strategy::Fixed(0), 0).unwrap());
    assert_eq!(result.paired_of(compare::TOTAL, Strategy::Active, Strategy::Fixed(0), 0).unwrap().mean, 0.0);
}

#[test]
fn a_default_comparison_follows_the_learner_and_runs_the_passive_baselines() {
    let cfg = Comparison { trials: 2, ..Comparison::default() };
    let result = compare(|| line::<1>(Fault::None, 0), &learner(), &cfg).unwrap();
    assert_eq!(result.strategies, [Strategy::Active, Strategy::OnPolicy, Strategy::Random]);
    // Test episodes of the learner's N = 4 steps: a total of at most 20 episodes × 4 steps × 1.
    let total = result.stats_of(compare::TOTAL, Strategy::Active, 2).unwrap();
    assert!(total.mean <= 80.0);
    let bad = Comparison { test_gamma: Some(1.5), ..cfg };
    assert!(compare_error(&bad, Fault::None).to_string().contains("`test_gamma`"));
}

#[test]
fn a_comparison_refuses_zero_trials_no_strategies_repeats_and_zero_test_episodes() {
    let named = |e: ExperimentError| e.to_string();
    assert!(named(compare_error(&Comparison { trials: 0, ..comparison() }, Fault::None)).contains("`trials`"));
    assert!(named(compare_error(&Comparison { strategies: Vec::new(), ..comparison() }, Fault::None))
        .contains("`strategies`"));
    let twice = Comparison { strategies: vec![Strategy::Active, Strategy::Active], ..comparison() };
    assert!(named(compare_error(&twice, Fault::None)).contains("`strategies`"));
    let unknown = Comparison { strategies: vec![Strategy::Fixed(5)], ..comparison() };
    assert!(named(compare_error(&unknown, Fault::None)).contains("`strategies`"));
    assert!(
        named(compare_error(&Comparison { test_episodes: 0, ..comparison() }, Fault::None)).contains("`test_episodes`")
    );
    assert!(named(compare_error(&Comparison { seed: u64::MAX, ..comparison() }, Fault::None)).contains("`seed`"));
}

#[test]
fn a_comparison_on_a_faulty_environment_names_the_trial_and_strategy() {
    match compare_error(&comparison(), Fault::NanReward) {
        ExperimentError::Trial { trial, strategy, source: LearningError::Environment { place, .. }, .. } => {
            assert_eq!((trial, strategy), (0, Strategy::Active));
            assert_eq!(place.step, 2);
        }
        other => panic!("expected a trial error, got {other}"),
    }
}

#[test]
fn unchecked_experiment_configurations_cannot_be_run() {
    let mut fig4 = Fig4Config::default();
    fig4.learning.trials = 0;
    assert!(Checked::new(fig4).unwrap_err().to_string().contains("`trials`"));
    let fig4 = Fig4Config { test_episodes: 0, ..Fig4Config::default() };
    assert!(Checked::new(fig4).is_err());
    let fig23 = Fig23Config { base_policies: vec!["RRRX".into()], ..Fig23Config::default() };
    assert!(Checked::new(fig23).unwrap_err().to_string().contains("`base_policies`"));
}

#[test]
fn the_chain_basis_takes_no_state_outside_the_chain() {
    use activepi::learning::error::Fault as F;
    let basis = ChainBasis::paper();
    assert!(Basis::<ChainState>::check_state(&basis, &ChainState(9)).is_ok());
    assert_eq!(
        Basis::<ChainState>::check_state(&basis, &ChainState(10)),
        Err(F::StateOutside { index: 10, states: 10 })
    );
}

#[cfg(feature = "physics")]
mod batting {
    use activepi::environments::batting::{ceiling, Batting, MAX_CEILING_STEPS};
    use activepi::environments::batting::{replay, Noise};
    use activepi::experiments::batting::fig6::Fig6Config;
    use activepi::experiments::config::checked::Checked;
    use activepi::physics::scene_config::{SceneConfig, SceneError};

    #[test]
    fn replay_refuses_an_action_other_than_a1_or_a2() {
        let e = replay(&SceneConfig::default(), &[1, 1, 2], &Noise::Zero).unwrap_err();
        assert_eq!(e, SceneError::Action { step: 3, action: 2 });
    }

    #[test]
    fn replay_refuses_fewer_noise_pairs_than_actions() {
        let e = replay(&SceneConfig::default(), &[1, 1, 1], &Noise::Given(vec![[0.0, 0.0]; 2])).unwrap_err();
        assert_eq!(e, SceneError::MissingNoise { actions: 3, given: 2 });
    }

    #[test]
    fn replay_refuses_nan_noise_before_it_reaches_the_physics() {
        let e = replay(&SceneConfig::default(), &[1, 0], &Noise::Given(vec![[0.0, 0.0], [f64::NAN, 0.0]])).unwrap_err();
        assert!(matches!(e, SceneError::Noise { step: 2, .. }), "{e}");
    }

    #[test]
    fn a_batting_step_before_reset_and_with_a_bad_action_are_errors() {
        let mut env = Batting::new(SceneConfig::default()).unwrap();
        assert_eq!(env.step_with_noise(0, [0.0, 0.0]).unwrap_err(), SceneError::NotReset);
        activepi::learning::environment::Environment::reset(&mut env, 1, true);
        assert_eq!(env.step_with_noise(7, [0.0, 0.0]).unwrap_err(), SceneError::Action { step: 1, action: 7 });
        assert!(matches!(env.step_with_noise(1, [f64::INFINITY, 0.0]), Err(SceneError::Noise { .. })));
        assert!(env.step_with_noise(1, [0.0, 0.0]).is_ok());
    }

    #[test]
    fn a_refused_noisy_step_draws_no_noise_and_a_valid_one_is_the_environments_step() {
        use activepi::learning::environment::Environment;
        let mut checked = Batting::new(SceneConfig::default()).unwrap();
        assert_eq!(checked.checked_step(0).unwrap_err(), SceneError::NotReset);
        checked.reset(5, true);
        assert_eq!(checked.checked_step(2).unwrap_err(), SceneError::Action { step: 1, action: 2 });
        let mut plain = Batting::new(SceneConfig::default()).unwrap();
        plain.reset(5, true);
        for a in [1, 1, 0, 1] {
            assert_eq!(checked.checked_step(a).unwrap(), plain.step(a).state);
        }
    }

    #[test]
    fn a_ceiling_search_beyond_its_limit_is_an_error() {
        let e = ceiling(&SceneConfig::default(), MAX_CEILING_STEPS + 1).unwrap_err();
        assert_eq!(e, SceneError::CeilingSteps { steps: MAX_CEILING_STEPS + 1, max: MAX_CEILING_STEPS });
    }

    #[test]
    fn physically_absurd_scene_values_are_refused_by_name_before_ode_sees_them() {
        // Each of these used to reach ODE, whose assertion aborted the process (exit 134), or
        // panicked (a time step of 1e300).
        for (key, value) in [
            ("link1.mass", "1e300"),
            ("link1.mass", "1e-300"),
            ("ball.mass", "1e-300"),
            ("pin.mass", "1e300"),
            ("world.gravity", "1e300"),
            ("step.dt", "1e300"),
            ("noise.std", "1e300"),
            ("actions.a1.torque1", "1e300"),
            ("link1.length", "1e300"),
            ("ball.radius", "1e-300"),
        ] {
            let mut cfg = SceneConfig::default();
            match cfg.set(key, value) {
                Err(SceneError::OutOfRange { key: k, allowed, .. }) => {
                    assert_eq!(k, key);
                    let (lo, hi) = SceneConfig::range(key).unwrap();
                    assert!(allowed.contains(&lo.to_string()) && allowed.contains(&hi.to_string()), "{allowed}");
                }
                other => panic!("{key} = {value}: expected a refusal, got {other:?}"),
            }
        }
        // Every key has a finite range that holds its default.
        let defaults = SceneConfig::default();
        for key in SceneConfig::keys() {
            let (lo, hi) = SceneConfig::range(&key).unwrap_or_else(|| panic!("{key} has a range"));
            let value = activepi::keys::get(&defaults, &key).unwrap();
            assert!(lo.is_finite() && hi.is_finite() && (lo..=hi).contains(&value), "{key} = {value} in [{lo}, {hi}]");
        }
    }

    #[test]
    fn a_scene_value_out_of_range_keeps_figure_6_from_being_checked() {
        let mut cfg = Fig6Config::default();
        cfg.scene.ball.radius = f64::NAN;
        assert!(Checked::new(cfg).is_err());
        let mut cfg = Fig6Config::default();
        cfg.basis.grid[0].clear();
        assert!(Checked::new(cfg).is_err());
    }
}

/// Runs `f` on a thread of its own and fails when it has not returned within ten seconds: the
/// misuses below used to spin for ever inside an SVD.
fn within_deadline<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(std::time::Duration::from_secs(10)).expect("the call returned in time, without a panic")
}

/// A Gaussian basis that returns NaN for every feature of states with x > `above`.
struct NanAbove {
    inner: GaussianBasis,
    above: f64,
}

impl Basis<Point<1>> for NanAbove {
    fn len(&self) -> usize {
        Basis::<Point<1>>::len(&self.inner)
    }
    fn num_actions(&self) -> usize {
        2
    }
    fn features(&self, s: &Point<1>, a: usize, out: &mut [f64]) {
        self.inner.features(s, a, out);
        if s.0[0] > self.above {
            out.fill(f64::NAN);
        }
    }
    fn dot(&self, s: &Point<1>, a: usize, theta: &[f64]) -> f64 {
        let mut phi = vec![0.0; theta.len()];
        self.features(s, a, &mut phi);
        phi.iter().zip(theta).map(|(p, t)| p * t).sum()
    }
}

/// The numerical fault of a learning error, with its stage.
fn numerical(e: LearningError) -> (Stage, NumericalFault) {
    match e {
        LearningError::Numerical { stage, fault, .. } => (stage, fault),
        other => panic!("expected a numerical error, got {other}"),
    }
}

#[test]
fn non_finite_centres_and_axes_are_refused_before_any_fit() {
    let nan_centre = GaussianBasis::new(vec![vec![0.0], vec![f64::NAN]], 1.0, 2);
    assert!(matches!(nan_centre, Err(BasisError::NonFiniteCentre { index: 1, .. })));
    let inf_axis = GaussianBasis::grid(&[vec![0.0, f64::INFINITY]], 1.0, 2);
    assert!(matches!(inf_axis, Err(BasisError::NonFiniteCentre { index: 0, .. })));
    // A width whose 1/(2σ²) overflows would make a Gaussian at its own centre 0 · ∞ = NaN.
    assert!(matches!(GaussianBasis::new(vec![vec![0.0]], 1e-200, 2), Err(BasisError::Sigma(_))));
}

#[test]
fn a_basis_that_returns_nan_features_is_a_numerical_error_not_a_hang() {
    let basis: Arc<dyn Basis<Point<1>>> =
        Arc::new(NanAbove { inner: GaussianBasis::new(vec![vec![0.0], vec![1.0]], 1.0, 2).unwrap(), above: 0.5 });
    let learner = Learner::new(basis, Policy::Uniform { num_actions: 2 }, params()).unwrap();
    for strategy in [Strategy::Active, Strategy::Fixed(1)] {
        let learner = learner.clone();
        let err = within_deadline(move || {
            learner.run_trial(&mut line::<1>(Fault::None, 0), strategy, SEED, |_, _| Ok(())).unwrap_err()
        });
        let (stage, fault) = numerical(err);
        assert!(matches!(fault, NumericalFault::NonFiniteInput { .. }), "{fault}");
        let expected = if strategy == Strategy::Active { "criterion" } else { "fit" };
        assert!(matches!(stage, Stage::Criterion { .. } | Stage::Fit), "{stage}");
        assert_eq!(matches!(stage, Stage::Criterion { .. }), expected == "criterion");
    }
}

#[test]
fn an_offset_that_lifts_epsilon_above_one_a_huge_ridge_and_an_initial_epsilon_above_one_are_refused() {
    let refused = |p: ApiParams, pi: Policy<Point<1>>| param(Learner::new(gaussian(1), pi, p).err().unwrap());
    let uniform = || Policy::Uniform { num_actions: 2 };
    let offset = ApiParams { improvement: Improvement::EpsilonGreedy { offset: -2, ties: Ties::Lowest }, ..params() };
    assert_eq!(refused(offset, uniform()), "improvement.offset");
    let ridge = ApiParams { fit: FitParams { ridge: 1e308, ..params().fit }, ..params() };
    assert_eq!(refused(ridge, uniform()), "ridge");
    let greedy = Greedy::Linear(LinearQ { theta: vec![0.0; 6], basis: gaussian(1) });
    let wide = Policy::EpsilonGreedy { greedy, epsilon: 1.5, num_actions: 2 };
    assert_eq!(refused(params(), wide), "initial_policy.epsilon");
    // The offset −1 is the smallest that keeps ε₁ = 2^0 = 1 in range.
    let edge = ApiParams { improvement: Improvement::EpsilonGreedy { offset: -1, ties: Ties::Lowest }, ..params() };
    assert!(Learner::new(gaussian(1), uniform(), edge).is_ok());
}

#[test]
fn initial_policies_that_do_not_fit_their_actions_or_basis_are_refused() {
    let refused = |pi: Policy<Point<1>>| param(Learner::new(gaussian(1), pi, params()).err().unwrap());
    let mixture = Policy::Mixture { mu: 0.5, alpha: 2, rest: Box::new(Policy::Uniform { num_actions: 2 }) };
    assert_eq!(refused(mixture), "initial_policy.alpha");
    let short = Greedy::Linear(LinearQ { theta: vec![0.0; 3], basis: gaussian(1) });
    assert_eq!(refused(Policy::EpsilonGreedy { greedy: short, epsilon: 0.1, num_actions: 2 }), "initial_policy.theta");
    let nan = Greedy::Linear(LinearQ { theta: vec![f64::NAN; 6], basis: gaussian(1) });
    assert_eq!(refused(Policy::EpsilonGreedy { greedy: nan, epsilon: 0.1, num_actions: 2 }), "initial_policy.theta");
}

#[test]
fn an_environment_that_changes_its_action_count_is_an_error_not_a_panic() {
    /// The line with three actions from the fourth episode on (iteration 2 starts with three).
    struct Changing(Line<1>, usize);
    impl Environment for Changing {
        type State = Point<1>;
        fn num_actions(&self) -> usize {
            if self.1 > 3 {
                3
            } else {
                2
            }
        }
        fn reset(&mut self, seed: u64, r: bool) -> Point<1> {
            self.1 += 1;
            self.0.reset(seed, r)
        }
        fn step(&mut self, a: usize) -> Step<Point<1>> {
            self.0.step(a.min(1))
        }
    }
    let err = learner().run_trial(&mut Changing(line(Fault::None, 0), 0), Strategy::Fixed(0), SEED, |_, _| Ok(()));
    assert!(matches!(err, Err(LearningError::ActionsChanged { iteration: 2, found: 3, expected: 2 })), "{err:?}");
}

#[test]
fn rewards_whose_fit_or_total_overflows_are_numerical_errors_not_infinities() {
    /// The line paying `1e308` at every step: finite rewards, but θ̂ and the totals overflow.
    struct Huge(Line<1>);
    impl Environment for Huge {
        type State = Point<1>;
        fn num_actions(&self) -> usize {
            2
        }
        fn reset(&mut self, seed: u64, r: bool) -> Point<1> {
            self.0.reset(seed, r)
        }
        fn step(&mut self, a: usize) -> Step<Point<1>> {
            Step { reward: 1e308, ..self.0.step(a) }
        }
    }
    let (stage, fault) = numerical(
        learner().run_trial(&mut Huge(line(Fault::None, 0)), Strategy::Fixed(0), SEED, |_, _| Ok(())).unwrap_err(),
    );
    assert_eq!(stage, Stage::Fit);
    assert!(matches!(fault, NumericalFault::NonFiniteResult { .. }), "{fault}");
    let test = TestEpisodes { episodes: 2, steps: 4, gamma: 0.9 };
    let err = test.measure(&mut Huge(line(Fault::None, 0)), &Policy::Uniform { num_actions: 2 }, SEED, 0).unwrap_err();
    assert_eq!(numerical(err).0, Stage::Test);
}

#[test]
fn a_fixed_policy_that_is_not_a_distribution_is_refused_where_it_is_used() {
    let probs: activepi::learning::policy::FixedProbs<Point<1>> = Arc::new(|_, p| p.fill(0.7));
    let learner = Learner::new(gaussian(1), Policy::Fixed { probs, num_actions: 2 }, params()).unwrap();
    let (_, fault) =
        place(learner.run_trial(&mut line(Fault::None, 0), Strategy::OnPolicy, SEED, |_, _| Ok(())).unwrap_err());
    assert!(matches!(fault, activepi::learning::error::Fault::NotADistribution(_)), "{fault}");
    // A fixed greedy rule naming an action the policy does not have: the same fault, no panic.
    let greedy = Greedy::Fixed(Arc::new(|_: &Point<1>| 5));
    let learner =
        Learner::new(gaussian(1), Policy::EpsilonGreedy { greedy, epsilon: 0.2, num_actions: 2 }, params()).unwrap();
    let (_, fault) =
        place(learner.run_trial(&mut line(Fault::None, 0), Strategy::Fixed(0), SEED, |_, _| Ok(())).unwrap_err());
    assert!(matches!(fault, activepi::learning::error::Fault::NotADistribution(_)), "{fault}");
}

#[test]
fn the_free_measurement_checks_what_the_test_episodes_check_and_the_action_counts() {
    let mut env = line::<1>(Fault::None, 0);
    let mut rng = SEED.stream(Purpose::Test, 0);
    let uniform = |n| Policy::<Point<1>>::Uniform { num_actions: n };
    let e = measure(&mut env, &uniform(2), 0, 4, 0.9, &mut rng).unwrap_err();
    assert!(matches!(&e, MeasureError::Invalid(p) if p.param == "test_episodes"), "{e}");
    assert!(matches!(measure(&mut env, &uniform(2), 2, 4, 1.0, &mut rng), Err(MeasureError::Invalid(_))));
    let e = measure(&mut env, &uniform(3), 2, 4, 0.9, &mut rng).unwrap_err();
    assert_eq!(e, MeasureError::ActionCount { policy: 3, environment: 2 });
    assert!(e.to_string().contains("3 actions"), "the error has a message: {e}");
    // Wider than the library's action buffers: refused, not a panic.
    let e = measure(&mut env, &uniform(40), 2, 4, 0.9, &mut rng).unwrap_err();
    assert!(matches!(&e, MeasureError::Invalid(p) if p.param == "policy.num_actions"), "{e}");
    let e = TestEpisodes { episodes: 2, steps: 4, gamma: 0.9 }.measure(&mut env, &uniform(3), SEED, 1).unwrap_err();
    assert!(matches!(e, LearningError::ActionCount { part: Part::Policy, found: 3, expected: 2, .. }), "{e}");
}

#[test]
fn a_basis_of_zero_features_is_a_rank_zero_error_and_a_fit_records_its_rank() {
    /// Every feature 0.
    struct Zero;
    impl Basis<Point<1>> for Zero {
        fn len(&self) -> usize {
            4
        }
        fn num_actions(&self) -> usize {
            2
        }
        fn features(&self, _: &Point<1>, _: usize, out: &mut [f64]) {
            out.fill(0.0);
        }
        fn dot(&self, _: &Point<1>, _: usize, _: &[f64]) -> f64 {
            0.0
        }
    }
    let learner = Learner::new(Arc::new(Zero), Policy::Uniform { num_actions: 2 }, params()).unwrap();
    for strategy in [Strategy::Active, Strategy::OnPolicy] {
        let err = learner.run_trial(&mut line(Fault::None, 0), strategy, SEED, |_, _| Ok(())).unwrap_err();
        assert_eq!(numerical(err).1, NumericalFault::RankZero);
    }
    // A fit of the Gaussian basis records its rank: 6 functions, and data enough to fit them all.
    let records = run(Strategy::Fixed(0), &mut line(Fault::None, 0)).unwrap();
    assert_eq!(records[0].log.rank, None);
    assert!(records[1..].iter().all(|r| matches!(r.log.rank, Some(k) if (1..=6).contains(&k))));
}

#[test]
fn a_front_ends_chain_walk_is_checked_and_refuses_an_action_it_does_not_have() {
    let e = ChainModel::checked(1.5, "opposite").err().unwrap();
    assert_eq!((e.param.as_str(), e.value.as_str()), ("success", "1.5"));
    let e = ChainModel::checked(0.9, "sideways").err().unwrap();
    assert!(e.param == "failed_move" && e.allowed.contains("stay"), "{e}");
    let mut walk = ChainWalk::new(Arc::new(ChainModel::checked(1.0, "stay").unwrap()));
    let s = walk.reset(4, true).0;
    // Success 1: R moves right (or stays at the end).
    assert_eq!(walk.checked_step(1).unwrap().state.0, (s + 1).min(9));
    assert_eq!(walk.checked_step(2).err().unwrap().param, "action");
}

#[test]
fn a_front_ends_scene_keys_are_checked_by_range_and_name() {
    use activepi::physics::scene_config::SceneConfig;
    let given = |k: &str, v: &str| SceneConfig::with_given(&[(k.to_string(), v.to_string())]);
    let e = given("ball.distance", "-1").err().unwrap().to_string();
    assert!(e.contains("ball.distance") && e.contains("[0, 5] m"), "{e}");
    let e = given("ball.colour", "1").err().unwrap().to_string();
    assert!(e.contains("ball.colour") && e.contains("ball.distance"), "{e}");
    // The `scene.` prefix of a run's config.toml is accepted.
    assert_eq!(given(" scene.ball.distance", "1.05").unwrap().ball.distance, 1.05);
}
