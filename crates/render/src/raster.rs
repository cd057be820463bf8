//! The raster painter: anti-aliased disks and lines into an RGB buffer,
//! text through plotters (bundled DejaVu Sans), PNG output.

use crate::colour::{Rgb, palette};
use crate::scene::{self, Anchor, Disk, Rect, Scene, Segment};
use crate::{RenderError, RenderOptions};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use rheodisk_traj::Frame;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::OnceLock;

/// Family name under which the bundled font is registered with plotters
/// (distinct from the figures crate's, so both can live in one process).
pub(crate) const FONT_FAMILY: &str = "rheodisk-render-sans";
static FONT_BYTES: &[u8] = include_bytes!("../../figures/fonts/DejaVuSans.ttf");

/// Registers the bundled font with plotters, once per process.
pub(crate) fn register_font() -> Result<(), RenderError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(RenderError::Text(
            "the bundled DejaVu Sans could not be registered".to_string(),
        ))
    }
}

/// An RGB image, 8 bits a channel, rows from the top.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

impl Image {
    /// An image of one colour.
    pub fn filled(width: u32, height: u32, colour: Rgb) -> Image {
        let data = colour.repeat(width as usize * height as usize);
        Image {
            width,
            height,
            data,
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The colour of pixel `(x, y)` (`y` from the top).
    ///
    /// # Panics
    /// If the pixel is outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> Rgb {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside"
        );
        let k = 3 * (y as usize * self.width as usize + x as usize);
        [self.data[k], self.data[k + 1], self.data[k + 2]]
    }

    /// The pixels, `RGBRGB...` row by row from the top.
    pub fn as_raw(&self) -> &[u8] {
        &self.data
    }

    /// The pixels, by value.
    pub fn into_raw(self) -> Vec<u8> {
        self.data
    }

    /// Encodes the image as PNG into `w`.
    pub fn encode_png<W: Write>(&self, w: W) -> Result<(), RenderError> {
        let mut enc = png::Encoder::new(w, self.width, self.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header()?;
        writer.write_image_data(&self.data)?;
        writer.finish()?;
        Ok(())
    }

    /// Writes the image as a PNG file.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<(), RenderError> {
        let path = path.as_ref();
        let io = |source| RenderError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = File::create(path).map_err(io)?;
        let mut w = BufWriter::new(file);
        self.encode_png(&mut w)?;
        w.flush().map_err(io)
    }

    /// Blends `c` over pixel `(x, y)` with opacity `a` in `[0, 1]`.
    #[inline]
    fn blend(&mut self, x: usize, y: usize, c: Rgb, a: f64) {
        let k = 3 * (y * self.width as usize + x);
        let px = &mut self.data[k..k + 3];
        if a >= 1.0 {
            px.copy_from_slice(&c);
        } else {
            let a = a as f32;
            for ch in 0..3 {
                let old = px[ch] as f32;
                px[ch] = (old + (c[ch] as f32 - old) * a + 0.5) as u8;
            }
        }
    }
}

/// Integer pixel bounds `[x0, x1) x [y0, y1)`.
#[derive(Clone, Copy)]
struct Clip {
    x0: i64,
    y0: i64,
    x1: i64,
    y1: i64,
}

impl Clip {
    /// The pixel range covering `[lo, hi]` in x and y, within the clip.
    fn span(&self, lo: [f64; 2], hi: [f64; 2]) -> Option<(i64, i64, i64, i64)> {
        let x0 = (lo[0].floor() as i64).max(self.x0);
        let y0 = (lo[1].floor() as i64).max(self.y0);
        let x1 = (hi[0].ceil() as i64 + 1).min(self.x1);
        let y1 = (hi[1].ceil() as i64 + 1).min(self.y1);
        (x0 < x1 && y0 < y1).then_some((x0, y0, x1, y1))
    }
}

/// Coverage of a pixel whose centre is `d` inside an edge (`d < 0`: outside).
#[inline]
fn coverage(d: f64) -> f64 {
    (d + 0.5).clamp(0.0, 1.0)
}

fn fill_disk(img: &mut Image, d: &Disk, clip: Clip) {
    let r = d.r;
    let Some((x0, y0, x1, y1)) = clip.span([d.c[0] - r, d.c[1] - r], [d.c[0] + r, d.c[1] + r])
    else {
        return;
    };
    let inner = (r - d.edge_width).max(0.0);
    // Pixels whose centre is this far inside the fill need no blending;
    // beyond `outer` nothing is drawn.
    let solid = (inner - 0.5).max(0.0);
    let solid2 = solid * solid;
    let outer2 = (r + 0.5) * (r + 0.5);
    for py in y0..y1 {
        let dy = py as f64 + 0.5 - d.c[1];
        for px in x0..x1 {
            let dx = px as f64 + 0.5 - d.c[0];
            let d2 = dx * dx + dy * dy;
            if d2 >= outer2 {
                continue;
            }
            if d2 < solid2 {
                img.blend(px as usize, py as usize, d.fill, 1.0);
                continue;
            }
            let dist = d2.sqrt();
            let a = coverage(r - dist);
            if a <= 0.0 {
                continue;
            }
            let t = coverage(inner - dist);
            let c = if t >= 1.0 {
                d.fill
            } else {
                let mut c = d.edge;
                for ch in 0..3 {
                    let e = d.edge[ch] as f64;
                    c[ch] = (e + (d.fill[ch] as f64 - e) * t + 0.5) as u8;
                }
                c
            };
            img.blend(px as usize, py as usize, c, a);
        }
    }
}

fn draw_segment(img: &mut Image, s: &Segment, clip: Clip) {
    let hw = 0.5 * s.width;
    let lo = [s.a[0].min(s.b[0]) - hw, s.a[1].min(s.b[1]) - hw];
    let hi = [s.a[0].max(s.b[0]) + hw, s.a[1].max(s.b[1]) + hw];
    let Some((x0, y0, x1, y1)) = clip.span(lo, hi) else {
        return;
    };
    let e = [s.b[0] - s.a[0], s.b[1] - s.a[1]];
    let len2 = e[0] * e[0] + e[1] * e[1];
    // Half-width of the band that can be touched, and its slope in x per
    // unit y: each row only scans the x range of the band.
    let reach = hw + 1.0;
    let steep = e[1].abs() > 1e-9;
    for py in y0..y1 {
        let yc = py as f64 + 0.5;
        let qy = yc - s.a[1];
        let (mut rx0, mut rx1) = (x0, x1);
        if steep {
            let ta = ((qy - reach) / e[1]).clamp(0.0, 1.0);
            let tb = ((qy + reach) / e[1]).clamp(0.0, 1.0);
            let xa = s.a[0] + ta * e[0];
            let xb = s.a[0] + tb * e[0];
            let w = if e[0].abs() > 1e-9 {
                reach * (1.0 + (e[0] / e[1]).abs())
            } else {
                reach
            };
            rx0 = rx0.max((xa.min(xb) - w).floor() as i64);
            rx1 = rx1.min((xa.max(xb) + w).ceil() as i64 + 1);
        }
        for px in rx0..rx1 {
            let qx = px as f64 + 0.5 - s.a[0];
            let t = if len2 > 0.0 {
                ((qx * e[0] + qy * e[1]) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (rx, ry) = (qx - t * e[0], qy - t * e[1]);
            let a = coverage(hw - (rx * rx + ry * ry).sqrt());
            if a > 0.0 {
                img.blend(px as usize, py as usize, s.colour, a);
            }
        }
    }
}

fn draw_rect(img: &mut Image, r: &Rect, clip: Clip) {
    let (x0, y0) = (r.x0.round() as i64, r.y0.round() as i64);
    let (x1, y1) = (r.x1.round() as i64, r.y1.round() as i64);
    let mut put = |x: i64, y: i64| {
        if x >= clip.x0 && x < clip.x1 && y >= clip.y0 && y < clip.y1 {
            img.blend(x as usize, y as usize, r.colour, 1.0);
        }
    };
    if r.filled {
        for y in y0..y1 {
            for x in x0..x1 {
                put(x, y);
            }
        }
    } else {
        // A one-pixel frame just outside the rectangle.
        for x in x0 - 1..=x1 {
            put(x, y0 - 1);
            put(x, y1);
        }
        for y in y0..y1 {
            put(x0 - 1, y);
            put(x1, y);
        }
    }
}

/// Paints a scene into an image.
pub(crate) fn paint(scene: &Scene) -> Result<Image, RenderError> {
    let l = &scene.layout;
    let mut img = Image::filled(l.width, l.height, scene.background);
    let whole = Clip {
        x0: 0,
        y0: 0,
        x1: l.width as i64,
        y1: l.height as i64,
    };
    let inside = Clip {
        x0: l.box_left.round() as i64,
        y0: l.box_top.round() as i64,
        x1: ((l.box_left + l.box_width).round() as i64).min(whole.x1),
        y1: ((l.box_top + l.box_height).round() as i64).min(whole.y1),
    };
    for d in &scene.disks {
        fill_disk(&mut img, d, inside);
    }
    for s in &scene.lines {
        draw_segment(&mut img, s, inside);
    }
    for r in &scene.rects {
        draw_rect(&mut img, r, whole);
    }
    for s in &scene.legend_lines {
        draw_segment(&mut img, s, whole);
    }
    if !scene.labels.is_empty() {
        draw_labels(&mut img, scene)?;
    }
    Ok(img)
}

fn draw_labels(img: &mut Image, scene: &Scene) -> Result<(), RenderError> {
    register_font()?;
    let (w, h) = (img.width, img.height);
    let area = BitMapBackend::with_buffer(&mut img.data, (w, h)).into_drawing_area();
    let ink = RGBColor(palette::INK[0], palette::INK[1], palette::INK[2]);
    for label in &scene.labels {
        let h = match label.anchor {
            Anchor::Left => HPos::Left,
            Anchor::Middle => HPos::Center,
            Anchor::Right => HPos::Right,
        };
        let style = FontDesc::new(FontFamily::Name(FONT_FAMILY), label.size, FontStyle::Normal)
            .color(&ink)
            .pos(Pos::new(h, VPos::Top));
        let at = (label.x.round() as i32, label.y.round() as i32);
        area.draw_text(&label.text, &style, at)
            .map_err(|e| RenderError::Text(e.to_string()))?;
    }
    area.present()
        .map_err(|e| RenderError::Text(e.to_string()))?;
    Ok(())
}

/// Draws `frame` as an RGB image.
///
/// # Errors
/// [`RenderError::EmptyFrame`], [`RenderError::TooSmall`],
/// [`RenderError::MissingVelocities`] and [`RenderError::MissingShearRate`]
/// for modes that need them, and the frame checks
/// ([`RenderError::BadBox`], [`RenderError::LengthMismatch`],
/// [`RenderError::NonFinite`]).
pub fn render(frame: &Frame, options: &RenderOptions) -> Result<Image, RenderError> {
    paint(&scene::build(frame, options)?)
}

/// Draws `frame` and writes it as a PNG file.
pub fn write_png(
    frame: &Frame,
    options: &RenderOptions,
    path: impl AsRef<Path>,
) -> Result<(), RenderError> {
    render(frame, options)?.write_png(path)
}
