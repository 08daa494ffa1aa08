//! `shoal run`: build the engine for a scenario, run it, write
//! `timeseries.csv`, `summary.json` and the plots.
//!
//! Outputs are written into `DIR.incomplete/` and renamed to `DIR/` only
//! when everything has been written, so a directory named `DIR` is always
//! complete. A run stopped by [`RunOptions::stop`] (the CLI's Ctrl-C or
//! SIGTERM) keeps what it recorded in `DIR.incomplete/`: the time series up
//! to the time reached and a `summary.json` whose outcome is `interrupted`
//! and `complete` false (no plots).

use crate::check;
use crate::laws::{LawSet, RunnerLaw, UseLaw};
use crate::limits::RunEstimate;
use crate::plots::{self, PlotData};
use crate::registry::{Builtin, Registry};
use crate::scenario::Scenario;
use crate::vehicles::{UsePlant, VehicleSet};
use anyhow::Context;
use serde_json::{json, Value};
use shoal_consensus::Law;
use shoal_sim::{Engine, Frame, Observer, Outcome, Plant, Summary};
use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write as _};
use std::marker::PhantomData;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;
pub use timeseries::Series;
use timeseries::{header, Columns, Recorder, ROWS_PER_TASK};
use watch::Watch;

mod timeseries;
mod watch;

/// What `run` was asked to do.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Write plots.
    pub plots: bool,
    /// Also write `formation.gif`.
    pub animate: bool,
    /// Also write `replay.html` (the run in 3-D, [`crate::replay()`]).
    pub html: bool,
    /// No progress bar, no text summary.
    pub quiet: bool,
    /// Set to `true` to stop the run (seen within
    /// [`shoal_sim::STOP_LATENCY`]): the outputs so far stay in
    /// `DIR.incomplete/`, the summary marked interrupted.
    pub stop: Option<Arc<AtomicBool>>,
    /// Refuse a run whose wall time, estimated from its first [`PILOT`](crate::PILOT) of
    /// loop time, is above this many seconds (`None`: no limit). The run
    /// is stopped there, its outputs removed, and an error says so.
    pub max_wall_s: Option<f64>,
}

/// What a run produced.
#[derive(Debug)]
pub struct RunResult {
    /// The engine's summary.
    pub summary: Summary,
    /// `summary.json` as written, `per_agent` aside (streamed to the file).
    pub json: Value,
    /// Where the outputs are (`DIR.incomplete/` for a stopped run).
    pub out: PathBuf,
    /// Whether plots were drawn there.
    pub plots: bool,
}

/// Most agents drawn in plots (a swarm's plots show the first ones).
pub const PLOT_AGENTS: usize = 200;

struct Progress {
    bar: Option<indicatif::ProgressBar>,
    started: Instant,
    total: u64,
    shown: bool,
}

impl Progress {
    fn new(total: u64, quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = indicatif::ProgressBar::with_draw_target(
                Some(total),
                indicatif::ProgressDrawTarget::hidden(),
            );
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} steps (eta {eta})",
                )
                .expect("valid template"),
            );
            b
        });
        Self {
            bar,
            started: Instant::now(),
            total,
            shown: false,
        }
    }

    fn update(&mut self, steps: u64) {
        let Some(b) = &self.bar else { return };
        // Only runs longer than a second get a bar.
        if !self.shown && self.started.elapsed().as_secs_f64() > 1.0 && steps < self.total {
            b.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            self.shown = true;
        }
        b.set_position(steps);
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

fn go<const P: usize, L: Law<P>, Pl: Plant<P>>(
    sc: &Scenario,
    law: L,
    plant: Pl,
    rec: &mut Recorder,
    quiet: bool,
    watch: &Watch<'_>,
) -> anyhow::Result<Summary>
where
    Recorder: Observer<P>,
{
    let engine = Engine::new(
        law,
        plant,
        sc.leader.boxed(),
        sc.formation.clone(),
        sc.topology.clone(),
        sc.config.clone(),
    )?;
    let mut world = engine.world(&sc.initial_p::<P>())?;
    let total = engine.total_steps();
    let mut progress = Progress::new(total, quiet);
    let every = (total / 500).max(1);
    watch.begin(total);
    let s = engine.run_until(
        &mut world,
        rec,
        every,
        |k| progress.update(k),
        |k| watch.stop(k),
    );
    progress.finish();
    Ok(s)
}

/// Runs the scenario: its law ([`LawSet::with`]) on its vehicle's plant
/// ([`VehicleSet::with`]), both as concrete types from registry `R`.
struct RunOn<'a, R> {
    sc: &'a Scenario,
    rec: &'a mut Recorder,
    quiet: bool,
    watch: &'a Watch<'a>,
    registry: PhantomData<R>,
}

impl<R: Registry> UseLaw for RunOn<'_, R> {
    type Out = anyhow::Result<Summary>;
    fn with<L: RunnerLaw>(self, law: L) -> Self::Out {
        let fly = Fly {
            sc: self.sc,
            law,
            rec: self.rec,
            quiet: self.quiet,
            watch: self.watch,
        };
        match R::Vehicles::with(&self.sc.vehicle, fly) {
            Ok(out) => out?,
            Err(_) => anyhow::bail!(
                "vehicle model `{}` is not among the models this program was built with",
                self.sc.vehicle.name()
            ),
        }
    }
}

/// The concrete law `L` on whichever plant the vehicle builds.
struct Fly<'a, L> {
    sc: &'a Scenario,
    law: L,
    rec: &'a mut Recorder,
    quiet: bool,
    watch: &'a Watch<'a>,
}

impl<L: RunnerLaw> UsePlant for Fly<'_, L> {
    type Out = anyhow::Result<Summary>;
    fn with2<Pl: Plant<2>>(self, plant: Pl) -> Self::Out {
        go(self.sc, self.law, plant, self.rec, self.quiet, self.watch)
    }
    fn with3<Pl: Plant<3>>(self, plant: Pl) -> Self::Out {
        go(self.sc, self.law, plant, self.rec, self.quiet, self.watch)
    }
}

/// Runs the simulation only (no files, no progress bar): the summary. Used
/// by sweeps.
pub fn simulate(sc: &Scenario) -> anyhow::Result<Summary> {
    simulate_in::<Builtin>(sc)
}

/// [`simulate`] with the laws and vehicles of registry `R` (the one the
/// scenario was read with).
pub fn simulate_in<R: Registry>(sc: &Scenario) -> anyhow::Result<Summary> {
    dispatch::<R>(sc, &mut Recorder::none(), true, &Watch::run(None, None))
}

/// `shoal check`'s estimate of the run's wall time: the engine built and
/// run for [`PILOT`](crate::PILOT) of loop time (or to its end, if sooner), nothing
/// recorded.
pub fn estimate(sc: &Scenario) -> anyhow::Result<RunEstimate> {
    estimate_in::<Builtin>(sc)
}

/// [`estimate`] with the laws and vehicles of registry `R`.
pub fn estimate_in<R: Registry>(sc: &Scenario) -> anyhow::Result<RunEstimate> {
    let started = Instant::now();
    let watch = Watch::pilot();
    let s = dispatch::<R>(sc, &mut Recorder::none(), true, &watch)?;
    let mut pilot = watch.estimate(s.steps).expect("begun");
    if s.diverged() {
        // The run ends where it diverges: the loop is what was timed.
        pilot.loop_s = pilot.elapsed_s;
    }
    let write_s = sc.output_estimate().bytes / crate::limits::WRITE_BYTES_PER_S;
    let setup_s = (started.elapsed().as_secs_f64() - pilot.elapsed_s).max(0.0);
    Ok(RunEstimate {
        setup_s,
        pilot,
        reached_t: s.t_end,
        diverged: s.diverged(),
        write_s,
        total_s: setup_s + pilot.loop_s + write_s,
    })
}

/// A run held in memory: the engine's summary, `summary.json`'s object
/// and the whole time series as contiguous columns.
#[derive(Debug, Clone)]
pub struct Recorded {
    /// The engine's summary.
    pub summary: Summary,
    /// `summary.json` as `shoal run` writes it (`per_agent` included;
    /// timing fields are this run's).
    pub json: Value,
    /// `timeseries.csv`'s numbers.
    pub series: Series,
}

/// Runs `sc` (read with registry `R`) and keeps what `shoal run` would
/// write, in memory (no files, no plots, no progress bar).
pub fn record_in<R: Registry>(sc: &Scenario) -> anyhow::Result<Recorded> {
    let started = Instant::now();
    let checked = check::check(sc)?;
    let conditions = check::to_json(sc, &checked);
    let mut rec = Recorder {
        series: Some(timeseries::series(sc)),
        water: Columns::of(sc),
        ..Recorder::none()
    };
    let summary = dispatch::<R>(sc, &mut rec, true, &Watch::run(None, None))?;
    let mut json = summary_json(sc, &summary, &conditions);
    json["per_agent"] = summary
        .per_agent
        .iter()
        .enumerate()
        .map(|(i, a)| serde_json::to_value(AgentEntry(i + 1, a)))
        .collect::<Result<Vec<_>, _>>()?
        .into();
    json["run_wall_time_s"] = json!(started.elapsed().as_secs_f64());
    Ok(Recorded {
        summary,
        json,
        series: rec.series.take().expect("recorded"),
    })
}

fn dispatch<R: Registry>(
    sc: &Scenario,
    rec: &mut Recorder,
    quiet: bool,
    watch: &Watch<'_>,
) -> anyhow::Result<Summary> {
    let run = RunOn::<R> {
        sc,
        rec,
        quiet,
        watch,
        registry: PhantomData,
    };
    match R::Laws::with(&sc.law, run) {
        Ok(out) => out,
        Err(_) => anyhow::bail!(
            "law `{}` is not among the laws this program was built with",
            sc.law.kind
        ),
    }
}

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
    if let Some(p) = &s.packets {
        out["packets"] = json!({
            "sent": p.sent,
            "delivered": p.delivered,
            "lost": p.lost,
            "mean_age_s": p.mean_age_s,
            "max_age_s": p.max_age_s,
            "delay_clamped": p.delay_clamped,
        });
    }
    out
}

/// One follower (1-based) of `summary.json`'s `per_agent`, keys sorted as
/// in every other object of the file.
struct AgentEntry<'a>(usize, &'a shoal_sim::ErrorStats);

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
fn write_summary(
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

/// Runs a scenario and writes its outputs.
pub fn run(sc: &Scenario, opts: &RunOptions) -> anyhow::Result<RunResult> {
    run_in::<Builtin>(sc, opts)
}

/// [`run`] with the laws and vehicles of registry `R` (the one the scenario
/// was read with).
pub fn run_in<R: Registry>(sc: &Scenario, opts: &RunOptions) -> anyhow::Result<RunResult> {
    let started = Instant::now();
    let checked = check::check(sc)?;
    let conditions = check::to_json(sc, &checked);
    let staging = staging_dir(&opts.out);
    if staging.exists() {
        std::fs::remove_dir_all(&staging)
            .with_context(|| format!("removing {}", staging.display()))?;
    }
    std::fs::create_dir_all(&staging).with_context(|| format!("creating {}", staging.display()))?;
    let csv_path = staging.join("timeseries.csv");
    let mut w = BufWriter::new(
        File::create(&csv_path).with_context(|| format!("creating {}", csv_path.display()))?,
    );
    let water = Columns::of(sc);
    writeln!(w, "{}", header(sc.vehicle.p(), water).join(",")).context("writing timeseries.csv")?;
    let frames = (sc.config.duration / sc.config.record_interval).ceil() as usize + 2;
    let mut rec = Recorder {
        csv: Some(w),
        series: None,
        water,
        error: None,
        plot: opts.plots.then(|| {
            let mut d = PlotData::new(sc.n().min(PLOT_AGENTS), sc.n(), frames, sc.config.duration);
            d.spatial = sc.vehicle.spatial();
            d
        }),
    };
    let watch = Watch::run(opts.stop.as_deref(), opts.max_wall_s);
    let summary = dispatch::<R>(sc, &mut rec, opts.quiet, &watch)?;
    if watch.over_limit() {
        drop(rec);
        let _ = std::fs::remove_dir_all(&staging);
        let e = watch.estimate(summary.steps).expect("judged");
        // `shoal run` exits 2 for every error of a run (a refusal too).
        anyhow::bail!(
            "the run would take about {} (its first {} of {} steps took {}), beyond the limit of {}: shorten time.duration, take a larger time.dt, or raise the limit with --max-hours; nothing was written",
            crate::limits::duration_text(e.loop_s),
            crate::limits::count(e.steps as f64),
            crate::limits::count(e.total as f64),
            crate::limits::duration_text(e.elapsed_s),
            crate::limits::duration_text(opts.max_wall_s.unwrap_or(f64::INFINITY)),
        );
    }
    if let Some(e) = rec.error.take() {
        return Err(e).context("writing timeseries.csv");
    }
    rec.csv
        .take()
        .expect("writer present")
        .flush()
        .context("writing timeseries.csv")?;
    if summary.stopped() {
        // What was recorded stays where it is, said to be partial; no plots.
        let mut json = summary_json(sc, &summary, &conditions);
        json["run_wall_time_s"] = json!(started.elapsed().as_secs_f64());
        write_summary(&staging.join("summary.json"), &json, &summary.per_agent)
            .context("writing summary.json")?;
        return Ok(RunResult {
            summary,
            json,
            out: staging,
            plots: false,
        });
    }
    if let Some(plot) = &rec.plot {
        plots::write_all(&staging, sc, plot, &checked, opts.animate)
            .map_err(|e| anyhow::anyhow!("drawing plots: {e}"))?;
    }
    let mut json = summary_json(sc, &summary, &conditions);
    // The whole command's time (analysis, simulation, recording, outputs,
    // plots; all but writing this file), beside the loop's `loop_wall_time_s`.
    json["run_wall_time_s"] = json!(started.elapsed().as_secs_f64());
    write_summary(&staging.join("summary.json"), &json, &summary.per_agent)
        .context("writing summary.json")?;
    if opts.html {
        crate::replay::write(&staging)?;
    }
    if opts.out.exists() {
        std::fs::remove_dir_all(&opts.out)
            .with_context(|| format!("replacing {}", opts.out.display()))?;
    }
    std::fs::rename(&staging, &opts.out)
        .with_context(|| format!("moving outputs to {}", opts.out.display()))?;
    Ok(RunResult {
        summary,
        json,
        out: opts.out.clone(),
        plots: opts.plots,
    })
}

/// `DIR.incomplete` next to `DIR`.
pub fn staging_dir(out: &Path) -> PathBuf {
    let mut name = out
        .file_name()
        .map(|s| s.to_os_string())
        .unwrap_or_else(|| "run".into());
    name.push(".incomplete");
    out.with_file_name(name)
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
    if let Some(d) = s.min_distance {
        let _ = writeln!(t, "distance   min inter-agent {d:.3} m");
    }
    if o.saturation_time > 0.0 {
        let _ = writeln!(
            t,
            "actuators  saturated up to {:.2} s per vehicle",
            o.saturation_time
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

#[cfg(test)]
mod tests;
