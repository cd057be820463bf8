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
