//! The linked ODE is the double-precision build (docs/batting-scene.md §3; Debian's libode-dev is
//! built with dDOUBLE), seen in what it computes rather than in what it reports: a free fall
//! integrated for 1,000 sub-steps matches the exact semi-implicit Euler value to 1e-9 m, where a
//! single-precision build would be off by about 1e-5 m.

use activepi::physics::sim::{Shape, Sim};
use nalgebra::Vector3;

#[test]
fn a_free_fall_keeps_double_precision() {
    let (g, dt, n, z0) = (9.81, 0.0075, 1000u32, 100.0);
    let mut sim = Sim::new(Vector3::new(0.0, 0.0, -g), 4);
    let ball = sim.create_body(Shape::Sphere { radius: 0.05 }, 0.2);
    sim.set_position(ball, Vector3::new(0.0, 0.0, z0));
    for _ in 0..n {
        sim.step_world(dt);
    }
    // ODE's step is semi-implicit Euler: v_k = −g·k·dt, z_n = z0 − g·dt²·n(n + 1)/2.
    let exact = z0 - g * dt * dt * f64::from(n * (n + 1)) / 2.0;
    let z = sim.position(ball).z;
    assert!((z - exact).abs() < 1e-9, "z = {z}, exact {exact}: off by {:e}", (z - exact).abs());
    assert_eq!(sim.world_steps(), u64::from(n));
}
