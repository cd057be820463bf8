//! The rheometer figures from a tiny protocol campaign run end to end: the
//! moduli figures' data rows are the protocol table's values, the yield
//! strain line sits at the table's crossing, the Lissajous, creep and
//! start-up figures hold the points' time series, and every script redraws
//! its figure with matplotlib. A table without protocol rows draws nothing.

use rheodisk_campaign::{Campaign, Plan, sweep};
use rheodisk_figures::rheometer::{FIGURES, RHEOMETER_FILE, draw_rheometer_figures};
use rheodisk_table::protocol_table::{self, PROTOCOL_TABLE_FILE, ProtocolRow};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A gel whose moduli cross within the sweep (u = 2e-3 below jamming), a
/// creep pair and a start-up over two seeds; N = 32, short cycles.
const CAMPAIGN: &str = r#"(
    name: "tiny-rheometer",
    base: (
        potential: HarmonicAttractive(u: 2e-3, eps: 1.0),
        relax: Some((force_tolerance: 1e-6, max_steps: 20000, dt: 0.05)),
        box_inertia: Some(2.0),
        run: (blocks: 2, checkpoint_every: 0.5),
    ),
    protocols: [
        (phi: [0.85], n: [32], seeds: [1],
         protocol: Amplitude(omega: 0.031415926535897934, amplitudes: [1e-3, 1e-2, 0.1, 1.0],
                             cycles: 3, samples_per_cycle: 32)),
        (phi: [0.85], n: [32], seeds: [1],
         protocol: Frequency(amplitude: 1e-3, omegas: [0.015707963267948967, 0.031415926535897934],
                             cycles: 3, samples_per_cycle: 32)),
        (phi: [0.85], n: [32], seeds: [1],
         protocol: Creep(stresses: [1e-5, 5e-2], time: 1000.0, samples: 100)),
        (phi: [0.85], n: [32], seeds: [1, 2],
         protocol: Startup(rates: [1e-2], strain: 0.5, samples: 100)),
    ],
)"#;

/// The campaign folder, run once for all tests here.
fn campaign() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("rheometer-campaign");
        let _ = std::fs::remove_dir_all(&dir);
        let plan = Plan::new(&Campaign::from_ron(CAMPAIGN).unwrap()).unwrap();
        sweep::sweep(&plan, &dir, 2, &()).unwrap();
        dir
    })
}

fn rows() -> Vec<ProtocolRow> {
    protocol_table::read(&campaign().join(PROTOCOL_TABLE_FILE)).unwrap()
}

/// `(panel, series, kind, x, y, yerr)` rows of a figure's CSV.
type CsvRow = (usize, String, String, f64, f64, f64);

fn csv_rows(path: &Path) -> Vec<CsvRow> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("panel,series,kind,x,y,yerr"));
    let num = |s: &str| {
        if s.is_empty() {
            f64::NAN
        } else {
            s.parse().unwrap()
        }
    };
    lines
        .map(|l| {
            let f = fields(l);
            assert_eq!(f.len(), 6, "{l}");
            (
                f[0].parse().unwrap(),
                f[1].clone(),
                f[2].clone(),
                num(&f[3]),
                num(&f[4]),
                num(&f[5]),
            )
        })
        .collect()
}

/// The fields of a CSV line (quoted fields with `""` for a quote).
fn fields(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                out.last_mut().unwrap().push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(String::new()),
            (c, _) => out.last_mut().unwrap().push(c),
        }
    }
    out
}

/// Same number, NaN equal to NaN (an empty error field).
fn same(a: f64, b: f64) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

fn redraws(script: &Path) {
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = std::process::Command::new(&python)
        .args(["-c", "import matplotlib"])
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        println!("skipped: `{python} -c \"import matplotlib\"` fails (pip install matplotlib)");
        return;
    }
    let png = script.with_extension("redrawn.png");
    let out = std::process::Command::new(&python)
        .arg(script)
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
}

#[test]
fn rheometer_figures_hold_the_protocol_table() {
    let rows = rows();
    let out = campaign().join("figures");
    let report = draw_rheometer_figures(&rows, Some(&campaign().join("workspace")), &out).unwrap();
    let names: Vec<&str> = report.drawn.iter().map(|d| d.name).collect();
    assert_eq!(names, FIGURES.to_vec(), "skipped: {:?}", report.skipped);
    for d in &report.drawn {
        for ext in ["png", "svg", "csv", "py"] {
            let f = out.join(d.name).with_extension(ext);
            assert!(d.files.contains(&f), "{} lacks {ext}", d.name);
            let least = if ext == "csv" { 100 } else { 1000 };
            assert!(
                std::fs::metadata(&f).unwrap().len() > least,
                "{}",
                f.display()
            );
        }
        redraws(&out.join(d.name).with_extension("py"));
    }
    let numbers: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join(RHEOMETER_FILE)).unwrap()).unwrap();

    // figR1: the data rows are the table's G' and G'' of the amplitude sweep.
    let sweep: Vec<&ProtocolRow> = rows
        .iter()
        .filter(|r| r.protocol == "oscillation" && r.omega == Some(0.031415926535897934))
        .collect();
    let amplitude = csv_rows(&out.join(FIGURES[0]).with_extension("csv"));
    for (series, get) in [
        (
            "G′ (storage)",
            (|r: &ProtocolRow| (r.storage, r.storage_err)) as fn(&ProtocolRow) -> _,
        ),
        ("G″ (loss)", |r: &ProtocolRow| (r.loss, r.loss_err)),
    ] {
        let mut expected: Vec<(f64, f64, f64)> = sweep
            .iter()
            .map(|r| {
                let (v, e) = get(r);
                (r.amplitude.unwrap(), v.unwrap(), e.unwrap())
            })
            .filter(|p| p.1 > 0.0)
            .collect();
        expected.sort_by(|a, b| a.0.total_cmp(&b.0));
        let drawn: Vec<(f64, f64, f64)> = amplitude
            .iter()
            .filter(|r| r.0 == 0 && r.1 == series && r.2 == "data")
            .map(|r| (r.3, r.4, r.5))
            .collect();
        assert_eq!(drawn.len(), expected.len(), "{series}");
        for (d, e) in drawn.iter().zip(&expected) {
            assert!(
                same(d.0, e.0) && same(d.1, e.1) && same(d.2, e.2),
                "{d:?} vs {e:?}"
            );
        }
    }
    // The yield strain line at the table's crossing (when there is one).
    let table_yield = sweep[0].yield_strain;
    let json_yield = numbers[FIGURES[0]]["sweeps"][0]["yield_strain"].as_f64();
    assert_eq!(json_yield, table_yield);
    eprintln!("yield strain of the tiny gel: {table_yield:?}");
    if let Some(y) = table_yield {
        let line: Vec<&CsvRow> = amplitude
            .iter()
            .filter(|r| r.1 == "yield strain" && r.2 == "guide")
            .collect();
        assert!(
            !line.is_empty() && line.iter().all(|r| same(r.3, y)),
            "{line:?}"
        );
    }

    // figR2: the frequency sweep at gamma_0 = 1e-3 (two omegas).
    let frequency = csv_rows(&out.join(FIGURES[1]).with_extension("csv"));
    let storage: Vec<&CsvRow> = frequency
        .iter()
        .filter(|r| r.1 == "G′ (storage)" && r.2 == "data")
        .collect();
    for r in &storage {
        let row = rows
            .iter()
            .find(|q| q.amplitude == Some(1e-3) && q.omega == Some(r.3))
            .unwrap();
        assert!(same(r.4, row.storage.unwrap()));
    }

    // figR3: each curve is a whole last cycle, strain / gamma_0 within [-1, 1].
    let lissajous = csv_rows(&out.join(FIGURES[2]).with_extension("csv"));
    let elastic: Vec<&CsvRow> = lissajous.iter().filter(|r| r.0 == 0).collect();
    assert!(elastic.len() >= 2 * 31, "{}", elastic.len());
    assert!(
        elastic
            .iter()
            .all(|r| r.3.abs() <= 1.0 + 1e-3 && r.4.abs() <= 1.0 + 1e-12)
    );

    // figR4: J(t) of the creeps; the small stress arrests, the large flows.
    let creep = &numbers[FIGURES[3]];
    assert_eq!(creep["creeps"][0]["flows"], false, "{creep}");
    assert_eq!(creep["creeps"][1]["flows"], true, "{creep}");
    let trace = csv_rows(&out.join(FIGURES[3]).with_extension("csv"));
    assert!(trace.iter().all(|r| r.2 == "trace"));

    // figR5: the seed-averaged peak marker is the table's.
    let startup = csv_rows(&out.join(FIGURES[4]).with_extension("csv"));
    let peak: Vec<&CsvRow> = startup
        .iter()
        .filter(|r| r.2 == "data" && r.1.ends_with(": peak"))
        .collect();
    let s = rows.iter().find(|r| r.protocol == "startup").unwrap();
    assert_eq!(peak.len(), 1);
    // The mean curve: the two seeds' stresses averaged sample by sample.
    let curve: Vec<&CsvRow> = startup
        .iter()
        .filter(|r| r.2 == "data" && !r.1.ends_with(": peak"))
        .collect();
    let seeds: Vec<Vec<f64>> = rows
        .iter()
        .filter(|r| r.protocol == "startup")
        .map(|r| {
            let ts = rheodisk_figures::runs::Csv::read(
                &campaign()
                    .join("workspace")
                    .join(&r.id)
                    .join("timeseries.csv"),
            )
            .unwrap();
            ts.column("sigma").unwrap()
        })
        .collect();
    assert_eq!(curve.len(), seeds[0].len().min(seeds[1].len()));
    for (k, r) in curve.iter().enumerate() {
        let mean = (seeds[0][k] + seeds[1][k]) / 2.0;
        assert!((r.4 - mean).abs() <= 1e-12 * mean.abs(), "sample {k}");
    }
    assert!(same(peak[0].3, s.strain_at_peak_mean.unwrap()));
    assert!(same(peak[0].4, s.peak_stress_mean.unwrap()));
    assert!(same(peak[0].5, s.peak_stress_err.unwrap()));
    assert_eq!(s.seeds, Some(2));
}

#[test]
fn without_protocol_rows_every_rheometer_figure_is_skipped() {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("rheometer-none");
    let _ = std::fs::remove_dir_all(&out);
    let report = draw_rheometer_figures(&[], None, &out).unwrap();
    assert!(report.drawn.is_empty());
    assert_eq!(report.skipped.len(), FIGURES.len());
    for s in &report.skipped {
        assert!(!out.join(s.name).with_extension("png").exists());
    }
}

/// A stress sweep up and down of a jammed attractive packing beside a
/// rate-controlled flow curve at the same `(phi, u)`, and a creep pair with
/// recovery; N = 64, the base of [`CAMPAIGN`].
fn sweeps_campaign() -> String {
    let base = CAMPAIGN.split("    protocols: [").next().unwrap();
    format!(
        r#"{base}
    grids: [(phi: [0.9], n: [64], seeds: [2], gammadot: [1e-2, 1e-3])],
    strain: [(min_rate: 0.0, strain: 1.0, transient: 0.5)],
    protocols: [
        (phi: [0.9], n: [64], seeds: [2],
         protocol: StressSweep(stresses: [1e-5, 1e-3, 5e-2], time_per_step: 1000.0,
                               samples_per_step: 50)),
        (phi: [0.9], n: [64], seeds: [2],
         protocol: Creep(stresses: [1e-3, 5e-2], time: 1000.0, samples: 100,
                         recovery: Some(1000.0))),
    ],
)"#
    )
}

#[test]
fn the_stress_sweep_figure_holds_the_table_and_the_flow_curve() {
    use rheodisk_figures::rheometer::SWEEP_FIGURE;
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("rheometer-sweeps");
    let _ = std::fs::remove_dir_all(&dir);
    let plan = Plan::new(&Campaign::from_ron(&sweeps_campaign()).unwrap()).unwrap();
    sweep::sweep(&plan, &dir, 2, &()).unwrap();
    let rows = protocol_table::read(&dir.join(PROTOCOL_TABLE_FILE)).unwrap();
    let out = dir.join("figures");
    let report = draw_rheometer_figures(&rows, Some(&dir.join("workspace")), &out).unwrap();
    assert!(
        report.drawn.iter().any(|d| d.name == SWEEP_FIGURE),
        "skipped: {:?}",
        report.skipped
    );
    let drawn = csv_rows(&out.join(SWEEP_FIGURE).with_extension("csv"));
    let numbers: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join(RHEOMETER_FILE)).unwrap()).unwrap();
    let floor = numbers[SWEEP_FIGURE]["floor"].as_f64().unwrap();
    for direction in ["up", "down"] {
        let of: Vec<&ProtocolRow> = rows
            .iter()
            .filter(|r| r.direction.as_deref() == Some(direction))
            .collect();
        assert_eq!(of.len(), 3);
        let series = |name: &str| -> Vec<(f64, f64)> {
            drawn
                .iter()
                .filter(|d| d.1 == name)
                .map(|d| (d.3, d.4))
                .collect()
        };
        let flows: Vec<(f64, f64)> = of
            .iter()
            .filter(|r| r.flows == Some(true))
            .map(|r| (r.sigma0.unwrap(), r.creep_rate.unwrap()))
            .collect();
        let arrests: Vec<(f64, f64)> = of
            .iter()
            .filter(|r| r.flows == Some(false))
            .map(|r| (r.sigma0.unwrap(), floor))
            .collect();
        assert!(!flows.is_empty() && !arrests.is_empty(), "{direction}");
        assert_eq!(series(&format!("{direction}: flows")), flows);
        assert_eq!(
            series(&format!("{direction}: arrests (drawn at the floor)")),
            arrests
        );
        // The yield stress is marked where the table has it.
        let name = if direction == "up" {
            "static yield stress"
        } else {
            "dynamic yield stress"
        };
        let y = of[0].yield_stress.unwrap();
        assert!(series(name).iter().all(|p| p.0 == y), "{name}");
        assert_eq!(series(name).len(), 2);
    }
    // The flow curve: the steady-shear table's (sigma, gammadot).
    let table = rheodisk_table::table::read(&dir.join("table.csv")).unwrap();
    assert_eq!(table.len(), 2);
    let curve: Vec<(f64, f64)> = table.iter().map(|r| (r.sigma, r.gammadot)).collect();
    let mut drawn_curve: Vec<(f64, f64)> = drawn
        .iter()
        .filter(|d| d.1.starts_with("flow curve"))
        .map(|d| (d.3, d.4))
        .collect();
    drawn_curve.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut expected = curve.clone();
    expected.sort_by(|a, b| b.1.total_cmp(&a.1));
    assert_eq!(drawn_curve, expected);
    redraws(&out.join(SWEEP_FIGURE).with_extension("py"));
    // figR4's recovery panel: each creep's strain over its strain at the
    // end of the creep ends at 1 - recoverable_fraction.
    let creep = csv_rows(&out.join("figR4_creep").with_extension("csv"));
    for r in rows.iter().filter(|r| r.protocol == "creep") {
        let name = format!("recovery sigma0 = {}", r.sigma0.unwrap());
        let of_row = |d: &&CsvRow| {
            d.0 == 1
                && d.1
                    .strip_prefix("recovery sigma0 = ")
                    .and_then(|x| x.parse::<f64>().ok())
                    == r.sigma0
        };
        let last = creep.iter().rfind(of_row);
        let last = last.unwrap_or_else(|| panic!("{name} in panel 1"));
        let expected = 1.0 - r.recoverable_fraction.unwrap();
        assert!(
            (last.4 - expected).abs() < 1e-9 * expected.abs().max(1.0),
            "{name}: {} vs {expected}",
            last.4
        );
    }
    redraws(&out.join("figR4_creep").with_extension("py"));
}
