//! The paper's panels as PNG and SVG (plotters, with an embedded DejaVu
//! Sans so nothing depends on system fonts), and an optional GIF.

use crate::check::Check;
use crate::scenario::Scenario;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use shoal_consensus::{Neighbourhood, Order};
use shoal_sim::Frame;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .map_err(|_| ())
            .expect("the embedded DejaVu Sans is a valid font");
    });
}

/// Decimated series kept for plotting.
#[derive(Debug, Clone, Default)]
pub struct PlotData {
    n: usize,
    p: usize,
    t: Vec<f64>,
    leader: Vec<[f64; 2]>,
    pos: Vec<Vec<[f64; 2]>>,
    err: Vec<Vec<[f64; 2]>>,
    verr: Vec<Vec<[f64; 2]>>,
    force: Vec<Vec<[f64; 3]>>,
    norm_x: Vec<f64>,
    lambda: Vec<(f64, f64)>,
    slack: Vec<(f64, f64)>,
}

impl PlotData {
    /// Keeps the first `n` agents.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            pos: vec![Vec::new(); n],
            err: vec![Vec::new(); n],
            verr: vec![Vec::new(); n],
            force: vec![Vec::new(); n],
            ..Self::default()
        }
    }

    /// Adds a frame.
    pub fn push<const P: usize>(&mut self, f: &Frame<'_, P>) {
        self.p = P;
        self.t.push(f.t);
        self.leader.push([f.leader_pos[0], f.leader_pos[1]]);
        for (i, a) in f.agents.iter().take(self.n).enumerate() {
            self.pos[i].push([a.pos[0], a.pos[1]]);
            self.err[i].push([a.err[0], a.err[1]]);
            self.verr[i].push([a.verr[0], a.verr[1]]);
            self.force[i].push(a.force);
        }
        self.norm_x.push(f.norm_x);
        if let Some(l) = f.lambda_min {
            self.lambda.push((f.t, l));
        }
        if let Some(s) = f.min_slack {
            self.slack.push((f.t, s));
        }
    }
}

// Series are drawn 1 px wide: plotters renders wider polylines with miter
// joins, which spike far outside the chart where a chattering path reverses.
const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The legend box every panel uses.
fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
}

fn color(i: usize) -> RGBColor {
    COLORS[i % COLORS.len()]
}

type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * (1.0 + hi.abs()));
    (lo - pad, hi + pad)
}

macro_rules! drawer {
    ($name:ident, |$root:ident, $($arg:ident : $ty:ty),*| $body:block) => {
        struct $name<'a> { $($arg: $ty),* }
        impl<'a> $name<'a> {
            fn draw<DB: DrawingBackend>(&self, $root: &DrawingArea<DB, Shift>) -> DrawResult<()>
            where DB::ErrorType: 'static {
                let Self { $($arg),* } = self;
                $(let $arg: $ty = *$arg;)*
                $body
            }
        }
    };
}

/// Draws `d` into `<dir>/<name>.png` and `<dir>/<name>.svg`.
fn save<T>(
    dir: &Path,
    name: &str,
    size: (u32, u32),
    d: &T,
    draw_png: fn(&T, &DrawingArea<BitMapBackend<'_>, Shift>) -> DrawResult<()>,
    draw_svg: fn(&T, &DrawingArea<SVGBackend<'_>, Shift>) -> DrawResult<()>,
) -> DrawResult<()> {
    let png = dir.join(format!("{name}.png"));
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw_png(d, &root)?;
        root.present()?;
    }
    let svg = dir.join(format!("{name}.svg"));
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw_svg(d, &root)?;
        root.present()?;
    }
    Ok(())
}

drawer!(Trajectories, |root, d: &'a PlotData, title: &'a str| {
    let xs = d.pos.iter().flatten().chain(&d.leader).map(|p| p[0]);
    let ys = d.pos.iter().flatten().chain(&d.leader).map(|p| p[1]);
    let (x0, x1) = range(xs);
    let (y0, y1) = range(ys);
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    let dashed = DashedLineSeries::new(
        d.leader.iter().map(|p| (p[0], p[1])),
        10,
        6,
        BLACK.stroke_width(1),
    );
    chart
        .draw_series(dashed)?
        .label("leader")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(1)));
    for (i, path) in d.pos.iter().enumerate() {
        let c = color(i);
        let s = chart.draw_series(LineSeries::new(
            path.iter().map(|p| (p[0], p[1])),
            c.stroke_width(1),
        ))?;
        if d.n <= 10 {
            s.label(format!("AUV {}", i + 1)).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(1))
            });
        }
        if let (Some(a), Some(b)) = (path.first(), path.last()) {
            chart.draw_series([Circle::new((a[0], a[1]), 5, c.stroke_width(1))])?;
            chart.draw_series([Circle::new((b[0], b[1]), 5, c.filled())])?;
            if d.n <= 30 {
                chart.draw_series([Text::new(
                    format!("{}", i + 1),
                    (a[0], a[1]),
                    ("sans-serif", 16).into_font().color(&c),
                )])?;
            }
        }
    }
    if let (Some(a), Some(b)) = (d.leader.first(), d.leader.last()) {
        chart.draw_series([Circle::new((a[0], a[1]), 5, BLACK.stroke_width(1))])?;
        chart.draw_series([Circle::new((b[0], b[1]), 5, BLACK.filled())])?;
    }
    legend(&mut chart)?;
    Ok(())
});

/// A titled chart over time `[max(t0, 0), t1]` × `[y0, y1]` with its mesh drawn.
fn time_chart<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    title: &str,
    ylabel: &str,
    (t0, t1): (f64, f64),
    (y0, y1): (f64, f64),
) -> DrawResult<
    ChartContext<
        'a,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(t0.max(0.0)..t1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(ylabel)
        .draw()?;
    Ok(chart)
}

drawer!(TimeSeries, |root,
                     d: &'a PlotData,
                     series: &'a [Vec<f64>],
                     title: &'a str,
                     ylabel: &'a str| {
    let (t0, t1) = range(d.t.iter().copied());
    let (y0, y1) = range(series.iter().flatten().copied());
    let mut chart = time_chart(root, title, ylabel, (t0, t1), (y0, y1))?;
    for (i, s) in series.iter().enumerate() {
        let c = color(i);
        let drawn = chart.draw_series(LineSeries::new(
            d.t.iter().copied().zip(s.iter().copied()),
            c.stroke_width(1),
        ))?;
        if series.len() <= 10 {
            drawn.label(format!("AUV {}", i + 1)).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(1))
            });
        }
    }
    if series.len() <= 10 {
        legend(&mut chart)?;
    }
    Ok(())
});

drawer!(BoundPlot, |root, d: &'a PlotData, k1: f64, k2: f64| {
    let floor = 1e-4;
    let bound: Vec<f64> = d.t.iter().map(|t| k1 * (-k2 * t).exp()).collect();
    let (t0, t1) = range(d.t.iter().copied());
    let hi = d
        .norm_x
        .iter()
        .chain(&bound)
        .copied()
        .filter(|v| v.is_finite())
        .fold(floor * 10.0, f64::max)
        * 2.0;
    let lo = d
        .norm_x
        .iter()
        .copied()
        .filter(|v| *v > 0.0)
        .fold(hi, f64::min)
        .max(floor)
        / 2.0;
    let mut chart = ChartBuilder::on(root)
        .caption(
            "||x(t)|| and the bound k1 exp(-k2 t) (eq. 30)",
            ("sans-serif", 22),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(t0.max(0.0)..t1, (lo..hi).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("||x|| (m, m/s)")
        .draw()?;
    let c = color(0);
    chart
        .draw_series(LineSeries::new(
            d.t.iter().copied().zip(d.norm_x.iter().map(|v| v.max(lo))),
            c.stroke_width(1),
        ))?
        .label("measured ||[eta~; v~]||")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(1)));
    chart
        .draw_series(DashedLineSeries::new(
            d.t.iter().copied().zip(bound.iter().map(|v| v.max(lo))),
            8,
            5,
            RED.stroke_width(1),
        ))?
        .label(format!("k1 exp(-k2 t), k1 = {k1:.3}, k2 = {k2:.3e}"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(1)));
    legend(&mut chart)?;
    Ok(())
});

drawer!(Xy, |root,
             pts: &'a [(f64, f64)],
             title: &'a str,
             ylabel: &'a str| {
    let (t0, t1) = range(pts.iter().map(|p| p.0));
    let (y0, y1) = range(pts.iter().map(|p| p.1).chain([0.0]));
    let mut chart = time_chart(root, title, ylabel, (t0, t1), (y0, y1))?;
    chart.draw_series(LineSeries::new(
        pts.iter().copied(),
        color(0).stroke_width(1),
    ))?;
    Ok(())
});

drawer!(Forces, |root, d: &'a PlotData| {
    let panels = root.split_evenly((3, 1));
    let names = [
        "surge force tau_u (N)",
        "sway force tau_v (N)",
        "yaw moment tau_r (N m)",
    ];
    let (t0, t1) = range(d.t.iter().copied());
    for (k, area) in panels.iter().enumerate() {
        let (y0, y1) = range(d.force.iter().flatten().map(|f| f[k]));
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(70)
            .caption(names[k], ("sans-serif", 16))
            .build_cartesian_2d(t0.max(0.0)..t1, y0..y1)?;
        chart.configure_mesh().x_desc("t (s)").draw()?;
        for (i, f) in d.force.iter().enumerate() {
            chart.draw_series(LineSeries::new(
                d.t.iter().copied().zip(f.iter().map(|v| v[k])),
                color(i).stroke_width(1),
            ))?;
        }
    }
    Ok(())
});

/// Writes every plot that applies to the scenario.
pub fn write_all(
    dir: &Path,
    sc: &Scenario,
    d: &PlotData,
    check: &Check,
    animate: bool,
) -> DrawResult<()> {
    register_font();
    if d.t.is_empty() {
        return Ok(());
    }
    let size = (1000, 700);
    let title = format!("{}: law {} trajectories", sc.name, sc.law.name());
    let tr = Trajectories { d, title: &title };
    save(
        dir,
        "trajectories",
        (1000, 800),
        &tr,
        |s, a| s.draw(a),
        |s, a| s.draw(a),
    )?;
    let comp = |f: fn(&[f64; 2]) -> f64, src: &[Vec<[f64; 2]>]| -> Vec<Vec<f64>> {
        src.iter().map(|s| s.iter().map(f).collect()).collect()
    };
    let ex = comp(|e| e[0], &d.err);
    let ey = comp(|e| e[1], &d.err);
    let panels: Vec<(&str, Vec<Vec<f64>>, &str, &str)> = {
        let mut v = vec![
            (
                "error_x",
                ex,
                "X position tracking error",
                "x - x0 - d_x (m)",
            ),
            (
                "error_y",
                ey,
                "Y position tracking error",
                "y - y0 - d_y (m)",
            ),
        ];
        if sc.law.order() == Order::Second {
            v.push((
                "velocity_error_x",
                comp(|e| e[0], &d.verr),
                "X velocity tracking error",
                "vx - vx0 (m/s)",
            ));
            v.push((
                "velocity_error_y",
                comp(|e| e[1], &d.verr),
                "Y velocity tracking error",
                "vy - vy0 (m/s)",
            ));
        }
        v
    };
    for (name, series, title, ylabel) in &panels {
        let ts = TimeSeries {
            d,
            series,
            title,
            ylabel,
        };
        save(dir, name, size, &ts, |s, a| s.draw(a), |s, a| s.draw(a))?;
    }
    // Laws whose theorem gives `k1 e^{-k2 t}` (law B) get the bound panel.
    if let (Some(k1), Some(k2)) = (check.report.k1, check.report.k2) {
        let b = BoundPlot { d, k1, k2 };
        save(dir, "bound", size, &b, |s, a| s.draw(a), |s, a| s.draw(a))?;
    }
    let conn: Option<(&[(f64, f64)], &str, &str)> = match sc.law.neighbourhood() {
        Neighbourhood::Radius => Some((
            &d.lambda,
            "lambda_min(M^(t)) (law S connectivity)",
            "lambda_min",
        )),
        Neighbourhood::Maintained => Some((
            &d.slack,
            "minimum slack R - d over maintained edges (law C)",
            "R - d (m)",
        )),
        Neighbourhood::Fixed => None,
    };
    if let Some((pts, title, ylabel)) = conn {
        if !pts.is_empty() {
            let x = Xy { pts, title, ylabel };
            save(
                dir,
                "connectivity",
                size,
                &x,
                |s, a| s.draw(a),
                |s, a| s.draw(a),
            )?;
        }
    }
    if d.p == 3 {
        let f = Forces { d };
        save(
            dir,
            "forces",
            (1000, 900),
            &f,
            |s, a| s.draw(a),
            |s, a| s.draw(a),
        )?;
    }
    if animate {
        gif(dir, d)?;
    }
    Ok(())
}

fn gif(dir: &Path, d: &PlotData) -> DrawResult<()> {
    let path = dir.join("formation.gif");
    let root = BitMapBackend::gif(&path, (640, 520), 60)?.into_drawing_area();
    let xs = d.pos.iter().flatten().chain(&d.leader).map(|p| p[0]);
    let ys = d.pos.iter().flatten().chain(&d.leader).map(|p| p[1]);
    let (x0, x1) = range(xs);
    let (y0, y1) = range(ys);
    let frames = d.t.len();
    let stride = frames.div_ceil(200).max(1);
    for k in (0..frames).step_by(stride) {
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("t = {:.1} s", d.t[k]), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart.configure_mesh().draw()?;
        chart.draw_series(DashedLineSeries::new(
            d.leader[..=k].iter().map(|p| (p[0], p[1])),
            6,
            4,
            BLACK.stroke_width(1),
        ))?;
        chart.draw_series([Circle::new(
            (d.leader[k][0], d.leader[k][1]),
            6,
            BLACK.filled(),
        )])?;
        for (i, path) in d.pos.iter().enumerate() {
            let from = k.saturating_sub(50 * stride);
            chart.draw_series(LineSeries::new(
                path[from..=k].iter().map(|p| (p[0], p[1])),
                color(i).mix(0.5),
            ))?;
            chart.draw_series([Circle::new((path[k][0], path[k][1]), 4, color(i).filled())])?;
        }
        root.present()?;
    }
    Ok(())
}

/// Sweep plots: the first metric against the first axis with error bars
/// (mean ± std over seeds), and for two axes heat maps of the first
/// metric's mean and of the divergence fraction.
pub fn sweep_plots(
    dir: &Path,
    sweep: &crate::sweep::Sweep,
    records: &[crate::sweep::RunRecord],
) -> DrawResult<()> {
    register_font();
    if records.is_empty() || sweep.metrics.is_empty() {
        return Ok(());
    }
    let num = |s: &str| s.parse::<f64>().ok();
    let metric = &sweep.metrics[0];
    let mut points: std::collections::BTreeMap<usize, (Vec<String>, Vec<f64>, usize, usize)> =
        Default::default();
    for r in records {
        let e = points
            .entry(r.point)
            .or_insert_with(|| (r.values.clone(), Vec::new(), 0, 0));
        if let Some(v) = r.metrics[0] {
            e.1.push(v);
        }
        e.2 += 1;
        if r.diverged {
            e.3 += 1;
        }
    }
    if sweep.axes.len() == 1 {
        let key = &sweep.axes[0].0;
        let rows: Vec<(f64, f64, f64)> = points
            .values()
            .enumerate()
            .filter_map(|(k, (vals, ms, _, _))| {
                let s = crate::sweep::stats(ms);
                Some((num(&vals[0]).unwrap_or(k as f64), s[0]?, s[1]?))
            })
            .collect();
        if rows.is_empty() {
            return Ok(());
        }
        let d = ErrorBars {
            rows: &rows,
            key,
            metric,
        };
        save(
            dir,
            &format!("{metric}_vs_{}", key.replace('.', "_")),
            (1000, 700),
            &d,
            |s, a| s.draw(a),
            |s, a| s.draw(a),
        )?;
    } else if sweep.axes.len() == 2 {
        let (k0, v0) = &sweep.axes[0];
        let (k1, v1) = &sweep.axes[1];
        let mut mean = vec![vec![None; v1.len()]; v0.len()];
        let mut div = vec![vec![None; v1.len()]; v0.len()];
        for (vals, ms, runs, diverged) in points.values() {
            let (Some(i), Some(j)) = (
                v0.iter().position(|v| v == &vals[0]),
                v1.iter().position(|v| v == &vals[1]),
            ) else {
                continue;
            };
            mean[i][j] = crate::sweep::stats(ms)[0];
            div[i][j] = Some(*diverged as f64 / (*runs).max(1) as f64);
        }
        let h = Heat {
            cells: &mean,
            xs: v0,
            ys: v1,
            kx: k0,
            ky: k1,
            title: &format!("mean {metric}"),
            log: true,
        };
        save(
            dir,
            &format!("{metric}_heatmap"),
            (1000, 800),
            &h,
            |s, a| s.draw(a),
            |s, a| s.draw(a),
        )?;
        let h = Heat {
            cells: &div,
            xs: v0,
            ys: v1,
            kx: k0,
            ky: k1,
            title: "fraction of runs diverged",
            log: false,
        };
        save(
            dir,
            "diverged_heatmap",
            (1000, 800),
            &h,
            |s, a| s.draw(a),
            |s, a| s.draw(a),
        )?;
    }
    Ok(())
}

drawer!(ErrorBars, |root,
                    rows: &'a [(f64, f64, f64)],
                    key: &'a str,
                    metric: &'a str| {
    let (x0, x1) = range(rows.iter().map(|r| r.0));
    let (y0, y1) = range(rows.iter().flat_map(|r| [r.1 - r.2, r.1 + r.2]));
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("{metric} against {key} (mean and std over seeds)"),
            ("sans-serif", 22),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart.configure_mesh().x_desc(key).y_desc(metric).draw()?;
    chart.draw_series(LineSeries::new(
        rows.iter().map(|r| (r.0, r.1)),
        color(0).stroke_width(1),
    ))?;
    chart.draw_series(rows.iter().map(|r| {
        PathElement::new(
            vec![(r.0, r.1 - r.2), (r.0, r.1 + r.2)],
            color(0).stroke_width(1),
        )
    }))?;
    chart.draw_series(
        rows.iter()
            .map(|r| Circle::new((r.0, r.1), 4, color(0).filled())),
    )?;
    Ok(())
});

drawer!(Heat, |root,
               cells: &'a [Vec<Option<f64>>],
               xs: &'a [String],
               ys: &'a [String],
               kx: &'a str,
               ky: &'a str,
               title: &'a str,
               log: bool| {
    let vals: Vec<f64> = cells
        .iter()
        .flatten()
        .filter_map(|v| *v)
        .filter(|v| v.is_finite())
        .collect();
    let tr = |v: f64| if log { v.max(1e-12).log10() } else { v };
    let lo = vals.iter().copied().map(tr).fold(f64::INFINITY, f64::min);
    let hi = vals
        .iter()
        .copied()
        .map(tr)
        .fold(f64::NEG_INFINITY, f64::max);
    let span = if hi > lo { hi - lo } else { 1.0 };
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("{title}{}", if log { " (colour: log10)" } else { "" }),
            ("sans-serif", 22),
        )
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(-0.5..xs.len() as f64 - 0.5, -0.5..ys.len() as f64 - 0.5)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(kx)
        .y_desc(ky)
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
        .draw()?;
    for (i, row) in cells.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            let style = match v {
                Some(v) if v.is_finite() => {
                    let t = ((tr(*v) - lo) / span).clamp(0.0, 1.0);
                    RGBColor(
                        (255.0 * t) as u8,
                        (60.0 + 120.0 * (1.0 - (2.0 * t - 1.0).abs())) as u8,
                        (255.0 * (1.0 - t)) as u8,
                    )
                    .filled()
                }
                _ => RGBColor(220, 220, 220).filled(),
            };
            chart.draw_series([Rectangle::new(
                [
                    (i as f64 - 0.5, j as f64 - 0.5),
                    (i as f64 + 0.5, j as f64 + 0.5),
                ],
                style,
            )])?;
            if let Some(v) = v {
                chart.draw_series([Text::new(
                    format!("{v:.3}"),
                    (i as f64 - 0.4, j as f64),
                    ("sans-serif", 12),
                )])?;
            }
        }
    }
    Ok(())
});
