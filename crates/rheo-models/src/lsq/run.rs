//! One Levenberg-Marquardt descent from one start, with its polish.

use super::eval::{Evaluator, check_jacobian};
use super::linalg::{StepSolver, column_norms, scaled_norm};
use super::stationarity::gradient_state;
use super::{LeastSquaresProblem, LmOptions};
use crate::error::{ModelError, Result};
use faer::Mat;

/// Why one descent stopped, before the stationarity test judges it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Stop {
    ZeroResidual,
    Gradient,
    CostChange,
    StepSize,
    /// No trial step reduced chi-square.
    NoReduction,
    MaxIterations,
}

/// The end point of one descent.
pub(super) struct Run {
    pub(super) p: Vec<f64>,
    pub(super) r: Vec<f64>,
    pub(super) chi2: f64,
    pub(super) jac: Mat<f64>,
    /// Largest norm of each Jacobian column seen (MINPACK's `D_j`; zero for
    /// a column that never moved the residuals).
    pub(super) col_max: Vec<f64>,
    pub(super) iterations: usize,
    pub(super) stop: Stop,
}

/// The damping scale `D_j`: the largest column norm so far, or 1 for a
/// column that has been zero throughout.
fn damping_scale(col_max: &[f64]) -> Vec<f64> {
    col_max
        .iter()
        .map(|&c| if c > 0.0 && c.is_finite() { c } else { 1.0 })
        .collect()
}

/// Descends from `p` (already inside the bounds).
pub(super) fn descend<P: LeastSquaresProblem + ?Sized>(
    ev: &mut Evaluator<'_, P>,
    mut p: Vec<f64>,
    opts: &LmOptions,
) -> Result<Run> {
    let bounds = ev.bounds.clone();
    let m = p.len();
    let n = ev.problem.n_residuals();
    let mut r = vec![0.0; n];
    let mut chi2 = ev.residuals(&p, &mut r);
    if let Some(index) = r.iter().position(|x| !x.is_finite()) {
        return Err(ModelError::NonFiniteStart { index, params: p });
    }
    let mut jac = Mat::<f64>::zeros(n, m);
    ev.jacobian(&p, &mut jac);
    check_jacobian(&jac, &p)?;
    let mut col_max = vec![0.0_f64; m];
    let mut diag;
    let mut lambda = opts.initial_damping;
    let mut nu = 2.0;
    let mut iterations = 1;
    let mut r_trial = vec![0.0; n];
    let mut p_trial = vec![0.0; m];
    let mut step = vec![0.0; m];
    let mut j_step = vec![0.0; n];

    let stop = 'outer: loop {
        // Marquardt scaling by the largest column norms so far.
        for (c_max, c) in col_max.iter_mut().zip(column_norms(&jac)) {
            if c.is_finite() {
                *c_max = c_max.max(c);
            }
        }
        diag = damping_scale(&col_max);
        if chi2 == 0.0 {
            break Stop::ZeroResidual;
        }
        let (free, grad_cos) = gradient_state(&jac, &r, chi2, &p, &bounds);
        if grad_cos <= opts.gtol || free.is_empty() {
            break Stop::Gradient;
        }
        let Some(solver) = StepSolver::new(&jac, &r, free, &diag) else {
            break Stop::NoReduction;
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
                break 'outer Stop::NoReduction;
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
                    break 'outer Stop::CostChange;
                }
                if step_scaled_norm <= opts.xtol * (p_scaled_norm + opts.xtol) {
                    break 'outer Stop::StepSize;
                }
                if iterations >= opts.max_iterations {
                    break 'outer Stop::MaxIterations;
                }
                break;
            }
            lambda *= nu;
            nu *= 2.0;
            if lambda > 1e30 * solver.s_max * solver.s_max.max(1.0) || !lambda.is_finite() {
                break 'outer Stop::NoReduction;
            }
        }
    };
    for (c_max, c) in col_max.iter_mut().zip(column_norms(&jac)) {
        if c.is_finite() {
            *c_max = c_max.max(c);
        }
    }

    let mut run = Run {
        p,
        r,
        chi2,
        jac,
        col_max,
        iterations,
        stop,
    };
    if stop != Stop::MaxIterations && stop != Stop::ZeroResidual {
        polish(ev, &mut run, &diag, opts.polish_steps);
    }
    Ok(run)
}

/// Near the minimum chi2 stops resolving progress (its relative changes
/// reach the rounding level) before the parameters are as good as the
/// gradient allows: take undamped Gauss-Newton steps as long as they keep
/// chi2 within its rounding and shrink the scaled gradient.
fn polish<P: LeastSquaresProblem + ?Sized>(
    ev: &mut Evaluator<'_, P>,
    run: &mut Run,
    diag: &[f64],
    steps: usize,
) {
    let bounds = ev.bounds.clone();
    let (n, m) = (run.jac.nrows(), run.jac.ncols());
    let mut jac_trial = Mat::<f64>::zeros(n, m);
    let mut p_trial = vec![0.0; m];
    let mut r_trial = vec![0.0; n];
    for _ in 0..steps {
        let (free, cos) = gradient_state(&run.jac, &run.r, run.chi2, &run.p, &bounds);
        if free.is_empty() || cos == 0.0 {
            break;
        }
        let Some(solver) = StepSolver::new(&run.jac, &run.r, free, diag) else {
            break;
        };
        solver.trial(solver.lambda_floor(), &run.p, &bounds, diag, &mut p_trial);
        if p_trial == run.p {
            break;
        }
        let chi2_trial = ev.residuals(&p_trial, &mut r_trial);
        // chi2 itself is only known to the rounding of the residuals, which
        // for data with large values and small residuals is far above eps:
        // allow a relative 1e-10 (a shift of about 1e-5 standard errors at
        // most), and judge by the gradient.
        if !(chi2_trial <= run.chi2 * (1.0 + 1e-10)) {
            break;
        }
        ev.jacobian(&p_trial, &mut jac_trial);
        if check_jacobian(&jac_trial, &p_trial).is_err() {
            break;
        }
        run.iterations += 1;
        let (_, cos_trial) = gradient_state(&jac_trial, &r_trial, chi2_trial, &p_trial, &bounds);
        if cos_trial >= cos {
            break;
        }
        std::mem::swap(&mut run.p, &mut p_trial);
        std::mem::swap(&mut run.r, &mut r_trial);
        std::mem::swap(&mut run.jac, &mut jac_trial);
        run.chi2 = chi2_trial;
    }
}
