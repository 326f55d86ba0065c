//! The `keyslerp` command line: a thin layer over the library.
//!
//! Exit status: 0 success, 1 findings (`check`), 2 errors of any kind.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Parser, Subcommand, ValueEnum};
use keyslerp::check::{self, Allow, CheckOptions, Severity};
use keyslerp::plot::{Graph, Plots};
use keyslerp::reduce::{Bounds, Players, Reduction};
use keyslerp::report::{self, ChannelReport, Detail, ReportOptions};
use keyslerp::resample::KeyTimes;
use keyslerp::track::TrackError;
use keyslerp::{
    Asset, AxisChoice, ErrorKind, FrameRate, Hemisphere, MinkowskiOptions, OnInvalid, ReadRoots, ResampleOptions, Space,
};

mod batch;

/// Dense resampling of glTF 2.0 animations by slerp.
#[derive(Debug, Parser)]
#[command(name = "keyslerp", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Resample every animation to dense frames and write a new glTF.
    Resample(ResampleArgs),
    /// Describe every rotation channel and the angular velocity of its frames.
    Report(ReportArgs),
    /// Check assets for broken rotation animations; exit 1 when anything is found.
    Check(CheckArgs),
}

/// Frame rate and interpolation space, shared by every command.
#[derive(Debug, clap::Args)]
struct FrameArgs {
    /// Frames per second: an integer, a decimal or a ratio (60, 29.97, 30000/1001).
    #[arg(long, default_value = "30", value_parser = parse_rate, allow_negative_numbers = true)]
    fps: FrameRate,
    /// Interpolation space for linear rotation segments: euclidean (classic
    /// quaternion slerp, shorter arc) or minkowski (slerp on the Lorentzian
    /// unit sphere with split quaternions).
    #[arg(long, default_value = "euclidean", value_parser = named::<Space>(Space::NAMES))]
    space: Space,
    /// Minkowski space: the rotation axis that is timelike; auto picks, per
    /// track, the axis with the most segments that have a path [default: auto].
    #[arg(long, value_name = "AXIS", value_parser = named::<AxisChoice>(AxisChoice::NAMES))]
    timelike_axis: Option<AxisChoice>,
    /// Minkowski space: which representative of each second key to use:
    /// euclidean (the shorter arc, as glTF players) or lorentz (the paper's
    /// rule, which may turn the long way) [default: euclidean].
    #[arg(long, value_parser = named::<Hemisphere>(Hemisphere::NAMES))]
    hemisphere: Option<Hemisphere>,
    /// Minkowski space: for a segment with no Minkowski path, fail (error) or
    /// interpolate it by Euclidean slerp and count it (euclidean) [default: error].
    #[arg(long, value_name = "POLICY", value_parser = named::<OnInvalid>(OnInvalid::NAMES))]
    on_invalid: Option<OnInvalid>,
    /// Write meshopt-compressed buffer views decoded, without
    /// EXT_meshopt_compression / KHR_meshopt_compression, for tools that
    /// have no decoder (Blender); by default they stay compressed. For
    /// check and report: check what resample would then decode.
    #[arg(long)]
    decode_meshopt: bool,
    /// The times output keys may have: frames (the frame grid: integer
    /// frames in a DCC tool) or frames+keys (the grid and the input's own
    /// key times, so corners between frames are kept) [default: frames;
    /// frames+keys with --reduce].
    #[arg(long, value_enum, value_name = "TIMES")]
    key_times: Option<KeyTimesArg>,
    /// Keep the fewest keys that stay within the error bounds of the curve,
    /// for slerp players and for players that lerp components (--players).
    /// Any --max-*-error implies it.
    #[arg(long)]
    reduce: bool,
    /// With --reduce: largest rotation error, degrees [default: 0.01].
    #[arg(long, value_name = "DEG", value_parser = parse_bound)]
    max_rotation_error: Option<f64>,
    /// With --reduce: largest translation error, scene units [default: 1e-4].
    #[arg(long, value_name = "UNITS", value_parser = parse_bound)]
    max_translation_error: Option<f64>,
    /// With --reduce: largest scale error, relative to the scale's length
    /// [default: 1e-4].
    #[arg(long, value_name = "REL", value_parser = parse_bound)]
    max_scale_error: Option<f64>,
    /// With --reduce: largest error of a morph weight or another animated
    /// value [default: 1e-4].
    #[arg(long, value_name = "ABS", value_parser = parse_bound)]
    max_value_error: Option<f64>,
    /// With --reduce: largest distance, in scene units, of every node's
    /// origin in world space from where the curve puts it [default: none].
    #[arg(long, value_name = "UNITS", value_parser = parse_bound)]
    max_world_error: Option<f64>,
    /// With --reduce: the players the bounds hold for: both (slerp and
    /// component lerp) or slerp only [default: both].
    #[arg(long, value_enum)]
    players: Option<PlayersArg>,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum KeyTimesArg {
    Frames,
    #[value(name = "frames+keys")]
    FramesAndKeys,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum PlayersArg {
    Both,
    Slerp,
}

impl FrameArgs {
    /// The reduction asked for, if any.
    fn reduction(&self) -> Option<Reduction> {
        let given = [
            self.max_rotation_error,
            self.max_translation_error,
            self.max_scale_error,
            self.max_value_error,
            self.max_world_error,
        ];
        if !self.reduce && given.iter().all(Option::is_none) {
            return None;
        }
        let d = Bounds::default();
        Some(Reduction {
            bounds: Bounds {
                rotation_deg: self.max_rotation_error.unwrap_or(d.rotation_deg),
                translation: self.max_translation_error.unwrap_or(d.translation),
                scale: self.max_scale_error.unwrap_or(d.scale),
                value: self.max_value_error.unwrap_or(d.value),
                world: self.max_world_error,
            },
            players: match self.players {
                Some(PlayersArg::Slerp) => Players::Slerp,
                _ => Players::Both,
            },
        })
    }
}

/// Folders buffer files may be read from, shared by every command.
#[derive(Debug, clap::Args)]
struct ReadArgs {
    /// Also read buffer files from DIR (by default only files inside the
    /// folder of each asset are read). Repeatable.
    #[arg(long, value_name = "DIR")]
    allow_root: Vec<PathBuf>,
}

impl ReadArgs {
    fn roots(&self) -> Result<ReadRoots, String> {
        ReadRoots::allowing(&self.allow_root).map_err(|e| format!("--allow-root {e}"))
    }
}

#[derive(Debug, clap::Args)]
struct ResampleArgs {
    /// Input .gltf or .glb files, and folders to resample every .gltf and
    /// .glb below.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Output: a file (.glb writes binary glTF, .gltf writes JSON plus a
    /// .bin beside it) for one input file, a folder otherwise.
    #[arg(short, long)]
    output: PathBuf,
    /// The format of outputs written into a folder [default: the input's].
    #[arg(long, value_enum, value_name = "FORMAT")]
    to: Option<ToFormat>,
    #[command(flatten)]
    frames: FrameArgs,
    #[command(flatten)]
    read: ReadArgs,
    /// Files processed at the same time [default: the number of cores].
    #[arg(short, long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    jobs: Option<u16>,
    /// Stop at the first file that fails.
    #[arg(long)]
    fail_fast: bool,
    /// Results on standard output: nothing (text, on standard error) or one
    /// JSON object per file and a summary (json).
    #[arg(long, value_enum, default_value_t = ResampleFormat::Text)]
    format: ResampleFormat,
    /// Write a Makefile-syntax dependency file naming, for every output, the
    /// files it was made from.
    #[arg(long, value_name = "FILE")]
    depfile: Option<PathBuf>,
    /// Print no summary line on success (warnings are still printed).
    #[arg(short, long)]
    quiet: bool,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum ToFormat {
    Glb,
    Gltf,
}

#[derive(Debug, Clone, Copy, PartialEq, ValueEnum)]
enum ResampleFormat {
    Text,
    Json,
}

#[derive(Debug, clap::Args)]
struct ReportArgs {
    /// Input .gltf or .glb.
    input: PathBuf,
    #[command(flatten)]
    frames: FrameArgs,
    #[command(flatten)]
    read: ReadArgs,
    /// Output format on standard output.
    #[arg(long, value_enum, default_value_t = ReportFormat::Text)]
    format: ReportFormat,
    /// Write one SVG velocity graph per rotation channel and an index.html into DIR.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Also evaluate every rotation channel in the other space and overlay it.
    #[arg(long)]
    compare: bool,
}

#[derive(Debug, clap::Args)]
struct CheckArgs {
    /// Files, and folders to search for .gltf and .glb files.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    #[command(flatten)]
    frames: FrameArgs,
    #[command(flatten)]
    read: ReadArgs,
    /// Output format on standard output.
    #[arg(long, value_enum, default_value_t = CheckFormat::Text)]
    format: CheckFormat,
    /// Angular speed limit for resampled rotations, degrees per second.
    #[arg(long, value_name = "X", value_parser = parse_limit)]
    max_deg_per_s: Option<f64>,
    /// Allow a finding: CODE for every file, or FILE=CODE for files whose path
    /// ends with FILE. Allowed findings are listed but do not fail. Repeatable.
    #[arg(long, value_name = "RULE")]
    allow: Vec<Allow>,
    /// The least severity that fails a file.
    #[arg(long, value_enum, default_value_t = FailOn::Warning)]
    fail_on: FailOn,
    /// Files checked at the same time [default: the number of cores].
    #[arg(short, long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    jobs: Option<u16>,
    /// Check INPUT, a file with reduced keys, against the file it was made
    /// from: every channel (and, with --max-world-error, every node origin)
    /// must play within the --max-*-error bounds of SOURCE's curve, for the
    /// --players [default bounds as for --reduce].
    #[arg(long, value_name = "SOURCE")]
    source: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum ReportFormat {
    Text,
    Json,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum CheckFormat {
    Text,
    Json,
    Junit,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum FailOn {
    Warning,
    Error,
}

/// A parser for a library enum that parses itself, offering `names`.
fn named<T>(names: &'static [&'static str]) -> impl TypedValueParser<Value = T>
where
    T: std::str::FromStr + Clone + Send + Sync + 'static,
    T::Err: std::error::Error + Send + Sync + 'static,
{
    PossibleValuesParser::new(names).try_map(|s| s.parse::<T>())
}

fn parse_rate(s: &str) -> Result<FrameRate, String> {
    s.parse().map_err(|e: keyslerp::resample::FrameRateError| e.to_string())
}

fn parse_bound(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err("expected a number at least 0".into()),
    }
}

fn parse_limit(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err("expected a positive number of degrees per second".into()),
    }
}

/// Exit status for errors of any kind (usage, I/O, invalid asset).
pub(crate) const EXIT_ERROR: u8 = 2;

/// Keeps glibc's allocator from handing memory back to the system between
/// tracks. Each worker evaluates one track after another, and a track's
/// buffers (keys, segments, frames) are freed just before the next
/// track's of the same size are allocated: with glibc's defaults, buffers
/// over 128 KiB are mapped and unmapped each time and a thread's heap is
/// trimmed as soon as its top is free, so every track faults its pages in
/// anew (Minkowski on the 4x benchmark asset: 117,000 page faults, 16,000
/// with these settings, for the same peak memory).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn keep_freed_memory() {
    // SAFETY: mallopt only sets allocator parameters, and main calls this
    // first, before any other thread exists.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 4 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 64 << 20);
        libc::mallopt(libc::M_TOP_PAD, 16 << 20);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn keep_freed_memory() {}

fn main() -> ExitCode {
    keep_freed_memory();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                let _ = e.print();
                return ExitCode::from(EXIT_ERROR);
            }
            eprintln!("keyslerp: error: {} (see 'keyslerp --help')", one_line(&e.to_string()));
            return ExitCode::from(EXIT_ERROR);
        }
    };
    let result = match cli.command {
        Command::Resample(args) => resample(args),
        Command::Report(args) => report(args),
        Command::Check(args) => check(args),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(message) => {
            eprintln!("keyslerp: error: {}", one_line(&message));
            ExitCode::from(EXIT_ERROR)
        }
    }
}

/// Clap's multi-line message as one line, without its `error: ` prefix and
/// its usage block.
fn one_line(message: &str) -> String {
    let lines: Vec<&str> = message
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .filter(|l| !l.is_empty())
        .collect();
    lines.join(" ").trim_start_matches("error: ").to_string()
}

/// Makes Ctrl-C and SIGTERM remove every temporary file being written
/// before the process exits: an interrupted run leaves no temporary file
/// and no partial output.
fn remove_temporaries_when_interrupted() {
    let _ = ctrlc::set_handler(|| {
        keyslerp::gltf_io::remove_temporary_files();
        eprintln!("keyslerp: interrupted");
        std::process::exit(130);
    });
}

/// Writes `text` to standard output; a closed pipe (`| head`) is not an
/// error.
fn emit(text: &[u8]) -> Result<(), String> {
    let mut out = std::io::stdout().lock();
    stdout_result(out.write_all(text).and_then(|()| out.flush()))
}

/// Copies the temporary copy of a report (`document`, from its start) to
/// standard output, as [`emit`] writes: an error reading it back is told
/// apart from one writing.
fn emit_spooled(document: &mut std::fs::File) -> Result<(), String> {
    use std::io::{Read as _, Seek as _};
    let cannot_read = |e: std::io::Error| format!("cannot read back the temporary copy of the report: {e}");
    document.rewind().map_err(cannot_read)?;
    let mut out = std::io::stdout().lock();
    let mut buffer = vec![0; 1 << 16];
    loop {
        let n = match document.read(&mut buffer) {
            Ok(0) => return stdout_result(out.flush()),
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(cannot_read(e)),
        };
        if let Err(e) = out.write_all(&buffer[..n]) {
            return stdout_result(Err(e));
        }
    }
}

/// What writing to standard output came to: a closed pipe is not an error.
fn stdout_result(written: std::io::Result<()>) -> Result<(), String> {
    match written {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(format!("cannot write to standard output: {e}")),
        _ => Ok(()),
    }
}

fn options(args: &FrameArgs) -> Result<ResampleOptions, String> {
    let reduce = args.reduction();
    if reduce.is_none() && args.players.is_some() {
        return Err("--players applies only with --reduce or a --max-*-error bound".into());
    }
    let key_times = match (args.key_times, reduce) {
        (Some(KeyTimesArg::Frames), _) | (None, None) => KeyTimes::Frames,
        (Some(KeyTimesArg::FramesAndKeys), _) | (None, Some(_)) => KeyTimes::FramesAndKeys,
    };
    Ok(ResampleOptions {
        rate: args.fps,
        space: space(args)?,
        decode_meshopt: args.decode_meshopt,
        key_times,
        reduce,
    })
}

fn resample(args: ResampleArgs) -> Result<u8, String> {
    let options = options(&args.frames)?;
    let roots = args.read.roots()?;
    batch::resample(&args, &options, &roots)
}

fn report(args: ReportArgs) -> Result<u8, String> {
    let options = ReportOptions {
        resample: options(&args.frames)?,
        compare: args.compare,
    };
    let asset = left_to_exit(Asset::open_within(&args.input, &args.read.roots()?).map_err(with_hint)?);
    let file = args.input.display().to_string();
    let refused = |e: keyslerp::Error| with_hint(e.in_file(&args.input));
    let title = args
        .input
        .file_name()
        .map_or(file.clone(), |n| n.to_string_lossy().into_owned());
    // Graphs are drawn on the threads that make the channels, and written
    // as they come; the page that shows them last.
    let mut plots = args.plot.as_deref().map(Plots::new);
    if plots.is_some() {
        remove_temporaries_when_interrupted();
    }
    let (plotting, space) = (plots.is_some(), options.resample.space.name());
    let draw = |c: &ChannelReport| plotting.then(|| Graph::draw(space, c)).transpose();
    let mut add = |graph: Option<Graph>| match (&mut plots, graph) {
        (Some(plots), Some(graph)) => plots.add(graph),
        _ => Ok(()),
    };
    // A channel at a time, never the whole report. With graphs, the JSON
    // document waits in a temporary file until every graph and the page
    // are written, so that an error leaves nothing on standard output.
    let mut spooled = None;
    let summary = match args.format {
        ReportFormat::Json if plotting => {
            let cannot = |e: &dyn std::fmt::Display| format!("cannot write a temporary copy of the report: {e}");
            let mut out = std::io::BufWriter::new(tempfile::tempfile().map_err(|e| cannot(&e))?);
            let summary = report::write_json_each(&file, asset, &options, &mut out, draw, &mut add).map_err(|e| {
                match (&e.kind, &e.file) {
                    // The temporary copy's errors name no file; a graph's do.
                    (ErrorKind::Io(_), None) => cannot(&e),
                    (ErrorKind::Io(_), Some(_)) => e.to_string(),
                    _ => refused(e),
                }
            })?;
            spooled = Some(out.into_inner().map_err(|e| cannot(e.error()))?);
            summary
        }
        ReportFormat::Json => {
            let mut out = std::io::BufWriter::new(std::io::stdout().lock());
            return match report::write_json(&file, asset, &options, &mut out) {
                Err(keyslerp::Error {
                    kind: ErrorKind::Io(e), ..
                }) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(0),
                Err(
                    e @ keyslerp::Error {
                        kind: ErrorKind::Io(_), ..
                    },
                ) => Err(format!("cannot write to standard output: {e}")),
                Err(e) => Err(refused(e)),
                Ok(()) => Ok(0),
            };
        }
        ReportFormat::Text => {
            // Without graphs, the channels are made as summaries, holding
            // no profile of their frames; with graphs, the graphs keep them.
            let detail = if plotting { Detail::Full } else { Detail::Summary };
            let mut channels = Vec::new();
            let made = |c: ChannelReport| Ok((draw(&c)?, (!plotting).then_some(c)));
            let mut summary = report::report_each(asset, &options, detail, made, &mut |(graph, c)| {
                channels.extend(c);
                add(graph)
            })
            .map_err(|e| match e.kind {
                ErrorKind::Io(_) => e.to_string(),
                _ => refused(e),
            })?;
            summary.channels = channels;
            summary
        }
    };
    let summary = match plots {
        Some(plots) => plots.finish(&title, summary).map_err(|e| e.to_string())?,
        None => summary,
    };
    match (args.format, spooled) {
        (ReportFormat::Text, _) => emit(report::to_text(&file, &summary).as_bytes())?,
        (ReportFormat::Json, Some(mut document)) => emit_spooled(&mut document)?,
        (ReportFormat::Json, None) => {}
    }
    Ok(0)
}

fn check(args: CheckArgs) -> Result<u8, String> {
    let options = CheckOptions {
        resample: options(&args.frames)?,
        max_deg_per_s: args.max_deg_per_s,
    };
    let fail_on = match args.fail_on {
        FailOn::Warning => Severity::Warning,
        FailOn::Error => Severity::Error,
    };
    let roots = args.read.roots()?;
    if let Some(source) = &args.source {
        let [input] = args.inputs.as_slice() else {
            return Err("--source checks one input file against its source".into());
        };
        let reduction = args.frames.reduction().unwrap_or_default();
        let source_asset = Asset::open_within(source, &roots).map_err(with_hint)?;
        let options = CheckOptions {
            resample: ResampleOptions {
                key_times: match args.frames.key_times {
                    Some(KeyTimesArg::Frames) => KeyTimes::Frames,
                    _ => KeyTimes::FramesAndKeys,
                },
                ..options.resample
            },
            ..options
        };
        let result = check::check_reduced_file(input, &source_asset, &roots, &options, reduction, &args.allow, fail_on)
            .map_err(|e| with_hint(e.in_file(source)))?;
        return print_results(&[result], args.format);
    }
    let inputs = check::collect_inputs(&args.inputs);
    // The files on the workers of `resample`, their results in order; the
    // threads that check a file's channels shared among the files in hand.
    let mut results = Vec::with_capacity(inputs.len());
    let progress = batch::Progress::new(inputs.len(), inputs.len() > 1);
    let workers = batch::workers(args.jobs, inputs.len());
    let threads = (keyslerp::available_threads() / workers).max(1);
    batch::run(
        inputs.len(),
        workers,
        false,
        |i| {
            progress.started(&inputs[i]);
            let asset = Asset::open_within(&inputs[i], &roots);
            let result = check::check_opened_on(&inputs[i], &asset, &options, &args.allow, fail_on, threads);
            if inputs.len() == 1 {
                left_to_exit(asset);
            }
            (result, false)
        },
        |_, result| {
            results.push(result);
            progress.done();
        },
    );
    progress.finish();
    print_results(&results, args.format)
}

/// Prints `check`'s results in `format`; the exit status.
fn print_results(results: &[check::FileResult], format: CheckFormat) -> Result<u8, String> {
    let text = match format {
        CheckFormat::Text => check::to_text(results),
        CheckFormat::Json => check::to_json(results),
        CheckFormat::Junit => check::to_junit(results),
    };
    emit(text.as_bytes())?;
    Ok(check::exit_status(&check::summarize(results)))
}

fn space(args: &FrameArgs) -> Result<Space, String> {
    if let Space::Euclidean = args.space {
        for (given, flag) in [
            (args.timelike_axis.is_some(), "--timelike-axis"),
            (args.hemisphere.is_some(), "--hemisphere"),
            (args.on_invalid.is_some(), "--on-invalid"),
        ] {
            if given {
                return Err(format!("{flag} applies only with --space minkowski"));
            }
        }
        return Ok(Space::Euclidean);
    }
    let defaults = MinkowskiOptions::default();
    Ok(Space::Minkowski(MinkowskiOptions {
        axis: args.timelike_axis.unwrap_or(defaults.axis),
        hemisphere: args.hemisphere.unwrap_or(defaults.hemisphere),
        on_invalid: args.on_invalid.unwrap_or(defaults.on_invalid),
    }))
}

/// Warnings about the Minkowski interpolation of the input `file`, printed
/// even with --quiet.
fn warnings(summaries: &[keyslerp::AnimationSummary], file: &Path) -> Vec<String> {
    let mut total = keyslerp::RotationReport::default();
    let mut unknown_pointers = 0;
    for s in summaries {
        total.add(&s.rotation);
        unknown_pointers += s.unknown_pointers;
    }
    let near_null = format!(
        "key(s) lie near the light cone (|N| < {}): strong timing distortion",
        keyslerp::track::NEAR_NULL_WARNING
    );
    let warnings = [
        (
            total.euclidean_fallbacks,
            "segment(s) had no Minkowski path and were interpolated by Euclidean slerp",
        ),
        (total.near_null_keys, near_null.as_str()),
        (
            total.obtuse_segments,
            "segment(s) have c < 0 (an elliptic arc past 90°; --hemisphere lorentz would turn the other way)",
        ),
        (
            total.long_way_segments,
            "segment(s) turn the long way in SO(3) under --hemisphere lorentz",
        ),
        (
            unknown_pointers,
            "KHR_animation_pointer channel(s) animate something the extension does not list and were kept as they are",
        ),
    ];
    warnings
        .into_iter()
        .filter(|(count, _)| *count > 0)
        .map(|(count, what)| format!("{}: {count} {what}", file.display()))
        .collect()
}

/// The error as one line, with what the user can do about an output too
/// large for the frame rate or a Minkowski segment that has no path.
/// `value`, never freed: the system takes its memory back when the process
/// exits, all at once. For the one document of a one-file run, whose
/// thousands of small allocations took a tenth of the run to free one by
/// one (a document of many objects). Only for values that hold no file or
/// anything else that must be released.
pub(crate) fn left_to_exit<'a, T: 'a>(value: T) -> &'a T {
    Box::leak(Box::new(value))
}

fn with_hint(e: keyslerp::Error) -> String {
    let hint = match &e.kind {
        ErrorKind::OutputTooLarge(_) => " (use a lower --fps)".to_string(),
        ErrorKind::Forbidden(_) => " (--allow-root DIR allows another folder)".to_string(),
        ErrorKind::Channel { source, .. } => match &**source {
            TrackError::NoMinkowskiPath { reason, valid_axes, .. } => {
                let mut ways = Vec::new();
                if let Some(axis) = valid_axes.first() {
                    ways.push(format!("--timelike-axis {axis}"));
                }
                if matches!(reason, keyslerp::math::MathError::NoGeodesic { .. }) {
                    ways.push("--hemisphere lorentz".to_string());
                }
                ways.push("--on-invalid euclidean".to_string());
                format!(" (try {})", ways.join(" or "))
            }
            _ => String::new(),
        },
        _ => String::new(),
    };
    format!("{e}{hint}")
}
