//! The REMUS 100 torpedo AUV as the engine sees it (`x, y, z`; SPEC §12,
//! docs/theory.md §12): a consensus command becomes a desired velocity over
//! ground — a first-order law's command is one; a second-order law's
//! acceleration is integrated by the bounded
//! [`ReferenceModel`](shoal_hydro::guidance::ReferenceModel) — minus what
//! the vehicle knows of the current (its DVL estimate, or a fixed one),
//! then guidance and autopilots ([`Pilot`]) give fin and rpm commands held
//! over the step, and RK4 integrates the 6-DOF model with its actuator
//! dynamics, each stage in the current where and when (and at the depth)
//! the stage puts the vehicle.
//!
//! The autopilots run at the engine's `dt` (their control rate); the
//! consensus command changes every `h`. The theorems hold for the
//! commanded motion, not for the vehicle: how closely it follows is the
//! autopilots' business, and what the metrics measure.
//!
//! Not modelled: waves, the free surface (a vehicle asked above z = 0 goes
//! there), sensor noise (the autopilots read the true state), DVL bottom
//! lock.

use super::{Actuation, Plant, PlantState, StateVec};
use shoal_consensus::Third;
use shoal_hydro::guidance::ReferenceModel;
use shoal_hydro::remus::{ground_velocity, Attitude};
use shoal_hydro::{DvlEstimator, Pilot, PilotGains, Remus100, Water};

/// A REMUS 100 driven through guidance and autopilots.
#[derive(Debug, Clone)]
pub struct Torpedo {
    /// The 6-DOF model (Fossen's REMUS 100).
    pub model: Remus100,
    /// Guidance and autopilot gains and limits.
    pub gains: PilotGains,
    /// The on-board current estimator (`None`: the fixed `known_current`).
    pub estimator: Option<DvlEstimator>,
    /// The current the guidance compensates when there is no estimator
    /// (m/s, earth frame; zero when unknown).
    pub known_current: [f64; 2],
}

/// A torpedo's state: the model's 15 states, its pilot, its reference
/// model (second-order laws) and its current estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorpedoState {
    /// `[x, y, z, φ, θ, ψ, u, v, w, p, q, r, δ_r, δ_s, n]`.
    x: [f64; 15],
    /// Guidance and autopilot states.
    pilot: Pilot,
    /// The desired velocity over ground a second-order law's commands have
    /// integrated to.
    reference: ReferenceModel,
    /// The on-board current estimate (m/s, earth frame).
    estimate: [f64; 2],
    /// The commands `[δ_r, δ_s, n]` held over the step that led here.
    commands: [f64; 3],
    /// The velocity over ground of `x` (m/s, NED), computed once per step
    /// (the broadcast, the metrics and the next step's reference model all
    /// read it).
    ground: [f64; 3],
    /// The sines and cosines of `x`'s Euler angles, advanced step by step
    /// by angle addition and recomputed by libm every
    /// [`TorpedoState::RESYNC_STEPS`] steps (as [`crate::VesselState`]
    /// does for a heading): the RK4 stages need no libm call.
    attitude: Attitude,
    /// Steps since `attitude` was last computed by libm.
    age: u32,
}

impl TorpedoState {
    /// Steps between exact recomputations of the attitude's trig.
    pub const RESYNC_STEPS: u32 = 32;

    /// `[x, y, z, φ, θ, ψ, u, v, w, p, q, r, δ_r, δ_s, n]`.
    pub fn coords(&self) -> &[f64; 15] {
        &self.x
    }

    /// The guidance and autopilot states.
    pub fn pilot(&self) -> &Pilot {
        &self.pilot
    }

    /// The on-board current estimate (m/s, earth frame; zero without an
    /// estimator).
    pub fn estimate(&self) -> [f64; 2] {
        self.estimate
    }
}

impl Default for TorpedoState {
    fn default() -> Self {
        let x = [0.0; 15];
        Self {
            x,
            pilot: Pilot::new(&PilotGains::default(), &x),
            reference: ReferenceModel::new([0.0; 3]),
            estimate: [0.0; 2],
            commands: [0.0; 3],
            ground: [0.0; 3],
            attitude: Attitude::of_state(&x),
            age: 0,
        }
    }
}

impl PlantState for TorpedoState {
    #[inline]
    fn is_finite(&self) -> bool {
        StateVec::is_finite(&self.x)
    }
}

impl Plant<3> for Torpedo {
    type State = TorpedoState;
    const THIRD: Third = Third::Depth;

    /// At `pos`, moving with `vel` (over ground): heading along the
    /// horizontal velocity (north when it is zero), level, surge at its
    /// horizontal speed, heave at its vertical one, the propeller at the
    /// speed loop's feed-forward rpm for that speed, fins centred.
    fn state_at(&self, pos: [f64; 3], vel: [f64; 3]) -> TorpedoState {
        let speed = vel[0].hypot(vel[1]);
        let psi = if speed > 0.0 {
            vel[1].atan2(vel[0])
        } else {
            0.0
        };
        let g = &self.gains;
        let mut x = [0.0; 15];
        x[..3].copy_from_slice(&pos);
        x[5] = psi;
        x[6] = speed;
        x[8] = vel[2];
        x[14] = (g.n_max / g.u_max * speed).min(g.n_max);
        TorpedoState {
            x,
            pilot: Pilot::new(g, &x),
            reference: ReferenceModel::new(vel),
            estimate: [0.0; 2],
            commands: [0.0, 0.0, x[14]],
            ground: ground_velocity(&x, &Attitude::of_state(&x)),
            attitude: Attitude::of_state(&x),
            age: 0,
        }
    }

    #[inline]
    fn pose(&self, s: &TorpedoState) -> ([f64; 3], [f64; 3]) {
        ([s.x[0], s.x[1], s.x[2]], s.ground)
    }

    /// `[δ_r, δ_s, n]` commanded over the step that led to `s` (rad, rad,
    /// rpm): the actuator columns of a REMUS time series.
    fn force(&self, s: &TorpedoState) -> [f64; 3] {
        s.commands
    }

    fn current_estimate(&self, s: &TorpedoState) -> Option<[f64; 2]> {
        self.estimator.map(|_| s.estimate)
    }

    #[inline]
    fn step(
        &self,
        s: &TorpedoState,
        cmd: &[f64; 3],
        first_order: bool,
        dt: f64,
        water: Water<'_>,
    ) -> (TorpedoState, Actuation) {
        let mut next = *s;
        let g = &self.gains;
        let over_ground = if first_order {
            *cmd
        } else {
            next.reference.step(*cmd, s.ground, &g.limits, dt)
        };
        let c = match self.estimator {
            Some(_) => s.estimate,
            None => self.known_current,
        };
        let through_water = [over_ground[0] - c[0], over_ground[1] - c[1], over_ground[2]];
        let u = next.pilot.command(g, &s.x, through_water, dt);
        let m = &self.model;
        let at = |x: &[f64; 15], o: f64| water.at_depth(x[0], x[1], x[2], o);
        let x = &s.x;
        // Each stage's attitude from the step's start by angle addition.
        let a0 = &s.attitude;
        let rel = |y: &[f64; 15]| a0.advanced([y[3] - x[3], y[4] - x[4], y[5] - x[5]]);
        let k1 = m.derivative_at(x, &u, at(x, 0.0), a0);
        let x2 = x.axpy(0.5 * dt, &k1);
        let k2 = m.derivative_at(&x2, &u, at(&x2, 0.5 * dt), &rel(&x2));
        let x3 = x.axpy(0.5 * dt, &k2);
        let k3 = m.derivative_at(&x3, &u, at(&x3, 0.5 * dt), &rel(&x3));
        let x4 = x.axpy(dt, &k3);
        let k4 = m.derivative_at(&x4, &u, at(&x4, dt), &rel(&x4));
        next.x = x.axpy(dt / 6.0, &k1.axpy(2.0, &k2).axpy(2.0, &k3).axpy(1.0, &k4));
        next.commands = u;
        if s.age + 1 >= TorpedoState::RESYNC_STEPS {
            next.attitude = Attitude::of_state(&next.x);
            next.age = 0;
        } else {
            next.attitude = rel(&next.x);
            next.age = s.age + 1;
        }
        next.ground = ground_velocity(&next.x, &next.attitude);
        if let Some(est) = &self.estimator {
            // The DVL: velocity over ground minus velocity through the
            // water, at the step's end.
            let ground = next.ground;
            let cur = at(&next.x, dt);
            let water_rel = [ground[0] - cur[0], ground[1] - cur[1]];
            let measured = DvlEstimator::measure([ground[0], ground[1]], water_rel);
            next.estimate = est.update(s.estimate, measured, dt);
        }
        let p = self.model.params();
        let y = &next.x;
        let speed = (y[6] * y[6] + y[7] * y[7] + y[8] * y[8]).sqrt();
        let thrust = Remus100::propeller(next.x[14].clamp(-p.n_max, p.n_max), speed).0;
        let saturated = u[0].abs() >= p.delta_max || u[1].abs() >= p.delta_max || u[2] >= p.n_max;
        (
            next,
            Actuation {
                effort: thrust.abs(),
                saturated,
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn remus() -> Torpedo {
        Torpedo {
            model: Remus100::new(shoal_hydro::Remus100Params::default()).unwrap(),
            gains: PilotGains::default(),
            estimator: None,
            known_current: [0.0, 0.0],
        }
    }

    #[test]
    fn the_carried_attitude_trig_matches_libm_in_every_stage() {
        // 300 steps of a turning, descending vehicle: the plant (trig by
        // angle addition, resynchronised every 32 steps) against the same
        // RK4 with libm's trig in every stage, from the same pilot.
        let t = remus();
        let dt = 0.05;
        let mut s = t.state_at([0.0, 0.0, 20.0], [1.5, 0.0, 0.0]);
        let mut x = *s.coords();
        let mut pilot = *s.pilot();
        let cmd = [1.0, 1.0, 0.2];
        for _ in 0..300 {
            s = t.step(&s, &cmd, true, dt, Water::STILL).0;
            let u = pilot.command(&t.gains, &x, cmd, dt);
            let f = |y: &[f64; 15]| t.model.derivative(y, &u, [0.0, 0.0]);
            let k1 = f(&x);
            let k2 = f(&x.axpy(0.5 * dt, &k1));
            let k3 = f(&x.axpy(0.5 * dt, &k2));
            let k4 = f(&x.axpy(dt, &k3));
            x = x.axpy(dt / 6.0, &k1.axpy(2.0, &k2).axpy(2.0, &k3).axpy(1.0, &k4));
        }
        for (a, b) in s.coords().iter().zip(&x) {
            assert!(
                (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
                "{:?} vs {x:?}",
                s.coords()
            );
        }
        // It turned and descended: the comparison covered real motion.
        assert!(x[5].abs() > 0.3 && x[2] > 21.0, "{x:?}");
        let a = Attitude::of_state(s.coords());
        assert!((s.attitude.psi.sin - a.psi.sin).abs() < 1e-13);
    }
}
