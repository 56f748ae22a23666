//! The inverted pendulum of Lagoudakis & Parr (2003, §9.1; docs/pendulum.md): a pole on a cart,
//! balanced by pushing the cart left, not at all, or right.
//!
//! State (θ, θ̇): the pole's angle from upright and its angular velocity. Actions 0, 1, 2 push with
//! −50, 0 and +50 N, plus noise uniform in ±10 N. The pole (m = 2 kg, length 2l with l = 0.5 m)
//! stands on a cart of M = 8 kg, and
//! `θ̈ = (g sin θ − α m l θ̇² sin(2θ)/2 − α cos θ u) / (4l/3 − α m l cos² θ)`, α = 1/(m + M).
//! A decision holds the force for 0.1 s, integrated by one classical Runge–Kutta step \[choice\].
//! The pole has fallen, and the episode terminates with reward −1, once |θ| > π/2; every other step
//! gives 0. Episodes start at θ and θ̇ uniform in ±[`START_SPREAD`] \[choice\].

use rand::Rng;

use crate::learning::environment::{Environment, State, Step};
use crate::learning::rng::{episode_stream, Stream};

/// g, m/s².
pub const GRAVITY: f64 = 9.8;
/// The pole's mass m, kg.
pub const POLE_MASS: f64 = 2.0;
/// The cart's mass M, kg.
pub const CART_MASS: f64 = 8.0;
/// Half the pole's length l, m.
pub const HALF_LENGTH: f64 = 0.5;
/// The forces of the three actions, N.
pub const FORCES: [f64; 3] = [-50.0, 0.0, 50.0];
/// The noise added to every force: uniform in ± this, N.
pub const FORCE_NOISE: f64 = 10.0;
/// The duration of one decision step, s.
pub const DT: f64 = 0.1;
/// A start state has θ and θ̇ uniform in ± this (rad, rad/s) \[choice\].
pub const START_SPREAD: f64 = 0.1;
/// The pole has fallen once |θ| exceeds this.
pub const FALLEN: f64 = std::f64::consts::FRAC_PI_2;

/// (θ, θ̇).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoleState(pub [f64; 2]);

impl State for PoleState {
    type Key = [u64; 2];
    fn key(&self) -> [u64; 2] {
        self.0.map(f64::to_bits)
    }
}

impl AsRef<[f64]> for PoleState {
    fn as_ref(&self) -> &[f64] {
        &self.0
    }
}

/// (θ̇, θ̈) at `s` under force `u`.
fn derivative(s: [f64; 2], u: f64) -> [f64; 2] {
    let (theta, omega) = (s[0], s[1]);
    let alpha = 1.0 / (POLE_MASS + CART_MASS);
    let (sin, cos) = theta.sin_cos();
    let num =
        GRAVITY * sin - alpha * POLE_MASS * HALF_LENGTH * omega * omega * (2.0 * theta).sin() / 2.0 - alpha * cos * u;
    let den = 4.0 * HALF_LENGTH / 3.0 - alpha * POLE_MASS * HALF_LENGTH * cos * cos;
    [omega, num / den]
}

/// The state `DT` after `s` under the constant force `u`: one Runge–Kutta step.
pub fn advance(s: [f64; 2], u: f64) -> [f64; 2] {
    let at = |k: [f64; 2], h: f64| [s[0] + h * k[0], s[1] + h * k[1]];
    let k1 = derivative(s, u);
    let k2 = derivative(at(k1, DT / 2.0), u);
    let k3 = derivative(at(k2, DT / 2.0), u);
    let k4 = derivative(at(k3, DT), u);
    [0, 1].map(|i| s[i] + DT / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// The pendulum, with its own random stream (start states and force noise).
#[derive(Clone, Debug)]
pub struct InvertedPendulum {
    state: [f64; 2],
    rng: Stream,
}

impl Default for InvertedPendulum {
    fn default() -> Self {
        InvertedPendulum { state: [0.0; 2], rng: episode_stream(0) }
    }
}

impl Environment for InvertedPendulum {
    type State = PoleState;

    fn num_actions(&self) -> usize {
        FORCES.len()
    }

    fn reset(&mut self, seed: u64, _observe_rewards: bool) -> PoleState {
        self.rng = episode_stream(seed);
        self.state = [0, 1].map(|_| self.rng.random_range(-START_SPREAD..=START_SPREAD));
        PoleState(self.state)
    }

    fn step(&mut self, action: usize) -> Step<PoleState> {
        let u = FORCES[action] + self.rng.random_range(-FORCE_NOISE..=FORCE_NOISE);
        self.state = advance(self.state, u);
        let fallen = self.state[0].abs() > FALLEN;
        Step { state: PoleState(self.state), reward: if fallen { -1.0 } else { 0.0 }, terminated: fallen }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn upright_and_still_is_an_equilibrium_and_a_tilt_grows_towards_its_side() {
        assert_eq!(advance([0.0, 0.0], 0.0), [0.0, 0.0]);
        let tilted = advance([0.05, 0.0], 0.0);
        assert!(tilted[0] > 0.05 && tilted[1] > 0.0, "{tilted:?}");
        // Pushing the cart right (u > 0) swings the pole left: θ̈ falls with u.
        assert!(advance([0.0, 0.0], 50.0)[1] < 0.0 && advance([0.0, 0.0], -50.0)[1] > 0.0);
        // One RK4 step against a fine Euler integration of the same 0.1 s.
        let mut s = [0.3, -0.5];
        for _ in 0..100_000 {
            let d = derivative(s, 20.0);
            s = [s[0] + 1e-6 * d[0], s[1] + 1e-6 * d[1]];
        }
        let rk = advance([0.3, -0.5], 20.0);
        assert!((rk[0] - s[0]).abs() < 1e-4 && (rk[1] - s[1]).abs() < 1e-3, "{rk:?} {s:?}");
    }

    #[test]
    fn random_pushes_drop_the_pole_within_a_few_steps_with_reward_minus_one() {
        let mut env = InvertedPendulum::default();
        let mut rng = episode_stream(99);
        let lengths: Vec<usize> = (0..500)
            .map(|e| {
                env.reset(e, true);
                (1..)
                    .find(|_| {
                        let step = env.step(rng.random_range(0..3));
                        assert_eq!(step.reward, if step.terminated { -1.0 } else { 0.0 });
                        step.terminated
                    })
                    .unwrap()
            })
            .collect();
        let mean = lengths.iter().sum::<usize>() as f64 / lengths.len() as f64;
        // Lagoudakis & Parr report about 6 steps for random episodes.
        assert!((4.0..10.0).contains(&mean), "mean random episode: {mean} steps");
    }
}
