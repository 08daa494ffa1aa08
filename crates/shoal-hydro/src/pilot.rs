//! The whole chain on board a torpedo AUV from a desired velocity to fin
//! and propeller commands (docs/theory.md §12): [`Guidance`]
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

use crate::autopilot::{
    DepthAutopilot, DepthGains, HeadingAutopilot, HeadingGains, Reference3, SpeedLoop,
};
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

/// The state of guidance and the three loops of one vehicle: their
/// setpoints, reference models and integrators only — the gains stay in
/// the fleet's one [`PilotGains`] (a swarm carries about 100 bytes per
/// vehicle here instead of 350).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pilot {
    /// The depth setpoint, last course and weave clock and side
    /// ([`Guidance`]'s state).
    pub guidance: [f64; 4],
    /// The heading reference model and `∫ψ̃ dt`.
    pub heading: (Reference3, f64),
    /// The filtered depth setpoint, `∫z̃ dt`, `∫θ̃ dt`.
    pub depth: [f64; 3],
    /// The speed loop's `∫ũ dt`.
    pub speed: f64,
}

impl Pilot {
    /// A pilot for a vehicle in the 15-state `x` of [`crate::Remus100`]
    /// (setpoints start where the vehicle is).
    pub fn new(g: &PilotGains, x: &[f64; 15]) -> Self {
        let mut p = Self {
            guidance: [0.0; 4],
            heading: (Reference3::default(), 0.0),
            depth: [0.0; 3],
            speed: 0.0,
        };
        p.store(
            &Guidance::new(g.limits, x[2], x[5]),
            &HeadingAutopilot::new(g.heading, x[5]),
            &DepthAutopilot::new(g.depth, x[2]),
            &SpeedLoop::new(g.u_max, g.n_max),
        );
        p
    }

    fn store(&mut self, g: &Guidance, h: &HeadingAutopilot, d: &DepthAutopilot, s: &SpeedLoop) {
        self.guidance = [g.depth, g.course, g.weave_clock, g.weave_side];
        self.heading = (h.reference, h.integral);
        self.depth = [d.z_d, d.z_integral, d.theta_integral];
        self.speed = s.integral;
    }

    /// The commands `[δ_r, δ_s, n]` (rad, rad, rpm; each within its limit)
    /// for desired velocity through the water `v_d` (earth frame, NED,
    /// m/s), held over the next step `dt`, with gains `g`; advances every
    /// loop's state. Each component runs as itself ([`Guidance`],
    /// [`HeadingAutopilot`], [`DepthAutopilot`], [`SpeedLoop`]) on this
    /// state and those gains.
    #[inline]
    pub fn command(&mut self, g: &PilotGains, x: &[f64; 15], v_d: [f64; 3], dt: f64) -> [f64; 3] {
        let [depth, course, weave_clock, weave_side] = self.guidance;
        let mut guidance = Guidance {
            limits: g.limits,
            depth,
            course,
            weave_clock,
            weave_side,
        };
        let mut heading = HeadingAutopilot {
            gains: g.heading,
            reference: self.heading.0,
            integral: self.heading.1,
        };
        let mut depth_loop = DepthAutopilot {
            gains: g.depth,
            z_d: self.depth[0],
            z_integral: self.depth[1],
            theta_integral: self.depth[2],
        };
        let mut speed = SpeedLoop {
            integral: self.speed,
            ..SpeedLoop::new(g.u_max, g.n_max)
        };
        let s = guidance.setpoints(v_d, x[2], dt);
        // The flight-path angle the climb needs, at the surge speed (no
        // less than the guidance's minimum, where the fins still act).
        let u = x[6].max(g.limits.u_min);
        let theta_ff = -(s.climb / u).clamp(-0.5, 0.5).asin();
        let out = [
            heading.step(x[5], x[11], s.heading, dt),
            depth_loop.step_with(x[2], x[4], x[8], x[10], s.depth, theta_ff, dt),
            speed.step(x[6], s.speed, dt),
        ];
        self.store(&guidance, &heading, &depth_loop, &speed);
        out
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
        let g = PilotGains::default();
        let mut pilot = Pilot::new(&g, &x);
        let mut out = Vec::new();
        for k in 0..(seconds / dt) as usize {
            let u = pilot.command(&g, &x, v_d(k as f64 * dt), dt);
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
