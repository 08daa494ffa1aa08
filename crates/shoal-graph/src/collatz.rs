//! Rigorous two-sided bounds on `λ_min(M)` from one positive vector, with no
//! factorisation (Collatz–Wielandt; docs/theory.md §6 uses the interval).
//!
//! `M = L + diag(a_i0)` has non-positive off-diagonal entries, so with
//! `s = max_i M_ii` it is `M = sI − N` with `N ≥ 0` entrywise and symmetric.
//! Its eigenvalues are `s − μ` for the eigenvalues `μ` of `N`, and the
//! largest of those is `ρ(N)` (Perron–Frobenius), so `λ_min(M) = s − ρ(N)`.
//! For any `N ≥ 0` and any `x > 0` (Collatz–Wielandt; Horn & Johnson,
//! *Matrix Analysis*, 2nd ed., Thm. 8.1.26)
//!
//! ```text
//! min_i (N x)_i / x_i  ≤  ρ(N)  ≤  max_i (N x)_i / x_i ,
//! ```
//!
//! hence, with `r_i = (M x)_i / x_i`,
//!
//! ```text
//! min_i r_i  ≤  λ_min(M)  ≤  max_i r_i ,
//! ```
//!
//! for *every* positive `x`: the bounds hold whatever produced the vector
//! (the caller's inverse iteration, with its rounding). They are tight when
//! `x` is close, component by component, to λ_min's Perron eigenvector,
//! which inverse iteration on `M` reaches fast on graphs whose λ_min is well
//! separated. The Rayleigh quotient `xᵀMx / xᵀx = Σ x_i² r_i / Σ x_i²` is a
//! weighted mean of the `r_i`, so it lies in the same interval; it is the
//! value reported.
//!
//! Rounding: `(M x)_i` is a sum of `k_i + 1` products (`k_i` neighbours and
//! the diagonal, itself a rounded sum of `k_i + 1` weights), so its computed
//! value is within `(2k_i + 4)·u·(|M| x)_i` of the exact one (`u = ε/2`, the
//! standard `γ_k` bound of Higham, *Accuracy and Stability of Numerical
//! Algorithms*, 2nd ed., §3.1, twice). Each `r_i` is widened by
//! `(k_i + 3)·ε·(|M| x)_i / x_i`, and each end by a further `4ε` relative for
//! the divisions; the interval is then rigorous for the matrix the graph
//! defines, not only for the rounded one. The allowance is about
//! `2(k+3)·ε·‖M‖/λ_min` relative, far below the `n·ε·‖M‖` a Cholesky test
//! has to allow (a 10⁵ radius graph: 5e-9 against 9e-5).
//!
//! Not guaranteed: a tight interval. When `x` is far from the eigenvector
//! (λ_min nearly degenerate, or too few iterations) the interval is wide and
//! the caller falls back to Cholesky tests.

use crate::graph::Graph;
use crate::interval::Interval;

/// The rigorous Collatz–Wielandt interval for `λ_min(M)` from `x` and the
/// Rayleigh quotient of `x` (clamped into it), or `None` when some
/// `x_i` is not positive and finite (the bound needs `x > 0`). `mx` is
/// scratch of length `n`.
pub fn bounds(g: &Graph, x: &[f64], mx: &mut [f64]) -> Option<(f64, Interval)> {
    let n = g.n();
    assert_eq!(x.len(), n);
    if !x.iter().all(|v| v.is_finite() && *v > 0.0) {
        return None;
    }
    g.m_mul(x, mx);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..n {
        let (nb, w) = (g.row_neighbours(i), g.row_weights(i));
        // (|M| x)_i: every term is non-negative, so this sum's own rounding
        // is a relative (k_i + 1)·u, inside the allowance's extra ε.
        let mut abs = g.m_diag(i) * x[i];
        for (&j, &wij) in nb.iter().zip(w) {
            abs += wij * x[j as usize];
        }
        let err = (nb.len() as f64 + 3.0) * f64::EPSILON * abs;
        let r_lo = (mx[i] - err) / x[i];
        let r_hi = (mx[i] + err) / x[i];
        lo = lo.min(r_lo);
        hi = hi.max(r_hi);
        num += x[i] * mx[i];
        den += x[i] * x[i];
    }
    if !(lo.is_finite() && hi.is_finite() && den > 0.0) {
        return None;
    }
    let slack = 4.0 * f64::EPSILON;
    let interval = Interval {
        lo: (lo - slack * lo.abs()).max(0.0),
        hi: hi + slack * hi.abs(),
    };
    Some(((num / den).clamp(interval.lo, interval.hi), interval))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generators;
    use proptest::prelude::*;

    fn dense_lambda_min(g: &Graph) -> f64 {
        let ev = g
            .m_dense()
            .self_adjoint_eigenvalues(faer::Side::Lower)
            .unwrap();
        ev.iter().cloned().fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn the_perron_vector_of_a_uniform_ring_gives_the_exact_value() {
        // Every follower linked to the leader with weight 0.5: M𝟙 = 0.5·𝟙.
        let g = generators::ring(12, 1.0, vec![0.5; 12]).unwrap();
        let mut mx = vec![0.0; 12];
        let (v, iv) = bounds(&g, &[1.0; 12], &mut mx).unwrap();
        assert!(iv.contains(0.5) && iv.width() < 1e-13, "{iv:?}");
        assert_eq!(v, 0.5);
    }

    #[test]
    fn a_vector_with_a_zero_or_negative_entry_gives_no_bound() {
        let g = generators::path(4, 1.0, vec![1.0, 0.0, 0.0, 0.0]).unwrap();
        let mut mx = vec![0.0; 4];
        assert!(bounds(&g, &[1.0, 0.0, 1.0, 1.0], &mut mx).is_none());
        assert!(bounds(&g, &[1.0, -1.0, 1.0, 1.0], &mut mx).is_none());
        assert!(bounds(&g, &[1.0, f64::NAN, 1.0, 1.0], &mut mx).is_none());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Any positive vector brackets the dense λ_min: the bound is
        /// rigorous, not only near the eigenvector.
        #[test]
        fn any_positive_vector_brackets_the_dense_lambda_min(
            n in 3usize..40,
            seed in 0u64..1000,
            raw in proptest::collection::vec(0.01f64..10.0, 40),
        ) {
            let mut leader = vec![0.0; n];
            leader[(seed as usize) % n] = 0.5 + raw[0];
            let g = generators::random_connected(n, n / 2, (0.1, 3.0), seed, leader).unwrap();
            let x = &raw[..n];
            let mut mx = vec![0.0; n];
            let (v, iv) = bounds(&g, x, &mut mx).unwrap();
            let exact = dense_lambda_min(&g);
            prop_assert!(iv.lo <= exact * (1.0 + 1e-12) && exact <= iv.hi * (1.0 + 1e-12),
                "{iv:?} vs {exact}");
            prop_assert!(iv.contains(v));
        }
    }
}
