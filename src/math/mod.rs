//! Rotation mathematics in f64: the slerp kernel and Euclidean slerp.
//!
//! Nothing here knows about tracks, files or glTF. Quaternions are
//! [`glam::DQuat`] (x, y, z, w).

pub mod kernel;
pub mod quat;

pub use quat::{Segment, align_sign, angle_between, slerp};

/// A pair of keys with no interpolating path, or a key that is not a rotation.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MathError {
    /// A key has a zero, non-finite or subnormal Euclidean length.
    #[error("quaternion has zero or non-finite length")]
    NotARotation,
    /// The keys' cosine is at or below −1 (plus tolerance): no arc joins them.
    #[error("keys are antipodal on the interpolation sphere (c = {c}); no arc joins them")]
    NoGeodesic {
        /// The cosine of the pair.
        c: f64,
    },
}
