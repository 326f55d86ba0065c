//! Every shared sample asset (Khronos sample models, Blender glTF-IO test
//! scenes) resampled to .glb and .gltf, then read back with the gltf crate
//! and checked against an independent evaluation of the input, for
//! preservation of everything outside the animations, and with the Khronos
//! glTF-Validator.
// The standard library's math is the independent reference in tests.
#![allow(clippy::disallowed_methods)]

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use common::*;
use serde_json::Value;

struct Run {
    input: PathBuf,
    output: PathBuf,
    /// Frame rate as num/den.
    rate: (f64, f64),
}

/// Resamples every shared asset to `.glb` at 30 fps and to `.gltf` at
/// 30000/1001 fps, in `dir`.
fn resample_all(dir: &Path) -> Vec<Run> {
    let Some(assets) = shared_assets() else {
        return Vec::new();
    };
    let files = gltf_files(&assets);
    assert!(
        files.len() >= 20,
        "expected the shared asset collection, found {} files",
        files.len()
    );
    let mut runs = Vec::new();
    for input in files {
        let name = asset_name(&input);
        for (ext, fps, rate) in [("glb", "30", (30.0, 1.0)), ("gltf", "30000/1001", (30000.0, 1001.0))] {
            let output = dir.join(format!("{name}.{ext}"));
            let st = keyslerp()
                .arg("resample")
                .arg(&input)
                .arg("-o")
                .arg(&output)
                .args(["--fps", fps, "-q"])
                .output()
                .unwrap();
            assert!(
                st.status.success(),
                "{}: {}",
                input.display(),
                String::from_utf8_lossy(&st.stderr)
            );
            assert!(st.stderr.is_empty() && st.stdout.is_empty(), "-q printed something");
            runs.push(Run {
                input: input.clone(),
                output,
                rate,
            });
        }
    }
    runs
}

#[test]
fn frames_match_an_independent_evaluation_of_the_input() {
    let dir = tempfile::tempdir().unwrap();
    let mut checked_frames = 0usize;
    for run in resample_all(dir.path()) {
        checked_frames += check_frames(&run.input, &run.output, run.rate);
    }
    if shared_assets().is_some() {
        assert!(checked_frames > 10_000, "only {checked_frames} frames checked");
    }
}

/// Accessor indices used by meshes and skins, with a label.
fn geometry_accessors(json: &Value) -> Vec<(String, u64)> {
    let mut out = Vec::new();
    for (m, mesh) in json["meshes"].as_array().into_iter().flatten().enumerate() {
        for (p, prim) in mesh["primitives"].as_array().into_iter().flatten().enumerate() {
            for (name, v) in prim["attributes"].as_object().into_iter().flatten() {
                out.push((
                    format!("meshes[{m}].primitives[{p}].attributes.{name}"),
                    v.as_u64().unwrap(),
                ));
            }
            if let Some(v) = prim["indices"].as_u64() {
                out.push((format!("meshes[{m}].primitives[{p}].indices"), v));
            }
            for (t, target) in prim["targets"].as_array().into_iter().flatten().enumerate() {
                for (name, v) in target.as_object().into_iter().flatten() {
                    out.push((
                        format!("meshes[{m}].primitives[{p}].targets[{t}].{name}"),
                        v.as_u64().unwrap(),
                    ));
                }
            }
        }
    }
    for (s, skin) in json["skins"].as_array().into_iter().flatten().enumerate() {
        if let Some(v) = skin["inverseBindMatrices"].as_u64() {
            out.push((format!("skins[{s}].inverseBindMatrices"), v));
        }
    }
    out
}

/// The bytes of every element of an accessor (sparse accessors: their base).
fn element_bytes(loaded: &Loaded, index: usize) -> Vec<u8> {
    let acc = loaded.doc.accessors().nth(index).unwrap();
    let Some(view) = acc.view() else { return Vec::new() };
    let data = &loaded.buffers[view.buffer().index()];
    let stride = view.stride().unwrap_or(acc.size());
    let mut out = Vec::new();
    for e in 0..acc.count() {
        let start = view.offset() + acc.offset() + e * stride;
        out.extend_from_slice(&data[start..start + acc.size()]);
    }
    out
}

/// Meshes or skins with every accessor index replaced by null.
fn mask_accessor_refs(v: &Value) -> Value {
    let mut v = v.clone();
    for item in v.as_array_mut().into_iter().flatten() {
        if let Some(ibm) = item.get_mut("inverseBindMatrices") {
            *ibm = Value::Null;
        }
        for prim in item
            .get_mut("primitives")
            .and_then(Value::as_array_mut)
            .into_iter()
            .flatten()
        {
            for a in prim
                .get_mut("attributes")
                .and_then(Value::as_object_mut)
                .into_iter()
                .flat_map(|m| m.values_mut())
            {
                *a = Value::Null;
            }
            if let Some(i) = prim.get_mut("indices") {
                *i = Value::Null;
            }
            for t in prim
                .get_mut("targets")
                .and_then(Value::as_array_mut)
                .into_iter()
                .flatten()
            {
                t.as_object_mut().unwrap().values_mut().for_each(|a| *a = Value::Null);
            }
        }
    }
    v
}

fn view_bytes(file: &Path, view: usize) -> Vec<u8> {
    let loaded = load(file);
    let v = loaded.doc.views().nth(view).unwrap();
    loaded.buffers[v.buffer().index()][v.offset()..v.offset() + v.length()].to_vec()
}

fn without(v: &Value, keys: &[&str]) -> Value {
    let mut v = v.clone();
    if let Some(o) = v.as_object_mut() {
        for k in keys {
            o.shift_remove(*k);
        }
    }
    v
}

#[test]
fn everything_outside_the_animations_is_preserved() {
    let dir = tempfile::tempdir().unwrap();
    for run in resample_all(dir.path()) {
        let ctx = run.output.display().to_string();
        let a = read_json(&run.input);
        let b = read_json(&run.output);
        for (key, value) in a.as_object().unwrap() {
            match key.as_str() {
                "accessors" | "bufferViews" | "buffers" | "animations" | "images" => {}
                // Accessor indices may be renumbered; what they point at is
                // compared below.
                "meshes" | "skins" => assert_eq!(
                    mask_accessor_refs(&b[key]),
                    mask_accessor_refs(value),
                    "{ctx}: {key} changed"
                ),
                _ => assert_eq!(&b[key], value, "{ctx}: {key} changed"),
            }
        }
        // Images: everything but the URI, which must still name the same file.
        for (i, (ia, ib)) in a["images"]
            .as_array()
            .into_iter()
            .flatten()
            .zip(b["images"].as_array().unwrap_or(&vec![]))
            .enumerate()
        {
            assert_eq!(
                without(ia, &["uri", "bufferView"]),
                without(ib, &["uri", "bufferView"]),
                "{ctx}: images[{i}]"
            );
            if let (Some(va), Some(vb)) = (ia["bufferView"].as_u64(), ib["bufferView"].as_u64()) {
                assert_eq!(
                    view_bytes(&run.input, va as usize),
                    view_bytes(&run.output, vb as usize),
                    "{ctx}: images[{i}] data"
                );
            }
            if let (Some(ua), Some(ub)) = (ia["uri"].as_str(), ib["uri"].as_str()) {
                if ua.starts_with("data:") {
                    assert_eq!(ua, ub);
                    continue;
                }
                let fa = run.input.parent().unwrap().join(ua).canonicalize().unwrap();
                let fb = run
                    .output
                    .parent()
                    .unwrap()
                    .join(ub)
                    .canonicalize()
                    .unwrap_or_else(|e| panic!("{ctx}: images[{i}].uri {ub}: {e}"));
                assert_eq!(fa, fb, "{ctx}: images[{i}] resolves elsewhere");
            }
        }
        assert_eq!(
            a["images"].as_array().map(Vec::len),
            b["images"].as_array().map(Vec::len),
            "{ctx}: image count"
        );
        // Animations: channels unchanged; samplers unchanged but for their data.
        let (aa, ba) = (a["animations"].as_array().unwrap(), b["animations"].as_array().unwrap());
        assert_eq!(aa.len(), ba.len());
        for (i, (x, y)) in aa.iter().zip(ba).enumerate() {
            assert_eq!(
                without(x, &["samplers"]),
                without(y, &["samplers"]),
                "{ctx}: animations[{i}]"
            );
            let (xs, ys) = (x["samplers"].as_array().unwrap(), y["samplers"].as_array().unwrap());
            assert_eq!(xs.len(), ys.len(), "{ctx}: animations[{i}].samplers");
            for (s, (p, q)) in xs.iter().zip(ys).enumerate() {
                let data = ["input", "output", "interpolation"];
                assert_eq!(
                    without(p, &data),
                    without(q, &data),
                    "{ctx}: animations[{i}].samplers[{s}]"
                );
            }
        }
        // Geometry and skin data: same accessors (up to placement), same bytes.
        let (la, lb) = (load(&run.input), load(&run.output));
        let (ga, gb) = (geometry_accessors(&a), geometry_accessors(&b));
        assert_eq!(
            ga.iter().map(|g| &g.0).collect::<Vec<_>>(),
            gb.iter().map(|g| &g.0).collect::<Vec<_>>(),
            "{ctx}"
        );
        for ((label, ia), (_, ib)) in ga.iter().zip(&gb) {
            let placement = ["bufferView", "byteOffset"];
            assert_eq!(
                without(&a["accessors"][*ia as usize], &placement),
                without(&b["accessors"][*ib as usize], &placement),
                "{ctx}: {label}"
            );
            assert_eq!(
                element_bytes(&la, *ia as usize),
                element_bytes(&lb, *ib as usize),
                "{ctx}: {label} data"
            );
        }
        // One buffer; no new unreferenced accessors (accessors the input
        // itself left unused are kept).
        assert_eq!(b["buffers"].as_array().map(Vec::len), Some(1), "{ctx}: buffers");
        assert_eq!(
            unreferenced_accessors(&b),
            unreferenced_accessors(&a),
            "{ctx}: unreferenced accessors"
        );
    }
}

fn unreferenced_accessors(json: &Value) -> usize {
    let mut used: BTreeSet<u64> = geometry_accessors(json).into_iter().map(|g| g.1).collect();
    for anim in json["animations"].as_array().into_iter().flatten() {
        for s in anim["samplers"].as_array().unwrap() {
            used.insert(s["input"].as_u64().unwrap());
            used.insert(s["output"].as_u64().unwrap());
        }
    }
    let count = json["accessors"].as_array().map_or(0, Vec::len) as u64;
    (0..count).filter(|i| !used.contains(i)).count()
}

#[test]
fn output_passes_the_khronos_validator() {
    let dir = tempfile::tempdir().unwrap();
    let runs = resample_all(dir.path());
    if runs.is_empty() {
        return;
    }
    let files: Vec<&Path> = runs
        .iter()
        .flat_map(|r| [r.input.as_path(), r.output.as_path()])
        .collect();
    let reports = common::node_json_lines("validate.mjs", &files);
    assert_eq!(reports.len(), 2 * runs.len());
    for pair in reports.chunks(2) {
        let (before, after) = (
            common::validator_error_codes(&pair[0]),
            common::validator_error_codes(&pair[1]),
        );
        let new: Vec<_> = after.difference(&before).collect();
        assert!(
            new.is_empty(),
            "{}: new validator errors {new:?}: {}",
            pair[1]["file"],
            pair[1]["errors"]
        );
        assert!(
            pair[1]["numErrors"].as_u64() <= pair[0]["numErrors"].as_u64(),
            "{}",
            pair[1]["file"]
        );
    }
}

#[test]
fn output_is_byte_identical_across_runs() {
    let (d1, d2) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let (r1, r2) = (resample_all(d1.path()), resample_all(d2.path()));
    for (x, y) in r1.iter().zip(&r2) {
        assert_eq!(
            std::fs::read(&x.output).unwrap(),
            std::fs::read(&y.output).unwrap(),
            "{}",
            x.output.display()
        );
        if x.output.extension().unwrap() == "gltf" {
            let (bx, by) = (x.output.with_extension("bin"), y.output.with_extension("bin"));
            assert_eq!(std::fs::read(bx).unwrap(), std::fs::read(by).unwrap());
        }
    }
}
