//! The integration tests of rheodisk-figures in one binary: each file of tests/ is a
//! module, so the suite links once. Run one file's tests with
//! `cargo test -p rheodisk-figures --test main -- FILE::`.

mod common;

mod coverage;
mod figures;
mod publication;
mod rheometer;
mod run_figures;
