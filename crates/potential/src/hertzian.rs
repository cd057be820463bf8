//! Hertzian repulsion between disks.

use crate::{PairEval, PairPotential, PotentialError, PotentialSpec};

/// Hertzian contact repulsion, `V = (2/5) eps (1 - x)^(5/2)` for `x = r / d_ij < 1`.
///
/// Force along `r_hat` (positive = repulsive): `(eps / d_ij)(1 - x)^(3/2)`.
/// Purely repulsive, range `d_ij`. The usual soft-sphere alternative to
/// harmonic disks (e.g. Durian's bubble model, granular Hertz contacts).
///
/// ```
/// use rheodisk_potential::{Hertzian, PairPotential};
/// let p = Hertzian::new(1.0).unwrap();
/// let e = p.eval(0.96, 1.0); // overlap 0.04: V = 0.4 * 0.04^2.5 = 1.28e-4
/// assert!((e.energy - 1.28e-4).abs() < 1e-15);
/// // d^2V/dr^2 = 1.5 eps / d^2 sqrt(0.04) = 0.3.
/// assert!((p.curvature(0.96, 1.0) - 0.3).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hertzian {
    eps: f64,
}

impl Hertzian {
    /// Hertzian repulsion with energy scale `eps > 0`.
    pub fn new(eps: f64) -> Result<Self, PotentialError> {
        if !(eps.is_finite() && eps > 0.0) {
            return Err(PotentialError::NonPositiveEnergy { eps });
        }
        Ok(Self { eps })
    }
}

impl PairPotential for Hertzian {
    #[inline(always)]
    fn range(&self, d_ij: f64) -> f64 {
        d_ij
    }

    #[inline(always)]
    fn eval(&self, r: f64, d_ij: f64) -> PairEval {
        let delta = (1.0 - r / d_ij).max(0.0);
        let root = delta.sqrt();
        PairEval {
            energy: 0.4 * self.eps * delta * delta * root,
            force: self.eps / d_ij * delta * root,
        }
    }

    fn stiffness(&self, d_ij: f64) -> f64 {
        // dF/dr = (3/2) eps / d_ij^2 sqrt(delta); bounded by typical overlaps
        // delta <= 0.1 in dense flow.
        1.5 * self.eps / (d_ij * d_ij) * 0.1_f64.sqrt()
    }

    /// `(3/2) eps / d_ij^2 (1 - x)^(1/2)` in contact, zero beyond.
    #[inline(always)]
    fn curvature(&self, r: f64, d_ij: f64) -> f64 {
        let delta = (1.0 - r / d_ij).max(0.0);
        1.5 * self.eps / (d_ij * d_ij) * delta.sqrt()
    }
}

impl From<Hertzian> for PotentialSpec {
    fn from(p: Hertzian) -> Self {
        PotentialSpec::Hertzian { eps: p.eps }
    }
}
