//! Every model recovers known parameters from synthetic data with seeded
//! noise, within the standard errors it reports; and over many seeds the
//! true value lies inside one standard error about 68 % of the time.

use crate::common;

use common::Normal;
use rheo_models::curve::{CurveData, CurveModel, FitOptions, ResidualKind, fit_curve, log_grid};
use rheo_models::joint::{EtaSharing, LabelledCurve, fit_fluidity_joint};
use rheo_models::lsq::FitResult;
use rheo_models::models::{Bagnold, Bingham, Fluidity, HerschelBulkley, PowerLaw};
use rheo_models::scaling::{
    ConnectivityLoss, ContactScaling, JammingPowerLaw, Z_ISO, fit_connectivity_joint,
    fit_connectivity_loss, fit_contact_scaling, fit_jamming_power_law,
};

const SEEDS: u64 = 400;

/// How the synthetic noise is made and the fit weighted.
#[derive(Clone, Copy, Debug)]
enum Noise {
    /// Gaussian with standard deviation `rel * f`, errors given, absolute residuals.
    Relative(f64),
    /// Gaussian with standard deviation `abs`, errors given, absolute residuals.
    Absolute(f64),
    /// Log-normal with log-sd `rel`, errors `rel * y` given, log residuals.
    LogNormal(f64),
    /// Gaussian `rel * f`, no errors given: relative residuals, covariance
    /// scaled by the reduced chi-square.
    RelativeUnknown(f64),
}

impl Noise {
    fn residuals(self) -> ResidualKind {
        match self {
            Noise::Relative(_) | Noise::Absolute(_) => ResidualKind::Absolute,
            Noise::LogNormal(_) => ResidualKind::Log,
            Noise::RelativeUnknown(_) => ResidualKind::Relative,
        }
    }
}

fn synth(f: &[f64], x: &[f64], noise: Noise, rng: &mut Normal) -> CurveData {
    let mut y = Vec::new();
    let mut e = Vec::new();
    for &fi in f {
        let n = rng.sample();
        match noise {
            Noise::Relative(r) | Noise::RelativeUnknown(r) => {
                y.push(fi + r * fi * n);
                e.push(r * fi);
            }
            Noise::Absolute(a) => {
                y.push(fi + a * n);
                e.push(a);
            }
            Noise::LogNormal(r) => {
                let yi = fi * (r * n).exp();
                y.push(yi);
                e.push(r * yi);
            }
        }
    }
    let err = match noise {
        Noise::RelativeUnknown(_) => None,
        _ => Some(e),
    };
    CurveData::new(x.to_vec(), y, err).unwrap()
}

/// Fraction of (seed, parameter) pairs with the truth inside one standard
/// error, and the mean reduced chi-square.
fn coverage(fit: impl Fn(&mut Normal) -> FitResult, truth: &[f64]) -> (f64, f64, Vec<f64>) {
    let mut inside = vec![0usize; truth.len()];
    let mut chi = 0.0;
    for seed in 0..SEEDS {
        let mut rng = Normal::new(1000 + seed);
        let r = fit(&mut rng);
        assert!(r.converged);
        for (j, t) in truth.iter().enumerate() {
            if (r.params[j] - t).abs() <= r.std_errors[j] {
                inside[j] += 1;
            }
        }
        chi += r.reduced_chi2;
    }
    let per: Vec<f64> = inside.iter().map(|&c| c as f64 / SEEDS as f64).collect();
    let all = inside.iter().sum::<usize>() as f64 / (SEEDS as usize * truth.len()) as f64;
    (all, chi / SEEDS as f64, per)
}

fn check_model(model: &dyn CurveModel, truth: &[f64], x: &[f64], noise: Noise) {
    let f: Vec<f64> = x.iter().map(|&g| model.eval(truth, g)).collect();
    let opts = FitOptions::with_residuals(noise.residuals());
    let fit = |rng: &mut Normal| {
        let data = synth(&f, x, noise, rng);
        fit_curve(model, &data, &opts).unwrap_or_else(|e| panic!("{}: {e}", model.name()))
    };
    // One seed: recovered within three reported standard errors.
    let one = fit(&mut Normal::new(1));
    for (j, t) in truth.iter().enumerate() {
        assert!(
            (one.params[j] - t).abs() < 3.0 * one.std_errors[j],
            "{} {}: {} +- {} vs {t}",
            model.name(),
            one.param_names[j],
            one.params[j],
            one.std_errors[j]
        );
    }
    let (all, chi, per) = coverage(fit, truth);
    println!(
        "{:18} {noise:?}: inside 1 sigma {all:.3} {per:.3?}, mean reduced chi2 {chi:.3}",
        model.name()
    );
    assert!(
        (0.60..=0.76).contains(&all),
        "{}: coverage {all}",
        model.name()
    );
    // Without errors the reduced chi-square estimates the relative variance.
    let expected = match noise {
        Noise::RelativeUnknown(r) => r * r,
        _ => 1.0,
    };
    assert!(
        (chi / expected - 1.0).abs() < 0.1,
        "{}: mean reduced chi2 {chi}, expected {expected}",
        model.name()
    );
}

#[test]
fn herschel_bulkley() {
    let x = log_grid(1e-6, 1e-1, 25);
    check_model(
        &HerschelBulkley,
        &[1e-3, 0.05, 0.45],
        &x,
        Noise::Relative(0.03),
    );
    check_model(
        &HerschelBulkley,
        &[1e-3, 0.05, 0.45],
        &x,
        Noise::LogNormal(0.03),
    );
    check_model(
        &HerschelBulkley,
        &[1e-3, 0.05, 0.45],
        &x,
        Noise::RelativeUnknown(0.03),
    );
}

#[test]
fn bingham() {
    let x = log_grid(1e-5, 1e-1, 20);
    check_model(&Bingham, &[1e-3, 0.5], &x, Noise::Relative(0.03));
    check_model(&Bingham, &[1e-3, 0.5], &x, Noise::RelativeUnknown(0.03));
}

#[test]
fn power_law() {
    let x = log_grid(1e-6, 1e-1, 20);
    check_model(&PowerLaw, &[0.05, 0.4], &x, Noise::Relative(0.05));
    check_model(&PowerLaw, &[0.05, 0.4], &x, Noise::LogNormal(0.05));
}

#[test]
fn bagnold() {
    let x = log_grid(1e-4, 1e-1, 15);
    check_model(&Bagnold, &[20.0], &x, Noise::Relative(0.05));
    check_model(&Bagnold, &[20.0], &x, Noise::RelativeUnknown(0.05));
}

#[test]
fn fluidity() {
    let x = log_grid(1e-6, 1e-1, 30);
    check_model(&Fluidity, &[1e-3, 1e4, 10.0], &x, Noise::Relative(0.03));
    check_model(&Fluidity, &[1e-3, 1e4, 10.0], &x, Noise::LogNormal(0.03));
    check_model(
        &Fluidity,
        &[1e-3, 1e4, 10.0],
        &x,
        Noise::RelativeUnknown(0.03),
    );
}

#[test]
fn jamming_power_law() {
    let phi: Vec<f64> = (0..11).map(|i| 0.85 + 0.01 * i as f64).collect();
    let truth = [0.4, 0.843, 1.05];
    let f: Vec<f64> = phi
        .iter()
        .map(|&p| JammingPowerLaw.eval(&truth, p))
        .collect();
    let opts = FitOptions::with_residuals(ResidualKind::Log);
    let fit = |rng: &mut Normal| {
        let d = synth(&f, &phi, Noise::LogNormal(0.03), rng);
        fit_jamming_power_law(&d.x, &d.y, d.err.as_deref(), &opts).unwrap()
    };
    let (all, chi, per) = coverage(fit, &truth);
    println!("jamming power law: inside 1 sigma {all:.3} {per:.3?}, reduced chi2 {chi:.3}");
    assert!((0.60..=0.76).contains(&all), "{all}");
}

#[test]
fn contact_scaling() {
    let phi: Vec<f64> = (0..12).map(|i| 0.846 + 0.01 * i as f64).collect();
    let truth = [3.5, 0.842];
    let f: Vec<f64> = phi
        .iter()
        .map(|&p| Z_ISO + ContactScaling.eval(&truth, p))
        .collect();
    let opts = FitOptions::default();
    let fit = |rng: &mut Normal| {
        let d = synth(&f, &phi, Noise::Absolute(0.01), rng);
        fit_contact_scaling(&d.x, &d.y, d.err.as_deref(), &opts).unwrap()
    };
    let (all, chi, per) = coverage(fit, &truth);
    println!("contact scaling: inside 1 sigma {all:.3} {per:.3?}, reduced chi2 {chi:.3}");
    assert!((0.60..=0.76).contains(&all), "{all}");
}

#[test]
fn connectivity_loss() {
    let g = log_grid(1e-6, 1e-4, 12);
    let truth = [4.3, 2000.0];
    let f: Vec<f64> = g
        .iter()
        .map(|&x| ConnectivityLoss.eval(&truth, x))
        .collect();
    let opts = FitOptions::default();
    let fit = |rng: &mut Normal| {
        let d = synth(&f, &g, Noise::Absolute(0.005), rng);
        fit_connectivity_loss(&d.x, &d.y, d.err.as_deref(), &opts).unwrap()
    };
    let (all, _, per) = coverage(fit, &truth);
    println!("connectivity loss: inside 1 sigma {all:.3} {per:.3?}");
    assert!((0.60..=0.76).contains(&all), "{all}");
}

#[test]
fn connectivity_joint() {
    let us = [1e-4, 5e-4, 2e-3];
    let z0 = [4.1, 4.3, 4.6];
    let c_a = 0.3;
    let g = log_grid(1e-6, 1e-3, 10);
    let truth = [c_a, z0[0], z0[1], z0[2]];
    let fit = |rng: &mut Normal| {
        let curves: Vec<LabelledCurve> = us
            .iter()
            .zip(z0)
            .map(|(&u, z)| {
                let f: Vec<f64> = g.iter().map(|x| z - x * c_a / u).collect();
                LabelledCurve {
                    u,
                    data: synth(&f, &g, Noise::Absolute(0.005), rng),
                }
            })
            .collect();
        fit_connectivity_joint(&curves, &FitOptions::default()).unwrap()
    };
    let (all, _, per) = coverage(fit, &truth);
    println!("connectivity joint: inside 1 sigma {all:.3} {per:.3?}");
    assert!((0.60..=0.76).contains(&all), "{all}");
}

#[test]
fn fluidity_joint_shared_c() {
    let c = 2.0;
    let specs = [(1e-4, 5e-4, 8.0), (1e-3, 1.2e-3, 10.0), (1e-2, 3e-3, 12.0)];
    let x = log_grid(1e-6, 1e-1, 20);
    for sharing in [EtaSharing::PerCurve, EtaSharing::Shared] {
        let truth: Vec<f64> = match sharing {
            EtaSharing::PerCurve => [c]
                .into_iter()
                .chain(specs.iter().map(|s| s.1))
                .chain(specs.iter().map(|s| s.2))
                .collect(),
            EtaSharing::Shared => [c]
                .into_iter()
                .chain(specs.iter().map(|s| s.1))
                .chain([10.0])
                .collect(),
        };
        let fit = |rng: &mut Normal| {
            let curves: Vec<LabelledCurve> = specs
                .iter()
                .map(|&(u, sy, eta)| {
                    let eta = if sharing == EtaSharing::Shared {
                        10.0
                    } else {
                        eta
                    };
                    let f: Vec<f64> = x
                        .iter()
                        .map(|&g| Fluidity.eval(&[sy, c / u, eta], g))
                        .collect();
                    LabelledCurve {
                        u,
                        data: synth(&f, &x, Noise::Relative(0.03), rng),
                    }
                })
                .collect();
            fit_fluidity_joint(&curves, sharing, &FitOptions::default())
                .unwrap()
                .fit
        };
        let (all, chi, per) = coverage(fit, &truth);
        println!(
            "joint fluidity {sharing:?}: inside 1 sigma {all:.3} {per:.3?}, reduced chi2 {chi:.3}"
        );
        assert!((0.60..=0.76).contains(&all), "{sharing:?}: {all}");
    }
}

#[test]
fn coverage_check_can_fail() {
    // Reporting half the true errors must drop the coverage well below 0.60.
    let x = log_grid(1e-6, 1e-1, 25);
    let truth = [1e-3, 0.05, 0.45];
    let f: Vec<f64> = x.iter().map(|&g| HerschelBulkley.eval(&truth, g)).collect();
    let opts = FitOptions::default();
    let fit = |rng: &mut Normal| {
        let mut r = fit_curve(
            &HerschelBulkley,
            &synth(&f, &x, Noise::Relative(0.03), rng),
            &opts,
        )
        .unwrap();
        r.std_errors.iter_mut().for_each(|s| *s *= 0.5);
        r
    };
    let (all, _, _) = coverage(fit, &truth);
    assert!(all < 0.45, "{all}");
}
