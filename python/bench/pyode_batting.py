"""The canonical batting scene of docs/batting-scene.md §3.1, written directly on pyode (Debian's
``python3-pyode``, on the same libode as the Rust crate), for the benchmark only
(``bench_batting.py``, docs/python.md §7.6).

It follows the construction table and order of §3.1 call for call, simulates every sub-step with
ball and pin in the dynamics (no pre-hit track, no detachment) and draws the torque noise from
numpy. It is a plain port, not a tested reproduction: the benchmark prints its carry of the best
zero-noise swing beside the Rust scene's.
"""

from __future__ import annotations

import math
import sys

sys.path.append("/usr/lib/python3/dist-packages")  # Debian's python3-pyode, outside the venv
import ode  # noqa: E402

DT = 0.0075
HOLD = 10
FLIGHT_CAP = 400
ARM_Z = 0.35
L1, R1, M1 = 0.65, 0.05, 11.5
L2, R2, M2 = 0.35, 0.05, 6.2
PIN = (0.05, 0.05, 0.30, 7.5)
BALL_R, BALL_M = 0.1, 0.1
DISTANCE, ANGLE = 0.95, 0.05
ACTIONS = ((50.0, -35.0), (-50.0, 10.0))
NOISE_STD = 1.0
# ODE 0.16's dContactApprox1 is 0x7000 (it includes dContactApprox1_N); pyode's ContactApprox1
# constant predates that and is 0x3000, so the mode of docs/batting-scene.md §3.1 is spelt out.
APPROX1 = 0x7000
MODE = ode.ContactBounce | ode.ContactSoftCFM | APPROX1
SOFT_CFM, BOUNCE_VEL, MAX_POINTS = 1e-5, 0.01, 8
SURFACES = {"arm_ball": (0.3, 0.8), "ball_pin": (0.5, 0.0), "ground": (1.0, 0.1), "arm_pin": (0.5, 0.0)}


def pose_link(body: ode.Body, p, theta: float, length: float) -> None:
    """docs/batting-scene.md §3.1 "capsule pose": centre p + h(c, s, 0), rotation Rz(θ)·Ry(π/2)."""
    h = length / 2
    s, c = math.sin(theta), math.cos(theta)
    body.setPosition((p[0] + h * c, p[1] + h * s, p[2]))
    body.setRotation((0.0, -s, c, 0.0, c, s, -1.0, 0.0, 0.0))


class Scene:
    """One episode's world, built in the order of docs/batting-scene.md §3.1."""

    def __init__(self) -> None:
        self.world = ode.World()
        self.world.setGravity((0, 0, -9.8))
        self.space = ode.SimpleSpace()
        self.contacts = ode.JointGroup()
        self.ground = ode.GeomPlane(self.space, (0, 0, 1), 0)
        self.link1, self.g1 = self._link(L1, R1, M1, (0.0, 0.0, ARM_Z))
        self.link2, self.g2 = self._link(L2, R2, M2, (L1, 0.0, ARM_Z))
        self.j1 = self._hinge(self.link1, ode.environment, (0, 0, ARM_Z), 0.0, math.pi / 4)
        self.j2 = self._hinge(self.link2, self.link1, (L1, 0, ARM_Z), -math.pi / 4, math.pi / 4)
        phi1 = math.pi / 4
        pose_link(self.link1, (0.0, 0.0, ARM_Z), phi1, L1)
        pose_link(self.link2, (L1 * math.cos(phi1), L1 * math.sin(phi1), ARM_Z), phi1, L2)
        x, y = DISTANCE * math.cos(ANGLE), DISTANCE * math.sin(ANGLE)
        w, d, h, m = PIN
        self.pin = ode.Body(self.world)
        mass = ode.Mass()
        mass.setBoxTotal(m, w, d, h)
        self.pin.setMass(mass)
        self.pin.setPosition((x, y, h / 2))
        self.gpin = ode.GeomBox(self.space, (w, d, h))
        self.gpin.setBody(self.pin)
        self.ball = ode.Body(self.world)
        mass = ode.Mass()
        mass.setSphereTotal(BALL_M, BALL_R)
        self.ball.setMass(mass)
        self.ball.setPosition((x, y, h + BALL_R))
        self.gball = ode.GeomSphere(self.space, BALL_R)
        self.gball.setBody(self.ball)
        self.start = (x, y)
        self.arm = {id(self.g1), id(self.g2)}
        self.substeps = 0
        self.hit_substep = None
        self.landing = None

    def _link(self, length, radius, total, p):
        body = ode.Body(self.world)
        mass = ode.Mass()
        mass.setCappedCylinderTotal(total, 3, radius, length - 2 * radius)
        body.setMass(mass)
        pose_link(body, p, 0.0, length)
        geom = ode.GeomCapsule(self.space, radius, length - 2 * radius)
        geom.setBody(body)
        return body, geom

    def _hinge(self, body, other, anchor, lo, hi):
        joint = ode.HingeJoint(self.world)
        joint.attach(body, other)
        joint.setAnchor(anchor)
        joint.setAxis((0, 0, 1))
        joint.setParam(ode.ParamLoStop, lo)
        joint.setParam(ode.ParamHiStop, hi)
        return joint

    def _surface(self, a, b) -> str:
        ids = {id(a), id(b)}
        if id(self.ground) in ids:
            return "ground"
        if id(self.gball) in ids:
            return "arm_ball" if ids & self.arm else "ball_pin"
        return "arm_pin"

    def _near(self, _, a, b) -> None:
        if {id(a), id(b)} == self.arm:  # link 1 and link 2 share joint 2
            return
        kind = self._surface(a, b)
        found = ode.collide(a, b)[:MAX_POINTS]
        if found and kind == "arm_ball" and self.hit_substep is None:
            self.hit_substep = self.substeps
        if found and kind == "ground" and id(self.gball) in (id(a), id(b)) and self.hit_substep is not None:
            if self.landing is None:
                self.landing = self.ball.getPosition()
        mu, bounce = SURFACES[kind]
        for c in found:
            c.setMode(MODE)
            c.setMu(mu)
            c.setBounce(bounce)
            c.setBounceVel(BOUNCE_VEL)
            c.setSoftCFM(SOFT_CFM)
            joint = ode.ContactJoint(self.world, self.contacts, c)
            joint.attach(a.getBody(), b.getBody())

    def substep(self, torques) -> None:
        self.substeps += 1
        self.j1.addTorque(torques[0])
        self.j2.addTorque(torques[1])
        self.space.collide(None, self._near)
        self.world.step(DT)
        self.contacts.empty()

    def state(self):
        return (self.j1.getAngle(), self.j1.getAngleRate(), self.j2.getAngle(), self.j2.getAngleRate())

    def carry(self) -> float:
        """The flight to the landing (at most FLIGHT_CAP sub-steps) and the carry; 0 without a hit."""
        if self.hit_substep is None:
            return 0.0
        for _ in range(FLIGHT_CAP):
            if self.landing is not None:
                break
            self.substep((0.0, 0.0))
        x, y, _ = self.landing if self.landing is not None else self.ball.getPosition()
        return math.hypot(x - self.start[0], y - self.start[1])


def episode(actions, deltas) -> float:
    """One episode of decision steps `actions` (0 = a1, 1 = a2) with noise `deltas` (one (δ1, δ2)
    per step); returns the carry."""
    scene = Scene()
    for a, (d1, d2) in zip(actions, deltas):
        f1, f2 = ACTIONS[a]
        torques = (f1 + NOISE_STD * d1, f2 + NOISE_STD * d2)
        for _ in range(HOLD):
            scene.substep(torques)
        scene.state()
    return scene.carry()
