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

/// Something done with a potential's kernel, whichever potential a
/// [`PotentialSpec`] names: [`PotentialSpec::dispatch`] builds the kernel
/// (the one place a spec becomes its kernel) and hands it over, so the code
/// that runs with it is monomorphised for each potential.
pub trait WithKernel {
    /// What the work gives.
    type Output;
    /// The work, with the kernel.
    fn with<P: PairPotential + 'static>(self, kernel: P) -> Self::Output;
}

impl PotentialSpec {
    /// Builds the kernel this spec names, with its parameters checked, and
    /// hands it to `work`.
    pub fn dispatch<W: WithKernel>(&self, work: W) -> Result<W::Output, PotentialError> {
        Ok(match *self {
            PotentialSpec::HarmonicAttractive { u, eps } => {
                work.with(HarmonicAttractive::with_eps(u, eps)?)
            }
            PotentialSpec::Hertzian { eps } => work.with(Hertzian::new(eps)?),
        })
    }

    /// The kernel's range for a pair of unit contact distance (the small
    /// disks' `d_s`), in units of `d_ij`: `1 + 2u` for Eq. 1, 1 for
    /// repulsion only.
    pub fn range_factor(&self) -> Result<f64, PotentialError> {
        struct Range;
        impl WithKernel for Range {
            type Output = f64;
            fn with<P: PairPotential + 'static>(self, kernel: P) -> f64 {
                kernel.range(1.0)
            }
        }
        self.dispatch(Range)
    }

    /// The kernel's stiffness ([`PairPotential::stiffness`]) for a pair of
    /// unit contact distance: what the timestep is checked against.
    pub fn contact_stiffness(&self) -> Result<f64, PotentialError> {
        struct Stiffness;
        impl WithKernel for Stiffness {
            type Output = f64;
            fn with<P: PairPotential + 'static>(self, kernel: P) -> f64 {
                kernel.stiffness(1.0)
            }
        }
        self.dispatch(Stiffness)
    }

    /// The attraction parameter `u` of Eq. 1 (0 for a purely repulsive
    /// potential).
    pub fn attraction(&self) -> f64 {
        match *self {
            PotentialSpec::HarmonicAttractive { u, .. } => u,
            PotentialSpec::Hertzian { .. } => 0.0,
        }
    }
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
