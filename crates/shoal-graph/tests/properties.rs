//! Property tests over random graphs and leader links (docs/theory.md §1, §2, §6).

use proptest::prelude::*;
use shoal_graph::algebra::{self, dense_extremes, p_dense, q_dense};
use shoal_graph::{generators, spectrum, Edge, Graph};

/// A random graph on 2..=24 followers: a random edge subset (possibly
/// disconnected) with weights in [0.2, 3] and sparse random leader links.
fn any_graph() -> impl Strategy<Value = Graph> {
    (2usize..=24)
        .prop_flat_map(|n| {
            let pairs = n * (n - 1) / 2;
            (
                Just(n),
                proptest::collection::vec(proptest::option::weighted(0.15, 0.2f64..3.0), pairs),
                proptest::collection::vec(proptest::option::weighted(0.2, 0.1f64..5.0), n),
            )
        })
        .prop_map(|(n, ws, ls)| {
            let mut edges = Vec::new();
            let mut k = 0;
            for i in 0..n {
                for j in i + 1..n {
                    if let Some(w) = ws[k] {
                        edges.push(Edge::new(i, j, w));
                    }
                    k += 1;
                }
            }
            let leader = ls.into_iter().map(|l| l.unwrap_or(0.0)).collect();
            Graph::from_edges(n, &edges, leader).unwrap()
        })
}

/// A connected random graph whose leader reaches everyone.
fn pd_graph() -> impl Strategy<Value = Graph> {
    (2usize..=40, 0usize..30, any::<u64>(), 0.1f64..10.0).prop_map(|(n, extra, seed, a0)| {
        let mut leader = vec![0.0; n];
        leader[(seed as usize) % n] = a0;
        generators::random_connected(n, extra, (0.3, 2.0), seed, leader).unwrap()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// M > 0 ⇔ every component has a leader link.
    #[test]
    fn m_positive_definite_iff_leader_reaches_every_component(g in any_graph()) {
        let ev = spectrum::dense_eigenvalues(&g).unwrap();
        let reaches = g.components_without_leader().is_empty();
        // M is PSD; singular exactly when some component lacks a leader link.
        prop_assert!(ev[0] > -1e-9);
        if reaches {
            prop_assert!(ev[0] > 1e-9, "lambda_min = {}", ev[0]);
            prop_assert!(g.m_dense().llt(faer::Side::Lower).is_ok());
        } else {
            prop_assert!(ev[0].abs() < 1e-9, "lambda_min = {}", ev[0]);
        }
    }

    /// P > 0 ⇔ γ < √λ_min, from the formulas and from dense P (just inside
    /// and just outside the bound).
    #[test]
    fn p_positive_definite_iff_gamma_below_sqrt_lambda_min(g in pd_graph(), side in prop::bool::ANY) {
        let lmin = spectrum::extremes(&g).unwrap().lambda_min;
        let gamma = lmin.sqrt() * if side { 0.98 } else { 1.02 };
        let (pd_min, _) = dense_extremes(&p_dense(&g, gamma)).unwrap();
        let spec = algebra::SpectralData::of(&g).unwrap();
        let (formula_min, _) = spec.range_of(|l| algebra::p_lambda(l, gamma).0);
        prop_assert_eq!(pd_min > 0.0, side, "dense lambda_min(P) = {}", pd_min);
        prop_assert_eq!(formula_min > 0.0, side);
        prop_assert!((pd_min - formula_min).abs() <= 1e-8 * (1.0 + formula_min.abs()));
    }

    /// Q > 0 ⇔ γ < 4αλ_min/(4 + α²λ_min) (just inside and just outside).
    #[test]
    fn q_positive_definite_iff_gamma_below_q_bound(g in pd_graph(), alpha in 0.05f64..5.0, side in prop::bool::ANY) {
        let lmin = spectrum::extremes(&g).unwrap().lambda_min;
        let bound = 4.0 * alpha * lmin / (4.0 + alpha * alpha * lmin);
        let gamma = bound * if side { 0.98 } else { 1.02 };
        let (qd_min, _) = dense_extremes(&q_dense(&g, alpha, gamma)).unwrap();
        let spec = algebra::SpectralData::of(&g).unwrap();
        let (formula_min, _) = spec.range_of(|l| algebra::q_lambda(l, alpha, gamma).0);
        prop_assert_eq!(qd_min > 0.0, side, "dense lambda_min(Q) = {}", qd_min);
        prop_assert_eq!(formula_min > 0.0, side);
        prop_assert!((qd_min - formula_min).abs() <= 1e-7 * (1.0 + formula_min.abs()));
    }

    /// The ZOH spectral radius is < 1 just below the reported largest stable
    /// h and > 1 just above, for both orders.
    #[test]
    fn zoh_radius_crosses_one_at_max_stable_h(g in pd_graph(), alpha in 0.05f64..4.0) {
        let spec = algebra::SpectralData::of(&g).unwrap();
        let lmax = spec.extremes.lambda_max;
        let h2 = algebra::max_stable_h_second_order(lmax, alpha).unwrap();
        let (_, below) = spec.range_of(|l| algebra::zoh_radius_second_order(l, alpha, h2 * 0.999));
        let (_, above) = spec.range_of(|l| algebra::zoh_radius_second_order(l, alpha, h2 * 1.001));
        prop_assert!(below < 1.0, "rho(0.999 h_max) = {}", below);
        prop_assert!(above > 1.0, "rho(1.001 h_max) = {}", above);
        let h1 = algebra::max_stable_h_first_order(lmax, alpha).unwrap();
        let (_, below) = spec.range_of(|l| algebra::zoh_radius_first_order(l, alpha, h1 * 0.999));
        let (_, above) = spec.range_of(|l| algebra::zoh_radius_first_order(l, alpha, h1 * 1.001));
        prop_assert!(below < 1.0 && above > 1.0);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Dense λ_min and λ_max lie in the iterative method's intervals, which
    /// are narrow, on random sparse graphs of up to 2000 nodes (few leader
    /// links: small λ_min, the hard case).
    #[test]
    fn dense_extremes_lie_in_the_iterative_intervals(n in 50usize..2000, extra in 0usize..2000, seed in any::<u64>(), links in 1usize..6) {
        let mut leader = vec![0.0; n];
        for k in 0..links {
            leader[(seed as usize).wrapping_add(k * 7919) % n] = 0.5 + k as f64;
        }
        let g = generators::random_connected(n, extra, (0.5, 2.0), seed, leader).unwrap();
        let ev = spectrum::dense_eigenvalues(&g).unwrap();
        let it = spectrum::extremes_iterative(&g).unwrap();
        prop_assert!(it.min_interval.contains(ev[0]), "{:?} vs {}", it.min_interval, ev[0]);
        prop_assert!(it.max_interval.contains(ev[n - 1]), "{:?} vs {}", it.max_interval, ev[n - 1]);
        // The stated accuracies (plus the rounding allowance, far smaller).
        prop_assert!(it.min_interval.width() <= 1e-6 * ev[0], "{:?}", it.min_interval);
        prop_assert!(it.max_interval.width() <= 1.01 * spectrum::LAMBDA_MAX_REL_TOL * ev[n - 1], "{:?}", it.max_interval);
    }
}

/// A close pair at the top of the spectrum (16.893, 16.964): λ_max's
/// Lanczos seed converges to the second of the pair with a small residual,
/// so the first test above it is not beyond λ_max; the rescue tests still
/// bring the interval to the stated accuracy (it was 7× too wide).
#[test]
fn a_misleading_lambda_max_seed_is_rescued() {
    let (n, seed) = (1001, 9_520_979_130_752_544_128u64);
    let mut leader = vec![0.0; n];
    for k in 0..4 {
        leader[(seed as usize).wrapping_add(k * 7919) % n] = 0.5 + k as f64;
    }
    let g = generators::random_connected(n, 410, (0.5, 2.0), seed, leader).unwrap();
    let ev = spectrum::dense_eigenvalues(&g).unwrap();
    assert!(
        ev[n - 1] - ev[n - 2] < 0.1,
        "the pair this test is about: {:?}",
        &ev[n - 2..]
    );
    let it = spectrum::extremes_iterative(&g).unwrap();
    assert!(
        it.max_interval.contains(ev[n - 1]),
        "{:?} vs {}",
        it.max_interval,
        ev[n - 1]
    );
    assert!(
        it.max_interval.width() <= 1.01 * spectrum::LAMBDA_MAX_REL_TOL * ev[n - 1],
        "{:?}",
        it.max_interval
    );
}
