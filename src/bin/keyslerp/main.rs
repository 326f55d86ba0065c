//! The `keyslerp` command line: a thin layer over the library.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use keyslerp::{Asset, FrameRate, ResampleOptions, Space};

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
    let space = match args.space {
        SpaceArg::Euclidean => Space::Euclidean,
        SpaceArg::Minkowski => return Err("--space minkowski is not supported yet; use --space euclidean".into()),
    };
    if keyslerp::OutputFormat::from_path(&args.output).is_none() {
        return Err(format!(
            "{}: output file name must end in .glb or .gltf",
            args.output.display()
        ));
    }
    let asset = Asset::open(&args.input).map_err(|e| e.to_string())?;
    let options = ResampleOptions { rate: args.fps, space };
    let out = keyslerp::resample(&asset, &options).map_err(|e| e.in_file(&args.input).to_string())?;
    out.write(&args.output).map_err(|e| e.to_string())?;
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
