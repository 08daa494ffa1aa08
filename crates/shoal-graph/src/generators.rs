//! Graph generators: the paper's cyclic pursuit ring, paths, stars, complete
//! graphs, k-nearest and radius (disk) graphs over planar positions, and
//! seeded random connected graphs; and the follower layouts those
//! geometric graphs are drawn over (a grid, seeded uniform positions).
//!
//! Every generator takes the leader links `a_i0` (one per follower) and a
//! uniform edge weight, and returns a validated [`Graph`]. Indices are
//! 0-based: the paper's ring 1–2–3–4–5–1 (Fig. 3) is `ring(5, …)`.

use crate::graph::{Edge, Graph, GraphError};
use crate::spatial::SpatialGrid;
use rand::{Rng, SeedableRng};

fn check_weight(w: f64) -> Result<(), GraphError> {
    if w.is_finite() && w > 0.0 {
        Ok(())
    } else {
        Err(GraphError::Generator(format!(
            "edge weight {w} must be finite and > 0"
        )))
    }
}

/// Follower positions on a square grid: `n` points, `spacing` apart (m),
/// row by row from `origin`, `⌈√n⌉` per row.
pub fn grid_layout(n: usize, spacing: f64, origin: [f64; 2]) -> Vec<[f64; 2]> {
    let side = (n as f64).sqrt().ceil() as usize;
    (0..n)
        .map(|k| {
            [
                origin[0] + spacing * (k % side) as f64,
                origin[1] + spacing * (k / side) as f64,
            ]
        })
        .collect()
}

/// Follower positions drawn uniformly in the `width × height` rectangle
/// whose lower-left corner is `origin` (seeded PCG: the same seed gives the
/// same points on any machine).
pub fn random_layout(
    n: usize,
    width: f64,
    height: f64,
    origin: [f64; 2],
    seed: u64,
) -> Vec<[f64; 2]> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            [
                origin[0] + width * rng.random::<f64>(),
                origin[1] + height * rng.random::<f64>(),
            ]
        })
        .collect()
}

/// Cycle `0–1–…–(n−1)–0` with weight `w` (cyclic pursuit, paper Fig. 3).
/// `n = 2` gives a single edge, `n = 1` no edge.
pub fn ring(n: usize, w: f64, leader: Vec<f64>) -> Result<Graph, GraphError> {
    check_weight(w)?;
    let mut edges: Vec<Edge> = (0..n.saturating_sub(1))
        .map(|i| Edge::new(i, i + 1, w))
        .collect();
    if n >= 3 {
        edges.push(Edge::new(n - 1, 0, w));
    }
    Graph::from_edges(n, &edges, leader)
}

/// Path `0–1–…–(n−1)` with weight `w`.
pub fn path(n: usize, w: f64, leader: Vec<f64>) -> Result<Graph, GraphError> {
    check_weight(w)?;
    let edges: Vec<Edge> = (0..n.saturating_sub(1))
        .map(|i| Edge::new(i, i + 1, w))
        .collect();
    Graph::from_edges(n, &edges, leader)
}

/// Star with centre `centre` joined to every other follower.
pub fn star(n: usize, centre: usize, w: f64, leader: Vec<f64>) -> Result<Graph, GraphError> {
    check_weight(w)?;
    if centre >= n {
        return Err(GraphError::Generator(format!(
            "star centre {centre} out of range (n = {n})"
        )));
    }
    let edges: Vec<Edge> = (0..n)
        .filter(|&i| i != centre)
        .map(|i| Edge::new(centre, i, w))
        .collect();
    Graph::from_edges(n, &edges, leader)
}

/// Complete graph on `n` followers.
pub fn complete(n: usize, w: f64, leader: Vec<f64>) -> Result<Graph, GraphError> {
    check_weight(w)?;
    let mut edges = Vec::with_capacity(n * n.saturating_sub(1) / 2);
    for i in 0..n {
        for j in i + 1..n {
            edges.push(Edge::new(i, j, w));
        }
    }
    Graph::from_edges(n, &edges, leader)
}

/// Disk graph: `i ~ j` iff `‖p_i − p_j‖ < r` (strict, as docs/theory.md §2's `N_i`).
/// Built with a [`SpatialGrid`], O(n) for bounded density.
pub fn radius(points: &[[f64; 2]], r: f64, w: f64, leader: Vec<f64>) -> Result<Graph, GraphError> {
    check_weight(w)?;
    if !(r.is_finite() && r > 0.0) {
        return Err(GraphError::Generator(format!(
            "radius {r} must be finite and > 0"
        )));
    }
    check_points(points)?;
    let mut grid = SpatialGrid::new();
    grid.rebuild(points, r);
    let mut edges = Vec::new();
    for (i, &p) in points.iter().enumerate() {
        grid.for_each_within(points, p, r, |j, _| {
            if j > i {
                edges.push(Edge::new(i, j, w));
            }
        });
    }
    edges.sort_unstable_by_key(|e| (e.i, e.j));
    Graph::from_edges(points.len(), &edges, leader)
}

fn check_points(points: &[[f64; 2]]) -> Result<(), GraphError> {
    for (i, p) in points.iter().enumerate() {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(GraphError::Generator(format!(
                "position of follower {i} is not finite: {p:?}"
            )));
        }
    }
    Ok(())
}

/// Symmetric k-nearest-neighbour graph: `i ~ j` iff `j` is among the `k`
/// nearest of `i` or `i` among those of `j` (ties broken by index).
/// Uses a grid whose cell grows until each point has `k` candidates.
pub fn knn(points: &[[f64; 2]], k: usize, w: f64, leader: Vec<f64>) -> Result<Graph, GraphError> {
    check_weight(w)?;
    check_points(points)?;
    let n = points.len();
    if k == 0 || k >= n.max(1) {
        return Err(GraphError::Generator(format!(
            "k = {k} must be in 1..{n} for {n} followers"
        )));
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in points {
        for c in 0..2 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(f64::MIN_POSITIVE);
    // Search radius: start at the spacing of a uniform spread, double until
    // k other points are strictly inside (the grid visits more rings of
    // cells for larger radii).
    let r0 = extent * ((k + 1) as f64 / n as f64).sqrt();
    let mut grid = SpatialGrid::new();
    grid.rebuild(points, r0);
    let mut pairs = Vec::with_capacity(n * k);
    let mut cand: Vec<(f64, usize)> = Vec::new();
    for (i, &p) in points.iter().enumerate() {
        let mut r = r0;
        loop {
            cand.clear();
            grid.for_each_within(points, p, r, |j, d2| {
                if j != i {
                    cand.push((d2, j));
                }
            });
            if cand.len() >= k || r > 4.0 * extent {
                break;
            }
            r *= 2.0;
        }
        cand.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &(_, j) in cand.iter().take(k) {
            pairs.push((i.min(j), i.max(j)));
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
    let edges: Vec<Edge> = pairs.into_iter().map(|(i, j)| Edge::new(i, j, w)).collect();
    Graph::from_edges(n, &edges, leader)
}

/// A seeded random connected graph: a random spanning tree (each follower,
/// taken in a random order, attaches to a uniformly chosen earlier one) plus
/// `extra` further distinct random edges (fewer if the graph fills up).
/// Weights are uniform in `[w_lo, w_hi]`. Same seed ⇒ same graph, on any
/// platform (PCG64).
pub fn random_connected(
    n: usize,
    extra: usize,
    (w_lo, w_hi): (f64, f64),
    seed: u64,
    leader: Vec<f64>,
) -> Result<Graph, GraphError> {
    check_weight(w_lo)?;
    check_weight(w_hi)?;
    if w_hi < w_lo {
        return Err(GraphError::Generator(format!(
            "weight range [{w_lo}, {w_hi}] is empty"
        )));
    }
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.random_range(0..=i);
        order.swap(i, j);
    }
    let weight = |rng: &mut rand_pcg::Pcg64| {
        if w_hi > w_lo {
            rng.random_range(w_lo..=w_hi)
        } else {
            w_lo
        }
    };
    let mut set = std::collections::BTreeSet::new();
    let mut edges = Vec::new();
    for k in 1..n {
        let parent = order[rng.random_range(0..k)];
        let (a, b) = (order[k].min(parent), order[k].max(parent));
        set.insert((a, b));
        edges.push(Edge::new(a, b, weight(&mut rng)));
    }
    let max_edges = n * n.saturating_sub(1) / 2;
    let target = (edges.len() + extra).min(max_edges);
    while edges.len() < target {
        let a = rng.random_range(0..n);
        let b = rng.random_range(0..n);
        if a == b {
            continue;
        }
        let key = (a.min(b), a.max(b));
        if set.insert(key) {
            edges.push(Edge::new(key.0, key.1, weight(&mut rng)));
        }
    }
    Graph::from_edges(n, &edges, leader)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_are_where_they_say_and_seeded() {
        let g = grid_layout(5, 2.0, [10.0, -1.0]);
        assert_eq!(
            g,
            vec![
                [10.0, -1.0],
                [12.0, -1.0],
                [14.0, -1.0],
                [10.0, 1.0],
                [12.0, 1.0]
            ]
        );
        let a = random_layout(50, 30.0, 20.0, [5.0, 5.0], 7);
        assert_eq!(a, random_layout(50, 30.0, 20.0, [5.0, 5.0], 7));
        assert_ne!(a, random_layout(50, 30.0, 20.0, [5.0, 5.0], 8));
        assert!(a
            .iter()
            .all(|p| (5.0..35.0).contains(&p[0]) && (5.0..25.0).contains(&p[1])));
    }

    #[test]
    fn shapes() {
        let g = ring(5, 1.0, vec![0.0; 5]).unwrap();
        assert_eq!(g.edge_count(), 5);
        assert!((0..5).all(|i| g.degree(i) == 2.0));
        assert_eq!(path(4, 1.0, vec![0.0; 4]).unwrap().edge_count(), 3);
        let s = star(6, 2, 1.5, vec![0.0; 6]).unwrap();
        assert_eq!(s.degree(2), 7.5);
        assert_eq!(complete(6, 1.0, vec![0.0; 6]).unwrap().edge_count(), 15);
        assert_eq!(ring(2, 1.0, vec![0.0; 2]).unwrap().edge_count(), 1);
        assert!(star(3, 3, 1.0, vec![0.0; 3]).is_err());
        assert!(ring(3, 0.0, vec![0.0; 3]).is_err());
    }

    #[test]
    fn radius_and_knn_on_a_line() {
        let pts: Vec<[f64; 2]> = (0..6).map(|i| [i as f64, 0.0]).collect();
        let g = radius(&pts, 1.5, 1.0, vec![0.0; 6]).unwrap();
        assert_eq!(g.edges().len(), 5);
        let g = radius(&pts, 1.0, 1.0, vec![0.0; 6]).unwrap();
        assert_eq!(
            g.edges().len(),
            0,
            "strict inequality: d = R is not an edge"
        );
        let g = knn(&pts, 2, 1.0, vec![0.0; 6]).unwrap();
        // 0:{1,2} 1:{0,2} 2:{1,3} 3:{2,4} 4:{3,5} 5:{4,3}
        let e: Vec<(usize, usize)> = g.edges().iter().map(|e| (e.i, e.j)).collect();
        assert_eq!(
            e,
            vec![(0, 1), (0, 2), (1, 2), (2, 3), (3, 4), (3, 5), (4, 5)]
        );
    }

    #[test]
    fn random_connected_is_connected_and_seeded() {
        for seed in 0..20 {
            let g = random_connected(30, 10, (0.5, 2.0), seed, vec![0.0; 30]).unwrap();
            assert_eq!(g.components().1, 1);
            assert_eq!(g.edge_count(), 39);
            assert_eq!(
                g,
                random_connected(30, 10, (0.5, 2.0), seed, vec![0.0; 30]).unwrap()
            );
        }
        let full = random_connected(5, 100, (1.0, 1.0), 1, vec![0.0; 5]).unwrap();
        assert_eq!(full.edge_count(), 10);
    }
}
