//! The one safe wrapper around the raw ODE bindings (docs/batting-scene.md §3, §3.1, docs/choices.md §4).
//!
//! A [`Sim`] owns one ODE world with its own threading implementation, one simple space and one
//! contact joint group, and destroys them in the order ODE requires (contact group, space, world,
//! threading implementation). Bodies, geoms and joints are small `Copy` handles: indices into the
//! `Sim`'s own tables, so a handle only ever reaches a live object of the `Sim` it is used with
//! (an out-of-range handle panics) and ODE frees them all with their world and space.
//! Collisions are handled by a [`ContactPolicy`] reached from `dSpaceCollide` through a
//! monomorphised `extern "C"` trampoline that catches panics and re-raises them after ODE returns.
//! This is the only module of the crate that writes `unsafe`.
// The one module that calls into ODE (docs/choices.md §4): every `unsafe` block carries a
// `// SAFETY:` comment.
#![allow(unsafe_code)]

use std::any::Any;
use std::ffi::{c_int, c_void, CStr};
use std::panic::{self, AssertUnwindSafe};
use std::ptr;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use nalgebra::{Matrix3, Vector3};

use super::ode_sys as ode;

/// Bytes in ODE's `dReal` (8: this crate needs the double-precision build, docs/batting-scene.md §3).
pub const REAL_BYTES: usize = std::mem::size_of::<ode::dReal>();
const _: () = assert!(REAL_BYTES == 8, "activepi needs ODE built with double precision (dReal = f64)");

/// The contact mode of every contact (docs/batting-scene.md §3.1 "contacts"): `dContactBounce | dContactSoftCFM |
/// dContactApprox1` (0x7014 in ODE 0.16).
const CONTACT_MODE: u32 = ode::dContactBounce | ode::dContactSoftCFM | ode::dContactApprox1;

/// The most contact points one pair may produce per collision pass.
pub const MAX_CONTACTS_PER_PAIR: usize = 64;

/// Runs `dInitODE2` once per process and checks the double-precision build (docs/choices.md §4), then makes
/// sure the calling thread has ODE's per-thread data.
fn init_ode() {
    static INIT: OnceLock<()> = OnceLock::new();
    INIT.get_or_init(|| {
        // SAFETY: called exactly once per process, before any other ODE call; the handlers are
        // plain C functions that only format their message and call `activepi_ode_report`.
        unsafe { ode::activepi_install_ode_handlers() };
        // SAFETY: called exactly once per process, before any other ODE call but the above.
        let ok = unsafe { ode::dInitODE2(0) };
        assert!(ok != 0, "dInitODE2 failed");
        let token: &CStr = c"ODE_double_precision";
        // SAFETY: ODE is initialised; `token` is NUL-terminated and outlives the call.
        let double = unsafe { ode::dCheckConfiguration(token.as_ptr()) };
        assert!(double == 1, "the linked ODE is not the double-precision build");
    });
    thread_local! {
        static THREAD_DATA: () = {
            // SAFETY: ODE is initialised; allocating per-thread data is allowed on any thread.
            let ok = unsafe { ode::dAllocateODEDataForThread(ode::dAllocateMaskAll as u32) };
            assert!(ok != 0, "dAllocateODEDataForThread failed");
        };
    }
    THREAD_DATA.with(|_| ());
}

/// ODE's messages so far in this process (docs/batting-scene.md §3.1 "ranges"): non-fatal
/// reports such as "LCP internal error", which ODE would otherwise print to stderr. Their count
/// and the last one are kept; nothing of a run depends on them.
static ODE_MESSAGES: std::sync::Mutex<(u64, Option<String>)> = std::sync::Mutex::new((0, None));

/// The number of ODE's non-fatal messages in this process so far, and the last one.
pub fn ode_messages() -> (u64, Option<String>) {
    ODE_MESSAGES.lock().map(|m| m.clone()).unwrap_or((0, None))
}

/// Called by `ode-wrapper/handlers.c` with each formatted ODE message. A message (kind 2) is
/// recorded; an error or internal error (kinds 0 and 1) is one ODE aborts the process after, since
/// its handler may not return into ODE otherwise: it is printed with what it means first.
#[no_mangle]
extern "C" fn activepi_ode_report(kind: c_int, num: c_int, text: *const std::ffi::c_char) {
    // SAFETY: handlers.c passes a NUL-terminated buffer that outlives the call.
    let text = unsafe { CStr::from_ptr(text) }.to_string_lossy().into_owned();
    if kind == 2 {
        if let Ok(mut m) = ODE_MESSAGES.lock() {
            m.0 += 1;
            m.1 = Some(format!("ODE message {num}: {text}"));
        }
    } else {
        let what = if kind == 0 { "error" } else { "internal error" };
        eprintln!(
            "activepi: ODE {what} {num}: {text}\nactivepi: ODE now aborts the process. The scene passed activepi's checks, so this is a gap in them: please report it with the scene's values (docs/batting-scene.md §3.1)."
        );
    }
}

/// A rigid body of a [`Sim`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Body(usize);

/// A collision geometry of a [`Sim`] (in its one space).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Geom(usize);

/// A hinge joint of a [`Sim`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Joint(usize);

/// A primitive shape, used both for a body's mass distribution and for its geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A capsule along its local z axis: `length` is the cylinder part (total length − 2·radius).
    Capsule {
        /// Radius, m.
        radius: f64,
        /// Length of the cylinder between the caps, m.
        length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// An axis-aligned box with side lengths `sides`.
    Cuboid {
        /// Side lengths along x, y and z, m.
        sides: Vector3<f64>,
    },
}

impl Shape {
    fn check(&self) {
        let ok = match *self {
            Shape::Capsule { radius, length } => positive(radius) && length.is_finite() && length >= 0.0,
            Shape::Sphere { radius } => positive(radius),
            Shape::Cuboid { sides } => sides.iter().all(|&s| positive(s)),
        };
        assert!(ok, "invalid shape {self:?} (dimensions must be finite and > 0)");
    }
}

fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

/// A hinge parameter (`dParamLoStop`, `dParamHiStop`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HingeParam {
    /// The low stop angle, in [−π, π].
    LoStop,
    /// The high stop angle, in [−π, π].
    HiStop,
}

/// The surface of the contacts between one pair, with mode `CONTACT_MODE` (docs/batting-scene.md §3.1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// Coulomb friction coefficient μ ≥ 0.
    pub mu: f64,
    /// Restitution in [0, 1].
    pub bounce: f64,
    /// Minimum incoming velocity for a bounce.
    pub bounce_vel: f64,
    /// Constraint force mixing of the contact (softness).
    pub soft_cfm: f64,
}

/// Everything `dWorldStep` integrates for one body, exactly as ODE stores it: position,
/// orientation quaternion (w, x, y, z) and rotation matrix, linear and angular velocity (the
/// pre-hit track).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyState {
    /// Centre of mass.
    pub position: Vector3<f64>,
    /// Unit quaternion (w, x, y, z).
    pub quaternion: [f64; 4],
    /// The rotation matrix as ODE's 3×4 row-major `dMatrix3` (padding included).
    pub rotation: [f64; 12],
    /// Linear velocity.
    pub linear_velocity: Vector3<f64>,
    /// Angular velocity.
    pub angular_velocity: Vector3<f64>,
}

impl BodyState {
    /// All 25 reals: position, linear and angular velocity, quaternion, rotation matrix.
    pub fn reals(&self) -> [f64; 25] {
        let (p, v, w, q, r) =
            (&self.position, &self.linear_velocity, &self.angular_velocity, &self.quaternion, &self.rotation);
        [
            p.x, p.y, p.z, v.x, v.y, v.z, w.x, w.y, w.z, q[0], q[1], q[2], q[3], r[0], r[1], r[2], r[3], r[4], r[5],
            r[6], r[7], r[8], r[9], r[10], r[11],
        ]
    }

    /// The bit patterns of all 25 reals, for bit-exact comparison.
    pub fn bits(&self) -> [u64; 25] {
        self.reals().map(f64::to_bits)
    }
}

/// What to do with the geometry pairs that `dSpaceCollide` reports (callbacks are traits
/// with default methods). A panic raised here surfaces as a Rust panic from [`Sim::collide`].
pub trait ContactPolicy {
    /// Whether the pair is collided at all. `connected` is true when both geoms have bodies that are
    /// joined by a non-contact joint. Default: skip connected bodies (docs/batting-scene.md §3.1 "filtering").
    fn admits(&mut self, _g1: Geom, _g2: Geom, connected: bool) -> bool {
        !connected
    }

    /// The surface for a touching pair (`points` ≥ 1 contact points, in `dCollide` order), or
    /// `None` to create no contact joints for it.
    fn surface(&mut self, g1: Geom, g2: Geom, points: usize) -> Option<Surface>;
}

/// One ODE world, its space and contact group, and the handles created in them.
pub struct Sim {
    world: ode::dWorldID,
    threading: ode::dThreadingImplementationID,
    space: ode::dSpaceID,
    contact_group: ode::dJointGroupID,
    bodies: Vec<ode::dBodyID>,
    geoms: Vec<ode::dGeomID>,
    joints: Vec<ode::dJointID>,
    contacts: Vec<ode::dContact>,
    max_contacts: usize,
    world_steps: u64,
    step_time: Option<Duration>,
    /// 0: the exact stepper `dWorldStep`; n > 0: `dWorldQuickStep` with n iterations.
    quick_iterations: u32,
    /// Set once a step leaves a body's state non-finite or beyond [`DIVERGED`]; the world is
    /// then never stepped, collided or read through a joint again (ODE's assertions abort on such
    /// states, docs/batting-scene.md §3.1 "ranges").
    diverged: bool,
}

/// The seed ODE's generator gets before every `dWorldQuickStep` (see `Sim::step_once`).
const QUICK_STEP_SEED: std::os::raw::c_ulong = 0;

/// Held around every `dWorldQuickStep` with its reseeding, so that no two threads share ODE's
/// generator at once.
static QUICK_STEP: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// The bound beyond which a body counts as diverged: a position of 10 km, a speed of 10 km/s or
/// an angular speed of 10⁵ rad/s, none of which a swing of metres and seconds reaches.
pub const DIVERGED: [f64; 3] = [1e4, 1e4, 1e5];

// SAFETY: a `Sim` exclusively owns its world, space, joint group and threading implementation;
// nothing else holds their pointers, and stepping uses the world's own threading implementation
// (not ODE's process-global one, docs/choices.md §4), so moving the whole tree to another thread is sound.
// ODE objects are not safe to touch from two threads at once, hence no `Sync`.
unsafe impl Send for Sim {}

/// Whether `body`'s position, velocity and angular velocity are finite and within [`DIVERGED`].
fn within_bounds(body: ode::dBodyID) -> bool {
    // SAFETY: the body is alive (every body of a `Sim` lives as long as its world); the getters
    // return pointers to at least three reals of the body's own storage.
    let [p, v, w] = unsafe {
        [read3(ode::dBodyGetPosition(body)), read3(ode::dBodyGetLinearVel(body)), read3(ode::dBodyGetAngularVel(body))]
    };
    [p, v, w].iter().zip(DIVERGED).all(|(x, bound)| x.iter().all(|c| c.is_finite() && c.abs() <= bound))
}

/// Context handed through `dSpaceCollide` to the trampoline.
struct CollideContext<'a, P> {
    sim: &'a mut Sim,
    policy: &'a mut P,
    panic: Option<Box<dyn Any + Send>>,
}

impl Sim {
    /// A world with `gravity`, its own threading implementation, a simple space and one contact
    /// group, in the creation order of docs/batting-scene.md §3.1 step 1; each touching pair yields at most
    /// `max_contacts` points (1..=[`MAX_CONTACTS_PER_PAIR`]).
    pub fn new(gravity: Vector3<f64>, max_contacts: usize) -> Self {
        assert!(gravity.iter().all(|g| g.is_finite()), "gravity {gravity:?} must be finite");
        assert!(
            (1..=MAX_CONTACTS_PER_PAIR).contains(&max_contacts),
            "max_contacts = {max_contacts} must be in 1..={MAX_CONTACTS_PER_PAIR}"
        );
        init_ode();
        // SAFETY: ODE is initialised; every pointer created here is stored in the returned `Sim`,
        // which frees them in `Drop`; the threading implementation outlives the world it serves.
        unsafe {
            let world = ode::dWorldCreate();
            ode::dWorldSetGravity(world, gravity.x, gravity.y, gravity.z);
            let threading = ode::dThreadingAllocateSelfThreadedImplementation();
            ode::dWorldSetStepThreadingImplementation(
                world,
                ode::dThreadingImplementationGetFunctions(threading),
                threading,
            );
            let space = ode::dSimpleSpaceCreate(ptr::null_mut());
            let contact_group = ode::dJointGroupCreate(0);
            Sim {
                world,
                threading,
                space,
                contact_group,
                bodies: Vec::new(),
                geoms: Vec::new(),
                joints: Vec::new(),
                contacts: vec![ode::dContact::default(); max_contacts],
                max_contacts,
                world_steps: 0,
                step_time: None,
                quick_iterations: 0,
                diverged: false,
            }
        }
    }

    /// Adds the static plane `normal · x = d` (`dCreatePlane`) to the space.
    pub fn create_plane(&mut self, normal: Vector3<f64>, d: f64) -> Geom {
        assert!(normal.iter().all(|n| n.is_finite()) && normal.norm() > 0.0 && d.is_finite());
        // SAFETY: the space is alive for as long as `self`.
        let g = unsafe { ode::dCreatePlane(self.space, normal.x, normal.y, normal.z, d) };
        self.register_geom(g)
    }

    /// A new body at the origin with `dBodyCreate`, then `dMass…Total(shape, mass)` and
    /// `dBodySetMass` (capsules along local z, ODE direction 3).
    pub fn create_body(&mut self, shape: Shape, mass: f64) -> Body {
        shape.check();
        assert!(positive(mass), "body mass {mass} must be finite and > 0");
        let mut m = ode::dMass::default();
        // SAFETY: the world is alive; `m` is a valid dMass on the stack for the calls that use it.
        let b = unsafe {
            let b = ode::dBodyCreate(self.world);
            match shape {
                Shape::Capsule { radius, length } => ode::dMassSetCapsuleTotal(&mut m, mass, 3, radius, length),
                Shape::Sphere { radius } => ode::dMassSetSphereTotal(&mut m, mass, radius),
                Shape::Cuboid { sides } => ode::dMassSetBoxTotal(&mut m, mass, sides.x, sides.y, sides.z),
            }
            ode::dBodySetMass(b, &m);
            b
        };
        self.bodies.push(b);
        Body(self.bodies.len() - 1)
    }

    /// Moves `body`'s centre to `p` (`dBodySetPosition`).
    pub fn set_position(&mut self, body: Body, p: Vector3<f64>) {
        assert!(p.iter().all(|x| x.is_finite()), "position {p:?} must be finite");
        // SAFETY: the handle indexes a body of this live world.
        unsafe { ode::dBodySetPosition(self.bodies[body.0], p.x, p.y, p.z) }
    }

    /// Sets `body`'s orientation (`dBodySetRotation`; `r` is written row-major into a `dMatrix3`).
    pub fn set_rotation(&mut self, body: Body, r: Matrix3<f64>) {
        assert!(r.iter().all(|x| x.is_finite()), "rotation {r:?} must be finite");
        let m: ode::dMatrix3 = [
            r[(0, 0)],
            r[(0, 1)],
            r[(0, 2)],
            0.0,
            r[(1, 0)],
            r[(1, 1)],
            r[(1, 2)],
            0.0,
            r[(2, 0)],
            r[(2, 1)],
            r[(2, 2)],
            0.0,
        ];
        // SAFETY: the body is alive and `m` holds the 12 reals ODE reads.
        unsafe { ode::dBodySetRotation(self.bodies[body.0], m.as_ptr()) }
    }

    /// `body`'s centre of mass position.
    pub fn position(&self, body: Body) -> Vector3<f64> {
        // SAFETY: the body is alive; ODE returns a pointer to its 3 (+1 padding) position reals.
        unsafe { read3(ode::dBodyGetPosition(self.bodies[body.0])) }
    }

    /// `body`'s orientation as a rotation matrix.
    pub fn rotation(&self, body: Body) -> Matrix3<f64> {
        // SAFETY: the body is alive; ODE returns a pointer to its 12-real dMatrix3.
        let m = unsafe { std::slice::from_raw_parts(ode::dBodyGetRotation(self.bodies[body.0]), 12) };
        Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10])
    }

    /// `body`'s full dynamic state, bit for bit.
    pub fn body_state(&self, body: Body) -> BodyState {
        let b = self.bodies[body.0];
        let mut state = BodyState {
            position: Vector3::zeros(),
            quaternion: [0.0; 4],
            rotation: [0.0; 12],
            linear_velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        };
        // SAFETY: the body is alive; ODE returns pointers to its own 3-real vectors, 4-real
        // quaternion and 12-real dMatrix3, which do not overlap the Rust arrays written here.
        unsafe {
            state.position = read3(ode::dBodyGetPosition(b));
            ptr::copy_nonoverlapping(ode::dBodyGetQuaternion(b), state.quaternion.as_mut_ptr(), 4);
            ptr::copy_nonoverlapping(ode::dBodyGetRotation(b), state.rotation.as_mut_ptr(), 12);
            state.linear_velocity = read3(ode::dBodyGetLinearVel(b));
            state.angular_velocity = read3(ode::dBodyGetAngularVel(b));
        }
        state
    }

    /// Writes `state` into `body` bit for bit: `dBodySetPosition` (which marks the body's geoms
    /// moved), then the quaternion and rotation matrix copied into the body's own storage (ODE's
    /// setters would renormalise the quaternion and change its last bits), then
    /// `dBodySetLinearVel` and `dBodySetAngularVel`.
    pub fn set_body_state(&mut self, body: Body, state: &BodyState) {
        assert!(state.reals().iter().all(|x| x.is_finite()), "body state {state:?} must be finite");
        let b = self.bodies[body.0];
        let (p, v, w) = (&state.position, &state.linear_velocity, &state.angular_velocity);
        // SAFETY: the body is alive. dBodyGetQuaternion and dBodyGetRotation return pointers into
        // the body's own heap-allocated, writable 4-real quaternion and 12-real dMatrix3 (ODE
        // declares them const only to discourage writes that bypass its setters); no ODE call is
        // running, and nothing derived from them is cached: geom AABBs are recomputed because
        // dBodySetPosition marked the geoms moved, and the step recomputes the world inertia.
        unsafe {
            ode::dBodySetPosition(b, p.x, p.y, p.z);
            ptr::copy_nonoverlapping(state.quaternion.as_ptr(), ode::dBodyGetQuaternion(b).cast_mut(), 4);
            ptr::copy_nonoverlapping(state.rotation.as_ptr(), ode::dBodyGetRotation(b).cast_mut(), 12);
            ode::dBodySetLinearVel(b, v.x, v.y, v.z);
            ode::dBodySetAngularVel(b, w.x, w.y, w.z);
        }
    }

    /// `body`'s mass and its inertia tensor about the centre of mass in the body frame
    /// (`dBodyGetMass`).
    pub fn body_mass(&self, body: Body) -> (f64, Matrix3<f64>) {
        let mut m = ode::dMass::default();
        // SAFETY: the body is alive and `m` is a writable dMass that ODE fills in.
        unsafe { ode::dBodyGetMass(self.bodies[body.0], &mut m) };
        let i = &m.I;
        (m.mass, Matrix3::new(i[0], i[1], i[2], i[4], i[5], i[6], i[8], i[9], i[10]))
    }

    /// Takes `body` out of the dynamics (`dBodyDisable`: `dWorldStep` leaves it where it is) or
    /// puts it back (`dBodyEnable`). Its geoms still collide.
    pub fn set_body_enabled(&mut self, body: Body, enabled: bool) {
        let b = self.bodies[body.0];
        // SAFETY: the body is alive.
        unsafe {
            if enabled {
                ode::dBodyEnable(b)
            } else {
                ode::dBodyDisable(b)
            }
        }
    }

    /// A new geometry of `shape` in the space (`dCreateCapsule`/`dCreateSphere`/`dCreateBox`).
    pub fn create_geom(&mut self, shape: Shape) -> Geom {
        shape.check();
        // SAFETY: the space is alive for as long as `self`.
        let g = unsafe {
            match shape {
                Shape::Capsule { radius, length } => ode::dCreateCapsule(self.space, radius, length),
                Shape::Sphere { radius } => ode::dCreateSphere(self.space, radius),
                Shape::Cuboid { sides } => ode::dCreateBox(self.space, sides.x, sides.y, sides.z),
            }
        };
        self.register_geom(g)
    }

    /// Attaches `geom` to `body` (`dGeomSetBody`).
    pub fn attach_geom(&mut self, geom: Geom, body: Body) {
        // SAFETY: both handles index live objects of this sim.
        unsafe { ode::dGeomSetBody(self.geoms[geom.0], self.bodies[body.0]) }
    }

    fn register_geom(&mut self, g: ode::dGeomID) -> Geom {
        self.geoms.push(g);
        let handle = Geom(self.geoms.len() - 1);
        // The tag is index + 1: an unset tag reads back as NULL, so no geom is tagged 0.
        // SAFETY: `g` is a live geom of this space; the tag is an integer, never dereferenced.
        unsafe { ode::dGeomSetData(g, (handle.0 + 1) as *mut c_void) };
        handle
    }

    /// A new hinge (`dJointCreateHinge`) attached to `body1` and `body2` (`None` = the static
    /// environment), `dJointAttach(j, body1, body2)`.
    pub fn create_hinge(&mut self, body1: Body, body2: Option<Body>) -> Joint {
        let b2 = body2.map_or(ptr::null_mut(), |b| self.bodies[b.0]);
        // SAFETY: the world and both bodies are alive; the joint belongs to no group.
        let j = unsafe {
            let j = ode::dJointCreateHinge(self.world, ptr::null_mut());
            ode::dJointAttach(j, self.bodies[body1.0], b2);
            j
        };
        self.joints.push(j);
        Joint(self.joints.len() - 1)
    }

    /// Sets the hinge anchor (`dJointSetHingeAnchor`).
    pub fn set_hinge_anchor(&mut self, joint: Joint, p: Vector3<f64>) {
        assert!(p.iter().all(|x| x.is_finite()), "hinge anchor {p:?} must be finite");
        // SAFETY: the joint is alive and attached.
        unsafe { ode::dJointSetHingeAnchor(self.joints[joint.0], p.x, p.y, p.z) }
    }

    /// Sets the hinge axis (`dJointSetHingeAxis`).
    pub fn set_hinge_axis(&mut self, joint: Joint, axis: Vector3<f64>) {
        assert!(axis.iter().all(|x| x.is_finite()) && axis.norm() > 0.0, "hinge axis {axis:?}");
        // SAFETY: the joint is alive and attached.
        unsafe { ode::dJointSetHingeAxis(self.joints[joint.0], axis.x, axis.y, axis.z) }
    }

    /// Sets a hinge parameter (`dJointSetHingeParam`); stops must lie in [−π, π].
    pub fn set_hinge_param(&mut self, joint: Joint, param: HingeParam, value: f64) {
        assert!(value.is_finite() && value.abs() <= std::f64::consts::PI, "hinge stop {value} must be in [-pi, pi]");
        let p = match param {
            HingeParam::LoStop => ode::dParamLoStop,
            HingeParam::HiStop => ode::dParamHiStop,
        };
        // SAFETY: the joint is alive; `p` is a hinge parameter constant.
        unsafe { ode::dJointSetHingeParam(self.joints[joint.0], p as c_int, value) }
    }

    /// The hinge angle (`dJointGetHingeAngle`): body 1 relative to body 2, zero at the pose in
    /// which the anchor was set.
    /// NaN once the world has diverged ([`Sim::diverged`]).
    pub fn hinge_angle(&self, joint: Joint) -> f64 {
        if self.diverged {
            return f64::NAN;
        }
        // SAFETY: the joint is alive.
        unsafe { ode::dJointGetHingeAngle(self.joints[joint.0]) }
    }

    /// The hinge angle rate (`dJointGetHingeAngleRate`); NaN once the world has diverged.
    pub fn hinge_angle_rate(&self, joint: Joint) -> f64 {
        if self.diverged {
            return f64::NAN;
        }
        // SAFETY: the joint is alive.
        unsafe { ode::dJointGetHingeAngleRate(self.joints[joint.0]) }
    }

    /// Adds torque about the hinge axis for the next step (`dJointAddHingeTorque`: +t on body 1,
    /// −t on body 2; ODE clears it after every step).
    pub fn add_hinge_torque(&mut self, joint: Joint, torque: f64) {
        assert!(torque.is_finite(), "hinge torque {torque} must be finite");
        // SAFETY: the joint is alive.
        unsafe { ode::dJointAddHingeTorque(self.joints[joint.0], torque) }
    }

    /// One collision pass (`dSpaceCollide`): for each admitted pair, `dCollide` with at most
    /// `max_contacts` points, then for each point in `dCollide` order the policy's surface,
    /// `dJointCreateContact` and `dJointAttach(j, body(g1), body(g2))` (docs/batting-scene.md §3.1). The contact
    /// joints live until the next [`Sim::step_world`]. A panic in the policy is re-raised here.
    /// Does nothing once the world has diverged.
    pub fn collide<P: ContactPolicy>(&mut self, policy: &mut P) {
        if self.diverged {
            return;
        }
        init_ode();
        let space = self.space;
        let mut ctx = CollideContext { sim: self, policy, panic: None };
        // SAFETY: `ctx` outlives the synchronous call and the trampoline's type matches it.
        unsafe {
            ode::dSpaceCollide(space, (&mut ctx as *mut CollideContext<P>).cast(), Some(near_callback::<P>));
        }
        if let Some(payload) = ctx.panic {
            panic::resume_unwind(payload);
        }
    }

    /// Destroys the contact joints of the current collision pass (`dJointGroupEmpty`), so that the
    /// pass can be redone.
    pub fn discard_contacts(&mut self) {
        // SAFETY: the contact group is alive; no step is using its joints.
        unsafe { ode::dJointGroupEmpty(self.contact_group) };
    }

    /// Steps with the iterative solver `dWorldQuickStep` and `iterations` iterations from now on, or
    /// with the exact `dWorldStep` (the default) for 0 (docs/batting-scene.md §3.1 "stepper").
    pub fn set_quick_step(&mut self, iterations: u32) {
        self.quick_iterations = iterations;
        if iterations > 0 {
            // SAFETY: the world is alive.
            unsafe { ode::dWorldSetQuickStepNumIterations(self.world, iterations as i32) };
        }
    }

    /// One call of the configured stepper. `dWorldQuickStep` reorders its constraint rows at
    /// random with ODE's one process-wide generator (`dRand`), so two identical steps differ by
    /// what ran before them, on any thread. To keep every run deterministic, each quick step holds
    /// a process-wide lock and reseeds that generator to [`QUICK_STEP_SEED`] first: quick steps
    /// of parallel jobs take turns (docs/batting-scene.md §3.1 "stepper").
    fn step_once(&mut self, dt: f64) -> i32 {
        if self.quick_iterations > 0 {
            let _turn = QUICK_STEP.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            // SAFETY: the world and contact group are alive; contact joints reference live
            // bodies; the lock makes this the only user of ODE's generator meanwhile.
            unsafe {
                ode::dRandSetSeed(QUICK_STEP_SEED);
                ode::dWorldQuickStep(self.world, dt)
            }
        } else {
            // SAFETY: the world and contact group are alive; contact joints reference live bodies.
            unsafe { ode::dWorldStep(self.world, dt) }
        }
    }

    /// Integrates one step of `dt` seconds with the exact solver (`dWorldStep`, docs/batting-scene.md §3;
    /// `dWorldQuickStep` after [`Sim::set_quick_step`]), then
    /// empties the contact group (`dJointGroupEmpty`) and checks every body's state (disabled
    /// ones included) against [`DIVERGED`]. Once diverged the world is not stepped again (the step still counts).
    pub fn step_world(&mut self, dt: f64) {
        assert!(positive(dt), "time step {dt} must be finite and > 0");
        if self.diverged {
            self.world_steps += 1;
            return;
        }
        let ok = if self.step_time.is_some() {
            let start = Instant::now();
            let ok = self.step_once(dt);
            *self.step_time.get_or_insert(Duration::ZERO) += start.elapsed();
            ok
        } else {
            self.step_once(dt)
        };
        assert!(ok != 0, "dWorldStep could not allocate its working memory");
        self.discard_contacts();
        self.world_steps += 1;
        self.diverged = !self.bodies.iter().all(|&b| within_bounds(b));
    }

    /// Whether a step has left a body non-finite or beyond [`DIVERGED`]: the world is then
    /// frozen, its hinges read NaN, and the scene reports the divergence instead of stepping on.
    pub fn diverged(&self) -> bool {
        self.diverged
    }

    /// The number of `dWorldStep` calls so far.
    pub fn world_steps(&self) -> u64 {
        self.world_steps
    }

    /// Starts timing every `dWorldStep` call (benchmark); off by default, so the hot path
    /// pays nothing otherwise.
    pub fn enable_step_timing(&mut self) {
        self.step_time.get_or_insert(Duration::ZERO);
    }

    /// Wall time spent inside `dWorldStep` since timing was enabled (`None` when it is off).
    pub fn step_time(&self) -> Option<Duration> {
        self.step_time
    }

    fn geom_handle(g: ode::dGeomID) -> Geom {
        // SAFETY: every geom of the space was tagged by `register_geom` with index + 1.
        let tag = unsafe { ode::dGeomGetData(g) } as usize;
        assert!(tag != 0, "geom without a Sim tag");
        Geom(tag - 1)
    }

    fn handle_pair<P: ContactPolicy>(&mut self, policy: &mut P, o1: ode::dGeomID, o2: ode::dGeomID) {
        let (g1, g2) = (Self::geom_handle(o1), Self::geom_handle(o2));
        // SAFETY: `o1` and `o2` are live geoms of this space, handed over by dSpaceCollide.
        let (b1, b2) = unsafe { (ode::dGeomGetBody(o1), ode::dGeomGetBody(o2)) };
        let connected = !b1.is_null()
            && !b2.is_null()
            // SAFETY: both bodies are alive.
            && unsafe { ode::dAreConnectedExcluding(b1, b2, ode::dJointTypeContact as c_int) } != 0;
        if !policy.admits(g1, g2, connected) {
            return;
        }
        let stride = std::mem::size_of::<ode::dContact>() as c_int;
        debug_assert!(self.contacts.len() >= self.max_contacts);
        // A pointer into the whole buffer: ODE writes every record's `geom`, not only the first's,
        // so the pointer's provenance must cover all of them (a `&mut contacts[0].geom` covers one).
        let records = self.contacts.as_mut_ptr();
        // SAFETY: `contacts` holds `max_contacts` dContact records; ODE writes at most that many
        // dContactGeom entries `stride` bytes apart, starting at the first record's `geom` field,
        // all inside the buffer `records` points to.
        let n = unsafe { ode::dCollide(o1, o2, self.max_contacts as c_int, &raw mut (*records).geom, stride) };
        let points = n.max(0) as usize;
        if points == 0 {
            return;
        }
        let Some(s) = policy.surface(g1, g2, points) else { return };
        for c in &mut self.contacts[..points] {
            c.surface.mode = CONTACT_MODE as c_int;
            c.surface.mu = s.mu;
            c.surface.bounce = s.bounce;
            c.surface.bounce_vel = s.bounce_vel;
            c.surface.soft_cfm = s.soft_cfm;
            // SAFETY: world, group and bodies are alive; ODE copies the contact record.
            unsafe {
                let j = ode::dJointCreateContact(self.world, self.contact_group, c);
                ode::dJointAttach(j, b1, b2);
            }
        }
    }
}

/// The `dNearCallback` for policy type `P`: runs the pair handling under `catch_unwind` and parks
/// a panic in the context so [`Sim::collide`] can re-raise it once ODE has returned.
unsafe extern "C" fn near_callback<P: ContactPolicy>(data: *mut c_void, o1: ode::dGeomID, o2: ode::dGeomID) {
    // SAFETY: `data` is the `CollideContext<P>` that `Sim::collide` passed, alive for the call.
    let ctx = unsafe { &mut *data.cast::<CollideContext<P>>() };
    if ctx.panic.is_some() {
        return;
    }
    let result = panic::catch_unwind(AssertUnwindSafe(|| ctx.sim.handle_pair(ctx.policy, o1, o2)));
    if let Err(payload) = result {
        ctx.panic = Some(payload);
    }
}

/// Reads a 3-vector from an ODE `dVector3` pointer.
///
/// # Safety
/// `p` must point to at least three readable reals.
unsafe fn read3(p: *const ode::dReal) -> Vector3<f64> {
    // SAFETY: guaranteed by the caller.
    unsafe { Vector3::new(*p, *p.add(1), *p.add(2)) }
}

impl Drop for Sim {
    fn drop(&mut self) {
        // SAFETY: each object is destroyed once, in the order ODE requires: contact group, space (with its
        // geoms), world (with its bodies and joints), then the threading implementation it used.
        unsafe {
            ode::dJointGroupDestroy(self.contact_group);
            ode::dSpaceDestroy(self.space);
            ode::dWorldDestroy(self.world);
            ode::dThreadingFreeImplementation(self.threading);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_body_beyond_the_bounds_freezes_the_world_and_its_hinges_read_nan() {
        let mut sim = Sim::new(Vector3::new(0.0, 0.0, -9.8), 4);
        let ball = sim.create_body(Shape::Sphere { radius: 0.1 }, 1.0);
        let hinge = sim.create_hinge(ball, None);
        sim.set_hinge_anchor(hinge, Vector3::zeros());
        sim.set_hinge_axis(hinge, Vector3::z());
        sim.step_world(0.01);
        assert!(!sim.diverged() && sim.hinge_angle(hinge).is_finite());
        let mut state = sim.body_state(ball);
        state.angular_velocity = Vector3::new(0.0, 0.0, 2.0 * DIVERGED[2]);
        sim.set_body_state(ball, &state);
        sim.step_world(0.01);
        assert!(sim.diverged());
        assert!(sim.hinge_angle(hinge).is_nan() && sim.hinge_angle_rate(hinge).is_nan());
        // Frozen: further steps count but leave the body where it is.
        let before = sim.body_state(ball).bits();
        sim.step_world(0.01);
        assert_eq!((sim.body_state(ball).bits(), sim.world_steps()), (before, 3));
    }

    /// Set in the child process of the test below, which then makes ODE's mass check fail.
    const TRIGGER: &str = "ACTIVEPI_TEST_TRIGGER_ODE_ASSERTION";

    #[test]
    fn an_ode_assertion_is_reported_through_rust_before_ode_aborts() {
        if std::env::var_os(TRIGGER).is_some() {
            // Finite and positive, so the wrapper's own checks pass; the inertia underflows to 0
            // and ODE's dMassCheck fails in dBodySetMass.
            let mut sim = Sim::new(Vector3::zeros(), 4);
            sim.create_body(Shape::Sphere { radius: 1e-200 }, 1e-300);
            return;
        }
        let name = "physics::sim::tests::an_ode_assertion_is_reported_through_rust_before_ode_aborts";
        let out = std::process::Command::new(std::env::current_exe().unwrap())
            .args(["--exact", name, "--nocapture", "--test-threads", "1"])
            .env(TRIGGER, "1")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "ODE aborts after its handler returns");
        assert!(stderr.contains("activepi: ODE internal error") && stderr.contains("dMassCheck"), "{stderr}");
    }
}
