//! FIRE energy minimisation (Bitzek et al., PRL 97, 170201 (2006)).
//!
//! Relaxes overlaps of a random packing at fixed box before shearing. Uses
//! the conservative forces only; velocities are the minimiser's own and are
//! zeroed on return.

use crate::forces::pair_forces;
use crate::{IntegrateError, NoDamping, Particles};
use rheodisk_boundary::{Boundary, Vec2};
use rheodisk_neighbour::NeighbourList;
use rheodisk_potential::PairPotential;
use serde::{Deserialize, Serialize};

/// FIRE settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FireParams {
    /// Stop when the largest force component is below this.
    pub force_tolerance: f64,
    /// Iteration limit.
    pub max_steps: u64,
    /// Initial timestep.
    pub dt: f64,
}

impl Default for FireParams {
    fn default() -> Self {
        Self {
            force_tolerance: 1e-8,
            max_steps: 20_000,
            dt: 0.05,
        }
    }
}

/// What a minimisation reached.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FireInfo {
    /// Iterations done.
    pub steps: u64,
    /// Largest force component at the end.
    pub max_force: f64,
    /// Potential energy at the end.
    pub energy: f64,
    /// True when `max_force < force_tolerance`.
    pub converged: bool,
}

/// Minimises the potential energy of `particles` in `boundary` (whose strain
/// is left unchanged). Velocities are zero on return.
pub fn minimise<P: PairPotential, B: Boundary>(
    particles: &mut Particles,
    boundary: &B,
    potential: &P,
    params: FireParams,
) -> Result<FireInfo, IntegrateError> {
    let (finc, fdec, alpha0, falpha, nmin) = (1.1, 0.5, 0.1, 0.99, 5);
    let dt_max = 10.0 * params.dt;
    let n = particles.len();
    let skin = 0.3;
    let mut nlist = NeighbourList::new(potential.range(particles.max_diameter()), skin)?;
    let build = |nlist: &mut NeighbourList, p: &Particles| {
        nlist.build(&p.pos, &p.diameter, boundary, |d| potential.range(d))
    };
    for r in particles.pos.iter_mut() {
        boundary.wrap(r);
    }
    build(&mut nlist, particles)?;
    particles.vel.iter_mut().for_each(|v| *v = Vec2::zeros());
    // Periodic and unsheared: no streaming term (rate is irrelevant since
    // NoDamping ignores velocities).
    let mut force = vec![Vec2::zeros(); n];
    let mut disp = vec![Vec2::zeros(); n];
    let mut sums = pair_forces(
        particles, &nlist, potential, &NoDamping, boundary, &mut force,
    );
    let (mut dt, mut alpha, mut since_neg) = (params.dt, alpha0, 0u64);
    let max_force = |f: &[Vec2]| {
        f.iter()
            .map(|f| f.x.abs().max(f.y.abs()))
            .fold(0.0, f64::max)
    };
    let mut steps = 0;
    while steps < params.max_steps && max_force(&force) >= params.force_tolerance {
        steps += 1;
        let power: f64 = force
            .iter()
            .zip(&particles.vel)
            .map(|(f, v)| f.dot(v))
            .sum();
        if power > 0.0 {
            let vnorm = particles
                .vel
                .iter()
                .map(|v| v.norm_squared())
                .sum::<f64>()
                .sqrt();
            let fnorm = force.iter().map(|f| f.norm_squared()).sum::<f64>().sqrt();
            for (v, f) in particles.vel.iter_mut().zip(&force) {
                *v = *v * (1.0 - alpha) + f * (alpha * vnorm / fnorm.max(f64::MIN_POSITIVE));
            }
            since_neg += 1;
            if since_neg > nmin {
                dt = (dt * finc).min(dt_max);
                alpha *= falpha;
            }
        } else {
            since_neg = 0;
            dt *= fdec;
            alpha = alpha0;
            particles.vel.iter_mut().for_each(|v| *v = Vec2::zeros());
        }
        let mut max_d2: f64 = 0.0;
        for i in 0..n {
            particles.vel[i] += force[i] * (dt / particles.mass[i]);
            let step = particles.vel[i] * dt;
            particles.pos[i] += step;
            boundary.wrap(&mut particles.pos[i]);
            disp[i] += step;
            max_d2 = max_d2.max(disp[i].norm_squared());
        }
        if nlist.must_rebuild(max_d2.sqrt(), boundary.strain()) {
            build(&mut nlist, particles)?;
            disp.iter_mut().for_each(|d| *d = Vec2::zeros());
        }
        sums = pair_forces(
            particles, &nlist, potential, &NoDamping, boundary, &mut force,
        );
        if !sums.energy.is_finite() {
            return Err(IntegrateError::NonFinite {
                quantity: "force",
                particle: 0,
                step: steps,
                strain: boundary.strain(),
            });
        }
    }
    particles.vel.iter_mut().for_each(|v| *v = Vec2::zeros());
    let mf = max_force(&force);
    Ok(FireInfo {
        steps,
        max_force: mf,
        energy: sums.energy,
        converged: mf < params.force_tolerance,
    })
}
