//! What a theorem check reports (docs/theory.md §6), and the pieces every
//! law's check is built from.
//!
//! Each law states its own theorem beside its command, by implementing
//! [`Theorem`] in its file (`laws/b.rs` holds law B's command *and* its
//! conditions). A check reads the graph (for laws S and C the graph `M̂(0)`
//! at the initial positions), the leader's bounds `φ_v`, `φ_a`, the period
//! `h` and the initial error ([`CheckInput`]), and returns a [`Report`] of
//! named [`Condition`]s with the numbers behind each verdict, plus derived
//! figures (γ_max, k₁, k₂, the finite-time bound, the ZOH figures).
//!
//! The linear algebra (spectra, `P_λ`, `Q_λ`, ZOH radii) is
//! `shoal_graph::algebra`; nothing here simulates.
//!
//! Not guaranteed: the theorems are continuous-time, for exact `sgn`,
//! unsaturated actuators and no current. The ZOH test covers the *linear
//! part* of the sampled loop only (docs/theory.md §6).

use crate::sign::SignFn;
use shoal_graph::algebra::{
    max_stable_h_first_order, max_stable_h_gains, max_stable_h_second_order,
    zoh_radius_first_order, zoh_radius_gains, zoh_radius_second_order, SpectralData,
};
use shoal_graph::spectrum::SpectrumError;
use shoal_graph::{format_components, Graph};

/// A number in a report: six decimals, as `{:.6}` prints them, but in
/// scientific notation once it is so large (≥ 10⁹ in size) that fixed
/// decimals would print hundreds of digits (a diverging leader bound, a
/// near-singular `M`).
pub fn num(x: f64) -> String {
    num_to(x, 6)
}

/// [`num`] with `decimals` decimals.
pub fn num_to(x: f64, decimals: usize) -> String {
    if x.is_finite() && x.abs() >= 1e9 {
        format!("{x:.decimals$e}")
    } else {
        format!("{x:.decimals$}")
    }
}

/// A gain as the user wrote it: the shortest form that reads back to the
/// same value (`0.12`, `2170`), in scientific notation outside
/// `[1e-4, 1e6)` so that `1e300` does not print 301 digits.
pub fn short(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-4..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A law's theorem, checked before running (the one required method).
pub trait Theorem {
    /// The law's conditions and derived figures for this input, at the
    /// computed eigenvalues (or at the interval ends `input.ends` names).
    fn analyse(&self, input: &CheckInput<'_>) -> Result<Report, SpectrumError>;

    /// The law's linear part in the form the held-copy test measures
    /// (`crate::held`: `u = −Eξ − αEv`, neighbours heard now and then), if
    /// it has that form; `None` (the default) leaves a network's
    /// sampled-data test out of `check`.
    fn linear_part(&self) -> Option<crate::held::LinearPart> {
        None
    }

    /// [`Theorem::analyse`], honest about the eigenvalues' accuracy: the
    /// analysis is repeated with `λ_min` and `λ_max` at each pair of ends
    /// of their intervals, and a condition whose verdict is not the same
    /// at every one is *undecided* (its threshold lies within the
    /// interval), reported as not holding. What every caller uses.
    fn check(&self, input: &CheckInput<'_>) -> Result<Report, SpectrumError> {
        let mut r = self.analyse(input)?;
        let mut undecided = Vec::new();
        for ends in Ends::CORNERS {
            let at = self.analyse(&CheckInput {
                ends: Some(ends),
                ..*input
            })?;
            for c in &mut r.conditions {
                let differs = at.condition(&c.name).is_some_and(|o| o.holds != c.holds);
                if differs && !c.undecided {
                    c.undecided = true;
                    undecided.push(c.name.clone());
                }
            }
        }
        for c in &mut r.conditions {
            if c.undecided {
                c.holds = false;
            }
        }
        if !undecided.is_empty() {
            r.notes.push(format!(
                "undecided: {} (the threshold lies within the eigenvalue intervals; a dense or tighter spectrum decides it)",
                undecided.join(", ")
            ));
        }
        Ok(r)
    }
}

/// Which end of each eigenvalue interval an analysis reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ends {
    /// `λ_min` at its interval's upper end (`true`) or lower end.
    pub lambda_min_high: bool,
    /// `λ_max` at its interval's upper end (`true`) or lower end.
    pub lambda_max_high: bool,
}

impl Ends {
    /// The four corners of the box of the two intervals.
    pub const CORNERS: [Ends; 4] = [
        Ends {
            lambda_min_high: false,
            lambda_max_high: false,
        },
        Ends {
            lambda_min_high: false,
            lambda_max_high: true,
        },
        Ends {
            lambda_min_high: true,
            lambda_max_high: false,
        },
        Ends {
            lambda_min_high: true,
            lambda_max_high: true,
        },
    ];
}

/// One named condition of a theorem, with the numbers behind the verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    /// Short machine-friendly name, e.g. `beta > phi_a`.
    pub name: String,
    /// Whether it holds (`false` when undecided).
    pub holds: bool,
    /// Whether its verdict changes within the eigenvalue intervals
    /// ([`Theorem::check`]), or a premise of the estimate it rests on does
    /// not hold (the runner's practical conditions, docs/theory.md §10).
    pub undecided: bool,
    /// The numbers, e.g. `beta = 3, phi_a = 1.52`.
    pub detail: String,
}

impl Condition {
    /// A condition named `name`.
    pub fn new(name: &str, holds: bool, detail: String) -> Self {
        Self {
            name: name.to_string(),
            holds,
            undecided: false,
            detail,
        }
    }

    /// `"holds"`, `"fails"` or `"undecided"`.
    pub fn verdict(&self) -> &'static str {
        if self.undecided {
            "undecided"
        } else if self.holds {
            "holds"
        } else {
            "fails"
        }
    }

    /// `gain > 0` (`strict`) or `gain >= 0`, named after the gain
    /// (`alpha > 0`, detail `alpha = 0.3`).
    pub fn gain_sign(gain: &str, value: f64, strict: bool) -> Self {
        let (op, holds) = if strict {
            (">", value > 0.0)
        } else {
            (">=", value >= 0.0)
        };
        Self::new(
            &format!("{gain} {op} 0"),
            holds,
            format!("{gain} = {}", short(value)),
        )
    }
}

/// What the ZOH analysis of the linear part concludes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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

impl Zoh {
    /// Second-order linear part `u = −λη − αλv` over the spectrum.
    pub fn second_order(spec: &SpectralData, alpha: f64, h: f64) -> Self {
        let (_, rho) = spec.range_of(|l| zoh_radius_second_order(l, alpha, h));
        let max_h = max_stable_h_second_order(spec.extremes.lambda_max, alpha);
        let verdict = match max_h {
            Some(hm) if h < hm => ZohVerdict::Stable,
            _ => ZohVerdict::Unstable,
        };
        Self {
            h,
            spectral_radius: rho,
            max_stable_h: max_h,
            verdict,
        }
    }

    /// First-order linear part `u = −αλη` over the spectrum (inconclusive
    /// for `α = 0`).
    pub fn first_order(spec: &SpectralData, alpha: f64, h: f64) -> Self {
        let (_, rho) = spec.range_of(|l| zoh_radius_first_order(l, alpha, h));
        let max_h = max_stable_h_first_order(spec.extremes.lambda_max, alpha);
        let verdict = match max_h {
            None => ZohVerdict::Inconclusive,
            Some(hm) if h < hm => ZohVerdict::Stable,
            Some(_) => ZohVerdict::Unstable,
        };
        Self {
            h,
            spectral_radius: rho,
            max_stable_h: max_h,
            verdict,
        }
    }

    /// Inside a boundary layer (docs/theory.md §10), second-order: the linear law
    /// `u = −k_p(λ)η − k_v(λ)v` per eigenvalue λ of `M` (or `M̂`), stable
    /// iff `h` is below every mode's [`max_stable_h_gains`].
    pub fn second_order_gains(
        spec: &SpectralData,
        h: f64,
        kp: impl Fn(f64) -> f64,
        kv: impl Fn(f64) -> f64,
    ) -> Self {
        // A zero mode (λ = 0: M singular, its own condition) limits nothing.
        let (_, rho) = spec.range_of(|l| zoh_radius_gains(kp(l), kv(l), h));
        let (max_h, _) = spec.range_of(|l| {
            if l > 0.0 {
                max_stable_h_gains(kp(l), kv(l)).unwrap_or(0.0)
            } else {
                f64::INFINITY
            }
        });
        Self::with_limit(h, rho, max_h)
    }

    /// Inside a boundary layer, first-order: `u = −g(λ)η` per eigenvalue,
    /// stable iff `h < 2/g(λ)` for every mode.
    pub fn first_order_gain(spec: &SpectralData, h: f64, g: impl Fn(f64) -> f64) -> Self {
        let (_, rho) = spec.range_of(|l| (1.0 - g(l) * h).abs());
        let (max_h, _) = spec.range_of(|l| {
            let gl = g(l);
            if gl > 0.0 {
                2.0 / gl
            } else if l > 0.0 {
                0.0
            } else {
                f64::INFINITY
            }
        });
        Self::with_limit(h, rho, max_h)
    }

    fn with_limit(h: f64, rho: f64, max_h: f64) -> Self {
        let verdict = if h < max_h {
            ZohVerdict::Stable
        } else {
            ZohVerdict::Unstable
        };
        Self {
            h,
            spectral_radius: rho,
            max_stable_h: max_h.is_finite().then_some(max_h),
            verdict,
        }
    }

    /// The `ZOH stable at h` condition (none when inconclusive).
    pub fn condition(&self) -> Option<Condition> {
        self.condition_named("ZOH stable at h")
    }

    /// The same condition under another name.
    fn condition_named(&self, name: &str) -> Option<Condition> {
        let detail = match self.max_stable_h {
            Some(hm) => format!(
                "spectral radius {:.4} at h = {} s; largest stable h = {:.4} s",
                self.spectral_radius, self.h, hm
            ),
            None => format!(
                "spectral radius {:.4} at h = {} s",
                self.spectral_radius, self.h
            ),
        };
        match self.verdict {
            ZohVerdict::Inconclusive => None,
            v => Some(Condition::new(name, v == ZohVerdict::Stable, detail)),
        }
    }
}

/// A figure a theorem derives: an open key/value with its unit, so that a
/// law reports what its theorem has (law B's `k1`, `k2`, law F's finite
/// time) and a report prints every law's figures the same way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Figure {
    /// Its key (`gamma_max`), as `check --json` names it.
    pub key: &'static str,
    /// Its value.
    pub value: f64,
    /// Its unit (`"1/s"`, `"s"`; `""` for a pure number).
    pub unit: &'static str,
    /// What it is, in a few words.
    pub what: &'static str,
}

/// Everything one theorem check found.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The law's name ([`crate::Law::name`]).
    pub law: &'static str,
    /// Number of followers.
    pub n: usize,
    /// `λ_min(M)` (or of `M̂(0)` for laws S and C).
    pub lambda_min: f64,
    /// `λ_max(M)`.
    pub lambda_max: f64,
    /// Where `λ_min` lies for certain (the spectrum's accuracy).
    pub lambda_min_interval: shoal_graph::spectrum::Interval,
    /// Where `λ_max` lies for certain.
    pub lambda_max_interval: shoal_graph::spectrum::Interval,
    /// Components (0-based follower indices) that cannot reach the leader.
    pub components_without_leader: Vec<Vec<usize>>,
    /// The theorem's conditions.
    pub conditions: Vec<Condition>,
    /// The figures the law's theorem derives (γ_max, β's bound, k₁, k₂,
    /// λ(P), …), each with its key, unit and meaning, in the order the law
    /// set them ([`Report::set`], [`Report::figure`]).
    pub figures: Vec<Figure>,
    /// Sampled-data analysis (outside any boundary layer: the gains of
    /// the linear part alone).
    pub zoh: Zoh,
    /// With a boundary layer `sat(x/ε)`: the sampled-data analysis inside
    /// it, where the sign term is linear with gain `β/ε` (docs/theory.md §10).
    pub zoh_layer: Option<Zoh>,
    /// Estimate (exact `sgn` only): the band the error cannot settle below
    /// at period `h` (m), the distance one held sign command moves a
    /// follower (docs/theory.md §10; [`SignBand`]).
    pub sign_band: Option<SignBand>,
    /// Estimate (boundary layer only): the residual error of the linear
    /// law inside the layer holding the leader's motion (m): `φ_v/g(λ_min)`
    /// for first-order laws (the layer gain `g` of the ZOH test), `φ_a/k_p(λ_min)`
    /// for second-order ones (0 for a leader without acceleration).
    pub layer_band: Option<f64>,
    /// Remarks that are not verdicts.
    pub notes: Vec<String>,
}

/// A law's linear gains inside a boundary layer `sat(·/ε)`, per eigenvalue
/// `λ` of `M` (or `M̂`) and layer width `ε` (docs/theory.md §10).
#[derive(Clone, Copy)]
pub enum LayerGains<'a> {
    /// Second order: `u = −k_p(λ, ε)η − k_v(λ, ε)v`.
    Second {
        /// Position gain.
        kp: &'a dyn Fn(f64, f64) -> f64,
        /// Velocity gain.
        kv: &'a dyn Fn(f64, f64) -> f64,
    },
    /// First order: `u = −g(λ, ε)η`.
    First {
        /// Gain.
        g: &'a dyn Fn(f64, f64) -> f64,
    },
}

/// The sampled sign band estimate (docs/theory.md §10): with exact `sgn` held over a
/// period `h`, a full flip of the sign term moves a follower by about
/// `2hβw` (first-order laws) or `2h²βw` (second-order laws), `w = 1` where
/// the sign enters the command directly (laws F, A, B) and the largest
/// diagonal entry of `M̂` where the sign term is multiplied by `M̂` (S, C).
/// An estimate, not a bound: tested against the late-time band of runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignBand {
    /// The band (m).
    pub metres: f64,
    /// The weight `w` used.
    pub weight: f64,
}

impl SignBand {
    /// For a law of this order with sign gain `beta` and weight `w`.
    pub fn new(order: crate::Order, h: f64, beta: f64, weight: f64) -> Self {
        let metres = match order {
            crate::Order::First => 2.0 * h * beta * weight,
            crate::Order::Second => 2.0 * h * h * beta * weight,
        };
        Self { metres, weight }
    }

    /// `w` for laws whose sign term is multiplied by `M̂`: `max_i M̂_ii`.
    pub fn weight_of(g: &Graph) -> f64 {
        (0..g.n()).map(|i| g.m_diag(i)).fold(0.0, f64::max)
    }
}

impl Report {
    /// The start of every law's report: the spectrum of the input graph and
    /// the `M positive definite` condition (naming the components that
    /// cannot reach the leader). The ZOH figures start inconclusive.
    pub fn start(
        law: &'static str,
        input: &CheckInput<'_>,
    ) -> Result<(Self, SpectralData), SpectrumError> {
        let g = input.graph;
        let mut spec = SpectralData::of(g)?;
        if let Some(e) = input.ends {
            let (a, b) = (spec.extremes.min_interval, spec.extremes.max_interval);
            let pick =
                |high: bool, i: shoal_graph::spectrum::Interval| if high { i.hi } else { i.lo };
            spec = spec.with_extremes_at(
                pick(e.lambda_min_high, a).max(0.0),
                pick(e.lambda_max_high, b),
            );
        }
        let cwl = g.components_without_leader();
        let detail = if cwl.is_empty() {
            format!("lambda_min(M) = {}", num(spec.extremes.lambda_min))
        } else {
            format!(
                "followers (1-based) in components that cannot reach the leader: {}",
                format_components(&cwl)
            )
        };
        let conditions = vec![Condition::new(
            "M positive definite",
            cwl.is_empty(),
            detail,
        )];
        let report = Self {
            law,
            n: g.n(),
            lambda_min: spec.extremes.lambda_min,
            lambda_max: spec.extremes.lambda_max,
            lambda_min_interval: spec.extremes.min_interval,
            lambda_max_interval: spec.extremes.max_interval,
            components_without_leader: cwl,
            conditions,
            figures: Vec::new(),
            zoh: Zoh {
                h: input.h,
                spectral_radius: f64::NAN,
                max_stable_h: None,
                verdict: ZohVerdict::Inconclusive,
            },
            zoh_layer: None,
            sign_band: None,
            layer_band: None,
            notes: Vec::new(),
        };
        Ok((report, spec))
    }

    /// Records the ZOH figures and, unless inconclusive, their condition.
    pub fn set_zoh(&mut self, zoh: Zoh) {
        self.conditions.extend(zoh.condition());
        self.zoh = zoh;
    }

    /// The sign term's sampled-data figures (docs/theory.md §10), the one rule for
    /// every law: with exact `sgn` the sampled sign band ([`SignBand`],
    /// weight `w`); with a boundary layer the ZOH test inside it (its
    /// condition `ZOH stable at h inside the layer`) and the residual the
    /// linear law leaves there holding the leader (`φ_a/k_p(λ_min)` for
    /// second-order laws, `φ_v/g(λ_min)` for first-order ones).
    pub fn set_sign_analysis(
        &mut self,
        sign: SignFn,
        spec: &SpectralData,
        input: &CheckInput<'_>,
        beta: f64,
        w: f64,
        layer: LayerGains<'_>,
    ) {
        let order = match layer {
            LayerGains::Second { .. } => crate::Order::Second,
            LayerGains::First { .. } => crate::Order::First,
        };
        let eps = match sign {
            SignFn::Exact => {
                self.sign_band = Some(SignBand::new(order, input.h, beta, w));
                return;
            }
            SignFn::BoundaryLayer { eps } => eps,
        };
        let l_min = spec.extremes.lambda_min;
        let (zoh, residual) = match layer {
            LayerGains::Second { kp, kv } => (
                Zoh::second_order_gains(spec, input.h, |l| kp(l, eps), |l| kv(l, eps)),
                input.phi_a / kp(l_min, eps),
            ),
            LayerGains::First { g } => (
                Zoh::first_order_gain(spec, input.h, |l| g(l, eps)),
                input.phi_v / g(l_min, eps),
            ),
        };
        self.conditions
            .extend(zoh.condition_named("ZOH stable at h inside the layer"));
        self.zoh_layer = Some(zoh);
        self.layer_band = Some(residual);
    }

    /// `true` iff every condition holds.
    pub fn all_hold(&self) -> bool {
        self.conditions.iter().all(|c| c.holds)
    }

    /// The theorem's condition `β > bound` (`what` names the bound in the
    /// detail), and the bound itself as the figure `beta_min` (in `unit`:
    /// β's, m/s for first-order laws, m/s² for second-order ones) when
    /// finite: one place, so the two cannot disagree.
    pub fn require_beta_above(
        &mut self,
        name: &str,
        beta: f64,
        bound: f64,
        what: &str,
        unit: &'static str,
    ) {
        self.conditions.push(Condition::new(
            name,
            beta > bound,
            format!("beta = {}, {what} = {}", short(beta), num(bound)),
        ));
        if bound.is_finite() {
            self.set(Figure {
                key: "beta_min",
                value: bound,
                unit,
                what: "the theorem's lower bound on beta",
            });
        }
    }

    /// The figures of a Lyapunov function `V = xᵀPx` with `V̇ ≤ −xᵀQx`
    /// (laws B and S): γ's bound and the extremes of `P` and `Q`.
    pub fn set_lyapunov(&mut self, gamma_max: f64, p_min: f64, p_max: f64, q_min: f64) {
        for (key, value, unit, what) in [
            (
                "gamma_max",
                gamma_max,
                "1/s",
                "the largest gamma the theorem allows at this alpha",
            ),
            ("p_min", p_min, "", "lambda_min(P)"),
            ("p_max", p_max, "", "lambda_max(P)"),
            ("q_min", q_min, "", "lambda_min(Q)"),
        ] {
            self.set(Figure {
                key,
                value,
                unit,
                what,
            });
        }
    }

    /// Records `max_i (M⁻¹𝟙)_i` (laws S and C, whose β bound it scales),
    /// when `M` could be solved.
    pub fn set_m_inv_row_sum_max(&mut self, value: Option<f64>) {
        if let Some(value) = value {
            self.set(Figure {
                key: "m_inv_row_sum_max",
                value,
                unit: "",
                what: "max_i (M^-1 1)_i",
            });
        }
    }

    /// Records a figure, replacing one of the same key.
    pub fn set(&mut self, f: Figure) {
        match self.figures.iter_mut().find(|g| g.key == f.key) {
            Some(g) => *g = f,
            None => self.figures.push(f),
        }
    }

    /// The value of the figure `key`, if the law derived it.
    pub fn figure(&self, key: &str) -> Option<f64> {
        self.figures.iter().find(|f| f.key == key).map(|f| f.value)
    }

    /// The condition of that name, if reported.
    pub fn condition(&self, name: &str) -> Option<&Condition> {
        self.conditions.iter().find(|c| c.name == name)
    }
}

/// `(λ_min(P), λ_max(P), λ_min(Q))` over the spectrum, from the
/// per-eigenvalue 2×2 forms `p(λ)`, `q(λ)` (each returning its (min, max)
/// eigenvalue), for the second-order laws' Lyapunov matrices.
pub fn lyapunov_extremes(
    spec: &SpectralData,
    p: impl Fn(f64) -> (f64, f64),
    q: impl Fn(f64) -> (f64, f64),
) -> (f64, f64, f64) {
    let (p_min, _) = spec.range_of(|l| p(l).0);
    let (_, p_max) = spec.range_of(|l| p(l).1);
    let (q_min, _) = spec.range_of(|l| q(l).0);
    (p_min, p_max, q_min)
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

/// What every theorem check needs besides the law's own gains.
#[derive(Debug, Clone, Copy)]
pub struct CheckInput<'a> {
    /// The graph (for S and C: the graph `M̂(0)` at the initial positions).
    pub graph: &'a Graph,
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
    /// `None`: analyse at the computed eigenvalues; else at these ends of
    /// their intervals ([`Theorem::check`] sets it).
    pub ends: Option<Ends>,
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn numbers_stay_readable_at_any_size() {
        assert_eq!(num(1.523087456), "1.523087");
        assert_eq!(num(123456789.0), "123456789.000000");
        assert_eq!(num(1e300), "1.000000e300");
        assert_eq!(num(-2.5e12), "-2.500000e12");
        assert!(num(f64::MAX).len() < 20);
    }
}
