//! Recording: the engine's recording phase, which fills what an
//! [`Observer`] receives at a recorded instant ([`Frame`], one
//! [`AgentRecord`] per follower; declared in `frame.rs`).
//!
//! Recording is observation, not simulation: its wall time is counted
//! apart from the loop's, and it never changes a result.

use super::frame::{AgentRecord, Frame, Observer};
use super::world::TopologyState;
use super::world::{Slot, World};
use super::Engine;
use crate::filter::CommandFilter;
use crate::plant::Plant;
use shoal_consensus::{tracking_error, FormationAt, Heard, Law, Link, Message, Topology, LEADER};
use std::time::Instant;

impl<const P: usize, L: Law<P>, Pl: Plant<P>, F: CommandFilter<P>> Engine<P, L, Pl, F> {
    /// Follower `i`'s record against the leader at `lp`, `lv` and the
    /// formation `form` (what a frame holds of it).
    fn agent_record(
        &self,
        i: usize,
        slot: &Slot<Pl::State, P>,
        lp: &[f64; P],
        lv: &[f64; P],
        form: &FormationAt<'_>,
        water: &shoal_hydro::Water<'_>,
    ) -> AgentRecord<P> {
        let (pos, vel) = self.plant.pose(&slot.state);
        let (d, dd, _) = self.offset(i, form);
        let err = tracking_error(&pos, lp, &d, Pl::THIRD);
        let verr: [f64; P] = std::array::from_fn(|c| vel[c] - lv[c] - dd[c]);
        AgentRecord {
            pos,
            vel,
            err,
            verr,
            cmd: slot.held,
            force: self.plant.force(&slot.state),
            current: water.at(pos[0], pos[1], 0.0),
            estimate: self.plant.current_estimate(&slot.state),
            body: self.plant.body(&slot.state),
        }
    }

    /// The world as it stands, as a frame would record it, without
    /// recording (no observer, no metric touched): the leader's pose and
    /// velocity, and one record per follower into `out`. For callers that
    /// step the engine themselves and look between steps.
    pub fn snapshot(
        &self,
        w: &World<Pl::State, P>,
        out: &mut Vec<AgentRecord<P>>,
    ) -> ([f64; P], [f64; P]) {
        let leader = self.trajectory.state(w.clock.t);
        let (lp, lv, _) = leader.coords::<P>(Pl::THIRD);
        let form = self.formation.at(&leader);
        let water = shoal_hydro::Water::of(&self.config.current, w.clock.t, self.config.depth);
        out.clear();
        out.extend(
            w.fleet
                .iter()
                .enumerate()
                .map(|(i, slot)| self.agent_record(i, slot, &lp, &lv, &form, &water)),
        );
        (lp, lv)
    }

    /// What follower `i` (0-based) held of its neighbours at the last
    /// control sample — the copies its law used then — each with its age
    /// at that sample (s): through the channel, the copies its stages let
    /// through (none from a link never heard); with a perfect channel,
    /// every neighbour's broadcast of that sample (age 0). Nothing before
    /// the first sample. Observation only, like [`Engine::snapshot`].
    pub fn heard(&self, w: &World<Pl::State, P>, i: usize, mut f: impl FnMut(&Heard<P>, f64)) {
        let Some(k) = w.clock.samples.checked_sub(1) else {
            return;
        };
        let mb = &w.mailbox;
        if let Some(ch) = &mb.channel {
            ch.for_each_held(i, k, f);
            return;
        }
        let mut each = |l: Link| {
            let m = if l.from == LEADER {
                &mb.leader
            } else {
                &mb.msgs[l.from as usize]
            };
            f(&m.heard(l.from, l.weight), 0.0);
        };
        match &w.links.topology {
            TopologyState::Fixed(g) => g.for_each_link(i, &mut each),
            TopologyState::Radius(r) => r.for_each_link(i, &mut each),
            TopologyState::Maintained(m) => m.for_each_link(i, &mut each),
        }
    }

    /// Follower `i`'s own broadcast at the last control sample (what its
    /// neighbours were sent; the reference of [`Engine::heard`]'s copies),
    /// `None` before the first sample.
    pub fn sent<'w>(&self, w: &'w World<Pl::State, P>, i: usize) -> Option<&'w Message<P>> {
        (w.clock.samples > 0).then(|| &w.mailbox.msgs[i])
    }

    /// Records the world as it stands (once per step at most).
    pub(super) fn record<O: Observer<P>>(&self, w: &mut World<Pl::State, P>, obs: &mut O) {
        let rec = &mut w.recording;
        if rec.last_record_step == Some(w.clock.steps) {
            return;
        }
        rec.last_record_step = Some(w.clock.steps);
        let started = Instant::now();
        let leader = self.trajectory.state(w.clock.t);
        let (lp, lv, _) = leader.coords::<P>(Pl::THIRD);
        let form = self.formation.at(&leader);
        let water = shoal_hydro::Water::of(&self.config.current, w.clock.t, self.config.depth);
        let mut sq = 0.0;
        rec.points.clear();
        for (i, (slot, r)) in w.fleet.iter().zip(rec.records.iter_mut()).enumerate() {
            *r = self.agent_record(i, slot, &lp, &lv, &form, &water);
            let (pos, err, verr) = (r.pos, r.err, r.verr);
            sq += err.iter().chain(&verr).map(|x| x * x).sum::<f64>();
            rec.points.push([pos[0], pos[1]]);
        }
        // Watched at every sample instead when a safety distance is set.
        if self.config.min_distance
            && self.config.safety.separation.is_none()
            && rec.points.len() >= 2
        {
            if let Some(d) = rec.grid.min_pair_distance(&rec.points) {
                rec.min_distance = Some(rec.min_distance.map_or(d, |m| m.min(d)));
            }
        }
        obs.record(&Frame {
            t: w.clock.t,
            leader_pos: lp,
            leader_vel: lv,
            leader_current: water.at(lp[0], lp[1], 0.0),
            agents: &rec.records,
            norm_x: sq.sqrt(),
            lambda_min: w.links.last_lambda,
            min_slack: w.links.last_slack,
            closest: w.safety.since_record.take(),
        });
        rec.record_time += started.elapsed().as_secs_f64();
    }
}
