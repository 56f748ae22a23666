//! Statements of fact about the learning core (docs/method.md §1), checked on the chain walk.

use std::sync::Arc;

use activepi::environments::chain_walk::{
    parse_base_policy, ChainBasis, ChainModel, ChainState, ChainWalk, LEFT, RIGHT,
};
use activepi::learning::basis::TabularBasis;
use activepi::learning::dataset::collect;
use activepi::learning::evaluation::{evaluate_policy, iwcv_nu, Estimator, FitParams, Nu};
use activepi::learning::least_squares::{iw_least_squares, Regularisation, Solver, WeightedBlock};
use activepi::learning::performance::measure;
use activepi::learning::policy::{CandidateSpec, Greedy, LinearQ, Policy};
use activepi::learning::psi::{Pooling, PsiHat};
use activepi::learning::rng::stream;
use activepi::learning::weights::{effective_sample_size, importance_weights, ruled_weights, WeightRule};
use activepi::report::stats::Stats;

const GAMMA: f64 = 0.9;

fn base_policy(letters: &str, epsilon: f64) -> Policy<ChainState> {
    let table = parse_base_policy(letters).unwrap();
    Policy::EpsilonGreedy { greedy: Greedy::Fixed(Arc::new(move |s: &ChainState| table[s.0])), epsilon, num_actions: 2 }
}

fn env() -> ChainWalk {
    ChainWalk::new(Arc::new(ChainModel::paper()))
}

fn rewards(sets: &[&activepi::learning::dataset::Dataset<ChainState>]) -> Vec<f64> {
    sets.iter().flat_map(|d| d.episodes.iter().flat_map(|e| e.rewards.clone().unwrap())).collect()
}

#[test]
fn weights_are_exactly_one_when_sampling_equals_evaluation() {
    let pi = base_policy("RRRLLLRRRR", 0.3);
    let data = collect(&mut env(), &pi, 20, 5, false, &mut stream(7, &[1])).unwrap();
    let w = importance_weights(&data, &pi);
    assert_eq!(w.len(), 100);
    assert!(w.iter().all(|&x| x == 1.0), "weights {w:?}");
}

#[test]
fn weights_are_per_decision_products_of_probability_ratios() {
    let pi = base_policy("RRRLLLRRRR", 0.1);
    let cand = pi.candidate(&CandidateSpec { epsilon: 0.5, alpha: Some(LEFT), mu: 0.3 });
    let data = collect(&mut env(), &cand, 3, 5, false, &mut stream(7, &[2])).unwrap();
    let w = importance_weights(&data, &pi);
    for (m, e) in data.episodes.iter().enumerate() {
        let mut product = 1.0;
        for n in 0..5 {
            product *= pi.prob(&e.states[n], e.actions[n]) / cand.prob(&e.states[n], e.actions[n]);
            assert!((w[5 * m + n] - product).abs() <= 1e-12 * product, "episode {m} step {n}");
        }
    }
}

#[test]
fn the_weight_rules_cap_or_normalise_each_step_and_the_fit_reports_its_effective_sample_size() {
    let pi = base_policy("RRRLLLRRRR", 0.1);
    let cand = pi.candidate(&CandidateSpec { epsilon: 0.5, alpha: Some(LEFT), mu: 0.6 });
    let data = collect(&mut env(), &cand, 40, 5, true, &mut stream(7, &[3])).unwrap();
    let raw = importance_weights(&data, &pi);
    assert!(raw.iter().any(|&w| w > 2.0), "the draw must have weights above the cap: {raw:?}");
    let capped = ruled_weights(&data, &pi, WeightRule::Truncated(2.0));
    assert!(raw.iter().zip(&capped).all(|(r, c)| *c == r.min(2.0)));
    // Self-normalised: at every step the 40 episodes' weights average 1, in the raw ratios.
    let normalised = ruled_weights(&data, &pi, WeightRule::SelfNormalised);
    for n in 0..5 {
        let mean: f64 = (0..40).map(|m| normalised[5 * m + n]).sum::<f64>() / 40.0;
        assert!((mean - 1.0).abs() < 1e-12, "step {n}: mean {mean}");
        let (a, b) = (5 * 3 + n, 5 * 7 + n);
        assert!((normalised[a] / normalised[b] - raw[a] / raw[b]).abs() < 1e-12 * raw[a] / raw[b]);
    }
    // Weights that overflow (a product of ratios over a long horizon) normalise to finite ones:
    // the infinite weights of a step share its mass; finite huge ones do not overflow the sum.
    let mut huge = vec![1e300; 200];
    huge[0] = f64::INFINITY;
    huge[5] = f64::INFINITY;
    WeightRule::SelfNormalised.apply(&data, &mut huge).unwrap();
    assert!(huge.iter().all(|w| w.is_finite()), "{huge:?}");
    assert_eq!((huge[0], huge[5], huge[10]), (20.0, 20.0, 0.0));
    assert!((huge[1] - 1.0).abs() < 1e-12, "{}", huge[1]);
    // Weights that are not one per transition are refused by name, not indexed out of bounds.
    let e = WeightRule::SelfNormalised.apply(&data, &mut [1.0; 3]).unwrap_err().to_string();
    assert!(e.contains("`weights`") && e.contains("200 weights, one per transition"), "{e}");
    // The fit reports Kish's ESS of the weights it used: ν = 0 makes them equal (ESS = n), the
    // paper's per-decision weights give less, and the cap gives more than those.
    let ess = |nu: f64, weights: WeightRule| {
        let params = FitParams { nu: Nu::Fixed(nu), weights, ..FitParams::paper(GAMMA) };
        evaluate_policy(&TabularBasis::new(10, 2), &pi, &[&data], &params).unwrap().0.ess
    };
    assert_eq!(ess(0.0, WeightRule::PerDecision), 200.0);
    let paper = ess(1.0, WeightRule::PerDecision);
    assert!((paper - effective_sample_size(&raw)).abs() < 1e-9 * paper && paper < 150.0, "{paper}");
    assert!(ess(1.0, WeightRule::Truncated(2.0)) > paper);
    // A cap below 1 is refused by the fit itself, not only by the parser.
    let refused = FitParams { weights: WeightRule::Truncated(0.5), ..FitParams::paper(GAMMA) };
    let Err(e) = evaluate_policy(&TabularBasis::new(10, 2), &pi, &[&data], &refused) else {
        panic!("a cap below 1 was taken")
    };
    let e = e.to_string();
    assert!(e.contains("`weights`") && e.contains("truncated:0.5"), "{e}");
}

#[test]
fn with_zero_ridge_scaling_all_weights_leaves_theta_unchanged() {
    let pi = base_policy("RRRRRLLLLL", 0.1);
    let cand = pi.candidate(&CandidateSpec { epsilon: 0.3, alpha: Some(RIGHT), mu: 0.3 });
    let data = collect(&mut env(), &cand, 10, 5, true, &mut stream(3, &[1])).unwrap();
    let basis = ChainBasis::paper();
    let psi = PsiHat::pool(&basis, GAMMA, &pi, &[&data], Pooling::Exact);
    let x = psi.design_matrix(&data);
    let w = importance_weights(&data, &pi);
    let r = rewards(&[&data]);
    let fit = iw_least_squares(&[&WeightedBlock::new(x.clone(), w.clone())], &r, Regularisation::ridge(0.0)).unwrap();
    let scaled: Vec<f64> = w.iter().map(|x| x * 37.5).collect();
    let fit_scaled = iw_least_squares(&[&WeightedBlock::new(x, scaled)], &r, Regularisation::ridge(0.0)).unwrap();
    for (a, b) in fit.theta.iter().zip(&fit_scaled.theta) {
        assert!((a - b).abs() <= 1e-8 * a.abs().max(1.0), "{a} vs {b}");
    }
}

#[test]
fn ridge_shrinks_theta_and_zero_ridge_on_rank_deficient_data_takes_the_svd_branch() {
    let pi = base_policy("RRRRRRRRRR", 0.0);
    // A greedy-R sampling policy never tries L: half of the features never appear, X is rank deficient.
    let data = collect(&mut env(), &pi, 5, 5, true, &mut stream(3, &[9])).unwrap();
    let basis = ChainBasis::paper();
    let psi = PsiHat::pool(&basis, GAMMA, &pi, &[&data], Pooling::Exact);
    let block = WeightedBlock::new(psi.design_matrix(&data), importance_weights(&data, &pi));
    let r = rewards(&[&data]);
    let literal = iw_least_squares(&[&block], &r, Regularisation::ridge(0.0)).unwrap();
    assert_eq!(literal.solver, Solver::Svd);
    assert!(literal.rank < 12, "rank {}", literal.rank);
    let ridge = iw_least_squares(&[&block], &r, Regularisation::ridge(1.0)).unwrap();
    let norm = |t: &[f64]| t.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(norm(&ridge.theta) < norm(&literal.theta));
}

#[test]
fn with_huge_data_and_zero_ridge_theta_approaches_the_weighted_projection_of_the_exact_solution() {
    let model = ChainModel::paper();
    let basis = ChainBasis::paper();
    let pi = base_policy("RRRLLLRRRR", 0.1);
    let cand = pi.candidate(&CandidateSpec { epsilon: 0.4, alpha: Some(RIGHT), mu: 0.2 });
    let data = collect(&mut env(), &cand, 40_000, 5, true, &mut stream(11, &[1])).unwrap();
    let params = FitParams { ridge: 0.0, ..FitParams::paper(GAMMA) };
    let (evaluation, _) = evaluate_policy(&basis, &pi, &[&data], &params).unwrap();
    let (theta_star, _) = model.projection(&basis, &pi, GAMMA, 5).unwrap();
    // Compare the fitted and exact Q̂-residual functions θᵀψ on every (s, a) (θ itself is poorly
    // determined along near-collinear features).
    let mut worst: f64 = 0.0;
    for s in 0..10 {
        for a in 0..2 {
            let psi = model.exact_psi(&basis, &pi, GAMMA, s, a);
            let f = |t: &[f64]| psi.iter().zip(t).map(|(p, x)| p * x).sum::<f64>();
            worst = worst.max((f(&evaluation.fit.theta) - f(&theta_star)).abs());
        }
    }
    assert!(worst < 0.05, "largest difference of theta'psi: {worst}");
}

#[test]
fn monte_carlo_performance_agrees_with_the_exact_value_within_its_standard_error() {
    let model = ChainModel::paper();
    let pi = base_policy("RRRRRRLLLL", 0.25);
    let exact = model.expected_performance(&pi, 50, GAMMA);
    let mut rng = stream(5, &[3]);
    let mut e = env();
    let returns: Vec<f64> =
        (0..4000).map(|_| measure(&mut e, &pi, 1, 50, GAMMA, &mut rng).unwrap().mean_discounted).collect();
    let s = Stats::of(&returns).unwrap();
    assert!((s.mean - exact).abs() < 3.0 * s.se, "MC {} ± {} vs exact {exact}", s.mean, s.se);
    assert!(s.se < 0.05, "enough episodes for a sharp check: se {}", s.se);
}

#[test]
fn greedy_ties_go_to_the_lowest_action_index() {
    let basis: Arc<dyn activepi::learning::basis::Basis<ChainState>> = Arc::new(ChainBasis::paper());
    let q = LinearQ { theta: vec![0.5; 12], basis };
    let pi = Policy::EpsilonGreedy { greedy: Greedy::Linear(q), epsilon: 0.5, num_actions: 2 };
    for s in 0..10 {
        assert_eq!(pi.prob(&ChainState(s), 0), 0.75);
    }
}

#[test]
fn a_candidate_built_on_the_uniform_policy_mixes_the_fixed_action_with_uniform() {
    let uniform: Policy<ChainState> = Policy::Uniform { num_actions: 2 };
    let cand = uniform.candidate(&CandidateSpec { epsilon: 0.4, alpha: Some(RIGHT), mu: 0.8 });
    assert!((cand.prob(&ChainState(3), RIGHT) - 0.9).abs() < 1e-15);
    let softmax = Policy::Softmax {
        q: LinearQ { theta: (0..12).map(|i| i as f64 * 0.1).collect(), basis: Arc::new(ChainBasis::paper()) },
        tau: 0.5,
        num_actions: 2,
    };
    let mut p = [0.0; 2];
    softmax.probs(&ChainState(0), &mut p);
    assert!((p[0] + p[1] - 1.0).abs() < 1e-15 && p[1] > p[0], "{p:?}");
}

#[test]
fn iwcv_picks_the_smallest_nu_when_weights_are_all_one() {
    let pi = base_policy("RRRLLLRRRR", 0.2);
    let data = collect(&mut env(), &pi, 10, 5, true, &mut stream(13, &[1])).unwrap();
    let basis = ChainBasis::paper();
    let psi = PsiHat::pool(&basis, GAMMA, &pi, &[&data], Pooling::Exact);
    let w = importance_weights(&data, &pi);
    let nu =
        iwcv_nu(&[&data], &[psi.design_matrix(&data)], &[w], &rewards(&[&data]), Regularisation::ridge(1e-3)).unwrap();
    assert_eq!(nu, 0.0);
}

#[test]
fn iwcv_reports_a_grid_value_off_policy() {
    let pi = base_policy("RRRLLLRRRR", 0.1);
    let cand = pi.candidate(&CandidateSpec { epsilon: 0.9, alpha: Some(LEFT), mu: 0.5 });
    let data = collect(&mut env(), &cand, 10, 5, true, &mut stream(13, &[2])).unwrap();
    let basis = ChainBasis::paper();
    let params = FitParams { nu: Nu::Iwcv(activepi::learning::evaluation::IwcvTag::Iwcv), ..FitParams::paper(GAMMA) };
    let (evaluation, _) = evaluate_policy(&basis, &pi, &[&data], &params).unwrap();
    assert!((0..=10).any(|i| (evaluation.nu - i as f64 / 10.0).abs() < 1e-12), "nu = {}", evaluation.nu);
}

#[test]
fn lstd_q_with_huge_on_policy_data_approaches_the_exact_fixed_point() {
    let model = ChainModel::paper();
    let basis = ChainBasis::paper();
    let pi = base_policy("RRRRRRLLLL", 0.2);
    let data = collect(&mut env(), &pi, 40_000, 5, true, &mut stream(17, &[1])).unwrap();
    let params = FitParams { ridge: 0.0, estimator: Estimator::LstdQ, ..FitParams::paper(GAMMA) };
    let (evaluation, _) = evaluate_policy(&basis, &pi, &[&data], &params).unwrap();
    // Exact LSTD-Q fixed point: Σ d φ (φ − γ E φ')ᵀ θ = Σ d φ R̄.
    let d = model.mean_visitation(&pi, 5);
    let mut a = nalgebra::DMatrix::<f64>::zeros(12, 12);
    let mut b = nalgebra::DVector::<f64>::zeros(12);
    let mut phi = vec![0.0; 12];
    for (s, visits) in d.iter().enumerate() {
        for (act, &visit) in visits.iter().enumerate() {
            use activepi::learning::basis::Basis;
            basis.features(&ChainState(s), act, &mut phi);
            let psi = model.exact_psi(&basis, &pi, GAMMA, s, act);
            let f = nalgebra::DVector::from_column_slice(&phi);
            a += visit * &f * nalgebra::DVector::from_column_slice(&psi).transpose();
            b += visit * model.expected_reward[s][act] * &f;
        }
    }
    let exact = a.lu().solve(&b).unwrap();
    let mut worst: f64 = 0.0;
    for s in 0..10 {
        for act in 0..2 {
            use activepi::learning::basis::Basis;
            let q = |t: &[f64]| basis.dot(&ChainState(s), act, t);
            worst = worst.max((q(&evaluation.fit.theta) - q(exact.as_slice())).abs());
        }
    }
    assert!(worst < 0.1, "largest Q difference {worst}");
}

#[test]
fn a_grid_basis_evaluates_the_same_gaussians_as_its_explicit_centres() {
    use activepi::learning::basis::{Basis, GaussianBasis};
    let axes = vec![vec![-0.5, 0.0], vec![-3.0, 0.0, 3.0], vec![-0.7, 0.0, 0.7]];
    let grid = GaussianBasis::grid(&axes, 2.5, 2).unwrap();
    let mut centres = Vec::new();
    for &a in &axes[0] {
        for &b in &axes[1] {
            for &c in &axes[2] {
                centres.push(vec![a, b, c]);
            }
        }
    }
    let explicit = GaussianBasis::new(centres, 2.5, 2).unwrap();
    let s = [0.3, -1.7, 0.2];
    let (mut f, mut g) = (vec![0.0; 38], vec![0.0; 38]);
    for a in 0..2 {
        Basis::<[f64; 3]>::features(&grid, &s, a, &mut f);
        Basis::<[f64; 3]>::features(&explicit, &s, a, &mut g);
        for (x, y) in f.iter().zip(&g) {
            assert!((x - y).abs() <= 1e-14 * y.abs().max(1e-300), "{x} vs {y}");
        }
        assert!(f[36 + a] == 1.0 && f.iter().filter(|v| **v != 0.0).count() == 19);
    }
}

#[test]
fn exact_q_agrees_with_the_exact_long_horizon_performance_and_the_bellman_equation() {
    let model = ChainModel::paper();
    let pi = base_policy("RRRLLLRRRR", 0.3);
    let q = model.exact_q(&pi, GAMMA);
    // E_{P_I} E_π Q^π(s, a) is the infinite-horizon discounted return from the uniform start.
    let mut value = 0.0;
    for (s, qa) in q.iter().enumerate() {
        value += 0.1 * (pi.prob(&ChainState(s), 0) * qa[0] + pi.prob(&ChainState(s), 1) * qa[1]);
    }
    let long = model.expected_performance(&pi, 400, GAMMA);
    assert!((value - long).abs() < 1e-9, "E Q = {value}, 400-step performance = {long}");
    // Bellman: Q(s,a) = R̄(s,a) + γ Σ P_T(s'|s,a) Σ π(a'|s') Q(s',a').
    for s in 0..10 {
        for a in 0..2 {
            let next: f64 = (0..10)
                .map(|s2| {
                    model.transition[s][a][s2] * (0..2).map(|a2| pi.prob(&ChainState(s2), a2) * q[s2][a2]).sum::<f64>()
                })
                .sum();
            assert!(
                (q[s][a] - model.expected_reward[s][a] - GAMMA * next).abs() < 1e-10,
                "Bellman residual at ({s}, {a})"
            );
        }
    }
}

/// A two-state environment: from state 0, action 1 ends the episode in the terminal state 1;
/// action 0 stays in state 0.
struct Corridor;

impl activepi::learning::environment::Environment for Corridor {
    type State = ChainState;
    fn num_actions(&self) -> usize {
        2
    }
    fn reset(&mut self, _seed: u64, _observe_rewards: bool) -> ChainState {
        ChainState(0)
    }
    fn step(&mut self, action: usize) -> activepi::learning::environment::Step<ChainState> {
        let terminal = action == 1;
        activepi::learning::environment::Step {
            state: ChainState(action),
            reward: if terminal { 1.0 } else { 0.0 },
            terminated: terminal,
        }
    }
}

#[test]
fn a_transition_into_a_terminal_state_has_no_future_in_psi_hat() {
    use activepi::learning::basis::Basis;
    let basis = ChainBasis::paper();
    let pi: Policy<ChainState> = Policy::Uniform { num_actions: 2 };
    let data = collect(&mut Corridor, &pi, 30, 10, true, &mut stream(21, &[1])).unwrap();
    assert!(data.episodes.iter().all(|e| e.terminated && *e.actions.last().unwrap() == 1));
    assert!(data.episodes.iter().any(|e| e.len() < 10), "episodes end early at the terminal state");
    let psi = PsiHat::pool(&basis, GAMMA, &pi, &[&data], Pooling::Exact);
    let (mut row, mut phi) = (vec![0.0; 12], vec![0.0; 12]);
    psi.psi(&ChainState(0), 1, &mut row).unwrap();
    basis.features(&ChainState(0), 1, &mut phi);
    assert_eq!(row, phi, "psi-hat of the terminal transition is phi itself");
    psi.psi(&ChainState(0), 0, &mut row).unwrap();
    basis.features(&ChainState(0), 0, &mut phi);
    assert_ne!(row, phi, "a non-terminal transition subtracts the discounted next features");
}

#[test]
fn task_bases_put_the_state_features_in_the_action_block_and_agree_with_their_definitions() {
    use activepi::learning::basis::Basis;
    use activepi::learning::features::{FeatureKind, Normaliser, TaskBasis};
    let norm = || Normaliser::new(vec![0.0, -2.0], vec![4.0, 2.0]).unwrap();
    let s = vec![1.0, 1.0]; // normalised (0.25, 0.75)
    let x = [0.25, 0.75];
    let phi = |kind: FeatureKind, a: usize| {
        let basis = TaskBasis::new(kind, norm(), 3).unwrap();
        let mut out = vec![f64::NAN; Basis::<Vec<f64>>::len(&basis)];
        basis.features(&s, a, &mut out);
        let f = basis.features_per_action();
        assert!(out.iter().enumerate().all(|(i, v)| (a * f..(a + 1) * f).contains(&i) || *v == 0.0));
        // q_values and dot agree with θᵀφ.
        let theta: Vec<f64> = (0..out.len()).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut q = [0.0; 3];
        basis.q_values(&s, &theta, &mut q);
        let direct: f64 = out.iter().zip(&theta).map(|(p, t)| p * t).sum();
        assert!((q[a] - direct).abs() < 1e-12 && (basis.dot(&s, a, &theta) - direct).abs() < 1e-12);
        out[a * f..(a + 1) * f].to_vec()
    };
    // Fourier order 1: c ∈ {0,1}², the last coordinate fastest.
    let f = phi(FeatureKind::Fourier { order: 1 }, 2);
    let pi = std::f64::consts::PI;
    let expected = [1.0, (pi * x[1]).cos(), (pi * x[0]).cos(), (pi * (x[0] + x[1])).cos()];
    assert!(f.iter().zip(expected).all(|(a, b)| (a - b).abs() < 1e-15), "{f:?}");
    // RBF 3 per axis: centres {0, 0.5, 1}², width 0.5, then the constant.
    let f = phi(FeatureKind::Rbf { per_axis: 3 }, 0);
    let g = |c0: f64, c1: f64| (-((x[0] - c0).powi(2) + (x[1] - c1).powi(2)) / (2.0 * 0.25)).exp();
    assert_eq!(f.len(), 10);
    assert!((f[5] - g(0.5, 1.0)).abs() < 1e-15 && f[9] == 1.0);
    // Tiles: one active tile per tiling, then the constant.
    let f = phi(FeatureKind::Tiles { tilings: 4, tiles: 2 }, 1);
    assert_eq!((f.len(), f.iter().sum::<f64>()), (4 * 9 + 1, 5.0));
    // Tiling 0 (no shift): x = (0.25, 0.75) lies in tile (0, 1) of 3 × 3 cells.
    assert_eq!(f[1], 1.0);
    // States beyond the bounds are clamped; refused: no actions, zero counts, too many features.
    assert!(TaskBasis::new(FeatureKind::Fourier { order: 1 }, norm(), 0).is_err());
    assert!(TaskBasis::new(FeatureKind::Tiles { tilings: 0, tiles: 3 }, norm(), 2).is_err());
    let wide = Normaliser::new(vec![0.0; 12], vec![1.0; 12]).unwrap();
    let e = TaskBasis::new(FeatureKind::Fourier { order: 3 }, wide, 2).unwrap_err().to_string();
    assert!(e.contains("basis.kind") && e.contains("100000"), "{e}");
    assert!(Normaliser::new(vec![1.0], vec![1.0]).is_err() && Normaliser::new(vec![f64::NAN], vec![1.0]).is_err());
}

#[test]
fn sampled_bounds_cover_the_samples_between_their_quantiles() {
    use activepi::learning::features::Normaliser;
    let states: Vec<Vec<f64>> = (0..101).map(|i| vec![i as f64, 3.0]).collect();
    let refs: Vec<&[f64]> = states.iter().map(|s| s.as_slice()).collect();
    let n = Normaliser::from_samples(&refs, 0.01).unwrap();
    // The 1 % and 99 % quantiles (1 and 99), widened by 1 % of their range; a constant coordinate ±1.
    assert!((n.lo()[0] - (1.0 - 0.98)).abs() < 1e-12 && (n.hi()[0] - (99.0 + 0.98)).abs() < 1e-12);
    assert_eq!((n.lo()[1], n.hi()[1]), (2.0, 4.0));
    assert!(Normaliser::from_samples(&refs[..1], 0.0).is_err());
    assert!(Normaliser::from_samples(&refs, 0.5).is_err());
}
