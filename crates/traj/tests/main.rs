//! The integration tests of rheodisk-traj in one binary: each file of tests/ is a
//! module, so the suite links once. Run one file's tests with
//! `cargo test -p rheodisk-traj --test main -- FILE::`.

mod common;

mod gsd_python;
mod gsd_roundtrip;
mod lammps;
mod xyz;
