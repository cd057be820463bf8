//! The integration tests of rheodisk-render in one binary: each file of tests/ is a
//! module, so the suite links once. Run one file's tests with
//! `cargo test -p rheodisk-render --test main -- FILE::`.

mod movie;
mod render;
