//! The one pipeline: a [`Run`] in memory runs the same protocol, with the
//! same bits, as the run folder `rheodisk run` writes; a walls box driven
//! through `Simulation::run_for_strain` runs the strain asked; the timestep
//! limit refuses an unstable dt from the builder with the run file's
//! message.

use crate::common;

use common::TempDir;
use rheodisk::config::{BoundarySpec, Drive, RunSpec, Stage, SystemSpec};
use rheodisk::potential::PotentialSpec;
use rheodisk::run::{self, Run};
use rheodisk::{HarmonicAttractive, OverlapDamping, Packing, RunConfig, Scheme, Simulation};

fn rate(r: f64, strain: f64) -> Stage {
    Stage {
        drive: Drive::Rate(r),
        strain: Some(strain),
        time: None,
    }
}

/// 200 disks at phi 0.82: steady shear, then one cycle of oscillatory
/// shear of amplitude 0.02 and period 100; profiles every 0.05 of strain.
fn two_stages() -> RunConfig {
    RunConfig {
        system: SystemSpec {
            n: 200,
            phi: 0.82,
            ..SystemSpec::default()
        },
        potential: PotentialSpec::HarmonicAttractive { u: 2e-3, eps: 1.0 },
        shear_rate: 1e-2,
        stages: vec![
            rate(1e-2, 0.6),
            Stage {
                drive: Drive::Oscillatory {
                    amplitude: 0.02,
                    omega: std::f64::consts::TAU / 100.0,
                },
                strain: None,
                time: Some(100.0),
            },
        ],
        run: RunSpec {
            sample_every: 0.01,
            blocks: 4,
            checkpoint_every: 0.2,
            profile_slabs: Some(5),
            profile_every: Some(0.05),
            ..RunSpec::default()
        },
        ..RunConfig::default()
    }
}

fn bits(samples: &[rheodisk::Sample]) -> Vec<Vec<u64>> {
    samples
        .iter()
        .map(|s| s.values().iter().map(|v| v.to_bits()).collect())
        .collect()
}

#[test]
fn a_run_in_memory_follows_the_stages_of_the_run_folder_bit_for_bit() {
    let cfg = two_stages();
    let dir = TempDir::new("pipeline", "folder");
    let folder = run::start(&cfg, &dir.0, &mut |_| {}).unwrap();
    let mut memory = Run::start(&cfg, None).unwrap();
    // In uneven pieces: the steps do not depend on how they are asked for.
    let total = memory.total_steps();
    for piece in [7, 113, 250] {
        memory.advance(piece, &mut |_| {}, &mut || false).unwrap();
    }
    assert!(memory.stage() == 1, "the oscillation runs after 300 steps");
    let outcome = memory.run_to_end(&mut |_| {}, &mut || false).unwrap();
    assert_eq!(memory.steps(), total);
    assert_eq!(bits(&outcome.samples), bits(&folder.samples));
    // The second stage oscillated: up by its amplitude, and back after its
    // one cycle to the strain it began at.
    assert_eq!(memory.sample_stages().last(), Some(&1));
    let second: Vec<f64> = outcome
        .samples
        .iter()
        .zip(memory.sample_stages())
        .filter(|&(_, &k)| k == 1)
        .map(|(s, _)| s.strain)
        .collect();
    let top = second.iter().copied().fold(f64::MIN, f64::max);
    let end = second[second.len() - 1];
    assert!((top - 0.6 - 0.02).abs() < 1e-4, "peak strain {top}");
    assert!((end - 0.6).abs() < 1e-9, "strain after one cycle {end}");
    let text = std::fs::read_to_string(dir.0.join(run::TIMESERIES_FILE)).unwrap();
    assert_eq!(memory.timeseries_csv(), text);
    assert_eq!(
        serde_json::to_string(&outcome.summary.sigma).unwrap(),
        serde_json::to_string(&folder.summary.sigma).unwrap()
    );
    assert_eq!(
        memory.simulation().dynamics().state_json(),
        run_state(&dir.0),
        "the same final state"
    );
}

fn run_state(dir: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join(run::CHECKPOINT_FILE)).unwrap();
    let cp: serde_json::Value = serde_json::from_str(&text).unwrap();
    cp["state"].clone()
}

#[test]
fn a_run_in_memory_refuses_a_trajectory_it_has_no_folder_for() {
    let mut cfg = two_stages();
    cfg.run.trajectory = Some(rheodisk::trajectory::TrajectorySpec {
        every: 0.1,
        format: rheodisk::trajectory::TrajectoryFormat::Gsd,
        contacts: false,
    });
    let e = Run::start(&cfg, None).unwrap_err().to_string();
    assert!(e.contains("run.trajectory"), "{e}");
    // With a folder it writes it.
    let dir = TempDir::new("pipeline", "trajectory");
    let mut r = Run::start(&cfg, Some(&dir.0)).unwrap();
    r.run_to_end(&mut |_| {}, &mut || false).unwrap();
    assert!(dir.0.join("trajectory.gsd").exists());
}

#[test]
fn a_run_without_stages_is_lengthened_in_memory_as_one_started_longer() {
    let mut cfg = two_stages();
    cfg.stages.clear();
    cfg.run.strain = 0.5;
    cfg.run.transient = 0.1;
    let mut long = cfg.clone();
    long.run.strain = 1.0;
    let reference = Run::start(&long, None)
        .unwrap()
        .run_to_end(&mut |_| {}, &mut || false)
        .unwrap();
    let mut r = Run::start(&cfg, None).unwrap();
    r.run_to_end(&mut |_| {}, &mut || false).unwrap();
    r.extend(1.0).unwrap();
    let out = r.run_to_end(&mut |_| {}, &mut || false).unwrap();
    assert_eq!(bits(&out.samples), bits(&reference.samples));
    assert_eq!(out.summary.sigma.mean, reference.summary.sigma.mean);
    // Stages cannot be lengthened.
    let mut staged = Run::start(&two_stages(), None).unwrap();
    let e = staged.extend(10.0).unwrap_err().to_string();
    assert!(e.contains("stages"), "{e}");
}

#[test]
fn run_for_strain_between_walls_runs_the_strain_asked() {
    let cfg = RunConfig {
        system: SystemSpec {
            n: 300,
            phi: 0.82,
            aspect: 1.5,
            ..SystemSpec::default()
        },
        shear_rate: 1e-2,
        boundary: BoundarySpec::Walls {
            thickness: 2.0,
            mass: None,
        },
        stages: vec![rate(1e-2, 1.0)],
        ..RunConfig::default()
    };
    let mut sim = cfg.simulation(None).unwrap();
    assert_eq!(sim.drive_rate(), 1e-2);
    sim.run_for_strain(0.05).unwrap();
    let strain = sim.dynamics().strain();
    // 0.05 / (1e-2 * 0.2) = 25 steps of the wall at v_w = gammadot_w l_y.
    assert_eq!(sim.dynamics().steps(), 25);
    assert!((strain - 0.05).abs() < 1e-12, "wall strain {strain}");
}

#[test]
fn the_builder_refuses_an_unstable_dt_with_the_run_files_message() {
    // Past 2 / sqrt(12 k / m) = 0.408 for k = 2 eps: every scheme.
    for (scheme, dt) in [
        (Scheme::ImplicitDamping, 0.45),
        (Scheme::PairwiseSplit, 0.41),
    ] {
        let built = Simulation::builder()
            .packing(Packing::bidisperse(100, 1.4).phi(0.82).seed(1))
            .potential(HarmonicAttractive::new(2e-4).unwrap())
            .damping(OverlapDamping { b: 2.0 })
            .scheme(scheme)
            .shear_rate(1e-3)
            .dt(dt)
            .build();
        let from_builder = built.unwrap_err().to_string();
        let mut cfg = RunConfig::default();
        cfg.integrator.dt = dt;
        cfg.integrator.scheme = scheme;
        let from_file = cfg.validate().unwrap_err().to_string();
        assert!(from_builder.contains("integrator.dt"), "{from_builder}");
        assert_eq!(from_builder, from_file, "{scheme:?} dt {dt}");
    }
    // Stable steps build.
    Simulation::builder()
        .packing(Packing::bidisperse(100, 1.4).phi(0.82).seed(1))
        .shear_rate(1e-3)
        .dt(0.4)
        .build()
        .unwrap();
}

#[path = "../examples/user_observer.rs"]
mod user_observer;

#[test]
fn a_user_observer_writes_its_file_and_resumes_with_the_run() {
    let whole = TempDir::new("pipeline", "observer-whole");
    let stopped = TempDir::new("pipeline", "observer-stopped");
    let a = user_observer::observed_run(&whole.0, None).unwrap();
    let b = user_observer::observed_run(&stopped.0, Some(1)).unwrap();
    // A row every 0.05 of strain over 1.0: 20 rows under the header.
    assert_eq!(a.lines().count(), 21, "{a}");
    assert_eq!(a, b, "the stopped and resumed run's observer saw the same");
    let speeds: Vec<f64> = a
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert!(speeds.iter().all(|&v| v > 0.0 && v < 1.0), "{speeds:?}");
}

#[path = "../examples/user_thermostat.rs"]
mod user_thermostat;

#[test]
fn a_user_thermostat_through_the_builder_holds_its_temperature() {
    // The damping alone keeps this flow far below either target; the
    // user's rescaling with tau = dt holds the kinetic temperature (N - 1
    // degrees of freedom, the rescaling's N: 0.25 % apart) at each within
    // 1 %, and a weaker coupling holds it below, as its balance with the
    // damping's losses says.
    let athermal = user_thermostat::held_temperature(1e-4, None, 3000).unwrap();
    for target in [1e-4, 1e-3] {
        assert!(athermal < 0.1 * target, "athermal T_kin = {athermal:e}");
        let t = user_thermostat::held_temperature(target, Some(0.1), 3000).unwrap();
        assert!(
            (t / target - 1.0).abs() < 0.01,
            "T = {target:e}: <T_kin> = {t:e}"
        );
        let weak = user_thermostat::held_temperature(target, Some(5.0), 3000).unwrap();
        assert!(
            weak < t && weak > 0.5 * target,
            "tau 5: {weak:e}, tau dt: {t:e}"
        );
    }
}

#[path = "../examples/user_drive.rs"]
mod user_drive;

#[test]
fn a_user_drive_ramps_the_box_through_its_rates() {
    let steps = user_drive::ramp(1e-2, 1e-4, 3, 0.2).unwrap();
    let rates: Vec<f64> = steps.iter().map(|s| s.rate).collect();
    assert!((rates[1] - 1e-3).abs() < 1e-15 && (rates[2] - 1e-4).abs() < 1e-16);
    for s in &steps {
        // The box runs at the ramp's rate and gains rate * steps * dt of
        // strain (0.2 in whole steps of rate dt).
        assert_eq!(s.box_rate.to_bits(), s.rate.to_bits(), "{s:?}");
        assert!((s.strain - 0.2).abs() < 1e-9, "{s:?}");
    }
    // The stress follows the rate down the ramp.
    let (hi, lo) = (steps[0].sigma, steps[2].sigma);
    assert!(hi > lo && lo > 0.0, "{steps:?}");
}
