//! A stage's drive, as the run file names it, given to the box's drive.

use crate::config::{Drive, RunConfig};
use crate::{Error, Simulation};
use rheodisk_boundary::Motion;

/// Sets the drive of the box to `drive` (a stage's; a no-op when it has it
/// already, so that a resumed stage goes on where it stopped).
pub(super) fn apply_drive(
    config: &RunConfig,
    sim: &mut Simulation,
    drive: Drive,
) -> Result<(), Error> {
    let dynamics = sim.dynamics();
    let typed = match dynamics.motion() {
        Motion::Shear => apply_shear_drive(config, sim, drive),
        Motion::Walls { .. } => rheodisk_boundary::Drive::Wall(config.wall_drive(
            drive,
            dynamics.snapshot().box_lengths.0,
            dynamics.particles(),
        )),
        Motion::Rest => return Ok(()),
    };
    sim.dynamics_mut().set_drive(typed)?;
    Ok(())
}

/// The Lees-Edwards form of [`apply_drive`]: a constant rate, an
/// oscillation from the current strain, or the stress-controlled rate with
/// the run's `box_inertia`.
fn apply_shear_drive(
    config: &RunConfig,
    sim: &Simulation,
    drive: Drive,
) -> rheodisk_boundary::Drive {
    match drive {
        Drive::Rate(r) => rheodisk_boundary::Drive::Rate(r),
        Drive::Oscillatory { amplitude, omega } => {
            rheodisk_boundary::Drive::Oscillatory { amplitude, omega }
        }
        // A fresh packing held at a stress from the first step starts at
        // rest (a creep from a quiescent state); otherwise the rate goes on
        // from the box's.
        Drive::Stress(sigma0) => rheodisk_boundary::Drive::Stress {
            sigma0,
            inertia: config.box_inertia.unwrap_or(f64::NAN),
            from_rest: sim.dynamics().steps() == 0 && config.start.is_none(),
        },
    }
}
