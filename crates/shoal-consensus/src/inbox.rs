//! What a follower has *received*: the only input of every law.
//!
//! A law never reads another agent's true state. It sees, for follower `i`,
//! its own (exact) state and, for each link of its [`Topology`], the last
//! message heard from that neighbour ([`Heard`]): position, velocity and —
//! for laws S and C — the sign term `s_j` the neighbour broadcast. The
//! engine fills the inbox from the channel, so messages may be stale, lost
//! or noisy; [`SnapshotInbox`] is the lossless, delay-free case.
//!
//! Positions and velocities in an inbox are *formation-shifted*
//! (`ξ_i = η_i − d_i`, the paper's eq. 14): consensus on `ξ` puts follower `i` at
//! `η_0 + d_i`. `raw` carries the unshifted planar position for range-based
//! rules (law C's weights).
//!
//! For `P = 3` the third coordinate is either the heading ψ (3-DOF
//! vessels), every difference of which is wrapped to `(−π, π]`, or the
//! depth z (positive down, m: point masses and torpedo AUVs in 3-D), which
//! is not ([`Third`], [`rel`]). The inbox says which ([`Inbox::third`]).

use crate::topology::{Link, Topology, LEADER};

/// One received message, as follower `i` holds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heard<const P: usize> {
    /// Sender: a 0-based follower index, or [`LEADER`].
    pub from: u32,
    /// Link weight (`a_ij`, `b_ij` or `b⁰_ij`).
    pub weight: f64,
    /// Sender's formation-shifted position `ξ_j`.
    pub pos: [f64; P],
    /// Sender's formation-shifted velocity `ξ̇_j`.
    pub vel: [f64; P],
    /// Sender's sign term `s_j` as last heard (0 for the leader, eq. 33).
    pub sign: [f64; P],
    /// Sender's unshifted planar position (for ranges).
    pub raw: [f64; 2],
}

/// What the third of `P = 3` coordinates is (`P = 2` has none; the
/// distinction is then unused).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Third {
    /// The heading ψ (rad): an angle, differences wrapped to `(−π, π]`
    /// (`x, y, ψ`: 3-DOF vessels).
    #[default]
    Heading,
    /// The depth z (m, positive down): a length, never wrapped (`x, y, z`:
    /// point masses and torpedo AUVs in 3-D, NED).
    Depth,
}

/// A follower's view of the world: its own broadcast and the messages it
/// holds (two required methods).
pub trait Inbox<const P: usize>: Sync {
    /// What the third coordinate is when `P = 3` (the heading unless the
    /// inbox says otherwise).
    #[inline]
    fn third(&self) -> Third {
        Third::Heading
    }
    /// Every follower's own broadcast this sample (what it knows of itself).
    fn own_msgs(&self) -> &[Message<P>];
    /// Calls `f` for every message follower `i` holds (leader first if linked).
    fn for_each_heard<F: FnMut(&Heard<P>)>(&self, i: usize, f: F);
    /// Number of followers.
    fn n(&self) -> usize {
        self.own_msgs().len()
    }
    /// Own formation-shifted position and velocity `(ξ_i, ξ̇_i)`.
    #[inline]
    fn own(&self, i: usize) -> ([f64; P], [f64; P]) {
        let m = &self.own_msgs()[i];
        (m.pos, m.vel)
    }
    /// Own unshifted planar position.
    #[inline]
    fn own_raw(&self, i: usize) -> [f64; 2] {
        self.own_msgs()[i].raw
    }
    /// Own sign term `s_i` as broadcast this sample (laws S, C).
    #[inline]
    fn own_sign(&self, i: usize) -> [f64; P] {
        self.own_msgs()[i].sign
    }
}

/// `a − b`, with the heading component (index 2 when `P = 3` and the third
/// coordinate is [`Third::Heading`]) wrapped to `(−π, π]`.
#[inline]
pub fn rel<const P: usize>(a: &[f64; P], b: &[f64; P], third: Third) -> [f64; P] {
    let mut d: [f64; P] = std::array::from_fn(|k| a[k] - b[k]);
    if P == 3 && third == Third::Heading {
        d[2] = wrap_angle(d[2]);
    }
    d
}

/// Wraps an angle to `(−π, π]`.
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > -PI && a <= PI {
        return a;
    }
    let w = a - TAU * ((a + PI) / TAU).floor();
    if w <= -PI {
        w + TAU
    } else {
        w
    }
}

/// What an agent broadcasts at a sample: its formation-shifted state, its
/// sign term (laws S, C) and its unshifted planar position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Message<const P: usize> {
    /// Formation-shifted position `ξ_j`.
    pub pos: [f64; P],
    /// Formation-shifted velocity `ξ̇_j`.
    pub vel: [f64; P],
    /// Sign term `s_j` (0 for the leader and for laws without one).
    pub sign: [f64; P],
    /// Unshifted planar position.
    pub raw: [f64; 2],
}

impl<const P: usize> Default for Message<P> {
    fn default() -> Self {
        Self {
            pos: [0.0; P],
            vel: [0.0; P],
            sign: [0.0; P],
            raw: [0.0; 2],
        }
    }
}

impl<const P: usize> Message<P> {
    /// The message as heard over a link.
    #[inline]
    pub fn heard(&self, from: u32, weight: f64) -> Heard<P> {
        Heard {
            from,
            weight,
            pos: self.pos,
            vel: self.vel,
            sign: self.sign,
            raw: self.raw,
        }
    }
}

/// The lossless, delay-free inbox: every follower hears every neighbour's
/// current broadcast. Reads a broadcast snapshot (what each agent sent
/// this sample), never the plant.
#[derive(Debug, Clone, Copy)]
pub struct SnapshotInbox<'a, T: Topology, const P: usize> {
    /// Who hears whom.
    pub topology: &'a T,
    /// This sample's broadcasts, one per follower.
    pub msgs: &'a [Message<P>],
    /// The leader's broadcast (its sign term is 0).
    pub leader: Message<P>,
    /// What the third coordinate is (`P = 3`).
    pub third: Third,
}

impl<T: Topology, const P: usize> Inbox<P> for SnapshotInbox<'_, T, P> {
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
        self.topology.for_each_link(i, |l: Link| {
            let m = if l.from == LEADER {
                &self.leader
            } else {
                &self.msgs[l.from as usize]
            };
            f(&m.heard(l.from, l.weight));
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn heading_differences_take_the_short_way() {
        let a = [0.0, 0.0, PI - 0.1];
        let b = [0.0, 0.0, -PI + 0.1];
        let d = rel(&a, &b, Third::Heading);
        assert!((d[2] + 0.2).abs() < 1e-12, "{d:?}");
        let d = rel(&b, &a, Third::Heading);
        assert!((d[2] - 0.2).abs() < 1e-12, "{d:?}");
        // P = 2: no wrapping, the second coordinate is a position.
        assert_eq!(rel(&[10.0, 7.0], &[0.0, 0.0], Third::Heading), [10.0, 7.0]);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(7.0 * PI) - PI).abs() < 1e-12);
    }
}
