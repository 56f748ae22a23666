//! The conservative bound behind exact detachment: when ball and pin provably cannot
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
//!    pushed back out; tests/it/batting_detach.rs measures the gains on simulated episodes against
//!    this allowance).
//!    A body sunk into the ground now is credited with the height it is pushed back to: its
//!    potential energy counts its centre at least at its resting height (where, in its present
//!    orientation, it would just touch the ground).
//! 3. No body's centre sinks below the ground plane z = 0, so its potential energy is ≥ 0: its
//!    centre moves at most √(2E/m) per second and rises at most to E/(m·g).
//! 4. n more steps of dt move a centre at most n·dt·√(2E/m) (ODE moves it by dt times its new
//!    velocity each step), and every point of the body lies within its extent (radius,
//!    half-diagonal) of its centre.
//!
//! 5. For good ([`BallMotion`], [`detachable_for_good`]): a ball touching nothing but the ground
//!    keeps each horizontal velocity component between its value now and its rolling value, and
//!    its vertical energy bounds its height; a ball outside the cylinder that cannot move towards
//!    its axis (or that stays below it), and that moves away from the pin faster than the pin can
//!    move at all (while the pin stays below the arm), never touches either.
//!
//! By induction over the passes: while the reachable sets of (3–5) meet neither each other nor
//! the cylinder, no contact joins ball, pin and arm, so (2) and (5) hold for each and the sets
//! still bound the bodies at the next pass. Ball and pin may touch each other when both stay
//! clear of the cylinder on their pooled energy.

use nalgebra::{Matrix3, Vector2, Vector3};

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
        ArmReach {
            radius: l1.length + l2.length + ARM_SLACK,
            bottom: config.arm.height - half,
            top: config.arm.height + half,
        }
    }

    /// Whether the sphere of `radius` around `centre` lies wholly outside: beyond the radius,
    /// below the bottom or above the top.
    pub fn clear_of_sphere(&self, centre: Vector3<f64>, radius: f64) -> bool {
        centre.xy().norm() - radius > self.radius || centre.z + radius < self.bottom || centre.z - radius > self.top
    }

    /// Whether the capsule of `radius` around the segment from `a` to `b` lies inside: both ends
    /// inside the cylinder shrunk by `radius` (it is convex).
    pub fn holds_capsule(&self, a: Vector3<f64>, b: Vector3<f64>, radius: f64) -> bool {
        [a, b]
            .iter()
            .all(|p| p.xy().norm() <= self.radius - radius && p.z >= self.bottom + radius && p.z <= self.top - radius)
    }
}

/// Where a free body can be over the passes left (points 2–4 of the module's argument).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyReach {
    /// Its centre now.
    pub centre: Vector3<f64>,
    /// The distance of its farthest point from its centre.
    pub extent: f64,
    /// Its resting height now (point 2 of the module's argument).
    pub rest: f64,
    /// Its mass.
    pub mass: f64,
    /// The bound on the energy it can have, allowances included.
    pub energy: f64,
    /// Gravity's magnitude (downward).
    pub g: f64,
}

impl BodyReach {
    /// The reach of a body of `mass` and body-frame `inertia` in `state`, whose points lie within
    /// `extent` of its centre and whose resting height is `rest`, under gravity `gravity` along z.
    /// `None` when the bound does not apply: gravity not downward, or the centre below the ground.
    pub fn new(
        state: &BodyState,
        mass: f64,
        inertia: &Matrix3<f64>,
        extent: f64,
        rest: f64,
        gravity: f64,
    ) -> Option<Self> {
        let g = -gravity;
        if !(g > 0.0 && state.position.z >= 0.0) {
            return None;
        }
        let r = &state.rotation;
        let rot = Matrix3::new(r[0], r[1], r[2], r[4], r[5], r[6], r[8], r[9], r[10]);
        let w = rot.transpose() * state.angular_velocity;
        let kinetic = 0.5 * mass * state.linear_velocity.norm_squared() + 0.5 * w.dot(&(inertia * w));
        let energy = kinetic * (1.0 + ENERGY_MARGIN) + mass * g * (state.position.z.max(rest) + SINK);
        energy.is_finite().then_some(BodyReach { centre: state.position, extent, rest, mass, energy, g })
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

/// The horizontal velocities a ball (a sphere) can have while nothing but the ground touches it,
/// and so the directions it can move in. The ground's normal force passes through the
/// centre and its friction acts at the contact point, so the ball's horizontal angular momentum
/// about the point under its centre is conserved (in flight too); each friction direction (x and
/// y: ODE's plane space of the normal ±z) drives the slip along it monotonically to zero, so each
/// horizontal velocity component stays between its value now and its value when rolling.
/// [`BallMotion::VELOCITY_SLACK`] covers rounding and the contact point's depth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BallMotion {
    /// The centre now.
    pub centre: Vector3<f64>,
    /// The radius.
    pub radius: f64,
    /// The horizontal velocity now.
    pub velocity: Vector2<f64>,
    /// The horizontal velocity once rolling without slip.
    pub rolling: Vector2<f64>,
    /// The vertical velocity now.
    pub vertical_velocity: f64,
    /// The bound on the height of its highest point from its vertical energy alone (point 2 of
    /// the module's argument for ½·m·v_z² + m·g·z: friction is horizontal, rotation does not
    /// couple to it).
    pub highest: f64,
}

impl BallMotion {
    /// The slack on every velocity component, m/s: a part of the larger speed plus a constant.
    pub const VELOCITY_SLACK: (f64, f64) = (0.02, 0.05);

    /// The motion of a ball of `mass`, `radius` (its resting height) and moment of inertia
    /// `inertia` (about any axis through its centre) in `state` under gravity `gravity` along z
    /// (`None` unless downward).
    pub fn new(state: &BodyState, mass: f64, inertia: f64, radius: f64, gravity: f64) -> Option<Self> {
        let g = -gravity;
        if !(g > 0.0 && state.position.z >= 0.0) {
            return None;
        }
        let (v, w) = (state.linear_velocity, state.angular_velocity);
        // Horizontal angular momentum about the point under the centre: I·ω + m·(r ẑ) × v.
        let momentum = inertia * w.xy() + mass * radius * Vector2::new(-v.y, v.x);
        // Rolling: ω_h = (ẑ × v)/r, so the momentum is (I/r + m·r)·(ẑ × v).
        let zv = momentum / (inertia / radius + mass * radius);
        let vertical =
            0.5 * mass * v.z * v.z * (1.0 + ENERGY_MARGIN) + mass * g * (state.position.z.max(radius) + SINK);
        let motion = BallMotion {
            centre: state.position,
            radius,
            velocity: v.xy(),
            rolling: Vector2::new(zv.y, -zv.x),
            vertical_velocity: v.z,
            highest: vertical / (mass * g) + radius,
        };
        [motion.rolling.x, motion.rolling.y, motion.highest].iter().all(|x| x.is_finite()).then_some(motion)
    }

    /// The slack on each velocity component.
    pub fn slack(&self) -> f64 {
        let (share, floor) = Self::VELOCITY_SLACK;
        share * self.velocity.norm().max(self.rolling.norm()) + floor
    }

    /// The least velocity along the horizontal unit vector `u` that the ball can have: over the
    /// box the components span, less the slack in each.
    pub fn least_speed_along(&self, u: Vector2<f64>) -> f64 {
        let least = |a: f64, b: f64, d: f64| (a * d).min(b * d) - self.slack() * d.abs();
        least(self.velocity.x, self.rolling.x, u.x) + least(self.velocity.y, self.rolling.y, u.y)
    }

    /// Whether the ball can never touch the arm's cylinder: it stays below its bottom, or it is
    /// outside its radius and cannot move towards its axis.
    pub fn leaves_arm(&self, arm: &ArmReach) -> bool {
        let p = self.centre.xy();
        self.highest < arm.bottom
            || (p.norm() - self.radius > arm.radius && self.least_speed_along(p.normalize()) >= 0.0)
    }

    /// Whether the ball can never touch the pin of reach `pin`: it is apart from it and moves away
    /// from it horizontally at least as fast as the pin can move at all.
    pub fn leaves(&self, pin: &BodyReach) -> bool {
        let d = self.centre.xy() - pin.centre.xy();
        d.norm() > self.radius + pin.extent && self.least_speed_along(d.normalize()) >= pin.speed()
    }
}

/// Whether ball and pin can leave the dynamics for good: the ball can never touch the arm nor the
/// pin, and the pin never rises to the arm's bottom.
pub fn detachable_for_good(ball: &BallMotion, pin: &BodyReach, arm: &ArmReach) -> bool {
    pin.highest() < arm.bottom && ball.leaves_arm(arm) && ball.leaves(pin)
}
