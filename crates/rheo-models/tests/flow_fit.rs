//! The shared flow-curve fitting path: seed averages and their errors, the
//! defaults both callers use, fixed parameters, flags (chi2_r, at bound),
//! AIC/BIC by name, and the JSON that records it all.

use crate::common;

use common::Normal;
use rheo_models::curve::{CurveData, CurveModel, FitOptions, ResidualKind, fit_curve, log_grid};
use rheo_models::flow_fit::{
    FlowFitOptions, FlowPoint, JointCurveInput, SeedTreatment, average_seeds, fit_flow_curve,
    fit_flow_joint, seed_mean,
};
use rheo_models::joint::EtaSharing;
use rheo_models::lsq::Bound;
use rheo_models::models::{Fluidity, HerschelBulkley};
use rheo_models::params::ParamSettings;
use rheo_models::report::{CHI2_R_FLAG, CriterionKind, FitFlag};

/// Herschel-Bulkley `1e-3 + 0.2 gammadot^0.5`, 12 rates, 3 seeds each, 2 %
/// noise with the errors it has.
fn hb_points(seed: u64, rel_noise: f64, rel_err: f64) -> Vec<FlowPoint> {
    let mut rng = Normal::new(seed);
    let mut pts = Vec::new();
    for g in log_grid(1e-5, 1e-1, 12) {
        let s = HerschelBulkley.eval(&[1e-3, 0.2, 0.5], g);
        for seed in 1..=3 {
            pts.push(FlowPoint {
                gammadot: g,
                sigma: s * (1.0 + rel_noise * rng.sample()),
                err: Some(rel_err * s),
                seed: Some(seed),
            });
        }
    }
    pts
}

#[test]
fn seed_mean_takes_the_larger_of_the_scatter_and_the_propagated_errors() {
    // Scatter wins: sample std 1, k = 3.
    let m = seed_mean(&[1.0, 2.0, 3.0], &[Some(0.1); 3]);
    assert_eq!(m.n, 3);
    assert!((m.mean - 2.0).abs() < 1e-15);
    assert!((m.sem.unwrap() - 1.0 / 3f64.sqrt()).abs() < 1e-15);
    assert!((m.propagated.unwrap() - (0.03f64).sqrt() / 3.0).abs() < 1e-15);
    assert_eq!(m.err, m.sem);
    // Propagated wins: identical values.
    let m = seed_mean(&[5.0, 5.0, 5.0], &[Some(0.3); 3]);
    assert_eq!(m.sem, Some(0.0));
    assert!((m.err.unwrap() - 0.3 / 3f64.sqrt()).abs() < 1e-15);
    // One seed keeps its error; without errors two seeds give the scatter.
    assert_eq!(seed_mean(&[2.0], &[Some(0.4)]).err, Some(0.4));
    assert_eq!(seed_mean(&[2.0], &[None]).err, None);
    let m = seed_mean(&[1.0, 3.0], &[None, Some(0.1)]);
    assert_eq!(m.propagated, None);
    assert!((m.err.unwrap() - 1.0).abs() < 1e-15);
}

#[test]
fn average_seeds_groups_by_rate() {
    let p = |g: f64, s: f64| FlowPoint {
        gammadot: g,
        sigma: s,
        err: Some(0.1),
        seed: None,
    };
    let (avg, n) = average_seeds(&[p(1e-3, 2.0), p(1e-4, 1.0), p(1e-3 * (1.0 + 1e-12), 4.0)]);
    assert_eq!(n, vec![1, 2]);
    assert_eq!(avg[0].gammadot, 1e-4);
    assert!((avg[1].sigma - 3.0).abs() < 1e-15);
    assert!(
        (avg[1].err.unwrap() - 1.0).abs() < 1e-12,
        "sem of 2 and 4 is 1"
    );
}

#[test]
fn default_is_log_residuals_of_seed_averages_and_matches_the_direct_fit() {
    let o = FlowFitOptions::default();
    assert_eq!(
        (o.residual, o.seeds, o.use_errors),
        (ResidualKind::Log, SeedTreatment::Average, true)
    );
    let pts = hb_points(11, 0.02, 0.02);
    let f = fit_flow_curve(&HerschelBulkley, &pts, &o).unwrap();
    assert_eq!(f.points.data.len(), 12);
    assert_eq!(f.points.seeds_per_point, vec![3; 12]);
    // The same fit by hand: seed averages with the documented error, log residuals.
    let (avg, _) = average_seeds(&pts);
    let data = CurveData::new(
        avg.iter().map(|p| p.gammadot).collect(),
        avg.iter().map(|p| p.sigma).collect(),
        Some(avg.iter().map(|p| p.err.unwrap()).collect()),
    )
    .unwrap();
    let direct = fit_curve(
        &HerschelBulkley,
        &data,
        &FitOptions::with_residuals(ResidualKind::Log),
    )
    .unwrap();
    for (a, b) in f.fit.params.iter().zip(&direct.params) {
        assert!((a - b).abs() <= 1e-9 * b.abs(), "{a} vs {b}");
    }
    // Known parameters are recovered within three errors.
    for (j, truth) in [1e-3, 0.2, 0.5].iter().enumerate() {
        let p = &f.report.params[j];
        assert!(
            (p.value - truth).abs() < 3.0 * p.stderr.unwrap(),
            "{}: {} vs {truth}",
            p.name,
            p.value
        );
    }
    // Raw points, absolute residuals: a different fit, recorded as such.
    let raw = FlowFitOptions {
        residual: ResidualKind::Absolute,
        seeds: SeedTreatment::Raw,
        ..o
    };
    let g = fit_flow_curve(&HerschelBulkley, &pts, &raw).unwrap();
    assert_eq!(g.points.data.len(), 36);
    let json = serde_json::to_value(&g).unwrap();
    assert_eq!(json["residual"], "absolute");
    assert_eq!(json["seed_treatment"], "raw");
    let json = serde_json::to_value(&f).unwrap();
    assert_eq!(json["residual"], "log");
    assert_eq!(json["seed_treatment"], "average");
    assert_eq!(
        json["report"]["information"]["aic_kind"],
        "chi2 + 2k (known errors)"
    );
}

#[test]
fn residuals_per_point_are_the_solvers() {
    let f = fit_flow_curve(
        &HerschelBulkley,
        &hb_points(3, 0.02, 0.02),
        &FlowFitOptions::default(),
    )
    .unwrap();
    let chi2: f64 = f.points.weighted_residual.iter().map(|r| r * r).sum();
    assert!((chi2 - f.fit.chi2).abs() <= 1e-9 * f.fit.chi2);
    for i in 0..f.points.data.len() {
        let (y, e) = (f.points.data.y[i], f.points.data.err.as_ref().unwrap()[i]);
        assert!((f.points.residual[i] / (e / y) - f.points.weighted_residual[i]).abs() < 1e-9);
    }
}

#[test]
fn large_reduced_chi_square_is_flagged_with_scaled_errors() {
    // 5 % noise, errors claimed 0.5 %: raw points have chi2_r near 100.
    let pts = hb_points(5, 0.05, 0.005);
    let raw = FlowFitOptions {
        seeds: SeedTreatment::Raw,
        ..FlowFitOptions::default()
    };
    let f = fit_flow_curve(&HerschelBulkley, &pts, &raw).unwrap();
    assert!(f.fit.reduced_chi2 > CHI2_R_FLAG, "{}", f.fit.reduced_chi2);
    assert!(f.report.flags.contains(&FitFlag::Chi2RAboveThreshold));
    for p in &f.report.params {
        let (e, s) = (p.stderr.unwrap(), p.stderr_scaled.unwrap());
        assert!((s - e * f.fit.reduced_chi2.sqrt()).abs() <= 1e-12 * s);
    }
    let text = f.report.text(&[]);
    assert!(
        text.contains("chi2_r above threshold") && text.contains("scaled by sqrt(chi2_r)"),
        "{text}"
    );
    let json = serde_json::to_value(&f).unwrap();
    assert_eq!(json["report"]["flags"][0], "chi2_r above threshold");
    // Seed averages carry the scatter between seeds: the same points are
    // then fitted within their errors.
    let avg = fit_flow_curve(&HerschelBulkley, &pts, &FlowFitOptions::default()).unwrap();
    assert!(avg.fit.reduced_chi2 < 3.0, "{}", avg.fit.reduced_chi2);
    // Honest errors: no flag, no scaled errors.
    let g = fit_flow_curve(
        &HerschelBulkley,
        &hb_points(5, 0.02, 0.02),
        &FlowFitOptions::default(),
    )
    .unwrap();
    assert!(g.report.flags.is_empty(), "{:?}", g.report.flags);
    assert!(g.report.params.iter().all(|p| p.stderr_scaled.is_none()));
    // Without errors the covariance is already scaled: never flagged.
    let h = fit_flow_curve(
        &HerschelBulkley,
        &pts,
        &FlowFitOptions {
            use_errors: false,
            ..FlowFitOptions::default()
        },
    )
    .unwrap();
    assert!(h.fit.covariance_scaled && h.report.flags.is_empty());
}

#[test]
fn a_parameter_at_a_bound_has_no_symmetric_error() {
    let mut o = FlowFitOptions::default();
    o.params.bounds = vec![("n".into(), Bound::new(0.1, 0.3))];
    let f = fit_flow_curve(&HerschelBulkley, &hb_points(2, 0.02, 0.02), &o).unwrap();
    let n = f.report.param("n").unwrap();
    assert!(n.at_bound && n.stderr.is_none() && (n.value - 0.3).abs() < 1e-12);
    assert!(f.report.flags.contains(&FitFlag::AtBound("n".into())));
    assert!(f.report.text(&[]).contains("at bound"));
    let json = serde_json::to_value(&f.report).unwrap();
    assert!(json["params"][2]["stderr"].is_null());
    assert!(
        json["flags"]
            .as_array()
            .unwrap()
            .iter()
            .any(|v| v == "at bound: n")
    );
}

#[test]
fn fixed_parameters_are_held_and_not_counted() {
    let mut o = FlowFitOptions {
        params: ParamSettings {
            fixed: vec![("n".into(), 0.5)],
            start: vec![("k".into(), 0.1)],
            ..ParamSettings::default()
        },
        ..FlowFitOptions::default()
    };
    let free = fit_flow_curve(
        &HerschelBulkley,
        &hb_points(4, 0.02, 0.02),
        &FlowFitOptions::default(),
    )
    .unwrap();
    let f = fit_flow_curve(&HerschelBulkley, &hb_points(4, 0.02, 0.02), &o).unwrap();
    assert_eq!(f.fit.params[2], 0.5);
    assert_eq!(f.fit.dof, free.fit.dof + 1);
    assert_eq!(f.report.n_free, 2);
    let n = f.report.param("n").unwrap();
    assert!(n.fixed && n.stderr.is_none());
    assert_eq!(f.report.param("k").unwrap().init, Some(0.1));
    assert!((f.fit.params[1] - 0.2).abs() < 0.01);
    assert!(f.report.text(&[]).contains("(fixed)"));
    o.params.fixed = vec![("q".into(), 1.0)];
    let e = fit_flow_curve(&HerschelBulkley, &hb_points(4, 0.02, 0.02), &o).unwrap_err();
    assert!(e.to_string().contains("unknown parameter `q`"), "{e}");
}

#[test]
fn information_criteria_both_kinds() {
    let f = fit_flow_curve(
        &HerschelBulkley,
        &hb_points(6, 0.02, 0.02),
        &FlowFitOptions::default(),
    )
    .unwrap();
    let ic = f.report.information;
    let (chi2, n, k) = (f.fit.chi2, 12.0_f64, 3.0);
    assert_eq!(ic.aic_kind, CriterionKind::KnownErrors);
    assert!(
        (ic.aic - (chi2 + 2.0 * k)).abs() < 1e-9 && (ic.bic - (chi2 + k * n.ln())).abs() < 1e-9
    );
    assert!((ic.aic_lmfit - (n * (chi2 / n).ln() + 2.0 * k)).abs() < 1e-9);
    assert!((ic.bic_lmfit - (n * (chi2 / n).ln() + k * n.ln())).abs() < 1e-9);
    assert!((ic.aic - f.fit.aic).abs() < 1e-9);
    let u = fit_flow_curve(
        &HerschelBulkley,
        &hb_points(6, 0.02, 0.02),
        &FlowFitOptions {
            use_errors: false,
            ..FlowFitOptions::default()
        },
    )
    .unwrap();
    let ic = u.report.information;
    assert_eq!(ic.aic_kind, CriterionKind::UnknownErrors);
    assert_eq!((ic.aic, ic.bic), (ic.aic_lmfit, ic.bic_lmfit));
    assert!((ic.aic - u.fit.aic).abs() < 1e-9);
    assert_eq!(
        serde_json::to_value(ic).unwrap()["aic_kind"],
        "n ln(chi2/n) + 2k (errors unknown)"
    );
}

#[test]
fn correlations_are_reported_above_a_tenth() {
    let f = fit_flow_curve(
        &HerschelBulkley,
        &hb_points(7, 0.02, 0.02),
        &FlowFitOptions::default(),
    )
    .unwrap();
    let c = &f.report.correlation;
    assert!((c[0][0].unwrap() - 1.0).abs() < 1e-12);
    assert!((c[1][2].unwrap() - c[2][1].unwrap()).abs() < 1e-15);
    let strong = f.report.strong_correlations();
    assert!(!strong.is_empty() && strong.iter().all(|s| s.2.abs() >= 0.1));
    let text = f.report.text(&["model herschel-bulkley".into()]);
    for s in [
        "[[Model]]",
        "[[Fit Statistics]]",
        "[[Variables]]",
        "[[Correlations]]",
        "%)",
    ] {
        assert!(text.contains(s), "{s} missing:\n{text}");
    }
}

#[test]
fn joint_fit_shares_c_and_records_its_options() {
    let c = 0.5;
    let mut rng = Normal::new(9);
    let curves: Vec<JointCurveInput> = [(2e-4, 1e-3), (2e-3, 4e-3)]
        .iter()
        .map(|&(u, sy)| JointCurveInput {
            phi: 0.82,
            u,
            points: log_grid(1e-6, 1e-1, 16)
                .into_iter()
                .flat_map(|g| {
                    let s = Fluidity.eval(&[sy, c / u, 0.05], g);
                    (0..2)
                        .map(|_| FlowPoint {
                            gammadot: g,
                            sigma: s * (1.0 + 0.01 * rng.sample()),
                            err: Some(0.01 * s),
                            seed: None,
                        })
                        .collect::<Vec<_>>()
                })
                .collect(),
        })
        .collect();
    let f = fit_flow_joint(&curves, EtaSharing::Shared, &FlowFitOptions::default()).unwrap();
    let p = f.report.param("c").unwrap();
    assert!(
        (p.value - c).abs() < 3.0 * p.stderr.unwrap(),
        "{} +- {:?}",
        p.value,
        p.stderr
    );
    assert_eq!(f.points.len(), 2);
    assert_eq!(f.points[0].data.len(), 16);
    let mut o = FlowFitOptions::default();
    o.params.fixed = vec![("eta".into(), 0.05)];
    let g = fit_flow_joint(&curves, EtaSharing::Shared, &o).unwrap();
    assert_eq!(g.joint.curves[1].eta, 0.05);
    assert!(g.report.param("eta").unwrap().fixed);
}
