//! Facts about the canonical batting scene (SPEC §3.1 "What this scene does").

use std::f64::consts::FRAC_PI_4;

use activepi::environments::batting::{replay, Batting, Noise, Replay};
use activepi::learning::environment::Environment;
use activepi::physics::scene_config::SceneConfig;

/// Replays paper actions (1 = a1, 2 = a2) with zero noise on the default scene.
fn zero_noise(paper_actions: &[usize]) -> Replay {
    let actions: Vec<usize> = paper_actions.iter().map(|a| a - 1).collect();
    replay(&SceneConfig::default(), &actions, &Noise::Zero).unwrap()
}

#[test]
fn initial_state_reads_back_as_pi_over_4_and_rest() {
    let mut env = Batting::new(SceneConfig::default()).unwrap();
    let s = env.reset(7, true);
    assert!((s.0[0] - FRAC_PI_4).abs() < 1e-12, "phi1 = {}", s.0[0]);
    assert!(s.0[1].abs() < 1e-12 && s.0[2].abs() < 1e-12 && s.0[3].abs() < 1e-12, "{:?}", s.0);
}

#[test]
fn a2_four_times_then_a1_hits_at_step_4_and_carries_2_7_m() {
    let r = zero_noise(&[2, 2, 2, 2, 1, 1, 1, 1, 1, 1, 1, 1]);
    eprintln!("hit {:?} carry {} landing {:?}", r.hit, r.carry, r.landing);
    assert_eq!(r.hit.expect("a hit").decision_step, 4);
    assert!((r.carry - 2.7).abs() < 0.1, "carry {}", r.carry);
}

#[test]
fn a2_twelve_times_hits_at_step_5_and_carries_about_1_2_m() {
    let r = zero_noise(&[2; 12]);
    eprintln!("hit {:?} carry {} landing {:?}", r.hit, r.carry, r.landing);
    assert_eq!(r.hit.expect("a hit").decision_step, 5);
    assert!((r.carry - 1.2).abs() < 0.1, "carry {}", r.carry);
}

#[test]
fn always_a1_never_touches_the_ball() {
    let r = zero_noise(&[1; 12]);
    assert_eq!(r.hit, None);
    assert_eq!(r.carry, 0.0);
    assert!(r.steps.iter().all(|s| s.reward == 0.0));
    let min_phi1 = r.steps.iter().map(|s| s.next_state.0[0]).fold(f64::INFINITY, f64::min);
    eprintln!("min phi1 {min_phi1}");
}
