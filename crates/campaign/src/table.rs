//! The campaign table (CSV, one row a finished steady-shear point): the
//! rows, columns and CSV are `rheodisk_table::table`, re-exported here;
//! [`row`], the row of a finished point from its run's summary, is the
//! campaign's.

pub use rheodisk_table::table::*;

use crate::plan::PlannedPoint;
use rheodisk::run::Summary;

/// The row of a finished point.
pub fn row(point: &PlannedPoint, s: &Summary) -> TableRow {
    TableRow {
        phi: point.point.phi,
        u: point.point.u,
        gammadot: point.point.gammadot,
        n: point.point.n,
        seed: point.point.seed,
        sigma: s.sigma.mean,
        sigma_err: s.sigma.err,
        sigma_kinetic: s.sigma_kinetic.mean,
        sigma_conservative: s.sigma_conservative.mean,
        sigma_dissipative: s.sigma_dissipative.mean,
        pressure: s.pressure.mean,
        pressure_err: s.pressure.err,
        z: s.z.mean,
        z_err: s.z.err,
        z_contact: s.z_contact.mean,
        z_contact_err: s.z_contact.err,
        strain_start: s.window[0],
        strain_end: s.window[1],
        energy_balance: s.energy_balance,
        slow_fraction: s.band.map(|b| b.slow_fraction.mean),
        slow_fraction_err: s.band.map(|b| b.slow_fraction.err),
        rate_ratio: s.band.map(|b| b.rate_ratio.mean),
        energy_ledger_closed: s.energy_ledger.map(|b| b.closed),
        energy_ledger_err: s.energy_ledger.map(|b| b.error),
        wall_seconds: s.wall_seconds,
        started_from: point.started_from(),
        steps: s.steps,
        id: point.id.clone(),
    }
}
