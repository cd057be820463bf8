//! Scaling-law fits with the `phi_J` bounds, the collapse coordinates, and
//! the flow-curve helpers (yield stress, decreasing branch, minimum).

use crate::common;

use common::Normal;
use rheo_models::curve::{CurveData, CurveModel, FitOptions, ResidualKind, fit_curve, log_grid};
use rheo_models::flow::{
    curve_minimum, decreasing_branches, decreasing_branches_of_model, yield_stress_estimate,
};
use rheo_models::joint::LabelledCurve;
use rheo_models::lsq::Bound;
use rheo_models::models::{Fluidity, HerschelBulkley};
use rheo_models::scaling::{
    RatePoint, YieldPoint, Z_ISO, connectivity_collapse, fit_connectivity_joint,
    fit_jamming_power_law, yield_stress_collapse,
};

#[test]
fn unjammed_points_bound_phi_j_from_below() {
    // Yield stresses vanish below phi = 0.84 (measured as zero), a power law
    // above. phi_J must land in [0.84, 0.85).
    let phi: Vec<f64> = (0..16).map(|i| 0.80 + 0.01 * i as f64).collect();
    let truth = [0.4, 0.843, 1.05];
    let mut rng = Normal::new(3);
    let mut y = Vec::new();
    for &p in &phi {
        let v = if p > truth[1] {
            truth[0] * (p - truth[1]).powf(truth[2]) * (0.03 * rng.sample()).exp()
        } else {
            0.0
        };
        y.push(v);
    }
    let err: Vec<f64> = y
        .iter()
        .map(|v| if *v > 0.0 { 0.03 * v } else { 1.0 })
        .collect();
    let fit = fit_jamming_power_law(
        &phi,
        &y,
        Some(&err),
        &FitOptions::with_residuals(ResidualKind::Log),
    )
    .unwrap();
    let phi_j = fit.params[1];
    assert!((0.84..0.85).contains(&phi_j), "{phi_j}");
    assert_eq!(fit.n_points, 11, "only the jammed points are fitted");
    for j in 0..3 {
        assert!(
            (fit.params[j] - truth[j]).abs() < 3.0 * fit.std_errors[j],
            "{fit:?}"
        );
    }
}

#[test]
fn phi_j_against_its_bounds() {
    // A lowest point that sits far below the power law through the others
    // pulls phi_J up to it: the fit puts phi_J just below that point (inside
    // the data bound) and stays finite.
    let mut phi = vec![0.85];
    let mut y = vec![1e-4];
    for i in 1..10 {
        let p = 0.85 + 0.01 * i as f64;
        phi.push(p);
        y.push(0.5 * (p - 0.851).sqrt());
    }
    let fit = fit_jamming_power_law(&phi, &y, None, &FitOptions::default()).unwrap();
    assert!(fit.params.iter().all(|p| p.is_finite()));
    assert!(fit.params[1] < 0.85 && fit.params[1] > 0.8499);
    // A user bound phi_J <= 0.84 below the true 0.843 is respected and
    // reported as active.
    let phi: Vec<f64> = (0..10).map(|i| 0.85 + 0.01 * i as f64).collect();
    let y: Vec<f64> = phi.iter().map(|p| 0.4 * (p - 0.843)).collect();
    let opts = FitOptions {
        bounds: Some(vec![
            Bound::NON_NEGATIVE,
            Bound::new(0.0, 0.84),
            Bound::NON_NEGATIVE,
        ]),
        ..FitOptions::with_residuals(ResidualKind::Log)
    };
    let fit = fit_jamming_power_law(&phi, &y, None, &opts).unwrap();
    assert_eq!(fit.params[1], 0.84);
    assert!(fit.at_bound[1], "{fit:?}");
}

#[test]
fn eq2_collapse_puts_both_regimes_on_their_branches() {
    // sigma_y = |dphi|^alpha (A + B X) with X = u^(1/2) dz^(3/2) / |dphi|^alpha:
    // after the collapse y = A + B x exactly.
    let (phi_j, alpha, a, b): (f64, f64, f64, f64) = (0.843, 1.0, 0.3, 2.0);
    let mut pts = Vec::new();
    for &phi in &[0.75f64, 0.80, 0.82, 0.86, 0.90] {
        for &u in &[0.0f64, 2e-5, 2e-4, 5e-2] {
            let dz: f64 = 0.1 + 2.0 * u;
            let d: f64 = (phi - phi_j).abs();
            let x = u.sqrt() * dz.powf(1.5) / d.powf(alpha);
            pts.push(YieldPoint {
                phi,
                u,
                sigma_y: d.powf(alpha) * (a + b * x),
                z0: Z_ISO + dz,
            });
        }
    }
    pts.push(YieldPoint {
        phi: 0.8,
        u: 1e-3,
        sigma_y: 1e-3,
        z0: 3.5,
    }); // dz < 0: left out
    let c = yield_stress_collapse(&pts, phi_j, alpha, Z_ISO);
    assert_eq!(c.len(), pts.len() - 1);
    assert!(c.iter().all(|p| p.index < pts.len() - 1));
    for p in &c {
        assert!((p.y - (a + b * p.x)).abs() < 1e-12 * (1.0 + p.y), "{p:?}");
    }
}

#[test]
fn connectivity_collapse_with_the_fitted_constant() {
    let c_a = 0.3;
    let specs = [(1e-4, 4.1), (5e-4, 4.3), (2e-3, 4.6)];
    let g = log_grid(1e-6, 1e-3, 10);
    let mut rng = Normal::new(11);
    let curves: Vec<LabelledCurve> = specs
        .iter()
        .map(|&(u, z0)| {
            let z: Vec<f64> = g
                .iter()
                .map(|x| z0 - x * c_a / u + 0.002 * rng.sample())
                .collect();
            LabelledCurve {
                u,
                data: CurveData::new(g.clone(), z, Some(vec![0.002; g.len()])).unwrap(),
            }
        })
        .collect();
    let fit = fit_connectivity_joint(&curves, &FitOptions::default()).unwrap();
    assert!((fit.params[0] - c_a).abs() < 3.0 * fit.std_errors[0]);
    let pts: Vec<RatePoint> = curves
        .iter()
        .enumerate()
        .flat_map(|(k, c)| {
            let z0 = fit.params[1 + k];
            (0..c.data.len()).map(move |i| RatePoint {
                phi: 0.82,
                u: c.u,
                gammadot: c.data.x[i],
                z: c.data.y[i],
                z0,
            })
        })
        .collect();
    let col = connectivity_collapse(&pts, fit.params[0]);
    assert_eq!(col.len(), pts.len());
    // Collapsed onto y = x, within the noise.
    let chi2: f64 = col
        .iter()
        .map(|p| ((p.y - p.x) / 0.002).powi(2))
        .sum::<f64>()
        / col.len() as f64;
    assert!(chi2 < 2.0, "{chi2}");
}

#[test]
fn yield_stress_estimate_from_the_plateau() {
    let x = log_grid(1e-7, 1e-1, 25);
    let truth = [1e-3, 0.05, 0.45];
    let mut rng = Normal::new(5);
    let y: Vec<f64> = x
        .iter()
        .map(|&g| HerschelBulkley.eval(&truth, g) * (1.0 + 0.01 * rng.sample()))
        .collect();
    let e: Vec<f64> = y.iter().map(|v| 0.01 * v).collect();
    let d = CurveData::new(x, y, Some(e)).unwrap();
    let est = yield_stress_estimate(&d, 3).unwrap();
    assert_eq!(est.n_points, 3);
    // The plateau value exceeds sigma_y by k gammadot^n at those rates.
    assert!(
        (est.sigma_y - 1e-3).abs() < 4.0 * est.err + 0.05 * 1.8e-3f64.powf(1.0),
        "{est:?}"
    );
    let fit = fit_curve(&HerschelBulkley, &d, &FitOptions::default()).unwrap();
    assert!(est.sigma_y > fit.params[0] - 3.0 * fit.std_errors[0]);
}

fn noisy(model: &dyn CurveModel, p: &[f64], x: &[f64], rel: f64, seed: u64) -> CurveData {
    let mut rng = Normal::new(seed);
    let y: Vec<f64> = x
        .iter()
        .map(|&g| model.eval(p, g) * (1.0 + rel * rng.sample()))
        .collect();
    let e = x.iter().map(|&g| rel * model.eval(p, g)).collect();
    CurveData::new(x.to_vec(), y, Some(e)).unwrap()
}

#[test]
fn no_false_decreasing_branch_in_a_monotone_curve() {
    let x = log_grid(1e-6, 1e-1, 30);
    let p = [1e-3, 0.05, 0.45];
    let mut false_alarms = 0;
    for seed in 0..300 {
        if !decreasing_branches(&noisy(&HerschelBulkley, &p, &x, 0.05, seed), 3.0).is_empty() {
            false_alarms += 1;
        }
    }
    // 29 neighbour pairs at 3 combined sigmas: rare (and the flat plateau
    // makes it the worst case).
    assert!(false_alarms <= 15, "{false_alarms} of 300");
    // Without the errors every wiggle counts.
    let d = noisy(&HerschelBulkley, &p, &x, 0.05, 1);
    let bare = CurveData::new(d.x.clone(), d.y.clone(), None).unwrap();
    assert!(!decreasing_branches(&bare, 3.0).is_empty());
}

#[test]
fn decreasing_branch_of_a_fluidity_curve_from_data_and_from_the_fit() {
    let p = [1e-3, 1e4, 10.0];
    let x = log_grid(1e-6, 1e-1, 36);
    let d = noisy(&Fluidity, &p, &x, 0.01, 42);
    let from_data = decreasing_branches(&d, 3.0);
    assert_eq!(from_data.len(), 1, "{from_data:?}");
    let b = from_data[0];
    let min = curve_minimum(&Fluidity, &p, 1e-6, 1e-1, 1000).unwrap();
    assert!(
        b.rate_start < 1e-4 && b.rate_end > min.rate / 3.0 && b.rate_end < min.rate * 3.0,
        "{b:?} {min:?}"
    );
    assert!(b.significance > 3.0);

    let fit = fit_curve(&Fluidity, &d, &FitOptions::default()).unwrap();
    let from_model =
        decreasing_branches_of_model(&Fluidity, &fit.params, 1e-6, 1e-1, 2000).unwrap();
    assert_eq!(from_model.len(), 1);
    // Decreasing from the lowest rate on to the minimum of the fitted curve.
    assert_eq!(from_model[0].rate_start, 1e-6);
    let fmin = curve_minimum(&Fluidity, &fit.params, 1e-6, 1e-1, 2000).unwrap();
    assert!((from_model[0].rate_end / fmin.rate - 1.0).abs() < 1e-6);
    // The minimum is a stationary point.
    let h = 1e-4 * fmin.rate;
    let slope = (Fluidity.eval(&fit.params, fmin.rate + h)
        - Fluidity.eval(&fit.params, fmin.rate - h))
        / (2.0 * h);
    assert!(slope.abs() * fmin.rate < 1e-6 * fmin.sigma, "{slope}");
    // Monotone models have none.
    assert!(
        decreasing_branches_of_model(&HerschelBulkley, &[1e-3, 0.05, 0.45], 1e-6, 1e-1, 500)
            .unwrap()
            .is_empty()
    );
}
