//! The whole chain on board a torpedo AUV from a desired velocity to fin
//! and propeller commands (SPEC §12; docs/theory.md §12): [`Guidance`]
//! (speed, course, a moving depth setpoint, the minimum-speed weave), then
//! the [`HeadingAutopilot`], [`DepthAutopilot`] and [`SpeedLoop`], stepped
//! together at the control rate `1/dt`. What the engine's REMUS plant runs
//! between a consensus command and the 6-DOF model.
//!
//! The desired velocity handed to [`Pilot::command`] is *through the
//! water*: the caller subtracts what it knows of the current from the
//! desired velocity over ground (a DVL estimate, a fixed guess, or
//! nothing), so the heading setpoint carries the crab angle that
//! compensates the known part. The unknown part is a disturbance the
//! formation's position feedback sees as error.
//!
//! Not guaranteed: the consensus theorems hold for the commanded
//! (reference) motion, not for this vehicle; how closely the vehicle
//! follows depends on the autopilots' bandwidth (heading: a 5°/s rate
//! limit; depth: 0.5 m/s vertical, ±30° pitch) against the commands'.

use crate::autopilot::{DepthAutopilot, DepthGains, HeadingAutopilot, HeadingGains, SpeedLoop};
use crate::guidance::{Guidance, GuidanceLimits};

/// The gains and limits of a [`Pilot`] (REMUS 100's by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PilotGains {
    /// What the guidance may ask.
    pub limits: GuidanceLimits,
    /// Heading autopilot.
    pub heading: HeadingGains,
    /// Depth autopilot.
    pub depth: DepthGains,
    /// Steady surge speed at full rpm (m/s).
    pub u_max: f64,
    /// Largest propeller speed (rpm).
    pub n_max: f64,
}

impl Default for PilotGains {
    /// REMUS 100: 2.55 m/s at 1525 rpm (the model's steady speed, tested in
    /// [`crate::remus`]), the autopilots' gains with three bandwidths
    /// raised for formation flight. A formation closes its loop *around*
    /// these, so they must be faster than it (time-scale separation): with
    /// the reference's waypoint-mission values — a heading reference at
    /// 0.1 rad/s and SMC λ = 0.1 (≈ 30 s of lag), a depth-setpoint filter
    /// at 0.02 rad/s (50 s) — a law-B formation of REMUS 100s oscillates
    /// with growing amplitude in both the plane and depth (measured, one
    /// follower, α = 16). Here: heading reference 2 rad/s (the 5°/s rate
    /// limit then shapes large turns), λ = 1, depth filter 1 rad/s; the
    /// rest as the reference. On the bundled survey (`remus/survey`) the
    /// worst follower's error after the first leg is 3.1 m with these,
    /// 4.4 m with a 1 rad/s reference and λ = 0.5, 10.7 m with 0.5 and 0.3.
    fn default() -> Self {
        Self {
            limits: GuidanceLimits::default(),
            heading: HeadingGains {
                wn_d: 2.0,
                lambda: 1.0,
                ..HeadingGains::default()
            },
            depth: DepthGains {
                wn_z: 1.0,
                ..DepthGains::default()
            },
            u_max: 2.55,
            n_max: 1525.0,
        }
    }
}

/// Guidance and the three loops of one vehicle (their states).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pilot {
    /// Speed, course and depth setpoints.
    pub guidance: Guidance,
    /// Rudder.
    pub heading: HeadingAutopilot,
    /// Stern planes.
    pub depth: DepthAutopilot,
    /// Propeller.
    pub speed: SpeedLoop,
}

impl Pilot {
    /// A pilot for a vehicle in the 15-state `x` of [`crate::Remus100`]
    /// (setpoints start where the vehicle is).
    pub fn new(g: &PilotGains, x: &[f64; 15]) -> Self {
        Self {
            guidance: Guidance::new(g.limits, x[2], x[5]),
            heading: HeadingAutopilot::new(g.heading, x[5]),
            depth: DepthAutopilot::new(g.depth, x[2]),
            speed: SpeedLoop::new(g.u_max, g.n_max),
        }
    }

    /// The commands `[δ_r, δ_s, n]` (rad, rad, rpm; each within its limit)
    /// for desired velocity through the water `v_d` (earth frame, NED,
    /// m/s), held over the next step `dt`; advances every loop's state.
    #[inline]
    pub fn command(&mut self, x: &[f64; 15], v_d: [f64; 3], dt: f64) -> [f64; 3] {
        let s = self.guidance.setpoints(v_d, x[2], dt);
        // The flight-path angle the climb needs, at the surge speed (no
        // less than the guidance's minimum, where the fins still act).
        let u = x[6].max(self.guidance.limits.u_min);
        let theta_ff = -(s.climb / u).clamp(-0.5, 0.5).asin();
        [
            self.heading.step(x[5], x[11], s.heading, dt),
            self.depth
                .step_with(x[2], x[4], x[8], x[10], s.depth, theta_ff, dt),
            self.speed.step(x[6], s.speed, dt),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::remus::{euler_kinematics, Remus100, Remus100Params};

    /// REMUS at 1.5 m/s, 20 m, the pilot closing every loop at 20 Hz under
    /// `v_d(t)`; returns the states.
    fn fly(seconds: f64, v_d: impl Fn(f64) -> [f64; 3]) -> Vec<[f64; 15]> {
        let m = Remus100::new(Remus100Params::default()).unwrap();
        let dt = 0.05;
        let mut x = [0.0; 15];
        x[2] = 20.0;
        x[6] = 1.5;
        x[14] = 900.0;
        let mut pilot = Pilot::new(&PilotGains::default(), &x);
        let mut out = Vec::new();
        for k in 0..(seconds / dt) as usize {
            let u = pilot.command(&x, v_d(k as f64 * dt), dt);
            x = crate::plain_rk4(&m, x, u, dt, [0.0, 0.0]);
            out.push(x);
        }
        out
    }

    fn ground(x: &[f64; 15]) -> [f64; 6] {
        let nu = nalgebra::SVector::<f64, 6>::from_column_slice(&x[6..12]);
        euler_kinematics(x[3], x[4], x[5], &nu)
    }

    #[test]
    fn the_pilot_flies_a_commanded_velocity_and_glide_with_little_lag() {
        // 1.8 m/s towards 40° descending at 0.2 m/s for 50 s (10 m), then
        // level: the velocity over ground follows within a few cm/s and the
        // depth ends where the glide put the setpoint, without overshoot.
        let dir = 40f64.to_radians();
        let plan = |t: f64| {
            [
                1.8 * dir.cos(),
                1.8 * dir.sin(),
                if t < 50.0 { 0.2 } else { 0.0 },
            ]
        };
        let xs = fly(300.0, plan);
        let at = |t: f64| xs[(t / 0.05) as usize - 1];
        // Mid-glide the vertical speed is the one asked (the feed-forward).
        let v = ground(&at(40.0));
        assert!((v[2] - 0.2).abs() < 0.02, "mid-glide w = {}", v[2]);
        let v = ground(&at(300.0));
        assert!(
            (v[0] - 1.8 * dir.cos()).abs() < 0.02 && (v[1] - 1.8 * dir.sin()).abs() < 0.02,
            "{v:?}"
        );
        let deepest = xs.iter().map(|x| x[2]).fold(f64::MIN, f64::max);
        // The glide stops abruptly (ż steps from 0.2 to 0): 0.23 m over.
        assert!(deepest < 30.0 + 0.5, "overshoot: deepest {deepest} m");
        assert!(
            (at(300.0)[2] - 30.0).abs() < 0.05,
            "ends at {} m",
            at(300.0)[2]
        );
    }
}
