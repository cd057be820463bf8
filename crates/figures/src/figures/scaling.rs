//! Figures 2 (yield stress), 3c (`z_0`), 4a (the yield-stress collapse,
//! Eq. 2) and 4b (the connectivity collapse).

use super::{
    FIT_GRID, FLAG_CHI2_R, Figure, PHI, YIELD, fit_flag, label_num, param_markup, significant,
};
use crate::DEFAULT_PHI_J;
use crate::analysis::{self, Curve, Curves, FitSummary, LowRate};
use crate::plot::{Line, LineKind, Plot, Series, Stroke};
use rheo_models::curve::{CurveData, CurveModel, FitOptions, ResidualKind, fit_curve, log_grid};
use rheo_models::lsq::Bound;
use rheo_models::scaling::{
    self, ContactScaling, JammingPowerLaw, RatePoint, YieldPoint, Z_ISO, connectivity_collapse,
    yield_stress_collapse,
};
use serde_json::{Value, json};

/// The fitted parameters for a legend: `A = 0.4, φ_J = 0.843`.
fn params_text(s: &FitSummary, names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("{} = {}", param_markup(n), label_num(s.get(n))))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Distinct values of `u` in order, for colours.
fn us(lows: &[LowRate]) -> Vec<f64> {
    let mut v: Vec<f64> = lows.iter().map(|l| l.u).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

fn per_u_series(lows: &[LowRate], y: impl Fn(&LowRate) -> Option<(f64, f64)>) -> Vec<Series> {
    us(lows)
        .iter()
        .enumerate()
        .filter_map(|(i, &u)| {
            let points: Vec<(f64, f64, f64)> = lows
                .iter()
                .filter(|l| l.u == u)
                .filter_map(|l| y(l).map(|(v, e)| (l.phi, v, e)))
                .collect();
            (!points.is_empty()).then(|| Series {
                label: format!("u = {}", label_num(u)),
                color: i,
                points,
            })
        })
        .collect()
}

/// The law's data: the curves at `u = 0`, or else at the smallest `u`, with
/// at least `min` points showing the effect.
fn law_source(lows: &[LowRate], min: usize, shows: impl Fn(&LowRate) -> bool) -> Option<f64> {
    us(lows)
        .into_iter()
        .find(|&u| lows.iter().filter(|l| l.u == u && shows(l)).count() >= min)
}

/// `A (phi - phi_J)` with the exponent fixed at 1, for three jammed points.
struct LinearJamming;

impl CurveModel for LinearJamming {
    fn name(&self) -> &'static str {
        "jamming-linear"
    }
    fn param_names(&self) -> &'static [&'static str] {
        &["A", "phi_J"]
    }
    fn eval(&self, p: &[f64], phi: f64) -> f64 {
        JammingPowerLaw.eval(&[p[0], p[1], 1.0], phi)
    }
    fn bounds(&self) -> Vec<Bound> {
        vec![Bound::NON_NEGATIVE, Bound::FREE]
    }
    fn initial_guess(&self, d: &CurveData) -> Vec<f64> {
        let n = d.len() as f64;
        let (mx, my) = (d.x.iter().sum::<f64>() / n, d.y.iter().sum::<f64>() / n);
        let sxy: f64 = d.x.iter().zip(&d.y).map(|(x, y)| (x - mx) * (y - my)).sum();
        let sxx: f64 = d.x.iter().map(|x| (x - mx).powi(2)).sum();
        let a = (sxy / sxx).max(1e-12);
        vec![a, mx - my / a]
    }
}

pub(crate) fn fig2(lows: &[LowRate]) -> Figure {
    let phis = |u: f64| lows.iter().filter(|l| l.u == u).count();
    if !us(lows).iter().any(|&u| phis(u) >= 3) {
        return Err(
            "needs yield stresses (flow curves of 2 or more rates) at 3 or more values of phi at one u"
                .into(),
        );
    }
    let series = per_u_series(lows, |l| l.yields.then_some((l.sigma_y, l.sigma_y_err)));
    if series.is_empty() {
        return Err("no curve shows a yield stress (a plateau at its lowest rates)".into());
    }
    let mut plot = Plot {
        title: "Yield stress σ_y against φ".into(),
        x_label: PHI.into(),
        y_label: YIELD.into(),
        x_log: false,
        y_log: true,
        series,
        ..Plot::default()
    };
    let law = match law_source(lows, 3, |l| l.yields) {
        None => json!({ "skipped": "no u with 3 or more yielding packing fractions" }),
        Some(u) => {
            let set: Vec<&LowRate> = lows.iter().filter(|l| l.u == u).collect();
            let phi: Vec<f64> = set.iter().map(|l| l.phi).collect();
            let sy: Vec<f64> = set.iter().map(|l| l.sigma_y).collect();
            let err: Vec<f64> = set
                .iter()
                .map(|l| {
                    if l.sigma_y_err > 0.0 {
                        l.sigma_y_err
                    } else {
                        0.05 * l.sigma_lowest.abs().max(1e-300)
                    }
                })
                .collect();
            let opts = FitOptions::with_residuals(ResidualKind::Log);
            let jammed = set.iter().filter(|l| l.yields).count();
            let fitted = if jammed >= 4 {
                scaling::fit_jamming_power_law(&phi, &sy, Some(&err), &opts)
                    .map(|f| (FitSummary::new("A (phi - phi_J)^alpha", &f), None))
            } else {
                // Three points: alpha fixed at 1, phi_J between the
                // unjammed and the jammed points.
                let (jp, jy, je): (Vec<f64>, Vec<f64>, Vec<f64>) = set
                    .iter()
                    .filter(|l| l.yields)
                    .map(|l| {
                        (
                            l.phi,
                            l.sigma_y,
                            err[set.iter().position(|m| m.phi == l.phi).unwrap_or(0)],
                        )
                    })
                    .fold((vec![], vec![], vec![]), |mut a, (p, y, e)| {
                        a.0.push(p);
                        a.1.push(y);
                        a.2.push(e);
                        a
                    });
                let min_j = jp.iter().copied().fold(f64::INFINITY, f64::min);
                let lower = set
                    .iter()
                    .filter(|l| !l.yields && l.phi < min_j)
                    .map(|l| l.phi)
                    .fold(0.0, f64::max);
                let o = FitOptions {
                    bounds: Some(vec![Bound::NON_NEGATIVE, Bound::new(lower, min_j - 1e-9)]),
                    ..opts.clone()
                };
                CurveData::new(jp, jy, Some(je))
                    .and_then(|d| fit_curve(&LinearJamming, &d, &o))
                    .map(|f| {
                        let mut s = FitSummary::new("A (phi - phi_J)^alpha, alpha fixed at 1", &f);
                        s.params.insert("alpha".into(), 1.0);
                        s.errors.insert("alpha".into(), 0.0);
                        (s, Some("alpha fixed at 1: only 3 jammed packing fractions"))
                    })
            };
            match fitted {
                Err(e) => json!({ "skipped": format!("fit failed: {e}"), "u": u }),
                Ok((s, note)) => {
                    let (a, pj, al) = (s.get("A"), s.get("phi_J"), s.get("alpha"));
                    let hi = phi.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    // The drawing cuts it to the data and the axis.
                    let points = log_grid(1e-6, (hi - pj).max(2e-6), FIT_GRID)
                        .into_iter()
                        .map(|d| (pj + d, a * d.powf(al)))
                        .collect();
                    plot.lines.push(Line {
                        label: Some(format!(
                            "A (φ - φ_J)^α fitted to u = {}: {}",
                            label_num(u),
                            params_text(&s, &["A", "phi_J", "alpha"])
                        )),
                        stroke: Stroke::Solid,
                        points,
                        name: "repulsive law".into(),
                        kind: LineKind::Fit,
                        flag: fit_flag(&s),
                        ..Line::default()
                    });
                    let mut v = json!({ "fitted_on_u": u, "note": note, "law": s.model.clone(), "params": s.params, "errors": s.errors,
                            "reduced_chi2": s.reduced_chi2, "n_points": s.n_points, "converged": s.converged });
                    if jammed >= NEAR_JAMMING_POINTS {
                        v["near_jamming"] = near_jamming_law(&phi, &sy, &err, pj, &opts);
                    }
                    v
                }
            }
        }
    };
    Ok((
        plot,
        json!({ "yield_slope_threshold": analysis::YIELD_SLOPE, "low_rate": lows, "repulsive_law": law }),
    ))
}

/// The window above jamming of the near-jamming fit of the repulsive law:
/// `0 < phi - phi_J <= NEAR_JAMMING` with `phi_J` from the fit to all
/// packing fractions. Far from jamming the law's corrections to scaling
/// lower the apparent exponent.
pub const NEAR_JAMMING: f64 = 0.06;

/// Fewest jammed packing fractions in the window for the near-jamming fit
/// (three parameters).
pub const NEAR_JAMMING_POINTS: usize = 4;

/// `A (phi - phi_J)^alpha` fitted again to the packing fractions up to
/// `phi_J + NEAR_JAMMING` (the unjammed ones included, as in the fit to
/// all), or why not.
fn near_jamming_law(phi: &[f64], sy: &[f64], err: &[f64], phi_j: f64, opts: &FitOptions) -> Value {
    let keep: Vec<usize> = (0..phi.len())
        .filter(|&i| phi[i] <= phi_j + NEAR_JAMMING)
        .collect();
    let jammed = keep
        .iter()
        .filter(|&&i| phi[i] > phi_j && sy[i] > 0.0)
        .count();
    if jammed < NEAR_JAMMING_POINTS {
        return json!({ "skipped": format!(
            "{jammed} jammed packing fractions within phi - phi_J <= {NEAR_JAMMING}, at least {NEAR_JAMMING_POINTS} needed"
        ) });
    }
    let pick = |v: &[f64]| keep.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    match scaling::fit_jamming_power_law(&pick(phi), &pick(sy), Some(&pick(err)), opts) {
        Ok(f) => {
            let s = FitSummary::new("A (phi - phi_J)^alpha", &f);
            let hi = pick(phi).into_iter().fold(f64::NEG_INFINITY, f64::max);
            json!({ "window": NEAR_JAMMING, "phi_max": hi, "params": s.params, "errors": s.errors,
                    "reduced_chi2": s.reduced_chi2, "n_points": s.n_points, "converged": s.converged,
                    "at_bound": s.at_bound })
        }
        Err(e) => json!({ "skipped": format!("fit failed: {e}") }),
    }
}

pub(crate) fn fig3c(lows: &[LowRate]) -> Figure {
    let phis = |u: f64| lows.iter().filter(|l| l.u == u).count();
    if !us(lows).iter().any(|&u| phis(u) >= 3) {
        return Err(
            "needs z_0 (flow curves of 2 or more rates) at 3 or more values of phi at one u".into(),
        );
    }
    let series = per_u_series(lows, |l| Some((l.z0, l.z0_err)));
    let mut plot = Plot {
        title: "Contacts at the lowest rate, z_0, against φ".into(),
        x_label: PHI.into(),
        y_label: "z_0 (z at the lowest rate)".into(),
        x_log: false,
        y_log: false,
        series,
        ..Plot::default()
    };
    let lo = lows.iter().map(|l| l.phi).fold(f64::INFINITY, f64::min);
    let hi = lows.iter().map(|l| l.phi).fold(f64::NEG_INFINITY, f64::max);
    plot.lines.push(Line {
        label: Some("z_{iso} = 4".into()),
        stroke: Stroke::Dashed,
        points: vec![(lo, Z_ISO), (hi, Z_ISO)],
        kind: LineKind::Guide,
        ..Line::default()
    });
    let law = match law_source(lows, 3, |l| l.z0 > Z_ISO) {
        None => json!({ "skipped": "no u with 3 or more packing fractions where z_0 > 4" }),
        Some(u) => {
            let set: Vec<&LowRate> = lows.iter().filter(|l| l.u == u).collect();
            let phi: Vec<f64> = set.iter().map(|l| l.phi).collect();
            let z0: Vec<f64> = set.iter().map(|l| l.z0).collect();
            let err: Vec<f64> = set.iter().map(|l| l.z0_err.max(1e-3)).collect();
            match scaling::fit_contact_scaling(&phi, &z0, Some(&err), &FitOptions::default()) {
                Err(e) => json!({ "skipped": format!("fit failed: {e}"), "u": u }),
                Ok(f) => {
                    let s = FitSummary::new("z_0 - 4 = zeta_0 (phi - phi_J)^(1/2)", &f);
                    let (zeta, pj) = (s.get("zeta_0"), s.get("phi_J"));
                    let points = log_grid(1e-6, (hi - pj).max(2e-6), FIT_GRID)
                        .into_iter()
                        .map(|d| (pj + d, Z_ISO + ContactScaling.eval(&[zeta, pj], pj + d)))
                        .collect();
                    plot.lines.push(Line {
                        label: Some(format!(
                            "4 + ζ_0 (φ - φ_J)^{{1/2}} fitted to u = {}: {}",
                            label_num(u),
                            params_text(&s, &["zeta_0", "phi_J"])
                        )),
                        stroke: Stroke::Solid,
                        points,
                        name: "contact law".into(),
                        kind: LineKind::Fit,
                        flag: fit_flag(&s),
                        ..Line::default()
                    });
                    json!({ "fitted_on_u": u, "fit": s })
                }
            }
        }
    };
    Ok((plot, json!({ "low_rate": lows, "contact_law": law })))
}

pub(crate) fn fig4a(lows: &[LowRate], jamming: Option<(f64, f64, f64)>) -> Figure {
    let (phi_j, alpha, source) = match jamming {
        Some((p, a, _)) => (p, a, "figure 2's repulsive law"),
        None => (
            DEFAULT_PHI_J,
            1.0,
            "defaults (figure 2 has no fit): phi_J = 0.843, alpha = 1",
        ),
    };
    let points: Vec<(YieldPoint, usize)> = lows
        .iter()
        .filter(|l| l.u > 0.0 && l.yields && l.z0 > Z_ISO)
        .map(|l| YieldPoint {
            phi: l.phi,
            u: l.u,
            sigma_y: l.sigma_y,
            z0: l.z0,
        })
        .zip(0..)
        .collect();
    let yp: Vec<YieldPoint> = points.iter().map(|p| p.0).collect();
    let collapse = yield_stress_collapse(&yp, phi_j, alpha, Z_ISO);
    if collapse.len() < 3 {
        return Err(format!(
            "needs 3 or more curves with u > 0, a yield stress and z_0 > 4 (found {})",
            collapse.len()
        ));
    }
    let all_u = us(lows);
    let series: Vec<Series> = all_u
        .iter()
        .enumerate()
        .filter_map(|(i, &u)| {
            let pts: Vec<(f64, f64, f64)> = collapse
                .iter()
                .filter(|c| yp[c.index].u == u)
                .map(|c| (c.x, c.y, f64::NAN))
                .collect();
            (!pts.is_empty()).then(|| Series {
                label: format!("u = {}", label_num(u)),
                color: i,
                points: pts,
            })
        })
        .collect();
    let xs: Vec<f64> = collapse.iter().map(|c| c.x).collect();
    let (xlo, xhi) = (
        xs.iter().copied().fold(f64::INFINITY, f64::min),
        xs.iter().copied().fold(0.0, f64::max),
    );
    // Repulsive branch: the constant A of figure 2 (if fitted). Attractive
    // branch: y = k x, k from the points well above the plateau (all points
    // if fewer than two are).
    let plateau = jamming.map(|j| j.2);
    let mut above: Vec<&scaling::CollapsePoint> = match plateau {
        Some(a) => collapse.iter().filter(|c| c.y > 2.0 * a).collect(),
        None => Vec::new(),
    };
    if above.len() < 2 {
        above = collapse.iter().collect();
    }
    let k = (above.iter().map(|c| (c.y / c.x).ln()).sum::<f64>() / above.len() as f64).exp();
    let grid = log_grid(xlo, xhi, FIT_GRID);
    let mut lines = vec![Line {
        label: Some(format!(
            "attractive branch, slope 1: y = {} x",
            label_num(k)
        )),
        stroke: Stroke::Dashed,
        points: grid.iter().map(|&x| (x, k * x)).collect(),
        kind: LineKind::Law,
        ..Line::default()
    }];
    if let Some(a) = plateau {
        lines.push(Line {
            label: Some(format!(
                "repulsive branch: y = A = {} (figure 2)",
                label_num(a)
            )),
            stroke: Stroke::Solid,
            points: vec![(xlo, a), (xhi, a)],
            kind: LineKind::Law,
            ..Line::default()
        });
    }
    let plot = Plot {
        title: "Yield-stress collapse (Eq. 2)".into(),
        x_label: "u^{1/2} (z_0 - 4)^{3/2} / |φ - φ_J|^α".into(),
        y_label: "σ_y / |φ - φ_J|^α".into(),
        x_log: true,
        y_log: true,
        series,
        lines,
        ..Plot::default()
    };
    let pts: Vec<Value> = collapse
        .iter()
        .map(|c| json!({ "phi": yp[c.index].phi, "u": yp[c.index].u, "x": c.x, "y": c.y }))
        .collect();
    Ok((
        plot,
        json!({ "phi_J": phi_j, "alpha": alpha, "source": source, "plateau_A": plateau,
                "slope1_prefactor": k, "points": pts }),
    ))
}

/// Figure 4b: the connectivity collapse. `tau_a` of each weak curve from
/// its crossing rate ([`rheo_models::connectivity::fit_connectivity_crossings`]:
/// where `z_0 - z` first reaches `D`), `c_a = tau_a u` their weighted mean in
/// logarithm, and every rate of those curves drawn against
/// `gammadot c_a / u` with `z_0` the measured `z` at the lowest rate; the
/// linear law `z_0 - z = gammadot tau_a` for comparison. The straight-line
/// joint fit of the law's linear part is in `fits.json` as `linear_law`.
pub(crate) fn fig4b(curves: &Curves) -> Figure {
    use rheo_models::connectivity::{
        ConnectivityRow, ConnectivityRule, CrossingRule, fit_connectivity_collapse,
        fit_connectivity_crossings,
    };
    let attractive: Vec<&Curve> = curves
        .curves
        .iter()
        .filter(|c| c.u > 0.0 && c.points.len() >= 2)
        .collect();
    let rows: Vec<ConnectivityRow> = attractive
        .iter()
        .flat_map(|c| {
            let z0 = c.lowest().map_or(f64::NAN, |p| p.z);
            c.points.iter().map(move |p| ConnectivityRow {
                phi: c.phi,
                u: c.u,
                gammadot: p.gammadot,
                z: p.z,
                z_err: if p.z_err > 0.0 { p.z_err } else { 1e-3 },
                z0,
            })
        })
        .collect();
    let rule = CrossingRule::default();
    let crossing = fit_connectivity_crossings(&rows, &rule).map_err(|_| {
        format!(
            "needs a curve with u > 0, weak (u <= {}), with 2 or more rates, whose z_0 - z reaches D = {}: found none among {} attractive curves",
            rule.u_max,
            rule.drop,
            attractive.len()
        )
    })?;
    let c_a = crossing.c_a;
    let set: Vec<&Curve> = crossing
        .crossings
        .iter()
        .filter_map(|k| {
            attractive
                .iter()
                .copied()
                .find(|c| c.phi == k.phi && c.u == k.u)
        })
        .collect();
    let mut rate_points: Vec<(RatePoint, usize)> = Vec::new();
    for (k, c) in set.iter().enumerate() {
        let z0 = crossing.crossings[k].z0;
        rate_points.extend(c.points.iter().map(|p| {
            (
                RatePoint {
                    phi: c.phi,
                    u: c.u,
                    gammadot: p.gammadot,
                    z: p.z,
                    z0,
                },
                k,
            )
        }));
    }
    let rp: Vec<RatePoint> = rate_points.iter().map(|p| p.0).collect();
    let collapse = connectivity_collapse(&rp, c_a);
    let series: Vec<Series> = set
        .iter()
        .enumerate()
        .filter_map(|(k, c)| {
            let pts: Vec<(f64, f64, f64)> = collapse
                .iter()
                .filter(|p| rate_points[p.index].1 == k && p.y > 0.0)
                .map(|p| (p.x, p.y, f64::NAN))
                .collect();
            (!pts.is_empty()).then(|| Series {
                label: format!("φ = {}, u = {}", label_num(c.phi), label_num(c.u)),
                color: k,
                points: pts,
            })
        })
        .collect();
    let (xlo, xhi) = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, x| {
            (a.0.min(x), a.1.max(x))
        });
    let flag = crossing
        .reduced_chi2
        .filter(|&c| c > FLAG_CHI2_R)
        .map(|c| format!("χ^2_r = {} > {}", significant(c), label_num(FLAG_CHI2_R)));
    // The law up to a drop of 1, where it meets the saturation.
    let law_hi = xhi.min(1.0);
    let mut lines = Vec::new();
    if law_hi > xlo {
        lines.push(Line {
            label: Some(format!(
                "z_0 - z = γ̇ τ_a, τ_a = D / γ̇_D, c_a = {}",
                label_num(c_a)
            )),
            stroke: Stroke::Dashed,
            points: log_grid(xlo, law_hi, FIT_GRID)
                .into_iter()
                .map(|x| (x, x))
                .collect(),
            kind: LineKind::Fit,
            flag,
            ..Line::default()
        });
    }
    lines.push(Line {
        label: Some(format!("D = {}", label_num(rule.drop))),
        stroke: Stroke::Dotted,
        points: vec![(xlo, rule.drop), (xhi, rule.drop)],
        kind: LineKind::Guide,
        ..Line::default()
    });
    let plot = Plot {
        title: format!(
            "Connectivity collapse, τ_a = c_a / u, c_a = {}",
            label_num(c_a)
        ),
        x_label: "γ̇ τ_a".into(),
        y_label: "z_0 - z".into(),
        x_log: true,
        y_log: true,
        series,
        lines,
        ..Plot::default()
    };
    // The straight line through the law's linear part, for comparison.
    let linear_rule = ConnectivityRule::default();
    let linear = match fit_connectivity_collapse(&rows, &linear_rule, &Default::default()) {
        Ok(f) => json!({
            "law": format!(
                "z = z_0,k - gammadot c_a / u_k, shared c_a, fitted where (z_0 - z) / z_0 <= {} and u <= {} (rheo_models::connectivity::fit_connectivity_collapse)",
                linear_rule.linear_fraction, linear_rule.u_max
            ),
            "rule": linear_rule,
            "fit": FitSummary::new("connectivity-joint", &f.fit),
            "c_a": f.c_a,
            "c_a_err": f.c_a_err,
            "c_a_err_scaled": f.c_a_err_scaled,
            "u_range": f.u_range,
            "gammadot_tau_a_range": f.x_range,
            "selection": f.selection,
            "curves": f.curves,
        }),
        Err(e) => json!({ "skipped": format!("not fitted: {e}") }),
    };
    // How c_a and b move with the drop they are read at: a master curve
    // that holds gives the same b at every drop.
    let drop_sensitivity: Vec<Value> = [0.1, 0.25, 0.5]
        .iter()
        .map(|&drop| {
            let r = CrossingRule { drop, ..rule };
            match fit_connectivity_crossings(&rows, &r) {
                Ok(f) => json!({ "drop": drop, "c_a": f.c_a, "c_a_err": f.c_a_err,
                    "curves": f.crossings.len(), "b": f.exponent.map(|e| e[0]),
                    "b_err": f.exponent.map(|e| e[1]) }),
                Err(e) => json!({ "drop": drop, "skipped": e.to_string() }),
            }
        })
        .collect();
    let exponent = crossing.exponent.map(|[b, err, chi2_r]| {
        json!({ "law": "tau_a = C u^-b", "b": b, "b_err": err, "reduced_chi2": chi2_r })
    });
    Ok((
        plot,
        json!({
            "law": format!(
                "tau_a = D / gammadot_D on each curve, gammadot_D where z_0 - z first reaches D = {} (z_0: z at the lowest rate; power law between the bracketing rates); c_a = tau_a u, weighted mean of ln(tau_a u) over the weak curves (u <= {}) (rheo_models::connectivity::fit_connectivity_crossings)",
                rule.drop, rule.u_max
            ),
            "rule": rule,
            "c_a": c_a,
            "c_a_err": crossing.c_a_err,
            "c_a_err_scaled": crossing.c_a_err_scaled,
            "reduced_chi2": crossing.reduced_chi2,
            "exponent": exponent,
            "u_range": crossing.u_range,
            "gammadot_tau_a_range": [xlo, xhi],
            "crossings": crossing.crossings,
            "left_out": crossing.left_out,
            "drop_sensitivity": drop_sensitivity,
            "linear_law": linear,
        }),
    ))
}
