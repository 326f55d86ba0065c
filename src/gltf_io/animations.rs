//! Reading the animations of an asset: channels, samplers and their keys.
//!
//! Nothing here fails: every problem (a member of the wrong type, an index
//! out of range, an accessor that cannot be decoded or does not fit its
//! sampler, keys that cannot be evaluated) is recorded as a [`Problem`] and
//! the part concerned is left out or marked, so that a checker sees every
//! problem and a resampler refuses the first.

use serde_json::{Map, Value};

use std::collections::HashMap;

use super::member::Member;
use super::model::{Problem, Problems};
use super::pointer::PointerTarget;
use super::read::{AccessorData, Asset, ComponentType, DecodeBudget, array, opt_index};
use crate::code::Code;
use crate::error::{Error, ErrorKind};
use crate::json_path::JsonPath;
use crate::track::{Interpolation, Property, Track, TrackError, rotation_key_lengths, validate_times};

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
    /// The property driven: for translation, rotation, scale and weights
    /// channels with a node, and for `KHR_animation_pointer` channels to
    /// the properties that extension lists (a pointer to a node property
    /// gives `node` too).
    pub property: Option<Property>,
    /// The pointer of a `KHR_animation_pointer` channel to something the
    /// extension does not list: kept as it is.
    pub unknown_pointer: Option<String>,
    /// For a weights channel, the mesh whose morph targets it animates: the
    /// target node's mesh, or the mesh a `/meshes/N/weights` pointer names.
    pub mesh: Option<usize>,
}

impl ChannelInfo {
    /// The JSON path of the channel, `animations[a].channels[c]`.
    pub fn pointer(&self) -> JsonPath {
        JsonPath::item("animations", self.animation)
            .field("channels")
            .index(self.channel)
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

/// What becomes of a sampler.
#[derive(Debug, Clone, PartialEq)]
pub enum SamplerState {
    /// Replaced by dense frames: a LINEAR or CUBICSPLINE sampler of a node's
    /// translation, rotation, scale or weights, or of a property a
    /// `KHR_animation_pointer` channel animates.
    Resampled(TrackSource),
    /// Kept as it is: STEP samplers (with their track, so reports can show
    /// them), and samplers of unknown pointer channels, of channels that
    /// drive different properties, or of no channel (no track).
    Kept(Option<TrackSource>),
    /// Its keys cannot be evaluated, for this reason.
    BadKeys(TrackError),
    /// Its accessors could not be read; the problem is recorded.
    Unreadable,
}

/// Where a sampler's keys are, checked (only the model's pass makes one, after
/// [`Track::check`] accepted them): its [`Track`] is read again from
/// the asset when it is needed ([`TrackSource::load`]), so that a model of
/// a large asset does not hold every track at once.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackSource {
    input: usize,
    output: usize,
    property: Property,
    interpolation: Interpolation,
    width: usize,
    path: JsonPath,
}

impl TrackSource {
    /// What the track animates.
    pub fn property(&self) -> Property {
        self.property
    }

    /// How it interpolates.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// Scalars per value.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Whether it is a LINEAR rotation, interpolated by slerp segments.
    pub fn is_slerp(&self) -> bool {
        (self.interpolation, self.property) == (Interpolation::Linear, Property::Rotation)
    }

    /// Reads and validates the track.
    pub fn load(&self, asset: &Asset) -> Result<Track, Error> {
        let (times, values) = self.read(asset)?;
        Ok(Track::from_checked(
            self.property,
            self.interpolation,
            self.width,
            times,
            values,
        ))
    }

    /// The key times, seconds.
    pub fn times(&self, asset: &Asset) -> Result<Vec<f64>, Error> {
        Ok(asset.read_accessor(self.input, &self.path.field("input"))?.values)
    }

    /// The key times and values as stored.
    fn read(&self, asset: &Asset) -> Result<(Vec<f64>, Vec<f64>), Error> {
        let times = asset.read_accessor(self.input, &self.path.field("input"))?.values;
        let values = asset.read_accessor(self.output, &self.path.field("output"))?.values;
        Ok((times, values))
    }

    /// Reads and validates the track, with the Euclidean length of each
    /// rotation key as stored, before it was normalised (empty for other
    /// properties).
    pub fn load_with_lengths(&self, asset: &Asset) -> Result<(Track, Vec<f64>), Error> {
        let (times, values) = self.read(asset)?;
        let lengths = match self.property {
            Property::Rotation => rotation_key_lengths(self.interpolation, &values),
            _ => Vec::new(),
        };
        let track = Track::from_checked(self.property, self.interpolation, self.width, times, values);
        Ok((track, lengths))
    }
}

/// One sampler.
#[derive(Debug, Clone)]
pub struct SamplerData {
    /// Index of the sampler in its animation.
    pub index: usize,
    /// Its interpolation.
    pub interpolation: Interpolation,
    /// First and last key time, when its key times are valid.
    pub span: Option<(f64, f64)>,
    /// What becomes of it.
    pub state: SamplerState,
}

impl SamplerData {
    /// Where the evaluable track of a sampler that drives a node property
    /// is, resampled or kept.
    pub fn track(&self) -> Option<&TrackSource> {
        match &self.state {
            SamplerState::Resampled(track) | SamplerState::Kept(Some(track)) => Some(track),
            _ => None,
        }
    }

    /// The track, when resampling replaces this sampler by dense frames.
    pub fn resampled(&self) -> Option<&TrackSource> {
        match &self.state {
            SamplerState::Resampled(track) => Some(track),
            _ => None,
        }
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
    /// Its channels, in order; channels that could not be read are left out.
    pub channels: Vec<ChannelInfo>,
}

impl AnimationData {
    /// JSON path of the animation.
    pub fn pointer(&self) -> JsonPath {
        JsonPath::item("animations", self.index)
    }

    /// First and last key time over the samplers whose times are valid.
    pub fn span(&self) -> Option<(f64, f64)> {
        self.samplers
            .iter()
            .filter_map(|s| s.span)
            .reduce(|(a, b), (c, d)| (a.min(c), b.max(d)))
    }

    /// The rotation channels whose samplers `resample` replaces by dense
    /// frames, with the sampler and its track.
    pub fn resampled_rotations(&self) -> impl Iterator<Item = (&ChannelInfo, &SamplerData, &TrackSource)> {
        self.channels
            .iter()
            .filter(|c| c.property == Some(Property::Rotation))
            .filter_map(|c| {
                let sampler = &self.samplers[c.sampler];
                Some((c, sampler, sampler.resampled()?))
            })
    }

    /// The first channel that uses sampler `s`.
    pub fn channel_of(&self, s: usize) -> Option<&ChannelInfo> {
        self.channels.iter().find(|c| c.sampler == s)
    }
}

/// Reads every animation of `asset`, recording what is wrong in `problems`.
pub(crate) fn read_animations(asset: &Asset, budget: &mut DecodeBudget, problems: &mut Problems) -> Vec<AnimationData> {
    let root = &asset.root;
    let (Some(animations), Some(_)) = (
        problems.ok(Code::InvalidDocument, array(root, "animations")),
        problems.ok(Code::InvalidDocument, array(root, "nodes")),
    ) else {
        return Vec::new();
    };
    let n_accessors = array(root, "accessors").map_or(0, <[Value]>::len);
    let mut reads = Reads {
        budget,
        times: HashMap::new(),
    };
    let mut out = Vec::with_capacity(animations.len());
    for (a, anim) in animations.iter().enumerate() {
        let apath = JsonPath::item("animations", a);
        let (Some(samplers), Some(channel_values)) = (
            problems.ok(Code::InvalidDocument, member_array(anim, "samplers", &apath)),
            problems.ok(Code::InvalidDocument, member_array(anim, "channels", &apath)),
        ) else {
            continue;
        };
        let name = anim.member("name").and_then(Value::as_str).map(str::to_string);
        let channels = read_channels(a, &name, channel_values, samplers.len(), root, &apath, problems);
        let mut users: Vec<Vec<&ChannelInfo>> = vec![Vec::new(); samplers.len()];
        for c in &channels {
            if let Some(u) = users.get_mut(c.sampler) {
                u.push(c);
            }
        }
        let mut data = Vec::with_capacity(samplers.len());
        for (s, sampler) in samplers.iter().enumerate() {
            let reader = SamplerReader {
                asset,
                channels: &users[s],
                index: s,
                path: apath.field("samplers").index(s),
                n_accessors,
            };
            data.push(reader.read(sampler, &mut reads, problems));
        }
        out.push(AnimationData {
            index: a,
            name,
            samplers: data,
            channels,
        });
    }
    out
}

fn read_channels(
    a: usize,
    animation_name: &Option<String>,
    channels: &[Value],
    samplers: usize,
    root: &Map<String, Value>,
    apath: &JsonPath,
    problems: &mut Problems,
) -> Vec<ChannelInfo> {
    let nodes = array(root, "nodes").unwrap_or(&[]);
    let mut out = Vec::with_capacity(channels.len());
    for (c, channel) in channels.iter().enumerate() {
        let cpath = apath.field("channels").index(c);
        let Some(s) = problems.ok(Code::InvalidDocument, required_index(channel, "sampler", &cpath)) else {
            continue;
        };
        if s >= samplers {
            problems.push(Problem::new(
                Code::InvalidReference,
                Error::invalid(
                    cpath.field("sampler"),
                    format!("index {s} out of range ({samplers} samplers)"),
                ),
            ));
            continue;
        }
        let tpath = cpath.field("target");
        let Some(target) = channel.member("target").filter(|t| t.is_object()) else {
            problems.push(Problem::new(Code::InvalidDocument, Error::invalid(tpath, "missing")));
            continue;
        };
        let Some(node) = problems.ok(Code::InvalidDocument, opt_index(target, "node", &tpath)) else {
            continue;
        };
        if let Some(n) = node
            && n >= nodes.len()
        {
            problems.push(Problem::new(
                Code::InvalidReference,
                Error::invalid(
                    tpath.field("node"),
                    format!("index {n} out of range ({} nodes)", nodes.len()),
                ),
            ));
            continue;
        }
        let path = target.member("path").and_then(Value::as_str).unwrap_or("").to_string();
        let mut node = node;
        let mut unknown_pointer = None;
        let mut mesh = None;
        let property = match (node, path.as_str()) {
            (Some(_), "translation") => Some(Property::Translation),
            (Some(_), "rotation") => Some(Property::Rotation),
            (Some(_), "scale") => Some(Property::Scale),
            (Some(_), "weights") => Some(Property::Weights),
            (None, "pointer") => {
                // KHR_animation_pointer: node properties are node channels,
                // other listed properties are resampled component-wise.
                let ppath = tpath
                    .field("extensions")
                    .field("KHR_animation_pointer")
                    .field("pointer");
                let pointer = target.pointer("/extensions/KHR_animation_pointer/pointer");
                let Some(pointer) = pointer.and_then(Value::as_str) else {
                    problems.push(Problem::new(
                        Code::InvalidDocument,
                        Error::invalid(ppath, "missing or not a string"),
                    ));
                    continue;
                };
                match super::pointer::resolve(pointer, root) {
                    Ok(PointerTarget::Node { node: n, property }) => {
                        node = Some(n);
                        Some(property)
                    }
                    Ok(PointerTarget::MeshWeights { mesh: m }) => {
                        mesh = Some(m);
                        Some(Property::Weights)
                    }
                    Ok(PointerTarget::Vector { width }) => Some(Property::Vector(width)),
                    Ok(PointerTarget::Discrete) => None,
                    Ok(PointerTarget::Unknown) => {
                        unknown_pointer = Some(pointer.to_string());
                        None
                    }
                    Err(why) => {
                        problems.push(Problem::new(Code::InvalidReference, Error::invalid(ppath, why)));
                        continue;
                    }
                }
            }
            _ => None,
        };
        if property == Some(Property::Weights) && mesh.is_none() {
            mesh = node
                .and_then(|n| nodes[n].member("mesh")?.as_u64())
                .and_then(|m| usize::try_from(m).ok());
        }
        let node_name = node
            .and_then(|n| nodes[n].member("name"))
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
            unknown_pointer,
            mesh,
        });
    }
    out
}

/// What is wrong with a sampler's keys, and the time of the key concerned.
type KeyProblem = (TrackError, Option<f64>);

/// Reads one sampler.
struct SamplerReader<'a> {
    asset: &'a Asset,
    /// The channels that use this sampler, in order.
    channels: &'a [&'a ChannelInfo],
    index: usize,
    path: JsonPath,
    n_accessors: usize,
}

/// A sampler's output values, read to be checked: decoded, or the bytes of
/// tightly packed float32 data, which is checked without decoding it.
enum OutputValues<'a> {
    Decoded(Vec<f64>),
    Float32(&'a [[u8; 4]]),
}

/// The accessor reads of one pass over an asset: its decode budget, and
/// the key times decoded so far and whether they are valid, by accessor,
/// since samplers often share them.
struct Reads<'b> {
    budget: &'b mut DecodeBudget,
    /// Key times by accessor, and whether they are valid key times.
    times: HashMap<usize, (AccessorData, Result<(), TrackError>)>,
}

impl SamplerReader<'_> {
    fn read(&self, sampler: &Value, reads: &mut Reads, problems: &mut Problems) -> SamplerData {
        let channel = self.channels.first().copied();
        let mut data = SamplerData {
            index: self.index,
            interpolation: Interpolation::Linear,
            span: None,
            state: SamplerState::Unreadable,
        };
        let mut uses = self.channels.iter().map(|c| c.property);
        let property = match uses.next() {
            Some(Some(p)) if uses.all(|q| q == Some(p)) => Some(p),
            _ => None,
        };
        match self.read_keys(sampler, property, &mut data, reads) {
            Ok(None) => {}
            Ok(Some((e, time))) => {
                let error = track_error(e.clone(), &self.path);
                problems.push(Problem::new(key_code(&e), error).on(channel).at_time(time));
                data.state = SamplerState::BadKeys(e);
            }
            Err(Some((code, e))) => problems.push(Problem::new(code, e).on(channel)),
            Err(None) => {}
        }
        data
    }

    /// Fills in the sampler's interpolation, span and state; `Ok(Some)`
    /// with what is wrong with its keys and the time of the key concerned,
    /// `Err` with a problem, or `Err(None)` for an accessor whose index the
    /// reference check already reported.
    fn read_keys(
        &self,
        sampler: &Value,
        property: Option<Property>,
        data: &mut SamplerData,
        reads: &mut Reads,
    ) -> Result<Option<KeyProblem>, Option<(Code, Error)>> {
        let spath = &self.path;
        let doc = |e: Error| Some((Code::InvalidDocument, e));
        let accessor = |e: Error| Some((Code::InvalidAccessor, e));
        if !sampler.is_object() {
            return Err(doc(Error::invalid(spath, "must be an object")));
        }
        data.interpolation = interpolation(sampler, spath).map_err(doc)?;
        // An index that is present but invalid is a reference problem,
        // already reported; only a missing one is reported here.
        let index = |key: &'static str| match sampler.member(key) {
            None => Err(doc(Error::invalid(spath.field(key), "missing"))),
            Some(v) => v
                .as_u64()
                .and_then(|i| usize::try_from(i).ok())
                .filter(|&i| i < self.n_accessors)
                .ok_or(None),
        };
        let (input, output) = (index("input")?, index("output")?);
        let ipath = spath.field("input");
        // Samplers often share their key times: decoded and validated once
        // per pass.
        if !reads.times.contains_key(&input) {
            let times = self
                .asset
                .read_accessor_within(input, &ipath, reads.budget)
                .map_err(accessor)?;
            let valid = validate_times(&times.values);
            reads.times.insert(input, (times, valid));
        }
        let (times, valid) = &reads.times[&input];
        if times.component_type != ComponentType::F32 || times.components != 1 {
            return Err(accessor(Error::invalid(
                &ipath,
                format!("accessors[{input}] must be a FLOAT SCALAR accessor of key times"),
            )));
        }
        let times = times.values.as_slice();
        let key_time = |k: usize| times.get(k).copied().filter(|t| t.is_finite());
        let times_problem = valid.clone().err().map(|e| {
            let time = match e {
                TrackError::NonFiniteTime { index } => key_time(index.saturating_sub(1)),
                TrackError::NotIncreasing { time, .. } => Some(time),
                _ => None,
            };
            (e, time)
        });
        if times_problem.is_none() {
            data.span = Some((times[0], times[times.len() - 1]));
        }
        let Some(property) = property else {
            data.state = SamplerState::Kept(None);
            return Ok(times_problem);
        };
        let (values, width) = self
            .read_output(output, property, data.interpolation, times.len(), reads.budget)
            .map_err(accessor)?;
        if times_problem.is_some() {
            return Ok(times_problem);
        }
        let source = TrackSource {
            input,
            output,
            property,
            interpolation: data.interpolation,
            width,
            path: spath.clone(),
        };
        // Validated now; read again when evaluated.
        let checked = match values {
            OutputValues::Decoded(values) => {
                Track::check_values(property, data.interpolation, width, times.len(), &values)
            }
            OutputValues::Float32(values) => {
                Track::check_float32_values(property, data.interpolation, width, times.len(), values)
            }
        };
        if let Err(e) = checked {
            let time = match e {
                TrackError::NonFiniteValue { key } | TrackError::ZeroRotation { key } => key_time(key),
                _ => None,
            };
            return Ok(Some((e, time)));
        }
        data.state = match data.interpolation {
            Interpolation::Step => SamplerState::Kept(Some(source)),
            _ => SamplerState::Resampled(source),
        };
        Ok(None)
    }

    /// The output accessor's values and the number of scalars per key value,
    /// checked against the property and the key count.
    fn read_output(
        &self,
        output: usize,
        property: Property,
        interp: Interpolation,
        keys: usize,
        budget: &mut DecodeBudget,
    ) -> Result<(OutputValues<'_>, usize), Error> {
        let opath = self.path.field("output");
        let (data, float32) = self.asset.view_accessor_within(output, &opath, budget)?;
        let (want_type, want) = match property {
            Property::Translation | Property::Scale => ("VEC3", 3),
            Property::Rotation => ("VEC4", 4),
            Property::Weights => ("SCALAR", 1),
            Property::Vector(w) => (["SCALAR", "VEC2", "VEC3", "VEC4"][w.clamp(1, 4) - 1], w),
        };
        let what = match property {
            Property::Vector(_) => format!("the pointer's {want_type} property"),
            _ => format!("{property:?} channels"),
        };
        if data.components != want {
            return Err(Error::invalid(
                &opath,
                format!("accessors[{output}] must be of type {want_type} for {what}"),
            ));
        }
        // Translation, scale and pointer outputs are float; rotations and
        // weights may also be normalized integers (glTF 2.0 §5.2
        // "animation.sampler").
        let component_ok = match property {
            Property::Translation | Property::Scale | Property::Vector(_) => data.component_type == ComponentType::F32,
            Property::Rotation | Property::Weights => {
                data.component_type == ComponentType::F32
                    || (data.normalized && data.component_type != ComponentType::U32)
            }
        };
        if !component_ok {
            let allowed = match property {
                Property::Translation | Property::Scale | Property::Vector(_) => "FLOAT",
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
                self.check_morph_targets(targets, &opath)?;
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
        let values = match float32 {
            Some(bytes) => OutputValues::Float32(bytes),
            None => OutputValues::Decoded(data.values),
        };
        Ok((values, width))
    }

    /// For weights: the number of values per key must match the morph
    /// target count of the animated node's mesh, when it has one.
    fn check_morph_targets(&self, targets: usize, opath: &JsonPath) -> Result<(), Error> {
        let meshes = self.asset.root.member("meshes").and_then(Value::as_array);
        for channel in self.channels {
            let mesh_targets = channel.mesh.and_then(|m| {
                meshes?
                    .get(m)?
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
}

fn member_array<'a>(obj: &'a Value, key: &'static str, path: &JsonPath) -> Result<&'a [Value], Error> {
    match obj.member(key) {
        None => Ok(&[]),
        Some(Value::Array(a)) => Ok(a),
        Some(_) => Err(Error::invalid(path.field(key), "must be an array")),
    }
}

fn required_index(obj: &Value, key: &'static str, path: &JsonPath) -> Result<usize, Error> {
    opt_index(obj, key, path)?.ok_or_else(|| Error::invalid(path.field(key), "missing"))
}

fn interpolation(sampler: &Value, spath: &JsonPath) -> Result<Interpolation, Error> {
    match sampler.member("interpolation") {
        None => Ok(Interpolation::Linear),
        Some(Value::String(s)) => s
            .parse()
            .map_err(|_| Error::invalid(spath.field("interpolation"), format!("unknown interpolation {s:?}"))),
        Some(_) => Err(Error::invalid(spath.field("interpolation"), "must be a string")),
    }
}

/// The finding code of a problem with a track's keys.
pub(crate) fn key_code(e: &TrackError) -> Code {
    match e {
        TrackError::NonFiniteTime { .. } | TrackError::NonFiniteValue { .. } => Code::NonFiniteValue,
        TrackError::Empty | TrackError::NotIncreasing { .. } => Code::NonIncreasingTime,
        TrackError::ZeroRotation { .. } => Code::ZeroLengthKey,
        TrackError::OutOfRange { .. } => Code::Float32Overflow,
        TrackError::DegenerateSpline { .. } => Code::DegenerateSpline,
        TrackError::NoMinkowskiPath { .. } => Code::NoMinkowskiPath,
        _ => Code::InvalidAccessor,
    }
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
pub(crate) fn track_error(e: TrackError, spath: &JsonPath) -> Error {
    let member = match e {
        TrackError::Empty | TrackError::NonFiniteTime { .. } | TrackError::NotIncreasing { .. } => "input",
        _ => "output",
    };
    Error::new(ErrorKind::Track(Box::new(e))).at(spath.field(member))
}
