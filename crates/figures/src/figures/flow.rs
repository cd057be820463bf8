//! Figures 1a, 1b (flow curves with their fits) and 3a, 3b (`z` against
//! the rate).

use super::{FIT_GRID, Figure, RATE, STRESS, Z, fit_flag, label_num};
use crate::analysis::{
    self, BAGNOLD_MAX_RATE, Curve, CurveFits, Curves, FitSummary, fit_flow_curve,
};
use crate::plot::{Key, Line, LineKind, Plot, Residuals, Series, Stroke};
use rheo_models::curve::{CurveModel, FitOptions, ResidualKind, log_grid};
use rheo_models::joint::LabelledCurve;
use rheo_models::models::{Bagnold, Fluidity, HerschelBulkley};
use rheo_models::scaling::Z_ISO;
use serde_json::{Value, json};

/// The fitted model on a fine log grid over `[lo, hi]`.
fn model_points(model: &dyn CurveModel, fit: &FitSummary, lo: f64, hi: f64) -> Vec<(f64, f64)> {
    let params: Vec<f64> = model.param_names().iter().map(|n| fit.get(n)).collect();
    log_grid(lo, hi, FIT_GRID)
        .into_iter()
        .map(|g| (g, model.eval(&params, g)))
        .collect()
}

/// The rate range of a curve's points.
fn rate_span(c: &Curve) -> (f64, f64) {
    let lo = c.points.first().map_or(1e-6, |p| p.gammadot);
    let hi = c.points.last().map_or(1e-1, |p| p.gammadot);
    (lo, hi)
}

/// Flow curves, one series per curve, each with its fits: the fluidity
/// model (u > 0) or Bagnold (u = 0), both up to [`BAGNOLD_MAX_RATE`],
/// solid, Herschel-Bulkley dotted over the curve's own rates; flagged fits
/// dashed grey with the reasons in the curve's legend entry. With
/// `residuals`, a panel of `(σ - σ_fit) / δσ` for the solid fits.
fn flow_curve_figure(
    curves: &[&Curve],
    label: impl Fn(&Curve) -> String,
    title: String,
    residuals: bool,
) -> Figure {
    let mut plot = Plot {
        title,
        x_label: RATE.into(),
        y_label: STRESS.into(),
        x_log: true,
        y_log: true,
        keys: vec![
            Key {
                label: "fluidity model, Eq. 3 (Bagnold for u = 0)".into(),
                stroke: Stroke::Solid,
            },
            Key {
                label: "Herschel-Bulkley".into(),
                stroke: Stroke::Dotted,
            },
        ],
        ..Plot::default()
    };
    let mut res = Residuals {
        y_label: "(σ - σ_{fit}) / δσ".into(),
        series: Vec::new(),
    };
    let mut fits: Vec<CurveFits> = Vec::new();
    for (i, c) in curves.iter().enumerate() {
        let name = label(c);
        let f = fit_flow_curve(c);
        let (lo, hi) = rate_span(c);
        let mut flags = Vec::new();
        let primary: Option<(&dyn CurveModel, &FitSummary, f64, &str)> =
            match (f.fluidity.fit(), f.bagnold.fit()) {
                (Some(fit), _) => Some((&Fluidity, fit, hi.min(BAGNOLD_MAX_RATE), "fluidity")),
                (None, Some(fit)) => Some((&Bagnold, fit, hi.min(BAGNOLD_MAX_RATE), "Bagnold")),
                _ => None,
            };
        let fitted: Vec<(&dyn CurveModel, &FitSummary, f64, &str, Stroke)> = primary
            .map(|(m, s, h, n)| (m, s, h, n, Stroke::Solid))
            .into_iter()
            .chain(f.herschel_bulkley.fit().map(|s| {
                (
                    &HerschelBulkley as &dyn CurveModel,
                    s,
                    hi,
                    "HB",
                    Stroke::Dotted,
                )
            }))
            .collect();
        for (model, fit, top, what, stroke) in fitted {
            let flag = fit_flag(fit);
            if let Some(why) = &flag {
                flags.push(format!("{what}: {why}"));
            }
            plot.lines.push(Line {
                color: Some(i),
                stroke,
                points: model_points(model, fit, lo, top),
                name: format!("{} {what} fit", crate::text::plain(&name)),
                kind: LineKind::Fit,
                flag,
                ..Line::default()
            });
        }
        if let (true, Some((model, fit, top, _))) = (residuals, primary) {
            let params: Vec<f64> = model.param_names().iter().map(|n| fit.get(n)).collect();
            res.series.push(Series {
                label: name.clone(),
                color: i,
                points: c
                    .points
                    .iter()
                    .filter(|p| p.gammadot <= top && p.sigma_err > 0.0)
                    .map(|p| {
                        let r = (p.sigma - model.eval(&params, p.gammadot)) / p.sigma_err;
                        (p.gammadot, r, f64::NAN)
                    })
                    .collect(),
            });
        }
        let label = if flags.is_empty() {
            name
        } else {
            format!("{name} (flagged: {})", flags.join("; "))
        };
        plot.series.push(Series {
            label,
            color: i,
            points: c
                .points
                .iter()
                .map(|p| (p.gammadot, p.sigma, p.sigma_err))
                .collect(),
        });
        fits.push(f);
    }
    if residuals {
        plot.residuals = Some(res);
    }
    let non_monotonic: Vec<Value> = fits
        .iter()
        .filter(|f| !f.decreasing_branches.is_empty())
        .map(|f| json!({ "phi": f.phi, "u": f.u, "branches": f.decreasing_branches }))
        .collect();
    Ok((
        plot,
        json!({ "curves": fits, "non_monotonic": non_monotonic }),
    ))
}

fn fixed_phi(curves: &Curves) -> Result<(f64, Vec<&Curve>), String> {
    match curves.best_phi(3, 0.82) {
        Some((phi, k)) if k >= 2 => Ok((
            phi,
            curves
                .at_phi(phi)
                .into_iter()
                .filter(|c| c.points.len() >= 3)
                .collect(),
        )),
        _ => Err("needs flow curves (3 or more rates) at 2 or more values of u at one phi".into()),
    }
}

fn fixed_u(curves: &Curves) -> Result<(f64, Vec<&Curve>), String> {
    match curves.best_u(3, 2e-4) {
        Some((u, k)) if k >= 2 => Ok((
            u,
            curves
                .at_u(u)
                .into_iter()
                .filter(|c| c.points.len() >= 3)
                .collect(),
        )),
        _ => Err("needs flow curves (3 or more rates) at 2 or more values of phi at one u".into()),
    }
}

pub(crate) fn fig1a(curves: &Curves, residuals: bool) -> Figure {
    let (phi, set) = fixed_phi(curves)?;
    let (plot, mut v) = flow_curve_figure(
        &set,
        |c| format!("u = {}", label_num(c.u)),
        format!("Flow curves at φ = {}, N = {}", label_num(phi), curves.n),
        residuals,
    )?;
    v["phi"] = json!(phi);
    v["joint_fluidity"] = joint_fluidity(&set);
    Ok((plot, v))
}

pub(crate) fn fig1b(curves: &Curves, residuals: bool) -> Figure {
    let (u, set) = fixed_u(curves)?;
    let (plot, mut v) = flow_curve_figure(
        &set,
        |c| format!("φ = {}", label_num(c.phi)),
        format!("Flow curves at u = {}, N = {}", label_num(u), curves.n),
        residuals,
    )?;
    v["u"] = json!(u);
    Ok((plot, v))
}

/// The fluidity model fitted to the u > 0 curves of one phi with `tau = c/u`,
/// on the rates up to [`BAGNOLD_MAX_RATE`].
fn joint_fluidity(set: &[&Curve]) -> Value {
    let labelled: Vec<LabelledCurve> = set
        .iter()
        .filter(|c| c.u > 0.0)
        .filter_map(|c| {
            let data = c.up_to(BAGNOLD_MAX_RATE).stress_data()?;
            (data.len() >= analysis::MIN_FIT_POINTS).then_some(LabelledCurve { u: c.u, data })
        })
        .collect();
    if labelled.len() < 2 {
        return json!({ "skipped": "needs 2 or more curves with u > 0" });
    }
    match rheo_models::joint::fit_fluidity_joint(
        &labelled,
        rheo_models::joint::EtaSharing::Shared,
        &FitOptions::with_residuals(ResidualKind::Log),
    ) {
        Ok(f) => json!({
            "model": "sigma_y,k W(gammadot c/u_k)/(gammadot c/u_k) + eta gammadot^2, shared c and eta",
            "c": f.c, "c_err": f.c_err, "curves": f.curves,
            "reduced_chi2": f.fit.reduced_chi2,
        }),
        Err(e) => json!({ "skipped": format!("fit failed: {e}") }),
    }
}

type CurveLabel = Box<dyn Fn(&Curve) -> String>;

pub(crate) fn fig3_fixed(curves: &Curves, by_phi: bool) -> Figure {
    let (title, set, label): (String, Vec<&Curve>, CurveLabel) = if by_phi {
        let (phi, set) = fixed_phi(curves)?;
        (
            format!(
                "Coordination number at φ = {}, N = {}",
                label_num(phi),
                curves.n
            ),
            set,
            Box::new(|c: &Curve| format!("u = {}", label_num(c.u))),
        )
    } else {
        let (u, set) = fixed_u(curves)?;
        (
            format!(
                "Coordination number at u = {}, N = {}",
                label_num(u),
                curves.n
            ),
            set,
            Box::new(|c: &Curve| format!("φ = {}", label_num(c.phi))),
        )
    };
    let series: Vec<Series> = set
        .iter()
        .enumerate()
        .map(|(i, c)| Series {
            label: label(c),
            color: i,
            points: c
                .points
                .iter()
                .map(|p| (p.gammadot, p.z, p.z_err))
                .collect(),
        })
        .collect();
    let lo = set
        .iter()
        .filter_map(|c| c.points.first())
        .map(|p| p.gammadot)
        .fold(f64::INFINITY, f64::min);
    let hi = set
        .iter()
        .filter_map(|c| c.points.last())
        .map(|p| p.gammadot)
        .fold(0.0, f64::max);
    let plot = Plot {
        title,
        x_label: RATE.into(),
        y_label: Z.into(),
        x_log: true,
        y_log: false,
        series,
        lines: vec![Line {
            label: Some("z_{iso} = 4".into()),
            stroke: Stroke::Dashed,
            points: vec![(lo, Z_ISO), (hi, Z_ISO)],
            kind: LineKind::Guide,
            ..Line::default()
        }],
        ..Plot::default()
    };
    let z0: Vec<Value> = set
        .iter()
        .filter_map(|c| {
            let p = c.lowest()?;
            Some(
                json!({ "phi": c.phi, "u": c.u, "z0": p.z, "z0_err": p.z_err, "rate": p.gammadot }),
            )
        })
        .collect();
    Ok((plot, json!({ "z_iso": Z_ISO, "z_at_lowest_rate": z0 })))
}
