//! `shoal tune`'s convergence plot: every simulated candidate's objective
//! against its evaluation number (log scale), the best so far as a step
//! line, and the file's own gains at evaluation 0. Candidates `check`
//! rejected were not simulated and have no objective: the side panel
//! counts them.

use super::style::{chart_builder, color, legend, log_tick, with_side, Entry, Mark};
use super::DrawResult;
use plotters::coord::Shift;
use plotters::prelude::*;

/// What the convergence plot shows of a tuning.
#[derive(Debug, Clone)]
pub struct Convergence<'a> {
    /// The objective as written (`rms_error`).
    pub objective: &'a str,
    /// Its unit (`m`; empty when its terms have none in common).
    pub unit: &'a str,
    /// Evaluations, the file's (number 0) included.
    pub evaluations: usize,
    /// Simulated candidates with a positive objective: evaluation number,
    /// objective, and whether every run completed intact.
    pub simulated: Vec<(f64, f64, bool)>,
    /// The best objective so far, at each evaluation that has one.
    pub best: Vec<(f64, f64)>,
    /// The file's own objective.
    pub file: Option<f64>,
    /// Candidates `check` rejected (not simulated, not drawn).
    pub rejected: usize,
}

/// Draws the convergence `c`.
pub fn convergence<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &Convergence<'_>,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let objective = c.objective;
    let (main, side) = with_side(root, &format!("shoal tune: {objective} of every candidate"))?;
    let simulated = &c.simulated;
    let (lo, hi) = simulated
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
            (a.min(r.1), b.max(r.1))
        });
    let (lo, hi) = if lo.is_finite() {
        (lo / 1.5, hi * 1.5)
    } else {
        (0.1, 10.0)
    };
    let n = c.evaluations.max(2) as f64;
    let mut chart = chart_builder(&main).build_cartesian_2d(-0.5..n - 0.5, (lo..hi).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("evaluation (candidate number)")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_desc(match c.unit {
            "" => format!("{objective} (log scale)"),
            unit => format!("{objective} ({unit}, log scale)"),
        })
        .y_labels(12)
        .y_label_formatter(&|v| log_tick(*v))
        .label_style(("sans-serif", 14))
        .draw()?;
    let (ok, other) = (color(0), color(1));
    chart.draw_series(
        simulated
            .iter()
            .filter(|r| r.2 && r.0 > 0.0)
            .map(|r| Circle::new((r.0, r.1), 3, ok.filled())),
    )?;
    chart.draw_series(
        simulated
            .iter()
            .filter(|r| !r.2)
            .map(|r| Circle::new((r.0, r.1), 4, other.stroke_width(1))),
    )?;
    let best: Vec<(f64, f64)> = c.best.iter().copied().filter(|p| p.1 > 0.0).collect();
    let mut steps = Vec::with_capacity(2 * best.len());
    for (k, &(x, y)) in best.iter().enumerate() {
        if k > 0 {
            steps.push((x, best[k - 1].1));
        }
        steps.push((x, y));
    }
    if let Some(&(_, y)) = best.last() {
        steps.push((n - 1.0, y));
    }
    let red = color(3);
    chart.draw_series(LineSeries::new(steps, red.stroke_width(2)))?;
    if let Some(o) = c.file.filter(|o| *o > 0.0 && o.is_finite()) {
        chart.draw_series(std::iter::once(Circle::new((0.0, o), 6, BLACK.filled())))?;
    }
    let rejected = c.rejected;
    legend(
        &side,
        &[
            Entry::new("candidate", ok, Mark::Dot),
            Entry::new("broke/diverged", other, Mark::Ring),
            Entry::new("best so far", red, Mark::Line),
            Entry::new("the file", BLACK, Mark::Dot),
            Entry::new(format!("{rejected} rejected"), WHITE, Mark::Line),
            Entry::new("by check", WHITE, Mark::Line),
            Entry::new("(not drawn)", WHITE, Mark::Line),
        ],
    )?;
    Ok(())
}
