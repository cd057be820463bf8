//! Plateaus, saddles and budgets: the solver leaves a plateau where an
//! exponential term underflows on all the data (restarts), and reports
//! `Stalled`, not converged, where it cannot (an exact plateau that no
//! restart leaves, a saddle with the restarts off) or `MaxIterations` when
//! the budget is too small.

use crate::common;

use common::Normal;
use faer::Mat;
use rheo_models::lsq::{LeastSquaresProblem, LmOptions, Termination, levenberg_marquardt};

/// `y = sum_k a_k exp(-b_k x)` with parameters `[a_1, b_1, a_2, b_2, ...]`
/// and its analytic Jacobian.
struct Exponentials {
    x: Vec<f64>,
    y: Vec<f64>,
    terms: usize,
}

impl Exponentials {
    fn exact(truth: &[f64], x: Vec<f64>) -> Self {
        let y = x.iter().map(|&x| model(truth, x)).collect();
        Exponentials {
            x,
            y,
            terms: truth.len() / 2,
        }
    }
}

fn model(p: &[f64], x: f64) -> f64 {
    p.chunks(2).map(|t| t[0] * (-t[1] * x).exp()).sum()
}

fn grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}

impl LeastSquaresProblem for Exponentials {
    fn n_params(&self) -> usize {
        2 * self.terms
    }
    fn n_residuals(&self) -> usize {
        self.x.len()
    }
    fn residuals(&self, p: &[f64], out: &mut [f64]) {
        for (i, (&x, &y)) in self.x.iter().zip(&self.y).enumerate() {
            out[i] = model(p, x) - y;
        }
    }
    fn jacobian(&self, p: &[f64], jac: &mut Mat<f64>) -> bool {
        for (i, &x) in self.x.iter().enumerate() {
            for k in 0..self.terms {
                let e = (-p[2 * k + 1] * x).exp();
                jac[(i, 2 * k)] = e;
                jac[(i, 2 * k + 1)] = -p[2 * k] * x * e;
            }
        }
        true
    }
}

fn assert_close(found: &[f64], truth: &[f64], rel: f64) {
    for (f, t) in found.iter().zip(truth) {
        assert!((f - t).abs() <= rel * t.abs(), "{found:?} vs {truth:?}");
    }
}

#[test]
fn rate_far_too_large_is_left_by_restarts() {
    // exp(-1000 x) is exactly zero for x >= 1: both columns vanish.
    let truth = [3.0, 0.5];
    let p = Exponentials::exact(&truth, grid(1.0, 10.0, 20));
    let fit = levenberg_marquardt(&p, &[1.0, 1000.0], &[], &LmOptions::default()).unwrap();
    println!(
        "{:?} after {} restarts, {} iterations",
        fit.termination, fit.restarts, fit.iterations
    );
    assert!(fit.converged, "{:?}", fit.termination);
    assert!(fit.restarts >= 1);
    assert!(!fit.flat.contains(&true));
    assert_close(&fit.params, &truth, 1e-10);
}

#[test]
fn rate_far_too_large_without_restarts_is_stalled() {
    let p = Exponentials::exact(&[3.0, 0.5], grid(1.0, 10.0, 20));
    let opts = LmOptions {
        restarts: 0,
        ..LmOptions::default()
    };
    let fit = levenberg_marquardt(&p, &[1.0, 1000.0], &[], &opts).unwrap();
    assert!(!fit.converged);
    assert_eq!(fit.termination, Termination::Stalled);
    assert!(fit.stalled());
    assert_eq!(fit.flat, vec![true, true]);
    assert_eq!(fit.flat_params(), vec!["p0", "p1"]);
    // Nothing moved.
    assert_eq!(fit.params, vec![1.0, 1000.0]);
}

#[test]
fn dead_second_exponential_is_revived() {
    // The second term starts at a rate whose exponential underflows on all
    // the data (exp(-2000 * 0.5) = 0): a first descent fits the first term
    // alone and stops with the second one flat.
    let truth = [5.0, 0.2, 3.0, 2.0];
    let p = Exponentials::exact(&truth, grid(0.5, 10.0, 40));
    let start = [4.0, 0.3, 1.0, 2000.0];
    let no_restarts = LmOptions {
        restarts: 0,
        ..LmOptions::default()
    };
    let stuck = levenberg_marquardt(&p, &start, &[], &no_restarts).unwrap();
    assert_eq!(stuck.termination, Termination::Stalled);
    assert_eq!(stuck.flat, vec![false, false, true, true]);
    let fit = levenberg_marquardt(&p, &start, &[], &LmOptions::default()).unwrap();
    println!(
        "{:?} after {} restarts, {} iterations",
        fit.termination, fit.restarts, fit.iterations
    );
    assert!(fit.converged, "{:?} {:?}", fit.termination, fit.params);
    assert!(fit.restarts >= 1);
    assert_close(&fit.params, &truth, 1e-8);
}

#[test]
fn dead_second_exponential_with_seeded_noise() {
    // The same with 1 % noise: the fit lands within its standard errors.
    let truth = [5.0, 0.2, 3.0, 2.0];
    let mut p = Exponentials::exact(&truth, grid(0.5, 10.0, 60));
    let mut normal = Normal::new(16);
    for y in &mut p.y {
        *y += 0.01 * normal.sample();
    }
    let fit =
        levenberg_marquardt(&p, &[4.0, 0.3, 1.0, 2000.0], &[], &LmOptions::default()).unwrap();
    assert!(fit.converged, "{:?} {:?}", fit.termination, fit.params);
    for j in 0..4 {
        let z = (fit.params[j] - truth[j]) / fit.std_errors[j];
        assert!(
            z.abs() < 4.0,
            "{j}: {:?} +- {:?}",
            fit.params,
            fit.std_errors
        );
    }
}

/// `y = a exp(-1 / b^2)`: for `|b| < 0.03` the exponential underflows, and
/// no move by decades of a tiny `b` revives it.
struct Sealed {
    x: Vec<f64>,
}

impl LeastSquaresProblem for Sealed {
    fn n_params(&self) -> usize {
        2
    }
    fn n_residuals(&self) -> usize {
        self.x.len()
    }
    fn residuals(&self, p: &[f64], out: &mut [f64]) {
        for (o, &x) in out.iter_mut().zip(&self.x) {
            *o = p[0] * x * (-1.0 / (p[1] * p[1])).exp() - 2.0 * x * (-4.0_f64).exp();
        }
    }
}

#[test]
fn exact_plateau_is_stalled_not_converged() {
    let p = Sealed {
        x: grid(1.0, 2.0, 10),
    };
    let fit = levenberg_marquardt(&p, &[1.0, 1e-200], &[], &LmOptions::default()).unwrap();
    assert!(!fit.converged);
    assert_eq!(fit.termination, Termination::Stalled);
    assert_eq!(fit.restarts, LmOptions::default().restarts);
    assert_eq!(fit.flat, vec![true, true]);
    assert!(fit.chi2 > 0.0);
}

/// `r_i = p0 p1 x_i - 2 x_i`: at `(0, 0)` the gradient is zero, but the
/// point is a saddle of `chi2` (the minimum is the valley `p0 p1 = 2`).
struct Saddle;

impl LeastSquaresProblem for Saddle {
    fn n_params(&self) -> usize {
        2
    }
    fn n_residuals(&self) -> usize {
        5
    }
    fn residuals(&self, p: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            let x = 1.0 + i as f64;
            *o = (p[0] * p[1] - 2.0) * x;
        }
    }
    fn jacobian(&self, p: &[f64], jac: &mut Mat<f64>) -> bool {
        for i in 0..5 {
            let x = 1.0 + i as f64;
            jac[(i, 0)] = p[1] * x;
            jac[(i, 1)] = p[0] * x;
        }
        true
    }
}

#[test]
fn saddle_is_stalled_without_restarts_and_left_with_them() {
    let opts = LmOptions {
        restarts: 0,
        ..LmOptions::default()
    };
    let fit = levenberg_marquardt(&Saddle, &[0.0, 0.0], &[], &opts).unwrap();
    assert_eq!(fit.termination, Termination::Stalled);
    assert!(!fit.converged);
    let fit = levenberg_marquardt(&Saddle, &[0.0, 0.0], &[], &LmOptions::default()).unwrap();
    assert!(fit.converged, "{:?}", fit.termination);
    assert!((fit.params[0] * fit.params[1] - 2.0).abs() < 1e-12);
}

#[test]
fn small_budget_is_not_converged() {
    let p = Exponentials::exact(&[3.0, 0.5], grid(1.0, 10.0, 20));
    let opts = LmOptions {
        max_iterations: 2,
        accept_unconverged: true,
        ..LmOptions::default()
    };
    let fit = levenberg_marquardt(&p, &[1.0, 0.05], &[], &opts).unwrap();
    assert!(!fit.converged);
    assert_eq!(fit.termination, Termination::MaxIterations);
    assert!(fit.scaled_gradient > LmOptions::default().stationary_gtol);
}

#[test]
fn converged_fits_pass_the_stationarity_test() {
    let truth = [3.0, 0.5];
    let p = Exponentials::exact(&truth, grid(1.0, 10.0, 20));
    let fit = levenberg_marquardt(&p, &[1.0, 0.05], &[], &LmOptions::default()).unwrap();
    assert!(fit.converged && fit.termination.is_converged());
    assert_eq!(fit.restarts, 0);
    assert!(fit.scaled_gradient <= LmOptions::default().stationary_gtol || fit.chi2 < 1e-28);
}
