//! `resample` over one file or many: the jobs run on `--jobs` workers,
//! each holding one asset at a time, and their results are reported in
//! input order.

use std::collections::BTreeMap;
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
    /// Keys written over the resampled channels, and what dense frames would be.
    keys: usize,
    keys_dense: usize,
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

/// `keyslerp resample`: one file to one file, or files and folders into a
/// folder; the exit status.
pub fn resample(args: &ResampleArgs, options: &ResampleOptions, roots: &ReadRoots) -> Result<u8, String> {
    let single = args.inputs.len() == 1 && !args.inputs[0].is_dir();
    let jobs = if single {
        if args.to.is_some() {
            return Err("--to applies only when the output is a folder (several inputs or a folder)".into());
        }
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
        if (args.output.exists() && !args.output.is_dir()) || OutputFormat::from_path(&args.output).is_some() {
            return Err(format!(
                "{}: with several inputs or a folder, the output must be a folder",
                args.output.display()
            ));
        }
        let same = |a: &Path, b: &Path| a.canonicalize().ok().is_some_and(|a| b.canonicalize().ok() == Some(a));
        if let Some(input) = args.inputs.iter().find(|i| i.is_dir() && same(i, &args.output)) {
            return Err(format!(
                "{}: the output folder is the input folder {}; give another",
                args.output.display(),
                input.display()
            ));
        }
        let to = args.to.map(|t| match t {
            ToFormat::Glb => OutputFormat::Glb,
            ToFormat::Gltf => OutputFormat::Gltf,
        });
        plan(&find_inputs(&args.inputs, Some(&args.output)), &args.output, to).map_err(|e| e.to_string())?
    };
    crate::remove_temporaries_when_interrupted();
    let mut results = Results::new(args, single);
    let bar = Progress::new(jobs.len(), !single);
    let workers = workers(args.jobs, jobs.len());
    // The threads that evaluate are shared among the files in hand.
    let threads = (keyslerp::available_threads() / workers).max(1);
    run(
        jobs.len(),
        workers,
        args.fail_fast,
        |i| {
            bar.started(&jobs[i].input);
            let start = Instant::now();
            let result = resample_one(&jobs[i], options, roots, !single, threads);
            let failed = result.is_err();
            let outcome = Outcome {
                result,
                seconds: start.elapsed().as_secs_f64(),
            };
            (outcome, failed)
        },
        |i, outcome| {
            bar.suspend(|| results.add(&jobs[i], &outcome));
            bar.done();
        },
    );
    bar.finish();
    results.finish(jobs.len())
}

/// The number of workers: `--jobs`, or the number of cores, and no more
/// than there are jobs.
pub fn workers(jobs: Option<u16>, count: usize) -> usize {
    jobs.map_or_else(keyslerp::machine_threads, usize::from)
        .min(count.max(1))
}

/// Runs `work` on jobs `0..count` on `workers` threads (one worker: the
/// calling thread; more: threads of their own), each taking the next job
/// when it is done with one (so at most `workers` are in hand at once),
/// and hands each result to `done` in job order, as soon as every job
/// before it is done. `work` also says whether the job failed; with
/// `fail_fast`, no job starts after one failed, and `done` is not called
/// for jobs not run.
pub fn run<T: Send>(
    count: usize,
    workers: usize,
    fail_fast: bool,
    work: impl Fn(usize) -> (T, bool) + Sync,
    done: impl FnMut(usize, T) + Send,
) {
    // One worker works on this thread: one file starts no thread of its own.
    if workers <= 1 {
        let mut done = done;
        for i in 0..count {
            let (result, bad) = work(i);
            done(i, result);
            if bad && fail_fast {
                break;
            }
        }
        return;
    }
    struct InOrder<T, F> {
        next: usize,
        waiting: BTreeMap<usize, Option<T>>,
        done: F,
    }
    let next_job = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let order = Mutex::new(InOrder {
        next: 0,
        waiting: BTreeMap::new(),
        done,
    });
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    let i = next_job.fetch_add(1, Ordering::SeqCst);
                    if i >= count {
                        break;
                    }
                    let result = if fail_fast && failed.load(Ordering::SeqCst) {
                        None
                    } else {
                        let (result, bad) = work(i);
                        if bad {
                            failed.store(true, Ordering::SeqCst);
                        }
                        Some(result)
                    };
                    let mut order = order.lock().expect("no worker panics");
                    order.waiting.insert(i, result);
                    while let Some(result) = {
                        let next = order.next;
                        order.waiting.remove(&next)
                    } {
                        let next = order.next;
                        order.next += 1;
                        if let Some(result) = result {
                            (order.done)(next, result);
                        }
                    }
                }
            });
        }
    });
}

/// A progress bar on standard error, on a terminal only (never in CI or on
/// a pipe): files done of total, the file being worked on, time left.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
}

impl Progress {
    pub fn new(total: usize, wanted: bool) -> Progress {
        use std::io::IsTerminal as _;
        let shown = wanted && std::io::stderr().is_terminal() && std::env::var_os("CI").is_none();
        let bar = shown.then(|| {
            let bar =
                indicatif::ProgressBar::with_draw_target(Some(total as u64), indicatif::ProgressDrawTarget::stderr());
            bar.set_style(
                indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} files, {eta} left: {wide_msg}")
                    .expect("a valid template"),
            );
            bar
        });
        Progress { bar }
    }

    pub fn started(&self, file: &Path) {
        if let Some(bar) = &self.bar {
            bar.set_message(file.display().to_string());
        }
    }

    pub fn done(&self) {
        if let Some(bar) = &self.bar {
            bar.inc(1);
        }
    }

    /// Runs `f`, which prints, with the bar out of the way.
    pub fn suspend<R>(&self, f: impl FnOnce() -> R) -> R {
        match &self.bar {
            Some(bar) => bar.suspend(f),
            None => f(),
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// Reads, resamples and writes one job's output (creating its folder in a
/// batch). The resampled document is kept for the report; its buffers are
/// dropped.
fn resample_one(
    job: &Job,
    options: &ResampleOptions,
    roots: &ReadRoots,
    batch: bool,
    threads: usize,
) -> Result<Written, String> {
    let asset = Asset::open_within(&job.input, roots).map_err(with_hint)?;
    let model = keyslerp::Model::new_on(&asset, options, threads);
    model.ensure_ok().map_err(|e| with_hint(e.in_file(&job.input)))?;
    if batch
        && let Some(dir) = job.output.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create folder: {e}", dir.display()))?;
    }
    // Evaluated while written: only the samplers in hand are held.
    let summaries = keyslerp::gltf_io::write_resampled_on(&model, &job.output, threads).map_err(|e| e.to_string())?;
    let mut sources = vec![job.input.clone()];
    sources.extend(asset.buffer_files().iter().cloned());
    if !batch {
        crate::left_to_exit(model);
        crate::left_to_exit(asset);
    }
    Ok(Written {
        warnings: warnings(&summaries, &job.input),
        summaries,
        sources,
    })
}

/// The results of a run, printed file by file in input order.
struct Results<'a> {
    args: &'a ResampleArgs,
    single: bool,
    resampled: usize,
    failed: usize,
    frames: usize,
    depfile: String,
    /// The error of a one-file run, which `main` prints.
    error: Option<String>,
    /// The first failure to write to standard output.
    stdout: Option<String>,
}

impl<'a> Results<'a> {
    fn new(args: &'a ResampleArgs, single: bool) -> Results<'a> {
        Results {
            args,
            single,
            resampled: 0,
            failed: 0,
            frames: 0,
            depfile: String::new(),
            error: None,
            stdout: None,
        }
    }

    fn add(&mut self, job: &Job, outcome: &Outcome) {
        let args = self.args;
        let mut line = JsonLine {
            input: job.input.display().to_string(),
            output: job.output.display().to_string(),
            status: "ok",
            error: None,
            animations: 0,
            channels: 0,
            frames: 0,
            keys: 0,
            keys_dense: 0,
            sign_flips_repaired: 0,
            seconds: outcome.seconds,
        };
        match &outcome.result {
            Ok(written) => {
                self.resampled += 1;
                for warning in &written.warnings {
                    eprintln!("keyslerp: warning: {warning}");
                }
                let s = &written.summaries;
                line.animations = s.len();
                line.channels = s.iter().map(|a| a.resampled_channels).sum();
                line.frames = s.iter().map(|a| a.frames).sum();
                line.sign_flips_repaired = s.iter().map(|a| a.sign_flips_repaired).sum();
                line.keys = s.iter().map(|a| a.keys_written).sum();
                line.keys_dense = s.iter().map(|a| a.keys_dense).sum();
                let kept: usize = s.iter().map(|a| a.kept_channels).sum();
                self.frames += line.frames;
                let mut targets = vec![job.output.clone()];
                if OutputFormat::from_path(&job.output) == Some(OutputFormat::Gltf) {
                    targets.push(job.output.with_extension("bin"));
                }
                for target in targets {
                    self.depfile.push_str(&depfile_rule(&target, &written.sources));
                }
                if args.format == ResampleFormat::Text && !args.quiet {
                    let reduced = match args.frames.reduction() {
                        Some(_) => format!(", keys reduced from {} to {}", line.keys_dense, line.keys),
                        None => String::new(),
                    };
                    eprintln!(
                        "keyslerp: wrote {}: {} animation(s), {} channel(s) resampled at {} fps ({} frames){reduced}, {kept} kept, {} sign flip(s) repaired",
                        job.output.display(),
                        s.len(),
                        line.channels,
                        args.frames.fps,
                        line.frames,
                        line.sign_flips_repaired
                    );
                }
            }
            Err(message) => {
                self.failed += 1;
                line.status = "error";
                line.error = Some(message);
                if args.format == ResampleFormat::Text {
                    if self.single {
                        self.error = Some(message.clone());
                    } else {
                        eprintln!("keyslerp: error: {}", crate::one_line(message));
                    }
                }
            }
        }
        if args.format == ResampleFormat::Json {
            self.print(&serde_json::to_string(&line).expect("plain data serialises"));
        }
    }

    fn print(&mut self, line: &str) {
        let mut stdout = std::io::stdout().lock();
        if let Err(e) = writeln!(stdout, "{line}").and_then(|()| stdout.flush())
            && self.stdout.is_none()
        {
            self.stdout = Some(format!("cannot write to standard output: {e}"));
        }
    }

    /// Writes the depfile and the total; the exit status.
    fn finish(mut self, jobs: usize) -> Result<u8, String> {
        if let Some(error) = self.error.take() {
            return Err(error);
        }
        let args = self.args;
        if let Some(path) = &args.depfile {
            keyslerp::gltf_io::write_atomically(path, self.depfile.as_bytes()).map_err(|e| e.to_string())?;
        }
        let not_run = jobs - self.resampled - self.failed;
        match args.format {
            ResampleFormat::Text if !self.single && !args.quiet => {
                let skipped = if not_run > 0 {
                    format!(", {not_run} not run")
                } else {
                    String::new()
                };
                eprintln!(
                    "keyslerp: resampled {} file(s), {} failed{skipped}, {} frames written",
                    self.resampled, self.failed, self.frames
                );
            }
            ResampleFormat::Json => {
                let summary = JsonSummary {
                    summary: true,
                    files: jobs,
                    resampled: self.resampled,
                    failed: self.failed,
                    not_run,
                    frames: self.frames,
                };
                self.print(&serde_json::to_string(&summary).expect("plain data serialises"));
            }
            ResampleFormat::Text => {}
        }
        if let Some(e) = self.stdout {
            return Err(e);
        }
        Ok(if self.failed > 0 || not_run > 0 { EXIT_ERROR } else { 0 })
    }
}
