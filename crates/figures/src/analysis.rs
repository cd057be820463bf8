//! From campaign-table rows to flow curves, yield stresses and contact
//! numbers, and the rheo-models fits the figures draw.

use rheo_models::curve::CurveData;
use rheo_models::flow::{decreasing_branches, yield_stress_estimate};
use rheo_models::lsq::FitResult;
use rheo_models::models::{Bagnold, Fluidity, HerschelBulkley};
use rheo_models::{FlowFitOptions, FlowPoint};
use rheodisk_table::TableRow;
use serde::Serialize;
use std::collections::BTreeMap;

/// One rate of a flow curve (seeds averaged).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RatePoint {
    /// Shear rate.
    pub gammadot: f64,
    /// Shear stress.
    pub sigma: f64,
    /// Its standard error.
    pub sigma_err: f64,
    /// Coordination number.
    pub z: f64,
    /// Its standard error.
    pub z_err: f64,
}

/// A flow curve: the rates of one `(phi, u)` at one `N`, low to high rate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Curve {
    /// Packing fraction.
    pub phi: f64,
    /// Attraction parameter.
    pub u: f64,
    /// Its points, by increasing rate.
    pub points: Vec<RatePoint>,
}

impl Curve {
    /// The points with `sigma > 0` as curve data with errors (for fits and
    /// log axes).
    pub fn stress_data(&self) -> Option<CurveData> {
        let pts: Vec<&RatePoint> = self.points.iter().filter(|p| p.sigma > 0.0).collect();
        let err = pts
            .iter()
            .map(|p| {
                if p.sigma_err > 0.0 && p.sigma_err.is_finite() {
                    p.sigma_err
                } else {
                    // A point without a usable error gets 5 % (it still counts).
                    0.05 * p.sigma
                }
            })
            .collect();
        CurveData::new(
            pts.iter().map(|p| p.gammadot).collect(),
            pts.iter().map(|p| p.sigma).collect(),
            Some(err),
        )
        .ok()
    }

    /// The lowest-rate point.
    pub fn lowest(&self) -> Option<&RatePoint> {
        self.points.first()
    }

    /// Local slope `d ln sigma / d ln gammadot` between the two lowest rates.
    pub fn low_rate_slope(&self) -> Option<f64> {
        let (a, b) = (self.points.first()?, self.points.get(1)?);
        (a.sigma > 0.0 && b.sigma > 0.0)
            .then(|| (b.sigma / a.sigma).ln() / (b.gammadot / a.gammadot).ln())
    }
}

/// The mean of `k` seeds' `(value, error)` and its error, as
/// [`rheo_models::flow_fit::seed_mean`] (the one rule of `rheodisk fit` and
/// the figures): the larger of the standard error of the mean over the
/// seeds (`s / sqrt(k)`, `k >= 2`) and the propagated error
/// `sqrt(sum err^2) / k`. Seeds that scatter more than their own errors say
/// widen the error of their mean; one seed keeps its own error.
pub fn seed_mean(values: &[(f64, f64)]) -> (f64, f64) {
    let v: Vec<f64> = values.iter().map(|p| p.0).collect();
    let e: Vec<Option<f64>> = values.iter().map(|p| Some(p.1)).collect();
    let m = rheo_models::flow_fit::seed_mean(&v, &e);
    (m.mean, m.err.unwrap_or(f64::NAN))
}

/// Rows grouped into flow curves. Several seeds of one state point are
/// averaged, with the error of [`seed_mean`] (the between-seed scatter or
/// the propagated errors, whichever is larger). Only one system size is
/// used: the one with the most rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Curves {
    /// System size used.
    pub n: usize,
    /// Rows left out because they have another system size.
    pub other_sizes: Vec<usize>,
    /// The curves, by `(phi, u)`.
    pub curves: Vec<Curve>,
}

impl Curves {
    /// Groups the rows of a campaign table.
    pub fn from_rows(rows: &[TableRow]) -> Self {
        let mut counts: BTreeMap<usize, usize> = BTreeMap::new();
        for r in rows {
            *counts.entry(r.n).or_default() += 1;
        }
        let n = counts
            .iter()
            .max_by_key(|&(n, c)| (*c, std::cmp::Reverse(*n)))
            .map_or(0, |(n, _)| *n);
        let other_sizes = counts.keys().copied().filter(|&k| k != n).collect();
        // (phi, u, gammadot) bits -> rows
        let mut groups: BTreeMap<(u64, u64), BTreeMap<u64, Vec<&TableRow>>> = BTreeMap::new();
        for r in rows.iter().filter(|r| r.n == n) {
            groups
                .entry((ordered(r.phi), ordered(r.u)))
                .or_default()
                .entry(ordered(r.gammadot))
                .or_default()
                .push(r);
        }
        let curves = groups
            .into_values()
            .map(|rates| {
                let first = rates.values().next().expect("non-empty")[0];
                let points = rates
                    .into_values()
                    .map(|rs| {
                        let sigma: Vec<(f64, f64)> =
                            rs.iter().map(|r| (r.sigma, r.sigma_err)).collect();
                        let z: Vec<(f64, f64)> = rs.iter().map(|r| (r.z, r.z_err)).collect();
                        let (sigma, sigma_err) = seed_mean(&sigma);
                        let (z, z_err) = seed_mean(&z);
                        RatePoint {
                            gammadot: rs[0].gammadot,
                            sigma,
                            sigma_err,
                            z,
                            z_err,
                        }
                    })
                    .collect();
                Curve {
                    phi: first.phi,
                    u: first.u,
                    points,
                }
            })
            .collect();
        Self {
            n,
            other_sizes,
            curves,
        }
    }

    /// Curves at packing fraction `phi`.
    pub fn at_phi(&self, phi: f64) -> Vec<&Curve> {
        self.curves.iter().filter(|c| c.phi == phi).collect()
    }

    /// Curves at attraction `u`.
    pub fn at_u(&self, u: f64) -> Vec<&Curve> {
        self.curves.iter().filter(|c| c.u == u).collect()
    }

    /// The packing fraction with the most curves (of at least `min_points`
    /// rates), ties broken towards `prefer`.
    pub fn best_phi(&self, min_points: usize, prefer: f64) -> Option<(f64, usize)> {
        best(
            self.curves
                .iter()
                .filter(|c| c.points.len() >= min_points)
                .map(|c| c.phi),
            prefer,
        )
    }

    /// The attraction with the most curves (of at least `min_points` rates),
    /// ties broken towards `prefer` (in log distance).
    pub fn best_u(&self, min_points: usize, prefer: f64) -> Option<(f64, usize)> {
        let us = self
            .curves
            .iter()
            .filter(|c| c.points.len() >= min_points)
            .map(|c| c.u);
        best(us, prefer)
    }
}

/// Maps a float to an integer with the same order (for map keys).
fn ordered(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 { !b } else { b | (1 << 63) }
}

fn best(values: impl Iterator<Item = f64>, prefer: f64) -> Option<(f64, usize)> {
    let mut counts: BTreeMap<u64, (f64, usize)> = BTreeMap::new();
    for v in values {
        counts.entry(ordered(v)).or_insert((v, 0)).1 += 1;
    }
    let distance = |v: f64| {
        if v > 0.0 && prefer > 0.0 {
            (v / prefer).ln().abs()
        } else {
            (v - prefer).abs()
        }
    };
    counts
        .into_values()
        .max_by(|a, b| a.1.cmp(&b.1).then(distance(b.0).total_cmp(&distance(a.0))))
}

/// A fit as it goes into `fits.json`: named values and errors, and the
/// report's flags ([`rheo_models::FitReport`]): a parameter at a bound has
/// no symmetric error (`null`), a fit whose reduced chi-square is above
/// [`rheo_models::CHI2_R_FLAG`] carries `errors_scaled` (by
/// `sqrt(chi2_r)`), and AIC/BIC are named by their definition with lmfit's
/// values beside.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitSummary {
    /// The model.
    pub model: String,
    /// Parameter values by name.
    pub params: BTreeMap<String, f64>,
    /// Standard errors by name (`null` at a bound or undetermined).
    pub errors: BTreeMap<String, f64>,
    /// Errors scaled by `sqrt(chi2_r)`, when the fit is flagged for it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub errors_scaled: Option<BTreeMap<String, f64>>,
    /// Reduced chi-square.
    pub reduced_chi2: f64,
    /// Points fitted.
    pub n_points: usize,
    /// Whether the solver converged.
    pub converged: bool,
    /// Parameters that ended on a bound.
    pub at_bound: Vec<String>,
    /// Reasons not to take the fit at face value (empty: none).
    pub flags: Vec<String>,
    /// AIC and BIC with the definition they follow.
    pub information: rheo_models::report::InformationCriteria,
}

impl FitSummary {
    /// From a rheo-models fit.
    pub fn new(model: &str, f: &FitResult) -> Self {
        let report = rheo_models::FitReport::new(f, &[], &[]);
        let by_name = |v: &[f64]| {
            f.param_names
                .iter()
                .cloned()
                .zip(v.iter().copied())
                .collect::<BTreeMap<_, _>>()
        };
        let errors = report
            .params
            .iter()
            .map(|p| (p.name.clone(), p.stderr.unwrap_or(f64::NAN)))
            .collect();
        let errors_scaled = report
            .flags
            .contains(&rheo_models::FitFlag::Chi2RAboveThreshold)
            .then(|| {
                report
                    .params
                    .iter()
                    .map(|p| (p.name.clone(), p.stderr_scaled.unwrap_or(f64::NAN)))
                    .collect()
            });
        Self {
            model: model.to_owned(),
            params: by_name(&f.params),
            errors,
            errors_scaled,
            reduced_chi2: f.reduced_chi2,
            n_points: f.n_points,
            converged: f.converged,
            at_bound: f
                .param_names
                .iter()
                .zip(&f.at_bound)
                .filter(|(_, b)| **b)
                .map(|(n, _)| n.clone())
                .collect(),
            flags: report.flags.iter().map(ToString::to_string).collect(),
            information: report.information,
        }
    }

    /// A parameter's value.
    pub fn get(&self, name: &str) -> f64 {
        self.params.get(name).copied().unwrap_or(f64::NAN)
    }
}

/// A fit, or why there is none.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Fitted {
    /// The fit.
    Fit(FitSummary),
    /// Why it was not made or failed.
    Skipped {
        /// The reason.
        skipped: String,
    },
}

impl Fitted {
    /// The fit, if there is one.
    pub fn fit(&self) -> Option<&FitSummary> {
        match self {
            Fitted::Fit(f) => Some(f),
            Fitted::Skipped { .. } => None,
        }
    }

    pub(crate) fn skipped(reason: impl Into<String>) -> Self {
        Fitted::Skipped {
            skipped: reason.into(),
        }
    }
}

/// Minimum number of rates for a flow-curve fit.
pub const MIN_FIT_POINTS: usize = 4;

/// The fits of one flow curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurveFits {
    /// Packing fraction.
    pub phi: f64,
    /// Attraction parameter.
    pub u: f64,
    /// Herschel-Bulkley `sigma_y + k gammadot^n`.
    pub herschel_bulkley: Fitted,
    /// Fluidity model (Eq. 3) `sigma_y W(gammadot tau)/(gammadot tau) + eta gammadot^2` (u > 0).
    pub fluidity: Fitted,
    /// Bagnold `eta gammadot^2` (u = 0).
    pub bagnold: Fitted,
    /// Rate intervals where the measured stress drops by more than two
    /// combined errors (a non-monotonic flow curve).
    pub decreasing_branches: Vec<[f64; 2]>,
}

/// Rates up to which Bagnold's `eta gammadot^2` is fitted, alone (u = 0) or
/// as the fluidity model's high-rate term (u > 0): above about 3e-3 the
/// disks' softness bends the flow curve below slope 2 (at phi = 0.82 in
/// `paper-validate`, slope 1.5 between 1e-3 and 1e-2 for u = 2e-4), which
/// Eq. 3 cannot follow.
pub const BAGNOLD_MAX_RATE: f64 = 1e-3;

impl Curve {
    /// The curve's points at rates up to `max_rate`.
    pub fn up_to(&self, max_rate: f64) -> Curve {
        Curve {
            points: self
                .points
                .iter()
                .filter(|p| p.gammadot <= max_rate)
                .cloned()
                .collect(),
            ..self.clone()
        }
    }
}

/// Fits Herschel-Bulkley, and the fluidity model (u > 0) or Bagnold (u = 0),
/// both on the rates up to [`BAGNOLD_MAX_RATE`], through the one flow-curve path
/// of `rheodisk fit` ([`rheo_models::fit_flow_curve`] with its default
/// options: log residuals of seed averages, weighted by their errors).
pub fn fit_flow_curve(c: &Curve) -> CurveFits {
    let data = c.stress_data();
    // A model that cannot follow the data (Herschel-Bulkley on a
    // non-monotonic curve) still gives its best line, marked unconverged.
    let mut opts = FlowFitOptions::default();
    opts.lm.accept_unconverged = true;
    let fit_curve = |model: &dyn rheo_models::CurveModel,
                     d: &CurveData,
                     opts: &FlowFitOptions|
     -> rheo_models::Result<FitResult> {
        let points: Vec<FlowPoint> = (0..d.len())
            .map(|i| FlowPoint {
                gammadot: d.x[i],
                sigma: d.y[i],
                err: d.err.as_ref().map(|e| e[i]),
                seed: None,
            })
            .collect();
        rheo_models::fit_flow_curve(model, &points, opts).map(|f| f.fit)
    };
    let few = |d: &CurveData| {
        format!(
            "{} rates with sigma > 0, at least {MIN_FIT_POINTS} needed",
            d.len()
        )
    };
    let fit = |model: &dyn rheo_models::CurveModel, name: &str, data: &Option<CurveData>| match data
    {
        None => Fitted::skipped("no rate with sigma > 0"),
        Some(d) if d.len() < MIN_FIT_POINTS => Fitted::skipped(few(d)),
        Some(d) => match fit_curve(model, d, &opts) {
            Ok(f) => Fitted::Fit(FitSummary::new(name, &f)),
            Err(e) => Fitted::skipped(format!("fit failed: {e}")),
        },
    };
    let herschel_bulkley = fit(&HerschelBulkley, "herschel-bulkley", &data);
    // Bagnold, alone or in Eq. 3, holds where the disks' softness does not
    // matter yet.
    let slow = c.up_to(BAGNOLD_MAX_RATE).stress_data();
    let (fluidity, bagnold) = if c.u > 0.0 {
        (fit(&Fluidity, "fluidity", &slow), Fitted::skipped("u > 0"))
    } else {
        (
            Fitted::skipped("u = 0: no attraction, tau = c/u is infinite"),
            fit(&Bagnold, "bagnold", &slow),
        )
    };
    let decreasing_branches = data
        .as_ref()
        .map(|d| {
            decreasing_branches(d, 2.0)
                .iter()
                .map(|b| [b.rate_start, b.rate_end])
                .collect()
        })
        .unwrap_or_default();
    CurveFits {
        phi: c.phi,
        u: c.u,
        herschel_bulkley,
        fluidity,
        bagnold,
        decreasing_branches,
    }
}

/// Above this local slope `d ln sigma / d ln gammadot` at the lowest rates
/// a curve is taken to flow without a yield stress (Bagnold has 2,
/// Newtonian 1, a plateau 0).
pub const YIELD_SLOPE: f64 = 0.8;

/// The rate-to-zero values of one curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LowRate {
    /// Packing fraction.
    pub phi: f64,
    /// Attraction parameter.
    pub u: f64,
    /// Yield stress: the stress at the lowest rate, or 0 when the curve has
    /// no plateau there (slope above [`YIELD_SLOPE`]).
    pub sigma_y: f64,
    /// Its standard error.
    pub sigma_y_err: f64,
    /// Stress at the lowest rate.
    pub sigma_lowest: f64,
    /// The lowest rate.
    pub rate: f64,
    /// Slope `d ln sigma / d ln gammadot` at the two lowest rates.
    pub slope: f64,
    /// Whether the curve shows a yield stress.
    pub yields: bool,
    /// Contact number at the lowest rate (`z_0`).
    pub z0: f64,
    /// Its standard error.
    pub z0_err: f64,
}

/// Yield stress and `z_0` of a curve from its lowest rate (at least two
/// rates needed for the plateau test).
pub fn low_rate(c: &Curve) -> Option<LowRate> {
    let lo = c.lowest()?;
    let slope = c.low_rate_slope()?;
    let data = c.stress_data()?;
    let est = yield_stress_estimate(&data, 1).ok()?;
    let yields = slope < YIELD_SLOPE && est.sigma_y > 0.0;
    Some(LowRate {
        phi: c.phi,
        u: c.u,
        sigma_y: if yields { est.sigma_y } else { 0.0 },
        sigma_y_err: est.err,
        sigma_lowest: lo.sigma,
        rate: lo.gammadot,
        slope,
        yields,
        z0: lo.z,
        z0_err: lo.z_err,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A repulsive curve that is Bagnold, `2 gammadot^2`, up to 1e-3 and
    /// softer above (slope 1.3): the Bagnold fit sees only the Bagnold part.
    #[test]
    fn bagnold_is_fitted_below_the_softness_crossover() {
        let points = [1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2]
            .iter()
            .map(|&g: &f64| {
                let sigma = if g <= 1e-3 {
                    2.0 * g * g
                } else {
                    2.0 * 1e-6 * (g / 1e-3).powf(1.3)
                };
                RatePoint {
                    gammadot: g,
                    sigma,
                    sigma_err: 0.02 * sigma,
                    z: 0.0,
                    z_err: 0.0,
                }
            })
            .collect();
        let curve = Curve {
            phi: 0.8,
            u: 0.0,
            points,
        };
        let fits = fit_flow_curve(&curve);
        let bagnold = fits.bagnold.fit().expect("Bagnold fitted");
        assert_eq!(bagnold.n_points, 5);
        let eta = bagnold.params["eta"];
        assert!((eta - 2.0).abs() < 1e-6, "eta = {eta}");
    }
}

#[cfg(test)]
mod seed_tests {
    use super::seed_mean;

    #[test]
    fn a_seed_mean_carries_the_larger_of_scatter_and_propagated_errors() {
        // Three seeds scattering far beyond their errors: the standard error
        // of the mean, s / sqrt(3) with s = 1, wins.
        let (m, e) = seed_mean(&[(1.0, 0.01), (2.0, 0.01), (3.0, 0.01)]);
        assert!((m - 2.0).abs() < 1e-15);
        assert!((e - 1.0 / 3f64.sqrt()).abs() < 1e-12, "{e}");
        // Seeds that agree within their errors: the propagated error wins.
        let (_, e) = seed_mean(&[(1.0, 0.3), (1.0, 0.4)]);
        assert!((e - 0.25).abs() < 1e-12, "{e}");
        // One seed keeps its own error.
        assert_eq!(seed_mean(&[(5.0, 0.2)]), (5.0, 0.2));
    }
}
