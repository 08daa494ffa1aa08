//! The point masses in 3-D (`x, y, z`, NED, z positive down; docs/theory.md
//! §12 "3-D"): the same [`PointMass1`] and [`PointMass2`] driven by
//! three-coordinate commands, the analysis unchanged per coordinate.
//!
//! The current is horizontal and felt as in the plane (the single
//! integrator's velocity is the command plus the current where, when and
//! at the depth it is; the double integrator, a thrust-controlled body with
//! its own velocity feedback, does not feel it: docs/theory.md §4); the
//! vertical coordinate has none.

use super::{norm, Actuation, Plant, PointMass1, PointMass2};
use shoal_consensus::{Order, Third};
use shoal_hydro::control::velocity_loop;
use shoal_hydro::{rk4, Water};

use crate::SimError;

/// `[x, y, z, ẋ, ẏ, ż]` from a pose and a velocity.
#[inline]
fn state6(pos: [f64; 3], vel: [f64; 3]) -> [f64; 6] {
    [pos[0], pos[1], pos[2], vel[0], vel[1], vel[2]]
}

/// The pose and velocity of `[x, y, z, ẋ, ẏ, ż]`.
#[inline]
fn pose6(s: &[f64; 6]) -> ([f64; 3], [f64; 3]) {
    ([s[0], s[1], s[2]], [s[3], s[4], s[5]])
}

impl Plant<3> for PointMass1 {
    /// `[x, y, z, ẋ, ẏ, ż]`: the velocity applied over the last step.
    type State = [f64; 6];
    const THIRD: Third = Third::Depth;
    fn accepts(&self, order: Order) -> Result<(), SimError> {
        <Self as Plant<2>>::accepts(self, order)
    }
    fn state_at(&self, pos: [f64; 3], vel: [f64; 3]) -> [f64; 6] {
        state6(pos, vel)
    }
    #[inline]
    fn pose(&self, s: &[f64; 6]) -> ([f64; 3], [f64; 3]) {
        pose6(s)
    }
    #[inline]
    fn step(
        &self,
        s: &[f64; 6],
        cmd: &[f64; 3],
        _first: bool,
        dt: f64,
        water: Water<'_>,
    ) -> ([f64; 6], Actuation) {
        // RK4 on `η̇ = u + V_c(x, y, z, t)` (u held).
        let x: [f64; 3] = [s[0], s[1], s[2]];
        let p = rk4(
            &x,
            dt,
            #[inline(always)]
            |o, q, _| {
                let c = water.at_depth(q[0], q[1], q[2], o);
                [cmd[0] + c[0], cmd[1] + c[1], cmd[2]]
            },
        );
        let vel = match water.constant() {
            Some(c) => [cmd[0] + c[0], cmd[1] + c[1], cmd[2]],
            None => std::array::from_fn(|k| (p[k] - x[k]) / dt),
        };
        (
            state6(p, vel),
            Actuation {
                effort: norm(cmd),
                ..Actuation::default()
            },
        )
    }
}

impl Plant<3> for PointMass2 {
    /// `[x, y, z, ẋ, ẏ, ż]`.
    type State = [f64; 6];
    const THIRD: Third = Third::Depth;
    fn state_at(&self, pos: [f64; 3], vel: [f64; 3]) -> [f64; 6] {
        state6(pos, vel)
    }
    #[inline]
    fn pose(&self, s: &[f64; 6]) -> ([f64; 3], [f64; 3]) {
        pose6(s)
    }
    #[inline]
    fn step(
        &self,
        s: &[f64; 6],
        cmd: &[f64; 3],
        first: bool,
        dt: f64,
        _water: Water<'_>,
    ) -> ([f64; 6], Actuation) {
        let (p, v) = ([s[0], s[1], s[2]], [s[3], s[4], s[5]]);
        let (p, v, effort): ([f64; 3], [f64; 3], f64) = if first {
            // The velocity loop's exact solution (as in the plane).
            let k = self.k_v;
            let a0 = velocity_loop(k, *cmd, v);
            let decayed = -(-k * dt).exp_m1();
            let gain = if k > 0.0 { decayed / k } else { dt };
            let keep = 1.0 - decayed;
            let dv: [f64; 3] = std::array::from_fn(|c| v[c] - cmd[c]);
            (
                std::array::from_fn(|c| p[c] + cmd[c] * dt + dv[c] * gain),
                std::array::from_fn(|c| cmd[c] + dv[c] * keep),
                norm(&a0) * gain / dt,
            )
        } else {
            // RK4 with the acceleration held is exact: its closed form.
            let h2 = 0.5 * dt * dt;
            (
                std::array::from_fn(|c| p[c] + v[c] * dt + cmd[c] * h2),
                std::array::from_fn(|c| v[c] + cmd[c] * dt),
                norm(cmd),
            )
        };
        (
            state6(p, v),
            Actuation {
                effort,
                ..Actuation::default()
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn in_3d_the_planar_coordinates_step_exactly_as_in_the_plane() {
        let pm = PointMass2 { k_v: 1.5 };
        let s2 = [1.0, -2.0, 0.3, 0.4];
        let s3 = [1.0, -2.0, 25.0, 0.3, 0.4, -0.1];
        for first in [true, false] {
            let (n2, a2) = Plant::<2>::step(&pm, &s2, &[0.5, -0.2], first, 0.05, Water::STILL);
            let (n3, _) = Plant::<3>::step(&pm, &s3, &[0.5, -0.2, 0.1], first, 0.05, Water::STILL);
            assert_eq!([n3[0], n3[1], n3[3], n3[4]], n2, "first order: {first}");
            assert!(a2.effort > 0.0);
        }
        // Depth: ż → 0.1 under the velocity loop, z̈ = 0.1 exactly otherwise.
        let (n, _) = Plant::<3>::step(&pm, &s3, &[0.0, 0.0, 0.1], false, 0.1, Water::STILL);
        assert!(
            (n[5] - (-0.1 + 0.01)).abs() < 1e-15 && (n[2] - (25.0 - 0.01 + 0.0005)).abs() < 1e-12
        );
        let pm1 = PointMass1;
        let w = Water::uniform([0.2, 0.0]);
        let (n, _) = Plant::<3>::step(&pm1, &[0.0; 6], &[1.0, 0.0, -0.5], true, 0.1, w);
        assert!(
            (n[0] - 0.12).abs() < 1e-15 && (n[2] + 0.05).abs() < 1e-15,
            "{n:?}"
        );
        assert_eq!(n[3..], [1.2, 0.0, -0.5]);
    }
}
