//! The figures of Irani, Chaudhuri & Heussinger, PRL 112, 188303 (2014),
//! drawn from a rheodisk campaign table, with the rheo-models fits.
//!
//! | file stem | figure |
//! |---|---|
//! | `fig1a_flow_curves_fixed_phi` | `sigma` against `gammadot`, one curve per `u` at one `phi`; fluidity-model (u > 0) or Bagnold (u = 0) fits solid, both fitted up to `BAGNOLD_MAX_RATE` where the disks' softness does not bend the curve yet, Herschel-Bulkley dotted over the curve's rates; flagged fits ([`fit_flag`]) dashed grey; optional residual panel ([`FigureOptions`]) |
//! | `fig1b_flow_curves_fixed_u` | the same, one curve per `phi` at one `u` |
//! | `fig2_yield_stress` | `sigma_y` against `phi` per `u`, with the repulsive law `A (phi - phi_J)^alpha` fitted to `u = 0` |
//! | `fig3a_z_fixed_phi`, `fig3b_z_fixed_u` | `z` against `gammadot` (the sets of figure 1), with `z_iso = 4` |
//! | `fig3c_z0_vs_phi` | `z_0` against `phi` per `u`, with `z_0 - 4 = zeta_0 (phi - phi_J)^(1/2)` fitted to `u = 0` |
//! | `fig4a_yield_stress_collapse` | Eq. 2: `sigma_y / dphi^alpha` against `u^(1/2) dz^(3/2) / dphi^alpha` |
//! | `fig4b_connectivity_collapse` | `z_0 - z` against `gammadot tau_a`, `tau_a = c_a / u`, `c_a` from the rates where the weak curves' `z_0 - z` reaches `D = 0.25` ([`rheo_models::connectivity`]) |
//! | `fig5_shear_band` | from one run folder ([`band`]): the local shear rate over the reference rate, `z(y)` with the global `z` and `z_iso = 4`, and `v_x(y)`, against `y` |
//! | `fig5_space_time` | from one run folder's `profiles.csv`: local shear rate over the reference rate, colour against strain and `y` (PNG; SVG too up to [`band::SVG_MAX_CELLS`] cells) |
//! | `figR1_moduli_vs_amplitude` ... `figR5_startup` | from a campaign's protocol table and point folders ([`rheometer`]): `G'`, `G''` against `gamma_0` and `omega`, Lissajous curves, creep compliance, seed-averaged start-up |
//! | `figS1_stress_control` | from stress-controlled run folders ([`stress`]): `gammadot_w` against the time since the stress was imposed, one curve per `sigma_0`, beside the flow curve with each `sigma_0` |
//!
//! Each is written as PNG and SVG (every figure but the space-time picture
//! also as `stem.csv`, the plotted points, and `stem.py`, a matplotlib
//! script redrawing it: see [`export`]); labels use real sub- and superscripts ([`text`]), log axes a
//! label on every decade ([`axes`]). The fitted parameters of figures 1-4 go
//! to `fits.json`, the numbers behind figures 5 and S1 to [`band::BAND_FILE`]
//! and [`stress::STRESS_FILE`]. A figure without the data it needs is skipped with a
//! one-line reason. The yield stress of a curve is its stress at the lowest
//! rate when the curve has a plateau there (local slope below
//! [`analysis::YIELD_SLOPE`]), else 0; `z_0` is `z` at the lowest rate.

#![warn(missing_docs)]

pub mod analysis;
pub mod axes;
pub mod band;
pub mod export;
pub mod figures;
mod lines;
pub mod paint;
pub mod plot;
pub mod rheometer;
pub mod rheometer_runs;
pub mod rheometer_sweeps;
pub mod runs;
pub mod stress;
pub mod text;
pub mod validation;

use analysis::{Curves, LowRate, low_rate};
use figures::Figure;
use figures::flow::{fig1a, fig1b, fig3_fixed};
use figures::scaling::{fig2, fig3c, fig4a, fig4b};
use rheodisk_table::TableRow;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

pub use figures::{FIT_GRID, FLAG_CHI2_R, fit_flag};

/// Stems of the figures, in order.
pub const FIGURES: [&str; 8] = [
    "fig1a_flow_curves_fixed_phi",
    "fig1b_flow_curves_fixed_u",
    "fig2_yield_stress",
    "fig3a_z_fixed_phi",
    "fig3b_z_fixed_u",
    "fig3c_z0_vs_phi",
    "fig4a_yield_stress_collapse",
    "fig4b_connectivity_collapse",
];

/// The study's numbers against the campaign's (Markdown table), beside the
/// figures ([`validation`]).
pub const VALIDATION_FILE: &str = "validation.md";
/// The same as JSON.
pub const VALIDATION_JSON: &str = "validation.json";

/// File with the fitted parameters, beside the figures.
pub const FITS_FILE: &str = "fits.json";

/// Why the figures could not be written.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// Writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// An input file or folder is missing, or lacks what a figure needs.
    #[error("{path}: needs {needed}")]
    Missing {
        /// File or folder concerned.
        path: PathBuf,
        /// What it lacks.
        needed: String,
    },
    /// A CSV file lacks a column.
    #[error("{path}: no column `{column}`")]
    MissingColumn {
        /// File concerned.
        path: PathBuf,
        /// The column.
        column: String,
    },
    /// A CSV row has the wrong number of fields.
    #[error("{path}, line {line}: {fields} fields, the header has {expected}")]
    BadRow {
        /// File concerned.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// Fields found.
        fields: usize,
        /// Fields in the header.
        expected: usize,
    },
    /// A CSV field is not a number.
    #[error("{path}, line {line}, column `{column}`: `{text}` is not a number")]
    BadNumber {
        /// File concerned.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// The column.
        column: String,
        /// The field.
        text: String,
    },
    /// A JSON file does not parse.
    #[error("{path}: {source}")]
    Json {
        /// File concerned.
        path: PathBuf,
        /// Cause.
        source: serde_json::Error,
    },
    /// Drawing a figure failed.
    #[error("drawing {path}: {message}")]
    Draw {
        /// File concerned.
        path: PathBuf,
        /// plotters' message.
        message: String,
    },
}

/// A figure that was drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct Drawn {
    /// Its stem (one of [`FIGURES`], [`band::FIGURES`], [`stress::FIGURES`],
    /// [`rheometer::FIGURES`]).
    pub name: &'static str,
    /// What it shows, in one line.
    pub title: String,
    /// The files written.
    pub files: Vec<PathBuf>,
}

/// A figure that was skipped.
#[derive(Debug, Clone, PartialEq)]
pub struct Skipped {
    /// Its stem.
    pub name: &'static str,
    /// Why, in one line.
    pub reason: String,
}

/// What [`draw_figures`], [`band::draw_band_figures`] or
/// [`stress::draw_stress_control`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Figures drawn.
    pub drawn: Vec<Drawn>,
    /// Figures skipped.
    pub skipped: Vec<Skipped>,
    /// The JSON file beside the figures with the numbers drawn (the fits
    /// for figures 1-4).
    pub fits: PathBuf,
    /// Notes on the data used (system size, points left out).
    pub notes: Vec<String>,
}

/// Repulsive jamming point and exponent used when figure 2 has no fit.
pub const DEFAULT_PHI_J: f64 = 0.843;

/// Options of [`draw_figures_with`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FigureOptions {
    /// Add a residual panel, `(σ - σ_fit) / δσ` of the solid fits, under
    /// the flow curves of figures 1a and 1b.
    pub residual_panel: bool,
}

/// Draws every figure that the rows allow into `out` (created if needed),
/// and writes `fits.json` there ([`draw_figures_with`] with the default
/// options).
pub fn draw_figures(rows: &[TableRow], out: &Path) -> Result<Report, FigureError> {
    draw_figures_with(rows, out, &FigureOptions::default())
}

/// Draws every figure that the rows allow into `out` (created if needed):
/// `stem.png`, `stem.svg`, `stem.csv` (the plotted points) and `stem.py`
/// (a matplotlib script redrawing it from the CSV, see [`export`]); writes
/// `fits.json` there.
pub fn draw_figures_with(
    rows: &[TableRow],
    out: &Path,
    options: &FigureOptions,
) -> Result<Report, FigureError> {
    std::fs::create_dir_all(out).map_err(|source| FigureError::Io {
        path: out.to_owned(),
        source,
    })?;
    let built = build(rows, options);
    let mut notes = built.notes;
    let mut fits = built.fits;
    let mut drawn = Vec::new();
    let mut skipped = Vec::new();
    for (name, fig) in built.figures {
        match fig {
            Ok((plot, value)) => {
                let mut files = plot::render(&plot, &out.join(name))?;
                files.extend(export::write(&plot, &out.join(name))?);
                fits.insert(name.into(), value);
                drawn.push(Drawn {
                    name,
                    title: plot.title.clone(),
                    files,
                });
            }
            Err(reason) => {
                fits.insert(name.into(), json!({ "skipped": reason }));
                skipped.push(Skipped { name, reason });
            }
        }
    }
    let fits = Value::Object(fits);
    let (md, table) = validation::validation(&fits, &built.lows);
    write_json(&out.join(VALIDATION_JSON), &table)?;
    let md_path = out.join(VALIDATION_FILE);
    std::fs::write(&md_path, md).map_err(|source| FigureError::Io {
        path: md_path.clone(),
        source,
    })?;
    notes.push(format!(
        "the study's numbers against these: {}",
        md_path.display()
    ));
    let path = write_json(&out.join(FITS_FILE), &fits)?;
    Ok(Report {
        drawn,
        skipped,
        fits: path,
        notes,
    })
}

/// What [`analyse`] gives: the content of `fits.json` and of
/// `validation.json`, without drawing anything.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// The fits, as in `fits.json`.
    pub fits: Value,
    /// The validation table, as in `validation.json`.
    pub validation: Value,
    /// The validation table as Markdown, as in `validation.md`.
    pub validation_md: String,
}

/// The fits and the validation table of `rows`, exactly as
/// [`draw_figures`] writes them, without drawing or writing files (for
/// scripts and for tests of the analysis).
pub fn analyse(rows: &[TableRow]) -> Analysis {
    let built = build(rows, &FigureOptions::default());
    let mut fits = built.fits;
    for (name, fig) in built.figures {
        let value = match fig {
            Ok((_, value)) => value,
            Err(reason) => json!({ "skipped": reason }),
        };
        fits.insert(name.into(), value);
    }
    let fits = Value::Object(fits);
    let (validation_md, validation) = validation::validation(&fits, &built.lows);
    Analysis {
        fits,
        validation,
        validation_md,
    }
}

/// The figures of `rows` before drawing.
struct Built {
    figures: Vec<(&'static str, Figure)>,
    fits: serde_json::Map<String, Value>,
    lows: Vec<LowRate>,
    notes: Vec<String>,
}

fn build(rows: &[TableRow], options: &FigureOptions) -> Built {
    // Rows a flow curve cannot hold are left out, each with a line saying
    // why.
    let mut dropped = Vec::new();
    let kept: Vec<TableRow> = rows
        .iter()
        .filter(|r| match unusable(r) {
            Some(why) => {
                dropped.push(format!("dropped row {}: {why}", r.id));
                false
            }
            None => true,
        })
        .cloned()
        .collect();
    let rows = &kept[..];
    let curves = Curves::from_rows(rows);
    let mut notes = vec![format!(
        "{} rows, {} flow curves at N = {}",
        rows.len(),
        curves.curves.len(),
        curves.n
    )];
    notes.extend(dropped);
    if !curves.other_sizes.is_empty() {
        notes.push(format!(
            "rows with N = {:?} not drawn (the figures use N = {})",
            curves.other_sizes, curves.n
        ));
    }
    let lows: Vec<LowRate> = curves.curves.iter().filter_map(low_rate).collect();
    let fig2 = fig2(&lows);
    let jamming = fig2.as_ref().ok().and_then(|(_, v)| {
        let f = &v["repulsive_law"]["params"];
        Some((f["phi_J"].as_f64()?, f["alpha"].as_f64()?, f["A"].as_f64()?))
    });
    let figures: Vec<(&'static str, Figure)> = vec![
        (FIGURES[0], fig1a(&curves, options.residual_panel)),
        (FIGURES[1], fig1b(&curves, options.residual_panel)),
        (FIGURES[2], fig2),
        (FIGURES[3], fig3_fixed(&curves, true)),
        (FIGURES[4], fig3_fixed(&curves, false)),
        (FIGURES[5], fig3c(&lows)),
        (FIGURES[6], fig4a(&lows, jamming)),
        (FIGURES[7], fig4b(&curves)),
    ];
    let mut fits = serde_json::Map::new();
    fits.insert(
        "table".into(),
        json!({ "rows": rows.len(), "N": curves.n, "curves": curves.curves.len() }),
    );
    fits.insert("fitting".into(), fitting_method());
    Built {
        figures,
        fits,
        lows,
        notes,
    }
}

/// How the fits of `fits.json` were made, in words.
fn fitting_method() -> Value {
    let flow = rheo_models::FlowFitOptions::default();
    json!({
        "flow_curves": {
            "residual": format!("{:?}", flow.residual).to_lowercase(),
            "points": format!("{:?}", flow.seeds).to_lowercase(),
            "weights": if flow.use_errors { "1 / err^2 of the seed averages" } else { "none" },
            "same_as": "rheodisk fit's defaults (rheo_models::FlowFitOptions::default)",
        },
        "seed_averages": "mean of the seeds at one rate; error the larger of the standard error of the mean over seeds and the propagated errors sqrt(sum err^2) / k (analysis::seed_mean)",
        "flags": format!("chi2_r above {}: errors_scaled = errors * sqrt(chi2_r); a parameter at a bound has error null", rheo_models::CHI2_R_FLAG),
        "information": "aic = chi2 + 2k and bic = chi2 + k ln n with known errors (lmfit's n ln(chi2/n) + 2k and n ln(chi2/n) + k ln n beside, as aic_lmfit and bic_lmfit)",
    })
}

fn unusable(r: &TableRow) -> Option<String> {
    let positive = |name: &str, v: f64| {
        (!(v.is_finite() && v > 0.0))
            .then(|| format!("{name} = {v} (a flow curve needs finite {name} > 0)"))
    };
    let finite = |name: &str, v: f64| {
        (!(v.is_finite() && v >= 0.0)).then(|| format!("{name} = {v} (needs a finite value >= 0)"))
    };
    positive("gammadot", r.gammadot)
        .or_else(|| positive("sigma", r.sigma))
        .or_else(|| finite("sigma_err", r.sigma_err))
        .or_else(|| finite("z", r.z))
        .or_else(|| finite("z_err", r.z_err))
}

/// Writes `value` as pretty JSON to `path` and returns the path.
pub(crate) fn write_json(path: &Path, value: &Value) -> Result<PathBuf, FigureError> {
    let text = serde_json::to_string_pretty(value).expect("serialises") + "\n";
    std::fs::write(path, text).map_err(|source| FigureError::Io {
        path: path.to_owned(),
        source,
    })?;
    Ok(path.to_owned())
}

/// A number for labels: `0`, `0.82`, `2e-4`.
pub fn num(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if (1e-2..1e4).contains(&x.abs()) {
        let s = format!("{x:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        let s = format!("{x:.2e}");
        let (m, e) = s.split_once('e').expect("exponent form");
        format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
    }
}

/// Reads a campaign table (re-exported for the command line).
pub use rheodisk_table::table::read as read_table;
