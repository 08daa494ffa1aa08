//! A leader's depth profile (docs/theory.md §12, "3-D"): the vertical
//! coordinate `z` (m, positive down, NED) of a 3-D mission, joined to any
//! planar [`Trajectory`] by [`AtDepth`].
//!
//! Kinds ([`DepthProfile`]):
//! * `Constant { z }` — a survey at one depth (the 3-D lawn-mower is a
//!   [`crate::trajectory::WaypointPath`] at constant depth);
//! * `Ramp { start, z0, rate, until }` — `z = z0 + rate·(t − start)` from
//!   `start` to `until`, held before and after (a glide: `ż` jumps at the
//!   ends, so `z̈` is unbounded there and reported as 0; use `Change` where
//!   a second-order law's `φ_a` matters);
//! * `Change { start, z0, z1, duration }` — a depth-change manoeuvre along
//!   the minimum-jerk quintic `z0 + (z1 − z0)·(10s³ − 15s⁴ + 6s⁵)`,
//!   `s = (t − start)/duration ∈ [0, 1]`: `ż` and `z̈` continuous, peak
//!   rate `1.875·|z1 − z0|/duration` at mid-manoeuvre, peak acceleration
//!   `5.77·|z1 − z0|/duration²` (at `s = 1/2 ∓ √3/6`).
//!
//! The profile enters `φ_v` and `φ_a` ([`Trajectory::bounds`], which
//! counts the depth's rates in the sup norm) and so every bound the
//! theorems use; the leader's heading is the planar one (a pitching
//! leader's frame is not modelled: leader-frame offsets rotate about the
//! vertical only).

use crate::trajectory::{LeaderState, Trajectory, TrajectoryError};

/// How the leader's depth varies with time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DepthProfile {
    /// Constant depth `z` (m).
    Constant {
        /// Depth (m, positive down).
        z: f64,
    },
    /// A constant-rate glide from `z0` at `start` until `until` (s).
    Ramp {
        /// When the glide begins (s).
        start: f64,
        /// Depth before it (m).
        z0: f64,
        /// Vertical rate (m/s, positive descending).
        rate: f64,
        /// When it ends (s).
        until: f64,
    },
    /// A minimum-jerk change from `z0` to `z1` over `duration` from `start`.
    Change {
        /// When the change begins (s).
        start: f64,
        /// Depth before it (m).
        z0: f64,
        /// Depth after it (m).
        z1: f64,
        /// How long it takes (s).
        duration: f64,
    },
}

impl DepthProfile {
    /// Checks that every parameter is finite and every duration positive.
    pub fn validate(&self) -> Result<(), TrajectoryError> {
        let values: &[(&'static str, f64)] = match *self {
            DepthProfile::Constant { z } => &[("depth.z", z)],
            DepthProfile::Ramp {
                start,
                z0,
                rate,
                until,
            } => &[
                ("depth.start", start),
                ("depth.z0", z0),
                ("depth.rate", rate),
                ("depth.until", until),
            ],
            DepthProfile::Change {
                start,
                z0,
                z1,
                duration,
            } => &[
                ("depth.start", start),
                ("depth.z0", z0),
                ("depth.z1", z1),
                ("depth.duration", duration),
            ],
        };
        if let Some(&(name, _)) = values.iter().find(|(_, v)| !v.is_finite()) {
            return Err(TrajectoryError::NotFinite(name));
        }
        match *self {
            DepthProfile::Ramp { start, until, .. } if until < start => {
                Err(TrajectoryError::Depth(format!(
                    "the ramp ends (until = {until} s) before it starts (start = {start} s)"
                )))
            }
            DepthProfile::Change { duration, .. } if duration <= 0.0 => {
                Err(TrajectoryError::Depth(format!(
                    "the change's duration must be > 0 s, not {duration}"
                )))
            }
            _ => Ok(()),
        }
    }

    /// `[z, ż, z̈]` at `t` (m, m/s, m/s²).
    pub fn at(&self, t: f64) -> [f64; 3] {
        match *self {
            DepthProfile::Constant { z } => [z, 0.0, 0.0],
            DepthProfile::Ramp {
                start,
                z0,
                rate,
                until,
            } => {
                if t <= start {
                    [z0, 0.0, 0.0]
                } else if t >= until {
                    [z0 + rate * (until - start), 0.0, 0.0]
                } else {
                    [z0 + rate * (t - start), rate, 0.0]
                }
            }
            DepthProfile::Change {
                start,
                z0,
                z1,
                duration,
            } => {
                let dz = z1 - z0;
                if t <= start {
                    return [z0, 0.0, 0.0];
                }
                if t >= start + duration {
                    return [z1, 0.0, 0.0];
                }
                let s = (t - start) / duration;
                let (s2, s3) = (s * s, s * s * s);
                [
                    z0 + dz * (10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2),
                    dz * (30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2) / duration,
                    dz * (60.0 * s - 180.0 * s2 + 120.0 * s3) / (duration * duration),
                ]
            }
        }
    }
}

/// A planar trajectory flown at a depth profile: `x, y` (and the heading)
/// from `plan`, `z` from `profile`.
#[derive(Debug)]
pub struct AtDepth {
    /// The planar path.
    pub plan: Box<dyn Trajectory>,
    /// Its depth.
    pub profile: DepthProfile,
}

impl Trajectory for AtDepth {
    fn state(&self, t: f64) -> LeaderState {
        LeaderState {
            depth: self.profile.at(t),
            ..self.plan.state(t)
        }
    }

    fn first_leg_end(&self) -> Option<f64> {
        self.plan.first_leg_end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::ConstantVelocity;

    fn central(p: &DepthProfile, t: f64, k: usize) -> f64 {
        let h = 1e-5;
        (p.at(t + h)[k] - p.at(t - h)[k]) / (2.0 * h)
    }

    #[test]
    fn the_depth_change_is_smooth_and_peaks_where_the_quintic_says() {
        let p = DepthProfile::Change {
            start: 100.0,
            z0: 20.0,
            z1: 30.0,
            duration: 60.0,
        };
        p.validate().unwrap();
        assert_eq!(p.at(50.0), [20.0, 0.0, 0.0]);
        assert_eq!(p.at(200.0), [30.0, 0.0, 0.0]);
        for t in [101.0, 117.3, 130.0, 151.0, 159.5] {
            assert!((central(&p, t, 0) - p.at(t)[1]).abs() < 1e-7, "rate at {t}");
            assert!(
                (central(&p, t, 1) - p.at(t)[2]).abs() < 1e-7,
                "accel at {t}"
            );
        }
        // Peak rate 1.875·10/60 at mid-manoeuvre; continuous at both ends.
        assert!((p.at(130.0)[1] - 1.875 * 10.0 / 60.0).abs() < 1e-12);
        assert!(p.at(100.0 + 1e-9)[1].abs() < 1e-9 && p.at(160.0 - 1e-9)[2].abs() < 1e-6);
        let b = AtDepth {
            plan: Box::new(ConstantVelocity {
                start: [0.0, 0.0],
                vel: [0.5, 0.0],
            }),
            profile: p,
        }
        .bounds(0.0, 300.0, false);
        // φ_a: the quintic's 10√3/3 · Δz/T² (above the planar 0).
        let want_a = 10.0 * 3f64.sqrt() / 3.0 * 10.0 / 3600.0;
        assert!((b.phi_a - want_a).abs() < 1e-5, "{b:?} vs {want_a}");
        assert!((b.phi_v - 0.5).abs() < 1e-12, "{b:?}");
    }

    #[test]
    fn a_ramp_glides_at_its_rate_between_its_ends() {
        let p = DepthProfile::Ramp {
            start: 10.0,
            z0: 5.0,
            rate: 0.2,
            until: 60.0,
        };
        assert_eq!(p.at(0.0), [5.0, 0.0, 0.0]);
        assert_eq!(p.at(35.0), [10.0, 0.2, 0.0]);
        assert_eq!(p.at(100.0), [15.0, 0.0, 0.0]);
        assert!(DepthProfile::Ramp {
            start: 10.0,
            z0: 0.0,
            rate: 1.0,
            until: 5.0
        }
        .validate()
        .is_err());
        assert!(DepthProfile::Change {
            start: 0.0,
            z0: 0.0,
            z1: 1.0,
            duration: 0.0
        }
        .validate()
        .is_err());
        assert!(DepthProfile::Constant { z: f64::NAN }.validate().is_err());
    }
}
