//! Actuator feasibility of a formation for vessels (docs/theory.md §10): the forces
//! needed to fly it with no error at all.
//!
//! Each follower's reference is `η_d(t) = [η_0(t) + d_i(t); ψ_0(t)]` (the
//! leader's path plus its offset, offsets rotating with the leader frame
//! when the formation says so, the leader's heading `ψ_0 = atan2(ẏ₀, ẋ₀)`).
//! Relative to the water (the current `v_c` at the reference's position
//! and time, earth frame) its body
//! velocity is `ν = [Rᵀ(ψ)(η̇_p − v_c); r₀]` and, differentiating,
//! `ν̇ = [Rᵀ(ψ)η̈_p + r₀ (dRᵀ/dψ)(η̇_p − v_c); ṙ₀]`, all from the leader's
//! analytic derivatives and the offsets' (no numerical differences). The
//! feed-forward force is `τ_ff = M ν̇ − f(ν)` with `f(ν) = −C(ν)ν − D(ν)ν`
//! of the vessel's own model (shoal-hydro).
//!
//! If `max_t |τ_ff|` exceeds a thrust limit on some axis, no feedback can
//! make the follower track; below it, `1 − max|τ_ff|/τ_max` is the share
//! of the limit left for feedback.
//!
//! Not guaranteed: the reference is sampled (every [`SAMPLE_DT`] s at most,
//! and at most [`MAX_EVALUATIONS`] follower-samples in all, spread evenly
//! over time), so a peak narrower than the spacing can be missed; the
//! waypoint leader's corners are where peaks sit and the spacing is far
//! below a turn's duration.

use nalgebra::Vector3;
use shoal_consensus::{Formation, Trajectory};
use shoal_hydro::{ActuatorLimits, Hydrodynamics};

/// Finest spacing of the reference samples (s).
pub const SAMPLE_DT: f64 = 0.05;

/// Most follower-samples evaluated (a swarm's reference is sampled more
/// coarsely in time, never beyond this budget).
pub const MAX_EVALUATIONS: usize = 4_000_000;

/// The largest feed-forward force on one axis and where it occurs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisPeak {
    /// `max_t |τ_ff|` on this axis (N or N·m).
    pub tau: f64,
    /// The follower (0-based).
    pub follower: usize,
    /// The time (s).
    pub t: f64,
}

/// Feed-forward peaks per axis (surge, sway, yaw) against the limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Feasibility {
    /// Per axis `[τ_u, τ_v, τ_r]`.
    pub peaks: [AxisPeak; 3],
    /// The unknown part of the current, `max_t ‖v_c − v̂_c‖` along the
    /// references (m/s; 0 when an on-board estimator tracks it).
    pub unknown_current: f64,
    /// The largest current speed along the references (m/s).
    pub current_speed: f64,
    /// The leader's largest speed over ground (m/s).
    pub leader_speed: f64,
    /// The largest planar disturbance acceleration the unknown part causes
    /// along the references (m/s², an estimate: `‖M⁻¹(f(ν) − f(ν̂))‖` with
    /// `ν` relative to the water and `ν̂` relative to the controller's
    /// estimate of it), 0 when the current is known.
    pub current_disturbance: f64,
    /// The largest yaw disturbance acceleration the unknown part causes
    /// along the references (rad/s², the same estimate's third row: the
    /// Munk moment and cross-flow drag the controller does not pay), 0
    /// when the current is known.
    pub current_disturbance_yaw: f64,
    /// Per axis, `max_t (|τ_ff| + β A_k(ψ))`: the feed-forward plus the
    /// most thrust a sign term of amplitude β on each earth-frame
    /// coordinate `x, y, ψ` takes in body axes at the reference's heading,
    /// `A_k = (|M_ku| + |M_kv|)(|cos ψ| + |sin ψ|) + |M_kr|` (0 for β = 0).
    pub with_sign: [AxisPeak; 3],
    /// The limits `τ_max` per axis.
    pub limits: [f64; 3],
    /// Time spacing used (s).
    pub spacing: f64,
}

/// Names of the axes, as reports print them.
pub const AXES: [&str; 3] = ["surge", "sway", "yaw"];

impl Feasibility {
    /// The axes (indices) whose feed-forward exceeds the limit.
    pub fn exceeded(&self) -> Vec<usize> {
        (0..3)
            .filter(|&k| !(self.peaks[k].tau <= self.limits[k]))
            .collect()
    }

    /// The axes (indices) where the feed-forward plus the sign term's
    /// amplitude ([`Feasibility::with_sign`]) exceed the limit: there the
    /// sign term cannot deliver its amplitude.
    pub fn sign_saturates(&self) -> Vec<usize> {
        (0..3)
            .filter(|&k| !(self.with_sign[k].tau <= self.limits[k]))
            .collect()
    }

    /// `1 − max|τ_ff|/τ_max` per axis (negative when exceeded).
    pub fn margins(&self) -> [f64; 3] {
        std::array::from_fn(|k| 1.0 - self.peaks[k].tau / self.limits[k])
    }
}

/// What a vessel's controller takes the current to be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Assumed {
    /// A fixed value (m/s, earth frame; zero when unknown).
    Fixed([f64; 2]),
    /// What an on-board estimator measures where the vessel is: the current
    /// itself once its filter has settled (the lag it leaves on a varying
    /// current is not counted here).
    Tracked,
}

/// Where the vessels fly: the current at the fleet's depth and what the
/// controllers assume of it.
#[derive(Debug, Clone, Copy)]
pub struct Water<'a> {
    /// The current.
    pub current: &'a shoal_hydro::Current,
    /// The fleet's depth (m).
    pub depth: f64,
    /// What the controllers assume.
    pub assumed: Assumed,
}

/// The feed-forward peaks of `n` followers flying `formation` behind
/// `leader` over `[0, duration]` in `water`, alone and with a sign term
/// of amplitude `beta` (the law's β; 0 when it has none).
#[allow(clippy::too_many_arguments)]
pub fn feedforward_peaks<H: Hydrodynamics>(
    model: &H,
    limits: &ActuatorLimits,
    leader: &dyn Trajectory,
    formation: &Formation,
    n: usize,
    duration: f64,
    water: Water<'_>,
    beta: f64,
) -> Feasibility {
    use shoal_hydro::CurrentField;
    let mass = model.mass();
    let mass_inv = mass.try_inverse().unwrap_or_else(nalgebra::Matrix3::zeros);
    let mut unknown_current: f64 = 0.0;
    let mut current_speed: f64 = 0.0;
    let mut leader_speed: f64 = 0.0;
    let mut current_disturbance: f64 = 0.0;
    let mut current_disturbance_yaw: f64 = 0.0;
    let budget_steps = (MAX_EVALUATIONS / n.max(1)).max(2);
    let steps = ((duration / SAMPLE_DT).ceil() as usize).clamp(1, budget_steps);
    let spacing = duration / steps as f64;
    let mut peaks = [AxisPeak {
        tau: 0.0,
        follower: 0,
        t: 0.0,
    }; 3];
    let mut with_sign = peaks;
    // `|M_ku| + |M_kv|` and `|M_kr|` per axis, for the sign term's thrust.
    let planar_row: [f64; 3] = std::array::from_fn(|k| mass[(k, 0)].abs() + mass[(k, 1)].abs());
    let yaw_col: [f64; 3] = std::array::from_fn(|k| mass[(k, 2)].abs());
    for k in 0..=steps {
        let t = spacing * k as f64;
        let l = leader.state(t);
        let (psi, r, r_dot) = (l.heading(), l.yaw_rate(), l.yaw_accel());
        let (s, c) = psi.sin_cos();
        let at = formation.at(&l);
        leader_speed = leader_speed.max(l.vel[0].hypot(l.vel[1]));
        for i in 0..n {
            let o = at.offset(i);
            let (px, py) = (l.pos[0] + o.d[0], l.pos[1] + o.d[1]);
            let current = water.current.velocity(px, py, water.depth, t);
            let unknown = match water.assumed {
                Assumed::Fixed(e) => [current[0] - e[0], current[1] - e[1]],
                Assumed::Tracked => [0.0, 0.0],
            };
            let unknown_speed = unknown[0].hypot(unknown[1]);
            unknown_current = unknown_current.max(unknown_speed);
            current_speed = current_speed.max(current[0].hypot(current[1]));
            let w = [
                l.vel[0] + o.d_dot[0] - current[0],
                l.vel[1] + o.d_dot[1] - current[1],
            ];
            let a = [l.acc[0] + o.d_ddot[0], l.acc[1] + o.d_ddot[1]];
            let nu = Vector3::new(c * w[0] + s * w[1], -s * w[0] + c * w[1], r);
            let nu_dot = Vector3::new(
                c * a[0] + s * a[1] + r * (-s * w[0] + c * w[1]),
                -s * a[0] + c * a[1] + r * (-c * w[0] - s * w[1]),
                r_dot,
            );
            let f_true = model.forces(&nu);
            let tau = mass * nu_dot - f_true;
            if unknown_speed > 0.0 {
                // The controller's relative velocity: off by Rᵀ(v_c − v̂_c).
                let nu_hat = Vector3::new(
                    nu[0] + c * unknown[0] + s * unknown[1],
                    nu[1] - s * unknown[0] + c * unknown[1],
                    r,
                );
                let acc = mass_inv * (f_true - model.forces(&nu_hat));
                let finite = |v: f64| if v.is_finite() { v } else { f64::INFINITY };
                current_disturbance = current_disturbance.max(finite(acc[0].hypot(acc[1])));
                current_disturbance_yaw = current_disturbance_yaw.max(finite(acc[2].abs()));
            }
            let spread = c.abs() + s.abs();
            for ax in 0..3 {
                // A non-finite force counts as exceeding every limit.
                let v = if tau[ax].is_finite() {
                    tau[ax].abs()
                } else {
                    f64::INFINITY
                };
                let at = |tau| AxisPeak {
                    tau,
                    follower: i,
                    t,
                };
                if v > peaks[ax].tau {
                    peaks[ax] = at(v);
                }
                let w = v + beta * (planar_row[ax] * spread + yaw_col[ax]);
                if w > with_sign[ax].tau {
                    with_sign[ax] = at(w);
                }
            }
        }
    }
    Feasibility {
        peaks,
        unknown_current,
        current_speed,
        leader_speed,
        current_disturbance,
        current_disturbance_yaw,
        with_sign,
        limits: limits.tau_max(),
        spacing,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shoal_consensus::trajectory::ConstantVelocity;

    #[test]
    fn a_straight_line_needs_the_drag_at_its_speed_in_surge_only() {
        let model = shoal_hydro::InfanteParams::default();
        let limits = shoal_hydro::InfanteParams::default_limits();
        let leader = ConstantVelocity {
            start: [0.0, 0.0],
            vel: [1.5, 0.0],
        };
        let column = Formation::new(shoal_consensus::OffsetFrame::Earth, vec![[0.0, 5.0]; 3]);
        let none = shoal_hydro::Current::still();
        let still = Water {
            current: &none,
            depth: 0.0,
            assumed: Assumed::Fixed([0.0; 2]),
        };
        let f = feedforward_peaks(&model, &limits, &leader, &column, 3, 10.0, still, 0.0);
        assert_eq!((f.unknown_current, f.current_disturbance), (0.0, 0.0));
        let drag = -model.forces(&Vector3::new(1.5, 0.0, 0.0));
        assert!((f.peaks[0].tau - drag[0].abs()).abs() < 1e-9, "{f:?}");
        assert!(f.peaks[1].tau < 1e-9 && f.peaks[2].tau < 1e-9, "{f:?}");
        // A head current of 0.5 m/s: the drag at 2 m/s through the water.
        let against = shoal_hydro::Current::constant([-0.5, 0.0]);
        let head = Water {
            current: &against,
            depth: 0.0,
            assumed: Assumed::Fixed([0.0; 2]),
        };
        let f = feedforward_peaks(&model, &limits, &leader, &column, 3, 10.0, head, 0.0);
        let drag = -model.forces(&Vector3::new(2.0, 0.0, 0.0));
        assert!((f.peaks[0].tau - drag[0].abs()).abs() < 1e-9, "{f:?}");
        assert!(f.exceeded().is_empty() == (drag[0].abs() <= 800.0));
        // Unknown to the controller: the drag difference over the mass.
        let d15 = model.forces(&Vector3::new(1.5, 0.0, 0.0));
        let d20 = model.forces(&Vector3::new(2.0, 0.0, 0.0));
        let want = ((d20[0] - d15[0]) / model.mass()[(0, 0)]).abs();
        assert!(
            (f.current_disturbance - want).abs() < 1e-9 * want,
            "{f:?} vs {want}"
        );
        assert!((f.unknown_current - 0.5).abs() < 1e-15);
        assert!((f.current_speed - 0.5).abs() < 1e-15);
        // Tracked on board: nothing unknown, the same forces.
        let tracked = Water {
            assumed: Assumed::Tracked,
            ..head
        };
        let g = feedforward_peaks(&model, &limits, &leader, &column, 3, 10.0, tracked, 0.0);
        assert_eq!((g.unknown_current, g.current_disturbance), (0.0, 0.0));
        assert_eq!(g.peaks, f.peaks);
    }
}
