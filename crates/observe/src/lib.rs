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

/// What an observer's [`Observer::restore`] or [`Observer::finish`] could
/// not do, in its own words.
pub type ObserverError = Box<dyn std::error::Error + Send + Sync>;

/// Something that records observations of a run.
///
/// Attached to a run with a [`Trigger`] (`rheodisk::run::Run::attach`), it
/// sees the observed steps the trigger picks, keeps its part of the run's
/// checkpoints ([`Observer::save`], [`Observer::restore`]) so that a resumed
/// run gives it what it would have seen without the stop, and is told when
/// the run ends ([`Observer::finish`]) to write or report what it made.
pub trait Observer: Send {
    /// Called at each observed step.
    fn observe(&mut self, snapshot: &Snapshot<'_>);

    /// Its part of a checkpoint: what it needs to go on exactly after a
    /// resume, as text [`Observer::restore`] reads back (`None`, the
    /// default: nothing to keep).
    fn save(&self) -> Option<String> {
        None
    }

    /// Takes back what [`Observer::save`] gave, when the run it is attached
    /// to continues from a checkpoint.
    fn restore(&mut self, saved: &str) -> Result<(), ObserverError> {
        let _ = saved;
        Ok(())
    }

    /// The run ended (or was summarised): write or report what was observed.
    fn finish(&mut self) -> Result<(), ObserverError> {
        Ok(())
    }
}

/// The observer that records nothing.
impl Observer for () {
    fn observe(&mut self, _snapshot: &Snapshot<'_>) {}
}

/// When an attached observer fires: every so many steps, or every interval
/// of strain or time, each rounded to a whole number of the run's sampling
/// intervals (observers see the observed steps, whose pair sums are
/// gathered).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Trigger {
    /// Every `k` steps (a multiple of the steps between samples).
    Steps(u64),
    /// Every interval of strain at the run's rate.
    Strain(f64),
    /// Every interval of time.
    Time(f64),
}

impl Trigger {
    /// The steps between firings, for a run sampled every `per_sample`
    /// steps of `dt` at the rate `shear_rate`: the trigger's interval
    /// rounded to whole samples (at least one); `None` for an interval that
    /// is not finite and positive or a step count that is not a multiple of
    /// `per_sample`.
    pub fn steps(self, per_sample: u64, shear_rate: f64, dt: f64) -> Option<u64> {
        let whole = |steps: f64| {
            (steps.is_finite() && steps > 0.0)
                .then(|| per_sample * ((steps / per_sample as f64).round() as u64).max(1))
        };
        match self {
            Trigger::Steps(k) => (k > 0 && k.is_multiple_of(per_sample)).then_some(k),
            Trigger::Strain(g) => whole(g / (shear_rate * dt)),
            Trigger::Time(t) => whole(t / dt),
        }
    }
}
