//! The picture of one batting swing seen from above (docs/batting-scene.md §3.1), for
//! `activepi batting simulate --svg` and `examples/replay_swing.rs`.

use std::fmt::Write as _;

use crate::environments::batting::Replay;
use crate::physics::scene_config::SceneConfig;

/// Draw every this many sub-steps' arm pose.
pub const SVG_POSE_EVERY: usize = 5;

/// A top view of a replayed swing as an SVG document: the arm's pose every
/// [`SVG_POSE_EVERY`] sub-steps (fading in over time), the ball's path, the pin, the ball's start
/// and the landing point, titled with `actions`, the hit step and the carry.
pub fn swing_svg(r: &Replay, config: &SceneConfig, actions: &str) -> String {
    let t = &r.trace;
    let mut points: Vec<[f64; 2]> = t.arm.iter().flatten().map(|p| [p.x, p.y]).collect();
    points.extend(t.ball.iter().map(|p| [p.x, p.y]));
    points.push([0.0, 0.0]);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &points {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let margin = 0.2;
    let (mut w, h) = (hi[0] - lo[0] + 2.0 * margin, hi[1] - lo[1] + 2.0 * margin);
    if w < 0.75 * h {
        lo[0] -= (0.75 * h - w) / 2.0;
        w = 0.75 * h;
    }
    let scale = 700.0 / w.max(h);
    let (pw, ph) = (w * scale, h * scale + 30.0);
    let px = |x: f64| (x - lo[0] + margin) * scale;
    let py = |y: f64| (hi[1] + margin - y) * scale + 30.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{pw:.0}" height="{ph:.0}" viewBox="0 0 {pw:.1} {ph:.1}">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let title = match r.hit {
        Some(hit) => format!("actions {actions}: hit at step {}, carry {:.3} m", hit.decision_step, r.carry),
        None => format!("actions {actions}: no hit"),
    };
    let _ = writeln!(s, r#"<text x="10" y="20" font-family="sans-serif" font-size="14">{title}</text>"#);
    let poses = t.arm.len().max(1) as f64;
    for (i, arm) in t.arm.iter().enumerate().step_by(SVG_POSE_EVERY) {
        let opacity = 0.15 + 0.85 * i as f64 / poses;
        let _ = writeln!(
            s,
            r#"<polyline points="{:.1},{:.1} {:.1},{:.1} {:.1},{:.1}" fill="none" stroke="gray" stroke-width="3" stroke-opacity="{opacity:.2}"/>"#,
            px(arm[0].x),
            py(arm[0].y),
            px(arm[1].x),
            py(arm[1].y),
            px(arm[3].x),
            py(arm[3].y)
        );
    }
    let path: Vec<String> = t.ball.iter().map(|p| format!("{:.1},{:.1}", px(p.x), py(p.y))).collect();
    let _ = writeln!(s, r#"<polyline points="{}" fill="none" stroke="steelblue" stroke-width="2"/>"#, path.join(" "));
    let (pin_w, pin_d) = (config.pin.width * scale, config.pin.depth * scale);
    let _ = writeln!(
        s,
        r#"<rect x="{:.1}" y="{:.1}" width="{pin_w:.1}" height="{pin_d:.1}" fill="saddlebrown"/>"#,
        px(r.pin.x) - pin_w / 2.0,
        py(r.pin.y) - pin_d / 2.0
    );
    let _ = writeln!(
        s,
        r#"<circle cx="{:.1}" cy="{:.1}" r="{:.1}" fill="none" stroke="steelblue" stroke-dasharray="3,2"/>"#,
        px(r.ball_start.x),
        py(r.ball_start.y),
        config.ball.radius * scale
    );
    let _ = writeln!(s, r#"<circle cx="{:.1}" cy="{:.1}" r="4" fill="black"/>"#, px(0.0), py(0.0));
    if let Some(p) = r.landing {
        let _ = writeln!(s, r#"<circle cx="{:.1}" cy="{:.1}" r="6" fill="crimson"/>"#, px(p.x), py(p.y));
    }
    s.push_str("</svg>\n");
    s
}
