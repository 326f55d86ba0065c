//! The checked model of an asset: read once, every problem known before
//! anything is evaluated or written.
//!
//! [`Model::new`] reads the animations, checks every reference the
//! resampler renumbers, every buffer view it copies, every accessor and
//! key it evaluates, the sizes it would write and, for the given options,
//! what evaluation would refuse (Minkowski segments with no path, splines
//! that leave float32 or pass through zero). Each problem carries its
//! finding [`Code`] and the [`Error`] `resample` returns for it, so `check`
//! lists exactly what `resample` refuses, with the same words.

use serde_json::Value;

use super::ResampleOptions;
use super::animations::{AnimationData, ChannelInfo, TrackSource, channel_error, read_animations, track_error};
use super::read::{Asset, DecodeBudget, array};
use super::refs::{self, Target};
use crate::code::Code;
use crate::error::{Error, ErrorKind, Result};
use crate::json_path::JsonPath;
use crate::math::Axis;
use crate::resample::{
    DenseFloat32, DenseTrack, KeyTimes, MAX_FRAMES, dense_float32, dense_with, float32_frames, frame_count_bound,
    merge_times, seconds, time_grid,
};
use crate::track::{
    AxisChoice, Interpolation, MinkowskiOptions, OnInvalid, Plan, RotationReport, Space, Track, TrackError,
};

mod reduction;
mod verify;
pub use verify::Exceeded;

/// Largest number of output scalars (frames × components, over all channels
/// of the asset) one run may produce: 2²⁸, 1 GiB of float32.
pub const MAX_OUTPUT_SCALARS: f64 = (1u64 << 28) as f64;

/// Segments with no Minkowski path listed one by one per channel; the rest
/// are counted in one more problem ([`more_segments`]).
pub const MAX_SEGMENTS_LISTED: usize = 10;

/// `"and 3 more segment(s) {what} on this channel"`, for lists cut at
/// [`MAX_SEGMENTS_LISTED`].
pub fn more_segments(n: usize, what: &str) -> String {
    format!("and {n} more segment(s) {what} on this channel")
}

/// Extensions whose data would not survive repacking (none at present).
const UNSUPPORTED_EXTENSIONS: &[(&str, &str)] = &[];

/// One thing `resample` refuses: its finding code, the error, and the node
/// and time it concerns.
#[derive(Debug, Clone)]
pub struct Problem {
    /// The finding code (always of [`crate::code::Severity::Error`]).
    pub code: Code,
    /// What `resample` returns for it.
    pub error: Error,
    /// The node animated, if any.
    pub node: Option<usize>,
    /// Its name.
    pub node_name: Option<String>,
    /// Time of the occurrence, seconds.
    pub time: Option<f64>,
}

impl Problem {
    /// A problem with no node or time.
    pub fn new(code: Code, error: Error) -> Problem {
        Problem {
            code,
            error,
            node: None,
            node_name: None,
            time: None,
        }
    }

    /// Names the node of `channel`.
    pub(crate) fn on(mut self, channel: Option<&ChannelInfo>) -> Problem {
        self.node = channel.and_then(|c| c.node);
        self.node_name = channel.and_then(|c| c.node_name.clone());
        self
    }

    /// Sets the time.
    pub(crate) fn at_time(mut self, time: Option<f64>) -> Problem {
        self.time = time;
        self
    }
}

/// Problems as they are found, in document order.
#[derive(Debug, Default)]
pub(crate) struct Problems(Vec<Problem>);

impl Problems {
    pub(crate) fn push(&mut self, p: Problem) {
        self.0.push(p);
    }

    /// The value, or `None` after recording the error under `code`.
    pub(crate) fn ok<T>(&mut self, code: Code, r: Result<T>) -> Option<T> {
        r.map_err(|e| self.push(Problem::new(code, e))).ok()
    }
}

/// The output frame times of one animation.
#[derive(Debug, Clone, PartialEq)]
pub struct AnimationFrames {
    /// As stored, float32.
    pub times: Vec<f32>,
    /// The same times in f64, as the frames are evaluated (shared with the
    /// reports of the animation's channels).
    pub seconds: std::sync::Arc<[f64]>,
}

/// A checked asset: its animations, their frame grids for the options,
/// and everything `resample` would refuse.
#[derive(Debug)]
pub struct Model<'a> {
    asset: &'a Asset,
    options: ResampleOptions,
    animations: Vec<AnimationData>,
    /// Per animation: its frame grid, when it has resampled samplers.
    frames: Vec<Option<AnimationFrames>>,
    /// Per animation and sampler: the timelike axis of LINEAR rotations in
    /// Minkowski space, once chosen. The segments are prepared one track
    /// at a time, by [`Model::dense`] and [`Model::rotation_report`].
    axes: Vec<Vec<Option<Axis>>>,
    /// Per animation and sampler: the keys a reduction keeps.
    reduced: Vec<Vec<Option<ReducedKeys>>>,
    problems: Vec<Problem>,
}

/// The keys a reduction keeps for one sampler, and the errors they have.
#[derive(Debug, Clone, PartialEq)]
pub struct ReducedKeys {
    /// Indices into the animation's frames ([`AnimationFrames`]) of the
    /// kept keys, increasing, from the first frame to the last.
    pub kept: Vec<usize>,
    /// The bound held: the property's, or the share of the world-space
    /// bound when that is smaller.
    pub bound: f64,
    /// The share of the world-space bound, when one was given and it
    /// constrains this sampler.
    pub world_bound: Option<f64>,
    /// The values of the kept keys as written: float32, `width` per key,
    /// rotations in the signs of the dense frames (sign-continuous).
    pub values: Vec<f32>,
    /// Sign discontinuities repaired over the dense frames.
    pub sign_flips: usize,
    /// What happened to the track's LINEAR rotation segments.
    pub report: RotationReport,
}

impl<'a> Model<'a> {
    /// Reads and checks `asset` for resampling with `options`. Never fails:
    /// what is wrong is in [`Model::problems`]. The samplers whose checks
    /// evaluate them (cubic splines, and Minkowski segments refused without
    /// a path) are checked on every thread ([`crate::available_threads`]),
    /// their problems taken in order.
    pub fn new(asset: &'a Asset, options: &ResampleOptions) -> Model<'a> {
        Model::new_on(asset, options, crate::ordered::available_threads())
    }

    /// [`Model::new`] checking on `threads` threads (at least one), for a
    /// caller that reads several assets at once and shares the cores among
    /// them.
    pub fn new_on(asset: &'a Asset, options: &ResampleOptions, threads: usize) -> Model<'a> {
        let mut problems = Problems::default();
        check_extensions(asset, &mut problems);
        check_references(asset, &mut problems);
        check_buffer_views(asset, options.decode_meshopt, &mut problems);
        let mut budget = DecodeBudget::for_asset(asset);
        let animations = read_animations(asset, &mut budget, &mut problems);
        let mut model = Model {
            asset,
            options: *options,
            frames: vec![None; animations.len()],
            axes: animations.iter().map(|a| vec![None; a.samplers.len()]).collect(),
            reduced: animations.iter().map(|a| vec![None; a.samplers.len()]).collect(),
            animations,
            problems: Vec::new(),
        };
        if model.check_output_size(&mut problems) {
            for a in 0..model.animations.len() {
                model.plan_animation(a, threads.max(1), &mut problems);
                // Nothing is reduced once the asset is refused: the
                // reduction is the costliest step, and no output could use it
                // (a 13 KB file with a broken sampler beside a clip of a
                // million frames otherwise took seconds to refuse).
                if let (Some(reduction), true) = (model.options.reduce, problems.0.is_empty()) {
                    model.reduce_animation(a, reduction, &mut problems);
                }
            }
        }
        model.problems = problems.0;
        model
    }

    /// The asset.
    pub fn asset(&self) -> &'a Asset {
        self.asset
    }

    /// The options the model was checked for.
    pub fn options(&self) -> &ResampleOptions {
        &self.options
    }

    /// Every animation, in document order.
    pub fn animations(&self) -> &[AnimationData] {
        &self.animations
    }

    /// The frame grid of animation `a` (by position in
    /// [`Model::animations`]), when it has samplers to resample and the
    /// grid is within the limits.
    pub fn frames(&self, a: usize) -> Option<&AnimationFrames> {
        self.frames.get(a)?.as_ref()
    }

    /// The keys the reduction keeps for sampler `s` of animation `a`, when
    /// the options reduce and it is resampled.
    pub fn reduced(&self, a: usize, s: usize) -> Option<&ReducedKeys> {
        self.reduced.get(a)?.get(s)?.as_ref()
    }

    /// Everything `resample` refuses, in the order found.
    pub fn problems(&self) -> &[Problem] {
        &self.problems
    }

    /// `Err` with the first problem, as `resample` reports it.
    pub fn ensure_ok(&self) -> Result<()> {
        match self.problems.first() {
            Some(p) => Err(p.error.clone()),
            None => Ok(()),
        }
    }

    /// What happened to the Minkowski segments of `track`, the track of
    /// sampler `s` of animation `a` ([`Model::track`]), when the space is
    /// Minkowski and it is a resampled LINEAR rotation with a grid.
    pub fn rotation_report(&self, a: usize, s: usize, track: &Track) -> Option<RotationReport> {
        let source = self.animations.get(a)?.samplers.get(s)?.resampled()?;
        self.frames(a)?;
        match self.space_of(a, s) {
            space @ Space::Minkowski(_) if source.is_slerp() => Some(track.rotation_plan(space).1),
            _ => None,
        }
    }

    /// The track of sampler `s` of animation `a`, read again from the asset
    /// (resampled or kept); `None` when it has none.
    pub fn track(&self, a: usize, s: usize) -> Option<Result<Track>> {
        let source = self.animations.get(a)?.samplers.get(s)?.track()?;
        Some(source.load(self.asset))
    }

    /// The space of sampler `s` of animation `a`: the options' space, with
    /// the timelike axis fixed once the model has chosen it.
    fn space_of(&self, a: usize, s: usize) -> Space {
        match (self.options.space, self.axes[a][s]) {
            (Space::Minkowski(m), Some(axis)) => Space::Minkowski(MinkowskiOptions {
                axis: AxisChoice::Fixed(axis),
                ..m
            }),
            (space, _) => space,
        }
    }

    /// The dense frames of `track`, the track of sampler `s` of animation
    /// `a` ([`Model::track`]), on its grid, as `resample` writes them;
    /// `None` when there is no such sampler, it is not resampled or the
    /// animation has no grid.
    pub fn dense(&self, a: usize, s: usize, track: &Track) -> Option<Result<DenseTrack>> {
        self.evaluate(a, s, track, dense_with)
    }

    /// The dense frames of sampler `s` of animation `a` as float32 bytes,
    /// reading its track and never holding the frames in f64.
    pub fn dense_float32(&self, a: usize, s: usize) -> Option<Result<DenseFloat32>> {
        match self.track(a, s)? {
            Ok(track) => self.evaluate(a, s, &track, dense_float32),
            Err(e) => Some(Err(e)),
        }
    }

    /// The frames of [`Model::dense`] handed to `each` a run at a time, as
    /// the float32 the file stores, without holding them; returns what
    /// happened to the segments and the sign discontinuities repaired.
    pub fn scan(
        &self,
        a: usize,
        s: usize,
        track: &Track,
        each: impl FnMut(&[f32]),
    ) -> Option<Result<(RotationReport, usize)>> {
        self.evaluate(a, s, track, |track, plan, report, frames| {
            let flips = float32_frames(track, plan, frames, each)?;
            Ok((report, flips))
        })
    }

    /// The keys `resample` writes for sampler `s` of animation `a`: every
    /// frame (`None` for the times), or the frames a reduction keeps and
    /// their times as stored; the values as float32 bytes.
    pub fn output_keys(&self, a: usize, s: usize) -> Option<Result<(Option<Vec<f32>>, DenseFloat32)>> {
        let Some(reduced) = self.reduced(a, s) else {
            return Some(self.dense_float32(a, s)?.map(|d| (None, d)));
        };
        let frames = self.frames(a)?;
        let times: Vec<f32> = reduced.kept.iter().map(|&i| frames.times[i]).collect();
        // The keys the reduction measured, as they are: evaluating again at
        // the kept times alone could choose other signs between keys that
        // are exactly 180° apart.
        let bytes = reduced.values.iter().flat_map(|v| v.to_le_bytes()).collect();
        Some(Ok((
            Some(times),
            DenseFloat32 {
                bytes,
                report: reduced.report.clone(),
                sign_flips: reduced.sign_flips,
            },
        )))
    }

    /// Evaluates `track`, of sampler `s` of animation `a`, on its grid with `f`.
    fn evaluate<T>(
        &self,
        a: usize,
        s: usize,
        track: &Track,
        f: impl FnOnce(&Track, &Plan, RotationReport, &[f64]) -> std::result::Result<T, TrackError>,
    ) -> Option<Result<T>> {
        let anim = self.animations.get(a)?;
        anim.samplers.get(s)?.resampled()?;
        let frames = self.frames(a)?;
        let (plan, report) = track.rotation_plan(self.space_of(a, s));
        Some(f(track, &plan, report, &frames.seconds).map_err(|e| sampler_error(anim, s, e)))
    }

    /// Refuses, before any grid is made, outputs over
    /// [`MAX_OUTPUT_SCALARS`] values; `false` when refused.
    fn check_output_size(&self, problems: &mut Problems) -> bool {
        let mut total = 0.0;
        for anim in &self.animations {
            let Some((t0, t1)) = anim.span() else { continue };
            let widths: usize = anim
                .samplers
                .iter()
                .filter_map(|s| s.resampled())
                .map(TrackSource::width)
                .sum();
            if widths == 0 {
                continue;
            }
            total += frame_count_bound(t0, t1, self.options.rate) * (widths + 1) as f64;
            if total.is_nan() || total > MAX_OUTPUT_SCALARS {
                let message = format!(
                    "resampling at {} fps would write over {MAX_OUTPUT_SCALARS} values, the limit (clip {} s to {} s)",
                    self.options.rate,
                    seconds(t0),
                    seconds(t1)
                );
                let error = Error::new(ErrorKind::OutputTooLarge(message)).at(anim.pointer());
                problems.push(Problem::new(Code::OutputTooLarge, error));
                return false;
            }
        }
        true
    }

    /// The grid of animation `a`, and what evaluating its samplers on it
    /// would refuse, found on `threads` threads.
    fn plan_animation(&mut self, a: usize, threads: usize, problems: &mut Problems) {
        let anim = &self.animations[a];
        if anim.samplers.iter().all(|s| s.resampled().is_none()) {
            return;
        }
        let Some((t0, t1)) = anim.span() else { return };
        let times = match time_grid(t0, t1, self.options.rate) {
            Ok(times) => times,
            Err(e) => {
                debug_assert!(e.frames > MAX_FRAMES || e.frames.is_nan());
                let error = Error::new(ErrorKind::OutputTooLarge(e.to_string())).at(anim.pointer());
                problems.push(Problem::new(Code::OutputTooLarge, error));
                return;
            }
        };
        let times = match self.options.key_times {
            KeyTimes::Frames => times,
            KeyTimes::FramesAndKeys => {
                let mut keys = Vec::new();
                for source in anim.samplers.iter().filter_map(|s| s.resampled()) {
                    match source.times(self.asset) {
                        Ok(t) => keys.extend(t.into_iter().map(|t| t as f32)),
                        Err(e) => problems.push(Problem::new(Code::InvalidAccessor, e)),
                    }
                }
                let merged = merge_times(times, keys);
                if merged.len() as f64 > MAX_FRAMES {
                    let message = format!(
                        "the frames and key times would be {} frames, over the limit of {MAX_FRAMES}",
                        merged.len()
                    );
                    let error = Error::new(ErrorKind::OutputTooLarge(message)).at(anim.pointer());
                    problems.push(Problem::new(Code::OutputTooLarge, error));
                    return;
                }
                merged
            }
        };
        let frames = AnimationFrames {
            seconds: times.iter().map(|&t| t as f64).collect(),
            times,
        };
        // Only cubic splines can fail at frames; only refused Minkowski
        // segments can fail otherwise. Other tracks need no reading here;
        // those that do are read and checked on every thread, their problems
        // taken in order.
        let refusing = matches!(self.options.space, Space::Minkowski(m) if m.on_invalid == OnInvalid::Error);
        let checked: Vec<usize> = anim
            .samplers
            .iter()
            .enumerate()
            .filter(|(_, sampler)| {
                sampler.resampled().is_some_and(|source| {
                    source.interpolation() == Interpolation::CubicSpline || (refusing && source.is_slerp())
                })
            })
            .map(|(s, _)| s)
            .collect();
        let check = |k: usize| self.check_sampler(a, checked[k], &frames.seconds, refusing);
        let mut axes = Vec::with_capacity(checked.len());
        crate::ordered::each_in_order(checked.len(), threads, check, |(found, axis)| {
            for problem in found {
                problems.push(problem);
            }
            axes.push(axis);
        });
        for (s, axis) in checked.into_iter().zip(axes) {
            self.axes[a][s] = axis;
        }
        self.frames[a] = Some(frames);
    }
}

impl Model<'_> {
    /// What evaluating sampler `s` of animation `a` (resampled) at `frames`
    /// would refuse: a cubic spline that leaves float32 or passes through
    /// zero, and, when `refusing`, a slerp track's Minkowski segments
    /// without a path; with the Minkowski axis the plan chose (`None` when
    /// the track was not planned, as for every track not checked here).
    fn check_sampler(
        &self,
        a: usize,
        s: usize,
        frames: &[f64],
        refusing: bool,
    ) -> (Vec<Problem>, Option<crate::math::Axis>) {
        let anim = &self.animations[a];
        let sampler = &anim.samplers[s];
        let mut problems = Vec::new();
        let Some(source) = sampler.resampled() else {
            return (problems, None);
        };
        let track = match source.load(self.asset) {
            Ok(track) => track,
            Err(e) => {
                problems.push(Problem::new(Code::InvalidAccessor, e));
                return (problems, None);
            }
        };
        let channel = anim.channel_of(s);
        let refuse = |e: TrackError, code: Code, time: Option<f64>| {
            Problem::new(code, sampler_error(anim, s, e)).on(channel).at_time(time)
        };
        if let Err(e) = track.check_frames(frames) {
            let (code, time) = match e {
                TrackError::DegenerateSpline { time } => (Code::DegenerateSpline, Some(time)),
                TrackError::OutOfRange { time } => (Code::Float32Overflow, Some(time)),
                _ => (Code::InvalidAccessor, None),
            };
            problems.push(refuse(e, code, time));
        }
        if !(refusing && source.is_slerp()) {
            return (problems, None);
        }
        let (_, report) = track.rotation_plan(self.options.space);
        let invalid = &report.invalid_segments;
        for seg in invalid.iter().take(MAX_SEGMENTS_LISTED) {
            problems.push(refuse(track.no_path_error(seg), Code::NoMinkowskiPath, Some(seg.t0)));
        }
        if let Some(seg) = invalid.get(MAX_SEGMENTS_LISTED) {
            let more = more_segments(invalid.len() - MAX_SEGMENTS_LISTED, "with no Minkowski path");
            let error = Error::new(ErrorKind::Invalid(more)).at(sampler_pointer(anim, s));
            problems.push(
                Problem::new(Code::NoMinkowskiPath, error)
                    .on(channel)
                    .at_time(Some(seg.t0)),
            );
        }
        (problems, report.axis)
    }
}

/// Where problems with sampler `s` of `anim` are named: the first channel
/// that uses it, or the sampler itself when no channel does.
fn sampler_pointer(anim: &AnimationData, s: usize) -> JsonPath {
    match anim.channel_of(s) {
        Some(info) => info.pointer(),
        None => anim.pointer().field("samplers").index(s),
    }
}

/// A track error of sampler `s` of `anim`, at [`sampler_pointer`], naming
/// the channel's node when there is one.
fn sampler_error(anim: &AnimationData, s: usize, e: TrackError) -> Error {
    match anim.channel_of(s) {
        Some(info) => channel_error(info, e),
        None => track_error(e, &anim.pointer().field("samplers").index(s)),
    }
}

/// Extensions in `extensionsUsed` that keyslerp cannot carry over.
fn check_extensions(asset: &Asset, problems: &mut Problems) {
    let Some(used) = problems.ok(Code::InvalidDocument, array(&asset.root, "extensionsUsed")) else {
        return;
    };
    for (i, ext) in used.iter().enumerate() {
        let Some(name) = ext.as_str() else { continue };
        if let Some((_, why)) = UNSUPPORTED_EXTENSIONS.iter().find(|(n, _)| *n == name) {
            let error = Error::new(ErrorKind::Unsupported(format!("{name} ({why})")))
                .at(JsonPath::from("extensionsUsed").index(i));
            problems.push(Problem::new(Code::UnsupportedExtension, error));
        }
    }
}

/// Every accessor and buffer view reference the writer renumbers.
fn check_references(asset: &Asset, problems: &mut Problems) {
    for target in [Target::Accessor, Target::BufferView] {
        let Some(items) = problems.ok(Code::InvalidDocument, array(&asset.root, target.array())) else {
            continue;
        };
        let len = items.len();
        let what = target.word();
        refs::each_site(&asset.root, target, |path, v| {
            if refs::index_in(v, len).is_none() {
                let error = Error::invalid(path(), format!("{v} is not a valid {what} index ({len} {what}s)"));
                problems.push(Problem::new(Code::InvalidReference, error));
            }
        });
    }
}

/// Every buffer view the writer copies lies inside its buffer.
/// Every buffer view against its buffer. Compressed views are decoded only
/// when they are to be written decoded (otherwise they are copied as they
/// are, and only those that animation data uses are read).
fn check_buffer_views(asset: &Asset, decode_meshopt: bool, problems: &mut Problems) {
    let n = array(&asset.root, "bufferViews").map_or(0, <[Value]>::len);
    for i in 0..n {
        let checked = if decode_meshopt {
            asset.view_bytes(i).map(|_| ())
        } else {
            asset.check_view(i)
        };
        if let Err(e) = checked {
            problems.push(Problem::new(Code::InvalidBufferView, e));
        }
    }
}
