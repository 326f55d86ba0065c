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
mod read;
mod write;

pub use animations::{AnimationData, ChannelInfo, SamplerData, read_animations};
pub use read::{AccessorData, Asset, ComponentType, MAX_UNBACKED_ELEMENTS};
pub use write::{OutputFormat, Resampled};

use serde_json::{Map, Value};

use crate::error::{Error, ErrorKind, Result};
use crate::resample::{FrameRate, dense_frames, frame_count_bound, time_grid};
use crate::track::{RotationReport, Space};
pub(crate) use animations::channel_error;
use read::array;

/// Largest number of output scalars (frames × components, over all channels
/// of the asset) one run may produce: 2²⁸, 1 GiB of float32.
pub const MAX_OUTPUT_SCALARS: f64 = (1u64 << 28) as f64;

/// Options for [`resample`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ResampleOptions {
    /// Output frame rate.
    pub rate: FrameRate,
    /// Interpolation space for LINEAR rotation segments.
    pub space: Space,
}

/// What [`resample`] did, per animation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AnimationSummary {
    /// Number of output frames (0 when nothing was resampled).
    pub frames: usize,
    /// Channels whose samplers were replaced by dense frames.
    pub resampled_channels: usize,
    /// Channels kept as they were (STEP, or not targeting a node property).
    pub kept_channels: usize,
    /// Rotation frames negated to keep consecutive frames in one hemisphere.
    pub sign_flips_repaired: usize,
    /// What happened to LINEAR rotation segments, summed over the channels
    /// (Minkowski space: fallbacks and warnings; the axis is not summed).
    pub rotation: RotationReport,
}

/// Resamples every animation of `asset` at `options.rate`.
///
/// Fails on the first problem with an asset's keys (as a checker would
/// report them), on a Minkowski segment with no path under
/// [`crate::OnInvalid::Error`], and on absurd output sizes.
pub fn resample(asset: &Asset, options: &ResampleOptions) -> Result<Resampled> {
    reject_unsupported(&asset.root)?;
    let animations = read_animations(asset)?;
    if let Some(e) = animations.iter().find_map(AnimationData::first_key_problem) {
        return Err(e);
    }
    check_output_size(&animations, options)?;
    let mut builder = write::Builder::new(asset);
    let mut summaries = Vec::with_capacity(animations.len());
    for anim in &animations {
        let mut summary = AnimationSummary::default();
        for c in &anim.channels {
            if anim.samplers[c.sampler].is_resampled() {
                summary.resampled_channels += 1;
            } else {
                summary.kept_channels += 1;
            }
        }
        let resampled: Vec<&SamplerData> = anim.samplers.iter().filter(|s| s.is_resampled()).collect();
        if resampled.is_empty() {
            summaries.push(summary);
            continue;
        }
        if let Some(frames) = animation_frames(anim, options.rate)? {
            let time_accessor = builder.push_times(&frames.times);
            summary.frames = frames.times.len();
            for sampler in resampled {
                let track = sampler.valid_track().expect("key problems were rejected above");
                let dense = dense_frames(track, &frames.seconds, options.space).map_err(|e| {
                    let info = anim
                        .channel_of(sampler.index)
                        .expect("a resampled sampler has a channel");
                    channel_error(info, e)
                })?;
                summary.rotation.add(&dense.report);
                summary.sign_flips_repaired += dense.sign_flips;
                let output = builder.push_values(track.property(), &dense.values);
                builder.replace_sampler(anim.index, sampler.index, time_accessor, output);
            }
        }
        summaries.push(summary);
    }
    builder.finish(summaries)
}

/// The output frame times of one animation.
#[derive(Debug, Clone, PartialEq)]
pub struct AnimationFrames {
    /// As stored, float32.
    pub times: Vec<f32>,
    /// The same times in f64, as the frames are evaluated.
    pub seconds: Vec<f64>,
}

/// The frame grid of `anim` at `rate` (see [`crate::resample::time_grid`]),
/// over the samplers whose key times are valid; `None` when there are none.
/// Fails for a clip with more than [`crate::resample::MAX_FRAMES`] frames.
pub fn animation_frames(anim: &AnimationData, rate: FrameRate) -> Result<Option<AnimationFrames>> {
    let Some((t0, t1)) = anim.span() else { return Ok(None) };
    let times = time_grid(t0, t1, rate).map_err(|e| Error::new(ErrorKind::Usage(e.to_string())).at(anim.pointer()))?;
    let seconds = times.iter().map(|&t| t as f64).collect();
    Ok(Some(AnimationFrames { times, seconds }))
}

/// Refuses, before any work, outputs over [`MAX_OUTPUT_SCALARS`] values.
fn check_output_size(animations: &[AnimationData], options: &ResampleOptions) -> Result<()> {
    let mut total = 0.0;
    for anim in animations {
        let Some((t0, t1)) = anim.span() else { continue };
        let widths: usize = anim
            .samplers
            .iter()
            .filter(|s| s.is_resampled())
            .filter_map(|s| s.valid_track())
            .map(|t| t.width())
            .sum();
        if widths == 0 {
            continue;
        }
        total += frame_count_bound(t0, t1, options.rate) * (widths + 1) as f64;
        if total.is_nan() || total > MAX_OUTPUT_SCALARS {
            return Err(Error::new(ErrorKind::Usage(format!(
                "resampling at {} fps would write over {MAX_OUTPUT_SCALARS} values, the limit (clip {} s to {} s); use a lower --fps",
                options.rate,
                crate::resample::seconds(t0),
                crate::resample::seconds(t1)
            )))
            .at(anim.pointer()));
        }
    }
    Ok(())
}

fn reject_unsupported(root: &Map<String, Value>) -> Result<()> {
    for (i, ext) in array(root, "extensionsUsed")?.iter().enumerate() {
        if let Some(name @ ("EXT_meshopt_compression" | "KHR_meshopt_compression")) = ext.as_str() {
            return Err(Error::new(ErrorKind::Unsupported(format!(
                "{name} (compressed buffer views would not survive repacking)"
            )))
            .at(format!("extensionsUsed[{i}]")));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use base64::Engine as _;
    use serde_json::json;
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
            a.read_accessor(1, "t").unwrap().values,
            vec![0.0, 0.0, 0.0, 1.0, 2.0, 3.0]
        );
        assert_eq!(
            a.read_accessor(2, "t").unwrap().values,
            vec![1.0, 1.0, 1.0, 2.0, 1.0, 1.0]
        );
        let out = round_trip(&a, "2");
        let s = &out.root["animations"][0]["samplers"];
        let t = out
            .read_accessor(s[0]["output"].as_u64().unwrap() as usize, "t")
            .unwrap()
            .values;
        assert_eq!(t, vec![0.0, 0.0, 0.0, 0.5, 1.0, 1.5, 1.0, 2.0, 3.0]);
        let sc = out
            .read_accessor(s[1]["output"].as_u64().unwrap() as usize, "s")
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
        assert_eq!(a.read_accessor(1, "r").unwrap().values, vec![0.0, 0.0, -1.0, 1.0]);
        let w = a.read_accessor(2, "w").unwrap().values;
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
            out.read_accessor(1, "p").unwrap().values,
            a.read_accessor(1, "p").unwrap().values
        );
        // The old time accessor was the animation's alone: its slot now holds the new times.
        assert_eq!(out.root["accessors"].as_array().unwrap().len(), 3);
        assert_eq!(out.root["animations"][0]["samplers"][0]["input"], 0);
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
        let e = asset(doc, &bin).read_accessor(0, "x").unwrap_err();
        assert_eq!(e.pointer.as_deref(), Some("accessors[0].sparse.indices"));
    }
}
