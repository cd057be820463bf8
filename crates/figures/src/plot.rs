//! A small plot description and its rendering to PNG and SVG with plotters
//! (text in the bundled DejaVu Sans through ab_glyph: no system fonts).

use crate::FigureError;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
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

/// Renders `plot` to `stem.png` and `stem.svg`; returns the files.
pub fn render(plot: &Plot, stem: &Path) -> Result<Vec<PathBuf>, FigureError> {
    register_font();
    let ((x0, x1), (y0, y1)) = plot.ranges().ok_or_else(|| FigureError::Draw {
        path: stem.to_owned(),
        message: "nothing to draw".into(),
    })?;
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let size = (900, 640);
    let err = |path: &Path| {
        let path = path.to_owned();
        move |e: String| FigureError::Draw {
            path: path.clone(),
            message: e,
        }
    };
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        dispatch(&root, plot, (x0, x1), (y0, y1)).map_err(err(&png))?;
        root.present().map_err(|e| err(&png)(e.to_string()))?;
    }
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        dispatch(&root, plot, (x0, x1), (y0, y1)).map_err(err(&svg))?;
        root.present().map_err(|e| err(&svg)(e.to_string()))?;
    }
    Ok(vec![png, svg])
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
        chart
            .draw_series(
                pts.iter()
                    .map(|&(x, y, _)| Circle::new((x, y), 4, c.filled())),
            )
            .map_err(e)?
            .label(s.label.as_str())
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()));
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

/// Tick labels: plain for moderate numbers, `1e-5` style otherwise.
fn tick(v: f64) -> String {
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
