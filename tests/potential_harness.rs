//! The potential harness on every shipped potential, the kernel layer of
//! force = -grad E by proptest, the kinks of Eq. 1 by hand, and the harness
//! catching deliberately broken potentials (each with the right failure).

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use rheodisk::potential::PairEval;
use rheodisk::potential::harness::{
    self, HarnessFailure, check_continuity_at_kinks, check_force_is_minus_gradient,
    check_potential, check_vanishes_beyond_range,
};
use rheodisk::{HarmonicAttractive, Hertzian, PairPotential};

const U_VALUES: [f64; 5] = [0.0, 2e-5, 2e-4, 5e-3, 5e-2];
const D_VALUES: [f64; 3] = [1.0, 1.2, 1.4];

#[test]
fn harness_passes_harmonic_attractive() {
    for u in U_VALUES {
        let p = HarmonicAttractive::new(u).unwrap();
        let report = check_potential(&p, &D_VALUES).unwrap_or_else(|e| panic!("u = {u}: {e}"));
        // The gradient check ran on (nearly) the whole grid, and every kink
        // (1, 1 + u, 1 + 2u for each d_ij) was looked at.
        assert!(report.gradient_points > 3 * 4000, "u = {u}: {report:?}");
        assert_eq!(report.kinks, 3 * D_VALUES.len());
    }
    // eps != 1 scales everything.
    let p = HarmonicAttractive::with_eps(5e-3, 3.5).unwrap();
    check_potential(&p, &D_VALUES).unwrap();
}

#[test]
fn harness_passes_hertzian() {
    for eps in [1.0, 0.25] {
        let p = Hertzian::new(eps).unwrap();
        let report = check_potential(&p, &D_VALUES).unwrap_or_else(|e| panic!("{e}"));
        assert!(report.gradient_points > 3 * 4000, "{report:?}");
    }
}

fn config(cases: u32, seed: u64) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(seed),
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config(4000, 0xa77_0001))]

    /// Force = -dV/dr at random distances, from deep overlap to beyond the
    /// range, for random contact distances and attractions.
    #[test]
    fn harmonic_attractive_force_is_minus_gradient(
        x in prop_oneof![0.3..1.3f64, 0.99..1.11f64],
        d_ij in 1.0..1.4f64,
        u in prop_oneof![Just(0.0), Just(2e-5), Just(2e-4), Just(5e-3), 0.0..0.05f64],
    ) {
        let p = HarmonicAttractive::new(u).unwrap();
        let r = x * d_ij;
        prop_assert!(check_force_is_minus_gradient(&p, r, d_ij).is_ok(), "{:?}",
            check_force_is_minus_gradient(&p, r, d_ij));
    }

    #[test]
    fn hertzian_force_is_minus_gradient(x in 0.3..1.3f64, d_ij in 1.0..1.4f64) {
        let p = Hertzian::new(1.0).unwrap();
        prop_assert!(check_force_is_minus_gradient(&p, x * d_ij, d_ij).is_ok());
    }

    /// Eq. 1 against its formula, written out here: the potential computes
    /// what PHYSICS.md says.
    #[test]
    fn harmonic_attractive_matches_eq_1(
        x in 0.3..1.3f64,
        d_ij in 1.0..1.4f64,
        u in 0.0..0.05f64,
    ) {
        let p = HarmonicAttractive::new(u).unwrap();
        let e = p.eval(x * d_ij, d_ij);
        let x = x * d_ij / d_ij;
        let (v, f) = if x < 1.0 + u {
            ((1.0 - x).powi(2) - 2.0 * u * u, 2.0 / d_ij * (1.0 - x))
        } else if x < 1.0 + 2.0 * u {
            (-(1.0 + 2.0 * u - x).powi(2), -2.0 / d_ij * (1.0 + 2.0 * u - x))
        } else {
            (0.0, 0.0)
        };
        prop_assert!((e.energy - v).abs() <= 1e-15, "V {} vs {}", e.energy, v);
        prop_assert!((e.force - f).abs() <= 1e-14, "F {} vs {}", e.force, f);
    }
}

/// The gradient check is not vacuous: away from kinks it runs (returns
/// `Ok(true)`), and close to one it declines (`Ok(false)`).
#[test]
fn gradient_check_runs_away_from_kinks() {
    let p = HarmonicAttractive::new(5e-3).unwrap();
    for x in [0.5, 0.9, 0.999, 1.002, 1.007, 1.2] {
        assert_eq!(
            check_force_is_minus_gradient(&p, x * 1.2, 1.2),
            Ok(true),
            "x = {x}"
        );
    }
    for x in [1.005, 1.01] {
        assert_eq!(
            check_force_is_minus_gradient(&p, x * 1.2, 1.2),
            Ok(false),
            "x = {x}"
        );
    }
}

/// Continuity at x = 1, 1 + u, 1 + 2u by hand: the values on both sides
/// approach the analytic values at the kink, `V(1) = -2u^2, F(1) = 0`,
/// `V(1+u) = -u^2, F(1+u) = -2u/d`, `V(1+2u) = F(1+2u) = 0`.
#[test]
fn continuity_at_kinks_by_hand() {
    for u in U_VALUES {
        let p = HarmonicAttractive::new(u).unwrap();
        for d in D_VALUES {
            for (x, v, f) in [
                (1.0, -2.0 * u * u, 0.0),
                (1.0 + u, -u * u, -2.0 * u / d),
                (1.0 + 2.0 * u, 0.0, 0.0),
            ] {
                for delta in [1e-7, 1e-10, 1e-13] {
                    for side in [-1.0, 1.0] {
                        let e = p.eval((x + side * delta) * d, d);
                        // Linear force, quadratic energy: changes of order
                        // (2/d) delta and (2 u + delta) delta.
                        let tol_f = 4.0 * delta / d + 1e-15;
                        let tol_v = 4.0 * (2.0 * u + delta) * delta + 1e-16;
                        assert!(
                            (e.force - f).abs() <= tol_f,
                            "u {u} d {d} x {x}{side:+}{delta}: F {} vs {f}",
                            e.force
                        );
                        assert!(
                            (e.energy - v).abs() <= tol_v,
                            "u {u} d {d} x {x}{side:+}{delta}: V {} vs {v}",
                            e.energy
                        );
                    }
                }
            }
            check_continuity_at_kinks(&p, d).unwrap();
            let kinks = p.kinks(d);
            assert_eq!(kinks.len(), 3);
            for (k, x) in kinks.iter().zip([1.0, 1.0 + u, 1.0 + 2.0 * u]) {
                assert!((k - x * d).abs() < 1e-15);
            }
        }
    }
}

/// Zero at and beyond the range, exactly (the neighbour list relies on it).
#[test]
fn vanishes_at_and_beyond_range() {
    for u in U_VALUES {
        let p = HarmonicAttractive::new(u).unwrap();
        for d in D_VALUES {
            let range = p.range(d);
            assert!((range - (1.0 + 2.0 * u) * d).abs() < 1e-15);
            for r in [range, f64::next_up(range), range * 1.001, 2.0 * range, 1e6] {
                let e = p.eval(r, d);
                assert_eq!((e.energy, e.force), (0.0, 0.0), "u {u} d {d} r {r}");
            }
            // Just inside the range the attraction is (barely) non-zero
            // when u > 0: the range is not declared too long.
            if u > 0.0 {
                let e = p.eval(range * (1.0 - 1e-6), d);
                assert!(e.energy < 0.0 && e.force < 0.0, "u {u}: {e:?}");
            }
            check_vanishes_beyond_range(&p, d).unwrap();
        }
    }
    let h = Hertzian::new(1.0).unwrap();
    for d in D_VALUES {
        assert_eq!(h.range(d), d);
        check_vanishes_beyond_range(&h, d).unwrap();
    }
}

// ---------------------------------------------------------------------------
// Broken potentials the harness must reject, each with the right failure.

/// Eq. 1 with a twist.
#[derive(Debug, Clone, Copy)]
enum Broken {
    /// Force of the wrong sign (attractive where it should repel).
    WrongForceSign,
    /// Force off by a factor 2: right sign, wrong magnitude.
    ForceTwiceTooLarge,
    /// The outer branch shifted by 1e-4 in energy: a jump at x = 1 + u
    /// (force unchanged, so -dV/dr holds on each side).
    EnergyJumpAtKink,
    /// A force jump at x = 1 (a declared kink), with a matching energy so
    /// that -dV/dr holds on each side and the energy stays continuous.
    ForceJumpAtKink,
    /// Declares the range 1 + u but the attraction extends to 1 + 2u.
    TailBeyondRange,
    /// NaN at contact.
    NanAtContact,
}

const U: f64 = 5e-3;

impl PairPotential for Broken {
    fn range(&self, d_ij: f64) -> f64 {
        match self {
            Broken::TailBeyondRange => (1.0 + U) * d_ij,
            _ => (1.0 + 2.0 * U) * d_ij,
        }
    }

    fn eval(&self, r: f64, d_ij: f64) -> PairEval {
        let good = HarmonicAttractive::new(U).unwrap().eval(r, d_ij);
        let x = r / d_ij;
        let outer = (1.0 + U..1.0 + 2.0 * U).contains(&x);
        match self {
            Broken::WrongForceSign => PairEval {
                force: -good.force,
                ..good
            },
            Broken::ForceTwiceTooLarge => PairEval {
                force: 2.0 * good.force,
                ..good
            },
            Broken::EnergyJumpAtKink if outer => PairEval {
                energy: good.energy + 1e-4,
                ..good
            },
            Broken::ForceJumpAtKink if x < 1.0 => {
                // F + c has the energy V - c (r - d): still the gradient and
                // continuous at r = d, but the force jumps by c there.
                let c = 1e-3;
                PairEval {
                    energy: good.energy - c * (r - d_ij),
                    force: good.force + c,
                }
            }
            Broken::NanAtContact if (x - 1.0).abs() < 1e-3 => PairEval {
                energy: f64::NAN,
                ..good
            },
            _ => good,
        }
    }

    fn kinks(&self, d_ij: f64) -> Vec<f64> {
        vec![d_ij, (1.0 + U) * d_ij, self.range(d_ij)]
    }

    fn stiffness(&self, d_ij: f64) -> f64 {
        2.0 / (d_ij * d_ij)
    }
}

#[test]
fn harness_rejects_wrong_force_sign() {
    let p = Broken::WrongForceSign;
    for d in D_VALUES {
        assert!(matches!(
            check_force_is_minus_gradient(&p, 0.95 * d, d),
            Err(HarnessFailure::ForceNotGradient { .. })
        ));
    }
    let err = check_potential(&p, &D_VALUES).unwrap_err();
    match err {
        HarnessFailure::ForceNotGradient { force, numeric, .. } => {
            // Opposite signs: the force is minus what -dV/dr says.
            assert!(force * numeric < 0.0, "{err}");
        }
        other => panic!("expected ForceNotGradient, got {other:?}"),
    }
}

#[test]
fn harness_rejects_wrong_force_magnitude() {
    let err = check_potential(&Broken::ForceTwiceTooLarge, &D_VALUES).unwrap_err();
    assert!(
        matches!(err, HarnessFailure::ForceNotGradient { .. }),
        "{err:?}"
    );
}

#[test]
fn harness_rejects_energy_jump_at_kink() {
    let p = Broken::EnergyJumpAtKink;
    match check_continuity_at_kinks(&p, 1.2) {
        Err(HarnessFailure::Discontinuous {
            quantity: "energy",
            kink,
            d_ij,
            below,
            above,
        }) => {
            assert!((kink - (1.0 + U) * 1.2).abs() < 1e-12);
            assert_eq!(d_ij, 1.2);
            assert!((above - below - 1e-4).abs() < 1e-6);
        }
        other => panic!("expected an energy discontinuity, got {other:?}"),
    }
    // The whole harness reports the same: the gradient holds on each side,
    // so the continuity check is what catches it.
    let err = check_potential(&p, &D_VALUES).unwrap_err();
    assert!(
        matches!(
            err,
            HarnessFailure::Discontinuous {
                quantity: "energy",
                ..
            }
        ),
        "{err:?}"
    );
}

#[test]
fn harness_rejects_force_jump_at_kink() {
    let p = Broken::ForceJumpAtKink;
    // Each side is a correct gradient...
    for x in [0.95, 0.999, 1.002] {
        assert_eq!(check_force_is_minus_gradient(&p, x, 1.0), Ok(true));
    }
    // ... but the force jumps.
    let err = check_potential(&p, &D_VALUES).unwrap_err();
    assert!(
        matches!(
            err,
            HarnessFailure::Discontinuous {
                quantity: "force",
                ..
            }
        ),
        "{err:?}"
    );
}

#[test]
fn harness_rejects_tail_beyond_range() {
    let p = Broken::TailBeyondRange;
    match check_vanishes_beyond_range(&p, 1.0) {
        Err(HarnessFailure::NonZeroBeyondRange {
            range,
            energy,
            force,
            ..
        }) => {
            assert!((range - (1.0 + U)).abs() < 1e-15);
            assert!(energy < 0.0 || force < 0.0);
        }
        other => panic!("expected NonZeroBeyondRange, got {other:?}"),
    }
    // The tail is smooth (the true kink is not declared), so gradient and
    // continuity pass and the range check is what catches it.
    let err = check_potential(&p, &D_VALUES).unwrap_err();
    assert!(
        matches!(err, HarnessFailure::NonZeroBeyondRange { .. }),
        "{err:?}"
    );
}

#[test]
fn harness_rejects_non_finite_values() {
    let err = check_potential(&Broken::NanAtContact, &D_VALUES).unwrap_err();
    assert!(matches!(err, HarnessFailure::NonFinite { .. }), "{err:?}");
    // The failures describe themselves with their numbers.
    assert!(err.to_string().contains("NaN"), "{err}");
}

/// The module is usable by name from user code, as the docs promise.
#[test]
fn harness_is_public() {
    let p = HarmonicAttractive::new(2e-4).unwrap();
    let report: harness::HarnessReport = harness::check_potential(&p, &[1.0]).unwrap();
    assert!(report.gradient_points > 0);
}
