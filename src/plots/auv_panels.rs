//! The panels of 3-D runs: depth against time, the side views and, for
//! the torpedo (REMUS 100), its actuators and its attitude: what a
//! reviewer checks of an underactuated AUV besides where it went.

use super::data::PlotData;
use super::run_panels::{drawn_note, linear_chart};
use super::style::{
    chart_builder, color, fleet_entries, legend, range, tick_label, with_side, Entry, Mark,
};
use super::DrawResult;
use plotters::coord::Shift;
use plotters::prelude::*;

/// 3-D runs: depth against time (leader dashed; the axis points down, as
/// depth does) above the vertical tracking error `e_z = z − z_0 − d_z`.
pub fn depth<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, d: &PlotData) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let Some(tr) = d.t_range else { return Ok(()) };
    let (main, side) = with_side(root, &format!("depth{}", drawn_note(d)))?;
    let h = main.dim_in_pixel().1;
    let (top, bottom) = main.split_vertically(h * 55 / 100);
    let lead = d.leader_depth.points();
    let z: Vec<Vec<(f64, f64)>> = d.depth.iter().map(|e| e[0].points()).collect();
    // Plotted as −z so that deeper is lower; the ticks say z.
    let (lo, hi) = range(z.iter().flatten().chain(&lead).map(|p| p.1));
    let top = top.titled("depth z (positive down)", ("sans-serif", 15))?;
    let mut chart = chart_builder(&top).build_cartesian_2d(tr.0..tr.1, -hi..-lo)?;
    let (xs, ys) = (tr.1 - tr.0, hi - lo);
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("z (m)")
        .x_label_formatter(&|v| tick_label(*v, xs))
        .y_label_formatter(&|v| tick_label(-*v, ys))
        .light_line_style(BLACK.mix(0.04))
        .label_style(("sans-serif", 14))
        .draw()?;
    for (i, s) in z.iter().enumerate() {
        chart.draw_series(LineSeries::new(
            s.iter().map(|p| (p.0, -p.1)),
            color(i).stroke_width(1),
        ))?;
    }
    chart.draw_series(DashedLineSeries::new(
        lead.iter().map(|p| (p.0, -p.1)),
        10,
        6,
        BLACK.stroke_width(1),
    ))?;
    let ez: Vec<Vec<(f64, f64)>> = d.depth.iter().map(|e| e[1].points()).collect();
    let bottom = bottom.titled(
        "vertical tracking error e_z = z - z0 - d_z",
        ("sans-serif", 15),
    )?;
    let y = range(ez.iter().flatten().map(|p| p.1));
    let mut chart = linear_chart(&bottom, tr, y, "t (s)", "e_z (m)")?;
    for (i, s) in ez.iter().enumerate() {
        chart.draw_series(LineSeries::new(s.iter().copied(), color(i).stroke_width(1)))?;
    }
    legend(&side, &auv_entries(d))?;
    Ok(())
}

/// The legend of the 3-D panels: the leader dashed, the AUVs by number
/// (or their count, for a swarm).
fn auv_entries(d: &PlotData) -> Vec<Entry> {
    let mut entries = vec![Entry::new("leader", BLACK, Mark::Dashed)];
    entries.extend(fleet_entries(d.n));
    entries
}

/// 3-D runs seen from the side: the paths in the x–z and y–z planes,
/// depth down (the plan view's companions; the vertical scale is the
/// depth range's own, not the horizontal one, as in any section).
pub fn sections<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, d: &PlotData) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let (main, side) = with_side(root, &format!("side views, depth down{}", drawn_note(d)))?;
    let panels = main.split_evenly((2, 1));
    for (k, (area, name)) in panels.iter().zip(["x", "y"]).enumerate() {
        let paths: Vec<Vec<[f64; 2]>> = d.sections.iter().map(|s| s[k].points()).collect();
        let lead = d.leader_sections[k].points();
        let all = || paths.iter().flatten().chain(&lead);
        let (xlo, xhi) = range(all().map(|p| p[0]));
        let (zlo, zhi) = range(all().map(|p| p[1]));
        let area = area.titled(&format!("{name}-z plane"), ("sans-serif", 15))?;
        // Plotted as −z so that deeper is lower; the ticks say z.
        let mut chart = chart_builder(&area).build_cartesian_2d(xlo..xhi, -zhi..-zlo)?;
        let (xs, zs) = (xhi - xlo, zhi - zlo);
        chart
            .configure_mesh()
            .x_desc(format!("{name} (m)"))
            .y_desc("z (m, positive down)")
            .x_label_formatter(&|v| tick_label(*v, xs))
            .y_label_formatter(&|v| tick_label(-*v, zs))
            .light_line_style(BLACK.mix(0.04))
            .label_style(("sans-serif", 14))
            .draw()?;
        for (i, path) in paths.iter().enumerate() {
            // Two pixels: one-pixel lines along a grid line read as dots.
            chart.draw_series(LineSeries::new(
                path.iter().map(|p| (p[0], -p[1])),
                color(i).stroke_width(2),
            ))?;
        }
        chart.draw_series(DashedLineSeries::new(
            lead.iter().map(|p| (p[0], -p[1])),
            10,
            6,
            BLACK.stroke_width(1),
        ))?;
    }
    legend(&side, &auv_entries(d))?;
    Ok(())
}

/// One row of a stacked panel: its title, its axis label, one series per
/// follower and the limits drawn dashed (none: `None`).
struct Row<'a> {
    title: &'a str,
    ylabel: &'a str,
    series: Vec<Vec<(f64, f64)>>,
    limits: Option<(f64, f64)>,
}

/// Rows stacked over one time axis, the followers by colour in the side
/// panel and the limits (when a row has them) dashed red.
fn stacked<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    d: &PlotData,
    title: &str,
    rows: &[Row<'_>],
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let Some(tr) = d.t_range else { return Ok(()) };
    let (main, side) = with_side(root, &format!("{title}{}", drawn_note(d)))?;
    let areas = main.split_evenly((rows.len(), 1));
    for (row, area) in rows.iter().zip(&areas) {
        let area = area.titled(row.title, ("sans-serif", 15))?;
        let limits = row.limits.into_iter().flat_map(|(a, b)| [a, b]);
        let y = range(row.series.iter().flatten().map(|p| p.1).chain(limits));
        let mut chart = linear_chart(&area, tr, y, "t (s)", row.ylabel)?;
        for (i, s) in row.series.iter().enumerate() {
            chart.draw_series(LineSeries::new(s.iter().copied(), color(i).stroke_width(1)))?;
        }
        for v in row.limits.into_iter().flat_map(|(a, b)| [a, b]) {
            chart.draw_series(DashedLineSeries::new(
                [(tr.0, v), (tr.1, v)],
                8,
                5,
                RED.stroke_width(1),
            ))?;
        }
    }
    let mut entries = fleet_entries(d.n);
    if rows.iter().any(|r| r.limits.is_some()) {
        entries.push(Entry::new("limits", RED, Mark::Dashed));
    }
    legend(&side, &entries)?;
    Ok(())
}

/// The torpedo's actuators as they are (the servo and the propeller lag
/// and clip the commands, which `timeseries.csv` keeps): rudder and stern
/// planes in degrees, the propeller in rpm, their limits dashed.
pub fn actuators<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, d: &PlotData) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let series = |k: usize| d.body.iter().map(|b| b[3 + k].points()).collect();
    let lim = d.actuator_limits;
    let fin = lim.map(|l| (-l[0].to_degrees(), l[0].to_degrees()));
    let fin_s = lim.map(|l| (-l[1].to_degrees(), l[1].to_degrees()));
    let rpm = lim.map(|l| (0.0, l[2]));
    stacked(
        root,
        d,
        "actuators (actual positions)",
        &[
            Row {
                title: "rudder delta_r",
                ylabel: "delta_r (deg)",
                series: series(0),
                limits: fin,
            },
            Row {
                title: "stern planes delta_s",
                ylabel: "delta_s (deg)",
                series: series(1),
                limits: fin_s,
            },
            Row {
                title: "propeller n",
                ylabel: "n (rpm)",
                series: series(2),
                limits: rpm,
            },
        ],
    )
}

/// The torpedo's attitude: roll, pitch and yaw (zyx Euler angles) in
/// degrees.
pub fn attitude<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, d: &PlotData) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let series = |k: usize| d.body.iter().map(|b| b[k].points()).collect();
    let rows = [
        ("roll phi", "phi (deg)"),
        ("pitch theta (positive nose up)", "theta (deg)"),
        ("yaw psi (0 = north, x)", "psi (deg)"),
    ];
    let rows: Vec<Row<'_>> = rows
        .iter()
        .enumerate()
        .map(|(k, &(title, ylabel))| Row {
            title,
            ylabel,
            series: series(k),
            limits: None,
        })
        .collect();
    stacked(root, d, "attitude", &rows)
}
