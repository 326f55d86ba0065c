//! The `keyslerp` command line: a thin layer over the library.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use keyslerp::track::TrackError;
use keyslerp::{
    Asset, Axis, AxisChoice, ErrorKind, FrameRate, Hemisphere, MinkowskiOptions, OnInvalid, ResampleOptions, Space,
};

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
}

#[derive(Debug, clap::Args)]
struct ResampleArgs {
    /// Input .gltf or .glb.
    input: PathBuf,
    /// Output file: .glb writes binary glTF, .gltf writes JSON plus a .bin beside it.
    #[arg(short, long)]
    output: PathBuf,
    /// Frames per second: an integer, a decimal or a ratio (60, 29.97, 30000/1001).
    #[arg(long, default_value = "30", value_parser = parse_rate, allow_negative_numbers = true)]
    fps: FrameRate,
    /// Interpolation space for linear rotation segments.
    #[arg(long, value_enum, default_value_t = SpaceArg::Euclidean)]
    space: SpaceArg,
    /// Minkowski space: the rotation axis that is timelike; auto picks, per
    /// track, the axis with the most segments that have a path [default: auto].
    #[arg(long, value_enum, value_name = "AXIS")]
    timelike_axis: Option<AxisArg>,
    /// Minkowski space: which representative of each second key to use:
    /// euclidean (the shorter arc, as glTF players) or lorentz (the paper's
    /// rule, which may turn the long way) [default: euclidean].
    #[arg(long, value_enum)]
    hemisphere: Option<HemisphereArg>,
    /// Minkowski space: for a segment with no Minkowski path, fail (error) or
    /// interpolate it by Euclidean slerp and count it (euclidean) [default: error].
    #[arg(long, value_enum, value_name = "POLICY")]
    on_invalid: Option<OnInvalidArg>,
    /// Print nothing on success.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum SpaceArg {
    /// Classic quaternion slerp, shorter arc.
    Euclidean,
    /// Slerp on the Lorentzian unit sphere with split quaternions.
    Minkowski,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum AxisArg {
    X,
    Y,
    Z,
    Auto,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum HemisphereArg {
    Euclidean,
    Lorentz,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum OnInvalidArg {
    Error,
    Euclidean,
}

fn parse_rate(s: &str) -> Result<FrameRate, String> {
    s.parse().map_err(|e: keyslerp::resample::FrameRateError| e.to_string())
}

/// Exit status for errors of any kind (usage, I/O, invalid asset).
const EXIT_ERROR: u8 = 2;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let _ = e.print();
                return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                    ExitCode::from(EXIT_ERROR)
                } else {
                    ExitCode::SUCCESS
                };
            }
            eprintln!("keyslerp: error: {} (see 'keyslerp --help')", one_line(&e.to_string()));
            return ExitCode::from(EXIT_ERROR);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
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

fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Resample(args) => resample(args),
    }
}

fn resample(args: ResampleArgs) -> Result<(), String> {
    let space = space(&args)?;
    if keyslerp::OutputFormat::from_path(&args.output).is_none() {
        return Err(format!(
            "{}: output file name must end in .glb or .gltf",
            args.output.display()
        ));
    }
    let asset = Asset::open(&args.input).map_err(|e| e.to_string())?;
    let options = ResampleOptions { rate: args.fps, space };
    let out = keyslerp::resample(&asset, &options).map_err(|e| {
        let hint = hint(&e.kind);
        format!("{}{hint}", e.in_file(&args.input))
    })?;
    out.write(&args.output).map_err(|e| e.to_string())?;
    warn_about(&out, &args);
    if !args.quiet {
        let s = out.summaries();
        let channels: usize = s.iter().map(|a| a.resampled_channels).sum();
        let kept: usize = s.iter().map(|a| a.kept_channels).sum();
        let frames: usize = s.iter().map(|a| a.frames).sum();
        let flips: usize = s.iter().map(|a| a.sign_flips_repaired).sum();
        eprintln!(
            "keyslerp: wrote {}: {} animation(s), {channels} channel(s) resampled at {} fps ({frames} frames), {kept} kept, {flips} sign flip(s) repaired",
            args.output.display(),
            s.len(),
            args.fps
        );
    }
    Ok(())
}

fn space(args: &ResampleArgs) -> Result<Space, String> {
    if let SpaceArg::Euclidean = args.space {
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
    let axis = match args.timelike_axis.unwrap_or(AxisArg::Auto) {
        AxisArg::X => AxisChoice::Fixed(Axis::X),
        AxisArg::Y => AxisChoice::Fixed(Axis::Y),
        AxisArg::Z => AxisChoice::Fixed(Axis::Z),
        AxisArg::Auto => AxisChoice::Auto,
    };
    let hemisphere = match args.hemisphere.unwrap_or(HemisphereArg::Euclidean) {
        HemisphereArg::Euclidean => Hemisphere::Euclidean,
        HemisphereArg::Lorentz => Hemisphere::Lorentz,
    };
    let on_invalid = match args.on_invalid.unwrap_or(OnInvalidArg::Error) {
        OnInvalidArg::Error => OnInvalid::Error,
        OnInvalidArg::Euclidean => OnInvalid::Euclidean,
    };
    Ok(Space::Minkowski(MinkowskiOptions {
        axis,
        hemisphere,
        on_invalid,
    }))
}

/// Warnings about the Minkowski interpolation, printed even with --quiet.
fn warn_about(out: &keyslerp::Resampled, args: &ResampleArgs) {
    let mut total = keyslerp::RotationReport::default();
    for s in out.summaries() {
        total.add(&s.rotation);
    }
    let file = args.output.display();
    if total.euclidean_fallbacks > 0 {
        eprintln!(
            "keyslerp: warning: {file}: {} segment(s) had no Minkowski path and were interpolated by Euclidean slerp",
            total.euclidean_fallbacks
        );
    }
    if total.near_null_keys > 0 {
        eprintln!(
            "keyslerp: warning: {file}: {} key(s) lie near the light cone (|N| < {}): strong timing distortion",
            total.near_null_keys,
            keyslerp::track::NEAR_NULL_WARNING
        );
    }
    if total.obtuse_segments > 0 {
        eprintln!(
            "keyslerp: warning: {file}: {} segment(s) have c < 0 (an elliptic arc past 90°; --hemisphere lorentz would turn the other way)",
            total.obtuse_segments
        );
    }
    if total.long_way_segments > 0 {
        eprintln!(
            "keyslerp: warning: {file}: {} segment(s) turn the long way in SO(3) under --hemisphere lorentz",
            total.long_way_segments
        );
    }
}

/// What the user can do about a Minkowski segment with no path.
fn hint(kind: &ErrorKind) -> String {
    let ErrorKind::Channel { source, .. } = kind else {
        return String::new();
    };
    let TrackError::NoMinkowskiPath { reason, valid_axes, .. } = &**source else {
        return String::new();
    };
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
