//! Paints a [`Plot`]: frame, ticks (see [`crate::axes`]), error bars,
//! semi-transparent markers, lines (anti-aliased with sub-pixel positions
//! in the PNG, vector paths in the SVG, both clipped to the frame), the
//! legend in the corner where it hides the fewest points, and the optional
//! residual panel.

use crate::axes::{Scale, Tick, linear_ticks, log_ticks};
use crate::lines::polyline;
use crate::plot::{
    FLAGGED_GREY, MARKER_ALPHA, Plot, Points, Ranged, Series, Shape, Stroke, color_of,
};
use crate::text::{self, Align, Direction, Font};
use plotters::coord::Shift;
use plotters::prelude::*;

type Area<DB> = DrawingArea<DB, Shift>;
pub(crate) type Px = (f64, f64);

/// A rectangle in pixels: left, top, right, bottom.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rect {
    pub(crate) l: f64,
    pub(crate) t: f64,
    pub(crate) r: f64,
    pub(crate) b: f64,
}

impl Rect {
    fn contains(&self, (x, y): Px) -> bool {
        x >= self.l && x <= self.r && y >= self.t && y <= self.b
    }
}

const TICK_FONT: f64 = 15.0;
const LABEL_FONT: f64 = 19.0;
const LEGEND_FONT: f64 = 14.0;
const LEFT: f64 = 104.0;
const RIGHT: f64 = 24.0;
const TOP: f64 = 52.0;
const BOTTOM: f64 = 66.0;

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Paints `p` filling `area`; `single` for a figure of its own (larger
/// title), else a panel.
pub(crate) fn plot<DB: DrawingBackend>(
    area: &Area<DB>,
    p: &Ranged<'_>,
    raster: bool,
    single: bool,
) -> Result<(), String> {
    let plot = p.plot;
    if single {
        area.fill(&WHITE).map_err(err)?;
    }
    let (w, h) = area.dim_in_pixel();
    let (w, h) = (f64::from(w), f64::from(h));
    let residuals = plot.drawn_residuals();
    let title_size = if single { 22.0 } else { 18.0 };
    text::draw(
        area,
        &plot.title,
        (w / 2.0, 32.0),
        &Font {
            size: title_size,
            raster,
        },
        Direction::Horizontal,
        Align::Middle,
        BLACK,
    )?;
    let (main, res) = if residuals.is_empty() {
        (
            Rect {
                l: LEFT,
                t: TOP,
                r: w - RIGHT,
                b: h - BOTTOM,
            },
            None,
        )
    } else {
        let rb = h - BOTTOM;
        let rt = rb - (f64::from(crate::plot::RESIDUAL_HEIGHT) - 20.0);
        (
            Rect {
                l: LEFT,
                t: TOP,
                r: w - RIGHT,
                b: rt - 14.0,
            },
            Some(Rect {
                l: LEFT,
                t: rt,
                r: w - RIGHT,
                b: rb,
            }),
        )
    };
    let (mut main, mut res) = (main, res);
    let legend_size = legend_size(area, plot, raster);
    // Outside only when it is narrow enough to leave most of the width to
    // the plot, and not taller than the frame.
    let outside = legend_size.is_some_and(|size| {
        let (xs, ys) = scales(p, &main);
        size.0 < 0.3 * w
            && size.1 < main.b - main.t
            && best_corner(plot, &main, &xs, &ys, size).1 > 0
    });
    if let (true, Some((bw, _))) = (outside, legend_size) {
        // The legend would hide points: it goes to the right of the frame.
        main.r -= bw + 12.0;
        if let Some(r) = res.as_mut() {
            r.r = main.r;
        }
    }
    let xs = Scale {
        lo: p.x.0,
        hi: p.x.1,
        log: plot.x_log,
        p0: main.l,
        p1: main.r,
    };
    let ys = Scale {
        lo: p.y.0,
        hi: p.y.1,
        log: plot.y_log,
        p0: main.b,
        p1: main.t,
    };
    let data_x: Vec<f64> = plot
        .series
        .iter()
        .flat_map(|s| plot.drawn_points(s).into_iter().map(|q| q.0))
        .collect();
    let data_y: Vec<f64> = plot
        .series
        .iter()
        .flat_map(|s| plot.drawn_points(s).into_iter().map(|q| q.1))
        .collect();
    let x_ticks = ticks(&xs, &data_x);
    let y_ticks = ticks(&ys, &data_y);
    grid(area, &main, &xs, &ys, &x_ticks, &y_ticks)?;
    // Lines under the markers.
    for l in &plot.lines {
        let pts: Vec<Px> = plot
            .drawn_line(l)
            .into_iter()
            .map(|(x, y)| (xs.px(x), ys.px(y)))
            .collect();
        let (color, stroke) = match l.flag {
            Some(_) => (FLAGGED_GREY, Stroke::Dashed),
            None => (color_of(l.color), l.stroke),
        };
        polyline(area, &pts, color, stroke, &main, raster)?;
    }
    for s in &plot.series {
        markers(area, s, &plot.drawn_points(s), &xs, &ys, &main, plot.y_log)?;
    }
    frame(area, &main)?;
    axis_ticks(area, &main, &xs, &x_ticks, true, res.is_none(), raster)?;
    axis_ticks(area, &main, &ys, &y_ticks, false, true, raster)?;
    let label_font = Font {
        size: LABEL_FONT,
        raster,
    };
    let x_label_at = (main.l + main.r) / 2.0;
    text::draw(
        area,
        &plot.y_label,
        (26.0, (main.t + main.b) / 2.0),
        &label_font,
        Direction::Up,
        Align::Middle,
        BLACK,
    )?;
    if let (Some(rr), Some(r)) = (res, &plot.residuals) {
        residual_panel(area, &rr, &xs, &residuals, &r.y_label, raster)?;
        axis_ticks(
            area,
            &rr,
            &Scale {
                p0: rr.l,
                p1: rr.r,
                ..xs
            },
            &x_ticks,
            true,
            true,
            raster,
        )?;
    }
    let bottom = res.map_or(main.b, |r| r.b);
    text::draw(
        area,
        &plot.x_label,
        (x_label_at, bottom + 50.0),
        &label_font,
        Direction::Horizontal,
        Align::Middle,
        BLACK,
    )?;
    legend(area, plot, &main, &xs, &ys, raster, outside)
}

fn scales(p: &Ranged<'_>, r: &Rect) -> (Scale, Scale) {
    (
        Scale {
            lo: p.x.0,
            hi: p.x.1,
            log: p.plot.x_log,
            p0: r.l,
            p1: r.r,
        },
        Scale {
            lo: p.y.0,
            hi: p.y.1,
            log: p.plot.y_log,
            p0: r.b,
            p1: r.t,
        },
    )
}

fn ticks(s: &Scale, data: &[f64]) -> Vec<Tick> {
    if s.log {
        log_ticks(s.lo, s.hi, data)
    } else {
        linear_ticks(s.lo, s.hi)
    }
}

fn grid<DB: DrawingBackend>(
    area: &Area<DB>,
    r: &Rect,
    xs: &Scale,
    ys: &Scale,
    xt: &[Tick],
    yt: &[Tick],
) -> Result<(), String> {
    let style = RGBColor(232, 232, 232).stroke_width(1);
    for t in xt.iter().filter(|t| t.label.is_some()) {
        let x = xs.px(t.value).round() as i32;
        area.draw(&PathElement::new(
            vec![(x, r.t as i32), (x, r.b as i32)],
            style,
        ))
        .map_err(err)?;
    }
    for t in yt.iter().filter(|t| t.label.is_some()) {
        let y = ys.px(t.value).round() as i32;
        area.draw(&PathElement::new(
            vec![(r.l as i32, y), (r.r as i32, y)],
            style,
        ))
        .map_err(err)?;
    }
    Ok(())
}

fn frame<DB: DrawingBackend>(area: &Area<DB>, r: &Rect) -> Result<(), String> {
    area.draw(&Rectangle::new(
        [(r.l as i32, r.t as i32), (r.r as i32, r.b as i32)],
        BLACK.stroke_width(1),
    ))
    .map_err(err)
}

/// Ticks pointing inwards on both sides of the frame; labels below (x) or
/// left (y) when `labels`.
fn axis_ticks<DB: DrawingBackend>(
    area: &Area<DB>,
    r: &Rect,
    s: &Scale,
    ticks: &[Tick],
    x_axis: bool,
    labels: bool,
    raster: bool,
) -> Result<(), String> {
    let font = Font {
        size: TICK_FONT,
        raster,
    };
    for t in ticks {
        let p = s.px(t.value);
        if !p.is_finite() {
            continue;
        }
        let len = if t.label.is_some() { 7 } else { 4 };
        let pi = p.round() as i32;
        let (a, b) = if x_axis {
            let (t0, b0) = (r.t as i32, r.b as i32);
            (
                vec![(pi, b0), (pi, b0 - len)],
                vec![(pi, t0), (pi, t0 + len)],
            )
        } else {
            let (l0, r0) = (r.l as i32, r.r as i32);
            (
                vec![(l0, pi), (l0 + len, pi)],
                vec![(r0, pi), (r0 - len, pi)],
            )
        };
        area.draw(&PathElement::new(a, BLACK.stroke_width(1)))
            .map_err(err)?;
        area.draw(&PathElement::new(b, BLACK.stroke_width(1)))
            .map_err(err)?;
        if let (Some(label), true) = (&t.label, labels) {
            if x_axis {
                text::draw(
                    area,
                    label,
                    (p, r.b + 22.0),
                    &font,
                    Direction::Horizontal,
                    Align::Middle,
                    BLACK,
                )?;
            } else {
                text::draw(
                    area,
                    label,
                    (r.l - 8.0, p + 0.36 * TICK_FONT),
                    &font,
                    Direction::Horizontal,
                    Align::End,
                    BLACK,
                )?;
            }
        }
    }
    Ok(())
}

fn markers<DB: DrawingBackend>(
    area: &Area<DB>,
    s: &Series,
    pts: &[(f64, f64, f64)],
    xs: &Scale,
    ys: &Scale,
    clip: &Rect,
    y_log: bool,
) -> Result<(), String> {
    let c = color_of(Some(s.color));
    let bar = c.mix(MARKER_ALPHA).stroke_width(1);
    for &(x, y, e) in pts {
        if !(e.is_finite() && e > 0.0) {
            continue;
        }
        let px = xs.px(x).round() as i32;
        let hi = ys.px(y + e).max(clip.t);
        let lo = if y_log && y - e <= 0.0 {
            clip.b
        } else {
            ys.px(y - e).min(clip.b)
        };
        let (hi, lo) = (hi.round() as i32, lo.round() as i32);
        area.draw(&PathElement::new(vec![(px, lo), (px, hi)], bar))
            .map_err(err)?;
        for yy in [lo, hi] {
            if f64::from(yy) > clip.t && f64::from(yy) < clip.b {
                area.draw(&PathElement::new(vec![(px - 3, yy), (px + 3, yy)], bar))
                    .map_err(err)?;
            }
        }
    }
    let shape = Shape::of(s.color);
    for &(x, y, _) in pts {
        let at = (xs.px(x), ys.px(y));
        if clip.contains(at) {
            marker(area, (at.0.round() as i32, at.1.round() as i32), shape, c)?;
        }
    }
    Ok(())
}

/// A semi-transparent marker of `shape` with a solid outline.
pub(crate) fn marker<DB: DrawingBackend>(
    area: &Area<DB>,
    at: (i32, i32),
    shape: Shape,
    color: RGBColor,
) -> Result<(), String> {
    let v: Vec<(i32, i32)> = shape
        .vertices()
        .into_iter()
        .map(|(x, y)| (at.0 + x, at.1 + y))
        .collect();
    let mut outline = v.clone();
    outline.push(v[0]);
    area.draw(&Polygon::new(v, color.mix(MARKER_ALPHA).filled()))
        .map_err(err)?;
    area.draw(&PathElement::new(outline, color.stroke_width(1)))
        .map_err(err)
}

fn residual_panel<DB: DrawingBackend>(
    area: &Area<DB>,
    r: &Rect,
    xs: &Scale,
    series: &[(&Series, Points)],
    label: &str,
    raster: bool,
) -> Result<(), String> {
    let m = series
        .iter()
        .flat_map(|(_, p)| p.iter().map(|q| q.1.abs()))
        .fold(1.0f64, f64::max)
        * 1.15;
    let ys = Scale {
        lo: -m,
        hi: m,
        log: false,
        p0: r.b,
        p1: r.t,
    };
    let xs = Scale {
        p0: r.l,
        p1: r.r,
        ..*xs
    };
    let yt = linear_ticks(-m, m);
    grid(area, r, &xs, &ys, &[], &yt)?;
    let zero = ys.px(0.0);
    polyline(
        area,
        &[(r.l, zero), (r.r, zero)],
        FLAGGED_GREY,
        Stroke::Dashed,
        r,
        raster,
    )?;
    for (s, pts) in series {
        markers(area, s, pts, &xs, &ys, r, false)?;
    }
    frame(area, r)?;
    axis_ticks(area, r, &ys, &yt, false, true, raster)?;
    text::draw(
        area,
        label,
        (26.0, (r.t + r.b) / 2.0),
        &Font {
            size: LABEL_FONT * 0.85,
            raster,
        },
        Direction::Up,
        Align::Middle,
        BLACK,
    )
}

/// What a legend entry shows beside its text.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Sample {
    Marker(Shape, RGBColor),
    Line(Stroke, RGBColor),
}

/// The legend entries of `plot`: every series with drawn points, every
/// labelled line that is drawn (flagged ones grey with their flag), then
/// the keys of drawn line styles.
pub(crate) fn legend_entries(plot: &Plot) -> Vec<(Sample, String)> {
    let mut v = Vec::new();
    for s in &plot.series {
        if !plot.drawn_points(s).is_empty() && !s.label.is_empty() {
            v.push((
                Sample::Marker(Shape::of(s.color), color_of(Some(s.color))),
                s.label.clone(),
            ));
        }
    }
    for l in &plot.lines {
        if let Some(label) = &l.label
            && plot.drawn_line(l).len() >= 2
        {
            v.push(match &l.flag {
                Some(f) => (
                    Sample::Line(Stroke::Dashed, FLAGGED_GREY),
                    format!("{label} (flagged: {f})"),
                ),
                None => (Sample::Line(l.stroke, color_of(l.color)), label.clone()),
            });
        }
    }
    for k in plot.drawn_keys() {
        let c = if k.label == crate::plot::FLAGGED_KEY {
            FLAGGED_GREY
        } else {
            BLACK
        };
        v.push((Sample::Line(k.stroke, c), k.label));
    }
    v
}

const LEGEND_ROW: f64 = 21.0;

/// The legend's size in pixels, if it has entries.
fn legend_size<DB: DrawingBackend>(area: &Area<DB>, plot: &Plot, raster: bool) -> Option<Px> {
    let entries = legend_entries(plot);
    if entries.is_empty() {
        return None;
    }
    let font = Font {
        size: LEGEND_FONT,
        raster,
    };
    let tw = entries
        .iter()
        .map(|(_, t)| text::width(area, t, &font))
        .fold(0.0, f64::max);
    Some((tw + 52.0, LEGEND_ROW * entries.len() as f64 + 8.0))
}

/// The corner of `r` where a legend of `size` hides the fewest drawn points
/// (ties: upper left, then clockwise), and how many it hides there.
fn best_corner(plot: &Plot, r: &Rect, xs: &Scale, ys: &Scale, (bw, bh): Px) -> (Px, usize) {
    let mut pts: Vec<Px> = Vec::new();
    for s in &plot.series {
        pts.extend(
            plot.drawn_points(s)
                .iter()
                .map(|q| (xs.px(q.0), ys.px(q.1))),
        );
    }
    for l in &plot.lines {
        pts.extend(plot.drawn_line(l).iter().map(|q| (xs.px(q.0), ys.px(q.1))));
    }
    let inset = 10.0;
    let corners = [
        (r.l + inset, r.t + inset),
        (r.r - inset - bw, r.t + inset),
        (r.r - inset - bw, r.b - inset - bh),
        (r.l + inset, r.b - inset - bh),
    ];
    let count = |(x, y): Px| {
        let b = Rect {
            l: x - 4.0,
            t: y - 4.0,
            r: x + bw + 4.0,
            b: y + bh + 4.0,
        };
        pts.iter().filter(|p| b.contains(**p)).count()
    };
    corners
        .iter()
        .map(|&c| (c, count(c)))
        .min_by_key(|c| c.1)
        .unwrap_or((corners[0], 0))
}

fn legend<DB: DrawingBackend>(
    area: &Area<DB>,
    plot: &Plot,
    r: &Rect,
    xs: &Scale,
    ys: &Scale,
    raster: bool,
    outside: bool,
) -> Result<(), String> {
    let entries = legend_entries(plot);
    let Some((bw, bh)) = legend_size(area, plot, raster) else {
        return Ok(());
    };
    let font = Font {
        size: LEGEND_FONT,
        raster,
    };
    let row = LEGEND_ROW;
    let (x0, y0) = if outside {
        (r.r + 8.0, r.t)
    } else {
        best_corner(plot, r, xs, ys, (bw, bh)).0
    };
    area.draw(&Rectangle::new(
        [
            (x0.round() as i32, y0.round() as i32),
            ((x0 + bw).round() as i32, (y0 + bh).round() as i32),
        ],
        WHITE.mix(0.88).filled(),
    ))
    .map_err(err)?;
    area.draw(&Rectangle::new(
        [
            (x0.round() as i32, y0.round() as i32),
            ((x0 + bw).round() as i32, (y0 + bh).round() as i32),
        ],
        RGBColor(180, 180, 180).stroke_width(1),
    ))
    .map_err(err)?;
    let whole = Rect {
        l: 0.0,
        t: 0.0,
        r: f64::MAX,
        b: f64::MAX,
    };
    for (k, (sample, label)) in entries.iter().enumerate() {
        let cy = y0 + 4.0 + row * (k as f64 + 0.5);
        match *sample {
            Sample::Marker(shape, c) => {
                marker(area, ((x0 + 22.0) as i32, cy.round() as i32), shape, c)?
            }
            Sample::Line(stroke, c) => polyline(
                area,
                &[(x0 + 8.0, cy), (x0 + 38.0, cy)],
                c,
                stroke,
                &whole,
                raster,
            )?,
        }
        text::draw(
            area,
            label,
            (x0 + 46.0, cy + 0.36 * LEGEND_FONT),
            &font,
            Direction::Horizontal,
            Align::Start,
            BLACK,
        )?;
    }
    Ok(())
}
