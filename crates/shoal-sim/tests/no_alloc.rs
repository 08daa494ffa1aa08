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
