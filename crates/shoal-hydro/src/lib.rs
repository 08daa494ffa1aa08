//! # shoal-hydro
//!
//! Vehicle models for formation control (docs/theory.md §4), as a library that knows
//! nothing about graphs, control laws or the simulation engine:
//!
//! * [`point`]: single and double integrator point masses, the models the
//!   consensus theorems are stated for;
//! * [`kinematics`]: the rotation `R(ψ)` of eq. 8 and `S(r)`;
//! * [`fossen`]: the generic Fossen 3-DOF model `Mν̇ + C(ν)ν + D(ν)ν = τ`
//!   (eqs. 1–8) and its earth-frame form (eqs. 4–6);
//! * [`infante`]: the INFANTE AUV of the paper's Table 1;
//! * [`remus`]: the REMUS 100 torpedo AUV in 6-DOF (Fossen 2021 §8.4):
//!   the model and its derivative;
//! * [`autopilot`]: heading (integral SMC), depth (cascaded PI–PID) and
//!   speed (feed-forward + PI) loops for torpedo AUVs, with anti-windup;
//! * [`guidance`]: from a consensus command to those loops' setpoints (a
//!   bounded reference model for accelerations, speed–course–depth, the
//!   minimum-speed weave);
//! * [`pilot`]: guidance and the three loops together, from a desired
//!   velocity through the water to fin and rpm commands;
//! * [`current`]: ocean current fields (constant, depth shear, tidal, the
//!   double gyre; composable) and the [`Water`] each integration step sees;
//! * [`estimator`]: the on-board current estimator (DVL: velocity over
//!   ground minus velocity through water, low-passed with a stated time
//!   constant);
//! * [`control`]: actuator limits and saturation, the controller side's
//!   inverse dynamics (computed torque) with its own — possibly mismatched —
//!   model, and the velocity loop for first-order commands;
//! * [`rk4`](mod@rk4): the one RK4 step every integrator here and in the
//!   engine uses.
//!
//! Every model implements [`Vehicle`]: a state layout, an input, and the
//! state derivative given that input and a constant earth-frame ocean
//! current. The engine chooses the step `dt` and what is held over it.
//!
//! **Groups of vehicles.** The vessel and REMUS 100 steps also come for
//! [`GROUP`] vehicles at once ([`ComputedTorque::held_steps`],
//! [`Remus100::rk4_group`]): inside this crate their arithmetic runs in
//! SIMD lanes, one vehicle per lane, bit-identical to one at a time. The
//! lane types are private to the crate; a model author implements
//! [`Hydrodynamics`] or [`Vehicle`] in plain `f64` and never sees them.
//!
//! Units are SI throughout: m, s, rad, kg, N, N·m.

pub mod autopilot;
pub mod control;
pub mod current;
pub mod estimator;
pub mod fossen;
pub mod guidance;
pub mod infante;
pub mod kinematics;
pub(crate) mod lanes;
pub mod pilot;
pub mod point;
pub mod remus;
pub mod rk4;

pub use control::{ActuatorLimits, ComputedTorque, RateLimits};
pub use current::{Current, CurrentField, Water};
pub use estimator::DvlEstimator;
pub use fossen::{FossenParams, Hydrodynamics, QuadraticForces, Vessel};
pub use infante::InfanteParams;
pub use pilot::{Pilot, PilotGains};
pub use point::{DoubleIntegrator, SingleIntegrator};
pub use remus::{Remus100, Remus100Params};
pub use rk4::rk4;

/// Vehicles stepped together by the grouped steps
/// ([`ComputedTorque::held_steps`], [`Remus100::rk4_group`]): one per lane
/// of a four-wide SIMD vector (`f64x4`; two SSE2 registers on x86-64
/// without AVX, one with it). A group of any other size is stepped one
/// vehicle at a time, with the same results.
pub const GROUP: usize = 4;

/// A vehicle model: state layout and dynamics (one required method).
pub trait Vehicle: Send + Sync {
    /// Plant state, e.g. `[x, y, vx, vy]` or `[x, y, ψ, u, v, r]`.
    type State: Copy + Default + core::fmt::Debug + Send + Sync;
    /// Input: a velocity, an acceleration or body-frame forces `τ`.
    type Input: Copy + Default + core::fmt::Debug + Send + Sync;
    /// `ẋ = f(x, u)` under a constant earth-frame current `[c_x, c_y]` (m/s).
    fn derivative(&self, x: &Self::State, u: &Self::Input, current: [f64; 2]) -> Self::State;
}

/// Textbook RK4 over [`Vehicle::derivative`] with the input held: the
/// reference the optimised vessel integrators are tested against (and the
/// REMUS tests' integrator).
#[cfg(test)]
pub(crate) fn plain_rk4<const N: usize, V: Vehicle<State = [f64; N], Input = [f64; 3]>>(
    v: &V,
    x: [f64; N],
    tau: [f64; 3],
    dt: f64,
    current: [f64; 2],
) -> [f64; N] {
    rk4(&x, dt, |_, s, _| v.derivative(s, &tau, current))
}

/// Why a vehicle parameter set is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HydroError {
    /// A parameter is NaN or infinite.
    #[error("parameter `{name}` = {value} is not finite")]
    NotFinite {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The mass matrix is not symmetric positive definite.
    #[error("mass matrix M = M_RB + M_A is not positive definite ({0})")]
    MassNotPositive(String),
    /// A damping derivative is positive: in SNAME notation `D = −diag(…)`,
    /// so a positive derivative feeds energy into the vehicle.
    #[error(
        "damping `{name}` = {value} must be <= 0 (SNAME sign; a positive value feeds energy in)"
    )]
    NotDissipative {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A limit or gain is not positive.
    #[error("`{name}` = {value} must be > 0")]
    NotPositive {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
}
