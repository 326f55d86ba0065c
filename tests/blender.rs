//! Blender round trip: keyslerp output imported with Blender's own glTF
//! importer (Blender as a Python module, `bpy`) plays back, at every frame
//! and between frames, what the glTF specification says the input shows.
//! Blender lerps quaternion components between keys, so this only holds
//! for dense, sign-continuous frames; the same check on the raw input fails.
//!
//! The interpreter is `$KEYSLERP_BLENDER_PYTHON`, or the venv that
//! scripts/test.sh installs. Under `CI=true` a missing Blender is a failure.
// The standard library's math is the independent reference in tests.
#![allow(clippy::disallowed_methods)]

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::*;
use glam::DQuat;
use gltf::animation::Property;

fn blender_python() -> Option<PathBuf> {
    let path = std::env::var_os("KEYSLERP_BLENDER_PYTHON")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| Path::new(&h).join(".cache/keyslerp/bpy-5.0.1/bin/python")))?;
    if path.is_file() {
        return Some(path);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!(
            "Blender (bpy) not found at {}; scripts/test.sh installs it",
            path.display()
        );
    }
    eprintln!(
        "note: Blender (bpy) not found at {}; Blender tests skipped outside CI",
        path.display()
    );
    None
}

/// Samples every animated object's rotation as Blender plays it:
/// object name → [(t, quaternion)], every `step` frames.
fn blender_rotations(python: &Path, file: &Path, fps: u32, step: f64) -> BTreeMap<String, Vec<(f64, DQuat)>> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/blender/sample_rotations.py");
    let out = tempfile::NamedTempFile::new().unwrap();
    let status = std::process::Command::new(python)
        .arg(script)
        .arg(file)
        .arg(fps.to_string())
        .arg(step.to_string())
        .arg(out.path())
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "Blender failed on {}: {}",
        file.display(),
        String::from_utf8_lossy(&status.stderr)
    );
    let json: BTreeMap<String, Vec<[f64; 5]>> = serde_json::from_slice(&std::fs::read(out.path()).unwrap()).unwrap();
    json.into_iter()
        .map(|(k, v)| {
            (
                k,
                v.into_iter()
                    .map(|s| (s[0], DQuat::from_xyzw(s[1], s[2], s[3], s[4])))
                    .collect(),
            )
        })
        .collect()
}

fn angle_deg(a: DQuat, b: DQuat) -> f64 {
    2.0 * a.dot(b).abs().min(1.0).acos().to_degrees()
}

/// Largest angle, over every object Blender animates that is a named glTF
/// node with a rotation channel in animation 0, between Blender's playback
/// of `played` and the specification's evaluation (slerp) of `reference`;
/// also the number of samples compared.
fn worst_error(python: &Path, reference: &Path, played: &Path, fps: u32, step: f64) -> (f64, usize) {
    let loaded = load(reference);
    let channels = loaded.channels(0);
    let names: Vec<Option<String>> = loaded.doc.nodes().map(|n| n.name().map(str::to_string)).collect();
    let mut worst: f64 = 0.0;
    let mut count = 0;
    for (object, samples) in blender_rotations(python, played, fps, step) {
        let Some(channel) = channels
            .iter()
            .find(|c| c.property == Property::Rotation && names[c.node].as_deref() == Some(object.as_str()))
        else {
            continue;
        };
        for (t, q) in samples {
            let want = DQuat::from_slice(&channel.evaluate(t));
            worst = worst.max(angle_deg(q, want));
            count += 1;
        }
    }
    (worst, count)
}

/// The samples, and the shared assets whose animation 0 rotates named nodes
/// that are not skin joints (Blender names other objects after their
/// meshes).
fn rotating_files() -> Vec<PathBuf> {
    let samples = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples");
    let mut files = vec![samples.join("sign-flips.gltf"), samples.join("step-and-cubic.glb")];
    if let Some(assets) = shared_assets() {
        for f in [
            "AnimatedCube/AnimatedCube.gltf",
            "BlenderIO_01_cs_rotate/01_cs_rotate.gltf",
            "BlenderIO_06_parent-inverse-anim/06_parent-inverse-anim.gltf",
        ] {
            files.push(assets.join(f));
        }
    }
    files
}

#[test]
fn blender_plays_resampled_rotations_as_slerp() {
    let Some(python) = blender_python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let files = rotating_files();
    let fps = 60;
    for input in files {
        assert!(input.is_file(), "{}", input.display());
        let out = dir.path().join(format!("{}.glb", asset_name(&input)));
        let st = keyslerp()
            .arg("resample")
            .arg(&input)
            .arg("-o")
            .arg(&out)
            .args(["--fps", "60", "-q"])
            .status()
            .unwrap();
        assert!(st.success());
        // At every frame Blender shows what the input specifies there.
        let (at_frames, n) = worst_error(&python, &input, &out, fps, 1.0);
        assert!(n > 0, "{}: no object compared", input.display());
        assert!(at_frames < 0.01, "{}: {at_frames}° at frames", input.display());
        // Between frames its component lerp is what a slerp player shows for
        // the same file: within 0.05° for the fastest sample (180° in 0.1 s,
        // 30° per frame at 60 fps, where nlerp is 0.033° off).
        let (between, _) = worst_error(&python, &out, &out, fps, 0.25);
        assert!(between < 0.05, "{}: {between}° between frames", input.display());
    }
}

#[test]
fn blender_plays_reduced_keys_within_the_bound() {
    // Keys reduced on the frame grid (integer frames for Blender) to 0.05°
    // for both kinds of players: Blender, which lerps components, plays the
    // input's curve within the bound at every frame, with far fewer keys.
    // (Reduced for slerp players only, sign-flips.gltf is 8° off in Blender.)
    let Some(python) = blender_python() else { return };
    let dir = tempfile::tempdir().unwrap();
    for input in rotating_files() {
        let out = dir.path().join(format!("{}.glb", asset_name(&input)));
        resample_ok(
            &input,
            &out,
            &["--fps", "60", "--key-times", "frames", "--max-rotation-error", "0.05"],
        );
        let dense = dir.path().join("dense.glb");
        resample_ok(&input, &dense, &["--fps", "60"]);
        let keys = players::key_count;
        assert!(keys(&out) < keys(&dense), "{}: no key removed", input.display());
        let (at_frames, n) = worst_error(&python, &input, &out, 60, 1.0);
        assert!(n > 0, "{}: no object compared", input.display());
        assert!(at_frames <= 0.05, "{}: {at_frames}° at frames", input.display());
    }
    // The control: reduced for slerp players only, the fast sample's keys
    // lie far apart, and Blender's component lerp is far off between them.
    let input = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/sign-flips.gltf");
    let out = dir.path().join("slerp-only.glb");
    resample_ok(
        &input,
        &out,
        &[
            "--fps",
            "60",
            "--key-times",
            "frames",
            "--max-rotation-error",
            "0.05",
            "--players",
            "slerp",
        ],
    );
    let (at_frames, _) = worst_error(&python, &input, &out, 60, 1.0);
    assert!(
        at_frames > 1.0,
        "reduced for slerp players, Blender is within {at_frames}°"
    );
}

#[test]
fn blender_plays_a_meshopt_compressed_asset_written_decoded() {
    // Blender's importer has no meshopt decoder: --decode-meshopt writes
    // every compressed view decoded, and the round trip holds.
    let Some(python) = blender_python() else { return };
    let Some(assets) = shared_assets() else { return };
    let dir = tempfile::tempdir().unwrap();
    let original = assets.join("AnimatedCube/AnimatedCube.gltf");
    let compressed = dir.path().join("compressed.glb");
    gltfpack(&original, &compressed, &["-cc", "-noq", "-kn"]);
    assert!(
        read_json(&compressed)["extensionsRequired"]
            .to_string()
            .contains("EXT_meshopt_compression")
    );
    let out = dir.path().join("decoded.glb");
    resample_ok(&compressed, &out, &["--fps", "60", "--decode-meshopt"]);
    // The reference: the same keys decompressed by gltfpack (its 16-bit
    // quaternions are stored with canonical signs, which turns this cube's
    // 180° steps the other way than the original's: the compressed file
    // means that). Within 0.01° plus requantization (about 0.003°).
    let plain = dir.path().join("plain.glb");
    gltfpack(&compressed, &plain, &["-noq", "-kn"]);
    let (at_frames, n) = worst_error(&python, &plain, &out, 60, 1.0);
    assert!(n > 0, "no object compared");
    assert!(at_frames < 0.02, "{at_frames}° at frames");
}

#[test]
fn blender_does_not_play_the_sparse_input_as_slerp() {
    // The control: the sample's own keys (a −q key, 180° steps) imported
    // directly are far off between keys.
    let Some(python) = blender_python() else { return };
    let input = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/sign-flips.gltf");
    let (between, n) = worst_error(&python, &input, &input, 60, 0.25);
    assert!(n > 0);
    assert!(between > 10.0, "raw keys play within {between}°");
}
