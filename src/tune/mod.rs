//! `shoal tune`: gains designed by the theorems and tuned by simulation
//! (docs/theory.md §11, docs/tuning.md).
//!
//! * `space`: which gains, their bounds, the optimiser's unit box.
//! * `evaluate`: one candidate — `check` (rejected if any condition
//!   fails), then the simulation over the seeds, and its score.
//! * `output`: `tuned.toml` (the file with its comments and layout,
//!   gains replaced), `history.csv`, `tune.json`, the before/after table.
//!
//! The optimiser is CMA-ES (the `cmaes` crate) on the unit box, seeded by
//! `--seed`: its samples are drawn in order from one ChaCha stream and a
//! generation's candidates are evaluated in parallel but collected in
//! sampling order, so the same command gives the same `tuned.toml` on any
//! number of threads. Each candidate is a pure function of its gains
//! (scenario + seeds), so the history is too.

pub(crate) mod evaluate;
mod output;
mod space;

pub use evaluate::Objective;
pub use output::text;
pub use space::{Bound, COUPLING_NEGLIGIBLE};

use crate::sweep::BadRequest;
use cmaes::{CMAESOptions, DVector, TerminationReason};
use evaluate::{Evaluation, Problem, Status};
use space::Space;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// CMA-ES's initial step size on the unit box: a fifth of every range
/// (about one decade of a four-decade range), wide enough to leave a start
/// that `check` rejects, narrow enough to refine it.
pub const SIGMA0: f64 = 0.2;

/// What `shoal tune` was asked.
#[derive(Debug, Clone)]
pub struct TuneOptions {
    /// What is minimised.
    pub objective: Objective,
    /// Largest number of candidates evaluated (whole generations).
    pub budget: usize,
    /// Seeds per candidate (the file's seed, then the next ones).
    pub seeds: usize,
    /// Candidates evaluated in parallel.
    pub jobs: usize,
    /// Output directory.
    pub out: PathBuf,
    /// The optimiser's seed.
    pub seed: u64,
    /// The gains to search (`None`: all of the law's: `shoal tune --help`).
    pub gains: Option<Vec<String>>,
    /// Search ranges set by the user (`--bounds`).
    pub bounds: Vec<Bound>,
    /// No progress bar.
    pub quiet: bool,
    /// Draw the convergence plot.
    pub plots: bool,
}

/// One row of the history.
#[derive(Debug, Clone)]
pub struct Record {
    /// 1-based evaluation number (0 is the file as it is).
    pub evaluation: usize,
    /// CMA-ES generation (0 for the file).
    pub generation: usize,
    /// The optimiser's point, clamped to the unit box (`None` for the file).
    pub u: Option<Vec<f64>>,
    /// The candidate.
    pub eval: Evaluation,
    /// Its score (what the optimiser saw).
    pub score: f64,
    /// The best objective of an `ok` candidate so far (the file's included).
    pub best: Option<f64>,
}

/// What a tuning produced.
#[derive(Debug, Clone)]
pub struct Tuned {
    /// The search space.
    pub space: Space,
    /// The file as it is.
    pub before: Evaluation,
    /// `tuned.toml` as written, evaluated from the written file.
    pub after: Option<Evaluation>,
    /// Every evaluation, in order.
    pub history: Vec<Record>,
    /// Why the search stopped.
    pub stopped: String,
    /// CMA-ES population size.
    pub population: usize,
    /// The seeds every candidate ran with.
    pub seeds: Vec<Option<u64>>,
}

impl Tuned {
    /// The `ok` record with the smallest objective (the file's own record
    /// included; the earliest of equals). Ranked by the objective, not the
    /// score: the score's penalty for a point outside the box only steers
    /// the optimiser, the gains evaluated are the clamped ones.
    pub fn best(&self) -> Option<&Record> {
        self.history
            .iter()
            .filter(|r| r.eval.status == Status::Ok)
            .filter(|r| r.eval.objective.is_some_and(f64::is_finite))
            .min_by(|a, b| {
                let o = |r: &Record| r.eval.objective.unwrap_or(f64::INFINITY);
                o(a).total_cmp(&o(b)).then(a.evaluation.cmp(&b.evaluation))
            })
    }

    /// The best candidate's gains that lie on an end of their range, as
    /// `(name, "lower" | "upper")`: the optimum may lie beyond.
    pub fn at_bounds(&self) -> Vec<(&'static str, &'static str)> {
        let Some(u) = self.best().and_then(|b| b.u.as_ref()) else {
            return Vec::new();
        };
        self.space
            .gains
            .iter()
            .zip(u)
            .filter_map(|(g, &x)| match x {
                x if x <= 1e-6 => Some((g.name, "lower")),
                x if x >= 1.0 - 1e-6 => Some((g.name, "upper")),
                _ => None,
            })
            .collect()
    }

    /// What to warn of in the tuned gains: a follower coupling so weak
    /// beside the leader's (`b/b⁰` below [`COUPLING_NEGLIGIBLE`]) that the
    /// law is leader tracking.
    pub fn warnings(&self) -> Vec<String> {
        let Some(best) = self.best().filter(|b| b.evaluation > 0) else {
            return Vec::new();
        };
        match self.space.coupling(&best.eval.gains) {
            Some(r) if r < COUPLING_NEGLIGIBLE => vec![format!(
                "the tuned follower weight is b/b0 = {r:.3e} of the leader's: the neighbour terms are negligible and each follower tracks the leader alone (leader tracking, not consensus; law C's connectivity maintenance acts through b); to keep the coupling, bound it: --bounds b=LO:HI"
            )],
            _ => Vec::new(),
        }
    }

    /// The conditions every candidate `check` rejected failed (what no
    /// gain in the box satisfies), when none passed.
    pub fn always_failed(&self) -> Vec<String> {
        let tried: Vec<&Record> = self.history[1..].iter().collect();
        if tried.is_empty() || tried.iter().any(|r| r.eval.status != Status::Rejected) {
            return Vec::new();
        }
        tried[0]
            .eval
            .failed
            .iter()
            .filter(|c| tried.iter().all(|r| r.eval.failed.contains(c)))
            .cloned()
            .collect()
    }
}

/// Most seeds per candidate (`--seeds`): each candidate is simulated once
/// per seed, so ten thousand is already a day's tuning for most scenarios;
/// past it the count is a mistake, refused before anything is allocated.
pub const MAX_SEEDS: usize = 10_000;

/// CMA-ES's default population for `dim` variables, `4 + ⌊3 ln dim⌋`.
pub fn population(dim: usize) -> usize {
    4 + (3.0 * (dim as f64).ln()).floor() as usize
}

/// Tunes the scenario at `path`; writes every output into `opts.out`
/// (through `DIR.incomplete/`, renamed when complete, as `run` does: a
/// directory never mixes two tunings' files).
pub fn tune(path: &Path, opts: &TuneOptions, interrupted: &AtomicBool) -> anyhow::Result<Tuned> {
    let sc = crate::scenario::Scenario::load(path, &[])?;
    let report = crate::check::check(&sc)?.report;
    let space =
        Space::new(&sc, &report, opts.gains.as_deref(), &opts.bounds).map_err(BadRequest)?;
    let lambda = population(space.gains.len());
    if opts.budget < lambda {
        return Err(BadRequest(format!(
            "--budget {} is less than one CMA-ES generation ({lambda} candidates for {} gains)",
            opts.budget,
            space.gains.len()
        ))
        .into());
    }
    if opts.seeds == 0 {
        return Err(BadRequest("--seeds must be at least 1".into()).into());
    }
    if opts.seeds > MAX_SEEDS {
        return Err(BadRequest(format!(
            "--seeds {} is more than {MAX_SEEDS}: every candidate is simulated once per seed (and the list alone would take {:.1} GB)",
            opts.seeds,
            (opts.seeds * std::mem::size_of::<Option<u64>>()) as f64 / 1e9
        ))
        .into());
    }
    let seeds: Vec<Option<u64>> = if opts.seeds == 1 {
        vec![None]
    } else {
        (0..opts.seeds as u64)
            .map(|k| Some(sc.config.seed.wrapping_add(k)))
            .collect()
    };
    let problem = Problem {
        path,
        space: &space,
        objective: &opts.objective,
        seeds: &seeds,
    };
    let staging = crate::run::staging_dir(&opts.out);
    if staging.exists() {
        std::fs::remove_dir_all(&staging)?;
    }
    std::fs::create_dir_all(&staging)?;
    let before = problem.evaluate(None, true)?;
    let mut history = vec![Record {
        evaluation: 0,
        generation: 0,
        u: None,
        score: before.score(),
        best: (before.status == Status::Ok).then(|| before.objective.unwrap_or(f64::NAN)),
        eval: before.clone(),
    }];
    let generations = opts.budget / lambda;
    let bar = (!opts.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr())).then(|| {
        let b = indicatif::ProgressBar::new((generations * lambda) as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} candidates (eta {eta}) {msg}",
            )
            .expect("valid template"),
        );
        b
    });
    let generation: Mutex<Vec<(Vec<f64>, Evaluation, f64)>> = Mutex::new(Vec::new());
    let failure: Mutex<Option<String>> = Mutex::new(None);
    let objective = |u: &DVector<f64>| -> f64 {
        if interrupted.load(Ordering::Relaxed) {
            return f64::NAN;
        }
        let u: Vec<f64> = u.iter().copied().collect();
        match problem.evaluate(Some(&space.values(&u)), false) {
            Ok(e) => {
                let score = e.score() * (1.0 + space::outside(&u));
                generation.lock().expect("no panic").push((u, e, score));
                if let Some(b) = &bar {
                    b.inc(1);
                }
                score
            }
            Err(err) => {
                failure
                    .lock()
                    .expect("no panic")
                    .get_or_insert(format!("{err:#}"));
                f64::NAN
            }
        }
    };
    let mut cma = CMAESOptions::new(space.start(), SIGMA0)
        .population_size(lambda)
        .max_generations(generations)
        .seed(opts.seed)
        .build(objective)
        .map_err(|e| anyhow::anyhow!("CMA-ES options: {e:?}"))?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()?;
    let mut best = history[0].best;
    let stopped = pool.install(|| loop {
        let end = cma.next_parallel();
        // This generation's candidates, in a fixed order (their box
        // coordinates): the optimiser's own sampling order is not exposed.
        let mut g = std::mem::take(&mut *generation.lock().expect("no panic"));
        g.sort_by(|a, b| {
            a.0.iter()
                .zip(&b.0)
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        let gen_no = history.last().map_or(0, |r| r.generation) + 1;
        for (u, e, score) in g {
            if e.status == Status::Ok {
                let o = e.objective.unwrap_or(f64::INFINITY);
                best = Some(best.map_or(o, |b: f64| b.min(o)));
            }
            history.push(Record {
                evaluation: history.len(),
                generation: gen_no,
                u: Some(u.iter().map(|x| x.clamp(0.0, 1.0)).collect()),
                eval: e,
                score,
                best,
            });
        }
        if let (Some(b), Some(v)) = (&bar, best) {
            b.set_message(format!("best {} {v:.4}", opts.objective.text()));
        }
        if interrupted.load(Ordering::Relaxed) {
            break "interrupted (Ctrl-C): the best candidate so far is kept".to_string();
        }
        if let Some(end) = end {
            break stop_reason(&end.reasons);
        }
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if let Some(e) = failure.lock().expect("no panic").take() {
        anyhow::bail!("a candidate could not be evaluated: {e}");
    }
    let mut tuned = Tuned {
        space: space.clone(),
        before,
        after: None,
        history,
        stopped,
        population: lambda,
        seeds: seeds.clone(),
    };
    if let Some(best) = tuned.best().cloned() {
        let tuned_path = staging.join("tuned.toml");
        let src = std::fs::read_to_string(path)?;
        let text = output::tuned_toml(&src, &tuned, &best, opts)?;
        crate::sweep::write_atomic(&tuned_path, &text)?;
        // The written file itself, evaluated: what a user running it gets.
        let check_of_written = Problem {
            path: &tuned_path,
            ..problem
        };
        let mut after = check_of_written.evaluate(None, true)?;
        after.gains = best.eval.gains.clone();
        tuned.after = Some(after);
    }
    output::write(&tuned, opts, &staging)?;
    if opts.out.exists() {
        std::fs::remove_dir_all(&opts.out)?;
    }
    std::fs::rename(&staging, &opts.out)?;
    Ok(tuned)
}

fn stop_reason(reasons: &[TerminationReason]) -> String {
    if reasons.contains(&TerminationReason::MaxGenerations) {
        return "budget used".into();
    }
    if reasons.contains(&TerminationReason::InvalidFunctionValue) {
        return "interrupted".into();
    }
    let names: Vec<String> = reasons.iter().map(|r| format!("{r:?}")).collect();
    format!("converged ({})", names.join(", "))
}
