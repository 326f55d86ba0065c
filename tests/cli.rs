//! The command-line contract: exit codes, one-line errors naming the file
//! and JSON path, and no output left behind on failure.
// The standard library's math is the independent reference in tests.
#![allow(clippy::disallowed_methods)]

mod common;

use std::path::{Path, PathBuf};

use common::keyslerp;
use serde_json::{Value, json};

fn sample(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("samples").join(name)
}

struct Outcome {
    code: i32,
    stderr: String,
}

fn run(args: &[&std::ffi::OsStr]) -> Outcome {
    let out = keyslerp().args(args).output().unwrap();
    Outcome {
        code: out.status.code().expect("exited, not killed by a signal"),
        stderr: String::from_utf8(out.stderr).unwrap(),
    }
}

fn resample(input: &Path, output: &Path, extra: &[&str]) -> Outcome {
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "resample".as_ref(),
        input.as_os_str(),
        "-o".as_ref(),
        output.as_os_str(),
    ];
    args.extend(extra.iter().map(|s| std::ffi::OsStr::new(*s)));
    run(&args)
}

/// Asserts exit status 2 with exactly one stderr line containing `needles`.
fn assert_error(o: &Outcome, needles: &[&str]) {
    assert_eq!(o.code, 2, "stderr: {}", o.stderr);
    let lines: Vec<&str> = o.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "expected one line, got: {}", o.stderr);
    assert!(lines[0].starts_with("keyslerp: error: "), "{}", lines[0]);
    for n in needles {
        assert!(lines[0].contains(n), "{:?} not in {:?}", n, lines[0]);
    }
}

/// Every file in `dir`, with its bytes.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// A copy of samples/sign-flips.gltf + .bin in a fresh folder, with its JSON
/// changed by `edit` and its binary by `edit_bin`.
struct Broken {
    dir: tempfile::TempDir,
}

impl Broken {
    fn new(edit: impl FnOnce(&mut Value), edit_bin: impl FnOnce(&mut Vec<u8>)) -> Broken {
        let dir = tempfile::tempdir().unwrap();
        let mut json: Value = serde_json::from_slice(&std::fs::read(sample("sign-flips.gltf")).unwrap()).unwrap();
        edit(&mut json);
        let mut bin = std::fs::read(sample("sign-flips.bin")).unwrap();
        edit_bin(&mut bin);
        std::fs::write(dir.path().join("in.gltf"), serde_json::to_vec_pretty(&json).unwrap()).unwrap();
        std::fs::write(dir.path().join("sign-flips.bin"), bin).unwrap();
        Broken { dir }
    }

    fn json(edit: impl FnOnce(&mut Value)) -> Broken {
        Broken::new(edit, |_| {})
    }

    fn input(&self) -> PathBuf {
        self.dir.path().join("in.gltf")
    }

    /// Runs resample to out.glb and out.gltf: both must fail with `needles`
    /// in the message and leave the folder exactly as it was.
    fn fails_with(&self, needles: &[&str]) {
        for out in ["out.glb", "out.gltf"] {
            let before = snapshot(self.dir.path());
            let o = resample(&self.input(), &self.dir.path().join(out), &[]);
            let mut all = vec!["in.gltf"];
            all.extend_from_slice(needles);
            assert_error(&o, &all);
            assert_eq!(snapshot(self.dir.path()), before, "files changed after a failed run");
        }
    }
}

/// Writes float32 `v` at byte `at`.
fn put_f32(bin: &mut [u8], at: usize, v: f32) {
    bin[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

// Layout of samples/sign-flips: accessors[0] = 6 key times at byte 0,
// accessors[1] = 6 rotations at byte 24.

#[test]
fn help_and_version_exit_0() {
    for args in [["--help"], ["--version"]] {
        let out = keyslerp().args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(0));
        assert!(!out.stdout.is_empty());
    }
    let out = keyslerp().args(["resample", "--help"]).output().unwrap();
    let help = String::from_utf8(out.stdout).unwrap();
    assert!(help.contains("--fps") && help.contains("30000/1001"));
}

#[test]
fn usage_errors_exit_2_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.glb");
    let input = sample("sign-flips.gltf");
    for fps in ["0", "-1", "nan", "inf", "10000.01", "abc", "30/0", "1e3"] {
        let o = resample(&input, &out, &["--fps", fps]);
        assert_error(&o, &["--fps"]);
    }
    for flag in [
        ["--timelike-axis", "x"],
        ["--hemisphere", "lorentz"],
        ["--on-invalid", "euclidean"],
    ] {
        assert_error(
            &resample(&input, &out, &flag),
            &[flag[0], "only with --space minkowski"],
        );
    }
    assert_error(
        &resample(&input, &out, &["--space", "minkowski", "--timelike-axis", "w"]),
        &["--timelike-axis"],
    );
    assert_error(&resample(&input, &out, &["--space", "hyperbolic"]), &["--space"]);
    assert_error(
        &resample(&input, &dir.path().join("out.txt"), &[]),
        &["out.txt", ".glb or .gltf"],
    );
    assert_error(
        &resample(&input, &dir.path().join("missing/out.glb"), &[]),
        &["does not exist"],
    );
    assert_error(&run(&["resample".as_ref()]), &["required"]);
    assert_error(&run(&["frobnicate".as_ref()]), &["frobnicate"]);
    assert!(snapshot(dir.path()).is_empty(), "a failed run left files behind");
}

#[test]
fn accepted_rates() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.glb");
    for fps in ["60", "29.97", "30000/1001", "10000", "0.5", "24000/1001"] {
        let o = resample(&sample("sign-flips.gltf"), &out, &["--fps", fps]);
        assert_eq!(o.code, 0, "{fps}: {}", o.stderr);
        assert!(o.stderr.starts_with("keyslerp: wrote "), "{}", o.stderr);
    }
    let o = resample(&sample("sign-flips.gltf"), &out, &["--quiet"]);
    assert_eq!((o.code, o.stderr.as_str()), (0, ""));
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        let fresh = dir.path().join("fresh.gltf");
        assert_eq!(resample(&sample("sign-flips.gltf"), &fresh, &["-q"]).code, 0);
        for f in [fresh.clone(), fresh.with_extension("bin")] {
            assert_eq!(
                std::fs::metadata(&f).unwrap().permissions().mode() & 0o777,
                0o644,
                "{}",
                f.display()
            );
        }
    }
}

#[test]
fn missing_input_and_non_gltf_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.glb");
    assert_error(
        &resample(&dir.path().join("nope.gltf"), &out, &[]),
        &["nope.gltf", "No such file"],
    );
    let text = dir.path().join("notes.gltf");
    std::fs::write(&text, "hello, world").unwrap();
    assert_error(&resample(&text, &out, &[]), &["notes.gltf", "not a glTF file"]);
    std::fs::write(&text, "{\"asset\": {\"version\": \"2.0\"}, ").unwrap();
    assert_error(&resample(&text, &out, &[]), &["notes.gltf", "invalid JSON", "line 1"]);
    std::fs::write(&text, "[1, 2]").unwrap();
    assert_error(&resample(&text, &out, &[]), &["not a glTF file"]);
    std::fs::write(&text, "{\"asset\": {\"version\": \"1.0\"}}").unwrap();
    assert_error(&resample(&text, &out, &[]), &["asset.version", "only 2.x"]);
    let glb = std::fs::read(sample("step-and-cubic.glb")).unwrap();
    let cut = dir.path().join("cut.glb");
    for len in [3, 12, 19, glb.len() / 2, glb.len() - 1] {
        std::fs::write(&cut, &glb[..len]).unwrap();
        let o = resample(&cut, &out, &[]);
        assert_eq!(o.code, 2, "{len}: {}", o.stderr);
        assert_eq!(o.stderr.lines().count(), 1);
        assert!(o.stderr.contains("cut.glb"), "{}", o.stderr);
    }
    assert!(!out.exists());
}

#[test]
fn structural_errors_name_the_json_path() {
    Broken::json(|j| j["animations"][0]["channels"][0]["sampler"] = json!(7))
        .fails_with(&["animations[0].channels[0].sampler", "out of range"]);
    Broken::json(|j| j["animations"][0]["channels"][1]["target"]["node"] = json!(3))
        .fails_with(&["animations[0].channels[1].target.node"]);
    Broken::json(|j| j["animations"][0]["samplers"][0]["output"] = json!(40))
        .fails_with(&["animations[0].samplers[0].output", "not a valid accessor index"]);
    Broken::json(|j| j["animations"][0]["samplers"][0]["interpolation"] = json!("SMOOTH"))
        .fails_with(&["animations[0].samplers[0].interpolation"]);
    Broken::json(|j| j["accessors"][1]["count"] = json!(7))
        .fails_with(&["animations[0].samplers[0].output", "accessors[1]"]);
    Broken::json(|j| j["accessors"][1]["count"] = json!(5)).fails_with(&[
        "animations[0].samplers[0].output",
        "5 elements",
        "6 keys",
    ]);
    Broken::json(|j| j["accessors"][1]["count"] = json!(4_000_000_000u64))
        .fails_with(&["accessors[1]", "bufferViews[1]"]);
    Broken::json(|j| {
        j["accessors"][1].as_object_mut().unwrap().remove("bufferView");
        j["accessors"][1]["count"] = json!(1u64 << 40);
    })
    .fails_with(&["accessors[1].count", "limit"]);
    Broken::json(|j| j["bufferViews"][1]["byteLength"] = json!(1000))
        .fails_with(&["bufferViews[1]", "outside buffers[0]"]);
    Broken::json(|j| j["buffers"][0]["byteLength"] = json!(100000)).fails_with(&["buffers[0].byteLength"]);
    Broken::json(|j| j["accessors"][0]["componentType"] = json!(5123))
        .fails_with(&["animations[0].samplers[0].input", "FLOAT"]);
    Broken::json(|j| j["accessors"][1]["type"] = json!("VEC3"))
        .fails_with(&["animations[0].samplers[0].output", "VEC4"]);
    Broken::json(|j| j["buffers"][0]["uri"] = json!("gone.bin")).fails_with(&["buffers[0].uri", "gone.bin"]);
}

#[test]
fn bad_key_data_is_an_error() {
    Broken::new(|_| {}, |b| put_f32(b, 8, 0.5))
        .fails_with(&["animations[0].samplers[0].input", "not strictly increasing"]);
    Broken::new(|_| {}, |b| put_f32(b, 4, 0.5))
        .fails_with(&["animations[0].samplers[0].input", "not strictly increasing"]);
    Broken::new(|_| {}, |b| put_f32(b, 12, f32::NAN)).fails_with(&["animations[0].samplers[0].input", "not finite"]);
    Broken::new(|_| {}, |b| put_f32(b, 24 + 16 * 2 + 4, f32::INFINITY)).fails_with(&[
        "animations[0].samplers[0].output",
        "key 2",
        "not finite",
    ]);
    Broken::new(|_| {}, |b| (0..4).for_each(|c| put_f32(b, 24 + 16 * 3 + 4 * c, 0.0))).fails_with(&[
        "animations[0].samplers[0].output",
        "key 3",
        "zero length",
    ]);
}

#[test]
fn never_overwrites_the_input() {
    let b = Broken::json(|_| {});
    let before = snapshot(b.dir.path());
    // The input itself, and a .gltf whose .bin would replace the input's buffer.
    assert_error(&resample(&b.input(), &b.input(), &[]), &["refusing to overwrite"]);
    assert_error(
        &resample(&b.input(), &b.dir.path().join("sign-flips.gltf"), &[]),
        &["refusing to overwrite", "sign-flips.bin"],
    );
    assert_eq!(snapshot(b.dir.path()), before);
}

#[test]
fn gltf_output_writes_one_bin_beside_it_and_images_still_resolve() {
    let Some(assets) = common::shared_assets() else { return };
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("deep/er");
    std::fs::create_dir_all(&sub).unwrap();
    let out = sub.join("cube out.gltf");
    let o = resample(&assets.join("AnimatedCube/AnimatedCube.gltf"), &out, &["-q"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let names: Vec<_> = snapshot(&sub).into_iter().map(|f| f.0).collect();
    assert_eq!(names, vec!["cube out.bin", "cube out.gltf"]);
    let json: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    assert_eq!(json["buffers"][0]["uri"], "cube%20out.bin");
    for image in json["images"].as_array().unwrap() {
        let uri = image["uri"].as_str().unwrap();
        let file = sub.join(uri);
        assert!(file.is_file(), "{uri} does not resolve from {}", sub.display());
    }
}

/// sign-flips with its six rotation keys replaced (glTF order x, y, z, w).
fn with_rotations(keys: [[f64; 4]; 6]) -> Broken {
    Broken::new(
        |_| {},
        |b| {
            for (k, q) in keys.iter().enumerate() {
                let n = q.iter().map(|c| c * c).sum::<f64>().sqrt();
                for (c, v) in q.iter().enumerate() {
                    put_f32(b, 24 + 16 * k + 4 * c, (v / n) as f32);
                }
            }
        },
    )
}

fn about_z(deg: f64) -> [f64; 4] {
    let h = deg.to_radians() / 2.0;
    [0.0, 0.0, h.sin(), h.cos()]
}

fn about_y(deg: f64) -> [f64; 4] {
    let h = deg.to_radians() / 2.0;
    [0.0, h.sin(), 0.0, h.cos()]
}

/// Runs with `args` to out.glb in the input's folder.
fn run_in(b: &Broken, args: &[&str]) -> Outcome {
    resample(&b.input(), &b.dir.path().join("out.glb"), args)
}

#[test]
fn minkowski_failures_name_the_channel_segment_reason_and_axes() {
    let mx = ["--space", "minkowski", "--timelike-axis", "x"];
    // Keys on opposite sheets: 85° → 95° about z, timelike x.
    let b = with_rotations([
        about_z(0.0),
        about_z(85.0),
        about_z(95.0),
        about_z(100.0),
        about_z(110.0),
        about_z(120.0),
    ]);
    let o = run_in(&b, &mx);
    assert_error(
        &o,
        &[
            "in.gltf",
            "animations[0].channels[0]",
            "node 0 \"Spinner\"",
            "segment 1→2",
            "t = 0.9 s to 1 s",
            "opposite sides of the light cone",
            "axes with a path for this segment: z",
            "--timelike-axis z",
            "--on-invalid euclidean",
        ],
    );
    assert!(!b.dir.path().join("out.glb").exists());
    // A key on the light cone: 90° about y, timelike x.
    let b = with_rotations([
        about_y(0.0),
        about_y(90.0),
        about_y(100.0),
        about_y(110.0),
        about_y(120.0),
        about_y(130.0),
    ]);
    assert_error(
        &run_in(&b, &mx),
        &[
            "segment 0→1",
            "key 1 (t = 0.9 s, x,y,z,w = 0.000000, 0.707107, 0.000000, 0.707107) is on the light cone",
            "axes with a path for this segment: y",
        ],
    );
    // c ≤ −1 for the shorter-arc representative.
    let (h0, h1) = ([0.0, 0.66, 0.0, 0.75], [0.75, 0.66, 0.0, 0.0]);
    let b = with_rotations([h0, h0, h1, h1, h1, h1]);
    let o = run_in(&b, &mx);
    assert_error(&o, &["segment 1→2", "≤ −1", "--hemisphere lorentz"]);
    // The Lorentz rule accepts it, turning the long way, and says so.
    let o = run_in(&b, &[&mx[..], &["--hemisphere", "lorentz", "-q"]].concat());
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stderr.contains("warning") && o.stderr.contains("long way"),
        "{}",
        o.stderr
    );
}

#[test]
fn on_invalid_euclidean_reports_the_fallbacks() {
    let b = with_rotations([
        about_z(0.0),
        about_z(85.0),
        about_z(95.0),
        about_z(100.0),
        about_z(170.0),
        about_z(175.0),
    ]);
    let o = run_in(
        &b,
        &[
            "--space",
            "minkowski",
            "--timelike-axis",
            "x",
            "--on-invalid",
            "euclidean",
            "-q",
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let lines: Vec<&str> = o.stderr.lines().collect();
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with("keyslerp: warning: ") && l.contains("1 segment(s) had no Minkowski path")),
        "{}",
        o.stderr
    );
    // With the automatic axis (z, the spin axis) there is nothing to report.
    let o = run_in(&b, &["--space", "minkowski", "-q"]);
    assert_eq!((o.code, o.stderr.as_str()), (0, ""));
}

/// Runs every command on the input and requires a clean one-line error
/// with exit status 2 (never a panic, a hang or an abort) naming `needles`.
fn all_commands_refuse(b: &Broken, extra: &[&str], needles: &[&str]) {
    let input = b.input();
    let out = b.dir.path().join("out.glb");
    let mut runs: Vec<Vec<&std::ffi::OsStr>> = vec![
        vec!["resample".as_ref(), input.as_os_str(), "-o".as_ref(), out.as_os_str()],
        vec!["report".as_ref(), input.as_os_str()],
    ];
    for r in &mut runs {
        r.extend(extra.iter().map(std::ffi::OsStr::new));
    }
    for args in &runs {
        let o = run(args);
        assert_error(&o, needles);
    }
    // check fails the file: unreadable (status 2), or an error finding
    // (status 1) that says what resample said.
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "check".as_ref(),
        input.as_os_str(),
        "--max-deg-per-s".as_ref(),
        "1000".as_ref(),
        "--format".as_ref(),
        "json".as_ref(),
    ];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    let o = keyslerp().args(&args).output().unwrap();
    let report: Value = serde_json::from_slice(&o.stdout).unwrap();
    let file = &report["files"][0];
    match o.status.code() {
        Some(2) => assert_eq!(file["status"], "error", "{file}"),
        Some(1) => {
            let errors: Vec<&str> = file["findings"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|f| f["severity"] == "error")
                .map(|f| f["message"].as_str().unwrap())
                .collect();
            assert!(!errors.is_empty(), "{file}");
        }
        other => panic!("check exited {other:?}: {file}"),
    }
    assert!(!out.exists());
}

#[test]
fn absurd_clip_lengths_are_refused_before_allocating() {
    // Key times from −3e38 s to 3e38 s, and a 1e7 s clip at 10000 fps.
    let b = Broken::new(
        |_| {},
        |bin| {
            put_f32(bin, 0, -3e38);
            put_f32(bin, 20, 3e38);
        },
    );
    all_commands_refuse(&b, &[], &["animations[0]", "limit"]);
    let b = Broken::new(|_| {}, |bin| put_f32(bin, 20, 1e7));
    all_commands_refuse(&b, &["--fps", "10000"], &["animations[0]", "limit"]);
}

#[test]
fn buffers_must_be_regular_files() {
    // Outside the asset's folder: refused before the file system is asked.
    let b = Broken::json(|j| j["buffers"][0]["uri"] = json!("../../../../../../../../dev/zero"));
    all_commands_refuse(
        &b,
        &[],
        &["buffers[0].uri", "/dev/zero is outside the folders that may be read"],
    );
    // Allowed, and still refused as a device.
    all_commands_refuse(&b, &["--allow-root", "/dev"], &["buffers[0].uri", "not a regular file"]);
    let b = Broken::json(|j| j["buffers"][0]["uri"] = json!("fifo.bin"));
    let made = std::process::Command::new("mkfifo")
        .arg(b.dir.path().join("fifo.bin"))
        .status()
        .unwrap();
    assert!(made.success());
    all_commands_refuse(&b, &[], &["buffers[0].uri", "not a regular file"]);
}

#[test]
fn values_past_float32_are_an_error() {
    // The translation track made CUBICSPLINE with values and tangents of
    // 3.3e38: the spline overshoots the float32 range between keys. Its
    // output (accessors[3], the last 36 bytes) grows to 9 VEC3 elements.
    let b = Broken::new(
        |j| {
            j["animations"][0]["samplers"][1]["interpolation"] = json!("CUBICSPLINE");
            j["accessors"][3]["count"] = json!(9);
            j["bufferViews"][3]["byteLength"] = json!(108);
            j["buffers"][0]["byteLength"] = json!(168 - 36 + 108);
        },
        |bin| {
            bin.truncate(168 - 36);
            bin.extend((0..27).flat_map(|_| 3.3e38f32.to_le_bytes()));
        },
    );
    let o = resample(&b.input(), &b.dir.path().join("out.glb"), &["--fps", "4"]);
    assert_error(&o, &["float32 range"]);
    assert!(!b.dir.path().join("out.glb").exists());
}

#[test]
fn out_of_range_references_anywhere_are_errors() {
    let b = Broken::json(|j| {
        j["meshes"] = json!([{ "primitives": [{ "attributes": { "POSITION": 9 } }] }]);
    });
    let o = resample(&b.input(), &b.dir.path().join("out.glb"), &[]);
    assert_error(
        &o,
        &[
            "meshes[0].primitives[0].attributes.POSITION",
            "not a valid accessor index",
        ],
    );
    let b = Broken::json(|j| j["images"] = json!([{ "bufferView": 12, "mimeType": "image/png" }]));
    let o = resample(&b.input(), &b.dir.path().join("out.glb"), &[]);
    assert_error(&o, &["images[0].bufferView", "not a valid bufferView index"]);
}

#[test]
fn strides_shorter_than_an_element_and_wrong_component_types_are_errors() {
    let b = Broken::json(|j| j["bufferViews"][1]["byteStride"] = json!(4));
    assert_error(
        &resample(&b.input(), &b.dir.path().join("o.glb"), &[]),
        &["accessors[1]", "byteStride 4"],
    );
    // Rotations as plain (not normalized) shorts.
    let b = Broken::json(|j| {
        j["accessors"][1]["componentType"] = json!(5122);
        j["accessors"][1]["count"] = json!(6);
    });
    assert_error(
        &resample(&b.input(), &b.dir.path().join("o.glb"), &[]),
        &["animations[0].samplers[0].output", "must be FLOAT or normalized"],
    );
    let b = Broken::json(|j| j["accessors"][1]["normalized"] = json!(true));
    assert_error(
        &resample(&b.input(), &b.dir.path().join("o.glb"), &[]),
        &["accessors[1].normalized"],
    );
}

#[test]
fn one_accessor_decoded_for_many_samplers_has_a_budget() {
    // A 2^24-element accessor with no bufferView, as the output of five
    // single-key weights samplers: 5 × 128 MiB of f64 from a tiny file.
    let b = Broken::json(|j| {
        j["meshes"] = json!([{ "primitives": [{ "attributes": { "POSITION": 0 } }] }]);
        let acc = j["accessors"].as_array_mut().unwrap();
        acc.push(json!({ "componentType": 5126, "count": 1, "type": "SCALAR", "bufferView": 0 }));
        acc.push(json!({ "componentType": 5126, "count": 1u64 << 24, "type": "SCALAR" }));
        let anim = &mut j["animations"][0];
        for n in 0..5 {
            anim["samplers"]
                .as_array_mut()
                .unwrap()
                .push(json!({ "input": 4, "output": 5 }));
            anim["channels"]
                .as_array_mut()
                .unwrap()
                .push(json!({ "sampler": 2 + n, "target": { "node": 0, "path": "weights" } }));
        }
    });
    let o = resample(&b.input(), &b.dir.path().join("out.glb"), &[]);
    assert_error(&o, &["accessors[5]", "exceed"]);
}

#[test]
fn minkowski_warnings_near_the_light_cone_and_past_90_degrees() {
    let mx = ["--space", "minkowski", "--timelike-axis", "x", "-q"];
    // 89.97° about y: N = cos 89.97° ≈ 5e−4 for timelike x, within 1e−3 of the cone.
    let b = with_rotations([
        about_y(0.0),
        about_y(60.0),
        about_y(89.97),
        about_y(89.97),
        about_y(60.0),
        about_y(0.0),
    ]);
    let o = run_in(&b, &mx);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let warning = o
        .stderr
        .lines()
        .find(|l| l.contains("near the light cone"))
        .unwrap_or_else(|| panic!("{}", o.stderr));
    assert!(
        warning.starts_with("keyslerp: warning: ") && warning.contains("in.gltf") && warning.contains("2 key(s)"),
        "{warning}"
    );
    // (0, .6, 0, .8) → (.7, .3, 0, 0): c = −0.54 under the Euclidean rule (golden case).
    let (h0, h1) = ([0.0, 0.6, 0.0, 0.8], [0.7, 0.3, 0.0, 0.0]);
    let o = run_in(&with_rotations([h0, h0, h1, h1, h1, h1]), &mx);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stderr.lines().any(|l| l.contains("1 segment(s) have c < 0")),
        "{}",
        o.stderr
    );
    // Nothing to warn about for a spin about the timelike axis.
    let x = |d: f64| {
        let h = d.to_radians() / 2.0;
        [h.sin(), 0.0, 0.0, h.cos()]
    };
    let o = run_in(
        &with_rotations([x(0.0), x(40.0), x(80.0), x(120.0), x(160.0), x(200.0)]),
        &mx,
    );
    assert_eq!((o.code, o.stderr.as_str()), (0, ""));
}
