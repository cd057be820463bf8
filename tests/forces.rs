//! Whole-stack force properties on small sheared configurations:
//! (a) force = -grad E by perturbing one coordinate and differencing the
//! total energy; (b) forces sum to zero, with damping and velocities in a
//! sheared box; (c) total peculiar momentum conserved in an unthermostatted
//! sheared run; (d) the integrator's vectorised kernel equals the plain loop.

use crate::common;

use common::{random_disks, random_velocities, rng};
use rand::RngExt;
use rheodisk::integrate::Integrator;
use rheodisk::integrate::forces::pair_forces;
use rheodisk::{
    Boundary, FullRangeDamping, HarmonicAttractive, Hertzian, LeesEdwards, NeighbourList,
    NoDamping, OverlapDamping, PairDamping, PairPotential, Particles, Scheme, State, Vec2,
};

fn list_for<P: PairPotential>(p: &Particles, b: &LeesEdwards, pot: &P, skin: f64) -> NeighbourList {
    let mut nlist = NeighbourList::new(pot.range(1.4), skin).unwrap();
    nlist
        .build(&p.pos, &p.diameter, b, |d| pot.range(d))
        .unwrap();
    nlist
}

// ---------------------------------------------------------------------------
// (a) force = -grad E, whole stack.

/// Perturbs every coordinate of every disk by `+-h`, differences the total
/// energy `PairSums.energy` (conservative only: no damping, zero velocities,
/// rate 0, but a sheared offset) and compares with the force. Disks with a
/// pair within `8h` of a kink are skipped. Returns (checked, skipped).
fn check_gradient<P: PairPotential>(
    pot: P,
    n: usize,
    phi: f64,
    strain: f64,
    seed: u64,
) -> (usize, usize) {
    let mut r = rng(seed);
    let (mut p, lx, ly) = random_disks(&mut r, n, phi, 1.0);
    let b = LeesEdwards::at_strain(lx, ly, 0.0, strain).unwrap();
    let skin = 0.3;
    let nlist = list_for(&p, &b, &pot, skin);
    let mut force = vec![Vec2::zeros(); n];
    let sums = pair_forces(&p, &nlist, &pot, &NoDamping, &b, &mut force);
    assert!(sums.interacting > n as u64 / 2, "too few pairs: {sums:?}");
    let energy = |p: &Particles| {
        let mut f = vec![Vec2::zeros(); n];
        pair_forces(p, &nlist, &pot, &NoDamping, &b, &mut f).energy
    };
    let h = 1e-6;
    let (mut checked, mut skipped) = (0, 0);
    let mut boundary_pairs = 0;
    for i in 0..n {
        // Distances of i's pairs, to stay away from kinks.
        let near_kink = (0..n).filter(|&j| j != i).any(|j| {
            let d = 0.5 * (p.diameter[i] + p.diameter[j]);
            let dist = b.min_image(p.pos[i] - p.pos[j]).norm();
            pot.kinks(d).iter().any(|k| (dist - k).abs() < 8.0 * h)
        });
        if near_kink {
            skipped += 1;
            continue;
        }
        boundary_pairs += (0..n)
            .filter(|&j| {
                let raw = p.pos[i] - p.pos[j];
                let dr = b.min_image(raw);
                j != i
                    && dr.norm() < pot.range(0.5 * (p.diameter[i] + p.diameter[j]))
                    && (dr - raw).norm() > 1.0
            })
            .count();
        for axis in 0..2 {
            let orig = p.pos[i];
            let mut plus = orig;
            plus[axis] += h;
            b.wrap(&mut plus);
            let mut minus = orig;
            minus[axis] -= h;
            b.wrap(&mut minus);
            p.pos[i] = plus;
            let e_plus = energy(&p);
            p.pos[i] = minus;
            let e_minus = energy(&p);
            p.pos[i] = orig;
            let numeric = -(e_plus - e_minus) / (2.0 * h);
            // Round-off of the total energy over 2h, plus a relative part
            // for the truncation error of Hertz's non-quadratic energy.
            let tol =
                1e-6 * force[i][axis].abs() + 64.0 * f64::EPSILON * sums.energy.abs().max(1e-3) / h;
            assert!(
                (force[i][axis] - numeric).abs() <= tol,
                "{pot:?}, disk {i}, axis {axis}: force {} vs -dE/dx {numeric} (tol {tol:e})",
                force[i][axis]
            );
            checked += 1;
        }
    }
    assert!(
        boundary_pairs > 0,
        "no pair across the boundary was checked"
    );
    (checked, skipped)
}

#[test]
fn whole_stack_force_is_minus_energy_gradient() {
    let mut total = 0;
    for (k, strain) in [0.0, 0.3, -0.77, 12.41, 49.5].into_iter().enumerate() {
        let seed = 100 + k as u64;
        for u in [0.0, 2e-4, 5e-3, 5e-2] {
            let (checked, skipped) =
                check_gradient(HarmonicAttractive::new(u).unwrap(), 60, 0.88, strain, seed);
            assert!(
                checked >= 100,
                "u {u}: {checked} checked, {skipped} skipped"
            );
            total += checked;
        }
        let (checked, _) = check_gradient(Hertzian::new(1.0).unwrap(), 60, 0.88, strain, seed);
        assert!(checked >= 100);
        total += checked;
    }
    assert!(total > 2000);
}

/// The check is not vacuous: a force evaluated in a box with a different
/// shear offset than the energy disagrees with the energy's gradient.
#[test]
fn gradient_check_detects_a_wrong_offset() {
    let pot = HarmonicAttractive::new(5e-3).unwrap();
    let mut r = rng(7);
    let (mut p, lx, ly) = random_disks(&mut r, 60, 0.88, 1.0);
    let b = LeesEdwards::at_strain(lx, ly, 0.0, 0.3).unwrap();
    let wrong = LeesEdwards::at_strain(lx, ly, 0.0, 0.3 + 0.05 / ly).unwrap();
    let nlist = list_for(&p, &b, &pot, 0.5);
    let mut force = vec![Vec2::zeros(); p.len()];
    pair_forces(&p, &nlist, &pot, &NoDamping, &wrong, &mut force);
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for i in 0..p.len() {
        let orig = p.pos[i];
        let mut f = vec![Vec2::zeros(); p.len()];
        p.pos[i].y = orig.y + h;
        let ep = pair_forces(&p, &nlist, &pot, &NoDamping, &b, &mut f).energy;
        p.pos[i].y = orig.y - h;
        let em = pair_forces(&p, &nlist, &pot, &NoDamping, &b, &mut f).energy;
        p.pos[i] = orig;
        worst = worst.max((force[i].y + (ep - em) / (2.0 * h)).abs());
    }
    assert!(worst > 1e-3, "a wrong offset went unnoticed: {worst}");
}

// ---------------------------------------------------------------------------
// (b) forces sum to zero.

fn check_sum_zero<D: PairDamping>(damping: D, seed: u64) {
    let mut r = rng(seed);
    let n = r.random_range(20..400);
    let phi = r.random_range(0.6..0.95);
    let (mut p, lx, ly) = random_disks(&mut r, n, phi, 1.0);
    p.vel = random_velocities(&mut r, n, 0.3);
    let rate = r.random_range(-0.5..0.5);
    let b = LeesEdwards::at_strain(lx, ly, rate, r.random_range(-50.0..50.0)).unwrap();
    let u = [0.0, 2e-4, 5e-2][seed as usize % 3];
    let pot = HarmonicAttractive::new(u).unwrap();
    let nlist = list_for(&p, &b, &pot, 0.2);
    let mut force = vec![Vec2::zeros(); n];
    let sums = pair_forces(&p, &nlist, &pot, &damping, &b, &mut force);
    assert!(sums.overlapping > 0);
    let total: Vec2 = force.iter().sum();
    let scale: f64 = force.iter().map(|f| f.norm()).sum();
    assert!(
        total.norm() <= 1e-14 * scale,
        "{damping:?} seed {seed}: sum of forces {total:?} (scale {scale})"
    );
}

#[test]
fn forces_sum_to_zero() {
    for seed in 0..20 {
        check_sum_zero(OverlapDamping { b: 2.0 }, seed);
        check_sum_zero(FullRangeDamping { b: 2.0 }, seed);
        check_sum_zero(NoDamping, seed);
    }
}

// ---------------------------------------------------------------------------
// (c) peculiar momentum in an unthermostatted sheared run.
//
// With Lees-Edwards boundaries the peculiar velocities obey
// `dc_i/dt = F_i/m_i - gammadot c_{y,i} x_hat` (PHYSICS.md). Summing over
// disks, the pair forces cancel (Newton's third law, damping included: it is
// a pair force too), so for the total peculiar momentum P = sum m_i c_i:
//   dP_y/dt = 0,   dP_x/dt = -gammadot P_y   (unit masses; in general
//   -gammadot sum m_i c_{y,i} = -gammadot P_y as well).
// P_y is constant, and if it starts at zero P_x stays constant too: zero
// stays zero. Crossing the sheared boundary changes the lab velocity by
// -+gammadot L_y but not the peculiar one, so wraps do not change P.
// (With P_y != 0, P_x drifts linearly: checked below.)

fn run_momentum<D: PairDamping>(
    damping: D,
    scheme: Scheme,
    steps: usize,
    uniform_vy: f64,
    seed: u64,
) -> (f64, Vec2, Vec2, f64) {
    let mut r = rng(seed);
    let n = 200;
    let (mut p, lx, ly) = random_disks(&mut r, n, 0.84, 1.0);
    p.vel = random_velocities(&mut r, n, 0.05);
    p.mass = (0..n).map(|_| r.random_range(0.5..2.0)).collect();
    // Remove the total momentum, then add a uniform vertical drift.
    let m_tot: f64 = p.mass.iter().sum();
    let mean = p.momentum() / m_tot;
    for c in &mut p.vel {
        *c -= mean;
        c.y += uniform_vy;
    }
    let p0 = p.momentum();
    let rate = 0.02;
    let pot = HarmonicAttractive::new(5e-3).unwrap();
    let boundary = LeesEdwards::at_strain(lx, ly, rate, 0.1).unwrap();
    let dt = 0.05;
    let state = State {
        particles: p,
        force: vec![],
        boundary,
        drive: Default::default(),
        step: 0,
        time: 0.0,
        ledger: None,
    };
    let mut integ = Integrator::new(pot, damping, scheme, dt, 0.3, state).unwrap();
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for _ in 0..steps {
        integ.step(false).unwrap();
        let s = integ.state();
        let p = &s.particles;
        // Expected: P_y constant, P_x = P_x0 - gammadot P_y t.
        let want = Vec2::new(p0.x - rate * p0.y * s.time, p0.y);
        worst = worst.max((p.momentum() - want).norm());
        scale = scale.max(
            p.vel
                .iter()
                .zip(&p.mass)
                .map(|(c, m)| m * c.norm())
                .sum::<f64>(),
        );
    }
    let s = integ.state();
    (worst, p0, s.particles.momentum(), scale)
}

#[test]
fn peculiar_momentum_conserved_under_shear() {
    for (name, scheme) in [
        ("velocity Verlet", Scheme::VelocityVerlet),
        ("implicit damping", Scheme::ImplicitDamping),
        ("pairwise split", Scheme::PairwiseSplit),
    ] {
        for damped in [false, true] {
            let (worst, p0, p1, scale) = if damped {
                run_momentum(OverlapDamping { b: 2.0 }, scheme, 3000, 0.0, 3)
            } else {
                run_momentum(NoDamping, scheme, 3000, 0.0, 3)
            };
            eprintln!(
                "{name}, damped {damped}: |P| from {:.1e} to {:.1e}, worst {worst:.1e}, sum m|c| {scale:.2}",
                p0.norm(),
                p1.norm()
            );
            assert!(p0.norm() < 1e-15);
            assert!(
                worst < 1e-12,
                "{name}, damped {damped}: |P| reached {worst:e}"
            );
        }
    }
}

/// A uniform drift `c_y = V` gives `P_x = -gammadot P_y t`: the
/// `-gammadot c_y` term of the peculiar equations of motion, summed.
#[test]
fn peculiar_momentum_with_vertical_drift() {
    for scheme in Scheme::ALL {
        let (worst, p0, p1, _) = run_momentum(OverlapDamping { b: 2.0 }, scheme, 1000, 0.01, 5);
        assert!(p0.y > 1.0);
        // After t = 50 at gammadot = 0.02, P_x = -P_y: a visible drift.
        assert!(
            (p1.x + p0.y).abs() < 1e-10 * p0.y,
            "{scheme:?}: {p1:?} vs {p0:?}"
        );
        assert!(worst < 1e-11 * p0.y, "{scheme:?}: deviation {worst:e}");
    }
}

// ---------------------------------------------------------------------------
// (d) The integrator's blocked, masked kernel gives the forces of the plain
// loop: random dense disks with velocities in a sheared box at an offset past
// half the box (pairs across every edge, in both attractive branches and in
// the skin), for each damping.

fn check_kernel_matches_plain_loop<D: PairDamping>(damping: D, seed: u64) {
    let mut r = rng(seed);
    let n = 3000;
    let (mut p, lx, ly) = random_disks(&mut r, n, 0.86, 1.0);
    p.vel = random_velocities(&mut r, n, 0.05);
    let pot = HarmonicAttractive::new(5e-3).unwrap();
    let boundary = LeesEdwards::at_strain(lx, ly, 0.01, 0.73).unwrap();
    let state = State {
        particles: p,
        force: vec![],
        boundary,
        drive: Default::default(),
        step: 1,
        time: 0.1,
        ledger: None,
    };
    let mut integ =
        Integrator::new(pot, damping, Scheme::VelocityVerlet, 0.05, 0.3, state).unwrap();
    integ.recompute_forces();
    let s = integ.state();
    let mut want = vec![Vec2::zeros(); n];
    let sums = pair_forces(
        &s.particles,
        integ.neighbour_list(),
        &pot,
        &damping,
        &s.boundary,
        &mut want,
    );
    assert!(sums.interacting > n as u64, "too few pairs: {sums:?}");
    let scale = want.iter().map(|f| f.norm()).fold(0.0, f64::max);
    assert!(scale > 0.0);
    for (i, (got, want)) in s.force.iter().zip(&want).enumerate() {
        assert!(
            (got - want).norm() <= 1e-12 * scale,
            "disk {i}: kernel {got:?}, plain loop {want:?}"
        );
    }
}

#[test]
fn vectorised_kernel_matches_the_plain_loop() {
    check_kernel_matches_plain_loop(OverlapDamping { b: 2.0 }, 21);
    check_kernel_matches_plain_loop(FullRangeDamping { b: 0.7 }, 22);
    check_kernel_matches_plain_loop(NoDamping, 23);
}
