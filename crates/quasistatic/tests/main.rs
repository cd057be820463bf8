//! The integration tests of rheodisk-quasistatic in one binary: each file of tests/ is a
//! module, so the suite links once. Run one file's tests with
//! `cargo test -p rheodisk-quasistatic --test main -- FILE::`.

mod quasistatic;
