//! Flow-curve models `sigma(gammadot)`.
//!
//! Units: the models are unit-agnostic; below, `[sigma]` is the unit of
//! stress (in the rheodisk simulations `k / d` in 2D, with `k` the contact
//! stiffness and `d` the diameter) and `[t]` the unit of time (so a rate is
//! `1/[t]`). All models require `gammadot > 0`.
//!
//! Sign convention: stresses and rates are the magnitudes of the shear
//! stress and shear rate of steady simple shear (both positive).
//!
//! Literature: the yield-stress models are textbook (Herschel and Bulkley
//! 1926; Bingham 1922); Bagnold scaling `sigma ~ gammadot^2` is that of
//! inertial (or dissipative-particle) repulsive suspensions below jamming;
//! the fluidity model and its use for attractive soft disks are from
//! M. Irani, P. Chaudhuri and C. Heussinger, "Impact of attractive
//! interactions on the rheology of dense athermal particles",
//! Phys. Rev. Lett. 112, 188303 (2014) (Eq. 3 there).

use crate::curve::{CurveData, CurveModel, log_grid, nonneg_linear_fit, start_weights};
use crate::error::{ModelError, Result};
use crate::lambert::{w0_over_x, w0_over_x_derivative};
use crate::lsq::Bound;

/// Names accepted by [`model_by_name`].
pub const MODEL_NAMES: &[&str] = &[
    "herschel-bulkley",
    "bingham",
    "power-law",
    "bagnold",
    "fluidity",
];

/// The flow model called `name` (one of [`MODEL_NAMES`]; also `hb`,
/// `herschel_bulkley`, `powerlaw`, `power_law`).
///
/// # Errors
/// [`ModelError::UnknownModel`] listing the allowed names.
///
/// ```
/// let m = rheo_models::models::model_by_name("hb").unwrap();
/// assert_eq!(m.name(), "herschel-bulkley");
/// assert!(rheo_models::models::model_by_name("maxwell").is_err());
/// ```
pub fn model_by_name(name: &str) -> Result<Box<dyn CurveModel>> {
    match name.to_ascii_lowercase().replace('_', "-").as_str() {
        "herschel-bulkley" | "hb" => Ok(Box::new(HerschelBulkley)),
        "bingham" => Ok(Box::new(Bingham)),
        "power-law" | "powerlaw" => Ok(Box::new(PowerLaw)),
        "bagnold" => Ok(Box::new(Bagnold)),
        "fluidity" => Ok(Box::new(Fluidity)),
        _ => Err(ModelError::UnknownModel {
            name: name.to_string(),
            allowed: MODEL_NAMES,
        }),
    }
}

/// Exponent grid for starting values of power-law-type models.
fn exponent_grid() -> Vec<f64> {
    (1..=60).map(|i| i as f64 * 0.04).collect()
}

/// Herschel-Bulkley: `sigma = sigma_y + k gammadot^n`.
///
/// Parameters: `sigma_y` (yield stress, `[sigma]`, `>= 0`), `k`
/// (consistency, `[sigma] [t]^n`, `>= 0`), `n` (flow index, dimensionless,
/// `>= 0`; `n < 1` shear thinning).
///
/// ```
/// use rheo_models::curve::CurveModel;
/// use rheo_models::models::HerschelBulkley;
/// // sigma_y = 1e-3, k = 0.1, n = 0.5 at gammadot = 1e-4: 1e-3 + 0.1 * 1e-2.
/// let s = HerschelBulkley.eval(&[1e-3, 0.1, 0.5], 1e-4);
/// assert!((s - 2e-3).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HerschelBulkley;

impl CurveModel for HerschelBulkley {
    fn name(&self) -> &'static str {
        "herschel-bulkley"
    }
    fn param_names(&self) -> &'static [&'static str] {
        &["sigma_y", "k", "n"]
    }
    fn eval(&self, p: &[f64], x: f64) -> f64 {
        p[0] + p[1] * x.powf(p[2])
    }
    fn gradient(&self, p: &[f64], x: f64, g: &mut [f64]) {
        let xn = x.powf(p[2]);
        g[0] = 1.0;
        g[1] = xn;
        g[2] = p[1] * xn * x.ln();
    }
    fn bounds(&self) -> Vec<Bound> {
        vec![Bound::NON_NEGATIVE; 3]
    }
    fn initial_guess(&self, data: &CurveData) -> Vec<f64> {
        let w = start_weights(data);
        let ones = vec![1.0; data.len()];
        exponent_grid()
            .into_iter()
            .map(|n| {
                let b: Vec<f64> = data.x.iter().map(|x| x.powf(n)).collect();
                let (c, s) = nonneg_linear_fit(&[&ones, &b], &data.y, &w);
                (vec![c[0], c[1].max(f64::MIN_POSITIVE), n], s)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("grid")
            .0
    }
}

/// Bingham: `sigma = sigma_y + eta gammadot`.
///
/// Parameters: `sigma_y` (yield stress, `[sigma]`, `>= 0`), `eta`
/// (plastic viscosity, `[sigma] [t]`, `>= 0`).
///
/// ```
/// use rheo_models::curve::CurveModel;
/// use rheo_models::models::Bingham;
/// assert_eq!(Bingham.eval(&[1.0, 2.0], 0.5), 2.0);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Bingham;

impl CurveModel for Bingham {
    fn name(&self) -> &'static str {
        "bingham"
    }
    fn param_names(&self) -> &'static [&'static str] {
        &["sigma_y", "eta"]
    }
    fn eval(&self, p: &[f64], x: f64) -> f64 {
        p[0] + p[1] * x
    }
    fn gradient(&self, _p: &[f64], x: f64, g: &mut [f64]) {
        g[0] = 1.0;
        g[1] = x;
    }
    fn bounds(&self) -> Vec<Bound> {
        vec![Bound::NON_NEGATIVE; 2]
    }
    fn initial_guess(&self, data: &CurveData) -> Vec<f64> {
        let w = start_weights(data);
        let ones = vec![1.0; data.len()];
        let (c, _) = nonneg_linear_fit(&[&ones, &data.x], &data.y, &w);
        vec![c[0], c[1].max(f64::MIN_POSITIVE)]
    }
}

/// Power law (Ostwald-de Waele): `sigma = k gammadot^n`.
///
/// Parameters: `k` (consistency, `[sigma] [t]^n`, `>= 0`), `n` (flow index,
/// dimensionless, free).
///
/// ```
/// use rheo_models::curve::CurveModel;
/// use rheo_models::models::PowerLaw;
/// assert!((PowerLaw.eval(&[2.0, 0.5], 0.25) - 1.0).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PowerLaw;

impl CurveModel for PowerLaw {
    fn name(&self) -> &'static str {
        "power-law"
    }
    fn param_names(&self) -> &'static [&'static str] {
        &["k", "n"]
    }
    fn eval(&self, p: &[f64], x: f64) -> f64 {
        p[0] * x.powf(p[1])
    }
    fn gradient(&self, p: &[f64], x: f64, g: &mut [f64]) {
        let xn = x.powf(p[1]);
        g[0] = xn;
        g[1] = p[0] * xn * x.ln();
    }
    fn bounds(&self) -> Vec<Bound> {
        vec![Bound::NON_NEGATIVE, Bound::FREE]
    }
    fn initial_guess(&self, data: &CurveData) -> Vec<f64> {
        let w = start_weights(data);
        exponent_grid()
            .into_iter()
            .map(|n| {
                let b: Vec<f64> = data.x.iter().map(|x| x.powf(n)).collect();
                let (c, s) = nonneg_linear_fit(&[&b], &data.y, &w);
                (vec![c[0].max(f64::MIN_POSITIVE), n], s)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("grid")
            .0
    }
}

/// Bagnold: `sigma = eta gammadot^2`.
///
/// Parameter: `eta` (Bagnold coefficient, `[sigma] [t]^2`, `>= 0`).
/// The flow of repulsive dissipative disks below jamming.
///
/// ```
/// use rheo_models::curve::CurveModel;
/// use rheo_models::models::Bagnold;
/// assert_eq!(Bagnold.eval(&[3.0], 0.5), 0.75);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Bagnold;

impl CurveModel for Bagnold {
    fn name(&self) -> &'static str {
        "bagnold"
    }
    fn param_names(&self) -> &'static [&'static str] {
        &["eta"]
    }
    fn eval(&self, p: &[f64], x: f64) -> f64 {
        p[0] * x * x
    }
    fn gradient(&self, _p: &[f64], x: f64, g: &mut [f64]) {
        g[0] = x * x;
    }
    fn bounds(&self) -> Vec<Bound> {
        vec![Bound::NON_NEGATIVE]
    }
    fn initial_guess(&self, data: &CurveData) -> Vec<f64> {
        let w = start_weights(data);
        let b: Vec<f64> = data.x.iter().map(|x| x * x).collect();
        let (c, _) = nonneg_linear_fit(&[&b], &data.y, &w);
        vec![c[0].max(f64::MIN_POSITIVE)]
    }
}

/// Fluidity model (Irani, Chaudhuri, Heussinger, PRL 112, 188303 (2014),
/// Eq. 3):
///
/// `sigma = sigma_y W(gammadot tau) / (gammadot tau) + eta gammadot^2`,
///
/// `W` the principal branch of Lambert W. The first term falls from
/// `sigma_y` at `gammadot tau << 1` like `ln(gammadot tau) / (gammadot tau)`
/// (the attractive network is broken up by the flow), the second is the
/// Bagnold stress of the repulsive particles; together they can make the
/// flow curve non-monotonic. It is the steady state of the time-dependent
/// model in [`crate::ode`].
///
/// Parameters: `sigma_y` (yield stress, `[sigma]`, `>= 0`), `tau`
/// (restructuring time, `[t]`, `>= 0`; in the study `tau = c / u` with
/// `u` the attraction range, see [`crate::joint`]), `eta` (Bagnold
/// coefficient, `[sigma] [t]^2`, `>= 0`).
///
/// ```
/// use rheo_models::curve::CurveModel;
/// use rheo_models::models::Fluidity;
/// // At gammadot tau = e, W = 1: sigma = sigma_y / e + eta gammadot^2.
/// let (sy, tau, eta) = (1e-3, 1e4, 10.0);
/// let g = std::f64::consts::E / tau;
/// let s = Fluidity.eval(&[sy, tau, eta], g);
/// assert!((s - (sy / std::f64::consts::E + eta * g * g)).abs() < 1e-18);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Fluidity;

impl CurveModel for Fluidity {
    fn name(&self) -> &'static str {
        "fluidity"
    }
    fn param_names(&self) -> &'static [&'static str] {
        &["sigma_y", "tau", "eta"]
    }
    fn eval(&self, p: &[f64], x: f64) -> f64 {
        p[0] * w0_over_x(x * p[1]) + p[2] * x * x
    }
    fn gradient(&self, p: &[f64], x: f64, g: &mut [f64]) {
        let xt = x * p[1];
        g[0] = w0_over_x(xt);
        g[1] = p[0] * x * w0_over_x_derivative(xt);
        g[2] = x * x;
    }
    fn bounds(&self) -> Vec<Bound> {
        vec![Bound::NON_NEGATIVE; 3]
    }
    fn initial_guess(&self, data: &CurveData) -> Vec<f64> {
        let w = start_weights(data);
        let (lo, hi) = data
            .x
            .iter()
            .fold((f64::INFINITY, 0.0_f64), |(a, b), &x| (a.min(x), b.max(x)));
        let sq: Vec<f64> = data.x.iter().map(|x| x * x).collect();
        log_grid(1e-2 / hi, 1e3 / lo, 121)
            .into_iter()
            .map(|tau| {
                let b: Vec<f64> = data.x.iter().map(|x| w0_over_x(x * tau)).collect();
                let (c, s) = nonneg_linear_fit(&[&b, &sq], &data.y, &w);
                (vec![c[0], tau, c[1]], s)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("grid")
            .0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_gradient(m: &dyn CurveModel, p: &[f64], x: f64) {
        let mut g = vec![0.0; p.len()];
        m.gradient(p, x, &mut g);
        for j in 0..p.len() {
            let h = 1e-6 * p[j].abs().max(1e-12);
            let mut q = p.to_vec();
            q[j] = p[j] + h;
            let fp = m.eval(&q, x);
            q[j] = p[j] - h;
            let fm = m.eval(&q, x);
            let fd = (fp - fm) / (2.0 * h);
            // Rounding of f over the step h bounds what the difference can show.
            let tol = 1e-6 * (fd.abs() + g[j].abs()) + 1e-13 * m.eval(p, x).abs() / h;
            assert!(
                (g[j] - fd).abs() < tol,
                "{} p{j}: {} vs {fd}",
                m.name(),
                g[j]
            );
        }
    }

    #[test]
    fn analytic_gradients_match_finite_differences() {
        for x in [1e-6, 3e-4, 1e-2, 0.5] {
            check_gradient(&HerschelBulkley, &[1e-3, 0.2, 0.4], x);
            check_gradient(&Bingham, &[1e-3, 0.2], x);
            check_gradient(&PowerLaw, &[0.2, 0.4], x);
            check_gradient(&Bagnold, &[5.0], x);
            check_gradient(&Fluidity, &[1e-3, 1e4, 10.0], x);
            check_gradient(&Fluidity, &[1e-3, 1e-3, 10.0], x);
        }
    }

    #[test]
    fn names_round_trip() {
        for name in MODEL_NAMES {
            assert_eq!(model_by_name(name).unwrap().name(), *name);
        }
        match model_by_name("nope") {
            Err(ModelError::UnknownModel { name, allowed }) => {
                assert_eq!(name, "nope");
                assert_eq!(allowed, MODEL_NAMES);
            }
            Err(e) => panic!("{e}"),
            Ok(_) => panic!("found"),
        }
    }
}
