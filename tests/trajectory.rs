//! Trajectories of a run and starts from configuration files: the frames of
//! `trajectory.gsd` are the run's states exactly, a killed run's file is cut
//! back and continued on resume to the bytes of a run never stopped, a run
//! started from a frame continues the other run's trajectory, and a run
//! started from the LAMMPS golden data file reproduces LAMMPS's forces.

use crate::common;

use common::{TempDir, rel};
use rheodisk::RunConfig;
use rheodisk::config::{DampingSpec, RunSpec, SystemSpec};
use rheodisk::run::{self, CHECKPOINT_FILE, CONFIG_FILE, Checkpoint};
use rheodisk::traj::{Frame, GsdReader, read_xyz};
use rheodisk::trajectory::{TrajectoryFormat, TrajectorySpec};
use std::path::{Path, PathBuf};

fn config(format: TrajectoryFormat) -> RunConfig {
    RunConfig {
        system: SystemSpec {
            n: 200,
            ..SystemSpec::default()
        },
        shear_rate: 1e-2,
        run: RunSpec {
            strain: 2.0,
            transient: 0.5,
            sample_every: 0.01,
            blocks: 4,
            checkpoint_every: 0.5,
            trajectory: Some(TrajectorySpec {
                every: 0.1,
                format,
                contacts: true,
            }),
            ..RunSpec::default()
        },
        seed: 3,
        ..RunConfig::default()
    }
}

fn frames(dir: &Path, format: TrajectoryFormat) -> Vec<Frame> {
    let path = dir.join(format.file_name());
    match format {
        TrajectoryFormat::Gsd => {
            let r = GsdReader::open(&path).unwrap();
            (0..r.len()).map(|i| r.read_frame(i).unwrap()).collect()
        }
        TrajectoryFormat::Xyz => read_xyz(&path).unwrap(),
    }
}

fn checkpoint(dir: &Path) -> Checkpoint {
    serde_json::from_str(&std::fs::read_to_string(dir.join(CHECKPOINT_FILE)).unwrap()).unwrap()
}

#[test]
fn gsd_frames_are_the_run_states_and_its_samples() {
    let dir = TempDir::new("trajectory", "states");
    let cfg = config(TrajectoryFormat::Gsd);
    let out = run::start(&cfg, &dir.0, &mut |_| {}).unwrap();
    let f = frames(&dir.0, TrajectoryFormat::Gsd);
    // One frame every 0.1 of strain over 2.0.
    assert_eq!(f.len(), 20);
    for (k, frame) in f.iter().enumerate() {
        let sample = &out.samples[10 * k + 9];
        assert_eq!(frame.logged("strain"), Some(sample.strain), "frame {k}");
        assert_eq!(frame.logged("sigma_xy"), Some(sample.sigma), "frame {k}");
        assert_eq!(frame.logged("z"), Some(sample.z), "frame {k}");
        // z counts each interacting pair twice over the disks.
        let contacts: u32 = frame.contacts.as_ref().unwrap().iter().sum();
        assert_eq!(contacts as f64 / frame.len() as f64, sample.z, "frame {k}");
    }
    // The last frame is the final state of the checkpoint, disk by disk
    // (frames in the initial order, the state in cell order).
    let cp = checkpoint(&dir.0);
    let p: rheodisk::Particles = serde_json::from_value(cp.state["particles"].clone()).unwrap();
    let last = f.last().unwrap();
    let g = cfg.shear_rate;
    for i in 0..p.len() {
        let k = p.id[i] as usize;
        assert_eq!(last.pos[k], [p.pos[i].x, p.pos[i].y], "disk {k}");
        assert_eq!(last.diameter[k], p.diameter[i]);
        let v = last.vel.as_ref().unwrap()[k];
        assert_eq!(v, [p.vel[i].x + g * p.pos[i].y, p.vel[i].y], "disk {k}");
    }
    let (lx, ly) = last.box_lengths;
    let offset = 2.0 * ly - lx * (2.0 * ly / lx + 0.5).floor();
    assert!((last.tilt - offset).abs() < 1e-9 * lx, "tilt {}", last.tilt);
    assert_eq!(last.type_names, ["small", "large"]);
    assert_eq!(last.type_id.iter().filter(|&&t| t == 0).count(), 100);
}

/// A run killed after its checkpoint at half the strain, with frames beyond
/// the checkpoint and a torn frame at the end of its trajectory, resumes to
/// the trajectory of a run never stopped.
fn killed_and_resumed(format: TrajectoryFormat) {
    let tag = format!("{format:?}");
    let (a, c) = (
        TempDir::new("trajectory", &format!("{tag}-a")),
        TempDir::new("trajectory", &format!("{tag}-c")),
    );
    std::fs::create_dir_all(&c.0).unwrap();
    let cfg = config(format);
    let name = format.file_name();
    let mut copied = false;
    run::start(&cfg, &a.0, &mut |p| {
        // Past the checkpoint at 1.0, two frames later: what a kill leaves.
        if !copied && p.strain > 1.2 + 1e-9 {
            for f in [CHECKPOINT_FILE, CONFIG_FILE, name] {
                std::fs::copy(a.0.join(f), c.0.join(f)).unwrap();
            }
            copied = true;
        }
    })
    .unwrap();
    assert!(copied);
    assert_eq!(checkpoint(&c.0).trajectory_frames, 10);
    assert_eq!(frames(&c.0, format).len(), 12);
    // Half of a frame's bytes appended: a torn last frame.
    let path = c.0.join(name);
    let bytes = std::fs::read(a.0.join(name)).unwrap();
    let mut torn = std::fs::read(&path).unwrap();
    let next_frame = bytes.len().saturating_sub(torn.len()).min(8000) / 4;
    torn.extend_from_slice(&bytes[torn.len()..torn.len() + next_frame]);
    std::fs::write(&path, torn).unwrap();
    run::resume(&c.0, &mut |_| {}).unwrap();
    let (fa, fc) = (frames(&a.0, format), frames(&c.0, format));
    assert_eq!(fa.len(), 20);
    assert!(fa == fc, "{tag}: resumed trajectory differs");
    assert!(
        std::fs::read(a.0.join(name)).unwrap() == std::fs::read(c.0.join(name)).unwrap(),
        "{tag}: resumed trajectory file differs in its bytes"
    );
}

#[test]
fn a_killed_gsd_trajectory_resumes_to_the_uninterrupted_one() {
    killed_and_resumed(TrajectoryFormat::Gsd);
}

#[test]
fn a_killed_xyz_trajectory_resumes_to_the_uninterrupted_one() {
    killed_and_resumed(TrajectoryFormat::Xyz);
}

/// A run started from frame 9 (strain 1.0) of another run's trajectory
/// continues that run: the frame carries the integrator's forces and the
/// implicit solve's correction besides positions and velocities, so the
/// samples after it are the other run's, to rounding (the disks are in
/// another order, so sums are added in another order).
#[test]
fn a_run_started_from_a_gsd_frame_continues_the_other_run() {
    let (a, b) = (
        TempDir::new("trajectory", "from-a"),
        TempDir::new("trajectory", "from-b"),
    );
    let cfg = config(TrajectoryFormat::Gsd);
    let first = run::start(&cfg, &a.0, &mut |_| {}).unwrap();
    let mut next = cfg.clone();
    next.start = Some(a.0.join("trajectory.gsd").to_string_lossy().into_owned());
    next.start_frame = Some(9);
    next.run.strain = 0.5;
    next.run.transient = 0.1;
    next.run.trajectory = None;
    let cont = run::start(&next, &b.0, &mut |_| {}).unwrap();
    // The resolved run file records the frame and the system it measured.
    let resolved =
        RunConfig::from_ron(&std::fs::read_to_string(b.0.join(CONFIG_FILE)).unwrap()).unwrap();
    assert_eq!(resolved.start_frame, Some(9));
    assert_eq!(resolved.system.n, 200);
    assert!(rel(resolved.system.phi, 0.82, 1e-300) < 1e-12);
    assert_eq!(resolved.relax, None);
    for k in 0..10 {
        let (x, y) = (&cont.samples[k], &first.samples[100 + k]);
        assert!(
            (x.strain - (y.strain - 1.0)).abs() < 1e-9,
            "sample {k}: strain {} vs {}",
            x.strain,
            y.strain
        );
        for (name, p, q) in [
            ("sigma", x.sigma, y.sigma),
            ("pressure", x.pressure, y.pressure),
            ("energy", x.energy_potential, y.energy_potential),
        ] {
            assert!(
                rel(p, q, 1e-12) < 1e-8,
                "sample {k} {name}: {p} from the frame vs {q} in the first run"
            );
        }
        assert_eq!(x.z, y.z, "sample {k}: z");
    }
}

fn golden(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/lammps-golden")
        .join(name)
}

/// The golden configuration, written by LAMMPS, read as a start: the forces
/// of the run's first evaluation are LAMMPS's, per atom.
#[test]
fn a_run_started_from_the_lammps_golden_file_has_its_forces() {
    use rheodisk::trajectory::{StartFrom, read_start, resolve_from_frame, state_of_frame};
    let expected: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(golden("expected.json")).unwrap()).unwrap();
    let data = golden("config.data");
    let StartFrom::File { index, frame } = read_start(data.to_str().unwrap(), None).unwrap() else {
        panic!("a data file is not a run folder");
    };
    assert_eq!(index, 0);
    for u in [2e-4, 5e-3] {
        let cfg = RunConfig {
            potential: rheodisk::potential::PotentialSpec::HarmonicAttractive { u, eps: 1.0 },
            damping: DampingSpec::Overlap {
                b: expected["b"].as_f64().unwrap(),
            },
            shear_rate: expected["gammadot"].as_f64().unwrap(),
            system: SystemSpec {
                size_ratio: 1.4,
                ..SystemSpec::default()
            },
            ..RunConfig::default()
        };
        let resolved = resolve_from_frame(&cfg, &frame, index).unwrap();
        assert_eq!(resolved.system.n, 256);
        assert!(rel(resolved.system.phi, 0.86, 1.0) < 1e-12);
        let state = state_of_frame(&resolved, &frame).unwrap();
        let sim = resolved.simulation(Some(state)).unwrap();
        let state = sim.dynamics().state_json();
        let p: rheodisk::Particles = serde_json::from_value(state["particles"].clone()).unwrap();
        let force: Vec<[f64; 2]> = serde_json::from_value(state["force"].clone()).unwrap();
        let case = expected["cases"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["u"].as_f64().unwrap() == u)
            .unwrap();
        let want = case["with_velocities"]["forces"].as_object().unwrap();
        let rms = (want
            .values()
            .map(|f| {
                let f: Vec<f64> = serde_json::from_value(f.clone()).unwrap();
                f[0] * f[0] + f[1] * f[1]
            })
            .sum::<f64>()
            / 256.0)
            .sqrt();
        for i in 0..p.len() {
            // Disk ids are the file's atom ids less one.
            let atom = frame.id[p.id[i] as usize] + 1;
            let f: Vec<f64> = serde_json::from_value(want[&atom.to_string()].clone()).unwrap();
            let d = ((force[i][0] - f[0]).powi(2) + (force[i][1] - f[1]).powi(2)).sqrt();
            let tol = 1e-11_f64.max(1e-9 * (f[0].hypot(f[1])).max(rms));
            assert!(
                d <= tol,
                "u = {u}, atom {atom}: force {:?} vs LAMMPS {f:?}",
                force[i]
            );
        }
    }
}

#[test]
fn bad_starts_and_trajectories_are_refused_before_any_work() {
    let dir = TempDir::new("trajectory", "bad");
    let mut cfg = config(TrajectoryFormat::Gsd);
    cfg.run.trajectory.as_mut().unwrap().every = 0.001;
    let e = run::start(&cfg, &dir.0, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("run.trajectory.every"), "{e}");
    assert!(!dir.0.exists(), "a refused run wrote {}", dir.0.display());

    // A frame out of range, a truncated GSD file and a 3D data file.
    let src = TempDir::new("trajectory", "bad-src");
    let mut short = config(TrajectoryFormat::Gsd);
    short.run.strain = 1.0;
    run::start(&short, &src.0, &mut |_| {}).unwrap();
    let gsd = src.0.join("trajectory.gsd");
    let mut from = config(TrajectoryFormat::Gsd);
    from.start = Some(gsd.to_string_lossy().into_owned());
    from.start_frame = Some(10);
    let e = run::start(&from, &dir.0, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("10") && e.contains("0..10"), "{e}");
    assert!(!dir.0.exists());
    let cut = src.0.join("cut.gsd");
    std::fs::write(&cut, &std::fs::read(&gsd).unwrap()[..100]).unwrap();
    from.start = Some(cut.to_string_lossy().into_owned());
    from.start_frame = None;
    let e = run::start(&from, &dir.0, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("truncated"), "{e}");
    let text = std::fs::read_to_string(golden("config.data"))
        .unwrap()
        .replace("-0.5 0.5 zlo zhi", "-5 5 zlo zhi")
        .replace(" 0 0 0 0\n", " 1.0 0 0 0\n");
    let data3d = src.0.join("3d.data");
    std::fs::write(&data3d, text).unwrap();
    from.start = Some(data3d.to_string_lossy().into_owned());
    let e = run::start(&from, &dir.0, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("3d.data"), "{e}");
    assert!(!dir.0.exists());
}
