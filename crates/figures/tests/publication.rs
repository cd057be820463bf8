//! Figures 1-4 of the fixture table (`tests/data/fixture_table.csv`, made
//! from known laws with seeded noise, see `tests/figures.rs`) as a reader
//! sees them: every decade of a log axis carries a tick label (read from the
//! SVG text), no text shows ASCII markup (`z_0`), every legend entry names a
//! drawn series, each CSV holds exactly the plotted points (one SVG marker
//! per data row, the data rows equal to the table's), and each `figN.py`
//! redraws its PNG with matplotlib (skipped with a message when python3
//! cannot import matplotlib; `PYTHON` names another interpreter).

use rheodisk_figures::axes::parse_label;
use rheodisk_figures::{FIGURES, FigureOptions, draw_figures_with};
use rheodisk_table::table;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

fn out_dir() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("figures-publication");
        let _ = std::fs::remove_dir_all(&dir);
        let rows = table::read(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fixture_table.csv"),
        )
        .unwrap();
        let options = FigureOptions {
            residual_panel: true,
        };
        let report = draw_figures_with(&rows, &dir, &options).unwrap();
        assert_eq!(report.drawn.len(), FIGURES.len(), "{:?}", report.skipped);
        dir
    })
}

/// The contents of the SVG's `<text>` elements.
fn svg_texts(svg: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find("<text") {
        rest = &rest[i..];
        let open = rest.find('>').unwrap() + 1;
        let close = rest.find("</text>").unwrap();
        out.push(
            rest[open..close]
                .replace("&lt;", "<")
                .replace("&gt;", ">")
                .replace("&quot;", "\"")
                .replace("&#39;", "'")
                .replace("&amp;", "&"),
        );
        rest = &rest[close..];
    }
    out
}

#[derive(Debug)]
struct Row {
    series: String,
    kind: String,
    x: f64,
    y: f64,
}

/// A CSV line split on commas outside quotes.
fn fields(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(String::new()),
            _ => out.last_mut().unwrap().push(c),
        }
    }
    out
}

fn csv_rows(name: &str) -> Vec<Row> {
    let text = std::fs::read_to_string(out_dir().join(format!("{name}.csv"))).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("series,kind,x,y,yerr"));
    lines
        .map(|l| {
            let f = fields(l);
            assert_eq!(f.len(), 5, "{l}");
            Row {
                series: f[0].clone(),
                kind: f[1].clone(),
                x: f[2].parse().unwrap(),
                y: f[3].parse().unwrap(),
            }
        })
        .collect()
}

fn script(name: &str) -> String {
    std::fs::read_to_string(out_dir().join(format!("{name}.py"))).unwrap()
}

fn log_axes(name: &str) -> (bool, bool) {
    let s = script(name);
    (s.contains("\nXLOG = True"), s.contains("\nYLOG = True"))
}

#[test]
fn every_decade_of_a_log_axis_is_labelled() {
    for name in FIGURES {
        let svg = std::fs::read_to_string(out_dir().join(format!("{name}.svg"))).unwrap();
        let ticks: Vec<f64> = svg_texts(&svg)
            .iter()
            .filter_map(|t| parse_label(t))
            .collect();
        let rows = csv_rows(name);
        let data: Vec<&Row> = rows.iter().filter(|r| r.kind == "data").collect();
        let (x_log, y_log) = log_axes(name);
        for (log, values) in [
            (x_log, data.iter().map(|r| r.x).collect::<Vec<_>>()),
            (y_log, data.iter().map(|r| r.y).collect()),
        ] {
            if !log {
                continue;
            }
            let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let has = |v: f64| ticks.iter().any(|t| (t / v - 1.0).abs() < 1e-9);
            for k in lo.log10().ceil() as i32..=hi.log10().floor() as i32 {
                assert!(has(10f64.powi(k)), "{name}: no label at 1e{k} ({ticks:?})");
            }
            // Every plotted value lies within half a decade of a label.
            for v in values {
                assert!(
                    ticks
                        .iter()
                        .any(|t| *t > 0.0 && (t.log10() - v.log10()).abs() <= 0.5),
                    "{name}: {v} is far from every label {ticks:?}"
                );
            }
        }
    }
}

#[test]
fn texts_use_real_scripts_not_ascii_markup() {
    for name in FIGURES {
        let svg = std::fs::read_to_string(out_dir().join(format!("{name}.svg"))).unwrap();
        for t in svg_texts(&svg) {
            for bad in ["z_0", "tau_a", "phi_J", "sigma_y", "_", "^", "e-0"] {
                assert!(!t.contains(bad), "{name}: text `{t}` contains `{bad}`");
            }
        }
        let texts = svg_texts(&svg).concat();
        if name.starts_with("fig1") {
            assert!(
                texts.contains("(ε / m d") && texts.contains("σ / (ε / d"),
                "{texts}"
            );
        }
    }
}

/// `(series, kind) -> label` of the script's STYLE table.
fn styles(name: &str) -> BTreeMap<(String, String), Option<String>> {
    let s = script(name);
    let start = s.find("STYLE = {\n").unwrap() + "STYLE = {\n".len();
    let end = start + s[start..].find("\n}").unwrap();
    s[start..end]
        .lines()
        .map(|l| {
            let l = l.trim().trim_start_matches('(');
            let (series, rest) = l[2..].split_once("\", \"").unwrap();
            let (kind, rest) = rest.split_once('"').unwrap();
            let label = rest.split_once("label=").unwrap().1;
            let label = (!label.starts_with("None")).then(|| label.to_owned());
            ((series.to_owned(), kind.to_owned()), label)
        })
        .collect()
}

#[test]
fn legends_list_only_drawn_series_and_csvs_hold_the_plotted_points() {
    for name in FIGURES {
        let rows = csv_rows(name);
        let groups: BTreeSet<(String, String)> = rows
            .iter()
            .map(|r| (r.series.clone(), r.kind.clone()))
            .collect();
        let styles = styles(name);
        // The script styles exactly the CSV's groups; every group with a
        // legend entry is drawn (points, or 2 or more for a line).
        let styled: BTreeSet<(String, String)> = styles.keys().cloned().collect();
        assert_eq!(styled, groups, "{name}");
        for ((series, kind), label) in &styles {
            let n = rows
                .iter()
                .filter(|r| &r.series == series && &r.kind == kind)
                .count();
            let needed = if kind == "data" || kind == "residual" {
                1
            } else {
                2
            };
            assert!(n >= needed, "{name}: {series} ({kind}) has {n} points");
            if kind == "fit" && label.is_none() && name.starts_with("fig1") {
                assert!(n >= 100, "{name}: {series} fit drawn with {n} points only");
            }
        }
        // One SVG marker per data and residual row, plus one per legend
        // entry of a data series.
        let svg = std::fs::read_to_string(out_dir().join(format!("{name}.svg"))).unwrap();
        let markers = svg.matches("<polygon").count();
        let points = rows
            .iter()
            .filter(|r| r.kind == "data" || r.kind == "residual")
            .count();
        let legend = styles
            .iter()
            .filter(|((_, k), l)| k == "data" && l.is_some())
            .count();
        assert_eq!(markers, points + legend, "{name}");
        // Lines stay within the data's x range.
        let data_x: Vec<f64> = rows
            .iter()
            .filter(|r| r.kind == "data")
            .map(|r| r.x)
            .collect();
        let lo = data_x.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = data_x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        for r in rows.iter().filter(|r| r.kind != "data") {
            assert!(
                r.x >= lo * (1.0 - 1e-9) && r.x <= hi * (1.0 + 1e-9),
                "{name}: {} ({}) at x = {} outside [{lo}, {hi}]",
                r.series,
                r.kind,
                r.x
            );
        }
    }
    // Figure 1a's data are the table's rows at its packing fraction.
    let table =
        table::read(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fixture_table.csv"))
            .unwrap();
    let mut from_table: Vec<(f64, f64)> = table
        .iter()
        .filter(|r| r.phi == 0.82)
        .map(|r| (r.gammadot, r.sigma))
        .collect();
    let mut from_csv: Vec<(f64, f64)> = csv_rows(FIGURES[0])
        .iter()
        .filter(|r| r.kind == "data")
        .map(|r| (r.x, r.y))
        .collect();
    from_table.sort_by(|a, b| a.partial_cmp(b).unwrap());
    from_csv.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(from_csv.len(), from_table.len());
    for (a, b) in from_csv.iter().zip(&from_table) {
        assert!((a.0 / b.0 - 1.0).abs() < 1e-12 && (a.1 / b.1 - 1.0).abs() < 1e-12);
    }
    // The residual panel of figure 1a is in its CSV.
    assert!(csv_rows(FIGURES[0]).iter().any(|r| r.kind == "residual"));
}

#[test]
fn every_script_redraws_its_figure_with_matplotlib() {
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = Command::new(&python)
        .args(["-c", "import matplotlib"])
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        println!("skipped: `{python} -c \"import matplotlib\"` fails (pip install matplotlib)");
        return;
    }
    let dir = out_dir();
    for name in FIGURES {
        let png = dir.join(format!("{name}_redrawn.png"));
        let out = Command::new(&python)
            .arg(dir.join(format!("{name}.py")))
            .arg(&png)
            .env("MPLBACKEND", "Agg")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}.py: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{name}");
        assert!(bytes.len() > 10_000, "{name}: {} bytes", bytes.len());
    }
}
