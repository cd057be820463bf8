//! `rheodisk fit`: fit a flow-curve model to measured or simulated data.
//!
//! Inputs (one or more paths):
//! - a CSV flow curve with a header naming the rate column (`gammadot`,
//!   `rate`, `shear_rate`, `gdot`), the stress column (`sigma`, `stress`,
//!   `shear_stress`) and optionally the stress error (`sigma_err`, `err`,
//!   `stress_err`, `error`); without a header the columns are taken as
//!   rate, stress[, error]. Lines starting with `#` are comments;
//! - a campaign table: a CSV as above that also has `phi` and `u` columns
//!   (and `seed`); `--select phi=0.82,u=2e-4` picks one curve (any numeric
//!   column can be used in the selection);
//! - engine `summary.json` files (fields `gammadot`, `sigma.mean`,
//!   `sigma.err`, and `phi`, `u` for `--select`), or a directory: a run
//!   folder (its `summary.json`) or a folder of runs (every `*/summary.json`).
//!
//! The fit goes through `rheo_models::flow_fit`, the path `rheodisk
//! figures` uses: by default log residuals of seed averages (`--residual`,
//! `--seeds`), whose error is the larger of the seeds' standard error of
//! the mean and the propagated errors. `--start`, `--fix` and `--bound` set
//! parameters by name; `--joint` fits the fluidity model to every curve of
//! a table at once with `tau = c / u` (shared `c`, per-curve `sigma_y`,
//! `eta` shared or per curve by `--eta`).
//!
//! Prints an lmfit-style report (`[[Fit Statistics]]`, `[[Variables]]` with
//! errors and percentages, `[[Correlations]]` above 0.1, `[[Flags]]`) and a
//! `warning:` line on stderr for each flag (stalled, chi2_r above
//! `rheo_models::report::CHI2_R_FLAG`, a parameter at a bound). `--json`
//! prints the result JSON on stdout instead. With `--out DIR` it writes
//! `DIR/fit.json` (inputs, options, the report, the solver result, the
//! fitted points with residuals, the flow-curve analysis and the
//! warnings) and `DIR/fit_curve.csv`, columns `kind,curve,phi,u,gammadot,
//! sigma,sigma_err,model,residual,weighted_residual`: `kind = data` rows are
//! the fitted points (after the seed treatment) with the model at their
//! rate and their residuals (`residual` in the residual's space, `sigma -
//! f` or `ln sigma - ln f`; `weighted_residual` the term the solver
//! squares), `kind = model` rows the model on a log grid over the range of
//! the data (`sigma` is the model there). Both files are written to a
//! temporary file first and renamed, so a reader never sees half a file.

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use rheo_models::ModelError;
use rheo_models::curve::{CurveModel, ResidualKind, log_grid};
use rheo_models::flow::CurveAnalysis;
use rheo_models::flow_fit::{
    FittedPoints, FlowFitOptions, FlowPoint, JointCurveInput, SeedTreatment, fit_flow_curve,
    fit_flow_joint,
};
use rheo_models::joint::{EtaSharing, joint_param_names};
use rheo_models::models::{Fluidity, model_by_name};
use rheo_models::params::{ParamSettings, parse_assignments, parse_bounds};
use rheo_models::report::warnings;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Fit a flow-curve model to a CSV flow curve, a campaign table or
/// summary.json files; print an lmfit-style report (or `--json`),
/// optionally write fit.json and fit_curve.csv.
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
    /// Residuals: log (default, as `rheodisk figures`: stresses span
    /// decades), absolute, relative.
    #[arg(long, alias = "residuals", default_value = "log")]
    pub residual: String,
    /// Points at one rate (seeds): average (default, as `rheodisk figures`;
    /// error the larger of the seeds' standard error and the propagated
    /// errors) or raw.
    #[arg(long, default_value = "average")]
    pub seeds: String,
    /// Start values by name, e.g. `--start k=1e-3,n=0.5` (repeatable).
    #[arg(long, value_name = "NAME=VALUE[,...]")]
    pub start: Vec<String>,
    /// Fixed parameters, e.g. `--fix n=1` (repeatable); with `--joint`,
    /// `--fix tau=c/u` states the joint relation (it always holds there).
    #[arg(long, value_name = "NAME=VALUE[,...]")]
    pub fix: Vec<String>,
    /// Bounds, e.g. `--bound n=0.1:2` (an empty end is unbounded; repeatable).
    #[arg(long, value_name = "NAME=LO:HI[,...]")]
    pub bound: Vec<String>,
    /// Fit the fluidity model to every curve `(phi, u)` of the table at
    /// once, `tau = c / u` with one `c` (parameters `c`, `sigma_y[k]`,
    /// `eta` or `eta[k]`); curves with `u = 0` are left out.
    #[arg(long)]
    pub joint: bool,
    /// With `--joint`: the Bagnold coefficient `shared` (default) or
    /// `per-curve`.
    #[arg(long, default_value = "shared")]
    pub eta: String,
    /// Print the result JSON (as fit.json) on stdout instead of the report.
    #[arg(long)]
    pub json: bool,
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
pub(crate) struct Point {
    gammadot: f64,
    sigma: f64,
    err: Option<f64>,
    /// Other numeric columns (phi, u, ...) for `--select`.
    extra: Vec<(String, f64)>,
    source: String,
}

impl Point {
    fn get(&self, name: &str) -> Option<f64> {
        self.extra.iter().find(|(n, _)| n == name).map(|e| e.1)
    }
    fn flow(&self, use_errors: bool) -> FlowPoint {
        FlowPoint {
            gammadot: self.gammadot,
            sigma: self.sigma,
            err: self.err.filter(|_| use_errors),
            seed: self.get("seed").map(|s| s as u64),
        }
    }
}

const RATE_NAMES: &[&str] = &["gammadot", "rate", "shear_rate", "gdot", "gamma_dot"];
const STRESS_NAMES: &[&str] = &["sigma", "stress", "shear_stress", "sigma_mean"];
const ERR_NAMES: &[&str] = &["sigma_err", "err", "stress_err", "error", "sigma_error"];

/// The options that shape the fit, checked.
struct Parsed {
    opts: FlowFitOptions,
    sharing: EtaSharing,
}

fn parse_options(args: &FitArgs) -> Result<Parsed> {
    let residual = args.residual.parse::<ResidualKind>().map_err(|_| {
        anyhow!(
            "--residual {}: allowed are log (the default), absolute, relative",
            args.residual
        )
    })?;
    let seeds = args.seeds.parse::<SeedTreatment>().map_err(|_| {
        anyhow!(
            "--seeds {}: allowed are average (the default), raw",
            args.seeds
        )
    })?;
    let sharing = match args.eta.to_ascii_lowercase().as_str() {
        "shared" => EtaSharing::Shared,
        "per-curve" | "percurve" => EtaSharing::PerCurve,
        _ => bail!(
            "--eta {}: allowed are shared (the default), per-curve",
            args.eta
        ),
    };
    let mut params = ParamSettings::default();
    for s in &args.start {
        params
            .start
            .extend(parse_assignments(s).map_err(|e| anyhow!("--start {s}: {e}"))?);
    }
    for s in &args.fix {
        let mut rest = Vec::new();
        for piece in s.split(',') {
            let t: String = piece.chars().filter(|c| !c.is_whitespace()).collect();
            if t == "tau=c/u" {
                if !args.joint {
                    bail!(
                        "--fix {s}: tau = c/u is the relation of a joint fit; add --joint, \
                         or fix tau to a number (e.g. --fix tau=100)"
                    );
                }
            } else {
                rest.push(piece);
            }
        }
        if !rest.is_empty() {
            params.fixed.extend(
                parse_assignments(&rest.join(","))
                    .map_err(|e| anyhow!("--fix {s}: {e} (or tau=c/u with --joint)"))?,
            );
        }
    }
    for s in &args.bound {
        params
            .bounds
            .extend(parse_bounds(s).map_err(|e| anyhow!("--bound {s}: {e}"))?);
    }
    Ok(Parsed {
        opts: FlowFitOptions {
            residual,
            seeds,
            use_errors: !args.no_errors,
            params,
            ..FlowFitOptions::default()
        },
        sharing,
    })
}

/// Every name of `--start`, `--fix`, `--bound` must be a parameter.
fn check_names(p: &ParamSettings, names: &[String], what: &str) -> Result<()> {
    let given = p
        .start
        .iter()
        .map(|(n, v)| ("--start", n, format!("{v}")))
        .chain(p.fixed.iter().map(|(n, v)| ("--fix", n, format!("{v}"))))
        .chain(
            p.bounds
                .iter()
                .map(|(n, b)| ("--bound", n, format!("{}:{}", b.lower, b.upper))),
        );
    for (opt, name, value) in given {
        if !names.contains(name) {
            bail!(
                "{opt} {name}={value}: {what} has no parameter `{name}` (allowed: {})",
                names.join(", ")
            );
        }
    }
    Ok(())
}

/// Runs `rheodisk fit`.
///
/// # Errors
/// Unreadable or empty input, a missing column, NaN, a non-positive rate or
/// error bar, too few points, an unknown model, a bad option value, or a
/// failed fit, each with the file, line, option and value involved.
pub fn run(args: &FitArgs) -> Result<()> {
    let model = model_by_name(&args.model).map_err(|e| anyhow!("--model: {e}"))?;
    if args.curve_points < 2 {
        bail!(
            "--curve-points {}: allowed is 2 or more (the model curve of fit_curve.csv)",
            args.curve_points
        );
    }
    let parsed = parse_options(args)?;
    if args.joint && model.name() != "fluidity" {
        bail!(
            "--joint: only the fluidity model has a joint form (tau = c / u with a shared c); \
             model `{}` has none",
            model.name()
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
    }
    if !args.joint && args.select.is_none() {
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
            && !(e.is_finite() && e > 0.0)
            && !args.no_errors
        {
            bail!(
                "{}: stress error {e} is not a positive number; fix it or pass --no-errors",
                p.source
            );
        }
    }
    let use_errors = !args.no_errors && points.iter().all(|p| p.err.is_some());
    if !args.no_errors && !use_errors && points.iter().any(|p| p.err.is_some()) {
        eprintln!("note: some points have no stress error: fitting without errors");
    }
    let mut opts = parsed.opts;
    opts.use_errors = use_errors;
    if args.joint {
        return run_joint(args, &points, &opts, parsed.sharing);
    }
    let names: Vec<String> = model
        .param_names()
        .iter()
        .map(|s| (*s).to_string())
        .collect();
    check_names(&opts.params, &names, &format!("model {}", model.name()))?;
    let flow: Vec<FlowPoint> = points.iter().map(|p| p.flow(use_errors)).collect();
    let ff = fit_flow_curve(model.as_ref(), &flow, &opts)
        .map_err(|e| explain(&e, &points, model.as_ref()))?;
    let data = &ff.points.data;
    let (lo, hi) = range(&data.x);
    let analysis = CurveAnalysis::new(model.as_ref(), &ff.fit.params, data);
    let warnings = warnings(model.name(), &ff.fit, &ff.report);
    let mut json = serde_json::to_value(&ff)?;
    let extra = serde_json::json!({
        "inputs": args.files.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "select": args.select,
        "rate_range": [lo, hi],
        "analysis": analysis,
        "warnings": warnings,
    });
    merge(&mut json, extra);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        let heading = opts.describe(model.name(), flow.len(), data.len(), ff.errors_used);
        print!("{}", ff.report.text(&heading));
        for line in analysis.lines() {
            println!("{line}");
        }
    }
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    if let Some(out) = &args.out {
        let curves = [(f64::NAN, f64::NAN, ff.fit.params.clone(), &ff.points)];
        write_outputs(args, out, &json, model.as_ref(), &curves)?;
    }
    Ok(())
}

fn run_joint(
    args: &FitArgs,
    points: &[Point],
    opts: &FlowFitOptions,
    sharing: EtaSharing,
) -> Result<()> {
    if points.iter().any(|p| p.get("u").is_none()) {
        bail!("--joint: the input has no `u` column (a campaign table or summaries with u)");
    }
    let mut curves: Vec<JointCurveInput> = Vec::new();
    for p in points {
        let (phi, u) = (p.get("phi").unwrap_or(f64::NAN), p.get("u").unwrap_or(0.0));
        let fp = p.flow(opts.use_errors);
        match curves
            .iter_mut()
            .find(|c| (c.phi == phi || (c.phi.is_nan() && phi.is_nan())) && close(c.u, u))
        {
            Some(c) => c.points.push(fp),
            None => curves.push(JointCurveInput {
                phi,
                u,
                points: vec![fp],
            }),
        }
    }
    let dropped: Vec<String> = curves
        .iter()
        .filter(|c| c.u <= 0.0)
        .map(|c| format!("phi={},u={}", c.phi, c.u))
        .collect();
    if !dropped.is_empty() {
        eprintln!(
            "note: --joint leaves out {} (tau = c/u needs u > 0)",
            dropped.join(", ")
        );
    }
    curves.retain(|c| c.u > 0.0);
    if curves.is_empty() {
        bail!("--joint: no curve with u > 0 in the input");
    }
    let names = joint_param_names(curves.len(), sharing);
    check_names(&opts.params, &names, "the joint fluidity fit")?;
    let jf =
        fit_flow_joint(&curves, sharing, opts).map_err(|e| anyhow!("joint fit failed: {e}"))?;
    let warnings = warnings("fluidity (joint)", &jf.joint.fit, &jf.report);
    let mut json = serde_json::to_value(&jf)?;
    merge(
        &mut json,
        serde_json::json!({
            "inputs": args.files.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            "select": args.select,
            "warnings": warnings,
        }),
    );
    if args.json {
        println!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        let n_fit: usize = jf.points.iter().map(|p| p.data.len()).sum();
        let model = "fluidity (joint, tau = c / u)";
        let mut heading = opts.describe(model, points.len(), n_fit, jf.errors_used);
        for (k, (phi, u)) in jf.curves.iter().enumerate() {
            heading.push(format!(
                "curve {k}: phi = {phi}, u = {u}, {} points",
                jf.points[k].data.len()
            ));
        }
        heading.push(format!(
            "eta {}",
            match sharing {
                EtaSharing::Shared => "shared",
                EtaSharing::PerCurve => "per curve",
            }
        ));
        print!("{}", jf.report.text(&heading));
    }
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    if let Some(out) = &args.out {
        let curves: Vec<_> = jf
            .curves
            .iter()
            .zip(&jf.joint.curves)
            .zip(&jf.points)
            .map(|((&(phi, u), p), pts)| (phi, u, vec![p.sigma_y, p.tau, p.eta], pts))
            .collect();
        write_outputs(args, out, &json, &Fluidity, &curves)?;
    }
    Ok(())
}

fn merge(json: &mut serde_json::Value, extra: serde_json::Value) {
    if let (Some(a), serde_json::Value::Object(b)) = (json.as_object_mut(), extra) {
        a.extend(b);
    }
}

fn range(x: &[f64]) -> (f64, f64) {
    x.iter()
        .fold((f64::INFINITY, 0.0_f64), |(a, b), &v| (a.min(v), b.max(v)))
}

/// fit.json and fit_curve.csv; `curves` are `(phi, u, model params, points)`.
fn write_outputs(
    args: &FitArgs,
    out: &Path,
    json: &serde_json::Value,
    model: &dyn CurveModel,
    curves: &[(f64, f64, Vec<f64>, &FittedPoints)],
) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    write_atomic(
        &out.join("fit.json"),
        serde_json::to_string_pretty(json)?.as_bytes(),
    )?;
    // Numbers only, no quoting needed; NaN (no phi, u) as an empty field.
    let num = |v: f64| {
        if v.is_nan() {
            String::new()
        } else {
            format!("{v:e}")
        }
    };
    let mut csv = String::from(
        "kind,curve,phi,u,gammadot,sigma,sigma_err,model,residual,weighted_residual\n",
    );
    for (k, (phi, u, params, pts)) in curves.iter().enumerate() {
        let (d, at) = (&pts.data, format!("{k},{},{}", num(*phi), num(*u)));
        for i in 0..d.len() {
            let e = d.err.as_ref().map_or(String::new(), |e| num(e[i]));
            let f = num(model.eval(params, d.x[i]));
            let (r, wr) = (num(pts.residual[i]), num(pts.weighted_residual[i]));
            let (x, y) = (num(d.x[i]), num(d.y[i]));
            csv.push_str(&format!("data,{at},{x},{y},{e},{f},{r},{wr}\n"));
        }
        let (lo, hi) = range(&d.x);
        let n = if hi > lo { args.curve_points } else { 1 };
        for g in log_grid(lo, hi.max(lo), n) {
            let f = num(model.eval(params, g));
            csv.push_str(&format!("model,{at},{},{f},,{f},,\n", num(g)));
        }
    }
    let bytes = csv.into_bytes();
    write_atomic(&out.join("fit_curve.csv"), &bytes)?;
    let msg = format!(
        "wrote {} and {}",
        out.join("fit.json").display(),
        out.join("fit_curve.csv").display()
    );
    if args.json {
        eprintln!("{msg}");
    } else {
        println!("{msg}");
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

/// A library error, told in terms of the input lines and options (bad
/// errors and non-finite values are caught before the fit).
fn explain(e: &ModelError, points: &[Point], model: &dyn CurveModel) -> anyhow::Error {
    match e {
        // Seed averages are sorted by rate: find the input line by value.
        ModelError::NonPositiveRate { value, .. } => anyhow!(
            "{}: shear rate {value} is not positive (the flow models and log-scale fits need gammadot > 0; drop it or use --rate-min)",
            points
                .iter()
                .find(|p| p.gammadot == *value)
                .map_or("?", |p| p.source.as_str())
        ),
        ModelError::NonPositive {
            field: "y", value, ..
        } => anyhow!(
            "a stress of {value} (a data point or seed average) is not positive, which a log-residual fit cannot use (leave it out with --rate-min/--rate-max, or use --residual absolute)"
        ),
        ModelError::TooFewPoints { points: n, params } => anyhow!(
            "{n} data points are too few for model `{}` with {params} free parameters ({}); need at least {}",
            model.name(),
            model.param_names().join(", "),
            params + 1
        ),
        other => anyhow!("fit failed: {other}"),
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
