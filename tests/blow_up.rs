//! A run that explodes stops with the step, the strain and the particle, and
//! keeps the files it wrote.

use rheodisk::config::DampingSpec;
use rheodisk::integrate::IntegrateError;
use rheodisk::potential::PotentialSpec;
use rheodisk::{Error, RunConfig};

/// Hertzian disks squeezed to phi = 1.2 from random positions, undamped, at
/// twice the stable timestep: the first overlaps fling disks apart.
fn exploding() -> RunConfig {
    let mut c = RunConfig::default();
    c.system.n = 200;
    c.system.phi = 1.2;
    c.potential = PotentialSpec::Hertzian { eps: 1.0 };
    c.damping = DampingSpec::None;
    c.integrator.dt = 0.8;
    c.relax = None;
    c.shear_rate = 0.01;
    c.run.strain = 2.0;
    c.run.transient = 0.5;
    c.run.checkpoint_every = 0.1;
    c
}

#[test]
fn explosion_names_step_strain_and_particle() {
    let config = exploding();
    config.validate().unwrap();
    let mut sim = config.simulation(None).unwrap();
    let err = sim.run_for_strain(2.0).unwrap_err();
    match err {
        Error::Integrate(IntegrateError::Exploded {
            particle,
            displacement,
            limit,
            step,
            strain,
        }) => {
            assert!(particle < 200);
            assert!(displacement > limit);
            assert!(step >= 1);
            assert!((strain - step as f64 * 0.01 * 0.8).abs() < 1e-12);
            let text = err.to_string();
            assert!(text.contains(&format!("particle {particle}")), "{text}");
            assert!(text.contains(&format!("step {step}")), "{text}");
        }
        Error::Integrate(IntegrateError::NonFinite { particle, .. }) => assert!(particle < 200),
        other => panic!("expected an explosion, got {other}"),
    }
}

#[test]
fn exploded_run_keeps_its_files() {
    let dir = std::env::temp_dir().join(format!("rheodisk-blow-up-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let err = rheodisk::run::start(&exploding(), &dir, &mut |_| {}).unwrap_err();
    assert!(matches!(err, Error::Integrate(_)), "{err}");
    let config = std::fs::read_to_string(dir.join(rheodisk::run::CONFIG_FILE)).unwrap();
    assert!(RunConfig::from_ron(&config).is_ok());
    let series = std::fs::read_to_string(dir.join(rheodisk::run::TIMESERIES_FILE)).unwrap();
    assert!(series.starts_with("strain,time,sigma"));
    assert!(!dir.join(rheodisk::run::SUMMARY_FILE).exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn stable_timestep_does_not_explode() {
    // The same squeezed packing, damped and at the default timestep, runs.
    let mut config = exploding();
    config.damping = DampingSpec::Overlap { b: 2.0 };
    config.integrator.dt = 0.1;
    let mut sim = config.simulation(None).unwrap();
    sim.run_for_strain(0.05).unwrap();
}
