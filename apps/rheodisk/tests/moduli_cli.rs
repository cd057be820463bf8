//! `rheodisk moduli` as a user runs it: each packing's modulus is the one
//! `rheodisk modes` gives for the same packing, the shear modulus grows with
//! the excess coordination, and bad lists are refused before any work.

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_rheodisk");

fn temp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("rheodisk-moduli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run(args: &[&str]) -> std::process::Output {
    Command::new(BIN).args(args).output().unwrap()
}

#[test]
fn the_series_gives_the_moduli_of_modes_and_g_grows_with_dz() {
    let out = temp("series");
    let o = run(&[
        "moduli",
        "--n",
        "128",
        "--phi",
        "0.86,0.95",
        "--seeds",
        "1,2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("moduli.json")).unwrap()).unwrap();
    let points = json["points"].as_array().unwrap();
    assert_eq!(points.len(), 4, "{json}");
    for f in [
        "g_lin.png",
        "g_lin.svg",
        "g_lin.csv",
        "g_lin.py",
        "moduli.csv",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // The same packing through `rheodisk modes`.
    let modes = temp("modes");
    let o = run(&[
        "modes",
        "--n",
        "128",
        "--phi",
        "0.95",
        "--u",
        "0",
        "--seed",
        "2",
        "--out",
        modes.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(modes.join("summary.json")).unwrap())
            .unwrap();
    let p = points
        .iter()
        .find(|p| p["phi"] == 0.95 && p["seed"] == 2)
        .unwrap();
    assert_eq!(p["shear"], m["moduli"]["shear"]);
    assert_eq!(p["dz"], m["dz"]);
    // Deeper in the jammed phase: more contacts and a stiffer packing, and
    // G well below its affine value (the non-affine relaxation).
    let mean = |phi: f64, key: &str| {
        let v: Vec<f64> = points
            .iter()
            .filter(|p| p["phi"] == phi)
            .map(|p| p[key].as_f64().unwrap())
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    assert!(mean(0.95, "dz") > mean(0.86, "dz") + 0.3);
    assert!(mean(0.95, "shear") > mean(0.86, "shear"));
    for p in points {
        let (g, ga) = (
            p["shear"].as_f64().unwrap(),
            p["shear_affine"].as_f64().unwrap(),
        );
        assert!(g > 0.0 && g < 0.8 * ga, "G {g} against affine {ga}");
    }
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&modes);
}

#[test]
fn bad_lists_are_refused_before_any_work() {
    let out = temp("bad");
    let o = run(&["moduli", "--phi", "0.9,1.7", "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("phi") && e.contains("1.7"), "{e}");
    assert!(!out.exists(), "nothing is written for a refused input");
    let o = run(&["moduli", "--tolerance", "0", "--out", out.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("--tolerance") && e.contains('0'),
        "{e}"
    );
}
