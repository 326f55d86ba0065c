//! Split quaternions and Minkowski slerp.
//!
//! A split quaternion is `q = a0 + a1 i + a2 j + a3 k` with
//! `i² = −1`, `j² = k² = +1`, `ij = −ji = k`, `jk = −kj = −i`,
//! `ki = −ik = j` (so `ijk = +1`). The algebra is associative, not
//! commutative, and isomorphic to 2×2 real matrices ([`SplitQuat::matrix`]),
//! under which the norm `N(q) = q q̄ = a0² + a1² − a2² − a3²` is the
//! determinant. N is indefinite, of signature (2, 2):
//!
//! - `N > 0`: timelike, `N < 0`: spacelike, `N = 0`: lightlike (no inverse);
//! - the vector part `V = a1 i + a2 j + a3 k` carries the Lorentzian metric
//!   `g(U, V) = −u1 v1 + u2 v2 + u3 v3`: timelike if `g < 0` (as `i`),
//!   spacelike if `g > 0` (as `j`, `k`), null if `g = 0`.
//!
//! Minkowski slerp ([`MinkowskiSegment`]) interpolates on the Lorentzian
//! unit sphere `N = ±1`: `slerp(p, q; t) = p (p⁻¹ q)^t`, computed in the
//! closed form `a(t) p + b(t) q` with the kernel of [`super::kernel`] at
//! `c = Re(p⁻¹ q) = B(p, q)/N(p)`. Depending on `c` the path is an arc of an
//! ellipse (−1 < c < 1), a line (c = 1) or a hyperbola branch (c > 1); for
//! `c ≤ −1`, for keys on opposite sheets and for lightlike keys no path
//! exists and a [`MathError`] says which. This follows Ghadami, Rahebi and
//! Yayli, "Linear interpolation in Minkowski space" (2012), with the
//! corrections of the project's specification: the paper's formula (16) is
//! only the hyperbolic case, and its sign conventions hold only for `N = +1`.

use std::ops::{Add, Mul, Neg, Sub};

use super::MathError;
use super::kernel;

/// Keys with `|N|/|x|²` at or below this are on the light cone.
pub const TOL_NULL: f64 = 1e-6;

/// Pairs with `c ≤ −1 + TOL_ANTI` have no path (or an ill-conditioned one).
pub const TOL_ANTI: f64 = 1e-6;

/// Below this |λ| (λ = V², pure parts) exp uses its power series.
const EXP_SERIES: f64 = 1e-2;

/// A split quaternion `a0 + a1 i + a2 j + a3 k`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SplitQuat {
    /// Real part.
    pub a0: f64,
    /// Coefficient of `i` (i² = −1).
    pub a1: f64,
    /// Coefficient of `j` (j² = +1).
    pub a2: f64,
    /// Coefficient of `k` (k² = +1).
    pub a3: f64,
}

/// Causal character of a split quaternion, by the sign of its norm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causal {
    /// N > 0.
    Timelike,
    /// N < 0.
    Spacelike,
    /// N = 0.
    Lightlike,
}

/// Causal character of a vector part, by the sign of `g(V, V)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VectorKind {
    /// g(V, V) < 0, like `i`.
    Timelike,
    /// g(V, V) > 0, like `j` and `k`.
    Spacelike,
    /// g(V, V) = 0 with V ≠ 0.
    Null,
    /// V = 0.
    Zero,
}

/// The polar forms of Lemma 14 of the paper, corrected and completed.
/// `n = √|N|`; `eps` is a unit vector part (a pure split quaternion).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Polar {
    /// N < 0: `q = n (sinh φ + ε cosh φ)`, `g(ε, ε) = +1`.
    Spacelike {
        /// √|N|.
        n: f64,
        /// φ = asinh(a0/n).
        phi: f64,
        /// Spacelike unit vector part.
        eps: SplitQuat,
    },
    /// N > 0, spacelike vector part (|a0| > n):
    /// `q = s n (cosh φ + ε sinh φ)` with the sign `s` the paper omits.
    Hyperbolic {
        /// sign(a0), ±1.
        s: f64,
        /// √N.
        n: f64,
        /// φ > 0, cosh φ = |a0|/n.
        phi: f64,
        /// Spacelike unit vector part.
        eps: SplitQuat,
    },
    /// N > 0, timelike vector part (|a0| < n): `q = n (cos φ + ε sin φ)`.
    Elliptic {
        /// √N.
        n: f64,
        /// φ ∈ (0, π), cos φ = a0/n.
        phi: f64,
        /// Timelike unit vector part, g(ε, ε) = −1.
        eps: SplitQuat,
    },
    /// N > 0, null vector part, missing from Lemma 14: `q = a0 (1 + V/a0)`,
    /// `a0 = ±n`; for `a0 > 0` this is `a0 exp(V/a0)`. No angle.
    Null {
        /// The real part.
        a0: f64,
        /// The null vector part.
        v: SplitQuat,
    },
    /// V = 0.
    Real(f64),
    /// N = 0 with V ≠ 0: no polar form.
    Lightlike,
}

/// What the Lorentz map `v ↦ q v q⁻¹` on pure split quaternions is
/// (Theorems 15 and 16 of the paper, plus the spacelike case they omit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LorentzMap {
    /// q is real: the identity.
    Identity,
    /// Timelike q, timelike vector part: rotation by `angle = 2φ` in the
    /// spacelike plane g-orthogonal to the fixed `axis`.
    Rotation {
        /// Rotation angle in radians, in (0, 2π).
        angle: f64,
        /// The fixed timelike unit vector ε.
        axis: SplitQuat,
    },
    /// Timelike q, spacelike vector part: a boost of `rapidity = 2φ` in the
    /// Lorentzian plane g-orthogonal to the fixed `axis`.
    Boost {
        /// Rapidity, > 0.
        rapidity: f64,
        /// The fixed spacelike unit vector ε.
        axis: SplitQuat,
    },
    /// Timelike q, null vector part: a null rotation fixing `axis`.
    NullRotation {
        /// The fixed null vector.
        axis: SplitQuat,
    },
    /// Spacelike q = ε(cosh φ + ε sinh φ): the half-turn `R_ε` after a boost
    /// of rapidity 2φ; reverses time orientation.
    TimeReversing {
        /// Rapidity of the boost, ≥ 0.
        rapidity: f64,
        /// The fixed spacelike unit vector ε.
        axis: SplitQuat,
    },
}

impl SplitQuat {
    /// 1.
    pub const ONE: SplitQuat = SplitQuat::new(1.0, 0.0, 0.0, 0.0);
    /// i, with i² = −1.
    pub const I: SplitQuat = SplitQuat::new(0.0, 1.0, 0.0, 0.0);
    /// j, with j² = +1.
    pub const J: SplitQuat = SplitQuat::new(0.0, 0.0, 1.0, 0.0);
    /// k = ij, with k² = +1.
    pub const K: SplitQuat = SplitQuat::new(0.0, 0.0, 0.0, 1.0);

    /// `a0 + a1 i + a2 j + a3 k`.
    pub const fn new(a0: f64, a1: f64, a2: f64, a3: f64) -> SplitQuat {
        SplitQuat { a0, a1, a2, a3 }
    }

    /// From `[a0, a1, a2, a3]` (split order).
    pub const fn from_array(a: [f64; 4]) -> SplitQuat {
        SplitQuat::new(a[0], a[1], a[2], a[3])
    }

    /// `[a0, a1, a2, a3]`.
    pub const fn to_array(self) -> [f64; 4] {
        [self.a0, self.a1, self.a2, self.a3]
    }

    /// The vector part `a1 i + a2 j + a3 k`.
    pub fn vector(self) -> SplitQuat {
        SplitQuat::new(0.0, self.a1, self.a2, self.a3)
    }

    /// The conjugate `a0 − a1 i − a2 j − a3 k`; `conj(qp) = p̄ q̄`.
    pub fn conj(self) -> SplitQuat {
        SplitQuat::new(self.a0, -self.a1, -self.a2, -self.a3)
    }

    /// The norm `N = q q̄ = a0² + a1² − a2² − a3²` (may be negative).
    /// Multiplicative: `N(qp) = N(q) N(p)`.
    pub fn norm(self) -> f64 {
        self.a0 * self.a0 + self.a1 * self.a1 - self.a2 * self.a2 - self.a3 * self.a3
    }

    /// The bilinear form `B(p, q) = Re(p̄ q) = p0q0 + p1q1 − p2q2 − p3q3`,
    /// the polarisation of N.
    pub fn bilinear(self, q: SplitQuat) -> f64 {
        self.a0 * q.a0 + self.a1 * q.a1 - self.a2 * q.a2 - self.a3 * q.a3
    }

    /// The metric on vector parts, `g(U, V) = −u1v1 + u2v2 + u3v3`.
    /// For a pure V, `V² = g(V, V)`.
    pub fn metric(self, v: SplitQuat) -> f64 {
        -self.a1 * v.a1 + self.a2 * v.a2 + self.a3 * v.a3
    }

    /// The Euclidean length of the four components.
    pub fn euclidean_length(self) -> f64 {
        (self.a0 * self.a0 + self.a1 * self.a1 + self.a2 * self.a2 + self.a3 * self.a3).sqrt()
    }

    /// Whether every component is finite.
    pub fn is_finite(self) -> bool {
        self.to_array().iter().all(|c| c.is_finite())
    }

    /// The inverse `q̄/N`. Fails with [`MathError::LightlikeKey`] when
    /// `N = 0` exactly (no inverse exists); near the light cone the result
    /// is large and ill-conditioned.
    pub fn inverse(self) -> Result<SplitQuat, MathError> {
        let n = self.norm();
        if n == 0.0 || !n.is_finite() {
            return Err(MathError::LightlikeKey { norm: n });
        }
        Ok(self.conj() * (1.0 / n))
    }

    /// Causal character by the exact sign of N.
    pub fn causal(self) -> Causal {
        let n = self.norm();
        if n > 0.0 {
            Causal::Timelike
        } else if n < 0.0 {
            Causal::Spacelike
        } else {
            Causal::Lightlike
        }
    }

    /// Causal character of the vector part, by the exact sign of g(V, V).
    pub fn vector_kind(self) -> VectorKind {
        let v = self.vector();
        if v == SplitQuat::default() {
            return VectorKind::Zero;
        }
        let g = v.metric(v);
        if g < 0.0 {
            VectorKind::Timelike
        } else if g > 0.0 {
            VectorKind::Spacelike
        } else {
            VectorKind::Null
        }
    }

    /// The polar form (Lemma 14, with the sign the paper omits for timelike
    /// q with a spacelike vector part and `a0 < 0`, and the null and
    /// lightlike cases it leaves out).
    pub fn polar(self) -> Polar {
        let n2 = self.norm();
        let v = self.vector();
        if v == SplitQuat::default() {
            return Polar::Real(self.a0);
        }
        if n2 == 0.0 {
            return Polar::Lightlike;
        }
        let n = n2.abs().sqrt();
        let g = v.metric(v);
        if n2 < 0.0 {
            let phi = libm::asinh(self.a0 / n);
            return Polar::Spacelike {
                n,
                phi,
                eps: v * (1.0 / (n * libm::cosh(phi))),
            };
        }
        match self.vector_kind() {
            VectorKind::Spacelike => {
                // cosh φ = |a0|/n and sinh φ = √g/n, since g = a0² − N.
                let s = self.a0.signum();
                let sg = g.sqrt();
                Polar::Hyperbolic {
                    s,
                    n,
                    phi: libm::asinh(sg / n),
                    eps: v * (s / sg),
                }
            }
            VectorKind::Timelike => {
                let sv = (-g).sqrt();
                Polar::Elliptic {
                    n,
                    phi: libm::atan2(sv, self.a0),
                    eps: v * (1.0 / sv),
                }
            }
            _ => Polar::Null { a0: self.a0, v },
        }
    }

    /// The exponential. For a pure V with λ = V² = g(V, V),
    /// `exp V = C(λ) + S(λ) V` with `C = cosh √λ`, `S = sinh √λ/√λ` for
    /// λ > 0, `cos`/`sin` for λ < 0, and `1 + V` for λ = 0; then
    /// `exp(a0 + V) = e^{a0} exp V`. Always `N(exp q) = e^{2 a0} > 0`.
    pub fn exp(self) -> SplitQuat {
        let v = self.vector();
        let lambda = v.metric(v);
        let (c, s) = if lambda.abs() < EXP_SERIES {
            // Σ λᵏ/(2k)!, Σ λᵏ/(2k+1)!: 10 terms reach f64 precision here.
            let (mut c, mut s, mut tc, mut ts) = (1.0, 1.0, 1.0, 1.0);
            for k in 1..10 {
                let k = k as f64;
                tc *= lambda / ((2.0 * k - 1.0) * (2.0 * k));
                ts *= lambda / ((2.0 * k) * (2.0 * k + 1.0));
                c += tc;
                s += ts;
            }
            (c, s)
        } else if lambda > 0.0 {
            let r = lambda.sqrt();
            (libm::cosh(r), libm::sinh(r) / r)
        } else {
            let r = (-lambda).sqrt();
            (libm::cos(r), libm::sin(r) / r)
        };
        let e = libm::exp(self.a0);
        SplitQuat::new(e * c, e * s * v.a1, e * s * v.a2, e * s * v.a3)
    }

    /// The principal logarithm, `ln √N + f(c) V/√N` with `c = a0/√N` and
    /// `f(c) = acos c/√(1 − c²)` (c < 1), `acosh c/√(c² − 1)` (c > 1),
    /// 1 at c = 1, computed without 0/0 near c = 1.
    ///
    /// A real logarithm exists iff `N > 0` and `c > −1`, or `q` is a
    /// negative real (then there are infinitely many; none is returned).
    /// Fails with [`MathError::NoLogarithm`] otherwise.
    pub fn log(self) -> Result<SplitQuat, MathError> {
        let n2 = self.norm();
        if n2 <= 0.0 || !n2.is_finite() {
            return Err(MathError::NoLogarithm);
        }
        let n = n2.sqrt();
        let c = self.a0 / n;
        if c <= -1.0 {
            return Err(MathError::NoLogarithm);
        }
        let f = log_factor(c);
        let v = self.vector() * (f / n);
        Ok(SplitQuat::new(libm::log(n), v.a1, v.a2, v.a3))
    }

    /// `q^t = exp(t log q)`, on the domain of [`SplitQuat::log`].
    pub fn powf(self, t: f64) -> Result<SplitQuat, MathError> {
        Ok((self.log()? * t).exp())
    }

    /// The 2×2 real matrix `[[a0 + a2, a1 − a3], [−a1 − a3, a0 − a2]]`; an
    /// algebra isomorphism with `det M(q) = N(q)`, `tr M(q) = 2 a0`.
    pub fn matrix(self) -> [[f64; 2]; 2] {
        [
            [self.a0 + self.a2, self.a1 - self.a3],
            [-self.a1 - self.a3, self.a0 - self.a2],
        ]
    }

    /// The inverse of [`SplitQuat::matrix`].
    pub fn from_matrix(m: [[f64; 2]; 2]) -> SplitQuat {
        SplitQuat::new(
            (m[0][0] + m[1][1]) / 2.0,
            (m[0][1] - m[1][0]) / 2.0,
            (m[0][0] - m[1][1]) / 2.0,
            -(m[0][1] + m[1][0]) / 2.0,
        )
    }

    /// The Lorentz map `v ↦ q v q⁻¹` applied to the vector part of `v`.
    /// It preserves `g(v, v)`; `R_q = R_{−q}`. Fails for lightlike q.
    pub fn rotate(self, v: SplitQuat) -> Result<SplitQuat, MathError> {
        Ok((self * v.vector() * self.inverse()?).vector())
    }

    /// What kind of Lorentz map `R_q` is, with its angle or rapidity
    /// (Theorems 15 and 16: the angle is 2φ). Fails for lightlike q.
    pub fn lorentz_map(self) -> Result<LorentzMap, MathError> {
        Ok(match self.polar() {
            Polar::Lightlike => return Err(MathError::LightlikeKey { norm: self.norm() }),
            Polar::Real(_) => LorentzMap::Identity,
            Polar::Elliptic { phi, eps, .. } => LorentzMap::Rotation {
                angle: 2.0 * phi,
                axis: eps,
            },
            Polar::Hyperbolic { phi, eps, .. } => LorentzMap::Boost {
                rapidity: 2.0 * phi,
                axis: eps,
            },
            Polar::Null { v, .. } => LorentzMap::NullRotation { axis: v },
            Polar::Spacelike { phi, eps, .. } => LorentzMap::TimeReversing {
                rapidity: 2.0 * phi.abs(),
                axis: eps,
            },
        })
    }
}

/// `f(c)` of the logarithm: `₂F₁(1, 1; 3/2; (1 − c)/2)`, analytic on
/// (−1, ∞); a series near c = 1, closed forms elsewhere.
fn log_factor(c: f64) -> f64 {
    let s = 1.0 - c;
    if s.abs() < 1e-2 {
        let z = 0.5 * s;
        let (mut term, mut sum) = (1.0, 1.0);
        for k in 0..14 {
            let k = k as f64;
            term *= (k + 1.0) / (k + 1.5) * z;
            sum += term;
        }
        sum
    } else if c < 1.0 {
        let sin = (s * (1.0 + c)).sqrt();
        libm::atan2(sin, c) / sin
    } else {
        let cm1 = c - 1.0;
        let sinh = (cm1 * (c + 1.0)).sqrt();
        let acosh = if c > 1e8 {
            libm::log(c) + std::f64::consts::LN_2
        } else {
            libm::log1p(cm1 + sinh)
        };
        acosh / sinh
    }
}

impl Mul for SplitQuat {
    type Output = SplitQuat;
    fn mul(self, b: SplitQuat) -> SplitQuat {
        let a = self;
        SplitQuat::new(
            a.a0 * b.a0 - a.a1 * b.a1 + a.a2 * b.a2 + a.a3 * b.a3,
            a.a0 * b.a1 + a.a1 * b.a0 + a.a3 * b.a2 - a.a2 * b.a3,
            a.a0 * b.a2 + a.a2 * b.a0 + a.a3 * b.a1 - a.a1 * b.a3,
            a.a0 * b.a3 + a.a3 * b.a0 + a.a1 * b.a2 - a.a2 * b.a1,
        )
    }
}

impl Mul<f64> for SplitQuat {
    type Output = SplitQuat;
    fn mul(self, s: f64) -> SplitQuat {
        SplitQuat::new(self.a0 * s, self.a1 * s, self.a2 * s, self.a3 * s)
    }
}

impl Add for SplitQuat {
    type Output = SplitQuat;
    fn add(self, b: SplitQuat) -> SplitQuat {
        SplitQuat::new(self.a0 + b.a0, self.a1 + b.a1, self.a2 + b.a2, self.a3 + b.a3)
    }
}

impl Sub for SplitQuat {
    type Output = SplitQuat;
    fn sub(self, b: SplitQuat) -> SplitQuat {
        SplitQuat::new(self.a0 - b.a0, self.a1 - b.a1, self.a2 - b.a2, self.a3 - b.a3)
    }
}

impl Neg for SplitQuat {
    type Output = SplitQuat;
    fn neg(self) -> SplitQuat {
        self * -1.0
    }
}

/// Which representative of the second key a Minkowski segment uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SplitHemisphere {
    /// Never flip.
    #[default]
    None,
    /// The paper's rule, made correct for both sheets: replace q by −q iff
    /// `c < 0`. Always defined for keys on one sheet.
    Lorentz,
}

/// A Minkowski slerp segment between two keys on one sheet of `|N| = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinkowskiSegment {
    /// First key rescaled to `|N| = 1`.
    pub p: SplitQuat,
    /// Second key rescaled to `|N| = 1`, possibly negated.
    pub q: SplitQuat,
    /// `c = Re(p⁻¹ q) = B(p, q)/N(p)` after any flip.
    pub c: f64,
    /// The sheet, `N(p) = N(q) = sigma = ±1`.
    pub sigma: f64,
    /// Whether `q` is the negated second key.
    pub flipped: bool,
    kernel: kernel::Kernel,
}

impl MinkowskiSegment {
    /// Rescales both keys to `|N| = 1` and checks a path exists.
    ///
    /// Fails with [`MathError::LightlikeKey`] when a key has
    /// `|N|/|x|²_E ≤ TOL_NULL` (or is not finite), [`MathError::MixedSign`]
    /// when the keys lie on opposite sheets (`N0·N1 < 0`: every curve
    /// between them crosses the light cone), and [`MathError::NoGeodesic`]
    /// when `c ≤ −1 + TOL_ANTI` for the chosen representative (p⁻¹q has no
    /// real logarithm; `SplitHemisphere::Lorentz` never fails this way).
    pub fn new(p: SplitQuat, q: SplitQuat, hemisphere: SplitHemisphere) -> Result<MinkowskiSegment, MathError> {
        let Rescaled {
            p,
            q,
            c,
            sigma,
            flipped,
            ..
        } = rescale_pair(p, q, hemisphere)?;
        Ok(MinkowskiSegment {
            p,
            q,
            c,
            sigma,
            flipped,
            kernel: kernel::Kernel::new(c),
        })
    }

    /// The weights `(a(t), b(t)) = (b(1 − t; c), b(t; c))`, both ≥ 0.
    pub fn weights(&self, t: f64) -> (f64, f64) {
        self.kernel.weights(t)
    }

    /// `p (p⁻¹ q)^t = a(t) p + b(t) q`, on the sheet `N = sigma`; the keys
    /// exactly at `t = 0` and `t = 1`.
    pub fn eval(&self, t: f64) -> SplitQuat {
        if t == 0.0 {
            return self.p;
        }
        if t == 1.0 {
            return self.q;
        }
        let (a, b) = self.weights(t);
        self.p * a + self.q * b
    }
}

/// A pair of keys rescaled to |N| = 1 by [`rescale_pair`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rescaled {
    /// The first key, |N| = 1.
    pub p: SplitQuat,
    /// The second key's representative, |N| = 1.
    pub q: SplitQuat,
    /// `σ B(p, q)`.
    pub c: f64,
    /// The sheet: the sign of N.
    pub sigma: f64,
    /// Whether `q` is the negated second key.
    pub flipped: bool,
    /// N of the keys as given.
    pub n0: f64,
    /// N of the second key as given.
    pub n1: f64,
}

/// The checks and rescaling of [`MinkowskiSegment::new`], without preparing
/// the kernel.
pub(crate) fn rescale_pair(p: SplitQuat, q: SplitQuat, hemisphere: SplitHemisphere) -> Result<Rescaled, MathError> {
    let (n0, n1) = (checked_norm(p)?, checked_norm(q)?);
    if n0 * n1 < 0.0 {
        return Err(MathError::MixedSign { n0, n1 });
    }
    let sigma = n0.signum();
    let p = p * (1.0 / n0.abs().sqrt());
    let mut q = q * (1.0 / n1.abs().sqrt());
    let mut c = sigma * p.bilinear(q);
    let mut flipped = false;
    if hemisphere == SplitHemisphere::Lorentz && c < 0.0 {
        q = -q;
        c = -c;
        flipped = true;
    }
    if c <= -1.0 + TOL_ANTI {
        return Err(MathError::NoGeodesic { c });
    }
    Ok(Rescaled {
        p,
        q,
        c,
        sigma,
        flipped,
        n0,
        n1,
    })
}

/// N of a key, rejecting near-null and non-finite keys (|N|/|x|² ≤ TOL_NULL).
pub(crate) fn checked_norm(x: SplitQuat) -> Result<f64, MathError> {
    let n = x.norm();
    let e2 = x.euclidean_length().powi(2);
    if !x.is_finite() || e2 == 0.0 || n.abs() <= TOL_NULL * e2 {
        return Err(MathError::LightlikeKey { norm: n });
    }
    Ok(n)
}

/// Minkowski slerp `p (p⁻¹ q)^t` between keys on one sheet (see
/// [`MinkowskiSegment::new`] for the failure cases).
pub fn slerp(p: SplitQuat, q: SplitQuat, t: f64, hemisphere: SplitHemisphere) -> Result<SplitQuat, MathError> {
    Ok(MinkowskiSegment::new(p, q, hemisphere)?.eval(t))
}

#[cfg(test)]
// The standard library's functions are the independent reference here.
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const E: [SplitQuat; 4] = [SplitQuat::ONE, SplitQuat::I, SplitQuat::J, SplitQuat::K];

    fn close(a: SplitQuat, b: SplitQuat, tol: f64) -> bool {
        (a - b).euclidean_length() <= tol * (1.0 + a.euclidean_length().max(b.euclidean_length()))
    }

    fn sq() -> impl Strategy<Value = SplitQuat> {
        (-2.0f64..2.0, -2.0f64..2.0, -2.0f64..2.0, -2.0f64..2.0).prop_map(|(a, b, c, d)| SplitQuat::new(a, b, c, d))
    }

    /// Random split quaternions with |N| = 1 on sheet `sigma`, not too far out.
    fn unit(sigma: f64) -> impl Strategy<Value = SplitQuat> {
        sq().prop_filter_map("norm", move |q| {
            let q = if sigma < 0.0 { q * SplitQuat::J } else { q };
            let n = q.norm();
            (n * sigma > 0.05 && q.euclidean_length() < 6.0).then(|| q * (1.0 / n.abs().sqrt()))
        })
    }

    /// A pair on one sheet with a path (c > −1 + margin), either sheet.
    fn pair() -> impl Strategy<Value = (SplitQuat, SplitQuat)> {
        prop_oneof![(unit(1.0), unit(1.0)), (unit(-1.0), unit(-1.0))]
            .prop_filter("has a path", |(p, q)| p.bilinear(*q) / p.norm() > -0.95)
    }

    #[test]
    fn multiplication_table() {
        use SplitQuat as Q;
        let (one, i, j, k) = (Q::ONE, Q::I, Q::J, Q::K);
        assert_eq!(i * i, -one);
        assert_eq!(j * j, one);
        assert_eq!(k * k, one);
        assert_eq!(i * j, k);
        assert_eq!(j * i, -k);
        assert_eq!(j * k, -i);
        assert_eq!(k * j, i);
        assert_eq!(k * i, j);
        assert_eq!(i * k, -j);
        assert_eq!(i * j * k, one);
        for e in E {
            assert_eq!(one * e, e);
            assert_eq!(e * one, e);
        }
    }

    #[test]
    fn matrix_images_of_the_basis() {
        assert_eq!(SplitQuat::ONE.matrix(), [[1.0, 0.0], [0.0, 1.0]]);
        assert_eq!(SplitQuat::I.matrix(), [[0.0, 1.0], [-1.0, 0.0]]);
        assert_eq!(SplitQuat::J.matrix(), [[1.0, 0.0], [0.0, -1.0]]);
        assert_eq!(SplitQuat::K.matrix(), [[0.0, -1.0], [-1.0, 0.0]]);
    }

    #[test]
    fn classification() {
        assert_eq!(SplitQuat::ONE.causal(), Causal::Timelike);
        assert_eq!(SplitQuat::J.causal(), Causal::Spacelike);
        assert_eq!(SplitQuat::new(1.0, 0.0, 1.0, 0.0).causal(), Causal::Lightlike);
        assert_eq!(SplitQuat::I.vector_kind(), VectorKind::Timelike);
        assert_eq!(SplitQuat::K.vector_kind(), VectorKind::Spacelike);
        assert_eq!(SplitQuat::new(3.0, 1.0, 1.0, 0.0).vector_kind(), VectorKind::Null);
        assert_eq!(SplitQuat::new(3.0, 0.0, 0.0, 0.0).vector_kind(), VectorKind::Zero);
    }

    #[test]
    fn polar_forms_reconstruct_including_the_cases_lemma_14_misses() {
        // −2 + j: timelike with a spacelike vector part and a0 < 0 needs s = −1.
        let q = SplitQuat::new(-2.0, 0.0, 1.0, 0.0);
        let Polar::Hyperbolic { s, n, phi, eps } = q.polar() else {
            panic!("{:?}", q.polar())
        };
        assert_eq!(s, -1.0);
        assert!((n - 3f64.sqrt()).abs() < 1e-15 && (phi.cosh() - 2.0 / 3f64.sqrt()).abs() < 1e-15);
        assert!(close(
            (SplitQuat::ONE * phi.cosh() + eps * phi.sinh()) * (s * n),
            q,
            1e-15
        ));
        assert!(close(eps, -SplitQuat::J, 1e-15));
        // 1 + i + j = exp(i + j): timelike with a null vector part.
        let q = SplitQuat::new(1.0, 1.0, 1.0, 0.0);
        assert!(matches!(q.polar(), Polar::Null { a0, .. } if a0 == 1.0));
        assert!(close(SplitQuat::new(0.0, 1.0, 1.0, 0.0).exp(), q, 1e-15));
        assert_eq!(SplitQuat::new(1.0, 0.0, 1.0, 0.0).polar(), Polar::Lightlike);
        assert_eq!(SplitQuat::new(-4.0, 0.0, 0.0, 0.0).polar(), Polar::Real(-4.0));
    }

    #[test]
    fn logarithm_domain() {
        // Spacelike elements have no logarithm; nor do Re < −1 and −1 + null V.
        assert_eq!(SplitQuat::J.log(), Err(MathError::NoLogarithm));
        let beyond = SplitQuat::new(-2.0, 0.0, 3f64.sqrt(), 0.0); // N = 1, c = −2
        assert_eq!(beyond.log(), Err(MathError::NoLogarithm));
        let minus_one_null = SplitQuat::new(-1.0, 0.5, 0.5, 0.0); // N = 1, c = −1
        assert_eq!(minus_one_null.log(), Err(MathError::NoLogarithm));
        // exp(πε) = −1 for a timelike unit ε: logarithms of −1 exist but are not unique.
        assert!(close(
            (SplitQuat::I * std::f64::consts::PI).exp(),
            -SplitQuat::ONE,
            1e-15
        ));
        assert_eq!((-SplitQuat::ONE).log(), Err(MathError::NoLogarithm));
    }

    #[test]
    fn near_parabolic_log_has_no_cancellation() {
        // Tiny elliptic and hyperbolic angles: c = 1 ∓ 5e−13, where θ/sin θ
        // computed naively is 0/0.
        for phi in [1e-6f64, 1e-9] {
            let l = SplitQuat::new(phi.cos(), phi.sin(), 0.0, 0.0).log().unwrap();
            assert!((l.a1 - phi).abs() <= 1e-15 * phi && l.a0.abs() <= 2.3e-16, "{l:?}");
            let l = SplitQuat::new(phi.cosh(), 0.0, phi.sinh(), 0.0).log().unwrap();
            assert!((l.a2 - phi).abs() <= 1e-15 * phi && l.a0.abs() <= 2.3e-16, "{l:?}");
        }
    }

    #[test]
    fn lorentz_maps_follow_theorems_15_and_16() {
        // cos φ + i sin φ: rotation by 2φ in the (j, k) plane.
        let phi: f64 = 0.4;
        let q = SplitQuat::new(phi.cos(), phi.sin(), 0.0, 0.0);
        let v = q.rotate(SplitQuat::J).unwrap();
        assert!(close(
            v,
            SplitQuat::new(0.0, 0.0, (2.0 * phi).cos(), (2.0 * phi).sin()),
            1e-15
        ));
        assert!(matches!(q.lorentz_map().unwrap(), LorentzMap::Rotation { angle, .. } if (angle - 0.8).abs() < 1e-15));
        // cosh φ + j sinh φ: boost of rapidity 2φ mixing i and k.
        let q = SplitQuat::new(phi.cosh(), 0.0, phi.sinh(), 0.0);
        let v = q.rotate(SplitQuat::I).unwrap();
        assert!(close(
            v,
            SplitQuat::new(0.0, (2.0 * phi).cosh(), 0.0, -(2.0 * phi).sinh()),
            1e-15
        ));
        assert!(
            matches!(q.lorentz_map().unwrap(), LorentzMap::Boost { rapidity, .. } if (rapidity - 0.8).abs() < 1e-15)
        );
        // j: R_j(v) = (−v1, v2, −v3), reversing time orientation.
        let v = SplitQuat::J.rotate(SplitQuat::new(0.0, 1.0, 2.0, 3.0)).unwrap();
        assert!(close(v, SplitQuat::new(0.0, -1.0, 2.0, -3.0), 1e-15));
        assert!(matches!(
            SplitQuat::J.lorentz_map().unwrap(),
            LorentzMap::TimeReversing { .. }
        ));
    }

    #[test]
    fn slerp_failure_kinds() {
        let one = SplitQuat::ONE;
        assert!(matches!(
            MinkowskiSegment::new(one, SplitQuat::J, SplitHemisphere::Lorentz),
            Err(MathError::MixedSign { .. })
        ));
        let null = SplitQuat::new(1.0, 0.0, 1.0, 0.0);
        assert!(matches!(
            MinkowskiSegment::new(one, null, SplitHemisphere::Lorentz),
            Err(MathError::LightlikeKey { .. })
        ));
        let nan = SplitQuat::new(f64::NAN, 0.0, 0.0, 0.0);
        assert!(matches!(
            MinkowskiSegment::new(nan, one, SplitHemisphere::None),
            Err(MathError::LightlikeKey { .. })
        ));
        let q = SplitQuat::new(-2.0, 0.0, 3f64.sqrt(), 0.0);
        assert!(matches!(
            MinkowskiSegment::new(one, q, SplitHemisphere::None),
            Err(MathError::NoGeodesic { .. })
        ));
        // The Lorentz rule flips it to c = 2: hyperbolic.
        let s = MinkowskiSegment::new(one, q, SplitHemisphere::Lorentz).unwrap();
        assert!(s.flipped && (s.c - 2.0).abs() < 1e-15);
    }

    #[test]
    fn continuity_across_the_parabolic_case() {
        // c = 1 exactly (q = p(1 + null)), and just either side.
        let p = SplitQuat::ONE;
        let q = SplitQuat::new(1.0, 0.5, 0.3, 0.4); // N = 1, c = 1, null vector part
        let s = MinkowskiSegment::new(p, q, SplitHemisphere::None).unwrap();
        assert!((s.c - 1.0).abs() <= 4.0 * f64::EPSILON);
        assert!(close(s.eval(0.5), SplitQuat::new(1.0, 0.25, 0.15, 0.2), 1e-16));
        for d in [1e-9, -1e-9] {
            let q2 = SplitQuat::new(1.0 + d, 0.5, 0.3, 0.4);
            let s2 = MinkowskiSegment::new(p, q2, SplitHemisphere::None).unwrap();
            assert!(close(s2.eval(0.5), s.eval(0.5), 1e-8));
        }
    }

    proptest! {
        #[test]
        fn associative_and_n_multiplicative(a in sq(), b in sq(), c in sq()) {
            prop_assert!(close((a * b) * c, a * (b * c), 1e-14));
            prop_assert!(((a * b).norm() - a.norm() * b.norm()).abs() <= 1e-13 * (1.0 + a.euclidean_length().powi(2) * b.euclidean_length().powi(2)));
            prop_assert!(close((a * b).conj(), b.conj() * a.conj(), 1e-15));
            prop_assert!(close(a * a.conj(), SplitQuat::ONE * a.norm(), 1e-15));
            // Polarisation: N(a + b) = N(a) + N(b) + 2B(a, b).
            prop_assert!(((a + b).norm() - a.norm() - b.norm() - 2.0 * a.bilinear(b)).abs() < 1e-13);
            // Cayley–Hamilton: q² − 2a0 q + N = 0.
            prop_assert!(close(a * a - a * (2.0 * a.a0) + SplitQuat::ONE * a.norm(), SplitQuat::default(), 1e-14));
        }

        #[test]
        fn isomorphism_with_2x2_matrices(a in sq(), b in sq()) {
            let (m, n) = (a.matrix(), b.matrix());
            let mn = [
                [m[0][0] * n[0][0] + m[0][1] * n[1][0], m[0][0] * n[0][1] + m[0][1] * n[1][1]],
                [m[1][0] * n[0][0] + m[1][1] * n[1][0], m[1][0] * n[0][1] + m[1][1] * n[1][1]],
            ];
            prop_assert!(close(SplitQuat::from_matrix(mn), a * b, 1e-14));
            let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
            prop_assert!((det - a.norm()).abs() < 1e-13);
            prop_assert!((m[0][0] + m[1][1] - 2.0 * a.a0).abs() < 1e-15);
            prop_assert!(close(SplitQuat::from_matrix(m), a, 1e-15));
        }

        #[test]
        fn exp_log_round_trip(q in sq()) {
            prop_assume!(q.norm() > 1e-3);
            if let Ok(l) = q.log() {
                // Near c = a0/√N = −1 the round trip is ill-conditioned: the
                // logarithm's f(c) = acos c/√(1 − c²) magnifies the rounding
                // of c by about 1/(1 + c), and its vector part grows like
                // 1/sin θ, which exp multiplies back.
                let c = q.a0 / q.norm().sqrt();
                let tol = 1e-13 * (1.0 + l.euclidean_length()) / (1.0 + c).min(1.0);
                prop_assert!(close(l.exp(), q, tol), "{q:?} -> {l:?} -> {:?}", l.exp());
            } else {
                prop_assert!(q.a0 / q.norm().sqrt() <= -1.0);
            }
        }

        #[test]
        fn log_exp_round_trip(v in sq()) {
            // Principal branch: elliptic angles below π.
            let v = v.vector() * 0.7;
            prop_assume!(v.metric(v) > -(3.0f64).powi(2));
            prop_assert!(close(v.exp().log().unwrap(), v, 1e-12));
        }

        #[test]
        fn polar_forms_reconstruct(q in sq()) {
            let back = match q.polar() {
                Polar::Spacelike { n, phi, eps } => (SplitQuat::ONE * phi.sinh() + eps * phi.cosh()) * n,
                Polar::Hyperbolic { s, n, phi, eps } => (SplitQuat::ONE * phi.cosh() + eps * phi.sinh()) * (s * n),
                Polar::Elliptic { n, phi, eps } => (SplitQuat::ONE * phi.cos() + eps * phi.sin()) * n,
                Polar::Null { a0, v } => SplitQuat::ONE * a0 + v,
                Polar::Real(a0) => SplitQuat::ONE * a0,
                Polar::Lightlike => q,
            };
            prop_assert!(close(back, q, 1e-13));
        }

        #[test]
        fn lorentz_maps_preserve_the_metric(q in sq(), v in sq()) {
            prop_assume!(q.norm().abs() > 1e-2);
            let w = q.rotate(v).unwrap();
            let v = v.vector();
            let scale = (q.euclidean_length().powi(2) / q.norm().abs()).powi(2);
            prop_assert!((w.metric(w) - v.metric(v)).abs() < 1e-12 * (1.0 + v.euclidean_length().powi(2)) * scale);
            prop_assert!(close(q.rotate(v).unwrap(), (-q).rotate(v).unwrap(), 1e-14));
        }

        #[test]
        fn slerp_endpoints_norm_and_weights((p, q) in pair(), t in 0.0f64..=1.0) {
            let s = MinkowskiSegment::new(p, q, SplitHemisphere::None).unwrap();
            prop_assert_eq!(s.eval(0.0), s.p);
            prop_assert_eq!(s.eval(1.0), s.q);
            let x = s.eval(t);
            let scale = (p.euclidean_length() + q.euclidean_length()).powi(2);
            prop_assert!((x.norm() - s.sigma).abs() < 1e-12 * scale, "N = {}", x.norm());
            let (a, b) = s.weights(t);
            prop_assert!(a >= 0.0 && b >= 0.0);
            let (a2, b2) = s.weights((t + 0.01).min(1.0));
            prop_assert!(t + 0.01 > 1.0 || b2 * a >= b * a2);
        }

        #[test]
        fn slerp_is_p_times_a_power((p, q) in pair(), t in 0.0f64..=1.0) {
            let s = MinkowskiSegment::new(p, q, SplitHemisphere::None).unwrap();
            let r = s.p.inverse().unwrap() * s.q;
            let via_log = s.p * (r.log().unwrap() * t).exp();
            prop_assert!(close(s.eval(t), via_log, 1e-10), "{:?} vs {:?}", s.eval(t), via_log);
        }

        #[test]
        fn constant_lorentzian_speed((p, q) in pair(), t in 0.05f64..0.95) {
            // N(γ'(t)) = N_p · N(L) with L = log(p⁻¹q), at every t.
            let s = MinkowskiSegment::new(p, q, SplitHemisphere::None).unwrap();
            let l = (s.p.inverse().unwrap() * s.q).log().unwrap();
            let want = s.sigma * l.norm();
            let h = 1e-5;
            let d = (s.eval(t + h) - s.eval(t - h)) * (1.0 / (2.0 * h));
            let scale = 1.0 + d.euclidean_length().powi(2);
            prop_assert!((d.norm() - want).abs() < 1e-6 * scale, "{} vs {}", d.norm(), want);
        }

        #[test]
        fn reversal_and_subdivision((p, q) in pair(), t in 0.0f64..=1.0, u in 0.0f64..=1.0) {
            let s = MinkowskiSegment::new(p, q, SplitHemisphere::None).unwrap();
            let back = MinkowskiSegment::new(q, p, SplitHemisphere::None).unwrap();
            let tol = 1e-11 * (p.euclidean_length() + q.euclidean_length()).powi(2);
            prop_assert!(close(s.eval(t), back.eval(1.0 - t), tol));
            let mid = s.eval(u);
            let part = MinkowskiSegment::new(s.p, mid, SplitHemisphere::None).unwrap();
            prop_assert!(close(part.eval(t), s.eval(u * t), tol));
        }

        #[test]
        fn equivariance((p, q) in pair(), u in unit(1.0), v in prop_oneof![unit(1.0), unit(-1.0)], t in 0.0f64..=1.0) {
            // slerp(u p v, u q v) = u slerp(p, q) v for |N(u)| = |N(v)| = 1.
            let s = MinkowskiSegment::new(p, q, SplitHemisphere::None).unwrap();
            let moved = MinkowskiSegment::new(u * p * v, u * q * v, SplitHemisphere::None).unwrap();
            let size = u.euclidean_length() * v.euclidean_length() * (p.euclidean_length() + q.euclidean_length());
            prop_assert!(close(moved.eval(t), u * s.eval(t) * v, 1e-11 * size * size));
        }

        #[test]
        fn lorentz_rule_never_fails_on_one_sheet(p in unit(1.0), q in unit(1.0)) {
            let s = MinkowskiSegment::new(p, q, SplitHemisphere::Lorentz).unwrap();
            prop_assert!(s.c >= 0.0);
        }
    }
}
