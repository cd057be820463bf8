//! The energy ledger (`run.energy_ledger`, docs/energy-ledger.md): the work
//! of the drive, the dissipated energy and a thermostat's heat, integrated
//! at every step.
//!
//! - Under every scheme, between Lees-Edwards boundaries and between rough
//!   walls, the ledger's totals are the trapezoidal integrals of the power
//!   in and the dissipation that a sample at every step shows; a run that
//!   samples rarely has the same totals (the ledger's light sums) and the
//!   same trajectory, bit for bit, as the run without a ledger.
//! - From samples 100 steps apart, the ledger's closed balance equals the
//!   one of every-step samples, and closes to the scheme's own small gap;
//!   the ratio of sampled means does not.
//! - With a Langevin thermostat the heat enters the balance, which closes.
//! - A ledger run stopped and resumed gives the time series of the run that
//!   never stopped, ledger columns included.

use crate::common;

use common::TempDir;
use rheodisk::config::{BoundarySpec, Drive, IntegratorSpec, RunSpec, Stage, SystemSpec};
use rheodisk::observe::{ClosedBalance, LedgerSample, Sample};
use rheodisk::potential::PotentialSpec;
use rheodisk::run;
use rheodisk::thermostat::ThermostatSpec;
use rheodisk::{RunConfig, Scheme};

const RATE: f64 = 1e-2;

/// A small flowing system at `RATE`, sampled every `every` steps.
fn config(scheme: Scheme, walls: bool, ledger: bool, every: u64) -> RunConfig {
    let dt = if scheme == Scheme::VelocityVerlet {
        0.05
    } else {
        0.2
    };
    RunConfig {
        system: SystemSpec {
            n: 300,
            phi: 0.82,
            aspect: if walls { 2.0 } else { 1.0 },
            ..SystemSpec::default()
        },
        potential: PotentialSpec::HarmonicAttractive { u: 2e-4, eps: 1.0 },
        shear_rate: RATE,
        boundary: if walls {
            BoundarySpec::Walls {
                thickness: 2.0,
                mass: None,
            }
        } else {
            BoundarySpec::LeesEdwards
        },
        stages: if walls {
            vec![Stage {
                drive: Drive::Rate(RATE),
                strain: Some(2.0),
                time: None,
            }]
        } else {
            Vec::new()
        },
        integrator: IntegratorSpec {
            dt,
            scheme,
            ..IntegratorSpec::default()
        },
        run: RunSpec {
            strain: 2.0,
            transient: 0.5,
            sample_every: RATE * dt * every as f64,
            blocks: 4,
            checkpoint_every: 0.5,
            energy_ledger: ledger,
            ..RunSpec::default()
        },
        seed: 5,
        ..RunConfig::default()
    }
}

/// The cases: every scheme under Lees-Edwards, the two that run between
/// walls.
const CASES: [(Scheme, bool); 5] = [
    (Scheme::ImplicitDamping, false),
    (Scheme::PairwiseSplit, false),
    (Scheme::VelocityVerlet, false),
    (Scheme::ImplicitDamping, true),
    (Scheme::VelocityVerlet, true),
];

const STEPS: u64 = 400;

#[test]
fn the_ledger_is_the_trapezoid_of_every_step_samples_and_leaves_the_run_be() {
    for (scheme, walls) in CASES {
        let what = format!("{scheme:?}, walls {walls}");
        let mut every = config(scheme, walls, true, 1).simulation(None).unwrap();
        let dt = every.dt();
        let n = every.dynamics().particles().mobile_count() as f64;
        // The trapezoid of (P, D) over the samples of every step, from the
        // state the ledger opened at; the ledger at every step.
        let first = Sample::from_snapshot(&every.dynamics().snapshot());
        assert_eq!(first.ledger, LedgerSample::default(), "{what}");
        let mut last = [first.power_in, first.dissipation];
        let mut integral = [0.0; 2];
        let mut ledgers = Vec::new();
        every
            .advance(STEPS, &mut |snap| {
                let s = Sample::from_snapshot(snap);
                for k in 0..2 {
                    let now = [s.power_in, s.dissipation][k];
                    integral[k] += 0.5 * dt * (last[k] + now);
                    last[k] = now;
                }
                ledgers.push(s.ledger);
            })
            .unwrap();
        let end = ledgers[ledgers.len() - 1];
        let ledger = [end.work_in * n, end.dissipated * n];
        assert!(integral[1] > 0.0, "{what}: no dissipation");
        for k in 0..2 {
            assert!(
                (ledger[k] - integral[k]).abs() <= 1e-10 * integral[1],
                "{what}: ledger {ledger:?} against the every-step trapezoid {integral:?}"
            );
        }
        assert_eq!(end.heat_in, 0.0, "{what}: heat without a thermostat");

        // Sampled every 50 steps: the light sums give the same totals, and
        // the trajectory is that of the run without the ledger.
        let mut rare = config(scheme, walls, true, 50).simulation(None).unwrap();
        let mut plain = config(scheme, walls, false, 50).simulation(None).unwrap();
        let mut rare_ledgers = Vec::new();
        rare.advance(STEPS, &mut |snap| {
            rare_ledgers.push(Sample::from_snapshot(snap).ledger);
        })
        .unwrap();
        plain
            .advance(STEPS, &mut |snap| {
                assert!(snap.ledger.is_none());
            })
            .unwrap();
        for (k, r) in rare_ledgers.iter().enumerate() {
            let e = ledgers[50 * (k + 1) - 1];
            for (a, b) in [(r.work_in, e.work_in), (r.dissipated, e.dissipated)] {
                assert!(
                    (a - b).abs() <= 1e-12 * e.dissipated.abs(),
                    "{what}, sample {k}: light sums {r:?} against {e:?}"
                );
            }
        }
        let state = |s: &rheodisk::Simulation| {
            let mut v = s.dynamics().state_json();
            v.as_object_mut().unwrap().remove("ledger");
            v
        };
        assert_eq!(
            state(&rare),
            state(&plain),
            "{what}: the ledger changed the trajectory"
        );
    }
}

/// The closed balance of `samples` by the trapezoid over all of them
/// (every step), `(int P - [E]) / int D`, per disk.
fn every_step_closed(samples: &[Sample], dt: f64) -> f64 {
    let (mut p, mut d) = (0.0, 0.0);
    for w in samples.windows(2) {
        p += 0.5 * dt * (w[0].power_in + w[1].power_in);
        d += 0.5 * dt * (w[0].dissipation + w[1].dissipation);
    }
    let n = 300.0;
    let e = LedgerSample::stored(&samples[samples.len() - 1]) - LedgerSample::stored(&samples[0]);
    (p / n - e) / (d / n)
}

#[test]
fn from_rare_samples_the_ledger_closes_the_balance_of_every_step() {
    // Steady flow at dt 0.1 (implicit): the balance's own gap is about
    // 0.2 % (tests/energy_balance.rs).
    let mut cfg = config(Scheme::ImplicitDamping, false, true, 1);
    cfg.integrator.dt = 0.1;
    cfg.run.sample_every = RATE * 0.1;
    let mut sim = cfg.simulation(None).unwrap();
    sim.run_for_strain(1.0).unwrap();
    let mut samples = Vec::new();
    sim.advance(8000, &mut |snap| samples.push(Sample::from_snapshot(snap)))
        .unwrap();
    // Every 100th sample, the first and the last of the window included.
    let samples = &samples[..7901];
    let all = every_step_closed(samples, 0.1);
    let rare: Vec<&Sample> = samples.iter().step_by(100).collect();
    let b = ClosedBalance::of_window(&rare, 8).unwrap();
    assert!(
        (b.closed - all).abs() < 1e-9,
        "ledger {b:?} against every-step {all}"
    );
    assert!((b.closed - 1.0).abs() < 0.004, "{b:?}");
    assert!(b.error < 2e-3, "{b:?}");
    // The ratio of the sampled means, for comparison: its boundary term is
    // the change of stored energy over the window.
    let mean = |f: fn(&Sample) -> f64| rare.iter().map(|s| f(s)).sum::<f64>() / rare.len() as f64;
    let ratio = mean(|s| s.power_in) / mean(|s| s.dissipation);
    eprintln!(
        "closed balance {:.5} +- {:.5} (every step {all:.5}); ratio of sampled means {ratio:.5}",
        b.closed, b.error
    );
}

#[test]
fn with_a_langevin_thermostat_the_heat_closes_the_balance() {
    let mut cfg = config(Scheme::ImplicitDamping, false, true, 25);
    cfg.integrator.dt = 0.1;
    cfg.run.sample_every = RATE * 0.1 * 25.0;
    cfg.thermostat = ThermostatSpec::Langevin {
        temperature: 1e-4,
        friction: 0.1,
    };
    let mut sim = cfg.simulation(None).unwrap();
    sim.run_for_strain(0.5).unwrap();
    let mut samples = Vec::new();
    sim.advance(6000, &mut |snap| samples.push(Sample::from_snapshot(snap)))
        .unwrap();
    let window: Vec<&Sample> = samples.iter().collect();
    let b = ClosedBalance::of_window(&window, 8).unwrap();
    // The thermostat's heat is a sizeable part of the budget here.
    assert!(b.heat_in.abs() > 0.05 * b.dissipated, "{b:?}");
    assert!((b.closed - 1.0).abs() < 0.01, "{b:?}");
    // Without the heat, the balance would be off by the heat's share.
    let without = (b.work_in - b.stored_change) / b.dissipated;
    assert!((without - 1.0).abs() > 0.04, "{b:?}");
}

#[test]
fn a_ledger_run_stopped_and_resumed_gives_the_same_bits() {
    let cfg = config(Scheme::ImplicitDamping, false, true, 10);
    let (full, stopped) = (
        TempDir::new("ledger", "full"),
        TempDir::new("ledger", "stopped"),
    );
    let out = run::start(&cfg, &full.0, &mut |_| {}).unwrap();
    let header = std::fs::read_to_string(full.0.join(run::TIMESERIES_FILE)).unwrap();
    assert!(
        header
            .lines()
            .next()
            .unwrap()
            .ends_with("work_in,dissipated,heat_in"),
        "{}",
        header.lines().next().unwrap()
    );
    let closed = out.summary.energy_ledger.expect("the summary's ledger");
    assert!((closed.closed - 1.0).abs() < 0.02, "{closed:?}");
    let mut asked = 0;
    let err = run::start_until(&cfg, &stopped.0, &mut |_| {}, &mut || {
        asked += 1;
        asked == 2
    })
    .unwrap_err();
    assert!(matches!(err, rheodisk::Error::Interrupted { .. }), "{err}");
    run::resume_until(&stopped.0, &mut |_| {}, &mut || false).unwrap();
    for file in [run::TIMESERIES_FILE, run::SUMMARY_FILE] {
        let read = |d: &std::path::Path| std::fs::read_to_string(d.join(file)).unwrap();
        let (a, b) = (read(&full.0), read(&stopped.0));
        if file == run::SUMMARY_FILE {
            // Wall times differ; the ledger's numbers do not.
            let ledger = |t: &str| {
                serde_json::from_str::<serde_json::Value>(t).unwrap()["energy_ledger"].clone()
            };
            assert_eq!(ledger(&a), ledger(&b));
        } else {
            assert_eq!(a, b, "the resumed run gives other bits");
        }
    }
}

/// Stress control feeds the box the stress of every step, from the light
/// sums between samples: sampled at every step, the rate follows the feed
/// law `gammadot' = gammadot + dt (sigma_0 - sigma) / mu` with the stress of
/// the full sums (`Sample::sigma`, the DPD thermostat's pair virial
/// included), and a run sampled every 20 steps ends in the same state, bit
/// for bit, for each scheme and with the thermostat.
#[test]
fn stress_control_from_the_light_sums_has_the_bits_of_the_full_sums() {
    let (sigma0, inertia) = (2e-3, 2.0);
    let cases = [
        (Scheme::ImplicitDamping, ThermostatSpec::None),
        (Scheme::VelocityVerlet, ThermostatSpec::None),
        (
            Scheme::ImplicitDamping,
            ThermostatSpec::Dpd {
                temperature: 1e-4,
                friction: 0.5,
                cutoff: None,
            },
        ),
    ];
    for (scheme, thermostat) in cases {
        let what = format!("{scheme:?}, {thermostat:?}");
        let run = |every: u64| {
            let mut cfg = config(scheme, false, false, every);
            cfg.thermostat = thermostat;
            let mut sim = cfg.simulation(None).unwrap();
            sim.advance(100, &mut |_| {}).unwrap();
            sim.dynamics_mut()
                .set_drive(rheodisk::boundary::Drive::Stress {
                    sigma0,
                    inertia,
                    from_rest: false,
                })
                .unwrap();
            // (sigma of the full sums, the rate after the step's feed).
            let mut feed = Vec::new();
            sim.advance(STEPS, &mut |snap| {
                feed.push((Sample::from_snapshot(snap).sigma, snap.shear_rate));
            })
            .unwrap();
            (sim.dynamics().state_json(), feed)
        };
        let ((full, feed), (light, _)) = (run(1), run(20));
        let dt = config(scheme, false, false, 1).integrator.dt;
        for w in feed.windows(2) {
            let ((_, before), (sigma, after)) = (w[0], w[1]);
            let expected = dt * (sigma0 - sigma) / inertia;
            assert!(
                ((after - before) - expected).abs() <= 1e-9 * expected.abs().max(1e-9),
                "{what}: the rate moved by {} where sigma {sigma} gives {expected}",
                after - before
            );
        }
        assert!(
            (feed[feed.len() - 1].1 - RATE).abs() > 1e-6,
            "{what}: the rate did not move"
        );
        assert_eq!(full, light, "{what}: sampling changed the trajectory");
    }
}
