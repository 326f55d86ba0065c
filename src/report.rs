//! The `report` view of an asset: for every rotation channel, its keys and
//! the velocity profile of exactly the frames `resample` writes.

use serde::Serialize;

use crate::analysis::{
    KeyStats, ProfileScan, Stats, StatsScan, VelocityProfile, key_norms, key_stats, unit_frames, velocity_profile,
};
use crate::error::{ErrorKind, Result};
use crate::gltf_io::{AnimationData, Asset, ChannelInfo, Model, ResampleOptions, SamplerData, channel_error};
use crate::json_path::JsonPath;
use crate::resample::float32_frames;
use crate::track::{Interpolation, MinkowskiOptions, OnInvalid, Property, RotationReport, Space, Track};

/// Options for [`report`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ReportOptions {
    /// Frame rate and space, as for `resample`.
    pub resample: ResampleOptions,
    /// Also evaluate every rotation channel in the other space (Euclidean
    /// against Minkowski), for comparison.
    pub compare: bool,
}

/// The report of one asset.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Frame rate, as given (`30`, `2997/100`, …).
    pub fps: String,
    /// `euclidean` or `minkowski`.
    pub space: &'static str,
    /// The Minkowski options, in Minkowski space.
    pub minkowski: Option<MinkowskiSettings>,
    /// One entry per rotation channel, in document order.
    pub channels: Vec<ChannelReport>,
    /// With a reduction: one entry per resampled channel of any property.
    pub reduction: Option<Vec<ReducedChannel>>,
}

/// What a reduction keeps of one channel, and the errors it measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReducedChannel {
    /// Animation index.
    pub animation: usize,
    /// Channel index.
    pub channel: usize,
    /// `animations[a].channels[c]`.
    pub pointer: JsonPath,
    /// Target node, if any.
    pub node: Option<usize>,
    /// Its name.
    pub node_name: Option<String>,
    /// `translation`, `rotation`, `scale`, `weights` or `value`.
    pub property: &'static str,
    /// Keys of the input's sampler.
    pub keys_input: usize,
    /// Keys dense frames would have (the candidate times).
    pub keys_dense: usize,
    /// Keys kept.
    pub keys: usize,
    /// The bound held, in the property's unit (degrees, scene units,
    /// relative scale, absolute value).
    pub bound: f64,
    /// The channel's share of the world-space bound, when one was given
    /// and constrains it.
    pub world_bound: Option<f64>,
    /// Largest error of a slerp player, and its time.
    pub error_slerp: [f64; 2],
    /// Largest error of a component-lerp player, and its time.
    pub error_lerp: [f64; 2],
}

/// The Minkowski options in words.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MinkowskiSettings {
    /// `x`, `y`, `z` or `auto`.
    pub timelike_axis: &'static str,
    /// `euclidean` or `lorentz`.
    pub hemisphere: &'static str,
    /// `error` or `euclidean`.
    pub on_invalid: &'static str,
}

/// One rotation channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelReport {
    /// Animation index.
    pub animation: usize,
    /// Animation name.
    pub animation_name: Option<String>,
    /// Channel index.
    pub channel: usize,
    /// `animations[a].channels[c]`.
    pub pointer: JsonPath,
    /// Target node.
    pub node: usize,
    /// Its name.
    pub node_name: Option<String>,
    /// Sampler index.
    pub sampler: usize,
    /// `LINEAR`, `STEP` or `CUBICSPLINE`.
    pub interpolation: &'static str,
    /// Number of keys.
    pub keys: usize,
    /// First and last key time, seconds.
    pub time_range: [f64; 2],
    /// Key times, seconds.
    #[serde(serialize_with = "shared_series")]
    pub key_times: Vec<f64>,
    /// Consecutive keys stored in opposite hemispheres (negative dot product).
    pub sign_flips: usize,
    /// The largest rotation between consecutive keys, degrees.
    pub max_key_step_deg: f64,
    /// Segments of 180° ± 1°, whose direction hangs on the keys' signs.
    pub half_turn_segments: usize,
    /// Output frames: the dense frames for resampled channels, the keys for
    /// STEP channels (which `resample` keeps as they are).
    pub frames: usize,
    /// Frame times, seconds (shared by the channels of an animation).
    #[serde(serialize_with = "frame_times")]
    pub times: std::sync::Arc<[f64]>,
    /// The paper's V at every frame.
    #[serde(serialize_with = "own_series")]
    pub velocity: Vec<f64>,
    /// Angular speed at every frame, degrees per second.
    #[serde(serialize_with = "own_series")]
    pub speed_deg_per_s: Vec<f64>,
    /// min / mean / max of `velocity`.
    pub velocity_stats: Stats,
    /// min / mean / max of `speed_deg_per_s`.
    pub speed_stats: Stats,
    /// Minkowski space: the axis, |N| at each key, and per segment the
    /// end-speed ratio |N0|/|N1| (null where it fell back to Euclidean).
    pub minkowski: Option<MinkowskiChannel>,
    /// With `compare`: the same channel in the other space.
    pub compare: Option<Comparison>,
}

impl ChannelReport {
    /// The channel without its lists of a number per key or per frame (key
    /// times, frame times, velocities and speeds, also those of the
    /// comparison), which are left empty: its counts, time range, key
    /// statistics, the statistics of its profiles and its Minkowski
    /// details stay, which is all the text report and the summary table
    /// show.
    pub fn summary(&self) -> ChannelReport {
        ChannelReport {
            animation: self.animation,
            animation_name: self.animation_name.clone(),
            channel: self.channel,
            pointer: self.pointer.clone(),
            node: self.node,
            node_name: self.node_name.clone(),
            sampler: self.sampler,
            interpolation: self.interpolation,
            keys: self.keys,
            time_range: self.time_range,
            key_times: Vec::new(),
            sign_flips: self.sign_flips,
            max_key_step_deg: self.max_key_step_deg,
            half_turn_segments: self.half_turn_segments,
            frames: self.frames,
            times: std::sync::Arc::from([]),
            velocity: Vec::new(),
            speed_deg_per_s: Vec::new(),
            velocity_stats: self.velocity_stats,
            speed_stats: self.speed_stats,
            minkowski: self.minkowski.clone(),
            compare: self.compare.as_ref().map(|c| Comparison {
                space: c.space,
                velocity: Vec::new(),
                speed_deg_per_s: Vec::new(),
                speed_stats: c.speed_stats,
            }),
        }
    }
}

/// Minkowski details of one channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MinkowskiChannel {
    /// The timelike axis used.
    pub axis: &'static str,
    /// |N| of each key.
    pub key_norms: Vec<f64>,
    /// |N_i|/|N_{i+1}| per segment: the ratio of the angular speeds at its
    /// ends. Null for segments interpolated by Euclidean slerp.
    pub segment_end_speed_ratio: Vec<Option<f64>>,
    /// Segments with no Minkowski path, interpolated by Euclidean slerp.
    pub euclidean_fallbacks: usize,
}

/// A channel's profile in the other space.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// `euclidean` or `minkowski`.
    pub space: &'static str,
    /// The paper's V at every frame.
    #[serde(serialize_with = "compared_series")]
    pub velocity: Vec<f64>,
    /// Angular speed at every frame, degrees per second.
    #[serde(serialize_with = "compared_series")]
    pub speed_deg_per_s: Vec<f64>,
    /// Statistics of `speed_deg_per_s`.
    pub speed_stats: Stats,
}

fn settings(space: Space) -> Option<MinkowskiSettings> {
    let Space::Minkowski(m) = space else { return None };
    Some(MinkowskiSettings {
        timelike_axis: m.axis.name(),
        hemisphere: m.hemisphere.name(),
        on_invalid: m.on_invalid.name(),
    })
}

/// The space a comparison uses: the other one; Minkowski with the given
/// options (or the defaults) and Euclidean fallback, so it never fails.
fn other_space(space: Space) -> Space {
    match space {
        Space::Euclidean => Space::Minkowski(MinkowskiOptions {
            on_invalid: OnInvalid::Euclidean,
            ..MinkowskiOptions::default()
        }),
        Space::Minkowski(_) => Space::Euclidean,
    }
}

/// Builds the report of `asset`. Fails where `resample` would, with the
/// same error.
pub fn report(asset: &Asset, options: &ReportOptions) -> Result<Report> {
    collect(asset, options, Detail::Full)
}

/// [`report`] with each channel as its [`ChannelReport::summary`]: what
/// the text report and the summary table show, without a number per frame.
/// Frames are scanned as they are made and no channel holds its profile;
/// what grows with the frames is what the model holds (each animation's
/// frame times, and with a reduction its dense frames).
pub fn summary(asset: &Asset, options: &ReportOptions) -> Result<Report> {
    collect(asset, options, Detail::Summary)
}

/// How much of each channel a report made a channel at a time
/// ([`report_each`]) holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detail {
    /// Every field, as [`report`] gives it.
    Full,
    /// The channel's [`ChannelReport::summary`], made without holding its
    /// frames' profile: the statistics are taken as the frames are
    /// scanned.
    Summary,
}

/// [`report_each`] with every channel kept, in order.
fn collect(asset: &Asset, options: &ReportOptions, detail: Detail) -> Result<Report> {
    let mut channels = Vec::new();
    let mut report = report_each(asset, options, detail, Ok, &mut |c| {
        channels.push(c);
        Ok(())
    })?;
    report.channels = channels;
    Ok(report)
}

/// [`report`] a channel at a time: each channel's report, in `detail`, is
/// made on one of the threads ([`crate::available_threads`]) and handed
/// there to `make`, at most two per thread ahead of the one `each` takes,
/// and what `make` gives is handed to `each` in document order. Returns
/// the report without its channels. Fails, before `each` is called, where
/// `resample` would.
pub fn report_each<T: Send>(
    asset: &Asset,
    options: &ReportOptions,
    detail: Detail,
    make: impl Fn(ChannelReport) -> Result<T> + Sync,
    each: &mut dyn FnMut(T) -> Result<()>,
) -> Result<Report> {
    let model = Model::new(asset, &options.resample);
    model.ensure_ok()?;
    channels_in_order(&model, options, detail, Ahead::TwoPerThread, make, each)?;
    Ok(Report {
        reduction: reduction(&model)?,
        ..head(options)
    })
}

/// How many channels [`channels_in_order`] makes ahead of the one `each`
/// takes.
#[derive(Debug, Clone, Copy)]
enum Ahead {
    /// Two per thread: room for channels of uneven cost while `each`
    /// takes each one quickly.
    TwoPerThread,
    /// One more than the threads, for the JSON document: its writer
    /// formats every channel's velocities and speeds itself, so with more
    /// than a few threads the channels wait for it whatever the room, and
    /// each channel that waits holds those numbers. (On two threads the
    /// document is written as fast as with two per thread.)
    OneSpare,
}

/// Makes every rotation channel's report of the checked `model`, in
/// `detail`, and hands it to `make` on one of the threads, at most
/// `ahead` of the one handed to `each`, which takes what `make` gives in
/// document order. An animation of over [`PARALLEL_FRAMES`] frames has its
/// channels made one at a time.
fn channels_in_order<T: Send>(
    model: &Model,
    options: &ReportOptions,
    detail: Detail,
    ahead: Ahead,
    make: impl Fn(ChannelReport) -> Result<T> + Sync,
    each: &mut dyn FnMut(T) -> Result<()>,
) -> Result<()> {
    let threads = crate::ordered::available_threads();
    for (a, anim) in model.animations().iter().enumerate() {
        let channels: Vec<&ChannelInfo> = rotation_channels(anim).collect();
        let made = |i: usize| -> Result<Option<T>> {
            channel_report(model, a, channels[i], options, detail)?
                .map(&make)
                .transpose()
        };
        let long = model.frames(a).is_some_and(|f| f.times.len() > PARALLEL_FRAMES);
        let window = match ahead {
            Ahead::TwoPerThread => 2 * threads,
            Ahead::OneSpare => threads + 1,
        };
        let (threads, window) = if long { (1, 1) } else { (threads, window) };
        crate::ordered::in_order(channels.len(), threads, window, made, |next| {
            while let Some(made) = next() {
                if let Some(made) = made? {
                    each(made)?;
                }
            }
            Ok::<(), crate::error::Error>(())
        })?;
    }
    Ok(())
}

/// The report's fields other than its channels, which depend on the
/// options alone.
fn head(options: &ReportOptions) -> Report {
    Report {
        fps: options.resample.rate.to_string(),
        space: options.resample.space.name(),
        minkowski: settings(options.resample.space),
        channels: Vec::new(),
        reduction: None,
    }
}

/// What the reduction of `model` keeps of every resampled channel, when its
/// options reduce.
pub fn reduction(model: &Model) -> Result<Option<Vec<ReducedChannel>>> {
    if model.options().reduce.is_none() {
        return Ok(None);
    }
    let mut out = Vec::new();
    for (a, anim) in model.animations().iter().enumerate() {
        let Some(frames) = model.frames(a) else { continue };
        for info in &anim.channels {
            let (Some(source), Some(r)) = (anim.samplers[info.sampler].resampled(), model.reduced(a, info.sampler))
            else {
                continue;
            };
            let (slerp, lerp) = model.reduced_errors(a, info.sampler).expect("reduced")?;
            out.push(ReducedChannel {
                animation: a,
                channel: info.channel,
                pointer: info.pointer(),
                node: info.node,
                node_name: info.node_name.clone(),
                property: source.property().name(),
                keys_input: source.times(model.asset())?.len(),
                keys_dense: frames.times.len(),
                keys: r.kept.len(),
                bound: r.bound,
                world_bound: r.world_bound,
                error_slerp: [slerp.error, slerp.time],
                error_lerp: [lerp.error, lerp.time],
            });
        }
    }
    Ok(Some(out))
}

/// The rotation channels of an animation, in document order.
fn rotation_channels(anim: &AnimationData) -> impl Iterator<Item = &ChannelInfo> {
    anim.channels.iter().filter(|c| c.property == Some(Property::Rotation))
}

/// The report of one rotation channel of animation `a`; `None` when its
/// sampler has no track.
fn channel_report(
    model: &Model,
    a: usize,
    info: &ChannelInfo,
    options: &ReportOptions,
    detail: Detail,
) -> Result<Option<ChannelReport>> {
    let anim = &model.animations()[a];
    let no_frames = std::sync::Arc::from([]);
    let seconds = model.frames(a).map_or(&no_frames, |f| &f.seconds);
    let sampler = &anim.samplers[info.sampler];
    let Some(track) = model.track(a, info.sampler).transpose()? else {
        return Ok(None);
    };
    let frames = match (sampler.resampled(), model.frames(a)) {
        (Some(_), Some(_)) => Frames::Resampled(model, a),
        _ => Frames::Keys,
    };
    let ctx = ChannelContext {
        info,
        sampler,
        track,
        seconds,
    };
    ctx.report(frames, options.resample.space, options.compare, detail)
        .map(Some)
}

/// Above this many frames per animation, a report's channels are made one
/// at a time; below it, several are made at once on all threads (the JSON
/// report's each serialised into memory) and taken in order.
const PARALLEL_FRAMES: usize = 1 << 20;

/// The fields of the JSON report before its channels.
#[derive(Serialize)]
struct JsonHead<'a> {
    keyslerp: &'a str,
    file: &'a str,
    fps: &'a str,
    space: &'static str,
    minkowski: Option<MinkowskiSettings>,
}

/// The JSON document of `report --format json` (`{keyslerp, file, fps,
/// space, minkowski, channels}`, pretty-printed), written one channel at a
/// time.
struct JsonDoc<'w> {
    out: &'w mut dyn std::io::Write,
    /// `{ … "minkowski": …` without its closing line.
    head: String,
    channels: usize,
    /// The text of the list being written, [`LIST_PIECE`] bytes at a time,
    /// reused for every list.
    text: Vec<u8>,
}

impl<'w> JsonDoc<'w> {
    fn new(file: &str, report: &Report, out: &'w mut dyn std::io::Write) -> Result<JsonDoc<'w>> {
        let head = JsonHead {
            keyslerp: env!("CARGO_PKG_VERSION"),
            file,
            fps: &report.fps,
            space: report.space,
            minkowski: report.minkowski,
        };
        let head = serde_json::to_string_pretty(&head).map_err(|e| ErrorKind::Json(e.to_string()))?;
        let head = head.strip_suffix("\n}").unwrap_or(&head).to_string();
        Ok(JsonDoc {
            out,
            head,
            channels: 0,
            text: Vec::new(),
        })
    }

    /// Writes the separator before the next channel.
    fn next(&mut self) -> Result<()> {
        if self.channels == 0 {
            write!(self.out, "{},\n  \"channels\": [\n    ", self.head)?;
        } else {
            self.out.write_all(b",\n    ")?;
        }
        self.channels += 1;
        Ok(())
    }

    /// One channel, pretty-printed at the depth it has in the document
    /// ([`CHANNEL_DEPTH`] levels in), into `out`. The key times and frame
    /// times that channels share are formatted once per thread
    /// ([`shared_series`]).
    fn serialise(c: &ChannelReport, out: impl std::io::Write) -> Result<()> {
        let mut serializer = serde_json::Serializer::with_formatter(out, Nested::at_depth(CHANNEL_DEPTH));
        let written = SeriesCache::while_active(|| c.serialize(&mut serializer));
        written.map_err(|e| ErrorKind::Json(e.to_string()))?;
        Ok(())
    }

    /// [`JsonDoc::serialise`] into memory, sized for the channel's numbers
    /// so that the buffer is rarely grown (and copied): at the depth of a
    /// channel's lists a number usually takes about 28 bytes (8 spaces,
    /// about 18 characters, `,` and a newline), 32 are reserved. The
    /// velocities and speeds are left out as numbers, moved out of `c`, and
    /// formatted only when the channel is written
    /// ([`JsonDoc::serialised_channel`]): as text they would take three and
    /// a half times the memory while the channel waits.
    fn serialise_to_vec(mut c: ChannelReport) -> Result<SerialisedChannel> {
        // The kept lists are left out (up to SHARED_SERIES_MAX numbers), and
        // so are the frame times, kept or not ([`frame_times`]).
        let kept = |n: usize| if n > SHARED_SERIES_MAX { n } else { 0 };
        let mut numbers = kept(c.key_times.len());
        if let Some(m) = &c.minkowski {
            numbers += m.key_norms.len() + m.segment_end_speed_ratio.len();
        }
        let mut bytes = Vec::with_capacity(1024 + 32 * numbers);
        // Serialised without them, each own series (the velocities and
        // speeds, and those of the comparison) leaves an empty list out
        // ([`own_series`]), given its numbers here in the order of the
        // fields.
        let own: Vec<Vec<f64>> = own_lists(&mut c).map(std::mem::take).collect();
        let (written, mut left_out) = SeriesCache::while_leaving_out(|| JsonDoc::serialise(&c, &mut bytes));
        written?;
        // Where each kept text goes: its placeholder, found in order.
        let needle = [PLACEHOLDER.as_bytes(), b",\n"].concat();
        let at: Vec<usize> = memchr::memmem::find_iter(&bytes, &needle).collect();
        let own_left_out = left_out.iter().filter(|l| matches!(l, LeftOut::Own(..))).count();
        if at.len() != left_out.len() || own_left_out != own.len() {
            // Not expected: then the channel is written whole.
            for (list, values) in own_lists(&mut c).zip(own) {
                *list = values;
            }
            let mut bytes = Vec::new();
            JsonDoc::serialise(&c, &mut bytes)?;
            return Ok(SerialisedChannel {
                bytes,
                shared: Vec::new(),
            });
        }
        let slots = left_out.iter_mut().filter_map(|l| match l {
            LeftOut::Own(values, _) => Some(values),
            LeftOut::Kept(_) | LeftOut::Frames(_) => None,
        });
        for (values, numbers) in slots.zip(own) {
            *values = numbers;
        }
        let shared = at.into_iter().zip(left_out).collect();
        Ok(SerialisedChannel { bytes, shared })
    }

    fn channel(&mut self, c: &ChannelReport) -> Result<()> {
        self.next()?;
        let mut out = std::io::BufWriter::with_capacity(1 << 16, &mut *self.out);
        JsonDoc::serialise(c, &mut out)?;
        std::io::Write::flush(&mut out)?;
        Ok(())
    }

    /// A channel already serialised by [`JsonDoc::serialise_to_vec`], with
    /// the kept texts it left out written in their places.
    fn serialised_channel(&mut self, c: &SerialisedChannel) -> Result<()> {
        self.next()?;
        let mut from = 0;
        for (at, left_out) in &c.shared {
            self.out.write_all(&c.bytes[from..*at])?;
            match left_out {
                LeftOut::Kept(text) => self.out.write_all(text.get().as_bytes())?,
                LeftOut::Own(values, depth) => write_list(values, *depth, &mut self.text, LIST_PIECE, self.out)?,
                LeftOut::Frames(values) => write_list(values, CHANNEL_DEPTH, &mut self.text, LIST_PIECE, self.out)?,
            }
            from = at + PLACEHOLDER.len();
        }
        Ok(self.out.write_all(&c.bytes[from..])?)
    }

    fn finish(self, reduction: &Option<Vec<ReducedChannel>>) -> Result<()> {
        if self.channels == 0 {
            write!(self.out, "{},\n  \"channels\": []", self.head)?;
        } else {
            self.out.write_all(b"\n  ]")?;
        }
        if let Some(reduction) = reduction {
            self.out.write_all(b",\n  \"reduction\": ")?;
            let mut serializer = serde_json::Serializer::with_formatter(&mut *self.out, Nested::at_depth(1));
            reduction
                .serialize(&mut serializer)
                .map_err(|e| ErrorKind::Json(e.to_string()))?;
        }
        self.out.write_all(b"\n}\n")?;
        self.out.flush()?;
        Ok(())
    }
}

/// Writes the report of `asset` as the JSON document of
/// `report --format json`, a channel at a time: memory holds a few
/// channels' reports, never the document. Fails, before writing anything,
/// where `resample` would.
pub fn write_json(file: &str, asset: &Asset, options: &ReportOptions, out: &mut dyn std::io::Write) -> Result<()> {
    write_json_each(file, asset, options, out, |_| Ok(()), &mut |()| Ok(())).map(drop)
}

/// [`write_json`], with each channel's report also handed to `make` on the
/// thread that made it, and what `make` gives handed to `each`, in
/// document order, just before the channel is written (as [`report_each`]
/// does).
/// Returns the report without its channels.
pub fn write_json_each<T: Send>(
    file: &str,
    asset: &Asset,
    options: &ReportOptions,
    out: &mut dyn std::io::Write,
    make: impl Fn(&ChannelReport) -> Result<T> + Sync,
    each: &mut dyn FnMut(T) -> Result<()>,
) -> Result<Report> {
    let model = Model::new(asset, &options.resample);
    model.ensure_ok()?;
    // Nothing is written before the first channel or the end.
    let mut doc = JsonDoc::new(file, &head(options), out)?;
    let serialised = |c: ChannelReport| -> Result<(T, SerialisedChannel)> {
        let made = make(&c)?;
        Ok((made, JsonDoc::serialise_to_vec(c)?))
    };
    let mut write = |(made, channel): (T, SerialisedChannel)| {
        // Before the channel: a first `each` that fails leaves the
        // document unwritten.
        each(made)?;
        doc.serialised_channel(&channel)
    };
    channels_in_order(&model, options, Detail::Full, Ahead::OneSpare, serialised, &mut write)?;
    SeriesCache::forget();
    let report = Report {
        reduction: reduction(&model)?,
        ..head(options)
    };
    doc.finish(&report.reduction)?;
    Ok(report)
}

/// The report as the JSON document of `report --format json`.
pub fn to_json(file: &str, report: &Report) -> String {
    let mut out = Vec::new();
    let mut doc = JsonDoc::new(file, report, &mut out).expect("plain data serializes");
    for c in &report.channels {
        doc.channel(c).expect("plain data serializes into memory");
    }
    SeriesCache::forget();
    doc.finish(&report.reduction)
        .expect("plain data serializes into memory");
    String::from_utf8(out).expect("JSON is UTF-8")
}

/// How deep a channel's object lies in the report document (inside the
/// root object and its `channels` array).
const CHANNEL_DEPTH: usize = 2;

/// Lists longer than this are formatted each time rather than kept as
/// text: the frame times of a clip near the frame cap would take hundreds
/// of megabytes.
const SHARED_SERIES_MAX: usize = 1 << 16;

/// A channel serialised into memory, without the kept texts of the lists it
/// shares with other channels and the texts of its own longest lists: each
/// goes where its [`PLACEHOLDER`] starts.
struct SerialisedChannel {
    bytes: Vec<u8>,
    shared: Vec<(usize, LeftOut)>,
}

/// A list left out of a serialised channel.
enum LeftOut {
    /// Kept and shared with other channels ([`shared_series`]).
    Kept(Shared),
    /// The channel's own numbers ([`own_series`], [`compared_series`]),
    /// formatted by [`write_list`] when the channel is written, as a field
    /// of the object that many levels into the document.
    Own(Vec<f64>, usize),
    /// Frame times too many to keep ([`frame_times`]), formatted likewise.
    Frames(std::sync::Arc<[f64]>),
}

/// The JSON text of float lists written as a channel's field
/// ([`shared_series`]), the latest few, kept for every thread
/// ([`SeriesCache::texts`]); active on a thread only while
/// [`JsonDoc::serialise`] writes a channel there, whose fields are at a
/// known depth.
struct SeriesCache {
    active: bool,
    /// While [`SeriesCache::while_leaving_out`] runs: the texts left out
    /// of the channel, in order, each written as [`PLACEHOLDER`].
    left_out: Option<Vec<LeftOut>>,
}

/// The JSON text of a list, kept by [`SeriesCache`] and shared by the
/// serialised channels that leave it out ([`SerialisedChannel`]).
type Shared = std::sync::Arc<serde_json::value::RawValue>;

/// What a serialised channel has where it leaves out a kept list: a JSON
/// number no list or number of the report is written as, and, since the
/// lists are never a channel's last field, always followed by `,` and a
/// newline, which no JSON string holds unescaped.
const PLACEHOLDER: &str = "-0.0e-99999";

impl SeriesCache {
    /// Distinct lists kept: an animation's frame times and a few inputs.
    const ENTRIES: usize = 4;

    thread_local! {
        static CACHE: std::cell::RefCell<SeriesCache> = const {
            std::cell::RefCell::new(SeriesCache { active: false, left_out: None })
        };
    }

    /// Each list and its text, most recent last: one copy for all threads.
    fn texts() -> std::sync::MutexGuard<'static, Vec<(Vec<f64>, Shared)>> {
        static TEXTS: std::sync::Mutex<Vec<(Vec<f64>, Shared)>> = std::sync::Mutex::new(Vec::new());
        // Nothing panics while the lock is held: the list stays whole.
        TEXTS.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Lets go of every kept text, once a document is written.
    fn forget() {
        SeriesCache::texts().clear();
    }

    /// The text kept for a list equal to `values` (bit for bit), made most
    /// recent.
    fn kept(values: &[f64]) -> Option<Shared> {
        let mut texts = SeriesCache::texts();
        let same = |kept: &[f64]| {
            kept.len() == values.len() && kept.iter().zip(values).all(|(a, b)| a.to_bits() == b.to_bits())
        };
        let i = texts.iter().position(|(kept, _)| same(kept))?;
        let entry = texts.remove(i);
        let text = entry.1.clone();
        texts.push(entry);
        Some(text)
    }

    /// Runs `f` with the cache active on this thread.
    fn while_active<T>(f: impl FnOnce() -> T) -> T {
        struct Deactivate;
        impl Drop for Deactivate {
            fn drop(&mut self) {
                SeriesCache::CACHE.with(|c| c.borrow_mut().active = false);
            }
        }
        SeriesCache::CACHE.with(|c| c.borrow_mut().active = true);
        let _deactivate = Deactivate;
        f()
    }

    /// Runs `f` with the cache active on this thread and every kept text
    /// left out of what it writes ([`PLACEHOLDER`] in its place); returns
    /// the texts left out, in order.
    fn while_leaving_out<T>(f: impl FnOnce() -> T) -> (T, Vec<LeftOut>) {
        struct Stop;
        impl Drop for Stop {
            fn drop(&mut self) {
                SeriesCache::CACHE.with(|c| c.borrow_mut().left_out = None);
            }
        }
        SeriesCache::CACHE.with(|c| c.borrow_mut().left_out = Some(Vec::new()));
        let stop = Stop;
        let value = SeriesCache::while_active(f);
        let left_out = SeriesCache::CACHE.with(|c| c.borrow_mut().left_out.take().unwrap_or_default());
        drop(stop);
        (value, left_out)
    }

    /// Serialises `values`, a field of a channel, as the text kept for an
    /// equal list (bit for bit), formatted now and kept if there is none.
    /// Hands `serializer` back when the cache is not active or the list is
    /// too long to keep.
    fn serialize<S: serde::Serializer>(
        values: &[f64],
        serializer: S,
    ) -> std::result::Result<std::result::Result<S::Ok, S::Error>, S> {
        if values.len() > SHARED_SERIES_MAX {
            return Err(serializer);
        }
        if !SeriesCache::CACHE.with(|c| c.borrow().active) {
            return Err(serializer);
        }
        let text = match SeriesCache::kept(values) {
            Some(text) => text,
            None => {
                // Formatted exactly as the channel's serializer would at the
                // depth of its fields, outside the lock.
                let mut bytes = Vec::with_capacity(24 * values.len() + 16);
                let mut nested =
                    serde_json::Serializer::with_formatter(&mut bytes, Nested::at_depth(CHANNEL_DEPTH + 1));
                let text = values
                    .serialize(&mut nested)
                    .ok()
                    .and_then(|()| String::from_utf8(bytes).ok())
                    .and_then(|text| serde_json::value::RawValue::from_string(text).ok())
                    .map(Shared::from);
                let Some(text) = text else {
                    return Err(serializer);
                };
                let mut texts = SeriesCache::texts();
                if texts.len() == SeriesCache::ENTRIES {
                    texts.remove(0);
                }
                texts.push((values.to_vec(), text.clone()));
                text
            }
        };
        if SeriesCache::leaving_out() {
            return SeriesCache::leave_out(LeftOut::Kept(text), serializer);
        }
        Ok(text.serialize(serializer))
    }

    /// Whether texts are being left out ([`SeriesCache::while_leaving_out`]).
    fn leaving_out() -> bool {
        SeriesCache::CACHE.with(|c| c.borrow().left_out.is_some())
    }

    /// Leaves `text` out: records it and writes [`PLACEHOLDER`] in its
    /// place. Hands `serializer` back if the placeholder cannot be made.
    fn leave_out<S: serde::Serializer>(
        text: LeftOut,
        serializer: S,
    ) -> std::result::Result<std::result::Result<S::Ok, S::Error>, S> {
        let Ok(placeholder) = serde_json::value::RawValue::from_string(PLACEHOLDER.to_string()) else {
            return Err(serializer);
        };
        SeriesCache::CACHE.with(|c| c.borrow_mut().left_out.get_or_insert_with(Vec::new).push(text));
        Ok(placeholder.serialize(serializer))
    }
}

/// A channel's own series, in the order they are serialised: its
/// velocities and speeds ([`own_series`]), then those of its comparison
/// ([`compared_series`]).
fn own_lists(c: &mut ChannelReport) -> impl Iterator<Item = &mut Vec<f64>> {
    let compared = c.compare.as_mut().map(|k| [&mut k.velocity, &mut k.speed_deg_per_s]);
    [&mut c.velocity, &mut c.speed_deg_per_s]
        .into_iter()
        .chain(compared.into_iter().flatten())
}

/// Serialises a channel's velocities or speeds, a number per frame: while
/// [`JsonDoc::serialise_to_vec`] writes the channel, left out, to be
/// formatted by [`write_list`] and written in their place; otherwise as any
/// list. (serde_json's machinery for each element of a list costs about as
/// much as formatting the number.)
fn own_series<S: serde::Serializer>(values: &[f64], serializer: S) -> std::result::Result<S::Ok, S::Error> {
    left_out_series(values, CHANNEL_DEPTH, serializer)
}

/// [`own_series`] for the velocities and speeds of a channel's comparison,
/// a field one level further in.
fn compared_series<S: serde::Serializer>(values: &[f64], serializer: S) -> std::result::Result<S::Ok, S::Error> {
    left_out_series(values, CHANNEL_DEPTH + 1, serializer)
}

/// [`own_series`] for a field of an object `depth` levels in.
fn left_out_series<S: serde::Serializer>(
    values: &[f64],
    depth: usize,
    serializer: S,
) -> std::result::Result<S::Ok, S::Error> {
    if !SeriesCache::leaving_out() {
        return values.serialize(serializer);
    }
    // `serialise_to_vec` has moved the numbers out, and gives them back.
    match SeriesCache::leave_out(LeftOut::Own(Vec::new(), depth), serializer) {
        Ok(written) => written,
        Err(serializer) => values.serialize(serializer),
    }
}

/// The size of the pieces [`write_list`] writes a list in.
const LIST_PIECE: usize = 1 << 16;

/// Writes to `out` the bytes a list of numbers, a field of an object
/// `depth` levels into the document, is written as by the channel's
/// serializer ([`Nested`]): serde_json's pretty layout, each number as
/// serde_json writes it (zmij's shortest form that reads back the same,
/// `null` where not finite) on its own line. The text is made in `buffer`,
/// and written whenever it holds `piece` bytes or more; the buffer is left
/// empty.
fn write_list(
    values: &[f64],
    depth: usize,
    buffer: &mut Vec<u8>,
    piece: usize,
    out: &mut dyn std::io::Write,
) -> std::io::Result<()> {
    // A number's comma, line break and indentation (two spaces a level,
    // the list two levels in from the object); the closing bracket goes
    // one level out.
    let line = [b",\n".as_slice(), &b" ".repeat(2 * (depth + 2))].concat();
    let line = line.as_slice();
    let closing = &line[1..line.len() - 2];
    buffer.clear();
    if values.is_empty() {
        return out.write_all(b"[]");
    }
    // Room for a piece and the line that completes it: the buffer is never
    // grown while the list is written.
    buffer.reserve(piece + line.len() + 24);
    fn text(buffer: &mut zmij::Buffer, v: f64) -> &[u8] {
        if v.is_finite() {
            buffer.format_finite(v).as_bytes()
        } else {
            b"null"
        }
    }
    // Each number is copied out of its buffer only after the next one is
    // formatted into the other: zmij stores a number in pieces, and a copy
    // that reads them back at once, straight after, waits for the stores
    // to reach the cache (store-to-load forwarding fails).
    let (mut x, mut y) = (zmij::Buffer::new(), zmij::Buffer::new());
    let mut values = values.iter();
    let mut before = &line[1..];
    let mut put = |buffer: &mut Vec<u8>, number: &[u8]| -> std::io::Result<()> {
        buffer.extend_from_slice(before);
        buffer.extend_from_slice(number);
        before = line;
        if buffer.len() >= piece {
            out.write_all(buffer)?;
            buffer.clear();
        }
        Ok(())
    };
    buffer.push(b'[');
    let mut a = text(&mut x, *values.next().expect("not empty"));
    loop {
        let Some(&v) = values.next() else {
            put(buffer, a)?;
            break;
        };
        let b = text(&mut y, v);
        put(buffer, a)?;
        let Some(&v) = values.next() else {
            put(buffer, b)?;
            break;
        };
        a = text(&mut x, v);
        put(buffer, b)?;
    }
    buffer.extend_from_slice(closing);
    buffer.push(b']');
    out.write_all(buffer)?;
    buffer.clear();
    Ok(())
}

/// Serialises a channel's key times or frame times: while
/// [`JsonDoc::serialise`] writes the channel, as the text kept for an equal
/// list ([`SeriesCache`]), so that the lists channels share are formatted
/// once; otherwise as any list.
fn shared_series<S: serde::Serializer>(values: &[f64], serializer: S) -> std::result::Result<S::Ok, S::Error> {
    match SeriesCache::serialize(values, serializer) {
        Ok(written) => written,
        Err(serializer) => values.serialize(serializer),
    }
}

/// Serialises a channel's frame times: while [`JsonDoc::serialise_to_vec`]
/// writes the channel, a list too long to keep ([`SHARED_SERIES_MAX`]) is
/// left out, to be formatted by [`write_list`] in its place as the
/// velocities are; otherwise as [`shared_series`].
fn frame_times<S: serde::Serializer>(
    values: &std::sync::Arc<[f64]>,
    serializer: S,
) -> std::result::Result<S::Ok, S::Error> {
    if values.len() <= SHARED_SERIES_MAX || !SeriesCache::leaving_out() {
        return shared_series(values, serializer);
    }
    match SeriesCache::leave_out(LeftOut::Frames(values.clone()), serializer) {
        Ok(written) => written,
        Err(serializer) => values[..].serialize(serializer),
    }
}

/// serde_json's pretty layout (two spaces per level) for a value that
/// starts `depth` levels into a document: the bytes `to_writer_pretty`
/// writes, with every line after the first indented `depth` levels more.
struct Nested {
    depth: usize,
    has_value: bool,
}

impl Nested {
    fn at_depth(depth: usize) -> Nested {
        Nested {
            depth,
            has_value: false,
        }
    }

    fn line<W: ?Sized + std::io::Write>(&self, out: &mut W, separator: &[u8]) -> std::io::Result<()> {
        // ",\n" or "\n" and the indentation in one write where they fit.
        const LINE: &[u8; 66] = b",\n                                                                ";
        let indent = 2 * self.depth;
        let line = match separator {
            b",\n" => LINE.get(..2 + indent),
            b"\n" => LINE.get(1..2 + indent),
            _ => None,
        };
        if let Some(line) = line {
            return out.write_all(line);
        }
        const SPACES: &[u8; 64] = &[b' '; 64];
        out.write_all(separator)?;
        let mut indent = indent;
        while indent > 0 {
            let n = indent.min(SPACES.len());
            out.write_all(&SPACES[..n])?;
            indent -= n;
        }
        Ok(())
    }

    fn open<W: ?Sized + std::io::Write>(&mut self, out: &mut W, bracket: &[u8]) -> std::io::Result<()> {
        self.depth += 1;
        self.has_value = false;
        out.write_all(bracket)
    }

    fn close<W: ?Sized + std::io::Write>(&mut self, out: &mut W, bracket: &[u8]) -> std::io::Result<()> {
        self.depth -= 1;
        if self.has_value {
            self.line(out, b"\n")?;
        }
        out.write_all(bracket)
    }
}

impl serde_json::ser::Formatter for Nested {
    fn begin_array<W: ?Sized + std::io::Write>(&mut self, out: &mut W) -> std::io::Result<()> {
        self.open(out, b"[")
    }

    fn end_array<W: ?Sized + std::io::Write>(&mut self, out: &mut W) -> std::io::Result<()> {
        self.close(out, b"]")
    }

    fn begin_array_value<W: ?Sized + std::io::Write>(&mut self, out: &mut W, first: bool) -> std::io::Result<()> {
        self.line(out, if first { b"\n" } else { b",\n" })
    }

    fn end_array_value<W: ?Sized + std::io::Write>(&mut self, _: &mut W) -> std::io::Result<()> {
        self.has_value = true;
        Ok(())
    }

    fn begin_object<W: ?Sized + std::io::Write>(&mut self, out: &mut W) -> std::io::Result<()> {
        self.open(out, b"{")
    }

    fn end_object<W: ?Sized + std::io::Write>(&mut self, out: &mut W) -> std::io::Result<()> {
        self.close(out, b"}")
    }

    fn begin_object_key<W: ?Sized + std::io::Write>(&mut self, out: &mut W, first: bool) -> std::io::Result<()> {
        self.line(out, if first { b"\n" } else { b",\n" })
    }

    fn begin_object_value<W: ?Sized + std::io::Write>(&mut self, out: &mut W) -> std::io::Result<()> {
        out.write_all(b": ")
    }

    fn end_object_value<W: ?Sized + std::io::Write>(&mut self, _: &mut W) -> std::io::Result<()> {
        self.has_value = true;
        Ok(())
    }
}

/// Which frames a channel's profile is made of.
enum Frames<'m> {
    /// The keys: a channel `resample` keeps as it is.
    Keys,
    /// The dense frames of animation `a` of the model, as `resample`
    /// writes them.
    Resampled(&'m Model<'m>, usize),
    /// Dense frames on the animation's grid in another space.
    InSpace(Space),
}

/// One rotation channel and the frame times of its animation.
struct ChannelContext<'a> {
    info: &'a ChannelInfo,
    sampler: &'a SamplerData,
    /// Its track, whose key times go into the report.
    track: Track,
    seconds: &'a std::sync::Arc<[f64]>,
}

impl ChannelContext<'_> {
    /// The frame times, velocity profile and rotation report of this
    /// channel's `frames`. Dense frames are scanned as they are made, a run
    /// of float32 frames at a time, and never held.
    fn profile(
        &self,
        frames: Frames,
        detail: Detail,
    ) -> Result<(std::sync::Arc<[f64]>, VelocityProfile, RotationReport)> {
        let keep = detail == Detail::Full;
        let capacity = if keep { self.seconds.len() } else { 0 };
        let mut velocity = Vec::with_capacity(capacity);
        let mut speed_deg_per_s = Vec::with_capacity(capacity);
        let mut stats = [StatsScan::default(); 2];
        let mut put = |v, s| {
            if keep {
                velocity.push(v);
                speed_deg_per_s.push(s);
            } else {
                stats[0].push(v);
                stats[1].push(s);
            }
        };
        let mut scan = ProfileScan::default();
        let mut each = |run: &[f32]| scan.push_float32(&self.seconds[..], run, &mut put);
        let (info, track) = (self.info, &self.track);
        let rotation = match frames {
            Frames::Keys => {
                // Kept as it is: the frames are the keys, sign-aligned for V.
                let mut values: Vec<f64> = (0..track.times().len()).flat_map(|i| track.value(i).to_vec()).collect();
                crate::track::make_sign_continuous(&mut values);
                let mut profile = velocity_profile(track.times(), &unit_frames(&values));
                if !keep {
                    (profile.velocity, profile.speed_deg_per_s) = (Vec::new(), Vec::new());
                }
                return Ok((track.times().into(), profile, RotationReport::default()));
            }
            Frames::Resampled(model, a) => {
                let scanned = model.scan(a, info.sampler, track, &mut each);
                scanned.expect("a resampled channel with a grid")?.0
            }
            Frames::InSpace(space) => {
                let (plan, rotation) = track.rotation_segments(space).map_err(|e| channel_error(info, e))?;
                float32_frames(track, &plan, &self.seconds[..], &mut each).map_err(|e| channel_error(info, e))?;
                rotation
            }
        };
        scan.finish(&mut put);
        let profile = if keep {
            VelocityProfile::of(velocity, speed_deg_per_s)
        } else {
            VelocityProfile {
                velocity,
                speed_deg_per_s,
                velocity_stats: stats[0].finish(),
                speed_stats: stats[1].finish(),
            }
        };
        Ok((self.seconds.clone(), profile, rotation))
    }

    /// The report of the channel, whose frames are `frames`.
    fn report(self, frames: Frames, space: Space, compare: bool, detail: Detail) -> Result<ChannelReport> {
        let (info, track) = (self.info, &self.track);
        let keys = track.rotation_keys();
        let KeyStats {
            sign_flips,
            max_step_deg,
            half_turns,
            ..
        } = key_stats(&keys);
        let (times, profile, rotation) = self.profile(frames, detail)?;
        let minkowski = match (space, rotation.axis) {
            (Space::Minkowski(_), Some(axis)) if track.interpolation() == Interpolation::Linear => {
                let norms = key_norms(&keys, axis);
                let mut invalid = vec![false; keys.len().saturating_sub(1)];
                for s in &rotation.invalid_segments {
                    if let Some(invalid) = invalid.get_mut(s.segment) {
                        *invalid = true;
                    }
                }
                let ratio = invalid
                    .iter()
                    .enumerate()
                    .map(|(i, &invalid)| (!invalid).then(|| norms[i] / norms[i + 1]))
                    .collect();
                Some(MinkowskiChannel {
                    axis: axis.name(),
                    key_norms: norms,
                    segment_end_speed_ratio: ratio,
                    euclidean_fallbacks: rotation.euclidean_fallbacks,
                })
            }
            _ => None,
        };
        let compare = if compare {
            let other = other_space(space);
            let frames = match self.sampler.resampled() {
                Some(_) => Frames::InSpace(other),
                None => Frames::Keys,
            };
            let (_, p, _) = self.profile(frames, detail)?;
            Some(Comparison {
                space: other.name(),
                speed_stats: p.speed_stats,
                velocity: p.velocity,
                speed_deg_per_s: p.speed_deg_per_s,
            })
        } else {
            None
        };
        let interpolation = track.interpolation().name();
        let key_times = self.track.into_times();
        let channel = ChannelReport {
            animation: info.animation,
            animation_name: info.animation_name.clone(),
            channel: info.channel,
            pointer: info.pointer(),
            node: info.node.unwrap_or_default(),
            node_name: info.node_name.clone(),
            sampler: info.sampler,
            interpolation,
            keys: key_times.len(),
            time_range: [key_times[0], key_times[key_times.len() - 1]],
            sign_flips: sign_flips.len(),
            max_key_step_deg: max_step_deg,
            half_turn_segments: half_turns.len(),
            frames: times.len(),
            velocity: profile.velocity,
            speed_deg_per_s: profile.speed_deg_per_s,
            velocity_stats: profile.velocity_stats,
            speed_stats: profile.speed_stats,
            times,
            key_times,
            minkowski,
            compare,
        };
        Ok(match detail {
            Detail::Full => channel,
            Detail::Summary => channel.summary(),
        })
    }
}

/// The report as text: one block per rotation channel.
pub fn to_text(file: &str, report: &Report) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let space = match &report.minkowski {
        Some(m) => format!(
            "minkowski (timelike axis {}, hemisphere {}, on invalid {})",
            m.timelike_axis, m.hemisphere, m.on_invalid
        ),
        None => "euclidean".to_string(),
    };
    let _ = writeln!(
        out,
        "{file}: {} rotation channel(s) at {} fps, {space}",
        report.channels.len(),
        report.fps
    );
    for c in &report.channels {
        let name = c.node_name.as_ref().map(|n| format!(" {n:?}")).unwrap_or_default();
        let _ = writeln!(out, "{} node {}{name} {}", c.pointer, c.node, c.interpolation);
        let _ = writeln!(
            out,
            "  keys: {} from {} s to {} s, {} sign flip(s), largest step {:.3}°, {} half turn(s)",
            c.keys, c.time_range[0], c.time_range[1], c.sign_flips, c.max_key_step_deg, c.half_turn_segments
        );
        let ratio = |s: &Stats| s.max_over_min.map_or("-".to_string(), |r| format!("{r:.4}"));
        let _ = writeln!(
            out,
            "  frames: {}, speed {:.3} / {:.3} / {:.3} °/s (min / mean / max, max/min {}), V {:.6} / {:.6} / {:.6} (max/min {})",
            c.frames,
            c.speed_stats.min,
            c.speed_stats.mean,
            c.speed_stats.max,
            ratio(&c.speed_stats),
            c.velocity_stats.min,
            c.velocity_stats.mean,
            c.velocity_stats.max,
            ratio(&c.velocity_stats)
        );
        if let Some(m) = &c.minkowski {
            let norms: Vec<String> = m.key_norms.iter().map(|n| format!("{n:.4}")).collect();
            let ratios: Vec<String> = m
                .segment_end_speed_ratio
                .iter()
                .map(|r| r.map_or("euclidean".to_string(), |r| format!("{r:.4}")))
                .collect();
            let _ = writeln!(out, "  minkowski: axis {}, |N| at keys [{}]", m.axis, norms.join(", "));
            let _ = writeln!(out, "  end-speed ratio per segment: [{}]", ratios.join(", "));
        }
        if let Some(cmp) = &c.compare {
            let _ = writeln!(
                out,
                "  {}: speed {:.3} / {:.3} / {:.3} °/s",
                cmp.space, cmp.speed_stats.min, cmp.speed_stats.mean, cmp.speed_stats.max
            );
        }
    }
    if let Some(reduction) = &report.reduction {
        let (dense, kept): (usize, usize) = reduction
            .iter()
            .fold((0, 0), |(d, k), r| (d + r.keys_dense, k + r.keys));
        let _ = writeln!(out, "reduction: {dense} dense keys to {kept}");
        for r in reduction {
            let node = match (r.node, &r.node_name) {
                (Some(n), Some(name)) => format!(" node {n} {name:?}"),
                (Some(n), None) => format!(" node {n}"),
                _ => String::new(),
            };
            let world = r
                .world_bound
                .map_or(String::new(), |w| format!(", world share {w:.3e}"));
            let _ = writeln!(
                out,
                "  {}{node} {}: keys {} input, {} dense, {} kept; largest error {:.3e} slerp (t = {} s), {:.3e} lerp (t = {} s), bound {:.3e}{world}",
                r.pointer,
                r.property,
                r.keys_input,
                r.keys_dense,
                r.keys,
                r.error_slerp[0],
                r.error_slerp[1] as f32,
                r.error_lerp[0],
                r.error_lerp[1] as f32,
                r.bound
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn nested_layout_is_the_pretty_layout_indented() {
        let value = json!({
            "a": [1, 2.5, {"b": [], "c": {}}],
            "d": {"e": [[true, null], "x"], "f": {"g": -0.0}},
            "h": []
        });
        let pretty = serde_json::to_string_pretty(&value).unwrap();
        for depth in [0, 1, 2, 40] {
            let mut out = Vec::new();
            let mut serializer = serde_json::Serializer::with_formatter(&mut out, Nested::at_depth(depth));
            value.serialize(&mut serializer).unwrap();
            let want = pretty.replace('\n', &format!("\n{}", "  ".repeat(depth)));
            assert_eq!(String::from_utf8(out).unwrap(), want, "depth {depth}");
        }
    }

    #[test]
    fn a_list_formatted_apart_is_what_the_channel_serializer_writes() {
        // Every kind of number serde_json writes differently: integers,
        // exponents either way, −0, subnormals, the extremes, non-finite.
        let numbers = [
            0.0,
            -0.0,
            1.0,
            -2.5,
            0.1,
            1.0 / 3.0,
            1e21,
            1e-7,
            123456789.0,
            5e-324,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut lists: Vec<Vec<f64>> = vec![vec![], vec![7.0], numbers[..2].to_vec(), numbers.to_vec()];
        lists.push(
            (0..500)
                .map(|i| libm::sin(i as f64 * 0.618_033_988_749_895) * 10f64.powi(i % 40 - 20))
                .collect(),
        );
        for (values, depth) in lists.iter().flat_map(|v| [(v, CHANNEL_DEPTH), (v, CHANNEL_DEPTH + 1)]) {
            // As a field of an object that many levels in: `{"f": [...]}`.
            let mut out = Vec::new();
            let mut serializer = serde_json::Serializer::with_formatter(&mut out, Nested::at_depth(depth));
            std::collections::BTreeMap::from([("f", values)])
                .serialize(&mut serializer)
                .unwrap();
            let field = format!("{{\n{}\"f\": ", "  ".repeat(depth + 1));
            let closing = format!("\n{}}}", "  ".repeat(depth));
            let want = String::from_utf8(out).unwrap();
            let want = want
                .strip_prefix(&field)
                .and_then(|w| w.strip_suffix(&closing))
                .unwrap();
            // Written in pieces of every size, through a buffer that holds
            // something to begin with.
            for piece in [1, 7, 100, LIST_PIECE] {
                let (mut buffer, mut text) = (b"left over".to_vec(), Vec::new());
                write_list(values, depth, &mut buffer, piece, &mut text).unwrap();
                assert_eq!(
                    String::from_utf8(text).unwrap(),
                    want,
                    "{values:?} {depth} levels in, pieces of {piece}"
                );
                assert!(buffer.is_empty());
            }
        }
    }
}
