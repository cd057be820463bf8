//! The figures of Irani, Chaudhuri & Heussinger, PRL 112, 188303 (2014),
//! drawn from a rheodisk campaign table, with the rheo-models fits.
//!
//! | file stem | figure |
//! |---|---|
//! | `fig1a_flow_curves_fixed_phi` | `sigma` against `gammadot`, one curve per `u` at one `phi`; fluidity-model (u > 0) or Bagnold (u = 0, fitted up to `BAGNOLD_MAX_RATE`) fits solid, Herschel-Bulkley dashed |
//! | `fig1b_flow_curves_fixed_u` | the same, one curve per `phi` at one `u` |
//! | `fig2_yield_stress` | `sigma_y` against `phi` per `u`, with the repulsive law `A (phi - phi_J)^alpha` fitted to `u = 0` |
//! | `fig3a_z_fixed_phi`, `fig3b_z_fixed_u` | `z` against `gammadot` (the sets of figure 1), with `z_iso = 4` |
//! | `fig3c_z0_vs_phi` | `z_0` against `phi` per `u`, with `z_0 - 4 = zeta_0 (phi - phi_J)^(1/2)` fitted to `u = 0` |
//! | `fig4a_yield_stress_collapse` | Eq. 2: `sigma_y / dphi^alpha` against `u^(1/2) dz^(3/2) / dphi^alpha` |
//! | `fig4b_connectivity_collapse` | `z_0 - z` against `gammadot tau_a`, `tau_a = c_a / u` |
//! | `fig5_shear_band` | from one run folder ([`band`]): the local shear rate over the reference rate, `z(y)` with the global `z` and `z_iso = 4`, and `v_x(y)`, against `y` |
//! | `fig5_space_time` | from one run folder's `profiles.csv`: local shear rate over the reference rate, colour against strain and `y` (PNG; SVG too up to [`band::SVG_MAX_CELLS`] cells) |
//! | `figS1_stress_control` | from stress-controlled run folders ([`stress`]): `gammadot_w` against the time since the stress was imposed, one curve per `sigma_0`, beside the flow curve with each `sigma_0` |
//!
//! Each is written as PNG and SVG; the fitted parameters of figures 1-4 go
//! to `fits.json`, the numbers behind figures 5 and S1 to [`band::BAND_FILE`]
//! and [`stress::STRESS_FILE`]. A figure without the data it needs is skipped with a
//! one-line reason. The yield stress of a curve is its stress at the lowest
//! rate when the curve has a plateau there (local slope below
//! [`analysis::YIELD_SLOPE`]), else 0; `z_0` is `z` at the lowest rate.

#![warn(missing_docs)]

pub mod analysis;
pub mod band;
pub mod plot;
pub mod runs;
pub mod stress;

use analysis::{Curve, CurveFits, Curves, FitSummary, LowRate, fit_flow_curve, low_rate};
use plot::{Line, Plot, Series, Stroke};
use rheo_models::curve::{CurveData, CurveModel, FitOptions, ResidualKind, fit_curve, log_grid};
use rheo_models::joint::LabelledCurve;
use rheo_models::lsq::Bound;
use rheo_models::models::{Bagnold, Fluidity, HerschelBulkley};
use rheo_models::scaling::{
    self, ContactScaling, JammingPowerLaw, RatePoint, YieldPoint, Z_ISO, connectivity_collapse,
    yield_stress_collapse,
};
use rheodisk_campaign::TableRow;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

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
    /// Its stem (one of [`FIGURES`], [`band::FIGURES`], [`stress::FIGURES`]).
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

type Figure = Result<(Plot, Value), String>;

/// Draws every figure that the rows allow into `out` (created if needed),
/// and writes `fits.json` there.
pub fn draw_figures(rows: &[TableRow], out: &Path) -> Result<Report, FigureError> {
    std::fs::create_dir_all(out).map_err(|source| FigureError::Io {
        path: out.to_owned(),
        source,
    })?;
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
        (FIGURES[0], fig1a(&curves)),
        (FIGURES[1], fig1b(&curves)),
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
    let mut drawn = Vec::new();
    let mut skipped = Vec::new();
    for (name, fig) in figures {
        match fig {
            Ok((plot, value)) => {
                let files = plot::render(&plot, &out.join(name))?;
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
    let path = write_json(&out.join(FITS_FILE), &Value::Object(fits))?;
    Ok(Report {
        drawn,
        skipped,
        fits: path,
        notes,
    })
}

/// Why a table row cannot be a point of a flow curve, if it cannot: a rate
/// or stress that is not finite and positive, or a `z` or error that is not
/// finite (or negative).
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

const RATE: &str = "shear rate γ̇";
const STRESS: &str = "shear stress σ";
const PHI: &str = "packing fraction φ";
const Z: &str = "coordination number z";

fn rate_span(c: &Curve) -> (f64, f64) {
    let lo = c.points.first().map_or(1e-6, |p| p.gammadot);
    let hi = c.points.last().map_or(1e-1, |p| p.gammadot);
    (lo / 1.5, hi * 1.5)
}

fn model_line(
    model: &dyn CurveModel,
    fit: &FitSummary,
    c: &Curve,
    color: usize,
    stroke: Stroke,
) -> Line {
    let params: Vec<f64> = model.param_names().iter().map(|n| fit.get(n)).collect();
    let (lo, hi) = rate_span(c);
    Line {
        label: None,
        color: Some(color),
        stroke,
        points: log_grid(lo, hi, 80)
            .into_iter()
            .map(|g| (g, model.eval(&params, g)))
            .collect(),
    }
}

fn flow_curve_figure(curves: &[&Curve], label: impl Fn(&Curve) -> String, title: String) -> Figure {
    let mut plot = Plot {
        title,
        x_label: RATE.into(),
        y_label: STRESS.into(),
        x_log: true,
        y_log: true,
        series: Vec::new(),
        lines: Vec::new(),
    };
    let mut fits: Vec<CurveFits> = Vec::new();
    for (i, c) in curves.iter().enumerate() {
        plot.series.push(Series {
            label: label(c),
            color: i,
            points: c
                .points
                .iter()
                .map(|p| (p.gammadot, p.sigma, p.sigma_err))
                .collect(),
        });
        let f = fit_flow_curve(c);
        if let Some(fit) = f.fluidity.fit() {
            plot.lines
                .push(model_line(&Fluidity, fit, c, i, Stroke::Solid));
        }
        if let Some(fit) = f.bagnold.fit() {
            plot.lines
                .push(model_line(&Bagnold, fit, c, i, Stroke::Solid));
        }
        if let Some(fit) = f.herschel_bulkley.fit() {
            plot.lines
                .push(model_line(&HerschelBulkley, fit, c, i, Stroke::Dashed));
        }
        fits.push(f);
    }
    plot.lines.push(legend_line(
        "fluidity model, Eq. 3 (Bagnold for u = 0)",
        Stroke::Solid,
    ));
    plot.lines
        .push(legend_line("Herschel-Bulkley", Stroke::Dashed));
    let non_monotonic: Vec<Value> = fits
        .iter()
        .filter(|f| !f.decreasing_branches.is_empty())
        .map(|f| json!({ "phi": f.phi, "u": f.u, "branches": f.decreasing_branches }))
        .collect();
    Ok((
        plot,
        json!({ "curves": fits, "non_monotonic": non_monotonic }),
    ))
}

/// A legend entry without a line.
fn legend_line(label: &str, stroke: Stroke) -> Line {
    Line {
        label: Some(label.into()),
        color: None,
        stroke,
        points: Vec::new(),
    }
}

fn fixed_phi(curves: &Curves) -> Result<(f64, Vec<&Curve>), String> {
    match curves.best_phi(3, 0.82) {
        Some((phi, k)) if k >= 2 => Ok((
            phi,
            curves
                .at_phi(phi)
                .into_iter()
                .filter(|c| c.points.len() >= 3)
                .collect(),
        )),
        _ => Err("needs flow curves (3 or more rates) at 2 or more values of u at one phi".into()),
    }
}

fn fixed_u(curves: &Curves) -> Result<(f64, Vec<&Curve>), String> {
    match curves.best_u(3, 2e-4) {
        Some((u, k)) if k >= 2 => Ok((
            u,
            curves
                .at_u(u)
                .into_iter()
                .filter(|c| c.points.len() >= 3)
                .collect(),
        )),
        _ => Err("needs flow curves (3 or more rates) at 2 or more values of phi at one u".into()),
    }
}

fn fig1a(curves: &Curves) -> Figure {
    let (phi, set) = fixed_phi(curves)?;
    let (plot, mut v) = flow_curve_figure(
        &set,
        |c| format!("u = {}", num(c.u)),
        format!("Flow curves at φ = {}, N = {}", num(phi), curves.n),
    )?;
    v["phi"] = json!(phi);
    v["joint_fluidity"] = joint_fluidity(&set);
    Ok((plot, v))
}

fn fig1b(curves: &Curves) -> Figure {
    let (u, set) = fixed_u(curves)?;
    let (plot, mut v) = flow_curve_figure(
        &set,
        |c| format!("φ = {}", num(c.phi)),
        format!("Flow curves at u = {}, N = {}", num(u), curves.n),
    )?;
    v["u"] = json!(u);
    Ok((plot, v))
}

/// The fluidity model fitted to the u > 0 curves of one phi with `tau = c/u`.
fn joint_fluidity(set: &[&Curve]) -> Value {
    let labelled: Vec<LabelledCurve> = set
        .iter()
        .filter(|c| c.u > 0.0)
        .filter_map(|c| {
            let data = c.stress_data()?;
            (data.len() >= analysis::MIN_FIT_POINTS).then_some(LabelledCurve { u: c.u, data })
        })
        .collect();
    if labelled.len() < 2 {
        return json!({ "skipped": "needs 2 or more curves with u > 0" });
    }
    match rheo_models::joint::fit_fluidity_joint(
        &labelled,
        rheo_models::joint::EtaSharing::Shared,
        &FitOptions::with_residuals(ResidualKind::Log),
    ) {
        Ok(f) => json!({
            "model": "sigma_y,k W(gammadot c/u_k)/(gammadot c/u_k) + eta gammadot^2, shared c and eta",
            "c": f.c, "c_err": f.c_err, "curves": f.curves,
            "reduced_chi2": f.fit.reduced_chi2,
        }),
        Err(e) => json!({ "skipped": format!("fit failed: {e}") }),
    }
}

/// Distinct values of `u` in order, for colours.
fn us(lows: &[LowRate]) -> Vec<f64> {
    let mut v: Vec<f64> = lows.iter().map(|l| l.u).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

fn per_u_series(lows: &[LowRate], y: impl Fn(&LowRate) -> Option<(f64, f64)>) -> Vec<Series> {
    us(lows)
        .iter()
        .enumerate()
        .filter_map(|(i, &u)| {
            let points: Vec<(f64, f64, f64)> = lows
                .iter()
                .filter(|l| l.u == u)
                .filter_map(|l| y(l).map(|(v, e)| (l.phi, v, e)))
                .collect();
            (!points.is_empty()).then(|| Series {
                label: format!("u = {}", num(u)),
                color: i,
                points,
            })
        })
        .collect()
}

/// The law's data: the curves at `u = 0`, or else at the smallest `u`, with
/// at least `min` points showing the effect.
fn law_source(lows: &[LowRate], min: usize, shows: impl Fn(&LowRate) -> bool) -> Option<f64> {
    us(lows)
        .into_iter()
        .find(|&u| lows.iter().filter(|l| l.u == u && shows(l)).count() >= min)
}

/// `A (phi - phi_J)` with the exponent fixed at 1, for three jammed points.
struct LinearJamming;

impl CurveModel for LinearJamming {
    fn name(&self) -> &'static str {
        "jamming-linear"
    }
    fn param_names(&self) -> &'static [&'static str] {
        &["A", "phi_J"]
    }
    fn eval(&self, p: &[f64], phi: f64) -> f64 {
        JammingPowerLaw.eval(&[p[0], p[1], 1.0], phi)
    }
    fn bounds(&self) -> Vec<Bound> {
        vec![Bound::NON_NEGATIVE, Bound::FREE]
    }
    fn initial_guess(&self, d: &CurveData) -> Vec<f64> {
        let n = d.len() as f64;
        let (mx, my) = (d.x.iter().sum::<f64>() / n, d.y.iter().sum::<f64>() / n);
        let sxy: f64 = d.x.iter().zip(&d.y).map(|(x, y)| (x - mx) * (y - my)).sum();
        let sxx: f64 = d.x.iter().map(|x| (x - mx).powi(2)).sum();
        let a = (sxy / sxx).max(1e-12);
        vec![a, mx - my / a]
    }
}

fn fig2(lows: &[LowRate]) -> Figure {
    let phis = |u: f64| lows.iter().filter(|l| l.u == u).count();
    if !us(lows).iter().any(|&u| phis(u) >= 3) {
        return Err(
            "needs yield stresses (flow curves of 2 or more rates) at 3 or more values of phi at one u"
                .into(),
        );
    }
    let series = per_u_series(lows, |l| l.yields.then_some((l.sigma_y, l.sigma_y_err)));
    if series.is_empty() {
        return Err("no curve shows a yield stress (a plateau at its lowest rates)".into());
    }
    let mut plot = Plot {
        title: "Yield stress σ_y against φ".into(),
        x_label: PHI.into(),
        y_label: "yield stress σ_y".into(),
        x_log: false,
        y_log: true,
        series,
        lines: Vec::new(),
    };
    let law = match law_source(lows, 3, |l| l.yields) {
        None => json!({ "skipped": "no u with 3 or more yielding packing fractions" }),
        Some(u) => {
            let set: Vec<&LowRate> = lows.iter().filter(|l| l.u == u).collect();
            let phi: Vec<f64> = set.iter().map(|l| l.phi).collect();
            let sy: Vec<f64> = set.iter().map(|l| l.sigma_y).collect();
            let err: Vec<f64> = set
                .iter()
                .map(|l| {
                    if l.sigma_y_err > 0.0 {
                        l.sigma_y_err
                    } else {
                        0.05 * l.sigma_lowest.abs().max(1e-300)
                    }
                })
                .collect();
            let opts = FitOptions::with_residuals(ResidualKind::Log);
            let jammed = set.iter().filter(|l| l.yields).count();
            let fitted = if jammed >= 4 {
                scaling::fit_jamming_power_law(&phi, &sy, Some(&err), &opts)
                    .map(|f| (FitSummary::new("A (phi - phi_J)^alpha", &f), None))
            } else {
                // Three points: alpha fixed at 1, phi_J between the
                // unjammed and the jammed points.
                let (jp, jy, je): (Vec<f64>, Vec<f64>, Vec<f64>) = set
                    .iter()
                    .filter(|l| l.yields)
                    .map(|l| {
                        (
                            l.phi,
                            l.sigma_y,
                            err[set.iter().position(|m| m.phi == l.phi).unwrap_or(0)],
                        )
                    })
                    .fold((vec![], vec![], vec![]), |mut a, (p, y, e)| {
                        a.0.push(p);
                        a.1.push(y);
                        a.2.push(e);
                        a
                    });
                let min_j = jp.iter().copied().fold(f64::INFINITY, f64::min);
                let lower = set
                    .iter()
                    .filter(|l| !l.yields && l.phi < min_j)
                    .map(|l| l.phi)
                    .fold(0.0, f64::max);
                let o = FitOptions {
                    bounds: Some(vec![Bound::NON_NEGATIVE, Bound::new(lower, min_j - 1e-9)]),
                    ..opts
                };
                CurveData::new(jp, jy, Some(je))
                    .and_then(|d| fit_curve(&LinearJamming, &d, &o))
                    .map(|f| {
                        let mut s = FitSummary::new("A (phi - phi_J)^alpha, alpha fixed at 1", &f);
                        s.params.insert("alpha".into(), 1.0);
                        s.errors.insert("alpha".into(), 0.0);
                        (s, Some("alpha fixed at 1: only 3 jammed packing fractions"))
                    })
            };
            match fitted {
                Err(e) => json!({ "skipped": format!("fit failed: {e}"), "u": u }),
                Ok((s, note)) => {
                    let (a, pj, al) = (s.get("A"), s.get("phi_J"), s.get("alpha"));
                    let hi = phi.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    let points = log_grid(1e-4, (hi - pj).max(2e-4), 60)
                        .into_iter()
                        .map(|d| (pj + d, a * d.powf(al)))
                        .collect();
                    plot.lines.push(Line {
                        label: Some(format!(
                            "A (φ - φ_J)^α, u = {}: A = {}, φ_J = {}, α = {}",
                            num(u),
                            num(a),
                            num(pj),
                            num(al)
                        )),
                        color: None,
                        stroke: Stroke::Dashed,
                        points,
                    });
                    json!({ "fitted_on_u": u, "note": note, "law": s.model.clone(), "params": s.params, "errors": s.errors,
                            "reduced_chi2": s.reduced_chi2, "n_points": s.n_points, "converged": s.converged })
                }
            }
        }
    };
    Ok((
        plot,
        json!({ "yield_slope_threshold": analysis::YIELD_SLOPE, "low_rate": lows, "repulsive_law": law }),
    ))
}

type CurveLabel = Box<dyn Fn(&Curve) -> String>;

fn fig3_fixed(curves: &Curves, by_phi: bool) -> Figure {
    let (title, set, label): (String, Vec<&Curve>, CurveLabel) = if by_phi {
        let (phi, set) = fixed_phi(curves)?;
        (
            format!("Coordination number at φ = {}, N = {}", num(phi), curves.n),
            set,
            Box::new(|c: &Curve| format!("u = {}", num(c.u))),
        )
    } else {
        let (u, set) = fixed_u(curves)?;
        (
            format!("Coordination number at u = {}, N = {}", num(u), curves.n),
            set,
            Box::new(|c: &Curve| format!("φ = {}", num(c.phi))),
        )
    };
    let series: Vec<Series> = set
        .iter()
        .enumerate()
        .map(|(i, c)| Series {
            label: label(c),
            color: i,
            points: c
                .points
                .iter()
                .map(|p| (p.gammadot, p.z, p.z_err))
                .collect(),
        })
        .collect();
    let lo = set
        .iter()
        .filter_map(|c| c.points.first())
        .map(|p| p.gammadot)
        .fold(f64::INFINITY, f64::min);
    let hi = set
        .iter()
        .filter_map(|c| c.points.last())
        .map(|p| p.gammadot)
        .fold(0.0, f64::max);
    let plot = Plot {
        title,
        x_label: RATE.into(),
        y_label: Z.into(),
        x_log: true,
        y_log: false,
        series,
        lines: vec![Line {
            label: Some("z_iso = 4".into()),
            color: None,
            stroke: Stroke::Dashed,
            points: vec![(lo / 1.5, Z_ISO), (hi * 1.5, Z_ISO)],
        }],
    };
    let z0: Vec<Value> = set
        .iter()
        .filter_map(|c| {
            let p = c.lowest()?;
            Some(
                json!({ "phi": c.phi, "u": c.u, "z0": p.z, "z0_err": p.z_err, "rate": p.gammadot }),
            )
        })
        .collect();
    Ok((plot, json!({ "z_iso": Z_ISO, "z_at_lowest_rate": z0 })))
}

fn fig3c(lows: &[LowRate]) -> Figure {
    let phis = |u: f64| lows.iter().filter(|l| l.u == u).count();
    if !us(lows).iter().any(|&u| phis(u) >= 3) {
        return Err(
            "needs z_0 (flow curves of 2 or more rates) at 3 or more values of phi at one u".into(),
        );
    }
    let series = per_u_series(lows, |l| Some((l.z0, l.z0_err)));
    let mut plot = Plot {
        title: "Contacts at the lowest rate, z_0, against φ".into(),
        x_label: PHI.into(),
        y_label: "z_0 (z at the lowest rate)".into(),
        x_log: false,
        y_log: false,
        series,
        lines: Vec::new(),
    };
    let lo = lows.iter().map(|l| l.phi).fold(f64::INFINITY, f64::min);
    let hi = lows.iter().map(|l| l.phi).fold(f64::NEG_INFINITY, f64::max);
    plot.lines.push(Line {
        label: Some("z_iso = 4".into()),
        color: None,
        stroke: Stroke::Dashed,
        points: vec![(lo, Z_ISO), (hi, Z_ISO)],
    });
    let law = match law_source(lows, 3, |l| l.z0 > Z_ISO) {
        None => json!({ "skipped": "no u with 3 or more packing fractions where z_0 > 4" }),
        Some(u) => {
            let set: Vec<&LowRate> = lows.iter().filter(|l| l.u == u).collect();
            let phi: Vec<f64> = set.iter().map(|l| l.phi).collect();
            let z0: Vec<f64> = set.iter().map(|l| l.z0).collect();
            let err: Vec<f64> = set.iter().map(|l| l.z0_err.max(1e-3)).collect();
            match scaling::fit_contact_scaling(&phi, &z0, Some(&err), &FitOptions::default()) {
                Err(e) => json!({ "skipped": format!("fit failed: {e}"), "u": u }),
                Ok(f) => {
                    let s = FitSummary::new("z_0 - 4 = zeta_0 (phi - phi_J)^(1/2)", &f);
                    let (zeta, pj) = (s.get("zeta_0"), s.get("phi_J"));
                    let points = log_grid(1e-5, (hi - pj).max(2e-5), 80)
                        .into_iter()
                        .map(|d| (pj + d, Z_ISO + ContactScaling.eval(&[zeta, pj], pj + d)))
                        .collect();
                    plot.lines.push(Line {
                        label: Some(format!(
                            "4 + ζ_0 (φ - φ_J)^(1/2), u = {}: ζ_0 = {}, φ_J = {}",
                            num(u),
                            num(zeta),
                            num(pj)
                        )),
                        color: None,
                        stroke: Stroke::Solid,
                        points,
                    });
                    json!({ "fitted_on_u": u, "fit": s })
                }
            }
        }
    };
    Ok((plot, json!({ "low_rate": lows, "contact_law": law })))
}

fn fig4a(lows: &[LowRate], jamming: Option<(f64, f64, f64)>) -> Figure {
    let (phi_j, alpha, source) = match jamming {
        Some((p, a, _)) => (p, a, "figure 2's repulsive law"),
        None => (
            DEFAULT_PHI_J,
            1.0,
            "defaults (figure 2 has no fit): phi_J = 0.843, alpha = 1",
        ),
    };
    let points: Vec<(YieldPoint, usize)> = lows
        .iter()
        .filter(|l| l.u > 0.0 && l.yields && l.z0 > Z_ISO)
        .map(|l| YieldPoint {
            phi: l.phi,
            u: l.u,
            sigma_y: l.sigma_y,
            z0: l.z0,
        })
        .zip(0..)
        .collect();
    let yp: Vec<YieldPoint> = points.iter().map(|p| p.0).collect();
    let collapse = yield_stress_collapse(&yp, phi_j, alpha, Z_ISO);
    if collapse.len() < 3 {
        return Err(format!(
            "needs 3 or more curves with u > 0, a yield stress and z_0 > 4 (found {})",
            collapse.len()
        ));
    }
    let all_u = us(lows);
    let series: Vec<Series> = all_u
        .iter()
        .enumerate()
        .filter_map(|(i, &u)| {
            let pts: Vec<(f64, f64, f64)> = collapse
                .iter()
                .filter(|c| yp[c.index].u == u)
                .map(|c| (c.x, c.y, f64::NAN))
                .collect();
            (!pts.is_empty()).then(|| Series {
                label: format!("u = {}", num(u)),
                color: i,
                points: pts,
            })
        })
        .collect();
    let xs: Vec<f64> = collapse.iter().map(|c| c.x).collect();
    let (xlo, xhi) = (
        xs.iter().copied().fold(f64::INFINITY, f64::min) / 2.0,
        xs.iter().copied().fold(0.0, f64::max) * 2.0,
    );
    // Repulsive branch: the constant A of figure 2 (if fitted). Attractive
    // branch: y = k x, k from the points well above the plateau (all points
    // if fewer than two are).
    let plateau = jamming.map(|j| j.2);
    let mut above: Vec<&scaling::CollapsePoint> = match plateau {
        Some(a) => collapse.iter().filter(|c| c.y > 2.0 * a).collect(),
        None => Vec::new(),
    };
    if above.len() < 2 {
        above = collapse.iter().collect();
    }
    let k = (above.iter().map(|c| (c.y / c.x).ln()).sum::<f64>() / above.len() as f64).exp();
    let mut lines = vec![Line {
        label: Some(format!("slope 1: y = {} x", num(k))),
        color: None,
        stroke: Stroke::Dashed,
        points: vec![(xlo, k * xlo), (xhi, k * xhi)],
    }];
    if let Some(a) = plateau {
        lines.push(Line {
            label: Some(format!("constant: y = A = {}", num(a))),
            color: None,
            stroke: Stroke::Solid,
            points: vec![(xlo, a), (xhi, a)],
        });
    }
    let plot = Plot {
        title: "Yield-stress collapse (Eq. 2)".into(),
        x_label: "u^(1/2) (z_0 - 4)^(3/2) / |φ - φ_J|^α".into(),
        y_label: "σ_y / |φ - φ_J|^α".into(),
        x_log: true,
        y_log: true,
        series,
        lines,
    };
    let pts: Vec<Value> = collapse
        .iter()
        .map(|c| json!({ "phi": yp[c.index].phi, "u": yp[c.index].u, "x": c.x, "y": c.y }))
        .collect();
    Ok((
        plot,
        json!({ "phi_J": phi_j, "alpha": alpha, "source": source, "plateau_A": plateau,
                "slope1_prefactor": k, "points": pts }),
    ))
}

/// Rates per curve used in the connectivity fit: the lowest ones, where
/// `z` falls linearly with the rate.
pub const CONNECTIVITY_RATES: usize = 4;

fn fig4b(curves: &Curves) -> Figure {
    let set: Vec<&Curve> = curves
        .curves
        .iter()
        .filter(|c| c.u > 0.0 && c.points.len() >= 3)
        .collect();
    if set.len() < 2 {
        return Err(format!(
            "needs 2 or more curves with u > 0 and 3 or more rates (found {})",
            set.len()
        ));
    }
    let labelled: Vec<LabelledCurve> = set
        .iter()
        .filter_map(|c| {
            let pts = &c.points[..c.points.len().min(CONNECTIVITY_RATES)];
            let err = pts
                .iter()
                .map(|p| if p.z_err > 0.0 { p.z_err } else { 1e-3 })
                .collect();
            let data = CurveData::new(
                pts.iter().map(|p| p.gammadot).collect(),
                pts.iter().map(|p| p.z).collect(),
                Some(err),
            )
            .ok()?;
            Some(LabelledCurve { u: c.u, data })
        })
        .collect();
    let fit = scaling::fit_connectivity_joint(&labelled, &FitOptions::default())
        .map_err(|e| format!("the joint fit z = z_0,k - gammadot c_a / u_k failed: {e}"))?;
    let c_a = fit.params[0];
    let z0: Vec<f64> = fit.params[1..].to_vec();
    let rate_points: Vec<(RatePoint, usize)> = set
        .iter()
        .enumerate()
        .flat_map(|(k, c)| {
            let z0k = z0[k];
            c.points.iter().map(move |p| {
                (
                    RatePoint {
                        phi: c.phi,
                        u: c.u,
                        gammadot: p.gammadot,
                        z: p.z,
                        z0: z0k,
                    },
                    k,
                )
            })
        })
        .collect();
    let rp: Vec<RatePoint> = rate_points.iter().map(|p| p.0).collect();
    let collapse = connectivity_collapse(&rp, c_a);
    let series: Vec<Series> = set
        .iter()
        .enumerate()
        .filter_map(|(k, c)| {
            let pts: Vec<(f64, f64, f64)> = collapse
                .iter()
                .filter(|p| rate_points[p.index].1 == k && p.y > 0.0)
                .map(|p| (p.x, p.y, f64::NAN))
                .collect();
            (!pts.is_empty()).then(|| Series {
                label: format!("φ = {}, u = {}", num(c.phi), num(c.u)),
                color: k,
                points: pts,
            })
        })
        .collect();
    if series.is_empty() {
        return Err("no rate with z < z_0 after the connectivity fit".into());
    }
    let xs: Vec<f64> = collapse.iter().filter(|p| p.y > 0.0).map(|p| p.x).collect();
    let (xlo, xhi) = (
        xs.iter().copied().fold(f64::INFINITY, f64::min) / 2.0,
        xs.iter().copied().fold(0.0, f64::max) * 2.0,
    );
    let plot = Plot {
        title: format!("Connectivity collapse, τ_a = c_a / u, c_a = {}", num(c_a)),
        x_label: "γ̇ τ_a".into(),
        y_label: "z_0 - z".into(),
        x_log: true,
        y_log: true,
        series,
        lines: vec![Line {
            label: Some("z_0 - z = γ̇ τ_a".into()),
            color: None,
            stroke: Stroke::Dashed,
            points: vec![(xlo, xlo), (xhi, xhi)],
        }],
    };
    let per_curve: Vec<Value> = set
        .iter()
        .zip(&z0)
        .map(|(c, z)| json!({ "phi": c.phi, "u": c.u, "z0": z, "tau_a": c_a / c.u }))
        .collect();
    Ok((
        plot,
        json!({
            "law": "z = z_0,k - gammadot c_a / u_k, shared c_a, lowest rates of each curve",
            "rates_per_curve": CONNECTIVITY_RATES,
            "fit": FitSummary::new("connectivity-joint", &fit),
            "c_a": c_a,
            "curves": per_curve,
        }),
    ))
}

/// Reads a campaign table (re-exported for the command line).
pub use rheodisk_campaign::table::read as read_table;
