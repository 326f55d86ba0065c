//! The shared assets and the samples, mutated in their JSON and their
//! buffers as the input bytes say, through the checked model and
//! `resample`, `report` and `check`. With `KEYSLERP_FUZZ_WRITE=FILE`, the
//! mutated asset is also written to FILE (a self-contained `.gltf`), so a
//! crash can be kept as a regression input of the `bytes` target.
#![no_main]

use std::sync::OnceLock;

static SEEDS: OnceLock<Vec<keyslerp_fuzz::Parts>> = OnceLock::new();

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let seeds = SEEDS.get_or_init(keyslerp_fuzz::load_seeds);
    let Some(bytes) = keyslerp_fuzz::mutate(seeds, data) else {
        return;
    };
    if let Ok(path) = std::env::var("KEYSLERP_FUZZ_WRITE") {
        std::fs::write(path, &bytes).expect("KEYSLERP_FUZZ_WRITE is writable");
    }
    keyslerp_fuzz::exercise_bytes(&bytes);
});
