//! A drive protocol written in user code: a ramp of shear rates, stepped
//! through the simulation's one way to change its drive
//! (`Dynamics::set_drive`), without touching any library crate.
//!
//! ```text
//! cargo run --release --example user_drive
//! ```
//!
//! The box is sheared at each rate of a logarithmic ramp from `from` to
//! `to` for a fixed strain, the way a rheometer ramps a rate sweep; the
//! stress of the last sample at each rate traces the flow curve on the way.
//! Each change of rate goes through the box's drive, so any box the drive
//! can move (a user's `Boundary` too) follows it.

use rheodisk::boundary::Drive;
use rheodisk::{Error, Packing, Sample, Simulation};

/// One rate of the ramp: the rate, the box's rate after the ramp set it,
/// the strain it added, and the last sample's stress.
#[derive(Debug, Clone, Copy)]
pub struct RampStep {
    /// The rate asked for.
    pub rate: f64,
    /// The box's streaming rate while it ran.
    pub box_rate: f64,
    /// The strain it added.
    pub strain: f64,
    /// The shear stress of its last sample.
    pub sigma: f64,
}

/// `points` rates from `from` to `to`, logarithmically spaced, each run for
/// `strain` of strain (at least one sample) on 300 disks at phi 0.84.
pub fn ramp(from: f64, to: f64, points: usize, strain: f64) -> Result<Vec<RampStep>, Error> {
    let dt = 0.2;
    let mut sim = Simulation::builder()
        .packing(Packing::bidisperse(300, 1.4).phi(0.84).seed(5))
        .shear_rate(from)
        .dt(dt)
        .sample_every_steps(10)
        .build()?;
    let mut out = Vec::new();
    for k in 0..points {
        let rate = from * (to / from).powf(k as f64 / (points - 1).max(1) as f64);
        sim.dynamics_mut().set_drive(Drive::Rate(rate))?;
        let box_rate = sim.dynamics().snapshot().shear_rate;
        let before = sim.dynamics().strain();
        let steps = ((strain / (rate * dt)).round() as u64).max(10);
        let mut last = None;
        sim.advance(steps, &mut |s| last = Some(Sample::from_snapshot(s)))?;
        out.push(RampStep {
            rate,
            box_rate,
            strain: sim.dynamics().strain() - before,
            sigma: last.map_or(f64::NAN, |s| s.sigma),
        });
    }
    Ok(out)
}

#[allow(dead_code)]
fn main() -> Result<(), Error> {
    for s in ramp(1e-2, 1e-4, 5, 0.5)? {
        println!(
            "gammadot = {:.3e}: strain {:.4}, sigma = {:.4e}",
            s.rate, s.strain, s.sigma
        );
    }
    Ok(())
}
