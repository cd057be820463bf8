//! Replays the fuzz corpus: every file of `fuzz/corpus/<target>/` (the seeds
//! and what the fuzzers kept) and of `fuzz/crashes/<target>/` (each input
//! that once crashed a parser) goes through the target's harness function,
//! the same one the fuzz target calls (`fuzz/src/harness.rs`), which must
//! return without a panic. `fuzz/README.md` says how to fuzz.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

// The harness reads the fit inputs with the program's own functions, as
// `crate::fit` (declared in main.rs).
#[path = "../../../fuzz/src/harness.rs"]
mod harness;

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz")
}

/// The files of `fuzz/<kind>/<target>`, sorted (none when it is missing).
fn inputs(kind: &str, target: &str) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(fuzz_dir().join(kind).join(target)) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

fn replay(target: &str, harness: fn(&[u8])) {
    let corpus = inputs("corpus", target);
    assert!(
        !corpus.is_empty(),
        "fuzz/corpus/{target} has no seeds: the replay would test nothing"
    );
    let mut failed = Vec::new();
    for path in corpus.iter().chain(&inputs("crashes", target)) {
        let bytes = std::fs::read(path).unwrap();
        if catch_unwind(AssertUnwindSafe(|| harness(&bytes))).is_err() {
            failed.push(path.display().to_string());
        }
    }
    assert!(
        failed.is_empty(),
        "{target}: the harness panicked on {} input(s) (message above):\n{}",
        failed.len(),
        failed.join("\n")
    );
}

macro_rules! replay_tests {
    ($($target:ident),* $(,)?) => {
        $(
            #[test]
            fn $target() {
                replay(stringify!($target), harness::$target);
            }
        )*
    };
}

replay_tests!(
    run_file,
    campaign,
    checkpoint,
    fit_csv,
    fit_json,
    table,
    gsd,
    xyz,
    lammps_data,
);
