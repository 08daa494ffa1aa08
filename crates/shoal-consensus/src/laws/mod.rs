//! The control laws of docs/theory.md §2, each in its own file with its
//! theorem (`f.rs` … `c.rs`): the law is the unit of extension.
//!
//! A law declares what the engine needs through [`Law`]: its [`name`],
//! its [`Order`] (velocity or acceleration commands), the
//! [`Neighbourhood`] rule that decides whom a follower hears, whether it
//! broadcasts a sign term, and its command — the one method with real work.
//! Its theorem is a [`crate::Theorem`] implemented beside it. Nothing else
//! in the workspace names a law: the engine is generic over `L: Law<P>`,
//! and the runner's one dispatch point builds the concrete law from a
//! scenario file.
//!
//! [`name`]: Law::name
//!
//! Notation: `E ξ_i = Σ_j a_ij (ξ_i − ξ_j)` over the links of follower `i`
//! (leader included, `j = 0`), and likewise `E v_i`. Each law computes a
//! follower's command from its [`Inbox`] only. With a lossless channel and a
//! fixed graph the stacked commands are the dense closed forms (tested):
//!
//! | law | per follower | stacked |
//! |---|---|---|
//! | F (Cao–Ren §III) | `−α Eξ_i − β sgn(Eξ_i)` | `−αMη̃ − β sgn(Mη̃)` |
//! | A (eq. 15) | `−Eξ_i − β sgn(Ev_i)` | `−Mη̃ − β sgn(Mṽ)` |
//! | B (eq. 22) | `−Eξ_i − αEv_i − β sgn(γEξ_i + Ev_i)` | `−Mη̃ − αMṽ − β sgn(M(γη̃ + ṽ))` |
//! | S (eqs. 31–33) | `−Σ b_ij[(ξ_i − ξ_j) + α(v_i − v_j)] − β Σ b_ij (s_i − s_j)` | `−M̂(η̃ + αṽ) − βM̂ sgn(M̂(γη̃ + ṽ))` |
//! | C (eqs. 35–42) | `−α Σ b_ij(d)(ξ_i − ξ_j) − β Σ b_ij(d)(s_i − s_j)` | `−αM̂η̃ − βM̂ sgn(M̂η̃)` |
//!
//! with `s_i = sgn(Σ_k b_ik[γ(ξ_i − ξ_k) + (v_i − v_k)])` for S,
//! `s_i = sgn(Σ_k b_ik(d)(ξ_i − ξ_k))` for C, and `s_0 = 0` (eq. 33). F and C
//! return velocity commands, A, B and S accelerations.
//!
//! Corrections to the paper (docs/theory.md §9): eq. 31's indices and α
//! (item 2); eq. 36's weight rule replaced by [`connectivity_weight`]
//! (item 4).

mod a;
mod b;
mod c;
mod f;
mod s;

pub use a::LawA;
pub use b::LawB;
pub use c::{connectivity_weight, LawC};
pub use f::LawF;
pub use s::LawS;

use crate::inbox::{rel, Heard, Inbox};

/// Whether a law commands velocities or accelerations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Order {
    /// Velocity commands (`u_i = η̇_i` for a single integrator); a
    /// double integrator or vessel tracks them through a velocity loop.
    First,
    /// Acceleration commands (`u_i = η̈_i`).
    Second,
}

/// Which rule decides whom a follower hears (the engine keeps the live
/// state of the rule; see [`crate::topology`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Neighbourhood {
    /// A fixed graph with leader links.
    Fixed,
    /// Everyone within a sensing radius, now (law S).
    Radius,
    /// Law C's never-shrinking edge set with distance-dependent weights.
    Maintained,
}

impl Neighbourhood {
    /// Whether the links change along a run.
    pub fn is_switching(self) -> bool {
        self != Neighbourhood::Fixed
    }
}

/// A distributed control law: what the engine needs to know about it, and
/// the command (the one method with real work).
pub trait Law<const P: usize>: Sync {
    /// Short name used in reports and files (`"B"`).
    fn name(&self) -> &'static str;
    /// Velocity or acceleration commands.
    fn order(&self) -> Order;
    /// Whom a follower hears; a fixed graph unless the law says otherwise.
    fn neighbourhood(&self) -> Neighbourhood {
        Neighbourhood::Fixed
    }
    /// Whether followers broadcast a sign term `s_i` (laws S and C).
    fn uses_signs(&self) -> bool {
        false
    }
    /// The command of follower `i` from what it has received.
    fn command<I: Inbox<P>>(&self, i: usize, inbox: &I) -> [f64; P];
    /// The sign term `s_i` follower `i` broadcasts (zero for laws without).
    fn sign<I: Inbox<P>>(&self, _i: usize, _inbox: &I) -> [f64; P] {
        [0.0; P]
    }
}

/// `acc += w·x`.
#[inline]
pub fn axpy<const P: usize>(acc: &mut [f64; P], w: f64, x: &[f64; P]) {
    for k in 0..P {
        acc[k] += w * x[k];
    }
}

/// `a − b` for velocities: a yaw-rate difference is not an angle, so unlike
/// [`rel`] nothing is wrapped.
#[inline]
pub fn diff<const P: usize>(a: &[f64; P], b: &[f64; P]) -> [f64; P] {
    std::array::from_fn(|k| a[k] - b[k])
}

/// `(Eξ_i, Ev_i)` over follower `i`'s inbox with weights `weight(h)` (for
/// fixed-graph laws, `|h| h.weight`).
#[inline]
pub fn relative_sums<const P: usize, I: Inbox<P>>(
    i: usize,
    inbox: &I,
    mut weight: impl FnMut(&Heard<P>) -> f64,
) -> ([f64; P], [f64; P]) {
    let (xi, vi) = inbox.own(i);
    let mut ep = [0.0; P];
    let mut ev = [0.0; P];
    inbox.for_each_heard(i, |h| {
        let w = weight(h);
        axpy(&mut ep, w, &rel(&xi, &h.pos, inbox.third()));
        axpy(&mut ev, w, &diff(&vi, &h.vel));
    });
    (ep, ev)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inbox::Third;

    #[test]
    fn headings_wrap_but_yaw_rates_do_not() {
        use crate::{Message, SnapshotInbox};
        use shoal_graph::generators;
        // One follower linked to the leader only: headings 0.1 and 2π − 0.1
        // are 0.2 rad apart; yaw rates 4 and 0 are 4 rad/s apart.
        let g = generators::path(1, 1.0, vec![1.0]).unwrap();
        let me = Message {
            pos: [0.0, 0.0, 0.1],
            vel: [0.0, 0.0, 4.0],
            sign: [0.0; 3],
            raw: [0.0, 0.0],
        };
        let leader = Message {
            pos: [0.0, 0.0, std::f64::consts::TAU - 0.1],
            vel: [0.0; 3],
            ..me
        };
        let msgs = [me];
        let inbox = SnapshotInbox {
            topology: &g,
            msgs: &msgs,
            leader,
            third: Third::Heading,
        };
        let law = LawB {
            alpha: 1.0,
            beta: 0.0,
            gamma: 0.5,
            sign: crate::SignFn::Exact,
        };
        let u = Law::<3>::command(&law, 0, &inbox);
        // u = −Eξ − αEv with Eξ = 0.2, Ev = 4.
        assert!((u[2] - (-0.2 - 4.0)).abs() < 1e-12, "{u:?}");
        // The same numbers as depths (m): 2π − 0.2 m apart, not wrapped.
        let depth = SnapshotInbox {
            third: Third::Depth,
            ..inbox
        };
        let u = Law::<3>::command(&law, 0, &depth);
        let want = -(0.1 - (std::f64::consts::TAU - 0.1)) - 4.0;
        assert!((u[2] - want).abs() < 1e-12, "{u:?}");
    }
}
