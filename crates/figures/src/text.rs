//! Labels with real subscripts and superscripts.
//!
//! Figure text is written with a small markup: `_x` or `_{...}` is a
//! subscript, `^x` or `^{...}` a superscript (`σ_y`, `z_0`, `d_s^2`,
//! `γ̇ τ_a`, `(φ − φ_J)^{1/2}`). [`draw`] paints it with the scripts smaller
//! and lowered or raised on one baseline; [`mathtext`] turns it into
//! matplotlib mathtext for the redraw scripts; [`plain`] into one line of
//! Unicode for CSV files and reports.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Where a run of text sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// On the baseline.
    Base,
    /// Lowered and smaller.
    Sub,
    /// Raised and smaller.
    Sup,
}

/// A piece of text at one level.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Run {
    /// The characters.
    pub text: String,
    /// The level.
    pub level: Level,
}

/// Splits `s` into runs (markup as in the module documentation).
pub fn parse(s: &str) -> Vec<Run> {
    let mut runs: Vec<Run> = Vec::new();
    let mut push = |text: String, level: Level| {
        if text.is_empty() {
            return;
        }
        match runs.last_mut() {
            Some(r) if r.level == level => r.text.push_str(&text),
            _ => runs.push(Run { text, level }),
        }
    };
    let chars: Vec<char> = s.chars().collect();
    let mut base = String::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if (c == '_' || c == '^') && i + 1 < chars.len() && chars[i + 1] != ' ' {
            let level = if c == '_' { Level::Sub } else { Level::Sup };
            let (script, next) = if chars[i + 1] == '{' {
                let close = chars[i + 2..]
                    .iter()
                    .position(|&c| c == '}')
                    .map_or(chars.len(), |p| i + 2 + p);
                (
                    chars[i + 2..close.min(chars.len())].iter().collect(),
                    close + 1,
                )
            } else {
                // One character, with any combining marks after it.
                let mut end = i + 2;
                while end < chars.len() && is_combining(chars[end]) {
                    end += 1;
                }
                (chars[i + 1..end].iter().collect::<String>(), end)
            };
            push(std::mem::take(&mut base), Level::Base);
            push(script, level);
            i = next;
        } else {
            base.push(c);
            i += 1;
        }
    }
    push(base, Level::Base);
    runs
}

/// `text` cut after every letter carrying a combining dot above, the mark
/// removed: `(piece, ends with a dotted letter)`.
fn pieces(text: &str) -> Vec<(String, bool)> {
    let mut out = Vec::new();
    let mut cur = String::new();
    for c in text.chars() {
        if c == '\u{0307}' {
            out.push((std::mem::take(&mut cur), true));
        } else {
            cur.push(c);
        }
    }
    if !cur.is_empty() {
        out.push((cur, false));
    }
    out
}

fn is_combining(c: char) -> bool {
    ('\u{0300}'..='\u{036f}').contains(&c)
}

/// Size of a script relative to the base text.
const SCRIPT_SCALE: f64 = 0.72;
/// How far a subscript's baseline lies below the base one, in base sizes.
const SUB_DROP: f64 = 0.22;
/// How far a superscript's baseline lies above the base one, in base sizes.
const SUP_RISE: f64 = 0.38;

/// Which way the text runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Left to right.
    Horizontal,
    /// Bottom to top (a y-axis label).
    Up,
}

/// How text is anchored on its point along its direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// The text starts at the point.
    Start,
    /// The text is centred on the point.
    Middle,
    /// The text ends at the point.
    End,
}

/// A font size and the backend's baseline convention.
#[derive(Debug, Clone, Copy)]
pub struct Font {
    /// Size in pixels (plotters' convention).
    pub size: f64,
    /// Rendering to a raster backend (plotters puts the baseline of
    /// top-anchored text half a size below the point there, and 0.76 em at
    /// size / 1.24 in SVG).
    pub raster: bool,
}

impl Font {
    fn baseline_drop(&self, size: f64) -> f64 {
        if self.raster {
            0.5 * size
        } else {
            0.76 * size / 1.24
        }
    }
}

fn run_size(font: &Font, level: Level) -> f64 {
    match level {
        Level::Base => font.size,
        Level::Sub | Level::Sup => font.size * SCRIPT_SCALE,
    }
}

/// The width of `s` in pixels.
pub fn width<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, s: &str, font: &Font) -> f64 {
    parse(s).iter().map(|r| run_width(area, r, font)).sum()
}

fn run_width<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, r: &Run, font: &Font) -> f64 {
    let size = run_size(font, r.level);
    let bare: String = r.text.chars().filter(|c| !is_combining(*c)).collect();
    let w = area
        .estimate_text_size(&bare, &TextStyle::from(("sans-serif", size).into_font()))
        .map_or(0.0, |(w, _)| f64::from(w));
    // SVG viewers set the text at size / 1.24 per em; ab_glyph measures at
    // the font's full height (1.164 em for DejaVu Sans).
    if font.raster { w } else { w * 1.164 / 1.24 }
}

/// Paints `s` with its baseline through `at`, aligned as `align` along
/// `dir`.
pub fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: &str,
    at: (f64, f64),
    font: &Font,
    dir: Direction,
    align: Align,
    color: RGBColor,
) -> Result<(), String> {
    let runs = parse(s);
    let total: f64 = runs.iter().map(|r| run_width(area, r, font)).sum();
    let start = match align {
        Align::Start => 0.0,
        Align::Middle => -total / 2.0,
        Align::End => -total,
    };
    // Unit vectors along the text and "down" for its glyphs.
    let (along, down) = match dir {
        Direction::Horizontal => ((1.0, 0.0), (0.0, 1.0)),
        Direction::Up => ((0.0, -1.0), (1.0, 0.0)),
    };
    let mut t = start;
    for r in &runs {
        let size = run_size(font, r.level);
        let shift = match r.level {
            Level::Base => 0.0,
            Level::Sub => SUB_DROP * font.size,
            Level::Sup => -SUP_RISE * font.size,
        };
        let d = shift - font.baseline_drop(size);
        let x = at.0 + t * along.0 + d * down.0;
        let y = at.1 + t * along.1 + d * down.1;
        let mut style = ("sans-serif", size)
            .into_font()
            .color(&color)
            .pos(Pos::new(HPos::Left, VPos::Top));
        if dir == Direction::Up {
            style = style.transform(FontTransform::Rotate270);
        }
        // ab_glyph does not place combining marks: a dot above (γ̇) is
        // drawn as a spacing dot centred over its letter.
        let mut offset = 0.0;
        for (piece, dotted) in pieces(&r.text) {
            let at = |o: f64| {
                (
                    (x + o * along.0).round() as i32,
                    (y + o * along.1).round() as i32,
                )
            };
            area.draw_text(&piece, &style, at(offset))
                .map_err(|e| e.to_string())?;
            let piece_run = Run {
                text: piece.clone(),
                level: r.level,
            };
            let w = run_width(area, &piece_run, font);
            if dotted {
                let last = Run {
                    text: piece.chars().last().map(String::from).unwrap_or_default(),
                    level: r.level,
                };
                let dot = Run {
                    text: "˙".into(),
                    level: r.level,
                };
                let (lw, dw) = (run_width(area, &last, font), run_width(area, &dot, font));
                area.draw_text(
                    "˙",
                    &style,
                    at(offset + w - lw + (lw - dw) / 2.0 + 0.08 * size),
                )
                .map_err(|e| e.to_string())?;
            }
            offset += w;
        }
        t += run_width(area, r, font);
    }
    Ok(())
}

/// `s` as one line of Unicode: scripts whose every character has a Unicode
/// sub- or superscript become those, others keep their markup (`φ_J`).
pub fn plain(s: &str) -> String {
    parse(s)
        .iter()
        .map(|r| match r.level {
            Level::Base => r.text.clone(),
            Level::Sub => r
                .text
                .chars()
                .map(subscript)
                .collect::<Option<String>>()
                .unwrap_or_else(|| braced("_", &r.text)),
            Level::Sup => r
                .text
                .chars()
                .map(superscript)
                .collect::<Option<String>>()
                .unwrap_or_else(|| braced("^", &r.text)),
        })
        .collect()
}

fn braced(mark: &str, t: &str) -> String {
    if t.chars().count() == 1 {
        format!("{mark}{t}")
    } else {
        format!("{mark}{{{t}}}")
    }
}

/// The Unicode superscript of `c`, if there is one.
pub fn superscript(c: char) -> Option<char> {
    Some(match c {
        '0' => '⁰',
        '1' => '¹',
        '2' => '²',
        '3' => '³',
        '4' => '⁴',
        '5' => '⁵',
        '6' => '⁶',
        '7' => '⁷',
        '8' => '⁸',
        '9' => '⁹',
        '-' | '−' => '⁻',
        '+' => '⁺',
        _ => return None,
    })
}

fn subscript(c: char) -> Option<char> {
    Some(match c {
        '0'..='9' => char::from_u32(0x2080 + (c as u32 - '0' as u32))?,
        'a' => 'ₐ',
        'e' => 'ₑ',
        'o' => 'ₒ',
        'x' => 'ₓ',
        'h' => 'ₕ',
        'k' => 'ₖ',
        'l' => 'ₗ',
        'm' => 'ₘ',
        'n' => 'ₙ',
        'p' => 'ₚ',
        's' => 'ₛ',
        't' => 'ₜ',
        'i' => 'ᵢ',
        'r' => 'ᵣ',
        'u' => 'ᵤ',
        'v' => 'ᵥ',
        _ => return None,
    })
}

/// `s` as matplotlib mathtext: scripts in `$_{...}$` / `$^{...}$`, `γ̇` as
/// `$\dot{\gamma}$`, dollar signs escaped.
pub fn mathtext(s: &str) -> String {
    parse(s)
        .iter()
        .map(|r| {
            let t = tex_chars(&r.text, r.level != Level::Base);
            match r.level {
                Level::Base => t,
                Level::Sub => format!("$_{{{}}}$", t),
                Level::Sup => format!("$^{{{}}}$", t),
            }
        })
        .collect()
}

/// Characters for mathtext; inside math (`math`) Greek letters become
/// commands so that they render in every mathtext font set.
fn tex_chars(t: &str, math: bool) -> String {
    let mut out = String::new();
    let mut chars = t.chars().peekable();
    while let Some(c) = chars.next() {
        if chars.peek() == Some(&'\u{0307}') {
            chars.next();
            let inner = greek(c).map_or_else(|| c.to_string(), |g| format!("\\{g}"));
            out.push_str(&format!("$\\dot{{{inner}}}$"));
            continue;
        }
        match (c, greek(c)) {
            ('$', _) => out.push_str("\\$"),
            (_, Some(g)) if math => out.push_str(&format!("\\{g} ")),
            _ => out.push(c),
        }
    }
    if math {
        // `$\dot{x}$` inside math would nest dollars.
        out = out.replace('$', "");
    }
    out
}

fn greek(c: char) -> Option<&'static str> {
    Some(match c {
        'α' => "alpha",
        'β' => "beta",
        'γ' => "gamma",
        'δ' => "delta",
        'ε' => "epsilon",
        'ζ' => "zeta",
        'η' => "eta",
        'σ' => "sigma",
        'τ' => "tau",
        'φ' => "phi",
        'χ' => "chi",
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markup_splits_into_levels() {
        let r = parse("σ_y / (ε / d_s^2), z_{iso} = 4");
        let levels: Vec<(&str, Level)> = r.iter().map(|r| (r.text.as_str(), r.level)).collect();
        assert_eq!(
            levels,
            [
                ("σ", Level::Base),
                ("y", Level::Sub),
                (" / (ε / d", Level::Base),
                ("s", Level::Sub),
                ("2", Level::Sup),
                ("), z", Level::Base),
                ("iso", Level::Sub),
                (" = 4", Level::Base),
            ]
        );
        // A lone mark before a space stays text.
        assert_eq!(parse("a _ b")[0].text, "a _ b");
    }

    #[test]
    fn plain_and_mathtext() {
        assert_eq!(plain("z_0 - z = γ̇ τ_a"), "z₀ - z = γ̇ τₐ");
        assert_eq!(plain("φ_J, d_s^2"), "φ_J, dₛ²");
        assert_eq!(mathtext("σ_y"), "σ$_{y}$");
        assert_eq!(mathtext("γ̇ τ_a"), "$\\dot{\\gamma}$ τ$_{a}$");
        assert_eq!(mathtext("(φ − φ_J)^α"), "(φ − φ$_{J}$)$^{\\alpha }$");
    }
}
