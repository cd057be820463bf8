//! The connectivity collapse `z_0 - z = gammadot tau_a`, `tau_a = c_a / u`,
//! fitted only where the law applies.
//!
//! The law (Irani, Chaudhuri, Heussinger, PRL 112, 188303 (2014), Fig. 4b)
//! is the leading, linear loss of contacts with the rate in the regime of
//! weak attraction. Strong attraction makes a network that breaks up
//! differently, and at larger `gammadot tau_a` the loss saturates (`z`
//! cannot fall below the repulsive contact number). A fit to every point
//! mixes those regimes and `c_a` then depends on which curves a data set
//! happens to hold. So [`fit_connectivity_collapse`] first selects points
//! by a fixed rule ([`ConnectivityRule`]):
//!
//! 1. weak attraction: curves with `0 < u <= u_max` ([`U_WEAK`]);
//! 2. the linear part: per curve, by increasing rate, the rates up to (not
//!    including) the first whose mean `z_0 - z` exceeds
//!    `linear_fraction * z_0` ([`LINEAR_FRACTION`], a quarter): small
//!    against `z_0`, so that the levelling off of `z` (it cannot fall below
//!    zero) is not reached yet, and large enough that a curve with
//!    `tau_a = 0.5 / u` on the rates of `paper-validate`'s grid W keeps 3 to
//!    5 rates (the test `tests/connectivity.rs` has such curves);
//! 3. curves left with fewer than `min_rates` distinct rates are dropped
//!    (one rate fixes the curve's `z_0,k` and nothing of `c_a`).
//!
//! The selected points are fitted with [`crate::scaling::fit_connectivity_joint`]
//! (`z = z_0,k - gammadot c_a / u_k`, absolute residuals weighted by the
//! errors of `z`, each curve its own `z_0,k`), and the result states its
//! range of validity: the `u` and `gammadot tau_a` ranges of the points
//! used.
//!
//! `z_0` in the rows is the rate-to-zero contact number of the curve (e.g.
//! at its lowest rate); it decides the selection only, the fit has its own
//! `z_0,k`.
//!
//! # The crossing rate: `tau_a` over decades
//!
//! Measured curves leave the linear law early: `z_0 - z` grows faster than
//! linearly over the first decade of the drop, and past a minimum `z` rises
//! again, as repulsive collisions add contacts. A straight line through that
//! has a reduced chi-square of thousands and a `c_a` set by the points'
//! curvature. [`fit_connectivity_crossings`] instead reads, on each weak
//! curve, the rate `gammadot_D` at which `z_0 - z` first reaches a fixed
//! drop `D` ([`CROSSING_DROP`]), with `z_0` the measured contact number at
//! the curve's lowest rate, interpolated between the two rates that
//! bracket it by the power law through them (`ln(z_0 - z)` linear in
//! `ln gammadot`: exact for the linear law and any power-law onset; when the
//! lower bracket has no drop, the linear onset through the upper one). The law's own normalisation,
//! `z_0 - z = gammadot tau_a`, puts that point at `gammadot_D tau_a = D`, so
//! `tau_a = D / gammadot_D`. This is a collapse by shifts along the rate axis:
//! the curves collapse over decades when `tau_a u` is the same constant
//! `c_a` for every `u`, whatever the master curve's shape. The fit gives
//! `c_a` (a weighted mean of `ln(tau_a u)`) and, with three or more curves,
//! the exponent `b` of `tau_a = C u^-b`, which the law says is 1.
//!
//! The lowest rate is not zero rate: where `z` at the lowest rate has
//! already dropped by `delta` below the true `z_0`, the crossing is read
//! late and `ln tau_a` is biased by about `-delta / D`. The bias is largest
//! for the weakest attraction (the slowest network), so it lowers `b`; the
//! drop sensitivity that `rheodisk figures` writes (`drop_sensitivity` in
//! `fits.json`: `c_a` and `b` at `D` = 0.1, 0.25, 0.5) shows it.

use crate::curve::{CurveData, FitOptions};
use crate::error::{ModelError, Result};
use crate::joint::LabelledCurve;
use crate::lsq::{FitResult, LmOptions};
use crate::report::FitReport;
use crate::scaling::fit_connectivity_joint;
use serde::{Deserialize, Serialize};

/// Largest attraction range counted as weak (units of `u`): the weak
/// attractions of `paper-validate`'s grid W are `u = 2e-5 ... 2e-4`; its
/// strong ones are `2e-3` and `2e-2`.
pub const U_WEAK: f64 = 2e-4;

/// Largest `(z_0 - z) / z_0` counted as the linear part.
pub const LINEAR_FRACTION: f64 = 0.25;

/// The drop `D` of `z_0 - z` (contacts per disk) at which the crossing rate
/// is read: about 80 times the standard error of a seed-averaged `z` at
/// `N = 1000` (3e-3), so the crossing is well above the noise, and reached
/// before the minimum of `z` by every weak curve of `paper-validate`, whose
/// largest drops are 0.66 to 1.3.
pub const CROSSING_DROP: f64 = 0.25;

/// One rate of one curve (seeds averaged, or one row per seed).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConnectivityRow {
    /// Packing fraction.
    pub phi: f64,
    /// Attraction range.
    pub u: f64,
    /// Shear rate.
    pub gammadot: f64,
    /// Contact number.
    pub z: f64,
    /// Its standard error (the fit is weighted if every selected row has
    /// one that is positive and finite).
    pub z_err: f64,
    /// Rate-to-zero contact number of the curve.
    pub z0: f64,
}

/// The selection rule (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConnectivityRule {
    /// Largest `u` (default [`U_WEAK`]).
    pub u_max: f64,
    /// Largest `(z_0 - z) / z_0` (default [`LINEAR_FRACTION`]).
    pub linear_fraction: f64,
    /// Fewest distinct rates a curve needs (default 2).
    pub min_rates: usize,
}

impl Default for ConnectivityRule {
    fn default() -> Self {
        ConnectivityRule {
            u_max: U_WEAK,
            linear_fraction: LINEAR_FRACTION,
            min_rates: 2,
        }
    }
}

/// A curve and what the rule did with it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurveSelection {
    /// Packing fraction.
    pub phi: f64,
    /// Attraction range.
    pub u: f64,
    /// Indices (into the rows) of the points used; empty if dropped.
    pub used: Vec<usize>,
    /// Why the curve or its higher rates were left out, if they were.
    pub note: Option<String>,
}

/// Applies `rule` to `rows`: one entry per curve `(phi, u)`, in order of
/// first appearance.
#[must_use]
pub fn select_connectivity(
    rows: &[ConnectivityRow],
    rule: &ConnectivityRule,
) -> Vec<CurveSelection> {
    let mut keys: Vec<(f64, f64)> = Vec::new();
    for r in rows {
        if !keys.iter().any(|k| k.0 == r.phi && k.1 == r.u) {
            keys.push((r.phi, r.u));
        }
    }
    keys.into_iter()
        .map(|(phi, u)| {
            let mut idx: Vec<usize> = (0..rows.len())
                .filter(|&i| rows[i].phi == phi && rows[i].u == u)
                .collect();
            idx.sort_by(|&a, &b| rows[a].gammadot.total_cmp(&rows[b].gammadot));
            let mut sel = CurveSelection {
                phi,
                u,
                used: Vec::new(),
                note: None,
            };
            if !(u > 0.0 && u <= rule.u_max) {
                sel.note = Some(format!(
                    "u = {u} is not weak attraction (0 < u <= {})",
                    rule.u_max
                ));
                return sel;
            }
            let mut i = 0;
            while i < idx.len() {
                let g = rows[idx[i]].gammadot;
                let j = idx[i..]
                    .iter()
                    .position(|&k| rows[k].gammadot != g)
                    .map_or(idx.len(), |p| i + p);
                let group = &idx[i..j];
                let loss = group
                    .iter()
                    .map(|&k| (rows[k].z0 - rows[k].z) / rows[k].z0)
                    .sum::<f64>()
                    / group.len() as f64;
                if !(loss <= rule.linear_fraction) {
                    sel.note = Some(format!(
                        "rates from {g:e} up left out: (z_0 - z) / z_0 = {loss:.3} > {}",
                        rule.linear_fraction
                    ));
                    break;
                }
                sel.used.extend_from_slice(group);
                i = j;
            }
            let mut rates: Vec<f64> = sel.used.iter().map(|&k| rows[k].gammadot).collect();
            rates.dedup();
            if rates.len() < rule.min_rates {
                sel.note = Some(format!(
                    "{} rate(s) in the linear part, at least {} needed",
                    rates.len(),
                    rule.min_rates
                ));
                sel.used.clear();
            }
            sel
        })
        .collect()
}

/// A fitted curve of the collapse.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CollapseCurve {
    /// Packing fraction.
    pub phi: f64,
    /// Attraction range.
    pub u: f64,
    /// Fitted `z_0,k`.
    pub z0: f64,
    /// Its standard error.
    pub z0_err: f64,
    /// `tau_a = c_a / u`.
    pub tau_a: f64,
    /// Rates used `[lowest, highest]`.
    pub rate_range: [f64; 2],
}

/// The result of [`fit_connectivity_collapse`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConnectivityFit {
    /// `c_a` of `tau_a = c_a / u`.
    pub c_a: f64,
    /// Its standard error (`None` at a bound or undetermined).
    pub c_a_err: Option<f64>,
    /// Its error scaled by `sqrt(chi2_r)` when the fit is flagged.
    pub c_a_err_scaled: Option<f64>,
    /// Range of validity: `[min u, max u]` of the curves used.
    pub u_range: [f64; 2],
    /// Range of validity: `[min, max]` of `gammadot tau_a` over the points used.
    pub x_range: [f64; 2],
    /// The rule applied.
    pub rule: ConnectivityRule,
    /// What the rule did with every curve.
    pub selection: Vec<CurveSelection>,
    /// The fitted curves.
    pub curves: Vec<CollapseCurve>,
    /// Parameters, flags, AIC/BIC.
    pub report: FitReport,
    /// The solver's result (`c_a`, then `z_0[k]` of the fitted curves).
    pub fit: FitResult,
}

/// Selects by `rule` (module docs) and fits `z = z_0,k - gammadot c_a / u_k`
/// to the selected rows.
///
/// # Errors
/// [`ModelError::Empty`] when no curve passes the rule, bad values
/// ([`CurveData::new`]), and fit errors.
pub fn fit_connectivity_collapse(
    rows: &[ConnectivityRow],
    rule: &ConnectivityRule,
    lm: &LmOptions,
) -> Result<ConnectivityFit> {
    let selection = select_connectivity(rows, rule);
    let used: Vec<&CurveSelection> = selection.iter().filter(|s| !s.used.is_empty()).collect();
    if used.is_empty() {
        return Err(ModelError::Empty);
    }
    let weighted = used
        .iter()
        .flat_map(|s| &s.used)
        .all(|&i| rows[i].z_err > 0.0 && rows[i].z_err.is_finite());
    let labelled = used
        .iter()
        .map(|s| {
            let data = CurveData::new(
                s.used.iter().map(|&i| rows[i].gammadot).collect(),
                s.used.iter().map(|&i| rows[i].z).collect(),
                weighted.then(|| s.used.iter().map(|&i| rows[i].z_err).collect()),
            )?;
            Ok(LabelledCurve { u: s.u, data })
        })
        .collect::<Result<Vec<_>>>()?;
    let opts = FitOptions {
        lm: lm.clone(),
        ..FitOptions::default()
    };
    let fit = fit_connectivity_joint(&labelled, &opts)?;
    let report = FitReport::new(&fit, &[], &[]);
    let c_a = fit.params[0];
    let p = &report.params[0];
    let curves: Vec<CollapseCurve> = used
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let rates: Vec<f64> = s.used.iter().map(|&i| rows[i].gammadot).collect();
            CollapseCurve {
                phi: s.phi,
                u: s.u,
                z0: fit.params[1 + k],
                z0_err: fit.std_errors[1 + k],
                tau_a: c_a / s.u,
                rate_range: [min(&rates), max(&rates)],
            }
        })
        .collect();
    let us: Vec<f64> = curves.iter().map(|c| c.u).collect();
    let xs: Vec<f64> = used
        .iter()
        .flat_map(|s| s.used.iter().map(move |&i| rows[i].gammadot * c_a / s.u))
        .collect();
    Ok(ConnectivityFit {
        c_a,
        c_a_err: p.stderr,
        c_a_err_scaled: p.stderr_scaled,
        u_range: [min(&us), max(&us)],
        x_range: [min(&xs), max(&xs)],
        rule: *rule,
        selection,
        curves,
        report,
        fit,
    })
}

fn min(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// The rule of [`fit_connectivity_crossings`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CrossingRule {
    /// Largest `u` (default [`U_WEAK`]).
    pub u_max: f64,
    /// The drop `D` (default [`CROSSING_DROP`]).
    pub drop: f64,
}

impl Default for CrossingRule {
    fn default() -> Self {
        CrossingRule {
            u_max: U_WEAK,
            drop: CROSSING_DROP,
        }
    }
}

/// The crossing of one curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Crossing {
    /// Packing fraction.
    pub phi: f64,
    /// Attraction range.
    pub u: f64,
    /// `z_0`: `z` at the curve's lowest rate.
    pub z0: f64,
    /// The rate where `z_0 - z` reaches the drop.
    pub gammadot: f64,
    /// The two measured rates that bracket it.
    pub bracket: [f64; 2],
    /// `tau_a = D / gammadot`.
    pub tau_a: f64,
    /// Standard error of `ln tau_a` (from the errors of `z` at the two
    /// bracketing rates and of `z_0`; the interpolation between the rates
    /// is taken as exact).
    pub ln_tau_a_err: f64,
}

/// The result of [`fit_connectivity_crossings`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CrossingFit {
    /// `c_a = exp(mean ln(tau_a u))`, weighted by `1 / err(ln tau_a)^2`.
    pub c_a: f64,
    /// Its standard error (propagated: `c_a err(ln c_a)`).
    pub c_a_err: f64,
    /// Its error scaled by `sqrt(chi2_r)` when `chi2_r > CHI2_R_FLAG`.
    pub c_a_err_scaled: Option<f64>,
    /// Reduced chi-square of the constant `ln(tau_a u)` (`None` for one
    /// curve).
    pub reduced_chi2: Option<f64>,
    /// `b` of `tau_a = C u^-b` (three or more curves), with its standard
    /// error and the fit's reduced chi-square.
    pub exponent: Option<[f64; 3]>,
    /// The rule applied.
    pub rule: CrossingRule,
    /// `[min u, max u]` of the curves used.
    pub u_range: [f64; 2],
    /// The curves used.
    pub crossings: Vec<Crossing>,
    /// Curves left out, each with the reason.
    pub left_out: Vec<CurveSelection>,
}

/// Mean `z` and its error at each distinct rate of one curve, by increasing
/// rate (seed rows at one rate are averaged, their errors combined).
fn rate_means(rows: &[&ConnectivityRow]) -> Vec<(f64, f64, f64)> {
    let mut rs: Vec<&ConnectivityRow> = rows.to_vec();
    rs.sort_by(|a, b| a.gammadot.total_cmp(&b.gammadot));
    let mut out: Vec<(f64, f64, f64)> = Vec::new();
    let mut i = 0;
    while i < rs.len() {
        let g = rs[i].gammadot;
        let j = rs[i..]
            .iter()
            .position(|r| r.gammadot != g)
            .map_or(rs.len(), |p| i + p);
        let k = (j - i) as f64;
        let z = rs[i..j].iter().map(|r| r.z).sum::<f64>() / k;
        let e = rs[i..j]
            .iter()
            .map(|r| r.z_err * r.z_err)
            .sum::<f64>()
            .sqrt()
            / k;
        out.push((g, z, e));
        i = j;
    }
    out
}

/// The crossing of one curve's rate means, or why there is none.
fn crossing(
    phi: f64,
    u: f64,
    means: &[(f64, f64, f64)],
    drop: f64,
) -> std::result::Result<Crossing, String> {
    let Some(&(_, z0, z0_err)) = means.first() else {
        return Err("no rates".into());
    };
    let i = means
        .iter()
        .position(|&(_, z, _)| z0 - z >= drop)
        .ok_or_else(|| {
            format!(
                "z_0 - z stays below D = {drop} up to the highest rate {:e}",
                means[means.len() - 1].0
            )
        })?;
    let (g0, z_a, e_a) = means[i - 1];
    let (g1, z_b, e_b) = means[i];
    let (d0, d1) = (z0 - z_a, z0 - z_b);
    // The lowest rate has d0 = 0 exactly; a noisy curve may have d0 <= 0.
    let var0 = if i == 1 {
        0.0
    } else {
        e_a * e_a + z0_err * z0_err
    };
    let var1 = e_b * e_b + z0_err * z0_err;
    let (ln_g, ln_err) = if d0 > 0.0 {
        // A power law through the two bracketing points (exact for the
        // linear law and for any power-law onset).
        let (p, q) = (d0.ln(), d1.ln());
        let t = (drop.ln() - p) / (q - p);
        let span = g1.ln() - g0.ln();
        let err = span / (q - p)
            * ((1.0 - t).powi(2) * var0 / (d0 * d0) + t * t * var1 / (d1 * d1)).sqrt();
        (g0.ln() + t * span, err)
    } else {
        // Below the first rate with a drop, the law's linear onset.
        (g1.ln() + (drop / d1).ln(), var1.sqrt() / d1)
    };
    Ok(Crossing {
        phi,
        u,
        z0,
        gammadot: ln_g.exp(),
        bracket: [g0, g1],
        tau_a: drop / ln_g.exp(),
        ln_tau_a_err: ln_err,
    })
}

/// Reads the crossing rate of every weak curve (module docs) and fits
/// `tau_a = c_a / u` to them.
///
/// `z0` of the rows is not used: `z_0` is each curve's `z` at its lowest
/// rate.
///
/// # Errors
/// [`ModelError::Empty`] when no curve crosses; [`ModelError::InvalidParameter`]
/// for a drop that is not finite and positive.
pub fn fit_connectivity_crossings(
    rows: &[ConnectivityRow],
    rule: &CrossingRule,
) -> Result<CrossingFit> {
    if !(rule.drop.is_finite() && rule.drop > 0.0) {
        return Err(ModelError::InvalidParameter {
            name: "drop",
            value: rule.drop,
        });
    }
    let mut keys: Vec<(f64, f64)> = Vec::new();
    for r in rows {
        if !keys.iter().any(|k| k.0 == r.phi && k.1 == r.u) {
            keys.push((r.phi, r.u));
        }
    }
    let mut crossings = Vec::new();
    let mut left_out = Vec::new();
    for (phi, u) in keys {
        let leave = |note: String| CurveSelection {
            phi,
            u,
            used: Vec::new(),
            note: Some(note),
        };
        if !(u > 0.0 && u <= rule.u_max) {
            left_out.push(leave(format!(
                "u = {u} is not weak attraction (0 < u <= {})",
                rule.u_max
            )));
            continue;
        }
        let curve: Vec<&ConnectivityRow> = rows
            .iter()
            .filter(|r| r.phi == phi && r.u == u && r.z.is_finite())
            .collect();
        match crossing(phi, u, &rate_means(&curve), rule.drop) {
            Ok(c) if c.ln_tau_a_err > 0.0 && c.ln_tau_a_err.is_finite() => crossings.push(c),
            Ok(_) => left_out.push(leave("no error on z at the bracketing rates".into())),
            Err(why) => left_out.push(leave(why)),
        }
    }
    if crossings.is_empty() {
        return Err(ModelError::Empty);
    }
    let w: Vec<f64> = crossings
        .iter()
        .map(|c| 1.0 / (c.ln_tau_a_err * c.ln_tau_a_err))
        .collect();
    let ln_c: Vec<f64> = crossings.iter().map(|c| (c.tau_a * c.u).ln()).collect();
    let sw: f64 = w.iter().sum();
    let mean = ln_c.iter().zip(&w).map(|(l, w)| l * w).sum::<f64>() / sw;
    let ln_err = 1.0 / sw.sqrt();
    let k = crossings.len();
    let reduced_chi2 = (k > 1).then(|| {
        ln_c.iter()
            .zip(&w)
            .map(|(l, w)| (l - mean).powi(2) * w)
            .sum::<f64>()
            / (k - 1) as f64
    });
    let c_a = mean.exp();
    let c_a_err = c_a * ln_err;
    let c_a_err_scaled = reduced_chi2
        .filter(|&c| c > crate::CHI2_R_FLAG)
        .map(|c| c_a_err * c.sqrt());
    // ln tau_a = ln C - b ln u, weighted straight line.
    let exponent = (k >= 3).then(|| {
        let x: Vec<f64> = crossings.iter().map(|c| c.u.ln()).collect();
        let y: Vec<f64> = crossings.iter().map(|c| c.tau_a.ln()).collect();
        let xm = x.iter().zip(&w).map(|(x, w)| x * w).sum::<f64>() / sw;
        let ym = y.iter().zip(&w).map(|(y, w)| y * w).sum::<f64>() / sw;
        let sxx: f64 = x.iter().zip(&w).map(|(x, w)| w * (x - xm).powi(2)).sum();
        let sxy: f64 = x
            .iter()
            .zip(&y)
            .zip(&w)
            .map(|((x, y), w)| w * (x - xm) * (y - ym))
            .sum();
        let slope = sxy / sxx;
        let chi2: f64 = x
            .iter()
            .zip(&y)
            .zip(&w)
            .map(|((x, y), w)| w * (y - ym - slope * (x - xm)).powi(2))
            .sum();
        [-slope, 1.0 / sxx.sqrt(), chi2 / (k - 2) as f64]
    });
    let us: Vec<f64> = crossings.iter().map(|c| c.u).collect();
    Ok(CrossingFit {
        c_a,
        c_a_err,
        c_a_err_scaled,
        reduced_chi2,
        exponent,
        rule: *rule,
        u_range: [min(&us), max(&us)],
        crossings,
        left_out,
    })
}

#[cfg(test)]
mod crossing_tests {
    use super::*;

    fn row(u: f64, gammadot: f64, z: f64) -> ConnectivityRow {
        ConnectivityRow {
            phi: 0.82,
            u,
            gammadot,
            z,
            z_err: 1e-3,
            z0: f64::NAN,
        }
    }

    /// A master curve `z_0 - z = f(gammadot c / u)` that is not linear
    /// (a sigmoid in `ln gammadot` with a minimum-free tail): the shift
    /// factor comes out as `tau_a u = c D / f^-1(D)` for every `u`, and
    /// `b = 1`.
    #[test]
    fn crossings_recover_the_shift_factor_of_a_nonlinear_master_curve() {
        let c = 0.4;
        // f(x) = x^2 / (1 + x^2) (rises as x^2, saturates at 1).
        let f = |x: f64| x * x / (1.0 + x * x);
        let rates: Vec<f64> = (0..40).map(|k| 1e-7 * 10f64.powf(k as f64 / 8.0)).collect();
        let mut rows = Vec::new();
        for u in [2e-5, 5e-5, 1e-4, 2e-4, 2e-3] {
            for &g in &rates {
                rows.push(row(u, g, 4.0 - f(g * c / u)));
            }
        }
        let fit = fit_connectivity_crossings(&rows, &CrossingRule::default()).unwrap();
        assert_eq!(fit.crossings.len(), 4, "u = 2e-3 is not weak");
        assert_eq!(fit.left_out.len(), 1);
        // f(x) = D at x = sqrt(D / (1 - D)).
        let d = CROSSING_DROP;
        let expect = c * d / (d / (1.0 - d)).sqrt();
        // A power law between rates an eighth of a decade apart, on a
        // curve that bends there: a few parts in a thousand.
        assert!(
            (fit.c_a / expect - 1.0).abs() < 5e-3,
            "{} vs {expect}",
            fit.c_a
        );
        let [b, _, _] = fit.exponent.unwrap();
        assert!((b - 1.0).abs() < 1e-3, "b = {b}");
        // The lowest rates show z_0 = 4 to within f there.
        assert!(fit.crossings.iter().all(|k| (k.z0 - 4.0).abs() < 1e-4));
    }

    /// `tau_a ~ u^-1/2` is not the law: `b` says so.
    #[test]
    fn a_shift_factor_with_the_wrong_power_of_u_gives_its_exponent() {
        let f = |x: f64| x / (1.0 + x);
        let rates: Vec<f64> = (0..56).map(|k| 1e-8 * 10f64.powf(k as f64 / 8.0)).collect();
        let mut rows = Vec::new();
        for u in [1e-5, 3e-5, 1e-4, 2e-4] {
            for &g in &rates {
                rows.push(row(u, g, 4.0 - f(g / u.sqrt())));
            }
        }
        let fit = fit_connectivity_crossings(&rows, &CrossingRule::default()).unwrap();
        let [b, err, _] = fit.exponent.unwrap();
        assert!((b - 0.5).abs() < 5e-3, "b = {b} +- {err}");
        assert!(fit.reduced_chi2.unwrap() > crate::CHI2_R_FLAG);
        assert!(fit.c_a_err_scaled.is_some());
    }

    #[test]
    fn a_curve_that_never_drops_enough_is_left_out_with_the_reason() {
        let rows: Vec<ConnectivityRow> = [1e-5, 1e-4, 1e-3]
            .iter()
            .map(|&g| row(1e-4, g, 4.0 - 0.1 * g / 1e-3))
            .collect();
        assert!(matches!(
            fit_connectivity_crossings(&rows, &CrossingRule::default()),
            Err(ModelError::Empty)
        ));
        let mut more = rows.clone();
        more.extend(
            [1e-5, 1e-4, 1e-3]
                .iter()
                .map(|&g| row(5e-5, g, 4.0 - g / 1e-4)),
        );
        let fit = fit_connectivity_crossings(&more, &CrossingRule::default()).unwrap();
        assert_eq!(fit.crossings.len(), 1);
        let note = fit.left_out[0].note.as_deref().unwrap();
        assert!(note.contains("stays below D = 0.25"), "{note}");
        // One curve: the crossing between 1e-5 and 1e-4 (drops 0.1 and 1).
        let k = &fit.crossings[0];
        assert_eq!(k.bracket, [1e-5, 1e-4]);
        assert!(fit.reduced_chi2.is_none() && fit.exponent.is_none());
        let bad = CrossingRule {
            drop: -1.0,
            ..Default::default()
        };
        assert!(fit_connectivity_crossings(&more, &bad).is_err());
    }
}
