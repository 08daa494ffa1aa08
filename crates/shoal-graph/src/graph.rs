//! The follower graph with leader links, stored as CSR.
//!
//! docs/theory.md §1: followers `i = 0..n` (the paper numbers them `1..n`; this crate
//! is 0-based, the runner's scenario files are 1-based), undirected weights
//! `a_ij = a_ji > 0` on edges, leader links (pinning gains) `a_i0 ≥ 0`.
//!
//! * Laplacian `L`: `l_ii = Σ_{j≠i} a_ij`, `l_ij = −a_ij` (paper eq. 12).
//! * `M = L + diag(a_10, …, a_n0)`, symmetric positive semi-definite, and
//!   positive definite **iff every connected component contains a follower
//!   with `a_i0 > 0`** ([`Graph::components_without_leader`]).
//! * `[M x]_i = Σ_j a_ij (x_i − x_j) + a_i0 x_i`, which is the relative sum
//!   `Eη_i` of docs/theory.md §1 when `x = η̃ = η − η_0`.
//!
//! The CSR arrays hold each undirected edge twice (once per endpoint), rows
//! sorted by neighbour index. Nothing here allocates after construction:
//! [`Graph::m_mul`] and [`Graph::m_mul_p`] are the simulation's hot path.

use crate::links::{Link, Topology, LEADER};
use faer::Mat;

/// An undirected weighted edge between followers `i` and `j` (0-based).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// One endpoint (0-based follower index).
    pub i: usize,
    /// The other endpoint (0-based follower index).
    pub j: usize,
    /// Weight `a_ij > 0`.
    pub w: f64,
}

impl Edge {
    /// An edge of weight `w` between `i` and `j`.
    pub fn new(i: usize, j: usize, w: f64) -> Self {
        Self { i, j, w }
    }
}

/// Why a graph could not be built. Messages number followers and edges
/// from 1, as the paper and scenario files do; the fields are 0-based.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraphError {
    /// The graph has no followers.
    #[error("the graph has no followers")]
    Empty,
    /// An edge joins a follower to itself.
    #[error("edge {}: self loop at follower {} (a_ii must be 0)", .index + 1, .i + 1)]
    SelfLoop {
        /// Position of the edge in the input list.
        index: usize,
        /// The follower.
        i: usize,
    },
    /// An edge names a follower that does not exist.
    #[error("edge {}: follower {} does not exist (followers 1..={n})", .index + 1, .bad + 1)]
    OutOfRange {
        /// Position of the edge in the input list.
        index: usize,
        /// The offending index.
        bad: usize,
        /// Number of followers.
        n: usize,
    },
    /// An edge weight is zero, negative, NaN or infinite.
    #[error("edge {} ({}, {}): weight {w} must be finite and > 0", .index + 1, .i + 1, .j + 1)]
    BadWeight {
        /// Position of the edge in the input list.
        index: usize,
        /// One endpoint.
        i: usize,
        /// The other endpoint.
        j: usize,
        /// The weight given.
        w: f64,
    },
    /// The same undirected edge appears twice.
    #[error("edge {} ({}, {}) duplicates edge {}", .index + 1, .i + 1, .j + 1, .first + 1)]
    Duplicate {
        /// Position of the repeated edge.
        index: usize,
        /// Position of its first occurrence.
        first: usize,
        /// One endpoint.
        i: usize,
        /// The other endpoint.
        j: usize,
    },
    /// The leader-link vector has the wrong length.
    #[error("leader links: expected {expected} entries (one per follower), got {got}")]
    LeaderLength {
        /// Number of followers.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A leader link is negative, NaN or infinite.
    #[error("leader link of follower {i}: a_i0 = {w} must be finite and >= 0")]
    BadLeaderWeight {
        /// The follower.
        i: usize,
        /// The weight given.
        w: f64,
    },
    /// A generator was given parameters it cannot use.
    #[error("{0}")]
    Generator(String),
}

/// A weighted undirected follower graph with leader links, in CSR form.
#[derive(Debug, Clone, PartialEq)]
pub struct Graph {
    n: usize,
    row_ptr: Vec<usize>,
    col: Vec<u32>,
    w: Vec<f64>,
    leader: Vec<f64>,
    degree: Vec<f64>,
    /// The one edge weight when every edge has it (bit for bit): lets
    /// [`Graph::m_mul`] skip the weight array, half the bytes it streams.
    uniform: Option<f64>,
    /// The cache key, hashed once on first use (the graph never changes
    /// after construction).
    fingerprint: crate::cache::Once,
}

impl Graph {
    /// Builds a graph from an edge list, validating every edge.
    ///
    /// Errors: self loops, indices `≥ n`, weights that are not finite and
    /// positive, duplicate undirected edges (`(i, j)` and `(j, i)` count as
    /// the same), and leader links that are not finite and non-negative.
    pub fn from_edges(n: usize, edges: &[Edge], leader: Vec<f64>) -> Result<Self, GraphError> {
        if n == 0 {
            return Err(GraphError::Empty);
        }
        if leader.len() != n {
            return Err(GraphError::LeaderLength {
                expected: n,
                got: leader.len(),
            });
        }
        for (i, &w) in leader.iter().enumerate() {
            if !(w.is_finite() && w >= 0.0) {
                return Err(GraphError::BadLeaderWeight { i, w });
            }
        }
        let mut keyed = Vec::with_capacity(edges.len());
        for (index, e) in edges.iter().enumerate() {
            for bad in [e.i, e.j] {
                if bad >= n {
                    return Err(GraphError::OutOfRange { index, bad, n });
                }
            }
            if e.i == e.j {
                return Err(GraphError::SelfLoop { index, i: e.i });
            }
            if !(e.w.is_finite() && e.w > 0.0) {
                return Err(GraphError::BadWeight {
                    index,
                    i: e.i,
                    j: e.j,
                    w: e.w,
                });
            }
            keyed.push((e.i.min(e.j), e.i.max(e.j), index));
        }
        keyed.sort_unstable();
        for pair in keyed.windows(2) {
            if pair[0].0 == pair[1].0 && pair[0].1 == pair[1].1 {
                let (first, index) = (pair[0].2.min(pair[1].2), pair[0].2.max(pair[1].2));
                return Err(GraphError::Duplicate {
                    index,
                    first,
                    i: edges[index].i,
                    j: edges[index].j,
                });
            }
        }
        Ok(Self::from_valid_edges(
            n,
            edges.iter().map(|e| (e.i, e.j, e.w)),
            leader,
        ))
    }

    /// Builds the CSR form from edges already known to be valid and unique.
    pub(crate) fn from_valid_edges(
        n: usize,
        edges: impl Iterator<Item = (usize, usize, f64)> + Clone,
        leader: Vec<f64>,
    ) -> Self {
        let mut count = vec![0usize; n + 1];
        for (i, j, _) in edges.clone() {
            count[i + 1] += 1;
            count[j + 1] += 1;
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        let row_ptr = count.clone();
        let nnz = row_ptr[n];
        let mut col = vec![0u32; nnz];
        let mut w = vec![0.0; nnz];
        let mut fill = count;
        for (i, j, wt) in edges {
            col[fill[i]] = j as u32;
            w[fill[i]] = wt;
            fill[i] += 1;
            col[fill[j]] = i as u32;
            w[fill[j]] = wt;
            fill[j] += 1;
        }
        let mut g = Self {
            n,
            row_ptr,
            col,
            w,
            leader,
            degree: Vec::new(),
            uniform: None,
            fingerprint: crate::cache::Once::default(),
        };
        g.sort_rows();
        g.degree = (0..n).map(|i| g.row_weights(i).iter().sum()).collect();
        g.uniform =
            g.w.first()
                .copied()
                .filter(|&w0| g.w.iter().all(|w| w.to_bits() == w0.to_bits()));
        g
    }

    /// The graph's cache key ([`crate::cache`]): one pass over its CSR
    /// arrays on the first request for this graph value, kept after that.
    pub(crate) fn fingerprint(&self) -> crate::cache::Fingerprint {
        *self.fingerprint.0.get_or_init(|| self.hash())
    }

    /// The fingerprint computed afresh (what [`Graph::fingerprint`] keeps).
    pub(crate) fn hash(&self) -> crate::cache::Fingerprint {
        crate::cache::Fingerprint::hash(self.n, |f| self.for_each_word(f))
    }

    /// Every stored number of the graph as a 64-bit word, in a fixed
    /// order (n, row pointers, neighbours, weights and leader links bit for
    /// bit): what [`crate::cache::Fingerprint`] hashes.
    pub(crate) fn for_each_word(&self, mut f: impl FnMut(u64)) {
        f(self.n as u64);
        self.row_ptr.iter().for_each(|&p| f(p as u64));
        self.col.iter().for_each(|&c| f(u64::from(c)));
        self.w.iter().for_each(|w| f(w.to_bits()));
        self.leader.iter().for_each(|a| f(a.to_bits()));
    }

    fn sort_rows(&mut self) {
        let mut scratch: Vec<(u32, f64)> = Vec::new();
        for i in 0..self.n {
            let (a, b) = (self.row_ptr[i], self.row_ptr[i + 1]);
            scratch.clear();
            scratch.extend(
                self.col[a..b]
                    .iter()
                    .copied()
                    .zip(self.w[a..b].iter().copied()),
            );
            scratch.sort_unstable_by_key(|&(c, _)| c);
            for (k, &(c, wt)) in scratch.iter().enumerate() {
                self.col[a + k] = c;
                self.w[a + k] = wt;
            }
        }
    }

    /// Number of followers `n`.
    #[inline]
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of undirected follower–follower edges.
    pub fn edge_count(&self) -> usize {
        self.col.len() / 2
    }

    /// Leader links `a_i0`.
    #[inline]
    pub fn leader(&self) -> &[f64] {
        &self.leader
    }

    /// The same follower graph with other leader links.
    pub fn with_leader(&self, leader: Vec<f64>) -> Result<Self, GraphError> {
        Self::from_edges(self.n, &self.edges(), leader)
    }

    /// Neighbour indices of follower `i`, ascending.
    #[inline]
    pub fn row_neighbours(&self, i: usize) -> &[u32] {
        &self.col[self.row_ptr[i]..self.row_ptr[i + 1]]
    }

    /// Weights `a_ij` matching [`Graph::row_neighbours`].
    #[inline]
    pub fn row_weights(&self, i: usize) -> &[f64] {
        &self.w[self.row_ptr[i]..self.row_ptr[i + 1]]
    }

    /// Weight `a_ij` (0 when there is no edge).
    pub fn weight(&self, i: usize, j: usize) -> f64 {
        let row = self.row_neighbours(i);
        match row.binary_search(&(j as u32)) {
            Ok(k) => self.row_weights(i)[k],
            Err(_) => 0.0,
        }
    }

    /// Weighted degree `l_ii = Σ_j a_ij`.
    #[inline]
    pub fn degree(&self, i: usize) -> f64 {
        self.degree[i]
    }

    /// Diagonal of `M`: `l_ii + a_i0`.
    #[inline]
    pub fn m_diag(&self, i: usize) -> f64 {
        self.degree[i] + self.leader[i]
    }

    /// The undirected edges, each once with `i < j`.
    pub fn edges(&self) -> Vec<Edge> {
        let mut out = Vec::with_capacity(self.edge_count());
        for i in 0..self.n {
            for (&j, &w) in self.row_neighbours(i).iter().zip(self.row_weights(i)) {
                if (j as usize) > i {
                    out.push(Edge::new(i, j as usize, w));
                }
            }
        }
        out
    }

    /// `out = M x` for a scalar field `x` (length n). Analysis only (the
    /// spectrum's Lanczos and Collatz–Wielandt steps): when every edge has
    /// one weight `w` it forms `M_ii x_i − w Σ_j x_j`, which rounds
    /// differently from the general `M_ii x_i − Σ_j w x_j` but within the
    /// same `γ_{k+2}` bound.
    pub fn m_mul(&self, x: &[f64], out: &mut [f64]) {
        assert_eq!(x.len(), self.n);
        assert_eq!(out.len(), self.n);
        if let Some(w) = self.uniform {
            for (i, o) in out.iter_mut().enumerate() {
                let sum: f64 = self.row_neighbours(i).iter().map(|&j| x[j as usize]).sum();
                *o = self.m_diag(i) * x[i] - w * sum;
            }
            return;
        }
        for i in 0..self.n {
            let mut acc = self.m_diag(i) * x[i];
            for (&j, &w) in self.row_neighbours(i).iter().zip(self.row_weights(i)) {
                acc -= w * x[j as usize];
            }
            out[i] = acc;
        }
    }

    /// `out = (M ⊗ I_P) x` for a field of `P`-vectors, applied per coordinate.
    pub fn m_mul_p<const P: usize>(&self, x: &[[f64; P]], out: &mut [[f64; P]]) {
        assert_eq!(x.len(), self.n);
        assert_eq!(out.len(), self.n);
        for i in 0..self.n {
            let d = self.m_diag(i);
            let mut acc = x[i].map(|v| d * v);
            for (&j, &w) in self.row_neighbours(i).iter().zip(self.row_weights(i)) {
                let xj = &x[j as usize];
                for c in 0..P {
                    acc[c] -= w * xj[c];
                }
            }
            out[i] = acc;
        }
    }

    /// Dense Laplacian `L` (analysis only: O(n²) memory).
    pub fn laplacian_dense(&self) -> Mat<f64> {
        let mut l = Mat::<f64>::zeros(self.n, self.n);
        for i in 0..self.n {
            l[(i, i)] = self.degree[i];
            for (&j, &w) in self.row_neighbours(i).iter().zip(self.row_weights(i)) {
                l[(i, j as usize)] = -w;
            }
        }
        l
    }

    /// Dense `M = L + diag(a_i0)` (analysis only: O(n²) memory).
    pub fn m_dense(&self) -> Mat<f64> {
        let mut m = self.laplacian_dense();
        for i in 0..self.n {
            m[(i, i)] += self.leader[i];
        }
        m
    }

    /// Sparse `M` in faer's column-compressed form (symmetric, both triangles).
    pub fn m_sparse(&self) -> faer::sparse::SparseColMat<usize, f64> {
        let mut trip = Vec::with_capacity(self.col.len() + self.n);
        for i in 0..self.n {
            trip.push(faer::sparse::Triplet::new(i, i, self.m_diag(i)));
            for (&j, &w) in self.row_neighbours(i).iter().zip(self.row_weights(i)) {
                trip.push(faer::sparse::Triplet::new(i, j as usize, -w));
            }
        }
        faer::sparse::SparseColMat::try_new_from_triplets(self.n, self.n, &trip)
            .expect("indices are in range by construction")
    }

    /// Connected-component label of every follower (labels `0..k`, in order
    /// of each component's smallest member) and the number of components.
    pub fn components(&self) -> (Vec<usize>, usize) {
        let mut label = vec![usize::MAX; self.n];
        let mut stack = Vec::new();
        let mut k = 0;
        for start in 0..self.n {
            if label[start] != usize::MAX {
                continue;
            }
            label[start] = k;
            stack.push(start);
            while let Some(i) = stack.pop() {
                for &j in self.row_neighbours(i) {
                    let j = j as usize;
                    if label[j] == usize::MAX {
                        label[j] = k;
                        stack.push(j);
                    }
                }
            }
            k += 1;
        }
        (label, k)
    }

    /// The connected components in which no follower has `a_i0 > 0`: their
    /// members cannot learn anything about the leader, and `M` is singular
    /// (the indicator vector of each such component is in its kernel).
    /// Each component is listed as ascending 0-based follower indices.
    pub fn components_without_leader(&self) -> Vec<Vec<usize>> {
        let (label, k) = self.components();
        let mut has_leader = vec![false; k];
        for i in 0..self.n {
            if self.leader[i] > 0.0 {
                has_leader[label[i]] = true;
            }
        }
        let mut out: Vec<Vec<usize>> = vec![Vec::new(); k];
        for i in 0..self.n {
            if !has_leader[label[i]] {
                out[label[i]].push(i);
            }
        }
        out.retain(|c| !c.is_empty());
        out
    }

    /// `true` iff `M > 0`, i.e. every component has a leader link (docs/theory.md §1).
    pub fn leader_reaches_all(&self) -> bool {
        crate::links::Reach::with_capacity(self.n).leader_reaches_all(self)
    }
}

/// Components as users read them: 1-based follower numbers, one `{…}` per
/// component, e.g. `{3, 4} {7}` (the one formatter every message uses).
pub fn format_components(components: &[Vec<usize>]) -> String {
    components
        .iter()
        .map(|c| {
            let one: Vec<String> = c.iter().map(|i| (i + 1).to_string()).collect();
            format!("{{{}}}", one.join(", "))
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The fixed topology: the graph's own links, the leader's first.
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

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> Graph {
        Graph::from_edges(
            3,
            &[Edge::new(0, 1, 1.0), Edge::new(1, 2, 2.0)],
            vec![1.0, 0.0, 0.0],
        )
        .unwrap()
    }

    #[test]
    fn validation_errors_are_typed() {
        let e = |i, j, w| Edge::new(i, j, w);
        assert!(matches!(
            Graph::from_edges(3, &[e(1, 1, 1.0)], vec![0.0; 3]),
            Err(GraphError::SelfLoop { index: 0, i: 1 })
        ));
        assert!(matches!(
            Graph::from_edges(3, &[e(0, 3, 1.0)], vec![0.0; 3]),
            Err(GraphError::OutOfRange { bad: 3, n: 3, .. })
        ));
        assert!(matches!(
            Graph::from_edges(3, &[e(0, 1, -1.0)], vec![0.0; 3]),
            Err(GraphError::BadWeight { .. })
        ));
        assert!(matches!(
            Graph::from_edges(3, &[e(0, 1, f64::NAN)], vec![0.0; 3]),
            Err(GraphError::BadWeight { .. })
        ));
        assert!(matches!(
            Graph::from_edges(3, &[e(0, 1, 1.0), e(2, 0, 1.0), e(1, 0, 3.0)], vec![0.0; 3]),
            Err(GraphError::Duplicate {
                index: 2,
                first: 0,
                ..
            })
        ));
        assert!(matches!(
            Graph::from_edges(3, &[], vec![0.0; 2]),
            Err(GraphError::LeaderLength { .. })
        ));
        assert!(matches!(
            Graph::from_edges(3, &[], vec![0.0, f64::INFINITY, 0.0]),
            Err(GraphError::BadLeaderWeight { i: 1, .. })
        ));
        assert!(matches!(
            Graph::from_edges(0, &[], vec![]),
            Err(GraphError::Empty)
        ));
    }

    #[test]
    fn sparse_and_dense_m_agree() {
        let g = tri();
        let md = g.m_dense();
        let x = [1.0, -2.0, 0.5];
        let mut y = [0.0; 3];
        g.m_mul(&x, &mut y);
        for i in 0..3 {
            let yd: f64 = (0..3).map(|j| md[(i, j)] * x[j]).sum();
            assert!((yd - y[i]).abs() < 1e-14);
        }
        // M = [[2,-1,0],[-1,3,-2],[0,-2,2]]
        assert_eq!(md[(1, 1)], 3.0);
        assert_eq!(md[(1, 2)], -2.0);
        assert_eq!(md[(0, 0)], 2.0);
        let xp = [[1.0, 0.0], [-2.0, 1.0], [0.5, 2.0]];
        let mut yp = [[0.0; 2]; 3];
        g.m_mul_p(&xp, &mut yp);
        for i in 0..3 {
            assert!((yp[i][0] - y[i]).abs() < 1e-14);
        }
    }

    #[test]
    fn components_without_leader_found() {
        let g = Graph::from_edges(
            5,
            &[Edge::new(0, 1, 1.0), Edge::new(2, 3, 1.0)],
            vec![0.0, 1.0, 0.0, 0.0, 0.0],
        )
        .unwrap();
        assert_eq!(g.components().1, 3);
        assert_eq!(g.components_without_leader(), vec![vec![2, 3], vec![4]]);
        assert!(!g.leader_reaches_all());
        assert!(tri().leader_reaches_all());
    }

    #[test]
    fn edges_round_trip() {
        let g = tri();
        let h = Graph::from_edges(3, &g.edges(), g.leader().to_vec()).unwrap();
        assert_eq!(g, h);
        assert_eq!(g.weight(2, 1), 2.0);
        assert_eq!(g.weight(0, 2), 0.0);
    }
}
