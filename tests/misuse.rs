//! Library misuses: every one comes back as a typed error that names its place, never as `Ok`
//! with a silently wrong number and never as a panic (docs/method.md §1.9).

use std::sync::Arc;

use activepi::environments::chain_walk::{ChainBasis, ChainModel, ChainState, ChainWalk};
use activepi::experiments::chain_fig23::Fig23Config;
use activepi::experiments::chain_fig4::Fig4Config;
use activepi::experiments::validate::Checked;
use activepi::learning::basis::BasisError;
use activepi::learning::dataset::collect;
use activepi::learning::params::InvalidParameter;
use activepi::prelude::*;
use activepi::report::stats::spearman;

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
    assert_eq!((p.phase, p.iteration, p.episode, p.step), (Phase::Collect, 1, 1, 3));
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
    assert_eq!(p.phase, Phase::Criterion { draw: 0, candidate: 0 });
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
    assert_eq!((p.phase, p.iteration, p.episode, p.step), (Phase::Test, 0, 1, 4));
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
    assert_eq!(place(err).0.phase, Phase::Test);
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
fn statistics_of_an_empty_sample_are_none_not_a_panic() {
    assert_eq!(Stats::of(&[]), None);
    assert_eq!(Stats::of(&[2.0]).map(|s| (s.mean, s.n)), Some((2.0, 1)));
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
        seed: 1,
        test_episodes: 3,
        test_steps: 4,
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
    assert!(result.stats(Strategy::Random, last).is_none(), "a strategy that did not run has no statistics");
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
    use activepi::experiments::batting_fig6::Fig6Config;
    use activepi::experiments::validate::Checked;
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
    fn a_ceiling_search_beyond_its_limit_is_an_error() {
        let e = ceiling(&SceneConfig::default(), MAX_CEILING_STEPS + 1).unwrap_err();
        assert_eq!(e, SceneError::CeilingSteps { steps: MAX_CEILING_STEPS + 1, max: MAX_CEILING_STEPS });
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
