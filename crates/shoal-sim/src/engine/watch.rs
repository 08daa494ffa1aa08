//! The watch phase: at every control sample, before the sample's commands,
//! the closest two followers and the shallowest and deepest one against
//! [`Safety`](crate::safety::Safety)'s limits (docs/theory.md §14), into
//! the world's [`SafetyStats`]. Observation only: it never changes a
//! result, and costs nothing when nothing is watched.

use super::world::World;
use super::Engine;
use crate::filter::CommandFilter;
use crate::plant::Plant;
use crate::safety::{Closest, Excursion};
use shoal_consensus::{Law, Third};

impl<const P: usize, L: Law<P>, Pl: Plant<P>, F: CommandFilter<P>> Engine<P, L, Pl, F> {
    /// Watches the fleet as it stands (at a control sample).
    pub(super) fn watch(&self, w: &mut World<Pl::State, P>) {
        let limits = self.config.safety;
        if !limits.any() {
            return;
        }
        let in_depth = P == 3 && Pl::THIRD == Third::Depth;
        let t = w.clock.t;
        let World { fleet, safety, .. } = w;
        safety.points.clear();
        safety.points.extend(fleet.iter().map(|slot| {
            let (pos, _) = self.plant.pose(&slot.state);
            [pos[0], pos[1], if in_depth { pos[2] } else { 0.0 }]
        }));
        safety.stats.samples += 1;
        if limits.separation.is_some() {
            if let Some((i, j, distance)) = safety.grid.closest_pair(&safety.points) {
                let c = Closest {
                    t,
                    pair: (i, j),
                    distance,
                };
                safety.stats.pair(c);
                if safety.since_record.is_none_or(|b| distance < b.distance) {
                    safety.since_record = Some(c);
                }
            }
        }
        if limits.depth.is_some() && in_depth {
            let mut ends: Option<(Excursion, Excursion)> = None;
            for (agent, p) in safety.points.iter().enumerate() {
                let here = Excursion { t, agent, z: p[2] };
                if !here.z.is_finite() {
                    continue;
                }
                ends = Some(match ends {
                    None => (here, here),
                    Some((a, b)) => (
                        if here.z < a.z { here } else { a },
                        if here.z > b.z { here } else { b },
                    ),
                });
            }
            if let Some((shallow, deep)) = ends {
                safety.stats.depths(shallow, deep);
            }
        }
    }
}
