//! Every shared asset resampled in Minkowski space (fixed timelike axes,
//! with --on-invalid euclidean for tracks that cross the light cone). Each
//! output frame must lie on the Euclidean great arc of its segment, and the
//! speed along a segment must follow the Minkowski timing law, so that the
//! angular speeds at a segment's ends are in the ratio |N0|/|N1|. The split
//! norm N and the segment classification are computed here from the
//! definitions, independently of the crate.
// The standard library's math is the independent reference in tests.
#![allow(clippy::disallowed_methods)]

mod common;

use common::*;
use glam::DQuat;
use gltf::animation::{Interpolation, Property};

/// N of a unit key for timelike axis `axis` (0 = x, 1 = y, 2 = z): w² + h_c² − the other two.
fn split_norm(q: DQuat, axis: usize) -> f64 {
    let h = [q.x, q.y, q.z];
    q.w * q.w + h[axis] * h[axis] - h[(axis + 1) % 3].powi(2) - h[(axis + 2) % 3].powi(2)
}

/// Whether the segment h0 → h1' (h1' already in h0's hemisphere) has a
/// Minkowski path: both keys off the light cone, on one sheet, c > −1.
fn has_path(h0: DQuat, h1: DQuat, axis: usize) -> bool {
    let (n0, n1) = (split_norm(h0, axis), split_norm(h1, axis));
    if n0.abs() <= 1e-6 || n1.abs() <= 1e-6 || n0 * n1 < 0.0 {
        return false;
    }
    let h = |q: DQuat| {
        let v = [q.x, q.y, q.z];
        [q.w, v[axis], v[(axis + 1) % 3], v[(axis + 2) % 3]]
    };
    let (a, b) = (h(h0), h(h1));
    let bil = a[0] * b[0] + a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    n0.signum() * bil / (n0.abs() * n1.abs()).sqrt() > -1.0 + 1e-6
}

fn angle(a: DQuat, b: DQuat) -> f64 {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    2.0 * (a - b).length().atan2((a + b).length())
}

#[derive(Default, Debug)]
struct Tally {
    frames: usize,
    law_segments: usize,
    euclidean_segments: usize,
}

fn check_asset(input: &std::path::Path, output: &std::path::Path, axis: usize, fps: f64, tally: &mut Tally) {
    let (a, b) = (load(input), load(output));
    for anim in 0..a.animation_count() {
        for (c, (ic, oc)) in a.channels(anim).iter().zip(b.channels(anim)).enumerate() {
            if ic.property != Property::Rotation || ic.interpolation != Interpolation::Linear {
                continue;
            }
            let at = format!("{}: animations[{anim}].channels[{c}]", output.display());
            let keys: Vec<DQuat> = (0..ic.times.len())
                .map(|k| DQuat::from_slice(ic.key(k)).normalize())
                .collect();
            let frames: Vec<(f64, DQuat)> = (0..oc.times.len())
                .map(|i| (oc.times[i], DQuat::from_slice(oc.key(i))))
                .collect();
            for k in 0..keys.len().saturating_sub(1) {
                let (t0, t1) = (ic.times[k], ic.times[k + 1]);
                let h0 = keys[k];
                let h1 = if h0.dot(keys[k + 1]) < 0.0 {
                    -keys[k + 1]
                } else {
                    keys[k + 1]
                };
                let inside: Vec<(f64, DQuat)> = frames.iter().copied().filter(|&(t, _)| t > t0 && t < t1).collect();
                // On the great arc from h0 to h1': f = λ h0 + μ h1', λ, μ ≥ 0.
                let g = h0.dot(h1);
                let det = 1.0 - g * g;
                for &(t, f) in &inside {
                    let f = if f.dot(h0) < 0.0 { -f } else { f };
                    tally.frames += 1;
                    if det < 1e-6 {
                        assert!(angle(f, h0) < 1e-3, "{at}: frame at {t} off a tiny segment");
                        continue;
                    }
                    let lambda = (f.dot(h0) - g * f.dot(h1)) / det;
                    let mu = (f.dot(h1) - g * f.dot(h0)) / det;
                    let residual = (f - (h0 * lambda + h1 * mu)).length();
                    assert!(
                        residual < 1e-6,
                        "{at}: frame at t = {t} is {residual} off the arc of segment {k}"
                    );
                    // float32 frames carry ~6e-8 per component; λ, μ amplify it by 1/det.
                    assert!(
                        lambda > -1e-7 / det && mu > -1e-7 / det,
                        "{at}: frame at t = {t} outside segment {k}: {lambda}, {mu}"
                    );
                }
                let omega = angle(h0, h1);
                let (n0, n1) = (split_norm(h0, axis), split_norm(h1, axis));
                if inside.len() < 12 || omega < 2f64.to_radians() || n0.abs().min(n1.abs()) < 0.05 {
                    continue;
                }
                // Speed over the first and the last step inside the segment,
                // against |N| at the step's middle: the timing law
                // ψ' = K |N(ĥ(t))|, in the limit the end ratio |N0|/|N1|.
                let step = |i: usize| {
                    let (p, q) = (inside[i].1, inside[i + 1].1);
                    let v = angle(p, q) * fps;
                    let mid = (p + if p.dot(q) < 0.0 { -q } else { q }).normalize();
                    (v, split_norm(mid, axis).abs())
                };
                let (v_first, n_first) = step(0);
                let (v_last, n_last) = step(inside.len() - 2);
                let ratio = v_first / v_last;
                if has_path(h0, h1, axis) {
                    let want = n_first / n_last;
                    assert!(
                        (ratio / want - 1.0).abs() < 2e-3,
                        "{at}: segment {k}: speed ratio {ratio}, |N| ratio {want}"
                    );
                    // The first and last steps sit within 1/fps of the keys;
                    // the end ratio |N0|/|N1| differs from the step ratio by
                    // how much |N| changes over that distance.
                    let ends = n0.abs() / n1.abs();
                    let slack = (n_first / n0.abs()).ln().abs() + (n_last / n1.abs()).ln().abs() + 2e-3;
                    assert!(
                        (ratio / ends).ln().abs() < slack,
                        "{at}: segment {k}: speed ratio {ratio}, |N0|/|N1| {ends}"
                    );
                    tally.law_segments += 1;
                } else {
                    // No Minkowski path: the segment fell back to Euclidean slerp, at constant speed.
                    assert!(
                        (ratio - 1.0).abs() < 2e-3,
                        "{at}: segment {k} (no path) speed ratio {ratio}"
                    );
                    tally.euclidean_segments += 1;
                }
            }
        }
    }
}

#[test]
fn minkowski_frames_stay_on_the_arc_and_follow_the_timing_law() {
    let Some(assets) = shared_assets() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut tally = Tally::default();
    for input in gltf_files(&assets) {
        for (axis, name) in [(0, "x"), (2, "z")] {
            let output = dir.path().join(format!("{}-{name}.glb", asset_name(&input)));
            let options = [
                "--fps",
                "600",
                "--space",
                "minkowski",
                "--timelike-axis",
                name,
                "--on-invalid",
                "euclidean",
            ];
            resample_ok(&input, &output, &options);
            check_asset(&input, &output, axis, 600.0, &mut tally);
        }
    }
    eprintln!("{tally:?}");
    assert!(tally.frames > 100_000, "{tally:?}");
    assert!(tally.law_segments > 100, "{tally:?}");
    assert!(tally.euclidean_segments > 5, "{tally:?}");
}
