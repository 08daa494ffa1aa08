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
//! step needs no libm call in the common case (see [`Trig`]), and
//! [`Plant::step_quad`] steps four of them side by side in SIMD lanes.

use crate::SimError;

mod spatial;
mod torpedo;

use shoal_consensus::{Order, Third};
use shoal_hydro::control::{velocity_loop, ComputedTorque, ForceCommand};
use shoal_hydro::kinematics::Trig;
use shoal_hydro::lanes::{f64x4, pack, unpack, Lanes};
use shoal_hydro::{DvlEstimator, Hydrodynamics, SingleIntegrator, Vehicle, Vessel, Water};
pub use torpedo::{Torpedo, TorpedoState};

/// Arithmetic RK4 needs on a state.
pub trait StateVec: Copy + Send + Sync + std::fmt::Debug {
    /// `self + k · other`.
    fn axpy(&self, k: f64, other: &Self) -> Self;
    /// Whether every component is finite.
    fn is_finite(&self) -> bool;
}

impl<const N: usize> StateVec for [f64; N] {
    #[inline]
    fn axpy(&self, k: f64, other: &Self) -> Self {
        std::array::from_fn(|i| self[i] + k * other[i])
    }
    #[inline]
    fn is_finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
}

/// What the engine needs of a plant state besides copying it.
pub trait PlantState: Copy + Send + Sync + std::fmt::Debug + Default {
    /// Whether every component is finite.
    fn is_finite(&self) -> bool;
}

impl PlantState for [f64; 4] {
    #[inline]
    fn is_finite(&self) -> bool {
        StateVec::is_finite(self)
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
    #[inline]
    fn is_finite(&self) -> bool {
        StateVec::is_finite(&self.x)
    }
}

/// One classical RK4 step of `v` from `x` with the input held, each stage
/// in the current `current(state, offset)` gives where the stage's state is,
/// `offset` seconds into the step.
#[inline]
pub fn rk4<V: Vehicle>(
    v: &V,
    x: &V::State,
    u: &V::Input,
    dt: f64,
    current: impl Fn(&V::State, f64) -> [f64; 2],
) -> V::State
where
    V::State: StateVec,
{
    let k1 = v.derivative(x, u, current(x, 0.0));
    let x2 = x.axpy(0.5 * dt, &k1);
    let k2 = v.derivative(&x2, u, current(&x2, 0.5 * dt));
    let x3 = x.axpy(0.5 * dt, &k2);
    let k3 = v.derivative(&x3, u, current(&x3, 0.5 * dt));
    let x4 = x.axpy(dt, &k3);
    let k4 = v.derivative(&x4, u, current(&x4, dt));
    let s = k1.axpy(2.0, &k2).axpy(2.0, &k3).axpy(1.0, &k4);
    x.axpy(dt / 6.0, &s)
}

/// What the actuators did over one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Actuation {
    /// `‖u‖` (point masses, the applied acceleration or velocity) or `‖τ‖`
    /// (vessels, N), for the effort integral.
    pub effort: f64,
    /// Whether the actuators saturated.
    pub saturated: bool,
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
    /// The on-board current estimate in `s` (vessels with an estimator;
    /// `None` for every other plant).
    fn current_estimate(&self, _s: &Self::State) -> Option<[f64; 2]> {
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

    /// Whether [`Plant::step_quad`] is faster than four [`Plant::step`]s
    /// (it runs them in SIMD lanes); the engine then steps followers four
    /// at a time, otherwise in pairs ([`Plant::step_pair`]).
    const STEPS_IN_LANES: bool = false;

    /// Two independent [`Plant::step`]s (the engine's pairs for plants that
    /// do not step in lanes). Must equal two calls to `step` bit for bit.
    #[inline]
    fn step_pair(
        &self,
        s: [&Self::State; 2],
        cmd: [&[f64; P]; 2],
        first_order: bool,
        dt: f64,
        water: Water<'_>,
    ) -> [(Self::State, Actuation); 2] {
        [
            self.step(s[0], cmd[0], first_order, dt, water),
            self.step(s[1], cmd[1], first_order, dt, water),
        ]
    }

    /// Four independent [`Plant::step`]s. Must equal four calls to `step`
    /// bit for bit; plants whose step is one long chain of dependent
    /// operations (vessels: computed torque, then four RK4 stages) override
    /// it to run the four in the lanes of SIMD vectors.
    #[inline]
    fn step_quad(
        &self,
        s: [&Self::State; 4],
        cmd: [&[f64; P]; 4],
        first_order: bool,
        dt: f64,
        water: Water<'_>,
    ) -> [(Self::State, Actuation); 4] {
        let one = |k: usize| self.step(s[k], cmd[k], first_order, dt, water);
        [one(0), one(1), one(2), one(3)]
    }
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
        let p = rk4(&SingleIntegrator, &[s[0], s[1]], cmd, dt, |q, o| {
            water.at(q[0], q[1], o)
        });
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
}

impl<H: Hydrodynamics> Plant<3> for Marine<H> {
    type State = VesselState;
    const STEPS_IN_LANES: bool = true;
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
        let next = self.plant.rk4_at(&s.x, s.trig, &f.tau, dt, water);
        (
            self.estimated(s.stepped(next, f.tau), water, dt),
            actuation(&f),
        )
    }
    #[inline]
    fn step_quad(
        &self,
        s: [&VesselState; 4],
        cmd: [&[f64; 3]; 4],
        first: bool,
        dt: f64,
        water: Water<'_>,
    ) -> [(VesselState, Actuation); 4] {
        // First-order commands take the coupled step one vessel at a time,
        // and so do vessels that estimate the current on board.
        match (!first && self.estimator.is_none())
            .then(|| self.step_lanes(s, cmd, dt, water))
            .flatten()
        {
            Some(out) => out,
            None => {
                let one = |k: usize| self.step(s[k], cmd[k], first, dt, water);
                [one(0), one(1), one(2), one(3)]
            }
        }
    }
}

impl<H: Hydrodynamics> Marine<H> {
    /// [`Plant::step`] for four vessels in SIMD lanes, on the common path
    /// only: `None` if a force is not finite or a heading turns beyond the
    /// Taylor range of [`Trig::advanced`] in some lane (then step each on
    /// its own). The same generic arithmetic as `step`, so each vessel's
    /// result is bit-identical to its own step (tested).
    #[inline(always)]
    fn step_lanes(
        &self,
        s: [&VesselState; 4],
        cmd: [&[f64; 3]; 4],
        dt: f64,
        water: Water<'_>,
    ) -> Option<[(VesselState, Actuation); 4]> {
        let x = pack(s.map(|s| &s.x));
        let trig = Trig {
            sin: f64x4::new(s.map(|s| s.trig.sin)),
            cos: f64x4::new(s.map(|s| s.trig.cos)),
        };
        let a = pack(cmd);
        let torque = self.controller.torque_lanes(&x, trig, a);
        let (tau, saturated) = self.controller.limits().saturate_lanes(torque)?;
        let next = self.plant.rk4_lanes(&x, trig, &tau, dt, water)?;
        let (next_trig, ok) = trig.advanced_small(next[2] - x[2]);
        if !ok {
            return None;
        }
        let effort = effort(&tau);
        let (next, tau) = (unpack(&next), unpack(&tau));
        let out = |k: usize| {
            let state = s[k].stepped_to(next[k], next_trig.lane(k), tau[k]);
            let act = Actuation {
                effort: effort.lane(k),
                saturated: saturated & (1 << k) != 0,
            };
            (state, act)
        };
        // Written out rather than `array::from_fn`, whose closure LLVM
        // left out of line here.
        Some([out(0), out(1), out(2), out(3)])
    }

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
        let stage = |x: &[f64; 6], trig: Trig, offset: f64| {
            let [xd, yd] = trig.to_earth([x[3], x[4]]);
            let a = velocity_loop(self.k_v, *u, [xd, yd, x[5]]);
            let f = match self.estimator {
                None => self.controller.forces_at(x, trig, a),
                Some(_) => self.controller.forces_with(x, trig, a, s.estimate),
            };
            let current = water.at(x[0], x[1], offset);
            (self.plant.derivative_at(x, trig, &f.tau, current), f)
        };
        let x0 = &s.x;
        let (k1, f1) = stage(x0, s.trig, 0.0);
        let x2 = x0.axpy(0.5 * dt, &k1);
        let (k2, f2) = stage(&x2, Trig::of(x2[2]), 0.5 * dt);
        let x3 = x0.axpy(0.5 * dt, &k2);
        let (k3, f3) = stage(&x3, Trig::of(x3[2]), 0.5 * dt);
        let x4 = x0.axpy(dt, &k3);
        let (k4, f4) = stage(&x4, Trig::of(x4[2]), dt);
        let next = x0.axpy(dt / 6.0, &k1.axpy(2.0, &k2).axpy(2.0, &k3).axpy(1.0, &k4));
        let tau: [f64; 3] = std::array::from_fn(|c| {
            (f1.tau[c] + 2.0 * f2.tau[c] + 2.0 * f3.tau[c] + f4.tau[c]) / 6.0
        });
        let act = Actuation {
            effort: effort(&tau),
            saturated: f1.saturated || f2.saturated || f3.saturated || f4.saturated,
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
    }
}

/// `‖τ‖` (N), per lane.
#[inline(always)]
fn effort<L: Lanes>(tau: &[L; 3]) -> L {
    (tau[0] * tau[0] + tau[1] * tau[1] + tau[2] * tau[2]).sqrt()
}

#[cfg(test)]
mod tests;
