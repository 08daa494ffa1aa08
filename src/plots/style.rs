//! Layout and styling every plot shares: colours, axis ranges and tick
//! labels, equal-aspect plan views, legends and colour bars drawn in a
//! panel beside the data (never on it).

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

/// Margin around every chart (px).
pub const MARGIN: u32 = 12;
/// Height of the x-axis label area (px).
pub const X_LABELS: u32 = 45;
/// Width of the y-axis label area (px).
pub const Y_LABELS: u32 = 80;
/// Width of the side panel holding a legend or a colour bar (px).
pub const SIDE: u32 = 150;
/// Most entries a legend lists (more series are drawn without one).
pub const LEGEND_MAX: usize = 10;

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

/// Series `i`'s colour.
pub fn color(i: usize) -> RGBColor {
    COLORS[i % COLORS.len()]
}

/// A log axis's tick label: 1, 2 and 5 times a power of ten only (the
/// nine ticks of a decade would crowd near its top), others blank.
pub fn log_tick(v: f64) -> String {
    let mantissa = v / 10f64.powf(v.log10().floor());
    if [1.0, 2.0, 5.0, 10.0]
        .iter()
        .any(|m| (mantissa - m).abs() < 1e-6)
    {
        sig(v, 3)
    } else {
        String::new()
    }
}

/// The range of the finite values, padded by 5 %; a flat series gets a
/// range of ±1 (or ±10 % of its value) around it, so that its ticks differ.
pub fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let scale = lo.abs().max(hi.abs());
    if hi - lo <= 1e-9 * scale.max(1e-300) {
        let half = if scale > 0.0 { 0.1 * scale } else { 1.0 };
        return (lo - half, hi + half);
    }
    let pad = (hi - lo) * 0.05;
    (lo - pad, hi + pad)
}

/// A tick label on an axis spanning `span`: as many decimals as the
/// tick spacing (about `span / 10`) needs, scientific notation for very
/// large or small magnitudes, and never `-0`.
pub fn tick_label(v: f64, span: f64) -> String {
    let step = (span / 10.0).abs();
    if step == 0.0 || !step.is_finite() || !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().max(step);
    let s = if !(1e-3..1e6).contains(&mag) {
        format!("{v:.1e}")
    } else {
        let decimals = (-step.log10().floor()).max(0.0) as usize;
        format!("{v:.decimals$}")
    };
    let zero = s
        .trim_start_matches('-')
        .chars()
        .all(|c| matches!(c, '0' | '.'));
    if zero {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// `v` to `digits` significant figures (scientific notation beyond
/// 10⁶ or below 10⁻³).
pub fn sig(v: f64, digits: usize) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor();
    if !(-3.0..6.0).contains(&mag) {
        return format!("{v:.prec$e}", prec = digits.saturating_sub(1));
    }
    let decimals = (digits as f64 - 1.0 - mag).max(0.0) as usize;
    format!("{v:.decimals$}")
}

/// The plotting area (px) of a chart built by [`chart_builder`] on an
/// area of `dim` pixels.
pub fn plot_pixels(dim: (u32, u32)) -> (f64, f64) {
    (
        dim.0.saturating_sub(2 * MARGIN + Y_LABELS).max(1) as f64,
        dim.1.saturating_sub(2 * MARGIN + X_LABELS).max(1) as f64,
    )
}

/// Ranges widened about their centres so that one metre takes as many
/// pixels in x as in y on a plotting area of `px` pixels.
pub fn equal_aspect(
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    px: (f64, f64),
) -> ((f64, f64), (f64, f64)) {
    let (sx, sy) = ((x1 - x0) / px.0, (y1 - y0) / px.1);
    let s = sx.max(sy);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (hx, hy) = (0.5 * s * px.0, 0.5 * s * px.1);
    ((cx - hx, cx + hx), (cy - hy, cy + hy))
}

/// The chart builder every panel uses (margins and label areas as
/// [`plot_pixels`] assumes).
pub fn chart_builder<'a, 'b, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
) -> ChartBuilder<'a, 'b, DB> {
    let mut b = ChartBuilder::on(area);
    b.margin(MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS);
    b
}

/// `root` with `title` on top, split into the chart's area and a side
/// panel of [`SIDE`] px on the right.
pub fn with_side<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<(DrawingArea<DB, Shift>, DrawingArea<DB, Shift>), DrawingAreaErrorKind<DB::ErrorType>> {
    let body = root.titled(title, ("sans-serif", 22))?;
    let w = body.dim_in_pixel().0;
    Ok(body.split_horizontally(w.saturating_sub(SIDE)))
}

/// How a legend entry is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mark {
    /// A solid line.
    Line,
    /// A dashed line.
    Dashed,
    /// A filled circle.
    Dot,
    /// An open circle.
    Ring,
}

/// The followers' legend entries: `AUV 1` … by colour, or their count
/// when there are more than [`LEGEND_MAX`].
pub fn fleet_entries(n: usize) -> Vec<Entry> {
    if n <= LEGEND_MAX {
        (0..n)
            .map(|i| Entry::new(format!("AUV {}", i + 1), color(i), Mark::Line))
            .collect()
    } else {
        vec![Entry::new(format!("{n} followers"), color(0), Mark::Line)]
    }
}

/// One legend entry.
#[derive(Debug, Clone)]
pub struct Entry {
    /// Text.
    pub label: String,
    /// Colour.
    pub color: RGBColor,
    /// Symbol.
    pub mark: Mark,
}

impl Entry {
    /// An entry.
    pub fn new(label: impl Into<String>, color: RGBColor, mark: Mark) -> Self {
        Self {
            label: label.into(),
            color,
            mark,
        }
    }
}

/// Draws `entries` as a legend in the side panel `area`, top down.
pub fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let font = ("sans-serif", 14).into_font();
    for (k, e) in entries.iter().enumerate() {
        let y = MARGIN as i32 + 10 + 22 * k as i32;
        let (x0, x1) = (8, 34);
        match e.mark {
            Mark::Line => area.draw(&PathElement::new(
                vec![(x0, y), (x1, y)],
                e.color.stroke_width(2),
            ))?,
            Mark::Dashed => {
                area.draw(&PathElement::new(
                    vec![(x0, y), (x0 + 10, y)],
                    e.color.stroke_width(2),
                ))?;
                area.draw(&PathElement::new(
                    vec![(x0 + 16, y), (x1, y)],
                    e.color.stroke_width(2),
                ))?;
            }
            Mark::Dot => area.draw(&Circle::new((21, y), 5, e.color.filled()))?,
            Mark::Ring => area.draw(&Circle::new((21, y), 5, e.color.stroke_width(1)))?,
        }
        area.draw(&Text::new(e.label.clone(), (x1 + 8, y - 7), font.clone()))?;
    }
    Ok(())
}

/// A colour scale: values mapped linearly (or by `log10`) onto viridis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourScale {
    /// Smallest value (transformed).
    pub lo: f64,
    /// Largest value (transformed).
    pub hi: f64,
    /// Whether values are mapped by `log10`.
    pub log: bool,
}

impl ColourScale {
    /// The scale spanning the finite (and, for `log`, positive) `values`.
    pub fn spanning(values: impl Iterator<Item = f64>, log: bool) -> Self {
        let tr: Vec<f64> = values
            .filter(|v| v.is_finite() && (!log || *v > 0.0))
            .map(|v| if log { v.log10() } else { v })
            .collect();
        let lo = tr.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = tr.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = match (lo.is_finite(), hi > lo) {
            (false, _) => (0.0, 1.0),
            (true, false) => (lo - 0.5, hi + 0.5),
            (true, true) => (lo, hi),
        };
        Self { lo, hi, log }
    }

    /// Where `v` sits on the scale, in `[0, 1]` (`None` off a log scale).
    pub fn position(&self, v: f64) -> Option<f64> {
        let x = if self.log {
            (v > 0.0).then(|| v.log10())?
        } else {
            v
        };
        x.is_finite()
            .then(|| ((x - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0))
    }

    /// The colour of `v`; grey where it has none (missing, non-finite, or
    /// not positive on a log scale).
    pub fn colour(&self, v: Option<f64>) -> RGBColor {
        match v.and_then(|v| self.position(v)) {
            Some(t) => ViridisRGB::get_color(t),
            None => RGBColor(220, 220, 220),
        }
    }

    /// Tick values (in data units) and their positions, about five.
    pub fn ticks(&self) -> Vec<(f64, f64)> {
        (0..=4)
            .map(|k| {
                let x = self.lo + (self.hi - self.lo) * k as f64 / 4.0;
                let v = if self.log { 10f64.powf(x) } else { x };
                (v, k as f64 / 4.0)
            })
            .collect()
    }
}

/// Draws `scale` as a vertical colour bar with ticks and `label` in the
/// side panel `area`.
pub fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scale: &ColourScale,
    label: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (_, h) = area.dim_in_pixel();
    let (top, bottom) = (MARGIN as i32 + 30, h as i32 - (MARGIN + X_LABELS) as i32);
    let (x0, x1) = (12, 36);
    let rows = (bottom - top).max(1);
    for k in 0..rows {
        let t = 1.0 - k as f64 / rows as f64;
        area.draw(&Rectangle::new(
            [(x0, top + k), (x1, top + k + 1)],
            ViridisRGB::get_color(t).filled(),
        ))?;
    }
    area.draw(&Rectangle::new(
        [(x0, top), (x1, bottom)],
        BLACK.stroke_width(1),
    ))?;
    let font = ("sans-serif", 13).into_font();
    let span = if scale.log { 0.0 } else { scale.hi - scale.lo };
    for (v, t) in scale.ticks() {
        let y = bottom - (t * rows as f64).round() as i32;
        area.draw(&PathElement::new(
            vec![(x1, y), (x1 + 5, y)],
            BLACK.stroke_width(1),
        ))?;
        let text = if scale.log {
            sig(v, 3)
        } else {
            tick_label(v, span)
        };
        area.draw(&Text::new(text, (x1 + 8, y - 7), font.clone()))?;
    }
    area.draw(&Text::new(label.to_string(), (x0, MARGIN as i32), font))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_and_flat_ranges_get_distinct_ticks() {
        // The sway force of a vessel: ±1e-3 N. Every tick used to read 0.0.
        let (lo, hi) = range([-1e-3, 1e-3].into_iter());
        let span = hi - lo;
        let labels: Vec<String> = (0..=4)
            .map(|k| tick_label(lo + span * k as f64 / 4.0, span))
            .collect();
        let mut unique = labels.clone();
        unique.dedup();
        assert_eq!(unique.len(), 5, "{labels:?}");
        // Identically zero: a ±1 axis, ticks -1.0 … 1.0, no "-0".
        assert_eq!(range([0.0, 0.0].into_iter()), (-1.0, 1.0));
        assert_eq!(tick_label(-0.0, 2.0), "0.0");
        assert_eq!(tick_label(-1e-17, 2.0), "0.0");
        assert_eq!(tick_label(150.0, 300.0), "150");
        assert_eq!(tick_label(2.5e7, 1e8), "2.5e7");
        assert_eq!(sig(9488.238, 4), "9488");
        assert_eq!(sig(11.1174, 4), "11.12");
        assert_eq!(sig(0.012345, 3), "0.0123");
        assert_eq!(sig(1.5e-5, 3), "1.50e-5");
    }

    #[test]
    fn equal_aspect_gives_one_scale_in_x_and_y() {
        let px = (800.0, 500.0);
        let ((x0, x1), (y0, y1)) = equal_aspect((0.0, 400.0), (-100.0, 300.0), px);
        let (sx, sy) = ((x1 - x0) / px.0, (y1 - y0) / px.1);
        assert!((sx - sy).abs() < 1e-12 * sx);
        // Both data ranges still fit, centred.
        assert!(x0 <= 0.0 && x1 >= 400.0 && y0 <= -100.0 && y1 >= 300.0);
        assert!(((x0 + x1) / 2.0 - 200.0).abs() < 1e-9);
    }

    #[test]
    fn the_chart_uses_the_pixels_equal_aspect_assumes() {
        // Build a real chart and measure its plotting area.
        super::super::register_font();
        let mut buf = vec![0u8; 1000 * 800 * 3];
        let root = BitMapBackend::with_buffer(&mut buf, (1000, 800)).into_drawing_area();
        let (main, _) = with_side(&root, "t").unwrap();
        let px = plot_pixels(main.dim_in_pixel());
        let (xr, yr) = equal_aspect((0.0, 100.0), (0.0, 30.0), px);
        let chart = chart_builder(&main)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .unwrap();
        let (xs, ys) = chart.plotting_area().get_pixel_range();
        let (w, h) = ((xs.end - xs.start) as f64, (ys.end - ys.start) as f64);
        let (sx, sy) = ((xr.1 - xr.0) / w, (yr.1 - yr.0) / h);
        assert!((sx / sy - 1.0).abs() < 0.01, "{sx} m/px in x, {sy} in y");
    }

    #[test]
    fn a_colour_bar_is_drawn_with_the_scale_colours() {
        super::super::register_font();
        let mut buf = vec![255u8; 300 * 400 * 3];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (300, 400)).into_drawing_area();
            let scale = ColourScale::spanning([1e-3, 1.0, 10.0].into_iter(), true);
            assert_eq!((scale.lo, scale.hi), (-3.0, 1.0));
            colour_bar(&root, &scale, "m").unwrap();
            root.present().unwrap();
        }
        // Near the top of the bar: the top colour of viridis (yellow);
        // near the bottom: its first (dark purple).
        let px = |x: usize, y: usize| &buf[(y * 300 + x) * 3..(y * 300 + x) * 3 + 3];
        let top = ViridisRGB::get_color(1.0);
        let bottom = ViridisRGB::get_color(0.0);
        let near = |p: &[u8], c: RGBColor| {
            (p[0] as i32 - c.0 as i32).abs() < 20
                && (p[1] as i32 - c.1 as i32).abs() < 20
                && (p[2] as i32 - c.2 as i32).abs() < 20
        };
        assert!(near(px(24, 45), top), "{:?}", px(24, 45));
        assert!(near(px(24, 340), bottom), "{:?}", px(24, 340));
        assert_eq!(scale_of_missing(), RGBColor(220, 220, 220));
    }

    fn scale_of_missing() -> RGBColor {
        ColourScale::spanning([1.0].into_iter(), true).colour(Some(-1.0))
    }
}
