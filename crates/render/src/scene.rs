//! A frame turned into shapes in pixel coordinates: the layout, the disks
//! (with their periodic images), the contact lines, the legend and the
//! caption. The raster and SVG painters draw the same scene.

use crate::colour::{self, Rgb, palette};
use crate::contacts::{Cell, ContactKind, find_contacts};
use crate::raster::{FONT_FAMILY, register_font};
use crate::{ColorMode, RenderError, RenderOptions};
use rheodisk_traj::Frame;

/// Smallest image width accepted.
pub(crate) const MIN_WIDTH: u32 = 32;
/// Largest image side accepted.
pub(crate) const MAX_SIDE: u32 = 16384;

/// Where the box sits in the image. Pixel `(i, j)` covers
/// `[i, i + 1) x [j, j + 1)` with `j` growing downwards; the box's lower-left
/// corner `(0, 0)` is at `(box_left, box_top + box_height)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Left edge of the box in pixels.
    pub box_left: f64,
    /// Top edge of the box in pixels.
    pub box_top: f64,
    /// Width of the box in pixels.
    pub box_width: f64,
    /// Height of the box in pixels.
    pub box_height: f64,
    /// Pixels per unit length (`d_s`).
    pub scale: f64,
    /// Font size of caption and legend in pixels.
    pub font_size: f64,
}

impl Layout {
    /// The layout of a box of lengths `(L_x, L_y)` with `options`.
    pub fn new(box_lengths: (f64, f64), options: &RenderOptions) -> Result<Layout, RenderError> {
        let (lx, ly) = box_lengths;
        if !(lx > 0.0 && ly > 0.0 && lx.is_finite() && ly.is_finite()) {
            return Err(RenderError::BadBox { lx, ly });
        }
        let width = options.width;
        if width < MIN_WIDTH {
            return Err(RenderError::TooSmall {
                width,
                min: MIN_WIDTH,
            });
        }
        let font = (width as f64 * 0.022).clamp(10.0, 32.0);
        let margin = (0.6 * font).max(4.0).round();
        let top = if options.show_caption {
            (1.8 * font).round()
        } else {
            margin
        };
        let bottom = if options.show_legend {
            (3.4 * font).round()
        } else {
            margin
        };
        let box_width = width as f64 - 2.0 * margin;
        let scale = box_width / lx;
        let box_height = ly * scale;
        let h = (top + box_height + bottom).ceil();
        if width > MAX_SIDE || h > MAX_SIDE as f64 {
            return Err(RenderError::TooLarge {
                width,
                height: h.min(u32::MAX as f64) as u32,
                format: "raster",
                max: MAX_SIDE,
            });
        }
        Ok(Layout {
            width,
            height: h as u32,
            box_left: margin,
            box_top: top,
            box_width,
            box_height,
            scale,
            font_size: font,
        })
    }

    /// Pixel coordinates of the point `p` (box coordinates, `y` up).
    pub fn to_pixel(&self, p: [f64; 2]) -> [f64; 2] {
        [
            self.box_left + p[0] * self.scale,
            self.box_top + self.box_height - p[1] * self.scale,
        ]
    }
}

/// A filled disk with an outline.
pub(crate) struct Disk {
    pub c: [f64; 2],
    pub r: f64,
    pub fill: Rgb,
    pub edge: Rgb,
    pub edge_width: f64,
}

/// A line with round caps.
pub(crate) struct Segment {
    pub a: [f64; 2],
    pub b: [f64; 2],
    pub width: f64,
    pub colour: Rgb,
}

/// An axis-aligned rectangle `[x0, x1) x [y0, y1)`, filled or outlined.
pub(crate) struct Rect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
    pub colour: Rgb,
    pub filled: bool,
}

/// Horizontal placement of a label.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Anchor {
    Left,
    Middle,
    Right,
}

/// A line of text; `y` is the top of the text.
pub(crate) struct Label {
    pub x: f64,
    pub y: f64,
    pub size: f64,
    pub anchor: Anchor,
    pub text: String,
}

/// Everything to draw, in drawing order: disks and lines clipped to the box,
/// then the box outline, the legend shapes and the labels.
pub(crate) struct Scene {
    pub layout: Layout,
    pub background: Rgb,
    pub disks: Vec<Disk>,
    pub lines: Vec<Segment>,
    pub rects: Vec<Rect>,
    /// Line samples of the legend (not clipped to the box).
    pub legend_lines: Vec<Segment>,
    pub labels: Vec<Label>,
}

/// Width of `text` at `size` px in the bundled DejaVu Sans (a rough
/// estimate if the font cannot be used).
fn text_width(text: &str, size: f64) -> f64 {
    use plotters::style::{FontDesc, FontFamily, FontStyle};
    let rough = 0.6 * size * text.chars().count() as f64;
    if register_font().is_err() {
        return rough;
    }
    FontDesc::new(FontFamily::Name(FONT_FAMILY), size, FontStyle::Normal)
        .box_size(text)
        .map_or(rough, |(w, _)| w as f64)
}

/// A number for a caption or a tick: 4 significant digits, exponent form
/// outside `[1e-3, 1e5)`.
pub(crate) fn format_number(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".to_string()
    } else if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{v:.3e}")
    }
}

/// Checks the per-disk arrays against the positions.
fn validate(frame: &Frame, options: &RenderOptions) -> Result<(), RenderError> {
    let n = frame.pos.len();
    if n == 0 {
        return Err(RenderError::EmptyFrame);
    }
    let check = |field: &'static str, found: usize| {
        if found == n {
            Ok(())
        } else {
            Err(RenderError::LengthMismatch {
                field,
                expected: n,
                found,
            })
        }
    };
    check("diameter", frame.diameter.len())?;
    if !frame.type_id.is_empty() {
        check("type_id", frame.type_id.len())?;
    }
    if let Some(v) = &frame.vel {
        check("vel", v.len())?;
    }
    if let Some(z) = &frame.contacts {
        check("contacts", z.len())?;
    }
    for i in 0..n {
        let [x, y] = frame.pos[i];
        let d = frame.diameter[i];
        if !(x.is_finite() && y.is_finite() && d.is_finite() && d >= 0.0) {
            return Err(RenderError::NonFinite { index: i });
        }
    }
    let mode = options.color_mode;
    if mode.needs_velocities() && frame.vel.is_none() {
        return Err(RenderError::MissingVelocities { mode });
    }
    Ok(())
}

/// The attraction range in force: the option, else the logged
/// `attraction_range`, else twice the logged `u`, else 0.
pub(crate) fn attraction_range(frame: &Frame, options: &RenderOptions) -> f64 {
    options
        .attraction_range
        .or_else(|| frame.logged("attraction_range"))
        .or_else(|| frame.logged("u").map(|u| 2.0 * u))
        .filter(|r| r.is_finite() && *r >= 0.0)
        .unwrap_or(0.0)
}

/// Colour of each type: by name (`small`, `large`, `wall`), else by index.
fn type_colours(frame: &Frame) -> Vec<(String, Rgb)> {
    let ntypes = frame
        .type_id
        .iter()
        .map(|&t| t as usize + 1)
        .max()
        .unwrap_or(0)
        .max(frame.type_names.len());
    let mut other = 0;
    (0..ntypes)
        .map(|t| {
            let name = frame
                .type_names
                .get(t)
                .cloned()
                .unwrap_or_else(|| format!("type {t}"));
            let c = match name.as_str() {
                "small" => palette::SMALL,
                "large" => palette::LARGE,
                "wall" => palette::WALL,
                _ => {
                    other += 1;
                    palette::OTHER[(other - 1) % palette::OTHER.len()]
                }
            };
            (name, c)
        })
        .collect()
}

/// A legend: discrete swatches or a colour bar.
enum Legend {
    Swatches {
        title: String,
        items: Vec<(String, Rgb)>,
    },
    Bar {
        title: String,
        lo: f64,
        hi: f64,
        map: fn(f64) -> Rgb,
    },
}

/// The fill colour of every disk, and the legend that explains them.
fn disk_colours(
    frame: &Frame,
    options: &RenderOptions,
    counted: &[u32],
) -> Result<(Vec<Rgb>, Legend), RenderError> {
    let n = frame.len();
    match options.color_mode {
        ColorMode::Species => {
            if frame.type_id.is_empty() {
                let dmin = frame.diameter.iter().copied().fold(f64::INFINITY, f64::min);
                let small = |d: f64| d <= dmin * (1.0 + 1e-9);
                let fills = frame
                    .diameter
                    .iter()
                    .map(|&d| {
                        if small(d) {
                            palette::SMALL
                        } else {
                            palette::LARGE
                        }
                    })
                    .collect();
                let mut items = vec![("small".to_string(), palette::SMALL)];
                if frame.diameter.iter().any(|&d| !small(d)) {
                    items.push(("large".to_string(), palette::LARGE));
                }
                let title = String::new();
                return Ok((fills, Legend::Swatches { title, items }));
            }
            let types = type_colours(frame);
            let fills = frame.type_id.iter().map(|&t| types[t as usize].1).collect();
            let mut used = vec![false; types.len()];
            for &t in &frame.type_id {
                used[t as usize] = true;
            }
            let items = types
                .into_iter()
                .zip(used)
                .filter_map(|(item, u)| u.then_some(item))
                .collect();
            let title = String::new();
            Ok((fills, Legend::Swatches { title, items }))
        }
        ColorMode::Contacts => {
            let z = frame.contacts.as_deref().unwrap_or(counted);
            let fills = z.iter().map(|&z| colour::contact_colour(z)).collect();
            let items = (0..colour::CONTACT_CLASSES as u32)
                .map(|k| {
                    let label = if k as usize == colour::CONTACT_CLASSES - 1 {
                        format!("{k}+")
                    } else {
                        k.to_string()
                    };
                    (label, colour::contact_colour(k))
                })
                .collect();
            let title = "z".to_string();
            Ok((fills, Legend::Swatches { title, items }))
        }
        ColorMode::Speed | ColorMode::Nonaffine => {
            let vel = frame.vel.as_ref().ok_or(RenderError::MissingVelocities {
                mode: options.color_mode,
            })?;
            let speed = options.color_mode == ColorMode::Speed;
            let values: Vec<f64> = if speed {
                vel.iter().map(|v| v[0].hypot(v[1])).collect()
            } else {
                let rate = options
                    .shear_rate
                    .or_else(|| frame.logged("shear_rate"))
                    .ok_or(RenderError::MissingShearRate)?;
                (0..n).map(|i| vel[i][0] - rate * frame.pos[i][1]).collect()
            };
            let biggest = values
                .iter()
                .filter(|v| v.is_finite())
                .fold(0.0f64, |m, v| m.max(v.abs()));
            let biggest = if biggest > 0.0 { biggest } else { 1.0 };
            let (lo, hi) = match options.color_range {
                Some((lo, hi)) if lo.is_finite() && hi.is_finite() && hi > lo => (lo, hi),
                _ if speed => (0.0, biggest),
                _ => (-biggest, biggest),
            };
            let map: fn(f64) -> Rgb = if speed {
                colour::viridis
            } else {
                colour::diverging
            };
            let fills = values.iter().map(|&v| map((v - lo) / (hi - lo))).collect();
            let title = if speed { "speed |v|" } else { "non-affine v_x" }.to_string();
            Ok((fills, Legend::Bar { title, lo, hi, map }))
        }
    }
}

/// The caption: strain, `N`, `phi` and `u` when logged, step.
pub(crate) fn caption(frame: &Frame) -> String {
    let mut parts = Vec::new();
    if let Some(g) = frame.logged("strain") {
        parts.push(format!("strain γ = {}", format_number(g)));
    }
    parts.push(format!("N = {}", frame.len()));
    if let Some(phi) = frame.logged("phi") {
        parts.push(format!("φ = {}", format_number(phi)));
    }
    if let Some(u) = frame.logged("u") {
        parts.push(format!("u = {}", format_number(u)));
    }
    parts.push(format!("step {}", frame.step));
    parts.join("   ")
}

/// Offsets `(dx, dy)` of the periodic images of a shape at `p` (wrapped)
/// whose bounding box `p + [lo, hi]` meets the box.
fn images(cell: &Cell, p: [f64; 2], lo: [f64; 2], hi: [f64; 2], out: &mut Vec<[f64; 2]>) {
    out.clear();
    for ky in -1i32..=1 {
        let dy = ky as f64 * cell.ly;
        let y = p[1] + dy;
        if y + hi[1] <= 0.0 || y + lo[1] >= cell.ly {
            continue;
        }
        let x0 = (p[0] + ky as f64 * cell.tilt).rem_euclid(cell.lx);
        for kx in -1i32..=1 {
            let x = x0 + kx as f64 * cell.lx;
            if x + hi[0] <= 0.0 || x + lo[0] >= cell.lx {
                continue;
            }
            out.push([x - p[0], dy]);
        }
    }
}

/// The scene of `frame` with `options`.
pub(crate) fn build(frame: &Frame, options: &RenderOptions) -> Result<Scene, RenderError> {
    validate(frame, options)?;
    let layout = Layout::new(frame.box_lengths, options)?;
    let cell = Cell::of(frame);
    let n = frame.len();
    let range = attraction_range(frame, options);
    let need_contacts = options.show_contacts
        || (options.color_mode == ColorMode::Contacts && frame.contacts.is_none());
    let contacts = if need_contacts {
        find_contacts(frame, range)
    } else {
        Vec::new()
    };
    let mut counted = vec![0u32; n];
    for c in &contacts {
        counted[c.i] += 1;
        counted[c.j] += 1;
    }
    let (fills, legend) = disk_colours(frame, options, &counted)?;
    let pos: Vec<[f64; 2]> = frame.pos.iter().map(|&p| cell.wrap(p)).collect();
    let s = layout.scale;
    let mut offsets = Vec::with_capacity(9);

    let mut disks = Vec::with_capacity(n + n / 8);
    for i in 0..n {
        let r = 0.5 * frame.diameter[i];
        images(&cell, pos[i], [-r, -r], [r, r], &mut offsets);
        let rp = r * s;
        for off in &offsets {
            let c = layout.to_pixel([pos[i][0] + off[0], pos[i][1] + off[1]]);
            disks.push(Disk {
                c,
                r: rp,
                fill: fills[i],
                edge: colour::darken(fills[i], 0.45),
                edge_width: (0.06 * rp).clamp(0.4, 2.0),
            });
        }
    }

    let rep_width = (0.16 * s).clamp(1.0, 8.0);
    let att_width = (0.10 * s).clamp(0.7, 5.0);
    let mut lines = Vec::new();
    if options.show_contacts {
        // Attractive lines first, repulsive ones on top.
        for kind in [ContactKind::Attractive, ContactKind::Repulsive] {
            let (width, colour) = match kind {
                ContactKind::Attractive => (att_width, palette::ATTRACTIVE),
                ContactKind::Repulsive => (rep_width, palette::REPULSIVE),
            };
            for c in contacts.iter().filter(|c| c.kind == kind) {
                let p = pos[c.i];
                let d = c.delta;
                let lo = [d[0].min(0.0), d[1].min(0.0)];
                let hi = [d[0].max(0.0), d[1].max(0.0)];
                images(&cell, p, lo, hi, &mut offsets);
                for off in &offsets {
                    let a = [p[0] + off[0], p[1] + off[1]];
                    let b = [a[0] + d[0], a[1] + d[1]];
                    lines.push(Segment {
                        a: layout.to_pixel(a),
                        b: layout.to_pixel(b),
                        width,
                        colour,
                    });
                }
            }
        }
    }

    let mut rects = vec![Rect {
        x0: layout.box_left,
        y0: layout.box_top,
        x1: layout.box_left + layout.box_width,
        y1: layout.box_top + layout.box_height,
        colour: palette::INK,
        filled: false,
    }];
    let mut labels = Vec::new();
    let mut legend_lines = Vec::new();
    let f = layout.font_size;
    if options.show_caption {
        labels.push(Label {
            x: layout.box_left,
            y: 0.4 * f,
            size: f,
            anchor: Anchor::Left,
            text: caption(frame),
        });
    }
    if options.show_legend {
        let row = layout.box_top + layout.box_height + 0.6 * f;
        legend_shapes(&layout, row, &legend, &mut rects, &mut labels);
        if options.show_contacts {
            let mut kinds = vec![("repulsive", palette::REPULSIVE, rep_width)];
            if range > 0.0 {
                kinds.push(("attractive", palette::ATTRACTIVE, att_width));
            }
            let mut x = layout.box_left + layout.box_width;
            for (name, colour, width) in kinds {
                labels.push(Label {
                    x,
                    y: row,
                    size: f,
                    anchor: Anchor::Right,
                    text: name.to_string(),
                });
                x -= text_width(name, f) + 0.3 * f;
                let y = row + 0.5 * f;
                legend_lines.push(Segment {
                    a: [x - 1.5 * f, y],
                    b: [x, y],
                    width: width.min(0.4 * f),
                    colour,
                });
                x -= 3.5 * f;
            }
        }
    }
    Ok(Scene {
        layout,
        background: options.background,
        disks,
        lines,
        rects,
        legend_lines,
        labels,
    })
}

/// Swatches or a colour bar with ticks, on the legend row at `row`.
fn legend_shapes(
    layout: &Layout,
    row: f64,
    legend: &Legend,
    rects: &mut Vec<Rect>,
    labels: &mut Vec<Label>,
) {
    let f = layout.font_size;
    let mut x = layout.box_left;
    let title = match legend {
        Legend::Swatches { title, .. } | Legend::Bar { title, .. } => title,
    };
    if !title.is_empty() {
        labels.push(Label {
            x,
            y: row,
            size: f,
            anchor: Anchor::Left,
            text: title.clone(),
        });
        x += text_width(title, f) + 0.6 * f;
    }
    match legend {
        Legend::Swatches { items, .. } => {
            for (name, colour) in items {
                let (x0, y0) = (x.round(), (row + 0.1 * f).round());
                let side = (0.9 * f).round();
                rects.push(Rect {
                    x0,
                    y0,
                    x1: x0 + side,
                    y1: y0 + side,
                    colour: *colour,
                    filled: true,
                });
                rects.push(Rect {
                    x0,
                    y0,
                    x1: x0 + side,
                    y1: y0 + side,
                    colour: palette::INK,
                    filled: false,
                });
                labels.push(Label {
                    x: x + 1.3 * f,
                    y: row,
                    size: f,
                    anchor: Anchor::Left,
                    text: name.clone(),
                });
                x += 1.3 * f + text_width(name, f) + 0.9 * f;
            }
        }
        Legend::Bar { lo, hi, map, .. } => {
            let x0 = x.round();
            let x1 = (layout.box_left + 0.6 * layout.box_width)
                .round()
                .max(x0 + 8.0);
            let (y0, y1) = ((row + 0.1 * f).round(), (row + 0.9 * f).round());
            let steps = ((x1 - x0) as usize).clamp(1, 256);
            for k in 0..steps {
                let a = x0 + (x1 - x0) * k as f64 / steps as f64;
                let b = x0 + (x1 - x0) * (k + 1) as f64 / steps as f64;
                rects.push(Rect {
                    x0: a,
                    y0,
                    x1: b,
                    y1,
                    colour: map((k as f64 + 0.5) / steps as f64),
                    filled: true,
                });
            }
            rects.push(Rect {
                x0,
                y0,
                x1,
                y1,
                colour: palette::INK,
                filled: false,
            });
            for (t, v) in [(0.0, *lo), (0.5, 0.5 * (lo + hi)), (1.0, *hi)] {
                labels.push(Label {
                    x: x0 + t * (x1 - x0),
                    y: y1 + 0.2 * f,
                    size: 0.85 * f,
                    anchor: Anchor::Middle,
                    text: format_number(v),
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_well() {
        assert_eq!(format_number(0.0), "0");
        assert_eq!(format_number(0.12345), "0.1235");
        assert_eq!(format_number(0.5), "0.5");
        assert_eq!(format_number(20000.0), "20000");
        assert_eq!(format_number(2e-5), "2.000e-5");
        assert_eq!(format_number(-1.5), "-1.5");
    }
}
