//! `resample` over many files: a copy of the shared assets with a broken
//! file and a path-escaping file mixed in, parallel and serial runs, the
//! JSON lines, depfiles driving Make and Ninja, and buffer files outside
//! the asset's folder.
// The standard library's math is the independent reference in tests.
#![allow(clippy::disallowed_methods)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::{copy_tree, keyslerp, shared_assets};
use serde_json::Value;

/// Every file below `dir`, relative to it, sorted.
fn files_below(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

fn run(args: &[&str], cwd: &Path) -> Output {
    keyslerp().args(args).current_dir(cwd).output().unwrap()
}

/// A sample .gltf whose buffer URI is `uri`, written as `dir/name`.
fn with_buffer_uri(dir: &Path, name: &str, uri: &str) {
    let samples = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples");
    let mut doc: Value = serde_json::from_slice(&std::fs::read(samples.join("sign-flips.gltf")).unwrap()).unwrap();
    doc["buffers"][0]["uri"] = Value::String(uri.into());
    std::fs::write(dir.join(name), serde_json::to_vec(&doc).unwrap()).unwrap();
}

#[test]
fn a_library_resamples_in_parallel_as_file_by_file_and_reports_each_file() {
    let Some(assets) = shared_assets() else { return };
    let work = tempfile::tempdir().unwrap();
    let lib = work.path().join("lib");
    copy_tree(&assets, &lib);
    std::fs::write(lib.join("broken.gltf"), "{ not json").unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/sign-flips.bin"),
        work.path().join("secret.bin"),
    )
    .unwrap();
    with_buffer_uri(&lib, "escape.gltf", "../secret.bin");

    let serial = run(&["resample", "lib", "-o", "out1", "-j", "1"], work.path());
    let parallel = run(
        &["resample", "lib", "-o", "out4", "-j", "4", "--format", "json"],
        work.path(),
    );
    assert_eq!(
        serial.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&serial.stderr)
    );
    assert_eq!(parallel.status.code(), Some(2));

    // The same files, byte for byte, whatever the number of jobs; nothing
    // for the bad inputs, and no temporary file anywhere.
    let written = files_below(&work.path().join("out1"));
    assert_eq!(written, files_below(&work.path().join("out4")));
    assert!(written.iter().all(|f| !f.to_string_lossy().contains(".tmp")));
    for bad in ["broken.gltf", "escape.gltf", "escape.bin"] {
        assert!(!written.contains(&PathBuf::from(bad)), "{bad} written");
    }
    let inputs: Vec<PathBuf> = files_below(&lib)
        .into_iter()
        .filter(|f| matches!(f.extension().and_then(|e| e.to_str()), Some("gltf" | "glb")))
        .collect();
    let good: Vec<&PathBuf> = inputs
        .iter()
        .filter(|f| !["broken.gltf", "escape.gltf"].contains(&f.to_str().unwrap()))
        .collect();
    for input in &good {
        let output = work.path().join("out1").join(input);
        let out4 = work.path().join("out4").join(input);
        assert_eq!(
            std::fs::read(&output).unwrap(),
            std::fs::read(&out4).unwrap(),
            "{}",
            input.display()
        );
        // A single-file run writes the same bytes.
        let single = work.path().join("single").join(input);
        std::fs::create_dir_all(single.parent().unwrap()).unwrap();
        let one = run(
            &[
                "resample",
                lib.join(input).to_str().unwrap(),
                "-o",
                single.to_str().unwrap(),
                "-q",
            ],
            work.path(),
        );
        assert!(one.status.success(), "{}", String::from_utf8_lossy(&one.stderr));
        assert_eq!(
            std::fs::read(&output).unwrap(),
            std::fs::read(&single).unwrap(),
            "{}",
            input.display()
        );
    }

    // Text: one line per file, errors naming the file and JSON path, a total.
    let text = String::from_utf8(serial.stderr).unwrap();
    let errors: Vec<&str> = text.lines().filter(|l| l.starts_with("keyslerp: error: ")).collect();
    assert_eq!(errors.len(), 2, "{text}");
    assert!(errors[0].contains("lib/broken.gltf: invalid JSON"), "{}", errors[0]);
    assert!(
        errors[1].contains("lib/escape.gltf: buffers[0].uri: buffer file") && errors[1].contains("is outside"),
        "{}",
        errors[1]
    );
    let wrote = text.lines().filter(|l| l.starts_with("keyslerp: wrote ")).count();
    assert_eq!(wrote, good.len());
    assert!(
        text.lines()
            .last()
            .unwrap()
            .starts_with(&format!("keyslerp: resampled {} file(s), 2 failed, ", good.len())),
        "{text}"
    );

    // JSON: one object per file, in input order, then the summary.
    let lines: Vec<Value> = String::from_utf8(parallel.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), inputs.len() + 1);
    let mut frames = 0;
    for (line, input) in lines.iter().zip(&inputs) {
        assert_eq!(line["input"], Value::String(format!("lib/{}", input.display())));
        let ok = good.contains(&input);
        assert_eq!(line["status"], if ok { "ok" } else { "error" }, "{line}");
        assert_eq!(line["error"].is_null(), ok, "{line}");
        assert!(line["seconds"].as_f64().unwrap() >= 0.0);
        if ok {
            let output = work.path().join(line["output"].as_str().unwrap());
            let doc = common::read_json(&output);
            let animations = doc["animations"].as_array().map_or(0, Vec::len);
            assert_eq!(line["animations"].as_u64().unwrap() as usize, animations, "{line}");
            frames += line["frames"].as_u64().unwrap();
        }
    }
    let summary = lines.last().unwrap();
    assert_eq!(summary["summary"], true);
    assert_eq!(summary["files"].as_u64().unwrap() as usize, inputs.len());
    assert_eq!(summary["resampled"].as_u64().unwrap() as usize, good.len());
    assert_eq!(
        (summary["failed"].as_u64(), summary["frames"].as_u64()),
        (Some(2), Some(frames))
    );

    // --fail-fast starts nothing after the first failure.
    let fast = run(
        &[
            "resample",
            "lib/broken.gltf",
            "lib/BoxAnimated",
            "-o",
            "out-fast",
            "-j",
            "1",
            "--fail-fast",
        ],
        work.path(),
    );
    assert_eq!(fast.status.code(), Some(2));
    assert!(!work.path().join("out-fast").exists());
    let text = String::from_utf8(fast.stderr).unwrap();
    assert!(
        text.ends_with("keyslerp: resampled 0 file(s), 1 failed, 1 not run, 0 frames written\n"),
        "{text}"
    );
}

#[test]
fn outputs_that_would_collide_or_overwrite_inputs_are_refused_before_writing() {
    let work = tempfile::tempdir().unwrap();
    let samples = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples");
    for d in ["a", "b"] {
        std::fs::create_dir(work.path().join(d)).unwrap();
        for f in ["sign-flips.gltf", "sign-flips.bin"] {
            std::fs::copy(samples.join(f), work.path().join(d).join(f)).unwrap();
        }
    }
    let out = run(
        &["resample", "a/sign-flips.gltf", "b/sign-flips.gltf", "-o", "out"],
        work.path(),
    );
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("would both write out/sign-flips.gltf"), "{err}");
    assert!(!work.path().join("out").exists());

    // A batch writes into a folder, never a file, nor the input folder.
    for (output, words) in [
        (
            "out.glb",
            "with several inputs or a folder, the output must be a folder",
        ),
        ("a", "the output folder is the input folder a"),
    ] {
        let run = run(&["resample", "a", "-o", output], work.path());
        assert_eq!(run.status.code(), Some(2));
        let err = String::from_utf8(run.stderr).unwrap();
        assert!(err.lines().count() == 1 && err.contains(words), "{err}");
    }
    assert!(!work.path().join("out.glb").exists());

    // An output folder inside the input folder is not read back as input.
    let first = run(&["resample", "a", "-o", "a/dense", "-q"], work.path());
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    let again = run(&["resample", "a", "-o", "a/dense", "--format", "json"], work.path());
    assert!(again.status.success());
    let lines = String::from_utf8(again.stdout).unwrap();
    assert_eq!(lines.lines().count(), 2, "{lines}");
    assert_eq!(
        files_below(&work.path().join("a/dense")),
        [Path::new("sign-flips.bin"), Path::new("sign-flips.gltf")]
    );
}

#[test]
fn buffer_files_outside_the_asset_folder_are_not_read() {
    let work = tempfile::tempdir().unwrap();
    let asset = work.path().join("asset");
    std::fs::create_dir(&asset).unwrap();
    let samples = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples");
    std::fs::copy(samples.join("sign-flips.bin"), work.path().join("private.bin")).unwrap();
    std::fs::copy(samples.join("sign-flips.bin"), asset.join("inside.bin")).unwrap();
    let private = work.path().join("private.bin").canonicalize().unwrap();
    let escaping = [
        ("relative.gltf", "../private.bin".to_string()),
        ("encoded.gltf", "%2E%2E/private.bin".to_string()),
        ("absolute.gltf", private.display().to_string()),
        ("file-uri.gltf", format!("file://{}", private.display())),
        ("missing.gltf", "../does-not-exist.bin".to_string()),
    ];
    for (name, uri) in &escaping {
        with_buffer_uri(&asset, name, uri);
    }
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&private, asset.join("link.bin")).unwrap();
        with_buffer_uri(&asset, "link.gltf", "link.bin");
    }
    with_buffer_uri(
        &asset,
        "file-inside.gltf",
        &format!("file://{}", asset.join("inside.bin").canonicalize().unwrap().display()),
    );
    let mut names: Vec<&str> = escaping.iter().map(|(n, _)| *n).collect();
    if cfg!(unix) {
        names.push("link.gltf");
    }
    for name in names {
        let input = asset.join(name);
        for command in [
            vec!["resample", input.to_str().unwrap(), "-o", "out.glb"],
            vec!["report", input.to_str().unwrap()],
            vec!["check", input.to_str().unwrap()],
        ] {
            let out = run(&command, work.path());
            assert_eq!(out.status.code(), Some(2), "{name}: {command:?}");
            let text = String::from_utf8(if command[0] == "check" { out.stdout } else { out.stderr }).unwrap();
            let line = text
                .lines()
                .find(|l| l.contains("buffers[0].uri"))
                .unwrap_or_else(|| panic!("{text}"));
            assert!(
                line.contains("is outside the folders that may be read"),
                "{name}: {line}"
            );
            // The place it resolved to is named, never the file's contents.
            assert!(
                line.contains(work.path().canonicalize().unwrap().to_str().unwrap()),
                "{line}"
            );
        }
        assert!(!work.path().join("out.glb").exists());
        // Allowing the folder above lets the file be read (the missing one
        // then fails as missing).
        let allowed = run(
            &[
                "resample",
                input.to_str().unwrap(),
                "-o",
                "out.glb",
                "--allow-root",
                ".",
                "-q",
            ],
            work.path(),
        );
        assert_eq!(
            allowed.status.success(),
            name != "missing.gltf",
            "{name}: {}",
            String::from_utf8_lossy(&allowed.stderr)
        );
        let _ = std::fs::remove_file(work.path().join("out.glb"));
    }
    let inside = run(
        &["resample", "asset/file-inside.gltf", "-o", "in.glb", "-q"],
        work.path(),
    );
    assert!(inside.status.success(), "{}", String::from_utf8_lossy(&inside.stderr));
}

/// A build tool, or `None` outside CI when it is missing.
fn tool(name: &str) -> Option<PathBuf> {
    let found = std::env::var_os("PATH")
        .into_iter()
        .flat_map(|p| std::env::split_paths(&p).collect::<Vec<_>>())
        .map(|d| d.join(name))
        .find(|p| p.is_file());
    if found.is_none() {
        if std::env::var("CI").is_ok_and(|v| v == "true") {
            panic!("{name} not found; scripts/test.sh installs it");
        }
        eprintln!("note: {name} not found; its build test is skipped outside CI");
    }
    found
}

/// The modification times of `files` below `dir`.
fn mtimes(dir: &Path, files: &[&str]) -> Vec<std::time::SystemTime> {
    files
        .iter()
        .map(|f| std::fs::metadata(dir.join(f)).unwrap().modified().unwrap())
        .collect()
}

fn touch_later(file: &Path) {
    // Later than anything written so far, whatever the clock's resolution.
    let later = std::time::SystemTime::now() + std::time::Duration::from_secs(5);
    std::fs::File::options()
        .write(true)
        .open(file)
        .unwrap()
        .set_modified(later)
        .unwrap();
}

/// Two assets with their own buffers, built by `build` in `dir`; touching
/// one `.bin` must remake its output only.
fn rebuilds_only_what_changed(dir: &Path, build: &dyn Fn() -> Output) {
    let samples = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples");
    std::fs::create_dir(dir.join("assets")).unwrap();
    for name in ["one", "two"] {
        std::fs::copy(samples.join("sign-flips.bin"), dir.join(format!("assets/{name}.bin"))).unwrap();
        let mut doc: Value = serde_json::from_slice(&std::fs::read(samples.join("sign-flips.gltf")).unwrap()).unwrap();
        doc["buffers"][0]["uri"] = Value::String(format!("{name}.bin"));
        std::fs::write(
            dir.join(format!("assets/{name}.gltf")),
            serde_json::to_vec(&doc).unwrap(),
        )
        .unwrap();
    }
    let first = build();
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    let outputs = ["dense/one.glb", "dense/two.glb"];
    let before = mtimes(dir, &outputs);
    std::thread::sleep(std::time::Duration::from_millis(20));
    let idle = build();
    assert!(idle.status.success());
    assert_eq!(mtimes(dir, &outputs), before, "nothing changed, nothing rebuilt");
    touch_later(&dir.join("assets/two.bin"));
    let second = build();
    assert!(second.status.success(), "{}", String::from_utf8_lossy(&second.stderr));
    let after = mtimes(dir, &outputs);
    assert_eq!(after[0], before[0], "one.glb was rebuilt");
    assert_ne!(after[1], before[1], "two.glb was not rebuilt");
}

#[test]
fn make_rebuilds_only_the_output_of_a_touched_buffer() {
    let Some(make) = tool("make") else { return };
    let work = tempfile::tempdir().unwrap();
    let makefile = format!(
        "ASSETS := $(wildcard assets/*.gltf)\n\
         OUT := $(patsubst assets/%.gltf,dense/%.glb,$(ASSETS))\n\
         all: $(OUT)\n\
         dense/%.glb: assets/%.gltf\n\
         \tmkdir -p dense\n\
         \t{} resample $< -o $@ --depfile $@.d -q\n\
         -include $(OUT:=.d)\n",
        env!("CARGO_BIN_EXE_keyslerp")
    );
    std::fs::write(work.path().join("Makefile"), makefile).unwrap();
    rebuilds_only_what_changed(work.path(), &|| {
        std::process::Command::new(&make)
            .arg("-s")
            .current_dir(work.path())
            .output()
            .unwrap()
    });
}

#[test]
fn ninja_rebuilds_only_the_output_of_a_touched_buffer() {
    let Some(ninja) = tool("ninja") else { return };
    let work = tempfile::tempdir().unwrap();
    let build = format!(
        "rule resample\n  command = {} resample $in -o $out --depfile $out.d -q\n  depfile = $out.d\n  deps = gcc\n\
         build dense/one.glb: resample assets/one.gltf\n\
         build dense/two.glb: resample assets/two.gltf\n",
        env!("CARGO_BIN_EXE_keyslerp")
    );
    std::fs::write(work.path().join("build.ninja"), build).unwrap();
    std::fs::create_dir(work.path().join("dense")).unwrap();
    rebuilds_only_what_changed(work.path(), &|| {
        std::process::Command::new(&ninja)
            .arg("-v")
            .current_dir(work.path())
            .output()
            .unwrap()
    });
}

/// A tiny asset whose one rotation channel lasts `seconds`: at a high rate
/// its output takes a while to write.
fn long_clip(dir: &Path, seconds: f32) -> PathBuf {
    let mut bin = Vec::new();
    for t in [0.0f32, seconds] {
        bin.extend(t.to_le_bytes());
    }
    let h = std::f32::consts::FRAC_1_SQRT_2;
    for q in [[0.0f32, 0.0, 0.0, 1.0], [0.0, h, 0.0, h]] {
        bin.extend(q.iter().flat_map(|c| c.to_le_bytes()));
    }
    std::fs::write(dir.join("long.bin"), &bin).unwrap();
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "nodes": [{"name": "spinner"}],
        "buffers": [{"uri": "long.bin", "byteLength": bin.len()}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 8}, {"buffer": 0, "byteOffset": 8, "byteLength": 32}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0.0], "max": [seconds]},
            {"bufferView": 1, "componentType": 5126, "count": 2, "type": "VEC4"}
        ],
        "animations": [{"samplers": [{"input": 0, "output": 1}], "channels": [{"sampler": 0, "target": {"node": 0, "path": "rotation"}}]}]
    });
    let file = dir.join("long.gltf");
    std::fs::write(&file, serde_json::to_vec(&doc).unwrap()).unwrap();
    file
}

#[test]
#[cfg(unix)]
fn an_interrupted_run_leaves_nothing_behind() {
    let work = tempfile::tempdir().unwrap();
    let input = long_clip(work.path(), 1000.0);
    for signal in ["INT", "TERM"] {
        let out = work.path().join("out");
        std::fs::create_dir(&out).unwrap();
        // 10 M frames: 160 MB of rotations, a few tenths of a second of writing.
        let mut child = keyslerp()
            .args([
                "resample",
                input.to_str().unwrap(),
                "-o",
                out.join("long.glb").to_str().unwrap(),
                "--fps",
                "10000",
            ])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let temporary = |dir: &Path| {
            std::fs::read_dir(dir)
                .unwrap()
                .any(|e| e.unwrap().file_name().to_string_lossy().ends_with(".tmp"))
        };
        let start = std::time::Instant::now();
        while !temporary(&out) {
            assert!(start.elapsed().as_secs() < 60, "no temporary file appeared");
            assert!(
                child.try_wait().unwrap().is_none(),
                "finished before it could be interrupted"
            );
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        let killed = std::process::Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let done = child.wait_with_output().unwrap();
        assert_eq!(
            done.status.code(),
            Some(130),
            "SIG{signal}: {}",
            String::from_utf8_lossy(&done.stderr)
        );
        assert_eq!(String::from_utf8(done.stderr).unwrap(), "keyslerp: interrupted\n");
        let left: Vec<_> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert!(left.is_empty(), "SIG{signal} left {left:?}");
        std::fs::remove_dir(&out).unwrap();
    }
}

/// Runs `args` under a pseudo-terminal, as a user at a terminal would, and
/// returns what it printed there.
#[cfg(unix)]
fn at_a_terminal(args: &[&str], cwd: &Path) -> String {
    let script = r#"
import os, pty, sys
pid, fd = pty.fork()
if pid == 0:
    os.environ.pop("CI", None)
    os.execv(sys.argv[1], sys.argv[1:])
out = b""
while True:
    try:
        chunk = os.read(fd, 65536)
    except OSError:
        break
    if not chunk:
        break
    out += chunk
os.waitpid(pid, 0)
sys.stdout.buffer.write(out)
"#;
    let out = std::process::Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(env!("CARGO_BIN_EXE_keyslerp"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
#[cfg(unix)]
fn a_terminal_sees_a_progress_bar_and_a_pipe_does_not() {
    let work = tempfile::tempdir().unwrap();
    let lib = work.path().join("lib");
    std::fs::create_dir(&lib).unwrap();
    // Slow enough files that the bar is drawn while they are made.
    for i in 0..3 {
        let dir = lib.join(format!("clip{i}"));
        std::fs::create_dir(&dir).unwrap();
        long_clip(&dir, 200.0);
    }
    let args = ["resample", "lib", "-o", "out", "-j", "1", "--fps", "2000"];
    let terminal = at_a_terminal(&args, work.path());
    assert!(terminal.contains("/3 files"), "{terminal:?}");
    assert!(terminal.contains("lib/clip"), "the file being worked on: {terminal:?}");
    assert!(
        terminal.contains("keyslerp: resampled 3 file(s), 0 failed"),
        "{terminal:?}"
    );
    std::fs::remove_dir_all(work.path().join("out")).unwrap();
    // Through a pipe (and with CI unset, so only the pipe decides): lines only.
    let piped = keyslerp()
        .args(args)
        .env_remove("CI")
        .current_dir(work.path())
        .output()
        .unwrap();
    assert!(piped.status.success());
    let text = String::from_utf8(piped.stderr).unwrap();
    assert!(
        !text.contains("files,") && !text.contains('\r') && !text.contains('\u{1b}'),
        "{text:?}"
    );
    assert_eq!(text.lines().count(), 4, "{text}");
}
