//! Law F — first-order tracking on a fixed graph (Cao–Ren §III, the base of
//! law C; docs/theory.md §2): `u_i = −α Eξ_i − β sgn(Eξ_i)`, a velocity
//! command.
//!
//! **Theorem.** If `M > 0`, `α ≥ 0` and `β > φ_v ≥ ‖η̇_0‖_∞`, the error
//! reaches zero in finite time. With `V = ½η̃ᵀMη̃`,
//! `V̇ ≤ −(β − φ_v)‖Mη̃‖₁ ≤ −(β − φ_v)√(2λ_min V)`, hence
//! `T ≤ √(η̃(0)ᵀMη̃(0)) / ((β − φ_v)√λ_min)` (all coordinates stacked).
//! Sampled data: `Φ_λ = 1 − αλh`, stable iff `h < 2/(αλ_max)`.

use super::{relative_sums, Law, Order};
use crate::inbox::Inbox;
use crate::sign::SignFn;
use crate::theorems::LayerGains;
use crate::theorems::{CheckInput, Condition, Figure, Report, Theorem, Zoh, ZohVerdict};
use shoal_graph::algebra::m_form;
use shoal_graph::spectrum::SpectrumError;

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
    fn name(&self) -> &'static str {
        "F"
    }
    #[inline(always)]
    fn order(&self) -> Order {
        Order::First
    }
    #[inline]
    fn command<I: Inbox<P>>(&self, i: usize, inbox: &I) -> [f64; P] {
        let (ep, _) = relative_sums(i, inbox, |h| h.weight);
        std::array::from_fn(|k| -self.alpha * ep[k] - self.beta * self.sign.apply(ep[k]))
    }
}

impl Theorem for LawF {
    /// `M > 0`, `α ≥ 0`, `β > φ_v`, ZOH `h < 2/(αλ_max)`, and the
    /// finite-time bound `T`.
    fn analyse(&self, input: &CheckInput<'_>) -> Result<Report, SpectrumError> {
        let Self { alpha, beta, .. } = *self;
        let (mut r, spec) = Report::start("F", input)?;
        r.conditions
            .push(Condition::gain_sign("alpha", alpha, false));
        r.require_beta_above("beta > phi_v", beta, input.phi_v, "phi_v", "m/s");
        r.set_zoh(Zoh::first_order(&spec, alpha, input.h));
        // Inside sat(·/ε): u = −(α + β/ε)Mη.
        r.set_sign_analysis(
            self.sign,
            &spec,
            input,
            beta,
            1.0,
            LayerGains::First {
                g: &|l, eps| alpha * l + beta * l / eps,
            },
        );
        if r.zoh.verdict == ZohVerdict::Inconclusive {
            r.notes
                .push("alpha = 0: the linear part is marginal; only the sign term acts".into());
        }
        let lmin = spec.extremes.lambda_min;
        if let Some(init) = input.initial {
            if beta > input.phi_v && lmin > 0.0 {
                let v: f64 = init.eta.iter().map(|e| m_form(input.graph, e, e)).sum();
                r.set(Figure {
                    key: "finite_time_bound",
                    value: v.sqrt() / ((beta - input.phi_v) * lmin.sqrt()),
                    unit: "s",
                    what: "the error is zero by this time",
                });
            }
        }
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{check_input, paper_ring};
    use crate::theorems::InitialError;

    #[test]
    fn finite_time_bound() {
        let g = paper_ring();
        let eta = vec![vec![1.0, 2.0, 3.0, 4.0, 5.0]];
        let vel = vec![vec![0.0; 5]];
        let mut inp = check_input(&g, 0.01);
        inp.initial = Some(InitialError {
            eta: &eta,
            vel: &vel,
        });
        let law = LawF {
            alpha: 1.0,
            beta: 20.0,
            sign: SignFn::Exact,
        };
        let r = law.analyse(&inp).unwrap();
        assert!(r.all_hold());
        let t = r.figure("finite_time_bound").unwrap();
        let v = m_form(&g, &eta[0], &eta[0]);
        assert!((t - v.sqrt() / (1.5 * r.lambda_min.sqrt())).abs() < 1e-12);
    }
}
