//! Weighted nonlinear least squares by Levenberg-Marquardt, with bounds.
//!
//! Minimises `chi2(p) = sum_i r_i(p)^2` for a [`LeastSquaresProblem`] whose
//! residuals are already weighted (for data with standard errors `s_i`,
//! `r_i = (y_i - f(x_i; p)) / s_i`).
//!
//! # Algorithm
//! - Marquardt scaling: the Jacobian columns are scaled by `D_j`, the largest
//!   column norm seen so far (as in MINPACK), so the damping is invariant to
//!   the units of the parameters.
//! - Each iteration takes one thin SVD (faer, sequential) of the scaled
//!   Jacobian `J D^-1 = U S V^T`; the damped step for any damping `lambda` is
//!   then `D delta = -V diag(s / (s^2 + lambda)) U^T r`, so rejected trials
//!   cost one residual evaluation and no new factorisation. Working with the
//!   SVD of `J` (not with the normal equations `J^T J`) keeps the full
//!   precision on ill-conditioned problems (NIST Lanczos, MGH17).
//! - The damping follows Nielsen's rule (H. B. Nielsen, IMM-REP-1999-05):
//!   after an accepted step with gain ratio `rho`,
//!   `lambda *= max(1/3, 1 - (2 rho - 1)^3)`; after a rejected one
//!   `lambda *= nu, nu *= 2`.
//! - Bounds by projection: a trial point is clipped into the box, and
//!   parameters that sit on a bound with the gradient pushing outward are
//!   held fixed for that iteration (an active set), so the solver can slide
//!   along a bound.
//! - Termination: the scaled gradient (largest cosine between `r` and a
//!   Jacobian column) below `gtol`, or both the actual and the predicted
//!   relative reduction of `chi2` below `ftol`, or a relative step below
//!   `xtol`, or no further reduction possible within floating-point precision.
//!   Then up to [`LmOptions::polish_steps`] undamped Gauss-Newton steps are
//!   kept while they shrink the scaled gradient without raising `chi2` by
//!   more than a relative `1e-10` (the last digits of a poorly determined
//!   parameter move `chi2` by less than the rounding of the residuals).
//!
//! # Uncertainties
//! The covariance is `C = (J^T J)^-1` at the solution, from the SVD (a
//! pseudo-inverse, singular values below `max(n, m) eps s_max` dropped; the
//! [`FitResult::rank`] says how many were kept). If the residuals were
//! weighted with known standard errors, `C` is the covariance of the
//! parameters as it stands. If not ([`CovarianceScaling::Auto`] with a
//! problem that says [`LeastSquaresProblem::has_errors`] is false), the
//! unknown noise variance is estimated by the reduced chi-square and
//! `C` is multiplied by `chi2 / dof` (this is also what the NIST certified
//! standard deviations are). Standard errors are `sqrt(C_jj)`. A parameter
//! that ends on a bound is flagged in [`FitResult::at_bound`]; its Gaussian
//! error is then not meaningful.
//!
//! # Model comparison
//! With `n` residuals, `k` parameters:
//! - errors known (covariance not scaled): `AIC = chi2 + 2k`,
//!   `BIC = chi2 + k ln n` (that is `-2 ln L` up to a constant);
//! - errors unknown (covariance scaled): `AIC = n ln(chi2 / n) + 2k`,
//!   `BIC = n ln(chi2 / n) + k ln n` (Gaussian likelihood with the variance
//!   profiled out).
//!
//! Compare criteria only between fits of the same data with the same kind
//! of residual and weighting; the lower value is preferred.

use crate::error::{ModelError, Result};
use faer::Mat;
use serde::{Deserialize, Serialize};

/// Relative step of the central finite differences, `eps^(1/3)`.
const FD_STEP: f64 = 6.055_454_452_393_343e-6;

/// A box constraint `lower <= p <= upper` on one parameter (either end may
/// be infinite).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bound {
    /// Lower end (may be `-inf`).
    pub lower: f64,
    /// Upper end (may be `+inf`).
    pub upper: f64,
}

impl Bound {
    /// No constraint.
    pub const FREE: Bound = Bound {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
    };
    /// `p >= 0`.
    pub const NON_NEGATIVE: Bound = Bound {
        lower: 0.0,
        upper: f64::INFINITY,
    };

    /// `lower <= p <= upper`.
    #[must_use]
    pub const fn new(lower: f64, upper: f64) -> Self {
        Bound { lower, upper }
    }

    /// `p >= lower`.
    #[must_use]
    pub const fn at_least(lower: f64) -> Self {
        Bound {
            lower,
            upper: f64::INFINITY,
        }
    }

    /// `p <= upper`.
    #[must_use]
    pub const fn at_most(upper: f64) -> Self {
        Bound {
            lower: f64::NEG_INFINITY,
            upper,
        }
    }

    /// The nearest point of the interval.
    #[must_use]
    pub fn clamp(&self, p: f64) -> f64 {
        p.max(self.lower).min(self.upper)
    }

    /// Whether `p` lies in the interval.
    #[must_use]
    pub fn contains(&self, p: f64) -> bool {
        p >= self.lower && p <= self.upper
    }

    fn is_valid(&self) -> bool {
        !self.lower.is_nan() && !self.upper.is_nan() && self.lower <= self.upper
    }
}

impl Default for Bound {
    fn default() -> Self {
        Bound::FREE
    }
}

/// A least-squares problem: residuals `r(p)` (already weighted) and,
/// optionally, their Jacobian.
pub trait LeastSquaresProblem {
    /// Number of parameters `m`.
    fn n_params(&self) -> usize;
    /// Number of residuals `n`.
    fn n_residuals(&self) -> usize;
    /// Writes the `n` residuals at `params` into `out`.
    fn residuals(&self, params: &[f64], out: &mut [f64]);
    /// Writes `d r_i / d p_j` into `jac` (`n x m`) and returns `true`; the
    /// default returns `false`, and the solver then uses central finite
    /// differences (see [`finite_difference_jacobian`]).
    fn jacobian(&self, _params: &[f64], _jac: &mut Mat<f64>) -> bool {
        false
    }
    /// Whether the residuals are weighted by known standard errors (then the
    /// covariance is not rescaled under [`CovarianceScaling::Auto`]).
    fn has_errors(&self) -> bool {
        false
    }
    /// Names of the parameters, for the result (default `p0, p1, ...`).
    fn param_names(&self) -> Vec<String> {
        (0..self.n_params()).map(|j| format!("p{j}")).collect()
    }
}

/// Whether to multiply the covariance by the reduced chi-square.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum CovarianceScaling {
    /// Scale when the problem has no known errors, else not.
    #[default]
    Auto,
    /// Always scale (errors known only up to a common factor).
    Always,
    /// Never scale (errors known absolutely).
    Never,
}

/// Options of the Levenberg-Marquardt solver.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LmOptions {
    /// Maximum number of iterations (Jacobian evaluations).
    pub max_iterations: usize,
    /// Relative reduction of chi-square below which the fit has converged.
    pub ftol: f64,
    /// Relative step (in scaled parameters) below which the fit has converged.
    pub xtol: f64,
    /// Scaled gradient (cosine between `r` and each Jacobian column) below
    /// which the fit has converged.
    pub gtol: f64,
    /// Initial damping, relative to the unit-norm scaled Jacobian columns.
    pub initial_damping: f64,
    /// Undamped Gauss-Newton steps after convergence, each kept only if it
    /// shrinks the scaled gradient and raises chi-square by at most a
    /// relative 1e-10; they stop at the first that fails (recovers the last
    /// digits of ill-determined parameters,
    /// whose effect on chi-square is below its floating-point resolution).
    pub polish_steps: usize,
    /// Covariance scaling.
    pub covariance: CovarianceScaling,
    /// Return an unconverged result (with `converged == false`) instead of
    /// [`ModelError::NotConverged`] when the iteration limit is hit.
    pub accept_unconverged: bool,
}

impl Default for LmOptions {
    fn default() -> Self {
        LmOptions {
            max_iterations: 1000,
            ftol: 1e-15,
            xtol: 1e-14,
            gtol: 1e-14,
            initial_damping: 1e-3,
            polish_steps: 50,
            covariance: CovarianceScaling::Auto,
            accept_unconverged: false,
        }
    }
}

/// Why the solver stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Termination {
    /// The residual vanished (to the last bit).
    ZeroResidual,
    /// The scaled gradient fell below `gtol`.
    Gradient,
    /// The relative reduction of chi-square fell below `ftol`.
    CostChange,
    /// The relative step fell below `xtol`.
    StepSize,
    /// No trial step reduced chi-square any more: the minimum is resolved to
    /// floating-point precision.
    NoFurtherReduction,
    /// The iteration limit was hit (not converged).
    MaxIterations,
}

/// The outcome of a fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitResult {
    /// Parameter names, in order.
    pub param_names: Vec<String>,
    /// Best-fit parameters.
    pub params: Vec<f64>,
    /// Standard errors, `sqrt` of the covariance diagonal.
    pub std_errors: Vec<f64>,
    /// Covariance matrix of the parameters (row-major, `m x m`).
    pub covariance: Vec<Vec<f64>>,
    /// Sum of squared weighted residuals at the solution (for unweighted
    /// problems: the residual sum of squares).
    pub chi2: f64,
    /// Number of residuals (data points).
    pub n_points: usize,
    /// Degrees of freedom, `n_points - m`.
    pub dof: usize,
    /// `chi2 / dof`.
    pub reduced_chi2: f64,
    /// Akaike information criterion (see the module docs for the convention).
    pub aic: f64,
    /// Bayesian information criterion (see the module docs).
    pub bic: f64,
    /// Iterations (Jacobian evaluations) taken.
    pub iterations: usize,
    /// Residual evaluations taken (finite differences included).
    pub evaluations: usize,
    /// Whether a convergence criterion was met.
    pub converged: bool,
    /// Why the solver stopped.
    pub termination: Termination,
    /// Whether the covariance was multiplied by the reduced chi-square.
    pub covariance_scaled: bool,
    /// Which parameters ended on a bound.
    pub at_bound: Vec<bool>,
    /// Numerical rank of the Jacobian at the solution.
    pub rank: usize,
}

impl FitResult {
    /// The value and standard error of the parameter called `name`.
    #[must_use]
    pub fn param(&self, name: &str) -> Option<(f64, f64)> {
        let j = self.param_names.iter().position(|n| n == name)?;
        Some((self.params[j], self.std_errors[j]))
    }
}

/// Central finite-difference Jacobian of `problem` at `params`, one-sided
/// where a central step would leave `bounds`. The step for parameter `j` is
/// `h_j = eps^(1/3) |p_j|`, or `eps^(1/3)` when `p_j = 0`. Returns the number
/// of residual evaluations.
pub fn finite_difference_jacobian<P: LeastSquaresProblem + ?Sized>(
    problem: &P,
    params: &[f64],
    bounds: &[Bound],
    jac: &mut Mat<f64>,
) -> usize {
    let n = problem.n_residuals();
    let m = problem.n_params();
    let mut p = params.to_vec();
    let mut r_plus = vec![0.0; n];
    let mut r_minus = vec![0.0; n];
    let mut evals = 0;
    for j in 0..m {
        let b = bounds.get(j).copied().unwrap_or(Bound::FREE);
        let pj = params[j];
        let h = if pj == 0.0 {
            FD_STEP
        } else {
            FD_STEP * pj.abs()
        };
        let (lo, hi) = match (pj - h >= b.lower, pj + h <= b.upper) {
            (true, true) => (pj - h, pj + h),
            (false, true) => (pj, pj + h),
            (true, false) => (pj - h, pj),
            (false, false) => (b.lower, b.upper),
        };
        p[j] = hi;
        problem.residuals(&p, &mut r_plus);
        p[j] = lo;
        problem.residuals(&p, &mut r_minus);
        p[j] = pj;
        evals += 2;
        let width = hi - lo;
        for i in 0..n {
            jac[(i, j)] = if width > 0.0 {
                (r_plus[i] - r_minus[i]) / width
            } else {
                0.0
            };
        }
    }
    evals
}

/// Thin SVD `A = U diag(s) V^T`, sequential (no thread pool for the small
/// matrices of a fit).
pub(crate) fn thin_svd(a: faer::MatRef<'_, f64>) -> (Mat<f64>, Vec<f64>, Mat<f64>) {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::svd::{ComputeSvdVectors, svd, svd_scratch};
    let (n, m) = a.shape();
    let k = n.min(m);
    let mut u = Mat::<f64>::zeros(n, k);
    let mut v = Mat::<f64>::zeros(m, k);
    let mut s = faer::diag::Diag::<f64>::zeros(k);
    let par = faer::Par::Seq;
    let mut buf = MemBuffer::new(svd_scratch::<f64>(
        n,
        m,
        ComputeSvdVectors::Thin,
        ComputeSvdVectors::Thin,
        par,
        Default::default(),
    ));
    let ok = svd(
        a,
        s.as_mut(),
        Some(u.as_mut()),
        Some(v.as_mut()),
        par,
        MemStack::new(&mut buf),
        Default::default(),
    );
    if ok.is_err() {
        // The SVD did not converge (only for non-finite input): signal by NaN.
        return (u, vec![f64::NAN; k], v);
    }
    let sv = (0..k).map(|i| s.column_vector()[i]).collect();
    (u, sv, v)
}

struct Evaluator<'a, P: LeastSquaresProblem + ?Sized> {
    problem: &'a P,
    bounds: Vec<Bound>,
    evaluations: usize,
}

impl<P: LeastSquaresProblem + ?Sized> Evaluator<'_, P> {
    fn residuals(&mut self, p: &[f64], out: &mut [f64]) -> f64 {
        self.evaluations += 1;
        self.problem.residuals(p, out);
        sum_sq(out)
    }

    fn jacobian(&mut self, p: &[f64], jac: &mut Mat<f64>) {
        if !self.problem.jacobian(p, jac) {
            self.evaluations += finite_difference_jacobian(self.problem, p, &self.bounds, jac);
        }
    }
}

fn sum_sq(r: &[f64]) -> f64 {
    // Two-pass scaled sum keeps tiny residuals (NIST Lanczos1) from
    // underflow and huge ones from overflow.
    let scale = r.iter().fold(0.0_f64, |a, &x| a.max(x.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return if r.iter().all(|x| x.is_finite()) {
            0.0
        } else {
            f64::NAN
        };
    }
    let s: f64 = r.iter().map(|&x| (x / scale) * (x / scale)).sum();
    s * scale * scale
}

/// Minimises `sum r_i(p)^2` from `start` within `bounds` (empty slice: no
/// bounds; else one per parameter).
///
/// The start is projected into the bounds. Requires more residuals than
/// parameters.
///
/// # Errors
/// [`ModelError::WrongParamCount`], [`ModelError::InvalidBound`],
/// [`ModelError::TooFewPoints`], [`ModelError::NonFiniteStart`],
/// [`ModelError::NonFiniteJacobian`], and
/// [`ModelError::NotConverged`] unless [`LmOptions::accept_unconverged`].
///
/// ```
/// use rheo_models::lsq::{LeastSquaresProblem, LmOptions, levenberg_marquardt};
/// // y = a exp(b x) through three exact points: a = 2, b = -0.5.
/// struct Exp;
/// impl LeastSquaresProblem for Exp {
///     fn n_params(&self) -> usize { 2 }
///     fn n_residuals(&self) -> usize { 3 }
///     fn residuals(&self, p: &[f64], r: &mut [f64]) {
///         for (i, x) in [0.0_f64, 1.0, 2.0].iter().enumerate() {
///             r[i] = p[0] * (p[1] * x).exp() - 2.0 * (-0.5 * x).exp();
///         }
///     }
/// }
/// let fit = levenberg_marquardt(&Exp, &[1.0, 0.0], &[], &LmOptions::default()).unwrap();
/// assert!((fit.params[0] - 2.0).abs() < 1e-12 && (fit.params[1] + 0.5).abs() < 1e-12);
/// ```
pub fn levenberg_marquardt<P: LeastSquaresProblem + ?Sized>(
    problem: &P,
    start: &[f64],
    bounds: &[Bound],
    opts: &LmOptions,
) -> Result<FitResult> {
    let m = problem.n_params();
    let n = problem.n_residuals();
    if start.len() != m {
        return Err(ModelError::WrongParamCount {
            expected: m,
            found: start.len(),
        });
    }
    if !bounds.is_empty() && bounds.len() != m {
        return Err(ModelError::WrongParamCount {
            expected: m,
            found: bounds.len(),
        });
    }
    let bounds: Vec<Bound> = if bounds.is_empty() {
        vec![Bound::FREE; m]
    } else {
        bounds.to_vec()
    };
    for (index, b) in bounds.iter().enumerate() {
        if !b.is_valid() {
            return Err(ModelError::InvalidBound {
                index,
                lower: b.lower,
                upper: b.upper,
            });
        }
    }
    if n <= m {
        return Err(ModelError::TooFewPoints {
            points: n,
            params: m,
        });
    }
    let mut ev = Evaluator {
        problem,
        bounds: bounds.clone(),
        evaluations: 0,
    };

    let mut p: Vec<f64> = start
        .iter()
        .zip(&bounds)
        .map(|(&x, b)| b.clamp(x))
        .collect();
    let mut r = vec![0.0; n];
    let mut chi2 = ev.residuals(&p, &mut r);
    if let Some(index) = r.iter().position(|x| !x.is_finite()) {
        return Err(ModelError::NonFiniteStart { index, params: p });
    }
    let mut jac = Mat::<f64>::zeros(n, m);
    ev.jacobian(&p, &mut jac);
    check_jacobian(&jac, &p)?;
    let mut diag = vec![0.0_f64; m];
    let mut lambda = opts.initial_damping;
    let mut nu = 2.0;
    let mut iterations = 1;
    let mut r_trial = vec![0.0; n];
    let mut p_trial = vec![0.0; m];
    let mut step = vec![0.0; m];
    let mut j_step = vec![0.0; n];
    let mut grad_cos;

    let termination = 'outer: loop {
        // Marquardt scaling by the largest column norms so far.
        for (j, c) in column_norms(&jac).into_iter().enumerate() {
            diag[j] = diag[j].max(c);
            if diag[j] == 0.0 || !diag[j].is_finite() {
                diag[j] = 1.0;
            }
        }
        if chi2 == 0.0 {
            grad_cos = 0.0;
            break Termination::ZeroResidual;
        }
        let (free, cos) = gradient_state(&jac, &r, chi2, &p, &bounds);
        grad_cos = cos;
        if grad_cos <= opts.gtol || free.is_empty() {
            break Termination::Gradient;
        }
        let Some(solver) = StepSolver::new(&jac, &r, free, &diag) else {
            break Termination::NoFurtherReduction;
        };
        lambda = lambda.max(solver.lambda_floor());
        let p_scaled_norm = scaled_norm(&p, &diag);

        loop {
            solver.trial(lambda, &p, &bounds, &diag, &mut p_trial);
            for j in 0..m {
                step[j] = p_trial[j] - p[j];
            }
            let step_scaled_norm = scaled_norm(&step, &diag);
            if step_scaled_norm <= f64::EPSILON * p_scaled_norm || step_scaled_norm == 0.0 {
                break 'outer Termination::NoFurtherReduction;
            }
            let chi2_trial = ev.residuals(&p_trial, &mut r_trial);
            for (i, js_i) in j_step.iter_mut().enumerate() {
                *js_i = (0..m).map(|j| jac[(i, j)] * step[j]).sum();
            }
            // Predicted reduction of chi2/2 by the linear model.
            let pred = -(0..n).map(|i| r[i] * j_step[i]).sum::<f64>()
                - 0.5 * j_step.iter().map(|x| x * x).sum::<f64>();
            let actual = 0.5 * (chi2 - chi2_trial);
            let ok = chi2_trial.is_finite() && actual > 0.0;
            let rho = if pred > 0.0 { actual / pred } else { -1.0 };
            if ok && (rho > 1e-4 || pred <= 0.0) {
                let chi2_old = chi2;
                std::mem::swap(&mut p, &mut p_trial);
                std::mem::swap(&mut r, &mut r_trial);
                chi2 = chi2_trial;
                lambda *= f64::max(1.0 / 3.0, 1.0 - (2.0 * rho.min(1.0) - 1.0).powi(3));
                nu = 2.0;
                ev.jacobian(&p, &mut jac);
                check_jacobian(&jac, &p)?;
                iterations += 1;
                if 2.0 * actual <= opts.ftol * chi2_old && 2.0 * pred.abs() <= opts.ftol * chi2_old
                {
                    break 'outer Termination::CostChange;
                }
                if step_scaled_norm <= opts.xtol * (p_scaled_norm + opts.xtol) {
                    break 'outer Termination::StepSize;
                }
                if iterations >= opts.max_iterations {
                    break 'outer Termination::MaxIterations;
                }
                break;
            }
            lambda *= nu;
            nu *= 2.0;
            if lambda > 1e30 * solver.s_max * solver.s_max.max(1.0) || !lambda.is_finite() {
                break 'outer Termination::NoFurtherReduction;
            }
        }
    };

    // Polish: near the minimum chi2 stops resolving progress (its relative
    // changes reach the rounding level) before the parameters are as good as
    // the gradient allows. Take undamped Gauss-Newton steps as long as they
    // keep chi2 within its rounding and shrink the scaled gradient.
    if termination != Termination::MaxIterations && termination != Termination::ZeroResidual {
        let mut jac_trial = Mat::<f64>::zeros(n, m);
        for _ in 0..opts.polish_steps {
            let (free, cos) = gradient_state(&jac, &r, chi2, &p, &bounds);
            if free.is_empty() || cos == 0.0 {
                break;
            }
            let Some(solver) = StepSolver::new(&jac, &r, free, &diag) else {
                break;
            };
            solver.trial(solver.lambda_floor(), &p, &bounds, &diag, &mut p_trial);
            if p_trial == p {
                break;
            }
            let chi2_trial = ev.residuals(&p_trial, &mut r_trial);
            // chi2 itself is only known to the rounding of the residuals,
            // which for data with large values and small residuals is far
            // above eps: allow a relative 1e-10 (a shift of about 1e-5
            // standard errors at most), and judge by the gradient.
            if !(chi2_trial <= chi2 * (1.0 + 1e-10)) {
                break;
            }
            ev.jacobian(&p_trial, &mut jac_trial);
            if check_jacobian(&jac_trial, &p_trial).is_err() {
                break;
            }
            iterations += 1;
            let (_, cos_trial) =
                gradient_state(&jac_trial, &r_trial, chi2_trial, &p_trial, &bounds);
            if cos_trial >= cos {
                break;
            }
            std::mem::swap(&mut p, &mut p_trial);
            std::mem::swap(&mut r, &mut r_trial);
            std::mem::swap(&mut jac, &mut jac_trial);
            chi2 = chi2_trial;
            grad_cos = cos_trial;
        }
    }

    let converged = termination != Termination::MaxIterations;
    if !converged && !opts.accept_unconverged {
        return Err(ModelError::NotConverged {
            iterations,
            chi2,
            gradient: grad_cos,
        });
    }
    let has_errors = problem.has_errors();
    let scaled = match opts.covariance {
        CovarianceScaling::Auto => !has_errors,
        CovarianceScaling::Always => true,
        CovarianceScaling::Never => false,
    };
    let dof = n - m;
    let reduced_chi2 = chi2 / dof as f64;
    let (mut covariance, rank) = covariance_from_jacobian(&jac);
    if scaled {
        for row in &mut covariance {
            for c in row.iter_mut() {
                *c *= reduced_chi2;
            }
        }
    }
    // A rank-deficient Jacobian leaves some combination of parameters
    // undetermined: say so with infinite errors rather than a pseudo-inverse.
    let std_errors = (0..m)
        .map(|j| {
            if rank < m {
                f64::INFINITY
            } else {
                covariance[j][j].sqrt()
            }
        })
        .collect();
    let nf = n as f64;
    let kf = m as f64;
    let (aic, bic) = if scaled {
        let l = nf * (chi2 / nf).ln();
        (l + 2.0 * kf, l + kf * nf.ln())
    } else {
        (chi2 + 2.0 * kf, chi2 + kf * nf.ln())
    };
    let at_bound = p
        .iter()
        .zip(&bounds)
        .map(|(&x, b)| x <= b.lower || x >= b.upper)
        .collect();
    Ok(FitResult {
        param_names: problem.param_names(),
        params: p,
        std_errors,
        covariance,
        chi2,
        n_points: n,
        dof,
        reduced_chi2,
        aic,
        bic,
        iterations,
        evaluations: ev.evaluations,
        converged,
        termination,
        covariance_scaled: scaled,
        at_bound,
        rank,
    })
}

fn column_norms(jac: &Mat<f64>) -> Vec<f64> {
    (0..jac.ncols())
        .map(|j| {
            (0..jac.nrows())
                .map(|i| jac[(i, j)] * jac[(i, j)])
                .sum::<f64>()
                .sqrt()
        })
        .collect()
}

fn scaled_norm(x: &[f64], diag: &[f64]) -> f64 {
    x.iter()
        .zip(diag)
        .map(|(x, d)| (x * d) * (x * d))
        .sum::<f64>()
        .sqrt()
}

/// The free parameters (not held on a bound by an outward gradient) and the
/// scaled gradient: the largest `|J_j . r| / (|J_j| |r|)` over them.
fn gradient_state(
    jac: &Mat<f64>,
    r: &[f64],
    chi2: f64,
    p: &[f64],
    bounds: &[Bound],
) -> (Vec<usize>, f64) {
    let (n, m) = (jac.nrows(), jac.ncols());
    let r_norm = chi2.sqrt();
    let norms = column_norms(jac);
    let g: Vec<f64> = (0..m)
        .map(|j| (0..n).map(|i| jac[(i, j)] * r[i]).sum())
        .collect();
    let free: Vec<usize> = (0..m)
        .filter(|&j| {
            let b = bounds[j];
            !((p[j] <= b.lower && g[j] > 0.0) || (p[j] >= b.upper && g[j] < 0.0))
        })
        .collect();
    let cos = free
        .iter()
        .map(|&j| {
            if norms[j] == 0.0 || r_norm == 0.0 {
                0.0
            } else {
                (g[j] / (norms[j] * r_norm)).abs()
            }
        })
        .fold(0.0, f64::max);
    (free, cos)
}

/// The damped steps of one iteration, from one SVD of the scaled Jacobian
/// of the free parameters.
struct StepSolver {
    free: Vec<usize>,
    s: Vec<f64>,
    v: Mat<f64>,
    ut_r: Vec<f64>,
    s_max: f64,
}

impl StepSolver {
    fn new(jac: &Mat<f64>, r: &[f64], free: Vec<usize>, diag: &[f64]) -> Option<Self> {
        let n = jac.nrows();
        let js = Mat::<f64>::from_fn(n, free.len(), |i, c| jac[(i, free[c])] / diag[free[c]]);
        let (u, s, v) = thin_svd(js.as_ref());
        if s.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let s_max = s.iter().fold(0.0_f64, |a, &b| a.max(b));
        let ut_r = (0..s.len())
            .map(|c| (0..n).map(|i| u[(i, c)] * r[i]).sum())
            .collect();
        Some(StepSolver {
            free,
            s,
            v,
            ut_r,
            s_max,
        })
    }

    /// Smallest damping used: keeps the step finite for a rank-deficient
    /// Jacobian.
    fn lambda_floor(&self) -> f64 {
        f64::EPSILON * self.s_max * self.s_max
    }

    /// The trial point `clamp(p + delta(lambda))` into `out`.
    fn trial(&self, lambda: f64, p: &[f64], bounds: &[Bound], diag: &[f64], out: &mut [f64]) {
        let coef: Vec<f64> = self
            .s
            .iter()
            .zip(&self.ut_r)
            .map(|(&sk, &uk)| {
                if sk > 0.0 {
                    -sk * uk / (sk * sk + lambda)
                } else {
                    0.0
                }
            })
            .collect();
        out.copy_from_slice(p);
        for (c, &j) in self.free.iter().enumerate() {
            let ds: f64 = (0..coef.len()).map(|q| self.v[(c, q)] * coef[q]).sum();
            out[j] = bounds[j].clamp(p[j] + ds / diag[j]);
        }
    }
}

fn check_jacobian(jac: &Mat<f64>, p: &[f64]) -> Result<()> {
    for param in 0..jac.ncols() {
        for row in 0..jac.nrows() {
            if !jac[(row, param)].is_finite() {
                return Err(ModelError::NonFiniteJacobian {
                    row,
                    param,
                    params: p.to_vec(),
                });
            }
        }
    }
    Ok(())
}

/// `(J^T J)^+` from the SVD of the column-scaled `J`, and the numerical rank.
pub(crate) fn covariance_from_jacobian(jac: &Mat<f64>) -> (Vec<Vec<f64>>, usize) {
    let (n, m) = (jac.nrows(), jac.ncols());
    let d: Vec<f64> = (0..m)
        .map(|j| {
            let s = (0..n)
                .map(|i| jac[(i, j)] * jac[(i, j)])
                .sum::<f64>()
                .sqrt();
            if s > 0.0 && s.is_finite() { s } else { 1.0 }
        })
        .collect();
    let js = Mat::<f64>::from_fn(n, m, |i, j| jac[(i, j)] / d[j]);
    let (_, s, v) = thin_svd(js.as_ref());
    let s_max = s.iter().fold(0.0_f64, |a, &b| a.max(b));
    let cut = s_max * f64::EPSILON * n.max(m) as f64;
    let kept: Vec<usize> = (0..s.len()).filter(|&q| s[q] > cut).collect();
    let cov = (0..m)
        .map(|a| {
            (0..m)
                .map(|b| {
                    let c: f64 = kept
                        .iter()
                        .map(|&q| v[(a, q)] * v[(b, q)] / (s[q] * s[q]))
                        .sum();
                    c / (d[a] * d[b])
                })
                .collect()
        })
        .collect();
    (cov, kept.len())
}
