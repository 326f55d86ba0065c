//! Times the phases of `resample` in one process, the fastest of many
//! repetitions each (robust to a noisy machine), for profiling:
//!
//!     cargo run --release --example phases -- ASSET [REPEATS] [--minkowski] [--fps RATE]
//!
//! Prints the fastest open (read and parse), model (checks) and evaluation
//! (dense frames, in parallel, assembled into the output) times.
use std::time::{Duration, Instant};

use keyslerp::{Asset, AxisChoice, MinkowskiOptions, Model, ResampleOptions, Space};

fn fastest<T>(repeats: usize, mut f: impl FnMut() -> T) -> (Duration, T) {
    let mut best = Duration::MAX;
    let mut last = None;
    for _ in 0..repeats {
        let start = Instant::now();
        let value = f();
        best = best.min(start.elapsed());
        last = Some(value);
    }
    (best, last.expect("at least one repeat"))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .expect("usage: phases ASSET [REPEATS] [--minkowski] [--fps RATE]");
    let repeats = args.get(1).and_then(|r| r.parse().ok()).unwrap_or(20);
    let mut options = ResampleOptions::default();
    if let Some(i) = args.iter().position(|a| a == "--fps") {
        let rate = args.get(i + 1).expect("--fps takes a rate");
        options.rate = rate.parse().expect("a frame rate, as the command line takes it");
    }
    if args.iter().any(|a| a == "--minkowski") {
        options.space = Space::Minkowski(MinkowskiOptions {
            axis: AxisChoice::Auto,
            on_invalid: keyslerp::OnInvalid::Euclidean,
            ..Default::default()
        });
    }
    let (open, asset) = fastest(repeats, || {
        Asset::open(std::path::Path::new(path)).expect("readable asset")
    });
    let (model, _) = fastest(repeats, || Model::new(&asset, &options).problems().len());
    let model_value = Model::new(&asset, &options);
    let (eval, out) = fastest(repeats, || keyslerp::resample_model(&model_value).expect("resamples"));
    let frames: usize = out.summaries().iter().map(|s| s.frames).sum();
    println!(
        "open {:.2} ms, model {:.2} ms, evaluate {:.2} ms ({frames} frames)",
        open.as_secs_f64() * 1e3,
        model.as_secs_f64() * 1e3,
        eval.as_secs_f64() * 1e3,
    );
}
