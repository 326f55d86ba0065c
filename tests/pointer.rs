//! `KHR_animation_pointer` channels: node properties resampled like node
//! channels, listed properties resampled by their type's interpolation
//! (checked against the specification's formulas written out here), STEP
//! and unknown pointers kept, and pointers that do not resolve or do not
//! match their accessor refused by every command with the same words.
// The standard library's math is the independent reference in tests.
#![allow(clippy::disallowed_methods)]

mod common;

use std::path::Path;

use base64::Engine as _;
use common::{glb_bin, keyslerp, read_json, resample_ok};

use serde_json::{Value, json};

/// Key times, then one output accessor per channel: (type, floats per key
/// element, values), all float32 in one data: buffer.
struct Clip {
    times: Vec<f32>,
    outputs: Vec<(&'static str, Vec<f32>)>,
}

impl Clip {
    fn asset(&self, channels: Value, samplers: Value) -> Value {
        let mut bin: Vec<u8> = self.times.iter().flat_map(|t| t.to_le_bytes()).collect();
        let mut views = vec![json!({"buffer": 0, "byteOffset": 0, "byteLength": 4 * self.times.len()})];
        let mut accessors = vec![json!({
            "bufferView": 0, "componentType": 5126, "count": self.times.len(), "type": "SCALAR",
            "min": [self.times[0]], "max": [self.times[self.times.len() - 1]]
        })];
        for (ty, values) in &self.outputs {
            let width = match *ty {
                "SCALAR" => 1,
                "VEC2" => 2,
                "VEC3" => 3,
                _ => 4,
            };
            views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": 4 * values.len()}));
            accessors.push(json!({
                "bufferView": views.len() - 1, "componentType": 5126, "count": values.len() / width, "type": ty
            }));
            bin.extend(values.iter().flat_map(|v| v.to_le_bytes()));
        }
        // One triangle for the material to be on.
        let triangle = [0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": 36}));
        accessors.push(json!({
            "bufferView": views.len() - 1, "componentType": 5126, "count": 3, "type": "VEC3",
            "min": [0, 0, 0], "max": [1, 1, 0]
        }));
        bin.extend(triangle.iter().flat_map(|v| v.to_le_bytes()));
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&bin)
        );
        json!({
            "asset": {"version": "2.0"},
            "extensionsUsed": ["KHR_animation_pointer", "KHR_texture_transform", "KHR_lights_punctual"],
            "scene": 0,
            "scenes": [{"nodes": [0, 1, 2]}],
            "nodes": [
                {"name": "a", "mesh": 0},
                {"name": "camera", "camera": 0},
                {"name": "lamp", "extensions": {"KHR_lights_punctual": {"light": 0}}}
            ],
            "meshes": [{"primitives": [{"attributes": {"POSITION": accessors.len() - 1}, "material": 0}]}],
            "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}],
            "materials": [{
                "name": "mat",
                "pbrMetallicRoughness": {
                    "baseColorFactor": [1, 1, 1, 1],
                    "baseColorTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"offset": [0, 0]}}}
                }
            }],
            "textures": [{"source": 0}],
            "images": [{"uri": "texture.png"}],
            "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "color": [1, 1, 1]}]}},
            "buffers": [{"byteLength": bin.len(), "uri": uri}],
            "bufferViews": views,
            "accessors": accessors,
            "animations": [{"channels": channels, "samplers": samplers}]
        })
    }
}

fn pointer_channel(sampler: usize, pointer: &str) -> Value {
    json!({"sampler": sampler, "target": {"path": "pointer", "extensions": {"KHR_animation_pointer": {"pointer": pointer}}}})
}

fn sampler(output: usize, interpolation: &str) -> Value {
    json!({"input": 0, "output": output, "interpolation": interpolation})
}

/// The float32 values of accessor `i` of the GLB at `file`.
/// The float32 bytes of accessor `i` of the document `doc`, whose binary
/// chunk is `bin`.
fn accessor_bytes(doc: &Value, bin: &[u8], i: usize) -> Vec<u8> {
    let acc = &doc["accessors"][i];
    let view = &doc["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
    let start = view["byteOffset"].as_u64().unwrap_or(0) as usize + acc["byteOffset"].as_u64().unwrap_or(0) as usize;
    let width = match acc["type"].as_str().unwrap() {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        _ => 4,
    };
    let len = 4 * width * acc["count"].as_u64().unwrap() as usize;
    bin[start..start + len].to_vec()
}

/// The float32 values of accessor `i` of the GLB at `file`.
fn accessor(file: &Path, i: usize) -> Vec<f32> {
    accessor_bytes(&read_json(file), &glb_bin(file), i)
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect()
}

fn write(dir: &Path, name: &str, doc: &Value) -> std::path::PathBuf {
    let file = dir.join(name);
    std::fs::write(&file, serde_json::to_vec_pretty(doc).unwrap()).unwrap();
    file
}

#[test]
fn listed_properties_are_resampled_by_their_interpolation() {
    let clip = Clip {
        times: vec![0.0, 0.5, 1.25],
        outputs: vec![
            // 1: baseColorFactor, LINEAR.
            ("VEC4", vec![1.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.5, 0.2, 0.2, 1.0, 0.0]),
            // 2: texture offset, CUBICSPLINE: (in-tangent, value, out-tangent) per key.
            (
                "VEC2",
                vec![
                    0.0, 0.0, 0.0, 0.0, 1.0, 2.0, -1.0, 0.5, 1.0, 1.0, 3.0, -2.0, 0.0, 0.0, 0.5, 0.25, 0.0, 0.0,
                ],
            ),
            // 3: yfov, STEP.
            ("SCALAR", vec![0.8, 0.4, 1.2]),
            // 4: light colour, LINEAR.
            ("VEC3", vec![1.0, 1.0, 1.0, 0.0, 0.5, 1.0, 0.3, 0.3, 0.3]),
            // 5: something the extension does not list.
            ("SCALAR", vec![1.0, 2.0, 3.0]),
        ],
    };
    let channels = json!([
        pointer_channel(0, "/materials/0/pbrMetallicRoughness/baseColorFactor"),
        pointer_channel(
            1,
            "/materials/0/pbrMetallicRoughness/baseColorTexture/extensions/KHR_texture_transform/offset"
        ),
        pointer_channel(2, "/cameras/0/perspective/yfov"),
        pointer_channel(3, "/extensions/KHR_lights_punctual/lights/0/color"),
        pointer_channel(4, "/materials/0/extras/glow"),
    ]);
    let samplers = json!([
        sampler(1, "LINEAR"),
        sampler(2, "CUBICSPLINE"),
        sampler(3, "STEP"),
        sampler(4, "LINEAR"),
        sampler(5, "LINEAR")
    ]);
    let doc = clip.asset(channels, samplers);
    let work = tempfile::tempdir().unwrap();
    let input = write(work.path(), "in.gltf", &doc);
    let output = work.path().join("out.glb");
    let run = keyslerp()
        .args([
            "resample",
            input.to_str().unwrap(),
            "-o",
            output.to_str().unwrap(),
            "--fps",
            "8",
        ])
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let stderr = String::from_utf8(run.stderr).unwrap();
    assert!(
        stderr.contains("warning: ")
            && stderr.contains("1 KHR_animation_pointer channel(s) animate something the extension does not list"),
        "{stderr}"
    );
    assert!(
        stderr.contains("3 channel(s) resampled at 8 fps (11 frames), 2 kept"),
        "{stderr}"
    );

    let out = read_json(&output);
    let samplers = out["animations"][0]["samplers"].as_array().unwrap();
    let grid = accessor(&output, samplers[0]["input"].as_u64().unwrap() as usize);
    let expected_grid: Vec<f32> = (0..10).map(|k| k as f32 / 8.0).chain([1.25]).collect();
    assert_eq!(grid, expected_grid);
    let values = |s: usize| accessor(&output, samplers[s]["output"].as_u64().unwrap() as usize);
    let keys = &clip.times;
    let segment = |t: f32| {
        let k = keys.iter().rposition(|&kt| kt <= t).unwrap().min(keys.len() - 2);
        (k, (t - keys[k]) / (keys[k + 1] - keys[k]), keys[k + 1] - keys[k])
    };
    // LINEAR vectors: component-wise lerp.
    for (s, width) in [(0usize, 4usize), (3, 3)] {
        let key_values = &clip.outputs[if s == 0 { 0 } else { 3 }].1;
        let got = values(s);
        assert_eq!(
            out["accessors"][samplers[s]["output"].as_u64().unwrap() as usize]["type"],
            clip.outputs[if s == 0 { 0 } else { 3 }].0
        );
        for (i, &t) in grid.iter().enumerate() {
            let (k, u, _) = segment(t);
            for c in 0..width {
                let (a, b) = (key_values[k * width + c], key_values[(k + 1) * width + c]);
                let want = a + (b - a) * u;
                assert!((got[i * width + c] - want).abs() < 1e-6, "sampler {s} frame {i}");
            }
        }
    }
    // CUBICSPLINE: the specification's Hermite form, tangents scaled by the key spacing.
    let spline = &clip.outputs[1].1;
    let got = values(1);
    assert_eq!(samplers[1]["interpolation"], "LINEAR");
    for (i, &t) in grid.iter().enumerate() {
        let (k, u, dt) = segment(t);
        for c in 0..2 {
            let at = |key: usize, part: usize| spline[(3 * key + part) * 2 + c];
            let (v0, b0, a1, v1) = (at(k, 1), at(k, 2), at(k + 1, 0), at(k + 1, 1));
            let (u2, u3) = (u * u, u * u * u);
            let want = (2.0 * u3 - 3.0 * u2 + 1.0) * v0
                + dt * (u3 - 2.0 * u2 + u) * b0
                + (-2.0 * u3 + 3.0 * u2) * v1
                + dt * (u3 - u2) * a1;
            assert!(
                (got[i * 2 + c] - want).abs() < 1e-5,
                "spline frame {i}: {} against {want}",
                got[i * 2 + c]
            );
        }
    }
    // STEP and the unknown pointer are kept: their own keys.
    for s in [2usize, 4] {
        assert_eq!(
            accessor(&output, samplers[s]["input"].as_u64().unwrap() as usize),
            clip.times
        );
        assert_eq!(values(s), clip.outputs[s].1, "sampler {s}");
    }
    assert_eq!(out["animations"][0]["channels"], doc["animations"][0]["channels"]);

    // check warns about the unknown pointer, by its channel.
    let checked = keyslerp()
        .args(["check", input.to_str().unwrap(), "--format", "json"])
        .output()
        .unwrap();
    assert_eq!(checked.status.code(), Some(1));
    let report: Value = serde_json::from_slice(&checked.stdout).unwrap();
    let findings = report["files"][0]["findings"].as_array().unwrap();
    assert_eq!(findings.len(), 1, "{findings:?}");
    assert_eq!(findings[0]["code"], "unknown-pointer");
    assert_eq!(findings[0]["pointer"], "animations[0].channels[4]");
}

#[test]
fn pointers_that_do_not_resolve_or_fit_are_refused_by_every_command() {
    let clip = Clip {
        times: vec![0.0, 1.0],
        outputs: vec![("VEC4", vec![0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0])],
    };
    let work = tempfile::tempdir().unwrap();
    let cases = [
        (
            "/materials/3/emissiveFactor",
            "animations[0].channels[0].target.extensions.KHR_animation_pointer.pointer: /materials/3/emissiveFactor: index 3 out of range (1 materials)",
        ),
        (
            "/cameras/0/orthographic/xmag",
            "animations[0].channels[0].target.extensions.KHR_animation_pointer.pointer: /cameras/0/orthographic/xmag: cameras[0] has no orthographic projection",
        ),
        (
            "/materials/0/emissiveFactor",
            "animations[0].samplers[0].output: accessors[1] must be of type VEC3 for the pointer's VEC3 property",
        ),
    ];
    for (pointer, message) in cases {
        let doc = clip.asset(json!([pointer_channel(0, pointer)]), json!([sampler(1, "LINEAR")]));
        let input = write(work.path(), "bad.gltf", &doc);
        let out = work.path().join("out.glb");
        for command in [
            vec!["resample", input.to_str().unwrap(), "-o", out.to_str().unwrap()],
            vec!["report", input.to_str().unwrap()],
        ] {
            let run = keyslerp().args(&command).output().unwrap();
            assert_eq!(run.status.code(), Some(2), "{pointer}: {command:?}");
            let stderr = String::from_utf8(run.stderr).unwrap();
            assert_eq!(stderr.lines().count(), 1, "{stderr}");
            assert!(stderr.contains(message), "{pointer}: {stderr}");
        }
        assert!(!out.exists());
        let checked = keyslerp().args(["check", input.to_str().unwrap()]).output().unwrap();
        assert_eq!(checked.status.code(), Some(1));
        // The same path and words, with the finding code between them.
        let text = String::from_utf8(checked.stdout).unwrap();
        let (path, words) = message.split_once(": ").unwrap();
        let line = text
            .lines()
            .find(|l| l.contains(path))
            .unwrap_or_else(|| panic!("{text}"));
        assert!(line.contains(": error ") && line.ends_with(words), "{pointer}: {line}");
    }
}

#[test]
fn a_pointer_to_a_node_rotation_is_in_report_and_check() {
    let clip = Clip {
        times: vec![0.0, 1.0, 2.0],
        outputs: vec![(
            "VEC4",
            // A sign flip between the second and third key.
            vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.6, 0.0, 0.8, 0.0, -0.8, 0.0, -0.6],
        )],
    };
    let doc = clip.asset(
        json!([pointer_channel(0, "/nodes/0/rotation")]),
        json!([sampler(1, "LINEAR")]),
    );
    let work = tempfile::tempdir().unwrap();
    let input = write(work.path(), "spin.gltf", &doc);
    let report = keyslerp()
        .args(["report", input.to_str().unwrap(), "--format", "json"])
        .output()
        .unwrap();
    assert!(report.status.success(), "{}", String::from_utf8_lossy(&report.stderr));
    let r: Value = serde_json::from_slice(&report.stdout).unwrap();
    let c = &r["channels"][0];
    assert_eq!(
        (c["node"].as_u64(), c["sign_flips"].as_u64(), c["frames"].as_u64()),
        (Some(0), Some(1), Some(61))
    );
    let checked = keyslerp()
        .args(["check", input.to_str().unwrap(), "--format", "json"])
        .output()
        .unwrap();
    let j: Value = serde_json::from_slice(&checked.stdout).unwrap();
    let codes: Vec<&str> = j["files"][0]["findings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["code"].as_str().unwrap())
        .collect();
    assert_eq!(codes, ["sign-flip"]);
}

#[test]
fn three_js_plays_the_resampled_pointer_properties() {
    let clip = Clip {
        times: vec![0.0, 0.5, 1.25],
        outputs: vec![
            ("VEC4", vec![1.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.5, 0.2, 0.2, 1.0, 0.0]),
            ("SCALAR", vec![1.0, 0.5, 0.2]),
            ("SCALAR", vec![0.8, 0.4, 1.2]),
            ("VEC3", vec![1.0, 1.0, 1.0, 0.0, 0.5, 1.0, 0.3, 0.3, 0.3]),
        ],
    };
    let channels = json!([
        pointer_channel(0, "/materials/0/pbrMetallicRoughness/baseColorFactor"),
        pointer_channel(1, "/materials/0/pbrMetallicRoughness/metallicFactor"),
        pointer_channel(2, "/cameras/0/perspective/yfov"),
        pointer_channel(3, "/extensions/KHR_lights_punctual/lights/0/color"),
    ]);
    let samplers = json!([
        sampler(1, "LINEAR"),
        sampler(2, "LINEAR"),
        sampler(3, "LINEAR"),
        sampler(4, "LINEAR")
    ]);
    let work = tempfile::tempdir().unwrap();
    let input = write(work.path(), "in.gltf", &clip.asset(channels, samplers));
    let output = work.path().join("out.glb");
    resample_ok(&input, &output, &["--fps", "8"]);
    let played = common::node_json_lines("play.mjs", &[&output]);
    assert_eq!(played.len(), 1);
    let times = common::f64s(&played[0]["times"]);
    assert_eq!(times.len(), 11, "the output's frames");
    // The specification's interpolation of the input keys, written out:
    // component-wise lerp.
    let lerp = |output: usize, width: usize, t: f64| -> Vec<f64> {
        let keys = &clip.times;
        let k = keys.iter().rposition(|&kt| kt as f64 <= t).unwrap().min(keys.len() - 2);
        let u = ((t - keys[k] as f64) / (keys[k + 1] - keys[k]) as f64).clamp(0.0, 1.0);
        let v = &clip.outputs[output].1;
        (0..width)
            .map(|c| v[k * width + c] as f64 * (1.0 - u) + v[(k + 1) * width + c] as f64 * u)
            .collect()
    };
    // three.js's names for the properties, and what each shows.
    let want = |name: &str, t: f64| -> Vec<f64> {
        match name {
            ".materials.mat.color" => lerp(0, 4, t)[..3].to_vec(),
            ".materials.mat.opacity" => vec![lerp(0, 4, t)[3]],
            ".materials.mat.metalness" => lerp(1, 1, t),
            ".cameras.camera.fov" => vec![lerp(2, 1, t)[0].to_degrees()],
            _ => lerp(3, 3, t),
        }
    };
    let names = [
        ".materials.mat.color",
        ".materials.mat.opacity",
        ".materials.mat.metalness",
        ".cameras.camera.fov",
        ".lights.lamp.color",
    ];
    for name in names {
        let shown = played[0]["properties"][name]
            .as_array()
            .unwrap_or_else(|| panic!("{name} not played"));
        for (k, &t) in times.iter().enumerate() {
            let want = want(name, t);
            let got = common::f64s(&shown[k]);
            for (c, w) in want.iter().enumerate() {
                assert!(
                    (got[c] - w).abs() <= 1e-5 * (1.0 + w.abs()),
                    "{name} at t = {t}: {got:?} against {want:?}"
                );
            }
        }
    }
}

/// `file` (a .gltf or .glb) with its JSON document replaced by `doc`,
/// written to `to` (a GLB keeps its binary chunk).
fn rewrite(file: &Path, doc: &Value, to: &Path) {
    let bytes = std::fs::read(file).unwrap();
    let mut json = serde_json::to_vec(doc).unwrap();
    if !bytes.starts_with(b"glTF") {
        std::fs::write(to, json).unwrap();
        return;
    }
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let bin = &bytes[20 + json_len..];
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend(((12 + 8 + json.len() + bin.len()) as u32).to_le_bytes());
    out.extend((json.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(&json);
    out.extend(bin);
    std::fs::write(to, out).unwrap();
}

/// Every sampler's key times and values of a GLB output, as float32 bytes.
fn sampler_bytes(file: &Path) -> Vec<(Vec<u8>, Vec<u8>)> {
    let doc = read_json(file);
    let bin = glb_bin(file);
    let data = |a: &Value| accessor_bytes(&doc, &bin, a.as_u64().unwrap() as usize);
    doc["animations"]
        .as_array()
        .into_iter()
        .flatten()
        .flat_map(|a| {
            a["samplers"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| (data(&s["input"]), data(&s["output"])))
        })
        .collect()
}

#[test]
fn every_shared_asset_in_pointer_form_resamples_to_the_same_frames() {
    let Some(assets) = common::shared_assets() else { return };
    let mut compared = 0;
    for file in common::gltf_files(&assets) {
        let mut doc = read_json(&file);
        let Some(animations) = doc.get_mut("animations").and_then(Value::as_array_mut) else {
            continue;
        };
        // Every node channel becomes a KHR_animation_pointer channel.
        for channel in animations
            .iter_mut()
            .flat_map(|a| a["channels"].as_array_mut().unwrap().iter_mut())
        {
            let target = &channel["target"];
            let (Some(node), Some(path)) = (target["node"].as_u64(), target["path"].as_str()) else {
                continue;
            };
            channel["target"] = json!({
                "path": "pointer",
                "extensions": {"KHR_animation_pointer": {"pointer": format!("/nodes/{node}/{path}")}}
            });
        }
        let used = doc
            .as_object_mut()
            .unwrap()
            .entry("extensionsUsed")
            .or_insert(json!([]));
        used.as_array_mut().unwrap().push(json!("KHR_animation_pointer"));
        // In a copy of the asset's folder, beside its buffer files.
        let work = tempfile::tempdir().unwrap();
        common::copy_tree(file.parent().unwrap(), work.path());
        let original = work.path().join(file.file_name().unwrap());
        let pointer_form = work
            .path()
            .join(format!("pointer-form.{}", file.extension().unwrap().to_str().unwrap()));
        rewrite(&original, &doc, &pointer_form);
        let (node_out, pointer_out) = (work.path().join("node-out.glb"), work.path().join("pointer-out.glb"));
        resample_ok(&original, &node_out, &[]);
        resample_ok(&pointer_form, &pointer_out, &[]);
        let (a, b) = (sampler_bytes(&node_out), sampler_bytes(&pointer_out));
        assert_eq!(a.len(), b.len(), "{}", file.display());
        assert!(a == b, "{}: the pointer form resamples to other frames", file.display());
        compared += a.len();
    }
    assert!(compared > 100, "{compared} samplers compared");
}

#[test]
fn weights_must_match_the_morph_targets_of_their_mesh() {
    // Two morph targets on mesh 0; weights for three, through the node and
    // through a /meshes/0/weights pointer, are refused; weights for two pass.
    for (per_key, ok) in [(3usize, false), (2, true)] {
        let clip = Clip {
            times: vec![0.0, 1.0],
            outputs: vec![("SCALAR", vec![0.5; 2 * per_key])],
        };
        for target in [
            json!({"node": 0, "path": "weights"}),
            pointer_channel(0, "/meshes/0/weights")["target"].clone(),
        ] {
            let mut doc = clip.asset(json!([{"sampler": 0, "target": target}]), json!([sampler(1, "LINEAR")]));
            let position = doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"].clone();
            doc["meshes"][0]["primitives"][0]["targets"] = json!([{"POSITION": position}, {"POSITION": position}]);
            let work = tempfile::tempdir().unwrap();
            let input = write(work.path(), "morph.gltf", &doc);
            let out = work.path().join("out.glb");
            let run = keyslerp()
                .args(["resample", input.to_str().unwrap(), "-o", out.to_str().unwrap(), "-q"])
                .output()
                .unwrap();
            let stderr = String::from_utf8(run.stderr).unwrap();
            assert_eq!(run.status.success(), ok, "{target}: {stderr}");
            if !ok {
                assert!(
                    stderr.contains(
                        "animations[0].samplers[0].output: 3 weights per key but the node's mesh has 2 morph targets"
                    ),
                    "{stderr}"
                );
            }
        }
    }
}
