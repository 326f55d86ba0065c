//! Keyframe tracks, independent of any file format, and their evaluation.
//!
//! A [`Track`] is one sampler's keys: strictly increasing times and the
//! values at those times, in the layout glTF uses (one value per key, or an
//! in-tangent / value / out-tangent triplet per key for cubic splines).
//! [`Track::new`] validates everything evaluation relies on, so evaluation
//! itself cannot fail.

use glam::DQuat;

use crate::math::minkowski::{self, Axis, Hemisphere};
use crate::math::{self, MathError, Segment};

/// How a track interpolates between its keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Linear: slerp for rotations, lerp otherwise.
    Linear,
    /// The previous key's value until the next key.
    Step,
    /// Cubic Hermite spline with explicit tangents.
    CubicSpline,
}

crate::names::named!(Interpolation {
    Linear = "LINEAR",
    Step = "STEP",
    CubicSpline = "CUBICSPLINE",
});

/// What a track animates; decides the value width and how to interpolate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Property {
    /// 3-vectors, interpolated linearly.
    Translation,
    /// Unit quaternions (x, y, z, w), interpolated by slerp.
    Rotation,
    /// 3-vectors, interpolated linearly.
    Scale,
    /// One weight per morph target, interpolated linearly.
    Weights,
    /// A float or a vector of that many floats (1 to 4) animated through a
    /// `KHR_animation_pointer` (material factors, texture transforms,
    /// camera and light values), interpolated component-wise.
    Vector(usize),
}

impl Property {
    /// `translation`, `rotation`, `scale`, `weights`, or `value` for a
    /// property animated through a pointer.
    pub fn name(self) -> &'static str {
        match self {
            Property::Translation => "translation",
            Property::Rotation => "rotation",
            Property::Scale => "scale",
            Property::Weights => "weights",
            Property::Vector(_) => "value",
        }
    }
}

/// The interpolation space for linear rotation segments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Space {
    /// Classic quaternion slerp on the unit 3-sphere, shorter arc.
    #[default]
    Euclidean,
    /// Slerp on the Lorentzian unit sphere with split quaternions: the same
    /// great arc as Euclidean slerp, with a different timing.
    Minkowski(MinkowskiOptions),
}

/// Options of [`Space::Minkowski`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MinkowskiOptions {
    /// Which rotation axis is timelike.
    pub axis: AxisChoice,
    /// Which representative of each second key to use.
    pub hemisphere: Hemisphere,
    /// What to do with a segment that has no Minkowski path.
    pub on_invalid: OnInvalid,
}

/// The timelike axis of a track.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AxisChoice {
    /// The same axis for every track.
    Fixed(Axis),
    /// Per track: the axis with the most segments that have a path; ties go
    /// to the largest minimum |N| over the keys, then to x, y, z in order.
    #[default]
    Auto,
}

/// What to do with a LINEAR rotation segment that has no Minkowski path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OnInvalid {
    /// Fail with [`TrackError::NoMinkowskiPath`].
    #[default]
    Error,
    /// Interpolate that segment by Euclidean slerp and count it.
    Euclidean,
}

crate::names::named!(OnInvalid { Error = "error", Euclidean = "euclidean" });

impl AxisChoice {
    /// Every name: `x`, `y`, `z`, `auto`.
    pub const NAMES: &'static [&'static str] = &["x", "y", "z", "auto"];

    /// `x`, `y`, `z` or `auto`.
    pub fn name(self) -> &'static str {
        match self {
            AxisChoice::Fixed(a) => a.name(),
            AxisChoice::Auto => "auto",
        }
    }
}

impl std::fmt::Display for AxisChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for AxisChoice {
    type Err = crate::names::UnknownName;
    fn from_str(s: &str) -> Result<AxisChoice, Self::Err> {
        match s {
            "auto" => Ok(AxisChoice::Auto),
            _ => s.parse().map(AxisChoice::Fixed).map_err(|_| crate::names::UnknownName {
                given: s.to_string(),
                expected: AxisChoice::NAMES,
            }),
        }
    }
}

impl Space {
    /// Every name: `euclidean`, `minkowski`.
    pub const NAMES: &'static [&'static str] = &["euclidean", "minkowski"];

    /// `euclidean` or `minkowski`.
    pub fn name(self) -> &'static str {
        match self {
            Space::Euclidean => "euclidean",
            Space::Minkowski(_) => "minkowski",
        }
    }
}

/// Prints the space's name only, not its Minkowski options.
impl std::fmt::Display for Space {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `euclidean`, or `minkowski` with the default [`MinkowskiOptions`].
impl std::str::FromStr for Space {
    type Err = crate::names::UnknownName;
    fn from_str(s: &str) -> Result<Space, Self::Err> {
        match s {
            "euclidean" => Ok(Space::Euclidean),
            "minkowski" => Ok(Space::Minkowski(MinkowskiOptions::default())),
            _ => Err(crate::names::UnknownName {
                given: s.to_string(),
                expected: Space::NAMES,
            }),
        }
    }
}

/// Keys with |N| below this get a warning: strong timing distortion.
pub const NEAR_NULL_WARNING: f64 = 1e-3;

/// A LINEAR rotation segment with no Minkowski path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InvalidSegment {
    /// Index of the segment's first key.
    pub segment: usize,
    /// Time of its first key.
    pub t0: f64,
    /// Time of its second key.
    pub t1: f64,
    /// Why there is no path.
    pub reason: MathError,
    /// The timelike axis in use.
    pub axis: Axis,
    /// The hemisphere rule in use.
    pub hemisphere: Hemisphere,
}

/// The slerp segments of a track, as [`Track::rotation_plan`] prepares
/// them for sampling.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Plan {
    /// Euclidean slerp, or a track that is not a LINEAR rotation: each
    /// segment is prepared from its keys when a sampled time first falls
    /// inside it, so nothing is held per segment.
    #[default]
    OnDemand,
    /// Every segment between consecutive keys checked and planned
    /// (Minkowski space, where every segment is checked before any frame is
    /// made); each segment's kernel is prepared when a sampled time first
    /// falls inside it, and a segment with no path is Euclidean slerp.
    Prepared(minkowski::PreparedSegments),
}

/// What happened to the segments of a LINEAR rotation track.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RotationReport {
    /// The timelike axis used (Minkowski space only).
    pub axis: Option<Axis>,
    /// Segments interpolated by Euclidean slerp because they have no
    /// Minkowski path ([`OnInvalid::Euclidean`]).
    pub euclidean_fallbacks: usize,
    /// Keys with |N| < [`NEAR_NULL_WARNING`].
    pub near_null_keys: usize,
    /// Segments with c < 0 under the Euclidean hemisphere rule (an elliptic
    /// arc past π/2, where the paper's rule would choose −h1).
    pub obtuse_segments: usize,
    /// Segments where the Lorentz hemisphere rule takes the long way in SO(3).
    pub long_way_segments: usize,
    /// The segments with no Minkowski path, in order (not summed by
    /// [`RotationReport::add`]). Under [`OnInvalid::Euclidean`] they are
    /// interpolated by Euclidean slerp and counted in `euclidean_fallbacks`.
    pub invalid_segments: Vec<InvalidSegment>,
}

impl RotationReport {
    /// Adds another report's counts to this one.
    pub fn add(&mut self, other: &RotationReport) {
        self.euclidean_fallbacks += other.euclidean_fallbacks;
        self.near_null_keys += other.near_null_keys;
        self.obtuse_segments += other.obtuse_segments;
        self.long_way_segments += other.long_way_segments;
    }
}

/// A problem with a track's keys that makes it impossible to evaluate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrackError {
    /// The track has no keys.
    #[error("sampler has no keys")]
    Empty,
    /// A key time is NaN or infinite.
    #[error("key time {index} is not finite")]
    NonFiniteTime {
        /// Index of the key.
        index: usize,
    },
    /// Key times must strictly increase.
    #[error("key times are not strictly increasing: key {index} at {time} s follows {previous} s")]
    NotIncreasing {
        /// Index of the offending key.
        index: usize,
        /// Its time.
        time: f64,
        /// The previous key's time.
        previous: f64,
    },
    /// The number of values does not match the number of keys.
    #[error("{values} output values for {keys} keys; expected {expected}")]
    CountMismatch {
        /// Number of key times.
        keys: usize,
        /// Number of scalar values present.
        values: usize,
        /// Number of scalar values expected.
        expected: usize,
    },
    /// A rotation track whose values do not have 4 scalars each.
    #[error("rotation values have 4 components, not {width}")]
    RotationWidth {
        /// Scalars per value.
        width: usize,
    },
    /// A value is NaN or infinite.
    #[error("output value of key {key} is not finite")]
    NonFiniteValue {
        /// Index of the key.
        key: usize,
    },
    /// A rotation key has zero length.
    #[error("rotation of key {key} has zero length")]
    ZeroRotation {
        /// Index of the key.
        key: usize,
    },
    /// A LINEAR rotation segment has no Minkowski path.
    #[error("{}", no_path_message(*segment, *t0, *t1, *axis, reason, valid_axes, cone_key))]
    NoMinkowskiPath {
        /// Index of the segment's first key.
        segment: usize,
        /// Time of its first key.
        t0: f64,
        /// Time of its second key.
        t1: f64,
        /// The timelike axis in use.
        axis: Axis,
        /// Why there is no path.
        reason: MathError,
        /// The axes for which this segment does have a path.
        valid_axes: Vec<Axis>,
        /// For a key on the light cone: its index, time and value (x, y, z, w).
        cone_key: Option<Box<(usize, f64, [f64; 4])>>,
    },
    /// An interpolated value does not fit float32.
    #[error("the interpolated value at t = {time} s exceeds the float32 range")]
    OutOfRange {
        /// Time of the frame.
        time: f64,
    },
    /// A cubic rotation evaluates to a zero quaternion.
    #[error("cubic spline rotation has zero length at t = {time} s")]
    DegenerateSpline {
        /// Time of the degenerate sample.
        time: f64,
    },
}

/// One sampler's keys, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    property: Property,
    interpolation: Interpolation,
    width: usize,
    times: Vec<f64>,
    values: Vec<f64>,
}

impl Track {
    /// Validates and builds a track.
    ///
    /// `width` is the number of scalars per value: 3 for translation and
    /// scale, 4 for rotation, the number of morph targets for weights.
    /// `values` holds `width` scalars per key, or `3·width` per key for
    /// [`Interpolation::CubicSpline`] (in-tangent, value, out-tangent).
    ///
    /// Checks: at least one key, finite and strictly increasing times, the
    /// value count, finite values, and non-zero rotation values. Rotation
    /// values are normalised; cubic tangents are kept as given.
    pub fn new(
        property: Property,
        interpolation: Interpolation,
        width: usize,
        times: Vec<f64>,
        values: Vec<f64>,
    ) -> Result<Track, TrackError> {
        Track::check(property, interpolation, width, &times, &values)?;
        Ok(Track::from_checked(property, interpolation, width, times, values))
    }

    /// [`Track::new`] for keys [`Track::check`] has accepted: the same
    /// track, without checking again.
    pub(crate) fn from_checked(
        property: Property,
        interpolation: Interpolation,
        width: usize,
        times: Vec<f64>,
        mut values: Vec<f64>,
    ) -> Track {
        debug_assert_eq!(Track::check(property, interpolation, width, &times, &values), Ok(()));
        if property == Property::Rotation {
            let (per_key, offset) = Track::layout(interpolation, width);
            for chunk in values.chunks_exact_mut(per_key) {
                let v = &mut chunk[offset..offset + 4];
                // As math::quat::normalize, which the check guarantees
                // succeeds: each component divided by the length (written
                // over the array, the divisions go two to an SSE2 register).
                let len = DQuat::from_slice(v).length();
                v.iter_mut().for_each(|c| *c /= len);
            }
        }
        Track {
            property,
            interpolation,
            width,
            times,
            values,
        }
    }

    /// Whether [`Track::new`] accepts these keys, without building the
    /// track: the same checks, with the same error.
    pub fn check(
        property: Property,
        interpolation: Interpolation,
        width: usize,
        times: &[f64],
        values: &[f64],
    ) -> Result<(), TrackError> {
        validate_times(times)?;
        Track::check_values(property, interpolation, width, times.len(), values)
    }

    /// [`Track::check`] for `keys` key times that [`validate_times`] has
    /// accepted: the checks of the values.
    pub fn check_values(
        property: Property,
        interpolation: Interpolation,
        width: usize,
        keys: usize,
        values: &[f64],
    ) -> Result<(), TrackError> {
        let (per_key, offset) = Track::check_shape(property, interpolation, width, keys, values.len())?;
        // Every check is a pass without early exit (which vectorises); the
        // offending key is searched for only when one fails.
        if values_pass(property, per_key, values, |&v| v) {
            return Ok(());
        }
        if !values.iter().fold(true, |ok, v| ok & v.is_finite()) {
            let i = values.iter().position(|v| !v.is_finite()).unwrap_or_default();
            return Err(TrackError::NonFiniteValue { key: i / per_key });
        }
        if property == Property::Rotation {
            // As math::quat::normalize: a length that is zero, subnormal or
            // not finite is no rotation. A squared length in [1e-300, ∞) is
            // clearly fine; only others need the square root.
            let length_squared = |chunk: &[f64]| DQuat::from_slice(&chunk[offset..offset + 4]).length_squared();
            let rotation = |len2: f64| {
                let len = len2.sqrt();
                len.is_finite() && len >= f64::MIN_POSITIVE
            };
            let keys = values.chunks_exact(per_key);
            if !keys
                .clone()
                .fold(true, |ok, chunk| ok & clearly_rotation(length_squared(chunk)))
            {
                let bad = keys
                    .map(length_squared)
                    .position(|len2| !clearly_rotation(len2) && !rotation(len2));
                if let Some(key) = bad {
                    return Err(TrackError::ZeroRotation { key });
                }
            }
        }
        Ok(())
    }

    /// [`Track::check_values`] for values stored as little-endian float32,
    /// 4 bytes per scalar: the result of checking them decoded (which is
    /// exact), without decoding them unless a check fails.
    pub fn check_float32_values(
        property: Property,
        interpolation: Interpolation,
        width: usize,
        keys: usize,
        values: &[[u8; 4]],
    ) -> Result<(), TrackError> {
        let value = |b: &[u8; 4]| f32::from_le_bytes(*b) as f64;
        if let Ok((per_key, _)) = Track::check_shape(property, interpolation, width, keys, values.len())
            && values_pass(property, per_key, values, value)
        {
            return Ok(());
        }
        let decoded: Vec<f64> = values.iter().map(value).collect();
        Track::check_values(property, interpolation, width, keys, &decoded)
    }

    /// The scalars per key and the value's offset among them, when `scalars`
    /// values of this `width` fit `keys` keys (and a rotation has 4).
    fn check_shape(
        property: Property,
        interpolation: Interpolation,
        width: usize,
        keys: usize,
        scalars: usize,
    ) -> Result<(usize, usize), TrackError> {
        if property == Property::Rotation && width != 4 {
            return Err(TrackError::RotationWidth { width });
        }
        let (per_key, offset) = Track::layout(interpolation, width);
        let expected = keys * per_key;
        if width == 0 || scalars != expected {
            return Err(TrackError::CountMismatch {
                keys,
                values: scalars,
                expected,
            });
        }
        Ok((per_key, offset))
    }

    /// Scalars per key and the offset of the value among them.
    fn layout(interpolation: Interpolation, width: usize) -> (usize, usize) {
        match interpolation {
            Interpolation::CubicSpline => (3 * width, width),
            _ => (width, 0),
        }
    }

    /// What the track animates.
    pub fn property(&self) -> Property {
        self.property
    }

    /// How the track interpolates.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// Scalars per value.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Key times in seconds, strictly increasing.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The key times, given up with the track.
    pub fn into_times(self) -> Vec<f64> {
        self.times
    }

    /// The value of key `i` (for cubic splines the value, not a tangent).
    pub fn value(&self, i: usize) -> &[f64] {
        let w = self.width;
        match self.interpolation {
            Interpolation::CubicSpline => &self.values[(3 * i + 1) * w..(3 * i + 2) * w],
            _ => &self.values[i * w..(i + 1) * w],
        }
    }

    fn in_tangent(&self, i: usize) -> &[f64] {
        let w = self.width;
        &self.values[3 * i * w..(3 * i + 1) * w]
    }

    fn out_tangent(&self, i: usize) -> &[f64] {
        let w = self.width;
        &self.values[(3 * i + 2) * w..(3 * i + 3) * w]
    }

    /// Every key value of a rotation track as a quaternion: borrowed where
    /// the values lie one after another (STEP and LINEAR), copied from
    /// between a CUBICSPLINE track's tangents. Empty for a track whose
    /// values are not 4 wide (no rotation).
    pub fn rotation_keys(&self) -> std::borrow::Cow<'_, [DQuat]> {
        if self.width != 4 {
            return std::borrow::Cow::Borrowed(&[]);
        }
        if self.interpolation != Interpolation::CubicSpline
            && let Ok(keys) = bytemuck::try_cast_slice(&self.values)
        {
            return std::borrow::Cow::Borrowed(keys);
        }
        (0..self.times.len())
            .map(|i| DQuat::from_slice(self.value(i)))
            .collect()
    }

    /// Rotation key `i`, of unit length (normalised by [`Track::new`]).
    #[inline]
    fn rotation(&self, i: usize) -> DQuat {
        DQuat::from_slice(self.value(i))
    }

    /// Samples the track at `times` (non-decreasing), appending `width`
    /// scalars per time to `out`, as the glTF 2.0 specification says a
    /// player must show them: the first value before the first key, the
    /// last after the last key, and between keys slerp (rotations in
    /// `space`), lerp, the previous key (STEP) or the Hermite spline
    /// (CUBICSPLINE, rotations renormalised).
    ///
    /// Fails for a LINEAR rotation segment with no Minkowski path under
    /// [`OnInvalid::Error`], and for a cubic rotation whose spline passes
    /// through zero at one of `times`.
    pub fn sample_into(&self, times: &[f64], space: Space, out: &mut Vec<f64>) -> Result<RotationReport, TrackError> {
        let (plan, report) = self.rotation_segments(space)?;
        self.sample_segments(&plan, times, out)?;
        Ok(report)
    }

    /// Whether the track is a LINEAR rotation, interpolated by slerp
    /// segments ([`Track::rotation_segments`]).
    pub fn is_slerp(&self) -> bool {
        (self.interpolation, self.property) == (Interpolation::Linear, Property::Rotation)
    }

    /// [`Track::sample_into`] with the slerp segments planned by
    /// [`Track::rotation_plan`] (ignored unless [`Track::is_slerp`]).
    ///
    /// Fails only for a cubic rotation whose spline passes through zero at
    /// one of `times`.
    pub fn sample_segments(&self, plan: &Plan, times: &[f64], out: &mut Vec<f64>) -> Result<(), TrackError> {
        self.sample_segments_from(plan, times, out, &mut 0)
    }

    /// [`Track::sample_segments`] from segment `*cursor` on, leaving it at
    /// the segment of the last time: calls on consecutive runs of
    /// non-decreasing times continue where the previous one stopped.
    pub fn sample_segments_from(
        &self,
        plan: &Plan,
        times: &[f64],
        out: &mut Vec<f64>,
        cursor: &mut usize,
    ) -> Result<(), TrackError> {
        out.reserve(times.len() * self.width);
        if self.is_slerp() {
            self.slerp_from(plan, times, cursor, |q| out.extend_from_slice(&q));
            return Ok(());
        }
        let keys = &self.times;
        let last = keys.len() - 1;
        // Segment cursor: keys[seg] <= t < keys[seg + 1] while inside.
        let seg = cursor;
        for &t in times {
            if t <= keys[0] {
                out.extend_from_slice(self.value(0));
                continue;
            }
            if t >= keys[last] {
                out.extend_from_slice(self.value(last));
                continue;
            }
            while keys[*seg + 1] <= t {
                *seg += 1;
            }
            let seg = *seg;
            let (t0, t1) = (keys[seg], keys[seg + 1]);
            let dt = t1 - t0;
            let u = ((t - t0) / dt).clamp(0.0, 1.0);
            match (self.interpolation, self.property) {
                (Interpolation::Step, _) => out.extend_from_slice(self.value(seg)),
                (Interpolation::Linear, _) => {
                    let (a, b) = (self.value(seg), self.value(seg + 1));
                    out.extend(a.iter().zip(b).map(|(&a, &b)| a + (b - a) * u));
                }
                (Interpolation::CubicSpline, property) => {
                    let u2 = u * u;
                    let u3 = u2 * u;
                    let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
                    let h10 = dt * (u3 - 2.0 * u2 + u);
                    let h01 = -2.0 * u3 + 3.0 * u2;
                    let h11 = dt * (u3 - u2);
                    let start = out.len();
                    let (v0, b0) = (self.value(seg), self.out_tangent(seg));
                    let (v1, a1) = (self.value(seg + 1), self.in_tangent(seg + 1));
                    out.extend((0..self.width).map(|k| h00 * v0[k] + h10 * b0[k] + h01 * v1[k] + h11 * a1[k]));
                    if property == Property::Rotation {
                        let v = &mut out[start..start + 4];
                        let q = DQuat::from_xyzw(v[0], v[1], v[2], v[3]);
                        let q = math::quat::normalize(q).map_err(|_| TrackError::DegenerateSpline { time: t })?;
                        v.copy_from_slice(&q.to_array());
                    }
                }
            }
        }
        Ok(())
    }

    /// [`Track::sample_segments_from`] for a slerp track
    /// ([`Track::is_slerp`]), handing each rotation to `each` instead of
    /// appending it: the same values, with each segment prepared once for
    /// all the times inside it and nothing buffered.
    pub fn slerp_from(&self, plan: &Plan, times: &[f64], cursor: &mut usize, each: impl FnMut([f64; 4])) {
        debug_assert!(self.is_slerp());
        // A slerp track holds its keys alone, four scalars each.
        let (keys, _) = self.values.as_chunks::<4>();
        match plan {
            Plan::Prepared(prepared) => {
                // The keys the plan was made from, as quaternions.
                let planned = self.rotation_keys();
                self.slerp_segments(
                    keys,
                    |i| {
                        prepared
                            .segment(&planned, i)
                            .unwrap_or_else(|| euclidean_fallback(keys[i], keys[i + 1]))
                    },
                    times,
                    cursor,
                    each,
                )
            }
            Plan::OnDemand => self.slerp_segments(
                keys,
                |i| Segment::euclidean_unit(DQuat::from_array(keys[i]), DQuat::from_array(keys[i + 1])),
                times,
                cursor,
                each,
            ),
        }
    }

    /// [`Track::slerp_from`] with segment `i` made by `segment`: one loop
    /// for each kind of plan, so the Euclidean segments made on demand are
    /// made inline.
    #[inline(always)]
    fn slerp_segments(
        &self,
        keys: &[[f64; 4]],
        segment: impl Fn(usize) -> Segment,
        times: &[f64],
        cursor: &mut usize,
        mut each: impl FnMut([f64; 4]),
    ) {
        let key_times = &self.times;
        let last = key_times.len() - 1;
        let mut i = 0;
        while i < times.len() {
            let t = times[i];
            if t <= key_times[0] {
                each(keys[0]);
                i += 1;
                continue;
            }
            if t >= key_times[last] {
                each(keys[last]);
                i += 1;
                continue;
            }
            while key_times[*cursor + 1] <= t {
                *cursor += 1;
            }
            let seg = *cursor;
            let (t0, t1) = (key_times[seg], key_times[seg + 1]);
            let dt = t1 - t0;
            let segment = segment(seg);
            // Every time from here up to the segment's end lies inside it
            // (times do not decrease), so the cursor stays at `seg`.
            for &t in times[i..].iter().take_while(|&&t| t < t1) {
                each(segment.eval(((t - t0) / dt).clamp(0.0, 1.0)).to_array());
                i += 1;
            }
        }
    }

    /// Finds, without evaluating the whole track, whether sampling it at
    /// `frames` (non-decreasing) fails or leaves the float32 range, with
    /// the error [`Track::sample_into`] or the float32 conversion would give
    /// for the first such frame.
    ///
    /// Only CUBICSPLINE segments can fail: their tangents may carry the
    /// spline past float32 or, for rotations, through zero length. A
    /// segment is evaluated only when the bound below does not exclude
    /// that. With `s = h01(u) ∈ [0, 1]` the spline is
    /// `(1 − s)·v0 + s·v1 + h10·b0 + h11·a1`, with `|h10|, |h11| ≤ (4/27)·Δt`;
    /// so each component is at most `max(|v0|, |v1|) + (4/27)·Δt·(|b0| + |a1|)`
    /// and, for unit keys with `v0·v1 = d`, the length is at least
    /// `√((1 + d)/2) − (4/27)·Δt·(‖b0‖ + ‖a1‖)`.
    pub fn check_frames(&self, frames: &[f64]) -> Result<(), TrackError> {
        if self.interpolation != Interpolation::CubicSpline {
            return Ok(());
        }
        let mut at = Vec::new();
        for i in 0..self.times.len() - 1 {
            if self.cubic_segment_is_safe(i) {
                continue;
            }
            let (t0, t1) = (self.times[i], self.times[i + 1]);
            let lo = frames.partition_point(|&t| t <= t0);
            let hi = frames.partition_point(|&t| t < t1);
            at.extend_from_slice(&frames[lo..hi.max(lo)]);
        }
        if at.is_empty() {
            return Ok(());
        }
        let mut out = Vec::new();
        self.sample_segments(&Plan::OnDemand, &at, &mut out)?;
        match out.iter().position(|&v| !(v as f32).is_finite()) {
            Some(i) => Err(TrackError::OutOfRange {
                time: at[i / self.width],
            }),
            None => Ok(()),
        }
    }

    /// The bound of [`Track::check_frames`] for cubic segment `i`.
    fn cubic_segment_is_safe(&self, i: usize) -> bool {
        const H: f64 = 4.0 / 27.0;
        let dt = self.times[i + 1] - self.times[i];
        let (v0, v1) = (self.value(i), self.value(i + 1));
        let (b0, a1) = (self.out_tangent(i), self.in_tangent(i + 1));
        let limit = f32::MAX as f64 * (1.0 - 1e-9);
        let in_range =
            (0..self.width).all(|k| v0[k].abs().max(v1[k].abs()) + H * dt * (b0[k].abs() + a1[k].abs()) < limit);
        if !in_range {
            return false;
        }
        if self.property != Property::Rotation {
            return true;
        }
        let dot: f64 = v0.iter().zip(v1).map(|(a, b)| a * b).sum();
        let norm = |v: &[f64]| v.iter().map(|c| c * c).sum::<f64>().sqrt();
        let lerp_min = ((1.0 + dot) / 2.0).max(0.0).sqrt();
        lerp_min - H * dt * (norm(b0) + norm(a1)) > 1e-6
    }

    /// The slerp segment between every pair of consecutive keys of a
    /// rotation track, in `space`, with what happened to them; empty for
    /// any other track.
    ///
    /// Every segment is checked, also those no output frame falls in, so
    /// whether a track fails does not depend on the frame rate. Fails for
    /// the first segment with no Minkowski path under [`OnInvalid::Error`].
    pub fn rotation_segments(&self, space: Space) -> Result<(Plan, RotationReport), TrackError> {
        let (plan, report) = self.rotation_plan(space);
        if let (Space::Minkowski(m), Some(first)) = (space, report.invalid_segments.first())
            && m.on_invalid == OnInvalid::Error
        {
            return Err(self.no_path_error(first));
        }
        Ok((plan, report))
    }

    /// [`Track::rotation_segments`] that never fails: segments with no
    /// Minkowski path are interpolated by Euclidean slerp and listed in the
    /// report's `invalid_segments` whatever the [`OnInvalid`] policy (which
    /// decides only whether they count as `euclidean_fallbacks`).
    pub fn rotation_plan(&self, space: Space) -> (Plan, RotationReport) {
        let mut report = RotationReport::default();
        let Space::Minkowski(options) = space else {
            return (Plan::OnDemand, report);
        };
        if !self.is_slerp() {
            return (Plan::OnDemand, report);
        }
        // The keys as the track holds them, normalised once when it was made.
        let keys = self.rotation_keys();
        let split = minkowski::SplitKeys::of_unit(&keys);
        let segments = match options.axis {
            AxisChoice::Fixed(axis) => split.segments(axis, options.hemisphere),
            AxisChoice::Auto => best_axis(&split, options.hemisphere),
        };
        let axis = segments.axis();
        report.axis = Some(axis);
        report.near_null_keys = split.norms_below(axis, NEAR_NULL_WARNING);
        report.obtuse_segments = segments.obtuse();
        report.long_way_segments = segments.long_way();
        report.invalid_segments = segments
            .failures(&split)
            .map(|(i, reason)| InvalidSegment {
                segment: i,
                t0: self.times[i],
                t1: self.times[i + 1],
                reason,
                axis,
                hemisphere: options.hemisphere,
            })
            .collect();
        report.euclidean_fallbacks =
            usize::from(options.on_invalid == OnInvalid::Euclidean) * report.invalid_segments.len();
        (Plan::Prepared(segments.prepare()), report)
    }

    /// The error that refuses segment `seg` of this track under
    /// [`OnInvalid::Error`], with the axes that would give it a path and,
    /// for a key on the light cone, that key.
    pub fn no_path_error(&self, seg: &InvalidSegment) -> TrackError {
        let i = seg.segment;
        let (k0, k1) = (self.rotation(i), self.rotation(i + 1));
        let valid_axes = Axis::ALL
            .into_iter()
            .filter(|&a| minkowski::check_path(k0, k1, a, seg.hemisphere).is_ok())
            .collect();
        // Which key is on the cone: the first whose |N| is within tolerance.
        let cone_key = matches!(seg.reason, MathError::LightlikeKey { .. })
            .then(|| {
                (i..=i + 1)
                    .find(|&k| minkowski::split_norm(self.rotation(k), seg.axis).abs() <= crate::math::split::TOL_NULL)
            })
            .flatten()
            .map(|k| Box::new((k, self.times[k], self.rotation(k).to_array())));
        TrackError::NoMinkowskiPath {
            segment: i,
            t0: seg.t0,
            t1: seg.t1,
            axis: seg.axis,
            reason: seg.reason,
            valid_axes,
            cone_key,
        }
    }
}

/// The Euclidean segment of a Minkowski plan's segment without a path,
/// made apart from the loop over the frames, which stays small.
#[inline(never)]
fn euclidean_fallback(p: [f64; 4], q: [f64; 4]) -> Segment {
    Segment::euclidean_unit(DQuat::from_array(p), DQuat::from_array(q))
}

/// The timelike axis for a track's keys, prepared as `split`: most
/// segments with a Minkowski path, then the largest minimum |N| over the
/// keys, then x before y before z; with its planned segments.
fn best_axis(split: &minkowski::SplitKeys<'_>, hemisphere: Hemisphere) -> minkowski::AxisSegments {
    /// Whether score `a` of axis `x` wins over score `b` of axis `y`: more
    /// segments with a path, then the larger smallest |N|, then the axis
    /// first in x, y, z order.
    fn wins((a, x): ((usize, f64), Axis), (b, y): ((usize, f64), Axis)) -> bool {
        a.0 > b.0 || (a.0 == b.0 && (a.1 > b.1 || (a.1 == b.1 && x < y)))
    }
    let segments = split.keys().len().saturating_sub(1);
    // Each axis's score is at most (segments on one sheet, smallest |N|),
    // which costs no pair: axes are tried from the highest such bound, and
    // one whose bound cannot win is neither counted nor planned.
    let mut bounds: Vec<(Axis, (usize, f64))> = Axis::ALL
        .into_iter()
        .map(|axis| {
            let on_one_sheet = split.segments_on_one_sheet(axis);
            (axis, (on_one_sheet.min(segments), split.smallest_norm(axis)))
        })
        .collect();
    bounds.sort_by(|&(x, a), &(y, b)| {
        if wins((a, x), (b, y)) {
            std::cmp::Ordering::Less
        } else if wins((b, y), (a, x)) {
            std::cmp::Ordering::Greater
        } else {
            std::cmp::Ordering::Equal
        }
    });
    // The axis with the highest bound usually wins: it is planned at once
    // (its plan counts its paths). Each axis tried after it is counted
    // without planning it, and planned only if it wins.
    let mut bounds = bounds.into_iter();
    let (first, first_bound) = bounds.next().expect("three axes");
    let mut planned = split.segments(first, hemisphere);
    let mut best = ((planned.paths(), first_bound.1), first);
    for (axis, bound) in bounds {
        let (b_score, b_axis) = best;
        if !wins((bound, axis), (b_score, b_axis)) {
            continue;
        }
        // The smallest |N| is the score's second part, known already: the
        // paths needed to win follow from it.
        let ties_win = wins(((b_score.0, bound.1), axis), (b_score, b_axis));
        let needed = b_score.0 + usize::from(!ties_win);
        if let Some(paths) = split.count_paths(axis, hemisphere, needed) {
            best = ((paths, bound.1), axis);
        }
    }
    let ((paths, _), axis) = best;
    if axis != planned.axis() {
        planned = split.segments(axis, hemisphere);
    }
    debug_assert_eq!(planned.paths(), paths, "counted as planned");
    planned
}

fn no_path_message(
    segment: usize,
    t0: f64,
    t1: f64,
    axis: Axis,
    reason: &MathError,
    valid: &[Axis],
    cone_key: &Option<Box<(usize, f64, [f64; 4])>>,
) -> String {
    let why = match (reason, cone_key.as_deref()) {
        (MathError::LightlikeKey { norm }, Some((k, t, q))) => format!(
            "key {k} (t = {} s, x,y,z,w = {:.6}, {:.6}, {:.6}, {:.6}) is on the light cone (N = {norm:.3e}: it turns the {axis} axis perpendicular to itself)",
            *t as f32, q[0], q[1], q[2], q[3]
        ),
        (MathError::LightlikeKey { norm }, None) => {
            format!("a key is on the light cone (N = {norm:.3e}: it turns the {axis} axis perpendicular to itself)")
        }
        (MathError::MixedSign { n0, n1 }, _) => format!(
            "keys lie on opposite sides of the light cone (N0 = {n0:+.4}, N1 = {n1:+.4}); no path with |N| = 1 joins them"
        ),
        (MathError::NoGeodesic { c }, _) => format!(
            "c = Re(p⁻¹q) = {c:.6} ≤ −1 for the shorter-arc representative: (p⁻¹q)^t has no real value; the other representative would turn the long way"
        ),
        (other, _) => other.to_string(),
    };
    let axes = if valid.is_empty() {
        "no timelike axis has a path for this segment".to_string()
    } else {
        let names: Vec<&str> = valid.iter().map(|a| a.name()).collect();
        format!("axes with a path for this segment: {}", names.join(", "))
    };
    // Key times come from float32: print them as such (1.7, not 1.7000000476837158).
    let (t0, t1) = (t0 as f32, t1 as f32);
    format!(
        "segment {segment}→{} (t = {t0} s to {t1} s) has no Minkowski path with timelike axis {axis}: {why}; {axes}",
        segment + 1
    )
}

/// The Euclidean length of each rotation key in `values`, laid out as for
/// [`Track::new`] with width 4 (for cubic splines, the value of each
/// in-tangent / value / out-tangent triplet).
pub fn rotation_key_lengths(interpolation: Interpolation, values: &[f64]) -> Vec<f64> {
    let (per_key, offset) = Track::layout(interpolation, 4);
    values
        .chunks_exact(per_key)
        .map(|k| DQuat::from_slice(&k[offset..offset + 4]).length())
        .collect()
}

/// A squared length in [1e−300, ∞): clearly a rotation's, which needs no
/// square root to tell (and all four components are finite).
fn clearly_rotation(len2: f64) -> bool {
    (1e-300..f64::INFINITY).contains(&len2)
}

/// Whether `values` (of `per_key` scalars per key, each read by `value`)
/// pass every check of [`Track::check_values`] in one pass without early
/// exit: finite, and for rotation keys alone (`per_key` 4) clearly of
/// rotations. `false` when one may fail, and for cubic rotations, which
/// the passes that name the key check.
fn values_pass<T>(property: Property, per_key: usize, values: &[T], value: impl Fn(&T) -> f64) -> bool {
    if property != Property::Rotation {
        return values.iter().fold(true, |ok, v| ok & value(v).is_finite());
    }
    if per_key != 4 {
        return false;
    }
    let (keys, _) = values.as_chunks::<4>();
    keys.iter().fold(true, |ok, q| {
        let q = DQuat::from_xyzw(value(&q[0]), value(&q[1]), value(&q[2]), value(&q[3]));
        ok & clearly_rotation(q.length_squared())
    })
}

/// Checks that key times are non-empty, finite and strictly increasing.
pub fn validate_times(times: &[f64]) -> Result<(), TrackError> {
    if times.is_empty() {
        return Err(TrackError::Empty);
    }
    // One pass without early exit; the first bad time is searched for only
    // when there is one.
    let fine = times
        .windows(2)
        .fold(times[0].is_finite(), |ok, w| ok & w[1].is_finite() & (w[1] > w[0]));
    if fine {
        return Ok(());
    }
    for (index, &time) in times.iter().enumerate() {
        if !time.is_finite() {
            return Err(TrackError::NonFiniteTime { index });
        }
        if index > 0 && time <= times[index - 1] {
            return Err(TrackError::NotIncreasing {
                index,
                time,
                previous: times[index - 1],
            });
        }
    }
    Ok(())
}

/// Makes a sequence of quaternions (x, y, z, w per 4 scalars) sign-continuous
/// in place: every quaternion ends up with a non-negative dot product with
/// its predecessor. Returns the number of places where the input had a sign
/// discontinuity (a negative dot product between neighbours); each one flips
/// the sign of everything after it.
pub fn make_sign_continuous(quats: &mut [f64]) -> usize {
    let mut state = SignContinuity::default();
    state.apply(quats);
    state.discontinuities
}

/// [`make_sign_continuous`] over a sequence given in consecutive runs: each
/// run continues the signs of the one before.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SignContinuity {
    /// The previous quaternion as given; zero before the first, whose dot
    /// product with any quaternion is not negative.
    prev: [f64; 4],
    /// Whether the quaternions are currently being negated.
    negate: bool,
    /// Sign discontinuities found so far.
    pub discontinuities: usize,
}

impl SignContinuity {
    /// Makes the next run of quaternions (x, y, z, w per 4 scalars)
    /// continue the signs of those before it, in place.
    pub fn apply(&mut self, quats: &mut [f64]) {
        for q in quats.chunks_exact_mut(4) {
            let next = self.next([q[0], q[1], q[2], q[3]]);
            q.copy_from_slice(&next);
        }
    }

    /// The next quaternion, negated when it must be to continue the signs
    /// of those before it.
    ///
    /// Without a branch on the signs, which may flip at random from one
    /// segment to the next: the flip is counted and the sign bits flipped
    /// ([`crate::math::negate_if`]).
    #[inline]
    pub fn next(&mut self, raw: [f64; 4]) -> [f64; 4] {
        let flip = raw.iter().zip(&self.prev).map(|(a, b)| a * b).sum::<f64>() < 0.0;
        self.negate ^= flip;
        self.discontinuities += usize::from(flip);
        self.prev = raw;
        raw.map(|c| crate::math::negate_if(self.negate, c))
    }
}

#[cfg(test)]
// The standard library's functions are the independent reference here.
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;

    fn track(property: Property, interpolation: Interpolation, width: usize, times: &[f64], values: &[f64]) -> Track {
        Track::new(property, interpolation, width, times.to_vec(), values.to_vec()).unwrap()
    }

    #[test]
    fn rejects_bad_times() {
        let e = Track::new(
            Property::Scale,
            Interpolation::Linear,
            1,
            vec![0.0, 0.0],
            vec![1.0, 2.0],
        );
        assert!(matches!(e, Err(TrackError::NotIncreasing { index: 1, .. })));
        let e = Track::new(
            Property::Scale,
            Interpolation::Linear,
            1,
            vec![0.0, f64::NAN],
            vec![1.0, 2.0],
        );
        assert_eq!(e, Err(TrackError::NonFiniteTime { index: 1 }));
        let e = Track::new(Property::Scale, Interpolation::Linear, 1, vec![], vec![]);
        assert_eq!(e, Err(TrackError::Empty));
    }

    #[test]
    fn rejects_bad_values() {
        let e = Track::new(Property::Scale, Interpolation::CubicSpline, 3, vec![0.0], vec![0.0; 3]);
        assert!(matches!(e, Err(TrackError::CountMismatch { expected: 9, .. })));
        let e = Track::new(Property::Rotation, Interpolation::Linear, 4, vec![0.0], vec![0.0; 4]);
        assert_eq!(e, Err(TrackError::ZeroRotation { key: 0 }));
        let e = Track::new(Property::Rotation, Interpolation::Linear, 3, vec![0.0], vec![1.0; 3]);
        assert_eq!(e, Err(TrackError::RotationWidth { width: 3 }));
        let e = Track::new(
            Property::Scale,
            Interpolation::Linear,
            1,
            vec![0.0, 1.0],
            vec![1.0, f64::INFINITY],
        );
        assert_eq!(e, Err(TrackError::NonFiniteValue { key: 1 }));
    }

    #[test]
    fn rotation_keys_are_checked_in_one_pass_with_the_same_errors() {
        // The first non-finite component is reported before any zero key,
        // wherever each lies; a squared length below 1e−300 (subnormal) is
        // a rotation when its square root is normal, and none when its
        // square underflows or overflows.
        let check = |keys: &[[f64; 4]]| {
            let times: Vec<f64> = (0..keys.len()).map(|i| i as f64).collect();
            Track::check(
                Property::Rotation,
                Interpolation::Linear,
                4,
                &times,
                keys.as_flattened(),
            )
        };
        let unit = [0.0, 0.0, 0.0, 1.0];
        assert_eq!(check(&[unit, unit, unit]), Ok(()));
        assert_eq!(
            check(&[unit, [0.0; 4], [0.0, f64::INFINITY, 0.0, 1.0]]),
            Err(TrackError::NonFiniteValue { key: 2 })
        );
        assert_eq!(
            check(&[unit, [f64::NAN, 0.0, 0.0, 1.0], [0.0; 4]]),
            Err(TrackError::NonFiniteValue { key: 1 })
        );
        assert_eq!(check(&[unit, [0.0; 4]]), Err(TrackError::ZeroRotation { key: 1 }));
        assert_eq!(check(&[[1e-160, 0.0, 0.0, 0.0], unit]), Ok(()));
        // Squares that underflow to zero.
        assert_eq!(
            check(&[unit, [1e-170, 0.0, 0.0, 0.0]]),
            Err(TrackError::ZeroRotation { key: 1 })
        );
        assert_eq!(
            check(&[unit, [1e200, 0.0, 0.0, 0.0]]),
            Err(TrackError::ZeroRotation { key: 1 })
        );
        assert_eq!(
            check(&[unit, [f64::MIN_POSITIVE / 4.0, 0.0, 0.0, 0.0]]),
            Err(TrackError::ZeroRotation { key: 1 })
        );
    }

    #[test]
    fn clamps_outside_the_keys_and_lerps_between() {
        let tr = track(
            Property::Translation,
            Interpolation::Linear,
            1,
            &[1.0, 3.0],
            &[10.0, 20.0],
        );
        let mut out = Vec::new();
        tr.sample_into(&[0.0, 1.0, 1.5, 2.0, 3.0, 4.0], Space::Euclidean, &mut out)
            .unwrap();
        assert_eq!(out, vec![10.0, 10.0, 12.5, 15.0, 20.0, 20.0]);
    }

    #[test]
    fn step_holds_the_previous_key() {
        let tr = track(
            Property::Scale,
            Interpolation::Step,
            1,
            &[0.0, 1.0, 2.0],
            &[1.0, 2.0, 3.0],
        );
        let mut out = Vec::new();
        tr.sample_into(&[0.0, 0.999, 1.0, 1.5, 2.0], Space::Euclidean, &mut out)
            .unwrap();
        assert_eq!(out, vec![1.0, 1.0, 2.0, 2.0, 3.0]);
    }

    #[test]
    fn cubic_is_the_hermite_spline() {
        // p(u) on one interval of length 2 with values 0, 1 and tangents
        // 0.5 (out of key 0) and −1 (into key 1), per unit time.
        let tr = track(
            Property::Translation,
            Interpolation::CubicSpline,
            1,
            &[0.0, 2.0],
            &[9.0, 0.0, 0.5, -1.0, 1.0, 9.0],
        );
        let mut out = Vec::new();
        tr.sample_into(&[0.5, 1.0], Space::Euclidean, &mut out).unwrap();
        let p = |u: f64| {
            (2.0 * u * u * u - 3.0 * u * u + 1.0) * 0.0
                + 2.0 * (u * u * u - 2.0 * u * u + u) * 0.5
                + (-2.0 * u * u * u + 3.0 * u * u) * 1.0
                - 2.0 * (u * u * u - u * u)
        };
        assert!((out[0] - p(0.25)).abs() < 1e-15);
        assert!((out[1] - p(0.5)).abs() < 1e-15);
    }

    #[test]
    fn rotation_keys_are_normalised() {
        let tr = track(
            Property::Rotation,
            Interpolation::Linear,
            4,
            &[0.0],
            &[0.0, 0.0, 0.0, 2.0],
        );
        assert_eq!(tr.value(0), &[0.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn rotation_keys_are_the_key_values() {
        let (a, b) = (about(glam::DVec3::Z, 30.0), about(glam::DVec3::X, 80.0));
        let linear = rotation_track(&[a, b]);
        let keys = linear.rotation_keys();
        assert!(matches!(keys, std::borrow::Cow::Borrowed(_)));
        assert_eq!(&*keys, &[linear.rotation(0), linear.rotation(1)]);
        // Between a cubic track's tangents: copied.
        let mut values = Vec::new();
        for q in [a, b] {
            values.extend([0.5; 4]);
            values.extend(q.to_array());
            values.extend([-0.5; 4]);
        }
        let cubic = track(Property::Rotation, Interpolation::CubicSpline, 4, &[0.0, 1.0], &values);
        assert_eq!(&*cubic.rotation_keys(), &[cubic.rotation(0), cubic.rotation(1)]);
        let translation = track(
            Property::Translation,
            Interpolation::Linear,
            3,
            &[0.0],
            &[1.0, 2.0, 3.0],
        );
        assert!(translation.rotation_keys().is_empty());
    }

    #[test]
    fn sign_continuity_counts_flips() {
        let mut q = vec![
            0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0,
        ];
        assert_eq!(make_sign_continuous(&mut q), 2);
        assert_eq!(q, [0.0, 0.0, 0.0, 1.0].repeat(4));
    }

    fn rotation_track(keys: &[DQuat]) -> Track {
        let times: Vec<f64> = (0..keys.len()).map(|i| i as f64).collect();
        let values: Vec<f64> = keys.iter().flat_map(|q| q.to_array()).collect();
        track(Property::Rotation, Interpolation::Linear, 4, &times, &values)
    }

    fn about(axis: glam::DVec3, deg: f64) -> DQuat {
        DQuat::from_axis_angle(axis, deg.to_radians())
    }

    fn minkowski(axis: AxisChoice, on_invalid: OnInvalid) -> Space {
        Space::Minkowski(MinkowskiOptions {
            axis,
            hemisphere: Hemisphere::Euclidean,
            on_invalid,
        })
    }

    #[test]
    fn auto_axis_prefers_valid_segments_then_larger_norms() {
        // A spin about y in 60° steps: 90° about y is on the light cone for x
        // and z, but every key has N = 1 for y.
        use glam::DVec3;
        let keys: Vec<DQuat> = (0..7).map(|k| about(DVec3::Y, 60.0 * k as f64)).collect();
        let tr = rotation_track(&keys);
        let (_, report) = tr
            .rotation_segments(minkowski(AxisChoice::Auto, OnInvalid::Error))
            .unwrap();
        assert_eq!(report.axis, Some(Axis::Y));
        // Small rotations about every axis: all valid everywhere; ties go by
        // the smallest |N|, which is largest for the axis the track turns about least.
        let keys = [
            DQuat::IDENTITY,
            about(DVec3::X, 20.0),
            about(DVec3::new(0.0, 0.0, 1.0), 5.0),
        ];
        let (_, report) = rotation_track(&keys)
            .rotation_segments(minkowski(AxisChoice::Auto, OnInvalid::Error))
            .unwrap();
        assert_eq!(report.axis, Some(Axis::X));
    }

    #[test]
    fn segments_without_a_path_fail_or_fall_back() {
        use glam::DVec3;
        // 85° → 95° about z: opposite sheets for axis x, fine for z.
        let keys = [about(DVec3::Z, 0.0), about(DVec3::Z, 85.0), about(DVec3::Z, 95.0)];
        let tr = rotation_track(&keys);
        let err = tr
            .rotation_segments(minkowski(AxisChoice::Fixed(Axis::X), OnInvalid::Error))
            .unwrap_err();
        let TrackError::NoMinkowskiPath {
            segment,
            axis,
            reason,
            valid_axes,
            t0,
            t1,
            ..
        } = &err
        else {
            panic!("{err}")
        };
        assert_eq!((*segment, *axis, *t0, *t1), (1, Axis::X, 1.0, 2.0));
        assert!(matches!(reason, MathError::MixedSign { .. }));
        assert_eq!(valid_axes, &vec![Axis::Z]);
        let msg = err.to_string();
        assert!(
            msg.contains("segment 1→2") && msg.contains("opposite sides of the light cone") && msg.contains("z"),
            "{msg}"
        );
        let (plan, report) = tr
            .rotation_segments(minkowski(AxisChoice::Fixed(Axis::X), OnInvalid::Euclidean))
            .unwrap();
        assert_eq!(report.euclidean_fallbacks, 1);
        let Plan::Prepared(prepared) = plan else {
            panic!("Minkowski segments are prepared")
        };
        let keys = tr.rotation_keys();
        assert!(prepared.segment(&keys, 0).is_some() && prepared.segment(&keys, 1).is_none());
        // Sampling through the fallback is Euclidean slerp there.
        let mut out = Vec::new();
        tr.sample_into(
            &[1.5],
            minkowski(AxisChoice::Fixed(Axis::X), OnInvalid::Euclidean),
            &mut out,
        )
        .unwrap();
        let want = about(DVec3::Z, 90.0).to_array();
        assert!(out.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-15));
    }

    /// What evaluating every frame finds: the first frame that fails or
    /// leaves float32, as `dense_frames` reports it.
    fn evaluate_all(track: &Track, frames: &[f64]) -> Result<(), TrackError> {
        let mut out = Vec::new();
        track.sample_into(frames, Space::Euclidean, &mut out)?;
        match out.iter().position(|&v| !(v as f32).is_finite()) {
            Some(i) => Err(TrackError::OutOfRange {
                time: frames[i / track.width()],
            }),
            None => Ok(()),
        }
    }

    use proptest::prelude::*;

    /// A scale: magnitudes from 1e-3 to 1e38, some near float32's limit.
    fn magnitude() -> impl Strategy<Value = f64> {
        prop_oneof![(-3.0f64..38.6).prop_map(|e| 10f64.powf(e)), Just(0.0)]
    }

    /// The axis choice by scoring every axis, in x, y, z order: the most
    /// segments with a path, then the largest smallest |N|, the first axis
    /// on a tie.
    fn axis_by_scoring_all(keys: &[DQuat], hemisphere: Hemisphere) -> Axis {
        let mut best: Option<(Axis, (usize, f64))> = None;
        for axis in Axis::ALL {
            let valid = keys
                .windows(2)
                .filter(|w| minkowski::check_path(w[0], w[1], axis, hemisphere).is_ok())
                .count();
            let min_n = keys
                .iter()
                .map(|&k| minkowski::split_norm(k, axis).abs())
                .fold(f64::INFINITY, f64::min);
            let score = (valid, min_n);
            if best.is_none_or(|(_, b)| score.0 > b.0 || (score.0 == b.0 && score.1 > b.1)) {
                best = Some((axis, score));
            }
        }
        best.unwrap().0
    }

    /// A float32 as stored: mostly ordinary, many zero (so that some keys
    /// are all zero), some huge, tiny, NaN or infinite.
    fn stored_float32() -> impl Strategy<Value = f32> {
        prop_oneof![
            6 => -1.0f32..1.0,
            5 => Just(0.0f32),
            1 => prop_oneof![Just(f32::NAN), Just(f32::INFINITY), Just(f32::NEG_INFINITY)],
            1 => prop_oneof![Just(f32::MAX), Just(1e-30f32), Just(f32::MIN_POSITIVE), Just(1e-45f32)],
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        #[test]
        fn float32_values_are_checked_as_their_decoded_values(
            values in prop::collection::vec(stored_float32(), 0..40),
            property in prop_oneof![Just(Property::Rotation), Just(Property::Translation), Just(Property::Weights)],
            interpolation in prop_oneof![Just(Interpolation::Linear), Just(Interpolation::Step), Just(Interpolation::CubicSpline)],
            width in 0usize..5,
            keys in 0usize..12,
        ) {
            let bytes: Vec<[u8; 4]> = values.iter().map(|v| v.to_le_bytes()).collect();
            let decoded: Vec<f64> = values.iter().map(|&v| v as f64).collect();
            prop_assert_eq!(
                Track::check_float32_values(property, interpolation, width, keys, &bytes),
                Track::check_values(property, interpolation, width, keys, &decoded)
            );
            // And with the key count that matches, where the values are checked.
            let per_key = if interpolation == Interpolation::CubicSpline { 3 * width } else { width };
            if per_key > 0 && values.len() % per_key == 0 {
                let keys = values.len() / per_key;
                prop_assert_eq!(
                    Track::check_float32_values(property, interpolation, width, keys, &bytes),
                    Track::check_values(property, interpolation, width, keys, &decoded)
                );
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(1000))]

        #[test]
        fn the_axis_choice_skips_only_axes_that_cannot_win(
            steps in prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, 0.0f64..1.0), 1..40),
            spread in prop_oneof![Just(5.0), Just(40.0), Just(170.0)],
            lorentz in any::<bool>(),
            ties in any::<bool>(),
        ) {
            // Random walks of small to large steps: every axis valid
            // everywhere (the pruned case), some invalid, many invalid; and
            // walks about one axis, where two axes tie exactly.
            let mut q = DQuat::IDENTITY;
            let mut keys = vec![q];
            for &(x, y, z, a) in &steps {
                let axis = if ties { glam::DVec3::Z } else { glam::DVec3::new(x, y, z + 1e-3).normalize() };
                q = (DQuat::from_axis_angle(axis, (spread * a).to_radians()) * q).normalize();
                keys.push(q);
            }
            let hemisphere = if lorentz { Hemisphere::Lorentz } else { Hemisphere::Euclidean };
            // Keys that normalising leaves as they are: the plan uses the
            // track's keys as they are, the pairs' checks normalise them.
            let keys: Vec<Option<DQuat>> = keys.iter().map(|&k| crate::math::unit_fixed_point(k)).collect();
            prop_assume!(keys.iter().all(Option::is_some));
            let track = rotation_track(&keys.into_iter().flatten().collect::<Vec<_>>());
            let keys = track.rotation_keys();
            let split = minkowski::SplitKeys::of_unit(&keys);
            prop_assert_eq!(best_axis(&split, hemisphere).axis(), axis_by_scoring_all(&keys, hemisphere));
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        #[test]
        fn check_frames_finds_what_evaluating_every_frame_finds(
            rotation in any::<bool>(),
            keys in prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), 2..5),
            opposite in any::<bool>(),
            value_scale in magnitude(),
            tangent_scale in magnitude(),
            tangents in prop::collection::vec(-1.0f64..1.0, 40),
            dt in prop::collection::vec(0.01f64..3.0, 4),
            rate in 1.0f64..40.0,
        ) {
            let n = keys.len();
            let width = if rotation { 4 } else { 3 };
            let mut times = vec![0.0];
            for k in 1..n {
                times.push(times[k - 1] + dt[k - 1]);
            }
            let mut values = Vec::new();
            for (k, &(x, y, z, w)) in keys.iter().enumerate() {
                let mut v = [x, y, z, w + 1e-3];
                // A key opposite its predecessor sends the spline through zero.
                if opposite && k == 1 && rotation {
                    v = [-keys[0].0, -keys[0].1, -keys[0].2, -(keys[0].3 + 1e-3)];
                }
                let t = |i: usize| tangents[(8 * k + i) % tangents.len()] * tangent_scale;
                let scale = if rotation { 1.0 } else { value_scale };
                values.extend((0..width).map(&t));
                values.extend(v[..width].iter().map(|c| c * scale));
                values.extend((0..width).map(|i| t(i + 4)));
            }
            // Keys come from float32 files.
            if values.iter().any(|&v| !(v as f32).is_finite()) {
                return Ok(());
            }
            let values = values.iter().map(|&v| v as f32 as f64).collect();
            let property = if rotation { Property::Rotation } else { Property::Translation };
            let Ok(track) = Track::new(property, Interpolation::CubicSpline, width, times.clone(), values) else {
                return Ok(());
            };
            // Frames on a grid and at every segment's midpoint.
            let end = times[n - 1];
            let mut frames: Vec<f64> = (0..=(end * rate) as usize).map(|k| k as f64 / rate).collect();
            frames.extend(times.windows(2).map(|w| (w[0] + w[1]) / 2.0));
            frames.push(end);
            frames.sort_by(f64::total_cmp);
            prop_assert_eq!(track.check_frames(&frames), evaluate_all(&track, &frames));
        }
    }
}
