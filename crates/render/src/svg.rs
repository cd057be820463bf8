//! The SVG painter: the same scene as the raster one, as vector shapes
//! (disks and contact lines clipped to the box by a clip path).

use crate::colour::{hex, palette};
use crate::raster::FONT_FAMILY;
use crate::scene::{self, Anchor, Scene, Segment};
use crate::{RenderError, RenderOptions};
use rheodisk_traj::Frame;
use std::fmt::Write as _;
use std::path::Path;

/// `s` with the XML special characters escaped.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

fn line(out: &mut String, s: &Segment) {
    let _ = writeln!(
        out,
        r#"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="{}" stroke-width="{:.2}" stroke-linecap="round"/>"#,
        s.a[0],
        s.a[1],
        s.b[0],
        s.b[1],
        hex(s.colour),
        s.width
    );
}

/// Writes a scene as an SVG document.
pub(crate) fn paint(scene: &Scene) -> String {
    let l = &scene.layout;
    let mut out = String::with_capacity(200 + 120 * (scene.disks.len() + scene.lines.len()));
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#,
        w = l.width,
        h = l.height
    );
    let _ = writeln!(
        out,
        r#"<rect x="0" y="0" width="{}" height="{}" fill="{}"/>"#,
        l.width,
        l.height,
        hex(scene.background)
    );
    let _ = writeln!(
        out,
        r#"<defs><clipPath id="box"><rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}"/></clipPath></defs>"#,
        l.box_left, l.box_top, l.box_width, l.box_height
    );
    out.push_str("<g clip-path=\"url(#box)\">\n");
    for d in &scene.disks {
        // The stroke is centred on its path: shrink the path by half of it.
        let _ = writeln!(
            out,
            r#"<circle cx="{:.2}" cy="{:.2}" r="{:.2}" fill="{}" stroke="{}" stroke-width="{:.2}"/>"#,
            d.c[0],
            d.c[1],
            (d.r - 0.5 * d.edge_width).max(0.0),
            hex(d.fill),
            hex(d.edge),
            d.edge_width
        );
    }
    for s in &scene.lines {
        line(&mut out, s);
    }
    out.push_str("</g>\n");
    for r in &scene.rects {
        let (fill, stroke) = if r.filled {
            (hex(r.colour), "none".to_string())
        } else {
            ("none".to_string(), hex(r.colour))
        };
        let _ = writeln!(
            out,
            r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{}" stroke="{}" stroke-width="1"/>"#,
            r.x0,
            r.y0,
            r.x1 - r.x0,
            r.y1 - r.y0,
            fill,
            stroke
        );
    }
    for s in &scene.legend_lines {
        line(&mut out, s);
    }
    for t in &scene.labels {
        let anchor = match t.anchor {
            Anchor::Left => "start",
            Anchor::Middle => "middle",
            Anchor::Right => "end",
        };
        let _ = writeln!(
            out,
            r#"<text x="{:.2}" y="{:.2}" font-family="{}, DejaVu Sans, sans-serif" font-size="{:.1}" text-anchor="{}" fill="{}">{}</text>"#,
            t.x,
            t.y + 0.8 * t.size,
            FONT_FAMILY,
            t.size,
            anchor,
            hex(palette::INK),
            escape(&t.text)
        );
    }
    out.push_str("</svg>\n");
    out
}

/// Draws `frame` as an SVG document (same picture and errors as
/// [`render`](crate::render)).
pub fn render_svg(frame: &Frame, options: &RenderOptions) -> Result<String, RenderError> {
    Ok(paint(&scene::build(frame, options)?))
}

/// Draws `frame` and writes it as an SVG file.
pub fn write_svg(
    frame: &Frame,
    options: &RenderOptions,
    path: impl AsRef<Path>,
) -> Result<(), RenderError> {
    let svg = render_svg(frame, options)?;
    let path = path.as_ref();
    std::fs::write(path, svg).map_err(|source| RenderError::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn escapes_markup() {
        assert_eq!(super::escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}
