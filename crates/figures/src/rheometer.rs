//! The figures of the rheometer protocols, from a campaign's protocol table
//! (`protocols.csv`) and its point folders:
//!
//! | file stem | figure |
//! |---|---|
//! | `figR1_moduli_vs_amplitude` | `G'` and `G''` against `gamma_0` (log-log), a panel per amplitude sweep `(phi, u, N, seed, omega)`, the yield strain `G' = G''` dashed |
//! | `figR2_moduli_vs_frequency` | `G'` and `G''` against `omega` (log-log), a panel per frequency sweep `(phi, u, N, seed, gamma_0)` |
//! | `figR3_lissajous` | the last cycle of a few amplitudes of one sweep: `sigma / max|sigma|` against `gamma / gamma_0` (elastic) and against `gammadot / (gamma_0 omega)` (viscous) |
//! | `figR4_creep` | `J(t) = gamma(t) / sigma_0` against `t` (log-log), a curve per `sigma_0`, each labelled arrest or flow by its final rate against [`FLOW_RATE`] |
//! | `figR5_startup` | the start-up stress against strain, averaged sample by sample over the seeds, with the seed-averaged peak and the steady stress |
//! | `figR6_stress_sweeps` | the stress sweeps up and down: each stage's mean rate against its stress (log-log), arrested stages at a floor, the static and dynamic yield stresses, the campaign's flow curve at the same `(phi, u)` (drawn only with stress sweeps in the table) |
//!
//! A sweep needs 2 or more points; a figure without its points is skipped
//! with a reason. The numbers drawn go to [`RHEOMETER_FILE`].

use crate::figures::label_num;
use crate::plot::{self, Line, LineKind, Plot, Series, Stroke};
use crate::runs::Csv;
use crate::{Drawn, FigureError, Report, Skipped};
use rheodisk_table::ProtocolRow;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

pub use crate::rheometer_runs::FLOW_RATE;
pub use crate::rheometer_sweeps::SWEEP_FIGURE;

/// Stems of the rheometer figures, in order.
pub const FIGURES: [&str; 5] = [
    "figR1_moduli_vs_amplitude",
    "figR2_moduli_vs_frequency",
    "figR3_lissajous",
    "figR4_creep",
    "figR5_startup",
];

/// File with the numbers behind the rheometer figures, beside them.
pub const RHEOMETER_FILE: &str = "rheometer.json";

/// Most panels of a moduli figure (the sweeps beyond are listed in the
/// notes, not drawn).
pub const MAX_PANELS: usize = 6;

/// Axis label of the moduli.
pub(crate) const MODULI: &str = "moduli G′, G″ / (ε / d_s^2)";
/// Axis label of the strain amplitude.
pub(crate) const AMPLITUDE: &str = "strain amplitude γ_0";
/// Axis label of the angular frequency.
pub(crate) const OMEGA: &str = "angular frequency ω / (ε / m d_s^2)^{1/2}";

/// A figure as panels, with the numbers behind it; or why it is skipped.
pub(crate) type PanelFigure = Result<(String, Vec<Plot>, Value), String>;

/// Two numbers read back from files are the same state-point value.
pub(crate) fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// One sweep: its rows sorted by the swept parameter.
#[derive(Debug, Clone)]
pub(crate) struct Sweep<'a> {
    /// `(phi, u, N, seed)` of the sweep.
    pub(crate) state: (f64, f64, usize, u64),
    /// The fixed drive parameter (omega of an amplitude sweep, gamma_0 of
    /// a frequency sweep).
    pub(crate) fixed: f64,
    /// Its rows with `(swept value, row)`.
    pub(crate) rows: Vec<(f64, &'a ProtocolRow)>,
}

impl Sweep<'_> {
    /// The state in the figures' markup.
    pub(crate) fn label(&self) -> String {
        let (phi, u, n, seed) = self.state;
        format!(
            "φ = {}, u = {}, N = {n}, seed {seed}",
            label_num(phi),
            label_num(u)
        )
    }
}

/// The oscillation rows grouped into sweeps of `swept` (`amplitude` when
/// `by_amplitude`, else `omega`) at a fixed other parameter; sweeps with 2
/// or more values, in table order of their first row.
pub(crate) fn sweeps(rows: &[ProtocolRow], by_amplitude: bool) -> Vec<Sweep<'_>> {
    let mut out: Vec<Sweep<'_>> = Vec::new();
    for r in rows.iter().filter(|r| r.protocol == "oscillation") {
        let (Some(a), Some(w), Some(_), Some(_)) = (r.amplitude, r.omega, r.storage, r.loss) else {
            continue;
        };
        let (fixed, swept) = if by_amplitude { (w, a) } else { (a, w) };
        let state = (r.phi, r.u, r.n, r.seed);
        let found = out.iter_mut().find(|s| {
            same(s.state.0, r.phi)
                && same(s.state.1, r.u)
                && s.state.2 == r.n
                && s.state.3 == r.seed
                && same(s.fixed, fixed)
        });
        match found {
            Some(s) => s.rows.push((swept, r)),
            None => out.push(Sweep {
                state,
                fixed,
                rows: vec![(swept, r)],
            }),
        }
    }
    for s in &mut out {
        s.rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        s.rows.dedup_by(|a, b| same(a.0, b.0));
    }
    out.retain(|s| s.rows.len() >= 2);
    out
}

/// A panel letter: `(a)`, `(b)`, ...
pub(crate) fn letter(k: usize) -> String {
    format!("({})", char::from(b'a' + (k % 26) as u8))
}

/// The `G'`, `G''` panel of one sweep, with the yield strain (amplitude
/// sweeps) as a dashed line; and its numbers.
fn moduli_panel(k: usize, s: &Sweep<'_>, by_amplitude: bool) -> (Plot, Value) {
    let points = |f: fn(&ProtocolRow) -> (Option<f64>, Option<f64>)| -> Vec<(f64, f64, f64)> {
        s.rows
            .iter()
            .filter_map(|&(x, r)| {
                let (v, e) = f(r);
                Some((x, v?, e.unwrap_or(f64::NAN)))
            })
            .collect()
    };
    let storage = points(|r| (r.storage, r.storage_err));
    let loss = points(|r| (r.loss, r.loss_err));
    let mut plot = Plot {
        title: if by_amplitude {
            format!("{} {}, ω = {}", letter(k), s.label(), label_num(s.fixed))
        } else {
            format!("{} {}, γ_0 = {}", letter(k), s.label(), label_num(s.fixed))
        },
        x_label: if by_amplitude { AMPLITUDE } else { OMEGA }.into(),
        y_label: MODULI.into(),
        x_log: true,
        y_log: true,
        series: vec![
            Series {
                label: "G′ (storage)".into(),
                color: 0,
                points: storage.clone(),
            },
            Series {
                label: "G″ (loss)".into(),
                color: 1,
                points: loss.clone(),
            },
        ],
        ..Plot::default()
    };
    let xs: Vec<f64> = s.rows.iter().map(|r| r.0).collect();
    let gp: Vec<f64> = storage.iter().map(|p| p.1).collect();
    let gpp: Vec<f64> = loss.iter().map(|p| p.1).collect();
    let crossing = if by_amplitude && gp.len() == xs.len() && gpp.len() == xs.len() {
        rheo_models::oscillatory::yield_strain(&xs, &gp, &gpp)
    } else {
        None
    };
    if let Some(y) = crossing {
        let positive: Vec<f64> = gp
            .iter()
            .chain(&gpp)
            .copied()
            .filter(|v| v.is_finite() && *v > 0.0)
            .collect();
        let lo = positive.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = positive.iter().copied().fold(0.0, f64::max);
        if lo < hi {
            plot.lines.push(Line {
                label: Some(format!("yield strain γ_y = {} (G′ = G″)", sig(y))),
                color: None,
                stroke: Stroke::Dashed,
                points: vec![(y, lo), (y, hi)],
                name: "yield strain".into(),
                kind: LineKind::Guide,
                flag: None,
            });
        }
    }
    let dropped = storage.iter().chain(&loss).filter(|p| !(p.1 > 0.0)).count();
    let value = json!({
        "phi": s.state.0, "u": s.state.1, "N": s.state.2, "seed": s.state.3,
        if by_amplitude { "omega" } else { "amplitude" }: s.fixed,
        if by_amplitude { "amplitudes" } else { "omegas" }: xs,
        "storage": gp, "loss": gpp,
        "yield_strain": crossing,
        // The linear-regime plateau: G' at the smallest amplitude.
        "storage_at_smallest": gp.first(),
        "points_not_drawn_on_log_axes": dropped,
    });
    (plot, value)
}

/// `x` to three significant digits in the figures' markup.
pub(crate) fn sig(x: f64) -> String {
    let s = format!("{x:.2e}");
    let v: f64 = s.parse().unwrap_or(x);
    label_num(v)
}

/// Figure R1 or R2: a panel per sweep (at most [`MAX_PANELS`]).
fn moduli_figure(rows: &[ProtocolRow], by_amplitude: bool, notes: &mut Vec<String>) -> PanelFigure {
    let all = sweeps(rows, by_amplitude);
    if all.is_empty() {
        return Err(format!(
            "needs an oscillation sweep of 2 or more {} at one {} (a protocol grid {}(..))",
            if by_amplitude {
                "amplitudes"
            } else {
                "frequencies"
            },
            if by_amplitude { "omega" } else { "amplitude" },
            if by_amplitude {
                "Amplitude"
            } else {
                "Frequency"
            },
        ));
    }
    if all.len() > MAX_PANELS {
        notes.push(format!(
            "{}: {} sweeps, the first {MAX_PANELS} drawn",
            if by_amplitude { FIGURES[0] } else { FIGURES[1] },
            all.len()
        ));
    }
    let (panels, values): (Vec<Plot>, Vec<Value>) = all
        .iter()
        .take(MAX_PANELS)
        .enumerate()
        .map(|(k, s)| moduli_panel(k, s, by_amplitude))
        .unzip();
    let title = if by_amplitude {
        "Amplitude sweeps: storage and loss moduli"
    } else {
        "Frequency sweeps: storage and loss moduli"
    };
    Ok((title.to_owned(), panels, json!({ "sweeps": values })))
}

/// Draws the rheometer figures that `rows` (and the point folders under
/// `workspace`, for figures R3-R5) allow into `out` (created if needed);
/// writes [`RHEOMETER_FILE`] there. With stress sweeps in `rows` it draws
/// [`SWEEP_FIGURE`] too, with the flow curve of the campaign's `table.csv`
/// beside `workspace` when there is one.
pub fn draw_rheometer_figures(
    rows: &[ProtocolRow],
    workspace: Option<&Path>,
    out: &Path,
) -> Result<Report, FigureError> {
    std::fs::create_dir_all(out).map_err(|source| FigureError::Io {
        path: out.to_owned(),
        source,
    })?;
    let mut notes = vec![format!("{} protocol rows", rows.len())];
    let no_folders = || "needs the campaign's point folders (workspace/)".to_owned();
    let figures: Vec<(&'static str, PanelFigure)> = vec![
        (FIGURES[0], moduli_figure(rows, true, &mut notes)),
        (FIGURES[1], moduli_figure(rows, false, &mut notes)),
        (
            FIGURES[2],
            workspace.map_or_else(
                || Err(no_folders()),
                |w| crate::rheometer_runs::lissajous(rows, w),
            ),
        ),
        (
            FIGURES[3],
            workspace.map_or_else(
                || Err(no_folders()),
                |w| crate::rheometer_runs::creep(rows, w),
            ),
        ),
        (
            FIGURES[4],
            workspace.map_or_else(
                || Err(no_folders()),
                |w| crate::rheometer_runs::startup(rows, w),
            ),
        ),
    ];
    let mut figures = figures;
    if rows.iter().any(|r| r.protocol == "stress_sweep") {
        let table = workspace
            .and_then(Path::parent)
            .map(|d| d.join(rheodisk_table::table::TABLE_FILE))
            .filter(|p| p.exists())
            .and_then(|p| rheodisk_table::table::read(&p).ok())
            .unwrap_or_default();
        figures.push((
            SWEEP_FIGURE,
            crate::rheometer_sweeps::stress_sweeps(rows, &table),
        ));
    }
    let mut drawn = Vec::new();
    let mut skipped = Vec::new();
    let mut numbers = serde_json::Map::new();
    for (name, fig) in figures {
        match fig {
            Ok((title, panels, value)) => {
                let stem = out.join(name);
                let files = render(&title, &panels, &stem)?;
                numbers.insert(name.into(), value);
                drawn.push(Drawn { name, title, files });
            }
            Err(reason) => {
                numbers.insert(name.into(), json!({ "skipped": reason }));
                skipped.push(Skipped { name, reason });
            }
        }
    }
    let path = crate::write_json(&out.join(RHEOMETER_FILE), &Value::Object(numbers))?;
    Ok(Report {
        drawn,
        skipped,
        fits: path,
        notes,
    })
}

/// The panels side by side under the figure's title; PNG, SVG, CSV and
/// script.
fn render(title: &str, panels: &[Plot], stem: &Path) -> Result<Vec<PathBuf>, FigureError> {
    let size = if panels.len() == 1 {
        (900, 640)
    } else {
        (640, 560)
    };
    let mut files = plot::render_panels(title, panels, size, stem)?;
    files.extend(crate::export::write_panels(title, panels, stem)?);
    Ok(files)
}

/// Reads the time series of point `id` under `workspace`.
pub(crate) fn timeseries(workspace: &Path, id: &str) -> Result<Csv, String> {
    let path = workspace.join(id).join(crate::runs::TIMESERIES_FILE);
    Csv::read(&path).map_err(|e| e.to_string())
}
