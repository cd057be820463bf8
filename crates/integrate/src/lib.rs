//! Particle state, the pair force loop, pair damping and time stepping under shear.
//!
//! Velocities are **peculiar** velocities `c_i = v_i - gammadot y_i x_hat`
//! (see `rheodisk-boundary`). The equations of motion are Newton's, written
//! in those variables: `dr/dt = c + gammadot y x_hat`,
//! `dc/dt = F/m - gammadot c_y x_hat`. A pair's lab-frame relative velocity is
//! `c_i - c_j + gammadot dy_ij x_hat` with `dy_ij` from the minimum image.
//!
//! The force loop ([`forces::pair_forces`]) is generic over the potential, the
//! damping and the boundary, so each combination compiles to its own
//! inlined kernel.

#![warn(missing_docs)]

pub mod damping;
mod error;
pub mod fire;
pub mod forces;
mod integrator;
mod kernel;
pub mod ledger;
mod particles;
mod stripes;
mod team;
pub mod thermostat;

pub use damping::{FullRangeDamping, NoDamping, OverlapDamping, PairDamping};
pub use error::IntegrateError;
pub use forces::{PairForce, PairSums, PairVisitor};
pub use integrator::{
    DEFAULT_SOLVE_TOLERANCE, Integrator, MAX_SOLVE_TOLERANCE, Scheme, State, StepInfo,
};
pub use ledger::EnergyLedger;
pub use particles::{BOTTOM_WALL, MOBILE, Particles, TOP_WALL};
pub use thermostat::{Dpd, Langevin, Temperatures, Thermostat};

pub use rheodisk_boundary::Vec2;
