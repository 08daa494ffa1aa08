//! Run metrics (docs/theory.md §7), accumulated online with bounded memory.
//!
//! Per follower, with `e_i(t) = ‖(η_i − η_0 − d_i)_{x,y}‖` the planar
//! tracking error, integrated at every plant step `dt`:
//! * `rms_error = √(∫e²dt / T)`, `max_error` (over every step and the
//!   initial error at t = 0), `final_error` (at the last step);
//! * `settling_time`: the last time `e_i` was above the band ε (0 if never);
//!   `None` when the follower ends outside the band, when it was above the
//!   band after `settle_after` (the end of the leader's first leg, for
//!   waypoint paths: an excursion after the transient), or when the run
//!   diverged — a run that has not settled has no settling time;
//! * `effort = ∫‖u‖dt` (point masses) or `∫‖τ‖dt` (vessels, N·s);
//! * `chattering`: total variation of the command per second,
//!   `Σ_k ‖u_k − u_{k−1}‖₁ / T` over control samples;
//! * `saturation_time`: time with any actuator clipped (s);
//! * `rate_limited_time`: time with any actuator held back by its rate
//!   limit (s; vessels with thruster rate limits).
//!
//! Overall figures: RMS over all followers and time, and the max over
//! followers of the others. Connectivity (law S: `λ_min(M̂(t))` at the
//! evaluated samples and the fraction of samples with `M̂ > 0`; law C: the
//! minimum slack `R − d` over maintained edges and all samples, and every
//! break), the minimum inter-agent distance (at recorded instants), packet
//! statistics.

use crate::channel::PacketStats;

/// Per-follower accumulators.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct AgentAcc {
    pub sum_sq: f64,
    pub max: f64,
    pub last: f64,
    pub last_outside: f64,
    pub effort: f64,
    pub chatter: f64,
    pub sat_time: f64,
    pub rate_time: f64,
    /// What the command filter did to this follower's commands.
    pub filter: crate::filter::FilterStats,
}

/// Error statistics of one follower (or overall).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ErrorStats {
    /// RMS planar tracking error over time (m).
    pub rms_error: f64,
    /// Largest planar tracking error (m).
    pub max_error: f64,
    /// Planar tracking error at the end (m).
    pub final_error: f64,
    /// Last time the error was above the settling band (s); 0 if never;
    /// `None` if the error ends above the band, was above it after
    /// `settle_after`, or the run diverged.
    pub settling_time: Option<f64>,
    /// The last time the error was above the band, when that was after
    /// `settle_after` (s) and the follower ends inside it: it left the band
    /// after its transient. `None` otherwise, and always without a
    /// `settle_after`.
    pub strayed_at: Option<f64>,
    /// `∫‖u‖dt` or `∫‖τ‖dt`.
    pub effort: f64,
    /// Total variation of the command per second.
    pub chattering: f64,
    /// Time with saturated actuators (s).
    pub saturation_time: f64,
    /// Time with an actuator held back by its rate limit (s).
    pub rate_limited_time: f64,
}

impl AgentAcc {
    /// The statistics over `[0, duration]`; `after` is `settle_after`
    /// (`f64::INFINITY` when there is none).
    pub(crate) fn stats(&self, duration: f64, band: f64, after: f64, diverged: bool) -> ErrorStats {
        let t = duration.max(f64::MIN_POSITIVE);
        let inside = !diverged && self.last <= band;
        let strayed = inside && self.last_outside > after;
        let settled = inside && !strayed;
        ErrorStats {
            rms_error: (self.sum_sq / t).sqrt(),
            max_error: self.max,
            final_error: self.last,
            settling_time: settled.then_some(self.last_outside),
            strayed_at: strayed.then_some(self.last_outside),
            effort: self.effort,
            chattering: self.chatter / t,
            saturation_time: self.sat_time,
            rate_limited_time: self.rate_time,
        }
    }
}

/// Combines per-follower statistics into the overall ones.
pub(crate) fn overall(
    accs: &[AgentAcc],
    duration: f64,
    band: f64,
    after: f64,
    diverged: bool,
) -> ErrorStats {
    let n = accs.len().max(1) as f64;
    let t = duration.max(f64::MIN_POSITIVE);
    let mut o = ErrorStats::default();
    let mut sum_sq = 0.0;
    let mut settling = Some(0.0_f64);
    for a in accs {
        sum_sq += a.sum_sq;
        o.max_error = o.max_error.max(a.max);
        o.final_error = o.final_error.max(a.last);
        let st = a.stats(duration, band, after, diverged);
        settling = match (settling, st.settling_time) {
            (Some(s), Some(a)) => Some(s.max(a)),
            _ => None,
        };
        o.strayed_at = match (o.strayed_at, st.strayed_at) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        };
        o.effort += a.effort;
        o.chattering += a.chatter / t;
        o.saturation_time = o.saturation_time.max(a.sat_time);
        o.rate_limited_time = o.rate_limited_time.max(a.rate_time);
    }
    o.settling_time = settling;
    o.rms_error = (sum_sq / (n * t)).sqrt();
    o.chattering /= n;
    o
}

/// A maintained edge of law C reaching `d ≥ R`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Break {
    /// When (s).
    pub t: f64,
    /// Follower (0-based).
    pub i: usize,
    /// Other end: a follower (0-based) or `None` for the leader.
    pub j: Option<usize>,
    /// Distance at that sample (m).
    pub distance: f64,
}

/// Connectivity figures for laws S and C.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Connectivity {
    /// Law S: smallest `λ_min(M̂(t))` over the evaluated samples.
    pub min_lambda_min: Option<f64>,
    /// Law S: fraction of samples with `M̂(t) > 0`.
    pub fraction_positive_definite: Option<f64>,
    /// Law S: first sample time (s) at which `M̂(t)` was not positive
    /// definite (some follower could not reach the leader); `None` if never.
    pub leader_lost_at: Option<f64>,
    /// Law S: whether every follower could reach the leader at the last
    /// sample.
    pub leader_reachable_at_end: Option<bool>,
    /// Samples at which `λ_min(M̂)` was evaluated.
    pub lambda_samples: u64,
    /// Law C: smallest slack `R − d` over maintained edges and samples (m).
    pub min_slack: Option<f64>,
    /// Law C: maintained edges that reached `d ≥ R`.
    pub breaks: Vec<Break>,
    /// Law C: edges admitted after `t = 0`.
    pub edges_added: usize,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Ran to the end.
    Completed,
    /// Stopped early.
    Diverged {
        /// Time of detection (s).
        t: f64,
        /// Follower (0-based).
        agent: usize,
        /// Why.
        reason: String,
    },
    /// Stopped by the caller ([`Engine::run_until`](crate::Engine::run_until):
    /// an interrupt) before the end; the metrics cover `[0, t]`.
    Stopped {
        /// Time reached (s).
        t: f64,
    },
}

/// What a run achieved besides ending: whether the formation settled, and
/// whether a switching graph kept every follower in reach of the leader
/// ([`Summary::tracking`]). A run can complete and still fail at both: the
/// outcome says so instead of leaving it to the numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    /// Every follower ended within the settling band (and the run did not
    /// diverge): `overall.settling_time` is `Some`.
    pub settled: bool,
    /// Followers that ended outside the band (or whose run diverged).
    pub outside_band: usize,
    /// The follower (0-based) last above the band after `settle_after`,
    /// and when (s): inside the band at the end, but not held after the
    /// transient.
    pub strayed: Option<(usize, f64)>,
    /// The time after which the band must hold (s), when there is one.
    pub settle_after: Option<f64>,
    /// The follower (0-based) with the largest final error, and that error (m).
    pub worst: Option<(usize, f64)>,
    /// Law S: first sample time (s) with some follower out of the leader's reach.
    pub leader_lost_at: Option<f64>,
    /// Law S: whether every follower could reach the leader at the end.
    pub leader_reachable_at_end: Option<bool>,
    /// Law C: maintained edges that broke.
    pub edge_breaks: usize,
}

impl Tracking {
    /// Nothing went wrong: settled, the leader never lost, no edge broken.
    pub fn ok(&self) -> bool {
        self.settled && self.leader_lost_at.is_none() && self.edge_breaks == 0
    }

    /// One sentence per problem, for terminals and reports (empty when
    /// [`Tracking::ok`]); `band` is the settling band (m), `n` the fleet size.
    pub fn problems(&self, band: f64, n: usize) -> Vec<String> {
        let mut out = Vec::new();
        if let (Some((i, t)), Some(after)) = (self.strayed, self.settle_after) {
            out.push(format!(
                "not settled: follower {} was outside the {band} m band at t = {t:.3} s, after the transient (the band must hold from t = {after:.3} s, the end of the leader's first leg)",
                i + 1
            ));
        }
        if !self.settled && (self.outside_band > 0 || self.strayed.is_none()) {
            let worst = self.worst.map_or(String::new(), |(i, e)| {
                format!(" (worst: follower {}, {e:.3} m)", i + 1)
            });
            out.push(format!(
                "not settled: {} of {n} followers end outside the {band} m band{worst}",
                self.outside_band
            ));
        }
        if let Some(t) = self.leader_lost_at {
            let end = match self.leader_reachable_at_end {
                Some(false) => "still out of reach at the end",
                _ => "in reach again at the end",
            };
            out.push(format!(
                "leader lost: some follower could not reach the leader from t = {t:.3} s ({end})"
            ));
        }
        if self.edge_breaks > 0 {
            out.push(format!("{} maintained edge(s) broke", self.edge_breaks));
        }
        out
    }
}

/// Everything a run reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// How the run ended.
    pub outcome: Outcome,
    /// Plant steps taken.
    pub steps: u64,
    /// Control samples taken.
    pub samples: u64,
    /// Simulated time reached (s).
    pub t_end: f64,
    /// Wall time of the simulation loop alone (s): without recording
    /// frames and without the `λ_min(M̂)` evaluations of law S.
    pub loop_wall_time_s: f64,
    /// Followers × steps / loop wall time.
    pub agent_steps_per_s: f64,
    /// Overall error statistics.
    pub overall: ErrorStats,
    /// Per follower.
    pub per_agent: Vec<ErrorStats>,
    /// Smallest inter-agent distance among followers (m): at every
    /// control sample, in 3-D in depth runs, when a safety distance is
    /// watched ([`Summary::safety`]); otherwise in the plane at recorded
    /// instants.
    pub min_distance: Option<f64>,
    /// What the watch phase measured, when anything was watched
    /// ([`crate::SimConfig::safety`]).
    pub safety: Option<crate::safety::SafetyStats>,
    /// The time after which the band must hold for the run to count as
    /// settled (s; [`crate::SimConfig::settle_after`]).
    pub settle_after: Option<f64>,
    /// Laws S and C.
    pub connectivity: Option<Connectivity>,
    /// With a channel model.
    pub packets: Option<PacketStats>,
    /// What the command filter did (`None` without one).
    pub filter: Option<crate::filter::FilterStats>,
    /// How often each actuator reversed across most of its range (plants
    /// with actuators; `None` for point masses).
    pub chatter: Option<crate::actuators::Chatter>,
}

impl Summary {
    /// Whether the run diverged.
    pub fn diverged(&self) -> bool {
        matches!(self.outcome, Outcome::Diverged { .. })
    }

    /// Whether the caller stopped the run before its end.
    pub fn stopped(&self) -> bool {
        matches!(self.outcome, Outcome::Stopped { .. })
    }

    /// The limits the run broke: separation, depth envelope, chatter
    /// (none when nothing was watched).
    pub fn violations(&self) -> Vec<crate::safety::Violation> {
        let mut v = self.safety.map_or_else(Vec::new, |s| s.violations());
        if let Some(c) = &self.chatter {
            v.extend(c.violations());
        }
        v
    }
}

impl Summary {
    /// What the run achieved ([`Tracking`]), from its metrics.
    pub fn tracking(&self) -> Tracking {
        let outside_band = self
            .per_agent
            .iter()
            .filter(|a| a.settling_time.is_none() && a.strayed_at.is_none())
            .count();
        let strayed = self
            .per_agent
            .iter()
            .enumerate()
            .filter_map(|(i, a)| a.strayed_at.map(|t| (i, t)))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        let worst = self
            .per_agent
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.final_error.total_cmp(&b.1.final_error))
            .map(|(i, a)| (i, a.final_error));
        let c = self.connectivity.as_ref();
        Tracking {
            settled: self.overall.settling_time.is_some(),
            outside_band,
            strayed,
            settle_after: self.settle_after,
            worst,
            leader_lost_at: c.and_then(|c| c.leader_lost_at),
            leader_reachable_at_end: c.and_then(|c| c.leader_reachable_at_end),
            edge_breaks: c.map_or(0, |c| c.breaks.len()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A follower 3 m off at t = 0, last above the 1 m band at `left`,
    /// ending 0.5 m off after 100 s.
    fn acc(left: f64) -> AgentAcc {
        AgentAcc {
            sum_sq: 25.0,
            max: 3.0,
            last: 0.5,
            last_outside: left,
            ..AgentAcc::default()
        }
    }

    #[test]
    fn an_excursion_after_settle_after_leaves_a_follower_unsettled() {
        let inf = f64::INFINITY;
        // Without a settle_after the band need hold from the last exit.
        let s = acc(80.0).stats(100.0, 1.0, inf, false);
        assert_eq!((s.settling_time, s.strayed_at), (Some(80.0), None));
        // The last exit after the transient's end (30 s): strayed.
        let s = acc(80.0).stats(100.0, 1.0, 30.0, false);
        assert_eq!((s.settling_time, s.strayed_at), (None, Some(80.0)));
        // Before it: settled.
        let s = acc(20.0).stats(100.0, 1.0, 30.0, false);
        assert_eq!((s.settling_time, s.strayed_at), (Some(20.0), None));
        // Ending outside the band is not "strayed" (it never came back),
        // and a diverged run neither settles nor strays.
        let mut out = acc(100.0);
        out.last = 2.0;
        let s = out.stats(100.0, 1.0, 30.0, false);
        assert_eq!((s.settling_time, s.strayed_at), (None, None));
        let s = acc(80.0).stats(100.0, 1.0, 30.0, true);
        assert_eq!((s.settling_time, s.strayed_at), (None, None));
        // Overall: settled only if every follower is; the latest stray.
        let o = overall(&[acc(20.0), acc(80.0), acc(60.0)], 100.0, 1.0, 30.0, false);
        assert_eq!((o.settling_time, o.strayed_at), (None, Some(80.0)));
        let o = overall(&[acc(20.0), acc(10.0)], 100.0, 1.0, 30.0, false);
        assert_eq!((o.settling_time, o.strayed_at), (Some(20.0), None));
    }
}
