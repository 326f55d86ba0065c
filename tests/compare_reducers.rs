//! keyslerp's reduction against glTF-Transform's `resample` (4.5.1, its
//! default tolerance) on the same assets: key counts, file sizes and the
//! largest error each output really has against the input's curve, measured
//! by the independent checker of `tests/common/players.rs` for slerp and
//! component-lerp players and in world space.
//!
//! glTF-Transform reduces keyslerp's dense 30 fps frames. keyslerp then
//! reduces the input with its bounds set to the errors glTF-Transform's
//! output was measured to have (per property and in world space; at least
//! 10⁻⁴° and 10⁻⁶ units, below which float32 keys cannot go), and must keep
//! fewer keys while staying within those bounds. The table is printed;
//! `scripts/compare-reducers.sh` shows it.
// The standard library's math is the independent reference in tests.
#![allow(clippy::disallowed_methods)]

mod common;

use std::path::{Path, PathBuf};

use common::players::{Measured, measure};
use rayon::prelude::*;

fn gltf_transform() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/js/node_modules/.bin/gltf-transform")
}

fn size(file: &Path) -> u64 {
    std::fs::metadata(file).unwrap().len()
}

/// Runs `gltf-transform resample` on `dense` with `tolerance`; the output.
fn gt_resample(dense: &Path, out: &Path, tolerance: Option<f64>) {
    let mut cmd = std::process::Command::new(gltf_transform());
    cmd.arg("resample").arg(dense).arg(out);
    if let Some(t) = tolerance {
        cmd.arg("--tolerance").arg(t.to_string());
    }
    let o = cmd.output().unwrap();
    assert!(
        o.status.success(),
        "{}: {}",
        dense.display(),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Bounds: rotation, translation, scale, value, world.
type Bounds = [(&'static str, f64); 5];

/// What `m` measured, per bound.
fn errors(m: &Measured) -> Bounds {
    let of = |p: &str| m.by_property.get(p).map_or(0.0, |e| e.max());
    [
        ("rotation", of("rotation")),
        ("translation", of("translation")),
        ("scale", of("scale")),
        ("value", of("weights")),
        ("world", m.world.max()),
    ]
}

/// Every error of `m` within `bounds`.
fn within(m: &Measured, bounds: &Bounds) -> bool {
    errors(m).iter().zip(bounds).all(|((_, e), (_, b))| e <= b)
}

/// keyslerp reduced to `bounds`, measured.
fn ours(input: &Path, out: &Path, bounds: &Bounds) -> Measured {
    let flags: Vec<String> = bounds.iter().map(|(k, b)| format!("--max-{k}-error={b:e}")).collect();
    let flags: Vec<&str> = flags.iter().map(String::as_str).collect();
    common::resample_ok(input, out, &flags);
    let m = measure(input, out, (30.0, 1.0), None);
    assert!(
        within(&m, bounds),
        "{}: {:?} over {bounds:?}",
        input.display(),
        errors(&m)
    );
    m
}

const ASSETS: [&str; 10] = [
    "AnimatedCube/AnimatedCube.gltf",
    "BoxAnimated/BoxAnimated.glb",
    "CesiumMan/CesiumMan.glb",
    "Fox/Fox.glb",
    "RiggedFigure/RiggedFigure.gltf",
    "RiggedSimple/RiggedSimple.gltf",
    "SimpleSkin/SimpleSkin.gltf",
    "BlenderIO_03_skinned_cylinder/03_skinned_cylinder.gltf",
    "RecursiveSkeletons/RecursiveSkeletons.glb",
    "SimpleMorph/SimpleMorph.gltf",
];

/// One asset's rows of the two tables, its key counts at glTF-Transform's
/// default tolerance (glTF-Transform's, keyslerp's), and where keyslerp
/// kept more keys than glTF-Transform at twice those errors.
struct Compared {
    first: String,
    second: String,
    keys: (usize, usize),
    more: Option<String>,
}

/// The comparison of the tables on the shared asset `name`, in `dir`.
fn compare(assets: &Path, dir: &Path, name: &str) -> Compared {
    let rot = |m: &Measured| {
        m.by_property
            .get("rotation")
            .map_or("–".into(), |p| format!("{:.2e} / {:.2e}", p.slerp, p.lerp))
    };
    let world = |m: &Measured| format!("{:.2e} / {:.2e}", m.world.slerp, m.world.lerp);
    let kb = |f: &Path| size(f) as f64 / 1024.0;
    let input = assets.join(name);
    let stem = common::asset_name(&input);
    let dense = dir.join(format!("{stem}-dense.glb"));
    common::resample_ok(&input, &dense, &[]);
    let all = common::players::key_count(&dense);

    // glTF-Transform at its default tolerance, and keyslerp bounded by
    // the errors its output was measured to have (at least 10⁻⁴° and
    // 10⁻⁶ units, where float32 keys end).
    let gt = dir.join(format!("{stem}-gt.glb"));
    gt_resample(&dense, &gt, None);
    let theirs = measure(&input, &gt, (30.0, 1.0), None);
    let floors = [1e-4, 1e-6, 1e-6, 1e-6, 1e-6];
    let mut bounds = errors(&theirs);
    for ((_, b), f) in bounds.iter_mut().zip(floors) {
        *b = b.max(f);
    }
    let at_theirs = dir.join(format!("{stem}-keyslerp.glb"));
    let m = ours(&input, &at_theirs, &bounds);
    let first = format!(
        "| {stem} | {} | {} | {:.1} | {} | {} | {} | {:.1} | {} | {} |\n",
        all,
        theirs.keys,
        kb(&gt),
        rot(&theirs),
        world(&theirs),
        m.keys,
        kb(&at_theirs),
        rot(&m),
        world(&m)
    );
    let keys = (theirs.keys, m.keys);

    // Both at twice those errors: glTF-Transform at the largest
    // tolerance whose output stays within them (bisected), keyslerp
    // reduced to them.
    for (_, b) in &mut bounds {
        *b *= 2.0;
    }
    let (mut lo, mut hi) = (1e-4f64, 1.0f64);
    let mut best = (theirs.keys, 1e-4, size(&gt));
    for step in 0..7 {
        let t = (lo * hi).sqrt();
        let out = dir.join(format!("{stem}-gt{step}.glb"));
        gt_resample(&dense, &out, Some(t));
        let m = measure(&input, &out, (30.0, 1.0), None);
        if within(&m, &bounds) {
            if m.keys < best.0 {
                best = (m.keys, t, size(&out));
            }
            lo = t;
        } else {
            hi = t;
        }
    }
    let at_bound = dir.join(format!("{stem}-keyslerp2.glb"));
    let m = ours(&input, &at_bound, &bounds);
    let second = format!(
        "| {stem} | {:.2e}, {:.2e} | {} ({:.1e}) | {:.1} | {} | {:.1} |\n",
        bounds[0].1,
        bounds[4].1,
        best.0,
        best.1,
        best.2 as f64 / 1024.0,
        m.keys,
        kb(&at_bound)
    );
    let more = (m.keys > best.0).then(|| format!("{name}: keyslerp {} keys, glTF-Transform {}", m.keys, best.0));
    Compared {
        first,
        second,
        keys,
        more,
    }
}

#[test]
fn fewer_keys_than_gltf_transform_at_equal_measured_error() {
    let Some(assets) = common::shared_assets() else { return };
    assert!(
        gltf_transform().is_file(),
        "npm ci in tests/js installs @gltf-transform/cli"
    );
    let dir = tempfile::tempdir().unwrap();
    // The assets on every processor (each runs glTF-Transform nine times),
    // their rows in the order of `ASSETS`.
    let compared: Vec<Compared> = ASSETS
        .par_iter()
        .map(|name| compare(&assets, dir.path(), name))
        .collect();
    let mut first = String::from(
        "| asset | dense keys | glTF-Transform keys | KB | rotation error ° (slerp / lerp) | world error (slerp / lerp) | keyslerp keys at those errors | KB | rotation error ° (slerp / lerp) | world error (slerp / lerp) |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut second = String::from(
        "| asset | bound: rotation °, world | glTF-Transform keys (tolerance) | KB | keyslerp keys | KB |\n|---|---|---|---|---|---|\n",
    );
    let (mut gt_keys, mut our_keys) = (0, 0);
    let mut more = Vec::new();
    for c in compared {
        first += &c.first;
        second += &c.second;
        gt_keys += c.keys.0;
        our_keys += c.keys.1;
        more.extend(c.more);
    }
    eprintln!("{first}\nkeys in all: glTF-Transform {gt_keys}, keyslerp {our_keys}\n\n{second}");
    assert!(our_keys < gt_keys, "glTF-Transform {gt_keys} keys, keyslerp {our_keys}");
    assert!(more.is_empty(), "{more:?}");
}
