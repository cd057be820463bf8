//! `rheodisk aqs` and `rheodisk modes`: athermal quasi-static shear, and the
//! Hessian of a minimised packing (moduli, modes, density of states).

use anyhow::{Context, Result};
use clap::Args;
use rheodisk::config::SystemSpec;
use rheodisk::potential::PotentialSpec;
use rheodisk::{HarmonicAttractive, Hertzian, LeesEdwards, PairPotential, Particles, RunConfig};
use rheodisk_quasistatic::aqs::{self, AqsOutcome, AqsParams};
use rheodisk_quasistatic::minimise::minimise;
use rheodisk_quasistatic::{Hessian, Landscape, LowModes, MinimiseParams, Modes, Moduli};

/// Lowest modes listed in `rheodisk modes`'s summary.
const LOWEST: usize = 10;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What `aqs` and `modes` read from their RON file (every field optional).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuasistaticFile {
    /// The disks and the box, as in a run file.
    pub system: SystemSpec,
    /// The pair potential, as in a run file.
    pub potential: PotentialSpec,
    /// Seed of the random packing.
    pub seed: u64,
    /// The AQS settings (`aqs`); its `minimise` is also the minimisation of `modes`.
    pub aqs: AqsParams,
    /// Bins of the density of states (`modes`).
    pub bins: usize,
}

impl Default for QuasistaticFile {
    fn default() -> Self {
        Self {
            system: SystemSpec {
                n: 128,
                ..SystemSpec::default()
            },
            potential: PotentialSpec::default(),
            seed: 1,
            aqs: AqsParams::default(),
            bins: 40,
        }
    }
}

/// Options shared by `aqs` and `modes`: a file, then flags over it.
#[derive(Args)]
pub struct QuasistaticArgs {
    /// RON file with `system`, `potential`, `seed`, `aqs` and `bins` (all
    /// optional); the flags below override it. A run file's `system`,
    /// `potential` and `seed` are written the same way.
    file: Option<PathBuf>,
    /// Output folder (default: runs/aqs or runs/modes).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Number of disks.
    #[arg(long)]
    n: Option<usize>,
    /// Packing fraction.
    #[arg(long)]
    phi: Option<f64>,
    /// Attraction u of the harmonic-attractive potential (Eq. 1).
    #[arg(long)]
    u: Option<f64>,
    /// Seed of the random packing.
    #[arg(long)]
    seed: Option<u64>,
    /// Strain of an affine step.
    #[arg(long, allow_negative_numbers = true)]
    dgamma: Option<f64>,
    /// Total strain.
    #[arg(long)]
    strain: Option<f64>,
    /// Strain discarded before the yield-stress average.
    #[arg(long)]
    transient: Option<f64>,
    /// Largest force |F_i| the minimiser leaves (eps / d_s).
    #[arg(long)]
    tolerance: Option<f64>,
    /// Print the resolved options and exit.
    #[arg(long)]
    print_config: bool,
}

impl QuasistaticArgs {
    fn resolve(&self) -> Result<QuasistaticFile> {
        let mut f = match &self.file {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("reading {}", path.display()))?;
                ron::from_str(text.strip_prefix('\u{feff}').unwrap_or(&text))
                    .with_context(|| format!("in {}", path.display()))?
            }
            None => QuasistaticFile::default(),
        };
        if let Some(n) = self.n {
            f.system.n = n;
        }
        if let Some(phi) = self.phi {
            f.system.phi = phi;
        }
        if let Some(u) = self.u {
            f.potential = PotentialSpec::HarmonicAttractive { u, eps: 1.0 };
        }
        if let Some(seed) = self.seed {
            f.seed = seed;
        }
        if let Some(x) = self.dgamma {
            f.aqs.dgamma = x;
        }
        if let Some(x) = self.strain {
            f.aqs.strain = x;
        }
        if let Some(x) = self.transient {
            f.aqs.transient = x;
        }
        if let Some(x) = self.tolerance {
            f.aqs.minimise.force_tolerance = x;
        }
        // The facade validates system and potential as it does for a run.
        let run = RunConfig {
            system: f.system,
            potential: f.potential,
            seed: f.seed,
            ..RunConfig::default()
        };
        run.validate()?;
        f.aqs.validate()?;
        Ok(f)
    }

    fn out(&self, default: &str) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| Path::new("runs").join(default))
    }
}

/// The random packing of the options in its Lees-Edwards box at strain 0.
pub(crate) fn packing(f: &QuasistaticFile) -> Result<(Particles, LeesEdwards)> {
    let run = RunConfig {
        system: f.system,
        seed: f.seed,
        ..RunConfig::default()
    };
    let recipe = run.packing();
    let (lx, ly) = recipe.box_lengths();
    let mut p = recipe.generate();
    p.mass.iter_mut().for_each(|m| *m = f.system.mass);
    Ok((p, LeesEdwards::new(lx, ly, 0.0)?))
}

/// `rheodisk aqs`.
pub fn run_aqs(args: &QuasistaticArgs) -> Result<()> {
    let f = args.resolve()?;
    if args.print_config {
        println!("{}", to_ron(&f));
        return Ok(());
    }
    match f.potential {
        PotentialSpec::HarmonicAttractive { u, eps } => {
            aqs_with(&f, &HarmonicAttractive::with_eps(u, eps)?, &args.out("aqs"))
        }
        PotentialSpec::Hertzian { eps } => aqs_with(&f, &Hertzian::new(eps)?, &args.out("aqs")),
    }
}

fn to_ron(f: &QuasistaticFile) -> String {
    ron::ser::to_string_pretty(f, ron::ser::PrettyConfig::new()).expect("options serialise")
}

fn u_of(spec: PotentialSpec) -> f64 {
    spec.attraction()
}

#[derive(Serialize)]
struct AqsSummary<'a> {
    n: usize,
    phi: f64,
    u: f64,
    dgamma: f64,
    strain: f64,
    transient: f64,
    yield_stress: Option<rheodisk::Estimate>,
    z: Option<rheodisk::Estimate>,
    pressure: Option<rheodisk::Estimate>,
    events: usize,
    events_in_window: usize,
    mean_stress_drop_in_window: f64,
    minimiser_iterations: u64,
    wall_seconds: f64,
    options: &'a QuasistaticFile,
}

fn aqs_with<P: PairPotential>(f: &QuasistaticFile, pot: &P, out: &Path) -> Result<()> {
    let (mut p, mut b) = packing(f)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let t0 = Instant::now();
    let every = (f.aqs.steps() / 20).max(1);
    let mut k = 0u64;
    let outcome = aqs::run(&mut p, &mut b, pot, &f.aqs, |pt, _, _, _| {
        if k.is_multiple_of(every) {
            eprintln!(
                "strain {:.4}: sigma {:.5e}, z {:.3}, {} iterations",
                pt.strain, pt.sigma, pt.z, pt.iterations
            );
        }
        k += 1;
    })?;
    let secs = t0.elapsed().as_secs_f64();
    write_aqs(out, f, &outcome, secs)?;
    let y = outcome.yield_stress;
    match y {
        Some(y) => println!(
            "AQS yield stress {:.5e} +- {:.1e} ({} events, {} minimiser iterations, {:.1} s)",
            y.mean,
            y.err,
            outcome.events.len(),
            outcome.iterations,
            secs
        ),
        None => println!("too few points in the window for a yield stress"),
    }
    println!("results in {}", out.display());
    Ok(())
}

fn write_aqs(out: &Path, f: &QuasistaticFile, o: &AqsOutcome, secs: f64) -> Result<()> {
    let mut csv = String::from("strain,sigma,pressure,energy,z,max_force,iterations\n");
    for p in &o.points {
        writeln!(
            csv,
            "{},{},{},{},{},{},{}",
            p.strain, p.sigma, p.pressure, p.energy, p.z, p.max_force, p.iterations
        )?;
    }
    std::fs::write(out.join("aqs.csv"), csv)?;
    let mut ev = String::from("step,strain,stress_drop,energy_drop,moved,max_displacement\n");
    for e in &o.events {
        writeln!(
            ev,
            "{},{},{},{},{},{}",
            e.step, e.strain, e.stress_drop, e.energy_drop, e.moved, e.max_displacement
        )?;
    }
    std::fs::write(out.join("events.csv"), ev)?;
    let start = o.points[0].strain;
    let window: Vec<_> = o
        .events
        .iter()
        .filter(|e| e.strain - start >= f.aqs.transient)
        .collect();
    let drops: f64 = window.iter().map(|e| e.stress_drop).sum();
    let summary = AqsSummary {
        n: f.system.n,
        phi: f.system.phi,
        u: u_of(f.potential),
        dgamma: f.aqs.dgamma,
        strain: f.aqs.strain,
        transient: f.aqs.transient,
        yield_stress: o.yield_stress,
        z: o.z,
        pressure: o.pressure,
        events: o.events.len(),
        events_in_window: window.len(),
        mean_stress_drop_in_window: if window.is_empty() {
            0.0
        } else {
            drops / window.len() as f64
        },
        minimiser_iterations: o.iterations,
        wall_seconds: secs,
        options: f,
    };
    std::fs::write(
        out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    std::fs::write(out.join("options.ron"), to_ron(f))?;
    let line: Vec<(f64, f64)> = o.points.iter().map(|p| (p.strain, p.sigma)).collect();
    let marks: Vec<(f64, f64)> = o
        .events
        .iter()
        .map(|e| (e.strain, o.points[e.step as usize - 1].sigma))
        .collect();
    let mut title = format!(
        "AQS, N = {}, phi = {}, u = {}",
        f.system.n,
        f.system.phi,
        u_of(f.potential)
    );
    if let Some(y) = o.yield_stress {
        write!(title, ": sigma_y = {:.3e} +- {:.1e}", y.mean, y.err)?;
    }
    let svg = line_svg(&title, "strain", "sigma", &line, &marks, y_line(o));
    std::fs::write(out.join("aqs.svg"), svg)?;
    Ok(())
}

fn y_line(o: &AqsOutcome) -> Option<f64> {
    o.yield_stress.map(|y| y.mean)
}

#[derive(Serialize)]
struct ModesSummary<'a> {
    n: usize,
    phi: f64,
    u: f64,
    energy_per_disk: f64,
    max_force: f64,
    z: f64,
    moduli: Option<Moduli>,
    /// `z_network - 4`.
    dz: f64,
    cholesky_error: Option<String>,
    spectral_moduli: Option<Moduli>,
    lowest_eigenvalues: Vec<f64>,
    lowest_participation: Vec<f64>,
    dense_skipped: Option<String>,
    seconds_lanczos: Option<f64>,
    seconds_minimise: f64,
    seconds_assemble: f64,
    seconds_cholesky_solve: f64,
    seconds_dense_eigen: Option<f64>,
    pairs: usize,
    options: &'a QuasistaticFile,
}

/// `rheodisk modes`.
pub fn run_modes(args: &QuasistaticArgs) -> Result<()> {
    let f = args.resolve()?;
    if args.print_config {
        println!("{}", to_ron(&f));
        return Ok(());
    }
    match f.potential {
        PotentialSpec::HarmonicAttractive { u, eps } => modes_with(
            &f,
            &HarmonicAttractive::with_eps(u, eps)?,
            &args.out("modes"),
        ),
        PotentialSpec::Hertzian { eps } => modes_with(&f, &Hertzian::new(eps)?, &args.out("modes")),
    }
}

fn modes_with<P: PairPotential>(f: &QuasistaticFile, pot: &P, out: &Path) -> Result<()> {
    let (mut p, b) = packing(f)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let t = Instant::now();
    let mut land = Landscape::new(*pot, p.max_diameter())?;
    let min: MinimiseParams = f.aqs.minimise;
    let info = minimise(&mut land, &mut p, &b, &min)?;
    let seconds_minimise = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let h = Hessian::at_minimum(&p, &b, pot, min.force_tolerance)?;
    let seconds_assemble = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let chol = h.moduli();
    let seconds_cholesky_solve = t.elapsed().as_secs_f64();
    let net = h.network();
    let (mut modes, mut dense_skipped, mut seconds_dense) = (None, None, None);
    if 2 * net.mobile <= rheodisk_quasistatic::hessian::DENSE_LIMIT {
        let t = Instant::now();
        modes = Some(Modes::dense(&h)?);
        seconds_dense = Some(t.elapsed().as_secs_f64());
    } else {
        dense_skipped = Some(format!(
            "{} degrees of freedom exceed the dense limit {}: the lowest {LOWEST} modes by sparse Lanczos instead",
            2 * net.mobile,
            rheodisk_quasistatic::hessian::DENSE_LIMIT
        ));
    }
    let (mut low, mut seconds_lanczos) = (None, None);
    if modes.is_none() && chol.is_ok() {
        let t = Instant::now();
        low = Some(LowModes::lanczos(&h, LOWEST)?);
        seconds_lanczos = Some(t.elapsed().as_secs_f64());
    }
    let summary = ModesSummary {
        n: f.system.n,
        phi: f.system.phi,
        u: u_of(f.potential),
        energy_per_disk: info.eval.energy / p.len() as f64,
        max_force: info.eval.max_force,
        z: info.eval.z(p.len()),
        moduli: chol.as_ref().ok().copied(),
        dz: net.z - 4.0,
        cholesky_error: chol.as_ref().err().map(|e| e.to_string()),
        spectral_moduli: modes.as_ref().map(|m| m.moduli),
        lowest_eigenvalues: match (&modes, &low) {
            (Some(m), _) => m.eigenvalues.iter().take(LOWEST).copied().collect(),
            (None, Some(l)) => l.eigenvalues.clone(),
            (None, None) => Vec::new(),
        },
        lowest_participation: match (&modes, &low) {
            (Some(m), _) => m.participation.iter().take(LOWEST).copied().collect(),
            (None, Some(l)) => l.participation.clone(),
            (None, None) => Vec::new(),
        },
        seconds_lanczos,
        dense_skipped,
        seconds_minimise,
        seconds_assemble,
        seconds_cholesky_solve,
        seconds_dense_eigen: seconds_dense,
        pairs: h.pairs().len(),
        options: f,
    };
    std::fs::write(
        out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    std::fs::write(out.join("options.ron"), to_ron(f))?;
    println!(
        "N = {}, phi = {}, u = {}: {} rattlers, z = {:.4}, network z = {:.4} (dz = {:.4})",
        f.system.n,
        f.system.phi,
        u_of(f.potential),
        net.rattlers,
        summary.z,
        net.z,
        summary.dz
    );
    match &chol {
        Ok(m) => println!(
            "G = {:.5e} (affine {:.5e}), K = {:.5e} (affine {:.5e}), p = {:.5e}",
            m.shear, m.shear_affine, m.bulk, m.bulk_affine, m.pressure
        ),
        Err(e) => println!("moduli by Cholesky: {e}"),
    }
    println!(
        "minimise {:.2} s, Hessian assembly {:.3} s, Cholesky + solve {:.3} s",
        seconds_minimise, seconds_assemble, seconds_cholesky_solve
    );
    if let Some(m) = &modes {
        println!(
            "spectral G = {:.5e}, K = {:.5e}; lowest eigenvalues {:?}; dense eigen {:.2} s",
            m.moduli.shear,
            m.moduli.bulk,
            &summary.lowest_eigenvalues[..summary.lowest_eigenvalues.len().min(4)],
            seconds_dense.unwrap_or(0.0)
        );
        let mut csv = String::from("index,eigenvalue,omega,participation\n");
        for (k, (l, pr)) in m.eigenvalues.iter().zip(&m.participation).enumerate() {
            writeln!(csv, "{k},{l},{},{pr}", l.max(0.0).sqrt())?;
        }
        std::fs::write(out.join("eigenvalues.csv"), csv)?;
        let dos = m.density_of_states(f.bins.max(1));
        let mut csv = String::from("omega,dos\n");
        for (w, d) in &dos {
            writeln!(csv, "{w},{d}")?;
        }
        std::fs::write(out.join("dos.csv"), csv)?;
        let title = format!(
            "density of states, N = {}, phi = {}, u = {}",
            f.system.n,
            f.system.phi,
            u_of(f.potential)
        );
        std::fs::write(
            out.join("dos.svg"),
            line_svg(&title, "omega", "D(omega)", &dos, &[], None),
        )?;
    }
    if let (Some(l), Some(secs)) = (&low, seconds_lanczos) {
        println!(
            "lowest eigenvalues by Lanczos {:?} ({} vectors, {:.2} s)",
            &l.eigenvalues[..l.eigenvalues.len().min(4)],
            l.iterations,
            secs
        );
    }
    println!("results in {}", out.display());
    Ok(())
}

/// A small SVG line plot: `line` as a polyline, `marks` as red circles,
/// `level` as a dashed horizontal line.
fn line_svg(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    line: &[(f64, f64)],
    marks: &[(f64, f64)],
    level: Option<f64>,
) -> String {
    let (w, h, m) = (720.0, 440.0, 60.0);
    let xs = line.iter().map(|p| p.0);
    let ys = line.iter().map(|p| p.1).chain(level);
    let (x0, x1) = (
        xs.clone().fold(f64::INFINITY, f64::min),
        xs.fold(f64::NEG_INFINITY, f64::max),
    );
    let (y0, y1) = (
        ys.clone().fold(f64::INFINITY, f64::min).min(0.0),
        ys.fold(f64::NEG_INFINITY, f64::max),
    );
    let sx = |x: f64| m + (x - x0) / (x1 - x0).max(1e-300) * (w - 2.0 * m);
    let sy = |y: f64| h - m - (y - y0) / (y1 - y0).max(1e-300) * (h - 2.0 * m);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"13\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    let _ = writeln!(
        s,
        "<rect x=\"{m}\" y=\"{m}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/>",
        w - 2.0 * m,
        h - 2.0 * m
    );
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{title}</text>",
        w / 2.0,
        m / 2.0
    );
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{xlabel}</text>",
        w / 2.0,
        h - 15.0
    );
    let _ = writeln!(
        s,
        "<text x=\"15\" y=\"{}\" transform=\"rotate(-90 15 {})\" text-anchor=\"middle\">{ylabel}</text>",
        h / 2.0,
        h / 2.0
    );
    for k in 0..=4 {
        let fx = x0 + (x1 - x0) * k as f64 / 4.0;
        let fy = y0 + (y1 - y0) * k as f64 / 4.0;
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{fx:.3}</text>",
            sx(fx),
            h - m + 16.0
        );
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{fy:.2e}</text>",
            m - 4.0,
            sy(fy) + 4.0
        );
    }
    if let Some(l) = level {
        let _ = writeln!(
            s,
            "<line x1=\"{m}\" x2=\"{}\" y1=\"{y}\" y2=\"{y}\" stroke=\"gray\" stroke-dasharray=\"6 4\"/>",
            w - m,
            y = sy(l)
        );
    }
    s.push_str("<polyline fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"1.2\" points=\"");
    for (x, y) in line {
        let _ = write!(s, "{:.2},{:.2} ", sx(*x), sy(*y));
    }
    s.push_str("\"/>\n");
    for (x, y) in marks {
        let _ = writeln!(
            s,
            "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"2.5\" fill=\"#d62728\"/>",
            sx(*x),
            sy(*y)
        );
    }
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The options file round-trips through RON, takes partial files and
    /// refuses unknown fields.
    #[test]
    fn options_file_parses() {
        let f = QuasistaticFile::default();
        let back: QuasistaticFile = ron::from_str(&to_ron(&f)).unwrap();
        assert_eq!(back, f);
        let partial: QuasistaticFile =
            ron::from_str("(system: (n: 64, phi: 0.9), aqs: (dgamma: 1e-4))").unwrap();
        assert_eq!((partial.system.n, partial.aqs.dgamma), (64, 1e-4));
        assert_eq!(partial.aqs.strain, AqsParams::default().strain);
        assert!(ron::from_str::<QuasistaticFile>("(dgamma: 1e-4)").is_err());
    }
}
