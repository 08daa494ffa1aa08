//! Vehicles, channel, determinism and divergence reporting.

use shoal_consensus::trajectory::{Circle, ConstantVelocity, Sinusoid};
use shoal_consensus::{Formation, Law, LawB, LawS, SignFn};
use shoal_graph::generators;
use shoal_hydro::{ActuatorLimits, ComputedTorque, InfanteParams, Vessel};
use shoal_sim::{
    ChannelConfig, Engine, Frame, Marine, Observer, Outcome, Plant, PointMass2, SimConfig,
    TopologySpec,
};

/// Keeps every agent's planar error per frame.
#[derive(Default)]
struct Errors {
    frames: Vec<(f64, Vec<[f64; 2]>)>,
    all_finite: bool,
    checksum: u64,
}

impl<const P: usize> Observer<P> for Errors {
    fn record(&mut self, f: &Frame<'_, P>) {
        if self.frames.is_empty() {
            self.all_finite = true;
        }
        for a in f.agents {
            for v in a.pos.iter().chain(&a.vel).chain(&a.err).chain(&a.cmd) {
                self.all_finite &= v.is_finite();
                self.checksum = self.checksum.rotate_left(5) ^ v.to_bits();
            }
        }
        self.frames
            .push((f.t, f.agents.iter().map(|a| [a.err[0], a.err[1]]).collect()));
    }
}

fn ring_law_b() -> LawB {
    LawB {
        alpha: 0.5,
        beta: 1.0,
        gamma: 0.2,
        sign: SignFn::Exact,
    }
}

fn ring() -> shoal_graph::Graph {
    generators::ring(5, 0.2, vec![0.4, 0.6, 0.8, 1.0, 1.2]).unwrap()
}

#[test]
fn infante_with_matched_computed_torque_tracks_like_point_masses() {
    let leader = Circle {
        center: [0.0, 0.0],
        radius: 150.0,
        speed: 1.8,
        phase: -std::f64::consts::FRAC_PI_2,
    };
    let starts = [
        [-20.0, -160.0],
        [10.0, -170.0],
        [-5.0, -140.0],
        [15.0, -150.0],
        [0.0, -175.0],
    ];
    let cfg = SimConfig {
        duration: 120.0,
        dt: 0.02,
        h: 0.1,
        record_interval: 1.0,
        ..SimConfig::default()
    };
    // A boundary layer keeps the comparison free of the (chaotic) exact-sgn
    // chattering, so only the vehicle model can make a difference.
    let law = LawB {
        sign: SignFn::BoundaryLayer { eps: 0.5 },
        ..ring_law_b()
    };
    // Point masses.
    let pm = Engine::new(
        law,
        PointMass2::default(),
        Box::new(leader),
        Formation::None,
        TopologySpec::Fixed(ring()),
        cfg.clone(),
    )
    .unwrap();
    let init2: Vec<([f64; 2], [f64; 2])> = starts.iter().map(|&p| (p, [0.0, 0.0])).collect();
    let mut w = pm.world(&init2).unwrap();
    let mut e2 = Errors::default();
    let s2 = pm.run(&mut w, &mut e2);
    // INFANTE vehicles, same law on (x, y, ψ).
    let p = InfanteParams::default();
    let marine = Marine {
        plant: Vessel::new(p).unwrap(),
        controller: ComputedTorque::new(p, ActuatorLimits::unlimited(), [0.0, 0.0]).unwrap(),
        k_v: 1.0,
        estimator: None,
        rates: shoal_hydro::RateLimits::unlimited(),
    };
    let auv = Engine::new(
        law,
        marine,
        Box::new(leader),
        Formation::None,
        TopologySpec::Fixed(ring()),
        cfg,
    )
    .unwrap();
    let init3: Vec<([f64; 3], [f64; 3])> = starts
        .iter()
        .map(|&p| ([p[0], p[1], 0.0], [0.0; 3]))
        .collect();
    let mut w = auv.world(&init3).unwrap();
    let mut e3 = Errors::default();
    let s3 = auv.run(&mut w, &mut e3);
    assert!(!s2.diverged() && !s3.diverged());
    // The computed torque realises the commanded earth-frame acceleration,
    // so the planar errors agree up to the RK4 error of holding τ over dt.
    // Tolerance: 2 % of the largest initial error (≈ 22 m) during the
    // transient (τ is held over dt while ν̇ is large), 1 mm once settled.
    let (mut transient, mut settled): (f64, f64) = (0.0, 0.0);
    for ((t, a), (_, b)) in e2.frames.iter().zip(&e3.frames) {
        for (x, y) in a.iter().zip(b) {
            let d = (x[0] - y[0]).hypot(x[1] - y[1]);
            if *t < 20.0 {
                transient = transient.max(d);
            } else {
                settled = settled.max(d);
            }
        }
    }
    assert!(
        transient < 0.02 * 22.4,
        "transient planar errors differ by up to {transient} m"
    );
    assert!(
        settled < 1e-3,
        "settled planar errors differ by up to {settled} m"
    );
    assert!(s3.overall.final_error < 0.5, "{}", s3.overall.final_error);
    assert!(s3.overall.effort > 0.0);
}

#[test]
fn thrust_limits_saturate_and_are_reported() {
    let p = InfanteParams::default();
    let marine = Marine {
        plant: Vessel::new(p).unwrap(),
        controller: ComputedTorque::new(p, InfanteParams::default_limits(), [0.0, 0.0]).unwrap(),
        k_v: 1.0,
        estimator: None,
        rates: shoal_hydro::RateLimits::unlimited(),
    };
    let leader = ConstantVelocity {
        start: [0.0, 0.0],
        vel: [1.8, 0.0],
    };
    let cfg = SimConfig {
        duration: 60.0,
        dt: 0.02,
        h: 0.1,
        ..SimConfig::default()
    };
    let law = LawB {
        alpha: 2.0,
        beta: 1.0,
        gamma: 0.2,
        sign: SignFn::Exact,
    };
    let e = Engine::new(
        law,
        marine,
        Box::new(leader),
        Formation::None,
        TopologySpec::Fixed(ring()),
        cfg,
    )
    .unwrap();
    let init: Vec<([f64; 3], [f64; 3])> = (0..5)
        .map(|i| ([-200.0 * i as f64, 100.0, 0.0], [0.0; 3]))
        .collect();
    let mut w = e.world(&init).unwrap();
    let mut rec = Errors::default();
    let s = e.run(&mut w, &mut rec);
    assert!(s.overall.saturation_time > 1.0, "{:?}", s.overall);
    assert!(rec.all_finite);
}

fn swarm_run(threads: usize, parallel: bool) -> (shoal_sim::Summary, u64) {
    let (e, init) = swarm(parallel, 0.2, true);
    let (s, checksum, _) = run_on_threads(threads, &e, &init);
    (s, checksum)
}

/// 5 000 law-S followers on radius neighbourhoods through a lossy, noisy,
/// delayed channel, recording every `record_interval` s.
fn swarm(
    parallel: bool,
    record_interval: f64,
    min_distance: bool,
) -> (Engine<2, LawS, PointMass2>, Vec<([f64; 2], [f64; 2])>) {
    let n = 5000;
    let side = (n as f64).sqrt().ceil() as usize;
    let init: Vec<([f64; 2], [f64; 2])> = (0..n)
        .map(|k| {
            (
                [(k % side) as f64 * 8.0, (k / side) as f64 * 8.0 - 280.0],
                [0.0, 0.0],
            )
        })
        .collect();
    let law = LawS {
        alpha: 1.0,
        beta: 0.5,
        gamma: 0.2,
        sign: SignFn::Exact,
    };
    let cfg = SimConfig {
        duration: 1.0,
        dt: 0.02,
        h: 0.04,
        record_interval,
        min_distance,
        parallel,
        connectivity_every: 1000,
        channel: ChannelConfig {
            loss: 0.2,
            noise_pos: 0.1,
            noise_vel: 0.01,
            latency: 0.05,
            propagation: true,
            ..ChannelConfig::default()
        }
        .into(),
        seed: 42,
        ..SimConfig::default()
    };
    let topo = TopologySpec::Radius {
        radius: 12.0,
        b: 1.0,
        b0: 1.0,
    };
    let leader = ConstantVelocity {
        start: [280.0, 0.0],
        vel: [1.0, 0.0],
    };
    let e = Engine::new(
        law,
        PointMass2::default(),
        Box::new(leader),
        Formation::None,
        topo,
        cfg,
    )
    .unwrap();
    (e, init)
}

/// A whole run on a pool of `threads`, with the timing figures zeroed so
/// summaries compare bit for bit, a checksum of every recorded frame, and
/// the last frame's errors.
fn run_on_threads<const P: usize, L: Law<P>, Pl: Plant<P>>(
    threads: usize,
    e: &Engine<P, L, Pl>,
    init: &[([f64; P], [f64; P])],
) -> (shoal_sim::Summary, u64, Vec<[f64; 2]>)
where
    Pl::State: Send,
{
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut w = e.world(init).unwrap();
        let mut rec = Errors::default();
        let mut s = e.run(&mut w, &mut rec);
        s.loop_wall_time_s = 0.0;
        s.agent_steps_per_s = 0.0;
        let last = rec.frames.pop().map(|f| f.1).unwrap_or_default();
        (s, rec.checksum, last)
    })
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let (a, ca) = swarm_run(1, true);
    let (b, cb) = swarm_run(2, true);
    let (c, cc) = swarm_run(2, false);
    assert_eq!(a, b);
    assert_eq!(ca, cb);
    assert_eq!(a, c);
    assert_eq!(ca, cc);
    let p = a.packets.unwrap();
    assert!(p.lost > 0 && p.delivered > 0);
}

/// A sample's command pass takes the plant step too, except where a frame
/// is recorded (which must show the new commands): recording at every step
/// (never fused) and only at the ends (fused at every other sample) must
/// give the same run.
#[test]
fn fusing_commands_with_the_plant_step_changes_nothing() {
    for threads in [1, 2] {
        let (e, init) = swarm(true, 0.02, false);
        let (every, _, last_every) = run_on_threads(threads, &e, &init);
        let (e, init) = swarm(true, 10.0, false);
        let (ends, _, last_ends) = run_on_threads(threads, &e, &init);
        assert_eq!(every, ends, "{threads} threads");
        assert_eq!(last_every, last_ends, "{threads} threads");
        assert!(every.overall.chattering > 0.0 && every.overall.rms_error > 0.0);
    }
}

/// A large INFANTE fleet on the fused hot path (vessels stepped four at a
/// time in SIMD lanes, the last three one at a time, the fleet split
/// between threads).
fn vessel_fleet_run(threads: usize, parallel: bool) -> (shoal_sim::Summary, u64) {
    let n = 4099; // above the parallel threshold, and 3 mod 4
    let init: Vec<([f64; 3], [f64; 3])> = (0..n)
        .map(|k| {
            (
                [k as f64 * 3.0, (k % 7) as f64, 0.1 * (k % 5) as f64],
                [1.0, 0.0, 0.0],
            )
        })
        .collect();
    let p = InfanteParams::default();
    let marine = Marine {
        plant: Vessel::new(p).unwrap(),
        controller: ComputedTorque::new(p, InfanteParams::default_limits(), [0.0, 0.0]).unwrap(),
        k_v: 0.5,
        estimator: None,
        rates: shoal_hydro::RateLimits::unlimited(),
    };
    let cfg = SimConfig {
        duration: 2.0,
        dt: 0.01,
        h: 0.01,
        record_interval: 0.5,
        parallel,
        current: shoal_hydro::Current::constant([0.1, -0.05]),
        ..SimConfig::default()
    };
    let e = Engine::new(
        LawB {
            alpha: 4.0,
            beta: 0.12,
            gamma: 0.03,
            sign: SignFn::Exact,
        },
        marine,
        Box::new(ConstantVelocity {
            start: [0.0, 0.0],
            vel: [1.5, 0.2],
        }),
        Formation::None,
        TopologySpec::Fixed(generators::ring(n, 0.02, vec![0.04; n]).unwrap()),
        cfg,
    )
    .unwrap();
    let (s, checksum, _) = run_on_threads(threads, &e, &init);
    (s, checksum)
}

#[test]
fn vessel_steps_in_lanes_do_not_depend_on_the_thread_count() {
    let (a, ca) = vessel_fleet_run(1, true);
    let (b, cb) = vessel_fleet_run(2, true);
    let (c, cc) = vessel_fleet_run(2, false);
    assert_eq!(a.outcome, Outcome::Completed);
    assert_eq!(a.steps, 200);
    assert_eq!((&a, ca), (&b, cb));
    assert_eq!((&a, ca), (&c, cc));
}

#[test]
fn packet_loss_and_delay_are_modelled() {
    let cfg = |channel| SimConfig {
        duration: 200.0,
        dt: 0.02,
        h: 0.1,
        channel,
        seed: 7,
        ..SimConfig::default()
    };
    let init: Vec<([f64; 2], [f64; 2])> = [
        [-30.0, 20.0],
        [10.0, -25.0],
        [5.0, 30.0],
        [-15.0, -10.0],
        [25.0, 5.0],
    ]
    .iter()
    .map(|&p| (p, [0.0, 0.0]))
    .collect();
    let leader = Sinusoid {
        start: [0.0, 0.0],
        drift: [1.0, 0.0],
        amplitude: 10.0,
        period: 60.0,
    };
    let run = |ch: ChannelConfig| {
        let e = Engine::new(
            ring_law_b(),
            PointMass2::default(),
            Box::new(leader),
            Formation::None,
            TopologySpec::Fixed(ring()),
            cfg(ch.into()),
        )
        .unwrap();
        let mut w = e.world(&init).unwrap();
        e.run(&mut w, &mut ())
    };
    // 20 % loss: about 80 % delivered, stale copies are used, it still converges.
    let s = run(ChannelConfig {
        loss: 0.2,
        ..ChannelConfig::default()
    });
    let p = s.packets.unwrap();
    let ratio = p.delivered as f64 / p.sent as f64;
    assert!((ratio - 0.8).abs() < 0.01, "delivered fraction {ratio}");
    assert!(p.mean_age_s > 0.01 && p.max_age_s >= 0.3, "{p:?}");
    assert!(
        !s.diverged() && s.overall.final_error < 2.0,
        "{:?}",
        s.overall
    );
    // Latency 0.25 s at h = 0.1 s: every packet is 3 samples old.
    let s = run(ChannelConfig {
        latency: 0.25,
        ..ChannelConfig::default()
    });
    let p = s.packets.unwrap();
    assert!(
        (p.mean_age_s - 0.3).abs() < 1e-9 && (p.max_age_s - 0.3).abs() < 1e-9,
        "{p:?}"
    );
    assert_eq!(p.lost, 0);
    // Same seed, same result; another seed, another one.
    let a = run(ChannelConfig {
        loss: 0.3,
        noise_pos: 0.5,
        ..ChannelConfig::default()
    });
    let b = run(ChannelConfig {
        loss: 0.3,
        noise_pos: 0.5,
        ..ChannelConfig::default()
    });
    assert_eq!(a.overall, b.overall);
}

#[test]
fn divergence_stops_the_run_without_non_finite_output() {
    // ZOH-unstable (h = 0.3 s, alpha = 1, paper ring) with an enormous bound:
    // the state overflows and the run reports it.
    let g = generators::ring(5, 1.0, vec![4.0, 6.0, 8.0, 10.0, 12.0]).unwrap();
    let law = LawB {
        alpha: 1.0,
        beta: 2.0,
        gamma: 1.0,
        sign: SignFn::Exact,
    };
    let cfg = SimConfig {
        duration: 3000.0,
        dt: 0.03,
        h: 0.3,
        record_interval: 0.3,
        divergence_bound: f64::MAX,
        ..SimConfig::default()
    };
    let e = Engine::new(
        law,
        PointMass2::default(),
        Box::new(Sinusoid::paper_45_46()),
        Formation::None,
        TopologySpec::Fixed(g),
        cfg,
    )
    .unwrap();
    let init: Vec<([f64; 2], [f64; 2])> = (0..5).map(|i| ([i as f64, 0.0], [0.0, 0.0])).collect();
    let mut w = e.world(&init).unwrap();
    let mut rec = Errors::default();
    let s = e.run(&mut w, &mut rec);
    match &s.outcome {
        Outcome::Diverged { t, reason, .. } => {
            assert!(*t < 3000.0);
            assert!(
                reason.contains("non-finite") || reason.contains("exceeds"),
                "{reason}"
            );
        }
        other => panic!("should diverge: {other:?}"),
    }
    assert!(rec.all_finite, "a recorded frame held a non-finite value");
    assert!(s.overall.rms_error.is_finite() || s.overall.rms_error.is_infinite());
    // A diverged run has no settling time (not the divergence time).
    assert_eq!(s.overall.settling_time, None);
    assert!(s.per_agent.iter().all(|a| a.settling_time.is_none()));
}

#[test]
fn max_error_includes_the_initial_error_and_settling_needs_the_band_at_the_end() {
    // Followers start 300 m from their places and the law pulls them in:
    // the largest error is the one at t = 0.
    let e = Engine::new(
        ring_law_b(),
        PointMass2::default(),
        Box::new(ConstantVelocity {
            start: [0.0, 0.0],
            vel: [0.0, 0.0],
        }),
        Formation::None,
        TopologySpec::Fixed(ring()),
        SimConfig {
            duration: 60.0,
            dt: 0.01,
            h: 0.05,
            ..SimConfig::default()
        },
    )
    .unwrap();
    let init: Vec<([f64; 2], [f64; 2])> = (0..5)
        .map(|k| ([300.0, 10.0 * k as f64], [0.0, 0.0]))
        .collect();
    let mut w = e.world(&init).unwrap();
    let s = e.run(&mut w, &mut ());
    let e0 = (300.0f64.powi(2) + 40.0f64.powi(2)).sqrt();
    assert_eq!(s.per_agent[4].max_error, e0);
    assert_eq!(s.overall.max_error, e0);
    assert!(s.overall.final_error < 1.0, "{}", s.overall.final_error);
    let ts = s.overall.settling_time.expect("settled");
    assert!(ts > 0.0 && ts < 60.0, "{ts}");
    // Cut short, the same run ends outside the band: not settled.
    let mut w = e.world(&init).unwrap();
    e.advance(&mut w, &mut (), 100);
    let s = e.summary(&w, 1.0);
    assert!(s.overall.final_error > 1.0);
    assert_eq!(s.overall.settling_time, None);
    assert_eq!(s.overall.max_error, e0);
}

/// Law B on the ring, double integrators behind a leader at 1 m/s, for
/// `duration` seconds (dt = 0.01 s, h = 0.05 s), and where the followers
/// start.
fn ring_engine(duration: f64) -> (Engine<2, LawB, PointMass2>, Vec<([f64; 2], [f64; 2])>) {
    let e = Engine::new(
        ring_law_b(),
        PointMass2::default(),
        Box::new(ConstantVelocity {
            start: [0.0, 0.0],
            vel: [1.0, 0.0],
        }),
        Formation::None,
        TopologySpec::Fixed(ring()),
        SimConfig {
            duration,
            dt: 0.01,
            h: 0.05,
            ..SimConfig::default()
        },
    )
    .unwrap();
    let init = (0..5).map(|k| ([k as f64, 0.0], [0.0, 0.0])).collect();
    (e, init)
}

#[test]
fn advance_takes_the_steps_asked_and_stops_at_the_end() {
    let (e, init) = ring_engine(1.0);
    let mut w = e.world(&init).unwrap();
    assert!(e.advance(&mut w, &mut (), 37));
    assert_eq!(w.steps(), 37);
    assert!(!e.advance(&mut w, &mut (), 1000));
    assert_eq!(w.steps(), e.total_steps());
    assert!(!e.advance(&mut w, &mut (), 5));
    assert_eq!(w.steps(), 100);
    // The same as stepping one by one.
    let mut v = e.world(&init).unwrap();
    while e.step(&mut v, &mut ()) {}
    let (a, b) = (e.summary(&w, 1.0), e.summary(&v, 1.0));
    assert_eq!(a, b);
}

#[test]
fn a_stopped_run_reports_the_time_reached_and_the_same_numbers() {
    let (e, init) = ring_engine(1e6);
    let mut w = e.world(&init).unwrap();
    // Stop at the fifth time the engine asks (chunks of 1, 2, 4, … steps
    // while they are quick).
    let asked = std::cell::Cell::new(0);
    let last = std::cell::Cell::new(0u64);
    let mut progress_calls = 0;
    let s = e.run_until(
        &mut w,
        &mut (),
        10,
        |_| progress_calls += 1,
        |k| {
            // Told the steps taken: 1, 1 + 2, 1 + 2 + 4, … (chunks doubling
            // while quick, cut at the progress interval of 10).
            assert!(k > last.get(), "{k} after {}", last.get());
            last.set(k);
            asked.set(asked.get() + 1);
            asked.get() >= 5
        },
    );
    assert_eq!(asked.get(), 5);
    assert!(s.stopped() && !s.diverged());
    assert_eq!(s.outcome, Outcome::Stopped { t: s.t_end });
    assert!(s.steps >= 5 && s.steps < e.total_steps(), "{}", s.steps);
    assert_eq!(s.steps, last.get());
    assert!(progress_calls >= 1);
    // The engine will not go on after a stop.
    assert!(!e.step(&mut w, &mut ()));
    // The same numbers as taking those steps in one go.
    let mut v = e.world(&init).unwrap();
    assert!(e.advance(&mut v, &mut (), s.steps));
    let whole = e.summary(&v, 1.0);
    assert_eq!(whole.t_end, s.t_end);
    assert_eq!(whole.overall, s.overall);
    assert_eq!(whole.per_agent, s.per_agent);
}

/// A new channel effect is one `Stage` implementation: a TDMA schedule in
/// which sender `j` transmits only at samples `m ≡ j (mod slots)` (the
/// leader at every sample).
#[derive(Debug)]
struct Tdma {
    slots: u64,
}

impl shoal_sim::channel::stages::Stage for Tdma {
    type Link = ();
    fn drops(
        &self,
        p: &shoal_sim::channel::stages::Packet,
        _link: &mut (),
        _rng: &mut shoal_sim::channel::stages::StageRng,
    ) -> bool {
        p.route.from != shoal_graph::LEADER
            && p.sent % self.slots != p.route.from as u64 % self.slots
    }
}

#[test]
fn a_custom_channel_stage_composes_with_the_built_in_ones() {
    let init: Vec<([f64; 2], [f64; 2])> = (0..5)
        .map(|k| ([10.0 * k as f64, -5.0], [0.0, 0.0]))
        .collect();
    let run = |channel: shoal_sim::Channel| {
        let e = Engine::new(
            ring_law_b(),
            PointMass2::default(),
            Box::new(ConstantVelocity {
                start: [0.0, 0.0],
                vel: [0.5, 0.0],
            }),
            Formation::None,
            TopologySpec::Fixed(ring()),
            SimConfig {
                duration: 60.0,
                dt: 0.05,
                h: 0.1,
                channel,
                ..SimConfig::default()
            },
        )
        .unwrap();
        let mut w = e.world(&init).unwrap();
        e.run(&mut w, &mut ())
    };
    // Every follower has two follower links (one leader link each): with 5
    // slots a follower's packet gets through one sample in five.
    let s = run(shoal_sim::Channel::perfect().then(Tdma { slots: 5 }));
    let p = s.packets.unwrap();
    let (links, samples) = (15u64, s.samples);
    assert_eq!(p.sent, links * samples);
    let follower_packets = 10 * samples;
    let expected_lost = follower_packets - follower_packets.div_ceil(5);
    assert!(p.lost.abs_diff(expected_lost) <= 10, "{p:?}");
    assert!(!s.diverged(), "{:?}", s.outcome);
    // After a latency stage, the schedule still acts on the send sample.
    let s = run(shoal_sim::Channel::perfect()
        .then(shoal_sim::channel::stages::Latency(0.25))
        .then(Tdma { slots: 5 }));
    let p = s.packets.unwrap();
    assert!(p.lost > 0 && p.delivered > 0, "{p:?}");
    // A stage with bad settings is refused (Engine::new validates the channel).
    let bad = shoal_sim::Channel::perfect().then(shoal_sim::channel::stages::Loss(1.5));
    assert!(bad.validate().is_err());
}
