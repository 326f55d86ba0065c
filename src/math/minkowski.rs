//! Minkowski slerp of glTF rotations: unit Hamilton quaternions mapped to
//! split quaternions with a chosen timelike axis, interpolated on the
//! Lorentzian unit sphere and mapped back.
//!
//! For a timelike axis `c ∈ {x, y, z}` the key `(x, y, z, w)` becomes the
//! split quaternion `(w, h_c, h_next, h_next2)` (cyclic: axis x gives
//! `(w, x, y, z)`, y gives `(w, y, z, x)`, z gives `(w, z, x, y)`), whose
//! norm is `N = w² + h_c² − h_next² − h_next2² = R_cc`, the c-component of
//! the rotated c-axis. Keys that turn the axis perpendicular to itself are
//! on the light cone; keys that turn it into the opposite hemisphere have
//! `N < 0`.
//!
//! The interpolant `a(t) p + b(t) q` of the rescaled keys is, in Hamilton
//! coordinates, `α(t) h0 + β(t) h1'` with `α, β ≥ 0` and `β/α` increasing,
//! so after Euclidean normalisation the output follows exactly the great
//! arc of Euclidean slerp, monotonically, with a different timing: the
//! Euclidean angular speed is proportional to `|N|` along the arc, so the
//! speeds at the two keys are in the ratio `|N0|/|N1|`. Rotations about the
//! timelike axis keep N = 1 and are identical to Euclidean slerp.

use std::borrow::Cow;

use glam::DQuat;

use super::quat::{Segment, align_sign, negate_if, negate_quat_if, normalize};
use super::split::{SplitHemisphere, SplitQuat, TOL_ANTI, rescale_pair};
use super::{MathError, kernel};

/// The rotation axis that plays the timelike role.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Axis {
    /// x.
    X,
    /// y.
    Y,
    /// z.
    Z,
}

impl Axis {
    /// All three, in the order used to break ties.
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];
}

crate::names::named!(Axis { X = "x", Y = "y", Z = "z" });

/// Which representative (h1 or −h1) of the second key a segment uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Hemisphere {
    /// `h1 ← −h1` iff `h0 · h1 < 0`, as glTF players do: the same arc as
    /// Euclidean slerp. Segments with `c ≤ −1` then have no path.
    #[default]
    Euclidean,
    /// The paper's rule: flip in split space iff `c < 0`. Always defined,
    /// but may follow the complementary arc, the long way in SO(3).
    Lorentz,
}

crate::names::named!(Hemisphere { Euclidean = "euclidean", Lorentz = "lorentz" });

/// The split quaternion of a glTF rotation for timelike `axis`.
pub fn to_split(h: DQuat, axis: Axis) -> SplitQuat {
    match axis {
        Axis::X => SplitQuat::new(h.w, h.x, h.y, h.z),
        Axis::Y => SplitQuat::new(h.w, h.y, h.z, h.x),
        Axis::Z => SplitQuat::new(h.w, h.z, h.x, h.y),
    }
}

/// The inverse of [`to_split`] (not normalised).
pub fn from_split(s: SplitQuat, axis: Axis) -> DQuat {
    match axis {
        Axis::X => DQuat::from_xyzw(s.a1, s.a2, s.a3, s.a0),
        Axis::Y => DQuat::from_xyzw(s.a3, s.a1, s.a2, s.a0),
        Axis::Z => DQuat::from_xyzw(s.a2, s.a3, s.a1, s.a0),
    }
}

/// N of a unit glTF key for `axis`: `R_cc`, in [−1, 1].
pub fn split_norm(h: DQuat, axis: Axis) -> f64 {
    to_split(h, axis).norm()
}

/// A Minkowski segment ready for evaluation, with what diagnostics need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinkowskiInfo {
    /// The segment, evaluated like a Euclidean one.
    pub segment: Segment,
    /// N of the two (Euclidean-normalised) keys.
    pub n0: f64,
    /// N of the second key's representative (equal to N of the key).
    pub n1: f64,
    /// Whether the segment follows a different arc than Euclidean slerp
    /// would (only with [`Hemisphere::Lorentz`]).
    pub long_way: bool,
}

impl Segment {
    /// The Minkowski slerp segment from `h0` to `h1` for timelike `axis`.
    ///
    /// Keys are normalised in the Euclidean norm; the hemisphere rule picks
    /// the representative of `h1`; the keys are mapped to split quaternions,
    /// rescaled to `|N| = 1` and the pair's `c = σ B(p, q)` computed. The
    /// returned segment evaluates `normalize(α h0 + β h1')` with
    /// `α = b(1 − t; c)/√|N0|` and `β = b(t; c)/√|N1|`: exactly the keys at
    /// t = 0 and 1, and the Euclidean great arc in between.
    ///
    /// Fails with [`MathError::NotARotation`] for a zero or non-finite key,
    /// [`MathError::LightlikeKey`] when `|N| ≤ 1e−6`,
    /// [`MathError::MixedSign`] for keys on opposite sides of the light cone
    /// and [`MathError::NoGeodesic`] when `c ≤ −1 + 1e−6` (only with
    /// [`Hemisphere::Euclidean`]).
    pub fn minkowski(h0: DQuat, h1: DQuat, axis: Axis, hemisphere: Hemisphere) -> Result<Segment, MathError> {
        Ok(minkowski_info(h0, h1, axis, hemisphere)?.segment)
    }
}

/// The normalised first key, the representative of the second the
/// hemisphere rule starts from, and the rule left for split space.
fn representatives(
    h0: DQuat,
    h1: DQuat,
    hemisphere: Hemisphere,
) -> Result<(DQuat, DQuat, DQuat, SplitHemisphere), MathError> {
    let h0 = normalize(h0)?;
    let h1 = normalize(h1)?;
    let euclid = align_sign(h0, h1);
    Ok(match hemisphere {
        Hemisphere::Euclidean => (h0, euclid, euclid, SplitHemisphere::None),
        Hemisphere::Lorentz => (h0, h1, euclid, SplitHemisphere::Lorentz),
    })
}

/// Whether the segment from `h0` to `h1` has a Minkowski path for `axis`:
/// the checks of [`Segment::minkowski`] without building the segment.
pub fn check_path(h0: DQuat, h1: DQuat, axis: Axis, hemisphere: Hemisphere) -> Result<(), MathError> {
    let (h0, start, _, rule) = representatives(h0, h1, hemisphere)?;
    rescale_pair(to_split(h0, axis), to_split(start, axis), rule).map(|_| ())
}

/// [`Segment::minkowski`] with the segment's norms and hemisphere outcome.
pub fn minkowski_info(h0: DQuat, h1: DQuat, axis: Axis, hemisphere: Hemisphere) -> Result<MinkowskiInfo, MathError> {
    let keys = SplitKeys::new(&[h0, h1]);
    let segments = keys.segments(axis, hemisphere);
    if let Some((_, e)) = segments.failures(&keys).next() {
        return Err(e);
    }
    let (n0, n1) = (keys.norm(0, axis)?, keys.norm(1, axis)?);
    let long_way = segments.long_way() == 1;
    let segment = segments
        .prepare()
        .segment(keys.keys(), 0)
        .expect("a segment without a failure has a path");
    Ok(MinkowskiInfo {
        segment,
        n0,
        n1,
        long_way,
    })
}

/// [`split_norm`] for the axes x, y and z at once, bit for bit: each is the
/// same sum of the same squares in the same order, and the squares are
/// computed once.
pub fn split_norms(h: DQuat) -> [f64; 3] {
    squares_sums(h).0
}

/// The checked N of one key normalised in the Euclidean norm (`h`, or why
/// it could not be) for the axes x, y and z at once: for each axis exactly
/// what checking the key's split form for that axis gives (the same sums
/// in the same order), [`MathError::LightlikeKey`] when `|N|/|h|² ≤ 1e−6`
/// or the key is not finite.
pub fn checked_split_norms(h: Result<DQuat, MathError>) -> [Result<f64, MathError>; 3] {
    if let Err(e) = h {
        return [Err(e); 3];
    }
    let norms = KeyNorms::of(h);
    std::array::from_fn(|a| norms.checked(a))
}

impl Axis {
    /// The axis's place in x, y, z order.
    fn index(self) -> usize {
        self as usize
    }
}

/// One key's checked N for the axes x, y and z, held without `Result`s:
/// `n` is N also where its check failed, which `flags` records (bit `a`
/// for the axis of index `a`), with [`KeyNorms::ROTATION`] for a key that
/// could be normalised (otherwise nothing is valid).
#[derive(Debug, Clone, Copy)]
struct KeyNorms {
    n: [f64; 3],
    flags: u8,
}

impl KeyNorms {
    /// What a key that could not be normalised has.
    const NOT_A_ROTATION: KeyNorms = KeyNorms {
        n: [f64::NAN; 3],
        flags: 0,
    };

    /// The bit of [`KeyNorms::flags`] that says the key is a rotation.
    const ROTATION: u8 = 1 << 3;

    /// Whether the key has an N for the axis of index `a`.
    #[inline(always)]
    fn valid(&self, a: usize) -> bool {
        KeyNorms::has_n(self.flags, a)
    }

    /// Whether [`KeyNorms::flags`] `flags` give an N for the axis of index
    /// `a`.
    #[inline(always)]
    fn has_n(flags: u8, a: usize) -> bool {
        (flags >> a) & 1 != 0
    }

    /// The norms of a normalised key ([`checked_split_norms`]).
    #[inline]
    fn of(h: Result<DQuat, MathError>) -> KeyNorms {
        match h {
            Ok(h) => KeyNorms::of_key(h),
            Err(_) => KeyNorms::NOT_A_ROTATION,
        }
    }

    /// [`KeyNorms::of`] a key.
    ///
    /// The check compares each |N| with `TOL_NULL·(√s)²`, for the sum `s`
    /// of the squares of that axis's split form. The three sums add the
    /// same squares in different orders, and `(√s)²` is `s` within 3 ulps,
    /// so all three bounds are within 1e−15 of `TOL_NULL` times the sum
    /// in x order. A margin a million times that decides, from that one
    /// sum and without square roots, every |N| clear of the bound; a key
    /// with any |N| near it, or not finite, or of extreme length, takes
    /// the exact test ([`KeyNorms::of_exactly`]).
    #[inline(always)]
    fn of_key(h: DQuat) -> KeyNorms {
        match KeyNorms::of_clear_key(h) {
            (k, true) => k,
            (_, false) => KeyNorms::of_exactly(h),
        }
    }

    /// The norms of key `h` as the one-sum test of [`KeyNorms::of_key`]
    /// decides them, and whether it decides them all (otherwise the norms
    /// are to be found by [`KeyNorms::of_exactly`]), without a branch.
    #[inline(always)]
    fn of_clear_key(h: DQuat) -> (KeyNorms, bool) {
        let (n, sum) = squares_sums(h);
        let (valid, unclear) = one_sum_test(n, sum);
        let k = KeyNorms {
            n,
            flags: u8::from(valid[0]) | (u8::from(valid[1]) << 1) | (u8::from(valid[2]) << 2) | KeyNorms::ROTATION,
        };
        (k, !unclear)
    }

    /// [`KeyNorms::of_key`] by the exact test on every axis.
    #[cold]
    #[inline(never)]
    fn of_exactly(h: DQuat) -> KeyNorms {
        let finite = h.is_finite();
        let n = split_norms(h);
        let (w, x, y, z) = (h.w * h.w, h.x * h.x, h.y * h.y, h.z * h.z);
        // The squared Euclidean length of the split forms (w, x, y, z),
        // (w, y, z, x), (w, z, x, y), as `checked_norm` computes it.
        let sums = [w + x + y + z, w + y + z + x, w + z + x + y];
        let valid = (0..3).fold(0, |valid, a| {
            let e2 = sums[a].sqrt().powi(2);
            let ok = !(!finite || e2 == 0.0 || n[a].abs() <= crate::math::split::TOL_NULL * e2);
            valid | (u8::from(ok) << a)
        });
        KeyNorms {
            n,
            flags: valid | KeyNorms::ROTATION,
        }
    }

    /// Why a segment from a key of [`KeyNorms::flags`] `f0` and N `n0` for
    /// the axis of index `a` to one of `f1` and `n1` has no path when they
    /// do not both have an N for that axis, as the checks of the pair find
    /// it: first whether both keys are rotations, then the first key's N,
    /// then the second's.
    fn failure((f0, n0): (u8, f64), (f1, n1): (u8, f64), a: usize) -> MathError {
        if f0 & f1 & KeyNorms::ROTATION == 0 {
            MathError::NotARotation
        } else if !KeyNorms::has_n(f0, a) {
            MathError::LightlikeKey { norm: n0 }
        } else {
            MathError::LightlikeKey { norm: n1 }
        }
    }

    /// The checked N for the axis of index `a`. A key that could not be
    /// normalised is [`MathError::NotARotation`], the one error
    /// normalising gives.
    fn checked(&self, a: usize) -> Result<f64, MathError> {
        if self.flags & KeyNorms::ROTATION == 0 {
            Err(MathError::NotARotation)
        } else if self.valid(a) {
            Ok(self.n[a])
        } else {
            Err(MathError::LightlikeKey { norm: self.n[a] })
        }
    }
}

/// A key's N for x, y and z ([`split_norms`]) and the sum of its squares,
/// which the one-sum test compares them with ([`one_sum_test`]).
#[inline(always)]
fn squares_sums(h: DQuat) -> ([f64; 3], f64) {
    let (w, x, y, z) = (h.w * h.w, h.x * h.x, h.y * h.y, h.z * h.z);
    // N = a0² + a1² − a2² − a3² of (w, x, y, z), (w, y, z, x), (w, z, x, y).
    ([w + x - y - z, w + y - z - x, w + z - x - y], w + x + y + z)
}

/// The one-sum test of [`KeyNorms::of_key`] for a key whose N for x, y and
/// z are `n` and whose squares sum to `sum`: whether each |N| is above
/// `TOL_NULL · sum`, and whether the test cannot decide them all (an |N|
/// within a part in 10⁹ of the bound, or a sum out of [1e−300, 1e300],
/// which a key that is not finite has).
#[inline(always)]
fn one_sum_test(n: [f64; 3], sum: f64) -> ([bool; 3], bool) {
    let tol = crate::math::split::TOL_NULL * sum;
    let margin = tol * 1e-9;
    let m = n.map(f64::abs);
    let near = m.map(|m| (m - tol).abs() <= margin);
    let unusual = !(1e-300..=1e300).contains(&sum);
    (m.map(|m| m > tol), unusual | near[0] | near[1] | near[2])
}

/// A key's `1/√|N|`, 1 when N failed its check (`None`).
#[inline]
fn inv_sqrt_n(n: Option<f64>) -> f64 {
    1.0 / n.unwrap_or(1.0).abs().sqrt()
}

/// What the checks of one segment found ([`SplitKeys::segments`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    /// A path, with the second key as it is.
    Path,
    /// A path, with the second key negated.
    Negated,
    /// No path: a key is not a rotation or lies on the light cone
    /// ([`KeyNorms::failure`]).
    Key,
    /// No path: the keys' N have opposite signs.
    MixedSign,
    /// No path: `c ≤ −1 + TOL_ANTI`.
    NoGeodesic,
}

impl Outcome {
    /// Whether the segment has a path (with either representative).
    #[inline(always)]
    fn has_path(self) -> bool {
        matches!(self, Outcome::Path | Outcome::Negated)
    }
}

/// The checks of a segment between two keys, as `rescale_pair` makes them:
/// whether both keys have an N (`valid`), their N and the bilinear product
/// `b = B(p, q)` of their split forms rescaled to |N| = 1, given whether
/// they lie in opposite hemispheres (`h0 · h1 < 0`). Returns the pair's `c`
/// and the outcome.
///
/// Checked in the order of `rescale_pair`: the keys' N, their signs, then
/// `c`. The Euclidean hemisphere rule negates the second key, which negates
/// its rescaled form and `B(p, q)` exactly; the Lorentz rule negates it
/// when `c < 0`. Everything is computed whatever the outcome (invalid keys
/// give meaningless but harmless values), so that the outcome is chosen
/// without branches: on the benchmark's large random steps about two
/// segments in five fail, which no branch predictor foresees.
#[inline(always)]
fn cosine(valid: bool, opposite: bool, n0: f64, b: f64, n1: f64, hemisphere: Hemisphere) -> (f64, Outcome) {
    let negated = opposite && hemisphere == Hemisphere::Euclidean;
    let c = n0.signum() * negate_if(negated, b);
    let flipped = hemisphere == Hemisphere::Lorentz && c < 0.0;
    let c = negate_if(flipped, c);
    let path = if negated != flipped {
        Outcome::Negated
    } else {
        Outcome::Path
    };
    let outcome = if c <= -1.0 + TOL_ANTI {
        Outcome::NoGeodesic
    } else {
        path
    };
    let outcome = if n0 * n1 < 0.0 { Outcome::MixedSign } else { outcome };
    (c, if valid { outcome } else { Outcome::Key })
}

/// Whether the loops over keys and segments of [`SplitKeys`] run with
/// AVX2's four-wide vectors (on x86-64 processors that have it) rather
/// than two-wide ones. Either way each key and segment is computed with the
/// same operations in the same order, element by element (no fused
/// multiply-add, and every sum across elements is a count of integers or
/// a smallest value), so the results are the same bit for bit: a test
/// compares the two.
#[cfg(target_arch = "x86_64")]
#[inline]
fn has_avx2() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}

/// The keys of a track prepared for Minkowski segments on any timelike
/// axis: each key of unit Euclidean length, as segments use it, and its N
/// for x, y and z checked, once and without building segments.
///
/// [`SplitKeys::segments`] then plans the segments for one axis with
/// exactly the results of [`minkowski_info`] on each pair of keys (for
/// [`SplitKeys::of_unit`], on keys that normalising leaves as they are):
/// the same operations on the same values (negating the second key's
/// representative negates its split form, its rescaled form and the
/// bilinear product exactly, and leaves N as it is). The kernels are
/// prepared only when a segment is asked for ([`PreparedSegments`]).
#[derive(Debug, Clone)]
pub struct SplitKeys<'a> {
    /// The unit keys (NaN where a key could not be normalised).
    keys: Cow<'a, [DQuat]>,
    /// The keys' checked N ([`KeyNorms`]) as arrays: N for x, y and z, an
    /// array each, and each key's [`KeyNorms::flags`]. The loops over
    /// segments read the two keys of each from these and from `keys`,
    /// which the compiler makes vector instructions of.
    n: [Vec<f64>; 3],
    flags: Vec<u8>,
    /// [`SplitKeys::segments_on_one_sheet`] for x, y and z.
    on_one_sheet: [usize; 3],
    /// [`SplitKeys::smallest_norm`] for x, y and z.
    smallest: [f64; 3],
}

impl SplitKeys<'static> {
    /// Normalises `keys` and checks their N for every axis.
    pub fn new(keys: &[DQuat]) -> SplitKeys<'static> {
        let normalized = keys.iter().map(|&k| normalize(k).unwrap_or(DQuat::NAN)).collect();
        SplitKeys::checked(Cow::Owned(normalized))
    }
}

impl<'a> SplitKeys<'a> {
    /// Checks the N of `keys`, which are of unit length already (a track's
    /// keys, normalised when it was made), for every axis, using the keys
    /// as they are. Normalising a unit key again can move a component by
    /// an ulp; for keys it leaves as they are, this is [`SplitKeys::new`].
    pub fn of_unit(keys: &'a [DQuat]) -> SplitKeys<'a> {
        SplitKeys::checked(Cow::Borrowed(keys))
    }

    /// The checks of unit `keys` (NaN marks those that could not be
    /// normalised), with wide vectors where the processor has them
    /// ([`has_avx2`]).
    fn checked(keys: Cow<'a, [DQuat]>) -> SplitKeys<'a> {
        #[cfg(target_arch = "x86_64")]
        if has_avx2() {
            // SAFETY: the processor has AVX2.
            return unsafe { SplitKeys::checked_avx2(keys) };
        }
        SplitKeys::checked_in(keys)
    }

    /// [`SplitKeys::checked_in`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn checked_avx2(keys: Cow<'a, [DQuat]>) -> SplitKeys<'a> {
        SplitKeys::checked_in(keys)
    }

    /// [`SplitKeys::checked`] for any processor.
    #[inline(always)]
    fn checked_in(keys: Cow<'a, [DQuat]>) -> SplitKeys<'a> {
        /// Keys taken at a time: each pass over a block is short and
        /// simple enough for the compiler to keep in registers.
        const BLOCK: usize = 64;
        let count = keys.len();
        let mut norms: [Vec<f64>; 3] = std::array::from_fn(|_| Vec::with_capacity(count));
        let mut flags = Vec::with_capacity(count);
        // With the norms, a block at a time: the segments whose keys have
        // N of one sign, and each axis's smallest |N|.
        let mut on_one_sheet = [0; 3];
        let mut smallest = [f64::INFINITY; 3];
        // The key before (none before the first: nothing valid).
        let mut before = KeyNorms::NOT_A_ROTATION;
        // A pass over the block for each step, on arrays of one number per
        // key and axis, which the compiler makes vector instructions of.
        let mut n = [[0.0; BLOCK]; 3];
        let mut sum = [0.0; BLOCK];
        // Whether each key has an N for the axis: 1 or 0, as wide as N.
        let mut ok = [[0u64; BLOCK]; 3];
        let mut bits = [0u8; BLOCK];
        for block in keys.chunks(BLOCK) {
            let len = block.len();
            // The one-sum test of `KeyNorms::of_clear_key`, a step at a time.
            for (i, &h) in block.iter().enumerate() {
                let ([n0, n1, n2], s) = squares_sums(h);
                (n[0][i], n[1][i], n[2][i], sum[i]) = (n0, n1, n2, s);
            }
            let mut unclear = false;
            for i in 0..len {
                let (valid, undecided) = one_sum_test([n[0][i], n[1][i], n[2][i]], sum[i]);
                unclear |= undecided;
                for a in 0..3 {
                    ok[a][i] = u64::from(valid[a]);
                }
            }
            for i in 0..len {
                bits[i] = (ok[0][i] | (ok[1][i] << 1) | (ok[2][i] << 2)) as u8 | KeyNorms::ROTATION;
            }
            // A key the one-sum test cannot decide: the block's keys take
            // the exact test, whose results the passes below read.
            if unclear {
                for (i, &h) in block.iter().enumerate() {
                    let k = if h.x.is_nan() {
                        KeyNorms::NOT_A_ROTATION
                    } else {
                        KeyNorms::of_key(h)
                    };
                    for a in 0..3 {
                        (n[a][i], ok[a][i]) = (k.n[a], u64::from(k.valid(a)));
                    }
                    bits[i] = k.flags;
                }
            }
            for (array, n) in norms.iter_mut().zip(&n) {
                array.extend_from_slice(&n[..len]);
            }
            flags.extend_from_slice(&bits[..len]);
            for a in 0..3 {
                let (n, ok) = (&n[a][..len], &ok[a][..len]);
                // The segment into the block's first key, then those inside it.
                let mut count = u64::from(before.valid(a)) & ok[0] & u64::from(before.n[a] * n[0] >= 0.0);
                for i in 1..len {
                    count += ok[i - 1] & ok[i] & u64::from(n[i - 1] * n[i] >= 0.0);
                }
                on_one_sheet[a] += count as usize;
                // (NaN, for a key that is not a rotation, is never smaller.)
                for &n in n {
                    let m = n.abs();
                    smallest[a] = if m < smallest[a] { m } else { smallest[a] };
                }
            }
            before = KeyNorms {
                n: [n[0][len - 1], n[1][len - 1], n[2][len - 1]],
                flags: bits[len - 1],
            };
        }
        SplitKeys {
            keys,
            n: norms,
            flags,
            on_one_sheet,
            smallest,
        }
    }

    /// The checked N of key `i` for x, y and z.
    fn key_norms(&self, i: usize) -> KeyNorms {
        KeyNorms {
            n: std::array::from_fn(|a| self.n[a][i]),
            flags: self.flags[i],
        }
    }

    /// The keys, of unit length, as the segments use them.
    pub fn keys(&self) -> &[DQuat] {
        &self.keys
    }

    /// The smallest |N| over the keys for `axis` (∞ without keys; keys that
    /// could not be normalised do not count).
    pub fn smallest_norm(&self, axis: Axis) -> f64 {
        self.smallest[axis.index()]
    }

    /// How many keys have |N| below `bound` for `axis`.
    pub fn norms_below(&self, axis: Axis, bound: f64) -> usize {
        self.n[axis.index()].iter().filter(|n| n.abs() < bound).count()
    }

    /// The checked N of key `i` for `axis`: `Err` for a key that is not a
    /// rotation or lies on the light cone (`|N| ≤ 1e−6`).
    pub fn norm(&self, i: usize, axis: Axis) -> Result<f64, MathError> {
        self.key_norms(i).checked(axis.index())
    }

    /// The segments whose keys pass the checks that need no pair: both
    /// have an N for `axis`, of one sign. No more segments than these have
    /// a path.
    pub fn segments_on_one_sheet(&self, axis: Axis) -> usize {
        self.on_one_sheet[axis.index()]
    }

    /// Every segment between consecutive keys for timelike `axis`, checked
    /// and planned in one pass: its `c` and which representative of its
    /// second key it uses, or why it has no path (the error
    /// [`minkowski_info`] gives for the pair).
    pub fn segments(&self, axis: Axis, hemisphere: Hemisphere) -> AxisSegments {
        // One loop for each axis and rule, with the axis's mapping to split
        // space and the rule's branches fixed in it.
        match (axis, hemisphere) {
            (Axis::X, Hemisphere::Euclidean) => self.plan_with::<0, false>(),
            (Axis::Y, Hemisphere::Euclidean) => self.plan_with::<1, false>(),
            (Axis::Z, Hemisphere::Euclidean) => self.plan_with::<2, false>(),
            (Axis::X, Hemisphere::Lorentz) => self.plan_with::<0, true>(),
            (Axis::Y, Hemisphere::Lorentz) => self.plan_with::<1, true>(),
            (Axis::Z, Hemisphere::Lorentz) => self.plan_with::<2, true>(),
        }
    }

    /// How many segments have a path for `axis` (the
    /// [`AxisSegments::paths`] of [`SplitKeys::segments`]) if at least
    /// `needed` do; `None` otherwise, found as soon as so many segments on
    /// one sheet ([`SplitKeys::segments_on_one_sheet`]) have no path that
    /// fewer are left.
    ///
    /// Counted without planning: a segment on one sheet fails only when
    /// `c ≤ T = −1 + 1e−6`, and `c` is `σ B(P, Q)/√|N0 N1|` for the keys'
    /// split forms `P`, `Q` (the second negated by the Euclidean rule), up
    /// to rounding. So `B ≥ 0` has a path, and for `B < 0` the test is
    /// `B² ≥ T² N0 N1`, which needs no square root or division. Rounding
    /// moves `c` by at most about 10 ulps times `1/√|N0 N1|` ≤ 10⁶ (|N| >
    /// 1e−6), a few parts in 10⁹ of `B²`; a pair within a part in 10⁶ of the
    /// bound is decided by computing `c` as [`SplitKeys::segments`] does.
    /// Under [`Hemisphere::Lorentz`] every segment on one sheet has a path.
    pub fn count_paths(&self, axis: Axis, hemisphere: Hemisphere, needed: usize) -> Option<usize> {
        let on_one_sheet = self.segments_on_one_sheet(axis);
        let slack = on_one_sheet.checked_sub(needed)?;
        if hemisphere == Hemisphere::Lorentz {
            return Some(on_one_sheet);
        }
        let no_geodesic = match axis {
            Axis::X => self.count_no_geodesic::<0>(slack),
            Axis::Y => self.count_no_geodesic::<1>(slack),
            Axis::Z => self.count_no_geodesic::<2>(slack),
        }?;
        Some(on_one_sheet - no_geodesic)
    }

    /// The segments on one sheet with `c ≤ −1 + 1e−6` under the Euclidean
    /// rule for the axis of index `A` ([`SplitKeys::count_paths`]); `None`
    /// once there are more than `slack`.
    fn count_no_geodesic<const A: usize>(&self, slack: usize) -> Option<usize> {
        #[cfg(target_arch = "x86_64")]
        if has_avx2() {
            // SAFETY: the processor has AVX2.
            return unsafe { self.count_no_geodesic_avx2::<A>(slack) };
        }
        self.count_no_geodesic_in::<A>(slack)
    }

    /// [`SplitKeys::count_no_geodesic_in`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn count_no_geodesic_avx2<const A: usize>(&self, slack: usize) -> Option<usize> {
        self.count_no_geodesic_in::<A>(slack)
    }

    /// [`SplitKeys::count_no_geodesic`] for any processor.
    #[inline(always)]
    fn count_no_geodesic_in<const A: usize>(&self, slack: usize) -> Option<usize> {
        /// Pairs whose `B²` is within this fraction of `T² N0 N1` take the
        /// exact test (rounding moves it by a few parts in 10⁹).
        const MARGIN: f64 = 1e-6;
        const T2: f64 = (-1.0 + TOL_ANTI) * (-1.0 + TOL_ANTI);
        /// Segments counted at a time, without a branch, before the count
        /// is compared with `slack`.
        const BLOCK: usize = 256;
        let axis = Axis::ALL[A];
        let all = self.pairs::<A>();
        let segments = all.len();
        // Whether segment `i` of `pairs` fails by the test without square
        // roots, and whether it lies too near the bound for that test to
        // decide.
        #[inline(always)]
        fn test(pairs: &Pairs<'_>, i: usize) -> (bool, bool, bool) {
            let (n0, n1) = (pairs.n0[i], pairs.n1[i]);
            let nn = n0 * n1;
            let on_one_sheet = pairs.valid(i) & (nn >= 0.0);
            let opposite = pairs.opposite(i);
            let b = n0.signum() * negate_if(opposite, pairs.bilinear(i));
            let (b2, bound) = (b * b, T2 * nn);
            let near = on_one_sheet & (b < 0.0) & ((b2 - bound).abs() <= MARGIN * bound);
            (on_one_sheet & (b < 0.0) & (b2 > bound), near, opposite)
        }
        let mut no_geodesic = 0;
        let mut start = 0;
        while start < segments {
            let end = segments.min(start + BLOCK);
            let pairs = all.range(start, end);
            let (mut fails, mut near) = (0, false);
            for i in 0..pairs.len() {
                let (f, n, _) = test(&pairs, i);
                fails += usize::from(f);
                near |= n;
            }
            // (Rare, so the branch is predicted: everything else is decided
            // without one.)
            if near {
                // Near the bound: c as the plan computes it.
                fails = (0..pairs.len())
                    .filter(|&i| match test(&pairs, i) {
                        (_, true, opposite) => {
                            let (h0, h1) = (pairs.k0[i], pairs.k1[i]);
                            let (n0, n1) = (pairs.n0[i], pairs.n1[i]);
                            let (s0, s1) = (inv_sqrt_n(Some(n0)), inv_sqrt_n(Some(n1)));
                            let (p, q) = (to_split(h0, axis) * s0, to_split(h1, axis) * s1);
                            cosine(true, opposite, n0, p.bilinear(q), n1, Hemisphere::Euclidean).1
                                == Outcome::NoGeodesic
                        }
                        (fails, false, _) => fails,
                    })
                    .count();
            }
            no_geodesic += fails;
            if no_geodesic > slack {
                return None;
            }
            start = end;
        }
        Some(no_geodesic)
    }

    /// The segments' two keys as arrays of one length each, for the axis
    /// of index `A`.
    #[inline(always)]
    fn pairs<'k, const A: usize>(&'k self) -> Pairs<'k> {
        let len = self.keys.len();
        let segments = len.saturating_sub(1);
        let (n, flags) = (&self.n[A], &self.flags);
        Pairs {
            axis: Axis::ALL[A],
            k0: &self.keys[..segments],
            k1: &self.keys[len - segments..],
            n0: &n[..segments],
            n1: &n[len - segments..],
            f0: &flags[..segments],
            f1: &flags[len - segments..],
        }
    }

    /// [`SplitKeys::segments`] for the axis of index `A` and the Lorentz rule
    /// if `LORENTZ`, else the Euclidean one.
    fn plan_with<const A: usize, const LORENTZ: bool>(&self) -> AxisSegments {
        #[cfg(target_arch = "x86_64")]
        if has_avx2() {
            // SAFETY: the processor has AVX2.
            return unsafe { self.plan_avx2::<A, LORENTZ>() };
        }
        self.plan_in::<A, LORENTZ>()
    }

    /// [`SplitKeys::plan_in`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn plan_avx2<const A: usize, const LORENTZ: bool>(&self) -> AxisSegments {
        self.plan_in::<A, LORENTZ>()
    }

    /// [`SplitKeys::plan_with`] for any processor.
    #[inline(always)]
    fn plan_in<const A: usize, const LORENTZ: bool>(&self) -> AxisSegments {
        let axis = Axis::ALL[A];
        let hemisphere = if LORENTZ {
            Hemisphere::Lorentz
        } else {
            Hemisphere::Euclidean
        };
        let pairs = self.pairs::<A>();
        let segments = pairs.len();
        let (n, flags) = (&self.n[A], &self.flags);
        let inv_sqrt_n: Vec<f64> = n
            .iter()
            .zip(flags)
            .map(|(&n, &f)| inv_sqrt_n(KeyNorms::has_n(f, A).then_some(n)))
            .collect();
        let (s0, s1) = (&inv_sqrt_n[..segments], &inv_sqrt_n[inv_sqrt_n.len() - segments..]);
        let mut c = vec![0.0; segments];
        let mut outcome = vec![Outcome::Path; segments];
        let (mut paths, mut long_way, mut obtuse) = (0, 0, 0);
        // A pass over the segments with the same operations on the same
        // values as `minkowski_info`, and no branch: each key's split form
        // rescaled to |N| = 1 as `to_split(h, axis) * s` computes it.
        for (i, (c, o)) in c.iter_mut().zip(&mut outcome).enumerate() {
            let (p, q) = (to_split(pairs.k0[i], axis) * s0[i], to_split(pairs.k1[i], axis) * s1[i]);
            let b = p.bilinear(q);
            let opposite = pairs.opposite(i);
            let (ci, oi) = cosine(pairs.valid(i), opposite, pairs.n0[i], b, pairs.n1[i], hemisphere);
            let path = oi.has_path();
            paths += usize::from(path);
            // The representative ±h1 against the Euclidean one.
            long_way += usize::from(path & ((oi == Outcome::Negated) != opposite));
            obtuse += usize::from(path & (hemisphere == Hemisphere::Euclidean) & (ci < 0.0));
            (*c, *o) = (ci, oi);
        }
        // The segments without a path, listed without a branch: each
        // segment's index is written at the end of the list, which grows
        // only when the segment fails (into a last slot once all are in).
        let mut failed = vec![0; segments - paths + 1];
        let mut failures = 0;
        for (i, o) in outcome.iter().enumerate() {
            failed[failures] = i;
            failures += usize::from(!o.has_path());
        }
        failed.truncate(failures);
        AxisSegments {
            axis,
            inv_sqrt_n,
            c,
            outcome,
            failed,
            paths,
            long_way,
            obtuse,
        }
    }
}

/// The segments of [`SplitKeys`] for one axis, each key of each segment
/// read from arrays of one length ([`SplitKeys::pairs`]): the first keys,
/// their N for the axis and their [`KeyNorms::flags`], and the same of
/// the second keys (the arrays shifted by one).
struct Pairs<'k> {
    axis: Axis,
    k0: &'k [DQuat],
    k1: &'k [DQuat],
    n0: &'k [f64],
    n1: &'k [f64],
    f0: &'k [u8],
    f1: &'k [u8],
}

impl<'k> Pairs<'k> {
    /// How many segments.
    #[inline(always)]
    fn len(&self) -> usize {
        self.n0.len()
    }

    /// Segments `start..end` alone.
    #[inline(always)]
    fn range(&self, start: usize, end: usize) -> Pairs<'k> {
        Pairs {
            axis: self.axis,
            k0: &self.k0[start..end],
            k1: &self.k1[start..end],
            n0: &self.n0[start..end],
            n1: &self.n1[start..end],
            f0: &self.f0[start..end],
            f1: &self.f1[start..end],
        }
    }

    /// Whether segment `i`'s keys lie in opposite hemispheres.
    #[inline(always)]
    fn opposite(&self, i: usize) -> bool {
        self.k0[i].dot(self.k1[i]) < 0.0
    }

    /// `B(P, Q)` of segment `i`'s split forms.
    #[inline(always)]
    fn bilinear(&self, i: usize) -> f64 {
        to_split(self.k0[i], self.axis).bilinear(to_split(self.k1[i], self.axis))
    }

    /// Whether both keys of segment `i` have an N for the axis.
    #[inline(always)]
    fn valid(&self, i: usize) -> bool {
        KeyNorms::has_n(self.f0[i] & self.f1[i], self.axis.index())
    }
}

/// The segments of a track planned for one timelike axis
/// ([`SplitKeys::segments`]), with what happened to them.
#[derive(Debug, Clone)]
pub struct AxisSegments {
    axis: Axis,
    /// Each key's `1/√|N|` (1 when N failed its check).
    inv_sqrt_n: Vec<f64>,
    /// Each segment's `c` and what its checks found.
    c: Vec<f64>,
    outcome: Vec<Outcome>,
    /// The segments without a path, in order.
    failed: Vec<usize>,
    paths: usize,
    long_way: usize,
    obtuse: usize,
}

impl AxisSegments {
    /// The timelike axis.
    pub fn axis(&self) -> Axis {
        self.axis
    }

    /// How many segments have a path.
    pub fn paths(&self) -> usize {
        self.paths
    }

    /// The segments with no path, in order, each with why: the error
    /// [`minkowski_info`] gives for its keys, `keys` those planned.
    pub fn failures<'a>(&'a self, keys: &'a SplitKeys<'_>) -> impl Iterator<Item = (usize, MathError)> + 'a {
        debug_assert_eq!(
            self.inv_sqrt_n.len(),
            keys.keys.len(),
            "segments planned from these keys"
        );
        let a = self.axis.index();
        let (n, flags) = (&keys.n[a], &keys.flags);
        self.failed.iter().map(move |&i| {
            let error = match self.outcome[i] {
                // (`failed` lists no segment with a path.)
                Outcome::Key | Outcome::Path | Outcome::Negated => {
                    KeyNorms::failure((flags[i], n[i]), (flags[i + 1], n[i + 1]), a)
                }
                Outcome::MixedSign => MathError::MixedSign { n0: n[i], n1: n[i + 1] },
                Outcome::NoGeodesic => MathError::NoGeodesic { c: self.c[i] },
            };
            (i, error)
        })
    }

    /// How many segments with a path follow a different arc than Euclidean
    /// slerp would ([`MinkowskiInfo::long_way`]).
    pub fn long_way(&self) -> usize {
        self.long_way
    }

    /// How many segments with a path have `c < 0` under
    /// [`Hemisphere::Euclidean`] (none under [`Hemisphere::Lorentz`], which
    /// makes `c` non-negative).
    pub fn obtuse(&self) -> usize {
        self.obtuse
    }

    /// The segments ready to evaluate from the keys they were planned from.
    pub fn prepare(self) -> PreparedSegments {
        PreparedSegments {
            inv_sqrt_n: self.inv_sqrt_n,
            c: self.c,
            outcome: self.outcome,
        }
    }
}

/// Minkowski segments ready to evaluate ([`AxisSegments::prepare`]): each
/// key's `1/√|N|` and each segment's `c` and representative, so that a
/// segment costs only its kernel, prepared when it is asked for.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PreparedSegments {
    inv_sqrt_n: Vec<f64>,
    c: Vec<f64>,
    outcome: Vec<Outcome>,
}

impl PreparedSegments {
    /// The segment from key `i` to key `i + 1` of `keys`, the unit keys
    /// the segments were planned from ([`SplitKeys::keys`]): exactly the
    /// segment of [`minkowski_info`] on the two keys (as
    /// [`SplitKeys::of_unit`] says for keys used as they are); `None` when
    /// it has no path.
    #[inline(always)]
    pub fn segment(&self, keys: &[DQuat], i: usize) -> Option<Segment> {
        debug_assert_eq!(keys.len(), self.inv_sqrt_n.len(), "segments planned from these keys");
        let (c, outcome) = (self.c[i], self.outcome[i]);
        if !outcome.has_path() {
            return None;
        }
        // The representative without a branch on it, which random keys
        // choose at random.
        let negated = outcome == Outcome::Negated;
        let q = negate_quat_if(negated, keys[i + 1]);
        Some(Segment::new(keys[i], q, c, self.inv_sqrt_n[i], self.inv_sqrt_n[i + 1]))
    }

    /// How many segments there are (one fewer than keys, or none).
    pub fn len(&self) -> usize {
        self.c.len()
    }

    /// Whether there are no segments.
    pub fn is_empty(&self) -> bool {
        self.c.is_empty()
    }
}

/// The Euclidean angle ψ(t) from `h0` along a Minkowski segment, by the
/// timing law `ψ = atan2(β sin Ω, α + β cos Ω)`; for tests and reports.
pub fn arc_angle(segment: &Segment, t: f64) -> f64 {
    let (a, b) = kernel::weights(t, segment.c);
    let (alpha, beta) = (a * segment.s0, b * segment.s1);
    let cos = segment.p.dot(segment.q).clamp(-1.0, 1.0);
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    libm::atan2(beta * sin, alpha + beta * cos)
}

/// The parameter t at which a segment has covered `fraction` of its arc
/// (the inverse of [`arc_angle`], by bisection to full precision).
pub fn time_at_arc_fraction(segment: &Segment, fraction: f64) -> f64 {
    let target = fraction * arc_angle(segment, 1.0);
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..64 {
        let mid = 0.5 * (lo + hi);
        if arc_angle(segment, mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
// The standard library's functions are the independent reference here.
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;
    use crate::math::split::{MinkowskiSegment, checked_norm};
    use glam::DVec3;
    use proptest::prelude::*;

    /// A segment as the two keys alone give it: normalise, pick the
    /// representative, map to split space and rescale the pair there.
    fn info_of_pair(h0: DQuat, h1: DQuat, axis: Axis, hemisphere: Hemisphere) -> Result<MinkowskiInfo, MathError> {
        let (h0, start, euclid, rule) = representatives(h0, h1, hemisphere)?;
        let pair = rescale_pair(to_split(h0, axis), to_split(start, axis), rule)?;
        let q = if pair.flipped { -start } else { start };
        let segment = Segment::new(h0, q, pair.c, 1.0 / pair.n0.abs().sqrt(), 1.0 / pair.n1.abs().sqrt());
        Ok(MinkowskiInfo {
            segment,
            n0: pair.n0,
            n1: pair.n1,
            long_way: q.dot(euclid) < 0.0,
        })
    }

    proptest! {
        #[test]
        fn prepared_keys_give_the_pairs_segments_bit_for_bit(
            keys in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), 2..12),
        ) {
            let keys: Vec<DQuat> = keys.into_iter().map(|(x, y, z, w)| DQuat::from_xyzw(x, y, z, w)).collect();
            let split = SplitKeys::new(&keys);
            for axis in Axis::ALL {
                for hemisphere in [Hemisphere::Euclidean, Hemisphere::Lorentz] {
                    let want: Vec<_> = keys.windows(2).map(|w| info_of_pair(w[0], w[1], axis, hemisphere)).collect();
                    let segments = split.segments(axis, hemisphere);
                    let failures: Vec<(usize, MathError)> =
                        want.iter().enumerate().filter_map(|(i, info)| info.err().map(|e| (i, e))).collect();
                    prop_assert_eq!(segments.failures(&split).collect::<Vec<_>>(), failures);
                    let paths = keys.windows(2).filter(|w| check_path(w[0], w[1], axis, hemisphere).is_ok()).count();
                    prop_assert_eq!(segments.paths(), paths);
                    let long_way = want.iter().filter(|info| matches!(info, Ok(info) if info.long_way)).count();
                    prop_assert_eq!(segments.long_way(), long_way);
                    let obtuse = want.iter().filter(|info| matches!(info, Ok(info) if info.segment.c < 0.0)).count();
                    prop_assert_eq!(segments.obtuse(), if hemisphere == Hemisphere::Euclidean { obtuse } else { 0 });
                    let prepared = segments.prepare();
                    prop_assert_eq!(prepared.len(), want.len());
                    for (i, (w, info)) in keys.windows(2).zip(&want).enumerate() {
                        prop_assert_eq!(prepared.segment(split.keys(), i), info.ok().map(|info| info.segment));
                        prop_assert_eq!(minkowski_info(w[0], w[1], axis, hemisphere), *info);
                    }
                }
            }
        }
    }

    proptest! {
        #[test]
        fn unit_keys_are_planned_as_they_are(
            keys in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), 2..12),
        ) {
            let keys: Vec<DQuat> = keys.into_iter().map(|(x, y, z, w)| DQuat::from_xyzw(x, y, z, w)).collect();
            // Normalised once, as a track normalises its keys, the keys are
            // used as they are: their N, smallest |N| and the keys below a
            // bound are those of the keys themselves, bit for bit.
            let once: Vec<DQuat> = keys.iter().filter_map(|&k| normalize(k).ok()).collect();
            let unit = SplitKeys::of_unit(&once);
            prop_assert_eq!(unit.keys(), &once[..]);
            for (a, axis) in Axis::ALL.into_iter().enumerate() {
                let n: Vec<f64> = once.iter().map(|&k| split_norm(k, axis)).collect();
                for (i, n) in n.iter().enumerate() {
                    prop_assert_eq!(unit.n[a][i].to_bits(), n.to_bits());
                }
                let smallest = n.iter().map(|n| n.abs()).fold(f64::INFINITY, f64::min);
                prop_assert_eq!(unit.smallest_norm(axis).to_bits(), smallest.to_bits());
                for bound in [1e-3, 0.3, 0.9] {
                    prop_assert_eq!(unit.norms_below(axis, bound), n.iter().filter(|n| n.abs() < bound).count());
                }
            }
            // Keys that normalising leaves as they are are planned exactly
            // as `SplitKeys::new` plans them, which normalises.
            let fixed: Vec<DQuat> = keys.iter().filter_map(|&k| crate::math::unit_fixed_point(k)).collect();
            let (unit, new) = (SplitKeys::of_unit(&fixed), SplitKeys::new(&fixed));
            prop_assert_eq!(unit.keys(), new.keys());
            for axis in Axis::ALL {
                prop_assert_eq!(unit.smallest_norm(axis).to_bits(), new.smallest_norm(axis).to_bits());
                for hemisphere in [Hemisphere::Euclidean, Hemisphere::Lorentz] {
                    let (a, b) = (unit.segments(axis, hemisphere), new.segments(axis, hemisphere));
                    prop_assert_eq!(a.failures(&unit).collect::<Vec<_>>(), b.failures(&new).collect::<Vec<_>>());
                    prop_assert_eq!((a.paths(), a.long_way(), a.obtuse()), (b.paths(), b.long_way(), b.obtuse()));
                    let (a, b) = (a.prepare(), b.prepare());
                    for i in 0..fixed.len().saturating_sub(1) {
                        prop_assert_eq!(a.segment(unit.keys(), i), b.segment(new.keys(), i));
                    }
                }
            }
        }
    }

    /// Keys that probe the checks of N: mostly random, some on the light
    /// cone for x (w² + x² = y² + z²), zero or not finite, and some with
    /// |N| for x at the light-cone tolerance, within a few parts in 10¹²
    /// (the margin of the test without square roots) to either side, of
    /// either sign.
    fn probe_key() -> impl Strategy<Value = DQuat> {
        (
            (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
            0usize..8,
            -40i32..=40,
        )
            .prop_map(|((x, y, z, w), special, nudge)| {
                let mut h = DQuat::from_xyzw(x, y, z, w);
                match special {
                    1 => h = DQuat::from_xyzw(x, x, x, x),
                    5 | 6 => {
                        let tol = crate::math::split::TOL_NULL * (1.0 + f64::from(nudge) * 5e-11);
                        let tol = if special == 5 { tol } else { -tol };
                        let (r1, r2) = (((1.0 + tol) / 2.0).sqrt(), ((1.0 - tol) / 2.0).sqrt());
                        let (a, b) = (x * 3.0, y * 3.0);
                        h = DQuat::from_xyzw(
                            r1 * libm::sin(a),
                            r2 * libm::cos(b),
                            r2 * libm::sin(b),
                            r1 * libm::cos(a),
                        );
                    }
                    2 => h = DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0),
                    3 => h.y = f64::NAN,
                    4 => h.z = f64::INFINITY,
                    _ => {}
                }
                h
            })
    }

    /// Whether the AVX2 loops can be compared with the two-wide ones here:
    /// on CI, whose machine has AVX2, they must.
    #[cfg(target_arch = "x86_64")]
    // A test that cannot compare says so.
    #[allow(clippy::print_stderr)]
    fn avx2_to_compare() -> bool {
        let ci = std::env::var("CI").is_ok_and(|v| v == "true");
        assert!(
            has_avx2() || !ci,
            "CI's machine has no AVX2: the AVX2 loops go untested"
        );
        if !has_avx2() {
            eprintln!("no AVX2 on this processor: its loops are not compared");
        }
        has_avx2()
    }

    #[cfg(target_arch = "x86_64")]
    proptest! {
        #[test]
        fn wide_vectors_check_and_plan_bit_for_bit_as_narrow_ones(
            keys in proptest::collection::vec(probe_key(), 1..600),
            // Runs of one key, and pairs at the antipodal bound, so that
            // segments of every outcome and the count's exact test occur.
            run in 1usize..40,
            bound in proptest::bool::ANY,
        ) {
            if !avx2_to_compare() {
                return Ok(());
            }
            let mut keys: Vec<DQuat> = keys.chunks(run).flat_map(|c| std::iter::repeat_n(c[0], c.len())).chain(keys.iter().copied()).collect();
            if bound {
                // For axis x, with N = 0.3 (`paths_are_counted_as_planned_at_the_antipodal_bound`),
                // c = (0.65 cos φ − 0.35)/0.3 falls through −1 + 1e−6 at φ_b:
                // pairs on both sides of it, some close enough for the count's
                // exact test.
                let (r, r_) = ((0.65f64).sqrt(), (0.35f64).sqrt());
                let phi_b = libm::acos((0.05 + 3e-7) / 0.65);
                let far = (0..200).map(|k| 1.3 + f64::from(k) * 2e-3);
                let near = (-50..50).map(|k| phi_b + f64::from(k) * 1e-12);
                for phi in far.chain(near) {
                    keys.push(DQuat::from_xyzw(0.0, r_, 0.0, r));
                    keys.push(DQuat::from_xyzw(r * libm::sin(phi), r_, 0.0, r * libm::cos(phi)));
                }
            }
            let keys: Vec<DQuat> = keys.iter().map(|&k| normalize(k).unwrap_or(DQuat::NAN)).collect();
            // Dispatched (AVX2 here) against the loops compiled for any
            // processor.
            let (wide, narrow) = (SplitKeys::checked(Cow::Borrowed(&keys)), SplitKeys::checked_in(Cow::Borrowed(&keys)));
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            for a in 0..3 {
                prop_assert_eq!(bits(&wide.n[a]), bits(&narrow.n[a]));
                prop_assert_eq!(wide.smallest[a].to_bits(), narrow.smallest[a].to_bits());
            }
            prop_assert_eq!(&wide.flags, &narrow.flags);
            prop_assert_eq!(wide.on_one_sheet, narrow.on_one_sheet);
            macro_rules! compare_plans {
                ($a:literal, $lorentz:literal) => {{
                    let (w, n) = (wide.plan_with::<$a, $lorentz>(), narrow.plan_in::<$a, $lorentz>());
                    prop_assert_eq!(bits(&w.inv_sqrt_n), bits(&n.inv_sqrt_n));
                    prop_assert_eq!(bits(&w.c), bits(&n.c));
                    prop_assert_eq!(&w.outcome, &n.outcome);
                    prop_assert_eq!(&w.failed, &n.failed);
                    prop_assert_eq!((w.paths, w.long_way, w.obtuse), (n.paths, n.long_way, n.obtuse));
                    for slack in [0, 1, 3, usize::MAX] {
                        prop_assert_eq!(wide.count_no_geodesic::<$a>(slack), narrow.count_no_geodesic_in::<$a>(slack));
                    }
                }};
            }
            compare_plans!(0, false);
            compare_plans!(1, false);
            compare_plans!(2, false);
            compare_plans!(0, true);
            compare_plans!(1, true);
            compare_plans!(2, true);
        }
    }

    proptest! {
        #[test]
        fn norms_for_all_axes_are_each_axis_norm_bit_for_bit(h in probe_key()) {
            let all = split_norms(h);
            let checked = checked_split_norms(normalize(h));
            for (a, axis) in Axis::ALL.into_iter().enumerate() {
                prop_assert_eq!(all[a].to_bits(), split_norm(h, axis).to_bits());
                let one = normalize(h).and_then(|h| checked_norm(to_split(h, axis)));
                match (checked[a], one) {
                    (Ok(p), Ok(q)) => prop_assert_eq!(p.to_bits(), q.to_bits()),
                    (Err(MathError::LightlikeKey { norm: p }), Err(MathError::LightlikeKey { norm: q })) => {
                        prop_assert!(p.to_bits() == q.to_bits() || (p.is_nan() && q.is_nan()));
                    }
                    (p, q) => prop_assert_eq!(p, q),
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        #[test]
        fn keys_checked_a_block_at_a_time_are_each_keys_checks(
            keys in proptest::collection::vec(probe_key(), 1..300),
            // Runs of one kind, so that blocks of 64 keys are all decided
            // by the one-sum test, or hold keys it cannot decide.
            run in 1usize..100,
        ) {
            let keys: Vec<DQuat> = keys.chunks(run).flat_map(|c| std::iter::repeat_n(c[0], c.len())).chain(keys.iter().copied()).collect();
            let split = SplitKeys::new(&keys);
            for (a, axis) in Axis::ALL.into_iter().enumerate() {
                // Each key's N checked on its own, for this axis alone.
                let norms: Vec<Result<f64, MathError>> =
                    keys.iter().map(|&h| normalize(h).and_then(|h| checked_norm(to_split(h, axis)))).collect();
                for (i, want) in norms.iter().enumerate() {
                    match (split.norm(i, axis), want) {
                        (Ok(p), Ok(q)) => prop_assert_eq!(p.to_bits(), q.to_bits(), "key {} axis {}", i, a),
                        (Err(MathError::LightlikeKey { norm: p }), Err(MathError::LightlikeKey { norm: q })) => {
                            prop_assert!(p.to_bits() == q.to_bits() || (p.is_nan() && q.is_nan()));
                        }
                        (p, q) => prop_assert_eq!(&p, q, "key {} axis {}", i, a),
                    }
                }
                let on_one_sheet = norms
                    .windows(2)
                    .filter(|w| matches!((w[0], w[1]), (Ok(n0), Ok(n1)) if n0 * n1 >= 0.0))
                    .count();
                prop_assert_eq!(split.segments_on_one_sheet(axis), on_one_sheet, "axis {}", a);
                let smallest = keys
                    .iter()
                    .filter_map(|&h| normalize(h).ok())
                    .map(|h| split_norm(h, axis).abs())
                    .fold(f64::INFINITY, f64::min);
                prop_assert_eq!(split.smallest_norm(axis).to_bits(), smallest.to_bits(), "axis {}", a);
            }
        }
    }

    fn rot(axis: DVec3, deg: f64) -> DQuat {
        DQuat::from_axis_angle(axis.normalize(), deg.to_radians())
    }

    fn unit_quat() -> impl Strategy<Value = DQuat> {
        (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0).prop_filter_map("non-degenerate", |(x, y, z, w)| {
            let q = DQuat::from_xyzw(x, y, z, w);
            (q.length() > 0.1).then(|| q.normalize())
        })
    }

    /// Neighbouring keys up to ~60° apart, so most pairs have a path.
    fn key_pair() -> impl Strategy<Value = (DQuat, DQuat)> {
        (unit_quat(), -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, 0.0f64..60.0).prop_filter_map(
            "axis",
            |(h0, x, y, z, deg)| {
                let axis = DVec3::new(x, y, z);
                (axis.length() > 0.1).then(|| (h0, rot(axis, deg) * h0))
            },
        )
    }

    fn axis() -> impl Strategy<Value = Axis> {
        prop_oneof![Just(Axis::X), Just(Axis::Y), Just(Axis::Z)]
    }

    #[test]
    fn rotations_about_the_timelike_axis_are_euclidean_slerp() {
        for (axis, v) in [(Axis::X, DVec3::X), (Axis::Y, DVec3::Y), (Axis::Z, DVec3::Z)] {
            let (h0, h1) = (rot(v, 10.0), rot(v, 130.0));
            let m = Segment::minkowski(h0, h1, axis, Hemisphere::Euclidean).unwrap();
            let e = Segment::euclidean(h0, h1).unwrap();
            for t in [0.1, 0.3, 0.5, 0.9] {
                assert!((m.eval(t) - e.eval(t)).length() < 1e-15, "{axis} t={t}");
            }
        }
    }

    #[test]
    fn paths_are_counted_as_planned_at_the_antipodal_bound() {
        // For axis x, split forms P = (r, 0, r', 0) and Q = (r cos φ, r sin φ,
        // r', 0) with r² = (1 + ν)/2 and r'² = (1 − ν)/2 are unit, both of
        // N = ν, with P · Q ≥ 0 and c = (r² cos φ − r'²)/ν, which falls
        // through −1 before φ = π/2. Around the φ where the plan's c crosses
        // −1 + 1e−6, a float at a time, with N from far from the light cone
        // to near it (where rounding moves c most).
        for nu in [0.3, 1e-3, 1e-5] {
            let (r, r_) = (((1.0 + nu) / 2.0f64).sqrt(), ((1.0 - nu) / 2.0f64).sqrt());
            // glTF (x, y, z, w) from split (w, x, y, z).
            let pair = |phi: f64| {
                [
                    DQuat::from_xyzw(0.0, r_, 0.0, r),
                    DQuat::from_xyzw(r * libm::sin(phi), r_, 0.0, r * libm::cos(phi)),
                ]
            };
            let fails = |phi: f64| {
                SplitKeys::new(&pair(phi))
                    .segments(Axis::X, Hemisphere::Euclidean)
                    .paths()
                    == 0
            };
            let (mut lo, mut hi) = (0.0, std::f64::consts::FRAC_PI_2);
            assert!(!fails(lo) && fails(hi), "ν = {nu}");
            while lo.next_up() < hi {
                let mid = 0.5 * (lo + hi);
                if fails(mid) { hi = mid } else { lo = mid }
            }
            let mut phi = lo;
            for _ in 0..2000 {
                phi = phi.next_down();
            }
            let keys: Vec<DQuat> = (0..4000)
                .flat_map(|_| {
                    phi = phi.next_up();
                    pair(phi)
                })
                .collect();
            let split = SplitKeys::new(&keys);
            let planned = split.segments(Axis::X, Hemisphere::Euclidean);
            let paths = planned.paths();
            let near: Vec<usize> = planned
                .failures(&split)
                .map(|(i, _)| i)
                .filter(|&i| i % 2 == 0)
                .collect();
            assert!(near.len() >= 2000 && near.len() < 4000, "ν = {nu}: {}", near.len());
            assert_eq!(
                split.count_paths(Axis::X, Hemisphere::Euclidean, 0),
                Some(paths),
                "ν = {nu}"
            );
            assert_eq!(split.count_paths(Axis::X, Hemisphere::Euclidean, paths), Some(paths));
            assert_eq!(split.count_paths(Axis::X, Hemisphere::Euclidean, paths + 1), None);
        }
    }

    #[test]
    fn timing_differs_from_euclidean_off_the_axis() {
        // identity → 80° about y, timelike x: half the arc is covered at t ≈ 0.313.
        let (h0, h1) = (DQuat::IDENTITY, rot(DVec3::Y, 80.0));
        let s = Segment::minkowski(h0, h1, Axis::X, Hemisphere::Euclidean).unwrap();
        assert!((arc_angle(&s, 1.0) - h0.dot(h1).acos()).abs() < 1e-15);
        let half = time_at_arc_fraction(&s, 0.5);
        assert!((half - 0.313).abs() < 1e-3, "{half}");
        // Euclidean slerp covers half the arc at t = 0.5.
        let e = Segment::euclidean(h0, h1).unwrap();
        assert!((time_at_arc_fraction(&e, 0.5) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn split_mapping_round_trips() {
        let h = DQuat::from_xyzw(0.1, -0.2, 0.3, 0.9);
        for axis in Axis::ALL {
            assert_eq!(from_split(to_split(h, axis), axis), h);
        }
        // N = R_cc: 90° about y turns x perpendicular to itself.
        assert!(split_norm(rot(DVec3::Y, 90.0), Axis::X).abs() < 1e-15);
        assert!((split_norm(rot(DVec3::Y, 180.0), Axis::X) + 1.0).abs() < 1e-15);
        assert!((split_norm(rot(DVec3::Y, 180.0), Axis::Y) - 1.0).abs() < 1e-15);
    }

    proptest! {
        #[test]
        fn follows_the_euclidean_great_arc((h0, h1) in key_pair(), axis in axis(), t in 0.0f64..=1.0) {
            let info = minkowski_info(h0, h1, axis, Hemisphere::Euclidean);
            prop_assume!(info.is_ok());
            let info = info.unwrap();
            let s = info.segment;
            let x = s.eval(t);
            prop_assert!((x.length() - 1.0).abs() < 1e-14);
            // In the plane of h0 and h1', between them: x = λ h0 + μ h1' with λ, μ ≥ 0.
            let (p, q) = (s.p, s.q);
            let g = p.dot(q);
            let (xp, xq) = (x.dot(p), x.dot(q));
            let det = 1.0 - g * g;
            prop_assume!(det > 1e-8);
            let lambda = (xp - g * xq) / det;
            let mu = (xq - g * xp) / det;
            let residual = (x - (p * lambda + q * mu)).length();
            prop_assert!(residual < 1e-14 / det, "off the plane by {residual}");
            prop_assert!(lambda >= -1e-12 && mu >= -1e-12);
            let e = Segment::euclidean(h0, h1).unwrap();
            prop_assert!((e.q - s.q).length() < 1e-15, "same representative as Euclidean slerp");
        }

        #[test]
        fn monotone_along_the_arc((h0, h1) in key_pair(), axis in axis()) {
            let info = minkowski_info(h0, h1, axis, Hemisphere::Euclidean);
            prop_assume!(info.is_ok());
            let info = info.unwrap();
            let mut last = -1.0;
            for i in 0..=50 {
                let psi = arc_angle(&info.segment, i as f64 / 50.0);
                prop_assert!(psi >= last - 1e-15);
                last = psi;
            }
        }

        #[test]
        fn end_speeds_are_in_the_ratio_of_the_norms((h0, h1) in key_pair(), axis in axis()) {
            let info = minkowski_info(h0, h1, axis, Hemisphere::Euclidean);
            prop_assume!(info.is_ok());
            let info = info.unwrap();
            prop_assume!(info.n0.abs() > 0.05 && info.n1.abs() > 0.05 && h0.dot(info.segment.q) < 0.9999);
            // One-sided derivatives of the angle from h0 at t = 0 and t = 1.
            let h = 1e-6;
            let s = &info.segment;
            let v0 = arc_angle(s, h) / h;
            let v1 = (arc_angle(s, 1.0) - arc_angle(s, 1.0 - h)) / h;
            let want = info.n0.abs() / info.n1.abs();
            prop_assert!(((v0 / v1) / want - 1.0).abs() < 1e-4, "{} vs {want}", v0 / v1);
        }

        #[test]
        fn only_the_split_into_pairs_matters((h0, h1) in key_pair(), t in 0.0f64..=1.0) {
            // Axis x with the two spacelike components swapped, (w, x, z, y),
            // gives the same path as (w, x, y, z).
            let info = minkowski_info(h0, h1, Axis::X, Hemisphere::Euclidean);
            prop_assume!(info.is_ok());
            let info = info.unwrap();
            let swap = |h: DQuat| SplitQuat::new(h.w, h.x, h.z, h.y);
            let seg = MinkowskiSegment::new(swap(h0), swap(info.segment.q), SplitHemisphere::None).unwrap();
            let x = seg.eval(t);
            let back = DQuat::from_xyzw(x.a1, x.a3, x.a2, x.a0).normalize();
            prop_assert!((back - info.segment.eval(t)).length() < 1e-12);
        }

        #[test]
        fn lorentz_hemisphere_is_always_defined_on_one_sheet(h0 in unit_quat(), h1 in unit_quat(), axis in axis()) {
            match minkowski_info(h0, h1, axis, Hemisphere::Lorentz) {
                Ok(info) => prop_assert!(info.segment.c >= 0.0),
                Err(e) => {
                    let allowed = matches!(e, MathError::MixedSign { .. } | MathError::LightlikeKey { .. });
                    prop_assert!(allowed, "{e}");
                }
            }
        }
    }
}
