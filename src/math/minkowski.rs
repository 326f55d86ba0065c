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
use super::split::{MinkowskiSegment, SplitHemisphere, SplitQuat};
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

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Axis::X => "x",
            Axis::Y => "y",
            Axis::Z => "z",
        }
    }
}

impl std::fmt::Display for Axis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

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

/// [`Segment::minkowski`] with the segment's norms and hemisphere outcome.
pub fn minkowski_info(h0: DQuat, h1: DQuat, axis: Axis, hemisphere: Hemisphere) -> Result<MinkowskiInfo, MathError> {
    let h0 = normalize(h0)?;
    let h1 = normalize(h1)?;
    let euclid = align_sign(h0, h1);
    let (start, split_hemisphere) = match hemisphere {
        Hemisphere::Euclidean => (euclid, SplitHemisphere::None),
        Hemisphere::Lorentz => (h1, SplitHemisphere::Lorentz),
    };
    let seg = MinkowskiSegment::new(to_split(h0, axis), to_split(start, axis), split_hemisphere)?;
    let q = if seg.flipped { -start } else { start };
    let (n0, n1) = (split_norm(h0, axis), split_norm(q, axis));
    let segment = Segment {
        p: h0,
        q,
        c: seg.c,
        s0: 1.0 / n0.abs().sqrt(),
        s1: 1.0 / n1.abs().sqrt(),
    };
    Ok(MinkowskiInfo {
        segment,
        n0,
        n1,
        long_way: q.dot(euclid) < 0.0,
    })
}

/// The Euclidean angle ψ(t) from `h0` along a Minkowski segment, by the
/// timing law `ψ = atan2(β sin Ω, α + β cos Ω)`; for tests and reports.
pub fn arc_angle(segment: &Segment, t: f64) -> f64 {
    let (a, b) = kernel::weights(t, segment.c);
    let (alpha, beta) = (a * segment.s0, b * segment.s1);
    let cos = segment.p.dot(segment.q).clamp(-1.0, 1.0);
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    (beta * sin).atan2(alpha + beta * cos)
}
