//! A reusable property-test harness for any [`PairPotential`].
//!
//! Each check returns `Err(HarnessFailure)` describing the first violation, so
//! it can be used from `#[test]`s, from proptest bodies, or from a user's own
//! crate to vet a new potential:
//!
//! ```
//! use rheodisk_potential::{harness, HarmonicAttractive};
//! let p = HarmonicAttractive::new(2e-4).unwrap();
//! harness::check_potential(&p, &[1.0, 1.2, 1.4]).unwrap();
//! ```
//!
//! What is checked:
//! - force = `-dV/dr` by central differences (step scaled to `r`), kept away
//!   from the kinks the potential declares;
//! - energy and force continuous across every kink;
//! - energy and force exactly zero at and beyond `range(d_ij)`;
//! - every value finite;
//! - [`PairPotential::eval_with_inverse`] agrees with `eval` to rounding;
//! - the second derivative [`PairPotential::curvature`] equals `-d force / dr`
//!   by central differences (away from the kinks), and is zero beyond the range.

use crate::{CURVATURE_STEP, PairPotential};

/// The first property a potential was found to violate, with the numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HarnessFailure {
    /// Central-difference derivative of the energy disagrees with the force.
    #[error(
        "force != -dV/dr at r = {r} (d_ij = {d_ij}): force {force}, -dV/dr {numeric}, tolerance {tolerance}"
    )]
    ForceNotGradient {
        /// Distance.
        r: f64,
        /// Contact distance.
        d_ij: f64,
        /// Force returned by the potential.
        force: f64,
        /// `-(V(r+h) - V(r-h)) / 2h`.
        numeric: f64,
        /// Allowed difference.
        tolerance: f64,
    },
    /// Energy or force jumps across a kink.
    #[error(
        "{quantity} jumps at the kink r = {kink} (d_ij = {d_ij}): {below} below, {above} above"
    )]
    Discontinuous {
        /// `"energy"` or `"force"`.
        quantity: &'static str,
        /// Kink position.
        kink: f64,
        /// Contact distance.
        d_ij: f64,
        /// Value just below the kink.
        below: f64,
        /// Value just above the kink.
        above: f64,
    },
    /// Non-zero energy or force at or beyond the declared range.
    #[error(
        "non-zero beyond range {range} at r = {r} (d_ij = {d_ij}): energy {energy}, force {force}"
    )]
    NonZeroBeyondRange {
        /// Declared range.
        range: f64,
        /// Distance checked.
        r: f64,
        /// Contact distance.
        d_ij: f64,
        /// Energy found.
        energy: f64,
        /// Force found.
        force: f64,
    },
    /// `eval_with_inverse(r, d_ij, 1 / d_ij)` differs from `eval(r, d_ij)`
    /// by more than rounding.
    #[error(
        "eval_with_inverse disagrees with eval at r = {r} (d_ij = {d_ij}): force {force} vs {force_with_inverse}, energy {energy} vs {energy_with_inverse}"
    )]
    InverseDisagrees {
        /// Distance.
        r: f64,
        /// Contact distance.
        d_ij: f64,
        /// Force from `eval`.
        force: f64,
        /// Force from `eval_with_inverse`.
        force_with_inverse: f64,
        /// Energy from `eval`.
        energy: f64,
        /// Energy from `eval_with_inverse`.
        energy_with_inverse: f64,
    },
    /// `curvature` disagrees with the central difference of the force, or
    /// is non-zero beyond the range.
    #[error(
        "curvature != -d force/dr at r = {r} (d_ij = {d_ij}): curvature {curvature}, -dF/dr {numeric}, tolerance {tolerance}"
    )]
    CurvatureNotForceDerivative {
        /// Distance.
        r: f64,
        /// Contact distance.
        d_ij: f64,
        /// `curvature(r, d_ij)`.
        curvature: f64,
        /// `-(F(r+h) - F(r-h)) / 2h` (zero beyond the range).
        numeric: f64,
        /// Allowed difference.
        tolerance: f64,
    },
    /// A NaN or infinity.
    #[error("non-finite value at r = {r} (d_ij = {d_ij}): energy {energy}, force {force}")]
    NonFinite {
        /// Distance.
        r: f64,
        /// Contact distance.
        d_ij: f64,
        /// Energy found.
        energy: f64,
        /// Force found.
        force: f64,
    },
}

/// Relative step of the central difference: `h = STEP * r`.
const STEP: f64 = 1e-6;

/// Checks `force(r) = -dV/dr` by central differences at `r`, unless `r` lies
/// within a few steps of a declared kink (then `Ok(false)`: not checked).
/// Returns `Ok(true)` when the check ran and passed.
pub fn check_force_is_minus_gradient<P: PairPotential>(
    pot: &P,
    r: f64,
    d_ij: f64,
) -> Result<bool, HarnessFailure> {
    let h = STEP * r;
    if pot.kinks(d_ij).iter().any(|&k| (r - k).abs() < 4.0 * h) {
        return Ok(false);
    }
    let here = finite(pot, r, d_ij)?;
    let plus = finite(pot, r + h, d_ij)?;
    let minus = finite(pot, r - h, d_ij)?;
    let numeric = -(plus.energy - minus.energy) / (2.0 * h);
    // Truncation error h^2 V''' / 6 (zero for piecewise quadratics, large
    // near a root-type kink such as Hertz's (1 - x)^(5/2) at contact):
    // estimated from the same difference at step 2h, whose error is four
    // times larger (Richardson), and allowed twice over.
    let plus2 = finite(pot, r + 2.0 * h, d_ij)?;
    let minus2 = finite(pot, r - 2.0 * h, d_ij)?;
    let numeric2 = -(plus2.energy - minus2.energy) / (4.0 * h);
    let truncation = (numeric2 - numeric).abs() / 3.0;
    // Round-off ~ ulp(V) / h; scale both by the local force and stiffness.
    let energy_scale = here
        .energy
        .abs()
        .max(plus.energy.abs())
        .max(minus.energy.abs())
        .max(plus2.energy.abs())
        .max(minus2.energy.abs());
    let tolerance = 1e-6 * here.force.abs()
        + 2.0 * truncation
        + 4.0 * f64::EPSILON * energy_scale / h
        + 1e-9 * pot.stiffness(d_ij) * h;
    if (here.force - numeric).abs() > tolerance {
        return Err(HarnessFailure::ForceNotGradient {
            r,
            d_ij,
            force: here.force,
            numeric,
            tolerance,
        });
    }
    Ok(true)
}

/// Checks `curvature(r) = -d force / dr` by central differences of the force
/// with the step `CURVATURE_STEP * r`, unless `r` lies within four steps of a
/// declared kink (then `Ok(false)`); at and beyond the range the curvature
/// must be exactly zero. Returns `Ok(true)` when the check ran and passed.
pub fn check_curvature_is_force_derivative<P: PairPotential>(
    pot: &P,
    r: f64,
    d_ij: f64,
) -> Result<bool, HarnessFailure> {
    let curvature = pot.curvature(r, d_ij);
    let fail = |numeric: f64, tolerance: f64| HarnessFailure::CurvatureNotForceDerivative {
        r,
        d_ij,
        curvature,
        numeric,
        tolerance,
    };
    if !curvature.is_finite() {
        return Err(fail(f64::NAN, 0.0));
    }
    if r >= pot.range(d_ij) {
        return if curvature == 0.0 {
            Ok(true)
        } else {
            Err(fail(0.0, 0.0))
        };
    }
    let h = CURVATURE_STEP * r;
    if pot.kinks(d_ij).iter().any(|&k| (r - k).abs() < 4.0 * h) {
        return Ok(false);
    }
    let f = |r: f64| finite(pot, r, d_ij).map(|e| e.force);
    let (plus, minus, plus2, minus2) = (f(r + h)?, f(r - h)?, f(r + 2.0 * h)?, f(r - 2.0 * h)?);
    let numeric = -(plus - minus) / (2.0 * h);
    // Truncation h^2 F''' / 6 estimated by Richardson from the step 2h (as
    // for the gradient), allowed twice over; round-off ~ ulp(F) / h.
    let numeric2 = -(plus2 - minus2) / (4.0 * h);
    let truncation = (numeric2 - numeric).abs() / 3.0;
    let force_scale = plus
        .abs()
        .max(minus.abs())
        .max(plus2.abs())
        .max(minus2.abs());
    let tolerance = 1e-6 * curvature.abs()
        + 2.0 * truncation
        + 8.0 * f64::EPSILON * force_scale / h
        + 1e-9 * pot.stiffness(d_ij);
    if (curvature - numeric).abs() > tolerance {
        return Err(fail(numeric, tolerance));
    }
    Ok(true)
}

/// Checks that energy and force are continuous across every declared kink
/// (the range included, where both must reach zero from below).
pub fn check_continuity_at_kinks<P: PairPotential>(
    pot: &P,
    d_ij: f64,
) -> Result<(), HarnessFailure> {
    for kink in pot.kinks(d_ij) {
        let delta = 1e-9 * kink;
        let below = finite(pot, kink - delta, d_ij)?;
        let above = finite(pot, kink + delta, d_ij)?;
        // Over 2 delta a continuous function changes by at most |F| 2 delta
        // (energy) or stiffness 2 delta (force); allow a factor 4 and round-off.
        let force_scale = below.force.abs().max(above.force.abs());
        let e_tol = 8.0 * delta * force_scale + 1e-14 * (1.0 + below.energy.abs());
        let f_tol = 8.0 * delta * pot.stiffness(d_ij) + 1e-12 * (1.0 + force_scale);
        if (below.energy - above.energy).abs() > e_tol {
            return Err(HarnessFailure::Discontinuous {
                quantity: "energy",
                kink,
                d_ij,
                below: below.energy,
                above: above.energy,
            });
        }
        if (below.force - above.force).abs() > f_tol {
            return Err(HarnessFailure::Discontinuous {
                quantity: "force",
                kink,
                d_ij,
                below: below.force,
                above: above.force,
            });
        }
    }
    Ok(())
}

/// Checks that energy and force are exactly zero at `r = range(d_ij)` and at
/// several distances beyond it.
pub fn check_vanishes_beyond_range<P: PairPotential>(
    pot: &P,
    d_ij: f64,
) -> Result<(), HarnessFailure> {
    let range = pot.range(d_ij);
    for factor in [1.0, 1.0 + 1e-12, 1.0 + 1e-6, 1.01, 1.5, 3.0, 100.0] {
        let r = range * factor;
        let e = finite(pot, r, d_ij)?;
        if e.energy != 0.0 || e.force != 0.0 {
            return Err(HarnessFailure::NonZeroBeyondRange {
                range,
                r,
                d_ij,
                energy: e.energy,
                force: e.force,
            });
        }
    }
    Ok(())
}

/// What [`check_potential`] covered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HarnessReport {
    /// Distances at which the gradient check ran.
    pub gradient_points: usize,
    /// Kinks checked for continuity.
    pub kinks: usize,
    /// Distances at which the curvature check ran.
    pub curvature_points: usize,
}

/// Runs every check for each contact distance in `d_values`: the gradient on a
/// dense grid from `0.5 d_ij` to `1.2 range` (denser near each kink), then
/// continuity and the cutoff; the curvature on the same grid.
pub fn check_potential<P: PairPotential>(
    pot: &P,
    d_values: &[f64],
) -> Result<HarnessReport, HarnessFailure> {
    let mut report = HarnessReport {
        gradient_points: 0,
        kinks: 0,
        curvature_points: 0,
    };
    for &d_ij in d_values {
        let range = pot.range(d_ij);
        let (lo, hi) = (0.5 * d_ij, 1.2 * range);
        let n = 4000;
        let mut points: Vec<f64> = (0..=n)
            .map(|k| lo + (hi - lo) * k as f64 / n as f64)
            .collect();
        for kink in pot.kinks(d_ij) {
            for m in 1..=50 {
                let off = kink * 1e-5 * m as f64;
                points.push(kink - off);
                points.push(kink + off);
            }
        }
        for r in points {
            if check_force_is_minus_gradient(pot, r, d_ij)? {
                report.gradient_points += 1;
            }
            if check_curvature_is_force_derivative(pot, r, d_ij)? {
                report.curvature_points += 1;
            }
        }
        check_continuity_at_kinks(pot, d_ij)?;
        report.kinks += pot.kinks(d_ij).len();
        check_vanishes_beyond_range(pot, d_ij)?;
    }
    Ok(report)
}

fn finite<P: PairPotential>(pot: &P, r: f64, d_ij: f64) -> Result<crate::PairEval, HarnessFailure> {
    let e = pot.eval(r, d_ij);
    if !(e.energy.is_finite() && e.force.is_finite()) {
        return Err(HarnessFailure::NonFinite {
            r,
            d_ij,
            energy: e.energy,
            force: e.force,
        });
    }
    // `r / d_ij` and `r * (1 / d_ij)` differ by an ulp of `x = r / d_ij`,
    // which moves the force by about `stiffness * r * ulp`.
    let w = pot.eval_with_inverse(r, d_ij, 1.0 / d_ij);
    let f_tol = 16.0 * f64::EPSILON * (e.force.abs() + pot.stiffness(d_ij) * r);
    let e_tol = 16.0 * f64::EPSILON * (e.energy.abs() + (e.force.abs() + f_tol) * r);
    if !((w.force - e.force).abs() <= f_tol && (w.energy - e.energy).abs() <= e_tol) {
        return Err(HarnessFailure::InverseDisagrees {
            r,
            d_ij,
            force: e.force,
            force_with_inverse: w.force,
            energy: e.energy,
            energy_with_inverse: w.energy,
        });
    }
    Ok(e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Hertzian, PairEval};

    /// Hertz's `(1 - x)^(5/2)` has an unbounded third derivative at contact:
    /// the gradient check must allow for the truncation error there (it
    /// once rejected the shipped Hertzian at `x = 0.9998`) ...
    #[test]
    fn hertzian_passes_close_to_contact() {
        let p = Hertzian::new(1.0).unwrap();
        for d in [1.0, 1.4] {
            for k in [5.0, 8.0, 30.0, 200.0, 1e3, 1e4] {
                let r = d * (1.0 - k * 1e-6);
                assert!(
                    check_force_is_minus_gradient(&p, r, d).is_ok(),
                    "d {d} k {k}"
                );
            }
        }
    }

    /// An `eval_with_inverse` that forgets a factor is caught, though `eval`
    /// alone is right.
    #[derive(Debug, Clone, Copy)]
    struct InverseOff(crate::HarmonicAttractive);

    impl PairPotential for InverseOff {
        fn range(&self, d_ij: f64) -> f64 {
            self.0.range(d_ij)
        }
        fn eval(&self, r: f64, d_ij: f64) -> PairEval {
            self.0.eval(r, d_ij)
        }
        fn eval_with_inverse(&self, r: f64, d_ij: f64, inv_d_ij: f64) -> PairEval {
            let e = self.0.eval_with_inverse(r, d_ij, inv_d_ij);
            PairEval {
                force: e.force * d_ij,
                ..e
            }
        }
        fn kinks(&self, d_ij: f64) -> Vec<f64> {
            self.0.kinks(d_ij)
        }
        fn stiffness(&self, d_ij: f64) -> f64 {
            self.0.stiffness(d_ij)
        }
    }

    #[test]
    fn a_wrong_eval_with_inverse_is_caught() {
        let p = InverseOff(crate::HarmonicAttractive::new(2e-4).unwrap());
        let at_one = check_potential(&p, &[1.0]);
        assert!(at_one.is_ok(), "d = 1: the factor is 1: {at_one:?}");
        assert!(matches!(
            check_potential(&p, &[1.4]),
            Err(HarnessFailure::InverseDisagrees { .. })
        ));
    }

    /// ... without swallowing a small error: a force 1e-4 too large close to
    /// contact is still caught.
    #[derive(Debug, Clone, Copy)]
    struct SlightlyOff(Hertzian);

    impl PairPotential for SlightlyOff {
        fn range(&self, d_ij: f64) -> f64 {
            self.0.range(d_ij)
        }
        fn eval(&self, r: f64, d_ij: f64) -> PairEval {
            let e = self.0.eval(r, d_ij);
            PairEval {
                force: e.force * (1.0 + 1e-4),
                ..e
            }
        }
        fn stiffness(&self, d_ij: f64) -> f64 {
            self.0.stiffness(d_ij)
        }
    }

    #[test]
    fn small_force_error_near_contact_is_caught() {
        let p = SlightlyOff(Hertzian::new(1.0).unwrap());
        for x in [0.9998, 0.99, 0.9] {
            assert!(
                matches!(
                    check_force_is_minus_gradient(&p, x, 1.0),
                    Err(HarnessFailure::ForceNotGradient { .. })
                ),
                "x = {x}"
            );
        }
    }

    /// The exact curvatures of the shipped potentials pass on a dense grid ...
    #[test]
    fn shipped_curvatures_pass() {
        for u in [0.0, 2e-4, 2e-2] {
            let p = crate::HarmonicAttractive::new(u).unwrap();
            let report = check_potential(&p, &[1.0, 1.2, 1.4]).unwrap();
            assert!(report.curvature_points > 3 * 4000, "{report:?}");
        }
        let report = check_potential(&Hertzian::new(1.0).unwrap(), &[1.0, 1.4]).unwrap();
        assert!(report.curvature_points > 2 * 4000, "{report:?}");
    }

    /// ... and a curvature that forgets the sign of the attractive shell, or
    /// is off by 1e-4 in the Hertzian contact, is caught.
    #[derive(Debug, Clone, Copy)]
    struct CurvatureOff<P>(P, f64, bool);

    impl<P: PairPotential> PairPotential for CurvatureOff<P> {
        fn range(&self, d_ij: f64) -> f64 {
            self.0.range(d_ij)
        }
        fn eval(&self, r: f64, d_ij: f64) -> PairEval {
            self.0.eval(r, d_ij)
        }
        fn kinks(&self, d_ij: f64) -> Vec<f64> {
            self.0.kinks(d_ij)
        }
        fn stiffness(&self, d_ij: f64) -> f64 {
            self.0.stiffness(d_ij)
        }
        fn curvature(&self, r: f64, d_ij: f64) -> f64 {
            let c = self.0.curvature(r, d_ij);
            if self.2 { c.abs() } else { c * self.1 }
        }
    }

    #[test]
    fn a_wrong_curvature_is_caught() {
        let shell_sign = CurvatureOff(crate::HarmonicAttractive::new(2e-2).unwrap(), 1.0, true);
        assert!(matches!(
            check_potential(&shell_sign, &[1.0]),
            Err(HarnessFailure::CurvatureNotForceDerivative { .. })
        ));
        let no_shell = CurvatureOff(crate::HarmonicAttractive::new(0.0).unwrap(), 1.0, true);
        assert!(check_potential(&no_shell, &[1.0]).is_ok());
        let hertz = CurvatureOff(Hertzian::new(1.0).unwrap(), 1.0 + 1e-4, false);
        assert!(matches!(
            check_curvature_is_force_derivative(&hertz, 0.99, 1.0),
            Err(HarnessFailure::CurvatureNotForceDerivative { .. })
        ));
    }

    /// A user potential without an override gets the default central
    /// difference, which is zero beyond the range and passes.
    #[test]
    fn default_curvature_passes_and_matches() {
        let p = SlightlyOff(Hertzian::new(1.0).unwrap());
        let exact = 1.5 * (1.0 + 1e-4) * 0.1_f64.sqrt();
        assert!((p.curvature(0.9, 1.0) - exact).abs() < 1e-8 * exact);
        assert_eq!(p.curvature(1.0, 1.0), 0.0);
        assert!(check_curvature_is_force_derivative(&p, 0.9, 1.0).unwrap());
    }

    /// Points within four steps of a declared kink are skipped, not failed.
    #[test]
    fn skips_next_to_kinks() {
        let p = Hertzian::new(1.0).unwrap();
        assert_eq!(
            check_force_is_minus_gradient(&p, 1.0 - 1e-6, 1.0),
            Ok(false)
        );
        assert_eq!(check_force_is_minus_gradient(&p, 0.8, 1.0), Ok(true));
    }
}
