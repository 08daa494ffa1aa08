//! The theorems of docs/theory.md §2 checked by simulation, plus the sampled-data
//! findings of docs/theory.md §6 (issue: shoal-sim).

use shoal_consensus::trajectory::{ConstantVelocity, Sinusoid};
use shoal_consensus::{CheckInput, InitialError, Theorem};
use shoal_consensus::{Formation, Law, LawA, LawB, LawC, LawF, LawS, SignFn, Trajectory};
use shoal_graph::algebra;
use shoal_graph::{generators, Graph};
use shoal_sim::{
    Engine, Frame, Observer, Plant, PointMass1, PointMass2, SimConfig, Summary, TopologySpec,
};

/// Keeps (t, ‖x‖, max planar error, λ_min, slack, ‖η̃‖) of every frame.
#[derive(Default)]
struct Trace {
    rows: Vec<(f64, f64, f64, Option<f64>, Option<f64>, f64)>,
}

impl<const P: usize> Observer<P> for Trace {
    fn record(&mut self, f: &Frame<'_, P>) {
        let max_e = f
            .agents
            .iter()
            .map(|a| a.err[0].hypot(a.err[1]))
            .fold(0.0, f64::max);
        let eta = f
            .agents
            .iter()
            .flat_map(|a| a.err)
            .map(|e| e * e)
            .sum::<f64>()
            .sqrt();
        self.rows
            .push((f.t, f.norm_x, max_e, f.lambda_min, f.min_slack, eta));
    }
}

fn run<L: Law<2>, Pl: Plant<2>>(
    law: L,
    plant: Pl,
    traj: impl Trajectory + 'static,
    topo: TopologySpec,
    init: &[([f64; 2], [f64; 2])],
    cfg: SimConfig,
) -> (Summary, Trace) {
    let engine = Engine::new(law, plant, Box::new(traj), Formation::None, topo, cfg).unwrap();
    let mut world = engine.world(init).unwrap();
    let mut trace = Trace::default();
    let s = engine.run(&mut world, &mut trace);
    (s, trace)
}

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

fn random_graph(n: usize, seed: u64) -> Graph {
    let mut s = seed;
    let mut leader = vec![0.0; n];
    for _ in 0..(1 + n / 4) {
        let i = (lcg(&mut s) * n as f64) as usize % n;
        leader[i] = 1.0 + 4.0 * lcg(&mut s);
    }
    generators::random_connected(n, n / 2, (0.5, 2.0), seed, leader).unwrap()
}

fn max_row_sum(g: &Graph) -> f64 {
    (0..g.n())
        .map(|i| 2.0 * g.degree(i) + g.leader()[i])
        .fold(0.0, f64::max)
}

/// Law B's chattering band with exact sgn held over a step `dt`:
/// after the sliding variable `z = γη̃ + ṽ` reaches zero, the sign can be
/// wrong for at most one step after each crossing, during which `ż`
/// changes by at most `(β + φ_a)·‖M‖_∞ dt` per component (the linear terms
/// are of the same order once `z ≈ 0`: we take a factor 2), so
/// `|z_i| ≤ 2(β + φ_a)‖M‖_∞ dt`. On `z ≈ 0`, `η̃̇ = −γη̃ + z` gives
/// `|η̃_i| ≤ |z|/γ` and `|ṽ_i| ≤ 2|z|`, hence
/// `‖x‖ ≤ √(np) · 2(β + φ_a)‖M‖_∞ dt · (1/γ + 2)`.
fn law_b_band(g: &Graph, beta: f64, phi_a: f64, gamma: f64, dt: f64, p: usize) -> f64 {
    ((g.n() * p) as f64).sqrt() * 2.0 * (beta + phi_a) * max_row_sum(g) * dt * (1.0 / gamma + 2.0)
}

#[test]
fn law_b_stays_under_the_theorem_bound_and_converges() {
    for seed in 1..=6u64 {
        let n = 3 + (seed as usize * 7) % 8;
        let g = random_graph(n, seed);
        let traj = Sinusoid {
            start: [0.0, 0.0],
            drift: [1.0, 0.0],
            amplitude: 5.0,
            period: 20.0,
        };
        let horizon = 30.0;
        let phi = traj.bounds(0.0, horizon, false);
        let lmin = shoal_graph::spectrum::extremes(&g).unwrap().lambda_min;
        let alpha = 2.0;
        let gamma = 0.5 * algebra::gamma_max(alpha, lmin);
        let beta = phi.phi_a + 0.5;
        let mut s = seed * 99;
        let init: Vec<([f64; 2], [f64; 2])> = (0..n)
            .map(|_| {
                (
                    [10.0 * lcg(&mut s) - 5.0, 10.0 * lcg(&mut s) - 5.0],
                    [0.0, 0.0],
                )
            })
            .collect();
        let l0 = traj.state(0.0);
        let eta: Vec<Vec<f64>> = (0..2)
            .map(|c| init.iter().map(|(p, _)| p[c] - l0.pos[c]).collect())
            .collect();
        let vel: Vec<Vec<f64>> = (0..2)
            .map(|c| init.iter().map(|(_, v)| v[c] - l0.vel[c]).collect())
            .collect();
        let dt = 1e-3;
        let law = LawB {
            alpha,
            beta,
            gamma,
            sign: SignFn::Exact,
        };
        let rep = law
            .analyse(&CheckInput {
                graph: &g,
                phi_v: phi.phi_v,
                phi_a: phi.phi_a,
                h: dt,
                initial: Some(InitialError {
                    eta: &eta,
                    vel: &vel,
                }),
                tolerance: 0.1,
                ends: None,
            })
            .unwrap();
        assert!(rep.all_hold(), "seed {seed}: {:#?}", rep.conditions);
        let (k1, k2) = (rep.figure("k1").unwrap(), rep.figure("k2").unwrap());
        let band = law_b_band(&g, beta, phi.phi_a, gamma, dt, 2);
        let cfg = SimConfig {
            duration: horizon,
            dt,
            h: dt,
            record_interval: 0.05,
            ..SimConfig::default()
        };
        let law = LawB {
            alpha,
            beta,
            gamma,
            sign: SignFn::Exact,
        };
        let (sum, trace) = run(
            law,
            PointMass2::default(),
            traj,
            TopologySpec::Fixed(g.clone()),
            &init,
            cfg,
        );
        assert!(!sum.diverged());
        for &(t, x, ..) in &trace.rows {
            let bound = k1 * (-k2 * t).exp() + band;
            assert!(
                x <= bound,
                "seed {seed} n {n}: ||x({t})|| = {x} > {bound} (k1 {k1}, k2 {k2}, band {band})"
            );
        }
        let (_, x_end, ..) = *trace.rows.last().unwrap();
        let x0 = trace.rows[0].1;
        assert!(
            x_end < 0.1 * x0,
            "seed {seed}: not converged: {x_end} of {x0}"
        );
    }
}

#[test]
fn law_f_reaches_the_band_by_the_finite_time_bound() {
    let g = generators::ring(5, 1.0, vec![4.0, 6.0, 8.0, 10.0, 12.0]).unwrap();
    let traj = ConstantVelocity {
        start: [0.0, 0.0],
        vel: [1.0, 0.5],
    };
    let (alpha, beta, phi_v) = (0.5, 3.0, 1.0);
    let init: Vec<([f64; 2], [f64; 2])> = [
        [-10.0, 5.0],
        [8.0, -3.0],
        [2.0, 12.0],
        [-6.0, -6.0],
        [4.0, 1.0],
    ]
    .iter()
    .map(|&p| (p, [0.0, 0.0]))
    .collect();
    let eta: Vec<Vec<f64>> = (0..2)
        .map(|c| init.iter().map(|(p, _)| p[c]).collect())
        .collect();
    let zeros = vec![vec![0.0; 5]; 2];
    let dt = 1e-3;
    let law = LawF {
        alpha,
        beta,
        sign: SignFn::Exact,
    };
    let rep = law
        .analyse(&CheckInput {
            graph: &g,
            phi_v,
            phi_a: 0.0,
            h: dt,
            initial: Some(InitialError {
                eta: &eta,
                vel: &zeros,
            }),
            tolerance: 0.1,
            ends: None,
        })
        .unwrap();
    assert!(rep.all_hold());
    let t_bound = rep.figure("finite_time_bound").unwrap();
    // Band: after T the sign of Mη̃ flips every step; each step moves η̃ by at
    // most (β + φ_v + α‖Mη̃‖)dt per component, so ‖Mη̃‖_∞ ≤ 2‖M‖_∞(β + φ_v)dt
    // and ‖η̃‖ ≤ √(np)‖Mη̃‖_∞/λ_min.
    let band = (10.0f64).sqrt() * 2.0 * max_row_sum(&g) * (beta + phi_v) * dt / rep.lambda_min;
    let cfg = SimConfig {
        duration: t_bound + 5.0,
        dt,
        h: dt,
        record_interval: 0.01,
        ..SimConfig::default()
    };
    let law = LawF {
        alpha,
        beta,
        sign: SignFn::Exact,
    };
    let (sum, trace) = run(law, PointMass1, traj, TopologySpec::Fixed(g), &init, cfg);
    assert!(!sum.diverged());
    let mut checked = 0;
    for &(t, _, _, _, _, x) in &trace.rows {
        if t >= t_bound {
            assert!(
                x <= band,
                "||eta~({t})|| = {x} > band {band} after T = {t_bound}"
            );
            checked += 1;
        }
    }
    assert!(checked > 100);
    // And it was far outside the band at the start.
    assert!(trace.rows[0].5 > 100.0 * band);
}

fn paper_ring() -> Graph {
    generators::ring(5, 1.0, vec![4.0, 6.0, 8.0, 10.0, 12.0]).unwrap()
}

fn fig5_init() -> Vec<([f64; 2], [f64; 2])> {
    [
        [-70.0, -200.0],
        [-25.0, -250.0],
        [-20.0, 270.0],
        [-50.0, 124.0],
        [-100.0, 300.0],
    ]
    .iter()
    .map(|&p| (p, [0.0, 0.0]))
    .collect()
}

#[test]
fn law_a_converges_for_a_constant_velocity_leader_only() {
    // Sampled law A has an undamped linear part (det Φ = 1 + h²λ/2 > 1):
    // the sign term wins only inside a basin of roughly ‖η̃‖ ≲ 4β/(hλ^{3/2}),
    // so start within it (±10 m) at a small period.
    let cfg = SimConfig {
        duration: 300.0,
        dt: 0.002,
        h: 0.002,
        record_interval: 1.0,
        ..SimConfig::default()
    };
    let init: Vec<([f64; 2], [f64; 2])> = [
        [-5.0, 8.0],
        [6.0, -2.0],
        [-3.0, -9.0],
        [9.0, 4.0],
        [0.0, 7.0],
    ]
    .iter()
    .map(|&p| (p, [0.0, 0.0]))
    .collect();
    // β = 1 m/s² is below the paper leader's φ_a = 200(2π/72)² ≈ 1.52 m/s².
    let law = LawA {
        beta: 1.0,
        sign: SignFn::Exact,
    };
    let steady = ConstantVelocity {
        start: [0.0, 0.0],
        vel: [1.0, 1.0],
    };
    let (sum, steady_trace) = run(
        law,
        PointMass2::default(),
        steady,
        TopologySpec::Fixed(paper_ring()),
        &init,
        cfg.clone(),
    );
    assert!(!sum.diverged());
    assert!(
        sum.overall.final_error < 0.05,
        "constant velocity: final error {}",
        sum.overall.final_error
    );
    // The paper's Fig. 4 leader (eqs. 43-44) accelerates: law A's theorem
    // does not apply and the error does not go to zero.
    let (sum, trace) = run(
        law,
        PointMass2::default(),
        Sinusoid::paper_43_44(),
        TopologySpec::Fixed(paper_ring()),
        &init,
        cfg,
    );
    assert!(!sum.diverged());
    let late = trace
        .rows
        .iter()
        .filter(|r| r.0 > 200.0)
        .map(|r| r.2)
        .fold(0.0, f64::max);
    let steady_late = steady_trace
        .rows
        .iter()
        .filter(|r| r.0 > 200.0)
        .map(|r| r.2)
        .fold(0.0, f64::max);
    // The forced response to the leader's acceleration is η̃ ≈ −M⁻¹𝟙 v̇_0,
    // of size φ_a · max_i(M⁻¹𝟙)_i: it persists.
    let forced = 1.523 * algebra::m_inv_row_sum_max(&paper_ring()).unwrap();
    assert!(late > 0.3 * forced, "law A with an accelerating leader should keep a residual error, got {late} (forced {forced})");
    assert!(
        steady_late < 0.2 * late && steady_late < 0.05,
        "constant-velocity leader: late error {steady_late}"
    );
}

fn fig6_init() -> Vec<([f64; 2], [f64; 2])> {
    [
        [45.29, 27.34],
        [45.67, 48.24],
        [6.392, 47.79],
        [5.0, 35.0],
        [31.62, 7.881],
    ]
    .iter()
    .map(|&p| (p, [0.0, 0.0]))
    .collect()
}

fn fig6_leader() -> Sinusoid {
    Sinusoid {
        start: [25.0, 20.0],
        ..Sinusoid::paper_45_46()
    }
}

#[test]
fn law_s_converges_with_a_large_radius_and_reports_lost_connectivity_with_a_tiny_one() {
    let cfg = SimConfig {
        duration: 200.0,
        dt: 0.01,
        h: 0.01,
        record_interval: 0.5,
        ..SimConfig::default()
    };
    let law = LawS {
        alpha: 1.0,
        beta: 8.0,
        gamma: 0.3,
        sign: SignFn::Exact,
    };
    let big = TopologySpec::Radius {
        radius: 200.0,
        b: 1.0,
        b0: 2.0,
    };
    let (sum, _) = run(
        law,
        PointMass2::default(),
        fig6_leader(),
        big,
        &fig6_init(),
        cfg.clone(),
    );
    assert!(!sum.diverged());
    let c = sum.connectivity.as_ref().unwrap();
    assert!(c.min_lambda_min.unwrap() > 0.0, "{c:?}");
    assert_eq!(c.fraction_positive_definite, Some(1.0));
    assert!(
        sum.overall.final_error < 1.0,
        "final error {}",
        sum.overall.final_error
    );
    let tiny = TopologySpec::Radius {
        radius: 5.0,
        b: 1.0,
        b0: 2.0,
    };
    let (sum, _) = run(
        law,
        PointMass2::default(),
        fig6_leader(),
        tiny,
        &fig6_init(),
        cfg,
    );
    let c = sum.connectivity.as_ref().unwrap();
    assert_eq!(c.min_lambda_min, Some(0.0));
    assert!(c.fraction_positive_definite.unwrap() < 0.1, "{c:?}");
    assert!(sum.overall.final_error > 50.0);
}

#[test]
fn law_c_on_the_fig7_setting_keeps_every_edge() {
    let dt = 0.001;
    let cfg = SimConfig {
        duration: 300.0,
        dt,
        h: dt,
        record_interval: 0.5,
        ..SimConfig::default()
    };
    let phi_v = Sinusoid::paper_43_44().bounds(0.0, 300.0, false).phi_v;
    let law = LawC {
        alpha: 0.2,
        beta: 2.0 * phi_v,
        radius: 400.0,
        sign: SignFn::Exact,
    };
    let topo = TopologySpec::Maintained {
        radius: 400.0,
        hysteresis: 40.0,
        b0: 1.0,
        b0_leader: 1.0,
    };
    let (sum, trace) = run(
        law,
        PointMass1,
        Sinusoid::paper_43_44(),
        topo,
        &fig5_init(),
        cfg,
    );
    assert!(!sum.diverged());
    let c = sum.connectivity.as_ref().unwrap();
    assert!(c.breaks.is_empty(), "{:?}", c.breaks);
    assert!(c.min_slack.unwrap() > 0.0);
    assert!(trace.rows.iter().all(|r| r.4.unwrap() > 0.0));
    // Chattering band as for law F, on M̂ at convergence (all distances 0,
    // every maintained edge at its base weight b⁰ = 1).
    let near: Vec<[f64; 2]> = vec![[0.0, 0.0]; 5];
    let edges = shoal_consensus::MaintainedEdges::initial(
        &fig5_init().iter().map(|x| x.0).collect::<Vec<_>>(),
        [0.0, 0.0],
        400.0,
        40.0,
        1.0,
        1.0,
    );
    let m_conv = edges.graph(&near, [0.0, 0.0]).unwrap();
    let lmin = shoal_graph::spectrum::extremes(&m_conv).unwrap().lambda_min;
    let band = (10.0f64).sqrt() * 2.0 * max_row_sum(&m_conv) * (law.beta + phi_v) * dt / lmin;
    let late = trace
        .rows
        .iter()
        .filter(|r| r.0 > 250.0)
        .map(|r| r.5)
        .fold(0.0, f64::max);
    assert!(
        late < band,
        "late error {late} outside the chattering band {band}"
    );
    assert!(trace.rows[0].5 > 20.0 * band);
}

#[test]
fn zoh_instability_is_reproduced_by_simulation() {
    // The paper's ring with a_i0 = [4..12] at alpha = 1: h_max = 2/λ_max ≈ 0.137 s.
    let g = paper_ring();
    let lmax = shoal_graph::spectrum::extremes(&g).unwrap().lambda_max;
    let h_max = algebra::max_stable_h_second_order(lmax, 1.0).unwrap();
    let law = LawB {
        alpha: 1.0,
        beta: 2.0,
        gamma: 1.0,
        sign: SignFn::Exact,
    };
    let leader = ConstantVelocity {
        start: [0.0, 0.0],
        vel: [1.0, 0.0],
    };
    let mk = |h: f64| SimConfig {
        duration: 400.0,
        dt: h / 10.0,
        h,
        // A whole number of steps near 1 s.
        record_interval: (1.0 / h).round().max(1.0) * h,
        divergence_bound: 1e5,
        ..SimConfig::default()
    };
    let above = 1.1 * h_max;
    let (sum, _) = run(
        law,
        PointMass2::default(),
        leader,
        TopologySpec::Fixed(g.clone()),
        &fig5_init(),
        mk(above),
    );
    assert!(sum.diverged(), "h = {above} should diverge");
    let below = 0.9 * h_max;
    let (sum, _) = run(
        law,
        PointMass2::default(),
        leader,
        TopologySpec::Fixed(g),
        &fig5_init(),
        mk(below),
    );
    assert!(!sum.diverged(), "h = {below} should not diverge");
    assert!(sum.overall.final_error < 1.0, "{}", sum.overall.final_error);
}

#[test]
fn dt_must_divide_h() {
    let r = Engine::<2, _, _>::new(
        LawB {
            alpha: 1.0,
            beta: 1.0,
            gamma: 0.1,
            sign: SignFn::Exact,
        },
        PointMass2::default(),
        Box::new(Sinusoid::paper_45_46()),
        Formation::None,
        TopologySpec::Fixed(paper_ring()),
        SimConfig {
            dt: 0.07,
            h: 0.3,
            ..SimConfig::default()
        },
    );
    assert!(matches!(
        r,
        Err(shoal_sim::SimError::DtDoesNotDivideH { .. })
    ));
}
