//! Rotation mathematics in f64: the slerp kernel, Euclidean slerp, split
//! quaternions and Minkowski slerp, and the mapping between glTF rotations
//! and split quaternions.
//!
//! Nothing here knows about tracks, files or glTF. Quaternions are
//! [`glam::DQuat`] (x, y, z, w).

pub mod kernel;
pub mod minkowski;
pub mod quat;
pub mod split;

pub use minkowski::{Axis, Hemisphere};
pub use quat::{Segment, align_sign, angle_between, chords_and_angles, negate_if, negate_quat_if, slerp};
pub use split::SplitQuat;

/// For tests: a fixed stream of numbers uniform in [0, 1) from `seed`
/// (nonzero), by xorshift64.
#[cfg(test)]
pub(crate) fn uniform_stream(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// For tests: `q` normalised until normalising leaves it as it is (`None`
/// if that takes more than a few rounds, or `q` cannot be normalised).
#[cfg(test)]
pub(crate) fn unit_fixed_point(q: glam::DQuat) -> Option<glam::DQuat> {
    let mut q = quat::normalize(q).ok()?;
    for _ in 0..8 {
        let next = quat::normalize(q).ok()?;
        if next == q {
            return Some(q);
        }
        q = next;
    }
    None
}

/// A pair of keys with no interpolating path, or a key that is not a rotation.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MathError {
    /// A key has a zero, non-finite or subnormal Euclidean length.
    #[error("quaternion has zero or non-finite length")]
    NotARotation,
    /// A key is on (or within tolerance of) the light cone, `N ≈ 0`.
    #[error("key on the light cone (N = {norm:.3e})")]
    LightlikeKey {
        /// The key's split norm N.
        norm: f64,
    },
    /// The keys lie on opposite sheets, `N0·N1 < 0`.
    #[error("keys on opposite sides of the light cone (N0 = {n0:+.4}, N1 = {n1:+.4})")]
    MixedSign {
        /// N of the first key.
        n0: f64,
        /// N of the second key.
        n1: f64,
    },
    /// `c = Re(p⁻¹q) ≤ −1`: `(p⁻¹q)^t` has no real value.
    #[error("no real logarithm: c = Re(p⁻¹q) = {c:.6} ≤ −1")]
    NoGeodesic {
        /// The cosine of the pair.
        c: f64,
    },
    /// The split quaternion has no real logarithm (or no unique one).
    #[error("no real logarithm")]
    NoLogarithm,
}
