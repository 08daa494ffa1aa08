//! The channel's effects as composable stages (docs/theory.md §5).
//!
//! A [`Stage`] acts on each packet of a link `j → i` at three points, each
//! with a no-op default, so a stage implements only what it does:
//! * [`Stage::delay`] — seconds added to the packet's travel (latency,
//!   propagation `d/c`, a TDMA slot wait);
//! * [`Stage::drops`] — whether a packet that is due is lost (Bernoulli
//!   loss, Gilbert–Elliott bursts, range-dependent loss, a TDMA schedule);
//! * [`Stage::perturb`] — what a delivered packet's reading looks like at
//!   the receiver (measurement noise).
//!
//! **Per-link state.** A stage may remember something per directed link
//! (its [`Stage::Link`]: the Gilbert–Elliott chain's state, a link's last
//! delivery time); stateless stages say `type Link = ();` and cost nothing
//! for it. The channel keeps one `Link` value per stage, receiver and
//! sender, created with `Default` when the link carries its first due
//! packet, and hands it to [`Stage::drops`] and [`Stage::perturb`] of that
//! link's packets. It lives as long as the run (a link that leaves a
//! radius neighbourhood keeps its state for when it comes back); the
//! memory it takes is bounded by the number of distinct senders each
//! receiver ever hears, and is allocated when a link is first seen.
//!
//! The channel asks every stage in the order they were added: the delays
//! are summed (from 0), a packet is lost if any stage drops it (stages stop
//! being asked at the first that does, so a stateful stage sees only the
//! packets that the stages before it let through: put a burst model first
//! if its chain must advance on every packet), and the perturbations apply
//! in order. Random draws come from the receiver's own seeded stream, so a
//! run does not depend on the thread count; a stage must draw the same
//! number of values whatever the thread count (it sees only its packet and
//! its link's state).
//!
//! **Errors.** [`Stage::validate`] names the setting at fault by the key a
//! scenario file gives it (`loss`, `p_gb`) in a [`StageError`]; the
//! channel adds the stage's position ([`ChannelError`]) and the runner the
//! table it came from.

use rand::Rng;
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;
use std::any::Any;
use std::fmt::Debug;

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

/// A stage setting out of range: the key a scenario file gives it and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {why}")]
pub struct StageError {
    /// The setting, by its key in the stage's table (`loss`, `p_gb`).
    pub field: &'static str,
    /// What is wrong with it.
    pub why: String,
}

impl StageError {
    /// An error of `field`.
    pub fn new(field: &'static str, why: impl Into<String>) -> Self {
        Self {
            field,
            why: why.into(),
        }
    }
}

/// A stage of a [`Channel`](super::Channel) that refused its settings.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("channel stage {index} ({stage}): {error}")]
pub struct ChannelError {
    /// The stage's 0-based position in the channel.
    pub index: usize,
    /// The stage's type, for messages (`Loss`).
    pub stage: String,
    /// What the stage said.
    pub error: StageError,
}

/// One effect of the acoustic channel on a packet.
pub trait Stage: Send + Sync + Debug {
    /// What the stage remembers per directed link (`()` for nothing).
    type Link: Default + Clone + Send + Sync + Debug + 'static;
    /// Seconds this stage adds to the packet's travel (default none). It
    /// has no link state: the channel also asks it, before the run, for
    /// the longest delay to size its history.
    fn delay(&self, _route: &Route) -> f64 {
        0.0
    }
    /// Whether the due packet is lost here (default never).
    fn drops(&self, _packet: &Packet, _link: &mut Self::Link, _rng: &mut StageRng) -> bool {
        false
    }
    /// Changes a delivered packet's reading (default nothing).
    fn perturb(
        &self,
        _packet: &Packet,
        _link: &mut Self::Link,
        _reading: &mut Reading<'_>,
        _rng: &mut StageRng,
    ) {
    }
    /// The setting that is out of range and why, if one is (default: none
    /// ever is).
    fn validate(&self) -> Result<(), StageError> {
        Ok(())
    }
}

// ---- the channel's view of a stage: its state erased -------------------

/// One receiver's link states for one stage, keyed by sender.
pub(crate) trait Memory: Send + Sync + Debug {
    fn as_any(&mut self) -> &mut dyn Any;
    fn clone_box(&self) -> Box<dyn Memory>;
}

/// The link states of a stateful stage at one receiver, sorted by sender.
#[derive(Debug, Clone, Default)]
struct Links<T> {
    by_sender: Vec<(u32, T)>,
}

impl<T: Default + Clone + Send + Sync + Debug + 'static> Memory for Links<T> {
    fn as_any(&mut self) -> &mut dyn Any {
        self
    }
    fn clone_box(&self) -> Box<dyn Memory> {
        Box::new(self.clone())
    }
}

impl<T: Default> Links<T> {
    /// The state of the link from `from`, created on first use.
    fn get(&mut self, from: u32) -> &mut T {
        let k = match self.by_sender.binary_search_by_key(&from, |(f, _)| *f) {
            Ok(k) => k,
            Err(k) => {
                self.by_sender.insert(k, (from, T::default()));
                k
            }
        };
        &mut self.by_sender[k].1
    }
}

impl Clone for Box<dyn Memory> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// A stage as the channel holds it (`Stage` with its `Link` erased).
pub(crate) trait Erased: Send + Sync + Debug {
    fn delay(&self, route: &Route) -> f64;
    /// A receiver's empty link states (`None` for a stateless stage).
    fn memory(&self) -> Option<Box<dyn Memory>>;
    fn drops(&self, p: &Packet, mem: Option<&mut Box<dyn Memory>>, rng: &mut StageRng) -> bool;
    fn perturb(
        &self,
        p: &Packet,
        mem: Option<&mut Box<dyn Memory>>,
        r: &mut Reading<'_>,
        rng: &mut StageRng,
    );
    fn validate(&self) -> Result<(), StageError>;
    fn name(&self) -> String;
}

/// The link state of `p`'s link in `mem`, or a fresh one for a stateless
/// stage.
fn with_link<S: Stage, R>(
    p: &Packet,
    mem: Option<&mut Box<dyn Memory>>,
    f: impl FnOnce(&mut S::Link) -> R,
) -> R {
    match mem {
        None => f(&mut S::Link::default()),
        Some(m) => {
            let links = m
                .as_any()
                .downcast_mut::<Links<S::Link>>()
                .expect("a stage's memory is the one it made");
            f(links.get(p.route.from))
        }
    }
}

impl<S: Stage> Erased for S {
    #[inline]
    fn delay(&self, route: &Route) -> f64 {
        Stage::delay(self, route)
    }
    fn memory(&self) -> Option<Box<dyn Memory>> {
        (std::mem::size_of::<S::Link>() != 0)
            .then(|| Box::new(Links::<S::Link>::default()) as Box<dyn Memory>)
    }
    #[inline]
    fn drops(&self, p: &Packet, mem: Option<&mut Box<dyn Memory>>, rng: &mut StageRng) -> bool {
        with_link::<S, _>(p, mem, |l| Stage::drops(self, p, l, rng))
    }
    #[inline]
    fn perturb(
        &self,
        p: &Packet,
        mem: Option<&mut Box<dyn Memory>>,
        r: &mut Reading<'_>,
        rng: &mut StageRng,
    ) {
        with_link::<S, _>(p, mem, |l| Stage::perturb(self, p, l, r, rng))
    }
    fn validate(&self) -> Result<(), StageError> {
        Stage::validate(self)
    }
    fn name(&self) -> String {
        let full = std::any::type_name::<S>();
        full.rsplit("::").next().unwrap_or(full).to_string()
    }
}

// ---- the built-in stages ------------------------------------------------

fn finite_nonneg(field: &'static str, v: f64) -> Result<(), StageError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(StageError::new(
            field,
            format!("must be finite and >= 0, got {v}"),
        ))
    }
}

fn probability(field: &'static str, p: f64, upper_open: bool) -> Result<(), StageError> {
    let ok = if upper_open {
        (0.0..1.0).contains(&p)
    } else {
        (0.0..=1.0).contains(&p)
    };
    if ok {
        Ok(())
    } else {
        let range = if upper_open { "[0, 1)" } else { "[0, 1]" };
        Err(StageError::new(field, format!("{p} must be in {range}")))
    }
}

/// A fixed latency added to every packet (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Latency(pub f64);

impl Stage for Latency {
    type Link = ();
    fn delay(&self, _route: &Route) -> f64 {
        self.0
    }
    fn validate(&self) -> Result<(), StageError> {
        finite_nonneg("latency", self.0)
    }
}

/// The speed of sound in sea water (m/s): the textbook round value (it
/// ranges over about 1450–1550 m/s with temperature, salinity and depth),
/// the default of every stage and check that needs one.
pub const SOUND_SPEED: f64 = 1500.0;

/// Acoustic propagation: `d / c` with sound speed `c` (m/s; 1500 m/s in
/// sea water, [`SOUND_SPEED`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Propagation {
    /// Speed of sound `c` (m/s).
    pub sound_speed: f64,
}

impl Default for Propagation {
    fn default() -> Self {
        Self {
            sound_speed: SOUND_SPEED,
        }
    }
}

impl Stage for Propagation {
    type Link = ();
    fn delay(&self, route: &Route) -> f64 {
        route.range / self.sound_speed
    }
    fn validate(&self) -> Result<(), StageError> {
        let c = self.sound_speed;
        if c.is_finite() && c > 0.0 {
            Ok(())
        } else {
            Err(StageError::new(
                "sound_speed",
                format!("must be finite and > 0, got {c}"),
            ))
        }
    }
}

/// Bernoulli loss: each due packet is lost with probability `p`,
/// independently.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Loss(pub f64);

impl Stage for Loss {
    type Link = ();
    fn drops(&self, _packet: &Packet, _link: &mut (), rng: &mut StageRng) -> bool {
        rng.random::<f64>() < self.0
    }
    fn validate(&self) -> Result<(), StageError> {
        probability("loss", self.0, true)
    }
}

/// Gilbert–Elliott burst loss (Gilbert 1960, Elliott 1963; docs/theory.md
/// §5): each link is a two-state Markov chain, *good* or *bad*, that moves
/// once per due packet; a packet is lost with probability `loss_good` in
/// the good state and `loss_bad` in the bad one, drawn before the move.
///
/// With `p = p_gb` (good → bad) and `r = p_bg` (bad → good) per packet,
/// the chain spends `π_B = p / (p + r)` of the packets in the bad state,
/// the mean loss rate is `π_G·loss_good + π_B·loss_bad`, and a bad spell
/// lasts `1/r` packets on average (geometric). A link starts in its
/// stationary distribution (one draw at its first packet), so the loss
/// rate has no start-up transient. With `loss_good = 0` and `loss_bad = 1`
/// (Gilbert's model) every bad spell is a burst of losses.
///
/// Draws per due packet: one for the state at the first packet, then one
/// for the loss and one for the move — the same on any thread count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GilbertElliott {
    /// Probability per packet of moving from good to bad.
    pub p_gb: f64,
    /// Probability per packet of moving from bad to good (> 0: bursts end).
    pub p_bg: f64,
    /// Loss probability in the good state.
    pub loss_good: f64,
    /// Loss probability in the bad state.
    pub loss_bad: f64,
}

impl GilbertElliott {
    /// Gilbert's model: no loss when good, every packet lost when bad.
    pub fn gilbert(p_gb: f64, p_bg: f64) -> Self {
        Self {
            p_gb,
            p_bg,
            loss_good: 0.0,
            loss_bad: 1.0,
        }
    }

    /// The fraction of packets in the bad state, `p_gb / (p_gb + p_bg)`.
    pub fn bad_fraction(&self) -> f64 {
        self.p_gb / (self.p_gb + self.p_bg)
    }

    /// The long-run loss rate.
    pub fn mean_loss(&self) -> f64 {
        let b = self.bad_fraction();
        (1.0 - b) * self.loss_good + b * self.loss_bad
    }

    /// The mean length of a bad spell, in packets: `1 / p_bg`.
    pub fn mean_burst(&self) -> f64 {
        1.0 / self.p_bg
    }
}

/// A link's Gilbert–Elliott chain.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum ChainState {
    /// No packet yet: the first draws the state from the stationary law.
    #[default]
    Unset,
    /// The good state.
    Good,
    /// The bad state.
    Bad,
}

impl Stage for GilbertElliott {
    type Link = ChainState;
    fn drops(&self, _packet: &Packet, link: &mut ChainState, rng: &mut StageRng) -> bool {
        if *link == ChainState::Unset {
            *link = if rng.random::<f64>() < self.bad_fraction() {
                ChainState::Bad
            } else {
                ChainState::Good
            };
        }
        let (loss, leave, other) = match link {
            ChainState::Bad => (self.loss_bad, self.p_bg, ChainState::Good),
            _ => (self.loss_good, self.p_gb, ChainState::Bad),
        };
        let lost = rng.random::<f64>() < loss;
        if rng.random::<f64>() < leave {
            *link = other;
        }
        lost
    }
    fn validate(&self) -> Result<(), StageError> {
        probability("p_gb", self.p_gb, false)?;
        probability("p_bg", self.p_bg, false)?;
        if self.p_bg == 0.0 {
            return Err(StageError::new(
                "p_bg",
                "must be > 0 (with 0 a link that turns bad never recovers)",
            ));
        }
        probability("loss_good", self.loss_good, false)?;
        probability("loss_bad", self.loss_bad, false)?;
        if self.mean_loss() >= 1.0 {
            return Err(StageError::new(
                "loss_bad",
                "every packet would be lost (the mean loss rate is 1)",
            ));
        }
        Ok(())
    }
}

/// Gaussian noise `N(0, σ²)` on the planar position of a reading (and the
/// range derived from it), σ in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionNoise(pub f64);

impl Stage for PositionNoise {
    type Link = ();
    fn perturb(&self, _packet: &Packet, _link: &mut (), r: &mut Reading<'_>, rng: &mut StageRng) {
        for c in 0..2 {
            let e: f64 = rng.sample(StandardNormal);
            r.pos[c] += self.0 * e;
            r.planar[c] += self.0 * e;
        }
    }
    fn validate(&self) -> Result<(), StageError> {
        finite_nonneg("noise_pos", self.0)
    }
}

/// Gaussian noise `N(0, σ²)` on the planar velocity of a reading, σ in m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityNoise(pub f64);

impl Stage for VelocityNoise {
    type Link = ();
    fn perturb(&self, _packet: &Packet, _link: &mut (), r: &mut Reading<'_>, rng: &mut StageRng) {
        for c in 0..2 {
            let e: f64 = rng.sample(StandardNormal);
            r.vel[c] += self.0 * e;
        }
    }
    fn validate(&self) -> Result<(), StageError> {
        finite_nonneg("noise_vel", self.0)
    }
}

#[cfg(test)]
mod tests;
