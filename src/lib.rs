//! rheodisk: shear bidisperse 2D soft disks with short-range attraction and
//! measure their rheology.
//!
//! This facade re-exports the physics crates and adds what composes them:
//! the random [`Packing`], the [`Simulation`] builder, the RON run file
//! ([`RunConfig`]) and the run folder with its checkpoints ([`run`]).
//!
//! ```no_run
//! use rheodisk::{Packing, Simulation, HarmonicAttractive, OverlapDamping};
//! let mut sim = Simulation::builder()
//!     .packing(Packing::bidisperse(1000, 1.4).phi(0.82).seed(7))
//!     .potential(HarmonicAttractive::new(2e-4).unwrap())
//!     .damping(OverlapDamping { b: 2.0 })
//!     .shear_rate(1e-3)
//!     .dt(0.1)
//!     .build()
//!     .unwrap();
//! sim.run_for_strain(1.0).unwrap();
//! ```

#![warn(missing_docs)]

mod assemble;
mod checkpoint;
pub mod config;
mod error;
mod packing;
pub mod protocol;
mod records;
pub mod run;
mod simulation;
mod summary;
pub mod thermostat;
pub mod trajectory;
pub mod walls;

pub use config::RunConfig;
pub use error::Error;
pub use packing::Packing;
pub use simulation::{
    AutoBoundary, BoundaryChoice, DEFAULT_DT, Dynamics, GivenBoundary, Simulation,
    SimulationBuilder,
};

pub use rheodisk_boundary::{
    self as boundary, Boundary, DriveState, LeesEdwards, Motion, Periodic, Vec2, WallDrive, Walls,
};
pub use rheodisk_integrate::{
    self as integrate, FullRangeDamping, NoDamping, OverlapDamping, PairDamping, PairSums,
    Particles, Scheme, State, StepInfo, fire::FireParams,
};
pub use rheodisk_neighbour::{self as neighbour, NeighbourList};
pub use rheodisk_observe::{
    self as observe, Estimate, Observer, ObserverError, Sample, Snapshot, Thermo, Trigger,
};
pub use rheodisk_potential::{self as potential, HarmonicAttractive, Hertzian, PairPotential};
pub use rheodisk_traj as traj;

/// Version of the program, written into every resolved configuration.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
