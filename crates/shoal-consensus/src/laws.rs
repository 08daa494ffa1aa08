//! The control laws of SPEC §2.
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
//! Corrections to the paper (SPEC §9): eq. 31's indices and α (item 2);
//! eq. 36's weight rule replaced by [`connectivity_weight`] (item 4).

use crate::inbox::{rel, Heard, Inbox};
use crate::sign::SignFn;
pub use shoal_graph::LawKind;

/// A distributed control law (`command` is the one required method).
pub trait Law<const P: usize>: Sync {
    /// Which law this is (decides first or second order).
    fn kind(&self) -> LawKind;
    /// The command of follower `i` from what it has received.
    fn command<I: Inbox<P>>(&self, i: usize, inbox: &I) -> [f64; P];
    /// Whether followers broadcast a sign term `s_i` (laws S and C).
    fn uses_signs(&self) -> bool {
        false
    }
    /// The sign term `s_i` follower `i` broadcasts (zero for laws without).
    fn sign<I: Inbox<P>>(&self, _i: usize, _inbox: &I) -> [f64; P] {
        [0.0; P]
    }
}

#[inline]
fn axpy<const P: usize>(acc: &mut [f64; P], w: f64, x: &[f64; P]) {
    for k in 0..P {
        acc[k] += w * x[k];
    }
}

/// `a − b` for velocities: a yaw-rate difference is not an angle, so unlike
/// [`rel`] nothing is wrapped.
#[inline]
fn diff<const P: usize>(a: &[f64; P], b: &[f64; P]) -> [f64; P] {
    std::array::from_fn(|k| a[k] - b[k])
}

/// `(Eξ_i, Ev_i)` over follower `i`'s inbox with weights `weight(h)`.
#[inline]
fn relative_sums<const P: usize, I: Inbox<P>>(
    i: usize,
    inbox: &I,
    mut weight: impl FnMut(&Heard<P>) -> f64,
) -> ([f64; P], [f64; P]) {
    let (xi, vi) = inbox.own(i);
    let mut ep = [0.0; P];
    let mut ev = [0.0; P];
    inbox.for_each_heard(i, |h| {
        let w = weight(h);
        axpy(&mut ep, w, &rel(&xi, &h.pos));
        axpy(&mut ev, w, &diff(&vi, &h.vel));
    });
    (ep, ev)
}

/// Law F: `u_i = −α Eξ_i − β sgn(Eξ_i)` (velocity command).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawF {
    /// α ≥ 0.
    pub alpha: f64,
    /// β > φ_v.
    pub beta: f64,
    /// Sign function.
    pub sign: SignFn,
}

impl<const P: usize> Law<P> for LawF {
    fn kind(&self) -> LawKind {
        LawKind::F
    }
    #[inline]
    fn command<I: Inbox<P>>(&self, i: usize, inbox: &I) -> [f64; P] {
        let (ep, _) = relative_sums(i, inbox, |h| h.weight);
        std::array::from_fn(|k| -self.alpha * ep[k] - self.beta * self.sign.apply(ep[k]))
    }
}

/// Law A (eq. 15): `u_i = −Eξ_i − β sgn(Ev_i)` (acceleration command).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawA {
    /// β > 0.
    pub beta: f64,
    /// Sign function.
    pub sign: SignFn,
}

impl<const P: usize> Law<P> for LawA {
    fn kind(&self) -> LawKind {
        LawKind::A
    }
    #[inline]
    fn command<I: Inbox<P>>(&self, i: usize, inbox: &I) -> [f64; P] {
        let (ep, ev) = relative_sums(i, inbox, |h| h.weight);
        std::array::from_fn(|k| -ep[k] - self.beta * self.sign.apply(ev[k]))
    }
}

/// Law B (eq. 22): `u_i = −Eξ_i − αEv_i − β sgn(γEξ_i + Ev_i)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawB {
    /// α > 0.
    pub alpha: f64,
    /// β > φ_a.
    pub beta: f64,
    /// 0 < γ < γ_max.
    pub gamma: f64,
    /// Sign function.
    pub sign: SignFn,
}

impl<const P: usize> Law<P> for LawB {
    fn kind(&self) -> LawKind {
        LawKind::B
    }
    #[inline]
    fn command<I: Inbox<P>>(&self, i: usize, inbox: &I) -> [f64; P] {
        let (ep, ev) = relative_sums(i, inbox, |h| h.weight);
        std::array::from_fn(|k| {
            -ep[k] - self.alpha * ev[k] - self.beta * self.sign.apply(self.gamma * ep[k] + ev[k])
        })
    }
}

/// Law S (eqs. 31–33) on the radius neighbourhoods `N_i(t)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawS {
    /// α > 0.
    pub alpha: f64,
    /// β > φ_a · max_i(M̂⁻¹𝟙)_i.
    pub beta: f64,
    /// 0 < γ < γ_max(M̂(t)).
    pub gamma: f64,
    /// Sign function.
    pub sign: SignFn,
}

impl<const P: usize> Law<P> for LawS {
    fn kind(&self) -> LawKind {
        LawKind::S
    }
    fn uses_signs(&self) -> bool {
        true
    }
    #[inline]
    fn sign<I: Inbox<P>>(&self, i: usize, inbox: &I) -> [f64; P] {
        let (ep, ev) = relative_sums(i, inbox, |h| h.weight);
        std::array::from_fn(|k| self.sign.apply(self.gamma * ep[k] + ev[k]))
    }
    #[inline]
    fn command<I: Inbox<P>>(&self, i: usize, inbox: &I) -> [f64; P] {
        let (xi, vi) = inbox.own(i);
        let si = inbox.own_sign(i);
        let mut u = [0.0; P];
        inbox.for_each_heard(i, |h| {
            let dp = rel(&xi, &h.pos);
            let dv = diff(&vi, &h.vel);
            for k in 0..P {
                u[k] -= h.weight * (dp[k] + self.alpha * dv[k] + self.beta * (si[k] - h.sign[k]));
            }
        });
        u
    }
}

/// Law C's edge weight at distance `d` for base weight `b⁰` and radius `R`:
/// `b(d) = b⁰ R(2R − d) / (2(R − d)²)` — Ji & Egerstedt's potential
/// `V(d) = d²/(R − d)` normalised to `b(0) = b⁰`, with `b(d)·d → ∞` as
/// `d → R` (eq. 42). Out of range (`d ≥ R`) the link is broken: weight 0.
#[inline]
pub fn connectivity_weight(b0: f64, radius: f64, d: f64) -> f64 {
    if d >= radius {
        0.0
    } else {
        let gap = radius - d;
        b0 * radius * (2.0 * radius - d) / (2.0 * gap * gap)
    }
}

/// Law C (eqs. 35–42): first order on the maintained edge set, weights
/// `b_ij(d)` from [`connectivity_weight`] at the received range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawC {
    /// α ≥ 0.
    pub alpha: f64,
    /// β > φ_v · max_i(M̂⁻¹𝟙)_i.
    pub beta: f64,
    /// Sensing radius `R` (m).
    pub radius: f64,
    /// Sign function.
    pub sign: SignFn,
}

impl LawC {
    #[inline]
    fn weight<const P: usize>(&self, own: [f64; 2], h: &Heard<P>) -> f64 {
        let d = ((own[0] - h.raw[0]).powi(2) + (own[1] - h.raw[1]).powi(2)).sqrt();
        connectivity_weight(h.weight, self.radius, d)
    }
}

impl<const P: usize> Law<P> for LawC {
    fn kind(&self) -> LawKind {
        LawKind::C
    }
    fn uses_signs(&self) -> bool {
        true
    }
    #[inline]
    fn sign<I: Inbox<P>>(&self, i: usize, inbox: &I) -> [f64; P] {
        let own = inbox.own_raw(i);
        let (ep, _) = relative_sums(i, inbox, |h| self.weight(own, h));
        self.sign.apply_p(ep)
    }
    #[inline]
    fn command<I: Inbox<P>>(&self, i: usize, inbox: &I) -> [f64; P] {
        let own = inbox.own_raw(i);
        let (xi, _) = inbox.own(i);
        let si = inbox.own_sign(i);
        let mut u = [0.0; P];
        inbox.for_each_heard(i, |h| {
            let w = self.weight(own, h);
            let dp = rel(&xi, &h.pos);
            for k in 0..P {
                u[k] -= w * (self.alpha * dp[k] + self.beta * (si[k] - h.sign[k]));
            }
        });
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
    }

    #[test]
    fn connectivity_weight_rule() {
        let (b0, r) = (2.0, 10.0);
        assert_eq!(connectivity_weight(b0, r, 0.0), b0);
        // Increasing, and b(d)·d unbounded as d → R.
        let mut prev = 0.0;
        for k in 0..1000 {
            let d = r * (k as f64 / 1000.0);
            let w = connectivity_weight(b0, r, d);
            assert!(w >= prev - 1e-12);
            prev = w;
        }
        let near = |eps: f64| connectivity_weight(b0, r, r - eps) * (r - eps);
        assert!(near(1e-3) > 1e7);
        assert!(near(1e-6) > 1e3 * near(1e-3) * 0.99);
        assert_eq!(connectivity_weight(b0, r, r), 0.0);
        assert_eq!(connectivity_weight(b0, r, 11.0), 0.0);
    }
}
