//! The conservative bound behind exact detachment (issue 10): when ball and pin provably cannot
//! touch the arm, nor each other, in the collision passes left, no contact joint ever joins them,
//! ODE solves the arm's island alone in every one of those sub-steps, and ball and pin can leave
//! the dynamics without changing a bit of the arm.
//!
//! The argument:
//! 1. The arm lies inside its reach cylinder ([`ArmReach`]): around joint 1's vertical axis,
//!    radius l1 + l2 + [`ARM_SLACK`], heights arm.height ± (the thicker link's radius +
//!    [`ARM_SLACK`]). A link's capsule spans its length from its joint, so an ideal hinge chain
//!    stays inside with no slack at all; the slack covers the soft hinges' error, and the scene
//!    checks the arm against the cylinder before every collision pass it runs detached.
//! 2. A body that touches nothing but the ground gains no energy but what the solver's
//!    penetration correction gives it: its kinetic energy (linear and rotational) plus potential
//!    energy m·g·z stays at most (1 + [`ENERGY_MARGIN`]) times its kinetic energy now plus
//!    m·g·(z + [`SINK`]) (a body sinks into the ground before a pass finds the contact, and is
//!    pushed back out; tests/batting_detach.rs measures the gains on simulated episodes against
//!    this allowance).
//! 3. No body's centre sinks below the ground plane z = 0, so its potential energy is ≥ 0: its
//!    centre moves at most √(2E/m) per second and rises at most to E/(m·g).
//! 4. n more steps of dt move a centre at most n·dt·√(2E/m) (ODE moves it by dt times its new
//!    velocity each step), and every point of the body lies within its extent (radius,
//!    half-diagonal) of its centre.
//!
//! By induction over the passes: while the reachable sets of (3, 4) meet neither each other nor
//! the cylinder, no contact joins ball, pin and arm, so (2) holds for each and the sets still bound
//! the bodies at the next pass.

use nalgebra::{Matrix3, Vector3};

use super::scene_config::SceneConfig;
use super::sim::BodyState;

/// The arm's allowance beyond an ideal hinge chain, m.
pub const ARM_SLACK: f64 = 0.02;

/// The share of its kinetic energy a body touching only the ground may gain through the solver's
/// corrections.
pub const ENERGY_MARGIN: f64 = 0.25;

/// The depth, m, whose potential energy a body touching only the ground may gain on top: how far
/// it can sink before a collision pass finds the contact and the solver pushes it back out.
pub const SINK: f64 = 0.01;

/// The cylinder that holds the arm (point 1 of the module's argument).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmReach {
    /// Radius around joint 1's axis (the vertical line x = y = 0).
    pub radius: f64,
    /// Lowest height.
    pub bottom: f64,
    /// Highest height.
    pub top: f64,
}

impl ArmReach {
    /// The reach cylinder of `config`'s arm.
    pub fn new(config: &SceneConfig) -> Self {
        let (l1, l2) = (&config.link1, &config.link2);
        let half = l1.radius.max(l2.radius) + ARM_SLACK;
        ArmReach { radius: l1.length + l2.length + ARM_SLACK, bottom: config.arm.height - half, top: config.arm.height + half }
    }

    /// Whether the capsule of `radius` around the segment from `a` to `b` lies inside: both ends
    /// inside the cylinder shrunk by `radius` (it is convex).
    pub fn holds_capsule(&self, a: Vector3<f64>, b: Vector3<f64>, radius: f64) -> bool {
        [a, b].iter().all(|p| {
            p.xy().norm() <= self.radius - radius && p.z >= self.bottom + radius && p.z <= self.top - radius
        })
    }
}

/// Where a free body can be over the passes left (points 2–4 of the module's argument).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyReach {
    /// Its centre now.
    pub centre: Vector3<f64>,
    /// The distance of its farthest point from its centre.
    pub extent: f64,
    /// Its mass.
    pub mass: f64,
    /// The bound on the energy it can have, allowances included.
    pub energy: f64,
    /// Gravity's magnitude (downward).
    pub g: f64,
}

impl BodyReach {
    /// The reach of a body of `mass` and body-frame `inertia` in `state`, whose points lie within
    /// `extent` of its centre, under gravity `gravity` along z. `None` when the bound does not
    /// apply: gravity not downward, or the centre below the ground.
    pub fn new(state: &BodyState, mass: f64, inertia: &Matrix3<f64>, extent: f64, gravity: f64) -> Option<Self> {
        let g = -gravity;
        if !(g > 0.0 && state.position.z >= 0.0) {
            return None;
        }
        let r = &state.rotation;
        let rot = Matrix3::new(r[0], r[1], r[2], r[4], r[5], r[6], r[8], r[9], r[10]);
        let w = rot.transpose() * state.angular_velocity;
        let kinetic = 0.5 * mass * state.linear_velocity.norm_squared() + 0.5 * w.dot(&(inertia * w));
        let energy = kinetic * (1.0 + ENERGY_MARGIN) + mass * g * (state.position.z + SINK);
        energy.is_finite().then_some(BodyReach { centre: state.position, extent, mass, energy, g })
    }

    /// The same body when it may exchange energy with `other` (the pair's energies pooled).
    pub fn pooled_with(&self, other: &BodyReach) -> BodyReach {
        BodyReach { energy: self.energy + other.energy, ..*self }
    }

    /// The bound on its centre's speed, m/s: all of its energy kinetic.
    pub fn speed(&self) -> f64 {
        (2.0 * self.energy / self.mass).sqrt()
    }

    /// The bound on the height of its highest point: all of its energy potential.
    pub fn highest(&self) -> f64 {
        self.energy / (self.mass * self.g) + self.extent
    }

    /// How far from its centre now any point of the body can be after `time` seconds.
    fn radius(&self, time: f64) -> f64 {
        self.speed() * time + self.extent
    }

    /// Whether the body cannot touch the arm's cylinder within `time` seconds: it stays outside
    /// its radius, below its bottom, or above its top.
    pub fn clear_of_arm(&self, arm: &ArmReach, time: f64) -> bool {
        let reach = self.radius(time);
        self.centre.xy().norm() - reach > arm.radius || self.highest() < arm.bottom || self.centre.z - reach > arm.top
    }

    /// Whether the two bodies cannot touch within `time` seconds: their reachable balls stay
    /// apart, or one stays below the other's lowest possible point.
    pub fn clear_of(&self, other: &BodyReach, time: f64) -> bool {
        let (ra, rb) = (self.radius(time), other.radius(time));
        (self.centre - other.centre).norm() > ra + rb
            || self.highest() < other.centre.z - rb
            || other.highest() < self.centre.z - ra
    }
}

/// Whether ball and pin can leave the dynamics for the next `time` seconds: neither can touch the
/// arm's cylinder, either each on its own energy while they cannot touch each other, or on their
/// pooled energy.
pub fn detachable(ball: &BodyReach, pin: &BodyReach, arm: &ArmReach, time: f64) -> bool {
    let clear = |b: &BodyReach, p: &BodyReach| b.clear_of_arm(arm, time) && p.clear_of_arm(arm, time);
    (ball.clear_of(pin, time) && clear(ball, pin)) || clear(&ball.pooled_with(pin), &pin.pooled_with(ball))
}
