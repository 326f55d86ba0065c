//! Shared test helpers: locating the shared assets, running the CLI, and an
//! evaluation of glTF animations that is independent of the crate under
//! test (the gltf crate's readers, glam's axis–angle quaternion powers and
//! the specification's Hermite formula written out again).
#![allow(dead_code)]

pub mod players;

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::DQuat;
use std::collections::BTreeSet;

use gltf::animation::{Interpolation, Property, util::ReadOutputs};
use serde_json::Value;

/// `../shared/assets`, or `None` outside CI when it is absent. Under
/// `CI=true` a missing folder is a failure, never a skip.
pub fn shared_assets() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/assets");
    if dir.is_dir() {
        return Some(dir);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("{} is missing; CI needs the shared sample assets", dir.display());
    }
    eprintln!("note: {} not found; asset tests skipped outside CI", dir.display());
    None
}

/// Every .gltf and .glb below `dir`, sorted.
pub fn gltf_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if matches!(p.extension().and_then(|e| e.to_str()), Some("gltf" | "glb")) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// A unique, readable name for an asset file: its folder and stem.
pub fn asset_name(file: &Path) -> String {
    let folder = file.parent().and_then(|p| p.file_name()).unwrap().to_string_lossy();
    let stem = file.file_stem().unwrap().to_string_lossy();
    format!("{folder}-{stem}")
}

/// Copies the folder `from` and everything below it to `to`.
pub fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_tree(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// Runs the npm gltfpack that scripts/test.sh installs into tests/js on
/// `input`, writing `output`, with `flags` and its keys kept (`-af 0`: no
/// resampling of its own).
pub fn gltfpack(input: &Path, output: &Path, flags: &[&str]) {
    let cli = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/js/node_modules/gltfpack/cli.js");
    assert!(
        cli.is_file(),
        "{} is missing; scripts/test.sh installs it",
        cli.display()
    );
    let mut args = vec!["-i".as_ref(), input.as_os_str(), "-o".as_ref(), output.as_os_str()];
    args.extend(["-af", "0"].iter().chain(flags).map(std::ffi::OsStr::new));
    let out = Command::new("node").arg(cli).args(&args).output().unwrap();
    assert!(
        out.status.success(),
        "gltfpack {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Runs the Node.js script `tests/js/NAME` with `args` and parses the JSON
/// object it prints on each line.
pub fn node_json_lines<A: AsRef<std::ffi::OsStr>>(name: &str, args: &[A]) -> Vec<Value> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/js").join(name);
    let out = Command::new("node")
        .arg(&script)
        .args(args)
        .output()
        .expect("node must be installed (scripts/test.sh)");
    assert!(
        out.status.success(),
        "{name} failed (npm ci in tests/js?): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

pub fn keyslerp() -> Command {
    Command::new(env!("CARGO_BIN_EXE_keyslerp"))
}

/// Runs `keyslerp resample INPUT -o OUTPUT -q EXTRA...` and asserts it succeeds.
pub fn resample_ok(input: &Path, output: &Path, extra: &[&str]) {
    let out = keyslerp()
        .arg("resample")
        .arg(input)
        .arg("-o")
        .arg(output)
        .arg("-q")
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}: {}",
        input.display(),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The binary chunk of the GLB `file`.
pub fn glb_bin(file: &Path) -> Vec<u8> {
    let bytes = std::fs::read(file).unwrap();
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let at = 20 + json_len;
    let len = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    bytes[at + 8..at + 8 + len].to_vec()
}

/// The error codes of a report of tests/js/validate.mjs (the first word
/// of each error).
pub fn validator_error_codes(report: &Value) -> BTreeSet<String> {
    report["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_str().unwrap().split(' ').next().unwrap().to_string())
        .collect()
}

/// A JSON array of numbers.
pub fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The JSON document of a .gltf or .glb file.
pub fn read_json(file: &Path) -> Value {
    let bytes = std::fs::read(file).unwrap();
    if bytes.starts_with(b"glTF") {
        let glb = gltf::binary::Glb::from_slice(&bytes).unwrap();
        serde_json::from_slice(&glb.json).unwrap()
    } else {
        serde_json::from_slice(&bytes).unwrap()
    }
}

/// A document and its buffers, through the gltf crate.
pub struct Loaded {
    pub doc: gltf::Document,
    pub buffers: Vec<gltf::buffer::Data>,
}

pub fn load(file: &Path) -> Loaded {
    let bytes = std::fs::read(file).unwrap();
    let gltf = gltf::Gltf::from_slice_without_validation(&bytes).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let buffers = gltf::import_buffers(&gltf.document, file.parent(), gltf.blob.clone()).unwrap();
    Loaded {
        doc: gltf.document,
        buffers,
    }
}

/// One channel as the gltf crate reads it.
#[derive(Debug, Clone)]
pub struct RefChannel {
    pub node: usize,
    pub property: Property,
    pub interpolation: Interpolation,
    pub sampler: usize,
    pub times: Vec<f64>,
    /// Output elements, each `width` scalars (tangent triplets for cubic).
    pub values: Vec<f64>,
    pub width: usize,
}

impl Loaded {
    pub fn channels(&self, animation: usize) -> Vec<RefChannel> {
        let anim = self.doc.animations().nth(animation).unwrap();
        anim.channels()
            .map(|ch| {
                let reader = ch.reader(|b| Some(&self.buffers[b.index()]));
                let times: Vec<f64> = reader.read_inputs().unwrap().map(f64::from).collect();
                let values: Vec<f64> = match reader.read_outputs().unwrap() {
                    ReadOutputs::Translations(it) => it.flatten().map(f64::from).collect(),
                    ReadOutputs::Scales(it) => it.flatten().map(f64::from).collect(),
                    ReadOutputs::Rotations(r) => r.into_f32().flatten().map(f64::from).collect(),
                    ReadOutputs::MorphTargetWeights(w) => w.into_f32().map(f64::from).collect(),
                };
                let interpolation = ch.sampler().interpolation();
                let per_key = if interpolation == Interpolation::CubicSpline {
                    3
                } else {
                    1
                };
                let width = values.len() / (times.len() * per_key);
                RefChannel {
                    node: ch.target().node().index(),
                    property: ch.target().property(),
                    interpolation,
                    sampler: ch.sampler().index(),
                    times,
                    values,
                    width,
                }
            })
            .collect()
    }

    pub fn animation_count(&self) -> usize {
        self.doc.animations().count()
    }
}

fn quat(v: &[f64]) -> DQuat {
    DQuat::from_xyzw(v[0], v[1], v[2], v[3])
}

impl RefChannel {
    fn element(&self, i: usize) -> &[f64] {
        &self.values[i * self.width..(i + 1) * self.width]
    }

    /// Value of key `k` (the middle of the triplet for cubic splines).
    pub fn key(&self, k: usize) -> &[f64] {
        match self.interpolation {
            Interpolation::CubicSpline => self.element(3 * k + 1),
            _ => self.element(k),
        }
    }

    /// What the glTF 2.0 specification says a player shows at time `t`.
    pub fn evaluate(&self, t: f64) -> Vec<f64> {
        let n = self.times.len();
        let rotation = self.property == Property::Rotation;
        let norm = |v: Vec<f64>| -> Vec<f64> {
            if rotation {
                let q = quat(&v).normalize();
                q.to_array().to_vec()
            } else {
                v
            }
        };
        if t <= self.times[0] {
            return norm(self.key(0).to_vec());
        }
        if t >= self.times[n - 1] {
            return norm(self.key(n - 1).to_vec());
        }
        let i = self.times.partition_point(|&k| k <= t) - 1;
        let (t0, t1) = (self.times[i], self.times[i + 1]);
        let u = (t - t0) / (t1 - t0);
        match self.interpolation {
            Interpolation::Step => norm(self.key(i).to_vec()),
            Interpolation::Linear if rotation => {
                // a (a⁻¹ b)^u along the shorter arc, through axis and angle.
                let a = quat(self.key(i)).normalize();
                let mut b = quat(self.key(i + 1)).normalize();
                if a.dot(b) < 0.0 {
                    b = -b;
                }
                let (axis, angle) = (a.conjugate() * b).to_axis_angle();
                (a * DQuat::from_axis_angle(axis, angle * u)).to_array().to_vec()
            }
            Interpolation::Linear => {
                let (a, b) = (self.key(i), self.key(i + 1));
                a.iter().zip(b).map(|(a, b)| a * (1.0 - u) + b * u).collect()
            }
            Interpolation::CubicSpline => {
                let td = t1 - t0;
                let (u2, u3) = (u * u, u * u * u);
                let v0 = self.element(3 * i + 1);
                let b0 = self.element(3 * i + 2);
                let a1 = self.element(3 * (i + 1));
                let v1 = self.element(3 * (i + 1) + 1);
                let v: Vec<f64> = (0..self.width)
                    .map(|k| {
                        (2.0 * u3 - 3.0 * u2 + 1.0) * v0[k]
                            + td * (u3 - 2.0 * u2 + u) * b0[k]
                            + (-2.0 * u3 + 3.0 * u2) * v1[k]
                            + td * (u3 - u2) * a1[k]
                    })
                    .collect();
                norm(v)
            }
        }
    }
}

/// The output frame times for a clip spanning [t0, t1] at `fps`, written out
/// from the documented rule: every k/fps in [t0, t1], plus t0 and t1, with
/// grid times within 1e-6 s of an end merged into it.
pub fn expected_grid(t0: f64, t1: f64, num: f64, den: f64) -> Vec<f64> {
    let fps = num / den;
    let mut out = vec![t0];
    let mut k = (t0 * fps).floor() as i64 - 1;
    loop {
        let g = k as f64 * den / num;
        if g >= t1 - 1e-6 {
            break;
        }
        if g > t0 + 1e-6 {
            out.push(g);
        }
        k += 1;
    }
    if t1 > t0 {
        out.push(t1);
    }
    out
}

fn align(reference: &[f64], q: &[f64]) -> DQuat {
    let q = DQuat::from_xyzw(q[0], q[1], q[2], q[3]);
    let r = DQuat::from_xyzw(reference[0], reference[1], reference[2], reference[3]);
    if r.dot(q) < 0.0 { -q } else { q }
}

/// Checks every frame of `output_file` (resampled from `input_file` at
/// `rate` = (num, den) fps) against the independent evaluation: the time
/// grid, values, unit norm and sign continuity of rotations, STEP channels
/// kept, one shared time accessor per animation. Returns the number of
/// frames checked.
pub fn check_frames(input_file: &Path, output_file: &Path, rate: (f64, f64)) -> usize {
    let mut checked_frames = 0;
    let ctx = output_file.display().to_string();
    let input = load(input_file);
    let output = load(output_file);
    let out_json = read_json(output_file);
    assert_eq!(input.animation_count(), output.animation_count(), "{ctx}");
    for a in 0..input.animation_count() {
        let ins = input.channels(a);
        let outs = output.channels(a);
        assert_eq!(ins.len(), outs.len(), "{ctx}: animations[{a}] channel count");
        let t0 = ins.iter().map(|c| c.times[0]).fold(f64::INFINITY, f64::min);
        let t1 = ins
            .iter()
            .map(|c| *c.times.last().unwrap())
            .fold(f64::NEG_INFINITY, f64::max);
        let grid = expected_grid(t0, t1, rate.0, rate.1);
        let mut shared_inputs = BTreeSet::new();
        for (c, (ic, oc)) in ins.iter().zip(&outs).enumerate() {
            let at = format!("{ctx}: animations[{a}].channels[{c}]");
            assert_eq!((ic.node, ic.property), (oc.node, oc.property), "{at}");
            if ic.interpolation == Interpolation::Step {
                // STEP channels keep their keys: every switch at its own time.
                assert_eq!(oc.interpolation, Interpolation::Step, "{at}");
                assert_eq!(oc.times, ic.times, "{at}");
                assert_eq!(oc.values, ic.values, "{at}");
                continue;
            }
            assert_eq!(oc.interpolation, Interpolation::Linear, "{at}");
            shared_inputs.insert(
                out_json["animations"][a]["samplers"][oc.sampler]["input"]
                    .as_u64()
                    .unwrap(),
            );
            assert_eq!(oc.times.len(), grid.len(), "{at}: frame count");
            assert_eq!(oc.times[0], t0, "{at}: first frame is the clip start");
            assert_eq!(*oc.times.last().unwrap(), t1, "{at}: last frame is the clip end");
            for (i, (&got, &want)) in oc.times.iter().zip(&grid).enumerate() {
                assert!((got - want).abs() <= 1e-6, "{at}: frame {i} at {got}, expected {want}");
            }
            for (i, &t) in oc.times.iter().enumerate() {
                let want = ic.evaluate(t);
                let got = oc.key(i);
                assert_eq!(got.len(), want.len(), "{at}: width");
                if ic.property == Property::Rotation {
                    let q = DQuat::from_xyzw(got[0], got[1], got[2], got[3]);
                    assert!(
                        (q.length() - 1.0).abs() <= 1e-6,
                        "{at}: frame {i} has norm {}",
                        q.length()
                    );
                    if i > 0 {
                        let prev = DQuat::from_slice(oc.key(i - 1));
                        assert!(prev.dot(q) >= 0.0, "{at}: sign flip between frames {} and {i}", i - 1);
                    }
                    let w = align(got, &want);
                    let err = (w - q).length();
                    assert!(err <= 2e-6, "{at}: frame {i} (t = {t}): {got:?} vs {want:?}");
                } else {
                    for (g, w) in got.iter().zip(&want) {
                        assert!(
                            (g - w).abs() <= 1e-5 * w.abs().max(1.0),
                            "{at}: frame {i} (t = {t}): {got:?} vs {want:?}"
                        );
                    }
                }
                checked_frames += 1;
            }
        }
        assert!(
            shared_inputs.len() <= 1,
            "{ctx}: animations[{a}] resampled channels must share one time accessor"
        );
    }

    checked_frames
}
