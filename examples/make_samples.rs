//! Writes the sample assets in `samples/` (or the folder given as the first
//! argument). Deterministic: the same program writes the same bytes.
//!
//!     cargo run --example make_samples [-- DIR]

use std::path::{Path, PathBuf};

use base64::Engine as _;
use serde_json::{Value, json};

/// A glTF document under construction with one binary buffer.
struct Doc {
    root: Value,
    bin: Vec<u8>,
}

impl Doc {
    fn new() -> Doc {
        Doc {
            root: json!({
                "asset": { "version": "2.0", "generator": "keyslerp make_samples" },
                "scene": 0,
                "scenes": [{ "nodes": [] }],
                "nodes": [],
                "accessors": [],
                "bufferViews": [],
                "animations": [],
            }),
            bin: Vec::new(),
        }
    }

    fn push(&mut self, key: &str, value: Value) -> usize {
        let a = self.root[key].as_array_mut().unwrap();
        a.push(value);
        a.len() - 1
    }

    fn view(&mut self, bytes: &[u8]) -> usize {
        self.bin.resize(self.bin.len().next_multiple_of(4), 0);
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.push(
            "bufferViews",
            json!({ "buffer": 0, "byteOffset": offset, "byteLength": bytes.len() }),
        )
    }

    fn floats(&mut self, data: &[f32], ty: &str, with_bounds: bool) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes);
        let n = components(ty);
        let mut acc = json!({ "bufferView": view, "componentType": 5126, "count": data.len() / n, "type": ty });
        if with_bounds {
            let min: Vec<f32> = (0..n)
                .map(|c| data.iter().skip(c).step_by(n).copied().fold(f32::INFINITY, f32::min))
                .collect();
            let max: Vec<f32> = (0..n)
                .map(|c| {
                    data.iter()
                        .skip(c)
                        .step_by(n)
                        .copied()
                        .fold(f32::NEG_INFINITY, f32::max)
                })
                .collect();
            acc["min"] = json!(min);
            acc["max"] = json!(max);
        }
        self.push("accessors", acc)
    }

    /// SHORT normalized (KHR_mesh_quantization), rounded as glTF's
    /// `round(f · 32767)`.
    fn shorts(&mut self, data: &[f64], ty: &str) -> usize {
        let bytes: Vec<u8> = data
            .iter()
            .flat_map(|v| ((v * 32767.0).round() as i16).to_le_bytes())
            .collect();
        let view = self.view(&bytes);
        let n = components(ty);
        self.push("accessors", json!({ "bufferView": view, "componentType": 5122, "normalized": true, "count": data.len() / n, "type": ty }))
    }

    fn node(&mut self, node: Value) -> usize {
        let i = self.push("nodes", node);
        self.root["scenes"][0]["nodes"].as_array_mut().unwrap().push(json!(i));
        i
    }

    /// A triangle mesh with two morph targets, for weight animations.
    fn morph_triangle(&mut self) -> usize {
        let pos = self.floats(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0], "VEC3", true);
        let t0 = self.floats(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], "VEC3", true);
        let t1 = self.floats(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0], "VEC3", true);
        self.root["meshes"] = json!([{
            "name": "MorphTriangle",
            "primitives": [{ "attributes": { "POSITION": pos }, "targets": [{ "POSITION": t0 }, { "POSITION": t1 }] }],
            "weights": [0.0, 0.0],
        }]);
        0
    }

    fn sampler_channel(&mut self, anim: usize, node: usize, path: &str, interp: &str, input: usize, output: usize) {
        let a = &mut self.root["animations"][anim];
        let samplers = a["samplers"].as_array_mut().unwrap();
        samplers.push(json!({ "input": input, "interpolation": interp, "output": output }));
        let s = samplers.len() - 1;
        a["channels"]
            .as_array_mut()
            .unwrap()
            .push(json!({ "sampler": s, "target": { "node": node, "path": path } }));
    }

    fn animation(&mut self, name: &str) -> usize {
        self.push("animations", json!({ "name": name, "samplers": [], "channels": [] }))
    }

    fn finish_buffer(&mut self, uri: Option<String>) {
        let mut buffer = json!({ "byteLength": self.bin.len() });
        if let Some(uri) = uri {
            buffer["uri"] = json!(uri);
        }
        self.root["buffers"] = json!([buffer]);
    }

    fn write_gltf(mut self, dir: &Path, name: &str) {
        let bin_name = format!("{name}.bin");
        std::fs::write(dir.join(&bin_name), &self.bin).unwrap();
        self.finish_buffer(Some(bin_name));
        write_json(&dir.join(format!("{name}.gltf")), &self.root);
    }

    fn write_embedded(mut self, dir: &Path, name: &str) {
        let data = base64::engine::general_purpose::STANDARD.encode(&self.bin);
        self.finish_buffer(Some(format!("data:application/octet-stream;base64,{data}")));
        write_json(&dir.join(format!("{name}.gltf")), &self.root);
    }

    fn write_glb(mut self, dir: &Path, name: &str) {
        self.finish_buffer(None);
        let json = serde_json::to_vec(&self.root).unwrap();
        let glb = gltf::binary::Glb {
            header: gltf::binary::Header {
                magic: *b"glTF",
                version: 2,
                length: 0,
            },
            json: json.into(),
            bin: Some(self.bin.into()),
        };
        std::fs::write(dir.join(format!("{name}.glb")), glb.to_vec().unwrap()).unwrap();
    }
}

fn components(ty: &str) -> usize {
    match ty {
        "SCALAR" => 1,
        "VEC3" => 3,
        "VEC4" => 4,
        _ => unreachable!(),
    }
}

fn write_json(path: &Path, root: &Value) {
    let mut text = serde_json::to_string_pretty(root).unwrap();
    text.push('\n');
    std::fs::write(path, text).unwrap();
}

/// Rotation by `deg` degrees about a unit `axis`, glTF order (x, y, z, w).
fn rot(axis: [f64; 3], deg: f64) -> [f64; 4] {
    let h = deg.to_radians() / 2.0;
    let (s, c) = (libm::sin(h), libm::cos(h));
    [axis[0] * s, axis[1] * s, axis[2] * s, c]
}

fn neg(q: [f64; 4]) -> [f64; 4] {
    [-q[0], -q[1], -q[2], -q[3]]
}

fn f32s<const N: usize>(v: &[[f64; N]]) -> Vec<f32> {
    v.iter().flatten().map(|&x| x as f32).collect()
}

/// The rotation keys shared by `sign-flips.gltf` and its quantized twin:
/// non-uniform times starting at 0.5 s, a key stored with the opposite
/// sign, two steps of exactly 180°, a 122° step and a 5° step to a key
/// stored with the opposite sign.
fn spinner_keys() -> (Vec<f32>, Vec<[f64; 4]>) {
    let y = [0.0, 1.0, 0.0];
    let d = [0.0, 0.6, 0.8];
    let times = vec![0.5, 0.9, 1.0, 1.7, 2.2, 2.5];
    let keys = vec![
        rot(y, 0.0),
        neg(rot(y, 90.0)), // same rotation as +q: a sign flip between keys
        rot(y, 270.0),     // 180° from the previous key: direction ambiguous
        rot(y, 450.0),     // another 180° step
        rot(d, 170.0),
        neg(rot(d, 175.0)),
    ];
    (times, keys)
}

fn sign_flips(dir: &Path) {
    let mut doc = Doc::new();
    let node = doc.node(json!({ "name": "Spinner" }));
    let anim = doc.animation("Spin");
    let (times, keys) = spinner_keys();
    let input = doc.floats(&times, "SCALAR", true);
    let output = doc.floats(&f32s(&keys), "VEC4", false);
    doc.sampler_channel(anim, node, "rotation", "LINEAR", input, output);
    // A translation track on its own, denser key set, starting at 0.
    let t_times = doc.floats(&[0.0, 0.75, 2.5], "SCALAR", true);
    let t_values = doc.floats(&[0.0, 0.0, 0.0, 1.0, 0.5, 0.0, 2.0, 0.0, -1.0], "VEC3", false);
    doc.sampler_channel(anim, node, "translation", "LINEAR", t_times, t_values);
    doc.write_gltf(dir, "sign-flips");
}

fn step_and_cubic(dir: &Path) {
    let mut doc = Doc::new();
    let mesh = doc.morph_triangle();
    let node = doc.node(json!({ "name": "Morpher", "mesh": mesh }));
    let anim = doc.animation("StepAndCubic");
    // STEP scale: switches at 0.3 s and 0.7 s, off the 30 fps grid.
    let s_times = doc.floats(&[0.0, 0.3, 0.7], "SCALAR", true);
    let s_values = doc.floats(&[1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 0.5, 0.5, 0.5], "VEC3", false);
    doc.sampler_channel(anim, node, "scale", "STEP", s_times, s_values);
    // CUBICSPLINE rotation with non-zero tangents (in, value, out per key).
    let z = [0.0, 0.0, 1.0];
    let (q0, q1, q2) = (rot(z, 0.0), rot(z, 120.0), rot(z, 200.0));
    let tangent = |q: [f64; 4], s: f64| [q[0] * s, q[1] * s, q[2] * s, q[3] * s - 0.2 * s];
    let cubic = [
        [0.0; 4],
        q0,
        tangent(q1, 0.8),
        tangent(q1, -0.5),
        q1,
        tangent(q2, 0.6),
        tangent(q0, 0.3),
        q2,
        [0.0; 4],
    ];
    let r_times = doc.floats(&[0.1, 0.8, 1.6], "SCALAR", true);
    let r_values = doc.floats(&f32s(&cubic), "VEC4", false);
    doc.sampler_channel(anim, node, "rotation", "CUBICSPLINE", r_times, r_values);
    // CUBICSPLINE weights: 2 targets, (in, value, out) triplets per target.
    let w_times = doc.floats(&[0.0, 1.0, 2.0], "SCALAR", true);
    #[rustfmt::skip]
    let w = [
        0.0, 0.0, 0.0, 0.0, 1.5, -1.0,
        0.0, 0.0, 1.0, 0.0, 0.0, 0.0,
        -1.0, 1.0, 0.0, 1.0, 0.0, 0.0,
    ];
    let w_values = doc.floats(&w, "SCALAR", false);
    doc.sampler_channel(anim, node, "weights", "CUBICSPLINE", w_times, w_values);
    doc.write_glb(dir, "step-and-cubic");
}

fn quantized_sparse(dir: &Path) {
    let mut doc = Doc::new();
    doc.root["extensionsUsed"] = json!(["KHR_mesh_quantization"]);
    doc.root["extensionsRequired"] = json!(["KHR_mesh_quantization"]);
    let mesh = doc.morph_triangle();
    let spinner = doc.node(json!({ "name": "Spinner" }));
    let morpher = doc.node(json!({ "name": "Morpher", "mesh": mesh }));
    let anim = doc.animation("Quantized");
    // The Spinner keys of sign-flips.gltf, stored as normalized shorts.
    let (times, keys) = spinner_keys();
    let input = doc.floats(&times, "SCALAR", true);
    let flat: Vec<f64> = keys.iter().flatten().copied().collect();
    let output = doc.shorts(&flat, "VEC4");
    doc.sampler_channel(anim, spinner, "rotation", "LINEAR", input, output);
    // Sparse translation over a base bufferView: keys 1 and 3 substituted.
    let t_times = doc.floats(&[0.0, 0.5, 1.0, 1.5, 2.0], "SCALAR", true);
    let base = doc.floats(&[0.0; 15], "VEC3", false);
    let idx_view = doc.view(&[1u8, 3u8]);
    let val: Vec<u8> = [0.0f32, 1.0, 0.0, 0.0, -1.0, 2.0]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let val_view = doc.view(&val);
    doc.root["accessors"][base]["sparse"] = json!({
        "count": 2,
        "indices": { "bufferView": idx_view, "componentType": 5121 },
        "values": { "bufferView": val_view },
    });
    doc.sampler_channel(anim, spinner, "translation", "LINEAR", t_times, base);
    // Sparse weights with no bufferView at all: zeros except two values.
    let w_times = doc.floats(&[0.0, 1.0, 2.0], "SCALAR", true);
    let w_idx = doc.view(&[2u8, 0, 5, 0]);
    let w_val: Vec<u8> = [1.0f32, 0.75].iter().flat_map(|v| v.to_le_bytes()).collect();
    let w_val_view = doc.view(&w_val);
    let weights = doc.push(
        "accessors",
        json!({
            "componentType": 5126, "count": 6, "type": "SCALAR",
            "sparse": { "count": 2, "indices": { "bufferView": w_idx, "componentType": 5123 }, "values": { "bufferView": w_val_view } },
        }),
    );
    doc.sampler_channel(anim, morpher, "weights", "LINEAR", w_times, weights);
    doc.write_glb(dir, "quantized-sparse");
}

fn pointer_and_extras(dir: &Path) {
    let mut doc = Doc::new();
    doc.root["extensionsUsed"] = json!(["KHR_animation_pointer", "EXT_keyslerp_sample"]);
    doc.root["extras"] = json!({ "pipeline": { "stage": "rig", "revision": 7 } });
    doc.root["extensions"] = json!({ "EXT_keyslerp_sample": { "note": "unknown to every tool" } });
    doc.root["asset"]["extras"] = json!({ "source": "make_samples" });
    let a = doc.node(
        json!({ "name": "Driven", "extras": { "tag": "a" }, "extensions": { "EXT_keyslerp_sample": { "id": 1 } } }),
    );
    let b = doc.node(json!({ "name": "Pointed", "rotation": [0.0, 0.0, 0.0, 1.0] }));
    let anim = doc.animation("Mixed");
    let times = doc.floats(&[0.0, 0.5, 1.25], "SCALAR", true);
    let x = [1.0, 0.0, 0.0];
    let keys = doc.floats(&f32s(&[rot(x, 0.0), rot(x, 100.0), rot(x, 30.0)]), "VEC4", false);
    doc.sampler_channel(anim, a, "rotation", "LINEAR", times, keys);
    let p_keys = doc.floats(&f32s(&[rot(x, 0.0), rot(x, 60.0), rot(x, 0.0)]), "VEC4", false);
    let ad = &mut doc.root["animations"][anim];
    ad["extras"] = json!({ "clip": "mixed" });
    ad["samplers"][0]["extras"] = json!({ "sampler": "kept" });
    ad["samplers"][0]["extensions"] = json!({ "EXT_keyslerp_sample": { "sampler": true } });
    ad["channels"][0]["extras"] = json!({ "channel": "kept" });
    ad["channels"][0]["extensions"] = json!({ "EXT_keyslerp_sample": { "channel": true } });
    // A KHR_animation_pointer channel: no target.node, carried over as is.
    ad["samplers"]
        .as_array_mut()
        .unwrap()
        .push(json!({ "input": times, "output": p_keys }));
    ad["channels"].as_array_mut().unwrap().push(json!({
        "sampler": 1,
        "target": { "path": "pointer", "extensions": { "KHR_animation_pointer": { "pointer": format!("/nodes/{b}/rotation") } } },
    }));
    doc.write_embedded(dir, "pointer-and-extras");
}

/// Writes every sample into `dir`.
pub fn write_samples(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    sign_flips(dir);
    step_and_cubic(dir);
    quantized_sparse(dir);
    pointer_and_extras(dir);
}

#[allow(dead_code)]
fn main() {
    let dir: PathBuf = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| "samples".into());
    write_samples(&dir);
}
