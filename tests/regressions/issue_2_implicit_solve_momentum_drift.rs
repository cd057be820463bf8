//! Symptom: with the default `Scheme::ImplicitDamping`, the total peculiar
//! momentum of a damped, sheared run grew from 1e-16 to ~1e-7 over a few
//! thousand steps. The damping matrix annihilates uniform velocities, so the
//! exact solution of the implicit solve carries the momentum of its
//! right-hand side; conjugate gradients met that only to its tolerance and
//! the error accumulated (and, through `dP_x/dt = -gammadot P_y`, fed P_x).
//! Found by `tests/forces.rs`.
//!
//! Fixed in `Integrator::solve_damping`: a uniform shift restores the
//! momentum of the right-hand side after the solve.

use rheodisk::{HarmonicAttractive, OverlapDamping, Packing, Scheme, Simulation};

#[test]
fn implicit_damping_conserves_peculiar_momentum() {
    let mut sim = Simulation::builder()
        .packing(Packing::bidisperse(200, 1.4).phi(0.84).seed(3))
        .potential(HarmonicAttractive::new(2e-4).unwrap())
        .damping(OverlapDamping { b: 2.0 })
        .scheme(Scheme::ImplicitDamping)
        .shear_rate(1e-2)
        .dt(0.1)
        .build()
        .unwrap();
    sim.advance(3000, &mut |_| {}).unwrap();
    let p = sim.dynamics().particles().momentum();
    assert!(p.norm() < 1e-12, "peculiar momentum drifted to {p}");
}
