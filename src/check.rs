//! The `check` gate: findings about an asset's rotation animations, for CI.
//!
//! Findings come from the keys as stored (non-finite values, non-increasing
//! times, non-unit or zero rotations, sign flips, half turns) and from the
//! frames `resample` would write (angular speed over a limit, segments with
//! no Minkowski path). Each names the JSON path, the node and a time.

use std::path::{Path, PathBuf};

use glam::DQuat;
use serde::Serialize;

use crate::analysis::{key_stats, unit_frames, velocity_profile};
use crate::error::Result;
use crate::gltf_io::{
    AnimationData, Asset, ChannelInfo, ResampleOptions, SamplerData, animation_frames, read_animations,
};
use crate::resample::dense_frames;
use crate::track::{MinkowskiOptions, OnInvalid, Property, Space, TrackError};

/// How serious a finding is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// Worth knowing; never fails a check.
    Info,
    /// Likely to play wrong somewhere.
    Warning,
    /// Broken.
    Error,
}

impl Severity {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Severity::Info => "info",
            Severity::Warning => "warning",
            Severity::Error => "error",
        }
    }
}

/// Every finding code, its severity and what it means.
pub const CODES: &[(&str, Severity, &str)] = &[
    (
        "non-finite-value",
        Severity::Error,
        "a key time or value is NaN or infinite",
    ),
    (
        "non-increasing-time",
        Severity::Error,
        "key times do not strictly increase",
    ),
    ("zero-length-key", Severity::Error, "a rotation key has zero length"),
    (
        "non-unit-key",
        Severity::Warning,
        "rotation keys are not unit length (beyond 1e-3)",
    ),
    (
        "sign-flip",
        Severity::Warning,
        "consecutive rotation keys lie in opposite hemispheres (negative dot product)",
    ),
    (
        "half-turn",
        Severity::Warning,
        "consecutive rotation keys are 180° ± 1° apart: the direction hangs on their signs",
    ),
    (
        "over-speed",
        Severity::Error,
        "the resampled rotation turns faster than --max-deg-per-s",
    ),
    (
        "no-minkowski-path",
        Severity::Error,
        "a LINEAR rotation segment has no Minkowski path (Minkowski space)",
    ),
];

/// The severity of a finding code.
pub fn severity_of(code: &str) -> Severity {
    CODES.iter().find(|c| c.0 == code).map_or(Severity::Error, |c| c.1)
}

/// Tolerance on |q| − 1 for `non-unit-key`.
pub const UNIT_TOLERANCE: f64 = 1e-3;

/// One finding.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Finding {
    /// One of [`CODES`].
    pub code: &'static str,
    /// Its severity.
    pub severity: Severity,
    /// JSON path of the sampler or channel concerned.
    pub pointer: String,
    /// The node animated, if any.
    pub node: Option<usize>,
    /// Its name.
    pub node_name: Option<String>,
    /// Time of the (first) occurrence, seconds.
    pub time: Option<f64>,
    /// What was found.
    pub message: String,
    /// Allowed for this file by an allow rule: listed, but does not fail.
    pub allowed: bool,
}

/// Options for [`check_asset`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CheckOptions {
    /// Frame rate and space of the frames checked for speed and paths.
    pub resample: ResampleOptions,
    /// Angular speed limit, degrees per second.
    pub max_deg_per_s: Option<f64>,
}

struct Ctx<'a> {
    anim: &'a AnimationData,
    findings: Vec<Finding>,
}

impl Ctx<'_> {
    fn push(
        &mut self,
        code: &'static str,
        pointer: String,
        channel: Option<&ChannelInfo>,
        time: Option<f64>,
        message: String,
    ) {
        self.findings.push(Finding {
            code,
            severity: severity_of(code),
            pointer,
            node: channel.and_then(|c| c.node),
            node_name: channel.and_then(|c| c.node_name.clone()),
            time,
            message,
            allowed: false,
        });
    }
}

/// Checks every animation of `asset`. Fails only when the asset cannot be
/// read as glTF at all (structure, indices, accessor ranges); problems with
/// key values are findings.
pub fn check_asset(asset: &Asset, options: &CheckOptions) -> Result<Vec<Finding>> {
    let animations = read_animations(asset)?;
    let mut findings = Vec::new();
    for anim in &animations {
        let mut ctx = Ctx {
            anim,
            findings: Vec::new(),
        };
        for sampler in &anim.samplers {
            key_findings(&mut ctx, sampler);
        }
        frame_findings(&mut ctx, options)?;
        findings.append(&mut ctx.findings);
    }
    if let Some(allow) = asset
        .json()
        .get("extras")
        .and_then(|e| e.pointer("/keyslerp/allow"))
        .and_then(|a| a.as_array())
    {
        let codes: Vec<&str> = allow.iter().filter_map(|c| c.as_str()).collect();
        // An asset may allow its own warnings, never its errors.
        for f in &mut findings {
            f.allowed |= f.severity < Severity::Error && codes.contains(&f.code);
        }
    }
    Ok(findings)
}

fn key_findings(ctx: &mut Ctx, sampler: &SamplerData) {
    let spath = format!("{}.samplers[{}]", ctx.anim.pointer(), sampler.index);
    let channel = ctx.anim.channel_of(sampler.index);
    let key_time = |k: usize| sampler.times.get(k).copied().filter(|t| t.is_finite());
    if let Some(problem) = &sampler.times_problem {
        let (code, time) = match problem {
            TrackError::NonFiniteTime { index } => ("non-finite-value", key_time(index.saturating_sub(1))),
            TrackError::NotIncreasing { time, .. } => ("non-increasing-time", Some(*time)),
            _ => ("non-increasing-time", None),
        };
        ctx.push(code, format!("{spath}.input"), channel, time, problem.to_string());
        return;
    }
    let track = match &sampler.track {
        Some(Ok(track)) => track,
        Some(Err(problem)) => {
            let (code, key) = match problem {
                TrackError::NonFiniteValue { key } => ("non-finite-value", *key),
                TrackError::ZeroRotation { key } => ("zero-length-key", *key),
                _ => ("non-finite-value", 0),
            };
            ctx.push(
                code,
                format!("{spath}.output"),
                channel,
                key_time(key),
                problem.to_string(),
            );
            return;
        }
        None => return,
    };
    if track.property() != Property::Rotation {
        return;
    }
    let off: Vec<usize> = (0..sampler.rotation_norms.len())
        .filter(|&k| (sampler.rotation_norms[k] - 1.0).abs() > UNIT_TOLERANCE)
        .collect();
    if let Some(&first) = off.first() {
        let worst = off
            .iter()
            .map(|&k| (sampler.rotation_norms[k] - 1.0).abs())
            .fold(0.0, f64::max);
        ctx.push(
            "non-unit-key",
            format!("{spath}.output"),
            channel,
            key_time(first),
            format!(
                "{} of {} rotation keys are not unit length (first: key {first}, length {:.6}; largest deviation {worst:.3e})",
                off.len(),
                sampler.rotation_norms.len(),
                sampler.rotation_norms[first]
            ),
        );
    }
    let keys: Vec<DQuat> = (0..track.times().len())
        .map(|i| DQuat::from_slice(track.value(i)))
        .collect();
    let stats = key_stats(&keys);
    if let Some(&first) = stats.sign_flips.first() {
        ctx.push(
            "sign-flip",
            format!("{spath}.output"),
            channel,
            key_time(first),
            format!(
                "{} pair(s) of consecutive keys lie in opposite hemispheres (first: keys {first}→{}); players that lerp components turn the long way there",
                stats.sign_flips.len(),
                first + 1
            ),
        );
    }
    if track.interpolation() == crate::track::Interpolation::Linear {
        for &i in &stats.half_turns {
            ctx.push(
                "half-turn",
                format!("{spath}.output"),
                channel,
                key_time(i),
                format!(
                    "keys {i}→{} are {:.3}° apart: which way slerp turns depends on the stored signs",
                    i + 1,
                    stats.step_deg[i]
                ),
            );
        }
    }
}

fn frame_findings(ctx: &mut Ctx, options: &CheckOptions) -> Result<()> {
    let minkowski = matches!(options.resample.space, Space::Minkowski(_));
    if options.max_deg_per_s.is_none() && !minkowski {
        return Ok(());
    }
    // Segments with no path are findings here, not errors.
    let space = match options.resample.space {
        Space::Minkowski(m) => Space::Minkowski(MinkowskiOptions {
            on_invalid: OnInvalid::Euclidean,
            ..m
        }),
        s => s,
    };
    if ctx.anim.resampled_rotations().next().is_none() {
        return Ok(());
    }
    let Some(frames) = animation_frames(ctx.anim, options.resample.rate)? else {
        return Ok(());
    };
    let anim = ctx.anim;
    for (info, _, track) in anim.resampled_rotations() {
        let dense = dense_frames(track, &frames.seconds, space).map_err(|e| crate::gltf_io::channel_error(info, e))?;
        for seg in &dense.report.invalid_segments {
            ctx.push(
                "no-minkowski-path",
                info.pointer(),
                Some(info),
                Some(seg.t0),
                format!(
                    "segment {}→{} (t = {} s to {} s), timelike axis {}: {}",
                    seg.segment,
                    seg.segment + 1,
                    seg.t0 as f32,
                    seg.t1 as f32,
                    dense.report.axis.map_or("-", |a| a.name()),
                    seg.reason
                ),
            );
        }
        if let Some(limit) = options.max_deg_per_s {
            let quats = unit_frames(&dense.values);
            let profile = velocity_profile(&frames.seconds, &quats);
            let over: Vec<usize> = (0..quats.len())
                .filter(|&i| profile.speed_deg_per_s[i] > limit)
                .collect();
            if let Some(&first) = over.first() {
                ctx.push(
                    "over-speed",
                    info.pointer(),
                    Some(info),
                    Some(frames.seconds[first]),
                    format!(
                        "angular speed reaches {:.1}°/s (limit {limit}°/s) at {} of {} frames",
                        profile.speed_stats.max,
                        over.len(),
                        quats.len()
                    ),
                );
            }
        }
    }
    Ok(())
}

/// An allow rule: `CODE` for every file, or `FILE=CODE` for files whose
/// path ends with the path components of `FILE`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Allow {
    /// Path suffix the rule applies to, or `None` for all files.
    pub file: Option<String>,
    /// The finding code allowed.
    pub code: String,
}

impl std::str::FromStr for Allow {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Allow, String> {
        let (file, code) = match s.rsplit_once('=') {
            Some((f, c)) => (Some(f.to_string()), c),
            None => (None, s),
        };
        if !CODES.iter().any(|c| c.0 == code) {
            let known: Vec<&str> = CODES.iter().map(|c| c.0).collect();
            return Err(format!("unknown finding code {code:?} (known: {})", known.join(", ")));
        }
        Ok(Allow {
            file,
            code: code.to_string(),
        })
    }
}

impl Allow {
    fn applies(&self, file: &Path, code: &str) -> bool {
        // Whole path components only: `b.glb` matches `x/b.glb`, not `ab.glb`.
        self.code == code && self.file.as_ref().is_none_or(|f| file.ends_with(f))
    }
}

/// The outcome for one input file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FileResult {
    /// The file, as found.
    pub file: String,
    /// `pass`, `fail` or `error`.
    pub status: &'static str,
    /// Why the file could not be checked.
    pub error: Option<String>,
    /// What was found.
    pub findings: Vec<Finding>,
}

/// Checks one file: reads it, finds, applies `allow`, decides the status
/// (`fail` when a finding at or above `fail_on` is not allowed).
pub fn check_file(path: &Path, options: &CheckOptions, allow: &[Allow], fail_on: Severity) -> FileResult {
    let file = path.display().to_string();
    let result = Asset::open(path).and_then(|asset| check_asset(&asset, options).map_err(|e| e.in_file(path)));
    match result {
        Err(e) => FileResult {
            file,
            status: "error",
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
                status: if failed { "fail" } else { "pass" },
                error: None,
                findings,
            }
        }
    }
}

/// Every `.gltf` and `.glb` file named or below the folders named, sorted
/// within each folder; symbolic links to folders are not followed.
/// A path that does not exist is returned as it is, so it is reported.
pub fn collect_inputs(paths: &[PathBuf]) -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            out.push(dir.to_path_buf());
            return;
        };
        let mut entries: Vec<_> = entries.filter_map(|e| e.ok()).collect();
        entries.sort_by_key(|e| e.file_name());
        for e in entries {
            let p = e.path();
            let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
            if is_dir {
                walk(&p, out);
            } else if p
                .extension()
                .and_then(|x| x.to_str())
                .is_some_and(|x| x.eq_ignore_ascii_case("gltf") || x.eq_ignore_ascii_case("glb"))
            {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            walk(p, &mut out);
        } else {
            out.push(p.clone());
        }
    }
    out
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
            "pass" => s.passed += 1,
            "fail" => s.failed += 1,
            _ => s.errors += 1,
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
    let node = match (f.node, &f.node_name) {
        (Some(n), Some(name)) => format!("node {n} {name:?}, "),
        (Some(n), None) => format!("node {n}, "),
        _ => String::new(),
    };
    let time = f.time.map(|t| format!("t = {} s", t as f32)).unwrap_or_default();
    let allowed = if f.allowed { " [allowed]" } else { "" };
    format!(
        "{file}: {}: {} {}: {} ({node}{time}){allowed}",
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
        if r.status == "fail" {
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
