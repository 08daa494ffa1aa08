//! `replay.html`: a run in 3-D in one self-contained file (`shoal run
//! --html`, `shoal view RUN_DIR`).
//!
//! The page is built from what the run wrote, `timeseries.csv` and
//! `summary.json`, so a replay of an old run is the replay of the same
//! numbers. Everything is inline (the page's code from `src/replay/page/`,
//! embedded at build time, and the data as JSON): it opens offline, from a
//! mail attachment or an archive, in any browser.
//!
//! # What is embedded, and the decimation
//!
//! * **Frames.** Every `stride`-th record from the first, and the last
//!   record always, where `stride` is the least whole number that keeps
//!   the strided frames' `frames × agents × FIELDS.len()` numbers within
//!   [`MAX_VALUES`] (the last record may add one frame). Per agent and
//!   frame: `x, y, z` (m, north–east–down; `z = 0` for planar runs), the
//!   tracking error `ex, ey, ez` (m, `η_i − η_0 − d_i`, so the formation
//!   point is the position minus the error) and the attitude `φ, θ, ψ`
//!   (rad). Values are stored as little-endian `f32` (7 significant
//!   digits: 0.1 mm at 1 km), base64 encoded. At most [`MAX_AGENTS`] agents
//!   are embedded (the leader and the first followers), as the plots do.
//! * **Attitude.** The columns `phi, theta, psi` where the time series has
//!   them, `psi` alone for planar vessels (`φ = θ = 0`); otherwise (point
//!   masses, REMUS today) the direction of the velocity: `ψ = atan2(vy,
//!   vx)`, `θ = atan2(−vz, √(vx² + vy²))`, `φ = 0`, kept from the previous
//!   frame while the speed is below [`STILL`] (the course, not the
//!   heading: the page says which).
//! * **Error against time.** `max_i ‖(ex, ey, ez)_i‖` over the followers at
//!   every record, as a min/max envelope of at most [`ERROR_BUCKETS`]
//!   buckets: no extreme is lost, whatever the decimation of the frames.
//!
//! Nothing here is guaranteed about drawing speed: the page measures its
//! own (its `#selftest`, run by `tests/browser.rs`).

use anyhow::{bail, Context};
use base64::Engine as _;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

mod page;

/// Most numbers embedded for the frames (`f32`: 3 MB, 4 MB in base64).
pub const MAX_VALUES: usize = 750_000;

/// Most agents embedded (the leader and the first followers).
pub const MAX_AGENTS: usize = 10_000;

/// Most buckets of the error-against-time envelope.
pub const ERROR_BUCKETS: usize = 2000;

/// Speed below which a velocity gives no direction (m/s).
pub const STILL: f64 = 1e-6;

/// The numbers embedded per agent and frame, in order.
pub const FIELDS: [&str; 9] = ["x", "y", "z", "ex", "ey", "ez", "phi", "theta", "psi"];

/// How the attitude of the frames was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Attitude {
    /// `phi`, `theta`, `psi` columns.
    Full,
    /// A `psi` column (planar vessels).
    Heading,
    /// The velocity's direction.
    Course,
}

impl Attitude {
    fn name(self) -> &'static str {
        match self {
            Attitude::Full => "attitude",
            Attitude::Heading => "heading",
            Attitude::Course => "course",
        }
    }
}

/// Where each embedded quantity sits in a `timeseries.csv` row.
#[derive(Clone)]
struct Layout {
    t: usize,
    agent: usize,
    pos: [Option<usize>; 3],
    err: [Option<usize>; 3],
    angles: [Option<usize>; 3],
    vel: [Option<usize>; 3],
    attitude: Attitude,
    width: usize,
}

impl Layout {
    fn of(header: &csv::StringRecord, file: &Path) -> anyhow::Result<Self> {
        let col = |n: &str| header.iter().position(|h| h == n);
        let need = |n: &str| col(n).with_context(|| format!("{}: no `{n}` column", file.display()));
        let (t, agent) = (need("t")?, need("agent")?);
        let pos = [Some(need("x")?), Some(need("y")?), col("z")];
        let err = [Some(need("ex")?), Some(need("ey")?), col("ez")];
        let angles = [col("phi"), col("theta"), col("psi")];
        let attitude = match angles {
            [Some(_), Some(_), Some(_)] => Attitude::Full,
            [_, _, Some(_)] => Attitude::Heading,
            _ => Attitude::Course,
        };
        let vel = [col("vx"), col("vy"), col("vz")];
        if attitude == Attitude::Course && (vel[0].is_none() || vel[1].is_none()) {
            bail!("{}: no attitude and no velocity columns", file.display());
        }
        Ok(Self {
            t,
            agent,
            pos,
            err,
            angles,
            vel,
            attitude,
            width: header.len(),
        })
    }
}

/// `timeseries.csv`, read record by record (all agents of one instant).
struct Source {
    file: PathBuf,
    agents: usize,
    rdr: csv::Reader<std::fs::File>,
    lay: Layout,
}

impl Source {
    fn open(file: &Path, agents: usize) -> anyhow::Result<Self> {
        let read = || format!("reading {}", file.display());
        let mut rdr = csv::ReaderBuilder::new()
            .from_path(file)
            .with_context(read)?;
        let header = rdr.headers().with_context(read)?.clone();
        let lay = Layout::of(&header, file)?;
        Ok(Self {
            file: file.to_path_buf(),
            agents,
            rdr,
            lay,
        })
    }

    /// Calls `f(k, t, rows)` for every record `k` (`rows`: the agents' rows
    /// one after the other); returns the number of records.
    fn each(
        mut self,
        mut f: impl FnMut(usize, f64, &[f64]) -> anyhow::Result<()>,
    ) -> anyhow::Result<usize> {
        let (file, agents, width) = (self.file.display(), self.agents, self.lay.width);
        let mut rows = Vec::with_capacity(agents * width);
        let mut row = csv::StringRecord::new();
        let (mut k, mut count) = (0usize, 0usize);
        while self
            .rdr
            .read_record(&mut row)
            .with_context(|| format!("reading {file}"))?
        {
            let line = row.position().map_or(0, |p| p.line());
            let at = |what: String| anyhow::anyhow!("{file}:{line}: {what}");
            if row.len() != width {
                return Err(at(format!("{} fields, the header has {width}", row.len())));
            }
            for v in row.iter() {
                let x: f64 = v
                    .parse()
                    .map_err(|_| at(format!("`{v}` is not a number")))?;
                rows.push(x);
            }
            let agent = rows[k * width + self.lay.agent];
            if agent != k as f64 {
                return Err(at(format!("agent {agent} where {k} was expected")));
            }
            k += 1;
            if k == agents {
                f(count, rows[self.lay.t], &rows)?;
                count += 1;
                rows.clear();
                k = 0;
            }
        }
        if k != 0 {
            bail!("{file}: the last record holds {k} of {agents} agents");
        }
        Ok(count)
    }
}

/// The replay's data, as the page reads it.
#[derive(Debug)]
pub struct Replay {
    /// The JSON object embedded in the page (the frames' numbers under
    /// `frames.data`, base64).
    pub data: Value,
}

/// The records shown as frames: every `stride`-th from the first, and the
/// last.
pub fn frame_records(records: usize, agents: usize) -> Vec<usize> {
    let per_frame = agents * FIELDS.len();
    let most = (MAX_VALUES / per_frame.max(1)).max(2);
    let stride = records.div_ceil(most).max(1);
    let mut out: Vec<usize> = (0..records).step_by(stride).collect();
    if records > 0 && out.last() != Some(&(records - 1)) {
        out.push(records - 1);
    }
    out
}

/// The largest follower position error of a record (m).
fn worst_error(lay: &Layout, agents: usize, rows: &[f64]) -> f64 {
    let w = lay.width;
    (1..agents)
        .map(|a| {
            let r = &rows[a * w..][..w];
            lay.err
                .iter()
                .flatten()
                .map(|&c| r[c] * r[c])
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max)
}

/// One agent's embedded numbers ([`FIELDS`]); `prev` keeps the last
/// attitude for a course from a standing vehicle.
fn agent_values(lay: &Layout, row: &[f64], prev: &mut [f64; 3], out: &mut Vec<f32>) {
    let get = |c: Option<usize>| c.map_or(0.0, |c| row[c]);
    for c in lay.pos.iter().chain(&lay.err) {
        out.push(get(*c) as f32);
    }
    let angles = match lay.attitude {
        Attitude::Full => lay.angles.map(get),
        Attitude::Heading => [0.0, 0.0, get(lay.angles[2])],
        Attitude::Course => {
            let [vx, vy, vz] = lay.vel.map(get);
            let horizontal = vx.hypot(vy);
            if horizontal.hypot(vz) < STILL {
                *prev
            } else {
                [0.0, (-vz).atan2(horizontal), vy.atan2(vx)]
            }
        }
    };
    *prev = angles;
    out.extend(angles.map(|a| a as f32));
}

/// The min/max envelope of `(t, value)` in at most [`ERROR_BUCKETS`]
/// buckets: `(t of each bucket's first sample, min, max)`.
fn envelope(points: &[(f64, f64)]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let per = points.len().div_ceil(ERROR_BUCKETS).max(1);
    let mut out = (Vec::new(), Vec::new(), Vec::new());
    for b in points.chunks(per) {
        out.0.push(b[0].0);
        out.1
            .push(b.iter().map(|p| p.1).fold(f64::INFINITY, f64::min));
        out.2
            .push(b.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max));
    }
    out
}

impl Replay {
    /// Builds the replay of the run in `dir` (its `timeseries.csv` and
    /// `summary.json`).
    pub fn of_run(dir: &Path) -> anyhow::Result<Self> {
        let summary_path = dir.join("summary.json");
        let read = || format!("reading {}", summary_path.display());
        let summary: Value =
            serde_json::from_slice(&std::fs::read(&summary_path).with_context(read)?)
                .with_context(read)?;
        let n = summary["n_followers"]
            .as_u64()
            .with_context(|| format!("{}: no `n_followers`", summary_path.display()))?;
        let agents = n as usize + 1;
        let csv = dir.join("timeseries.csv");
        // Pass 1: the number of records and the error against time.
        let src = Source::open(&csv, agents)?;
        let lay = src.lay.clone();
        let mut worst = Vec::new();
        let records = src.each(|_, t, rows| {
            worst.push((t, worst_error(&lay, agents, rows)));
            Ok(())
        })?;
        if records == 0 {
            bail!("{}: no records", csv.display());
        }
        // Pass 2: the frames.
        let shown = agents.min(MAX_AGENTS);
        let frames = frame_records(records, shown);
        let mut values = Vec::with_capacity(frames.len() * shown * FIELDS.len());
        let mut times = Vec::with_capacity(frames.len());
        let mut prev = vec![[0.0f64; 3]; shown];
        let mut next = 0;
        Source::open(&csv, agents)?.each(|k, t, rows| {
            if frames.get(next) == Some(&k) {
                next += 1;
                times.push(t);
                for (a, p) in prev.iter_mut().enumerate() {
                    agent_values(&lay, &rows[a * lay.width..][..lay.width], p, &mut values);
                }
            }
            Ok(())
        })?;
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let (et, lo, hi) = envelope(&worst);
        let s = |k: &str| summary[k].clone();
        let data = json!({
            "format": "shoal-replay/1",
            "scenario": s("scenario"),
            "description": s("description"),
            "law": s("law"),
            "vehicle": s("vehicle"),
            "leader": s("leader"),
            "h": s("h"),
            "duration": s("duration"),
            "t_end": s("t_end"),
            "status": summary["outcome"]["status"].clone(),
            "complete": s("complete"),
            "n_followers": n,
            "agents": shown,
            "spatial": lay.pos[2].is_some(),
            "attitude": lay.attitude.name(),
            "records": records,
            "frames": {
                "count": frames.len(),
                "fields": FIELDS,
                "t": times,
                "data": base64::engine::general_purpose::STANDARD.encode(&bytes),
            },
            "error": {
                "label": "max over followers of ‖η_i − η_0 − d_i‖ (m)",
                "t": et,
                "lo": lo,
                "hi": hi,
            },
        });
        Ok(Self { data })
    }

    /// The page, data inline.
    pub fn html(&self) -> String {
        page::html(&self.data)
    }
}

/// Writes `replay.html` into the run directory `dir`.
pub fn write(dir: &Path) -> anyhow::Result<PathBuf> {
    let page = Replay::of_run(dir)?.html();
    let out = dir.join("replay.html");
    std::fs::write(&out, page).with_context(|| format!("writing {}", out.display()))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn frames_are_every_stride_th_record_and_the_last() {
        assert_eq!(frame_records(1, 6), vec![0]);
        assert_eq!(frame_records(5, 6), vec![0, 1, 2, 3, 4]);
        // 101 records of 1001 agents: 909 909 numbers, over the budget.
        let f = frame_records(101, 1001);
        assert_eq!(f.len(), 51);
        assert_eq!((f[1], *f.last().unwrap()), (2, 100));
    }

    #[test]
    fn the_envelope_keeps_every_extreme() {
        let pts: Vec<(f64, f64)> = (0..4001).map(|k| (k as f64, (k % 7) as f64)).collect();
        let (t, lo, hi) = envelope(&pts);
        assert!(t.len() <= ERROR_BUCKETS);
        assert_eq!(lo.iter().cloned().fold(f64::INFINITY, f64::min), 0.0);
        assert_eq!(hi.iter().cloned().fold(0.0, f64::max), 6.0);
        assert_eq!(t[0], 0.0);
    }

    proptest! {
        #[test]
        fn frames_stay_in_budget_and_end_at_the_last_record(
            records in 1usize..20_000,
            agents in 1usize..20_000,
        ) {
            let f = frame_records(records, agents);
            prop_assert_eq!(f[0], 0);
            prop_assert_eq!(*f.last().unwrap(), records - 1);
            prop_assert!(f.windows(2).all(|w| w[0] < w[1]));
            // Within budget, or at the floor of first and last.
            prop_assert!(f.len() * agents * FIELDS.len() <= MAX_VALUES + agents * FIELDS.len() || f.len() <= 2);
            // A whole stride: equal steps but for the last one.
            if f.len() > 2 {
                let stride = f[1] - f[0];
                prop_assert!(f.windows(2).rev().skip(1).all(|w| w[1] - w[0] == stride));
            }
        }
    }
}
