//! Each law's commands equal its dense closed form (docs/theory.md §2) on random
//! graphs and states, to 1e-9.

use proptest::prelude::*;
use shoal_consensus::{
    connectivity_weight, sgn, Law, LawB, LawC, LawF, LawS, SignFn, SnapshotInbox, Topology,
};
use shoal_consensus::{LawA, MaintainedEdges, Message, Third};
use shoal_graph::{generators, Graph};

fn case() -> impl Strategy<Value = (Graph, Vec<[f64; 2]>, Vec<[f64; 2]>, [f64; 2], [f64; 2])> {
    (3usize..15, 0usize..20, any::<u64>()).prop_flat_map(|(n, extra, seed)| {
        let pv = proptest::collection::vec([-50.0f64..50.0, -50.0f64..50.0], n);
        let vv = proptest::collection::vec([-3.0f64..3.0, -3.0f64..3.0], n);
        let lead = proptest::collection::vec(proptest::option::weighted(0.4, 0.5f64..5.0), n);
        (
            Just((n, extra, seed)),
            pv,
            vv,
            lead,
            [-10.0f64..10.0, -10.0f64..10.0],
            [-2.0f64..2.0, -2.0f64..2.0],
        )
            .prop_map(|((n, extra, seed), p, v, lead, lp, lv)| {
                let leader = lead.into_iter().map(|l| l.unwrap_or(0.0)).collect();
                let g = generators::random_connected(n, extra, (0.3, 2.0), seed, leader).unwrap();
                (g, p, v, lp, lv)
            })
    })
}

/// `M x` per coordinate, densely.
fn dense_m(g: &Graph, x: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let m = g.m_dense();
    let n = g.n();
    (0..n)
        .map(|i| std::array::from_fn(|k| (0..n).map(|j| m[(i, j)] * x[j][k]).sum()))
        .collect()
}

fn tilde(x: &[[f64; 2]], x0: [f64; 2]) -> Vec<[f64; 2]> {
    x.iter().map(|p| [p[0] - x0[0], p[1] - x0[1]]).collect()
}

fn commands<L: Law<2>>(
    law: &L,
    g: &Graph,
    p: &[[f64; 2]],
    v: &[[f64; 2]],
    lp: [f64; 2],
    lv: [f64; 2],
) -> Vec<[f64; 2]> {
    let n = g.n();
    let mut msgs: Vec<Message<2>> = (0..n)
        .map(|i| Message {
            pos: p[i],
            vel: v[i],
            sign: [0.0; 2],
            raw: p[i],
        })
        .collect();
    let leader = Message {
        pos: lp,
        vel: lv,
        sign: [0.0; 2],
        raw: lp,
    };
    if law.uses_signs() {
        let inbox = SnapshotInbox {
            topology: g,
            msgs: &msgs,
            leader,
            third: Third::Heading,
        };
        let s: Vec<[f64; 2]> = (0..n).map(|i| law.sign(i, &inbox)).collect();
        msgs.iter_mut().zip(s).for_each(|(m, s)| m.sign = s);
    }
    let inbox = SnapshotInbox {
        topology: g,
        msgs: &msgs,
        leader,
        third: Third::Heading,
    };
    (0..n).map(|i| law.command(i, &inbox)).collect()
}

fn assert_close(a: &[[f64; 2]], b: &[[f64; 2]]) -> Result<(), TestCaseError> {
    for (x, y) in a.iter().zip(b) {
        for k in 0..2 {
            prop_assert!(
                (x[k] - y[k]).abs() <= 1e-9 * (1.0 + y[k].abs()),
                "{:?} vs {:?}",
                x,
                y
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(150))]

    #[test]
    fn law_a_dense((g, p, v, lp, lv) in case(), beta in 0.1f64..5.0) {
        let law = LawA { beta, sign: SignFn::Exact };
        let (e, ev) = (dense_m(&g, &tilde(&p, lp)), dense_m(&g, &tilde(&v, lv)));
        let want: Vec<[f64; 2]> = (0..g.n()).map(|i| std::array::from_fn(|k| -e[i][k] - beta * sgn(ev[i][k]))).collect();
        assert_close(&commands(&law, &g, &p, &v, lp, lv), &want)?;
    }

    #[test]
    fn law_b_dense((g, p, v, lp, lv) in case(), alpha in 0.1f64..3.0, beta in 0.1f64..5.0, gamma in 0.01f64..1.0) {
        let law = LawB { alpha, beta, gamma, sign: SignFn::Exact };
        let (e, ev) = (dense_m(&g, &tilde(&p, lp)), dense_m(&g, &tilde(&v, lv)));
        let want: Vec<[f64; 2]> = (0..g.n())
            .map(|i| std::array::from_fn(|k| -e[i][k] - alpha * ev[i][k] - beta * sgn(gamma * e[i][k] + ev[i][k])))
            .collect();
        assert_close(&commands(&law, &g, &p, &v, lp, lv), &want)?;
    }

    #[test]
    fn law_f_dense((g, p, v, lp, lv) in case(), alpha in 0.0f64..3.0, beta in 0.1f64..5.0) {
        let law = LawF { alpha, beta, sign: SignFn::Exact };
        let e = dense_m(&g, &tilde(&p, lp));
        let want: Vec<[f64; 2]> = (0..g.n()).map(|i| std::array::from_fn(|k| -alpha * e[i][k] - beta * sgn(e[i][k]))).collect();
        assert_close(&commands(&law, &g, &p, &v, lp, lv), &want)?;
    }

    #[test]
    fn law_s_dense((g, p, v, lp, lv) in case(), alpha in 0.1f64..3.0, beta in 0.1f64..5.0, gamma in 0.01f64..1.0) {
        let law = LawS { alpha, beta, gamma, sign: SignFn::Exact };
        let (et, vt) = (tilde(&p, lp), tilde(&v, lv));
        let z: Vec<[f64; 2]> = et.iter().zip(&vt).map(|(a, b)| [gamma * a[0] + b[0], gamma * a[1] + b[1]]).collect();
        let s: Vec<[f64; 2]> = dense_m(&g, &z).iter().map(|x| [sgn(x[0]), sgn(x[1])]).collect();
        let lin: Vec<[f64; 2]> = et.iter().zip(&vt).map(|(a, b)| [a[0] + alpha * b[0], a[1] + alpha * b[1]]).collect();
        let (ml, ms) = (dense_m(&g, &lin), dense_m(&g, &s));
        let want: Vec<[f64; 2]> = (0..g.n()).map(|i| std::array::from_fn(|k| -ml[i][k] - beta * ms[i][k])).collect();
        assert_close(&commands(&law, &g, &p, &v, lp, lv), &want)?;
    }

    #[test]
    fn law_s_boundary_layer_is_sat((g, p, v, lp, lv) in case(), eps in 0.1f64..10.0) {
        let (alpha, beta, gamma) = (1.0, 2.0, 0.5);
        let law = LawS { alpha, beta, gamma, sign: SignFn::BoundaryLayer { eps } };
        let (et, vt) = (tilde(&p, lp), tilde(&v, lv));
        let z: Vec<[f64; 2]> = et.iter().zip(&vt).map(|(a, b)| [gamma * a[0] + b[0], gamma * a[1] + b[1]]).collect();
        let s: Vec<[f64; 2]> = dense_m(&g, &z).iter().map(|x| [(x[0] / eps).clamp(-1.0, 1.0), (x[1] / eps).clamp(-1.0, 1.0)]).collect();
        let lin: Vec<[f64; 2]> = et.iter().zip(&vt).map(|(a, b)| [a[0] + alpha * b[0], a[1] + alpha * b[1]]).collect();
        let (ml, ms) = (dense_m(&g, &lin), dense_m(&g, &s));
        let want: Vec<[f64; 2]> = (0..g.n()).map(|i| std::array::from_fn(|k| -ml[i][k] - beta * ms[i][k])).collect();
        assert_close(&commands(&law, &g, &p, &v, lp, lv), &want)?;
    }

    /// Law C on its maintained edge set: −αM̂η̃ − βM̂ sgn(M̂η̃) with M̂ built
    /// from the distance-dependent weights.
    #[test]
    fn law_c_dense(pts in proptest::collection::vec([-30.0f64..30.0, -30.0f64..30.0], 3..12), alpha in 0.0f64..2.0, beta in 0.1f64..5.0) {
        let r = 25.0;
        let lp = [0.0, 0.0];
        let edges = MaintainedEdges::initial(&pts, lp, r, 2.5, 1.0, 2.0);
        let mhat = edges.graph(&pts, lp).unwrap();
        let law = LawC { alpha, beta, radius: r, sign: SignFn::Exact };
        let n = pts.len();
        let v = vec![[0.0; 2]; n];
        let mut msgs: Vec<Message<2>> = (0..n).map(|i| Message { pos: pts[i], vel: v[i], sign: [0.0; 2], raw: pts[i] }).collect();
        let leader = Message { pos: lp, vel: [0.0; 2], sign: [0.0; 2], raw: lp };
        let s: Vec<[f64; 2]> = {
            let inbox = SnapshotInbox { topology: &edges, msgs: &msgs, leader, third: Third::Heading };
            (0..n).map(|i| Law::<2>::sign(&law, i, &inbox)).collect()
        };
        msgs.iter_mut().zip(s).for_each(|(m, s)| m.sign = s);
        let inbox = SnapshotInbox { topology: &edges, msgs: &msgs, leader, third: Third::Heading };
        let got: Vec<[f64; 2]> = (0..n).map(|i| law.command(i, &inbox)).collect();
        let e = dense_m(&mhat, &tilde(&pts, lp));
        let se: Vec<[f64; 2]> = e.iter().map(|x| [sgn(x[0]), sgn(x[1])]).collect();
        let ms = dense_m(&mhat, &se);
        let want: Vec<[f64; 2]> = (0..n).map(|i| std::array::from_fn(|k| -alpha * e[i][k] - beta * ms[i][k])).collect();
        assert_close(&got, &want)?;
        // Weights: b(0) = b0 and the graph uses b(d).
        prop_assert_eq!(connectivity_weight(1.0, r, 0.0), 1.0);
        prop_assert_eq!(Topology::n(&edges), n);
    }
}
