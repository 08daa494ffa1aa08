//! On-board current estimation from a Doppler velocity log (docs/theory.md §4,
//! "Currents and their estimation").
//!
//! A DVL in bottom lock measures the vehicle's velocity over ground; its
//! water track (or a separate current profiler cell next to the hull)
//! measures its velocity through the water. In the earth frame their
//! difference is the current where the vehicle is:
//!
//! ```text
//! m = R(ψ) ν  −  R(ψ) ν_r  =  R(ψ) (ν − ν_r)  =  V_c(η, t)
//! ```
//!
//! Each control step `dt` the estimate follows it through a first-order
//! filter with time constant `T`, discretised exactly for a measurement held
//! over the step:
//!
//! ```text
//! ĉ_{k+1} = ĉ_k + (1 − e^{−dt/T}) (m_k − ĉ_k)
//! ```
//!
//! **Convergence.** With `e_k = ĉ_k − V_c`, a constant current gives
//! `e_{k+1} = e^{−dt/T} e_k`: the error decays as `e^{−t/T}` exactly (the
//! designed time constant, for any `dt > 0`: the map is a contraction with
//! factor `e^{−dt/T} < 1`). A current that changes at rate `|V̇_c| ≤ a`
//! along the vehicle's path leaves a bounded lag, `|e| ≤ a·T` after the
//! transient (the steady state of `ė = −e/T − V̇_c`). `T` trades that lag
//! against sensor noise (the filter passes noise below `1/(2πT)` Hz): tides
//! (`a ~ 4e-5 m/s²` at 0.3 m/s) and km-scale gyres allow `T` of minutes.
//!
//! The estimate feeds the vehicle's inner loop — the computed torque's
//! relative velocity `ν_r = ν − R(ψ)ᵀĉ` (INFANTE, the generic Fossen
//! model) — so the forces the controller asks for are those the water
//! needs, not those of still water.
//!
//! Not modelled: DVL noise, bias and dropouts (the measurement is exact,
//! so only the filter's lag separates `ĉ` from `V_c`), and bottom-lock loss
//! over deep water (where a vehicle would fall back to a disturbance
//! observer on its model).

use crate::HydroError;

/// The DVL current estimator's one gain: its time constant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DvlEstimator {
    /// Time constant `T` of the filter (s).
    time_constant: f64,
}

impl DvlEstimator {
    /// An estimator with time constant `T > 0` (s).
    pub fn new(time_constant: f64) -> Result<Self, HydroError> {
        if !(time_constant.is_finite() && time_constant > 0.0) {
            return Err(HydroError::NotPositive {
                name: "time_constant",
                value: time_constant,
            });
        }
        Ok(Self { time_constant })
    }

    /// `T` (s).
    pub fn time_constant(&self) -> f64 {
        self.time_constant
    }

    /// What the DVL measures: velocity over ground minus velocity through
    /// the water, both in the earth frame (m/s).
    #[inline]
    pub fn measure(over_ground: [f64; 2], through_water: [f64; 2]) -> [f64; 2] {
        [
            over_ground[0] - through_water[0],
            over_ground[1] - through_water[1],
        ]
    }

    /// The estimate after one step `dt` (s) with `measured` held over it.
    #[inline]
    pub fn update(&self, estimate: [f64; 2], measured: [f64; 2], dt: f64) -> [f64; 2] {
        let g = -(-dt / self.time_constant).exp_m1();
        [
            estimate[0] + g * (measured[0] - estimate[0]),
            estimate[1] + g * (measured[1] - estimate[1]),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_in_current_is_followed_with_the_designed_time_constant() {
        let est = DvlEstimator::new(20.0).unwrap();
        let (dt, c) = (0.05, [0.3, -0.1]);
        let mut e = [0.0, 0.0];
        let mut t = 0.0;
        for _ in 0..400 {
            e = est.update(e, c, dt);
            t += dt;
        }
        // After t = 20 s = T: 1 − e^{−1} of the step, exactly.
        let want = 1.0 - (-1.0f64).exp();
        assert!((t - 20.0).abs() < 1e-9);
        assert!((e[0] / c[0] - want).abs() < 1e-12, "{e:?}");
        assert!((e[1] / c[1] - want).abs() < 1e-12);
        // The same time constant whatever the step.
        let mut coarse = [0.0, 0.0];
        for _ in 0..20 {
            coarse = est.update(coarse, c, 1.0);
        }
        assert!((coarse[0] / c[0] - want).abs() < 1e-12);
    }

    #[test]
    fn a_ramping_current_is_followed_with_a_lag_of_rate_times_t() {
        let est = DvlEstimator::new(30.0).unwrap();
        let (dt, a) = (0.1, 1e-3);
        let mut e = [0.0, 0.0];
        let mut c = 0.0;
        for _ in 0..10_000 {
            c += a * dt;
            e = est.update(e, [c, 0.0], dt);
        }
        // Steady lag a·T (to the discretisation's O(dt) share of a step).
        let lag = c - e[0];
        assert!((lag - a * 30.0).abs() < a * dt, "lag {lag}");
    }

    #[test]
    fn the_measurement_is_ground_minus_water_velocity() {
        assert_eq!(
            DvlEstimator::measure([1.5, 0.2], [1.3, -0.1]),
            [1.5 - 1.3, 0.2 + 0.1]
        );
        assert!(DvlEstimator::new(0.0).is_err());
        assert!(DvlEstimator::new(f64::NAN).is_err());
    }
}
