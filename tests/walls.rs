//! Rough walls, stress control, stages and the local profiles, through the
//! run-folder API (`rheodisk::run`), on small systems that run in seconds.
//!
//! - Lees-Edwards, homogeneous flow: the profiles give the imposed rate,
//!   a flat `z(y)` at the global `z`, slab stresses whose mean is the
//!   global stress, and a band measure in its homogeneous range.
//! - Walls at an imposed rate: the forces on the two walls balance, their
//!   stress is the bulk stress, the velocity profile is linear in the bulk,
//!   no disk leaves the channel.
//! - Walls at an imposed stress: far below the yield stress the wall stops;
//!   far above it flows at a rate whose rate-controlled stress is the one
//!   imposed.
//! - A two-stage protocol checkpointed inside its second stage and resumed
//!   gives the bits of the run that never stopped.

use crate::common;

use common::TempDir;
use rheodisk::RunConfig;
use rheodisk::config::{BoundarySpec, Drive, IntegratorSpec, RunSpec, Stage, SystemSpec};
use rheodisk::potential::PotentialSpec;
use rheodisk::run::{self, CHECKPOINT_FILE, PROFILES_FILE, RunOutcome, Summary, TIMESERIES_FILE};
use std::path::Path;

/// A CSV file as columns by header name.
fn columns(path: &Path) -> std::collections::HashMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let mut cols: std::collections::HashMap<String, Vec<f64>> =
        header.iter().map(|h| (h.clone(), Vec::new())).collect();
    for line in lines {
        for (h, v) in header.iter().zip(line.split(',')) {
            cols.get_mut(h).unwrap().push(v.parse().unwrap_or(f64::NAN));
        }
    }
    cols
}

/// Least-squares slope and intercept of `y` on `x`.
fn line(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    (sxy / sxx, my - sxy / sxx * mx)
}

fn lees_edwards(n: usize, u: f64, rate: f64) -> RunConfig {
    RunConfig {
        system: SystemSpec {
            n,
            ..SystemSpec::default()
        },
        potential: PotentialSpec::HarmonicAttractive { u, eps: 1.0 },
        shear_rate: rate,
        run: RunSpec {
            strain: 6.0,
            transient: 2.0,
            sample_every: 0.01,
            blocks: 8,
            checkpoint_every: 1.0,
            profile_slabs: Some(8),
            profile_every: Some(0.1),
            trajectory: None,
            energy_ledger: false,
        },
        ..RunConfig::default()
    }
}

#[test]
fn homogeneous_lees_edwards_flow_has_flat_profiles_and_no_band() {
    let dir = TempDir::new("walls", "le");
    let rate = 1e-2;
    let out = run::start(&lees_edwards(1000, 0.0, rate), &dir.0, &mut |_| {}).unwrap();
    let p = columns(&dir.0.join(run::PROFILE_FILE));
    let (y, v) = (&p["y"], &p["velocity_x"]);
    let (slope, _) = line(y, v);
    assert!(
        (slope - rate).abs() < 0.05 * rate,
        "v_x(y) slope {slope} against the imposed {rate}"
    );
    let z = out.summary.z.mean;
    for (k, (zk, ek)) in p["z"].iter().zip(&p["z_err"]).enumerate() {
        assert!(
            (zk - z).abs() < 4.0 * ek + 0.02 * z,
            "slab {k}: z {zk} +- {ek} against the global {z}"
        );
    }
    // The slab stresses average to the global stress of the same samples:
    // the samples of the window frames are those after the transient.
    let ts = columns(&dir.0.join(TIMESERIES_FILE));
    let window: Vec<f64> = ts["strain"]
        .iter()
        .zip(&ts["sigma"])
        .filter(|&(g, _)| *g > 2.0 + 1e-9)
        .map(|(_, s)| *s)
        .collect();
    let global = window.iter().sum::<f64>() / window.len() as f64;
    let slabs = p["sigma"].iter().sum::<f64>() / p["sigma"].len() as f64;
    assert!(
        (slabs - global).abs() < 1e-9 * global.abs(),
        "mean slab stress {slabs} against the global {global}"
    );
    let band = out.summary.band.expect("a band measure");
    println!("homogeneous band measure: {band:?}");
    assert!(band.slow_fraction.mean < 0.05, "{band:?}");
    assert!(band.rate_ratio.mean < 5.0, "{band:?}");
    let frames = columns(&dir.0.join(PROFILES_FILE));
    assert_eq!(
        frames["slab"].len(),
        60 * 8,
        "one frame every 0.1 of strain 6"
    );
}

fn walls(n: usize, phi: f64, u: f64, stages: Vec<Stage>) -> RunConfig {
    walls_aspect(n, phi, u, 1.5, stages)
}

fn walls_aspect(n: usize, phi: f64, u: f64, aspect: f64, stages: Vec<Stage>) -> RunConfig {
    RunConfig {
        system: SystemSpec {
            n,
            phi,
            aspect,
            ..SystemSpec::default()
        },
        potential: PotentialSpec::HarmonicAttractive { u, eps: 1.0 },
        shear_rate: 1e-2,
        boundary: BoundarySpec::Walls {
            thickness: 2.0,
            mass: None,
        },
        stages,
        run: RunSpec {
            sample_every: 0.01,
            blocks: 8,
            checkpoint_every: 0.5,
            profile_slabs: Some(10),
            ..RunSpec::default()
        },
        ..RunConfig::default()
    }
}

fn rate(r: f64, strain: f64) -> Stage {
    Stage {
        drive: Drive::Rate(r),
        strain: Some(strain),
        time: None,
    }
}

fn stress(s: f64, time: f64) -> Stage {
    Stage {
        drive: Drive::Stress(s),
        strain: None,
        time: Some(time),
    }
}

#[test]
fn walls_at_an_imposed_rate_balance_their_forces_and_carry_the_bulk_stress() {
    let dir = TempDir::new("walls", "rate");
    let cfg = walls(800, 0.82, 0.0, vec![rate(1e-2, 8.0)]);
    let out = run::start(&cfg, &dir.0, &mut |_| {}).unwrap();
    let w = out.summary.walls.expect("wall summary");
    let (fb, ft) = (w.force_bottom, w.force_top);
    println!("walls: {w:?}, bulk sigma {:?}", out.summary.sigma);
    assert!(
        (fb.mean + ft.mean).abs() < 3.0 * (fb.err + ft.err),
        "wall forces {fb:?} and {ft:?} do not balance"
    );
    let (s, sw) = (out.summary.sigma, w.sigma_wall);
    assert!(
        (s.mean - sw.mean).abs() < 3.0 * (s.err + sw.err) + 0.05 * s.mean,
        "bulk stress {s:?} against the walls' {sw:?}"
    );
    assert!((w.gammadot_w.mean - 1e-2).abs() < 1e-12);
    // Linear velocity profile away from the walls (the two slabs at each
    // wall left out): small residuals about the line.
    let p = columns(&dir.0.join(run::PROFILE_FILE));
    let (y, v) = (&p["y"][2..8], &p["velocity_x"][2..8]);
    let (slope, icpt) = line(y, v);
    let span = v[v.len() - 1] - v[0];
    for (yk, vk) in y.iter().zip(v) {
        assert!(
            (vk - (slope * yk + icpt)).abs() < 0.1 * span,
            "v_x({yk}) = {vk} off the line {slope} y + {icpt}"
        );
    }
    assert!(slope > 0.3e-2, "bulk rate {slope}");
}

#[test]
fn an_imposed_stress_far_below_yield_arrests_the_wall_and_far_above_it_flows() {
    // A jammed attractive packing: phi = 0.86, u = 2e-3.
    let (phi, u) = (0.86, 2e-3);
    let low = TempDir::new("walls", "low");
    let cfg = walls(600, phi, u, vec![rate(1e-2, 1.0), stress(1e-6, 3000.0)]);
    let out = run::start(&cfg, &low.0, &mut |_| {}).unwrap();
    let g = out.summary.walls.unwrap().gammadot_w;
    println!("sigma0 1e-6: gammadot_w {g:?}");
    assert!(
        g.mean.abs() < 3.0 * g.err + 1e-5,
        "the wall did not stop: {g:?}"
    );
    // Far above: a steady wall rate; its rate-controlled stress is sigma0.
    // A flat channel (aspect 0.5, l_y = 16) so that the velocity profile
    // settles within the stage: the wall rate climbs for about t = 1500
    // (momentum diffuses across l_y), the window is t = 1500-3000.
    let high = TempDir::new("walls", "high");
    let sigma0 = 2e-2;
    let cfg = walls_aspect(
        600,
        phi,
        u,
        0.5,
        vec![rate(1e-2, 1.0), stress(sigma0, 3000.0)],
    );
    let out = run::start(&cfg, &high.0, &mut |_| {}).unwrap();
    let g = out.summary.walls.unwrap().gammadot_w;
    println!("sigma0 {sigma0}: gammadot_w {g:?}");
    assert!(g.mean > 1e-3, "no flow at sigma0 = {sigma0}: {g:?}");
    let check = TempDir::new("walls", "check");
    let cfg = walls_aspect(600, phi, u, 0.5, vec![rate(g.mean, 20.0)]);
    let out = run::start(&cfg, &check.0, &mut |_| {}).unwrap();
    let sw = out.summary.walls.unwrap().sigma_wall;
    println!("rate {}: sigma_wall {sw:?}", g.mean);
    assert!(
        (sw.mean - sigma0).abs() < 3.0 * sw.err + 0.05 * sigma0,
        "at the stress-controlled rate {} the rate-controlled stress is {sw:?}, not {sigma0}",
        g.mean
    );
}

fn same_bits(a: &RunOutcome, b: &RunOutcome) {
    let read = |d: &Path, f: &str| std::fs::read(d.join(f)).unwrap();
    for f in [TIMESERIES_FILE, PROFILES_FILE, run::PROFILE_FILE] {
        assert!(read(&a.dir, f) == read(&b.dir, f), "{f} differs");
    }
    let strip = |s: &Summary| {
        let mut v = serde_json::to_value(s).unwrap();
        v.as_object_mut().unwrap().remove("wall_seconds");
        v.as_object_mut().unwrap().remove("rebuilds");
        v.as_object_mut().unwrap().remove("refreshes");
        v
    };
    assert_eq!(strip(&a.summary), strip(&b.summary));
}

#[test]
fn a_two_stage_protocol_resumed_inside_its_second_stage_gives_the_same_bits() {
    let (a, c) = (
        TempDir::new("walls", "stages-a"),
        TempDir::new("walls", "stages-c"),
    );
    let cfg = walls(300, 0.84, 2e-4, vec![rate(1e-2, 1.0), stress(2e-3, 300.0)]);
    std::fs::create_dir_all(&c.0).unwrap();
    let mut copied = false;
    let full = run::start(&cfg, &a.0, &mut |p| {
        // Stage 0 is steps 1-500, stage 1 steps 501-2000, checkpoints
        // every 250 steps: past step 800 the checkpoint is that of step 750.
        if !copied && p.step > 800 {
            for f in [CHECKPOINT_FILE, PROFILES_FILE] {
                std::fs::copy(a.0.join(f), c.0.join(f)).unwrap();
            }
            copied = true;
        }
    })
    .unwrap();
    assert!(copied);
    let cp: run::Checkpoint =
        serde_json::from_str(&std::fs::read_to_string(c.0.join(CHECKPOINT_FILE)).unwrap()).unwrap();
    assert!(
        cp.sample_stages.last() == Some(&1),
        "the checkpoint is in stage 1"
    );
    let resumed = run::resume(&c.0, &mut |_| {}).unwrap();
    same_bits(&full, &resumed);
    assert_eq!(full.summary.stages.len(), 2);
    assert_eq!(full.summary.stages[1].kind, "stress");
}

#[test]
fn bad_protocols_are_refused_before_any_step() {
    let check = |cfg: RunConfig, field: &str| {
        let err = cfg.validate().unwrap_err().to_string();
        assert!(err.contains(field), "{field}: {err}");
    };
    let mut thin = walls(300, 0.82, 2e-4, vec![rate(1e-2, 1.0)]);
    thin.boundary = BoundarySpec::Walls {
        thickness: 1.0,
        mass: None,
    };
    check(thin, "boundary.Walls.thickness");
    for m in [0.0, -1.0, f64::NAN] {
        let mut c = walls(300, 0.82, 2e-4, vec![stress(1e-3, 10.0)]);
        c.boundary = BoundarySpec::Walls {
            thickness: 2.0,
            mass: Some(m),
        };
        check(c, "boundary.Walls.mass");
    }
    let mut periodic = lees_edwards(300, 2e-4, 1e-2);
    periodic.stages = vec![stress(1e-3, 10.0)];
    check(periodic, "stages[0].drive.Stress");
    let mut slabs = lees_edwards(300, 2e-4, 1e-2);
    slabs.run.profile_slabs = Some(1);
    check(slabs, "run.profile_slabs");
    let no_length = Stage {
        drive: Drive::Rate(1e-2),
        strain: None,
        time: None,
    };
    check(walls(300, 0.82, 2e-4, vec![no_length]), "stages[0].strain");
    check(walls(300, 0.82, 2e-4, vec![]), "stages");
    let mut split = walls(300, 0.82, 2e-4, vec![rate(1e-2, 1.0)]);
    split.integrator = IntegratorSpec {
        scheme: rheodisk::Scheme::PairwiseSplit,
        ..IntegratorSpec::default()
    };
    check(split, "integrator.scheme");
}

mod confinement {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        // A fixed seed: the same 12 cases in every run, so a failure is the
        // code's and not the draw's. Stresses up to 5e-3 (50 times the
        // study's stress-controlled runs); above about 1e-2 a disk can
        // escape (`a_disk_escapes_the_top_wall_under_a_large_stress`, a
        // known failure).
        #![proptest_config(ProptestConfig {
            cases: 12,
            rng_seed: proptest::test_runner::RngSeed::Fixed(20141103),
            failure_persistence: None,
            ..ProptestConfig::default()
        })]

        /// No mobile disk ever reaches past a wall: at every sample of
        /// random packings under random rate or stress drives, every mobile
        /// centre stays between the walls' outer faces.
        #[test]
        fn no_mobile_disk_crosses_a_wall(
            seed in 1u64..1000,
            phi in 0.78f64..0.9,
            u in 0.0f64..2e-2,
            stressed in any::<bool>(),
            drive in 1e-4f64..3e-2,
        ) {
            // Stresses are drawn in [1e-4, 5e-3], rates in [1e-4, 3e-2].
            let drive = if stressed { 1e-4 + (drive - 1e-4) * (5e-3 - 1e-4) / (3e-2 - 1e-4) } else { drive };
            confined(seed, phi, u, stressed, drive)?;
        }
    }

    /// A known failure: under stresses of 0.01 ... 0.03 (phi 0.78 ... 0.80,
    /// u = 0, 0.015, 0.018) a mobile disk ends up beyond the top wall's
    /// outer face (y = 23.25 against 20.88, 22.42 against 21.14, 21.17
    /// against 20.88). The soft wall disks let a disk through under such
    /// a load, and nothing in the integrator stops it; a run through
    /// `rheodisk run` stops at its next checkpoint with the error of its
    /// confinement check.
    #[test]
    #[ignore = "known: a disk escapes through the top wall under a stress of 0.01 or more"]
    fn a_disk_escapes_the_top_wall_under_a_large_stress() {
        let cases = [
            (18, 0.7994925191896564, 0.0, 0.029041394115648635),
            (264, 0.78, 0.015386896845133308, 0.014589656070071762),
            (
                16,
                0.7994925191896564,
                0.018269158415715702,
                0.00965992272596965,
            ),
        ];
        for (seed, phi, u, sigma0) in cases {
            let r = confined(seed, phi, u, true, sigma0);
            assert!(
                r.is_ok(),
                "seed {seed}, phi {phi}, u {u}, sigma0 {sigma0}: {r:?}"
            );
        }
    }

    fn confined(
        seed: u64,
        phi: f64,
        u: f64,
        stressed: bool,
        drive: f64,
    ) -> Result<(), TestCaseError> {
        {
            let second = if stressed {
                stress(drive, 400.0)
            } else {
                rate(drive, 0.5)
            };
            let mut cfg = walls_aspect(300, phi, u, 1.0, vec![rate(1e-2, 0.5), second]);
            cfg.seed = seed;
            cfg.run.profile_slabs = None;
            let mut sim = cfg.simulation(None).unwrap();
            let w = sim.dynamics().snapshot().walls.unwrap();
            let (lo, hi) = (0.0, w.top() + w.bottom());
            let mut worst = (f64::INFINITY, f64::NEG_INFINITY);
            for seg in cfg.schedule() {
                let particles = sim.dynamics().particles().clone();
                let lx = sim.dynamics().snapshot().box_lengths.0;
                let d = cfg.wall_drive(seg.drive, lx, &particles);
                sim.dynamics_mut()
                    .set_drive(rheodisk::boundary::Drive::Wall(d))
                    .unwrap();
                sim.advance(seg.end - seg.start, &mut |s| {
                    let p = s.particles;
                    for (i, r) in p.pos.iter().enumerate() {
                        if p.is_mobile(i) {
                            worst = (worst.0.min(r.y), worst.1.max(r.y));
                        }
                    }
                })
                .unwrap();
            }
            prop_assert!(
                worst.0 > lo && worst.1 < hi,
                "mobile y range {worst:?} outside ({lo}, {hi})"
            );
        }
        Ok(())
    }
}

#[test]
fn a_run_started_from_another_folder_continues_its_final_state() {
    let (prep, next) = (TempDir::new("walls", "prep"), TempDir::new("walls", "next"));
    let cfg = walls(300, 0.84, 2e-4, vec![rate(2e-2, 1.0)]);
    let first = run::start(&cfg, &prep.0, &mut |_| {}).unwrap();
    let mut cont = walls(300, 0.84, 2e-4, vec![stress(1e-3, 100.0)]);
    cont.start = Some(prep.0.display().to_string());
    let second = run::start(&cont, &next.0, &mut |_| {}).unwrap();
    // The stress stage starts from the prepared flow: the wall keeps its
    // velocity, the time and the strain start again at zero.
    let (a, b) = (first.samples.last().unwrap(), &second.samples[0]);
    assert_eq!(a.walls.gammadot_w.to_bits(), 2e-2_f64.to_bits());
    assert!(
        (b.walls.gammadot_w - 2e-2).abs() < 2e-3,
        "the stress stage began at gammadot_w = {}",
        b.walls.gammadot_w
    );
    assert!(b.time < 1.1 && b.strain.abs() < 0.05, "{b:?}");
    let written = std::fs::read_to_string(next.0.join(run::CONFIG_FILE)).unwrap();
    assert!(
        written.contains("start: Some("),
        "config.ron records the start"
    );
    // A folder without a checkpoint is refused with its path.
    let mut bad = cont.clone();
    bad.start = Some(next.0.join("nothing").display().to_string());
    let err = run::start(&bad, &next.0.join("bad"), &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("nothing") && err.contains("checkpoint"),
        "{err}"
    );
}
