//! The neighbour list against its slow twin: a brute-force search over all
//! pairs and all nine images of the sheared lattice, written from the lattice
//! vectors with the *unwrapped* strain (so it does not share the engine's
//! minimum-image routine or its wrapped offset). Random configurations at
//! random strains (up to 50, offsets on both sides of the wrap), both the
//! all-pairs and the cell path of the builder, disks on the box edges, too
//! small boxes, and the rebuild criterion of a running sheared integrator.

use crate::common;

use std::collections::BTreeSet;

use common::{Lattice, random_disks, random_velocities, rng};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use rand::RngExt;
use rheodisk::integrate::{IntegrateError, Integrator};
use rheodisk::neighbour::NeighbourError;
use rheodisk::{
    Boundary, HarmonicAttractive, LeesEdwards, NeighbourList, NoDamping, OverlapDamping,
    PairPotential, Particles, Scheme, State, Vec2,
};

type Pairs = BTreeSet<(usize, usize)>;

/// All pairs `i < j` with some image closer than `cutoff(d_ij) + skin`.
/// Also asserts that no pair has two such images (the premise of a unique
/// minimum image).
fn brute_force(
    pos: &[Vec2],
    diam: &[f64],
    lattice: &Lattice,
    cutoff: impl Fn(f64) -> f64,
    skin: f64,
) -> Pairs {
    let mut out = Pairs::new();
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let d_ij = 0.5 * (diam[i] + diam[j]);
            let images = lattice.images_within(pos[i], pos[j], cutoff(d_ij) + skin);
            assert!(
                images.len() <= 1,
                "pair ({i}, {j}) has {} images in range",
                images.len()
            );
            if !images.is_empty() {
                out.insert((i, j));
            }
        }
    }
    out
}

fn listed(nlist: &NeighbourList) -> Pairs {
    as_set(nlist.pairs().collect())
}

/// The list's active pairs as a set, checked for duplicates and order.
fn active(nlist: &NeighbourList) -> Pairs {
    let v: Vec<(usize, usize)> = nlist.active_pairs().collect();
    assert!(v.is_sorted(), "active pairs out of list order");
    as_set(v)
}

fn as_set(v: Vec<(usize, usize)>) -> Pairs {
    let set: Pairs = v.iter().copied().collect();
    assert_eq!(set.len(), v.len(), "a pair is listed twice");
    assert!(v.iter().all(|&(i, j)| i < j), "pairs must have i < j");
    set
}

const ACTIVE_FRACTION: f64 = 0.37;

/// Builds the list and compares its candidates (within `cutoff + skin`) and
/// its active pairs (within `cutoff + 0.37 skin`, a fraction that puts no
/// test disk exactly on the active range) with the brute force, as sets.
fn check_list(
    pos: &[Vec2],
    diam: &[f64],
    boundary: &LeesEdwards,
    u: f64,
    skin: f64,
) -> Result<usize, String> {
    let pot = HarmonicAttractive::new(u).unwrap();
    let max_d = diam.iter().cloned().fold(0.0, f64::max);
    let mut nlist = NeighbourList::new(pot.range(max_d), skin).unwrap();
    nlist.set_active_skin(ACTIVE_FRACTION * skin).unwrap();
    nlist
        .build(pos, diam, boundary, |d| pot.range(d))
        .map_err(|e| e.to_string())?;
    let lattice = Lattice {
        lx: boundary.lx(),
        ly: boundary.ly(),
        strain: boundary.strain(),
        rate: boundary.shear_rate(),
    };
    compare(pos, diam, boundary, &lattice, u, skin, listed(&nlist))?;
    let got = compare(
        pos,
        diam,
        boundary,
        &lattice,
        u,
        ACTIVE_FRACTION * skin,
        active(&nlist),
    )?;
    Ok(got)
}

/// Compares `got` with the brute-force pairs within `cutoff + skin`.
fn compare(
    pos: &[Vec2],
    diam: &[f64],
    boundary: &LeesEdwards,
    lattice: &Lattice,
    u: f64,
    skin: f64,
    got: Pairs,
) -> Result<usize, String> {
    let pot = HarmonicAttractive::new(u).unwrap();
    let want = brute_force(pos, diam, lattice, |d| pot.range(d), skin);
    if want != got {
        let missing: Vec<_> = want.difference(&got).take(5).collect();
        let extra: Vec<_> = got.difference(&want).take(5).collect();
        let describe = |&&(i, j): &&(usize, usize)| {
            let (dr, n) = lattice.nearest(pos[i], pos[j]);
            let rc = pot.range(0.5 * (diam[i] + diam[j])) + skin;
            format!("({i},{j}) r = {} (n = {n}) list range {rc}", dr.norm())
        };
        return Err(format!(
            "N = {}, box {} x {}, strain {}, offset {}, skin {skin}, u {u}: \
             {} pairs listed, {} expected; missing {:?}; extra {:?}",
            pos.len(),
            lattice.lx,
            lattice.ly,
            boundary.strain(),
            boundary.offset(),
            got.len(),
            want.len(),
            missing.iter().map(describe).collect::<Vec<_>>(),
            extra.iter().map(describe).collect::<Vec<_>>(),
        ));
    }
    Ok(got.len())
}

fn config(cases: u32, seed: u64) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(seed),
        ..ProptestConfig::default()
    }
}

/// How the strain is drawn: anywhere in `[-50, 50]`, or within `1e-9` of a
/// wrap of the offset (`strain L_y = (k + 1/2) L_x`).
#[derive(Debug, Clone, Copy)]
enum StrainDraw {
    Uniform(f64),
    NearWrap { k: i32, eps: f64 },
}

fn strain_draw() -> impl Strategy<Value = StrainDraw> {
    prop_oneof![
        3 => (-50.0..50.0f64).prop_map(StrainDraw::Uniform),
        1 => (-0.1..0.1f64).prop_map(StrainDraw::Uniform),
        2 => ((-30i32..30), (-1e-9..1e-9f64)).prop_map(|(k, eps)| StrainDraw::NearWrap { k, eps }),
    ]
}

proptest! {
    #![proptest_config(config(120, 0x5eed_0001))]

    #[test]
    fn list_equals_brute_force(
        n in prop_oneof![2usize..12, 12usize..300, 300usize..3000],
        phi in 0.02..0.9f64,
        aspect in 0.5..2.0f64,
        skin in 0.02..1.0f64,
        u in prop_oneof![Just(0.0), 0.0..0.05f64],
        strain in strain_draw(),
        margin in 1.0001..1.5f64,
        seed in any::<u64>(),
    ) {
        let mut r = rng(seed);
        let (mut p, mut lx, mut ly) = random_disks(&mut r, n, phi, aspect);
        // Keep the list range below half the shorter side: dilute the box if needed.
        let list_range = (1.0 + 2.0 * u) * 1.4 + skin;
        let scale = (2.0 * list_range * margin / lx.min(ly)).max(1.0);
        lx *= scale;
        ly *= scale;
        for q in &mut p.pos {
            *q *= scale;
            // Scaling can round onto the upper edge.
            if q.x >= lx { q.x = 0.0; }
            if q.y >= ly { q.y = 0.0; }
        }
        let strain = match strain {
            StrainDraw::Uniform(s) => s,
            StrainDraw::NearWrap { k, eps } => (k as f64 + 0.5) * lx / ly + eps,
        };
        let b = LeesEdwards::at_strain(lx, ly, 0.01, strain).unwrap();
        prop_assert!((-0.5 * lx..0.5 * lx).contains(&b.offset()));
        check_list(&p.pos, &p.diameter, &b, u, skin).map_err(TestCaseError::fail)?;
    }
}

proptest! {
    #![proptest_config(config(60, 0x5eed_0002))]

    /// The same in dense boxes only just big enough for the cell path (three
    /// cells a side) or just too small for it (the all-pairs fallback).
    #[test]
    fn list_equals_brute_force_in_small_dense_boxes(
        cells in 2.0..4.5f64,
        aspect in 0.7..1.4f64,
        skin in 0.05..0.6f64,
        strain in strain_draw(),
        seed in any::<u64>(),
    ) {
        let u = 5e-3;
        let list_range = (1.0 + 2.0 * u) * 1.4 + skin;
        let lx = cells * list_range * 1.0001;
        let ly = (lx * aspect).max(2.0001 * list_range);
        let mut r = rng(seed);
        // phi ~ 0.85 worth of disks.
        let n = ((0.85 * lx * ly / (std::f64::consts::FRAC_PI_4 * 1.48)) as usize).max(2);
        let (mut p, _, _) = random_disks(&mut r, n, 0.5, 1.0);
        for q in &mut p.pos {
            *q = Vec2::new(r.random::<f64>() * lx, r.random::<f64>() * ly);
        }
        let strain = match strain {
            StrainDraw::Uniform(s) => s,
            StrainDraw::NearWrap { k, eps } => (k as f64 + 0.5) * lx / ly + eps,
        };
        let b = LeesEdwards::at_strain(lx, ly, 0.01, strain).unwrap();
        check_list(&p.pos, &p.diameter, &b, u, skin).map_err(TestCaseError::fail)?;
    }
}

/// Disks exactly on the box edges and corners (x = 0, y = 0, the largest
/// doubles below L_x and L_y), plus random ones, at strains that put the
/// offset at both ends of its interval and at zero.
#[test]
fn disks_on_edges_and_corners() {
    let mut r = rng(99);
    let skin = 0.3;
    for (lx, ly, n_bulk) in [(6.0, 7.0, 20), (13.0, 11.0, 150), (40.0, 40.0, 1500)] {
        let hi_x = f64::next_down(lx);
        let hi_y = f64::next_down(ly);
        let mut pos = vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(hi_x, 0.0),
            Vec2::new(0.0, hi_y),
            Vec2::new(hi_x, hi_y),
            Vec2::new(0.5 * lx, 0.0),
            Vec2::new(0.5 * lx, hi_y),
            Vec2::new(0.0, 0.5 * ly),
            Vec2::new(hi_x, 0.5 * ly),
        ];
        // Pairs of disks facing each other across each edge, at random x.
        for _ in 0..10 {
            let x = r.random::<f64>() * lx;
            let y = r.random::<f64>() * ly;
            pos.push(Vec2::new(x, r.random::<f64>() * 0.8));
            pos.push(Vec2::new(
                r.random::<f64>() * lx,
                ly - r.random::<f64>() * 0.8,
            ));
            pos.push(Vec2::new(r.random::<f64>() * 0.8, y));
            pos.push(Vec2::new(lx - r.random::<f64>() * 0.8, y));
        }
        for _ in 0..n_bulk {
            pos.push(Vec2::new(r.random::<f64>() * lx, r.random::<f64>() * ly));
        }
        for q in &mut pos {
            if q.x >= lx {
                q.x = hi_x;
            }
            if q.y >= ly {
                q.y = hi_y;
            }
        }
        let diam: Vec<f64> = (0..pos.len())
            .map(|i| if i % 2 == 0 { 1.0 } else { 1.4 })
            .collect();
        // offset = strain L_y: exactly -L_x/2, just below +L_x/2, 0, and a
        // few values that need the image two columns over.
        let half = 0.5 * lx / ly;
        for strain in [
            0.0,
            -half,
            half,
            f64::next_down(half),
            f64::next_up(-half),
            0.25 * lx / ly,
            3.0 + half,
            -17.0,
            49.99,
        ] {
            let b = LeesEdwards::at_strain(lx, ly, 0.0, strain).unwrap();
            for u in [0.0, 5e-2] {
                check_list(&pos, &diam, &b, u, skin).unwrap_or_else(|e| panic!("{e}"));
            }
        }
    }
}

/// A box too small for the list range gives `BoxTooSmall` with the numbers:
/// when half the shorter side is at or below `cutoff + skin`.
#[test]
fn box_too_small() {
    let u = 2e-4;
    let pot = HarmonicAttractive::new(u).unwrap();
    let skin = 0.3;
    let range = pot.range(1.4) + skin;
    let pos = vec![Vec2::new(0.1, 0.2), Vec2::new(1.0, 1.0)];
    let diam = vec![1.0, 1.4];
    for (lx, ly) in [
        (2.0 * range, 10.0),
        (10.0, 2.0 * range),
        (1.5 * range, 1.5 * range),
        (100.0, 1.99 * range),
    ] {
        let mut nlist = NeighbourList::new(pot.range(1.4), skin).unwrap();
        let b = LeesEdwards::at_strain(lx, ly, 0.1, 0.3).unwrap();
        match nlist.build(&pos, &diam, &b, |d| pot.range(d)) {
            Err(NeighbourError::BoxTooSmall {
                list_range,
                half_box,
            }) => {
                assert!((list_range - range).abs() < 1e-12);
                assert_eq!(half_box, 0.5 * lx.min(ly));
            }
            other => panic!("{lx} x {ly}: expected BoxTooSmall, got {other:?}"),
        }
        // The integrator refuses the same box.
        let state = State {
            particles: Particles::at_rest(pos.clone(), diam.clone()),
            force: vec![],
            boundary: b,
            drive: Default::default(),
            step: 0,
            time: 0.0,
            ledger: None,
        };
        let err = Integrator::new(
            pot,
            OverlapDamping { b: 2.0 },
            Scheme::VelocityVerlet,
            0.1,
            skin,
            state,
        )
        .unwrap_err();
        assert!(
            matches!(
                err,
                IntegrateError::Neighbour(NeighbourError::BoxTooSmall { .. })
            ),
            "{err:?}"
        );
    }
    // Just large enough is fine.
    let mut nlist = NeighbourList::new(pot.range(1.4), skin).unwrap();
    let b = LeesEdwards::at_strain(2.0001 * range, 2.0001 * range, 0.1, 0.3).unwrap();
    nlist.build(&pos, &diam, &b, |d| pot.range(d)).unwrap();
}

/// Random disks (overlaps and all) with random peculiar velocities, in a
/// box sheared at `rate` from a random strain.
fn random_start(n: usize, phi: f64, speed: f64, rate: f64, seed: u64) -> (Particles, LeesEdwards) {
    let mut r = rng(seed);
    let (mut p, lx, ly) = random_disks(&mut r, n, phi, 1.0);
    p.vel = random_velocities(&mut r, n, speed);
    let boundary = LeesEdwards::at_strain(lx, ly, rate, r.random_range(-5.0..5.0)).unwrap();
    (p, boundary)
}

/// Disks at rest placed by random sequential addition so that no pair is
/// within `gap` of its interaction range `(1 + 2u) d_ij`: nothing moves
/// until the shear carries disks into contact.
fn gapped_start(
    n: usize,
    phi: f64,
    u: f64,
    gap: f64,
    rate: f64,
    seed: u64,
) -> (Particles, LeesEdwards) {
    let mut r = rng(seed);
    let (mut p, lx, ly) = random_disks(&mut r, n, phi, 1.0);
    let strain = r.random_range(-5.0..5.0);
    let lattice = Lattice {
        lx,
        ly,
        strain,
        rate,
    };
    for i in 0..n {
        let mut tries = 0;
        'retry: loop {
            tries += 1;
            assert!(
                tries < 100_000,
                "cannot place disk {i}: too dense for the gap"
            );
            let q = Vec2::new(r.random::<f64>() * lx, r.random::<f64>() * ly);
            for j in 0..i {
                let d = 0.5 * (p.diameter[i] + p.diameter[j]);
                if lattice.nearest(q, p.pos[j]).0.norm() < (1.0 + 2.0 * u) * d + gap {
                    continue 'retry;
                }
            }
            p.pos[i] = q;
            break;
        }
    }
    (p, LeesEdwards::at_strain(lx, ly, rate, strain).unwrap())
}

/// Runs a sheared integrator and checks after every step that each pair
/// within its interaction range (brute force, current positions) is among
/// the active pairs of the integrator's list, the pairs its pair passes
/// evaluate: the rebuild and refresh criteria never miss a pair. Returns
/// the numbers of list builds and of refreshes between builds, the strain
/// done and how often the offset wrapped.
fn run_and_check<D: rheodisk::PairDamping>(
    damping: D,
    scheme: Scheme,
    (p, boundary): (Particles, LeesEdwards),
    u: f64,
    skin: f64,
    steps: usize,
) -> Result<(u64, u64, f64, u32), String> {
    let (lx, ly, rate) = (boundary.lx(), boundary.ly(), boundary.shear_rate());
    let pot = HarmonicAttractive::new(u).unwrap();
    let state = State {
        particles: p,
        force: vec![],
        boundary,
        drive: Default::default(),
        step: 0,
        time: 0.0,
        ledger: None,
    };
    let mut integ =
        Integrator::new(pot, damping, scheme, 0.1, skin, state).map_err(|e| e.to_string())?;
    let mut offsets_wrapped = 0;
    let mut last_offset = integ.state().boundary.offset();
    for step in 0..steps {
        integ.step(step % 7 == 0).map_err(|e| e.to_string())?;
        let s = integ.state();
        let b = s.boundary;
        if (b.offset() - last_offset).abs() > 0.5 * lx {
            offsets_wrapped += 1;
        }
        last_offset = b.offset();
        let lattice = Lattice {
            lx,
            ly,
            strain: b.strain(),
            rate,
        };
        let within = brute_force(
            &s.particles.pos,
            &s.particles.diameter,
            &lattice,
            |d| pot.range(d),
            0.0,
        );
        let got = active(integ.neighbour_list());
        if let Some(&(i, j)) = within.difference(&got).next() {
            let (dr, _) = lattice.nearest(s.particles.pos[i], s.particles.pos[j]);
            return Err(format!(
                "step {}: pair ({i}, {j}) at r = {} within range {} is not listed \
                 ({} builds and {} refreshes so far)",
                s.step,
                dr.norm(),
                pot.range(0.5 * (s.particles.diameter[i] + s.particles.diameter[j])),
                integ.neighbour_list().builds(),
                integ.neighbour_list().refreshes()
            ));
        }
    }
    let list = integ.neighbour_list();
    Ok((
        list.builds(),
        list.refreshes() - list.builds(),
        integ.state().boundary.strain() - boundary.strain(),
        offsets_wrapped,
    ))
}

proptest! {
    #![proptest_config(config(8, 0x5eed_0003))]

    #[test]
    fn rebuild_criterion_never_misses_a_pair(
        n in 60usize..250,
        phi in 0.4..0.9f64,
        u in prop_oneof![Just(2e-4), Just(5e-2)],
        skin in 0.05..0.5f64,
        implicit in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let scheme = if implicit { Scheme::ImplicitDamping } else { Scheme::VelocityVerlet };
        let (builds, refreshes, strain, wraps) = run_and_check(
            OverlapDamping { b: 2.0 }, scheme, random_start(n, phi, 0.2, 0.05, seed), u, skin, 300,
        ).map_err(TestCaseError::fail)?;
        // The criterion was exercised: the list was rebuilt along the way,
        // and a strain of 1.5 in a square box wraps the offset at least once.
        prop_assert!(builds > 2, "only {builds} builds over strain {strain}");
        prop_assert!(refreshes > 0, "no refresh between {builds} builds");
        prop_assert!(wraps >= 1, "offset never wrapped over strain {strain}");
    }
}

/// The same with no damping, fast particles and a large rate: particles
/// cross the sheared boundary often and the offset wraps several times.
/// (Undamped shear heats the disks, `dc_x/dt = -gammadot c_y`: the rate is
/// kept where 400 steps stay far from the one-step displacement limit.)
#[test]
fn rebuild_criterion_undamped_fast_particles() {
    for (seed, skin) in [(1, 0.1), (2, 0.4)] {
        let (builds, _, strain, wraps) = run_and_check(
            NoDamping,
            Scheme::VelocityVerlet,
            random_start(120, 0.3, 0.3, 0.1, seed),
            5e-2,
            skin,
            400,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        assert!(builds > 20, "{builds} builds");
        assert!((strain - 4.0).abs() < 1e-9, "strain {strain}");
        assert!(wraps >= 3, "offset wrapped {wraps} times");
    }
}

/// Affine flow: disks at rest with gaps between them are carried into
/// contact by the shear alone, so at first only the strain term of the
/// criterion (`|dg| r_list`) can ask for the rebuilds that bring the
/// approaching pairs into the list.
#[test]
fn rebuild_criterion_affine_flow() {
    for (seed, skin, phi) in [(11, 0.05, 0.2), (12, 0.1, 0.3), (13, 0.3, 0.25)] {
        let u = 5e-3;
        let (builds, refreshes, strain, _) = run_and_check(
            OverlapDamping { b: 2.0 },
            Scheme::ImplicitDamping,
            gapped_start(200, phi, u, 0.5 * skin, 0.05, seed),
            u,
            skin,
            300,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        assert!(builds > 5, "{builds} builds over strain {strain}");
        assert!(refreshes > 0, "no refresh between {builds} builds");
    }
}
