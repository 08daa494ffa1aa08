//! Law C's distance-dependent edge weight (docs/theory.md §9, item 4): the
//! rule both the law (at each received range) and its maintained edge set
//! (`MaintainedEdges::graph`, for the analysis of `M̂(t)`) apply, in a file
//! of its own so that neither depends on the other.

/// Law C's edge weight at distance `d` for base weight `b⁰` and radius `R`:
/// `b(d) = b⁰ R(2R − d) / (2(R − d)²)` — Ji & Egerstedt's potential
/// `V(d) = d²/(R − d)` normalised to `b(0) = b⁰`, with `b(d)·d → ∞` as
/// `d → R` (eq. 42). Out of range (`d ≥ R`) the link is broken: weight 0.
#[inline]
pub fn connectivity_weight(b0: f64, radius: f64, d: f64) -> f64 {
    if d >= radius {
        0.0
    } else {
        let gap = radius - d;
        b0 * radius * (2.0 * radius - d) / (2.0 * gap * gap)
    }
}
