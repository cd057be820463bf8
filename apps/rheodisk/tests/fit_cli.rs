//! `rheodisk fit` for scripts and humans: the same parameters as the
//! library path `rheodisk figures` calls, `--fix`, `--start`, `--bound`,
//! `--joint`, `--json`, the report's sections, residuals in
//! `fit_curve.csv`, and bad option values (exit code 1, the option named).

use rheo_models::curve::{CurveModel, log_grid};
use rheo_models::flow_fit::{FlowFitOptions, FlowPoint, fit_flow_curve};
use rheo_models::models::{Fluidity, HerschelBulkley};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_rheodisk");

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rheodisk-fit-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Deterministic scatter of a few per cent, different for every seed and
/// rate.
fn noise(i: usize, seed: usize) -> f64 {
    1.0 + 0.01 * (((i * 7 + seed * 3) % 5) as f64 - 2.0)
}

/// Herschel-Bulkley `1e-3 + 0.2 gammadot^0.5`, 12 rates x 3 seeds, 2 %
/// errors: a campaign-table-like CSV and the same points for the library.
fn hb_table(dir: &Path) -> (PathBuf, Vec<FlowPoint>) {
    let mut text = String::from("phi,u,gammadot,seed,sigma,sigma_err\n");
    let mut pts = Vec::new();
    for (i, g) in log_grid(1e-5, 1e-1, 12).into_iter().enumerate() {
        let s = HerschelBulkley.eval(&[1e-3, 0.2, 0.5], g);
        for seed in 1..=3 {
            let y = s * noise(i, seed);
            text.push_str(&format!("0.9,0,{g:e},{seed},{y:e},{:e}\n", 0.02 * s));
            // What the CLI reads back from the text.
            let g: f64 = format!("{g:e}").parse().unwrap();
            let y: f64 = format!("{y:e}").parse().unwrap();
            let e: f64 = format!("{:e}", 0.02 * s).parse().unwrap();
            pts.push(FlowPoint {
                gammadot: g,
                sigma: y,
                err: Some(e),
                seed: Some(seed as u64),
            });
        }
    }
    let path = dir.join("hb.csv");
    std::fs::write(&path, text).unwrap();
    (path, pts)
}

/// Two fluidity curves at phi = 0.82, u = 2e-4 and 2e-3, `c = 0.5`, shared
/// `eta = 0.05`, plus a u = 0 curve that `--joint` leaves out.
fn fluidity_table(dir: &Path) -> PathBuf {
    let mut text = String::from("phi,u,gammadot,seed,sigma,sigma_err\n");
    for (u, sy) in [(2e-4, 1e-3), (2e-3, 4e-3)] {
        for (i, g) in log_grid(1e-6, 1e-1, 14).into_iter().enumerate() {
            let s = Fluidity.eval(&[sy, 0.5 / u, 0.05], g);
            for seed in 1..=3 {
                text.push_str(&format!(
                    "0.82,{u:e},{g:e},{seed},{:e},{:e}\n",
                    s * noise(i, seed),
                    0.01 * s
                ));
            }
        }
    }
    for g in log_grid(1e-4, 1e-1, 5) {
        text.push_str(&format!(
            "0.82,0,{g:e},1,{:e},{:e}\n",
            0.05 * g * g,
            0.001 * g * g
        ));
    }
    let path = dir.join("table.csv");
    std::fs::write(&path, text).unwrap();
    path
}

fn fit(args: &[&str]) -> Output {
    Command::new(BIN).arg("fit").args(args).output().unwrap()
}

fn ok_json(args: &[&str]) -> Value {
    let mut a = args.to_vec();
    a.push("--json");
    let out = fit(&a);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("--json prints only JSON on stdout")
}

fn param<'a>(json: &'a Value, name: &str) -> &'a Value {
    json["report"]["params"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == name)
        .unwrap()
}

#[test]
fn fit_gives_the_parameters_of_the_shared_library_path() {
    let dir = scratch("same");
    let (file, pts) = hb_table(&dir);
    let json = ok_json(&[file.to_str().unwrap(), "--model", "hb"]);
    assert_eq!(json["residual"], "log");
    assert_eq!(json["seed_treatment"], "average");
    assert_eq!(json["errors_used"], true);
    let lib = fit_flow_curve(&HerschelBulkley, &pts, &FlowFitOptions::default()).unwrap();
    let cli: Vec<f64> = json["fit"]["params"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for (a, b) in cli.iter().zip(&lib.fit.params) {
        assert!((a - b).abs() <= 1e-9 * b.abs(), "{a} vs {b}");
    }
    assert_eq!(
        json["report"]["information"]["aic_kind"],
        "chi2 + 2k (known errors)"
    );
    assert!(json["report"]["information"]["aic_lmfit"].is_number());
    // The other options are recorded as such.
    let raw = ok_json(&[
        file.to_str().unwrap(),
        "--model",
        "hb",
        "--residual",
        "absolute",
        "--seeds",
        "raw",
    ]);
    assert_eq!(
        (raw["residual"].as_str(), raw["seed_treatment"].as_str()),
        (Some("absolute"), Some("raw"))
    );
    assert_eq!(raw["points"]["data"]["x"].as_array().unwrap().len(), 36);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn report_has_lmfit_sections_and_fit_curve_csv_has_residuals() {
    let dir = scratch("report");
    let (file, _) = hb_table(&dir);
    let out_dir = dir.join("out");
    let out = fit(&[
        file.to_str().unwrap(),
        "--model",
        "hb",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for s in [
        "[[Model]]",
        "[[Fit Statistics]]",
        "reduced chi-square",
        "Akaike info crit",
        "AIC/BIC kind",
        "[[Variables]]",
        "+/-",
        "%)",
        "[[Correlations]]",
        "C(k, n)",
    ] {
        assert!(text.contains(s), "`{s}` missing:\n{text}");
    }
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("fit.json")).unwrap()).unwrap();
    let csv = std::fs::read_to_string(out_dir.join("fit_curve.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header,
        [
            "kind",
            "curve",
            "phi",
            "u",
            "gammadot",
            "sigma",
            "sigma_err",
            "model",
            "residual",
            "weighted_residual"
        ]
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let data: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == "data").collect();
    assert_eq!(data.len(), 12);
    assert_eq!(rows.iter().filter(|r| r[0] == "model").count(), 200);
    let chi2: f64 = data
        .iter()
        .map(|r| r[9].parse::<f64>().unwrap().powi(2))
        .sum();
    let want = json["fit"]["chi2"].as_f64().unwrap();
    assert!((chi2 - want).abs() < 1e-6 * want, "{chi2} vs {want}");
    for r in &data {
        let (y, f, res): (f64, f64, f64) = (
            r[5].parse().unwrap(),
            r[7].parse().unwrap(),
            r[8].parse().unwrap(),
        );
        assert!((res - (y.ln() - f.ln())).abs() < 1e-6, "{r:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fix_start_and_bound_reach_the_fit() {
    let dir = scratch("fix");
    let (file, _) = hb_table(&dir);
    let f = file.to_str().unwrap();
    let free = ok_json(&[f, "--model", "hb"]);
    let fixed = ok_json(&[f, "--model", "hb", "--fix", "n=0.5"]);
    let n = param(&fixed, "n");
    assert_eq!(
        (n["value"].as_f64(), n["fixed"].as_bool()),
        (Some(0.5), Some(true))
    );
    assert!(n["stderr"].is_null());
    assert_eq!(
        fixed["fit"]["dof"].as_u64().unwrap(),
        free["fit"]["dof"].as_u64().unwrap() + 1
    );
    let started = ok_json(&[
        f,
        "--model",
        "hb",
        "--start",
        "k=0.3",
        "--start",
        "n=0.4,sigma_y=2e-3",
    ]);
    assert_eq!(param(&started, "k")["init"].as_f64(), Some(0.3));
    assert_eq!(param(&started, "n")["init"].as_f64(), Some(0.4));
    assert_eq!(param(&started, "sigma_y")["init"].as_f64(), Some(2e-3));
    let bounded = fit(&[f, "--model", "hb", "--bound", "n=0.1:0.3"]);
    let text = String::from_utf8_lossy(&bounded.stdout);
    let err = String::from_utf8_lossy(&bounded.stderr);
    assert_eq!(bounded.status.code(), Some(0), "{err}");
    assert!(
        text.contains("(at bound") && text.contains("[[Flags]]") && text.contains("at bound: n"),
        "{text}"
    );
    assert!(err.contains("warning: at bound: n"), "{err}");
    let json = ok_json(&[f, "--model", "hb", "--bound", "n=0.1:0.3"]);
    assert!(param(&json, "n")["stderr"].is_null());
    assert!(
        json["report"]["flags"]
            .as_array()
            .unwrap()
            .iter()
            .any(|v| v == "at bound: n")
    );
    assert!(
        json["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|v| v.as_str().unwrap().contains("at bound"))
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn joint_fits_every_curve_of_a_table_with_a_shared_c() {
    let dir = scratch("joint");
    let file = fluidity_table(&dir);
    let f = file.to_str().unwrap();
    let json = ok_json(&[f, "--model", "fluidity", "--joint", "--fix", "tau=c/u"]);
    assert_eq!(
        json["curves"].as_array().unwrap().len(),
        2,
        "the u = 0 curve is left out"
    );
    let c = param(&json, "c");
    let (v, e) = (c["value"].as_f64().unwrap(), c["stderr"].as_f64().unwrap());
    assert!((v - 0.5).abs() < 3.0 * e && e < 0.05, "c = {v} +- {e}");
    assert!(param(&json, "eta")["value"].is_number());
    let per = ok_json(&[
        f,
        "--model",
        "fluidity",
        "--joint",
        "--eta",
        "per-curve",
        "--fix",
        "eta[1]=0.05",
    ]);
    assert_eq!(param(&per, "eta[1]")["fixed"], true);
    assert!(param(&per, "eta[0]")["stderr"].is_number());
    let out_dir = dir.join("out");
    let out = fit(&[
        f,
        "--model",
        "fluidity",
        "--joint",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("curve 1: phi = 0.82, u = 0.002") && text.contains("sigma_y[1]:"),
        "{text}"
    );
    let csv = std::fs::read_to_string(out_dir.join("fit_curve.csv")).unwrap();
    assert_eq!(csv.lines().filter(|l| l.starts_with("data,1,")).count(), 14);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_option_values_name_the_option_the_value_and_what_is_allowed() {
    let dir = scratch("bad");
    let (file, _) = hb_table(&dir);
    let table = fluidity_table(&dir);
    let f = file.to_str().unwrap();
    let t = table.to_str().unwrap();
    let cases: &[(&[&str], &[&str])] = &[
        (
            &[f, "--model", "hb", "--residual", "squared"],
            &["--residual squared", "log", "absolute"],
        ),
        (
            &[f, "--model", "hb", "--seeds", "median"],
            &["--seeds median", "average", "raw"],
        ),
        (
            &[f, "--model", "hb", "--fix", "n"],
            &["--fix n", "NAME=VALUE"],
        ),
        (
            &[f, "--model", "hb", "--fix", "n=one"],
            &["--fix n=one", "number"],
        ),
        (
            &[f, "--model", "hb", "--fix", "tau=c/u"],
            &["--fix tau=c/u", "--joint"],
        ),
        (
            &[f, "--model", "hb", "--start", "q=1"],
            &["--start q=1", "`q`", "sigma_y, k, n"],
        ),
        (
            &[f, "--model", "hb", "--bound", "n=2:1"],
            &["--bound n=2:1", "LOWER <= UPPER"],
        ),
        (
            &[f, "--model", "hb", "--bound", "n=0.5"],
            &["--bound n=0.5", "LOWER:UPPER"],
        ),
        (
            &[f, "--model", "hb", "--joint"],
            &["--joint", "fluidity", "herschel-bulkley"],
        ),
        (
            &[t, "--model", "fluidity", "--joint", "--eta", "both"],
            &["--eta both", "shared", "per-curve"],
        ),
        (
            &[t, "--model", "fluidity", "--joint", "--fix", "tau=3"],
            &["--fix tau=3", "`tau`", "c, sigma_y[0]"],
        ),
        (
            &[f, "--model", "hb", "--fix", "sigma_y=0,k=0.2,n=0.5"],
            &["all 3 parameters are fixed"],
        ),
    ];
    for (args, needles) in cases {
        let out = fit(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.lines().any(|l| l.starts_with("error: ")),
            "{args:?}: {err}"
        );
        for n in *needles {
            assert!(err.contains(n), "{args:?}: `{n}` missing from {err}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_data_names_the_line() {
    let dir = scratch("data");
    let file = dir.join("c.csv");
    std::fs::write(
        &file,
        "gammadot,sigma,sigma_err\n1e-3,0.1,0.01\n1e-2,0.2,0\n1e-1,0.5,0.02\n1,1,0.1\n",
    )
    .unwrap();
    let out = fit(&[file.to_str().unwrap(), "--model", "hb"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("c.csv line 3: stress error 0 is not a positive number"),
        "{err}"
    );
    std::fs::write(
        &file,
        "gammadot,sigma\n1e-3,0.1\n1e-2,-0.2\n1e-1,0.5\n1,1\n",
    )
    .unwrap();
    let out = fit(&[file.to_str().unwrap(), "--model", "hb"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("stress of -0.2") && err.contains("--residual absolute"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
