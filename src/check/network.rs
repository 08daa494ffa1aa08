//! `check` on an acoustic network (docs/theory.md §13, "What `check` says
//! of a network"): the link budget at the formation's ranges, the TDMA
//! cycle and the worst age of information, and the sampled-data test of
//! law B's linear part with neighbours heard once per cycle
//! (`shoal_consensus::held`), with and without prediction, over a scan of
//! cycles.

use crate::scenario::Scenario;
use serde_json::{json, Value};
use shoal_consensus::held::{Growth, HeldLoop, LinearPart};
use shoal_sim::channel::network::{LeaderLink, Network, Refreshes};

/// Followers above which the held-copy test is not run (its cost grows
/// with n times the cycle's samples).
const MAX_FOLLOWERS: usize = 200;

/// Cycles scanned from the shortest slot possible to this many times the
/// scenario's.
const SCAN_SPAN: f64 = 10.0;
const SCAN_POINTS: usize = 24;

/// What `check` says of the network.
#[derive(Debug, Clone)]
pub struct NetworkCheck {
    /// Report lines (without their `network` label).
    pub lines: Vec<String>,
    /// The `check --json` object.
    pub json: Value,
    /// Why the run is not expected to settle, if it is not.
    pub warning: Option<String>,
}

/// The formation's link ranges at `t = 0` (m): shortest and longest.
fn link_ranges(sc: &Scenario) -> Option<(f64, f64)> {
    let l0 = sc.leader.boxed().state(0.0);
    let at = |i: usize| sc.formation.offset(i, &l0).d;
    let mut lo = f64::INFINITY;
    let mut hi: f64 = 0.0;
    for e in sc.graph.edges() {
        let (a, b) = (at(e.i), at(e.j));
        let d = (a[0] - b[0]).hypot(a[1] - b[1]);
        lo = lo.min(d);
        hi = hi.max(d);
    }
    lo.is_finite().then_some((lo, hi))
}

fn growth(net: &Network, sc: &Scenario, law: LinearPart, predict: bool, range: f64) -> Growth {
    let h = sc.config.h;
    let n = sc.n();
    let samples = ((40.0 * net.cycle(n) / h).ceil() as u64).clamp(4000, 100_000);
    HeldLoop {
        graph: &sc.graph,
        alpha: law.alpha,
        h,
        predict,
        max_lag: net.max_lag(h),
    }
    .growth(
        &Refreshes {
            network: net,
            n,
            h,
            range,
        },
        samples,
    )
}

/// The error held copies leave (m): a follower pulled towards copies that
/// are off by `δ` settles about `max_i deg_i/(deg_i + b_i)·δ` away (its
/// neighbours' weight over all it listens to), with `δ` the copy's error
/// at the worst age `A`: `φ_v·A` held (the leader moved on), `½·φ_a·A²`
/// predicted (the leader turned or changed speed). A rough, conservative
/// figure (the worst age, the leader's extreme speed or acceleration).
fn copy_error(sc: &Scenario, net: &Network, phi_v: f64, phi_a: f64) -> f64 {
    let age = net.worst_age(sc.n(), sc.config.h);
    let delta = match net.prediction {
        shoal_sim::channel::network::Prediction::None => phi_v * age,
        shoal_sim::channel::network::Prediction::ConstantVelocity => 0.5 * phi_a * age * age,
    };
    let g = &sc.graph;
    let share = (0..sc.n())
        .map(|i| {
            let deg = g.degree(i);
            let total = deg + g.leader()[i];
            if total > 0.0 {
                deg / total
            } else {
                0.0
            }
        })
        .fold(0.0, f64::max);
    share * delta
}

/// The network section of `check`, when the scenario has a network (the
/// leader's speed and acceleration bounds `phi_v`, `phi_a`).
pub fn network(sc: &Scenario, phi_v: f64, phi_a: f64) -> Option<NetworkCheck> {
    let net = sc.config.channel.network()?;
    let n = sc.n();
    let h = sc.config.h;
    let b = &net.modem.budget;
    let mut lines = vec![format!(
        "tdma, modem {}: frame {} B in {:.3} s, slot {:.3} s, cycle {:.2} s ({} slots), leader by {}, prediction {}",
        net.modem.name,
        net.modem.frame_bytes,
        net.airtime(),
        net.slot(),
        net.cycle(n),
        net.slots(n),
        net.leader.name(),
        net.prediction.name()
    )];
    let ranges = link_ranges(sc);
    let mut table = Vec::new();
    let mut at = vec![
        ("rated range", net.modem.rated_range),
        ("max range", net.max_range),
    ];
    if let Some((lo, hi)) = ranges {
        at.insert(0, ("longest link", hi));
        at.insert(0, ("shortest link", lo));
    }
    for (what, d) in at {
        let snr = b.snr_db(d);
        let fer = if d > net.max_range {
            1.0
        } else {
            b.frame_error(d, net.modem.frame_bytes)
        };
        lines.push(format!(
            "link at {d:.0} m ({what}): SNR {snr:.1} dB, frame error {:.2} %",
            100.0 * fer
        ));
        table.push(json!({"what": what, "range_m": d, "snr_db": snr, "frame_error": fer}));
    }
    let worst_age = net.worst_age(n, h);
    lines.push(format!(
        "worst age of information {worst_age:.2} s without losses (a lost frame adds a cycle)"
    ));
    let held_error = copy_error(sc, net, phi_v, phi_a);
    lines.push(format!(
        "copies up to {worst_age:.1} s old ({}) leave an error of about {held_error:.2} m (settle band {} m)",
        match net.prediction {
            shoal_sim::channel::network::Prediction::None => "held: the leader moves on meanwhile",
            shoal_sim::channel::network::Prediction::ConstantVelocity =>
                "predicted: off where the leader turns or changes speed",
        },
        sc.config.settle_band
    ));
    let band_warning = (held_error > sc.config.settle_band).then(|| {
        format!(
            "neighbours' copies up to {worst_age:.1} s old on this network leave an error of about {held_error:.2} m, wider than the settling band ({} m)",
            sc.config.settle_band
        )
    });
    let mut out = json!({
        "access": "tdma",
        "modem": net.modem.name,
        "airtime_s": net.airtime(),
        "slot_s": net.slot(),
        "cycle_s": net.cycle(n),
        "worst_age_s": worst_age,
        "copy_error_m": held_error,
        "link_budget": table,
        "held_loop": Value::Null,
    });
    let Some(law) = sc.law.linear_part() else {
        lines.push(format!(
            "the held-copy sampled-data test is for laws whose linear part is u = -E xi - alpha E v (law B); not evaluated for law {}",
            sc.law.kind
        ));
        return Some(NetworkCheck {
            lines,
            json: out,
            warning: band_warning,
        });
    };
    if n > MAX_FOLLOWERS {
        lines.push(format!(
            "the held-copy sampled-data test is not evaluated above {MAX_FOLLOWERS} followers"
        ));
        return Some(NetworkCheck {
            lines,
            json: out,
            warning: band_warning,
        });
    }
    let range = ranges.map_or(0.0, |r| r.1);
    let cycle = net.cycle(n);
    let predict = net.prediction == shoal_sim::channel::network::Prediction::ConstantVelocity;
    let with = growth(net, sc, law, true, range);
    let without = growth(net, sc, law, false, range);
    let own = if predict { with } else { without };
    let verdict = |g: &Growth| if g.decays() { "decays" } else { "GROWS" };
    lines.push(format!(
        "held copies (law B's linear part, neighbours heard once per {cycle:.2} s cycle): ×{:.3} per cycle with prediction ({}), ×{:.3} without ({})",
        with.over(cycle, h),
        verdict(&with),
        without.over(cycle, h),
        verdict(&without)
    ));
    // Scan cycles with the scenario's prediction: stability need not be
    // monotone in the cycle (a held copy can resonate with a mode, a
    // prediction over a long age can overshoot it), so the scan reports
    // its stretches; the largest cycle the gains allow is the end of the
    // first, when the shortest cycle decays.
    let shortest = net.airtime() + net.max_range / net.sound_speed;
    let longest = SCAN_SPAN * net.slot();
    let mut scan: Vec<(f64, Growth)> = Vec::new();
    for k in 0..SCAN_POINTS {
        let slot = shortest * (longest / shortest).powf(k as f64 / (SCAN_POINTS - 1) as f64);
        if let Some(stretched) = net.with_slot(slot) {
            let c = stretched.cycle(n);
            scan.push((c, growth(&stretched, sc, law, predict, range)));
        }
    }
    let mut stretches: Vec<(f64, f64, bool)> = Vec::new();
    for &(c, g) in &scan {
        match stretches.last_mut() {
            Some(last) if last.2 == g.decays() => last.1 = c,
            _ => stretches.push((c, c, g.decays())),
        }
    }
    let largest = stretches.first().filter(|s| s.2).map(|s| s.1);
    let words: Vec<String> = stretches
        .iter()
        .map(|&(a, b, d)| {
            let what = if d { "decays" } else { "GROWS" };
            if a == b {
                format!("{what} at {a:.2} s")
            } else {
                format!("{what} {a:.2}-{b:.2} s")
            }
        })
        .collect();
    lines.push(format!(
        "cycles scanned ({} prediction): {}",
        net.prediction.name(),
        words.join(", ")
    ));
    lines.push(match largest {
        Some(c) if stretches.len() == 1 => {
            format!("largest cycle the gains allow: beyond the scan's {c:.2} s")
        }
        Some(c) => format!("largest cycle the gains allow: {c:.2} s"),
        None => "largest cycle the gains allow: none (the shortest cycle already grows)".into(),
    });
    if net.leader == LeaderLink::Broadcast {
        lines.push(
            "the test takes the leader as known at every sample; a broadcast leader is heard once per cycle too"
                .into(),
        );
    }
    out["held_loop"] = json!({
        "growth_per_cycle_with_prediction": with.over(cycle, h),
        "growth_per_cycle_without_prediction": without.over(cycle, h),
        "decays": own.decays(),
        "largest_cycle_s": largest,
        "scan": scan
            .iter()
            .map(|(c, g)| json!({"cycle_s": c, "growth_per_cycle": g.over(*c, h)}))
            .collect::<Vec<_>>(),
    });
    let warning = (!own.decays())
        .then(|| {
            format!(
                "on the network's {cycle:.2} s TDMA cycle the loop with neighbours held between frames ({} prediction) grows ×{:.3} per cycle",
                net.prediction.name(),
                own.over(cycle, h)
            )
        })
        .or(band_warning);
    Some(NetworkCheck {
        lines,
        json: out,
        warning,
    })
}
