//! A thermostat written in user code, handed to the builder without
//! touching any library crate.
//!
//! ```text
//! cargo run --release --example user_thermostat
//! ```
//!
//! `Rescale` is Berendsen's weak coupling on the peculiar velocities: after
//! every step each velocity is scaled by `lambda = sqrt(1 + dt / tau (T /
//! T_kin - 1))`, with `T_kin = sum m c^2 / (2 N)` of the step, so that the
//! kinetic temperature relaxes to `T` with the time constant `tau`. It is
//! deterministic, acts on no pair (`pairwise` false) and takes no random
//! numbers. With `tau = dt` it puts the kinetic temperature back at `T`
//! after every step; with a longer `tau` the damping's losses hold it below
//! `T`, at `T / (1 + f tau / dt)` for a loss `f` of the kinetic energy a
//! step. A sheared packing that the damping keeps nearly athermal is held
//! at `T` by it.

use rheodisk::integrate::IntegrateError;
use rheodisk::integrate::thermostat::{Thermostat, ThermostatSetup, ThermostatStep};
use rheodisk::{Error, Packing, Simulation};
use std::sync::Arc;

/// Berendsen rescaling to `temperature` with time constant `tau`.
#[derive(Debug, Clone, Copy)]
pub struct Rescale {
    /// Target temperature (units `eps`).
    pub temperature: f64,
    /// Coupling time (units of time), at least the timestep.
    pub tau: f64,
}

impl Thermostat for Rescale {
    fn temperature(&self) -> f64 {
        self.temperature
    }

    fn check(&self, setup: &ThermostatSetup) -> Result<(), IntegrateError> {
        if setup.walls {
            return Err(IntegrateError::BadSetting {
                name: "thermostat",
                value: f64::NAN,
                allowed: "a box without walls (the wall disks are not rescaled)",
            });
        }
        if !(self.tau.is_finite() && self.tau > 0.0) {
            return Err(IntegrateError::BadSetting {
                name: "thermostat.tau",
                value: self.tau,
                allowed: "finite and > 0",
            });
        }
        Ok(())
    }

    fn apply(&self, step: &mut ThermostatStep<'_>) -> [f64; 3] {
        let n = step.vel.len() as f64;
        let twice_kinetic: f64 = step
            .vel
            .iter()
            .zip(step.mass)
            .map(|(c, m)| m * c.norm_squared())
            .sum();
        let t_kin = twice_kinetic / (2.0 * n);
        if t_kin > 0.0 {
            let x = 1.0 + (step.dt / self.tau).min(1.0) * (self.temperature / t_kin - 1.0);
            let lambda = x.max(0.0).sqrt();
            for c in step.vel.iter_mut() {
                *c *= lambda;
            }
        }
        // No pair impulses: no virial.
        [0.0; 3]
    }
}

/// 400 disks at phi 0.8 sheared at 1e-3 for `steps` steps of dt 0.1,
/// held at `temperature` by [`Rescale`] with coupling time `tau` (`None`:
/// no thermostat): the mean kinetic temperature of the samples of the
/// second half.
pub fn held_temperature(temperature: f64, tau: Option<f64>, steps: u64) -> Result<f64, Error> {
    let thermostat =
        tau.map(|tau| -> Arc<dyn Thermostat> { Arc::new(Rescale { temperature, tau }) });
    let mut sim = Simulation::builder()
        .packing(Packing::bidisperse(400, 1.4).phi(0.8).seed(3))
        .shear_rate(1e-3)
        .dt(0.1)
        .thermostat(thermostat)
        .sample_every_steps(50)
        .build()?;
    let mut t = Vec::new();
    sim.advance(steps, &mut |s| {
        if s.step > steps / 2 {
            let temps = s.pairs.temperatures().expect("the engine knows them");
            t.push(temps.kinetic);
        }
    })?;
    Ok(t.iter().sum::<f64>() / t.len() as f64)
}

#[allow(dead_code)]
fn main() -> Result<(), Error> {
    for temperature in [1e-4, 1e-3] {
        for tau in [0.1, 5.0] {
            let t = held_temperature(temperature, Some(tau), 4000)?;
            println!("T = {temperature:e}, tau = {tau}: <T_kin> = {t:.4e}");
        }
    }
    Ok(())
}
