//! Recording: what an [`Observer`] receives at a recorded instant
//! ([`Frame`], one [`AgentRecord`] per follower), and the engine's
//! recording phase. The no-op observer `()` records nothing.
//!
//! Recording is observation, not simulation: its wall time is counted
//! apart from the loop's, and it never changes a result.

use super::world::World;
use super::Engine;
use crate::filter::CommandFilter;
use crate::plant::Plant;
use shoal_consensus::{tracking_error, Law};
use std::time::Instant;

/// One follower's recorded values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentRecord<const P: usize> {
    /// Earth-frame pose `η`.
    pub pos: [f64; P],
    /// Earth-frame velocity `η̇`.
    pub vel: [f64; P],
    /// Tracking error `η − η_0 − d` (heading wrapped).
    pub err: [f64; P],
    /// Velocity error `η̇ − η̇_0 − ḋ`.
    pub verr: [f64; P],
    /// Held command.
    pub cmd: [f64; P],
    /// Applied body forces over the last step (vessels).
    pub force: [f64; 3],
    /// The true current where the follower is (m/s, earth frame).
    pub current: [f64; 2],
    /// Its on-board estimate of the current, if it runs an estimator.
    pub estimate: Option<[f64; 2]>,
}

impl<const P: usize> Default for AgentRecord<P> {
    fn default() -> Self {
        Self {
            pos: [0.0; P],
            vel: [0.0; P],
            err: [0.0; P],
            verr: [0.0; P],
            cmd: [0.0; P],
            force: [0.0; 3],
            current: [0.0; 2],
            estimate: None,
        }
    }
}

/// A recorded instant.
#[derive(Debug)]
pub struct Frame<'a, const P: usize> {
    /// Time (s).
    pub t: f64,
    /// Leader pose in `P` coordinates.
    pub leader_pos: [f64; P],
    /// Leader velocity.
    pub leader_vel: [f64; P],
    /// The current where the leader is (m/s, earth frame).
    pub leader_current: [f64; 2],
    /// Every follower.
    pub agents: &'a [AgentRecord<P>],
    /// `‖x‖₂ = ‖[η̃; ṽ]‖₂` over all followers and coordinates (law B's bound).
    pub norm_x: f64,
    /// Law S: `λ_min(M̂)` at the last evaluated sample.
    pub lambda_min: Option<f64>,
    /// Law C: the smallest slack `R − d` at the last sample (m).
    pub min_slack: Option<f64>,
}

/// Receives recorded frames (the no-op `()` records nothing).
pub trait Observer<const P: usize> {
    /// Called at every recorded instant, including `t = 0` and the end.
    fn record(&mut self, frame: &Frame<'_, P>);
}

impl<const P: usize> Observer<P> for () {
    fn record(&mut self, _frame: &Frame<'_, P>) {}
}

impl<const P: usize, L: Law<P>, Pl: Plant<P>, F: CommandFilter<P>> Engine<P, L, Pl, F> {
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
            let (pos, vel) = self.plant.pose(&slot.state);
            let (d, dd, _) = self.offset(i, &form);
            let err = tracking_error(&pos, &lp, &d, Pl::THIRD);
            let verr: [f64; P] = std::array::from_fn(|c| vel[c] - lv[c] - dd[c]);
            sq += err.iter().chain(&verr).map(|x| x * x).sum::<f64>();
            *r = AgentRecord {
                pos,
                vel,
                err,
                verr,
                cmd: slot.held,
                force: self.plant.force(&slot.state),
                current: water.at(pos[0], pos[1], 0.0),
                estimate: self.plant.current_estimate(&slot.state),
            };
            rec.points.push([pos[0], pos[1]]);
        }
        if self.config.min_distance && rec.points.len() >= 2 {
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
        });
        rec.record_time += started.elapsed().as_secs_f64();
    }
}
