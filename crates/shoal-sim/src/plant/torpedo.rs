//! The REMUS 100 torpedo AUV as the engine sees it (`x, y, z`;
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
//! [`shoal_hydro::GROUP`] torpedoes step together ([`Plant::step_group`]):
//! their guidance and autopilots one at a time, their RK4 integrations
//! together ([`Remus100::rk4_group`], side by side in SIMD lanes inside
//! shoal-hydro), bit-identical to single steps.
//!
//! The autopilots run at the engine's `dt` (their control rate); the
//! consensus command changes every `h`. The theorems hold for the
//! commanded motion, not for the vehicle: how closely it follows is the
//! autopilots' business, and what the metrics measure.
//!
//! Not modelled: waves, the free surface (a vehicle asked above z = 0 goes
//! there), sensor noise (the autopilots read the true state), DVL bottom
//! lock.

use super::{each, Actuation, Plant, PlantState};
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
    type Watch = crate::actuators::Reversals;
    #[inline]
    fn is_finite(&self) -> bool {
        self.x.is_finite()
    }
}

impl Plant<3> for Torpedo {
    type State = TorpedoState;
    const THIRD: Third = Third::Depth;
    const GROUP: usize = shoal_hydro::GROUP;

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

    /// Rudder and stern plane across `±δ_max`, the propeller across
    /// `±n_max`.
    fn actuators(&self) -> Option<crate::actuators::Actuators> {
        let p = self.model.params();
        Some(crate::actuators::Actuators {
            names: ["rudder", "stern", "rpm"],
            ranges: [2.0 * p.delta_max, 2.0 * p.delta_max, 2.0 * p.n_max],
            // First-order lags (`Remus100`), not rate limits.
            rates: [f64::INFINITY; 3],
        })
    }

    fn current_estimate(&self, s: &TorpedoState) -> Option<[f64; 2]> {
        self.estimator.map(|_| s.estimate)
    }

    fn body(&self, s: &TorpedoState) -> Option<crate::Body> {
        let x = &s.x;
        Some(crate::Body {
            attitude: [x[3], x[4], x[5]],
            nu: [x[6], x[7], x[8], x[9], x[10], x[11]],
            actuators: [x[12], x[13], x[14]],
        })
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
        let c = self.command(s, cmd, first_order, dt);
        let x = self.model.rk4_at(&s.x, &c.u, &s.attitude, dt, water);
        self.finish(s, &c, &x, dt, water)
    }

    /// Guidance and autopilots one vehicle at a time (their state machines
    /// branch), then the RK4 integrations together
    /// ([`Remus100::rk4_group`]), then each vehicle's bookkeeping.
    /// Bit-identical to `G` [`Plant::step`]s (tested).
    #[inline]
    fn step_group<const G: usize>(
        &self,
        s: [&TorpedoState; G],
        cmd: [&[f64; 3]; G],
        first_order: bool,
        dt: f64,
        water: Water<'_>,
    ) -> [(TorpedoState, Actuation); G] {
        // A loop rather than `array::from_fn`, whose per-element closure
        // stays out of line for a body this size.
        let mut commanded = [Commanded::of(s[0]); G];
        for k in 0..G {
            commanded[k] = self.command(s[k], cmd[k], first_order, dt);
        }
        let u = std::array::from_fn(|k| &commanded[k].u);
        let next = self
            .model
            .rk4_group(s.map(|s| &s.x), u, s.map(|s| &s.attitude), dt, water);
        each(
            #[inline(always)]
            |k| self.finish(s[k], &commanded[k], &next[k], dt, water),
        )
    }
}

impl Torpedo {
    /// The step's first part: the desired velocity over ground (the
    /// reference model integrates a second-order law's command), through
    /// the water, and the pilot's fin and rpm commands for the step.
    #[inline(always)]
    fn command(&self, s: &TorpedoState, cmd: &[f64; 3], first_order: bool, dt: f64) -> Commanded {
        let g = &self.gains;
        let mut reference = s.reference;
        let over_ground = if first_order {
            *cmd
        } else {
            reference.step(*cmd, s.ground, &g.limits, dt)
        };
        let c = match self.estimator {
            Some(_) => s.estimate,
            None => self.known_current,
        };
        let through_water = [over_ground[0] - c[0], over_ground[1] - c[1], over_ground[2]];
        let mut pilot = s.pilot;
        let u = pilot.command(g, &s.x, through_water, dt);
        Commanded {
            pilot,
            reference,
            u,
        }
    }

    /// The step's last part: the state after the step from `s` — the new
    /// 15 states `x`, the pilot's and reference model's states and commands
    /// `c`, the attitude's trig carried (or recomputed every
    /// [`TorpedoState::RESYNC_STEPS`]), the velocity over ground, the DVL
    /// estimate — and the propeller's thrust as the effort.
    #[inline(always)]
    fn finish(
        &self,
        s: &TorpedoState,
        c: &Commanded,
        x: &[f64; 15],
        dt: f64,
        water: Water<'_>,
    ) -> (TorpedoState, Actuation) {
        let (attitude, age) = if s.age + 1 >= TorpedoState::RESYNC_STEPS {
            (Attitude::of_state(x), 0)
        } else {
            let d = [x[3] - s.x[3], x[4] - s.x[4], x[5] - s.x[5]];
            (s.attitude.advanced(d), s.age + 1)
        };
        let ground = ground_velocity(x, &attitude);
        let estimate = match &self.estimator {
            // The DVL: velocity over ground minus velocity through the
            // water, at the step's end.
            Some(est) => {
                let cur = water.at_depth(x[0], x[1], x[2], dt);
                let water_rel = [ground[0] - cur[0], ground[1] - cur[1]];
                let measured = DvlEstimator::measure([ground[0], ground[1]], water_rel);
                est.update(s.estimate, measured, dt)
            }
            None => s.estimate,
        };
        let u = c.u;
        let p = self.model.params();
        let speed = (x[6] * x[6] + x[7] * x[7] + x[8] * x[8]).sqrt();
        let thrust = Remus100::propeller(x[14].clamp(-p.n_max, p.n_max), speed).0;
        let saturated = u[0].abs() >= p.delta_max || u[1].abs() >= p.delta_max || u[2] >= p.n_max;
        (
            TorpedoState {
                x: *x,
                pilot: c.pilot,
                reference: c.reference,
                estimate,
                commands: u,
                ground,
                attitude,
                age,
            },
            Actuation {
                effort: thrust.abs(),
                saturated,
                rate_limited: false,
            },
        )
    }
}

/// What the guidance and autopilots decided for a step: their new states
/// and the fin and rpm commands held over it.
#[derive(Debug, Clone, Copy)]
struct Commanded {
    pilot: Pilot,
    reference: ReferenceModel,
    u: [f64; 3],
}

impl Commanded {
    /// `s`'s pilot and reference model, no commands (a placeholder).
    fn of(s: &TorpedoState) -> Self {
        Self {
            pilot: s.pilot,
            reference: s.reference,
            u: [0.0; 3],
        }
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
    fn four_in_lanes_are_four_steps_bit_for_bit() {
        // Four different vehicles (cruising, turning hard, diving, slow
        // and astern) under second- and first-order commands, in still
        // water, a uniform tide and the unsteady double gyre (at each one's
        // depth), with and without the DVL estimator, for 300 steps: every
        // 15-state, pilot, estimate and actuation equal to stepping each
        // on its own. A yaw rate of 4 rad/s takes the large-turn path.
        let gyre = shoal_hydro::current::DoubleGyre {
            speed: 0.3,
            scale: 200.0,
            epsilon: 0.25,
            period: 300.0,
            origin: [0.0, 0.0],
        };
        let fields = [
            shoal_hydro::Current::constant([0.0, 0.0]),
            shoal_hydro::Current::constant([0.2, -0.1]),
            shoal_hydro::Current::new(vec![shoal_hydro::current::Part::DoubleGyre(gyre)]).unwrap(),
        ];
        let mut large_turns = 0;
        for field in &fields {
            for estimator in [None, Some(shoal_hydro::DvlEstimator::new(20.0).unwrap())] {
                for first_order in [false, true] {
                    let t = Torpedo {
                        estimator,
                        known_current: [0.05, 0.0],
                        ..remus()
                    };
                    let mut s = [
                        t.state_at([0.0, 0.0, 20.0], [1.5, 0.0, 0.0]),
                        t.state_at([10.0, -5.0, 25.0], [0.0, 1.2, 0.1]),
                        t.state_at([-30.0, 40.0, 5.0], [-1.0, -1.0, 0.3]),
                        t.state_at([60.0, 10.0, 30.0], [0.2, 0.0, -0.1]),
                    ];
                    s[1].x[11] = 4.0;
                    s[3].x[14] = -300.0;
                    let cmds = [
                        [0.1, 0.0, 0.0],
                        [-0.05, 0.2, 0.01],
                        [1.2, -0.4, 0.2],
                        [0.0, 0.0, -0.02],
                    ];
                    let cmds = cmds.map(|c| {
                        if first_order {
                            [1.5 * c[0] + 1.0, c[1], c[2]]
                        } else {
                            c
                        }
                    });
                    let dt = 0.01;
                    for k in 0..300 {
                        let w = Water::of(field, k as f64 * dt, 0.0);
                        let one: [(TorpedoState, Actuation); 4] =
                            std::array::from_fn(|i| t.step(&s[i], &cmds[i], first_order, dt, w));
                        let quad = t.step_group(
                            [&s[0], &s[1], &s[2], &s[3]],
                            [&cmds[0], &cmds[1], &cmds[2], &cmds[3]],
                            first_order,
                            dt,
                            w,
                        );
                        for i in 0..4 {
                            assert_eq!(quad[i].0, one[i].0, "vehicle {i}, step {k}");
                            assert_eq!(quad[i].1.effort.to_bits(), one[i].1.effort.to_bits());
                            assert_eq!(quad[i].1.saturated, one[i].1.saturated);
                        }
                        // A first stage's yaw increment beyond the Taylor range.
                        let d = s[1].x[11] * 0.5 * dt;
                        large_turns += usize::from(d.abs() > shoal_hydro::kinematics::TAYLOR_LIMIT);
                        s = one.map(|o| o.0);
                    }
                    assert!(s.iter().all(|v| v.is_finite()));
                }
            }
        }
        assert!(large_turns > 0, "the large-turn path was never taken");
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
            x = shoal_hydro::rk4(&x, dt, |_, y, _| t.model.derivative(y, &u, [0.0, 0.0]));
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
