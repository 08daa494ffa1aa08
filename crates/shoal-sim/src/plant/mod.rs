//! Plants as the engine sees them: a vehicle model plus the way a consensus
//! command reaches it (docs/theory.md §4), integrated by RK4 at `dt` with the command
//! held over the step.
//!
//! | plant | first-order command `u` (velocity) | second-order command `a` (acceleration) |
//! |---|---|---|
//! | [`PointMass1`] (single integrator, p = 2) | applied directly: `η̇ = u + V_c` | refused ([`SimError::Incompatible`]) |
//! | [`PointMass2`] (double integrator, p = 2) | velocity loop `a = k_v(u − η̇)`, a continuous loop integrated with the plant (its exact solution) | applied directly: `η̈ = a` (RK4 with a held input is exact here; its closed form is used) |
//! | [`Marine`] (3-DOF vessel, p = 3) | velocity loop, then computed torque | computed torque `τ = M̂ν̇_d − f̂(ν)`, saturated |
//!
//! The consensus command is held between samples (period `h`). The
//! velocity loop of a first-order law is continuous: its acceleration
//! follows the vehicle's velocity inside each step (the double
//! integrator's exact solution; for vessels every RK4 stage recomputes the
//! loop and the computed torque from the stage's state). A second-order
//! law's computed torque is evaluated at the start of each step `dt` and
//! held over it, as a thruster controller running at rate `1/dt` does.
//! Vessels carry their heading's sine and cosine in [`VesselState`], so a
//! step needs no libm call in the common case (see [`Trig`]), and step
//! [`shoal_hydro::GROUP`] at a time ([`Plant::step_group`]), which
//! shoal-hydro runs in SIMD lanes behind its grouped steps.

use crate::SimError;

mod spatial;
mod torpedo;

use crate::actuators::{ActuatorWatch, Actuators, Reversals};
use shoal_consensus::{Order, Third};
use shoal_hydro::control::{velocity_loop, ComputedTorque, ForceCommand, RateLimits};
use shoal_hydro::kinematics::Trig;
use shoal_hydro::{rk4, DvlEstimator, Hydrodynamics, SingleIntegrator, Vehicle, Vessel, Water};
pub use torpedo::{Torpedo, TorpedoState};

/// What the engine needs of a plant state besides copying it.
pub trait PlantState: Copy + Send + Sync + std::fmt::Debug + Default {
    /// What a follower keeps to count its actuators' reversals
    /// ([`crate::actuators`]): `()` for plants without actuators.
    type Watch: ActuatorWatch;
    /// Whether every component is finite.
    fn is_finite(&self) -> bool;
}

/// Point-mass states `[position, velocity]`.
impl<const N: usize> PlantState for [f64; N]
where
    [f64; N]: Default,
{
    type Watch = ();
    #[inline]
    fn is_finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
}

/// A vessel's state `[x, y, ψ, u, v, r]` with `sin ψ`, `cos ψ` alongside:
/// the computed torque, the first RK4 stage, the pose and the broadcast all
/// need them.
///
/// A step advances the trig by the step's heading increment
/// ([`Trig::advanced`], a few multiplications) and recomputes it exactly
/// with libm every [`VesselState::RESYNC_STEPS`] steps, so it agrees with
/// [`Trig::of`]`(ψ)` to rounding drift over at most that many steps (below
/// `1e-13`; tested) and is exact right after [`VesselState::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VesselState {
    x: [f64; 6],
    trig: Trig,
    /// Forces applied over the step that led here (N, N, N·m).
    tau: [f64; 3],
    /// The on-board current estimate (m/s, earth frame; zero without an
    /// estimator).
    estimate: [f64; 2],
    /// Steps since the trig was last computed by libm.
    age: u32,
}

impl VesselState {
    /// Steps between exact recomputations of the heading's trig.
    pub const RESYNC_STEPS: u32 = 32;

    /// The state `[x, y, ψ, u, v, r]` with its heading's trig.
    #[inline]
    pub fn new(x: [f64; 6]) -> Self {
        Self {
            x,
            trig: Trig::of(x[2]),
            tau: [0.0; 3],
            estimate: [0.0; 2],
            age: 0,
        }
    }
    /// The state after a step from `self` to coordinates `x` under `tau`.
    #[inline]
    fn stepped(&self, x: [f64; 6], tau: [f64; 3]) -> Self {
        self.stepped_to(x, self.trig.advanced(x[2] - self.x[2]), tau)
    }
    /// [`VesselState::stepped`] with the advanced trig supplied (used unless
    /// this step resynchronises).
    #[inline(always)]
    fn stepped_to(&self, x: [f64; 6], trig: Trig, tau: [f64; 3]) -> Self {
        if self.age + 1 >= Self::RESYNC_STEPS {
            return Self::resynced(x, tau, self.estimate);
        }
        Self {
            x,
            trig,
            tau,
            estimate: self.estimate,
            age: self.age + 1,
        }
    }
    /// A state with its trig recomputed by libm. Out of line, because
    /// libm's sine and cosine are pure and LLVM may otherwise evaluate them
    /// on every step and select the result (see [`Trig::advanced`]).
    #[cold]
    #[inline(never)]
    fn resynced(x: [f64; 6], tau: [f64; 3], estimate: [f64; 2]) -> Self {
        Self {
            tau,
            estimate,
            ..Self::new(x)
        }
    }
    /// `[x, y, ψ, u, v, r]`.
    #[inline]
    pub fn coords(&self) -> &[f64; 6] {
        &self.x
    }
    /// `sin ψ`, `cos ψ`.
    #[inline]
    pub fn trig(&self) -> Trig {
        self.trig
    }
    /// The on-board current estimate (m/s, earth frame).
    #[inline]
    pub fn estimate(&self) -> [f64; 2] {
        self.estimate
    }
}

impl Default for VesselState {
    fn default() -> Self {
        Self::new([0.0; 6])
    }
}

impl PlantState for VesselState {
    type Watch = Reversals;
    #[inline]
    fn is_finite(&self) -> bool {
        self.x.is_finite()
    }
}

/// What the actuators did over one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Actuation {
    /// `‖u‖` (point masses, the applied acceleration or velocity) or `‖τ‖`
    /// (vessels, N), for the effort integral.
    pub effort: f64,
    /// Whether the actuators saturated.
    pub saturated: bool,
    /// Whether a rate limit held an actuator back.
    pub rate_limited: bool,
}

/// A plant driven by `P`-dimensional consensus commands.
pub trait Plant<const P: usize>: Sync {
    /// Plant state.
    type State: PlantState;
    /// What the third coordinate is when `P = 3`: the heading for 3-DOF
    /// vessels (the default), the depth for vehicles in 3-D.
    const THIRD: Third = Third::Heading;
    /// Checks that the plant can take commands of this order (every plant
    /// unless it says otherwise).
    fn accepts(&self, _order: Order) -> Result<(), SimError> {
        Ok(())
    }
    /// Plant state at earth-frame pose `η` and velocity `η̇`.
    fn state_at(&self, pos: [f64; P], vel: [f64; P]) -> Self::State;
    /// Earth-frame pose `η` and velocity `η̇`.
    fn pose(&self, s: &Self::State) -> ([f64; P], [f64; P]);
    /// Body forces `[τ_u, τ_v, τ_r]` applied over the step that led to `s`
    /// (vessels; zero for point masses, which have none).
    fn force(&self, _s: &Self::State) -> [f64; 3] {
        [0.0; 3]
    }
    /// The actuators [`Plant::force`] reports, with their ranges, whose
    /// reversals the engine counts ([`crate::actuators`]); `None` for
    /// plants without any (point masses).
    fn actuators(&self) -> Option<Actuators> {
        None
    }
    /// The on-board current estimate in `s` (vessels with an estimator;
    /// `None` for every other plant).
    fn current_estimate(&self, _s: &Self::State) -> Option<[f64; 2]> {
        None
    }
    /// The body-frame state of a plant with a 3-D attitude (the torpedo:
    /// Euler angles, body velocities, actual actuator positions); `None`
    /// for the others (a planar vessel's heading is its pose's third
    /// coordinate, its body forces are [`Plant::force`]).
    fn body(&self, _s: &Self::State) -> Option<crate::Body> {
        None
    }
    /// Advances one step `dt` under the held command (a velocity for
    /// first-order laws, an acceleration otherwise).
    fn step(
        &self,
        s: &Self::State,
        cmd: &[f64; P],
        first_order: bool,
        dt: f64,
        water: Water<'_>,
    ) -> (Self::State, Actuation);

    /// Followers the engine steps together ([`Plant::step_group`]): 1, 2,
    /// 4 or 8 (other values do not compile). The default, 2, lets the
    /// processor overlap two followers' dependency chains (measured fastest
    /// for the double integrator); vessels and torpedoes take
    /// [`shoal_hydro::GROUP`], the width of hydro's SIMD lanes.
    const GROUP: usize = 2;

    /// `G` independent [`Plant::step`]s; the engine calls it with
    /// `G =` [`Plant::GROUP`] (and fleets smaller than a group take
    /// `step`). Must equal `G` calls to `step` bit for bit, which the
    /// default makes.
    #[inline(always)]
    fn step_group<const G: usize>(
        &self,
        s: [&Self::State; G],
        cmd: [&[f64; P]; G],
        first_order: bool,
        dt: f64,
        water: Water<'_>,
    ) -> [(Self::State, Actuation); G] {
        each(
            #[inline(always)]
            |k| self.step(s[k], cmd[k], first_order, dt, water),
        )
    }
}

/// `[f(0), …, f(G − 1)]` by a plain loop over a default-filled array. For
/// an `f` as large as a plant step, `std::array::from_fn` leaves its
/// per-element closure out of line (measured: +30 % instructions for a
/// double-integrator swarm); this loop is unrolled and inlined.
#[inline(always)]
pub(crate) fn each<T: Copy + Default, const G: usize>(mut f: impl FnMut(usize) -> T) -> [T; G] {
    let mut out = [T::default(); G];
    for k in 0..G {
        out[k] = f(k);
    }
    out
}

fn norm<const N: usize>(v: &[f64; N]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Single-integrator point mass (`η̇ = u`), first-order laws only.
#[derive(Debug, Clone, Copy, Default)]
pub struct PointMass1;

impl Plant<2> for PointMass1 {
    /// `[x, y, ẋ, ẏ]`: the velocity is the one applied over the last step
    /// (command plus current), kept so the agent can broadcast it.
    type State = [f64; 4];
    fn accepts(&self, order: Order) -> Result<(), SimError> {
        match order {
            Order::First => Ok(()),
            Order::Second => Err(SimError::Incompatible(
                "the law commands accelerations; a single integrator takes velocities (use a double integrator)".into(),
            )),
        }
    }
    fn state_at(&self, pos: [f64; 2], vel: [f64; 2]) -> [f64; 4] {
        [pos[0], pos[1], vel[0], vel[1]]
    }
    #[inline]
    fn pose(&self, s: &[f64; 4]) -> ([f64; 2], [f64; 2]) {
        ([s[0], s[1]], [s[2], s[3]])
    }
    #[inline]
    fn step(
        &self,
        s: &[f64; 4],
        cmd: &[f64; 2],
        _first: bool,
        dt: f64,
        water: Water<'_>,
    ) -> ([f64; 4], Actuation) {
        let p = rk4(
            &[s[0], s[1]],
            dt,
            #[inline(always)]
            |o, q, _| SingleIntegrator.derivative(q, cmd, water.at(q[0], q[1], o)),
        );
        // The velocity applied over the step: the command plus the current
        // (its mean over the step where the current varies).
        let vel = match water.constant() {
            Some(c) => [cmd[0] + c[0], cmd[1] + c[1]],
            None => [(p[0] - s[0]) / dt, (p[1] - s[1]) / dt],
        };
        (
            [p[0], p[1], vel[0], vel[1]],
            Actuation {
                effort: norm(cmd),
                ..Actuation::default()
            },
        )
    }
}

/// Double-integrator point mass (`η̈ = u`); first-order commands go through
/// a velocity loop of gain `k_v` (1/s).
#[derive(Debug, Clone, Copy)]
pub struct PointMass2 {
    /// Velocity-loop gain `k_v` (1/s) for first-order laws.
    pub k_v: f64,
}

impl Default for PointMass2 {
    fn default() -> Self {
        Self { k_v: 2.0 }
    }
}

impl Plant<2> for PointMass2 {
    type State = [f64; 4];
    fn state_at(&self, pos: [f64; 2], vel: [f64; 2]) -> [f64; 4] {
        [pos[0], pos[1], vel[0], vel[1]]
    }
    #[inline]
    fn pose(&self, s: &[f64; 4]) -> ([f64; 2], [f64; 2]) {
        ([s[0], s[1]], [s[2], s[3]])
    }
    #[inline]
    fn step(
        &self,
        s: &[f64; 4],
        cmd: &[f64; 2],
        first: bool,
        dt: f64,
        water: Water<'_>,
    ) -> ([f64; 4], Actuation) {
        if first {
            return self.velocity_loop_step(s, cmd, dt);
        }
        let a = *cmd;
        // RK4 with the input held over the step is exact for η̈ = a; this is
        // its closed form (equal to rounding, and the hot path of swarms).
        let _ = water;
        let h2 = 0.5 * dt * dt;
        let next = [
            s[0] + s[2] * dt + a[0] * h2,
            s[1] + s[3] * dt + a[1] * h2,
            s[2] + a[0] * dt,
            s[3] + a[1] * dt,
        ];
        (
            next,
            Actuation {
                effort: norm(&a),
                ..Actuation::default()
            },
        )
    }
}

impl PointMass2 {
    /// One step of the velocity loop `η̈ = k_v(u − η̇)` coupled with the
    /// plant, `u` held: the exact solution
    /// `η̇(dt) = u + (η̇₀ − u)e^{−k_v dt}`,
    /// `η(dt) = η₀ + u dt + (η̇₀ − u)(1 − e^{−k_v dt})/k_v`
    /// (the acceleration follows the velocity inside the step; it is not
    /// held). The effort is `∫‖a‖dt / dt` over the step, which is
    /// `‖k_v(u − η̇₀)‖ (1 − e^{−k_v dt})/(k_v dt)` since `a` keeps its
    /// direction.
    #[inline]
    fn velocity_loop_step(&self, s: &[f64; 4], u: &[f64; 2], dt: f64) -> ([f64; 4], Actuation) {
        let k = self.k_v;
        let a0 = velocity_loop(k, *u, [s[2], s[3]]);
        // (1 − e^{−k dt})/k, → dt as k → 0 (no loop: the velocity is kept).
        let decayed = -(-k * dt).exp_m1();
        let gain = if k > 0.0 { decayed / k } else { dt };
        let keep = 1.0 - decayed;
        let dv = [s[2] - u[0], s[3] - u[1]];
        let next = [
            s[0] + u[0] * dt + dv[0] * gain,
            s[1] + u[1] * dt + dv[1] * gain,
            u[0] + dv[0] * keep,
            u[1] + dv[1] * keep,
        ];
        (
            next,
            Actuation {
                effort: norm(&a0) * gain / dt,
                ..Actuation::default()
            },
        )
    }
}

/// A 3-DOF vessel: the plant's true model, the controller's computed torque
/// (own model, limits), and a velocity-loop gain for first-order laws.
#[derive(Debug, Clone)]
pub struct Marine<H: Hydrodynamics> {
    /// The plant.
    pub plant: Vessel<H>,
    /// The controller's inverse dynamics.
    pub controller: ComputedTorque<H>,
    /// Velocity-loop gain `k_v` (1/s) for first-order laws.
    pub k_v: f64,
    /// The on-board current estimator, whose estimate replaces the
    /// controller's fixed one (`None`: the fixed one, zero when unknown).
    pub estimator: Option<DvlEstimator>,
    /// The thrusters' slew rates ([`RateLimits::unlimited`]: none), applied
    /// to the saturated forces against the previous step's.
    pub rates: RateLimits,
}

impl<H: Hydrodynamics> Plant<3> for Marine<H> {
    type State = VesselState;
    const GROUP: usize = shoal_hydro::GROUP;
    fn state_at(&self, pos: [f64; 3], vel: [f64; 3]) -> VesselState {
        let [u, v] = Trig::of(pos[2]).to_body([vel[0], vel[1]]);
        VesselState::new([pos[0], pos[1], pos[2], u, v, vel[2]])
    }
    #[inline]
    fn pose(&self, s: &VesselState) -> ([f64; 3], [f64; 3]) {
        let x = &s.x;
        let [xd, yd] = s.trig.to_earth([x[3], x[4]]);
        ([x[0], x[1], x[2]], [xd, yd, x[5]])
    }
    fn force(&self, s: &VesselState) -> [f64; 3] {
        s.tau
    }
    /// The surge and sway forces and the yaw moment, across twice their
    /// limits.
    fn actuators(&self) -> Option<Actuators> {
        Some(Actuators {
            names: ["tau_u", "tau_v", "tau_r"],
            ranges: self.controller.limits().tau_max().map(|l| 2.0 * l),
            rates: self.rates.per_s(),
        })
    }
    fn current_estimate(&self, s: &VesselState) -> Option<[f64; 2]> {
        self.estimator.map(|_| s.estimate)
    }
    #[inline]
    fn step(
        &self,
        s: &VesselState,
        cmd: &[f64; 3],
        first: bool,
        dt: f64,
        water: Water<'_>,
    ) -> (VesselState, Actuation) {
        if first {
            return self.velocity_loop_step(s, cmd, dt, water);
        }
        let f = match self.estimator {
            None => self.controller.forces_at(&s.x, s.trig, *cmd),
            Some(_) => self.controller.forces_with(&s.x, s.trig, *cmd, s.estimate),
        };
        let (tau, slewed) = self.rates.limit(s.tau, f.tau, dt);
        let next = self.plant.rk4_at(&s.x, s.trig, &tau, dt, water);
        let mut act = actuation(&f);
        act.effort = effort(&tau);
        act.rate_limited = slewed;
        (self.estimated(s.stepped(next, tau), water, dt), act)
    }
    /// A second-order command held over the step without an on-board
    /// estimator or thruster rate limits goes through hydro's grouped step
    /// ([`ComputedTorque::held_steps`]); the rest one vessel at a time.
    #[inline(always)]
    fn step_group<const G: usize>(
        &self,
        s: [&VesselState; G],
        cmd: [&[f64; 3]; G],
        first: bool,
        dt: f64,
        water: Water<'_>,
    ) -> [(VesselState, Actuation); G] {
        let held = if !first && self.estimator.is_none() && self.rates.is_unlimited() {
            let (x, trig) = (s.map(|s| &s.x), s.map(|s| s.trig));
            self.controller
                .held_steps(&self.plant, x, trig, cmd, dt, water)
        } else {
            None
        };
        match held {
            Some(out) => each(
                #[inline(always)]
                |k| {
                    let h = &out[k];
                    let act = Actuation {
                        effort: effort(&h.tau),
                        saturated: h.saturated,
                        rate_limited: false,
                    };
                    (s[k].stepped_to(h.x, h.trig, h.tau), act)
                },
            ),
            None => each(
                #[inline(always)]
                |k| self.step(s[k], cmd[k], first, dt, water),
            ),
        }
    }
}

impl<H: Hydrodynamics> Marine<H> {
    /// A first-order command `u` through the velocity loop, integrated
    /// with the vessel: every RK4 stage recomputes the loop's acceleration
    /// `k_v(u − η̇)` and the computed torque (saturated) from the stage's
    /// own state, so the inner loop is continuous, not held over the step.
    /// The force reported is the RK4-weighted mean of the stages'; the
    /// actuators count as saturated if any stage saturated.
    fn velocity_loop_step(
        &self,
        s: &VesselState,
        u: &[f64; 3],
        dt: f64,
        water: Water<'_>,
    ) -> (VesselState, Actuation) {
        let (mut forces, mut n) = ([ForceCommand::default(); 4], 0);
        let mut slewed_any = false;
        let next = rk4(
            &s.x,
            dt,
            #[inline(always)]
            |offset, x, k| {
                let trig = match k {
                    None => s.trig,
                    Some(_) => Trig::of(x[2]),
                };
                let [xd, yd] = trig.to_earth([x[3], x[4]]);
                let a = velocity_loop(self.k_v, *u, [xd, yd, x[5]]);
                let mut f = match self.estimator {
                    None => self.controller.forces_at(x, trig, a),
                    Some(_) => self.controller.forces_with(x, trig, a, s.estimate),
                };
                // Every stage within one step's slew of the last step's force.
                let (tau, slewed) = self.rates.limit(s.tau, f.tau, dt);
                f.tau = tau;
                slewed_any |= slewed;
                forces[n] = f;
                n += 1;
                let current = water.at(x[0], x[1], offset);
                self.plant.derivative_at(x, trig, &f.tau, current)
            },
        );
        let [f1, f2, f3, f4] = forces;
        let tau: [f64; 3] = std::array::from_fn(|c| {
            (f1.tau[c] + 2.0 * f2.tau[c] + 2.0 * f3.tau[c] + f4.tau[c]) / 6.0
        });
        let act = Actuation {
            effort: effort(&tau),
            saturated: f1.saturated || f2.saturated || f3.saturated || f4.saturated,
            rate_limited: slewed_any,
        };
        (self.estimated(s.stepped(next, tau), water, dt), act)
    }

    /// `next` with the on-board current estimate advanced over the step
    /// that led to it (unchanged without an estimator): the DVL measures
    /// velocity over ground minus velocity through the water where the
    /// vessel now is.
    #[inline]
    fn estimated(&self, mut next: VesselState, water: Water<'_>, dt: f64) -> VesselState {
        if let Some(est) = &self.estimator {
            let x = &next.x;
            let over_ground = next.trig.to_earth([x[3], x[4]]);
            let c = water.at(x[0], x[1], dt);
            let through_water = [over_ground[0] - c[0], over_ground[1] - c[1]];
            let m = DvlEstimator::measure(over_ground, through_water);
            next.estimate = est.update(next.estimate, m, dt);
        }
        next
    }
}

#[inline(always)]
fn actuation(f: &ForceCommand) -> Actuation {
    Actuation {
        effort: effort(&f.tau),
        saturated: f.saturated,
        rate_limited: false,
    }
}

/// `‖τ‖` (N).
#[inline(always)]
fn effort(tau: &[f64; 3]) -> f64 {
    (tau[0] * tau[0] + tau[1] * tau[1] + tau[2] * tau[2]).sqrt()
}

#[cfg(test)]
mod tests;
