//! The command-filter step: `()` changes nothing, a rate limit bounds the
//! held command's change per sample and is counted, and a filter reads only
//! what its vehicle has heard.

use shoal_consensus::trajectory::ConstantVelocity;
use shoal_consensus::{Formation, Inbox, LawB, SignFn};
use shoal_graph::generators;
use shoal_sim::{
    CommandFilter, Engine, FilterInput, Filtered, Frame, Observer, PointMass2, RateLimit,
    SimConfig, Summary, TopologySpec,
};

fn engine() -> Engine<2, LawB, PointMass2> {
    Engine::new(
        LawB {
            alpha: 0.5,
            beta: 1.0,
            gamma: 0.2,
            sign: SignFn::Exact,
        },
        PointMass2::default(),
        Box::new(ConstantVelocity {
            start: [0.0, 0.0],
            vel: [0.5, 0.0],
        }),
        Formation::None,
        TopologySpec::Fixed(generators::ring(5, 0.2, vec![0.4, 0.6, 0.8, 1.0, 1.2]).unwrap()),
        SimConfig {
            duration: 30.0,
            dt: 0.05,
            h: 0.1,
            record_interval: 0.1,
            ..SimConfig::default()
        },
    )
    .unwrap()
}

fn init() -> Vec<([f64; 2], [f64; 2])> {
    (0..5)
        .map(|k| ([10.0 * k as f64 - 20.0, -15.0], [0.0, 0.0]))
        .collect()
}

/// The held commands at every recorded sample.
#[derive(Default)]
struct Commands(Vec<Vec<[f64; 2]>>);

impl Observer<2> for Commands {
    fn record(&mut self, f: &Frame<'_, 2>) {
        self.0.push(f.agents.iter().map(|a| a.cmd).collect());
    }
}

fn run<F: CommandFilter<2>>(e: &Engine<2, LawB, PointMass2, F>) -> (Summary, Commands) {
    run_from(e, &init())
}

fn run_from<F: CommandFilter<2>>(
    e: &Engine<2, LawB, PointMass2, F>,
    init: &[([f64; 2], [f64; 2])],
) -> (Summary, Commands) {
    let mut w = e.world(init).unwrap();
    let mut c = Commands::default();
    let s = e.run(&mut w, &mut c);
    (s, c)
}

#[test]
fn no_filter_and_a_limit_that_never_binds_change_nothing() {
    let (plain, c0) = run(&engine());
    assert_eq!(plain.filter, None);
    let loose = engine().with_filter(RateLimit {
        rate: [f64::INFINITY; 2],
    });
    let (s, c1) = run(&loose);
    assert_eq!(s.overall, plain.overall);
    assert_eq!(c0.0, c1.0);
    let f = s.filter.unwrap();
    assert_eq!(f.commands, 5 * s.samples);
    assert_eq!((f.changed, f.infeasible, f.max_slack), (0, 0, 0.0));
}

#[test]
fn a_rate_limit_bounds_every_change_of_the_held_command() {
    // Near the leader, where law B's exact sgn swings its command by up
    // to 2β = 2 m/s² per sample, and a limit of 1 m/s² per sample halves
    // the swing. (From the 15–25 m errors of `init`, where the linear part
    // asks for tens of m/s², the same limit lags the loop into a growing
    // oscillation: a rate limit is not free.)
    let near: Vec<_> = (0..5)
        .map(|k| ([0.4 * k as f64 - 0.8, 0.3], [0.5, 0.0]))
        .collect();
    let rate = 10.0; // m/s² per s: 1 m/s² per sample at h = 0.1 s
    let (plain, c0) = run_from(&engine(), &near);
    let (s, c) = run_from(&engine().with_filter(RateLimit { rate: [rate; 2] }), &near);
    // The records are one per sample (record_interval = h): consecutive
    // held commands differ by at most rate·h, after the first.
    let mut largest: f64 = 0.0;
    for pair in c.0[1..].windows(2) {
        for (a, b) in pair[0].iter().zip(&pair[1]) {
            for k in 0..2 {
                largest = largest.max((a[k] - b[k]).abs());
            }
        }
    }
    assert!(largest <= rate * 0.1 + 1e-12, "largest change {largest}");
    // Unfiltered, law B's exact sgn swings by 2β = 2 m/s² per sample.
    let mut unfiltered: f64 = 0.0;
    for pair in c0.0[1..].windows(2) {
        for (a, b) in pair[0].iter().zip(&pair[1]) {
            unfiltered = unfiltered.max((a[0] - b[0]).abs());
        }
    }
    assert!(unfiltered > 1.0, "{unfiltered}");
    let f = s.filter.unwrap();
    assert!(f.changed > 0 && f.changed <= f.commands, "{f:?}");
    assert!(f.max_slack > 0.0 && f.changed_fraction() > 0.0, "{f:?}");
    // Less chatter, and still tracking the constant-velocity leader.
    assert!(s.overall.chattering < plain.overall.chattering, "{s:?}");
    assert!(s.overall.final_error < 1.0, "{:?}", s.overall);
}

/// Stops a follower that hears a neighbour within `d` metres — a filter
/// that reads its inbox (own and heard planar positions).
struct StopWhenClose {
    d: f64,
}

impl CommandFilter<2> for StopWhenClose {
    fn filter<I: Inbox<2>>(&self, cx: &FilterInput<'_, I, 2>, command: &mut [f64; 2]) -> Filtered {
        let me = cx.inbox.own_msgs()[cx.i].raw;
        let mut close = false;
        cx.inbox.for_each_heard(cx.i, |h| {
            if h.from != shoal_graph::LEADER {
                let r = ((h.raw[0] - me[0]).powi(2) + (h.raw[1] - me[1]).powi(2)).sqrt();
                close |= r < self.d;
            }
        });
        if close {
            *command = [0.0, 0.0];
        }
        Filtered {
            changed: close,
            ..Filtered::default()
        }
    }
}

#[test]
fn a_filter_reads_what_its_vehicle_has_heard() {
    // The followers start 10 m apart on a line: a 12 m threshold holds all
    // of them at the first sample, a 5 m one none.
    let (s, c) = run(&engine().with_filter(StopWhenClose { d: 12.0 }));
    assert!(c.0[1].iter().all(|u| *u == [0.0, 0.0]), "{:?}", c.0[1]);
    assert!(s.filter.unwrap().changed >= 5);
    let (s, _) = run(&engine().with_filter(StopWhenClose { d: 5.0 }));
    let (plain, _) = run(&engine());
    let f = s.filter.unwrap();
    // The ring's followers converge onto the leader, so at 5 m they meet
    // eventually; until then the filter is idle and the runs agree.
    assert!(f.changed < f.commands, "{f:?}");
    assert!(plain.overall.max_error == s.overall.max_error, "{s:?}");
}
