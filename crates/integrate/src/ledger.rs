//! The energy ledger: the work of the drive, the energy the damping
//! dissipates and the heat a thermostat exchanges, accumulated at every step.
//!
//! With `E` the potential plus peculiar kinetic energy, `dE/dt = P - D`
//! exactly (PHYSICS.md, "Energy balance"): `P` the power of the drive
//! (`sigma gammadot A` under Lees-Edwards, `-(F_b . v_b + F_t . v_t)` between
//! walls) and `D = sum_pairs b (v_ij . n)^2`. A time series sampled every
//! few hundred steps cannot integrate `P` and `D` in slow flows, where the
//! dissipation comes in bursts shorter than the sampling interval; the
//! ledger integrates both at every step, by the trapezoidal rule over the
//! steps' end points (the values a sample at every step would show). Over
//! any window, `(work + heat - [E]) / dissipated = 1 - gap`, with `gap` the
//! scheme's own discretisation error: the closed balance, free of the
//! boundary term that makes the ratio of means noisy.
//!
//! What a step adds costs the `xy` virials in the pair pass (one product a
//! pair), the dissipated power of the damped pairs at the end-of-step
//! velocities, and one pass over the disks for the kinetic `xy` stress.

use serde::{Deserialize, Serialize};

/// Energies accumulated since the ledger was opened, in units of `eps`
/// (totals over the mobile disks, not per disk).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyLedger {
    /// Work of the drive on the disks, `int P dt`.
    pub work: f64,
    /// Energy dissipated by the pair damping, `int D dt`.
    pub dissipated: f64,
    /// Energy a thermostat added to the disks (negative when it took
    /// energy out): the sum of the kinetic-energy changes of its updates.
    /// The thermostat's pair impulses stay out of `P`, so nothing is
    /// counted twice.
    pub heat: f64,
    /// Steps accumulated.
    pub steps: u64,
    /// `P` and `D` at the end of the last step: the left end of the next
    /// step's trapezoid.
    pub power: [f64; 2],
}

impl EnergyLedger {
    /// A ledger opened at a state whose power in and dissipated power are
    /// `power`.
    pub fn open(power: [f64; 2]) -> Self {
        Self {
            power,
            ..Self::default()
        }
    }

    /// Adds a step of `dt` that ended with the power in and dissipated
    /// power `power` and in which a thermostat added `heat`.
    pub fn add_step(&mut self, dt: f64, power: [f64; 2], heat: f64) {
        let h = 0.5 * dt;
        self.work += h * (self.power[0] + power[0]);
        self.dissipated += h * (self.power[1] + power[1]);
        self.heat += heat;
        self.steps += 1;
        self.power = power;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_trapezoid_integrates_a_linear_power_exactly() {
        // P = 1 + t, D = 2 t over t in [0, 1] in ten steps: int P = 1.5,
        // int D = 1, both exact under the trapezoidal rule.
        let dt = 0.1;
        let mut l = EnergyLedger::open([1.0, 0.0]);
        for k in 1..=10 {
            let t = k as f64 * dt;
            l.add_step(dt, [1.0 + t, 2.0 * t], 0.25);
        }
        assert!((l.work - 1.5).abs() < 1e-14, "{}", l.work);
        assert!((l.dissipated - 1.0).abs() < 1e-14, "{}", l.dissipated);
        assert_eq!(l.heat, 2.5);
        assert_eq!(l.steps, 10);
    }
}
