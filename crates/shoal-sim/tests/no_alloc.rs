//! The step loop does not allocate (issue: performance): a counting global
//! allocator watches 200 steps of warmed-up worlds.
#![allow(unsafe_code)] // a GlobalAlloc impl is unsafe by definition; it only forwards to System.

use shoal_consensus::trajectory::ConstantVelocity;
use shoal_consensus::{Formation, Law, LawB, LawS, SignFn};
use shoal_graph::generators;
use shoal_sim::{ChannelConfig, Engine, PointMass2, SimConfig, TopologySpec};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The counter is global: the tests take turns (another test's set-up would
/// count as this one's allocations).
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn allocations_in_steps<L: Law<2>>(
    law: L,
    topo: TopologySpec,
    channel: ChannelConfig,
    h_steps: u64,
) -> usize {
    let n = 1000; // below the parallel threshold: rayon's own bookkeeping is not ours
    let side = 32;
    let init: Vec<([f64; 2], [f64; 2])> = (0..n)
        .map(|k| {
            (
                [(k % side) as f64 * 10.0, (k / side) as f64 * 10.0],
                [0.0, 0.0],
            )
        })
        .collect();
    let offsets = init.iter().map(|(p, _)| *p).collect();
    let cfg = SimConfig {
        duration: 100.0,
        dt: 0.01,
        h: 0.01 * h_steps as f64,
        record_interval: 50.0,
        min_distance: false,
        connectivity_every: u64::MAX,
        channel: channel.into(),
        ..SimConfig::default()
    };
    let leader = ConstantVelocity {
        start: [0.0, 0.0],
        vel: [1.0, 0.0],
    };
    let e = Engine::new(
        law,
        PointMass2::default(),
        Box::new(leader),
        Formation::new(shoal_consensus::OffsetFrame::Earth, offsets),
        topo,
        cfg,
    )
    .unwrap();
    let mut w = e.world(&init).unwrap();
    // Warm-up long enough for law S's neighbour lists to have been rebuilt
    // (every ~75–150 steps here), so the buffers have their working sizes;
    // the 200 steps watched include further rebuilds.
    for _ in 0..300 {
        e.step(&mut w, &mut ());
    }
    let before = ALLOCS.load(Ordering::Relaxed);
    for _ in 0..200 {
        assert!(e.step(&mut w, &mut ()));
    }
    ALLOCS.load(Ordering::Relaxed) - before
}

#[test]
fn the_step_loop_does_not_allocate() {
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let law_b = LawB {
        alpha: 1.0,
        beta: 0.5,
        gamma: 0.1,
        sign: SignFn::Exact,
    };
    let ring = || TopologySpec::Fixed(generators::ring(1000, 1.0, vec![0.5; 1000]).unwrap());
    assert_eq!(
        allocations_in_steps(law_b, ring(), ChannelConfig::default(), 1),
        0,
        "law B, h = dt"
    );
    assert_eq!(
        allocations_in_steps(law_b, ring(), ChannelConfig::default(), 30),
        0,
        "law B, h = 30 dt"
    );
    let lossy = ChannelConfig {
        loss: 0.2,
        latency: 0.02,
        propagation: true,
        noise_pos: 0.1,
        ..ChannelConfig::default()
    };
    assert_eq!(
        allocations_in_steps(law_b, ring(), lossy, 1),
        0,
        "law B through the channel"
    );
    let law_s = LawS {
        alpha: 0.5,
        beta: 0.5,
        gamma: 0.001,
        sign: SignFn::Exact,
    };
    let radius = TopologySpec::Radius {
        radius: 15.0,
        b: 1.0,
        b0: 1.0,
    };
    assert_eq!(
        allocations_in_steps(law_s, radius, ChannelConfig::default(), 1),
        0,
        "law S on radius neighbourhoods"
    );
}

#[test]
fn the_remus_step_loop_does_not_allocate() {
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    // REMUS 100 in 3-D under law B with a DVL estimator in a tide: the
    // reference model, guidance, autopilots and RK4 carry everything in
    // fixed-size state.
    let n = 500;
    let plant = shoal_sim::Torpedo {
        model: shoal_hydro::Remus100::new(shoal_hydro::Remus100Params::default()).unwrap(),
        gains: shoal_hydro::PilotGains::default(),
        estimator: Some(shoal_hydro::DvlEstimator::new(10.0).unwrap()),
        known_current: [0.0, 0.0],
    };
    let tide = shoal_hydro::Current::new(vec![shoal_hydro::current::Part::Tidal(
        shoal_hydro::current::Tidal {
            amplitude: 0.3,
            direction: 0.5,
            period: 44_712.0,
            phase: 0.0,
        },
    )])
    .unwrap();
    let cfg = SimConfig {
        duration: 100.0,
        dt: 0.05,
        h: 1.0,
        record_interval: 50.0,
        min_distance: false,
        connectivity_every: u64::MAX,
        current: tide,
        ..SimConfig::default()
    };
    let law = LawB {
        alpha: 10.0,
        beta: 0.05,
        gamma: 0.01,
        sign: SignFn::BoundaryLayer { eps: 1.0 },
    };
    let leader = shoal_consensus::AtDepth {
        plan: Box::new(ConstantVelocity {
            start: [0.0, 0.0],
            vel: [1.5, 0.0],
        }),
        profile: shoal_consensus::DepthProfile::Constant { z: 20.0 },
    };
    let g = generators::ring(n, 0.005, vec![0.04; n]).unwrap();
    let e = Engine::<3, _, _>::new(
        law,
        plant,
        Box::new(leader),
        Formation::None,
        TopologySpec::Fixed(g),
        cfg,
    )
    .unwrap();
    let init: Vec<([f64; 3], [f64; 3])> = (0..n)
        .map(|k| {
            (
                [-10.0 * (k % 25) as f64, 10.0 * (k / 25) as f64, 20.0],
                [1.5, 0.0, 0.0],
            )
        })
        .collect();
    let mut w = e.world(&init).unwrap();
    for _ in 0..100 {
        e.step(&mut w, &mut ());
    }
    let before = ALLOCS.load(Ordering::Relaxed);
    for _ in 0..200 {
        assert!(e.step(&mut w, &mut ()));
    }
    assert_eq!(ALLOCS.load(Ordering::Relaxed) - before, 0);
}
