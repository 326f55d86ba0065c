//! How far a file with reduced keys plays from the curve of its source:
//! `check --source`. The reduced file is played as slerp players and as
//! component-lerp players play it, and measured against the source's curve
//! exactly as the reduction measures itself (the same test times and
//! remainder, [`reduce::Curve`]), per channel and, with a world bound, for
//! every node origin.

use super::Model;
use crate::error::{Error, ErrorKind, Result};
use crate::gltf_io::animations::ChannelInfo;
use crate::gltf_io::world::WorldCheck;
use crate::json_path::JsonPath;
use crate::reduce::{self, Curve, Player, Reduction};
use crate::resample::merge_times;
use crate::track::{Interpolation, Space};

/// A bound the reduced file does not hold.
#[derive(Debug, Clone)]
pub struct Exceeded {
    /// The reduced file's channel, or its animation for the world bound.
    pub pointer: JsonPath,
    /// The channel, when one.
    pub channel: Option<ChannelInfo>,
    /// Where the largest error is, seconds (for a channel).
    pub time: Option<f64>,
    /// What is over the bound.
    pub message: String,
}

impl Model<'_> {
    /// Measures `reduced`, a file made from this model's asset with fewer
    /// keys, against this model's curves, for the players and bounds of
    /// `reduction`. The two files must have the same animations and
    /// channels; an error says where they differ.
    pub fn verify_reduced(&self, reduced: &Model, reduction: Reduction) -> Result<Vec<Exceeded>> {
        let mut out = Vec::new();
        let differ = |pointer: JsonPath, what: String| Error::new(ErrorKind::Invalid(what)).at(pointer);
        if self.animations.len() != reduced.animations.len() {
            return Err(differ(
                JsonPath::from("animations"),
                format!(
                    "{} animation(s), the source has {}",
                    reduced.animations.len(),
                    self.animations.len()
                ),
            ));
        }
        for (a, anim) in self.animations.iter().enumerate() {
            let ranim = &reduced.animations[a];
            let Some(frames) = self.frames(a) else { continue };
            if anim.channels.len() != ranim.channels.len() {
                return Err(differ(
                    ranim.pointer().field("channels"),
                    format!(
                        "{} channel(s), the source has {}",
                        ranim.channels.len(),
                        anim.channels.len()
                    ),
                ));
            }
            // The reduced tracks of the source's resampled channels.
            let mut tracks = vec![None; anim.samplers.len()];
            for (c, rc) in anim.channels.iter().zip(&ranim.channels) {
                if anim.samplers[c.sampler].resampled().is_none() {
                    continue;
                }
                if (c.node, c.property) != (rc.node, rc.property) {
                    return Err(differ(
                        rc.pointer(),
                        "animates another target than the source's channel".into(),
                    ));
                }
                let Some(track) = reduced.track(a, rc.sampler) else {
                    return Err(differ(rc.pointer(), "has no keys to play".into()));
                };
                let track = track?;
                if track.interpolation() != Interpolation::Linear {
                    return Err(differ(
                        rc.pointer(),
                        "is not LINEAR: only LINEAR keys are measured".into(),
                    ));
                }
                tracks[c.sampler] = Some((track, rc.clone()));
            }
            // Test candidates: the source's frames and key times, and every
            // reduced key time.
            let keys = tracks
                .iter()
                .flatten()
                .flat_map(|(t, _)| t.times().iter().map(|&t| t as f32));
            let times: Vec<f64> = merge_times(frames.times.clone(), keys)
                .into_iter()
                .map(f64::from)
                .filter(|t| (frames.seconds[0]..=*frames.seconds.last().expect("frames")).contains(t))
                .collect();
            let mut reference = vec![None; anim.samplers.len()];
            let mut played = [vec![None; anim.samplers.len()], vec![None; anim.samplers.len()]];
            for (s, entry) in tracks.iter().enumerate() {
                let Some((rtrack, rc)) = entry else { continue };
                // The source's curve at the candidates and between them, as
                // the reduction prepares it.
                let source = self.prepare(a, s, &times)?;
                // What the reduced keys play at the candidates (their own
                // values at their key times), by glTF's slerp.
                let (rplan, _) = rtrack.rotation_plan(Space::Euclidean);
                let mut keys = Vec::new();
                rtrack
                    .sample_segments(&rplan, &times, &mut keys)
                    .map_err(|e| super::sampler_error(anim, s, e))?;
                let curve = Curve {
                    property: source.property,
                    width: source.width,
                    times: &times,
                    keys: &keys,
                    exact: &source.exact,
                    between: &source.between,
                };
                // Its keys among the candidates, and the clip's ends, where
                // a player holds the first and last key.
                let mut kept: Vec<usize> = rtrack
                    .times()
                    .iter()
                    .filter_map(|&t| times.binary_search_by(|x| x.total_cmp(&(t as f32 as f64))).ok())
                    .collect();
                kept.push(0);
                kept.push(times.len() - 1);
                kept.sort_unstable();
                kept.dedup();
                let bound = reduction.bounds.of(source.property);
                for (k, &player) in [Player::Slerp, Player::Lerp].iter().enumerate() {
                    if !reduction.players.list().contains(&player) {
                        continue;
                    }
                    let m = curve.error(&kept, player);
                    if m.error > bound {
                        out.push(Exceeded {
                            pointer: rc.pointer(),
                            channel: Some(rc.clone()),
                            time: Some(m.time),
                            message: format!(
                                "{} plays {:.3e}{} from the source's curve for {} players (at t = {} s), over the bound of {bound:e}{}",
                                source.property.name(),
                                m.error,
                                reduce::unit(source.property),
                                player.name(),
                                m.time as f32,
                                reduce::unit(source.property)
                            ),
                        });
                    }
                    played[k][s] = Some(reduce::played_points(&curve, &kept, player));
                }
                reference[s] = Some(reduce::reference_points(&curve));
            }
            if let Some(limit) = reduction.bounds.world {
                // STEP node transforms: kept, the same in both.
                for (s, held) in self.held_transforms(anim, &times).into_iter().enumerate() {
                    if let (Some((_, points)), None) = (held, &reference[s]) {
                        for p in &mut played {
                            p[s] = Some(points.clone());
                        }
                        reference[s] = Some(points);
                    }
                }
                let check = WorldCheck::new(self.asset, anim, times.len(), &reference);
                for (k, &player) in [Player::Slerp, Player::Lerp].iter().enumerate() {
                    if !reduction.players.list().contains(&player) {
                        continue;
                    }
                    let error = check.error(&played[k]);
                    if error > limit {
                        out.push(Exceeded {
                            pointer: ranim.pointer(),
                            channel: None,
                            time: None,
                            message: format!(
                                "a node origin plays {error:.3e} units from where the source puts it, for {} players, over the world bound of {limit:e}",
                                player.name()
                            ),
                        });
                    }
                }
            }
        }
        Ok(out)
    }
}
