//! The quasi-static limit of a sheared packing: energy minimisation at fixed
//! strain, athermal quasi-static shear (AQS) and the Hessian.
//!
//! - [`Landscape`]: energy, forces and virial of a packing under any
//!   boundary (Lees-Edwards at a fixed strain for AQS), on the integrator's
//!   neighbour list and pair loop, so stresses follow the conventions of
//!   `rheodisk_observe` (`sigma = -W_xy / A`, `p = (W_xx + W_yy) / 2A`, `z`
//!   from the pairs within range).
//! - [`minimise`]: FIRE and conjugate gradients to a largest force `|F_i|`
//!   near machine precision.
//! - [`aqs`]: affine steps `x += dgamma y` with the Lees-Edwards offset
//!   advanced, each followed by minimisation; the stress-strain curve,
//!   plastic events and the steady-state AQS yield stress with its
//!   block-average error.
//! - [`hessian`]: the sparse `2N x 2N` Hessian from the pair first and
//!   second derivatives of any `PairPotential`, rattlers removed, the mixed
//!   strain derivatives `Xi`, the linear shear and bulk moduli with their
//!   non-affine corrections (sparse Cholesky, `faer`), and the modes and
//!   density of states (dense, up to [`hessian::DENSE_LIMIT`] degrees of
//!   freedom).
//!
//! ```
//! use rheodisk_boundary::{LeesEdwards, Vec2};
//! use rheodisk_integrate::Particles;
//! use rheodisk_potential::HarmonicAttractive;
//! use rheodisk_quasistatic::{Hessian, Landscape, MinimiseParams, minimise::minimise};
//! // Two overlapping disks in a periodic box relax to contact: x = 1.
//! let mut p = Particles::at_rest(vec![Vec2::new(4.0, 5.0), Vec2::new(4.8, 5.0)], vec![1.0, 1.0]);
//! let b = LeesEdwards::at_strain(10.0, 10.0, 0.0, 0.0).unwrap();
//! let pot = HarmonicAttractive::new(0.0).unwrap();
//! let mut land = Landscape::new(pot, 1.0).unwrap();
//! let info = minimise(&mut land, &mut p, &b, &MinimiseParams::default()).unwrap();
//! assert!(info.eval.max_force < 1e-12);
//! assert!(((p.pos[1] - p.pos[0]).norm() - 1.0).abs() < 1e-12);
//! // Not minimised: the Hessian is refused, with the force.
//! p.pos[1].x -= 0.1;
//! assert!(Hessian::at_minimum(&p, &b, &pot, 1e-10).is_err());
//! ```

#![warn(missing_docs)]

pub mod aqs;
mod error;
pub mod hessian;
pub mod lanczos;
mod landscape;
pub mod minimise;

pub use aqs::{AqsOutcome, AqsParams, AqsPoint, PlasticEvent};
pub use error::QuasistaticError;
pub use hessian::{Hessian, Modes, Moduli, Network};
pub use lanczos::LowModes;
pub use landscape::{ForceEval, Landscape};
pub use minimise::{Method, MinimiseInfo, MinimiseParams};
