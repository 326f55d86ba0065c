//! Euclidean quaternion slerp on the unit 3-sphere.
//!
//! `slerp(p, q; t) = p (p⁻¹ q)^t` along the shorter great arc: when
//! `p · q < 0` the second key is replaced by `−q` (the same rotation). The
//! result is computed as `a(t) p + b(t) q` with the kernel of
//! [`super::kernel`], unit up to rounding (see [`Segment`]): there is no
//! 0/0 for nearly identical keys and no special "lerp when close" branch.

use glam::DQuat;

use super::MathError;
use super::kernel;

/// Normalises `q` in the Euclidean norm.
///
/// Fails with [`MathError::NotARotation`] when the length is zero, subnormal
/// or not finite. A key whose length rounds to exactly 1 comes back as it
/// is (x / 1 = x); it is divided all the same, since a branch on it would
/// be mispredicted on keys that are unit only up to rounding.
#[inline]
pub fn normalize(q: DQuat) -> Result<DQuat, MathError> {
    let len = q.length();
    if !len.is_finite() || len < f64::MIN_POSITIVE {
        return Err(MathError::NotARotation);
    }
    // Over the array, the divisions go two to an SSE2 register.
    Ok(DQuat::from_array(q.to_array().map(|c| c / len)))
}

/// `−x` if `negative`, else `x`, exactly, by flipping the sign bit:
/// without a branch on `negative` (for signs that flip at random, which no
/// branch predictor foresees). A choice between `−x` and `x`, or between
/// the factors −1 and 1, may be compiled into one.
#[inline(always)]
pub fn negate_if(negative: bool, x: f64) -> f64 {
    f64::from_bits(x.to_bits() ^ (u64::from(negative) << 63))
}

/// `−q` if `negative`, else `q`: [`negate_if`] on each component.
#[inline(always)]
pub fn negate_quat_if(negative: bool, q: DQuat) -> DQuat {
    DQuat::from_array(q.to_array().map(|x| negate_if(negative, x)))
}

/// The representative of `q` (of `q` and `−q`) whose dot product with
/// `reference` is non-negative.
pub fn align_sign(reference: DQuat, q: DQuat) -> DQuat {
    if reference.dot(q) < 0.0 { -q } else { q }
}

/// The rotation angle in radians, in [0, π], between the rotations `a` and
/// `b` (unit quaternions, either sign).
///
/// The quaternions lie `θ/2` apart on the 3-sphere, so the chords are
/// `|a − b'| = 2 sin(θ/4)` and `|a + b'| = 2 cos(θ/4)` with `b'` the
/// representative of `b` closer to `a`; `θ = 4·atan2(|a − b'|, |a + b'|)` is
/// accurate for tiny angles, unlike `2·acos(a · b)`.
pub fn angle_between(a: DQuat, b: DQuat) -> f64 {
    let b = align_sign(a, b);
    aligned_angle(a, b, (a - b).length())
}

/// [`angle_between`] of `a` and `b`, the representative closer to `a`, from
/// their chord `|a − b|`.
#[inline]
fn aligned_angle(a: DQuat, b: DQuat, chord: f64) -> f64 {
    4.0 * atan2_of_chords(chord, (a + b).length())
}

/// `atan2(y, x)` for the chords `y = |a − b|` and `x = |a + b|` of `a · b ≥ 0`,
/// bit for bit. Then `0 ≤ y ≤ x`, and unless both are 0, `x > 0`, where
/// libm's `atan2` is `atan(y / x)` (its other cases are `y` or `x` zero,
/// infinite or NaN, a ratio above 2⁶⁴, or `x < 0`; for `y = 0` it returns
/// `y`, as `atan(0)` does). One division and `atan` cost less than
/// `atan2`'s tests of both arguments.
#[inline]
fn atan2_of_chords(y: f64, x: f64) -> f64 {
    if x > 0.0 && y <= x {
        libm::atan(y / x)
    } else {
        libm::atan2(y, x)
    }
}

/// The chord `|a − b|` of `b` as given, and [`angle_between`]`(a, b)`
/// computed with it when `b` is already the representative closer to `a`
/// (`a · b ≥ 0`), bit for bit the same: `a − b` is `−(b − a)` exactly.
/// Then the square roots of the two chords are taken side by side (two
/// lanes of one vector register where the target has them, each as
/// [`DQuat::length`] rounds it).
#[inline]
pub fn chord_and_angle(a: DQuat, b: DQuat) -> (f64, f64) {
    if a.dot(b) < 0.0 {
        return ((a - b).length(), angle_between(a, b));
    }
    let (d, s) = (a - b, a + b);
    let [chord, sum] = [d.dot(d), s.dot(s)].map(f64::sqrt);
    (chord, 4.0 * atan2_of_chords(chord, sum))
}

/// [`chord_and_angle`] of each frame in `frames` and the frame before it
/// (`first` before `frames[0]`), into `chords` and `angles`, bit for bit.
/// Computed 64 frames at a time, a pass over them at a time (the squared
/// chords, their square roots, the ratios of the chords, the arc tangents:
/// for ratios in [2⁻²⁷, 0.4375), libm's polynomial for that range with no
/// branch), so that the arithmetic of neighbouring frames, which does not
/// depend on each other, overlaps, and the compiler makes each pass vector
/// instructions.
///
/// # Panics
/// If `chords` or `angles` is shorter than `frames`.
pub fn chords_and_angles(first: DQuat, frames: &[DQuat], chords: &mut [f64], angles: &mut [f64]) {
    let (chords, angles) = (&mut chords[..frames.len()], &mut angles[..frames.len()]);
    let mut before = first;
    let (mut opposite, mut ratios, mut near_zero) = ([false; CHORD_BLOCK], [0.0; CHORD_BLOCK], [0.0; CHORD_BLOCK]);
    for ((frames, chords), sums) in frames
        .chunks(CHORD_BLOCK)
        .zip(chords.chunks_mut(CHORD_BLOCK))
        .zip(angles.chunks_mut(CHORD_BLOCK))
    {
        let pairs = || std::iter::once(&before).chain(frames).zip(frames);
        // The squared chords |a − b|² in `chords`, |a + b|² in `sums`.
        for ((((a, b), chord), sum), opposite) in pairs().zip(&mut *chords).zip(&mut *sums).zip(&mut opposite) {
            let (d, s) = (*a - *b, *a + *b);
            (*chord, *sum, *opposite) = (d.dot(d), s.dot(s), a.dot(*b) < 0.0);
        }
        for list in [&mut *chords, &mut *sums] {
            for v in list.iter_mut() {
                *v = v.sqrt();
            }
        }
        for ((ratio, &chord), &sum) in ratios.iter_mut().zip(&*chords).zip(&*sums) {
            *ratio = chord / sum;
        }
        let n = frames.len();
        atan_near_zero(&ratios[..n], &mut near_zero[..n]);
        for (i, (a, b)) in pairs().enumerate() {
            let (chord, sum) = (chords[i], sums[i]);
            sums[i] = if opposite[i] {
                angle_between(*a, *b)
            } else if sum > 0.0 && chord <= sum {
                // atan2_of_chords(chord, sum), which is atan(chord / sum) here.
                4.0 * if is_near_zero(ratios[i]) {
                    near_zero[i]
                } else {
                    libm::atan(ratios[i])
                }
            } else {
                4.0 * libm::atan2(chord, sum)
            };
        }
        before = frames[n - 1];
    }
}

/// Frames [`chords_and_angles`] takes at a time.
const CHORD_BLOCK: usize = 64;

/// Whether `x` is where [`atan_near_zero`] is libm's `atan`:
/// `2⁻²⁷ ≤ |x| < 0.4375`.
#[inline]
fn is_near_zero(x: f64) -> bool {
    let high = (x.to_bits() >> 32) as u32 & 0x7fff_ffff;
    (0x3e40_0000..0x3fdc_0000).contains(&high)
}

/// libm's `atan(x)` of each `x` in `xs` into `out`, bit for bit, where
/// [`is_near_zero`]`(x)`: libm's polynomial for that range, the same
/// operations in the same order (`x − x·(s1 + s2)`, with `s1` and `s2` its
/// odd and even terms in `x²`), with no branch, so that a pass over many
/// values is vector instructions. Elsewhere the values are of no use (libm
/// reduces the argument first there, or returns `x` itself). The
/// coefficients are libm's (from FreeBSD's `s_atan.c`), as their bits.
fn atan_near_zero(xs: &[f64], out: &mut [f64]) {
    const AT: [u64; 11] = [
        0x3FD5_5555_5555_550D,
        0xBFC9_9999_9998_EBC4,
        0x3FC2_4924_9200_83FF,
        0xBFBC_71C6_FE23_1671,
        0x3FB7_45CD_C54C_206E,
        0xBFB3_B0F2_AF74_9A6D,
        0x3FB1_0D66_A0D0_3D51,
        0xBFAD_DE2D_52DE_FD9A,
        0x3FA9_7B4B_2476_0DEB,
        0xBFA2_B444_2C6A_6C2F,
        0x3F90_AD3A_E322_DA11,
    ];
    let at = AT.map(f64::from_bits);
    for (&x, out) in xs.iter().zip(out) {
        let z = x * x;
        let w = z * z;
        let s1 = z * (at[0] + w * (at[2] + w * (at[4] + w * (at[6] + w * (at[8] + w * at[10])))));
        let s2 = w * (at[1] + w * (at[3] + w * (at[5] + w * (at[7] + w * at[9]))));
        *out = x - x * (s1 + s2);
    }
}

/// One slerp segment between two keys: the keys plus the cosine of the pair.
///
/// `eval(t)` is `normalize(s0·b(1 − t; c)·p + s1·b(t; c)·q)`. For Euclidean
/// slerp the scales `s0`, `s1` are 1 and `c = p · q`; other spaces (for
/// example Minkowski slerp) reuse the same evaluation with their own cosine
/// and scales, since their paths lie on the same great arc with different
/// timing.
///
/// A Euclidean combination `b(1 − t)·p + b(t)·q` is already unit: with
/// `c = cos θ`, `b(1 − t)² + b(t)² + 2c·b(1 − t)·b(t) = 1` exactly, so it is
/// not divided by its length. Rounding leaves its length within 4 ulps of
/// 1 (at most 3 ulps over two million random segments of every angle), and
/// the point within 4 ulps, relative to each component, of the normalised
/// one: float32 frames made from it are the same in all but at most about
/// one value in 10⁸, and then one float32 ulp apart. Other combinations are
/// normalised, so their weights need only be in the right ratio
/// ([`kernel::Kernel::scaled_weights`]: no division per frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// First key, unit length.
    pub p: DQuat,
    /// Second key, unit length, possibly negated relative to the input.
    pub q: DQuat,
    /// The cosine the kernel is evaluated with.
    pub c: f64,
    /// Scale of the weight on `p`.
    pub s0: f64,
    /// Scale of the weight on `q`.
    pub s1: f64,
    /// The kernel prepared for `c`.
    kernel: kernel::Kernel,
    /// Whether [`Segment::eval`] divides the combination by its length:
    /// not for Euclidean slerp, whose combination is unit already.
    renormalise: bool,
}

impl Segment {
    /// The Euclidean slerp segment from `p` to `q` along the shorter arc.
    ///
    /// Both keys are normalised first. When `p · q < 0`, `q` is replaced by
    /// `−q`; when `p · q = 0` exactly (keys 180° apart as rotations) the input
    /// sign is kept, so the direction is the one the file states. Identical
    /// keys give a constant segment.
    ///
    /// Fails only when a key has zero or non-finite length.
    pub fn euclidean(p: DQuat, q: DQuat) -> Result<Segment, MathError> {
        Ok(Segment::euclidean_unit(normalize(p)?, normalize(q)?))
    }

    /// [`Segment::euclidean`] for keys already of unit length (up to
    /// rounding), which are used as they are: no normalisation, no failure.
    #[inline(always)]
    pub fn euclidean_unit(p: DQuat, q: DQuat) -> Segment {
        // The representative of q closer to p without a branch on it, which
        // keys stored with random signs would mispredict: −q's dot product
        // with p is exactly the negated one (each product negated, and the
        // sum rounds symmetrically), so it is not computed again.
        let dot = p.dot(q);
        let flip = dot < 0.0;
        let q = negate_quat_if(flip, q);
        // Rounding can push the dot product of unit vectors past 1.
        let c = negate_if(flip, dot).min(1.0);
        // Made here rather than by `Segment::new`, so that the kernel is
        // prepared inline where a loop over frames makes segments.
        Segment {
            p,
            q,
            c,
            s0: 1.0,
            s1: 1.0,
            kernel: kernel::Kernel::new(c),
            renormalise: false,
        }
    }

    /// The segment `normalize(s0·b(1 − t; c)·p + s1·b(t; c)·q)` from its parts:
    /// `p` and `q` unit, `c > −1`, `s0, s1 > 0`.
    #[inline]
    pub fn new(p: DQuat, q: DQuat, c: f64, s0: f64, s1: f64) -> Segment {
        Segment {
            p,
            q,
            c,
            s0,
            s1,
            kernel: kernel::Kernel::new(c),
            renormalise: true,
        }
    }

    /// The point at parameter `t ∈ [0, 1]`, unit length (for Euclidean
    /// slerp within 4 ulps, see [`Segment`]). Exact keys at `t = 0` and
    /// `t = 1`; `t` outside [0, 1] is clamped.
    #[inline(always)]
    pub fn eval(&self, t: f64) -> DQuat {
        if t <= 0.0 {
            return self.p;
        }
        if t >= 1.0 {
            return self.q;
        }
        let (a, b) = if self.renormalise {
            self.kernel.scaled_weights(t)
        } else {
            self.kernel.weights(t)
        };
        let x = self.p * (self.s0 * a) + self.q * (self.s1 * b);
        if !self.renormalise {
            return x;
        }
        // a, b ≥ 0 and p, q lie within 90° of each other, so |x| ≥ a minimum
        // bounded away from 0: the division is safe.
        x * (1.0 / x.length())
    }
}

/// Euclidean slerp from `p` to `q` along the shorter arc (see
/// [`Segment::euclidean`]).
pub fn slerp(p: DQuat, q: DQuat, t: f64) -> Result<DQuat, MathError> {
    Ok(Segment::euclidean(p, q)?.eval(t))
}

#[cfg(test)]
// The standard library's functions are the independent reference here.
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;
    use glam::DVec3;
    use proptest::prelude::*;

    #[test]
    fn negating_flips_the_sign_and_nothing_else() {
        for x in [0.5, 0.0, -0.0, f64::MIN_POSITIVE / 4.0, -1.0, f64::INFINITY] {
            assert_eq!(negate_if(false, x).to_bits(), x.to_bits());
            assert_eq!(negate_if(true, x).to_bits(), (-x).to_bits());
        }
        let q = DQuat::from_xyzw(0.5, -0.0, -0.5, 0.75);
        let bits = |q: DQuat| q.to_array().map(f64::to_bits);
        assert_eq!(bits(negate_quat_if(false, q)), bits(q));
        assert_eq!(bits(negate_quat_if(true, q)), bits(-q));
    }

    fn axis_angle(axis: DVec3, deg: f64) -> DQuat {
        DQuat::from_axis_angle(axis.normalize(), deg.to_radians())
    }

    /// `a (a⁻¹ b)^t` through the axis–angle form: an independent route.
    fn slerp_by_power(a: DQuat, b: DQuat, t: f64) -> DQuat {
        let b = if a.dot(b) < 0.0 { -b } else { b };
        let r = a.conjugate() * b;
        let (axis, angle) = r.to_axis_angle();
        a * DQuat::from_axis_angle(axis, angle * t)
    }

    fn same_rotation(a: DQuat, b: DQuat, tol: f64) -> bool {
        angle_between(a, b) <= tol
    }

    fn unit_quat() -> impl Strategy<Value = DQuat> {
        (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0).prop_filter_map("non-degenerate", |(x, y, z, w)| {
            let q = DQuat::from_xyzw(x, y, z, w);
            (q.length() > 0.1).then(|| q.normalize())
        })
    }

    #[test]
    fn endpoints_are_the_keys() {
        let p = axis_angle(DVec3::new(1.0, 2.0, 3.0), 40.0);
        let q = axis_angle(DVec3::new(-1.0, 0.5, 2.0), 130.0);
        let s = Segment::euclidean(p, q).unwrap();
        assert_eq!(s.eval(0.0), p);
        assert_eq!(s.eval(1.0), q);
    }

    #[test]
    fn euclidean_points_are_unit_within_4_ulps_without_renormalising() {
        // Rotations from 1e−9 rad to 180° (and within 1e−9 of it), on random
        // axes from random keys, both signs: the combination is left as it
        // is, and must be what dividing it by its length would give.
        let mut uniform = crate::math::uniform_stream(0x9e37_79b9_7f4a_7c15);
        let direction = |uniform: &mut dyn FnMut() -> f64| {
            DVec3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5).normalize()
        };
        let pi = std::f64::consts::PI;
        let angles = (0..=900)
            .map(|i| 1e-9 * (pi / 1e-9).powf(i as f64 / 900.0))
            .chain((1..=9).map(|k| pi - 10f64.powi(-k)));
        let ulps = |x: f64| x / f64::EPSILON;
        let (mut worst_length, mut worst_component) = (0.0f64, 0.0f64);
        for angle in angles {
            for i in 0..64 {
                let p = DQuat::from_axis_angle(direction(&mut uniform), 6.0 * uniform()).normalize();
                let q = (p * DQuat::from_axis_angle(direction(&mut uniform), angle)).normalize();
                let q = if i % 2 == 0 { q } else { -q };
                let x = Segment::euclidean(p, q).unwrap().eval(uniform());
                let length = x.length();
                worst_length = worst_length.max(ulps((length - 1.0).abs()));
                let unit = x / length;
                for (a, b) in x.to_array().into_iter().zip(unit.to_array()) {
                    worst_component = worst_component.max(ulps(((a - b) / b).abs()));
                }
            }
        }
        assert!(worst_length <= 4.0, "length {worst_length} ulps from 1");
        assert!(
            worst_component <= 4.0,
            "a component {worst_component} ulps from the unit point's"
        );
    }

    #[test]
    fn shortest_arc_negates_the_second_key() {
        let p = axis_angle(DVec3::Y, 10.0);
        let q = -axis_angle(DVec3::Y, 50.0);
        let mid = slerp(p, q, 0.5).unwrap();
        assert!(same_rotation(mid, axis_angle(DVec3::Y, 30.0), 1e-14));
        let s = Segment::euclidean(p, q).unwrap();
        assert_eq!(s.q, -q);
    }

    #[test]
    fn keys_180_degrees_apart_follow_the_stored_sign() {
        // AnimatedCube's case: rotations 180° apart have dot product 0.
        let p = DQuat::IDENTITY;
        let q = DQuat::from_xyzw(0.0, 1.0, 0.0, 0.0); // 180° about +y
        for &t in &[0.25, 0.5, 0.75] {
            let got = slerp(p, q, t).unwrap();
            let want = axis_angle(DVec3::Y, 180.0 * t);
            assert!(same_rotation(got, want, 1e-14), "t={t}");
        }
        let flipped = slerp(p, -q, 0.5).unwrap();
        assert!(same_rotation(flipped, axis_angle(DVec3::Y, -90.0), 1e-14));
    }

    #[test]
    fn nearly_identical_keys() {
        let p = axis_angle(DVec3::X, 20.0);
        let q = axis_angle(DVec3::X, 20.0 + 1e-7);
        for &t in &[0.0, 0.3, 0.5, 1.0] {
            let got = slerp(p, q, t).unwrap();
            let want = axis_angle(DVec3::X, 20.0 + 1e-7 * t);
            assert!((got - want).length() < 1e-15, "t={t}");
            assert!((got.length() - 1.0).abs() < 1e-15);
        }
        let s = Segment::euclidean(p, p).unwrap();
        assert!((s.eval(0.4) - p).length() < 1e-15);
    }

    /// The textbook formula in f64 with the library's own sin and atan2:
    /// `(sin((1 − t)Ω) p + sin(tΩ) q) / sin Ω`, normalised, along the
    /// shorter arc.
    fn textbook_slerp(p: DQuat, q: DQuat, t: f64) -> DQuat {
        let q = if p.dot(q) < 0.0 { -q } else { q };
        let omega = (p - q).length().atan2((p + q).length()) * 2.0;
        let x = p * ((1.0 - t) * omega).sin() + q * (t * omega).sin();
        x / x.length()
    }

    #[test]
    fn evaluation_is_within_a_few_ulps_of_the_textbook_formula() {
        // Rotations from 0.01° to just under 180° apart (Ω up to 90° on the
        // sphere, the widest Euclidean arc), plus the series side near 0:
        // every component within 1e−15, far below the float32 resolution
        // (6e−8) the file stores.
        let mut worst: f64 = 0.0;
        let golden = 0.618_033_988_749_895;
        for i in 0..20_000 {
            let u = (i as f64 * golden).fract();
            let degrees = match i % 4 {
                0 => 180.0 - 1e-6 * (1.0 + 1e3 * u),
                1 => 0.01 + 1.2 * u,
                _ => 180.0 * u,
            };
            let axis = DVec3::new((3.0 * u).sin(), (5.0 * u).cos(), 0.5 + u).normalize();
            let p = axis_angle(DVec3::new(u - 0.5, 1.0, 2.0 * u), 360.0 * (i as f64 * 0.37).fract());
            let q = p * DQuat::from_axis_angle(axis, degrees.to_radians());
            let segment = Segment::euclidean(p, q).unwrap();
            for k in 1..8 {
                let t = k as f64 / 8.0 + 0.01 * u;
                let (got, want) = (segment.eval(t), textbook_slerp(p, q, t));
                worst = worst.max(glam::DVec4::from(got - want).abs().max_element());
            }
        }
        assert!(worst <= 1e-15, "largest component error {worst:e}");
    }

    #[test]
    fn zero_and_nan_keys_are_errors() {
        let p = DQuat::IDENTITY;
        assert_eq!(
            Segment::euclidean(p, DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0)),
            Err(MathError::NotARotation)
        );
        assert_eq!(
            Segment::euclidean(DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 1.0), p),
            Err(MathError::NotARotation)
        );
    }

    #[test]
    fn angle_between_is_accurate_for_tiny_angles() {
        let a = axis_angle(DVec3::Z, 5.0);
        for &d in &[1e-2f64, 1e-4, 1e-6, 1e-8] {
            let b = a * DQuat::from_axis_angle(DVec3::Z, d);
            let got = angle_between(a, b);
            assert!(((got - d) / d).abs() < 1e-7, "d={d}: {got}");
            assert!(((angle_between(a, -b) - d) / d).abs() < 1e-7);
        }
    }

    proptest! {
        #[test]
        fn chord_and_angle_are_the_chord_and_angle_between_bit_for_bit(p in unit_quat(), q in unit_quat()) {
            for q in [q, -q] {
                let (chord, angle) = chord_and_angle(p, q);
                prop_assert_eq!(chord.to_bits(), (q - p).length().to_bits());
                prop_assert_eq!(angle.to_bits(), angle_between(p, q).to_bits());
                // The documented formula, with libm's atan2 itself.
                let q = align_sign(p, q);
                let want = 4.0 * libm::atan2((p - q).length(), (p + q).length());
                prop_assert_eq!(angle.to_bits(), want.to_bits());
            }
        }

        #[test]
        fn atan2_of_chords_is_atan2_bit_for_bit(x in 0.0f64..4.0, r in 0.0f64..=1.0, scale in -300i32..300) {
            // Every ratio up to 1, at every scale, and the cases atan2 tests
            // for: y = 0, x = 1, x = y, both 0.
            let x = x * 2f64.powi(scale);
            for (y, x) in [(r * x, x), (0.0, x), (r, 1.0), (x, x), (0.0, 0.0), (r * x, f64::NAN)] {
                prop_assert_eq!(atan2_of_chords(y, x).to_bits(), libm::atan2(y, x).to_bits(), "{} {}", y, x);
            }
        }

        #[test]
        fn chords_and_angles_are_chord_and_angle_bit_for_bit(
            first in unit_quat(),
            steps in proptest::collection::vec((unit_quat(), 0u8..6, 0.0f64..1.0), 0..200),
        ) {
            // Frames a step from the one before: of every size from none to
            // a half turn and past it, some of them negated (the far
            // representative), across several blocks.
            let mut frames = Vec::new();
            let mut q = first;
            for (axis, kind, u) in steps {
                let radians = match kind {
                    0 => 0.0,
                    1 => 1e-9 * u,
                    2 => 0.05 * u,
                    3 => std::f64::consts::PI * u,
                    _ => 2.0 * std::f64::consts::PI * u,
                };
                let axis = DVec3::new(axis.x, axis.y, axis.z + 1e-3).normalize();
                q = (q * DQuat::from_axis_angle(axis, radians)).normalize();
                frames.push(if kind == 5 { -q } else { q });
            }
            let (mut chords, mut angles) = (vec![f64::NAN; frames.len()], vec![f64::NAN; frames.len()]);
            chords_and_angles(first, &frames, &mut chords, &mut angles);
            let mut before = first;
            for (i, &q) in frames.iter().enumerate() {
                let (chord, angle) = chord_and_angle(before, q);
                prop_assert_eq!(chords[i].to_bits(), chord.to_bits(), "chord {}", i);
                prop_assert_eq!(angles[i].to_bits(), angle.to_bits(), "angle {}", i);
                before = q;
            }
        }

        #[test]
        fn atan_near_zero_is_libm_atan_bit_for_bit(m in 1.0f64..2.0, scale in -27i32..=-2, negative: bool) {
            // Every magnitude from 2⁻²⁷ to just under 0.4375, and the values
            // at and beside the range's ends.
            let x = negate_if(negative, (m * 2f64.powi(scale)).min(0.4375f64.next_down()));
            let edges = [2f64.powi(-27), 2f64.powi(-27).next_down(), 0.4375f64.next_down(), 0.4375];
            for x in std::iter::once(x).chain(edges.map(|e| negate_if(negative, e))) {
                let mut got = [f64::NAN];
                atan_near_zero(&[x], &mut got);
                let inside = 2f64.powi(-27) <= x.abs() && x.abs() < 0.4375;
                prop_assert_eq!(is_near_zero(x), inside, "{}", x);
                if inside {
                    prop_assert_eq!(got[0].to_bits(), libm::atan(x).to_bits(), "{}", x);
                }
            }
        }

        #[test]
        fn agrees_with_the_power_form(p in unit_quat(), q in unit_quat(), t in 0.0f64..=1.0) {
            prop_assume!(p.dot(q).abs() > 1e-3);
            let got = slerp(p, q, t).unwrap();
            let want = slerp_by_power(p, q, t);
            prop_assert!((got - want).length() < 1e-12, "{got:?} vs {want:?}");
        }

        #[test]
        fn unit_norm(p in unit_quat(), q in unit_quat(), t in 0.0f64..=1.0) {
            let got = slerp(p, q, t).unwrap();
            prop_assert!((got.length() - 1.0).abs() < 1e-15);
        }

        #[test]
        fn constant_angular_speed(p in unit_quat(), q in unit_quat(), t in 0.0f64..=1.0) {
            // The angle from p grows linearly: angle(p, γ(t)) = t · angle(p, q).
            let total = angle_between(p, q);
            let got = angle_between(p, slerp(p, q, t).unwrap());
            prop_assert!((got - t * total).abs() < 1e-12);
        }

        #[test]
        fn shortest_arc_never_exceeds_180_degrees(p in unit_quat(), q in unit_quat()) {
            let s = Segment::euclidean(p, q).unwrap();
            prop_assert!(s.c >= 0.0);
            prop_assert!(angle_between(p, q) <= std::f64::consts::PI + 1e-14);
        }

        #[test]
        fn subdivision_stable(p in unit_quat(), q in unit_quat(), s in 0.0f64..=1.0, t in 0.0f64..=1.0) {
            let mid = slerp(p, q, s).unwrap();
            let a = slerp(p, mid, t).unwrap();
            let b = slerp(p, q, s * t).unwrap();
            prop_assert!(same_rotation(a, b, 1e-12));
        }

        #[test]
        fn reversal(p in unit_quat(), q in unit_quat(), t in 0.0f64..=1.0) {
            let a = slerp(p, q, t).unwrap();
            let b = slerp(q, p, 1.0 - t).unwrap();
            prop_assert!(same_rotation(a, b, 1e-12));
        }
    }
}
