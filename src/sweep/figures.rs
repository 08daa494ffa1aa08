//! A sweep's plots from its records: what each grid point's runs gave,
//! drawn by `crate::plots`.

use super::{metric_missing, metric_unit, stats, RunRecord, Sweep};
use crate::plots::{sweep_heat, sweep_line, Heat, Line};
use std::path::Path;

type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

/// Units of the scenario keys sweeps commonly vary (an axis label gets one
/// when its key is here; law gains are left bare, their unit depends on the
/// law's order).
const KEY_UNITS: &[(&str, &str)] = &[
    ("time.h", "s"),
    ("time.dt", "s"),
    ("time.duration", "s"),
    ("environment.current.amplitude", "m/s"),
    ("environment.current.direction", "deg"),
    ("environment.current.speed", "m/s"),
    ("channel.loss", "probability"),
    ("channel.latency", "s"),
    ("graph.radius", "m"),
    ("law.radius", "m"),
];

/// `name (unit)`, or `name` when it has none.
fn with_unit(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} ({unit})")
    }
}

/// An axis key with its unit when known.
fn key_label(key: &str) -> String {
    let unit = KEY_UNITS
        .iter()
        .find(|(k, _)| *k == key)
        .map_or("", |(_, u)| u);
    with_unit(key, unit)
}

/// Sweep plots: for one axis, every metric against it with error bars
/// (mean ± std over seeds); for two, a heat map of every metric's mean and
/// one of the divergence fraction.
pub(super) fn plots(dir: &Path, sweep: &Sweep, records: &[RunRecord]) -> DrawResult<()> {
    if records.is_empty() || sweep.metrics.is_empty() {
        return Ok(());
    }
    // Per grid point: axis values, each metric's values, runs, diverged.
    type Point = (Vec<String>, Vec<Vec<f64>>, usize, usize);
    let mut points: std::collections::BTreeMap<usize, Point> = Default::default();
    for r in records {
        let e = points.entry(r.point).or_insert_with(|| {
            (
                r.values.clone(),
                vec![Vec::new(); sweep.metrics.len()],
                0,
                0,
            )
        });
        for (m, v) in r.metrics.iter().enumerate() {
            if let Some(v) = v {
                e.1[m].push(*v);
            }
        }
        e.2 += 1;
        e.3 += usize::from(r.diverged);
    }
    let file_key = |k: &str| k.replace('.', "_");
    if sweep.axes.len() == 1 {
        let (key, values) = &sweep.axes[0];
        let numeric = values.iter().all(|v| v.parse::<f64>().is_ok());
        for (m, metric) in sweep.metrics.iter().enumerate() {
            let rows: Vec<(f64, f64, f64)> = points
                .values()
                .filter_map(|(vals, ms, _, _)| {
                    let x = if numeric {
                        vals[0].parse::<f64>().ok()?
                    } else {
                        values.iter().position(|v| v == &vals[0])? as f64
                    };
                    let s = stats(&ms[m]);
                    Some((x, s[0]?, s[1]?))
                })
                .collect();
            if rows.is_empty() {
                continue;
            }
            let (key_text, metric_text) = (key_label(key), with_unit(metric, metric_unit(metric)));
            let l = Line {
                rows: &rows,
                labels: (!numeric).then_some(values.as_slice()),
                key: &key_text,
                metric: &metric_text,
            };
            sweep_line(dir, &format!("{metric}_vs_{}", file_key(key)), l)?;
        }
    } else if sweep.axes.len() == 2 {
        let (k0, v0) = &sweep.axes[0];
        let (k1, v1) = &sweep.axes[1];
        let cell = |vals: &[String]| {
            Some((
                v0.iter().position(|v| v == &vals[0])?,
                v1.iter().position(|v| v == &vals[1])?,
            ))
        };
        for (m, metric) in sweep.metrics.iter().enumerate() {
            let mut mean = vec![vec![None; v1.len()]; v0.len()];
            for (vals, ms, _, _) in points.values() {
                if let Some((i, j)) = cell(vals) {
                    mean[i][j] = stats(&ms[m])[0];
                }
            }
            let title = format!("mean {metric} over seeds");
            let unit = with_unit(metric, metric_unit(metric));
            let h = Heat {
                cells: &mean,
                xs: v0,
                ys: v1,
                kx: &key_label(k0),
                ky: &key_label(k1),
                title: &title,
                unit: &unit,
                missing: metric_missing(metric),
                log: true,
            };
            sweep_heat(dir, &format!("{metric}_heatmap"), h)?;
        }
        let mut div = vec![vec![None; v1.len()]; v0.len()];
        for (vals, _, runs, diverged) in points.values() {
            if let Some((i, j)) = cell(vals) {
                div[i][j] = Some(*diverged as f64 / (*runs).max(1) as f64);
            }
        }
        let h = Heat {
            cells: &div,
            xs: v0,
            ys: v1,
            kx: &key_label(k0),
            ky: &key_label(k1),
            title: "fraction of runs diverged",
            unit: "fraction of runs",
            missing: "n/a: no run",
            log: false,
        };
        sweep_heat(dir, "diverged_heatmap", h)?;
    }
    Ok(())
}
