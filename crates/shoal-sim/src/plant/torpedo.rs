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
//! Four torpedoes step together ([`Plant::step_quad`]): their guidance and
//! autopilots one at a time, their RK4 integrations side by side in SIMD
//! lanes (the model's derivative is written over
//! [`Lanes`](shoal_hydro::Lanes)), bit-identical to four single steps.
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
use shoal_hydro::lanes::{pack, unpack, Lanes};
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
    const STEPS_IN_LANES: bool = true;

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
        let c = self.command(s, cmd, first_order, dt);
        let x = match self.rk4(&s.x, &c.u, &s.attitude, dt, water, |a, d| {
            a.advanced_small(d)
        }) {
            (x, true) => x,
            _ => self.rk4_large_turn(s, &c.u, dt, water),
        };
        self.finish(s, &c, &x, dt, water)
    }

    /// Four torpedoes: guidance and autopilots one at a time (their state
    /// machines branch), then the four RK4 integrations side by side in
    /// SIMD lanes, then each vehicle's bookkeeping. Bit-identical to four
    /// [`Plant::step`]s (tested).
    #[inline]
    fn step_quad(
        &self,
        s: [&TorpedoState; 4],
        cmd: [&[f64; 3]; 4],
        first_order: bool,
        dt: f64,
        water: Water<'_>,
    ) -> [(TorpedoState, Actuation); 4] {
        let c = |k: usize| self.command(s[k], cmd[k], first_order, dt);
        let commanded = [c(0), c(1), c(2), c(3)];
        let x = pack(s.map(|s| &s.x));
        let u = pack([
            &commanded[0].u,
            &commanded[1].u,
            &commanded[2].u,
            &commanded[3].u,
        ]);
        let a0 = Attitude::pack(s.map(|s| &s.attitude));
        let next = match self.rk4(&x, &u, &a0, dt, water, |a, d| a.advanced_small(d)) {
            (next, true) => unpack(&next),
            // A stage turned some vehicle beyond the Taylor range: each
            // one on its own (as `step` would).
            _ => {
                let one = |k: usize| self.rk4_large_turn(s[k], &commanded[k].u, dt, water);
                [one(0), one(1), one(2), one(3)]
            }
        };
        let f = |k: usize| self.finish(s[k], &commanded[k], &next[k], dt, water);
        [f(0), f(1), f(2), f(3)]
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

    /// RK4 of the 15 states from `x` (attitude `a0`) with `u` held, one
    /// vehicle or a lane each, each stage in the current where and when
    /// (and at the depth) the stage puts the vehicle, each stage's
    /// attitude from the step's start by `advance` (angle addition), with
    /// whether every increment was in `advance`'s range.
    #[inline(always)]
    fn rk4<L: Lanes>(
        &self,
        x: &[L; 15],
        u: &[L; 3],
        a0: &Attitude<L>,
        dt: f64,
        water: Water<'_>,
        advance: impl Fn(&Attitude<L>, [L; 3]) -> (Attitude<L>, bool),
    ) -> ([L; 15], bool) {
        let m = &self.model;
        let c = L::splat;
        let at = |y: &[L; 15], o: f64| water.at_depth_lanes(y[0], y[1], y[2], o);
        let rel = |y: &[L; 15]| advance(a0, [y[3] - x[3], y[4] - x[4], y[5] - x[5]]);
        let axpy = |a: &[L; 15], k: L, b: &[L; 15]| -> [L; 15] {
            let mut out = *a;
            for (o, b) in out.iter_mut().zip(b) {
                *o = *o + k * *b;
            }
            out
        };
        let k1 = m.derivative_lanes(x, u, at(x, 0.0), a0);
        let x2 = axpy(x, c(0.5 * dt), &k1);
        let (a2, ok2) = rel(&x2);
        let k2 = m.derivative_lanes(&x2, u, at(&x2, 0.5 * dt), &a2);
        let x3 = axpy(x, c(0.5 * dt), &k2);
        let (a3, ok3) = rel(&x3);
        let k3 = m.derivative_lanes(&x3, u, at(&x3, 0.5 * dt), &a3);
        let x4 = axpy(x, c(dt), &k3);
        let (a4, ok4) = rel(&x4);
        let k4 = m.derivative_lanes(&x4, u, at(&x4, dt), &a4);
        let sum = axpy(&axpy(&axpy(&k1, c(2.0), &k2), c(2.0), &k3), c(1.0), &k4);
        (axpy(x, c(dt / 6.0), &sum), ok2 & ok3 & ok4)
    }

    /// [`Torpedo::rk4`] of one vehicle when a stage's attitude increment
    /// leaves the Taylor range (libm for that angle, as
    /// [`Attitude::advanced`] does).
    #[cold]
    #[inline(never)]
    fn rk4_large_turn(
        &self,
        s: &TorpedoState,
        u: &[f64; 3],
        dt: f64,
        water: Water<'_>,
    ) -> [f64; 15] {
        self.rk4(&s.x, u, &s.attitude, dt, water, |a, d| {
            (a.advanced(d), true)
        })
        .0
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
                        let quad = t.step_quad(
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
                        let (a0, d) = (&s[1].attitude, [0.0, 0.0, s[1].x[11] * 0.5 * dt]);
                        large_turns += usize::from(!a0.advanced_small(d).1);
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
