//! Energy minimisation at fixed box and strain: FIRE, and nonlinear conjugate
//! gradients with a line search on the directional derivative, which
//! converges to forces near machine precision.
//!
//! Both move positions only (no velocities are read or written) and stop
//! when the largest force on a disk, `max_i |F_i|`, is below
//! [`MinimiseParams::force_tolerance`].

use crate::{ForceEval, Landscape, QuasistaticError};
use rheodisk_boundary::{Boundary, Vec2};
use rheodisk_integrate::Particles;
use rheodisk_integrate::fire::Fire;
use rheodisk_potential::PairPotential;
use serde::{Deserialize, Serialize};

/// Which minimiser.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Method {
    /// FIRE (Bitzek et al., PRL 97, 170201 (2006)): damped dynamics with
    /// adaptive timestep; robust far from a minimum, slow to converge tightly.
    Fire,
    /// Polak-Ribiere (+) conjugate gradients with a line search for the zero
    /// of the directional derivative `-F . d` (secant steps in a bracket),
    /// which needs no energy differences and so reaches forces near the
    /// round-off floor (about `1e-14` for `L ~ 30`).
    #[default]
    ConjugateGradient,
}

/// Minimiser settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MinimiseParams {
    /// The minimiser.
    pub method: Method,
    /// Stop when `max_i |F_i|` is below this (units `eps / d_s`), `> 0`.
    /// The default `1e-12` is about `1e-9` of a typical contact force at
    /// `phi = 0.82` and a few hundred times the round-off floor.
    pub force_tolerance: f64,
    /// Iteration limit, `>= 1`.
    pub max_iterations: u64,
}

impl Default for MinimiseParams {
    fn default() -> Self {
        Self {
            method: Method::ConjugateGradient,
            force_tolerance: 1e-12,
            max_iterations: 200_000,
        }
    }
}

impl MinimiseParams {
    /// Checks the settings; the error names the field.
    pub fn validate(&self) -> Result<(), QuasistaticError> {
        if !(self.force_tolerance.is_finite() && self.force_tolerance > 0.0) {
            return Err(QuasistaticError::OutOfRange {
                field: "minimise.force_tolerance",
                value: self.force_tolerance,
                allowed: "finite and > 0",
            });
        }
        if self.max_iterations == 0 {
            return Err(QuasistaticError::OutOfRange {
                field: "minimise.max_iterations",
                value: 0.0,
                allowed: ">= 1",
            });
        }
        Ok(())
    }
}

/// What a minimisation did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MinimiseInfo {
    /// Iterations (FIRE steps, or conjugate-gradient directions).
    pub iterations: u64,
    /// Force evaluations.
    pub evaluations: u64,
    /// The state reached.
    pub eval: ForceEval,
}

/// Minimises the energy of `particles` in `boundary` (strain unchanged).
/// Returns [`QuasistaticError::NotConverged`] with the force reached when
/// the iteration limit comes first.
pub fn minimise<P: PairPotential, B: Boundary>(
    landscape: &mut Landscape<P>,
    particles: &mut Particles,
    boundary: &B,
    params: &MinimiseParams,
) -> Result<MinimiseInfo, QuasistaticError> {
    params.validate()?;
    let start = landscape.evaluations();
    let ((iterations, eval), method) = match params.method {
        Method::Fire => (fire(landscape, particles, boundary, params)?, "FIRE"),
        Method::ConjugateGradient => (
            cg(landscape, particles, boundary, params)?,
            "conjugate gradients",
        ),
    };
    if !(eval.max_force < params.force_tolerance) {
        return Err(QuasistaticError::NotConverged {
            method,
            iterations,
            max_force: eval.max_force,
            tolerance: params.force_tolerance,
            strain: boundary.strain(),
        });
    }
    Ok(MinimiseInfo {
        iterations,
        evaluations: landscape.evaluations() - start,
        eval,
    })
}

fn dot(a: &[Vec2], b: &[Vec2]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a.dot(b)).sum()
}

fn max_norm(a: &[Vec2]) -> f64 {
    a.iter()
        .map(|v| v.norm_squared())
        .fold(0.0, f64::max)
        .sqrt()
}

/// Largest move of one disk in one line-search trial (units `d_s`).
const MAX_STEP: f64 = 0.05;

fn cg<P: PairPotential, B: Boundary>(
    landscape: &mut Landscape<P>,
    particles: &mut Particles,
    boundary: &B,
    params: &MinimiseParams,
) -> Result<(u64, ForceEval), QuasistaticError> {
    let n = particles.len();
    let mut force = vec![Vec2::zeros(); n];
    let mut eval = landscape.forces(particles, boundary, &mut force)?;
    let mut dir = force.clone();
    let mut old = force.clone();
    let mut alpha_prev = 0.0;
    let mut slope_prev = 0.0;
    let mut since_restart = 0usize;
    let mut iterations = 0;
    while eval.max_force >= params.force_tolerance && iterations < params.max_iterations {
        iterations += 1;
        // Directional derivative of the energy along dir: -F . d < 0.
        let mut slope0 = -dot(&force, &dir);
        if !(slope0 < 0.0) {
            dir.copy_from_slice(&force);
            slope0 = -dot(&force, &dir);
            since_restart = 0;
        }
        if slope0 == 0.0 {
            break;
        }
        let dmax = max_norm(&dir);
        let cap = MAX_STEP / dmax;
        // First trial: the last accepted step scaled by the slopes
        // (Nocedal & Wright 3.60), else a small step.
        let mut alpha = if alpha_prev > 0.0 {
            alpha_prev * slope_prev / slope0
        } else {
            0.1
        }
        .min(cap);
        let (mut a, mut sa) = (0.0, slope0);
        let mut upper: Option<(f64, f64)> = None;
        let mut at = 0.0;
        for _ in 0..60 {
            landscape.displace(particles, boundary, &dir, alpha - at);
            at = alpha;
            eval = landscape.forces(particles, boundary, &mut force)?;
            let s = -dot(&force, &dir);
            if s.abs() <= 0.1 * slope0.abs() || eval.max_force < params.force_tolerance {
                break;
            }
            if s < 0.0 {
                let next = if s > sa {
                    // Secant extrapolation through (a, sa), (alpha, s).
                    alpha - s * (alpha - a) / (s - sa)
                } else {
                    2.0 * alpha
                };
                a = alpha;
                sa = s;
                alpha = match upper {
                    Some((b, _)) => next.min(0.5 * (a + b)).max(a + 0.1 * (b - a)),
                    None => next.min(4.0 * alpha).min(cap),
                };
                if upper.is_none() && a >= cap * (1.0 - 1e-12) {
                    // Moved the largest step allowed, still downhill: take it.
                    break;
                }
            } else {
                upper = Some((alpha, s));
                // Secant inside the bracket [a, alpha], kept off its ends.
                let next = a - sa * (alpha - a) / (s - sa);
                let w = alpha - a;
                alpha = next.clamp(a + 0.05 * w, alpha - 0.05 * w);
            }
            if let Some((b, _)) = upper
                && (b - a) <= 1e-15 * b
            {
                break;
            }
        }
        alpha_prev = at;
        slope_prev = slope0;
        // Polak-Ribiere (+) update, restarted every 2N directions.
        let ff_old = dot(&old, &old);
        let beta = if ff_old > 0.0 {
            ((dot(&force, &force) - dot(&force, &old)) / ff_old).max(0.0)
        } else {
            0.0
        };
        since_restart += 1;
        let beta = if since_restart >= 2 * n { 0.0 } else { beta };
        if beta == 0.0 {
            since_restart = 0;
        }
        for ((d, f), o) in dir.iter_mut().zip(&force).zip(&mut old) {
            *d = f + *d * beta;
            *o = *f;
        }
    }
    Ok((iterations, eval))
}

fn fire<P: PairPotential, B: Boundary>(
    landscape: &mut Landscape<P>,
    particles: &mut Particles,
    boundary: &B,
    params: &MinimiseParams,
) -> Result<(u64, ForceEval), QuasistaticError> {
    let n = particles.len();
    let mut force = vec![Vec2::zeros(); n];
    let mut vel = vec![Vec2::zeros(); n];
    let mut eval = landscape.forces(particles, boundary, &mut force)?;
    let mut fire = Fire::new(0.05, 0.2);
    let mut iterations = 0;
    while eval.max_force >= params.force_tolerance && iterations < params.max_iterations {
        iterations += 1;
        let dt = fire.mix(&force, &mut vel);
        // Semi-implicit Euler with unit masses, each disk's move capped.
        for (v, f) in vel.iter_mut().zip(&force) {
            *v += f * dt;
            let step = v.norm() * dt;
            if step > MAX_STEP {
                *v *= MAX_STEP / step;
            }
        }
        landscape.displace(particles, boundary, &vel, dt);
        eval = landscape.forces(particles, boundary, &mut force)?;
    }
    Ok((iterations, eval))
}
