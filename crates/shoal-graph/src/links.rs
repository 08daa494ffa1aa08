//! Who hears whom, as an interface: a [`Topology`] lists the links into
//! each follower (the leader is `from = LEADER`), and
//! [`Reach::leader_reaches_all`] is the one leader-reachability search of
//! the workspace (`M > 0` iff every follower is reachable from a
//! leader-linked one, docs/theory.md §1).
//!
//! `Graph` is the fixed topology; the switching ones (law S's radius
//! neighbourhoods, law C's maintained edges) live in shoal-consensus and
//! implement the same trait.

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
/// Links are symmetric between followers (undirected graphs).
pub trait Topology: Sync {
    /// Number of followers.
    fn n(&self) -> usize;
    /// Calls `f` for every link into follower `i`, the leader's first.
    fn for_each_link<F: FnMut(Link)>(&self, i: usize, f: F);
}

/// Reusable buffers of the leader-reachability search (no allocation once
/// sized).
#[derive(Debug, Clone, Default)]
pub struct Reach {
    seen: Vec<bool>,
    stack: Vec<usize>,
}

impl Reach {
    /// Buffers for `n` followers.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            seen: vec![false; n],
            // A follower is pushed at most once per search.
            stack: Vec::with_capacity(n),
        }
    }

    /// Whether every follower is reachable from a leader-linked one along
    /// the links (a depth-first search; O(n + links)).
    pub fn leader_reaches_all<T: Topology>(&mut self, t: &T) -> bool {
        let n = t.n();
        let Self { seen, stack } = self;
        seen.clear();
        seen.resize(n, false);
        stack.clear();
        for i in 0..n {
            t.for_each_link(i, |l: Link| {
                if l.from == LEADER {
                    stack.push(i);
                }
            });
        }
        for &i in stack.iter() {
            seen[i] = true;
        }
        while let Some(i) = stack.pop() {
            t.for_each_link(i, |l: Link| {
                if l.from != LEADER && !seen[l.from as usize] {
                    seen[l.from as usize] = true;
                    stack.push(l.from as usize);
                }
            });
        }
        seen.iter().all(|&b| b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generators;
    use proptest::prelude::*;

    proptest! {
        /// The search agrees with the component labelling on random graphs.
        #[test]
        fn search_agrees_with_components(
            n in 1usize..40,
            edges in proptest::collection::vec((0usize..40, 0usize..40), 0..60),
            leaders in proptest::collection::vec(0usize..40, 0..4),
        ) {
            let mut a0 = vec![0.0; n];
            for l in leaders {
                a0[l % n] = 1.0;
            }
            let e: Vec<crate::Edge> = edges
                .into_iter()
                .map(|(i, j)| (i % n, j % n))
                .filter(|(i, j)| i != j)
                .map(|(i, j)| crate::Edge { i, j, w: 1.0 })
                .collect();
            let Ok(g) = crate::Graph::from_edges(n, &e, a0) else { return Ok(()) };
            let by_components = g.components_without_leader().is_empty();
            prop_assert_eq!(Reach::default().leader_reaches_all(&g), by_components);
        }
    }

    #[test]
    fn ring_with_one_leader_link_is_reached() {
        let g = generators::ring(6, 1.0, vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
        assert!(Reach::with_capacity(6).leader_reaches_all(&g));
        let g = generators::ring(6, 1.0, vec![0.0; 6]).unwrap();
        assert!(!Reach::default().leader_reaches_all(&g));
    }
}
