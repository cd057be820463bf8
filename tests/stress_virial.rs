//! The pair loop's stress against an independent slow O(N^2) virial, and the
//! sign convention `sigma = -P_xy`.
//!
//! The slow twin loops over all pairs and all nine images of the sheared
//! lattice (images of `j` at `r_j + m (L_x, 0) + n (strain L_y, L_y)`, moving
//! with `v_j + n gammadot L_y x_hat`), computes the force of PHYSICS.md from
//! its formula, the damping from *lab-frame* velocities
//! `v = c + gammadot y x_hat`, and sums `W_ab = sum_pairs r_ij,a F_ij,b`.
//! It shares nothing with the engine but the particle arrays.

use crate::common;

use common::{Lattice, ich_pair, random_disks, random_velocities, rng};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use rand::RngExt;
use rheodisk::integrate::forces::pair_forces;
use rheodisk::{
    Boundary, FullRangeDamping, HarmonicAttractive, LeesEdwards, NeighbourList, OverlapDamping,
    PairDamping, PairPotential, PairSums, Particles, Sample, Snapshot, Vec2,
};

/// Sums of the slow twin. Virials as full 2x2 `[[xx, xy], [yx, yy]]`.
#[derive(Debug, Default)]
struct Slow {
    force: Vec<Vec2>,
    energy: f64,
    wc: [[f64; 2]; 2],
    wd: [[f64; 2]; 2],
    /// `sum_pairs |r_ij| |F_ij|`: the scale for round-off.
    scale: f64,
    dissipation: f64,
    interacting: u64,
    overlapping: u64,
}

fn outer(r: Vec2, f: Vec2) -> [[f64; 2]; 2] {
    [[r.x * f.x, r.x * f.y], [r.y * f.x, r.y * f.y]]
}

fn add(w: &mut [[f64; 2]; 2], o: [[f64; 2]; 2]) {
    for a in 0..2 {
        for b in 0..2 {
            w[a][b] += o[a][b];
        }
    }
}

/// The slow virial. `damp_shell`: damping over the whole range instead of
/// only while overlapping.
fn slow_virial(p: &Particles, lattice: &Lattice, u: f64, b: f64, damp_shell: bool) -> Slow {
    let n = p.len();
    let mut s = Slow {
        force: vec![Vec2::zeros(); n],
        ..Slow::default()
    };
    let lab = |i: usize| p.vel[i] + Vec2::new(lattice.rate * p.pos[i].y, 0.0);
    for i in 0..n {
        for j in i + 1..n {
            let d = 0.5 * (p.diameter[i] + p.diameter[j]);
            let range = (1.0 + 2.0 * u) * d;
            for (dr, row) in lattice.images_within(p.pos[i], p.pos[j], range) {
                let r = dr.norm();
                let e = dr / r;
                let (energy, f) = ich_pair(r, d, u);
                let fc = e * f;
                // The image in row `row` moves with v_j + row gammadot L_y x_hat.
                let vj = lab(j) + Vec2::new(row as f64 * lattice.rate * lattice.ly, 0.0);
                let damped = r < d || damp_shell;
                let w = (lab(i) - vj).dot(&e);
                let fd = if damped { e * (-b * w) } else { Vec2::zeros() };
                s.force[i] += fc + fd;
                s.force[j] -= fc + fd;
                s.energy += energy;
                add(&mut s.wc, outer(dr, fc));
                add(&mut s.wd, outer(dr, fd));
                s.scale += r * (fc + fd).norm();
                if damped {
                    s.dissipation += b * w * w;
                }
                s.interacting += 1;
                s.overlapping += u64::from(r < d);
            }
        }
    }
    s
}

fn engine<D: PairDamping>(
    p: &Particles,
    boundary: &LeesEdwards,
    u: f64,
    damping: D,
) -> (PairSums, Vec<Vec2>) {
    let pot = HarmonicAttractive::new(u).unwrap();
    let mut nlist = NeighbourList::new(pot.range(1.4), 0.25).unwrap();
    nlist
        .build(&p.pos, &p.diameter, boundary, |d| pot.range(d))
        .unwrap();
    let mut force = vec![Vec2::zeros(); p.len()];
    let sums = pair_forces(p, &nlist, &pot, &damping, boundary, &mut force);
    (sums, force)
}

fn snapshot_sample(p: &Particles, b: &LeesEdwards, sums: &PairSums) -> Sample {
    Sample::from_snapshot(&Snapshot {
        step: 0,
        time: 0.0,
        strain: b.strain(),
        shear_rate: b.shear_rate(),
        box_lengths: (b.lx(), b.ly()),
        flow_range: (0.0, b.ly()),
        walls: None,
        particles: p,
        force: &[],
        sums,
        pairs: &(),
        ledger: None,
    })
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[allow(clippy::too_many_arguments)]
fn check_random_configuration(
    n: usize,
    phi: f64,
    u: f64,
    strain: f64,
    rate: f64,
    speed: f64,
    damp_shell: bool,
    seed: u64,
) -> Result<(), TestCaseError> {
    let mut r = rng(seed);
    let aspect = r.random_range(0.7..1.4);
    let (mut p, lx, ly) = random_disks(&mut r, n, phi, aspect);
    p.vel = random_velocities(&mut r, n, speed);
    p.mass = (0..n).map(|_| r.random_range(0.5..2.0)).collect();
    let b = LeesEdwards::at_strain(lx, ly, rate, strain).unwrap();
    let lattice = Lattice {
        lx,
        ly,
        strain,
        rate,
    };
    let bd = 2.0;
    let (sums, force) = if damp_shell {
        engine(&p, &b, u, FullRangeDamping { b: bd })
    } else {
        engine(&p, &b, u, OverlapDamping { b: bd })
    };
    let slow = slow_virial(&p, &lattice, u, bd, damp_shell);
    let tol = 1e-12 * slow.scale.max(1e-300);
    prop_assert_eq!(sums.interacting, slow.interacting);
    prop_assert_eq!(sums.overlapping, slow.overlapping);
    // The slow virial is symmetric (central forces): W_xy = W_yx.
    prop_assert!(close(slow.wc[0][1], slow.wc[1][0], tol));
    prop_assert!(close(slow.wd[0][1], slow.wd[1][0], tol));
    for (name, got, want) in [
        ("Wc_xx", sums.virial_conservative[0], slow.wc[0][0]),
        ("Wc_yy", sums.virial_conservative[1], slow.wc[1][1]),
        ("Wc_xy", sums.virial_conservative[2], slow.wc[0][1]),
        ("Wd_xx", sums.virial_dissipative[0], slow.wd[0][0]),
        ("Wd_yy", sums.virial_dissipative[1], slow.wd[1][1]),
        ("Wd_xy", sums.virial_dissipative[2], slow.wd[0][1]),
    ] {
        prop_assert!(
            close(got, want, tol),
            "{}: engine {} slow {} (tol {:e})",
            name,
            got,
            want,
            tol
        );
    }
    let e_scale: f64 = slow.scale.max(1.0);
    prop_assert!(
        close(sums.energy, slow.energy, 1e-12 * e_scale),
        "energy {} vs {}",
        sums.energy,
        slow.energy
    );
    prop_assert!(
        close(
            sums.dissipation,
            slow.dissipation,
            1e-12 * slow.dissipation.max(1e-300)
        ),
        "dissipation {} vs {}",
        sums.dissipation,
        slow.dissipation
    );
    let f_scale = force
        .iter()
        .map(|f| f.norm())
        .fold(0.0, f64::max)
        .max(1e-300);
    for i in 0..n {
        prop_assert!(
            (force[i] - slow.force[i]).norm() <= 1e-12 * f_scale,
            "force on {}",
            i
        );
    }

    // sigma = -P_xy with P = (1/A)[sum m c c + W], peculiar velocities.
    let area = lx * ly;
    let kin_xy: f64 = (0..n).map(|i| p.mass[i] * p.vel[i].x * p.vel[i].y).sum();
    let kin_tr: f64 = (0..n).map(|i| p.mass[i] * p.vel[i].norm_squared()).sum();
    let s = snapshot_sample(&p, &b, &sums);
    let st = tol / area + 1e-15 * kin_tr / area;
    let want_kin = -kin_xy / area;
    let want_c = -slow.wc[0][1] / area;
    let want_d = -slow.wd[0][1] / area;
    prop_assert!(close(s.sigma_kinetic, want_kin, st));
    prop_assert!(close(s.sigma_conservative, want_c, st));
    prop_assert!(close(s.sigma_dissipative, want_d, st));
    prop_assert!(
        close(s.sigma, want_kin + want_c + want_d, st),
        "sigma {} vs {}",
        s.sigma,
        want_kin + want_c + want_d
    );
    let want_p =
        0.5 * (kin_tr + slow.wc[0][0] + slow.wc[1][1] + slow.wd[0][0] + slow.wd[1][1]) / area;
    prop_assert!(close(s.pressure, want_p, st));
    prop_assert!(close(s.pressure_kinetic, 0.5 * kin_tr / area, st));
    prop_assert!(close(s.z, 2.0 * slow.interacting as f64 / n as f64, 1e-15));
    prop_assert!(close(
        s.z_contact,
        2.0 * slow.overlapping as f64 / n as f64,
        1e-15
    ));
    prop_assert!(close(
        s.power_in,
        s.sigma * rate * area,
        1e-15 * (s.sigma * rate * area).abs()
    ));
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 200,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x57_2e55),
        ..ProptestConfig::default()
    })]

    /// Random sheared configurations with random velocities and masses.
    #[test]
    fn pair_virial_equals_slow_virial(
        n in 50usize..300,
        phi in 0.6..0.95f64,
        u in prop_oneof![Just(0.0), Just(2e-4), Just(5e-3), Just(5e-2)],
        strain in prop_oneof![-50.0..50.0f64, -1.0..1.0f64],
        rate in prop_oneof![1e-4..1.0f64, -1.0..-1e-4f64],
        speed in prop_oneof![Just(0.0), 1e-3..0.5f64],
        damp_shell in any::<bool>(),
        seed in any::<u64>(),
    ) {
        check_random_configuration(n, phi, u, strain, rate, speed, damp_shell, seed)?;
    }
}

/// Two disks of diameter 1 at distance 0.9 in a 10 x 10 box, `i` at `ri`,
/// `j` at `ri - dir * 0.9` (wrapped). Returns the sample.
fn two_disks(ri: Vec2, dir: Vec2, strain: f64, rate: f64, vel: [Vec2; 2]) -> (Sample, PairSums) {
    let b = LeesEdwards::at_strain(10.0, 10.0, rate, strain).unwrap();
    let mut ri = ri;
    let mut rj = ri - dir.normalize() * 0.9;
    b.wrap(&mut ri);
    b.wrap(&mut rj);
    let mut p = Particles::at_rest(vec![ri, rj], vec![1.0, 1.0]);
    p.vel = vel.to_vec();
    let (sums, _) = engine(&p, &b, 2e-4, OverlapDamping { b: 2.0 });
    assert_eq!((sums.interacting, sums.overlapping), (1, 1));
    (snapshot_sample(&p, &b, &sums), sums)
}

/// The sign of `sigma = -P_xy`, by hand.
///
/// Two disks of diameter 1 overlap at `r = 0.9` along the diagonal `x = y`,
/// at rest and without shear: the contact is compressed, so the force is
/// repulsive, `|F| = 2 (1 - 0.9) = 0.2` along `r_ij`. With
/// `r_ij = -(a, a)`, `a = 0.9 / sqrt 2`, the force on `i` is
/// `-0.2 (1, 1) / sqrt 2` and `W_xy = r_x F_y = +0.09`: a compressed contact
/// along `x = y` pushes with positive `P_xy = 0.09 / 100`, so
/// `sigma = -P_xy = -9e-4 < 0`. (Shear `v_x = gammadot y` compresses along
/// `x = -y`; a contact compressed along that axis gives `sigma > 0`, the
/// stress that resists the flow. Both are checked, and again with the pair
/// straddling the sheared boundary.)
#[test]
fn sign_of_sigma_two_disks_by_hand() {
    let rest = [Vec2::zeros(); 2];
    let (s, sums) = two_disks(Vec2::new(5.0, 5.0), Vec2::new(-1.0, -1.0), 0.0, 0.0, rest);
    assert!((sums.virial_conservative[2] - 0.09).abs() < 1e-15);
    assert!((s.sigma - -9e-4).abs() < 1e-17, "sigma {}", s.sigma);
    assert!((s.sigma_conservative - -9e-4).abs() < 1e-17);
    assert_eq!((s.sigma_kinetic, s.sigma_dissipative), (0.0, 0.0));
    // Repulsion gives positive pressure: P_xx = P_yy = 0.09 / 100.
    assert!((s.pressure - 9e-4).abs() < 1e-17, "pressure {}", s.pressure);

    // Along x = -y (the compressional axis of the shear flow): sigma > 0.
    let (s, _) = two_disks(Vec2::new(5.0, 5.0), Vec2::new(1.0, -1.0), 0.0, 0.0, rest);
    assert!((s.sigma - 9e-4).abs() < 1e-17, "sigma {}", s.sigma);

    // The x = y pair straddling the top edge through the image shifted by
    // the offset 3.7 (strain 0.37): same stress.
    let (s, _) = two_disks(Vec2::new(2.0, 9.9), Vec2::new(-1.0, -1.0), 0.37, 0.0, rest);
    assert!(
        (s.sigma - -9e-4).abs() < 1e-16,
        "sigma across the boundary {}",
        s.sigma
    );
    let (s, _) = two_disks(
        Vec2::new(0.05, 0.05),
        Vec2::new(1.0, 1.0),
        -13.61,
        0.0,
        rest,
    );
    assert!(
        (s.sigma - -9e-4).abs() < 1e-16,
        "sigma across the corner {}",
        s.sigma
    );
}

/// Damping in pure affine shear (zero peculiar velocities) always resists
/// the flow: the lab relative velocity of an overlapping pair is
/// `gammadot dy x_hat`, its normal part `w = gammadot dx dy / r`, the force on
/// `i` is `-b w r_hat`, so `W_xy = -b gammadot (dx dy)^2 / r^2` and
/// `sigma_d = b gammadot sum (dx dy / r)^2 / A`, of the sign of `gammadot`.
/// The power balance at
/// that instant is exact: `sigma_d gammadot A = sum b w^2`.
#[test]
fn damping_stress_in_affine_shear() {
    // Two disks along x = y, i above j, rate 0.01: w = gammadot a^2 / r.
    let rate = 0.01;
    let (s, sums) = two_disks(
        Vec2::new(5.0, 5.0),
        Vec2::new(1.0, 1.0),
        0.0,
        rate,
        [Vec2::zeros(); 2],
    );
    let a2 = 0.81 / 2.0;
    let want = 2.0 * rate * a2 * a2 / 0.81 / 100.0;
    assert!(
        (s.sigma_dissipative - want).abs() < 1e-13 * want,
        "{} vs {want}",
        s.sigma_dissipative
    );
    assert!(s.sigma_dissipative > 0.0);
    assert!((sums.dissipation - want * rate * 100.0).abs() < 1e-13 * sums.dissipation);
    // The same pair straddling the sheared boundary: it feels the image
    // velocity gammadot L_y, and nothing changes.
    let (s2, _) = two_disks(
        Vec2::new(3.0, 0.2),
        Vec2::new(1.0, 1.0),
        0.77,
        rate,
        [Vec2::zeros(); 2],
    );
    assert!(
        (s2.sigma_dissipative - want).abs() < 1e-13 * want,
        "{} vs {want}",
        s2.sigma_dissipative
    );

    // Random dense configurations, both shear directions.
    for seed in 0..6 {
        let mut r = rng(seed);
        let (p, lx, ly) = random_disks(&mut r, 200, 0.85, 1.0);
        let rate = if seed % 2 == 0 { 0.03 } else { -0.03 };
        let b = LeesEdwards::at_strain(lx, ly, rate, r.random_range(-20.0..20.0)).unwrap();
        let (sums, _) = engine(&p, &b, 5e-3, OverlapDamping { b: 2.0 });
        let s = snapshot_sample(&p, &b, &sums);
        // The stress follows the sign of the rate: it always resists the flow.
        assert!(
            s.sigma_dissipative * rate > 0.0,
            "sigma_d {} at rate {rate}",
            s.sigma_dissipative
        );
        let balance = s.sigma_dissipative * rate * lx * ly;
        assert!(
            (balance - sums.dissipation).abs() < 1e-12 * sums.dissipation,
            "power in {balance} vs dissipated {}",
            sums.dissipation
        );
    }
}
