//! Angular velocity of interpolated rotation curves, and statistics of
//! rotation keys. Knows nothing of files.
//!
//! The paper judges an interpolation by the discrete angular velocity
//! `V(q_i) = (‖q_i − q_{i−1}‖ + ‖q_i − q_{i+1}‖)/2` of its sampled curve,
//! with one neighbour at the ends: for a uniformly sampled slerp it is
//! constant, `2 sin(Δψ/2)` with Δψ the arc between frames on the unit
//! 3-sphere. Alongside it this module gives the angular speed in degrees
//! per second, the rotation angle between neighbouring frames over their
//! time step, which does not depend on the frame spacing (the first and last
//! step of a clip can be shorter than the rest).

use glam::DQuat;
use serde::Serialize;

use crate::math::minkowski::{Axis, split_norm};
use crate::math::{angle_between, chords_and_angles, negate_quat_if};

/// min, mean and max of a series, and max/min (`None` when min is 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    /// Smallest value.
    pub min: f64,
    /// Arithmetic mean.
    pub mean: f64,
    /// Largest value.
    pub max: f64,
    /// max/min, or `None` when min is 0.
    pub max_over_min: Option<f64>,
}

impl Stats {
    /// Statistics of `values`; all zero for an empty series.
    pub fn of(values: &[f64]) -> Stats {
        let mut scan = StatsScan::default();
        for &v in values {
            scan.push(v);
        }
        scan.finish()
    }
}

/// [`Stats`] of a series given one value at a time, in O(1) memory. The
/// smallest and largest value are the first of those that compare equal
/// (so of a series holding both zeros, the sign of the first one; NaN is
/// passed over, as `f64::min` passes it over), not `f64::min`, whose sign
/// for two zeros depends on how the compiler lowered it; the sum runs from
/// the first value on, as the standard library's does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StatsScan {
    min: f64,
    max: f64,
    sum: f64,
    count: usize,
}

impl Default for StatsScan {
    fn default() -> StatsScan {
        StatsScan {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            // The standard library's sum of floats starts here too.
            sum: -0.0,
            count: 0,
        }
    }
}

impl StatsScan {
    /// Adds the next value.
    #[inline]
    pub fn push(&mut self, v: f64) {
        if v < self.min {
            self.min = v;
        }
        if v > self.max {
            self.max = v;
        }
        self.sum += v;
        self.count += 1;
    }

    /// The statistics of the values pushed; all zero for none.
    pub fn finish(self) -> Stats {
        if self.count == 0 {
            return Stats {
                min: 0.0,
                mean: 0.0,
                max: 0.0,
                max_over_min: None,
            };
        }
        Stats {
            min: self.min,
            mean: self.sum / self.count as f64,
            max: self.max,
            max_over_min: (self.min > 0.0).then(|| self.max / self.min),
        }
    }
}

/// The velocity profile of a sampled rotation curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VelocityProfile {
    /// The paper's V at every frame.
    pub velocity: Vec<f64>,
    /// Angular speed at every frame, degrees per second: the mean of the
    /// rotation angle over the time step to each neighbour (one at the ends).
    pub speed_deg_per_s: Vec<f64>,
    /// Statistics of `velocity`.
    pub velocity_stats: Stats,
    /// Statistics of `speed_deg_per_s`.
    pub speed_stats: Stats,
}

/// The velocity profile of unit, sign-aligned `frames` at strictly
/// increasing `times`. A single frame has V = 0 and speed 0.
pub fn velocity_profile(times: &[f64], frames: &[DQuat]) -> VelocityProfile {
    assert_eq!(times.len(), frames.len(), "one time per frame");
    let mut velocity = Vec::with_capacity(frames.len());
    let mut speed_deg_per_s = Vec::with_capacity(frames.len());
    let mut scan = ProfileScan::default();
    let mut put = |v, s| {
        velocity.push(v);
        speed_deg_per_s.push(s);
    };
    for (&t, &q) in times.iter().zip(frames) {
        scan.push(t, q, &mut put);
    }
    scan.finish(&mut put);
    VelocityProfile::of(velocity, speed_deg_per_s)
}

impl VelocityProfile {
    /// The profile of these series, with their statistics.
    pub fn of(velocity: Vec<f64>, speed_deg_per_s: Vec<f64>) -> VelocityProfile {
        VelocityProfile {
            velocity_stats: Stats::of(&velocity),
            speed_stats: Stats::of(&speed_deg_per_s),
            velocity,
            speed_deg_per_s,
        }
    }
}

/// [`velocity_profile`] of frames given one at a time, in O(1) memory:
/// each frame's V and angular speed are handed on as soon as the frame
/// after it is known (the last one by [`ProfileScan::finish`]), the same
/// values `velocity_profile` stores.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ProfileScan {
    /// The last frame pushed and its time.
    last: Option<(f64, DQuat)>,
    /// The chord and the angular rate of the step before the last frame.
    before: Option<(f64, f64)>,
    /// Frames pushed.
    frames: usize,
}

impl ProfileScan {
    /// Adds the next run of float32 rotation frames (x, y, z, w per 4
    /// scalars, as the file stores them), normalised as [`unit_frames`]
    /// does; `times` holds the times of every frame, of this run and the
    /// ones before.
    ///
    /// The frames are taken 64 at a time, each pass of the arithmetic over
    /// the whole block ([`chords_and_angles`]), with the same operations,
    /// in the same order, for every frame as [`ProfileScan::push`].
    pub fn push_float32(&mut self, times: &[f64], mut run: &[f32], put: &mut impl FnMut(f64, f64)) {
        const BLOCK: usize = ProfileScan::BLOCK;
        run = &run[..run.len() / 4 * 4];
        let unit = |q: &[f32]| DQuat::from_xyzw(q[0] as f64, q[1] as f64, q[2] as f64, q[3] as f64).normalize();
        if self.last.is_none() && run.len() >= 4 {
            self.push(times[self.frames], unit(&run[..4]), put);
            run = &run[4..];
        }
        let (mut frames, mut chords, mut angles) = ([DQuat::IDENTITY; BLOCK], [0.0; BLOCK], [0.0; BLOCK]);
        for block in run.chunks(4 * BLOCK) {
            let Some((mut t0, q0)) = self.last else { break };
            let n = block.len() / 4;
            for (frame, q) in frames.iter_mut().zip(block.chunks_exact(4)) {
                *frame = unit(q);
            }
            chords_and_angles(q0, &frames[..n], &mut chords, &mut angles);
            let t = &times[self.frames..self.frames + n];
            for ((&t, &chord), &angle) in t.iter().zip(&chords).zip(&angles) {
                self.step(chord, angle, t - t0, put);
                t0 = t;
            }
            self.last = Some((t0, frames[n - 1]));
            self.frames += n;
        }
    }

    /// Frames [`ProfileScan::push_float32`] takes at a time.
    const BLOCK: usize = 64;

    /// Adds frame `q` at time `t` (unit, sign-aligned with the frame
    /// before, later than it), handing the previous frame's V and speed to
    /// `put`.
    pub fn push(&mut self, t: f64, q: DQuat, put: &mut impl FnMut(f64, f64)) {
        if let Some((t0, q0)) = self.last {
            let (chord, angle) = crate::math::quat::chord_and_angle(q0, q);
            self.step(chord, angle, t - t0, put);
        }
        self.last = Some((t, q));
        self.frames += 1;
    }

    /// The step to the next frame, its `chord` and rotation `angle`
    /// (radians) over `dt` seconds: hands the frame before it its V and
    /// speed, the mean of its two steps (or this one, for the first frame).
    fn step(&mut self, chord: f64, angle: f64, dt: f64, put: &mut impl FnMut(f64, f64)) {
        let step = (chord, angle.to_degrees() / dt);
        let (v, s) = match self.before {
            Some((chord, rate)) => (0.5 * (chord + step.0), 0.5 * (rate + step.1)),
            None => step,
        };
        put(v, s);
        self.before = Some(step);
    }

    /// Hands the last frame's V and speed to `put` (zero for a single frame).
    pub fn finish(self, put: &mut impl FnMut(f64, f64)) {
        if self.last.is_some() {
            let (v, s) = self.before.unwrap_or((0.0, 0.0));
            put(v, s);
        }
    }
}

/// Rotation frames (x, y, z, w per 4 scalars) as unit quaternions: float32
/// frames are unit only to about 6e−8, which would otherwise show in the
/// angles between frames a small fraction of a degree apart.
pub fn unit_frames(values: &[f64]) -> Vec<DQuat> {
    values
        .chunks_exact(4)
        .map(|q| DQuat::from_slice(q).normalize())
        .collect()
}

/// Keys closer than this to a half turn (180° rotation) count as one.
pub const HALF_TURN_TOLERANCE_DEG: f64 = 1.0;

/// Statistics of a rotation track's keys.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KeyStats {
    /// Indices `i` where keys `i` and `i + 1` have a negative dot product
    /// (stored in opposite hemispheres).
    pub sign_flips: Vec<usize>,
    /// The largest rotation angle between consecutive keys, degrees, the
    /// shorter way (0 for a single key).
    pub max_step_deg: f64,
    /// Segments `(i, angle)` whose rotation is 180° ± 1°, where the
    /// direction of slerp hangs on the keys' signs: keys `i` and `i + 1`
    /// and the angle between them, degrees.
    pub half_turns: Vec<(usize, f64)>,
}

/// The steps' ratio at or above which a step may be a half turn:
/// `tan(178.84°/4)`, below `tan(179°/4)` by far more than any rounding.
const HALF_TURN_RATIO: f64 = 0.99;

/// Statistics of unit rotation `keys` (any sign).
///
/// Each step's angle is [`angle_between`], `4·atan2(|a − b'|, |a + b'|)`;
/// it grows with the ratio `|a − b'|/|a + b'|`, so `atan2` is evaluated
/// only for the steps whose squared ratio `|a − b'|²/|a + b'|²` is within
/// 2e−9 (relative) of the largest, or at least 0.99² (`HALF_TURN_RATIO`): a
/// step further below cannot have the largest angle, not even by rounding
/// (atan2 and the squared ratio are each within a few ulps). The results
/// are the angles of every step computed and compared one by one, bit for
/// bit.
pub fn key_stats(keys: &[DQuat]) -> KeyStats {
    let steps = keys.len().saturating_sub(1);
    // Each step's index is written at the end of the list, which grows only
    // when the step flips: no branch on the signs, which are often random.
    let mut sign_flips = vec![0; steps];
    let mut flips = 0;
    // The steps' squared ratios first, then the largest of them: one pass
    // doing both would wait, at every step, on the comparison before it.
    let mut squared_ratios = vec![(0.0, 0.0); steps];
    for (i, (w, ratio)) in keys.windows(2).zip(&mut squared_ratios).enumerate() {
        let flip = w[0].dot(w[1]) < 0.0;
        sign_flips[flips] = i;
        flips += usize::from(flip);
        // −w[1] or w[1], not by a branch.
        let b = negate_quat_if(flip, w[1]);
        *ratio = ((w[0] - b).length_squared(), (w[0] + b).length_squared());
    }
    sign_flips.truncate(flips);
    // What was reserved for every step goes back (glibc shrinks in place).
    sign_flips.shrink_to_fit();
    let (largest_num, largest_den) = largest_fraction(&squared_ratios);
    let largest = largest_num / largest_den;
    let candidate = (largest * (1.0 - 2e-9)).min(HALF_TURN_RATIO * HALF_TURN_RATIO);
    let mut max_step_deg = 0.0f64;
    let mut half_turns = Vec::new();
    let candidates = squared_ratios.iter().enumerate();
    for (i, _) in candidates.filter(|&(_, &(num, den))| num >= candidate * den) {
        let step = angle_between(keys[i], keys[i + 1]).to_degrees();
        max_step_deg = max_step_deg.max(step);
        if (180.0 - step).abs() <= HALF_TURN_TOLERANCE_DEG {
            half_turns.push((i, step));
        }
    }
    KeyStats {
        sign_flips,
        max_step_deg,
        half_turns,
    }
}

/// The largest of the fractions `num/den` (positive `den`), within a few
/// ulps: compared by cross-multiplying, which rounds as the quotients do
/// and spares a division per fraction, in four lanes that wait on none of
/// the others; `(0, 1)` for none, or when every one is 0.
fn largest_fraction(fractions: &[(f64, f64)]) -> (f64, f64) {
    let mut lanes = [(0.0f64, 1.0f64); 4];
    let keep_larger = |(ln, ld): (f64, f64), (num, den): (f64, f64)| {
        if num * ld > ln * den { (num, den) } else { (ln, ld) }
    };
    let (chunks, rest) = fractions.as_chunks::<4>();
    for chunk in chunks {
        for (lane, &f) in lanes.iter_mut().zip(chunk) {
            *lane = keep_larger(*lane, f);
        }
    }
    rest.iter().chain(&lanes).fold((0.0, 1.0), |l, &f| keep_larger(l, f))
}

/// |N| of each key for timelike `axis`.
pub fn key_norms(keys: &[DQuat], axis: Axis) -> Vec<f64> {
    keys.iter().map(|&k| split_norm(k, axis).abs()).collect()
}

#[cfg(test)]
// The standard library's functions are the independent reference here.
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;
    use crate::math::{Segment, slerp};
    use glam::DVec3;

    fn uniform(n: usize, dt: f64) -> Vec<f64> {
        (0..n).map(|i| i as f64 * dt).collect()
    }

    #[test]
    fn uniformly_sampled_slerp_has_constant_velocity() {
        let (a, b) = (
            DQuat::IDENTITY,
            DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 2.0),
        );
        let n = 41;
        let frames: Vec<DQuat> = (0..n).map(|i| slerp(a, b, i as f64 / 40.0).unwrap()).collect();
        let p = velocity_profile(&uniform(n, 0.025), &frames);
        // Each step is 1/40 of the arc: the quaternions are 0.025 rad apart
        // on S³, so V = 2 sin(0.0125) everywhere and the speed is 2 rad/s.
        let want = 2.0 * (0.0125f64).sin();
        for v in &p.velocity {
            assert!((v - want).abs() < 1e-15, "{v}");
        }
        for s in &p.speed_deg_per_s {
            assert!((s - 2f64.to_degrees()).abs() < 1e-10, "{s}");
        }
        assert!((p.velocity_stats.max_over_min.unwrap() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn float32_runs_give_the_profile_of_their_unit_frames_bit_for_bit() {
        // Frames off unit length by float32 rounding (and some far off), cut
        // into runs of several lengths: what the scan hands on, run by run,
        // is `velocity_profile` of the frames as `unit_frames` makes them.
        let mut uniform = crate::math::uniform_stream(0x2545_f491_4f6c_dd1d);
        let mut q = DQuat::IDENTITY;
        let mut values: Vec<f32> = Vec::new();
        for i in 0..400 {
            let axis = DVec3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5).normalize();
            q = (q * DQuat::from_axis_angle(axis, 0.3 * uniform())).normalize();
            let scale = if i % 7 == 0 { 0.5 + uniform() } else { 1.0 };
            values.extend(q.to_array().map(|c| (c * scale) as f32));
        }
        let times: Vec<f64> = (0..400).map(|i| i as f64 / 30.0).collect();
        let want = velocity_profile(
            &times,
            &unit_frames(&values.iter().map(|&v| v as f64).collect::<Vec<_>>()),
        );
        for runs in [vec![1], vec![2], vec![3], vec![1, 2, 5], vec![400], vec![7, 64, 2]] {
            let (mut velocity, mut speed) = (Vec::new(), Vec::new());
            let mut put = |v, s| {
                velocity.push(v);
                speed.push(s);
            };
            let mut scan = ProfileScan::default();
            let (mut at, mut k) = (0, 0);
            while at < 400 {
                let n = runs[k % runs.len()].min(400 - at);
                scan.push_float32(&times, &values[4 * at..4 * (at + n)], &mut put);
                (at, k) = (at + n, k + 1);
            }
            scan.finish(&mut put);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&velocity), bits(&want.velocity), "runs {runs:?}");
            assert_eq!(bits(&speed), bits(&want.speed_deg_per_s), "runs {runs:?}");
        }
    }

    #[test]
    fn hand_built_track() {
        // Three frames about z: 0°, 10°, 40° at t = 0, 1, 2.
        let z = |d: f64| DQuat::from_rotation_z(d.to_radians());
        let p = velocity_profile(&[0.0, 1.0, 2.0], &[z(0.0), z(10.0), z(40.0)]);
        let chord = |d: f64| 2.0 * (d.to_radians() / 4.0).sin();
        let want_v = [chord(10.0), 0.5 * (chord(10.0) + chord(30.0)), chord(30.0)];
        for (g, w) in p.velocity.iter().zip(want_v) {
            assert!((g - w).abs() < 1e-15);
        }
        let want_s = [10.0, 20.0, 30.0];
        for (g, w) in p.speed_deg_per_s.iter().zip(want_s) {
            assert!((g - w).abs() < 1e-12, "{g} vs {w}");
        }
        assert!((p.speed_stats.min - 10.0).abs() < 1e-12);
        assert!((p.speed_stats.max - 30.0).abs() < 1e-12);
        assert!((p.speed_stats.mean - 20.0).abs() < 1e-12);
        assert_eq!(velocity_profile(&[0.0], &[z(5.0)]).velocity, vec![0.0]);
    }

    #[test]
    fn minkowski_speed_is_proportional_to_the_norm() {
        // identity → 80° about y, timelike x: V/|N| is constant along the
        // curve, and the end speeds are in the ratio N0 : N1 = 1 : 0.174.
        let (h0, h1) = (DQuat::IDENTITY, DQuat::from_rotation_y(80f64.to_radians()));
        let s = Segment::minkowski(h0, h1, Axis::X, crate::math::Hemisphere::Euclidean).unwrap();
        let n = 2001;
        let times = uniform(n, 1.0 / 2000.0);
        let frames: Vec<DQuat> = times.iter().map(|&t| s.eval(t)).collect();
        let p = velocity_profile(&times, &frames);
        let ratio: Vec<f64> = (1..n - 1)
            .map(|i| p.speed_deg_per_s[i] / split_norm(frames[i], Axis::X).abs())
            .collect();
        let st = Stats::of(&ratio);
        assert!(st.max_over_min.unwrap() - 1.0 < 1e-5, "{st:?}");
        let ends = p.speed_deg_per_s[0] / p.speed_deg_per_s[n - 1];
        let want = split_norm(h0, Axis::X) / split_norm(h1, Axis::X);
        assert!((ends / want - 1.0).abs() < 1e-2, "{ends} vs {want}");
    }

    #[test]
    fn key_statistics() {
        let y = |d: f64| DQuat::from_rotation_y(d.to_radians());
        // Steps of 90°, 110° and 180.5°; every pair stored in opposite hemispheres.
        let keys = [y(0.0), -y(90.0), y(200.0), y(380.5)];
        let k = key_stats(&keys);
        assert_eq!(k.sign_flips, vec![0, 1, 2]);
        assert_eq!(k.half_turns.len(), 1);
        assert_eq!(k.half_turns[0].0, 2);
        assert!((k.half_turns[0].1 - 179.5).abs() < 1e-9, "{:?}", k.half_turns);
        assert!((k.max_step_deg - 179.5).abs() < 1e-9);
        assert_eq!(key_stats(&keys[..1]).max_step_deg, 0.0);
    }

    /// `key_stats` by the definition: every step's angle, compared.
    fn key_stats_of_every_step(keys: &[DQuat]) -> (f64, Vec<(usize, f64)>) {
        let steps: Vec<f64> = keys
            .windows(2)
            .map(|w| angle_between(w[0], w[1]).to_degrees())
            .collect();
        let half_turns = (0..steps.len())
            .filter(|&i| (180.0 - steps[i]).abs() <= HALF_TURN_TOLERANCE_DEG)
            .map(|i| (i, steps[i]))
            .collect();
        (steps.iter().copied().fold(0.0, f64::max), half_turns)
    }

    proptest::proptest! {
        /// The statistics of a series given a value at a time: the first
        /// of the values equal to the smallest and to the largest (as the
        /// standard library's folds find them, whose sign for two zeros
        /// is not fixed), and the standard library's sum, bit for bit.
        #[test]
        fn streamed_statistics_are_those_of_the_series(
            values in proptest::collection::vec(
                proptest::prop_oneof![
                    -1e3f64..1e3,
                    0.0f64..1e-300,
                    proptest::strategy::Just(0.0),
                    proptest::strategy::Just(-0.0),
                    proptest::strategy::Just(f64::NAN),
                ],
                0..200,
            ),
        ) {
            let got = Stats::of(&values);
            if values.is_empty() {
                proptest::prop_assert_eq!(got, Stats { min: 0.0, mean: 0.0, max: 0.0, max_over_min: None });
            } else {
                let first_equal = |m: f64| values.iter().copied().find(|&v| v == m).unwrap_or(m);
                let min = first_equal(values.iter().copied().fold(f64::INFINITY, f64::min));
                let max = first_equal(values.iter().copied().fold(f64::NEG_INFINITY, f64::max));
                let mean = values.iter().sum::<f64>() / values.len() as f64;
                proptest::prop_assert_eq!(got.min.to_bits(), min.to_bits());
                proptest::prop_assert_eq!(got.max.to_bits(), max.to_bits());
                proptest::prop_assert_eq!(got.mean.to_bits(), mean.to_bits());
                proptest::prop_assert_eq!(got.max_over_min.map(f64::to_bits), (min > 0.0).then(|| (max / min).to_bits()));
            }
        }
    }

    proptest::proptest! {
        /// The fraction kept is one of those given (or `(0, 1)` when every
        /// quotient is 0), and no quotient is larger than its own by more
        /// than the rounding of the cross-multiplied comparison, for any
        /// count (each lane and the remainder), with ties and zeros.
        #[test]
        fn the_largest_fraction_is_found_in_every_lane(
            fractions in proptest::collection::vec((0.0f64..4.0, 1e-6f64..4.0, 0u8..4), 0..40),
        ) {
            let fractions: Vec<(f64, f64)> = fractions
                .iter()
                .map(|&(num, den, kind)| match kind {
                    0 => (0.0, den),
                    1 => (2.0, 1.0),
                    _ => (num, den),
                })
                .collect();
            let got = largest_fraction(&fractions);
            let quotient = |(num, den): (f64, f64)| num / den;
            if fractions.is_empty() {
                proptest::prop_assert_eq!(got, (0.0, 1.0));
            } else {
                let largest = fractions.iter().copied().map(quotient).fold(0.0, f64::max);
                proptest::prop_assert!(fractions.contains(&got) || (got == (0.0, 1.0) && largest == 0.0), "{got:?}");
                proptest::prop_assert!(quotient(got) >= largest * (1.0 - 4.0 * f64::EPSILON), "{got:?} {largest}");
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(2000))]
        /// Only the steps that can be the largest or a half turn have their
        /// angle computed: the results are those of every step, bit for
        /// bit, with near-ties (a step repeated with the last bits of one
        /// key changed), steps around 179° and keys stored in either sign
        /// or not quite unit.
        #[test]
        fn key_stats_are_those_of_every_step(
            steps in proptest::collection::vec(
                (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, 0usize..6, proptest::bool::ANY, -4i64..=4),
                1..40,
            ),
        ) {
            let mut q = DQuat::IDENTITY;
            let mut keys = vec![q];
            let mut last = (DVec3::X, 0.5);
            for (x, y, z, kind, negate, ulps) in steps {
                let axis = DVec3::new(x, y, z).try_normalize().unwrap_or(DVec3::Z);
                let angle = match kind {
                    0 => (179.0 + 0.002 * x).to_radians(),
                    1 => (180.0 - 0.5 * y.abs()).to_radians(),
                    2 => last.1,
                    3 => 1e-7 * x.abs(),
                    _ => std::f64::consts::PI * 0.5 * (1.0 + x),
                };
                let axis = if kind == 2 { last.0 } else { axis };
                last = (axis, angle);
                q = (DQuat::from_axis_angle(axis, angle) * q).normalize();
                let mut key = if negate { -q } else { q };
                // A few ulps off unit, as float32 keys read back are.
                key.w = f64::from_bits(key.w.to_bits().wrapping_add_signed(ulps));
                keys.push(key);
            }
            let k = key_stats(&keys);
            let (max, half_turns) = key_stats_of_every_step(&keys);
            proptest::prop_assert_eq!(k.max_step_deg.to_bits(), max.to_bits());
            proptest::prop_assert_eq!(k.half_turns, half_turns);
        }
    }
}
