//! Frame rates and the output time grid.
//!
//! A frame rate is an exact rational `num/den` frames per second, so NTSC
//! rates such as 30000/1001 land on the same frames a DCC tool uses.

use std::fmt;
use std::str::FromStr;

use crate::track::{Plan, Property, RotationReport, SignContinuity, Space, Track, TrackError};

/// Highest accepted frame rate, frames per second.
pub const MAX_FPS: f64 = 10_000.0;

/// Grid times closer than this to a clip's first or last key time are
/// replaced by that key time, seconds.
pub const SNAP_TOLERANCE: f64 = 1e-6;

/// An exact frame rate in frames per second.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameRate {
    num: u64,
    den: u64,
}

/// Why a frame rate was rejected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameRateError {
    /// Not an integer, decimal or ratio of integers.
    #[error("expected a number such as 30, 29.97 or 30000/1001")]
    Syntax,
    /// Zero, or past [`MAX_FPS`].
    #[error("frame rate must be greater than 0 and at most 10000")]
    OutOfRange,
}

impl FrameRate {
    /// The rate `num/den`; fails for a zero denominator, a zero rate or one
    /// above [`MAX_FPS`].
    pub fn new(num: u64, den: u64) -> Result<FrameRate, FrameRateError> {
        if den == 0 || num == 0 || num as f64 / den as f64 > MAX_FPS {
            return Err(FrameRateError::OutOfRange);
        }
        let g = gcd(num, den);
        Ok(FrameRate {
            num: num / g,
            den: den / g,
        })
    }

    /// Frames per second as f64.
    pub fn fps(self) -> f64 {
        self.num as f64 / self.den as f64
    }

    /// Numerator and denominator, in lowest terms.
    pub fn ratio(self) -> (u64, u64) {
        (self.num, self.den)
    }

    /// The time of frame `k`, `k·den/num` seconds.
    pub fn frame_time(self, k: i64) -> f64 {
        k as f64 * self.den as f64 / self.num as f64
    }
}

impl Default for FrameRate {
    fn default() -> Self {
        FrameRate { num: 30, den: 1 }
    }
}

impl fmt::Display for FrameRate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.den == 1 {
            write!(f, "{}", self.num)
        } else {
            write!(f, "{}/{}", self.num, self.den)
        }
    }
}

fn gcd(mut a: u64, mut b: u64) -> u64 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// Parses `60`, `29.97` (exactly 2997/100) or `30000/1001`.
impl FromStr for FrameRate {
    type Err = FrameRateError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let s = s.trim();
        let (num, den) = match s.split_once('/') {
            Some((n, d)) => (parse_decimal(n)?, parse_decimal(d)?),
            None => (parse_decimal(s)?, (1, 1)),
        };
        // (n0/n1) / (d0/d1) = n0·d1 / (n1·d0)
        let n = num.0.checked_mul(den.1).ok_or(FrameRateError::OutOfRange)?;
        let d = num.1.checked_mul(den.0).ok_or(FrameRateError::OutOfRange)?;
        FrameRate::new(n, d)
    }
}

/// A non-negative decimal as an exact fraction (numerator, denominator).
fn parse_decimal(s: &str) -> Result<(u64, u64), FrameRateError> {
    let (int, frac) = s.split_once('.').unwrap_or((s, ""));
    if int.is_empty() && frac.is_empty()
        || !int.bytes().all(|b| b.is_ascii_digit())
        || !frac.bytes().all(|b| b.is_ascii_digit())
    {
        return Err(FrameRateError::Syntax);
    }
    let digits = format!("{int}{frac}");
    let digits = digits.trim_start_matches('0');
    if digits.len() > 15 || frac.len() > 12 {
        return Err(FrameRateError::OutOfRange);
    }
    let num = if digits.is_empty() {
        0
    } else {
        digits.parse().map_err(|_| FrameRateError::Syntax)?
    };
    Ok((num, 10u64.pow(frac.len() as u32)))
}

/// Most frames one animation may have: 2²⁴ (over 150 hours at 30 fps, 4.6
/// hours at 1000 fps).
pub const MAX_FRAMES: f64 = (1u64 << 24) as f64;

/// A key time for messages: as float32 (they come from float32), in
/// exponent form when large.
pub(crate) fn seconds(t: f64) -> String {
    let t = t as f32;
    if t.abs() >= 1e6 {
        format!("{t:e}")
    } else {
        format!("{t}")
    }
}

/// A clip too long for its frame rate.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error(
    "a clip from {} s to {} s at {fps} fps would have {frames:.3e} frames, over the limit of {MAX_FRAMES}",
    seconds(*start),
    seconds(*end)
)]
pub struct TooManyFrames {
    /// First key time.
    pub start: f64,
    /// Last key time.
    pub end: f64,
    /// The frame rate.
    pub fps: f64,
    /// The number of frames it would take.
    pub frames: f64,
}

/// The output times for a clip whose keys span `[start, end]`.
///
/// Every frame time `k/rate` in `[start, end]`, plus `start` and `end`
/// themselves. A frame time within [`SNAP_TOLERANCE`] of `start` or `end` is
/// replaced by it, so the clip keeps its exact first and last time and all
/// interior frames lie on the absolute frame grid.
///
/// Times are returned as they will be stored, float32, strictly increasing:
/// frames that float32 cannot tell apart from their predecessor are dropped
/// (only possible for clips far from t = 0 at very high rates).
///
/// `start` and `end` must be finite with `start <= end`. Fails, before
/// allocating, when the clip would have more than [`MAX_FRAMES`] frames.
pub fn time_grid(start: f64, end: f64, rate: FrameRate) -> Result<Vec<f32>, TooManyFrames> {
    let fps = rate.fps();
    let frames = frame_count_bound(start, end, rate);
    if frames.is_nan() || frames > MAX_FRAMES {
        return Err(TooManyFrames {
            start,
            end,
            fps,
            frames,
        });
    }
    // Both bounds are now within ±2⁵³ frames of each other and of zero.
    let first = ((start - SNAP_TOLERANCE) * fps).ceil() as i64;
    let last = ((end + SNAP_TOLERANCE) * fps).floor() as i64;
    let mut grid: Vec<f32> = Vec::with_capacity((last - first).max(0) as usize + 2);
    let push = |t: f64, grid: &mut Vec<f32>| {
        let t = t as f32;
        if grid.last().is_none_or(|&l| t > l) {
            grid.push(t);
        }
    };
    push(start, &mut grid);
    for k in first..=last {
        let t = rate.frame_time(k);
        if t - start > SNAP_TOLERANCE && end - t > SNAP_TOLERANCE {
            push(t, &mut grid);
        }
    }
    let end32 = end as f32;
    if grid.last().is_some_and(|&l| l >= end32) && grid.len() > 1 {
        grid.pop();
    }
    push(end, &mut grid);
    Ok(grid)
}

/// Which times the output keys may have.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum KeyTimes {
    /// The frame grid only ([`time_grid`]): integer frames in a DCC tool.
    #[default]
    Frames,
    /// The frame grid and every key time of the input's resampled
    /// samplers, so the input's corners are kept and the output is exact
    /// between frames where the input is piecewise linear.
    FramesAndKeys,
}

impl KeyTimes {
    /// Names for options: `frames`, `frames+keys`.
    pub const NAMES: &[(&str, KeyTimes)] = &[("frames", KeyTimes::Frames), ("frames+keys", KeyTimes::FramesAndKeys)];
}

/// `grid` (strictly increasing float32 times) merged with `keys` (float32
/// key times inside the grid's span, in any order): strictly increasing,
/// every time once.
pub fn merge_times(grid: Vec<f32>, keys: impl IntoIterator<Item = f32>) -> Vec<f32> {
    let mut all = grid;
    all.extend(keys);
    all.sort_by(f32::total_cmp);
    all.dedup();
    all
}

/// An upper bound on the number of frames [`time_grid`] returns, computed
/// without allocating; infinite or NaN for absurd clips (which then fail
/// every limit). Also bounds |start|·fps, so frame indices fit an `i64`.
pub fn frame_count_bound(start: f64, end: f64, rate: FrameRate) -> f64 {
    let n = (end - start) * rate.fps() + 3.0;
    // Frame indices of clips far from t = 0 must also stay exact.
    if start.abs().max(end.abs()) * rate.fps() > 9.0e15 {
        f64::INFINITY
    } else {
        n
    }
}

/// A track evaluated at output frames, as they are written.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseTrack {
    /// `width` scalars per frame, each rounded to float32 (the values the
    /// output file stores), rotations unit length and sign-continuous.
    pub values: Vec<f64>,
    /// What happened to the LINEAR rotation segments.
    pub report: RotationReport,
    /// Sign discontinuities repaired (rotations).
    pub sign_flips: usize,
}

/// Evaluates `track` at `frames` (seconds, non-decreasing) in `space`: the
/// one place where output frames are made, for writing and for reports.
pub fn dense_frames(track: &Track, frames: &[f64], space: Space) -> Result<DenseTrack, TrackError> {
    let (plan, report) = track.rotation_segments(space)?;
    dense_with(track, &plan, report, frames)
}

/// [`dense_frames`] with the slerp segments of a LINEAR rotation track
/// planned ([`Track::rotation_plan`]) and what happened to them.
pub fn dense_with(
    track: &Track,
    plan: &Plan,
    report: RotationReport,
    frames: &[f64],
) -> Result<DenseTrack, TrackError> {
    let mut values = Vec::with_capacity(frames.len() * track.width());
    let sign_flips = float32_frames(track, plan, frames, |run| values.extend(run.iter().map(|&v| v as f64)))?;
    Ok(DenseTrack {
        values,
        report,
        sign_flips,
    })
}

/// A track evaluated at output frames, as the file stores them.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseFloat32 {
    /// `width` float32 scalars per frame, little-endian: the values of
    /// [`dense_with`] converted to float32.
    pub bytes: Vec<u8>,
    /// What happened to the LINEAR rotation segments.
    pub report: RotationReport,
    /// Sign discontinuities repaired (rotations).
    pub sign_flips: usize,
}

/// [`dense_with`] written straight as float32 bytes: the same values and
/// the same errors, without the frames in f64.
pub fn dense_float32(
    track: &Track,
    plan: &Plan,
    report: RotationReport,
    frames: &[f64],
) -> Result<DenseFloat32, TrackError> {
    let mut bytes = Vec::with_capacity(frames.len() * track.width() * 4);
    // The frames are rounded straight into the bytes the file stores.
    let sign_flips = float32_runs(
        track,
        plan,
        frames,
        &mut IntoBytes {
            bytes: &mut bytes,
            start: 0,
        },
    )?;
    Ok(DenseFloat32 {
        bytes,
        report,
        sign_flips,
    })
}

/// Frames evaluated per run by [`float32_frames`]: a rotation run's float32
/// frames take 32 KiB, which a scan (`report`, `check`) holds on each
/// thread beside its own lists, and which stay in the cache while it reads
/// them.
const RUN: usize = 1 << 11;

/// The one place where output frames are made: evaluates `track` at
/// `frames`, a run of 2,048 frames (`RUN`) at a time (the segment cursor and the
/// signs carry across runs), makes rotations sign-continuous, and hands
/// every run of scalars, rounded to the float32 the file stores, to `put`.
/// Returns the sign discontinuities repaired; fails for the first value
/// past the float32 range.
pub fn float32_frames(
    track: &Track,
    plan: &Plan,
    frames: &[f64],
    put: impl FnMut(&[f32]),
) -> Result<usize, TrackError> {
    let rounded = Vec::with_capacity(RUN.min(frames.len()) * track.width());
    float32_runs(track, plan, frames, &mut ToCallback { rounded, put })
}

/// Where [`float32_runs`] puts the float32 scalars of each run.
trait Float32Runs {
    /// Appends scalars to the current run.
    fn extend(&mut self, values: impl Iterator<Item = f32>);
    /// Appends one rotation to the current run.
    fn push_rotation(&mut self, q: [f32; 4]);
    /// Ends the current run: `Err` with the position in the run of its
    /// first value that is not finite, and then the run goes nowhere.
    fn end_run(&mut self) -> Result<(), usize>;
}

/// Each run collected, then handed to a callback.
struct ToCallback<F> {
    rounded: Vec<f32>,
    put: F,
}

impl<F: FnMut(&[f32])> Float32Runs for ToCallback<F> {
    fn extend(&mut self, values: impl Iterator<Item = f32>) {
        self.rounded.extend(values);
    }

    #[inline(always)]
    fn push_rotation(&mut self, q: [f32; 4]) {
        self.rounded.extend_from_slice(&q);
    }

    fn end_run(&mut self) -> Result<(), usize> {
        let bad = first_not_finite(&self.rounded, |&v| v);
        if bad.is_none() {
            (self.put)(&self.rounded);
        }
        self.rounded.clear();
        bad.map_or(Ok(()), Err)
    }
}

/// Runs appended as the little-endian bytes the file stores.
struct IntoBytes<'a> {
    bytes: &'a mut Vec<u8>,
    /// Where the current run starts.
    start: usize,
}

impl Float32Runs for IntoBytes<'_> {
    fn extend(&mut self, values: impl Iterator<Item = f32>) {
        self.bytes.extend(values.flat_map(f32::to_le_bytes));
    }

    #[inline(always)]
    fn push_rotation(&mut self, q: [f32; 4]) {
        if cfg!(target_endian = "little") {
            self.bytes.extend_from_slice(bytemuck::bytes_of(&q));
        } else {
            self.bytes.extend(q.into_iter().flat_map(f32::to_le_bytes));
        }
    }

    fn end_run(&mut self) -> Result<(), usize> {
        let (run, _) = self.bytes[self.start..].as_chunks::<4>();
        self.start = self.bytes.len();
        first_not_finite(run, |b| f32::from_le_bytes(*b)).map_or(Ok(()), Err)
    }
}

/// [`float32_frames`] into `out`, a run at a time.
fn float32_runs(track: &Track, plan: &Plan, frames: &[f64], out: &mut impl Float32Runs) -> Result<usize, TrackError> {
    let width = track.width();
    let mut cursor = 0;
    let mut signs = SignContinuity::default();
    if track.is_slerp() {
        // One pass per run: each rotation is made, its sign continued and
        // rounded as soon as it is evaluated.
        for run in frames.chunks(RUN) {
            track.slerp_from(plan, run, &mut cursor, |q| {
                let q = signs.next(q);
                out.push_rotation([q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32]);
            });
            out.end_run().map_err(|i| TrackError::OutOfRange { time: run[i / 4] })?;
        }
        return Ok(signs.discontinuities);
    }
    let mut run_values = Vec::with_capacity(RUN.min(frames.len()) * width);
    for run in frames.chunks(RUN) {
        run_values.clear();
        track.sample_segments_from(plan, run, &mut run_values, &mut cursor)?;
        if track.property() == Property::Rotation {
            signs.apply(&mut run_values);
        }
        out.extend(run_values.iter().map(|&v| v as f32));
        out.end_run()
            .map_err(|i| TrackError::OutOfRange { time: run[i / width] })?;
    }
    Ok(signs.discontinuities)
}

/// The position of the first value that is not finite. The whole run is
/// tested first without stopping (which vectorises), and searched only
/// when it holds one.
fn first_not_finite<T>(values: &[T], value: impl Fn(&T) -> f32) -> Option<usize> {
    if values.iter().fold(true, |all, v| all & value(v).is_finite()) {
        return None;
    }
    values.iter().position(|v| !value(v).is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::make_sign_continuous;

    #[test]
    fn first_not_finite_finds_the_first() {
        let mut run = vec![0.5f32; 37];
        assert_eq!(first_not_finite(&run, |&v| v), None);
        run[30] = f32::INFINITY;
        run[12] = f32::NAN;
        assert_eq!(first_not_finite(&run, |&v| v), Some(12));
        assert_eq!(first_not_finite(&[], |&v: &f32| v), None);
    }

    #[test]
    fn float32_frames_are_the_dense_frames_in_runs() {
        // A rotation with a sign flip between keys and more frames than one run.
        let keys = [
            [0.0, 0.0, 0.0, 1.0],
            [
                0.0,
                0.0,
                -std::f64::consts::FRAC_1_SQRT_2,
                -std::f64::consts::FRAC_1_SQRT_2,
            ],
            [0.0, 0.6, 0.0, 0.8],
        ];
        let times = vec![0.0, 1.0, 2.0];
        let values: Vec<f64> = keys.iter().flatten().copied().collect();
        let track = Track::new(
            Property::Rotation,
            crate::track::Interpolation::Linear,
            4,
            times,
            values,
        )
        .unwrap();
        let frames: Vec<f64> = (0..=3 * RUN).map(|k| 2.0 * k as f64 / (3 * RUN) as f64).collect();
        let (plan, report) = track.rotation_plan(Space::Euclidean);
        // The reference: every frame in one pass, then the signs, then float32.
        let mut all = Vec::new();
        track.sample_segments(&plan, &frames, &mut all).unwrap();
        let flips = make_sign_continuous(&mut all);
        let want: Vec<u8> = all.iter().flat_map(|&v| (v as f32).to_le_bytes()).collect();
        let f32s = dense_float32(&track, &plan, report.clone(), &frames).unwrap();
        assert_eq!(f32s.bytes, want);
        let dense = dense_with(&track, &plan, report, &frames).unwrap();
        assert!(dense.values.iter().zip(&all).all(|(&d, &v)| d == v as f32 as f64));
        assert_eq!((f32s.sign_flips, dense.sign_flips), (flips, flips));
        // Key 1 is stored as the far sign, and so is key 2 against it.
        assert_eq!(flips, 2);
    }

    #[test]
    fn frames_past_float32_fail_at_the_first_in_every_sink() {
        // A cubic translation from 0 to 0 whose first out-tangent carries it
        // far past float32 in the middle; frames from t = −1, so that the
        // first run stays at the first key and the second run overflows.
        let mut values = vec![0.0; 18];
        values[6] = 1e40;
        let track = Track::new(
            Property::Translation,
            crate::track::Interpolation::CubicSpline,
            3,
            vec![0.0, 1.0],
            values,
        )
        .unwrap();
        let frames: Vec<f64> = (0..=3 * RUN)
            .map(|k| -1.0 + 2.0 * k as f64 / (3 * RUN) as f64)
            .collect();
        let mut all = Vec::new();
        track.sample_segments(&Plan::OnDemand, &frames, &mut all).unwrap();
        let first = all.iter().position(|&v| !(v as f32).is_finite()).unwrap();
        assert!(first / 3 > RUN, "the overflow starts in the second run");
        let want = TrackError::OutOfRange {
            time: frames[first / 3],
        };
        let dense = dense_float32(&track, &Plan::OnDemand, RotationReport::default(), &frames);
        assert_eq!(dense.unwrap_err(), want);
        let mut runs = 0;
        let scanned = float32_frames(&track, &Plan::OnDemand, &frames, |_| runs += 1);
        assert_eq!((scanned.unwrap_err(), runs), (want, 1));
    }

    #[test]
    fn parses_rates() {
        assert_eq!("30".parse::<FrameRate>().unwrap().ratio(), (30, 1));
        assert_eq!("29.97".parse::<FrameRate>().unwrap().ratio(), (2997, 100));
        assert_eq!("30000/1001".parse::<FrameRate>().unwrap().ratio(), (30000, 1001));
        assert_eq!("23.976".parse::<FrameRate>().unwrap().ratio(), (2997, 125));
        assert_eq!("10000".parse::<FrameRate>().unwrap().ratio(), (10000, 1));
        assert_eq!("0.5".parse::<FrameRate>().unwrap().ratio(), (1, 2));
        for bad in ["", "abc", "-30", "1e3", "30/", "/2", "nan", "inf", ".", "3..0"] {
            assert_eq!(bad.parse::<FrameRate>(), Err(FrameRateError::Syntax), "{bad:?}");
        }
        for bad in ["0", "0.0", "10000.5", "20000", "1/0", "99999999999999999999"] {
            assert_eq!(bad.parse::<FrameRate>(), Err(FrameRateError::OutOfRange), "{bad:?}");
        }
    }

    #[test]
    fn grid_keeps_start_and_end_and_lands_on_frames() {
        let rate = FrameRate::new(10, 1).unwrap();
        let g = time_grid(0.25, 0.62, rate).unwrap();
        assert_eq!(g, vec![0.25f32, 0.3, 0.4, 0.5, 0.6, 0.62]);
        // On-grid ends are not duplicated.
        assert_eq!(time_grid(0.0, 0.3, rate).unwrap(), vec![0.0f32, 0.1, 0.2, 0.3]);
        // Near-grid ends snap to the key time.
        let g = time_grid(0.0, 0.3000004, rate).unwrap();
        assert_eq!(g, vec![0.0f32, 0.1, 0.2, 0.3000004]);
        // A single key time gives one frame.
        assert_eq!(time_grid(1.234, 1.234, rate).unwrap(), vec![1.234f32]);
    }

    #[test]
    fn ntsc_grid_is_exact() {
        let rate: FrameRate = "30000/1001".parse().unwrap();
        let g = time_grid(0.0, 1.0, rate).unwrap();
        assert_eq!(g.len(), 31); // frames 0..=29 plus the end at 1.0 s
        assert_eq!(g[29], (29.0 * 1001.0 / 30000.0) as f32);
        assert_eq!(*g.last().unwrap(), 1.0);
    }

    #[test]
    fn absurd_clips_are_refused_before_allocating() {
        let rate = FrameRate::new(10000, 1).unwrap();
        assert!(time_grid(0.0, 1e7, rate).is_err());
        assert!(time_grid(-3e38, 3e38, rate).is_err());
        assert!(time_grid(3e38, 3e38, rate).is_err());
        assert!(time_grid(0.0, 1000.0, rate).is_ok());
    }

    #[test]
    fn grid_is_strictly_increasing_far_from_zero() {
        let rate = FrameRate::new(10000, 1).unwrap();
        let g = time_grid(100000.0, 100000.01, rate).unwrap();
        assert!(g.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(g[0], 100000.0);
        assert_eq!(*g.last().unwrap(), 100000.01f64 as f32);
    }
}
