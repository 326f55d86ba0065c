//! `report` and `check`: the report describes exactly the frames `resample`
//! writes; golden files for one sample's JSON and SVG; the exit codes and
//! formats of `check` over clean and broken inputs.
// The standard library's math is the independent reference in tests.
#![allow(clippy::disallowed_methods)]

mod common;

use std::path::{Path, PathBuf};

use common::*;
use glam::DQuat;
use gltf::animation::Property;
use serde_json::{Value, json};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn run(args: &[&str]) -> (i32, String, String) {
    let out = keyslerp().current_dir(root()).args(args).output().unwrap();
    (
        out.status.code().expect("exited"),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn report_json(input: &Path, extra: &[&str]) -> Value {
    let mut args = vec!["report", input.to_str().unwrap(), "--format", "json"];
    args.extend_from_slice(extra);
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{}: {err}", input.display());
    serde_json::from_str(&out).unwrap()
}

/// The paper's V written out again: (|q_i − q_{i−1}| + |q_i − q_{i+1}|)/2,
/// one neighbour at the ends, on sign-aligned frames.
fn paper_v(frames: &[DQuat]) -> Vec<f64> {
    let mut f = frames.to_vec();
    for i in 1..f.len() {
        if f[i].dot(f[i - 1]) < 0.0 {
            f[i] = -f[i];
        }
    }
    let n = f.len();
    (0..n)
        .map(|i| {
            let d: Vec<f64> = [i.checked_sub(1), (i + 1 < n).then_some(i + 1)]
                .into_iter()
                .flatten()
                .map(|j| (f[i] - f[j]).length())
                .collect();
            if d.is_empty() {
                0.0
            } else {
                d.iter().sum::<f64>() / d.len() as f64
            }
        })
        .collect()
}

/// Angular speed in degrees per second written out again: the rotation
/// angle to each neighbour over the time step, averaged over the neighbours
/// (one at the ends). The angle is 4·asin(|q_a − q_b'|/2) from the chord
/// between the unit quaternions (q_b' the sign nearer q_a): accurate for
/// the tiny angles between frames, where 2·acos|q_a·q_b| is not.
fn angular_speed(times: &[f64], frames: &[DQuat]) -> Vec<f64> {
    let n = frames.len();
    let step = |a: usize, b: usize| {
        let (p, q) = (frames[a], frames[b]);
        let q = if p.dot(q) < 0.0 { -q } else { q };
        let chord = (p - q).length().min(2.0);
        4.0 * (chord / 2.0).asin().to_degrees() / (times[b] - times[a]).abs()
    };
    (0..n)
        .map(|i| {
            let s: Vec<f64> = [i.checked_sub(1), (i + 1 < n).then_some(i + 1)]
                .into_iter()
                .flatten()
                .map(|j| step(i.min(j), i.max(j)))
                .collect();
            if s.is_empty() {
                0.0
            } else {
                s.iter().sum::<f64>() / s.len() as f64
            }
        })
        .collect()
}

#[test]
fn report_describes_the_frames_resample_writes() {
    let mut inputs = vec![
        root().join("samples/sign-flips.gltf"),
        root().join("samples/step-and-cubic.glb"),
    ];
    if let Some(assets) = shared_assets() {
        inputs.extend(gltf_files(&assets));
    }
    let dir = tempfile::tempdir().unwrap();
    let mut channels = 0;
    for input in &inputs {
        for space in [
            &["--fps", "24"][..],
            &[
                "--fps",
                "30000/1001",
                "--space",
                "minkowski",
                "--on-invalid",
                "euclidean",
            ][..],
        ] {
            let out = dir.path().join("out.glb");
            let mut args = vec!["resample", input.to_str().unwrap(), "-o", out.to_str().unwrap(), "-q"];
            args.extend_from_slice(space);
            let (code, _, err) = run(&args);
            assert_eq!(code, 0, "{err}");
            let report = report_json(input, space);
            let written = load(&out);
            for c in report["channels"].as_array().unwrap() {
                let (a, ch) = (
                    c["animation"].as_u64().unwrap() as usize,
                    c["channel"].as_u64().unwrap() as usize,
                );
                let oc = &written.channels(a)[ch];
                assert_eq!(oc.property, Property::Rotation);
                let at = format!("{} {space:?} animations[{a}].channels[{ch}]", input.display());
                let times = common::f64s(&c["times"]);
                assert_eq!(times, oc.times, "{at}: report times are not the written frame times");
                let frames: Vec<DQuat> = (0..oc.times.len())
                    .map(|i| DQuat::from_slice(oc.key(i)).normalize())
                    .collect();
                let want = paper_v(&frames);
                let got = common::f64s(&c["velocity"]);
                assert_eq!(got.len(), want.len(), "{at}");
                for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                    assert!((g - w).abs() < 1e-7, "{at}: V[{i}] = {g}, written frames give {w}");
                }
                let want = angular_speed(&times, &frames);
                let got = common::f64s(&c["speed_deg_per_s"]);
                for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                    assert!(
                        (g - w).abs() <= 1e-6 * w.abs().max(1.0),
                        "{at}: speed[{i}] = {g}, written frames give {w}"
                    );
                }
                assert_eq!(c["frames"].as_u64().unwrap() as usize, times.len());
                channels += 1;
            }
        }
    }
    let want = if inputs.len() > 2 { 20 } else { 1 };
    assert!(channels > want, "{channels}");
}

fn golden(name: &str, actual: &str) {
    let path = root().join("tests/golden").join(name);
    if std::env::var("KEYSLERP_BLESS").is_ok_and(|v| v == "1") {
        let ci = std::env::var("CI").is_ok_and(|v| v == "true");
        assert!(!ci, "KEYSLERP_BLESS is for reviewing changes by hand, not for CI");
        std::fs::write(&path, actual).unwrap();
        return;
    }
    let expected = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (KEYSLERP_BLESS=1 writes it)", path.display()));
    assert!(
        expected == actual,
        "{} differs from the output (KEYSLERP_BLESS=1 rewrites it after review)",
        path.display()
    );
}

#[test]
fn golden_report_json_and_svg() {
    let (code, json_out, err) = run(&["report", "samples/sign-flips.gltf", "--format", "json", "--compare"]);
    assert_eq!(code, 0, "{err}");
    golden("sign-flips.report.json", &json_out);
    let dir = tempfile::tempdir().unwrap();
    let plot = dir.path().to_str().unwrap();
    // With --plot the document waits for the graphs: the same JSON.
    let (code, json_whole, err) = run(&[
        "report",
        "samples/sign-flips.gltf",
        "--format",
        "json",
        "--compare",
        "--plot",
        plot,
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(json_whole, json_out, "streamed and whole JSON reports differ");
    let (code, text, err) = run(&["report", "samples/sign-flips.gltf", "--compare", "--plot", plot]);
    assert_eq!(code, 0, "{err}");
    golden("sign-flips.report.txt", &text);
    // Without graphs, the text is made from summaries: the same text.
    let (code, summary_text, err) = run(&["report", "samples/sign-flips.gltf", "--compare"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(summary_text, text, "the text reports with and without graphs differ");
    let svg = std::fs::read_to_string(dir.path().join("anim0-channel0.svg")).unwrap();
    golden("sign-flips.anim0-channel0.svg", &svg);
    // Byte-identical on a second run.
    let again = tempfile::tempdir().unwrap();
    run(&[
        "report",
        "samples/sign-flips.gltf",
        "--compare",
        "--plot",
        again.path().to_str().unwrap(),
    ]);
    for f in ["anim0-channel0.svg", "index.html"] {
        assert_eq!(
            std::fs::read(dir.path().join(f)).unwrap(),
            std::fs::read(again.path().join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn report_json_fields() {
    let r = report_json(
        &root().join("samples/sign-flips.gltf"),
        &["--space", "minkowski", "--on-invalid", "euclidean"],
    );
    assert_eq!(r["space"], "minkowski");
    assert_eq!(r["fps"], "30");
    let c = &r["channels"][0];
    assert_eq!(c["node_name"], "Spinner");
    assert_eq!(c["keys"], 6);
    assert_eq!(c["sign_flips"], 3);
    assert_eq!(c["half_turn_segments"], 2);
    assert_eq!(c["time_range"], json!([0.5, 2.5]));
    let m = &c["minkowski"];
    assert_eq!(m["axis"], "y");
    assert_eq!(m["key_norms"].as_array().unwrap().len(), 6);
    // The one segment with no path (90° about y → 170° about a tilted axis,
    // keys on opposite sheets for every axis) has no ratio.
    let ratios = m["segment_end_speed_ratio"].as_array().unwrap();
    assert_eq!(ratios.len(), 5);
    assert_eq!(
        ratios.iter().filter(|r| r.is_null()).count(),
        m["euclidean_fallbacks"].as_u64().unwrap() as usize
    );
    assert!(c["speed_deg_per_s"].as_array().unwrap().len() == c["times"].as_array().unwrap().len());
}

fn check(args: &[&str]) -> (i32, String) {
    let mut all = vec!["check"];
    all.extend_from_slice(args);
    let (code, out, _) = run(&all);
    (code, out)
}

/// samples/sign-flips.gltf with its first rotation key's x set to NaN, in a
/// folder of its own.
fn broken_copy(dir: &Path) -> PathBuf {
    let mut bin = std::fs::read(root().join("samples/sign-flips.bin")).unwrap();
    bin[24..28].copy_from_slice(&f32::NAN.to_le_bytes());
    std::fs::write(dir.join("sign-flips.bin"), bin).unwrap();
    let json = std::fs::read(root().join("samples/sign-flips.gltf")).unwrap();
    let path = dir.join("nan.gltf");
    std::fs::write(&path, json).unwrap();
    path
}

#[test]
fn check_exit_codes() {
    // Clean samples pass.
    assert_eq!(
        check(&["samples/step-and-cubic.glb", "samples/pointer-and-extras.gltf"]).0,
        0
    );
    // Sign flips and half turns are warnings, which fail by default…
    let (code, out) = check(&["samples/sign-flips.gltf"]);
    assert_eq!(code, 1, "{out}");
    assert!(
        out.contains("warning sign-flip") && out.contains("warning half-turn"),
        "{out}"
    );
    // …but not with --fail-on error, nor when allowed, for every file or one.
    assert_eq!(check(&["samples/sign-flips.gltf", "--fail-on", "error"]).0, 0);
    assert_eq!(
        check(&[
            "samples/sign-flips.gltf",
            "--allow",
            "sign-flip",
            "--allow",
            "half-turn"
        ])
        .0,
        0
    );
    let (code, out) = check(&[
        "samples/sign-flips.gltf",
        "samples/quantized-sparse.glb",
        "--allow",
        "sign-flips.gltf=sign-flip",
        "--allow",
        "sign-flips.gltf=half-turn",
    ]);
    assert_eq!(
        code, 1,
        "quantized-sparse.glb has the same findings, not allowed: {out}"
    );
    assert!(out.contains("[allowed]"));
    assert!(out.contains("1 passed, 1 failed"), "{out}");
    // FILE in FILE=CODE matches whole path components only.
    let (code, out) = check(&[
        "samples/sign-flips.gltf",
        "--allow",
        "flips.gltf=sign-flip",
        "--allow",
        "half-turn",
    ]);
    assert_eq!(code, 1, "{out}");
    let line = |code: &str| out.lines().find(|l| l.contains(code)).unwrap_or_default().to_string();
    assert!(!line(" sign-flip: ").ends_with("[allowed]"), "{out}");
    let (code, _) = check(&[
        "samples/sign-flips.gltf",
        "--allow",
        "samples/sign-flips.gltf=sign-flip",
        "--allow",
        "half-turn",
    ]);
    assert_eq!(code, 0);
    // A speed limit turns a fast track into an error.
    let (code, out) = check(&["samples/step-and-cubic.glb", "--max-deg-per-s", "90"]);
    assert_eq!(code, 1, "{out}");
    assert!(
        out.contains("error over-speed") && out.contains("node 0 \"Morpher\""),
        "{out}"
    );
    assert_eq!(check(&["samples/step-and-cubic.glb", "--max-deg-per-s", "100000"]).0, 0);
    // Minkowski paths.
    let (code, out) = check(&["samples/sign-flips.gltf", "--space", "minkowski", "--fail-on", "error"]);
    assert_eq!(code, 1, "{out}");
    assert!(
        out.contains("error no-minkowski-path") && out.contains("opposite sides of the light cone"),
        "{out}"
    );
    // Broken key data is a finding (1); an unreadable file is an error (2),
    // reported, and the others are still checked.
    let dir = tempfile::tempdir().unwrap();
    let nan = broken_copy(dir.path());
    let (code, out) = check(&[nan.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    assert!(
        out.contains("error non-finite-value") && out.contains("animations[0].samplers[0].output"),
        "{out}"
    );
    let junk = dir.path().join("junk.glb");
    std::fs::write(&junk, b"glTF\x02\0\0\0").unwrap();
    let (code, out) = check(&[
        junk.to_str().unwrap(),
        "samples/step-and-cubic.glb",
        nan.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("junk.glb: error:"), "{out}");
    assert!(out.contains("1 passed, 1 failed, 1 could not be checked"), "{out}");
    // An asset may allow its own warnings, never its errors.
    let json: Value = serde_json::from_slice(&std::fs::read(&nan).unwrap()).unwrap();
    let mut json = json;
    json["extras"] = json!({ "keyslerp": { "allow": ["non-finite-value", "sign-flip", "half-turn"] } });
    std::fs::write(&nan, serde_json::to_vec(&json).unwrap()).unwrap();
    let (code, out) = check(&[nan.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    let line = out
        .lines()
        .find(|l| l.contains("error non-finite-value"))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(!line.ends_with("[allowed]"), "{out}");
    // Folders are searched for .gltf and .glb files; a missing path is an error.
    let (code, out) = check(&["samples", "--fail-on", "error"]);
    assert_eq!(code, 0, "{out}");
    assert!(
        out.starts_with("checked 4 file(s)") || out.contains("checked 4 file(s)"),
        "{out}"
    );
    let (code, out) = check(&["samples", "does/not/exist.glb"]);
    assert_eq!(code, 2, "{out}");
    // Usage errors.
    assert_eq!(check(&[]).0, 2);
    assert_eq!(check(&["samples", "--allow", "no-such-code"]).0, 2);
    assert_eq!(check(&["samples", "--max-deg-per-s", "-3"]).0, 2);
}

#[test]
fn check_json_and_junit() {
    let dir = tempfile::tempdir().unwrap();
    let nan = broken_copy(dir.path());
    let files = [
        "samples/sign-flips.gltf",
        "samples/step-and-cubic.glb",
        nan.to_str().unwrap(),
    ];
    let (code, out) = check(&[&files[..], &["--format", "json"]].concat());
    assert_eq!(code, 1);
    let doc: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["summary"]["files"], 3);
    assert_eq!(doc["summary"]["failed"], 2);
    let first = &doc["files"][0];
    assert_eq!(first["status"], "fail");
    let f = &first["findings"][0];
    for key in [
        "code",
        "severity",
        "pointer",
        "node",
        "node_name",
        "time",
        "message",
        "allowed",
    ] {
        assert!(f.get(key).is_some(), "finding lacks {key}: {f}");
    }
    assert_eq!(f["node_name"], "Spinner");
    assert_eq!(doc["files"][1]["status"], "pass");

    let (code, out) = check(&[&files[..], &["--format", "junit"]].concat());
    assert_eq!(code, 1);
    let xml = roxmltree::Document::parse(&out).unwrap();
    let suite = xml.descendants().find(|n| n.has_tag_name("testsuite")).unwrap();
    assert_eq!(suite.attribute("tests"), Some("3"));
    assert_eq!(suite.attribute("failures"), Some("2"));
    let cases: Vec<_> = suite.children().filter(|n| n.has_tag_name("testcase")).collect();
    assert_eq!(cases.len(), 3);
    assert!(cases[0].children().any(|n| n.has_tag_name("failure")));
    assert!(!cases[1].children().any(|n| n.has_tag_name("failure")));
    let failure = cases[2].children().find(|n| n.has_tag_name("failure")).unwrap();
    assert!(failure.text().unwrap().contains("non-finite-value"));
}

/// sign-flips.gltf, in `dir`, with its binary changed by `edit`.
fn edited_copy(dir: &Path, name: &str, edit: impl FnOnce(&mut Vec<u8>)) -> PathBuf {
    let sub = dir.join(name);
    std::fs::create_dir_all(&sub).unwrap();
    let mut bin = std::fs::read(root().join("samples/sign-flips.bin")).unwrap();
    edit(&mut bin);
    std::fs::write(sub.join("sign-flips.bin"), bin).unwrap();
    let path = sub.join(format!("{name}.gltf"));
    std::fs::copy(root().join("samples/sign-flips.gltf"), &path).unwrap();
    path
}

fn put(bin: &mut [u8], at: usize, v: f32) {
    bin[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

#[test]
fn key_findings_of_check() {
    let dir = tempfile::tempdir().unwrap();
    let quiet = ["--allow", "sign-flip", "--allow", "half-turn"];
    // Key 0 (identity) stored with length 2: a warning at its time, 0.5 s.
    let long = edited_copy(dir.path(), "long", |b| put(b, 24 + 12, 2.0));
    let (code, out) = check(&[&[long.to_str().unwrap()][..], &quiet].concat());
    assert_eq!(code, 1, "{out}");
    let line = out
        .lines()
        .find(|l| l.contains("non-unit-key"))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(
        line.contains("warning non-unit-key")
            && line.contains("animations[0].samplers[0].output")
            && line.contains("t = 0.5 s"),
        "{line}"
    );
    assert!(line.contains("1 of 6") && line.contains("length 2.000000"), "{line}");
    // Within the tolerance (|q| = 1.0005) it is not a finding.
    let near = edited_copy(dir.path(), "near", |b| put(b, 24 + 12, 1.0005));
    assert_eq!(check(&[&[near.to_str().unwrap()][..], &quiet].concat()).0, 0);
    // Key 3 of zero length: an error.
    let zero = edited_copy(dir.path(), "zero", |b| {
        (0..4).for_each(|c| put(b, 24 + 48 + 4 * c, 0.0))
    });
    let (code, out) = check(&[zero.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    let line = out
        .lines()
        .find(|l| l.contains("zero-length-key"))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(
        line.contains("error zero-length-key") && line.contains("t = 1.7 s"),
        "{line}"
    );
    // Key 2 moved before key 1: non-increasing times, at the input accessor.
    let order = edited_copy(dir.path(), "order", |b| put(b, 8, 0.7));
    let (code, out) = check(&[order.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    let line = out
        .lines()
        .find(|l| l.contains("non-increasing-time"))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(
        line.contains("error non-increasing-time")
            && line.contains("animations[0].samplers[0].input")
            && line.contains("t = 0.7 s"),
        "{line}"
    );
}

#[test]
fn speed_limit_is_exact() {
    // The largest speed of the written frames, measured here, decides.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.glb");
    let (code, _, err) = run(&[
        "resample",
        "samples/step-and-cubic.glb",
        "-o",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let written = load(&out);
    let ch = written
        .channels(0)
        .into_iter()
        .find(|c| c.property == Property::Rotation)
        .unwrap();
    let frames: Vec<DQuat> = (0..ch.times.len()).map(|i| DQuat::from_slice(ch.key(i))).collect();
    let max = angular_speed(&ch.times, &frames).into_iter().fold(0.0, f64::max);
    assert!(max > 100.0, "{max}");
    let below = format!("{}", max * 0.999);
    let above = format!("{}", max * 1.001);
    let (code, text) = check(&["samples/step-and-cubic.glb", "--max-deg-per-s", &below]);
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("error over-speed"), "{text}");
    assert_eq!(check(&["samples/step-and-cubic.glb", "--max-deg-per-s", &above]).0, 0);
}

/// A glTF of one animation with a rotation channel per list of key times
/// (three keys each, each list ending at the same time), its data inline.
fn rotation_clip(key_times: &[[f32; 3]]) -> Value {
    let rotations = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.6, 0.0, 0.8, 0.0, 1.0, 0.0, 0.0];
    let bin: Vec<u8> = key_times
        .iter()
        .flatten()
        .chain(&rotations)
        .flat_map(|v| v.to_le_bytes())
        .collect();
    use base64::Engine as _;
    let n = key_times.len();
    let mut views: Vec<Value> = (0..n)
        .map(|i| json!({ "buffer": 0, "byteOffset": 12 * i, "byteLength": 12 }))
        .collect();
    views.push(json!({ "buffer": 0, "byteOffset": 12 * n, "byteLength": 48 }));
    let mut accessors: Vec<Value> = key_times
        .iter()
        .enumerate()
        .map(|(i, t)| json!({ "bufferView": i, "componentType": 5126, "count": 3, "type": "SCALAR", "min": [t[0]], "max": [t[2]] }))
        .collect();
    accessors.push(json!({ "bufferView": n, "componentType": 5126, "count": 3, "type": "VEC4" }));
    json!({
        "asset": { "version": "2.0" },
        "nodes": vec![json!({}); n],
        "scenes": [{ "nodes": (0..n).collect::<Vec<_>>() }],
        "buffers": [{ "byteLength": bin.len(), "uri": format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&bin)
        ) }],
        "bufferViews": views,
        "accessors": accessors,
        "animations": [{
            "samplers": (0..n).map(|i| json!({ "input": i, "output": n })).collect::<Vec<_>>(),
            "channels": (0..n)
                .map(|i| json!({ "sampler": i, "target": { "node": i, "path": "rotation" } }))
                .collect::<Vec<_>>()
        }]
    })
}

/// Writes [`rotation_clip`] of `key_times` to `dir/name`.
fn write_clip(dir: &Path, name: &str, key_times: &[[f32; 3]]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_vec(&rotation_clip(key_times)).unwrap()).unwrap();
    path
}

/// The report options of `--fps fps` (in Minkowski space with
/// `--timelike-axis auto --on-invalid euclidean` if `minkowski`), with
/// `--compare` if `compare`.
fn report_options(fps: &str, minkowski: bool, compare: bool) -> keyslerp::report::ReportOptions {
    use keyslerp::track::{MinkowskiOptions, OnInvalid, Space};
    let space = if minkowski {
        Space::Minkowski(MinkowskiOptions {
            on_invalid: OnInvalid::Euclidean,
            ..MinkowskiOptions::default()
        })
    } else {
        Space::Euclidean
    };
    keyslerp::report::ReportOptions {
        resample: keyslerp::ResampleOptions {
            rate: fps.parse().unwrap(),
            space,
            ..Default::default()
        },
        compare,
    }
}

/// The command-line flags of [`report_options`].
fn report_flags(fps: &str, minkowski: bool, compare: bool) -> Vec<String> {
    let mut flags = vec!["--fps".to_string(), fps.to_string()];
    if minkowski {
        flags.extend(
            [
                "--space",
                "minkowski",
                "--timelike-axis",
                "auto",
                "--on-invalid",
                "euclidean",
            ]
            .map(String::from),
        );
    }
    if compare {
        flags.push("--compare".into());
    }
    flags
}

#[test]
fn long_clips_are_written_as_the_whole_report_is() {
    // `report --format json` streams its document, also with `--plot`.
    // Frame times too many to keep (over 65,536) are formatted where a
    // channel leaves them out, on every thread, and so are the velocities
    // and speeds, a comparison's one level further in; an animation of
    // over 2²⁰ frames is written one channel at a time. Each must be the
    // bytes serde_json makes of the whole report (`report::to_json`).
    let tmp = tempfile::tempdir().unwrap();
    for (name, key_times, compare) in [
        (
            "two-channels-70001-frames",
            vec![[0.0f32, 1.0, 7.0], [0.0, 5.5, 7.0]],
            true,
        ),
        ("one-channel-1050001-frames", vec![[0.0, 60.0, 105.0]], false),
    ] {
        let path = write_clip(tmp.path(), &format!("{name}.gltf"), &key_times);
        let input = path.to_str().unwrap();
        let plots = tmp.path().join(name);
        let flags = report_flags("10000", false, compare);
        let flags: Vec<&str> = flags.iter().map(String::as_str).collect();
        let streamed_args = [&["report", input, "--format", "json"][..], &flags].concat();
        let (code, streamed, err) = run(&streamed_args);
        assert_eq!(code, 0, "{name}: {err}");
        let (code, with_plots, err) = run(&[&streamed_args[..], &["--plot", plots.to_str().unwrap()]].concat());
        assert_eq!(code, 0, "{name}: {err}");
        let frames = name.rsplit('-').nth(1).unwrap();
        assert!(
            streamed.contains(&format!("\"frames\": {frames},")),
            "{name}: {frames} frames"
        );
        let asset = keyslerp::Asset::open(&path).unwrap();
        let whole = keyslerp::report::report(&asset, &report_options("10000", false, compare)).unwrap();
        let whole = keyslerp::report::to_json(input, &whole);
        assert!(
            streamed == whole,
            "{name}: the streamed document differs from the whole report's"
        );
        assert!(with_plots == whole, "{name}: the document written with graphs differs");
    }
}

#[test]
fn graphs_are_all_written_when_the_documents_reader_goes_away() {
    // `report --format json --plot DIR | head`: the graphs and their page
    // are all written (the document waits for them), the document stops
    // where the pipe closed, and the run succeeds.
    use std::io::Read as _;
    let tmp = tempfile::tempdir().unwrap();
    let clip = write_clip(tmp.path(), "clip.gltf", &[[0.0, 1.0, 7.0], [0.0, 5.5, 7.0]]);
    let plots = tmp.path().join("plots");
    let args = ["report", clip.to_str().unwrap(), "--fps", "10000", "--format", "json"];
    let mut child = keyslerp()
        .args(args)
        .args(["--plot", plots.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut start = [0u8; 64];
    child.stdout.take().unwrap().read_exact(&mut start).unwrap();
    assert!(child.wait().unwrap().success());
    let mut names: Vec<_> = std::fs::read_dir(&plots)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert_eq!(names, ["anim0-channel0.svg", "anim0-channel1.svg", "index.html"]);
    // Whole: the document, read to its end, is far larger than a pipe holds.
    let (code, whole, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    assert!(whole.len() > 1 << 20, "{} bytes", whole.len());
    assert!(whole.as_bytes().starts_with(&start));
}

#[test]
fn a_full_standard_output_is_one_error_line() {
    // Linux's /dev/full refuses every write. The text report, the JSON
    // report (streamed, and spooled behind graphs) and check each fail
    // with one line naming standard output, exit status 2; the graphs
    // behind a spooled document are still written.
    let tmp = tempfile::tempdir().unwrap();
    let clip = write_clip(tmp.path(), "clip.gltf", &[[0.0, 1.0, 7.0], [0.0, 5.5, 7.0]]);
    let clip = clip.to_str().unwrap();
    let plots = tmp.path().join("plots");
    let runs: [&[&str]; 4] = [
        &["report", clip],
        &["report", clip, "--format", "json"],
        &["report", clip, "--format", "json", "--plot", plots.to_str().unwrap()],
        &["check", clip, "--format", "json"],
    ];
    for args in runs {
        let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
        let out = keyslerp().args(args).stdout(full).output().unwrap();
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains("cannot write to standard output: "), "{args:?}: {err}");
    }
    assert!(plots.join("index.html").is_file());
}

#[test]
fn a_graph_folder_that_cannot_be_written_is_an_error_without_output() {
    // `--plot` naming a file, or a folder where the page or a later graph
    // cannot be written (a folder in the way), for an asset with
    // rotation channels and one without: one line naming what could not
    // be written, exit 2, and nothing on standard output, in either
    // format.
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("not-a-folder");
    std::fs::write(&file, "x").unwrap();
    let in_the_way = |name: &str| {
        let dir = tmp.path().join(format!("blocked-{name}"));
        std::fs::create_dir_all(dir.join(name)).unwrap();
        (dir.clone(), dir.join(name))
    };
    let no_rotations = tmp.path().join("no-rotations.gltf");
    let mut doc = rotation_clip(&[[0.0, 1.0, 2.0]]);
    doc["animations"][0]["channels"][0]["target"]["path"] = json!("scale");
    doc["accessors"][1]["type"] = json!("VEC3");
    std::fs::write(&no_rotations, serde_json::to_vec(&doc).unwrap()).unwrap();
    let two_channels = write_clip(tmp.path(), "two-channels.gltf", &[[0.0, 1.0, 2.0], [0.0, 0.5, 2.0]]);
    let (page, page_path) = in_the_way("index.html");
    let (second, second_path) = in_the_way("anim0-channel1.svg");
    let cases = [
        (&two_channels, file.clone(), file.clone()),
        (&no_rotations, file.clone(), file.clone()),
        (&two_channels, page, page_path),
        (&two_channels, second, second_path),
    ];
    for (input, plot, named) in &cases {
        for format in ["text", "json"] {
            let what = format!("{} into {}, {format}", input.display(), plot.display());
            let (code, out, err) = run(&[
                "report",
                input.to_str().unwrap(),
                "--format",
                format,
                "--plot",
                plot.to_str().unwrap(),
            ]);
            assert_eq!(code, 2, "{what}: {err}");
            assert!(out.is_empty(), "{what}: {out}");
            assert_eq!(err.lines().count(), 1, "{what}: {err}");
            assert!(err.contains(named.to_str().unwrap()), "{what}: {err}");
        }
    }
    assert_eq!(std::fs::read(&file).unwrap(), b"x");
}

#[test]
fn text_reports_and_graphs_are_those_of_the_whole_report() {
    // The text report and the graphs are made a channel at a time, each
    // channel drawn on the thread that made it and kept only as its
    // summary: the text, the graphs and the page must be those the whole
    // report gives (`report::report`, `to_text`, `plot::write_plots`), in
    // both spaces, compared, on one thread and on three, and the summary
    // report's text the same (`report::summary`).
    let tmp = tempfile::tempdir().unwrap();
    let clip = write_clip(
        tmp.path(),
        "two-channels-70001-frames.gltf",
        &[[0.0, 1.0, 7.0], [0.0, 5.5, 7.0]],
    );
    let mut inputs = vec![
        (clip, "10000"),
        (root().join("samples/sign-flips.gltf"), "30"),
        (root().join("samples/step-and-cubic.glb"), "30"),
    ];
    if let Some(dir) = shared_assets() {
        inputs.extend(gltf_files(&dir).into_iter().map(|f| (f, "30")));
    }
    let shared = inputs.len() > 3;
    let mut graphs = 0;
    for (path, fps) in &inputs {
        let asset = keyslerp::Asset::open(path).unwrap();
        let input = path.to_str().unwrap();
        let title = path.file_name().unwrap().to_str().unwrap();
        for (minkowski, compare, threads) in [(false, true, "1"), (true, true, "3"), (false, false, "3")] {
            let options = report_options(fps, minkowski, compare);
            let what = format!("{input} (Minkowski {minkowski}, compare {compare})");
            let whole = keyslerp::report::report(&asset, &options).unwrap();
            let text = keyslerp::report::to_text(input, &whole);
            // Every field of each summary, bit for bit (Debug writes each
            // float's shortest form and the sign of zeros).
            let summary = keyslerp::report::summary(&asset, &options).unwrap();
            let want: Vec<_> = whole.channels.iter().map(|c| c.summary()).collect();
            assert_eq!(
                format!("{:?}", summary.channels),
                format!("{want:?}"),
                "{what}: summaries"
            );
            let empty = |c: &keyslerp::report::ChannelReport| {
                c.velocity.is_empty()
                    && c.speed_deg_per_s.is_empty()
                    && c.times.is_empty()
                    && c.key_times.is_empty()
                    && c.compare
                        .as_ref()
                        .is_none_or(|k| k.velocity.is_empty() && k.speed_deg_per_s.is_empty())
            };
            assert!(summary.channels.iter().all(empty), "{what}: lists left in a summary");
            assert_eq!(keyslerp::report::to_text(input, &summary), text, "{what}: summary");
            let want = tmp.path().join("want");
            let _ = std::fs::remove_dir_all(&want);
            graphs += keyslerp::plot::write_plots(title, &whole, &want).unwrap();
            let flags = report_flags(fps, minkowski, compare);
            let flags: Vec<&str> = flags.iter().map(String::as_str).collect();
            // The text report without graphs, made from summaries.
            let out = keyslerp()
                .env("RAYON_NUM_THREADS", threads)
                .args([&["report", input][..], &flags].concat())
                .output()
                .unwrap();
            assert!(out.status.success(), "{what}: {}", String::from_utf8_lossy(&out.stderr));
            assert!(
                out.stdout == text.as_bytes(),
                "{what}: the text report without graphs differs"
            );
            for format in ["text", "json"] {
                let got = tmp.path().join(format);
                let _ = std::fs::remove_dir_all(&got);
                let out = keyslerp()
                    .env("RAYON_NUM_THREADS", threads)
                    .args(
                        [
                            &["report", input, "--format", format, "--plot", got.to_str().unwrap()][..],
                            &flags,
                        ]
                        .concat(),
                    )
                    .output()
                    .unwrap();
                assert!(out.status.success(), "{what}: {}", String::from_utf8_lossy(&out.stderr));
                if format == "text" {
                    assert!(out.stdout == text.as_bytes(), "{what}: the text report differs");
                }
                let mut names: Vec<_> = std::fs::read_dir(&want)
                    .unwrap()
                    .map(|e| e.unwrap().file_name())
                    .collect();
                names.sort();
                let mut got_names: Vec<_> = std::fs::read_dir(&got)
                    .unwrap()
                    .map(|e| e.unwrap().file_name())
                    .collect();
                got_names.sort();
                assert_eq!(got_names, names, "{what}, {format}: the files written");
                for name in &names {
                    let same = std::fs::read(want.join(name)).unwrap() == std::fs::read(got.join(name)).unwrap();
                    assert!(same, "{what}, {format}: {name:?} differs");
                }
            }
        }
    }
    assert!(graphs > if shared { 100 } else { 5 }, "{graphs} graphs compared");
}

#[test]
fn report_json_is_the_pretty_layout_of_its_own_values() {
    // The channels of an animation share their frame times, and often
    // their key times: the document formats such a list once per thread
    // and writes it again as kept text, which must be byte for byte what
    // formatting it in place gives (serde_json's pretty layout of the
    // parsed document), with the times of each channel's own keys.
    // Two channels whose key times have the same length and differ: each
    // keeps its own.
    let tmp = tempfile::tempdir().unwrap();
    let bin: Vec<u8> = [0.0f32, 1.0, 2.0, 0.0, 1.5, 2.0]
        .iter()
        .chain(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.6, 0.0, 0.8, 0.0, 1.0, 0.0, 0.0])
        .flat_map(|v| v.to_le_bytes())
        .collect();
    use base64::Engine as _;
    let doc = json!({
        "asset": { "version": "2.0" },
        "nodes": [{}, {}],
        "scenes": [{ "nodes": [0, 1] }],
        "buffers": [{ "byteLength": bin.len(), "uri": format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&bin)
        ) }],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": 12 },
            { "buffer": 0, "byteOffset": 12, "byteLength": 12 },
            { "buffer": 0, "byteOffset": 24, "byteLength": 48 }
        ],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 3, "type": "SCALAR", "min": [0.0], "max": [2.0] },
            { "bufferView": 1, "componentType": 5126, "count": 3, "type": "SCALAR", "min": [0.0], "max": [2.0] },
            { "bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC4" }
        ],
        "animations": [{
            "samplers": [{ "input": 0, "output": 2 }, { "input": 1, "output": 2 }],
            "channels": [
                { "sampler": 0, "target": { "node": 0, "path": "rotation" } },
                { "sampler": 1, "target": { "node": 1, "path": "rotation" } }
            ]
        }]
    });
    let same_length = tmp.path().join("same-length.gltf");
    std::fs::write(&same_length, serde_json::to_vec(&doc).unwrap()).unwrap();
    // One thread writes both channels, with one kept list between them.
    let out = keyslerp()
        .env("RAYON_NUM_THREADS", "1")
        .args(["report", same_length.to_str().unwrap(), "--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = String::from_utf8(out.stdout).unwrap();
    let value: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(f64s(&value["channels"][0]["key_times"]), [0.0, 1.0, 2.0]);
    assert_eq!(f64s(&value["channels"][1]["key_times"]), [0.0, 1.5, 2.0]);
    assert_eq!(out, serde_json::to_string_pretty(&value).unwrap() + "\n");
    let Some(dir) = shared_assets() else { return };
    for asset in ["CesiumMan/CesiumMan.glb", "RecursiveSkeletons/RecursiveSkeletons.glb"] {
        let path = dir.join(asset);
        let (code, out, err) = run(&["report", path.to_str().unwrap(), "--format", "json"]);
        assert_eq!(code, 0, "{asset}: {err}");
        let value: Value = serde_json::from_str(&out).unwrap();
        assert_eq!(out, serde_json::to_string_pretty(&value).unwrap() + "\n", "{asset}");
        // Each thread keeps its own lists: the document is the same whatever
        // the number of threads.
        for threads in ["1", "3"] {
            let again = keyslerp()
                .env("RAYON_NUM_THREADS", threads)
                .args(["report", path.to_str().unwrap(), "--format", "json"])
                .output()
                .unwrap();
            assert!(again.stdout == out.as_bytes(), "{asset}: {threads} thread(s)");
        }
        let gltf = gltf::Gltf::open(&path).unwrap();
        let blob = gltf.blob.as_deref().unwrap();
        let channels = value["channels"].as_array().unwrap();
        assert!(channels.len() > 10, "{asset}: {} channels", channels.len());
        for c in channels {
            let animation = gltf
                .animations()
                .nth(c["animation"].as_u64().unwrap() as usize)
                .unwrap();
            let channel = animation
                .channels()
                .nth(c["channel"].as_u64().unwrap() as usize)
                .unwrap();
            let reader = channel.reader(|_| Some(blob));
            let want: Vec<f64> = reader.read_inputs().unwrap().map(f64::from).collect();
            assert_eq!(f64s(&c["key_times"]), want, "{asset}: {}", c["pointer"]);
            assert_eq!(f64s(&c["times"]).len(), c["frames"].as_u64().unwrap() as usize);
        }
    }
}

#[path = "../examples/make_large.rs"]
mod make_large;

#[test]
fn samplers_sharing_bad_key_times_are_each_reported() {
    // Three samplers share one input accessor, validated once: each is
    // still refused, at its own input.
    let dir = tempfile::tempdir().unwrap();
    let mut glb = make_large::large_glb(3, 6);
    let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let bin = 12 + 8 + json_len + 8;
    // Key 3's time (1/8 s) put before key 2's (1/12 s).
    glb[bin + 12..bin + 16].copy_from_slice(&0.05f32.to_le_bytes());
    let file = dir.path().join("shared-times.glb");
    std::fs::write(&file, &glb).unwrap();
    let (code, out) = check(&[file.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    for s in 0..3 {
        let at = format!("animations[0].samplers[{s}].input");
        assert!(
            out.lines()
                .any(|l| l.contains("error non-increasing-time") && l.contains(&at)),
            "{at}: {out}"
        );
    }
}

#[test]
fn check_findings_do_not_depend_on_the_threads() {
    // The samplers and channels of a file are checked on several threads,
    // and so are the model's checks that evaluate samplers (cubic splines,
    // refused Minkowski segments), their findings and problems taken in
    // order: on one thread they are made one after the other, in document
    // order. A large asset with random key signs (sign flips on every
    // sampler), the samples and every shared asset, with the frame-level
    // checks (a speed limit, Minkowski fallbacks and refusals) on.
    let dir = tempfile::tempdir().unwrap();
    let large = dir.path().join("large.glb");
    std::fs::write(&large, make_large::large_glb(40, 300)).unwrap();
    let mut files = vec![large];
    files.extend(gltf_files(&Path::new(env!("CARGO_MANIFEST_DIR")).join("samples")));
    if let Some(assets) = shared_assets() {
        files.extend(gltf_files(&assets));
    }
    let minkowski = |axis, on_invalid| {
        keyslerp::Space::Minkowski(keyslerp::MinkowskiOptions {
            axis,
            on_invalid,
            ..Default::default()
        })
    };
    let spaces = [
        keyslerp::Space::Euclidean,
        minkowski(keyslerp::AxisChoice::Auto, keyslerp::OnInvalid::Euclidean),
        minkowski(
            keyslerp::AxisChoice::Fixed(keyslerp::Axis::Z),
            keyslerp::OnInvalid::Error,
        ),
    ];
    let mut findings = 0;
    for file in &files {
        let Ok(asset) = keyslerp::Asset::open(file) else {
            continue;
        };
        for space in spaces {
            let options = keyslerp::check::CheckOptions {
                resample: keyslerp::ResampleOptions {
                    space,
                    ..Default::default()
                },
                max_deg_per_s: Some(200.0),
            };
            let one = keyslerp::check::check_asset_on(&asset, &options, 1);
            for threads in [2, 3] {
                let several = keyslerp::check::check_asset_on(&asset, &options, threads);
                assert_eq!(several, one, "{}: {space:?}, {threads} threads", file.display());
            }
            findings += one.len();
        }
    }
    assert!(findings > 1000, "{findings} findings");
}
