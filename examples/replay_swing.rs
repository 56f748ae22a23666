//! Replays one batting swing on the canonical scene and writes its picture.
//!
//! The swing is the scene's ceiling: a2 four times, then a1 (brake the shoulder so that the elbow
//! whips through), with no torque noise. The example prints the hit and the carry and writes a
//! top view to `swing.svg` in the system's temporary directory (or to the path given as the first
//! argument).
//!
//! Run it with `cargo run --release --example replay_swing [-- FILE.svg]`.

use activepi::environments::batting::{replay, Noise};
use activepi::physics::scene_config::SceneConfig;
use activepi::report::files::write_atomic;
use activepi::report::swing::swing_svg;

fn main() {
    let config = SceneConfig::default();
    let actions = [1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0]; // a2 × 4, then a1 (0-based indices)
    let swing = replay(&config, &actions, &Noise::Zero).expect("the canonical scene is valid");
    let hit = swing.hit.expect("this swing reaches the ball");
    println!("first hit at decision step {} (sub-step {}), carry {:.4} m", hit.decision_step, hit.substep, swing.carry);
    assert_eq!(hit.decision_step, 4);
    let path = std::env::args().nth(1).map_or_else(|| std::env::temp_dir().join("swing.svg"), Into::into);
    write_atomic(&path, swing_svg(&swing, &config, "2,2,2,2,1,1,1,1,1,1,1,1").as_bytes())
        .expect("the picture is written");
    println!("wrote {}", path.display());
}
