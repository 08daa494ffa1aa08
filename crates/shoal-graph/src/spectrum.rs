//! Spectra of `M = L + diag(a_i0)`: dense (faer) for analysis-sized graphs,
//! iterative (matrix-free restarted Lanczos from faer) for large sparse ones.
//!
//! * Dense: `M` is assembled (O(n²) memory) and all eigenvalues come from
//!   faer's self-adjoint eigensolver.
//! * Iterative: `λ_max(M)` is the top eigenvalue of `M` (`M ⪰ 0`), found by
//!   Lanczos on the matrix-free CSR mat-vec. `λ_min(M)` uses shift-invert:
//!   the top eigenvalue of `M⁻¹` is `1/λ_min`, with `M⁻¹` applied through a
//!   sparse Cholesky factor (faer). Lanczos on `σI − M` instead converges
//!   badly on long paths (tiny spectral gap), which is why it is not used.
//!   No n×n storage anywhere. When some component cannot reach the leader,
//!   `M` is singular and `λ_min = 0` exactly (the component's indicator
//!   vector is in the kernel), so no iteration is needed.
//!
//! **The one dense-vs-iterative policy.** When every eigenvalue is wanted
//! (the analysis before a run, `algebra::SpectralData`), dense up to
//! [`DENSE_LIMIT`] followers; when only the extremes are wanted
//! ([`extremes`], e.g. `λ_min(M̂)` along a run), dense up to
//! [`DENSE_EXTREMES_LIMIT`], where the O(n³) decomposition is still faster
//! than the sparse iteration, iterative above. The two methods agree to
//! better than 1e-8 relative on graphs of a few hundred nodes (tested).

use crate::graph::Graph;
use faer::{Mat, Side};

/// Largest graph whose full spectrum is computed densely (analysis).
pub const DENSE_LIMIT: usize = 1500;

/// Largest graph whose extreme eigenvalues alone are computed densely: above
/// a few hundred followers the sparse iteration is far faster.
pub const DENSE_EXTREMES_LIMIT: usize = 300;

/// How the extreme eigenvalues were obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Full dense eigendecomposition.
    Dense,
    /// Lanczos (λ_max) and shift-invert Lanczos (λ_min).
    Iterative,
}

/// The extreme eigenvalues of `M`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremes {
    /// `λ_min(M)` (0 when some component cannot reach the leader).
    pub lambda_min: f64,
    /// `λ_max(M)`.
    pub lambda_max: f64,
    /// How they were computed.
    pub method: Method,
}

/// Why a spectrum could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpectrumError {
    /// The dense eigensolver did not converge.
    #[error("dense eigensolver did not converge")]
    Dense,
    /// Lanczos did not converge within its restart budget.
    #[error("Lanczos did not converge for {which} (n = {n})")]
    Lanczos {
        /// Which eigenvalue was sought.
        which: &'static str,
        /// Problem size.
        n: usize,
    },
}

/// All eigenvalues of `M`, ascending (dense; O(n²) memory, O(n³) time).
pub fn dense_eigenvalues(g: &Graph) -> Result<Vec<f64>, SpectrumError> {
    g.m_dense()
        .self_adjoint_eigenvalues(Side::Lower)
        .map_err(|_| SpectrumError::Dense)
}

/// Extreme eigenvalues of `M`, dense for `n ≤ DENSE_EXTREMES_LIMIT`, else
/// iterative.
pub fn extremes(g: &Graph) -> Result<Extremes, SpectrumError> {
    if g.n() <= DENSE_EXTREMES_LIMIT {
        let ev = dense_eigenvalues(g)?;
        Ok(Extremes {
            lambda_min: ev[0].max(0.0),
            lambda_max: ev[ev.len() - 1],
            method: Method::Dense,
        })
    } else {
        extremes_iterative(g)
    }
}

/// Top eigenvalue of a symmetric tridiagonal matrix (diagonal `a`,
/// off-diagonal `b`, `b.len() = a.len() − 1`) by Sturm-sequence bisection.
fn tridiagonal_top(a: &[f64], b: &[f64]) -> f64 {
    let k = a.len();
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for i in 0..k {
        let r = if i > 0 { b[i - 1].abs() } else { 0.0 } + if i + 1 < k { b[i].abs() } else { 0.0 };
        lo = lo.min(a[i] - r);
        hi = hi.max(a[i] + r);
    }
    // count(x) = number of eigenvalues < x.
    let count = |x: f64| {
        let mut c = 0;
        let mut d = 1.0;
        for i in 0..k {
            let off = if i > 0 { b[i - 1] * b[i - 1] } else { 0.0 };
            d = a[i] - x - if i > 0 { off / d } else { 0.0 };
            if d == 0.0 {
                d = -f64::EPSILON * (x.abs() + 1.0);
            }
            if d < 0.0 {
                c += 1;
            }
        }
        c
    };
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if count(mid) < k {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Largest eigenvalue of a symmetric positive semi-definite operator by
/// plain Lanczos (three-term recurrence, O(n) memory, no
/// reorthogonalisation: loss of orthogonality only duplicates converged
/// Ritz values, it does not spoil the extreme one). Stops when the top Ritz
/// value moves by less than [`ITERATIVE_REL_TOL`] relative between two
/// checks (every 10 steps, then every k/10), or after `min(n, MAX_LANCZOS_STEPS)` steps.
/// Deterministic start vector.
///
/// faer's restarted Krylov–Schur (`matrix_free::eigen`) was tried first: it
/// cannot run below 64 nodes and does not converge to its residual test on
/// tightly clustered extremes (a 20 000-node path), hence this recurrence.
fn lanczos_top(n: usize, mut apply: impl FnMut(&[f64], &mut [f64])) -> Result<f64, SpectrumError> {
    let mut v: Vec<f64> = (0..n)
        .map(|i| 1.0 + 0.5 * ((i as f64) * 0.618_033_988_75).fract())
        .collect();
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    v.iter_mut().for_each(|x| *x /= norm);
    let mut v_prev = vec![0.0; n];
    let mut w = vec![0.0; n];
    let (mut alphas, mut betas) = (Vec::new(), Vec::new());
    let mut beta_prev = 0.0;
    let mut theta_prev = f64::NEG_INFINITY;
    let max_iter = n.min(MAX_LANCZOS_STEPS);
    let mut theta = 0.0;
    for k in 0..max_iter {
        apply(&v, &mut w);
        let alpha: f64 = w.iter().zip(&v).map(|(a, b)| a * b).sum();
        for i in 0..n {
            w[i] -= alpha * v[i] + beta_prev * v_prev[i];
        }
        alphas.push(alpha);
        let beta = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        let done = beta <= f64::EPSILON * alpha.abs().max(1e-300) || k + 1 == max_iter;
        // Check every 10 steps at first, then every k/10: the bisection costs
        // O(k), so the checks stay O(k log k) in total.
        let every = (k / 10).max(10);
        if (k + 1) % every == 0 || done {
            theta = tridiagonal_top(&alphas, &betas);
            if !theta.is_finite() {
                return Err(SpectrumError::Lanczos {
                    which: "top eigenvalue",
                    n,
                });
            }
            if (theta - theta_prev).abs() <= ITERATIVE_REL_TOL * theta.abs() || done {
                return Ok(theta);
            }
            theta_prev = theta;
        }
        betas.push(beta);
        for i in 0..n {
            v_prev[i] = v[i];
            v[i] = w[i] / beta;
        }
        beta_prev = beta;
    }
    Ok(theta)
}

/// Step budget of each Lanczos run. Graphs up to this size are solved
/// exactly (the Krylov space fills); beyond it a clustered extreme is
/// accurate to about `λ/k²` relative (≈ 1e-5 at 1000 steps).
pub const MAX_LANCZOS_STEPS: usize = 1000;

/// Relative stagnation tolerance of the Lanczos iterations.
pub const ITERATIVE_REL_TOL: f64 = 1e-13;

/// Extreme eigenvalues by iteration, without any n×n storage: λ_max by
/// Lanczos on `M`, λ_min by Lanczos on `M⁻¹` (sparse Cholesky).
///
/// Not guaranteed: when the top of the spectrum is tightly clustered (long
/// paths, large rings), the extreme eigenvalue converges like `1/k²` in the
/// step count `k` and the [`MAX_LANCZOS_STEPS`] budget limits its accuracy
/// (a Ritz value, so λ_max from below and λ_min from above; about 1e-5
/// relative on a 20 000-node path).
pub fn extremes_iterative(g: &Graph) -> Result<Extremes, SpectrumError> {
    let n = g.n();
    let lambda_max = lanczos_top(n, |x, y| g.m_mul(x, y))?;
    let lambda_min = if g.leader_reaches_all() {
        match g.m_sparse().sp_cholesky(Side::Lower) {
            Ok(llt) => {
                use faer::linalg::solvers::Solve;
                let mut col = Mat::<f64>::zeros(n, 1);
                let top = lanczos_top(n, |x, y| {
                    for i in 0..n {
                        col[(i, 0)] = x[i];
                    }
                    llt.solve_in_place(col.as_mut());
                    for i in 0..n {
                        y[i] = col[(i, 0)];
                    }
                })?;
                1.0 / top
            }
            Err(_) => 0.0,
        }
    } else {
        0.0
    };
    Ok(Extremes {
        lambda_min,
        lambda_max,
        method: Method::Iterative,
    })
}

/// Solves `M x = b` (sparse Cholesky). `None` when `M` is not positive definite.
pub fn solve_m(g: &Graph, b: &[f64]) -> Option<Vec<f64>> {
    use faer::linalg::solvers::Solve;
    if !g.leader_reaches_all() {
        return None;
    }
    let llt = g.m_sparse().sp_cholesky(Side::Lower).ok()?;
    let mut x = Mat::<f64>::from_fn(g.n(), 1, |i, _| b[i]);
    llt.solve_in_place(x.as_mut());
    Some((0..g.n()).map(|i| x[(i, 0)]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generators;
    use std::f64::consts::PI;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
    }

    #[test]
    fn ring_spectrum_is_two_minus_two_cos() {
        for n in [3usize, 5, 8, 13] {
            let g = generators::ring(n, 1.0, vec![0.0; n]).unwrap();
            let ev = g
                .laplacian_dense()
                .self_adjoint_eigenvalues(Side::Lower)
                .unwrap();
            let mut want: Vec<f64> = (0..n)
                .map(|k| 2.0 - 2.0 * (2.0 * PI * k as f64 / n as f64).cos())
                .collect();
            want.sort_by(f64::total_cmp);
            for (a, b) in ev.iter().zip(&want) {
                assert!((a - b).abs() < 1e-12, "n={n}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn path_and_complete_spectra() {
        let n = 7;
        let g = generators::path(n, 1.0, vec![0.0; n]).unwrap();
        let ev = g
            .laplacian_dense()
            .self_adjoint_eigenvalues(Side::Lower)
            .unwrap();
        for (k, a) in ev.iter().enumerate() {
            let want = 2.0 - 2.0 * (PI * k as f64 / n as f64).cos();
            assert!((a - want).abs() < 1e-12);
        }
        // Complete graph K_n with every a_i0 = c: M = nI − 11ᵀ + cI,
        // eigenvalues c (once, eigenvector 1) and n + c (n − 1 times).
        let g = generators::complete(n, 1.0, vec![0.5; n]).unwrap();
        let ev = dense_eigenvalues(&g).unwrap();
        assert!((ev[0] - 0.5).abs() < 1e-12);
        assert!(ev[1..].iter().all(|v| (v - (n as f64 + 0.5)).abs() < 1e-12));
    }

    #[test]
    fn paper_ring_worked_example() {
        let g = generators::ring(5, 1.0, vec![4.0, 6.0, 8.0, 10.0, 12.0]).unwrap();
        let e = extremes(&g).unwrap();
        assert!((e.lambda_min - 5.447).abs() < 1e-3, "{}", e.lambda_min);
        let it = extremes_iterative(&g).unwrap();
        assert!(close(it.lambda_min, e.lambda_min, 1e-10));
        assert!(close(it.lambda_max, e.lambda_max, 1e-10));
    }

    #[test]
    fn iterative_on_a_long_path_without_dense_storage() {
        // 20 000 nodes: dense would need 3.2 GB. Path with a_i0 only at the
        // first node: λ_min is tiny (the hard case for Lanczos on σI − M)
        // and the top of the spectrum is tightly clustered (gaps ~ 1e-8).
        let n = 20_000;
        let mut leader = vec![0.0; n];
        leader[0] = 1.0;
        let g = generators::path(n, 1.0, leader).unwrap();
        let e = extremes_iterative(&g).unwrap();
        // Path with a Dirichlet end: λ_k = 2 − 2cos((2k−1)π/(2n+1)).
        let want_min = 2.0 - 2.0 * (PI / (2 * n + 1) as f64).cos();
        let want_max = 2.0 - 2.0 * ((2 * n - 1) as f64 * PI / (2 * n + 1) as f64).cos();
        assert!(
            close(e.lambda_min, want_min, 1e-6),
            "{} vs {want_min}",
            e.lambda_min
        );
        // Clustered top (see extremes_iterative): from below, ~1e-5.
        assert!(e.lambda_max <= want_max * (1.0 + 1e-12));
        assert!(
            close(e.lambda_max, want_max, 1e-4),
            "{} vs {want_max}",
            e.lambda_max
        );
    }

    #[test]
    fn singular_m_has_zero_lambda_min() {
        let g = generators::ring(2000, 1.0, vec![0.0; 2000]).unwrap();
        assert_eq!(extremes(&g).unwrap().lambda_min, 0.0);
        let g = generators::ring(6, 1.0, vec![0.0; 6]).unwrap();
        assert_eq!(extremes(&g).unwrap().lambda_min, 0.0);
        assert!(solve_m(&g, &[1.0; 6]).is_none());
    }

    #[test]
    fn solve_m_inverts() {
        let g = generators::ring(5, 1.0, vec![4.0, 6.0, 8.0, 10.0, 12.0]).unwrap();
        let x = solve_m(&g, &[1.0; 5]).unwrap();
        let mut y = vec![0.0; 5];
        g.m_mul(&x, &mut y);
        assert!(y.iter().all(|v| (v - 1.0).abs() < 1e-12));
    }
}
