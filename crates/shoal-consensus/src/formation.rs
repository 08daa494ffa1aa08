//! Formation offsets `d_i` (paper eq. 14): follower `i` tracks `η_0 + d_i`.
//!
//! The laws run on shifted coordinates `ξ_i = η_i − d_i(t)`; each follower
//! broadcasts its `ξ_i`, so consensus on `ξ` puts it at `η_0 + d_i`.
//!
//! * **Earth-frame** offsets are constant: `ḋ = d̈ = 0`, nothing else needed.
//! * **Leader-frame** offsets rotate with the leader's heading:
//!   `d_i(t) = Rot(ψ_0) d_i^L`, `ḋ = r_0 J d`, `d̈ = ṙ_0 J d − r_0² d`
//!   (`J` = rotation by +90°). Every follower must then know the leader's
//!   heading, yaw rate and yaw acceleration (broadcast by the leader or
//!   known from the mission plan), and a second-order law needs the
//!   feed-forward `u_i ← u_i + d̈_i` (first order: `u_i ← u_i + ḋ_i`) so
//!   that `ξ̈_i` obeys the law exactly. Without it the offset's own motion
//!   acts as a disturbance of size `‖d̈‖`.
//!
//! For `P = 3` with a heading the heading coordinate has no offset; with a
//! depth ([`Third::Depth`]) each offset has a vertical part `d_z` (m,
//! positive down), the same in both frames (leader-frame offsets rotate
//! about the vertical only) and constant.

use crate::inbox::{wrap_angle, Third};
use crate::trajectory::LeaderState;

/// Follower `i`'s tracking error at pose `pos`: `η_i − η_0 − d_i` per
/// coordinate, a heading (`P = 3`, [`Third::Heading`]) wrapped to
/// `(−π, π]`. The one definition behind every error metric, recorded error
/// and theorem check (docs/theory.md §7), written in this order of
/// operations everywhere.
#[inline(always)]
pub fn tracking_error<const P: usize>(
    pos: &[f64; P],
    leader: &[f64; P],
    d: &[f64; P],
    third: Third,
) -> [f64; P] {
    let mut e: [f64; P] = std::array::from_fn(|c| pos[c] - leader[c] - d[c]);
    if P == 3 && third == Third::Heading {
        e[2] = wrap_angle(e[2]);
    }
    e
}

/// The size of a [`tracking_error`]'s position (m): `‖(e_x, e_y)‖`, or
/// `‖(e_x, e_y, e_z)‖` in 3-D ([`Third::Depth`]; a heading error is not a
/// distance and does not count). What the metrics, the settling band and
/// the divergence bound measure.
#[inline(always)]
pub fn position_error<const P: usize>(e: &[f64; P], third: Third) -> f64 {
    let planar = e[0].powi(2) + e[1].powi(2);
    if P == 3 && third == Third::Depth {
        (planar + e[2].powi(2)).sqrt()
    } else {
        planar.sqrt()
    }
}

/// Offsets of every follower, `[x, y, z]` (m; `z` used only by 3-D
/// missions, 0 otherwise).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Formation {
    /// All followers on the leader (`d_i = 0`).
    #[default]
    None,
    /// Constant earth-frame offsets (m).
    Earth(Vec<[f64; 3]>),
    /// Offsets in the leader's frame (x ahead, y to port, z down), rotating
    /// with ψ_0 about the vertical.
    LeaderFrame(Vec<[f64; 3]>),
}

/// An offset and its first two time derivatives (earth frame): the planar
/// part and the (constant) vertical one.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Offset {
    /// `d_i` (m).
    pub d: [f64; 2],
    /// `ḋ_i` (m/s).
    pub d_dot: [f64; 2],
    /// `d̈_i` (m/s²).
    pub d_ddot: [f64; 2],
    /// The vertical offset `d_z` (m, positive down).
    pub dz: f64,
}

impl Offset {
    /// The offset in a `P`-coordinate state, with its first two
    /// derivatives: the planar part, and for `P = 3` the vertical offset
    /// when the third coordinate is depth (none for a heading).
    #[inline(always)]
    pub fn coords<const P: usize>(&self, third: Third) -> ([f64; P], [f64; P], [f64; P]) {
        let pad =
            |v: [f64; 2]| -> [f64; P] { std::array::from_fn(|k| if k < 2 { v[k] } else { 0.0 }) };
        let mut d = pad(self.d);
        if P == 3 && third == Third::Depth {
            d[2] = self.dz;
        }
        (d, pad(self.d_dot), pad(self.d_ddot))
    }
}

/// The frame formation offsets are given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OffsetFrame {
    /// Earth frame: constant offsets.
    Earth,
    /// The leader's frame (x ahead, y to port): offsets rotate with ψ_0.
    Leader,
}

impl Formation {
    /// Planar offsets given in `frame`.
    pub fn new(frame: OffsetFrame, offsets: Vec<[f64; 2]>) -> Self {
        Self::new_3d(
            frame,
            offsets.into_iter().map(|[x, y]| [x, y, 0.0]).collect(),
        )
    }

    /// Offsets `[x, y, z]` given in `frame`.
    pub fn new_3d(frame: OffsetFrame, offsets: Vec<[f64; 3]>) -> Self {
        match frame {
            OffsetFrame::Earth => Formation::Earth(offsets),
            OffsetFrame::Leader => Formation::LeaderFrame(offsets),
        }
    }

    /// The formation the followers start in: each follower's initial
    /// position `[x, y, z]` relative to the leader's (`leader` at `t = 0`),
    /// expressed in `frame` (rotated by `−ψ_0` for the leader frame; `z`
    /// relative to the leader's depth, 0 for planar missions).
    pub fn from_initial(frame: OffsetFrame, positions: &[[f64; 3]], leader: &LeaderState) -> Self {
        let l0 = leader.pos;
        let (sn, cs) = leader.heading().sin_cos();
        let offsets = positions
            .iter()
            .map(|p| {
                let d = [p[0] - l0[0], p[1] - l0[1]];
                let dz = p[2] - leader.depth[0];
                match frame {
                    OffsetFrame::Leader => [cs * d[0] + sn * d[1], -sn * d[0] + cs * d[1], dz],
                    OffsetFrame::Earth => [d[0], d[1], dz],
                }
            })
            .collect();
        Self::new_3d(frame, offsets)
    }

    /// Number of offsets (0 for [`Formation::None`]).
    pub fn len(&self) -> usize {
        match self {
            Formation::None => 0,
            Formation::Earth(v) | Formation::LeaderFrame(v) => v.len(),
        }
    }

    /// Whether there are no offsets.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Follower `i`'s offset given the leader's state.
    #[inline]
    pub fn offset(&self, i: usize, leader: &LeaderState) -> Offset {
        self.at(leader).offset(i)
    }

    /// The formation at one leader state: what every follower's offset
    /// shares (the leader frame's rotation and rates) computed once, for
    /// loops over the fleet. `at(l).offset(i)` is exactly `offset(i, l)`.
    #[inline]
    pub fn at(&self, leader: &LeaderState) -> FormationAt<'_> {
        FormationAt(match self {
            Formation::None => At::None,
            Formation::Earth(v) => At::Earth(v),
            Formation::LeaderFrame(v) => {
                let (s, c) = leader.heading().sin_cos();
                At::LeaderFrame {
                    v,
                    s,
                    c,
                    r: leader.yaw_rate(),
                    rd: leader.yaw_accel(),
                }
            }
        })
    }
}

/// A [`Formation`] evaluated at one leader state ([`Formation::at`]).
#[derive(Debug, Clone, Copy)]
pub struct FormationAt<'a>(At<'a>);

#[derive(Debug, Clone, Copy)]
enum At<'a> {
    None,
    Earth(&'a [[f64; 3]]),
    /// Offsets in the leader frame; `(s, c) = (sin ψ_0, cos ψ_0)`, `r` and
    /// `rd` the leader's yaw rate (rad/s) and acceleration (rad/s²).
    LeaderFrame {
        v: &'a [[f64; 3]],
        s: f64,
        c: f64,
        r: f64,
        rd: f64,
    },
}

impl FormationAt<'_> {
    /// Whether the offsets move (leader frame): `ḋ ≠ 0` in general.
    #[inline]
    pub fn rotates(&self) -> bool {
        matches!(self.0, At::LeaderFrame { .. })
    }

    /// Follower `i`'s offset.
    #[inline(always)]
    pub fn offset(&self, i: usize) -> Offset {
        match self.0 {
            At::None => Offset::default(),
            At::Earth(v) => Offset {
                d: [v[i][0], v[i][1]],
                dz: v[i][2],
                ..Offset::default()
            },
            At::LeaderFrame { v, s, c, r, rd } => {
                let l = v[i];
                let d = [c * l[0] - s * l[1], s * l[0] + c * l[1]];
                let jd = [-d[1], d[0]];
                Offset {
                    d,
                    d_dot: [r * jd[0], r * jd[1]],
                    d_ddot: [rd * jd[0] - r * r * d[0], rd * jd[1] - r * r * d[1]],
                    dz: l[2],
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{Circle, Trajectory};

    #[test]
    fn leader_frame_offset_derivatives_match_finite_differences() {
        let traj = Circle {
            center: [0.0, 0.0],
            radius: 50.0,
            speed: 2.0,
            phase: 0.3,
        };
        let f = Formation::LeaderFrame(vec![[-10.0, 5.0, 2.0]]);
        let h = 1e-4;
        for t in [0.0, 3.0, 17.0] {
            let o = f.offset(0, &traj.state(t));
            let op = f.offset(0, &traj.state(t + h));
            let om = f.offset(0, &traj.state(t - h));
            for k in 0..2 {
                assert!(((op.d[k] - om.d[k]) / (2.0 * h) - o.d_dot[k]).abs() < 1e-6);
                assert!(((op.d_dot[k] - om.d_dot[k]) / (2.0 * h) - o.d_ddot[k]).abs() < 1e-6);
            }
            // Rigid: the offset keeps its length.
            assert!(((o.d[0].powi(2) + o.d[1].powi(2)).sqrt() - 125f64.sqrt()).abs() < 1e-12);
        }
        assert_eq!(f.offset(0, &traj.state(3.0)).dz, 2.0);
        let e = Formation::Earth(vec![[1.0, 2.0, -3.0]]).offset(0, &traj.state(1.0));
        assert_eq!((e.d, e.dz), ([1.0, 2.0], -3.0));
        assert_eq!(e.d_ddot, [0.0, 0.0]);
    }
}
