//! Fits with some parameters held fixed: the solver sees only the free
//! ones, and the result is expanded back to every parameter.

use super::{Bound, FitResult, LeastSquaresProblem, LmOptions, levenberg_marquardt};
use crate::error::{ModelError, Result};
use faer::Mat;

/// The problem in the free parameters only.
struct Reduced<'a, P: LeastSquaresProblem + ?Sized> {
    inner: &'a P,
    /// Indices of the free parameters in the full vector.
    free: Vec<usize>,
    /// The full vector with the fixed values in place.
    template: Vec<f64>,
}

impl<P: LeastSquaresProblem + ?Sized> Reduced<'_, P> {
    fn full(&self, q: &[f64]) -> Vec<f64> {
        let mut p = self.template.clone();
        for (&j, &v) in self.free.iter().zip(q) {
            p[j] = v;
        }
        p
    }
}

impl<P: LeastSquaresProblem + ?Sized> LeastSquaresProblem for Reduced<'_, P> {
    fn n_params(&self) -> usize {
        self.free.len()
    }
    fn n_residuals(&self) -> usize {
        self.inner.n_residuals()
    }
    fn residuals(&self, q: &[f64], out: &mut [f64]) {
        self.inner.residuals(&self.full(q), out);
    }
    fn jacobian(&self, q: &[f64], jac: &mut Mat<f64>) -> bool {
        let mut full = Mat::<f64>::zeros(self.inner.n_residuals(), self.inner.n_params());
        if !self.inner.jacobian(&self.full(q), &mut full) {
            return false;
        }
        for (c, &j) in self.free.iter().enumerate() {
            for i in 0..full.nrows() {
                jac[(i, c)] = full[(i, j)];
            }
        }
        true
    }
    fn has_errors(&self) -> bool {
        self.inner.has_errors()
    }
    fn param_names(&self) -> Vec<String> {
        let names = self.inner.param_names();
        self.free.iter().map(|&j| names[j].clone()).collect()
    }
}

/// [`levenberg_marquardt`] with the parameters `j` where `fixed[j]` is
/// `Some(v)` held at `v` (an empty `fixed`: none).
///
/// The solver runs on the free parameters; the result lists every
/// parameter, a fixed one with its value, a zero standard error, zero
/// rows and columns of the covariance, and neither flat nor at a bound.
/// Degrees of freedom, reduced chi-square, AIC and BIC count only the free
/// parameters.
///
/// # Errors
/// [`ModelError::WrongParamCount`] (a `fixed` of the wrong length),
/// [`ModelError::AllFixed`], and those of [`levenberg_marquardt`].
///
/// ```
/// use rheo_models::lsq::{LeastSquaresProblem, LmOptions, levenberg_marquardt_fixed};
/// // y = a + b x through (0, 1), (1, 3), (2, 5): with b fixed at 2, a = 1.
/// struct Line;
/// impl LeastSquaresProblem for Line {
///     fn n_params(&self) -> usize { 2 }
///     fn n_residuals(&self) -> usize { 3 }
///     fn residuals(&self, p: &[f64], r: &mut [f64]) {
///         for (i, y) in [1.0, 3.0, 5.0].iter().enumerate() {
///             r[i] = p[0] + p[1] * i as f64 - y;
///         }
///     }
/// }
/// let fit = levenberg_marquardt_fixed(&Line, &[0.0, 0.0], &[], &[None, Some(2.0)], &LmOptions::default()).unwrap();
/// assert!((fit.params[0] - 1.0).abs() < 1e-12 && fit.params[1] == 2.0 && fit.dof == 2);
/// ```
pub fn levenberg_marquardt_fixed<P: LeastSquaresProblem + ?Sized>(
    problem: &P,
    start: &[f64],
    bounds: &[Bound],
    fixed: &[Option<f64>],
    opts: &LmOptions,
) -> Result<FitResult> {
    let m = problem.n_params();
    if fixed.iter().all(Option::is_none) {
        return levenberg_marquardt(problem, start, bounds, opts);
    }
    if fixed.len() != m {
        return Err(ModelError::WrongParamCount {
            expected: m,
            found: fixed.len(),
        });
    }
    if start.len() != m {
        return Err(ModelError::WrongParamCount {
            expected: m,
            found: start.len(),
        });
    }
    let free: Vec<usize> = (0..m).filter(|&j| fixed[j].is_none()).collect();
    if free.is_empty() {
        return Err(ModelError::AllFixed { params: m });
    }
    let template: Vec<f64> = (0..m).map(|j| fixed[j].unwrap_or(start[j])).collect();
    let reduced = Reduced {
        inner: problem,
        free: free.clone(),
        template: template.clone(),
    };
    let q0: Vec<f64> = free.iter().map(|&j| start[j]).collect();
    let qb: Vec<Bound> = if bounds.is_empty() {
        Vec::new()
    } else {
        free.iter().map(|&j| bounds[j]).collect()
    };
    let r = levenberg_marquardt(&reduced, &q0, &qb, opts)?;
    let params = reduced.full(&r.params);
    let mut std_errors = vec![0.0; m];
    let mut covariance = vec![vec![0.0; m]; m];
    let mut flat = vec![false; m];
    let mut at_bound = vec![false; m];
    for (a, &ja) in free.iter().enumerate() {
        std_errors[ja] = r.std_errors[a];
        flat[ja] = r.flat.get(a).copied().unwrap_or(false);
        at_bound[ja] = r.at_bound[a];
        for (b, &jb) in free.iter().enumerate() {
            covariance[ja][jb] = r.covariance[a][b];
        }
    }
    Ok(FitResult {
        param_names: problem.param_names(),
        params,
        std_errors,
        covariance,
        flat,
        at_bound,
        ..r
    })
}
