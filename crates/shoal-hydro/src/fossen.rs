//! Fossen 3-DOF marine vehicles in the horizontal plane (paper eqs. 1–8,
//! docs/theory.md §4).
//!
//! Body velocity `ν = [u, v, r]` (surge m/s, sway m/s, yaw rate rad/s),
//! pose `η = [x, y, ψ]`, `η̇ = R(ψ)ν` (eq. 3), and
//! `M ν̇ + C(ν)ν + D(ν)ν = τ` with `g = 0` (horizontal plane).
//!
//! Every model is described by a [`Hydrodynamics`]: its mass matrix `M` and
//! the force `f(ν) = −C(ν)ν − D(ν)ν` (everything but `τ`), so that
//! `M ν̇ = f(ν) + τ`. [`Vessel`] caches `M⁻¹` and implements
//! [`Vehicle`] with state `[x, y, ψ, u, v, r]`.
//!
//! **Generic model** ([`FossenParams`]):
//! `M = M_RB + M_A`, `M_RB = [[m, 0, 0], [0, m, m x_g], [0, m x_g, I_z]]`,
//! `M_A = −[[X_u̇, 0, 0], [0, Y_v̇, Y_ṙ], [0, Y_ṙ, N_ṙ]]`; `C(ν)` from `M` by
//! Fossen's 3-DOF formula `C = [[0, 0, −m22 v − m23 r], [0, 0, m11 u],
//! [m22 v + m23 r, −m11 u, 0]]` (skew-symmetric, so `νᵀCν = 0`);
//! `D(ν) = D_lin + diag(−X_|u|u |u|, −Y_|v|v |v|, −N_|r|r |r|)`.
//!
//! **Ocean current.** A constant irrotational earth-frame current `V_c`
//! enters through the relative velocity `ν_r = ν − R(ψ)ᵀV_c`: the whole model
//! is applied to `ν_r` (`M ν̇_r = f(ν_r) + τ`) and `ν̇ = ν̇_r − S(r)ν_c`. This
//! is exact when the rigid-body Coriolis term is independent of the linear
//! velocity parametrisation (Fossen's Property 8.1, `x_g = 0`), an
//! approximation otherwise.
//!
//! **Earth frame** (eqs. 4–7), written consistently with `η̇ = R(ψ)ν` and
//! `τ̄ = R(ψ)τ`: `M_η = R M Rᵀ`, `C_η = R (C(ν) − M S(r)) Rᵀ`,
//! `D_η = R D(ν) Rᵀ`, so `M_η η̈ + C_η η̇ + D_η η̇ = τ̄`. (The paper prints
//! `RᵀMR` and omits the leading `R` in eqs. 5–6; with its own eq. 3 the
//! forms above are the ones that reproduce the body-frame dynamics, which is
//! tested.)

use crate::current::Water;
use crate::kinematics::{rotation, skew, to_body, Trig};
use crate::lanes::Lanes;
use crate::rk4;
use crate::{HydroError, Vehicle};
use nalgebra::{Matrix3, Vector3};

/// A 3-DOF hydrodynamic model: mass matrix and non-input forces (two
/// required methods, in plain `f64`).
///
/// A model whose forces have the quadratic form of [`QuadraticForces`]
/// (INFANTE's) says so ([`Hydrodynamics::quadratic`]): this crate then
/// evaluates them for four vehicles at a time in SIMD lanes; any other
/// model's [`Hydrodynamics::forces`] is called once per lane. The results
/// are the same bit for bit either way; a model author need do nothing.
pub trait Hydrodynamics: Send + Sync + Clone + core::fmt::Debug {
    /// `M = M_RB + M_A` (body frame, symmetric positive definite).
    fn mass(&self) -> Matrix3<f64>;
    /// `f(ν) = −C(ν)ν − D(ν)ν`: Coriolis, centripetal and damping forces
    /// (N, N, N·m) at body velocity `ν` (relative to the water).
    fn forces(&self, nu: &Vector3<f64>) -> Vector3<f64>;
    /// The forces as a [`QuadraticForces`], when they have that form
    /// (`None`, the default, otherwise). A model that returns one must
    /// compute [`Hydrodynamics::forces`] through it
    /// ([`QuadraticForces::forces`]), so that the two agree bit for bit.
    #[inline(always)]
    fn quadratic(&self) -> Option<QuadraticForces> {
        None
    }
}

/// Body forces quadratic in the velocities, in INFANTE's form (the paper's
/// Table 1, rigid-body Coriolis terms folded in; N, N, N·m):
///
/// ```text
/// X = vr·v r + uu·u|u|
/// Y = ur·u r + vv·v|v| + uv·u v
/// N = n_rr·r|r| + n_vv·v|v| + n_uv·u v + n_ur·u r
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadraticForces {
    /// Surge, `v r` (kg/rad).
    pub vr: f64,
    /// Surge, `u|u|` (kg/m).
    pub uu: f64,
    /// Sway, `u r` (kg/rad).
    pub ur: f64,
    /// Sway, `v|v|` (kg/m).
    pub vv: f64,
    /// Sway, `u v` (kg/m).
    pub uv: f64,
    /// Yaw, `r|r|` (kg·m²/rad²).
    pub n_rr: f64,
    /// Yaw, `v|v|` (kg).
    pub n_vv: f64,
    /// Yaw, `u v` (kg).
    pub n_uv: f64,
    /// Yaw, `u r` (kg·m/rad).
    pub n_ur: f64,
}

impl QuadraticForces {
    /// `f(ν)` at body velocity `ν`.
    #[inline]
    pub fn forces(&self, nu: &Vector3<f64>) -> Vector3<f64> {
        self.lanes([nu[0], nu[1], nu[2]]).into()
    }

    /// [`QuadraticForces::forces`] for one vehicle per lane: the arithmetic
    /// written once (each product of two velocities once).
    #[inline(always)]
    pub(crate) fn lanes<L: Lanes>(&self, [u, v, r]: [L; 3]) -> [L; 3] {
        let c = L::splat;
        let (vr, ur, uv) = (v * r, u * r, u * v);
        let (uu, vv, rr) = (u * u.abs(), v * v.abs(), r * r.abs());
        [
            c(self.vr) * vr + c(self.uu) * uu,
            c(self.ur) * ur + c(self.vv) * vv + c(self.uv) * uv,
            c(self.n_rr) * rr + c(self.n_vv) * vv + c(self.n_uv) * uv + c(self.n_ur) * ur,
        ]
    }
}

/// `f(ν)` of `model` for one vehicle per lane: its [`QuadraticForces`] in
/// lanes when it has them, else [`Hydrodynamics::forces`] once per lane
/// (for a given `H` the choice folds at compile time).
#[inline(always)]
pub(crate) fn forces_lanes<H: Hydrodynamics, L: Lanes>(model: &H, nu: [L; 3]) -> [L; 3] {
    match model.quadratic() {
        Some(q) => q.lanes(nu),
        None => L::map3(nu, |n| model.forces(&Vector3::from(n)).into()),
    }
}

/// `m v` with the products summed in column order (the same for every
/// lane type).
#[inline(always)]
fn mat_vec<L: Lanes>(m: &Matrix3<f64>, v: [L; 3]) -> [L; 3] {
    let c = |i: usize, j: usize| L::splat(m[(i, j)]);
    std::array::from_fn(|i| c(i, 0) * v[0] + c(i, 1) * v[1] + c(i, 2) * v[2])
}

/// A vessel: a hydrodynamic model with its mass matrix inverted once.
#[derive(Debug, Clone)]
pub struct Vessel<H: Hydrodynamics> {
    model: H,
    mass: Matrix3<f64>,
    mass_inv: Matrix3<f64>,
    /// `diag M` and `diag M⁻¹` when `M` is diagonal (INFANTE's is): products
    /// with them take 3 multiplications instead of 15 operations.
    diagonal: Option<([f64; 3], [f64; 3])>,
}

impl<H: Hydrodynamics> Vessel<H> {
    /// Wraps a model; fails if `M` is not symmetric positive definite.
    pub fn new(model: H) -> Result<Self, HydroError> {
        let mass = model.mass();
        if mass.iter().any(|v| !v.is_finite()) {
            return Err(HydroError::MassNotPositive("non-finite entry".into()));
        }
        if (mass - mass.transpose()).abs().max() > 1e-9 * mass.abs().max() {
            return Err(HydroError::MassNotPositive("not symmetric".into()));
        }
        let chol = mass
            .cholesky()
            .ok_or_else(|| HydroError::MassNotPositive(format!("M = {mass:?}")))?;
        let off_diagonal = (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .any(|(i, j)| i != j && mass[(i, j)] != 0.0);
        let diagonal = (!off_diagonal).then(|| {
            let d: [f64; 3] = std::array::from_fn(|k| mass[(k, k)]);
            (d, d.map(|m| 1.0 / m))
        });
        Ok(Self {
            model,
            mass,
            mass_inv: chol.inverse(),
            diagonal,
        })
    }

    /// `M v`.
    #[inline(always)]
    pub fn mass_times(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.mass_times_lanes([v[0], v[1], v[2]]).into()
    }

    /// `M⁻¹ v`.
    #[inline(always)]
    pub fn mass_inv_times(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.mass_inv_times_lanes([v[0], v[1], v[2]]).into()
    }

    /// `M v`, one vehicle per lane.
    #[inline(always)]
    pub(crate) fn mass_times_lanes<L: Lanes>(&self, v: [L; 3]) -> [L; 3] {
        match &self.diagonal {
            Some((d, _)) => std::array::from_fn(|k| L::splat(d[k]) * v[k]),
            None => mat_vec(&self.mass, v),
        }
    }

    /// `M⁻¹ v`, one vehicle per lane.
    #[inline(always)]
    pub(crate) fn mass_inv_times_lanes<L: Lanes>(&self, v: [L; 3]) -> [L; 3] {
        match &self.diagonal {
            Some((_, d)) => std::array::from_fn(|k| L::splat(d[k]) * v[k]),
            None => mat_vec(&self.mass_inv, v),
        }
    }

    /// The hydrodynamic model.
    pub fn model(&self) -> &H {
        &self.model
    }

    /// `M`.
    pub fn mass(&self) -> &Matrix3<f64> {
        &self.mass
    }

    /// `ν̇` for body velocity `ν`, forces `τ`, heading `ψ` and current `V_c`.
    #[inline]
    pub fn nu_dot(
        &self,
        psi: f64,
        nu: &Vector3<f64>,
        tau: &Vector3<f64>,
        current: [f64; 2],
    ) -> Vector3<f64> {
        let nu_c = to_body(psi, current);
        let nu_r = nu - nu_c;
        let nu_r_dot = self.mass_inv_times(&(self.model.forces(&nu_r) + tau));
        nu_r_dot - skew(nu[2]) * nu_c
    }

    /// Kinetic energy `½ νᵀ M ν` (J) of body velocity `ν`.
    pub fn kinetic_energy(&self, nu: &Vector3<f64>) -> f64 {
        0.5 * nu.dot(&(self.mass * nu))
    }
}

impl<H: Hydrodynamics> Vessel<H> {
    /// [`Vehicle::derivative`] with `sin ψ`, `cos ψ` of the state's heading
    /// supplied by the caller (`trig` must be [`Trig::of`]`(x[2])`, up to
    /// rounding).
    #[inline(always)]
    pub fn derivative_at(
        &self,
        x: &[f64; 6],
        trig: Trig,
        tau: &[f64; 3],
        current: [f64; 2],
    ) -> [f64; 6] {
        self.derivative_lanes(x, trig, tau, (current != [0.0, 0.0]).then_some(current))
    }

    /// [`Vessel::derivative_at`] for one vehicle per lane, the current
    /// (earth frame, per lane) given where the state is (`None`: still
    /// water).
    #[inline(always)]
    pub(crate) fn derivative_lanes<L: Lanes>(
        &self,
        x: &[L; 6],
        trig: Trig<L>,
        tau: &[L; 3],
        current: Option<[L; 2]>,
    ) -> [L; 6] {
        let (u, v, r) = (x[3], x[4], x[5]);
        let nd = if let Some(current) = current {
            // ν_r = ν − ν_c, ν̇ = ν̇_r − S(r)ν_c with S(r)ν_c = [−r c_v, r c_u, 0].
            let [cu, cv] = trig.body(current);
            let f = forces_lanes(&self.model, [u - cu, v - cv, r]);
            let d = self.mass_inv_times_lanes(std::array::from_fn(|k| f[k] + tau[k]));
            [d[0] + r * cv, d[1] - r * cu, d[2]]
        } else {
            let f = forces_lanes(&self.model, [u, v, r]);
            self.mass_inv_times_lanes(std::array::from_fn(|k| f[k] + tau[k]))
        };
        let [xd, yd] = trig.earth([u, v]);
        [xd, yd, r, nd[0], nd[1], nd[2]]
    }

    /// The RK4 step ([`rk4`](crate::rk4())) with `τ` held, each stage in
    /// the current where and when (`c` seconds into the step) it puts the
    /// vehicle, its heading's trig `trig` advanced by `c·k_ψ` (by
    /// `advance`, which also says whether the increment was in its range);
    /// with whether every stage's increment was.
    #[inline(always)]
    fn rk4_stages<L: Lanes>(
        &self,
        x: &[L; 6],
        trig: Trig<L>,
        tau: &[L; 3],
        dt: f64,
        water: Water<'_>,
        advance: impl Fn(&Trig<L>, L) -> (Trig<L>, bool),
    ) -> ([L; 6], bool) {
        let mut ok = true;
        let next = rk4::step(
            x,
            dt,
            #[inline(always)]
            |c, s, k| {
                let t = match k {
                    None => trig,
                    Some(k) => {
                        let (t, in_range) = advance(&trig, L::splat(c) * k[2]);
                        ok &= in_range;
                        t
                    }
                };
                let current = water.stage(s[0], s[1], c);
                self.derivative_lanes(s, t, tau, current)
            },
        );
        (next, ok)
    }

    /// One classical RK4 step of length `dt` with `τ` held, from state `x`
    /// whose heading has trig `trig`. The stage headings' trig comes from
    /// [`Trig::advanced`] (no libm call for ordinary steps), so this is the
    /// same scheme as a generic RK4 over [`Vehicle::derivative`], equal to
    /// it up to rounding (tested).
    #[inline]
    pub fn rk4_at(
        &self,
        x: &[f64; 6],
        trig: Trig,
        tau: &[f64; 3],
        dt: f64,
        water: Water<'_>,
    ) -> [f64; 6] {
        // The hot path takes every stage's trig from the Taylor series and
        // checks afterwards that all three increments were in its range; a
        // step that turned too far is redone with libm (out of line, so the
        // rarely taken call does not cost the common path register spills).
        match self.rk4_lanes(x, trig, tau, dt, water) {
            Some(next) => next,
            None => self.rk4_large_turn(x, trig, tau, dt, water),
        }
    }

    /// [`Vessel::rk4_at`] for one vehicle per lane, on its common path only:
    /// `None` when a stage of some lane turns the heading by more than the
    /// Taylor range of [`Trig::advanced`] (then step each vehicle with
    /// `rk4_at`). Each lane's result is bit-identical to `rk4_at` on that
    /// vehicle (same operations in the same order; tested).
    #[inline(always)]
    pub(crate) fn rk4_lanes<L: Lanes>(
        &self,
        x: &[L; 6],
        trig: Trig<L>,
        tau: &[L; 3],
        dt: f64,
        water: Water<'_>,
    ) -> Option<[L; 6]> {
        match self.rk4_stages(x, trig, tau, dt, water, |t, d| t.advanced_small(d)) {
            (next, true) => Some(next),
            _ => None,
        }
    }

    /// [`Vessel::rk4_at`] when a stage turns the heading by more than the
    /// Taylor range of [`Trig::advanced`].
    #[cold]
    #[inline(never)]
    fn rk4_large_turn(
        &self,
        x: &[f64; 6],
        trig: Trig,
        tau: &[f64; 3],
        dt: f64,
        water: Water<'_>,
    ) -> [f64; 6] {
        self.rk4_stages(x, trig, tau, dt, water, |t, d| (t.advanced(d), true))
            .0
    }
}

impl<H: Hydrodynamics> Vehicle for Vessel<H> {
    type State = [f64; 6];
    type Input = [f64; 3];
    #[inline]
    fn derivative(&self, x: &[f64; 6], tau: &[f64; 3], current: [f64; 2]) -> [f64; 6] {
        self.derivative_at(x, Trig::of(x[2]), tau, current)
    }
}

/// Parameters of the generic Fossen 3-DOF model (SI units; hydrodynamic
/// derivatives in SNAME notation, normally negative).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct FossenParams {
    /// Mass `m` (kg).
    pub m: f64,
    /// Yaw moment of inertia about the body origin `I_z` (kg·m²).
    pub iz: f64,
    /// Longitudinal centre-of-gravity offset `x_g` (m); makes `M_RB` couple
    /// sway and yaw.
    #[cfg_attr(feature = "serde", serde(default))]
    pub xg: f64,
    /// Added mass `X_u̇` (kg).
    pub x_udot: f64,
    /// Added mass `Y_v̇` (kg).
    pub y_vdot: f64,
    /// Added mass cross term `Y_ṙ = N_v̇` (kg·m).
    #[cfg_attr(feature = "serde", serde(default))]
    pub y_rdot: f64,
    /// Added inertia `N_ṙ` (kg·m²).
    pub n_rdot: f64,
    /// Linear damping `X_u` (kg/s).
    #[cfg_attr(feature = "serde", serde(default))]
    pub x_u: f64,
    /// Linear damping `Y_v` (kg/s).
    #[cfg_attr(feature = "serde", serde(default))]
    pub y_v: f64,
    /// Linear damping `N_r` (kg·m²/s).
    #[cfg_attr(feature = "serde", serde(default))]
    pub n_r: f64,
    /// Quadratic damping `X_|u|u` (kg/m).
    #[cfg_attr(feature = "serde", serde(default))]
    pub x_uu: f64,
    /// Quadratic damping `Y_|v|v` (kg/m).
    #[cfg_attr(feature = "serde", serde(default))]
    pub y_vv: f64,
    /// Quadratic damping `N_|r|r` (kg·m²).
    #[cfg_attr(feature = "serde", serde(default))]
    pub n_rr: f64,
}

impl FossenParams {
    /// Every coefficient (masses, inertias, hydrodynamic derivatives)
    /// multiplied by `k`: a controller-side model error.
    pub fn scaled(&self, k: f64) -> Self {
        Self {
            m: self.m * k,
            iz: self.iz * k,
            xg: self.xg,
            x_udot: self.x_udot * k,
            y_vdot: self.y_vdot * k,
            y_rdot: self.y_rdot * k,
            n_rdot: self.n_rdot * k,
            x_u: self.x_u * k,
            y_v: self.y_v * k,
            n_r: self.n_r * k,
            x_uu: self.x_uu * k,
            y_vv: self.y_vv * k,
            n_rr: self.n_rr * k,
        }
    }

    /// `M_RB + M_A`.
    pub fn mass_matrix(&self) -> Matrix3<f64> {
        let m_rb = Matrix3::new(
            self.m,
            0.0,
            0.0,
            0.0,
            self.m,
            self.m * self.xg,
            0.0,
            self.m * self.xg,
            self.iz,
        );
        let m_a = -Matrix3::new(
            self.x_udot,
            0.0,
            0.0,
            0.0,
            self.y_vdot,
            self.y_rdot,
            0.0,
            self.y_rdot,
            self.n_rdot,
        );
        m_rb + m_a
    }

    /// `C(ν)` from `M` by Fossen's 3-DOF formula (skew-symmetric).
    pub fn coriolis(&self, nu: &Vector3<f64>) -> Matrix3<f64> {
        let m = self.mass_matrix();
        let (u, v, r) = (nu[0], nu[1], nu[2]);
        let c13 = -m[(1, 1)] * v - m[(1, 2)] * r;
        let c23 = m[(0, 0)] * u;
        Matrix3::new(0.0, 0.0, c13, 0.0, 0.0, c23, -c13, -c23, 0.0)
    }

    /// `D(ν) = D_lin + diag(−X_|u|u|u|, −Y_|v|v|v|, −N_|r|r|r|)`.
    pub fn damping(&self, nu: &Vector3<f64>) -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::new(
            -self.x_u - self.x_uu * nu[0].abs(),
            -self.y_v - self.y_vv * nu[1].abs(),
            -self.n_r - self.n_rr * nu[2].abs(),
        ))
    }

    /// Earth-frame `(M_η, C_η, D_η)` at heading `ψ` and body velocity `ν`
    /// (eqs. 4–6, see the module docs for the rotation convention).
    pub fn earth_frame(
        &self,
        psi: f64,
        nu: &Vector3<f64>,
    ) -> (Matrix3<f64>, Matrix3<f64>, Matrix3<f64>) {
        let r = rotation(psi);
        let m = self.mass_matrix();
        let m_eta = r * m * r.transpose();
        let c_eta = r * (self.coriolis(nu) - m * skew(nu[2])) * r.transpose();
        let d_eta = r * self.damping(nu) * r.transpose();
        (m_eta, c_eta, d_eta)
    }

    /// Checks that every coefficient is finite and every damping derivative
    /// (`x_u` … `n_rr`) dissipative (`≤ 0`).
    pub fn validate(&self) -> Result<(), HydroError> {
        let named = [
            ("m", self.m),
            ("iz", self.iz),
            ("xg", self.xg),
            ("x_udot", self.x_udot),
            ("y_vdot", self.y_vdot),
            ("y_rdot", self.y_rdot),
            ("n_rdot", self.n_rdot),
            ("x_u", self.x_u),
            ("y_v", self.y_v),
            ("n_r", self.n_r),
            ("x_uu", self.x_uu),
            ("y_vv", self.y_vv),
            ("n_rr", self.n_rr),
        ];
        for (name, value) in named {
            if !value.is_finite() {
                return Err(HydroError::NotFinite { name, value });
            }
        }
        for (name, value) in &named[7..] {
            if *value > 0.0 {
                return Err(HydroError::NotDissipative {
                    name,
                    value: *value,
                });
            }
        }
        Ok(())
    }
}

impl Hydrodynamics for FossenParams {
    fn mass(&self) -> Matrix3<f64> {
        self.mass_matrix()
    }
    #[inline]
    fn forces(&self, nu: &Vector3<f64>) -> Vector3<f64> {
        -(self.coriolis(nu) + self.damping(nu)) * nu
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A small vessel with every coefficient set (`x_g ≠ 0`, so `M` is
    /// not diagonal); the other modules' tests use it too.
    pub(crate) fn sample() -> FossenParams {
        FossenParams {
            m: 100.0,
            iz: 50.0,
            xg: 0.3,
            x_udot: -10.0,
            y_vdot: -60.0,
            y_rdot: -5.0,
            n_rdot: -20.0,
            x_u: -5.0,
            y_v: -20.0,
            n_r: -10.0,
            x_uu: -2.0,
            y_vv: -30.0,
            n_rr: -8.0,
        }
    }

    #[test]
    fn energy_creating_damping_is_refused() {
        assert!(sample().validate().is_ok());
        let bad = FossenParams {
            y_vv: 30.0,
            ..sample()
        };
        let e = bad.validate().unwrap_err();
        assert!(e.to_string().contains("y_vv"), "{e}");
        let bad = FossenParams {
            x_u: 1e-3,
            ..sample()
        };
        assert!(bad.validate().is_err());
    }

    fn vel() -> impl Strategy<Value = Vector3<f64>> {
        (-3.0f64..3.0, -2.0f64..2.0, -1.0f64..1.0).prop_map(|(u, v, r)| Vector3::new(u, v, r))
    }

    proptest! {
        #[test]
        fn coriolis_is_skew(nu in vel()) {
            let p = sample();
            let c = p.coriolis(&nu);
            prop_assert!(nu.dot(&(c * nu)).abs() < 1e-9);
            prop_assert!((c + c.transpose()).abs().max() < 1e-12);
        }

        #[test]
        fn earth_mass_matrix_is_spd(psi in -10.0f64..10.0) {
            let (m_eta, _, _) = sample().earth_frame(psi, &Vector3::zeros());
            prop_assert!((m_eta - m_eta.transpose()).abs().max() < 1e-9);
            prop_assert!(m_eta.cholesky().is_some());
        }

        #[test]
        fn earth_and_body_frames_give_same_acceleration(psi in -4.0f64..4.0, nu in vel(),
                tau in (-500.0f64..500.0, -500.0f64..500.0, -200.0f64..200.0)) {
            let p = sample();
            let vessel = Vessel::new(p).unwrap();
            let tau = Vector3::new(tau.0, tau.1, tau.2);
            // Body frame: η̈ = R (S(r)ν + ν̇).
            let nu_dot = vessel.nu_dot(psi, &nu, &tau, [0.0, 0.0]);
            let body = rotation(psi) * (skew(nu[2]) * nu + nu_dot);
            // Earth frame: M_η η̈ = τ̄ − C_η η̇ − D_η η̇.
            let (m_eta, c_eta, d_eta) = p.earth_frame(psi, &nu);
            let eta_dot = rotation(psi) * nu;
            let earth = m_eta.try_inverse().unwrap() * (rotation(psi) * tau - c_eta * eta_dot - d_eta * eta_dot);
            prop_assert!((body - earth).abs().max() < 1e-9 * (1.0 + body.abs().max()));
        }
    }

    proptest! {
        #[test]
        fn rk4_with_carried_trig_equals_plain_rk4(psi in -20.0f64..20.0, nu in vel(),
                tau in (-500.0f64..500.0, -500.0f64..500.0, -200.0f64..200.0),
                c in (-0.5f64..0.5, -0.5f64..0.5), dt in prop::sample::select(vec![0.01, 0.05, 0.5])) {
            let vessel = Vessel::new(sample()).unwrap();
            let x = [3.0, -1.0, psi, nu[0], nu[1], nu[2]];
            let tau = [tau.0, tau.1, tau.2];
            let cur = [c.0, c.1];
            let want = crate::plain_rk4(&vessel, x, tau, dt, cur);
            let got = vessel.rk4_at(&x, Trig::of(psi), &tau, dt, Water::uniform(cur));
            for i in 0..6 {
                prop_assert!((got[i] - want[i]).abs() <= 1e-12 * (1.0 + want[i].abs()),
                    "component {}: {:?} vs {:?}", i, got, want);
            }
            // Four side by side in SIMD lanes: each gets exactly its own step.
            let y = [x[0], x[1], 0.7 - psi, -nu[1], nu[0], 0.5 * nu[2]];
            let tau_y = [-tau[1], tau[0], 0.3 * tau[2]];
            lanes_match_one_at_a_time(&vessel, [x, y, x, y], [tau, tau_y, tau_y, tau], dt, cur);
            let infante = Vessel::new(crate::InfanteParams::default()).unwrap();
            let tau_i = tau.map(|t| 2.0 * t);
            lanes_match_one_at_a_time(&infante, [y, x, y, x], [tau_i, tau, tau_y, tau_i], dt, cur);
        }
    }

    /// `rk4_lanes` over four vehicles equals `rk4_at` on each, bit for bit,
    /// and declines only steps that turn beyond the Taylor range.
    fn lanes_match_one_at_a_time<H: Hydrodynamics>(
        vessel: &Vessel<H>,
        x: [[f64; 6]; 4],
        tau: [[f64; 3]; 4],
        dt: f64,
        cur: [f64; 2],
    ) {
        use crate::lanes::{f64x4, pack, unpack};
        let trig = Trig {
            sin: f64x4::new(x.map(|s| Trig::of(s[2]).sin)),
            cos: f64x4::new(x.map(|s| Trig::of(s[2]).cos)),
        };
        let got = vessel.rk4_lanes(
            &pack([&x[0], &x[1], &x[2], &x[3]]),
            trig,
            &pack([&tau[0], &tau[1], &tau[2], &tau[3]]),
            dt,
            Water::uniform(cur),
        );
        match got {
            Some(v) => {
                for (k, lane) in unpack(&v).iter().enumerate() {
                    assert_eq!(
                        *lane,
                        vessel.rk4_at(&x[k], Trig::of(x[k][2]), &tau[k], dt, Water::uniform(cur))
                    );
                }
            }
            // |r| ≤ 1 rad/s and small forces: at 10 ms no stage turns 1/64 rad.
            None => assert!(dt > 0.01, "lanes declined an ordinary step"),
        }
    }

    #[test]
    fn kinetic_energy_never_increases_without_thrust() {
        let vessel = Vessel::new(sample()).unwrap();
        let mut x = [0.0, 0.0, 0.3, 2.0, -1.0, 0.5];
        let dt = 0.01;
        let mut e_prev = vessel.kinetic_energy(&Vector3::new(x[3], x[4], x[5]));
        let e0 = e_prev;
        for _ in 0..5000 {
            x = crate::plain_rk4(&vessel, x, [0.0; 3], dt, [0.0, 0.0]);
            let e = vessel.kinetic_energy(&Vector3::new(x[3], x[4], x[5]));
            assert!(
                e <= e_prev * (1.0 + 1e-12),
                "energy rose from {e_prev} to {e}"
            );
            e_prev = e;
        }
        assert!(
            e_prev < 0.05 * e0,
            "damping should have removed most energy: {e_prev} of {e0}"
        );
    }

    #[test]
    fn non_positive_mass_is_refused() {
        let mut p = sample();
        p.m = -1000.0;
        assert!(matches!(
            Vessel::new(p),
            Err(HydroError::MassNotPositive(_))
        ));
        p = sample();
        p.x_uu = f64::NAN;
        assert!(matches!(
            p.validate(),
            Err(HydroError::NotFinite { name: "x_uu", .. })
        ));
    }
}
