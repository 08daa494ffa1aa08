//! The acoustic network (docs/theory.md §5, "Network"): frames on a
//! shared, half-duplex medium instead of a packet per link per sample.
//!
//! **Access.** TDMA: one transmitter per slot,
//! `slot = T_f + guard + R_max/c` (airtime, guard time, the longest
//! propagation), the slots in a fixed order (the leader's first when it
//! broadcasts, then followers 1…n), `cycle = slots · slot`. Vehicle `s`'s
//! `n`-th frame starts at `(n·S + s)·slot` (`S` slots per cycle) and
//! carries its broadcast of the last control sample at or before that
//! instant (send time `t_s` = that sample's time).
//!
//! **Arrival.** At receiver `i` the frame occupies
//! `[start + d/c, start + d/c + T_f]`, with `d` the range at the sample
//! when it ends (the range "when the frame arrives", to within one
//! sample); it is read at the first control sample at or after its end.
//! Beyond `R_max` nothing is received; within it the frame is lost with
//! the link budget's frame error at `d` ([`super::link_budget`]), drawn
//! from the receiver's seeded stream; a receiver that was sending during
//! any part of the arrival loses it (half-duplex). TDMA's slot makes both
//! a collision and a loss while sending impossible within `R_max` (each
//! arrival ends before the next slot starts); both are still checked and
//! counted, so that an access scheme without that guarantee reports them.
//!
//! **Prediction.** Between frames a receiver either holds the last one
//! (`none`) or propagates it with its own velocity from `t_s` to now
//! (`constant_velocity`: `ξ_j + ξ̇_j·(t − t_s)`, the planar position
//! likewise; the velocity is held).
//!
//! **The virtual leader.** `plan`: every vehicle holds the mission plan,
//! so the followers linked to the leader know its state at every sample
//! without a frame (the paper's setting: a virtual leader is a reference,
//! not a vehicle); `broadcast`: a leader vehicle or surface ship at the
//! leader's position sends it in the first slot of each cycle, through
//! the same budget.
//!
//! Not here: spatial reuse (STDMA), random access (ALOHA) and
//! event-triggered sending, which need the collision check to see
//! concurrent senders; multipath and Doppler beyond the budget's margin.

use super::modems::Modem;
use super::stages::{StageError, SOUND_SPEED};

/// How vehicles take turns on the medium.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Access {
    /// Time-division: one slot per sender per cycle.
    Tdma {
        /// Guard time added to each slot (s).
        guard: f64,
    },
}

/// What a receiver does with a frame between frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Prediction {
    /// Holds it.
    #[default]
    None,
    /// Propagates its position with its velocity from its send time.
    ConstantVelocity,
}

impl Prediction {
    /// Its name in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Prediction::None => "none",
            Prediction::ConstantVelocity => "constant_velocity",
        }
    }
}

/// How the virtual leader's state reaches the followers linked to it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LeaderLink {
    /// Every vehicle holds the mission plan: no frames needed.
    #[default]
    Plan,
    /// Sent in the first slot of each cycle from the leader's position.
    Broadcast,
}

impl LeaderLink {
    /// Its name in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            LeaderLink::Plan => "plan",
            LeaderLink::Broadcast => "broadcast",
        }
    }
}

/// The network's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Network {
    /// The modem every vehicle carries.
    pub modem: Modem,
    /// The access scheme.
    pub access: Access,
    /// Nothing is received beyond this range (m).
    pub max_range: f64,
    /// Speed of sound `c` (m/s).
    pub sound_speed: f64,
    /// Receiver prediction.
    pub prediction: Prediction,
    /// The virtual leader's link.
    pub leader: LeaderLink,
}

/// A sender's frame: its index (0 for its first) and start time (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Frame {
    /// Index among the sender's frames.
    pub(crate) index: u64,
    /// Start time (s).
    pub(crate) start: f64,
}

impl Network {
    /// TDMA with `modem`, the default range (its rated range · 1.5),
    /// guard (0.1 s) and sound speed; no prediction; the leader by plan.
    pub fn tdma(modem: Modem) -> Self {
        Self {
            modem,
            access: Access::Tdma { guard: 0.1 },
            max_range: 1.5 * modem.rated_range,
            sound_speed: SOUND_SPEED,
            prediction: Prediction::None,
            leader: LeaderLink::Plan,
        }
    }

    /// The first setting out of range, by its key in `[channel]`.
    pub fn validate(&self) -> Result<(), StageError> {
        let b = &self.modem.budget;
        let positive = [
            ("bit_rate", b.bit_rate),
            ("bandwidth", b.bandwidth_hz),
            ("carrier", b.carrier_khz),
            ("spreading", b.spreading),
            ("max_range", self.max_range),
            ("sound_speed", self.sound_speed),
            ("rated_range", self.modem.rated_range),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(StageError::new(field, format!("must be > 0, got {v}")));
            }
        }
        let finite = [
            ("source_level", b.source_level),
            ("margin", b.margin_db),
            ("shipping", b.ambient.shipping),
            ("wind", b.ambient.wind),
        ];
        for (field, v) in finite {
            if !v.is_finite() {
                return Err(StageError::new(field, format!("must be finite, got {v}")));
            }
        }
        if !(0.0..=1.0).contains(&b.ambient.shipping) {
            return Err(StageError::new(
                "shipping",
                format!("must be in [0, 1], got {}", b.ambient.shipping),
            ));
        }
        if b.ambient.wind < 0.0 {
            return Err(StageError::new(
                "wind",
                format!("must be >= 0 (m/s), got {}", b.ambient.wind),
            ));
        }
        if self.modem.frame_bytes == 0 {
            return Err(StageError::new("frame_bytes", "must be at least 1"));
        }
        if !(self.modem.preamble.is_finite() && self.modem.preamble >= 0.0) {
            return Err(StageError::new(
                "preamble",
                format!("must be >= 0 (s), got {}", self.modem.preamble),
            ));
        }
        let Access::Tdma { guard } = self.access;
        if !(guard.is_finite() && guard >= 0.0) {
            return Err(StageError::new(
                "guard",
                format!("must be >= 0 (s), got {guard}"),
            ));
        }
        Ok(())
    }

    /// Airtime of a frame `T_f` (s).
    pub fn airtime(&self) -> f64 {
        self.modem.airtime()
    }

    /// One slot, `T_f + guard + R_max/c` (s).
    pub fn slot(&self) -> f64 {
        let Access::Tdma { guard } = self.access;
        self.airtime() + guard + self.max_range / self.sound_speed
    }

    /// Slots per cycle for `n` followers (one more when the leader
    /// broadcasts).
    pub fn slots(&self, n: usize) -> usize {
        n + usize::from(self.leader == LeaderLink::Broadcast)
    }

    /// The TDMA cycle for `n` followers (s): how often each sender is
    /// heard at best.
    pub fn cycle(&self, n: usize) -> f64 {
        self.slots(n) as f64 * self.slot()
    }

    /// The slot of a sender: the leader's first (when it broadcasts),
    /// then followers by index.
    pub(crate) fn slot_of(&self, follower: Option<usize>) -> usize {
        let offset = usize::from(self.leader == LeaderLink::Broadcast);
        follower.map_or(0, |j| j + offset)
    }

    /// The newest frame of the sender in `slot` (of `slots` per cycle)
    /// whose arrival over range `d` has ended by `t`, if any. A receiver
    /// reads a frame once, the first sample this returns it (or a newer
    /// one): the range may change between samples, so a window of arrival
    /// times would miss or repeat a frame whose end moves across it.
    pub(crate) fn latest(&self, slot: usize, slots: usize, d: f64, t: f64) -> Option<Frame> {
        let cycle = slots as f64 * self.slot();
        let first_end = slot as f64 * self.slot() + self.airtime() + d / self.sound_speed;
        // Frame n ends at first_end + n·cycle.
        let n = ((t - first_end) / cycle).floor();
        (n >= 0.0).then(|| Frame {
            index: n as u64,
            start: (n * slots as f64 + slot as f64) * self.slot(),
        })
    }

    /// Whether the sender in `slot` is on the air at any time in `[a0, a1]`.
    pub(crate) fn sending(&self, slot: usize, slots: usize, a0: f64, a1: f64) -> bool {
        let cycle = slots as f64 * self.slot();
        let first = slot as f64 * self.slot();
        // The last frame starting before a1.
        let n = ((a1 - first) / cycle).ceil() - 1.0;
        n >= 0.0 && first + n * cycle + self.airtime() > a0
    }
}

/// When each follower's frame is read on a [`Network`] (for
/// `shoal_consensus::held`): `n` followers at period `h`, every frame
/// travelling `range` metres; the leader's frames are not in it.
#[derive(Debug, Clone, Copy)]
pub struct Refreshes<'a> {
    /// The network.
    pub network: &'a Network,
    /// Followers.
    pub n: usize,
    /// Control period (s).
    pub h: f64,
    /// Range every frame travels (m).
    pub range: f64,
}

impl shoal_consensus::held::Schedule for Refreshes<'_> {
    fn refreshed(&self, k: u64, out: &mut Vec<(usize, u64)>) {
        let net = self.network;
        let slots = net.slots(self.n);
        let at = |k: u64| k as f64 * self.h;
        for j in 0..self.n {
            let slot = net.slot_of(Some(j));
            let Some(f) = net.latest(slot, slots, self.range, at(k)) else {
                continue;
            };
            let before = k
                .checked_sub(1)
                .and_then(|p| net.latest(slot, slots, self.range, at(p)));
            if before.is_none_or(|b| b.index < f.index) {
                let m = ((f.start / self.h + 1e-9).floor() as u64).min(k);
                out.push((j, m));
            }
        }
    }
}

impl Network {
    /// The oldest content a frame carries when read, in samples at `h`.
    pub fn max_lag(&self, h: f64) -> usize {
        ((self.airtime() + self.max_range / self.sound_speed) / h).ceil() as usize + 1
    }

    /// The worst age of information a receiver holds in range (s): a
    /// cycle, the frame's airtime and travel, and the sample it waits to
    /// be read, plus the sample its content is older than its start.
    pub fn worst_age(&self, n: usize, h: f64) -> f64 {
        self.cycle(n) + self.airtime() + self.max_range / self.sound_speed + 2.0 * h
    }

    /// This network with its slots stretched to `slot` seconds (the guard
    /// takes the difference; `None` below the shortest slot possible).
    pub fn with_slot(&self, slot: f64) -> Option<Network> {
        let guard = slot - self.airtime() - self.max_range / self.sound_speed;
        (guard >= -1e-9 * slot).then(|| Network {
            access: Access::Tdma {
                guard: guard.max(0.0),
            },
            ..*self
        })
    }
}

#[cfg(test)]
mod tests;
