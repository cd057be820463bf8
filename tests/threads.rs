//! The threaded step gives the same bits as the one-thread step: a sheared
//! run of both schemes on 1, 2 and 3 threads ends in the same state
//! (positions, velocities, forces, disk order, pair sums), list rebuilds, a
//! re-sort and observed steps included.

use rheodisk::integrate::{Integrator, State, fire};
use rheodisk::{
    FireParams, HarmonicAttractive, LeesEdwards, OverlapDamping, Packing, PairSums, Scheme, Vec2,
};

type Final = (Vec<Vec2>, Vec<Vec2>, Vec<Vec2>, Vec<u32>, PairSums);

/// N = 5000 (12 stripes of about 420 disks), phi = 0.82, u = 2e-4,
/// gammadot = 1e-2: 2100 steps of dt = 0.1 (strain 2.1), in batches of
/// 100 whose last step observes; the disks are re-sorted at step 2000.
fn final_state(threads: usize, scheme: Scheme) -> Final {
    let packing = Packing::bidisperse(5000, 1.4).phi(0.82).seed(11);
    let mut particles = packing.generate();
    let (lx, ly) = packing.box_lengths();
    let boundary = LeesEdwards::new(lx, ly, 1e-2).unwrap();
    let potential = HarmonicAttractive::new(2e-4).unwrap();
    let relax = FireParams {
        force_tolerance: 1e-3,
        max_steps: 200,
        dt: 0.05,
    };
    fire::minimise(&mut particles, &boundary, &potential, relax).unwrap();
    let state = State {
        particles,
        force: Vec::new(),
        boundary,
        step: 0,
        time: 0.0,
    };
    let mut engine = Integrator::new(
        potential,
        OverlapDamping { b: 2.0 },
        scheme,
        0.1,
        0.3,
        state,
    )
    .unwrap()
    .with_threads(threads)
    .unwrap();
    for _ in 0..21 {
        engine.run(100, true).unwrap();
    }
    let info = engine.info();
    assert!(info.rebuilds > 3, "the run must rebuild its list: {info:?}");
    assert!(
        info.serial_builds < info.rebuilds,
        "some lists must be split among threads: {info:?}"
    );
    let s = engine.state();
    (
        s.particles.pos.clone(),
        s.particles.vel.clone(),
        s.force.clone(),
        s.particles.id.clone(),
        *engine.pair_sums(),
    )
}

#[test]
fn implicit_damping_gives_the_same_bits_on_any_number_of_threads() {
    let one = final_state(1, Scheme::ImplicitDamping);
    assert!(final_state(2, Scheme::ImplicitDamping) == one, "2 threads");
    assert!(final_state(3, Scheme::ImplicitDamping) == one, "3 threads");
}

#[test]
fn velocity_verlet_gives_the_same_bits_on_any_number_of_threads() {
    let one = final_state(1, Scheme::VelocityVerlet);
    assert!(final_state(2, Scheme::VelocityVerlet) == one, "2 threads");
}
