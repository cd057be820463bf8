//! `rheodisk bench`: the cost of the real pipeline on a sheared packing.

use anyhow::Result;
use rheodisk::integrate::{Dpd, Langevin, Thermostat};
use rheodisk::{HarmonicAttractive, OverlapDamping, Packing, Scheme, Simulation};
use std::sync::Arc;
use std::time::Instant;

/// Options of `rheodisk bench`.
#[derive(clap::Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct BenchArgs {
    /// Number of disks.
    #[arg(long, default_value_t = 10_000)]
    n: usize,
    /// Packing fraction.
    #[arg(long, default_value_t = 0.82)]
    phi: f64,
    /// Attraction parameter.
    #[arg(long, default_value_t = 2e-4)]
    u: f64,
    /// Shear rate.
    #[arg(long, default_value_t = 1e-4)]
    gammadot: f64,
    /// Timestep.
    #[arg(long, default_value_t = 0.1)]
    dt: f64,
    /// Timed steps.
    #[arg(long, default_value_t = 2000)]
    steps: u64,
    /// Timed segments of `steps` steps, one after the other: the line gives
    /// the fastest, the one the rest of the machine disturbed least, and the
    /// median.
    #[arg(long, default_value_t = 1)]
    repeat: u64,
    /// Untimed shearing steps before the timing.
    #[arg(long, default_value_t = 1000)]
    warmup: u64,
    /// Threads of the step (0: all cores).
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Neighbour-list skin (of the candidates).
    #[arg(long, default_value_t = rheodisk::neighbour::DEFAULT_SKIN)]
    skin: f64,
    /// Thinnest skin of the active pairs (capped at the skin).
    #[arg(long, default_value_t = rheodisk::neighbour::DEFAULT_ACTIVE_SKIN)]
    active_skin: f64,
    /// Damping scheme: implicit (default), split (pairwise) or verlet.
    #[arg(long, default_value = "implicit")]
    scheme: String,
    /// Relative tolerance of the implicit damping solve.
    #[arg(long, default_value_t = rheodisk::integrate::DEFAULT_SOLVE_TOLERANCE)]
    solve_tolerance: f64,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Thermostat: none (default), langevin or dpd (docs/thermostat.md).
    #[arg(long, default_value = "none")]
    thermostat: String,
    /// The thermostat's temperature (0 times the same work as any other:
    /// the thermostat's own cost, without the thermal motion's extra list
    /// builds).
    #[arg(long, default_value_t = 1e-3)]
    temperature: f64,
    /// The thermostat's friction.
    #[arg(long, default_value_t = 1.0)]
    friction: f64,
    /// The box: lees-edwards, or walls (rough walls 2 d_s thick cut from
    /// the relaxed packing, the top one at v_w = gammadot l_y; the cost is
    /// per disk, wall disks included).
    #[arg(long, default_value = "lees-edwards")]
    boundary: String,
    /// Observe every this many steps (the pair sums of a sample; default:
    /// never).
    #[arg(long)]
    sample_steps: Option<u64>,
    /// With --sample-steps: a local profile of this many slabs observes
    /// every sample, as `run.profile_slabs` does.
    #[arg(long)]
    profile_slabs: Option<usize>,
    /// Keep the energy ledger (`run.energy_ledger`): the work and the
    /// dissipation integrated at every step.
    #[arg(long)]
    ledger: bool,
}

pub fn run(a: &BenchArgs) -> Result<()> {
    let threads = if a.threads == 0 {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    } else {
        a.threads
    };
    measure(a, threads)
}

fn measure(a: &BenchArgs, threads: usize) -> Result<()> {
    let scheme = match a.scheme.as_str() {
        "implicit" => Scheme::ImplicitDamping,
        "split" => Scheme::PairwiseSplit,
        "verlet" => Scheme::VelocityVerlet,
        other => anyhow::bail!("--scheme {other}: allowed are implicit, split, verlet"),
    };
    if a.repeat == 0 || a.steps == 0 {
        anyhow::bail!(
            "--steps {} --repeat {}: both must be whole numbers >= 1",
            a.steps,
            a.repeat
        );
    }
    let mut sim = build(a, scheme, threads)?;
    sim.advance(a.warmup, &mut |_| {})?;
    let before = sim.dynamics().info();
    let mut times = Vec::with_capacity(a.repeat as usize);
    for _ in 0..a.repeat {
        let clock = Instant::now();
        sim.advance(a.steps, &mut |_| {})?;
        times.push(clock.elapsed().as_secs_f64());
    }
    let after = sim.dynamics().info();
    times.sort_by(f64::total_cmp);
    let secs = times[0];
    let median = times[times.len() / 2];
    let per_atom_step = |secs: f64| secs * 1e9 / (a.n as f64 * a.steps as f64);
    let (ns, median_ns) = (per_atom_step(secs), per_atom_step(median));
    // Counts are per step over every timed segment.
    let timed = (a.steps * a.repeat) as f64;
    let rebuilds = (after.rebuilds - before.rebuilds) as f64 * 1000.0 / timed;
    let iters = (after.solver_iterations - before.solver_iterations) as f64 / timed;
    let spread = if a.repeat > 1 {
        format!(
            ", fastest of {} segments (median {:.1} ns/atom-step)",
            a.repeat, median_ns
        )
    } else {
        String::new()
    };
    println!(
        "rheodisk bench: N={} phi={} u={} gammadot={} dt={} scheme={} skin={} active_skin={} solve_tolerance={} threads={} boundary={} steps={}: {:.1} ns/atom-step ({:.3e} ns/atom per unit strain){}, {:.0} steps/s, {:.2} rebuilds/1000 steps, {:.2} refreshes/1000 steps, {:.2} active pairs/particle, {:.2} solver iterations/step, {} of {} refreshes split among threads, peak RSS {} ({:.0} B/particle), {}",
        a.n,
        a.phi,
        a.u,
        a.gammadot,
        a.dt,
        a.scheme,
        a.skin,
        a.active_skin,
        a.solve_tolerance,
        threads,
        a.boundary,
        a.steps,
        ns,
        // A step advances the strain by gammadot dt: the cost that compares
        // timesteps.
        ns / (a.gammadot * a.dt),
        spread,
        a.steps as f64 / secs,
        rebuilds,
        (after.refreshes - before.refreshes) as f64 * 1000.0 / timed,
        sim.dynamics().active_pairs() as f64 / a.n as f64,
        iters,
        (after.refreshes - before.refreshes) - (after.serial_refreshes - before.serial_refreshes),
        after.refreshes - before.refreshes,
        peak_rss()
            .map(|b| format!("{:.1} MiB", b as f64 / 1048576.0))
            .unwrap_or_else(|| "n/a".into()),
        peak_rss()
            .map(|b| b as f64 / a.n as f64)
            .unwrap_or(f64::NAN),
        machine()
    );
    Ok(())
}

/// The thermostat a `--thermostat` name stands for.
fn thermostat(a: &BenchArgs) -> Result<Option<Arc<dyn Thermostat>>> {
    let (temperature, friction, seed) = (a.temperature, a.friction, a.seed);
    Ok(match a.thermostat.as_str() {
        "none" => None,
        "langevin" => Some(Arc::new(Langevin {
            temperature,
            friction,
            seed,
        })),
        "dpd" => Some(Arc::new(Dpd {
            temperature,
            friction,
            cutoff: None,
            seed,
        })),
        other => anyhow::bail!("--thermostat {other}: none, langevin or dpd"),
    })
}

/// The benchmarked simulation: the packing relaxed with FIRE, under
/// Lees-Edwards or between rough walls.
fn build(a: &BenchArgs, scheme: Scheme, threads: usize) -> Result<Simulation> {
    let packing = Packing::bidisperse(a.n, 1.4).phi(a.phi).seed(a.seed);
    let potential = HarmonicAttractive::new(a.u)?;
    let relax = rheodisk::FireParams {
        force_tolerance: 1e-4,
        max_steps: 2000,
        dt: 0.05,
    };
    let mut b = Simulation::builder()
        .potential(potential)
        .damping(OverlapDamping { b: 2.0 })
        .dt(a.dt)
        .scheme(scheme)
        .skin(a.skin)
        .active_skin(a.active_skin)
        .solve_tolerance(a.solve_tolerance)
        .threads(threads)
        .thermostat(thermostat(a)?)
        .energy_ledger(a.ledger)
        .sample_every_steps(a.sample_steps.unwrap_or(u64::MAX));
    if let Some(slabs) = a.profile_slabs {
        if a.sample_steps.is_none() {
            anyhow::bail!("--profile-slabs {slabs} needs --sample-steps (how often it observes)");
        }
        if slabs < 2 {
            anyhow::bail!("--profile-slabs {slabs}: at least 2");
        }
        b = b.observe(rheodisk::observe::Profile::new(slabs));
    }
    Ok(match a.boundary.as_str() {
        "lees-edwards" => b
            .packing(packing)
            .shear_rate(a.gammadot)
            .relax(Some(relax))
            .build()?,
        "walls" => {
            let mut p = packing.generate();
            let (lx, h) = packing.box_lengths();
            rheodisk::integrate::fire::minimise(
                &mut p,
                &rheodisk::Periodic::new(lx, h)?,
                &potential,
                relax,
            )?;
            let range = rheodisk::PairPotential::range(&potential, 1.4);
            let (p, walls) = rheodisk::walls::cut_channel(
                p,
                (lx, h),
                2.0_f64.max(range),
                range,
                range + a.skin + 1.0,
            )?;
            b.particles(
                p,
                (
                    rheodisk::Boundary::lx(&walls),
                    rheodisk::Boundary::ly(&walls),
                ),
            )
            .boundary(walls)
            .drive(rheodisk::boundary::Drive::Wall(rheodisk::WallDrive::Rate(
                a.gammadot,
            )))
            .build()?
        }
        other => anyhow::bail!("--boundary {other}: allowed are lees-edwards, walls"),
    })
}

/// Peak resident set size in bytes (Linux `VmHWM`).
fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|c| {
            c.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    format!(
        "{cpu}, {} cores",
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    )
}
