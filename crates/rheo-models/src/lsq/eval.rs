//! Residual and Jacobian evaluation: the counting wrapper around a problem
//! and the finite-difference Jacobian.

use super::{Bound, FD_STEP, LeastSquaresProblem, linalg::sum_sq};
use crate::error::{ModelError, Result};
use faer::Mat;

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

pub(super) struct Evaluator<'a, P: LeastSquaresProblem + ?Sized> {
    pub(super) problem: &'a P,
    pub(super) bounds: Vec<Bound>,
    pub(super) evaluations: usize,
}

impl<P: LeastSquaresProblem + ?Sized> Evaluator<'_, P> {
    pub(super) fn residuals(&mut self, p: &[f64], out: &mut [f64]) -> f64 {
        self.evaluations += 1;
        self.problem.residuals(p, out);
        sum_sq(out)
    }

    pub(super) fn jacobian(&mut self, p: &[f64], jac: &mut Mat<f64>) {
        if !self.problem.jacobian(p, jac) {
            self.evaluations += finite_difference_jacobian(self.problem, p, &self.bounds, jac);
        }
    }
}

pub(super) fn check_jacobian(jac: &Mat<f64>, p: &[f64]) -> Result<()> {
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
