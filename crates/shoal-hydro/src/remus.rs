//! The REMUS 100 torpedo AUV in 6-DOF (docs/theory.md §12):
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
//! The derivative is written once over the crate's lane types: one
//! vehicle, or four in SIMD lanes ([`Remus100::rk4_group`]) with the
//! model's branches as selects, each lane bit-identical to the one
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
    pub(crate) fn derivative_lanes<L: Lanes>(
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
/// `L` is `f64` (inside this crate also a SIMD vector, one vehicle per
/// lane).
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
    pub(crate) fn pack(a: [&Attitude; 4]) -> Attitude<f64x4> {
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
    pub(crate) fn advanced_small(&self, d: [L; 3]) -> (Self, bool) {
        let (phi, a) = self.phi.advanced_small(d[0]);
        let (theta, b) = self.theta.advanced_small(d[1]);
        let (psi, c) = self.psi.advanced_small(d[2]);
        (Self { phi, theta, psi }, a & b & c)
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

mod step;
#[cfg(test)]
mod tests;
