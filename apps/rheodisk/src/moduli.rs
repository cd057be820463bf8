//! `rheodisk moduli`: the linear shear modulus `g_lin` of minimised packings
//! from their Hessian (`G = G_affine - Xi^T H^+ Xi`, rattlers removed) over
//! a series of packing fractions, attractions and seeds, against the excess
//! coordination `dz = z - 4` of the rigid network, with the power law
//! `G = A dz^beta` fitted per attraction.

use crate::aqs::{QuasistaticFile, packing};
use anyhow::{Context, Result, bail};
use clap::Args;
use rheodisk::potential::PotentialSpec;
use rheodisk::{HarmonicAttractive, RunConfig};
use rheodisk_figures::plot::{Line, LineKind, Plot, Series, Stroke, render};
use rheodisk_quasistatic::minimise::minimise;
use rheodisk_quasistatic::{Hessian, Landscape, MinimiseParams};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Options of `rheodisk moduli`.
#[derive(Args)]
pub struct ModuliArgs {
    /// Packing fractions, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [0.85, 0.87, 0.90, 0.95])]
    phi: Vec<f64>,
    /// Attractions u of Eq. 1, comma-separated (0: repulsive).
    #[arg(long, value_delimiter = ',', default_values_t = [0.0])]
    u: Vec<f64>,
    /// Seeds of the random packings, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [1, 2, 3])]
    seeds: Vec<u64>,
    /// Number of disks.
    #[arg(long, default_value_t = 256)]
    n: usize,
    /// Largest force |F_i| the minimiser leaves (eps / d_s).
    #[arg(long, default_value_t = 1e-12)]
    tolerance: f64,
    /// Output folder.
    #[arg(long, default_value = "runs/moduli")]
    out: PathBuf,
}

/// One minimised packing and its moduli.
#[derive(Debug, Clone, Serialize)]
struct Point {
    phi: f64,
    u: f64,
    seed: u64,
    /// Mean interacting pairs a disk, rattlers included.
    z: f64,
    /// Mean contacts a disk of the rigid network.
    z_network: f64,
    dz: f64,
    rattlers: usize,
    shear: f64,
    shear_affine: f64,
    bulk: f64,
    bulk_affine: f64,
    pressure: f64,
    seconds: f64,
}

/// `G = A dz^beta` by least squares in logs over one attraction's packings.
#[derive(Debug, Clone, Copy, Serialize)]
struct PowerLaw {
    u: f64,
    points: usize,
    prefactor: f64,
    exponent: f64,
    /// Standard error of the exponent from the scatter about the line.
    exponent_err: f64,
}

#[derive(Serialize)]
struct ModuliSummary<'a> {
    n: usize,
    force_tolerance: f64,
    points: &'a [Point],
    /// Packings whose network has no positive shear modulus (below
    /// rigidity), or whose Cholesky failed, with the reason.
    skipped: &'a [(f64, f64, u64, String)],
    fits: &'a [PowerLaw],
}

/// `rheodisk moduli`.
pub fn run_moduli(args: &ModuliArgs) -> Result<()> {
    for (field, empty) in [
        ("--phi", args.phi.is_empty()),
        ("--u", args.u.is_empty()),
        ("--seeds", args.seeds.is_empty()),
    ] {
        if empty {
            bail!("{field}: an empty list; give at least one value");
        }
    }
    if !(args.tolerance > 0.0 && args.tolerance.is_finite()) {
        bail!(
            "--tolerance: {} is not allowed; the force tolerance is a finite number > 0",
            args.tolerance
        );
    }
    // Every combination is checked as a run file before any minimisation.
    let mut files = Vec::new();
    for &u in &args.u {
        for &phi in &args.phi {
            for &seed in &args.seeds {
                let mut f = QuasistaticFile {
                    potential: PotentialSpec::HarmonicAttractive { u, eps: 1.0 },
                    seed,
                    ..QuasistaticFile::default()
                };
                f.system.n = args.n;
                f.system.phi = phi;
                f.aqs.minimise.force_tolerance = args.tolerance;
                RunConfig {
                    system: f.system,
                    potential: f.potential,
                    seed,
                    ..RunConfig::default()
                }
                .validate()?;
                f.aqs.validate()?;
                files.push((u, f));
            }
        }
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let (mut points, mut skipped) = (Vec::new(), Vec::new());
    for (k, (u, f)) in files.iter().enumerate() {
        let t = Instant::now();
        let (phi, seed) = (f.system.phi, f.seed);
        match measure(f, *u) {
            Ok((mut p, None)) => {
                p.seconds = t.elapsed().as_secs_f64();
                eprintln!(
                    "[{}/{}] phi {phi} u {u} seed {seed}: dz {:.4}, G {:.4e} (affine {:.4e}), {:.1} s",
                    k + 1,
                    files.len(),
                    p.dz,
                    p.shear,
                    p.shear_affine,
                    p.seconds
                );
                points.push(p);
            }
            Ok((_, Some(why))) | Err(why) => {
                eprintln!(
                    "[{}/{}] phi {phi} u {u} seed {seed}: skipped, {why}",
                    k + 1,
                    files.len()
                );
                skipped.push((phi, *u, seed, why));
            }
        }
    }
    let fits: Vec<PowerLaw> = args
        .u
        .iter()
        .filter_map(|&u| power_law(u, &points))
        .collect();
    write_outputs(args, &points, &skipped, &fits)
}

/// Minimises the packing of `f` and measures its moduli; the reason when
/// the network has no shear modulus.
fn measure(f: &QuasistaticFile, u: f64) -> Result<(Point, Option<String>), String> {
    let pot = HarmonicAttractive::new(u).map_err(|e| e.to_string())?;
    let (mut p, b) = packing(f).map_err(|e| e.to_string())?;
    let mut land = Landscape::new(pot, p.max_diameter()).map_err(|e| e.to_string())?;
    let min: MinimiseParams = f.aqs.minimise;
    let info = minimise(&mut land, &mut p, &b, &min).map_err(|e| e.to_string())?;
    let h = Hessian::at_minimum(&p, &b, &pot, min.force_tolerance).map_err(|e| e.to_string())?;
    let m = h.moduli().map_err(|e| e.to_string())?;
    let point = Point {
        phi: f.system.phi,
        u,
        seed: f.seed,
        z: info.eval.z(p.len()),
        z_network: m.z_network,
        dz: m.z_network - 4.0,
        rattlers: m.rattlers,
        shear: m.shear,
        shear_affine: m.shear_affine,
        bulk: m.bulk,
        bulk_affine: m.bulk_affine,
        pressure: m.pressure,
        seconds: 0.0,
    };
    let why = (!(point.shear > 0.0 && point.dz > 0.0)).then(|| {
        format!(
            "no rigid network (G = {:.3e}, dz = {:.4})",
            point.shear, point.dz
        )
    });
    Ok((point, why))
}

/// The least-squares line through `(ln dz, ln G)` of attraction `u`.
fn power_law(u: f64, points: &[Point]) -> Option<PowerLaw> {
    let xy: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.u.to_bits() == u.to_bits())
        .map(|p| (p.dz.ln(), p.shear.ln()))
        .collect();
    let n = xy.len();
    if n < 3 {
        return None;
    }
    let nf = n as f64;
    let (mx, my) = (
        xy.iter().map(|p| p.0).sum::<f64>() / nf,
        xy.iter().map(|p| p.1).sum::<f64>() / nf,
    );
    let sxx: f64 = xy.iter().map(|p| (p.0 - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let sxy: f64 = xy.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let beta = sxy / sxx;
    let a = my - beta * mx;
    let rss: f64 = xy.iter().map(|p| (p.1 - a - beta * p.0).powi(2)).sum();
    Some(PowerLaw {
        u,
        points: n,
        prefactor: a.exp(),
        exponent: beta,
        exponent_err: (rss / (nf - 2.0) / sxx).sqrt(),
    })
}

fn write_outputs(
    args: &ModuliArgs,
    points: &[Point],
    skipped: &[(f64, f64, u64, String)],
    fits: &[PowerLaw],
) -> Result<()> {
    let out = &args.out;
    let mut csv = String::from(
        "phi,u,seed,z,z_network,dz,rattlers,shear,shear_affine,bulk,bulk_affine,pressure,seconds\n",
    );
    for p in points {
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{:.3}",
            p.phi,
            p.u,
            p.seed,
            p.z,
            p.z_network,
            p.dz,
            p.rattlers,
            p.shear,
            p.shear_affine,
            p.bulk,
            p.bulk_affine,
            p.pressure,
            p.seconds
        )?;
    }
    std::fs::write(out.join("moduli.csv"), csv)?;
    let summary = ModuliSummary {
        n: args.n,
        force_tolerance: args.tolerance,
        points,
        skipped,
        fits,
    };
    std::fs::write(
        out.join("moduli.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    let plot = figure(args, points, fits);
    let stem = out.join("g_lin");
    let mut files = render(&plot, &stem)?;
    files.extend(rheodisk_figures::export::write(&plot, &stem)?);
    for f in fits {
        println!(
            "u = {}: G = {:.4} dz^({:.3} +- {:.3}) over {} packings",
            f.u, f.prefactor, f.exponent, f.exponent_err, f.points
        );
    }
    println!(
        "{} packings measured, {} skipped; results in {} ({})",
        points.len(),
        skipped.len(),
        out.display(),
        file_names(&files)
    );
    Ok(())
}

/// `G` against `dz`, log-log: one series per attraction, its power law,
/// and the linear law `G ~ dz` of harmonic repulsive packings as a guide.
fn figure(args: &ModuliArgs, points: &[Point], fits: &[PowerLaw]) -> Plot {
    let mut plot = Plot {
        title: format!("Linear shear modulus of minimised packings, N = {}", args.n),
        x_label: "Δz = z - 4 (rigid network, rattlers removed)".into(),
        y_label: "shear modulus G / (ε / d_s^2)".into(),
        x_log: true,
        y_log: true,
        ..Plot::default()
    };
    for (c, &u) in args.u.iter().enumerate() {
        let pts: Vec<(f64, f64, f64)> = points
            .iter()
            .filter(|p| p.u.to_bits() == u.to_bits())
            .map(|p| (p.dz, p.shear, 0.0))
            .collect();
        if pts.is_empty() {
            continue;
        }
        plot.series.push(Series {
            label: format!("u = {u}"),
            color: c,
            points: pts,
        });
        if let Some(f) = fits.iter().find(|f| f.u.to_bits() == u.to_bits()) {
            let (lo, hi) = dz_range(points, Some(u));
            plot.lines.push(Line {
                label: Some(format!(
                    "u = {u}: G = {:.3} Δz^β, β = {:.2} ± {:.2}",
                    f.prefactor, f.exponent, f.exponent_err
                )),
                color: Some(c),
                points: log_line(lo, hi, |x| f.prefactor * x.powf(f.exponent)),
                kind: LineKind::Fit,
                ..Line::default()
            });
        }
    }
    if let Some(f) = fits.first() {
        // Slope 1 through the first fit's geometric middle.
        let (lo, hi) = dz_range(points, None);
        let mid = (lo * hi).sqrt();
        let g_mid = f.prefactor * mid.powf(f.exponent);
        plot.lines.push(Line {
            label: Some("G ∝ Δz (guide)".into()),
            stroke: Stroke::Dotted,
            points: log_line(lo, hi, |x| g_mid * x / mid),
            kind: LineKind::Guide,
            ..Line::default()
        });
    }
    plot
}

/// The file names of `files`, comma-separated.
pub(crate) fn file_names(files: &[PathBuf]) -> String {
    files
        .iter()
        .filter_map(|f| f.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect::<Vec<_>>()
        .join(", ")
}

fn dz_range(points: &[Point], u: Option<f64>) -> (f64, f64) {
    points
        .iter()
        .filter(|p| u.is_none_or(|u| p.u.to_bits() == u.to_bits()))
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
            (lo.min(p.dz), hi.max(p.dz))
        })
}

fn log_line(lo: f64, hi: f64, f: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    (0..=40)
        .map(|k| {
            let x = lo * (hi / lo).powf(k as f64 / 40.0);
            (x, f(x))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(u: f64, dz: f64, shear: f64) -> Point {
        Point {
            phi: 0.9,
            u,
            seed: 1,
            z: 4.0 + dz,
            z_network: 4.0 + dz,
            dz,
            rattlers: 0,
            shear,
            shear_affine: 0.4,
            bulk: 1.0,
            bulk_affine: 1.0,
            pressure: 0.01,
            seconds: 0.0,
        }
    }

    #[test]
    fn the_power_law_of_exact_points_is_exact_and_other_attractions_stay_out() {
        let mut pts: Vec<Point> = [0.1, 0.3, 0.6, 1.2]
            .iter()
            .map(|&dz| point(0.0, dz, 0.12 * f64::powf(dz, 1.1)))
            .collect();
        pts.push(point(2e-4, 0.5, 10.0));
        let f = power_law(0.0, &pts).unwrap();
        assert_eq!(f.points, 4);
        assert!((f.exponent - 1.1).abs() < 1e-12, "{}", f.exponent);
        assert!((f.prefactor - 0.12).abs() < 1e-12, "{}", f.prefactor);
        assert!(f.exponent_err < 1e-10);
        assert!(power_law(2e-4, &pts).is_none(), "one packing is no fit");
    }
}
