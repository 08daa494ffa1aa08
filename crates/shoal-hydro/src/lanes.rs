//! Lane arithmetic: the vessel and REMUS 100 models written once and
//! evaluated either for one vehicle (`f64`) or for four side by side
//! ([`f64x4`], one vehicle per SIMD lane).
//!
//! A vessel's step (computed torque, four RK4 stages of `M⁻¹(f(ν) + τ)` and
//! `R(ψ)ν`, the update) is a long chain of dependent floating-point
//! operations with no loop for a compiler to vectorise. Four independent
//! vehicles in the lanes of a vector do four chains per instruction; this is
//! what [`Vessel::rk4_lanes`](crate::Vessel::rk4_lanes),
//! [`ComputedTorque::torque_lanes`](crate::ComputedTorque::torque_lanes) and
//! [`Remus100::derivative_lanes`](crate::Remus100::derivative_lanes) are
//! generic over. A model's branches become [`Lanes::select`]s of both
//! sides.
//!
//! **Bit for bit.** Every operation here (`+`, `−`, `×`, `÷`, negation,
//! `|·|`, `√`, comparisons and selects, clamping of finite values) is exact
//! IEEE arithmetic in each lane, and Rust never contracts `a·b + c` into a
//! fused multiply-add, so a lane computes exactly what the `f64`
//! instantiation of the same generic code computes for its vehicle
//! (tested); [`Lanes::map`] calls the same scalar function per lane. On
//! x86-64 without AVX an `f64x4` is two SSE2 registers; with AVX, one.

use core::ops::{Add, BitAnd, Div, Mul, Neg, Sub};
pub(crate) use wide::f64x4;

/// Numbers that carry one vehicle's value per lane. Public in a
/// crate-private module, so nameable inside the crate only (a bound on the
/// generic impls of the public `Trig<L>` and `Attitude<L>`, whose methods
/// are crate-private).
pub trait Lanes:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + core::fmt::Debug
{
    /// A comparison's outcome per lane (`bool` for one vehicle).
    type Mask: Copy + BitAnd<Output = Self::Mask>;
    /// Vehicles side by side.
    const WIDTH: usize;
    /// `v` in every lane.
    fn splat(v: f64) -> Self;
    /// Lane `k`.
    fn lane(self, k: usize) -> f64;
    /// `|x|` per lane.
    fn abs(self) -> Self;
    /// `√x` per lane (correctly rounded).
    fn sqrt(self) -> Self;
    /// Whether `|x| ≤ limit` in every lane (`false` if any lane is NaN).
    fn all_abs_le(self, limit: f64) -> bool;
    /// Whether every lane is finite.
    fn all_finite(self) -> bool;
    /// Each lane clamped to `[−limit, limit]` (finite lanes, `limit > 0`,
    /// possibly infinite).
    fn clamp_abs(self, limit: f64) -> Self;
    /// Bit `k` set when `|lane k| > limit`.
    fn abs_gt_mask(self, limit: f64) -> u32;
    /// `f` applied to each lane's 3-vector: the fallback for models that
    /// only have a one-vehicle implementation.
    fn map3(v: [Self; 3], f: impl Fn([f64; 3]) -> [f64; 3]) -> [Self; 3];
    /// `f` applied to each lane (a libm function, say).
    fn map(self, f: impl Fn(f64) -> f64) -> Self;
    /// `self < o` per lane (`false` where either is NaN).
    fn lt(self, o: Self) -> Self::Mask;
    /// `self ≤ o` per lane (`false` where either is NaN).
    fn le(self, o: Self) -> Self::Mask;
    /// `self == o` per lane (`false` where either is NaN; `−0 == 0`).
    fn eq(self, o: Self) -> Self::Mask;
    /// `if m { t } else { f }` per lane: how lane code takes a branch (both
    /// sides are computed; what the unused side holds, an infinity or a
    /// NaN, does not matter).
    fn select(m: Self::Mask, t: Self, f: Self) -> Self;
}

impl Lanes for f64 {
    type Mask = bool;
    const WIDTH: usize = 1;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn lane(self, _k: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn all_abs_le(self, limit: f64) -> bool {
        f64::abs(self) <= limit
    }
    #[inline(always)]
    fn all_finite(self) -> bool {
        self.is_finite()
    }
    #[inline(always)]
    fn clamp_abs(self, limit: f64) -> Self {
        // The comparisons of SSE2's maxpd/minpd, so that both
        // instantiations agree on every input.
        let t = if self > -limit { self } else { -limit };
        if t < limit {
            t
        } else {
            limit
        }
    }
    #[inline(always)]
    fn abs_gt_mask(self, limit: f64) -> u32 {
        u32::from(f64::abs(self) > limit)
    }
    #[inline(always)]
    fn map3(v: [Self; 3], f: impl Fn([f64; 3]) -> [f64; 3]) -> [Self; 3] {
        f(v)
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        f(self)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn eq(self, o: Self) -> bool {
        self == o
    }
    #[inline(always)]
    fn select(m: bool, t: Self, f: Self) -> Self {
        if m {
            t
        } else {
            f
        }
    }
}

impl Lanes for f64x4 {
    type Mask = f64x4;
    const WIDTH: usize = 4;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        f64x4::splat(v)
    }
    #[inline(always)]
    fn lane(self, k: usize) -> f64 {
        self.as_array()[k]
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64x4::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64x4::sqrt(self)
    }
    #[inline(always)]
    fn all_abs_le(self, limit: f64) -> bool {
        f64x4::abs(self).simd_le(f64x4::splat(limit)).all()
    }
    #[inline(always)]
    fn all_finite(self) -> bool {
        self.is_finite().all()
    }
    #[inline(always)]
    fn clamp_abs(self, limit: f64) -> Self {
        self.fast_max(f64x4::splat(-limit))
            .fast_min(f64x4::splat(limit))
    }
    #[inline(always)]
    fn abs_gt_mask(self, limit: f64) -> u32 {
        f64x4::abs(self).simd_gt(f64x4::splat(limit)).to_bitmask()
    }
    #[inline(always)]
    fn map3(v: [Self; 3], f: impl Fn([f64; 3]) -> [f64; 3]) -> [Self; 3] {
        let out: [[f64; 3]; 4] = std::array::from_fn(|k| f(v.map(|x| x.as_array()[k])));
        std::array::from_fn(|i| f64x4::new(out.map(|o| o[i])))
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        f64x4::new(self.to_array().map(f))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> f64x4 {
        self.simd_lt(o)
    }
    #[inline(always)]
    fn le(self, o: Self) -> f64x4 {
        self.simd_le(o)
    }
    #[inline(always)]
    fn eq(self, o: Self) -> f64x4 {
        self.simd_eq(o)
    }
    #[inline(always)]
    fn select(m: f64x4, t: Self, f: Self) -> Self {
        m.select(t, f)
    }
}

/// Four vehicles' `N`-vectors, one vehicle per lane.
#[inline(always)]
pub(crate) fn pack<const N: usize>(rows: [&[f64; N]; 4]) -> [f64x4; N] {
    std::array::from_fn(|i| f64x4::new([rows[0][i], rows[1][i], rows[2][i], rows[3][i]]))
}

/// The inverse of [`pack`].
#[inline(always)]
pub(crate) fn unpack<const N: usize>(v: &[f64x4; N]) -> [[f64; N]; 4] {
    std::array::from_fn(|k| std::array::from_fn(|i| v[i].as_array()[k]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn lanes4(v: [f64; 4]) -> f64x4 {
        f64x4::new(v)
    }

    #[test]
    fn pack_and_unpack_are_inverse() {
        let rows = [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0], [7.0, 8.0]];
        let p = pack([&rows[0], &rows[1], &rows[2], &rows[3]]);
        assert_eq!(p[1].to_array(), [2.0, 4.0, 6.0, 8.0]);
        assert_eq!(unpack(&p), rows);
    }

    #[test]
    fn predicates_see_every_lane() {
        let v = lanes4([0.1, -0.2, 0.0, 0.3]);
        assert!(v.all_abs_le(0.3) && !v.all_abs_le(0.25));
        assert!(!lanes4([0.0, f64::NAN, 0.0, 0.0]).all_abs_le(1.0));
        assert!(!lanes4([0.0, 0.0, f64::INFINITY, 0.0]).all_finite());
        assert_eq!(v.abs_gt_mask(0.15), 0b1010);
        assert!(!f64::NAN.all_abs_le(1.0) && !f64::NAN.all_finite());
    }

    proptest! {
        #[test]
        fn lanes_agree_with_scalars_bit_for_bit(
            a in prop::array::uniform4(-1e3f64..1e3),
            b in prop::array::uniform4(-1e3f64..1e3),
            limit in prop_oneof![0.1f64..2e3, Just(f64::INFINITY)],
        ) {
            let (va, vb) = (lanes4(a), lanes4(b));
            let pick = |m: f64x4, x: f64x4, y: f64x4| <f64x4 as Lanes>::select(m, x, y);
            let ops: [(f64x4, fn(f64, f64) -> f64); 10] = [
                (va + vb, |x, y| x + y),
                (va - vb, |x, y| x - y),
                (va * vb, |x, y| x * y),
                (va / vb, |x, y| x / y),
                (va.map(f64::exp), |x, _| x.exp()),
                (pick(Lanes::lt(va, vb), va, vb), |x, y| <f64 as Lanes>::select(x.lt(y), x, y)),
                (pick(Lanes::le(va, -vb), va, vb), |x, y| <f64 as Lanes>::select(x.le(-y), x, y)),
                (pick(Lanes::eq(va, va) & Lanes::lt(vb, va), vb, va), |x, y| {
                    <f64 as Lanes>::select(Lanes::eq(x, x) & y.lt(x), y, x)
                }),
                (Lanes::abs(va) * -vb, |x, y| x.abs() * -y),
                (Lanes::sqrt(Lanes::abs(va)), |x, _| x.abs().sqrt()),
            ];
            for (got, want) in ops {
                for k in 0..4 {
                    prop_assert_eq!(got.lane(k).to_bits(), want(a[k], b[k]).to_bits());
                }
            }
            let c = va.clamp_abs(limit);
            let mut mask = 0;
            for k in 0..4 {
                prop_assert_eq!(c.lane(k).to_bits(), a[k].clamp_abs(limit).to_bits());
                prop_assert_eq!(c.lane(k), a[k].clamp(-limit, limit));
                mask |= a[k].abs_gt_mask(limit) << k;
            }
            prop_assert_eq!(va.abs_gt_mask(limit), mask);
        }
    }
}
