//! The connectivity collapse fits only where the law applies: synthetic
//! weak-attraction curves that follow `z_0 - z = gammadot c_a / u` and then
//! level off, plus a strong-attraction curve that follows another law.

use crate::common;

use common::Normal;
use rheo_models::connectivity::{
    ConnectivityRow, ConnectivityRule, LINEAR_FRACTION, U_WEAK, fit_connectivity_collapse,
    select_connectivity,
};
use rheo_models::curve::{CurveData, FitOptions};
use rheo_models::joint::LabelledCurve;
use rheo_models::lsq::LmOptions;
use rheo_models::scaling::fit_connectivity_joint;

const C_A: f64 = 0.5;
const Z0: f64 = 4.2;
const RATES: [f64; 8] = [3e-6, 1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2];
const WEAK: [f64; 4] = [2e-5, 5e-5, 1e-4, 2e-4];
const STRONG: f64 = 2e-2;
const Z_ERR: f64 = 0.01;

/// The loss of contacts: linear, levelling off sharply at 2.1.
fn loss(x: f64) -> f64 {
    x / (1.0 + (x / 2.1).powi(8)).powf(1.0 / 8.0)
}

fn rows() -> Vec<ConnectivityRow> {
    let mut rng = Normal::new(42);
    let mut rows = Vec::new();
    for &u in WEAK.iter().chain([STRONG].iter()) {
        for &g in &RATES {
            for _ in 0..3 {
                let (z0, z) = if u == STRONG {
                    (4.5, 4.5 - 0.3 * (g / 1e-5).powf(0.3))
                } else {
                    (Z0, Z0 - loss(g * C_A / u))
                };
                rows.push(ConnectivityRow {
                    phi: 0.82,
                    u,
                    gammadot: g,
                    z: z + Z_ERR * rng.sample(),
                    z_err: Z_ERR,
                    z0,
                });
            }
        }
    }
    rows
}

#[test]
fn the_rule_picks_weak_attraction_and_the_linear_part() {
    let rows = rows();
    let sel = select_connectivity(&rows, &ConnectivityRule::default());
    assert_eq!(sel.len(), 5);
    // Expected from the law: the rates with gammadot c_a / u below about
    // LINEAR_FRACTION z_0 = 1.05 (u = 2e-4: x up to 0.75; 1e-4: 0.5;
    // 5e-5: 1.0; 2e-5: 0.75), three seeds each.
    for (s, rates) in sel.iter().zip([3, 4, 4, 5]) {
        assert_eq!(s.used.len(), 3 * rates, "u = {}: {:?}", s.u, s.note);
        let top = s.used.iter().map(|&i| rows[i].gammadot).fold(0.0, f64::max);
        assert_eq!(top, RATES[rates - 1]);
        assert!(
            s.used
                .iter()
                .all(|&i| (rows[i].z0 - rows[i].z) / rows[i].z0 <= LINEAR_FRACTION + 0.01)
        );
        assert!(s.note.as_deref().unwrap().contains("left out"));
    }
    assert_eq!(sel[4].u, STRONG);
    assert!(sel[4].used.is_empty());
    assert!(
        sel[4]
            .note
            .as_deref()
            .unwrap()
            .contains("not weak attraction")
    );
    const { assert!(STRONG > U_WEAK) };
}

#[test]
fn c_a_is_recovered_within_its_error_with_its_range_of_validity() {
    let rows = rows();
    let f = fit_connectivity_collapse(&rows, &ConnectivityRule::default(), &LmOptions::default())
        .unwrap();
    let err = f.c_a_err.unwrap();
    assert!((f.c_a - C_A).abs() < 2.0 * err, "c_a = {} +- {err}", f.c_a);
    assert!(err < 0.02 * C_A, "{err}");
    assert!(f.report.flags.is_empty(), "{:?}", f.report.flags);
    assert_eq!(f.u_range, [2e-5, 2e-4]);
    assert!(
        f.x_range[0] > 0.007 && f.x_range[0] < 0.008,
        "{:?}",
        f.x_range
    );
    assert!(f.x_range[1] > 0.9 && f.x_range[1] < 1.1, "{:?}", f.x_range);
    assert_eq!(f.curves.len(), 4);
    for c in &f.curves {
        assert!((c.z0 - Z0).abs() < 4.0 * c.z0_err, "{c:?}");
        assert!((c.tau_a - f.c_a / c.u).abs() < 1e-12 * c.tau_a);
    }
    let json = serde_json::to_value(&f).unwrap();
    assert!(
        json["c_a"].is_number() && json["u_range"].is_array() && json["rule"]["u_max"] == U_WEAK
    );
    // Every point, strong attraction and saturation included, gives a
    // c_a far off and a terrible fit: what the rule is for.
    let all: Vec<LabelledCurve> = WEAK
        .iter()
        .chain([STRONG].iter())
        .map(|&u| {
            let r: Vec<&ConnectivityRow> = rows.iter().filter(|r| r.u == u).collect();
            LabelledCurve {
                u,
                data: CurveData::new(
                    r.iter().map(|r| r.gammadot).collect(),
                    r.iter().map(|r| r.z).collect(),
                    Some(vec![Z_ERR; r.len()]),
                )
                .unwrap(),
            }
        })
        .collect();
    let naive = fit_connectivity_joint(&all, &FitOptions::default()).unwrap();
    assert!(
        (naive.params[0] - C_A).abs() > 10.0 * err && naive.reduced_chi2 > 100.0,
        "{naive:?}"
    );
}

#[test]
fn no_curve_passing_the_rule_is_an_error() {
    let strong: Vec<ConnectivityRow> = rows().into_iter().filter(|r| r.u == STRONG).collect();
    assert!(
        fit_connectivity_collapse(&strong, &ConnectivityRule::default(), &LmOptions::default())
            .is_err()
    );
}
