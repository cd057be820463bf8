//! The validation analysis on tables made from the study's laws with known
//! constants and Gaussian noise of known size: over many noise draws, the
//! error each number of `validation.json` quotes covers the true value about
//! 68 % of the time, and the numbers are unbiased.
//!
//! The tables hold what `paper-validate` measures, with the laws the
//! analysis assumes:
//! - `u = 0`: `sigma_y = A (phi - phi_J)^alpha` above jamming with a plateau
//!   (`sigma = sigma_y (1 + gammadot / 1e-2)`, so the lowest rate 1e-6 is
//!   the plateau to 1e-4), Bagnold `0.01 gammadot^2 / (phi_J - phi)^2`
//!   below; `z = 4 + zeta_0 (phi - phi_J)^(1/2)` above jamming, 3 below;
//! - `phi = 0.82`, `u = 2e-5 ... 2e-4`: `z = 4 - gammadot c_a / u` (the linear
//!   law) down to the rate 1e-8, where it is 4 to within 2.5e-4 (a lowest
//!   rate with a drop delta there biases ln tau_a by about -delta / D, see
//!   rheo_models::connectivity).
//!
//! Noise: 2 % on `sigma` (its error), 0.005 on `z` (its error).

use crate::common;
use common::Noise;
use rheodisk_campaign::StatePoint;
use rheodisk_figures::analyse;
use rheodisk_table::TableRow;
use serde_json::Value;

const PHI_J: f64 = 0.843;
const ALPHA: f64 = 1.04;
const A: f64 = 0.05;
const ZETA_0: f64 = 3.78;
const C_A: f64 = 0.5;
const DRAWS: u64 = 60;

fn row(phi: f64, u: f64, gammadot: f64, sigma: f64, z: f64) -> TableRow {
    let p = StatePoint {
        phi,
        u,
        gammadot,
        n: 1000,
        seed: 1,
    };
    TableRow {
        phi,
        u,
        gammadot,
        n: 1000,
        seed: 1,
        sigma,
        sigma_err: 0.02 * sigma,
        sigma_kinetic: 0.01 * sigma,
        sigma_conservative: 0.7 * sigma,
        sigma_dissipative: 0.29 * sigma,
        pressure: 10.0 * sigma,
        pressure_err: 0.2 * sigma,
        z,
        z_err: 0.005,
        z_contact: z - 0.3,
        z_contact_err: 0.005,
        strain_start: 0.5,
        strain_end: 1.0,
        energy_balance: 1.0,
        slow_fraction: None,
        slow_fraction_err: None,
        rate_ratio: None,
        energy_ledger_closed: None,
        energy_ledger_err: None,
        wall_seconds: 1.0,
        started_from: "packing".into(),
        steps: 1000,
        id: p.id(),
    }
}

fn table(draw: u64) -> Vec<TableRow> {
    let mut noise = Noise(0x5EED_0000 + draw);
    let mut rows = Vec::new();
    for phi in [0.80, 0.82, 0.85, 0.86, 0.88, 0.90, 0.93, 0.96, 1.0] {
        let dphi: f64 = phi - PHI_J;
        for g in [1e-6, 1e-5, 1e-4, 1e-3] {
            let (sigma, z) = if dphi > 0.0 {
                (
                    A * dphi.powf(ALPHA) * (1.0 + g / 1e-2),
                    4.0 + ZETA_0 * dphi.sqrt(),
                )
            } else {
                (0.01 * g * g / (dphi * dphi), 3.0)
            };
            rows.push(row(
                phi,
                0.0,
                g,
                sigma * (1.0 + 0.02 * noise.gauss()),
                z + 0.005 * noise.gauss(),
            ));
        }
    }
    for u in [2e-5, 5e-5, 1e-4, 2e-4] {
        for g in [1e-8, 1e-6, 3e-6, 1e-5, 3e-5, 1e-4, 3e-4, 1e-3] {
            let z = (4.0 - g * C_A / u).max(2.0);
            let sigma = 1e-5 * (1.0 + g / 1e-3);
            rows.push(row(
                0.82,
                u,
                g,
                sigma * (1.0 + 0.02 * noise.gauss()),
                z + 0.005 * noise.gauss(),
            ));
        }
    }
    rows
}

/// `(value, error)` of a validation row (the scaled error when flagged).
fn measured(v: &Value, key: &str) -> (f64, f64) {
    let r = v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["key"] == key)
        .unwrap_or_else(|| panic!("no row {key}"));
    let value = r["value"]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} not measured: {}", r["how"]));
    let err = r["error_scaled"]
        .as_f64()
        .or(r["error"].as_f64())
        .unwrap_or_else(|| panic!("{key}: no error"));
    (value, err)
}

#[test]
fn quoted_errors_cover_the_true_values_about_68_percent_of_the_time() {
    let truths = [
        ("phi_J", PHI_J),
        ("alpha", ALPHA),
        ("zeta_0", ZETA_0),
        ("phi_J_contacts", PHI_J),
        ("c_a", C_A),
    ];
    let mut pulls: Vec<Vec<f64>> = vec![Vec::new(); truths.len()];
    for draw in 0..DRAWS {
        let a = analyse(&table(draw));
        for (k, (key, truth)) in truths.iter().enumerate() {
            let (v, e) = measured(&a.validation, key);
            pulls[k].push((v - truth) / e);
        }
    }
    for (k, (key, _)) in truths.iter().enumerate() {
        let p = &pulls[k];
        let n = p.len() as f64;
        let covered = p.iter().filter(|x| x.abs() <= 1.0).count() as f64 / n;
        let mean = p.iter().sum::<f64>() / n;
        let rms = (p.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
        // 60 draws: the coverage has a standard deviation of 0.06 about
        // 0.683, and the mean pull one of 0.13 about 0.
        assert!(
            (0.50..=0.86).contains(&covered),
            "{key}: coverage {covered:.2} (mean pull {mean:+.2}, rms {rms:.2})"
        );
        assert!(
            mean.abs() < 0.45,
            "{key}: biased, mean pull {mean:+.2} (coverage {covered:.2})"
        );
    }
}

/// The same analysis on a table whose quoted errors are too small by a
/// factor 3 (noise 3 times the error): the coverage test above would fail.
#[test]
fn errors_that_are_too_small_are_caught_by_the_coverage() {
    let mut covered = 0;
    for draw in 0..20 {
        let mut rows = table(draw);
        for r in &mut rows {
            r.sigma_err /= 3.0;
            r.z_err /= 3.0;
        }
        let a = analyse(&rows);
        let (v, e) = measured(&a.validation, "phi_J");
        // The fit's chi2_r rises to about 9, under the flag of 10: the
        // error stays unscaled and too small.
        covered += usize::from((v - PHI_J).abs() <= e);
    }
    assert!(
        covered <= 11,
        "{covered} of 20 covered with errors 3x too small"
    );
}
