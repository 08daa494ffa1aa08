//! `shoal sweep` and `shoal sweep-merge`: parameter grids × seeds, run in
//! parallel, resumable, shardable across a cluster (docs/sweeps.md).
//!
//! A sweep expands to runs in a stable order: the cartesian product of the
//! axes (the first axis varies slowest), and for each grid point every seed.
//! Run `k` of that order is written to `DIR/runs/k.json` (write, then
//! rename, so a file is either whole or absent); `--resume` skips the runs
//! whose file exists; `--shard I/N` takes the runs with `k mod N = I`.
//! `results.csv` and `summary.csv` are assembled from the run files.

use crate::input::{InputError, Locator};
use crate::scenario::Scenario;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

pub use merge::merge;
use size::check_size;
pub use size::MAX_RUNS;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    name: Option<String>,
    description: Option<String>,
    base: String,
    seeds: Option<u64>,
    seed_list: Option<Vec<u64>>,
    metrics: Option<Vec<String>>,
    #[serde(default)]
    set: Vec<String>,
    axis: Vec<AxisSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisSpec {
    key: String,
    values: Option<Vec<toml::Value>>,
    start: Option<f64>,
    stop: Option<f64>,
    steps: Option<usize>,
}

/// Metrics a sweep can collect (from a run's summary).
pub const METRICS: &[&str] = &[
    "rms_error",
    "max_error",
    "final_error",
    "settling_time",
    "effort",
    "chattering",
    "saturation_time",
    "min_distance",
    "min_lambda_min",
    "min_slack",
    "breaks",
    "delivered_fraction",
];

/// The unit of a sweep metric (docs/theory.md §7), for axis and colour-bar
/// labels: `""` when it has none. Effort and chattering are in the law's
/// command (m/s² for second-order laws on point masses, N and N·m for
/// vessels' forces), so they say "command".
pub fn metric_unit(name: &str) -> &'static str {
    match name {
        "rms_error" | "max_error" | "final_error" | "min_distance" | "min_slack" => "m",
        "settling_time" | "saturation_time" => "s",
        "effort" => "command x s",
        "chattering" => "command",
        "breaks" => "count",
        "delivered_fraction" => "fraction of frames",
        _ => "",
    }
}

/// What a heat map's empty (n/a) cell means for a metric.
pub fn metric_missing(name: &str) -> &'static str {
    match name {
        "settling_time" => "n/a: not settled",
        "min_distance" => "n/a: one follower",
        "min_lambda_min" | "min_slack" | "breaks" => "n/a: no maintained graph",
        "delivered_fraction" => "n/a: no channel",
        _ => "n/a: no value",
    }
}

/// A validated sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// Name (file stem unless given).
    pub name: String,
    /// The sweep file.
    pub path: PathBuf,
    /// The base scenario file.
    pub base: PathBuf,
    /// Overrides applied to every run.
    pub set: Vec<String>,
    /// (dotted key, values as TOML text).
    pub axes: Vec<(String, Vec<String>)>,
    /// Seeds of every grid point.
    pub seeds: Vec<u64>,
    /// Metrics collected.
    pub metrics: Vec<String>,
}

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Position in the stable order.
    pub index: usize,
    /// Grid point number.
    pub point: usize,
    /// Axis values (TOML text), one per axis.
    pub values: Vec<String>,
    /// Seed.
    pub seed: u64,
}

/// A finished run, as stored in `runs/<index>.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Position in the stable order.
    pub index: usize,
    /// Grid point number.
    pub point: usize,
    /// Axis values.
    pub values: Vec<String>,
    /// Seed.
    pub seed: u64,
    /// Metric values (NaN-free: `None` when not applicable).
    pub metrics: Vec<Option<f64>>,
    /// Whether the run diverged.
    pub diverged: bool,
    /// Whether it broke a safety limit (separation, depth envelope;
    /// docs/theory.md §14). Absent in records of older versions: false.
    #[serde(default)]
    pub violated: bool,
    /// Wall time of the simulation loop (s).
    pub loop_wall_time_s: f64,
}

fn fmt_value(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("\"{s}\""),
        other => other.to_string(),
    }
}

impl Sweep {
    /// Reads and validates a sweep file (its base scenario is validated with
    /// the first value of every axis).
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let src = std::fs::read_to_string(path)
            .map_err(|e| InputError::in_file(path, format!("cannot read: {e}")))?;
        let l = Locator {
            file: path,
            src: &src,
        };
        let f: SweepFile = toml::from_str(&src).map_err(|e| l.toml_error(&e))?;
        let base = path.parent().unwrap_or(Path::new(".")).join(&f.base);
        if !base.exists() {
            return Err(l.err(
                "base",
                format!("scenario {} does not exist", base.display()),
            ));
        }
        if f.axis.is_empty() {
            return Err(l.err("axis", "a sweep needs at least one [[axis]]"));
        }
        // Sizes first, before anything proportional to them is allocated
        // (or every axis value loaded as a scenario).
        check_size(&l, &f)?;
        let mut axes = Vec::new();
        for (k, a) in f.axis.iter().enumerate() {
            let field = format!("axis.{k}");
            let values: Vec<String> = match (&a.values, a.start, a.stop, a.steps) {
                (Some(v), None, None, None) => {
                    if v.is_empty() {
                        return Err(l.err(&format!("{field}.values"), "is empty"));
                    }
                    v.iter().map(fmt_value).collect()
                }
                (None, Some(s), Some(e), Some(n)) => {
                    if n < 2 || !s.is_finite() || !e.is_finite() {
                        return Err(l.err(
                            &format!("{field}.steps"),
                            "a range needs finite start, stop and steps >= 2",
                        ));
                    }
                    (0..n)
                        .map(|i| format!("{:?}", s + (e - s) * i as f64 / (n - 1) as f64))
                        .collect()
                }
                _ => {
                    return Err(l.err(
                        &field,
                        "give either `values` or `start`, `stop` and `steps`",
                    ));
                }
            };
            if axes
                .iter()
                .any(|(key, _): &(String, Vec<String>)| key == &a.key)
            {
                return Err(l.err(
                    &format!("{field}.key"),
                    format!("`{}` is swept twice", a.key),
                ));
            }
            axes.push((a.key.clone(), values));
        }
        let seeds = match (f.seeds, &f.seed_list) {
            (Some(_), Some(_)) => {
                return Err(l.err("seed_list", "give `seeds` or `seed_list`, not both"))
            }
            (Some(0), None) => return Err(l.err("seeds", "must be at least 1")),
            (Some(n), None) => (0..n).collect(),
            (None, Some(v)) if !v.is_empty() => v.clone(),
            (None, Some(_)) => return Err(l.err("seed_list", "is empty")),
            (None, None) => vec![0],
        };
        let metrics = f
            .metrics
            .unwrap_or_else(|| vec!["rms_error".into(), "final_error".into(), "max_error".into()]);
        for (k, m) in metrics.iter().enumerate() {
            if !METRICS.contains(&m.as_str()) {
                return Err(l.err(
                    &format!("metrics.{k}"),
                    format!("`{m}` is not one of: {}", METRICS.join(", ")),
                ));
            }
        }
        let sweep = Self {
            name: f.name.unwrap_or_else(|| {
                path.file_stem()
                    .map_or("sweep".into(), |s| s.to_string_lossy().into_owned())
            }),
            path: path.to_path_buf(),
            base,
            set: f.set,
            axes,
            seeds,
            metrics,
        };
        let _ = f.description;
        // The base with the fixed overrides must be valid; then every axis
        // value on its own (so a bad key or value is blamed on its axis).
        let check = |extra: Option<String>| -> Result<(), InputError> {
            let mut set = sweep.set.clone();
            set.extend(extra);
            Scenario::load(&sweep.base, &set).map(|_| ())
        };
        check(None).map_err(|e| {
            l.err(
                "set",
                format!("the base scenario with these overrides is invalid: {e}"),
            )
        })?;
        for (k, (key, values)) in sweep.axes.iter().enumerate() {
            for v in values {
                check(Some(format!("{key}={v}"))).map_err(|e| {
                    l.err(
                        &format!("axis.{k}"),
                        format!("{key} = {v} gives an invalid scenario: {e}"),
                    )
                })?;
            }
        }
        Ok(sweep)
    }

    /// Every run, in the stable order.
    pub fn runs(&self) -> Vec<RunSpec> {
        let mut points: Vec<Vec<String>> = vec![Vec::new()];
        for (_, values) in &self.axes {
            points = points
                .into_iter()
                .flat_map(|p| {
                    values.iter().map(move |v| {
                        let mut q = p.clone();
                        q.push(v.clone());
                        q
                    })
                })
                .collect();
        }
        let mut out = Vec::with_capacity(points.len() * self.seeds.len());
        for (point, values) in points.into_iter().enumerate() {
            for &seed in &self.seeds {
                out.push(RunSpec {
                    index: out.len(),
                    point,
                    values: values.clone(),
                    seed,
                });
            }
        }
        out
    }

    /// The scenario of one grid point and seed.
    pub fn scenario(&self, values: &[String], seed: u64) -> Result<Scenario, InputError> {
        let mut set = self.set.clone();
        for ((key, _), v) in self.axes.iter().zip(values) {
            set.push(format!("{key}={v}"));
        }
        // The run's seed is the file's `seed` (random layouts included).
        set.push(format!("seed={seed}"));
        let mut sc = Scenario::load(&self.base, &set)?;
        // Runs execute side by side; each one stays on one thread.
        sc.config.parallel = false;
        Ok(sc)
    }
}

/// The value of sweep metric `name` for a run (`None` when it does not
/// apply or is not finite); `shoal tune`'s objectives use it too.
pub(crate) fn metric(name: &str, s: &shoal_sim::Summary) -> Option<f64> {
    let o = &s.overall;
    let c = s.connectivity.as_ref();
    match name {
        "rms_error" => Some(o.rms_error),
        "max_error" => Some(o.max_error),
        "final_error" => Some(o.final_error),
        "settling_time" => o.settling_time,
        "effort" => Some(o.effort),
        "chattering" => Some(o.chattering),
        "saturation_time" => Some(o.saturation_time),
        "min_distance" => s.min_distance,
        "min_lambda_min" => c.and_then(|c| c.min_lambda_min),
        "min_slack" => c.and_then(|c| c.min_slack),
        "breaks" => c.map(|c| c.breaks.len() as f64),
        "delivered_fraction" => s
            .packets
            .map(|p| p.delivered as f64 / (p.sent.max(1)) as f64),
        _ => None,
    }
    .filter(|v| v.is_finite())
}

/// Writes `text` to `path` atomically (temporary file, then rename).
pub fn write_atomic(path: &Path, text: &str) -> std::io::Result<()> {
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)
}

/// Options of `shoal sweep`.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Parallel runs.
    pub jobs: usize,
    /// Skip finished runs.
    pub resume: bool,
    /// `(I, N)`: run only the I-th of N slices.
    pub shard: Option<(usize, usize)>,
    /// No progress bar.
    pub quiet: bool,
    /// Draw plots.
    pub plots: bool,
}

fn manifest(sweep: &Sweep, total: usize) -> serde_json::Value {
    serde_json::json!({
        "sweep": sweep.name,
        "base": sweep.base.display().to_string(),
        "axes": sweep.axes.iter().map(|(k, v)| serde_json::json!({"key": k, "values": v})).collect::<Vec<_>>(),
        "seeds": sweep.seeds,
        "metrics": sweep.metrics,
        "total_runs": total,
    })
}

/// A mistake in what the user asked for (exit code 2), as opposed to a
/// failure while running.
#[derive(Debug)]
pub struct BadRequest(pub String);

impl std::fmt::Display for BadRequest {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadRequest {}

/// How many runs of the sweep `shard` holds (all of them without a shard).
pub fn shard_size(total: usize, shard: Option<(usize, usize)>) -> usize {
    match shard {
        None => total,
        Some((i, n)) => (0..total).filter(|k| k % n == i).count(),
    }
}

/// What `shoal sweep --dry-run` reports: the runs a shard holds and an
/// estimate of its wall time from a pilot (its first run, timed).
#[derive(Debug, Clone, PartialEq)]
pub struct DryRun {
    /// Runs in the whole sweep.
    pub total: usize,
    /// Runs in this shard (all of them without `--shard`).
    pub runs: usize,
    /// Wall time of the pilot run (s), the whole `simulate` call.
    pub pilot_s: f64,
    /// `pilot_s × runs / min(jobs, runs)` (s): runs are alike in a grid over
    /// gains or seeds; a grid over durations or fleet sizes is not, and the
    /// estimate says only what its first run costs.
    pub estimate_s: f64,
}

pub use crate::limits::duration_text;

/// Counts the shard's runs and times its first one; writes nothing.
pub fn dry_run(
    sweep: &Sweep,
    shard: Option<(usize, usize)>,
    jobs: usize,
) -> anyhow::Result<DryRun> {
    let all = sweep.runs();
    let mine: Vec<&RunSpec> = all
        .iter()
        .filter(|r| shard.is_none_or(|(i, n)| r.index % n == i))
        .collect();
    let pilot_s = match mine.first() {
        Some(r) => {
            let sc = sweep
                .scenario(&r.values, r.seed)
                .map_err(|e| BadRequest(e.to_string()))?;
            let started = std::time::Instant::now();
            crate::run::simulate(&sc)?;
            started.elapsed().as_secs_f64()
        }
        None => 0.0,
    };
    let lanes = jobs.max(1).min(mine.len().max(1));
    Ok(DryRun {
        total: all.len(),
        runs: mine.len(),
        pilot_s,
        estimate_s: pilot_s * mine.len() as f64 / lanes as f64,
    })
}

/// Runs in parallel when `--jobs` is not given: Slurm's
/// `SLURM_CPUS_PER_TASK` inside a job, else every core.
pub fn default_jobs() -> usize {
    std::env::var("SLURM_CPUS_PER_TASK")
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        .filter(|n| *n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// The shard directories to merge: each argument that holds a
/// `sweep.json`, or else every subdirectory of it that does (a directory
/// of shards), leaving out `out` itself.
pub fn shard_dirs(args: &[PathBuf], out: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let same = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    };
    let mut dirs = Vec::new();
    for a in args {
        if a.join("sweep.json").is_file() {
            dirs.push(a.clone());
            continue;
        }
        let rd = std::fs::read_dir(a)
            .map_err(|e| BadRequest(format!("{}: not a shard directory ({e})", a.display())))?;
        let mut inner: Vec<PathBuf> = rd
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.join("sweep.json").is_file() && !same(p, out))
            .collect();
        if inner.is_empty() {
            return Err(BadRequest(format!(
                "{}: holds no sweep.json, and no shard directory holding one",
                a.display()
            ))
            .into());
        }
        inner.sort();
        dirs.extend(inner);
    }
    Ok(dirs)
}

/// Runs a sweep (or one shard of it). Returns how many runs diverged.
pub fn run(sweep: &Sweep, opts: &SweepOptions, interrupted: &AtomicBool) -> anyhow::Result<usize> {
    let runs_dir = opts.out.join("runs");
    std::fs::create_dir_all(&runs_dir)?;
    let all = sweep.runs();
    let man = manifest(sweep, all.len());
    let man_path = opts.out.join("sweep.json");
    if let Ok(old) = std::fs::read_to_string(&man_path) {
        let old: serde_json::Value = serde_json::from_str(&old)?;
        if old != man {
            return Err(BadRequest(format!(
                "{} holds a different sweep (sweep.json differs); use another --out",
                opts.out.display()
            ))
            .into());
        }
    }
    write_atomic(&man_path, &(serde_json::to_string_pretty(&man)? + "\n"))?;
    if let Some(shard) = opts.shard {
        merge::write_shard(&opts.out, shard)?;
    }
    let mine: Vec<&RunSpec> = all
        .iter()
        .filter(|r| opts.shard.is_none_or(|(i, n)| r.index % n == i))
        .filter(|r| !(opts.resume && runs_dir.join(format!("{}.json", r.index)).exists()))
        .collect();
    let bar = (!opts.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr())).then(|| {
        let b = indicatif::ProgressBar::new(mine.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} runs (eta {eta})",
            )
            .expect("valid template"),
        );
        b
    });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()?;
    let errors: Vec<String> = pool.install(|| {
        mine.par_iter()
            .filter_map(|r| {
                if interrupted.load(Ordering::Relaxed) {
                    return None;
                }
                let result = (|| -> anyhow::Result<()> {
                    let sc = sweep
                        .scenario(&r.values, r.seed)
                        .map_err(|e| anyhow::anyhow!("{e}"))?;
                    let s = crate::run::simulate(&sc)?;
                    let rec = RunRecord {
                        index: r.index,
                        point: r.point,
                        values: r.values.clone(),
                        seed: r.seed,
                        metrics: sweep.metrics.iter().map(|m| metric(m, &s)).collect(),
                        diverged: s.diverged(),
                        violated: !s.violations().is_empty(),
                        loop_wall_time_s: s.loop_wall_time_s,
                    };
                    write_atomic(
                        &runs_dir.join(format!("{}.json", r.index)),
                        &serde_json::to_string(&rec)?,
                    )?;
                    Ok(())
                })();
                if let Some(b) = &bar {
                    b.inc(1);
                }
                result.err().map(|e| format!("run {}: {e:#}", r.index))
            })
            .collect()
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if let Some(e) = errors.first() {
        anyhow::bail!("{} run(s) failed; first: {e}", errors.len());
    }
    if interrupted.load(Ordering::Relaxed) {
        anyhow::bail!("interrupted: finished runs are kept; rerun with --resume");
    }
    let records = read_records(&opts.out)?;
    let expected: Vec<usize> = all
        .iter()
        .filter(|r| opts.shard.is_none_or(|(i, n)| r.index % n == i))
        .map(|r| r.index)
        .collect();
    let present: Vec<usize> = records
        .iter()
        .map(|r| r.index)
        .filter(|i| expected.binary_search(i).is_ok())
        .collect();
    if present.len() == expected.len() && opts.shard.is_none() {
        write_tables(sweep, &opts.out, &records)?;
        if opts.plots {
            figures::plots(&opts.out, sweep, &records)
                .map_err(|e| anyhow::anyhow!("drawing sweep plots: {e}"))?;
        }
    }
    Ok(records.iter().filter(|r| r.diverged).count())
}

/// Every run record in `DIR/runs/`, sorted by index.
pub fn read_records(dir: &Path) -> anyhow::Result<Vec<RunRecord>> {
    let mut out = Vec::new();
    let runs = dir.join("runs");
    if !runs.is_dir() {
        anyhow::bail!("{} has no runs/ directory", dir.display());
    }
    for e in std::fs::read_dir(&runs)? {
        let p = e?.path();
        if p.extension().is_some_and(|x| x == "json") {
            let rec: RunRecord = serde_json::from_str(&std::fs::read_to_string(&p)?)
                .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
            out.push(rec);
        }
    }
    out.sort_by_key(|r| r.index);
    Ok(out)
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x}"))
}

/// Writes `results.csv` and `summary.csv`.
pub fn write_tables(sweep: &Sweep, dir: &Path, records: &[RunRecord]) -> anyhow::Result<()> {
    let keys: Vec<&str> = sweep.axes.iter().map(|(k, _)| k.as_str()).collect();
    let mut res = String::new();
    let mut head: Vec<String> = vec!["run".into(), "point".into()];
    head.extend(keys.iter().map(|k| k.to_string()));
    head.push("seed".into());
    head.extend(sweep.metrics.iter().cloned());
    // `wall_time_s` repeats `loop_wall_time_s` under its old name, kept for
    // one release (docs/sweeps.md).
    head.extend([
        "diverged".into(),
        "violated".into(),
        "loop_wall_time_s".into(),
        "wall_time_s".into(),
    ]);
    res.push_str(&head.join(","));
    res.push('\n');
    for r in records {
        let mut row: Vec<String> = vec![r.index.to_string(), r.point.to_string()];
        row.extend(r.values.iter().map(|v| csv_field(v)));
        row.push(r.seed.to_string());
        row.extend(r.metrics.iter().map(|m| fmt_opt(*m)));
        row.push(r.diverged.to_string());
        row.push(r.violated.to_string());
        row.push(format!("{}", r.loop_wall_time_s));
        row.push(format!("{}", r.loop_wall_time_s));
        res.push_str(&row.join(","));
        res.push('\n');
    }
    write_atomic(&dir.join("results.csv"), &res)?;
    // Per grid point: mean, std, min, max and a 95 % interval of the mean
    // (normal approximation: mean ± 1.96 std/√n) over seeds.
    let mut by_point: BTreeMap<usize, Vec<&RunRecord>> = BTreeMap::new();
    for r in records {
        by_point.entry(r.point).or_default().push(r);
    }
    let mut sum = String::new();
    let mut head: Vec<String> = vec!["point".into()];
    head.extend(keys.iter().map(|k| k.to_string()));
    head.push("runs".into());
    head.push("diverged_fraction".into());
    head.push("violated_fraction".into());
    for m in &sweep.metrics {
        for stat in ["mean", "std", "min", "max", "ci95_lo", "ci95_hi"] {
            head.push(format!("{m}_{stat}"));
        }
    }
    sum.push_str(&head.join(","));
    sum.push('\n');
    for (point, rs) in &by_point {
        let mut row = vec![point.to_string()];
        row.extend(rs[0].values.iter().map(|v| csv_field(v)));
        row.push(rs.len().to_string());
        row.push(format!(
            "{}",
            rs.iter().filter(|r| r.diverged).count() as f64 / rs.len() as f64
        ));
        row.push(format!(
            "{}",
            rs.iter().filter(|r| r.violated).count() as f64 / rs.len() as f64
        ));
        for k in 0..sweep.metrics.len() {
            let vals: Vec<f64> = rs.iter().filter_map(|r| r.metrics[k]).collect();
            let st = stats(&vals);
            row.extend(st.iter().map(|v| fmt_opt(*v)));
        }
        sum.push_str(&row.join(","));
        sum.push('\n');
    }
    write_atomic(&dir.join("summary.csv"), &sum)?;
    Ok(())
}

/// A CSV field, quoted when it must be.
pub(crate) fn csv_field(v: &str) -> String {
    if v.contains([',', '"', '\n']) {
        format!("\"{}\"", v.replace('"', "\"\""))
    } else {
        v.to_string()
    }
}

/// `[mean, std, min, max, ci_lo, ci_hi]` (`None` without data).
pub fn stats(v: &[f64]) -> [Option<f64>; 6] {
    if v.is_empty() {
        return [None; 6];
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    let sd = var.sqrt();
    let half = 1.96 * sd / n.sqrt();
    let min = v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    [
        Some(mean),
        Some(sd),
        Some(min),
        Some(max),
        Some(mean - half),
        Some(mean + half),
    ]
}

mod figures;
mod merge;
mod size;
#[cfg(test)]
mod tests;
