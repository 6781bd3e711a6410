//! Paper-style figures with plotters: labelled axes with units, error bars,
//! legends. A figure is described as data ([`Figure`], [`Panel`],
//! [`Series`]) and rendered to PNG or SVG by the output's extension.
//!
//! Text is drawn with a TrueType font read at run time (pure-Rust ab_glyph,
//! no system font library): $GRANLOG_FONT if set, else DejaVu Sans or
//! Liberation Sans from the usual system locations.

use crate::error::{Error, Result};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// Okabe–Ito colours (distinguishable with colour-blindness).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(120, 120, 120),
];

#[derive(Debug, Clone)]
pub enum Series {
    /// Markers, optionally with vertical error bars (± yerr).
    Points { label: String, xy: Vec<(f64, f64)>, yerr: Option<Vec<f64>>, color: usize, filled: bool },
    Line { label: String, xy: Vec<(f64, f64)>, color: usize, dashed: bool },
    /// The region between a curve and the horizontal line y = baseline, shaded.
    Fill { label: String, xy: Vec<(f64, f64)>, baseline: f64, color: usize },
    /// Histogram bars: (left, right, height).
    Bars { label: String, bars: Vec<(f64, f64, f64)>, color: usize },
}

#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_log: bool,
    pub series: Vec<Series>,
    /// Fixed y range, else from the data.
    pub y_range: Option<(f64, f64)>,
    pub x_range: Option<(f64, f64)>,
}

#[derive(Debug, Clone)]
pub struct Figure {
    pub panels: Vec<Panel>,
    pub width: u32,
    pub height: u32,
}

impl Figure {
    pub fn single(panel: Panel) -> Figure {
        Figure { panels: vec![panel], width: 1000, height: 720 }
    }
}

const FONT_PATHS: [&str; 6] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation-sans/LiberationSans-Regular.ttf",
    "/Library/Fonts/Arial Unicode.ttf",
];

fn ensure_font() -> Result<()> {
    static FONT: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let mut tried: Vec<String> = Vec::new();
        let env = std::env::var("GRANLOG_FONT").ok();
        for p in env.iter().map(|s| s.as_str()).chain(FONT_PATHS) {
            tried.push(p.to_string());
            if let Ok(bytes) = std::fs::read(p) {
                // plotters keeps fonts for the process lifetime.
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return Ok(());
                }
            }
        }
        Err(format!(
            "no TrueType font for the figure text (tried {}); set GRANLOG_FONT=/path/to/font.ttf \
             or install a font package (Debian: fonts-dejavu-core)",
            tried.join(", ")
        ))
    })
    .clone()
    .map_err(Error::Analysis)
}

fn data_range(p: &Panel) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    let mut see = |x: f64, y: f64| {
        if x.is_finite() && y.is_finite() && (!p.x_log || x > 0.0) {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    };
    for s in &p.series {
        match s {
            Series::Points { xy, yerr, .. } => {
                for (i, &(x, y)) in xy.iter().enumerate() {
                    let e = yerr.as_ref().map_or(0.0, |e| if e[i].is_finite() { e[i] } else { 0.0 });
                    see(x, y - e);
                    see(x, y + e);
                }
            }
            Series::Line { xy, .. } => xy.iter().for_each(|&(x, y)| see(x, y)),
            Series::Fill { xy, baseline, .. } => xy.iter().for_each(|&(x, y)| {
                see(x, y);
                see(x, *baseline);
            }),
            Series::Bars { bars, .. } => bars.iter().for_each(|&(a, b, h)| {
                see(a, 0.0);
                see(b, h);
            }),
        }
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let pad = |a: f64, b: f64| {
        let d = if b > a { b - a } else { a.abs().max(1e-12) };
        (a - 0.05 * d, b + 0.05 * d)
    };
    let xr = p.x_range.unwrap_or_else(|| if p.x_log { (x0 / 1.1, x1 * 1.1) } else { pad(x0, x1) });
    let yr = p.y_range.unwrap_or_else(|| pad(y0, y1));
    (xr, yr)
}

/// Tick labels: plain decimals in a readable range, else scientific. Tick
/// positions are computed as lo + k·step, so the tick meant to be 0 often
/// lands a rounding error away (−5.55e-17 on a ±0.2 axis); anything within
/// 1e-9 of the axis span `span` of zero is printed as 0.
pub(crate) fn fmt_tick(x: f64, span: f64) -> String {
    let a = x.abs();
    if a == 0.0 || (span.is_finite() && a <= 1e-9 * span.abs()) {
        "0".into()
    } else if (1e-3..1e5).contains(&a) {
        let s = format!("{x:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        format!("{x:.2e}")
    }
}

/// A value for a legend, four significant digits.
pub(crate) fn fmt_value(x: f64) -> String {
    let a = x.abs();
    if (1e-2..1e4).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    } else {
        format!("{x:.3e}")
    }
}

type DrawResult = std::result::Result<(), String>;

fn draw_in<DB, XR, YR>(area: &DrawingArea<DB, Shift>, p: &Panel, xr: XR, yr: YR, spans: (f64, f64)) -> DrawResult
where
    DB: DrawingBackend,
    XR: AsRangedCoord<Value = f64>,
    YR: AsRangedCoord<Value = f64>,
    XR::CoordDescType: ValueFormatter<f64>,
    YR::CoordDescType: ValueFormatter<f64>,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("{e:?}");
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 24))
        .margin(14)
        .x_label_area_size(54)
        .y_label_area_size(86)
        .build_cartesian_2d(xr, yr)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 19))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .x_labels(10)
        .y_labels(8)
        .x_label_formatter(&|x| fmt_tick(*x, spans.0))
        .y_label_formatter(&|y| fmt_tick(*y, spans.1))
        .draw()
        .map_err(e)?;
    // Shaded regions and bars first, so that lines and points stay visible over them.
    let mut any_label = false;
    for s in &p.series {
        any_label |= draw_back(&mut chart, s).map_err(e)?;
    }
    for s in &p.series {
        any_label |= draw_front(&mut chart, s).map_err(e)?;
    }
    if any_label {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 16))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

type Chart<'a, DB, X, Y> = ChartContext<'a, DB, Cartesian2d<X, Y>>;
type SeriesResult<DB> = std::result::Result<bool, DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Draws a shaded region or histogram bars (and nothing else): whether it has a legend entry.
fn draw_back<DB, X, Y>(chart: &mut Chart<'_, DB, X, Y>, s: &Series) -> SeriesResult<DB>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    match s {
        Series::Fill { label, xy, baseline, color } => {
            let c = PALETTE[*color % PALETTE.len()];
            let a = chart.draw_series(AreaSeries::new(xy.iter().cloned(), *baseline, c.mix(0.25)).border_style(c.mix(0.0)))?;
            if !label.is_empty() {
                a.label(label.as_str()).legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], c.mix(0.25).filled()));
            }
            Ok(!label.is_empty())
        }
        Series::Bars { label, bars, color } => {
            let c = PALETTE[*color % PALETTE.len()];
            let a = chart.draw_series(bars.iter().map(|&(l, r, h)| Rectangle::new([(l, 0.0), (r, h)], c.mix(0.45).filled())))?;
            if !label.is_empty() {
                a.label(label.as_str()).legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], c.mix(0.45).filled()));
            }
            Ok(!label.is_empty())
        }
        _ => Ok(false),
    }
}

/// Draws a line or points with their error bars (and nothing else): whether it has a legend entry.
fn draw_front<DB, X, Y>(chart: &mut Chart<'_, DB, X, Y>, s: &Series) -> SeriesResult<DB>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    match s {
        Series::Line { label, xy, color, dashed } => {
            let c = PALETTE[*color % PALETTE.len()];
            let style = ShapeStyle { color: c.to_rgba(), filled: false, stroke_width: 2 };
            let pts: Vec<(f64, f64)> = xy.iter().cloned().filter(|(x, y)| x.is_finite() && y.is_finite()).collect();
            let a = if *dashed {
                chart.draw_series(DashedLineSeries::new(pts, 10, 6, style))?
            } else {
                chart.draw_series(LineSeries::new(pts, style))?
            };
            if !label.is_empty() {
                a.label(label.as_str()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
            Ok(!label.is_empty())
        }
        Series::Points { label, xy, yerr, color, filled } => {
            let c = PALETTE[*color % PALETTE.len()];
            let ok = |x: f64, y: f64| x.is_finite() && y.is_finite();
            if let Some(err) = yerr {
                chart.draw_series(
                    xy.iter()
                        .zip(err)
                        .filter(|((x, y), s)| ok(*x, *y) && s.is_finite())
                        .map(|(&(x, y), &s)| ErrorBar::new_vertical(x, y - s, y, y + s, c.stroke_width(1), 8)),
                )?;
            }
            let fill = *filled;
            let marker = move |at: (f64, f64)| if fill { Circle::new(at, 4, c.filled()) } else { Circle::new(at, 4, c.stroke_width(2)) };
            let a = chart.draw_series(xy.iter().filter(|(x, y)| ok(*x, *y)).map(|&at| marker(at)))?;
            if !label.is_empty() {
                a.label(label.as_str()).legend(move |(x, y)| {
                    if fill { Circle::new((x + 10, y), 4, c.filled()) } else { Circle::new((x + 10, y), 4, c.stroke_width(2)) }
                });
            }
            Ok(!label.is_empty())
        }
        _ => Ok(false),
    }
}

fn draw_all<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Figure) -> DrawResult {
    root.fill(&WHITE).map_err(|e| format!("{e:?}"))?;
    let areas = root.split_evenly((fig.panels.len().max(1), 1));
    for (area, p) in areas.iter().zip(&fig.panels) {
        let ((x0, x1), (y0, y1)) = data_range(p);
        if p.x_log {
            // Base-2 ticks label a range of under two decades better.
            let base = if x1 / x0 < 100.0 { 2.0 } else { 10.0 };
            draw_in(area, p, (x0..x1).log_scale().base(base), y0..y1, (x1 - x0, y1 - y0))?;
        } else {
            draw_in(area, p, x0..x1, y0..y1, (x1 - x0, y1 - y0))?;
        }
    }
    root.present().map_err(|e| format!("{e:?}"))
}

/// The figure formats `render` writes, by file extension.
pub const FORMATS: [&str; 2] = ["png", "svg"];

/// Refuses a figure path whose extension `render` cannot write.
pub fn check_format(path: &Path) -> Result<()> {
    let ext = path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some(e) if FORMATS.contains(&e) => Ok(()),
        Some(e) => Err(Error::Analysis(format!("{}: cannot draw a .{e} figure; a plot must end in .png or .svg", path.display()))),
        None => Err(Error::Analysis(format!("{}: a plot must end in .png or .svg", path.display()))),
    }
}

/// Renders `fig` to `path` (.png or .svg), refusing to overwrite without `force`.
pub fn render(fig: &Figure, path: &Path, force: bool) -> Result<()> {
    check_format(path)?;
    super::check_output(path, force)?;
    ensure_font()?;
    let ext = path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase());
    let size = (fig.width, fig.height * fig.panels.len().max(1) as u32);
    let res = match ext.as_deref() {
        Some("png") => draw_all(BitMapBackend::new(path, size).into_drawing_area(), fig),
        Some("svg") => draw_all(SVGBackend::new(path, size).into_drawing_area(), fig),
        _ => {
            return Err(Error::Analysis(format!("{}: plot output must end in .png or .svg", path.display())));
        }
    };
    res.map_err(|m| Error::Analysis(format!("{}: drawing the figure failed: {m}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::fmt_tick;

    #[test]
    fn ticks_a_rounding_error_from_zero_print_as_zero() {
        assert_eq!(fmt_tick(-5.551115123125783e-17, 0.4), "0");
        assert_eq!(fmt_tick(3e-12, 2.0), "0");
        assert_eq!(fmt_tick(0.0, 1.0), "0");
        // Genuinely small values on a small axis keep their value.
        assert_eq!(fmt_tick(2e-6, 1e-5), "2.00e-6");
        assert_eq!(fmt_tick(-0.05, 0.4), "-0.05");
        assert_eq!(fmt_tick(0.1, 0.4), "0.1");
        assert_eq!(fmt_tick(1.5e-9, 1.0), "1.50e-9");
        assert_eq!(fmt_tick(2.5e6, 1e7), "2.50e6");
    }
}
