//! Spectra of `M = L + diag(a_i0)`: dense (faer) for analysis-sized graphs,
//! bisection on sparse Cholesky factorisations (faer) for large ones. Every
//! extreme eigenvalue comes with an [`Interval`] that holds it.
//!
//! * Dense: `M` is assembled (O(n²) memory) and all eigenvalues come from
//!   faer's self-adjoint eigensolver (interval: its backward error bound).
//! * Iterative ([`extremes_iterative`]): `λ_max` bracketed by tests on the
//!   inertia of `σI − M` (a Cholesky factorisation exists exactly when every
//!   eigenvalue is below σ) around a Lanczos seed; `λ_min` by the
//!   Collatz–Wielandt interval of inverse iterates through one sparse
//!   Cholesky factor of `M` ([`crate::collatz`]: rigorous for any positive
//!   vector, since `M` is an M-matrix), with the same inertia tests on
//!   `M − σI` as fallback where that interval stays wide. The symbolic
//!   analysis is done once and the two extremes are searched in parallel.
//!   It replaced shift-invert Lanczos, which ran to its 1000-step budget on
//!   the clustered spectrum of a 10⁵ ring (12.7 s) and gave a Ritz value
//!   with no bound on its error. Stated accuracy: `λ_min` to
//!   [`LAMBDA_MIN_REL_TOL`] or the tests' rounding allowance `2n·ε·‖M‖∞`,
//!   whichever is wider (a 10⁵ radius graph: 3e-6 relative), `λ_max` to
//!   [`LAMBDA_MAX_REL_TOL`] relative where [`TESTS_PER_EXTREME`]
//!   factorisations reach it, or [`RESCUE_TESTS`] more when the seed misled
//!   (wider, and reported, where they do not; plus
//!   the rounding allowance `n·ε·‖M‖∞`). No n×n storage anywhere. When some
//!   component cannot reach the leader, `M` is singular and `λ_min = 0`
//!   exactly (the component's indicator vector is in the kernel), so no
//!   iteration is needed.
//!
//! **The one dense-vs-iterative policy.** When every eigenvalue is wanted
//! (the analysis before a run, `algebra::SpectralData`), dense up to
//! [`DENSE_LIMIT`] followers; when only the extremes are wanted
//! ([`extremes`], e.g. `λ_min(M̂)` along a run), dense up to
//! [`DENSE_EXTREMES_LIMIT`], where the O(n³) decomposition is still faster
//! than the sparse iteration, iterative above. The two methods agree within
//! the iterative intervals on random graphs of up to 2000 nodes (tested).
//!
//! Each analysis is computed once per graph and process ([`crate::cache`]).
//! The conditions built on these values are evaluated at both ends of
//! each interval (`shoal_consensus::Theorem::check`): one whose verdict
//! changes inside is reported undecided.

use crate::graph::Graph;
pub use crate::interval::Interval;
use faer::sparse::linalg::solvers::Llt;
use faer::{Mat, Side};
use lanczos::lanczos_ritz;

mod lanczos;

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
    /// Bisection on the inertia of sparse Cholesky factorisations
    /// ([`extremes_iterative`]).
    Iterative,
}

/// The extreme eigenvalues of `M`, each with an interval that holds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremes {
    /// `λ_min(M)` (0 when some component cannot reach the leader).
    pub lambda_min: f64,
    /// `λ_max(M)`.
    pub lambda_max: f64,
    /// Where `λ_min(M)` lies for certain.
    pub min_interval: Interval,
    /// Where `λ_max(M)` lies for certain.
    pub max_interval: Interval,
    /// How they were computed.
    pub method: Method,
}

impl Extremes {
    /// The extremes of `k·M` (`k > 0`), intervals scaled with them.
    pub fn scaled(&self, k: f64) -> Self {
        let iv = |i: Interval| Interval {
            lo: k * i.lo,
            hi: k * i.hi,
        };
        Self {
            lambda_min: k * self.lambda_min,
            lambda_max: k * self.lambda_max,
            min_interval: iv(self.min_interval),
            max_interval: iv(self.max_interval),
            method: self.method,
        }
    }

    /// From a dense eigendecomposition: backward stable, so each eigenvalue
    /// is within `c·n·ε·‖M‖` of the computed one; `c = 16` is allowed.
    pub fn dense(ev: &[f64]) -> Self {
        let n = ev.len();
        let (lo, hi) = (ev[0].max(0.0), ev[n - 1]);
        let delta = 16.0 * n as f64 * f64::EPSILON * hi.abs().max(lo.abs());
        Self {
            lambda_min: lo,
            lambda_max: hi,
            min_interval: Interval::around(lo, delta),
            max_interval: Interval::around(hi, delta),
            method: Method::Dense,
        }
    }
}

/// Why a spectrum could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpectrumError {
    /// The dense eigensolver did not converge.
    #[error("dense eigensolver did not converge")]
    Dense,
    /// The sparse factorisation could not be set up.
    #[error("sparse eigenvalue bracketing failed at the {which} (n = {n})")]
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
        Ok(Extremes::dense(&ev))
    } else {
        extremes_iterative(g)
    }
}

/// Relative width to which [`extremes_iterative`] brackets `λ_min` at best:
/// inverse iteration stops once its Collatz–Wielandt interval is this
/// narrow or as narrow as the `2n·ε·‖M‖∞` a Cholesky test must allow,
/// whichever is wider; only where it stalls above both do tests narrow it.
pub const LAMBDA_MIN_REL_TOL: f64 = 1e-8;

/// Relative width to which [`extremes_iterative`] brackets `λ_max`: it
/// enters only the sampled-data bounds (`h_max = 2/(α λ_max)`) and
/// `λ_max(P)`, where 0.1 % of a period is far finer than any period is
/// chosen; a condition whose threshold falls inside the interval is
/// reported undecided. Plain Lanczos converges slowly on a clustered top
/// of the spectrum (a 10⁵ radius graph: 300 steps for 1e-4, 140 for 1e-3),
/// and λ_max's seed is the analysis's longest single task.
pub const LAMBDA_MAX_REL_TOL: f64 = 1e-3;

/// `a·M + s·I` for varying `s`, with the symbolic Cholesky factorisation of
/// its pattern computed once: each positive-definiteness test is one
/// numeric factorisation.
#[derive(Clone)]
struct Shifted {
    mat: faer::sparse::SparseColMat<usize, f64>,
    orig: Vec<f64>,
    diag: Vec<usize>,
    symbolic: faer::sparse::linalg::solvers::SymbolicLlt<usize>,
}

impl Shifted {
    fn new(g: &Graph) -> Option<Self> {
        let mat = g.m_sparse();
        let (cp, ri) = (mat.symbolic().col_ptr(), mat.symbolic().row_idx());
        let mut diag = Vec::with_capacity(g.n());
        for j in 0..g.n() {
            diag.push((cp[j]..cp[j + 1]).find(|&k| ri[k] == j)?);
        }
        let symbolic =
            faer::sparse::linalg::solvers::SymbolicLlt::try_new(mat.symbolic(), Side::Lower)
                .ok()?;
        let orig = mat.val().to_vec();
        Some(Self {
            mat,
            orig,
            diag,
            symbolic,
        })
    }

    /// Whether `a·M + s·I` is positive definite (its Cholesky factorisation
    /// exists; Sylvester's law of inertia: no eigenvalue of `a·M` is at or
    /// below `−s`).
    fn positive_definite(&mut self, a: f64, s: f64) -> bool {
        self.factor(a, s).is_some()
    }

    /// The Cholesky factor of `a·M + s·I`, if it is positive definite.
    fn factor(&mut self, a: f64, s: f64) -> Option<Llt<usize, f64>> {
        let val = self.mat.val_mut();
        for (v, o) in val.iter_mut().zip(&self.orig) {
            *v = a * o;
        }
        for &k in &self.diag {
            val[k] += s;
        }
        faer::sparse::linalg::solvers::Llt::try_new_with_symbolic(
            self.symbolic.clone(),
            self.mat.as_ref(),
            Side::Lower,
        )
        .ok()
    }
}

/// Most Lanczos steps that seed each bracket: a mat-vec (λ_max) or a pair
/// of triangular solves (λ_min) costs far less than the factorisation each
/// bracketing test needs, so a good seed pays for itself.
const SEED_STEPS: usize = 300;

/// Most shift-invert Lanczos steps seeding λ_min: each is a pair of
/// triangular solves with the Cholesky factor, dearer than a mat-vec.
const SHIFT_INVERT_SEED_STEPS: usize = 10;

/// Most inverse-iteration steps (each a pair of triangular solves and one
/// mat-vec) for λ_min's Collatz–Wielandt interval: where λ_min is well
/// separated each step narrows it by the ratio λ_min/λ_2 (a 10⁵ radius
/// graph reaches 1e-8 in five), and it stops as soon as one no longer
/// halves it.
const INVERSE_ITERATION_STEPS: usize = 12;

/// Factorisations allowed per extreme eigenvalue: each costs about as much
/// as hundreds of Lanczos steps on a 2-D neighbourhood graph.
pub const TESTS_PER_EXTREME: usize = 4;

/// Further factorisations allowed when the seed misled (its first test was
/// not beyond the eigenvalue): the step-out then leaves a bracket of at
/// most a factor 100 in distance, which a few geometric and at most seven
/// arithmetic halvings bring to 1e-3 relative. Rare (a close pair at the
/// top of the spectrum, tested); costs up to eight more factorisations.
pub const RESCUE_TESTS: usize = 8;

/// Narrows `[near, far]` (or `[far, near]`) around an eigenvalue known to
/// lie between them: `near` is a bound from the Lanczos seed's side, `far`
/// a rigorous bound on the other; `beyond(σ)` holds exactly when σ lies
/// past the eigenvalue on `far`'s side. Steps out from `near` by relative
/// distances `first`, 100·`first`, … (one test each, stopping at the first
/// σ beyond), then bisects the distance from `near` (geometrically while
/// the step-out left its order of magnitude open, i.e. the bracket of
/// distances excludes 0 and spans more than a factor 4), within
/// [`TESTS_PER_EXTREME`] tests and down to relative width `tol`. When the
/// first test is not beyond, the seed misled (e.g. Lanczos converged to the
/// second eigenvalue of a close pair and its residual, a bound on the
/// distance to *some* eigenvalue, said nothing about the extreme one) and
/// [`RESCUE_TESTS`] more are allowed, enough to reach `tol` from any
/// bracket the step-out leaves. Returns the final `(near, far)`.
fn narrow(
    mut beyond: impl FnMut(f64) -> bool,
    near: f64,
    far: f64,
    first: f64,
    tol: f64,
) -> (f64, f64) {
    let (mut near, mut far) = (near, far);
    let up = far > near;
    let start = near;
    let at = |d: f64| if up { start + d } else { start - d };
    let past = |s: f64, far: f64| if up { s >= far } else { s <= far };
    let mut tests = 0;
    let mut budget = TESTS_PER_EXTREME;
    let mut rho = first.max(tol);
    while tests < budget && start > 0.0 {
        let s = at(rho * start);
        if past(s, far) || !(s > 0.0) {
            break;
        }
        tests += 1;
        if beyond(s) {
            far = s;
            break;
        }
        if tests == 1 {
            budget += RESCUE_TESTS;
        }
        near = s;
        rho *= 100.0;
    }
    while tests < budget && (far - near).abs() > tol * far.abs().max(near.abs()) {
        let d_near = (near - start).abs();
        let d_far = (far - start).abs();
        let d = if d_near > 0.0 && d_far > 4.0 * d_near {
            (d_near * d_far).sqrt()
        } else {
            0.5 * (d_near + d_far)
        };
        let mid = at(d);
        let (a, b) = (near.min(far), near.max(far));
        if mid <= a || mid >= b {
            break;
        }
        tests += 1;
        if beyond(mid) {
            far = mid;
        } else {
            near = mid;
        }
    }
    (near, far)
}

/// Extreme eigenvalues of a large sparse `M` without any n×n storage, each
/// in an interval that holds it.
///
/// * λ_max: tests of positive definiteness around a Lanczos seed —
///   `λ_max(M) < σ` exactly when `σI − M` has a Cholesky factorisation
///   (Sylvester's law of inertia). Ritz values lie in the spectrum, so the
///   seed bounds λ_max from below; a short search moves the upper end down
///   from Gershgorin's bound with at most [`TESTS_PER_EXTREME`]
///   factorisations.
/// * λ_min: inverse iteration from `M⁻¹𝟙` through one sparse Cholesky
///   factor of `M`, every iterate giving a rigorous Collatz–Wielandt
///   interval ([`crate::collatz`]; no test factorisation). Where it stalls
///   wide (λ_min nearly degenerate) the old way takes over inside that
///   interval: a shift-invert Lanczos seed (an upper bound) and tests
///   `λ_min(M) > σ` ⇔ `M − σI` has a Cholesky factorisation.
///
/// Every factorisation is numeric only, on a symbolic analysis done once
/// (fill-reducing ordering; O(n) for rings and paths). The intervals are as
/// narrow as the stated accuracies when the seeds are good and wider where
/// the budget runs out first; each is reported, never hidden (a 10⁵ radius
/// graph: λ_min to 3e-6, λ_max to 1e-3 relative). The value given for
/// λ_max is the seed's side of the interval, for λ_min the Rayleigh
/// quotient of the last iterate (inside its interval).
///
/// Not guaranteed beyond rounding: a floating-point Cholesky of a matrix
/// within about `n·ε·‖M‖` of singular may succeed or fail either way, so
/// every interval from tests is widened by `δ = n·ε·‖M‖∞` (Gershgorin's
/// bound on `‖M‖`); the Collatz–Wielandt interval carries its own, smaller
/// allowance. When some component cannot reach the leader, `M` is singular
/// and `λ_min = 0` exactly.
pub fn extremes_iterative(g: &Graph) -> Result<Extremes, SpectrumError> {
    // Two phases of two independent halves, one per core, so that neither
    // core waits long: first λ_max's Lanczos seed (mat-vecs only) beside
    // the symbolic analysis and the factor of M; then λ_max's tests (on
    // its own copy of the shifted matrix; the symbolic analysis is shared)
    // beside λ_min's inverse iteration through that factor.
    let (max_seed, bracketing) = rayon::join(
        || lambda_max_seed(g),
        || -> Result<_, SpectrumError> {
            let mut b = Bracketing::new(g)?;
            let factor = b.factor_m(g);
            Ok((b, factor))
        },
    );
    let (mut lo, factor) = bracketing?;
    let mut hi = lo.clone();
    let ((lambda_max, max_interval), (lambda_min, min_interval)) = rayon::join(
        || hi.lambda_max_from(max_seed),
        || {
            let seed = lo.lambda_min_seed(g, factor);
            lo.lambda_min_from(g, seed)
        },
    );
    Ok(Extremes {
        lambda_min,
        lambda_max,
        min_interval,
        max_interval,
        method: Method::Iterative,
    })
}

/// `λ_min(M)` alone with its interval, by the one dense-vs-iterative policy
/// of [`extremes`], computed once per graph ([`crate::cache`]);
/// [`crate::algebra::lambda_min`] takes it from the analysis of the same
/// graph when one was made in this process.
pub fn lambda_min(g: &Graph) -> Result<(f64, Interval), SpectrumError> {
    crate::cache::memo(&g.fingerprint(), "lambda_min", || lambda_min_uncached(g))
}

fn lambda_min_uncached(g: &Graph) -> Result<(f64, Interval), SpectrumError> {
    if g.n() <= DENSE_EXTREMES_LIMIT {
        let e = extremes(g)?;
        return Ok((e.lambda_min, e.min_interval));
    }
    if !g.leader_reaches_all() {
        return Ok((0.0, Interval { lo: 0.0, hi: 0.0 }));
    }
    let mut b = Bracketing::new(g)?;
    let factor = b.factor_m(g);
    let seed = b.lambda_min_seed(g, factor);
    Ok(b.lambda_min_from(g, seed))
}

/// Gershgorin's bounds and the diagonal's range of `M`:
/// `(gersh_lo, gersh_hi, diag_lo, diag_hi)`.
fn bounds(g: &Graph) -> (f64, f64, f64, f64) {
    let (mut glo, mut ghi, mut dlo, mut dhi) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for i in 0..g.n() {
        let d = g.m_diag(i);
        let r: f64 = g.row_weights(i).iter().map(|w| w.abs()).sum();
        glo = glo.min(d - r);
        ghi = ghi.max(d + r);
        dlo = dlo.min(d);
        dhi = dhi.max(d);
    }
    (glo, ghi, dlo, dhi)
}

/// λ_max's Lanczos seed on `M`: a Ritz value (a lower bound, to rounding)
/// and its residual, stopped once one test at the residual would meet the
/// tolerance. Needs no factorisation, so it runs beside the symbolic
/// analysis.
fn lambda_max_seed(g: &Graph) -> (f64, f64) {
    let (_, gersh_hi, _, _) = bounds(g);
    lanczos_ritz(
        g.n(),
        SEED_STEPS,
        10,
        0.5 * LAMBDA_MAX_REL_TOL,
        gersh_hi,
        None,
        |x, y| g.m_mul(x, y),
    )
}

/// The rigorous start bounds, the rounding allowance and the shifted
/// matrix of one graph.
#[derive(Clone)]
struct Bracketing {
    sh: Shifted,
    gersh_lo: f64,
    gersh_hi: f64,
    diag_lo: f64,
    diag_hi: f64,
    delta: f64,
}

impl Bracketing {
    fn new(g: &Graph) -> Result<Self, SpectrumError> {
        let n = g.n();
        let mut b = Self {
            sh: Shifted::new(g).ok_or(SpectrumError::Lanczos {
                which: "symbolic factorisation",
                n,
            })?,
            gersh_lo: f64::INFINITY,
            gersh_hi: 0.0,
            diag_lo: f64::INFINITY,
            diag_hi: 0.0,
            delta: 0.0,
        };
        (b.gersh_lo, b.gersh_hi, b.diag_lo, b.diag_hi) = bounds(g);
        b.delta = n as f64 * f64::EPSILON * b.gersh_hi;
        Ok(b)
    }

    /// λ_max ∈ [max M_ii, Gershgorin]; σ > λ_max ⇔ σI − M is positive
    /// definite. Seeded by Lanczos on `M` ([`lambda_max_seed`]: the Ritz
    /// value and its residual).
    fn lambda_max_from(&mut self, (seed, residual): (f64, f64)) -> (f64, Interval) {
        let near = if seed.is_finite() {
            seed.clamp(self.diag_hi, self.gersh_hi)
        } else {
            self.diag_hi
        };
        let sh = &mut self.sh;
        // First test one residual above the seed: usually already above
        // λ_max, so the tests left bisect a bracket that starts narrow.
        let first = if residual.is_finite() && near > 0.0 {
            (residual / near).min(1e-2)
        } else {
            LAMBDA_MAX_REL_TOL
        };
        let (lo, hi) = narrow(
            |s| sh.positive_definite(-1.0, s),
            near,
            self.gersh_hi,
            first,
            LAMBDA_MAX_REL_TOL,
        );
        // The value is the interval's seed side: a Ritz value, far more
        // accurate than the interval's width on a clustered extreme.
        (
            lo,
            Interval {
                lo: lo - self.delta,
                hi: hi + self.delta,
            },
        )
    }

    /// The Cholesky factor of `M` itself, on the symbolic analysis already
    /// done (`None` when some component cannot reach the leader, or `M` is
    /// not positive definite).
    fn factor_m(&mut self, g: &Graph) -> Option<Llt<usize, f64>> {
        if !g.leader_reaches_all() {
            return None;
        }
        self.sh.factor(1.0, 0.0)
    }

    /// λ_min's seed, through the sparse Cholesky factor of `M`: inverse
    /// iteration from `M⁻¹𝟙` with the rigorous Collatz–Wielandt interval of
    /// every iterate ([`crate::collatz`]; one mat-vec each), and — only when
    /// that interval stays wider than the tests could make it — the old
    /// seed, `1/(top Ritz value of M⁻¹)` by shift-invert Lanczos from `𝟙`
    /// (an upper bound of λ_min, to rounding). NaN when `M` is not positive
    /// definite or some component cannot reach the leader. Files
    /// `max_i (M⁻¹𝟙)_i` from the same factor.
    fn lambda_min_seed(&self, g: &Graph, factor: Option<Llt<usize, f64>>) -> MinSeed {
        use faer::linalg::solvers::Solve;
        let (true, Some(llt)) = (g.leader_reaches_all(), factor) else {
            return MinSeed {
                value: f64::NAN,
                bounds: None,
            };
        };
        let n = g.n();
        let mut col = Mat::<f64>::from_fn(n, 1, |_, _| 1.0);
        let mut solve = |x: &[f64], y: &mut [f64]| {
            for i in 0..n {
                col[(i, 0)] = x[i];
            }
            llt.solve_in_place(col.as_mut());
            for i in 0..n {
                y[i] = col[(i, 0)];
            }
        };
        // The same factorisation [`solve_m`] would make: M⁻¹𝟙 comes with it
        // (laws S and C need it next).
        let mut ones = vec![0.0; n];
        solve(&vec![1.0; n], &mut ones);
        let key = g.fingerprint();
        crate::cache::memo(&key, M_INV_ONES_MAX, || {
            Some(max_entry(ones.iter().copied()))
        });
        // Inverse iteration: M⁻¹ is entrywise positive (M is a nonsingular
        // M-matrix on a leader-connected graph), so every iterate is a
        // positive vector whose Collatz–Wielandt interval holds λ_min; the
        // intervals of successive iterates are intersected. It stops once
        // the interval is as narrow as tests could make it, or when an
        // iterate no longer halves its width (λ_min nearly degenerate, or
        // rounding reached).
        let mut x: Vec<f64> = ones.clone();
        let mut next = vec![0.0; n];
        let mut mx = vec![0.0; n];
        let mut best: Option<(f64, Interval)> = None;
        for step in 0..INVERSE_ITERATION_STEPS {
            let top = max_entry(x.iter().copied());
            if !(top.is_finite() && top > 0.0) {
                break;
            }
            x.iter_mut().for_each(|v| *v /= top);
            let Some((value, iv)) = crate::collatz::bounds(g, &x, &mut mx) else {
                break;
            };
            let (merged, before) = match best {
                Some((_, b)) => (
                    Interval {
                        lo: b.lo.max(iv.lo),
                        hi: b.hi.min(iv.hi),
                    },
                    b.width(),
                ),
                None => (iv, f64::INFINITY),
            };
            best = Some((value.clamp(merged.lo, merged.hi), merged));
            if self.min_bounds_suffice(&merged)
                || merged.width() > 0.5 * before
                || step + 1 == INVERSE_ITERATION_STEPS
            {
                break;
            }
            solve(&x, &mut next);
            std::mem::swap(&mut x, &mut next);
        }
        if let Some((value, iv)) = best {
            if self.min_bounds_suffice(&iv) {
                return MinSeed {
                    value,
                    bounds: Some(iv),
                };
            }
        }
        // Shift-invert Lanczos started from 𝟙, whose product M⁻¹𝟙 is in
        // hand: by Perron–Frobenius 𝟙 is never orthogonal to λ_min's
        // eigenvector.
        let (top, _) = lanczos_ritz(
            n,
            SHIFT_INVERT_SEED_STEPS,
            1,
            0.0,
            f64::INFINITY,
            Some((vec![1.0; n], ones)),
            solve,
        );
        MinSeed {
            value: 1.0 / top,
            bounds: best.map(|(_, iv)| iv),
        }
    }

    /// Whether a rigorous interval for λ_min is as narrow as Cholesky tests
    /// could make it (the tolerance, or the tests' own rounding allowance).
    fn min_bounds_suffice(&self, iv: &Interval) -> bool {
        iv.width() <= (LAMBDA_MIN_REL_TOL * iv.hi).max(2.0 * self.delta)
    }

    /// λ_min from its seed: the Collatz–Wielandt interval when it is narrow
    /// enough, else tests inside it (or inside `[max(0, Gershgorin),
    /// min M_ii]`): σ > λ_min ⇔ M − σI is not positive definite. 0 exactly
    /// when some component cannot reach the leader.
    fn lambda_min_from(&mut self, g: &Graph, seed: MinSeed) -> (f64, Interval) {
        if !g.leader_reaches_all() {
            return (0.0, Interval { lo: 0.0, hi: 0.0 });
        }
        if let Some(iv) = seed.bounds.filter(|iv| self.min_bounds_suffice(iv)) {
            return (seed.value, iv);
        }
        let (floor, ceiling) = match seed.bounds {
            Some(iv) => (iv.lo.max(self.gersh_lo).max(0.0), iv.hi.min(self.diag_lo)),
            None => (self.gersh_lo.max(0.0), self.diag_lo),
        };
        // 1/(top Ritz value of M⁻¹) is an upper bound of λ_min.
        let near = if seed.value.is_finite() && seed.value > 0.0 {
            seed.value.clamp(floor, ceiling)
        } else {
            ceiling
        };
        let sh = &mut self.sh;
        // The shift-invert seed is accurate (λ_min is well separated in
        // M⁻¹): the first test is one tolerance below it.
        let (hi, lo) = narrow(
            |s| sh.positive_definite(1.0, -s),
            near,
            floor,
            LAMBDA_MIN_REL_TOL,
            LAMBDA_MIN_REL_TOL,
        );
        let mut iv = Interval {
            lo: (lo - self.delta).max(0.0),
            hi: hi + self.delta,
        };
        if let Some(cw) = seed.bounds {
            // Both hold λ_min; were the tests' rounding allowance ever too
            // small for them to overlap, the Collatz–Wielandt one is kept.
            let both = Interval {
                lo: iv.lo.max(cw.lo),
                hi: iv.hi.min(cw.hi),
            };
            iv = if both.lo <= both.hi { both } else { cw };
        }
        (hi.clamp(iv.lo, iv.hi), iv)
    }
}

/// What λ_min's seed leaves for its bracketing.
#[derive(Debug, Clone, Copy)]
struct MinSeed {
    /// An estimate of λ_min from above (NaN when `M` is singular).
    value: f64,
    /// A rigorous interval from inverse iteration, when one was found.
    bounds: Option<Interval>,
}

/// What [`crate::cache`] files [`m_inv_ones_max`] under.
const M_INV_ONES_MAX: &str = "max_i (M^-1 1)_i";

fn max_entry(x: impl Iterator<Item = f64>) -> f64 {
    x.fold(f64::NEG_INFINITY, f64::max)
}

/// `max_i (M⁻¹𝟙)_i`, once per graph ([`crate::cache`]; the iterative
/// analysis leaves it behind from the factorisation of `M` it makes
/// anyway). `None` when `M` is not positive definite.
pub fn m_inv_ones_max(g: &Graph) -> Option<f64> {
    let key = g.fingerprint();
    crate::cache::memo(&key, M_INV_ONES_MAX, || {
        solve_m(g, &vec![1.0; g.n()]).map(|x| max_entry(x.into_iter()))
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
mod tests;
