//! The panels of one run: plan view, error time series (with a zoom on
//! the steady state), the bound of eq. 30, connectivity, forces, the GIF.

use super::data::{Envelope, PlotData};
use super::labels::PixelBox;
use super::style::{
    chart_builder, color, equal_aspect, fleet_entries, legend, plot_pixels, range, tick_label,
    with_side, Entry, Mark, LEGEND_MAX,
};
use super::DrawResult;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

type Chart2d<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// How many followers a caption says are drawn.
pub(super) fn drawn_note(d: &PlotData) -> String {
    if d.n < d.n_total {
        format!(" (followers 1-{} of {})", d.n, d.n_total)
    } else {
        String::new()
    }
}

/// A linear chart over `x` × `y` with labelled axes and readable ticks.
pub(super) fn linear_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    x: (f64, f64),
    y: (f64, f64),
    xdesc: &str,
    ydesc: &str,
) -> DrawResult<Chart2d<'a, DB>>
where
    DB::ErrorType: 'static,
{
    let mut chart = chart_builder(area).build_cartesian_2d(x.0..x.1, y.0..y.1)?;
    let (xs, ys) = (x.1 - x.0, y.1 - y.0);
    chart
        .configure_mesh()
        .x_desc(xdesc)
        .y_desc(ydesc)
        .x_label_formatter(&|v| tick_label(*v, xs))
        .y_label_formatter(&|v| tick_label(*v, ys))
        .light_line_style(BLACK.mix(0.04))
        .label_style(("sans-serif", 14))
        .draw()?;
    Ok(chart)
}

/// The plan view: equal aspect (one metre is as long in x as in y), the
/// leader dashed, each follower's path from its start (open circle,
/// numbered beside it) to its end (filled circle), and the formation at a
/// few instants (grey lines from the leader to each follower); the legend
/// in the side panel.
pub fn trajectories<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    d: &PlotData,
    title: &str,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let (main, side) = with_side(root, &format!("{title}{}", drawn_note(d)))?;
    let paths: Vec<Vec<[f64; 2]>> = d.pos.iter().map(|p| p.points()).collect();
    let lead = d.leader.points();
    let all = || paths.iter().flatten().chain(&lead);
    let (xr, yr) = equal_aspect(
        range(all().map(|p| p[0])),
        range(all().map(|p| p[1])),
        plot_pixels(main.dim_in_pixel()),
    );
    let mut chart = linear_chart(&main, xr, yr, "x (m)", "y (m)")?;
    let instants = d.formation();
    let grey = RGBColor(150, 150, 150);
    // Labels are placed last, clear of each other and of the markers.
    let mut labels: Vec<((f64, f64), String, TextStyle<'_>)> = Vec::new();
    let mut markers: Vec<PixelBox> = Vec::new();
    let px = |chart: &ChartContext<'_, DB, _>, p: (f64, f64), r: i32| {
        PixelBox::around(chart.backend_coord(&p), r)
    };
    for (k, s) in instants.iter().enumerate() {
        // At the start the open circles mark the fleet.
        if d.n <= 30 && k > 0 {
            for p in &s.pos {
                chart.draw_series(LineSeries::new(
                    [(s.leader[0], s.leader[1]), (p[0], p[1])],
                    grey.stroke_width(1),
                ))?;
            }
        }
        chart.draw_series(
            s.pos
                .iter()
                .enumerate()
                .map(|(i, p)| Circle::new((p[0], p[1]), 3, color(i).filled())),
        )?;
        markers.extend(s.pos.iter().map(|p| px(&chart, (p[0], p[1]), 3)));
        labels.push((
            (s.leader[0], s.leader[1]),
            format!("t = {} s", tick_label(s.t, 10.0)),
            ("sans-serif", 13).into_font().color(&grey),
        ));
    }
    let mut numbers = Vec::new();
    for (i, path) in paths.iter().enumerate() {
        let c = color(i);
        chart.draw_series(LineSeries::new(
            path.iter().map(|p| (p[0], p[1])),
            c.stroke_width(1),
        ))?;
        if let Some((a, b)) = d.pos[i].ends() {
            chart.draw_series([Circle::new((a[0], a[1]), 5, c.stroke_width(1))])?;
            chart.draw_series([Circle::new((b[0], b[1]), 5, c.filled())])?;
            markers.push(px(&chart, (a[0], a[1]), 5));
            markers.push(px(&chart, (b[0], b[1]), 5));
            if d.n <= 30 {
                // The number sits beside the circle, not on it.
                numbers.push((
                    (a[0], a[1]),
                    format!("{}", i + 1),
                    ("sans-serif", 15).into_font().color(&c),
                ));
            }
        }
    }
    // The leader on top: followers that chatter around it would hide it.
    chart.draw_series(DashedLineSeries::new(
        lead.iter().map(|p| (p[0], p[1])),
        10,
        6,
        BLACK.stroke_width(1),
    ))?;
    if let Some((a, b)) = d.leader.ends() {
        chart.draw_series([Circle::new((a[0], a[1]), 5, BLACK.stroke_width(1))])?;
        chart.draw_series([Circle::new((b[0], b[1]), 5, BLACK.filled())])?;
        markers.push(px(&chart, (a[0], a[1]), 5));
        markers.push(px(&chart, (b[0], b[1]), 5));
    }
    // The start numbers first: they name the vehicles.
    numbers.append(&mut labels);
    let anchors: Vec<(i32, i32)> = numbers
        .iter()
        .map(|(p, _, _)| chart.backend_coord(p))
        .collect();
    let sizes = numbers
        .iter()
        .map(|(_, text, font)| {
            let (w, h) = main.estimate_text_size(text, font)?;
            Ok((w as i32, h as i32))
        })
        .collect::<DrawResult<Vec<_>>>()?;
    let offsets = super::labels::place(&anchors, &sizes, &markers);
    for ((p, text, font), off) in numbers.into_iter().zip(offsets) {
        chart.draw_series([EmptyElement::at(p) + Text::new(text, off, font)])?;
    }
    let mut entries = vec![Entry::new("leader", BLACK, Mark::Dashed)];
    entries.extend(fleet_entries(d.n));
    entries.push(Entry::new("start", BLACK, Mark::Ring));
    entries.push(Entry::new("end", BLACK, Mark::Dot));
    if !instants.is_empty() {
        entries.push(Entry::new("formation", grey, Mark::Line));
    }
    legend(&side, &entries)?;
    Ok(())
}

/// Where the steady state starts: the first sample after the last time any
/// series is above three times its final level (the largest |value| over
/// the last fifth of the run), however early that is (a 300 m start that
/// decays in 2 s of a 300 s run still hides a ±5 m steady state); `None`
/// when nothing is that far above the final level (no transient to zoom
/// past). At most at 80 % of the run.
pub fn steady_start(series: &[Vec<(f64, f64)>], (t0, t1): (f64, f64)) -> Option<f64> {
    if t1 <= t0 {
        return None;
    }
    let tail = t0 + 0.8 * (t1 - t0);
    let level = series
        .iter()
        .flatten()
        .filter(|p| p.0 >= tail)
        .map(|p| p.1.abs())
        .fold(0.0, f64::max);
    let last_big = series
        .iter()
        .flatten()
        .filter(|p| p.1.abs() > 3.0 * level)
        .map(|p| p.0)
        .reduce(f64::max)?;
    let after = series
        .iter()
        .flatten()
        .map(|p| p.0)
        .filter(|&t| t > last_big)
        .reduce(f64::min)?;
    Some(after.min(tail))
}

/// A time series panel: the whole run on top (the zoomed window shaded),
/// and below it the steady state on its own scale.
pub fn time_series<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    d: &PlotData,
    series: &[&Envelope],
    title: &str,
    ylabel: &str,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let Some(tr) = d.t_range else { return Ok(()) };
    let pts: Vec<Vec<(f64, f64)>> = series.iter().map(|e| e.points()).collect();
    let (main, side) = with_side(root, &format!("{title}{}", drawn_note(d)))?;
    let zoom = steady_start(&pts, tr);
    let (top, bottom) = match zoom {
        Some(_) => {
            let h = main.dim_in_pixel().1;
            let (a, b) = main.split_vertically(h * 55 / 100);
            (a, Some(b))
        }
        None => (main, None),
    };
    let draw = |area: &DrawingArea<DB, Shift>, from: f64, shade: Option<f64>| -> DrawResult<()> {
        let y = range(pts.iter().flatten().filter(|p| p.0 >= from).map(|p| p.1));
        let mut chart = linear_chart(area, (from, tr.1), y, "t (s)", ylabel)?;
        if let Some(ts) = shade {
            chart.draw_series([Rectangle::new(
                [(ts, y.0), (tr.1, y.1)],
                BLACK.mix(0.06).filled(),
            )])?;
        }
        for (i, s) in pts.iter().enumerate() {
            chart.draw_series(LineSeries::new(
                s.iter().copied().filter(|p| p.0 >= from),
                color(i).stroke_width(1),
            ))?;
        }
        Ok(())
    };
    draw(&top, tr.0, zoom)?;
    if let (Some(b), Some(ts)) = (bottom, zoom) {
        let b = b.titled(
            &format!(
                "steady state, t >= {} s (shaded above), own scale",
                tick_label(ts, tr.1 - tr.0)
            ),
            ("sans-serif", 15),
        )?;
        draw(&b, ts, None)?;
    }
    legend(&side, &fleet_entries(pts.len()))?;
    Ok(())
}

/// `‖x(t)‖` against the bound `k₁e^{−k₂t}` of eq. 30, log scale.
pub fn bound<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    d: &PlotData,
    k1: f64,
    k2: f64,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let Some(tr) = d.t_range else { return Ok(()) };
    let measured = d.norm_x.points();
    let ts: Vec<f64> = (0..=400)
        .map(|k| tr.0 + (tr.1 - tr.0) * k as f64 / 400.0)
        .collect();
    let bound: Vec<(f64, f64)> = ts.iter().map(|t| (*t, k1 * (-k2 * t).exp())).collect();
    let hi = measured
        .iter()
        .chain(&bound)
        .map(|p| p.1)
        .filter(|v| v.is_finite())
        .fold(f64::MIN_POSITIVE, f64::max)
        * 2.0;
    // Down to the smallest measured value, but not below `hi · FLOOR`
    // (rounding noise of 1e-15 m would squash every decade that matters):
    // what lies below is drawn on the axis, and the side panel says so.
    let lo = measured
        .iter()
        .map(|p| p.1)
        .filter(|v| *v > 0.0)
        .fold(hi, f64::min)
        .max(hi * BOUND_FLOOR)
        / 2.0;
    let clipped = measured.iter().any(|p| !(p.1 >= lo));
    let (main, side) = with_side(root, "||x(t)|| and the bound k1 exp(-k2 t) (eq. 30)")?;
    let mut chart = chart_builder(&main).build_cartesian_2d(tr.0..tr.1, (lo..hi).log_scale())?;
    let span = tr.1 - tr.0;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("||x|| (m, m/s)")
        .x_label_formatter(&|v| tick_label(*v, span))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style(("sans-serif", 14))
        .draw()?;
    let c = color(0);
    chart.draw_series(LineSeries::new(
        measured.iter().map(|p| (p.0, p.1.max(lo))),
        c.stroke_width(1),
    ))?;
    chart.draw_series(DashedLineSeries::new(
        bound.iter().map(|p| (p.0, p.1.max(lo))),
        8,
        5,
        RED.stroke_width(1),
    ))?;
    legend(
        &side,
        &[
            Entry::new("measured", c, Mark::Line),
            Entry::new("bound", RED, Mark::Dashed),
        ],
    )?;
    side.draw(&Text::new(
        format!("k1 = {}", super::style::sig(k1, 4)),
        (8, 80),
        ("sans-serif", 13),
    ))?;
    side.draw(&Text::new(
        format!("k2 = {} 1/s", super::style::sig(k2, 4)),
        (8, 98),
        ("sans-serif", 13),
    ))?;
    if clipped {
        side.draw(&Text::new(
            format!("below {}: on the axis", super::style::sig(lo, 2)),
            (8, 122),
            ("sans-serif", 13),
        ))?;
    }
    Ok(())
}

/// The lowest decade the bound plot shows, relative to its top: twelve
/// decades, from the transient down to what double precision resolves of it.
const BOUND_FLOOR: f64 = 1e-12;

/// One series against time (the connectivity panels).
pub fn single<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    e: &Envelope,
    title: &str,
    ylabel: &str,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let pts = e.points();
    let (main, side) = with_side(root, title)?;
    let (Some(a), Some(b)) = (pts.first(), pts.last()) else {
        return Ok(());
    };
    let x = if b.0 > a.0 {
        (a.0, b.0)
    } else {
        range([a.0].into_iter())
    };
    let y = range(pts.iter().map(|p| p.1).chain([0.0]));
    let mut chart = linear_chart(&main, x, y, "t (s)", ylabel)?;
    // Zero is the threshold of both connectivity panels (M^ > 0, R - d > 0).
    chart.draw_series(DashedLineSeries::new(
        [(x.0, 0.0), (x.1, 0.0)],
        8,
        5,
        RED.stroke_width(1),
    ))?;
    chart.draw_series(LineSeries::new(
        pts.iter().copied(),
        color(0).stroke_width(1),
    ))?;
    legend(
        &side,
        &[
            Entry::new(ylabel, color(0), Mark::Line),
            Entry::new("lost at 0", RED, Mark::Dashed),
        ],
    )?;
    Ok(())
}

/// Body forces of the vessels, one panel per component.
pub fn forces<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, d: &PlotData) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let (title, names) = (
        "body forces",
        [
            ("surge force tau_u", "tau_u (N)"),
            ("sway force tau_v", "tau_v (N)"),
            ("yaw moment tau_r", "tau_r (N m)"),
        ],
    );
    let Some(tr) = d.t_range else { return Ok(()) };
    let (main, side) = with_side(root, &format!("{title}{}", drawn_note(d)))?;
    let panels = main.split_evenly((3, 1));
    for (k, area) in panels.iter().enumerate() {
        let pts: Vec<Vec<(f64, f64)>> = d.force.iter().map(|f| f[k].points()).collect();
        let zero = pts.iter().flatten().all(|p| p.1 == 0.0);
        let area = area.titled(
            &format!(
                "{}{}",
                names[k].0,
                if zero { " (zero throughout)" } else { "" }
            ),
            ("sans-serif", 15),
        )?;
        let y = range(pts.iter().flatten().map(|p| p.1));
        let mut chart = linear_chart(&area, tr, y, "t (s)", names[k].1)?;
        for (i, s) in pts.iter().enumerate() {
            chart.draw_series(LineSeries::new(s.iter().copied(), color(i).stroke_width(1)))?;
        }
    }
    legend(&side, &fleet_entries(d.n))?;
    Ok(())
}

/// The current each follower meets (thin) and, where it runs an on-board
/// estimator, its estimate (thick), per earth axis.
pub fn current<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, d: &PlotData) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let Some(tr) = d.t_range else { return Ok(()) };
    let estimated = d.estimate.iter().any(|e| !e[0].points().is_empty());
    let what = if estimated {
        "ocean current: true where each vehicle is (thin) and its on-board estimate (thick)"
    } else {
        "ocean current where each vehicle is (unknown to the controllers)"
    };
    let (main, side) = with_side(root, &format!("{what}{}", drawn_note(d)))?;
    let panels = main.split_evenly((2, 1));
    let names = [
        ("east (x) component", "c_x (m/s)"),
        ("north (y) component", "c_y (m/s)"),
    ];
    for (k, area) in panels.iter().enumerate() {
        let truth: Vec<Vec<(f64, f64)>> = d.current.iter().map(|c| c[k].points()).collect();
        let est: Vec<Vec<(f64, f64)>> = d.estimate.iter().map(|c| c[k].points()).collect();
        let area = area.titled(names[k].0, ("sans-serif", 15))?;
        let y = range(truth.iter().chain(&est).flatten().map(|p| p.1));
        let mut chart = linear_chart(&area, tr, y, "t (s)", names[k].1)?;
        for (i, s) in truth.iter().enumerate() {
            chart.draw_series(LineSeries::new(s.iter().copied(), color(i).stroke_width(1)))?;
        }
        for (i, s) in est.iter().enumerate() {
            chart.draw_series(LineSeries::new(s.iter().copied(), color(i).stroke_width(3)))?;
        }
    }
    if d.n <= LEGEND_MAX {
        let mut entries = fleet_entries(d.n);
        if estimated {
            entries.push(Entry::new("thin: true".to_string(), BLACK, Mark::Line));
            entries.push(Entry::new("thick: estimate".to_string(), BLACK, Mark::Line));
        }
        legend(&side, &entries)?;
    }
    Ok(())
}

/// The formation over time as an animated GIF: equal aspect, labelled
/// axes in metres, the time in each frame's title.
pub fn gif(path: &std::path::Path, d: &PlotData) -> DrawResult<()> {
    let root = super::bitmap::Bitmap(BitMapBackend::gif(path, GIF_SIZE, 60)?).into_drawing_area();
    let snaps = d.snapshots();
    let view = gif_view(&snaps);
    for k in 0..snaps.len() {
        root.fill(&WHITE)?;
        gif_frame(&root, &snaps, k, view)?;
        root.present()?;
    }
    Ok(())
}

/// Size of the GIF (px).
const GIF_SIZE: (u32, u32) = (760, 560);

/// The GIF's fixed, equal-aspect view over every frame.
fn gif_view(snaps: &[super::data::Snapshot]) -> ((f64, f64), (f64, f64)) {
    let all = || snaps.iter().flat_map(|s| s.pos.iter().chain([&s.leader]));
    // The title takes about 30 px above the chart.
    let area = (
        GIF_SIZE.0.saturating_sub(super::style::SIDE),
        GIF_SIZE.1.saturating_sub(30),
    );
    equal_aspect(
        range(all().map(|p| p[0])),
        range(all().map(|p| p[1])),
        plot_pixels(area),
    )
}

/// Frame `k` of the GIF: the leader's path so far, the followers' recent
/// tracks, labelled axes in metres and the time in the title.
fn gif_frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    snaps: &[super::data::Snapshot],
    k: usize,
    (xr, yr): ((f64, f64), (f64, f64)),
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let s = &snaps[k];
    let (main, side) = with_side(root, &format!("t = {:.1} s", s.t))?;
    let mut chart = linear_chart(&main, xr, yr, "x (m)", "y (m)")?;
    chart.draw_series(DashedLineSeries::new(
        snaps[..=k].iter().map(|q| (q.leader[0], q.leader[1])),
        6,
        4,
        BLACK.stroke_width(1),
    ))?;
    chart.draw_series([Circle::new((s.leader[0], s.leader[1]), 6, BLACK.filled())])?;
    let from = k.saturating_sub(50);
    for i in 0..s.pos.len() {
        chart.draw_series(LineSeries::new(
            snaps[from..=k].iter().map(|q| (q.pos[i][0], q.pos[i][1])),
            color(i).mix(0.5),
        ))?;
        chart.draw_series([Circle::new(
            (s.pos[i][0], s.pos[i][1]),
            4,
            color(i).filled(),
        )])?;
    }
    legend(
        &side,
        &[
            Entry::new("leader", BLACK, Mark::Dot),
            Entry::new("followers", color(0), Mark::Dot),
        ],
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gif_frame_has_labelled_equal_aspect_axes() {
        super::super::register_font();
        let snap = |t: f64, x: f64| super::super::data::Snapshot {
            t,
            leader: [x, 0.0],
            pos: vec![[x - 10.0, 5.0], [x - 10.0, -5.0]],
        };
        let snaps = vec![snap(0.0, 0.0), snap(50.0, 100.0), snap(100.0, 200.0)];
        let (xr, yr) = gif_view(&snaps);
        let px = plot_pixels((GIF_SIZE.0 - super::super::style::SIDE, GIF_SIZE.1 - 30));
        assert!(((xr.1 - xr.0) / px.0 - (yr.1 - yr.0) / px.1).abs() < 1e-9);
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, GIF_SIZE).into_drawing_area();
            gif_frame(&root, &snaps, 1, (xr, yr)).unwrap();
            root.present().unwrap();
        }
        for label in ["t = 50.0 s", "x (m)", "y (m)", "leader", "followers"] {
            assert!(svg.contains(label), "{label} missing");
        }
    }

    #[test]
    fn the_zoom_starts_after_the_transient() {
        // 300 m decaying in ~10 s, then ±0.5 m chattering to t = 300 s.
        let s: Vec<(f64, f64)> = (0..3000)
            .map(|k| {
                let t = k as f64 * 0.1;
                (
                    t,
                    300.0 * (-t / 2.0).exp() + if k % 2 == 0 { 0.5 } else { -0.5 },
                )
            })
            .collect();
        let ts = steady_start(std::slice::from_ref(&s), (0.0, 299.9)).expect("a transient");
        assert!(ts > 10.0 && ts < 12.0, "{ts}");
        // The zoomed panel's range is the steady state's, not the transient's.
        let y = range(s.iter().filter(|p| p.0 >= ts).map(|p| p.1));
        assert!(y.1 - y.0 < 3.5, "{y:?}");
        // A transient over in the first 1 % of the run is zoomed past too.
        let quick: Vec<(f64, f64)> = (0..1000)
            .map(|k| {
                (
                    k as f64 * 0.3,
                    if k < 5 {
                        300.0
                    } else {
                        5.0 * (k as f64 * 0.1).sin()
                    },
                )
            })
            .collect();
        assert_eq!(steady_start(&[quick], (0.0, 299.7)), Some(1.5));
        // No transient: no zoom.
        let flat: Vec<(f64, f64)> = (0..100).map(|k| (k as f64, (k % 2) as f64)).collect();
        assert_eq!(steady_start(&[flat], (0.0, 99.0)), None);
        // Growing: nothing above three times the final level.
        let grow: Vec<(f64, f64)> = (0..100).map(|k| (k as f64, k as f64)).collect();
        assert_eq!(steady_start(&[grow], (0.0, 100.0)), None);
    }
}
