//! The canonical ball-batting scene (SPEC §3.1): a two-link arm swinging in a horizontal plane,
//! a ball resting on a pin, the ground; built in exactly the SPEC's creation order with exactly its
//! calls, stepped sub-step by sub-step, with the first-hit and landing rules.

use nalgebra::{Matrix3, Vector2, Vector3};

use super::scene_config::{LinkConfig, SceneConfig, SceneError, SurfaceConfig};
use super::sim::{Body, ContactPolicy, Geom, HingeParam, Joint, Shape, Sim, Surface};

/// The first arm–ball contact (SPEC §3.1 "first hit").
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

/// The batting contact policy: the surfaces of SPEC §3.1 and what one collision pass found.
struct BattingContacts {
    geoms: SceneGeoms,
    arm_ball: Surface,
    ball_pin: Surface,
    ground: Surface,
    arm_pin: Surface,
    /// The pass found an arm–ball contact.
    arm_ball_touched: bool,
    /// The pass found a ball–ground contact.
    ball_ground_touched: bool,
}

impl ContactPolicy for BattingContacts {
    fn surface(&mut self, g1: Geom, g2: Geom, _points: usize) -> Option<Surface> {
        let g = self.geoms;
        let is_arm = |x: Geom| x == g.link1 || x == g.link2;
        let pair = |a: Geom, b: Geom| (g1 == a && g2 == b) || (g1 == b && g2 == a);
        let either = |test: &dyn Fn(Geom) -> bool, other: Geom| {
            (test(g1) && g2 == other) || (test(g2) && g1 == other)
        };
        if g1 == g.ground || g2 == g.ground {
            if pair(g.ground, g.ball) {
                self.ball_ground_touched = true;
            }
            Some(self.ground)
        } else if either(&is_arm, g.ball) {
            self.arm_ball_touched = true;
            Some(self.arm_ball)
        } else if pair(g.ball, g.pin) {
            Some(self.ball_pin)
        } else if either(&is_arm, g.pin) {
            Some(self.arm_pin)
        } else {
            None
        }
    }
}

/// One episode's world: the built scene plus the hit/landing record (SPEC §3.1).
pub struct Scene {
    sim: Sim,
    link1: Body,
    link2: Body,
    ball: Body,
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
}

fn surface(s: &SurfaceConfig, config: &SceneConfig) -> Surface {
    Surface { mu: s.mu, bounce: s.bounce, bounce_vel: config.contact.bounce_vel, soft_cfm: config.contact.soft_cfm }
}

impl Scene {
    /// Builds the scene in SPEC §3.1's creation order, after validating `config` (nothing reaches
    /// ODE unless every parameter is valid).
    pub fn new(config: &SceneConfig) -> Result<Self, SceneError> {
        config.validate()?;
        let z = config.arm.height;
        let mut sim = Sim::new(Vector3::new(0.0, 0.0, config.world.gravity), config.contact.max_points as usize);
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
            arm_ball: surface(&c.arm_ball, config),
            ball_pin: surface(&c.ball_pin, config),
            ground: surface(&c.ground, config),
            arm_pin: surface(&c.arm_pin, config),
            arm_ball_touched: false,
            ball_ground_touched: false,
        };
        Ok(Scene {
            sim,
            link1,
            link2,
            ball,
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
        })
    }

    /// The arm state (φ1, φ̇1, φ2, φ̇2) read from the two hinges (SPEC §3.1 "angles").
    pub fn arm_state(&self) -> [f64; 4] {
        [
            self.sim.hinge_angle(self.joint1),
            self.sim.hinge_angle_rate(self.joint1),
            self.sim.hinge_angle(self.joint2),
            self.sim.hinge_angle_rate(self.joint2),
        ]
    }

    /// One sub-step (SPEC §3.1 "stepper"): torques on joint 1 then joint 2, a collision pass
    /// (recording the first hit and the landing), `dWorldStep`, `dJointGroupEmpty`.
    pub fn substep(&mut self, torques: [f64; 2]) {
        self.sim.add_hinge_torque(self.joint1, torques[0]);
        self.sim.add_hinge_torque(self.joint2, torques[1]);
        self.collision_pass();
        self.sim.step_world(self.dt);
    }

    /// The flight after the last decision step (SPEC §3.1 "after step 12"): when the ball was hit
    /// and has not landed, sub-steps with zero commanded torque until it lands, at most
    /// `step.flight_cap` sub-steps. `observe` sees the scene after each flight sub-step.
    pub fn finish_flight(&mut self, mut observe: impl FnMut(&Scene)) {
        if self.first_hit.is_none() || self.landing.is_some() {
            return;
        }
        for _ in 0..self.flight_cap {
            self.collision_pass();
            if self.landing.is_some() {
                return;
            }
            self.sim.step_world(self.dt);
            observe(self);
        }
    }

    fn collision_pass(&mut self) {
        self.contacts.arm_ball_touched = false;
        self.contacts.ball_ground_touched = false;
        self.sim.collide(&mut self.contacts);
        self.substeps += 1;
        if self.first_hit.is_none() {
            if self.contacts.arm_ball_touched {
                let decision_step = ((self.substeps - 1) / self.hold) as usize;
                self.first_hit = Some(Hit { substep: self.substeps, decision_step });
            }
        } else if self.landing.is_none() && self.contacts.ball_ground_touched {
            self.landing = Some(self.sim.position(self.ball));
        }
    }

    /// The first arm–ball contact so far.
    pub fn first_hit(&self) -> Option<Hit> {
        self.first_hit
    }

    /// The ball's centre when the first ball–ground contact after the hit was found.
    pub fn landing(&self) -> Option<Vector3<f64>> {
        self.landing
    }

    /// The carry (SPEC §3.1 "landing, carry"): the x–y distance from the ball's start to its
    /// landing point, or to where it is now when it has not landed; `None` without a hit.
    pub fn carry(&self) -> Option<f64> {
        self.first_hit?;
        let end = self.landing.unwrap_or_else(|| self.ball_position());
        Some((end.xy() - self.ball_start.xy()).norm())
    }

    /// Sub-steps whose collision pass has run (1-based count, flight included).
    pub fn substeps(&self) -> u32 {
        self.substeps
    }

    /// `dWorldStep` calls so far.
    pub fn world_steps(&self) -> u64 {
        self.sim.world_steps()
    }

    /// Times `dWorldStep` from now on (benchmark).
    pub fn enable_step_timing(&mut self) {
        self.sim.enable_step_timing();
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

    /// The ball's velocity now.
    pub fn ball_velocity(&self) -> Vector3<f64> {
        self.sim.linear_velocity(self.ball)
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

/// Poses a link that starts at `p` and points along θ (SPEC §3.1 "capsule pose"): centre
/// `p + (h·c, h·s, 0)` and rotation Rz(θ)·Ry(π/2), written exactly as the SPEC gives it.
fn pose_link(sim: &mut Sim, body: Body, p: Vector3<f64>, theta: f64, length: f64) {
    let h = length / 2.0;
    let (s, c) = theta.sin_cos();
    sim.set_position(body, Vector3::new(p.x + h * c, p.y + h * s, p.z));
    sim.set_rotation(body, Matrix3::new(0.0, -s, c, 0.0, c, s, -1.0, 0.0, 0.0));
}
