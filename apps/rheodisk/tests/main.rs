//! The integration tests of rheodisk-cli in one binary: each file of tests/ is a
//! module, so the suite links once. Run one file's tests with
//! `cargo test -p rheodisk-cli --test main -- FILE::`.

// The program's fit module, as `crate::fit` for the fuzz harness that
// fuzz_corpus replays (fuzz/src/harness.rs).
#[allow(dead_code)]
#[path = "../src/fit.rs"]
mod fit;

mod bench_cli;
mod campaign_cli;
mod errors_cli;
mod fit_cli;
mod fuzz_corpus;
mod moduli_cli;
mod readme_commands;
mod rheometer_cli;
