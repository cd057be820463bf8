//! Drives on any box: a boundary written in user code (the example
//! `examples/user_boundary.rs`, a Lees-Edwards box outside the crates)
//! follows a protocol of stages set through `Dynamics::set_drive` with the
//! bits of the library's `LeesEdwards`; a drive a box cannot follow is a
//! typed error naming it; the drive's state goes through a checkpoint's
//! JSON and back unchanged.

#[path = "../examples/user_boundary.rs"]
mod example;

use rheodisk::boundary::{BoundaryError, Drive};
use rheodisk::integrate::IntegrateError;
use rheodisk::{Packing, Simulation, WallDrive};

/// The example asserts the bits of its two boxes through a rate, another
/// rate, an oscillation and a held stress.
#[test]
fn a_user_boundary_follows_a_protocol_with_the_bits_of_lees_edwards() {
    example::main();
}

fn sheared() -> Simulation {
    Simulation::builder()
        .packing(Packing::bidisperse(60, 1.4).phi(0.84).seed(4))
        .shear_rate(1e-2)
        .sample_every_steps(10)
        .build()
        .unwrap()
}

#[test]
fn a_wall_drive_on_a_lees_edwards_box_is_refused_by_name() {
    let mut sim = sheared();
    sim.advance(20, &mut |_| {}).unwrap();
    let before = sim.dynamics().state_json();
    let err = sim
        .dynamics_mut()
        .set_drive(Drive::Wall(WallDrive::Rate(1e-3)))
        .unwrap_err();
    assert!(
        matches!(
            err,
            IntegrateError::Boundary(BoundaryError::DriveNotFollowed {
                drive: "Wall(Rate)",
                ..
            })
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("Wall(Rate)"), "{err}");
    assert_eq!(
        sim.dynamics().state_json(),
        before,
        "the refusal changed the state"
    );
    // The same drive set again changes nothing; another one does.
    assert!(!sim.dynamics_mut().set_drive(Drive::Rate(1e-2)).unwrap());
    assert!(sim.dynamics_mut().set_drive(Drive::Rate(2e-2)).unwrap());
}

/// Mid-oscillation and under stress control, the state (drive included)
/// written as JSON and read back continues with the same bits.
#[test]
fn the_drive_state_goes_through_json_and_back() {
    for drive in [
        Drive::Oscillatory {
            amplitude: 0.05,
            omega: 0.1,
        },
        Drive::Stress {
            sigma0: 1e-3,
            inertia: 5.0,
            from_rest: false,
        },
    ] {
        let mut sim = sheared();
        sim.dynamics_mut().set_drive(drive).unwrap();
        sim.advance(35, &mut |_| {}).unwrap();
        let json = sim.dynamics().state_json();
        assert!(json.get("drive").is_some(), "{drive:?}: no drive written");
        let mut back = Simulation::builder()
            .shear_rate(1e-2)
            .sample_every_steps(10)
            .state(json.clone())
            .build()
            .unwrap();
        assert_eq!(back.dynamics().state_json(), json, "{drive:?}");
        assert_eq!(back.dynamics().drive(), sim.dynamics().drive());
        sim.advance(40, &mut |_| {}).unwrap();
        back.advance(40, &mut |_| {}).unwrap();
        assert!(
            back.dynamics().state_json() == sim.dynamics().state_json(),
            "{drive:?}: the read-back state went elsewhere"
        );
    }
}
