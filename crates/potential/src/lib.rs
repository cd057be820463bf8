//! Pair potentials for soft disks.
//!
//! A potential is a small `Copy` value implementing [`PairPotential`]; the force
//! loop is generic over it, so every potential compiles into its own inlined
//! kernel. Conventions used throughout:
//!
//! - `r` is the centre-centre distance, `d_ij = (d_i + d_j) / 2` the contact
//!   distance, `x = r / d_ij`.
//! - [`PairEval::force`] is the force along `r_hat = r_ij / r` on particle `i`,
//!   **positive = repulsive**; it equals `-dV/dr`.
//! - Energies are in units of `eps`, lengths of the small diameter `d_s`.
//!
//! [`harness`] checks any potential (a user's included) for force/energy
//! consistency, continuity at kinks and a clean cutoff.

#![warn(missing_docs)]

mod harmonic;
pub mod harness;
mod hertzian;

pub use harmonic::HarmonicAttractive;
pub use hertzian::Hertzian;

use serde::{Deserialize, Serialize};

/// Energy and radial force of one pair at one distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairEval {
    /// Pair energy `V(r)`, units of `eps`.
    pub energy: f64,
    /// Force along `r_hat` on `i`, `-dV/dr`; positive = repulsive. Units `eps / d_s`.
    pub force: f64,
}

/// A central, short-ranged pair potential between disks of contact distance `d_ij`.
///
/// Implementations must be cheap to copy and free of interior state: the
/// force loop copies them into each thread and inlines [`PairPotential::eval`].
pub trait PairPotential: Copy + Send + Sync + std::fmt::Debug {
    /// Interaction range for a pair of contact distance `d_ij`: energy and
    /// force are zero for `r >= range(d_ij)`.
    fn range(&self, d_ij: f64) -> f64;

    /// Energy and force at distance `r > 0`. Must return zeros for `r >= range(d_ij)`.
    fn eval(&self, r: f64, d_ij: f64) -> PairEval;

    /// [`PairPotential::eval`] given also `inv_d_ij = 1 / d_ij`, which the
    /// pair kernel gets from the same division as `1 / r`. Override it when
    /// the inverse saves a division; it must agree with `eval` to rounding.
    #[inline(always)]
    fn eval_with_inverse(&self, r: f64, d_ij: f64, inv_d_ij: f64) -> PairEval {
        let _ = inv_d_ij;
        self.eval(r, d_ij)
    }

    /// Distances (for contact distance `d_ij`) where the force is not smooth.
    /// The harness checks continuity there and keeps finite differences away.
    fn kinks(&self, d_ij: f64) -> Vec<f64> {
        vec![self.range(d_ij)]
    }

    /// Largest stiffness `|d force / d r|` for contact distance `d_ij`, used to
    /// check the timestep against the contact period. Units `eps / d_s^2`.
    fn stiffness(&self, d_ij: f64) -> f64;

    /// Second derivative `d^2 V / dr^2 = -d force / dr` at distance `r > 0`
    /// (units `eps / d_s^2`), what the Hessian of a packing is built from.
    /// Zero at and beyond `range(d_ij)`. At a kink, where the force has a
    /// corner, either one-sided value is acceptable.
    ///
    /// The default is a central difference of the force with the step
    /// `h = CURVATURE_STEP * r` ([`CURVATURE_STEP`]): exact for a force linear
    /// in `r`, within `h^2 |d^3 F / dr^3| / 6` otherwise, and the mean of the
    /// two sides within a step of a kink. Override it with the exact
    /// expression when there is one; [`harness::check_potential`] checks
    /// either against the force.
    fn curvature(&self, r: f64, d_ij: f64) -> f64 {
        if r >= self.range(d_ij) {
            return 0.0;
        }
        let h = CURVATURE_STEP * r;
        -(self.eval(r + h, d_ij).force - self.eval(r - h, d_ij).force) / (2.0 * h)
    }
}

/// Relative step of the default [`PairPotential::curvature`].
pub const CURVATURE_STEP: f64 = 1e-5;

/// The potentials shipped with rheodisk, as written in a run file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum PotentialSpec {
    /// Eq. 1 of Irani, Chaudhuri & Heussinger (2014): harmonic repulsion with a
    /// short-ranged attractive shell of width `2 u d_ij`.
    HarmonicAttractive {
        /// Attraction parameter `u >= 0` (dimensionless).
        u: f64,
        /// Energy scale `eps > 0`.
        #[serde(default = "one")]
        eps: f64,
    },
    /// Hertzian repulsion `V = (2/5) eps (1 - x)^(5/2)`.
    Hertzian {
        /// Energy scale `eps > 0`.
        #[serde(default = "one")]
        eps: f64,
    },
}

fn one() -> f64 {
    1.0
}

impl Default for PotentialSpec {
    fn default() -> Self {
        PotentialSpec::HarmonicAttractive { u: 2e-4, eps: 1.0 }
    }
}

/// A potential parameter outside its allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PotentialError {
    /// `u` must be finite and `>= 0`.
    #[error("potential.u = {u}: the attraction parameter must be finite and >= 0")]
    NegativeAttraction {
        /// The value given.
        u: f64,
    },
    /// `eps` must be finite and `> 0`.
    #[error("potential.eps = {eps}: the energy scale must be finite and > 0")]
    NonPositiveEnergy {
        /// The value given.
        eps: f64,
    },
}
