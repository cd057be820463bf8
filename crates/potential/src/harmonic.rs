//! The harmonic-attractive potential, Eq. 1 of the reference study.

use crate::{PairEval, PairPotential, PotentialError, PotentialSpec};

/// Eq. 1 of Irani, Chaudhuri & Heussinger, PRL 112, 188303 (2014).
///
/// With `x = r / d_ij`:
///
/// ```text
/// V =  eps [ (1 - x)^2 - 2 u^2 ]   for x < 1 + u
/// V = -eps [ 1 + 2u - x ]^2         for 1 + u <= x < 1 + 2u
/// V =  0                            beyond
/// ```
///
/// Force along `r_hat` (positive = repulsive): `(2 eps / d_ij)(1 - x)` inside
/// `1 + u`, `-(2 eps / d_ij)(1 + 2u - x)` in the outer shell. `u = 0` is plain
/// harmonic repulsion. `u` is dimensionless, `eps` an energy.
///
/// ```
/// use rheodisk_potential::{HarmonicAttractive, PairPotential};
/// let p = HarmonicAttractive::new(0.01).unwrap();
/// // Bottom of the well, contact x = 1: V = -2 eps u^2, force zero.
/// let e = p.eval(1.0, 1.0);
/// assert!((e.energy + 2e-4).abs() < 1e-15);
/// assert!(e.force.abs() < 1e-15);
/// // Strongest attraction at x = 1 + u: V = -eps u^2, force -2 eps u / d.
/// let e = p.eval(1.01, 1.0);
/// assert!((e.energy + 1e-4).abs() < 1e-12);
/// assert!((e.force + 0.02).abs() < 1e-12);
/// // d^2V/dr^2: +2 eps / d^2 in the repulsive part, -2 eps / d^2 in the shell.
/// assert_eq!(p.curvature(0.99, 1.0), 2.0);
/// assert_eq!(p.curvature(1.015, 1.0), -2.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HarmonicAttractive {
    u: f64,
    eps: f64,
}

impl HarmonicAttractive {
    /// The potential with attraction `u` and `eps = 1`.
    pub fn new(u: f64) -> Result<Self, PotentialError> {
        Self::with_eps(u, 1.0)
    }

    /// The potential with attraction `u` and energy scale `eps`.
    pub fn with_eps(u: f64, eps: f64) -> Result<Self, PotentialError> {
        if !(u.is_finite() && u >= 0.0) {
            return Err(PotentialError::NegativeAttraction { u });
        }
        if !(eps.is_finite() && eps > 0.0) {
            return Err(PotentialError::NonPositiveEnergy { eps });
        }
        Ok(Self { u, eps })
    }

    /// The attraction parameter `u`.
    pub fn u(&self) -> f64 {
        self.u
    }

    /// The energy scale `eps`.
    pub fn eps(&self) -> f64 {
        self.eps
    }
}

impl PairPotential for HarmonicAttractive {
    #[inline(always)]
    fn range(&self, d_ij: f64) -> f64 {
        (1.0 + 2.0 * self.u) * d_ij
    }

    #[inline(always)]
    fn eval(&self, r: f64, d_ij: f64) -> PairEval {
        self.eval_with_inverse(r, d_ij, 1.0 / d_ij)
    }

    #[inline(always)]
    fn eval_with_inverse(&self, r: f64, _d_ij: f64, inv_d_ij: f64) -> PairEval {
        let x = r * inv_d_ij;
        let u = self.u;
        let inner = x < 1.0 + u;
        let outer = x < 1.0 + 2.0 * u;
        // Branch-free: select the branch's linear factor, then mask beyond range.
        let s = if inner { 1.0 - x } else { -(1.0 + 2.0 * u - x) };
        let mask = if outer { 1.0 } else { 0.0 };
        let energy = if inner { s * s - 2.0 * u * u } else { -s * s };
        PairEval {
            energy: mask * self.eps * energy,
            force: mask * 2.0 * self.eps * inv_d_ij * s,
        }
    }

    fn kinks(&self, d_ij: f64) -> Vec<f64> {
        vec![d_ij, (1.0 + self.u) * d_ij, (1.0 + 2.0 * self.u) * d_ij]
    }

    fn stiffness(&self, d_ij: f64) -> f64 {
        2.0 * self.eps / (d_ij * d_ij)
    }

    /// `2 eps / d_ij^2` inside `1 + u`, `-2 eps / d_ij^2` in the attractive
    /// shell, zero beyond (the value above each kink where the sides differ).
    #[inline(always)]
    fn curvature(&self, r: f64, d_ij: f64) -> f64 {
        let x = r / d_ij;
        let k = 2.0 * self.eps / (d_ij * d_ij);
        if x < 1.0 + self.u {
            k
        } else if x < 1.0 + 2.0 * self.u {
            -k
        } else {
            0.0
        }
    }
}

impl From<HarmonicAttractive> for PotentialSpec {
    fn from(p: HarmonicAttractive) -> Self {
        PotentialSpec::HarmonicAttractive { u: p.u, eps: p.eps }
    }
}
