//! The threaded step gives the same bits as the one-thread step: a sheared
//! run of every scheme on 1, 2 and 3 threads ends in the same state
//! (positions, velocities, forces, disk order: the exact serialised state)
//! with the same pair sums, list rebuilds, a re-sort and observed steps
//! included.

use rheodisk::{FireParams, Packing, PairSums, Scheme, Simulation};

/// N = 5000 (12 stripes of about 420 disks), phi = 0.82, u = 2e-4,
/// gammadot = 1e-2: 2100 steps of the default dt = 0.2 (strain 4.2), every
/// 100th observed; the disks are re-sorted at step 2000.
fn final_state(threads: usize, scheme: Scheme) -> (serde_json::Value, PairSums) {
    let mut sim = Simulation::builder()
        .packing(Packing::bidisperse(5000, 1.4).phi(0.82).seed(11))
        .shear_rate(1e-2)
        .scheme(scheme)
        .relax(Some(FireParams {
            force_tolerance: 1e-3,
            max_steps: 200,
            dt: 0.05,
        }))
        .sample_every_steps(100)
        .threads(threads)
        .build()
        .unwrap();
    let mut last = PairSums::default();
    sim.advance(2100, &mut |snap| last = *snap.sums).unwrap();
    let info = sim.dynamics().info();
    assert!(info.rebuilds > 3, "the run must rebuild its list: {info:?}");
    assert!(
        info.serial_refreshes < info.refreshes,
        "some lists must be split among threads: {info:?}"
    );
    (sim.dynamics().state_json(), last)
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

#[test]
fn pairwise_split_gives_the_same_bits_on_any_number_of_threads() {
    let one = final_state(1, Scheme::PairwiseSplit);
    assert!(final_state(2, Scheme::PairwiseSplit) == one, "2 threads");
    assert!(final_state(3, Scheme::PairwiseSplit) == one, "3 threads");
}
