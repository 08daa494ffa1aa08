//! The safety filter: control barrier functions between followers
//! (docs/theory.md §14; Wang, Ames & Egerstedt 2017, "Safety barrier
//! certificates for collisions-free multirobot systems"; the Robotarium's
//! barrier certificates).
//!
//! At every control sample follower `i` changes its nominal command `u₀`
//! (law output plus formation feed-forward) as little as it can,
//!
//! ```text
//!   u = argmin ‖u − u₀‖²   subject to   one barrier row per heard neighbour j,
//!                                       |u_c| ≤ limit   (each coordinate c)
//! ```
//!
//! solved exactly ([`crate::projection`]). With `p = p_i − p_j`, `r = ‖p‖`,
//! `n = p/r`, `v = v_i − v_j`, the closing speed `σ = max(−nᵀv, 0)` and the
//! gap `g = r − d_s − δ − σh` (the distance left after one more period at
//! the present closing speed), each pair must keep `nᵀ(u_i − u_j) ≥ −c`:
//!
//! * **First-order laws** (the command is a velocity): `B = g`, and
//!   `Ḃ ≥ −κB` gives the room `c = κg`.
//! * **Second-order laws** (an acceleration): the braking-distance barrier
//!   `B = √(2a_b g) + nᵀv` (zero when, braking at `a_b`, the pair would just
//!   stop at the gap's edge), with `a_b = limit/4` so that a vehicle braking
//!   for one neighbour keeps authority for others; `Ḃ ≥ −κB` gives
//!   `c = κB + a_b nᵀv/√(2a_b|g|) + (‖v‖² − (nᵀv)²)/r`. Inside the gap
//!   (`g < 0`, reached only through infeasible samples or stale broadcasts)
//!   the root is continued as `−√(2a_b|g|)`, so the pair is pushed back
//!   out, not only slowed; the slope is taken at least 1 mm from the edge.
//!
//! **Sharing.** A pair with room (`c ≥ 0`) splits it evenly, the reciprocal
//! split of Wang et al.; a pair in deficit (`c < 0`: it must brake) puts
//! the deficit on whichever vehicle is closing, in proportion to its own
//! closing speed (plus 0.05 m/s each, so a vehicle at rest takes a small
//! part): a vehicle at rest between two that close on it is not asked to
//! brake for both. Both ends compute the same shares from the same
//! broadcasts. Positions and velocities are what `i` has *heard*
//! ([`FilterInput::actual`] of its inbox), never the true states: a delayed
//! or lost packet makes the filter act on an old position. The virtual
//! leader is not a vehicle and makes no row. With the heading as third
//! coordinate (3-DOF vessels) the barrier acts in the plane and the heading
//! command passes unchanged; with depth, in 3-D.
//!
//! **Sampled data.** The command is held over `[kh, (k+1)h)`:
//! * first order: the relative position moves on a straight line over the
//!   period, along which `r(τ)` is convex, so `r(τ) ≥ r + τṙ ≥ d + (1 − κτ)(r − d)`:
//!   with `κh ≤ 1` ([`Barrier::validate`]) a pair of single integrators that
//!   hear each other's current positions stays at least `d_s` apart between
//!   samples too; `δ = 0`. (A double integrator driven by a first-order law
//!   follows the velocity command through its velocity loop, whose lag this
//!   argument does not cover.)
//! * second order: the distance is tightened by `δ = limit·h²`, what two
//!   vehicles whose held accelerations are up to `2·limit` apart from what
//!   the barrier assumed close in one period (`½·2·limit·h²`): a margin,
//!   not a proof. *Measured*, not
//!   proven: over random head-on and swap encounters of 2–4 double
//!   integrators at `h` = 0.05–0.5 s (crates/shoal-sim/tests/barrier.rs),
//!   no sample was infeasible and the least distance at every `dt` stayed
//!   above `d_s − 2·limit·h²`.
//!
//! **Infeasible samples.** When no command meets every row within the
//! limits, every barrier row is relaxed by the least common slack that
//! leaves a command ([`crate::projection::Rows::solve_relaxed`]); the sample
//! is reported infeasible with that slack. A vehicle hearing more
//! neighbours whose rows reach into its box than the problem holds
//! (`MAX_ROWS` less the box) keeps the most demanding (least `b`) and
//! reports the sample infeasible too. This happens in crowds: vehicles
//! swapping across a circle meet at its centre, where some are squeezed
//! between neighbours closing from opposite sides. Measured without a
//! crowd rule (crates/shoal-sim/tests/barrier.rs): eight at h = 0.1 s keep
//! `d_s − 2·limit·h²` through their infeasible samples but stop short of
//! their goals (a deadlock); twenty on a 30 m circle have thousands of
//! infeasible samples and pass closer than `d_s`.
//!
//! **Crowds** ([`Crowd::RightHand`], `[safety] crowd = "right_hand"`).
//! Before the rows act, a vehicle that closes on a heard neighbour (or
//! whose command points at it) turns its nominal command clockwise by
//! `θ = θ_max·w`, `θ_max` = 1 rad, `w` rising from 0 at `3·d_s` beyond the
//! gap's edge to 1 at it, the largest `w` over its neighbours; the barrier
//! rows then act on the turned command as before. Every vehicle turning to
//! its right makes a meeting at a circle's centre a roundabout: each
//! circulates until its goal lies outward, then leaves. A heuristic (the
//! classical right-hand rule of ship and robot traffic), not a planner:
//! it breaks the symmetry that deadlocks the plain filter. Measured
//! (crates/shoal-sim/tests/barrier.rs): 8 on a 15 m circle and 20 or 30
//! on a 30 m one reach their goals with no infeasible sample and the least
//! distance above `d_s`; over random swaps of 2–30 at `h` = 0.05–0.5 s it
//! stays above `d_s − 2·limit·h²`; fifty on a 30 m circle are too many
//! (infeasible samples, a deadlock, reported). It changes commands within
//! `4·d_s` of a neighbour even when no row binds: formations tighter than
//! that fly a little differently with it.
//!
//! **Torpedoes** (`min_speed` > 0: REMUS 100, whose guidance integrates
//! the acceleration command into a velocity it flies as speed and course,
//! and which below `u_min` holds `u_min` and weaves about its course).
//! Braking is not theirs to use: whenever the rows act, one more hard row
//! keeps the command from slowing the vehicle's horizontal speed `|v|`
//! below `u_min` within the period, `−v̂ᵀu ≤ (|v| − u_min)⁺/h`, so the QP
//! finds its way by turning (and, in 3-D, by climbing or diving). The
//! limit must be within what the guidance passes (its `a_max`). Measured
//! (tests/safety_filter.rs, `remus/crossing-law-b`): five swapping sides at
//! 1.5 m/s keep the safety distance. Not covered: a formation that asks
//! its vehicles to slow below `u_min` near one another, where the weave
//! the filter does not see takes them across each other's paths; the
//! depth envelope (the filter may send a vehicle up or down).
//!
//! **The limit** clamps every command (an actuator limit assumed by the
//! braking barrier); [`Filtered::changed`] counts only what the barrier rows
//! change beyond that clamp.
//!
//! **Not guaranteed**: the barrier keeps pairs apart, not the formation:
//! vehicles whose goals lie across each other's paths can stop short of
//! them (a deadlock), with or without the right-hand rule; the split
//! assumes the neighbour runs the same filter on the same broadcasts.

use crate::filter::{CommandFilter, FilterInput, Filtered};
use crate::projection::{Row, Rows, MAX_ROWS};
use shoal_consensus::{Inbox, Order, Third, LEADER};

/// The least closing speed a vehicle is counted with when a pair's
/// deficit is shared (m/s): a vehicle at rest still takes a small part.
const SHARE_FLOOR: f64 = 0.05;

/// How near the gap's edge the braking barrier's slope is taken (m): it
/// is infinite at the edge itself.
const GAP_FLOOR: f64 = 1e-3;

/// The right-hand rule's largest turn of the nominal command (rad, about
/// 57°): enough that vehicles meeting at a circle's centre circulate
/// instead of pressing inwards (with a sideways push of half the limit
/// instead, eight on a 15 m circle still formed a ring that turned too
/// slowly to let anyone through in 80 s).
const TURN_MAX: f64 = 1.0;

/// How far beyond the gap's edge the right-hand rule starts to turn, in
/// safety distances: from `d_s + δ + 3·d_s` to full turn at `d_s + δ`.
/// Formations whose neighbours keep more than `4·d_s` apart never turn.
const REACH: f64 = 3.0;

/// The safety filter's settings (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Barrier {
    /// The safety distance `d_s` (m, centre to centre).
    pub distance: f64,
    /// The barrier rate `κ` (1/s): how fast a pair may approach `d`
    /// (`Ḃ ≥ −κB`); `κh ≤ 1`.
    pub rate: f64,
    /// The command limit per coordinate (m/s for velocity commands, m/s²
    /// for accelerations, of which the barrier counts on a quarter for
    /// braking, [`Barrier::braking`]); `f64::INFINITY` for none (velocity
    /// commands only).
    pub limit: f64,
    /// The control period `h` (s), which sets the tightening `δ`.
    pub h: f64,
    /// What the command is.
    pub order: Order,
    /// How a vehicle gives way in a crowd (none by default).
    pub crowd: Crowd,
    /// The least horizontal speed the vehicle flies at (m/s; 0 for
    /// vehicles that can stop): below it a torpedo's fins lose authority,
    /// so the filter never asks it to slow further and avoids by turning.
    pub min_speed: f64,
}

/// How a vehicle gives way to the neighbours ahead of it, before the
/// barrier rows act (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Crowd {
    /// No giving way: the barrier alone.
    #[default]
    None,
    /// The right-hand rule: a vehicle that closes on a heard neighbour
    /// within reach, or whose command points at it, turns its nominal
    /// command to the right (clockwise seen from above) before the barrier
    /// rows act, so that encounters become roundabouts instead of
    /// squeezes. The horizontal coordinates only.
    RightHand,
}

impl Crowd {
    /// Every rule with its name in files (`[safety] crowd`).
    pub const ALL: [(Crowd, &'static str); 2] =
        [(Crowd::None, "none"), (Crowd::RightHand, "right_hand")];

    /// The rule's name in files.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(c, _)| *c == self)
            .map_or("none", |(_, n)| n)
    }

    /// The rule a file names, if any.
    pub fn from_name(name: &str) -> Option<Crowd> {
        Self::ALL.iter().find(|(_, n)| *n == name).map(|(c, _)| *c)
    }
}

/// Why a [`Barrier`] cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("safety filter `{setting}` {why}")]
pub struct BarrierError {
    /// The setting at fault (`distance`, `rate`, `limit`, `min_speed`).
    pub setting: &'static str,
    /// What is wrong with it.
    pub why: String,
}

impl Barrier {
    /// Checks the settings (the one place these rules live).
    pub fn validate(&self) -> Result<(), BarrierError> {
        let bad = |setting, why: String| Err(BarrierError { setting, why });
        if !(self.distance.is_finite() && self.distance > 0.0) {
            return bad(
                "distance",
                format!("must be finite and > 0, got {}", self.distance),
            );
        }
        if !(self.rate.is_finite() && self.rate > 0.0) {
            return bad("rate", format!("must be finite and > 0, got {}", self.rate));
        }
        if self.rate * self.h > 1.0 {
            return bad(
                "rate",
                format!(
                    "times the period h = {} s must be at most 1 (the barrier is kept between samples only then), got {}; at most {}",
                    self.h,
                    self.rate,
                    1.0 / self.h
                ),
            );
        }
        if !(self.min_speed.is_finite() && self.min_speed >= 0.0) {
            return bad(
                "min_speed",
                format!("must be finite and >= 0, got {}", self.min_speed),
            );
        }
        let needs_finite = self.order == Order::Second;
        if self.limit.is_nan() || self.limit <= 0.0 || (needs_finite && !self.limit.is_finite()) {
            return bad(
                "limit",
                if needs_finite {
                    format!(
                        "must be finite and > 0 for acceleration commands (it is the braking acceleration), got {}",
                        self.limit
                    )
                } else {
                    format!("must be > 0, got {}", self.limit)
                },
            );
        }
        Ok(())
    }

    /// The tightening `δ` of the distance for the sample period (m).
    pub fn margin(&self) -> f64 {
        match self.order {
            Order::First => 0.0,
            Order::Second => self.limit * self.h * self.h,
        }
    }

    /// The barrier row against a neighbour at relative position `p` and
    /// relative velocity `v` (own minus theirs), as `(a, b)` with
    /// `aᵀu ≤ b`; `None` for a coincident pair (no direction to push).
    fn row<const D: usize>(
        &self,
        p: [f64; D],
        vi: [f64; D],
        vj: [f64; D],
    ) -> Option<([f64; D], f64)> {
        let r = p.iter().map(|x| x * x).sum::<f64>().sqrt();
        if r < 1e-9 {
            return None;
        }
        let n: [f64; D] = p.map(|x| x / r);
        let v: [f64; D] = std::array::from_fn(|c| vi[c] - vj[c]);
        let nv: f64 = (0..D).map(|c| n[c] * v[c]).sum();
        let gap = r - (self.distance + self.margin()) - (-nv).max(0.0) * self.h;
        let a = n.map(|x| -x);
        // The pair's room `c` in `nᵀ(u_i − u_j) ≥ −c`.
        let room = match self.order {
            Order::First => self.rate * gap,
            Order::Second => {
                let vv: f64 = v.iter().map(|x| x * x).sum();
                let ab = self.braking();
                // `√(2a_b g)` continued as `−√(2a_b|g|)` inside the gap, so
                // a pair already too close is pushed apart, not only slowed;
                // its slope `a_b/√(2a_b|g|)` is capped 1 mm from the edge
                // (`s`, the same root wherever the gap is wider).
                let root = (2.0 * ab * gap.abs()).sqrt();
                let s = if gap.abs() >= GAP_FLOOR {
                    root
                } else {
                    (2.0 * ab * GAP_FLOOR).sqrt()
                };
                let root = if gap >= 0.0 { root } else { -root };
                let pull = ab * nv / s;
                self.rate * (root + nv) + pull + (vv - nv * nv).max(0.0) / r
            }
        };
        // Room is shared evenly; a deficit (the pair must brake) falls on
        // the vehicle that closes, in proportion to how fast it closes
        // (both compute the same shares from the same broadcasts).
        let share = if room >= 0.0 {
            0.5
        } else {
            let own = (-(0..D).map(|c| n[c] * vi[c]).sum::<f64>()).max(0.0) + SHARE_FLOOR;
            let theirs = ((0..D).map(|c| n[c] * vj[c]).sum::<f64>()).max(0.0) + SHARE_FLOOR;
            own / (own + theirs)
        };
        Some((a, share * room))
    }

    /// How strongly a vehicle gives way to one neighbour at relative
    /// position `p` (own minus theirs), from 0 to 1: only while the pair
    /// closes or the nominal command `u0` points at the neighbour, rising
    /// from 0 at [`REACH`] safety distances beyond the gap's edge to 1 at
    /// it.
    fn give_way<const D: usize>(
        &self,
        p: &[f64; D],
        vi: &[f64; D],
        vj: &[f64; D],
        u0: &[f64; D],
    ) -> f64 {
        let r = p.iter().map(|x| x * x).sum::<f64>().sqrt();
        let closing: f64 = -(0..D).map(|c| p[c] * (vi[c] - vj[c])).sum::<f64>();
        let toward: f64 = -(0..D).map(|c| p[c] * u0[c]).sum::<f64>();
        if closing <= 0.0 && toward <= 0.0 {
            return 0.0;
        }
        let gap = r - self.distance - self.margin();
        (1.0 - gap / (REACH * self.distance)).clamp(0.0, 1.0)
    }

    /// The braking acceleration the barrier assumes of a pair (m/s²): a
    /// quarter of the limit, so that a vehicle braking for one neighbour
    /// keeps authority for the others (with half the limit, four-vehicle
    /// swaps at the shortest periods came closer than the property test's
    /// margin allows).
    pub fn braking(&self) -> f64 {
        0.25 * self.limit
    }

    fn filter_in<const D: usize, I: Inbox<P>, const P: usize>(
        &self,
        cx: &FilterInput<'_, I, P>,
        command: &mut [f64; P],
    ) -> Filtered {
        let inbox = cx.inbox;
        let own = &inbox.own_msgs()[cx.i];
        let (pi, vi) = cx.actual(cx.i as u32, &own.pos, &own.vel, &own.raw);
        let vi: [f64; D] = std::array::from_fn(|c| vi[c]);
        let u0: [f64; D] = std::array::from_fn(|c| command[c]);
        let mut rows = Rows::<D>::default();
        let boxed = self.limit.is_finite();
        let reserve = if boxed { 2 * D } else { 0 };
        let mut coincident = false;
        // The barrier rows; should a vehicle hear more neighbours whose rows
        // reach into its box than the rows hold, the most demanding (least
        // `b`: nearest or closing fastest) are kept, and the sample is
        // reported infeasible.
        let mut dropped = false;
        let mut turn = 0.0_f64;
        inbox.for_each_heard(cx.i, |m| {
            if m.from == LEADER {
                return;
            }
            let (pj, vj) = cx.actual(m.from, &m.pos, &m.vel, &m.raw);
            let p: [f64; D] = std::array::from_fn(|c| pi[c] - pj[c]);
            let vj: [f64; D] = std::array::from_fn(|c| vj[c]);
            let Some((a, b)) = self.row(p, vi, vj) else {
                coincident = true;
                return;
            };
            if self.crowd == Crowd::RightHand {
                turn = turn.max(self.give_way(&p, &vi, &vj, &u0));
            }
            // A row the whole box meets constrains nothing.
            if boxed && b >= self.limit * a.iter().map(|x| x.abs()).sum::<f64>() {
                return;
            }
            if rows.len() + reserve < MAX_ROWS {
                rows.push(a, b, true);
                return;
            }
            dropped = true;
            let (k, loosest) = rows
                .as_slice()
                .iter()
                .enumerate()
                .map(|(k, r)| (k, r.b))
                .max_by(|x, y| x.1.total_cmp(&y.1))
                .expect("full");
            if b < loosest {
                rows.set(k, Row { a, b, soft: true });
            }
        });
        let mut out = Filtered {
            infeasible: coincident || dropped,
            ..Filtered::default()
        };
        let mut u0 = u0;
        if turn > 0.0 {
            // The right-hand rule: the nominal command turned clockwise by
            // up to TURN_MAX, for the neighbour that asks most.
            let th = -TURN_MAX * turn;
            let (sn, cs) = th.sin_cos();
            let (x, y) = (u0[0], u0[1]);
            u0[0] = cs * x - sn * y;
            u0[1] = sn * x + cs * y;
            out.changed = true;
            command[..D].copy_from_slice(&u0);
        }
        // The command clamped to the limit: the nearest point of the box,
        // so the answer whenever it meets every barrier row too (most
        // samples: the rows that reach into the box are not active).
        let clamped: [f64; D] = std::array::from_fn(|c| u0[c].clamp(-self.limit, self.limit));
        let meets = |rows: &Rows<D>| {
            rows.as_slice()
                .iter()
                .all(|r| (0..D).map(|c| r.a[c] * clamped[c]).sum::<f64>() <= r.b)
        };
        if rows.is_empty() || meets(&rows) {
            if boxed {
                command[..D].copy_from_slice(&clamped);
            }
            return out;
        }
        if self.min_speed > 0.0 && self.order == Order::Second {
            // The speed floor of a torpedo: slow by at most what is left
            // above `u_min` this period, `−v̂ᵀu ≤ (|v| − u_min)⁺/h`
            // (horizontal), a hard row: it avoids by turning.
            let speed = (vi[0] * vi[0] + vi[1] * vi[1]).sqrt();
            if speed > 1e-9 {
                let mut a = [0.0; D];
                a[0] = -vi[0] / speed;
                a[1] = -vi[1] / speed;
                rows.push(a, ((speed - self.min_speed) / self.h).max(0.0), false);
            }
        }
        if boxed {
            for c in 0..D {
                let mut e = [0.0; D];
                e[c] = 1.0;
                rows.push(e, self.limit, false);
                e[c] = -1.0;
                rows.push(e, self.limit, false);
            }
        }
        let Some(s) = rows.solve_relaxed(&u0) else {
            // The box alone always has a point: unreachable, kept safe.
            out.infeasible = true;
            return out;
        };
        if s.slack > 0.0 {
            out.infeasible = true;
            out.slack = s.slack;
        }
        // The limit alone clamps a command (an actuator limit); what the
        // barrier rows change beyond that clamp is the filter's activity.
        for c in 0..D {
            if s.u[c] != command[c].clamp(-self.limit, self.limit) {
                out.changed = true;
            }
            command[c] = s.u[c];
        }
        out
    }
}

impl<const P: usize> CommandFilter<P> for Barrier {
    fn filter<I: Inbox<P>>(&self, cx: &FilterInput<'_, I, P>, command: &mut [f64; P]) -> Filtered {
        if P == 3 && cx.third == Third::Depth {
            self.filter_in::<3, I, P>(cx, command)
        } else {
            self.filter_in::<2, I, P>(cx, command)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn first(rate: f64) -> Barrier {
        Barrier {
            distance: 2.0,
            rate,
            limit: f64::INFINITY,
            h: 0.1,
            order: Order::First,
            crowd: Crowd::None,
            min_speed: 0.0,
        }
    }

    #[test]
    fn settings_are_checked() {
        assert!(first(1.0).validate().is_ok());
        let e = first(20.0).validate().unwrap_err();
        assert_eq!(e.setting, "rate");
        assert!(e.to_string().contains("at most 10"), "{e}");
        let mut b = first(1.0);
        b.order = Order::Second;
        assert_eq!(b.validate().unwrap_err().setting, "limit");
        b.limit = 1.0;
        assert!(b.validate().is_ok());
        assert_eq!(b.margin(), 1.0 * 0.1 * 0.1);
        b.min_speed = -0.5;
        assert_eq!(b.validate().unwrap_err().setting, "min_speed");
        b.min_speed = 0.5;
        assert!(b.validate().is_ok());
        b.distance = f64::NAN;
        assert_eq!(b.validate().unwrap_err().setting, "distance");
    }

    #[test]
    fn a_velocity_command_may_close_at_half_the_rate_times_the_gap() {
        // i 5 m east of j, both at rest: room κ(r − d_s) = 3 m/s, half each:
        // -u_x ≤ 1.5, i may approach at 1.5 m/s.
        let (a, b) = first(1.0).row([5.0, 0.0], [0.0; 2], [0.0; 2]).unwrap();
        assert_eq!(a, [-1.0, -0.0]);
        assert!((b - 1.5).abs() < 1e-15, "{b}");
        // Coincident vehicles have no direction.
        assert!(first(1.0).row([0.0, 0.0], [0.0; 2], [0.0; 2]).is_none());
    }

    #[test]
    fn a_deficit_falls_on_the_vehicle_that_closes() {
        let b = Barrier {
            distance: 2.0,
            rate: 1.0,
            limit: 1.0,
            h: 0.1,
            order: Order::Second,
            crowd: Crowd::None,
            min_speed: 0.0,
        };
        // j closes on a resting i at 2 m/s from 3 m: both must brake.
        let p = [3.0, 0.0];
        let (_, resting) = b.row(p, [0.0, 0.0], [2.0, 0.0]).unwrap();
        let (_, closing) = b.row([-3.0, 0.0], [2.0, 0.0], [0.0, 0.0]).unwrap();
        assert!(resting < 0.0 && closing < 0.0, "{resting} {closing}");
        // The closing vehicle's share is 2.05/2.1 of the deficit, the
        // resting one's 0.05/2.1.
        assert!(
            (closing / resting - 2.05 / 0.05).abs() < 1e-9,
            "{closing} {resting}"
        );
    }

    #[test]
    fn the_right_hand_rule_turns_only_near_a_neighbour_it_closes_on() {
        let b = Barrier {
            crowd: Crowd::RightHand,
            ..first(1.0)
        };
        let toward = [-1.0, 0.0];
        // i 3 m east of j (the gap's edge is 2 m, full reach 6 m beyond).
        let near = [3.0, 0.0];
        assert!(
            (b.give_way(&near, &[0.0; 2], &[0.0; 2], &toward) - (1.0 - 1.0 / 6.0)).abs() < 1e-12
        );
        // At the edge: full turn; beyond the reach: none.
        assert_eq!(b.give_way(&[2.0, 0.0], &[0.0; 2], &[0.0; 2], &toward), 1.0);
        assert_eq!(b.give_way(&[8.5, 0.0], &[0.0; 2], &[0.0; 2], &toward), 0.0);
        // Moving away and commanded away: none, however near.
        assert_eq!(b.give_way(&near, &[1.0, 0.0], &[0.0; 2], &[1.0, 0.0]), 0.0);
        // Commanded away but closing (j catches up): it gives way.
        assert!(b.give_way(&near, &[0.0; 2], &[1.0, 0.0], &[1.0, 0.0]) > 0.0);
    }
}
