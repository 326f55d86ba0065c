//! Reduced files stay within their bounds, measured by the independent
//! checker of `tests/common/players.rs` for slerp players and for players
//! that lerp components, per channel and in world space, on every shared
//! asset and bundled sample, at several bounds; a refusal is justified by
//! the same checker finding the bound broken even with every candidate key.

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

/// Validator error codes of each file, through tests/js/validate.mjs.
fn validator_codes(files: &[PathBuf]) -> Vec<std::collections::BTreeSet<String>> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/js/validate.mjs");
    let out = std::process::Command::new("node")
        .arg(script)
        .args(files)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "validator: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            v["errors"]
                .as_array()
                .unwrap()
                .iter()
                .map(|e| e.as_str().unwrap().split(' ').next().unwrap().to_string())
                .collect()
        })
        .collect()
}

/// Reduces every input at `bounds` and checks the result; returns
/// (inputs reduced, inputs refused, keys before, keys after).
fn check_all(bounds: Bounds, extra: &[&str]) -> (usize, usize, usize, usize) {
    let dir = tempfile::tempdir().unwrap();
    let lerp_too = !extra.contains(&"--players=slerp");
    let (mut reduced, mut refused, mut before, mut after) = (0, 0, 0, 0);
    let mut pairs = Vec::new();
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
                assert!(broken.is_empty(), "{name} at {bounds:?}: {broken:?}");
                run(&input, &dense, &["--key-times=frames+keys".into()]).unwrap();
                let all = measure(&input, &dense, (30.0, 1.0), None);
                assert!(m.keys <= all.keys, "{name}: {} keys reduced to {}", all.keys, m.keys);
                (before, after) = (before + all.keys, after + m.keys);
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
    // No validator error the input did not have.
    let codes = validator_codes(&pairs);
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
