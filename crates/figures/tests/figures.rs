//! The figures command on a fixture table: every figure from a complete
//! table, the skipped ones named for an incomplete one, no crash on an empty
//! one.
//!
//! `tests/data/fixture_table.csv` is made by [`fixture_rows`] below from the
//! formulas of the models plus seeded noise (regenerate it with
//! `cargo test -p rheodisk-figures --test main -- --ignored figures::regenerate_fixture`):
//! repulsive yield stress `A (phi - phi_J)` with `A = 0.4`, `phi_J = 0.843`;
//! `z_0 = 4 + 3.5 (phi - phi_J)^(1/2)` above jamming and `4 - 3 (phi_J - phi)^(1/2)`
//! below, plus `0.3 + 0.1 log10(u / 2e-5)` for `u > 0`; attractive yield stress
//! `0.5 u^(1/2) (z_0 - 4)^(3/2)`; the fluidity model with `tau = 0.5 / u`, a
//! Herschel-Bulkley term `0.3 gammadot^(1/2)` above jamming, Bagnold
//! `eta gammadot^2` with `eta = 0.01 / (phi_J - phi)^2` below; `z = z_0 -
//! gammadot c_a / u` with `c_a = 2e-3` (`z_0 - 20 gammadot` for `u = 0`);
//! 3 % Gaussian noise on `sigma` (and as its error), 0.005 on `z`.

use crate::common;
use common::Noise;
use rheo_models::curve::CurveModel;
use rheo_models::models::Fluidity;
use rheodisk_campaign::StatePoint;
use rheodisk_figures::{FIGURES, FITS_FILE, draw_figures};
use rheodisk_table::{TableRow, table};
use std::path::{Path, PathBuf};

const PHI_J: f64 = 0.843;
const C_A: f64 = 2e-3;

fn fixture_rows() -> Vec<TableRow> {
    let mut noise = Noise(20140505);
    let phis: [f64; 7] = [0.75, 0.80, 0.82, 0.85, 0.88, 0.90, 1.0];
    let us: [f64; 4] = [0.0, 2e-5, 2e-4, 2e-3];
    let rates: [f64; 7] = [1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5];
    let mut rows = Vec::new();
    for &phi in &phis {
        for &u in &us {
            let dphi = phi - PHI_J;
            let z_rep = if dphi > 0.0 {
                4.0 + 3.5 * dphi.sqrt()
            } else {
                4.0 - 3.0 * (-dphi).sqrt()
            };
            let z0 = if u > 0.0 {
                z_rep.max(4.0) + 0.3 + 0.1 * (u / 2e-5).log10()
            } else {
                z_rep
            };
            let sy_rep = if dphi > 0.0 { 0.4 * dphi } else { 0.0 };
            let sy_att = if u > 0.0 {
                0.5 * u.sqrt() * (z0 - 4.0).powf(1.5)
            } else {
                0.0
            };
            let mut previous: Option<String> = None;
            for &g in &rates {
                let mut sigma = sy_rep;
                if dphi > 0.0 {
                    sigma += 0.3 * g.sqrt();
                } else {
                    sigma += 0.01 / (dphi * dphi) * g * g;
                }
                if u > 0.0 {
                    sigma += Fluidity.eval(&[sy_att, 0.5 / u, 0.0], g);
                }
                let z = if u > 0.0 {
                    z0 - g * C_A / u
                } else {
                    z0 - 20.0 * g
                };
                let z = z.max(1.0);
                let sigma = sigma * (1.0 + 0.03 * noise.gauss());
                let z = z + 0.005 * noise.gauss();
                let p = StatePoint {
                    phi,
                    u,
                    gammadot: g,
                    n: 1000,
                    seed: 1,
                };
                rows.push(TableRow {
                    phi,
                    u,
                    gammadot: g,
                    n: 1000,
                    seed: 1,
                    sigma,
                    sigma_err: 0.03 * sigma,
                    sigma_kinetic: 0.01 * sigma,
                    sigma_conservative: 0.7 * sigma,
                    sigma_dissipative: 0.29 * sigma,
                    pressure: 10.0 * sigma,
                    pressure_err: 0.3 * sigma,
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
                    started_from: previous.clone().unwrap_or_else(|| "packing".into()),
                    steps: (10.0 * 1.0 / g).round() as u64,
                    id: p.id(),
                });
                previous = Some(p.id());
            }
        }
    }
    rows
}

fn fixture_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fixture_table.csv")
}

fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
#[ignore = "writes tests/data/fixture_table.csv"]
fn regenerate_fixture() {
    table::write(&fixture_path(), &fixture_rows()).unwrap();
}

#[test]
fn fixture_is_what_its_generator_makes() {
    let committed = table::read(&fixture_path()).unwrap();
    let made = fixture_rows();
    assert_eq!(committed.len(), made.len());
    for (a, b) in committed.iter().zip(&made) {
        assert_eq!(a.id, b.id);
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * x.abs().max(y.abs());
        assert!(close(a.sigma, b.sigma) && close(a.z, b.z), "{a:?} vs {b:?}");
    }
}

#[test]
fn every_figure_from_the_fixture_table() {
    let rows = table::read(&fixture_path()).unwrap();
    let out = out_dir("figures-fixture");
    let report = draw_figures(&rows, &out).unwrap();
    let skipped: Vec<String> = report
        .skipped
        .iter()
        .map(|s| format!("{}: {}", s.name, s.reason))
        .collect();
    assert!(skipped.is_empty(), "skipped: {skipped:?}");
    assert_eq!(report.drawn.len(), FIGURES.len());
    for name in FIGURES {
        for ext in ["png", "svg"] {
            let f = out.join(format!("{name}.{ext}"));
            let len = std::fs::metadata(&f).map(|m| m.len()).unwrap_or(0);
            assert!(len > 1000, "{} has {len} bytes", f.display());
        }
    }
    let png = std::fs::read(out.join("fig1a_flow_curves_fixed_phi.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let svg = std::fs::read_to_string(out.join("fig2_yield_stress.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("packing fraction"));

    let fits: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join(FITS_FILE)).unwrap()).unwrap();
    for name in FIGURES {
        assert!(fits.get(name).is_some(), "fits.json lacks {name}");
        assert!(
            fits[name].get("skipped").is_none(),
            "{name}: {}",
            fits[name]
        );
    }
    // The fits recover the generator's parameters.
    let law = &fits["fig2_yield_stress"]["repulsive_law"];
    assert_eq!(law["fitted_on_u"], 0.0);
    let phi_j = law["params"]["phi_J"].as_f64().unwrap();
    let alpha = law["params"]["alpha"].as_f64().unwrap();
    assert!((phi_j - PHI_J).abs() < 0.02, "phi_J = {phi_j}");
    assert!((alpha - 1.0).abs() < 0.35, "alpha = {alpha}");
    let zeta = fits["fig3c_z0_vs_phi"]["contact_law"]["fit"]["params"]["zeta_0"]
        .as_f64()
        .unwrap();
    assert!((zeta - 3.5).abs() < 0.7, "zeta_0 = {zeta}");
    let c_a = fits["fig4b_connectivity_collapse"]["c_a"].as_f64().unwrap();
    assert!((c_a / C_A - 1.0).abs() < 0.3, "c_a = {c_a}");
    let curves = fits["fig1a_flow_curves_fixed_phi"]["curves"]
        .as_array()
        .unwrap();
    assert_eq!(curves.len(), 4, "one curve per u at phi = 0.82");
    let u2e4 = curves.iter().find(|c| c["u"] == 2e-4).unwrap();
    let tau = u2e4["fluidity"]["params"]["tau"].as_f64().unwrap();
    assert!((tau / 2500.0 - 1.0).abs() < 0.5, "tau = {tau}");
    assert!(u2e4["herschel_bulkley"]["params"]["sigma_y"].is_number());
    assert!(curves[0]["bagnold"]["params"]["eta"].as_f64().unwrap() > 0.0);
}

#[test]
fn an_incomplete_table_names_the_skipped_figures() {
    let rows: Vec<TableRow> = table::read(&fixture_path())
        .unwrap()
        .into_iter()
        .filter(|r| r.phi == 0.82 && (r.u == 0.0 || r.u == 2e-4) && r.gammadot >= 1e-4)
        .collect();
    let out = out_dir("figures-incomplete");
    let report = draw_figures(&rows, &out).unwrap();
    let drawn: Vec<&str> = report.drawn.iter().map(|d| d.name).collect();
    assert_eq!(drawn, ["fig1a_flow_curves_fixed_phi", "fig3a_z_fixed_phi"]);
    let skipped: Vec<&str> = report.skipped.iter().map(|s| s.name).collect();
    assert_eq!(skipped.len(), 6, "{skipped:?}");
    let reason = |name: &str| {
        report
            .skipped
            .iter()
            .find(|s| s.name == name)
            .unwrap()
            .reason
            .clone()
    };
    assert!(reason("fig2_yield_stress").contains("3 or more values of phi"));
    assert!(reason("fig1b_flow_curves_fixed_u").contains("values of phi at one u"));
    assert!(reason("fig4b_connectivity_collapse").contains("u > 0"));
    for s in &report.skipped {
        assert!(!s.reason.contains('\n'), "one line: {}", s.reason);
        assert!(!out.join(format!("{}.png", s.name)).exists());
    }
    let fits: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join(FITS_FILE)).unwrap()).unwrap();
    assert!(fits["fig2_yield_stress"]["skipped"].is_string());
}

#[test]
fn rows_a_flow_curve_cannot_hold_are_dropped_one_line_each() {
    let mut rows: Vec<TableRow> = table::read(&fixture_path())
        .unwrap()
        .into_iter()
        .filter(|r| r.phi == 0.82 && r.u == 2e-4)
        .collect();
    let n = rows.len();
    rows[0].sigma = -1e-3;
    rows[1].sigma = f64::NAN;
    rows[2].z = f64::INFINITY;
    let (a, b, c) = (rows[0].id.clone(), rows[1].id.clone(), rows[2].id.clone());
    let report = draw_figures(&rows, &out_dir("figures-dropped")).unwrap();
    let dropped: Vec<&String> = report
        .notes
        .iter()
        .filter(|l| l.starts_with("dropped row"))
        .collect();
    assert_eq!(dropped.len(), 3, "{:?}", report.notes);
    assert!(dropped[0].contains(&a) && dropped[0].contains("sigma = -0.001"));
    assert!(dropped[1].contains(&b) && dropped[1].contains("sigma = NaN"));
    assert!(dropped[2].contains(&c) && dropped[2].contains("z = inf"));
    assert!(report.notes[0].starts_with(&format!("{} rows", n - 3)));
}

#[test]
fn an_empty_table_skips_everything_without_a_crash() {
    let out = out_dir("figures-empty");
    let report = draw_figures(&[], &out).unwrap();
    assert!(report.drawn.is_empty());
    assert_eq!(report.skipped.len(), FIGURES.len());
    assert!(out.join(FITS_FILE).exists());
}
