//! Arbitrary bytes as a glTF or GLB file, through the checked model and
//! `resample`, `report` and `check`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    keyslerp_fuzz::exercise_bytes(data);
});
