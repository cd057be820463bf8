//! The root package's integration tests in one binary: each file of tests/ is a
//! module (and tests/regressions/ one per bug), so the suite links once.
//! Run one file's tests with `cargo test -p rheodisk --test main -- bagnold::`.

mod common;

mod active_pairs;
mod bagnold;
mod blow_up;
mod checkpoint_integrity;
mod config_files;
mod determinism;
mod energy_balance;
mod energy_ledger;
mod forces;
mod lammps_golden;
mod neighbour_list;
mod old_checkpoints;
mod pipeline;
mod potential_harness;
mod protocols;
mod regressions;
mod stress_virial;
mod thermostat;
mod threads;
mod timestep_balance;
mod trajectory;
mod user_boundary;
mod walls;
