//! The paper's panels as PNG and SVG (plotters, with an embedded DejaVu
//! Sans so nothing depends on system fonts), an optional GIF, and the
//! sweep and tune plots. The plots receive plain data (a run's
//! [`PlotData`], a sweep's [`Line`] or [`Heat`], a tuning's
//! [`Convergence`]): what to draw is decided by their callers, so this
//! module depends on no command but `check`'s report.
//!
//! * [`data`]: what the plots receive — min/max envelopes, never dropped
//!   samples, so no extreme is hidden.
//! * [`style`]: shared layout — equal-aspect plan views, readable ticks,
//!   legends and colour bars beside the data.
//! * [`run_panels`], [`auv_panels`], [`safety_panel`], [`sweep_panels`],
//!   [`tune_panel`]: the figures.

mod auv_panels;
mod bitmap;
pub mod data;
mod labels;
mod run_panels;
mod safety_panel;
pub mod style;
mod sweep_panels;
mod tune_panel;

pub use data::PlotData;
pub use sweep_panels::{Heat, Line};
pub use tune_panel::Convergence;

use crate::check::Check;
use crate::neighbourhoods::Margin;
use crate::scenario::Scenario;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use shoal_consensus::Order;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Registers the embedded font (once).
pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .map_err(|_| ())
            .expect("the embedded DejaVu Sans is a valid font");
    });
}

type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

/// A figure that can be drawn on any backend.
trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<()>
    where
        DB::ErrorType: 'static;
}

/// A figure from a closure generic over the backend, written out per use
/// by [`figure!`].
macro_rules! figure {
    ($name:ident { $($field:ident : $ty:ty),* $(,)? } => |$root:ident, $self_:ident| $body:expr) => {
        struct $name<'a> { $($field: $ty,)* _life: std::marker::PhantomData<&'a ()> }
        impl Figure for $name<'_> {
            fn draw<DB: DrawingBackend>(&self, $root: &DrawingArea<DB, Shift>) -> DrawResult<()>
            where
                DB::ErrorType: 'static,
            {
                let $self_ = self;
                $body
            }
        }
    };
}

/// Draws `fig` into `<dir>/<name>.png` and `<dir>/<name>.svg`.
fn save(dir: &Path, name: &str, size: (u32, u32), fig: &impl Figure) -> DrawResult<()> {
    let png = dir.join(format!("{name}.png"));
    {
        let root = bitmap::Bitmap(BitMapBackend::new(&png, size)).into_drawing_area();
        root.fill(&WHITE)?;
        fig.draw(&root)?;
        root.present()?;
    }
    let svg = dir.join(format!("{name}.svg"));
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        root.fill(&WHITE)?;
        fig.draw(&root)?;
        root.present()?;
    }
    Ok(())
}

figure!(Trajectories { d: &'a PlotData, title: &'a str } => |root, f| run_panels::trajectories(root, f.d, f.title));
figure!(TimeSeries { d: &'a PlotData, series: Vec<&'a data::Envelope>, title: &'a str, ylabel: &'a str }
    => |root, f| run_panels::time_series(root, f.d, &f.series, f.title, f.ylabel));
figure!(Bound { d: &'a PlotData, k1: f64, k2: f64 } => |root, f| run_panels::bound(root, f.d, f.k1, f.k2));
figure!(Single { e: &'a data::Envelope, title: &'a str, ylabel: &'a str }
    => |root, f| run_panels::single(root, f.e, f.title, f.ylabel));
figure!(Forces { d: &'a PlotData } => |root, f| run_panels::forces(root, f.d));
figure!(CurrentPanel { d: &'a PlotData } => |root, f| run_panels::current(root, f.d));
figure!(DepthPanel { d: &'a PlotData } => |root, f| auv_panels::depth(root, f.d));
figure!(Sections { d: &'a PlotData } => |root, f| auv_panels::sections(root, f.d));
figure!(Actuators { d: &'a PlotData } => |root, f| auv_panels::actuators(root, f.d));
figure!(AttitudePanel { d: &'a PlotData } => |root, f| auv_panels::attitude(root, f.d));
figure!(Separation { d: &'a PlotData } => |root, f| safety_panel::separation(root, f.d));
figure!(SweepLine { l: sweep_panels::Line<'a> } => |root, f| sweep_panels::line(root, &f.l));
figure!(SweepHeat { h: sweep_panels::Heat<'a> } => |root, f| sweep_panels::heat(root, &f.h));
figure!(ConvergencePanel { c: &'a tune_panel::Convergence<'a> }
    => |root, f| tune_panel::convergence(root, f.c));

const NO: std::marker::PhantomData<&()> = std::marker::PhantomData;

/// Writes every plot that applies to the scenario.
pub fn write_all(
    dir: &Path,
    sc: &Scenario,
    d: &PlotData,
    check: &Check,
    animate: bool,
) -> DrawResult<()> {
    register_font();
    if d.is_empty() {
        return Ok(());
    }
    let size = (1100, 800);
    let title = format!("{}: law {} trajectories", sc.name, sc.law.name());
    save(
        dir,
        "trajectories",
        (1100, 850),
        &Trajectories {
            d,
            title: &title,
            _life: NO,
        },
    )?;
    fn comp(src: &[[data::Envelope; 2]], c: usize) -> Vec<&data::Envelope> {
        src.iter().map(|e| &e[c]).collect()
    }
    let mut panels = vec![
        (
            "error_x",
            comp(&d.err, 0),
            "X position tracking error",
            "x - x0 - d_x (m)",
        ),
        (
            "error_y",
            comp(&d.err, 1),
            "Y position tracking error",
            "y - y0 - d_y (m)",
        ),
    ];
    if sc.law.order() == Order::Second {
        panels.push((
            "velocity_error_x",
            comp(&d.verr, 0),
            "X velocity tracking error",
            "vx - vx0 (m/s)",
        ));
        panels.push((
            "velocity_error_y",
            comp(&d.verr, 1),
            "Y velocity tracking error",
            "vy - vy0 (m/s)",
        ));
    }
    for (name, series, title, ylabel) in panels {
        let fig = TimeSeries {
            d,
            series,
            title,
            ylabel,
            _life: NO,
        };
        save(dir, name, size, &fig)?;
    }
    // Laws whose theorem gives `k1 e^{-k2 t}` (law B) get the bound panel.
    if let (Some(k1), Some(k2)) = (check.report.figure("k1"), check.report.figure("k2")) {
        save(
            dir,
            "bound",
            size,
            &Bound {
                d,
                k1,
                k2,
                _life: NO,
            },
        )?;
    }
    if let Some(p) = crate::neighbourhoods::of(sc.law.neighbourhood()).panel() {
        let e = match p.margin {
            Margin::LambdaMin => &d.lambda,
            Margin::Slack => &d.slack,
        };
        let (title, ylabel) = (p.title, p.ylabel);
        if !e.points().is_empty() {
            save(
                dir,
                "connectivity",
                size,
                &Single {
                    e,
                    title,
                    ylabel,
                    _life: NO,
                },
            )?;
        }
    }
    if !d.separation.points().is_empty() {
        save(dir, "separation", (1100, 700), &Separation { d, _life: NO })?;
    }
    if d.spatial {
        save(dir, "depth", (1100, 900), &DepthPanel { d, _life: NO })?;
        save(dir, "sections", (1100, 900), &Sections { d, _life: NO })?;
        if d.body.iter().any(|b| !b[0].points().is_empty()) {
            // Torpedoes (point masses have no actuators of their own).
            save(dir, "actuators", (1100, 950), &Actuators { d, _life: NO })?;
            save(
                dir,
                "attitude",
                (1100, 950),
                &AttitudePanel { d, _life: NO },
            )?;
        }
    } else if d.p == 3 {
        save(dir, "forces", (1100, 950), &Forces { d, _life: NO })?;
    }
    if d.moving_water || d.estimate.iter().any(|e| !e[0].points().is_empty()) {
        save(dir, "current", (1100, 800), &CurrentPanel { d, _life: NO })?;
    }
    if animate {
        run_panels::gif(&dir.join("formation.gif"), d)?;
    }
    Ok(())
}

/// A sweep's line plot (`<dir>/<name>.png`, `.svg`): a metric's mean and
/// standard deviation over seeds against the one axis.
pub fn sweep_line(dir: &Path, name: &str, l: Line<'_>) -> DrawResult<()> {
    register_font();
    save(dir, name, (1100, 750), &SweepLine { l, _life: NO })
}

/// A sweep's heat map (`<dir>/<name>.png`, `.svg`) over its two axes.
pub fn sweep_heat(dir: &Path, name: &str, h: Heat<'_>) -> DrawResult<()> {
    register_font();
    save(dir, name, (1100, 850), &SweepHeat { h, _life: NO })
}

/// `shoal tune`'s convergence plot (`convergence.png` and `.svg`).
pub fn tune_plot(dir: &Path, c: &tune_panel::Convergence<'_>) -> DrawResult<()> {
    register_font();
    save(
        dir,
        "convergence",
        (1100, 700),
        &ConvergencePanel { c, _life: NO },
    )
}
