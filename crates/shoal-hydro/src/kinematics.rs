//! Planar kinematics: `R(ψ)` (paper eq. 8) and `S(r)`.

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

    }
}
