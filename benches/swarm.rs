//! Swarm scaling (issue: performance): agent-steps per second for law B on
//! a ring (double integrator), law S on a radius graph at constant density,
//! and law B with INFANTE vehicles; control every step (h = dt) and every
//! 30 steps (h = 30 dt); law S at 10⁴ with and without the safety filter.
//! Run with `cargo bench --bench swarm`; set
//! `RAYON_NUM_THREADS=1` for single-thread figures.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use shoal_consensus::trajectory::ConstantVelocity;
use shoal_consensus::{Formation, Law, LawB, LawS, SignFn};
use shoal_graph::generators;
use shoal_hydro::{ComputedTorque, InfanteParams, Vessel};
use shoal_sim::{
    Barrier, CommandFilter, Engine, Marine, Plant, PointMass2, SimConfig, TopologySpec,
};
use std::time::{Duration, Instant};

const STEPS: u64 = 60;

fn config(h_steps: u64) -> SimConfig {
    SimConfig {
        duration: 1e6,
        dt: 0.01,
        h: 0.01 * h_steps as f64,
        record_interval: 1e5,
        min_distance: false,
        connectivity_every: u64::MAX,
        ..SimConfig::default()
    }
}

fn grid<const P: usize>(n: usize, spacing: f64) -> Vec<([f64; P], [f64; P])> {
    let side = (n as f64).sqrt().ceil() as usize;
    (0..n)
        .map(|k| {
            let mut p = [0.0; P];
            p[0] = (k % side) as f64 * spacing;
            p[1] = (k / side) as f64 * spacing;
            (p, [0.0; P])
        })
        .collect()
}

fn bench_engine<const P: usize, L: Law<P> + Clone, Pl: Plant<P> + Clone>(
    c: &mut Criterion,
    group: &str,
    sizes: &[usize],
    make: impl Fn(usize) -> (L, Pl, TopologySpec, Formation, f64),
) {
    bench_engine_from(c, group, sizes, make, grid::<P>);
}

/// [`bench_engine`] from the initial states `init(n, spacing)`.
fn bench_engine_from<const P: usize, L: Law<P> + Clone, Pl: Plant<P> + Clone>(
    c: &mut Criterion,
    group: &str,
    sizes: &[usize],
    make: impl Fn(usize) -> (L, Pl, TopologySpec, Formation, f64),
    init: impl Fn(usize, f64) -> Vec<([f64; P], [f64; P])>,
) {
    let mut g = c.benchmark_group(group);
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    for &h_steps in &[1u64, 30] {
        for &n in sizes {
            g.throughput(Throughput::Elements(n as u64 * STEPS));
            g.bench_with_input(
                BenchmarkId::new(format!("h={h_steps}dt"), n),
                &n,
                |b, &n| {
                    let (law, plant, topo, formation, spacing) = make(n);
                    let engine = moving(law, plant, formation, topo, h_steps);
                    steady(b, &engine, &init(n, spacing));
                },
            );
        }
    }
    g.finish();
}

/// The engine of the scaling benches: the leader moving at (1, 0.5) m/s
/// from the origin, the control period `h_steps` plant steps.
fn moving<const P: usize, L: Law<P>, Pl: Plant<P>>(
    law: L,
    plant: Pl,
    formation: Formation,
    topology: TopologySpec,
    h_steps: u64,
) -> Engine<P, L, Pl> {
    Engine::new(
        law,
        plant,
        Box::new(ConstantVelocity {
            start: [0.0, 0.0],
            vel: [1.0, 0.5],
        }),
        formation,
        topology,
        config(h_steps),
    )
    .unwrap()
}

/// Times `STEPS` plant steps at a time in steady state, as in a long run:
/// one world advances across iterations (rebuilt, untimed, only when it
/// nears the end of its simulated duration).
fn steady<const P: usize, L: Law<P>, Pl: Plant<P>, F: CommandFilter<P>>(
    b: &mut criterion::Bencher<'_>,
    engine: &Engine<P, L, Pl, F>,
    init: &[([f64; P], [f64; P])],
) {
    let fresh = || {
        let mut w = engine.world(init).unwrap();
        engine.step(&mut w, &mut ()); // first sample: t = 0 record
        w
    };
    let mut w = fresh();
    b.iter_custom(|iters| {
        let steps = iters * STEPS;
        if w.steps() + steps >= engine.total_steps() {
            w = fresh();
        }
        let start = Instant::now();
        let go = engine.advance(&mut w, &mut (), steps);
        let took = start.elapsed();
        assert!(go, "benchmark run stopped: {:?}", w.outcome());
        took
    });
}

fn law_b_ring(c: &mut Criterion) {
    bench_engine::<2, _, _>(
        c,
        "law_b_ring_double_integrator",
        &[5, 100, 1_000, 10_000, 100_000],
        |n| {
            let g = generators::ring(n, 1.0, vec![0.5; n]).unwrap();
            let law = LawB {
                alpha: 1.0,
                beta: 0.5,
                gamma: 0.2,
                sign: SignFn::Exact,
            };
            (
                law,
                PointMass2::default(),
                TopologySpec::Fixed(g),
                Formation::None,
                5.0,
            )
        },
    );
}

fn law_s_radius(c: &mut Criterion) {
    bench_engine::<2, _, _>(
        c,
        "law_s_radius_constant_density",
        &[100, 1_000, 10_000, 100_000],
        law_s_swarm,
    );
}

/// Law S on 15 m radius neighbourhoods, `n` double integrators on a 10 m
/// grid holding it as their formation.
fn law_s_swarm(n: usize) -> (LawS, PointMass2, TopologySpec, Formation, f64) {
    let law = LawS {
        alpha: 0.5,
        beta: 0.5,
        gamma: 0.001,
        sign: SignFn::Exact,
    };
    let init = grid::<2>(n, 10.0);
    let offsets = init.iter().map(|(p, _)| [p[0], p[1]]).collect();
    let topo = TopologySpec::Radius {
        radius: 15.0,
        b: 1.0,
        b0: 1.0,
    };
    (
        law,
        PointMass2::default(),
        topo,
        Formation::new(shoal_consensus::OffsetFrame::Earth, offsets),
        10.0,
    )
}

fn law_b_infante(c: &mut Criterion) {
    bench_engine::<3, _, _>(
        c,
        "law_b_ring_infante",
        &[5, 100, 1_000, 10_000, 100_000],
        |n| {
            let g = generators::ring(n, 0.02, vec![0.04; n]).unwrap();
            let p = InfanteParams::default();
            let plant = Marine {
                plant: Vessel::new(p).unwrap(),
                controller: ComputedTorque::new(p, InfanteParams::default_limits(), [0.0, 0.0])
                    .unwrap(),
                k_v: 0.5,
                estimator: None,
                rates: shoal_hydro::RateLimits::unlimited(),
            };
            let law = LawB {
                alpha: 4.0,
                beta: 0.12,
                gamma: 0.03,
                sign: SignFn::Exact,
            };
            (law, plant, TopologySpec::Fixed(g), Formation::None, 5.0)
        },
    );
}

/// `single`: one [`Plant::step`] of every state in turn; `quad`: the same
/// states four at a time through [`Plant::step_group`] (SIMD lanes inside
/// shoal-hydro for the plants whose group is four). A second-order command, still water,
/// dt = 0.01 s.
fn bench_plant_step<const P: usize, Pl: Plant<P>>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    plant: &Pl,
    states: &[Pl::State],
    cmd: [f64; P],
) {
    g.bench_function("single", |b| {
        let mut s = states.to_vec();
        b.iter(|| {
            for x in s.iter_mut() {
                *x = plant
                    .step(x, &cmd, false, 0.01, shoal_hydro::Water::STILL)
                    .0;
            }
        })
    });
    g.bench_function("quad", |b| {
        let mut s = states.to_vec();
        let cmds = [&cmd; 4];
        b.iter(|| {
            for x in s.chunks_exact_mut(4) {
                let out = plant.step_group::<4>(
                    [&x[0], &x[1], &x[2], &x[3]],
                    cmds,
                    false,
                    0.01,
                    shoal_hydro::Water::STILL,
                );
                for (x, (next, _)) in x.iter_mut().zip(out) {
                    *x = next;
                }
            }
        })
    });
}

/// The INFANTE plant step alone (computed torque + RK4), one vehicle at a
/// time and four side by side, to separate the vehicle's cost from the
/// engine's.
fn infante_plant_step(c: &mut Criterion) {
    let p = InfanteParams::default();
    let plant = Marine {
        plant: Vessel::new(p).unwrap(),
        controller: ComputedTorque::new(p, InfanteParams::default_limits(), [0.0, 0.0]).unwrap(),
        k_v: 0.5,
        estimator: None,
        rates: shoal_hydro::RateLimits::unlimited(),
    };
    let n = 10_000;
    let states: Vec<_> = (0..n)
        .map(|k| plant.state_at([k as f64, 0.0, 1e-4 * k as f64], [1.0, 0.1, 0.01]))
        .collect();
    let cmd = [0.01, 0.02, 0.001];
    let mut g = c.benchmark_group("infante_plant_step");
    g.throughput(Throughput::Elements(n as u64));
    bench_plant_step(&mut g, &plant, &states, cmd);
    g.finish();
}

fn remus_fleet() -> shoal_sim::Torpedo {
    shoal_sim::Torpedo {
        model: shoal_hydro::Remus100::new(shoal_hydro::Remus100Params::default()).unwrap(),
        gains: shoal_hydro::PilotGains::default(),
        estimator: None,
        known_current: [0.0, 0.0],
    }
}

/// Law B with REMUS 100 (guidance, autopilots and the 6-DOF model in 3-D):
/// the target is 2×10⁶ agent-steps/s on one thread at N = 10⁴.
fn law_b_remus(c: &mut Criterion) {
    // Already moving with the leader (a torpedo at rest weaves), at its
    // depth (the bench leader has none: z = 0).
    let moving = |n: usize, spacing: f64| {
        grid::<3>(n, spacing)
            .into_iter()
            .map(|(p, _)| ([p[0], p[1], 0.0], [1.0, 0.5, 0.0]))
            .collect()
    };
    bench_engine_from::<3, _, _>(
        c,
        "law_b_ring_remus",
        &[100, 10_000],
        |n| {
            let g = generators::ring(n, 0.005, vec![0.04; n]).unwrap();
            let law = LawB {
                alpha: 10.0,
                beta: 0.05,
                gamma: 0.01,
                sign: SignFn::BoundaryLayer { eps: 1.0 },
            };
            (
                law,
                remus_fleet(),
                TopologySpec::Fixed(g),
                Formation::None,
                20.0,
            )
        },
        moving,
    );
}

/// The REMUS plant step alone (reference model, guidance, autopilots, RK4
/// of the 15-state model), one vehicle at a time and four side by side, to
/// separate the vehicle's cost from the engine's.
fn remus_plant_step(c: &mut Criterion) {
    let plant = remus_fleet();
    let n = 10_000;
    let states: Vec<_> = (0..n)
        .map(|k| Plant::<3>::state_at(&plant, [k as f64, 0.0, 20.0], [1.5, 0.1, 0.0]))
        .collect();
    let cmd = [0.01, 0.02, 0.001];
    let mut g = c.benchmark_group("remus_plant_step");
    g.throughput(Throughput::Elements(n as u64));
    bench_plant_step(&mut g, &plant, &states, cmd);
    g.finish();
}

/// The safety filter's cost (issue 30): law S on radius neighbourhoods at
/// 10⁴ double integrators, h = 10 dt, with and without the barrier filter
/// (d_s = 2 m on a 10 m grid, limit 2 m/s²: every vehicle hears its 8
/// neighbours, whose rows reach into its command box and are built and
/// checked every sample).
fn law_s_barrier(c: &mut Criterion) {
    let n = 10_000;
    let h_steps = 10;
    let build = || {
        let (law, plant, topology, formation, _) = law_s_swarm(n);
        moving(law, plant, formation, topology, h_steps)
    };
    let spacing = law_s_swarm(n).4;
    let init = grid::<2>(n, spacing);
    let engine = build();
    let barrier = Barrier {
        distance: 2.0,
        rate: 1.0,
        limit: 2.0,
        h: 0.01 * h_steps as f64,
        order: shoal_consensus::Order::Second,
        crowd: shoal_sim::Crowd::None,
        min_speed: 0.0,
    };
    let mut g = c.benchmark_group("law_s_radius_barrier");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    g.throughput(Throughput::Elements(n as u64 * STEPS));
    g.bench_function(BenchmarkId::new("unfiltered", n), |b| {
        steady(b, &engine, &init)
    });
    let filtered = engine.with_filter(barrier);
    g.bench_function(BenchmarkId::new("barrier", n), |b| {
        steady(b, &filtered, &init)
    });
    // The right-hand rule: one more test per heard neighbour, and a turn of
    // the command for the vehicles within reach (on this grid, 10 m apart
    // against a reach of 8 m beyond the gap's edge, those closing).
    let turning = build().with_filter(Barrier {
        crowd: shoal_sim::Crowd::RightHand,
        ..barrier
    });
    g.bench_function(BenchmarkId::new("barrier_right_hand", n), |b| {
        steady(b, &turning, &init)
    });
    g.finish();
}

criterion_group!(
    benches,
    law_b_ring,
    law_s_radius,
    law_b_infante,
    infante_plant_step,
    law_b_remus,
    remus_plant_step,
    law_s_barrier
);
criterion_main!(benches);
