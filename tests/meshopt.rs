//! meshopt-compressed inputs, as `gltfpack -cc` makes them: keyslerp
//! reads their animation data with the reference decoder, keeps every other
//! compressed view byte for byte (with a valid fallback buffer), or with
//! `--decode-meshopt` writes them all decoded; the outputs pass the
//! validator, gltfpack reads them back, and three.js (with its meshopt
//! decoder) plays them as it plays the same asset decompressed by gltfpack.
// The standard library's math is the independent reference in tests.
#![allow(clippy::disallowed_methods)]

mod common;

use std::path::{Path, PathBuf};

use common::{asset_name, glb_bin, gltfpack, keyslerp, read_json, resample_ok, shared_assets};
use serde_json::Value;

/// The encoded bytes of every compressed view, with its extension object
/// (without its placement).
fn compressed_views(file: &Path) -> Vec<(Value, Vec<u8>)> {
    let doc = read_json(file);
    let bin = glb_bin(file);
    doc["bufferViews"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|v| {
            let mut ext = v.pointer("/extensions/EXT_meshopt_compression")?.clone();
            let (start, len) = (
                ext["byteOffset"].as_u64().unwrap_or(0) as usize,
                ext["byteLength"].as_u64().unwrap() as usize,
            );
            assert_eq!(ext["buffer"], 0);
            let bytes = bin[start..start + len].to_vec();
            let obj = ext.as_object_mut().unwrap();
            obj.remove("byteOffset");
            obj.remove("buffer");
            Some((ext, bytes))
        })
        .collect()
}

fn validator_errors(files: &[&Path]) -> Vec<u64> {
    common::node_json_lines("validate.mjs", files)
        .iter()
        .map(|r| r["numErrors"].as_u64().unwrap())
        .collect()
}

fn play(files: &[&Path]) -> Vec<Value> {
    common::node_json_lines("play.mjs", files)
}

/// The largest difference between two players' node values, rotations
/// up to sign; fails when they do not show the same properties.
fn largest_difference(a: &Value, b: &Value) -> f64 {
    let (a, b) = (a.as_object().unwrap(), b.as_object().unwrap());
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    let mut worst: f64 = 0.0;
    for (node, props) in a {
        for (property, series) in props.as_object().unwrap() {
            let other = b[node][property].as_array().unwrap();
            for (x, y) in series.as_array().unwrap().iter().zip(other) {
                // three.js slerps quantized keys without normalising them
                // (16-bit keys are unit only to about 3e-5): rotations are
                // compared as directions.
                let values = |v: &Value| -> Vec<f64> {
                    let v = common::f64s(v);
                    let norm = v.iter().map(|c| c * c).sum::<f64>().sqrt();
                    if property == "rotation" {
                        v.iter().map(|c| c / norm).collect()
                    } else {
                        v
                    }
                };
                let (x, y) = (values(x), values(y));
                let dot: f64 = x.iter().zip(&y).map(|(p, q)| p * q).sum();
                let sign = if property == "rotation" && dot < 0.0 { -1.0 } else { 1.0 };
                for (p, q) in x.iter().zip(&y) {
                    worst = worst.max((p - sign * q).abs());
                }
            }
        }
    }
    worst
}

#[test]
fn compressed_assets_resample_keep_their_compression_and_play_as_the_input() {
    let Some(assets) = shared_assets() else { return };
    let work = tempfile::tempdir().unwrap();
    let dir = work.path();
    for asset in ["BoxAnimated/BoxAnimated.glb", "CesiumMan/CesiumMan.glb", "Fox/Fox.glb"] {
        let original = assets.join(asset);
        let name = asset_name(&original);
        let path = |s: &str| -> PathBuf { dir.join(format!("{name}-{s}.glb")) };
        // gltfpack compresses, keeping its keys (-af 0): rotations become
        // 16-bit quaternions with the QUATERNION filter.
        let compressed = path("compressed");
        gltfpack(&original, &compressed, &["-cc", "-noq", "-kn", "-ac"]);
        assert_eq!(
            read_json(&compressed)["extensionsRequired"][0],
            "EXT_meshopt_compression"
        );

        let (kept, decoded) = (path("kept"), path("decoded"));
        resample_ok(&compressed, &kept, &[]);
        resample_ok(&compressed, &decoded, &["--decode-meshopt"]);

        // Kept: the extension, a fallback buffer with no data, and every
        // compressed view that is not animation data, byte for byte.
        let k = read_json(&kept);
        assert_eq!(k["extensionsUsed"], read_json(&compressed)["extensionsUsed"], "{name}");
        let buffers = k["buffers"].as_array().unwrap();
        assert_eq!(buffers.len(), 2, "{name}");
        assert_eq!(buffers[1]["extensions"]["EXT_meshopt_compression"]["fallback"], true);
        assert!(buffers[1].get("uri").is_none());
        let before = compressed_views(&compressed);
        let after = compressed_views(&kept);
        assert!(!after.is_empty(), "{name}: no compressed view kept");
        for view in &after {
            assert!(before.contains(view), "{name}: a compressed view changed");
        }
        // Decoded: no compression left.
        let d = read_json(&decoded);
        assert!(!d.to_string().contains("meshopt"), "{name}");
        assert_eq!(d["buffers"].as_array().unwrap().len(), 1);

        // No validator error, as the input; gltfpack reads both outputs.
        assert_eq!(validator_errors(&[&compressed, &kept, &decoded]), [0, 0, 0], "{name}");
        for out in [&kept, &decoded] {
            gltfpack(out, &dir.join("reread.glb"), &[]);
        }
        // three.js shows the same animation for both outputs, and the
        // compressed input itself, decoded by three.js's meshopt decoder and
        // interpolated by three.js at the output's frame times, shows it too
        // (within float32 slerp in three.js).
        let input_at_frames = format!("{}={}", compressed.display(), kept.display());
        let played = play(&[&kept, &decoded, Path::new(&input_at_frames)]);
        let clips = played.len() / 3;
        assert!(clips > 0 && played.len() == 3 * clips, "{name}");
        for c in 0..clips {
            let (a, b, input) = (&played[c], &played[clips + c], &played[2 * clips + c]);
            assert_eq!(a["times"], input["times"], "{name}: clip {c}");
            assert!(!a["nodes"].as_object().unwrap().is_empty(), "{name}: nothing animated");
            assert_eq!(a["nodes"], b["nodes"], "{name}: clip {c}, kept against decoded");
            // three.js slerps the 16-bit keys as they are, not normalised,
            // which moves its curve by up to about 3e-5 (2.4e-5 measured
            // for CesiumMan); a wrong decoding would be far off.
            let d = largest_difference(&a["nodes"], &input["nodes"]);
            assert!(
                d < 1e-4,
                "{name}: clip {c}: {d:e} from three.js's own playback of the input"
            );
        }
        // The geometry keyslerp decodes (`--decode-meshopt`) is what
        // three.js's decoder makes of the compressed input, value for value.
        let args = [Path::new("--geometry"), &compressed, &decoded];
        let geometry = common::node_json_lines("play.mjs", &args);
        assert!(
            !geometry[0]["geometry"].as_array().unwrap().is_empty(),
            "{name}: no mesh"
        );
        assert_eq!(
            geometry[0]["geometry"], geometry[1]["geometry"],
            "{name}: decoded geometry"
        );
    }
}

#[test]
fn compressed_data_that_does_not_decode_is_refused_only_when_decoded() {
    let Some(assets) = shared_assets() else { return };
    let work = tempfile::tempdir().unwrap();
    let dir = work.path();
    let compressed = dir.join("c.glb");
    let original = assets.join("BoxAnimated/BoxAnimated.glb");
    gltfpack(&original, &compressed, &["-cc", "-noq"]);
    // Damage the first compressed view (mesh data: animations do not read
    // it) by overwriting its encoded bytes.
    let doc = read_json(&compressed);
    let (view, ext) = doc["bufferViews"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
        .find_map(|(i, v)| Some((i, v.pointer("/extensions/EXT_meshopt_compression")?.clone())))
        .unwrap();
    let mut bytes = std::fs::read(&compressed).unwrap();
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let at = 20 + json_len + 8 + ext["byteOffset"].as_u64().unwrap_or(0) as usize;
    let len = ext["byteLength"].as_u64().unwrap() as usize;
    bytes[at..at + len].fill(0xff);
    let damaged = dir.join("damaged.glb");
    std::fs::write(&damaged, &bytes).unwrap();

    // Copied as it is, it is no problem; to be decoded, every command
    // refuses it with the same path and words.
    let out = dir.join("out.glb");
    resample_ok(&damaged, &out, &[]);
    let path = format!("bufferViews[{view}].extensions.EXT_meshopt_compression");
    let message = "the compressed data does not decode";
    let decoded = dir.join("decoded.glb");
    for command in ["resample", "report"] {
        let mut args = vec![command, damaged.to_str().unwrap(), "--decode-meshopt"];
        if command == "resample" {
            args.extend(["-o", decoded.to_str().unwrap()]);
        }
        let run = keyslerp().args(&args).output().unwrap();
        assert_eq!(run.status.code(), Some(2), "{command}");
        let stderr = String::from_utf8(run.stderr).unwrap();
        assert!(
            stderr.contains(&path) && stderr.contains(message),
            "{command}: {stderr}"
        );
    }
    assert!(!decoded.exists());
    let checked = keyslerp()
        .args(["check", damaged.to_str().unwrap(), "--decode-meshopt"])
        .output()
        .unwrap();
    assert_eq!(checked.status.code(), Some(1));
    let text = String::from_utf8(checked.stdout).unwrap();
    assert!(
        text.contains(&path) && text.contains("error invalid-buffer-view") && text.contains(message),
        "{text}"
    );
    let plain = keyslerp()
        .args(["check", damaged.to_str().unwrap(), "--fail-on", "error"])
        .output()
        .unwrap();
    assert_eq!(
        plain.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&plain.stdout)
    );
}

#[test]
fn a_compressed_gltf_with_its_bin_resamples_too() {
    let Some(assets) = shared_assets() else { return };
    let work = tempfile::tempdir().unwrap();
    let dir = work.path();
    // The .gltf form, names and materials kept.
    let original = assets.join("CesiumMan/CesiumMan.glb");
    let compressed = dir.join("cesium.gltf");
    gltfpack(&original, &compressed, &["-cc", "-kn", "-km"]);
    assert!(dir.join("cesium.bin").is_file());
    let (kept, decoded) = (dir.join("out/kept.gltf"), dir.join("out/decoded.glb"));
    std::fs::create_dir(dir.join("out")).unwrap();
    resample_ok(&compressed, &kept, &[]);
    resample_ok(&compressed, &decoded, &["--decode-meshopt"]);
    let k = read_json(&kept);
    assert_eq!(k["buffers"][0]["uri"], "kept.bin");
    assert_eq!(
        k["buffers"][1]["extensions"]["EXT_meshopt_compression"]["fallback"],
        true
    );
    assert_eq!(validator_errors(&[&compressed, &kept, &decoded]), [0, 0, 0]);
    let played = play(&[&kept, &decoded]);
    assert_eq!(played.len(), 2);
    assert_eq!(played[0]["nodes"], played[1]["nodes"]);
    assert!(!played[0]["nodes"].as_object().unwrap().is_empty());
}
