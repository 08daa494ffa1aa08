//! A sweep's plots from its records: what each grid point's runs gave,
//! drawn by `crate::plots`.

use super::{stats, RunRecord, Sweep};
use crate::plots::{sweep_heat, sweep_line, Heat, Line};
use std::path::Path;

type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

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
            let l = Line {
                rows: &rows,
                labels: (!numeric).then_some(values.as_slice()),
                key,
                metric,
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
            let h = Heat {
                cells: &mean,
                xs: v0,
                ys: v1,
                kx: k0,
                ky: k1,
                title: &title,
                unit: metric,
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
            kx: k0,
            ky: k1,
            title: "fraction of runs diverged",
            unit: "fraction",
            log: false,
        };
        sweep_heat(dir, "diverged_heatmap", h)?;
    }
    Ok(())
}
