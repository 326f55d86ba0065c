//! three.js, the most used web player, plays keyslerp's outputs: every
//! shared asset and sample resampled, loaded with GLTFLoader in Node.js
//! (`tests/js/play.mjs`, with the KHR_animation_pointer plugin) and played
//! with an AnimationMixer at every frame time. What three.js shows must be
//! the output's keys, and what the specification says the input shows (an
//! evaluation independent of keyslerp, `common::RefChannel`).
// The standard library's math is the independent reference in tests.
#![allow(clippy::disallowed_methods)]

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::{asset_name, gltf_files, load, resample_ok, shared_assets};
use gltf::animation::Property;
use serde_json::Value;

/// Runs the player on `files`: one JSON line per file and animation.
fn play(files: &[PathBuf]) -> Vec<Value> {
    common::node_json_lines("play.mjs", files)
}

fn name(p: Property) -> &'static str {
    match p {
        Property::Translation => "translation",
        Property::Rotation => "rotation",
        Property::Scale => "scale",
        Property::MorphTargetWeights => "weights",
    }
}

/// The largest difference between `shown` and `want`, for rotations up
/// to sign.
fn difference(property: Property, shown: &[f64], want: &[f64]) -> f64 {
    assert_eq!(shown.len(), want.len());
    let sign = if property == Property::Rotation && shown.iter().zip(want).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
        -1.0
    } else {
        1.0
    };
    shown
        .iter()
        .zip(want)
        .map(|(a, b)| (a - sign * b).abs() / (1.0 + b.abs()))
        .fold(0.0, f64::max)
}

#[test]
fn three_js_shows_the_output_keys_and_the_input_curves() {
    let Some(assets) = shared_assets() else { return };
    let samples = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples");
    let mut inputs = gltf_files(&assets);
    inputs.extend(
        ["sign-flips.gltf", "step-and-cubic.glb", "quantized-sparse.glb"]
            .iter()
            .map(|f| samples.join(f)),
    );
    let work = tempfile::tempdir().unwrap();
    let mut outputs = Vec::new();
    let mut pairs = BTreeMap::new();
    for input in &inputs {
        let output = work.path().join(format!("{}.glb", asset_name(input)));
        resample_ok(input, &output, &[]);
        pairs.insert(output.display().to_string(), (input.clone(), output.clone()));
        outputs.push(output);
    }
    let played = play(&outputs);
    let (mut compared, mut worst_input, mut worst_output) = (0usize, 0.0f64, 0.0f64);
    for line in &played {
        let (input, output) = &pairs[line["file"].as_str().unwrap()];
        let a = line["animation"].as_u64().unwrap() as usize;
        let times = common::f64s(&line["times"]);
        let (ins, outs) = (load(input).channels(a), load(output).channels(a));
        for (ic, oc) in ins.iter().zip(&outs) {
            let at = format!(
                "{}: animations[{a}] node {} {}",
                input.display(),
                ic.node,
                name(ic.property)
            );
            let shown = &line["nodes"][ic.node.to_string()][name(ic.property)];
            let shown = shown
                .as_array()
                .unwrap_or_else(|| panic!("{at}: not animated in three.js"));
            assert_eq!(shown.len(), times.len(), "{at}");
            for (k, &t) in times.iter().enumerate() {
                let value = common::f64s(&shown[k]);
                let d_out = difference(ic.property, &value, &oc.evaluate(t));
                let d_in = difference(ic.property, &value, &ic.evaluate(t));
                assert!(
                    d_out <= 1e-6,
                    "{at} at t = {t}: {value:?} is not the output's {:?}",
                    oc.evaluate(t)
                );
                assert!(
                    d_in <= 1e-5,
                    "{at} at t = {t}: {value:?} is not the input's {:?}",
                    ic.evaluate(t)
                );
                worst_output = worst_output.max(d_out);
                worst_input = worst_input.max(d_in);
                compared += 1;
            }
        }
    }
    eprintln!(
        "three.js: {} files, {} animations, {compared} values compared; largest difference {worst_output:e} from the output, {worst_input:e} from the input",
        outputs.len(),
        played.len()
    );
    assert!(compared > 10_000, "only {compared} values compared");
}

#[test]
fn three_js_plays_a_pointer_channel_as_the_node_rotation() {
    // samples/pointer-and-extras.gltf: channel 1 animates node 1's rotation
    // through KHR_animation_pointer; three.js's plugin plays it.
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/pointer-and-extras.gltf");
    let work = tempfile::tempdir().unwrap();
    let output = work.path().join("pointer.glb");
    resample_ok(&sample, &output, &[]);
    let played = play(&[output]);
    assert_eq!(played.len(), 1);
    let times = common::f64s(&played[0]["times"]);
    assert!(times.len() > 3);
    // The keys of the pointer channel, evaluated by glam's slerp.
    let doc = common::read_json(&sample);
    let bin = {
        use base64::Engine as _;
        let uri = doc["buffers"][0]["uri"].as_str().unwrap();
        base64::engine::general_purpose::STANDARD
            .decode(uri.split_once(',').unwrap().1)
            .unwrap()
    };
    let floats = |accessor: usize| -> Vec<f64> {
        let acc = &doc["accessors"][accessor];
        let view = &doc["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
        let start = view["byteOffset"].as_u64().unwrap_or(0) as usize;
        let n = acc["count"].as_u64().unwrap() as usize * if acc["type"] == "VEC4" { 4 } else { 1 };
        (0..n)
            .map(|k| f32::from_le_bytes(bin[start + 4 * k..start + 4 * k + 4].try_into().unwrap()) as f64)
            .collect()
    };
    let sampler = &doc["animations"][0]["samplers"][1];
    let key_times = floats(sampler["input"].as_u64().unwrap() as usize);
    let keys: Vec<glam::DQuat> = floats(sampler["output"].as_u64().unwrap() as usize)
        .chunks(4)
        .map(|q| glam::DQuat::from_xyzw(q[0], q[1], q[2], q[3]).normalize())
        .collect();
    let shown = played[0]["nodes"]["1"]["rotation"]
        .as_array()
        .expect("node 1 rotation played");
    for (k, &t) in times.iter().enumerate() {
        let i = key_times
            .iter()
            .rposition(|&kt| kt <= t)
            .unwrap()
            .min(key_times.len() - 2);
        let u = ((t - key_times[i]) / (key_times[i + 1] - key_times[i])).clamp(0.0, 1.0);
        let want = keys[i].slerp(keys[i + 1], u).to_array();
        let value = common::f64s(&shown[k]);
        assert!(
            difference(Property::Rotation, &value, &want) <= 1e-5,
            "t = {t}: {value:?} against {want:?}"
        );
    }
}
