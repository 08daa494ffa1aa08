//! What an [`Observer`] receives at a recorded instant: a [`Frame`], one
//! [`AgentRecord`] per follower. The no-op observer `()` records nothing.

/// One follower's recorded values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentRecord<const P: usize> {
    /// Earth-frame pose `η`.
    pub pos: [f64; P],
    /// Earth-frame velocity `η̇`.
    pub vel: [f64; P],
    /// Tracking error `η − η_0 − d` (heading wrapped).
    pub err: [f64; P],
    /// Velocity error `η̇ − η̇_0 − ḋ`.
    pub verr: [f64; P],
    /// Held command.
    pub cmd: [f64; P],
    /// Applied body forces over the last step (vessels).
    pub force: [f64; 3],
    /// The true current where the follower is (m/s, earth frame).
    pub current: [f64; 2],
    /// Its on-board estimate of the current, if it runs an estimator.
    pub estimate: Option<[f64; 2]>,
    /// Its attitude, body velocities and actual actuators, if the plant
    /// has a 3-D attitude ([`crate::Plant::body`]).
    pub body: Option<Body>,
}

/// A 6-DOF vehicle's body-frame state (Fossen's notation): what a
/// reviewer checks of a torpedo's attitude and of its fins.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Body {
    /// Euler angles `[φ, θ, ψ]` (rad, zyx: roll, pitch, yaw).
    pub attitude: [f64; 3],
    /// Body velocities `ν = [u, v, w, p, q, r]` through the water (m/s,
    /// rad/s; surge, sway, heave, roll, pitch and yaw rates).
    pub nu: [f64; 6],
    /// The actuators' actual positions `[δ_r, δ_s, n]` (rad, rad, rpm),
    /// which lag and clip the commands ([`Plant::force`](crate::Plant::force)).
    pub actuators: [f64; 3],
}

impl<const P: usize> Default for AgentRecord<P> {
    fn default() -> Self {
        Self {
            pos: [0.0; P],
            vel: [0.0; P],
            err: [0.0; P],
            verr: [0.0; P],
            cmd: [0.0; P],
            force: [0.0; 3],
            current: [0.0; 2],
            estimate: None,
            body: None,
        }
    }
}

/// A recorded instant.
#[derive(Debug)]
pub struct Frame<'a, const P: usize> {
    /// Time (s).
    pub t: f64,
    /// Leader pose in `P` coordinates.
    pub leader_pos: [f64; P],
    /// Leader velocity.
    pub leader_vel: [f64; P],
    /// The current where the leader is (m/s, earth frame).
    pub leader_current: [f64; 2],
    /// Every follower.
    pub agents: &'a [AgentRecord<P>],
    /// `‖x‖₂ = ‖[η̃; ṽ]‖₂` over all followers and coordinates (law B's bound).
    pub norm_x: f64,
    /// Law S: `λ_min(M̂)` at the last evaluated sample.
    pub lambda_min: Option<f64>,
    /// Law C: the smallest slack `R − d` at the last sample (m).
    pub min_slack: Option<f64>,
    /// The closest two followers came at the control samples since the
    /// previous frame, this instant included (separation watched:
    /// [`crate::Safety`]). A plot of it hides no approach between frames.
    pub closest: Option<crate::safety::Closest>,
}

/// Receives recorded frames (the no-op `()` records nothing).
pub trait Observer<const P: usize> {
    /// Called at every recorded instant, including `t = 0` and the end.
    fn record(&mut self, frame: &Frame<'_, P>);
}

impl<const P: usize> Observer<P> for () {
    fn record(&mut self, _frame: &Frame<'_, P>) {}
}
