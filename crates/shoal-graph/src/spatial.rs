//! Uniform-grid spatial hashing for radius neighbourhoods in the plane.
//!
//! Points are binned into square cells of side `cell` by a counting sort
//! (no per-cell allocation). When the cells span a box of at most about
//! `4n` cells the buckets are the cells themselves, row-major, so a query's
//! neighbouring cells are neighbours in memory; otherwise cell coordinates
//! are hashed into a table of about `2n` buckets, so memory is O(n) however
//! far apart the points are. A radius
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
    /// Dense layout: when the finite points' cells span a box of at most
    /// about `4n` cells, bucket `b` is exactly cell `(min + b mod w, b / w)`
    /// in row-major order (so neighbouring cells are neighbours in memory);
    /// otherwise buckets are hashed.
    dense: Option<DenseBox>,
    start: Vec<u32>,
    /// The points in bucket order, each with its cell and position copied
    /// in, so that a query reads its buckets contiguously instead of
    /// chasing point indices across memory.
    entries: Vec<Entry>,
    /// Scratch: each point's cell, by point index.
    cells: Vec<(i64, i64)>,
    /// Scratch of [`SpatialGrid::closest_pair`]: the finite points' indices
    /// and positions in the plane, kept so that a search every sample
    /// does not allocate.
    pair_index: Vec<usize>,
    pair_plane: Vec<[f64; 2]>,
}

#[derive(Debug, Clone, Copy)]
struct DenseBox {
    min: (i64, i64),
    width: i64,
    height: i64,
}

impl DenseBox {
    /// The bucket of cell `c`, `None` outside the box. (Differences wrap
    /// into huge unsigned values when `c` is left of or below the box.)
    #[inline]
    fn bucket(&self, c: (i64, i64)) -> Option<usize> {
        let x = c.0.wrapping_sub(self.min.0) as u64;
        let y = c.1.wrapping_sub(self.min.1) as u64;
        (x < self.width as u64 && y < self.height as u64)
            .then(|| (y * self.width as u64 + x) as usize)
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct Entry {
    cell: (i64, i64),
    pos: [f64; 2],
    index: u32,
}

/// `⌊x⌋` as an integer without a libm call (baseline x86-64 has no
/// rounding instruction); saturates like `x.floor() as i64`.
#[inline]
fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x {
        t - 1
    } else {
        t
    }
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

    #[inline]
    fn cell_of(&self, p: [f64; 2]) -> (i64, i64) {
        (floor_i64(p[0] / self.cell), floor_i64(p[1] / self.cell))
    }

    /// The bucket of any cell: in the dense layout, cells outside the box
    /// (only the far cell of non-finite points) share the last bucket.
    #[inline]
    fn bucket(&self, c: (i64, i64)) -> usize {
        match &self.dense {
            Some(d) => d.bucket(c).unwrap_or((d.width * d.height) as usize),
            None => (hash(c.0, c.1) as usize) & self.mask,
        }
    }

    /// Bins `points` into cells of side `cell` (> 0, finite). Non-finite
    /// points are binned into one far cell and are never within any radius.
    pub fn rebuild(&mut self, points: &[[f64; 2]], cell: f64) {
        assert!(
            cell.is_finite() && cell > 0.0,
            "grid cell must be finite and > 0"
        );
        self.cell = cell;
        self.cells.clear();
        self.cells.extend(points.iter().map(|&p| {
            if p[0].is_finite() && p[1].is_finite() {
                (floor_i64(p[0] / cell), floor_i64(p[1] / cell))
            } else {
                (i64::MAX, i64::MAX)
            }
        }));
        let (mut lo, mut hi) = ((i64::MAX, i64::MAX), (i64::MIN, i64::MIN));
        for (c, p) in self.cells.iter().zip(points) {
            if p[0].is_finite() && p[1].is_finite() {
                lo = (lo.0.min(c.0), lo.1.min(c.1));
                hi = (hi.0.max(c.0), hi.1.max(c.1));
            }
        }
        let span = |a: i64, b: i64| (b as i128 - a as i128 + 1).max(1);
        let area = span(lo.0, hi.0) * span(lo.1, hi.1);
        let table = if lo.0 <= hi.0 && area <= 4 * points.len() as i128 + 64 {
            let d = DenseBox {
                min: lo,
                width: span(lo.0, hi.0) as i64,
                height: span(lo.1, hi.1) as i64,
            };
            self.dense = Some(d);
            (d.width * d.height) as usize + 1
        } else {
            self.dense = None;
            let table = (2 * points.len().max(1)).next_power_of_two();
            self.mask = table - 1;
            table
        };
        self.start.clear();
        // A quarter to spare: a moving fleet's box grows by a row or column
        // now and then, which should not cost an allocation each time.
        self.start.reserve(table + 1 + table / 4);
        self.start.resize(table + 1, 0);
        for &c in &self.cells {
            let b = self.bucket(c);
            self.start[b + 1] += 1;
        }
        for b in 0..table {
            self.start[b + 1] += self.start[b];
        }
        self.entries.clear();
        self.entries.resize(points.len(), Entry::default());
        // Fill positions: reuse `start` shifted by one as the write cursor.
        for (i, &c) in self.cells.iter().enumerate() {
            let b = self.bucket(c);
            let slot = self.start[b] as usize;
            self.entries[slot] = Entry {
                cell: c,
                pos: points[i],
                index: i as u32,
            };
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
        let mut visit = |e: &Entry| {
            let p = e.pos;
            let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
            if d2 < r2 {
                f(e.index as usize, d2);
            }
        };
        if let Some(d) = &self.dense {
            // Each row of the (2k+1)² block is one contiguous run of buckets.
            let x0 = cx.saturating_sub(k).max(d.min.0);
            let x1 = cx.saturating_add(k).min(d.min.0 + d.width - 1);
            if x0 > x1 {
                return;
            }
            for dy in -k..=k {
                let Some(b0) = d.bucket((x0, cy.saturating_add(dy))) else {
                    continue;
                };
                let b1 = b0 + (x1 - x0) as usize;
                let run = self.start[b0] as usize..self.start[b1 + 1] as usize;
                self.entries[run].iter().for_each(&mut visit);
            }
            return;
        }
        for dy in -k..=k {
            for dx in -k..=k {
                let c = (cx + dx, cy + dy);
                let b = self.bucket(c);
                for e in &self.entries[self.start[b] as usize..self.start[b + 1] as usize] {
                    if e.cell == c {
                        visit(e);
                    }
                }
            }
        }
    }

    /// The smallest distance between two distinct points, exactly
    /// ([`SpatialGrid::closest_pair`] in the plane). Returns `None` for
    /// fewer than two finite points.
    pub fn min_pair_distance(&mut self, points: &[[f64; 2]]) -> Option<f64> {
        let lifted: Vec<[f64; 3]> = points.iter().map(|p| [p[0], p[1], 0.0]).collect();
        self.closest_pair(&lifted).map(|(_, _, d)| d)
    }

    /// The two closest distinct points `(i, j, d)`, `i < j`, with their
    /// distance `d` in 3-D, exactly: the grid bins x and y, and z (0 for
    /// planar points) enters the distance. Ties go to the pair found first
    /// (lowest `i`), so the answer is deterministic. Expected O(n) for
    /// points of bounded density in the plane: the grid is rebuilt with a
    /// cell that doubles until the closest candidate pair is closer than
    /// one cell side, so every closer pair, closer in the plane too, was a
    /// candidate. Many points stacked over one spot of the plane make it
    /// quadratic. Points with a non-finite coordinate are left out; `None`
    /// for fewer than two finite points.
    pub fn closest_pair(&mut self, points: &[[f64; 3]]) -> Option<(usize, usize, f64)> {
        let (mut index, mut plane) = (
            std::mem::take(&mut self.pair_index),
            std::mem::take(&mut self.pair_plane),
        );
        index.clear();
        index.extend((0..points.len()).filter(|&k| points[k].iter().all(|c| c.is_finite())));
        plane.clear();
        plane.extend(index.iter().map(|&k| [points[k][0], points[k][1]]));
        let found = self.closest_in(points, &index, &plane);
        (self.pair_index, self.pair_plane) = (index, plane);
        found
    }

    fn closest_in(
        &mut self,
        points: &[[f64; 3]],
        index: &[usize],
        plane: &[[f64; 2]],
    ) -> Option<(usize, usize, f64)> {
        if index.len() < 2 {
            return None;
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for &k in index {
            for c in 0..3 {
                lo[c] = lo[c].min(points[k][c]);
                hi[c] = hi[c].max(points[k][c]);
            }
        }
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        // All over one spot of the plane: one cell holds every pair, and
        // the vertical spread bounds the answer.
        let mut cell = if extent > 0.0 {
            extent / (index.len() as f64).sqrt()
        } else {
            (hi[2] - lo[2]).max(1.0)
        };
        let dist = |a: usize, b: usize| {
            let (p, q) = (points[index[a]], points[index[b]]);
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        };
        loop {
            self.rebuild(plane, cell);
            let mut best: Option<(f64, usize, usize)> = None;
            for (i, &p) in plane.iter().enumerate() {
                self.for_each_within(plane, p, cell, |j, _| {
                    if j > i {
                        let d = dist(i, j);
                        if best.is_none_or(|b| d < b.0) {
                            best = Some((d, i, j));
                        }
                    }
                });
            }
            match best {
                Some((d, i, j)) if d < cell => return Some((index[i], index[j], d)),
                _ => cell *= 2.0,
            }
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
    fn integer_floor_matches_libm() {
        let mut xs = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            -0.5,
            2.999,
            -2.999,
            1e15 + 0.5,
            -1e15 - 0.5,
        ];
        xs.extend((0..2000).map(|k| (k as f64 - 1000.0) * 0.37));
        for x in xs {
            assert_eq!(floor_i64(x), x.floor() as i64, "{x}");
        }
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
        // Non-finite points are binned apart and never reported.
        pts.push([f64::NAN, 1.0]);
        pts.push([f64::INFINITY, 0.0]);
        let mut g = SpatialGrid::new();
        // Dense layouts (coarse cells) and hashed ones (cells of 1 and 0.5 m
        // over a 100 m square: 10⁴ and 4·10⁴ cells for 500 points), queried
        // inside, at the edge of and outside the points' box.
        for (cell, r, dense) in [
            (7.0, 7.0, true),
            (3.0, 7.0, true),
            (20.0, 5.0, true),
            (1.0, 2.5, false),
            (0.5, 3.0, false),
        ] {
            g.rebuild(&pts, cell);
            assert_eq!(g.dense.is_some(), dense, "cell {cell}");
            for q in [
                pts[0],
                pts[17],
                [0.0, 0.0],
                [49.0, -49.0],
                [-52.0, 10.0],
                [300.0, 300.0],
            ] {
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

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(200))]
        /// The closest pair in 3-D is the brute-force one: clusters, points
        /// stacked in depth over one spot, duplicates and a NaN included.
        #[test]
        fn closest_pair_matches_brute_force(
            pts in proptest::collection::vec(
                (-50.0..50.0f64, -50.0..50.0f64, -20.0..20.0f64), 2..60),
            stack in 0usize..4,
            nan in proptest::bool::ANY,
        ) {
            let mut p: Vec<[f64; 3]> = pts.iter().map(|&(x, y, z)| [x, y, z]).collect();
            // Some points stacked over the first one, 7 m apart in depth.
            for k in 0..stack {
                p.push([p[0][0], p[0][1], p[0][2] + 7.0 * (k + 1) as f64]);
            }
            if nan {
                p.push([f64::NAN, 0.0, 0.0]);
            }
            let d = |a: [f64; 3], b: [f64; 3]| {
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
            };
            let mut best = f64::INFINITY;
            for i in 0..p.len() {
                for j in i + 1..p.len() {
                    if p[i].iter().chain(&p[j]).all(|c| c.is_finite()) {
                        best = best.min(d(p[i], p[j]));
                    }
                }
            }
            let (i, j, got) = SpatialGrid::new().closest_pair(&p).unwrap();
            proptest::prop_assert!(i < j);
            proptest::prop_assert_eq!(got, best);
            proptest::prop_assert_eq!(d(p[i], p[j]), got);
        }
    }

    #[test]
    fn points_over_one_spot_are_apart_in_depth_only() {
        let p = [[1.0, 2.0, 0.0], [1.0, 2.0, 30.0], [1.0, 2.0, 12.0]];
        assert_eq!(SpatialGrid::new().closest_pair(&p), Some((0, 2, 12.0)));
        assert_eq!(SpatialGrid::new().closest_pair(&p[..1]), None);
    }
}
