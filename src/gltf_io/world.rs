//! The node hierarchy, and how a world-space error limit on node origins
//! becomes a limit per channel.
//!
//! A node's world origin is moved, to first order, by errors of its own
//! translation and of every ancestor's translation, rotation and scale:
//!
//! - a translation error `δ` of node `a` (in its parent's space) moves `a`
//!   and everything below it by at most `σ_max(W_parent) · δ`;
//! - a rotation error `ε` (radians) of `a` turns everything below it about
//!   `a`'s origin: a descendant at world distance `r` from it moves by at
//!   most `2 sin(ε/2) · κ(W_parent) · r ≤ ε · κ · r`, with `κ` the ratio of
//!   the largest to the smallest stretch of the parent's world transform
//!   (1 without non-uniform scale);
//! - a scale error `e` relative to `|s|` moves such a descendant by at most
//!   `e · κ · (|s| / min |sᵢ|) · r`.
//!
//! The limit `E` is shared out along every chain from a root to a node:
//! node `a` gets `E / K_a`, where `K_a` is the length of the longest chain
//! through `a` (so the shares along any chain sum to at most `E`), split
//! evenly over its animated translation, rotation and scale. Reaches `r`,
//! stretches and scale ratios are the largest over the animation's frames,
//! taken 1% larger, and 2% of `E` is kept for second-order terms.

use glam::{DMat3, DMat4, DQuat, DVec3};
use serde_json::Value;

use super::animations::AnimationData;
use super::member::Member;
use super::read::Asset;
use crate::track::Property;

/// A node's rest transform.
#[derive(Debug, Clone, Copy)]
enum Local {
    Matrix(DMat4),
    Trs(DVec3, DQuat, DVec3),
}

/// The nodes of a document as a forest.
struct Forest {
    local: Vec<Local>,
    parent: Vec<Option<usize>>,
    /// Every node reachable from a root, parents before children.
    order: Vec<usize>,
}

fn vec3(v: Option<&Value>, default: DVec3) -> DVec3 {
    let a: Option<Vec<f64>> = v
        .and_then(Value::as_array)
        .map(|a| a.iter().filter_map(Value::as_f64).collect());
    match a.as_deref() {
        Some(&[x, y, z]) => DVec3::new(x, y, z),
        _ => default,
    }
}

impl Forest {
    fn of(asset: &Asset) -> Forest {
        let nodes: &[Value] = asset
            .root
            .member("nodes")
            .and_then(Value::as_array)
            .map_or(&[], Vec::as_slice);
        let n = nodes.len();
        let mut parent = vec![None; n];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
        let local = nodes
            .iter()
            .enumerate()
            .map(|(i, node)| {
                for c in node.member("children").and_then(Value::as_array).into_iter().flatten() {
                    if let Some(c) = c.as_u64().map(|c| c as usize).filter(|&c| c < n && c != i)
                        && parent[c].is_none()
                    {
                        parent[c] = Some(i);
                        children[i].push(c);
                    }
                }
                let m: Option<Vec<f64>> = node
                    .member("matrix")
                    .and_then(Value::as_array)
                    .map(|a| a.iter().filter_map(Value::as_f64).collect());
                match m {
                    Some(m) if m.len() == 16 => Local::Matrix(DMat4::from_cols_slice(&m)),
                    _ => {
                        let r: Option<Vec<f64>> = node
                            .member("rotation")
                            .and_then(Value::as_array)
                            .map(|a| a.iter().filter_map(Value::as_f64).collect());
                        let r = match r.as_deref() {
                            Some(&[x, y, z, w]) => DQuat::from_xyzw(x, y, z, w).normalize(),
                            _ => DQuat::IDENTITY,
                        };
                        Local::Trs(
                            vec3(node.member("translation"), DVec3::ZERO),
                            r,
                            vec3(node.member("scale"), DVec3::ONE),
                        )
                    }
                }
            })
            .collect();
        // Parents before children; a cycle (invalid glTF) is left out.
        let mut order = Vec::with_capacity(n);
        let mut stack: Vec<usize> = (0..n).filter(|&i| parent[i].is_none()).rev().collect();
        while let Some(i) = stack.pop() {
            order.push(i);
            stack.extend(children[i].iter().rev());
        }
        Forest { local, parent, order }
    }
}

/// For each node, the samplers of `anim` that animate its translation,
/// rotation and scale (among those with `values`).
fn animated_slots<T>(anim: &AnimationData, nodes: usize, values: &[Option<T>]) -> Vec<[Option<usize>; 3]> {
    let mut animated: Vec<[Option<usize>; 3]> = vec![[None; 3]; nodes];
    for c in &anim.channels {
        let (Some(node), Some(p)) = (c.node, c.property) else {
            continue;
        };
        let slot = match p {
            Property::Translation => 0,
            Property::Rotation => 1,
            Property::Scale => 2,
            _ => continue,
        };
        if node < nodes && values.get(c.sampler).is_some_and(Option::is_some) {
            animated[node][slot] = Some(c.sampler);
        }
    }
    animated
}

impl Forest {
    /// The local transform of node `i` with the values `value(node, slot,
    /// width)` gives where it gives one, the rest transform elsewhere; and
    /// its scale, when it has one.
    fn local<'v>(&self, i: usize, value: &impl Fn(usize, usize, usize) -> Option<&'v [f64]>) -> (DMat4, Option<DVec3>) {
        match self.local[i] {
            Local::Matrix(m) => (m, None),
            Local::Trs(tr, r, s) => {
                let tr = value(i, 0, 3).map_or(tr, DVec3::from_slice);
                let r = value(i, 1, 4).map_or(r, |q| DQuat::from_slice(q).normalize());
                let s = value(i, 2, 3).map_or(s, DVec3::from_slice);
                (DMat4::from_scale_rotation_translation(s, r, tr), Some(s))
            }
        }
    }

    /// World transforms of every node, into `world`, with the local values
    /// of [`Forest::local`].
    fn worlds<'v>(&self, value: impl Fn(usize, usize, usize) -> Option<&'v [f64]>, world: &mut Vec<DMat4>) {
        world.clear();
        world.resize(self.local.len(), DMat4::IDENTITY);
        for &i in &self.order {
            world[i] = self.parent[i].map_or(DMat4::IDENTITY, |p| world[p]) * self.local(i, &value).0;
        }
    }
}

/// Measures how far node origins in world space are from where the
/// reference puts them, at the test points of [`crate::reduce`]: for each
/// interval between candidates, the largest distance at its
/// `SUBSTEPS + 2` points plus a quarter of the largest second difference
/// of the displacement, as for channels.
pub(crate) struct WorldCheck {
    forest: Forest,
    animated: Vec<[Option<usize>; 3]>,
    /// Test points.
    points: usize,
    /// Reference origins, nodes per point.
    reference: Vec<DVec3>,
}

impl WorldCheck {
    /// `reference[s]`: sampler `s`'s reference values at every test point
    /// ([`crate::reduce::reference_points`]) of a grid of `candidates`.
    pub(crate) fn new(
        asset: &Asset,
        anim: &AnimationData,
        candidates: usize,
        reference: &[Option<Vec<f64>>],
    ) -> WorldCheck {
        let forest = Forest::of(asset);
        let animated = animated_slots(anim, forest.local.len(), reference);
        let points = candidates.saturating_sub(1) * (crate::reduce::SUBSTEPS + 1) + 1;
        let mut check = WorldCheck {
            forest,
            animated,
            points,
            reference: Vec::new(),
        };
        check.reference = check.origins_all(reference);
        check
    }

    /// The per-channel limits `limit` gives, for the samplers evaluated at
    /// `times` candidates: `values[s]`, sampler `s`'s values there (see
    /// [`channel_limits`]).
    pub(crate) fn channel_limits(&self, times: usize, values: &[Option<&[f64]>], limit: f64) -> Vec<Option<f64>> {
        channel_limits(&self.forest, &self.animated, times, values, limit)
    }

    fn origins_all(&self, values: &[Option<Vec<f64>>]) -> Vec<DVec3> {
        let n = self.forest.local.len();
        let mut all = Vec::with_capacity(n * self.points);
        let mut world = Vec::new();
        for j in 0..self.points {
            self.forest.worlds(
                |i, slot, w| {
                    let s = self.animated[i][slot]?;
                    values.get(s)?.as_ref().map(|v| &v[j * w..(j + 1) * w])
                },
                &mut world,
            );
            all.extend(world.iter().map(|m| m.w_axis.truncate()));
        }
        all
    }

    /// The largest distance of a node origin, with its remainder, when the
    /// samplers play `played` (values at every test point; `None` for a
    /// sampler that keeps its reference).
    pub(crate) fn error(&self, played: &[Option<Vec<f64>>]) -> f64 {
        let n = self.forest.local.len();
        if n == 0 {
            return 0.0;
        }
        let got = self.origins_all(played);
        let d = |j: usize, i: usize| got[j * n + i] - self.reference[j * n + i];
        let step = crate::reduce::SUBSTEPS + 1;
        let mut worst = 0.0f64;
        for i in 0..n {
            if self.points == 1 {
                worst = worst.max(d(0, i).length());
                continue;
            }
            for start in (0..self.points - 1).step_by(step) {
                let mut far = 0.0f64;
                let mut second = 0.0f64;
                for j in start..=start + step {
                    far = far.max(d(j, i).length());
                    if j > start && j < start + step {
                        second = second.max((d(j - 1, i) - 2.0 * d(j, i) + d(j + 1, i)).length());
                    }
                }
                worst = worst.max(far + second / 4.0);
            }
        }
        worst
    }
}

/// Largest and smallest stretch of a linear map (its singular values),
/// from the eigenvalues of `mᵀm` in closed form, widened by 10⁻⁹ for
/// rounding: the first is an upper bound, the second a lower one.
fn stretch(m: DMat3) -> (f64, f64) {
    let a = m.transpose() * m;
    let (a00, a11, a22) = (a.x_axis.x, a.y_axis.y, a.z_axis.z);
    let (a01, a02, a12) = (a.y_axis.x, a.z_axis.x, a.z_axis.y);
    let p1 = a01 * a01 + a02 * a02 + a12 * a12;
    let (hi, lo) = if p1 == 0.0 {
        (a00.max(a11).max(a22), a00.min(a11).min(a22))
    } else {
        let q = (a00 + a11 + a22) / 3.0;
        let p2 = (a00 - q).powi(2) + (a11 - q).powi(2) + (a22 - q).powi(2) + 2.0 * p1;
        let p = (p2 / 6.0).sqrt();
        let b = (a - DMat3::from_diagonal(DVec3::splat(q))) * (1.0 / p);
        let phi = libm::acos((b.determinant() / 2.0).clamp(-1.0, 1.0)) / 3.0;
        let e1 = q + 2.0 * p * libm::cos(phi);
        let e3 = q + 2.0 * p * libm::cos(phi + 2.0 * std::f64::consts::FRAC_PI_3);
        (e1, e3)
    };
    let hi = hi.max(0.0).sqrt() * (1.0 + 1e-9);
    let lo = lo.max(0.0).sqrt() * (1.0 - 1e-9);
    if hi.is_finite() { (hi, lo) } else { (f64::INFINITY, 0.0) }
}

/// The per-channel limits a world-space limit `limit` on node origins
/// gives, for the samplers (animating nodes as `animated` says) evaluated
/// at `times` candidates: `values[s]` holds
/// sampler `s`'s values at every time (resampled translation, rotation and
/// scale samplers of nodes; `None` for others). Returns, per sampler, the
/// limit in its property's unit ([`crate::reduce::Bounds`]), or `None` when
/// the world limit does not constrain it.
fn channel_limits(
    forest: &Forest,
    animated: &[[Option<usize>; 3]],
    times: usize,
    values: &[Option<&[f64]>],
    limit: f64,
) -> Vec<Option<f64>> {
    let n = forest.local.len();
    // Reach of every node, stretch of its parent's world transform, and
    // the ratio |s| / min |sᵢ| of its scale, each the largest over time.
    let mut reach = vec![0.0f64; n];
    let mut parent_max = vec![0.0f64; n];
    let mut parent_kappa = vec![0.0f64; n];
    let mut scale_ratio = vec![0.0f64; n];
    let mut world = Vec::new();
    for t in 0..times {
        let value = |i: usize, k: usize, w: usize| {
            animated[i][k]
                .and_then(|s| values.get(s).copied().flatten())
                .map(|v| &v[t * w..(t + 1) * w])
        };
        forest.worlds(value, &mut world);
        for &i in &forest.order {
            if let (_, Some(s)) = forest.local(i, &value) {
                let abs = s.abs();
                let ratio = if abs.min_element() > 0.0 {
                    s.length() / abs.min_element()
                } else {
                    f64::INFINITY
                };
                scale_ratio[i] = scale_ratio[i].max(ratio);
            }
            let parent = forest.parent[i].map_or(DMat4::IDENTITY, |p| world[p]);
            let (hi, lo) = stretch(DMat3::from_mat4(parent));
            parent_max[i] = parent_max[i].max(hi);
            parent_kappa[i] = parent_kappa[i].max(if lo > 0.0 { hi / lo } else { f64::INFINITY });
        }
        for &d in &forest.order {
            let pd = world[d].w_axis.truncate();
            let mut a = forest.parent[d];
            while let Some(i) = a {
                reach[i] = reach[i].max((pd - world[i].w_axis.truncate()).length());
                a = forest.parent[i];
            }
        }
    }
    // The longest chain through each node: its depth plus its height.
    let mut depth = vec![0usize; n];
    for &i in &forest.order {
        depth[i] = forest.parent[i].map_or(0, |p| depth[p] + 1);
    }
    let mut height = vec![0usize; n];
    for &i in forest.order.iter().rev() {
        if let Some(p) = forest.parent[i] {
            height[p] = height[p].max(height[i] + 1);
        }
    }
    let mut limits = vec![None; values.len()];
    for i in 0..n {
        let count = animated[i].iter().flatten().count();
        if count == 0 {
            continue;
        }
        let share = 0.98 * limit / ((depth[i] + height[i] + 1) * count) as f64;
        let r = 1.01 * reach[i] * parent_kappa[i];
        let bound = |k: usize| -> Option<f64> {
            match k {
                0 => Some(share / parent_max[i].max(f64::MIN_POSITIVE)),
                1 if r > 0.0 => Some((share / r).to_degrees()),
                2 if r > 0.0 => Some(share / (r * scale_ratio[i])),
                _ => None,
            }
        };
        for (k, sampler) in animated[i].iter().enumerate() {
            if let Some(s) = *sampler {
                limits[s] = bound(k).map(|b| if b.is_finite() { b } else { 0.0 });
            }
        }
    }
    limits
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stretch_bounds_singular_values() {
        let m = DMat3::from_diagonal(DVec3::new(2.0, 1.0, 0.5));
        let r = DMat3::from_quat(DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 2.0) / 3.0, 0.7));
        for (m, want) in [
            (r * m * r.transpose(), (2.0, 0.5)),
            (r * m, (2.0, 0.5)),
            (DMat3::from_diagonal(DVec3::splat(3.0)), (3.0, 3.0)),
            (r, (1.0, 1.0)),
        ] {
            let (hi, lo) = stretch(m);
            assert!(hi >= want.0 && hi - want.0 < 1e-8, "{hi} vs {}", want.0);
            assert!(lo <= want.1 && want.1 - lo < 1e-8, "{lo} vs {}", want.1);
        }
    }
}
