//! Determinism (STYLE.md, Tests; rapier's `snapshot_roundtrip.rs`): two runs
//! with one seed give bitwise-identical time series, a run checkpointed
//! halfway and resumed gives the same bits as one that never stopped, and
//! another seed gives another series. For both schemes, through the run
//! folder API (`rheodisk::run::start` / `run::resume`).
//!
//! The halfway checkpoint is the one the first run writes itself: the
//! progress callback copies `checkpoint.json` into a second folder at the
//! first sample past half the strain (the file then holds exactly the first
//! half), the first run goes on to the end, and the second folder is resumed.

use crate::common;

use common::TempDir;
use rheodisk::config::{DampingSpec, IntegratorSpec, RunSpec, SystemSpec};
use rheodisk::run::{self, CHECKPOINT_FILE, Checkpoint, RunOutcome, TIMESERIES_FILE};
use rheodisk::{RunConfig, Sample, Scheme};
use std::path::Path;

/// N = 300 at phi = 0.82, u = 2e-4 (the defaults), gammadot = 1e-2, strain
/// 3 (3000 steps at dt = 0.1): the run crosses several wraps of the
/// Lees-Edwards offset and many neighbour-list rebuilds, in well under a
/// second per run. Checkpoints every strain 0.25.
fn config(scheme: Scheme, seed: u64) -> RunConfig {
    RunConfig {
        system: SystemSpec {
            n: 300,
            ..SystemSpec::default()
        },
        damping: DampingSpec::Overlap { b: 2.0 },
        shear_rate: 1e-2,
        integrator: IntegratorSpec {
            dt: 0.1,
            scheme,
            ..IntegratorSpec::default()
        },
        run: RunSpec {
            strain: 3.0,
            transient: 1.0,
            sample_every: 0.01,
            blocks: 10,
            checkpoint_every: 0.25,
            ..RunSpec::default()
        },
        seed,
        ..RunConfig::default()
    }
}

/// The bits of every value of every sample.
fn bits(samples: &[Sample]) -> Vec<[u64; 16]> {
    samples
        .iter()
        .map(|s| s.values().map(f64::to_bits))
        .collect()
}

/// Index and column of the first difference, if any.
fn first_difference(a: &[Sample], b: &[Sample]) -> Option<(usize, &'static str)> {
    if a.len() != b.len() {
        return Some((a.len().min(b.len()), "length"));
    }
    let (ba, bb) = (bits(a), bits(b));
    (0..a.len()).find_map(|i| {
        (0..16)
            .find(|&k| ba[i][k] != bb[i][k])
            .map(|k| (i, Sample::COLUMNS[k]))
    })
}

fn assert_same_bits(a: &RunOutcome, b: &RunOutcome, what: &str) {
    assert_eq!(
        first_difference(&a.samples, &b.samples),
        None,
        "{what}: samples differ (first difference: sample, column)"
    );
    let csv = |dir: &Path| std::fs::read_to_string(dir.join(TIMESERIES_FILE)).unwrap();
    assert!(csv(&a.dir) == csv(&b.dir), "{what}: timeseries.csv differ");
    let (sa, sb) = (&a.summary, &b.summary);
    for (name, x, y) in [
        ("sigma", sa.sigma, sb.sigma),
        ("pressure", sa.pressure, sb.pressure),
        ("z", sa.z, sb.z),
        ("dissipation", sa.dissipation, sb.dissipation),
    ] {
        assert_eq!(
            (x.mean.to_bits(), x.err.to_bits()),
            (y.mean.to_bits(), y.err.to_bits()),
            "{what}: summary {name} differs: {x:?} vs {y:?}"
        );
    }
    assert_eq!(sa.steps, sb.steps, "{what}: steps");
}

fn one_seed_and_resume_give_the_same_bits(scheme: Scheme) {
    let tag = format!("{scheme:?}");
    let (a, b, c) = (
        TempDir::new("determinism", &format!("{tag}-a")),
        TempDir::new("determinism", &format!("{tag}-b")),
        TempDir::new("determinism", &format!("{tag}-c")),
    );
    let cfg = config(scheme, 7);
    std::fs::create_dir_all(&c.0).unwrap();

    // Run A, never stopped; its halfway checkpoint is copied to folder C.
    let half = 0.5 * cfg.run.strain;
    let mut copied = false;
    let full = run::start(&cfg, &a.0, &mut |p| {
        if !copied && p.strain > half + 1e-9 {
            std::fs::copy(a.0.join(CHECKPOINT_FILE), c.0.join(CHECKPOINT_FILE)).unwrap();
            copied = true;
        }
    })
    .unwrap();
    assert!(copied, "the run never passed half its strain");
    let total = full.samples.len();
    assert_eq!(total, 300);

    // The copy holds exactly the first half.
    let text = std::fs::read_to_string(c.0.join(CHECKPOINT_FILE)).unwrap();
    let cp: Checkpoint = serde_json::from_str(&text).unwrap();
    assert_eq!(cp.samples.len(), total / 2, "checkpoint is not at half");
    assert_eq!(
        first_difference(&cp.samples, &full.samples[..total / 2]),
        None
    );

    // Run B: same seed, separate folder.
    let again = run::start(&cfg, &b.0, &mut |_| {}).unwrap();
    assert_same_bits(&full, &again, &format!("{tag}: two runs with one seed"));

    // Run C: resumed from the halfway checkpoint.
    let resumed = run::resume(&c.0, &mut |_| {}).unwrap();
    assert_same_bits(&full, &resumed, &format!("{tag}: resumed at half"));
}

#[test]
fn implicit_damping_one_seed_and_resume_give_the_same_bits() {
    one_seed_and_resume_give_the_same_bits(Scheme::ImplicitDamping);
}

#[test]
fn velocity_verlet_one_seed_and_resume_give_the_same_bits() {
    one_seed_and_resume_give_the_same_bits(Scheme::VelocityVerlet);
}

#[test]
fn pairwise_split_one_seed_and_resume_give_the_same_bits() {
    one_seed_and_resume_give_the_same_bits(Scheme::PairwiseSplit);
}

#[test]
fn different_seeds_give_different_series() {
    for scheme in Scheme::ALL {
        let series = |seed: u64| {
            let cfg = RunConfig {
                run: RunSpec {
                    strain: 0.2,
                    transient: 0.0,
                    sample_every: 0.01,
                    blocks: 2,
                    ..RunSpec::default()
                },
                ..config(scheme, seed)
            };
            let mut sim = cfg.simulation(None).unwrap();
            let mut out = Vec::new();
            sim.advance(cfg.total_steps(), &mut |s| {
                out.push(Sample::from_snapshot(s))
            })
            .unwrap();
            out
        };
        let (one, two) = (series(7), series(8));
        assert_eq!(one.len(), two.len());
        // Every sample differs in sigma (not merely some late one).
        for (i, (x, y)) in one.iter().zip(&two).enumerate() {
            assert_ne!(
                x.sigma.to_bits(),
                y.sigma.to_bits(),
                "{scheme:?}: sample {i}"
            );
        }
        // And the helper that found nothing above can find a difference.
        assert_eq!(first_difference(&one, &two), Some((0, "sigma")));
    }
}
