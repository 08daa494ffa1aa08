//! Fixtures shared by the unit tests of the laws' theorems.

use crate::theorems::CheckInput;
use shoal_graph::{generators, Graph};

/// The paper's Fig. 3 ring with leader links `[4, 6, 8, 10, 12]`.
pub(crate) fn paper_ring() -> Graph {
    generators::ring(5, 1.0, vec![4.0, 6.0, 8.0, 10.0, 12.0]).unwrap()
}

/// A check of `g` at period `h` with the paper's sinusoid bounds
/// (`φ_v = 18.5`, `φ_a = 1.523`) and no initial error.
pub(crate) fn check_input(g: &Graph, h: f64) -> CheckInput<'_> {
    CheckInput {
        graph: g,
        phi_v: 18.5,
        phi_a: 1.523,
        h,
        initial: None,
        tolerance: 1.0,
        ends: None,
    }
}
