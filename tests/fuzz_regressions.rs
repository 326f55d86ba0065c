//! Replays on stable what the fuzz targets do: every input in
//! fuzz/regressions (inputs that once made a target fail), every sample and
//! shared asset, and a fixed set of mutations of them, through the checked
//! model and `resample`, `report` and `check`, with the targets' own
//! assertions (fuzz/src/lib.rs).
// The standard library's math is the independent reference in tests.
#![allow(clippy::disallowed_methods)]

mod common;

#[path = "../fuzz/src/lib.rs"]
#[allow(dead_code)]
mod fuzz_lib;

use std::path::Path;

/// Replays fuzz/regressions; returns how many inputs it holds.
fn replay_regressions() -> usize {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/regressions");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "md") {
            continue;
        }
        fuzz_lib::exercise_bytes(&std::fs::read(&path).unwrap());
        n += 1;
    }
    n
}

#[test]
fn regressions_samples_shared_assets_and_their_mutations_pass() {
    let regressions = replay_regressions();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = common::gltf_files(&root.join("samples"));
    if let Some(dir) = common::shared_assets() {
        files.extend(common::gltf_files(&dir));
    }
    let assets: Vec<keyslerp::Asset> = files.iter().map(|f| keyslerp::Asset::open(f).unwrap()).collect();
    for asset in &assets {
        fuzz_lib::exercise(asset);
    }
    let seeds: Vec<fuzz_lib::Parts> = assets.iter().map(fuzz_lib::Parts::of).collect();
    // A fixed pseudo-random stream of mutation inputs (xorshift).
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut refused = 0;
    for _ in 0..300 {
        let input: Vec<u8> = (0..48)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                state as u8
            })
            .collect();
        let Some(bytes) = fuzz_lib::mutate(&seeds, &input) else {
            continue;
        };
        let asset = keyslerp::Asset::from_slice(&bytes, None);
        refused += usize::from(
            asset
                .as_ref()
                .map_or(true, |a| keyslerp::resample(a, &Default::default()).is_err()),
        );
        fuzz_lib::exercise_bytes(&bytes);
    }
    eprintln!(
        "{regressions} regression inputs, {} assets and 300 mutations exercised, {refused} mutations refused",
        assets.len()
    );
    assert!(refused > 0 && refused < 300, "the mutations must reach both outcomes");
}
