//! The boundary-layer ZOH analysis (docs/theory.md §10) equals the sampled map itself:
//! on random graphs, the spectral radius of a finite-difference Jacobian of
//! one ZOH sample of the laws' own `command` (and `sign`) inside the layer
//! equals the spectral radius `Theorem::check` reports in `zoh_layer`.

use proptest::prelude::*;
use shoal_consensus::{
    CheckInput, Law, LawA, LawB, LawF, LawS, Message, Order, SignFn, SnapshotInbox, Theorem, Third,
};
use shoal_graph::{generators, Graph};

/// One ZOH sample of period `h` of the followers' errors (one coordinate;
/// the leader at rest at the origin, zero offsets): a double integrator
/// for second-order laws, a single integrator for first-order ones.
fn sample<L: Law<2>>(law: &L, g: &Graph, h: f64, eta: &[f64], vel: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = g.n();
    let leader = Message {
        pos: [0.0; 2],
        vel: [0.0; 2],
        sign: [0.0; 2],
        raw: [0.0; 2],
    };
    let mut msgs: Vec<Message<2>> = (0..n)
        .map(|i| Message {
            pos: [eta[i], 0.0],
            vel: [vel[i], 0.0],
            sign: [0.0; 2],
            raw: [eta[i], 0.0],
        })
        .collect();
    if law.uses_signs() {
        let signs: Vec<[f64; 2]> = {
            let inbox = SnapshotInbox {
                topology: g,
                msgs: &msgs,
                leader,
                third: Third::Heading,
            };
            (0..n).map(|i| law.sign(i, &inbox)).collect()
        };
        for (m, s) in msgs.iter_mut().zip(signs) {
            m.sign = s;
        }
    }
    let inbox = SnapshotInbox {
        topology: g,
        msgs: &msgs,
        leader,
        third: Third::Heading,
    };
    let u: Vec<f64> = (0..n).map(|i| law.command(i, &inbox)[0]).collect();
    match law.order() {
        Order::Second => (
            (0..n)
                .map(|i| eta[i] + h * vel[i] + 0.5 * h * h * u[i])
                .collect(),
            (0..n).map(|i| vel[i] + h * u[i]).collect(),
        ),
        Order::First => ((0..n).map(|i| eta[i] + h * u[i]).collect(), vec![0.0; n]),
    }
}

/// Spectral radius of the finite-difference Jacobian of [`sample`] at the
/// consensus (inside the layer the map is linear: the differences are
/// exact to rounding).
fn jacobian_radius<L: Law<2>>(law: &L, g: &Graph, h: f64, eps: f64) -> f64 {
    let n = g.n();
    let second = law.order() == Order::Second;
    let dim = if second { 2 * n } else { n };
    let delta = 1e-6 * eps;
    let zero = vec![0.0; n];
    let mut j = faer::Mat::<f64>::zeros(dim, dim);
    for k in 0..dim {
        let (mut eta, mut vel) = (zero.clone(), zero.clone());
        if k < n {
            eta[k] = delta;
        } else {
            vel[k - n] = delta;
        }
        let (e1, v1) = sample(law, g, h, &eta, &vel);
        for i in 0..n {
            j[(i, k)] = e1[i] / delta;
            if second {
                j[(n + i, k)] = v1[i] / delta;
            }
        }
    }
    j.eigenvalues()
        .unwrap()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

fn layer_radius<T: Theorem>(law: &T, g: &Graph, h: f64) -> f64 {
    let r = law
        .check(&CheckInput {
            graph: g,
            phi_v: 1.0,
            phi_a: 0.1,
            h,
            initial: None,
            tolerance: 1.0,
            ends: None,
        })
        .unwrap();
    r.zoh_layer
        .expect("a boundary-layer law reports the layer")
        .spectral_radius
}

fn graph(n: usize, extra: usize, seed: u64) -> Graph {
    let leader = (0..n).map(|i| if i % 3 == 0 { 0.8 } else { 0.0 }).collect();
    generators::random_connected(n, extra, (0.3, 2.0), seed, leader).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn the_layer_radius_is_the_sampled_maps(
        n in 3usize..14,
        extra in 0usize..12,
        seed in any::<u64>(),
        alpha in 0.1f64..3.0,
        beta in 0.1f64..5.0,
        gamma in 0.05f64..1.0,
        eps in 0.5f64..20.0,
        h in 0.01f64..0.5,
    ) {
        let g = graph(n, extra, seed);
        let sign = SignFn::BoundaryLayer { eps };
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * a.abs().max(b.abs()).max(1.0);
        let b = LawB { alpha, beta, gamma, sign };
        let (num, formula) = (jacobian_radius(&b, &g, h, eps), layer_radius(&b, &g, h));
        prop_assert!(close(num, formula), "B: {} vs {}", num, formula);
        let s = LawS { alpha, beta, gamma, sign };
        let (num, formula) = (jacobian_radius(&s, &g, h, eps), layer_radius(&s, &g, h));
        prop_assert!(close(num, formula), "S: {} vs {}", num, formula);
        let f = LawF { alpha, beta, sign };
        let (num, formula) = (jacobian_radius(&f, &g, h, eps), layer_radius(&f, &g, h));
        prop_assert!(close(num, formula), "F: {} vs {}", num, formula);
        let a = LawA { beta, sign };
        let (num, formula) = (jacobian_radius(&a, &g, h, eps), layer_radius(&a, &g, h));
        prop_assert!(close(num, formula), "A: {} vs {}", num, formula);
    }
}
