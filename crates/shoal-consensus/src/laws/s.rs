//! Law S — switching graph, varying leader velocity (paper eqs. 31–33;
//! docs/theory.md §2), on the radius neighbourhoods
//! `N_i(t) = { j : ‖η_i − η_j‖ < R }` with constant weights `b_ij`:
//! each follower broadcasts
//! `s_i = sgn( Σ_{k∈N_i} b_ik [γ(η_i − η_k) + (v_i − v_k)] )` (`s_0 = 0`,
//! eq. 33) and commands
//! `u_i = −Σ_{j∈N_i} b_ij [(η_i − η_j) + α(v_i − v_j)] − β Σ_{j∈N_i} b_ij (s_i − s_j)`.
//!
//! **Theorem** (eqs. 31–34), at each instant: `M̂(t) > 0`,
//! `γ < min{ √λ_min(M̂), 4αλ_min(M̂)/(4 + α²λ_min(M̂)) }` and
//! `β > φ_a · max_i(M̂(t)⁻¹𝟙)_i`, with `P̂ = ½[[M̂, γI], [γI, I]]`,
//! `Q̂ = [[γM̂, (αγ/2)M̂], [(αγ/2)M̂, αM̂ − γI]]`. The sign term is multiplied
//! by `M̂`: `zᵀ𝟙v̇_0 = (M̂z)ᵀM̂⁻¹𝟙 v̇_0 ≤ ‖M̂z‖₁ · max_i(M̂⁻¹𝟙)_i · φ_a`, so the
//! paper's `β > φ_a` is not sufficient (docs/theory.md §9, item 3). Checked
//! here on `M̂(0)`; the run tracks `λ_min(M̂(t))`.
//!
//! Correction (§9, item 2): eq. 31's indices and α are as above.

use super::{diff, relative_sums, Law, Neighbourhood, Order};
use crate::inbox::{rel, Inbox};
use crate::sign::SignFn;
use crate::theorems::LayerGains;
use crate::theorems::{
    lyapunov_extremes, num, short, CheckInput, Condition, Report, SignBand, Theorem, Zoh,
};
use shoal_graph::algebra::{gamma_max, m_inv_row_sum_max, p_hat_lambda, q_hat_lambda};
use shoal_graph::spectrum::SpectrumError;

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
    fn name(&self) -> &'static str {
        "S"
    }
    #[inline(always)]
    fn order(&self) -> Order {
        Order::Second
    }
    fn neighbourhood(&self) -> Neighbourhood {
        Neighbourhood::Radius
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
            let dp = rel(&xi, &h.pos, inbox.third());
            let dv = diff(&vi, &h.vel);
            for k in 0..P {
                u[k] -= h.weight * (dp[k] + self.alpha * dv[k] + self.beta * (si[k] - h.sign[k]));
            }
        });
        u
    }
}

impl Theorem for LawS {
    /// On `M̂(0)`: `M̂ > 0`, `0 < γ < γ_max`, `β > φ_a · max_i(M̂⁻¹𝟙)_i` (the
    /// paper's `β > φ_a` as a note), `P̂`, `Q̂ > 0`, ZOH stability.
    fn analyse(&self, input: &CheckInput<'_>) -> Result<Report, SpectrumError> {
        let Self {
            alpha, beta, gamma, ..
        } = *self;
        let (mut r, spec) = Report::start("S", input)?;
        let lmin = spec.extremes.lambda_min;
        let gmax = gamma_max(alpha, lmin);
        r.conditions
            .push(Condition::gain_sign("alpha", alpha, true));
        r.conditions.push(Condition::new(
            "0 < gamma < gamma_max",
            gamma > 0.0 && gamma < gmax,
            format!(
                "gamma = {}, gamma_max = {gmax:.6} (at the initial graph)",
                short(gamma)
            ),
        ));
        let minv = m_inv_row_sum_max(input.graph);
        let bound = minv.map(|m| input.phi_a * m).unwrap_or(f64::INFINITY);
        r.require_beta_above(
            "beta > phi_a * max_i (M^-1 1)_i",
            beta,
            bound,
            &format!("phi_a * max_i (M^-1 1)_i (phi_a = {})", num(input.phi_a)),
            "m/s^2",
        );
        let (p_min, p_max, q_min) = lyapunov_extremes(
            &spec,
            |l| p_hat_lambda(l, gamma),
            |l| q_hat_lambda(l, alpha, gamma),
        );
        r.conditions.push(Condition::new(
            "P positive definite",
            p_min > 0.0,
            format!("lambda_min(P^) = {p_min:.6e}"),
        ));
        r.conditions.push(Condition::new(
            "Q positive definite",
            q_min > 0.0,
            format!("lambda_min(Q^) = {q_min:.6e}"),
        ));
        r.set_zoh(Zoh::second_order(&spec, alpha, input.h));
        // Inside sat(·/ε) the sign term is (β/ε)M̂²(γη + v).
        r.set_sign_analysis(
            self.sign,
            &spec,
            input,
            beta,
            SignBand::weight_of(input.graph),
            LayerGains::Second {
                kp: &|l, eps| l + beta * gamma * l * l / eps,
                kv: &|l, eps| alpha * l + beta * l * l / eps,
            },
        );
        r.set_lyapunov(gmax, p_min, p_max, q_min);
        r.set_m_inv_row_sum_max(minv);
        r.notes.push(format!(
            "the paper states beta > phi_a ({}: beta = {}, phi_a = {}); that is not sufficient when the sign term is multiplied by M^ (docs/theory.md §9, item 3)",
            if beta > input.phi_a { "holds" } else { "fails" },
            short(beta),
            num(input.phi_a)
        ));
        r.notes.push("conditions are evaluated on the initial radius graph; the run tracks lambda_min(M^(t)) along the way".into());
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::check_input;
    use shoal_graph::generators;

    #[test]
    fn rigorous_beta_bound() {
        // One follower barely sees the leader: max (M^-1 1) is large.
        let g = generators::path(3, 1.0, vec![0.01, 0.0, 0.0]).unwrap();
        let law = LawS {
            alpha: 1.0,
            beta: 2.0,
            gamma: 0.01,
            sign: SignFn::Exact,
        };
        let r = law.analyse(&check_input(&g, 0.01)).unwrap();
        let m = r.figure("m_inv_row_sum_max").unwrap();
        assert!(m > 100.0, "{m}");
        assert!(
            !r.condition("beta > phi_a * max_i (M^-1 1)_i")
                .unwrap()
                .holds
        );
        assert!(r.notes[0].contains("holds"));
    }
}
