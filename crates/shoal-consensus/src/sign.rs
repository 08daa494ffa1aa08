//! The sign function of the variable-structure laws (docs/theory.md §2).
//!
//! `sgn` is component-wise with `sgn(0) = 0` (Rust's `f64::signum(0.0)` is
//! `1.0`, which would make a converged agent keep pushing). The
//! boundary-layer variant replaces `sgn(x)` by `sat(x/ε)`, trading the
//! chattering of the exact law for a residual error of order ε.

/// `sgn(x)` with `sgn(0) = 0` (and `sgn(NaN) = NaN`).
#[inline]
pub fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x * 0.0
    }
}

/// `sat(x) = clamp(x, −1, 1)`.
#[inline]
pub fn sat(x: f64) -> f64 {
    x.clamp(-1.0, 1.0)
}

/// Which sign function a law uses.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum SignFn {
    /// Exact `sgn` (the default: what the paper analyses).
    #[default]
    Exact,
    /// `sat(x/ε)`, ε > 0 in the units of the argument.
    BoundaryLayer {
        /// Boundary-layer width ε.
        eps: f64,
    },
}

impl SignFn {
    /// Applies the sign function to a scalar.
    #[inline]
    pub fn apply(self, x: f64) -> f64 {
        match self {
            SignFn::Exact => sgn(x),
            SignFn::BoundaryLayer { eps } => sat(x / eps),
        }
    }

    /// Applies it component-wise.
    #[inline]
    pub fn apply_p<const P: usize>(self, x: [f64; P]) -> [f64; P] {
        x.map(|v| self.apply(v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sgn_of_zero_is_zero() {
        assert_eq!(sgn(0.0), 0.0);
        assert_eq!(sgn(-0.0), 0.0);
        assert_eq!(sgn(1e-300), 1.0);
        assert_eq!(sgn(-3.0), -1.0);
        assert!(sgn(f64::NAN).is_nan());
        assert_eq!(SignFn::BoundaryLayer { eps: 0.5 }.apply(0.25), 0.5);
        assert_eq!(SignFn::BoundaryLayer { eps: 0.5 }.apply(-7.0), -1.0);
        assert_eq!(SignFn::Exact.apply_p([2.0, 0.0, -1.0]), [1.0, 0.0, -1.0]);
    }
}
