//! A small plot description and its rendering to PNG and SVG with plotters
//! (text in the bundled DejaVu Sans through ab_glyph: no system fonts).
//!
//! Labels, titles and legend texts use the markup of [`crate::text`]
//! (`σ_y`, `d_s^2`). Axes, ticks, markers, lines and the legend are painted
//! by [`crate::paint`]; [`crate::export`] writes the same plot as CSV and a
//! matplotlib script.

use crate::FigureError;
use crate::paint;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Registers the bundled font with plotters (once).
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_err() {
            panic!("the bundled DejaVuSans.ttf is a valid font");
        }
    });
}

/// Colours of the series, in order: Okabe & Ito's colour-blind-safe palette
/// (blue, vermillion, bluish green, orange, reddish purple, sky blue, black,
/// yellow).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(230, 159, 0),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
];

/// The colour of flagged fits (and of lines without a colour index: black).
pub const FLAGGED_GREY: RGBColor = RGBColor(150, 150, 150);

/// The colour of a colour index (`None`: black).
pub fn color_of(c: Option<usize>) -> RGBColor {
    c.map_or(BLACK, |i| PALETTE[i % PALETTE.len()])
}

/// Opacity of marker fills and error bars, so that overlapping markers stay
/// visible.
pub const MARKER_ALPHA: f64 = 0.6;

/// Points `(x, y, y_err)`.
pub type Points = Vec<(f64, f64, f64)>;

/// Markers with optional vertical error bars, in one colour and shape, with
/// a legend entry.
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Index into [`PALETTE`]; the shape follows it ([`Shape::of`]).
    pub color: usize,
    /// `(x, y, y_err)`.
    pub points: Vec<(f64, f64, f64)>,
}

/// How a line is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Stroke {
    /// Solid.
    #[default]
    Solid,
    /// Long dashes.
    Dashed,
    /// Short dashes.
    Dotted,
}

/// What a line is, for the `kind` column of the CSV.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineKind {
    /// A model fitted to the data.
    #[default]
    Fit,
    /// A law with given or fitted constants drawn for comparison.
    Law,
    /// A guide to the eye (a reference value, a slope).
    Guide,
    /// A measured time series drawn as a line (a creep curve, a start-up).
    Trace,
}

impl LineKind {
    /// The `kind` column's value.
    pub fn as_str(self) -> &'static str {
        match self {
            LineKind::Fit => "fit",
            LineKind::Law => "law",
            LineKind::Guide => "guide",
            LineKind::Trace => "trace",
        }
    }
}

/// A line (a fitted model, a law, a guide).
#[derive(Debug, Clone, Default)]
pub struct Line {
    /// Legend text (`None`: no legend entry of its own).
    pub label: Option<String>,
    /// Index into [`PALETTE`], or `None` for black.
    pub color: Option<usize>,
    /// Solid or dashed.
    pub stroke: Stroke,
    /// The points.
    pub points: Vec<(f64, f64)>,
    /// Its name in the CSV (empty: the label, else `line k`).
    pub name: String,
    /// Fit, law or guide.
    pub kind: LineKind,
    /// Why the fit is not to be trusted: such a line is drawn dashed grey
    /// and its legend text (or the key of flagged fits) says so.
    pub flag: Option<String>,
}

/// A legend entry for a line style (a black sample line); listed only when
/// a line without a legend entry of its own is drawn in that style.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Key {
    /// Legend text.
    pub label: String,
    /// The style it explains.
    pub stroke: Stroke,
}

/// A panel under the plot with the residuals of its fits.
#[derive(Debug, Clone, Default)]
pub struct Residuals {
    /// y-axis label.
    pub y_label: String,
    /// The residuals, one series per data series (same label and colour).
    pub series: Vec<Series>,
}

/// A whole figure.
#[derive(Debug, Clone, Default)]
pub struct Plot {
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Logarithmic x axis.
    pub x_log: bool,
    /// Logarithmic y axis.
    pub y_log: bool,
    /// The data.
    pub series: Vec<Series>,
    /// The lines.
    pub lines: Vec<Line>,
    /// Legend entries for line styles.
    pub keys: Vec<Key>,
    /// An optional residual panel (drawn when it holds points).
    pub residuals: Option<Residuals>,
}

/// Text of the key for flagged fits.
pub const FLAGGED_KEY: &str = "flagged fit (see its legend entry)";

impl Plot {
    /// Whether a point can be drawn on this plot's axes.
    pub fn drawable(&self, x: f64, y: f64) -> bool {
        x.is_finite() && y.is_finite() && (!self.x_log || x > 0.0) && (!self.y_log || y > 0.0)
    }

    /// The data points that are drawn, per series.
    pub fn drawn_points(&self, s: &Series) -> Vec<(f64, f64, f64)> {
        s.points
            .iter()
            .copied()
            .filter(|p| self.drawable(p.0, p.1))
            .collect()
    }

    /// The x range of the drawn data (`None` without data).
    pub fn data_x_range(&self) -> Option<(f64, f64)> {
        let xs: Vec<f64> = self
            .series
            .iter()
            .flat_map(|s| self.drawn_points(s).into_iter().map(|p| p.0))
            .collect();
        span(&xs, self.x_log)
    }

    /// A line's drawn points: those on the axes, within the x range of the
    /// data and the y range of the axis (a plot without data keeps the
    /// whole line).
    pub fn drawn_line(&self, l: &Line) -> Vec<(f64, f64)> {
        let x_range = self.data_x_range();
        let y_range = self.ranges().map(|r| r.1);
        let within = |v: f64, r: Option<(f64, f64)>| {
            r.is_none_or(|(lo, hi)| {
                let tol = 1e-9 * (hi - lo).abs().max(hi.abs());
                v >= lo - tol && v <= hi + tol
            })
        };
        l.points
            .iter()
            .copied()
            .filter(|&(x, y)| self.drawable(x, y) && within(x, x_range) && within(y, y_range))
            .collect()
    }

    /// The keys that explain a drawn line, plus the flagged-fit key when a
    /// flagged line without its own legend text is drawn.
    pub fn drawn_keys(&self) -> Vec<Key> {
        let unlabelled: Vec<&Line> = self
            .lines
            .iter()
            .filter(|l| l.label.is_none() && self.drawn_line(l).len() >= 2)
            .collect();
        let mut keys: Vec<Key> = self
            .keys
            .iter()
            .filter(|k| {
                unlabelled
                    .iter()
                    .any(|l| l.flag.is_none() && l.stroke == k.stroke)
            })
            .cloned()
            .collect();
        if unlabelled.iter().any(|l| l.flag.is_some()) {
            keys.push(Key {
                label: FLAGGED_KEY.into(),
                stroke: Stroke::Dashed,
            });
        }
        keys
    }

    /// The residual series that are drawn (none without a panel).
    pub fn drawn_residuals(&self) -> Vec<(&Series, Points)> {
        self.residuals
            .iter()
            .flat_map(|r| &r.series)
            .map(|s| {
                let pts = s
                    .points
                    .iter()
                    .copied()
                    .filter(|p| p.0.is_finite() && p.1.is_finite() && (!self.x_log || p.0 > 0.0))
                    .collect::<Vec<_>>();
                (s, pts)
            })
            .filter(|(_, p)| !p.is_empty())
            .collect()
    }

    /// The axis ranges: the drawn data (with error bars), padded (lines
    /// only when there is no data; they are cut to these ranges); on log
    /// axes only positive values count.
    pub(crate) fn ranges(&self) -> Option<((f64, f64), (f64, f64))> {
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        for s in &self.series {
            for (x, y, e) in self.drawn_points(s) {
                xs.push(x);
                ys.push(y);
                if e.is_finite() && e > 0.0 {
                    ys.push(y + e);
                    if !self.y_log || y - e > y / 10.0 {
                        ys.push(y - e);
                    }
                }
            }
        }
        if xs.is_empty() {
            for l in &self.lines {
                for &(x, y) in &l.points {
                    if self.drawable(x, y) {
                        xs.push(x);
                        ys.push(y);
                    }
                }
            }
        }
        let x = pad(span(&xs, self.x_log)?, self.x_log);
        let y = pad(span(&ys, self.y_log)?, self.y_log);
        Some((x, y))
    }
}

pub(crate) fn span(v: &[f64], log: bool) -> Option<(f64, f64)> {
    let ok: Vec<f64> = v
        .iter()
        .copied()
        .filter(|x| x.is_finite() && (!log || *x > 0.0))
        .collect();
    let lo = ok.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = ok.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo <= hi).then_some((lo, hi))
}

pub(crate) fn pad((lo, hi): (f64, f64), log: bool) -> (f64, f64) {
    if log {
        let (a, b) = (lo.log10(), hi.log10());
        let m = ((b - a) * 0.06).max(0.12);
        (10f64.powf(a - m), 10f64.powf(b + m))
    } else {
        let m = ((hi - lo) * 0.06).max(1e-3 * hi.abs().max(1e-12));
        (lo - m, hi + m)
    }
}

/// Something that paints itself on a drawing area of any backend.
pub trait Paint {
    /// Paints on `root` (which it may fill); `raster` is true for the PNG
    /// (anti-aliased lines, plotters' raster text placement), false for
    /// SVG. plotters' messages as errors.
    fn paint<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        raster: bool,
    ) -> Result<(), String>;
}

/// Which files [`render_paint`] writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Formats {
    /// `stem.png` and `stem.svg`.
    PngSvg,
    /// `stem.png` only.
    Png,
}

/// Paints `what` into `stem.png` (and `stem.svg`) of `size` pixels; returns
/// the files.
pub fn render_paint(
    what: &impl Paint,
    stem: &Path,
    size: (u32, u32),
    formats: Formats,
) -> Result<Vec<PathBuf>, FigureError> {
    register_font();
    let err = |path: &Path| {
        let path = path.to_owned();
        move |e: String| FigureError::Draw {
            path: path.clone(),
            message: e,
        }
    };
    let png = stem.with_extension("png");
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        what.paint(&root, true).map_err(err(&png))?;
        root.present().map_err(|e| err(&png)(e.to_string()))?;
    }
    if formats == Formats::Png {
        return Ok(vec![png]);
    }
    let svg = stem.with_extension("svg");
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        what.paint(&root, false).map_err(err(&svg))?;
        root.present().map_err(|e| err(&svg)(e.to_string()))?;
    }
    Ok(vec![png, svg])
}

/// A plot with its axis ranges worked out.
pub(crate) struct Ranged<'a> {
    pub(crate) plot: &'a Plot,
    pub(crate) x: (f64, f64),
    pub(crate) y: (f64, f64),
}

impl<'a> Ranged<'a> {
    fn new(plot: &'a Plot, stem: &Path) -> Result<Ranged<'a>, FigureError> {
        let (x, y) = plot.ranges().ok_or_else(|| FigureError::Draw {
            path: stem.to_owned(),
            message: format!("nothing to draw in \"{}\"", plot.title),
        })?;
        Ok(Ranged { plot, x, y })
    }
}

impl Paint for Ranged<'_> {
    fn paint<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        raster: bool,
    ) -> Result<(), String> {
        paint::plot(root, self, raster, true)
    }
}

/// Size of a single figure, in pixels, without and with a residual panel.
pub const SIZE: (u32, u32) = (900, 640);
/// Height added by a residual panel.
pub const RESIDUAL_HEIGHT: u32 = 200;

/// Renders `plot` to `stem.png` and `stem.svg`; returns the files.
pub fn render(plot: &Plot, stem: &Path) -> Result<Vec<PathBuf>, FigureError> {
    let extra = if plot.drawn_residuals().is_empty() {
        0
    } else {
        RESIDUAL_HEIGHT
    };
    render_paint(
        &Ranged::new(plot, stem)?,
        stem,
        (SIZE.0, SIZE.1 + extra),
        Formats::PngSvg,
    )
}

/// Panels side by side under one title.
struct Panels<'a> {
    title: &'a str,
    panels: Vec<Ranged<'a>>,
}

impl Paint for Panels<'_> {
    fn paint<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        raster: bool,
    ) -> Result<(), String> {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (w, _) = root.dim_in_pixel();
        let font = crate::text::Font { size: 26.0, raster };
        crate::text::draw(
            root,
            self.title,
            (f64::from(w) / 2.0, 30.0),
            &font,
            crate::text::Direction::Horizontal,
            crate::text::Align::Middle,
            BLACK,
        )?;
        let area = root.split_vertically(40).1;
        for (cell, p) in area
            .split_evenly((1, self.panels.len()))
            .iter()
            .zip(&self.panels)
        {
            paint::plot(cell, p, raster, false)?;
        }
        Ok(())
    }
}

/// Renders `panels` side by side (each `panel_size` pixels, plus a title
/// line) to `stem.png` and `stem.svg`; returns the files.
pub fn render_panels(
    title: &str,
    panels: &[Plot],
    panel_size: (u32, u32),
    stem: &Path,
) -> Result<Vec<PathBuf>, FigureError> {
    let panels = panels
        .iter()
        .map(|p| Ranged::new(p, stem))
        .collect::<Result<Vec<_>, _>>()?;
    let size = (panel_size.0 * panels.len() as u32, panel_size.1 + 40);
    render_paint(&Panels { title, panels }, stem, size, Formats::PngSvg)
}

/// Marker shapes, in order: a series' shape follows its colour index, so
/// that series differ in shape as well as colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// Filled circle.
    Circle,
    /// Filled square.
    Square,
    /// Filled triangle, point up.
    TriangleUp,
    /// Filled diamond.
    Diamond,
    /// Filled triangle, point down.
    TriangleDown,
    /// Filled pentagon.
    Pentagon,
}

impl Shape {
    /// The shapes in order.
    pub const ALL: [Shape; 6] = [
        Shape::Circle,
        Shape::Square,
        Shape::TriangleUp,
        Shape::Diamond,
        Shape::TriangleDown,
        Shape::Pentagon,
    ];

    /// The shape of the series of colour index `color`.
    pub fn of(color: usize) -> Shape {
        Shape::ALL[color % Shape::ALL.len()]
    }

    /// The matplotlib marker of the same shape.
    pub fn matplotlib(self) -> &'static str {
        match self {
            Shape::Circle => "o",
            Shape::Square => "s",
            Shape::TriangleUp => "^",
            Shape::Diamond => "D",
            Shape::TriangleDown => "v",
            Shape::Pentagon => "p",
        }
    }

    /// The outline, in pixels around the marker's point (about 11 across).
    pub(crate) fn vertices(self) -> Vec<(i32, i32)> {
        let ring = |n: u32, r: f64, phase: f64| -> Vec<(i32, i32)> {
            (0..n)
                .map(|k| {
                    let a = phase + std::f64::consts::TAU * f64::from(k) / f64::from(n);
                    ((r * a.cos()).round() as i32, (r * a.sin()).round() as i32)
                })
                .collect()
        };
        let up = -std::f64::consts::FRAC_PI_2;
        match self {
            Shape::Circle => ring(20, 5.0, 0.0),
            Shape::Square => vec![(-4, -4), (4, -4), (4, 4), (-4, 4)],
            Shape::TriangleUp => vec![(0, -6), (6, 4), (-6, 4)],
            Shape::Diamond => vec![(0, -6), (5, 0), (0, 6), (-5, 0)],
            Shape::TriangleDown => vec![(0, 6), (6, -4), (-6, -4)],
            Shape::Pentagon => ring(5, 5.5, up),
        }
    }
}

/// Tick labels of panels drawn with plotters' own mesh: plain for moderate
/// numbers, `1e-5` style otherwise.
pub(crate) fn tick(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if (1e-2..1e4).contains(&a) {
        let s = format!("{v:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_owned()
    } else {
        let s = format!("{v:.1e}");
        s.replace(".0e", "e")
    }
}
