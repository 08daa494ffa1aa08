//! # shoal-graph
//!
//! Graph algebra for leader–follower consensus tracking (docs/theory.md §1, §2, §6):
//! a weighted undirected follower graph with leader links `a_i0`
//! ([`Graph`], CSR), its Laplacian `L` and `M = L + diag(a_i0)` (sparse
//! mat-vec for simulation, dense faer assembly for analysis), connected
//! components and the leader-reachability test (`M > 0` iff every component
//! has a leader link), spectra ([`spectrum`]: dense or iterative), planar
//! generators ([`generators`]), a spatial hash for radius neighbourhoods
//! ([`spatial`]) and the spectral algebra the theorem checks are built from
//! ([`algebra`]: P and Q per eigenvalue, the γ bound, ZOH radii, k₁ and k₂),
//! each analysis computed once per graph and process ([`cache`]), and the
//! Collatz–Wielandt bounds on `λ_min(M)` ([`collatz`]).
//!
//! Invariant: this crate knows nothing about vehicles, control laws (their
//! theorems live beside them, in shoal-consensus), simulation or files. Positions appear only as planar
//! points for the geometric generators.
//!
//! ## Worked example (the paper's Fig. 3 ring)
//!
//! Ring 1–2–3–4–5–1 with unit weights and leader links `a_i0 = [4, 6, 8, 10,
//! 12]` (docs/theory.md §8's reading of the paper's "k"):
//!
//! ```
//! use shoal_graph::{algebra, generators};
//! let g = generators::ring(5, 1.0, vec![4.0, 6.0, 8.0, 10.0, 12.0]).unwrap();
//! let e = shoal_graph::spectrum::extremes(&g).unwrap();
//! assert!((e.lambda_min - 5.447).abs() < 1e-3);
//! assert!((algebra::gamma_max(1.0, e.lambda_min) - 2.306).abs() < 1e-3);
//! // The paper's h = 0.3 s is not ZOH-stable at alpha = 1:
//! let h_max = algebra::max_stable_h_second_order(e.lambda_max, 1.0).unwrap();
//! assert!((h_max - 0.137).abs() < 1e-3);
//! assert!(algebra::zoh_radius_second_order(e.lambda_max, 1.0, 0.3) > 3.7);
//! ```
//!
//! λ_min(M) ≈ 5.447, λ_max(M) ≈ 14.6, γ_max(α = 1) ≈ 2.306, and the
//! largest ZOH-stable period at α = 1 is `2/λ_max ≈ 0.137 s`: at the paper's
//! `h = 0.3 s` the linear part has spectral radius ≈ 3.74 and the sampled
//! loop diverges. Shipped paper scenarios therefore pick a smaller α·λ_max
//! (see `scenarios/paper/`).

pub mod algebra;
pub mod cache;
pub mod collatz;
pub mod generators;
mod graph;
mod interval;
pub mod links;
pub mod spatial;
pub mod spectrum;

pub use graph::{format_components, Edge, Graph, GraphError};
pub use links::{Link, Reach, Topology, LEADER};
pub use spatial::SpatialGrid;
