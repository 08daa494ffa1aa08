//! The REMUS 100's RK4 step with its commands held, for one vehicle or a
//! group ([`Remus100::rk4_group`]): the four stages of
//! [`rk4`](crate::rk4()), each in the current where, when and at the depth
//! the stage puts the vehicle, each stage's attitude carried from the
//! step's start by angle addition ([`Attitude::advanced`]) instead of libm.
//! A group of [`GROUP`] integrates in SIMD lanes, each vehicle bit-identical
//! to its own step.

use super::{Attitude, Remus100};
use crate::current::Water;
use crate::lanes::{pack, unpack, Lanes};
use crate::{rk4, GROUP};

impl Remus100 {
    /// One RK4 step of `dt` from the 15 states `x` (attitude trig `a`, that
    /// of `x[3..6]`) with the commands `u = [δ_r,c, δ_s,c, n_c]` held.
    /// Equal to a textbook RK4 over [`Remus100::derivative`] in `water` up
    /// to the rounding of the carried trig (tested).
    #[inline]
    pub fn rk4_at(
        &self,
        x: &[f64; 15],
        u: &[f64; 3],
        a: &Attitude,
        dt: f64,
        water: Water<'_>,
    ) -> [f64; 15] {
        // The common path takes every stage's trig from the Taylor series
        // and checks afterwards that the increments were in its range; a
        // step that turned too far is redone with libm (out of line).
        match self.rk4_lanes(x, u, a, dt, water, |a, d| a.advanced_small(d)) {
            (next, true) => next,
            _ => self.rk4_large_turn(x, u, a, dt, water),
        }
    }

    /// [`Remus100::rk4_at`] for `G` vehicles: in SIMD lanes when `G` is
    /// [`GROUP`], one at a time otherwise; the same results either way.
    #[inline]
    pub fn rk4_group<const G: usize>(
        &self,
        x: [&[f64; 15]; G],
        u: [&[f64; 3]; G],
        a: [&Attitude; G],
        dt: f64,
        water: Water<'_>,
    ) -> [[f64; 15]; G] {
        if G != GROUP {
            return std::array::from_fn(|k| self.rk4_at(x[k], u[k], a[k], dt, water));
        }
        let xs = pack(std::array::from_fn(|k| x[k]));
        let us = pack(std::array::from_fn(|k| u[k]));
        let a0 = Attitude::pack(std::array::from_fn(|k| a[k]));
        match self.rk4_lanes(&xs, &us, &a0, dt, water, |a, d| a.advanced_small(d)) {
            (next, true) => {
                let next = unpack(&next);
                std::array::from_fn(|k| next[k])
            }
            // A stage turned some vehicle beyond the Taylor range: each one
            // on its own (as `rk4_at` would).
            _ => std::array::from_fn(|k| self.rk4_large_turn(x[k], u[k], a[k], dt, water)),
        }
    }

    /// RK4 of one vehicle per lane from `x` (attitude `a0`) with `u` held,
    /// each stage's attitude from the step's start by `advance`, with
    /// whether every increment was in `advance`'s range.
    #[inline(always)]
    fn rk4_lanes<L: Lanes>(
        &self,
        x: &[L; 15],
        u: &[L; 3],
        a0: &Attitude<L>,
        dt: f64,
        water: Water<'_>,
        advance: impl Fn(&Attitude<L>, [L; 3]) -> (Attitude<L>, bool),
    ) -> ([L; 15], bool) {
        let mut ok = true;
        let next = rk4::step(
            x,
            dt,
            #[inline(always)]
            |c, s, k| {
                let a = match k {
                    None => *a0,
                    Some(_) => {
                        let (a, in_range) = advance(a0, [s[3] - x[3], s[4] - x[4], s[5] - x[5]]);
                        ok &= in_range;
                        a
                    }
                };
                let current = water.at_depth_lanes(s[0], s[1], s[2], c);
                self.derivative_lanes(s, u, current, &a)
            },
        );
        (next, ok)
    }

    /// [`Remus100::rk4_at`] of one vehicle when a stage's attitude
    /// increment leaves the Taylor range (libm for that angle, as
    /// [`Attitude::advanced`] does).
    #[cold]
    #[inline(never)]
    fn rk4_large_turn(
        &self,
        x: &[f64; 15],
        u: &[f64; 3],
        a: &Attitude,
        dt: f64,
        water: Water<'_>,
    ) -> [f64; 15] {
        self.rk4_lanes(x, u, a, dt, water, |a, d| (a.advanced(d), true))
            .0
    }
}
