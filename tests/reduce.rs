//! Reduced files stay within their bounds, measured by the independent
//! checker of `tests/common/players.rs` for slerp players and for players
//! that lerp components, per channel and in world space, on every shared
//! asset and bundled sample, at several bounds; a refusal is justified by
//! the same checker finding the bound broken even with every candidate key.
// The standard library's math is the independent reference in tests.
#![allow(clippy::disallowed_methods)]

mod common;

use std::path::{Path, PathBuf};

use common::players::{Measured, measure};

/// Bounds: rotation (degrees), translation, scale, weights, world.
#[derive(Debug, Clone, Copy)]
struct Bounds {
    rotation: f64,
    translation: f64,
    scale: f64,
    weights: f64,
    world: Option<f64>,
}

impl Bounds {
    fn flags(&self) -> Vec<String> {
        let mut f = vec![
            format!("--max-rotation-error={}", self.rotation),
            format!("--max-translation-error={}", self.translation),
            format!("--max-scale-error={}", self.scale),
            format!("--max-value-error={}", self.weights),
        ];
        if let Some(w) = self.world {
            f.push(format!("--max-world-error={w}"));
        }
        f
    }

    fn of(&self, property: &str) -> f64 {
        match property {
            "rotation" => self.rotation,
            "translation" => self.translation,
            "scale" => self.scale,
            _ => self.weights,
        }
    }

    /// The properties (and world) whose measured error passes the bound,
    /// for the players named.
    fn broken(&self, m: &Measured, lerp_too: bool) -> Vec<String> {
        let pick = |p: &common::players::Pair| if lerp_too { p.max() } else { p.slerp };
        let mut out: Vec<String> = m
            .by_property
            .iter()
            .filter(|(name, e)| pick(e) > self.of(name))
            .map(|(name, e)| format!("{name} {e:?} > {}", self.of(name)))
            .collect();
        if let Some(w) = self.world.filter(|&w| pick(&m.world) > w) {
            out.push(format!("world {:?} > {w}", m.world));
        }
        out
    }
}

fn inputs() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = common::gltf_files(&root.join("samples"));
    if let Some(shared) = common::shared_assets() {
        files.extend(common::gltf_files(&shared));
    }
    // The gltf crate cannot read KHR_animation_pointer channels (they have
    // no node); tests/pointer.rs shows they resample as their node form.
    files.retain(|f| {
        !common::read_json(f)["extensionsUsed"]
            .to_string()
            .contains("KHR_animation_pointer")
    });
    files
}

/// Runs `resample` with `flags`; the output, or the error message.
fn run(input: &Path, output: &Path, flags: &[String]) -> Result<(), String> {
    let out = common::keyslerp()
        .arg("resample")
        .arg(input)
        .arg("-o")
        .arg(output)
        .arg("-q")
        .args(flags)
        .output()
        .unwrap();
    match out.status.code() {
        Some(0) => Ok(()),
        Some(2) => Err(String::from_utf8_lossy(&out.stderr).into_owned()),
        code => panic!(
            "{}: exit {code:?}: {}",
            input.display(),
            String::from_utf8_lossy(&out.stderr)
        ),
    }
}

/// Reduces every input at `bounds` and checks the result; returns
/// (inputs reduced, inputs refused, keys before, keys after).
fn check_all(bounds: Bounds, extra: &[&str]) -> (usize, usize, usize, usize) {
    let dir = tempfile::tempdir().unwrap();
    let lerp_too = !extra.contains(&"--players=slerp");
    let (mut reduced, mut refused, mut before, mut after) = (0, 0, 0, 0);
    let mut pairs = Vec::new();
    let mut single_keys = 0;
    for input in inputs() {
        let name = common::asset_name(&input);
        let output = dir.path().join(format!("{name}.glb"));
        let mut flags = bounds.flags();
        flags.extend(extra.iter().map(|s| s.to_string()));
        let dense = dir.path().join(format!("{name}-dense.glb"));
        match run(&input, &output, &flags) {
            Ok(()) => {
                let m = measure(&input, &output, (30.0, 1.0), None);
                let broken = bounds.broken(&m, lerp_too);
                // Every clip keeps its start and end, also where channels
                // shrank to one key.
                let (i, o) = (common::load(&input), common::load(&output));
                for a in 0..i.animation_count() {
                    let span = |c: &[common::RefChannel]| {
                        let first = c.iter().map(|c| c.times[0]).fold(f64::INFINITY, f64::min);
                        let last = c
                            .iter()
                            .map(|c| *c.times.last().unwrap())
                            .fold(f64::NEG_INFINITY, f64::max);
                        (first, last)
                    };
                    assert_eq!(span(&i.channels(a)), span(&o.channels(a)), "{name}: animations[{a}]");
                    single_keys += o.channels(a).iter().filter(|c| c.times.len() == 1).count();
                }
                assert!(broken.is_empty(), "{name} at {bounds:?}: {broken:?}");
                run(&input, &dense, &["--key-times=frames+keys".into()]).unwrap();
                let all = common::players::key_count(&dense);
                assert!(m.keys <= all, "{name}: {all} keys reduced to {}", m.keys);
                (before, after) = (before + all, after + m.keys);
                reduced += 1;
                pairs.extend([input.clone(), output.clone()]);
            }
            Err(message) => {
                assert!(
                    message.contains("bound-not-met") || message.contains("keys at every candidate time"),
                    "{name}: {message}"
                );
                // Every candidate as a key: the checker finds the bound broken too.
                run(&input, &dense, &["--key-times=frames+keys".into()]).unwrap();
                let m = measure(&input, &dense, (30.0, 1.0), None);
                assert!(
                    !bounds.broken(&m, lerp_too).is_empty(),
                    "{name}: refused ({message}) but every candidate holds {bounds:?}: {m:?}"
                );
                refused += 1;
            }
        }
    }
    // Constant channels shrink to one key (the shared assets have some).
    if common::shared_assets().is_some() {
        assert!(single_keys > 10, "{single_keys} one-key channels");
    }
    // No validator error the input did not have.
    let codes: Vec<_> = common::node_json_lines("validate.mjs", &pairs)
        .iter()
        .map(common::validator_error_codes)
        .collect();
    for (k, pair) in codes.chunks(2).enumerate() {
        let new: Vec<_> = pair[1].difference(&pair[0]).collect();
        assert!(
            new.is_empty(),
            "{}: new validator errors {new:?}",
            pairs[2 * k + 1].display()
        );
    }
    (reduced, refused, before, after)
}

#[test]
fn reduced_files_hold_their_bounds_for_both_players() {
    for bounds in [
        Bounds {
            rotation: 0.5,
            translation: 1e-2,
            scale: 1e-2,
            weights: 1e-2,
            world: None,
        },
        Bounds {
            rotation: 0.05,
            translation: 1e-3,
            scale: 1e-3,
            weights: 1e-3,
            world: None,
        },
    ] {
        let (reduced, refused, before, after) = check_all(bounds, &[]);
        eprintln!("{bounds:?}: {reduced} reduced ({before} keys to {after}), {refused} refused");
        if common::shared_assets().is_some() {
            assert!(reduced >= 15, "{reduced} reduced, {refused} refused");
        }
        assert!(after * 3 < before, "{before} keys reduced to {after}");
    }
}

#[test]
fn slerp_players_only_and_a_world_bound() {
    let bounds = Bounds {
        rotation: 0.05,
        translation: 1e-3,
        scale: 1e-3,
        weights: 1e-3,
        world: Some(1e-2),
    };
    let (reduced, _, before, after) = check_all(bounds, &["--players=slerp"]);
    if common::shared_assets().is_some() {
        assert!(reduced >= 18);
    }
    assert!(after < before);
}

fn gltf_transform_resample(dense: &Path, out: &Path) {
    let tool = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/js/node_modules/.bin/gltf-transform");
    let o = std::process::Command::new(tool)
        .arg("resample")
        .arg(dense)
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `check FILE --source SOURCE` with `flags`: (exit status, stdout).
fn check_source(file: &Path, source: &Path, flags: &[String]) -> (i32, String) {
    let o = common::keyslerp()
        .arg("check")
        .arg(file)
        .arg("--source")
        .arg(source)
        .args(flags)
        .output()
        .unwrap();
    (
        o.status.code().unwrap(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
    )
}

#[test]
fn check_source_agrees_with_the_independent_checker() {
    let Some(assets) = common::shared_assets() else { return };
    let dir = tempfile::tempdir().unwrap();
    let bounds = Bounds {
        rotation: 0.5,
        translation: 1e-2,
        scale: 1e-2,
        weights: 1e-2,
        world: Some(2e-3),
    };
    let mut flagged = 0;
    for name in [
        "CesiumMan/CesiumMan.glb",
        "BoxAnimated/BoxAnimated.glb",
        "RiggedFigure/RiggedFigure.gltf",
        "BlenderIO_03_skinned_cylinder/03_skinned_cylinder.gltf",
    ] {
        let input = assets.join(name);
        // keyslerp's own reduction passes.
        let ours = dir.path().join("ours.glb");
        run(&input, &ours, &bounds.flags()).unwrap();
        let (status, out) = check_source(&ours, &input, &bounds.flags());
        assert_eq!(status, 0, "{name}: {out}");
        // glTF-Transform's reduction of the dense frames: flagged exactly
        // when the checker measures it over a bound.
        let dense = dir.path().join("dense.glb");
        run(&input, &dense, &[]).unwrap();
        let theirs = dir.path().join("theirs.glb");
        gltf_transform_resample(&dense, &theirs);
        let m = measure(&input, &theirs, (30.0, 1.0), None);
        let broken = bounds.broken(&m, true);
        let (status, out) = check_source(&theirs, &input, &bounds.flags());
        if broken.is_empty() {
            assert_eq!(
                status, 0,
                "{name}: the checker finds nothing over the bounds, check says {out}"
            );
        } else {
            assert_eq!(status, 1, "{name}: {broken:?}, check says {out}");
            assert!(out.contains("error bound-exceeded"), "{out}");
            flagged += 1;
        }
    }
    assert!(flagged >= 2, "{flagged} flagged");
    // A file made from another source.
    let other = dir.path().join("other.glb");
    run(&assets.join("Fox/Fox.glb"), &other, &[]).unwrap();
    let (status, out) = check_source(&other, &assets.join("CesiumMan/CesiumMan.glb"), &[]);
    assert_eq!(status, 1);
    assert!(out.contains("not made from the source"), "{out}");
}

#[test]
fn report_lists_what_resample_keeps() {
    let Some(assets) = common::shared_assets() else { return };
    let dir = tempfile::tempdir().unwrap();
    let input = assets.join("CesiumMan/CesiumMan.glb");
    let flags = [
        "--max-rotation-error=0.2",
        "--max-translation-error=1e-3",
        "--max-world-error=5e-3",
    ];
    let out = dir.path().join("out.glb");
    common::resample_ok(&input, &out, &flags);
    let o = common::keyslerp()
        .arg("report")
        .arg(&input)
        .args(flags)
        .args(["--format", "json"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let channels = common::load(&out).channels(0);
    let reduction = report["reduction"].as_array().unwrap();
    assert_eq!(reduction.len(), channels.len());
    let measured = measure(&input, &out, (30.0, 1.0), None);
    for (r, c) in reduction.iter().zip(&channels) {
        assert_eq!(r["keys"].as_u64().unwrap() as usize, c.times.len(), "{r}");
        let bound = r["bound"].as_f64().unwrap();
        let (slerp, lerp) = (
            r["error_slerp"][0].as_f64().unwrap(),
            r["error_lerp"][0].as_f64().unwrap(),
        );
        assert!(slerp <= bound && lerp <= bound, "{r}");
    }
    // The checker finds the file within the bounds the report states.
    assert!(measured.by_property["rotation"].max() <= 0.2);
    assert!(measured.by_property["translation"].max() <= 1e-3);
    assert!(measured.world.max() <= 5e-3);
    assert!(reduction.iter().any(|r| r["world_bound"].is_f64()));
    assert!(report["reduction"].to_string().len() > 100);
    // Without reduction options there is none.
    let o = common::keyslerp()
        .arg("report")
        .arg(&input)
        .args(["--format", "json"])
        .output()
        .unwrap();
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(report.get("reduction").is_none());
}

#[test]
fn frames_and_key_times_play_the_input_between_frames() {
    // Fox is keyed at 24 fps: between 30 fps frames a player is far off the
    // input's curve, with the input's key times among the frames it is not.
    let Some(assets) = common::shared_assets() else { return };
    let dir = tempfile::tempdir().unwrap();
    let input = assets.join("Fox/Fox.glb");
    let (frames, both) = (dir.path().join("frames.glb"), dir.path().join("both.glb"));
    run(&input, &frames, &[]).unwrap();
    run(&input, &both, &["--key-times=frames+keys".into()]).unwrap();
    let (f, b) = (
        measure(&input, &frames, (30.0, 1.0), None),
        measure(&input, &both, (30.0, 1.0), None),
    );
    assert!(f.by_property["rotation"].slerp > 1.0, "{f:?}");
    assert!(b.by_property["rotation"].slerp < 1e-4, "{b:?}");
    assert!(b.by_property["translation"].slerp < 1e-4, "{b:?}");
    assert!(
        b.world.slerp < 1e-3 && f.world.slerp > 0.1,
        "{:?} {:?}",
        b.world,
        f.world
    );
    // The times are the frames and every input key time, once each.
    let input_channels = common::load(&input).channels(0);
    let out = common::load(&both).channels(0);
    let mut want: Vec<f64> = common::load(&frames).channels(0)[0].times.clone();
    want.extend(input_channels.iter().flat_map(|c| c.times.iter().copied()));
    want.sort_by(f64::total_cmp);
    want.dedup();
    assert_eq!(out[0].times, want);
}

#[test]
fn minkowski_reductions_hold_against_the_dense_minkowski_frames() {
    // The reference is the Minkowski curve: on the frame grid, the dense
    // Minkowski frames as a slerp player plays them (their values are
    // checked against the golden vectors elsewhere).
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let mink = ["--space", "minkowski", "--on-invalid", "euclidean", "--fps", "60"].map(String::from);
    let mut files = vec![root.join("samples/sign-flips.gltf")];
    if let Some(assets) = common::shared_assets() {
        files.extend(["CesiumMan/CesiumMan.glb", "RiggedFigure/RiggedFigure.gltf"].map(|f| assets.join(f)));
    }
    let mut worst_euclidean = 0.0f64;
    for input in files {
        let dense = dir.path().join("dense.glb");
        run(&input, &dense, &mink).unwrap();
        let reduced = dir.path().join("reduced.glb");
        let mut flags = mink.to_vec();
        flags.extend(
            [
                "--key-times=frames",
                "--max-rotation-error=0.2",
                "--max-translation-error=1e-3",
            ]
            .map(String::from),
        );
        run(&input, &reduced, &flags).unwrap();
        let m = measure(&input, &reduced, (60.0, 1.0), Some(&dense));
        let all = common::players::key_count(&dense);
        assert!(m.by_property["rotation"].max() <= 0.2, "{}: {m:?}", input.display());
        assert!(m.keys < all, "{}", input.display());
        // The Euclidean reduction is held to another curve: against the
        // Minkowski frames it is off where the spaces' timings differ.
        let euclidean = dir.path().join("euclidean.glb");
        run(&input, &euclidean, &flags[4..]).unwrap();
        let e = measure(&input, &euclidean, (60.0, 1.0), Some(&dense));
        worst_euclidean = worst_euclidean.max(e.by_property["rotation"].max());
    }
    if common::shared_assets().is_some() {
        assert!(worst_euclidean > 0.2, "{worst_euclidean}");
    }
}

#[test]
fn a_step_scale_on_a_parent_counts_in_world_space() {
    // A parent that jumps from scale 1 to 10 (STEP) carries a rotating child
    // with a grandchild one unit away: after the jump the child's rotation
    // errors move the grandchild ten times as far.
    use base64::Engine as _;
    let f32s = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let q = |deg: f32| {
        let h = deg.to_radians() / 2.0;
        [0.0, 0.0, h.sin(), h.cos()]
    };
    let mut bin = f32s(&[0.0, 0.5]);
    bin.extend(f32s(&[1.0, 1.0, 1.0, 10.0, 10.0, 10.0]));
    bin.extend(f32s(&[0.0, 1.0, 2.0]));
    bin.extend(f32s(&[q(0.0), q(20.0), q(170.0)].concat()));
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bin)
    );
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"children": [1]}, {"translation": [1.0, 0.0, 0.0], "children": [2]}, {"translation": [1.0, 0.0, 0.0]}],
        "buffers": [{"byteLength": bin.len(), "uri": uri}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 8},
            {"buffer": 0, "byteOffset": 8, "byteLength": 24},
            {"buffer": 0, "byteOffset": 32, "byteLength": 12},
            {"buffer": 0, "byteOffset": 44, "byteLength": 48},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0.0], "max": [0.5]},
            {"bufferView": 1, "componentType": 5126, "count": 2, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 3, "type": "SCALAR", "min": [0.0], "max": [2.0]},
            {"bufferView": 3, "componentType": 5126, "count": 3, "type": "VEC4"},
        ],
        "animations": [{
            "samplers": [
                {"input": 0, "output": 1, "interpolation": "STEP"},
                {"input": 2, "output": 3, "interpolation": "LINEAR"},
            ],
            "channels": [
                {"sampler": 0, "target": {"node": 0, "path": "scale"}},
                {"sampler": 1, "target": {"node": 1, "path": "rotation"}},
            ],
        }],
    });
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("step-scale.gltf");
    std::fs::write(&input, serde_json::to_vec(&doc).unwrap()).unwrap();
    let out = dir.path().join("out.glb");
    let flags = ["--max-rotation-error=5", "--max-world-error=2e-3"].map(String::from);
    run(&input, &out, &flags).unwrap();
    let m = measure(&input, &out, (30.0, 1.0), None);
    assert!(m.world.max() <= 2e-3, "{m:?}");
    let (status, report) = check_source(&out, &input, &flags);
    assert_eq!(status, 0, "{report}");
}

#[test]
fn reduced_outputs_do_not_depend_on_threads() {
    let Some(assets) = common::shared_assets() else { return };
    let dir = tempfile::tempdir().unwrap();
    for name in ["CesiumMan/CesiumMan.glb", "Fox/Fox.glb"] {
        let input = assets.join(name);
        let outputs: Vec<Vec<u8>> = ["1", "3"]
            .iter()
            .map(|threads| {
                let out = dir.path().join(format!("out{threads}.glb"));
                let status = common::keyslerp()
                    .env("RAYON_NUM_THREADS", threads)
                    .arg("resample")
                    .arg(&input)
                    .arg("-o")
                    .arg(&out)
                    .args(["-q", "--max-rotation-error=0.1", "--max-world-error=1e-1"])
                    .status()
                    .unwrap();
                assert!(status.success());
                std::fs::read(&out).unwrap()
            })
            .collect();
        assert!(
            outputs[0] == outputs[1],
            "{name}: the output depends on the number of threads"
        );
    }
}

#[test]
fn a_world_bound_no_keys_hold_is_refused_by_all_three_commands() {
    // Fox's forearm, lerped between consecutive candidates, already moves
    // the hand more than 0.01 units (Fox is about 100 units tall).
    let Some(assets) = common::shared_assets() else { return };
    let dir = tempfile::tempdir().unwrap();
    let input = assets.join("Fox/Fox.glb");
    let flags = ["--max-rotation-error=0.1", "--max-world-error=1e-2"];
    let err = run(&input, &dir.path().join("out.glb"), &flags.map(String::from)).unwrap_err();
    assert!(err.contains("the share of --max-world-error"), "{err}");
    assert!(
        std::fs::read_dir(dir.path()).unwrap().next().is_none(),
        "something was written"
    );
    let check = common::keyslerp()
        .arg("check")
        .arg(&input)
        .args(flags)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&check.stdout);
    assert_eq!(check.status.code(), Some(1), "{text}");
    let message = err
        .trim()
        .trim_start_matches("keyslerp: error: ")
        .split_once(": ")
        .unwrap()
        .1
        .to_string();
    assert!(
        text.contains("error bound-not-met") && text.contains(message.split_once(": ").unwrap().1),
        "{text}\n{message}"
    );
    let report = common::keyslerp()
        .arg("report")
        .arg(&input)
        .args(flags)
        .output()
        .unwrap();
    assert_eq!(report.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&report.stderr).trim(), err.trim());
}
