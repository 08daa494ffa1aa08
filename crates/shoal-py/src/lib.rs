//! `shoal._shoal`: the extension module under the `shoal` Python package
//! (docs/python.md). A thin layer on the runner's library facade (the
//! `shoal` crate): scenarios are read and validated by it, `check` is its
//! report, `run` its in-memory record. What this layer adds is the
//! crossing into Python:
//!
//! * **Errors**: a scenario mistake ([`shoal::InputError`]) raises
//!   `shoal.ScenarioError` with the file, line, column, field and message
//!   the CLI prints; anything else raises `RuntimeError` with the chain of
//!   causes.
//! * **No copies**: the time series leave as numpy arrays over the Rust
//!   buffers themselves (`into_pyarray`: the memory stays on the Rust heap,
//!   owned by the array's base object), reshaped in place to
//!   `(time, agent, column)`.
//! * **The interpreter lock** is released while a run or check works, so
//!   other Python threads go on; the caller's thread polls for signals
//!   every `POLL` (20 ms) and a Ctrl-C stops the run (the engine sees the stop
//!   flag within `shoal_sim::STOP_LATENCY`) and raises
//!   `KeyboardInterrupt`.
//!
//! `RawFleet` steps the runner's [`shoal::Fleet`] (the one thing the CLI
//! does not do) and holds the lock while it steps: its calls are short.
//! Not here: any result of its own (the Python layer only reshapes what
//! this returns into named views, and builds the PettingZoo environment on
//! `Fleet`).

// pyo3's macros expand to `unsafe` blocks (FFI glue); this crate writes
// none of its own.
#![allow(unsafe_code)]

use numpy::{IntoPyArray, PyArrayMethods};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use shoal::registry::Builtin;
use shoal::{InputError, Scenario};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// How often the calling thread looks for signals (Ctrl-C) while Rust
/// works without the interpreter lock: well inside the one second a user
/// waits for Ctrl-C to act.
const POLL: Duration = Duration::from_millis(20);

/// `shoal.ScenarioError(message, file, line, column, field)` for a
/// scenario mistake (the class lives in the pure-Python layer).
fn scenario_error(py: Python<'_>, e: &InputError) -> PyErr {
    let made = (|| -> PyResult<PyErr> {
        let class = py.import("shoal")?.getattr("ScenarioError")?;
        let (line, column) = match e.at {
            Some((l, c)) => (Some(l), Some(c)),
            None => (None, None),
        };
        let value = class.call1((
            e.message.clone(),
            e.file.display().to_string(),
            line,
            column,
            e.field.clone(),
        ))?;
        Ok(PyErr::from_value(value))
    })();
    made.unwrap_or_else(|err| err)
}

/// A runner error as a Python exception: a scenario mistake found while
/// running raises `ScenarioError` too.
fn runner_error(py: Python<'_>, e: &anyhow::Error) -> PyErr {
    match e.downcast_ref::<InputError>() {
        Some(ie) => scenario_error(py, ie),
        None => PyRuntimeError::new_err(format!("{e:#}")),
    }
}

/// Runs `work` on a scoped thread without the interpreter lock, polling
/// for signals every `POLL`; a signal's exception (`KeyboardInterrupt`
/// for Ctrl-C) sets `stop`, waits for `work` to see it and is raised.
fn without_lock<T: Send>(
    py: Python<'_>,
    stop: &AtomicBool,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    std::thread::scope(|s| {
        let worker = s.spawn(work);
        loop {
            let done = py.detach(|| {
                let until = std::time::Instant::now() + POLL;
                while !worker.is_finished() && std::time::Instant::now() < until {
                    std::thread::sleep(Duration::from_millis(1));
                }
                worker.is_finished()
            });
            if done {
                break;
            }
            if let Err(signal) = py.check_signals() {
                stop.store(true, Ordering::Relaxed);
                let _ = py.detach(|| worker.join());
                return Err(signal);
            }
        }
        worker
            .join()
            .map_err(|_| PyRuntimeError::new_err("the run panicked (a bug: please report it)"))
    })
}

/// A validated scenario (`shoal.Scenario` wraps it).
#[pyclass(module = "shoal._shoal", frozen)]
struct RawScenario {
    inner: Scenario,
}

#[pymethods]
impl RawScenario {
    /// Reads the scenario `name` (a path or a bundled name such as
    /// `paper/fig5`) with `overrides` (`key=value`, as `--set` takes them).
    #[staticmethod]
    fn load(py: Python<'_>, name: &str, overrides: Vec<String>) -> PyResult<Self> {
        let path = shoal::resolve(name);
        if !path.exists() {
            let e = InputError::in_file(
                &path,
                format!(
                    "no such scenario file, and `{name}` is not a bundled scenario (shoal.bundled() lists them)"
                ),
            );
            return Err(scenario_error(py, &e));
        }
        Scenario::load(&path, &overrides)
            .map(|inner| Self { inner })
            .map_err(|e| scenario_error(py, &e))
    }

    /// Validates scenario text; `name` stands for its file in errors.
    #[staticmethod]
    fn parse(py: Python<'_>, text: &str, name: &str, overrides: Vec<String>) -> PyResult<Self> {
        Scenario::parse(Path::new(name), text, &overrides)
            .map(|inner| Self { inner })
            .map_err(|e| scenario_error(py, &e))
    }

    /// Validates a scenario given as JSON text of the TOML's tables (what
    /// the Python layer makes of a dict); `name` stands for it in errors.
    #[staticmethod]
    fn from_json(py: Python<'_>, json: &str, name: &str, overrides: Vec<String>) -> PyResult<Self> {
        let bad = |message: String| {
            scenario_error(
                py,
                &InputError {
                    file: name.into(),
                    at: None,
                    field: None,
                    message,
                },
            )
        };
        let value: toml::Value =
            serde_json::from_str(json).map_err(|e| bad(format!("not a scenario table: {e}")))?;
        let text =
            toml::to_string(&value).map_err(|e| bad(format!("cannot be written as TOML: {e}")))?;
        Self::parse(py, &text, name, overrides)
    }

    /// The file the scenario was read from (or the name given for text).
    #[getter]
    fn path(&self) -> String {
        self.inner.path.display().to_string()
    }

    /// `shoal check --json`'s report as JSON text; with `pilot`, the wall
    /// time estimated from a short pilot run too (as the CLI does unless
    /// `--no-pilot`). Returns the text and the CLI's exit code (0 all hold,
    /// 1 a condition fails or a run is not expected to settle).
    fn check(&self, py: Python<'_>, pilot: bool) -> PyResult<(String, u8)> {
        let sc = &self.inner;
        let stop = AtomicBool::new(false);
        let checked = without_lock(py, &stop, || {
            shoal::check(sc).and_then(|mut c| {
                if pilot {
                    c.run_time = Some(shoal::estimate(sc)?);
                }
                Ok(c)
            })
        })?
        .map_err(|e| runner_error(py, &e))?;
        let json = serde_json::to_string(&checked.json(sc))
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        Ok((json, checked.verdict().exit_code()))
    }

    /// `shoal check`'s text report.
    fn check_text(&self, py: Python<'_>) -> PyResult<String> {
        let sc = &self.inner;
        let stop = AtomicBool::new(false);
        let checked = without_lock(py, &stop, || shoal::check(sc))?;
        checked
            .map(|c| c.text(sc))
            .map_err(|e| runner_error(py, &e))
    }

    /// Runs the scenario in memory. Returns `(t, values, columns,
    /// summary_json)`: `t` of shape `(frames,)`, `values` of shape
    /// `(frames, agents, columns)` (agent 0 the leader), both over the
    /// Rust buffers (no copy), `columns` the CSV's after `t` and `agent`,
    /// and `summary.json`'s text.
    #[allow(clippy::type_complexity)]
    fn run<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, numpy::PyArray1<f64>>,
        Bound<'py, numpy::PyArray3<f64>>,
        Vec<&'static str>,
        String,
    )> {
        let sc = &self.inner;
        let stop = AtomicBool::new(false);
        let rec = without_lock(py, &stop, || shoal::record_in::<Builtin>(sc, Some(&stop)))?
            .map_err(|e| runner_error(py, &e))?;
        let (frames, agents, width) = rec.series.shape();
        let summary =
            serde_json::to_string(&rec.json).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let t = rec.series.t.into_pyarray(py);
        let values = rec
            .series
            .values
            .into_pyarray(py)
            .reshape([frames, agents, width])?;
        Ok((t, values, rec.series.columns, summary))
    }
}

/// A scenario's fleet stepped from Python (`shoal.Fleet` wraps it): the
/// engine of `shoal run`, advanced a few control samples per call. Holds
/// the interpreter lock while it steps (calls are short; a long `step`
/// looks for Ctrl-C between chunks of samples), and stays on the thread
/// that made it.
#[pyclass(module = "shoal._shoal", unsendable)]
struct RawFleet {
    inner: shoal::Fleet,
    buffer: Vec<f64>,
}

/// Control samples per chunk of a long `step` between looks for signals.
const SAMPLES_PER_CHUNK: u64 = 256;

#[pymethods]
impl RawFleet {
    #[new]
    fn new(py: Python<'_>, scenario: &RawScenario) -> PyResult<Self> {
        let inner =
            shoal::Fleet::new::<Builtin>(&scenario.inner).map_err(|e| runner_error(py, &e))?;
        Ok(Self {
            inner,
            buffer: Vec::new(),
        })
    }

    /// Advances `samples` control periods; `False` once the run has ended.
    fn step(&mut self, py: Python<'_>, samples: u64) -> PyResult<bool> {
        let mut left = samples;
        while left > 0 {
            let k = left.min(SAMPLES_PER_CHUNK);
            if !self.inner.step(k) {
                return Ok(false);
            }
            left -= k;
            if left > 0 {
                py.check_signals()?;
            }
        }
        Ok(true)
    }

    /// The state now, shape `(1 + followers, 5, width)` (leader first;
    /// position, velocity, error, velocity error, command), a new array.
    fn state<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray3<f64>>> {
        self.inner.state(&mut self.buffer);
        let shape = [
            1 + self.inner.followers(),
            shoal::fleet::STATE.len(),
            self.inner.width(),
        ];
        numpy::PyArray1::from_slice(py, &self.buffer).reshape(shape)
    }

    /// What each follower held of its neighbours at the last sample, shape
    /// `(copies, 3 + 2·width + 2)`: receiver, sender (0: the leader), age,
    /// then `ξ_j − ξ_i`, `ξ̇_j − ξ̇_i` and the planar offset (a new array).
    fn heard<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        self.inner.heard(&mut self.buffer);
        let w = self.inner.heard_width();
        numpy::PyArray1::from_slice(py, &self.buffer).reshape([self.buffer.len() / w, w])
    }

    /// Flies the 0-based followers `followers` by `commands` (one row of
    /// `width` each).
    fn command(&self, followers: Vec<usize>, commands: Vec<Vec<f64>>) -> PyResult<()> {
        if followers.len() != commands.len() {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "{} followers but {} commands",
                followers.len(),
                commands.len()
            )));
        }
        for (i, c) in followers.iter().zip(&commands) {
            self.inner.command(*i, c).ok_or_else(|| {
                pyo3::exceptions::PyValueError::new_err(format!(
                    "follower index {i} (0-based) with a command of {} coordinates: the fleet has {} followers of {} coordinates",
                    c.len(),
                    self.inner.followers(),
                    self.inner.width()
                ))
            })?;
        }
        Ok(())
    }

    /// Gives the 0-based followers back to their law.
    fn release(&self, followers: Vec<usize>) {
        for i in followers {
            self.inner.release(i);
        }
    }

    /// Simulated time (s).
    #[getter]
    fn t(&self) -> f64 {
        self.inner.t()
    }

    /// Control samples taken.
    #[getter]
    fn samples(&self) -> u64 {
        self.inner.samples()
    }

    /// The number of followers.
    #[getter]
    fn followers(&self) -> usize {
        self.inner.followers()
    }

    /// Coordinates per quantity.
    #[getter]
    fn width(&self) -> usize {
        self.inner.width()
    }

    /// Whether the run has diverged (a state no longer finite).
    #[getter]
    fn diverged(&self) -> bool {
        self.inner.diverged()
    }
}

/// A request the runner refused (a bad budget, bounds, objective):
/// `ValueError`, as the CLI's exit code 2; a scenario mistake:
/// `ScenarioError`; anything else: `RuntimeError`.
fn request_error(py: Python<'_>, e: &anyhow::Error) -> PyErr {
    if e.downcast_ref::<shoal::sweep::BadRequest>().is_some() {
        return pyo3::exceptions::PyValueError::new_err(format!("{e:#}"));
    }
    runner_error(py, e)
}

/// Runs the sweep file `name` (a path or a bundled name such as
/// `sweeps/beta-h-fig5`) into `out` as `shoal sweep` does (`jobs` runs in
/// parallel); returns the number of runs that diverged. The Python layer
/// reads `results.csv` back.
#[pyfunction]
#[pyo3(signature = (name, out, jobs=None))]
fn sweep(py: Python<'_>, name: &str, out: &str, jobs: Option<usize>) -> PyResult<usize> {
    let sw =
        shoal::sweep::Sweep::load(&shoal::resolve(name)).map_err(|e| scenario_error(py, &e))?;
    let opts = shoal::sweep::SweepOptions {
        out: out.into(),
        jobs: jobs.unwrap_or_else(shoal::sweep::default_jobs).max(1),
        resume: false,
        shard: None,
        quiet: true,
        plots: false,
    };
    let stop = AtomicBool::new(false);
    without_lock(py, &stop, || shoal::sweep::run(&sw, &opts, &stop))?
        .map_err(|e| request_error(py, &e))
}

/// Tunes the gains of scenario `name` into `out` as `shoal tune` does
/// (`tune.json`, `history.csv`, `tuned.toml`; no plot); returns whether a
/// tuned file was written. The Python layer reads them back.
#[pyfunction]
#[pyo3(signature = (name, out, objective, budget, seeds, seed, gains, bounds, jobs=None))]
#[allow(clippy::too_many_arguments)]
fn tune(
    py: Python<'_>,
    name: &str,
    out: &str,
    objective: &str,
    budget: usize,
    seeds: usize,
    seed: u64,
    gains: Option<Vec<String>>,
    bounds: Vec<String>,
    jobs: Option<usize>,
) -> PyResult<bool> {
    let bad = |what: String| pyo3::exceptions::PyValueError::new_err(what);
    let bounds = bounds
        .iter()
        .map(|b| {
            b.parse::<shoal::tune::Bound>()
                .map_err(|m| bad(format!("bounds {b}: {m}")))
        })
        .collect::<PyResult<Vec<_>>>()?;
    let objective =
        shoal::tune::Objective::parse(objective).map_err(|m| bad(format!("objective: {m}")))?;
    let sc = RawScenario::load(py, name, Vec::new())?;
    let opts = shoal::tune::TuneOptions {
        objective,
        budget,
        seeds,
        jobs: jobs.unwrap_or_else(shoal::sweep::default_jobs).max(1),
        out: out.into(),
        seed,
        gains,
        bounds,
        quiet: true,
        plots: false,
    };
    let stop = AtomicBool::new(false);
    let path = &sc.inner.path;
    let tuned = without_lock(py, &stop, || shoal::tune::tune(path, &opts, &stop))?
        .map_err(|e| request_error(py, &e))?;
    Ok(tuned.after.is_some())
}

/// Where the bundled scenarios are read from.
#[pyfunction]
fn bundled_dir() -> String {
    shoal::bundled_dir().display().to_string()
}

/// The extension module.
#[pymodule]
fn _shoal(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<RawScenario>()?;
    m.add_class::<RawFleet>()?;
    m.add_function(wrap_pyfunction!(bundled_dir, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(tune, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
