//! Reading the animations of an asset: channels, samplers and their keys.
//!
//! Structural problems (indices out of range, wrong accessor types, key
//! counts that do not match) are errors. Problems with the key values
//! themselves (non-finite or non-increasing times, non-finite values,
//! zero-length rotations) are kept with the sampler, so a checker can report
//! them as findings and a resampler can refuse them.

use serde_json::{Map, Value};

use super::read::{Asset, ComponentType, array, opt_index};
use crate::error::{Error, ErrorKind, Result};
use crate::track::{Interpolation, Property, Track, TrackError, validate_times};

/// A channel of an animation, with what reports and errors name it by.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelInfo {
    /// Index of the animation.
    pub animation: usize,
    /// The animation's name.
    pub animation_name: Option<String>,
    /// Index of the channel in the animation.
    pub channel: usize,
    /// Index of the sampler it uses.
    pub sampler: usize,
    /// The target node, if the channel has one.
    pub node: Option<usize>,
    /// The node's name.
    pub node_name: Option<String>,
    /// `target.path` as the file states it.
    pub path: String,
    /// The node property driven, for translation, rotation, scale and weights
    /// channels with a node.
    pub property: Option<Property>,
}

impl ChannelInfo {
    /// The JSON path of the channel, `animations[a].channels[c]`.
    pub fn pointer(&self) -> String {
        format!("animations[{}].channels[{}]", self.animation, self.channel)
    }

    /// `node 3 "Arm", animation "Walk", sampler 2`, for messages.
    pub fn describe(&self) -> String {
        let node = match (self.node, &self.node_name) {
            (Some(n), Some(name)) => format!("node {n} {name:?}"),
            (Some(n), None) => format!("node {n}"),
            (None, _) => format!("path {:?}", self.path),
        };
        let anim = self
            .animation_name
            .as_ref()
            .map(|n| format!(", animation {n:?}"))
            .unwrap_or_default();
        format!("{node}{anim}, sampler {}", self.sampler)
    }
}

/// One sampler and its keys.
#[derive(Debug, Clone)]
pub struct SamplerData {
    /// Index of the sampler in its animation.
    pub index: usize,
    /// Its interpolation.
    pub interpolation: Interpolation,
    /// Key times in seconds, as stored.
    pub times: Vec<f64>,
    /// What is wrong with the key times, if anything.
    pub times_problem: Option<TrackError>,
    /// The node property its channels drive, when they all drive the same
    /// one; `None` for unused samplers and pointer or mixed channels.
    pub property: Option<Property>,
    /// The validated track (rotations normalised), for samplers with a
    /// property; `Err` holds what is wrong with the key values.
    pub track: Option<std::result::Result<Track, TrackError>>,
    /// For rotation samplers: the Euclidean length of each key as stored.
    pub rotation_norms: Vec<f64>,
}

impl SamplerData {
    /// The valid track of a sampler that drives a node property.
    pub fn valid_track(&self) -> Option<&Track> {
        match (&self.times_problem, &self.track) {
            (None, Some(Ok(track))) => Some(track),
            _ => None,
        }
    }

    /// Whether resampling replaces this sampler by dense frames.
    pub fn is_resampled(&self) -> bool {
        self.property.is_some() && self.interpolation != Interpolation::Step
    }
}

/// One animation's channels and samplers.
#[derive(Debug, Clone)]
pub struct AnimationData {
    /// Index in the document.
    pub index: usize,
    /// Its name.
    pub name: Option<String>,
    /// Its samplers, in order.
    pub samplers: Vec<SamplerData>,
    /// Its channels, in order.
    pub channels: Vec<ChannelInfo>,
}

impl AnimationData {
    /// JSON path of the animation.
    pub fn pointer(&self) -> String {
        format!("animations[{}]", self.index)
    }

    /// First and last key time over the samplers whose times are valid.
    pub fn span(&self) -> Option<(f64, f64)> {
        self.samplers
            .iter()
            .filter(|s| s.times_problem.is_none() && !s.times.is_empty())
            .map(|s| (s.times[0], s.times[s.times.len() - 1]))
            .reduce(|(a, b), (c, d)| (a.min(c), b.max(d)))
    }

    /// The first problem with any sampler's keys, as an error at its JSON path.
    pub fn first_key_problem(&self) -> Option<Error> {
        self.samplers.iter().find_map(|s| {
            let spath = format!("{}.samplers[{}]", self.pointer(), s.index);
            if let Some(e) = &s.times_problem {
                return Some(track_error(e.clone(), &spath));
            }
            match &s.track {
                Some(Err(e)) => Some(track_error(e.clone(), &spath)),
                _ => None,
            }
        })
    }

    /// The rotation channels whose samplers `resample` replaces by dense
    /// frames and whose keys are valid, with the sampler and its track.
    pub fn resampled_rotations(&self) -> impl Iterator<Item = (&ChannelInfo, &SamplerData, &Track)> {
        self.channels
            .iter()
            .filter(|c| c.property == Some(Property::Rotation))
            .filter_map(|c| {
                let sampler = &self.samplers[c.sampler];
                let track = sampler.valid_track().filter(|_| sampler.is_resampled())?;
                Some((c, sampler, track))
            })
    }

    /// The first channel that uses sampler `s`.
    pub fn channel_of(&self, s: usize) -> Option<&ChannelInfo> {
        self.channels.iter().find(|c| c.sampler == s)
    }
}

/// Reads every animation of `asset`.
pub fn read_animations(asset: &Asset) -> Result<Vec<AnimationData>> {
    let root = &asset.root;
    let animations = array(root, "animations")?;
    let nodes = array(root, "nodes")?;
    let mut out = Vec::with_capacity(animations.len());
    for (a, anim) in animations.iter().enumerate() {
        let apath = format!("animations[{a}]");
        let samplers = member_array(anim, "samplers", &apath)?;
        let channel_values = member_array(anim, "channels", &apath)?;
        let name = anim.get("name").and_then(Value::as_str).map(str::to_string);
        let channels = read_channels(a, &name, channel_values, samplers.len(), nodes, &apath)?;
        let mut data = Vec::with_capacity(samplers.len());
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
            let times_problem = validate_times(&times).err();
            let mut uses = channels.iter().filter(|c| c.sampler == s).map(|c| c.property);
            let property = match uses.next() {
                Some(Some(p)) if uses.all(|q| q == Some(p)) => Some(p),
                _ => None,
            };
            let (track, rotation_norms) = match property {
                Some(property) => {
                    let (track, norms) = read_track(asset, anim, s, &spath, property, interp, &times)?;
                    (Some(track), norms)
                }
                None => (None, Vec::new()),
            };
            data.push(SamplerData {
                index: s,
                interpolation: interp,
                times,
                times_problem,
                property,
                track,
                rotation_norms,
            });
        }
        out.push(AnimationData {
            index: a,
            name,
            samplers: data,
            channels,
        });
    }
    Ok(out)
}

fn read_channels(
    a: usize,
    animation_name: &Option<String>,
    channels: &[Value],
    samplers: usize,
    nodes: &[Value],
    apath: &str,
) -> Result<Vec<ChannelInfo>> {
    let mut out = Vec::with_capacity(channels.len());
    for (c, channel) in channels.iter().enumerate() {
        let cpath = format!("{apath}.channels[{c}]");
        let s = required_index(channel, "sampler", &cpath)?;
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
            && n >= nodes.len()
        {
            return Err(Error::invalid(
                format!("{cpath}.target.node"),
                format!("index {n} out of range ({} nodes)", nodes.len()),
            ));
        }
        let path = target.get("path").and_then(Value::as_str).unwrap_or("").to_string();
        let property = match (node, path.as_str()) {
            (Some(_), "translation") => Some(Property::Translation),
            (Some(_), "rotation") => Some(Property::Rotation),
            (Some(_), "scale") => Some(Property::Scale),
            (Some(_), "weights") => Some(Property::Weights),
            _ => None,
        };
        let node_name = node
            .and_then(|n| nodes[n].get("name"))
            .and_then(Value::as_str)
            .map(str::to_string);
        out.push(ChannelInfo {
            animation: a,
            animation_name: animation_name.clone(),
            channel: c,
            sampler: s,
            node,
            node_name,
            path,
            property,
        });
    }
    Ok(out)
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

#[allow(clippy::too_many_arguments)]
fn read_track(
    asset: &Asset,
    anim: &Value,
    s: usize,
    spath: &str,
    property: Property,
    interp: Interpolation,
    times: &[f64],
) -> Result<(std::result::Result<Track, TrackError>, Vec<f64>)> {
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
    // Translation and scale outputs are float; rotations and weights may
    // also be normalized integers (glTF 2.0 §5.2 "animation.sampler").
    let component_ok = match property {
        Property::Translation | Property::Scale => data.component_type == ComponentType::F32,
        Property::Rotation | Property::Weights => {
            data.component_type == ComponentType::F32 || (data.normalized && data.component_type != ComponentType::U32)
        }
    };
    if !component_ok {
        let allowed = match property {
            Property::Translation | Property::Scale => "FLOAT",
            _ => "FLOAT or normalized BYTE, UNSIGNED_BYTE, SHORT or UNSIGNED_SHORT",
        };
        return Err(Error::invalid(
            &opath,
            format!(
                "accessors[{output}] has {:?} components; {property:?} outputs must be {allowed}",
                data.component_type
            ),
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
    let mut norms = Vec::new();
    if property == Property::Rotation {
        let (stride, offset) = if interp == Interpolation::CubicSpline {
            (12, 4)
        } else {
            (4, 0)
        };
        norms = data
            .values
            .chunks_exact(stride)
            .map(|k| k[offset..offset + 4].iter().map(|c| c * c).sum::<f64>().sqrt())
            .collect();
    }
    Ok((Track::new(property, interp, width, times.to_vec(), data.values), norms))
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

/// A track error about a channel, at the channel's JSON path, naming its node.
pub(crate) fn channel_error(info: &ChannelInfo, e: TrackError) -> Error {
    Error::new(ErrorKind::Channel {
        context: info.describe(),
        source: Box::new(e),
    })
    .at(info.pointer())
}

/// Places a track error at the sampler member it concerns.
pub(crate) fn track_error(e: TrackError, spath: &str) -> Error {
    let member = match e {
        TrackError::Empty | TrackError::NonFiniteTime { .. } | TrackError::NotIncreasing { .. } => ".input",
        _ => ".output",
    };
    Error::new(ErrorKind::Track(Box::new(e))).at(format!("{spath}{member}"))
}
