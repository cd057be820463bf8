//! One-variable curve fits `y = f(x; p)`: the data, the kinds of residual,
//! the [`CurveModel`] trait and [`fit_curve`].
//!
//! For a flow curve `x` is the shear rate `gammadot` and `y` the shear
//! stress `sigma`; the scaling laws use the same machinery with `x` the
//! packing fraction.

use crate::error::{ModelError, Result};
use crate::lsq::{Bound, FitResult, LeastSquaresProblem, LmOptions, levenberg_marquardt_fixed};
use faer::Mat;
use serde::{Deserialize, Serialize};

/// Data points `(x_i, y_i)` with optional standard errors `err_i` of `y_i`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurveData {
    /// Control variable (for a flow curve: shear rate).
    pub x: Vec<f64>,
    /// Response (for a flow curve: shear stress).
    pub y: Vec<f64>,
    /// Standard errors of `y`, if known.
    pub err: Option<Vec<f64>>,
}

impl CurveData {
    /// Checks and wraps the columns: non-empty, equal lengths, all values
    /// finite, errors positive.
    ///
    /// # Errors
    /// [`ModelError::Empty`], [`ModelError::LengthMismatch`],
    /// [`ModelError::NonFinite`], [`ModelError::NonPositive`] (an error bar).
    pub fn new(x: Vec<f64>, y: Vec<f64>, err: Option<Vec<f64>>) -> Result<Self> {
        if x.is_empty() {
            return Err(ModelError::Empty);
        }
        if y.len() != x.len() {
            return Err(ModelError::LengthMismatch {
                field: "y",
                expected: x.len(),
                found: y.len(),
            });
        }
        if let Some(e) = &err
            && e.len() != x.len()
        {
            return Err(ModelError::LengthMismatch {
                field: "err",
                expected: x.len(),
                found: e.len(),
            });
        }
        for (field, col) in [("x", &x), ("y", &y)] {
            if let Some(index) = col.iter().position(|v| !v.is_finite()) {
                return Err(ModelError::NonFinite { index, field });
            }
        }
        if let Some(e) = &err {
            if let Some(index) = e.iter().position(|v| !v.is_finite()) {
                return Err(ModelError::NonFinite {
                    index,
                    field: "err",
                });
            }
            if let Some(index) = e.iter().position(|&v| v <= 0.0) {
                return Err(ModelError::NonPositive {
                    index,
                    field: "err",
                    value: e[index],
                });
            }
        }
        Ok(CurveData { x, y, err })
    }

    /// Number of points.
    #[must_use]
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are no points (never, for data built by [`CurveData::new`]).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The same points sorted by increasing `x`.
    #[must_use]
    pub fn sorted(&self) -> CurveData {
        let mut idx: Vec<usize> = (0..self.len()).collect();
        idx.sort_by(|&a, &b| self.x[a].total_cmp(&self.x[b]));
        CurveData {
            x: idx.iter().map(|&i| self.x[i]).collect(),
            y: idx.iter().map(|&i| self.y[i]).collect(),
            err: self
                .err
                .as_ref()
                .map(|e| idx.iter().map(|&i| e[i]).collect()),
        }
    }

    /// The error of point `i` (1 if no errors are given).
    #[must_use]
    pub fn err_or_one(&self, i: usize) -> f64 {
        self.err.as_ref().map_or(1.0, |e| e[i])
    }

    /// Fails with [`ModelError::NonPositiveRate`] if some `x <= 0`.
    ///
    /// # Errors
    /// As said.
    pub fn check_positive_x(&self) -> Result<()> {
        match self.x.iter().position(|&v| v <= 0.0) {
            Some(index) => Err(ModelError::NonPositiveRate {
                index,
                value: self.x[index],
            }),
            None => Ok(()),
        }
    }

    /// Fails with [`ModelError::NonPositive`] if some `y <= 0`.
    ///
    /// # Errors
    /// As said.
    pub fn check_positive_y(&self) -> Result<()> {
        match self.y.iter().position(|&v| v <= 0.0) {
            Some(index) => Err(ModelError::NonPositive {
                index,
                field: "y",
                value: self.y[index],
            }),
            None => Ok(()),
        }
    }
}

/// How a data point's misfit enters chi-square.
///
/// With `s_i` the standard error of `y_i` (1 if none is given):
/// - `Absolute`: `r_i = (y_i - f_i) / s_i`;
/// - `Log`: `r_i = (ln y_i - ln f_i) / (s_i / y_i)`, the misfit in log space
///   weighted by the relative error (without errors: plain `ln y_i - ln f_i`),
///   for data spanning decades; needs `y_i > 0`, and a model that turns
///   non-positive gives a non-finite residual that the solver steps away from;
/// - `Relative`: `r_i = (y_i - f_i) / |y_i|` without errors. With errors the
///   relative weighting `(s_i / |y_i|)` cancels and it equals `Absolute`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ResidualKind {
    /// `(y - f) / s`.
    #[default]
    Absolute,
    /// `(ln y - ln f) / (s / y)`.
    Log,
    /// `(y - f) / |y|` (equals `Absolute` when errors are given).
    Relative,
}

impl std::str::FromStr for ResidualKind {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "absolute" | "abs" => Ok(ResidualKind::Absolute),
            "log" => Ok(ResidualKind::Log),
            "relative" | "rel" => Ok(ResidualKind::Relative),
            _ => Err(format!(
                "unknown residual kind `{s}` (allowed: absolute, log, relative)"
            )),
        }
    }
}

/// A model `y = f(x; p)` with named parameters.
///
/// Implement [`CurveModel::gradient`] analytically where it is simple; the
/// default is a central finite difference.
pub trait CurveModel {
    /// Short name (the one `rheodisk fit --model` takes).
    fn name(&self) -> &'static str;
    /// Names of the parameters, in order.
    fn param_names(&self) -> &'static [&'static str];
    /// Number of parameters.
    fn n_params(&self) -> usize {
        self.param_names().len()
    }
    /// The model value at `x`.
    fn eval(&self, params: &[f64], x: f64) -> f64;
    /// `d f / d p_j` at `x`, written into `grad` (length `n_params`).
    fn gradient(&self, params: &[f64], x: f64, grad: &mut [f64]) {
        let mut p = params.to_vec();
        for j in 0..params.len() {
            let h = if params[j] == 0.0 {
                6e-6
            } else {
                6e-6 * params[j].abs()
            };
            p[j] = params[j] + h;
            let fp = self.eval(&p, x);
            p[j] = params[j] - h;
            let fm = self.eval(&p, x);
            p[j] = params[j];
            grad[j] = (fp - fm) / (2.0 * h);
        }
    }
    /// Default bounds of the parameters (all free unless overridden).
    fn bounds(&self) -> Vec<Bound> {
        vec![Bound::FREE; self.n_params()]
    }
    /// Whether the model needs `x > 0` (flow models with powers of the rate).
    fn requires_positive_x(&self) -> bool {
        true
    }
    /// Whether the model needs `y > 0` (flow models: a flow curve's
    /// stresses are positive; by default as [`requires_positive_x`](Self::requires_positive_x)).
    fn requires_positive_y(&self) -> bool {
        self.requires_positive_x()
    }
    /// A starting point for the fit, from the data.
    fn initial_guess(&self, data: &CurveData) -> Vec<f64>;
}

/// Options of [`fit_curve`] and of the other fits built on it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FitOptions {
    /// Kind of residual.
    pub residuals: ResidualKind,
    /// Starting point (default: the model's [`CurveModel::initial_guess`]).
    pub start: Option<Vec<f64>>,
    /// Bounds (default: the model's [`CurveModel::bounds`]).
    pub bounds: Option<Vec<Bound>>,
    /// Solver options.
    pub lm: LmOptions,
}

impl FitOptions {
    /// Default options with the given kind of residual.
    #[must_use]
    pub fn with_residuals(residuals: ResidualKind) -> Self {
        FitOptions {
            residuals,
            ..FitOptions::default()
        }
    }
}

/// The least-squares problem of a [`CurveModel`] on [`CurveData`].
pub struct CurveProblem<'a, M: CurveModel + ?Sized> {
    model: &'a M,
    data: &'a CurveData,
    kind: ResidualKind,
}

impl<'a, M: CurveModel + ?Sized> CurveProblem<'a, M> {
    /// Wraps model, data and residual kind (no checks: see [`fit_curve`]).
    pub fn new(model: &'a M, data: &'a CurveData, kind: ResidualKind) -> Self {
        CurveProblem { model, data, kind }
    }

    /// Weight `1/scale_i` and transformed datum of point `i`.
    fn scale(&self, i: usize) -> f64 {
        let y = self.data.y[i];
        match (self.kind, &self.data.err) {
            (ResidualKind::Absolute, _) | (ResidualKind::Relative, Some(_)) => {
                self.data.err_or_one(i)
            }
            (ResidualKind::Relative, None) => y.abs().max(f64::MIN_POSITIVE),
            (ResidualKind::Log, Some(e)) => e[i] / y,
            (ResidualKind::Log, None) => 1.0,
        }
    }
}

impl<M: CurveModel + ?Sized> LeastSquaresProblem for CurveProblem<'_, M> {
    fn n_params(&self) -> usize {
        self.model.n_params()
    }
    fn n_residuals(&self) -> usize {
        self.data.len()
    }
    fn residuals(&self, params: &[f64], out: &mut [f64]) {
        for (i, r) in out.iter_mut().enumerate() {
            let f = self.model.eval(params, self.data.x[i]);
            let y = self.data.y[i];
            let d = match self.kind {
                ResidualKind::Log => {
                    if f > 0.0 {
                        y.ln() - f.ln()
                    } else {
                        f64::NAN
                    }
                }
                _ => y - f,
            };
            *r = d / self.scale(i);
        }
    }
    fn jacobian(&self, params: &[f64], jac: &mut Mat<f64>) -> bool {
        let m = self.model.n_params();
        let mut g = vec![0.0; m];
        for i in 0..self.data.len() {
            let x = self.data.x[i];
            self.model.gradient(params, x, &mut g);
            let s = self.scale(i);
            let factor = match self.kind {
                ResidualKind::Log => -1.0 / (self.model.eval(params, x) * s),
                _ => -1.0 / s,
            };
            for (j, gj) in g.iter().enumerate() {
                jac[(i, j)] = gj * factor;
            }
        }
        true
    }
    fn has_errors(&self) -> bool {
        self.data.err.is_some()
    }
    fn param_names(&self) -> Vec<String> {
        self.model
            .param_names()
            .iter()
            .map(|s| (*s).to_string())
            .collect()
    }
}

/// Fits `model` to `data`.
///
/// Checks: enough points (more than parameters), `x > 0` if the model
/// needs it, `y > 0` for log residuals, start and bounds of the right
/// length.
///
/// # Errors
/// [`ModelError::TooFewPoints`], [`ModelError::NonPositiveRate`],
/// [`ModelError::NonPositive`], [`ModelError::WrongParamCount`] and the
/// solver's errors (see [`crate::lsq::levenberg_marquardt`]).
///
/// ```
/// use rheo_models::curve::{CurveData, FitOptions, fit_curve};
/// use rheo_models::models::HerschelBulkley;
/// let x: Vec<f64> = (0..20).map(|i| 1e-5 * 10f64.powf(i as f64 / 5.0)).collect();
/// let y = x.iter().map(|g| 1e-3 + 0.2 * g.powf(0.5)).collect();
/// let data = CurveData::new(x, y, None).unwrap();
/// let fit = fit_curve(&HerschelBulkley, &data, &FitOptions::default()).unwrap();
/// assert!((fit.params[0] - 1e-3).abs() < 1e-12);
/// assert!((fit.params[2] - 0.5).abs() < 1e-9);
/// ```
pub fn fit_curve<M: CurveModel + ?Sized>(
    model: &M,
    data: &CurveData,
    opts: &FitOptions,
) -> Result<FitResult> {
    fit_curve_fixed(model, data, opts, &[])
}

/// [`fit_curve`] with the parameters `j` where `fixed[j]` is `Some(v)` held
/// at `v` (empty: none; see [`crate::lsq::levenberg_marquardt_fixed`]). The
/// point counts are checked against the free parameters.
///
/// # Errors
/// As [`fit_curve`], and [`ModelError::AllFixed`].
pub fn fit_curve_fixed<M: CurveModel + ?Sized>(
    model: &M,
    data: &CurveData,
    opts: &FitOptions,
    fixed: &[Option<f64>],
) -> Result<FitResult> {
    let m = model.n_params()
        - fixed
            .iter()
            .filter(|f| f.is_some())
            .count()
            .min(model.n_params());
    if data.is_empty() {
        return Err(ModelError::Empty);
    }
    if data.len() <= m {
        return Err(ModelError::TooFewPoints {
            points: data.len(),
            params: m,
        });
    }
    let mut xs = data.x.clone();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    if xs.len() < m {
        return Err(ModelError::TooFewDistinct {
            distinct: xs.len(),
            params: m,
        });
    }
    if model.requires_positive_x() {
        data.check_positive_x()?;
    }
    if opts.residuals == ResidualKind::Log || model.requires_positive_y() {
        data.check_positive_y()?;
    }
    let start = match &opts.start {
        Some(s) => s.clone(),
        None => model.initial_guess(data),
    };
    let bounds = match &opts.bounds {
        Some(b) => b.clone(),
        None => model.bounds(),
    };
    let problem = CurveProblem::new(model, data, opts.residuals);
    levenberg_marquardt_fixed(&problem, &start, &bounds, fixed, &opts.lm)
}

/// Per-point residuals of `params` on `data`: the misfit in the space of
/// the residual kind (`y - f`, or `ln y - ln f` for log residuals) and the
/// weighted residual the solver squares (that misfit divided by the point's
/// scale, see [`ResidualKind`]).
///
/// ```
/// use rheo_models::curve::{CurveData, ResidualKind, point_residuals};
/// use rheo_models::models::PowerLaw;
/// let data = CurveData::new(vec![1.0], vec![2.0], Some(vec![0.5])).unwrap();
/// let r = point_residuals(&PowerLaw, &[1.0, 1.0], &data, ResidualKind::Absolute);
/// assert_eq!(r, vec![(1.0, 2.0)]);
/// ```
#[must_use]
pub fn point_residuals<M: CurveModel + ?Sized>(
    model: &M,
    params: &[f64],
    data: &CurveData,
    kind: ResidualKind,
) -> Vec<(f64, f64)> {
    let problem = CurveProblem::new(model, data, kind);
    let mut w = vec![0.0; data.len()];
    problem.residuals(params, &mut w);
    (0..data.len())
        .map(|i| {
            let f = model.eval(params, data.x[i]);
            let y = data.y[i];
            let d = match kind {
                ResidualKind::Log if f > 0.0 && y > 0.0 => y.ln() - f.ln(),
                ResidualKind::Log => f64::NAN,
                _ => y - f,
            };
            (d, w[i])
        })
        .collect()
}

/// Weighted linear least squares on one or two basis functions with
/// non-negative coefficients; returns the coefficients and the weighted sum
/// of squares. Used for starting values (the models are linear in all but
/// one parameter).
pub(crate) fn nonneg_linear_fit(bases: &[&[f64]], y: &[f64], w: &[f64]) -> (Vec<f64>, f64) {
    let sse = |c: &[f64]| -> f64 {
        (0..y.len())
            .map(|i| {
                let f: f64 = bases.iter().zip(c).map(|(b, cj)| b[i] * cj).sum();
                let d = (y[i] - f) * w[i];
                d * d
            })
            .sum()
    };
    let single = |b: &[f64]| -> f64 {
        let num: f64 = (0..y.len()).map(|i| b[i] * y[i] * w[i] * w[i]).sum();
        let den: f64 = (0..y.len()).map(|i| b[i] * b[i] * w[i] * w[i]).sum();
        if den > 0.0 { (num / den).max(0.0) } else { 0.0 }
    };
    match bases.len() {
        1 => {
            let c = vec![single(bases[0])];
            let s = sse(&c);
            (c, s)
        }
        2 => {
            let (a, b) = (bases[0], bases[1]);
            let mut saa = 0.0;
            let mut sab = 0.0;
            let mut sbb = 0.0;
            let mut say = 0.0;
            let mut sby = 0.0;
            for i in 0..y.len() {
                let ww = w[i] * w[i];
                saa += a[i] * a[i] * ww;
                sab += a[i] * b[i] * ww;
                sbb += b[i] * b[i] * ww;
                say += a[i] * y[i] * ww;
                sby += b[i] * y[i] * ww;
            }
            let det = saa * sbb - sab * sab;
            let mut candidates = vec![vec![single(a), 0.0], vec![0.0, single(b)]];
            if det > 0.0 {
                let ca = (say * sbb - sby * sab) / det;
                let cb = (sby * saa - say * sab) / det;
                if ca >= 0.0 && cb >= 0.0 {
                    candidates.push(vec![ca, cb]);
                }
            }
            candidates
                .into_iter()
                .map(|c| {
                    let s = sse(&c);
                    (c, s)
                })
                .min_by(|p, q| p.1.total_cmp(&q.1))
                .expect("two candidates")
        }
        _ => unreachable!("one or two bases"),
    }
}

/// Weights for starting-value fits: relative (`1/|y|`) when all `y > 0`,
/// else `1/err` (or 1).
pub(crate) fn start_weights(data: &CurveData) -> Vec<f64> {
    if data.y.iter().all(|&v| v > 0.0) {
        data.y.iter().map(|v| 1.0 / v).collect()
    } else {
        (0..data.len()).map(|i| 1.0 / data.err_or_one(i)).collect()
    }
}

/// `n` log-spaced points from `lo` to `hi` (both included exactly).
#[must_use]
pub fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![lo];
    }
    let (a, b) = (lo.ln(), hi.ln());
    let mut g: Vec<f64> = (0..n)
        .map(|i| (a + (b - a) * i as f64 / (n - 1) as f64).exp())
        .collect();
    // The ends exactly as given.
    g[0] = lo;
    g[n - 1] = hi;
    g
}
