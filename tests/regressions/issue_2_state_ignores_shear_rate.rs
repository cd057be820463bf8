//! Symptom: `Simulation::builder().shear_rate(r).state(json)` silently kept
//! the shear rate stored in `json` and ignored `r`. Starting a slower run
//! from a faster run's steady state (to save its transient, as the Bagnold
//! test does) therefore kept shearing at the old rate, for `old/new` times
//! the intended strain, and reported the old rate's stress. Found by
//! `tests/bagnold.rs`: sigma came out identical at 3e-3 and 3e-4.
//!
//! Fixed in `SimulationBuilder::finish`: a differing builder rate rebuilds the
//! Lees-Edwards box at the state's strain and recomputes the stored forces.

use rheodisk::{HarmonicAttractive, OverlapDamping, Packing, Simulation};

fn builder() -> rheodisk::SimulationBuilder<HarmonicAttractive, OverlapDamping> {
    Simulation::builder()
        .potential(HarmonicAttractive::new(2e-4).unwrap())
        .damping(OverlapDamping { b: 2.0 })
        .dt(0.1)
}

#[test]
fn builder_rate_overrides_the_rate_stored_in_a_state() {
    let mut fast = builder()
        .packing(Packing::bidisperse(64, 1.4).phi(0.82).seed(2))
        .shear_rate(1e-2)
        .build()
        .unwrap();
    fast.advance(500, &mut |_| {}).unwrap();
    let strain0 = fast.dynamics().strain();
    let state = fast.dynamics().state_json();

    let mut slow = builder()
        .shear_rate(1e-3)
        .state(state.clone())
        .build()
        .unwrap();
    assert_eq!(slow.shear_rate(), 1e-3);
    // The box continues from the state's strain, now at the new rate.
    assert_eq!(slow.dynamics().strain(), strain0);
    slow.advance(100, &mut |s| assert_eq!(s.shear_rate, 1e-3))
        .unwrap();
    let done = slow.dynamics().strain() - strain0;
    assert!(
        (done - 100.0 * 1e-3 * 0.1).abs() < 1e-12,
        "strain done {done}"
    );

    // The same rate keeps the state exactly (no rebuild of box or forces).
    let same = builder()
        .shear_rate(1e-2)
        .state(state.clone())
        .build()
        .unwrap();
    assert_eq!(same.dynamics().state_json(), state);
}
