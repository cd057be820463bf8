//! The skin and the active skin are performance settings only: the pair
//! passes run over the list's active pairs, which are the candidates in list
//! order minus pairs beyond the cutoff, and the re-sort's cells do not
//! depend on the skin, so a run ends in the same bits whatever the two
//! skins, from an active skin thinner than a step's reach of the contacts to
//! the whole skin (every candidate active, no refreshes between builds).

use rheodisk::{FireParams, Packing, PairSums, Scheme, Simulation, StepInfo};

/// N = 1000, phi = 0.82, u = 2e-4, gammadot = 1e-3, the default dt = 0.2:
/// 1500 steps (strain 0.3), every 50th observed.
fn final_state(
    skin: f64,
    active_skin: f64,
    scheme: Scheme,
) -> (serde_json::Value, PairSums, StepInfo) {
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
        .skin(skin)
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

fn same_bits_for_any_skins(scheme: Scheme) {
    let skin = rheodisk::neighbour::DEFAULT_SKIN;
    let (all, all_sums, all_info) = final_state(skin, skin, scheme);
    // The whole skin: only the refresh that ends each build (and the one
    // that applies the setting).
    assert!(
        all_info.refreshes <= all_info.rebuilds + 1,
        "refreshes between builds with every candidate active: {all_info:?}"
    );
    for (skin, active_skin) in [(skin, 0.005), (skin, 0.02), (0.3, 0.3), (0.8, 0.02)] {
        let (state, sums, info) = final_state(skin, active_skin, scheme);
        let case = format!("skin {skin}, active skin {active_skin}");
        assert!(
            sums == all_sums,
            "{case}: pair sums {sums:?} against {all_sums:?}"
        );
        assert!(state == all, "{case}: the states differ");
        if active_skin < skin {
            assert!(
                info.refreshes > 2 * info.rebuilds,
                "{case}: the refresh criterion must be exercised: {info:?}"
            );
        }
    }
}

#[test]
fn implicit_damping_gives_the_same_bits_for_any_skins() {
    same_bits_for_any_skins(Scheme::ImplicitDamping);
}

#[test]
fn velocity_verlet_gives_the_same_bits_for_any_skins() {
    same_bits_for_any_skins(Scheme::VelocityVerlet);
}

#[test]
fn pairwise_split_gives_the_same_bits_for_any_skins() {
    same_bits_for_any_skins(Scheme::PairwiseSplit);
}
