//! Autopilots for an underactuated torpedo AUV (docs/theory.md
//! §12): heading through the rudder, depth through the stern planes, speed
//! through the propeller — each a component of its own, stepped at the
//! control period, with anti-windup.
//!
//! * [`HeadingAutopilot`] — Fossen's integral sliding-mode heading
//!   controller on a first-order Nomoto model `T ṙ + r = K δ_r` (Fossen 2021
//!   eq. 16.479, `integralSMC` in his Python Vehicle Simulator), fed by a
//!   third-order reference model with a yaw-rate limit:
//!   `σ = r̃ + 2λψ̃ + λ²∫ψ̃`, `δ_r = (T ṙ_r + r_r − K_d σ − K_σ sat(σ/φ_b))/K`.
//! * [`DepthAutopilot`] — successive loop closure as in Fossen's REMUS
//!   autopilot: the depth setpoint low-pass filtered (`ω_z`), a PI loop on
//!   depth giving the pitch reference `θ_d = K_pz (z̃ + ∫z̃/T_z)`, a PID loop
//!   on pitch with heave-velocity feedback giving the stern planes.
//! * [`SpeedLoop`] — propeller speed from a linear feed-forward
//!   `n_max u_d/u_max` (thrust ∝ n², drag ∝ u² make steady speed nearly
//!   proportional to rpm) and a PI correction.
//!
//! **Anti-windup** (not in the reference, which integrates always): each
//! integrator stops while its loop's output is saturated and integrating
//! would push it further into saturation (conditional integration); the
//! pitch reference is limited to `±θ_max` with the same rule for the depth
//! integrator. **Angles**: every heading and pitch error is taken as the
//! smallest signed angle, the heading reference model included (the
//! reference's `refModel3` is not wrapped, so a setpoint across ±180° would
//! turn the long way).
//!
//! Gains are the reference's defaults for REMUS 100. Not guaranteed: the
//! loops are designed on decoupled models (Nomoto in yaw, pitch–heave in
//! the vertical plane); strong roll or large pitch couple them.

use std::f64::consts::PI;

/// The smallest signed angle equal to `a` modulo 2π, in `[−π, π)`:
/// `(a + π) mod 2π − π`.
#[inline]
pub fn ssa(a: f64) -> f64 {
    let t = a + PI;
    // Already in range (nearly always: errors and turns within a step):
    // `rem_euclid` would return `t` itself; skip its `fmod`.
    let r = if (0.0..2.0 * PI).contains(&t) {
        t
    } else {
        t.rem_euclid(2.0 * PI)
    };
    r - PI
}

/// Whether an integrator may integrate `error`: the loop's unsaturated
/// output `raw` is inside `±limit`, or integrating moves it back inside
/// (`d raw / d ∫ = slope`).
#[inline]
fn may_integrate(raw: f64, limit: f64, slope: f64, error: f64) -> bool {
    raw.abs() <= limit || raw.signum() * slope * error < 0.0
}

/// Fossen's third-order reference model with a rate limit, as an angle
/// (its error to the setpoint wrapped).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reference3 {
    /// Desired angle (rad).
    pub x: f64,
    /// Desired rate (rad/s).
    pub v: f64,
    /// Desired acceleration (rad/s²).
    pub a: f64,
}

impl Reference3 {
    /// One Euler step towards `setpoint` with natural frequency `wn`,
    /// damping `zeta` and rate limit `v_max`.
    #[inline]
    pub fn step(&mut self, setpoint: f64, wn: f64, zeta: f64, v_max: f64, dt: f64) {
        let jerk = wn.powi(3) * ssa(setpoint - self.x)
            - (2.0 * zeta + 1.0) * wn * wn * self.v
            - (2.0 * zeta + 1.0) * wn * self.a;
        self.x = ssa(self.x + dt * self.v);
        self.v = (self.v + dt * self.a).clamp(-v_max, v_max);
        self.a += dt * jerk;
    }
}

/// Gains of [`HeadingAutopilot`] (the reference's for REMUS 100).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingGains {
    /// Nomoto time constant `T` (s).
    pub t_nomoto: f64,
    /// Nomoto gain `K` (1/s per rad of rudder).
    pub k_nomoto: f64,
    /// Reference model natural frequency (rad/s) and damping.
    pub wn_d: f64,
    /// Reference model damping ratio.
    pub zeta_d: f64,
    /// Largest desired yaw rate (rad/s).
    pub r_max: f64,
    /// Sliding-surface bandwidth `λ` (rad/s).
    pub lambda: f64,
    /// Linear gain on `σ`.
    pub k_d: f64,
    /// Switching gain on `sat(σ/φ_b)`.
    pub k_sigma: f64,
    /// Boundary layer `φ_b`.
    pub phi_b: f64,
    /// Rudder limit (rad).
    pub delta_max: f64,
}

impl Default for HeadingGains {
    fn default() -> Self {
        Self {
            t_nomoto: 1.0,
            k_nomoto: 5.0 / 20.0,
            wn_d: 0.1,
            zeta_d: 1.0,
            r_max: 5f64.to_radians(),
            lambda: 0.1,
            k_d: 0.5,
            k_sigma: 0.05,
            phi_b: 0.1,
            delta_max: 15f64.to_radians(),
        }
    }
}

/// The heading autopilot: integral SMC on a reference model (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingAutopilot {
    /// Its gains.
    pub gains: HeadingGains,
    /// The reference model's state.
    pub reference: Reference3,
    /// `∫ψ̃ dt` (rad·s).
    pub integral: f64,
}

impl HeadingAutopilot {
    /// An autopilot whose reference starts at the vehicle's heading `psi`.
    pub fn new(gains: HeadingGains, psi: f64) -> Self {
        Self {
            gains,
            reference: Reference3 {
                x: psi,
                ..Reference3::default()
            },
            integral: 0.0,
        }
    }

    /// The rudder command (rad, within `±δ_max`) for heading `psi` and yaw
    /// rate `r` towards `setpoint`, then one step `dt` of the reference and
    /// the integrator.
    #[inline]
    pub fn step(&mut self, psi: f64, r: f64, setpoint: f64, dt: f64) -> f64 {
        let g = &self.gains;
        let d = self.reference;
        let (e_x, e_v) = (ssa(psi - d.x), r - d.v);
        let lam = g.lambda;
        let r_dot_r = d.a - 2.0 * lam * e_v - lam * lam * e_x;
        let r_r = d.v - 2.0 * lam * e_x - lam * lam * self.integral;
        let sigma = e_v + 2.0 * lam * e_x + lam * lam * self.integral;
        let switch = (sigma / g.phi_b).clamp(-1.0, 1.0);
        let raw = (g.t_nomoto * r_dot_r + r_r - g.k_d * sigma - g.k_sigma * switch) / g.k_nomoto;
        // d raw / d∫ = −λ²(1 + K_d)/K (inside the layer, more with K_σ).
        if may_integrate(raw, g.delta_max, -1.0, e_x) {
            self.integral += dt * e_x;
        }
        self.reference.step(setpoint, g.wn_d, g.zeta_d, g.r_max, dt);
        raw.clamp(-g.delta_max, g.delta_max)
    }
}

/// Gains of [`DepthAutopilot`] (the reference's for REMUS 100).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthGains {
    /// Bandwidth of the depth setpoint's low-pass filter (rad/s).
    pub wn_z: f64,
    /// Depth-to-pitch proportional gain (rad/m).
    pub kp_z: f64,
    /// Depth integral time (s).
    pub t_z: f64,
    /// Largest pitch reference (rad).
    pub theta_max: f64,
    /// Pitch PID gains.
    pub kp_theta: f64,
    /// Pitch-rate gain (s).
    pub kd_theta: f64,
    /// Pitch integral gain (1/s).
    pub ki_theta: f64,
    /// Heave-velocity feedback gain (s/m).
    pub k_w: f64,
    /// Stern-plane limit (rad).
    pub delta_max: f64,
}

impl Default for DepthGains {
    fn default() -> Self {
        Self {
            wn_z: 0.02,
            kp_z: 0.1,
            t_z: 100.0,
            theta_max: 30f64.to_radians(),
            kp_theta: 5.0,
            kd_theta: 2.0,
            ki_theta: 0.3,
            k_w: 5.0,
            delta_max: 15f64.to_radians(),
        }
    }
}

/// The depth autopilot: filtered setpoint, depth PI to pitch, pitch PID to
/// stern planes (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthAutopilot {
    /// Its gains.
    pub gains: DepthGains,
    /// The filtered depth setpoint (m).
    pub z_d: f64,
    /// `∫(z − z_d) dt` (m·s).
    pub z_integral: f64,
    /// `∫ssa(θ − θ_d) dt` (rad·s).
    pub theta_integral: f64,
}

impl DepthAutopilot {
    /// An autopilot whose filtered setpoint starts at the vehicle's depth.
    pub fn new(gains: DepthGains, z: f64) -> Self {
        Self {
            gains,
            z_d: z,
            z_integral: 0.0,
            theta_integral: 0.0,
        }
    }

    /// The stern-plane command (rad, within `±δ_max`, the vehicle's sign:
    /// positive pitches the bow down) for depth `z`, pitch `theta`, heave
    /// velocity `w` and pitch rate `q`, towards `setpoint`; then one step
    /// `dt` of the filter and the integrators.
    pub fn step(&mut self, z: f64, theta: f64, w: f64, q: f64, setpoint: f64, dt: f64) -> f64 {
        self.step_with(z, theta, w, q, setpoint, 0.0, dt)
    }

    /// [`DepthAutopilot::step`] with a pitch feed-forward `theta_ff` (rad)
    /// added to the depth loop's pitch reference: a setpoint that moves at
    /// `w_d` needs the flight-path angle `−asin(w_d/U)` (NED: descending is
    /// bow down), which the depth loop alone would reach only through its
    /// error, a lag of about `1/(U K_pz)` (≈ 7 s at 1.5 m/s) that a
    /// formation closing its loop around it does not tolerate (measured: a
    /// ring of REMUS 100s oscillates in depth without it).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn step_with(
        &mut self,
        z: f64,
        theta: f64,
        w: f64,
        q: f64,
        setpoint: f64,
        theta_ff: f64,
        dt: f64,
    ) -> f64 {
        let g = &self.gains;
        let keep = (-dt * g.wn_z).exp();
        self.z_d = keep * self.z_d + (1.0 - keep) * setpoint;
        let e_z = z - self.z_d;
        let theta_raw = theta_ff + g.kp_z * (e_z + self.z_integral / g.t_z);
        let theta_d = theta_raw.clamp(-g.theta_max, g.theta_max);
        let e_theta = ssa(theta - theta_d);
        let planes =
            -g.kp_theta * e_theta - g.kd_theta * q - g.ki_theta * self.theta_integral - g.k_w * w;
        // The vehicle's stern planes take −planes (Fossen's sign).
        let raw = -planes;
        if may_integrate(theta_raw, g.theta_max, 1.0, e_z) {
            self.z_integral += dt * e_z;
        }
        // d raw / d∫θ̃ = +K_iθ.
        if may_integrate(raw, g.delta_max, 1.0, e_theta) {
            self.theta_integral += dt * e_theta;
        }
        raw.clamp(-g.delta_max, g.delta_max)
    }
}

/// The speed loop: feed-forward rpm plus PI, within `[0, n_max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedLoop {
    /// Steady surge speed at full rpm (m/s): the feed-forward's slope.
    pub u_max: f64,
    /// Largest propeller speed (rpm).
    pub n_max: f64,
    /// Proportional gain (rpm per m/s).
    pub kp: f64,
    /// Integral gain (rpm per m).
    pub ki: f64,
    /// `∫(u_d − u) dt` (m).
    pub integral: f64,
}

impl SpeedLoop {
    /// The loop's closed-loop time constant (s) that [`SpeedLoop::new`]'s
    /// gains are scaled for: 5 s against the surge dynamics' ~20 s (fast
    /// enough to follow a formation's speed changes, slow enough not to
    /// saturate the propeller on every step of the command).
    pub const TIME_CONSTANT: f64 = 5.0;

    /// A loop for a vehicle that reaches `u_max` at `n_max` rpm; PI gains
    /// scaled from that slope for [`SpeedLoop::TIME_CONSTANT`].
    pub fn new(u_max: f64, n_max: f64) -> Self {
        let slope = n_max / u_max;
        Self {
            u_max,
            n_max,
            kp: 2.0 * slope,
            ki: 0.1 * slope,
            integral: 0.0,
        }
    }

    /// The propeller command (rpm) for surge speed `u` towards `u_d`, then
    /// one step `dt` of the integrator.
    #[inline]
    pub fn step(&mut self, u: f64, u_d: f64, dt: f64) -> f64 {
        let e = u_d - u;
        let raw = self.n_max / self.u_max * u_d + self.kp * e + self.ki * self.integral;
        let mid = 0.5 * self.n_max;
        // The output range is [0, n_max]: centred, it is ±n_max/2.
        if may_integrate(raw - mid, mid, 1.0, e) {
            self.integral += dt * e;
        }
        raw.clamp(0.0, self.n_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::remus::{Remus100, Remus100Params};
    use proptest::prelude::*;

    proptest! {
        /// The in-range shortcut gives `(a + π) mod 2π − π` bit for bit.
        #[test]
        fn ssa_is_the_euclidean_remainder(
            a in prop_oneof![-20.0f64..20.0, -PI - 1e-9..-PI + 1e-9, PI - 1e-9..PI + 1e-9, Just(-PI), Just(PI), Just(-0.0)],
        ) {
            let want = (a + PI).rem_euclid(2.0 * PI) - PI;
            prop_assert_eq!(ssa(a).to_bits(), want.to_bits());
            prop_assert!((-PI..PI).contains(&ssa(a)) || a.abs() > 1e3);
        }
    }

    /// REMUS at 20 m depth and 1.5 m/s, the three loops closing around it
    /// at 20 Hz for `seconds`; `setpoints(t) = (ψ_ref, z_ref, u_ref)`.
    /// Returns the states at every step.
    fn fly(
        seconds: f64,
        setpoints: impl Fn(f64) -> (f64, f64, f64),
        heading: &mut HeadingAutopilot,
        depth: &mut DepthAutopilot,
        speed: &mut SpeedLoop,
    ) -> Vec<[f64; 15]> {
        let m = Remus100::new(Remus100Params::default()).unwrap();
        let dt = 0.05;
        let mut x = [0.0; 15];
        x[2] = depth.z_d;
        x[5] = heading.reference.x;
        x[6] = 1.5;
        x[14] = 900.0;
        let mut out = Vec::new();
        for k in 0..(seconds / dt) as usize {
            let (psi_ref, z_ref, u_ref) = setpoints(k as f64 * dt);
            let u = [
                heading.step(x[5], x[11], psi_ref, dt),
                depth.step(x[2], x[4], x[8], x[10], z_ref, dt),
                speed.step(x[6], u_ref, dt),
            ];
            x = crate::plain_rk4(&m, x, u, dt, [0.0, 0.0]);
            out.push(x);
        }
        out
    }

    fn loops() -> (HeadingAutopilot, DepthAutopilot, SpeedLoop) {
        (
            HeadingAutopilot::new(HeadingGains::default(), 0.0),
            DepthAutopilot::new(DepthGains::default(), 20.0),
            SpeedLoop::new(2.55, 1525.0),
        )
    }

    #[test]
    fn ssa_wraps_into_minus_pi_to_pi() {
        assert_eq!(ssa(0.5), 0.5);
        assert!((ssa(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((ssa(-3.0 * PI / 2.0) - PI / 2.0).abs() < 1e-15);
        assert_eq!(ssa(PI), -PI);
    }

    #[test]
    fn a_heading_step_settles_without_overshoot_at_the_rate_limit() {
        let (mut h, mut d, mut s) = loops();
        let target = 60f64.to_radians();
        let xs = fly(150.0, |_| (target, 20.0, 1.5), &mut h, &mut d, &mut s);
        let psi: Vec<f64> = xs.iter().map(|x| x[5]).collect();
        let over = psi.iter().map(|p| ssa(p - target)).fold(f64::MIN, f64::max);
        assert!(
            over < 1f64.to_radians(),
            "overshoot {} deg",
            over.to_degrees()
        );
        assert!(ssa(psi[psi.len() - 1] - target).abs() < 0.5f64.to_radians());
        // The turn rate stays near the reference's 5 deg/s limit.
        let r_peak = xs.iter().map(|x| x[11].abs()).fold(0.0, f64::max);
        assert!(r_peak < 6f64.to_radians(), "{} deg/s", r_peak.to_degrees());
        // Depth and speed held meanwhile.
        assert!(xs.iter().all(|x| (x[2] - 20.0).abs() < 1.0));
    }

    #[test]
    fn a_heading_setpoint_across_180_degrees_turns_the_short_way() {
        let mut h = HeadingAutopilot::new(HeadingGains::default(), 170f64.to_radians());
        let (_, mut d, mut s) = loops();
        let target = -170f64.to_radians();
        let xs = fly(120.0, |_| (target, 20.0, 1.5), &mut h, &mut d, &mut s);
        // Short way: through 180, never back through 0.
        assert!(xs.iter().all(|x| x[5].cos() < -0.9), "turned the long way");
        assert!(ssa(xs[xs.len() - 1][5] - target).abs() < 1f64.to_radians());
    }

    #[test]
    fn a_ten_metre_depth_change_overshoots_by_less_than_a_metre() {
        let (mut h, mut d, mut s) = loops();
        let xs = fly(500.0, |_| (0.0, 30.0, 1.5), &mut h, &mut d, &mut s);
        let deepest = xs.iter().map(|x| x[2]).fold(f64::MIN, f64::max);
        assert!(deepest < 31.0, "deepest {deepest} m");
        let last = xs[xs.len() - 1][2];
        assert!((last - 30.0).abs() < 0.5, "ends at {last} m");
        let pitch = xs.iter().map(|x| x[4].abs()).fold(0.0, f64::max);
        assert!(pitch < 30f64.to_radians());
    }

    #[test]
    fn the_speed_loop_reaches_its_setpoint_and_does_not_wind_up_beyond_full_rpm() {
        let (mut h, mut d, mut s) = loops();
        // 2.0 m/s, then an unreachable 3.5 m/s for 200 s, then 1.5 m/s.
        let plan = |t: f64| {
            let u = if t < 150.0 {
                2.0
            } else if t < 350.0 {
                3.5
            } else {
                1.5
            };
            (0.0, 20.0, u)
        };
        let xs = fly(500.0, plan, &mut h, &mut d, &mut s);
        let at = |t: f64| xs[(t / 0.05) as usize - 1];
        assert!((at(150.0)[6] - 2.0).abs() < 0.02, "{}", at(150.0)[6]);
        assert!(xs.iter().all(|x| x[14] <= 1525.0 + 1e-9 && x[14] >= -1e-9));
        // Saturated at full rpm, the integrator held: the loop comes down to
        // 1.5 m/s as fast as the drag allows, without a long stay at full rpm.
        let n_after = at(360.0)[14];
        assert!(
            n_after < 1400.0,
            "still near full rpm 10 s after: {n_after}"
        );
        assert!((at(500.0)[6] - 1.5).abs() < 0.02, "{}", at(500.0)[6]);
    }

    #[test]
    fn an_integrator_stops_while_its_output_is_saturated_the_wrong_way() {
        // Rudder pinned at its limit by a huge error that integration would
        // drive further: the integral does not move.
        let mut h = HeadingAutopilot::new(
            HeadingGains {
                delta_max: 0.01,
                ..HeadingGains::default()
            },
            0.0,
        );
        h.reference.x = 0.0;
        let before = h.integral;
        for _ in 0..100 {
            // ψ well left of the reference (which is held at 0 by setpoint 0).
            let d = h.step(-1.0, 0.0, 0.0, 0.05);
            assert_eq!(d, 0.01);
        }
        assert_eq!(h.integral, before);
        assert!(may_integrate(0.5, 1.0, -1.0, 3.0));
        assert!(!may_integrate(2.0, 1.0, -1.0, -3.0));
        assert!(may_integrate(2.0, 1.0, -1.0, 3.0));
    }
}
