//! `rheodisk`: shear attractive soft disks, measure and fit their rheology.

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use rheodisk::RunConfig;
use rheodisk::run::{self, Progress, RunOutcome};
use std::path::{Path, PathBuf};

mod aqs;
mod aqs_flow;
mod bench;
mod figures;
mod fit;
mod moduli;
mod picture;
mod sweep;

#[derive(Parser)]
#[command(
    name = "rheodisk",
    version,
    about = "Rheology of sheared attractive soft disks",
    after_help = "Errors print without a stack backtrace; RHEODISK_BACKTRACE=1 adds one."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one state point under imposed shear rate (built-in default without FILE).
    Run {
        /// RON run file; without it, the built-in default (phi 0.82, u 2e-4, N 1000, gammadot 1e-3).
        file: Option<PathBuf>,
        /// Output folder (default: runs/<name of the run file, or "default">).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Continue the run in this folder from its checkpoint.
        #[arg(long, conflicts_with_all = ["file", "out"])]
        resume: Option<PathBuf>,
        /// With --resume: extend the run (finished or not) to this total strain.
        #[arg(long, allow_negative_numbers = true)]
        strain: Option<f64>,
        /// Print the resolved configuration and exit.
        #[arg(long)]
        print_config: bool,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Measure the cost of the real pipeline in ns per atom-step.
    Bench(bench::BenchArgs),
    /// Run a campaign: a grid of state points, rate sweeps from high to low rate.
    Sweep(sweep::SweepArgs),
    /// Run some state points of a campaign folder (what row's workflow calls).
    SweepPoint(sweep::SweepPointArgs),
    /// Draw the study's figures (PNG, SVG): 1-4 from a campaign table, 5 from a run folder, S1 from --stress runs.
    Figures(figures::FiguresArgs),
    /// Fit a rheology model to a flow curve (CSV, summary.json files, run folders or a campaign table).
    Fit(fit::FitArgs),
    /// Draw a configuration (PNG, SVG): a trajectory frame, a LAMMPS data file or a run folder's state.
    Render(picture::RenderArgs),
    /// Make a movie (GIF, or MP4 with ffmpeg) of a trajectory.
    Movie(picture::MovieArgs),
    /// Write a configuration as a LAMMPS data file, GSD or extended XYZ.
    Export(picture::ExportArgs),
    /// Athermal quasi-static shear: stress-strain curve, plastic events, AQS yield stress.
    Aqs(aqs::QuasistaticArgs),
    /// The AQS yield stress of aqs folders beside a campaign table's flow curves at the same phi and u (CSV, figure).
    AqsFlow(aqs_flow::AqsFlowArgs),
    /// Minimise a packing, then its Hessian: moduli, lowest modes, density of states.
    Modes(aqs::QuasistaticArgs),
    /// The linear shear modulus from the Hessian over phi, u and seeds, against dz = z - 4 (CSV, JSON, figure).
    Moduli(moduli::ModuliArgs),
}

/// Runs the command; a failure prints as `error: ...` with its causes, one
/// a line, and no stack backtrace (whatever `RUST_BACKTRACE` says) unless
/// `RHEODISK_BACKTRACE=1` asks for one. Exit code 1.
fn main() -> std::process::ExitCode {
    match run_command(Cli::parse().command) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            if std::env::var("RHEODISK_BACKTRACE").is_ok_and(|v| v == "1") {
                eprintln!("{}", e.backtrace());
            }
            std::process::ExitCode::FAILURE
        }
    }
}

fn run_command(command: Command) -> Result<()> {
    match command {
        Command::Run {
            file,
            out,
            resume,
            strain,
            print_config,
            quiet,
        } => {
            if let Some(dir) = resume {
                let outcome = match strain {
                    Some(s) => run::extend(&dir, s, &mut progress_bar(quiet, "extending"))
                        .with_context(|| {
                            format!("extending the run in {} to strain {s}", dir.display())
                        })?,
                    None => run::resume(&dir, &mut progress_bar(quiet, "resuming"))
                        .with_context(|| format!("resuming the run in {}", dir.display()))?,
                };
                report(&outcome);
                return Ok(());
            }
            if let Some(s) = strain {
                // Before any work: a new run's length is its run file's.
                bail!(
                    "--strain {s}: extends a run with --resume DIR (a new run's length is run.strain in its run file)"
                );
            }
            let (config, name) = match &file {
                Some(path) => (load_config(path)?, stem(path)),
                None => (RunConfig::default(), "default".to_owned()),
            };
            if print_config {
                print!("{}", config.to_ron());
                return Ok(());
            }
            let dir = out.unwrap_or_else(|| Path::new("runs").join(name));
            if dir.join(run::CHECKPOINT_FILE).exists() || dir.join(run::SUMMARY_FILE).exists() {
                bail!(
                    "{} already holds a run; use `rheodisk run --resume {}` to continue it, or choose another --out",
                    dir.display(),
                    dir.display()
                );
            }
            eprintln!("run folder: {}", dir.display());
            let e = config.estimate();
            let seconds = e.core_hours * 3600.0;
            let cost = if seconds < 120.0 {
                format!("{seconds:.0} core-seconds")
            } else if seconds < 7200.0 {
                format!("{:.0} core-minutes", seconds / 60.0)
            } else {
                format!("{:.1} core-hours", e.core_hours)
            };
            eprintln!(
                "{} disks, {} steps, {} samples: about {cost} at 40 ns per atom-step",
                config.system.n, e.steps, e.samples
            );
            let rounded = config.sample_strain();
            if config.stages.is_empty()
                && (rounded - config.run.sample_every).abs() > 1e-9 * config.run.sample_every
            {
                eprintln!(
                    "note: run.sample_every = {} is {} steps of shear_rate dt: samples every {rounded:e} of strain",
                    config.run.sample_every,
                    config.steps_per_sample()
                );
            }
            let outcome = run::start(&config, &dir, &mut progress_bar(quiet, "shearing"))
                .with_context(|| {
                    format!("running {} (files written so far are kept)", dir.display())
                })?;
            report(&outcome);
        }
        Command::Bench(args) => bench::run(&args)?,
        Command::Sweep(args) => sweep::run(&args)?,
        Command::SweepPoint(args) => sweep::run_point(&args)?,
        Command::Figures(args) => figures::run(&args)?,
        Command::Fit(args) => fit::run(&args)?,
        Command::Render(args) => picture::render(&args)?,
        Command::Movie(args) => picture::movie(&args)?,
        Command::Export(args) => picture::export(&args)?,
        Command::Aqs(args) => aqs::run_aqs(&args)?,
        Command::Modes(args) => aqs::run_modes(&args)?,
        Command::AqsFlow(args) => aqs_flow::run_aqs_flow(&args)?,
        Command::Moduli(args) => moduli::run_moduli(&args)?,
    }
    Ok(())
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("run")
        .to_owned()
}

fn load_config(path: &Path) -> Result<RunConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let config = RunConfig::from_ron(&text).with_context(|| format!("in {}", path.display()))?;
    config
        .validate()
        .with_context(|| format!("in {}", path.display()))?;
    Ok(config)
}

/// A progress callback drawing a bar of strain done, with steps/s and ETA.
fn progress_bar(quiet: bool, label: &'static str) -> impl FnMut(Progress) {
    let mut bar: Option<ProgressBar> = None;
    let mut last_step = 0u64;
    let mut last_time = std::time::Instant::now();
    let mut rate = 0.0;
    move |p: Progress| {
        if quiet {
            return;
        }
        let bar = bar.get_or_insert_with(|| {
            let b = ProgressBar::new(p.total_steps);
            b.set_style(
                ProgressStyle::with_template(
                    "{prefix} [{bar:30}] {msg} | {elapsed_precise} elapsed, ETA {eta_precise}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            b.set_prefix(label);
            b
        });
        let dt = last_time.elapsed().as_secs_f64();
        if dt > 0.5 {
            rate = (p.step - last_step) as f64 / dt;
            last_step = p.step;
            last_time = std::time::Instant::now();
        }
        bar.set_position(p.step);
        bar.set_message(format!(
            "strain {:.3}/{:.3}, {:.0} steps/s",
            p.strain, p.total_strain, rate
        ));
        if p.step >= p.total_steps {
            bar.finish_and_clear();
        }
    }
}

fn report(outcome: &RunOutcome) {
    let s = &outcome.summary;
    println!(
        "phi = {}, u = {}, gammadot = {}, N = {}, strain window [{:.3}, {:.3}] ({} samples, {} blocks)",
        s.phi, s.u, s.gammadot, s.n, s.window[0], s.window[1], s.sigma.samples, s.sigma.blocks
    );
    println!("sigma = {:.6e} +- {:.2e}", s.sigma.mean, s.sigma.err);
    println!(
        "  parts: kinetic {:.4e}, conservative {:.4e}, dissipative {:.4e}",
        s.sigma_kinetic.mean, s.sigma_conservative.mean, s.sigma_dissipative.mean
    );
    println!("p = {:.6e} +- {:.2e}", s.pressure.mean, s.pressure.err);
    println!(
        "z = {:.4} +- {:.4} (overlap contacts {:.4})",
        s.z.mean, s.z.err, s.z_contact.mean
    );
    println!(
        "energy balance power_in / dissipation = {:.4}; {} steps in {:.1} s",
        s.energy_balance, s.steps, s.wall_seconds
    );
    println!("results in {}", outcome.dir.display());
}
