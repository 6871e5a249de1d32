//! Benchmark charts: line charts (with shaded bands, faint per-run lines, markers and an
//! optional logarithmic y axis) and grouped bar charts (with error bars and missing values),
//! written as SVG documents and PNG images.
//!
//! Charts are drawn through the same back-end independent display list as the task
//! pictures, so the SVG and the PNG show the same figure; the PNG uses the built-in 5×7
//! bitmap font (upper case only), the SVG a monospace font of the same metrics.
//!
//! Axis ticks step by 1, 2 or 5 times a power of ten (decades on a logarithmic axis),
//! gridlines are light grey, the legend sits in a corner inside the plot where it covers no
//! data and in a column to the right otherwise. Non-finite points (and non-positive ones on
//! a logarithmic axis) are skipped and break the line; a chart without data shows its axes
//! and "no data".
//!
//! ```
//! use corral_viz::chart::{BarChart, BarSeries, Chart, LineChart, Series};
//! let line = Chart::Line(LineChart {
//!     title: "Solved over time".into(),
//!     x_label: "time (s)".into(),
//!     y_label: "success rate".into(),
//!     series: vec![
//!         Series::new("rrt", vec![(0.0, 0.1), (1.0, 0.5), (2.0, 0.8)])
//!             .with_band(vec![(0.0, 0.0, 0.2), (1.0, 0.4, 0.6), (2.0, 0.7, 0.9)]),
//!         Series::new("greedy", vec![(0.0, 0.2), (1.0, 0.3), (2.0, 0.35)]).with_markers(),
//!     ],
//!     y_range: Some((0.0, 1.0)),
//!     ..Default::default()
//! });
//! let svg = line.svg(800, 500);
//! assert!(svg.contains("Solved over time") && svg.contains("greedy"));
//! let png = line.png(800, 500).unwrap();
//! assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
//!
//! let bars = Chart::Bar(BarChart {
//!     title: "Success".into(),
//!     y_label: "rate".into(),
//!     categories: vec!["sort-4".into(), "sort-24".into()],
//!     series: vec![BarSeries::new("rrt", vec![Some((0.9, 0.05)), None])],
//!     ..Default::default()
//! });
//! assert_eq!(bars.svg(800, 500).matches("<rect class=\"bar\"").count(), 1);
//! ```

use crate::scene::{colors, fit_text, Anchor, Geom, Item, Rgba, Style};
use crate::{font, raster, svg, VizError};
use std::path::Path;

/// The colours given to series without an explicit colour, by series index (cycled):
/// the first eight of matplotlib's "tab10" without its grey.
pub const PALETTE: [&str; 8] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];

/// Smallest accepted chart size `(width, height)` in pixels; smaller requests are enlarged.
pub const MIN_SIZE: (u32, u32) = (160, 120);
/// Largest accepted chart side in pixels; larger requests are reduced.
pub const MAX_SIDE: u32 = 4096;

/// One line of a [`LineChart`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend label (an empty label is left out of the legend).
    pub label: String,
    /// Colour as `#rrggbb`; `None` takes [`PALETTE`] by the series' index.
    pub color: Option<String>,
    /// Points `(x, y)`, joined in the given order. Non-finite points are skipped and break
    /// the line; an isolated point (and a series of one point) is drawn as a marker.
    pub points: Vec<(f64, f64)>,
    /// Shaded area `(x, lo, hi)` drawn behind the line (e.g. a confidence band); empty: none.
    pub band: Vec<(f64, f64, f64)>,
    /// Drawn thin at about 20 % opacity (e.g. individual runs) and left out of the legend.
    pub faint: bool,
    /// Draw a marker at every point.
    pub markers: bool,
}

impl Series {
    /// A plain line series with palette colour, no band and no markers.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            label: label.into(),
            points,
            ..Default::default()
        }
    }

    /// The same series with an explicit `#rrggbb` colour.
    pub fn with_color(mut self, color: impl Into<String>) -> Series {
        self.color = Some(color.into());
        self
    }

    /// The same series with a shaded band `(x, lo, hi)`.
    pub fn with_band(mut self, band: Vec<(f64, f64, f64)>) -> Series {
        self.band = band;
        self
    }

    /// The same series drawn faint (thin, translucent, not in the legend).
    pub fn as_faint(mut self) -> Series {
        self.faint = true;
        self
    }

    /// The same series with a marker at every point.
    pub fn with_markers(mut self) -> Series {
        self.markers = true;
        self
    }
}

/// A chart of lines over a numeric x axis.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LineChart {
    /// Title above the plot (empty: none).
    pub title: String,
    /// Label below the x axis (empty: none).
    pub x_label: String,
    /// Label left of the y axis, drawn rotated (empty: none).
    pub y_label: String,
    /// The lines, drawn bands first, then faint lines, then the others in order.
    pub series: Vec<Series>,
    /// Fixed x range `(min, max)`; `None` fits the data. Data outside is clipped.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range `(min, max)`; `None` fits the data with a 5 % margin.
    pub y_range: Option<(f64, f64)>,
    /// Logarithmic y axis (ticks at decades); values `<= 0` are skipped.
    pub log_y: bool,
}

/// One series of a [`BarChart`]: one bar per category.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BarSeries {
    /// Legend label (an empty label is left out of the legend).
    pub label: String,
    /// Colour as `#rrggbb`; `None` takes [`PALETTE`] by the series' index.
    pub color: Option<String>,
    /// Per category (aligned with [`BarChart::categories`]): `(value, error-bar half
    /// height)` with `0` for no error bar, or `None` for a missing bar, drawn as a short
    /// mark with "n/a". Missing trailing entries and non-finite values count as `None`.
    pub values: Vec<Option<(f64, f64)>>,
}

impl BarSeries {
    /// A bar series with palette colour.
    pub fn new(label: impl Into<String>, values: Vec<Option<(f64, f64)>>) -> BarSeries {
        BarSeries {
            label: label.into(),
            color: None,
            values,
        }
    }

    /// The same series with an explicit `#rrggbb` colour.
    pub fn with_color(mut self, color: impl Into<String>) -> BarSeries {
        self.color = Some(color.into());
        self
    }
}

/// A grouped bar chart: one group per category, one bar per series in each group.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BarChart {
    /// Title above the plot (empty: none).
    pub title: String,
    /// Label left of the y axis, drawn rotated (empty: none).
    pub y_label: String,
    /// The groups along the x axis (e.g. task names). Long names wrap onto two lines and
    /// are shortened with "..." when they still do not fit.
    pub categories: Vec<String>,
    /// The series, side by side in each group.
    pub series: Vec<BarSeries>,
    /// Fixed y range `(min, max)`; `None` spans zero and the data (error bars included).
    pub y_range: Option<(f64, f64)>,
}

/// A chart of either kind.
#[derive(Debug, Clone, PartialEq)]
pub enum Chart {
    /// A line chart.
    Line(LineChart),
    /// A grouped bar chart.
    Bar(BarChart),
}

impl From<LineChart> for Chart {
    fn from(c: LineChart) -> Chart {
        Chart::Line(c)
    }
}

impl From<BarChart> for Chart {
    fn from(c: BarChart) -> Chart {
        Chart::Bar(c)
    }
}

/// The size a chart is drawn at for a requested size: each side clamped to
/// [`MIN_SIZE`]..=[`MAX_SIDE`].
pub fn clamp_size(width: u32, height: u32) -> (u32, u32) {
    (
        width.clamp(MIN_SIZE.0, MAX_SIDE),
        height.clamp(MIN_SIZE.1, MAX_SIDE),
    )
}

impl Chart {
    /// A standalone SVG document of the chart, `width` × `height` pixels (see
    /// [`clamp_size`]). Bars are `<rect class="bar">` elements.
    pub fn svg(&self, width: u32, height: u32) -> String {
        let (w, h) = clamp_size(width, height);
        svg::render_sized(&self.items(w, h), w, h)
    }

    /// The chart drawn into a new opaque pixmap (the picture of [`Chart::svg`]).
    pub fn pixmap(&self, width: u32, height: u32) -> tiny_skia::Pixmap {
        let (w, h) = clamp_size(width, height);
        raster::render_sized(&self.items(w, h), w, h)
    }

    /// The chart as encoded PNG bytes (the picture of [`Chart::svg`]).
    pub fn png(&self, width: u32, height: u32) -> Result<Vec<u8>, VizError> {
        let pm = self.pixmap(width, height);
        crate::raster::encode_rgb_png(&pm).map_err(|e| VizError::PngEncode {
            message: e.to_string(),
        })
    }

    /// Writes `<dir>/<stem>.svg` and `<dir>/<stem>.png`, creating `dir` if needed.
    pub fn write_files(
        &self,
        dir: &Path,
        stem: &str,
        width: u32,
        height: u32,
    ) -> Result<(), VizError> {
        std::fs::create_dir_all(dir).map_err(|source| VizError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let svg_path = dir.join(format!("{stem}.svg"));
        std::fs::write(&svg_path, self.svg(width, height)).map_err(|source| VizError::Io {
            path: svg_path.clone(),
            source,
        })?;
        let png_path = dir.join(format!("{stem}.png"));
        let bytes = self.png(width, height).map_err(|e| VizError::Png {
            path: png_path.clone(),
            message: e.to_string(),
        })?;
        std::fs::write(&png_path, bytes).map_err(|source| VizError::Io {
            path: png_path.clone(),
            source,
        })
    }

    /// The display list at an already clamped size.
    fn items(&self, w: u32, h: u32) -> Vec<Item> {
        let m = Metrics::new(w, h);
        match self {
            Chart::Line(c) => line_items(c, &m),
            Chart::Bar(c) => bar_items(c, &m),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Colours and sizes

mod ink {
    use crate::scene::Rgba;
    pub const GRID: Rgba = Rgba::rgb(0xe3, 0xe3, 0xe3);
    pub const GRID_MINOR: Rgba = Rgba::rgb(0xf2, 0xf2, 0xf2);
    pub const AXIS: Rgba = Rgba::rgb(0x33, 0x33, 0x33);
    pub const TICK_TEXT: Rgba = Rgba::rgb(0x33, 0x33, 0x33);
    pub const MUTED: Rgba = Rgba::rgb(0x88, 0x88, 0x88);
    pub const ERROR_BAR: Rgba = Rgba::rgb(0x22, 0x22, 0x22);
    pub const LEGEND_EDGE: Rgba = Rgba::rgb(0xc8, 0xc8, 0xc8);
    /// Opacity of bands and of faint lines.
    pub const BAND_ALPHA: f32 = 0.2;
    pub const FAINT_ALPHA: f32 = 0.35;
}

fn series_color(color: &Option<String>, index: usize) -> Rgba {
    match color {
        Some(c) => Rgba::parse(c),
        None => Rgba::parse(PALETTE[index % PALETTE.len()]),
    }
}

/// Sizes of one chart, proportional to the picture (800 × 500 px is scale 1).
#[derive(Debug, Clone)]
struct Metrics {
    w: f64,
    h: f64,
    /// Scale relative to 800 × 500.
    s: f64,
    /// Bitmap-font scale of tick labels, axis labels and the legend.
    k: u32,
    /// Bitmap-font scale of the title.
    kt: u32,
    /// Outer padding (px).
    pad: f64,
    /// Tick mark length (px).
    tick: f64,
    /// Width of the frame, ticks and gridlines (whole px).
    axis_w: f64,
}

impl Metrics {
    fn new(w: u32, h: u32) -> Metrics {
        let s = (w as f64 / 800.0).min(h as f64 / 500.0).max(0.2);
        Metrics {
            w: w as f64,
            h: h as f64,
            s,
            k: (s.round() as u32).max(1),
            kt: ((2.0 * s).round() as u32).max(1),
            pad: (12.0 * s).max(4.0).round(),
            tick: (4.0 * s).max(2.0).round(),
            axis_w: s.round().max(1.0),
        }
    }
    /// Glyph height of text at scale `k`.
    fn th(&self, k: u32) -> f64 {
        (font::GLYPH_H * k) as f64
    }
}

fn text_w(text: &str, k: u32) -> f64 {
    font::text_width(text, k) as f64
}

/// Characters of scale-`k` text that fit into `px` pixels.
fn chars_in(px: f64, k: u32) -> usize {
    let adv = (font::ADVANCE * k) as f64;
    ((px + (font::ADVANCE - font::GLYPH_W) as f64 * k as f64) / adv)
        .floor()
        .max(0.0) as usize
}

/// Pixel centre for a crisp line of width `w` at about `v`.
fn snap(v: f64, w: f64) -> f64 {
    if (w.round() as i64) % 2 == 1 {
        v.floor() + 0.5
    } else {
        v.round()
    }
}

fn text(x: f64, y: f64, k: u32, color: Rgba, anchor: Anchor, bold: bool, t: String) -> Item {
    Item::Text {
        x,
        y,
        k,
        color,
        anchor,
        bold,
        text: t,
    }
}

fn line(a: (f64, f64), b: (f64, f64)) -> Geom {
    Geom::Poly {
        pts: vec![a, b],
        closed: false,
    }
}

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Geom {
    Geom::Rect {
        x: x0.min(x1),
        y: y0.min(y1),
        w: (x1 - x0).abs(),
        h: (y1 - y0).abs(),
    }
}

// ---------------------------------------------------------------------------------------
// Axes and ticks

/// A value range mapped onto a pixel span.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
}

impl Axis {
    /// Position of `v` as a fraction of the axis (0 at `lo`, 1 at `hi`).
    fn frac(&self, v: f64) -> f64 {
        if self.log {
            (v.log10() - self.lo.log10()) / (self.hi.log10() - self.lo.log10())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }
    fn contains(&self, v: f64) -> bool {
        let eps = 1e-9;
        let t = self.frac(v);
        t.is_finite() && (-eps..=1.0 + eps).contains(&t)
    }
}

/// Ticks of one axis: labelled major ticks and unlabelled minor ones.
#[derive(Debug, Clone, Default)]
struct Ticks {
    major: Vec<(f64, String)>,
    minor: Vec<f64>,
}

/// The smallest 1-2-5 step that is at least `raw`.
fn nice_step(raw: f64) -> f64 {
    if !raw.is_finite() || raw <= 0.0 {
        return 1.0;
    }
    let base = 10f64.powf(raw.log10().floor());
    for m in [1.0, 2.0, 5.0, 10.0] {
        if m * base >= raw * (1.0 - 1e-9) {
            return m * base;
        }
    }
    10.0 * base
}

/// Whether a tick value is best written in `2.5e6` notation.
fn needs_sci(v: f64) -> bool {
    let a = v.abs();
    a >= 1e6 || (a > 0.0 && a < 1e-4)
}

/// Formats a tick value whose neighbours are `step` apart: fixed-point with the step's
/// decimals, or `2.5e6` style for very large and very small magnitudes.
fn format_tick(v: f64, step: f64) -> String {
    let tiny = step.is_finite() && v.abs() < step.abs() * 1e-5;
    format_with(v, step, !tiny && needs_sci(v))
}

/// [`format_tick`] with the notation chosen by the caller (one notation per axis).
fn format_with(v: f64, step: f64, sci: bool) -> String {
    if !v.is_finite() {
        return "0".to_string();
    }
    let a = v.abs();
    let step = if step.is_finite() && step > 0.0 {
        step
    } else if a > 0.0 {
        a
    } else {
        1.0
    };
    let (v, a) = if a < step * 1e-5 { (0.0, 0.0) } else { (v, a) };
    if sci {
        if a == 0.0 {
            return "0".to_string();
        }
        let digits = (a.log10().floor() - step.log10().floor()).clamp(0.0, 6.0) as usize;
        let s = format!("{v:.digits$e}");
        let (mant, exp) = s.split_once('e').unwrap_or((&s, "0"));
        let mant = if mant.contains('.') {
            mant.trim_end_matches('0').trim_end_matches('.')
        } else {
            mant
        };
        return format!("{mant}e{exp}");
    }
    let decimals = (-step.log10() - 1e-9).ceil().clamp(0.0, 12.0) as usize;
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

/// Linear ticks at multiples of a 1-2-5 step, about `max_n` of them at most.
fn linear_ticks(axis: &Axis, max_n: usize) -> Ticks {
    let span = axis.hi - axis.lo;
    let step = nice_step(span / max_n.max(1) as f64);
    let i0 = (axis.lo / step - 1e-9).ceil();
    let i1 = (axis.hi / step + 1e-9).floor();
    let mut values = Vec::new();
    if i0.is_finite() && i1.is_finite() && i1 - i0 < 1000.0 {
        for n in 0..=(i1 - i0).max(0.0) as u32 {
            let v = (i0 + n as f64) * step;
            if values.last() != Some(&v) {
                values.push(if v.abs() < step * 1e-9 { 0.0 } else { v });
            }
        }
    }
    let sci = values.iter().any(|v| needs_sci(*v));
    Ticks {
        major: values
            .into_iter()
            .map(|v| (v, format_with(v, step, sci)))
            .collect(),
        minor: Vec::new(),
    }
}

/// Logarithmic ticks: decades (every few decades when there are many), with 2…9 × 10^e
/// as minor ticks; 1-2-5 labels when the axis spans less than two decades.
fn log_ticks(axis: &Axis, max_n: usize) -> Ticks {
    let (l0, l1) = (axis.lo.log10(), axis.hi.log10());
    if !(l0.is_finite() && l1.is_finite() && l1 > l0) {
        return Ticks::default();
    }
    let e0 = (l0 - 1e-9).floor().clamp(-400.0, 400.0) as i32;
    let e1 = (l1 + 1e-9).ceil().clamp(-400.0, 400.0) as i32;
    let mut decades: Vec<i32> = (e0..=e1)
        .filter(|&e| axis.contains(10f64.powi(e)))
        .collect();
    if decades.len() >= 2 {
        let every = decades.len().div_ceil(max_n.max(2)).max(1);
        let every = [1usize, 2, 3, 5, 10, 20, 50, 100]
            .into_iter()
            .find(|&d| d >= every)
            .unwrap_or(every);
        if every > 1 {
            decades.retain(|e| e.rem_euclid(every as i32) == 0);
            if decades.len() < 2 {
                return linear_ticks(axis, max_n);
            }
        }
        // One notation for all decades: plain while all are short, 1eN otherwise.
        let sci = decades.iter().any(|&e| !(-3..=4).contains(&e));
        let major: Vec<(f64, String)> = decades
            .iter()
            .map(|&e| {
                let v = 10f64.powi(e);
                (
                    v,
                    if sci {
                        format!("1e{e}")
                    } else {
                        format_tick(v, v)
                    },
                )
            })
            .collect();
        let mut minor = Vec::new();
        if every == 1 && e1 - e0 <= 12 {
            for e in e0..=e1 {
                for m in 2..=9 {
                    let v = m as f64 * 10f64.powi(e);
                    if axis.contains(v) {
                        minor.push(v);
                    }
                }
            }
        } else if every > 1 && e1 - e0 <= 60 {
            minor.extend(
                (e0..=e1)
                    .map(|e| 10f64.powi(e))
                    .filter(|v| axis.contains(*v) && !major.iter().any(|(m, _)| m == v)),
            );
        }
        return Ticks { major, minor };
    }
    for mantissas in [
        &[1.0, 2.0, 5.0][..],
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0],
    ] {
        let mut major = Vec::new();
        for e in e0..=e1 {
            let base = 10f64.powi(e);
            for &m in mantissas {
                let v = m * base;
                if axis.contains(v) {
                    major.push((v, format_tick(v, base)));
                }
            }
        }
        if major.len() >= 2 && major.len() <= max_n.max(2) + 1 {
            return Ticks {
                major,
                minor: Vec::new(),
            };
        }
    }
    linear_ticks(axis, max_n)
}

fn ticks(axis: &Axis, max_n: usize) -> Ticks {
    if axis.log {
        log_ticks(axis, max_n)
    } else {
        linear_ticks(axis, max_n)
    }
}

/// A usable override range, or `None` when it is not finite (or not positive on a log axis).
fn override_range(r: Option<(f64, f64)>, log: bool) -> Option<(f64, f64)> {
    let (a, b) = r?;
    if !a.is_finite() || !b.is_finite() || (log && (a <= 0.0 || b <= 0.0)) {
        return None;
    }
    Some((a.min(b), a.max(b)))
}

/// Turns a data range into an axis: a degenerate range is widened, `margin` (a fraction of
/// the span, in log space on a log axis) is added on both sides.
fn fit_axis(range: Option<(f64, f64)>, log: bool, margin: f64) -> Axis {
    let Some((lo, hi)) = range else {
        return if log {
            Axis {
                lo: 1.0,
                hi: 10.0,
                log,
            }
        } else {
            Axis {
                lo: 0.0,
                hi: 1.0,
                log,
            }
        };
    };
    if log {
        // Exponents stay within the normal range of f64.
        let (mut a, mut b) = (lo.log10().max(-300.0), hi.log10().min(300.0));
        if b - a < 1e-9 {
            a -= 0.5;
            b += 0.5;
        } else {
            let d = (b - a) * margin;
            a -= d;
            b += d;
        }
        let (a, b) = (a.clamp(-300.0, 300.0), b.clamp(-300.0, 300.0));
        return Axis {
            lo: 10f64.powf(a),
            hi: 10f64.powf(b),
            log,
        };
    }
    // Keep the span finite so that positions stay finite.
    let (mut a, mut b) = (lo.max(-f64::MAX / 4.0), hi.min(f64::MAX / 4.0));
    if b - a <= 1e-12 * a.abs().max(b.abs()).max(1e-300) {
        let d = if a == 0.0 { 1.0 } else { 0.1 * a.abs() };
        a -= d;
        b += d;
    } else {
        let d = (b - a) * margin;
        a -= d;
        b += d;
    }
    Axis { lo: a, hi: b, log }
}

/// Finishes an axis given a fixed range or a data range.
fn make_axis(fixed: Option<(f64, f64)>, data: Option<(f64, f64)>, log: bool, margin: f64) -> Axis {
    match override_range(fixed, log) {
        Some((a, b)) => fit_axis(Some((a, b)), log, 0.0),
        None => fit_axis(data, log, margin),
    }
}

fn extend(r: &mut Option<(f64, f64)>, v: f64) {
    if !v.is_finite() {
        return;
    }
    let v = v.clamp(-f64::MAX / 4.0, f64::MAX / 4.0);
    *r = Some(match *r {
        Some((a, b)) => (a.min(v), b.max(v)),
        None => (v, v),
    });
}

// ---------------------------------------------------------------------------------------
// Layout

/// What the frame around the data shows.
struct Frame<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    /// Numeric x axis, or `None` for categories.
    x: Option<Axis>,
    categories: &'a [String],
    y: Axis,
}

/// The plot rectangle (pixels) and its axes.
#[derive(Debug, Clone)]
struct Plot {
    l: f64,
    t: f64,
    r: f64,
    b: f64,
    x: Axis,
    y: Axis,
}

impl Plot {
    fn px(&self, x: f64) -> f64 {
        self.l + self.x.frac(x) * (self.r - self.l)
    }
    fn py(&self, y: f64) -> f64 {
        self.b - self.y.frac(y) * (self.b - self.t)
    }
    /// Pixel point of a data point, bounded so that clipping stays finite.
    fn pt(&self, x: f64, y: f64) -> (f64, f64) {
        let bound = |v: f64| if v.is_nan() { 0.0 } else { v.clamp(-1e9, 1e9) };
        (bound(self.px(x)), bound(self.py(y)))
    }
    fn bounds(&self) -> [f64; 4] {
        [self.l, self.t, self.r, self.b]
    }
}

/// A laid-out frame.
struct Placed {
    plot: Plot,
    xt: Ticks,
    yt: Ticks,
    /// Label lines of each category.
    cats: Vec<Vec<String>>,
    /// Title text and scale.
    title: Option<(String, u32)>,
}

/// Shortens `text` to at most `max` characters by replacing its middle with "...", which
/// keeps distinguishing suffixes such as task numbers.
fn fit_middle(text: &str, max: usize) -> String {
    let chars: Vec<char> = text.chars().collect();
    if chars.len() <= max {
        return text.to_string();
    }
    if max <= 4 {
        return fit_text(text, max);
    }
    let head = (max - 3).div_ceil(2);
    let tail = max - 3 - head;
    let mut s: String = chars[..head].iter().collect();
    s.push_str("...");
    s.extend(&chars[chars.len() - tail..]);
    s
}

/// Wraps `text` onto at most two lines of at most `max` characters, breaking after a
/// `/`, `-`, `_` or `.` or at a space where possible; a second line that is still too long
/// loses its middle (see [`fit_middle`]).
fn wrap2(text: &str, max: usize) -> Vec<String> {
    let text = text.trim();
    if max == 0 {
        return Vec::new();
    }
    let chars: Vec<char> = text.chars().collect();
    if chars.len() <= max {
        return vec![text.to_string()];
    }
    let mut splits = Vec::new();
    for (i, &c) in chars.iter().enumerate() {
        if !matches!(c, ' ' | '/' | '-' | '_' | '.') || i == 0 || i + 1 >= chars.len() {
            continue;
        }
        let a: String = if c == ' ' {
            chars[..i].iter().collect()
        } else {
            chars[..=i].iter().collect()
        };
        let b: String = chars[i + 1..].iter().collect();
        let (a, b) = (a.trim().to_string(), b.trim().to_string());
        if !a.is_empty() && !b.is_empty() {
            splits.push((a.chars().count(), b.chars().count(), a, b));
        }
    }
    // Both lines fit: the most balanced split.
    if let Some((_, _, a, b)) = splits
        .iter()
        .filter(|(na, nb, _, _)| *na <= max && *nb <= max)
        .min_by_key(|(na, nb, _, _)| (*na).max(*nb))
    {
        return vec![a.clone(), b.clone()];
    }
    // Otherwise as much as fits on the first line, the rest shortened.
    if let Some((_, _, a, b)) = splits
        .iter()
        .filter(|(na, _, _, _)| *na <= max)
        .max_by_key(|(na, _, _, _)| *na)
    {
        return vec![a.clone(), fit_middle(b, max)];
    }
    let a: String = chars[..max].iter().collect();
    let b: String = chars[max..].iter().collect();
    vec![a, fit_middle(b.trim(), max)]
}

/// Lays out title, axes, tick labels and category labels; `right_extra` is reserved on the
/// right (a legend column).
fn place(m: &Metrics, f: &Frame, right_extra: f64) -> Placed {
    let k = m.k;
    let th = m.th(k);
    let gap = (0.5 * m.pad).round();
    let mut title = None;
    let mut top = m.pad;
    if !f.title.trim().is_empty() {
        let fits = |k: u32| text_w(f.title.trim(), k) <= m.w - 2.0 * m.pad;
        let kt = if fits(m.kt) { m.kt } else { k };
        let t = fit_text(f.title.trim(), chars_in(m.w - 2.0 * m.pad, kt));
        top += m.th(kt) + m.pad;
        title = Some((t, kt));
    } else {
        top += 0.5 * th;
    }
    let y_label_w = if f.y_label.trim().is_empty() {
        0.0
    } else {
        th + m.pad
    };
    let x_label_h = if f.x_label.trim().is_empty() {
        0.0
    } else {
        th + 0.75 * m.pad
    };
    let mut lines = 1usize;
    let mut cats = Vec::new();
    let mut right = m.pad * 1.5 + right_extra;
    let mut pass = 0;
    loop {
        pass += 1;
        let label_h = th * lines as f64 + 0.6 * th * (lines as f64 - 1.0);
        let bottom = m.pad + x_label_h + label_h + gap + m.tick;
        let b = (m.h - bottom).round().max(top + 20.0);
        let t = top.round();
        let plot_h = b - t;
        let max_ny = ((plot_h / (48.0 * m.s)).floor() as usize).clamp(2, 10);
        let yt = ticks(&f.y, max_ny);
        let ytw = yt
            .major
            .iter()
            .map(|(_, s)| text_w(s, k))
            .fold(0.0, f64::max);
        let l = (m.pad + y_label_w + ytw + gap + m.tick).round();
        let mut r = (m.w - right).round().max(l + 20.0);
        let mut xt = Ticks::default();
        if let Some(xa) = &f.x {
            // Fewer ticks until neighbouring labels keep a gap.
            let mut max_nx = (((r - l) / (70.0 * m.s)).floor() as usize).clamp(2, 12);
            loop {
                xt = ticks(xa, max_nx);
                let pos: Vec<f64> = xt
                    .major
                    .iter()
                    .map(|(v, _)| l + xa.frac(*v) * (r - l))
                    .collect();
                let ok = xt.major.windows(2).zip(pos.windows(2)).all(|(tk, p)| {
                    p[1] - p[0] >= (text_w(&tk[0].1, k) + text_w(&tk[1].1, k)) / 2.0 + 2.0 * th
                });
                if ok || max_nx <= 2 {
                    break;
                }
                max_nx -= 1;
            }
            // The last label must not leave the picture.
            if let (Some((v, s)), 1) = (xt.major.last(), pass) {
                let x = l + xa.frac(*v) * (r - l);
                let over = x + text_w(s, k) / 2.0 + 2.0 - m.w;
                if over > 0.0 {
                    right += over;
                    continue;
                }
            }
            r = r.max(l + 20.0);
        } else {
            let n = f.categories.len().max(1);
            let slot = (r - l) / n as f64;
            let max = chars_in(slot - 6.0 * m.s, k);
            cats = f.categories.iter().map(|c| wrap2(c, max)).collect();
            let need = cats.iter().map(Vec::len).max().unwrap_or(1).max(1);
            if need > lines && pass < 3 {
                lines = need;
                continue;
            }
        }
        return Placed {
            plot: Plot {
                l,
                t,
                r,
                b,
                x: f.x.unwrap_or(Axis {
                    lo: 0.0,
                    hi: f.categories.len().max(1) as f64,
                    log: false,
                }),
                y: f.y,
            },
            xt,
            yt,
            cats,
            title,
        };
    }
}

/// Gridlines (drawn first).
fn grid_items(m: &Metrics, p: &Placed) -> Vec<Item> {
    let pl = &p.plot;
    let w = m.axis_w;
    let mut minor = Vec::new();
    let mut major = Vec::new();
    for v in &p.yt.minor {
        let y = snap(pl.py(*v), w);
        minor.push(line((pl.l, y), (pl.r, y)));
    }
    for (v, _) in &p.yt.major {
        let y = snap(pl.py(*v), w);
        major.push(line((pl.l, y), (pl.r, y)));
    }
    for (v, _) in &p.xt.major {
        let x = snap(pl.px(*v), w);
        major.push(line((x, pl.t), (x, pl.b)));
    }
    let mut items = vec![Item::Begin("class=\"grid\"".into())];
    if !minor.is_empty() {
        items.push(Item::Shape {
            class: Some("grid-minor"),
            geoms: minor,
            style: Style::stroke(ink::GRID_MINOR, w).square(),
        });
    }
    if !major.is_empty() {
        items.push(Item::Shape {
            class: Some("grid"),
            geoms: major,
            style: Style::stroke(ink::GRID, w).square(),
        });
    }
    items.push(Item::End);
    items
}

/// Frame, ticks, tick labels, category labels, axis labels and title (drawn over the data).
fn axes_items(m: &Metrics, f: &Frame, p: &Placed) -> Vec<Item> {
    let pl = &p.plot;
    let k = m.k;
    let th = m.th(k);
    let w = m.axis_w;
    let gap = (0.5 * m.pad).round();
    let mut items = vec![Item::Begin("class=\"axes\"".into())];
    let (l, t) = (snap(pl.l, w), snap(pl.t, w));
    let (r, b) = (snap(pl.r, w), snap(pl.b, w));
    items.push(Item::Shape {
        class: Some("frame"),
        geoms: vec![Geom::Rect {
            x: l,
            y: t,
            w: r - l,
            h: b - t,
        }],
        style: Style::stroke(ink::AXIS, w).square(),
    });
    let mut marks = Vec::new();
    for (v, _) in &p.yt.major {
        let y = snap(pl.py(*v), w);
        marks.push(line((l - m.tick, y), (l, y)));
    }
    for v in &p.yt.minor {
        let y = snap(pl.py(*v), w);
        marks.push(line((l - 0.5 * m.tick, y), (l, y)));
    }
    for (v, _) in &p.xt.major {
        let x = snap(pl.px(*v), w);
        marks.push(line((x, b), (x, b + m.tick)));
    }
    if !marks.is_empty() {
        items.push(Item::Shape {
            class: Some("ticks"),
            geoms: marks,
            style: Style::stroke(ink::AXIS, w).square(),
        });
    }
    for (v, s) in &p.yt.major {
        items.push(text(
            l - m.tick - gap,
            pl.py(*v),
            k,
            ink::TICK_TEXT,
            Anchor::End,
            false,
            s.clone(),
        ));
    }
    let label_y = b + m.tick + gap + th / 2.0;
    for (v, s) in &p.xt.major {
        items.push(text(
            pl.px(*v),
            label_y,
            k,
            ink::TICK_TEXT,
            Anchor::Middle,
            false,
            s.clone(),
        ));
    }
    let n = p.cats.len().max(1) as f64;
    let mut lines_h: f64 = th;
    for (i, lines) in p.cats.iter().enumerate() {
        let x = pl.l + (i as f64 + 0.5) * (pl.r - pl.l) / n;
        for (j, s) in lines.iter().enumerate() {
            items.push(text(
                x,
                label_y + j as f64 * 1.6 * th,
                k,
                colors::TEXT,
                Anchor::Middle,
                false,
                s.clone(),
            ));
        }
        lines_h = lines_h.max(th * (1.0 + 1.6 * (lines.len() as f64 - 1.0).max(0.0)));
    }
    if !f.x_label.trim().is_empty() {
        let y = label_y - th / 2.0 + lines_h + 0.75 * m.pad + th / 2.0;
        let max = chars_in(m.w - 2.0 * m.pad, k);
        let x = ((pl.l + pl.r) / 2.0).clamp(
            text_w(f.x_label, k) / 2.0 + 2.0,
            m.w - text_w(f.x_label, k) / 2.0 - 2.0,
        );
        items.push(text(
            x,
            y,
            k,
            colors::TEXT,
            Anchor::Middle,
            false,
            fit_text(f.x_label.trim(), max),
        ));
    }
    if !f.y_label.trim().is_empty() {
        let max = chars_in(m.h - 2.0 * m.pad, k);
        let label = fit_text(f.y_label.trim(), max);
        let half = text_w(&label, k) / 2.0;
        let y = ((pl.t + pl.b) / 2.0).clamp(half + 2.0, (m.h - half - 2.0).max(half + 2.0));
        items.push(Item::VText {
            x: m.pad + th / 2.0,
            y,
            k,
            color: colors::TEXT,
            bold: false,
            text: label,
        });
    }
    if let Some((s, kt)) = &p.title {
        let half = text_w(s, *kt) / 2.0;
        let edge = (m.w / 2.0 - half).clamp(0.0, m.pad);
        let x = ((pl.l + pl.r) / 2.0).clamp(half + edge, (m.w - half - edge).max(half + edge));
        items.push(text(
            x,
            m.pad + m.th(*kt) / 2.0,
            *kt,
            colors::TEXT,
            Anchor::Middle,
            true,
            s.clone(),
        ));
    }
    items.push(Item::End);
    items
}

fn no_data(m: &Metrics, pl: &Plot) -> Item {
    let k = if text_w("no data", m.kt) < (pl.r - pl.l) - 8.0 {
        m.kt
    } else {
        m.k
    };
    text(
        (pl.l + pl.r) / 2.0,
        (pl.t + pl.b) / 2.0,
        k,
        ink::MUTED,
        Anchor::Middle,
        false,
        "no data".into(),
    )
}

// ---------------------------------------------------------------------------------------
// Clipping and collision tests

/// Liang–Barsky: the part of segment `a`–`b` inside `[l, t, r, b]`, if any.
fn clip_segment(a: (f64, f64), b: (f64, f64), c: [f64; 4]) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0: f64 = 0.0;
    let mut t1: f64 = 1.0;
    for (p, q) in [
        (-dx, a.0 - c[0]),
        (dx, c[2] - a.0),
        (-dy, a.1 - c[1]),
        (dy, c[3] - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    Some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// A polyline clipped to a rectangle: the pieces inside.
fn clip_polyline(pts: &[(f64, f64)], c: [f64; 4]) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], c) {
            Some((p, q)) => {
                if cur.last() != Some(&p) {
                    if cur.len() >= 2 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                    cur.push(p);
                }
                cur.push(q);
            }
            None => {
                if cur.len() >= 2 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() >= 2 {
        out.push(cur);
    }
    out
}

/// Sutherland–Hodgman: a polygon clipped to a rectangle.
fn clip_polygon(pts: &[(f64, f64)], c: [f64; 4]) -> Vec<(f64, f64)> {
    let mut poly = pts.to_vec();
    // (axis, bound, keep if greater)
    for (axis, bound, greater) in [
        (0, c[0], true),
        (0, c[2], false),
        (1, c[1], true),
        (1, c[3], false),
    ] {
        if poly.is_empty() {
            break;
        }
        let coord = |p: &(f64, f64)| if axis == 0 { p.0 } else { p.1 };
        let inside = |p: &(f64, f64)| {
            if greater {
                coord(p) >= bound
            } else {
                coord(p) <= bound
            }
        };
        let mut out = Vec::with_capacity(poly.len() + 4);
        for i in 0..poly.len() {
            let cur = poly[i];
            let prev = poly[(i + poly.len() - 1) % poly.len()];
            let cross = |a: (f64, f64), b: (f64, f64)| {
                let t = (bound - coord(&a)) / (coord(&b) - coord(&a));
                (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
            };
            match (inside(&prev), inside(&cur)) {
                (true, true) => out.push(cur),
                (true, false) => out.push(cross(prev, cur)),
                (false, true) => {
                    out.push(cross(prev, cur));
                    out.push(cur);
                }
                (false, false) => {}
            }
        }
        poly = out;
    }
    poly
}

/// Data geometry the legend should not cover.
#[derive(Debug, Clone)]
enum Obstacle {
    Segment((f64, f64), (f64, f64)),
    Rect([f64; 4]),
    Polygon(Vec<(f64, f64)>),
}

fn rects_overlap(a: [f64; 4], b: [f64; 4]) -> bool {
    a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
}

fn point_in_polygon(p: (f64, f64), poly: &[(f64, f64)]) -> bool {
    let mut inside = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + n - 1) % n]);
        if (a.1 > p.1) != (b.1 > p.1) && p.0 < (b.0 - a.0) * (p.1 - a.1) / (b.1 - a.1) + a.0 {
            inside = !inside;
        }
    }
    inside
}

fn hits(o: &Obstacle, r: [f64; 4]) -> bool {
    match o {
        Obstacle::Segment(a, b) => clip_segment(*a, *b, r).is_some(),
        Obstacle::Rect(q) => rects_overlap(*q, r),
        Obstacle::Polygon(poly) => {
            let n = poly.len();
            (0..n).any(|i| clip_segment(poly[i], poly[(i + 1) % n], r).is_some())
                || point_in_polygon(((r[0] + r[2]) / 2.0, (r[1] + r[3]) / 2.0), poly)
        }
    }
}

// ---------------------------------------------------------------------------------------
// Legend

#[derive(Debug, Clone)]
enum Swatch {
    Line { markers: bool, band: bool },
    Patch,
}

#[derive(Debug, Clone)]
struct Entry {
    label: String,
    color: Rgba,
    swatch: Swatch,
}

/// Legend geometry for a given maximal width.
struct LegendBox {
    w: f64,
    h: f64,
    labels: Vec<String>,
}

fn legend_box(m: &Metrics, entries: &[Entry], max_w: f64, max_h: f64) -> LegendBox {
    let k = m.k;
    let th = m.th(k);
    let inner = (0.6 * m.pad).round();
    let sw = (22.0 * m.s).round();
    let gap = (0.5 * m.pad).round();
    let row = (2.0 * th).round();
    let max_chars = chars_in(max_w - 2.0 * inner - sw - gap, k).max(4);
    let max_rows = (((max_h - 2.0 * inner - th) / row).floor() as usize + 1).max(1);
    let mut labels: Vec<String> = entries
        .iter()
        .map(|e| fit_text(&e.label, max_chars))
        .collect();
    if labels.len() > max_rows {
        let more = labels.len() - (max_rows - 1);
        labels.truncate(max_rows - 1);
        labels.push(fit_text(&format!("(+{more} more)"), max_chars));
    }
    let lw = labels.iter().map(|s| text_w(s, k)).fold(0.0, f64::max);
    LegendBox {
        w: (2.0 * inner + sw + gap + lw).ceil(),
        h: (2.0 * inner + th + row * (labels.len() as f64 - 1.0)).ceil(),
        labels,
    }
}

fn legend_items(m: &Metrics, entries: &[Entry], lb: &LegendBox, x: f64, y: f64) -> Vec<Item> {
    let k = m.k;
    let th = m.th(k);
    let inner = (0.6 * m.pad).round();
    let sw = (22.0 * m.s).round();
    let gap = (0.5 * m.pad).round();
    let row = (2.0 * th).round();
    let w = m.axis_w;
    let (x, y) = (snap(x, w), snap(y, w));
    let mut items = vec![
        Item::Begin("class=\"legend\"".into()),
        Item::Shape {
            class: Some("legend-box"),
            geoms: vec![Geom::Rect {
                x,
                y,
                w: lb.w,
                h: lb.h,
            }],
            style: Style::both(colors::WHITE.with_alpha(0.92), ink::LEGEND_EDGE, w).square(),
        },
    ];
    for (i, label) in lb.labels.iter().enumerate() {
        let cy = y + inner + th / 2.0 + i as f64 * row;
        let sx = x + inner;
        // The last row of a shortened legend ("(+n more)") has no swatch.
        if let Some(e) = entries
            .get(i)
            .filter(|_| i + 1 < lb.labels.len() || lb.labels.len() == entries.len())
        {
            match e.swatch {
                Swatch::Line { markers, band } => {
                    if band {
                        items.push(Item::Shape {
                            class: Some("legend-swatch"),
                            geoms: vec![rect(sx, cy - 0.8 * th, sx + sw, cy + 0.8 * th)],
                            style: Style::fill(e.color.with_alpha(ink::BAND_ALPHA)),
                        });
                    }
                    items.push(Item::Shape {
                        class: Some("legend-swatch"),
                        geoms: vec![line((sx, cy), (sx + sw, cy))],
                        style: Style::stroke(e.color, 2.0 * m.s.max(0.5)).square(),
                    });
                    if markers {
                        items.push(marker(m, (sx + sw / 2.0, cy), e.color, 1.0));
                    }
                }
                Swatch::Patch => {
                    let half = (0.45 * row).min(sw / 2.0);
                    items.push(Item::Shape {
                        class: Some("legend-swatch"),
                        geoms: vec![rect(
                            sx + sw / 2.0 - half,
                            cy - 0.5 * th - 1.0,
                            sx + sw / 2.0 + half,
                            cy + 0.5 * th + 1.0,
                        )],
                        style: Style::fill(e.color),
                    });
                }
            }
        }
        items.push(text(
            sx + sw + gap,
            cy,
            k,
            colors::TEXT,
            Anchor::Start,
            false,
            label.clone(),
        ));
    }
    items.push(Item::End);
    items
}

fn marker(m: &Metrics, c: (f64, f64), color: Rgba, alpha: f32) -> Item {
    Item::Shape {
        class: Some("marker"),
        geoms: vec![Geom::Circle {
            c,
            r: (3.2 * m.s).max(1.5),
        }],
        style: Style::both(
            color.with_alpha(alpha),
            colors::WHITE.with_alpha(alpha),
            (0.8 * m.s).max(0.5),
        ),
    }
}

/// Chooses the legend position: the first plot corner whose box covers no obstacle, or
/// `None` when a column to the right is needed.
fn inside_spot(
    m: &Metrics,
    pl: &Plot,
    lb: &LegendBox,
    obstacles: &[Obstacle],
) -> Option<(f64, f64)> {
    let inset = (0.6 * m.pad).round();
    let margin = 3.0 * m.s;
    if lb.w + 2.0 * inset > pl.r - pl.l || lb.h + 2.0 * inset > pl.b - pl.t {
        return None;
    }
    let (xl, xr) = (pl.l + inset, pl.r - inset - lb.w);
    let (yt, yb) = (pl.t + inset, pl.b - inset - lb.h);
    [(xr, yt), (xl, yt), (xr, yb), (xl, yb)]
        .into_iter()
        .find(|&(x, y)| {
            let r = [x - margin, y - margin, x + lb.w + margin, y + lb.h + margin];
            !obstacles.iter().any(|o| hits(o, r))
        })
}

/// Puts the legend inside the plot or, when it would cover data, lays the frame out again
/// with a legend column on the right. `data` builds the data items and their obstacles
/// for a plot.
fn compose(
    m: &Metrics,
    f: &Frame,
    entries: &[Entry],
    has_data: bool,
    data: impl Fn(&Plot) -> (Vec<Item>, Vec<Obstacle>),
) -> Vec<Item> {
    let mut placed = place(m, f, 0.0);
    let mut legend = Vec::new();
    if !entries.is_empty() {
        let pl = &placed.plot;
        let lb = legend_box(m, entries, 0.45 * (pl.r - pl.l), pl.b - pl.t);
        let (_, obstacles) = data(pl);
        match inside_spot(m, pl, &lb, &obstacles) {
            Some((x, y)) => legend = legend_items(m, entries, &lb, x, y),
            None => {
                let lb = legend_box(m, entries, 0.3 * m.w, m.h - 2.0 * m.pad);
                placed = place(m, f, lb.w + m.pad);
                let pl = &placed.plot;
                let y = pl.t.min(m.h - m.pad - lb.h).max(m.pad * 0.5);
                legend = legend_items(m, entries, &lb, pl.r + m.pad, y);
            }
        }
    }
    let (data_items, _) = data(&placed.plot);
    let mut items = grid_items(m, &placed);
    items.extend(data_items);
    items.extend(axes_items(m, f, &placed));
    if !has_data {
        items.push(no_data(m, &placed.plot));
    }
    items.extend(legend);
    items
}

// ---------------------------------------------------------------------------------------
// Line charts

fn valid_y(y: f64, log: bool) -> bool {
    y.is_finite() && (!log || y > 0.0)
}

/// Runs of consecutive valid points.
fn runs<T: Copy>(items: &[T], ok: impl Fn(&T) -> bool) -> Vec<Vec<T>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for it in items {
        if ok(it) {
            cur.push(*it);
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

fn line_items(c: &LineChart, m: &Metrics) -> Vec<Item> {
    let log = c.log_y;
    let point_ok = |p: &(f64, f64)| p.0.is_finite() && valid_y(p.1, log);
    let band_ok = |b: &(f64, f64, f64)| b.0.is_finite() && valid_y(b.1, log) && valid_y(b.2, log);
    let mut xr = None;
    let mut yr = None;
    let mut has_data = false;
    let mut any_markers = false;
    for s in &c.series {
        for p in s.points.iter().filter(|p| point_ok(p)) {
            extend(&mut xr, p.0);
            extend(&mut yr, p.1);
            has_data = true;
        }
        any_markers |= s.markers || s.points.iter().filter(|p| point_ok(p)).count() == 1;
        for b in s.band.iter().filter(|b| band_ok(b)) {
            extend(&mut xr, b.0);
            extend(&mut yr, b.1);
            extend(&mut yr, b.2);
            has_data = true;
        }
    }
    // Restrict the fitted y range to the points within a fixed x range.
    if let (Some((x0, x1)), true) = (override_range(c.x_range, false), has_data) {
        let mut yr2 = None;
        for s in &c.series {
            for p in s
                .points
                .iter()
                .filter(|p| point_ok(p) && (x0..=x1).contains(&p.0))
            {
                extend(&mut yr2, p.1);
            }
            for b in s
                .band
                .iter()
                .filter(|b| band_ok(b) && (x0..=x1).contains(&b.0))
            {
                extend(&mut yr2, b.1);
                extend(&mut yr2, b.2);
            }
        }
        if yr2.is_some() {
            yr = yr2;
        }
    }
    let x = make_axis(c.x_range, xr, false, if any_markers { 0.03 } else { 0.0 });
    let y = make_axis(c.y_range, yr, log, 0.05);
    let f = Frame {
        title: &c.title,
        x_label: &c.x_label,
        y_label: &c.y_label,
        x: Some(x),
        categories: &[],
        y,
    };
    let entries: Vec<Entry> = c
        .series
        .iter()
        .enumerate()
        .filter(|(_, s)| {
            !s.faint
                && !s.label.trim().is_empty()
                && (s.points.iter().any(point_ok) || s.band.iter().any(band_ok))
        })
        .map(|(i, s)| Entry {
            label: s.label.trim().to_string(),
            color: series_color(&s.color, i),
            swatch: Swatch::Line {
                markers: s.markers || s.points.iter().filter(|p| point_ok(p)).count() == 1,
                band: s.band.iter().any(band_ok),
            },
        })
        .collect();
    let data = |pl: &Plot| -> (Vec<Item>, Vec<Obstacle>) {
        let clip = pl.bounds();
        let mut bands = Vec::new();
        let mut faint = Vec::new();
        let mut lines = Vec::new();
        let mut markers = Vec::new();
        let mut obstacles = Vec::new();
        for (i, s) in c.series.iter().enumerate() {
            let color = series_color(&s.color, i);
            let valid = s.points.iter().filter(|p| point_ok(p)).count();
            for run in runs(&s.band, band_ok) {
                if run.len() < 2 {
                    continue;
                }
                let mut poly: Vec<(f64, f64)> = run.iter().map(|b| pl.pt(b.0, b.2)).collect();
                poly.extend(run.iter().rev().map(|b| pl.pt(b.0, b.1)));
                let poly = clip_polygon(&poly, clip);
                if poly.len() >= 3 {
                    obstacles.push(Obstacle::Polygon(poly.clone()));
                    bands.push(Item::Shape {
                        class: Some("band"),
                        geoms: vec![Geom::Poly {
                            pts: poly,
                            closed: true,
                        }],
                        style: Style::fill(color.with_alpha(ink::BAND_ALPHA)),
                    });
                }
            }
            let (alpha, width) = if s.faint {
                (ink::FAINT_ALPHA, (1.0 * m.s).max(0.6))
            } else {
                (1.0, (2.0 * m.s).max(1.0))
            };
            let mut geoms = Vec::new();
            for run in runs(&s.points, point_ok) {
                let px: Vec<(f64, f64)> = run.iter().map(|p| pl.pt(p.0, p.1)).collect();
                let lone = px.len() == 1;
                for piece in clip_polyline(&px, clip) {
                    for w in piece.windows(2) {
                        obstacles.push(Obstacle::Segment(w[0], w[1]));
                    }
                    geoms.push(Geom::Poly {
                        pts: piece,
                        closed: false,
                    });
                }
                if s.markers || lone || valid == 1 {
                    for &(x, y) in &px {
                        let inside = x >= clip[0] - 0.5
                            && x <= clip[2] + 0.5
                            && y >= clip[1] - 0.5
                            && y <= clip[3] + 0.5;
                        if inside {
                            let r = 4.0 * m.s;
                            obstacles.push(Obstacle::Rect([x - r, y - r, x + r, y + r]));
                            markers.push(marker(m, (x, y), color, alpha));
                        }
                    }
                }
            }
            if !geoms.is_empty() {
                let item = Item::Shape {
                    class: Some(if s.faint { "line faint" } else { "line" }),
                    geoms,
                    style: Style::stroke(color.with_alpha(alpha), width),
                };
                if s.faint {
                    faint.push(item);
                } else {
                    lines.push(item);
                }
            }
        }
        let mut items = Vec::new();
        for (class, group) in [
            ("bands", bands),
            ("faint-lines", faint),
            ("lines", lines),
            ("markers", markers),
        ] {
            if !group.is_empty() {
                items.push(Item::Begin(format!("class=\"{class}\"")));
                items.extend(group);
                items.push(Item::End);
            }
        }
        (items, obstacles)
    };
    compose(m, &f, &entries, has_data, data)
}

// ---------------------------------------------------------------------------------------
// Bar charts

/// A bar's value and error, or `None` when missing or not finite.
fn bar_value(v: Option<&Option<(f64, f64)>>) -> Option<(f64, f64)> {
    let (v, e) = (*v?)?;
    if !v.is_finite() {
        return None;
    }
    let e = if e.is_finite() { e.abs() } else { 0.0 };
    Some((v, e))
}

fn bar_items(c: &BarChart, m: &Metrics) -> Vec<Item> {
    let n = c.categories.len();
    let ns = c.series.len();
    let mut yr = None;
    for s in &c.series {
        for j in 0..n {
            if let Some((v, e)) = bar_value(s.values.get(j)) {
                extend(&mut yr, 0.0);
                extend(&mut yr, v - e);
                extend(&mut yr, v + e);
            }
        }
    }
    let has_data = n > 0 && ns > 0;
    let y = match override_range(c.y_range, false) {
        Some(r) => fit_axis(Some(r), false, 0.0),
        None => match yr {
            Some((lo, hi)) if hi > lo => {
                let d = 0.05 * (hi - lo);
                Axis {
                    lo: if lo < 0.0 { lo - d } else { lo },
                    hi: if hi > 0.0 { hi + d } else { hi },
                    log: false,
                }
            }
            _ => fit_axis(None, false, 0.0),
        },
    };
    let f = Frame {
        title: &c.title,
        x_label: "",
        y_label: &c.y_label,
        x: None,
        categories: &c.categories,
        y,
    };
    let entries: Vec<Entry> = if n == 0 {
        Vec::new()
    } else {
        c.series
            .iter()
            .enumerate()
            .filter(|(_, s)| !s.label.trim().is_empty())
            .map(|(i, s)| Entry {
                label: s.label.trim().to_string(),
                color: series_color(&s.color, i),
                swatch: Swatch::Patch,
            })
            .collect()
    };
    let data = |pl: &Plot| -> (Vec<Item>, Vec<Obstacle>) {
        let mut bars = Vec::new();
        let mut errors = Vec::new();
        let mut missing = Vec::new();
        let mut obstacles = Vec::new();
        if n == 0 || ns == 0 {
            return (bars, obstacles);
        }
        let slot = (pl.r - pl.l) / n as f64;
        let group = 0.8 * slot;
        let bw = group / ns as f64;
        let inset = (0.06 * bw).min(1.5 * m.s);
        let base = 0f64.clamp(pl.y.lo, pl.y.hi);
        let yb = pl.py(base);
        let clamp_y = |v: f64| pl.py(v.clamp(pl.y.lo, pl.y.hi));
        let k = m.k;
        let th = m.th(k);
        for (i, s) in c.series.iter().enumerate() {
            let color = series_color(&s.color, i);
            for j in 0..n {
                let x0 = pl.l + j as f64 * slot + 0.1 * slot + i as f64 * bw + inset;
                let x1 = x0 + bw - 2.0 * inset;
                let cx = (x0 + x1) / 2.0;
                match bar_value(s.values.get(j)) {
                    Some((v, e)) => {
                        let yv = clamp_y(v);
                        obstacles.push(Obstacle::Rect([x0, yv.min(yb), x1, yv.max(yb)]));
                        bars.push(Item::Shape {
                            class: Some("bar"),
                            geoms: vec![rect(x0, yb, x1, yv)],
                            style: Style::fill(color).square(),
                        });
                        if e > 0.0 {
                            let (lo, hi) = (v - e, v + e);
                            if hi >= pl.y.lo && lo <= pl.y.hi {
                                let (ylo, yhi) = (clamp_y(lo), clamp_y(hi));
                                let cap = (0.25 * (x1 - x0)).clamp(1.0, 6.0 * m.s);
                                let mut g = vec![line((cx, ylo), (cx, yhi))];
                                if pl.y.contains(hi) {
                                    g.push(line((cx - cap, yhi), (cx + cap, yhi)));
                                }
                                if pl.y.contains(lo) {
                                    g.push(line((cx - cap, ylo), (cx + cap, ylo)));
                                }
                                obstacles.push(Obstacle::Rect([cx - cap, yhi, cx + cap, ylo]));
                                errors.push(Item::Shape {
                                    class: Some("error-bar"),
                                    geoms: g,
                                    style: Style::stroke(ink::ERROR_BAR, (1.2 * m.s).max(0.8))
                                        .square(),
                                });
                            }
                        }
                    }
                    None => {
                        let mark_w = (0.6 * (x1 - x0)).max(2.0);
                        let up = base < pl.y.hi || base <= pl.y.lo;
                        let dir = if up { -1.0 } else { 1.0 };
                        let my = yb + dir * (1.0 * m.s).max(1.0);
                        missing.push(Item::Shape {
                            class: Some("missing"),
                            geoms: vec![line((cx - mark_w / 2.0, my), (cx + mark_w / 2.0, my))],
                            style: Style::stroke(color, (2.0 * m.s).max(1.0)).square(),
                        });
                        let tw = text_w("n/a", k);
                        let off = 3.0 * m.s + 1.0;
                        if tw + 2.0 <= x1 - x0 + 0.2 * slot / ns as f64 {
                            let ty = yb + dir * (off + th / 2.0 + 1.0);
                            obstacles.push(Obstacle::Rect([
                                cx - tw / 2.0,
                                ty - th / 2.0,
                                cx + tw / 2.0,
                                ty + th / 2.0,
                            ]));
                            missing.push(text(
                                cx,
                                ty,
                                k,
                                ink::MUTED,
                                Anchor::Middle,
                                false,
                                "n/a".into(),
                            ));
                        } else {
                            let ty = yb + dir * (off + tw / 2.0 + 1.0);
                            obstacles.push(Obstacle::Rect([
                                cx - th / 2.0,
                                ty - tw / 2.0,
                                cx + th / 2.0,
                                ty + tw / 2.0,
                            ]));
                            missing.push(Item::VText {
                                x: cx,
                                y: ty,
                                k,
                                color: ink::MUTED,
                                bold: false,
                                text: "n/a".into(),
                            });
                        }
                    }
                }
            }
        }
        // A baseline at zero when zero is inside the range.
        let mut items = vec![Item::Begin("class=\"bars\"".into())];
        items.extend(bars);
        items.extend(errors);
        items.extend(missing);
        if base > pl.y.lo && base < pl.y.hi {
            let y0 = snap(yb, m.axis_w);
            items.push(Item::Shape {
                class: Some("zero"),
                geoms: vec![line((pl.l, y0), (pl.r, y0))],
                style: Style::stroke(ink::AXIS, m.axis_w).square(),
            });
        }
        items.push(Item::End);
        (items, obstacles)
    };
    compose(m, &f, &entries, has_data, data)
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: u32 = 800;
    const H: u32 = 500;

    fn line_chart() -> LineChart {
        let xs: Vec<f64> = (0..=20).map(|i| i as f64 * 0.5).collect();
        LineChart {
            title: "Success over time".into(),
            x_label: "time (s)".into(),
            y_label: "success rate".into(),
            series: vec![
                Series::new(
                    "alpha",
                    xs.iter().map(|&x| (x, 1.0 - (-x / 3.0).exp())).collect(),
                )
                .with_band(
                    xs.iter()
                        .map(|&x| {
                            let y = 1.0 - (-x / 3.0).exp();
                            (x, y - 0.08, y + 0.08)
                        })
                        .collect(),
                ),
                Series::new("beta", xs.iter().map(|&x| (x, 0.05 * x)).collect()).with_markers(),
                Series::new("run 1", xs.iter().map(|&x| (x, 0.04 * x)).collect()).as_faint(),
            ],
            ..Default::default()
        }
    }

    fn bar_chart() -> BarChart {
        BarChart {
            title: "Success per task".into(),
            y_label: "success rate".into(),
            categories: vec!["sort-4".into(), "sort-goals-24".into(), "clutter".into()],
            series: vec![
                BarSeries::new(
                    "rrt",
                    vec![Some((0.9, 0.05)), Some((0.6, 0.1)), Some((0.3, 0.0))],
                )
                .with_color("#d62728"),
                BarSeries::new("greedy", vec![Some((0.8, 0.02)), None, Some((0.2, 0.05))]),
            ],
            y_range: Some((0.0, 1.0)),
        }
    }

    fn pixel(pm: &tiny_skia::Pixmap, x: f64, y: f64) -> [u8; 3] {
        let p = pm
            .pixel(x.round() as u32, y.round() as u32)
            .expect("pixel inside the picture");
        [p.red(), p.green(), p.blue()]
    }

    fn texts(items: &[Item]) -> Vec<String> {
        items
            .iter()
            .filter_map(|it| match it {
                Item::Text { text, .. } | Item::VText { text, .. } => Some(text.clone()),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn line_svg_has_title_legend_and_no_faint_entry() {
        let chart = Chart::Line(line_chart());
        let svg = chart.svg(W, H);
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("width=\"800\" height=\"500\""));
        assert!(svg.contains(">Success over time</text>"));
        assert!(svg.contains(">alpha</text>") && svg.contains(">beta</text>"));
        assert!(
            !svg.contains(">run 1</text>"),
            "faint series are not in the legend"
        );
        assert!(svg.contains("rotate(-90"), "rotated y label");
        assert_eq!(svg.matches("<g").count(), svg.matches("</g>").count());
        assert_eq!(svg.matches("class=\"band\"").count(), 1);
        assert_eq!(svg.matches("class=\"marker\"").count(), 21 + 1);
        assert!(
            svg.contains(&format!("stroke-opacity=\"{}\"", ink::FAINT_ALPHA)),
            "faint line"
        );
    }

    #[test]
    fn bar_svg_has_one_rect_per_present_value_and_na_marks() {
        let chart = Chart::Bar(bar_chart());
        let svg = chart.svg(W, H);
        assert_eq!(svg.matches("<rect class=\"bar\"").count(), 5);
        assert!(svg.contains(">n/a</text>"));
        assert_eq!(svg.matches("class=\"missing\"").count(), 1);
        assert_eq!(svg.matches("class=\"error-bar\"").count(), 4);
        assert!(svg.contains(">rrt</text>") && svg.contains(">greedy</text>"));
        assert!(svg.contains(">Success per task</text>"));
        assert!(svg.contains(">sort-goals-24</text>"));
    }

    #[test]
    fn png_decodes_and_bar_centres_have_series_colours() {
        let chart = Chart::Bar(bar_chart());
        let png = chart.png(W, H).expect("PNG");
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let decoded = tiny_skia::Pixmap::decode_png(&png).expect("PNG decodes");
        assert_eq!((decoded.width(), decoded.height()), (W, H));
        let items = chart.items(W, H);
        let bars: Vec<(f64, f64)> = items
            .iter()
            .filter_map(|it| match it {
                Item::Shape {
                    class: Some("bar"),
                    geoms,
                    ..
                } => match geoms.as_slice() {
                    [Geom::Rect { x, y, w, h }] => Some((x + w / 2.0, y + h / 2.0)),
                    _ => None,
                },
                _ => None,
            })
            .collect();
        assert_eq!(bars.len(), 5);
        // Series 0 (explicit colour) first, then series 1 (palette index 1).
        let red = [0xd6, 0x27, 0x28];
        let orange = Rgba::parse(PALETTE[1]);
        for &(x, y) in &bars[..3] {
            assert_eq!(pixel(&decoded, x, y), red);
        }
        for &(x, y) in &bars[3..] {
            assert_eq!(pixel(&decoded, x, y), [orange.r, orange.g, orange.b]);
        }
        assert_eq!(chart.pixmap(W, H).data(), decoded.data());
    }

    #[test]
    fn nice_steps_and_tick_labels() {
        assert_eq!(nice_step(0.13), 0.2);
        assert_eq!(nice_step(3.0), 5.0);
        assert_eq!(nice_step(7.0), 10.0);
        assert_eq!(nice_step(1.0), 1.0);
        let t = linear_ticks(
            &Axis {
                lo: -0.05,
                hi: 1.05,
                log: false,
            },
            8,
        );
        let labels: Vec<&str> = t.major.iter().map(|(_, s)| s.as_str()).collect();
        assert_eq!(labels, ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        assert_eq!(format_tick(2500.0, 500.0), "2500");
        assert_eq!(format_tick(-0.0000001, 0.1), "0.0");
        assert_eq!(format_tick(-0.0, 5.0), "0");
        assert_eq!(format_with(0.0, 1e6, true), "0");
        let t = linear_ticks(
            &Axis {
                lo: 0.0,
                hi: 2.0e6,
                log: false,
            },
            5,
        );
        let labels: Vec<&str> = t.major.iter().map(|(_, s)| s.as_str()).collect();
        assert_eq!(labels, ["0", "5e5", "1e6", "1.5e6", "2e6"]);
        assert_eq!(format_tick(2.0e6, 1.0e6), "2e6");
        assert_eq!(format_tick(2.5e6, 5.0e5), "2.5e6");
        assert_eq!(format_tick(1e-5, 1e-5), "1e-5");
        assert_eq!(format_tick(0.05, 0.05), "0.05");
    }

    #[test]
    fn log_axis_ticks_at_decades() {
        let t = log_ticks(
            &Axis {
                lo: 0.5,
                hi: 2.0e4,
                log: true,
            },
            8,
        );
        let labels: Vec<&str> = t.major.iter().map(|(_, s)| s.as_str()).collect();
        assert_eq!(labels, ["1", "10", "100", "1000", "10000"]);
        assert!(t.minor.contains(&20.0) && t.minor.contains(&0.5));
        // Many decades: every other one.
        let t = log_ticks(
            &Axis {
                lo: 1e-9,
                hi: 1e9,
                log: true,
            },
            8,
        );
        assert!(t.major.len() <= 10, "{:?}", t.major);
        assert!(t.major.iter().any(|(v, s)| *v == 1.0 && s == "1e0"));
        assert!(
            t.major.iter().all(|(_, s)| s.starts_with("1e")),
            "{:?}",
            t.major
        );
        // Less than two decades: 1-2-5.
        let t = log_ticks(
            &Axis {
                lo: 3.0,
                hi: 40.0,
                log: true,
            },
            8,
        );
        let labels: Vec<&str> = t.major.iter().map(|(_, s)| s.as_str()).collect();
        assert_eq!(labels, ["5", "10", "20"]);
        // A log chart draws them and skips values <= 0.
        let chart = Chart::Line(LineChart {
            title: "log".into(),
            series: vec![Series::new(
                "t",
                vec![
                    (0.0, 0.0),
                    (1.0, 1.0),
                    (2.0, 100.0),
                    (3.0, -5.0),
                    (4.0, 1e4),
                ],
            )],
            log_y: true,
            ..Default::default()
        });
        let items = chart.items(W, H);
        let ts = texts(&items);
        for l in ["1", "10", "100", "1000", "10000"] {
            assert!(ts.iter().any(|t| t == l), "{l} in {ts:?}");
        }
    }

    #[test]
    fn empty_charts_show_no_data() {
        let charts = [
            Chart::Line(LineChart::default()),
            Chart::Bar(BarChart::default()),
            Chart::Line(LineChart {
                series: vec![Series::new(
                    "nan",
                    vec![(f64::NAN, 1.0), (1.0, f64::INFINITY)],
                )],
                ..Default::default()
            }),
            Chart::Bar(BarChart {
                categories: vec!["a".into()],
                ..Default::default()
            }),
        ];
        for c in &charts {
            let svg = c.svg(W, H);
            assert!(svg.contains(">no data</text>"), "{svg}");
            assert!(svg.contains("class=\"frame\""));
            assert!(!svg.contains("class=\"legend\""));
            let png = c.png(W, H).expect("PNG");
            assert!(tiny_skia::Pixmap::decode_png(&png).is_ok());
        }
        // Sizes clamp.
        let c = &charts[0];
        assert!(c.svg(0, 0).contains("width=\"160\" height=\"120\""));
        let pm = c.pixmap(100_000, 10);
        assert_eq!((pm.width(), pm.height()), (MAX_SIDE, MIN_SIZE.1));
    }

    #[test]
    fn nan_and_inf_are_skipped() {
        let mut c = line_chart();
        c.series[0].points[3].1 = f64::NAN;
        c.series[0].points[7].0 = f64::INFINITY;
        c.series[1].points.push((f64::NEG_INFINITY, f64::NAN));
        c.series[0].band[5].2 = f64::NAN;
        c.series.push(Series::new("one", vec![(2.0, 0.5)]));
        c.x_range = Some((f64::NAN, 3.0));
        c.y_range = Some((0.0, f64::INFINITY));
        let chart = Chart::Line(c);
        let svg = chart.svg(W, H);
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
        assert!(!svg.contains(">no data</text>"));
        assert!(svg.contains(">one</text>"));
        // The one-point series draws a marker.
        let items = chart.items(W, H);
        let one = Rgba::parse(PALETTE[3]);
        assert!(items.iter().any(|it| matches!(it,
            Item::Shape { class: Some("marker"), style, .. } if style.fill == Some(one))));
        assert!(chart.png(W, H).is_ok());
        // Bars with NaN values are missing, not drawn.
        let mut b = bar_chart();
        b.series[0].values[1] = Some((f64::NAN, 0.1));
        b.series[1].values[0] = Some((0.5, f64::NAN));
        b.series[1].values.truncate(1);
        b.y_range = Some((f64::NAN, 1.0));
        let svg = Chart::Bar(b).svg(W, H);
        assert_eq!(svg.matches("<rect class=\"bar\"").count(), 3);
        assert_eq!(svg.matches(">n/a</text>").count(), 3);
        assert!(!svg.contains("NaN"));
    }

    #[test]
    fn extreme_values_never_panic() {
        let values = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            1e-320,
            1e300,
            -1e300,
            f64::MAX,
            f64::MIN,
            f64::NAN,
            f64::INFINITY,
        ];
        let mut points = Vec::new();
        for &x in &values {
            for &y in &values {
                points.push((x, y));
            }
        }
        let ranges = [
            None,
            Some((0.0, 0.0)),
            Some((1.0, -1.0)),
            Some((f64::MIN, f64::MAX)),
            Some((0.0, 10.0)),
        ];
        for log_y in [false, true] {
            for (i, &r) in ranges.iter().enumerate() {
                let chart = Chart::Line(LineChart {
                    title: "x".repeat(i * 40),
                    x_label: "x".into(),
                    y_label: "y".repeat(i * 30),
                    series: vec![
                        Series::new("all", points.clone()).with_markers(),
                        Series::new("band", vec![])
                            .with_band(values.iter().map(|&v| (v, v, v * 2.0)).collect()),
                    ],
                    x_range: r,
                    y_range: ranges[(i + 2) % ranges.len()],
                    log_y,
                });
                for (w, h) in [(800, 500), (1, 1), (160, 2000)] {
                    let svg = chart.svg(w, h);
                    assert!(!svg.contains("NaN") && !svg.contains("inf"), "{svg}");
                    let _ = chart.pixmap(w, h);
                }
                let bars = Chart::Bar(BarChart {
                    title: "b".into(),
                    y_label: String::new(),
                    categories: (0..values.len()).map(|i| "c".repeat(i * 9)).collect(),
                    series: vec![BarSeries::new(
                        "v",
                        values.iter().map(|&v| Some((v, v))).collect(),
                    )],
                    y_range: r,
                });
                let svg = bars.svg(800, 500);
                assert!(!svg.contains("NaN") && !svg.contains("inf"), "{svg}");
                let _ = bars.pixmap(300, 200);
            }
        }
    }

    #[test]
    fn fixed_ranges_clip_data_to_the_plot() {
        let mut c = line_chart();
        c.x_range = Some((2.0, 6.0));
        c.y_range = Some((0.2, 0.6));
        let items = Chart::Line(c).items(W, H);
        let frame = items
            .iter()
            .find_map(|it| match it {
                Item::Shape {
                    class: Some("frame"),
                    geoms,
                    ..
                } => match geoms.as_slice() {
                    [Geom::Rect { x, y, w, h }] => Some([*x, *y, x + w, y + h]),
                    _ => None,
                },
                _ => None,
            })
            .expect("frame");
        for it in &items {
            if let Item::Shape {
                class: Some("line" | "band" | "line faint"),
                geoms,
                ..
            } = it
            {
                for g in geoms {
                    if let Geom::Poly { pts, .. } = g {
                        for &(x, y) in pts {
                            assert!(x >= frame[0] - 1.0 && x <= frame[2] + 1.0, "{x}");
                            assert!(y >= frame[1] - 1.0 && y <= frame[3] + 1.0, "{y}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn long_category_labels_wrap_or_shorten() {
        assert_eq!(wrap2("short", 10), ["short"]);
        assert_eq!(wrap2("ocp/sort-goals-24", 10), ["ocp/sort-", "goals-24"]);
        assert_eq!(
            wrap2("abcdefghijkl", 5),
            ["abcde", "fghijkl"].map(|s| fit_middle(s, 5))
        );
        assert_eq!(fit_middle("fghijkl", 5), "f...l");
        assert_eq!(
            wrap2("clutter/dense-packing-with-walls", 12),
            ["clutter/", "dense...alls"]
        );
        let cats: Vec<String> = (0..12)
            .map(|i| format!("family-{i}/a-rather-long-task-name-{i}"))
            .collect();
        let chart = Chart::Bar(BarChart {
            categories: cats,
            series: vec![BarSeries::new(
                "s",
                (0..12).map(|i| Some((i as f64, 0.0))).collect(),
            )],
            ..Default::default()
        });
        let items = chart.items(W, H);
        // Category labels (centred texts below the plot) must not overlap horizontally.
        let mut rows: std::collections::BTreeMap<i64, Vec<(f64, f64)>> = Default::default();
        for it in &items {
            if let Item::Text {
                x,
                y,
                k,
                anchor: Anchor::Middle,
                text,
                ..
            } = it
            {
                let w = text_w(text, *k);
                rows.entry(y.round() as i64)
                    .or_default()
                    .push((x - w / 2.0, x + w / 2.0));
            }
        }
        for spans in rows.values_mut() {
            spans.sort_by(|a, b| a.0.total_cmp(&b.0));
            for w in spans.windows(2) {
                assert!(w[0].1 < w[1].0, "overlap {w:?}");
            }
        }
    }

    #[test]
    fn legend_avoids_data_or_moves_right() {
        // Data in the top-right corner: the legend goes elsewhere inside.
        let c = Chart::Line(LineChart {
            series: vec![Series::new("up", vec![(0.0, 0.0), (1.0, 1.0)])],
            ..Default::default()
        });
        let items = c.items(W, H);
        let legend = items
            .iter()
            .find_map(|it| match it {
                Item::Shape {
                    class: Some("legend-box"),
                    geoms,
                    ..
                } => match geoms.as_slice() {
                    [Geom::Rect { x, y, .. }] => Some((*x, *y)),
                    _ => None,
                },
                _ => None,
            })
            .expect("legend");
        assert!(legend.0 < W as f64 / 2.0, "legend at {legend:?}");
        // Horizontal lines everywhere: a column on the right.
        let c = Chart::Line(LineChart {
            series: (0..10)
                .map(|i| Series::new(format!("s{i}"), vec![(0.0, i as f64), (1.0, i as f64)]))
                .collect(),
            ..Default::default()
        });
        let svg = c.svg(W, H);
        assert!(svg.contains(">s9</text>"));
        // More entries than rows: the rest are counted.
        let c = Chart::Line(LineChart {
            series: (0..60)
                .map(|i| Series::new(format!("s{i}"), vec![(0.0, i as f64), (1.0, i as f64)]))
                .collect(),
            ..Default::default()
        });
        let svg = c.svg(W, H);
        assert!(svg.contains(" more)</text>"), "{svg}");
        assert!(!svg.contains(">s59</text>"));
    }

    #[test]
    fn write_files_writes_svg_and_png() {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let dir = std::env::temp_dir().join(format!("corral-chart-{}-{nanos}", std::process::id()));
        Chart::Bar(bar_chart())
            .write_files(&dir, "bars", W, H)
            .expect("written");
        let svg = std::fs::read_to_string(dir.join("bars.svg")).expect("svg");
        assert!(svg.starts_with("<svg"));
        let png = std::fs::read(dir.join("bars.png")).expect("png");
        assert!(tiny_skia::Pixmap::decode_png(&png).is_ok());
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Writes sample charts for looking at: `CORRAL_CHART_SAMPLES=/tmp/chart-samples`.
    #[test]
    fn samples() {
        let Some(dir) = std::env::var_os("CORRAL_CHART_SAMPLES") else {
            return;
        };
        let dir = std::path::PathBuf::from(dir);
        for (name, chart) in sample_charts() {
            chart.write_files(&dir, name, W, H).expect("sample written");
        }
        for (name, chart, w, h) in stress_charts() {
            chart.write_files(&dir, name, w, h).expect("sample written");
        }
    }

    fn stress_charts() -> Vec<(&'static str, Chart, u32, u32)> {
        let cats: Vec<String> = (0..12)
            .map(|i| format!("family-{i}/a-rather-long-task-name-{i}"))
            .collect();
        let many = Chart::Bar(BarChart {
            title: "Twelve tasks, four planners, negative values and no fixed range".into(),
            y_label: "improvement over baseline (%)".into(),
            categories: cats,
            series: (0..4)
                .map(|s| {
                    BarSeries::new(
                        format!("planner-{s}"),
                        (0..12)
                            .map(|i| {
                                if (i + s) % 7 == 3 {
                                    None
                                } else {
                                    Some((((i * 7 + s * 13) % 23) as f64 - 6.0, 1.5))
                                }
                            })
                            .collect(),
                    )
                })
                .collect(),
            y_range: None,
        });
        let wide_log = Chart::Line(LineChart {
            title: "Wide log range".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![
                Series::new(
                    "a",
                    (0..=18).map(|i| (i as f64, 10f64.powi(i - 9))).collect(),
                ),
                Series::new("single point", vec![(9.0, 1e3)]),
            ],
            log_y: true,
            ..Default::default()
        });
        let legend_many = Chart::Line(LineChart {
            title: "Many series".into(),
            x_label: "step".into(),
            y_label: "value".into(),
            series: (0..12)
                .map(|i| {
                    Series::new(
                        format!("series number {i}"),
                        (0..50)
                            .map(|x| (x as f64, (x as f64 * 0.1 + i as f64).sin() + i as f64 * 0.3))
                            .collect(),
                    )
                })
                .collect(),
            ..Default::default()
        });
        let mut small_line = sample_charts().remove(0).1;
        if let Chart::Line(c) = &mut small_line {
            c.title = "Small".into();
        }
        let big_bars = sample_charts().remove(1).1;
        vec![
            ("stress-bars-many", many, W, H),
            ("stress-log-wide", wide_log, W, H),
            ("stress-legend-many", legend_many, W, H),
            ("stress-small", small_line, 400, 250),
            ("stress-big-bars", big_bars, 1600, 1000),
        ]
    }

    fn sample_charts() -> Vec<(&'static str, Chart)> {
        let xs: Vec<f64> = (0..=60).map(|i| i as f64).collect();
        let mut series = Vec::new();
        for (i, (name, rate)) in [("rrt-push", 8.0), ("mcts", 15.0), ("greedy", 30.0)]
            .iter()
            .enumerate()
        {
            let color = PALETTE[i];
            for run in 0..5 {
                let r = rate * (0.7 + 0.15 * run as f64);
                series.push(
                    Series::new(
                        format!("{name} run {run}"),
                        xs.iter().map(|&x| (x, 1.0 - (-x / r).exp())).collect(),
                    )
                    .with_color(color)
                    .as_faint(),
                );
            }
            series.push(
                Series::new(
                    *name,
                    xs.iter().map(|&x| (x, 1.0 - (-x / rate).exp())).collect(),
                )
                .with_color(color)
                .with_band(
                    xs.iter()
                        .map(|&x| {
                            let y = 1.0 - (-x / rate).exp();
                            (
                                x,
                                (y - 0.1 * y * (1.0 - y) * 4.0).max(0.0),
                                (y + 0.1 * y * (1.0 - y) * 4.0).min(1.0),
                            )
                        })
                        .collect(),
                ),
            );
        }
        let line = Chart::Line(LineChart {
            title: "Success rate over planning time (sort-goals-24, 20 seeds)".into(),
            x_label: "planning time (s)".into(),
            y_label: "fraction solved".into(),
            series,
            x_range: None,
            y_range: Some((0.0, 1.0)),
            log_y: false,
        });
        let bars = Chart::Bar(BarChart {
            title: "Success rate per task".into(),
            y_label: "success rate".into(),
            categories: vec![
                "test/sort-4".into(),
                "ocp/sort-goals-24".into(),
                "ocp/params-32".into(),
                "clutter/dense-packing-with-walls".into(),
                "corridor".into(),
            ],
            series: vec![
                BarSeries::new(
                    "rrt-push",
                    vec![
                        Some((1.0, 0.0)),
                        Some((0.85, 0.06)),
                        Some((0.7, 0.08)),
                        Some((0.4, 0.1)),
                        Some((0.9, 0.05)),
                    ],
                ),
                BarSeries::new(
                    "mcts",
                    vec![
                        Some((0.95, 0.03)),
                        Some((0.8, 0.07)),
                        None,
                        Some((0.3, 0.09)),
                        Some((0.75, 0.06)),
                    ],
                ),
                BarSeries::new(
                    "greedy",
                    vec![
                        Some((0.9, 0.05)),
                        Some((0.5, 0.1)),
                        Some((0.35, 0.1)),
                        Some((0.1, 0.05)),
                        Some((0.6, 0.08)),
                    ],
                ),
            ],
            y_range: Some((0.0, 1.0)),
        });
        let log = Chart::Line(LineChart {
            title: "Nodes expanded".into(),
            x_label: "number of objects".into(),
            y_label: "nodes (log)".into(),
            series: vec![
                Series::new(
                    "rrt-push",
                    vec![
                        (4.0, 30.0),
                        (8.0, 210.0),
                        (16.0, 2400.0),
                        (24.0, 15000.0),
                        (32.0, 90000.0),
                    ],
                )
                .with_markers(),
                Series::new(
                    "mcts",
                    vec![
                        (4.0, 120.0),
                        (8.0, 600.0),
                        (16.0, 3100.0),
                        (24.0, 9000.0),
                        (32.0, 21000.0),
                    ],
                )
                .with_markers(),
                Series::new(
                    "greedy",
                    vec![
                        (4.0, 4.0),
                        (8.0, 9.0),
                        (16.0, 20.0),
                        (24.0, f64::NAN),
                        (32.0, 55.0),
                    ],
                )
                .with_markers(),
            ],
            log_y: true,
            ..Default::default()
        });
        let empty = Chart::Line(LineChart {
            title: "Nothing yet".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            ..Default::default()
        });
        vec![
            ("line-bands", line),
            ("bars", bars),
            ("log-y", log),
            ("empty", empty),
        ]
    }
}
