//! The gate agrees with the resampler: over the bundled samples, every
//! shared asset, the bad inputs the CLI tests build and mutations of all of
//! them, with the same options,
//!
//! - `resample` exits 2 exactly when `check` lists an error finding (or
//!   cannot read the file), exactly when `report` exits 2;
//! - `resample`'s message is one of `check`'s error findings, with its JSON
//!   path and message, and `report` prints the same message;
//! - a run that exits 0 wrote its output; nothing ever panics.
//!
//! Runs without the test harness so that it always prints the size of its
//! corpus.
// The standard library's math is the independent reference in tests.
#![allow(clippy::disallowed_methods)]

mod common;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use base64::Engine as _;
use serde_json::{Value, json};

/// An asset taken apart: its JSON document and the bytes of each buffer.
#[derive(Clone)]
struct Parts {
    json: Value,
    buffers: Vec<Vec<u8>>,
}

impl Parts {
    fn read(file: &Path) -> Parts {
        let bytes = std::fs::read(file).unwrap();
        let blob = bytes
            .starts_with(b"glTF")
            .then(|| {
                gltf::binary::Glb::from_slice(&bytes)
                    .unwrap()
                    .bin
                    .map(|b| b.into_owned())
            })
            .flatten();
        let json = common::read_json(file);
        let buffers = json["buffers"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|b| match b["uri"].as_str() {
                None => blob.clone().unwrap(),
                Some(uri) => match uri.split_once(";base64,") {
                    Some((_, data)) => base64::engine::general_purpose::STANDARD.decode(data).unwrap(),
                    None => std::fs::read(file.parent().unwrap().join(uri)).unwrap(),
                },
            })
            .collect();
        Parts { json, buffers }
    }

    /// Writes `in.gltf` and one `b<i>.bin` per buffer into `dir`.
    fn write(&self, dir: &Path) -> PathBuf {
        let mut json = self.json.clone();
        if let Some(buffers) = json.get_mut("buffers").and_then(Value::as_array_mut) {
            for (i, b) in buffers.iter_mut().enumerate() {
                if b.is_object() && i < self.buffers.len() {
                    b["uri"] = json!(format!("b{i}.bin"));
                }
            }
        }
        for (i, data) in self.buffers.iter().enumerate() {
            std::fs::write(dir.join(format!("b{i}.bin")), data).unwrap();
        }
        let file = dir.join("in.gltf");
        std::fs::write(&file, serde_json::to_vec(&json).unwrap()).unwrap();
        file
    }

    /// The bytes of element `k` of accessor `a` when it is a plain float
    /// accessor on a buffer view: (buffer, byte offset, element size).
    fn float_element(&self, a: usize, k: usize) -> Option<(usize, usize, usize)> {
        let acc = self.json.get("accessors")?.get(a)?;
        if acc.get("componentType")? != 5126 || acc.get("sparse").is_some() {
            return None;
        }
        let width: usize = match acc.get("type")?.as_str()? {
            "SCALAR" => 1,
            "VEC3" => 3,
            "VEC4" => 4,
            _ => return None,
        };
        if k as u64 >= acc.get("count")?.as_u64()? {
            return None;
        }
        let view = self
            .json
            .get("bufferViews")?
            .get(acc.get("bufferView")?.as_u64()? as usize)?;
        let stride = view
            .get("byteStride")
            .and_then(Value::as_u64)
            .map_or(4 * width, |s| s as usize);
        let offset = view.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize
            + acc.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize
            + k * stride;
        Some((view.get("buffer")?.as_u64()? as usize, offset, 4 * width))
    }

    /// Writes `values` over element `k` of float accessor `a`.
    fn put(&mut self, a: usize, k: usize, values: &[f32]) -> bool {
        let Some((b, at, size)) = self.float_element(a, k) else {
            return false;
        };
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        if bytes.len() > size || at + bytes.len() > self.buffers[b].len() {
            return false;
        }
        self.buffers[b][at..at + bytes.len()].copy_from_slice(&bytes);
        true
    }

    fn get(&self, a: usize, k: usize) -> Option<f32> {
        let (b, at, _) = self.float_element(a, k)?;
        let s = self.buffers[b].get(at..at + 4)?;
        Some(f32::from_le_bytes([s[0], s[1], s[2], s[3]]))
    }

    /// The first sampler of a rotation channel: (animation, sampler, input, output).
    fn rotation_sampler(&self) -> Option<(usize, usize, usize, usize)> {
        for (a, anim) in self.json.get("animations")?.as_array()?.iter().enumerate() {
            for ch in anim.get("channels")?.as_array()? {
                if ch.pointer("/target/path")? == "rotation" {
                    let s = ch.get("sampler")?.as_u64()? as usize;
                    let sampler = anim.get("samplers")?.get(s)?;
                    let input = sampler.get("input")?.as_u64()? as usize;
                    let output = sampler.get("output")?.as_u64()? as usize;
                    return Some((a, s, input, output));
                }
            }
        }
        None
    }

    /// The first place matching `pattern`, a JSON pointer where `*` stands
    /// for any array index.
    fn find(&self, pattern: &str) -> Option<String> {
        fn walk(v: &Value, rest: &[&str], at: String) -> Option<String> {
            let Some((first, tail)) = rest.split_first() else {
                return Some(at);
            };
            if *first == "*" {
                let items = v.as_array()?;
                return items
                    .iter()
                    .enumerate()
                    .find_map(|(i, item)| walk(item, tail, format!("{at}/{i}")));
            }
            walk(v.get(*first)?, tail, format!("{at}/{first}"))
        }
        let steps: Vec<&str> = pattern.trim_start_matches('/').split('/').collect();
        walk(&self.json, &steps, String::new())
    }

    fn set(&mut self, pointer: &str, value: Value) -> bool {
        match self.json.pointer_mut(pointer) {
            Some(v) => {
                *v = value;
                true
            }
            None => false,
        }
    }
}

/// Places that hold an index, one per kind of reference.
const REFERENCES: &[&str] = &[
    "/meshes/*/primitives/*/attributes/POSITION",
    "/meshes/*/primitives/*/indices",
    "/meshes/*/primitives/*/targets/*/POSITION",
    "/skins/*/inverseBindMatrices",
    "/animations/*/samplers/*/input",
    "/animations/*/samplers/*/output",
    "/animations/*/channels/*/sampler",
    "/animations/*/channels/*/target/node",
    "/accessors/*/bufferView",
    "/accessors/*/sparse/indices/bufferView",
    "/accessors/*/sparse/values/bufferView",
    "/images/*/bufferView",
    "/bufferViews/*/buffer",
];

type Mutation = (&'static str, Box<dyn Fn(&mut Parts) -> bool>);

/// Mutations of an asset: each returns false where it does not apply.
fn mutations() -> Vec<Mutation> {
    type Edit = (&'static str, fn(&mut Parts) -> bool);
    let edits: Vec<Edit> = vec![
        ("meshopt", |p| {
            p.json["extensionsUsed"] = json!(["EXT_meshopt_compression"]);
            true
        }),
        ("khr-meshopt", |p| {
            let used = p.json["extensionsUsed"].as_array().cloned().unwrap_or_default();
            let mut used = used;
            used.push(json!("KHR_meshopt_compression"));
            p.json["extensionsUsed"] = json!(used);
            true
        }),
        ("animations-not-array", |p| {
            p.json.get("animations").is_some() && p.set("/animations", json!({}))
        }),
        ("sampler-not-object", |p| p.set("/animations/0/samplers/0", json!(5))),
        ("unknown-interpolation", |p| {
            p.set("/animations/0/samplers/0/interpolation", json!("SMOOTH"))
        }),
        ("no-target", |p| {
            p.json
                .pointer_mut("/animations/0/channels/0")
                .and_then(Value::as_object_mut)
                .is_some_and(|c| c.remove("target").is_some())
        }),
        ("non-integer-input", |p| {
            p.set("/animations/0/samplers/0/input", json!("x"))
        }),
        ("negative-output", |p| {
            p.set("/animations/0/samplers/0/output", json!(-1))
        }),
        ("huge-count", |p| {
            let Some((_, _, _, out)) = p.rotation_sampler() else {
                return false;
            };
            p.set(&format!("/accessors/{out}/count"), json!(4_000_000_000u64))
        }),
        ("bad-component-type", |p| {
            let Some((_, _, _, out)) = p.rotation_sampler() else {
                return false;
            };
            p.set(&format!("/accessors/{out}/componentType"), json!(1))
        }),
        ("mat4-output", |p| {
            let Some((_, _, _, out)) = p.rotation_sampler() else {
                return false;
            };
            p.set(&format!("/accessors/{out}/type"), json!("MAT4"))
        }),
        ("vec3-rotation", |p| {
            let Some((_, _, _, out)) = p.rotation_sampler() else {
                return false;
            };
            p.set(&format!("/accessors/{out}/type"), json!("VEC3"))
        }),
        ("normalized-float", |p| {
            let Some((_, _, _, out)) = p.rotation_sampler() else {
                return false;
            };
            p.set(&format!("/accessors/{out}/normalized"), json!(true))
        }),
        ("unbacked-huge", |p| {
            let Some((_, _, _, out)) = p.rotation_sampler() else {
                return false;
            };
            let Some(acc) = p
                .json
                .pointer_mut(&format!("/accessors/{out}"))
                .and_then(Value::as_object_mut)
            else {
                return false;
            };
            acc.remove("bufferView");
            acc.insert("count".into(), json!(1u64 << 40));
            true
        }),
        ("view-past-buffer", |p| {
            p.set("/bufferViews/0/byteLength", json!(1_000_000_000u64))
        }),
        ("short-stride", |p| p.set("/bufferViews/0/byteStride", json!(3))),
        ("view-not-object", |p| p.set("/bufferViews/0", json!("v"))),
        ("nan-time", |p| {
            let Some((_, _, input, _)) = p.rotation_sampler() else {
                return false;
            };
            p.put(input, 0, &[f32::NAN])
        }),
        ("repeated-time", |p| {
            let Some((_, _, input, _)) = p.rotation_sampler() else {
                return false;
            };
            let Some(t0) = p.get(input, 0) else { return false };
            p.put(input, 1, &[t0])
        }),
        ("zero-rotation", |p| {
            let Some((a, s, _, out)) = p.rotation_sampler() else {
                return false;
            };
            let cubic = p.json["animations"][a]["samplers"][s]["interpolation"] == "CUBICSPLINE";
            p.put(out, usize::from(cubic), &[0.0; 4])
        }),
        ("nan-rotation", |p| {
            let Some((_, _, _, out)) = p.rotation_sampler() else {
                return false;
            };
            p.put(out, 0, &[f32::NAN])
        }),
        ("long-clip", |p| {
            let Some((_, _, input, _)) = p.rotation_sampler() else {
                return false;
            };
            let count = p.json["accessors"][input]["count"].as_u64().unwrap_or(0) as usize;
            count > 0 && p.put(input, count - 1, &[3e38])
        }),
    ];
    let mut out: Vec<Mutation> = edits
        .into_iter()
        .map(|(name, edit)| (name, Box::new(edit) as _))
        .collect();
    // One mutation per kind of reference: its first occurrence, out of range.
    for &pattern in REFERENCES {
        out.push((pattern, Box::new(move |p: &mut Parts| out_of_range(p, pattern))));
    }
    out
}

fn out_of_range(p: &mut Parts, pattern: &str) -> bool {
    match p.find(pattern) {
        Some(at) => p.set(&at, json!(9999)),
        None => false,
    }
}

/// One run of the three commands on one input.
struct Case {
    name: String,
    input: PathBuf,
    options: Vec<&'static str>,
    /// Keeps the folder of a written input alive.
    _dir: Option<tempfile::TempDir>,
}

const OPTION_SETS: &[&[&str]] = &[
    &[],
    &["--space", "minkowski"],
    &[
        "--space",
        "minkowski",
        "--on-invalid",
        "euclidean",
        "--fps",
        "30000/1001",
    ],
    // Reduced keys: refused where no keys hold the bound (bound-not-met).
    &["--max-rotation-error", "0.05", "--max-world-error", "0.01"],
];

fn run(args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    let o = common::keyslerp().args(args).output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Checks the agreement on one case; `Ok(refused)` or what disagrees.
fn agree(case: &Case, out_dir: &Path) -> Result<bool, String> {
    let input = case.input.as_os_str();
    let opts: Vec<&std::ffi::OsStr> = case.options.iter().map(std::ffi::OsStr::new).collect();
    let out = out_dir.join("out.glb");
    let _ = std::fs::remove_file(&out);
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "resample".as_ref(),
        input,
        "-o".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ];
    args.extend(&opts);
    let (r_code, _, r_err) = run(&args);
    let mut args: Vec<&std::ffi::OsStr> = vec!["report".as_ref(), input, "--format".as_ref(), "json".as_ref()];
    args.extend(&opts);
    let (p_code, _, p_err) = run(&args);
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "check".as_ref(),
        input,
        "--format".as_ref(),
        "json".as_ref(),
        "--fail-on".as_ref(),
        "error".as_ref(),
    ];
    args.extend(&opts);
    let (c_code, c_out, c_err) = run(&args);
    for (what, err) in [("resample", &r_err), ("report", &p_err), ("check", &c_err)] {
        if err.contains("panicked") || err.contains("RUST_BACKTRACE") {
            return Err(format!("{what} panicked: {err}"));
        }
    }
    let doc: Value =
        serde_json::from_str(&c_out).map_err(|e| format!("check printed no JSON ({e}): {c_out}{c_err}"))?;
    let file = &doc["files"][0];
    let errors: Vec<&Value> = file["findings"]
        .as_array()
        .map(|f| f.iter().filter(|f| f["severity"] == "error").collect())
        .unwrap_or_default();
    let unreadable = file["status"] == "error";
    let gate_refuses = unreadable || !errors.is_empty();
    let refused = r_code == 2;
    let summary = format!(
        "resample {r_code} ({}), report {p_code}, check {c_code} ({} error findings{})",
        r_err.trim(),
        errors.len(),
        if unreadable { ", unreadable" } else { "" }
    );
    if refused != gate_refuses || refused != (p_code == 2) || (c_code != 0) != gate_refuses {
        return Err(format!("disagree: {summary}; check: {file}"));
    }
    if ![0, 2].contains(&r_code) {
        return Err(format!("resample exited {r_code}: {summary}"));
    }
    if !refused {
        return if out.is_file() {
            Ok(false)
        } else {
            Err(format!("no output: {summary}"))
        };
    }
    if p_err != r_err {
        return Err(format!("report said {p_err:?}, resample {r_err:?}"));
    }
    let line = r_err.trim_end();
    let said = |f: &&Value| {
        let pointer = f["pointer"].as_str().unwrap_or_default();
        let at = if pointer.is_empty() {
            String::new()
        } else {
            format!("{pointer}: ")
        };
        let want = format!(
            "keyslerp: error: {}: {at}{}",
            case.input.display(),
            f["message"].as_str().unwrap_or_default()
        );
        line == want || line.starts_with(&format!("{want} ("))
    };
    let matched = if unreadable {
        file["error"]
            .as_str()
            .is_some_and(|e| line == format!("keyslerp: error: {e}"))
    } else {
        errors.iter().any(said)
    };
    if !matched {
        return Err(format!(
            "resample's message is none of check's: {summary}; check: {file}"
        ));
    }
    Ok(true)
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut originals = common::gltf_files(&root.join("samples"));
    if let Some(dir) = common::shared_assets() {
        originals.extend(common::gltf_files(&dir));
    }
    let mut cases = Vec::new();
    for file in &originals {
        for options in OPTION_SETS {
            cases.push(Case {
                name: format!("{} {}", file.display(), options.join(" ")),
                input: file.clone(),
                options: options.to_vec(),
                _dir: None,
            });
        }
    }
    let mutations = mutations();
    let mut mutated = 0;
    for file in &originals {
        let parts = Parts::read(file);
        for (name, mutate) in &mutations {
            let mut p = parts.clone();
            if !mutate(&mut p) {
                continue;
            }
            let dir = tempfile::tempdir().unwrap();
            let input = p.write(dir.path());
            // Size limits show at high rates; everything else at the default.
            let options = if *name == "long-clip" {
                vec!["--fps", "10000"]
            } else {
                Vec::new()
            };
            mutated += 1;
            cases.push(Case {
                name: format!("{} [{name}]", file.display()),
                input,
                options,
                _dir: Some(dir),
            });
        }
    }
    let cli = cli_cases(root);
    let n_cli = cli.len();
    cases.extend(cli);

    let next = AtomicUsize::new(0);
    let refused = AtomicUsize::new(0);
    let failures = std::sync::Mutex::new(Vec::new());
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get()).min(4);
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                let out_dir = tempfile::tempdir().unwrap();
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(case) = cases.get(i) else { break };
                    match agree(case, out_dir.path()) {
                        Ok(r) => {
                            refused.fetch_add(usize::from(r), Ordering::Relaxed);
                        }
                        Err(e) => failures.lock().unwrap().push(format!("{}: {e}", case.name)),
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    let refused = refused.into_inner();
    println!(
        "agreement: {} cases ({} files under {} option sets, {mutated} mutations of them, {n_cli} CLI test inputs): {} refused by all three commands, {} accepted by all three",
        cases.len(),
        originals.len(),
        OPTION_SETS.len(),
        refused,
        cases.len() - refused - failures.len()
    );
    for f in &failures {
        println!("FAILED {f}");
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases disagree",
        failures.len(),
        cases.len()
    );
    assert!(refused > cases.len() / 2, "the corpus must mostly be bad inputs");
    assert!(cases.len() - refused > originals.len(), "and hold good ones");
}

/// The bad inputs the CLI tests build from samples/sign-flips.gltf.
fn cli_cases(root: &Path) -> Vec<Case> {
    let sample = Parts::read(&root.join("samples/sign-flips.gltf"));
    type Edit = (&'static str, Vec<&'static str>, fn(&mut Parts));
    let edits: Vec<Edit> = vec![
        ("position-99", vec![], |p| {
            p.json["meshes"] = json!([{ "primitives": [{ "attributes": { "POSITION": 99 } }] }]);
        }),
        ("image-view-12", vec![], |p| {
            p.json["images"] = json!([{ "bufferView": 12, "mimeType": "image/png" }]);
        }),
        ("absurd-span", vec![], |p| {
            p.put(0, 0, &[-3e38]);
            p.put(0, 5, &[3e38]);
        }),
        ("cubic-overflow", vec!["--fps", "4"], |p| {
            // The translation track made CUBICSPLINE with values and
            // tangents of 3.3e38: the spline overshoots float32 between keys.
            p.json["animations"][0]["samplers"][1]["interpolation"] = json!("CUBICSPLINE");
            p.json["accessors"][3]["count"] = json!(9);
            p.json["bufferViews"][3]["byteLength"] = json!(108);
            p.json["buffers"][0]["byteLength"] = json!(168 - 36 + 108);
            p.buffers[0].truncate(168 - 36);
            p.buffers[0].extend((0..27).flat_map(|_| 3.3e38f32.to_le_bytes()));
        }),
        ("decode-budget", vec![], |p| {
            p.json["meshes"] = json!([{ "primitives": [{ "attributes": { "POSITION": 0 } }] }]);
            let acc = p.json["accessors"].as_array_mut().unwrap();
            acc.push(json!({ "componentType": 5126, "count": 1, "type": "SCALAR", "bufferView": 0 }));
            acc.push(json!({ "componentType": 5126, "count": 1u64 << 24, "type": "SCALAR" }));
            for n in 0..5 {
                p.json["animations"][0]["samplers"]
                    .as_array_mut()
                    .unwrap()
                    .push(json!({ "input": 4, "output": 5 }));
                p.json["animations"][0]["channels"]
                    .as_array_mut()
                    .unwrap()
                    .push(json!({ "sampler": 2 + n, "target": { "node": 0, "path": "weights" } }));
            }
        }),
        ("plain-shorts", vec![], |p| {
            p.json["accessors"][1]["componentType"] = json!(5122);
            p.json["accessors"][1]["count"] = json!(6);
        }),
    ];
    let mut out = Vec::new();
    for (name, options, edit) in edits {
        let mut p = sample.clone();
        edit(&mut p);
        let dir = tempfile::tempdir().unwrap();
        let input = p.write(dir.path());
        for extra in [&[][..], &["--space", "minkowski"][..]] {
            let mut options = options.clone();
            options.extend_from_slice(extra);
            out.push(Case {
                name: format!("sign-flips [{name}] {}", options.join(" ")),
                input: input.clone(),
                options,
                _dir: None,
            });
        }
        // The folder lives as long as the first case that uses it.
        if let Some(first) = out.iter_mut().rev().nth(1) {
            first._dir = Some(dir);
        }
    }
    out
}
