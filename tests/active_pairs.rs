//! The active skin is a performance setting only: the pair passes run over
//! the list's active pairs, which are the candidates in list order minus
//! pairs beyond the cutoff, so a run ends in the same bits whatever the
//! active skin, from one thinner than a step's reach of the contacts to the
//! whole skin (every candidate active, no refreshes between builds).

use rheodisk::{FireParams, Packing, PairSums, Scheme, Simulation, StepInfo};

/// N = 1000, phi = 0.82, u = 2e-4, gammadot = 1e-3, the default dt = 0.2:
/// 1500 steps (strain 0.3), every 50th observed.
fn final_state(active_skin: f64, scheme: Scheme) -> (serde_json::Value, PairSums, StepInfo) {
    let dt = if scheme == Scheme::VelocityVerlet {
        0.1
    } else {
        rheodisk::DEFAULT_DT
    };
    let mut sim = Simulation::builder()
        .packing(Packing::bidisperse(1000, 1.4).phi(0.82).seed(5))
        .shear_rate(1e-3)
        .scheme(scheme)
        .dt(dt)
        .active_skin(active_skin)
        .relax(Some(FireParams {
            force_tolerance: 1e-3,
            max_steps: 300,
            dt: 0.05,
        }))
        .sample_every_steps(50)
        .build()
        .unwrap();
    let mut last = PairSums::default();
    sim.advance(1500, &mut |snap| last = *snap.sums).unwrap();
    (sim.dynamics().state_json(), last, sim.dynamics().info())
}

fn same_bits_for_any_active_skin(scheme: Scheme) {
    let (all, all_sums, all_info) = final_state(0.3, scheme);
    // The whole skin: only the refresh that ends each build (and the one
    // that applies the setting).
    assert!(
        all_info.refreshes <= all_info.rebuilds + 1,
        "refreshes between builds with every candidate active: {all_info:?}"
    );
    for active_skin in [0.005, 0.02] {
        let (state, sums, info) = final_state(active_skin, scheme);
        assert!(
            sums == all_sums,
            "active skin {active_skin}: pair sums {sums:?} against {all_sums:?}"
        );
        assert!(state == all, "active skin {active_skin}: the states differ");
        assert!(
            info.refreshes > 2 * info.rebuilds,
            "active skin {active_skin}: the refresh criterion must be exercised: {info:?}"
        );
    }
}

#[test]
fn implicit_damping_gives_the_same_bits_for_any_active_skin() {
    same_bits_for_any_active_skin(Scheme::ImplicitDamping);
}

#[test]
fn velocity_verlet_gives_the_same_bits_for_any_active_skin() {
    same_bits_for_any_active_skin(Scheme::VelocityVerlet);
}
