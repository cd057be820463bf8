//! Run folders written before the drive had its own place in the state
//! (the box carried it: a Lees-Edwards box its law and strain travel, the
//! walls their drive, velocity, displacement and force) resume after it,
//! bit for bit.
//!
//! `tests/data/old-layout/` holds two tiny protocols run by the program of
//! that time (commit f01bf5c), their run files beside them:
//! - `le-protocol`: Lees-Edwards at a rate, an oscillation, a held stress;
//!   stopped inside the oscillation (`at-300`) and inside the stress stage
//!   (`at-600`);
//! - `walls`: rough walls at a rate, then the top wall pulled by a force;
//!   stopped inside the force stage (`at-200`);
//!
//! each with the final state and the time series of the same run that never
//! stopped (`final-state.json`, `timeseries.csv`). Resumed now, each ends in
//! that state (read in the layout of now) and time series, and in the state
//! of a run started now.

use crate::common;

use common::TempDir;
use rheodisk::RunConfig;
use rheodisk::run::{self, CHECKPOINT_FILE, Checkpoint, TIMESERIES_FILE, migrate_state};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/old-layout")
        .join(name)
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
    }
}

fn state_of(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join(CHECKPOINT_FILE)).unwrap();
    let cp: Checkpoint = serde_json::from_str(&text).unwrap();
    cp.state
}

fn resumes_bit_for_bit(name: &str, stops: &[u64]) {
    let src = data(name);
    let config =
        RunConfig::from_ron(&std::fs::read_to_string(src.join("run.ron")).unwrap()).unwrap();
    let old_final = std::fs::read_to_string(src.join("final-state.json")).unwrap();
    let old_final: serde_json::Value = serde_json::from_str(&old_final).unwrap();
    let old_series = std::fs::read_to_string(src.join(TIMESERIES_FILE)).unwrap();
    // The old layout is not the layout of now: there is something to migrate.
    let migrated = migrate_state(old_final.clone());
    assert_ne!(migrated, old_final, "{name}: nothing migrated");
    assert!(migrated.get("drive").is_some(), "{name}");
    let fresh = TempDir::new("old-checkpoints", &format!("{name}-fresh"));
    run::start(&config, &fresh.0, &mut |_| {}).unwrap();
    assert!(
        state_of(&fresh.0) == migrated,
        "{name}: a run started now ends elsewhere than the old run"
    );
    for &at in stops {
        let dir = TempDir::new("old-checkpoints", &format!("{name}-{at}"));
        copy_dir(&src.join(format!("at-{at}")), &dir.0);
        let stored = state_of(&dir.0);
        assert_eq!(stored["step"], at, "{name}: the folder stopped elsewhere");
        assert!(
            stored.get("drive").is_none(),
            "{name}: the stored state is not in the old layout"
        );
        run::resume(&dir.0, &mut |_| {}).unwrap();
        assert!(
            state_of(&dir.0) == migrated,
            "{name}, resumed at step {at}: other final state"
        );
        let series = std::fs::read_to_string(dir.0.join(TIMESERIES_FILE)).unwrap();
        assert!(
            series == old_series,
            "{name}, resumed at step {at}: other time series"
        );
    }
}

#[test]
fn a_lees_edwards_protocol_checkpointed_in_the_old_layout_resumes_bit_for_bit() {
    resumes_bit_for_bit("le-protocol", &[300, 600]);
}

#[test]
fn a_walls_protocol_checkpointed_in_the_old_layout_resumes_bit_for_bit() {
    resumes_bit_for_bit("walls", &[200]);
}

/// A state in the layout of now, or a steady shear's (the same in both), is
/// left as it is; migrating twice is migrating once.
#[test]
fn migrating_is_idempotent() {
    for name in ["le-protocol", "walls"] {
        let text = std::fs::read_to_string(data(name).join("final-state.json")).unwrap();
        let once = migrate_state(serde_json::from_str(&text).unwrap());
        assert_eq!(migrate_state(once.clone()), once, "{name}");
    }
    let steady = serde_json::json!({
        "particles": {}, "force": [],
        "boundary": {"lx": 1.0, "ly": 1.0, "shear_rate": 0.1, "strain": 0.0, "offset": 0.0},
        "step": 0, "time": 0.0
    });
    assert_eq!(migrate_state(steady.clone()), steady);
}
