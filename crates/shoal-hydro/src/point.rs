//! Point-mass agents in the plane (docs/theory.md §4): the models the theorems of
//! docs/theory.md §2 are stated for.
//!
//! * [`SingleIntegrator`]: `η̇ = u + V_c` — `u` is a velocity through the
//!   water, so a current `V_c` drifts the agent.
//! * [`DoubleIntegrator`]: `η̈ = u` — `u` is an acceleration. There is no
//!   drag, so a constant current has no effect on it (not modelled).

use crate::Vehicle;

/// `η̇ = u + V_c`; state `[x, y]`, input a velocity `[u_x, u_y]` (m/s).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SingleIntegrator;

impl Vehicle for SingleIntegrator {
    type State = [f64; 2];
    type Input = [f64; 2];
    #[inline]
    fn derivative(&self, _x: &[f64; 2], u: &[f64; 2], current: [f64; 2]) -> [f64; 2] {
        [u[0] + current[0], u[1] + current[1]]
    }
}

/// `η̈ = u`; state `[x, y, v_x, v_y]`, input an acceleration (m/s²).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DoubleIntegrator;

impl Vehicle for DoubleIntegrator {
    type State = [f64; 4];
    type Input = [f64; 2];
    #[inline]
    fn derivative(&self, x: &[f64; 4], u: &[f64; 2], _current: [f64; 2]) -> [f64; 4] {
        [x[2], x[3], u[0], u[1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives() {
        assert_eq!(
            SingleIntegrator.derivative(&[1.0, 2.0], &[0.5, -0.5], [0.1, 0.0]),
            [0.6, -0.5]
        );
        assert_eq!(
            DoubleIntegrator.derivative(&[1.0, 2.0, 3.0, 4.0], &[0.5, -0.5], [9.0, 9.0]),
            [3.0, 4.0, 0.5, -0.5]
        );
    }
}
