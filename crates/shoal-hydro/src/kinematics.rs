//! Planar kinematics: `R(ψ)` (paper eq. 8) and `S(r)`.

use crate::lanes::Lanes;
use nalgebra::{Matrix3, Vector3};

/// `R(ψ) = [[cψ, −sψ, 0], [sψ, cψ, 0], [0, 0, 1]]`: body → earth, `η̇ = R(ψ)ν`
/// (eqs. 3, 8). Orthonormal, `R⁻¹ = Rᵀ`.
#[inline]
pub fn rotation(psi: f64) -> Matrix3<f64> {
    let (s, c) = psi.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// `S(r) = [[0, −r, 0], [r, 0, 0], [0, 0, 0]]`, so that `Ṙ = R S(r)` and
/// `η̈ = R(ψ)(S(r)ν + ν̇)`.
#[inline]
pub fn skew(r: f64) -> Matrix3<f64> {
    Matrix3::new(0.0, -r, 0.0, r, 0.0, 0.0, 0.0, 0.0, 0.0)
}

/// `R(ψ)ᵀ c` for a planar earth-frame vector `c` (third component 0).
#[inline]
pub fn to_body(psi: f64, c: [f64; 2]) -> Vector3<f64> {
    let (s, co) = psi.sin_cos();
    Vector3::new(co * c[0] + s * c[1], -s * c[0] + co * c[1], 0.0)
}

/// `sin ψ`, `cos ψ` of a heading, carried along so that integrators and
/// controllers need not call `sin_cos` again for the same angle. `T` is
/// `f64` (inside this crate also a SIMD vector, one vehicle per lane).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trig<T = f64> {
    /// `sin ψ`.
    pub sin: T,
    /// `cos ψ`.
    pub cos: T,
}

/// `x.sin_cos()` behind a call the optimiser cannot hoist: libm's sine and
/// cosine are pure, so LLVM would otherwise evaluate them on every call of
/// [`Trig::advanced`] and select the result, defeating the cheap path.
#[cold]
#[inline(never)]
fn libm_sin_cos(x: f64) -> (f64, f64) {
    x.sin_cos()
}

/// Increments up to this size (rad) take the Taylor path in
/// [`Trig::advanced`]: the first omitted terms there, `δ⁷/7!` and `δ⁸/8!`,
/// are below `4.6e-17`, under half an ulp of a unit-size result.
pub const TAYLOR_LIMIT: f64 = 1.0 / 64.0;

/// The trig of heading 0 (north).
impl Default for Trig {
    fn default() -> Self {
        Self { sin: 0.0, cos: 1.0 }
    }
}

impl Trig {
    /// `sin ψ`, `cos ψ` by libm.
    #[inline]
    pub fn of(psi: f64) -> Self {
        let (sin, cos) = psi.sin_cos();
        Self { sin, cos }
    }

    /// The trig of `ψ + δ` from that of `ψ`, by the angle-addition formulas.
    /// For `|δ| ≤ 1/64` (an RK4 stage of a vessel turning at 1 rad/s with
    /// `dt` up to 31 ms) `sin δ` and `cos δ` come from their Taylor series to
    /// `δ⁶`, which costs ten multiplications instead of a libm call;
    /// larger increments call libm. Agrees with [`Trig::of`]`(ψ + δ)` to a
    /// few ulps (tested), not bit for bit.
    #[inline]
    pub fn advanced(&self, delta: f64) -> Self {
        match self.advanced_small(delta) {
            (t, true) => t,
            _ => self.rotated(libm_sin_cos(delta)),
        }
    }

    /// `R(ψ) [b_x, b_y]`: a planar body-frame vector in the earth frame.
    #[inline(always)]
    pub fn to_earth(&self, b: [f64; 2]) -> [f64; 2] {
        self.earth(b)
    }

    /// `R(ψ)ᵀ [c_x, c_y]`: a planar earth-frame vector in the body frame.
    #[inline(always)]
    pub fn to_body(&self, c: [f64; 2]) -> [f64; 2] {
        self.body(c)
    }
}

impl<L: Lanes> Trig<L> {
    /// Lane `k` (one vehicle's trig).
    #[inline(always)]
    pub(crate) fn lane(&self, k: usize) -> Trig {
        Trig {
            sin: self.sin.lane(k),
            cos: self.cos.lane(k),
        }
    }

    /// The Taylor path of [`Trig::advanced`] alone, with whether `δ` was in
    /// its range in every lane (`false`: the result is meaningless; call
    /// `advanced`). Branch-free, so hot loops can test once for several
    /// increments.
    #[inline(always)]
    pub(crate) fn advanced_small(&self, delta: L) -> (Self, bool) {
        // Horner in δ² with the coefficients as constants (no divisions).
        let c = L::splat;
        let d2 = delta * delta;
        let sd = delta + delta * d2 * (c(-1.0 / 6.0) + d2 * c(1.0 / 120.0));
        let cd = c(1.0) + d2 * (c(-0.5) + d2 * (c(1.0 / 24.0) + d2 * c(-1.0 / 720.0)));
        (self.rotated((sd, cd)), delta.all_abs_le(TAYLOR_LIMIT))
    }

    #[inline(always)]
    fn rotated(&self, (sd, cd): (L, L)) -> Self {
        Self {
            sin: self.sin * cd + self.cos * sd,
            cos: self.cos * cd - self.sin * sd,
        }
    }

    /// [`Trig::to_earth`] per lane.
    #[inline(always)]
    pub(crate) fn earth(&self, b: [L; 2]) -> [L; 2] {
        [
            self.cos * b[0] - self.sin * b[1],
            self.sin * b[0] + self.cos * b[1],
        ]
    }

    /// [`Trig::to_body`] per lane.
    #[inline(always)]
    pub(crate) fn body(&self, c: [L; 2]) -> [L; 2] {
        [
            self.cos * c[0] + self.sin * c[1],
            -self.sin * c[0] + self.cos * c[1],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn rotation_is_orthonormal(psi in -20.0f64..20.0) {
            let r = rotation(psi);
            let e = r.transpose() * r - Matrix3::identity();
            prop_assert!(e.abs().max() < 1e-14);
            prop_assert!((r.determinant() - 1.0).abs() < 1e-14);
        }

        #[test]
        fn rotation_derivative_is_r_times_s(psi in -5.0f64..5.0, rate in -2.0f64..2.0) {
            let h = 1e-6;
            let num = (rotation(psi + rate * h) - rotation(psi - rate * h)) / (2.0 * h);
            let ana = rotation(psi) * skew(rate);
            prop_assert!((num - ana).abs().max() < 1e-8);
        }

        #[test]
        fn advanced_trig_matches_libm(psi in -50.0f64..50.0, delta in -0.2f64..0.2) {
            // Both paths: |δ| ≤ 1/64 (Taylor) and beyond (libm).
            for d in [delta, delta / 16.0] {
                let got = Trig::of(psi).advanced(d);
                let want = Trig::of(psi + d);
                // ψ + δ itself is rounded: allow its ulp on top of a few of the result's.
                let tol = 4.0 * f64::EPSILON + (psi + d).abs() * f64::EPSILON;
                prop_assert!((got.sin - want.sin).abs() <= tol, "{got:?} vs {want:?}");
                prop_assert!((got.cos - want.cos).abs() <= tol, "{got:?} vs {want:?}");
            }
        }

        #[test]
        fn trig_rotations_agree_with_the_matrix(psi in -10.0f64..10.0, x in -5.0f64..5.0, y in -5.0f64..5.0) {
            let t = Trig::of(psi);
            let e = rotation(psi) * Vector3::new(x, y, 0.0);
            let [ex, ey] = t.to_earth([x, y]);
            prop_assert!((ex - e[0]).abs() < 1e-14 && (ey - e[1]).abs() < 1e-14);
            let b = t.to_body([ex, ey]);
            prop_assert!((b[0] - x).abs() < 1e-13 && (b[1] - y).abs() < 1e-13);
        }

    }
}
