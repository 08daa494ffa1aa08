//! Gain analysis: the theorems of SPEC §2 checked before running (SPEC §6).
//!
//! One function per law's theorem ([`law_f`], [`law_a`], [`law_b`],
//! [`law_s`], [`law_c`]); each returns a [`Report`] of named
//! [`Condition`]s (holds / fails, with the numbers) plus the derived
//! quantities (γ_max, k₁, k₂, the finite-time bound, the ZOH figures).
//!
//! # The maths
//!
//! **Law B** (paper eqs. 22–30, SPEC §2). With `x = [η̃; ṽ]`,
//! `P = ½[[M², γM], [γM, M]]`, `Q = [[γM², (αγ/2)M²], [(αγ/2)M², αM² − γM]]`.
//! All blocks are polynomials in `M`, so for each eigenvalue `λ` of `M` the
//! spectra of `P` and `Q` are those of the 2×2 matrices
//! `P_λ = ½[[λ², γλ], [γλ, λ]]` (`> 0 ⇔ γ² < λ`) and
//! `Q_λ = [[γλ², αγλ²/2], [αγλ²/2, αλ² − γλ]]` (`> 0 ⇔ γ < 4αλ/(4 + α²λ)`),
//! both bounds increasing in `λ`, whence
//! `γ_max = min{ √λ_min, 4αλ_min/(4 + α²λ_min) }`.
//! Eq. 30: `‖x(t)‖₂ ≤ k₁e^{−k₂t}`, `k₁ = √(x(0)ᵀPx(0)/λ_min(P))`,
//! `k₂ = λ_min(Q)/(2λ_max(P))`; with `p` stacked coordinates the matrices are
//! `P ⊗ I_p`, `Q ⊗ I_p` (same eigenvalues). The sign term needs
//! `β > φ_a ≥ ‖v̇_0‖_∞`.
//!
//! **Law S** (eqs. 31–34): `P̂ = ½[[M̂, γI], [γI, I]]`,
//! `Q̂ = [[γM̂, (αγ/2)M̂], [(αγ/2)M̂, αM̂ − γI]]`, per eigenvalue the same γ
//! bounds as law B. The sign term is multiplied by `M̂`:
//! `zᵀ𝟙v̇_0 = (M̂z)ᵀM̂⁻¹𝟙 v̇_0 ≤ ‖M̂z‖₁ · max_i(M̂⁻¹𝟙)_i · φ_a`, so the
//! sufficient condition is `β > φ_a · max_i(M̂⁻¹𝟙)_i` (`M̂⁻¹ ≥ 0` entry-wise).
//!
//! **Law F** (Cao–Ren §III): `V = ½η̃ᵀMη̃`,
//! `V̇ ≤ −(β − φ_v)‖Mη̃‖₁ ≤ −(β − φ_v)√(2λ_min V)`, hence the error is zero
//! after `T ≤ √(η̃(0)ᵀMη̃(0)) / ((β − φ_v)√λ_min)`.
//!
//! **Law C** (eqs. 35–42): first order with `M̂(t)`; with `V = ½‖η̃‖²` the
//! same argument as law S gives `β > φ_v · max_i(M̂⁻¹𝟙)_i`, checked here at
//! the initial weights.
//!
//! **Law A** (eqs. 15–21): needs a leader with zero acceleration; LaSalle
//! gives asymptotic convergence and no rate.
//!
//! **Sampled data** (beyond the paper, SPEC §6). The ZOH discretisation of
//! the *linear part* per eigenvalue `λ`: second order (`u = −λη − αλv`),
//! `Φ_λ = [[1 − h²λ/2, h − αλh²/2], [−hλ, 1 − αλh]]`,
//! `tr Φ_λ = 2 − αλh − h²λ/2`, `det Φ_λ = 1 − αλh + h²λ/2`. The Jury test
//! gives `1 − tr + det = h²λ > 0` always, `1 + tr + det = 4 − 2αλh > 0 ⇔
//! h < 2/(αλ)`, `det < 1 ⇔ h < 2α`, and `det > −1` is implied by the first
//! (the smaller root of `λh²/2 − αλh + 2` is at least `2/(αλ)`). So the
//! largest stable period is, in closed form,
//! `h_max = min{ 2α, 2/(α λ_max) }`. First order (`u = −αλη`):
//! `Φ_λ = 1 − αλh`, stable iff `h < 2/(αλ_max)`. Law A (`α = 0`) has
//! `det Φ_λ = 1 + h²λ/2 > 1` at every `h > 0`: its linear part is unstable
//! and only the sign term dissipates, so the verdict is "inconclusive".
//!
//! # Corrections to the paper applied here (SPEC §9)
//! 1. `P` (eq. 26) has `M²` in its (1,1) block; `Q` as above.
//! 3. Law S's β bound is `β > φ_a‖M̂⁻¹‖₁`, not `β > φ_a`.
//! 5. `V ≥ λ_min(P)‖x‖²` (the paper prints a minus sign after eq. 29).
//! 6. The text after eq. 25 (`αγ = 1`, `γ < 4λ/(4λ + 1)`) is replaced by the
//!    γ bound above.
//!
//! # Not guaranteed
//! For graphs larger than [`crate::spectrum::DENSE_LIMIT`] only `λ_min` and
//! `λ_max` are known; quantities that depend on every eigenvalue (the
//! extreme eigenvalues of `P`, `Q` and the ZOH spectral radius) are then
//! evaluated on a grid over `[λ_min, λ_max]` (an outer estimate; the
//! stability verdict itself uses the exact closed form in `λ_max`).

use crate::graph::Graph;
use crate::spectrum::{self, Extremes, SpectrumError};
use faer::{Mat, Side};

/// Which law's theorem a report is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum LawKind {
    /// First-order tracking on a fixed graph (Cao–Ren §III).
    F,
    /// Constant leader velocity (paper eq. 15).
    A,
    /// Varying leader velocity, fixed graph (paper eq. 22).
    B,
    /// Switching graph (paper eqs. 31–33).
    S,
    /// Connectivity maintenance (paper eqs. 35–42).
    C,
}

impl LawKind {
    /// Whether the law commands velocities (first order) or accelerations.
    pub fn is_first_order(self) -> bool {
        matches!(self, LawKind::F | LawKind::C)
    }

    /// One-letter name.
    pub fn name(self) -> &'static str {
        match self {
            LawKind::F => "F",
            LawKind::A => "A",
            LawKind::B => "B",
            LawKind::S => "S",
            LawKind::C => "C",
        }
    }
}

/// One named condition of a theorem, with the numbers behind the verdict.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Condition {
    /// Short machine-friendly name, e.g. `beta > phi_a`.
    pub name: String,
    /// Whether it holds.
    pub holds: bool,
    /// The numbers, e.g. `beta = 3, phi_a = 1.52`.
    pub detail: String,
}

impl Condition {
    fn new(name: &str, holds: bool, detail: String) -> Self {
        Self {
            name: name.to_string(),
            holds,
            detail,
        }
    }
}

/// What the ZOH analysis of the linear part concludes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum ZohVerdict {
    /// Spectral radius below 1 at the given period.
    Stable,
    /// Spectral radius at least 1: the sampled loop diverges.
    Unstable,
    /// The linear part says nothing (law A, or law F with α = 0).
    Inconclusive,
}

/// Sampled-data figures for period `h`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Zoh {
    /// Sampling period analysed (s).
    pub h: f64,
    /// Spectral radius of the ZOH-discretised linear part at `h`.
    pub spectral_radius: f64,
    /// Largest stable period (s), when the linear part has one.
    pub max_stable_h: Option<f64>,
    /// Verdict.
    pub verdict: ZohVerdict,
}

/// Everything one theorem check found.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Report {
    /// The law.
    pub law: LawKind,
    /// Number of followers.
    pub n: usize,
    /// `λ_min(M)` (or of `M̂(0)` for laws S and C).
    pub lambda_min: f64,
    /// `λ_max(M)`.
    pub lambda_max: f64,
    /// γ_max(α, λ_min) for laws B and S.
    pub gamma_max: Option<f64>,
    /// Components (0-based follower indices) that cannot reach the leader.
    pub components_without_leader: Vec<Vec<usize>>,
    /// The theorem's conditions.
    pub conditions: Vec<Condition>,
    /// Law B: `k₁` of eq. 30 (needs the initial error).
    pub k1: Option<f64>,
    /// Law B: `k₂` of eq. 30 (1/s).
    pub k2: Option<f64>,
    /// Law B: predicted time for `‖x‖` to fall below the tolerance (s).
    pub time_to_tolerance: Option<f64>,
    /// Law F: finite-time bound `T` (s).
    pub finite_time_bound: Option<f64>,
    /// `λ_min(P)`, `λ_max(P)`, `λ_min(Q)` (laws B and S).
    pub p_min: Option<f64>,
    /// `λ_max(P)`.
    pub p_max: Option<f64>,
    /// `λ_min(Q)`.
    pub q_min: Option<f64>,
    /// `max_i (M⁻¹𝟙)_i` (laws S and C).
    pub m_inv_row_sum_max: Option<f64>,
    /// Sampled-data analysis.
    pub zoh: Zoh,
    /// Remarks that are not verdicts.
    pub notes: Vec<String>,
}

impl Report {
    /// `true` iff every condition holds.
    pub fn all_hold(&self) -> bool {
        self.conditions.iter().all(|c| c.holds)
    }

    /// The condition of that name, if reported.
    pub fn condition(&self, name: &str) -> Option<&Condition> {
        self.conditions.iter().find(|c| c.name == name)
    }
}

/// Controller gains (unused ones are ignored by a law).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Gains {
    /// α: relative-velocity (second order) or linear (first order) gain.
    pub alpha: f64,
    /// β: sign-term gain.
    pub beta: f64,
    /// γ: position weight inside the sign term (laws B, S).
    pub gamma: f64,
}

/// The initial tracking error, per coordinate: `eta[c][i]` is coordinate
/// `c` of `η̃_i(0)`, `vel[c][i]` of `ṽ_i(0)`.
#[derive(Debug, Clone, Copy)]
pub struct InitialError<'a> {
    /// Position errors, one vector of length n per coordinate.
    pub eta: &'a [Vec<f64>],
    /// Velocity errors, same layout.
    pub vel: &'a [Vec<f64>],
}

/// What every theorem check needs.
#[derive(Debug, Clone, Copy)]
pub struct CheckInput<'a> {
    /// The graph (for S and C: the graph `M̂(0)` at the initial positions).
    pub graph: &'a Graph,
    /// Gains.
    pub gains: Gains,
    /// `φ_v = sup‖η̇_0‖_∞` over the horizon.
    pub phi_v: f64,
    /// `φ_a = sup‖η̈_0‖_∞` over the horizon.
    pub phi_a: f64,
    /// Communication / control period (s).
    pub h: f64,
    /// Initial error, for k₁ and the finite-time bound.
    pub initial: Option<InitialError<'a>>,
    /// Tolerance on `‖x‖` for the predicted convergence time (law B).
    pub tolerance: f64,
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
    /// Computes the spectrum (dense up to [`spectrum::DENSE_LIMIT`]).
    pub fn of(g: &Graph) -> Result<Self, SpectrumError> {
        if g.n() <= spectrum::DENSE_LIMIT {
            let ev = spectrum::dense_eigenvalues(g)?;
            Ok(Self {
                extremes: Extremes {
                    lambda_min: ev[0].max(0.0),
                    lambda_max: ev[ev.len() - 1],
                    method: spectrum::Method::Dense,
                },
                eigenvalues: Some(ev),
            })
        } else {
            Ok(Self {
                extremes: spectrum::extremes_iterative(g)?,
                eigenvalues: None,
            })
        }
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

/// `γ_max(α, λ_min) = min{ √λ_min, 4αλ_min/(4 + α²λ_min) }` (SPEC §2, law B).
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

/// Spectral radius of the second-order ZOH matrix `Φ_λ` (SPEC §6).
pub fn zoh_radius_second_order(lambda: f64, alpha: f64, h: f64) -> f64 {
    let tr = 2.0 - alpha * lambda * h - 0.5 * h * h * lambda;
    let det = 1.0 - alpha * lambda * h + 0.5 * h * h * lambda;
    let disc = tr * tr - 4.0 * det;
    if disc < 0.0 {
        det.sqrt()
    } else {
        let s = disc.sqrt();
        (0.5 * (tr + s)).abs().max((0.5 * (tr - s)).abs())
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
    let x = spectrum::solve_m(g, &vec![1.0; g.n()])?;
    Some(x.iter().copied().fold(f64::NEG_INFINITY, f64::max))
}

struct Base {
    spec: SpectralData,
    cwl: Vec<Vec<usize>>,
    conditions: Vec<Condition>,
}

fn base(input: &CheckInput<'_>) -> Result<Base, SpectrumError> {
    let g = input.graph;
    let spec = SpectralData::of(g)?;
    let cwl = g.components_without_leader();
    let mut conditions = Vec::new();
    let detail = if cwl.is_empty() {
        format!("lambda_min(M) = {:.6}", spec.extremes.lambda_min)
    } else {
        let list: Vec<String> = cwl
            .iter()
            .map(|c| {
                let one: Vec<String> = c.iter().map(|i| (i + 1).to_string()).collect();
                format!("{{{}}}", one.join(", "))
            })
            .collect();
        format!(
            "followers (1-based) in components that cannot reach the leader: {}",
            list.join(" ")
        )
    };
    conditions.push(Condition::new(
        "M positive definite",
        cwl.is_empty(),
        detail,
    ));
    Ok(Base {
        spec,
        cwl,
        conditions,
    })
}

fn report(law: LawKind, input: &CheckInput<'_>, b: Base, zoh: Zoh) -> Report {
    Report {
        law,
        n: input.graph.n(),
        lambda_min: b.spec.extremes.lambda_min,
        lambda_max: b.spec.extremes.lambda_max,
        gamma_max: None,
        components_without_leader: b.cwl,
        conditions: b.conditions,
        k1: None,
        k2: None,
        time_to_tolerance: None,
        finite_time_bound: None,
        p_min: None,
        p_max: None,
        q_min: None,
        m_inv_row_sum_max: None,
        zoh,
        notes: Vec::new(),
    }
}

fn zoh_second_order(spec: &SpectralData, alpha: f64, h: f64) -> Zoh {
    let (_, rho) = spec.range_of(|l| zoh_radius_second_order(l, alpha, h));
    let max_h = max_stable_h_second_order(spec.extremes.lambda_max, alpha);
    let verdict = match max_h {
        Some(hm) if h < hm => ZohVerdict::Stable,
        _ => ZohVerdict::Unstable,
    };
    Zoh {
        h,
        spectral_radius: rho,
        max_stable_h: max_h,
        verdict,
    }
}

fn zoh_first_order(spec: &SpectralData, alpha: f64, h: f64) -> Zoh {
    let (_, rho) = spec.range_of(|l| zoh_radius_first_order(l, alpha, h));
    let max_h = max_stable_h_first_order(spec.extremes.lambda_max, alpha);
    let verdict = match max_h {
        None => ZohVerdict::Inconclusive,
        Some(hm) if h < hm => ZohVerdict::Stable,
        Some(_) => ZohVerdict::Unstable,
    };
    Zoh {
        h,
        spectral_radius: rho,
        max_stable_h: max_h,
        verdict,
    }
}

fn zoh_condition(z: &Zoh) -> Option<Condition> {
    let detail = match z.max_stable_h {
        Some(hm) => format!(
            "spectral radius {:.4} at h = {} s; largest stable h = {:.4} s",
            z.spectral_radius, z.h, hm
        ),
        None => format!("spectral radius {:.4} at h = {} s", z.spectral_radius, z.h),
    };
    match z.verdict {
        ZohVerdict::Inconclusive => None,
        v => Some(Condition::new(
            "ZOH stable at h",
            v == ZohVerdict::Stable,
            detail,
        )),
    }
}

fn quad_m(g: &Graph, x: &[f64], y: &[f64]) -> f64 {
    let mut my = vec![0.0; g.n()];
    g.m_mul(y, &mut my);
    x.iter().zip(&my).map(|(a, b)| a * b).sum()
}

fn beta_condition(name: &str, beta: f64, bound: f64, what: &str) -> Condition {
    Condition::new(
        name,
        beta > bound,
        format!("beta = {beta}, {what} = {bound:.6}"),
    )
}

/// Law F (first order, fixed graph): `M > 0`, `α ≥ 0`, `β > φ_v`, ZOH
/// `h < 2/(αλ_max)`, and the finite-time bound `T`.
pub fn law_f(input: &CheckInput<'_>) -> Result<Report, SpectrumError> {
    let Gains { alpha, beta, .. } = input.gains;
    let mut b = base(input)?;
    b.conditions.push(Condition::new(
        "alpha >= 0",
        alpha >= 0.0,
        format!("alpha = {alpha}"),
    ));
    b.conditions
        .push(beta_condition("beta > phi_v", beta, input.phi_v, "phi_v"));
    let zoh = zoh_first_order(&b.spec, alpha, input.h);
    b.conditions.extend(zoh_condition(&zoh));
    let lmin = b.spec.extremes.lambda_min;
    let mut r = report(LawKind::F, input, b, zoh);
    if r.zoh.verdict == ZohVerdict::Inconclusive {
        r.notes
            .push("alpha = 0: the linear part is marginal; only the sign term acts".into());
    }
    if let Some(init) = input.initial {
        if beta > input.phi_v && lmin > 0.0 {
            let v: f64 = init.eta.iter().map(|e| quad_m(input.graph, e, e)).sum();
            r.finite_time_bound = Some(v.sqrt() / ((beta - input.phi_v) * lmin.sqrt()));
        }
    }
    Ok(r)
}

/// Law A (constant leader velocity): `M > 0`, `β > 0`, and a leader with
/// zero acceleration (`φ_a = 0`). The ZOH verdict is always inconclusive.
pub fn law_a(input: &CheckInput<'_>) -> Result<Report, SpectrumError> {
    let beta = input.gains.beta;
    let mut b = base(input)?;
    b.conditions.push(Condition::new(
        "beta > 0",
        beta > 0.0,
        format!("beta = {beta}"),
    ));
    b.conditions.push(Condition::new(
        "leader acceleration zero",
        input.phi_a <= 1e-12,
        format!(
            "phi_a = {:.6}; law A's theorem (eqs. 15-21) needs a constant leader velocity",
            input.phi_a
        ),
    ));
    let (_, rho) = b
        .spec
        .range_of(|l| zoh_radius_second_order(l, 0.0, input.h));
    let zoh = Zoh {
        h: input.h,
        spectral_radius: rho,
        max_stable_h: None,
        verdict: ZohVerdict::Inconclusive,
    };
    let mut r = report(LawKind::A, input, b, zoh);
    r.notes.push(format!(
        "linear part not conclusive: practical stability with a limit cycle (undamped linear part, det Phi = 1 + h^2 lambda/2 > 1; spectral radius {rho:.4} at h = {} s); the run measures the residual band",
        input.h
    ));
    Ok(r)
}

/// Law B (varying leader velocity, fixed graph): `M > 0`, `β > φ_a`,
/// `0 < γ < γ_max` (P > 0 and Q > 0, from the per-eigenvalue formulas and,
/// for n ≤ 200, from dense `P`, `Q`), ZOH stability, and `k₁`, `k₂`.
pub fn law_b(input: &CheckInput<'_>) -> Result<Report, SpectrumError> {
    let Gains { alpha, beta, gamma } = input.gains;
    let mut b = base(input)?;
    let lmin = b.spec.extremes.lambda_min;
    let gmax = gamma_max(alpha, lmin);
    b.conditions
        .push(beta_condition("beta > phi_a", beta, input.phi_a, "phi_a"));
    b.conditions.push(Condition::new(
        "alpha > 0",
        alpha > 0.0,
        format!("alpha = {alpha}"),
    ));
    b.conditions.push(Condition::new(
        "0 < gamma < gamma_max",
        gamma > 0.0 && gamma < gmax,
        format!(
            "gamma = {gamma}, gamma_max = {gmax:.6} (sqrt(lambda_min) = {:.6}, 4 alpha lambda_min/(4 + alpha^2 lambda_min) = {:.6})",
            lmin.sqrt(),
            4.0 * alpha * lmin / (4.0 + alpha * alpha * lmin)
        ),
    ));
    let (p_min, _) = b.spec.range_of(|l| p_lambda(l, gamma).0);
    let (_, p_max) = b.spec.range_of(|l| p_lambda(l, gamma).1);
    let (q_min, _) = b.spec.range_of(|l| q_lambda(l, alpha, gamma).0);
    let mut p_detail = format!("lambda_min(P) = {p_min:.6e} (per-eigenvalue 2x2 formula)");
    let mut q_detail = format!("lambda_min(Q) = {q_min:.6e} (per-eigenvalue 2x2 formula)");
    if input.graph.n() <= 200 {
        let (pd, _) = dense_extremes(&p_dense(input.graph, gamma))?;
        let (qd, _) = dense_extremes(&q_dense(input.graph, alpha, gamma))?;
        p_detail.push_str(&format!(", {pd:.6e} (dense 2n x 2n)"));
        q_detail.push_str(&format!(", {qd:.6e} (dense 2n x 2n)"));
    }
    b.conditions
        .push(Condition::new("P positive definite", p_min > 0.0, p_detail));
    b.conditions
        .push(Condition::new("Q positive definite", q_min > 0.0, q_detail));
    let zoh = zoh_second_order(&b.spec, alpha, input.h);
    b.conditions.extend(zoh_condition(&zoh));
    let mut r = report(LawKind::B, input, b, zoh);
    r.gamma_max = Some(gmax);
    r.p_min = Some(p_min);
    r.p_max = Some(p_max);
    r.q_min = Some(q_min);
    if p_min > 0.0 && q_min > 0.0 {
        let k2 = q_min / (2.0 * p_max);
        r.k2 = Some(k2);
        if let Some(init) = input.initial {
            let g = input.graph;
            let mut v0 = 0.0;
            for (e, v) in init.eta.iter().zip(init.vel) {
                let mut me = vec![0.0; g.n()];
                g.m_mul(e, &mut me);
                v0 += 0.5 * me.iter().map(|x| x * x).sum::<f64>()
                    + 0.5 * quad_m(g, v, v)
                    + gamma * quad_m(g, e, v);
            }
            let k1 = (v0.max(0.0) / p_min).sqrt();
            r.k1 = Some(k1);
            if input.tolerance > 0.0 {
                r.time_to_tolerance = Some(((k1 / input.tolerance).ln() / k2).max(0.0));
            }
        }
    }
    Ok(r)
}

/// Law S (switching graph), checked on `M̂(0)`: `M̂ > 0`, `0 < γ < γ_max`,
/// `β > φ_a · max_i(M̂⁻¹𝟙)_i` (the rigorous bound; the paper's `β > φ_a` is
/// reported as a note), ZOH stability.
pub fn law_s(input: &CheckInput<'_>) -> Result<Report, SpectrumError> {
    let Gains { alpha, beta, gamma } = input.gains;
    let mut b = base(input)?;
    let lmin = b.spec.extremes.lambda_min;
    let gmax = gamma_max(alpha, lmin);
    b.conditions.push(Condition::new(
        "alpha > 0",
        alpha > 0.0,
        format!("alpha = {alpha}"),
    ));
    b.conditions.push(Condition::new(
        "0 < gamma < gamma_max",
        gamma > 0.0 && gamma < gmax,
        format!("gamma = {gamma}, gamma_max = {gmax:.6} (at the initial graph)"),
    ));
    let minv = m_inv_row_sum_max(input.graph);
    let bound = minv.map(|m| input.phi_a * m).unwrap_or(f64::INFINITY);
    b.conditions.push(beta_condition(
        "beta > phi_a * max_i (M^-1 1)_i",
        beta,
        bound,
        &format!("phi_a * max_i (M^-1 1)_i (phi_a = {:.6})", input.phi_a),
    ));
    let (p_min, _) = b.spec.range_of(|l| p_hat_lambda(l, gamma).0);
    let (_, p_max) = b.spec.range_of(|l| p_hat_lambda(l, gamma).1);
    let (q_min, _) = b.spec.range_of(|l| q_hat_lambda(l, alpha, gamma).0);
    b.conditions.push(Condition::new(
        "P positive definite",
        p_min > 0.0,
        format!("lambda_min(P^) = {p_min:.6e}"),
    ));
    b.conditions.push(Condition::new(
        "Q positive definite",
        q_min > 0.0,
        format!("lambda_min(Q^) = {q_min:.6e}"),
    ));
    let zoh = zoh_second_order(&b.spec, alpha, input.h);
    b.conditions.extend(zoh_condition(&zoh));
    let mut r = report(LawKind::S, input, b, zoh);
    r.gamma_max = Some(gmax);
    r.p_min = Some(p_min);
    r.p_max = Some(p_max);
    r.q_min = Some(q_min);
    r.m_inv_row_sum_max = minv;
    r.notes.push(format!(
        "the paper states beta > phi_a ({}: beta = {beta}, phi_a = {:.6}); that is not sufficient when the sign term is multiplied by M^ (SPEC §9.3)",
        if beta > input.phi_a { "holds" } else { "fails" },
        input.phi_a
    ));
    r.notes.push("conditions are evaluated on the initial radius graph; the run tracks lambda_min(M^(t)) along the way".into());
    Ok(r)
}

/// Law C (connectivity maintenance, first order), checked at the initial
/// weights: `M̂(0) > 0`, `α ≥ 0`, `β > φ_v · max_i(M̂(0)⁻¹𝟙)_i`, ZOH
/// `h < 2/(αλ_max(M̂(0)))`.
pub fn law_c(input: &CheckInput<'_>) -> Result<Report, SpectrumError> {
    let Gains { alpha, beta, .. } = input.gains;
    let mut b = base(input)?;
    b.conditions.push(Condition::new(
        "alpha >= 0",
        alpha >= 0.0,
        format!("alpha = {alpha}"),
    ));
    let minv = m_inv_row_sum_max(input.graph);
    let bound = minv.map(|m| input.phi_v * m).unwrap_or(f64::INFINITY);
    b.conditions.push(beta_condition(
        "beta > phi_v * max_i (M^-1 1)_i",
        beta,
        bound,
        &format!("phi_v * max_i (M^-1 1)_i (phi_v = {:.6})", input.phi_v),
    ));
    let zoh = zoh_first_order(&b.spec, alpha, input.h);
    b.conditions.extend(zoh_condition(&zoh));
    let mut r = report(LawKind::C, input, b, zoh);
    r.m_inv_row_sum_max = minv;
    r.notes.push("weights b_ij(d) grow without bound as an edge nears R, so lambda_max(M^) and the ZOH limit change along the run; the run tracks the minimum slack R - d".into());
    Ok(r)
}

/// Dispatches to the law's theorem check.
pub fn analyse(law: LawKind, input: &CheckInput<'_>) -> Result<Report, SpectrumError> {
    match law {
        LawKind::F => law_f(input),
        LawKind::A => law_a(input),
        LawKind::B => law_b(input),
        LawKind::S => law_s(input),
        LawKind::C => law_c(input),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generators;

    fn paper_ring() -> Graph {
        generators::ring(5, 1.0, vec![4.0, 6.0, 8.0, 10.0, 12.0]).unwrap()
    }

    fn input(g: &Graph, alpha: f64, beta: f64, gamma: f64, h: f64) -> CheckInput<'_> {
        CheckInput {
            graph: g,
            gains: Gains { alpha, beta, gamma },
            phi_v: 18.5,
            phi_a: 1.523,
            h,
            initial: None,
            tolerance: 1.0,
        }
    }

    #[test]
    fn paper_ring_worked_example() {
        let g = paper_ring();
        let r = law_b(&input(&g, 1.0, 2.0, 1.0, 0.3)).unwrap();
        assert!((r.lambda_min - 5.447).abs() < 1e-3);
        assert!(
            (r.gamma_max.unwrap() - 2.306).abs() < 1e-3,
            "{:?}",
            r.gamma_max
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
        let mut inp = input(&g, 0.1, 2.0, 0.3, 0.01);
        inp.initial = Some(InitialError {
            eta: &eta,
            vel: &vel,
        });
        let r = law_b(&inp).unwrap();
        assert!(r.all_hold(), "{:#?}", r.conditions);
        // k1 >= ||x(0)|| since V >= lambda_min(P)||x||^2.
        let x0: f64 = eta
            .iter()
            .chain(&vel)
            .flatten()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        assert!(r.k1.unwrap() >= x0);
        let k2 = r.q_min.unwrap() / (2.0 * r.p_max.unwrap());
        assert_eq!(r.k2, Some(k2));
    }

    #[test]
    fn law_a_with_accelerating_leader_fails_and_zoh_is_inconclusive() {
        let g = paper_ring();
        let r = law_a(&input(&g, 0.0, 5.0, 0.0, 0.3)).unwrap();
        assert!(!r.condition("leader acceleration zero").unwrap().holds);
        assert_eq!(r.zoh.verdict, ZohVerdict::Inconclusive);
        assert!(r.zoh.spectral_radius > 1.0);
        assert!(r.notes[0].contains("not conclusive"));
    }

    #[test]
    fn law_f_finite_time_bound() {
        let g = paper_ring();
        let eta = vec![vec![1.0, 2.0, 3.0, 4.0, 5.0]];
        let vel = vec![vec![0.0; 5]];
        let mut inp = input(&g, 1.0, 20.0, 0.0, 0.01);
        inp.initial = Some(InitialError {
            eta: &eta,
            vel: &vel,
        });
        let r = law_f(&inp).unwrap();
        assert!(r.all_hold());
        let t = r.finite_time_bound.unwrap();
        let v = quad_m(&g, &eta[0], &eta[0]);
        assert!((t - v.sqrt() / (1.5 * r.lambda_min.sqrt())).abs() < 1e-12);
    }

    #[test]
    fn law_s_rigorous_beta_bound() {
        // One follower barely sees the leader: max (M^-1 1) is large.
        let g = generators::path(3, 1.0, vec![0.01, 0.0, 0.0]).unwrap();
        let r = law_s(&input(&g, 1.0, 2.0, 0.01, 0.01)).unwrap();
        let m = r.m_inv_row_sum_max.unwrap();
        assert!(m > 100.0, "{m}");
        assert!(
            !r.condition("beta > phi_a * max_i (M^-1 1)_i")
                .unwrap()
                .holds
        );
        assert!(r.notes[0].contains("holds"));
    }

    #[test]
    fn disconnected_graph_fails_named_components() {
        let g = generators::path(4, 1.0, vec![1.0, 0.0, 0.0, 0.0]).unwrap();
        let g2 = Graph::from_edges(4, &g.edges()[..1], g.leader().to_vec()).unwrap();
        let r = law_b(&input(&g2, 1.0, 2.0, 0.1, 0.01)).unwrap();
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
