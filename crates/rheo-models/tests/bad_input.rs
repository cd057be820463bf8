//! Bad input gives a clear, typed error that carries the numbers.

use rheo_models::ModelError;
use rheo_models::curve::{CurveData, FitOptions, ResidualKind, fit_curve, log_grid};
use rheo_models::joint::{EtaSharing, LabelledCurve, fit_fluidity_joint};
use rheo_models::lsq::{Bound, LmOptions};
use rheo_models::models::{HerschelBulkley, MODEL_NAMES, model_by_name};
use rheo_models::ode::{FluidityOde, OdeOptions};
use rheo_models::scaling::fit_jamming_power_law;

fn hb_data() -> CurveData {
    let x = log_grid(1e-5, 1e-1, 10);
    let y = x.iter().map(|g| 1e-3 + 0.1 * g.powf(0.5)).collect();
    CurveData::new(x, y, None).unwrap()
}

#[test]
fn empty_data() {
    assert_eq!(CurveData::new(vec![], vec![], None), Err(ModelError::Empty));
    let msg = ModelError::Empty.to_string();
    assert!(msg.contains("empty"), "{msg}");
}

#[test]
fn nan_and_infinity() {
    let e = CurveData::new(vec![1.0, 2.0, 3.0], vec![1.0, f64::NAN, 3.0], None);
    assert_eq!(
        e,
        Err(ModelError::NonFinite {
            index: 1,
            field: "y"
        })
    );
    let e = CurveData::new(vec![1.0, f64::INFINITY], vec![1.0, 2.0], None);
    assert_eq!(
        e,
        Err(ModelError::NonFinite {
            index: 1,
            field: "x"
        })
    );
    let e = CurveData::new(vec![1.0, 2.0], vec![1.0, 2.0], Some(vec![0.1, f64::NAN]));
    assert_eq!(
        e,
        Err(ModelError::NonFinite {
            index: 1,
            field: "err"
        })
    );
    assert!(
        ModelError::NonFinite {
            index: 1,
            field: "y"
        }
        .to_string()
        .contains("point 1")
    );
}

#[test]
fn length_mismatch_and_bad_errors() {
    let e = CurveData::new(vec![1.0, 2.0], vec![1.0], None);
    assert_eq!(
        e,
        Err(ModelError::LengthMismatch {
            field: "y",
            expected: 2,
            found: 1
        })
    );
    let e = CurveData::new(vec![1.0, 2.0], vec![1.0, 2.0], Some(vec![0.1, -0.1]));
    assert_eq!(
        e,
        Err(ModelError::NonPositive {
            index: 1,
            field: "err",
            value: -0.1
        })
    );
}

#[test]
fn non_positive_rate() {
    let mut d = hb_data();
    d.x[3] = 0.0;
    let e = fit_curve(&HerschelBulkley, &d, &FitOptions::default());
    assert_eq!(
        e,
        Err(ModelError::NonPositiveRate {
            index: 3,
            value: 0.0
        })
    );
    d.x[3] = -1e-4;
    let e = fit_curve(
        &HerschelBulkley,
        &d,
        &FitOptions::with_residuals(ResidualKind::Log),
    );
    assert_eq!(
        e,
        Err(ModelError::NonPositiveRate {
            index: 3,
            value: -1e-4
        })
    );
    let msg = e.unwrap_err().to_string();
    assert!(msg.contains("-0.0001") && msg.contains("positive"), "{msg}");
}

#[test]
fn non_positive_stress_in_log_fit() {
    let mut d = hb_data();
    d.y[2] = -1e-3;
    let e = fit_curve(
        &HerschelBulkley,
        &d,
        &FitOptions::with_residuals(ResidualKind::Log),
    );
    assert_eq!(
        e,
        Err(ModelError::NonPositive {
            index: 2,
            field: "y",
            value: -1e-3
        })
    );
    // A flow curve's stresses are positive: with absolute residuals too.
    assert_eq!(
        fit_curve(&HerschelBulkley, &d, &FitOptions::default()),
        Err(ModelError::NonPositive {
            index: 2,
            field: "y",
            value: -1e-3
        })
    );
}

#[test]
fn stresses_at_fewer_rates_than_parameters() {
    // Four stresses at one rate fix no flow index.
    let d = CurveData::new(vec![1e-3; 4], vec![1.0, 1.1, 0.9, 1.05], None).unwrap();
    assert_eq!(
        fit_curve(&HerschelBulkley, &d, &FitOptions::default()),
        Err(ModelError::TooFewDistinct {
            distinct: 1,
            params: 3
        })
    );
}

#[test]
fn too_few_points() {
    let d = CurveData::new(vec![1e-3, 1e-2, 1e-1], vec![1.0, 2.0, 3.0], None).unwrap();
    let e = fit_curve(&HerschelBulkley, &d, &FitOptions::default());
    assert_eq!(
        e,
        Err(ModelError::TooFewPoints {
            points: 3,
            params: 3
        })
    );
    assert!(e.unwrap_err().to_string().contains("need at least 4"));
    let curves = vec![LabelledCurve { u: 1e-3, data: d }];
    let e = fit_fluidity_joint(&curves, EtaSharing::PerCurve, &FitOptions::default());
    assert_eq!(
        e.unwrap_err(),
        ModelError::TooFewPoints {
            points: 3,
            params: 3
        }
    );
}

#[test]
fn unknown_model_lists_the_allowed_ones() {
    let e = model_by_name("carreau").err().unwrap();
    let msg = e.to_string();
    for name in MODEL_NAMES {
        assert!(msg.contains(name), "{msg}");
    }
    assert!(msg.contains("carreau"));
}

#[test]
fn wrong_start_and_bounds() {
    let d = hb_data();
    let o = FitOptions {
        start: Some(vec![1.0, 2.0]),
        ..FitOptions::default()
    };
    assert_eq!(
        fit_curve(&HerschelBulkley, &d, &o),
        Err(ModelError::WrongParamCount {
            expected: 3,
            found: 2
        })
    );
    let o = FitOptions {
        bounds: Some(vec![Bound::FREE, Bound::new(2.0, 1.0), Bound::FREE]),
        ..FitOptions::default()
    };
    assert_eq!(
        fit_curve(&HerschelBulkley, &d, &o),
        Err(ModelError::InvalidBound {
            index: 1,
            lower: 2.0,
            upper: 1.0
        })
    );
}

#[test]
fn not_converged_carries_the_iterations() {
    let d = hb_data();
    let o = FitOptions {
        start: Some(vec![1.0, 1.0, 2.0]),
        lm: LmOptions {
            max_iterations: 2,
            ..LmOptions::default()
        },
        ..FitOptions::default()
    };
    match fit_curve(&HerschelBulkley, &d, &o) {
        Err(ModelError::NotConverged {
            iterations, chi2, ..
        }) => {
            assert_eq!(iterations, 2);
            assert!(chi2 > 0.0);
        }
        other => panic!("{other:?}"),
    }
    // With accept_unconverged the result comes back, flagged.
    let o = FitOptions {
        lm: LmOptions {
            max_iterations: 2,
            accept_unconverged: true,
            ..LmOptions::default()
        },
        ..o
    };
    let r = fit_curve(&HerschelBulkley, &d, &o).unwrap();
    assert!(!r.converged);
}

#[test]
fn non_finite_start() {
    // A log fit starting where the model is zero everywhere.
    let d = hb_data();
    let o = FitOptions {
        start: Some(vec![0.0, 0.0, 0.5]),
        residuals: ResidualKind::Log,
        ..FitOptions::default()
    };
    match fit_curve(&HerschelBulkley, &d, &o) {
        Err(ModelError::NonFiniteStart { index: 0, params }) => {
            assert_eq!(params, vec![0.0, 0.0, 0.5])
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn scaling_fit_without_jammed_points() {
    let e = fit_jamming_power_law(&[0.8, 0.81], &[0.0, 0.0], None, &FitOptions::default());
    assert_eq!(e, Err(ModelError::Empty));
}

#[test]
fn ode_rejects_bad_parameters() {
    assert_eq!(
        FluidityOde::from_steady(-1.0, 1.0, 1.0),
        Err(ModelError::InvalidParameter {
            name: "sigma_y",
            value: -1.0
        })
    );
    let m = FluidityOde::from_steady(1e-3, 1e4, 10.0).unwrap();
    let e = m.rate_controlled(|_| 1e-3, 0.0, 1.0, &OdeOptions::default());
    assert_eq!(
        e.unwrap_err(),
        ModelError::InvalidParameter {
            name: "a0",
            value: 0.0
        }
    );
    let o = OdeOptions {
        max_steps: 3,
        ..OdeOptions::default()
    };
    match m.rate_controlled(|_| 1e-3, 1.0, 1e6, &o) {
        Err(ModelError::TooManySteps { steps: 3, t }) => assert!(t > 0.0),
        other => panic!("{other:?}"),
    }
}

#[test]
fn non_finite_jacobian() {
    use rheo_models::lsq::{LeastSquaresProblem, levenberg_marquardt};
    // r = sqrt(p) - 1 at each of three points, started at p = 0 (a bound),
    // where the derivative diverges.
    struct Sqrt;
    impl LeastSquaresProblem for Sqrt {
        fn n_params(&self) -> usize {
            1
        }
        fn n_residuals(&self) -> usize {
            3
        }
        fn residuals(&self, p: &[f64], r: &mut [f64]) {
            r.iter_mut().for_each(|v| *v = p[0].sqrt() - 1.0);
        }
        fn jacobian(&self, p: &[f64], jac: &mut faer::Mat<f64>) -> bool {
            for i in 0..3 {
                jac[(i, 0)] = 0.5 / p[0].sqrt();
            }
            true
        }
    }
    let e = levenberg_marquardt(&Sqrt, &[0.0], &[Bound::NON_NEGATIVE], &LmOptions::default());
    assert_eq!(
        e.unwrap_err(),
        ModelError::NonFiniteJacobian {
            row: 0,
            param: 0,
            params: vec![0.0]
        }
    );
}
