//! The integration tests of rheo-models in one binary: each file of tests/ is a
//! module, so the suite links once. Run one file's tests with
//! `cargo test -p rheo-models --test main -- FILE::`.

mod common;

mod bad_input;
mod connectivity;
mod flow_fit;
mod fluidity_ode;
mod lambert_w;
mod nist_strd;
mod plateaus;
mod recovery;
mod scaling_and_flow;
