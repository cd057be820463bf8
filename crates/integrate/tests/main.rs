//! The integration tests of rheodisk-integrate in one binary: each file of tests/ is a
//! module, so the suite links once. Run one file's tests with
//! `cargo test -p rheodisk-integrate --test main -- FILE::`.

mod thermostat;
