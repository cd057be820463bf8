//! Flow-curve analysis: the yield stress from the lowest rates, the
//! non-monotonic (decreasing) branch from data with errors and from a fitted
//! model, and the minimum of a fitted curve.
//!
//! A range of rates where `d sigma / d gammadot < 0` is a mechanically
//! unstable constitutive branch: in large systems the flow bands, and under
//! an imposed stress in that range the material either runs away to the
//! high-rate branch or arrests (see [`crate::ode`]).

use crate::curve::{CurveData, CurveModel, log_grid};
use crate::error::{ModelError, Result};
use serde::{Deserialize, Serialize};

/// Yield stress estimated from the lowest rates of a flow curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct YieldStressEstimate {
    /// The estimate.
    pub sigma_y: f64,
    /// Its standard error (NaN from a single point without error).
    pub err: f64,
    /// Points used.
    pub n_points: usize,
    /// The largest rate among them.
    pub max_rate: f64,
}

/// Estimates the yield stress as the mean stress of the `n_lowest` points
/// of lowest rate (inverse-variance weighted when errors are given).
///
/// The error is the larger of the propagated error `1/sqrt(sum 1/s_i^2)` and
/// the standard error of the scatter of those points (so a residual slope of
/// the curve over them shows up in the error). The estimate assumes the
/// curve has reached its plateau at those rates; fit a model for an
/// extrapolation to zero rate.
///
/// # Errors
/// [`ModelError::InvalidParameter`] for `n_lowest == 0`.
///
/// ```
/// use rheo_models::curve::CurveData;
/// use rheo_models::flow::yield_stress_estimate;
/// let d = CurveData::new(vec![1e-3, 1e-5, 1e-6, 1e-4], vec![5.0, 2.1, 1.9, 3.0], None).unwrap();
/// let e = yield_stress_estimate(&d, 2).unwrap();
/// assert!((e.sigma_y - 2.0).abs() < 1e-12 && (e.err - 0.1).abs() < 1e-12);
/// assert_eq!(e.max_rate, 1e-5);
/// ```
pub fn yield_stress_estimate(data: &CurveData, n_lowest: usize) -> Result<YieldStressEstimate> {
    if n_lowest == 0 {
        return Err(ModelError::InvalidParameter {
            name: "n_lowest",
            value: 0.0,
        });
    }
    let s = data.sorted();
    let n = n_lowest.min(s.len());
    let y = &s.y[..n];
    let (mean, prop_err) = match &s.err {
        Some(e) => {
            let w: Vec<f64> = e[..n].iter().map(|v| 1.0 / (v * v)).collect();
            let sw: f64 = w.iter().sum();
            (
                y.iter().zip(&w).map(|(a, b)| a * b).sum::<f64>() / sw,
                1.0 / sw.sqrt(),
            )
        }
        None => (y.iter().sum::<f64>() / n as f64, f64::NAN),
    };
    let scatter = if n > 1 {
        let var = y.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1) as f64;
        (var / n as f64).sqrt()
    } else {
        f64::NAN
    };
    let err = match (prop_err.is_nan(), scatter.is_nan()) {
        (true, _) => scatter,
        (false, true) => prop_err,
        (false, false) => prop_err.max(scatter),
    };
    Ok(YieldStressEstimate {
        sigma_y: mean,
        err,
        n_points: n,
        max_rate: s.x[n - 1],
    })
}

/// A rate interval where the stress decreases with the rate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DecreasingBranch {
    /// Rate at the start (a local maximum of the stress, or the lowest rate).
    pub rate_start: f64,
    /// Rate at the end (a local minimum of the stress, or the highest rate).
    pub rate_end: f64,
    /// Stress at the start.
    pub sigma_start: f64,
    /// Stress at the end.
    pub sigma_end: f64,
    /// The drop in units of its combined standard error
    /// `(sigma_start - sigma_end) / sqrt(s_start^2 + s_end^2)`
    /// (infinite without errors, and for a model).
    pub significance: f64,
}

/// Finds the decreasing branches of a measured flow curve: intervals
/// `[a, b]` of rate over which the stress drops by more than `n_sigma`
/// combined standard errors, `sigma_a - sigma_b > n_sigma sqrt(s_a^2 + s_b^2)`.
///
/// The points are sorted by rate and scanned with hysteresis: a drop is
/// recorded only once it is significant, and it ends only at a significant
/// rise (so noise within the errors neither starts nor splits a branch).
/// Without errors every strict decrease counts.
///
/// ```
/// use rheo_models::curve::CurveData;
/// use rheo_models::flow::decreasing_branches;
/// let g = vec![1e-6, 1e-5, 1e-4, 1e-3, 1e-2];
/// let s = vec![1.0, 0.7, 0.4, 0.6, 2.0];
/// let d = CurveData::new(g, s, Some(vec![0.05; 5])).unwrap();
/// let b = decreasing_branches(&d, 2.0);
/// assert_eq!(b.len(), 1);
/// assert_eq!((b[0].rate_start, b[0].rate_end), (1e-6, 1e-4));
/// ```
#[must_use]
pub fn decreasing_branches(data: &CurveData, n_sigma: f64) -> Vec<DecreasingBranch> {
    let s = data.sorted();
    let err = |i: usize| s.err.as_ref().map_or(0.0, |e| e[i]);
    let gap = |a: usize, b: usize| n_sigma * (err(a).powi(2) + err(b).powi(2)).sqrt();
    let mut out = Vec::new();
    let branch = |p: usize, t: usize| {
        let comb = (err(p).powi(2) + err(t).powi(2)).sqrt();
        DecreasingBranch {
            rate_start: s.x[p],
            rate_end: s.x[t],
            sigma_start: s.y[p],
            sigma_end: s.y[t],
            significance: if comb > 0.0 {
                (s.y[p] - s.y[t]) / comb
            } else {
                f64::INFINITY
            },
        }
    };
    let mut peak = 0;
    let mut trough: Option<usize> = None;
    for j in 1..s.len() {
        match trough {
            None => {
                if s.y[j] >= s.y[peak] {
                    peak = j;
                } else if s.y[peak] - s.y[j] > gap(peak, j) {
                    trough = Some(j);
                }
            }
            Some(t) => {
                if s.y[j] <= s.y[t] {
                    trough = Some(j);
                } else if s.y[j] - s.y[t] > gap(t, j) {
                    out.push(branch(peak, t));
                    trough = None;
                    peak = j;
                }
            }
        }
    }
    if let Some(t) = trough {
        out.push(branch(peak, t));
    }
    out
}

fn check_interval(lo: f64, hi: f64) -> Result<()> {
    if lo > 0.0 && hi > lo && hi.is_finite() {
        Ok(())
    } else {
        Err(ModelError::InvalidInterval {
            lower: lo,
            upper: hi,
        })
    }
}

/// Golden-section search for the minimum of `f(exp(t))` on `[a, b]` (log rate).
fn golden_min(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (f(c.exp()), f(d.exp()));
    for _ in 0..200 {
        if (b - a).abs() <= 1e-13 * (1.0 + a.abs()) {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c.exp());
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d.exp());
        }
    }
    (0.5 * (a + b)).exp()
}

/// Refines a grid extremum at index `i` (minimum, or maximum with `sign = -1`).
fn refine(f: &dyn Fn(f64) -> f64, grid: &[f64], i: usize, sign: f64) -> f64 {
    if i == 0 || i + 1 == grid.len() {
        return grid[i];
    }
    let g = |x: f64| sign * f(x);
    golden_min(&g, grid[i - 1].ln(), grid[i + 1].ln())
}

/// The decreasing branches of a fitted model on `[rate_min, rate_max]`,
/// found on a log grid of `n_grid` points and refined by golden-section
/// search at the local maximum and minimum. A branch that starts at
/// `rate_min` (as the fluidity model's, which decreases from zero rate)
/// has `rate_start == rate_min`. Decreases below `1e-12` relative per grid
/// step are ignored as rounding.
///
/// # Errors
/// [`ModelError::InvalidInterval`] unless `0 < rate_min < rate_max`;
/// [`ModelError::InvalidParameter`] for `n_grid < 3`.
///
/// ```
/// use rheo_models::flow::decreasing_branches_of_model;
/// use rheo_models::models::Fluidity;
/// let p = [1e-3, 1e4, 10.0];
/// let b = decreasing_branches_of_model(&Fluidity, &p, 1e-9, 1.0, 2000).unwrap();
/// assert_eq!(b.len(), 1);
/// assert!(b[0].rate_end > 1e-4 && b[0].rate_end < 1e-2);
/// ```
pub fn decreasing_branches_of_model<M: CurveModel + ?Sized>(
    model: &M,
    params: &[f64],
    rate_min: f64,
    rate_max: f64,
    n_grid: usize,
) -> Result<Vec<DecreasingBranch>> {
    check_interval(rate_min, rate_max)?;
    if n_grid < 3 {
        return Err(ModelError::InvalidParameter {
            name: "n_grid",
            value: n_grid as f64,
        });
    }
    let grid = log_grid(rate_min, rate_max, n_grid);
    let f = |g: f64| model.eval(params, g);
    let v: Vec<f64> = grid.iter().map(|&g| f(g)).collect();
    let dec: Vec<bool> = (0..n_grid - 1)
        .map(|i| v[i] - v[i + 1] > 1e-12 * v[i].abs().max(v[i + 1].abs()))
        .collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < dec.len() {
        if !dec[i] {
            i += 1;
            continue;
        }
        let start = i;
        while i < dec.len() && dec[i] {
            i += 1;
        }
        let end = i; // grid index of the local minimum
        let gs = refine(&f, &grid, start, -1.0);
        let ge = refine(&f, &grid, end, 1.0);
        out.push(DecreasingBranch {
            rate_start: gs,
            rate_end: ge,
            sigma_start: f(gs),
            sigma_end: f(ge),
            significance: f64::INFINITY,
        });
    }
    Ok(out)
}

/// The lowest point of a fitted curve on a rate interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurveMinimum {
    /// Rate of the minimum.
    pub rate: f64,
    /// Stress there.
    pub sigma: f64,
    /// Whether it is an interior minimum (false: at an end of the interval).
    pub interior: bool,
}

/// The global minimum of `model` on `[rate_min, rate_max]`: log grid of
/// `n_grid` points, then golden-section refinement around the best one.
///
/// # Errors
/// As [`decreasing_branches_of_model`].
///
/// ```
/// use rheo_models::flow::curve_minimum;
/// use rheo_models::models::Fluidity;
/// let m = curve_minimum(&Fluidity, &[1e-3, 1e4, 10.0], 1e-8, 1.0, 500).unwrap();
/// assert!(m.interior && m.sigma < 1e-3);
/// ```
pub fn curve_minimum<M: CurveModel + ?Sized>(
    model: &M,
    params: &[f64],
    rate_min: f64,
    rate_max: f64,
    n_grid: usize,
) -> Result<CurveMinimum> {
    check_interval(rate_min, rate_max)?;
    if n_grid < 3 {
        return Err(ModelError::InvalidParameter {
            name: "n_grid",
            value: n_grid as f64,
        });
    }
    let grid = log_grid(rate_min, rate_max, n_grid);
    let f = |g: f64| model.eval(params, g);
    let i = (0..n_grid)
        .min_by(|&a, &b| f(grid[a]).total_cmp(&f(grid[b])))
        .expect("grid");
    let rate = refine(&f, &grid, i, 1.0);
    Ok(CurveMinimum {
        rate,
        sigma: f(rate),
        interior: i != 0 && i + 1 != n_grid,
    })
}

/// `(gammadot, sigma)` of `model` on a log grid of `n` rates.
///
/// # Errors
/// [`ModelError::InvalidInterval`] unless `0 < rate_min < rate_max`.
///
/// ```
/// use rheo_models::flow::model_curve;
/// use rheo_models::models::Bagnold;
/// let c = model_curve(&Bagnold, &[2.0], 1e-2, 1.0, 3).unwrap();
/// assert!((c[1].0 - 0.1).abs() < 1e-15 && (c[1].1 - 0.02).abs() < 1e-15);
/// ```
pub fn model_curve<M: CurveModel + ?Sized>(
    model: &M,
    params: &[f64],
    rate_min: f64,
    rate_max: f64,
    n: usize,
) -> Result<Vec<(f64, f64)>> {
    check_interval(rate_min, rate_max)?;
    Ok(log_grid(rate_min, rate_max, n.max(2))
        .into_iter()
        .map(|g| (g, model.eval(params, g)))
        .collect())
}

/// What `rheodisk fit` reports about a fitted flow curve besides the fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurveAnalysis {
    /// [`yield_stress_estimate`] from the 3 lowest rates.
    pub yield_stress_lowest_rates: Option<YieldStressEstimate>,
    /// [`decreasing_branches`] beyond 2 combined errors (data with errors).
    pub decreasing_in_data: Vec<DecreasingBranch>,
    /// [`decreasing_branches_of_model`] over the range of the data.
    pub decreasing_in_model: Vec<DecreasingBranch>,
    /// [`curve_minimum`] of the model, if it lies inside the range.
    pub model_minimum: Option<CurveMinimum>,
}

impl CurveAnalysis {
    /// Analyses `data` and the model with `params` over the range of `data`
    /// (2000 grid points for the model).
    #[must_use]
    pub fn new<M: CurveModel + ?Sized>(model: &M, params: &[f64], data: &CurveData) -> Self {
        let lo = data.x.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = data.x.iter().copied().fold(0.0, f64::max);
        let ok_range = hi > lo && lo > 0.0;
        CurveAnalysis {
            yield_stress_lowest_rates: yield_stress_estimate(data, 3).ok(),
            decreasing_in_data: if data.err.is_some() {
                decreasing_branches(data, 2.0)
            } else {
                Vec::new()
            },
            decreasing_in_model: if ok_range {
                decreasing_branches_of_model(model, params, lo, hi, 2000).unwrap_or_default()
            } else {
                Vec::new()
            },
            model_minimum: if ok_range {
                curve_minimum(model, params, lo, hi, 2000)
                    .ok()
                    .filter(|m| m.interior)
            } else {
                None
            },
        }
    }

    /// One line of text per finding.
    #[must_use]
    pub fn lines(&self) -> Vec<String> {
        let mut v = Vec::new();
        if let Some(y) = self.yield_stress_lowest_rates {
            v.push(format!(
                "yield stress from the {} lowest rates (up to {:.3e}): {:.6e} +- {:.3e}",
                y.n_points, y.max_rate, y.sigma_y, y.err
            ));
        }
        for b in &self.decreasing_in_data {
            v.push(format!(
                "data decrease beyond errors: rates {:.3e} .. {:.3e}, stress {:.4e} -> {:.4e} ({:.1} sigma)",
                b.rate_start, b.rate_end, b.sigma_start, b.sigma_end, b.significance
            ));
        }
        for b in &self.decreasing_in_model {
            v.push(format!(
                "model decreasing branch: rates {:.3e} .. {:.3e}, stress {:.4e} -> {:.4e}",
                b.rate_start, b.rate_end, b.sigma_start, b.sigma_end
            ));
        }
        if let Some(m) = self.model_minimum {
            v.push(format!(
                "model minimum: sigma = {:.6e} at gammadot = {:.4e}",
                m.sigma, m.rate
            ));
        }
        v
    }
}
