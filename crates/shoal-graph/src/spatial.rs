//! Uniform-grid spatial hashing for radius neighbourhoods in the plane.
//!
//! Points are binned into square cells of side `cell`; cell coordinates are
//! hashed into a table of about `2n` buckets (a counting sort, no per-cell
//! allocation), so memory is O(n) however far apart the points are. A radius
//! query visits the `(2k+1)²` cells around the query point, `k = ⌈r/cell⌉`,
//! and filters by distance: O(1) per query for bounded density, O(n) to
//! build. [`SpatialGrid::rebuild`] reuses its buffers, so rebuilding every
//! sample of a simulation does not allocate once the grid has grown to size.
//!
//! The visiting order of neighbours is deterministic (bucket order is a
//! stable counting sort by point index), which keeps simulations that use
//! the grid bit-reproducible.

/// A reusable uniform spatial hash over planar points.
#[derive(Debug, Clone, Default)]
pub struct SpatialGrid {
    cell: f64,
    mask: usize,
    start: Vec<u32>,
    items: Vec<u32>,
    cells: Vec<(i64, i64)>,
}

fn hash(cx: i64, cy: i64) -> u64 {
    // Two large odd multipliers (from splitmix64) decorrelate the coordinates.
    let h = (cx as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (cy as u64).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^ (h >> 29)
}

impl SpatialGrid {
    /// An empty grid; call [`SpatialGrid::rebuild`] before querying.
    pub fn new() -> Self {
        Self::default()
    }

    /// Cell side in metres used by the last rebuild.
    pub fn cell(&self) -> f64 {
        self.cell
    }

    fn cell_of(&self, p: [f64; 2]) -> (i64, i64) {
        (
            (p[0] / self.cell).floor() as i64,
            (p[1] / self.cell).floor() as i64,
        )
    }

    fn bucket(&self, c: (i64, i64)) -> usize {
        (hash(c.0, c.1) as usize) & self.mask
    }

    /// Bins `points` into cells of side `cell` (> 0, finite). Non-finite
    /// points are binned into one far cell and are never within any radius.
    pub fn rebuild(&mut self, points: &[[f64; 2]], cell: f64) {
        assert!(
            cell.is_finite() && cell > 0.0,
            "grid cell must be finite and > 0"
        );
        self.cell = cell;
        let table = (2 * points.len().max(1)).next_power_of_two();
        self.mask = table - 1;
        self.cells.clear();
        self.cells.extend(points.iter().map(|&p| {
            if p[0].is_finite() && p[1].is_finite() {
                ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64)
            } else {
                (i64::MAX, i64::MAX)
            }
        }));
        self.start.clear();
        self.start.resize(table + 1, 0);
        for &c in &self.cells {
            let b = self.bucket(c);
            self.start[b + 1] += 1;
        }
        for b in 0..table {
            self.start[b + 1] += self.start[b];
        }
        self.items.clear();
        self.items.resize(points.len(), 0);
        // Fill positions: reuse `start` shifted by one as the write cursor.
        for (i, &c) in self.cells.iter().enumerate() {
            let b = self.bucket(c);
            let slot = self.start[b] as usize;
            self.items[slot] = i as u32;
            self.start[b] += 1;
        }
        // Undo the shift: start[b] now holds the end of bucket b.
        for b in (1..=table).rev() {
            self.start[b] = self.start[b - 1];
        }
        self.start[0] = 0;
    }

    /// Calls `f(j, d²)` for every point `j` with `‖points[j] − q‖ < r`
    /// (strict), in a deterministic order. `points` must be the slice the grid
    /// was last rebuilt from.
    pub fn for_each_within(
        &self,
        points: &[[f64; 2]],
        q: [f64; 2],
        r: f64,
        mut f: impl FnMut(usize, f64),
    ) {
        debug_assert_eq!(points.len(), self.cells.len());
        if points.is_empty() || !(q[0].is_finite() && q[1].is_finite()) {
            return;
        }
        let r2 = r * r;
        let k = (r / self.cell).ceil().max(1.0) as i64;
        let (cx, cy) = self.cell_of(q);
        for dy in -k..=k {
            for dx in -k..=k {
                let c = (cx + dx, cy + dy);
                let b = self.bucket(c);
                for &j in &self.items[self.start[b] as usize..self.start[b + 1] as usize] {
                    let j = j as usize;
                    if self.cells[j] != c {
                        continue;
                    }
                    let p = points[j];
                    let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
                    if d2 < r2 {
                        f(j, d2);
                    }
                }
            }
        }
    }

    /// The smallest distance between two distinct points, exactly, in
    /// expected O(n) for bounded density: the grid is rebuilt with a cell
    /// that doubles until some pair lies within one cell side. Returns
    /// `None` for fewer than two finite points.
    pub fn min_pair_distance(&mut self, points: &[[f64; 2]]) -> Option<f64> {
        let finite: Vec<[f64; 2]> = points
            .iter()
            .copied()
            .filter(|p| p[0].is_finite() && p[1].is_finite())
            .collect();
        if finite.len() < 2 {
            return None;
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &finite {
            for c in 0..2 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let mut cell = if extent > 0.0 {
            extent / (finite.len() as f64).sqrt()
        } else {
            return Some(0.0);
        };
        loop {
            self.rebuild(&finite, cell);
            let mut best = f64::INFINITY;
            for (i, &p) in finite.iter().enumerate() {
                self.for_each_within(&finite, p, cell, |j, d2| {
                    if j != i && d2 < best {
                        best = d2;
                    }
                });
            }
            if best.is_finite() {
                return Some(best.sqrt());
            }
            cell *= 2.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(points: &[[f64; 2]], q: [f64; 2], r: f64) -> Vec<usize> {
        (0..points.len())
            .filter(|&j| ((points[j][0] - q[0]).powi(2) + (points[j][1] - q[1]).powi(2)).sqrt() < r)
            .collect()
    }

    #[test]
    fn radius_query_matches_brute_force() {
        let mut pts = Vec::new();
        let mut s = 12345u64;
        for _ in 0..500 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let x = (s >> 11) as f64 / (1u64 << 53) as f64 * 100.0 - 50.0;
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let y = (s >> 11) as f64 / (1u64 << 53) as f64 * 100.0 - 50.0;
            pts.push([x, y]);
        }
        let mut g = SpatialGrid::new();
        for (cell, r) in [(7.0, 7.0), (3.0, 7.0), (20.0, 5.0)] {
            g.rebuild(&pts, cell);
            for q in [pts[0], pts[17], [0.0, 0.0], [49.0, -49.0]] {
                let mut got = Vec::new();
                g.for_each_within(&pts, q, r, |j, _| got.push(j));
                got.sort_unstable();
                assert_eq!(got, brute(&pts, q, r));
            }
        }
        let mut best = f64::INFINITY;
        for i in 0..pts.len() {
            for j in 0..i {
                best = best.min(
                    ((pts[i][0] - pts[j][0]).powi(2) + (pts[i][1] - pts[j][1]).powi(2)).sqrt(),
                );
            }
        }
        assert_eq!(g.min_pair_distance(&pts), Some(best));
    }
}
