//! How far a file with fewer keys plays from the curve of its source, as
//! two kinds of players show it, written independently of the crate: the
//! source is evaluated by [`RefChannel::evaluate`] (the specification's
//! formulas), the reduced file as a slerp player (the same evaluation of
//! its LINEAR keys) and as a player that lerps the four components and
//! normalises, and world positions go through the node hierarchy with the
//! gltf crate's rest transforms and glam's matrices.
//!
//! Errors are measured at every key time of both files, every frame of the
//! grid, and `STEPS − 1` times inside each interval between those.

use std::collections::BTreeMap;
use std::path::Path;

use glam::{DMat4, DQuat, DVec3};
use gltf::animation::{Interpolation, Property};

use super::{Loaded, RefChannel, expected_grid, load};

/// Sub-intervals between consecutive test times.
pub const STEPS: usize = 8;

/// The two kinds of players.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Player {
    Slerp,
    Lerp,
}

/// The largest error found for each player.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Pair {
    pub slerp: f64,
    pub lerp: f64,
}

impl Pair {
    fn add(&mut self, player: Player, e: f64) {
        let slot = match player {
            Player::Slerp => &mut self.slerp,
            Player::Lerp => &mut self.lerp,
        };
        *slot = slot.max(if e.is_nan() { f64::INFINITY } else { e });
    }

    pub fn max(&self) -> f64 {
        self.slerp.max(self.lerp)
    }
}

/// What [`measure`] found.
#[derive(Debug, Clone, Default)]
pub struct Measured {
    /// Per property: the largest error over the channels, per player.
    /// Rotation in degrees, translation in units, scale relative to the
    /// scale's length, weights absolute.
    pub by_property: BTreeMap<&'static str, Pair>,
    /// The largest world-space distance of a node origin.
    pub world: Pair,
    /// Keys of the non-STEP channels of the reduced file.
    pub keys: usize,
}

pub fn property_name(p: Property) -> &'static str {
    match p {
        Property::Rotation => "rotation",
        Property::Translation => "translation",
        Property::Scale => "scale",
        Property::MorphTargetWeights => "weights",
    }
}

/// What a player of `channel` (a file's LINEAR or STEP channel) shows at `t`.
fn play(channel: &RefChannel, player: Player, t: f64) -> Vec<f64> {
    if player == Player::Slerp
        || channel.property != Property::Rotation
        || channel.interpolation != Interpolation::Linear
    {
        return channel.evaluate(t);
    }
    let n = channel.times.len();
    if t <= channel.times[0] || n == 1 {
        return channel.evaluate(t);
    }
    if t >= channel.times[n - 1] {
        return channel.evaluate(t);
    }
    let i = channel.times.partition_point(|&k| k <= t) - 1;
    let u = (t - channel.times[i]) / (channel.times[i + 1] - channel.times[i]);
    let (a, b) = (channel.key(i), channel.key(i + 1));
    let q = DQuat::from_xyzw(
        a[0] + (b[0] - a[0]) * u,
        a[1] + (b[1] - a[1]) * u,
        a[2] + (b[2] - a[2]) * u,
        a[3] + (b[3] - a[3]) * u,
    );
    let len = q.length();
    if len < 1e-12 {
        return vec![f64::NAN; 4];
    }
    (q / len).to_array().to_vec()
}

/// The error of `got` against `want` for `property`.
pub fn error(property: Property, want: &[f64], got: &[f64]) -> f64 {
    let norm = |v: &mut dyn Iterator<Item = f64>| v.map(|x| x * x).sum::<f64>().sqrt();
    match property {
        Property::Rotation => {
            let (a, b) = (DQuat::from_slice(want), DQuat::from_slice(got));
            let b = if a.dot(b) < 0.0 { -b } else { b };
            (4.0 * (a - b).length().atan2((a + b).length())).to_degrees()
        }
        Property::Translation => norm(&mut want.iter().zip(got).map(|(a, b)| a - b)),
        Property::Scale => {
            let d = norm(&mut want.iter().zip(got).map(|(a, b)| a - b));
            if d == 0.0 {
                0.0
            } else {
                d / norm(&mut want.iter().copied())
            }
        }
        Property::MorphTargetWeights => want.iter().zip(got).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max),
    }
}

/// The nodes as a forest: rest transforms, parents, parents-first order.
struct Forest {
    rest: Vec<(DVec3, DQuat, DVec3, Option<DMat4>)>,
    parent: Vec<Option<usize>>,
    order: Vec<usize>,
}

impl Forest {
    fn of(file: &Loaded) -> Forest {
        let n = file.doc.nodes().count();
        let mut parent = vec![None; n];
        let mut rest = Vec::with_capacity(n);
        for node in file.doc.nodes() {
            for c in node.children() {
                parent[c.index()] = Some(node.index());
            }
            let tr = match node.transform() {
                gltf::scene::Transform::Matrix { matrix } => {
                    let m = DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from)));
                    (DVec3::ZERO, DQuat::IDENTITY, DVec3::ONE, Some(m))
                }
                gltf::scene::Transform::Decomposed {
                    translation,
                    rotation,
                    scale,
                } => (
                    DVec3::from_array(translation.map(f64::from)),
                    DQuat::from_array(rotation.map(f64::from)).normalize(),
                    DVec3::from_array(scale.map(f64::from)),
                    None,
                ),
            };
            rest.push(tr);
        }
        let mut order = Vec::new();
        let mut depth_first: Vec<usize> = (0..n).filter(|&i| parent[i].is_none()).collect();
        while let Some(i) = depth_first.pop() {
            order.push(i);
            depth_first.extend(file.doc.nodes().nth(i).unwrap().children().map(|c| c.index()));
        }
        Forest { rest, parent, order }
    }

    /// World origins of every node, with the local values `animated` gives
    /// for (node, property).
    fn origins(&self, animated: &BTreeMap<(usize, &'static str), Vec<f64>>) -> Vec<DVec3> {
        let mut world = vec![DMat4::IDENTITY; self.rest.len()];
        for &i in &self.order {
            let (t, r, s, m) = self.rest[i];
            let local = m.unwrap_or_else(|| {
                let get = |p: &'static str| animated.get(&(i, p));
                let t = get("translation").map_or(t, |v| DVec3::from_slice(v));
                let r = get("rotation").map_or(r, |v| DQuat::from_slice(v).normalize());
                let s = get("scale").map_or(s, |v| DVec3::from_slice(v));
                DMat4::from_scale_rotation_translation(s, r, t)
            });
            world[i] = self.parent[i].map_or(DMat4::IDENTITY, |p| world[p]) * local;
        }
        world.iter().map(|m| m.w_axis.truncate()).collect()
    }
}

/// Test times for animation `a`: every key time of both files' channels,
/// the grid at `rate`, and `STEPS − 1` times inside each interval.
fn test_times(ins: &[RefChannel], outs: &[RefChannel], rate: (f64, f64)) -> Vec<f64> {
    let t0 = ins.iter().map(|c| c.times[0]).fold(f64::INFINITY, f64::min);
    let t1 = ins
        .iter()
        .map(|c| *c.times.last().unwrap())
        .fold(f64::NEG_INFINITY, f64::max);
    let mut times: Vec<f64> = expected_grid(t0, t1, rate.0, rate.1);
    for c in ins.iter().chain(outs) {
        times.extend(&c.times);
    }
    times.sort_by(f64::total_cmp);
    times.dedup();
    let mut all = Vec::with_capacity(times.len() * STEPS);
    for w in times.windows(2) {
        all.extend((0..STEPS).map(|k| w[0] + (w[1] - w[0]) * k as f64 / STEPS as f64));
    }
    all.push(*times.last().unwrap());
    all
}

fn non_step_keys(channels: &[RefChannel]) -> usize {
    channels
        .iter()
        .filter(|c| c.interpolation != Interpolation::Step)
        .map(|c| c.times.len())
        .sum()
}

/// Keys of the non-STEP channels of `file`, over its animations (as
/// [`Measured::keys`] counts them).
pub fn key_count(file: &Path) -> usize {
    let loaded = load(file);
    (0..loaded.animation_count())
        .map(|a| non_step_keys(&loaded.channels(a)))
        .sum()
}

/// Measures `reduced` (made from `source`) against the source's curve, as
/// both players play it, per property and in world space, over every
/// animation. `reference`, when given, replaces the source's curve: a file
/// whose LINEAR keys are the dense frames (the curve a reduction to the
/// frame grid is held to, and the Minkowski curve at the frames), played by
/// slerp.
pub fn measure(source: &Path, reduced: &Path, rate: (f64, f64), reference: Option<&Path>) -> Measured {
    let (input, output) = (load(source), load(reduced));
    let dense = reference.map(load);
    let forest = Forest::of(&input);
    let mut m = Measured::default();
    assert_eq!(input.animation_count(), output.animation_count());
    for a in 0..input.animation_count() {
        let (ins, outs) = (input.channels(a), output.channels(a));
        assert_eq!(ins.len(), outs.len(), "{}: animations[{a}]", reduced.display());
        let refs = dense.as_ref().map(|d| d.channels(a));
        for (c, oc) in outs.iter().enumerate() {
            if oc.property == Property::Rotation && oc.interpolation == Interpolation::Linear {
                for k in 1..oc.times.len() {
                    let (p, q) = (DQuat::from_slice(oc.key(k - 1)), DQuat::from_slice(oc.key(k)));
                    assert!(
                        p.dot(q) >= 0.0,
                        "{}: animations[{a}].channels[{c}]: sign flip at key {k}",
                        reduced.display()
                    );
                }
            }
        }
        m.keys += non_step_keys(&outs);
        let times = test_times(&ins, &outs, rate);
        for &t in &times {
            let mut exact = BTreeMap::new();
            let mut played = [BTreeMap::new(), BTreeMap::new()];
            for (c, (ic, oc)) in ins.iter().zip(&outs).enumerate() {
                assert_eq!((ic.node, ic.property), (oc.node, oc.property));
                let want = match &refs {
                    Some(r) => r[c].evaluate(t),
                    None => ic.evaluate(t),
                };
                let name = property_name(ic.property);
                for (k, player) in [Player::Slerp, Player::Lerp].into_iter().enumerate() {
                    let got = play(oc, player, t);
                    m.by_property
                        .entry(name)
                        .or_default()
                        .add(player, error(ic.property, &want, &got));
                    played[k].insert((oc.node, name), got);
                }
                exact.insert((ic.node, name), want);
            }
            let origins = forest.origins(&exact);
            for (k, player) in [Player::Slerp, Player::Lerp].into_iter().enumerate() {
                let got = forest.origins(&played[k]);
                let e = origins
                    .iter()
                    .zip(&got)
                    .map(|(a, b)| (*a - *b).length())
                    .fold(0.0, f64::max);
                m.world.add(player, e);
            }
        }
    }
    m
}
