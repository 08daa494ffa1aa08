//! The acoustic channel between agents (docs/theory.md §5): a [`Channel`]
//! is a list of composable [`Stage`]s ([`stages`]: latency, propagation
//! delay `d/c`, Bernoulli loss, Gilbert–Elliott burst loss, Gaussian
//! measurement noise; a TDMA schedule or range-dependent loss is one more
//! implementation), each of which may keep state per link. A perfect
//! channel has no stage, and the engine then bypasses this module and reads
//! the broadcast snapshot directly. [`ChannelConfig`] is the plain settings
//! of the built-in stages, as scenario files give them.
//!
//! Model, per directed link `j → i` and control sample `k` (period `h`):
//! * the packet that arrives at sample `k` is the one `j` sent at sample
//!   `m = k − ⌈(latency + d_ij/c)/h⌉` (distance at sample `k`; a run starts
//!   with empty inboxes, so with a delay nothing is heard before the first
//!   packets land);
//! * it is lost with probability `loss`, independently (the receiver's own
//!   seeded PCG stream, so results do not depend on thread count);
//! * if delivered and newer than the copy held, it replaces it, with noise
//!   `N(0, σ_pos²)` on the planar position (and the range derived from it)
//!   and `N(0, σ_vel²)` on the planar velocity; otherwise the receiver keeps
//!   its last copy, whose age grows;
//! * a link the receiver has never heard from is absent from its inbox.
//!
//! The sign terms `s_j` of laws S and C travel in the same packet: the
//! packet sent at sample `m` carries `s_j(m)`, computed by `j` from what it
//! had received at `m`.
//!
//! Delays longer than the history ring (sized at start from the largest
//! link length expected) are clamped to it and counted.

mod frames;
pub mod link_budget;
pub mod modems;
pub mod network;
pub mod stages;

use network::{Network, Prediction};
use rand_pcg::Pcg64;
use shoal_consensus::{Heard, Inbox, Link, Message, Third, Topology, LEADER};
use stages::{
    ChannelError, Erased, Latency, Loss, Memory, Packet, PositionNoise, Propagation, Reading,
    Route, Stage, VelocityNoise,
};
use std::sync::Arc;

/// The channel: its stages, in the order they act, and the acoustic
/// network its frames take, if any (without one, a packet per link per
/// sample: `access = "ideal"`).
#[derive(Debug, Clone, Default)]
pub struct Channel {
    stages: Vec<Arc<dyn Erased>>,
    network: Option<Network>,
}

impl Channel {
    /// No effect at all.
    pub fn perfect() -> Self {
        Self::default()
    }

    /// This channel with `stage` acting after the others.
    pub fn then(mut self, stage: impl Stage + 'static) -> Self {
        self.stages.push(Arc::new(stage));
        self
    }

    /// This channel with `other`'s stages acting after its own.
    pub fn and(mut self, other: Channel) -> Self {
        self.stages.extend(other.stages);
        self
    }

    /// This channel with its packets carried as frames over `network`
    /// (`network.rs`); its stages' drops and perturbations then act on the
    /// frames the network delivers, their delays not at all (the network
    /// has its own).
    pub fn with_network(mut self, network: Network) -> Self {
        self.network = Some(network);
        self
    }

    /// The network, if packets travel as frames.
    pub fn network(&self) -> Option<&Network> {
        self.network.as_ref()
    }

    /// How many stages act.
    pub fn len(&self) -> usize {
        self.stages.len()
    }

    /// Whether no stage acts.
    pub fn is_empty(&self) -> bool {
        self.stages.is_empty()
    }

    /// Whether no stage acts and there is no network (a perfect channel).
    pub fn is_perfect(&self) -> bool {
        self.stages.is_empty() && self.network.is_none()
    }

    /// Checks every stage's settings; the first stage that refuses its
    /// settings is named by its position.
    pub fn validate(&self) -> Result<(), ChannelError> {
        if let Some(n) = &self.network {
            n.validate().map_err(|error| ChannelError {
                index: self.stages.len(),
                stage: "Network".into(),
                error,
            })?;
        }
        for (index, s) in self.stages.iter().enumerate() {
            s.validate().map_err(|error| ChannelError {
                index,
                stage: s.name(),
                error,
            })?;
        }
        Ok(())
    }

    /// The delay of a packet over `route`: the stages' delays summed (s).
    fn delay(&self, route: &Route) -> f64 {
        self.stages.iter().fold(0.0, |acc, s| acc + s.delay(route))
    }
}

impl From<ChannelConfig> for Channel {
    /// The built-in stages that are on, in the order latency, propagation,
    /// loss, position noise, velocity noise (so that random draws happen in
    /// one fixed order).
    fn from(c: ChannelConfig) -> Self {
        let mut ch = Channel::perfect();
        if c.latency != 0.0 {
            ch = ch.then(Latency(c.latency));
        }
        if c.propagation {
            ch = ch.then(Propagation {
                sound_speed: c.sound_speed,
            });
        }
        if c.loss != 0.0 {
            ch = ch.then(Loss(c.loss));
        }
        if c.noise_pos != 0.0 {
            ch = ch.then(PositionNoise(c.noise_pos));
        }
        if c.noise_vel != 0.0 {
            ch = ch.then(VelocityNoise(c.noise_vel));
        }
        ch
    }
}

/// Settings of the built-in stages, as scenario files give them;
/// everything off by default. Turn into a [`Channel`] with `into()`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelConfig {
    /// Packet-loss probability per packet, in `[0, 1)`.
    pub loss: f64,
    /// Fixed latency added to every packet (s).
    pub latency: f64,
    /// Whether the propagation delay `d/c` applies.
    pub propagation: bool,
    /// Speed of sound `c` (m/s); [`stages::SOUND_SPEED`] by default.
    pub sound_speed: f64,
    /// Standard deviation of position measurement noise (m).
    pub noise_pos: f64,
    /// Standard deviation of velocity measurement noise (m/s).
    pub noise_vel: f64,
}

impl Default for ChannelConfig {
    fn default() -> Self {
        Self {
            loss: 0.0,
            latency: 0.0,
            propagation: false,
            sound_speed: stages::SOUND_SPEED,
            noise_pos: 0.0,
            noise_vel: 0.0,
        }
    }
}

/// Packet counters.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PacketStats {
    /// Packets due (one per link per sample once a packet could have landed).
    pub sent: u64,
    /// Packets delivered.
    pub delivered: u64,
    /// Packets lost.
    pub lost: u64,
    /// Mean age of the neighbour data used by the laws (s).
    pub mean_age_s: f64,
    /// Largest age used (s).
    pub max_age_s: f64,
    /// Packets whose delay exceeded the history ring and was clamped.
    pub delay_clamped: u64,
    /// The network's figures, when packets travel as frames.
    pub network: Option<NetworkStats>,
    age_sum: f64,
    age_count: u64,
}

/// What the acoustic network did (frames on graph links unless said).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NetworkStats {
    /// Frames put on the water by all senders (s).
    pub transmitted: u64,
    /// Frames due at a receiver beyond the maximum range.
    pub out_of_range: u64,
    /// Frames lost to the link budget (SNR → frame error).
    pub lost_snr: u64,
    /// Frames lost to another frame overlapping at the receiver.
    pub lost_collision: u64,
    /// Frames lost because the receiver was sending (half-duplex).
    pub lost_sending: u64,
    /// Frames lost to the channel's stages after the network let them by.
    pub lost_stages: u64,
    /// Mean SNR of the frames within range (dB).
    pub mean_snr_db: f64,
    /// Lowest SNR of a frame within range (dB).
    pub min_snr_db: f64,
    /// Slot length (s).
    pub slot_s: f64,
    /// TDMA cycle (s).
    pub cycle_s: f64,
    /// Fraction of the time some frame is on the water.
    pub utilisation: f64,
    /// Acoustic energy radiated by all senders (J).
    pub energy_j: f64,
    snr_sum: f64,
    snr_count: u64,
}

impl NetworkStats {
    fn merge(&mut self, o: &NetworkStats) {
        self.out_of_range += o.out_of_range;
        self.lost_snr += o.lost_snr;
        self.lost_collision += o.lost_collision;
        self.lost_sending += o.lost_sending;
        self.lost_stages += o.lost_stages;
        self.snr_sum += o.snr_sum;
        self.min_snr_db = if self.snr_count == 0 {
            o.min_snr_db
        } else if o.snr_count == 0 {
            self.min_snr_db
        } else {
            self.min_snr_db.min(o.min_snr_db)
        };
        self.snr_count += o.snr_count;
    }
}

impl PacketStats {
    fn merge(&mut self, o: &PacketStats) {
        self.sent += o.sent;
        self.delivered += o.delivered;
        self.lost += o.lost;
        self.delay_clamped += o.delay_clamped;
        self.age_sum += o.age_sum;
        self.age_count += o.age_count;
        self.max_age_s = self.max_age_s.max(o.max_age_s);
        if let Some(n) = &o.network {
            self.network.get_or_insert_with(Default::default).merge(n);
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct LinkCopy<const P: usize> {
    from: u32,
    weight: f64,
    msg: Message<P>,
    stamp: i64,
    sign_pending: bool,
}

impl<const P: usize> LinkCopy<P> {
    /// The copy as the receiver uses it at sample `k`: held, or propagated
    /// with its velocity over its age.
    #[inline]
    fn shown(&self, k: u64, h: f64, prediction: Prediction) -> Heard<P> {
        let mut heard = self.msg.heard(self.from, self.weight);
        if prediction == Prediction::ConstantVelocity {
            let age = (k as i64 - self.stamp) as f64 * h;
            for c in 0..P {
                heard.pos[c] += heard.vel[c] * age;
            }
            for c in 0..2 {
                heard.raw[c] += heard.vel[c] * age;
            }
        }
        heard
    }
}

/// One receiver's held copies, its stages' link states, RNG and counters.
#[derive(Debug, Clone)]
pub(crate) struct Receiver<const P: usize> {
    links: Vec<LinkCopy<P>>,
    next: Vec<LinkCopy<P>>,
    /// Per stage: its link states at this receiver (`None`: stateless).
    memory: Vec<Option<Box<dyn Memory>>>,
    rng: Pcg64,
    stats: PacketStats,
    /// With a network: per sender heard (by key, sorted), the index of the
    /// next frame not yet read.
    frames: Vec<(i64, u64)>,
}

/// Per-run channel state: a ring of past broadcasts and every receiver.
#[derive(Debug, Clone)]
pub(crate) struct ChannelState<const P: usize> {
    channel: Channel,
    h: f64,
    ring: Vec<Vec<Message<P>>>,
    leader_ring: Vec<Message<P>>,
    pub(crate) receivers: Vec<Receiver<P>>,
    /// The last sample delivered (what copies' ages and predictions are
    /// taken at).
    last_k: u64,
}

fn key(from: u32) -> i64 {
    if from == LEADER {
        -1
    } else {
        from as i64
    }
}

impl<const P: usize> ChannelState<P> {
    /// `max_range`: the longest link distance expected (m), which sizes the
    /// history ring.
    pub(crate) fn new(channel: Channel, n: usize, h: f64, max_range: f64, seed: u64) -> Self {
        let max_delay = channel.delay(&Route {
            from: 0,
            to: 0,
            range: max_range,
            sample: 0,
        });
        // With a network, a frame carries its sender's broadcast of the
        // last sample before it starts and is read at the first sample
        // after it arrives: at most T_f + R_max/c later, plus two samples.
        let max_delay = channel.network.as_ref().map_or(max_delay, |n| {
            max_delay.max(n.airtime() + n.max_range / n.sound_speed + h)
        });
        let len = ((max_delay / h).ceil() as usize + 1).clamp(1, 256);
        let state = (seed as u128) << 64 | 0x5851_f42d_4c95_7f2d;
        let receivers = (0..n)
            .map(|i| Receiver {
                links: Vec::new(),
                next: Vec::new(),
                memory: channel.stages.iter().map(|s| s.memory()).collect(),
                rng: Pcg64::new(state, 2 * i as u128 + 1),
                stats: PacketStats::default(),
                frames: Vec::new(),
            })
            .collect();
        Self {
            channel,
            h,
            ring: vec![vec![Message::default(); n]; len],
            leader_ring: vec![Message::default(); len],
            receivers,
            last_k: 0,
        }
    }

    /// The prediction receivers apply (none without a network).
    fn prediction(&self) -> Prediction {
        self.channel
            .network
            .as_ref()
            .map_or(Prediction::None, |n| n.prediction)
    }

    /// The inbox the laws read at the last sample delivered.
    pub(crate) fn inbox<'a>(&'a self, msgs: &'a [Message<P>], third: Third) -> ChannelInbox<'a, P> {
        ChannelInbox {
            receivers: &self.receivers,
            msgs,
            third,
            k: self.last_k,
            h: self.h,
            prediction: self.prediction(),
        }
    }

    /// Stores sample `k`'s broadcasts (signs filled in later).
    pub(crate) fn store(&mut self, k: u64, msgs: &[Message<P>], leader: Message<P>) {
        let slot = (k as usize) % self.ring.len();
        self.ring[slot].copy_from_slice(msgs);
        self.leader_ring[slot] = leader;
    }

    /// Stores sample `k`'s sign terms and hands them to the links that
    /// received a sample-`k` packet this sample.
    pub(crate) fn store_signs(&mut self, k: u64, msgs: &[Message<P>], parallel: bool) {
        let slot = (k as usize) % self.ring.len();
        for (r, m) in self.ring[slot].iter_mut().zip(msgs) {
            r.sign = m.sign;
        }
        let ring = &self.ring[slot];
        crate::parallel::each_mut(&mut self.receivers, parallel, |_, rx| {
            for l in rx.links.iter_mut().filter(|l| l.sign_pending) {
                l.msg.sign = if l.from == LEADER {
                    [0.0; P]
                } else {
                    ring[l.from as usize].sign
                };
                l.sign_pending = false;
            }
        });
    }

    /// Delivers sample `k`'s packets over `topology`.
    pub(crate) fn deliver<T: Topology>(
        &mut self,
        k: u64,
        topology: &T,
        msgs: &[Message<P>],
        leader: &Message<P>,
        parallel: bool,
    ) {
        self.last_k = k;
        if self.channel.network.is_some() {
            return self.deliver_frames(k, topology, msgs, leader, parallel);
        }
        let channel = &self.channel;
        let h = self.h;
        let len = self.ring.len();
        let ring = &self.ring;
        let leader_ring = &self.leader_ring;
        crate::parallel::each_mut(&mut self.receivers, parallel, |i, rx| {
            let Receiver {
                links,
                next,
                memory,
                rng,
                stats,
                ..
            } = rx;
            next.clear();
            let mut old = 0usize;
            let me = msgs[i].raw;
            topology.for_each_link(i, |l: Link| {
                while old < links.len() && key(links[old].from) < key(l.from) {
                    old += 1;
                }
                let held = (old < links.len() && links[old].from == l.from).then(|| links[old]);
                let sender_now = if l.from == LEADER {
                    leader
                } else {
                    &msgs[l.from as usize]
                };
                let d = ((me[0] - sender_now.raw[0]).powi(2) + (me[1] - sender_now.raw[1]).powi(2))
                    .sqrt();
                let route = Route {
                    from: l.from,
                    to: i,
                    range: d,
                    sample: k,
                };
                let delay = channel.delay(&route);
                let mut lag = (delay / h - 1e-9).ceil().max(0.0) as usize;
                if lag >= len {
                    lag = len - 1;
                    stats.delay_clamped += 1;
                }
                let mut copy = held;
                if (k as usize) >= lag {
                    let m = k as i64 - lag as i64;
                    stats.sent += 1;
                    let packet = Packet {
                        route,
                        sent: m as u64,
                    };
                    let lost = channel
                        .stages
                        .iter()
                        .zip(memory.iter_mut())
                        .any(|(s, m)| s.drops(&packet, m.as_mut(), rng));
                    if lost {
                        stats.lost += 1;
                    } else {
                        stats.delivered += 1;
                        if held.is_none_or(|c| c.stamp < m) {
                            let slot = (m as usize) % len;
                            let mut msg = if l.from == LEADER {
                                leader_ring[slot]
                            } else {
                                ring[slot][l.from as usize]
                            };
                            let Message { pos, vel, raw, .. } = &mut msg;
                            let mut reading = Reading {
                                pos,
                                vel,
                                planar: raw,
                            };
                            for (s, m) in channel.stages.iter().zip(memory.iter_mut()) {
                                s.perturb(&packet, m.as_mut(), &mut reading, rng);
                            }
                            copy = Some(LinkCopy {
                                from: l.from,
                                weight: l.weight,
                                msg,
                                stamp: m,
                                sign_pending: lag == 0,
                            });
                        }
                    }
                }
                if let Some(mut c) = copy {
                    c.weight = l.weight;
                    let age = (k as i64 - c.stamp) as f64 * h;
                    stats.age_sum += age;
                    stats.age_count += 1;
                    stats.max_age_s = stats.max_age_s.max(age);
                    next.push(c);
                }
            });
            std::mem::swap(links, next);
        });
    }

    /// Receiver `i`'s held copies after the delivery of sample `k`, each
    /// with its age then (s).
    pub(crate) fn for_each_held(&self, i: usize, k: u64, mut f: impl FnMut(&Heard<P>, f64)) {
        let prediction = self.prediction();
        for l in &self.receivers[i].links {
            f(
                &l.shown(k, self.h, prediction),
                (k as i64 - l.stamp) as f64 * self.h,
            );
        }
    }

    /// All receivers' counters combined.
    pub(crate) fn stats(&self) -> PacketStats {
        let mut s = PacketStats::default();
        for r in &self.receivers {
            s.merge(&r.stats);
        }
        s.mean_age_s = if s.age_count > 0 {
            s.age_sum / s.age_count as f64
        } else {
            0.0
        };
        if let Some(net) = &self.channel.network {
            let n = s.network.get_or_insert_with(Default::default);
            self.network_totals(net, n);
        }
        s
    }
}

/// The inbox seen through the channel ([`ChannelState::inbox`]).
pub(crate) struct ChannelInbox<'a, const P: usize> {
    receivers: &'a [Receiver<P>],
    msgs: &'a [Message<P>],
    third: Third,
    k: u64,
    h: f64,
    prediction: Prediction,
}

impl<const P: usize> Inbox<P> for ChannelInbox<'_, P> {
    #[inline]
    fn third(&self) -> Third {
        self.third
    }
    #[inline]
    fn own_msgs(&self) -> &[Message<P>] {
        self.msgs
    }
    #[inline]
    fn for_each_heard<F: FnMut(&Heard<P>)>(&self, i: usize, mut f: F) {
        if self.prediction == Prediction::None {
            for l in &self.receivers[i].links {
                f(&l.msg.heard(l.from, l.weight));
            }
        } else {
            for l in &self.receivers[i].links {
                f(&l.shown(self.k, self.h, self.prediction));
            }
        }
    }
}
