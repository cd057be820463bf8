//! The rheometer protocols under Lees-Edwards (docs/protocols.md):
//! oscillatory shear against an elastic solid's static modulus and a
//! viscous fluid's steady viscosity, the oscillating box's bookkeeping
//! (offset, streaming motion, neighbour list against brute force), the
//! stress-controlled rate against a rate-controlled point and below yield,
//! the start-up against steady shear, and the run file's errors.

use crate::common;

use common::{Lattice, TempDir, random_disks, random_velocities, rng};
use rheodisk::config::{Drive, RunSpec, Stage, SystemSpec};
use rheodisk::integrate::forces::pair_forces;
use rheodisk::integrate::{Integrator, fire};
use rheodisk::potential::PotentialSpec;
use rheodisk::run::{self, StageSummary, Summary};
use rheodisk::{
    Boundary, FireParams, HarmonicAttractive, LeesEdwards, NeighbourList, NoDamping,
    OverlapDamping, PairPotential, RunConfig, Scheme, State, Vec2,
};
use std::collections::BTreeSet;
use std::f64::consts::TAU;

/// A run file: `n` disks at `phi`, `u`, sampled every `sample_time` in time
/// (the clock `sample_every / shear_rate` at the nominal rate 1e-3).
fn config(n: usize, phi: f64, u: f64, seed: u64, sample_time: f64) -> RunConfig {
    let rate = 1e-3;
    RunConfig {
        system: SystemSpec {
            n,
            phi,
            ..SystemSpec::default()
        },
        potential: PotentialSpec::HarmonicAttractive { u, eps: 1.0 },
        shear_rate: rate,
        seed,
        run: RunSpec {
            strain: 1e3,
            transient: 0.0,
            sample_every: sample_time * rate,
            blocks: 4,
            checkpoint_every: 1e9,
            ..RunSpec::default()
        },
        ..RunConfig::default()
    }
}

fn oscillate(amplitude: f64, period: f64, cycles: f64) -> Stage {
    Stage {
        drive: Drive::Oscillatory {
            amplitude,
            omega: TAU / period,
        },
        strain: None,
        time: Some(cycles * period),
    }
}

fn run_in(cfg: &RunConfig, name: &str) -> (TempDir, Summary) {
    let dir = TempDir::new("protocols", name);
    let out = run::start(cfg, &dir.0, &mut |_| {}).unwrap_or_else(|e| panic!("{name}: {e}"));
    (dir, out.summary)
}

fn stage(s: &Summary, k: usize) -> &StageSummary {
    &s.stages[k]
}

/// `-P_xy` of the conservative forces of disks at rest.
fn static_stress<B: Boundary>(p: &rheodisk::Particles, b: &B, pot: &HarmonicAttractive) -> f64 {
    let mut nlist = NeighbourList::new(pot.range(p.max_diameter()), 0.3).unwrap();
    nlist
        .build(&p.pos, &p.diameter, b, |d| pot.range(d))
        .unwrap();
    let mut f = vec![Vec2::zeros(); p.len()];
    let sums = pair_forces(p, &nlist, pot, &NoDamping, b, &mut f);
    -sums.virial_conservative[2] / b.area()
}

/// A jammed solid (phi = 1.0, u = 0) sheared at a small amplitude and a
/// frequency well below its relaxation rates: the storage modulus is the
/// static shear modulus of an affine step of the same size followed by a
/// FIRE relaxation (a central difference about the run's relaxed start),
/// the loss modulus a small fraction of it, and the work per cycle the
/// energy the damping dissipates.
#[test]
fn an_elastic_solid_stores_what_its_static_modulus_says() {
    let (g0, period) = (1e-4, 2000.0);
    let mut cfg = config(128, 1.0, 0.0, 5, period / 100.0);
    let tight = FireParams {
        force_tolerance: 1e-12,
        max_steps: 2_000_000,
        dt: 0.05,
    };
    cfg.relax = Some(tight);
    cfg.stages = vec![oscillate(g0, period, 4.0)];
    let (_dir, s) = run_in(&cfg, "elastic");
    let osc = stage(&s, 0).oscillation.expect("an oscillation summary");
    assert_eq!(osc.cycles, 3);

    // The static modulus from the same relaxed start.
    let packing = cfg.packing();
    let (lx, ly) = packing.box_lengths();
    let pot = HarmonicAttractive::new(0.0).unwrap();
    let mut start = packing.generate();
    fire::minimise(
        &mut start,
        &LeesEdwards::new(lx, ly, 0.0).unwrap(),
        &pot,
        tight,
    )
    .unwrap();
    let sheared = |delta: f64| {
        let b = LeesEdwards::at_strain(lx, ly, 0.0, delta).unwrap();
        let mut p = start.clone();
        for r in &mut p.pos {
            r.x += delta * r.y;
            b.wrap(r);
        }
        fire::minimise(&mut p, &b, &pot, tight).unwrap();
        static_stress(&p, &b, &pot)
    };
    let g_static = (sheared(g0) - sheared(-g0)) / (2.0 * g0);
    assert!(g_static > 0.05, "a jammed solid: G = {g_static}");
    let (gp, gpp) = (osc.storage, osc.loss);
    eprintln!(
        "elastic: G_static {g_static:.5}, G' {:.5} +- {:.1e}, G'' {:.3e} +- {:.1e}, I3/I1 {:.2e}, work/dissipated {:.4}",
        gp.mean,
        gp.err,
        gpp.mean,
        gpp.err,
        osc.i3_i1.mean,
        osc.work.mean / osc.dissipated.mean
    );
    assert!(
        (gp.mean / g_static - 1.0).abs() < 0.01,
        "G' = {} +- {} against the static G = {g_static}",
        gp.mean,
        gp.err
    );
    assert!(
        gpp.mean > 0.0 && gpp.mean / gp.mean < 0.1,
        "G''/G' = {}",
        gpp.mean / gp.mean
    );
    let balance = osc.work.mean / osc.dissipated.mean;
    assert!(
        (balance - 1.0).abs() < 0.05,
        "work / dissipated per cycle = {balance}"
    );
    assert!(
        osc.i3_i1.mean < 0.02,
        "linear response: I3/I1 = {}",
        osc.i3_i1.mean
    );
}

/// A fluid below jamming (phi = 0.7, u = 0) sheared at a large amplitude
/// (`gamma_0 = 5`, so that the reversals' transients are a small part of a
/// cycle) and a low frequency: the stress follows the rate. `G'` is small
/// against `G''`, and `G''` is the first harmonic of the steady flow curve
/// along the cycle, `G'' / omega = c_n eta(gamma_0 omega)` with `eta` the
/// steady viscosity `sigma / gammadot` at the rate amplitude, `n` the flow
/// curve's exponent measured between it and half of it (Bagnold, 2, with
/// the overlap damping: disks fly freely between contacts) and `c_n = (4 /
/// pi) int_0^{pi/2} cos^{n+1}` (1 for a Newtonian fluid, `8 / 3 pi` for
/// Bagnold). The work per cycle is what the damping dissipates.
#[test]
fn a_fluid_loses_what_its_steady_flow_curve_says() {
    let (g0, period) = (5.0, 1000.0 * std::f64::consts::PI);
    let omega = TAU / period;
    let damping = rheodisk::config::DampingSpec::Overlap { b: 20.0 };
    let mut cfg = config(256, 0.7, 0.0, 3, period / 200.0);
    cfg.damping = damping;
    cfg.stages = vec![oscillate(g0, period, 4.0)];
    let (_d1, s) = run_in(&cfg, "viscous-osc");
    let osc = stage(&s, 0).oscillation.unwrap();

    let steady = |rate: f64, name: &str| {
        let mut c = config(256, 0.7, 0.0, 4, 1.0);
        c.damping = damping;
        c.shear_rate = rate;
        c.run = RunSpec {
            strain: 30.0,
            transient: 5.0,
            sample_every: 0.02,
            blocks: 8,
            checkpoint_every: 1e9,
            ..RunSpec::default()
        };
        let (_d, st) = run_in(&c, name);
        (st.sigma.mean / rate, st.sigma.err / rate)
    };
    let rate = g0 * omega;
    let (eta, eta_err) = steady(rate, "viscous-steady");
    let (eta_half, eta_half_err) = steady(0.5 * rate, "viscous-steady-half");
    // sigma ~ gammadot^n: eta ~ gammadot^(n - 1).
    let n = 1.0 + (eta / eta_half).log2();
    let n_err = ((eta_err / eta).powi(2) + (eta_half_err / eta_half).powi(2)).sqrt()
        / std::f64::consts::LN_2;
    let c_n = |n: f64| {
        let k = 2000;
        let h = std::f64::consts::FRAC_PI_2 / k as f64;
        4.0 / std::f64::consts::PI
            * (0..k)
                .map(|j| ((j as f64 + 0.5) * h).cos().powf(n + 1.0) * h)
                .sum::<f64>()
    };
    let want = c_n(n) * eta;
    let eta_osc = osc.loss.mean / omega;
    // Errors: the steady viscosity's, the exponent's through c_n, the
    // cycles' spread.
    let dc = (c_n(n + n_err) - c_n(n - n_err)).abs() / 2.0 * eta;
    let err = ((c_n(n) * eta_err).powi(2) + dc.powi(2) + (osc.loss.err / omega).powi(2)).sqrt();
    eprintln!(
        "viscous: eta({rate:.3e}) {eta:.4e} +- {eta_err:.1e}, n {n:.3} +- {n_err:.2}, c_n eta {want:.4e} +- {err:.1e}; G''/omega {eta_osc:.4e} +- {:.1e}, G' {:.2e} +- {:.1e}, G'' {:.3e}; work {:.4e} +- {:.1e}, dissipated {:.4e} +- {:.1e}",
        osc.loss.err / omega,
        osc.storage.mean,
        osc.storage.err,
        osc.loss.mean,
        osc.work.mean,
        osc.work.err,
        osc.dissipated.mean,
        osc.dissipated.err,
    );
    assert!(
        (eta_osc - want).abs() < 3.0 * err + 0.05 * want,
        "G''/omega = {eta_osc} against c_n eta = {want} +- {err}"
    );
    assert!(
        osc.storage.mean.abs() < 0.2 * osc.loss.mean,
        "G' = {} against G'' = {}",
        osc.storage.mean,
        osc.loss.mean
    );
    let (w, d) = (osc.work, osc.dissipated);
    assert!(
        (w.mean - d.mean).abs() < 3.0 * w.err.hypot(d.err) + 0.01 * d.mean,
        "work {} +- {} against dissipated {} +- {} per cycle",
        w.mean,
        w.err,
        d.mean,
        d.err
    );
}

/// After every whole cycle the oscillating box is back at its start strain
/// and offset to rounding, its rate is the instantaneous `gamma_0 omega
/// cos(omega t)`, and a disk that feels no force (peculiar velocity zero)
/// is carried affinely, `x = x_0 + (gamma(t) - gamma(0)) y`, so it too
/// returns to where it was.
#[test]
fn the_offset_and_the_streaming_motion_return_after_every_cycle() {
    let (lx, ly, dt) = (30.0, 30.0, 0.2);
    let steps_per_cycle = 250u64;
    let omega = TAU / (steps_per_cycle as f64 * dt);
    let g0 = 0.4;
    let pos = vec![Vec2::new(3.0, 25.0), Vec2::new(18.0, 8.0)];
    let p = rheodisk::Particles::at_rest(pos.clone(), vec![1.0, 1.4]);
    let mut b = LeesEdwards::at_strain(lx, ly, 1e-3, 7.3).unwrap();
    let drive = rheodisk::boundary::DriveState::new(
        rheodisk::boundary::Drive::Oscillatory {
            amplitude: g0,
            omega,
        },
        &mut b,
    )
    .unwrap();
    let (strain0, offset0) = (b.strain(), b.offset());
    let state = State {
        particles: p,
        force: vec![],
        boundary: b,
        drive,
        step: 0,
        time: 0.0,
        ledger: None,
    };
    let pot = HarmonicAttractive::new(2e-4).unwrap();
    let mut integ = Integrator::new(
        pot,
        OverlapDamping { b: 2.0 },
        Scheme::ImplicitDamping,
        dt,
        0.5,
        state,
    )
    .unwrap();
    for cycle in 1..=8u64 {
        for k in 1..=steps_per_cycle {
            integ.step(false).unwrap();
            let s = integ.state();
            let t = ((cycle - 1) * steps_per_cycle + k) as f64 * dt;
            let want = g0 * omega * (omega * t).cos();
            assert!(
                (s.boundary.shear_rate() - want).abs() < 1e-12,
                "rate at t = {t}"
            );
            let gamma = s.boundary.strain() - strain0;
            assert!(
                (gamma - g0 * (omega * t).sin()).abs() < 1e-12,
                "strain at t = {t}"
            );
            // (The integrator re-sorts the disks; `id` follows each one.)
            for (r, &id) in s.particles.pos.iter().zip(&s.particles.id) {
                let r0 = pos[id as usize];
                let mut affine = Vec2::new(r0.x + gamma * r0.y, r0.y);
                s.boundary.wrap(&mut affine);
                assert!(
                    (r - affine).norm() < 1e-9,
                    "disk at {r} not at {affine}, t = {t}"
                );
            }
        }
        let b = integ.state().boundary;
        assert!(
            (b.strain() - strain0).abs() < 1e-13,
            "cycle {cycle}: strain {}",
            b.strain()
        );
        assert!(
            (b.offset() - offset0).abs() < 1e-11,
            "cycle {cycle}: offset {}",
            b.offset()
        );
        let p = &integ.state().particles;
        for (r, &id) in p.pos.iter().zip(&p.id) {
            let r0 = pos[id as usize];
            assert!((r - r0).norm() < 1e-9, "cycle {cycle}: {r} vs {r0}");
        }
    }
}

/// Every pair within its interaction range (brute force over the sheared
/// lattice at the current strain) is among the pairs the integrator
/// evaluates, after every step of a large, fast oscillation with moving
/// disks: at every phase, including the strain reversals where the net
/// strain since a build can be zero while the pairs were sheared back and
/// forth.
#[test]
fn the_list_holds_every_pair_at_every_phase_of_an_oscillation() {
    let pot = HarmonicAttractive::new(5e-2).unwrap();
    for (seed, g0, steps_per_cycle, skin) in [
        (1, 0.6, 60.0, 0.3),
        (2, 0.05, 40.0, 0.1),
        (3, 2.0, 200.0, 0.5),
    ] {
        let mut r = rng(seed);
        let (mut p, lx, ly) = random_disks(&mut r, 150, 0.75, 1.0);
        p.vel = random_velocities(&mut r, 150, 0.05);
        let dt = 0.1;
        let mut b = LeesEdwards::at_strain(lx, ly, 0.0, 2.7 * seed as f64).unwrap();
        let drive = rheodisk::boundary::DriveState::new(
            rheodisk::boundary::Drive::Oscillatory {
                amplitude: g0,
                omega: TAU / (steps_per_cycle * dt),
            },
            &mut b,
        )
        .unwrap();
        let state = State {
            particles: p,
            force: vec![],
            boundary: b,
            drive,
            step: 0,
            time: 0.0,
            ledger: None,
        };
        let mut integ = Integrator::new(
            pot,
            OverlapDamping { b: 2.0 },
            Scheme::ImplicitDamping,
            dt,
            skin,
            state,
        )
        .unwrap();
        for step in 0..600 {
            integ.step(step % 5 == 0).unwrap();
            let s = integ.state();
            let lattice = Lattice {
                lx,
                ly,
                strain: s.boundary.strain(),
                rate: s.boundary.shear_rate(),
            };
            let pos = &s.particles.pos;
            let d = &s.particles.diameter;
            let (owners, neighbours) = integ.neighbour_list().active();
            let got: BTreeSet<(usize, usize)> = owners
                .iter()
                .zip(neighbours)
                .map(|(&i, &j)| (i.min(j) as usize, i.max(j) as usize))
                .collect();
            for i in 0..pos.len() {
                for j in i + 1..pos.len() {
                    let range = pot.range(0.5 * (d[i] + d[j]));
                    if !lattice.images_within(pos[i], pos[j], range).is_empty() {
                        assert!(
                            got.contains(&(i, j)),
                            "seed {seed}, step {step}: pair ({i}, {j}) within range is not evaluated"
                        );
                    }
                }
            }
        }
        assert!(
            integ.neighbour_list().builds() > 1,
            "seed {seed}: the list was never rebuilt"
        );
    }
}

/// Stress control on a flowing state: a rate-controlled run at
/// `gammadot = 1e-2` (phi = 0.82, u = 0, below jamming) measures its steady
/// stress; a run from its final state holding that stress settles at that
/// rate, within the errors.
#[test]
fn stress_control_finds_the_rate_of_a_rate_controlled_point() {
    let rate = 1e-2;
    let mut a = config(256, 0.82, 0.0, 7, 1.0);
    a.shear_rate = rate;
    a.run = RunSpec {
        strain: 25.0,
        transient: 5.0,
        sample_every: 0.02,
        blocks: 8,
        checkpoint_every: 1e9,
        ..RunSpec::default()
    };
    let (dir_a, sa) = run_in(&a, "control-rate");
    let sigma = sa.sigma.mean;
    let mut b = a.clone();
    b.start = Some(dir_a.0.to_string_lossy().into_owned());
    b.relax = None;
    b.box_inertia = Some(2.0);
    b.stages = vec![Stage {
        drive: Drive::Stress(sigma),
        strain: None,
        time: Some(3000.0),
    }];
    let (_dir_b, sb) = run_in(&b, "control-stress");
    let creep = stage(&sb, 0).creep.unwrap();
    // The error of the target stress carries over through the flow curve's
    // slope, which is at most 2 here (Bagnold): 2 sigma_err / sigma.
    let allowed = 0.1 + 2.0 * 2.0 * sa.sigma.err / sigma;
    eprintln!(
        "control: sigma {sigma:.5e} +- {:.1e} at {rate}; controlled rate {:.5e} (final {:.3e}), stress {:.5e}",
        sa.sigma.err,
        creep.rate,
        creep.final_rate,
        stage(&sb, 0).sigma
    );
    assert!(
        (creep.rate / rate - 1.0).abs() < allowed,
        "controlled rate {} against {rate} (allowed {allowed:.3} relative)",
        creep.rate
    );
    // And the measured stress is the target.
    assert!(
        (stage(&sb, 0).sigma / sigma - 1.0).abs() < 0.1,
        "{}",
        stage(&sb, 0).sigma
    );
}

/// Below its yield stress a jammed attractive packing (phi = 0.9, u =
/// 2e-3) stops: from rest, under a stress a tenth of the
/// stress it flows with at 1e-3, the controlled rate decays to zero and the
/// strain stays small; at four times that stress it keeps flowing.
#[test]
fn below_yield_the_controlled_rate_decays_to_zero() {
    let mut flow = config(128, 0.9, 2e-3, 11, 1.0);
    flow.run = RunSpec {
        strain: 4.0,
        transient: 2.0,
        sample_every: 0.01,
        blocks: 4,
        checkpoint_every: 1e9,
        ..RunSpec::default()
    };
    let (_d, sf) = run_in(&flow, "yield-flow");
    let sigma_flow = sf.sigma.mean;
    assert!(sigma_flow > 1e-3, "a yield-stress solid: {sigma_flow}");
    let creep = |sigma0: f64, name: &str| {
        let mut c = config(128, 0.9, 2e-3, 11, 1.0);
        c.box_inertia = Some(2.0);
        c.stages = vec![Stage {
            drive: Drive::Stress(sigma0),
            strain: None,
            time: Some(4000.0),
        }];
        let (_d, s) = run_in(&c, name);
        stage(&s, 0).creep.unwrap()
    };
    let below = creep(0.1 * sigma_flow, "yield-below");
    eprintln!("yield: sigma(1e-3) = {sigma_flow:.4e}; below: {below:?}");
    assert!(
        below.final_rate.abs() < 1e-6,
        "below yield: final rate {}",
        below.final_rate
    );
    assert!(
        below.strain.abs() < 0.05,
        "below yield: strain {}",
        below.strain
    );
    let above = creep(4.0 * sigma_flow, "yield-above");
    eprintln!("yield: above: {above:?}");
    assert!(
        above.final_rate > 1e-4,
        "above yield: final rate {}",
        above.final_rate
    );
}

/// Start-up of steady shear from FIRE-relaxed packings (four seeds): the
/// stress averaged over seeds at large strain is the steady-state stress
/// of a long run at the same point, within the errors; the summary records
/// the peak inside the stage.
#[test]
fn start_up_reaches_the_steady_state() {
    let rate = 1e-2;
    let (phi, u) = (0.82, 2e-4);
    let mut late = Vec::new();
    for seed in 1..=4 {
        let mut c = config(256, phi, u, seed, 1.0);
        c.shear_rate = rate;
        c.run.sample_every = 0.01;
        c.stages = vec![Stage {
            drive: Drive::Rate(rate),
            strain: Some(8.0),
            time: None,
        }];
        let dir = TempDir::new("protocols", &format!("startup-{seed}"));
        let out = run::start(&c, &dir.0, &mut |_| {}).unwrap();
        let st = out.summary.stages[0].startup.unwrap();
        assert!(st.strain_at_peak >= 0.0 && st.strain_at_peak <= 8.0 + 1e-9);
        let tail: Vec<f64> = out
            .samples
            .iter()
            .filter(|s| s.strain > 4.0)
            .map(|s| s.sigma)
            .collect();
        late.push(tail.iter().sum::<f64>() / tail.len() as f64);
    }
    let mean = late.iter().sum::<f64>() / late.len() as f64;
    let var = late.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (late.len() - 1) as f64;
    let err = (var / late.len() as f64).sqrt();
    let mut steady = config(256, phi, u, 9, 1.0);
    steady.shear_rate = rate;
    steady.run = RunSpec {
        strain: 40.0,
        transient: 5.0,
        sample_every: 0.02,
        blocks: 8,
        checkpoint_every: 1e9,
        ..RunSpec::default()
    };
    let (_d, s) = run_in(&steady, "startup-steady");
    let both = (err * err + s.sigma.err * s.sigma.err).sqrt();
    eprintln!(
        "start-up: late {mean:.5e} +- {err:.1e} (seeds {late:?}); steady {:.5e} +- {:.1e}",
        s.sigma.mean, s.sigma.err
    );
    assert!(
        (mean - s.sigma.mean).abs() < 3.0 * both + 0.02 * s.sigma.mean,
        "start-up late stress {mean} +- {err} against steady {} +- {}",
        s.sigma.mean,
        s.sigma.err
    );
}

/// Bad protocol input is refused before any work, naming the field, the
/// value and what is allowed.
#[test]
fn bad_protocol_input_names_the_field() {
    let base = || {
        let mut c = config(100, 0.82, 2e-4, 1, 10.0);
        c.stages = vec![oscillate(0.01, 1000.0, 2.0)];
        c
    };
    assert!(base().validate().is_ok());
    let check = |c: RunConfig, field: &str, allowed: &str| {
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains(field) && e.contains(allowed), "{e}");
    };
    let with_drive = |amplitude: f64, omega: f64| {
        let mut c = base();
        c.stages[0].drive = Drive::Oscillatory { amplitude, omega };
        c
    };
    check(
        with_drive(0.0, 0.01),
        "stages[0].drive.Oscillatory.amplitude = 0",
        "> 0",
    );
    check(
        with_drive(-0.1, 0.01),
        "Oscillatory.amplitude = -0.1",
        "> 0",
    );
    check(
        with_drive(0.01, 0.0),
        "stages[0].drive.Oscillatory.omega = 0",
        "> 0",
    );
    check(with_drive(0.01, -1.0), "Oscillatory.omega = -1", "> 0");
    // A cycle of 10 steps at dt = 0.2.
    check(
        with_drive(0.01, TAU / 2.0),
        "Oscillatory.omega",
        "at least 20 steps",
    );
    // Too few samples a cycle: 50 time units a sample, a cycle of 400.
    let mut c = base();
    c.run.sample_every = 50.0 * c.shear_rate;
    c.stages = vec![oscillate(0.01, 400.0, 2.0)];
    check(c, "run.sample_every", "16 samples");
    let mut c = base();
    c.stages[0].time = Some(500.0);
    check(c, "stages[0].time = 500", "at least one cycle");
    let stress = |inertia: Option<f64>| {
        let mut c = base();
        c.stages = vec![Stage {
            drive: Drive::Stress(1e-3),
            strain: None,
            time: Some(100.0),
        }];
        c.box_inertia = inertia;
        c
    };
    check(
        stress(None),
        "stages[0].drive.Stress",
        "box_inertia: Some(mu)",
    );
    let limit = stress(None).box_inertia_limit();
    assert!(limit > 0.0);
    check(stress(Some(0.5 * limit)), "box_inertia", "stability limit");
    check(stress(Some(-1.0)), "box_inertia = -1", "stability limit");
    assert!(stress(Some(limit)).validate().is_ok());
    // Doubling dt doubles the bound of the damping term.
    let mut c = stress(None);
    c.integrator.dt *= 0.5;
    assert!((c.box_inertia_limit() / limit - 0.5).abs() < 1e-12);
}

/// A protocol of a rate, an oscillatory and a stress stage gives the same
/// bits when run twice, and when stopped (its checkpoint copied) in the
/// middle of the oscillation or of the stress control and resumed.
#[test]
fn a_protocol_resumed_mid_stage_gives_the_same_bits() {
    use rheodisk::run::CHECKPOINT_FILE;
    let mut cfg = config(100, 0.85, 2e-3, 13, 1.0);
    cfg.shear_rate = 1e-2;
    cfg.run.sample_every = 0.05; // 5 time units, 25 steps
    cfg.run.checkpoint_every = 0.5; // 10 samples
    cfg.box_inertia = Some(1.0);
    cfg.stages = vec![
        Stage {
            drive: Drive::Rate(1e-2),
            strain: Some(0.5),
            time: None,
        },
        oscillate(0.05, 200.0, 3.0),
        Stage {
            drive: Drive::Stress(2e-3),
            strain: None,
            time: Some(400.0),
        },
    ];
    let (a, b) = (
        TempDir::new("protocols", "resume-a"),
        TempDir::new("protocols", "resume-b"),
    );
    let copies = [
        (TempDir::new("protocols", "resume-osc"), 250 + 1500),
        (
            TempDir::new("protocols", "resume-stress"),
            250 + 3000 + 1000,
        ),
    ];
    for (dir, _) in &copies {
        std::fs::create_dir_all(&dir.0).unwrap();
    }
    let mut copied = [false; 2];
    let full = run::start(&cfg, &a.0, &mut |p| {
        for (k, (dir, step)) in copies.iter().enumerate() {
            if !copied[k] && p.step > *step {
                std::fs::copy(a.0.join(CHECKPOINT_FILE), dir.0.join(CHECKPOINT_FILE)).unwrap();
                copied[k] = true;
            }
        }
    })
    .unwrap();
    assert_eq!(copied, [true; 2]);
    let bits = |o: &run::RunOutcome| -> Vec<[u64; 16]> {
        o.samples
            .iter()
            .map(|s| s.values().map(f64::to_bits))
            .collect()
    };
    assert_eq!(full.samples.len(), (250 + 3000 + 2000) / 25);
    let again = run::start(&cfg, &b.0, &mut |_| {}).unwrap();
    assert!(bits(&full) == bits(&again), "two runs with one seed differ");
    for (dir, step) in &copies {
        let resumed = run::resume(&dir.0, &mut |_| {}).unwrap();
        assert!(
            bits(&full) == bits(&resumed),
            "resumed after step {step}: the bits differ"
        );
    }
    // The stages did what they say: the oscillation has its 3 cycles (the
    // first left out of the means), the stress stage held its stress.
    let s = &full.summary;
    assert_eq!(s.stages[1].oscillation.unwrap().cycles, 2);
    assert!(
        (s.stages[2].sigma / 2e-3 - 1.0).abs() < 0.2,
        "{}",
        s.stages[2].sigma
    );
}
