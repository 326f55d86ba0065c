//! `resample`'s output bytes, exit status and messages for every shared
//! asset and bundled sample, at 30 and 30000/1001 fps, Euclidean and
//! Minkowski (failing and falling back), as `.glb` and `.gltf`, against the
//! SHA-256 list in tests/golden/output-hashes.txt, with three worker
//! threads and with one. Any change to what the tool writes shows up here
//! and must be deliberate: regenerate the list with
//! `KEYSLERP_BLESS=1 cargo test --test output_hashes`.
// The standard library's math is the independent reference in tests.
#![allow(clippy::disallowed_methods)]

mod common;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

const RUNS: &[(&str, &[&str], &str)] = &[
    ("30", &[], "glb"),
    ("30000/1001", &[], "glb"),
    ("30000/1001", &[], "gltf"),
    ("30", &["--space", "minkowski"], "glb"),
    ("30000/1001", &["--space", "minkowski"], "glb"),
    ("30", &["--space", "minkowski", "--on-invalid", "euclidean"], "glb"),
    (
        "30000/1001",
        &["--space", "minkowski", "--on-invalid", "euclidean"],
        "gltf",
    ),
];

fn inputs() -> Vec<(String, PathBuf)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out: Vec<(String, PathBuf)> = common::gltf_files(&root.join("samples"))
        .into_iter()
        .map(|p| (format!("samples/{}", p.file_name().unwrap().to_string_lossy()), p))
        .collect();
    if let Some(dir) = common::shared_assets() {
        for p in common::gltf_files(&dir) {
            let rel = p.strip_prefix(&dir).unwrap().to_string_lossy().replace('\\', "/");
            out.push((format!("shared/{rel}"), p));
        }
    }
    out
}

fn hash_files(files: &[PathBuf]) -> String {
    let mut h = Sha256::new();
    for f in files {
        if let Ok(bytes) = std::fs::read(f) {
            h.update(f.extension().unwrap().to_string_lossy().as_bytes());
            h.update((bytes.len() as u64).to_le_bytes());
            h.update(&bytes);
        }
    }
    let digest = h.finalize();
    digest.iter().fold(String::new(), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}

/// One run's line of the list, with `threads` worker threads.
fn line_for(name: &str, input: &Path, run: &(&str, &[&str], &str), threads: usize, dir: &Path) -> String {
    let (fps, extra, format) = *run;
    let out = dir.join(format!("out.{format}"));
    let bin = dir.join("out.bin");
    let _ = std::fs::remove_file(&out);
    let _ = std::fs::remove_file(&bin);
    let o = common::keyslerp()
        .arg("resample")
        .arg(input)
        .arg("-o")
        .arg(&out)
        .args(["--fps", fps])
        .args(extra)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr)
        .replace(&input.display().to_string(), "INPUT")
        .replace(&out.display().to_string(), "OUTPUT");
    let stderr = stderr.trim_end().replace('\n', " | ");
    let code = o.status.code().unwrap_or(-1);
    let hash = if code == 0 {
        hash_files(&[out, bin])
    } else {
        "-".to_string()
    };
    let space = if extra.is_empty() {
        "euclidean".to_string()
    } else {
        extra.join(" ")
    };
    format!("{name}\t{fps}\t{space}\t{format}\texit {code}\t{hash}\t{stderr}")
}

#[test]
fn output_bytes_and_messages_are_unchanged() {
    // A fixed folder, so relative image URIs in .gltf outputs do not depend
    // on where a temporary folder happens to be.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("output-hashes");
    std::fs::create_dir_all(&dir).unwrap();
    let inputs = inputs();
    let mut lines = Vec::new();
    for (name, input) in &inputs {
        for run in RUNS {
            let line = line_for(name, input, run, 3, &dir);
            // The same bytes whatever the number of threads.
            let one = line_for(name, input, run, 1, &dir);
            assert_eq!(line, one, "3 threads and 1 thread disagree");
            lines.push(line);
        }
    }
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/output-hashes.txt");
    let text = lines.join("\n") + "\n";
    if std::env::var("KEYSLERP_BLESS").is_ok_and(|v| v == "1") {
        std::fs::write(&golden, &text).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&golden).unwrap();
    let want: Vec<&str> = want.lines().collect();
    let shared = common::shared_assets().is_some();
    let mut compared = 0;
    for line in &lines {
        let key: Vec<&str> = line.split('\t').take(4).collect();
        let Some(w) = want.iter().find(|w| w.split('\t').take(4).eq(key.iter().copied())) else {
            panic!("no golden line for {key:?}");
        };
        assert_eq!(line, w, "output changed");
        compared += 1;
    }
    if shared {
        assert_eq!(compared, want.len(), "every golden line was compared");
    }
    let ok = lines.iter().filter(|l| l.contains("\texit 0\t")).count();
    eprintln!(
        "{compared} runs over {} inputs compared ({ok} written, {} refused)",
        inputs.len(),
        compared - ok
    );
    assert!(!shared || ok > 100, "most runs must write an output");
}
