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

/// The FIRE rule (Bitzek et al. 2006): after each force evaluation, the
/// velocities are turned towards the force while the power `F . v` stays
/// positive, and the timestep grows; at the first uphill step they are
/// zeroed and the timestep shrinks. The caller integrates the motion with
/// the timestep [`Fire::mix`] returns. Shared by the start-up relaxation
/// ([`minimise`]) and the quasi-static minimiser.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fire {
    dt: f64,
    dt_max: f64,
    alpha: f64,
    since_uphill: u64,
}

impl Fire {
    /// Timestep growth after `N_MIN` downhill steps.
    const F_INC: f64 = 1.1;
    /// Timestep cut at an uphill step.
    const F_DEC: f64 = 0.5;
    /// The mixing at a (re)start.
    const ALPHA_START: f64 = 0.1;
    /// The mixing's decay after `N_MIN` downhill steps.
    const F_ALPHA: f64 = 0.99;
    /// Downhill steps before the timestep grows.
    const N_MIN: u64 = 5;

    /// Starts at timestep `dt`, never to grow past `dt_max`.
    pub fn new(dt: f64, dt_max: f64) -> Self {
        Self {
            dt,
            dt_max,
            alpha: Self::ALPHA_START,
            since_uphill: 0,
        }
    }

    /// Mixes `vel` towards `force` (or zeroes it after an uphill step),
    /// adapts the timestep, and returns it for the step that follows.
    pub fn mix(&mut self, force: &[Vec2], vel: &mut [Vec2]) -> f64 {
        let power: f64 = force.iter().zip(vel.iter()).map(|(f, v)| f.dot(v)).sum();
        if power > 0.0 {
            let vnorm = vel.iter().map(|v| v.norm_squared()).sum::<f64>().sqrt();
            let fnorm = force.iter().map(|f| f.norm_squared()).sum::<f64>().sqrt();
            let turn = self.alpha * vnorm / fnorm.max(f64::MIN_POSITIVE);
            for (v, f) in vel.iter_mut().zip(force) {
                *v = *v * (1.0 - self.alpha) + f * turn;
            }
            self.since_uphill += 1;
            if self.since_uphill > Self::N_MIN {
                self.dt = (self.dt * Self::F_INC).min(self.dt_max);
                self.alpha *= Self::F_ALPHA;
            }
        } else {
            self.since_uphill = 0;
            self.dt *= Self::F_DEC;
            self.alpha = Self::ALPHA_START;
            vel.iter_mut().for_each(|v| *v = Vec2::zeros());
        }
        self.dt
    }
}

/// Minimises the potential energy of `particles` in `boundary` (whose strain
/// is left unchanged). Velocities are zero on return.
pub fn minimise<P: PairPotential, B: Boundary>(
    particles: &mut Particles,
    boundary: &B,
    potential: &P,
    params: FireParams,
) -> Result<FireInfo, IntegrateError> {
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
    let mut fire = Fire::new(params.dt, 10.0 * params.dt);
    let max_force = |f: &[Vec2]| {
        f.iter()
            .map(|f| f.x.abs().max(f.y.abs()))
            .fold(0.0, f64::max)
    };
    let mut steps = 0;
    while steps < params.max_steps && max_force(&force) >= params.force_tolerance {
        steps += 1;
        let dt = fire.mix(&force, &mut particles.vel);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rule_grows_the_step_downhill_and_restarts_uphill() {
        let force = [Vec2::new(1.0, 0.0), Vec2::new(0.0, -2.0)];
        let mut fire = Fire::new(0.1, 0.15);
        let mut vel = [Vec2::new(1.0, 1.0), Vec2::new(0.0, -1.0)];
        // Downhill (F . v = 3 > 0): the velocity turns towards the force
        // and keeps its norm to first order in alpha; the timestep waits
        // N_MIN steps, then grows up to dt_max.
        let vnorm = |v: &[Vec2]| v.iter().map(|v| v.norm_squared()).sum::<f64>().sqrt();
        let cos = |a: &[Vec2], b: &[Vec2]| {
            a.iter().zip(b).map(|(a, b)| a.dot(b)).sum::<f64>() / (vnorm(a) * vnorm(b))
        };
        let (before, cos_before) = (vnorm(&vel), cos(&vel, &force));
        for step in 1..=10u64 {
            let dt = fire.mix(&force, &mut vel);
            let want = if step <= Fire::N_MIN {
                0.1
            } else {
                (0.1 * Fire::F_INC.powi((step - Fire::N_MIN) as i32)).min(0.15)
            };
            assert!(
                (dt - want).abs() < 1e-15,
                "step {step}: dt {dt}, want {want}"
            );
        }
        let turned = cos(&vel, &force);
        assert!(turned > cos_before + 0.1, "cos {cos_before} -> {turned}");
        assert!((vnorm(&vel) - before).abs() < 0.1 * before);
        // Uphill: the velocities are zeroed and the timestep is halved.
        let mut up = [Vec2::new(-1.0, 0.0), Vec2::new(0.0, 2.0)];
        let dt = fire.mix(&force, &mut up);
        assert_eq!(up, [Vec2::zeros(); 2]);
        assert!((dt - 0.15 * Fire::F_DEC).abs() < 1e-15);
    }
}
