//! Physics of the quasi-static crate: minimisers reach their tolerance, the
//! Hessian is the derivative of the forces, translations are zero modes, the
//! moduli are the stress responses of small steps, and the AQS curve is
//! elastic between events, whose onset is a vanishing eigenvalue.

use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rheodisk_boundary::{Boundary, LeesEdwards, Vec2};
use rheodisk_integrate::Particles;
use rheodisk_potential::{HarmonicAttractive, Hertzian, PairEval, PairPotential};
use rheodisk_quasistatic::aqs::{self, affine_shear};
use rheodisk_quasistatic::minimise::minimise;
use rheodisk_quasistatic::{
    AqsParams, Hessian, Landscape, Method, MinimiseParams, Modes, QuasistaticError,
};

/// `n` disks of the 50:50 mixture (1, 1.4) at random positions at packing
/// fraction `phi`, in a square Lees-Edwards box at `strain`.
fn random_packing(n: usize, phi: f64, seed: u64, strain: f64) -> (Particles, LeesEdwards) {
    let diam: Vec<f64> = (0..n).map(|i| if i % 2 == 0 { 1.0 } else { 1.4 }).collect();
    let area: f64 = diam
        .iter()
        .map(|d| std::f64::consts::FRAC_PI_4 * d * d)
        .sum();
    let l = (area / phi).sqrt();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let pos = (0..n)
        .map(|_| Vec2::new(rng.random::<f64>() * l, rng.random::<f64>() * l))
        .collect();
    let b = LeesEdwards::at_strain(l, l, 0.0, strain).unwrap();
    (Particles::at_rest(pos, diam), b)
}

fn tight() -> MinimiseParams {
    MinimiseParams {
        force_tolerance: 1e-13,
        ..MinimiseParams::default()
    }
}

fn minimised<P: PairPotential>(n: usize, phi: f64, seed: u64, pot: &P) -> (Particles, LeesEdwards) {
    let (mut p, b) = random_packing(n, phi, seed, 0.0);
    let mut land = Landscape::new(*pot, p.max_diameter()).unwrap();
    minimise(&mut land, &mut p, &b, &tight()).unwrap();
    (p, b)
}

fn stress<P: PairPotential>(p: &Particles, b: &LeesEdwards, pot: &P) -> (f64, f64) {
    let mut land = Landscape::new(*pot, p.max_diameter()).unwrap();
    let mut f = vec![Vec2::zeros(); p.len()];
    let e = land.forces(p, b, &mut f).unwrap();
    (e.sigma(b.area()), e.pressure(b.area()))
}

/// A user potential with no curvature of its own (the trait's default
/// central difference): a smooth cubic repulsion `V = eps (1 - x)^3`.
#[derive(Debug, Clone, Copy)]
struct Cubic;

impl PairPotential for Cubic {
    fn range(&self, d_ij: f64) -> f64 {
        d_ij
    }
    fn eval(&self, r: f64, d_ij: f64) -> PairEval {
        let s = (1.0 - r / d_ij).max(0.0);
        PairEval {
            energy: s * s * s,
            force: 3.0 * s * s / d_ij,
        }
    }
    fn stiffness(&self, d_ij: f64) -> f64 {
        6.0 / (d_ij * d_ij)
    }
}

/// Both minimisers bring the largest force below their tolerance, as a
/// fresh evaluation (new neighbour list) confirms; conjugate gradients reach
/// 1e-13, a million times below FIRE's default.
#[test]
fn minimised_packings_have_forces_below_tolerance() {
    let u2 = HarmonicAttractive::new(2e-3).unwrap();
    let u0 = HarmonicAttractive::new(0.0).unwrap();
    for (method, tol) in [(Method::ConjugateGradient, 1e-13), (Method::Fire, 1e-9)] {
        for (phi, pot) in [(0.82, u2), (0.9, u0)] {
            let (mut p, b) = random_packing(100, phi, 7, 0.37);
            let params = MinimiseParams {
                method,
                force_tolerance: tol,
                ..MinimiseParams::default()
            };
            let mut land = Landscape::new(pot, p.max_diameter()).unwrap();
            let mut f0 = vec![Vec2::zeros(); p.len()];
            let start = Landscape::new(pot, 1.4)
                .unwrap()
                .forces(&p, &b, &mut f0)
                .unwrap();
            let info = minimise(&mut land, &mut p, &b, &params).unwrap();
            assert!(info.eval.max_force < tol, "{method:?} {phi}: {info:?}");
            let mut fresh = Landscape::new(pot, p.max_diameter()).unwrap();
            let mut f = vec![Vec2::zeros(); p.len()];
            let e = fresh.forces(&p, &b, &mut f).unwrap();
            assert!(e.max_force < tol, "{method:?} {phi}: fresh {e:?}");
            assert!(
                f.iter().all(|f| f.norm() < tol),
                "{method:?} {phi}: a force above tolerance"
            );
            // The random start was far from a minimum.
            assert!(start.max_force > 1e-2, "{start:?}");
        }
    }
}

fn near_kink<P: PairPotential>(p: &Particles, b: &LeesEdwards, pot: &P, gap: f64) -> bool {
    for i in 0..p.len() {
        for j in 0..i {
            let r = b.min_image(p.pos[i] - p.pos[j]).norm();
            let d = 0.5 * (p.diameter[i] + p.diameter[j]);
            if pot.kinks(d).iter().any(|k| (r - k).abs() < gap) {
                return true;
            }
        }
    }
    false
}

/// `H v` against the central difference of the forces along `v`, at a
/// random configuration (overlapping, not minimised) in a sheared box.
fn check_hessian_vector<P: PairPotential>(
    pot: &P,
    seed: u64,
    strain: f64,
    phi: f64,
) -> Result<(), TestCaseError> {
    let (p, b) = random_packing(24, phi, seed, strain);
    let h_step = 1e-6;
    prop_assume!(!near_kink(&p, &b, pot, 1e-4));
    let hess = Hessian::anywhere(&p, &b, pot).unwrap();
    prop_assume!(hess.pairs().len() > 10);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5eed);
    let v: Vec<f64> = (0..2 * p.len())
        .map(|_| rng.random::<f64>() - 0.5)
        .collect();
    let dir: Vec<Vec2> = v.chunks(2).map(|c| Vec2::new(c[0], c[1])).collect();
    let mut hv = vec![0.0; v.len()];
    hess.apply(&v, &mut hv);
    let forces_at = |scale: f64| {
        let mut q = p.clone();
        for (r, d) in q.pos.iter_mut().zip(&dir) {
            *r += d * scale;
            b.wrap(r);
        }
        let mut land = Landscape::new(*pot, q.max_diameter()).unwrap();
        let mut f = vec![Vec2::zeros(); q.len()];
        land.forces(&q, &b, &mut f).unwrap();
        f
    };
    let (fp, fm) = (forces_at(h_step), forces_at(-h_step));
    let scale = hv.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    prop_assume!(scale > 1e-3);
    for i in 0..p.len() {
        for c in 0..2 {
            let fd = -(fp[i][c] - fm[i][c]) / (2.0 * h_step);
            let got = hv[2 * i + c];
            prop_assert!(
                (got - fd).abs() <= 1e-5 * scale,
                "disk {i} comp {c}: H v = {got}, -dF = {fd}, scale {scale}"
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn hessian_times_vector_is_force_difference_harmonic(
        seed in 0u64..1_000_000, strain in -3.0f64..3.0, u in 0.0f64..0.05, phi in 0.8f64..1.0
    ) {
        check_hessian_vector(&HarmonicAttractive::new(u).unwrap(), seed, strain, phi)?;
    }

    #[test]
    fn hessian_times_vector_is_force_difference_hertzian(
        seed in 0u64..1_000_000, strain in -3.0f64..3.0, phi in 0.8f64..1.0
    ) {
        check_hessian_vector(&Hertzian::new(1.0).unwrap(), seed, strain, phi)?;
    }

    #[test]
    fn hessian_times_vector_is_force_difference_user_potential(
        seed in 0u64..1_000_000, strain in -3.0f64..3.0, phi in 0.8f64..1.0
    ) {
        check_hessian_vector(&Cubic, seed, strain, phi)?;
    }
}

/// A uniform translation is a zero mode at any configuration; at a stable
/// minimum the remaining spectrum is positive, and the two translations are
/// what the modes leave out.
#[test]
fn translations_are_zero_modes() {
    let pot = HarmonicAttractive::new(2e-3).unwrap();
    let (p, b) = random_packing(40, 0.9, 3, 1.3);
    let h = Hessian::anywhere(&p, &b, &pot).unwrap();
    let n = p.len();
    let mut out = vec![0.0; 2 * n];
    let mut typical = vec![0.0; 2 * n];
    let mut e0 = vec![0.0; 2 * n];
    e0[0] = 1.0;
    h.apply(&e0, &mut typical);
    for c in 0..2 {
        let t: Vec<f64> = (0..2 * n)
            .map(|k| if k % 2 == c { 1.0 } else { 0.0 })
            .collect();
        h.apply(&t, &mut out);
        let worst = out.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        assert!(worst < 1e-13, "translation {c}: |H t| = {worst}");
    }
    assert!(
        typical[0] > 1.0,
        "a single-disk move costs energy: {}",
        typical[0]
    );

    let u0 = HarmonicAttractive::new(0.0).unwrap();
    let (p, b) = minimised(64, 0.9, 5, &u0);
    let h = Hessian::at_minimum(&p, &b, &u0, 1e-12).unwrap();
    let modes = Modes::dense(&h).unwrap();
    let net = h.network();
    assert_eq!(modes.eigenvalues.len(), 2 * net.mobile - 2);
    assert!(
        modes.lowest() > 1e-6,
        "stable jammed packing: {}",
        modes.lowest()
    );
}

/// A single affine step without minimisation changes the stress by
/// `G_affine dgamma` to second order: the central difference equals the
/// Born modulus and the one-sided residual shrinks as `dgamma^2`.
#[test]
fn affine_step_changes_stress_by_the_affine_modulus() {
    for (phi, pot) in [
        (0.82, HarmonicAttractive::new(2e-3).unwrap()),
        (0.9, HarmonicAttractive::new(0.0).unwrap()),
    ] {
        let (p, b) = minimised(64, phi, 11, &pot);
        let (g_aff, _) = Hessian::anywhere(&p, &b, &pot).unwrap().affine_moduli();
        let (s0, _) = stress(&p, &b, &pot);
        let sheared = |dg: f64| {
            let (mut q, mut c) = (p.clone(), b);
            affine_shear(&mut q, &mut c, dg).unwrap();
            stress(&q, &c, &pot).0
        };
        let dg = 1e-5;
        let central = (sheared(dg) - sheared(-dg)) / (2.0 * dg);
        assert!(
            (central - g_aff).abs() < 1e-6 * g_aff.abs(),
            "phi {phi}: central {central}, G_affine {g_aff}"
        );
        let residual = |dg: f64| (sheared(dg) - s0 - g_aff * dg).abs();
        let (r1, r2) = (residual(2e-4), residual(1e-4));
        assert!(
            r1 > 0.0 && (2.5..6.0).contains(&(r1 / r2)),
            "phi {phi}: residuals {r1:e}, {r2:e} not second order"
        );
    }
}

/// The moduli from the Hessian (sparse Cholesky, and the spectral sum of
/// the dense modes) equal the stress and pressure responses of small
/// quasi-static shear and compression steps, within their second-order
/// error; the non-affine relaxation is a large part of them.
#[test]
fn moduli_equal_quasistatic_responses() {
    for (phi, pot) in [
        (0.9, HarmonicAttractive::new(0.0).unwrap()),
        (0.86, HarmonicAttractive::new(2e-3).unwrap()),
    ] {
        let (p, b) = minimised(64, phi, 2, &pot);
        let h = Hessian::at_minimum(&p, &b, &pot, 1e-12).unwrap();
        let m = h.moduli().unwrap();
        let spectral = Modes::dense(&h).unwrap().moduli;
        assert!(
            (spectral.shear - m.shear).abs() < 1e-8 * m.shear_affine,
            "{spectral:?} {m:?}"
        );
        assert!(
            (spectral.bulk - m.bulk).abs() < 1e-8 * m.bulk_affine,
            "{spectral:?} {m:?}"
        );

        let relaxed = |dg: f64, eps: f64| {
            let (mut q, mut c) = (p.clone(), b);
            if dg != 0.0 {
                affine_shear(&mut q, &mut c, dg).unwrap();
            }
            if eps != 0.0 {
                q.pos.iter_mut().for_each(|r| *r *= 1.0 + eps);
                c = LeesEdwards::at_strain(
                    c.lx() * (1.0 + eps),
                    c.ly() * (1.0 + eps),
                    0.0,
                    c.strain(),
                )
                .unwrap();
            }
            let mut land = Landscape::new(pot, q.max_diameter()).unwrap();
            minimise(&mut land, &mut q, &c, &tight()).unwrap();
            stress(&q, &c, &pot)
        };
        let dg = 1e-5;
        let g = (relaxed(dg, 0.0).0 - relaxed(-dg, 0.0).0) / (2.0 * dg);
        assert!(
            (g - m.shear).abs() < 2e-4 * m.shear_affine,
            "phi {phi}: dsigma/dgamma {g}, {m:?}"
        );
        assert!(
            m.shear < 0.8 * m.shear_affine,
            "phi {phi}: relaxation is significant: {m:?}"
        );
        // K = -A dp/dA with A -> A (1 + eps)^2.
        let k = -(relaxed(0.0, dg).1 - relaxed(0.0, -dg).1) / (4.0 * dg);
        assert!(
            (k - m.bulk).abs() < 2e-4 * m.bulk_affine,
            "phi {phi}: -A dp/dA {k}, {m:?}"
        );
    }
}

/// AQS of a small packing: between events the stress rises no faster than
/// the affine modulus allows and never falls by more than a few elastic
/// increments; each event ends an elastic branch along which the lowest
/// non-trivial eigenvalue of the Hessian goes toward zero: closing in on the
/// onset by bisection (10 halvings of the step) it lies far below its value
/// at the start of the branch and no higher than a whole step before. (A
/// smooth saddle-node has `lambda ~ (gamma_c - gamma)^(1/2)`; with harmonic
/// disks a contact that opens makes `V''` jump, so the last part of the
/// approach can be a jump instead.)
#[test]
fn aqs_is_elastic_between_events_and_events_follow_a_vanishing_mode() {
    let pot = HarmonicAttractive::new(0.0).unwrap();
    let (mut p, mut b) = random_packing(48, 0.9, 4, 0.0);
    let params = AqsParams {
        dgamma: 2e-4,
        strain: 0.12,
        transient: 0.02,
        minimise: tight(),
        ..AqsParams::default()
    };
    struct Step {
        drop: f64,
        sigma: f64,
        g_aff: f64,
        lowest: f64,
        event: bool,
        state: (Particles, LeesEdwards),
    }
    let mut steps: Vec<Step> = Vec::new();
    let out = aqs::run(&mut p, &mut b, &pot, &params, |pt, ev, q, c| {
        let h = Hessian::at_minimum(q, c, &pot, 1e-12).unwrap();
        steps.push(Step {
            sigma: pt.sigma,
            g_aff: h.affine_moduli().0,
            lowest: Modes::dense(&h).unwrap().lowest(),
            event: ev.is_some(),
            drop: ev.map_or(0.0, |e| e.stress_drop),
            state: (q.clone(), *c),
        });
    })
    .unwrap();
    assert!(out.events.len() >= 2, "events: {:?}", out.events);
    assert!(out.yield_stress.unwrap().mean > 0.0);
    let dg = params.dgamma;
    let mut branch_start = 0;
    let mut checked = 0;
    for k in 1..steps.len() {
        let ds = steps[k].sigma - steps[k - 1].sigma;
        let g = steps[k].g_aff.max(steps[k - 1].g_aff);
        if steps[k].event {
            // Long enough branches only (the lowest mode softens from a
            // generic value), and a few of them (each costs a bisection).
            if k - 1 > branch_start + 5 && checked < 3 && steps[k].drop > 0.0 {
                let (q, c) = &steps[k - 1].state;
                let (near, nb, width) = aqs::approach_event(q, c, &pot, &params, 10).unwrap();
                assert!(width < dg / 1000.0);
                let h = Hessian::at_minimum(&near, &nb, &pot, 1e-12).unwrap();
                let onset = Modes::dense(&h).unwrap().lowest();
                let (before, start) = (steps[k - 1].lowest, steps[branch_start].lowest);
                assert!(
                    onset < 0.25 * start && onset <= before && onset > 0.0,
                    "event at step {k}: lowest eigenvalue {onset:e} at the onset, {before:e} a step before, {start:e} at the branch start"
                );
                checked += 1;
            }
            branch_start = k;
        } else {
            assert!(
                ds <= 1.05 * g * dg,
                "step {k}: rise {ds:e} above G_affine dgamma {:e}",
                g * dg
            );
            assert!(
                ds >= -5.0 * g * dg,
                "step {k}: drop {ds:e} without an event"
            );
        }
    }
    assert!(checked >= 1, "no event after a long elastic branch");
}

/// Bad input gets a typed error naming the field and the value.
#[test]
fn bad_input_is_refused_clearly() {
    let pot = HarmonicAttractive::new(0.0).unwrap();
    for dg in [0.0, -1e-4, f64::NAN, 0.5] {
        let (mut p, mut b) = random_packing(20, 0.9, 1, 0.0);
        let params = AqsParams {
            dgamma: dg,
            ..AqsParams::default()
        };
        let e = aqs::run(&mut p, &mut b, &pot, &params, |_, _, _, _| {}).unwrap_err();
        assert!(
            matches!(
                e,
                QuasistaticError::OutOfRange {
                    field: "aqs.dgamma",
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(e.to_string().contains("aqs.dgamma"), "{e}");
    }
    let (p, b) = random_packing(30, 0.9, 1, 0.0);
    let mut f = vec![Vec2::zeros(); p.len()];
    let want = Landscape::new(pot, 1.4)
        .unwrap()
        .forces(&p, &b, &mut f)
        .unwrap();
    match Hessian::at_minimum(&p, &b, &pot, 1e-10) {
        Err(QuasistaticError::NotMinimised {
            max_force,
            particle,
            tolerance,
        }) => {
            assert_eq!(max_force, want.max_force);
            assert_eq!(particle, want.max_force_particle);
            assert_eq!(tolerance, 1e-10);
            let msg = Hessian::at_minimum(&p, &b, &pot, 1e-10)
                .unwrap_err()
                .to_string();
            assert!(
                msg.contains("not at an energy minimum") && msg.contains("largest force"),
                "{msg}"
            );
        }
        other => panic!("{other:?}"),
    }
    let bad = MinimiseParams {
        force_tolerance: 0.0,
        ..MinimiseParams::default()
    };
    let (mut p, b) = random_packing(20, 0.9, 1, 0.0);
    let mut land = Landscape::new(pot, 1.4).unwrap();
    assert!(matches!(
        minimise(&mut land, &mut p, &b, &bad),
        Err(QuasistaticError::OutOfRange {
            field: "minimise.force_tolerance",
            ..
        })
    ));
    // A limit too low to converge says how far it got.
    let few = MinimiseParams {
        max_iterations: 3,
        ..MinimiseParams::default()
    };
    let e = minimise(&mut land, &mut p, &b, &few).unwrap_err();
    assert!(
        matches!(e, QuasistaticError::NotConverged { iterations: 3, .. }),
        "{e:?}"
    );
}

/// Near jamming a minimised packing has rattlers: after their removal every
/// network disk has at least three contacts within the network, the
/// network's `z` is above the packing's, and the density of states is
/// normalised over the positive modes.
#[test]
fn rattlers_are_removed_and_the_density_of_states_is_normalised() {
    let pot = HarmonicAttractive::new(0.0).unwrap();
    // The first of a few packings with rattlers (a few per cent of the
    // disks are, on average).
    let (p, h, net) = (1..20)
        .find_map(|seed| {
            let (p, b) = minimised(100, 0.85, seed, &pot);
            let h = Hessian::at_minimum(&p, &b, &pot, 1e-12).unwrap();
            let net = h.network();
            (net.rattlers > 0).then_some((p, h, net))
        })
        .expect("rattlers in one of 19 packings at phi = 0.85");
    assert_eq!(net.mobile + net.rattlers, p.len());
    let mut contacts = vec![0usize; p.len()];
    for q in h.pairs() {
        if net.index[q.i] != usize::MAX && net.index[q.j] != usize::MAX {
            contacts[q.i] += 1;
            contacts[q.j] += 1;
        }
    }
    for i in 0..p.len() {
        if net.index[i] != usize::MAX {
            assert!(contacts[i] >= 3, "disk {i}: {} contacts", contacts[i]);
        }
    }
    let z_all = 2.0 * h.pairs().len() as f64 / p.len() as f64;
    assert!(net.z > z_all, "network z {} vs all {z_all}", net.z);
    let modes = Modes::dense(&h).unwrap();
    let dos = modes.density_of_states(25);
    let dw = dos[1].0 - dos[0].0;
    let total: f64 = dos.iter().map(|(_, d)| d * dw).sum();
    assert!((total - 1.0).abs() < 1e-12, "sum D d_omega = {total}");
    let m = h.moduli().unwrap();
    assert_eq!(m.rattlers, net.rattlers);
}

/// The sparse shift-invert Lanczos finds the lowest modes of the dense
/// eigen-decomposition (the oracle): the same eigenvalues to 1e-9 and the
/// same participation ratios, at u = 0 and in an attractive packing; bad
/// mode counts are refused.
#[test]
fn lanczos_gives_the_lowest_modes_of_the_dense_decomposition() {
    use rheodisk_quasistatic::LowModes;
    for (u, phi, seed) in [(0.0, 0.88, 7), (2e-3, 0.86, 8)] {
        let pot = HarmonicAttractive::new(u).unwrap();
        let (p, b) = minimised(200, phi, seed, &pot);
        let h = Hessian::at_minimum(&p, &b, &pot, 1e-12).unwrap();
        let dense = Modes::dense(&h).unwrap();
        let k = 8;
        let low = LowModes::lanczos(&h, k).unwrap();
        assert_eq!(low.eigenvalues.len(), k);
        for i in 0..k {
            let (a, e) = (low.eigenvalues[i], dense.eigenvalues[i]);
            assert!(
                (a - e).abs() <= 1e-9 * e.abs().max(1e-6),
                "u {u}: mode {i}: Lanczos {a} against dense {e}"
            );
            // Close eigenvalues mix their vectors: compare participation
            // only for well separated modes.
            let gap = (dense.eigenvalues[i + 1] - e).min(if i > 0 {
                e - dense.eigenvalues[i - 1]
            } else {
                f64::INFINITY
            });
            if gap > 1e-3 * e {
                let (pa, pe) = (low.participation[i], dense.participation[i]);
                assert!(
                    (pa - pe).abs() < 1e-6,
                    "u {u}: mode {i}: participation {pa} against {pe}"
                );
            }
        }
        assert!(low.residuals.iter().all(|&r| r < 1e-10));
        let dof = 2 * h.network().mobile;
        assert!(matches!(
            LowModes::lanczos(&h, 0),
            Err(QuasistaticError::OutOfRange {
                field: "modes.lowest",
                ..
            })
        ));
        assert!(LowModes::lanczos(&h, dof - 1).is_err());
    }
}
