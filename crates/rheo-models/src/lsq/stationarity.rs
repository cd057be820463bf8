//! The stationarity test that decides whether a stop is a convergence.
//!
//! A point is accepted as a minimum when
//! - the residual is zero to rounding: `chi2 == 0`, or
//!   `|r| <= ROUNDING eps S` with `S = max_j |p_j| |J_j|`, the size of the
//!   model values that a parameter carries (for an amplitude `a` of
//!   `a g(x)`, `|a J_a| = |a g|`); or
//! - no free parameter is flat (see below) and, for every free parameter,
//!   `|J_j . r| / |J_j| <= max(stationary_gtol |r|, ROUNDING eps S)`: the
//!   scaled gradient (the cosine between `r` and column `j`) is below
//!   [`LmOptions::stationary_gtol`](super::LmOptions::stationary_gtol), or
//!   the gradient is no larger than what the rounding of residuals of size
//!   `eps S` can produce (NIST Lanczos1, whose residuals are `1e-13` of the
//!   data, ends with cosines of `1e-4` that are rounding).
//!
//! A parameter is flat when its Jacobian column vanishes: exactly zero, or
//! at most `eps` times the largest norm the column had during the fit. Its
//! zero gradient proves nothing (an exponential term that underflows on all
//! the data has a zero gradient at any amplitude and rate), so a flat free
//! parameter with a nonzero residual fails the test.

use super::{Bound, linalg::column_norms};
use faer::Mat;

/// Multiple of `eps S` taken as the rounding of the residual norm.
const ROUNDING: f64 = 64.0;

/// The free parameters (not held on a bound by an outward gradient) and the
/// scaled gradient: the largest `|J_j . r| / (|J_j| |r|)` over them.
pub(super) fn gradient_state(
    jac: &Mat<f64>,
    r: &[f64],
    chi2: f64,
    p: &[f64],
    bounds: &[Bound],
) -> (Vec<usize>, f64) {
    let g = gradient(jac, r);
    let free = free_params(&g, p, bounds);
    let norms = column_norms(jac);
    let cos = free
        .iter()
        .map(|&j| cosine(g[j], norms[j], chi2.sqrt()))
        .fold(0.0, f64::max);
    (free, cos)
}

fn gradient(jac: &Mat<f64>, r: &[f64]) -> Vec<f64> {
    (0..jac.ncols())
        .map(|j| (0..jac.nrows()).map(|i| jac[(i, j)] * r[i]).sum())
        .collect()
}

fn free_params(g: &[f64], p: &[f64], bounds: &[Bound]) -> Vec<usize> {
    (0..g.len())
        .filter(|&j| {
            let b = bounds[j];
            !((p[j] <= b.lower && g[j] > 0.0) || (p[j] >= b.upper && g[j] < 0.0))
        })
        .collect()
}

fn cosine(g: f64, norm: f64, r_norm: f64) -> f64 {
    if norm == 0.0 || r_norm == 0.0 {
        0.0
    } else {
        (g / (norm * r_norm)).abs()
    }
}

/// The outcome of the stationarity test at one point.
#[derive(Clone, Debug)]
pub(super) struct Stationarity {
    /// The scaled gradient over the free parameters.
    pub(super) scaled_gradient: f64,
    /// Free parameters whose Jacobian column vanished.
    pub(super) flat: Vec<bool>,
    /// Whether the point passes the test.
    pub(super) stationary: bool,
}

/// Runs the test at `p` (residuals `r`, `chi2 = |r|^2`, Jacobian `jac`);
/// `col_max[j]` is the largest norm column `j` had so far.
pub(super) fn assess(
    jac: &Mat<f64>,
    r: &[f64],
    chi2: f64,
    p: &[f64],
    bounds: &[Bound],
    col_max: &[f64],
    stationary_gtol: f64,
) -> Stationarity {
    let m = jac.ncols();
    let r_norm = chi2.sqrt();
    let g = gradient(jac, r);
    let free = free_params(&g, p, bounds);
    let norms = column_norms(jac);
    let scale = (0..m).map(|j| p[j].abs() * norms[j]).fold(0.0, f64::max);
    let rounding = ROUNDING * f64::EPSILON * scale;
    let mut flat = vec![false; m];
    let mut scaled_gradient = 0.0_f64;
    let mut gradient_ok = true;
    for &j in &free {
        if norms[j] == 0.0 || norms[j] <= f64::EPSILON * col_max[j] {
            flat[j] = true;
            continue;
        }
        scaled_gradient = scaled_gradient.max(cosine(g[j], norms[j], r_norm));
        if (g[j] / norms[j]).abs() > (stationary_gtol * r_norm).max(rounding) {
            gradient_ok = false;
        }
    }
    let zero_residual = chi2 == 0.0 || r_norm <= rounding;
    let stationary = zero_residual || (gradient_ok && !flat.contains(&true));
    Stationarity {
        scaled_gradient,
        flat,
        stationary,
    }
}
