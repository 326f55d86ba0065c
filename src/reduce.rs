//! Keyframe reduction with a guaranteed error, for two kinds of players.
//!
//! A reduced channel keeps a subset of its candidate key times (the frame
//! grid, and optionally the input's own key times) such that the curve a
//! player makes of the kept keys stays within a bound of the reference
//! curve, at every candidate time and between them. Two kinds of players
//! are covered ([`Player`]): those that slerp between rotation keys, as the
//! glTF specification says, and those that interpolate the four components
//! linearly and normalise (Blender's importer, many engines). Every other
//! property is interpolated linearly by both.
//!
//! # How the bound holds between test times
//!
//! The error is measured at the candidate times and at [`SUBSTEPS`] evenly
//! spaced times inside every interval between consecutive candidates. The
//! reference curve is smooth inside such an interval (its corners, the
//! input's keys, are candidates themselves), and so is the played curve
//! (its corners are kept keys). The difference `d(t)` of the two is then
//! bounded between test times `h` apart by the larger of its two ends plus
//! `h²/8 · max |d''|`; `max |d''|` is estimated by the second differences
//! of `d` at the interval's test times, `|d₋ − 2d + d₊| / h²`, taken twice
//! over. So the remainder added to every measured error of an interval is
//! `max |d₋ − 2d + d₊| / 4`, in the units of `d` (a chord of the unit
//! 3-sphere for rotations). For LINEAR translations, scales and weights
//! played linearly between candidates it is zero: the difference is
//! linear inside each interval.
//!
//! The measure is an upper estimate of the largest error. Over a kept
//! segment of many intervals it is within a fraction of a percent of it;
//! over a single interval whose difference curves strongly (a lerp player
//! between keys far apart) it can be up to about 1.5 times it, so a bound
//! that consecutive candidates only just meet may be refused.
//!
//! # Complexity
//!
//! [`reduce`] is greedy: from the last kept key it finds the furthest
//! candidate that still holds the bound, by doubling the step and then
//! bisecting. A trial over `L` candidates costs `O(L)` (it stops at the
//! first test time over the bound), so a kept segment of `L` candidates
//! costs `O(L log L)` and a channel of `n` candidates `O(n log L)`.

use glam::DQuat;

use crate::math::quat::Segment;
use crate::track::Property;

/// Test times inside each interval between consecutive candidate times.
pub const SUBSTEPS: usize = 3;

/// The `k`-th test time (`1..=SUBSTEPS`) inside the interval `[t0, t1]`.
pub fn substep_time(t0: f64, t1: f64, k: usize) -> f64 {
    t0 + (t1 - t0) * k as f64 / (SUBSTEPS + 1) as f64
}

/// The interior test times of every interval of `times`, in order:
/// [`SUBSTEPS`] per interval.
pub fn substep_times(times: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(times.len().saturating_sub(1) * SUBSTEPS);
    for w in times.windows(2) {
        out.extend((1..=SUBSTEPS).map(|k| substep_time(w[0], w[1], k)));
    }
    out
}

/// How a player interpolates between two rotation keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Player {
    /// Slerp along the shorter arc, as the glTF specification says.
    Slerp,
    /// Linear interpolation of the four components, then normalisation
    /// (Blender's importer, engines that blend quaternions linearly).
    Lerp,
}

impl Player {
    /// Lower-case name: `slerp` or `lerp`.
    pub fn name(self) -> &'static str {
        match self {
            Player::Slerp => "slerp",
            Player::Lerp => "lerp",
        }
    }
}

/// The players a reduction is bounded for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Players {
    /// Only slerp players (glTF-conformant viewers and engines).
    Slerp,
    /// Slerp players and component-lerp players.
    #[default]
    Both,
}

impl Players {
    /// The players covered.
    pub fn list(self) -> &'static [Player] {
        match self {
            Players::Slerp => &[Player::Slerp],
            Players::Both => &[Player::Slerp, Player::Lerp],
        }
    }
}

/// Error limits, per kind of property.
///
/// Errors are measured as follows: rotation, the angle of the rotation
/// between the played and the reference value, in degrees; translation,
/// the distance in scene units; scale, the distance divided by the
/// reference scale's length (relative); weights and other values, the
/// largest difference of a component. `world` bounds the distance, in
/// scene units, between where a node's origin is played and where the
/// reference puts it, through the whole node hierarchy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Rotation error, degrees.
    pub rotation_deg: f64,
    /// Translation error, scene units.
    pub translation: f64,
    /// Scale error, relative.
    pub scale: f64,
    /// Weights and other animated values, absolute.
    pub value: f64,
    /// Error of every node's origin in world space, scene units.
    pub world: Option<f64>,
}

impl Default for Bounds {
    /// 0.01°, 10⁻⁴ units, 10⁻⁴ relative, 10⁻⁴ absolute, no world bound.
    fn default() -> Self {
        Bounds {
            rotation_deg: 0.01,
            translation: 1e-4,
            scale: 1e-4,
            value: 1e-4,
            world: None,
        }
    }
}

impl Bounds {
    /// The limit for `property`.
    pub fn of(&self, property: Property) -> f64 {
        match property {
            Property::Rotation => self.rotation_deg,
            Property::Translation => self.translation,
            Property::Scale => self.scale,
            Property::Weights | Property::Vector(_) => self.value,
        }
    }
}

/// The unit an error of `property` is measured in, for messages.
pub fn unit(property: Property) -> &'static str {
    match property {
        Property::Rotation => "°",
        Property::Translation => " units",
        Property::Scale => " (relative)",
        Property::Weights | Property::Vector(_) => "",
    }
}

/// What a reduction keeps: the candidate times that become keys.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reduction {
    /// The error limits.
    pub bounds: Bounds,
    /// The players they hold for.
    pub players: Players,
}

/// A channel's reference curve, at the candidate key times and between
/// them, and the values keys at the candidate times would store.
#[derive(Debug, Clone, Copy)]
pub struct Curve<'a> {
    /// What the values are.
    pub property: Property,
    /// Scalars per value.
    pub width: usize,
    /// Candidate key times, seconds, strictly increasing.
    pub times: &'a [f64],
    /// `width` scalars per candidate: what a key there stores (float32
    /// values; rotations unit).
    pub keys: &'a [f64],
    /// `width` scalars per candidate: the reference curve there.
    pub exact: &'a [f64],
    /// `SUBSTEPS · width` scalars per interval between candidates: the
    /// reference curve at [`substep_time`] `1..=SUBSTEPS`.
    pub between: &'a [f64],
}

/// The largest error found, and where.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measured {
    /// In the unit of the property ([`Bounds`]).
    pub error: f64,
    /// Time of the test point where it was found, seconds.
    pub time: f64,
}

impl Measured {
    fn max(self, other: Measured) -> Measured {
        if other.error > self.error { other } else { self }
    }
}

/// A bound that no choice of keys meets: even two consecutive candidates
/// are further from the reference than the bound.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error(
    "keys at every candidate time from {} s to {} s are still {:.3e}{} from the curve for {} players (at t = {} s), over the bound of {bound:e}{}; raise the bound or --fps, or bound {}",
    *t0 as f32,
    *t1 as f32,
    measured.error,
    unit(*property),
    player.name(),
    measured.time as f32,
    unit(*property),
    match player { Player::Lerp => "slerp players only (--players slerp)", Player::Slerp => "the error at frames only (--key-times frames)" }
)]
pub struct Unmet {
    /// What the channel animates.
    pub property: Property,
    /// The interval's start, seconds.
    pub t0: f64,
    /// Its end.
    pub t1: f64,
    /// The player that is too far off.
    pub player: Player,
    /// How far, and where.
    pub measured: Measured,
    /// The bound.
    pub bound: f64,
}

/// The dense frames `keys` at `times` as a slerp player plays them, at
/// [`substep_time`] `1..=SUBSTEPS` of every interval: the reference between
/// frames when keys may only lie on the frame grid.
pub fn played_between(property: Property, width: usize, times: &[f64], keys: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; times.len().saturating_sub(1) * SUBSTEPS * width];
    let mut chunks = out.chunks_exact_mut(width);
    for (i, w) in times.windows(2).enumerate() {
        let played = Played::new(
            property,
            Player::Slerp,
            &keys[i * width..(i + 1) * width],
            &keys[(i + 1) * width..(i + 2) * width],
        );
        for k in 1..=SUBSTEPS {
            let u = (substep_time(w[0], w[1], k) - w[0]) / (w[1] - w[0]);
            played.at(u, chunks.next().expect("sized above"));
        }
    }
    out
}

/// How one player plays the segment between two keys.
enum Played<'k> {
    Slerp(Segment),
    Nlerp(DQuat, DQuat),
    Lerp(&'k [f64], &'k [f64]),
}

impl<'k> Played<'k> {
    fn new(property: Property, player: Player, a: &'k [f64], b: &'k [f64]) -> Played<'k> {
        match (property, player) {
            (Property::Rotation, Player::Slerp) => {
                let (p, q) = (DQuat::from_slice(a), DQuat::from_slice(b));
                Played::Slerp(Segment::euclidean(p, q).unwrap_or_else(|_| Segment::euclidean_unit(p, q)))
            }
            (Property::Rotation, Player::Lerp) => Played::Nlerp(DQuat::from_slice(a), DQuat::from_slice(b)),
            _ => Played::Lerp(a, b),
        }
    }

    /// The played value at parameter `u ∈ [0, 1]`, into `out`.
    fn at(&self, u: f64, out: &mut [f64]) {
        match self {
            Played::Slerp(s) => out.copy_from_slice(&s.eval(u).to_array()),
            Played::Nlerp(p, q) => {
                let x = *p * (1.0 - u) + *q * u;
                let len = x.length();
                // Opposite keys lerp through zero: the player shows nothing
                // sensible, which counts as the largest error.
                let x = if len > 1e-150 {
                    x / len
                } else {
                    DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 0.0)
                };
                out.copy_from_slice(&x.to_array());
            }
            Played::Lerp(a, b) => {
                for ((o, &a), &b) in out.iter_mut().zip(*a).zip(*b) {
                    *o = a + (b - a) * u;
                }
            }
        }
    }
}

/// The error of a played value against the reference `r`, given the
/// difference `d = r − p` (rotations: `r` on `p`'s side) and the
/// interval's remainder.
#[cfg(test)]
fn error_of(property: Property, r: &[f64], d: &[f64], remainder: f64) -> f64 {
    from_raw(property, raw_error(property, r, d, remainder))
}

/// `error_of` in a unit that grows with it and is cheaper to compute:
/// for rotations the chord of the 3-sphere, for the rest the error itself.
fn raw_error(property: Property, r: &[f64], d: &[f64], remainder: f64) -> f64 {
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let e = match property {
        Property::Rotation | Property::Translation => norm(d) + remainder,
        Property::Scale => {
            let e = norm(d) + remainder;
            if e == 0.0 { 0.0 } else { e / norm(r) }
        }
        Property::Weights | Property::Vector(_) => d.iter().fold(0.0f64, |m, x| m.max(x.abs())) + remainder,
    };
    if e.is_nan() { f64::INFINITY } else { e }
}

/// A raw error ([`raw_error`]) in the property's unit.
fn from_raw(property: Property, raw: f64) -> f64 {
    match property {
        // Quaternions θ/2 apart on the 3-sphere have chord 2 sin(θ/4).
        Property::Rotation if raw.is_finite() => (4.0 * libm::asin((raw / 2.0).min(1.0))).to_degrees(),
        Property::Rotation => 180.0,
        _ => raw,
    }
}

/// An error in the property's unit as a raw error: the inverse of
/// [`from_raw`] (rotations of 180° or more: any chord).
fn to_raw(property: Property, error: f64) -> f64 {
    match property {
        Property::Rotation if error >= 180.0 => f64::INFINITY,
        Property::Rotation => 2.0 * libm::sin(error.to_radians() / 4.0),
        _ => error,
    }
}

impl Curve<'_> {
    fn count(&self) -> usize {
        self.times.len()
    }

    fn key(&self, i: usize) -> &[f64] {
        &self.keys[i * self.width..(i + 1) * self.width]
    }

    /// The reference at test point `k` (0 = candidate `i`, `SUBSTEPS + 1` =
    /// candidate `i + 1`) of interval `i`, and its time.
    fn reference(&self, i: usize, k: usize) -> (f64, &[f64]) {
        let w = self.width;
        match k {
            0 => (self.times[i], &self.exact[i * w..(i + 1) * w]),
            k if k == SUBSTEPS + 1 => (self.times[i + 1], &self.exact[(i + 1) * w..(i + 2) * w]),
            k => {
                let at = (i * SUBSTEPS + k - 1) * w;
                (
                    substep_time(self.times[i], self.times[i + 1], k),
                    &self.between[at..at + w],
                )
            }
        }
    }

    /// The parameter in the segment between keys at candidates `a` and `b`
    /// of test point `k` of interval `i`, at time `t`: exactly 0 and 1 at
    /// the keys.
    fn parameter(&self, a: usize, b: usize, i: usize, k: usize, t: f64) -> f64 {
        if (i, k) == (a, 0) {
            0.0
        } else if i + 1 == b && k == SUBSTEPS + 1 {
            1.0
        } else {
            (t - self.times[a]) / (self.times[b] - self.times[a])
        }
    }

    /// The largest error of `player` on the segment between keys at
    /// candidates `a < b`, over every test time from `a` to `b`. Stops at
    /// the first interval whose error passes `stop_above`.
    pub fn segment_error(&self, a: usize, b: usize, player: Player, stop_above: f64) -> Measured {
        self.segment_error_in(a, b, player, stop_above, &mut Vec::new())
    }

    /// [`Curve::segment_error`] with `scratch` for its working memory.
    fn segment_error_in(
        &self,
        a: usize,
        b: usize,
        player: Player,
        stop_above: f64,
        scratch: &mut Vec<f64>,
    ) -> Measured {
        let w = self.width;
        let played = Played::new(self.property, player, self.key(a), self.key(b));
        let ta = self.times[a];
        let points = SUBSTEPS + 2;
        scratch.clear();
        scratch.resize((points + 1) * w, 0.0);
        let (d, p) = scratch.split_at_mut(points * w);
        // Errors are compared raw and converted once.
        let stop_raw = to_raw(self.property, stop_above);
        let mut worst = Measured { error: 0.0, time: ta };
        for i in a..b {
            for k in 0..points {
                let (t, r) = self.reference(i, k);
                played.at(self.parameter(a, b, i, k, t), p);
                let dk = &mut d[k * w..(k + 1) * w];
                // Rotations: the reference's sign on the played side.
                let flip =
                    self.property == Property::Rotation && r.iter().zip(&*p).map(|(x, y)| x * y).sum::<f64>() < 0.0;
                for ((o, &r), &p) in dk.iter_mut().zip(r).zip(&*p) {
                    *o = if flip { -r - p } else { r - p };
                }
            }
            let mut second = 0.0f64;
            for k in 1..points - 1 {
                let s: f64 = (0..w)
                    .map(|j| {
                        let x = d[(k - 1) * w + j] - 2.0 * d[k * w + j] + d[(k + 1) * w + j];
                        x * x
                    })
                    .sum();
                second = second.max(s.sqrt());
            }
            let remainder = second / 4.0;
            for k in 0..points {
                let (t, r) = self.reference(i, k);
                let error = raw_error(self.property, r, &d[k * w..(k + 1) * w], remainder);
                worst = worst.max(Measured { error, time: t });
            }
            if worst.error > stop_raw {
                break;
            }
        }
        Measured {
            error: from_raw(self.property, worst.error),
            ..worst
        }
    }

    /// The largest error of `player` over the whole curve when keys are kept
    /// at the candidates `kept` (increasing, from the first candidate to the
    /// last).
    pub fn error(&self, kept: &[usize], player: Player) -> Measured {
        let scratch = &mut Vec::new();
        kept.windows(2).fold(Measured::default(), |m, w| {
            m.max(self.segment_error_in(w[0], w[1], player, f64::INFINITY, scratch))
        })
    }

    /// The test points of the curve in time order: for each interval its
    /// start candidate and its [`SUBSTEPS`] inner times, then the last
    /// candidate; `(n − 1)·(SUBSTEPS + 1) + 1` points for `n` candidates.
    fn points(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        let n = self.count();
        (0..n.saturating_sub(1))
            .flat_map(|i| (0..=SUBSTEPS).map(move |k| (i, k)))
            .chain((n > 0).then(|| (n.saturating_sub(2), if n > 1 { SUBSTEPS + 1 } else { 0 })))
    }

    fn fits(&self, a: usize, b: usize, bound: f64, players: Players, scratch: &mut Vec<f64>) -> bool {
        players
            .list()
            .iter()
            .all(|&player| self.segment_error_in(a, b, player, bound, scratch).error <= bound)
    }
}

/// The times of the test points of a curve on candidates `times`, in the
/// order of [`reference_points`].
pub fn point_times(times: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(times.len() * (SUBSTEPS + 1));
    for w in times.windows(2) {
        out.push(w[0]);
        out.extend((1..=SUBSTEPS).map(|k| substep_time(w[0], w[1], k)));
    }
    out.extend(times.last());
    out
}

/// The reference at every test point of `curve`, `width` scalars each, in
/// time order (each interval's start candidate and inner times, then the
/// last candidate).
pub fn reference_points(curve: &Curve) -> Vec<f64> {
    curve
        .points()
        .flat_map(|(i, k)| curve.reference(i, k).1.iter().copied())
        .collect()
}

/// What `player` shows of the keys `kept` of `curve` at every test point,
/// in the order of [`reference_points`].
pub fn played_points(curve: &Curve, kept: &[usize], player: Player) -> Vec<f64> {
    let w = curve.width;
    let mut out = Vec::new();
    let mut p = vec![0.0; w];
    let mut segment = 0;
    let mut played = None;
    for (i, k) in curve.points() {
        while segment + 2 < kept.len() && kept[segment + 1] <= i {
            segment += 1;
            played = None;
        }
        if kept.len() < 2 {
            out.extend_from_slice(curve.key(kept[0]));
            continue;
        }
        let (a, b) = (kept[segment], kept[segment + 1]);
        let played = played.get_or_insert_with(|| Played::new(curve.property, player, curve.key(a), curve.key(b)));
        let (t, _) = curve.reference(i, k);
        played.at(curve.parameter(a, b, i, k, t), &mut p);
        out.extend_from_slice(&p);
    }
    out
}

/// The candidates to keep as keys: the first and the last, and between
/// them, greedily, the furthest candidate from the last kept key at which
/// every player of `players` still stays within `bound` of the reference.
///
/// Fails when even consecutive candidates are further apart than the bound
/// allows (a cubic spline that bends between frames, or a rotation so fast
/// that lerping components between frames is off by more than the bound).
pub fn reduce(curve: &Curve, bound: f64, players: Players) -> Result<Vec<usize>, Unmet> {
    let n = curve.count();
    let mut kept = vec![0];
    let mut a = 0;
    let scratch = &mut Vec::new();
    while a + 1 < n {
        if !curve.fits(a, a + 1, bound, players, scratch) {
            let (player, measured) = players
                .list()
                .iter()
                .map(|&p| (p, curve.segment_error(a, a + 1, p, f64::INFINITY)))
                .max_by(|x, y| x.1.error.total_cmp(&y.1.error))
                .expect("at least one player");
            return Err(Unmet {
                property: curve.property,
                t0: curve.times[a],
                t1: curve.times[a + 1],
                player,
                measured,
                bound,
            });
        }
        let mut good = a + 1;
        let mut bad = n;
        let mut step = 2;
        while good + 1 < n {
            let b = (a + step).min(n - 1);
            if curve.fits(a, b, bound, players, scratch) {
                good = b;
                step *= 2;
            } else {
                bad = b;
                break;
            }
        }
        while bad - good > 1 && good + 1 < n {
            let mid = good + (bad - good) / 2;
            if curve.fits(a, mid, bound, players, scratch) {
                good = mid;
            } else {
                bad = mid;
            }
        }
        kept.push(good);
        a = good;
    }
    Ok(kept)
}

#[cfg(test)]
// The standard library's functions are the independent reference here.
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// A curve of `f` at candidates `times`, keys rounded to float32.
    struct Owned {
        property: Property,
        width: usize,
        times: Vec<f64>,
        keys: Vec<f64>,
        exact: Vec<f64>,
        between: Vec<f64>,
    }

    impl Owned {
        fn new(property: Property, width: usize, times: Vec<f64>, f: impl Fn(f64) -> Vec<f64>) -> Owned {
            let exact: Vec<f64> = times.iter().flat_map(|&t| f(t)).collect();
            let keys = exact.iter().map(|&v| v as f32 as f64).collect();
            let between = substep_times(&times).into_iter().flat_map(&f).collect();
            Owned {
                property,
                width,
                times,
                keys,
                exact,
                between,
            }
        }

        fn curve(&self) -> Curve<'_> {
            Curve {
                property: self.property,
                width: self.width,
                times: &self.times,
                keys: &self.keys,
                exact: &self.exact,
                between: &self.between,
            }
        }
    }

    fn frames(n: usize, fps: f64) -> Vec<f64> {
        (0..n).map(|k| k as f64 / fps).collect()
    }

    /// Constant angular speed about one axis: `deg_per_s` degrees a second.
    fn spin(deg_per_s: f64) -> impl Fn(f64) -> Vec<f64> {
        move |t: f64| {
            DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 2.0) / 3.0, (deg_per_s * t).to_radians())
                .to_array()
                .to_vec()
        }
    }

    #[test]
    fn a_uniform_spin_needs_only_its_ends_for_slerp_players() {
        // Slerp players reproduce a constant-speed arc from its ends, while
        // component lerp needs keys close enough for the arc's sag.
        let c = Owned::new(Property::Rotation, 4, frames(61, 30.0), spin(90.0));
        assert_eq!(reduce(&c.curve(), 0.01, Players::Slerp).unwrap(), vec![0, 60]);
        let both = reduce(&c.curve(), 0.01, Players::Both).unwrap();
        assert!(both.len() > 2, "{both:?}");
        assert!(c.curve().error(&both, Player::Lerp).error <= 0.01);
    }

    #[test]
    fn nlerp_error_is_bounded_by_the_measure() {
        // Between keys θ apart, normalised lerp sits at angle
        // atan2(u sin φ, 1 − u + u cos φ) of the 3-sphere (φ = θ/2) where
        // slerp sits at uφ. The largest gap, found on a fine grid, must not
        // exceed what the test points and the remainder give, nor be far below.
        for deg in [2.0, 20.0, 90.0] {
            let phi = f64::to_radians(deg) / 2.0;
            let sag = (0..=10_000)
                .map(|j| {
                    let u = j as f64 / 10_000.0;
                    let a = (u * phi.sin()).atan2(1.0 - u + u * phi.cos());
                    (2.0 * (u * phi - a).abs()).to_degrees()
                })
                .fold(0.0, f64::max);
            let c = Owned::new(Property::Rotation, 4, vec![0.0, 1.0], spin(deg));
            let measured = c.curve().segment_error(0, 1, Player::Lerp, f64::INFINITY);
            assert!(
                measured.error >= sag && measured.error <= sag * 1.6,
                "{deg}°: {} vs {sag}",
                measured.error
            );
            assert!(c.curve().segment_error(0, 1, Player::Slerp, f64::INFINITY).error < 1e-5);
        }
    }

    #[test]
    fn corners_of_the_reference_are_kept() {
        // A translation that goes out and back: the turn must stay a key,
        // the straight parts need none.
        let f = |t: f64| vec![1.0 - (t - 1.0).abs(), 0.0, 0.0];
        let c = Owned::new(Property::Translation, 3, frames(61, 30.0), f);
        assert_eq!(reduce(&c.curve(), 1e-4, Players::Both).unwrap(), vec![0, 30, 60]);
    }

    #[test]
    fn the_bound_holds_between_test_times() {
        // A curve that bends between candidates (a sine in translation):
        // measured on a grid 50 times finer than the test times, the kept
        // keys' error stays within the bound.
        let f = |t: f64| vec![(3.0 * t).sin(), 0.5 * (2.0 * t).cos(), 0.0];
        let times = frames(901, 300.0);
        let c = Owned::new(Property::Translation, 3, times.clone(), f);
        for bound in [1e-2, 1e-3, 1e-4] {
            let kept = reduce(&c.curve(), bound, Players::Both).unwrap();
            let mut worst = 0.0f64;
            for w in kept.windows(2) {
                let (ta, tb) = (times[w[0]], times[w[1]]);
                let (ka, kb) = (&c.keys[w[0] * 3..w[0] * 3 + 3], &c.keys[w[1] * 3..w[1] * 3 + 3]);
                for j in 0..=1000 {
                    let u = j as f64 / 1000.0;
                    let t = ta + (tb - ta) * u;
                    let e = f(t);
                    let d: f64 = (0..3).map(|k| (e[k] - (ka[k] + (kb[k] - ka[k]) * u)).powi(2)).sum();
                    worst = worst.max(d.sqrt());
                }
            }
            assert!(worst <= bound, "bound {bound}: {worst}");
            assert!(worst >= bound * 0.3, "bound {bound}: {worst} (keys kept needlessly)");
        }
    }

    #[test]
    fn an_unmeetable_bound_names_the_interval() {
        // 900°/s between frames 1/30 s apart: lerp sags by 0.06° per frame.
        let c = Owned::new(Property::Rotation, 4, frames(4, 30.0), spin(900.0));
        let e = reduce(&c.curve(), 0.01, Players::Both).unwrap_err();
        assert_eq!((e.player, e.t0), (Player::Lerp, 0.0));
        assert!(e.measured.error > 0.01);
        assert!(reduce(&c.curve(), 0.01, Players::Slerp).is_ok());
    }

    #[test]
    fn constant_channels_keep_their_ends() {
        let c = Owned::new(Property::Scale, 3, frames(100, 30.0), |_| vec![2.0, 2.0, 2.0]);
        assert_eq!(reduce(&c.curve(), 0.0, Players::Both).unwrap(), vec![0, 99]);
        let one = Owned::new(Property::Scale, 3, vec![0.5], |_| vec![1.0, 1.0, 1.0]);
        assert_eq!(reduce(&one.curve(), 0.0, Players::Both).unwrap(), vec![0]);
    }

    #[test]
    fn scale_error_is_relative_and_weights_absolute() {
        let r = [2.0, 0.0, 0.0];
        assert!((error_of(Property::Scale, &r, &[0.002, 0.0, 0.0], 0.0) - 1e-3).abs() < 1e-15);
        assert_eq!(error_of(Property::Weights, &[0.5, 0.1], &[0.01, -0.02], 0.0), 0.02);
        // A rotation a quarter turn off is 90°.
        let q = DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2);
        let d = (DQuat::IDENTITY - q).to_array();
        assert!((error_of(Property::Rotation, &[0.0, 0.0, 0.0, 1.0], &d, 0.0) - 90.0).abs() < 1e-12);
    }

    /// The largest error, found on 200 steps per kept segment, of `player`
    /// playing the keys `kept` of `c` against `f`: rotation angle in degrees,
    /// by glam's slerp or by normalised component lerp.
    fn fine_error(c: &Owned, kept: &[usize], player: Player, f: &dyn Fn(f64) -> Vec<f64>) -> f64 {
        let mut worst = 0.0f64;
        for w in kept.windows(2) {
            let (ta, tb) = (c.times[w[0]], c.times[w[1]]);
            let (p, q) = (
                DQuat::from_slice(&c.keys[4 * w[0]..]),
                DQuat::from_slice(&c.keys[4 * w[1]..]),
            );
            for j in 0..=200 {
                let u = j as f64 / 200.0;
                let played = match player {
                    Player::Slerp => p.normalize().slerp(q.normalize(), u),
                    Player::Lerp => (p * (1.0 - u) + q * u).normalize(),
                };
                let exact = DQuat::from_slice(&f(ta + (tb - ta) * u));
                worst = worst.max(crate::math::quat::angle_between(played, exact).to_degrees());
            }
        }
        worst
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        #[test]
        fn reduced_rotations_hold_the_bound_for_both_players(
            axes in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0, 0.2f64..1.0, -170.0f64..170.0), 2..6),
            steps in proptest::collection::vec(0.05f64..0.6, 5),
            bound in 0.02f64..2.0,
        ) {
            // A LINEAR rotation track with random keys and key times, on a
            // 30 fps grid plus its key times, as the model reduces it.
            let keys: Vec<DQuat> = axes
                .iter()
                .map(|&(x, y, z, deg)| DQuat::from_axis_angle(DVec3::new(x, y, z).normalize(), deg.to_radians()))
                .collect();
            let mut key_times = vec![0.0];
            for s in steps.iter().take(keys.len() - 1) {
                key_times.push(key_times.last().unwrap() + s);
            }
            let values: Vec<f64> = keys.iter().flat_map(|q| q.to_array()).collect();
            let track = crate::track::Track::new(Property::Rotation, crate::track::Interpolation::Linear, 4, key_times.clone(), values).unwrap();
            let end = *key_times.last().unwrap();
            let mut times: Vec<f64> = (0..).map(|k| k as f64 / 30.0).take_while(|&t| t < end).collect();
            times.extend(&key_times);
            times.sort_by(f64::total_cmp);
            times.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
            let eval = |t: f64| {
                let mut out = Vec::new();
                track.sample_into(&[t], crate::track::Space::Euclidean, &mut out).unwrap();
                out
            };
            let mut c = Owned::new(Property::Rotation, 4, times, eval);
            crate::track::make_sign_continuous(&mut c.keys);
            match reduce(&c.curve(), bound, Players::Both) {
                Ok(kept) => {
                    for player in [Player::Slerp, Player::Lerp] {
                        let e = fine_error(&c, &kept, player, &eval);
                        proptest::prop_assert!(e <= bound, "{player:?}: {e} > {bound}");
                    }
                }
                Err(unmet) => {
                    // Every candidate as a key is off by more than the bound
                    // allows, as far as the measure can tell: it is an upper
                    // bound, up to about 1.5 times the true error on one
                    // interval of a strongly curved difference.
                    let all: Vec<usize> = (0..c.times.len()).collect();
                    let e = fine_error(&c, &all, unmet.player, &eval);
                    proptest::prop_assert!(e > bound / 1.6, "refused, but every candidate is within {e} of {bound}");
                }
            }
        }
    }
}
