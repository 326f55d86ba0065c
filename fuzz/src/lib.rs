//! What the fuzz targets do with an input, shared with the replay test on
//! stable (`tests/fuzz_regressions.rs` includes this file).
//!
//! [`exercise`] runs the checked model and the three commands in the
//! library under several options and asserts what must hold for any input:
//! no panic, `resample` fails exactly when `check` has an error finding
//! (other than its own speed limit) and exactly when `report` fails, with
//! the same message, and a written output reads back as an asset with no
//! problem.

use std::path::Path;

use base64::Engine as _;
use keyslerp::check::{CheckOptions, Code, Severity, check_asset};
use keyslerp::report::{ReportOptions, report};
use keyslerp::{Asset, Hemisphere, MinkowskiOptions, Model, OnInvalid, ResampleOptions, Space};
use serde_json::{Value, json};

/// Above this many frames over all animations, the commands are not run:
/// the model is, but evaluating such clips is what the benchmarks measure,
/// not what fuzzing looks for.
pub const MAX_FUZZ_FRAMES: usize = 1 << 18;

/// The options every input is checked under.
pub fn option_sets() -> Vec<ResampleOptions> {
    let minkowski = |on_invalid, hemisphere| {
        Space::Minkowski(MinkowskiOptions {
            on_invalid,
            hemisphere,
            ..MinkowskiOptions::default()
        })
    };
    vec![
        ResampleOptions::default(),
        ResampleOptions {
            rate: "30000/1001".parse().expect("a valid rate"),
            space: minkowski(OnInvalid::Error, Hemisphere::Euclidean),
            decode_meshopt: false,
            ..ResampleOptions::default()
        },
        ResampleOptions {
            rate: "24".parse().expect("a valid rate"),
            space: minkowski(OnInvalid::Euclidean, Hemisphere::Lorentz),
            decode_meshopt: true,
            key_times: keyslerp::resample::KeyTimes::FramesAndKeys,
            reduce: Some(keyslerp::reduce::Reduction::default()),
        },
    ]
}

/// Parses `bytes` as an asset (embedded buffers only) and exercises it.
pub fn exercise_bytes(bytes: &[u8]) {
    if let Ok(asset) = Asset::from_slice(bytes, None) {
        exercise(&asset);
    }
}

/// Runs the model and the three commands on `asset`; panics when they
/// disagree or an output does not read back.
pub fn exercise(asset: &Asset) {
    for options in option_sets() {
        // Frames are counted by a model that does not reduce: a reduction,
        // which the model makes, costs O(n log n) in the frames.
        let unreduced = Model::new(
            asset,
            &ResampleOptions {
                reduce: None,
                ..options
            },
        );
        let frames: usize = (0..unreduced.animations().len())
            .filter_map(|a| unreduced.frames(a))
            .map(|f| f.times.len())
            .sum();
        if frames > MAX_FUZZ_FRAMES {
            continue;
        }
        let model = Model::new(asset, &options);
        let resampled = keyslerp::gltf_io::resample_model(&model);
        let check = CheckOptions {
            resample: options,
            max_deg_per_s: Some(720.0),
        };
        let findings = check_asset(asset, &check);
        let errors: Vec<_> = findings
            .iter()
            .filter(|f| f.severity == Severity::Error && f.code != Code::OverSpeed)
            .collect();
        let reported = report(
            asset,
            &ReportOptions {
                resample: options,
                compare: true,
            },
        );
        match (&resampled, &reported) {
            (Ok(_), Ok(_)) => assert!(errors.is_empty(), "resample succeeds but check finds {errors:?}"),
            (Err(r), Err(p)) => {
                assert_eq!(r.to_string(), p.to_string(), "report and resample refuse differently");
                let path = r.pointer.as_ref().map(ToString::to_string).unwrap_or_default();
                assert!(
                    errors
                        .iter()
                        .any(|f| f.pointer.to_string() == path && f.message == r.message()),
                    "resample's error {r} is none of check's {errors:?}"
                );
            }
            (r, p) => panic!("resample {:?} but report {:?}", r.as_ref().err(), p.as_ref().err()),
        }
        if let Ok(whole) = &reported {
            // Made as summaries, without the frames' profiles: the same text.
            let options = ReportOptions {
                resample: options,
                compare: true,
            };
            let summary = keyslerp::report::summary(asset, &options).expect("what report makes, summary makes");
            assert_eq!(
                keyslerp::report::to_text("fuzz", &summary),
                keyslerp::report::to_text("fuzz", whole),
                "the summaries' text differs from the whole report's"
            );
        }
        if let Ok(out) = resampled {
            // Written while evaluated, as the command line writes it: the
            // same bytes and summaries (image URIs resolve from the same
            // folder).
            let dir = std::env::temp_dir();
            let glb = out.to_glb(&dir).expect("a resampled asset writes as GLB");
            let path = dir.join(scratch_name());
            let summaries = keyslerp::write_resampled(&model, &path);
            let written = std::fs::read(&path);
            let _ = std::fs::remove_file(&path);
            let summaries = summaries.expect("what resample_model makes, write_resampled writes");
            assert_eq!(summaries, out.summaries(), "write_resampled sums other summaries");
            assert!(written.expect("written") == glb, "write_resampled writes other bytes");
            let again = Asset::from_slice(&glb, None).expect("the output reads back");
            if options.space == Space::Euclidean {
                let problems = Model::new(&again, &options).problems().to_vec();
                assert!(problems.is_empty(), "the output has problems: {problems:?}");
            }
        }
    }
}

/// A file name in the temporary folder for one output, unique in this
/// process.
fn scratch_name() -> String {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    format!("keyslerp-fuzz-{}-{n}.glb", std::process::id())
}

/// An asset taken apart, to be mutated.
#[derive(Debug, Clone)]
pub struct Parts {
    /// The JSON document.
    pub json: Value,
    /// The bytes of each buffer.
    pub buffers: Vec<Vec<u8>>,
}

impl Parts {
    /// Takes an asset apart.
    pub fn of(asset: &Asset) -> Parts {
        Parts {
            json: Value::Object(asset.json().clone()),
            buffers: asset.buffers().map(<[u8]>::to_vec).collect(),
        }
    }

    /// A self-contained `.gltf`: every buffer as a `data:` URI.
    pub fn to_gltf(&self) -> Vec<u8> {
        let mut json = self.json.clone();
        if let Some(buffers) = json.get_mut("buffers").and_then(Value::as_array_mut) {
            for (b, data) in buffers.iter_mut().zip(&self.buffers) {
                if let Some(b) = b.as_object_mut() {
                    let uri = base64::engine::general_purpose::STANDARD.encode(data);
                    b.insert(
                        "uri".into(),
                        json!(format!("data:application/octet-stream;base64,{uri}")),
                    );
                }
            }
        }
        serde_json::to_vec(&json).unwrap_or_default()
    }
}

/// The samples and every shared asset, from `KEYSLERP_FUZZ_ASSETS`
/// (folders separated by `:`), in name order.
pub fn load_seeds() -> Vec<Parts> {
    let dirs = std::env::var("KEYSLERP_FUZZ_ASSETS").unwrap_or_else(|_| "../samples:../../shared/assets".into());
    let mut files = Vec::new();
    for dir in dirs.split(':') {
        collect(Path::new(dir), &mut files);
    }
    files.sort();
    let seeds: Vec<Parts> = files
        .iter()
        .filter_map(|f| Asset::open(f).ok())
        .map(|a| Parts::of(&a))
        .collect();
    assert!(!seeds.is_empty(), "no seed assets found in {dirs}");
    seeds
}

fn collect(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            collect(&p, out);
        } else if p.extension().is_some_and(|x| x == "gltf" || x == "glb") {
            out.push(p);
        }
    }
}

/// Reads the fuzz input a byte at a time (zeros when it runs out).
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn byte(&mut self) -> u8 {
        let (&b, rest) = self.0.split_first().unwrap_or((&0, &[]));
        self.0 = rest;
        b
    }

    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            return 0;
        }
        let v = u32::from_le_bytes([self.byte(), self.byte(), self.byte(), self.byte()]);
        v as usize % n
    }

    fn done(&self) -> bool {
        self.0.is_empty()
    }
}

/// JSON values mutations put in.
fn palette(k: usize) -> Value {
    match k % 14 {
        0 => json!(0),
        1 => json!(1),
        2 => json!(-1),
        3 => json!(9999),
        4 => json!(4294967296u64),
        5 => json!(1e38),
        6 => json!("x"),
        7 => Value::Null,
        8 => json!([]),
        9 => json!({}),
        10 => json!(true),
        11 => json!("CUBICSPLINE"),
        12 => json!("STEP"),
        _ => json!(16777216),
    }
}

/// A JSON pointer to a node chosen by the input: descend while the input says so.
fn pick(v: &Value, input: &mut Bytes) -> String {
    let mut at = String::new();
    let mut node = v;
    for _ in 0..8 {
        let next = match node {
            Value::Array(a) if !a.is_empty() && !input.byte().is_multiple_of(4) => {
                let i = input.below(a.len());
                Some((i.to_string(), &a[i]))
            }
            Value::Object(o) if !o.is_empty() && !input.byte().is_multiple_of(4) => {
                let i = input.below(o.len());
                o.iter()
                    .nth(i)
                    .map(|(k, v)| (k.replace('~', "~0").replace('/', "~1"), v))
            }
            _ => None,
        };
        let Some((step, child)) = next else { break };
        at.push('/');
        at.push_str(&step);
        node = child;
    }
    at
}

/// One of `seeds`, mutated as `data` says, as a self-contained `.gltf`.
pub fn mutate(seeds: &[Parts], data: &[u8]) -> Option<Vec<u8>> {
    let mut input = Bytes(data);
    let mut p = seeds.get(input.below(seeds.len()))?.clone();
    for _ in 0..16 {
        if input.done() {
            break;
        }
        match input.byte() % 8 {
            0 => {
                let at = pick(&p.json, &mut input);
                let value = palette(input.byte() as usize);
                if let Some(v) = p.json.pointer_mut(&at) {
                    *v = value;
                }
            }
            1 => {
                let at = pick(&p.json, &mut input);
                if let Some((parent, key)) = at.rsplit_once('/')
                    && let Some(Value::Object(o)) = p.json.pointer_mut(parent)
                {
                    o.shift_remove(&key.replace("~1", "/").replace("~0", "~"));
                }
            }
            2 => {
                let from = pick(&p.json, &mut input);
                let to = pick(&p.json, &mut input);
                if let Some(v) = p.json.pointer(&from).cloned()
                    && let Some(t) = p.json.pointer_mut(&to)
                {
                    *t = v;
                }
            }
            3 | 4 => {
                let b = input.below(p.buffers.len());
                let Some(buf) = p.buffers.get_mut(b).filter(|b| b.len() >= 4) else {
                    continue;
                };
                let at = input.below(buf.len() / 4) * 4;
                let v: f32 = match input.byte() % 8 {
                    0 => f32::NAN,
                    1 => f32::INFINITY,
                    2 => 0.0,
                    3 => -0.0,
                    4 => 1e38,
                    5 => -1.0,
                    6 => 1e-40,
                    _ => 1e7,
                };
                buf[at..at + 4].copy_from_slice(&v.to_le_bytes());
            }
            5 => {
                let at = pick(&p.json, &mut input);
                if let Some(v) = p.json.pointer_mut(&at)
                    && let Some(n) = v.as_u64()
                {
                    *v = json!(if input.byte().is_multiple_of(2) {
                        n + 1
                    } else {
                        n.saturating_sub(1)
                    });
                }
            }
            6 => {
                let names = [
                    "EXT_meshopt_compression",
                    "KHR_meshopt_compression",
                    "EXT_unknown",
                    "KHR_animation_pointer",
                ];
                let name = names[input.below(names.len())];
                let used = p.json.as_object_mut()?.entry("extensionsUsed").or_insert(json!([]));
                if let Some(a) = used.as_array_mut() {
                    a.push(json!(name));
                }
            }
            _ => {
                let at = pick(&p.json, &mut input);
                if let Some(Value::Array(a)) = p.json.pointer_mut(&at)
                    && a.len() >= 2
                {
                    let i = input.below(a.len());
                    let j = input.below(a.len());
                    a.swap(i, j);
                }
            }
        }
    }
    Some(p.to_gltf())
}
