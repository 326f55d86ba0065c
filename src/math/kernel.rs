//! The slerp coefficient kernel `b(t; c)`.
//!
//! Every slerp in this crate, Euclidean or Minkowski, is a combination of its
//! two end keys with weights `a(t) = b(1 − t; c)` and `b(t) = b(t; c)`, where
//! `c` is the "cosine" between the keys:
//!
//! | case       | condition    | `b(t; c)`                                  |
//! |------------|--------------|--------------------------------------------|
//! | elliptic   | −1 < c < 1   | sin(tθ)/sin θ with cos θ = c, θ ∈ (0, π)   |
//! | parabolic  | c = 1        | t                                          |
//! | hyperbolic | c > 1        | sinh(tφ)/sinh φ with cosh φ = c, φ > 0     |
//!
//! The three cases are one real-analytic function of `c` on (−1, ∞),
//! `b(t; c) = t · ₂F₁(1 − t, 1 + t; 3/2; (1 − c)/2)`, so the kernel has no
//! case boundary: near `c = 1` it sums the hypergeometric series (no 0/0),
//! for large `c` it computes acosh without cancellation and sinh ratios
//! without overflow. Euclidean slerp uses it with `c = cos Ω ∈ [0, 1]`.
//!
//! What a weight costs, once the kernel is prepared: the series, with its
//! ratios' divisors precomputed; or an odd polynomial for sin on [0, π]
//! (no range reduction, no branch); or, up to φ = 300, one `e^x − 1` (both
//! weights share it; a polynomial after an exact range reduction, no
//! library call), beyond that the overflow-free exponential form. The
//! angle itself (`acos`, or `ln(1 + y)` by a polynomial of its own) is
//! computed once per kernel.

/// Below this |1 − c| the kernel sums the hypergeometric series.
const SERIES_SWITCH: f64 = 1e-2;

/// The kernel for one value of `c`, with the angle (θ or φ) computed once,
/// so a segment evaluated at many `t` pays for it once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kernel {
    form: Form,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Form {
    /// |1 − c| < 1e−2: the series in z = (1 − c)/2.
    Series { z: f64 },
    /// −1 < c < 1: sin(tθ)/sin θ, with `inv_sin` = 1/sin θ.
    Elliptic { theta: f64, inv_sin: f64 },
    /// c > 1 with φ ≤ [`SINH_LIMIT`]: sinh(tφ)/sinh φ from `e^{tφ} − 1`
    /// ([`expm1_0_300`]), with
    /// `expm1_phi` = e^φ − 1 and `inv_exp` = e^−φ. (1/sinh φ is found where
    /// it is used, [`inv_sinh`]: the weights of Minkowski frames, which are
    /// normalised ([`Kernel::scaled_weights`]), do without it.)
    Sinh { phi: f64, expm1_phi: f64, inv_exp: f64 },
    /// c > 1: sinh(tφ)/sinh φ in overflow-free form; `inv_denom` =
    /// 1/expm1(−2φ).
    Hyperbolic { phi: f64, inv_denom: f64 },
    /// c ≤ −1 or not finite: outside the domain.
    Invalid,
}

impl Kernel {
    /// Prepares the kernel for cosine `c`.
    #[inline(always)]
    pub fn new(c: f64) -> Kernel {
        let s = 1.0 - c;
        let form = if !c.is_finite() {
            Form::Invalid
        } else if s.abs() < SERIES_SWITCH {
            Form::Series { z: 0.5 * s }
        } else if c < 1.0 {
            if c <= -1.0 {
                Form::Invalid
            } else {
                // sin θ = √((1 − c)(1 + c)) without cancellation near c = 1.
                // θ = acos c is as accurate as atan2(sin θ, c) here: both
                // depend on c alone, and |1 − c| ≥ 1e−2 keeps acos away from
                // its singular end (acos is the cheaper of the two).
                let sin_theta = (s * (1.0 + c)).sqrt();
                Form::Elliptic {
                    theta: libm::acos(c),
                    inv_sin: 1.0 / sin_theta,
                }
            }
        } else {
            // φ = acosh c, by ln(1 + y) ([`log1p_from_0_15`]) up to c = 1e8 and
            // ln(2c) above, where c² could overflow. Below, the argument y
            // is e^φ − 1 = c − 1 + √(c² − 1) itself, free of cancellation:
            // no e^φ − 1 is needed for it.
            let (phi, expm1_phi) = if c > 1e8 {
                let phi = libm::log(c) + std::f64::consts::LN_2;
                (phi, libm::expm1(phi))
            } else {
                let cm1 = c - 1.0;
                let expm1_phi = cm1 + (cm1 * (c + 1.0)).sqrt();
                (log1p_from_0_15(expm1_phi, 1.0 / (1.0 + expm1_phi)), expm1_phi)
            };
            if phi <= SINH_LIMIT {
                Form::Sinh {
                    phi,
                    expm1_phi,
                    inv_exp: 1.0 / (expm1_phi + 1.0),
                }
            } else {
                Form::Hyperbolic {
                    phi,
                    inv_denom: 1.0 / libm::expm1(-2.0 * phi),
                }
            }
        };
        Kernel { form }
    }

    /// `b(t; c)`; exactly 0 at t = 0 and 1 at t = 1.
    #[inline]
    pub fn coefficient(&self, t: f64) -> f64 {
        if let Some(end) = at_end(t) {
            return end;
        }
        match self.form {
            Form::Series { z } => t * series(t, z),
            Form::Elliptic { theta, inv_sin } => sin_0_pi(t * theta) * inv_sin,
            Form::Sinh { phi, expm1_phi, .. } => sinh_of_expm1(expm1_of_exponent(t * phi)) * inv_sinh(expm1_phi),
            // sinh(tφ)/sinh φ = e^{(t−1)φ} (1 − e^{−2tφ}) / (1 − e^{−2φ}).
            Form::Hyperbolic { phi, inv_denom } => libm::exp((t - 1.0) * phi) * libm::expm1(-2.0 * t * phi) * inv_denom,
            Form::Invalid => f64::NAN,
        }
    }

    /// Both weights `(a(t), b(t)) = (b(1 − t; c), b(t; c))`.
    #[inline(always)]
    pub fn weights(&self, t: f64) -> (f64, f64) {
        let s = 1.0 - t;
        // Inside the arc, away from its exact ends, an elliptic kernel's two
        // sines are computed side by side (two lanes of one vector register
        // where the target has them): the same operations per weight as
        // `coefficient`, so the same results.
        if let Form::Elliptic { theta, inv_sin } = self.form
            && t > 0.0
            && t < 1.0
            && s < 1.0
        {
            let [a, b] = sin_0_pi_pair([s * theta, t * theta]);
            return (a * inv_sin, b * inv_sin);
        }
        self.weights_general(t, s)
    }

    /// Weights in the ratio of [`Kernel::weights`], `(λ·b(1 − t), λ·b(t))`
    /// for some `λ > 0` that may depend on `t`, for combinations that are
    /// normalised afterwards. For `c > 1` with φ up to 300, with
    /// `u = e^{tφ}` and `E = e^φ`, `λ = 2u·sinh φ`:
    /// `2u·sinh(tφ) = (u − 1)(u + 1)` and
    /// `2u·sinh((1 − t)φ) = (E − u)(E + u)/E`, from one `e^{tφ} − 1` and no
    /// division. Near t = 1, `E − u` cancels to an absolute error of about
    /// 2 ulp(E) in the first, against a second of about E²: a few parts in
    /// 10¹⁶ of the point. Otherwise the weights themselves.
    #[inline(always)]
    pub fn scaled_weights(&self, t: f64) -> (f64, f64) {
        if let Form::Sinh {
            phi,
            expm1_phi,
            inv_exp,
            ..
        } = self.form
            && t > 0.0
            && t < 1.0
        {
            let e1 = expm1_0_300(t * phi);
            return ((expm1_phi - e1) * (expm1_phi + e1 + 2.0) * inv_exp, e1 * (e1 + 2.0));
        }
        self.weights(t)
    }

    /// [`Kernel::weights`] in every other case.
    #[inline(never)]
    fn weights_general(&self, t: f64, s: f64) -> (f64, f64) {
        match self.form {
            // Both series, with no branch on t. (Exact at the ends: the
            // k = 1 factor 1 − t² vanishes at t = 1.)
            Form::Series { z } => (s * series(s, z), t * series(t, z)),
            // One expm1 for both: e^{(1−t)φ} − 1 = (e^φ − e^{tφ})/e^{tφ}.
            // Near t = 1 the difference cancels to an absolute error of
            // about ulp(e^φ)/e^{tφ} ≈ 1e−16, so a(t) is off by at most
            // 1e−16/sinh φ < 1e−15 (φ > 0.14 here).
            Form::Sinh { phi, expm1_phi, .. } if t > 0.0 && t < 1.0 => {
                let e1 = expm1_0_300(t * phi);
                let e2 = (expm1_phi - e1) / (e1 + 1.0);
                let inv_sinh = inv_sinh(expm1_phi);
                (sinh_of_expm1(e2) * inv_sinh, sinh_of_expm1(e1) * inv_sinh)
            }
            _ => (self.coefficient(s), self.coefficient(t)),
        }
    }
}

/// The exact coefficient at either end of the arc: `b(0; c) = 0`,
/// `b(1; c) = 1`.
#[inline]
fn at_end(t: f64) -> Option<f64> {
    if t == 0.0 {
        Some(0.0)
    } else if t == 1.0 {
        Some(1.0)
    } else {
        None
    }
}

/// `1/sinh φ` from `e = e^φ − 1`: `2e^φ/(e^{2φ} − 1) = 2(e + 1)/(e(e + 2))`,
/// with one division.
#[inline]
fn inv_sinh(e: f64) -> f64 {
    (2.0 * (e + 1.0)) / (e * (e + 2.0))
}

/// Below this φ the kernel evaluates sinh directly ([`sinh_of_expm1`]); above it
/// `E(E + 2)` could overflow and the overflow-free form takes over.
const SINH_LIMIT: f64 = 300.0;

/// `sinh x` for `0 ≤ x ≤ SINH_LIMIT` from `e = expm1(x)`:
/// `sinh x = (e^{2x} − 1)/(2e^x) = e(e + 2)/(2(e + 1))`, every factor
/// free of cancellation, so a few ulps like `expm1` itself.
#[inline]
fn sinh_of_expm1(e: f64) -> f64 {
    e * (e + 2.0) / (2.0 * (e + 1.0))
}

/// `ln 2` split for exact range reduction: `LN2_HI` has 32 significant
/// bits, so `k·LN2_HI` is exact for `|k| < 2²¹`, and `LN2_HI + LN2_LO` is
/// `ln 2` within 1e−27.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fef0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dd4_73de_6af2_78ed);

/// Adding and then subtracting this rounds a number below 2⁵¹ in
/// magnitude to the nearest integer (ties to even), in the default
/// rounding mode, without a library call.
const ROUNDER: f64 = 1.5 * 4_503_599_627_370_496.0;

/// `e^x − 1` for `0 ≤ x ≤ SINH_LIMIT`, without branches or library calls
/// (the Sinh form's weights call it once per frame).
///
/// `x = k·ln 2 + r` with `k` the nearest integer to `x/ln 2` and
/// `|r| ≤ ln 2/2 + 1e−16`: `x − k·LN2_HI` is exact (Sterbenz, since `x` and
/// `k·LN2_HI` are within a factor two of each other for `k ≥ 1`, and `r = x`
/// for `k = 0`), so `r` is within half an ulp of its value. `e^r − 1` is
/// its Taylor polynomial of degree 13 (truncation below 5e−18), written as
/// `r + r²·q(r)` so that small `r` keeps full relative precision, and
/// `e^x − 1 = 2^k·(e^r − 1) + (2^k − 1)`, both terms exact but the sum.
/// The result is within 3 ulps of the standard library's `expm1` (a test
/// sweeps the range); near 0 it is `x` to the last bit or two.
#[inline]
fn expm1_0_300(x: f64) -> f64 {
    // 1/n! for n = 2 … 13.
    const C: [f64; 12] = [
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let k = (x * std::f64::consts::LOG2_E + ROUNDER) - ROUNDER;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let em1 = r + r * r * estrin(&C, r);
    // 2^k, for 0 ≤ k ≤ 433.
    let scale = f64::from_bits(((k as i64 + 1023) as u64) << 52);
    scale * em1 + (scale - 1.0)
}

/// [`expm1_0_300`] where `x` is in its range, else the library's `expm1`
/// (a coefficient asked for outside the arc).
#[inline]
fn expm1_of_exponent(x: f64) -> f64 {
    if (0.0..=SINH_LIMIT).contains(&x) {
        expm1_0_300(x)
    } else {
        libm::expm1(x)
    }
}

/// `ln(1 + y)` for `y` from about 0.15 up to 2.1e8 (the Sinh form's φ,
/// once per segment), without branches or library calls, given
/// `inv = 1/(1 + y)` as computed in f64 (the kernel needs it too).
///
/// `E = 1 + y` is rounded, and its rounding error `y − (E − 1)` is exact
/// (Sterbenz twice); it enters as `ln(1 + y) = ln E + err/E` to first
/// order (the next term is below 1e−32). `E = m·2^e` with `m ∈ [√½, √2)`,
/// `ln m = 2 atanh(s)` with `s = (m − 1)/(m + 1)`, `|s| ≤ 0.1716`, summed
/// to `s²¹` (truncation below 3e−18 of the sum), and `e·LN2_HI` is exact.
/// Within 3 ulps of the standard library's `log1p` (a test sweeps the
/// range): the largest relative error comes where `e = 1` and `ln m`,
/// near −0.35, is subtracted from ln 2.
#[inline]
fn log1p_from_0_15(y: f64, inv: f64) -> f64 {
    // 2/(2k + 1) for k = 1 … 10.
    const C: [f64; 10] = [
        2.0 / 3.0,
        2.0 / 5.0,
        2.0 / 7.0,
        2.0 / 9.0,
        2.0 / 11.0,
        2.0 / 13.0,
        2.0 / 15.0,
        2.0 / 17.0,
        2.0 / 19.0,
        2.0 / 21.0,
    ];
    let big = 1.0 + y;
    let err = (y - (big - 1.0)) * inv;
    let bits = big.to_bits();
    // The exponent that puts the mantissa in [√½, √2): adding the bits by
    // which √2's mantissa falls short of 2 carries into the exponent
    // exactly when the mantissa is at least √2.
    const SQRT2_OFFSET: u64 = 0x0010_0000_0000_0000 - 0x0006_a09e_667f_3bcd;
    let e = ((bits + SQRT2_OFFSET) >> 52) as i64 - 1023;
    let m = f64::from_bits(bits - ((e as u64) << 52));
    let s = (m - 1.0) / (m + 1.0);
    let z = s * s;
    let ln_m = 2.0 * s + s * z * estrin(&C, z);
    let e = e as f64;
    e * LN2_HI + (ln_m + (e * LN2_LO + err))
}

/// Terms of the series after the first: with `|z| < 5e−3` each term is
/// below `z` times the one before, so the eighth is under 4e−19 of the sum.
const SERIES_TERMS: usize = 8;

/// `k²` for `k = 1 … SERIES_TERMS`.
const SQUARES: [f64; SERIES_TERMS] = {
    let mut out = [0.0; SERIES_TERMS];
    let mut k = 0;
    while k < SERIES_TERMS {
        let kf = (k + 1) as f64;
        out[k] = kf * kf;
        k += 1;
    }
    out
};

/// `1/((k + ½)·k)` for `k = 1 … SERIES_TERMS`: the series' ratios
/// `(k² − t²)/((k + ½)·k)·z` without a division.
const SERIES_RECIPROCALS: [f64; SERIES_TERMS] = {
    let mut out = [0.0; SERIES_TERMS];
    let mut k = 0;
    while k < SERIES_TERMS {
        let kf = (k + 1) as f64;
        out[k] = 1.0 / ((kf + 0.5) * kf);
        k += 1;
    }
    out
};

/// `₂F₁(1 − t, 1 + t; 3/2; z)` for `|z| < 5e−3`.
#[inline]
fn series(t: f64, z: f64) -> f64 {
    let mut term = 1.0;
    let mut sum = 1.0;
    for (k2, r) in SQUARES.iter().zip(&SERIES_RECIPROCALS) {
        term *= (k2 - t * t) * r * z;
        sum += term;
    }
    sum
}

/// `sin x` for `x ∈ [0, π]`, without branches or range reduction: the
/// Taylor polynomial of degree 21 on `[0, π/2]`, with `sin x = sin(π − x)`
/// above π/2 (`π − x` is exact there, so only the rounding of π, 1.2e−16,
/// enters). The truncation error is below `(π/2)²³/23! < 1.3e−18`; with the
/// coefficients' rounding and that of Estrin's scheme the result is within
/// 4e−16 of `sin x`, and on `(0, π/2]` within 3 ulps (against the
/// library's `sin`, 2 ulps for Horner's scheme: the tests compare them).
#[inline]
fn sin_0_pi(x: f64) -> f64 {
    sin_0_pi_pair([x, x])[0]
}

/// [`sin_0_pi`] of two arguments at once, lane by lane: the same
/// operations, so the same results.
#[inline]
fn sin_0_pi_pair(x: [f64; 2]) -> [f64; 2] {
    const C: [f64; 10] = [
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        -1.0 / 1_307_674_368_000.0,
        1.0 / 355_687_428_096_000.0,
        -1.0 / 121_645_100_408_832_000.0,
        1.0 / 51_090_942_171_709_440_000.0,
    ];
    let x = x.map(|x| {
        if x > std::f64::consts::FRAC_PI_2 {
            std::f64::consts::PI - x
        } else {
            x
        }
    });
    let x2 = [x[0] * x[0], x[1] * x[1]];
    // Estrin's scheme in y = x², whose shorter chain of dependent
    // operations each frame waits on.
    let lane = |x: f64, y: f64| x + x * y * estrin(&C, y);
    [lane(x[0], x2[0]), lane(x[1], x2[1])]
}

/// The polynomial `c[0] + c[1]·y + … + c[N − 1]·y^(N − 1)` by Estrin's
/// scheme: neighbouring terms paired (`c[0] + c[1]·y`, `c[2] + c[3]·y`, …),
/// then neighbouring pairs with `y²`, then with `y⁴`, and so on, an odd one
/// out carried up as it is. For ten terms that is
/// `((q0 + q1·y²) + (q2 + q3·y²)·y⁴) + q4·y⁸`. The longest chain of
/// dependent operations is about log₂ N multiply-adds, against Horner's N.
/// Up to 16 terms, in four levels: every loop has a count known when `N`
/// is, so the whole evaluation unrolls into straight-line code.
#[inline(always)]
fn estrin<const N: usize>(c: &[f64; N], y: f64) -> f64 {
    const { assert!(N >= 1 && N <= 16) };
    let mut terms = *c;
    let mut len = N;
    let mut power = y;
    for _ in 0..4 {
        for i in 0..len / 2 {
            terms[i] = terms[2 * i] + terms[2 * i + 1] * power;
        }
        if len % 2 == 1 {
            terms[len / 2] = terms[len - 1];
        }
        len = len.div_ceil(2);
        power *= power;
    }
    terms[0]
}

/// The slerp coefficient `b(t; c)`.
///
/// Exact at the ends: `b(0; c) = 0` and `b(1; c) = 1` for every `c`.
/// Accuracy is a few ulps for `c ∈ (−1 + 1e−3, 1e6]`; as `c → −1` the problem
/// itself is ill-conditioned (the weights grow like 1/sin θ).
///
/// # Domain
///
/// `c` must be finite and greater than −1. For `c ≤ −1` no arc joins the keys;
/// the kernel returns NaN there, and callers reject such segments before
/// evaluating (see [`crate::math::MathError::NoGeodesic`]).
pub fn coefficient(t: f64, c: f64) -> f64 {
    Kernel::new(c).coefficient(t)
}

/// Both weights `(a(t), b(t)) = (b(1 − t; c), b(t; c))` of a slerp.
pub fn weights(t: f64, c: f64) -> (f64, f64) {
    Kernel::new(c).weights(t)
}

#[cfg(test)]
// The standard library's functions are the independent reference here.
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    #[test]
    fn endpoints_are_exact_in_every_case() {
        for c in [-0.999, -0.5, 0.0, 0.5, 0.995, 1.0, 1.005, 2.0, 1e7, 1e12, 1e300] {
            assert_eq!(coefficient(0.0, c), 0.0, "c = {c}");
            assert_eq!(coefficient(1.0, c), 1.0, "c = {c}");
        }
    }

    #[test]
    fn matches_closed_forms_away_from_the_switch() {
        for &t in &[0.1, 0.25, 0.5, 0.9] {
            for &theta in &[0.3f64, 1.0, 2.0, 3.0] {
                let want = (t * theta).sin() / theta.sin();
                assert!(close(coefficient(t, theta.cos()), want, 1e-14));
            }
            for &phi in &[0.3f64, 1.0, 5.0, 20.0] {
                let want = (t * phi).sinh() / phi.sinh();
                assert!(close(coefficient(t, phi.cosh()), want, 1e-13));
            }
        }
    }

    #[test]
    fn series_agrees_with_closed_forms_at_the_switch() {
        // On both sides of |1 − c| = 1e−2 the series and the closed forms
        // compute the same function.
        for &t in &[0.1f64, 0.5, 0.77] {
            for &c in &[1.0f64 - 0.99e-2, 1.0 - 1.01e-2, 1.0 + 0.99e-2, 1.0 + 1.01e-2] {
                let want = if c < 1.0 {
                    let th = c.acos();
                    (t * th).sin() / th.sin()
                } else {
                    let ph = c.acosh();
                    (t * ph).sinh() / ph.sinh()
                };
                assert!(close(coefficient(t, c), want, 1e-13), "t={t} c={c}");
            }
        }
    }

    #[test]
    fn polynomial_sine_is_within_its_bound() {
        // Dense in [0, π], and packed near 0, π/2 and π where the fold and
        // the truncation are at their worst.
        let golden = 0.618_033_988_749_895;
        let mut points: Vec<f64> = (0..200_000)
            .map(|i| (i as f64 * golden).fract() * std::f64::consts::PI)
            .collect();
        for k in 0..60 {
            let d = 2f64.powi(-k);
            let h = std::f64::consts::FRAC_PI_2;
            points.extend([d, h - d, h + d, std::f64::consts::PI - d]);
        }
        for x in points {
            let (got, want) = (sin_0_pi(x), x.sin());
            assert!((got - want).abs() <= 4e-16, "x = {x:e}: {got:e} vs {want:e}");
            // Relative, below the fold: a few ulps of the value itself,
            // however small.
            if x <= std::f64::consts::FRAC_PI_2 {
                let ulp = f64::from_bits(want.to_bits() + 1) - want;
                assert!((got - want).abs() <= 4.0 * ulp, "x = {x:e}: {got:e} vs {want:e}");
            }
        }
        assert_eq!(sin_0_pi(0.0), 0.0);
    }

    /// How many ulps of `want` apart `got` is.
    fn ulps(got: f64, want: f64) -> f64 {
        let ulp = f64::from_bits(want.abs().to_bits() + 1) - want.abs();
        (got - want).abs() / ulp
    }

    /// Points across `[lo, hi]`, spaced evenly in the logarithm and,
    /// between them, at irrational fractions, so that every binade and
    /// every place in a binade is tried.
    fn spread(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
        let golden = 0.618_033_988_749_895;
        let (a, b) = (lo.ln(), hi.ln());
        (0..n).map(move |i| {
            let f = (i as f64 * golden).fract();
            (a + (b - a) * f).exp().clamp(lo, hi)
        })
    }

    #[test]
    fn estrin_pairs_terms_in_the_order_its_doc_writes() {
        // Ten and twelve terms (the sine and logarithm, and e^x − 1) against
        // the scheme written out, bit for bit, over 14 decades of both signs.
        let c10: [f64; 10] = std::array::from_fn(|i| (-1f64).powi(i as i32) / (i as f64 + 1.7).powi(3));
        let c12: [f64; 12] = std::array::from_fn(|i| 1.0 / (i as f64 + 2.3).powi(2));
        let ten = |y: f64| {
            let c = &c10;
            let (y2, y4, y8) = (y * y, y * y * (y * y), y * y * (y * y) * (y * y * (y * y)));
            let q = [0, 2, 4, 6, 8].map(|i| c[i] + c[i + 1] * y);
            ((q[0] + q[1] * y2) + (q[2] + q[3] * y2) * y4) + q[4] * y8
        };
        let twelve = |y: f64| {
            let c = &c12;
            let (y2, y4, y8) = (y * y, y * y * (y * y), y * y * (y * y) * (y * y * (y * y)));
            let q = [0, 2, 4, 6, 8, 10].map(|i| c[i] + c[i + 1] * y);
            ((q[0] + q[1] * y2) + (q[2] + q[3] * y2) * y4) + (q[4] + q[5] * y2) * y8
        };
        for y in spread(1e-12, 10.0, 20_000).flat_map(|y| [y, -y]) {
            assert_eq!(estrin(&c10, y).to_bits(), ten(y).to_bits(), "y = {y:e}");
            assert_eq!(estrin(&c12, y).to_bits(), twelve(y).to_bits(), "y = {y:e}");
        }
    }

    #[test]
    fn polynomial_expm1_is_within_its_bound() {
        // Across its range, near 0 (where it must keep relative precision),
        // and on both sides of each switch of k, at (k + ½)·ln 2.
        let mut points: Vec<f64> = spread(1e-300, SINH_LIMIT, 400_000).collect();
        points.extend((0..2_000).map(|i| i as f64 * SINH_LIMIT / 2_000.0));
        for k in 0..433 {
            let at = (k as f64 + 0.5) * std::f64::consts::LN_2;
            for d in [-1e-12, -1e-15, 0.0, 1e-15, 1e-12] {
                points.push((at + d).clamp(0.0, SINH_LIMIT));
            }
        }
        points.extend([0.0, f64::MIN_POSITIVE, 1e-20, 2f64.powi(-30), SINH_LIMIT]);
        let mut worst: f64 = 0.0;
        for x in points {
            let (got, want) = (expm1_0_300(x), x.exp_m1());
            worst = worst.max(ulps(got, want));
        }
        assert!(worst <= 3.0, "{worst} ulps");
        assert_eq!(expm1_0_300(0.0), 0.0);
    }

    #[test]
    fn polynomial_log1p_is_within_its_bound() {
        // From the Sinh form's smallest argument (c = 1.01) to its largest
        // (c = 1e8), and packed around each power of two times √2, where
        // the mantissa is folded.
        let lo = 0.01 + (0.01f64 * 2.01).sqrt();
        let hi = 1e8 - 1.0 + ((1e8 - 1.0) * (1e8 + 1.0f64)).sqrt();
        let mut points: Vec<f64> = spread(lo, hi, 400_000).collect();
        for e in 0..29 {
            let at = std::f64::consts::SQRT_2 * 2f64.powi(e) - 1.0;
            for d in [-1e-9, -1e-15, 0.0, 1e-15, 1e-9] {
                let y = at * (1.0 + d);
                if (lo..=hi).contains(&y) {
                    points.push(y);
                }
            }
        }
        points.extend([lo, hi, 1.0, 3.0]);
        let mut worst: f64 = 0.0;
        for y in points {
            let (got, want) = (log1p_from_0_15(y, 1.0 / (1.0 + y)), y.ln_1p());
            worst = worst.max(ulps(got, want));
        }
        assert!(worst <= 3.0, "{worst} ulps");
    }

    #[test]
    fn elliptic_weights_are_the_coefficients_bit_for_bit() {
        // The two sines side by side are the coefficients' own operations,
        // also where 1 − t rounds to 1 and next to both ends.
        let tiny = [1e-300, 1e-20, 2f64.powi(-54), 2f64.powi(-53), 1e-9];
        let inside = (1..256).map(|i| i as f64 / 256.0);
        let near_one = [1.0 - 2f64.powi(-53), 1.0 - 1e-12];
        for c in [0.99, 0.5, 0.0, -0.5, -0.999] {
            let k = Kernel::new(c);
            assert!(matches!(k.form, Form::Elliptic { .. }));
            for t in tiny.into_iter().chain(inside.clone()).chain(near_one) {
                let (a, b) = k.weights(t);
                assert_eq!(a.to_bits(), k.coefficient(1.0 - t).to_bits(), "c={c} t={t:e}");
                assert_eq!(b.to_bits(), k.coefficient(t).to_bits(), "c={c} t={t:e}");
            }
            for t in [0.0, 1.0, -0.5, 1.5] {
                let (a, b) = k.weights(t);
                assert_eq!((a, b), (k.coefficient(1.0 - t), k.coefficient(t)), "c={c} t={t}");
            }
            assert!(k.weights(f64::NAN).1.is_nan());
        }
    }

    #[test]
    fn scaled_weights_are_in_the_ratio_of_the_weights() {
        // Every form (the series, elliptic, sinh up to and past its limit),
        // t across the arc and within 1e−12 of either end: a positive
        // multiple of the weights, the same direction within 1e−15.
        let cs = (0..200).map(|i| 1.0 + 1e-3 * 1.1f64.powi(i)).chain([
            -0.999, -0.5, 0.0, 0.5, 0.995, 1.0, 1.005, 1e10, 1e50, 1e100, 1e129, 1e130, 1e300,
        ]);
        let ts = (1..64)
            .map(|i| i as f64 / 64.0)
            .chain([1e-12, 1e-6, 1.0 - 1e-6, 1.0 - 1e-12, 0.0, 1.0]);
        let mut worst: f64 = 0.0;
        for c in cs {
            let kernel = Kernel::new(c);
            for t in ts.clone() {
                let (a, b) = kernel.weights(t);
                let (x, y) = kernel.scaled_weights(t);
                assert!(x >= 0.0 && y >= 0.0 && x + y > 0.0, "c = {c}, t = {t}: {x}, {y}");
                let sine = (x * b - y * a).abs() / (x.hypot(y) * a.hypot(b));
                worst = worst.max(sine);
                if t == 0.0 || t == 1.0 {
                    assert_eq!((x, y), (a, b), "exact at the ends");
                }
            }
        }
        assert!(worst <= 1e-15, "directions {worst:e} apart");
    }

    #[test]
    fn weights_are_the_coefficients_at_both_ends_of_the_arc() {
        // `weights` sums both series in one loop; it must be the two
        // coefficients, in every form, and exact at t = 0 and t = 1.
        // The hyperbolic weights share one expm1: within 1e−15 of the
        // coefficients, plus φ ulps of the weight (the rounding of the
        // coefficient's own exponent (1 − t)φ), near the series switch, at
        // large φ and across the overflow-free limit.
        let hyperbolic = [1.0101f64, 1.5, 3.0, 1e4, 50f64.cosh(), 299f64.cosh(), 301f64.cosh()];
        for &c in [1.0 - 9e-3, 1.0 - 1e-7, 1.0, 1.0 + 1e-7, 1.0 + 9e-3, 0.5, -0.9]
            .iter()
            .chain(&hyperbolic)
        {
            let phi = if c > 1.0 { c.acosh() } else { 0.0 };
            for i in 0..=256 {
                let t = i as f64 / 256.0;
                let k = Kernel::new(c);
                let (a, b) = k.weights(t);
                let (want_a, want_b) = (k.coefficient(1.0 - t), k.coefficient(t));
                let tol = |w: f64| if c > 1.01 { 1e-15 + 2.3e-16 * phi * w } else { 2e-16 };
                assert!(
                    (a - want_a).abs() <= tol(want_a) && (b - want_b).abs() <= tol(want_b),
                    "c={c} t={t}: {a} vs {want_a}"
                );
            }
            assert_eq!(Kernel::new(c).weights(0.0), (1.0, 0.0));
            assert_eq!(Kernel::new(c).weights(1.0), (0.0, 1.0));
        }
    }

    #[test]
    fn both_hyperbolic_forms_agree() {
        // One e^x − 1 per weight up to φ = SINH_LIMIT, the overflow-free
        // form beyond: the same function on both sides of the limit, near
        // the series switch and at thousands of φ between, against the
        // library's sinh.
        let dense = spread(0.1415, 300.0, 3_000);
        for phi in [0.1415f64, 0.2, 1.0, 7.0, 60.0, 299.0, 300.0, 300.5, 400.0]
            .into_iter()
            .chain(dense)
        {
            let k = Kernel::new(phi.cosh());
            for i in 1..64 {
                let t = i as f64 / 64.0;
                let overflow_free = ((t - 1.0) * phi).exp() * (-2.0 * t * phi).exp_m1() / (-2.0 * phi).exp_m1();
                assert!(close(k.coefficient(t), overflow_free, 1e-14), "phi={phi} t={t}");
                if phi < 300.0 {
                    let library = (t * phi).sinh() / phi.sinh();
                    assert!(close(k.coefficient(t), library, 1e-14), "phi={phi} t={t}");
                }
            }
        }
    }

    #[test]
    fn parabolic_limit_is_linear() {
        for &t in &[0.0, 0.2, 0.5, 0.8, 1.0] {
            assert_eq!(coefficient(t, 1.0), t);
            // |b − t| ≈ |1 − c| t (1 − t²)/3 near c = 1.
            let d = 1e-9;
            let dev = coefficient(t, 1.0 - d) - t;
            assert!((dev - d * t * (1.0 - t * t) / 3.0).abs() < 1e-15);
        }
    }

    #[test]
    fn no_overflow_for_huge_c() {
        for &t in &[0.0, 0.3, 0.5, 0.99, 1.0] {
            let b = coefficient(t, 1e300);
            assert!(b.is_finite() && (0.0..=1.0).contains(&b), "t={t}: {b}");
        }
    }

    #[test]
    fn outside_the_domain_is_nan() {
        assert!(coefficient(0.5, -1.0).is_nan());
        assert!(coefficient(0.5, -3.0).is_nan());
    }
}
