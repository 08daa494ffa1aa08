//! Where an eigenvalue lies for certain: the intervals every spectral
//! result carries (`crate::spectrum`, `crate::collatz`).

/// An interval `[lo, hi]` known to hold an eigenvalue (up to the rounding
/// allowance documented where it is computed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// `[v − δ, v + δ]`.
    pub fn around(v: f64, delta: f64) -> Self {
        Self {
            lo: v - delta,
            hi: v + delta,
        }
    }
    /// Whether `v` lies in it.
    pub fn contains(&self, v: f64) -> bool {
        self.lo <= v && v <= self.hi
    }
    /// `hi − lo`.
    pub fn width(&self) -> f64 {
        self.hi - self.lo
    }
}
