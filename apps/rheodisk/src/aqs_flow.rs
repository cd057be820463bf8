//! `rheodisk aqs-flow`: the AQS yield stress of `rheodisk aqs` folders
//! beside the flow curves of a campaign table at the same `(phi, u)`: the
//! quasi-static limit `gammadot -> 0` against the lowest rates measured.

use crate::moduli::file_names;
use anyhow::{Context, Result, bail};
use clap::Args;
use rheodisk_campaign::TableRow;
use rheodisk_figures::plot::{Line, LineKind, Plot, Series, Stroke, render};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Options of `rheodisk aqs-flow`.
#[derive(Args)]
pub struct AqsFlowArgs {
    /// Output folders of `rheodisk aqs` (their summary.json).
    #[arg(required = true)]
    aqs: Vec<PathBuf>,
    /// A campaign table (table.csv, or the campaign folder holding it).
    #[arg(long)]
    table: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "runs/aqs-flow")]
    out: PathBuf,
}

/// One AQS folder's yield stress and the lowest-rate point of the flow
/// curve at its `(phi, u)`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub(crate) struct Comparison {
    pub phi: f64,
    pub u: f64,
    pub n_aqs: usize,
    pub sigma_aqs: f64,
    pub sigma_aqs_err: f64,
    /// Lowest rate of the flow curve.
    pub gammadot: f64,
    pub n_flow: usize,
    /// Seeds averaged at the lowest rate.
    pub seeds: usize,
    /// Seed mean at the lowest rate and its error (the seeds' errors
    /// combined, or their scatter if larger).
    pub sigma_flow: f64,
    pub sigma_flow_err: f64,
    /// `(sigma_flow - sigma_aqs)` over the combined error.
    pub deviation: f64,
}

/// What `rheodisk aqs` wrote in its summary.json (the fields read here).
#[derive(serde::Deserialize)]
struct AqsSummary {
    n: usize,
    phi: f64,
    u: f64,
    yield_stress: Option<rheodisk::Estimate>,
}

/// `rheodisk aqs-flow`.
pub fn run_aqs_flow(args: &AqsFlowArgs) -> Result<()> {
    let table_path = if args.table.is_dir() {
        args.table.join("table.csv")
    } else {
        args.table.clone()
    };
    let rows = rheodisk_campaign::table::read(&table_path)
        .with_context(|| format!("reading the campaign table {}", table_path.display()))?;
    let mut aqs = Vec::new();
    for dir in &args.aqs {
        let path = dir.join("summary.json");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("{}: not an output folder of rheodisk aqs", dir.display()))?;
        let s: AqsSummary =
            serde_json::from_str(&text).with_context(|| format!("reading {}", path.display()))?;
        let Some(y) = s.yield_stress else {
            bail!(
                "{}: the AQS run has no yield stress (too few points after its transient)",
                dir.display()
            );
        };
        aqs.push((dir.clone(), s.n, s.phi, s.u, y));
    }
    let mut comparisons = Vec::new();
    for (dir, n, phi, u, y) in &aqs {
        let Some(c) = compare(*n, *phi, *u, y.mean, y.err, &rows) else {
            bail!(
                "{}: the table {} has no flow curve at phi = {phi}, u = {u}",
                dir.display(),
                table_path.display()
            );
        };
        comparisons.push(c);
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    write_outputs(&args.out, &comparisons, &rows)
}

fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-12)
}

/// The flow curve's lowest-rate point at `(phi, u)` against the AQS value.
pub(crate) fn compare(
    n_aqs: usize,
    phi: f64,
    u: f64,
    sigma_aqs: f64,
    sigma_aqs_err: f64,
    rows: &[TableRow],
) -> Option<Comparison> {
    let curve: Vec<&TableRow> = rows
        .iter()
        .filter(|r| same(r.phi, phi) && same(r.u, u))
        .collect();
    let gammadot = curve.iter().map(|r| r.gammadot).fold(f64::NAN, f64::min);
    let lowest: Vec<&&TableRow> = curve
        .iter()
        .filter(|r| same(r.gammadot, gammadot))
        .collect();
    if lowest.is_empty() {
        return None;
    }
    let k = lowest.len() as f64;
    let mean = lowest.iter().map(|r| r.sigma).sum::<f64>() / k;
    let combined = lowest
        .iter()
        .map(|r| r.sigma_err.powi(2))
        .sum::<f64>()
        .sqrt()
        / k;
    let scatter = if lowest.len() > 1 {
        (lowest.iter().map(|r| (r.sigma - mean).powi(2)).sum::<f64>() / (k - 1.0) / k).sqrt()
    } else {
        0.0
    };
    let err = combined.max(scatter);
    Some(Comparison {
        phi,
        u,
        n_aqs,
        sigma_aqs,
        sigma_aqs_err,
        gammadot,
        n_flow: lowest[0].n,
        seeds: lowest.len(),
        sigma_flow: mean,
        sigma_flow_err: err,
        deviation: (mean - sigma_aqs) / (err.powi(2) + sigma_aqs_err.powi(2)).sqrt(),
    })
}

/// The seed-averaged flow curve at `(phi, u)`: `(gammadot, sigma, err)`.
fn flow_curve(phi: f64, u: f64, rows: &[TableRow]) -> Vec<(f64, f64, f64)> {
    let mut rates: Vec<f64> = rows
        .iter()
        .filter(|r| same(r.phi, phi) && same(r.u, u))
        .map(|r| r.gammadot)
        .collect();
    rates.sort_by(f64::total_cmp);
    rates.dedup_by(|a, b| same(*a, *b));
    rates
        .into_iter()
        .filter_map(|g| {
            let c = compare(0, phi, u, 0.0, 0.0, &filter_rate(rows, g))?;
            Some((g, c.sigma_flow, c.sigma_flow_err))
        })
        .collect()
}

fn filter_rate(rows: &[TableRow], g: f64) -> Vec<TableRow> {
    rows.iter()
        .filter(|r| same(r.gammadot, g))
        .cloned()
        .collect()
}

fn write_outputs(out: &Path, comparisons: &[Comparison], rows: &[TableRow]) -> Result<()> {
    let mut csv = String::from(
        "phi,u,n_aqs,sigma_aqs,sigma_aqs_err,gammadot,n_flow,seeds,sigma_flow,sigma_flow_err,deviation\n",
    );
    for c in comparisons {
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{}",
            c.phi,
            c.u,
            c.n_aqs,
            c.sigma_aqs,
            c.sigma_aqs_err,
            c.gammadot,
            c.n_flow,
            c.seeds,
            c.sigma_flow,
            c.sigma_flow_err,
            c.deviation
        )?;
    }
    std::fs::write(out.join("aqs_vs_flow.csv"), csv)?;
    let mut plot = Plot {
        title: "Quasi-static limit: AQS yield stress beside the flow curves".into(),
        x_label: "shear rate γ̇ / (ε / m d_s^2)^{1/2}".into(),
        y_label: "shear stress σ / (ε / d_s^2)".into(),
        x_log: true,
        y_log: true,
        ..Plot::default()
    };
    for (color, c) in comparisons.iter().enumerate() {
        let curve = flow_curve(c.phi, c.u, rows);
        // The band spans the plateau: the rates whose stress is within 3x
        // the AQS value (at least a decade from the lowest rate).
        let lo = curve.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
        let hi = curve
            .iter()
            .filter(|p| p.1 < 3.0 * c.sigma_aqs)
            .map(|p| p.0)
            .fold(10.0 * lo, f64::max);
        plot.series.push(Series {
            label: format!("φ = {}, u = {} (N = {})", c.phi, c.u, c.n_flow),
            color,
            points: curve,
        });
        let band = |s: f64| vec![(lo, s), (hi, s)];
        plot.lines.push(Line {
            label: Some(format!(
                "AQS σ_y = {:.3e} ± {:.1e} (N = {}), {:+.1} σ from the lowest rate",
                c.sigma_aqs, c.sigma_aqs_err, c.n_aqs, c.deviation
            )),
            color: Some(color),
            stroke: Stroke::Dashed,
            points: band(c.sigma_aqs),
            kind: LineKind::Law,
            ..Line::default()
        });
        for s in [c.sigma_aqs - c.sigma_aqs_err, c.sigma_aqs + c.sigma_aqs_err] {
            plot.lines.push(Line {
                color: Some(color),
                stroke: Stroke::Dotted,
                points: band(s),
                name: format!("AQS error band, φ = {}, u = {}", c.phi, c.u),
                kind: LineKind::Guide,
                ..Line::default()
            });
        }
    }
    let stem = out.join("aqs_vs_flow");
    let mut files = render(&plot, &stem)?;
    files.extend(rheodisk_figures::export::write(&plot, &stem)?);
    for c in comparisons {
        println!(
            "phi {} u {}: AQS {:.3e} +- {:.1e} (N {}), lowest rate {:e}: {:.3e} +- {:.1e} (N {}, {} seeds), {:+.1} sigma",
            c.phi,
            c.u,
            c.sigma_aqs,
            c.sigma_aqs_err,
            c.n_aqs,
            c.gammadot,
            c.sigma_flow,
            c.sigma_flow_err,
            c.n_flow,
            c.seeds,
            c.deviation
        );
    }
    println!("results in {} ({})", out.display(), file_names(&files));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(phi: f64, u: f64, gammadot: f64, seed: u64, sigma: f64, err: f64) -> TableRow {
        TableRow {
            phi,
            u,
            gammadot,
            n: 1000,
            seed,
            sigma,
            sigma_err: err,
            sigma_kinetic: 0.0,
            sigma_conservative: sigma,
            sigma_dissipative: 0.0,
            pressure: 0.0,
            pressure_err: 0.0,
            z: 4.0,
            z_err: 0.0,
            z_contact: 4.0,
            z_contact_err: 0.0,
            strain_start: 1.0,
            strain_end: 2.0,
            energy_balance: 1.0,
            slow_fraction: None,
            slow_fraction_err: None,
            rate_ratio: None,
            energy_ledger_closed: None,
            energy_ledger_err: None,
            wall_seconds: 0.0,
            started_from: String::new(),
            steps: 1,
            id: format!("p{seed}"),
        }
    }

    #[test]
    fn the_lowest_rate_of_the_matching_curve_is_seed_averaged() {
        let rows = vec![
            row(0.82, 2e-3, 1e-4, 1, 9.0, 0.1),
            row(0.82, 2e-3, 1e-5, 1, 2.0, 0.1),
            row(0.82, 2e-3, 1e-5, 2, 2.2, 0.1),
            row(0.82, 2e-4, 1e-6, 1, 50.0, 0.1),
            row(0.90, 2e-3, 1e-6, 1, 60.0, 0.1),
        ];
        let c = compare(256, 0.82, 2e-3, 1.9, 0.1, &rows).unwrap();
        assert_eq!((c.gammadot, c.seeds, c.n_flow), (1e-5, 2, 1000));
        assert!((c.sigma_flow - 2.1).abs() < 1e-12);
        // The seeds' scatter (0.1) is larger than their combined error
        // (0.0707), so it is the error.
        assert!(
            (c.sigma_flow_err - 0.1).abs() < 1e-12,
            "{}",
            c.sigma_flow_err
        );
        let expected = (2.1 - 1.9) / (0.02f64).sqrt();
        assert!((c.deviation - expected).abs() < 1e-12);
        assert!(compare(256, 0.85, 2e-3, 1.0, 0.1, &rows).is_none());
        let curve = flow_curve(0.82, 2e-3, &rows);
        assert_eq!(curve.len(), 2);
        assert_eq!(curve[1].0, 1e-4);
    }
}
