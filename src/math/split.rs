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
            let phi = (self.a0 / n).asinh();
            return Polar::Spacelike {
                n,
                phi,
                eps: v * (1.0 / (n * phi.cosh())),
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
                    phi: (sg / n).asinh(),
                    eps: v * (s / sg),
                }
            }
            VectorKind::Timelike => {
                let sv = (-g).sqrt();
                Polar::Elliptic {
                    n,
                    phi: sv.atan2(self.a0),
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
            (r.cosh(), r.sinh() / r)
        } else {
            let r = (-lambda).sqrt();
            (r.cos(), r.sin() / r)
        };
        let e = self.a0.exp();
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
        Ok(SplitQuat::new(n.ln(), v.a1, v.a2, v.a3))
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
            Polar::Elliptic { phi, eps, .. } => LorentzMap::Rotation { angle: 2.0 * phi, axis: eps },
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
        sin.atan2(c) / sin
    } else {
        let cm1 = c - 1.0;
        let sinh = (cm1 * (c + 1.0)).sqrt();
        let acosh = if c > 1e8 { c.ln() + std::f64::consts::LN_2 } else { (cm1 + sinh).ln_1p() };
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
        Ok(MinkowskiSegment { p, q, c, sigma, flipped })
    }

    /// The weights `(a(t), b(t)) = (b(1 − t; c), b(t; c))`, both ≥ 0.
    pub fn weights(&self, t: f64) -> (f64, f64) {
        kernel::weights(t, self.c)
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

/// N of a key, rejecting near-null and non-finite keys (|N|/|x|² ≤ TOL_NULL).
fn checked_norm(x: SplitQuat) -> Result<f64, MathError> {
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
