//! The REMUS 100 torpedo AUV in 6-DOF (SPEC §12; docs/theory.md §12):
//! Fossen's published model (T. I. Fossen, *Handbook of Marine Craft
//! Hydrodynamics and Motion Control*, 2nd ed., Wiley 2021, §8.4, and its
//! reference implementation `remus100.py` in Fossen's Python Vehicle
//! Simulator), with the same parameters and force models so that the
//! state derivative agrees with the reference (tested on random states
//! against values the reference computed, to 1e-9 relative).
//!
//! **State** (15): `η = (x, y, z, φ, θ, ψ)` (NED, z down; zyx Euler angles),
//! `ν = (u, v, w, p, q, r)` (body, about the centre of origin CO at the
//! hull's centre), and the actuators' states: rudder `δ_r` and stern-plane
//! `δ_s` angles (rad, ±15°) and propeller speed `n` (rpm, ±1525). **Input**:
//! the commanded `(δ_r,c, δ_s,c, n_c)`; the actuators follow them as first-
//! order lags (0.1 s for the fins, 1 s for the propeller), their states
//! clipped to the limits where they act.
//!
//! **Dynamics**, with `ν_r = ν − ν_c` relative to a horizontal current
//! (`ν_c = (Rᵀ_z(ψ)V_c, 0, 0, 0, 0)`, the reference's projection):
//!
//! ```text
//! η̇ = J(η) ν = [R_zyx(φ,θ,ψ) ν₁ ; T_zyx(φ,θ) ν₂]
//! M ν̇_r + C(ν_r) ν_r + D(ν_r) ν_r + g(η) = τ(δ_r, δ_s, n, ν_r) + τ_liftdrag + τ_crossflow
//! ν̇ = ν̇_r + (r v_c, −r u_c, 0, 0, 0, 0)
//! ```
//!
//! * mass: a prolate spheroid of the hull's length `L = 1.6 m` and diameter
//!   `0.19 m` filled with water (`m = 4/3 π ρ a b²`, `ρ = 1026 kg/m³`),
//!   inertia of the spheroid about the CG (0.02 m below the CO), moved to
//!   the CO by `M_RB = Hᵀ(r_bg) M_CG H(r_bg)`; added mass from Lamb's
//!   k-factors (surge `k₁`, sway/heave `k₂`, pitch/yaw `k'`), roll
//!   `0.3 I_x`; neutrally buoyant (`W = B`), CB at the CO;
//! * `C = C_RB(ν_r) + C_A(ν_r)` from `M` (Fossen's 6-DOF formula), with
//!   the reference's zeroing of the added-mass entries (5,1), (1,5), (5,3),
//!   (3,5), (6,1), (1,6), (6,2), (2,6) (its Munk-moment terms, which
//!   destabilise the model without quadratic rotational damping);
//! * `D`: linear damping from time constants (surge and sway 20 s, faded by
//!   `e^{−3U_r}` as quadratic drag takes over; heave 20 s; yaw 1 s) and
//!   damping ratios (roll 0.3, pitch 0.8); hull lift and drag as a wing of
//!   span 0.19 m and area `0.7 L d` (`C_D0` from Allen et al.'s `C_d = 0.42`,
//!   Oswald 0.7, linear lift), and strip-theory cross-flow drag (Hoerner's 2-D
//!   coefficient);
//! * fins: rudder and (double) stern planes of `2 × 0.00665 m²` at
//!   `x = −L/2`, lift coefficients 0.5 and 0.7, with their induced drag;
//! * propeller (0.14 m, Wageningen B3-0.72 coefficients linearised in the
//!   advance number, wake 0.944, thrust deduction 0.1): thrust and a roll
//!   torque scaled by 1/10, as the reference does to match experiments;
//! * restoring forces `g(η)` from the CG–CB offset.
//!
//! Two of the reference's choices are kept as they are, for agreement:
//! its advance speed uses the speed over ground `|ν₁|` rather than through
//! the water, and its cross-flow integral sums 21 strips of width `L/20`
//! (both ends included).
//!
//! The derivative is written once over [`Lanes`]
//! ([`Remus100::derivative_lanes`]): one vehicle, or four in SIMD lanes with
//! the model's branches as selects, each lane bit-identical to the one
//! vehicle's. One edge differs from libm: the angle of attack at the origin
//! of the x–z plane (`u_r = w_r = 0`) is taken as 0.
//!
//! Not guaranteed: the model is Fossen's, validated by him against
//! published REMUS trials; its coefficients are not re-identified here.

use crate::kinematics::Trig;
use crate::lanes::{f64x4, Lanes};
use crate::HydroError;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use std::f64::consts::PI;

type Mat6 = SMatrix<f64, 6, 6>;
type Vec6 = SVector<f64, 6>;

/// Water density (kg/m³).
const RHO: f64 = 1026.0;
/// Gravity (m/s²).
const G: f64 = 9.81;

/// REMUS 100 parameters (Fossen 2021 §8.4 and `remus100.py`); the
/// defaults are the reference's (any not given in a scenario's
/// `[vehicle.params]` keep them).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct Remus100Params {
    /// Hull length `L` (m).
    pub length: f64,
    /// Hull diameter (m).
    pub diameter: f64,
    /// CG below the CO (m).
    pub z_g: f64,
    /// Largest rudder and stern-plane angle (rad).
    pub delta_max: f64,
    /// Largest propeller speed (rpm).
    pub n_max: f64,
    /// Fin time constant (s).
    pub t_delta: f64,
    /// Propeller time constant (s).
    pub t_n: f64,
}

impl Default for Remus100Params {
    fn default() -> Self {
        Self {
            length: 1.6,
            diameter: 0.19,
            z_g: 0.02,
            delta_max: 15.0 * PI / 180.0,
            n_max: 1525.0,
            t_delta: 0.1,
            t_n: 1.0,
        }
    }
}

/// The REMUS 100 model with its derived constants (mass matrix and inverse,
/// damping, drag coefficients).
#[derive(Debug, Clone)]
pub struct Remus100 {
    p: Remus100Params,
    m_rb: Mat6,
    m_a: Mat6,
    /// The diagonal of `M_A`.
    a_diag: [f64; 6],
    m_inv: Mat6,
    /// Linear damping diagonal before the `e^{−3U_r}` fading.
    d_lin: [f64; 6],
    weight: f64,
    /// Hull reference area `0.7 L d` (m²) and parasitic drag coefficient.
    s_hull: f64,
    cd_0: f64,
    /// Hoerner's 2-D cross-flow coefficient for the hull.
    cd_2d: f64,
    /// The hull's lift slope `C_Lα` and induced-drag factor `1/(π e AR)`
    /// (`e = 0.7`).
    cl_alpha: f64,
    induced: f64,
}

/// Fin area (m²) of one rudder or stern-plane pair.
const FIN_AREA: f64 = 2.0 * 0.00665;
/// Rudder and stern-plane lift coefficients.
const CL_DELTA_R: f64 = 0.5;
const CL_DELTA_S: f64 = 0.7;
/// Propeller: diameter (m), thrust deduction, wake factor, Wageningen
/// coefficients at `J = 0` and at `J_max`.
const D_PROP: f64 = 0.14;
const T_PROP: f64 = 0.1;
const WAKE: f64 = 0.944;
const JA_MAX: f64 = 0.6632;
const KT_0: f64 = 0.4566;
const KQ_0: f64 = 0.0700;
const KT_MAX: f64 = 0.1798;
const KQ_MAX: f64 = 0.0312;

/// `S(a)`, `a × b = S(a) b`.
fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0)
}

/// Fossen's 6-DOF Coriolis–centripetal matrix from a mass matrix.
fn m2c(m: &Mat6, nu: &Vec6) -> Mat6 {
    let m = 0.5 * (m + m.transpose());
    let m11 = m.fixed_view::<3, 3>(0, 0);
    let m12 = m.fixed_view::<3, 3>(0, 3);
    let m21 = m12.transpose();
    let m22 = m.fixed_view::<3, 3>(3, 3);
    let nu1 = nu.fixed_rows::<3>(0);
    let nu2 = nu.fixed_rows::<3>(3);
    let dt1: Vector3<f64> = m11 * nu1 + m12 * nu2;
    let dt2: Vector3<f64> = m21 * nu1 + m22 * nu2;
    let mut c = Mat6::zeros();
    c.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(&dt1)));
    c.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-skew(&dt1)));
    c.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-skew(&dt2)));
    c
}

/// `atan2(y, x)` by Cephes' `atan` (Moshier 1984: range reduction to
/// `|t| ≤ tan(π/8)` and a (4, 5) rational fit, relative error below 1e-16
/// on that range), for the angle of attack in every RK4 stage: a few times
/// cheaper than libm's, equal to it within a few ulps (tested), and
/// branch-free (one vehicle or a lane each). At the origin it gives 0.
#[inline(always)]
fn atan2<L: Lanes>(y: L, x: L) -> L {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    let c = L::splat;
    let zero = c(0.0);
    let (ay, ax) = (y.abs(), x.abs());
    // atan(ay/ax) or π/2 − atan(ax/ay), so the ratio is at most 1 (0 at
    // the origin, where it is 0/0).
    let swap = ax.lt(ay);
    let t = L::select(swap, ax, ay) / L::select(swap, ay, ax);
    let t = L::select(ax.eq(zero) & ay.eq(zero), zero, t);
    // atan t for 0 ≤ t ≤ 1: reduce by π/4 above tan(π/8).
    const MOREBITS: f64 = 6.123_233_995_736_766e-17;
    let big = c(0.414_213_562_373_095_03).lt(t);
    let z = L::select(big, (t - c(1.0)) / (t + c(1.0)), t);
    let off = L::select(big, c(FRAC_PI_4), zero);
    let bits = L::select(big, c(0.5 * MOREBITS), zero);
    let z2 = z * z;
    let p = (((c(-8.750_608_600_031_904e-1) * z2 - c(1.615_753_718_733_365_2e1)) * z2
        - c(7.500_855_792_314_705e1))
        * z2
        - c(1.228_866_684_490_136_1e2))
        * z2
        - c(6.485_021_904_942_025e1);
    let q = ((((z2 + c(2.485_846_490_142_306_4e1)) * z2 + c(1.650_270_098_316_988_6e2)) * z2
        + c(4.328_810_604_912_903e2))
        * z2
        + c(4.853_903_996_359_137e2))
        * z2
        + c(1.945_506_571_482_614e2);
    let a = off + (z + z * z2 * (p / q) + bits);
    let a = L::select(swap, c(FRAC_PI_2) - a, a);
    // Quadrants.
    let a = L::select(x.lt(zero), c(PI) - a, a);
    L::select(y.lt(zero), -a, a)
}

/// `m v` for a 6×6 matrix with the pattern of REMUS's mass matrices: the
/// diagonal and the CG offset's couplings surge–pitch `(0, 4)`, `(4, 0)`
/// and sway–roll `(1, 3)`, `(3, 1)` (the CG lies on the z axis, so `M_RB`,
/// `M = M_RB + M_A` and `M⁻¹` all have it; every other entry is exactly 0,
/// tested), in ten multiplications instead of 36.
#[inline(always)]
fn coupled_mul<L: Lanes>(m: &Mat6, v: &[L; 6]) -> [L; 6] {
    let e = |i: usize, j: usize| L::splat(m[(i, j)]);
    [
        e(0, 0) * v[0] + e(0, 4) * v[4],
        e(1, 1) * v[1] + e(1, 3) * v[3],
        e(2, 2) * v[2],
        e(3, 1) * v[1] + e(3, 3) * v[3],
        e(4, 0) * v[0] + e(4, 4) * v[4],
        e(5, 5) * v[5],
    ]
}

/// `[Σ k⁰, Σ k¹, Σ k², Σ k³]` over `k = 0 … m − 1` (`m` a whole number).
#[inline(always)]
fn power_sums<L: Lanes>(m: L) -> [L; 4] {
    let c = L::splat;
    let s1 = m * (m - c(1.0)) / c(2.0);
    [
        m,
        s1,
        (m - c(1.0)) * m * (c(2.0) * m - c(1.0)) / c(6.0),
        s1 * s1,
    ]
}

/// Hoerner's 2-D cross-flow drag coefficient against `B/(2T)` (digitised
/// curve, linear interpolation, ends held).
fn hoerner(b: f64, t: f64) -> f64 {
    const X: [f64; 20] = [
        0.0109, 0.1766, 0.3530, 0.4519, 0.4728, 0.4929, 0.4933, 0.5585, 0.6464, 0.8336, 0.9880,
        1.3081, 1.6392, 1.8600, 2.3129, 2.6000, 3.0088, 3.4508, 3.7379, 4.0031,
    ];
    const Y: [f64; 20] = [
        1.9661, 1.9657, 1.8976, 1.7872, 1.5837, 1.2786, 1.2108, 1.0836, 0.9986, 0.8796, 0.8284,
        0.7599, 0.6914, 0.6571, 0.6307, 0.5962, 0.5868, 0.5859, 0.5599, 0.5593,
    ];
    let x = b / (2.0 * t);
    if x <= X[0] {
        return Y[0];
    }
    for k in 1..X.len() {
        if x <= X[k] {
            return Y[k - 1] + (x - X[k - 1]) * (Y[k] - Y[k - 1]) / (X[k] - X[k - 1]);
        }
    }
    Y[X.len() - 1]
}

impl Remus100 {
    /// The model for `p` (every length, time and limit finite and > 0).
    pub fn new(p: Remus100Params) -> Result<Self, HydroError> {
        for (name, value) in [
            ("length", p.length),
            ("diameter", p.diameter),
            ("delta_max", p.delta_max),
            ("n_max", p.n_max),
            ("t_delta", p.t_delta),
            ("t_n", p.t_n),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(HydroError::NotPositive { name, value });
            }
        }
        if !(p.z_g.is_finite() && p.z_g > 0.0) {
            // Positive metacentric height: the roll and pitch natural
            // frequencies below need the CG under the CB.
            return Err(HydroError::NotPositive {
                name: "z_g",
                value: p.z_g,
            });
        }
        let (a, b) = (p.length / 2.0, p.diameter / 2.0);
        let m = 4.0 / 3.0 * PI * RHO * a * b * b;
        let ix = 0.4 * m * b * b;
        let iy = 0.2 * m * (a * a + b * b);
        let iz = iy;
        let m_cg = Mat6::from_diagonal(&Vec6::from([m, m, m, ix, iy, iz]));
        let mut h = Mat6::identity();
        h.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&skew(&Vector3::new(0.0, 0.0, p.z_g)).transpose());
        let m_rb = h.transpose() * m_cg * h;
        // Lamb's k-factors of a prolate spheroid.
        let e = (1.0 - (b / a).powi(2)).sqrt();
        let log = ((1.0 + e) / (1.0 - e)).ln();
        let alpha_0 = 2.0 * (1.0 - e * e) / e.powi(3) * (0.5 * log - e);
        let beta_0 = 1.0 / (e * e) - (1.0 - e * e) / (2.0 * e.powi(3)) * log;
        let k1 = alpha_0 / (2.0 - alpha_0);
        let k2 = beta_0 / (2.0 - beta_0);
        let k_prime = e.powi(4) * (beta_0 - alpha_0)
            / ((2.0 - e * e) * (2.0 * e * e - (2.0 - e * e) * (beta_0 - alpha_0)));
        let m_a = Mat6::from_diagonal(&Vec6::from([
            m * k1,
            m * k2,
            m * k2,
            0.3 * ix,
            k_prime * iy,
            k_prime * iy,
        ]));
        let mass = m_rb + m_a;
        let m_inv = mass.try_inverse().ok_or(HydroError::MassNotPositive(
            "the REMUS 100 mass matrix is singular".into(),
        ))?;
        let weight = m * G;
        let w_roll = (weight * p.z_g / mass[(3, 3)]).sqrt();
        let w_pitch = (weight * p.z_g / mass[(4, 4)]).sqrt();
        let d_lin = [
            mass[(0, 0)] / 20.0,
            mass[(1, 1)] / 20.0,
            mass[(2, 2)] / 20.0,
            mass[(3, 3)] * 2.0 * 0.3 * w_roll,
            mass[(4, 4)] * 2.0 * 0.8 * w_pitch,
            mass[(5, 5)] / 1.0,
        ];
        let s_hull = 0.7 * p.length * p.diameter;
        let cd_0 = 0.42 * PI * b * b / s_hull;
        Ok(Self {
            p,
            a_diag: std::array::from_fn(|i| m_a[(i, i)]),
            m_rb: 0.5 * (m_rb + m_rb.transpose()),
            m_a,
            m_inv,
            d_lin,
            weight,
            s_hull,
            cd_0,
            cd_2d: hoerner(p.diameter, p.diameter),
            cl_alpha: {
                let ar = p.diameter * p.diameter / s_hull;
                PI * ar / (1.0 + (1.0 + (ar / 2.0).powi(2)).sqrt())
            },
            induced: 1.0 / (PI * 0.7 * (p.diameter * p.diameter / s_hull)),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &Remus100Params {
        &self.p
    }

    /// `M = M_RB + M_A` (about the CO).
    pub fn mass(&self) -> Mat6 {
        self.m_rb + self.m_a
    }

    /// `C(ν_r) = C_RB(ν_r) + C_A(ν_r)` with the reference's zeroed
    /// added-mass entries.
    pub fn coriolis(&self, nu_r: &Vec6) -> Mat6 {
        let mut ca = m2c(&self.m_a, nu_r);
        for (i, j) in [
            (4, 0),
            (0, 4),
            (4, 2),
            (2, 4),
            (5, 0),
            (0, 5),
            (5, 1),
            (1, 5),
        ] {
            ca[(i, j)] = 0.0;
        }
        m2c(&self.m_rb, nu_r) + ca
    }

    /// `C(ν_r) ν_r` without forming the matrices (what the derivative
    /// needs; equal to [`Remus100::coriolis`]`(ν_r) · ν_r` to rounding,
    /// tested): the rigid body's `[ν₂ × Δ₁; ν₁ × Δ₁ + ν₂ × Δ₂]` with
    /// `Δ = M_RB ν` (`S(a)b = a × b` in Fossen's block form), and the added
    /// mass's closed form for a diagonal `M_A = diag(a₁…a₆)` with the
    /// reference's zeroed Munk entries: `[0, −a₃wp, a₂vp, (a₃ − a₂)vw +
    /// (a₆ − a₅)qr, (a₄ − a₆)pr, (a₅ − a₄)pq]`.
    #[inline(always)]
    fn coriolis_force<L: Lanes>(&self, nu: &[L; 6]) -> [L; 6] {
        let d = coupled_mul(&self.m_rb, nu);
        let (v1, v2) = ([nu[0], nu[1], nu[2]], [nu[3], nu[4], nu[5]]);
        let cross = |a: [L; 3], b: [L; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let (d1, d2) = ([d[0], d[1], d[2]], [d[3], d[4], d[5]]);
        let top = cross(v2, d1);
        let (b1, b2) = (cross(v1, d1), cross(v2, d2));
        let a = &self.a_diag;
        let c = L::splat;
        let [_, v, w, p, q, r] = *nu;
        [
            top[0],
            top[1] - c(a[2]) * w * p,
            top[2] + c(a[1]) * v * p,
            b1[0] + b2[0] + c(a[2] - a[1]) * v * w + c(a[5] - a[4]) * q * r,
            b1[1] + b2[1] + c(a[3] - a[5]) * p * r,
            b1[2] + b2[2] + c(a[4] - a[3]) * p * q,
        ]
    }

    /// The linear damping matrix at relative speed `U_r` (m/s).
    pub fn damping(&self, u_r: f64) -> Mat6 {
        let fade = (-3.0 * u_r).exp();
        let mut d = self.d_lin;
        d[0] *= fade;
        d[1] *= fade;
        Mat6::from_diagonal(&Vec6::from(d))
    }

    /// Hull lift and drag as a wing at angle of attack `α` (rad) and
    /// relative speed `U_r` (Beard & McLain 2012, as the reference): the
    /// surge and heave forces `(X, Z)`, from the relative `(u_r, w_r)`.
    #[inline(always)]
    fn lift_drag<L: Lanes>(&self, alpha: L, u_r: L, (ur, wr): (L, L)) -> (L, L) {
        let c = L::splat;
        let cl = c(self.cl_alpha) * alpha;
        let cd = c(self.cd_0) + cl * cl * c(self.induced);
        let q = c(0.5 * RHO) * u_r * u_r * c(self.s_hull);
        let (f_drag, f_lift) = (q * cd, q * cl);
        // sin α and cos α from the velocity α is the angle of (no libm).
        let h = (ur * ur + wr * wr).sqrt();
        let moving = c(0.0).lt(h);
        let (sa, ca) = (
            L::select(moving, wr / h, c(0.0)),
            L::select(moving, ur / h, c(1.0)),
        );
        (
            ca * (-f_drag) - sa * (-f_lift),
            sa * (-f_drag) + ca * (-f_lift),
        )
    }

    /// Strip-theory cross-flow drag in sway and yaw (21 strips of `L/20`
    /// from bow to stern, as the reference sums them): `(Y, N)` from the
    /// relative sway and yaw rates `(v_r, r)`.
    #[inline(always)]
    fn cross_flow<L: Lanes>(&self, v_r: L, r: L) -> (L, L) {
        let c = L::splat;
        let zero = c(0.0);
        let (l, t) = (self.p.length, self.p.diameter);
        let dx = l / 20.0;
        // Σ_k |a_k| a_k and Σ_k x_k |a_k| a_k over the strips x_k = x₀ +
        // k dx, k = 0…20, with a_k = v + x_k r = A + B k: in closed form on
        // each side of the strip where a_k changes sign (power sums of k),
        // not strip by strip (tested against the strip sum).
        let x0 = -l / 2.0;
        let (a, b) = (v_r + c(x0) * r, c(dx) * r);
        // The first strip at or past the sign change, ⌈−A/B⌉ clamped to
        // 0…21 (0 when B = 0: no change). The ceiling of a ratio in (0, 21)
        // by rounding to a whole number (adding 2⁵²) and stepping up if it
        // rounded down: no libm, no branch.
        let ratio = -a / b;
        const WHOLE: f64 = 4_503_599_627_370_496.0;
        let near = (ratio + c(WHOLE)) - c(WHOLE);
        let ceil = near + L::select(near.lt(ratio), c(1.0), zero);
        let inner = L::select(c(21.0).le(ratio), c(21.0), ceil);
        let split = L::select(b.eq(zero), zero, L::select(zero.lt(ratio), inner, zero));
        let (mut sy, mut sn) = (zero, zero);
        for (lo, hi) in [(zero, split), (split, c(21.0))] {
            // The sign of a_k on [lo, hi): that of its midpoint. An empty
            // side adds zero.
            let mid = a + b * c(0.5) * (lo + hi - c(1.0));
            let sign = L::select(zero.le(mid), c(1.0), c(-1.0));
            let (p_hi, p_lo) = (power_sums(hi), power_sums(lo));
            let s = [
                p_hi[0] - p_lo[0],
                p_hi[1] - p_lo[1],
                p_hi[2] - p_lo[2],
                p_hi[3] - p_lo[3],
            ];
            let two_ab = c(2.0) * a * b;
            let q = a * a * s[0] + two_ab * s[1] + b * b * s[2];
            let q1 = a * a * s[1] + two_ab * s[2] + b * b * s[3];
            sy = sy + sign * q;
            sn = sn + sign * (c(x0) * q + c(dx) * q1);
        }
        let k = c(-0.5 * RHO * t * self.cd_2d * dx);
        (k * sy, k * sn)
    }

    /// Propeller thrust and roll torque (N, N·m) at `n` rpm and speed `U`
    /// (m/s).
    pub fn propeller(n: f64, speed: f64) -> (f64, f64) {
        Self::propeller_lanes(n, speed)
    }

    /// [`Remus100::propeller`] for one vehicle per lane.
    #[inline(always)]
    fn propeller_lanes<L: Lanes>(n: L, speed: L) -> (L, L) {
        let c = L::splat;
        let n_rps = n / c(60.0);
        let d4 = RHO * D_PROP.powi(4);
        let d5 = d4 * D_PROP;
        let an = n_rps.abs();
        let j = c(WAKE) * speed / c(D_PROP) * an;
        let ahead = (
            c(d4) * (c(KT_0) * an * n_rps + c((KT_MAX - KT_0) / JA_MAX) * j),
            c(d5) * (c(KQ_0) * an * n_rps + c((KQ_MAX - KQ_0) / JA_MAX) * j),
        );
        let astern = (c(d4 * KT_0) * an * n_rps, c(d5 * KQ_0) * an * n_rps);
        let fwd = c(0.0).lt(n_rps);
        (
            L::select(fwd, ahead.0, astern.0),
            L::select(fwd, ahead.1, astern.1),
        )
    }

    /// `ẋ` for the 15-state `x = (η, ν, δ_r, δ_s, n)`, commands
    /// `u = (δ_r,c, δ_s,c, n_c)` and the earth-frame horizontal current
    /// `[c_x, c_y]` (m/s).
    pub fn derivative(&self, x: &[f64; 15], u: &[f64; 3], current: [f64; 2]) -> [f64; 15] {
        self.derivative_at(x, u, current, &Attitude::of_state(x))
    }

    /// [`Remus100::derivative`] with the attitude's trig given (`trig` must
    /// be that of `x[3..6]`): each angle's sine and cosine computed once,
    /// or carried by the caller.
    #[inline]
    pub fn derivative_at(
        &self,
        x: &[f64; 15],
        u: &[f64; 3],
        current: [f64; 2],
        trig: &Attitude,
    ) -> [f64; 15] {
        self.derivative_lanes(x, u, current, trig)
    }

    /// [`Remus100::derivative_at`] for one vehicle per lane (the same
    /// operations in the same order, so each lane is bit-identical to the
    /// one-vehicle derivative; tested). The model's branches — actuator
    /// limits, propeller ahead or astern, the quadrant of the angle of
    /// attack, the cross-flow's sign change — are selects.
    ///
    /// Never inlined: one copy of this long body called four times per RK4
    /// step measured 3–5 % faster than four inlined copies (instruction
    /// cache and register pressure), for one vehicle and for four.
    #[inline(never)]
    pub fn derivative_lanes<L: Lanes>(
        &self,
        x: &[L; 15],
        u: &[L; 3],
        current: [L; 2],
        trig: &Attitude<L>,
    ) -> [L; 15] {
        let c = L::splat;
        let zero = c(0.0);
        let (spsi, cpsi) = (trig.psi.sin, trig.psi.cos);
        let nu: [L; 6] = [x[6], x[7], x[8], x[9], x[10], x[11]];
        let (u_c, v_c) = (
            current[0] * cpsi + current[1] * spsi,
            -current[0] * spsi + current[1] * cpsi,
        );
        let nu_r: [L; 6] = [nu[0] - u_c, nu[1] - v_c, nu[2], nu[3], nu[4], nu[5]];
        let alpha = atan2(nu_r[2], nu_r[0]);
        let speed = (nu[0] * nu[0] + nu[1] * nu[1] + nu[2] * nu[2]).sqrt();
        let u_rel = (nu_r[0] * nu_r[0] + nu_r[1] * nu_r[1] + nu_r[2] * nu_r[2]).sqrt();
        // The actuators act within their limits.
        let clip = |v: L, m: f64| L::select(c(m).le(v), c(m), L::select(v.le(c(-m)), c(-m), v));
        let delta_r = clip(x[12], self.p.delta_max);
        let delta_s = clip(x[13], self.p.delta_max);
        let n = clip(x[14], self.p.n_max);
        let (x_prop, k_prop) = Self::propeller_lanes(n, speed);
        let u_rh2 = nu_r[0] * nu_r[0] + nu_r[1] * nu_r[1];
        let u_rv2 = nu_r[0] * nu_r[0] + nu_r[2] * nu_r[2];
        let (fin_r, fin_s) = (
            c(-0.5 * RHO) * u_rh2 * c(FIN_AREA) * c(CL_DELTA_R),
            c(-0.5 * RHO) * u_rv2 * c(FIN_AREA) * c(CL_DELTA_S),
        );
        let x_r = fin_r * delta_r * delta_r;
        let x_s = fin_s * delta_s * delta_s;
        let y_r = fin_r * delta_r;
        let z_s = fin_s * delta_s;
        let x_fin = -self.p.length / 2.0;
        let tau = [
            c(1.0 - T_PROP) * x_prop + x_r + x_s,
            y_r,
            z_s,
            k_prop / c(10.0),
            c(-x_fin) * z_s,
            c(x_fin) * y_r,
        ];
        // The linear damping is diagonal: `D ν_r` element by element.
        let fade = (c(-3.0) * u_rel).map(f64::exp);
        let d = &self.d_lin;
        let damp = [
            c(d[0]) * fade * nu_r[0],
            c(d[1]) * fade * nu_r[1],
            c(d[2]) * nu_r[2],
            c(d[3]) * nu_r[3],
            c(d[4]) * nu_r[4],
            c(d[5]) * nu_r[5],
        ];
        let (x_ld, z_ld) = self.lift_drag(alpha, u_rel, (nu_r[0], nu_r[2]));
        let (y_cf, n_cf) = self.cross_flow(nu_r[1], nu_r[5]);
        let zw = self.p.z_g * self.weight;
        let restoring = [
            zero,
            zero,
            zero,
            c(zw) * trig.theta.cos * trig.phi.sin,
            c(zw) * trig.theta.sin,
            zero,
        ];
        let lift = [x_ld, zero, z_ld, zero, zero, zero];
        let cross = [zero, y_cf, zero, zero, zero, n_cf];
        let cor = self.coriolis_force(&nu_r);
        let mut sum = tau;
        for i in 0..6 {
            sum[i] = tau[i] + lift[i] + cross[i] - cor[i] - damp[i] - restoring[i];
        }
        let m_sum = coupled_mul(&self.m_inv, &sum);
        let turn = [nu[5] * v_c, -nu[5] * u_c, zero, zero, zero, zero];
        let eta_dot = kinematics(trig, &nu);
        let mut out = [zero; 15];
        out[..6].copy_from_slice(&eta_dot);
        for i in 0..6 {
            out[6 + i] = m_sum[i] + turn[i];
        }
        out[12] = (u[0] - delta_r) / c(self.p.t_delta);
        out[13] = (u[1] - delta_s) / c(self.p.t_delta);
        out[14] = (u[2] - n) / c(self.p.t_n);
        out
    }
}

/// The sines and cosines of the Euler angles `φ, θ, ψ`: what the
/// kinematics, the current's rotation and the restoring forces share, so
/// that a caller stepping many vehicles can carry them from step to step
/// ([`Attitude::advanced`]) instead of calling libm in every RK4 stage.
/// `L` is `f64` for one vehicle or a [`Lanes`] vector for several.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attitude<L = f64> {
    /// Roll.
    pub phi: Trig<L>,
    /// Pitch.
    pub theta: Trig<L>,
    /// Yaw.
    pub psi: Trig<L>,
}

impl Attitude {
    /// By libm.
    #[inline]
    pub fn of(phi: f64, theta: f64, psi: f64) -> Self {
        Self {
            phi: Trig::of(phi),
            theta: Trig::of(theta),
            psi: Trig::of(psi),
        }
    }

    /// The attitude of the 15-state `x`, by libm.
    #[inline]
    pub fn of_state(x: &[f64; 15]) -> Self {
        Self::of(x[3], x[4], x[5])
    }

    /// The attitude after the angles grew by `d = [δφ, δθ, δψ]`
    /// ([`Trig::advanced`]: a few multiplications for increments up to
    /// 1/64 rad, libm beyond; a few ulps from [`Attitude::of`]).
    #[inline]
    pub fn advanced(&self, d: [f64; 3]) -> Self {
        Self {
            phi: self.phi.advanced(d[0]),
            theta: self.theta.advanced(d[1]),
            psi: self.psi.advanced(d[2]),
        }
    }

    /// Four vehicles' attitudes, one per lane.
    #[inline(always)]
    pub fn pack(a: [&Attitude; 4]) -> Attitude<f64x4> {
        let t = |f: fn(&Attitude) -> f64| f64x4::new(a.map(f));
        Attitude {
            phi: Trig {
                sin: t(|a| a.phi.sin),
                cos: t(|a| a.phi.cos),
            },
            theta: Trig {
                sin: t(|a| a.theta.sin),
                cos: t(|a| a.theta.cos),
            },
            psi: Trig {
                sin: t(|a| a.psi.sin),
                cos: t(|a| a.psi.cos),
            },
        }
    }
}

impl<L: Lanes> Attitude<L> {
    /// The Taylor path of [`Attitude::advanced`] alone
    /// ([`Trig::advanced_small`]), with whether every increment of every
    /// lane was in its range (`false`: the result is meaningless).
    #[inline(always)]
    pub fn advanced_small(&self, d: [L; 3]) -> (Self, bool) {
        let (phi, a) = self.phi.advanced_small(d[0]);
        let (theta, b) = self.theta.advanced_small(d[1]);
        let (psi, c) = self.psi.advanced_small(d[2]);
        (Self { phi, theta, psi }, a & b & c)
    }

    /// Lane `k` (one vehicle's attitude).
    #[inline(always)]
    pub fn lane(&self, k: usize) -> Attitude {
        Attitude {
            phi: self.phi.lane(k),
            theta: self.theta.lane(k),
            psi: self.psi.lane(k),
        }
    }
}

/// `η̇ = [R_zyx(φ, θ, ψ) ν₁; T_zyx(φ, θ) ν₂]` (singular at `θ = ±90°`).
pub fn euler_kinematics(phi: f64, theta: f64, psi: f64, nu: &Vec6) -> [f64; 6] {
    kinematics(&Attitude::of(phi, theta, psi), &(*nu).into())
}

/// The velocity over ground `R_zyx(φ, θ, ψ) ν₁` alone (m/s, NED) of the
/// 15-state `x` with its attitude `a`: the first three of
/// [`euler_kinematics`].
#[inline]
pub fn ground_velocity(x: &[f64; 15], a: &Attitude) -> [f64; 3] {
    to_earth(a, [x[6], x[7], x[8]])
}

/// `R_zyx(φ, θ, ψ) v`: a body-frame vector in the earth frame (NED).
#[inline(always)]
fn to_earth<L: Lanes>(a: &Attitude<L>, [u, v, w]: [L; 3]) -> [L; 3] {
    let ((sphi, cphi), (sth, cth), (spsi, cpsi)) = (
        (a.phi.sin, a.phi.cos),
        (a.theta.sin, a.theta.cos),
        (a.psi.sin, a.psi.cos),
    );
    [
        cpsi * cth * u
            + (-spsi * cphi + cpsi * sth * sphi) * v
            + (spsi * sphi + cpsi * cphi * sth) * w,
        spsi * cth * u
            + (cpsi * cphi + sphi * sth * spsi) * v
            + (-cpsi * sphi + sth * spsi * cphi) * w,
        -sth * u + cth * sphi * v + cth * cphi * w,
    ]
}

#[inline(always)]
fn kinematics<L: Lanes>(t: &Attitude<L>, nu: &[L; 6]) -> [L; 6] {
    let [x, y, z] = to_earth(t, [nu[0], nu[1], nu[2]]);
    let (sphi, cphi, sth, cth) = (t.phi.sin, t.phi.cos, t.theta.sin, t.theta.cos);
    let c = L::splat;
    let ic = c(1.0) / cth;
    let [p, q, r] = [nu[3], nu[4], nu[5]];
    [
        x,
        y,
        z,
        c(1.0) * p + sphi * sth * ic * q + cphi * sth * ic * r,
        c(0.0) * p + cphi * q + -sphi * r,
        c(0.0) * p + sphi * ic * q + cphi * ic * r,
    ]
}

impl crate::Vehicle for Remus100 {
    type State = [f64; 15];
    type Input = [f64; 3];
    fn derivative(&self, x: &[f64; 15], u: &[f64; 3], current: [f64; 2]) -> [f64; 15] {
        Remus100::derivative(self, x, u, current)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    struct Case {
        x: [f64; 15],
        u: [f64; 3],
        current: [f64; 2],
        xdot: [f64; 15],
    }

    /// States, commands and currents drawn at random (seeded) and the
    /// derivative Fossen's `remus100.py` computed for them (Python
    /// Vehicle Simulator at commit c717e07: `dynamics` with a unit step,
    /// `ν̇ = ν(1) − ν(0)`, and `Rzyx`, `Tzyx` for `η̇`). The last two run the
    /// propeller astern (its braking branch); the last one also goes astern.
    const REFERENCE: [Case; 8] = [
        Case {
            x: [
                15.093447303985371,
                -42.756371333245724,
                21.435280172267568,
                -0.08058664985244868,
                -0.35360086018023457,
                0.04461439913652132,
                0.2862400144165652,
                -0.039812589802568465,
                -0.2580867458552286,
                -0.24557219199368097,
                -0.04528848651449163,
                0.19611127480322282,
                -0.1880990194251772,
                -0.13838051769649273,
                941.1498336083839,
            ],
            u: [0.2686253654742034, 0.04626176917049918, 604.9377238424397],
            current: [-0.09447179438612038, -0.13149903026387363],
            xdot: [
                0.3588425816963982,
                -0.044499269834721765,
                -0.13920838010610137,
                -0.31907047322231524,
                -0.029354659155667158,
                0.21225216240391168,
                1.020167964586805,
                0.03969446692184177,
                0.10823516673138184,
                4.4681817675081925,
                0.22960086449950745,
                -0.44738236146485283,
                4.567243848993805,
                1.8464228686699191,
                -336.2121097659442,
            ],
        },
        Case {
            x: [
                35.84684590486795,
                -21.039071366832374,
                5.770203334297501,
                -0.22932465715297898,
                -0.15321454071845253,
                1.8967581547201888,
                0.6156706738250561,
                0.04896009819747976,
                0.08334808135571042,
                -0.07656147436456126,
                0.028646679425734678,
                -0.2623266150160061,
                -0.22019941501688367,
                -0.14702064359033673,
                1020.5999597726789,
            ],
            u: [-0.0434446165983583, -0.11151169777392508, 892.9818418491491],
            current: [-0.46736840872456775, -0.14083777307713405],
            xdot: [
                -0.2545346576785283,
                0.5449584605878829,
                0.16317707180711064,
                -0.03610667191735224,
                -0.03173535004006398,
                -0.26507610942284865,
                1.008498660022792,
                0.8922332085376634,
                -0.06964391258536319,
                12.394872495240307,
                0.04514424195070717,
                1.6417730814993703,
                1.7675479841852537,
                0.35508945816411647,
                -127.61811792352978,
            ],
        },
        Case {
            x: [
                29.43794815224912,
                19.899443372957123,
                9.763860428886115,
                0.04465422615520259,
                0.020157203049161132,
                2.250824973440573,
                1.8777241657102004,
                -0.12723734106588808,
                0.2881049084955492,
                -0.22916053304702272,
                -0.04912630692886366,
                0.15428455773914962,
                -0.17400773266974762,
                -0.0055184497620971995,
                58.81088557115649,
            ],
            u: [0.10092951392063709, 0.15874251972768788, 873.8645589230106],
            current: [0.06970526671651278, -0.21560425677296344],
            xdot: [
                -1.0752423465037122,
                1.5521745122107966,
                0.24423349827814533,
                -0.22609747723149792,
                -0.055964504306616994,
                0.15196866571065754,
                -0.9050159373481973,
                0.00942931090120383,
                -0.47110517265635177,
                0.5440849124865857,
                0.10732084062919418,
                -0.8436368785405447,
                2.7493724659038468,
                1.6426096948978508,
                815.0536733518541,
            ],
        },
        Case {
            x: [
                19.52953662736593,
                9.436987710501846,
                23.19580817129969,
                -0.026276801219152157,
                0.27197422441003316,
                2.668086570647624,
                1.290426176065182,
                0.0984913232848047,
                -0.26359834344166816,
                0.12089521278265436,
                0.08827731271660127,
                0.29585756367998045,
                0.16096239330485745,
                -0.10770223395292539,
                578.6871636700662,
            ],
            u: [0.10119162953051292, -0.28646224316664687, 704.0853116071429],
            current: [0.17068022023669294, -0.4030925603034668],
            xdot: [
                -1.0843548633123254,
                0.452759281057803,
                -0.6029659253463008,
                0.202730049723786,
                0.09602013381928177,
                0.30463364286570044,
                -0.3849424768755333,
                -0.008329390208810558,
                0.3897831613848116,
                2.1703654498117704,
                -0.1257047695290468,
                -0.8226660501091749,
                -0.5977076377434454,
                -1.7876000921372148,
                125.39814793707671,
            ],
        },
        Case {
            x: [
                -44.10455806686896,
                26.823298847252076,
                5.173608880747369,
                -0.15143109978185143,
                -0.08724023749341836,
                2.2285318447577964,
                0.38533699276031885,
                -0.030487559430401434,
                0.029663945486422427,
                0.23003029586490747,
                0.1915679027014448,
                0.2183906818191091,
                -0.11078946774305143,
                -0.04235174139415071,
                538.1567479974372,
            ],
            u: [0.23051569631893015, 0.27463872237839476, 230.15438133144116],
            current: [-0.06229032090238923, -0.05639131435918802],
            xdot: [
                -0.2125541088231952,
                0.317137549169719,
                0.06736887011380752,
                0.21367548110104692,
                0.2223205303167655,
                0.18770672075468667,
                0.25308556921328174,
                0.10278993650556785,
                0.05739769145654386,
                5.791985072392909,
                -0.17535331293736267,
                -0.58828950324277,
                3.4130516406198157,
                3.1699046377254545,
                -308.00236666599596,
            ],
        },
        Case {
            x: [
                -26.66639163191389,
                -1.5037269658643382,
                23.564940149290226,
                -0.14235202842087724,
                -0.39672511729194887,
                -0.48632099324803235,
                1.0492832176578684,
                0.03980473422383518,
                0.27185875531505715,
                0.11429619428158672,
                0.00929485984246703,
                0.07055564964547661,
                0.08810004122475068,
                -0.2230035533881049,
                1349.2995150869283,
            ],
            u: [0.1679816944236437, 0.2247079104806859, 1216.7565098247633],
            current: [-0.009967373689955364, -0.08754326599060178],
            xdot: [
                0.8020233435605615,
                -0.33581015177023815,
                0.6484419549339161,
                0.08558916017278877,
                0.019210695754478705,
                0.07429358715487423,
                1.6019445174114486,
                -0.007411652745739461,
                -0.17520506298042993,
                5.655019452519952,
                0.3028965841300112,
                -0.14391669482005795,
                0.7988165319889301,
                4.477114638687907,
                -132.54300526216502,
            ],
        },
        Case {
            x: [
                -39.64629062896758,
                13.428956568570904,
                2.4899128647475033,
                -0.2595914304941851,
                -0.23298945164306845,
                -2.026180873367416,
                0.9821234001343897,
                -0.2684546376658398,
                -0.299860030859186,
                -0.20924104063234322,
                -0.23912137918644208,
                -0.0818340467792574,
                -0.23724955666692715,
                0.18716618868690982,
                342.2069633654362,
            ],
            u: [
                -0.21086970880146513,
                -0.14864534606575364,
                529.7690577318948,
            ],
            current: [0.15797744297297348, -0.11633326761944596],
            xdot: [
                -0.7448514095587642,
                -0.7560468771049891,
                0.011823746479843833,
                -0.2050377281148747,
                -0.2521152303011096,
                -0.018205045526828157,
                -0.28435501665281304,
                0.9563000585170371,
                0.00534958529666818,
                13.591471543531792,
                0.4754406673259254,
                0.40272957963829137,
                0.2637984786546202,
                -3.3581153475266348,
                187.5620943664586,
            ],
        },
        Case {
            x: [
                34.893692648461496,
                49.31027217047139,
                18.639578366397348,
                -0.009699206150238338,
                -0.33129227075506756,
                -2.386874299510989,
                -0.3,
                -0.14114586496969195,
                0.1973132268729363,
                -0.2031368336841411,
                -0.2861425673728511,
                0.27059134372482124,
                0.014128697521062383,
                -0.17669873055045465,
                129.51727764634302,
            ],
            u: [
                -0.2837745051466989,
                0.016865664562983884,
                1492.2143951464334,
            ],
            current: [-0.13048489834463245, -0.12699387377451793],
            xdot: [
                0.15834912434757079,
                0.3400410630495129,
                0.09029006011498743,
                -0.29716221814106986,
                -0.2835046280292699,
                0.2890729025173227,
                1.6706732406318867,
                0.11445529486658747,
                0.09572851230649065,
                1.3917284815890247,
                0.5121042755802893,
                -0.824813668494565,
                -2.979032026677613,
                1.9356439511343853,
                1362.6971175000904,
            ],
        },
    ];

    #[test]
    fn the_derivative_matches_fossen_s_reference_implementation() {
        let m = Remus100::new(Remus100Params::default()).unwrap();
        for (k, c) in REFERENCE.iter().enumerate() {
            let got = m.derivative(&c.x, &c.u, c.current);
            for i in 0..15 {
                let (a, b) = (got[i], c.xdot[i]);
                assert!(
                    (a - b).abs() <= 1e-9 * b.abs().max(1e-3),
                    "case {k}, state {i}: {a} vs {b}"
                );
            }
        }
    }

    fn rk4(m: &Remus100, x: [f64; 15], u: [f64; 3], dt: f64) -> [f64; 15] {
        crate::plain_rk4(m, x, u, dt, [0.0, 0.0])
    }

    #[test]
    fn full_rpm_flies_it_at_about_two_and_a_half_metres_per_second() {
        // Fossen sizes the propeller map for 2.5 m/s at 1525 rpm.
        let m = Remus100::new(Remus100Params::default()).unwrap();
        let mut x = [0.0; 15];
        x[2] = 20.0;
        for _ in 0..6000 {
            x = rk4(&m, x, [0.0, 0.0, 1525.0], 0.05);
        }
        let u = x[6];
        assert!((u - 2.5).abs() < 0.1, "steady surge {u} m/s");
        assert!((x[14] - 1525.0).abs() < 1e-6);
        // Straight and level but for the propeller's torque, which the
        // restoring moment balances at a small roll (about 1 degree) that
        // barely couples into sway and yaw.
        assert!(x[3].abs() < 2f64.to_radians(), "roll {}", x[3]);
        assert!(
            x[7].abs() < 1e-3 && x[8].abs() < 1e-9 && x[11].abs() < 1e-6,
            "{x:?}"
        );
    }

    #[test]
    fn the_rudder_turns_it_to_starboard_for_a_positive_angle() {
        // Y_r = −q A C_L δ_r acts at x_r = −L/2: a positive angle pushes the
        // stern to port and yaws the bow to starboard (r > 0, NED).
        let m = Remus100::new(Remus100Params::default()).unwrap();
        let turn = |delta: f64| {
            let mut x = [0.0; 15];
            x[2] = 20.0;
            x[6] = 1.5;
            for _ in 0..400 {
                x = rk4(&m, x, [delta, 0.0, 1000.0], 0.05);
            }
            x[11]
        };
        let (right, left) = (turn(0.1), turn(-0.1));
        assert!(right > 0.01 && left < -0.01, "{right} {left}");
        // Mirror images but for the propeller torque's small roll.
        assert!((right + left).abs() < 0.05 * right, "{right} {left}");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]
        /// The mass matrices have the pattern `coupled_mul` assumes, for
        /// any CG depth.
        #[test]
        fn mass_matrices_couple_only_surge_pitch_and_sway_roll(z_g in 0.001f64..0.1) {
            let m = Remus100::new(Remus100Params { z_g, ..Remus100Params::default() }).unwrap();
            let on = |i: usize, j: usize| i == j || matches!((i, j), (0, 4) | (4, 0) | (1, 3) | (3, 1));
            for mat in [m.m_rb, m.m_inv, m.mass()] {
                for i in 0..6 {
                    for j in 0..6 {
                        prop_assert!(on(i, j) || mat[(i, j)] == 0.0, "({i}, {j}) = {}", mat[(i, j)]);
                    }
                }
            }
        }

        /// The fast `atan2` is libm's within a few ulps.
        #[test]
        fn fast_atan2_is_libm_s(y in -10.0f64..10.0, x in -10.0f64..10.0) {
            let (a, b) = (atan2(y, x), y.atan2(x));
            prop_assert!((a - b).abs() <= 4.0 * f64::EPSILON * b.abs().max(1e-300), "{a} vs {b}");
        }

        /// Four states in SIMD lanes give each state's one-vehicle
        /// derivative bit for bit: every branch of the model (fins and
        /// propeller at and past their limits, ahead and astern, every
        /// quadrant of the angle of attack, the cross-flow sign change
        /// anywhere along the hull, a vehicle at rest) in one lane or
        /// another.
        #[test]
        fn four_derivatives_in_lanes_are_four_derivatives(
            nu in proptest::array::uniform4(proptest::array::uniform6(-2.0f64..2.0)),
            ang in proptest::array::uniform4(proptest::array::uniform3(-1.2f64..1.2)),
            act in proptest::array::uniform4(proptest::array::uniform3(-1.5f64..1.5)),
            u in proptest::array::uniform4(proptest::array::uniform3(-1.5f64..1.5)),
            current in proptest::array::uniform2(-0.5f64..0.5),
            rest in 0usize..5,
        ) {
            let m = Remus100::new(Remus100Params::default()).unwrap();
            let dmax = m.p.delta_max;
            let state = |k: usize| {
                let mut x = [0.0; 15];
                x[2] = 20.0;
                x[3..6].copy_from_slice(&ang[k]);
                if k != rest {
                    x[6..12].copy_from_slice(&nu[k]);
                }
                // Fins to ±1.5 δ_max and the propeller to ±1.5 n_max.
                x[12] = act[k][0] * dmax;
                x[13] = act[k][1] * dmax;
                x[14] = act[k][2] * m.p.n_max;
                x
            };
            let cmd = |k: usize| [u[k][0] * dmax, u[k][1] * dmax, u[k][2] * m.p.n_max];
            let xs = [state(0), state(1), state(2), state(3)];
            let us = [cmd(0), cmd(1), cmd(2), cmd(3)];
            let att = xs.map(|x| Attitude::of_state(&x));
            let lanes = m.derivative_lanes(
                &crate::lanes::pack([&xs[0], &xs[1], &xs[2], &xs[3]]),
                &crate::lanes::pack([&us[0], &us[1], &us[2], &us[3]]),
                current.map(f64x4::splat),
                &Attitude::pack([&att[0], &att[1], &att[2], &att[3]]),
            );
            let got = crate::lanes::unpack(&lanes);
            for k in 0..4 {
                let one = m.derivative_at(&xs[k], &us[k], current, &att[k]);
                for i in 0..15 {
                    prop_assert_eq!(got[k][i].to_bits(), one[i].to_bits(), "lane {}, state {}", k, i);
                }
            }
        }

        /// The closed-form cross-flow sums equal the reference's strip by
        /// strip sum.
        #[test]
        fn cross_flow_in_closed_form_is_the_strip_sum(
            v in -2.0f64..2.0,
            r in prop_oneof![Just(0.0), -1.0f64..1.0],
        ) {
            let m = Remus100::new(Remus100Params::default()).unwrap();
            let nu = Vec6::from([1.0, v, 0.0, 0.0, 0.0, r]);
            let (l, t) = (1.6, 0.19);
            let dx = l / 20.0;
            let (mut yh, mut nh, mut x) = (0.0, 0.0, -l / 2.0);
            for _ in 0..=20 {
                let a = v + x * r;
                yh -= 0.5 * RHO * t * m.cd_2d * a.abs() * a * dx;
                nh -= 0.5 * RHO * t * m.cd_2d * x * a.abs() * a * dx;
                x += dx;
            }
            let f = m.cross_flow(nu[1], nu[5]);
            let scale = 1.0 + yh.abs() + nh.abs();
            prop_assert!((f.0 - yh).abs() < 1e-12 * scale, "{} vs {yh}", f.0);
            prop_assert!((f.1 - nh).abs() < 1e-12 * scale, "{} vs {nh}", f.1);
        }

        /// `C(ν)` is skew-symmetric, so it does no work; the damping and the
        /// cross-flow drag only take energy out.
        #[test]
        fn coriolis_is_skew_and_damping_dissipates(
            nu in proptest::array::uniform6(-2.0f64..2.0),
        ) {
            let m = Remus100::new(Remus100Params::default()).unwrap();
            let nu = Vec6::from(nu);
            let c = m.coriolis(&nu);
            prop_assert!((c + c.transpose()).abs().max() < 1e-12);
            prop_assert!(nu.dot(&(c * nu)).abs() < 1e-9 * (1.0 + nu.norm_squared()));
            // The derivative's matrix-free C(ν)ν is the matrix's.
            let fast = Vec6::from(m.coriolis_force(&nu.into()));
            prop_assert!((fast - c * nu).abs().max() < 1e-12 * (1.0 + (c * nu).abs().max()), "{fast} vs {}", c * nu);
            let u_r = nu.fixed_rows::<3>(0).norm();
            prop_assert!(nu.dot(&(m.damping(u_r) * nu)) >= 0.0);
            let (y, n) = m.cross_flow(nu[1], nu[5]);
            prop_assert!(nu[1] * y + nu[5] * n <= 0.0);
            let alpha = nu[2].atan2(nu[0]);
            let (x, z) = m.lift_drag(alpha, u_r, (nu[0], nu[2]));
            prop_assert!(nu[0] * x + nu[2] * z <= 1e-9 * (1.0 + nu.norm_squared()));
        }
    }

    #[test]
    fn with_no_thrust_its_energy_only_falls() {
        // E = ½ νᵀMν + z_g W (1 − cos φ cos θ): kinetic plus the restoring
        // potential; with no thrust, fins at zero and still water nothing
        // feeds it.
        let m = Remus100::new(Remus100Params::default()).unwrap();
        let mass = m.mass();
        let energy = |x: &[f64; 15]| {
            let nu = Vec6::from_column_slice(&x[6..12]);
            0.5 * nu.dot(&(mass * nu)) + 0.02 * m.weight * (1.0 - x[3].cos() * x[4].cos())
        };
        let mut x = [0.0; 15];
        x[3..12].copy_from_slice(&[0.3, -0.2, 0.5, 1.8, 0.2, -0.1, 0.3, 0.2, -0.2]);
        let mut e = energy(&x);
        for _ in 0..2000 {
            x = rk4(&m, x, [0.0, 0.0, 0.0], 0.01);
            let next = energy(&x);
            assert!(next <= e * (1.0 + 1e-9), "{next} > {e}");
            e = next;
        }
        assert!(
            e < 0.5
                * energy(&{
                    let mut s = [0.0; 15];
                    s[3..12].copy_from_slice(&[0.3, -0.2, 0.5, 1.8, 0.2, -0.1, 0.3, 0.2, -0.2]);
                    s
                })
        );
    }

    #[test]
    fn parameters_that_cannot_make_a_vehicle_are_refused() {
        let bad = Remus100Params {
            length: 0.0,
            ..Remus100Params::default()
        };
        assert!(matches!(
            Remus100::new(bad),
            Err(HydroError::NotPositive { name: "length", .. })
        ));
        let unstable = Remus100Params {
            z_g: -0.01,
            ..Remus100Params::default()
        };
        assert!(Remus100::new(unstable).is_err());
    }
}
