//! What a run reports: `summary.json` (the metrics of docs/theory.md §7,
//! the outcome with its problems and violations, the `check` conditions)
//! and the one-screen text summary the terminal prints.

use super::timeseries::ROWS_PER_TASK;
use super::RunResult;
use crate::scenario::Scenario;
use serde_json::{json, Value};
use shoal_sim::{Outcome, Summary};
use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::Path;

fn stats_json(s: &shoal_sim::ErrorStats) -> Value {
    json!({
        "rms_error": s.rms_error,
        "max_error": s.max_error,
        "final_error": s.final_error,
        "settling_time": s.settling_time,
        "effort": s.effort,
        "chattering": s.chattering,
        "saturation_time": s.saturation_time,
    })
}

/// The `summary.json` object, all but `per_agent` (one entry per follower:
/// `write_summary` streams them straight from the summary, which for a swarm
/// is most of the file).
pub fn summary_json(sc: &Scenario, s: &Summary, conditions: &Value) -> Value {
    let mut metrics = stats_json(&s.overall);
    metrics["min_distance"] = json!(s.min_distance);
    let (diverged, mut outcome) = match &s.outcome {
        Outcome::Completed if !s.violations().is_empty() => (false, json!({"status": "violated"})),
        Outcome::Completed => (false, json!({"status": "completed"})),
        Outcome::Diverged { t, agent, reason } => (
            true,
            json!({"status": "diverged", "t": t, "agent": agent + 1, "reason": reason}),
        ),
        Outcome::Stopped { t } => (false, json!({"status": "interrupted", "t": t})),
    };
    let tr = s.tracking();
    outcome["settled"] = json!(tr.settled);
    outcome["followers_outside_band"] = json!(tr.outside_band);
    outcome["settle_after"] = json!(tr.settle_after);
    outcome["strayed"] = json!(tr.strayed.map(|(i, t)| json!({"agent": i + 1, "t": t})));
    outcome["leader_lost_t"] = json!(tr.leader_lost_at);
    if let Some(r) = tr.leader_reachable_at_end {
        outcome["leader_reachable_at_end"] = json!(r);
    }
    outcome["edge_breaks"] = json!(tr.edge_breaks);
    outcome["problems"] = json!(tr.problems(sc.config.settle_band, sc.n()));
    let violations = s.violations();
    outcome["violations"] = json!(violations.iter().map(violation_json).collect::<Vec<_>>());
    let mut out = json!({
        "scenario": sc.name,
        "description": sc.description,
        "law": sc.law.name(),
        "vehicle": sc.vehicle.name(),
        "leader": sc.leader.name(),
        "n_followers": sc.n(),
        "seed": sc.config.seed,
        "duration": sc.config.duration,
        "dt": sc.config.dt,
        "h": sc.config.h,
        "steps": s.steps,
        "samples": s.samples,
        "t_end": s.t_end,
        "loop_wall_time_s": s.loop_wall_time_s,
        // The same figure under its old name, kept for one release
        // (docs/scenarios.md): it read as the run's time, which is
        // `run_wall_time_s`.
        "wall_time_s": s.loop_wall_time_s,
        "agent_steps_per_s": s.agent_steps_per_s,
        "diverged": diverged,
        "outcome": outcome,
        "metrics": metrics,
        "conditions": conditions,
        "complete": !s.stopped(),
    });
    // Laws whose theorem gives an exponential bound (law B) report it.
    if !conditions["k2"].is_null() {
        out["bound"] = json!({"k1": conditions["k1"], "k2": conditions["k2"]});
    }
    if let Some(c) = &s.connectivity {
        let breaks: Vec<Value> = c
            .breaks
            .iter()
            .map(|b| json!({"t": b.t, "i": b.i + 1, "j": b.j.map_or(0, |j| j + 1), "distance": b.distance}))
            .collect();
        out["connectivity"] = json!({
            "min_lambda_min": c.min_lambda_min,
            "fraction_positive_definite": c.fraction_positive_definite,
            "lambda_samples": c.lambda_samples,
            "min_slack": c.min_slack,
            "breaks": breaks,
            "edges_added": c.edges_added,
        });
    }
    if let Some(w) = &s.safety {
        out["safety"] = safety_json(w);
    }
    if let (Some(b), Some(f)) = (&sc.filter, &s.filter) {
        out["filter"] = filter_json(b, f, s);
    }
    if let Some(c) = &s.chatter {
        out["actuators"] = actuators_json(c, s.overall.rate_limited_time);
    }
    if let Some(p) = &s.packets {
        out["packets"] = json!({
            "sent": p.sent,
            "delivered": p.delivered,
            "lost": p.lost,
            "mean_age_s": p.mean_age_s,
            "max_age_s": p.max_age_s,
            "delay_clamped": p.delay_clamped,
        });
        if let Some(n) = &p.network {
            out["network"] = network_json(sc, n);
        }
    }
    out
}

/// The acoustic network's figures (frames on graph links unless said).
fn network_json(sc: &Scenario, n: &shoal_sim::channel::NetworkStats) -> Value {
    let net = sc.config.channel.network();
    json!({
        "access": "tdma",
        "modem": net.map(|m| m.modem.name),
        "leader": net.map(|m| m.leader.name()),
        "slot_s": n.slot_s,
        "cycle_s": n.cycle_s,
        "airtime_s": net.map(|m| m.airtime()),
        "prediction": net.map(|m| m.prediction.name()),
        "transmitted": n.transmitted,
        "out_of_range": n.out_of_range,
        "lost_snr": n.lost_snr,
        "lost_collision": n.lost_collision,
        "lost_sending": n.lost_sending,
        "lost_stages": n.lost_stages,
        "mean_snr_db": n.mean_snr_db.is_finite().then_some(n.mean_snr_db),
        "min_snr_db": n.min_snr_db.is_finite().then_some(n.min_snr_db),
        "utilisation": n.utilisation,
        "energy_j": n.energy_j,
    })
}

/// A broken limit: its kind, where and when (followers 1-based), and the
/// sentence the terminal prints.
fn violation_json(v: &shoal_sim::Violation) -> Value {
    let mut j = match v {
        shoal_sim::Violation::Separation {
            closest,
            first,
            limit,
            samples,
        } => json!({
            "agents": [closest.pair.0 + 1, closest.pair.1 + 1],
            "t": closest.t,
            "distance": closest.distance,
            "limit": limit,
            "first": {"agents": [first.pair.0 + 1, first.pair.1 + 1], "t": first.t, "distance": first.distance},
            "samples": samples,
        }),
        shoal_sim::Violation::Depth {
            worst,
            first,
            limits,
            samples,
        } => json!({
            "agent": worst.agent + 1,
            "t": worst.t,
            "z": worst.z,
            "limits": [limits.0, limits.1],
            "first": {"agent": first.agent + 1, "t": first.t, "z": first.z},
            "samples": samples,
        }),
        shoal_sim::Violation::Chatter {
            actuator,
            agent,
            fraction,
            limit,
            followers,
        } => json!({
            "actuator": actuator,
            "agent": agent + 1,
            "fraction": fraction,
            "limit": limit,
            "followers": followers,
        }),
    };
    j["kind"] = json!(v.kind());
    j["message"] = json!(v.describe());
    j
}

/// Followers that end outside the settling band while the safety filter
/// changed commands: stopped short of the formation, most likely blocked
/// by one another (a deadlock; 1-based).
fn stopped_short(f: &shoal_sim::FilterStats, s: &Summary) -> Vec<usize> {
    if f.changed == 0 || s.diverged() {
        return Vec::new();
    }
    s.per_agent
        .iter()
        .enumerate()
        .filter(|(_, a)| a.settling_time.is_none() && a.strayed_at.is_none())
        .map(|(i, _)| i + 1)
        .collect()
}

/// `summary.json`'s `filter`: the safety filter's settings and what it did.
fn filter_json(b: &shoal_sim::Barrier, f: &shoal_sim::FilterStats, s: &Summary) -> Value {
    json!({
        "kind": "barrier",
        "distance": b.distance,
        "rate": b.rate,
        "limit": b.limit.is_finite().then_some(b.limit),
        "braking": (b.order == shoal_consensus::Order::Second).then(|| b.braking()),
        "margin": b.margin(),
        "crowd": b.crowd.name(),
        "commands": f.commands,
        "changed": f.changed,
        "changed_fraction": f.changed_fraction(),
        "infeasible": f.infeasible,
        "max_slack": f.max_slack,
        "stopped_short": stopped_short(f, s),
    })
}

/// `summary.json`'s `actuators`: per actuator, its range and rate limit,
/// the fraction of the samples each follower reversed it across more than
/// half its range, the worst follower (1-based) and how many are over the
/// limit; the longest time a follower's actuators were rate-limited.
fn actuators_json(c: &shoal_sim::actuators::Chatter, rate_limited_time: f64) -> Value {
    let (worst, over) = (c.worst(), c.over());
    let finite = |v: f64| v.is_finite().then_some(v);
    let mut out = json!({
        "limit": c.limit,
        "samples": c.samples,
        "rate_limited_time": rate_limited_time,
    });
    for k in 0..3 {
        out[c.actuators.names[k]] = json!({
            "range": finite(c.actuators.ranges[k]),
            "rate_limit": finite(c.actuators.rates[k]),
            "reversing": c.per_agent.iter().map(|f| f[k]).collect::<Vec<_>>(),
            "worst": worst[k].map(|(i, f)| json!({"agent": i + 1, "fraction": f})),
            "over_limit": over[k],
        });
    }
    out
}

/// `summary.json`'s `safety`: what was watched and what it measured.
fn safety_json(w: &shoal_sim::SafetyStats) -> Value {
    let closest = w
        .closest
        .map(|c| json!({"agents": [c.pair.0 + 1, c.pair.1 + 1], "t": c.t, "distance": c.distance}));
    let depth = w.depth_range.map(|(a, b)| {
        json!({
            "shallowest": {"agent": a.agent + 1, "t": a.t, "z": a.z},
            "deepest": {"agent": b.agent + 1, "t": b.t, "z": b.z},
        })
    });
    json!({
        "distance": w.limits.separation,
        "depth_limits": w.limits.depth.map(|(a, b)| [a, b]),
        "samples": w.samples,
        "min_separation": closest,
        "samples_too_close": w.samples_too_close,
        "depth": depth,
        "samples_outside_depth": w.samples_outside,
    })
}

/// One follower (1-based) of `summary.json`'s `per_agent`, keys sorted as
/// in every other object of the file.
pub(super) struct AgentEntry<'a>(pub(super) usize, pub(super) &'a shoal_sim::ErrorStats);

impl serde::Serialize for AgentEntry<'_> {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = ser.serialize_map(Some(8))?;
        m.serialize_entry("agent", &self.0)?;
        for (key, value) in self.fields() {
            m.serialize_entry(key, &value)?;
        }
        m.end()
    }
}

impl AgentEntry<'_> {
    /// The entry's numbers after `agent`, in key order (`None`, written
    /// `null`, for an absent or non-finite one).
    fn fields(&self) -> [(&'static str, Option<f64>); 7] {
        let a = self.1;
        let num = |v: f64| v.is_finite().then_some(v);
        [
            ("chattering", num(a.chattering)),
            ("effort", num(a.effort)),
            ("final_error", num(a.final_error)),
            ("max_error", num(a.max_error)),
            ("rms_error", num(a.rms_error)),
            ("saturation_time", num(a.saturation_time)),
            ("settling_time", a.settling_time.and_then(num)),
        ]
    }

    /// Appends the entry as `serde_json::to_writer_pretty` prints it two
    /// levels deep (inside `per_agent`, inside the summary), without
    /// building it as a string first: the keys are fixed and each number
    /// goes through serde_json's own number formatting, so the bytes are
    /// the pretty printer's (tested) at a fraction of its cost for 10⁵
    /// followers.
    fn write_pretty(&self, out: &mut Vec<u8>) -> serde_json::Result<()> {
        out.extend_from_slice(b"{\n      \"agent\": ");
        serde_json::to_writer(&mut *out, &self.0)?;
        for (key, value) in self.fields() {
            out.extend_from_slice(b",\n      \"");
            out.extend_from_slice(key.as_bytes());
            out.extend_from_slice(b"\": ");
            serde_json::to_writer(&mut *out, &value)?;
        }
        out.extend_from_slice(b"\n    }");
        Ok(())
    }
}

/// Writes `summary.json`: `json` pretty-printed with `per_agent` (one
/// object per follower) in its sorted place. The followers' entries, most
/// of the file for a swarm, are formatted in parallel chunks and written in
/// order: the bytes are those `serde_json::to_writer_pretty` gives for the
/// whole object (tested), whatever the thread count.
pub(super) fn write_summary(
    path: &Path,
    json: &Value,
    per_agent: &[shoal_sim::ErrorStats],
) -> anyhow::Result<()> {
    use rayon::prelude::*;
    const KEY: &str = "per_agent";
    let obj = json
        .as_object()
        .ok_or_else(|| anyhow::anyhow!("summary is not an object"))?;
    // A top-level entry: its value printed at depth 0, then indented once.
    let entry = |k: &str, v: &Value| -> anyhow::Result<String> {
        let text = serde_json::to_string_pretty(v)?.replace('\n', "\n  ");
        Ok(format!("  {}: {text}", serde_json::to_string(k)?))
    };
    let chunks: Vec<Vec<u8>> = per_agent
        .par_chunks(ROWS_PER_TASK)
        .enumerate()
        .map(|(c, agents)| -> serde_json::Result<Vec<u8>> {
            let mut out = Vec::with_capacity(agents.len() * 260);
            for (k, a) in agents.iter().enumerate() {
                let i = c * ROWS_PER_TASK + k;
                out.extend_from_slice(if i == 0 { b"\n    " } else { b",\n    " });
                AgentEntry(i + 1, a).write_pretty(&mut out)?;
            }
            Ok(out)
        })
        .collect::<Result<_, _>>()?;
    let mut w = BufWriter::new(File::create(path)?);
    let mut entries = obj.iter().peekable();
    let mut first = true;
    let mut sep = |w: &mut BufWriter<File>| -> std::io::Result<()> {
        let s: &[u8] = if first { b"{\n" } else { b",\n" };
        first = false;
        w.write_all(s)
    };
    while let Some((k, v)) = entries.next_if(|(k, _)| k.as_str() < KEY) {
        sep(&mut w)?;
        w.write_all(entry(k, v)?.as_bytes())?;
    }
    sep(&mut w)?;
    w.write_all(b"  \"per_agent\": [")?;
    if per_agent.is_empty() {
        w.write_all(b"]")?;
    } else {
        for c in &chunks {
            w.write_all(c)?;
        }
        w.write_all(b"\n  ]")?;
    }
    for (k, v) in entries {
        sep(&mut w)?;
        w.write_all(entry(k, v)?.as_bytes())?;
    }
    w.write_all(b"\n}\n")?;
    w.flush()?;
    Ok(())
}

/// The one-screen text summary.
pub fn text_summary(sc: &Scenario, r: &RunResult) -> String {
    use std::fmt::Write;
    let s = &r.summary;
    let j = &r.json;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "shoal run  {}  (law {}, {} x {}, leader {})",
        sc.name,
        sc.law.name(),
        sc.n(),
        sc.vehicle.name(),
        sc.leader.name()
    );
    match &s.outcome {
        Outcome::Completed if !s.violations().is_empty() => {
            let _ = writeln!(
                t,
                "outcome    VIOLATED: completed at t = {:.3} s, but no fleet would fly it:",
                s.t_end
            );
            for v in s.violations() {
                let _ = writeln!(t, "           - {}", v.describe());
            }
            for p in s.tracking().problems(sc.config.settle_band, sc.n()) {
                let _ = writeln!(t, "           - {p}");
            }
        }
        Outcome::Completed => {
            let problems = s.tracking().problems(sc.config.settle_band, sc.n());
            if problems.is_empty() {
                let _ = writeln!(t, "outcome    completed at t = {:.3} s", s.t_end);
            } else {
                let _ = writeln!(
                    t,
                    "outcome    completed at t = {:.3} s, but NOT TRACKING:",
                    s.t_end
                );
                for p in problems {
                    let _ = writeln!(t, "           - {p}");
                }
            }
        }
        Outcome::Diverged {
            t: when,
            agent,
            reason,
        } => {
            let _ = writeln!(
                t,
                "outcome    DIVERGED at t = {when:.3} s (follower {}): {reason}",
                agent + 1
            );
        }
        Outcome::Stopped { t: when } => {
            let _ = writeln!(
                t,
                "outcome    INTERRUPTED at t = {when:.3} s of {:.3} s: partial outputs in {}",
                sc.config.duration,
                r.out.display()
            );
        }
    }
    let _ = writeln!(
        t,
        "speed      {} steps in {:.3} s loop time ({:.3} s the whole run), {:.3e} agent-steps/s",
        s.steps,
        s.loop_wall_time_s,
        j["run_wall_time_s"].as_f64().unwrap_or(f64::NAN),
        s.agent_steps_per_s
    );
    let o = &s.overall;
    let band = sc.config.settle_band;
    // `settling_time` is absent when a follower ends outside the band, left
    // it after the transient, or the run diverged.
    let settled = match (o.settling_time, o.strayed_at, s.settle_after) {
        (Some(ts), _, _) => format!("settled (band {band} m) by {ts:.2} s"),
        (None, Some(ts), Some(after)) => format!(
            "not settled (band {band} m: outside it at {ts:.2} s, after the first leg ended at {after:.2} s)"
        ),
        _ => format!("not settled (band {band} m)"),
    };
    let _ = writeln!(
        t,
        "error      rms {:.4} m, max {:.4} m, final {:.4} m, {settled}",
        o.rms_error, o.max_error, o.final_error
    );
    match (
        s.safety.and_then(|w| w.closest),
        s.safety.and_then(|w| w.limits.separation),
    ) {
        (Some(c), Some(limit)) => {
            let _ = writeln!(
                t,
                "distance   min separation {:.3} m (followers {} and {}, t = {:.3} s) against the {limit} m safety distance, every sample",
                c.distance,
                c.pair.0 + 1,
                c.pair.1 + 1,
                c.t
            );
        }
        _ => {
            if let Some(d) = s.min_distance {
                let _ = writeln!(
                    t,
                    "distance   min inter-agent {d:.3} m (at recorded instants)"
                );
            }
        }
    }
    if let Some((a, b)) = s.safety.and_then(|w| w.depth_range) {
        let _ = writeln!(
            t,
            "depth      {:.3} m (follower {}) to {:.3} m (follower {}) against the envelope [{}, {}] m",
            a.z,
            a.agent + 1,
            b.z,
            b.agent + 1,
            s.safety.and_then(|w| w.limits.depth).map_or(f64::NAN, |d| d.0),
            s.safety.and_then(|w| w.limits.depth).map_or(f64::NAN, |d| d.1),
        );
    }
    if let (Some(b), Some(f)) = (&sc.filter, &s.filter) {
        let short = stopped_short(f, s);
        let _ = writeln!(
            t,
            "filter     barrier at {} m{}: changed {:.1} % of commands, {} infeasible sample(s) (largest slack {:.3}){}",
            b.distance,
            match b.crowd {
                shoal_sim::Crowd::None => "",
                shoal_sim::Crowd::RightHand => ", right-hand rule",
            },
            100.0 * f.changed_fraction(),
            f.infeasible,
            f.max_slack,
            if short.is_empty() {
                String::new()
            } else {
                format!(
                    "; {} follower(s) stopped short of the formation with the filter active (deadlock?): {:?}{}",
                    short.len(),
                    short,
                    if b.crowd == shoal_sim::Crowd::None {
                        " (a crowd? try [safety] crowd = \"right_hand\")"
                    } else {
                        ""
                    }
                )
            }
        );
    }
    if o.saturation_time > 0.0 || o.rate_limited_time > 0.0 {
        let _ = writeln!(
            t,
            "actuators  saturated up to {:.2} s, rate-limited up to {:.2} s per vehicle",
            o.saturation_time, o.rate_limited_time
        );
    }
    if let Some(c) = &s.chatter {
        let worst = c.worst();
        let parts: Vec<String> = (0..3)
            .filter_map(|k| {
                worst[k].map(|(i, f)| {
                    format!(
                        "{} {:.1} % (follower {})",
                        c.actuators.names[k],
                        100.0 * f,
                        i + 1
                    )
                })
            })
            .collect();
        let limit = c
            .limit
            .map_or(String::new(), |l| format!(", limit {:.1} %", 100.0 * l));
        let _ = writeln!(
            t,
            "chatter    samples reversing across half the range, worst follower: {}{limit}",
            parts.join(", ")
        );
    }
    if let Some(c) = &s.connectivity {
        if let Some(l) = c.min_lambda_min {
            let _ = writeln!(
                t,
                "connect    min lambda_min(M^) {l:.4}, M^ > 0 in {:.1} % of samples",
                100.0 * c.fraction_positive_definite.unwrap_or(0.0)
            );
        }
        if let Some(sl) = c.min_slack {
            let _ = writeln!(
                t,
                "connect    min slack R - d {sl:.3} m, {} breaks, {} edges added",
                c.breaks.len(),
                c.edges_added
            );
        }
    }
    if let Some(p) = &s.packets {
        let _ = writeln!(
            t,
            "packets    {} sent, {} delivered, {} lost, mean age {:.3} s",
            p.sent, p.delivered, p.lost, p.mean_age_s
        );
    }
    if let Some(conds) = j["conditions"]["conditions"].as_array() {
        let failed: Vec<&str> = conds
            .iter()
            .filter(|c| c["holds"] == false)
            .filter_map(|c| c["name"].as_str())
            .collect();
        if failed.is_empty() {
            let _ = writeln!(t, "theorem    all conditions hold");
        } else {
            let _ = writeln!(t, "theorem    failing: {}", failed.join("; "));
        }
    }
    let _ = writeln!(
        t,
        "outputs    {}/ (timeseries.csv, summary.json{})",
        r.out.display(),
        if r.plots { ", plots" } else { "" }
    );
    t
}
