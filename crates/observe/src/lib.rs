//! Observers of a sheared packing: stress split into its parts, pressure,
//! coordination, energies and dissipated power; schedules; block averages.
//!
//! Observers read a [`Snapshot`] and never change the simulation. The pair
//! sums they need (virials, energy, dissipation, contact counts) are gathered
//! by the force evaluation of the observed step, with exactly the velocities
//! the damping used, so stress and dissipation are consistent.

#![warn(missing_docs)]

mod average;
mod profile;
mod sample;

pub use average::{Estimate, block_average};
pub use profile::{Profile, Slab};
pub use sample::{Sample, Thermo};

use rheodisk_integrate::{PairSums, Particles};

/// What an observer sees at the end of an observed step.
#[derive(Debug, Clone, Copy)]
pub struct Snapshot<'a> {
    /// Steps done.
    pub step: u64,
    /// Time simulated.
    pub time: f64,
    /// Accumulated strain.
    pub strain: f64,
    /// Imposed shear rate `gammadot`.
    pub shear_rate: f64,
    /// Box lengths `(L_x, L_y)`.
    pub box_lengths: (f64, f64),
    /// The disks (peculiar velocities).
    pub particles: &'a Particles,
    /// Pair sums of this step's force evaluation.
    pub sums: &'a PairSums,
}

impl Snapshot<'_> {
    /// Box area.
    pub fn area(&self) -> f64 {
        self.box_lengths.0 * self.box_lengths.1
    }
}

/// Something that records observations of a run.
pub trait Observer: Send {
    /// Called at each observed step.
    fn observe(&mut self, snapshot: &Snapshot<'_>);
}

/// The observer that records nothing.
impl Observer for () {
    fn observe(&mut self, _snapshot: &Snapshot<'_>) {}
}
