//! # shoal — the command-line runner
//!
//! Scenario files in, results out: `shoal run`, `shoal check`, `shoal list`.
//! This crate alone knows TOML, files and the terminal; the libraries
//! (`shoal-graph`, `shoal-hydro`, `shoal-consensus`, `shoal-sim`) do the work.
//!
//! Exit codes: 0 success (run completed / every condition holds), 1 a run
//! diverged / a condition fails, 2 bad input, 130 stopped by SIGINT
//! (Ctrl-C) or SIGTERM.

use clap::{Parser, Subcommand};
use shoal::input::InputError;
use shoal::{bundled_dir, resolve, sweep, Scenario};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "shoal",
    version,
    about = "Formation control of AUV fleets by distributed consensus tracking (Das, Subudhi & Pati 2020; Cao & Ren 2012)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario: timeseries.csv, summary.json and plots in DIR.
    Run {
        /// Scenario file, or the name of a bundled one (e.g. paper/fig5).
        scenario: String,
        /// Output directory [default: runs/<scenario-name>/].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override the scenario's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Override a field: --set law.beta=2.5 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Do not draw plots.
        #[arg(long)]
        no_plots: bool,
        /// Also write an animated formation.gif.
        #[arg(long)]
        animate: bool,
        /// Also write replay.html: the run in 3-D in one self-contained page.
        #[arg(long)]
        html: bool,
        /// No progress bar and no text summary.
        #[arg(long)]
        quiet: bool,
        /// Refuse a timeseries.csv larger than this many GB (estimated
        /// before running; `shoal check` prints the estimate).
        #[arg(long, value_name = "GB", default_value_t = shoal::DEFAULT_MAX_OUTPUT_BYTES as f64 / 1e9)]
        max_output_gb: f64,
        /// Refuse a run estimated to take longer than this many hours (the
        /// estimate is made from the run's first 0.3 s; `shoal check`
        /// prints it). 0 or inf: no limit.
        #[arg(long, value_name = "HOURS", default_value_t = shoal::DEFAULT_MAX_WALL_S / 3600.0)]
        max_hours: f64,
    },
    /// Check a scenario's graph and gains against the theorems (docs/theory.md §6).
    Check {
        /// Scenario file, or the name of a bundled one.
        scenario: String,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Override a field: --set law.beta=2.5 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Do not time a pilot of the run (no run-time estimate).
        #[arg(long)]
        no_pilot: bool,
    },
    /// List the bundled scenarios.
    List,
    /// Run a parameter sweep / Monte Carlo study (docs/sweeps.md).
    Sweep {
        /// Sweep file, or the name of a bundled one (e.g. sweeps/beta-h-fig5).
        sweep: String,
        /// Output directory [default: runs/sweeps/<sweep-name>/].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Runs in parallel [default: SLURM_CPUS_PER_TASK inside a Slurm
        /// job, else all cores].
        #[arg(long, value_parser = at_least_one)]
        jobs: Option<usize>,
        /// Count the runs (of the shard) and time one as a pilot, to
        /// estimate the wall time; writes nothing.
        #[arg(long)]
        dry_run: bool,
        /// Skip runs already finished in the output directory.
        #[arg(long)]
        resume: bool,
        /// Run only slice I of N (0-based), e.g. --shard 3/16.
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// Do not draw plots.
        #[arg(long)]
        no_plots: bool,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Tune the law's gains by simulation, subject to every `check`
    /// condition (docs/tuning.md): tuned.toml, history.csv, tune.json and a
    /// convergence plot in DIR.
    Tune {
        /// Scenario file, or the name of a bundled one (e.g. paper/fig7).
        scenario: String,
        /// What to minimise: a metric (rms_error, final_error, max_error,
        /// settling_time, effort, chattering, saturation_time) or a weighted
        /// sum, e.g. "rms_error + 0.5*final_error".
        #[arg(long, default_value = "rms_error")]
        objective: String,
        /// Most candidates to evaluate (whole CMA-ES generations).
        #[arg(long, default_value_t = 300)]
        budget: usize,
        /// Seeds per candidate, averaged (the file's seed and the next
        /// ones): for scenarios with a random channel or noise.
        #[arg(long, default_value_t = 1)]
        seeds: usize,
        /// Candidates evaluated in parallel [default: as for sweeps].
        #[arg(long, value_parser = at_least_one)]
        jobs: Option<usize>,
        /// Output directory [default: runs/tune/<scenario-name>/].
        #[arg(long)]
        out: Option<PathBuf>,
        /// The optimiser's seed: the same seed gives the same answer.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Only these gains, comma-separated (e.g. alpha,beta,epsilon)
        /// [default: all of the law's].
        #[arg(long, value_delimiter = ',')]
        gains: Option<Vec<String>>,
        /// A gain's search range in its own unit, e.g. --bounds b=0.1:10
        /// (repeatable; log scale; beta and gamma absolute, not relative).
        #[arg(long = "bounds", value_name = "NAME=LO:HI")]
        bounds: Vec<String>,
        /// Do not draw the convergence plot.
        #[arg(long)]
        no_plots: bool,
        /// No progress bar and no table.
        #[arg(long)]
        quiet: bool,
    },
    /// Write replay.html (the run in 3-D, one self-contained page) for the
    /// output directory of a finished run.
    View {
        /// A run's output directory (with timeseries.csv and summary.json).
        dir: PathBuf,
    },
    /// Join the output directories of sweep shards.
    SweepMerge {
        /// Shard output directories, or directories holding them.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where to write the merged sweep.
        #[arg(long)]
        out: PathBuf,
    },
}

/// A count of parallel jobs: a whole number, at least 1.
fn at_least_one(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(_) => Err(format!("`{s}` is not a whole number")),
    }
}

fn load(name: &str, set: &[String], seed: Option<u64>) -> Result<Scenario, InputError> {
    let path = resolve(name);
    if !path.exists() {
        return Err(InputError::in_file(&path, unknown_scenario_hint(name)));
    }
    // `--seed` is the file's `seed`: it drives every random draw,
    // random layouts and graphs included.
    let mut set = set.to_vec();
    set.extend(seed.map(|s| format!("seed={s}")));
    Scenario::load(&path, &set)
}

/// Writes to standard output. A closed pipe (`shoal list | head -1`) ends
/// the program quietly with success: whoever read the output has what it
/// wanted, and the run's own files are already complete.
fn emit(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing to standard output: {e}");
        std::process::exit(2);
    }
}

fn bad_input(e: &InputError) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(2)
}

/// What to say about a scenario name that is neither a file nor bundled:
/// the bundled names in the same folder, or where to find them.
fn unknown_scenario_hint(name: &str) -> String {
    let dir = bundled_dir();
    let folder = Path::new(name).parent().unwrap_or(Path::new(""));
    let near: Vec<String> = scenarios_in(&dir.join(folder))
        .iter()
        .filter_map(|p| p.strip_prefix(&dir).ok())
        .filter(|r| !r.starts_with("sweeps"))
        .map(|r| r.with_extension("").display().to_string())
        .collect();
    if near.is_empty() || folder.as_os_str().is_empty() {
        format!("no such scenario file, and `{name}` is not a bundled scenario (`shoal list` lists them)")
    } else {
        format!(
            "no such scenario file, and `{name}` is not a bundled scenario; bundled ones there: {}",
            near.join(", ")
        )
    }
}

fn scenarios_in(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "toml") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The exit code of a command stopped by SIGINT or SIGTERM (128 + SIGINT,
/// as shells report an interrupted command).
const INTERRUPTED: u8 = 130;

/// A flag the first SIGINT (Ctrl-C) or SIGTERM sets: a run stops within
/// [`shoal_sim::STOP_LATENCY`] and keeps what it recorded, sweeps and
/// tunings stop at the next run or candidate and keep what they have. A
/// second signal exits at once (130).
fn interrupt_flag() -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    let interrupted = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = interrupted.clone();
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, std::sync::atomic::Ordering::Relaxed) {
            std::process::exit(INTERRUPTED.into());
        }
    });
    interrupted
}

/// For commands with nothing to keep (`check`): SIGINT or SIGTERM exits at
/// once (130), even where the shell started us ignoring SIGINT.
fn exit_on_interrupt() {
    let _ = ctrlc::set_handler(|| std::process::exit(INTERRUPTED.into()));
}

/// The exit code of a sweep or tuning that failed: 2 when the request or
/// an input was wrong, 1 when running failed.
fn failure_code(e: &anyhow::Error) -> ExitCode {
    let bad =
        e.downcast_ref::<sweep::BadRequest>().is_some() || e.downcast_ref::<InputError>().is_some();
    ExitCode::from(if bad { 2 } else { 1 })
}

fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (i, n) = s.split_once('/').ok_or("expected I/N, e.g. 0/4")?;
    let i: usize = i
        .trim()
        .parse()
        .map_err(|_| format!("`{i}` is not a whole number"))?;
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| format!("`{n}` is not a whole number"))?;
    if n == 0 || i >= n {
        return Err(format!("need 0 <= I < N, got {i}/{n}"));
    }
    Ok((i, n))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            scenario,
            out,
            seed,
            set,
            no_plots,
            animate,
            html,
            quiet,
            max_output_gb,
            max_hours,
        } => {
            let sc = match load(&scenario, &set, seed) {
                Ok(s) => s,
                Err(e) => return bad_input(&e),
            };
            if !(max_output_gb >= 0.0) {
                eprintln!("error: --max-output-gb: must be a number of GB >= 0");
                return ExitCode::from(2);
            }
            if let Err(e) = sc.check_output_size(max_output_gb * 1e9) {
                return bad_input(&e);
            }
            if !(max_hours >= 0.0) {
                eprintln!(
                    "error: --max-hours: must be a number of hours >= 0 (0 or inf: no limit)"
                );
                return ExitCode::from(2);
            }
            if animate && no_plots {
                eprintln!("error: --animate draws formation.gif with the plots; it cannot be combined with --no-plots");
                return ExitCode::from(2);
            }
            let out = out.unwrap_or_else(|| PathBuf::from("runs").join(&sc.name));
            // Refused before simulating, not after.
            if out.exists() && !out.is_dir() {
                eprintln!(
                    "error: --out {}: is a file; the outputs go into a directory",
                    out.display()
                );
                return ExitCode::from(2);
            }
            let opts = shoal::RunOptions {
                out,
                plots: !no_plots,
                animate,
                html,
                quiet,
                stop: Some(interrupt_flag()),
                max_wall_s: (max_hours > 0.0 && max_hours.is_finite())
                    .then_some(max_hours * 3600.0),
            };
            match shoal::run(&sc, &opts) {
                Ok(r) if r.summary.stopped() => {
                    if quiet {
                        eprintln!(
                            "interrupted at t = {:.3} s: partial outputs in {}/",
                            r.summary.t_end,
                            r.out.display()
                        );
                    } else {
                        eprint!("{}", shoal::text_summary(&sc, &r));
                    }
                    ExitCode::from(INTERRUPTED)
                }
                Ok(r) => {
                    if !quiet {
                        emit(&shoal::text_summary(&sc, &r));
                    }
                    if r.summary.diverged() || !r.summary.violations().is_empty() {
                        ExitCode::from(1)
                    } else {
                        ExitCode::SUCCESS
                    }
                }
                Err(e) => {
                    eprintln!("error: {}: {e:#}", sc.path.display());
                    ExitCode::from(2)
                }
            }
        }
        Command::Check {
            scenario,
            json,
            set,
            no_pilot,
        } => {
            exit_on_interrupt();
            let sc = match load(&scenario, &set, None) {
                Ok(s) => s,
                Err(e) => return bad_input(&e),
            };
            let checked = shoal::check(&sc).and_then(|mut c| {
                if !no_pilot {
                    c.run_time = Some(shoal::estimate(&sc)?);
                }
                Ok(c)
            });
            match checked {
                Ok(c) => {
                    if json {
                        emit(
                            &(serde_json::to_string_pretty(&c.json(&sc)).expect("serialisable")
                                + "\n"),
                        );
                    } else {
                        emit(&c.text(&sc));
                    }
                    ExitCode::from(c.verdict().exit_code())
                }
                Err(e) => {
                    eprintln!("error: {}: {e:#}", sc.path.display());
                    ExitCode::from(2)
                }
            }
        }
        Command::Sweep {
            sweep,
            out,
            jobs,
            resume,
            shard,
            no_plots,
            quiet,
            dry_run,
        } => {
            let sw = match sweep::Sweep::load(&resolve(&sweep)) {
                Ok(s) => s,
                Err(e) => return bad_input(&e),
            };
            let shard = match shard.as_deref().map(parse_shard) {
                None => None,
                Some(Ok(s)) => Some(s),
                Some(Err(m)) => {
                    eprintln!("error: --shard: {m}");
                    return ExitCode::from(2);
                }
            };
            let jobs = jobs.unwrap_or_else(sweep::default_jobs);
            if dry_run {
                return match sweep::dry_run(&sw, shard, jobs) {
                    Ok(d) => {
                        let which = match shard {
                            Some((i, n)) => {
                                format!("shard {i}/{n}: {} of {} runs", d.runs, d.total)
                            }
                            None => format!("{} runs", d.runs),
                        };
                        emit(&format!(
                            "sweep {}: {which}; pilot run {}; about {} with --jobs {jobs}\n",
                            sw.name,
                            sweep::duration_text(d.pilot_s),
                            sweep::duration_text(d.estimate_s)
                        ));
                        ExitCode::SUCCESS
                    }
                    Err(e) => {
                        eprintln!("error: {}: {e:#}", sw.path.display());
                        ExitCode::from(2)
                    }
                };
            }
            let opts = sweep::SweepOptions {
                out: out.unwrap_or_else(|| PathBuf::from("runs/sweeps").join(&sw.name)),
                jobs,
                resume,
                shard,
                quiet,
                plots: !no_plots,
            };
            let interrupted = interrupt_flag();
            match sweep::run(&sw, &opts, &interrupted) {
                Ok(diverged) => {
                    if !quiet {
                        let total = sw.runs().len();
                        let share = match opts.shard {
                            Some((i, n)) => format!(
                                "shard {i}/{n}: {} of {total} runs",
                                sweep::shard_size(total, opts.shard)
                            ),
                            None => format!("{total} runs"),
                        };
                        emit(&format!(
                            "sweep {}: {share} ({diverged} diverged) in {}/\n",
                            sw.name,
                            opts.out.display()
                        ));
                    }
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {}: {e:#}", sw.path.display());
                    failure_code(&e)
                }
            }
        }
        Command::Tune {
            scenario,
            objective,
            budget,
            seeds,
            jobs,
            out,
            seed,
            gains,
            bounds,
            no_plots,
            quiet,
        } => {
            let mut parsed = Vec::new();
            for b in &bounds {
                match b.parse::<shoal::tune::Bound>() {
                    Ok(v) => parsed.push(v),
                    Err(m) => {
                        eprintln!("error: --bounds {b}: {m}");
                        return ExitCode::from(2);
                    }
                }
            }
            let sc = match load(&scenario, &[], None) {
                Ok(s) => s,
                Err(e) => return bad_input(&e),
            };
            let objective = match shoal::tune::Objective::parse(&objective) {
                Ok(o) => o,
                Err(m) => {
                    eprintln!("error: --objective: {m}");
                    return ExitCode::from(2);
                }
            };
            let opts = shoal::tune::TuneOptions {
                objective,
                budget,
                seeds,
                jobs: jobs.unwrap_or_else(sweep::default_jobs),
                out: out.unwrap_or_else(|| PathBuf::from("runs/tune").join(&sc.name)),
                seed,
                gains,
                bounds: parsed,
                quiet,
                plots: !no_plots,
            };
            let interrupted = interrupt_flag();
            let started = std::time::Instant::now();
            match shoal::tune::tune(&sc.path, &opts, &interrupted) {
                Ok(t) => {
                    if !quiet {
                        emit(&shoal::tune::text(&t, &opts, &sc.name));
                        // The wall time the docs quote (not in tune.json,
                        // whose bytes do not depend on the machine).
                        emit(&format!(
                            "took {:.1} s on {} job(s)\n",
                            started.elapsed().as_secs_f64(),
                            opts.jobs
                        ));
                    }
                    if t.after.is_some() {
                        ExitCode::SUCCESS
                    } else {
                        // A failure is said even under --quiet: why nothing
                        // but the history was written.
                        if quiet {
                            eprint!("{}", shoal::tune::text(&t, &opts, &sc.name));
                        }
                        ExitCode::from(1)
                    }
                }
                Err(e) => {
                    eprintln!("error: {}: {e:#}", sc.path.display());
                    failure_code(&e)
                }
            }
        }
        Command::View { dir } => {
            for f in ["timeseries.csv", "summary.json"] {
                if !dir.join(f).is_file() {
                    eprintln!(
                        "error: {}: not a run's output directory (no {f})",
                        dir.display()
                    );
                    return ExitCode::from(2);
                }
            }
            match shoal::replay(&dir) {
                Ok(p) => {
                    println!("wrote {}", p.display());
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::from(2)
                }
            }
        }
        Command::SweepMerge { dirs, out } => {
            match sweep::shard_dirs(&dirs, &out).and_then(|d| sweep::merge(&d, &out)) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: sweep-merge: {e:#}");
                    ExitCode::from(2)
                }
            }
        }
        Command::List => {
            let dir = bundled_dir();
            let (sweeps, scenarios): (Vec<PathBuf>, Vec<PathBuf>) = scenarios_in(&dir)
                .into_iter()
                .partition(|p| p.strip_prefix(&dir).is_ok_and(|r| r.starts_with("sweeps")));
            for (k, p) in scenarios.iter().chain(&sweeps).enumerate() {
                if k == scenarios.len() {
                    emit("\nsweeps (shoal sweep scenarios/<name>.toml):\n");
                }
                let rel = p.strip_prefix(&dir).unwrap_or(p).with_extension("");
                let desc = std::fs::read_to_string(p)
                    .ok()
                    .and_then(|s| toml::from_str::<toml::Table>(&s).ok())
                    .and_then(|t| {
                        t.get("description")
                            .and_then(|d| d.as_str())
                            .map(str::to_string)
                    })
                    .unwrap_or_default();
                emit(&format!("{:<34} {}\n", rel.display(), desc));
            }
            ExitCode::SUCCESS
        }
    }
}
