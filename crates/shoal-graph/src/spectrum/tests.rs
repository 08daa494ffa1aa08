use super::*;
use crate::generators;
use std::f64::consts::PI;

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn ring_spectrum_is_two_minus_two_cos() {
    for n in [3usize, 5, 8, 13] {
        let g = generators::ring(n, 1.0, vec![0.0; n]).unwrap();
        let ev = g
            .laplacian_dense()
            .self_adjoint_eigenvalues(Side::Lower)
            .unwrap();
        let mut want: Vec<f64> = (0..n)
            .map(|k| 2.0 - 2.0 * (2.0 * PI * k as f64 / n as f64).cos())
            .collect();
        want.sort_by(f64::total_cmp);
        for (a, b) in ev.iter().zip(&want) {
            assert!((a - b).abs() < 1e-12, "n={n}: {a} vs {b}");
        }
    }
}

#[test]
fn path_and_complete_spectra() {
    let n = 7;
    let g = generators::path(n, 1.0, vec![0.0; n]).unwrap();
    let ev = g
        .laplacian_dense()
        .self_adjoint_eigenvalues(Side::Lower)
        .unwrap();
    for (k, a) in ev.iter().enumerate() {
        let want = 2.0 - 2.0 * (PI * k as f64 / n as f64).cos();
        assert!((a - want).abs() < 1e-12);
    }
    // Complete graph K_n with every a_i0 = c: M = nI − 11ᵀ + cI,
    // eigenvalues c (once, eigenvector 1) and n + c (n − 1 times).
    let g = generators::complete(n, 1.0, vec![0.5; n]).unwrap();
    let ev = dense_eigenvalues(&g).unwrap();
    assert!((ev[0] - 0.5).abs() < 1e-12);
    assert!(ev[1..].iter().all(|v| (v - (n as f64 + 0.5)).abs() < 1e-12));
}

#[test]
fn paper_ring_worked_example() {
    let g = generators::ring(5, 1.0, vec![4.0, 6.0, 8.0, 10.0, 12.0]).unwrap();
    let e = extremes(&g).unwrap();
    assert!((e.lambda_min - 5.447).abs() < 1e-3, "{}", e.lambda_min);
    let it = extremes_iterative(&g).unwrap();
    assert!(it.min_interval.contains(e.lambda_min), "{it:?} vs {e:?}");
    assert!(it.max_interval.contains(e.lambda_max), "{it:?} vs {e:?}");
    assert!(close(it.lambda_min, e.lambda_min, 2e-9));
    assert!(close(it.lambda_max, e.lambda_max, 2e-9));
}

#[test]
fn iterative_on_a_long_path_without_dense_storage() {
    // 20 000 nodes: dense would need 3.2 GB. Path with a_i0 only at the
    // first node: λ_min is tiny (the hard case for Lanczos on σI − M)
    // and the top of the spectrum is tightly clustered (gaps ~ 1e-8).
    let n = 20_000;
    let mut leader = vec![0.0; n];
    leader[0] = 1.0;
    let g = generators::path(n, 1.0, leader).unwrap();
    let e = extremes_iterative(&g).unwrap();
    // Path with a Dirichlet end: λ_k = 2 − 2cos((2k−1)π/(2n+1)).
    let want_min = 2.0 - 2.0 * (PI / (2 * n + 1) as f64).cos();
    let want_max = 2.0 - 2.0 * ((2 * n - 1) as f64 * PI / (2 * n + 1) as f64).cos();
    // Both in their intervals, which are narrow (relative).
    assert!(e.min_interval.contains(want_min), "{e:?} vs {want_min}");
    assert!(e.max_interval.contains(want_max), "{e:?} vs {want_max}");
    assert!(e.min_interval.width() < 1e-2 * want_min, "{e:?}");
    assert!(
        e.max_interval.width() <= 1.01 * LAMBDA_MAX_REL_TOL * want_max,
        "{e:?}"
    );
}

#[test]
fn large_rings_match_the_closed_form_within_their_intervals() {
    // M = L + c·I on a ring: eigenvalues c + 2 − 2cos(2πk/n).
    for n in [10_000usize, 100_000] {
        let c = 0.5;
        let g = generators::ring(n, 1.0, vec![c; n]).unwrap();
        let e = extremes_iterative(&g).unwrap();
        let top = if n % 2 == 0 {
            4.0
        } else {
            2.0 - 2.0 * (PI * (n - 1) as f64 / n as f64).cos()
        };
        assert!(e.min_interval.contains(c), "{e:?}");
        assert!(e.max_interval.contains(c + top), "{e:?}");
        // The ring's extremes are clustered (gaps ~ (2π/n)²): within the
        // factorisation budget the intervals still meet the stated
        // accuracies.
        assert!(e.min_interval.width() < 1e-6 * c, "{e:?}");
        assert!(
            e.max_interval.width() <= 1.01 * LAMBDA_MAX_REL_TOL * (c + top),
            "{e:?}"
        );
    }
}

#[test]
fn singular_m_has_zero_lambda_min() {
    let g = generators::ring(2000, 1.0, vec![0.0; 2000]).unwrap();
    assert_eq!(extremes(&g).unwrap().lambda_min, 0.0);
    let g = generators::ring(6, 1.0, vec![0.0; 6]).unwrap();
    assert_eq!(extremes(&g).unwrap().lambda_min, 0.0);
    assert!(solve_m(&g, &[1.0; 6]).is_none());
}

#[test]
fn the_analysis_leaves_m_inverse_ones_bit_for_bit_as_solve_m_gives_it() {
    // A graph no other test uses (the cache is per process).
    let mut leader = vec![0.0; 3001];
    leader[17] = 0.75;
    leader[2500] = 1.25;
    let g = generators::random_connected(3001, 4000, (0.5, 2.0), 99, leader).unwrap();
    let direct = solve_m(&g, &vec![1.0; g.n()]).unwrap();
    let want = direct.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    extremes_iterative(&g).unwrap();
    let key = g.fingerprint();
    let left = crate::cache::peek::<Option<f64>>(&key, M_INV_ONES_MAX);
    assert_eq!(left, Some(Some(want)));
    assert_eq!(m_inv_ones_max(&g).map(f64::to_bits), Some(want.to_bits()));
}

#[test]
fn solve_m_inverts() {
    let g = generators::ring(5, 1.0, vec![4.0, 6.0, 8.0, 10.0, 12.0]).unwrap();
    let x = solve_m(&g, &[1.0; 5]).unwrap();
    let mut y = vec![0.0; 5];
    g.m_mul(&x, &mut y);
    assert!(y.iter().all(|v| (v - 1.0).abs() < 1e-12));
}
