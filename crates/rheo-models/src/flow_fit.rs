//! The one fitting path for flow curves: raw points (rate, stress, error,
//! seed) in, a fit that records how it was made out. `rheodisk fit` and
//! `rheodisk figures` both call [`fit_flow_curve`] (and
//! [`fit_flow_joint`]), so the same options give the same parameters.
//!
//! # Defaults: log residuals of seed averages
//! A flow curve's stresses span decades (a yield-stress plateau near
//! `1e-4`, a Bagnold branch near `1`). Log residuals
//! (`(ln sigma - ln f) / (err / sigma)`, [`ResidualKind::Log`]) weigh every
//! decade by its relative error; with known errors they agree with absolute
//! residuals to first order in the misfit, and without errors they keep the
//! largest stresses from deciding the fit alone. The points at one rate are
//! averaged ([`SeedTreatment::Average`]) because each run's block-average
//! error misses the scatter between seeds, which the average's error
//! carries (below). So [`FlowFitOptions::default`] is log residuals of
//! seed averages, for every caller.
//!
//! # Seed averages carry the scatter between seeds
//! The `k` points at one rate (matched to a relative `1e-9`) are replaced
//! by their mean, with the error ([`seed_mean`])
//!
//! `err = max( s / sqrt(k), sqrt(sum err_i^2) / k )`,
//!
//! `s` the sample standard deviation of the `k` stresses (only for
//! `k >= 2`), the second term the errors propagated through the mean (only
//! if every point has one). The block-average error of one run misses the
//! run-to-run scatter of a state point near jamming; the standard error of
//! the mean of the seeds sees it, and with two or three seeds it can be
//! small by chance, hence the larger of the two. A single point keeps its
//! error. The errors of the averaged curve are used only if every averaged
//! point has one.

use crate::curve::{
    CurveData, CurveModel, FitOptions, ResidualKind, fit_curve_fixed, point_residuals,
};
use crate::error::{ModelError, Result};
use crate::joint::{
    EtaSharing, LabelledCurve, fit_fluidity_joint_fixed, joint_param_names, joint_start_point,
};
use crate::lsq::{FitResult, LmOptions};
use crate::models::Fluidity;
use crate::params::ParamSettings;
use crate::report::FitReport;
use serde::{Deserialize, Serialize};

/// How points at one rate (several seeds) enter the fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SeedTreatment {
    /// One point per rate: the mean, with the error of [`seed_mean`].
    #[default]
    Average,
    /// Every point as given.
    Raw,
}

impl std::str::FromStr for SeedTreatment {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "average" | "mean" => Ok(SeedTreatment::Average),
            "raw" => Ok(SeedTreatment::Raw),
            _ => Err(format!(
                "unknown seed treatment `{s}` (allowed: average, raw)"
            )),
        }
    }
}

/// One measured point of a flow curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FlowPoint {
    /// Shear rate.
    pub gammadot: f64,
    /// Shear stress.
    pub sigma: f64,
    /// Standard error of `sigma`, if known.
    pub err: Option<f64>,
    /// Seed (or any id of the independent run); for the record only, the
    /// points at one rate are averaged whatever their ids.
    pub seed: Option<u64>,
}

/// A mean over seeds and its error (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedMean {
    /// Mean of the values.
    pub mean: f64,
    /// The larger of `sem` and `propagated` (whichever exist).
    pub err: Option<f64>,
    /// Number of values.
    pub n: usize,
    /// Sample standard deviation over `sqrt(n)` (`n >= 2`).
    pub sem: Option<f64>,
    /// `sqrt(sum err_i^2) / n` (every value has an error).
    pub propagated: Option<f64>,
}

/// The mean of `values` (one per seed) with the error of the module docs.
///
/// ```
/// use rheo_models::flow_fit::seed_mean;
/// // Seeds that scatter more than their errors: the scatter wins.
/// let m = seed_mean(&[1.0, 2.0, 3.0], &[Some(0.1), Some(0.1), Some(0.1)]);
/// assert!((m.err.unwrap() - 1.0 / 3f64.sqrt()).abs() < 1e-15);
/// // Seeds that agree better than their errors: the propagated error wins.
/// let m = seed_mean(&[1.0, 1.0], &[Some(0.3), Some(0.4)]);
/// assert!((m.err.unwrap() - 0.25).abs() < 1e-15);
/// ```
#[must_use]
pub fn seed_mean(values: &[f64], errs: &[Option<f64>]) -> SeedMean {
    let n = values.len();
    let k = n as f64;
    let mean = values.iter().sum::<f64>() / k;
    let sem = (n >= 2).then(|| {
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (k - 1.0);
        (var / k).sqrt()
    });
    let propagated = (errs.len() == n && errs.iter().all(Option::is_some)).then(|| {
        errs.iter()
            .map(|e| e.unwrap_or(0.0).powi(2))
            .sum::<f64>()
            .sqrt()
            / k
    });
    let err = match (sem, propagated) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (Some(a), None) => Some(a),
        (None, b) => b,
    };
    SeedMean {
        mean,
        err,
        n,
        sem,
        propagated,
    }
}

/// The points grouped by rate (relative `1e-9`), by increasing rate, each
/// group averaged by [`seed_mean`]; returns the points and the seeds per
/// point. A group without given errors whose values agree exactly gets no
/// error.
#[must_use]
pub fn average_seeds(points: &[FlowPoint]) -> (Vec<FlowPoint>, Vec<usize>) {
    let mut sorted = points.to_vec();
    sorted.sort_by(|a, b| a.gammadot.total_cmp(&b.gammadot));
    let mut out = Vec::new();
    let mut counts = Vec::new();
    let mut i = 0;
    while i < sorted.len() {
        let g = sorted[i].gammadot;
        let mut j = i + 1;
        while j < sorted.len()
            && (sorted[j].gammadot - g).abs() <= 1e-9 * g.abs().max(sorted[j].gammadot.abs())
        {
            j += 1;
        }
        let group = &sorted[i..j];
        let vals: Vec<f64> = group.iter().map(|p| p.sigma).collect();
        let errs: Vec<Option<f64>> = group.iter().map(|p| p.err).collect();
        let m = seed_mean(&vals, &errs);
        out.push(FlowPoint {
            gammadot: g,
            sigma: m.mean,
            // A zero scatter without given errors is no error bar; given
            // errors are kept as they are (a zero one is reported).
            err: m.err.filter(|e| *e > 0.0 || m.propagated.is_some()),
            seed: None,
        });
        counts.push(group.len());
        i = j;
    }
    (out, counts)
}

/// Options of [`fit_flow_curve`] and [`fit_flow_joint`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FlowFitOptions {
    /// Kind of residual (default log).
    pub residual: ResidualKind,
    /// Treatment of points at one rate (default average).
    pub seeds: SeedTreatment,
    /// Weight by the stress errors (if every point has one after the seed
    /// treatment); `false` fits unweighted with the covariance scaled by
    /// the reduced chi-square.
    pub use_errors: bool,
    /// Start values, fixed values and bounds by name.
    pub params: ParamSettings,
    /// Solver options.
    pub lm: LmOptions,
}

impl Default for FlowFitOptions {
    /// Log residuals of seed averages, weighted by the errors.
    fn default() -> Self {
        FlowFitOptions {
            residual: ResidualKind::Log,
            seeds: SeedTreatment::Average,
            use_errors: true,
            params: ParamSettings::default(),
            lm: LmOptions::default(),
        }
    }
}

impl FlowFitOptions {
    /// Lines that say how a fit of `model` was made: the residual kind,
    /// the seed treatment, the point counts and whether errors were used.
    #[must_use]
    pub fn describe(
        &self,
        model: &str,
        n_input: usize,
        n_fitted: usize,
        errors_used: bool,
    ) -> Vec<String> {
        let residual = match self.residual {
            ResidualKind::Absolute => "absolute",
            ResidualKind::Log => "log",
            ResidualKind::Relative => "relative",
        };
        let seeds = match self.seeds {
            SeedTreatment::Average => "seed averages",
            SeedTreatment::Raw => "raw points",
        };
        vec![
            format!("model {model}"),
            format!("residual {residual}, {seeds}: {n_input} input points, {n_fitted} fitted"),
            format!(
                "stress errors {}",
                if errors_used { "used" } else { "not used" }
            ),
        ]
    }
}

/// The points a fit used, and per point its residuals.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FittedPoints {
    /// The points as fitted (after the seed treatment); `err` is `None`
    /// when the fit is unweighted.
    pub data: CurveData,
    /// Seeds (input points) behind each fitted point.
    pub seeds_per_point: Vec<usize>,
    /// Misfit in the residual space (`sigma - f`, or `ln sigma - ln f`).
    pub residual: Vec<f64>,
    /// The weighted residual the solver squares.
    pub weighted_residual: Vec<f64>,
}

/// A flow-curve fit and how it was made.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FlowFit {
    /// Model name.
    pub model: String,
    /// Kind of residual.
    pub residual: ResidualKind,
    /// Treatment of points at one rate.
    pub seed_treatment: SeedTreatment,
    /// Whether the fit was weighted by stress errors.
    pub errors_used: bool,
    /// Input points before the seed treatment.
    pub n_input_points: usize,
    /// The report: parameters with errors, flags, AIC/BIC by name.
    pub report: FitReport,
    /// The solver's result.
    pub fit: FitResult,
    /// The fitted points and their residuals.
    pub points: FittedPoints,
}

/// Applies the seed treatment and the error rule: the curve to fit and the
/// seeds per point.
///
/// # Errors
/// [`ModelError::Empty`], and those of [`CurveData::new`].
pub fn prepare_flow_points(
    points: &[FlowPoint],
    seeds: SeedTreatment,
    use_errors: bool,
) -> Result<(CurveData, Vec<usize>)> {
    if points.is_empty() {
        return Err(ModelError::Empty);
    }
    let (pts, counts) = match seeds {
        SeedTreatment::Average => average_seeds(points),
        SeedTreatment::Raw => (points.to_vec(), vec![1; points.len()]),
    };
    let weighted = use_errors && pts.iter().all(|p| p.err.is_some());
    let data = CurveData::new(
        pts.iter().map(|p| p.gammadot).collect(),
        pts.iter().map(|p| p.sigma).collect(),
        weighted.then(|| pts.iter().map(|p| p.err.unwrap_or(f64::NAN)).collect()),
    )?;
    Ok((data, counts))
}

/// Fits `model` to one flow curve, the same way for every caller.
///
/// # Errors
/// Bad points ([`prepare_flow_points`]), unknown or duplicate parameter
/// names ([`ParamSettings::resolve`]), and those of
/// [`crate::curve::fit_curve`].
///
/// ```
/// use rheo_models::curve::CurveModel;
/// use rheo_models::flow_fit::{FlowFitOptions, FlowPoint, fit_flow_curve};
/// use rheo_models::models::HerschelBulkley;
/// let pts: Vec<FlowPoint> = (0..12).flat_map(|i| {
///     let g = 1e-5 * 10f64.powf(i as f64 / 3.0);
///     let s = HerschelBulkley.eval(&[1e-3, 0.2, 0.5], g);
///     [0.99, 1.01].map(|f| FlowPoint { gammadot: g, sigma: s * f, err: Some(0.01 * s), seed: None })
/// }).collect();
/// let f = fit_flow_curve(&HerschelBulkley, &pts, &FlowFitOptions::default()).unwrap();
/// assert_eq!(f.points.data.len(), 12);
/// assert!((f.fit.params[2] - 0.5).abs() < 1e-6);
/// ```
pub fn fit_flow_curve<M: CurveModel + ?Sized>(
    model: &M,
    points: &[FlowPoint],
    opts: &FlowFitOptions,
) -> Result<FlowFit> {
    let (data, counts) = prepare_flow_points(points, opts.seeds, opts.use_errors)?;
    let names: Vec<String> = model
        .param_names()
        .iter()
        .map(|s| (*s).to_string())
        .collect();
    let guess_data = data.clone();
    let guess = model.initial_guess(&guess_data);
    let r = opts.params.resolve(&names, &guess, &model.bounds())?;
    let fo = FitOptions {
        residuals: opts.residual,
        start: Some(r.start.clone()),
        bounds: Some(r.bounds.clone()),
        lm: opts.lm.clone(),
    };
    let fit = fit_curve_fixed(model, &data, &fo, &r.fixed)?;
    let res = point_residuals(model, &fit.params, &data, opts.residual);
    Ok(FlowFit {
        model: model.name().to_string(),
        residual: opts.residual,
        seed_treatment: opts.seeds,
        errors_used: data.err.is_some(),
        n_input_points: points.len(),
        report: FitReport::new(&fit, &r.fixed_mask(), &r.start),
        points: FittedPoints {
            residual: res.iter().map(|p| p.0).collect(),
            weighted_residual: res.iter().map(|p| p.1).collect(),
            seeds_per_point: counts,
            data,
        },
        fit,
    })
}

/// One curve of a joint fit: its attraction range and raw points.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointCurveInput {
    /// Packing fraction (for the record).
    pub phi: f64,
    /// Attraction range `u > 0` (`tau = c / u`).
    pub u: f64,
    /// The points.
    pub points: Vec<FlowPoint>,
}

/// A joint fluidity fit of several curves and how it was made.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointFlowFit {
    /// `"fluidity"`: `tau = c / u`, see [`crate::joint`].
    pub model: String,
    /// Kind of residual.
    pub residual: ResidualKind,
    /// Treatment of points at one rate.
    pub seed_treatment: SeedTreatment,
    /// Whether `eta` is shared.
    pub eta_sharing: EtaSharing,
    /// Whether the fit was weighted by stress errors (every curve).
    pub errors_used: bool,
    /// `(phi, u)` of each curve, in parameter order.
    pub curves: Vec<(f64, f64)>,
    /// The report.
    pub report: FitReport,
    /// The joint result (`c`, per-curve `tau`, `sigma_y`, `eta`).
    pub joint: crate::joint::JointFluidityFit,
    /// Fitted points and residuals of each curve.
    pub points: Vec<FittedPoints>,
}

/// Fits the fluidity model jointly to `curves` with `tau_k = c / u_k`
/// (shared `c`, per-curve `sigma_y`, `eta` as `sharing` says), the seed
/// treatment and residual kind of `opts` applied to every curve. Parameter
/// names are those of [`joint_param_names`].
///
/// # Errors
/// As [`fit_flow_curve`] and [`crate::joint::fit_fluidity_joint`].
pub fn fit_flow_joint(
    curves: &[JointCurveInput],
    sharing: EtaSharing,
    opts: &FlowFitOptions,
) -> Result<JointFlowFit> {
    let mut labelled = Vec::with_capacity(curves.len());
    let mut counts = Vec::with_capacity(curves.len());
    for c in curves {
        let (data, n) = prepare_flow_points(&c.points, opts.seeds, opts.use_errors)?;
        labelled.push(LabelledCurve { u: c.u, data });
        counts.push(n);
    }
    // One weighting for all curves.
    let weighted = labelled.iter().all(|c| c.data.err.is_some());
    if !weighted {
        for c in &mut labelled {
            c.data.err = None;
        }
    }
    let names = joint_param_names(curves.len(), sharing);
    let fo = FitOptions {
        residuals: opts.residual,
        lm: opts.lm.clone(),
        ..FitOptions::default()
    };
    let guess = if curves.iter().all(|c| c.u > 0.0 && c.u.is_finite()) && !labelled.is_empty() {
        joint_start_point(&labelled, sharing, &fo)
    } else {
        vec![1.0; names.len()]
    };
    let r = opts.params.resolve(
        &names,
        &guess,
        &vec![crate::lsq::Bound::NON_NEGATIVE; names.len()],
    )?;
    let fo = FitOptions {
        start: Some(r.start.clone()),
        bounds: Some(r.bounds.clone()),
        ..fo
    };
    let joint = fit_fluidity_joint_fixed(&labelled, sharing, &fo, &r.fixed)?;
    let points = labelled
        .into_iter()
        .zip(counts)
        .zip(&joint.curves)
        .map(|((c, n), p)| {
            let res = point_residuals(
                &Fluidity,
                &[p.sigma_y, p.tau, p.eta],
                &c.data,
                opts.residual,
            );
            FittedPoints {
                residual: res.iter().map(|p| p.0).collect(),
                weighted_residual: res.iter().map(|p| p.1).collect(),
                seeds_per_point: n,
                data: c.data,
            }
        })
        .collect();
    Ok(JointFlowFit {
        model: "fluidity".to_string(),
        residual: opts.residual,
        seed_treatment: opts.seeds,
        eta_sharing: sharing,
        errors_used: weighted,
        curves: curves.iter().map(|c| (c.phi, c.u)).collect(),
        report: FitReport::new(&joint.fit, &r.fixed_mask(), &r.start),
        joint,
        points,
    })
}
