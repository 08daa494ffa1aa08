//! Law A — constant leader velocity (paper eq. 15; docs/theory.md §2):
//! `u_i = −Eξ_i − β sgn(Ev_i)`, an acceleration command.
//!
//! **Theorem** (eqs. 15–21). With `M > 0`, `β > 0` and a leader of zero
//! acceleration, `V = ½η̃ᵀM²η̃ + ½ṽᵀMṽ` gives `V̇ = −β‖Mṽ‖₁ ≤ 0` and
//! LaSalle `η̃, ṽ → 0` (asymptotic, no rate).
//!
//! Sampled data: the linear part has no damping (`det Φ_λ = 1 + h²λ/2 > 1`),
//! so ZOH makes it unstable at every `h > 0` and only the sign term
//! dissipates: the verdict is "inconclusive", never "stable".

use super::{relative_sums, Law, Order};
use crate::inbox::Inbox;
use crate::sign::SignFn;
use crate::theorems::LayerGains;
use crate::theorems::{num, short, CheckInput, Condition, Report, Theorem, Zoh, ZohVerdict};
use shoal_graph::algebra::zoh_radius_second_order;
use shoal_graph::spectrum::SpectrumError;

/// Law A (eq. 15): `u_i = −Eξ_i − β sgn(Ev_i)` (acceleration command).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawA {
    /// β > 0.
    pub beta: f64,
    /// Sign function.
    pub sign: SignFn,
}

impl<const P: usize> Law<P> for LawA {
    fn name(&self) -> &'static str {
        "A"
    }
    #[inline(always)]
    fn order(&self) -> Order {
        Order::Second
    }
    #[inline]
    fn command<I: Inbox<P>>(&self, i: usize, inbox: &I) -> [f64; P] {
        let (ep, ev) = relative_sums(i, inbox, |h| h.weight);
        std::array::from_fn(|k| -ep[k] - self.beta * self.sign.apply(ev[k]))
    }
}

impl Theorem for LawA {
    /// `M > 0`, `β > 0`, and a leader with zero acceleration (`φ_a = 0`).
    /// The ZOH verdict of the linear part alone is inconclusive; with a
    /// boundary layer, the analysis inside it is not.
    fn analyse(&self, input: &CheckInput<'_>) -> Result<Report, SpectrumError> {
        let beta = self.beta;
        let (mut r, spec) = Report::start("A", input)?;
        r.conditions.push(Condition::new(
            "beta > 0",
            beta > 0.0,
            format!("beta = {}", short(beta)),
        ));
        r.conditions.push(Condition::new(
            "leader acceleration zero",
            input.phi_a <= 1e-12,
            format!(
                "phi_a = {}; law A's theorem (eqs. 15-21) needs a constant leader velocity",
                num(input.phi_a)
            ),
        ));
        let (_, rho) = spec.range_of(|l| zoh_radius_second_order(l, 0.0, input.h));
        r.set_zoh(Zoh {
            h: input.h,
            spectral_radius: rho,
            max_stable_h: None,
            verdict: ZohVerdict::Inconclusive,
        });
        r.notes.push(format!(
            "linear part not conclusive: practical stability with a limit cycle (undamped linear part, det Phi = 1 + h^2 lambda/2 > 1; spectral radius {rho:.4} at h = {} s); the run measures the residual band",
            input.h
        ));
        // Inside sat(·/ε) the sign term damps: u = −Mη − (β/ε)Mv.
        r.set_sign_analysis(
            self.sign,
            &spec,
            input,
            beta,
            1.0,
            LayerGains::Second {
                kp: &|l, _| l,
                kv: &|l, eps| beta * l / eps,
            },
        );
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{check_input, paper_ring};

    #[test]
    fn accelerating_leader_fails_and_zoh_is_inconclusive() {
        let g = paper_ring();
        let law = LawA {
            beta: 5.0,
            sign: SignFn::Exact,
        };
        let r = law.analyse(&check_input(&g, 0.3)).unwrap();
        assert!(!r.condition("leader acceleration zero").unwrap().holds);
        assert_eq!(r.zoh.verdict, ZohVerdict::Inconclusive);
        assert!(r.zoh.spectral_radius > 1.0);
        assert!(r.notes[0].contains("not conclusive"));
    }
}
