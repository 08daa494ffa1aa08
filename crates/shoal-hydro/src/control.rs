//! The controller side: actuator limits and saturation, inverse dynamics
//! (computed torque) and the velocity loop (docs/theory.md §4).
//!
//! A second-order consensus law yields an earth-frame acceleration command
//! `a = [ẍ, ÿ, ψ̈]`. Since `η̈ = R(ψ)(S(r)ν + ν̇)`, the body acceleration that
//! realises it is `ν̇_d = R(ψ)ᵀa − S(r)ν`, and the forces are
//! `τ = M̂ ν̇_r,d − f̂(ν_r)` computed with the controller's **own** model
//! (`M̂`, `f̂`, possibly mismatched to the plant) and its own current
//! estimate (`ν_r = ν − R(ψ)ᵀV̂_c`, `ν̇_r,d = ν̇_d + S(r)ν̂_c`), then clipped
//! to the actuator limits. With `M̂ = M`, `f̂ = f`, `V̂_c = V_c` and no
//! saturation, the plant's earth-frame acceleration equals `a` exactly.
//!
//! A first-order law's velocity command `u` is tracked by the velocity loop
//! `a = k_v (u − η̇)` before the same step.

use crate::current::Water;
use crate::fossen::{forces_lanes, Hydrodynamics, Vessel};
use crate::kinematics::Trig;
use crate::lanes::{f64x4, pack, unpack, Lanes};
use crate::{HydroError, GROUP};

/// Every value `> 0` (infinite allowed), else the first that is not, by
/// name.
fn positive(values: [f64; 3], names: [&'static str; 3]) -> Result<(), HydroError> {
    match values.iter().position(|v| v.is_nan() || *v <= 0.0) {
        Some(k) => Err(HydroError::NotPositive {
            name: names[k],
            value: values[k],
        }),
        None => Ok(()),
    }
}

/// Symmetric force limits `|τ_k| ≤ τ_max,k` (N, N, N·m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorLimits {
    tau_max: [f64; 3],
}

impl ActuatorLimits {
    /// Limits on `[τ_u, τ_v, τ_r]`; each must be `> 0` (may be infinite).
    pub fn new(tau_max: [f64; 3]) -> Result<Self, HydroError> {
        positive(tau_max, ["tau_u_max", "tau_v_max", "tau_r_max"])?;
        Ok(Self { tau_max })
    }

    /// No limits.
    pub fn unlimited() -> Self {
        Self {
            tau_max: [f64::INFINITY; 3],
        }
    }

    /// The limits.
    pub fn tau_max(&self) -> [f64; 3] {
        self.tau_max
    }

    /// Clips `τ` component-wise; returns the clipped forces and whether any
    /// component was clipped. A non-finite component (NaN or ±∞) becomes 0
    /// and counts as saturated: nothing non-finite reaches the plant.
    #[inline]
    pub fn saturate(&self, tau: [f64; 3]) -> ([f64; 3], bool) {
        match self.saturate_lanes(tau) {
            Some((out, mask)) => (out, mask != 0),
            None => self.saturate_non_finite(tau),
        }
    }

    /// [`ActuatorLimits::saturate`] for one vehicle per lane, when every
    /// component is finite (`None` otherwise: saturate each vehicle on its
    /// own). Bit `k` of the mask is set when vehicle `k` saturated.
    #[inline(always)]
    pub(crate) fn saturate_lanes<L: Lanes>(&self, tau: [L; 3]) -> Option<([L; 3], u32)> {
        if !(tau[0].all_finite() & tau[1].all_finite() & tau[2].all_finite()) {
            return None;
        }
        let m = self.tau_max;
        let out = std::array::from_fn(|k| tau[k].clamp_abs(m[k]));
        let mask = tau[0].abs_gt_mask(m[0]) | tau[1].abs_gt_mask(m[1]) | tau[2].abs_gt_mask(m[2]);
        Some((out, mask))
    }

    #[cold]
    #[inline(never)]
    fn saturate_non_finite(&self, tau: [f64; 3]) -> ([f64; 3], bool) {
        let out = std::array::from_fn(|k| {
            let t = tau[k];
            let m = self.tau_max[k].min(f64::MAX);
            if !t.is_finite() {
                0.0
            } else if t > m {
                m
            } else if t < -m {
                -m
            } else {
                t
            }
        });
        (out, true)
    }
}

/// Slew-rate limits of the thrusters, `|dτ_k/dt| ≤ ρ_k` (N/s, N/s,
/// N·m/s): a propeller cannot change its thrust at once. Applied after
/// saturation, against the force of the step before
/// ([`RateLimits::limit`]); infinite rates (the default,
/// [`RateLimits::unlimited`]) leave every force as it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateLimits {
    per_s: [f64; 3],
}

impl Default for RateLimits {
    fn default() -> Self {
        Self::unlimited()
    }
}

impl RateLimits {
    /// Rates on `[τ_u, τ_v, τ_r]`; each must be `> 0` (may be infinite).
    pub fn new(per_s: [f64; 3]) -> Result<Self, HydroError> {
        positive(per_s, ["tau_u_rate", "tau_v_rate", "tau_r_rate"])?;
        Ok(Self { per_s })
    }

    /// No rate limits.
    pub fn unlimited() -> Self {
        Self {
            per_s: [f64::INFINITY; 3],
        }
    }

    /// The rates (per second).
    pub fn per_s(&self) -> [f64; 3] {
        self.per_s
    }

    /// Whether every rate is infinite.
    pub fn is_unlimited(&self) -> bool {
        self.per_s.iter().all(|r| r.is_infinite())
    }

    /// `tau` moved at most `ρ_k dt` from `previous` per component, and
    /// whether any component was held back.
    #[inline]
    pub fn limit(&self, previous: [f64; 3], tau: [f64; 3], dt: f64) -> ([f64; 3], bool) {
        let mut held = false;
        let out = std::array::from_fn(|k| {
            let step = self.per_s[k] * dt;
            // max/min rather than clamp: never a panic, whatever comes in.
            let t = tau[k].max(previous[k] - step).min(previous[k] + step);
            held |= t != tau[k];
            t
        });
        (out, held)
    }
}

/// Computed-torque inverse dynamics with the controller's own model.
#[derive(Debug, Clone)]
pub struct ComputedTorque<H: Hydrodynamics> {
    model: Vessel<H>,
    limits: ActuatorLimits,
    current_estimate: [f64; 2],
}

/// Forces produced by one inverse-dynamics evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ForceCommand {
    /// Forces applied after saturation.
    pub tau: [f64; 3],
    /// Forces before saturation.
    pub tau_unsaturated: [f64; 3],
    /// Whether any component was clipped.
    pub saturated: bool,
}

impl<H: Hydrodynamics> ComputedTorque<H> {
    /// A controller using `model` (its own, possibly mismatched), `limits`,
    /// and an estimate of the ocean current (zero if unknown).
    pub fn new(
        model: H,
        limits: ActuatorLimits,
        current_estimate: [f64; 2],
    ) -> Result<Self, HydroError> {
        Ok(Self {
            model: Vessel::new(model)?,
            limits,
            current_estimate,
        })
    }

    /// The actuator limits.
    pub fn limits(&self) -> &ActuatorLimits {
        &self.limits
    }

    /// Forces for state `[x, y, ψ, u, v, r]` and earth-frame acceleration
    /// command `a = [ẍ, ÿ, ψ̈]`.
    #[inline]
    pub fn forces(&self, state: &[f64; 6], a: [f64; 3]) -> ForceCommand {
        self.forces_at(state, Trig::of(state[2]), a)
    }

    /// [`ComputedTorque::forces`] with the heading's trig supplied by the
    /// caller (`trig` = [`Trig::of`]`(state[2])`).
    #[inline(always)]
    pub fn forces_at(&self, state: &[f64; 6], trig: Trig, a: [f64; 3]) -> ForceCommand {
        self.forces_with(state, trig, a, self.current_estimate)
    }

    /// [`ComputedTorque::forces_at`] with the current estimate supplied
    /// (an on-board estimator's, instead of the fixed one this controller
    /// was built with).
    #[inline(always)]
    pub fn forces_with(
        &self,
        state: &[f64; 6],
        trig: Trig,
        a: [f64; 3],
        estimate: [f64; 2],
    ) -> ForceCommand {
        let tau_unsaturated = self.torque_with(state, trig, a, estimate);
        let (tau, saturated) = self.limits.saturate(tau_unsaturated);
        ForceCommand {
            tau,
            tau_unsaturated,
            saturated,
        }
    }

    /// The forces before saturation, for one vehicle per lane (then
    /// [`ActuatorLimits::saturate_lanes`]); each lane is bit-identical to
    /// [`ComputedTorque::forces_at`]'s `tau_unsaturated` for that vehicle.
    #[inline(always)]
    pub(crate) fn torque_lanes<L: Lanes>(
        &self,
        state: &[L; 6],
        trig: Trig<L>,
        a: [L; 3],
    ) -> [L; 3] {
        self.torque_with(state, trig, a, self.current_estimate)
    }

    /// `G` vessels' steps of `dt`, each with its acceleration command `a`
    /// held: this controller's computed torque (with its fixed current
    /// estimate), saturation, the `plant`'s RK4 ([`Vessel::rk4_at`]) and
    /// the new heading's trig ([`Trig::advanced`]). A group of [`GROUP`]
    /// runs in SIMD lanes; each vehicle's result is bit-identical to those
    /// calls on it alone (tested).
    ///
    /// `None` off the common path — a force not finite, or a heading that
    /// some RK4 stage or the step turns beyond the Taylor range of
    /// [`Trig::advanced`] in some vehicle: step each vehicle on its own then.
    #[inline(always)]
    pub fn held_steps<const G: usize>(
        &self,
        plant: &Vessel<H>,
        x: [&[f64; 6]; G],
        trig: [Trig; G],
        a: [&[f64; 3]; G],
        dt: f64,
        water: Water<'_>,
    ) -> Option<[HeldStep; G]> {
        if G != GROUP {
            let mut out = [HeldStep::default(); G];
            for k in 0..G {
                let (x, trig, tau, saturated) =
                    self.held_lanes(plant, x[k], trig[k], *a[k], dt, water)?;
                out[k] = HeldStep {
                    x,
                    trig,
                    tau,
                    saturated: saturated != 0,
                };
            }
            return Some(out);
        }
        let lanes = |v: fn(&Trig) -> f64| f64x4::new(std::array::from_fn(|k| v(&trig[k])));
        let t = Trig {
            sin: lanes(|t| t.sin),
            cos: lanes(|t| t.cos),
        };
        let (x, a) = (
            pack(std::array::from_fn(|k| x[k])),
            pack(std::array::from_fn(|k| a[k])),
        );
        let (next, next_trig, tau, saturated) = self.held_lanes(plant, &x, t, a, dt, water)?;
        let (next, tau) = (unpack(&next), unpack(&tau));
        let mut out = [HeldStep::default(); G];
        for (k, o) in out.iter_mut().enumerate() {
            *o = HeldStep {
                x: next[k],
                trig: next_trig.lane(k),
                tau: tau[k],
                saturated: saturated & (1 << k) != 0,
            };
        }
        Some(out)
    }

    /// [`ComputedTorque::held_steps`] in lanes: the new state, its trig,
    /// the applied forces and the saturation mask.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn held_lanes<L: Lanes>(
        &self,
        plant: &Vessel<H>,
        x: &[L; 6],
        trig: Trig<L>,
        a: [L; 3],
        dt: f64,
        water: Water<'_>,
    ) -> Option<([L; 6], Trig<L>, [L; 3], u32)> {
        let torque = self.torque_lanes(x, trig, a);
        let (tau, saturated) = self.limits.saturate_lanes(torque)?;
        let next = plant.rk4_lanes(x, trig, &tau, dt, water)?;
        let (next_trig, ok) = trig.advanced_small(next[2] - x[2]);
        ok.then_some((next, next_trig, tau, saturated))
    }

    /// The fixed current estimate this controller was built with (m/s).
    pub fn current_estimate(&self) -> [f64; 2] {
        self.current_estimate
    }

    #[inline(always)]
    fn torque_with<L: Lanes>(
        &self,
        state: &[L; 6],
        trig: Trig<L>,
        a: [L; 3],
        estimate: [f64; 2],
    ) -> [L; 3] {
        let (u, v, r) = (state[3], state[4], state[5]);
        let [bx, by] = trig.body([a[0], a[1]]);
        // ν̇_d = R(ψ)ᵀa − S(r)ν, with S(r)ν = [−r v, r u, 0] written out.
        let nu_dot_d = [bx + r * v, by - r * u, a[2]];
        let (acc, nu_r) = if estimate == [0.0, 0.0] {
            (nu_dot_d, [u, v, r])
        } else {
            // ν_r = ν − ν̂_c, ν̇_r,d = ν̇_d + S(r)ν̂_c.
            let [cu, cv] = trig.body(estimate.map(L::splat));
            (
                [nu_dot_d[0] - r * cv, nu_dot_d[1] + r * cu, nu_dot_d[2]],
                [u - cu, v - cv, r],
            )
        };
        let m = self.model.mass_times_lanes(acc);
        let f = forces_lanes(self.model.model(), nu_r);
        std::array::from_fn(|k| m[k] - f[k])
    }
}

/// One vessel's held-command step ([`ComputedTorque::held_steps`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HeldStep {
    /// The state after the step, `[x, y, ψ, u, v, r]`.
    pub x: [f64; 6],
    /// Its heading's trig, advanced from the step's start.
    pub trig: Trig,
    /// The forces applied over the step, after saturation (N, N, N·m).
    pub tau: [f64; 3],
    /// Whether any component was clipped.
    pub saturated: bool,
}

/// The velocity loop `a = k_v (u − η̇)` (1/s) for first-order commands.
#[inline]
pub fn velocity_loop<const P: usize>(k_v: f64, u: [f64; P], eta_dot: [f64; P]) -> [f64; P] {
    std::array::from_fn(|k| k_v * (u[k] - eta_dot[k]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::infante::InfanteParams;
    use crate::kinematics::{rotation, skew};
    use crate::Vehicle;
    use nalgebra::Vector3;
    use proptest::prelude::*;

    #[test]
    fn rate_limits_move_each_force_at_most_rate_times_dt() {
        let r = RateLimits::new([800.0, 800.0, 1500.0]).unwrap();
        // From rest toward the opposite limits: 40 N, 40 N, 75 N·m in 0.05 s.
        let (t, held) = r.limit([0.0; 3], [800.0, -800.0, 10.0], 0.05);
        assert_eq!(t, [40.0, -40.0, 10.0]);
        assert!(held);
        let (t, held) = r.limit([100.0, 0.0, 0.0], [120.0, 30.0, -70.0], 0.05);
        assert_eq!(t, [120.0, 30.0, -70.0]);
        assert!(!held);
        // Unlimited changes nothing; zero or NaN rates are refused.
        let u = RateLimits::unlimited();
        assert!(u.is_unlimited() && !r.is_unlimited());
        assert_eq!(
            u.limit([0.0; 3], [800.0, -800.0, 1.0], 0.05),
            ([800.0, -800.0, 1.0], false)
        );
        assert!(RateLimits::new([0.0, 1.0, 1.0]).is_err());
        assert!(RateLimits::new([1.0, f64::NAN, 1.0]).is_err());
    }

    fn earth_accel(
        v: &Vessel<InfanteParams>,
        x: &[f64; 6],
        tau: [f64; 3],
        current: [f64; 2],
    ) -> Vector3<f64> {
        let d = v.derivative(x, &tau, current);
        let nu = Vector3::new(x[3], x[4], x[5]);
        let nu_dot = Vector3::new(d[3], d[4], d[5]);
        rotation(x[2]) * (skew(x[5]) * nu + nu_dot)
    }

    proptest! {
        #[test]
        fn round_trip_with_matched_model(psi in -4.0f64..4.0, u in -2.5f64..2.5, v in -1.0f64..1.0, r in -0.5f64..0.5,
                ax in -0.05f64..0.05, ay in -0.05f64..0.05, ar in -0.05f64..0.05,
                cx in -0.3f64..0.3, cy in -0.3f64..0.3) {
            let p = InfanteParams::default();
            let plant = Vessel::new(p).unwrap();
            let ctl = ComputedTorque::new(p, ActuatorLimits::unlimited(), [cx, cy]).unwrap();
            let x = [3.0, -4.0, psi, u, v, r];
            let cmd = ctl.forces(&x, [ax, ay, ar]);
            prop_assert!(!cmd.saturated);
            let got = earth_accel(&plant, &x, cmd.tau, [cx, cy]);
            prop_assert!((got - Vector3::new(ax, ay, ar)).abs().max() < 1e-9, "{:?}", got);
        }

        #[test]
        fn saturated_forces_are_clipped_never_nan(psi in -4.0f64..4.0, u in -2.5f64..2.5,
                ax in -50.0f64..50.0, ay in -50.0f64..50.0) {
            let p = InfanteParams::default();
            let lim = InfanteParams::default_limits();
            let ctl = ComputedTorque::new(p, lim, [0.0, 0.0]).unwrap();
            let cmd = ctl.forces(&[0.0, 0.0, psi, u, 0.1, 0.05], [ax, ay, 0.0]);
            for k in 0..3 {
                prop_assert!(cmd.tau[k].is_finite());
                prop_assert!(cmd.tau[k].abs() <= lim.tau_max()[k]);
                if cmd.tau_unsaturated[k].abs() > lim.tau_max()[k] {
                    prop_assert!(cmd.saturated);
                    prop_assert_eq!(cmd.tau[k], cmd.tau_unsaturated[k].signum() * lim.tau_max()[k]);
                }
            }
        }
    }

    #[test]
    fn nan_command_is_zeroed_and_flagged() {
        let lim = ActuatorLimits::new([1.0, 2.0, 3.0]).unwrap();
        let (t, s) = lim.saturate([f64::NAN, 5.0, -1.0]);
        assert_eq!(t, [0.0, 2.0, -1.0]);
        assert!(s);
        // Infinities too, limited or not.
        let (t, s) = lim.saturate([f64::INFINITY, f64::NEG_INFINITY, 0.5]);
        assert_eq!(t, [0.0, 0.0, 0.5]);
        assert!(s);
        let (t, s) = ActuatorLimits::unlimited().saturate([f64::NEG_INFINITY, 1e6, 0.0]);
        assert_eq!(t, [0.0, 1e6, 0.0]);
        assert!(s);
        assert!(ActuatorLimits::new([1.0, 0.0, 1.0]).is_err());
    }

    #[test]
    fn mismatched_model_misses_the_command() {
        let p = InfanteParams::default();
        let plant = Vessel::new(p).unwrap();
        let ctl =
            ComputedTorque::new(p.scaled(1.2), ActuatorLimits::unlimited(), [0.0, 0.0]).unwrap();
        // At rest f(0) = 0, so a model 20 % too heavy gives 20 % too much
        // acceleration, in every direction.
        let x = [0.0, 0.0, 0.4, 0.0, 0.0, 0.0];
        let cmd = ctl.forces(&x, [0.02, -0.01, 0.005]);
        let got = earth_accel(&plant, &x, cmd.tau, [0.0, 0.0]);
        assert!(
            (got - Vector3::new(0.024, -0.012, 0.006)).abs().max() < 1e-12,
            "{got:?}"
        );
        // Under way the drag is over-compensated too: more than 1.2 x.
        let x = [0.0, 0.0, 0.0, 1.5, 0.0, 0.0];
        let cmd = ctl.forces(&x, [0.02, 0.0, 0.0]);
        let got = earth_accel(&plant, &x, cmd.tau, [0.0, 0.0]);
        let drag = 35.4 * 1.5 * 1.5 / (2234.5 + 141.9);
        assert!((got[0] - (0.024 + 0.2 * drag)).abs() < 1e-12, "{got:?}");
    }

    /// `held_steps` equals, vehicle by vehicle, the one-vehicle pieces it
    /// stands for (`forces_at`, `Vessel::rk4_at`, `Trig::advanced`), bit for
    /// bit: in SIMD lanes (`G = GROUP`) and one at a time (`G = 3`), for a
    /// model with its own lane arithmetic (INFANTE) and one evaluated per
    /// lane (`FossenParams`).
    fn held_steps_are_the_one_vehicle_steps<H: Hydrodynamics>(model: H) {
        let limits = ActuatorLimits::new([2000.0; 3]).unwrap();
        let ct = ComputedTorque::new(model.clone(), limits, [0.1, -0.05]).unwrap();
        let plant = Vessel::new(model).unwrap();
        let x = [
            [0.0, 0.0, 0.3, 2.0, 0.5, 0.2],
            [5.0, 1.0, -1.0, 0.3, 1.0, -0.1],
            [0.0, 9.0, 2.0, 0.0, 0.0, 0.0],
            [-3.0, 2.0, 3.1, 1.5, -0.2, 0.05],
        ];
        // The third command saturates every thruster.
        let a = [
            [0.05, -0.02, 0.01],
            [0.0, 0.01, 0.0],
            [50.0, -30.0, 10.0],
            [0.0; 3],
        ];
        let (dt, water) = (0.02, Water::uniform([0.15, -0.05]));
        let one = |k: usize| {
            let trig = Trig::of(x[k][2]);
            let f = ct.forces_at(&x[k], trig, a[k]);
            let next = plant.rk4_at(&x[k], trig, &f.tau, dt, water);
            HeldStep {
                x: next,
                trig: trig.advanced(next[2] - x[k][2]),
                tau: f.tau,
                saturated: f.saturated,
            }
        };
        let trig = x.map(|s| Trig::of(s[2]));
        let four = ct
            .held_steps(
                &plant,
                [&x[0], &x[1], &x[2], &x[3]],
                trig,
                [&a[0], &a[1], &a[2], &a[3]],
                dt,
                water,
            )
            .expect("an ordinary group");
        let three = ct
            .held_steps(
                &plant,
                [&x[1], &x[2], &x[3]],
                [trig[1], trig[2], trig[3]],
                [&a[1], &a[2], &a[3]],
                dt,
                water,
            )
            .expect("an ordinary group");
        for k in 0..4 {
            assert_eq!(four[k], one(k), "vehicle {k} of four");
        }
        for k in 0..3 {
            assert_eq!(three[k], one(k + 1), "vehicle {k} of three");
        }
        assert!(four[2].saturated && !four[0].saturated);
        // A force that is not finite leaves the common path.
        let nan = [f64::NAN, 0.0, 0.0];
        let off = ct.held_steps(
            &plant,
            [&x[0], &x[1], &x[2], &x[3]],
            trig,
            [&a[0], &nan, &a[2], &a[3]],
            dt,
            water,
        );
        assert!(off.is_none());
    }

    #[test]
    fn held_steps_in_lanes_and_alone_are_bit_identical() {
        held_steps_are_the_one_vehicle_steps(InfanteParams::default());
        held_steps_are_the_one_vehicle_steps(crate::fossen::tests::sample());
    }

    #[test]
    fn velocity_loop_is_proportional() {
        assert_eq!(velocity_loop(2.0, [1.0, 0.0], [0.5, 1.0]), [1.0, -2.0]);
    }
}
