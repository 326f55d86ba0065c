//! `resample` over one file or many: the jobs run on `--jobs` workers,
//! each holding one asset at a time, and their results are reported in
//! input order.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use keyslerp::batch::{Job, depfile_rule, find_inputs, plan};
use keyslerp::{Asset, OutputFormat, ReadRoots, ResampleOptions};
use serde::Serialize;

use crate::{EXIT_ERROR, ResampleArgs, ResampleFormat, ToFormat, warnings, with_hint};

/// What became of one job.
struct Outcome {
    result: Result<Written, String>,
    seconds: f64,
}

/// A written output.
struct Written {
    summaries: Vec<keyslerp::AnimationSummary>,
    /// Warnings about its interpolation.
    warnings: Vec<String>,
    /// The files it was made from: the input and every buffer file read.
    sources: Vec<PathBuf>,
}

/// One line of `--format json`.
#[derive(Serialize)]
struct JsonLine<'a> {
    input: String,
    output: String,
    status: &'a str,
    error: Option<&'a str>,
    animations: usize,
    channels: usize,
    frames: usize,
    sign_flips_repaired: usize,
    seconds: f64,
}

/// The last line of `--format json`.
#[derive(Serialize)]
struct JsonSummary {
    summary: bool,
    files: usize,
    resampled: usize,
    failed: usize,
    not_run: usize,
    frames: usize,
}

pub fn resample(args: &ResampleArgs, options: &ResampleOptions, roots: &ReadRoots) -> Result<u8, String> {
    let single = args.inputs.len() == 1 && !args.inputs[0].is_dir();
    let jobs = if single {
        if OutputFormat::from_path(&args.output).is_none() {
            return Err(format!(
                "{}: output file name must end in .glb or .gltf",
                args.output.display()
            ));
        }
        vec![Job {
            input: args.inputs[0].clone(),
            output: args.output.clone(),
        }]
    } else {
        if args.output.exists() && !args.output.is_dir() {
            return Err(format!(
                "{}: with several inputs or a folder, the output must be a folder",
                args.output.display()
            ));
        }
        let to = args.to.map(|t| match t {
            ToFormat::Glb => OutputFormat::Glb,
            ToFormat::Gltf => OutputFormat::Gltf,
        });
        plan(&find_inputs(&args.inputs, Some(&args.output)), &args.output, to).map_err(|e| e.to_string())?
    };
    let workers = args
        .jobs
        .map_or_else(
            || std::thread::available_parallelism().map_or(1, |n| n.get()),
            usize::from,
        )
        .min(jobs.len().max(1));
    let outcomes = run(&jobs, workers, args.fail_fast, |job| {
        resample_one(job, options, roots, !single)
    });
    report(args, &jobs, &outcomes, single)
}

/// Runs `work` on every job on `workers` threads, each taking the next job
/// when it is done with one; with `fail_fast`, no job starts after one
/// failed. The outcomes are in job order (`None` for jobs not run).
fn run(
    jobs: &[Job],
    workers: usize,
    fail_fast: bool,
    work: impl Fn(&Job) -> Result<Written, String> + Sync,
) -> Vec<Option<Outcome>> {
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let outcomes: Mutex<Vec<Option<Outcome>>> = Mutex::new((0..jobs.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    if fail_fast && failed.load(Ordering::SeqCst) {
                        break;
                    }
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(job) = jobs.get(i) else { break };
                    let start = Instant::now();
                    let result = work(job);
                    if result.is_err() {
                        failed.store(true, Ordering::SeqCst);
                    }
                    let outcome = Outcome {
                        result,
                        seconds: start.elapsed().as_secs_f64(),
                    };
                    outcomes.lock().expect("no worker panics")[i] = Some(outcome);
                }
            });
        }
    });
    outcomes.into_inner().expect("no worker panics")
}

/// Reads, resamples and writes one job's output (creating its folder in a
/// batch). The resampled document is kept for the report; its buffers are
/// dropped.
fn resample_one(job: &Job, options: &ResampleOptions, roots: &ReadRoots, batch: bool) -> Result<Written, String> {
    let asset = Asset::open_within(&job.input, roots).map_err(with_hint)?;
    let out = keyslerp::resample(&asset, options).map_err(|e| with_hint(e.in_file(&job.input)))?;
    if batch
        && let Some(dir) = job.output.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create folder: {e}", dir.display()))?;
    }
    out.write(&job.output).map_err(|e| e.to_string())?;
    let mut sources = vec![job.input.clone()];
    sources.extend(asset.buffer_files().iter().cloned());
    Ok(Written {
        summaries: out.summaries().to_vec(),
        warnings: warnings(&out, &job.input),
        sources,
    })
}

/// Prints the results, writes the depfile, and gives the exit status.
fn report(args: &ResampleArgs, jobs: &[Job], outcomes: &[Option<Outcome>], single: bool) -> Result<u8, String> {
    let mut stdout = std::io::stdout().lock();
    let (mut resampled, mut failed, mut not_run, mut total_frames) = (0, 0, 0, 0);
    let mut depfile = String::new();
    for (job, outcome) in jobs.iter().zip(outcomes) {
        let Some(outcome) = outcome else {
            not_run += 1;
            continue;
        };
        let (line, error) = match &outcome.result {
            Ok(written) => {
                resampled += 1;
                for warning in &written.warnings {
                    eprintln!("keyslerp: warning: {warning}");
                }
                let s = &written.summaries;
                let channels: usize = s.iter().map(|a| a.resampled_channels).sum();
                let kept: usize = s.iter().map(|a| a.kept_channels).sum();
                let frames: usize = s.iter().map(|a| a.frames).sum();
                let flips: usize = s.iter().map(|a| a.sign_flips_repaired).sum();
                total_frames += frames;
                let mut targets = vec![job.output.clone()];
                if OutputFormat::from_path(&job.output) == Some(OutputFormat::Gltf) {
                    targets.push(job.output.with_extension("bin"));
                }
                for target in targets {
                    depfile.push_str(&depfile_rule(&target, &written.sources));
                }
                if args.format == ResampleFormat::Text && !args.quiet {
                    eprintln!(
                        "keyslerp: wrote {}: {} animation(s), {channels} channel(s) resampled at {} fps ({frames} frames), {kept} kept, {flips} sign flip(s) repaired",
                        job.output.display(),
                        s.len(),
                        args.frames.fps
                    );
                }
                (
                    JsonLine {
                        input: job.input.display().to_string(),
                        output: job.output.display().to_string(),
                        status: "ok",
                        error: None,
                        animations: s.len(),
                        channels,
                        frames,
                        sign_flips_repaired: flips,
                        seconds: outcome.seconds,
                    },
                    None,
                )
            }
            Err(message) => {
                failed += 1;
                (
                    JsonLine {
                        input: job.input.display().to_string(),
                        output: job.output.display().to_string(),
                        status: "error",
                        error: Some(message),
                        animations: 0,
                        channels: 0,
                        frames: 0,
                        sign_flips_repaired: 0,
                        seconds: outcome.seconds,
                    },
                    Some(message),
                )
            }
        };
        match args.format {
            ResampleFormat::Text => {
                if let Some(message) = error {
                    if single {
                        // The one-file run ends with its error, as `main` prints it.
                        return Err(message.clone());
                    }
                    eprintln!("keyslerp: error: {}", crate::one_line(message));
                }
            }
            ResampleFormat::Json => {
                let text = serde_json::to_string(&line).expect("plain data serialises");
                writeln!(stdout, "{text}").map_err(|e| format!("cannot write to standard output: {e}"))?;
            }
        }
    }
    if let Some(path) = &args.depfile {
        write_atomically(path, depfile.as_bytes())?;
    }
    match args.format {
        ResampleFormat::Text if !single && !args.quiet => {
            let skipped = if not_run > 0 {
                format!(", {not_run} not run")
            } else {
                String::new()
            };
            eprintln!(
                "keyslerp: resampled {resampled} file(s), {failed} failed{skipped}, {total_frames} frames written"
            );
        }
        ResampleFormat::Json => {
            let summary = JsonSummary {
                summary: true,
                files: jobs.len(),
                resampled,
                failed,
                not_run,
                frames: total_frames,
            };
            let text = serde_json::to_string(&summary).expect("plain data serialises");
            writeln!(stdout, "{text}").map_err(|e| format!("cannot write to standard output: {e}"))?;
        }
        ResampleFormat::Text => {}
    }
    Ok(if failed > 0 || not_run > 0 { EXIT_ERROR } else { 0 })
}

/// Writes `bytes` to a new file beside `path` and renames it into place.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let fail = |e: std::io::Error| format!("{}: cannot write the depfile: {e}", path.display());
    let mut tmp = tempfile::Builder::new()
        .prefix(".keyslerp-")
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(fail)?;
    tmp.write_all(bytes).map_err(fail)?;
    tmp.persist(path).map_err(|e| fail(e.error))?;
    Ok(())
}
