//! Observers of a sheared packing: stress split into its parts, pressure,
//! coordination, energies and dissipated power; local profiles across `y`,
//! frame by frame, with a shear-band measure; block averages.
//!
//! Observers read a [`Snapshot`] and never change the simulation. The pair
//! sums they need (virials, energy, dissipation, contact counts) are gathered
//! by the force evaluation of the observed step, with exactly the velocities
//! the damping used, so stress and dissipation are consistent.

#![warn(missing_docs)]

mod average;
mod band;
mod ledger;
mod profile;
mod sample;

pub use average::{Estimate, block_average};
pub use band::{Band, FrameBand, RATIO_FLOOR, SLOW_THRESHOLD, SlowRun};
pub use ledger::{ClosedBalance, LedgerSample};
pub use profile::{Profile, ProfileFrame, SlabEstimate, SlabValues};
pub use sample::{Sample, Thermo, WallSample};

use rheodisk_boundary::WallState;
use rheodisk_integrate::{EnergyLedger, PairSums, PairVisitor, Particles};

/// What an observer sees at the end of an observed step.
#[derive(Clone, Copy)]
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
    /// The range of `y` the mobile disks flow in: `(0, L_y)` in a periodic
    /// or Lees-Edwards box, the walls' planes `(y_b, y_t)` between rough
    /// walls.
    pub flow_range: (f64, f64),
    /// The rough walls, their drive, velocity and the force on them (`None`
    /// in a periodic or Lees-Edwards box).
    pub walls: Option<WallState>,
    /// The disks (peculiar velocities; lab-frame between walls, where the
    /// streaming rate is zero). [`Particles::wall`] tags the wall disks.
    pub particles: &'a Particles,
    /// Force on each disk from the step's evaluation, as the integrator
    /// keeps it for the next step (the total force; the conservative force
    /// alone under the pairwise split; empty when not known).
    pub force: &'a [rheodisk_boundary::Vec2],
    /// Pair sums of this step's force evaluation.
    pub sums: &'a PairSums,
    /// The interacting pairs with their forces, for observers that resolve
    /// the stress in space (a pass over the list; see [`PairVisitor`]).
    pub pairs: &'a dyn PairVisitor,
    /// The energy ledger's totals at this step, when the run keeps one.
    pub ledger: Option<EnergyLedger>,
}

impl std::fmt::Debug for Snapshot<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Snapshot")
            .field("step", &self.step)
            .field("time", &self.time)
            .field("strain", &self.strain)
            .field("shear_rate", &self.shear_rate)
            .field("box_lengths", &self.box_lengths)
            .field("flow_range", &self.flow_range)
            .field("walls", &self.walls)
            .finish_non_exhaustive()
    }
}

impl Snapshot<'_> {
    /// Area the stress refers to: `L_x` times the height of
    /// [`flow_range`](Self::flow_range) (the box area under Lees-Edwards,
    /// `L_x l_y` between walls).
    pub fn area(&self) -> f64 {
        self.box_lengths.0 * (self.flow_range.1 - self.flow_range.0)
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
