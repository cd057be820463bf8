//! The campaign table: one row a finished state point, as CSV that pandas
//! reads as it is (`pandas.read_csv("table.csv")`).
//!
//! Columns: `phi, u, gammadot, N, seed` (the state point); `sigma, sigma_err`
//! and its parts `sigma_kinetic, sigma_conservative, sigma_dissipative`;
//! `pressure, pressure_err`; `z, z_err` (neighbours within the interaction
//! range) and `z_contact, z_contact_err` (overlaps); `strain_start,
//! strain_end` (the averaging window, strain measured from the start of the
//! point's run); `energy_balance` (power in over power dissipated);
//! `slow_fraction, slow_fraction_err, rate_ratio` (the band measure of
//! points run with `run.profile_slabs`, empty for the others);
//! `energy_ledger_closed, energy_ledger_err` (the closed energy balance of
//! points run with `run.energy_ledger`, empty for the others);
//! `wall_seconds`; `started_from` (`packing`, or the id of the point whose
//! final state the run started from); `steps`; `id` (the point's directory).
//!
//! The row of a finished run is `rheodisk_campaign::table::row`.

use crate::error::TableError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// File name of the table in a campaign folder.
pub const TABLE_FILE: &str = "table.csv";

/// One row of the campaign table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableRow {
    /// Packing fraction.
    pub phi: f64,
    /// Attraction parameter.
    pub u: f64,
    /// Shear rate.
    pub gammadot: f64,
    /// Number of disks.
    #[serde(rename = "N")]
    pub n: usize,
    /// Seed.
    pub seed: u64,
    /// Shear stress `sigma = -P_xy`, mean over the window.
    pub sigma: f64,
    /// Its block-average standard error.
    pub sigma_err: f64,
    /// Kinetic part of `sigma`.
    pub sigma_kinetic: f64,
    /// Conservative pair part of `sigma`.
    pub sigma_conservative: f64,
    /// Dissipative pair part of `sigma`.
    pub sigma_dissipative: f64,
    /// Pressure.
    pub pressure: f64,
    /// Its standard error.
    pub pressure_err: f64,
    /// Coordination number (neighbours within `(1 + 2u) d_ij`).
    pub z: f64,
    /// Its standard error.
    pub z_err: f64,
    /// Overlapping contacts per disk.
    pub z_contact: f64,
    /// Its standard error.
    pub z_contact_err: f64,
    /// Start of the averaging window (strain since the point's run began).
    pub strain_start: f64,
    /// End of the averaging window.
    pub strain_end: f64,
    /// `power_in / dissipation` over the window.
    pub energy_balance: f64,
    /// Band measure (points with `run.profile_slabs`; empty otherwise,
    /// which pandas reads as NaN): the mean fraction of the height whose
    /// local rate is below a tenth of the imposed one, frame by frame (see
    /// `rheodisk_observe::Band`).
    #[serde(default)]
    pub slow_fraction: Option<f64>,
    /// Its block-average standard error.
    #[serde(default)]
    pub slow_fraction_err: Option<f64>,
    /// Band measure: the ratio of the fastest to the slowest (smoothed)
    /// slab rate, frame by frame; about 1 for homogeneous flow.
    #[serde(default)]
    pub rate_ratio: Option<f64>,
    /// Points with `run.energy_ledger` (empty otherwise): the window's
    /// closed energy balance from the work and dissipation integrated at
    /// every step (docs/energy-ledger.md).
    #[serde(default)]
    pub energy_ledger_closed: Option<f64>,
    /// Its standard error over the blocks.
    #[serde(default)]
    pub energy_ledger_err: Option<f64>,
    /// Wall time of the point's run, seconds.
    pub wall_seconds: f64,
    /// `packing`, or the id of the point it started from.
    pub started_from: String,
    /// Steps run.
    pub steps: u64,
    /// Id of the point (its directory under `workspace/`).
    pub id: String,
}

/// The table as CSV text (header and rows in the given order).
pub fn to_csv(rows: &[TableRow]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    if rows.is_empty() {
        // A header-only table still tells pandas the columns.
        w.write_record(COLUMNS).expect("writes to memory");
    }
    for r in rows {
        w.serialize(r).expect("a row serialises");
    }
    String::from_utf8(w.into_inner().expect("writes to memory")).expect("CSV is UTF-8")
}

/// Column names, in order.
pub const COLUMNS: [&str; 28] = [
    "phi",
    "u",
    "gammadot",
    "N",
    "seed",
    "sigma",
    "sigma_err",
    "sigma_kinetic",
    "sigma_conservative",
    "sigma_dissipative",
    "pressure",
    "pressure_err",
    "z",
    "z_err",
    "z_contact",
    "z_contact_err",
    "strain_start",
    "strain_end",
    "energy_balance",
    "slow_fraction",
    "slow_fraction_err",
    "rate_ratio",
    "energy_ledger_closed",
    "energy_ledger_err",
    "wall_seconds",
    "started_from",
    "steps",
    "id",
];

/// Writes the table atomically (temporary file and rename; the temporary
/// name is unique to this process, so concurrent writers never share it).
pub fn write(path: &Path, rows: &[TableRow]) -> Result<(), TableError> {
    let tmp = path.with_extension(format!("csv.{}.tmp", std::process::id()));
    std::fs::write(&tmp, to_csv(rows)).map_err(TableError::io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(TableError::io(path))
}

/// Reads a campaign table.
pub fn read(path: &Path) -> Result<Vec<TableRow>, TableError> {
    let text = std::fs::read_to_string(path).map_err(TableError::io(path))?;
    from_csv(&text).map_err(|message| TableError::Format {
        path: path.to_owned(),
        message,
    })
}

/// Parses a campaign table from CSV text.
pub fn from_csv(text: &str) -> Result<Vec<TableRow>, String> {
    let mut r = csv::Reader::from_reader(text.as_bytes());
    r.deserialize()
        .enumerate()
        .map(|(i, row)| row.map_err(|e| format!("row {}: {e}", i + 1)))
        .collect()
}
