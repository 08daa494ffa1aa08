//! Phase 2, step 6 — connectivity along a run (docs/theory.md §7): for
//! radius neighbourhoods (law S) the fraction of samples with `M̂ > 0` and
//! `min λ_min(M̂(t))` (evaluated every `connectivity_every` samples); for
//! maintained edges (law C) the minimum slack `R − d` and every break
//! (time, pair), reported rather than hidden.
//!
//! Whether `M̂ > 0` comes from the one leader-reachability search
//! ([`shoal_graph::Reach`]), run by the sample beside the command pass.

use super::world::{TopologyState, World};
use super::Engine;
use crate::filter::CommandFilter;
use crate::metrics::Break;
use crate::plant::Plant;
use shoal_consensus::Law;
use std::time::Instant;

impl<const P: usize, L: Law<P>, Pl: Plant<P>, F: CommandFilter<P>> Engine<P, L, Pl, F> {
    /// The connectivity metrics of the sample just taken, given on radius
    /// neighbourhoods whether `M̂ > 0`.
    pub(super) fn connectivity(
        &self,
        w: &mut World<Pl::State, P>,
        leader: [f64; 2],
        positive_definite: Option<bool>,
    ) {
        let t = w.clock.t;
        let samples = w.clock.samples;
        let links = &mut w.links;
        let Some(conn) = links.connectivity.as_mut() else {
            return;
        };
        match &links.topology {
            TopologyState::Fixed(_) => {}
            TopologyState::Radius(r) => {
                let pd = positive_definite.unwrap_or(false);
                if pd {
                    links.pd_samples += 1;
                }
                conn.fraction_positive_definite =
                    Some(links.pd_samples as f64 / (samples + 1) as f64);
                if !pd && conn.leader_lost_at.is_none() {
                    conn.leader_lost_at = Some(t);
                }
                conn.leader_reachable_at_end = Some(pd);
                if samples % self.config.connectivity_every == 0 {
                    let started = Instant::now();
                    let lmin = if !pd {
                        0.0
                    } else {
                        // Dense or iterative by the one policy of
                        // `shoal_graph::spectrum`.
                        r.graph()
                            .ok()
                            .and_then(|g| shoal_graph::algebra::lambda_min(&g).ok())
                            .map(|(l, _)| l)
                            .unwrap_or(0.0)
                    };
                    conn.lambda_samples += 1;
                    conn.min_lambda_min = Some(conn.min_lambda_min.map_or(lmin, |m| m.min(lmin)));
                    links.last_lambda = Some(lmin);
                    w.recording.record_time += started.elapsed().as_secs_f64();
                }
            }
            TopologyState::Maintained(m) => {
                let radius = m.radius();
                let mut min_slack = f64::INFINITY;
                let broken = &mut links.broken;
                m.for_each_edge(&w.mailbox.raw, leader, |i, j, d| {
                    min_slack = min_slack.min(radius - d);
                    let key = (i, j);
                    let was = broken.iter().position(|&b| b == key);
                    if d >= radius {
                        if was.is_none() {
                            broken.push(key);
                            conn.breaks.push(Break {
                                t,
                                i,
                                j,
                                distance: d,
                            });
                        }
                    } else if let Some(p) = was {
                        broken.swap_remove(p);
                    }
                });
                if min_slack.is_finite() {
                    conn.min_slack = Some(conn.min_slack.map_or(min_slack, |s| s.min(min_slack)));
                    links.last_slack = Some(min_slack);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Engine, SimConfig, TopologySpec, TopologyState};
    use crate::PointMass2;
    use shoal_consensus::trajectory::ConstantVelocity;
    use shoal_consensus::{Formation, Reach, Topology, LEADER};
    use shoal_consensus::{LawS, SignFn};

    /// The `M̂ > 0` answer reused while the links stay the same equals a
    /// fresh search at every sample, through links breaking and forming.
    #[test]
    fn reused_connectivity_answers_equal_fresh_searches() {
        // A line of followers near the sensing radius apart, pulled apart
        // and together by a leader passing along it.
        let init: Vec<([f64; 2], [f64; 2])> = (0..24)
            .map(|k| ([k as f64 * 4.6, 0.3 * (k % 3) as f64], [0.0, 0.0]))
            .collect();
        let law = LawS {
            alpha: 0.5,
            beta: 0.4,
            gamma: 0.1,
            sign: SignFn::Exact,
        };
        let cfg = SimConfig {
            duration: 30.0,
            dt: 0.05,
            h: 0.05,
            record_interval: 30.0,
            connectivity_every: 1_000_000,
            ..SimConfig::default()
        };
        let topo = TopologySpec::Radius {
            radius: 5.0,
            b: 1.0,
            b0: 1.0,
        };
        let leader = ConstantVelocity {
            start: [-20.0, 0.0],
            vel: [3.0, 0.0],
        };
        let e = Engine::new(
            law,
            PointMass2::default(),
            Box::new(leader),
            Formation::None,
            topo,
            cfg,
        )
        .unwrap();
        let mut w = e.world(&init).unwrap();
        let (mut reused, mut changes, mut both) = (0, 0, [false; 2]);
        let mut previous: Option<(Vec<usize>, Vec<bool>)> = None;
        while e.step(&mut w, &mut ()) {
            let TopologyState::Radius(r) = &w.links.topology else {
                unreachable!()
            };
            let fresh = Reach::default().leader_reaches_all(r);
            assert_eq!(w.links.last_pd, Some(fresh), "sample {}", w.clock.samples);
            both[usize::from(fresh)] = true;
            let links: (Vec<usize>, Vec<bool>) = (
                (0..r.n())
                    .map(|i| {
                        let mut c = 0;
                        r.for_each_link(i, |_| c += 1);
                        c
                    })
                    .collect(),
                (0..r.n())
                    .map(|i| {
                        let mut l = false;
                        r.for_each_link(i, |k| l |= k.from == LEADER);
                        l
                    })
                    .collect(),
            );
            if previous.as_ref() == Some(&links) {
                reused += 1;
            } else {
                changes += 1;
            }
            previous = Some(links);
        }
        // The case is not trivial: the answer was both true and false, the
        // links changed many times, and most samples reused the answer.
        assert_eq!(both, [true, true]);
        assert!(
            changes > 10 && reused > changes,
            "{changes} changes, {reused} reused"
        );
    }
}
