//! The integration tests of rheodisk-campaign in one binary: each file of tests/ is a
//! module, so the suite links once. Run one file's tests with
//! `cargo test -p rheodisk-campaign --test main -- FILE::`.

mod makespan;
mod malformed;
mod presets;
mod protocols;
mod timestep_tiers;
mod tiny_campaign;
