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

use glam::DQuat;

use super::quat::{Segment, align_sign, normalize};
use super::split::{SplitHemisphere, SplitQuat, TOL_ANTI, checked_norm, rescale_pair};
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
    AxisKeys::new(&[h0, h1], axis).info(0, hemisphere)
}

/// Each key normalised in the Euclidean norm, as segments use them.
pub fn normalized(keys: &[DQuat]) -> Vec<Result<DQuat, MathError>> {
    keys.iter().map(|&h| normalize(h)).collect()
}

/// [`split_norm`] for the axes x, y and z at once, bit for bit: each is the
/// same sum of the same squares in the same order, and the squares are
/// computed once.
pub fn split_norms(h: DQuat) -> [f64; 3] {
    let (w, x, y, z) = (h.w * h.w, h.x * h.x, h.y * h.y, h.z * h.z);
    // N = a0² + a1² − a2² − a3² of (w, x, y, z), (w, y, z, x), (w, z, x, y).
    [w + x - y - z, w + y - z - x, w + z - x - y]
}

/// The checked N ([`checked_norms`]) of one normalised key for the axes
/// x, y and z at once, bit for bit (the same sums in the same order).
pub fn checked_split_norms(h: Result<DQuat, MathError>) -> [Result<f64, MathError>; 3] {
    let h = match h {
        Ok(h) => h,
        Err(e) => return [Err(e); 3],
    };
    let finite = h.is_finite();
    let norms = split_norms(h);
    let (w, x, y, z) = (h.w * h.w, h.x * h.x, h.y * h.y, h.z * h.z);
    // The Euclidean length of (w, x, y, z), (w, y, z, x), (w, z, x, y).
    let sums = [w + x + y + z, w + y + z + x, w + z + x + y];
    std::array::from_fn(|a| {
        let (n, e2) = (norms[a], sums[a].sqrt().powi(2));
        if !finite || e2 == 0.0 || n.abs() <= crate::math::split::TOL_NULL * e2 {
            Err(MathError::LightlikeKey { norm: n })
        } else {
            Ok(n)
        }
    })
}

/// N of each normalised key ([`normalized`]) for `axis`, checked as
/// [`AxisKeys`] checks it.
pub fn checked_norms(keys: &[Result<DQuat, MathError>], axis: Axis) -> Vec<Result<f64, MathError>> {
    keys.iter()
        .map(|h| h.and_then(|h| checked_norm(to_split(h, axis))))
        .collect()
}

/// The segments between keys of these norms ([`checked_norms`]) that pass
/// the checks needing no pair: both keys have an N, and of one sign. No
/// more segments than these have a path.
pub fn segments_on_one_sheet(norms: &[Result<f64, MathError>]) -> usize {
    norms
        .windows(2)
        .filter(|w| matches!((w[0], w[1]), (Ok(n0), Ok(n1)) if n0 * n1 >= 0.0))
        .count()
}

/// The segments with a Minkowski path for `axis` ([`AxisKeys::check`] is
/// `Ok`), counted in one pass over the keys without preparing segments:
/// the same checks on the same values. `keys` are [`normalized`] and
/// `norms` their [`checked_norms`] for `axis`.
///
/// Under [`Hemisphere::Lorentz`] `c` is made non-negative, so a segment
/// has a path exactly when it is on one sheet ([`segments_on_one_sheet`]).
/// Under [`Hemisphere::Euclidean`], `c = σ B(p, ±q)` for the rescaled
/// keys, with the second negated when `h0 · h1 < 0`; negating it negates
/// `B` exactly, so `c` is computed from one bilinear product per segment.
pub fn count_paths(
    keys: &[Result<DQuat, MathError>],
    norms: &[Result<f64, MathError>],
    axis: Axis,
    hemisphere: Hemisphere,
) -> usize {
    if hemisphere == Hemisphere::Lorentz {
        return segments_on_one_sheet(norms);
    }
    let prepared = keys.iter().zip(norms).map(|(h, n)| match (h, n) {
        (Ok(h), Ok(n)) => Some((*h, *n, rescaled(*h, Ok(*n), axis).1)),
        _ => None,
    });
    let mut count = 0;
    let mut previous: Option<(DQuat, f64, SplitQuat)> = None;
    for key in prepared {
        if let (Some((h0, n0, p)), Some((h1, n1, q))) = (previous, key) {
            count += usize::from(cosine(h0.dot(h1) < 0.0, n0, p, n1, q, hemisphere).is_ok());
        }
        previous = key;
    }
    count
}

/// A key's `1/√|N|` (1 when N failed its check) and its split form for
/// `axis` rescaled by it.
#[inline]
fn rescaled(h: DQuat, n: Result<f64, MathError>, axis: Axis) -> (f64, SplitQuat) {
    let inv_sqrt_n = 1.0 / n.unwrap_or(1.0).abs().sqrt();
    (inv_sqrt_n, to_split(h, axis) * inv_sqrt_n)
}

/// The checks of a segment between two prepared keys (their N and
/// rescaled split forms `p`, `q`), as `rescale_pair` makes them, given
/// whether the keys lie in opposite hemispheres (`h0 · h1 < 0`): the
/// pair's `c` and whether the second was flipped in split space. The
/// Euclidean hemisphere rule negates the second key, which negates its
/// rescaled form and `B(p, q)` exactly.
#[inline]
fn cosine(
    opposite: bool,
    n0: f64,
    p: SplitQuat,
    n1: f64,
    q: SplitQuat,
    hemisphere: Hemisphere,
) -> Result<(f64, bool), MathError> {
    if n0 * n1 < 0.0 {
        return Err(MathError::MixedSign { n0, n1 });
    }
    let b = p.bilinear(q);
    let negated = opposite && hemisphere == Hemisphere::Euclidean;
    let mut c = n0.signum() * if negated { -b } else { b };
    let mut flipped = false;
    if hemisphere == Hemisphere::Lorentz && c < 0.0 {
        c = -c;
        flipped = true;
    }
    if c <= -1.0 + TOL_ANTI {
        return Err(MathError::NoGeodesic { c });
    }
    Ok((c, flipped))
}

/// One key of [`AxisKeys`]: Euclidean-normalised, and in split space its N
/// and the key rescaled to |N| = 1.
#[derive(Debug, Clone, Copy)]
struct AxisKey {
    h: DQuat,
    n: Result<f64, MathError>,
    /// `1/√|N|` (1 when N failed its check).
    inv_sqrt_n: f64,
    scaled: SplitQuat,
}

/// The keys of a track prepared for Minkowski segments with one timelike
/// axis: each key normalised, mapped to split space, its N checked and the
/// key rescaled to |N| = 1, once. A segment then costs a dot product and a
/// bilinear product, with exactly the results of [`minkowski_info`] on its
/// two keys: the same operations on the same values (negating the second
/// key's representative negates its split form, its rescaled form and the
/// bilinear product exactly, and leaves N as it is).
#[derive(Debug, Clone)]
pub struct AxisKeys {
    keys: Vec<Result<AxisKey, MathError>>,
}

impl AxisKeys {
    /// Prepares `keys` for timelike `axis`.
    pub fn new(keys: &[DQuat], axis: Axis) -> AxisKeys {
        AxisKeys::of_normalized(&normalized(keys), axis)
    }

    /// [`AxisKeys::new`] for keys already normalised by [`normalized`], so
    /// that several axes share that work.
    pub fn of_normalized(keys: &[Result<DQuat, MathError>], axis: Axis) -> AxisKeys {
        AxisKeys::with_norms(keys, &checked_norms(keys, axis), axis)
    }

    /// [`AxisKeys::of_normalized`] with the keys' [`checked_norms`] for `axis`
    /// already computed.
    pub fn with_norms(keys: &[Result<DQuat, MathError>], norms: &[Result<f64, MathError>], axis: Axis) -> AxisKeys {
        let keys = keys
            .iter()
            .zip(norms)
            .map(|(h, &n)| {
                let h = (*h)?;
                let (inv_sqrt_n, scaled) = rescaled(h, n, axis);
                Ok(AxisKey {
                    h,
                    n,
                    inv_sqrt_n,
                    scaled,
                })
            })
            .collect();
        AxisKeys { keys }
    }

    /// The checks of the segment from key `i` to key `i + 1`: its first key,
    /// the representative of the second the hemisphere rule starts from, the
    /// Euclidean representative, and the pair's `c`, whether the second was
    /// flipped in split space, and both N.
    #[allow(clippy::type_complexity)]
    fn pair(&self, i: usize, hemisphere: Hemisphere) -> Result<(DQuat, DQuat, DQuat, f64, bool, f64, f64), MathError> {
        let k0 = self.keys[i].as_ref().map_err(|e| *e)?;
        let k1 = self.keys[i + 1].as_ref().map_err(|e| *e)?;
        let opposite = k0.h.dot(k1.h) < 0.0;
        let euclid = if opposite { -k1.h } else { k1.h };
        // As rescale_pair on the split forms of k0 and the representative.
        let (n0, n1) = (k0.n?, k1.n?);
        let (c, flipped) = cosine(opposite, n0, k0.scaled, n1, k1.scaled, hemisphere)?;
        let start = match hemisphere {
            Hemisphere::Euclidean => euclid,
            Hemisphere::Lorentz => k1.h,
        };
        Ok((k0.h, start, euclid, c, flipped, n0, n1))
    }

    /// `1/√|N|` of key `i`, which [`AxisKeys::pair`] found to have an N.
    fn inv_sqrt_n(&self, i: usize) -> f64 {
        self.keys[i].as_ref().map_or(1.0, |k| k.inv_sqrt_n)
    }

    /// Whether the segment from key `i` to key `i + 1` has a Minkowski path
    /// ([`check_path`]).
    pub fn check(&self, i: usize, hemisphere: Hemisphere) -> Result<(), MathError> {
        self.pair(i, hemisphere).map(|_| ())
    }

    /// The segment from key `i` to key `i + 1` ([`minkowski_info`]).
    pub fn info(&self, i: usize, hemisphere: Hemisphere) -> Result<MinkowskiInfo, MathError> {
        let (h0, start, euclid, c, flipped, n0, n1) = self.pair(i, hemisphere)?;
        // The kernel is prepared once, for the Euclidean form of the segment;
        // the scales are the keys' 1/√|N|, computed once per key.
        let q = if flipped { -start } else { start };
        let (s0, s1) = (self.inv_sqrt_n(i), self.inv_sqrt_n(i + 1));
        let segment = Segment::new(h0, q, c, s0, s1);
        Ok(MinkowskiInfo {
            segment,
            n0,
            n1,
            long_way: q.dot(euclid) < 0.0,
        })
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
    use crate::math::split::MinkowskiSegment;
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
            for axis in Axis::ALL {
                let prepared = AxisKeys::new(&keys, axis);
                for hemisphere in [Hemisphere::Euclidean, Hemisphere::Lorentz] {
                    for (i, w) in keys.windows(2).enumerate() {
                        let want = info_of_pair(w[0], w[1], axis, hemisphere);
                        prop_assert_eq!(prepared.info(i, hemisphere), want);
                        prop_assert_eq!(prepared.check(i, hemisphere), check_path(w[0], w[1], axis, hemisphere));
                    }
                    let normalized = normalized(&keys);
                    let paths = keys.windows(2).filter(|w| check_path(w[0], w[1], axis, hemisphere).is_ok()).count();
                    prop_assert_eq!(count_paths(&normalized, &checked_norms(&normalized, axis), axis, hemisphere), paths);
                }
            }
        }
    }

    proptest! {
        #[test]
        fn norms_for_all_axes_are_each_axis_norm_bit_for_bit(
            (x, y, z, w) in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
            special in 0usize..8,
        ) {
            let mut h = DQuat::from_xyzw(x, y, z, w);
            match special {
                // On the light cone for x (w² + x² = y² + z²), zero, not finite.
                1 => h = DQuat::from_xyzw(x, x, x, x),
                2 => h = DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0),
                3 => h.y = f64::NAN,
                4 => h.z = f64::INFINITY,
                _ => {}
            }
            let all = split_norms(h);
            let checked = checked_split_norms(normalize(h));
            for (a, axis) in Axis::ALL.into_iter().enumerate() {
                prop_assert_eq!(all[a].to_bits(), split_norm(h, axis).to_bits());
                let one = checked_norms(&[normalize(h)], axis)[0];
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
