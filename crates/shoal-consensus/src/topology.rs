//! Who hears whom: fixed graphs, radius neighbourhoods (law S) and the
//! never-shrinking maintained edge set (law C).
//!
//! A [`Topology`] lists, for follower `i`, its links `(from, weight)`; the
//! leader is `from = LEADER`. Law-specific topology state is explicit and
//! owned by the caller: [`RadiusNeighbours`] (S's neighbour sets `N_i(t)`)
//! and [`MaintainedEdges`] (C's edge set) are updated by the caller from
//! positions at each sample, never behind its back.

use shoal_graph::{Edge, Graph, GraphError, SpatialGrid};
pub use shoal_graph::{Link, Reach, Topology, LEADER};

/// Law S's neighbour sets: `j ∈ N_i(t) ⇔ ‖η_i − η_j‖ < R` (positions only),
/// with constant weights `b` (followers) and `b_0` (leader), recomputed by
/// [`RadiusNeighbours::update`] at each sample: O(n) per sample for bounded
/// density, no all-pairs scan, no allocation once warmed up.
///
/// **Verlet lists.** A spatial grid finds, for every follower, the
/// *candidates* within `R + s` (skin `s = R/10`) and remembers the positions
/// it used. While no follower has moved more than `s/2` since then, every
/// pair now closer than `R` was closer than `R + s` at that time (triangle
/// inequality), so each sample only filters the candidates by the exact
/// test `‖η_i − η_j‖² < R²` — the same expression the grid query evaluates,
/// so the sets are exactly the ones a full search would give (tested). A
/// follower that moves further, or a non-finite position, triggers a full
/// rebuild. Filtering is per row and runs on rayon's threads in parallel
/// mode; rows keep their candidates' (sorted) order.
#[derive(Debug, Clone)]
pub struct RadiusNeighbours {
    radius: f64,
    b: f64,
    b0: f64,
    grid: SpatialGrid,
    /// Candidates within `R + s` at the last rebuild: row `i` is
    /// `cand[cand_ptr[i]..cand_ptr[i + 1]]`, sorted.
    cand_ptr: Vec<usize>,
    cand: Vec<u32>,
    /// Positions at the last rebuild.
    anchor: Vec<[f64; 2]>,
    /// Current neighbours, compacted at the front of each candidate row:
    /// row `i` is `nbr[cand_ptr[i]..cand_ptr[i] + len[i]]`.
    nbr: Vec<u32>,
    len: Vec<u32>,
    leader_link: Vec<bool>,
    prev_leader_link: Vec<bool>,
    /// `(cand_ptr, nbr, len)` as they were before the last rebuild.
    before_rebuild: (Vec<usize>, Vec<u32>, Vec<u32>),
    /// Per-task candidate rows of a parallel rebuild, kept to be reused.
    parts: Vec<RowsPart>,
}

/// The rows of followers `[k·ROWS_PER_TASK, (k+1)·ROWS_PER_TASK)`, built by
/// one rayon task in a parallel rebuild.
#[derive(Debug, Clone, Default)]
struct RowsPart {
    col: Vec<u32>,
    len: Vec<u32>,
}

/// Followers per rayon task when neighbour rows are built in parallel.
const ROWS_PER_TASK: usize = 1024;

/// The Verlet skin as a fraction of `R`: candidates are kept to `1.1 R`
/// (21 % more candidates than neighbours at uniform density), and are
/// rebuilt once a follower has moved `0.05 R` (at 1 m/s and h = 0.01 s with
/// R = 15 m, every 75 samples).
const SKIN: f64 = 0.1;

impl RadiusNeighbours {
    /// Sensing radius `R` (m) and weights `b`, `b_0` (> 0).
    pub fn new(radius: f64, b: f64, b0: f64) -> Self {
        Self {
            radius,
            b,
            b0,
            grid: SpatialGrid::new(),
            cand_ptr: vec![0],
            cand: Vec::new(),
            anchor: Vec::new(),
            nbr: Vec::new(),
            len: Vec::new(),
            leader_link: Vec::new(),
            prev_leader_link: Vec::new(),
            before_rebuild: Default::default(),
            parts: Vec::new(),
        }
    }

    /// Sensing radius `R`.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Recomputes `N_i` for every follower from planar positions; returns
    /// whether any link (follower–follower or leader) changed since the
    /// previous update (always `true` on the first).
    pub fn update(&mut self, positions: &[[f64; 2]], leader: [f64; 2]) -> bool {
        self.update_with(positions, leader, false)
    }

    /// [`RadiusNeighbours::update`] with the per-follower work on rayon's
    /// threads when `parallel` (rows are independent and candidate rows are
    /// concatenated in order, so the result is the same either way). The
    /// grid itself is rebuilt on the calling thread.
    pub fn update_with(
        &mut self,
        positions: &[[f64; 2]],
        leader: [f64; 2],
        parallel: bool,
    ) -> bool {
        use rayon::prelude::*;
        let n = positions.len();
        let r2 = self.radius * self.radius;
        std::mem::swap(&mut self.leader_link, &mut self.prev_leader_link);
        self.leader_link.clear();
        self.leader_link.resize(n, false);
        let link = |l: &mut bool, p: &[f64; 2]| {
            *l = (p[0] - leader[0]).powi(2) + (p[1] - leader[1]).powi(2) < r2;
        };
        if parallel {
            self.leader_link
                .par_iter_mut()
                .zip(positions)
                .for_each(|(l, p)| link(l, p));
        } else {
            self.leader_link
                .iter_mut()
                .zip(positions)
                .for_each(|(l, p)| link(l, p));
        }
        let mut changed = self.leader_link != self.prev_leader_link;
        // Rebuild when some follower moved more than s/2 since the last
        // rebuild (a NaN displacement counts as moved); the limit is 0.1 %
        // short of s/2 so that rounding in the distances cannot matter for
        // coordinates below ~10¹⁰ R.
        let limit = 0.5 * SKIN * self.radius * 0.999;
        let moved = |(p, a): (&[f64; 2], &[f64; 2])| {
            !((p[0] - a[0]).powi(2) + (p[1] - a[1]).powi(2) <= limit * limit)
        };
        let stale = self.anchor.len() != n
            || if parallel {
                positions.par_iter().zip(&self.anchor).any(moved)
            } else {
                positions.iter().zip(&self.anchor).any(moved)
            };
        if stale {
            self.rebuild(positions, parallel);
            self.filter(positions, parallel);
            // Rows moved in the rebuild: compare them with the old ones.
            let (ptr, nbr, len) = &self.before_rebuild;
            changed |= len.len() != n
                || (0..n).any(|i| {
                    let start = ptr[i];
                    *self.row(i) != nbr[start..start + len[i] as usize]
                });
            // The old rows are done with; their buffers, which the next
            // rebuild swaps in, are made at least as large as the current
            // ones so that it does not allocate.
            let (ptr, nbr, len) = &mut self.before_rebuild;
            ptr.clear();
            ptr.reserve(self.cand_ptr.len());
            nbr.clear();
            nbr.reserve(self.nbr.len());
            len.clear();
            len.reserve(self.len.len());
        } else {
            changed |= self.filter(positions, parallel);
        }
        changed
    }

    /// The candidates within `R + s` from a fresh grid; the current rows
    /// move to `before_rebuild` (every length reset to 0).
    fn rebuild(&mut self, positions: &[[f64; 2]], parallel: bool) {
        use rayon::prelude::*;
        let n = positions.len();
        let old = &mut self.before_rebuild;
        std::mem::swap(&mut old.0, &mut self.cand_ptr);
        std::mem::swap(&mut old.1, &mut self.nbr);
        std::mem::swap(&mut old.2, &mut self.len);
        let reach = self.radius * (1.0 + SKIN);
        self.grid.rebuild(positions, reach);
        self.anchor.clear();
        self.anchor.extend_from_slice(positions);
        let grid = &self.grid;
        // Row i: the candidates of follower i, sorted.
        let row = |i: usize, col: &mut Vec<u32>| {
            let start = col.len();
            grid.for_each_within(positions, positions[i], reach, |j, _| {
                if j != i {
                    col.push(j as u32);
                }
            });
            col[start..].sort_unstable();
        };
        self.cand_ptr.clear();
        self.cand_ptr.push(0);
        self.cand.clear();
        if parallel {
            let tasks = n.div_ceil(ROWS_PER_TASK);
            if self.parts.len() < tasks {
                self.parts.resize_with(tasks, RowsPart::default);
            }
            self.parts[..tasks]
                .par_iter_mut()
                .enumerate()
                .for_each(|(k, part)| {
                    part.col.clear();
                    part.len.clear();
                    for i in k * ROWS_PER_TASK..((k + 1) * ROWS_PER_TASK).min(n) {
                        let before = part.col.len();
                        row(i, &mut part.col);
                        part.len.push((part.col.len() - before) as u32);
                    }
                });
            for part in &self.parts[..tasks] {
                self.cand.extend_from_slice(&part.col);
                for &l in &part.len {
                    let last = self.cand_ptr[self.cand_ptr.len() - 1];
                    self.cand_ptr.push(last + l as usize);
                }
            }
        } else {
            for i in 0..n {
                row(i, &mut self.cand);
                self.cand_ptr.push(self.cand.len());
            }
        }
        debug_assert_eq!(self.cand_ptr.len(), n + 1);
        self.nbr.clear();
        self.nbr.resize(self.cand.len(), 0);
        self.len.clear();
        self.len.resize(n, 0);
    }

    /// Filters every candidate row by the exact distance test; returns
    /// whether any row changed.
    fn filter(&mut self, positions: &[[f64; 2]], parallel: bool) -> bool {
        let ctx = Filter {
            positions,
            cand_ptr: &self.cand_ptr,
            cand: &self.cand,
            r2: self.radius * self.radius,
            parallel,
        };
        ctx.rows(0, &mut self.nbr, &mut self.len)
    }

    /// The current `M̂(t)` as a [`Graph`] (for analysis; allocates).
    pub fn graph(&self) -> Result<Graph, GraphError> {
        let n = self.leader_link.len();
        let mut edges = Vec::new();
        for i in 0..n {
            for &j in self.row(i) {
                if (j as usize) > i {
                    edges.push(Edge::new(i, j as usize, self.b));
                }
            }
        }
        let leader = self
            .leader_link
            .iter()
            .map(|&l| if l { self.b0 } else { 0.0 })
            .collect();
        Graph::from_edges(n, &edges, leader)
    }

    /// Number of directed follower–follower links.
    pub fn link_count(&self) -> usize {
        self.len.iter().map(|&l| l as usize).sum()
    }

    /// `N_i`, sorted.
    #[inline]
    fn row(&self, i: usize) -> &[u32] {
        let start = self.cand_ptr[i];
        &self.nbr[start..start + self.len[i] as usize]
    }
}

/// The read-only inputs of [`RadiusNeighbours::filter`].
struct Filter<'a> {
    positions: &'a [[f64; 2]],
    cand_ptr: &'a [usize],
    cand: &'a [u32],
    r2: f64,
    parallel: bool,
}

impl Filter<'_> {
    /// Filters rows `first..first + len.len()`, whose rows occupy `nbr`
    /// (from `cand_ptr[first]` on); halves the range on rayon's threads
    /// while it is large. Returns whether any row changed.
    fn rows(&self, first: usize, nbr: &mut [u32], len: &mut [u32]) -> bool {
        let rows = len.len();
        if self.parallel && rows > ROWS_PER_TASK {
            let mid = rows / 2;
            let at = self.cand_ptr[first + mid] - self.cand_ptr[first];
            let (nbr_a, nbr_b) = nbr.split_at_mut(at);
            let (len_a, len_b) = len.split_at_mut(mid);
            let (a, b) = rayon::join(
                || self.rows(first, nbr_a, len_a),
                || self.rows(first + mid, nbr_b, len_b),
            );
            return a | b;
        }
        let base = self.cand_ptr[first];
        let mut changed = false;
        for (k, l) in len.iter_mut().enumerate() {
            let i = first + k;
            let q = self.positions[i];
            let (start, end) = (self.cand_ptr[i] - base, self.cand_ptr[i + 1] - base);
            let mut count = 0;
            for c in start..end {
                let j = self.cand[base + c];
                let p = self.positions[j as usize];
                // The grid query's own test, so the sets are exactly its.
                if (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) < self.r2 {
                    let slot = &mut nbr[start + count];
                    changed |= *slot != j;
                    *slot = j;
                    count += 1;
                }
            }
            changed |= *l != count as u32;
            *l = count as u32;
        }
        changed
    }
}

impl Topology for RadiusNeighbours {
    fn n(&self) -> usize {
        self.leader_link.len()
    }
    #[inline]
    fn for_each_link<F: FnMut(Link)>(&self, i: usize, mut f: F) {
        if self.leader_link[i] {
            f(Link {
                from: LEADER,
                weight: self.b0,
            });
        }
        for &j in self.row(i) {
            f(Link {
                from: j,
                weight: self.b,
            });
        }
    }
}

/// Law C's edge set (docs/theory.md §2): every pair (leader pairs included) closer
/// than `R` at `t = 0` is an edge for all `t`; a pair that later comes closer
/// than `R − δ` becomes an edge and stays one. The set never shrinks (eq. 40).
/// Links carry the base weight `b⁰`; the law scales it by the distance rule.
#[derive(Debug, Clone)]
pub struct MaintainedEdges {
    radius: f64,
    hysteresis: f64,
    b0: f64,
    b0_leader: f64,
    adj: Vec<Vec<u32>>,
    leader: Vec<bool>,
    grid: SpatialGrid,
    added: usize,
}

impl MaintainedEdges {
    /// The initial edge set at positions `positions` and leader position
    /// `leader`, for radius `R`, hysteresis `δ ∈ [0, R)` and base weights.
    pub fn initial(
        positions: &[[f64; 2]],
        leader: [f64; 2],
        radius: f64,
        hysteresis: f64,
        b0: f64,
        b0_leader: f64,
    ) -> Self {
        let n = positions.len();
        let mut s = Self {
            radius,
            hysteresis,
            b0,
            b0_leader,
            adj: vec![Vec::new(); n],
            leader: vec![false; n],
            grid: SpatialGrid::new(),
            added: 0,
        };
        s.admit(positions, leader, radius);
        s.added = 0;
        s
    }

    fn admit(&mut self, positions: &[[f64; 2]], leader: [f64; 2], within: f64) -> usize {
        let mut added = 0;
        self.grid.rebuild(positions, within.max(f64::MIN_POSITIVE));
        let w2 = within * within;
        for (i, &p) in positions.iter().enumerate() {
            let d2 = (p[0] - leader[0]).powi(2) + (p[1] - leader[1]).powi(2);
            if d2 < w2 && !self.leader[i] {
                self.leader[i] = true;
                added += 1;
            }
            let adj = &mut self.adj;
            self.grid.for_each_within(positions, p, within, |j, _| {
                if j > i {
                    if let Err(k) = adj[i].binary_search(&(j as u32)) {
                        adj[i].insert(k, j as u32);
                        let k2 = adj[j].binary_search(&(i as u32)).unwrap_err();
                        adj[j].insert(k2, i as u32);
                        added += 1;
                    }
                }
            });
        }
        self.added += added;
        added
    }

    /// Admits every pair now closer than `R − δ`; returns how many were new.
    pub fn update(&mut self, positions: &[[f64; 2]], leader: [f64; 2]) -> usize {
        self.admit(positions, leader, self.radius - self.hysteresis)
    }

    /// Sensing radius `R`.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Edges added after `t = 0`.
    pub fn added_since_start(&self) -> usize {
        self.added
    }

    /// Whether `i` and `j` (0-based) are joined.
    pub fn has_edge(&self, i: usize, j: usize) -> bool {
        self.adj[i].binary_search(&(j as u32)).is_ok()
    }

    /// Whether follower `i` is joined to the leader.
    pub fn has_leader_edge(&self, i: usize) -> bool {
        self.leader[i]
    }

    /// Calls `f(i, j, d)` for every edge (`j = None` for the leader), with
    /// the current distance `d`.
    pub fn for_each_edge(
        &self,
        positions: &[[f64; 2]],
        leader: [f64; 2],
        mut f: impl FnMut(usize, Option<usize>, f64),
    ) {
        for i in 0..self.adj.len() {
            let p = positions[i];
            if self.leader[i] {
                f(
                    i,
                    None,
                    ((p[0] - leader[0]).powi(2) + (p[1] - leader[1]).powi(2)).sqrt(),
                );
            }
            for &j in &self.adj[i] {
                let j = j as usize;
                if j > i {
                    let q = positions[j];
                    f(
                        i,
                        Some(j),
                        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt(),
                    );
                }
            }
        }
    }

    /// `M̂` with the distance-dependent weights `b(d)` at these positions
    /// (for analysis; allocates). Edges at `d ≥ R` are out of range and
    /// left out.
    pub fn graph(&self, positions: &[[f64; 2]], leader: [f64; 2]) -> Result<Graph, GraphError> {
        let n = self.adj.len();
        let mut edges = Vec::new();
        let mut lead = vec![0.0; n];
        let r = self.radius;
        self.for_each_edge(positions, leader, |i, j, d| {
            let w = crate::weight::connectivity_weight(1.0, r, d);
            if w > 0.0 {
                match j {
                    None => lead[i] = self.b0_leader * w,
                    Some(j) => edges.push(Edge::new(i, j, self.b0 * w)),
                }
            }
        });
        Graph::from_edges(n, &edges, lead)
    }
}

impl Topology for MaintainedEdges {
    fn n(&self) -> usize {
        self.adj.len()
    }
    #[inline]
    fn for_each_link<F: FnMut(Link)>(&self, i: usize, mut f: F) {
        if self.leader[i] {
            f(Link {
                from: LEADER,
                weight: self.b0_leader,
            });
        }
        for &j in &self.adj[i] {
            f(Link {
                from: j,
                weight: self.b0,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radius_neighbours_match_the_generator() {
        let pts: Vec<[f64; 2]> = (0..40)
            .map(|k| [(k % 7) as f64 * 3.1, (k / 7) as f64 * 2.9])
            .collect();
        let mut rn = RadiusNeighbours::new(4.0, 1.0, 2.0);
        rn.update(&pts, [0.0, 0.0]);
        let g = rn.graph().unwrap();
        let want = shoal_graph::generators::radius(&pts, 4.0, 1.0, g.leader().to_vec()).unwrap();
        assert_eq!(g, want);
        assert_eq!(g.leader()[0], 2.0);
        assert_eq!(g.leader()[39], 0.0);
    }

    #[test]
    fn updates_tell_whether_the_links_changed() {
        let mut pts: Vec<[f64; 2]> = (0..30).map(|k| [k as f64 * 2.0, 0.0]).collect();
        for parallel in [false, true] {
            let mut rn = RadiusNeighbours::new(3.0, 1.0, 1.0);
            assert!(rn.update_with(&pts, [0.0, 0.0], parallel), "first update");
            // Moving without crossing the radius changes no link.
            pts[10][1] = 0.5;
            assert!(!rn.update_with(&pts, [0.0, 0.0], parallel));
            // Follower 10 leaves its neighbours: 9–10 and 10–11 break.
            pts[10][1] = 5.0;
            assert!(rn.update_with(&pts, [0.0, 0.0], parallel));
            assert!(!rn.update_with(&pts, [0.0, 0.0], parallel));
            // Only the leader moves: the leader links change.
            assert!(rn.update_with(&pts, [20.0, 0.0], parallel));
            pts[10][1] = 0.0;
        }
    }

    #[test]
    fn verlet_rows_equal_full_searches_as_followers_move() {
        // 3 000 followers drifting and sometimes jumping: the kept rows equal
        // a full search at every update (serial and in parallel, several
        // tasks), and `update` says exactly when they changed.
        let mut pts: Vec<[f64; 2]> = (0..3000u64)
            .map(|k| {
                let h = k.wrapping_mul(0x9E37_79B9_7F4A_7C15);
                [(h % 1000) as f64 * 0.2, ((h >> 20) % 1000) as f64 * 0.2]
            })
            .collect();
        let mut serial = RadiusNeighbours::new(5.0, 1.0, 2.0);
        let mut par = RadiusNeighbours::new(5.0, 1.0, 2.0);
        let mut previous: Option<Graph> = None;
        let (mut changes, mut same) = (0, 0);
        for step in 0..120u64 {
            // Every third update nothing moves.
            let still = step % 3 == 2;
            for (k, p) in pts.iter_mut().enumerate().filter(|_| !still) {
                let h = (k as u64 ^ step.wrapping_mul(0x2545_F491_4F6C_DD1D))
                    .wrapping_mul(0x9E37_79B9_7F4A_7C15);
                let jump = if h % 997 == 0 { 4.0 } else { 0.02 };
                p[0] += jump * (((h >> 8) % 201) as f64 / 100.0 - 1.0);
                p[1] += jump * (((h >> 24) % 201) as f64 / 100.0 - 1.0);
            }
            let leader = [100.0 + (step - u64::from(still)) as f64 * 0.05, 100.0];
            let changed = serial.update(&pts, leader);
            assert_eq!(par.update_with(&pts, leader, true), changed);
            let fresh = {
                let mut f = RadiusNeighbours::new(5.0, 1.0, 2.0);
                f.update(&pts, leader);
                f.graph().unwrap()
            };
            assert_eq!(serial.graph().unwrap(), fresh, "update {step}");
            assert_eq!(par.graph().unwrap(), fresh, "update {step}");
            if let Some(prev) = &previous {
                assert_eq!(changed, *prev != fresh, "update {step}");
                if changed {
                    changes += 1;
                } else {
                    same += 1;
                }
            }
            previous = Some(fresh);
        }
        assert!(
            changes > 5 && same > 5,
            "{changes} changed, {same} unchanged"
        );
    }

    #[test]
    fn parallel_rows_equal_serial_rows() {
        // 5 000 scattered followers: several rayon tasks, uneven rows.
        let pts: Vec<[f64; 2]> = (0..5000u64)
            .map(|k| {
                let h = k.wrapping_mul(0x9E37_79B9_7F4A_7C15);
                [(h % 1000) as f64 * 0.7, ((h >> 20) % 1000) as f64 * 0.7]
            })
            .collect();
        let mut pts = pts;
        let mut serial = RadiusNeighbours::new(9.0, 1.0, 2.0);
        let mut par = RadiusNeighbours::new(9.0, 1.0, 2.0);
        for _ in 0..2 {
            // Twice, moved in between: the second rebuild reuses the
            // per-task buffers.
            serial.update(&pts, [350.0, 350.0]);
            par.update_with(&pts, [350.0, 350.0], true);
            assert_eq!(par.cand_ptr, serial.cand_ptr);
            assert_eq!(par.cand, serial.cand);
            assert_eq!(par.nbr, serial.nbr);
            assert_eq!(par.len, serial.len);
            assert_eq!(par.leader_link, serial.leader_link);
            pts.iter_mut().for_each(|p| p[0] += 1.0);
        }
        assert!(serial.link_count() > 5000, "{}", serial.link_count());
    }

    #[test]
    fn maintained_edges_never_shrink_and_use_hysteresis() {
        let r = 10.0;
        let mut pts = vec![[0.0, 0.0], [9.0, 0.0], [30.0, 0.0]];
        let mut me = MaintainedEdges::initial(&pts, [-5.0, 0.0], r, 1.0, 1.0, 1.0);
        assert!(me.has_edge(0, 1));
        assert!(!me.has_edge(1, 2));
        assert!(me.has_leader_edge(0) && !me.has_leader_edge(1));
        // 0 and 1 drift apart beyond R: the edge stays.
        pts[1] = [50.0, 0.0];
        assert_eq!(me.update(&pts, [-5.0, 0.0]), 0);
        assert!(me.has_edge(0, 1));
        // 2 comes within R but not within R − δ: not admitted.
        pts[2] = [9.5, 0.0];
        assert_eq!(me.update(&pts, [-5.0, 0.0]), 0);
        assert!(!me.has_edge(0, 2));
        // Inside R − δ: admitted, and stays.
        pts[2] = [8.5, 0.0];
        assert_eq!(me.update(&pts, [-5.0, 0.0]), 1);
        assert!(me.has_edge(0, 2) && me.has_edge(2, 0));
        pts[2] = [100.0, 0.0];
        me.update(&pts, [-5.0, 0.0]);
        assert!(me.has_edge(0, 2));
        assert_eq!(me.added_since_start(), 1);
    }
}
