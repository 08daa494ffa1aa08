//! The separation panel (docs/theory.md §14): the least distance between
//! two followers against time, on a log axis (a fleet that gathers from
//! 100 m apart to pass 3 m apart keeps both ends readable), the safety
//! distance dashed, and the closest approach marked and named in the side
//! panel. Each frame carries the least distance of every control sample
//! since the previous frame, and the series is decimated by its min/max
//! envelope, so no approach between frames or buckets is hidden.

use super::data::PlotData;
use super::style::{chart_builder, color, legend, with_side, Entry, Mark};
use super::DrawResult;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Draws the separation panel of `d` (nothing when it holds no sample).
pub fn separation<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, d: &PlotData) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let (main, side) = with_side(
        root,
        "Least separation of two followers (every control sample)",
    )?;
    let pts = d.separation.points();
    let (Some(first), Some(last)) = (pts.first(), pts.last()) else {
        return Ok(());
    };
    let x = if last.0 > first.0 {
        (first.0, last.0)
    } else {
        (first.0 - 1.0, first.0 + 1.0)
    };
    let limit = d.safety_distance;
    let (lo, hi) = pts
        .iter()
        .map(|p| p.1)
        .chain(limit)
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    // Two followers at one point (distance 0) sit on the axis's floor: a
    // hundredth of the safety distance, or of the largest distance.
    let floor = limit.unwrap_or(hi).max(1e-9) * 1e-2;
    let (lo, hi) = ((lo / 1.5).max(floor), (hi * 1.5).max(floor * 10.0));
    let mut chart = chart_builder(&main).build_cartesian_2d(x.0..x.1, (lo..hi).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("least separation (m, log scale)")
        .y_label_formatter(&|_| String::new())
        .disable_y_mesh()
        .light_line_style(BLACK.mix(0.04))
        .label_style(("sans-serif", 14))
        .draw()?;
    // The y ticks drawn here, at 1, 2 and 5 times each power of ten in
    // range (plotters' log axis labels no more than a decade's tens).
    let base = main.get_base_pixel();
    let font =
        TextStyle::from(("sans-serif", 14).into_font()).pos(Pos::new(HPos::Right, VPos::Center));
    for k in lo.log10().floor() as i32..=hi.log10().ceil() as i32 {
        for m in [1.0, 2.0, 5.0] {
            let v = m * 10f64.powi(k);
            if !(lo..=hi).contains(&v) {
                continue;
            }
            chart.draw_series(LineSeries::new(
                [(x.0, v), (x.1, v)],
                BLACK
                    .mix(if m == 1.0 { 0.25 } else { 0.12 })
                    .stroke_width(1),
            ))?;
            let (px, py) = chart.backend_coord(&(x.0, v));
            let label = format!("{}", (v * 1e6).round() / 1e6);
            main.draw(&Text::new(
                label,
                (px - base.0 - 6, py - base.1),
                font.clone(),
            ))?;
        }
    }
    let red = RED;
    if let Some(ds) = limit {
        chart.draw_series(DashedLineSeries::new(
            [(x.0, ds), (x.1, ds)],
            8,
            5,
            red.stroke_width(1),
        ))?;
    }
    chart.draw_series(LineSeries::new(
        pts.iter().map(|&(t, v)| (t, v.max(lo))),
        color(0).stroke_width(1),
    ))?;
    let mut entries = vec![Entry::new("least separation", color(0), Mark::Line)];
    if let Some(ds) = limit {
        entries.push(Entry::new("safety dist.", red, Mark::Dashed));
        entries.push(Entry::new(format!("d_s = {ds} m"), WHITE, Mark::Line));
    }
    if let Some(c) = d.closest {
        let breach = limit.is_some_and(|ds| c.distance < ds);
        let mark = if breach { red } else { BLACK };
        chart.draw_series(std::iter::once(Circle::new(
            (c.t, c.distance.max(lo)),
            5,
            mark.filled(),
        )))?;
        entries.push(Entry::new(
            if breach { "violated" } else { "closest" },
            mark,
            Mark::Dot,
        ));
        for line in [
            format!("followers {}, {}", c.pair.0 + 1, c.pair.1 + 1),
            format!("{:.3} m", c.distance),
            format!("t = {:.1} s", c.t),
        ] {
            entries.push(Entry::new(line, WHITE, Mark::Line));
        }
    }
    legend(&side, &entries)?;
    Ok(())
}
