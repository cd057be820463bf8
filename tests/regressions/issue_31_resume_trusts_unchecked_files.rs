//! Symptom: `rheodisk run --resume` continued files it never checked. A
//! `profiles.csv` cut short was padded with NUL bytes mid-row; a checkpoint
//! whose byte counts were edited wrote NULs; an edited sample inside
//! `checkpoint.json` landed in `timeseries.csv` (only the state carried a
//! checksum); a checkpoint without its checksum resumed; a trajectory frame
//! count lowered by hand dropped frames; another run's `trajectory.gsd` was
//! cut and appended to.
//!
//! Fixed by a checksum of the whole checkpoint file (`Checkpoint::checksum`)
//! and checksums of what the resume continues (`profiles_fnv` over the first
//! `profiles_bytes` of `profiles.csv`, `trajectory_fnv` over the kept
//! frames): each is verified before any step, and the resume refused naming
//! the file.

use rheodisk::RunConfig;
use rheodisk::config::{RunSpec, SystemSpec};
use rheodisk::run::{self, CHECKPOINT_FILE, PROFILES_FILE};
use rheodisk::trajectory::{TrajectoryFormat, TrajectorySpec};
use std::path::{Path, PathBuf};

fn config(seed: u64) -> RunConfig {
    RunConfig {
        system: SystemSpec {
            n: 100,
            ..SystemSpec::default()
        },
        shear_rate: 1e-2,
        seed,
        run: RunSpec {
            strain: 0.6,
            transient: 0.1,
            blocks: 4,
            checkpoint_every: 0.2,
            profile_slabs: Some(4),
            profile_every: Some(0.05),
            trajectory: Some(TrajectorySpec {
                every: 0.1,
                format: TrajectoryFormat::Gsd,
                contacts: false,
            }),
            ..RunSpec::default()
        },
        ..RunConfig::default()
    }
}

struct Dir(PathBuf);

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn dir(name: &str) -> Dir {
    let p = std::env::temp_dir().join(format!("rheodisk-issue31-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    Dir(p)
}

/// A run of `config(seed)` in `name` stopped after its first checkpoint
/// batch (what a kill leaves, but with the checkpoint at the stop).
fn stopped(name: &str, seed: u64) -> Dir {
    let d = dir(name);
    let mut batches = 0;
    let e = run::start_until(&config(seed), &d.0, &mut |_| {}, &mut || {
        batches += 1;
        batches > 1
    })
    .unwrap_err();
    assert!(matches!(e, rheodisk::Error::Interrupted { .. }), "{e}");
    d
}

fn resume_error(d: &Path) -> String {
    match run::resume(d, &mut |_| {}) {
        Ok(_) => panic!("{}: resumed", d.display()),
        Err(e) => e.to_string(),
    }
}

fn edit(path: &Path, f: impl FnOnce(String) -> String) {
    let text = std::fs::read_to_string(path).unwrap();
    let edited = f(text.clone());
    assert_ne!(edited, text, "{}: the edit changed nothing", path.display());
    std::fs::write(path, edited).unwrap();
}

#[test]
fn an_untouched_stopped_run_resumes() {
    let d = stopped("untouched", 1);
    run::resume(&d.0, &mut |_| {}).unwrap();
}

#[test]
fn a_profiles_file_cut_short_is_refused_naming_it() {
    let d = stopped("cut", 1);
    let path = d.0.join(PROFILES_FILE);
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let e = resume_error(&d.0);
    assert!(e.contains(PROFILES_FILE) && e.contains("bytes"), "{e}");
    // Nothing was padded.
    assert!(!std::fs::read(&path).unwrap().contains(&0));
}

#[test]
fn a_profiles_file_of_another_run_is_refused() {
    let (d, other) = (stopped("profiles-a", 1), stopped("profiles-b", 2));
    std::fs::copy(other.0.join(PROFILES_FILE), d.0.join(PROFILES_FILE)).unwrap();
    let e = resume_error(&d.0);
    assert!(
        e.contains(PROFILES_FILE) && e.contains("not the file the checkpoint continues"),
        "{e}"
    );
}

#[test]
fn edited_counts_samples_and_removed_checksums_in_the_checkpoint_are_refused() {
    type Edit = fn(String) -> String;
    let cases: [(&str, Edit); 4] = [
        ("bytes", |t| {
            t.replacen("\"profiles_bytes\":", "\"profiles_bytes\":1", 1)
        }),
        ("frames", |t| {
            t.replacen("\"trajectory_frames\":", "\"trajectory_frames\":1", 1)
        }),
        ("sample", |t| {
            // A digit put before the first sample's time.
            let at = t.find("\"samples\":[").unwrap();
            let time = at + t[at..].find("\"time\":").unwrap() + "\"time\":".len();
            format!("{}1{}", &t[..time], &t[time..])
        }),
        ("state-checksum", |t| {
            let at = t.find("\"state_checksum\":").unwrap();
            let end = at + t[at..].find(',').unwrap() + 1;
            format!("{}{}", &t[..at], &t[end..])
        }),
    ];
    for (name, f) in cases {
        let d = stopped(name, 1);
        edit(&d.0.join(CHECKPOINT_FILE), f);
        let e = resume_error(&d.0);
        assert!(
            e.contains(CHECKPOINT_FILE) && e.contains("checksum"),
            "{name}: {e}"
        );
    }
    // A checkpoint with no checksum at all.
    let d = stopped("no-checksum", 1);
    let path = d.0.join(CHECKPOINT_FILE);
    let mut cp: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let o = cp.as_object_mut().unwrap();
    o.remove("checksum");
    o.remove("state_checksum");
    std::fs::write(&path, serde_json::to_string(&cp).unwrap()).unwrap();
    let e = resume_error(&d.0);
    assert!(e.contains("no checksum"), "{e}");
}

#[test]
fn another_runs_trajectory_is_refused_naming_it() {
    let (d, other) = (stopped("trajectory-a", 1), stopped("trajectory-b", 2));
    let name = TrajectoryFormat::Gsd.file_name();
    let theirs = std::fs::read(other.0.join(name)).unwrap();
    std::fs::write(d.0.join(name), &theirs).unwrap();
    let e = resume_error(&d.0);
    assert!(e.contains(name) && e.contains("frames"), "{e}");
    // The file was left as it was found.
    assert_eq!(std::fs::read(d.0.join(name)).unwrap(), theirs);
}
