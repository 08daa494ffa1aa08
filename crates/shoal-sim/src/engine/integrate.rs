//! Phase 3 — integration, the hot loop: every plant advances by one step
//! `dt` (RK4, or a closed form where exact) under its held command, and its
//! error metrics and divergence flag are updated. On the step before a
//! sample the same pass writes the next broadcasts; on a fused sample it
//! first computes each follower's new command ([`PreStep`]).
//!
//! Followers step in groups of [`Plant::GROUP`] ([`Plant::step_group`]:
//! four in SIMD lanes for vessels and torpedoes, pairs for point masses);
//! either way each follower's arithmetic is the one-at-a-time result bit
//! for bit, and the groups do not depend on the thread count.

use super::world::Slot;
use super::Engine;
use crate::actuators::ActuatorWatch;
use crate::filter::CommandFilter;
use crate::parallel::each_group_mut2;
use crate::plant::{Actuation, Plant, PlantState};
use shoal_consensus::{position_error, tracking_error, FormationAt, Law, Message};
use std::sync::atomic::{AtomicBool, Ordering};

/// Whether a follower may go on: a finite state and a planar error `e`
/// within the divergence bound (false for a NaN error).
#[inline(always)]
pub(super) fn is_sound<S: PlantState>(s: &S, e: f64, bound: f64) -> bool {
    s.is_finite() && e <= bound
}

/// Per-step constants shared by every follower's integration.
pub(super) struct StepConsts<'a, const P: usize> {
    pub(super) dt: f64,
    pub(super) t1: f64,
    pub(super) lp: [f64; P],
    /// The formation at `t1`.
    pub(super) form: FormationAt<'a>,
    pub(super) first_order: bool,
    pub(super) water: shoal_hydro::Water<'a>,
    pub(super) band: f64,
    pub(super) bound: f64,
    pub(super) any_bad: &'a AtomicBool,
    /// The actuators' full ranges ([`Plant::actuators`]; infinite when
    /// there are none).
    pub(super) ranges: [f64; 3],
}

/// What a plant-step pass does first for each follower: nothing (`()`), or
/// on a fused sample its new command (the sample's `Hold`). A trait rather
/// than a closure so that it is always inlined into the pass.
pub(super) trait PreStep<S: PlantState, const P: usize>: Sync {
    fn apply(&self, i: usize, slot: &mut Slot<S, P>);
}

impl<S: PlantState, const P: usize> PreStep<S, P> for () {
    #[inline(always)]
    fn apply(&self, _: usize, _: &mut Slot<S, P>) {}
}

impl<const P: usize, L: Law<P>, Pl: Plant<P>, F: CommandFilter<P>> Engine<P, L, Pl, F> {
    /// Advances follower `i`'s plant by `dt` and updates its metrics.
    #[inline]
    fn integrate(&self, i: usize, slot: &mut Slot<Pl::State, P>, k: &StepConsts<'_, P>) {
        let (s, act) = self
            .plant
            .step(&slot.state, &slot.held, k.first_order, k.dt, k.water);
        self.account(i, slot, s, act, k);
    }

    /// [`Engine::integrate_all`] for one follower (fleets smaller than a
    /// group, and the last followers).
    #[inline(always)]
    fn integrate_one(
        &self,
        i: usize,
        slot: &mut Slot<Pl::State, P>,
        next: &mut Message<P>,
        pre: &impl PreStep<Pl::State, P>,
        k: &StepConsts<'_, P>,
        next_sample: bool,
    ) {
        pre.apply(i, slot);
        self.integrate(i, slot, k);
        if next_sample {
            *next = self.message(i, &slot.state, &k.form);
        }
    }

    /// A plant step over the whole fleet: `pre.apply(i, slot)` first (on a
    /// fused sample, each follower's new command; otherwise nothing), the
    /// plant step and the metrics, and the next broadcasts when
    /// `next_sample` — in groups of [`Plant::GROUP`].
    #[inline(always)]
    pub(super) fn integrate_all(
        &self,
        slots: &mut [Slot<Pl::State, P>],
        msgs_next: &mut [Message<P>],
        pre: &impl PreStep<Pl::State, P>,
        k: &StepConsts<'_, P>,
        next_sample: bool,
        par: bool,
    ) {
        const {
            assert!(
                matches!(Pl::GROUP, 1 | 2 | 4 | 8),
                "Plant::GROUP must be 1, 2, 4 or 8"
            )
        };
        let pass = (slots, msgs_next, pre, k, next_sample, par);
        match Pl::GROUP {
            1 => self.integrate_groups::<1>(pass),
            2 => self.integrate_groups::<2>(pass),
            4 => self.integrate_groups::<4>(pass),
            _ => self.integrate_groups::<8>(pass),
        }
    }

    /// [`Engine::integrate_all`] in groups of `G` ([`Plant::step_group`]),
    /// the last `len % G` followers one at a time.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn integrate_groups<const G: usize>(
        &self,
        (slots, msgs_next, pre, k, next_sample, par): (
            &mut [Slot<Pl::State, P>],
            &mut [Message<P>],
            &impl PreStep<Pl::State, P>,
            &StepConsts<'_, P>,
            bool,
            bool,
        ),
    ) {
        each_group_mut2::<G, _, _>(
            slots,
            msgs_next,
            par,
            |i, slot, next| self.integrate_one(i, slot, next, pre, k, next_sample),
            // Index loops over `0..G` (unrolled; the arrays' iterators by
            // value measured slower here).
            |i, group, next| {
                for j in 0..G {
                    pre.apply(i + j, group[j]);
                }
                let out = self.plant.step_group::<G>(
                    std::array::from_fn(|j| &group[j].state),
                    std::array::from_fn(|j| &group[j].held),
                    k.first_order,
                    k.dt,
                    k.water,
                );
                for j in 0..G {
                    self.account(i + j, group[j], out[j].0, out[j].1, k);
                }
                if next_sample {
                    for j in 0..G {
                        *next[j] = self.message(i + j, &group[j].state, &k.form);
                    }
                }
            },
        );
    }

    /// Stores follower `i`'s new state and updates its error metrics and
    /// divergence flag.
    #[inline(always)]
    fn account(
        &self,
        i: usize,
        slot: &mut Slot<Pl::State, P>,
        s: Pl::State,
        act: Actuation,
        k: &StepConsts<'_, P>,
    ) {
        slot.state = s;
        slot.watch.observe(&self.plant.force(&s), &k.ranges);
        let (pos, _) = self.plant.pose(&s);
        let (d, _, _) = self.offset(i, &k.form);
        let e = position_error(&tracking_error(&pos, &k.lp, &d, Pl::THIRD), Pl::THIRD);
        let a = &mut slot.acc;
        a.sum_sq += e * e * k.dt;
        a.max = a.max.max(e);
        a.last = e;
        if e > k.band {
            a.last_outside = k.t1;
        }
        a.effort += act.effort * k.dt;
        if act.saturated {
            a.sat_time += k.dt;
        }
        if act.rate_limited {
            a.rate_time += k.dt;
        }
        if !is_sound(&s, e, k.bound) {
            k.any_bad.store(true, Ordering::Relaxed);
        }
    }
}
