//! Thermostats through the run file and the run folder: a thermostatted run
//! resumed from its halfway checkpoint gives the same bits as one that never
//! stopped (the random numbers are a hash of the seed, the step and the
//! disks' ids, with no generator state to save), on one thread or two; the
//! temperatures go to `temperature.csv` and `summary.json`; a run without a
//! thermostat writes neither, nor a `thermostat` field in its `config.ron`.

use crate::common;

use common::TempDir;
use rheodisk::config::{DampingSpec, IntegratorSpec, RunSpec, SystemSpec};
use rheodisk::run::{self, CHECKPOINT_FILE, CONFIG_FILE, TEMPERATURE_FILE, TIMESERIES_FILE};
use rheodisk::thermostat::ThermostatSpec;
use rheodisk::{RunConfig, Scheme};

/// N = 300 at phi = 0.82, u = 2e-4, gammadot = 1e-2, strain 2 at dt = 0.1
/// (2000 steps), undamped, held at T = 1e-3.
fn config(thermostat: ThermostatSpec, threads: usize) -> RunConfig {
    RunConfig {
        system: SystemSpec {
            n: 300,
            ..SystemSpec::default()
        },
        damping: DampingSpec::None,
        thermostat,
        shear_rate: 1e-2,
        integrator: IntegratorSpec {
            dt: 0.1,
            scheme: Scheme::VelocityVerlet,
            threads,
            ..IntegratorSpec::default()
        },
        run: RunSpec {
            strain: 2.0,
            transient: 1.0,
            sample_every: 0.01,
            blocks: 10,
            checkpoint_every: 0.25,
            ..RunSpec::default()
        },
        seed: 3,
        ..RunConfig::default()
    }
}

const LANGEVIN: ThermostatSpec = ThermostatSpec::Langevin {
    temperature: 1e-3,
    friction: 0.5,
};
const DPD: ThermostatSpec = ThermostatSpec::Dpd {
    temperature: 1e-3,
    friction: 1.0,
    cutoff: None,
};

fn read(dir: &std::path::Path, file: &str) -> String {
    std::fs::read_to_string(dir.join(file)).unwrap()
}

#[test]
fn a_thermostatted_run_resumes_with_the_same_bits() {
    for (tag, spec) in [("langevin", LANGEVIN), ("dpd", DPD)] {
        let (a, b, c) = (
            TempDir::new("thermostat", &format!("{tag}-a")),
            TempDir::new("thermostat", &format!("{tag}-b")),
            TempDir::new("thermostat", &format!("{tag}-c")),
        );
        std::fs::create_dir_all(&c.0).unwrap();
        let cfg = config(spec, 1);
        let mut copied = false;
        let full = run::start(&cfg, &a.0, &mut |p| {
            if !copied && p.strain > 1.0 + 1e-9 {
                std::fs::copy(a.0.join(CHECKPOINT_FILE), c.0.join(CHECKPOINT_FILE)).unwrap();
                std::fs::copy(a.0.join(CONFIG_FILE), c.0.join(CONFIG_FILE)).unwrap();
                copied = true;
            }
        })
        .unwrap();
        assert!(copied);
        let resumed = run::resume(&c.0, &mut |_| {}).unwrap();
        for file in [TIMESERIES_FILE, TEMPERATURE_FILE] {
            assert!(
                read(&a.0, file) == read(&c.0, file),
                "{tag}: {file} differs after a resume"
            );
        }
        // Two threads: the same bits.
        let two = run::start(&config(spec, 2), &b.0, &mut |_| {}).unwrap();
        assert!(
            read(&a.0, TIMESERIES_FILE) == read(&b.0, TIMESERIES_FILE),
            "{tag}: two threads differ"
        );
        let t = full.summary.temperature.expect("a temperature summary");
        let r = resumed.summary.temperature.unwrap();
        assert_eq!(t.kinetic.mean.to_bits(), r.kinetic.mean.to_bits());
        assert_eq!(
            t.kinetic.mean.to_bits(),
            two.summary.temperature.unwrap().kinetic.mean.to_bits()
        );
        eprintln!(
            "{tag}: T_kin / T = {:.4} +- {:.4}, T_conf / T = {:.4} +- {:.4}",
            t.kinetic.mean / t.target,
            t.kinetic.err / t.target,
            t.configurational.mean / t.target,
            t.configurational.err / t.target
        );
        // Undamped and sheared at 1e-2, the power sigma gammadot A heats the
        // disks above T: by 7 % with Langevin on every disk, by a factor 3
        // with DPD on the overlapping pairs alone.
        let ratio = t.kinetic.mean / t.target;
        if matches!(spec, ThermostatSpec::Langevin { .. }) {
            assert!((ratio - 1.0).abs() < 0.2, "{t:?}");
        } else {
            assert!(ratio > 1.0 && ratio < 5.0, "{t:?}");
        }
        assert!(t.configurational.mean.is_finite());
        let rows = read(&a.0, TEMPERATURE_FILE).lines().count();
        assert_eq!(rows, full.samples.len() + 1, "{tag}: one row a sample");
        assert!(read(&a.0, CONFIG_FILE).contains("thermostat"));
    }
}

#[test]
fn without_a_thermostat_nothing_new_is_written() {
    let dir = TempDir::new("thermostat", "none");
    let mut cfg = config(ThermostatSpec::None, 1);
    cfg.run.strain = 0.5;
    cfg.run.transient = 0.1;
    let out = run::start(&cfg, &dir.0, &mut |_| {}).unwrap();
    assert!(out.summary.temperature.is_none());
    assert!(!dir.0.join(TEMPERATURE_FILE).exists());
    assert!(!read(&dir.0, CONFIG_FILE).contains("thermostat"));
    assert!(!read(&dir.0, CHECKPOINT_FILE).contains("temperatures"));
    let summary = read(&dir.0, run::SUMMARY_FILE);
    assert!(!summary.contains("temperature"), "{summary}");
}

#[test]
fn the_run_file_syntax_parses_and_round_trips() {
    let text = "(thermostat: Dpd(temperature: 0.002, friction: 1.5, cutoff: Some(0.9)))";
    let cfg = RunConfig::from_ron(text).unwrap();
    assert_eq!(
        cfg.thermostat,
        ThermostatSpec::Dpd {
            temperature: 0.002,
            friction: 1.5,
            cutoff: Some(0.9)
        }
    );
    cfg.validate().unwrap();
    let back = RunConfig::from_ron(&cfg.to_ron()).unwrap();
    assert_eq!(back.thermostat, cfg.thermostat);
    let cfg = RunConfig::from_ron("(thermostat: Dpd(temperature: 0.0, friction: 1.0))").unwrap();
    assert!(matches!(
        cfg.thermostat,
        ThermostatSpec::Dpd { cutoff: None, .. }
    ));
    assert_eq!(
        RunConfig::from_ron("()").unwrap().thermostat,
        ThermostatSpec::None
    );
}
