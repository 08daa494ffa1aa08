//! Spectral algebra behind the theorem checks (docs/theory.md §2, §6): the spectrum
//! of `M` ([`SpectralData`]), the per-eigenvalue forms of the Lyapunov
//! matrices `P`, `Q` (and `P̂`, `Q̂`), the γ bound, the ZOH spectral radii of
//! the laws' linear parts and their largest stable periods, `‖M⁻¹‖_∞`, and
//! the quadratic forms behind `k₁`, `k₂` (eq. 30).
//!
//! This module knows no control law: it is the linear algebra that the
//! theorem checks in `shoal-consensus` (one beside each law) are built from.
//!
//! # The maths
//!
//! All blocks of `P = ½[[M², γM], [γM, M]]` and
//! `Q = [[γM², (αγ/2)M²], [(αγ/2)M², αM² − γM]]` are polynomials in `M`, so
//! for each eigenvalue `λ` of `M` the spectra of `P` and `Q` are those of the
//! 2×2 matrices `P_λ = ½[[λ², γλ], [γλ, λ]]` (`> 0 ⇔ γ² < λ`) and
//! `Q_λ = [[γλ², αγλ²/2], [αγλ²/2, αλ² − γλ]]` (`> 0 ⇔ γ < 4αλ/(4 + α²λ)`),
//! both bounds increasing in `λ`, whence
//! `γ_max = min{ √λ_min, 4αλ_min/(4 + α²λ_min) }` ([`gamma_max`]). With `p`
//! stacked coordinates the matrices are `P ⊗ I_p`, `Q ⊗ I_p` (same
//! eigenvalues). `P̂ = ½[[M̂, γI], [γI, I]]` and
//! `Q̂ = [[γM̂, (αγ/2)M̂], [(αγ/2)M̂, αM̂ − γI]]` likewise.
//!
//! **ZOH** (docs/theory.md §6). Second order (`u = −λη − αλv` per
//! eigenvalue): `Φ_λ = [[1 − h²λ/2, h − αλh²/2], [−hλ, 1 − αλh]]`,
//! `tr Φ_λ = 2 − αλh − h²λ/2`, `det Φ_λ = 1 − αλh + h²λ/2`. The Jury test
//! gives `1 − tr + det = h²λ > 0` always, `1 + tr + det = 4 − 2αλh > 0 ⇔
//! h < 2/(αλ)`, `det < 1 ⇔ h < 2α`, and `det > −1` is implied by the first
//! (the smaller root of `λh²/2 − αλh + 2` is at least `2/(αλ)`). So the
//! largest stable period is, in closed form,
//! `h_max = min{ 2α, 2/(α λ_max) }`. First order (`u = −αλη`):
//! `Φ_λ = 1 − αλh`, stable iff `h < 2/(αλ_max)`. With `α = 0`,
//! `det Φ_λ = 1 + h²λ/2 > 1` at every `h > 0`.
//!
//! # Not guaranteed
//! For graphs larger than [`crate::spectrum::DENSE_LIMIT`] only `λ_min` and
//! `λ_max` are known; [`SpectralData::range_of`] then evaluates on a grid
//! over `[λ_min, λ_max]` (an outer estimate of the extreme eigenvalues of
//! `P`, `Q` and of the ZOH spectral radius).

use crate::graph::Graph;
use crate::spectrum::{self, Extremes, SpectrumError};
use faer::{Mat, Side};

/// `λ_min(M)` alone with its interval ([`spectrum::lambda_min`]), taken
/// from the analysis of the same graph ([`SpectralData::of`]) when one was
/// made in this process: what a run's connectivity records need, without a
/// second eigen-solve of the graph `check` analysed.
pub fn lambda_min(g: &Graph) -> Result<(f64, spectrum::Interval), SpectrumError> {
    // The analysis computes λ_min the same way (bit for bit) except
    // between the two dense limits, where it is dense and this iterative.
    if g.n() <= spectrum::DENSE_EXTREMES_LIMIT || g.n() > spectrum::DENSE_LIMIT {
        let analysed = crate::cache::peek::<Result<SpectralData, SpectrumError>>(
            &g.fingerprint(),
            SpectralData::CACHE_KIND,
        );
        if let Some(Ok(s)) = analysed {
            return Ok((s.extremes.lambda_min, s.extremes.min_interval));
        }
    }
    spectrum::lambda_min(g)
}

/// Spectral information: extremes always, every eigenvalue when dense.
#[derive(Debug, Clone)]
pub struct SpectralData {
    /// Extreme eigenvalues.
    pub extremes: Extremes,
    /// All eigenvalues (ascending) when the graph is small enough.
    pub eigenvalues: Option<Vec<f64>>,
}

impl SpectralData {
    /// What [`crate::cache`] files it under.
    pub(crate) const CACHE_KIND: &'static str = "spectral data";

    /// Computes the spectrum (dense up to [`spectrum::DENSE_LIMIT`]), once
    /// per graph ([`crate::cache`]).
    pub fn of(g: &Graph) -> Result<Self, SpectrumError> {
        let key = g.fingerprint();
        crate::cache::memo(&key, Self::CACHE_KIND, || Self::compute(g))
    }

    fn compute(g: &Graph) -> Result<Self, SpectrumError> {
        if g.n() <= spectrum::DENSE_LIMIT {
            let ev = spectrum::dense_eigenvalues(g)?;
            Ok(Self {
                extremes: Extremes::dense(&ev),
                eigenvalues: Some(ev),
            })
        } else {
            Ok(Self {
                extremes: spectrum::extremes_iterative(g)?,
                eigenvalues: None,
            })
        }
    }

    /// The same spectrum with `λ_min` moved to `min_at` and `λ_max` to
    /// `max_at` (ends of their intervals, as a check at the interval's ends
    /// reads it: the extremes and, when every eigenvalue is known, the
    /// first and last of them; the rest kept between them).
    pub fn with_extremes_at(&self, min_at: f64, max_at: f64) -> Self {
        let mut out = self.clone();
        out.extremes.lambda_min = min_at;
        out.extremes.lambda_max = max_at;
        if let Some(ev) = out.eigenvalues.as_mut() {
            // One follower: its one eigenvalue is both extremes (the last
            // assignment wins; the two ends coincide to the interval).
            let n = ev.len();
            if n >= 2 {
                for v in &mut ev[1..n - 1] {
                    *v = v.clamp(min_at, max_at);
                }
            }
            if n >= 1 {
                ev[0] = min_at;
                ev[n - 1] = max_at;
            }
        }
        out
    }

    /// `(min, max)` of `f(λ)` over the spectrum (or over a grid on
    /// `[λ_min, λ_max]` when only the extremes are known).
    pub fn range_of(&self, f: impl Fn(f64) -> f64) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        let mut visit = |l: f64| {
            let v = f(l);
            lo = lo.min(v);
            hi = hi.max(v);
        };
        match &self.eigenvalues {
            Some(ev) => ev.iter().for_each(|&l| visit(l.max(0.0))),
            None => {
                let (a, b) = (self.extremes.lambda_min, self.extremes.lambda_max);
                const K: usize = 512;
                for k in 0..=K {
                    visit(a + (b - a) * k as f64 / K as f64);
                }
            }
        }
        (lo, hi)
    }
}

/// `γ_max(α, λ_min) = min{ √λ_min, 4αλ_min/(4 + α²λ_min) }` (docs/theory.md §2, law B).
pub fn gamma_max(alpha: f64, lambda_min: f64) -> f64 {
    let l = lambda_min.max(0.0);
    l.sqrt().min(4.0 * alpha * l / (4.0 + alpha * alpha * l))
}

/// Eigenvalues `(min, max)` of the symmetric 2×2 matrix `[[a, b], [b, c]]`.
pub fn sym2_eigs(a: f64, b: f64, c: f64) -> (f64, f64) {
    let m = 0.5 * (a + c);
    let r = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    (m - r, m + r)
}

/// Eigenvalues of `P_λ = ½[[λ², γλ], [γλ, λ]]` (law B).
pub fn p_lambda(lambda: f64, gamma: f64) -> (f64, f64) {
    sym2_eigs(0.5 * lambda * lambda, 0.5 * gamma * lambda, 0.5 * lambda)
}

/// Eigenvalues of `Q_λ = [[γλ², αγλ²/2], [αγλ²/2, αλ² − γλ]]` (law B).
pub fn q_lambda(lambda: f64, alpha: f64, gamma: f64) -> (f64, f64) {
    let l2 = lambda * lambda;
    sym2_eigs(
        gamma * l2,
        0.5 * alpha * gamma * l2,
        alpha * l2 - gamma * lambda,
    )
}

/// Eigenvalues of `P̂_λ = ½[[λ, γ], [γ, 1]]` (law S).
pub fn p_hat_lambda(lambda: f64, gamma: f64) -> (f64, f64) {
    sym2_eigs(0.5 * lambda, 0.5 * gamma, 0.5)
}

/// Eigenvalues of `Q̂_λ = [[γλ, αγλ/2], [αγλ/2, αλ − γ]]` (law S).
pub fn q_hat_lambda(lambda: f64, alpha: f64, gamma: f64) -> (f64, f64) {
    sym2_eigs(
        gamma * lambda,
        0.5 * alpha * gamma * lambda,
        alpha * lambda - gamma,
    )
}

fn kron_blocks(m: &Mat<f64>, blocks: [[(f64, f64, f64); 2]; 2]) -> Mat<f64> {
    // Each block is c2·M² + c1·M + c0·I.
    let n = m.nrows();
    let m2 = m * m;
    Mat::from_fn(2 * n, 2 * n, |r, c| {
        let (bi, i) = (r / n, r % n);
        let (bj, j) = (c / n, c % n);
        let (c2, c1, c0) = blocks[bi][bj];
        c2 * m2[(i, j)] + c1 * m[(i, j)] + if i == j { c0 } else { 0.0 }
    })
}

/// Dense `P = ½[[M², γM], [γM, M]]` (2n × 2n), for cross-checks on small graphs.
pub fn p_dense(g: &Graph, gamma: f64) -> Mat<f64> {
    let m = g.m_dense();
    kron_blocks(
        &m,
        [
            [(0.5, 0.0, 0.0), (0.0, 0.5 * gamma, 0.0)],
            [(0.0, 0.5 * gamma, 0.0), (0.0, 0.5, 0.0)],
        ],
    )
}

/// Dense `Q = [[γM², (αγ/2)M²], [(αγ/2)M², αM² − γM]]` (2n × 2n).
pub fn q_dense(g: &Graph, alpha: f64, gamma: f64) -> Mat<f64> {
    let m = g.m_dense();
    let off = (0.5 * alpha * gamma, 0.0, 0.0);
    kron_blocks(&m, [[(gamma, 0.0, 0.0), off], [off, (alpha, -gamma, 0.0)]])
}

/// Smallest and largest eigenvalue of a dense symmetric matrix.
pub fn dense_extremes(a: &Mat<f64>) -> Result<(f64, f64), SpectrumError> {
    let ev = a
        .self_adjoint_eigenvalues(Side::Lower)
        .map_err(|_| SpectrumError::Dense)?;
    Ok((ev[0], ev[ev.len() - 1]))
}

/// Spectral radius of the second-order ZOH matrix `Φ_λ` (docs/theory.md §6).
pub fn zoh_radius_second_order(lambda: f64, alpha: f64, h: f64) -> f64 {
    zoh_radius_gains(lambda, alpha * lambda, h)
}

/// Spectral radius of the ZOH-sampled mode `ẍ = −k_p x − k_v ẋ` at period
/// `h` (docs/theory.md §6 with general gains, §10: a boundary layer
/// `sat(x/ε)` makes a law linear inside the layer with larger gains):
/// `Φ = [[1 − h²k_p/2, h − k_v h²/2], [−h k_p, 1 − k_v h]]`.
pub fn zoh_radius_gains(kp: f64, kv: f64, h: f64) -> f64 {
    let tr = 2.0 - kv * h - 0.5 * h * h * kp;
    let det = 1.0 - kv * h + 0.5 * h * h * kp;
    let disc = tr * tr - 4.0 * det;
    if disc < 0.0 {
        det.sqrt()
    } else {
        let s = disc.sqrt();
        (0.5 * (tr + s)).abs().max((0.5 * (tr - s)).abs())
    }
}

/// Largest stable period of [`zoh_radius_gains`]' map: the Jury test gives
/// `h²k_p > 0`, `h < 2/k_v` and `det < 1 ⇔ h < 2k_v/k_p` (`det > −1` is
/// implied: the smaller root of `k_p h²/2 − k_v h + 2` is at least `2/k_v`),
/// so `min{2/k_v, 2k_v/k_p}`; `None` for `k_v ≤ 0` (never stable).
pub fn max_stable_h_gains(kp: f64, kv: f64) -> Option<f64> {
    (kv > 0.0).then(|| {
        let by_det = if kp > 0.0 {
            2.0 * kv / kp
        } else {
            f64::INFINITY
        };
        (2.0 / kv).min(by_det)
    })
}

/// Decay rate (1/s) of the slowest continuous-time mode of the linear
/// part `ẍ = −λx − αλẋ` at eigenvalue `λ`: the roots of `s² + αλs + λ`
/// have real part `−αλ/2` while complex (`α²λ < 4`), else the slower real
/// root `−(αλ − √(α²λ² − 4λ))/2`.
pub fn slowest_rate_second_order(lambda: f64, alpha: f64) -> f64 {
    let (b, c) = (alpha * lambda, lambda);
    let disc = b * b - 4.0 * c;
    if disc < 0.0 {
        0.5 * b
    } else {
        // (b − √disc)/2 written without cancellation: 2c/(b + √disc).
        2.0 * c / (b + disc.sqrt())
    }
}

/// Spectral radius `|1 − αλh|` of the first-order ZOH map.
pub fn zoh_radius_first_order(lambda: f64, alpha: f64, h: f64) -> f64 {
    (1.0 - alpha * lambda * h).abs()
}

/// Largest stable period of the second-order linear part:
/// `min{2α, 2/(αλ_max)}` (`None` for α ≤ 0: never stable).
pub fn max_stable_h_second_order(lambda_max: f64, alpha: f64) -> Option<f64> {
    (alpha > 0.0).then(|| (2.0 * alpha).min(2.0 / (alpha * lambda_max.max(f64::MIN_POSITIVE))))
}

/// Largest stable period of the first-order linear part: `2/(αλ_max)`.
pub fn max_stable_h_first_order(lambda_max: f64, alpha: f64) -> Option<f64> {
    (alpha > 0.0).then(|| 2.0 / (alpha * lambda_max.max(f64::MIN_POSITIVE)))
}

/// `max_i (M⁻¹𝟙)_i`, the ∞-norm of `M⁻¹` (entry-wise non-negative). `None`
/// when `M` is singular.
pub fn m_inv_row_sum_max(g: &Graph) -> Option<f64> {
    spectrum::m_inv_ones_max(g)
}

/// `xᵀ M y` (one coordinate; sparse mat-vec, allocates one vector).
pub fn m_form(g: &Graph, x: &[f64], y: &[f64]) -> f64 {
    let mut my = vec![0.0; g.n()];
    g.m_mul(y, &mut my);
    x.iter().zip(&my).map(|(a, b)| a * b).sum()
}

/// `xᵀ P x` for law B's `P = ½[[M², γM], [γM, M]]` at `x = [η̃; ṽ]`, summed
/// over coordinates (`eta[c]`, `vel[c]` are coordinate `c` of every
/// follower): `½‖Mη̃‖² + ½ṽᵀMṽ + γη̃ᵀMṽ`, the `V(0)` of eq. 30's `k₁`.
pub fn p_form(g: &Graph, gamma: f64, eta: &[Vec<f64>], vel: &[Vec<f64>]) -> f64 {
    let mut v0 = 0.0;
    for (e, v) in eta.iter().zip(vel) {
        let mut me = vec![0.0; g.n()];
        g.m_mul(e, &mut me);
        v0 += 0.5 * me.iter().map(|x| x * x).sum::<f64>()
            + 0.5 * m_form(g, v, v)
            + gamma * m_form(g, e, v);
    }
    v0
}

/// Eq. 30's rate and constant: `k₂ = λ_min(Q)/(2λ_max(P))` and
/// `k₁ = √(V(0)/λ_min(P))` (`V(0) = x(0)ᵀPx(0)`, negative rounding clipped).
pub fn exponential_bound(p_min: f64, p_max: f64, q_min: f64, v0: f64) -> (f64, f64) {
    ((v0.max(0.0) / p_min).sqrt(), q_min / (2.0 * p_max))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generators;

    #[test]
    fn one_follower_spectra_move_to_their_interval_ends() {
        // A single follower (a 1-node path) once panicked here.
        let g = generators::path(1, 1.0, vec![0.5]).unwrap();
        let s = SpectralData::of(&g).unwrap();
        let moved = s.with_extremes_at(0.5 - 1e-12, 0.5 + 1e-12);
        assert_eq!(moved.eigenvalues.as_deref(), Some(&[0.5 + 1e-12][..]));
        assert_eq!(moved.extremes.lambda_min, 0.5 - 1e-12);
    }

    #[test]
    fn p_form_equals_dense_quadratic_form() {
        let g = generators::ring(5, 1.0, vec![4.0, 6.0, 8.0, 10.0, 12.0]).unwrap();
        let eta = vec![vec![1.0, -2.0, 0.0, 3.0, 1.0]];
        let vel = vec![vec![0.5, 0.0, -1.0, 0.0, 2.0]];
        let p = p_dense(&g, 0.7);
        let x: Vec<f64> = eta[0].iter().chain(&vel[0]).copied().collect();
        let mut dense = 0.0;
        for r in 0..10 {
            for c in 0..10 {
                dense += x[r] * p[(r, c)] * x[c];
            }
        }
        assert!((p_form(&g, 0.7, &eta, &vel) - dense).abs() < 1e-9 * dense.abs());
    }

    #[test]
    fn exponential_bound_formulas() {
        let (k1, k2) = exponential_bound(2.0, 8.0, 4.0, 18.0);
        assert_eq!((k1, k2), (3.0, 0.25));
        assert_eq!(exponential_bound(2.0, 8.0, 4.0, -1e-18).0, 0.0);
    }
}
