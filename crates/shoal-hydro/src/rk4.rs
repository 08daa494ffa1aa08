//! The classical fourth-order Runge–Kutta step, written once for every
//! model (point masses, vessels, REMUS 100) and every lane width.
//!
//! From `x` over `dt`, with the stage function `f(c, s, k)` giving the
//! derivative at the stage state `s = x + c·k` (`c` seconds into the step,
//! `k` the previous stage's derivative; `None` at the first stage, where
//! `s = x`):
//!
//! ```text
//! k₁ = f(0, x),  k₂ = f(dt/2, x + dt/2·k₁),  k₃ = f(dt/2, x + dt/2·k₂),
//! k₄ = f(dt, x + dt·k₃),  x(dt) = x + dt/6·(k₁ + 2k₂ + 2k₃ + k₄)
//! ```
//!
//! The stage function sees `c` and `k` so that it can evaluate what the
//! stage needs beyond the state: the current where and when the stage puts
//! the vehicle, a heading's trig advanced by `c·k_ψ`, a controller
//! re-evaluated at the stage. What the input does over the step (held, or
//! recomputed per stage) is the stage function's business.
//!
//! The operations and their order are fixed here (`x + c·k` per stage,
//! then `((k₁ + 2k₂) + 2k₃) + k₄` summed left to right and scaled by
//! `dt/6`), so every integrator in shoal computes the same bits for the
//! same derivatives, one vehicle or several in SIMD lanes.
//!
//! Not guaranteed: error control (the step is fixed; `dt` is the caller's
//! choice, see docs/theory.md §4).

use crate::lanes::Lanes;

/// One RK4 step of length `dt` from `x`; `f(c, s, k)` is the derivative at
/// stage state `s = x + c·k` (module docs).
#[inline(always)]
pub fn rk4<const N: usize>(
    x: &[f64; N],
    dt: f64,
    f: impl FnMut(f64, &[f64; N], Option<&[f64; N]>) -> [f64; N],
) -> [f64; N] {
    step(x, dt, f)
}

/// [`rk4`] for one vehicle per lane (the same operations in each).
#[inline(always)]
pub(crate) fn step<L: Lanes, const N: usize>(
    x: &[L; N],
    dt: f64,
    mut f: impl FnMut(f64, &[L; N], Option<&[L; N]>) -> [L; N],
) -> [L; N] {
    let stage = |c: f64, k: &[L; N]| -> [L; N] {
        let c = L::splat(c);
        std::array::from_fn(|i| x[i] + c * k[i])
    };
    let (half, full) = (0.5 * dt, dt);
    let k1 = f(0.0, x, None);
    let k2 = f(half, &stage(half, &k1), Some(&k1));
    let k3 = f(half, &stage(half, &k2), Some(&k2));
    let k4 = f(full, &stage(full, &k3), Some(&k3));
    let (two, w) = (L::splat(2.0), L::splat(dt / 6.0));
    std::array::from_fn(|i| x[i] + w * (k1[i] + two * k2[i] + two * k3[i] + k4[i]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_a_cubic_exactly_and_an_exponential_to_fifth_order() {
        // ẋ = 3t² (x(0) = 0): RK4 is exact for polynomials up to degree 3
        // in t; the offsets c are what make it so.
        let x = rk4(&[0.0], 0.5, |c, _, _| [3.0 * c * c]);
        assert!((x[0] - 0.125).abs() < 1e-15, "{}", x[0]);
        // ẋ = −x: one step's error is dt⁵/120 to leading order.
        for dt in [0.1, 0.05] {
            let x = rk4(&[1.0], dt, |_, s, _| [-s[0]]);
            let err = (x[0] - (-dt).exp()).abs();
            assert!(
                err < dt.powi(5) / 100.0 && err > dt.powi(5) / 200.0,
                "{err}"
            );
        }
    }

    #[test]
    fn stages_see_their_offset_and_the_previous_derivative() {
        let mut seen = Vec::new();
        rk4(&[1.0, 0.0], 0.2, |c, s, k| {
            seen.push((c, *s, k.copied()));
            [s[1], -s[0]]
        });
        let c: Vec<f64> = seen.iter().map(|s| s.0).collect();
        assert_eq!(c, [0.0, 0.1, 0.1, 0.2]);
        assert_eq!(seen[0].2, None);
        assert_eq!(seen[1].2, Some([0.0, -1.0]));
        assert_eq!(seen[1].1, [1.0, -0.1]);
    }
}
