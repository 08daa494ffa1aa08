//! `shoal check`: the analysis of docs/theory.md §6 for a scenario, before running.

use crate::scenario::Scenario;
use serde_json::{json, Value};
use shoal_consensus::{num, CheckInput, InitialError, Report};
use shoal_sim::feasibility::{Feasibility, AXES};

mod estimate;
mod network;
mod practical;
use practical::{
    current_condition, current_report, feasibility, feasibility_condition, guided_current_report,
    hold_warnings, settle_warnings,
};

/// The theorem report of a scenario, with the leader bounds used.
#[derive(Debug, Clone)]
pub struct Check {
    /// The report.
    pub report: Report,
    /// `φ_v` over the run's horizon.
    pub phi_v: f64,
    /// `φ_a` over the run's horizon.
    pub phi_a: f64,
    /// Vessels: the feed-forward forces of the formation against the
    /// thrust limits (docs/theory.md §10).
    pub feasibility: Option<Feasibility>,
    /// Estimates that the run will not settle within the band (one
    /// sentence each; empty when none predicts it).
    pub settle_warnings: Vec<String>,
    /// Estimates that the formation will not hold in the current (guided
    /// vehicles whose guidance does not know it; one sentence each).
    pub hold_warnings: Vec<String>,
    /// The current's speed and what the controllers know of it (vessels in
    /// a current), and the warning when some of it is unknown.
    pub current: (Option<String>, Option<String>),
    /// Vehicles flown through guidance and autopilots (REMUS 100): what the
    /// conditions are about.
    pub vehicle_note: Option<String>,
    /// The safety filter on a fixed graph where some pairs do not hear
    /// each other both ways: it cannot keep those apart (one sentence).
    pub filter_warning: Option<String>,
    /// The acoustic network's section, when the scenario has one.
    pub network: Option<network::NetworkCheck>,
    /// The run's wall time from a pilot ([`crate::estimate`]), when
    /// asked for (`shoal check` asks; the copy in `summary.json` does not,
    /// so that a run's outputs do not hold a timing).
    pub run_time: Option<crate::limits::RunEstimate>,
}

/// Runs the theorem check of the scenario's law.
pub fn check(sc: &Scenario) -> anyhow::Result<Check> {
    let traj = sc.leader.boxed();
    let p = sc.vehicle.p();
    let third = sc.vehicle.third();
    let b = traj.bounds(
        0.0,
        sc.config.duration,
        p == 3 && third == shoal_consensus::Third::Heading,
    );
    let l0 = traj.state(0.0);
    let (lp, lv, _) = l0.coords::<3>(third);
    let n = sc.n();
    let mut eta = vec![vec![0.0; n]; p];
    let mut vel = vec![vec![0.0; n]; p];
    for (i, (q, v)) in sc.initial.iter().enumerate() {
        let o = sc.formation.offset(i, &l0);
        let dz = if sc.vehicle.spatial() { o.dz } else { 0.0 };
        let d = [o.d[0], o.d[1], dz];
        let dd = [o.d_dot[0], o.d_dot[1], 0.0];
        let e = shoal_consensus::tracking_error(q, &lp, &d, third);
        for c in 0..p {
            eta[c][i] = e[c];
            vel[c][i] = v[c] - lv[c] - dd[c];
        }
    }
    let input = CheckInput {
        graph: &sc.graph,
        phi_v: b.phi_v,
        phi_a: b.phi_a,
        h: sc.config.h,
        initial: Some(InitialError {
            eta: &eta,
            vel: &vel,
        }),
        tolerance: sc.tolerance,
        ends: None,
    };
    let mut report = sc.law.check(&input)?;
    if let Some(b) = &report.sign_band {
        report.conditions.push(sign_band_condition(sc, b.metres));
    }
    let feasibility = feasibility(sc, traj.as_ref());
    if let Some(f) = &feasibility {
        report.conditions.push(feasibility_condition(f));
        if let Some(c) = current_condition(sc, f) {
            report.conditions.push(c);
        }
    }
    let mut settle_warnings = settle_warnings(sc, &report, &eta, &vel);
    let network = network::network(sc, b.phi_v, b.phi_a);
    if let Some(w) = network.as_ref().and_then(|n| n.warning.clone()) {
        settle_warnings.push(w);
    }
    let hold_warnings = hold_warnings(sc);
    let current = match &feasibility {
        Some(f) => current_report(sc, f),
        None => guided_current_report(sc),
    };
    Ok(Check {
        current,
        vehicle_note: sc.vehicle.note(),
        filter_warning: filter_warning(sc),
        report,
        phi_v: b.phi_v,
        phi_a: b.phi_a,
        feasibility,
        settle_warnings,
        hold_warnings,
        network,
        run_time: None,
    })
}

/// The safety filter makes a barrier row only for a neighbour a follower
/// hears (docs/theory.md §14): on a fixed graph, the follower pairs that
/// are not linked both ways, which it cannot keep apart.
fn filter_warning(sc: &Scenario) -> Option<String> {
    sc.filter.as_ref()?;
    let g = crate::neighbourhoods::of(sc.topology.rule()).fixed_graph(&sc.topology)?;
    let n = g.n();
    let both = |i: usize, j: usize| g.weight(i, j) > 0.0 && g.weight(j, i) > 0.0;
    // Pairs linked both ways, counted from the rows (O(edges)).
    let mutual: u64 = (0..n)
        .map(|i| {
            g.row_neighbours(i)
                .iter()
                .filter(|&&j| (j as usize) > i && both(j as usize, i))
                .count() as u64
        })
        .sum();
    let pairs = n as u64 * n.saturating_sub(1) as u64 / 2;
    if mutual == pairs {
        return None;
    }
    let first = (0..n)
        .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
        .find(|&(i, j)| !both(i, j))?;
    Some(format!(
        "the safety filter keeps apart only followers that hear each other: {} of {pairs} pairs are not linked both ways on this graph (the first: followers {} and {}), and may come closer than the safety distance with it on",
        pairs - mutual,
        first.0 + 1,
        first.1 + 1
    ))
}

/// The sampled sign band against `metrics.divergence_bound`: a sign
/// command held for one period that moves a follower beyond the bound
/// makes the run diverge at its first samples (β = 1e300).
fn sign_band_condition(sc: &Scenario, metres: f64) -> shoal_consensus::Condition {
    let bound = sc.config.divergence_bound;
    shoal_consensus::Condition::new(
        "sign band below divergence_bound",
        metres < bound,
        format!(
            "one held sign command moves a follower {} m at h = {} s; metrics.divergence_bound = {} m",
            shoal_consensus::num_to(metres, 4),
            sc.config.h,
            shoal_consensus::short(bound)
        ),
    )
}

/// What `check` concludes, worst first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// A condition fails or is undecided.
    Fails,
    /// Every condition holds, but an estimate (or the pilot) says the run
    /// will not settle or the formation will not hold.
    NotExpected,
    /// Every condition holds and no estimate says otherwise.
    Holds,
}

impl Verdict {
    /// The exit code of `shoal check`: 0 only when everything holds.
    pub fn exit_code(self) -> u8 {
        match self {
            Verdict::Holds => 0,
            Verdict::Fails | Verdict::NotExpected => 1,
        }
    }

    /// The `check --json` spelling.
    pub fn key(self) -> &'static str {
        match self {
            Verdict::Fails => "fails",
            Verdict::NotExpected => "not_expected",
            Verdict::Holds => "holds",
        }
    }
}

/// The figure keys `check --json` gives for every law (null where a law's
/// theorem has none): those of the built-in laws.
const REPORTED: &[&str] = &[
    "gamma_max",
    "beta_min",
    "k1",
    "k2",
    "time_to_tolerance",
    "finite_time_bound",
    "p_min",
    "p_max",
    "q_min",
    "m_inv_row_sum_max",
];

/// The `--json` object (also embedded in `summary.json`).
pub fn to_json(sc: &Scenario, c: &Check) -> Value {
    let r = &c.report;
    let out = sc.output_estimate();
    let conditions: Vec<Value> = r
        .conditions
        .iter()
        .map(|k| json!({"name": k.name, "holds": k.holds, "verdict": k.verdict(), "detail": k.detail}))
        .collect();
    let cwl: Vec<Vec<usize>> = r
        .components_without_leader
        .iter()
        .map(|c| c.iter().map(|i| i + 1).collect())
        .collect();
    let mut v = json!({
        "scenario": sc.name,
        "law": r.law,
        "n_followers": r.n,
        "lambda_min": r.lambda_min,
        "lambda_max": r.lambda_max,
        "lambda_min_interval": [r.lambda_min_interval.lo, r.lambda_min_interval.hi],
        "lambda_max_interval": [r.lambda_max_interval.lo, r.lambda_max_interval.hi],
        "components_without_leader": cwl,
        "conditions": conditions,
        "all_hold": r.all_hold(),
        "tolerance": sc.tolerance,
        "phi_v": c.phi_v,
        "phi_a": c.phi_a,
        "zoh": {
            "h": r.zoh.h,
            "spectral_radius": r.zoh.spectral_radius,
            "max_stable_h": r.zoh.max_stable_h,
            "verdict": format!("{:?}", r.zoh.verdict).to_lowercase(),
        },
        "zoh_layer": r.zoh_layer.as_ref().map(|z| json!({
            "h": z.h,
            "spectral_radius": z.spectral_radius,
            "max_stable_h": z.max_stable_h,
            "verdict": format!("{:?}", z.verdict).to_lowercase(),
        })),
        "sign_band_estimate": r.sign_band.map(|b| json!({"metres": b.metres, "weight": b.weight})),
        "actuators": c.feasibility.as_ref().map(|f| {
            let axes: Vec<Value> = (0..3)
                .map(|k| {
                    json!({
                        "axis": AXES[k],
                        "tau_ff_max": f.peaks[k].tau,
                        "limit": f.limits[k],
                        "margin": f.margins()[k],
                        "follower": f.peaks[k].follower + 1,
                        "t": f.peaks[k].t,
                    })
                })
                .collect();
            json!({
                "feedforward": axes,
                "sample_spacing_s": f.spacing,
                "unknown_current": f.unknown_current,
                "current_disturbance": f.current_disturbance,
                "current_disturbance_yaw": f.current_disturbance_yaw,
            })
        }),
        "settle_warnings": c.settle_warnings,
        "hold_warnings": c.hold_warnings,
        "verdict": c.verdict().key(),
        "layer_band_estimate": r.layer_band,
        "notes": r.notes,
        "outputs": {
            "timeseries_rows": out.rows,
            "timeseries_bytes": out.bytes,
        },
    });
    // The law's figures, each under its key; the keys every report has
    // carried since the first release are there for every law (null when
    // its theorem has no such figure), so scripts reading them keep working.
    for key in REPORTED {
        v[*key] = Value::Null;
    }
    for f in &r.figures {
        // A figure whose key is one of the report's own (`law`, `zoh`)
        // is written beside it, never over it.
        let key = if v.get(f.key).is_some() && !REPORTED.contains(&f.key) {
            format!("figure_{}", f.key)
        } else {
            f.key.to_string()
        };
        v[key] = json!(f.value);
    }
    if let Some(n) = &c.vehicle_note {
        v["vehicle_note"] = json!(n);
    }
    if let Some(w) = &c.filter_warning {
        v["filter_warning"] = json!(w);
    }
    if let Some(e) = &c.run_time {
        v["run_time_estimate"] = estimate::json(e);
    }
    if let Some(n) = &c.network {
        v["network"] = n.json.clone();
    }
    // Only where a current is set (the keys would be null everywhere else).
    if let (Some(line), warning) = &c.current {
        v["current"] = json!(line);
        v["current_warning"] = json!(warning);
    }
    v
}

impl Check {
    /// Why the run is not expected to settle or hold: the estimates'
    /// reasons, then a pilot that diverged (when one was flown).
    pub fn expectations(&self) -> Vec<String> {
        let mut out: Vec<String> = self
            .settle_warnings
            .iter()
            .chain(&self.hold_warnings)
            .cloned()
            .collect();
        if let Some(e) = self.run_time.filter(|e| e.diverged) {
            out.push(format!(
                "the pilot run diverged at t = {} s",
                shoal_consensus::num_to(e.reached_t, 3)
            ));
        }
        out
    }

    /// The verdict: conditions first, then the expectations.
    pub fn verdict(&self) -> Verdict {
        if !self.report.all_hold() {
            Verdict::Fails
        } else if !self.expectations().is_empty() {
            Verdict::NotExpected
        } else {
            Verdict::Holds
        }
    }

    /// The `check --json` object of `sc`'s report.
    pub fn json(&self, sc: &Scenario) -> Value {
        to_json(sc, self)
    }

    /// The human-readable report of `sc`.
    pub fn text(&self, sc: &Scenario) -> String {
        to_text(sc, self)
    }
}

/// The human-readable report.
pub fn to_text(sc: &Scenario, c: &Check) -> String {
    use std::fmt::Write;
    let r = &c.report;
    let mut s = String::new();
    let _ = writeln!(s, "scenario  {} ({})", sc.name, sc.path.display());
    let _ = writeln!(
        s,
        "law       {}   {}   h = {} s",
        r.law,
        sc.law
            .gains()
            .iter()
            .map(|(name, v)| format!("{name} = {}", shoal_consensus::short(*v)))
            .collect::<Vec<_>>()
            .join("  "),
        sc.config.h
    );
    let which = if sc.law.neighbourhood().is_switching() {
        "M^(0)"
    } else {
        "M"
    };
    let _ = writeln!(
        s,
        "graph     {} followers; lambda_min({which}) = {}, lambda_max = {}",
        r.n,
        num(r.lambda_min),
        num(r.lambda_max)
    );
    let (a, b) = (r.lambda_min_interval, r.lambda_max_interval);
    let _ = writeln!(
        s,
        "          certain: lambda_min in [{:.9e}, {:.9e}], lambda_max in [{:.9e}, {:.9e}]",
        a.lo, a.hi, b.lo, b.hi
    );
    let _ = writeln!(
        s,
        "leader    phi_v = {}, phi_a = {} over [0, {}] s",
        num(c.phi_v),
        num(c.phi_a),
        sc.config.duration
    );
    let _ = writeln!(s, "conditions:");
    for k in &r.conditions {
        let _ = writeln!(
            s,
            "  [{:<4}] {:<34} {}",
            match k.verdict() {
                "holds" => "ok",
                "undecided" => "??",
                _ => "FAIL",
            },
            k.name,
            k.detail
        );
    }
    for f in &r.figures {
        let value = format!("{} {}", num(f.value), f.unit);
        let _ = writeln!(
            s,
            "figure    {:<18} = {:<22} {}",
            f.key,
            value.trim_end(),
            f.what
        );
    }
    let _ = writeln!(
        s,
        "ZOH       spectral radius {:.4} at h = {} s; largest stable h = {}; verdict: {:?}",
        r.zoh.spectral_radius,
        r.zoh.h,
        r.zoh
            .max_stable_h
            .map_or("none".to_string(), |h| format!("{h:.4} s")),
        r.zoh.verdict
    );
    if let Some(z) = &r.zoh_layer {
        let _ = writeln!(
            s,
            "ZOH layer inside the boundary layer: spectral radius {:.4} at h = {} s; largest stable h = {}; verdict: {:?}",
            z.spectral_radius,
            z.h,
            z.max_stable_h
                .map_or("none".to_string(), |h| format!("{h:.4} s")),
            z.verdict
        );
    }
    if let Some(f) = &c.feasibility {
        for k in 0..3 {
            let p = f.peaks[k];
            let _ = writeln!(
                s,
                "thrust    {:<5} feed-forward max {:.1} of {} (follower {}, t = {:.1} s)",
                AXES[k],
                p.tau,
                f.limits[k],
                p.follower + 1,
                p.t
            );
        }
    }
    if let Some(b) = &r.sign_band {
        let _ = writeln!(
            s,
            "estimate  sampled sign band {} m: the error cannot settle below what one held sign command moves a follower at h = {} s (w = {})",
            shoal_consensus::num_to(b.metres, 4),
            sc.config.h,
            num(b.weight)
        );
    }
    if let Some(n) = &c.network {
        for line in &n.lines {
            let _ = writeln!(s, "network   {line}");
        }
    }
    for w in &c.settle_warnings {
        let _ = writeln!(s, "estimate  NOT EXPECTED TO SETTLE: {w}");
    }
    for w in &c.hold_warnings {
        let _ = writeln!(s, "estimate  NOT EXPECTED TO HOLD: {w}");
    }
    if let Some(n) = &c.vehicle_note {
        let _ = writeln!(s, "vehicle   {n}");
    }
    if let Some(line) = &c.current.0 {
        let _ = writeln!(s, "current   {line}");
    }
    if let Some(w) = &c.current.1 {
        let _ = writeln!(s, "warning   {w}");
    }
    if let Some(w) = &c.filter_warning {
        let _ = writeln!(s, "warning   {w}");
    }
    if !c.settle_warnings.is_empty() || !r.all_hold() {
        let _ = writeln!(
            s,
            "hint      `shoal tune {}` searches gains that pass every gain-dependent condition and track better in simulation (docs/tuning.md)",
            sc.path.display()
        );
    }
    for note in &r.notes {
        let _ = writeln!(s, "note      {note}");
    }
    let out = sc.output_estimate();
    let beyond = if out.bytes > crate::limits::DEFAULT_MAX_OUTPUT_BYTES as f64 {
        format!(
            " (beyond run's default limit of {}: see --max-output-gb)",
            crate::limits::bytes(crate::limits::DEFAULT_MAX_OUTPUT_BYTES as f64)
        )
    } else {
        String::new()
    };
    let _ = writeln!(
        s,
        "outputs   timeseries.csv about {} rows, {}{beyond}",
        crate::limits::count(out.rows),
        crate::limits::bytes(out.bytes)
    );
    if let Some(e) = &c.run_time {
        let _ = writeln!(s, "run time  {}", estimate::text(e));
    }
    if let Some(e) = c.run_time.filter(|e| e.diverged) {
        let _ = writeln!(
            s,
            "pilot     the run DIVERGES: at t = {} s of the pilot",
            shoal_consensus::num_to(e.reached_t, 3)
        );
    }
    let _ = writeln!(
        s,
        "verdict   {}",
        match c.verdict() {
            Verdict::Holds => "all conditions hold",
            Verdict::NotExpected =>
                "all conditions hold, but the run is NOT EXPECTED to settle or hold (above)",
            Verdict::Fails => "some conditions FAIL",
        }
    );
    s
}
