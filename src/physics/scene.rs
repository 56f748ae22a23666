//! The canonical ball-batting scene (docs/batting-scene.md §3.1): a two-link arm swinging in a horizontal plane,
//! a ball resting on a pin, the ground; built in exactly the creation order of docs/batting-scene.md §3.1 with exactly its
//! calls, stepped sub-step by sub-step, with the first-hit and landing rules.
//!
//! Until the arm first touches the ball or the pin, ball and pin evolve identically in every
//! episode (the torque noise acts on the arm only, and ODE solves separate islands
//! independently). A [`PreHitTrack`] records their states once per configuration; a scene
//! built [`Scene::on_track`] keeps them out of the dynamics and places them on the track each
//! sub-step, and at the first collision pass that finds the arm touching either it restores their
//! tabulated state bit for bit, redoes that pass with every pair, and simulates as usual from then on.
//!
//! After the first hit the arm's island is again solved on its own in every sub-step whose pass
//! joins no contact between it and ball or pin. A scene that
//! [`Scene::allow_detachment`] takes ball and pin out of the dynamics once the bound of
//! [`super::reach`] proves they cannot reach the arm before the episode's last pass, or for good
//! (a rewarded episode detaches before the landing only for good, and flies its ball alone when
//! the reward is asked for, from where it left the dynamics to the landing), and flies a ball still
//! in the air after the last decision step without the arm while ball and pin stay clear of the
//! arm's reach.
//! Should a check of that bound fail, the scene says so ([`Scene::needs_full_simulation`]) and its
//! owner simulates the episode again without detachment.

use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use nalgebra::{Matrix3, Vector2, Vector3};
use thiserror::Error;

use super::phases::{Phase, PhaseLog};
use super::reach::{detachable, detachable_for_good, ArmReach, BallMotion, BodyReach};
use super::scene_config::{LinkConfig, SceneConfig, SceneError, SurfaceConfig};
use super::sim::{Body, BodyState, ContactPolicy, Geom, HingeParam, Joint, Shape, Sim, Surface};

/// At most this many pre-hit tracks stay cached per process (a sweep builds one per scene).
pub const SHARED_TRACKS: usize = 64;

/// Decision steps a [`PreHitTrack`] and a detachment cover: docs/batting-scene.md §3's episode length N = 12 (a
/// longer episode leaves the track, and simulates ball and pin, from sub-step 12 × hold + 1 on; a
/// detached one is simulated again without detachment).
pub const TRACK_DECISION_STEPS: u32 = 12;

/// The first arm–ball contact (docs/batting-scene.md §3.1 "first hit").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Hit {
    /// The 1-based sub-step whose collision pass found it.
    pub substep: u32,
    /// Its decision step, 0-based: ⌊(sub-step − 1)/hold⌋.
    pub decision_step: usize,
}

/// The geoms the contact rules tell apart.
#[derive(Clone, Copy, Debug)]
struct SceneGeoms {
    ground: Geom,
    link1: Geom,
    link2: Geom,
    pin: Geom,
    ball: Geom,
}

/// The kind of a geometry pair, in the precedence of docs/batting-scene.md §3.1 "surfaces".
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PairKind {
    /// Anything against the ground; `ball` when the other geom is the ball.
    Ground { ball: bool },
    /// Link 1 or 2 against the ball.
    ArmBall,
    /// Ball against pin.
    BallPin,
    /// Link 1 or 2 against the pin.
    ArmPin,
}

impl SceneGeoms {
    fn is_arm(&self, g: Geom) -> bool {
        g == self.link1 || g == self.link2
    }

    fn is_ball_or_pin(&self, g: Geom) -> bool {
        g == self.ball || g == self.pin
    }

    fn pair_kind(&self, g1: Geom, g2: Geom) -> Option<PairKind> {
        let pair = |a: Geom, b: Geom| (g1 == a && g2 == b) || (g1 == b && g2 == a);
        let arm_with = |other: Geom| (self.is_arm(g1) && g2 == other) || (self.is_arm(g2) && g1 == other);
        if g1 == self.ground || g2 == self.ground {
            Some(PairKind::Ground { ball: pair(self.ground, self.ball) })
        } else if arm_with(self.ball) {
            Some(PairKind::ArmBall)
        } else if pair(self.ball, self.pin) {
            Some(PairKind::BallPin)
        } else if arm_with(self.pin) {
            Some(PairKind::ArmPin)
        } else {
            None
        }
    }
}

/// Which pairs a collision pass handles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PairMode {
    /// Every pair, by the rules of docs/batting-scene.md §3.1.
    All,
    /// Only pairs without an arm geom: the arm cannot touch ball or pin (building a [`PreHitTrack`]).
    WithoutArm,
    /// Ball and pin are on the track: their pairs among themselves and with the ground are
    /// skipped; arm–ball and arm–pin pairs are collided but make no contact joints, they only
    /// report the touch.
    ArmProbe,
    /// Ball and pin are detached: only the arm's pairs without them (arm–ground).
    ArmOnly,
    /// The ball's deferred flight: only its pairs without arm and pin (ball–ground).
    BallOnly,
}

/// The batting contact policy: the surfaces of docs/batting-scene.md §3.1 and what one collision pass found.
struct BattingContacts {
    geoms: SceneGeoms,
    mode: PairMode,
    arm_ball: Surface,
    ball_pin: Surface,
    ground: Surface,
    arm_pin: Surface,
    /// The pass found an arm–ball contact.
    arm_ball_touched: bool,
    /// The pass found an arm–pin contact.
    arm_pin_touched: bool,
    /// The pass found a ball–ground contact.
    ball_ground_touched: bool,
    /// A [`PairMode::ArmProbe`] pass found the arm touching the ball or the pin.
    arm_touched_ball_or_pin: bool,
}

impl ContactPolicy for BattingContacts {
    fn admits(&mut self, g1: Geom, g2: Geom, connected: bool) -> bool {
        let arm = self.geoms.is_arm(g1) || self.geoms.is_arm(g2);
        !connected
            && match self.mode {
                PairMode::All => true,
                PairMode::WithoutArm => !arm,
                PairMode::ArmProbe => arm && !self.arm_touched_ball_or_pin,
                PairMode::ArmOnly => arm && !self.geoms.is_ball_or_pin(g1) && !self.geoms.is_ball_or_pin(g2),
                PairMode::BallOnly => {
                    let ball = g1 == self.geoms.ball || g2 == self.geoms.ball;
                    ball && !arm && g1 != self.geoms.pin && g2 != self.geoms.pin
                }
            }
    }

    fn surface(&mut self, g1: Geom, g2: Geom, _points: usize) -> Option<Surface> {
        let kind = self.geoms.pair_kind(g1, g2)?;
        if self.mode == PairMode::ArmProbe && matches!(kind, PairKind::ArmBall | PairKind::ArmPin) {
            self.arm_touched_ball_or_pin = true;
            return None;
        }
        match kind {
            PairKind::Ground { ball } => {
                self.ball_ground_touched |= ball;
                Some(self.ground)
            }
            PairKind::ArmBall => {
                self.arm_ball_touched = true;
                Some(self.arm_ball)
            }
            PairKind::BallPin => Some(self.ball_pin),
            PairKind::ArmPin => {
                self.arm_pin_touched = true;
                Some(self.arm_pin)
            }
        }
    }
}

/// Why a configuration has no usable [`PreHitTrack`].
#[derive(Clone, Debug, Error, PartialEq)]
pub enum TrackError {
    /// The scene itself is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// Writing a tabulated state back into its body does not reproduce it bit for bit, so the
    /// track could not stand in for the simulation.
    #[error("the {body} state after sub-step {substep} does not survive being written back bit for bit")]
    InexactRestore {
        /// `ball` or `pin`.
        body: &'static str,
        /// The first sub-step whose state did not read back bit for bit.
        substep: usize,
    },
    /// The iterative stepper (`step.quick_iterations` > 0) reorders every island's constraints
    /// from ODE's one generator, so the arm's island depends on whether the ball's is stepped
    /// beside it: a track cannot stand in for the simulation.
    #[error("the iterative stepper couples the islands through ODE's generator")]
    QuickStep,
}

/// The ball and pin states after every sub-step of the canonical scene while the arm cannot touch
/// them: `states[k]` = (ball, pin) after k sub-steps, k = 0..=[`TRACK_DECISION_STEPS`] × hold.
#[derive(Debug)]
pub struct PreHitTrack {
    config: SceneConfig,
    states: Vec<[BodyState; 2]>,
    world_steps: u64,
}

impl PreHitTrack {
    /// Simulates `config`'s scene with the arm out of the dynamics and every arm pair skipped, and
    /// records ball and pin after each sub-step, checking that each state can be written back
    /// exactly.
    pub fn new(config: &SceneConfig) -> Result<Self, TrackError> {
        let mut scene = Scene::new(config)?;
        if config.step.quick_iterations > 0 {
            return Err(TrackError::QuickStep);
        }
        scene.sim.set_body_enabled(scene.link1, false);
        scene.sim.set_body_enabled(scene.link2, false);
        let len = (TRACK_DECISION_STEPS * config.step.hold) as usize;
        let mut states = Vec::with_capacity(len + 1);
        states.push(scene.ball_and_pin());
        for substep in 1..=len {
            scene.collide(PairMode::WithoutArm);
            scene.sim.step_world(scene.dt);
            let state = scene.ball_and_pin();
            for (body, name, s) in [(scene.ball, "ball", &state[0]), (scene.pin, "pin", &state[1])] {
                if !rewrites_exactly(&mut scene.sim, body, s) {
                    return Err(TrackError::InexactRestore { body: name, substep });
                }
            }
            states.push(state);
        }
        Ok(PreHitTrack { config: config.clone(), states, world_steps: scene.sim.world_steps() })
    }

    /// The track of `config`, built once per process and shared by every caller (the table is a
    /// pure function of the configuration's bits, so sharing it keeps runs deterministic). The
    /// cache is keyed on the whole serialised configuration, so every field, present or future,
    /// tells two scenes apart, and it keeps the [`SHARED_TRACKS`] most recently built tracks.
    pub fn shared(config: &SceneConfig) -> Result<Arc<Self>, TrackError> {
        type Cache = Vec<(String, Result<Arc<PreHitTrack>, TrackError>)>;
        static TRACKS: Mutex<Cache> = Mutex::new(Vec::new());
        let key = toml::to_string(config).expect("a scene configuration serialises to TOML");
        let mut tracks = TRACKS.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some((_, track)) = tracks.iter().find(|(k, _)| *k == key) {
            return track.clone();
        }
        let track = Self::new(config).map(Arc::new);
        if tracks.len() == SHARED_TRACKS {
            drop(tracks.remove(0));
        }
        tracks.push((key, track.clone()));
        track
    }

    /// The configuration the track was built from.
    pub fn config(&self) -> &SceneConfig {
        &self.config
    }

    /// Sub-steps tabulated.
    pub fn len(&self) -> usize {
        self.states.len() - 1
    }

    /// Whether no sub-step is tabulated (`step.hold` ≥ 1 makes this false).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// (ball, pin) after `substeps` sub-steps, if tabulated.
    pub fn state(&self, substeps: usize) -> Option<&[BodyState; 2]> {
        self.states.get(substeps)
    }

    /// `dWorldStep` calls it took to build the track (once per configuration and process).
    pub fn world_steps(&self) -> u64 {
        self.world_steps
    }
}

/// Writes `state` (just read from `body`) back into `body` and tells whether it reads back bit
/// for bit.
fn rewrites_exactly(sim: &mut Sim, body: Body, state: &BodyState) -> bool {
    sim.set_body_state(body, state);
    sim.body_state(body).bits() == state.bits()
}

/// One episode's world: the built scene plus the hit/landing record (docs/batting-scene.md §3.1).
pub struct Scene {
    sim: Sim,
    link1: Body,
    link2: Body,
    ball: Body,
    pin: Body,
    joint1: Joint,
    joint2: Joint,
    contacts: BattingContacts,
    link_lengths: [f64; 2],
    dt: f64,
    hold: u32,
    flight_cap: u32,
    ball_start: Vector3<f64>,
    pin_position: Vector3<f64>,
    substeps: u32,
    first_hit: Option<Hit>,
    landing: Option<Vector3<f64>>,
    /// `Some` while ball and pin follow the track (out of the dynamics).
    track: Option<Arc<PreHitTrack>>,
    /// The scene's constants the detachment bound needs.
    bound: Bound,
    /// Detachment: `None` unless allowed.
    detachment: Option<Detachment>,
    /// The `dWorldStep` calls the full simulation makes for the sub-steps so far.
    full_steps: u64,
    /// Sub-steps per phase (and their wall time when timing is on).
    phases: PhaseLog,
    timing: bool,
}

/// The scene's constants the detachment bound needs.
struct Bound {
    /// The arm's reach cylinder.
    arm: ArmReach,
    /// The capsule radii of link 1 and link 2.
    link_radii: [f64; 2],
    /// The extents of ball (radius) and pin (half-diagonal).
    extents: [f64; 2],
    /// The pin's sides along its local x, y and z.
    pin_sides: [f64; 3],
    /// Gravity along z.
    gravity: f64,
    /// The last collision pass the bound may cover: [`TRACK_DECISION_STEPS`] × hold.
    last_pass: u32,
}

/// What a scene that may detach ball and pin has done.
#[derive(Clone, Copy, Debug, Default)]
struct Detachment {
    /// The episode observes its reward: detach only after the landing.
    rewarded: bool,
    /// Ball and pin are out of the dynamics.
    detached: bool,
    /// They left before the landing, for good: the ball's flight is flown alone when the reward
    /// is asked for, from the passes so far at that moment on.
    deferred_from: Option<u32>,
    /// The arm is out of the dynamics (the flight).
    arm_out: bool,
    /// A check of the bound failed: the episode must be simulated again without detachment.
    failed: bool,
}

fn surface(s: &SurfaceConfig, config: &SceneConfig) -> Surface {
    Surface { mu: s.mu, bounce: s.bounce, bounce_vel: config.contact.bounce_vel, soft_cfm: config.contact.soft_cfm }
}

impl Scene {
    /// Builds the scene in docs/batting-scene.md §3.1's creation order, after validating `config` (nothing reaches
    /// ODE unless every parameter is valid).
    pub fn new(config: &SceneConfig) -> Result<Self, SceneError> {
        config.validate()?;
        Ok(Self::build(config))
    }

    /// Builds the scene of a `config` that has passed [`SceneConfig::validate`].
    fn build(config: &SceneConfig) -> Self {
        let z = config.arm.height;
        let mut sim = Sim::new(Vector3::new(0.0, 0.0, config.world.gravity), config.contact.max_points as usize);
        sim.set_quick_step(config.step.quick_iterations);
        let ground = sim.create_plane(Vector3::new(0.0, 0.0, 1.0), 0.0);

        let capsule = |l: &LinkConfig| Shape::Capsule { radius: l.radius, length: l.length - 2.0 * l.radius };
        let (l1, l2) = (&config.link1, &config.link2);
        let link1 = sim.create_body(capsule(l1), l1.mass);
        pose_link(&mut sim, link1, Vector3::new(0.0, 0.0, z), 0.0, l1.length);
        let link1_geom = sim.create_geom(capsule(l1));
        sim.attach_geom(link1_geom, link1);
        let link2 = sim.create_body(capsule(l2), l2.mass);
        pose_link(&mut sim, link2, Vector3::new(l1.length, 0.0, z), 0.0, l2.length);
        let link2_geom = sim.create_geom(capsule(l2));
        sim.attach_geom(link2_geom, link2);

        let axis = Vector3::new(0.0, 0.0, 1.0);
        let joint1 = sim.create_hinge(link1, None);
        sim.set_hinge_anchor(joint1, Vector3::new(0.0, 0.0, z));
        sim.set_hinge_axis(joint1, axis);
        sim.set_hinge_param(joint1, HingeParam::LoStop, config.joint1.lo_stop);
        sim.set_hinge_param(joint1, HingeParam::HiStop, config.joint1.hi_stop);
        let joint2 = sim.create_hinge(link2, Some(link1));
        sim.set_hinge_anchor(joint2, Vector3::new(l1.length, 0.0, z));
        sim.set_hinge_axis(joint2, axis);
        sim.set_hinge_param(joint2, HingeParam::LoStop, config.joint2.lo_stop);
        sim.set_hinge_param(joint2, HingeParam::HiStop, config.joint2.hi_stop);

        let (phi1, phi2) = (config.arm.phi1, config.arm.phi2);
        pose_link(&mut sim, link1, Vector3::new(0.0, 0.0, z), phi1, l1.length);
        let elbow = Vector3::new(l1.length * phi1.cos(), l1.length * phi1.sin(), z);
        pose_link(&mut sim, link2, elbow, phi1 + phi2, l2.length);

        let (r, beta) = (config.ball.distance, config.ball.angle);
        let (x, y) = (r * beta.cos(), r * beta.sin());
        let p = &config.pin;
        let pin_shape = Shape::Cuboid { sides: Vector3::new(p.width, p.depth, p.height) };
        let pin = sim.create_body(pin_shape, p.mass);
        let pin_position = Vector3::new(x, y, p.height / 2.0);
        sim.set_position(pin, pin_position);
        let pin_geom = sim.create_geom(pin_shape);
        sim.attach_geom(pin_geom, pin);
        let ball_shape = Shape::Sphere { radius: config.ball.radius };
        let ball = sim.create_body(ball_shape, config.ball.mass);
        let ball_start = Vector3::new(x, y, p.height + config.ball.radius);
        sim.set_position(ball, ball_start);
        let ball_geom = sim.create_geom(ball_shape);
        sim.attach_geom(ball_geom, ball);

        let c = &config.contact;
        let contacts = BattingContacts {
            geoms: SceneGeoms { ground, link1: link1_geom, link2: link2_geom, pin: pin_geom, ball: ball_geom },
            mode: PairMode::All,
            arm_ball: surface(&c.arm_ball, config),
            ball_pin: surface(&c.ball_pin, config),
            ground: surface(&c.ground, config),
            arm_pin: surface(&c.arm_pin, config),
            arm_ball_touched: false,
            arm_pin_touched: false,
            ball_ground_touched: false,
            arm_touched_ball_or_pin: false,
        };
        Scene {
            sim,
            link1,
            link2,
            ball,
            pin,
            joint1,
            joint2,
            contacts,
            link_lengths: [l1.length, l2.length],
            dt: config.step.dt,
            hold: config.step.hold,
            flight_cap: config.step.flight_cap,
            ball_start,
            pin_position,
            substeps: 0,
            first_hit: None,
            landing: None,
            track: None,
            bound: Bound {
                arm: ArmReach::new(config),
                link_radii: [l1.radius, l2.radius],
                extents: [config.ball.radius, 0.5 * (p.width.powi(2) + p.depth.powi(2) + p.height.powi(2)).sqrt()],
                pin_sides: [p.width, p.depth, p.height],
                gravity: config.world.gravity,
                last_pass: TRACK_DECISION_STEPS * config.step.hold,
            },
            detachment: None,
            full_steps: 0,
            phases: PhaseLog::default(),
            timing: false,
        }
    }

    /// The scene of `track`'s configuration with ball and pin on the track: out of the dynamics
    /// (`dBodyDisable`) and placed at their tabulated state before every `dWorldStep`, until the
    /// arm first touches either of them (or the track ends); then simulated as in [`Scene::new`].
    /// Every state, hit, landing and carry is bit-identical to [`Scene::new`]'s.
    /// The track's configuration was validated when the track was built, so no episode pays for
    /// checking it again.
    pub fn on_track(track: &Arc<PreHitTrack>) -> Result<Self, SceneError> {
        let mut scene = Scene::build(&track.config);
        scene.sim.set_body_enabled(scene.ball, false);
        scene.sim.set_body_enabled(scene.pin, false);
        scene.track = Some(Arc::clone(track));
        Ok(scene)
    }

    /// Whether ball and pin still follow the track.
    pub fn on_track_now(&self) -> bool {
        self.track.is_some()
    }

    fn ball_and_pin(&self) -> [BodyState; 2] {
        [self.sim.body_state(self.ball), self.sim.body_state(self.pin)]
    }

    /// The arm state (φ1, φ̇1, φ2, φ̇2) read from the two hinges (docs/batting-scene.md §3.1 "angles").
    pub fn arm_state(&self) -> [f64; 4] {
        [
            self.sim.hinge_angle(self.joint1),
            self.sim.hinge_angle_rate(self.joint1),
            self.sim.hinge_angle(self.joint2),
            self.sim.hinge_angle_rate(self.joint2),
        ]
    }

    /// Lets this episode take ball and pin out of the dynamics once the bound proves it exact
    ///; a `rewarded` episode does so before the landing only when they leave for good,
    /// and then flies the ball alone in [`Scene::finish_flight`]. Call before the first sub-step.
    pub fn allow_detachment(&mut self, rewarded: bool) {
        self.detachment = Some(Detachment { rewarded, ..Detachment::default() });
    }

    /// Whether ball and pin are out of the dynamics now.
    pub fn detached_now(&self) -> bool {
        self.detachment.is_some_and(|d| d.detached)
    }

    /// Whether a check of the detachment bound failed, or the reward is asked for after ball and
    /// pin left the dynamics before the landing: the scene no longer stands for the full
    /// simulation, and the episode must be simulated again without detachment.
    pub fn needs_full_simulation(&self) -> bool {
        self.detachment.is_some_and(|d| d.failed)
    }

    /// One sub-step (docs/batting-scene.md §3.1 "stepper"): torques on joint 1 then joint 2, a collision pass
    /// (recording the first hit and the landing), `dWorldStep`, `dJointGroupEmpty`; then, when
    /// allowed and provable, ball and pin leave the dynamics.
    pub fn substep(&mut self, torques: [f64; 2]) {
        let start = self.timing.then(Instant::now);
        self.check_detached_arm();
        self.sim.add_hinge_torque(self.joint1, torques[0]);
        self.sim.add_hinge_torque(self.joint2, torques[1]);
        let phase = self.collision_pass();
        self.sim.step_world(self.dt);
        self.full_steps += 1;
        self.try_detach();
        self.log(phase, start);
    }

    /// The flight after the last decision step (docs/batting-scene.md §3.1 "after step 12"): when the ball was hit
    /// and has not landed, sub-steps with zero commanded torque until it lands, at most
    /// `step.flight_cap` sub-steps. `observe` sees the scene after each flight sub-step. With
    /// detachment allowed the arm leaves the dynamics as soon as ball and pin are clear of its
    /// reach, and each later pass checks that they still are; a ball that left for good flies
    /// alone from where it left; a scene detached for the episode only cannot fly (it asks to be
    /// simulated again).
    pub fn finish_flight(&mut self, mut observe: impl FnMut(&Scene)) {
        if self.first_hit.is_none() || self.landing.is_some() {
            return;
        }
        match self.detachment {
            Some(Detachment { detached: true, deferred_from: Some(from), .. }) => return self.fly_ball_alone(from),
            Some(Detachment { detached: true, .. }) => return self.fail_detachment(),
            _ => {}
        }
        for _ in 0..self.flight_cap {
            let start = self.timing.then(Instant::now);
            if !self.take_arm_out() {
                return;
            }
            let phase = self.collision_pass();
            if self.landing.is_some() {
                return;
            }
            self.sim.step_world(self.dt);
            self.full_steps += 1;
            self.log(phase, start);
            observe(self);
        }
    }

    /// The deferred flight of a ball that left the dynamics for good after `from` passes: the
    /// arm out, the ball back in, the pin left out (the ball provably never touches it), and the
    /// passes from `from` + 1 on with the ball's pairs alone until the landing, at most to the
    /// full simulation's last flight pass. Each pass first checks that the ball is clear of the
    /// arm's reach, which the bound proved; a failure is a broken proof, not a case to handle.
    fn fly_ball_alone(&mut self, from: u32) {
        self.sim.set_body_enabled(self.link1, false);
        self.sim.set_body_enabled(self.link2, false);
        self.sim.set_body_enabled(self.ball, true);
        let in_episode = self.substeps - from;
        for pass in 1..=in_episode + self.flight_cap {
            let start = self.timing.then(Instant::now);
            let clear = self.bound.arm.clear_of_sphere(self.sim.position(self.ball), self.bound.extents[0]);
            assert!(clear, "the detachment bound failed: the ball reached the arm's cylinder after it left for good");
            self.collide(PairMode::BallOnly);
            if pass > in_episode {
                self.substeps += 1;
            }
            if self.contacts.ball_ground_touched {
                self.landing = Some(self.sim.position(self.ball));
                return;
            }
            self.sim.step_world(self.dt);
            if pass > in_episode {
                self.full_steps += 1;
            }
            self.log(Phase::BallAlone, start);
        }
    }

    /// Sub-steps per phase so far (with their wall time once [`Scene::enable_step_timing`] was
    /// called).
    pub fn phases(&self) -> PhaseLog {
        self.phases
    }

    fn log(&mut self, phase: Phase, start: Option<Instant>) {
        self.phases.record(phase, start.map_or(Duration::ZERO, |t| t.elapsed()));
    }

    fn fail_detachment(&mut self) {
        if let Some(d) = self.detachment.as_mut() {
            d.failed = true;
        }
    }

    /// One collision pass of `mode`, with the pass's findings reset first.
    fn collide(&mut self, mode: PairMode) {
        self.contacts.mode = mode;
        self.contacts.arm_ball_touched = false;
        self.contacts.arm_pin_touched = false;
        self.contacts.ball_ground_touched = false;
        self.contacts.arm_touched_ball_or_pin = false;
        self.sim.collide(&mut self.contacts);
    }

    /// The sub-step's collision pass (docs/batting-scene.md §3.1): detached, the arm's pairs alone; on the track, an
    /// arm probe that stands when the arm touches neither ball nor pin; otherwise ball and pin
    /// leave the track with their tabulated state and the pass runs over every pair (without the
    /// arm's once the arm is out). Then the hit and landing rules, and ball and pin are placed at
    /// their state after this sub-step if they are still on the track. Returns the sub-step's phase.
    fn collision_pass(&mut self) -> Phase {
        let phase = if self.detached_now() {
            self.collide(PairMode::ArmOnly);
            Phase::Detached
        } else if self.track_probe_stands() {
            Phase::Track
        } else if self.detachment.is_some_and(|d| d.arm_out) {
            self.collide(PairMode::WithoutArm);
            Phase::BallAlone
        } else {
            self.leave_track();
            self.collide(PairMode::All);
            match (self.contacts.arm_ball_touched || self.contacts.arm_pin_touched, self.first_hit.is_some()) {
                (true, _) => Phase::Hit,
                (false, true) => Phase::Attached,
                (false, false) => Phase::PreHit,
            }
        };
        self.substeps += 1;
        if self.first_hit.is_none() {
            if self.contacts.arm_ball_touched {
                let decision_step = ((self.substeps - 1) / self.hold) as usize;
                self.first_hit = Some(Hit { substep: self.substeps, decision_step });
            }
        } else if self.landing.is_none() && self.contacts.ball_ground_touched {
            self.landing = Some(self.sim.position(self.ball));
        }
        self.follow_track();
        phase
    }

    /// After a sub-step: when detachment is allowed, the ball was hit, and the bound proves that
    /// ball and pin cannot reach the arm for good, or (unless the episode still waits for its
    /// landing) in the passes left up to the bound's last, takes them out of the dynamics
    /// (`dBodyDisable`); a rewarded episode without its landing defers the ball's flight.
    fn try_detach(&mut self) {
        let Some(d) = self.detachment else { return };
        if d.detached || self.first_hit.is_none() {
            return;
        }
        let passes_left = self.bound.last_pass.saturating_sub(self.substeps);
        if passes_left == 0 {
            return;
        }
        let Some([ball, pin]) = self.ball_and_pin_reach() else { return };
        let for_good = self.ball_motion().is_some_and(|m| detachable_for_good(&m, &pin, &self.bound.arm));
        let waiting = d.rewarded && self.landing.is_none();
        let provable =
            for_good || (!waiting && detachable(&ball, &pin, &self.bound.arm, f64::from(passes_left) * self.dt));
        if provable {
            self.sim.set_body_enabled(self.ball, false);
            self.sim.set_body_enabled(self.pin, false);
            let from = waiting.then_some(self.substeps);
            if let Some(d) = self.detachment.as_mut() {
                (d.detached, d.deferred_from) = (true, from);
            }
        }
    }

    /// The reach of ball and pin from their state now (`None` when the bound does not apply).
    pub fn ball_and_pin_reach(&self) -> Option<[BodyReach; 2]> {
        let reach = |body: Body, extent: f64, rest: &dyn Fn(&BodyState) -> f64| {
            let (mass, inertia) = self.sim.body_mass(body);
            let state = self.sim.body_state(body);
            BodyReach::new(&state, mass, &inertia, extent, rest(&state), self.bound.gravity)
        };
        let [w, d, h] = self.bound.pin_sides;
        // The pin's half-height along z in its orientation: row 3 of its rotation matrix.
        let pin_rest =
            |s: &BodyState| 0.5 * (s.rotation[8].abs() * w + s.rotation[9].abs() * d + s.rotation[10].abs() * h);
        Some([
            reach(self.ball, self.bound.extents[0], &|_| self.bound.extents[0])?,
            reach(self.pin, self.bound.extents[1], &pin_rest)?,
        ])
    }

    /// The ball's motion from its state now (`None` when the bound does not apply).
    pub fn ball_motion(&self) -> Option<BallMotion> {
        let (mass, inertia) = self.sim.body_mass(self.ball);
        BallMotion::new(
            &self.sim.body_state(self.ball),
            mass,
            inertia[(0, 0)],
            self.bound.extents[0],
            self.bound.gravity,
        )
    }

    /// Detached, before a pass: the bound covers this pass only while the arm is inside its reach
    /// cylinder and the pass is not beyond the bound's last; otherwise the detachment fails.
    fn check_detached_arm(&mut self) {
        if self.detached_now() && !(self.substeps < self.bound.last_pass && self.arm_within_reach()) {
            self.fail_detachment();
        }
    }

    /// Whether both links' capsules lie inside the arm's reach cylinder now.
    fn arm_within_reach(&self) -> bool {
        let links = [(self.link1, 0), (self.link2, 1)];
        links.iter().all(|&(body, i)| {
            let radius = self.bound.link_radii[i];
            let centre = self.sim.position(body);
            let half = self.sim.rotation(body).column(2) * (self.link_lengths[i] / 2.0 - radius);
            self.bound.arm.holds_capsule(centre - half, centre + half, radius)
        })
    }

    /// Before a flight pass with detachment allowed: takes the arm out of the dynamics once it is
    /// inside its reach cylinder and ball and pin are clear of it now; once it is out, checks that
    /// they still are (the arm, swinging freely in the full simulation, stays inside its
    /// cylinder: [`super::reach`] point 1). Returns false when that check failed.
    fn take_arm_out(&mut self) -> bool {
        let Some(d) = self.detachment else { return true };
        let arm = &self.bound.arm;
        let clear = arm.clear_of_sphere(self.sim.position(self.ball), self.bound.extents[0])
            && arm.clear_of_sphere(self.sim.position(self.pin), self.bound.extents[1]);
        match (d.arm_out, clear) {
            (false, true) if self.arm_within_reach() => {
                self.sim.set_body_enabled(self.link1, false);
                self.sim.set_body_enabled(self.link2, false);
                if let Some(d) = self.detachment.as_mut() {
                    d.arm_out = true;
                }
                true
            }
            (true, false) => {
                self.fail_detachment();
                false
            }
            _ => true,
        }
    }

    /// On the track with the state after this sub-step tabulated: runs the arm probe pass and
    /// tells whether it stands; a probe that found a touch has its contact joints discarded.
    fn track_probe_stands(&mut self) -> bool {
        let next = self.substeps as usize + 1;
        if self.track.as_ref().is_none_or(|t| t.state(next).is_none()) {
            return false;
        }
        self.collide(PairMode::ArmProbe);
        if self.contacts.arm_touched_ball_or_pin {
            self.sim.discard_contacts();
            return false;
        }
        true
    }

    /// Puts ball and pin back into the dynamics (`dBodyEnable`). They already hold their
    /// tabulated state after the sub-steps so far, written by [`Scene::follow_track`] (or, before
    /// the first sub-step, by the scene's construction).
    fn leave_track(&mut self) {
        if self.track.take().is_some() {
            self.sim.set_body_enabled(self.ball, true);
            self.sim.set_body_enabled(self.pin, true);
        }
    }

    /// On the track: writes ball then pin at their tabulated state after the sub-steps so far.
    /// Done before `dWorldStep`, in the order ODE steps them (the ball's island first, docs/batting-scene.md
    /// §3.1's creation order puts it at the head of the body list), so their geoms take the
    /// same places in the space as when simulated and later passes report pairs in the same order.
    fn follow_track(&mut self) {
        let Some(track) = &self.track else { return };
        let [ball, pin] = *track.state(self.substeps as usize).expect("the probe checked the next state");
        self.sim.set_body_state(self.ball, &ball);
        self.sim.set_body_state(self.pin, &pin);
    }

    /// The first arm–ball contact so far.
    pub fn first_hit(&self) -> Option<Hit> {
        self.first_hit
    }

    /// The ball's centre when the first ball–ground contact after the hit was found.
    pub fn landing(&self) -> Option<Vector3<f64>> {
        self.landing
    }

    /// The carry (docs/batting-scene.md §3.1 "landing, carry"): the x–y distance from the ball's start to its
    /// landing point, or to where it is now when it has not landed; `None` without a hit, NaN
    /// once the simulation has diverged ([`Scene::diverged`]).
    pub fn carry(&self) -> Option<f64> {
        self.first_hit?;
        if self.diverged() {
            return Some(f64::NAN);
        }
        let end = self.landing.unwrap_or_else(|| self.ball_position());
        Some((end.xy() - self.ball_start.xy()).norm())
    }

    /// Whether a sub-step left a body non-finite or beyond the bounds of
    /// [`DIVERGED`](super::sim::DIVERGED) (docs/batting-scene.md §3.1 "ranges"): the world is then
    /// frozen, the arm state reads NaN and the carry NaN, which the learning core reports as a
    /// fault of the environment.
    pub fn diverged(&self) -> bool {
        self.sim.diverged()
    }

    /// Sub-steps whose collision pass has run (1-based count, flight included).
    pub fn substeps(&self) -> u32 {
        self.substeps
    }

    /// The `dWorldStep` calls the full simulation makes for the sub-steps so far (one per
    /// sub-step and flight sub-step; what a detached scene actually ran is in
    /// [`Scene::phases`]).
    pub fn world_steps(&self) -> u64 {
        self.full_steps
    }

    /// Times `dWorldStep`, and every sub-step by phase, from now on (benchmark).
    pub fn enable_step_timing(&mut self) {
        self.sim.enable_step_timing();
        self.timing = true;
    }

    /// Wall time inside `dWorldStep` since timing was enabled.
    pub fn step_time(&self) -> Option<std::time::Duration> {
        self.sim.step_time()
    }

    /// The ball's centre now.
    pub fn ball_position(&self) -> Vector3<f64> {
        self.sim.position(self.ball)
    }

    /// The ball's centre at creation.
    pub fn ball_start(&self) -> Vector3<f64> {
        self.ball_start
    }

    /// The pin's centre at creation.
    pub fn pin_position(&self) -> Vector3<f64> {
        self.pin_position
    }

    /// The arm seen from above: the ends of link 1 and link 2 along their capsule axes,
    /// `[link 1 start, link 1 end, link 2 start, link 2 end]`, from the bodies' actual poses.
    pub fn arm_top_view(&self) -> [Vector2<f64>; 4] {
        let ends = |body: Body, length: f64| {
            let centre = self.sim.position(body);
            let axis = self.sim.rotation(body).column(2).into_owned();
            let half = axis * (length / 2.0);
            [(centre - half).xy(), (centre + half).xy()]
        };
        let [a, b] = ends(self.link1, self.link_lengths[0]);
        let [c, d] = ends(self.link2, self.link_lengths[1]);
        [a, b, c, d]
    }
}

/// Poses a link that starts at `p` and points along θ (docs/batting-scene.md §3.1 "capsule pose"): centre
/// `p + (h·c, h·s, 0)` and rotation Rz(θ)·Ry(π/2), written exactly as docs/batting-scene.md §3.1 gives it.
fn pose_link(sim: &mut Sim, body: Body, p: Vector3<f64>, theta: f64, length: f64) {
    let h = length / 2.0;
    let (s, c) = theta.sin_cos();
    sim.set_position(body, Vector3::new(p.x + h * c, p.y + h * s, p.z));
    sim.set_rotation(body, Matrix3::new(0.0, -s, c, 0.0, c, s, -1.0, 0.0, 0.0));
}
