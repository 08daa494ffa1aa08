//! The channel's effects as composable stages (docs/theory.md §5).
//!
//! A [`Stage`] acts on each packet of a link `j → i` at three points, each
//! with a no-op default, so a stage implements only what it does:
//! * [`Stage::delay`] — seconds added to the packet's travel (latency,
//!   propagation `d/c`, a TDMA slot wait);
//! * [`Stage::drops`] — whether a packet that is due is lost (Bernoulli
//!   loss, range-dependent loss, a TDMA schedule);
//! * [`Stage::perturb`] — what a delivered packet's reading looks like at
//!   the receiver (measurement noise).
//!
//! The channel asks every stage in the order they were added: the delays
//! are summed (from 0), a packet is lost if any stage drops it (stages stop
//! being asked at the first that does), and the perturbations apply in
//! order. Random draws come from the receiver's own seeded stream, so a
//! run does not depend on the thread count; a stage must draw the same
//! number of values whatever the thread count (it sees only its packet).

use rand::Rng;
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;

/// The random stream a stage draws from (one per receiver, seeded).
pub type StageRng = Pcg64;

/// A link at a sample: who sends, who receives, how far apart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Route {
    /// The sender: a 0-based follower index, or `shoal_graph::LEADER`.
    pub from: u32,
    /// The receiver (0-based follower index).
    pub to: usize,
    /// Planar distance between them at this sample (m).
    pub range: f64,
    /// The sample at which the packet would arrive.
    pub sample: u64,
}

/// A packet that is due at the receiver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Packet {
    /// Its link.
    pub route: Route,
    /// The sample at which it was sent.
    pub sent: u64,
}

/// A delivered packet's reading, as the receiver will use it: the sender's
/// pose and velocity (all coordinates; the formation offset already
/// applied) and its planar position for ranges.
#[derive(Debug)]
pub struct Reading<'a> {
    /// Formation-shifted pose `η_j − d_j`.
    pub pos: &'a mut [f64],
    /// Formation-shifted velocity.
    pub vel: &'a mut [f64],
    /// Planar position `(x, y)`, for ranges.
    pub planar: &'a mut [f64; 2],
}

/// One effect of the acoustic channel on a packet.
pub trait Stage: Send + Sync + std::fmt::Debug {
    /// Seconds this stage adds to the packet's travel (default none).
    fn delay(&self, _route: &Route) -> f64 {
        0.0
    }
    /// Whether the due packet is lost here (default never).
    fn drops(&self, _packet: &Packet, _rng: &mut StageRng) -> bool {
        false
    }
    /// Changes a delivered packet's reading (default nothing).
    fn perturb(&self, _packet: &Packet, _reading: &mut Reading<'_>, _rng: &mut StageRng) {}
    /// The setting that is out of range and why, if one is (default: none
    /// ever is), named as in a scenario file (`channel.loss`).
    fn invalid(&self) -> Option<(&'static str, String)> {
        None
    }
}

fn finite_nonneg(what: &'static str, v: f64) -> Option<(&'static str, String)> {
    (!(v.is_finite() && v >= 0.0)).then(|| (what, format!("must be finite and >= 0, got {v}")))
}

/// A fixed latency added to every packet (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Latency(pub f64);

impl Stage for Latency {
    fn delay(&self, _route: &Route) -> f64 {
        self.0
    }
    fn invalid(&self) -> Option<(&'static str, String)> {
        finite_nonneg("channel.latency", self.0)
    }
}

/// Acoustic propagation: `d / c` with sound speed `c` (m/s; 1500 m/s in
/// sea water).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Propagation {
    /// Speed of sound `c` (m/s).
    pub sound_speed: f64,
}

impl Stage for Propagation {
    fn delay(&self, route: &Route) -> f64 {
        route.range / self.sound_speed
    }
    fn invalid(&self) -> Option<(&'static str, String)> {
        let c = self.sound_speed;
        (!(c.is_finite() && c > 0.0)).then(|| {
            (
                "channel.sound_speed",
                format!("must be finite and > 0, got {c}"),
            )
        })
    }
}

/// Bernoulli loss: each due packet is lost with probability `p`,
/// independently.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Loss(pub f64);

impl Stage for Loss {
    fn drops(&self, _packet: &Packet, rng: &mut StageRng) -> bool {
        rng.random::<f64>() < self.0
    }
    fn invalid(&self) -> Option<(&'static str, String)> {
        (!(0.0..1.0).contains(&self.0))
            .then(|| ("channel.loss", format!("{} must be in [0, 1)", self.0)))
    }
}

/// Gaussian noise `N(0, σ²)` on the planar position of a reading (and the
/// range derived from it), σ in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionNoise(pub f64);

impl Stage for PositionNoise {
    fn perturb(&self, _packet: &Packet, r: &mut Reading<'_>, rng: &mut StageRng) {
        for c in 0..2 {
            let e: f64 = rng.sample(StandardNormal);
            r.pos[c] += self.0 * e;
            r.planar[c] += self.0 * e;
        }
    }
    fn invalid(&self) -> Option<(&'static str, String)> {
        finite_nonneg("channel.noise_pos", self.0)
    }
}

/// Gaussian noise `N(0, σ²)` on the planar velocity of a reading, σ in m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityNoise(pub f64);

impl Stage for VelocityNoise {
    fn perturb(&self, _packet: &Packet, r: &mut Reading<'_>, rng: &mut StageRng) {
        for c in 0..2 {
            let e: f64 = rng.sample(StandardNormal);
            r.vel[c] += self.0 * e;
        }
    }
    fn invalid(&self) -> Option<(&'static str, String)> {
        finite_nonneg("channel.noise_vel", self.0)
    }
}
