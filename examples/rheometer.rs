//! Rheometer protocols as small studies, each a set of run folders written
//! through the run-file machinery (docs/protocols.md):
//!
//! ```text
//! cargo run --release --example rheometer -- amplitude PHI U N OUT
//! cargo run --release --example rheometer -- creep PHI U N OUT SIGMA0...
//! cargo run --release --example rheometer -- sweep PHI U N OUT SIGMA0...
//! cargo run --release --example rheometer -- flow PHI U N OUT RATE...
//! ```
//!
//! - `amplitude`: oscillatory shear of a FIRE-relaxed packing at `omega = 2 pi
//!   / 1000`, 4 cycles (the first left out of the means) at each amplitude
//!   from 1e-4 to 1; prints `G'`, `G''`, `I3/I1` per amplitude and the yield
//!   strain where `G' = G''`.
//! - `creep`: from a FIRE-relaxed packing, one stress-controlled stage of
//!   time 1e4 per `SIGMA0`; prints the strain, the compliance and the final
//!   rate (arrest or flow).
//! - `sweep`: one run of stress stages (time 1e4 each), up through the
//!   `SIGMA0` list from a relaxed packing, then one run down through it from
//!   steady shear at 1e-3; prints the mean rate of each stage and the static
//!   and dynamic yield stresses (flow threshold 1e-6).
//! - `flow`: the rate-controlled flow curve, one steady run per `RATE`
//!   (strain 3, transient 1; strain 1, transient 0.3 below 1e-4).

use rheo_models::oscillatory::{SweepStep, yield_strain, yield_stresses};
use rheodisk::config::{Drive, RunSpec, Stage, SystemSpec};
use rheodisk::potential::PotentialSpec;
use rheodisk::{RunConfig, run};
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};
use std::time::Instant;

fn base(phi: f64, u: f64, n: usize, sample_time: f64) -> RunConfig {
    let clock = 1e-3;
    RunConfig {
        system: SystemSpec {
            n,
            phi,
            ..SystemSpec::default()
        },
        potential: PotentialSpec::HarmonicAttractive { u, eps: 1.0 },
        shear_rate: clock,
        box_inertia: Some(2.0),
        relax: Some(rheodisk::FireParams {
            force_tolerance: 1e-10,
            max_steps: 1_000_000,
            dt: 0.05,
        }),
        run: RunSpec {
            strain: 1e3,
            transient: 0.0,
            sample_every: sample_time * clock,
            blocks: 4,
            checkpoint_every: 1e9,
            ..RunSpec::default()
        },
        ..RunConfig::default()
    }
}

fn stress_stage(sigma0: f64, time: f64) -> Stage {
    Stage {
        drive: Drive::Stress(sigma0),
        strain: None,
        time: Some(time),
    }
}

fn start(cfg: &RunConfig, dir: &Path) -> Result<run::RunOutcome, Box<dyn std::error::Error>> {
    let clock = Instant::now();
    let out = run::start(cfg, dir, &mut |_| {})?;
    eprintln!("{}: {:.1} s", dir.display(), clock.elapsed().as_secs_f64());
    Ok(out)
}

fn amplitude_sweep(
    phi: f64,
    u: f64,
    n: usize,
    out: &Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let period = 1000.0;
    let omega = TAU / period;
    let amplitudes = [1e-4, 1e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0];
    let (mut gp, mut gpp) = (Vec::new(), Vec::new());
    println!("gamma_0,storage,storage_err,loss,loss_err,i3_i1,work_over_dissipated");
    for &g0 in &amplitudes {
        let mut cfg = base(phi, u, n, period / 100.0);
        cfg.stages = vec![Stage {
            drive: Drive::Oscillatory {
                amplitude: g0,
                omega,
            },
            strain: None,
            time: Some(4.0 * period),
        }];
        let o = start(&cfg, &out.join(format!("g0-{g0:e}")))?;
        let osc = o.summary.stages[0]
            .oscillation
            .ok_or("no whole cycle in the stage")?;
        println!(
            "{g0:e},{:e},{:.1e},{:e},{:.1e},{:.3e},{:.4}",
            osc.storage.mean,
            osc.storage.err,
            osc.loss.mean,
            osc.loss.err,
            osc.i3_i1.mean,
            osc.work.mean / osc.dissipated.mean
        );
        gp.push(osc.storage.mean);
        gpp.push(osc.loss.mean);
    }
    match yield_strain(&amplitudes, &gp, &gpp) {
        Some(y) => println!("yield strain (G' = G''): {y:.3e}"),
        None => println!("yield strain: no crossing of G' and G'' in the sweep"),
    }
    Ok(())
}

fn creep(
    phi: f64,
    u: f64,
    n: usize,
    out: &Path,
    stresses: &[f64],
) -> Result<(), Box<dyn std::error::Error>> {
    println!("sigma0,strain,compliance,rate_second_half,final_rate");
    for &s0 in stresses {
        let mut cfg = base(phi, u, n, 10.0);
        cfg.stages = vec![stress_stage(s0, 1e4)];
        let o = start(&cfg, &out.join(format!("creep-{s0:e}")))?;
        let c = o.summary.stages[0].creep.ok_or("not a creep")?;
        println!(
            "{s0:e},{:e},{:e},{:e},{:e}",
            c.strain,
            c.compliance.unwrap_or(f64::NAN),
            c.rate,
            c.final_rate
        );
    }
    Ok(())
}

fn sweep(
    phi: f64,
    u: f64,
    n: usize,
    out: &Path,
    stresses: &[f64],
) -> Result<(), Box<dyn std::error::Error>> {
    let steps = |summary: &run::Summary| -> Vec<SweepStep> {
        summary
            .stages
            .iter()
            .filter_map(|s| {
                let c = s.creep?;
                Some(SweepStep {
                    sigma0: c.sigma0,
                    rate: c.rate,
                })
            })
            .collect()
    };
    let mut up = base(phi, u, n, 10.0);
    up.stages = stresses.iter().map(|&s| stress_stage(s, 1e4)).collect();
    let up_steps = steps(&start(&up, &out.join("sweep-up"))?.summary);
    let mut down = base(phi, u, n, 10.0);
    down.stages = vec![Stage {
        drive: Drive::Rate(down.shear_rate),
        strain: Some(2.0),
        time: None,
    }];
    down.stages
        .extend(stresses.iter().rev().map(|&s| stress_stage(s, 1e4)));
    let down_steps = steps(&start(&down, &out.join("sweep-down"))?.summary);
    println!("direction,sigma0,rate");
    for s in &up_steps {
        println!("up,{:e},{:e}", s.sigma0, s.rate);
    }
    for s in &down_steps {
        println!("down,{:e},{:e}", s.sigma0, s.rate);
    }
    let (static_yield, dynamic_yield) = yield_stresses(&up_steps, &down_steps, 1e-6);
    println!("static yield stress: {static_yield:?}, dynamic yield stress: {dynamic_yield:?}");
    Ok(())
}

fn flow(
    phi: f64,
    u: f64,
    n: usize,
    out: &Path,
    rates: &[f64],
) -> Result<(), Box<dyn std::error::Error>> {
    println!("gammadot,sigma,sigma_err,z");
    for &rate in rates {
        let mut cfg = base(phi, u, n, 1.0);
        let (strain, transient) = if rate < 1e-4 { (1.0, 0.3) } else { (3.0, 1.0) };
        cfg.shear_rate = rate;
        cfg.run.strain = strain;
        cfg.run.transient = transient;
        cfg.run.sample_every = strain / 300.0;
        let o = start(&cfg, &out.join(format!("flow-{rate:e}")))?;
        let s = &o.summary;
        println!(
            "{rate:e},{:e},{:.1e},{:.4}",
            s.sigma.mean, s.sigma.err, s.z.mean
        );
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: rheometer (amplitude|creep|sweep|flow) PHI U N OUT [SIGMA0...|RATE...]";
    if args.len() < 5 {
        return Err(usage.into());
    }
    let phi: f64 = args[1].parse()?;
    let u: f64 = args[2].parse()?;
    let n: usize = args[3].parse()?;
    let out = PathBuf::from(&args[4]);
    let stresses: Vec<f64> = args[5..]
        .iter()
        .map(|s| s.parse())
        .collect::<Result<_, _>>()?;
    match args[0].as_str() {
        "amplitude" => amplitude_sweep(phi, u, n, &out),
        "creep" => creep(phi, u, n, &out, &stresses),
        "sweep" => sweep(phi, u, n, &out, &stresses),
        "flow" => flow(phi, u, n, &out, &stresses),
        _ => Err(usage.into()),
    }
}
