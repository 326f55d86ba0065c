//! The `check` gate: findings about an asset's animations, for CI.
//!
//! Every problem of the asset's [`Model`] (everything `resample` refuses
//! with the same options) is an error finding with the same JSON path and
//! message, so a check that passes means `resample` succeeds. Warnings come
//! from the keys as stored (non-unit rotations, sign flips, half turns) and
//! from the frames `resample` would write (Minkowski segments interpolated
//! by Euclidean slerp); `over-speed` is the gate's own limit.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::analysis::{ProfileScan, key_stats};
pub use crate::code::{Code, Severity};
use crate::error::Result;
use crate::gltf_io::{
    Asset, ChannelInfo, MAX_SEGMENTS_LISTED, Model, Problem, ReadRoots, ResampleOptions, SamplerData, TrackSource,
    more_segments,
};
use crate::json_path::JsonPath;
use crate::reduce::Reduction;
use crate::resample::KeyTimes;
use crate::track::{Interpolation, OnInvalid, Property, Space};

/// Tolerance on |q| − 1 for `non-unit-key`.
pub const UNIT_TOLERANCE: f64 = 1e-3;

/// One finding.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Finding {
    /// What was found.
    pub code: Code,
    /// Its severity.
    pub severity: Severity,
    /// JSON path of the member, sampler or channel concerned.
    pub pointer: JsonPath,
    /// The node animated, if any.
    pub node: Option<usize>,
    /// Its name.
    pub node_name: Option<String>,
    /// Time of the (first) occurrence, seconds.
    pub time: Option<f64>,
    /// What was found; for errors, the message `resample` gives.
    pub message: String,
    /// Allowed for this file by an allow rule: listed, but does not fail.
    pub allowed: bool,
}

impl Finding {
    fn new(
        code: Code,
        pointer: JsonPath,
        channel: Option<&ChannelInfo>,
        time: Option<f64>,
        message: String,
    ) -> Finding {
        Finding {
            code,
            severity: code.severity(),
            pointer,
            node: channel.and_then(|c| c.node),
            node_name: channel.and_then(|c| c.node_name.clone()),
            time,
            message,
            allowed: false,
        }
    }

    /// The error finding of one of the model's problems.
    fn of_problem(p: &Problem) -> Finding {
        Finding {
            code: p.code,
            severity: p.code.severity(),
            pointer: p.error.pointer.clone().unwrap_or_default(),
            node: p.node,
            node_name: p.node_name.clone(),
            time: p.time,
            message: p.error.message(),
            allowed: false,
        }
    }
}

/// Options for [`check_asset`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CheckOptions {
    /// Frame rate and space, as for `resample`.
    pub resample: ResampleOptions,
    /// Angular speed limit, degrees per second.
    pub max_deg_per_s: Option<f64>,
}

/// Checks every animation of `asset`: the model's problems as error
/// findings, then warnings and speed limits per animation. The samplers and
/// channels are checked on every thread ([`crate::available_threads`]), and
/// their findings taken in order: they do not depend on the threads.
pub fn check_asset(asset: &Asset, options: &CheckOptions) -> Vec<Finding> {
    check_asset_on(asset, options, crate::ordered::available_threads())
}

/// [`check_asset`] on `threads` threads (at least one), for a caller that
/// checks several files at once and shares the cores among them.
pub fn check_asset_on(asset: &Asset, options: &CheckOptions, threads: usize) -> Vec<Finding> {
    check_model(&Model::new_on(asset, &options.resample, threads), options, threads)
}

/// [`check_asset_on`] on the asset's model, made with `options.resample`.
fn check_model(model: &Model, options: &CheckOptions, threads: usize) -> Vec<Finding> {
    let threads = threads.max(1);
    let asset = model.asset();
    let mut findings: Vec<Finding> = model.problems().iter().map(Finding::of_problem).collect();
    for (a, anim) in model.animations().iter().enumerate() {
        for info in &anim.channels {
            if let Some(pointer) = &info.unknown_pointer {
                findings.push(Finding::new(
                    Code::UnknownPointer,
                    info.pointer(),
                    Some(info),
                    None,
                    format!("KHR_animation_pointer {pointer:?} is not a property the extension lists as animatable; the channel is kept as it is"),
                ));
            }
        }
        // The keys of each sampler, then the frames of each resampled
        // rotation, each item's findings made on a thread and taken in
        // order.
        let rotations: Vec<_> = anim.resampled_rotations().collect();
        let samplers = anim.samplers.len();
        let made = |i: usize| {
            let mut found = Vec::new();
            match i.checked_sub(samplers) {
                None => key_findings(&mut found, model, a, &anim.samplers[i]),
                Some(r) => frame_findings(&mut found, model, a, rotations[r], options),
            }
            found
        };
        crate::ordered::each_in_order(samplers + rotations.len(), threads, made, |found| {
            findings.extend(found)
        });
    }
    if let Some(allow) = asset
        .json()
        .get("extras")
        .and_then(|e| e.pointer("/keyslerp/allow"))
        .and_then(|a| a.as_array())
    {
        let codes: Vec<Code> = allow.iter().filter_map(|c| c.as_str()?.parse().ok()).collect();
        // An asset may allow its own warnings, never its errors.
        for f in &mut findings {
            f.allowed |= f.severity < Severity::Error && codes.contains(&f.code);
        }
    }
    findings
}

/// Warnings about the keys of a sampler as stored.
fn key_findings(findings: &mut Vec<Finding>, model: &Model, a: usize, sampler: &SamplerData) {
    let anim = &model.animations()[a];
    let Some(source) = sampler.track().filter(|t| t.property() == Property::Rotation) else {
        return;
    };
    // A track that cannot be read again is an error finding already.
    let Ok((track, norms)) = source.load_with_lengths(model.asset()) else {
        return;
    };
    let output = anim.pointer().field("samplers").index(sampler.index).field("output");
    let channel = anim.channel_of(sampler.index);
    let key_time = |k: usize| track.times().get(k).copied();
    let off: Vec<usize> = (0..norms.len())
        .filter(|&k| (norms[k] - 1.0).abs() > UNIT_TOLERANCE)
        .collect();
    if let Some(&first) = off.first() {
        let worst = off.iter().map(|&k| (norms[k] - 1.0).abs()).fold(0.0, f64::max);
        findings.push(Finding::new(
            Code::NonUnitKey,
            output.clone(),
            channel,
            key_time(first),
            format!(
                "{} of {} rotation keys are not unit length (first: key {first}, length {:.6}; largest deviation {worst:.3e})",
                off.len(),
                norms.len(),
                norms[first]
            ),
        ));
    }
    let keys = track.rotation_keys();
    let stats = key_stats(&keys);
    if let Some(&first) = stats.sign_flips.first() {
        findings.push(Finding::new(
            Code::SignFlip,
            output.clone(),
            channel,
            key_time(first),
            format!(
                "{} pair(s) of consecutive keys lie in opposite hemispheres (first: keys {first}→{}); players that lerp components turn the long way there",
                stats.sign_flips.len(),
                first + 1
            ),
        ));
    }
    if track.interpolation() == Interpolation::Linear {
        for &(i, step_deg) in &stats.half_turns {
            findings.push(Finding::new(
                Code::HalfTurn,
                output.clone(),
                channel,
                key_time(i),
                format!(
                    "keys {i}→{} are {:.3}° apart: which way slerp turns depends on the stored signs",
                    i + 1,
                    step_deg
                ),
            ));
        }
    }
}

/// Findings about the frames `resample` writes for a resampled rotation
/// channel of animation `a`, as [`crate::gltf_io::AnimationData::resampled_rotations`]
/// gives it.
fn frame_findings(
    findings: &mut Vec<Finding>,
    model: &Model,
    a: usize,
    (info, sampler, source): (&ChannelInfo, &SamplerData, &TrackSource),
    options: &CheckOptions,
) {
    // Segments interpolated by Euclidean slerp: only where the options
    // allow them (where they refuse, the model's problems name them).
    let fallbacks = matches!(options.resample.space, Space::Minkowski(m) if m.on_invalid == OnInvalid::Euclidean);
    if !fallbacks && options.max_deg_per_s.is_none() {
        return;
    }
    // Read once for both kinds of finding; a track that cannot be read
    // again is an error finding already.
    let Ok(track) = source.load(model.asset()) else {
        return;
    };
    // With a speed limit the frames are made anyway, and with them the
    // segments' report; they are scanned as they are made, never held.
    // A track that cannot be evaluated is an error finding already.
    let frames = model.frames(a);
    let speed = options.max_deg_per_s.zip(frames).and_then(|(limit, frames)| {
        let mut over = OverSpeed::new(limit);
        let mut scan = ProfileScan::default();
        let mut put = |_, speed| over.add(speed);
        let scanned = model.scan(a, sampler.index, &track, |run| {
            scan.push_float32(&frames.seconds, run, &mut put)
        });
        scan.finish(&mut put);
        Some((scanned?.ok()?.0, over))
    });
    let report = match &speed {
        Some((report, _)) => Some(report.clone()),
        None if fallbacks => model.rotation_report(a, sampler.index, &track),
        None => None,
    };
    if let Some(report) = report
        && report.euclidean_fallbacks > 0
    {
        let invalid = &report.invalid_segments;
        for seg in invalid.iter().take(MAX_SEGMENTS_LISTED) {
            findings.push(Finding::new(
                Code::EuclideanFallback,
                info.pointer(),
                Some(info),
                Some(seg.t0),
                format!("{}; interpolated by Euclidean slerp", track.no_path_error(seg)),
            ));
        }
        if let Some(seg) = invalid.get(MAX_SEGMENTS_LISTED) {
            findings.push(Finding::new(
                Code::EuclideanFallback,
                info.pointer(),
                Some(info),
                Some(seg.t0),
                more_segments(
                    invalid.len() - MAX_SEGMENTS_LISTED,
                    "with no Minkowski path, interpolated by Euclidean slerp",
                ),
            ));
        }
    }
    let (Some((_, over)), Some(frames)) = (speed, frames) else {
        return;
    };
    if let Some(first) = over.first {
        findings.push(Finding::new(
            Code::OverSpeed,
            info.pointer(),
            Some(info),
            Some(frames.seconds[first]),
            format!(
                "angular speed reaches {:.1}°/s (limit {}°/s) at {} of {} frames",
                over.max, over.limit, over.count, over.frames
            ),
        ));
    }
}

/// The frames of a channel over a speed limit, counted as they are made.
struct OverSpeed {
    limit: f64,
    /// Frames seen.
    frames: usize,
    /// Frames over the limit, and the first of them.
    count: usize,
    first: Option<usize>,
    /// The largest speed, as [`crate::analysis::Stats`] finds it.
    max: f64,
}

impl OverSpeed {
    fn new(limit: f64) -> OverSpeed {
        OverSpeed {
            limit,
            frames: 0,
            count: 0,
            first: None,
            max: f64::NEG_INFINITY,
        }
    }

    fn add(&mut self, speed: f64) {
        if speed > self.limit {
            self.count += 1;
            self.first.get_or_insert(self.frames);
        }
        self.max = self.max.max(speed);
        self.frames += 1;
    }
}

/// An allow rule: `CODE` for every file, or `FILE=CODE` for files whose
/// path ends with the path components of `FILE`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Allow {
    /// Path suffix the rule applies to, or `None` for all files.
    pub file: Option<String>,
    /// The finding code allowed.
    pub code: Code,
}

impl std::str::FromStr for Allow {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Allow, String> {
        let (file, code) = match s.rsplit_once('=') {
            Some((f, c)) => (Some(f.to_string()), c),
            None => (None, s),
        };
        Ok(Allow {
            file,
            code: code.parse().map_err(|e: crate::code::UnknownCode| e.to_string())?,
        })
    }
}

impl Allow {
    fn applies(&self, file: &Path, code: Code) -> bool {
        // Whole path components only: `b.glb` matches `x/b.glb`, not `ab.glb`.
        self.code == code && self.file.as_ref().is_none_or(|f| file.ends_with(f))
    }
}

/// How a file came out of the check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FileStatus {
    /// No finding fails it: `resample` succeeds with the same options.
    Pass,
    /// A finding at or above the failing severity is not allowed.
    Fail,
    /// The file could not be read as glTF at all.
    Error,
}

/// The outcome for one input file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FileResult {
    /// The file, as found.
    pub file: String,
    /// How it came out.
    pub status: FileStatus,
    /// Why the file could not be checked.
    pub error: Option<String>,
    /// What was found.
    pub findings: Vec<Finding>,
}

/// Checks one file: reads it, finds, applies `allow`, decides the status
/// (`fail` when a finding at or above `fail_on` is not allowed).
pub fn check_file(path: &Path, options: &CheckOptions, allow: &[Allow], fail_on: Severity) -> FileResult {
    check_file_within(path, &ReadRoots::asset_folder(), options, allow, fail_on)
}

/// [`check_file`] reading buffer files from the folders of `roots`.
pub fn check_file_within(
    path: &Path,
    roots: &ReadRoots,
    options: &CheckOptions,
    allow: &[Allow],
    fail_on: Severity,
) -> FileResult {
    check_file_within_on(
        path,
        roots,
        options,
        allow,
        fail_on,
        crate::ordered::available_threads(),
    )
}

/// [`check_file_within`] on `threads` threads ([`check_asset_on`]).
pub fn check_file_within_on(
    path: &Path,
    roots: &ReadRoots,
    options: &CheckOptions,
    allow: &[Allow],
    fail_on: Severity,
    threads: usize,
) -> FileResult {
    check_opened_on(path, &Asset::open_within(path, roots), options, allow, fail_on, threads)
}

/// [`check_file_within_on`] of the file at `path` already opened, or of the
/// error that opening it gave, for a caller that keeps the asset.
pub fn check_opened_on(
    path: &Path,
    opened: &Result<Asset>,
    options: &CheckOptions,
    allow: &[Allow],
    fail_on: Severity,
    threads: usize,
) -> FileResult {
    let findings = match opened {
        Ok(asset) => Ok(check_asset_on(asset, options, threads)),
        Err(e) => Err(e.clone()),
    };
    file_result(path, findings, allow, fail_on)
}

/// The outcome for `path` with `findings` (or the error that kept it from
/// being checked): `allow` applied, the status decided by `fail_on`.
fn file_result(path: &Path, findings: Result<Vec<Finding>>, allow: &[Allow], fail_on: Severity) -> FileResult {
    let file = path.display().to_string();
    match findings {
        Err(e) => FileResult {
            file,
            status: FileStatus::Error,
            error: Some(e.to_string()),
            findings: Vec::new(),
        },
        Ok(mut findings) => {
            for f in &mut findings {
                f.allowed |= allow.iter().any(|a| a.applies(path, f.code));
            }
            let failed = findings.iter().any(|f| !f.allowed && f.severity >= fail_on);
            FileResult {
                file,
                status: if failed { FileStatus::Fail } else { FileStatus::Pass },
                error: None,
                findings,
            }
        }
    }
}

/// [`check_file_within`] for a file made from `source` with reduced keys
/// (`check --source`): its own findings, and a `bound-exceeded` finding for
/// every channel (and animation, for the world bound) that plays further
/// from the source's curve than `reduction`'s bounds for its players. The
/// file itself is checked as an input, without reduction. Fails when the
/// source cannot be read or resampled with `options`.
pub fn check_reduced_file(
    path: &Path,
    source: &Asset,
    roots: &ReadRoots,
    options: &CheckOptions,
    reduction: Reduction,
    allow: &[Allow],
    fail_on: Severity,
) -> Result<FileResult> {
    let source_options = ResampleOptions {
        reduce: None,
        ..options.resample
    };
    let source_model = Model::new(source, &source_options);
    source_model.ensure_ok()?;
    let own = CheckOptions {
        resample: ResampleOptions {
            reduce: None,
            key_times: KeyTimes::Frames,
            ..options.resample
        },
        ..*options
    };
    let findings = Asset::open_within(path, roots).map(|asset| {
        let model = Model::new(&asset, &own.resample);
        let mut findings = check_model(&model, &own, crate::ordered::available_threads());
        match source_model.verify_reduced(&model, reduction) {
            Ok(exceeded) => findings.extend(
                exceeded
                    .into_iter()
                    .map(|x| Finding::new(Code::BoundExceeded, x.pointer, x.channel.as_ref(), x.time, x.message)),
            ),
            Err(e) => findings.push(Finding::new(
                Code::BoundExceeded,
                e.pointer.clone().unwrap_or_default(),
                None,
                None,
                format!("{} (not made from the source)", e.kind),
            )),
        }
        findings
    });
    Ok(file_result(path, findings, allow, fail_on))
}

/// Every `.gltf` and `.glb` file named or below the folders named, sorted
/// within each folder; symbolic links to folders are not followed.
/// A path that does not exist is returned as it is, so it is reported.
pub fn collect_inputs(paths: &[PathBuf]) -> Vec<PathBuf> {
    crate::batch::find_inputs(paths, None)
        .into_iter()
        .map(|(p, _)| p)
        .collect()
}

/// Counts of a check over several files.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Summary {
    /// Files checked.
    pub files: usize,
    /// Files that passed.
    pub passed: usize,
    /// Files with findings that fail.
    pub failed: usize,
    /// Files that could not be checked.
    pub errors: usize,
    /// Findings, allowed ones included.
    pub findings: usize,
}

/// The counts over `results`.
pub fn summarize(results: &[FileResult]) -> Summary {
    let mut s = Summary {
        files: results.len(),
        ..Summary::default()
    };
    for r in results {
        match r.status {
            FileStatus::Pass => s.passed += 1,
            FileStatus::Fail => s.failed += 1,
            FileStatus::Error => s.errors += 1,
        }
        s.findings += r.findings.len();
    }
    s
}

/// The exit status: 2 if any file could not be checked, 1 if any failed, else 0.
pub fn exit_status(summary: &Summary) -> u8 {
    if summary.errors > 0 {
        2
    } else if summary.failed > 0 {
        1
    } else {
        0
    }
}

fn finding_line(file: &str, f: &Finding) -> String {
    let mut place = Vec::new();
    match (f.node, &f.node_name) {
        (Some(n), Some(name)) => place.push(format!("node {n} {name:?}")),
        (Some(n), None) => place.push(format!("node {n}")),
        _ => {}
    }
    place.extend(f.time.map(|t| format!("t = {} s", t as f32)));
    let place = if place.is_empty() {
        String::new()
    } else {
        format!(" ({})", place.join(", "))
    };
    let allowed = if f.allowed { " [allowed]" } else { "" };
    format!(
        "{file}: {}: {} {}: {}{place}{allowed}",
        f.pointer,
        f.severity.name(),
        f.code,
        f.message
    )
}

/// Text: one line per finding or error, then a summary line.
pub fn to_text(results: &[FileResult]) -> String {
    let mut out = String::new();
    for r in results {
        if let Some(e) = &r.error {
            out.push_str(&format!("{}: error: {e}\n", r.file));
        }
        for f in &r.findings {
            out.push_str(&finding_line(&r.file, f));
            out.push('\n');
        }
    }
    let s = summarize(results);
    out.push_str(&format!(
        "checked {} file(s): {} passed, {} failed, {} could not be checked; {} finding(s)\n",
        s.files, s.passed, s.failed, s.errors, s.findings
    ));
    out
}

/// One JSON document for all files.
pub fn to_json(results: &[FileResult]) -> String {
    let doc = serde_json::json!({
        "keyslerp": env!("CARGO_PKG_VERSION"),
        "summary": summarize(results),
        "files": results,
    });
    let mut s = serde_json::to_string_pretty(&doc).expect("plain data serializes");
    s.push('\n');
    s
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

/// JUnit XML: one test case per file; findings that fail it are its
/// `<failure>`, an unreadable file an `<error>`, allowed and sub-threshold
/// findings its `<system-out>`.
pub fn to_junit(results: &[FileResult]) -> String {
    let s = summarize(results);
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    out.push_str(&format!(
        "<testsuites name=\"keyslerp check\" tests=\"{}\" failures=\"{}\" errors=\"{}\">\n",
        s.files, s.failed, s.errors
    ));
    out.push_str(&format!(
        "  <testsuite name=\"keyslerp check\" tests=\"{}\" failures=\"{}\" errors=\"{}\" skipped=\"0\">\n",
        s.files, s.failed, s.errors
    ));
    for r in results {
        out.push_str(&format!(
            "    <testcase classname=\"keyslerp.check\" name=\"{}\">\n",
            xml(&r.file)
        ));
        if let Some(e) = &r.error {
            out.push_str(&format!("      <error message=\"{}\" type=\"unreadable\"/>\n", xml(e)));
        }
        let lines: Vec<String> = r.findings.iter().map(|f| finding_line(&r.file, f)).collect();
        if r.status == FileStatus::Fail {
            let failing = r.findings.iter().filter(|f| !f.allowed).count();
            out.push_str(&format!(
                "      <failure message=\"{} finding(s)\" type=\"findings\">{}</failure>\n",
                failing,
                xml(&lines.join("\n"))
            ));
        } else if !lines.is_empty() {
            out.push_str(&format!("      <system-out>{}</system-out>\n", xml(&lines.join("\n"))));
        }
        out.push_str("    </testcase>\n");
    }
    out.push_str("  </testsuite>\n</testsuites>\n");
    out
}
