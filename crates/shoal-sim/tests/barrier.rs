//! The safety filter: its exact QP against an independent solver
//! (clarabel), and double integrators that keep their distance in random
//! head-on and swap encounters, measured at every `dt` (docs/theory.md §14).

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use shoal_consensus::trajectory::ConstantVelocity;
use shoal_consensus::{Formation, LawB, Order, SignFn};
use shoal_graph::generators;
use shoal_sim::projection::{Rows, Solution, MAX_ROWS};
use shoal_sim::{
    Barrier, Crowd, Engine, FilterStats, Frame, Observer, PointMass2, SimConfig, TopologySpec,
};

/// clarabel's answer to `min ‖u − u0‖²` s.t. `a_kᵀu ≤ b_k`: `None` when it
/// finds the rows infeasible.
fn clarabel<const D: usize>(u0: &[f64; D], rows: &Rows<D>) -> Option<[f64; D]> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
    };
    let p = CscMatrix::<f64>::identity(D);
    let q: Vec<f64> = u0.iter().map(|x| -x).collect();
    let m = rows.len();
    // Column-major A.
    let mut colptr = vec![0];
    let mut rowval = vec![];
    let mut nzval = vec![];
    for c in 0..D {
        for (k, r) in rows.as_slice().iter().enumerate() {
            if r.a[c] != 0.0 {
                rowval.push(k);
                nzval.push(r.a[c]);
            }
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(m, D, colptr, rowval, nzval);
    let b: Vec<f64> = rows.as_slice().iter().map(|r| r.b).collect();
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .max_iter(200)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &[NonnegativeConeT(m)], settings).unwrap();
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Some(std::array::from_fn(|c| solver.solution.x[c]))
        }
        _ => None,
    }
}

/// The KKT residual of a solution, scaled as interior-point solvers scale
/// theirs: stationarity `‖u − u0 + Σλₖaₖ‖∞ / (1 + ‖u0‖∞)`, primal
/// violation `max(aₖᵀu − bₖ, 0)`, dual `max(−λₖ, 0)`, and
/// complementarity `|λₖ(aₖᵀu − bₖ)| / (1 + ‖λ‖∞)` (nearly dependent rows
/// can need multipliers of 10⁵, whose products with a rounding-level
/// `aₖᵀu − bₖ` would otherwise measure the rounding, not the solution).
fn kkt<const D: usize>(u0: &[f64; D], rows: &Rows<D>, s: &Solution<D>) -> f64 {
    let mut station = [0.0; D];
    let lmax = s.lambda.iter().fold(0.0_f64, |m, l| m.max(l.abs()));
    let u0max = u0.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let mut worst: f64 = 0.0;
    for c in 0..D {
        station[c] = s.u[c] - u0[c];
    }
    for (k, r) in rows.as_slice().iter().enumerate() {
        let l = s.lambda[k];
        let g: f64 = (0..D).map(|c| r.a[c] * s.u[c]).sum::<f64>() - r.b;
        worst = worst
            .max(g.max(0.0))
            .max((-l).max(0.0))
            .max((l * g).abs() / (1.0 + lmax));
        for c in 0..D {
            station[c] += l * r.a[c];
        }
    }
    station
        .iter()
        .fold(worst, |w, x| w.max(x.abs() / (1.0 + u0max)))
}

fn random_rows<const D: usize>(rng: &mut Pcg64) -> ([f64; D], Rows<D>) {
    let u0: [f64; D] = std::array::from_fn(|_| rng.random_range(-3.0..3.0));
    let mut rows = Rows::<D>::default();
    let m = rng.random_range(1..=10);
    for _ in 0..m {
        let a: [f64; D] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        rows.push(a, rng.random_range(-1.0..1.5), true);
    }
    if rng.random_bool(0.5) {
        for c in 0..D {
            let mut e = [0.0; D];
            e[c] = 1.0;
            rows.push(e, 2.0, false);
            e[c] = -1.0;
            rows.push(e, 2.0, false);
        }
    }
    assert!(rows.len() <= MAX_ROWS);
    (u0, rows)
}

fn check_against_clarabel<const D: usize>(seed: u64) -> (usize, usize) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let (mut solved, mut empty) = (0, 0);
    for _ in 0..400 {
        let (u0, rows) = random_rows::<D>(&mut rng);
        let mine = rows.solve(&u0, 0.0);
        let theirs = clarabel(&u0, &rows);
        // The fallback search finds the same point as the dual method.
        match (mine, rows.exhaustive(&u0, 0.0)) {
            (Some(a), Some(b)) => {
                let gap = (0..D).map(|c| (a.u[c] - b.u[c]).abs()).fold(0.0, f64::max);
                let size = a.u.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
                assert!(gap <= 1e-9 * size, "{:?} vs exhaustive {:?}", a.u, b.u);
            }
            (None, None) => {}
            (a, b) => panic!("solve {a:?}, exhaustive {b:?}"),
        }
        match (mine, theirs) {
            (Some(s), Some(u)) => {
                let r = kkt(&u0, &rows, &s);
                assert!(
                    r <= 1e-8,
                    "KKT residual {r:e}: {u0:?} {:?}",
                    rows.as_slice()
                );
                let gap = (0..D).map(|c| (s.u[c] - u[c]).abs()).fold(0.0, f64::max);
                let size = s.u.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
                assert!(gap <= 1e-6 * size, "{:?} vs clarabel {u:?}", s.u);
                solved += 1;
            }
            (None, None) => empty += 1,
            (a, b) => panic!("exact {a:?}, clarabel {b:?}: {u0:?} {:?}", rows.as_slice()),
        }
    }
    (solved, empty)
}

#[test]
fn the_exact_qp_meets_kkt_and_agrees_with_clarabel_in_2d_and_3d() {
    let (s2, e2) = check_against_clarabel::<2>(1);
    let (s3, e3) = check_against_clarabel::<3>(2);
    // Both kinds of instance occur, and most are solvable.
    assert!(s2 >= 100 && s3 >= 100, "{s2} {s3}");
    assert!(e2 + e3 > 0, "no empty instance drawn");
}

/// The least distance between any two followers at every recorded `dt`.
#[derive(Default)]
struct Closest {
    least: f64,
    at: f64,
    final_err: f64,
}

impl Observer<2> for Closest {
    fn record(&mut self, f: &Frame<'_, 2>) {
        let a = f.agents;
        for i in 0..a.len() {
            for j in i + 1..a.len() {
                let d = ((a[i].pos[0] - a[j].pos[0]).powi(2) + (a[i].pos[1] - a[j].pos[1]).powi(2))
                    .sqrt();
                if d < self.least {
                    self.least = d;
                    self.at = f.t;
                }
            }
        }
        self.final_err = a
            .iter()
            .map(|r| (r.err[0].powi(2) + r.err[1].powi(2)).sqrt())
            .fold(0.0, f64::max);
    }
}

/// `n` double integrators on a circle of radius `r`, angles jittered by
/// `jitter` rad, each sent to the antipode of its start (`n = 2`: head on);
/// law B on a complete graph, leader at rest at the centre.
fn swap(
    n: usize,
    r: f64,
    jitter: &[f64],
    h: f64,
    filter: Option<Barrier>,
) -> (Closest, Option<FilterStats>) {
    let starts: Vec<[f64; 2]> = (0..n)
        .map(|k| {
            let th = std::f64::consts::TAU * k as f64 / n as f64 + jitter[k % jitter.len()];
            [r * th.cos(), r * th.sin()]
        })
        .collect();
    let offsets: Vec<[f64; 3]> = starts.iter().map(|p| [-p[0], -p[1], 0.0]).collect();
    let engine = Engine::new(
        LawB {
            alpha: 2.0,
            beta: 0.05,
            gamma: 0.3,
            sign: SignFn::BoundaryLayer { eps: 1.0 },
        },
        PointMass2::default(),
        Box::new(ConstantVelocity {
            start: [0.0, 0.0],
            vel: [0.0, 0.0],
        }),
        Formation::Earth(offsets),
        TopologySpec::Fixed(generators::complete(n, 0.05, vec![0.5; n]).unwrap()),
        SimConfig {
            duration: 80.0,
            dt: h / 5.0,
            h,
            record_interval: h / 5.0,
            ..SimConfig::default()
        },
    )
    .unwrap();
    let init: Vec<_> = starts.iter().map(|p| (*p, [0.0, 0.0])).collect();
    let mut c = Closest {
        least: f64::INFINITY,
        ..Closest::default()
    };
    let stats = match filter {
        None => {
            let mut w = engine.world(&init).unwrap();
            engine.run(&mut w, &mut c);
            None
        }
        Some(b) => {
            let e = engine.with_filter(b);
            let mut w = e.world(&init).unwrap();
            e.run(&mut w, &mut c).filter
        }
    };
    (c, stats)
}

fn barrier(h: f64) -> Barrier {
    Barrier {
        distance: 2.0,
        rate: 0.5,
        limit: 1.0,
        h,
        order: Order::Second,
        crowd: Crowd::None,
        min_speed: 0.0,
    }
}

/// The same with the right-hand rule.
fn right_hand(h: f64) -> Barrier {
    Barrier {
        crowd: Crowd::RightHand,
        ..barrier(h)
    }
}

#[test]
fn without_the_filter_a_swap_collides_and_with_it_four_keep_their_distance() {
    let (plain, _) = swap(4, 15.0, &[0.0], 0.1, None);
    assert!(plain.least < 0.5, "{}", plain.least);
    let (kept, f) = swap(4, 15.0, &[0.013, -0.02, 0.031], 0.1, Some(barrier(0.1)));
    let f = f.unwrap();
    assert!(
        kept.least >= 2.0 - 2.0 * 0.01,
        "{} at {}",
        kept.least,
        kept.at
    );
    assert!(f.changed > 0 && f.infeasible == 0, "{f:?}");
    // Every vehicle reaches its antipode: no deadlock.
    assert!(kept.final_err < 0.5, "{}", kept.final_err);
}

#[test]
fn an_eight_vehicle_swap_keeps_its_distance_and_deadlocks() {
    // Eight meeting at the centre: some samples have no command meeting
    // every row (a vehicle squeezed between two closing on it); the rows
    // relaxed by the least slack still keep the pairs apart, but the
    // vehicles stop short of their goals, blocking one another (a
    // deadlock: the barrier keeps pairs apart, not the formation).
    let (plain, _) = swap(8, 15.0, &[0.0], 0.1, None);
    let (kept, f) = swap(8, 15.0, &[0.013, -0.02, 0.031], 0.1, Some(barrier(0.1)));
    let f = f.unwrap();
    assert!(plain.least < 0.5, "{}", plain.least);
    assert!(f.infeasible > 0 && f.max_slack > 0.0, "{f:?}");
    assert!(kept.least >= 2.0 - 2.0 * 0.01, "{}", kept.least);
    assert!(kept.final_err > 5.0, "{}", kept.final_err);
}

#[test]
fn a_twenty_vehicle_swap_is_beyond_the_plain_filter_and_says_so() {
    // Twenty meeting at the centre of a 30 m circle without a crowd rule:
    // the squeeze is everywhere, thousands of samples are infeasible, pairs
    // pass closer than d_s and the vehicles stop short of their goals (a
    // deadlock; docs/theory.md §14).
    let jitter = [0.013, -0.02, 0.031, 0.007];
    let (plain, _) = swap(20, 30.0, &jitter, 0.1, None);
    let (kept, f) = swap(20, 30.0, &jitter, 0.1, Some(barrier(0.1)));
    let f = f.unwrap();
    assert!(f.infeasible > 1000, "{f:?}");
    assert!(
        kept.least > plain.least && kept.least < 2.0,
        "{} vs {}",
        kept.least,
        plain.least
    );
    assert!(kept.final_err > 10.0, "{}", kept.final_err);
}

#[test]
fn with_the_right_hand_rule_crowds_swap_keeping_their_distance() {
    // The swaps the plain filter deadlocks in or cannot keep apart: eight
    // on a 15 m circle, twenty and thirty on a 30 m one. Turning right
    // makes the meeting a roundabout: every vehicle reaches its antipode,
    // no sample is infeasible, no pair comes within d_s.
    let jitter = [0.013, -0.02, 0.031, 0.007];
    for (n, r) in [(8, 15.0), (20, 30.0), (30, 30.0)] {
        let (kept, f) = swap(n, r, &jitter, 0.1, Some(right_hand(0.1)));
        let f = f.unwrap();
        assert_eq!(f.infeasible, 0, "{n}: {f:?}");
        assert!(kept.least >= 2.0, "{n}: {} at {}", kept.least, kept.at);
        assert!(kept.final_err < 0.5, "{n}: {}", kept.final_err);
    }
    // Without jitter (exact antipodes, every vehicle aimed at the centre)
    // the rule breaks the symmetry the same way.
    let (kept, f) = swap(20, 30.0, &[0.0], 0.1, Some(right_hand(0.1)));
    assert_eq!(f.unwrap().infeasible, 0);
    assert!(
        kept.least >= 2.0 && kept.final_err < 0.5,
        "{} {}",
        kept.least,
        kept.final_err
    );
}

#[test]
fn fifty_on_a_thirty_metre_circle_are_too_many_even_turning_right() {
    // 3.8 m apart at the start, a ring of fifty at the centre cannot
    // circulate: infeasible samples, a deadlock; the relaxed rows still
    // keep the sampled-data margin.
    let jitter = [0.013, -0.02, 0.031, 0.007];
    let (kept, f) = swap(50, 30.0, &jitter, 0.1, Some(right_hand(0.1)));
    let f = f.unwrap();
    assert!(f.infeasible > 1000, "{f:?}");
    assert!(kept.least >= 2.0 - 2.0 * 0.01, "{}", kept.least);
    assert!(kept.final_err > 10.0, "{}", kept.final_err);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Random swaps and head-on pairs of 2–4 vehicles, periods
    /// 0.05–0.5 s, acceleration limit 1 m/s²: no sample is infeasible, and
    /// the least distance at every `dt` is at least `d_s − 2·limit·h²`
    /// (the documented sampled-data margin, measured: the filter keeps
    /// `d_s + limit·h²` at the samples).
    #[test]
    fn double_integrators_with_the_filter_keep_the_safety_distance(
        n in 2usize..=4,
        r in 8.0f64..20.0,
        jitter in proptest::collection::vec(-0.2f64..0.2, 1..4),
        h in prop_oneof![Just(0.05), Just(0.1), Just(0.2), Just(0.5)],
    ) {
        let (c, f) = swap(n, r, &jitter, h, Some(barrier(h)));
        let f = f.unwrap();
        prop_assert_eq!(f.infeasible, 0);
        prop_assert!(c.least >= 2.0 - 2.0 * h * h, "least {} at t = {}", c.least, c.at);
    }

    /// Random swaps of 2–30 vehicles with the right-hand rule (the
    /// circle at least n metres across, the angles jittered by up to a
    /// fifth of their spacing), periods 0.05–0.5 s: the least distance at
    /// every `dt` is at least `d_s − 2·limit·h²`.
    #[test]
    fn crowds_with_the_right_hand_rule_keep_the_safety_distance(
        n in 2usize..=30,
        spread in 0.0f64..1.0,
        jitter in proptest::collection::vec(-0.2f64..0.2, 1..4),
        h in prop_oneof![Just(0.05), Just(0.1), Just(0.2), Just(0.5)],
    ) {
        let r = (n as f64).max(8.0) + spread * (30.0 - (n as f64).max(8.0));
        let step = (std::f64::consts::TAU / n as f64).min(1.0);
        let jitter: Vec<f64> = jitter.iter().map(|j| j * step).collect();
        let (c, _) = swap(n, r, &jitter, h, Some(right_hand(h)));
        prop_assert!(c.least >= 2.0 - 2.0 * h * h, "least {} at t = {}", c.least, c.at);
    }
}
