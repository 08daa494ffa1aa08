//! Phase 2 — the control sample, every `h/dt` plant steps:
//! 1. every follower broadcasts its formation-shifted state (a [`Message`]);
//! 2. the topology is updated from the broadcast positions (law S's radius
//!    neighbourhoods, law C's maintained edges; fixed graphs stay);
//! 3. the channel delivers packets (or, with no channel effects, each
//!    follower reads the broadcast snapshot directly);
//! 4. laws that broadcast sign terms (S, C) compute and send them;
//! 5. every follower computes its command from its inbox, adds the
//!    formation feed-forward, and holds it (zero-order hold) until the next
//!    sample — in the same pass as the plant step that follows, when the
//!    step is fused (see [`Engine::step`]);
//! 6. connectivity figures are taken (`connectivity.rs`).

use super::integrate::{PreStep, StepConsts};
use super::world::{Mailbox, Slot, TopologyState, World};
use super::Engine;
use crate::actuators::ActuatorWatch;
use crate::filter::{CommandFilter, FilterInput};
use crate::parallel::each_mut;
use crate::plant::{Plant, PlantState};
use shoal_consensus::{
    FormationAt, Inbox, Law, LeaderState, Message, Order, SnapshotInbox, Topology,
};

/// The plant step a sample's command pass also takes (see
/// [`Engine::step`]).
#[derive(Clone, Copy)]
pub(super) struct FusedStep<'a, 'k, const P: usize> {
    pub(super) consts: &'a StepConsts<'k, P>,
    pub(super) next_sample: bool,
}

/// Every follower's command from `inbox` ([`Engine::hold`]).
struct Hold<'a, E, I> {
    engine: &'a E,
    inbox: &'a I,
    form: FormationAt<'a>,
    t: f64,
    first_sample: bool,
}

impl<const P: usize, L: Law<P>, Pl: Plant<P>, F: CommandFilter<P>, I: Inbox<P>>
    PreStep<Pl::State, P> for Hold<'_, Engine<P, L, Pl, F>, I>
{
    #[inline(always)]
    fn apply(&self, i: usize, slot: &mut Slot<Pl::State, P>) {
        self.engine
            .hold(i, self.inbox, slot, &self.form, self.t, self.first_sample)
    }
}

/// What steps 3–5 of one sample read and write, apart from the topology.
struct Decide<'a, 'f, S: PlantState, const P: usize> {
    fleet: &'a mut [Slot<S, P>],
    mailbox: &'a mut Mailbox<P>,
    fused: Option<FusedStep<'f, 'f, P>>,
    leader_msg: Message<P>,
    leader: &'a LeaderState,
    /// The sample's index.
    k: u64,
    /// The sample's time (s).
    t: f64,
    first_sample: bool,
    par: bool,
}

impl<const P: usize, L: Law<P>, Pl: Plant<P>, F: CommandFilter<P>> Engine<P, L, Pl, F> {
    /// The held command of follower `i` (law output plus formation
    /// feed-forward, through the command filter), accumulating the
    /// chattering metric and the filter's figures.
    #[inline(always)]
    fn hold<I: Inbox<P>>(
        &self,
        i: usize,
        inbox: &I,
        slot: &mut Slot<Pl::State, P>,
        form: &FormationAt<'_>,
        t: f64,
        first_sample: bool,
    ) {
        let u = self.law.command(i, inbox);
        let (_, dd, ddd) = self.offset(i, form);
        let order = self.law.order();
        let ff = if order == Order::First { dd } else { ddd };
        let mut held: [f64; P] = std::array::from_fn(|c| u[c] + ff[c]);
        if F::ACTIVE {
            let cx = FilterInput {
                i,
                t,
                h: self.config.h,
                previous: slot.held,
                first_sample,
                order,
                third: Pl::THIRD,
                inbox,
                form,
            };
            let f = self.filter.filter(&cx, &mut held);
            slot.acc.filter.add(&f);
        }
        slot.watch.close_sample();
        if !first_sample {
            slot.acc.chatter += held
                .iter()
                .zip(&slot.held)
                .map(|(a, b)| (a - b).abs())
                .sum::<f64>();
        }
        slot.held = held;
    }

    /// Step 1 of a sample: every follower's broadcast, unless the previous
    /// integration pass already wrote it (`msgs_fresh`).
    fn broadcast(&self, w: &mut World<Pl::State, P>, leader: &LeaderState) {
        let mb = &mut w.mailbox;
        if mb.msgs_fresh {
            std::mem::swap(&mut mb.msgs, &mut mb.msgs_next);
            mb.msgs_fresh = false;
        } else {
            let slots = &w.fleet;
            let par = self.parallel(slots.len());
            let form = self.formation.at(leader);
            each_mut(&mut mb.msgs, par, |i, m| {
                *m = self.message(i, &slots[i].state, &form)
            });
        }
    }

    /// A control sample at `w.clock.t`; with `fused`, the command pass also
    /// takes the plant step that follows.
    pub(super) fn sample(&self, w: &mut World<Pl::State, P>, fused: Option<FusedStep<'_, '_, P>>) {
        let par = self.parallel(w.fleet.len());
        let k = w.clock.samples;
        let leader = self.trajectory.state(w.clock.t);
        let (lp, lv, _) = leader.coords::<P>(Pl::THIRD);
        let leader_msg = Message {
            pos: lp,
            vel: lv,
            sign: [0.0; P],
            raw: leader.pos,
        };
        // 1. Broadcast.
        self.broadcast(w, &leader);
        w.mailbox.leader = leader_msg;
        let switching = !matches!(w.links.topology, TopologyState::Fixed(_));
        if switching {
            let mb = &mut w.mailbox;
            let msgs = &mb.msgs;
            each_mut(&mut mb.raw, par, |i, r| *r = msgs[i].raw);
        }
        // 2. Topology.
        let raw = &w.mailbox.raw;
        let links_changed = match &mut w.links.topology {
            TopologyState::Fixed(_) => false,
            TopologyState::Radius(r) => r.update_with(raw, leader.pos, par),
            TopologyState::Maintained(m) => {
                m.update(raw, leader.pos);
                true
            }
        };
        // 3–5. Channel, signs, commands: one monomorphised `decide` per
        // topology kind.
        let cx = Decide {
            fleet: &mut w.fleet,
            mailbox: &mut w.mailbox,
            fused,
            leader_msg,
            leader: &leader,
            k,
            t: w.clock.t,
            first_sample: k == 0,
            par,
        };
        let links = &mut w.links;
        let topology = &links.topology;
        let decide = || match topology {
            TopologyState::Fixed(g) => self.decide(g, cx),
            TopologyState::Radius(r) => self.decide(r, cx),
            TopologyState::Maintained(m) => self.decide(m, cx),
        };
        // 6. Connectivity: whether M̂ > 0 on radius neighbourhoods. M̂
        // depends on the links only, so the answer is reused while they stay
        // the same (most samples: neighbours change rarely at h); otherwise a
        // serial graph search that reads only the topology, which a parallel
        // run does beside the command passes.
        let tracked = links.connectivity.is_some();
        let known = if links_changed { None } else { links.last_pd };
        let reach = &mut links.reach;
        let mut test = || match (topology, tracked) {
            (TopologyState::Radius(r), true) => {
                Some(known.unwrap_or_else(|| reach.leader_reaches_all(r)))
            }
            _ => None,
        };
        let searches = known.is_none() && tracked && matches!(topology, TopologyState::Radius(_));
        let positive_definite = if par && searches {
            rayon::join(test, decide).0
        } else {
            decide();
            test()
        };
        w.links.last_pd = positive_definite;
        self.connectivity(w, leader.pos, positive_definite);
        w.clock.samples += 1;
    }

    /// Steps 3–5 of a sample on a concrete topology.
    #[inline]
    fn decide<T: Topology>(&self, topo: &T, cx: Decide<'_, '_, Pl::State, P>) {
        let Decide {
            fleet,
            mailbox,
            fused,
            leader_msg,
            leader,
            k,
            t,
            first_sample,
            par,
        } = cx;
        let Mailbox {
            msgs,
            msgs_next,
            signs,
            channel,
            ..
        } = mailbox;
        let uses_signs = self.law.uses_signs();
        if let Some(ch) = channel.as_mut() {
            ch.store(k, msgs, leader_msg);
            ch.deliver(k, topo, msgs, &leader_msg, par);
            if uses_signs {
                {
                    let inbox = ch.inbox(msgs, Pl::THIRD);
                    each_mut(signs, par, |i, s| *s = self.law.sign(i, &inbox));
                }
                each_mut(msgs, par, |i, m| m.sign = signs[i]);
                ch.store_signs(k, msgs, par);
            }
            let inbox = ch.inbox(msgs, Pl::THIRD);
            self.commands(
                &inbox,
                fleet,
                msgs_next,
                fused,
                leader,
                t,
                first_sample,
                par,
            );
        } else {
            if uses_signs {
                {
                    let inbox = SnapshotInbox {
                        topology: topo,
                        msgs,
                        leader: leader_msg,
                        third: Pl::THIRD,
                    };
                    each_mut(signs, par, |i, s| *s = self.law.sign(i, &inbox));
                }
                each_mut(msgs, par, |i, m| m.sign = signs[i]);
            }
            let inbox = SnapshotInbox {
                topology: topo,
                msgs,
                leader: leader_msg,
                third: Pl::THIRD,
            };
            self.commands(
                &inbox,
                fleet,
                msgs_next,
                fused,
                leader,
                t,
                first_sample,
                par,
            );
        }
    }

    /// Step 5 of a sample: every follower's command, and with `fused` the
    /// plant step in the same pass.
    fn commands<I: Inbox<P>>(
        &self,
        inbox: &I,
        slots: &mut [Slot<Pl::State, P>],
        msgs_next: &mut [Message<P>],
        fused: Option<FusedStep<'_, '_, P>>,
        leader: &LeaderState,
        t: f64,
        first_sample: bool,
        par: bool,
    ) {
        let hold = Hold {
            engine: self,
            inbox,
            form: self.formation.at(leader),
            t,
            first_sample,
        };
        match fused {
            None => each_mut(slots, par, |i, slot| hold.apply(i, slot)),
            Some(f) => self.integrate_all(slots, msgs_next, &hold, f.consts, f.next_sample, par),
        }
    }
}
