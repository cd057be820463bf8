//! A small plot description and its rendering to PNG and SVG with plotters
//! (text in the bundled DejaVu Sans through ab_glyph: no system fonts).

use crate::FigureError;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::element::ComposedElement;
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

/// Colours of the series, in order (the "tab10" palette).
pub const PALETTE: [RGBColor; 10] = [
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

/// Markers with optional vertical error bars, in one colour, with a legend entry.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Index into [`PALETTE`].
    pub color: usize,
    /// `(x, y, y_err)`.
    pub points: Vec<(f64, f64, f64)>,
}

/// How a line is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stroke {
    /// Solid.
    Solid,
    /// Dashed.
    Dashed,
}

/// A line (a fitted model, a law, a guide).
#[derive(Debug, Clone)]
pub struct Line {
    /// Legend text (`None`: no legend entry).
    pub label: Option<String>,
    /// Index into [`PALETTE`], or `None` for black.
    pub color: Option<usize>,
    /// Solid or dashed.
    pub stroke: Stroke,
    /// The points.
    pub points: Vec<(f64, f64)>,
}

/// A whole figure.
#[derive(Debug, Clone)]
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
}

impl Plot {
    /// The axis ranges: all data (with error bars) and lines, padded; on log
    /// axes only positive values count.
    fn ranges(&self) -> Option<((f64, f64), (f64, f64))> {
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        for s in &self.series {
            for &(x, y, e) in &s.points {
                xs.push(x);
                ys.push(y);
                if e.is_finite() && e > 0.0 {
                    ys.push(y + e);
                    if !self.y_log {
                        ys.push(y - e);
                    }
                }
            }
        }
        if xs.is_empty() {
            // Lines only: they set both ranges.
            for l in &self.lines {
                for &(x, y) in &l.points {
                    xs.push(x);
                    ys.push(y);
                }
            }
        }
        let (data_xmin, data_xmax) = span(&xs, self.x_log)?;
        // Lines count only within the data's x range (a fit may run to
        // extreme values outside it).
        for l in &self.lines {
            for &(x, y) in &l.points {
                if x >= data_xmin && x <= data_xmax {
                    ys.push(y);
                }
            }
        }
        let x = pad(span(&xs, self.x_log)?, self.x_log);
        let y = pad(span(&ys, self.y_log)?, self.y_log);
        Some((x, y))
    }
}

/// A corner of the plot area, for the legend.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Corner {
    UpperLeft,
    UpperRight,
    LowerRight,
    LowerLeft,
}

impl Corner {
    fn position(self) -> SeriesLabelPosition {
        match self {
            Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
            Corner::UpperRight => SeriesLabelPosition::UpperRight,
            Corner::LowerRight => SeriesLabelPosition::LowerRight,
            Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
        }
    }
}

impl Plot {
    /// The corner whose box (40 % of the width, 40 % of the height) holds
    /// the fewest data points and line points, so that the legend hides as
    /// little as possible; ties go to the upper left, then clockwise.
    fn emptiest_corner(&self, x: (f64, f64), y: (f64, f64)) -> Corner {
        let unit = |v: f64, (lo, hi): (f64, f64), log: bool| {
            if log {
                (v.log10() - lo.log10()) / (hi.log10() - lo.log10())
            } else {
                (v - lo) / (hi - lo)
            }
        };
        let points = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|&(px, py, _)| (px, py)))
            .chain(self.lines.iter().flat_map(|l| l.points.iter().copied()));
        let mut count = [0usize; 4];
        for (px, py) in points {
            let (u, v) = (unit(px, x, self.x_log), unit(py, y, self.y_log));
            if !(u.is_finite() && v.is_finite() && (0.0..=1.0).contains(&u)) {
                continue;
            }
            let (left, right, low, high) = (u < 0.4, u > 0.6, v < 0.4, v > 0.6);
            count[0] += usize::from(left && high);
            count[1] += usize::from(right && high);
            count[2] += usize::from(right && low);
            count[3] += usize::from(left && low);
        }
        let corners = [
            Corner::UpperLeft,
            Corner::UpperRight,
            Corner::LowerRight,
            Corner::LowerLeft,
        ];
        let best = (0..4).min_by_key(|&k| count[k]).unwrap_or(0);
        corners[best]
    }
}

fn span(v: &[f64], log: bool) -> Option<(f64, f64)> {
    let ok: Vec<f64> = v
        .iter()
        .copied()
        .filter(|x| x.is_finite() && (!log || *x > 0.0))
        .collect();
    let lo = ok.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = ok.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo <= hi).then_some((lo, hi))
}

fn pad((lo, hi): (f64, f64), log: bool) -> (f64, f64) {
    if log {
        let (a, b) = (lo.log10(), hi.log10());
        let m = ((b - a) * 0.08).max(0.15);
        (10f64.powf(a - m), 10f64.powf(b + m))
    } else {
        let m = ((hi - lo) * 0.08).max(1e-3 * hi.abs().max(1e-12));
        (lo - m, hi + m)
    }
}

/// Something that paints itself on a drawing area of any backend.
pub trait Paint {
    /// Paints on `root` (which it may fill); plotters' messages as errors.
    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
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
        what.paint(&root).map_err(err(&png))?;
        root.present().map_err(|e| err(&png)(e.to_string()))?;
    }
    if formats == Formats::Png {
        return Ok(vec![png]);
    }
    let svg = stem.with_extension("svg");
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        what.paint(&root).map_err(err(&svg))?;
        root.present().map_err(|e| err(&svg)(e.to_string()))?;
    }
    Ok(vec![png, svg])
}

/// A plot with its axis ranges worked out.
struct Ranged<'a> {
    plot: &'a Plot,
    x: (f64, f64),
    y: (f64, f64),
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
    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        dispatch(root, self.plot, self.x, self.y)
    }
}

/// Renders `plot` to `stem.png` and `stem.svg`; returns the files.
pub fn render(plot: &Plot, stem: &Path) -> Result<Vec<PathBuf>, FigureError> {
    render_paint(&Ranged::new(plot, stem)?, stem, (900, 640), Formats::PngSvg)
}

/// Panels side by side under one title.
struct Panels<'a> {
    title: &'a str,
    panels: Vec<Ranged<'a>>,
}

impl Paint for Panels<'_> {
    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let area = root
            .titled(self.title, (FONT, 26))
            .map_err(|e| e.to_string())?;
        for (cell, p) in area
            .split_evenly((1, self.panels.len()))
            .iter()
            .zip(&self.panels)
        {
            p.paint(cell)?;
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

fn dispatch<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    plot: &Plot,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<(), String> {
    let legend = plot.emptiest_corner((x0, x1), (y0, y1)).position();
    match (plot.x_log, plot.y_log) {
        (true, true) => draw(
            root,
            plot,
            (x0..x1).log_scale(),
            (y0..y1).log_scale(),
            legend,
        ),
        (true, false) => draw(root, plot, (x0..x1).log_scale(), y0..y1, legend),
        (false, true) => draw(root, plot, x0..x1, (y0..y1).log_scale(), legend),
        (false, false) => draw(root, plot, x0..x1, y0..y1, legend),
    }
}

fn draw<DB, X, Y>(
    root: &DrawingArea<DB, Shift>,
    plot: &Plot,
    x: X,
    y: Y,
    legend: SeriesLabelPosition,
) -> Result<(), String>
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let e = |e: plotters::drawing::DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let mut chart = ChartBuilder::on(root)
        .caption(&plot.title, (FONT, 24))
        .margin(16)
        .x_label_area_size(52)
        .y_label_area_size(84)
        .build_cartesian_2d(x, y)
        .map_err(e)?;
    let x_fmt = |v: &f64| tick(*v);
    let y_fmt = |v: &f64| tick(*v);
    chart
        .configure_mesh()
        .x_desc(plot.x_label.as_str())
        .y_desc(plot.y_label.as_str())
        .axis_desc_style((FONT, 20))
        .label_style((FONT, 15))
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    let color = |c: Option<usize>| c.map_or(BLACK, |i| PALETTE[i % PALETTE.len()]);
    for l in &plot.lines {
        let style = color(l.color).stroke_width(2);
        let pts: Vec<(f64, f64)> = l
            .points
            .iter()
            .copied()
            .filter(|&(x, y)| {
                x.is_finite()
                    && y.is_finite()
                    && (!plot.x_log || x > 0.0)
                    && (!plot.y_log || y > 0.0)
            })
            .collect();
        let anno = if pts.len() < 2 {
            // A legend entry only (a line style explained once).
            if l.label.is_none() {
                continue;
            }
            chart
                .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                .map_err(e)?
        } else {
            match l.stroke {
                Stroke::Solid => chart.draw_series(LineSeries::new(pts, style)).map_err(e)?,
                Stroke::Dashed => chart
                    .draw_series(DashedLineSeries::new(pts, 8, 5, style))
                    .map_err(e)?,
            }
        };
        if let Some(label) = &l.label {
            let c = color(l.color);
            let dashed = l.stroke == Stroke::Dashed;
            anno.label(label.as_str()).legend(move |(x, y)| {
                let st = c.stroke_width(2);
                let (a, b) = if dashed {
                    ((0, 7), (12, 19))
                } else {
                    ((0, 19), (19, 19))
                };
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(a.0, 0), (a.1, 0)], st)
                    + PathElement::new(vec![(b.0, 0), (b.1, 0)], st)
            });
        }
    }
    for s in &plot.series {
        let c = color(Some(s.color));
        let ok = |x: f64, y: f64| {
            x.is_finite() && y.is_finite() && (!plot.x_log || x > 0.0) && (!plot.y_log || y > 0.0)
        };
        let pts: Vec<(f64, f64, f64)> = s.points.iter().copied().filter(|p| ok(p.0, p.1)).collect();
        chart
            .draw_series(
                pts.iter()
                    .filter(|p| p.2.is_finite() && p.2 > 0.0)
                    .map(|&(x, y, err)| {
                        let lo = if plot.y_log {
                            (y - err).max(y / 10.0)
                        } else {
                            y - err
                        };
                        ErrorBar::new_vertical(x, lo, y, y + err, c.stroke_width(1), 6)
                    }),
            )
            .map_err(e)?;
        let shape = Shape::of(s.color);
        chart
            .draw_series(pts.iter().map(|&(x, y, _)| marker((x, y), shape, c)))
            .map_err(e)?
            .label(s.label.as_str())
            .legend(move |(x, y)| marker((x + 10, y), shape, c));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .label_font((FONT, 14))
        .position(legend)
        .draw()
        .map_err(e)?;
    Ok(())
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
}

impl Shape {
    /// The shapes in order.
    pub const ALL: [Shape; 5] = [
        Shape::Circle,
        Shape::Square,
        Shape::TriangleUp,
        Shape::Diamond,
        Shape::TriangleDown,
    ];

    /// The shape of the series of colour index `color`.
    pub fn of(color: usize) -> Shape {
        Shape::ALL[color % Shape::ALL.len()]
    }
}

impl Shape {
    /// The outline, in pixels around the marker's point (about 10 across).
    fn vertices(self) -> Vec<(i32, i32)> {
        match self {
            Shape::Circle => (0..16)
                .map(|k| {
                    let a = std::f64::consts::TAU * f64::from(k) / 16.0;
                    (
                        (4.5 * a.cos()).round() as i32,
                        (4.5 * a.sin()).round() as i32,
                    )
                })
                .collect(),
            Shape::Square => vec![(-4, -4), (4, -4), (4, 4), (-4, 4)],
            Shape::TriangleUp => vec![(0, -6), (5, 4), (-5, 4)],
            Shape::Diamond => vec![(0, -6), (5, 0), (0, 6), (-5, 0)],
            Shape::TriangleDown => vec![(0, 6), (5, -4), (-5, -4)],
        }
    }
}

/// A filled marker with its outline.
pub type Marker<C, DB> = ComposedElement<C, DB, Polygon<(i32, i32)>, PathElement<(i32, i32)>>;

/// A marker of `shape` in `color` at `at`.
pub fn marker<C, DB: DrawingBackend>(at: C, shape: Shape, color: RGBColor) -> Marker<C, DB> {
    let v = shape.vertices();
    let mut outline = v.clone();
    outline.push(v[0]);
    EmptyElement::at(at)
        + Polygon::new(v, color.filled())
        + PathElement::new(outline, color.stroke_width(1))
}

/// Tick labels: plain for moderate numbers, `1e-5` style otherwise.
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

#[cfg(test)]
mod tests {
    use super::*;

    fn plot_with(points: Vec<(f64, f64, f64)>, x_log: bool, y_log: bool) -> Plot {
        Plot {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            x_log,
            y_log,
            series: vec![Series {
                label: "data".into(),
                color: 0,
                points,
            }],
            lines: Vec::new(),
        }
    }

    #[test]
    fn legend_goes_to_the_emptiest_corner() {
        // A rising log-log curve fills the lower left and the upper right.
        let rising: Vec<_> = (0..20)
            .map(|k| {
                let x = 10f64.powf(-5.0 + 0.2 * k as f64);
                (x, x * x, 0.0)
            })
            .collect();
        let p = plot_with(rising, true, true);
        let (x, y) = p.ranges().unwrap();
        assert_eq!(p.emptiest_corner(x, y), Corner::UpperLeft);
        // Points crowding the upper left push the legend elsewhere.
        let crowded: Vec<_> = (0..10)
            .map(|k| (0.1 + 0.01 * k as f64, 0.9 + 0.005 * k as f64, 0.0))
            .chain([(1.0, 0.0, 0.0)])
            .collect();
        let p = plot_with(crowded, false, false);
        let (x, y) = p.ranges().unwrap();
        assert_eq!(p.emptiest_corner(x, y), Corner::UpperRight);
    }
}
