//! The channel's delivery phase when packets travel as frames over the
//! acoustic network (`network.rs` has the model): per receiver and graph
//! link, the newest frame whose arrival ended since the last sample,
//! decoded or lost (range, half-duplex, link budget, then the stages),
//! and the network's totals.

use super::network::{LeaderLink, Network};
use super::stages::{Packet, Reading, Route};
use super::{key, ChannelState, LinkCopy, NetworkStats, Receiver};
use rand::Rng;
use shoal_consensus::{Link, Message, Topology, LEADER};

impl<const P: usize> ChannelState<P> {
    /// Delivers sample `k`'s frames over `topology` (`deliver` with a
    /// network).
    pub(super) fn deliver_frames<T: Topology>(
        &mut self,
        k: u64,
        topology: &T,
        msgs: &[Message<P>],
        leader: &Message<P>,
        parallel: bool,
    ) {
        let channel = &self.channel;
        let Some(net) = channel.network.as_ref() else {
            return;
        };
        let h = self.h;
        let len = self.ring.len();
        let ring = &self.ring;
        let leader_ring = &self.leader_ring;
        let slots = net.slots(msgs.len());
        let t = k as f64 * h;
        let budget = &net.modem.budget;
        let bytes = net.modem.frame_bytes;
        crate::parallel::each_mut(&mut self.receivers, parallel, |i, rx| {
            let Receiver {
                links,
                next,
                memory,
                rng,
                stats,
                frames,
            } = rx;
            let ns = stats.network.get_or_insert_with(Default::default);
            next.clear();
            let mut old = 0usize;
            let me = msgs[i].raw;
            let my_slot = net.slot_of(Some(i));
            topology.for_each_link(i, |l: Link| {
                while old < links.len() && key(links[old].from) < key(l.from) {
                    old += 1;
                }
                let held = (old < links.len() && links[old].from == l.from).then(|| links[old]);
                let mut copy = held;
                if l.from == LEADER && net.leader == LeaderLink::Plan {
                    // The mission plan: the leader's state now, no frame.
                    copy = Some(LinkCopy {
                        from: l.from,
                        weight: l.weight,
                        msg: *leader,
                        stamp: k as i64,
                        sign_pending: false,
                    });
                } else {
                    let (sender_now, slot) = if l.from == LEADER {
                        (leader, net.slot_of(None))
                    } else {
                        (&msgs[l.from as usize], net.slot_of(Some(l.from as usize)))
                    };
                    let d = ((me[0] - sender_now.raw[0]).powi(2)
                        + (me[1] - sender_now.raw[1]).powi(2))
                    .sqrt();
                    let due = net.latest(slot, slots, d, t).filter(|f| {
                        // Read each frame once: the first sample at which it
                        // (or a newer one) has arrived.
                        let at = frames.binary_search_by_key(&key(l.from), |e| e.0);
                        let unread = at.map_or(0, |p| frames[p].1) <= f.index;
                        if unread {
                            match at {
                                Ok(p) => frames[p].1 = f.index + 1,
                                Err(p) => frames.insert(p, (key(l.from), f.index + 1)),
                            }
                        }
                        unread
                    });
                    if let Some(a) = due {
                        stats.sent += 1;
                        let a0 = a.start + d / net.sound_speed;
                        let a1 = a0 + net.airtime();
                        let lost = if d > net.max_range {
                            ns.out_of_range += 1;
                            true
                        } else if net.sending(my_slot, slots, a0, a1) {
                            ns.lost_sending += 1;
                            true
                        } else {
                            let snr = budget.snr_db(d);
                            ns.snr_sum += snr;
                            ns.min_snr_db = if ns.snr_count == 0 {
                                snr
                            } else {
                                ns.min_snr_db.min(snr)
                            };
                            ns.snr_count += 1;
                            let fer = budget.frame_error_at_snr(snr, bytes);
                            let lost = rng.random::<f64>() < fer;
                            if lost {
                                ns.lost_snr += 1;
                            }
                            lost
                        };
                        // The broadcast the frame carries: the sender's
                        // last sample at or before its start.
                        let m = ((a.start / h + 1e-9).floor() as u64).min(k);
                        let packet = Packet {
                            route: Route {
                                from: l.from,
                                to: i,
                                range: d,
                                sample: k,
                            },
                            sent: m,
                        };
                        let dropped = !lost
                            && channel
                                .stages
                                .iter()
                                .zip(memory.iter_mut())
                                .any(|(s, mem)| s.drops(&packet, mem.as_mut(), rng));
                        if dropped {
                            ns.lost_stages += 1;
                        }
                        if lost || dropped {
                            stats.lost += 1;
                        } else {
                            stats.delivered += 1;
                            let m = if k - m >= len as u64 {
                                stats.delay_clamped += 1;
                                k + 1 - len as u64
                            } else {
                                m
                            };
                            if held.is_none_or(|c| c.stamp < m as i64) {
                                let at = (m as usize) % len;
                                let mut msg = if l.from == LEADER {
                                    leader_ring[at]
                                } else {
                                    ring[at][l.from as usize]
                                };
                                let Message { pos, vel, raw, .. } = &mut msg;
                                let mut reading = Reading {
                                    pos,
                                    vel,
                                    planar: raw,
                                };
                                for (s, mem) in channel.stages.iter().zip(memory.iter_mut()) {
                                    s.perturb(&packet, mem.as_mut(), &mut reading, rng);
                                }
                                copy = Some(LinkCopy {
                                    from: l.from,
                                    weight: l.weight,
                                    msg,
                                    stamp: m as i64,
                                    sign_pending: m == k,
                                });
                            }
                        }
                    }
                }
                if let Some(mut c) = copy {
                    c.weight = l.weight;
                    // Ages are the network's: the plan's leader has none.
                    if !(l.from == LEADER && net.leader == LeaderLink::Plan) {
                        let age = (k as i64 - c.stamp) as f64 * h;
                        stats.age_sum += age;
                        stats.age_count += 1;
                        stats.max_age_s = stats.max_age_s.max(age);
                    }
                    next.push(c);
                }
            });
            std::mem::swap(links, next);
        });
    }

    /// The network-wide figures at the last sample delivered: frames put on
    /// the water, utilisation, energy, slot and cycle.
    pub(super) fn network_totals(&self, net: &Network, out: &mut NetworkStats) {
        let n = self.ring.first().map_or(0, Vec::len);
        let slots = net.slots(n);
        let t = self.last_k as f64 * self.h;
        // Frames of slot s started by t: floor((t − s·slot)/cycle) + 1.
        let cycle = net.cycle(n);
        let transmitted: u64 = (0..slots)
            .map(|s| {
                let x = (t - s as f64 * net.slot()) / cycle;
                if x < 0.0 {
                    0
                } else {
                    x.floor() as u64 + 1
                }
            })
            .sum();
        out.transmitted = transmitted;
        out.slot_s = net.slot();
        out.cycle_s = cycle;
        out.utilisation = if t > 0.0 {
            (transmitted as f64 * net.airtime() / t).min(1.0)
        } else {
            0.0
        };
        out.energy_j = transmitted as f64 * net.airtime() * net.modem.acoustic_power();
        out.mean_snr_db = if out.snr_count > 0 {
            out.snr_sum / out.snr_count as f64
        } else {
            f64::NAN
        };
    }
}
