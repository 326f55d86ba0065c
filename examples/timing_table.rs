//! Prints how Minkowski slerp retimes a few segments relative to Euclidean
//! slerp (the table in the README).
//!
//!     cargo run --example timing_table

use glam::{DQuat, DVec3};
use keyslerp::math::Segment;
use keyslerp::math::minkowski::{Axis, Hemisphere, arc_angle, split_norm, time_at_arc_fraction};

fn rot(axis: DVec3, deg: f64) -> DQuat {
    DQuat::from_axis_angle(axis.normalize(), deg.to_radians())
}

/// The table, as Markdown.
pub fn table() -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let cases = [
        ("identity → 80° about y", DQuat::IDENTITY, rot(DVec3::Y, 80.0), Axis::X),
        ("identity → 80° about y", DQuat::IDENTITY, rot(DVec3::Y, 80.0), Axis::Y),
        ("30° → 60° about y", rot(DVec3::Y, 30.0), rot(DVec3::Y, 60.0), Axis::X),
        (
            "identity → 60° about (1,1,1)",
            DQuat::IDENTITY,
            rot(DVec3::ONE, 60.0),
            Axis::X,
        ),
        (
            "100° → 170° about y",
            rot(DVec3::Y, 100.0),
            rot(DVec3::Y, 170.0),
            Axis::X,
        ),
    ];
    out.push_str(
        "| segment | timelike axis | N0 → N1 | arc covered at t = 0.25 / 0.5 / 0.75 | t at half the arc | speed at start : end |\n",
    );
    out.push_str("|---|---|---|---|---|---|\n");
    for (name, h0, h1, axis) in cases {
        let s = Segment::minkowski(h0, h1, axis, Hemisphere::Euclidean).unwrap();
        let omega = arc_angle(&s, 1.0);
        let covered: Vec<String> = [0.25, 0.5, 0.75]
            .iter()
            .map(|&t| format!("{:.0}%", 100.0 * arc_angle(&s, t) / omega))
            .collect();
        let lo = time_at_arc_fraction(&s, 0.5);
        let (n0, n1) = (split_norm(h0, axis), split_norm(h1, axis));
        // The speeds at the ends, measured by one-sided differences of the arc.
        let h = 1e-7;
        let ends = (arc_angle(&s, h) / h) / ((omega - arc_angle(&s, 1.0 - h)) / h);
        let _ = writeln!(
            out,
            "| {name} | {axis} | {n0:.3} → {n1:.3} | {} | {lo:.3} | {:.2} : 1 |",
            covered.join(" / "),
            ends
        );
    }
    out
}

#[allow(dead_code)]
fn main() {
    print!("{}", table());
}
