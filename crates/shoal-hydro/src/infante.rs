//! The INFANTE AUV (paper Table 1, after Silvestre 2000), docs/theory.md §4.
//!
//! Horizontal-plane equations of motion (body frame, `ν = [u, v, r]`):
//!
//! ```text
//! (m − X_u̇) u̇ − m v r = X_uu u|u| + X_vr v r + τ_u
//! (m − Y_v̇) v̇ + m u r = Y_vv v|v| + Y_uv u v + Y_ur u r + τ_v
//! (I_z − N_ṙ) ṙ       = N_rr r|r| + N_vv v|v| + N_uv u v + N_ur u r + τ_r
//! ```
//!
//! so `M = diag(m − X_u̇, m − Y_v̇, I_z − N_ṙ)` and
//! `f(ν) = [m v r + X_uu u|u| + X_vr v r, −m u r + Y_vv v|v| + Y_uv u v + Y_ur u r,
//! N_rr r|r| + N_vv v|v| + N_uv u v + N_ur u r]`.
//!
//! **`I_z` is not in Table 1.** The default is the slender-body estimate
//! `I_z = m L²/12 ≈ 3308 kg·m²` (docs/theory.md §9.7); it is a parameter.
//!
//! **Energy.** `d/dt ½νᵀMν = νᵀ(f(ν) + τ)`. The rigid-body terms `±m v r`,
//! `∓m u r` cancel and `X_uu`, `Y_vv`, `N_rr < 0` dissipate, but the
//! couplings `(X_vr + Y_ur + N_uv) u v r`, `Y_uv u v²`, `N_ur u r²` and
//! `N_vv r v|v|` have no sign of their own. With Table 1's values the
//! `u·(v, r)²` part is the quadratic form
//! `u·[v r]·[[Y_uv, (X_vr+Y_ur+N_uv)/2], [·, N_ur]]·[v r]ᵀ`, negative definite,
//! so it dissipates going ahead (`u > 0`) and **injects** energy going astern
//! (`u < 0`): e.g. `ν = (−1.5, −1.0, 0.5)` gains about 860 W unforced. What
//! holds, and is tested: going ahead or at `u = 0` the unforced energy never
//! increases (property test over `u ∈ [0, 3] m/s`, `|v| ≤ 2 m/s`,
//! `|r| ≤ 1 rad/s`), and the astern state above gains energy.
//!
//! **Actuator limits** are not in the paper either; see
//! [`InfanteParams::default_limits`].

use crate::control::{ActuatorLimits, RateLimits};
use crate::fossen::{Hydrodynamics, QuadraticForces};
use crate::HydroError;
use nalgebra::{Matrix3, Vector3};

/// INFANTE's coefficients (SI units, Table 1 names).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct InfanteParams {
    /// Mass `m` (kg). Table 1: 2234.5.
    pub m: f64,
    /// Length `L` (m). Table 1: 4.215. Used only for the `I_z` estimate.
    pub length: f64,
    /// Yaw inertia `I_z` (kg·m²). Not in Table 1: `m L²/12` by default.
    pub iz: f64,
    /// `X_u̇` (kg). Table 1: −141.9.
    pub x_udot: f64,
    /// `Y_v̇` (kg). Table 1: −1715.4.
    pub y_vdot: f64,
    /// `N_ṙ` (kg·m²/rad). Table 1: −1349.
    pub n_rdot: f64,
    /// `X_uu` surge quadratic damping (kg/m). Table 1: −35.4.
    pub x_uu: f64,
    /// `Y_vv` sway quadratic damping (kg/m). Table 1: −667.5.
    pub y_vv: f64,
    /// `N_rr` yaw quadratic damping (kg·m²). Table 1: −310.
    pub n_rr: f64,
    /// `N_vv` (kg). Table 1: 433.8.
    pub n_vv: f64,
    /// `X_vr` (kg/rad). Table 1: 1715.4.
    pub x_vr: f64,
    /// `Y_ur` (kg/rad). Table 1: 103.4.
    pub y_ur: f64,
    /// `N_ur` (kg·m/rad). Table 1: −1427.
    pub n_ur: f64,
    /// `Y_uv` (kg/m). Table 1: −346.76.
    pub y_uv: f64,
    /// `N_uv` (kg). Table 1: −686.08.
    pub n_uv: f64,
}

impl Default for InfanteParams {
    fn default() -> Self {
        let m = 2234.5;
        let length = 4.215;
        Self {
            m,
            length,
            iz: m * length * length / 12.0,
            x_udot: -141.9,
            y_vdot: -1715.4,
            n_rdot: -1349.0,
            x_uu: -35.4,
            y_vv: -667.5,
            n_rr: -310.0,
            n_vv: 433.8,
            x_vr: 1715.4,
            y_ur: 103.4,
            n_ur: -1427.0,
            y_uv: -346.76,
            n_uv: -686.08,
        }
    }
}

impl InfanteParams {
    /// Default actuator limits (an assumption, not from the paper):
    /// `|τ_u| ≤ 800 N` (top speed `√(800/35.4) ≈ 4.8 m/s`, about twice the
    /// 2.2 m/s survey speed, and 0.33 m/s² from rest), `|τ_v| ≤ 800 N`
    /// (0.2 m/s² of sway), `|τ_r| ≤ 1500 N·m` (0.32 rad/s² of yaw).
    pub fn default_limits() -> ActuatorLimits {
        ActuatorLimits::new([800.0, 800.0, 1500.0]).expect("positive limits")
    }

    /// Default thruster slew rates (an assumption, like the limits): each
    /// force crosses its whole range, `−τ_max` to `+τ_max`, in 2 s —
    /// `800 N/s`, `800 N/s`, `1500 N·m/s`. A first-order propeller lag of
    /// 1 s (the REMUS 100 propeller's in Fossen's model) covers 86 % of a
    /// step in that time; INFANTE's own thruster dynamics are not
    /// published.
    pub fn default_rate_limits() -> RateLimits {
        RateLimits::new([800.0, 800.0, 1500.0]).expect("positive rates")
    }

    /// Every coefficient (mass, inertia, hydrodynamic derivatives) times
    /// `k`: a controller-side model error such as ×1.2.
    pub fn scaled(&self, k: f64) -> Self {
        Self {
            m: self.m * k,
            length: self.length,
            iz: self.iz * k,
            x_udot: self.x_udot * k,
            y_vdot: self.y_vdot * k,
            n_rdot: self.n_rdot * k,
            x_uu: self.x_uu * k,
            y_vv: self.y_vv * k,
            n_rr: self.n_rr * k,
            n_vv: self.n_vv * k,
            x_vr: self.x_vr * k,
            y_ur: self.y_ur * k,
            n_ur: self.n_ur * k,
            y_uv: self.y_uv * k,
            n_uv: self.n_uv * k,
        }
    }

    /// Checks that every coefficient is finite and `m`, `I_z` positive.
    pub fn validate(&self) -> Result<(), HydroError> {
        let named = [
            ("m", self.m),
            ("length", self.length),
            ("iz", self.iz),
            ("x_udot", self.x_udot),
            ("y_vdot", self.y_vdot),
            ("n_rdot", self.n_rdot),
            ("x_uu", self.x_uu),
            ("y_vv", self.y_vv),
            ("n_rr", self.n_rr),
            ("n_vv", self.n_vv),
            ("x_vr", self.x_vr),
            ("y_ur", self.y_ur),
            ("n_ur", self.n_ur),
            ("y_uv", self.y_uv),
            ("n_uv", self.n_uv),
        ];
        for (name, value) in named {
            if !value.is_finite() {
                return Err(HydroError::NotFinite { name, value });
            }
        }
        for (name, value) in [("m", self.m), ("iz", self.iz)] {
            if value <= 0.0 {
                return Err(HydroError::NotPositive { name, value });
            }
        }
        Ok(())
    }
}

impl Hydrodynamics for InfanteParams {
    fn mass(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::new(
            self.m - self.x_udot,
            self.m - self.y_vdot,
            self.iz - self.n_rdot,
        ))
    }

    #[inline]
    fn forces(&self, nu: &Vector3<f64>) -> Vector3<f64> {
        self.quadratic_forces().forces(nu)
    }

    #[inline(always)]
    fn quadratic(&self) -> Option<QuadraticForces> {
        Some(self.quadratic_forces())
    }
}

impl InfanteParams {
    /// The forces in quadratic form, the rigid-body terms `±m v r`,
    /// `∓m u r` folded into the coefficients of `v r` and `u r`.
    #[inline(always)]
    pub fn quadratic_forces(&self) -> QuadraticForces {
        QuadraticForces {
            vr: self.m + self.x_vr,
            uu: self.x_uu,
            ur: self.y_ur - self.m,
            vv: self.y_vv,
            uv: self.y_uv,
            n_rr: self.n_rr,
            n_vv: self.n_vv,
            n_uv: self.n_uv,
            n_ur: self.n_ur,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fossen::Vessel;
    use proptest::prelude::*;

    #[test]
    fn table_1_values_and_iz_estimate() {
        let p = InfanteParams::default();
        assert_eq!(p.m, 2234.5);
        assert!((p.iz - 3308.2).abs() < 0.1, "{}", p.iz);
        let m = p.mass();
        assert!((m[(0, 0)] - 2376.4).abs() < 1e-9);
        assert!((m[(1, 1)] - 3949.9).abs() < 1e-9);
        assert!(p.validate().is_ok());
    }

    #[test]
    fn constant_thrust_converges_to_drag_balance_speed() {
        // Straight run: τ_u = −X_uu u*² ⇒ u* = √(τ_u/35.4).
        let p = InfanteParams::default();
        let v = Vessel::new(p).unwrap();
        let tau_u = 200.0;
        let want = (tau_u / -p.x_uu).sqrt();
        let mut x = [0.0; 6];
        for _ in 0..(2000.0 / 0.05) as usize {
            x = crate::plain_rk4(&v, x, [tau_u, 0.0, 0.0], 0.05, [0.0, 0.0]);
        }
        assert!(
            (x[3] - want).abs() < 1e-3 * want,
            "u = {} want {want}",
            x[3]
        );
        assert_eq!(x[4], 0.0);
        assert_eq!(x[5], 0.0);
        assert!((x[0] - x[3] * 0.0).abs() > 100.0, "it moved");
    }

    proptest! {
        /// Four vehicles' forces in SIMD lanes are each vehicle's own, bit
        /// for bit.
        #[test]
        fn forces_in_lanes_equal_forces_one_at_a_time(
                nu in prop::array::uniform4((-3.0f64..3.0, -2.0f64..2.0, -1.0f64..1.0))) {
            use crate::lanes::{f64x4, pack, unpack};
            let p = InfanteParams::default();
            let rows = nu.map(|(u, v, r)| [u, v, r]);
            let got = unpack(&p.quadratic_forces().lanes::<f64x4>(pack([&rows[0], &rows[1], &rows[2], &rows[3]])));
            for k in 0..4 {
                let want = p.forces(&Vector3::from(rows[k]));
                prop_assert_eq!(got[k], [want[0], want[1], want[2]]);
            }
        }

        /// Going ahead (or with u = 0) the unforced kinetic energy never
        /// increases.
        #[test]
        fn energy_does_not_increase_going_ahead(u in 0.0f64..3.0, v in -2.0f64..2.0, r in -1.0f64..1.0) {
            let p = InfanteParams::default();
            let nu = Vector3::new(u, v, r);
            prop_assert!(nu.dot(&p.forces(&nu)) <= 0.0);
        }

        /// Pure surge is dissipative either way.
        #[test]
        fn pure_surge_is_dissipative(u in -4.0f64..4.0) {
            let p = InfanteParams::default();
            let nu = Vector3::new(u, 0.0, 0.0);
            prop_assert!(nu.dot(&p.forces(&nu)) <= 0.0);
        }
    }

    #[test]
    fn coupling_terms_inject_energy_going_astern() {
        // docs/theory.md §4: the u·v·r couplings have no sign; astern they pump energy in.
        let p = InfanteParams::default();
        let nu = Vector3::new(-1.5, -1.0, 0.5);
        let power = nu.dot(&p.forces(&nu));
        assert!((power - 862.18).abs() < 0.01, "power = {power}");
    }

    #[cfg(feature = "serde")]
    #[test]
    fn parameters_round_trip_through_toml() {
        let p = InfanteParams::default().scaled(1.1);
        let text = toml::to_string(&p).unwrap();
        assert!(text.contains("y_vdot"));
        let q: InfanteParams = toml::from_str(&text).unwrap();
        assert_eq!(p, q);
        let bad = text.replace("y_vdot", "y_vdott");
        let err = toml::from_str::<InfanteParams>(&bad)
            .unwrap_err()
            .to_string();
        assert!(err.contains("y_vdott"), "{err}");
    }

    #[test]
    fn scaled_model_scales_forces() {
        let p = InfanteParams::default();
        let q = p.scaled(1.2);
        let nu = Vector3::new(1.0, -0.2, 0.1);
        assert!((q.forces(&nu) - 1.2 * p.forces(&nu)).abs().max() < 1e-9);
        assert!((q.mass() - 1.2 * p.mass()).abs().max() < 1e-9);
    }
}
