//! Guidance for an underactuated torpedo AUV (docs/theory.md §12,
//! "From a consensus command to fins and rpm"): between a consensus
//! command and the [`crate::autopilot`] loops.
//!
//! 1. The command becomes a **desired velocity over ground** `v_d` (earth
//!    frame, NED, m/s): a first-order law's command is one already; a
//!    second-order law's acceleration is integrated by a
//!    [`ReferenceModel`] that bounds the acceleration it passes (`a_max`)
//!    and the velocity it reaches (horizontal `u_max`, vertical `w_max`),
//!    so the autopilots are never asked for what the vehicle cannot do.
//! 2. [`Guidance::setpoints`] turns `v_d` into the autopilots'
//!    setpoints: speed `U_d = |v_d,xy|`, course `χ_d = atan2(v_y, v_x)` and
//!    a depth setpoint that moves at `w_d` (integrated each step).
//! 3. **Minimum speed.** Below `u_min` the fins lose authority. A vehicle
//!    asked for less holds `u_min` and lets its course take up the slack: it
//!    weaves about `χ_d` by `±acos(U_d/u_min)`, alternating every
//!    `weave_period`, so that its mean velocity along `χ_d` is `U_d` (the
//!    cross-track excursions average out; the formation's position feedback
//!    sees them as error). Asked for nothing (`U_d = 0`), it weaves by 90°.
//!
//! The course setpoint goes to the heading autopilot as a heading: in a
//! current the two differ by the crab angle, which the formation's
//! position feedback corrects (the guidance does not estimate it).

use crate::autopilot::ssa;

/// What the guidance may ask of the vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceLimits {
    /// Least speed through the water the fins control at (m/s).
    pub u_min: f64,
    /// Largest horizontal speed asked for (m/s).
    pub u_max: f64,
    /// Largest vertical speed asked for (m/s).
    pub w_max: f64,
    /// Largest acceleration the reference model passes (m/s²).
    pub a_max: f64,
    /// Half-period of the weave below `u_min` (s).
    pub weave_period: f64,
    /// Largest lead of the reference model's velocity over the vehicle's
    /// (m/s, each axis): its anti-windup.
    pub lead_max: f64,
    /// Largest lead of the depth setpoint over the vehicle's depth (m): the
    /// same anti-windup for the integrated vertical velocity.
    pub depth_lead: f64,
}

impl Default for GuidanceLimits {
    /// REMUS 100: 0.5 m/s for fin authority, 2.5 m/s at full rpm, 0.5 m/s
    /// vertically (about 12° of flight-path angle at 2.5 m/s), 0.1 m/s² (a
    /// tenth of g in surge is far beyond its thrust), 20 s weaves, a lead
    /// of 0.3 m/s (what the speed loop closes in a few seconds), a depth
    /// lead of 3 m (at 1.5 m/s the depth loop's 0.1 rad/m asks for the
    /// full 0.5 m/s vertical speed about 3 m off).
    fn default() -> Self {
        Self {
            u_min: 0.5,
            u_max: 2.5,
            w_max: 0.5,
            a_max: 0.1,
            weave_period: 20.0,
            lead_max: 0.3,
            depth_lead: 3.0,
        }
    }
}

impl GuidanceLimits {
    /// How fast (m/s², on one horizontal axis) the guidance can turn the
    /// vehicle's velocity over ground *against* a current it does not know,
    /// of `unknown` m/s along that axis: `(lead_max − unknown)⁺ / T`, with
    /// `T` the speed loop's [`crate::autopilot::SpeedLoop::TIME_CONSTANT`].
    ///
    /// Why: the reference model keeps its velocity within `lead_max` of the
    /// vehicle's velocity over ground (its anti-windup), and the autopilots
    /// fly that reference as a velocity through the water. The vehicle's
    /// velocity over ground is its velocity through the water plus the
    /// current, so each time constant the reference can move it by
    /// `lead_max − |c|` against the current (and `lead_max + |c|` with it).
    /// A formation whose turns ask more acceleration than this along an axis
    /// is carried downstream at the turns until the leader's path comes back
    /// towards it.
    ///
    /// Not guaranteed: a first-order picture of loops that are not first
    /// order, calibrated on `remus/survey-tidal-unknown` over the current's
    /// speed and direction (docs/theory.md §12: the threshold it predicts is
    /// within about 10 % of the measured one). Zero when the current takes
    /// the whole lead.
    pub fn authority_against(&self, unknown: f64) -> f64 {
        (self.lead_max - unknown.abs()).max(0.0) / crate::autopilot::SpeedLoop::TIME_CONSTANT
    }
}

/// Integrates a second-order law's acceleration command into a desired
/// velocity, bounded as [`GuidanceLimits`] says.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceModel {
    /// The desired velocity over ground `[v_x, v_y, v_z]` (m/s, NED).
    pub velocity: [f64; 3],
}

impl ReferenceModel {
    /// Starting from the vehicle's velocity.
    pub fn new(velocity: [f64; 3]) -> Self {
        Self { velocity }
    }

    /// One step `dt` under the acceleration command `a` (m/s²) for a
    /// vehicle moving at `actual` (m/s, over ground): the acceleration
    /// clipped to `a_max` in norm, the velocity kept within `lead_max` of
    /// the vehicle's on each axis (anti-windup: a reference that ran ahead
    /// of a vehicle that cannot follow would keep the vehicle saturated
    /// long after the command reversed; measured: a REMUS formation under
    /// law B circles instead of converging without it), the horizontal
    /// speed clipped to `u_max`, the vertical to `w_max`. Returns the
    /// desired velocity.
    #[inline]
    pub fn step(
        &mut self,
        a: [f64; 3],
        actual: [f64; 3],
        limits: &GuidanceLimits,
        dt: f64,
    ) -> [f64; 3] {
        let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        let k = if norm > limits.a_max {
            limits.a_max / norm
        } else {
            1.0
        };
        let mut v: [f64; 3] = std::array::from_fn(|i| {
            let lead = limits.lead_max;
            (self.velocity[i] + dt * k * a[i]).clamp(actual[i] - lead, actual[i] + lead)
        });
        clip_velocity(&mut v, limits);
        self.velocity = v;
        v
    }
}

/// `v` with its horizontal speed at most `u_max` (direction kept) and its
/// vertical speed at most `w_max`.
fn clip_velocity(v: &mut [f64; 3], limits: &GuidanceLimits) {
    let h = (v[0] * v[0] + v[1] * v[1]).sqrt();
    if h > limits.u_max {
        v[0] *= limits.u_max / h;
        v[1] *= limits.u_max / h;
    }
    v[2] = v[2].clamp(-limits.w_max, limits.w_max);
}

/// The autopilots' setpoints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoints {
    /// Surge speed (m/s), at least `u_min`.
    pub speed: f64,
    /// Heading setpoint: the desired course, or the weave about it (rad).
    pub heading: f64,
    /// Depth setpoint (m).
    pub depth: f64,
    /// The vertical velocity the setpoint moves at (m/s, positive down).
    pub climb: f64,
}

/// The guidance state carried between steps: the depth setpoint, the last
/// course (kept when the desired velocity vanishes) and the weave's clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Guidance {
    /// What it may ask.
    pub limits: GuidanceLimits,
    /// Depth setpoint (m).
    pub depth: f64,
    /// Last desired course (rad).
    pub course: f64,
    /// Time since the weave last changed side (s).
    pub weave_clock: f64,
    /// The weave's side (+1 starboard, −1 port).
    pub weave_side: f64,
}

impl Guidance {
    /// Guidance for a vehicle at depth `z` on course `course`.
    pub fn new(limits: GuidanceLimits, z: f64, course: f64) -> Self {
        Self {
            limits,
            depth: z,
            course,
            weave_clock: 0.0,
            weave_side: 1.0,
        }
    }

    /// The setpoints for desired velocity `v_d` over the next step `dt`,
    /// for a vehicle at depth `z` (the depth setpoint moves at `w_d` but
    /// stays within `depth_lead` of `z`).
    #[inline]
    pub fn setpoints(&mut self, v_d: [f64; 3], z: f64, dt: f64) -> Setpoints {
        let mut v = v_d;
        clip_velocity(&mut v, &self.limits);
        let u = (v[0] * v[0] + v[1] * v[1]).sqrt();
        if u > 0.0 {
            self.course = v[1].atan2(v[0]);
        }
        let lead = self.limits.depth_lead;
        self.depth = (self.depth + dt * v[2]).clamp(z - lead, z + lead);
        let l = &self.limits;
        let (speed, heading) = if u >= l.u_min {
            self.weave_clock = 0.0;
            (u, self.course)
        } else {
            self.weave_clock += dt;
            if self.weave_clock >= l.weave_period {
                self.weave_clock -= l.weave_period;
                self.weave_side = -self.weave_side;
            }
            let off = (u / l.u_min).clamp(0.0, 1.0).acos();
            (l.u_min, ssa(self.course + self.weave_side * off))
        };
        Setpoints {
            speed,
            heading,
            depth: self.depth,
            climb: v[2],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_authority_against_a_current_is_the_lead_it_leaves_per_speed_time_constant() {
        let g = GuidanceLimits::default();
        let t = crate::autopilot::SpeedLoop::TIME_CONSTANT;
        assert_eq!(g.authority_against(0.0), g.lead_max / t);
        assert!((g.authority_against(-0.26) - (0.3 - 0.26) / t).abs() < 1e-15);
        assert_eq!(g.authority_against(0.3), 0.0);
        assert_eq!(g.authority_against(1.0), 0.0);
    }

    #[test]
    fn the_reference_model_bounds_acceleration_and_speed() {
        let l = GuidanceLimits::default();
        let mut r = ReferenceModel::new([1.0, 0.0, 0.0]);
        // A huge forward-and-down command: 0.1 m/s² at most, 2.5 m/s and
        // 0.5 m/s at most.
        let l = GuidanceLimits {
            lead_max: f64::INFINITY,
            ..l
        };
        let v1 = r.step([10.0, 0.0, 10.0], [1.0, 0.0, 0.0], &l, 1.0);
        let dv = ((v1[0] - 1.0).powi(2) + v1[2].powi(2)).sqrt();
        assert!((dv - 0.1).abs() < 1e-12, "{v1:?}");
        for _ in 0..1000 {
            r.step([10.0, 0.0, 10.0], [1.0, 0.0, 0.0], &l, 1.0);
        }
        assert!((r.velocity[0] - 2.5).abs() < 1e-12 && (r.velocity[2] - 0.5).abs() < 1e-12);
        // A small command passes unchanged.
        let mut s = ReferenceModel::new([1.0, 0.5, 0.0]);
        assert_eq!(
            s.step([0.01, -0.02, 0.0], [1.0, 0.5, 0.0], &l, 0.5),
            [1.005, 0.49, 0.0]
        );
        // A vehicle that does not follow: the reference leads it by at most
        // lead_max, however long the command pushes.
        let l = GuidanceLimits::default();
        let mut w = ReferenceModel::new([1.0, 0.0, 0.0]);
        for _ in 0..1000 {
            w.step([0.1, 0.0, 0.0], [1.0, 0.0, 0.0], &l, 0.5);
        }
        assert_eq!(w.velocity, [1.0 + l.lead_max, 0.0, 0.0]);
    }

    #[test]
    fn a_velocity_becomes_speed_course_and_a_moving_depth_setpoint() {
        let mut g = Guidance::new(GuidanceLimits::default(), 20.0, 0.0);
        let s = g.setpoints([1.0, 1.0, 0.2], 20.0, 0.5);
        assert!((s.speed - 2f64.sqrt()).abs() < 1e-15);
        assert!((s.heading - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
        assert!((s.depth - 20.1).abs() < 1e-12);
        // Beyond the limits: clipped first.
        let t = g.setpoints([3.0, -4.0, 2.0], 20.0, 1.0);
        assert!((t.speed - 2.5).abs() < 1e-12 && (t.depth - 20.6).abs() < 1e-12);
    }

    #[test]
    fn below_the_minimum_speed_it_weaves_so_its_mean_along_track_speed_is_the_one_asked() {
        let l = GuidanceLimits::default();
        let mut g = Guidance::new(l, 20.0, 0.0);
        let dt = 0.1;
        let want = 0.2;
        let (mut along, mut across, mut steps) = (0.0, 0.0, 0);
        for _ in 0..(4.0 * l.weave_period / dt) as usize {
            let s = g.setpoints([want, 0.0, 0.0], 20.0, dt);
            assert_eq!(s.speed, l.u_min);
            along += s.speed * s.heading.cos();
            across += s.speed * s.heading.sin();
            steps += 1;
        }
        let (along, across) = (along / steps as f64, across / steps as f64);
        assert!((along - want).abs() < 1e-9, "{along}");
        assert!(across.abs() < 0.01, "{across}");
        // Asked for nothing: it keeps its last course and weaves by 90°.
        let s = g.setpoints([0.0, 0.0, 0.0], 20.0, dt);
        assert!((ssa(s.heading).abs() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn guidance_and_autopilots_fly_remus_at_a_commanded_velocity_over_ground() {
        // A desired velocity of 1.8 m/s towards 40° while descending at
        // 0.1 m/s for 100 s then level: after the transients the vehicle's
        // velocity over ground matches it to centimetres per second. With
        // the reference's waypoint-mission gains (the depth setpoint
        // filtered at 0.02 rad/s) and no pitch feed-forward.
        use crate::autopilot::{
            DepthAutopilot, DepthGains, HeadingAutopilot, HeadingGains, SpeedLoop,
        };
        use crate::remus::{euler_kinematics, Remus100, Remus100Params};
        let limits = GuidanceLimits {
            // That depth loop lags the 0.1 m/s glide by several metres:
            // the anti-windup lead must not cut the descent short.
            depth_lead: 10.0,
            ..GuidanceLimits::default()
        };
        let m = Remus100::new(Remus100Params::default()).unwrap();
        let dt = 0.05;
        let mut x = [0.0; 15];
        x[2] = 20.0;
        x[6] = 1.5;
        x[14] = 900.0;
        let mut g = Guidance::new(limits, 20.0, 0.0);
        let mut heading = HeadingAutopilot::new(HeadingGains::default(), 0.0);
        let mut depth = DepthAutopilot::new(DepthGains::default(), 20.0);
        let mut speed = SpeedLoop::new(2.55, 1525.0);
        let dir = 40f64.to_radians();
        for k in 0..(400.0 / dt) as usize {
            let w = if (k as f64) * dt < 100.0 { 0.1 } else { 0.0 };
            let s = g.setpoints([1.8 * dir.cos(), 1.8 * dir.sin(), w], x[2], dt);
            let u = [
                heading.step(x[5], x[11], s.heading, dt),
                depth.step(x[2], x[4], x[8], x[10], s.depth, dt),
                speed.step(x[6], s.speed, dt),
            ];
            x = crate::plain_rk4(&m, x, u, dt, [0.0, 0.0]);
        }
        let nu = nalgebra::SVector::<f64, 6>::from_column_slice(&x[6..12]);
        let v = euler_kinematics(x[3], x[4], x[5], &nu);
        assert!(
            (v[0] - 1.8 * dir.cos()).abs() < 0.03 && (v[1] - 1.8 * dir.sin()).abs() < 0.03,
            "{v:?}"
        );
        assert!(v[2].abs() < 0.01, "{v:?}");
        assert!((x[2] - 30.0).abs() < 0.5, "depth {}", x[2]);
    }
}
