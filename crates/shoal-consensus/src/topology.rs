//! Who hears whom: fixed graphs, radius neighbourhoods (law S) and the
//! never-shrinking maintained edge set (law C).
//!
//! A [`Topology`] lists, for follower `i`, its links `(from, weight)`; the
//! leader is `from = LEADER`. Law-specific topology state is explicit and
//! owned by the caller: [`RadiusNeighbours`] (S's neighbour sets `N_i(t)`)
//! and [`MaintainedEdges`] (C's edge set) are updated by the caller from
//! positions at each sample, never behind its back.

use shoal_graph::{Edge, Graph, GraphError, SpatialGrid};

/// Sender index of the virtual leader in a [`Link`].
pub const LEADER: u32 = u32::MAX;

/// A directed link into follower `i`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    /// The sender: a 0-based follower index, or [`LEADER`].
    pub from: u32,
    /// The link's weight.
    pub weight: f64,
}

/// The links of every follower (one required method besides the size).
pub trait Topology: Sync {
    /// Number of followers.
    fn n(&self) -> usize;
    /// Calls `f` for every link into follower `i`, the leader's first.
    fn for_each_link<F: FnMut(Link)>(&self, i: usize, f: F);
}

impl Topology for Graph {
    fn n(&self) -> usize {
        Graph::n(self)
    }
    #[inline]
    fn for_each_link<F: FnMut(Link)>(&self, i: usize, mut f: F) {
        let a0 = self.leader()[i];
        if a0 > 0.0 {
            f(Link {
                from: LEADER,
                weight: a0,
            });
        }
        for (&j, &w) in self.row_neighbours(i).iter().zip(self.row_weights(i)) {
            f(Link { from: j, weight: w });
        }
    }
}

/// Law S's neighbour sets: `j ∈ N_i(t) ⇔ ‖η_i − η_j‖ < R` (positions only),
/// with constant weights `b` (followers) and `b_0` (leader). Rebuilt by
/// [`RadiusNeighbours::update`] with a spatial grid: O(n) per sample for
/// bounded density, no all-pairs scan, no allocation once warmed up.
#[derive(Debug, Clone)]
pub struct RadiusNeighbours {
    radius: f64,
    b: f64,
    b0: f64,
    grid: SpatialGrid,
    row_ptr: Vec<usize>,
    col: Vec<u32>,
    leader_link: Vec<bool>,
    /// The previous update's links, to tell whether they changed (and, as
    /// a double buffer, to keep the update free of allocations).
    prev: (Vec<usize>, Vec<u32>, Vec<bool>),
    /// Per-task rows of a parallel update, kept to be reused.
    parts: Vec<RowsPart>,
}

/// The rows of followers `[k·ROWS_PER_TASK, (k+1)·ROWS_PER_TASK)`, built by
/// one rayon task in [`RadiusNeighbours::update_with`].
#[derive(Debug, Clone, Default)]
struct RowsPart {
    col: Vec<u32>,
    len: Vec<u32>,
}

/// Followers per rayon task when neighbour rows are built in parallel.
const ROWS_PER_TASK: usize = 1024;

impl RadiusNeighbours {
    /// Sensing radius `R` (m) and weights `b`, `b_0` (> 0).
    pub fn new(radius: f64, b: f64, b0: f64) -> Self {
        Self {
            radius,
            b,
            b0,
            grid: SpatialGrid::new(),
            row_ptr: vec![0],
            col: Vec::new(),
            leader_link: Vec::new(),
            prev: Default::default(),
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

    /// [`RadiusNeighbours::update`], building the rows on rayon's threads
    /// when `parallel` (in tasks of 1024 followers whose rows are then
    /// concatenated in order, so the result is the same either way), with
    /// the same answer to whether the links changed. The grid itself is
    /// rebuilt on the calling thread.
    pub fn update_with(
        &mut self,
        positions: &[[f64; 2]],
        leader: [f64; 2],
        parallel: bool,
    ) -> bool {
        self.build(positions, leader, parallel);
        let (row_ptr, col, leader_link) = &self.prev;
        *row_ptr != self.row_ptr || *col != self.col || *leader_link != self.leader_link
    }

    fn build(&mut self, positions: &[[f64; 2]], leader: [f64; 2], parallel: bool) {
        use rayon::prelude::*;
        std::mem::swap(&mut self.prev.0, &mut self.row_ptr);
        std::mem::swap(&mut self.prev.1, &mut self.col);
        std::mem::swap(&mut self.prev.2, &mut self.leader_link);
        let n = positions.len();
        self.grid.rebuild(positions, self.radius);
        let r2 = self.radius * self.radius;
        self.leader_link.clear();
        self.leader_link.extend(
            positions
                .iter()
                .map(|p| (p[0] - leader[0]).powi(2) + (p[1] - leader[1]).powi(2) < r2),
        );
        let (grid, radius) = (&self.grid, self.radius);
        // Row i: the neighbours of follower i, sorted.
        let row = |i: usize, col: &mut Vec<u32>| {
            let start = col.len();
            grid.for_each_within(positions, positions[i], radius, |j, _| {
                if j != i {
                    col.push(j as u32);
                }
            });
            col[start..].sort_unstable();
        };
        self.row_ptr.clear();
        self.row_ptr.push(0);
        if !parallel {
            self.col.clear();
            for i in 0..n {
                row(i, &mut self.col);
                self.row_ptr.push(self.col.len());
            }
            return;
        }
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
        self.col.clear();
        for part in &self.parts[..tasks] {
            self.col.extend_from_slice(&part.col);
            for &l in &part.len {
                let last = self.row_ptr[self.row_ptr.len() - 1];
                self.row_ptr.push(last + l as usize);
            }
        }
        debug_assert_eq!(self.row_ptr.len(), n + 1);
    }

    /// The current `M̂(t)` as a [`Graph`] (for analysis; allocates).
    pub fn graph(&self) -> Result<Graph, GraphError> {
        let n = self.leader_link.len();
        let mut edges = Vec::new();
        for i in 0..n {
            for &j in &self.col[self.row_ptr[i]..self.row_ptr[i + 1]] {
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
        self.col.len()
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
        for &j in &self.col[self.row_ptr[i]..self.row_ptr[i + 1]] {
            f(Link {
                from: j,
                weight: self.b,
            });
        }
    }
}

/// Law C's edge set (SPEC §2): every pair (leader pairs included) closer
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
            let w = crate::laws::connectivity_weight(1.0, r, d);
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
    fn parallel_rows_equal_serial_rows() {
        // 5 000 scattered followers: several rayon tasks, uneven rows.
        let pts: Vec<[f64; 2]> = (0..5000u64)
            .map(|k| {
                let h = k.wrapping_mul(0x9E37_79B9_7F4A_7C15);
                [(h % 1000) as f64 * 0.7, ((h >> 20) % 1000) as f64 * 0.7]
            })
            .collect();
        let mut serial = RadiusNeighbours::new(9.0, 1.0, 2.0);
        serial.update(&pts, [350.0, 350.0]);
        let mut par = RadiusNeighbours::new(9.0, 1.0, 2.0);
        for _ in 0..2 {
            // Twice: the second update reuses the per-task buffers.
            par.update_with(&pts, [350.0, 350.0], true);
            assert_eq!(par.row_ptr, serial.row_ptr);
            assert_eq!(par.col, serial.col);
            assert_eq!(par.leader_link, serial.leader_link);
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
