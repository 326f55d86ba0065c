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

mod read;
mod write;

pub use read::{AccessorData, Asset, ComponentType, MAX_UNBACKED_ELEMENTS};
pub use write::{OutputFormat, Resampled};

use serde_json::{Map, Value};

use crate::error::{Error, ErrorKind, Result};
use crate::resample::{FrameRate, frame_count_bound, time_grid};
use crate::track::{
    Interpolation, Property, RotationReport, Space, Track, TrackError, make_sign_continuous, validate_times,
};
use read::{array, opt_index};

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

/// One sampler's fate.
enum Plan {
    Keep,
    Resample { property: Property, track: Track },
}

/// How the channels of an animation use one sampler.
#[derive(Clone, Copy, PartialEq)]
enum Usage {
    Unused,
    Node(Property),
    Other,
}

/// Resamples every animation of `asset` at `options.rate`.
pub fn resample(asset: &Asset, options: &ResampleOptions) -> Result<Resampled> {
    let root = &asset.root;
    reject_unsupported(root)?;
    let animations = array(root, "animations")?;
    let node_count = array(root, "nodes")?.len();

    let mut builder = write::Builder::new(asset);
    let mut summaries = Vec::with_capacity(animations.len());
    let mut total_scalars = 0.0;
    let mut frames_f64: Vec<f64> = Vec::new();
    let mut values: Vec<f64> = Vec::new();

    for (a, anim) in animations.iter().enumerate() {
        let apath = format!("animations[{a}]");
        let samplers = member_array(anim, "samplers", &apath)?;
        let channels = member_array(anim, "channels", &apath)?;
        let usage = sampler_usage(samplers.len(), channels, &apath, node_count)?;
        let mut summary = AnimationSummary::default();

        // Read and validate every sampler; build tracks for the ones to resample.
        let mut plans = Vec::with_capacity(samplers.len());
        let mut span: Option<(f64, f64)> = None;
        for (s, sampler) in samplers.iter().enumerate() {
            let spath = format!("{apath}.samplers[{s}]");
            let interp = interpolation(sampler, &spath)?;
            let input = required_index(sampler, "input", &spath)?;
            let ipath = format!("{spath}.input");
            let times = asset.read_accessor(input, &ipath)?;
            if times.component_type != ComponentType::F32 || times.components != 1 {
                return Err(Error::invalid(
                    &ipath,
                    format!("accessors[{input}] must be a FLOAT SCALAR accessor of key times"),
                ));
            }
            let times = times.values;
            validate_times(&times).map_err(|e| track_error(e, &spath))?;
            let (first, last) = (times[0], times[times.len() - 1]);
            span = Some(span.map_or((first, last), |(lo, hi)| (lo.min(first), hi.max(last))));
            let plan = match usage[s] {
                Usage::Node(property) if interp != Interpolation::Step => {
                    let track = read_track(asset, anim, s, &spath, property, interp, times)?;
                    Plan::Resample { property, track }
                }
                _ => Plan::Keep,
            };
            plans.push(plan);
        }

        for (c, channel) in channels.iter().enumerate() {
            match plans[channel_sampler(channel, &apath, c)?] {
                Plan::Resample { .. } => summary.resampled_channels += 1,
                Plan::Keep => summary.kept_channels += 1,
            }
        }
        let resampled: Vec<usize> = (0..plans.len())
            .filter(|&s| matches!(plans[s], Plan::Resample { .. }))
            .collect();
        if let (Some((t0, t1)), false) = (span, resampled.is_empty()) {
            let widths: usize = resampled
                .iter()
                .map(|&s| match &plans[s] {
                    Plan::Resample { track, .. } => track.width(),
                    Plan::Keep => 0,
                })
                .sum();
            total_scalars += frame_count_bound(t0, t1, options.rate) * (widths + 1) as f64;
            if total_scalars > MAX_OUTPUT_SCALARS {
                return Err(Error::new(ErrorKind::Usage(format!(
                    "resampling at {} fps would write over {MAX_OUTPUT_SCALARS} values (clip {t0} s to {t1} s); use a lower --fps",
                    options.rate
                )))
                .at(&apath));
            }
            let grid = time_grid(t0, t1, options.rate);
            frames_f64.clear();
            frames_f64.extend(grid.iter().map(|&t| t as f64));
            let time_accessor = builder.push_times(&grid);
            summary.frames = grid.len();
            for &s in &resampled {
                let Plan::Resample { property, track } = &plans[s] else {
                    continue;
                };
                values.clear();
                let report = track
                    .sample_into(&frames_f64, options.space, &mut values)
                    .map_err(|e| match e {
                        e @ TrackError::NoMinkowskiPath { .. } => channel_error(root, anim, &apath, s, e),
                        e => track_error(e, &format!("{apath}.samplers[{s}]")),
                    })?;
                summary.rotation.add(&report);
                if *property == Property::Rotation {
                    summary.sign_flips_repaired += make_sign_continuous(&mut values);
                }
                let output = builder.push_values(*property, track.width(), &values);
                builder.replace_sampler(a, s, time_accessor, output);
            }
        }
        summaries.push(summary);
    }
    builder.finish(summaries)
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

fn member_array<'a>(obj: &'a Value, key: &str, path: &str) -> Result<&'a [Value]> {
    match obj.get(key) {
        None => Ok(&[]),
        Some(Value::Array(a)) => Ok(a),
        Some(_) => Err(Error::invalid(format!("{path}.{key}"), "must be an array")),
    }
}

fn required_index(obj: &Value, key: &str, path: &str) -> Result<usize> {
    opt_index(obj, key, path)?.ok_or_else(|| Error::invalid(format!("{path}.{key}"), "missing"))
}

fn channel_sampler(channel: &Value, apath: &str, c: usize) -> Result<usize> {
    required_index(channel, "sampler", &format!("{apath}.channels[{c}]"))
}

fn interpolation(sampler: &Value, spath: &str) -> Result<Interpolation> {
    match sampler.get("interpolation") {
        None => Ok(Interpolation::Linear),
        Some(Value::String(s)) => match s.as_str() {
            "LINEAR" => Ok(Interpolation::Linear),
            "STEP" => Ok(Interpolation::Step),
            "CUBICSPLINE" => Ok(Interpolation::CubicSpline),
            other => Err(Error::invalid(
                format!("{spath}.interpolation"),
                format!("unknown interpolation {other:?}"),
            )),
        },
        Some(_) => Err(Error::invalid(format!("{spath}.interpolation"), "must be a string")),
    }
}

/// Which node property (if any) each sampler drives, checking every
/// channel's sampler and node indices.
fn sampler_usage(samplers: usize, channels: &[Value], apath: &str, nodes: usize) -> Result<Vec<Usage>> {
    let mut usage = vec![Usage::Unused; samplers];
    for (c, channel) in channels.iter().enumerate() {
        let cpath = format!("{apath}.channels[{c}]");
        let s = channel_sampler(channel, apath, c)?;
        if s >= samplers {
            return Err(Error::invalid(
                format!("{cpath}.sampler"),
                format!("index {s} out of range ({samplers} samplers)"),
            ));
        }
        let target = channel
            .get("target")
            .ok_or_else(|| Error::invalid(format!("{cpath}.target"), "missing"))?;
        let node = opt_index(target, "node", &format!("{cpath}.target"))?;
        if let Some(n) = node
            && n >= nodes
        {
            return Err(Error::invalid(
                format!("{cpath}.target.node"),
                format!("index {n} out of range ({nodes} nodes)"),
            ));
        }
        let property = match (node, target.get("path").and_then(Value::as_str)) {
            (Some(_), Some("translation")) => Some(Property::Translation),
            (Some(_), Some("rotation")) => Some(Property::Rotation),
            (Some(_), Some("scale")) => Some(Property::Scale),
            (Some(_), Some("weights")) => Some(Property::Weights),
            _ => None,
        };
        usage[s] = match (usage[s], property) {
            (Usage::Unused, Some(p)) => Usage::Node(p),
            (Usage::Node(q), Some(p)) if p == q => Usage::Node(p),
            _ => Usage::Other,
        };
    }
    Ok(usage)
}

#[allow(clippy::too_many_arguments)]
fn read_track(
    asset: &Asset,
    anim: &Value,
    s: usize,
    spath: &str,
    property: Property,
    interp: Interpolation,
    times: Vec<f64>,
) -> Result<Track> {
    let output = required_index(&anim["samplers"][s], "output", spath)?;
    let opath = format!("{spath}.output");
    let data = asset.read_accessor(output, &opath)?;
    let (want_type, want) = match property {
        Property::Translation | Property::Scale => ("VEC3", 3),
        Property::Rotation => ("VEC4", 4),
        Property::Weights => ("SCALAR", 1),
    };
    if data.components != want {
        return Err(Error::invalid(
            &opath,
            format!("accessors[{output}] must be of type {want_type} for {property:?} channels"),
        ));
    }
    let per_key = if interp == Interpolation::CubicSpline { 3 } else { 1 };
    let keys = times.len();
    let width = match property {
        Property::Weights => {
            if data.count % (keys * per_key) != 0 {
                return Err(Error::invalid(
                    &opath,
                    format!(
                        "accessors[{output}] has {} values, not a multiple of {} keys × {per_key}",
                        data.count, keys
                    ),
                ));
            }
            let targets = data.count / (keys * per_key);
            check_morph_targets(&asset.root, anim, s, targets, &opath)?;
            targets
        }
        _ => {
            if data.count != keys * per_key {
                return Err(Error::invalid(
                    &opath,
                    format!(
                        "accessors[{output}] has {} elements but the sampler has {keys} keys; expected {}",
                        data.count,
                        keys * per_key
                    ),
                ));
            }
            want
        }
    };
    Track::new(property, interp, width, times, data.values).map_err(|e| track_error(e, spath))
}

/// For weights: the number of values per key must match the morph target
/// count of the animated node's mesh, when it has one.
fn check_morph_targets(
    root: &Map<String, Value>,
    anim: &Value,
    sampler: usize,
    targets: usize,
    opath: &str,
) -> Result<()> {
    let nodes = root.get("nodes").and_then(Value::as_array);
    let meshes = root.get("meshes").and_then(Value::as_array);
    let channels = anim
        .get("channels")
        .and_then(Value::as_array)
        .map(Vec::as_slice)
        .unwrap_or(&[]);
    for channel in channels
        .iter()
        .filter(|c| c.get("sampler").and_then(Value::as_u64) == Some(sampler as u64))
    {
        let mesh_targets = channel
            .pointer("/target/node")
            .and_then(Value::as_u64)
            .and_then(|n| nodes?.get(n as usize)?.get("mesh")?.as_u64())
            .and_then(|m| {
                meshes?
                    .get(m as usize)?
                    .pointer("/primitives/0/targets")?
                    .as_array()
                    .map(Vec::len)
            });
        if let Some(n) = mesh_targets
            && n != targets
        {
            return Err(Error::invalid(
                opath,
                format!("{targets} weights per key but the node's mesh has {n} morph targets"),
            ));
        }
    }
    Ok(())
}

/// A track error about a channel: placed at the first channel that uses
/// sampler `s`, naming its node.
fn channel_error(root: &Map<String, Value>, anim: &Value, apath: &str, s: usize, e: TrackError) -> Error {
    let channels = anim
        .get("channels")
        .and_then(Value::as_array)
        .map(Vec::as_slice)
        .unwrap_or(&[]);
    let Some((c, channel)) = channels
        .iter()
        .enumerate()
        .find(|(_, ch)| ch.get("sampler").and_then(Value::as_u64) == Some(s as u64))
    else {
        return track_error(e, &format!("{apath}.samplers[{s}]"));
    };
    let node = channel.pointer("/target/node").and_then(Value::as_u64).unwrap_or(0);
    let name = root
        .get("nodes")
        .and_then(|n| n.get(node as usize))
        .and_then(|n| n.get("name"))
        .and_then(Value::as_str);
    let name = name.map(|n| format!(" {n:?}")).unwrap_or_default();
    let anim_name = anim
        .get("name")
        .and_then(Value::as_str)
        .map(|n| format!(", animation {n:?}"))
        .unwrap_or_default();
    let context = format!("node {node}{name}{anim_name}, sampler {s}");
    Error::new(ErrorKind::Channel {
        context,
        source: Box::new(e),
    })
    .at(format!("{apath}.channels[{c}]"))
}

/// Places a track error at the sampler member it concerns.
fn track_error(e: TrackError, spath: &str) -> Error {
    let member = match e {
        TrackError::Empty | TrackError::NonFiniteTime { .. } | TrackError::NotIncreasing { .. } => ".input",
        _ => ".output",
    };
    Error::new(ErrorKind::Track(Box::new(e))).at(format!("{spath}{member}"))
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
