//! Virtual-leader trajectories (docs/theory.md §3) with analytic position, velocity,
//! acceleration and jerk; heading `ψ_0 = atan2(ẏ_0, ẋ_0)`, yaw rate
//! `r_0 = (ẋÿ − ẏẍ)/(ẋ² + ẏ²)` and yaw acceleration `ṙ_0` derived from them.
//!
//! Kinds: [`ConstantVelocity`]; the paper's sinusoid family [`Sinusoid`]
//! (`x_0 = x_s + c_x t`, `y_0 = y_s + c_y t + A sin(2πt/T)`; eqs. 43–44 are
//! `c_y = 1`, eqs. 45–46 `c_y = 0`, both `A = 200 m`, `T = 72 s`);
//! [`Circle`]; and [`WaypointPath`] — straight legs joined by circular arcs
//! of a set turn radius (a lawn-mower survey with [`lawnmower`]), flown at a
//! speed that varies smoothly between set values (the paper: 1.5–2.2 m/s),
//! so the acceleration is bounded.
//!
//! A depth profile joins any of them through [`crate::AtDepth`] (3-D
//! missions, `x, y, z`).
//!
//! Bounds `φ_v = sup‖η̇_0‖_∞`, `φ_a = sup‖η̈_0‖_∞` over a horizon come from
//! [`Trajectory::bounds`]: analytic for the sinusoid, sampled every 5 ms
//! otherwise (exact for constant-velocity and circles, whose bounds are
//! constant). With `heading = true` the yaw rate and yaw acceleration join
//! the sup (the `p = 3` case).

use crate::inbox::Third;

/// The leader's state at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LeaderState {
    /// Position (m).
    pub pos: [f64; 2],
    /// Velocity (m/s).
    pub vel: [f64; 2],
    /// Acceleration (m/s²).
    pub acc: [f64; 2],
    /// Jerk (m/s³).
    pub jerk: [f64; 2],
    /// Depth `z` (m, positive down), its rate `ż` (m/s) and acceleration
    /// `z̈` (m/s²): zero for planar trajectories, set by [`crate::AtDepth`].
    pub depth: [f64; 3],
}

impl LeaderState {
    /// `ψ_0 = atan2(ẏ, ẋ)` (0 when stationary).
    pub fn heading(&self) -> f64 {
        self.vel[1].atan2(self.vel[0])
    }

    /// `r_0 = (ẋÿ − ẏẍ)/(ẋ² + ẏ²)` (0 when stationary).
    pub fn yaw_rate(&self) -> f64 {
        let [vx, vy] = self.vel;
        let v2 = vx * vx + vy * vy;
        if v2 <= f64::MIN_POSITIVE {
            return 0.0;
        }
        (vx * self.acc[1] - vy * self.acc[0]) / v2
    }

    /// `ṙ_0`, differentiating `r_0` with the jerk.
    pub fn yaw_accel(&self) -> f64 {
        let [vx, vy] = self.vel;
        let [ax, ay] = self.acc;
        let [jx, jy] = self.jerk;
        let v2 = vx * vx + vy * vy;
        if v2 <= f64::MIN_POSITIVE {
            return 0.0;
        }
        let num = vx * ay - vy * ax;
        let num_dot = vx * jy - vy * jx;
        let v2_dot = 2.0 * (vx * ax + vy * ay);
        (num_dot * v2 - num * v2_dot) / (v2 * v2)
    }

    /// Position, velocity and acceleration in `P` coordinates: `(x, y)` for
    /// `P = 2`; for `P = 3`, `(x, y, ψ)` or `(x, y, z)` as `third` says.
    pub fn coords<const P: usize>(&self, third: Third) -> ([f64; P], [f64; P], [f64; P]) {
        assert!(P == 2 || P == 3, "P must be 2 or 3");
        let mut p = [0.0; P];
        let mut v = [0.0; P];
        let mut a = [0.0; P];
        p[..2].copy_from_slice(&self.pos);
        v[..2].copy_from_slice(&self.vel);
        a[..2].copy_from_slice(&self.acc);
        if P == 3 {
            match third {
                Third::Heading => {
                    p[2] = self.heading();
                    v[2] = self.yaw_rate();
                    a[2] = self.yaw_accel();
                }
                Third::Depth => [p[2], v[2], a[2]] = self.depth,
            }
        }
        (p, v, a)
    }
}

/// `φ_v` and `φ_a` over a horizon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// `sup‖η̇_0‖_∞` (m/s, or rad/s for the heading).
    pub phi_v: f64,
    /// `sup‖η̈_0‖_∞` (m/s², or rad/s²).
    pub phi_a: f64,
}

/// A virtual-leader trajectory (one required method).
pub trait Trajectory: Send + Sync + std::fmt::Debug {
    /// The state at time `t` (s).
    fn state(&self, t: f64) -> LeaderState;

    /// `φ_v`, `φ_a` over `[t0, t1]`, by sampling every 5 ms (at most 10⁶
    /// samples). With `heading`, the yaw rate and acceleration count too.
    fn bounds(&self, t0: f64, t1: f64, heading: bool) -> Bounds {
        sampled_bounds(self, t0, t1, heading)
    }

    /// When the first leg of a path made of legs ends (s): where the
    /// transient of a formation that starts off its points is over, and
    /// from which it is expected to hold (the runner's `settle_after`).
    /// `None` for a path without legs (the default).
    fn first_leg_end(&self) -> Option<f64> {
        None
    }
}

fn sampled_bounds<T: Trajectory + ?Sized>(traj: &T, t0: f64, t1: f64, heading: bool) -> Bounds {
    let span = (t1 - t0).max(0.0);
    let k = ((span / 0.005).ceil() as usize).clamp(1, 1_000_000);
    let mut b = Bounds {
        phi_v: 0.0,
        phi_a: 0.0,
    };
    for s in 0..=k {
        let st = traj.state(t0 + span * s as f64 / k as f64);
        // The depth's rates count always (zero for planar trajectories).
        let mut v = st.vel[0].abs().max(st.vel[1].abs()).max(st.depth[1].abs());
        let mut a = st.acc[0].abs().max(st.acc[1].abs()).max(st.depth[2].abs());
        if heading {
            v = v.max(st.yaw_rate().abs());
            a = a.max(st.yaw_accel().abs());
        }
        b.phi_v = b.phi_v.max(v);
        b.phi_a = b.phi_a.max(a);
    }
    b
}

/// Why a trajectory cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    /// Fewer than two waypoints, or two equal consecutive ones.
    #[error("waypoint path: {0}")]
    Waypoints(String),
    /// The speed profile is not strictly positive.
    #[error("speed profile: nominal {nominal} m/s must exceed the amplitude {amplitude} m/s and the period must be > 0")]
    Speed {
        /// Nominal speed.
        nominal: f64,
        /// Amplitude.
        amplitude: f64,
    },
    /// A parameter is NaN or infinite.
    #[error("trajectory parameter `{0}` is not finite")]
    NotFinite(&'static str),
    /// A depth profile's times are inconsistent.
    #[error("depth profile: {0}")]
    Depth(String),
}

/// `η_0 = p_0 + v t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantVelocity {
    /// Position at t = 0 (m).
    pub start: [f64; 2],
    /// Velocity (m/s).
    pub vel: [f64; 2],
}

impl Trajectory for ConstantVelocity {
    fn state(&self, t: f64) -> LeaderState {
        LeaderState {
            pos: [
                self.start[0] + self.vel[0] * t,
                self.start[1] + self.vel[1] * t,
            ],
            vel: self.vel,
            ..LeaderState::default()
        }
    }
}

/// `x_0 = x_s + c_x t`, `y_0 = y_s + c_y t + A sin(2πt/T)` (eqs. 43–46).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sinusoid {
    /// `(x_s, y_s)` (m).
    pub start: [f64; 2],
    /// `(c_x, c_y)` (m/s).
    pub drift: [f64; 2],
    /// `A` (m).
    pub amplitude: f64,
    /// `T` (s).
    pub period: f64,
}

impl Sinusoid {
    /// Eqs. 43–44: `x_0 = t`, `y_0 = t + 200 sin(2πt/72)`.
    pub fn paper_43_44() -> Self {
        Self {
            start: [0.0, 0.0],
            drift: [1.0, 1.0],
            amplitude: 200.0,
            period: 72.0,
        }
    }

    /// Eqs. 45–46: `x_0 = t`, `y_0 = 200 sin(2πt/72)`.
    pub fn paper_45_46() -> Self {
        Self {
            drift: [1.0, 0.0],
            ..Self::paper_43_44()
        }
    }

    fn omega(&self) -> f64 {
        std::f64::consts::TAU / self.period
    }
}

/// `sup |c + a·f(ωt)|` over `[t0, t1]` for `f = cos` (`phase = 0`) or
/// `f = sin` (`phase = π/2`, as `sin x = cos(x − π/2)`): endpoints and
/// interior extrema of the cosine.
fn sup_abs_cos(c: f64, a: f64, omega: f64, phase: f64, t0: f64, t1: f64) -> f64 {
    let f = |t: f64| (c + a * (omega * t - phase).cos()).abs();
    let mut best = f(t0).max(f(t1));
    // Extrema where ωt − phase = kπ.
    let k0 = ((omega * t0 - phase) / std::f64::consts::PI).ceil() as i64;
    let k1 = ((omega * t1 - phase) / std::f64::consts::PI).floor() as i64;
    if k1 >= k0 {
        // Both signs of cos appear if there are two or more extrema.
        let first = f((k0 as f64 * std::f64::consts::PI + phase) / omega);
        best = best.max(first);
        if k1 > k0 {
            best = best.max(f(((k0 + 1) as f64 * std::f64::consts::PI + phase) / omega));
        }
    }
    best
}

impl Trajectory for Sinusoid {
    fn state(&self, t: f64) -> LeaderState {
        let w = self.omega();
        let (s, c) = (w * t).sin_cos();
        let a = self.amplitude;
        LeaderState {
            pos: [
                self.start[0] + self.drift[0] * t,
                self.start[1] + self.drift[1] * t + a * s,
            ],
            vel: [self.drift[0], self.drift[1] + a * w * c],
            acc: [0.0, -a * w * w * s],
            jerk: [0.0, -a * w * w * w * c],
            ..LeaderState::default()
        }
    }

    /// Analytic for the planar case; sampled when the heading counts.
    fn bounds(&self, t0: f64, t1: f64, heading: bool) -> Bounds {
        if heading {
            return sampled_bounds(self, t0, t1, true);
        }
        let w = self.omega();
        let a = self.amplitude;
        let half_pi = std::f64::consts::FRAC_PI_2;
        Bounds {
            phi_v: self.drift[0]
                .abs()
                .max(sup_abs_cos(self.drift[1], a * w, w, 0.0, t0, t1)),
            phi_a: sup_abs_cos(0.0, a * w * w, w, half_pi, t0, t1),
        }
    }
}

/// A circle of radius `ρ` about `center`, flown anticlockwise at `speed`
/// (negative: clockwise), starting at polar angle `phase`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// Centre (m).
    pub center: [f64; 2],
    /// Radius (m).
    pub radius: f64,
    /// Speed along the circle (m/s; sign sets the sense).
    pub speed: f64,
    /// Polar angle at t = 0 (rad).
    pub phase: f64,
}

impl Trajectory for Circle {
    fn state(&self, t: f64) -> LeaderState {
        let w = self.speed / self.radius;
        let th = self.phase + w * t;
        let (s, c) = th.sin_cos();
        let r = self.radius;
        LeaderState {
            pos: [self.center[0] + r * c, self.center[1] + r * s],
            vel: [-r * w * s, r * w * c],
            acc: [-r * w * w * c, -r * w * w * s],
            jerk: [r * w * w * w * s, -r * w * w * w * c],
            ..LeaderState::default()
        }
    }
}

/// Speed along a path: `v(t) = v_n + v_a sin(2πt/T_v)` (m/s), `v_n > |v_a|`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedProfile {
    /// Nominal speed `v_n` (m/s).
    pub nominal: f64,
    /// Amplitude `v_a` (m/s).
    pub amplitude: f64,
    /// Period `T_v` (s).
    pub period: f64,
}

impl SpeedProfile {
    /// Varies between `lo` and `hi` with period `period`.
    pub fn between(lo: f64, hi: f64, period: f64) -> Self {
        Self {
            nominal: 0.5 * (lo + hi),
            amplitude: 0.5 * (hi - lo),
            period,
        }
    }

    /// `(s, ṡ, s̈, s⃛)` at time `t`.
    fn arc(&self, t: f64) -> [f64; 4] {
        let w = std::f64::consts::TAU / self.period;
        let (sn, cs) = (w * t).sin_cos();
        let a = self.amplitude;
        [
            self.nominal * t + a / w * (1.0 - cs),
            self.nominal + a * sn,
            a * w * cs,
            -a * w * w * sn,
        ]
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Piece {
    Line {
        p0: [f64; 2],
        dir: [f64; 2],
    },
    Arc {
        center: [f64; 2],
        radius: f64,
        phi0: f64,
        sense: f64,
    },
}

/// Straight legs between waypoints joined by circular arcs of radius `ρ`,
/// flown at a [`SpeedProfile`]. Before the start and past the last
/// waypoint the leader continues along the first/last leg's line.
#[derive(Debug, Clone, PartialEq)]
pub struct WaypointPath {
    pieces: Vec<(f64, Piece)>,
    speed: SpeedProfile,
}

/// Waypoints of a lawn-mower survey: `legs` parallel legs of `length` m
/// along +x, `spacing` m apart along +y, starting at `origin`.
pub fn lawnmower(origin: [f64; 2], length: f64, spacing: f64, legs: usize) -> Vec<[f64; 2]> {
    let mut w = Vec::with_capacity(2 * legs);
    for k in 0..legs {
        let y = origin[1] + spacing * k as f64;
        let (a, b) = if k % 2 == 0 {
            (0.0, length)
        } else {
            (length, 0.0)
        };
        w.push([origin[0] + a, y]);
        w.push([origin[0] + b, y]);
    }
    w
}

impl WaypointPath {
    /// Builds the path. Errors: fewer than two waypoints, repeated
    /// waypoints, a reversal (180° turn at one waypoint), a turn radius too
    /// large for the legs, a speed profile that is not positive.
    pub fn new(
        waypoints: &[[f64; 2]],
        turn_radius: f64,
        speed: SpeedProfile,
    ) -> Result<Self, TrajectoryError> {
        for (name, v) in [
            ("turn_radius", turn_radius),
            ("nominal speed", speed.nominal),
            ("speed amplitude", speed.amplitude),
            ("speed period", speed.period),
        ] {
            if !v.is_finite() {
                return Err(TrajectoryError::NotFinite(name));
            }
        }
        if speed.nominal <= speed.amplitude.abs() || speed.period <= 0.0 {
            return Err(TrajectoryError::Speed {
                nominal: speed.nominal,
                amplitude: speed.amplitude,
            });
        }
        if waypoints.len() < 2 {
            return Err(TrajectoryError::Waypoints(
                "need at least two waypoints".into(),
            ));
        }
        if !(turn_radius > 0.0) {
            return Err(TrajectoryError::Waypoints("turn radius must be > 0".into()));
        }
        let mut dirs = Vec::new();
        let mut lens = Vec::new();
        for (k, w) in waypoints.windows(2).enumerate() {
            let d = [w[1][0] - w[0][0], w[1][1] - w[0][1]];
            let l = (d[0] * d[0] + d[1] * d[1]).sqrt();
            if !(l > 1e-9) {
                return Err(TrajectoryError::Waypoints(format!(
                    "waypoints {k} and {} coincide",
                    k + 1
                )));
            }
            dirs.push([d[0] / l, d[1] / l]);
            lens.push(l);
        }
        // Tangent length of the fillet at each interior waypoint.
        let mut tan = vec![0.0; waypoints.len()];
        let mut turn = vec![(0.0, 0.0); waypoints.len()];
        for k in 1..waypoints.len() - 1 {
            let (a, b) = (dirs[k - 1], dirs[k]);
            let cross = a[0] * b[1] - a[1] * b[0];
            let dot = (a[0] * b[0] + a[1] * b[1]).clamp(-1.0, 1.0);
            let theta = dot.acos();
            if theta > std::f64::consts::PI - 1e-6 {
                return Err(TrajectoryError::Waypoints(format!(
                    "waypoint {k} reverses the path (180 degree turn)"
                )));
            }
            if theta > 1e-9 {
                tan[k] = turn_radius * (theta / 2.0).tan();
                turn[k] = (theta, cross.signum());
            }
        }
        for k in 0..lens.len() {
            if tan[k] + tan[k + 1] > lens[k] * (1.0 + 1e-9) {
                return Err(TrajectoryError::Waypoints(format!(
                    "turn radius {turn_radius} m is too large for leg {k} ({:.3} m)",
                    lens[k]
                )));
            }
        }
        let mut pieces = Vec::new();
        let mut s = 0.0;
        for k in 0..lens.len() {
            let d = dirs[k];
            let p = waypoints[k];
            let p0 = [p[0] + tan[k] * d[0], p[1] + tan[k] * d[1]];
            pieces.push((s, Piece::Line { p0, dir: d }));
            s += lens[k] - tan[k] - tan[k + 1];
            let (theta, sense) = turn[k + 1];
            if k + 1 < lens.len() && theta > 0.0 {
                let q = waypoints[k + 1];
                let start = [q[0] - tan[k + 1] * d[0], q[1] - tan[k + 1] * d[1]];
                let normal = [-d[1] * sense, d[0] * sense];
                let center = [
                    start[0] + turn_radius * normal[0],
                    start[1] + turn_radius * normal[1],
                ];
                let phi0 = (start[1] - center[1]).atan2(start[0] - center[0]);
                pieces.push((
                    s,
                    Piece::Arc {
                        center,
                        radius: turn_radius,
                        phi0,
                        sense,
                    },
                ));
                s += turn_radius * theta;
            }
        }
        Ok(Self { pieces, speed })
    }

    /// Point, unit tangent and signed curvature at arc length `s`.
    fn geometry(&self, s: f64) -> ([f64; 2], [f64; 2], f64) {
        let idx = match self.pieces.binary_search_by(|(s0, _)| s0.total_cmp(&s)) {
            Ok(k) => k,
            Err(0) => 0,
            Err(k) => k - 1,
        };
        let (s0, piece) = self.pieces[idx];
        let ds = s - s0;
        match piece {
            Piece::Line { p0, dir } => ([p0[0] + ds * dir[0], p0[1] + ds * dir[1]], dir, 0.0),
            Piece::Arc {
                center,
                radius,
                phi0,
                sense,
            } => {
                let phi = phi0 + sense * ds / radius;
                let (sn, cs) = phi.sin_cos();
                (
                    [center[0] + radius * cs, center[1] + radius * sn],
                    [-sense * sn, sense * cs],
                    sense / radius,
                )
            }
        }
    }

    /// The speed profile.
    pub fn speed(&self) -> SpeedProfile {
        self.speed
    }

    /// When the leader reaches arc length `s` (s): `s(t)` is strictly
    /// increasing (the speed stays above zero), so bisection between the
    /// times at the profile's top and bottom speeds finds it to 1e-9 s.
    pub fn time_at(&self, s: f64) -> f64 {
        let v = self.speed;
        let (mut lo, mut hi) = (
            s / (v.nominal + v.amplitude.abs()),
            s / (v.nominal - v.amplitude.abs()),
        );
        while hi - lo > 1e-9 * hi.max(1.0) {
            let mid = 0.5 * (lo + hi);
            if v.arc(mid)[0] < s {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

impl Trajectory for WaypointPath {
    /// The time the leader leaves the first straight leg: the start of the
    /// first turn, or of the second leg where the path does not turn there
    /// (`None` for a single leg).
    fn first_leg_end(&self) -> Option<f64> {
        self.pieces.get(1).map(|(s, _)| self.time_at(*s))
    }

    fn state(&self, t: f64) -> LeaderState {
        let [s, sd, sdd, sddd] = self.speed.arc(t);
        let (p, tg, k) = self.geometry(s);
        let nrm = [-tg[1], tg[0]];
        let a_n = sd * sd * k;
        let j_t = sddd - sd * sd * sd * k * k;
        let j_n = 3.0 * sd * sdd * k;
        LeaderState {
            pos: p,
            vel: [sd * tg[0], sd * tg[1]],
            acc: [sdd * tg[0] + a_n * nrm[0], sdd * tg[1] + a_n * nrm[1]],
            jerk: [j_t * tg[0] + j_n * nrm[0], j_t * tg[1] + j_n * nrm[1]],
            ..LeaderState::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_leg_ends_where_the_first_turn_starts() {
        // remus/survey's lawn-mower: a 600 m leg, 90° turns of radius 150 m
        // (tangent length 150 m) at 1.5 m/s: the turn starts at 450 m, 300 s.
        let w = lawnmower([0.0, 0.0], 600.0, 300.0, 4);
        let p = WaypointPath::new(&w, 150.0, SpeedProfile::between(1.5, 1.5, 100.0)).unwrap();
        let t = p.first_leg_end().unwrap();
        assert!((t - 300.0).abs() < 1e-6, "{t}");
        // Before it the leader flies straight, after it it turns.
        assert_eq!(p.state(t - 1.0).acc, [0.0, 0.0]);
        assert!(p.state(t + 1.0).acc[1].abs() > 1e-3);
        // With a varying speed the time is where the arc length is 450 m.
        let v = SpeedProfile::between(1.5, 2.2, 100.0);
        let q = WaypointPath::new(&w, 150.0, v).unwrap();
        let t = q.first_leg_end().unwrap();
        assert!((v.arc(t)[0] - 450.0).abs() < 1e-6, "{}", v.arc(t)[0]);
        // One leg has no end before the path's; other paths have no legs.
        let one = WaypointPath::new(&w[..2], 150.0, v).unwrap();
        assert_eq!(one.first_leg_end(), None);
        assert_eq!(Sinusoid::paper_45_46().first_leg_end(), None);
    }

    fn check_derivatives(traj: &dyn Trajectory, ts: &[f64]) {
        let h = 1e-4;
        for &t in ts {
            let (a, p, m) = (traj.state(t), traj.state(t + h), traj.state(t - h));
            for k in 0..2 {
                let v = (p.pos[k] - m.pos[k]) / (2.0 * h);
                let ac = (p.vel[k] - m.vel[k]) / (2.0 * h);
                let j = (p.acc[k] - m.acc[k]) / (2.0 * h);
                let scale = 1.0 + a.vel[k].abs();
                assert!(
                    (v - a.vel[k]).abs() < 1e-6 * scale,
                    "vel t={t} k={k}: {v} vs {}",
                    a.vel[k]
                );
                assert!(
                    (ac - a.acc[k]).abs() < 1e-5 * (1.0 + a.acc[k].abs()),
                    "acc t={t}: {ac} vs {}",
                    a.acc[k]
                );
                assert!(
                    (j - a.jerk[k]).abs() < 1e-4 * (1.0 + a.jerk[k].abs()),
                    "jerk t={t}: {j} vs {}",
                    a.jerk[k]
                );
            }
            let r = (p.heading() - m.heading()) / (2.0 * h);
            assert!((r - a.yaw_rate()).abs() < 1e-6, "yaw rate t={t}");
            let rd = (p.yaw_rate() - m.yaw_rate()) / (2.0 * h);
            assert!(
                (rd - a.yaw_accel()).abs() < 1e-5,
                "yaw accel t={t}: {rd} vs {}",
                a.yaw_accel()
            );
        }
    }

    #[test]
    fn analytic_derivatives_match_central_differences() {
        let ts = [0.3, 7.0, 18.1, 40.0, 71.0, 150.2];
        check_derivatives(&Sinusoid::paper_43_44(), &ts);
        check_derivatives(&Sinusoid::paper_45_46(), &ts);
        check_derivatives(
            &ConstantVelocity {
                start: [1.0, 2.0],
                vel: [1.8, -0.3],
            },
            &ts,
        );
        check_derivatives(
            &Circle {
                center: [5.0, -5.0],
                radius: 40.0,
                speed: -1.8,
                phase: 1.0,
            },
            &ts,
        );
        let wp = lawnmower([0.0, 0.0], 300.0, 60.0, 4);
        let path = WaypointPath::new(&wp, 25.0, SpeedProfile::between(1.5, 2.2, 120.0)).unwrap();
        // Avoid the instants where a line meets an arc (curvature jumps).
        check_derivatives(&path, &[10.0, 100.0, 150.0, 163.0, 300.0, 420.0, 700.0]);
    }

    #[test]
    fn paper_sinusoid_bounds() {
        let w = std::f64::consts::TAU / 72.0;
        let b = Sinusoid::paper_45_46().bounds(0.0, 300.0, false);
        assert!((b.phi_a - 200.0 * w * w).abs() < 1e-12, "{}", b.phi_a);
        assert!((b.phi_v - 200.0 * w).abs() < 1e-12);
        let b = Sinusoid::paper_43_44().bounds(0.0, 300.0, false);
        assert!((b.phi_v - (1.0 + 200.0 * w)).abs() < 1e-12);
        // Short horizon: only the start of the first quarter-period.
        let b = Sinusoid::paper_45_46().bounds(0.0, 1.0, false);
        assert!((b.phi_a - 200.0 * w * w * (w * 1.0).sin()).abs() < 1e-12);
        // The sampled fallback agrees with the analytic bound.
        let s = sampled_bounds(&Sinusoid::paper_45_46(), 0.0, 300.0, false);
        assert!((s.phi_a - 200.0 * w * w).abs() < 1e-6);
    }

    #[test]
    fn waypoint_path_is_continuous_with_bounded_acceleration() {
        let wp = lawnmower([0.0, 0.0], 300.0, 60.0, 3);
        let sp = SpeedProfile::between(1.5, 2.2, 120.0);
        let path = WaypointPath::new(&wp, 30.0, sp).unwrap();
        let mut prev = path.state(0.0);
        let mut vmin = f64::INFINITY;
        let mut vmax: f64 = 0.0;
        for k in 1..20000 {
            let s = path.state(k as f64 * 0.05);
            let jump = ((s.pos[0] - prev.pos[0]).powi(2) + (s.pos[1] - prev.pos[1]).powi(2)).sqrt();
            assert!(jump < 2.3 * 0.05, "position jump {jump} at step {k}");
            let v = (s.vel[0].powi(2) + s.vel[1].powi(2)).sqrt();
            vmin = vmin.min(v);
            vmax = vmax.max(v);
            prev = s;
        }
        assert!(
            (vmin - 1.5).abs() < 1e-3 && (vmax - 2.2).abs() < 1e-3,
            "{vmin} {vmax}"
        );
        let b = path.bounds(0.0, 1000.0, false);
        let a_bound = 2.2f64.powi(2) / 30.0 + 0.35 * std::f64::consts::TAU / 120.0;
        assert!(b.phi_a <= a_bound * (1.0 + 1e-9), "{} > {a_bound}", b.phi_a);
        assert!(b.phi_v <= 2.2 + 1e-12);
        // Starts at the first waypoint heading +x.
        assert_eq!(path.state(0.0).pos, [0.0, 0.0]);
    }

    #[test]
    fn waypoint_errors() {
        let sp = SpeedProfile::between(1.5, 2.2, 120.0);
        assert!(WaypointPath::new(&[[0.0, 0.0]], 10.0, sp).is_err());
        assert!(WaypointPath::new(&[[0.0, 0.0], [0.0, 0.0]], 10.0, sp).is_err());
        assert!(WaypointPath::new(&[[0.0, 0.0], [10.0, 0.0], [0.0, 0.0]], 1.0, sp).is_err());
        assert!(WaypointPath::new(&lawnmower([0.0, 0.0], 100.0, 20.0, 3), 15.0, sp).is_err());
        assert!(WaypointPath::new(
            &[[0.0, 0.0], [10.0, 0.0]],
            1.0,
            SpeedProfile::between(-1.0, 1.0, 10.0)
        )
        .is_err());
    }
}
