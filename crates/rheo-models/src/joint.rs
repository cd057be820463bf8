//! Joint fit of the fluidity model to several flow curves with a shared
//! restructuring constant: `tau = c / u`.
//!
//! Curve `k` (attraction range `u_k`) follows
//!
//! `sigma = sigma_y,k W(gammadot c / u_k) / (gammadot c / u_k) + eta_k gammadot^2`
//!
//! (Irani, Chaudhuri, Heussinger, PRL 112, 188303 (2014): the time scale of
//! the attractive network grows as the attraction range shrinks).
//!
//! Choice made here: `c` (units `[t]` times the units of `u`) is shared by
//! all curves; each curve has its own yield stress `sigma_y,k` (it depends
//! strongly on `u`, `sigma_y ~ u^(1/2) dz^(3/2)`); the Bagnold coefficient is
//! per curve by default, or one shared `eta` with [`EtaSharing::Shared`]
//! (appropriate when the curves are at one packing fraction, since `eta` is
//! a property of the repulsive flow).
//!
//! Parameters, in order: `c`, then `sigma_y[k]` for every curve, then
//! `eta[k]` for every curve (or a single `eta`).

use crate::curve::{CurveData, FitOptions, ResidualKind, fit_curve};
use crate::error::{ModelError, Result};
use crate::lambert::{w0_over_x, w0_over_x_derivative};
use crate::lsq::{Bound, FitResult, LeastSquaresProblem, levenberg_marquardt_fixed};
use crate::models::Fluidity;
use faer::Mat;
use serde::{Deserialize, Serialize};

/// One flow curve of a joint fit, with the attraction range it was run at.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LabelledCurve {
    /// Attraction range `u` (`> 0`).
    pub u: f64,
    /// The flow curve (`x = gammadot`, `y = sigma`).
    pub data: CurveData,
}

/// Whether the Bagnold coefficient is per curve or shared.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum EtaSharing {
    /// One `eta` per curve.
    #[default]
    PerCurve,
    /// One `eta` for all curves.
    Shared,
}

/// Per-curve parameters of a joint fluidity fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurveParams {
    /// Attraction range of the curve.
    pub u: f64,
    /// `tau = c / u`.
    pub tau: f64,
    /// Standard error of `tau` (from that of `c`).
    pub tau_err: f64,
    /// Yield stress.
    pub sigma_y: f64,
    /// Its standard error.
    pub sigma_y_err: f64,
    /// Bagnold coefficient.
    pub eta: f64,
    /// Its standard error.
    pub eta_err: f64,
}

/// Result of [`fit_fluidity_joint`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointFluidityFit {
    /// The full fit (parameter order in the module docs).
    pub fit: FitResult,
    /// Shared constant `c` of `tau = c / u`.
    pub c: f64,
    /// Its standard error.
    pub c_err: f64,
    /// Per-curve parameters.
    pub curves: Vec<CurveParams>,
}

struct JointProblem<'a> {
    curves: &'a [LabelledCurve],
    sharing: EtaSharing,
    kind: ResidualKind,
    offsets: Vec<usize>,
    n: usize,
}

impl JointProblem<'_> {
    fn n_curves(&self) -> usize {
        self.curves.len()
    }
    fn eta_index(&self, k: usize) -> usize {
        match self.sharing {
            EtaSharing::PerCurve => 1 + self.n_curves() + k,
            EtaSharing::Shared => 1 + self.n_curves(),
        }
    }
    fn scale(&self, data: &CurveData, i: usize) -> f64 {
        let y = data.y[i];
        match (self.kind, &data.err) {
            (ResidualKind::Absolute, _) | (ResidualKind::Relative, Some(_)) => data.err_or_one(i),
            (ResidualKind::Relative, None) => y.abs().max(f64::MIN_POSITIVE),
            (ResidualKind::Log, Some(e)) => e[i] / y,
            (ResidualKind::Log, None) => 1.0,
        }
    }
}

impl LeastSquaresProblem for JointProblem<'_> {
    fn n_params(&self) -> usize {
        match self.sharing {
            EtaSharing::PerCurve => 1 + 2 * self.n_curves(),
            EtaSharing::Shared => 2 + self.n_curves(),
        }
    }
    fn n_residuals(&self) -> usize {
        self.n
    }
    fn residuals(&self, p: &[f64], out: &mut [f64]) {
        for (k, c) in self.curves.iter().enumerate() {
            let tau = p[0] / c.u;
            let (sy, eta) = (p[1 + k], p[self.eta_index(k)]);
            for i in 0..c.data.len() {
                let g = c.data.x[i];
                let f = sy * w0_over_x(g * tau) + eta * g * g;
                let y = c.data.y[i];
                let d = match self.kind {
                    ResidualKind::Log if f > 0.0 => y.ln() - f.ln(),
                    ResidualKind::Log => f64::NAN,
                    _ => y - f,
                };
                out[self.offsets[k] + i] = d / self.scale(&c.data, i);
            }
        }
    }
    fn jacobian(&self, p: &[f64], jac: &mut Mat<f64>) -> bool {
        for r in 0..self.n {
            for j in 0..self.n_params() {
                jac[(r, j)] = 0.0;
            }
        }
        for (k, c) in self.curves.iter().enumerate() {
            let tau = p[0] / c.u;
            let (sy, eta) = (p[1 + k], p[self.eta_index(k)]);
            for i in 0..c.data.len() {
                let g = c.data.x[i];
                let xt = g * tau;
                let wox = w0_over_x(xt);
                let f = sy * wox + eta * g * g;
                let factor = match self.kind {
                    ResidualKind::Log => -1.0 / (f * self.scale(&c.data, i)),
                    _ => -1.0 / self.scale(&c.data, i),
                };
                let row = self.offsets[k] + i;
                jac[(row, 0)] = factor * sy * w0_over_x_derivative(xt) * g / c.u;
                jac[(row, 1 + k)] = factor * wox;
                jac[(row, self.eta_index(k))] = factor * g * g;
            }
        }
        true
    }
    fn has_errors(&self) -> bool {
        self.curves.iter().all(|c| c.data.err.is_some())
    }
    fn param_names(&self) -> Vec<String> {
        joint_param_names(self.n_curves(), self.sharing)
    }
}

/// Fits the fluidity model jointly to `curves` with `tau_k = c / u_k`.
///
/// Starting values come from separate fits of each curve (`c` the geometric
/// mean of `tau_k u_k`) unless `opts.start` is given; all parameters are
/// bounded below by 0 unless `opts.bounds` is given. The covariance is
/// scaled by the reduced chi-square unless every curve has errors.
///
/// # Errors
/// [`ModelError::Empty`] (no curves), [`ModelError::InvalidParameter`]
/// (`u <= 0`), [`ModelError::NonPositiveRate`], [`ModelError::NonPositive`]
/// (log residuals), [`ModelError::TooFewPoints`], solver errors.
///
/// ```
/// use rheo_models::curve::{CurveData, CurveModel, FitOptions, log_grid};
/// use rheo_models::joint::{EtaSharing, LabelledCurve, fit_fluidity_joint};
/// use rheo_models::models::Fluidity;
/// let c = 2.0;
/// let curves: Vec<LabelledCurve> = [(1e-4, 1e-3), (1e-3, 2e-3)]
///     .iter()
///     .map(|&(u, sy)| {
///         let x = log_grid(1e-6, 1e-1, 25);
///         let y = x.iter().map(|&g| Fluidity.eval(&[sy, c / u, 0.05], g)).collect();
///         LabelledCurve { u, data: CurveData::new(x, y, None).unwrap() }
///     })
///     .collect();
/// let fit = fit_fluidity_joint(&curves, EtaSharing::Shared, &FitOptions::default()).unwrap();
/// assert!((fit.c - 2.0).abs() < 1e-8);
/// ```
pub fn fit_fluidity_joint(
    curves: &[LabelledCurve],
    sharing: EtaSharing,
    opts: &FitOptions,
) -> Result<JointFluidityFit> {
    fit_fluidity_joint_fixed(curves, sharing, opts, &[])
}

/// Names of the parameters of a joint fluidity fit of `n_curves` curves, in
/// order (see the module docs): `c`, `sigma_y[k]`, `eta[k]` or `eta`.
#[must_use]
pub fn joint_param_names(n_curves: usize, sharing: EtaSharing) -> Vec<String> {
    let mut names = vec!["c".to_string()];
    names.extend((0..n_curves).map(|i| format!("sigma_y[{i}]")));
    match sharing {
        EtaSharing::PerCurve => names.extend((0..n_curves).map(|i| format!("eta[{i}]"))),
        EtaSharing::Shared => names.push("eta".to_string()),
    }
    names
}

/// The starting point [`fit_fluidity_joint`] uses without `opts.start`:
/// separate fits of each curve, `c` the geometric mean of `tau_k u_k`.
#[must_use]
pub fn joint_start_point(
    curves: &[LabelledCurve],
    sharing: EtaSharing,
    opts: &FitOptions,
) -> Vec<f64> {
    joint_start(curves, sharing, opts)
}

/// [`fit_fluidity_joint`] with the parameters `j` where `fixed[j]` is
/// `Some(v)` held at `v` (empty: none; order as [`joint_param_names`]).
///
/// # Errors
/// As [`fit_fluidity_joint`], and [`ModelError::AllFixed`].
pub fn fit_fluidity_joint_fixed(
    curves: &[LabelledCurve],
    sharing: EtaSharing,
    opts: &FitOptions,
    fixed: &[Option<f64>],
) -> Result<JointFluidityFit> {
    if curves.is_empty() {
        return Err(ModelError::Empty);
    }
    let mut offsets = Vec::with_capacity(curves.len());
    let mut n = 0;
    for c in curves {
        if !(c.u > 0.0 && c.u.is_finite()) {
            return Err(ModelError::InvalidParameter {
                name: "u",
                value: c.u,
            });
        }
        c.data.check_positive_x()?;
        if opts.residuals == ResidualKind::Log {
            c.data.check_positive_y()?;
        }
        offsets.push(n);
        n += c.data.len();
    }
    let problem = JointProblem {
        curves,
        sharing,
        kind: opts.residuals,
        offsets,
        n,
    };
    let m = problem.n_params()
        - fixed
            .iter()
            .filter(|f| f.is_some())
            .count()
            .min(problem.n_params());
    if n <= m {
        return Err(ModelError::TooFewPoints {
            points: n,
            params: m,
        });
    }
    let start = match &opts.start {
        Some(s) => s.clone(),
        None => joint_start(curves, sharing, opts),
    };
    let bounds = opts
        .bounds
        .clone()
        .unwrap_or_else(|| vec![Bound::NON_NEGATIVE; problem.n_params()]);
    let fit = levenberg_marquardt_fixed(&problem, &start, &bounds, fixed, &opts.lm)?;
    let (c, c_err) = (fit.params[0], fit.std_errors[0]);
    let per_curve = curves
        .iter()
        .enumerate()
        .map(|(k, cv)| {
            let e = problem.eta_index(k);
            CurveParams {
                u: cv.u,
                tau: c / cv.u,
                tau_err: c_err / cv.u,
                sigma_y: fit.params[1 + k],
                sigma_y_err: fit.std_errors[1 + k],
                eta: fit.params[e],
                eta_err: fit.std_errors[e],
            }
        })
        .collect();
    Ok(JointFluidityFit {
        c,
        c_err,
        curves: per_curve,
        fit,
    })
}

fn joint_start(curves: &[LabelledCurve], sharing: EtaSharing, opts: &FitOptions) -> Vec<f64> {
    use crate::curve::CurveModel;
    let single = FitOptions {
        residuals: opts.residuals,
        lm: opts.lm.clone(),
        ..FitOptions::default()
    };
    let per: Vec<Vec<f64>> = curves
        .iter()
        .map(|c| match fit_curve(&Fluidity, &c.data, &single) {
            Ok(f) => f.params,
            Err(_) => Fluidity.initial_guess(&c.data),
        })
        .collect();
    let logs: Vec<f64> = per
        .iter()
        .zip(curves)
        .filter(|(p, _)| p[1] > 0.0)
        .map(|(p, c)| (p[1] * c.u).ln())
        .collect();
    let c0 = if logs.is_empty() {
        1.0
    } else {
        (logs.iter().sum::<f64>() / logs.len() as f64).exp()
    };
    let mut start = vec![c0];
    start.extend(per.iter().map(|p| p[0]));
    match sharing {
        EtaSharing::PerCurve => start.extend(per.iter().map(|p| p[2])),
        EtaSharing::Shared => start.push(per.iter().map(|p| p[2]).sum::<f64>() / per.len() as f64),
    }
    start
}
