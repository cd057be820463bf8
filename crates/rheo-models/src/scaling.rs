//! Scaling laws near jamming and the coordinates of the two collapse plots
//! (Irani, Chaudhuri, Heussinger, PRL 112, 188303 (2014)).
//!
//! - Repulsive yield stress above jamming: `sigma_y = A (phi - phi_J)^alpha`
//!   ([`JammingPowerLaw`], [`fit_jamming_power_law`]).
//! - Contacts above jamming: `z_0 - z_iso = zeta_0 (phi - phi_J)^(1/2)`,
//!   `z_iso = 4` for frictionless disks ([`ContactScaling`],
//!   [`fit_contact_scaling`]).
//! - Loss of connectivity with rate (weak attraction):
//!   `z(gammadot) = z_0 - gammadot tau_a` ([`ConnectivityLoss`],
//!   [`fit_connectivity_loss`]), with `tau_a = c_a / u` across curves
//!   ([`fit_connectivity_joint`]).
//! - Collapses: Eq. 2, `sigma_y / |dphi|^alpha` against
//!   `u^(1/2) dz^(3/2) / |dphi|^alpha` ([`yield_stress_collapse`]); and
//!   `z_0 - z` against `gammadot tau_a` ([`connectivity_collapse`]).
//!
//! Units: `phi` (packing fraction) and `z` (contacts per particle) are
//! dimensionless; `A` has the units of stress; `tau_a` is a time, `c_a` a
//! time times the unit of `u`.
//!
//! # Fitting `phi_J`
//! A power law `(phi - phi_J)^alpha` exists only for `phi > phi_J`, and a
//! point at `phi <= phi_J` would have no finite log-residual. So the fits
//! keep `phi_J` strictly below the smallest `phi` of the points that show
//! a yield stress (an upper bound `min phi - 1e-9 (max phi - min phi)`, intersected
//! with any user bound), and points whose response is `<= 0` (no yield
//! stress, no excess contacts: unjammed) are not fitted but raise the lower
//! bound of `phi_J` to the largest such `phi` below the jammed points. The
//! starting value comes from a grid over `phi_J` in that interval with the
//! remaining parameters from a linear fit in log space. If the optimum sits
//! on the upper bound, [`FitResult::at_bound`] says so.

use crate::curve::{CurveData, CurveModel, FitOptions, fit_curve, log_grid};
use crate::error::{ModelError, Result};
use crate::joint::LabelledCurve;
use crate::lsq::{Bound, FitResult, LeastSquaresProblem, levenberg_marquardt};
use faer::Mat;
use serde::{Deserialize, Serialize};

/// Isostatic contact number of frictionless disks.
pub const Z_ISO: f64 = 4.0;

/// `sigma_y = A (phi - phi_J)^alpha` for `phi > phi_J`, else 0.
///
/// Parameters: `A` (stress, `>= 0`), `phi_J` (dimensionless), `alpha`
/// (dimensionless, `>= 0`; near 1 for the repulsive yield stress).
///
/// ```
/// use rheo_models::curve::CurveModel;
/// use rheo_models::scaling::JammingPowerLaw;
/// let s = JammingPowerLaw.eval(&[0.5, 0.843, 1.0], 0.853);
/// assert!((s - 0.005).abs() < 1e-15);
/// assert_eq!(JammingPowerLaw.eval(&[0.5, 0.843, 1.0], 0.80), 0.0);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct JammingPowerLaw;

impl CurveModel for JammingPowerLaw {
    fn name(&self) -> &'static str {
        "jamming-power-law"
    }
    fn param_names(&self) -> &'static [&'static str] {
        &["A", "phi_J", "alpha"]
    }
    fn eval(&self, p: &[f64], phi: f64) -> f64 {
        let d = phi - p[1];
        if d > 0.0 { p[0] * d.powf(p[2]) } else { 0.0 }
    }
    fn gradient(&self, p: &[f64], phi: f64, g: &mut [f64]) {
        let d = phi - p[1];
        if d > 0.0 {
            let da = d.powf(p[2]);
            g[0] = da;
            g[1] = -p[0] * p[2] * da / d;
            g[2] = p[0] * da * d.ln();
        } else {
            g.iter_mut().for_each(|v| *v = 0.0);
        }
    }
    fn bounds(&self) -> Vec<Bound> {
        vec![
            Bound::NON_NEGATIVE,
            Bound::new(0.0, 1.0),
            Bound::NON_NEGATIVE,
        ]
    }
    fn requires_positive_x(&self) -> bool {
        false
    }
    fn initial_guess(&self, data: &CurveData) -> Vec<f64> {
        let (lo, hi) = phi_j_interval(data, Bound::new(0.0, 1.0));
        power_start(data, lo, hi, None)
    }
}

/// `z_0 - z_iso = zeta_0 (phi - phi_J)^(1/2)` for `phi > phi_J`, else 0;
/// the response `y` is the excess contact number `z_0 - z_iso`.
///
/// Parameters: `zeta_0` (dimensionless, `>= 0`), `phi_J`.
///
/// ```
/// use rheo_models::curve::CurveModel;
/// use rheo_models::scaling::ContactScaling;
/// assert!((ContactScaling.eval(&[3.0, 0.84], 0.88) - 0.6).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ContactScaling;

impl CurveModel for ContactScaling {
    fn name(&self) -> &'static str {
        "contact-scaling"
    }
    fn param_names(&self) -> &'static [&'static str] {
        &["zeta_0", "phi_J"]
    }
    fn eval(&self, p: &[f64], phi: f64) -> f64 {
        let d = phi - p[1];
        if d > 0.0 { p[0] * d.sqrt() } else { 0.0 }
    }
    fn gradient(&self, p: &[f64], phi: f64, g: &mut [f64]) {
        let d = phi - p[1];
        if d > 0.0 {
            g[0] = d.sqrt();
            g[1] = -0.5 * p[0] / d.sqrt();
        } else {
            g[0] = 0.0;
            g[1] = 0.0;
        }
    }
    fn bounds(&self) -> Vec<Bound> {
        vec![Bound::NON_NEGATIVE, Bound::new(0.0, 1.0)]
    }
    fn requires_positive_x(&self) -> bool {
        false
    }
    fn initial_guess(&self, data: &CurveData) -> Vec<f64> {
        let (lo, hi) = phi_j_interval(data, Bound::new(0.0, 1.0));
        let s = power_start(data, lo, hi, Some(0.5));
        vec![s[0], s[1]]
    }
}

/// `z = z_0 - gammadot tau_a`: the contact number falls linearly with the
/// rate in the weak-attraction regime.
///
/// Parameters: `z_0` (rate-to-zero contact number), `tau_a` (time).
///
/// ```
/// use rheo_models::curve::CurveModel;
/// use rheo_models::scaling::ConnectivityLoss;
/// assert!((ConnectivityLoss.eval(&[4.5, 100.0], 1e-3) - 4.4).abs() < 1e-14);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ConnectivityLoss;

impl CurveModel for ConnectivityLoss {
    fn name(&self) -> &'static str {
        "connectivity-loss"
    }
    fn param_names(&self) -> &'static [&'static str] {
        &["z_0", "tau_a"]
    }
    fn eval(&self, p: &[f64], g: f64) -> f64 {
        p[0] - g * p[1]
    }
    fn gradient(&self, _p: &[f64], g: f64, out: &mut [f64]) {
        out[0] = 1.0;
        out[1] = -g;
    }
    fn requires_positive_x(&self) -> bool {
        false
    }
    fn initial_guess(&self, data: &CurveData) -> Vec<f64> {
        linear_start(&data.x, &data.y)
    }
}

/// Ordinary least squares `y = a - b x`, returns `[a, b]`.
fn linear_start(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|v| (v - mx) * (v - mx)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    vec![my - slope * mx, -slope]
}

/// The admissible interval of `phi_J` (see the module docs), within `user`.
fn phi_j_interval(data: &CurveData, user: Bound) -> (f64, f64) {
    let pos: Vec<f64> = (0..data.len())
        .filter(|&i| data.y[i] > 0.0)
        .map(|i| data.x[i])
        .collect();
    let min_pos = pos.iter().copied().fold(f64::INFINITY, f64::min);
    let max_pos = pos.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let max_unjammed = (0..data.len())
        .filter(|&i| data.y[i] <= 0.0 && data.x[i] < min_pos)
        .map(|i| data.x[i])
        .fold(f64::NEG_INFINITY, f64::max);
    let margin = 1e-9 * (max_pos - min_pos).max(1e-3);
    let hi = user.upper.min(min_pos - margin);
    let lo = user.lower.max(max_unjammed);
    (lo, hi)
}

/// Starting values `[A, phi_J, alpha]` (or `[A, phi_J]` with a fixed
/// exponent) by a grid over `phi_J` in `[lo, hi]` and a linear fit of
/// `ln y = ln A + alpha ln(phi - phi_J)` on the points with `y > 0`.
fn power_start(data: &CurveData, lo: f64, hi: f64, fixed_alpha: Option<f64>) -> Vec<f64> {
    let pts: Vec<(f64, f64)> = (0..data.len())
        .filter(|&i| data.y[i] > 0.0)
        .map(|i| (data.x[i], data.y[i].ln()))
        .collect();
    let min_pos = pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let d_hi = if lo.is_finite() { min_pos - lo } else { 1.0 };
    let d_lo = (min_pos - hi).max(d_hi * 1e-6);
    let mut best = (f64::INFINITY, vec![1.0, hi, fixed_alpha.unwrap_or(1.0)]);
    for d in log_grid(d_lo, d_hi.max(d_lo), 120) {
        let phi_j = (min_pos - d).clamp(lo.max(-1e300), hi);
        let lx: Vec<f64> = pts.iter().map(|p| (p.0 - phi_j).ln()).collect();
        let ly: Vec<f64> = pts.iter().map(|p| p.1).collect();
        let (ln_a, alpha) = match fixed_alpha {
            Some(a) => {
                let n = lx.len() as f64;
                (
                    (ly.iter().zip(&lx).map(|(y, x)| y - a * x).sum::<f64>()) / n,
                    a,
                )
            }
            None => {
                let s = linear_start(&lx, &ly);
                (s[0], (-s[1]).max(0.0))
            }
        };
        let sse: f64 = lx
            .iter()
            .zip(&ly)
            .map(|(x, y)| (y - ln_a - alpha * x).powi(2))
            .sum();
        if sse.is_finite() && sse < best.0 {
            best = (sse, vec![ln_a.exp(), phi_j, alpha]);
        }
    }
    best.1
}

/// Splits `(phi, y, err)` into the jammed points (`y > 0`), which are
/// fitted, and the bound they and the unjammed ones put on `phi_J`.
fn jammed_subset(
    phi: &[f64],
    y: &[f64],
    err: Option<&[f64]>,
    user: Bound,
) -> Result<(CurveData, f64, f64)> {
    let all = CurveData::new(phi.to_vec(), y.to_vec(), err.map(<[f64]>::to_vec))?;
    let keep: Vec<usize> = (0..all.len()).filter(|&i| all.y[i] > 0.0).collect();
    let (lo, hi) = phi_j_interval(&all, user);
    let data = CurveData {
        x: keep.iter().map(|&i| all.x[i]).collect(),
        y: keep.iter().map(|&i| all.y[i]).collect(),
        err: all
            .err
            .as_ref()
            .map(|e| keep.iter().map(|&i| e[i]).collect()),
    };
    if data.is_empty() {
        return Err(ModelError::Empty);
    }
    if lo > hi {
        return Err(ModelError::InvalidInterval {
            lower: lo,
            upper: hi,
        });
    }
    Ok((data, lo, hi))
}

/// Fits `sigma_y = A (phi - phi_J)^alpha` with `A`, `phi_J`, `alpha` free
/// (`phi_J` bounded as in the module docs).
///
/// `opts.residuals` is usually [`crate::curve::ResidualKind::Log`] (yield stresses span
/// decades). `opts.bounds`, if given, are the user bounds of
/// `[A, phi_J, alpha]` (the `phi_J` one is intersected with the data bound).
///
/// # Errors
/// Bad data ([`CurveData::new`]), no point with `sigma_y > 0`
/// ([`ModelError::Empty`]), contradictory bounds
/// ([`ModelError::InvalidInterval`]), fit errors.
///
/// ```
/// use rheo_models::curve::{FitOptions, ResidualKind};
/// use rheo_models::scaling::fit_jamming_power_law;
/// let phi: Vec<f64> = (0..12).map(|i| 0.80 + 0.01 * i as f64).collect();
/// // Unjammed points carry sigma_y = 0 and bound phi_J from below.
/// let sy: Vec<f64> = phi.iter().map(|&p| if p > 0.843 { 0.4 * (p - 0.843) } else { 0.0 }).collect();
/// let fit = fit_jamming_power_law(&phi, &sy, None, &FitOptions::with_residuals(ResidualKind::Log)).unwrap();
/// assert!((fit.params[1] - 0.843).abs() < 1e-9 && (fit.params[2] - 1.0).abs() < 1e-8);
/// ```
pub fn fit_jamming_power_law(
    phi: &[f64],
    sigma_y: &[f64],
    err: Option<&[f64]>,
    opts: &FitOptions,
) -> Result<FitResult> {
    let mut bounds = opts
        .bounds
        .clone()
        .unwrap_or_else(|| JammingPowerLaw.bounds());
    if bounds.len() != 3 {
        return Err(ModelError::WrongParamCount {
            expected: 3,
            found: bounds.len(),
        });
    }
    let (data, lo, hi) = jammed_subset(phi, sigma_y, err, bounds[1])?;
    bounds[1] = Bound::new(lo, hi);
    let start = opts
        .start
        .clone()
        .unwrap_or_else(|| power_start(&data, lo, hi, None));
    let o = FitOptions {
        start: Some(start),
        bounds: Some(bounds),
        ..opts.clone()
    };
    fit_curve(&JammingPowerLaw, &data, &o)
}

/// Fits `z_0 - z_iso = zeta_0 (phi - phi_J)^(1/2)` to contact numbers `z0`
/// (the excess over [`Z_ISO`] is formed here); `phi_J` bounded as in the
/// module docs. `opts.bounds`, if given, are those of `[zeta_0, phi_J]`.
///
/// # Errors
/// As [`fit_jamming_power_law`].
///
/// ```
/// use rheo_models::curve::FitOptions;
/// use rheo_models::scaling::{Z_ISO, fit_contact_scaling};
/// let phi = [0.85, 0.86, 0.88, 0.90, 0.95];
/// let z0: Vec<f64> = phi.iter().map(|p| Z_ISO + 3.5 * (p - 0.842_f64).sqrt()).collect();
/// let fit = fit_contact_scaling(&phi, &z0, None, &FitOptions::default()).unwrap();
/// assert!((fit.params[0] - 3.5).abs() < 1e-9 && (fit.params[1] - 0.842).abs() < 1e-10);
/// ```
pub fn fit_contact_scaling(
    phi: &[f64],
    z0: &[f64],
    err: Option<&[f64]>,
    opts: &FitOptions,
) -> Result<FitResult> {
    let excess: Vec<f64> = z0.iter().map(|z| z - Z_ISO).collect();
    let mut bounds = opts
        .bounds
        .clone()
        .unwrap_or_else(|| ContactScaling.bounds());
    if bounds.len() != 2 {
        return Err(ModelError::WrongParamCount {
            expected: 2,
            found: bounds.len(),
        });
    }
    let (data, lo, hi) = jammed_subset(phi, &excess, err, bounds[1])?;
    bounds[1] = Bound::new(lo, hi);
    let start = opts.start.clone().unwrap_or_else(|| {
        let s = power_start(&data, lo, hi, Some(0.5));
        vec![s[0], s[1]]
    });
    let o = FitOptions {
        start: Some(start),
        bounds: Some(bounds),
        ..opts.clone()
    };
    fit_curve(&ContactScaling, &data, &o)
}

/// Fits `z = z_0 - gammadot tau_a` to one curve (select the weak-attraction,
/// linear range of rates first).
///
/// # Errors
/// Bad data, too few points, fit errors.
///
/// ```
/// use rheo_models::curve::FitOptions;
/// use rheo_models::scaling::fit_connectivity_loss;
/// let g = [1e-5, 2e-5, 5e-5, 1e-4];
/// let z: Vec<f64> = g.iter().map(|g| 4.3 - 2000.0 * g).collect();
/// let fit = fit_connectivity_loss(&g, &z, None, &FitOptions::default()).unwrap();
/// assert!((fit.params[1] - 2000.0).abs() < 1e-6);
/// ```
pub fn fit_connectivity_loss(
    gammadot: &[f64],
    z: &[f64],
    err: Option<&[f64]>,
    opts: &FitOptions,
) -> Result<FitResult> {
    let data = CurveData::new(gammadot.to_vec(), z.to_vec(), err.map(<[f64]>::to_vec))?;
    fit_curve(&ConnectivityLoss, &data, opts)
}

struct ConnectivityJoint<'a> {
    curves: &'a [LabelledCurve],
    n: usize,
}

impl LeastSquaresProblem for ConnectivityJoint<'_> {
    fn n_params(&self) -> usize {
        1 + self.curves.len()
    }
    fn n_residuals(&self) -> usize {
        self.n
    }
    fn residuals(&self, p: &[f64], out: &mut [f64]) {
        let mut r = 0;
        for (k, c) in self.curves.iter().enumerate() {
            for i in 0..c.data.len() {
                let f = p[1 + k] - c.data.x[i] * p[0] / c.u;
                out[r] = (c.data.y[i] - f) / c.data.err_or_one(i);
                r += 1;
            }
        }
    }
    fn jacobian(&self, _p: &[f64], jac: &mut Mat<f64>) -> bool {
        let mut r = 0;
        for (k, c) in self.curves.iter().enumerate() {
            for i in 0..c.data.len() {
                let s = c.data.err_or_one(i);
                for j in 0..self.n_params() {
                    jac[(r, j)] = 0.0;
                }
                jac[(r, 0)] = c.data.x[i] / (c.u * s);
                jac[(r, 1 + k)] = -1.0 / s;
                r += 1;
            }
        }
        true
    }
    fn has_errors(&self) -> bool {
        self.curves.iter().all(|c| c.data.err.is_some())
    }
    fn param_names(&self) -> Vec<String> {
        let mut v = vec!["c_a".to_string()];
        v.extend((0..self.curves.len()).map(|k| format!("z_0[{k}]")));
        v
    }
}

/// Joint fit of `z = z_0,k - gammadot c_a / u_k` over curves `k` (each its
/// own `z_0,k`, a shared `c_a`; residuals absolute, weighted by the errors
/// if given; `opts.residuals` is not used, since `z` does not span decades).
/// Parameters: `c_a`, then `z_0[k]`.
///
/// # Errors
/// No curves, `u <= 0`, too few points, fit errors.
pub fn fit_connectivity_joint(curves: &[LabelledCurve], opts: &FitOptions) -> Result<FitResult> {
    if curves.is_empty() {
        return Err(ModelError::Empty);
    }
    for c in curves {
        if !(c.u > 0.0 && c.u.is_finite()) {
            return Err(ModelError::InvalidParameter {
                name: "u",
                value: c.u,
            });
        }
    }
    let n = curves.iter().map(|c| c.data.len()).sum();
    let problem = ConnectivityJoint { curves, n };
    let start = opts.start.clone().unwrap_or_else(|| {
        let mut ca = Vec::new();
        let mut z0 = Vec::new();
        for c in curves {
            let s = linear_start(&c.data.x, &c.data.y);
            z0.push(s[0]);
            ca.push(s[1] * c.u);
        }
        let mut v = vec![ca.iter().sum::<f64>() / ca.len() as f64];
        v.extend(z0);
        v
    });
    let bounds = opts.bounds.clone().unwrap_or_default();
    levenberg_marquardt(&problem, &start, &bounds, &opts.lm)
}

/// A state point of the yield-stress collapse: one flow curve `(phi, u)`
/// reduced to its yield stress and rate-to-zero contact number.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct YieldPoint {
    /// Packing fraction.
    pub phi: f64,
    /// Attraction range.
    pub u: f64,
    /// Yield stress.
    pub sigma_y: f64,
    /// Contact number in the limit of zero rate.
    pub z0: f64,
}

/// A state point of the connectivity collapse: one rate of one curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RatePoint {
    /// Packing fraction.
    pub phi: f64,
    /// Attraction range.
    pub u: f64,
    /// Shear rate.
    pub gammadot: f64,
    /// Contact number at this rate.
    pub z: f64,
    /// Contact number of the curve in the limit of zero rate.
    pub z0: f64,
}

/// One point of a collapse plot; `index` is its position in the input.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CollapsePoint {
    /// Index of the state point it comes from.
    pub index: usize,
    /// Abscissa.
    pub x: f64,
    /// Ordinate.
    pub y: f64,
}

/// Eq. 2 of the PRL: `x = u^(1/2) dz^(3/2) / |dphi|^alpha`,
/// `y = sigma_y / |dphi|^alpha`, with `dphi = phi - phi_J` and
/// `dz = z0 - z_iso`. The data fall on two branches: `y ~ x` (attraction
/// dominated) and `y = const` (repulsion dominated, `A` above jamming).
///
/// Points with `dphi = 0`, `dz < 0`, `u < 0` or a non-finite coordinate are
/// left out (check `index` to see which were kept).
///
/// ```
/// use rheo_models::scaling::{YieldPoint, Z_ISO, yield_stress_collapse};
/// let p = [YieldPoint { phi: 0.80, u: 1e-4, sigma_y: 2e-4, z0: Z_ISO + 0.25 }];
/// let c = yield_stress_collapse(&p, 0.84, 1.0, Z_ISO);
/// assert!((c[0].x - 1e-2 * 0.125 / 0.04).abs() < 1e-15);
/// assert!((c[0].y - 2e-4 / 0.04).abs() < 1e-15);
/// ```
#[must_use]
pub fn yield_stress_collapse(
    points: &[YieldPoint],
    phi_j: f64,
    alpha: f64,
    z_iso: f64,
) -> Vec<CollapsePoint> {
    points
        .iter()
        .enumerate()
        .filter_map(|(index, p)| {
            let dphi = (p.phi - phi_j).abs();
            let dz = p.z0 - z_iso;
            if dphi == 0.0 || dz < 0.0 || p.u < 0.0 {
                return None;
            }
            let s = dphi.powf(alpha);
            let x = p.u.sqrt() * dz.powf(1.5) / s;
            let y = p.sigma_y / s;
            (x.is_finite() && y.is_finite()).then_some(CollapsePoint { index, x, y })
        })
        .collect()
}

/// The connectivity collapse: `x = gammadot tau_a` with `tau_a = c_a / u`,
/// `y = z0 - z`. Points with `u <= 0` or non-finite coordinates are left out.
///
/// ```
/// use rheo_models::scaling::{RatePoint, connectivity_collapse};
/// let p = [RatePoint { phi: 0.82, u: 1e-3, gammadot: 1e-5, z: 4.2, z0: 4.3 }];
/// let c = connectivity_collapse(&p, 2.0);
/// assert!((c[0].x - 0.02).abs() < 1e-15 && (c[0].y - 0.1).abs() < 1e-14);
/// ```
#[must_use]
pub fn connectivity_collapse(points: &[RatePoint], c_a: f64) -> Vec<CollapsePoint> {
    points
        .iter()
        .enumerate()
        .filter_map(|(index, p)| {
            if p.u <= 0.0 {
                return None;
            }
            let x = p.gammadot * c_a / p.u;
            let y = p.z0 - p.z;
            (x.is_finite() && y.is_finite()).then_some(CollapsePoint { index, x, y })
        })
        .collect()
}
