//! Lines in pixel space: clipped to a rectangle (Liang-Barsky), cut into
//! dashes by arc length, and painted anti-aliased with sub-pixel positions
//! on a raster backend or as vector paths in SVG.

use crate::paint::{Px, Rect};
use crate::plot::Stroke;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::HashMap;

type Area<DB> = DrawingArea<DB, Shift>;

/// Line width of fits and laws, in pixels.
const LINE_WIDTH: f64 = 2.0;

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Dash pattern (on, off) in pixels.
fn pattern(stroke: Stroke) -> Option<(f64, f64)> {
    match stroke {
        Stroke::Solid => None,
        Stroke::Dashed => Some((9.0, 5.0)),
        Stroke::Dotted => Some((2.5, 3.5)),
    }
}

/// Cuts `pts` to the pieces inside `r` (Liang-Barsky on every segment).
pub(crate) fn clip(pts: &[Px], r: &Rect) -> Vec<Vec<Px>> {
    let mut out: Vec<Vec<Px>> = Vec::new();
    let mut current: Vec<Px> = Vec::new();
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut inside = true;
        for (p, q) in [
            (-dx, a.0 - r.l),
            (dx, r.r - a.0),
            (-dy, a.1 - r.t),
            (dy, r.b - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    inside = false;
                }
            } else {
                let t = q / p;
                if p < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        if !inside || t0 > t1 {
            if current.len() >= 2 {
                out.push(std::mem::take(&mut current));
            }
            current.clear();
            continue;
        }
        let s = (a.0 + t0 * dx, a.1 + t0 * dy);
        let e = (a.0 + t1 * dx, a.1 + t1 * dy);
        if current.last() != Some(&s) {
            if current.len() >= 2 {
                out.push(std::mem::take(&mut current));
            }
            current = vec![s];
        }
        current.push(e);
        if t1 < 1.0 {
            out.push(std::mem::take(&mut current));
        }
    }
    if current.len() >= 2 {
        out.push(current);
    }
    out
}

/// Splits a polyline into its dashes.
fn dashes(pts: &[Px], (on, off): (f64, f64)) -> Vec<Vec<Px>> {
    let mut out = Vec::new();
    let mut cur: Vec<Px> = Vec::new();
    let period = on + off;
    let mut s = 0.0f64;
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let mut t = 0.0;
        while t < len {
            let phase = s % period;
            let (drawing, left) = if phase < on {
                (true, on - phase)
            } else {
                (false, period - phase)
            };
            let step = left.min(len - t);
            let p0 = (a.0 + (b.0 - a.0) * t / len, a.1 + (b.1 - a.1) * t / len);
            let t1 = t + step;
            let p1 = (a.0 + (b.0 - a.0) * t1 / len, a.1 + (b.1 - a.1) * t1 / len);
            if drawing {
                if cur.is_empty() {
                    cur.push(p0);
                }
                cur.push(p1);
                if step >= left - 1e-9 {
                    out.push(std::mem::take(&mut cur));
                }
            }
            t = t1;
            s += step;
        }
    }
    if cur.len() >= 2 {
        out.push(cur);
    }
    out
}

/// A line through pixel points, clipped to `r`, dashed per `stroke`.
pub(crate) fn polyline<DB: DrawingBackend>(
    area: &Area<DB>,
    pts: &[Px],
    color: RGBColor,
    stroke: Stroke,
    r: &Rect,
    raster: bool,
) -> Result<(), String> {
    let pieces: Vec<Vec<Px>> = clip(pts, r)
        .into_iter()
        .flat_map(|p| match pattern(stroke) {
            None => vec![p],
            Some(pat) => dashes(&p, pat),
        })
        .collect();
    if raster {
        antialiased(area, &pieces, color, LINE_WIDTH)
    } else {
        for p in pieces {
            let v: Vec<(i32, i32)> = p
                .iter()
                .map(|q| (q.0.round() as i32, q.1.round() as i32))
                .collect();
            area.draw(&PathElement::new(v, color.stroke_width(LINE_WIDTH as u32)))
                .map_err(err)?;
        }
        Ok(())
    }
}

/// Paints polylines `width` pixels wide with coverage-based anti-aliasing
/// (each pixel's coverage from its centre's distance to the nearest
/// segment, blended once).
fn antialiased<DB: DrawingBackend>(
    area: &Area<DB>,
    pieces: &[Vec<Px>],
    color: RGBColor,
    width: f64,
) -> Result<(), String> {
    let half = width / 2.0;
    let mut coverage: HashMap<(i32, i32), f64> = HashMap::new();
    for p in pieces {
        for w in p.windows(2) {
            let (a, b) = (w[0], w[1]);
            let (x0, x1) = (a.0.min(b.0) - half - 1.0, a.0.max(b.0) + half + 1.0);
            let (y0, y1) = (a.1.min(b.1) - half - 1.0, a.1.max(b.1) + half + 1.0);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let l2 = dx * dx + dy * dy;
            for i in x0.floor() as i32..=x1.ceil() as i32 {
                for j in y0.floor() as i32..=y1.ceil() as i32 {
                    let (cx, cy) = (f64::from(i) + 0.5, f64::from(j) + 0.5);
                    let t = if l2 > 0.0 {
                        (((cx - a.0) * dx + (cy - a.1) * dy) / l2).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let d = ((cx - a.0 - t * dx).powi(2) + (cy - a.1 - t * dy).powi(2)).sqrt();
                    let c = (half + 0.5 - d).clamp(0.0, 1.0);
                    if c > 0.0 {
                        let e = coverage.entry((i, j)).or_insert(0.0);
                        *e = e.max(c);
                    }
                }
            }
        }
    }
    let mut px: Vec<((i32, i32), f64)> = coverage.into_iter().collect();
    px.sort_by_key(|a| a.0);
    for ((i, j), c) in px {
        area.draw_pixel((i, j), &color.mix(c)).map_err(err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_the_inside() {
        let r = Rect {
            l: 0.0,
            t: 0.0,
            r: 10.0,
            b: 10.0,
        };
        let pieces = clip(&[(-5.0, 5.0), (5.0, 5.0), (15.0, 5.0)], &r);
        assert_eq!(pieces, vec![vec![(0.0, 5.0), (5.0, 5.0), (10.0, 5.0)]]);
        // Out and back in: two pieces.
        let pieces = clip(&[(2.0, 2.0), (2.0, 20.0), (4.0, 2.0)], &r);
        assert_eq!(pieces.len(), 2);
        assert!(clip(&[(20.0, 20.0), (30.0, 30.0)], &r).is_empty());
    }

    #[test]
    fn dashes_follow_the_pattern() {
        let d = dashes(&[(0.0, 0.0), (30.0, 0.0)], (9.0, 5.0));
        let lens: Vec<f64> = d.iter().map(|p| p.last().unwrap().0 - p[0].0).collect();
        assert_eq!(lens, vec![9.0, 9.0, 2.0]);
    }
}
