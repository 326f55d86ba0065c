//! The model's reduction pass: which keys each resampled sampler keeps
//! under [`Reduction`]'s bounds, and, with a world-space bound, how far the
//! per-channel shares of it can be widened while every node's origin still
//! stays within it.

use rayon::prelude::*;

use super::{AnimationFrames, Model, Problem, Problems, ReducedKeys, sampler_error};
use crate::code::Code;
use crate::error::{Error, ErrorKind, Result};
use crate::gltf_io::animations::{AnimationData, SamplerState};
use crate::gltf_io::world::WorldCheck;
use crate::reduce::{self, Curve, Measured, Player, Reduction};
use crate::resample::KeyTimes;
use crate::track::{Interpolation, Plan, Property, RotationReport, make_sign_continuous};

/// A sampler's reference curve and candidate keys, ready to reduce.
pub(super) struct Prepared {
    pub(super) property: Property,
    pub(super) width: usize,
    /// Candidate key values (float32, sign-continuous rotations).
    keys: Vec<f64>,
    /// The reference at the candidates.
    pub(super) exact: Vec<f64>,
    /// The reference between them ([`reduce::SUBSTEPS`] per interval).
    pub(super) between: Vec<f64>,
    sign_flips: usize,
    /// What happened to the track's LINEAR rotation segments.
    report: RotationReport,
}

impl Prepared {
    fn curve<'a>(&'a self, times: &'a [f64]) -> Curve<'a> {
        Curve {
            property: self.property,
            width: self.width,
            times,
            keys: &self.keys,
            exact: &self.exact,
            between: &self.between,
        }
    }
}

/// Largest factor by which the world-space shares are widened.
const MAX_WIDENING: f64 = 1024.0;

/// The search for the widest shares stops when what holds and what does
/// not are this close.
const WIDENING_RATIO: f64 = 1.05;

/// Most reductions of an animation tried in that search.
const MAX_TRIES: usize = 24;

/// Keys per sampler of one try; `None` for samplers not reduced.
type Kept = Vec<Option<std::result::Result<Vec<usize>, reduce::Unmet>>>;

impl Model<'_> {
    /// The keys a reduction keeps for every resampled sampler of animation
    /// `a`, and the samplers whose bound cannot be met.
    pub(super) fn reduce_animation(&mut self, a: usize, reduction: Reduction, problems: &mut Problems) {
        let Some(frames) = self.frames[a].as_ref() else { return };
        let anim = &self.animations[a];
        let this = &*self;
        let prepare = |s: usize| -> Option<Result<Prepared>> {
            anim.samplers[s].resampled()?;
            Some(this.prepare(a, s, &frames.seconds))
        };
        let results: Vec<Option<Result<ReducedKeys>>> = match reduction.bounds.world {
            // One sampler at a time per thread: only those in flight are held.
            None => (0..anim.samplers.len())
                .into_par_iter()
                .map(|s| {
                    let p = prepare(s)?;
                    Some(p.and_then(|p| finish(anim, s, &p, frames, reduction, reduction.bounds.of(p.property), None)))
                })
                .collect(),
            // The world check needs every sampler's curve at once.
            Some(limit) => {
                let prepared: Vec<Option<Result<Prepared>>> =
                    (0..anim.samplers.len()).into_par_iter().map(prepare).collect();
                self.reduce_in_world(anim, frames, &prepared, reduction, limit)
            }
        };
        for (s, result) in results.into_iter().enumerate() {
            match result {
                Some(Ok(keys)) => self.reduced[a][s] = Some(keys),
                Some(Err(e)) => {
                    let code = match e.kind {
                        ErrorKind::Reduction(_) => Code::BoundNotMet,
                        ErrorKind::Channel { .. } | ErrorKind::Track(_) => Code::DegenerateSpline,
                        _ => Code::InvalidAccessor,
                    };
                    problems.push(Problem::new(code, e).on(self.animations[a].channel_of(s)));
                }
                None => {}
            }
        }
        shrink_constant(&mut self.reduced[a]);
    }

    /// The largest errors of a slerp player and of a component-lerp player
    /// of the keys the reduction keeps for sampler `s` of animation `a`, as
    /// the reduction measures them; `None` when it keeps none.
    pub fn reduced_errors(&self, a: usize, s: usize) -> Option<Result<(Measured, Measured)>> {
        let kept = &self.reduced(a, s)?.kept;
        let frames = self.frames(a)?;
        Some(self.prepare(a, s, &frames.seconds).map(|p| {
            let curve = p.curve(&frames.seconds);
            // Keys shrunk to one (constant channels) play as two equal ones.
            let kept = if kept.len() == 1 {
                vec![0, frames.seconds.len() - 1]
            } else {
                kept.clone()
            };
            (curve.error(&kept, Player::Slerp), curve.error(&kept, Player::Lerp))
        }))
    }

    /// The reference curve of sampler `s` of animation `a` at candidate
    /// times `times` (the animation's frames, or those and more) and between
    /// them, and the keys candidates would store.
    pub(super) fn prepare(&self, a: usize, s: usize, times: &[f64]) -> Result<Prepared> {
        let anim = &self.animations[a];
        let track = self.track(a, s).expect("a resampled sampler has a track")?;
        let (plan, report) = track.rotation_plan(self.space_of(a, s));
        let (property, width) = (track.property(), track.width());
        let mut exact = Vec::with_capacity(times.len() * width);
        track
            .sample_segments(&plan, times, &mut exact)
            .map_err(|e| sampler_error(anim, s, e))?;
        let mut keys = exact.clone();
        let sign_flips = if property == Property::Rotation {
            make_sign_continuous(&mut keys)
        } else {
            0
        };
        for v in &mut keys {
            *v = *v as f32 as f64;
        }
        let between = match self.options.key_times {
            // The input's curve between the frames and its key times.
            KeyTimes::FramesAndKeys => {
                let mut between = Vec::new();
                track
                    .sample_segments(&plan, &reduce::substep_times(times), &mut between)
                    .map_err(|e| sampler_error(anim, s, e))?;
                between
            }
            // The dense frames as a slerp player plays them.
            KeyTimes::Frames => reduce::played_between(property, width, times, &keys),
        };
        Ok(Prepared {
            property,
            width,
            keys,
            exact,
            between,
            sign_flips,
            report,
        })
    }

    /// Reduces every sampler of `anim` so that, besides its own bound,
    /// every node origin stays within `limit` in world space.
    ///
    /// Each node channel first gets its share of `limit` from
    /// [`WorldCheck::channel_limits`], which holds by construction but is
    /// cautious (it adds up every worst case at once). The shares are then
    /// scaled by the largest factor for which the origins, measured at every
    /// test time with the same remainder as the channels ([`WorldCheck`]),
    /// stay within `limit` for every player, and every channel meets its
    /// share. With no such factor, the channels that cannot meet theirs are
    /// refused.
    fn reduce_in_world(
        &self,
        anim: &AnimationData,
        frames: &AnimationFrames,
        prepared: &[Option<Result<Prepared>>],
        reduction: Reduction,
        limit: f64,
    ) -> Vec<Option<Result<ReducedKeys>>> {
        let ok = |s: usize| prepared[s].as_ref().and_then(|p| p.as_ref().ok());
        let times = &frames.seconds;
        // STEP node transforms are kept: the same in the reference and as
        // played, at the frames and at the test points.
        let held = self.held_transforms(anim, times);
        let exact: Vec<Option<&[f64]>> = (0..prepared.len())
            .map(|s| {
                ok(s)
                    .map(|p| p.exact.as_slice())
                    .or(held[s].as_ref().map(|h| h.0.as_slice()))
            })
            .collect();
        let reference: Vec<Option<Vec<f64>>> = (0..prepared.len())
            .map(|s| match ok(s) {
                Some(p) => Some(reduce::reference_points(&p.curve(times))),
                None => held[s].as_ref().map(|h| h.1.clone()),
            })
            .collect();
        let check = WorldCheck::new(self.asset, anim, times.len(), &reference);
        let shares = check.channel_limits(frames.seconds.len(), &exact, limit);
        let own = |s: usize| ok(s).map_or(0.0, |p| reduction.bounds.of(p.property));
        let bound_at = |s: usize, widening: f64| shares[s].map_or(own(s), |w| (w * widening).min(own(s)));
        // Keys per sampler at a widening; `None` where a sampler fails.
        let attempt = |widening: f64| -> Kept {
            (0..prepared.len())
                .into_par_iter()
                .map(|s| {
                    let p = ok(s)?;
                    Some(reduce::reduce(
                        &p.curve(times),
                        bound_at(s, widening),
                        reduction.players,
                    ))
                })
                .collect()
        };
        let world_error = |kept: &Kept| -> f64 {
            let mut worst = 0.0f64;
            for &player in reduction.players.list() {
                let played: Vec<Option<Vec<f64>>> = (0..prepared.len())
                    .map(|s| match (ok(s), &kept[s]) {
                        (Some(p), Some(Ok(keys))) => Some(reduce::played_points(&p.curve(times), keys, player)),
                        _ => held[s].as_ref().map(|h| h.1.clone()),
                    })
                    .collect();
                worst = worst.max(check.error(&played));
            }
            worst
        };
        let constrained = |widening: f64| (0..prepared.len()).any(|s| shares[s].is_some_and(|w| w * widening < own(s)));
        let unmet_channel = |kept: &Kept| kept.iter().any(|k| matches!(k, Some(Err(_))));
        // The widest shares that hold: doubling from 1 while they hold (or
        // while a channel cannot meet its share), halving while the origins
        // are off, then bisecting between what holds (or fails a channel)
        // and what leaves the origins off.
        let mut holding: Option<(f64, Kept)> = None;
        let mut failing: Option<(f64, Kept)> = None;
        let (mut below, mut above) = (0.0f64, f64::INFINITY);
        let mut widening = 1.0;
        for _ in 0..MAX_TRIES {
            let kept = attempt(widening);
            if unmet_channel(&kept) {
                below = below.max(widening);
                failing = Some((widening, kept));
                if !constrained(widening) {
                    // Every channel has its own bound already.
                    break;
                }
            } else if world_error(&kept) > limit {
                above = above.min(widening);
            } else {
                let wider = !constrained(widening);
                if holding.as_ref().is_none_or(|h| widening > h.0) {
                    holding = Some((widening, kept));
                }
                if wider {
                    break;
                }
            }
            let low = holding.as_ref().map_or(below, |h| h.0.max(below));
            widening = match (low > 0.0, above.is_finite()) {
                (true, false) if low * 2.0 <= MAX_WIDENING => low * 2.0,
                (true, false) => break,
                (false, true) => above / 2.0,
                (true, true) if above / low > WIDENING_RATIO => (low * above).sqrt(),
                _ => break,
            };
            if widening < 1.0 / MAX_WIDENING {
                break;
            }
        }
        let best = match (holding, failing) {
            (Some(h), _) => h,
            // No shares hold: a channel cannot meet even the widest share
            // the origins allow.
            (None, Some(f)) => f,
            (None, None) => {
                let message = format!(
                    "node origins stay further than the world bound of {limit:e} from the curve whatever share of it each channel gets"
                );
                let error = Error::new(ErrorKind::Reduction(message)).at(anim.pointer());
                // Named once, at the first sampler reduced.
                let first = prepared.iter().position(Option::is_some);
                return (0..prepared.len())
                    .map(|s| (Some(s) == first).then(|| Err(error.clone())))
                    .collect();
            }
        };
        let (widening, kept) = best;
        kept.into_iter()
            .enumerate()
            .map(|(s, k)| {
                let p = match prepared[s].as_ref()? {
                    Ok(p) => p,
                    Err(e) => return Some(Err(e.clone())),
                };
                let bound = bound_at(s, widening);
                let world_bound = shares[s].map(|w| w * widening);
                Some(match k? {
                    Ok(kept) => Ok(keep(p, kept, bound, world_bound)),
                    Err(e) => Err(unmet(anim, s, e, world_bound.is_some_and(|w| w < own(s)))),
                })
            })
            .collect()
    }
}

/// Constant channels (two equal keys, at the first and the last frame) keep
/// only their first key, which players hold over the whole clip, as long as
/// another channel still has keys at both ends, so the clip keeps its
/// length in every player; when all are constant, the first keeps both.
fn shrink_constant(reduced: &mut [Option<ReducedKeys>]) {
    let constant = |r: &ReducedKeys| {
        let w = r.values.len() / r.kept.len().max(1);
        r.kept.len() == 2 && r.values[..w] == r.values[w..]
    };
    let all = reduced.iter().flatten().all(constant);
    let mut spared = false;
    for r in reduced.iter_mut().flatten() {
        if constant(r) {
            if all && !spared {
                spared = true;
                continue;
            }
            let w = r.values.len() / 2;
            r.kept.truncate(1);
            r.values.truncate(w);
        }
    }
}

impl Model<'_> {
    /// The STEP node transforms of `anim`, which are kept as they are: per
    /// sampler, the values at `times` and at their test points
    /// ([`reduce::point_times`]).
    pub(super) fn held_transforms(&self, anim: &AnimationData, times: &[f64]) -> Vec<Option<(Vec<f64>, Vec<f64>)>> {
        let points = reduce::point_times(times);
        anim.samplers
            .iter()
            .map(|sampler| {
                let SamplerState::Kept(Some(source)) = &sampler.state else {
                    return None;
                };
                let transform = matches!(
                    source.property(),
                    Property::Translation | Property::Rotation | Property::Scale
                );
                if source.interpolation() != Interpolation::Step || !transform {
                    return None;
                }
                let track = source.load(self.asset).ok()?;
                let (mut at_times, mut at_points) = (Vec::new(), Vec::new());
                track.sample_segments(&Plan::OnDemand, times, &mut at_times).ok()?;
                track.sample_segments(&Plan::OnDemand, &points, &mut at_points).ok()?;
                Some((at_times, at_points))
            })
            .collect()
    }
}

/// Reduces `p`, sampler `s` of `anim`, to `bound`.
fn finish(
    anim: &AnimationData,
    s: usize,
    p: &Prepared,
    frames: &AnimationFrames,
    reduction: Reduction,
    bound: f64,
    world_bound: Option<f64>,
) -> Result<ReducedKeys> {
    match reduce::reduce(&p.curve(&frames.seconds), bound, reduction.players) {
        Ok(kept) => Ok(keep(p, kept, bound, world_bound)),
        Err(e) => Err(unmet(anim, s, e, false)),
    }
}

/// What is kept of `p`: the keys, their values and their measured errors.
fn keep(p: &Prepared, kept: Vec<usize>, bound: f64, world_bound: Option<f64>) -> ReducedKeys {
    let w = p.width;
    // The keys the reduction measured, as they are: evaluating again at the
    // kept times alone could choose other signs between keys exactly 180°
    // apart.
    let values = kept
        .iter()
        .flat_map(|&i| &p.keys[i * w..(i + 1) * w])
        .map(|&v| v as f32)
        .collect();
    ReducedKeys {
        values,
        sign_flips: p.sign_flips,
        report: p.report.clone(),
        kept,
        bound,
        world_bound,
    }
}

/// The error for a bound no keys meet, at sampler `s`'s channel.
fn unmet(anim: &AnimationData, s: usize, e: reduce::Unmet, world_share: bool) -> Error {
    let share = if world_share {
        " (the share of --max-world-error this channel gets)"
    } else {
        ""
    };
    let (at, pointer) = match anim.channel_of(s) {
        Some(c) => (format!("{}: ", c.describe()), c.pointer()),
        None => (String::new(), anim.pointer().field("samplers").index(s)),
    };
    Error::new(ErrorKind::Reduction(format!("{at}{e}{share}"))).at(pointer)
}
