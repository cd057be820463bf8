//! Weighted nonlinear least squares by Levenberg-Marquardt, with bounds.
//!
//! Minimises `chi2(p) = sum_i r_i(p)^2` for a [`LeastSquaresProblem`] whose
//! residuals are already weighted (for data with standard errors `s_i`,
//! `r_i = (y_i - f(x_i; p)) / s_i`).
//!
//! # Algorithm
//! - Marquardt scaling: the Jacobian columns are scaled by `D_j`, the largest
//!   column norm seen so far in the descent (as in MINPACK's `lmder`; never
//!   decreasing, 1 for a column that has been zero throughout), so the
//!   damping is invariant to the units of the parameters.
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
//! - A descent stops when the scaled gradient (largest cosine between `r`
//!   and a Jacobian column) falls below `gtol`, or both the actual and the
//!   predicted relative reduction of `chi2` fall below `ftol`, or a relative
//!   step falls below `xtol`, or no trial step reduces `chi2` any more. Then
//!   up to [`LmOptions::polish_steps`] undamped Gauss-Newton steps are kept
//!   while they shrink the scaled gradient without raising `chi2` by more
//!   than a relative `1e-10` (the last digits of a poorly determined
//!   parameter move `chi2` by less than the rounding of the residuals).
//!
//! # Convergence is a stationarity test
//! A stop is only a convergence ([`FitResult::converged`]) if the end point
//! passes a stationarity test: the residual is zero to rounding, or every
//! free parameter has a scaled gradient below [`LmOptions::stationary_gtol`]
//! (or one no larger than the rounding of the residuals allows) and none is
//! *flat*, its Jacobian column vanished (exactly zero, or `eps` times the
//! largest norm it had). A stop that fails the test is
//! [`Termination::Stalled`]: the solver stopped improving at a point that
//! is not shown to be a minimum; [`FitResult::scaled_gradient`] and
//! [`FitResult::flat`] say why.
//!
//! # Leaving plateaus: restarts
//! Where an exponential term underflows on all the data (a rate far too
//! large), its amplitude and rate have zero Jacobian columns: the gradient
//! vanishes although the point is no minimum, and no damped step can leave
//! it. Geodesic acceleration (Transtrum and Sethna) corrects the step by the
//! curvature along it, which is zero there too, so the solver restarts
//! instead: a stalled descent is followed by up to [`LmOptions::restarts`]
//! descents from deterministic points around the best point so far (flat
//! parameters moved by 1, 1, 2, 2, 3, 3, ... decades in mirrored sign
//! patterns, the others kept; without flat parameters all move by a tenth
//! of that). A restart replaces the best point only if it lowers `chi2`,
//! and the restarts stop at the first point that passes the stationarity
//! test. Each descent has its own budget of [`LmOptions::max_iterations`];
//! [`FitResult::iterations`] counts them all, [`FitResult::restarts`] the
//! restarts made.
//!
//! The code: `run` (one descent and its polish), `stationarity` (the
//! test), `restart` (the restart points), `linalg` (SVD, steps,
//! covariance), `eval` (residuals, finite differences).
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

mod eval;
mod fixed;
mod linalg;
mod restart;
mod run;
mod stationarity;

pub use eval::finite_difference_jacobian;
pub use fixed::levenberg_marquardt_fixed;
use linalg::covariance_from_jacobian;

use crate::error::{ModelError, Result};
use eval::Evaluator;
use faer::Mat;
use run::{Run, Stop};
use serde::{Deserialize, Serialize};
use stationarity::{Stationarity, assess};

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
    /// Maximum number of iterations (Jacobian evaluations) of one descent
    /// (the first and each restart).
    pub max_iterations: usize,
    /// Relative reduction of chi-square below which the fit has converged.
    pub ftol: f64,
    /// Relative step (in scaled parameters) below which the fit has converged.
    pub xtol: f64,
    /// Scaled gradient (cosine between `r` and each Jacobian column) below
    /// which the fit has converged.
    pub gtol: f64,
    /// Scaled gradient below which an end point counts as a minimum (the
    /// stationarity test of [`FitResult::converged`]; see the module docs).
    pub stationary_gtol: f64,
    /// Restarts after a stalled descent (see the module docs); 0 disables
    /// them.
    pub restarts: usize,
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
            stationary_gtol: 1e-8,
            restarts: 8,
            initial_damping: 1e-3,
            polish_steps: 50,
            covariance: CovarianceScaling::Auto,
            accept_unconverged: false,
        }
    }
}

/// Why the solver stopped. The first five are convergences (the end point
/// passed the stationarity test, see the module docs); [`Stalled`] and
/// [`MaxIterations`] are not.
///
/// [`Stalled`]: Termination::Stalled
/// [`MaxIterations`]: Termination::MaxIterations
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
    /// No trial step reduced chi-square any more and the point is
    /// stationary: the minimum is resolved to floating-point precision.
    Precision,
    /// The solver stopped improving (or the restarts ran out) at a point
    /// that fails the stationarity test: a plateau, a saddle or a valley it
    /// cannot follow. The parameters are not shown to be a minimum.
    Stalled,
    /// The iteration limit of the first descent was hit.
    MaxIterations,
}

impl Termination {
    /// Whether this is a convergence (the stationarity test passed).
    #[must_use]
    pub const fn is_converged(self) -> bool {
        !matches!(self, Termination::Stalled | Termination::MaxIterations)
    }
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
    /// Akaike information criterion: `chi2 + 2k` when the covariance is not
    /// scaled (known errors), else `n ln(chi2 / n) + 2k` (see the module
    /// docs; [`crate::report::InformationCriteria`] gives both, named).
    pub aic: f64,
    /// Bayesian information criterion: `chi2 + k ln n` (known errors), else
    /// `n ln(chi2 / n) + k ln n`.
    pub bic: f64,
    /// Iterations (Jacobian evaluations) taken.
    pub iterations: usize,
    /// Residual evaluations taken (finite differences included).
    pub evaluations: usize,
    /// Whether the end point passed the stationarity test (see the module
    /// docs); `false` for [`Termination::Stalled`] and
    /// [`Termination::MaxIterations`].
    pub converged: bool,
    /// Why the solver stopped.
    pub termination: Termination,
    /// Scaled gradient at the solution: the largest `|J_j . r| / (|J_j| |r|)`
    /// over the free parameters that are not flat.
    #[serde(default)]
    pub scaled_gradient: f64,
    /// Which parameters are flat at the solution: free, with a vanished
    /// Jacobian column (they do not move the residuals; a plateau).
    #[serde(default)]
    pub flat: Vec<bool>,
    /// Restarts made after stalled descents.
    #[serde(default)]
    pub restarts: usize,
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

    /// Whether the fit stalled ([`Termination::Stalled`]).
    #[must_use]
    pub fn stalled(&self) -> bool {
        self.termination == Termination::Stalled
    }

    /// Names of the flat parameters.
    #[must_use]
    pub fn flat_params(&self) -> Vec<&str> {
        self.param_names
            .iter()
            .zip(&self.flat)
            .filter(|(_, f)| **f)
            .map(|(n, _)| n.as_str())
            .collect()
    }
}

/// Minimises `sum r_i(p)^2` from `start` within `bounds` (empty slice: no
/// bounds; else one per parameter).
///
/// The start is projected into the bounds. Requires more residuals than
/// parameters. A stalled fit (see [`Termination::Stalled`]) is returned,
/// with `converged == false`, not as an error.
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
    let p0: Vec<f64> = start
        .iter()
        .zip(&bounds)
        .map(|(&x, b)| b.clamp(x))
        .collect();
    let mut best = run::descend(&mut ev, p0, opts)?;
    let mut iterations = best.iterations;
    let mut st = judge(&best, &bounds, opts);
    let mut restarts = 0;
    if best.stop != Stop::MaxIterations {
        while !st.stationary && restarts < opts.restarts {
            restarts += 1;
            let q = restart::restart_point(&best.p, &st.flat, restarts, &bounds);
            // A restart point where the model breaks down is skipped.
            let Ok(trial) = run::descend(&mut ev, q, opts) else {
                continue;
            };
            iterations += trial.iterations;
            if trial.chi2 < best.chi2 {
                st = judge(&trial, &bounds, opts);
                best = trial;
            }
        }
    }
    let termination = if !st.stationary {
        if best.stop == Stop::MaxIterations && restarts == 0 {
            Termination::MaxIterations
        } else {
            Termination::Stalled
        }
    } else {
        match best.stop {
            Stop::ZeroResidual => Termination::ZeroResidual,
            Stop::Gradient => Termination::Gradient,
            Stop::CostChange => Termination::CostChange,
            Stop::StepSize => Termination::StepSize,
            Stop::NoReduction => Termination::Precision,
            Stop::MaxIterations => Termination::MaxIterations,
        }
    };
    let converged = termination.is_converged();
    let Run { p, chi2, jac, .. } = best;
    if termination == Termination::MaxIterations && !opts.accept_unconverged {
        return Err(ModelError::NotConverged {
            iterations,
            chi2,
            gradient: st.scaled_gradient,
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
        scaled_gradient: st.scaled_gradient,
        flat: st.flat,
        restarts,
        covariance_scaled: scaled,
        at_bound,
        rank,
    })
}

fn judge(run: &Run, bounds: &[Bound], opts: &LmOptions) -> Stationarity {
    assess(
        &run.jac,
        &run.r,
        run.chi2,
        &run.p,
        bounds,
        &run.col_max,
        opts.stationary_gtol,
    )
}
