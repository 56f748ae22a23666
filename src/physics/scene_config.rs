//! The parameters of the canonical ball-batting scene (docs/batting-scene.md §3, §3.1), their defaults (its table), validation, and dotted-key access for sweeps and `--set`.
//!
//! Every numeric field of the serialised struct is one dotted key (`link1.mass`, `ball.distance`,
//! `contact.arm_ball.bounce`, …; [`SceneConfig::keys`] derives them), and each has its allowed range. [`SceneConfig::validate`]
//! checks every value and the relations between them before anything reaches ODE, which aborts
//! the process on bad input (docs/choices.md §4).

use std::f64::consts::{FRAC_PI_4, PI};
use std::fmt;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::sim::MAX_CONTACTS_PER_PAIR;
use crate::keys;

/// A scene parameter that cannot be used.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum SceneError {
    /// A value outside its allowed range (NaN and infinities are always outside).
    #[error("scene parameter {key} = {value:?} is out of range: allowed {allowed}")]
    OutOfRange {
        /// The dotted key.
        key: String,
        /// The value given.
        value: f64,
        /// The allowed range.
        allowed: String,
    },
    /// A value that does not parse as the parameter's type.
    #[error("scene parameter {key} = {value:?} is not a valid value: allowed {allowed}")]
    Unparsable {
        /// The dotted key.
        key: String,
        /// The text given.
        value: String,
        /// The allowed range.
        allowed: String,
    },
    /// A key that names no parameter.
    #[error("unknown scene parameter {key:?}; valid keys: {valid}")]
    UnknownKey {
        /// The key as given.
        key: String,
        /// Every valid key, comma-separated.
        valid: String,
    },
    /// A field of the scene that has no allowed range yet (a programming error: every field
    /// needs one in `SceneConfig::allowed`).
    #[error("scene parameter {key} has no allowed range; give it one in SceneConfig::allowed")]
    NoRange {
        /// The dotted key.
        key: String,
    },
    /// An action that is neither a1 (0) nor a2 (1).
    #[error("batting action {action} at decision step {step} is not 0 (a1) or 1 (a2)")]
    Action {
        /// The 1-based decision step.
        step: usize,
        /// The action given.
        action: usize,
    },
    /// Torque noise that is not finite.
    #[error("torque noise {value:?} at decision step {step} is not finite")]
    Noise {
        /// The 1-based decision step.
        step: usize,
        /// The noise (δ1, δ2) given.
        value: [f64; 2],
    },
    /// Fewer noise pairs than actions.
    #[error("{given} noise pairs given for {actions} actions (allowed: at least one (δ1, δ2) pair per action)")]
    MissingNoise {
        /// Actions to replay.
        actions: usize,
        /// Noise pairs given.
        given: usize,
    },
    /// The simulation diverged (a body non-finite or beyond bounds no swing reaches) during a
    /// decision step: the scene's values, though each in range, do not make a stable simulation.
    #[error("the simulation diverged during decision step {step} (a body left the bounds of a swing of metres and seconds); choose less extreme scene values")]
    Diverged {
        /// The 1-based decision step.
        step: usize,
    },
    /// A decision step before the episode was reset.
    #[error("a batting step before Batting::reset started an episode")]
    NotReset,
    /// A ceiling search longer than the search allows.
    #[error("a ceiling search of {steps} steps (allowed: at most {max})")]
    CeilingSteps {
        /// Steps asked for.
        steps: usize,
        /// The most steps a search takes.
        max: usize,
    },
    /// Two bodies that overlap at the initial pose (`keys`: the values that place them).
    #[error("the {what} overlap at rest ({keys}): {gap} m apart where they need at least {needed} m; move them apart")]
    Overlap {
        /// The two bodies that overlap.
        what: String,
        /// The keys that place them, with their values.
        keys: String,
        /// Their distance at rest, m.
        gap: f64,
        /// The distance they need, m.
        needed: f64,
    },
}

/// World settings (docs/batting-scene.md §3.1 "world").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorldConfig {
    /// Gravity along z, m/s² (−9.8).
    pub gravity: f64,
}

/// Stepping (docs/batting-scene.md §3 and §3.1 "stepper", "after step 12").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StepConfig {
    /// `dWorldStep` step size, s (0.0075).
    pub dt: f64,
    /// Sub-steps each action is held for (10).
    pub hold: u32,
    /// At most this many flight sub-steps after the last decision step (400 = 3 s).
    pub flight_cap: u32,
    /// The stepper: 0 for ODE's exact `dWorldStep` (the default), n > 0 for the iterative
    /// `dWorldQuickStep` with n iterations (docs/batting-scene.md §3.1 "stepper", a choice).
    pub quick_iterations: u32,
}

/// Arm placement (docs/batting-scene.md §3.1 "arm plane") and the initial state (docs/batting-scene.md §3: (π/4, 0, 0, 0)).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArmConfig {
    /// Height of the arm plane and of joint 1's anchor, m (0.35: 5 cm below the ball's centre,
    /// chosen by the calibration rule of docs/batting-scene.md §3.2; the earlier 0.40 passes
    /// through the ball's centre and is the preset `arm-0.40`).
    pub height: f64,
    /// Initial φ1, rad (π/4).
    pub phi1: f64,
    /// Initial φ2, rad (0).
    pub phi2: f64,
}

/// One link: a capsule of total length `length` (docs/batting-scene.md §3.1 "link 1", "link 2").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkConfig {
    /// Total length, m, including both hemispherical caps.
    pub length: f64,
    /// Capsule radius, m.
    pub radius: f64,
    /// Mass, kg.
    pub mass: f64,
}

/// A hinge's stops (docs/batting-scene.md §3.1 "joint 1", "joint 2").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopsConfig {
    /// `dParamLoStop`, rad, in [−π, π].
    pub lo_stop: f64,
    /// `dParamHiStop`, rad, in [lo_stop, π].
    pub hi_stop: f64,
}

/// The pin the ball rests on (docs/batting-scene.md §3.1 "pin").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PinConfig {
    /// Side along x, m (0.05).
    pub width: f64,
    /// Side along y, m (0.05).
    pub depth: f64,
    /// Height, m (0.30).
    pub height: f64,
    /// Mass, kg (7.5).
    pub mass: f64,
}

/// The ball and where ball and pin stand (docs/batting-scene.md §3.1 "ball", "placement").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BallConfig {
    /// Radius, m (0.1).
    pub radius: f64,
    /// Mass, kg (0.1).
    pub mass: f64,
    /// Horizontal distance r of ball and pin from joint 1's axis, m (0.95).
    pub distance: f64,
    /// Bearing β of ball and pin from +x, rad (0.05).
    pub angle: f64,
}

/// Friction and restitution of one kind of contact pair (docs/batting-scene.md §3.1 "surfaces").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceConfig {
    /// Coulomb friction μ ≥ 0.
    pub mu: f64,
    /// Restitution in [0, 1].
    pub bounce: f64,
}

/// Contact handling (docs/batting-scene.md §3.1 "contacts", "surfaces").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ContactConfig {
    /// Contact `soft_cfm` (1e-5).
    pub soft_cfm: f64,
    /// Contact `bounce_vel`, m/s (0.01).
    pub bounce_vel: f64,
    /// At most this many contact points per pair and pass (8).
    pub max_points: u32,
    /// Link 1 or 2 against the ball (μ 0.3, bounce 0.8).
    pub arm_ball: SurfaceConfig,
    /// Ball against pin (μ 0.5, bounce 0).
    pub ball_pin: SurfaceConfig,
    /// Anything against the ground (μ 1.0, bounce 0.1).
    pub ground: SurfaceConfig,
    /// Link 1 or 2 against the pin (μ 0.5, bounce 0).
    pub arm_pin: SurfaceConfig,
}

/// Commanded torques of one action on joints 1 and 2, N·m (docs/batting-scene.md §3 "actions").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorquesConfig {
    /// Torque on joint 1.
    pub torque1: f64,
    /// Torque on joint 2.
    pub torque2: f64,
}

/// The two actions (docs/batting-scene.md §3: a1 = (50, −35), a2 = (−50, 10)).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActionsConfig {
    /// Action a1 (index 0).
    pub a1: TorquesConfig,
    /// Action a2 (index 1).
    pub a2: TorquesConfig,
}

/// Torque noise: actual torque fᵢ + std·δᵢ, δᵢ ~ N(0, 1) (docs/batting-scene.md §3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseConfig {
    /// Standard deviation of the torque noise, N·m (1).
    pub std: f64,
    /// 0: one δ per decision step, held over its `step.hold` sub-steps (the default); 1: a new δ
    /// at every sub-step (docs/batting-scene.md §3, a choice).
    pub per_substep: u32,
}

/// Every parameter of the batting scene; `Default` is the docs/batting-scene.md §3/§3.1 table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SceneConfig {
    /// Gravity (`world.*`).
    pub world: WorldConfig,
    /// Step size, hold and flight cap (`step.*`).
    pub step: StepConfig,
    /// Arm height and initial angles (`arm.*`).
    pub arm: ArmConfig,
    /// Link 1, the upper arm (`link1.*`).
    pub link1: LinkConfig,
    /// Link 2, the forearm (`link2.*`).
    pub link2: LinkConfig,
    /// Joint 1's stops, the shoulder (`joint1.*`).
    pub joint1: StopsConfig,
    /// Joint 2's stops, the elbow (`joint2.*`).
    pub joint2: StopsConfig,
    /// The pin (`pin.*`).
    pub pin: PinConfig,
    /// The ball and its placement (`ball.*`).
    pub ball: BallConfig,
    /// Contact parameters and surfaces (`contact.*`).
    pub contact: ContactConfig,
    /// The two actions' torques (`actions.*`).
    pub actions: ActionsConfig,
    /// Torque noise (`noise.*`).
    pub noise: NoiseConfig,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self { gravity: -9.8 }
    }
}

impl Default for StepConfig {
    fn default() -> Self {
        Self { dt: 0.0075, hold: 10, flight_cap: 400, quick_iterations: 0 }
    }
}

/// The canonical arm-plane height, m (docs/batting-scene.md §3.2).
pub const ARM_HEIGHT: f64 = 0.35;

/// The arm-plane height of the canonical scene before the λ = 0 study, m: through the ball's
/// centre (the preset `arm-0.40`, docs/batting-study-archive.md §3).
pub const EARLIER_ARM_HEIGHT: f64 = 0.40;

impl Default for ArmConfig {
    fn default() -> Self {
        Self { height: ARM_HEIGHT, phi1: FRAC_PI_4, phi2: 0.0 }
    }
}

impl Default for PinConfig {
    fn default() -> Self {
        Self { width: 0.05, depth: 0.05, height: 0.30, mass: 7.5 }
    }
}

impl Default for BallConfig {
    fn default() -> Self {
        Self { radius: 0.1, mass: 0.1, distance: 0.95, angle: 0.05 }
    }
}

impl Default for ContactConfig {
    fn default() -> Self {
        Self {
            soft_cfm: 1e-5,
            bounce_vel: 0.01,
            max_points: 8,
            arm_ball: SurfaceConfig { mu: 0.3, bounce: 0.8 },
            ball_pin: SurfaceConfig { mu: 0.5, bounce: 0.0 },
            ground: SurfaceConfig { mu: 1.0, bounce: 0.1 },
            arm_pin: SurfaceConfig { mu: 0.5, bounce: 0.0 },
        }
    }
}

impl Default for ActionsConfig {
    fn default() -> Self {
        Self {
            a1: TorquesConfig { torque1: 50.0, torque2: -35.0 },
            a2: TorquesConfig { torque1: -50.0, torque2: 10.0 },
        }
    }
}

impl Default for NoiseConfig {
    fn default() -> Self {
        Self { std: 1.0, per_substep: 0 }
    }
}

impl Default for SceneConfig {
    fn default() -> Self {
        Self {
            world: WorldConfig::default(),
            step: StepConfig::default(),
            arm: ArmConfig::default(),
            link1: LinkConfig { length: 0.65, radius: 0.05, mass: 11.5 },
            link2: LinkConfig { length: 0.35, radius: 0.05, mass: 6.2 },
            joint1: StopsConfig { lo_stop: 0.0, hi_stop: FRAC_PI_4 },
            joint2: StopsConfig { lo_stop: -FRAC_PI_4, hi_stop: FRAC_PI_4 },
            pin: PinConfig::default(),
            ball: BallConfig::default(),
            contact: ContactConfig::default(),
            actions: ActionsConfig::default(),
            noise: NoiseConfig::default(),
        }
    }
}

/// The allowed range of one parameter: physically meaningful bounds in SI units, wide enough for
/// every study and narrow enough that ODE never meets a value its own assertions abort on
/// (docs/batting-scene.md §3.1 "ranges").
#[derive(Clone, Copy, Debug)]
enum Allowed {
    /// A finite number in `[lo, hi]`, with its unit for the message.
    Range(f64, f64, &'static str),
    /// An angle in [−π, π].
    Angle,
    /// An integer in `lo..=hi`.
    Count(u32, u32),
}

impl Allowed {
    fn admits(self, x: f64) -> bool {
        match self {
            Allowed::Range(lo, hi, _) => x.is_finite() && (lo..=hi).contains(&x),
            Allowed::Angle => x.is_finite() && (-PI..=PI).contains(&x),
            Allowed::Count(lo, hi) => (f64::from(lo)..=f64::from(hi)).contains(&x),
        }
    }
}

impl fmt::Display for Allowed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Allowed::Range(lo, hi, "") => write!(f, "a number in [{lo}, {hi}]"),
            Allowed::Range(lo, hi, unit) => write!(f, "a number in [{lo}, {hi}] {unit}"),
            Allowed::Angle => write!(f, "an angle in [-pi, pi]"),
            Allowed::Count(lo, hi) => write!(f, "an integer in {lo}..={hi}"),
        }
    }
}

/// Gravity, m/s²: up to ±10 g.
const GRAVITY: Allowed = Allowed::Range(-100.0, 100.0, "m/s^2");
/// Torques, N·m.
const TORQUE: Allowed = Allowed::Range(-1000.0, 1000.0, "N m");
/// Masses, kg.
const MASS: Allowed = Allowed::Range(0.01, 1000.0, "kg");
/// Lengths and heights, m.
const LENGTH: Allowed = Allowed::Range(0.01, 5.0, "m");
/// Radii and the pin's sides, m.
const SIZE: Allowed = Allowed::Range(0.005, 1.0, "m");
/// Friction coefficients.
const FRICTION: Allowed = Allowed::Range(0.0, 100.0, "");
/// Restitution coefficients.
const BOUNCE: Allowed = Allowed::Range(0.0, 1.0, "");

impl SceneConfig {
    /// The allowed range of each dotted key (docs/batting-scene.md §3.1 "validate each"). The keys
    /// themselves come from the serialised struct ([`SceneConfig::keys`]); a field added to the
    /// struct without a range here makes [`SceneConfig::validate`] refuse every scene, the default
    /// one included, so it cannot go unchecked.
    fn allowed(key: &str) -> Option<Allowed> {
        use Allowed::*;
        Some(match key {
            "world.gravity" => GRAVITY,
            "actions.a1.torque1" | "actions.a1.torque2" | "actions.a2.torque1" | "actions.a2.torque2" => TORQUE,
            "step.dt" => Range(1e-4, 0.05, "s"),
            "link1.mass" | "link2.mass" | "pin.mass" | "ball.mass" => MASS,
            "arm.height" | "link1.length" | "link2.length" | "pin.height" => LENGTH,
            "link1.radius" | "link2.radius" | "pin.width" | "pin.depth" | "ball.radius" => SIZE,
            "ball.distance" => Range(0.0, 5.0, "m"),
            "arm.phi1" | "arm.phi2" | "joint1.lo_stop" | "joint1.hi_stop" | "joint2.lo_stop" | "joint2.hi_stop"
            | "ball.angle" => Angle,
            "contact.soft_cfm" => Range(0.0, 1.0, ""),
            "contact.bounce_vel" => Range(0.0, 100.0, "m/s"),
            "contact.arm_ball.mu" | "contact.ball_pin.mu" | "contact.ground.mu" | "contact.arm_pin.mu" => FRICTION,
            "noise.std" => Range(0.0, 100.0, "N m"),
            "contact.arm_ball.bounce"
            | "contact.ball_pin.bounce"
            | "contact.ground.bounce"
            | "contact.arm_pin.bounce" => BOUNCE,
            "step.hold" => Count(1, 10_000),
            "step.flight_cap" => Count(0, 1_000_000),
            "step.quick_iterations" => Count(0, 10_000),
            "noise.per_substep" => Count(0, 1),
            "contact.max_points" => Count(1, MAX_CONTACTS_PER_PAIR as u32),
            _ => return None,
        })
    }

    /// The allowed range `[lo, hi]` of the dotted key `key` (counts and angles included), or `None`
    /// for a key that names no parameter (docs/batting-scene.md §3.1 "ranges").
    pub fn range(key: &str) -> Option<(f64, f64)> {
        Some(match Self::allowed(key)? {
            Allowed::Range(lo, hi, _) => (lo, hi),
            Allowed::Angle => (-PI, PI),
            Allowed::Count(lo, hi) => (f64::from(lo), f64::from(hi)),
        })
    }

    /// Every dotted key: every numeric value of the serialised scene, in document order (sweeps
    /// and `--set` use exactly these).
    pub fn keys() -> Vec<String> {
        keys::numeric_keys(&Self::default())
    }

    /// [`SceneConfig::set`] for a key as a front end takes it: trimmed, and with the `scene.`
    /// prefix a run's `config.toml` gives it allowed (docs/batting-scene.md §3.1 "validate each").
    pub fn set_given(&mut self, key: &str, value: &str) -> Result<(), SceneError> {
        let key = key.trim();
        self.set(key.strip_prefix("scene.").unwrap_or(key), value)
    }

    /// The canonical scene with every `(key, value)` of a front end applied
    /// ([`SceneConfig::set_given`]) and the whole scene validated.
    pub fn with_given(sets: &[(String, String)]) -> Result<Self, SceneError> {
        let mut config = Self::default();
        for (key, value) in sets {
            config.set_given(key, value)?;
        }
        config.validate()?;
        Ok(config)
    }

    /// Sets the parameter `key` from its text form, checking the parameter's own range
    /// (relations between parameters are checked by [`SceneConfig::validate`]).
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), SceneError> {
        let unknown = || SceneError::UnknownKey { key: key.to_string(), valid: Self::keys().join(", ") };
        if keys::get(self, key).is_none() {
            return Err(unknown());
        }
        let allowed = Self::allowed(key).ok_or_else(|| SceneError::NoRange { key: key.to_string() })?;
        let unparsable =
            || SceneError::Unparsable { key: key.to_string(), value: value.to_string(), allowed: allowed.to_string() };
        let x: f64 = value.trim().parse().map_err(|_| unparsable())?;
        check(key, x, allowed)?;
        // Counts are stored as integers: write the checked integer, not the text ("5.0").
        let text = if matches!(allowed, Allowed::Count(..)) { (x as u32).to_string() } else { x.to_string() };
        *self = keys::set(self, key, &text).map_err(|_| unparsable())?;
        Ok(())
    }

    /// Checks every parameter and the relations between them (a capsule at least as long as its
    /// two caps, lo_stop ≤ hi_stop, the initial angles inside the stops).
    pub fn validate(&self) -> Result<(), SceneError> {
        for (key, value) in keys::numeric_values(self) {
            let allowed = Self::allowed(&key).ok_or_else(|| SceneError::NoRange { key: key.clone() })?;
            check(&key, value, allowed)?;
        }
        for (name, link) in [("link1", &self.link1), ("link2", &self.link2)] {
            if 2.0 * link.radius > link.length {
                return Err(SceneError::OutOfRange {
                    key: format!("{name}.radius"),
                    value: link.radius,
                    allowed: format!("(0, {name}.length / 2 = {}]", link.length / 2.0),
                });
            }
        }
        for (name, stops, phi) in [
            ("joint1", &self.joint1, ("arm.phi1", self.arm.phi1)),
            ("joint2", &self.joint2, ("arm.phi2", self.arm.phi2)),
        ] {
            if stops.lo_stop > stops.hi_stop {
                return Err(SceneError::OutOfRange {
                    key: format!("{name}.lo_stop"),
                    value: stops.lo_stop,
                    allowed: format!("[-pi, {name}.hi_stop = {}]", stops.hi_stop),
                });
            }
            if !(stops.lo_stop..=stops.hi_stop).contains(&phi.1) {
                return Err(SceneError::OutOfRange {
                    key: phi.0.to_string(),
                    value: phi.1,
                    allowed: format!("[{name}.lo_stop = {}, {name}.hi_stop = {}]", stops.lo_stop, stops.hi_stop),
                });
            }
        }
        self.check_clearance()
    }

    /// Refuses a scene whose bodies overlap at the initial pose: the ball or the pin inside link 1
    /// or link 2 (the ball rests on the pin, which stands on the ground, so those pairs touch by
    /// construction; an arm low enough to drag on the ground is a scene of its own).
    fn check_clearance(&self) -> Result<(), SceneError> {
        let (z, phi1, phi2) = (self.arm.height, self.arm.phi1, self.arm.phi2);
        let (l1, l2) = (&self.link1, &self.link2);
        let elbow = [l1.length * phi1.cos(), l1.length * phi1.sin(), z];
        let links = [("link1", l1, [0.0, 0.0, z], phi1), ("link2", l2, elbow, phi1 + phi2)];
        let (r, beta) = (self.ball.distance, self.ball.angle);
        let (x, y) = (r * beta.cos(), r * beta.sin());
        let ball = [x, y, self.pin.height + self.ball.radius];
        let pin_half = [self.pin.width / 2.0, self.pin.depth / 2.0, self.pin.height / 2.0];
        let pin_centre = [x, y, self.pin.height / 2.0];
        let placement = format!("ball.distance = {r}, ball.angle = {beta}, pin.height = {}", self.pin.height);
        for (name, link, start, theta) in links {
            let (s, c) = theta.sin_cos();
            let axis = |t: f64| {
                let d = link.radius + t * (link.length - 2.0 * link.radius);
                [start[0] + d * c, start[1] + d * s, start[2]]
            };
            let pose = format!(
                "arm.height = {z}, arm.phi1 = {phi1}, arm.phi2 = {phi2}, {name}.length = {}, {name}.radius = {}",
                link.length, link.radius
            );
            let ball_gap = min_along(|t| distance(axis(t), ball));
            if ball_gap < link.radius + self.ball.radius {
                return Err(SceneError::Overlap {
                    what: format!("ball and {name}"),
                    keys: format!("{placement}, ball.radius = {}, {pose}", self.ball.radius),
                    gap: ball_gap,
                    needed: link.radius + self.ball.radius,
                });
            }
            let pin_gap = min_along(|t| box_distance(axis(t), pin_centre, pin_half));
            if pin_gap < link.radius {
                return Err(SceneError::Overlap {
                    what: format!("pin and {name}"),
                    keys: format!(
                        "{placement}, pin.width = {}, pin.depth = {}, {pose}",
                        self.pin.width, self.pin.depth
                    ),
                    gap: pin_gap,
                    needed: link.radius,
                });
            }
        }
        Ok(())
    }
}

/// The minimum of a convex function of t over [0, 1] (golden-section search; distances from a
/// segment to a ball or a box are convex along it).
fn min_along(f: impl Fn(f64) -> f64) -> f64 {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (0.0, 1.0);
    for _ in 0..80 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if f(c) < f(d) {
            b = d;
        } else {
            a = c;
        }
    }
    f(0.0).min(f(1.0)).min(f((a + b) / 2.0))
}

fn distance(p: [f64; 3], q: [f64; 3]) -> f64 {
    (0..3).map(|i| (p[i] - q[i]).powi(2)).sum::<f64>().sqrt()
}

/// Distance from `p` to the axis-aligned box of `centre` and half-sides `half` (0 inside).
fn box_distance(p: [f64; 3], centre: [f64; 3], half: [f64; 3]) -> f64 {
    (0..3).map(|i| ((p[i] - centre[i]).abs() - half[i]).max(0.0).powi(2)).sum::<f64>().sqrt()
}

fn check(key: &str, x: f64, allowed: Allowed) -> Result<(), SceneError> {
    if allowed.admits(x) && !(matches!(allowed, Allowed::Count(..)) && x.fract() != 0.0) {
        Ok(())
    } else {
        Err(SceneError::OutOfRange { key: key.to_string(), value: x, allowed: allowed.to_string() })
    }
}
