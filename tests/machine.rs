//! Output bytes do not depend on the machine. glibc's libm picks a variant
//! of `atan2`, `sin`, `exp` and the like by the CPU's features (FMA, AVX2),
//! and the variants differ in the last bit for some arguments; keyslerp's
//! math takes these functions from the `libm` crate, the same code on every
//! machine (clippy.toml forbids the standard library's). Run with glibc's
//! FMA and AVX variants turned off, every command writes the same bytes.
// The standard library's math is the independent reference in tests.
#![allow(clippy::disallowed_methods)]

mod common;

#[path = "../examples/make_large.rs"]
mod make_large;

use std::path::Path;

use common::keyslerp;

/// glibc's libm with its FMA, AVX2 and AVX-512 variants turned off, as on
/// an older CPU.
const OLDER_CPU: &str = "glibc.cpu.hwcaps=-FMA,-AVX2,-AVX512F";

/// Standard output and the file written to `out` (if any) of one run.
fn run(args: &[&str], out: Option<&Path>, tunables: Option<&str>) -> (Vec<u8>, Option<Vec<u8>>) {
    if let Some(out) = out {
        let _ = std::fs::remove_file(out);
    }
    let mut command = keyslerp();
    command.args(args);
    if let Some(out) = out {
        command.arg("-o").arg(out);
    }
    if let Some(t) = tunables {
        command.env("GLIBC_TUNABLES", t);
    }
    let result = command.output().unwrap();
    assert!(
        result.status.code().is_some_and(|c| c <= 1),
        "{args:?}: {}",
        String::from_utf8_lossy(&result.stderr)
    );
    (result.stdout, out.map(|o| std::fs::read(o).unwrap()))
}

#[test]
fn every_command_writes_the_same_bytes_on_an_older_cpu() {
    // Random axes and 10–170° steps: the report's angles between frames
    // meet arguments where glibc's atan2 variants disagree (the report of
    // this asset differed before the math moved to the libm crate).
    let dir = tempfile::tempdir().unwrap();
    let asset = dir.path().join("large.glb");
    std::fs::write(&asset, make_large::large_glb(10, 200)).unwrap();
    let asset = asset.to_str().unwrap();
    let out = dir.path().join("out.glb");
    let mink = ["--space", "minkowski", "--on-invalid", "euclidean"];
    let reduce = [
        "--reduce",
        "--key-times",
        "frames",
        "--players",
        "slerp",
        "--max-world-error",
        "0.01",
    ];
    let report = ["report", asset, "--format", "json"];
    let resample = ["resample", asset, "-q"];
    let runs: Vec<Vec<&str>> = vec![
        report.to_vec(),
        [&report[..], &["--compare"], &mink].concat(),
        [&["check", asset, "--max-deg-per-s", "100"][..], &mink].concat(),
        [&report[..], &reduce].concat(),
        resample.to_vec(),
        [&resample[..], &mink].concat(),
        [&resample[..], &reduce].concat(),
    ];
    for args in runs {
        let out = (args[0] == "resample").then_some(out.as_path());
        let here = run(&args, out, None);
        let older = run(&args, out, Some(OLDER_CPU));
        assert!(!here.0.is_empty() || here.1.is_some(), "{args:?} wrote nothing");
        assert!(here == older, "{args:?}: the output depends on the CPU's features");
    }
}
