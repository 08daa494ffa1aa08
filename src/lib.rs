//! # shoal — the runner as a library
//!
//! Scenario files in, results out. The `shoal` binary is a thin command
//! line over this facade, and other programs (the Python package, your
//! own tools) use the same functions:
//!
//! | to… | call |
//! |---|---|
//! | read a scenario (a path or a bundled name, with `--set`-style overrides) | [`load`], or [`Scenario::parse`] for text |
//! | check it before running (docs/theory.md §6) | [`check()`] → [`Check`] ([`Check::json`], [`Check::text`]) |
//! | estimate its wall time (a short pilot) | [`estimate`] → [`RunEstimate`] |
//! | run it in memory | [`record`] → [`Recorded`]: the summary, `summary.json`'s object and the time series as contiguous columns ([`Series`]) |
//! | run it into a directory (`timeseries.csv`, `summary.json`, plots) | [`run()`] |
//! | design gains | [`tune::tune`] |
//! | sweep parameters and seeds | [`sweep::run`] |
//! | see a run in 3-D (`replay.html`, one self-contained page) | [`replay()`], or [`RunOptions::html`] |
//! | step it yourself, flying chosen followers | [`Fleet`] |
//!
//! Every scenario mistake is an [`InputError`] naming the file, line and
//! field. A program that adds laws, vehicle models, current fields or
//! channel stages declares them ([`laws::LawDecl`],
//! [`vehicles::VehicleDecl`], [`table::Kind`]) and reads and runs its
//! scenarios through its own [`registry::Registry`] ([`Scenario::load_in`],
//! [`record_in`], [`run_in`]); see `examples/` and docs/architecture.md,
//! "How to extend".
//!
//! This crate alone knows TOML, files and the terminal; the libraries
//! (`shoal-graph`, `shoal-hydro`, `shoal-consensus`, `shoal-sim`) do the
//! work.

mod check;
pub mod currents;
pub mod fleet;
pub mod input;
pub mod laws;
mod limits;
mod neighbourhoods;
mod overrides;
mod plots;
pub mod registry;
mod replay;
mod run;
mod scenario;
pub mod stages;
pub mod sweep;
pub mod table;
pub mod tune;
pub mod vehicles;

pub use check::{check, Check, Verdict};
pub use fleet::Fleet;
pub use input::InputError;
pub use limits::{
    LoopEstimate, RunEstimate, DEFAULT_MAX_OUTPUT_BYTES, DEFAULT_MAX_WALL_S, PILOT,
    WRITE_BYTES_PER_S,
};
pub use run::{
    estimate, estimate_in, record_in, run, run_in, simulate, simulate_in, text_summary, Recorded,
    RunOptions, RunResult, Series,
};
pub use scenario::Scenario;

use std::path::{Path, PathBuf};

/// Reads and validates the scenario `name` (a path, or a bundled name such
/// as `paper/fig5`) with `overrides` (`key=value`, dotted keys, as
/// `--set` takes them) applied first.
pub fn load(name: &str, overrides: &[String]) -> Result<Scenario, InputError> {
    Scenario::load(&resolve(name), overrides)
}

/// Runs `sc` and keeps what `shoal run` writes, in memory: the time
/// series are `timeseries.csv`'s numbers bit for bit, the summary its
/// `summary.json` (timing fields aside).
pub fn record(sc: &Scenario) -> anyhow::Result<Recorded> {
    record_in::<registry::Builtin>(sc, None)
}

/// Writes `replay.html` into the run directory `dir` (from its
/// `timeseries.csv` and `summary.json`) and returns its path: one page
/// with its code and data inline, to open offline in any browser.
pub fn replay(dir: &Path) -> anyhow::Result<PathBuf> {
    replay::write(dir)
}

/// Where the bundled scenarios live: `./scenarios` if present, else the
/// source tree this binary was built from.
pub fn bundled_dir() -> PathBuf {
    let local = PathBuf::from("scenarios");
    if local.is_dir() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
    }
}

/// A scenario given by path, or by the name of a bundled one (`paper/fig5`
/// for `scenarios/paper/fig5.toml`).
pub fn resolve(name: &str) -> PathBuf {
    let p = PathBuf::from(name);
    if p.exists() {
        return p;
    }
    let dir = bundled_dir();
    let with_ext = if name.ends_with(".toml") {
        name.to_string()
    } else {
        format!("{name}.toml")
    };
    let candidate = dir.join(with_ext);
    if candidate.exists() {
        candidate
    } else {
        p
    }
}
