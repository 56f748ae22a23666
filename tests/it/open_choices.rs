//! The open choices that are code rather than a configuration value, made variable for the
//! screen of docs/batting-study-archive.md §8: the argmax tie rule, ψ̂'s grouping, torque noise per
//! sub-step and ODE's iterative stepper. Each default keeps the literal paper's numbers; each
//! alternative does what its documentation says.

use std::sync::Arc;

use activepi::environments::batting::{replay, Batting, BattingState, Noise, PreHit};
use activepi::environments::chain_walk::{ChainBasis, ChainState};
use activepi::experiments::batting::fig6::{initial_policy, Fig6Config};
use activepi::learning::basis::Basis;
use activepi::learning::dataset::{Dataset, Episode};
use activepi::learning::policy::{LinearQ, Policy, Ties};
use activepi::learning::psi::{expected_features, Pooling, PsiHat};
use activepi::physics::scene_config::{SceneConfig, SceneError};

#[test]
fn the_initial_batting_policy_prefers_a1_under_the_default_tie_rule_and_is_uniform_when_ties_split() {
    let basis: Arc<dyn Basis<BattingState>> = Arc::new(Fig6Config::default().basis.basis().unwrap());
    let s = BattingState([0.7, 0.0, 0.1, 0.0]);
    let mut p = [0.0; 2];
    initial_policy(&basis, 0.5, Ties::Lowest).probs(&s, &mut p);
    assert_eq!(p, [0.75, 0.25]);
    initial_policy(&basis, 0.5, Ties::Split).probs(&s, &mut p);
    assert_eq!(p, [0.5, 0.5]);
    // Without a tie the two rules agree.
    let mut theta = vec![0.0; basis.len()];
    theta[basis.len() - 1] = 1.0; // a2's constant
    let q = LinearQ { theta, basis: Arc::clone(&basis) };
    for ties in [Ties::Lowest, Ties::Split] {
        Policy::EpsilonGreedy { greedy: ties.greedy(q.clone()), epsilon: 0.2, num_actions: 2 }.probs(&s, &mut p);
        assert!((p[0] - 0.1).abs() < 1e-15 && (p[1] - 0.9).abs() < 1e-15, "{ties:?}: {p:?}");
    }
}

#[test]
fn unpooled_psi_takes_each_transition_from_its_own_successor() {
    let basis = ChainBasis::paper();
    let pi: Policy<ChainState> = Policy::Uniform { num_actions: 2 };
    // Two transitions from (state 3, action 0) to different successors, then one more step.
    let episode = |next: usize| Episode {
        states: vec![ChainState(3), ChainState(next), ChainState(next)],
        actions: vec![0, 1],
        rewards: Some(vec![0.0, 0.0]),
        terminated: false,
    };
    let data = Dataset { episodes: vec![episode(2), episode(4)], behaviour: pi.clone() };
    let gamma = 0.9;
    let pooled = PsiHat::pool(&basis, gamma, &pi, &[&data], Pooling::Exact).design_matrix(&data);
    let unpooled = PsiHat::pool(&basis, gamma, &pi, &[&data], Pooling::None).design_matrix(&data);
    let b = basis.len();
    let own = |s: usize, a: usize, next: usize| {
        let (mut phi, mut e) = (vec![0.0; b], vec![0.0; b]);
        basis.features(&ChainState(s), a, &mut phi);
        expected_features(&basis, &pi, &ChainState(next), &mut e);
        phi.iter().zip(&e).map(|(f, x)| f - gamma * x).collect::<Vec<f64>>()
    };
    // Pooled: both rows of (3, 0) are the same average; unpooled: each is its own.
    assert_eq!(pooled.row(0), pooled.row(2));
    assert_ne!(unpooled.row(0), unpooled.row(2));
    for (row, next) in [(0, 2), (2, 4)] {
        let expected = own(3, 0, next);
        assert!(unpooled.row(row).iter().zip(&expected).all(|(a, e)| (a - e).abs() < 1e-15), "row {row}");
    }
    // A transition whose (s, a) occurs once has one row either way.
    assert_eq!(pooled.row(1), unpooled.row(1));
}

fn carry(config: &SceneConfig, noise: &Noise) -> (f64, Vec<[f64; 2]>) {
    let r = replay(config, &[1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0], noise).unwrap();
    (r.carry, r.steps.iter().map(|s| s.torques).collect())
}

#[test]
fn noise_per_substep_draws_a_new_delta_at_every_substep_and_is_the_held_noise_when_it_is_zero() {
    let held = SceneConfig::default();
    let mut per_substep = SceneConfig::default();
    per_substep.set("noise.per_substep", "1").unwrap();
    let (held_carry, held_torques) = carry(&held, &Noise::Seed(3));
    let (fresh_carry, fresh_torques) = carry(&per_substep, &Noise::Seed(3));
    assert!(held_carry.is_finite() && fresh_carry.is_finite());
    assert_ne!(held_carry, fresh_carry);
    // The first sub-step's δ is the held δ; the decision's mean torque is not.
    assert_ne!(held_torques[0], fresh_torques[0]);
    let (mut a, mut b) = (held.clone(), per_substep.clone());
    a.set("noise.std", "0").unwrap();
    b.set("noise.std", "0").unwrap();
    assert_eq!(carry(&a, &Noise::Seed(3)).0.to_bits(), carry(&b, &Noise::Seed(3)).0.to_bits());
    let err = replay(&per_substep, &[0], &Noise::Given(vec![[0.1, 0.2]])).unwrap_err();
    assert!(matches!(&err, SceneError::OutOfRange { key, .. } if key == "noise.per_substep"), "{err}");
    assert!(per_substep.clone().set("noise.per_substep", "2").is_err());
}

#[test]
fn the_iterative_stepper_is_another_physics_and_the_exact_one_is_the_default() {
    let exact = SceneConfig::default();
    assert_eq!(exact.step.quick_iterations, 0);
    let mut quick = SceneConfig::default();
    quick.set("step.quick_iterations", "20").unwrap();
    let (a, _) = carry(&exact, &Noise::Zero);
    let (b, _) = carry(&quick, &Noise::Zero);
    assert!((a - 6.6798).abs() < 5e-5, "the exact stepper's best swing carries {a}");
    assert!(b.is_finite() && b != a, "quick step {b} vs exact {a}");
    // ODE's quick step draws from a process-wide generator: the same episode must still give the
    // same bits again, and on parallel threads.
    let again: Vec<u64> = std::thread::scope(|scope| {
        let runs: Vec<_> = (0..4).map(|_| scope.spawn(|| carry(&quick, &Noise::Seed(1)).0.to_bits())).collect();
        runs.into_iter().map(|r| r.join().unwrap()).collect()
    });
    let first = carry(&quick, &Noise::Seed(1)).0.to_bits();
    assert!(again.iter().all(|&c| c == first), "{again:?} vs {first}");
    assert!(quick.clone().set("step.quick_iterations", "-1").is_err());
    // No pre-hit track under the quick step: its islands share ODE's generator.
    assert_eq!(Batting::new(quick).unwrap().pre_hit(), PreHit::Simulated);
    assert_eq!(Batting::new(exact).unwrap().pre_hit(), PreHit::Tabulated);
}
