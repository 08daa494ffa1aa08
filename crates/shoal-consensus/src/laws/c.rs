//! Law C — connectivity maintenance ("mild connectivity"), first order
//! (paper eqs. 35–42; docs/theory.md §2):
//! `u_i = −α Σ_{j∈N_i} b_ij(t)(η_i − η_j) − β Σ_{j∈N_i} b_ij(t)(s_i − s_j)`,
//! `s_i = sgn[Σ_{k∈N_i} b_ik(t)(η_i − η_k)]`, the leader's sign 0, on the
//! never-shrinking edge set of [`crate::MaintainedEdges`] with the weight
//! rule [`connectivity_weight`].
//!
//! **Theorem.** First order with `M̂(t)`; with `V = ½‖η̃‖²` the argument of
//! law S gives `β > φ_v · max_i(M̂⁻¹𝟙)_i`, checked at the initial weights.
//! The weights grow without bound as an edge nears `R`, so `λ_max(M̂)` and
//! the ZOH limit `h < 2/(αλ_max)` change along the run (the run reports the
//! minimum slack `R − d` and any break).
//!
//! Correction (docs/theory.md §9, item 4): eq. 36's garbled weight rule is
//! replaced by [`connectivity_weight`].

use super::{relative_sums, Law, Neighbourhood, Order};
use crate::inbox::{rel, Heard, Inbox};
use crate::sign::SignFn;
use crate::theorems::LayerGains;
use crate::theorems::{num, CheckInput, Condition, Report, SignBand, Theorem, Zoh};
pub use crate::weight::connectivity_weight;
use shoal_graph::algebra::m_inv_row_sum_max;
use shoal_graph::spectrum::SpectrumError;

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
    fn name(&self) -> &'static str {
        "C"
    }
    #[inline(always)]
    fn order(&self) -> Order {
        Order::First
    }
    fn neighbourhood(&self) -> Neighbourhood {
        Neighbourhood::Maintained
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
            let dp = rel(&xi, &h.pos, inbox.third());
            for k in 0..P {
                u[k] -= w * (self.alpha * dp[k] + self.beta * (si[k] - h.sign[k]));
            }
        });
        u
    }
}

impl Theorem for LawC {
    /// At the initial weights: `M̂(0) > 0`, `α ≥ 0`,
    /// `β > φ_v · max_i(M̂(0)⁻¹𝟙)_i`, ZOH `h < 2/(αλ_max(M̂(0)))`.
    fn analyse(&self, input: &CheckInput<'_>) -> Result<Report, SpectrumError> {
        let Self { alpha, beta, .. } = *self;
        let (mut r, spec) = Report::start("C", input)?;
        r.conditions
            .push(Condition::gain_sign("alpha", alpha, false));
        let minv = m_inv_row_sum_max(input.graph);
        let bound = minv.map(|m| input.phi_v * m).unwrap_or(f64::INFINITY);
        r.require_beta_above(
            "beta > phi_v * max_i (M^-1 1)_i",
            beta,
            bound,
            &format!("phi_v * max_i (M^-1 1)_i (phi_v = {})", num(input.phi_v)),
            "m/s",
        );
        r.set_zoh(Zoh::first_order(&spec, alpha, input.h));
        // Inside sat(·/ε) the sign term is (β/ε)M̂²η.
        r.set_sign_analysis(
            self.sign,
            &spec,
            input,
            beta,
            SignBand::weight_of(input.graph),
            LayerGains::First {
                g: &|l, eps| alpha * l + beta * l * l / eps,
            },
        );
        r.set_m_inv_row_sum_max(minv);
        r.notes.push("weights b_ij(d) grow without bound as an edge nears R, so lambda_max(M^) and the ZOH limit change along the run; the run tracks the minimum slack R - d".into());
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
