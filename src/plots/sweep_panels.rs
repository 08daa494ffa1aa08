//! Sweep plots: every metric against a single axis (mean and standard
//! deviation over seeds), or for two axes a heat map per metric and one of
//! the divergence fraction, each with its colour bar.

use super::style::{chart_builder, color, colour_bar, range, tick_label, with_side, ColourScale};
use super::DrawResult;
use plotters::coord::Shift;
use plotters::prelude::*;

/// One metric against one axis: `(x, mean, std)` per grid point, with the
/// axis values' text (categorical axes are drawn at their index).
pub struct Line<'a> {
    /// Rows.
    pub rows: &'a [(f64, f64, f64)],
    /// Axis values as written (for categorical labels).
    pub labels: Option<&'a [String]>,
    /// Axis key.
    pub key: &'a str,
    /// Metric name.
    pub metric: &'a str,
}

/// Draws a [`Line`].
pub fn line<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, l: &Line<'_>) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let (main, _) = with_side(
        root,
        &format!("{} against {} (mean and std over seeds)", l.metric, l.key),
    )?;
    let (x0, x1) = range(l.rows.iter().map(|r| r.0));
    let (y0, y1) = range(l.rows.iter().flat_map(|r| [r.1 - r.2, r.1 + r.2]));
    let mut chart = chart_builder(&main).build_cartesian_2d(x0..x1, y0..y1)?;
    let (xs, ys) = (x1 - x0, y1 - y0);
    let labels = l.labels;
    chart
        .configure_mesh()
        .x_desc(l.key)
        .y_desc(l.metric)
        .x_label_formatter(&|v| match labels {
            Some(names) if (v - v.round()).abs() < 1e-6 => {
                names.get(v.round() as usize).cloned().unwrap_or_default()
            }
            Some(_) => String::new(),
            None => tick_label(*v, xs),
        })
        .y_label_formatter(&|v| tick_label(*v, ys))
        .label_style(("sans-serif", 14))
        .draw()?;
    let c = color(0);
    chart.draw_series(LineSeries::new(
        l.rows.iter().map(|r| (r.0, r.1)),
        c.stroke_width(1),
    ))?;
    chart.draw_series(
        l.rows
            .iter()
            .map(|r| PathElement::new(vec![(r.0, r.1 - r.2), (r.0, r.1 + r.2)], c.stroke_width(1))),
    )?;
    chart.draw_series(
        l.rows
            .iter()
            .map(|r| Circle::new((r.0, r.1), 4, c.filled())),
    )?;
    Ok(())
}

/// A heat map over two axes.
pub struct Heat<'a> {
    /// `cells[i][j]` for value `i` of the first axis and `j` of the second.
    pub cells: &'a [Vec<Option<f64>>],
    /// First axis values.
    pub xs: &'a [String],
    /// Second axis values.
    pub ys: &'a [String],
    /// First axis key.
    pub kx: &'a str,
    /// Second axis key.
    pub ky: &'a str,
    /// Title.
    pub title: &'a str,
    /// Colour-bar label (the metric and its unit).
    pub unit: &'a str,
    /// The legend of an empty cell (what n/a means for this metric).
    pub missing: &'a str,
    /// Colour by `log10` (when every value is positive).
    pub log: bool,
}

impl Heat<'_> {
    /// The colour scale: log if asked and every value is positive.
    pub fn scale(&self) -> ColourScale {
        let vals = || self.cells.iter().flatten().filter_map(|v| *v);
        let log = self.log && vals().all(|v| v > 0.0);
        ColourScale::spanning(vals(), log)
    }
}

/// Draws a [`Heat`] with its colour bar in the side panel.
pub fn heat<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, h: &Heat<'_>) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let scale = h.scale();
    let (main, side) = with_side(root, h.title)?;
    let (xs, ys) = (h.xs, h.ys);
    let mut chart = chart_builder(&main)
        .build_cartesian_2d(-0.5..xs.len() as f64 - 0.5, -0.5..ys.len() as f64 - 0.5)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(h.kx)
        .y_desc(h.ky)
        .x_labels(xs.len().min(20))
        .y_labels(ys.len().min(20))
        // Cell k is centred on k: label whole coordinates only.
        .x_label_formatter(&|v| {
            if (v - v.round()).abs() < 1e-6 {
                xs.get(v.round() as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_label_formatter(&|v| {
            if (v - v.round()).abs() < 1e-6 {
                ys.get(v.round() as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .label_style(("sans-serif", 14))
        .draw()?;
    for (i, row) in h.cells.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            let fill = scale.colour(*v);
            let (x, y) = (i as f64, j as f64);
            chart.draw_series([Rectangle::new(
                [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)],
                fill.filled(),
            )])?;
            // Dark text on light cells, white on dark ones.
            let light =
                0.299 * fill.0 as f64 + 0.587 * fill.1 as f64 + 0.114 * fill.2 as f64 > 140.0;
            let ink = if light { BLACK } else { WHITE };
            let text = v.map_or("n/a".to_string(), |v| super::style::sig(v, 4));
            chart.draw_series([EmptyElement::at((x, y))
                + Text::new(text, (-22, -6), ("sans-serif", 12).into_font().color(&ink))])?;
        }
    }
    colour_bar(&side, &scale, h.unit)?;
    if h.cells.iter().flatten().any(Option::is_none) {
        // The grey of an empty cell, and what it means, under the bar.
        let (_, height) = side.dim_in_pixel();
        let y = height as i32 - 40;
        side.draw(&Rectangle::new(
            [(12, y), (36, y + 16)],
            scale.colour(None).filled(),
        ))?;
        side.draw(&Rectangle::new(
            [(12, y), (36, y + 16)],
            BLACK.stroke_width(1),
        ))?;
        side.draw(&Text::new(
            h.missing.to_string(),
            (42, y + 1),
            ("sans-serif", 13),
        ))?;
    }
    Ok(())
}
