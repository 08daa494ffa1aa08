//! Law B — varying leader velocity on a fixed graph (paper eq. 22;
//! docs/theory.md §2): `u_i = −Eξ_i − αEv_i − β sgn(γEξ_i + Ev_i)`, an
//! acceleration command.
//!
//! **Theorem** (eqs. 22–30). Conditions: `M > 0`;
//! `‖v̇_0(t)‖_∞ ≤ φ_a < β`; `0 < γ < γ_max = min{ √λ_min(M),
//! 4αλ_min(M)/(4 + α²λ_min(M)) }`. With `x = [η̃; ṽ]`, `V = xᵀPx`,
//! `P = ½[[M², γM], [γM, M]]` and
//! `Q = [[γM², (αγ/2)M²], [(αγ/2)M², αM² − γM]]`,
//! `V̇ ≤ −xᵀQx − (β − φ_a)‖M(γη̃ + ṽ)‖₁`, whence eq. 30:
//! `‖x(t)‖₂ ≤ k₁e^{−k₂t}`, `k₁ = √(x(0)ᵀPx(0)/λ_min(P))`,
//! `k₂ = λ_min(Q)/(2λ_max(P))`. Per eigenvalue λ of M, `P_λ > 0 ⇔ γ² < λ`
//! and `Q_λ > 0 ⇔ γ < 4αλ/(4 + α²λ)` (`shoal_graph::algebra`).
//!
//! Corrections to the paper (docs/theory.md §9): `P` has `M²` in its (1,1)
//! block (item 1); `V ≥ λ_min(P)‖x‖²` (item 5); the γ bound above replaces
//! the text after eq. 25 (item 6).
//!
//! Sampled data: `Φ_λ = [[1 − h²λ/2, h − αλh²/2], [−hλ, 1 − αλh]]`, stable
//! iff `h < min{2α, 2/(αλ_max)}`.

use super::{relative_sums, Law, Order};
use crate::inbox::Inbox;
use crate::sign::SignFn;
use crate::theorems::LayerGains;
use crate::theorems::{
    lyapunov_extremes, short, CheckInput, Condition, Figure, Report, Theorem, Zoh,
};
use shoal_graph::algebra::{
    dense_extremes, exponential_bound, gamma_max, p_dense, p_form, p_lambda, q_dense, q_lambda,
};
use shoal_graph::spectrum::SpectrumError;

/// Largest graph whose `P` and `Q` are also assembled densely (2n × 2n) to
/// cross-check the per-eigenvalue formulas in the report.
const DENSE_CROSS_CHECK: usize = 200;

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
    fn name(&self) -> &'static str {
        "B"
    }
    #[inline(always)]
    fn order(&self) -> Order {
        Order::Second
    }
    #[inline]
    fn command<I: Inbox<P>>(&self, i: usize, inbox: &I) -> [f64; P] {
        let (ep, ev) = relative_sums(i, inbox, |h| h.weight);
        std::array::from_fn(|k| {
            -ep[k] - self.alpha * ev[k] - self.beta * self.sign.apply(self.gamma * ep[k] + ev[k])
        })
    }
}

impl Theorem for LawB {
    /// Law B's linear part is the held-copy test's form, with its α.
    fn linear_part(&self) -> Option<crate::held::LinearPart> {
        Some(crate::held::LinearPart { alpha: self.alpha })
    }

    /// `M > 0`, `β > φ_a`, `α > 0`, `0 < γ < γ_max` (P > 0 and Q > 0, from
    /// the per-eigenvalue formulas and, for small graphs, from dense `P`,
    /// `Q`), ZOH stability, and `k₁`, `k₂`.
    fn analyse(&self, input: &CheckInput<'_>) -> Result<Report, SpectrumError> {
        let Self {
            alpha, beta, gamma, ..
        } = *self;
        let (mut r, spec) = Report::start("B", input)?;
        let lmin = spec.extremes.lambda_min;
        let gmax = gamma_max(alpha, lmin);
        r.require_beta_above("beta > phi_a", beta, input.phi_a, "phi_a", "m/s^2");
        r.conditions
            .push(Condition::gain_sign("alpha", alpha, true));
        r.conditions.push(Condition::new(
            "0 < gamma < gamma_max",
            gamma > 0.0 && gamma < gmax,
            format!(
                "gamma = {}, gamma_max = {gmax:.6} (sqrt(lambda_min) = {:.6}, 4 alpha lambda_min/(4 + alpha^2 lambda_min) = {:.6})",
                short(gamma),
                lmin.sqrt(),
                4.0 * alpha * lmin / (4.0 + alpha * alpha * lmin)
            ),
        ));
        let (p_min, p_max, q_min) =
            lyapunov_extremes(&spec, |l| p_lambda(l, gamma), |l| q_lambda(l, alpha, gamma));
        let mut p_detail = format!("lambda_min(P) = {p_min:.6e} (per-eigenvalue 2x2 formula)");
        let mut q_detail = format!("lambda_min(Q) = {q_min:.6e} (per-eigenvalue 2x2 formula)");
        // The dense cross-check only adds to the details, which the
        // analyses at the interval ends (`input.ends`) do not report.
        if input.graph.n() <= DENSE_CROSS_CHECK && input.ends.is_none() {
            let (pd, _) = dense_extremes(&p_dense(input.graph, gamma))?;
            let (qd, _) = dense_extremes(&q_dense(input.graph, alpha, gamma))?;
            p_detail.push_str(&format!(", {pd:.6e} (dense 2n x 2n)"));
            q_detail.push_str(&format!(", {qd:.6e} (dense 2n x 2n)"));
        }
        r.conditions
            .push(Condition::new("P positive definite", p_min > 0.0, p_detail));
        r.conditions
            .push(Condition::new("Q positive definite", q_min > 0.0, q_detail));
        r.set_zoh(Zoh::second_order(&spec, alpha, input.h));
        // Inside sat(·/ε): u = −Mη − αMv − (β/ε)M(γη + v).
        r.set_sign_analysis(
            self.sign,
            &spec,
            input,
            beta,
            1.0,
            LayerGains::Second {
                kp: &|l, eps| l * (1.0 + beta * gamma / eps),
                kv: &|l, eps| l * (alpha + beta / eps),
            },
        );
        r.set_lyapunov(gmax, p_min, p_max, q_min);
        if p_min > 0.0 && q_min > 0.0 {
            r.set(Figure {
                key: "k2",
                value: q_min / (2.0 * p_max),
                unit: "1/s",
                what: "rate of the bound ||x(t)|| <= k1 exp(-k2 t) (eq. 30)",
            });
            if let Some(init) = input.initial {
                let v0 = p_form(input.graph, gamma, init.eta, init.vel);
                let (k1, k2) = exponential_bound(p_min, p_max, q_min, v0);
                r.set(Figure {
                    key: "k1",
                    value: k1,
                    unit: "",
                    what: "constant of the bound ||x(t)|| <= k1 exp(-k2 t) (eq. 30)",
                });
                if input.tolerance > 0.0 {
                    r.set(Figure {
                        key: "time_to_tolerance",
                        value: ((k1 / input.tolerance).ln() / k2).max(0.0),
                        unit: "s",
                        what: "when the bound falls below the tolerance on ||x||",
                    });
                }
            }
        }
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{check_input, paper_ring};
    use crate::theorems::{InitialError, ZohVerdict};

    fn law(alpha: f64, beta: f64, gamma: f64) -> LawB {
        LawB {
            alpha,
            beta,
            gamma,
            sign: SignFn::Exact,
        }
    }

    #[test]
    fn a_threshold_inside_the_eigenvalue_intervals_is_undecided() {
        // 2001 followers: iterative spectrum, intervals of finite width.
        let n = 2001;
        let g = shoal_graph::generators::ring(n, 1.0, vec![0.5; n]).unwrap();
        let e = shoal_graph::algebra::SpectralData::of(&g).unwrap().extremes;
        let (a, b) = (e.min_interval, e.max_interval);
        assert!(a.width() > 0.0 && b.width() > 0.0, "{e:?}");
        let alpha = 1.0;
        // γ between γ_max at the two ends of λ_min's interval; h between
        // the largest stable periods at the two ends of λ_max's.
        let gamma = 0.5 * (gamma_max(alpha, a.lo) + gamma_max(alpha, a.hi));
        let h = 2.0 / (alpha * 0.5 * (b.lo + b.hi));
        let r = law(alpha, 2.0, gamma).check(&check_input(&g, h)).unwrap();
        for name in ["0 < gamma < gamma_max", "ZOH stable at h"] {
            let c = r.condition(name).unwrap();
            assert!(c.undecided && !c.holds, "{c:?}");
            assert_eq!(c.verdict(), "undecided");
        }
        assert!(!r.all_hold());
        assert!(
            r.notes.iter().any(|n| n.starts_with("undecided: ")),
            "{:?}",
            r.notes
        );
        // Away from the thresholds the same check decides.
        let r = law(alpha, 2.0, 0.5 * gamma)
            .check(&check_input(&g, 0.5 * h))
            .unwrap();
        assert!(
            r.conditions.iter().all(|c| !c.undecided),
            "{:?}",
            r.conditions
        );
        assert!(r.all_hold(), "{:?}", r.conditions);
    }

    #[test]
    fn paper_ring_worked_example() {
        let g = paper_ring();
        let r = law(1.0, 2.0, 1.0).analyse(&check_input(&g, 0.3)).unwrap();
        assert!((r.lambda_min - 5.447).abs() < 1e-3);
        assert!(
            (r.figure("gamma_max").unwrap() - 2.306).abs() < 1e-3,
            "{:?}",
            r.figure("gamma_max")
        );
        // h = 0.3 s is not ZOH-stable at alpha = 1.
        assert_eq!(r.zoh.verdict, ZohVerdict::Unstable);
        assert!(
            (r.zoh.spectral_radius - 3.74).abs() < 0.01,
            "{}",
            r.zoh.spectral_radius
        );
        let hm = r.zoh.max_stable_h.unwrap();
        assert!((hm - 0.137).abs() < 1e-3, "{hm}");
        assert!((hm - 2.0 / r.lambda_max).abs() < 1e-12);
        assert!(!r.condition("ZOH stable at h").unwrap().holds);
        assert!(r.condition("0 < gamma < gamma_max").unwrap().holds);
        assert!(!r.all_hold());
    }

    #[test]
    fn k1_k2_from_initial_error() {
        let g = paper_ring();
        let eta = vec![vec![1.0, -2.0, 0.0, 3.0, 1.0], vec![0.0; 5]];
        let vel = vec![vec![0.0; 5], vec![0.5; 5]];
        let mut inp = check_input(&g, 0.01);
        inp.initial = Some(InitialError {
            eta: &eta,
            vel: &vel,
        });
        let r = law(0.1, 2.0, 0.3).analyse(&inp).unwrap();
        assert!(r.all_hold(), "{:#?}", r.conditions);
        // k1 >= ||x(0)|| since V >= lambda_min(P)||x||^2.
        let x0: f64 = eta
            .iter()
            .chain(&vel)
            .flatten()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        assert!(r.figure("k1").unwrap() >= x0);
        let k2 = r.figure("q_min").unwrap() / (2.0 * r.figure("p_max").unwrap());
        assert_eq!(r.figure("k2"), Some(k2));
    }

    #[test]
    fn disconnected_graph_fails_named_components() {
        use shoal_graph::{generators, Graph};
        let g = generators::path(4, 1.0, vec![1.0, 0.0, 0.0, 0.0]).unwrap();
        let g2 = Graph::from_edges(4, &g.edges()[..1], g.leader().to_vec()).unwrap();
        let r = law(1.0, 2.0, 0.1).analyse(&check_input(&g2, 0.01)).unwrap();
        let c = r.condition("M positive definite").unwrap();
        assert!(!c.holds);
        assert!(
            c.detail.contains("{3}") && c.detail.contains("{4}"),
            "{}",
            c.detail
        );
        assert_eq!(r.components_without_leader, vec![vec![2], vec![3]]);
    }
}
