//! `rheodisk fit`: fit a flow-curve model to measured or simulated data.
//!
//! Inputs (one or more paths):
//! - a CSV flow curve with a header naming the rate column (`gammadot`,
//!   `rate`, `shear_rate`, `gdot`), the stress column (`sigma`, `stress`,
//!   `shear_stress`) and optionally the stress error (`sigma_err`, `err`,
//!   `stress_err`, `error`); without a header the columns are taken as
//!   rate, stress[, error]. Lines starting with `#` are comments;
//! - a campaign table: a CSV as above that also has `phi` and `u` columns;
//!   `--select phi=0.82,u=2e-4` picks one curve (any numeric column can be
//!   used in the selection);
//! - engine `summary.json` files (fields `gammadot`, `sigma.mean`,
//!   `sigma.err`, and `phi`, `u` for `--select`), or a directory: a run
//!   folder (its `summary.json`) or a folder of runs (every `*/summary.json`).
//!
//! Prints the parameters with standard errors and the fit statistics (and a
//! `warning:` line on stderr for a fit that stalled: the solver stopped at a
//! point that fails the stationarity test, see `rheo_models::lsq`), and
//! with `--out DIR` writes `DIR/fit.json` (inputs, options, the full fit
//! result, the flow-curve analysis and a `warnings` list) and `DIR/fit_curve.csv` (the model
//! on a log grid over the range of the data). Both are written to a
//! temporary file first and renamed, so a reader never sees half a file.

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use rheo_models::curve::{CurveData, CurveModel, FitOptions, ResidualKind, fit_curve, log_grid};
use rheo_models::flow::{
    curve_minimum, decreasing_branches, decreasing_branches_of_model, yield_stress_estimate,
};
use rheo_models::lsq::Termination;
use rheo_models::models::model_by_name;
use rheo_models::{FitResult, ModelError};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Fit a flow-curve model to a CSV flow curve, a campaign table or
/// summary.json files; print parameters with errors, optionally write
/// fit.json and fit_curve.csv.
#[derive(Debug, Clone, Args)]
pub struct FitArgs {
    /// Flow-curve CSV, campaign-table CSV, summary.json file(s), a run
    /// folder, or a folder of runs (every */summary.json is read).
    #[arg(required = true, num_args = 1..)]
    pub files: Vec<PathBuf>,
    /// Model: herschel-bulkley (hb), bingham, power-law, bagnold, fluidity.
    #[arg(long)]
    pub model: String,
    /// Directory for fit.json and fit_curve.csv (created if missing); without
    /// it the fit is only printed.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Residuals: auto (absolute when stress errors are given, else log),
    /// absolute, log, relative.
    #[arg(long, default_value = "auto")]
    pub residuals: String,
    /// Rows to use from a campaign table or a set of summaries, e.g.
    /// `phi=0.82,u=2e-4` (values match to a relative 1e-9).
    #[arg(long)]
    pub select: Option<String>,
    /// Ignore the stress errors (unweighted fit, covariance scaled by the
    /// reduced chi-square).
    #[arg(long)]
    pub no_errors: bool,
    /// Use only rates at or above this value.
    #[arg(long)]
    pub rate_min: Option<f64>,
    /// Use only rates at or below this value.
    #[arg(long)]
    pub rate_max: Option<f64>,
    /// Number of points of the model curve in fit_curve.csv.
    #[arg(long, default_value_t = 200)]
    pub curve_points: usize,
}

/// One data point and where it came from.
#[derive(Debug, Clone)]
struct Point {
    gammadot: f64,
    sigma: f64,
    err: Option<f64>,
    /// Other numeric columns (phi, u, ...) for `--select`.
    extra: Vec<(String, f64)>,
    source: String,
}

const RATE_NAMES: &[&str] = &["gammadot", "rate", "shear_rate", "gdot", "gamma_dot"];
const STRESS_NAMES: &[&str] = &["sigma", "stress", "shear_stress", "sigma_mean"];
const ERR_NAMES: &[&str] = &["sigma_err", "err", "stress_err", "error", "sigma_error"];

/// Runs `rheodisk fit`.
///
/// # Errors
/// Unreadable or empty input, a missing column, NaN, a non-positive rate or
/// error bar, too few points, an unknown model, or a failed fit, each with
/// the file, line and value involved.
pub fn run(args: &FitArgs) -> Result<()> {
    let model = model_by_name(&args.model).map_err(|e| anyhow!("{e}"))?;
    if args.curve_points < 2 {
        bail!(
            "--curve-points {}: allowed is 2 or more (the model curve of fit_curve.csv)",
            args.curve_points
        );
    }
    let mut points = Vec::new();
    for path in &args.files {
        points.extend(read_input(path)?);
    }
    if points.is_empty() {
        bail!("no data points in {}", list(&args.files));
    }
    if let Some(sel) = &args.select {
        let filters = parse_select(sel)?;
        points = apply_select(points, &filters)?;
    } else {
        check_single_curve(&points)?;
    }
    points.retain(|p| {
        args.rate_min.is_none_or(|lo| p.gammadot >= lo)
            && args.rate_max.is_none_or(|hi| p.gammadot <= hi)
    });
    if points.is_empty() {
        bail!("no data points left after --rate-min/--rate-max");
    }
    for p in &points {
        for (what, v) in [("rate", p.gammadot), ("stress", p.sigma)] {
            if !v.is_finite() {
                bail!("{}: {what} is {v} (not a finite number)", p.source);
            }
        }
        if let Some(e) = p.err
            && !e.is_finite()
            && !args.no_errors
        {
            bail!(
                "{}: stress error is {e}; fix it or pass --no-errors",
                p.source
            );
        }
    }
    let use_errors = !args.no_errors && points.iter().all(|p| p.err.is_some());
    if !args.no_errors && !use_errors && points.iter().any(|p| p.err.is_some()) {
        eprintln!("note: some points have no stress error: fitting without errors");
    }
    let residuals = match args.residuals.to_ascii_lowercase().as_str() {
        "auto" => {
            if use_errors {
                ResidualKind::Absolute
            } else {
                ResidualKind::Log
            }
        }
        other => other
            .parse::<ResidualKind>()
            .map_err(|e| anyhow!("--residuals: {e} (or auto)"))?,
    };
    let data = CurveData::new(
        points.iter().map(|p| p.gammadot).collect(),
        points.iter().map(|p| p.sigma).collect(),
        use_errors.then(|| points.iter().map(|p| p.err.unwrap_or(f64::NAN)).collect()),
    )
    .map_err(|e| explain(&e, &points, model.as_ref()))?;
    let opts = FitOptions::with_residuals(residuals);
    let fit = fit_curve(model.as_ref(), &data, &opts)
        .map_err(|e| explain(&e, &points, model.as_ref()))?;

    let (lo, hi) = data
        .x
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(a, b), &x| (a.min(x), b.max(x)));
    let analysis = analyse(model.as_ref(), &fit, &data, lo, hi);
    let warning = fit_warning(model.name(), &fit);
    print_fit(
        model.as_ref(),
        &fit,
        &points,
        residuals,
        use_errors,
        &analysis,
    );
    if let Some(w) = &warning {
        eprintln!("warning: {w}");
    }

    if let Some(out) = &args.out {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        let json = serde_json::json!({
            "model": model.name(),
            "inputs": args.files.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            "select": args.select,
            "residuals": residuals,
            "errors_used": use_errors,
            "rate_range": [lo, hi],
            "fit": fit,
            "analysis": analysis,
            "warnings": warning.iter().collect::<Vec<_>>(),
        });
        let text = serde_json::to_string_pretty(&json)?;
        write_atomic(&out.join("fit.json"), text.as_bytes())?;
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(["gammadot", "sigma"])?;
        let grid = if hi > lo {
            log_grid(lo, hi, args.curve_points)
        } else {
            vec![lo]
        };
        for g in grid {
            w.write_record([
                format!("{g:e}"),
                format!("{:e}", model.eval(&fit.params, g)),
            ])?;
        }
        let bytes = w.into_inner().map_err(|e| anyhow!("csv: {e}"))?;
        write_atomic(&out.join("fit_curve.csv"), &bytes)?;
        println!(
            "wrote {} and {}",
            out.join("fit.json").display(),
            out.join("fit_curve.csv").display()
        );
    }
    Ok(())
}

fn list(paths: &[PathBuf]) -> String {
    paths
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// A library error, told in terms of the input lines.
fn explain(e: &ModelError, points: &[Point], model: &dyn CurveModel) -> anyhow::Error {
    let src = |i: usize| points.get(i).map_or("?", |p| p.source.as_str()).to_string();
    match e {
        ModelError::NonPositiveRate { index, value } => anyhow!(
            "{}: shear rate {value} is not positive (the flow models and log-scale fits need gammadot > 0; drop it or use --rate-min)",
            src(*index)
        ),
        ModelError::NonPositive {
            index,
            field: "err",
            value,
        } => anyhow!(
            "{}: stress error {value} is not positive (fix it or pass --no-errors)",
            src(*index)
        ),
        ModelError::NonPositive {
            index,
            field: "y",
            value,
        } => anyhow!(
            "{}: stress {value} is not positive, which a log-residual fit cannot use (try --residuals absolute)",
            src(*index)
        ),
        ModelError::NonFinite { index, field } => {
            anyhow!("{}: non-finite value in {field}", src(*index))
        }
        ModelError::TooFewPoints { points: n, params } => anyhow!(
            "{n} data points are too few for model `{}` with {params} parameters ({}); need at least {}",
            model.name(),
            model.param_names().join(", "),
            params + 1
        ),
        other => anyhow!("fit failed: {other}"),
    }
}

#[derive(Debug, serde::Serialize)]
struct Analysis {
    yield_stress_lowest_rates: Option<rheo_models::flow::YieldStressEstimate>,
    decreasing_in_data: Vec<rheo_models::flow::DecreasingBranch>,
    decreasing_in_model: Vec<rheo_models::flow::DecreasingBranch>,
    model_minimum: Option<rheo_models::flow::CurveMinimum>,
}

fn analyse(
    model: &dyn CurveModel,
    fit: &FitResult,
    data: &CurveData,
    lo: f64,
    hi: f64,
) -> Analysis {
    let ok_range = hi > lo && lo > 0.0;
    Analysis {
        yield_stress_lowest_rates: yield_stress_estimate(data, 3).ok(),
        decreasing_in_data: if data.err.is_some() {
            decreasing_branches(data, 2.0)
        } else {
            Vec::new()
        },
        decreasing_in_model: if ok_range {
            decreasing_branches_of_model(model, &fit.params, lo, hi, 2000).unwrap_or_default()
        } else {
            Vec::new()
        },
        model_minimum: if ok_range {
            curve_minimum(model, &fit.params, lo, hi, 2000)
                .ok()
                .filter(|m| m.interior)
        } else {
            None
        },
    }
}

/// The warning for a fit that did not converge (stalled, or out of
/// iterations), or `None`.
fn fit_warning(model: &str, fit: &FitResult) -> Option<String> {
    let flat = fit.flat_params();
    let plateau = if flat.is_empty() {
        String::new()
    } else {
        format!(
            "; {} do not move the residuals (a plateau)",
            flat.join(", ")
        )
    };
    match fit.termination {
        Termination::Stalled => Some(format!(
            "fit of {model} stalled: the solver stopped improving after {} iterations and {} restarts, \
             the scaled gradient is {:.3e}{plateau}; the parameters are not a minimum",
            fit.iterations, fit.restarts, fit.scaled_gradient
        )),
        Termination::MaxIterations => Some(format!(
            "fit of {model} hit the iteration limit after {} iterations, \
             the scaled gradient is {:.3e}{plateau}; the parameters are not a minimum",
            fit.iterations, fit.scaled_gradient
        )),
        Termination::ZeroResidual
        | Termination::Gradient
        | Termination::CostChange
        | Termination::StepSize
        | Termination::Precision => None,
    }
}

fn print_fit(
    model: &dyn CurveModel,
    fit: &FitResult,
    points: &[Point],
    residuals: ResidualKind,
    use_errors: bool,
    a: &Analysis,
) {
    let kind = match residuals {
        ResidualKind::Absolute => "absolute",
        ResidualKind::Log => "log",
        ResidualKind::Relative => "relative",
    };
    println!(
        "model {}: {} points, residuals {kind}, stress errors {}",
        model.name(),
        points.len(),
        if use_errors { "used" } else { "not used" }
    );
    let width = fit.param_names.iter().map(String::len).max().unwrap_or(0);
    for j in 0..fit.params.len() {
        let bound = if fit.at_bound[j] { "  (at bound)" } else { "" };
        println!(
            "  {:width$} = {:>13.6e} +- {:.3e}{bound}",
            fit.param_names[j], fit.params[j], fit.std_errors[j]
        );
    }
    println!(
        "chi2 = {:.6e}, dof = {}, reduced chi2 = {:.4}, AIC = {:.4}, BIC = {:.4}",
        fit.chi2, fit.dof, fit.reduced_chi2, fit.aic, fit.bic
    );
    println!(
        "{} after {} iterations ({:?}); errors {}",
        if fit.converged {
            "converged"
        } else {
            "NOT converged"
        },
        fit.iterations,
        fit.termination,
        if fit.covariance_scaled {
            "scaled by the reduced chi2"
        } else {
            "from the given stress errors"
        }
    );
    if let Some(y) = a.yield_stress_lowest_rates {
        println!(
            "yield stress from the {} lowest rates (up to {:.3e}): {:.6e} +- {:.3e}",
            y.n_points, y.max_rate, y.sigma_y, y.err
        );
    }
    for b in &a.decreasing_in_data {
        println!(
            "data decrease beyond errors: rates {:.3e} .. {:.3e}, stress {:.4e} -> {:.4e} ({:.1} sigma)",
            b.rate_start, b.rate_end, b.sigma_start, b.sigma_end, b.significance
        );
    }
    for b in &a.decreasing_in_model {
        println!(
            "model decreasing branch: rates {:.3e} .. {:.3e}, stress {:.4e} -> {:.4e}",
            b.rate_start, b.rate_end, b.sigma_start, b.sigma_end
        );
    }
    if let Some(m) = a.model_minimum {
        println!(
            "model minimum: sigma = {:.6e} at gammadot = {:.4e}",
            m.sigma, m.rate
        );
    }
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path
        .file_name()
        .ok_or_else(|| anyhow!("bad output path {}", path.display()))?;
    let tmp = path.with_file_name(format!(".{}.tmp", name.to_string_lossy()));
    std::fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))?;
    Ok(())
}

fn read_input(path: &Path) -> Result<Vec<Point>> {
    if path.is_dir() {
        // A run folder itself, or a folder of run folders.
        if path.join("summary.json").is_file() {
            return Ok(vec![read_summary(&path.join("summary.json"))?]);
        }
        let mut files: Vec<PathBuf> = std::fs::read_dir(path)
            .with_context(|| format!("reading directory {}", path.display()))?
            .filter_map(|e| e.ok().map(|e| e.path().join("summary.json")))
            .filter(|p| p.is_file())
            .collect();
        files.sort();
        if files.is_empty() {
            bail!(
                "{}: no */summary.json files in this directory",
                path.display()
            );
        }
        return files.iter().map(|f| read_summary(f)).collect();
    }
    let is_json = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    if is_json {
        Ok(vec![read_summary(path)?])
    } else {
        read_csv(path)
    }
}

#[derive(Deserialize)]
struct SummaryEstimate {
    mean: Option<f64>,
    err: Option<f64>,
}

#[derive(Deserialize)]
struct SummaryFile {
    gammadot: Option<f64>,
    sigma: Option<SummaryEstimate>,
    phi: Option<f64>,
    u: Option<f64>,
}

pub(crate) fn read_summary(path: &Path) -> Result<Point> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    if text.trim().is_empty() {
        bail!("{}: the file is empty", path.display());
    }
    let s: SummaryFile = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a summary.json", path.display()))?;
    let source = path.display().to_string();
    let gammadot = s
        .gammadot
        .ok_or_else(|| anyhow!("{source}: no `gammadot` field"))?;
    let sig = s
        .sigma
        .ok_or_else(|| anyhow!("{source}: no `sigma` field"))?;
    let sigma = sig
        .mean
        .ok_or_else(|| anyhow!("{source}: `sigma.mean` is missing or null"))?;
    let mut extra = Vec::new();
    if let Some(v) = s.phi {
        extra.push(("phi".to_string(), v));
    }
    if let Some(v) = s.u {
        extra.push(("u".to_string(), v));
    }
    Ok(Point {
        gammadot,
        sigma,
        err: sig.err,
        extra,
        source,
    })
}

pub(crate) fn read_csv(path: &Path) -> Result<Vec<Point>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(text.as_bytes());
    let mut records = Vec::new();
    for r in rdr.records() {
        let r = r.with_context(|| format!("{}: malformed CSV", path.display()))?;
        if r.iter().all(str::is_empty) {
            continue;
        }
        let line = r.position().map_or(0, |p| p.line());
        records.push((line, r));
    }
    if records.is_empty() {
        bail!(
            "{}: the file is empty (no header, no data rows)",
            path.display()
        );
    }
    let first_numeric = records[0].1.iter().all(|f| f.parse::<f64>().is_ok());
    let names: Vec<String> = if first_numeric {
        let n = records[0].1.len();
        if n < 2 {
            bail!(
                "{}: need at least two columns (rate, stress)",
                path.display()
            );
        }
        ["gammadot", "sigma", "sigma_err"]
            .iter()
            .take(n)
            .map(|s| (*s).to_string())
            .chain((3..n).map(|i| format!("column{}", i + 1)))
            .collect()
    } else {
        records
            .remove(0)
            .1
            .iter()
            .map(str::to_ascii_lowercase)
            .collect()
    };
    if records.is_empty() {
        bail!("{}: the file has a header but no data rows", path.display());
    }
    let find = |aliases: &[&str]| names.iter().position(|n| aliases.contains(&n.as_str()));
    let rate_col = find(RATE_NAMES).ok_or_else(|| {
        anyhow!(
            "{}: no shear-rate column (expected one of {}; found {})",
            path.display(),
            RATE_NAMES.join(", "),
            names.join(", ")
        )
    })?;
    let stress_col = find(STRESS_NAMES).ok_or_else(|| {
        anyhow!(
            "{}: no stress column (expected one of {}; found {})",
            path.display(),
            STRESS_NAMES.join(", "),
            names.join(", ")
        )
    })?;
    let err_col = find(ERR_NAMES);
    let mut points = Vec::with_capacity(records.len());
    for (line, r) in &records {
        let source = format!("{} line {line}", path.display());
        if r.len() != names.len() {
            bail!(
                "{source}: {} fields, the header has {}",
                r.len(),
                names.len()
            );
        }
        let num = |c: usize| -> Result<f64> {
            let s = &r[c];
            s.parse::<f64>()
                .map_err(|_| anyhow!("{source}: column {} is `{s}`, not a number", names[c]))
        };
        let mut extra = Vec::new();
        for (c, name) in names.iter().enumerate() {
            if c != rate_col
                && c != stress_col
                && Some(c) != err_col
                && let Ok(v) = r[c].parse::<f64>()
            {
                extra.push((name.clone(), v));
            }
        }
        let err = match err_col {
            Some(c) if !r[c].is_empty() => Some(num(c)?),
            _ => None,
        };
        points.push(Point {
            gammadot: num(rate_col)?,
            sigma: num(stress_col)?,
            err,
            extra,
            source,
        });
    }
    Ok(points)
}

fn parse_select(s: &str) -> Result<Vec<(String, f64)>> {
    s.split(',')
        .filter(|t| !t.trim().is_empty())
        .map(|t| {
            let (k, v) = t.split_once('=').ok_or_else(|| {
                anyhow!("--select: `{t}` is not KEY=VALUE (e.g. phi=0.82,u=2e-4)")
            })?;
            let v: f64 = v
                .trim()
                .parse()
                .map_err(|_| anyhow!("--select: `{v}` is not a number"))?;
            Ok((k.trim().to_ascii_lowercase(), v))
        })
        .collect()
}

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

fn apply_select(points: Vec<Point>, filters: &[(String, f64)]) -> Result<Vec<Point>> {
    for (k, _) in filters {
        if !points.iter().any(|p| p.extra.iter().any(|(n, _)| n == k)) {
            bail!("--select: no column `{k}` in the input");
        }
    }
    let kept: Vec<Point> = points
        .into_iter()
        .filter(|p| {
            filters
                .iter()
                .all(|(k, v)| p.extra.iter().any(|(n, x)| n == k && close(*x, *v)))
        })
        .collect();
    if kept.is_empty() {
        bail!("--select: no rows match");
    }
    Ok(kept)
}

/// A campaign table or a set of summaries with several `(phi, u)` must be
/// narrowed with `--select`.
fn check_single_curve(points: &[Point]) -> Result<()> {
    let key = |p: &Point| -> Vec<(String, f64)> {
        p.extra
            .iter()
            .filter(|(n, _)| n == "phi" || n == "u")
            .cloned()
            .collect()
    };
    let mut groups: Vec<Vec<(String, f64)>> = Vec::new();
    for p in points {
        let k = key(p);
        if !groups.iter().any(|g| {
            g.len() == k.len() && g.iter().zip(&k).all(|(a, b)| a.0 == b.0 && close(a.1, b.1))
        }) {
            groups.push(k);
        }
    }
    if groups.len() > 1 {
        let shown: Vec<String> = groups
            .iter()
            .take(8)
            .map(|g| {
                g.iter()
                    .map(|(n, v)| format!("{n}={v}"))
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect();
        bail!(
            "the input holds {} curves; pick one with --select, e.g. --select {}{}",
            groups.len(),
            shown.join(" or --select "),
            if groups.len() > 8 { " ..." } else { "" }
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rheo_models::lsq::{LeastSquaresProblem, LmOptions, levenberg_marquardt};

    /// `y = a exp(-b x)` on `x = 1..10`, data from `a = 3, b = 0.5`.
    struct Exp;

    impl LeastSquaresProblem for Exp {
        fn n_params(&self) -> usize {
            2
        }
        fn n_residuals(&self) -> usize {
            10
        }
        fn residuals(&self, p: &[f64], out: &mut [f64]) {
            for (i, o) in out.iter_mut().enumerate() {
                let x = 1.0 + i as f64;
                *o = p[0] * (-p[1] * x).exp() - 3.0 * (-0.5 * x).exp();
            }
        }
    }

    #[test]
    fn stalled_fit_gets_a_warning_and_converged_fit_none() {
        // exp(-1000 x) vanishes on the data: without restarts the fit stalls.
        let opts = LmOptions {
            restarts: 0,
            ..LmOptions::default()
        };
        let fit = levenberg_marquardt(&Exp, &[1.0, 1000.0], &[], &opts).unwrap();
        let w = fit_warning("exp", &fit).expect("a warning");
        assert!(w.starts_with("fit of exp stalled:"), "{w}");
        assert!(w.contains("the scaled gradient is"), "{w}");
        assert!(w.contains("p0, p1 do not move the residuals"), "{w}");
        assert!(w.ends_with("the parameters are not a minimum"), "{w}");
        let fit = levenberg_marquardt(&Exp, &[1.0, 0.1], &[], &LmOptions::default()).unwrap();
        assert!(fit.converged);
        assert_eq!(fit_warning("exp", &fit), None);
    }
}
