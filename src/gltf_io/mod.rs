//! The glTF layer: reading assets, rewriting their animations, writing them.
//!
//! Only this module knows glTF. [`resample`] turns every node-targeted
//! animation sampler into dense frames on one shared time accessor per
//! animation and leaves the rest of the document as it was:
//!
//! - LINEAR and CUBICSPLINE samplers of translation, rotation, scale and
//!   weights are replaced by LINEAR samplers over the frame grid;
//! - STEP samplers, and samplers of channels that do not target a node
//!   property (for example `KHR_animation_pointer`), are kept as they were,
//!   so every STEP switch happens at its original key time;
//! - accessors and buffer views that only the replaced samplers used are
//!   removed; everything still referenced stays, renumbered;
//! - all buffers are packed into one (the GLB binary chunk, or one `.bin`
//!   file beside a `.gltf`).

mod animations;
mod compression;
mod member;
mod model;
mod pointer;
mod read;
mod refs;
mod world;
mod write;

pub(crate) use animations::channel_error;
pub use animations::{AnimationData, ChannelInfo, SamplerData, SamplerState, TrackSource};
pub use model::{
    AnimationFrames, Exceeded, MAX_OUTPUT_SCALARS, MAX_SEGMENTS_LISTED, Model, Problem, ReducedKeys, more_segments,
};
pub use read::{AccessorData, Asset, ComponentType, DecodeBudget, MAX_UNBACKED_ELEMENTS, ReadRoots};
pub use write::{OutputFormat, Resampled, remove_temporary_files, write_atomically};

use rayon::prelude::*;

use crate::error::Result;
use crate::reduce::Reduction;
use crate::resample::{DenseFloat32, FrameRate, KeyTimes};
use crate::track::{RotationReport, Space};

/// Options for [`resample`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ResampleOptions {
    /// Output frame rate.
    pub rate: FrameRate,
    /// Interpolation space for LINEAR rotation segments.
    pub space: Space,
    /// Write meshopt-compressed buffer views decoded, without
    /// `EXT_meshopt_compression` / `KHR_meshopt_compression` and their
    /// fallback buffer, for tools that have no decoder. By default they are
    /// kept compressed, byte for byte.
    pub decode_meshopt: bool,
    /// The times output keys may have: the frame grid, or the grid and
    /// the input's key times.
    pub key_times: KeyTimes,
    /// Keep only the keys needed to stay within these error bounds, chosen
    /// among the key times [`ResampleOptions::key_times`] allows.
    pub reduce: Option<Reduction>,
}

/// What [`resample`] did, per animation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AnimationSummary {
    /// Number of output frames (0 when nothing was resampled).
    pub frames: usize,
    /// Channels whose samplers were replaced by dense frames.
    pub resampled_channels: usize,
    /// Channels kept as they were (STEP, or not targeting a property that
    /// is resampled).
    pub kept_channels: usize,
    /// `KHR_animation_pointer` channels kept because the extension does not
    /// list what they animate.
    pub unknown_pointers: usize,
    /// Keys the resampled channels would have as dense frames, summed over
    /// the channels.
    pub keys_dense: usize,
    /// Keys written, summed over the channels: `keys_dense` unless the
    /// keys were reduced.
    pub keys_written: usize,
    /// Rotation frames negated to keep consecutive frames in one hemisphere.
    pub sign_flips_repaired: usize,
    /// What happened to LINEAR rotation segments, summed over the channels
    /// (Minkowski space: fallbacks and warnings; the axis is not summed).
    pub rotation: RotationReport,
}

/// Resamples every animation of `asset` at `options.rate`: [`Model::new`]
/// then [`resample_model`].
///
/// Fails with the first of the model's [`Model::problems`]: everything a
/// checker reports as an error (bad references, unsupported extensions,
/// broken accessors, bad keys, absurd output sizes, Minkowski segments with
/// no path under [`crate::OnInvalid::Error`]).
pub fn resample<'a>(asset: &'a Asset, options: &ResampleOptions) -> Result<Resampled<'a>> {
    resample_model(&Model::new(asset, options))
}

/// Evaluates the dense frames of a checked model and assembles the output.
/// Fails with the model's first problem, if it has any.
pub fn resample_model<'a>(model: &Model<'a>) -> Result<Resampled<'a>> {
    let (mut out, later) = plan_output(model)?;
    // The samplers are evaluated in parallel, and their data kept in
    // document order: the output does not depend on the threads.
    let made: Vec<Result<DenseFloat32>> = later.par_iter().map(|l| l.evaluate(model)).collect();
    let mut bytes = Vec::with_capacity(made.len());
    for (l, dense) in later.iter().zip(made) {
        let dense = dense?;
        add_evaluated(&mut out.summaries_mut()[l.summary], &dense);
        bytes.push(Some(dense.bytes));
    }
    out.fill(|key| {
        bytes
            .get_mut(key)
            .and_then(Option::take)
            .ok_or_else(|| later_missing(key))
    })?;
    Ok(out)
}

/// [`resample_model`] and [`Resampled::write`] in one, in less memory: the
/// dense frames of each sampler are evaluated (in parallel, a few samplers
/// ahead) while the file is written, in order, and only those in hand are
/// held. Writes the same bytes; returns what happened to each animation.
/// Fails with the model's first problem before anything is written; on an
/// error nothing is left at `path`.
pub fn write_resampled(model: &Model, path: &std::path::Path) -> Result<Vec<AnimationSummary>> {
    write_resampled_on(model, path, crate::ordered::available_threads())
}

/// [`write_resampled`] evaluating on `threads` threads (at least one), for
/// a caller that writes several outputs at once and shares the cores among
/// them.
pub fn write_resampled_on(model: &Model, path: &std::path::Path, threads: usize) -> Result<Vec<AnimationSummary>> {
    let threads = threads.max(1);
    let (builder, summaries, later) = plan_samplers(model)?;
    let source = model.asset().source().map(std::path::Path::to_path_buf);
    // The samplers are evaluated in the order their data is laid out (the
    // order they were planned in) while the document is finished on this
    // thread, which takes about as long as evaluating a few of them; the
    // writing checks that each piece is the one it asks for.
    crate::ordered::in_order(
        later.len(),
        threads,
        2 * threads,
        |i| (i, later[i].evaluate(model)),
        |next| {
            let out = builder.finish(summaries)?;
            debug_assert!(out.later_keys().into_iter().eq(0..later.len()), "laid out as planned");
            let mut summaries = out.summaries().to_vec();
            let mut made = |key: usize| {
                let l = &later[key];
                // The file asks for the pieces in the order they were made.
                let dense = match next() {
                    Some((made, dense)) if made == key => dense,
                    _ => return Err(later_missing(key)),
                };
                // An error of the evaluation is the input's, not the output's.
                let dense = dense.map_err(|e| match &source {
                    Some(file) => e.in_file(file),
                    None => e,
                })?;
                add_evaluated(&mut summaries[l.summary], &dense);
                Ok(dense.bytes)
            };
            out.write_with(path, &mut made)?;
            Ok(summaries)
        },
    )
}

fn later_missing(key: usize) -> crate::error::Error {
    crate::error::Error::internal(format!("the dense frames of new accessor data {key} were not made"))
}

/// A sampler whose dense frames are made while the output is written.
struct LaterSampler {
    /// Its animation's position in the summaries.
    summary: usize,
    animation: usize,
    sampler: usize,
}

impl LaterSampler {
    fn evaluate(&self, model: &Model) -> Result<DenseFloat32> {
        match model.output_keys(self.animation, self.sampler) {
            Some(Ok((_, dense))) => Ok(dense),
            Some(Err(e)) => Err(e),
            // A sampler is planned only when it is resampled with a grid.
            None => Err(crate::error::Error::internal(format!(
                "sampler {} of animation {} has no dense frames",
                self.sampler, self.animation
            ))),
        }
    }
}

/// Adds what evaluating a sampler reported to its animation's summary: the
/// counts only (the list of segments with no Minkowski path is not kept for
/// every sampler until the output is assembled).
fn add_evaluated(summary: &mut AnimationSummary, dense: &DenseFloat32) {
    summary.rotation.add(&dense.report);
    summary.sign_flips_repaired += dense.sign_flips;
}

/// The output of a checked model, laid out: every new accessor's place and
/// length are known; the dense frames of samplers without a reduction are
/// to be made ([`LaterSampler`], by key), and reduced keys are written as
/// the model holds them. Fails with the model's first problem, if it has
/// any.
fn plan_output<'a>(model: &Model<'a>) -> Result<(Resampled<'a>, Vec<LaterSampler>)> {
    let (builder, summaries, later) = plan_samplers(model)?;
    Ok((builder.finish(summaries)?, later))
}

/// The first part of [`plan_output`]: every resampled sampler's place in
/// the output, before the document is finished.
#[allow(clippy::type_complexity)]
fn plan_samplers<'a>(model: &Model<'a>) -> Result<(write::Builder<'a>, Vec<AnimationSummary>, Vec<LaterSampler>)> {
    model.ensure_ok()?;
    let options = model.options();
    let mut builder = write::Builder::new(model.asset(), options.decode_meshopt, options.reduce.is_some());
    let mut summaries = Vec::with_capacity(model.animations().len());
    let mut later = Vec::new();
    for (a, anim) in model.animations().iter().enumerate() {
        let mut summary = AnimationSummary::default();
        for c in &anim.channels {
            if anim.samplers[c.sampler].resampled().is_some() {
                summary.resampled_channels += 1;
            } else {
                summary.kept_channels += 1;
            }
            summary.unknown_pointers += usize::from(c.unknown_pointer.is_some());
        }
        if let Some(frames) = model.frames(a) {
            summary.frames = frames.times.len();
            // The dense frames of every channel share one time accessor;
            // reduced keys go to a builder that shares equal accessors.
            let mut grid = None;
            for sampler in &anim.samplers {
                let Some(track) = sampler.resampled() else {
                    continue;
                };
                let s = sampler.index;
                summary.keys_dense += frames.times.len();
                let (time_accessor, encoded) = if model.reduced(a, s).is_some() {
                    let Some(keys) = model.output_keys(a, s) else {
                        continue;
                    };
                    let (times, dense) = keys?;
                    add_evaluated(&mut summary, &dense);
                    let times = times.unwrap_or_else(|| frames.times.clone());
                    summary.keys_written += times.len();
                    let encoded = write::Encoded::float32(track.property(), dense.bytes);
                    (builder.push_times(&times), encoded)
                } else {
                    summary.keys_written += frames.times.len();
                    let len = frames.times.len() * track.width() * 4;
                    let key = later.len();
                    later.push(LaterSampler {
                        summary: summaries.len(),
                        animation: a,
                        sampler: s,
                    });
                    let grid = *grid.get_or_insert_with(|| builder.push_times(&frames.times));
                    (grid, write::Encoded::float32_later(track.property(), len, key))
                };
                let output = builder.push(encoded);
                builder.replace_sampler(anim.index, s, time_accessor, output);
            }
        }
        summaries.push(summary);
    }
    Ok((builder, summaries, later))
}

#[cfg(test)]
// The standard library's functions are the independent reference here.
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;
    use crate::code::Code;
    use base64::Engine as _;
    use serde_json::{Value, json};
    use std::path::Path;

    /// An asset from a JSON document and the bytes of its only buffer.
    fn asset(mut doc: Value, bin: &[u8]) -> Asset {
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(bin)
        );
        doc["asset"] = json!({ "version": "2.0" });
        doc["buffers"] = json!([{ "byteLength": bin.len(), "uri": uri }]);
        Asset::from_slice(&serde_json::to_vec(&doc).unwrap(), None).unwrap()
    }

    fn f32_bytes(v: &[f32]) -> Vec<u8> {
        v.iter().flat_map(|x| x.to_le_bytes()).collect()
    }

    /// Resamples and reads the result back: (document, accessor reader).
    fn round_trip(a: &Asset, fps: &str) -> Asset {
        let options = ResampleOptions {
            rate: fps.parse().unwrap(),
            ..Default::default()
        };
        let out = resample(a, &options).unwrap();
        Asset::from_slice(&out.to_glb(Path::new(".")).unwrap(), None).unwrap()
    }

    #[test]
    fn writing_while_evaluating_gives_the_bytes_of_resample_model() {
        // Every bundled sample (rotations, STEP and CUBICSPLINE, kept
        // pointer channels, sparse and quantized accessors), as .glb and as
        // .gltf + .bin, Euclidean and Minkowski, on one thread and on three
        // with a window of six samplers.
        let samples = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples");
        let dir = tempfile::tempdir().unwrap();
        let mink = Space::Minkowski(crate::track::MinkowskiOptions {
            on_invalid: crate::track::OnInvalid::Euclidean,
            ..Default::default()
        });
        let mut checked = 0;
        for name in [
            "sign-flips.gltf",
            "step-and-cubic.glb",
            "pointer-and-extras.gltf",
            "quantized-sparse.glb",
        ] {
            let asset = Asset::open(samples.join(name)).unwrap();
            for space in [Space::Euclidean, mink] {
                let options = ResampleOptions {
                    space,
                    ..Default::default()
                };
                let model = Model::new(&asset, &options);
                let eager = resample_model(&model).unwrap();
                for threads in [1, 3] {
                    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                    for ext in ["glb", "gltf"] {
                        let (a, b) = (dir.path().join(format!("a.{ext}")), dir.path().join(format!("b.{ext}")));
                        for f in [&a, &b, &a.with_extension("bin"), &b.with_extension("bin")] {
                            let _ = std::fs::remove_file(f);
                        }
                        eager.write(&a).unwrap();
                        let summaries = pool.install(|| write_resampled(&model, &b)).unwrap();
                        assert_eq!(summaries, eager.summaries(), "{name}");
                        let read = |p: &Path| std::fs::read(p).unwrap();
                        if ext == "glb" {
                            assert!(read(&a) == read(&b), "{name} {space:?} {threads} threads");
                        } else {
                            let text = |p: &Path, bin: &str| String::from_utf8(read(p)).unwrap().replace(bin, "X.bin");
                            assert_eq!(text(&a, "a.bin"), text(&b, "b.bin"), "{name}");
                            if a.with_extension("bin").exists() {
                                assert!(
                                    read(&a.with_extension("bin")) == read(&b.with_extension("bin")),
                                    "{name}"
                                );
                            }
                        }
                        checked += 1;
                    }
                }
            }
        }
        assert_eq!(checked, 32);
        // Refused before anything is evaluated or written: a missing folder,
        // and the input itself.
        let asset = Asset::open(samples.join("sign-flips.gltf")).unwrap();
        let model = Model::new(&asset, &ResampleOptions::default());
        let missing = dir.path().join("no-such-folder").join("out.glb");
        assert!(write_resampled(&model, &missing).is_err());
        assert!(!missing.parent().unwrap().exists());
        let input = samples.join("sign-flips.gltf");
        let before = std::fs::read(&input).unwrap();
        let e = write_resampled(&model, &input).unwrap_err();
        assert!(e.to_string().contains("refusing to overwrite"), "{e}");
        assert!(std::fs::read(&input).unwrap() == before);
    }

    #[test]
    fn reads_interleaved_views() {
        // One view, stride 24: translation (VEC3) at offset 0, scale at 12.
        let mut bin = f32_bytes(&[0.0, 1.0]);
        for k in 0..2 {
            let k = k as f32;
            bin.extend(f32_bytes(&[k, 2.0 * k, 3.0 * k, 1.0 + k, 1.0, 1.0]));
        }
        let doc = json!({
            "nodes": [{}],
            "bufferViews": [
                { "buffer": 0, "byteLength": 8 },
                { "buffer": 0, "byteOffset": 8, "byteLength": 48, "byteStride": 24 },
            ],
            "accessors": [
                { "bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0.0], "max": [1.0] },
                { "bufferView": 1, "componentType": 5126, "count": 2, "type": "VEC3" },
                { "bufferView": 1, "byteOffset": 12, "componentType": 5126, "count": 2, "type": "VEC3" },
            ],
            "animations": [{
                "samplers": [{ "input": 0, "output": 1 }, { "input": 0, "output": 2 }],
                "channels": [
                    { "sampler": 0, "target": { "node": 0, "path": "translation" } },
                    { "sampler": 1, "target": { "node": 0, "path": "scale" } },
                ],
            }],
        });
        let a = asset(doc, &bin);
        assert_eq!(
            a.read_accessor(1, &"t".into()).unwrap().values,
            vec![0.0, 0.0, 0.0, 1.0, 2.0, 3.0]
        );
        assert_eq!(
            a.read_accessor(2, &"t".into()).unwrap().values,
            vec![1.0, 1.0, 1.0, 2.0, 1.0, 1.0]
        );
        let out = round_trip(&a, "2");
        let s = &out.root["animations"][0]["samplers"];
        let t = out
            .read_accessor(s[0]["output"].as_u64().unwrap() as usize, &"t".into())
            .unwrap()
            .values;
        assert_eq!(t, vec![0.0, 0.0, 0.0, 0.5, 1.0, 1.5, 1.0, 2.0, 3.0]);
        let sc = out
            .read_accessor(s[1]["output"].as_u64().unwrap() as usize, &"s".into())
            .unwrap()
            .values;
        assert_eq!(sc, vec![1.0, 1.0, 1.0, 1.5, 1.0, 1.0, 2.0, 1.0, 1.0]);
        // The interleaved view only the animation used is gone.
        assert_eq!(out.root["bufferViews"].as_array().unwrap().len(), 3);
    }

    #[test]
    fn decodes_normalized_integers_as_the_specification_says() {
        // BYTE rotations: −128 and −127 both decode to −1; UNSIGNED_SHORT weights.
        let mut bin = f32_bytes(&[0.0]);
        bin.extend([0u8, 0, 0x80, 127]); // (0, 0, −1, 1) → normalised (0, 0, −√½, √½)
        bin.extend(65535u16.to_le_bytes());
        bin.extend(32768u16.to_le_bytes());
        let doc = json!({
            "bufferViews": [
                { "buffer": 0, "byteLength": 4 },
                { "buffer": 0, "byteOffset": 4, "byteLength": 4 },
                { "buffer": 0, "byteOffset": 8, "byteLength": 4 },
            ],
            "accessors": [
                { "bufferView": 0, "componentType": 5126, "count": 1, "type": "SCALAR" },
                { "bufferView": 1, "componentType": 5120, "normalized": true, "count": 1, "type": "VEC4" },
                { "bufferView": 2, "componentType": 5123, "normalized": true, "count": 2, "type": "SCALAR" },
            ],
        });
        let a = asset(doc, &bin);
        assert_eq!(
            a.read_accessor(1, &"r".into()).unwrap().values,
            vec![0.0, 0.0, -1.0, 1.0]
        );
        let w = a.read_accessor(2, &"w".into()).unwrap().values;
        assert_eq!(w[0], 1.0);
        assert_eq!(w[1], 32768.0 / 65535.0);
    }

    #[test]
    fn an_accessor_shared_with_a_mesh_stays_and_keeps_its_index() {
        // accessors[1] is both a mesh's POSITION and a translation output.
        let mut bin = f32_bytes(&[0.0, 1.0, 2.0]);
        bin.extend(f32_bytes(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]));
        let doc = json!({
            "nodes": [{ "mesh": 0 }],
            "meshes": [{ "primitives": [{ "attributes": { "POSITION": 1 } }] }],
            "bufferViews": [{ "buffer": 0, "byteLength": 12 }, { "buffer": 0, "byteOffset": 12, "byteLength": 36 }],
            "accessors": [
                { "bufferView": 0, "componentType": 5126, "count": 3, "type": "SCALAR", "min": [0.0], "max": [2.0] },
                { "bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0] },
            ],
            "animations": [{
                "samplers": [{ "input": 0, "output": 1 }],
                "channels": [{ "sampler": 0, "target": { "node": 0, "path": "translation" } }],
            }],
        });
        let a = asset(doc, &bin);
        let out = round_trip(&a, "1");
        assert_eq!(out.root["meshes"][0]["primitives"][0]["attributes"]["POSITION"], 1);
        assert_eq!(
            out.read_accessor(1, &"p".into()).unwrap().values,
            a.read_accessor(1, &"p".into()).unwrap().values
        );
        // The old time accessor was the animation's alone: its slot now holds the new times.
        assert_eq!(out.root["accessors"].as_array().unwrap().len(), 3);
        assert_eq!(out.root["animations"][0]["samplers"][0]["input"], 0);
    }

    /// One LINEAR rotation track of `keys.len()` keys over [0, 1] s.
    fn spinner(edit: impl FnOnce(&mut Value), keys: &[[f32; 4]]) -> Asset {
        let n = keys.len();
        let times: Vec<f32> = (0..n).map(|k| k as f32 / (n - 1) as f32).collect();
        let mut bin = f32_bytes(&times);
        for k in keys {
            bin.extend(f32_bytes(k));
        }
        let mut doc = json!({
            "nodes": [{ "name": "Spinner" }],
            "bufferViews": [{ "buffer": 0, "byteLength": 4 * n }, { "buffer": 0, "byteOffset": 4 * n, "byteLength": 16 * n }],
            "accessors": [
                { "bufferView": 0, "componentType": 5126, "count": n, "type": "SCALAR" },
                { "bufferView": 1, "componentType": 5126, "count": n, "type": "VEC4" },
            ],
            "animations": [{
                "samplers": [{ "input": 0, "output": 1 }],
                "channels": [{ "sampler": 0, "target": { "node": 0, "path": "rotation" } }],
            }],
        });
        edit(&mut doc);
        asset(doc, &bin)
    }

    const TURN: [[f32; 4]; 3] = [
        [0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 0.5, 0.8660254],
        [0.0, 0.0, 0.8660254, 0.5],
    ];

    #[test]
    fn the_model_lists_every_problem_and_resample_refuses_the_first() {
        let mut keys = TURN;
        keys[2][0] = f32::NAN;
        let a = spinner(
            |d| {
                d["meshes"] = json!([{ "primitives": [{ "attributes": { "POSITION": 99 } }] }]);
            },
            &keys,
        );
        let model = Model::new(&a, &ResampleOptions::default());
        let found: Vec<(Code, String)> = model
            .problems()
            .iter()
            .map(|p| (p.code, p.error.pointer.clone().unwrap().to_string()))
            .collect();
        assert_eq!(
            found,
            [
                (
                    Code::InvalidReference,
                    "meshes[0].primitives[0].attributes.POSITION".to_string()
                ),
                (Code::NonFiniteValue, "animations[0].samplers[0].output".to_string()),
            ]
        );
        assert_eq!(model.problems()[1].node_name.as_deref(), Some("Spinner"));
        assert_eq!(model.problems()[1].time, Some(1.0));
        let e = resample(&a, &ResampleOptions::default()).unwrap_err();
        assert_eq!(e.to_string(), model.problems()[0].error.to_string());
    }

    #[test]
    fn the_models_frames_are_those_of_the_grid_and_the_track() {
        let a = spinner(|_| {}, &TURN);
        let options = ResampleOptions {
            rate: "4".parse().unwrap(),
            ..Default::default()
        };
        let model = Model::new(&a, &options);
        assert!(model.problems().is_empty());
        let frames = model.frames(0).unwrap();
        assert_eq!(frames.times, [0.0, 0.25, 0.5, 0.75, 1.0]);
        let track = model.track(0, 0).unwrap().unwrap();
        let dense = model.dense(0, 0, &track).unwrap().unwrap();
        let direct = crate::resample::dense_frames(&track, &frames.seconds, Space::Euclidean).unwrap();
        assert_eq!(dense, direct);
        // A sampler that is not resampled has no dense frames.
        assert!(model.dense(0, 1, &track).is_none());
    }

    #[test]
    fn minkowski_segments_without_a_path_are_problems_only_when_refused() {
        use crate::track::{AxisChoice, MinkowskiOptions, OnInvalid};
        // 0° → 60° → 120° about z: 120° about z lies across the light cone for axis x.
        let space = |on_invalid| {
            Space::Minkowski(MinkowskiOptions {
                axis: AxisChoice::Fixed(crate::Axis::X),
                on_invalid,
                ..Default::default()
            })
        };
        let a = spinner(|_| {}, &TURN);
        let refuse = Model::new(
            &a,
            &ResampleOptions {
                space: space(OnInvalid::Error),
                ..Default::default()
            },
        );
        assert_eq!(refuse.problems().len(), 1);
        assert_eq!(refuse.problems()[0].code, Code::NoMinkowskiPath);
        assert_eq!(refuse.problems()[0].time, Some(0.5));
        let fall_back = Model::new(
            &a,
            &ResampleOptions {
                space: space(OnInvalid::Euclidean),
                ..Default::default()
            },
        );
        assert!(fall_back.problems().is_empty());
        let track = fall_back.track(0, 0).unwrap().unwrap();
        assert_eq!(fall_back.rotation_report(0, 0, &track).unwrap().euclidean_fallbacks, 1);
        // 85° and 95° about z alternate across the light cone of axis x:
        // 14 segments without a path, 10 listed and one that counts the rest.
        let about_z = |deg: f32| {
            let h = deg.to_radians() / 2.0;
            [0.0, 0.0, h.sin(), h.cos()]
        };
        let keys: Vec<[f32; 4]> = (0..15).map(|k| about_z(if k % 2 == 0 { 85.0 } else { 95.0 })).collect();
        let a = spinner(|_| {}, &keys);
        let refuse = Model::new(
            &a,
            &ResampleOptions {
                space: space(OnInvalid::Error),
                ..Default::default()
            },
        );
        let problems = refuse.problems();
        assert_eq!(problems.len(), MAX_SEGMENTS_LISTED + 1);
        assert!(problems.iter().all(|p| p.code == Code::NoMinkowskiPath));
        assert_eq!(
            problems[MAX_SEGMENTS_LISTED].error.message(),
            more_segments(4, "with no Minkowski path")
        );
    }

    #[test]
    fn rejects_sparse_indices_out_of_order() {
        let mut bin = f32_bytes(&[0.0, 1.0]);
        bin.extend([1u8, 0, 0, 0]);
        bin.extend(f32_bytes(&[5.0, 6.0]));
        let doc = json!({
            "bufferViews": [{ "buffer": 0, "byteLength": 8 }, { "buffer": 0, "byteOffset": 8, "byteLength": 4 }, { "buffer": 0, "byteOffset": 12, "byteLength": 8 }],
            "accessors": [{
                "componentType": 5126, "count": 2, "type": "SCALAR",
                "sparse": { "count": 2, "indices": { "bufferView": 1, "componentType": 5121 }, "values": { "bufferView": 2 } },
            }],
        });
        let e = asset(doc, &bin).read_accessor(0, &"x".into()).unwrap_err();
        assert_eq!(e.pointer.unwrap().to_string(), "accessors[0].sparse.indices");
    }
}
