//! One function per parser of rheodisk: each takes arbitrary bytes, runs
//! them through the parser and the checks that follow it in the program,
//! and must return without panicking whatever the bytes are. The fuzz
//! targets (`fuzz/fuzz_targets/*.rs`) call these, and so does the corpus
//! replay in the tests (`apps/rheodisk/tests/fuzz_corpus.rs`), which
//! includes this file with `#[path]` next to the program's `fit.rs` as
//! `crate::fit`.

use rheodisk::RunConfig;
use rheodisk::run::{Checkpoint, state_checksum};
use rheodisk::traj::{GsdReader, parse_lammps_data, parse_xyz};
use rheodisk_campaign::{Campaign, Plan, table};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

/// Largest disk count for which a checkpoint's state is turned into a
/// simulation (bigger ones are parsed and checked only, to keep each input
/// fast).
const MAX_BUILT_DISKS: u64 = 2000;

/// Frames of a trajectory that are read back (the rest only indexed).
const MAX_FRAMES: usize = 64;

/// The bytes as text, as the program reads its text files (invalid UTF-8
/// is an error there, before any parser sees it).
fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// A file holding the input for the readers that take a path; removed on
/// drop.
struct Scratch(PathBuf);

impl Scratch {
    fn new(ext: &str, data: &[u8]) -> Scratch {
        static COUNT: AtomicU64 = AtomicU64::new(0);
        let n = COUNT.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("rheodisk-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("the temporary folder is writable");
        let path = dir.join(format!("input{n}.{ext}"));
        std::fs::write(&path, data).expect("the temporary folder is writable");
        Scratch(path)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// The run file: parse, validate, estimate, and the text written to a run
/// folder's `config.ron` must read back as the same configuration.
pub fn run_file(data: &[u8]) {
    let Some(text) = text(data) else { return };
    let Ok(config) = RunConfig::from_ron(text) else {
        return;
    };
    if config.validate().is_err() {
        return;
    }
    let _ = config.estimate();
    let _ = config.total_steps();
    let _ = config.steps_per_sample();
    let again = RunConfig::from_ron(&config.to_ron())
        .expect("a validated configuration reads back from its own RON");
    assert_eq!(
        again.to_ron(),
        config.to_ron(),
        "the RON of a configuration reads back unchanged"
    );
}

/// The campaign file: parse, validate, and plan its state points (which
/// checks the run file of each).
pub fn campaign(data: &[u8]) {
    let Some(text) = text(data) else { return };
    let Ok(campaign) = Campaign::from_ron(text) else {
        return;
    };
    if campaign.validate().is_err() {
        return;
    }
    if let Ok(plan) = Plan::new(&campaign) {
        for p in plan.points() {
            let _ = p.point.id();
            let _ = p.point.statepoint_json();
        }
    }
    let _ = Campaign::from_ron(&campaign.to_ron())
        .expect("a validated campaign reads back from its own RON");
}

/// The checkpoint: the JSON, the checks of `resume` (the state against its
/// checksum, the configuration), and the simulation built from the state.
pub fn checkpoint(data: &[u8]) {
    let Ok(cp) = serde_json::from_slice::<Checkpoint>(data) else {
        return;
    };
    if let Some(sum) = &cp.state_checksum {
        let _ = *sum == state_checksum(&cp.state);
    }
    if cp.config.validate().is_err() {
        return;
    }
    let _ = RunConfig::from_ron(&cp.config.to_ron())
        .expect("a validated configuration reads back from its own RON");
    if cp.config.system.n <= MAX_BUILT_DISKS as usize {
        let _ = cp.config.simulation(Some(cp.state));
    }
}

/// A CSV flow curve or campaign table given to `rheodisk fit`.
pub fn fit_csv(data: &[u8]) {
    let file = Scratch::new("csv", data);
    let _ = crate::fit::read_csv(&file.0);
}

/// A `summary.json` given to `rheodisk fit`.
pub fn fit_json(data: &[u8]) {
    let file = Scratch::new("json", data);
    let _ = crate::fit::read_summary(&file.0);
}

/// The campaign table as `rheodisk figures` (`rheodisk_figures::read_table`)
/// and `rheodisk sweep --collect` read it; the rows must write back as the
/// same table.
pub fn table(data: &[u8]) {
    let Some(text) = text(data) else { return };
    let Ok(rows) = table::from_csv(text) else {
        return;
    };
    let again = table::from_csv(&table::to_csv(&rows)).expect("a table reads back from its CSV");
    assert_eq!(again.len(), rows.len(), "a table keeps its rows");
}

/// A GSD trajectory: open it and read its frames.
pub fn gsd(data: &[u8]) {
    let file = Scratch::new("gsd", data);
    let Ok(reader) = GsdReader::open(&file.0) else {
        return;
    };
    let _ = reader.application();
    let _ = reader.schema();
    for i in 0..reader.len().min(MAX_FRAMES) {
        let _ = reader.chunk_names(i);
        if let Ok(frame) = reader.read_frame(i) {
            let _ = frame.check();
        }
    }
    let _ = reader.frame_index(-1);
    let _ = reader.last_frame();
}

/// An extended-XYZ trajectory.
pub fn xyz(data: &[u8]) {
    let Some(text) = text(data) else { return };
    if let Ok(frames) = parse_xyz(text) {
        for f in frames.iter().take(MAX_FRAMES) {
            let _ = f.check();
        }
    }
}

/// A LAMMPS data file.
pub fn lammps_data(data: &[u8]) {
    let Some(text) = text(data) else { return };
    if let Ok(d) = parse_lammps_data(text) {
        let _ = d.frame.check();
    }
}
