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
use shoal_sim::{Engine, Frame, Observer, Plant, Summary};
use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write as _};
use std::marker::PhantomData;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;
pub use summary::{summary_json, text_summary};
use summary::{write_summary, AgentEntry};
pub use timeseries::Series;
use timeseries::{header, Columns, Recorder};
use watch::Watch;

mod summary;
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
    )?
    .with_filter(sc.filter);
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
    fn with2<Pl: Plant<2> + 'static>(self, plant: Pl) -> Self::Out {
        go(self.sc, self.law, plant, self.rec, self.quiet, self.watch)
    }
    fn with3<Pl: Plant<3> + 'static>(self, plant: Pl) -> Self::Out {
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
    /// Whether the caller's stop flag ended the run early (the series
    /// then end where it stopped).
    pub stopped: bool,
}

/// Runs `sc` (read with registry `R`) and keeps what `shoal run` would
/// write, in memory (no files, no plots, no progress bar). A `stop` flag
/// set from another thread ends the run within
/// [`shoal_sim::STOP_LATENCY`] ([`Recorded::stopped`]).
pub fn record_in<R: Registry>(
    sc: &Scenario,
    stop: Option<&AtomicBool>,
) -> anyhow::Result<Recorded> {
    let started = Instant::now();
    let checked = check::check(sc)?;
    let conditions = check::to_json(sc, &checked);
    let mut rec = Recorder {
        series: Some(timeseries::series(sc)),
        water: Columns::of(sc),
        ..Recorder::none()
    };
    let summary = dispatch::<R>(sc, &mut rec, true, &Watch::run(stop, None))?;
    let stopped = stop.is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed));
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
        stopped,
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
            d.safety_distance = sc.config.safety.separation;
            d.actuator_limits = sc.vehicle.actuator_limits();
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

#[cfg(test)]
mod tests;
