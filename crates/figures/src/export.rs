//! Every figure as data: `stem.csv` with exactly the plotted points and
//! `stem.py`, a matplotlib script that redraws the figure from it.
//!
//! The CSV has the columns `series,kind,x,y,yerr`: `kind` is `data` (the
//! markers, `yerr` their error bar or empty), `fit`, `law`, `guide` or
//! `trace` (the drawn points of a line, clipped to the data range as in the
//! PNG; a trace is a measured time series) or `residual` (the residual
//! panel). The script holds the styles, labels and
//! scales, so that a figure is restyled without rerunning anything:
//! `python3 stem.py [OUT.png]` (default `stem_mpl.png` beside it).

use crate::FigureError;
use crate::paint::{Sample, legend_entries};
use crate::plot::{FLAGGED_GREY, Plot, Shape, Stroke, color_of};
use crate::text::{mathtext, plain};
use plotters::style::RGBColor;
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One drawn element: its CSV name and kind, style and points.
#[derive(Debug, Clone)]
pub struct Element {
    /// The `series` column.
    pub series: String,
    /// The `kind` column.
    pub kind: &'static str,
    /// Legend text in the figure's markup (`None`: no entry).
    pub label: Option<String>,
    /// Colour.
    pub color: RGBColor,
    /// Marker (data and residuals) or `None` for a line.
    pub marker: Option<Shape>,
    /// Line style.
    pub stroke: Stroke,
    /// `(x, y, yerr)`; `yerr` is NaN for lines and points without a bar.
    pub points: Vec<(f64, f64, f64)>,
}

/// The elements of `plot` as drawn: data series with points, lines with 2 or
/// more drawn points, residual series.
pub fn elements(plot: &Plot) -> Vec<Element> {
    let mut out = Vec::new();
    let mut names = BTreeSet::new();
    let mut unique = |base: String| {
        let mut name = base.clone();
        let mut k = 2;
        while !names.insert(name.clone()) {
            name = format!("{base} #{k}");
            k += 1;
        }
        name
    };
    let entries = legend_entries(plot);
    let listed = |label: &str| entries.iter().any(|(_, t)| t.starts_with(label));
    for s in &plot.series {
        let points = plot.drawn_points(s);
        if points.is_empty() {
            continue;
        }
        out.push(Element {
            series: unique(plain(&s.label)),
            kind: "data",
            label: (!s.label.is_empty() && listed(&s.label)).then(|| s.label.clone()),
            color: color_of(Some(s.color)),
            marker: Some(Shape::of(s.color)),
            stroke: Stroke::Solid,
            points,
        });
    }
    for (i, l) in plot.lines.iter().enumerate() {
        let points: Vec<(f64, f64, f64)> = plot
            .drawn_line(l)
            .into_iter()
            .map(|(x, y)| (x, y, f64::NAN))
            .collect();
        if points.len() < 2 {
            continue;
        }
        let base = if !l.name.is_empty() {
            l.name.clone()
        } else if let Some(label) = &l.label {
            plain(label)
        } else {
            format!("line {}", i + 1)
        };
        let (color, stroke) = match l.flag {
            Some(_) => (FLAGGED_GREY, Stroke::Dashed),
            None => (color_of(l.color), l.stroke),
        };
        let label = l.label.as_ref().map(|t| match &l.flag {
            Some(f) => format!("{t} (flagged: {f})"),
            None => t.clone(),
        });
        out.push(Element {
            series: unique(base),
            kind: l.kind.as_str(),
            label,
            color,
            marker: None,
            stroke,
            points,
        });
    }
    for (s, points) in plot.drawn_residuals() {
        out.push(Element {
            series: unique(format!("{} residual", plain(&s.label))),
            kind: "residual",
            label: None,
            color: color_of(Some(s.color)),
            marker: Some(Shape::of(s.color)),
            stroke: Stroke::Solid,
            points,
        });
    }
    out
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

fn number(v: f64) -> String {
    if v.is_finite() {
        format!("{v:e}")
    } else {
        String::new()
    }
}

/// Appends the rows of `plot` to `s`, each after `prefix` (`""`, or the
/// panel's `"k,"`).
fn push_rows(s: &mut String, prefix: &str, plot: &Plot) {
    for e in elements(plot) {
        let name = csv_field(&e.series);
        for &(x, y, err) in &e.points {
            let _ = writeln!(
                s,
                "{prefix}{name},{},{},{},{}",
                e.kind,
                number(x),
                number(y),
                number(err)
            );
        }
    }
}

/// The CSV text of `plot`.
pub fn csv(plot: &Plot) -> String {
    let mut s = String::from("series,kind,x,y,yerr\n");
    push_rows(&mut s, "", plot);
    s
}

/// A Python string literal (raw where possible).
fn py(s: &str) -> String {
    if s.contains('"') || s.ends_with('\\') || s.contains('\n') {
        format!("{s:?}")
    } else {
        format!("r\"{s}\"")
    }
}

fn hex(c: RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

fn mpl_linestyle(s: Stroke) -> &'static str {
    match s {
        Stroke::Solid => "-",
        Stroke::Dashed => "--",
        Stroke::Dotted => ":",
    }
}

/// The `STYLE` entries (`(series, kind): dict(...)`, one a line, with
/// `indent`) and the `KEYS` entries of `plot`.
fn styles_and_keys(plot: &Plot, indent: &str) -> (String, String) {
    let mut styles = String::new();
    for e in elements(plot) {
        let label = e
            .label
            .as_deref()
            .map_or("None".into(), |l| py(&mathtext(l)));
        let how = match e.marker {
            Some(m) => format!("marker=\"{}\"", m.matplotlib()),
            None => format!("linestyle=\"{}\"", mpl_linestyle(e.stroke)),
        };
        let _ = writeln!(
            styles,
            "{indent}({}, \"{}\"): dict(label={label}, color=\"{}\", {how}),",
            py(&e.series),
            e.kind,
            hex(e.color)
        );
    }
    let mut keys = String::new();
    for (sample, label) in legend_entries(plot) {
        // Legend entries of drawn elements come with them; keys of line
        // styles are listed here.
        if let Sample::Line(stroke, c) = sample
            && !elements(plot)
                .iter()
                .any(|e| e.label.as_deref() == Some(label.as_str()))
        {
            let _ = writeln!(
                keys,
                "{indent}({}, \"{}\", \"{}\"),",
                py(&mathtext(&label)),
                mpl_linestyle(stroke),
                hex(c)
            );
        }
    }
    (styles, keys)
}

/// The matplotlib script that redraws `plot` from `stem.csv`.
pub fn script(plot: &Plot, stem: &str) -> String {
    let (styles, keys) = styles_and_keys(plot, "    ");
    let residual_label = plot
        .residuals
        .as_ref()
        .map_or("None".into(), |r| py(&mathtext(&r.y_label)));
    let bool_py = |b: bool| if b { "True" } else { "False" };
    TEMPLATE
        .replace("@STEM@", stem)
        .replace("@TITLE@", &py(&mathtext(&plot.title)))
        .replace("@XLABEL@", &py(&mathtext(&plot.x_label)))
        .replace("@YLABEL@", &py(&mathtext(&plot.y_label)))
        .replace("@RLABEL@", &residual_label)
        .replace("@XLOG@", bool_py(plot.x_log))
        .replace("@YLOG@", bool_py(plot.y_log))
        .replace("@STYLES@", &styles)
        .replace("@KEYS@", &keys)
}

const TEMPLATE: &str = r##"#!/usr/bin/env python3
"""Redraws @STEM@ from @STEM@.csv (written by `rheodisk figures`).

    python3 @STEM@.py [OUT.png]      (default: @STEM@_mpl.png beside this file)

The CSV holds exactly the points of the rheodisk figure (columns series,
kind, x, y, yerr; kind is data, fit, law, guide or residual). Restyle by
editing the labels, scales and STYLE below.
"""
import csv
import os
import sys

import matplotlib

if "MPLBACKEND" not in os.environ:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt

HERE = os.path.dirname(os.path.abspath(__file__))
CSV = os.path.join(HERE, "@STEM@.csv")
TITLE = @TITLE@
XLABEL = @XLABEL@
YLABEL = @YLABEL@
RESIDUAL_YLABEL = @RLABEL@
XLOG = @XLOG@
YLOG = @YLOG@
# (series, kind) -> how it is drawn; label None: no legend entry.
STYLE = {
@STYLES@}
# Legend keys for line styles: (text, linestyle, colour).
KEYS = [
@KEYS@]


def read(path):
    groups = {}
    with open(path, newline="", encoding="utf-8") as f:
        for row in csv.DictReader(f):
            xs, ys, es = groups.setdefault((row["series"], row["kind"]), ([], [], []))
            xs.append(float(row["x"]))
            ys.append(float(row["y"]))
            es.append(float(row["yerr"]) if row["yerr"] else 0.0)
    return groups


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "@STEM@_mpl.png")
    groups = read(CSV)
    residuals = any(kind == "residual" for _, kind in groups)
    if residuals:
        fig, (ax, rax) = plt.subplots(
            2, 1, sharex=True, figsize=(7.0, 6.6), gridspec_kw=dict(height_ratios=[3, 1])
        )
    else:
        fig, ax = plt.subplots(figsize=(7.0, 5.0))
        rax = None
    for (series, kind), (xs, ys, es) in groups.items():
        style = dict(STYLE.get((series, kind), {}))
        label = style.pop("label", None)
        target = rax if kind == "residual" else ax
        if kind in ("data", "residual"):
            target.errorbar(
                xs, ys, yerr=es if any(es) else None, linestyle="none", markersize=5,
                alpha=0.75, capsize=2, elinewidth=0.8, label=label if kind == "data" else None,
                **style,
            )
        else:
            target.plot(xs, ys, linewidth=1.5, label=label, **style)
    for text, linestyle, color in KEYS:
        ax.plot([], [], color=color, linestyle=linestyle, linewidth=1.5, label=text)
    if XLOG:
        ax.set_xscale("log")
    if YLOG:
        ax.set_yscale("log")
    ax.set_title(TITLE)
    ax.set_ylabel(YLABEL)
    if rax is not None:
        rax.axhline(0.0, color="#969696", linestyle="--", linewidth=1.0)
        rax.set_ylabel(RESIDUAL_YLABEL)
        rax.set_xlabel(XLABEL)
    else:
        ax.set_xlabel(XLABEL)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize="small", framealpha=0.85)
    fig.tight_layout()
    fig.savefig(out, dpi=150)


if __name__ == "__main__":
    main()
"##;

/// The CSV text of a figure of side-by-side `panels`: the columns of
/// [`csv`] after a `panel` column (0 for the left panel).
pub fn csv_panels(panels: &[Plot]) -> String {
    let mut s = String::from("panel,series,kind,x,y,yerr\n");
    for (k, plot) in panels.iter().enumerate() {
        push_rows(&mut s, &format!("{k},"), plot);
    }
    s
}

/// The matplotlib script that redraws a figure of side-by-side `panels`
/// titled `title` from `stem.csv`.
pub fn script_panels(title: &str, panels: &[Plot], stem: &str) -> String {
    let bool_py = |b: bool| if b { "True" } else { "False" };
    let mut list = String::new();
    for plot in panels {
        let (styles, keys) = styles_and_keys(plot, "            ");
        let _ = write!(
            list,
            "    dict(\n        title={},\n        xlabel={},\n        ylabel={},\n        xlog={},\n        ylog={},\n        style={{\n{styles}        }},\n        keys=[\n{keys}        ],\n    ),\n",
            py(&mathtext(&plot.title)),
            py(&mathtext(&plot.x_label)),
            py(&mathtext(&plot.y_label)),
            bool_py(plot.x_log),
            bool_py(plot.y_log),
        );
    }
    PANELS_TEMPLATE
        .replace("@STEM@", stem)
        .replace("@TITLE@", &py(&mathtext(title)))
        .replace("@PANELS@", &list)
}

/// Writes `stem.csv` and `stem.py` for a figure of side-by-side `panels`;
/// returns the two files.
pub fn write_panels(
    title: &str,
    panels: &[Plot],
    stem: &Path,
) -> Result<Vec<PathBuf>, FigureError> {
    write_files(stem, csv_panels(panels), |name| {
        script_panels(title, panels, name)
    })
}

/// Writes `stem.csv` and `stem.py` for `plot`; returns the two files.
pub fn write(plot: &Plot, stem: &Path) -> Result<Vec<PathBuf>, FigureError> {
    write_files(stem, csv(plot), |name| script(plot, name))
}

/// Writes `csv` to `stem.csv` and the script `script(name)` (with `name`
/// the stem's file name) to `stem.py`.
fn write_files(
    stem: &Path,
    csv: String,
    script: impl FnOnce(&str) -> String,
) -> Result<Vec<PathBuf>, FigureError> {
    let name = stem
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let csv_path = stem.with_extension("csv");
    let py_path = stem.with_extension("py");
    for (path, text) in [(&csv_path, csv), (&py_path, script(&name))] {
        std::fs::write(path, text).map_err(|source| FigureError::Io {
            path: path.clone(),
            source,
        })?;
    }
    Ok(vec![csv_path, py_path])
}

const PANELS_TEMPLATE: &str = r##"#!/usr/bin/env python3
"""Redraws @STEM@ from @STEM@.csv (written by `rheodisk figures`).

    python3 @STEM@.py [OUT.png]      (default: @STEM@_mpl.png beside this file)

The CSV holds exactly the points of the rheodisk figure's panels (columns
panel, series, kind, x, y, yerr; panel 0 is the left one; kind is data, fit,
law or guide). Restyle by editing TITLE and PANELS below.
"""
import csv
import os
import sys

import matplotlib

if "MPLBACKEND" not in os.environ:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt

HERE = os.path.dirname(os.path.abspath(__file__))
CSV = os.path.join(HERE, "@STEM@.csv")
TITLE = @TITLE@
# Per panel: labels, scales, (series, kind) -> how it is drawn (label None:
# no legend entry), and legend keys for line styles (text, linestyle, colour).
PANELS = [
@PANELS@]


def read(path):
    groups = {}
    with open(path, newline="", encoding="utf-8") as f:
        for row in csv.DictReader(f):
            key = (int(row["panel"]), row["series"], row["kind"])
            xs, ys, es = groups.setdefault(key, ([], [], []))
            xs.append(float(row["x"]))
            ys.append(float(row["y"]))
            es.append(float(row["yerr"]) if row["yerr"] else 0.0)
    return groups


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "@STEM@_mpl.png")
    groups = read(CSV)
    fig, axes = plt.subplots(1, len(PANELS), figsize=(4.2 * len(PANELS), 4.4), squeeze=False)
    for k, (ax, panel) in enumerate(zip(axes[0], PANELS)):
        for (p, series, kind), (xs, ys, es) in groups.items():
            if p != k:
                continue
            style = dict(panel["style"].get((series, kind), {}))
            label = style.pop("label", None)
            if kind == "data":
                ax.errorbar(
                    xs, ys, yerr=es if any(es) else None, linestyle="none", markersize=4,
                    alpha=0.75, capsize=2, elinewidth=0.8, label=label, **style,
                )
            else:
                ax.plot(xs, ys, linewidth=1.5, label=label, **style)
        for text, linestyle, color in panel["keys"]:
            ax.plot([], [], color=color, linestyle=linestyle, linewidth=1.5, label=text)
        if panel["xlog"]:
            ax.set_xscale("log")
        if panel["ylog"]:
            ax.set_yscale("log")
        ax.set_title(panel["title"], fontsize="medium")
        ax.set_xlabel(panel["xlabel"])
        ax.set_ylabel(panel["ylabel"])
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize="x-small", framealpha=0.85)
    fig.suptitle(TITLE)
    fig.tight_layout()
    fig.savefig(out, dpi=150)


if __name__ == "__main__":
    main()
"##;
