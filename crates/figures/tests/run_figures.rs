//! Figures 5 and S1 from synthetic run folders written here into the system
//! temporary folder: a banded profile (a fast band in the lower third, a slow
//! one above), its time-resolved frames, and stress-controlled wall runs
//! (one runs away, one arrests) beside the fixture campaign table. A test
//! removes its folder when it passes.

use rheodisk_figures::band::{self, Reference, draw_band_figures, reference_rate};
use rheodisk_figures::runs::{self, Csv, Run};
use rheodisk_figures::stress::{self, draw_stress_control};
use rheodisk_figures::{FigureError, read_table};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A fresh folder under the system temporary folder, unique to this test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rheodisk-figures-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const PROFILE_HEADER: &str = "slab,y,disks,disks_err,area_fraction,area_fraction_err,velocity_x,velocity_x_err,shear_rate,shear_rate_err,z,z_err,z_contact,z_contact_err,sigma,sigma_err";
const SLABS: usize = 12;
const LY: f64 = 60.0;
const RATE: f64 = 5e-6;

/// Local shear rate of slab `k`: three times the imposed rate in the lower
/// third, zero above (so the mean is the imposed rate).
fn local_rate(k: usize) -> f64 {
    if k < SLABS / 3 { 3.0 * RATE } else { 0.0 }
}

fn slab_y(k: usize) -> f64 {
    (k as f64 + 0.5) * LY / SLABS as f64
}

fn profile_csv() -> String {
    let mut s = format!("{PROFILE_HEADER}\n");
    let mut v = 0.0;
    for k in 0..SLABS {
        let g = local_rate(k);
        v += g * LY / SLABS as f64;
        let z = if k < SLABS / 3 { 3.6 } else { 4.4 };
        // One slab without a rate estimate: skipped, not drawn at NaN.
        let (g, ge) = if k == 5 {
            ("NaN".to_owned(), "NaN".to_owned())
        } else {
            (format!("{g:e}"), format!("{:e}", 0.1 * RATE))
        };
        writeln!(
            s,
            "{k},{},{},2.1,0.82,1.5e-3,{v:e},1e-6,{g},{ge},{z},0.05,{},0.04,1.5e-3,1e-4",
            slab_y(k),
            200 + k,
            z - 0.3
        )
        .unwrap();
    }
    s
}

fn profiles_csv(frames: usize) -> String {
    let mut s = String::from(
        "strain,time,slab,y,disks,area_fraction,velocity_x,shear_rate,z,z_contact,sigma\n",
    );
    for f in 0..frames {
        let strain = 0.01 * (f + 1) as f64;
        for k in 0..SLABS {
            // The band drifts upwards with strain.
            let fast = (k + f / 4) % SLABS < SLABS / 3;
            let g = if fast { 3.0 * RATE } else { -1e-8 };
            writeln!(
                s,
                "{strain},{},{k},{},200,0.82,0,{g:e},4.1,3.9,1.5e-3",
                strain / RATE,
                slab_y(k)
            )
            .unwrap();
        }
    }
    s
}

fn summary_json(extra: &str) -> String {
    format!(
        r#"{{"phi": 0.82, "u": 2e-5, "gammadot": {RATE}, "n": 20000, "seed": 3, "dt": 0.1,
  "window": [0.5, 1.0],
  "sigma": {{"mean": 1e-5, "err": 1e-7, "samples": 100, "blocks": 10}},
  "z": {{"mean": 4.13, "err": 0.01, "samples": 100, "blocks": 10}}{extra}}}"#
    )
}

fn write(dir: &Path, file: &str, text: &str) {
    std::fs::write(dir.join(file), text).unwrap();
}

fn assert_drawn(files: &[PathBuf], exts: &[&str]) {
    for ext in exts {
        let f = files
            .iter()
            .find(|f| f.extension().is_some_and(|e| e == *ext))
            .unwrap_or_else(|| panic!("no .{ext} in {files:?}"));
        let len = std::fs::metadata(f).unwrap().len();
        assert!(len > 1000, "{} has {len} bytes", f.display());
    }
}

/// The figure's `stem.csv` has a panel column and `rows` data rows in
/// panel `panel`; its `stem.py` redraws it with matplotlib (skipped with a
/// message when python3 has no matplotlib).
fn assert_exported(files: &[PathBuf], panel: usize, rows: usize) {
    let csv = files
        .iter()
        .find(|f| f.extension().is_some_and(|e| e == "csv"))
        .unwrap_or_else(|| panic!("no .csv in {files:?}"));
    let text = std::fs::read_to_string(csv).unwrap();
    assert!(text.starts_with("panel,series,kind,x,y,yerr\n"), "{text}");
    let data = text
        .lines()
        .skip(1)
        .filter(|l| l.starts_with(&format!("{panel},")) && l.contains(",data,"))
        .count();
    assert_eq!(
        data,
        rows,
        "data rows of panel {panel} in {}",
        csv.display()
    );
    let script = csv.with_extension("py");
    assert!(files.contains(&script), "{files:?}");
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = std::process::Command::new(&python)
        .args(["-c", "import matplotlib"])
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        println!("skipped: `{python} -c \"import matplotlib\"` fails (pip install matplotlib)");
        return;
    }
    let png = csv.with_extension("redrawn.png");
    let out = std::process::Command::new(&python)
        .arg(&script)
        .arg(&png)
        .env("MPLBACKEND", "Agg")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}: {}",
        script.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    assert!(bytes.len() > 10_000, "{} bytes", bytes.len());
}

#[test]
fn band_figures_from_a_finished_run() {
    let dir = scratch("band");
    write(&dir, runs::PROFILE_FILE, &profile_csv());
    write(&dir, runs::PROFILES_FILE, &profiles_csv(40));
    write(
        &dir,
        runs::SUMMARY_FILE,
        &summary_json(
            r#", "band": {"slow_fraction": {"mean": 0.66, "err": 0.02, "samples": 9, "blocks": 3},
                         "rate_ratio": {"mean": 30.0, "err": 4.0, "samples": 9, "blocks": 3}, "slabs": 12}"#,
        ),
    );
    let out = dir.join("figures");
    let report = draw_band_figures(&dir, &out).unwrap();
    assert!(report.skipped.is_empty(), "{:?}", report.skipped);
    let names: Vec<&str> = report.drawn.iter().map(|d| d.name).collect();
    assert_eq!(names, band::FIGURES);
    assert_drawn(&report.drawn[0].files, &["png", "svg"]);
    assert_drawn(&report.drawn[1].files, &["png", "svg"]);
    // The local-rate panel: one point per slab of profile.csv but the one
    // without a rate; the z panel all of them.
    assert_exported(&report.drawn[0].files, 0, SLABS - 1);
    assert_exported(&report.drawn[0].files, 1, SLABS);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join(band::BAND_FILE)).unwrap()).unwrap();
    assert_eq!(json["reference_rate"]["kind"], "imposed");
    assert_eq!(json["reference_rate"]["value"], RATE);
    assert_eq!(json["global_z"]["value"], 4.13);
    assert_eq!(json["band"]["slow_fraction"]["mean"], 0.66);
    assert!(
        json["band"].get("slabs").is_none(),
        "only estimates: {json}"
    );
    assert!(
        report
            .notes
            .iter()
            .any(|n| n.contains("slow_fraction = 0.66"))
    );
    // Left in place when an assertion fails, for a look.
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_running_run_without_summary_uses_the_profile_mean() {
    let dir = scratch("running");
    write(&dir, runs::PROFILE_FILE, &profile_csv());
    let out = dir.join("figures");
    let report = draw_band_figures(&dir, &out).unwrap();
    assert_eq!(report.drawn.len(), 1);
    assert_eq!(report.drawn[0].name, band::FIGURES[0]);
    assert_eq!(report.skipped[0].name, band::FIGURES[1]);
    assert_drawn(&report.drawn[0].files, &["png", "svg"]);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join(band::BAND_FILE)).unwrap()).unwrap();
    assert_eq!(json["reference_rate"]["kind"], "profile_mean");
    // 4 fast slabs at 3 RATE among the 11 finite ones.
    let r = json["reference_rate"]["value"].as_f64().unwrap();
    assert!((r - 12.0 * RATE / 11.0).abs() < 1e-18, "{r}");
    assert_eq!(json["global_z"]["source"], "profile, disk-weighted mean");
    // Left in place when an assertion fails, for a look.
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_in_its_transient_draws_the_space_time_picture_from_its_frames() {
    let dir = scratch("transient");
    // The window average is empty (NaN) until the transient ends.
    write(
        &dir,
        runs::PROFILE_FILE,
        "slab,y,disks,disks_err,area_fraction,area_fraction_err,velocity_x,velocity_x_err,shear_rate,shear_rate_err,z,z_err,z_contact,z_contact_err,sigma,sigma_err\n\
         0,1,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN\n\
         1,3,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN\n",
    );
    write(&dir, runs::PROFILES_FILE, &profiles_csv(8));
    let report = draw_band_figures(&dir, &dir.join("figures")).unwrap();
    let drawn: Vec<&str> = report.drawn.iter().map(|d| d.name).collect();
    assert_eq!(drawn, [band::FIGURES[1]]);
    assert_eq!(report.skipped[0].name, band::FIGURES[0]);
    assert!(
        report.skipped[0].reason.contains("transient"),
        "{:?}",
        report.skipped
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_folder_without_profiles_is_an_error() {
    let dir = scratch("empty");
    let e = draw_band_figures(&dir, &dir.join("figures")).unwrap_err();
    assert!(
        matches!(e, FigureError::Missing { .. }) && e.to_string().contains("profile.csv"),
        "{e}"
    );
    // Left in place when an assertion fails, for a look.
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_wall_rate_of_the_window_is_the_reference() {
    let dir = scratch("wall");
    let mut ts = String::from("time,sigma,strain,z,gammadot_w,sigma_wall\n");
    for k in 0..10 {
        let strain = 0.1 * (k + 1) as f64;
        // Before the window the walls move at 1e-3; inside at 2e-6 and 4e-6.
        let g = if strain < 0.5 {
            1e-3
        } else if k % 2 == 0 {
            2e-6
        } else {
            4e-6
        };
        writeln!(ts, "{},1e-5,{strain},4.0,{g:e},1e-5", 100.0 * k as f64).unwrap();
    }
    write(&dir, runs::TIMESERIES_FILE, &ts);
    write(&dir, runs::SUMMARY_FILE, &summary_json(""));
    let run = Run::read(&dir).unwrap();
    assert_eq!(run.window(), Some((0.5, 1.0)));
    let r = reference_rate(
        run.summary.as_ref(),
        run.timeseries.as_ref(),
        run.window(),
        &[],
    )
    .unwrap();
    match r {
        Reference::Wall(g) => assert!((g - 3e-6).abs() < 1e-18, "{g}"),
        other => panic!("{other:?}"),
    }
    assert!(r.axis_label().contains("γ̇_w"));
    // A run without walls: the imposed rate, whatever the local rates say.
    let mut plain = run.timeseries.clone().unwrap();
    plain.gammadot_w = None;
    let r = reference_rate(run.summary.as_ref(), Some(&plain), run.window(), &[1.0]);
    assert_eq!(r, Some(Reference::Imposed(RATE)));
    // No summary: the second half of the strain range is the window.
    let run = Run {
        summary: None,
        ..run
    };
    assert_eq!(run.window(), Some((0.55, 1.0)));
    // Left in place when an assertion fails, for a look.
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn readers_go_by_column_name() {
    let dir = scratch("columns");
    let original = profile_csv();
    // Reverse the column order of every line.
    let reversed: String = original
        .lines()
        .map(|l| l.split(',').rev().collect::<Vec<_>>().join(",") + "\n")
        .collect();
    write(&dir, "a.csv", &original);
    write(&dir, "b.csv", &reversed);
    let a = runs::read_profile(&dir.join("a.csv")).unwrap();
    let b = runs::read_profile(&dir.join("b.csv")).unwrap();
    assert_eq!(a.len(), SLABS);
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    assert_eq!(a[0].shear_rate.0, 3.0 * RATE);
    assert!(a[5].shear_rate.0.is_nan());
    assert_eq!(a[11].z, (4.4, 0.05));
    // Frames: consecutive rows of one strain.
    write(&dir, "p.csv", &profiles_csv(3));
    let frames = runs::read_frames(&dir.join("p.csv")).unwrap();
    assert_eq!(frames.len(), 3);
    assert!(frames.iter().all(|f| f.slabs.len() == SLABS));
    assert_eq!(frames[2].strain, 0.03);
    // Left in place when an assertion fails, for a look.
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_missing_column_is_named_with_its_file() {
    let dir = scratch("missing");
    let text = profile_csv().replacen(",z_err,", ",z_error,", 1);
    write(&dir, runs::PROFILE_FILE, &text);
    let e = runs::read_profile(&dir.join(runs::PROFILE_FILE)).unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(&e, FigureError::MissingColumn { column, .. } if column == "z_err"),
        "{msg}"
    );
    assert!(
        msg.contains("profile.csv") && msg.contains("`z_err`"),
        "{msg}"
    );
    // A short row and a bad number say where.
    let e = Csv::parse(Path::new("x.csv"), "a,b\n1,2\n3\n").unwrap_err();
    assert!(e.to_string().contains("line 3"), "{e}");
    let e = Csv::parse(Path::new("x.csv"), "a,b\n1,zz\n").unwrap_err();
    assert!(
        e.to_string().contains("`b`") && e.to_string().contains("zz"),
        "{e}"
    );
    // Left in place when an assertion fails, for a look.
    let _ = std::fs::remove_dir_all(&dir);
}

/// A wall run: a rate stage to t = 1000, then a stress stage to t = 3000.
fn stress_run(root: &Path, name: &str, sigma0: f64, runaway: bool, summary: bool) -> PathBuf {
    let dir = root.join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let mut ts = String::from(
        "strain,time,sigma,z,gammadot_w,wall_velocity,wall_displacement,wall_force_bottom,wall_force_top,sigma_wall,stage\n",
    );
    for k in 0..=60 {
        let t = 50.0 * k as f64;
        let stage = usize::from(t >= 1000.0);
        let g = if stage == 0 {
            1e-4
        } else if runaway {
            1e-4 * (1.0 + (t - 1000.0) / 200.0)
        } else {
            // Arrest: the rate falls through zero and fluctuates about it.
            1e-4 * (-(t - 1000.0) / 150.0).exp() - 2e-9 * (k % 2) as f64
        };
        writeln!(
            ts,
            "{},{t},{sigma0},4.1,{g:e},0,0,0,0,{sigma0},{stage}",
            1e-4 * t
        )
        .unwrap();
    }
    write(&dir, runs::TIMESERIES_FILE, &ts);
    if summary {
        let stages = format!(
            r#", "stages": [
  {{"index": 0, "kind": "rate", "gammadot": 1e-4, "sigma0": null, "start_time": 0, "end_time": 1000, "start_strain": 0, "end_strain": 0.1}},
  {{"index": 1, "kind": "stress", "gammadot": null, "sigma0": {sigma0}, "start_time": 1000, "end_time": 3000, "start_strain": 0.1, "end_strain": 0.3}}]"#
        );
        let s = summary_json(&stages)
            .replace("\"u\": 2e-5", "\"u\": 2e-4")
            .replace("\"n\": 20000", "\"n\": 1000");
        write(&dir, runs::SUMMARY_FILE, &s);
    }
    dir
}

fn fixture_rows() -> Vec<rheodisk_table::TableRow> {
    read_table(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fixture_table.csv")).unwrap()
}

#[test]
fn stress_control_figure_with_flow_curve() {
    let root = scratch("stress");
    let runs = vec![
        stress_run(&root, "s_high", 3e-3, true, true),
        stress_run(&root, "s_low", 1e-3, false, true),
        stress_run(&root, "s_going", 2e-3, false, false),
    ];
    let rows = fixture_rows();
    let out = root.join("figures");
    let report = draw_stress_control(&runs, Some(&rows), &out).unwrap();
    assert_eq!(report.drawn.len(), 1);
    assert_eq!(report.drawn[0].name, stress::FIGURES[0]);
    assert_drawn(&report.drawn[0].files, &["png", "svg"]);
    // The flow-curve panel: the 7 rates of the table.
    assert_exported(&report.drawn[0].files, 1, 7);
    assert!(
        report
            .notes
            .iter()
            .any(|n| n.contains("s_going") && n.contains("whole series")),
        "{:?}",
        report.notes
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join(stress::STRESS_FILE)).unwrap())
            .unwrap();
    // Sorted by sigma_0, the run without a summary last.
    let sig: Vec<Option<f64>> = json["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["sigma0"].as_f64())
        .collect();
    assert_eq!(sig, vec![Some(1e-3), Some(3e-3), None]);
    assert_eq!(json["runs"][0]["t0"], 1000.0);
    // Stage 1 only: rows at t = 1000 ... 3000.
    assert_eq!(json["runs"][0]["samples"], 41);
    assert_eq!(json["runs"][2]["samples"], 61);
    // The fixture table has 7 rates at phi = 0.82, u = 2e-4, N = 1000.
    assert_eq!(json["flow_curve_rows"], 7);
    assert!(json["runs"][1]["final_gammadot_w"].as_f64().unwrap() > 1e-3);
    // Left in place when an assertion fails, for a look.
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn stress_control_without_table_and_errors() {
    let root = scratch("stress-alone");
    let runs = vec![stress_run(&root, "a", 1e-3, false, true)];
    let report = draw_stress_control(&runs, None, &root.join("figures")).unwrap();
    assert_drawn(&report.drawn[0].files, &["png", "svg"]);
    // A rate-driven run folder has no gammadot_w.
    let plain = root.join("plain");
    std::fs::create_dir_all(&plain).unwrap();
    write(
        &plain,
        runs::TIMESERIES_FILE,
        "strain,time,sigma\n0.1,1,1e-5\n",
    );
    let e = draw_stress_control(&[plain], None, &root.join("figures")).unwrap_err();
    assert!(e.to_string().contains("gammadot_w"), "{e}");
    // Left in place when an assertion fails, for a look.
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn frames_carry_their_own_reference_rate_when_the_file_has_one() {
    let dir = scratch("frame-reference");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("profiles.csv");
    std::fs::write(
        &path,
        "strain,time,slab,y,disks,area_fraction,velocity_x,shear_rate,z,z_contact,sigma,reference_rate\n\
         0.1,10,0,1,5,0.8,0,1e-2,4,3.9,1e-3,1e-2\n0.1,10,1,3,5,0.8,0,1e-2,4,3.9,1e-3,1e-2\n\
         0.2,20,0,1,5,0.8,0,2e-5,4,3.9,1e-3,2e-5\n0.2,20,1,3,5,0.8,0,2e-5,4,3.9,1e-3,2e-5\n",
    )
    .unwrap();
    let frames = runs::read_frames(&path).unwrap();
    let refs: Vec<Option<f64>> = frames.iter().map(|f| f.reference).collect();
    assert_eq!(refs, [Some(1e-2), Some(2e-5)]);
    // Without the column the frames have none (files of older runs).
    let old = profiles_csv(2);
    std::fs::write(&path, old).unwrap();
    assert!(
        runs::read_frames(&path)
            .unwrap()
            .iter()
            .all(|f| f.reference.is_none())
    );
    let _ = std::fs::remove_dir_all(&dir);
}
