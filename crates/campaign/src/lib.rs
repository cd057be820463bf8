//! Campaigns of rheodisk runs: from a grid of state points to the campaign
//! table.
//!
//! - [`spec`]: the campaign file (RON): base run file, grids
//!   `phi x u x gammadot x N x seeds`, strain budget per rate, jobs.
//! - [`plan`]: the campaign's chains of state points (one chain a
//!   `(phi, u, N, seed)`, rates from high to low), each point with its
//!   complete, validated run file.
//! - [`sweep`]: the campaign folder (also a signac/row workspace), running
//!   chains several at once, skipping finished points, resuming unfinished
//!   ones, rewriting the table as points finish.
//! - [`table`]: the campaign table (CSV, one row a steady-shear point).
//! - [`protocol`]: rheometer protocols as grids (amplitude and frequency
//!   sweeps, creep series with recovery, stress sweeps up and down,
//!   start-ups); [`protocol_table`]: their table.
//!
//! The tables' rows, columns and CSV are the crate `rheodisk-table`
//! (re-exported in [`table`] and [`protocol_table`]); what this crate adds
//! is the rows of a finished run.
//! - [`presets`]: the campaigns shipped with the program.
//!
//! ```
//! use rheodisk_campaign::{Campaign, Plan};
//! let c = Campaign::from_ron(r#"(
//!     grids: [(phi: [0.82], u: [0.0, 2e-4], gammadot: [1e-2, 1e-3])],
//!     strain: [(min_rate: 0.0, strain: 4.0, transient: 2.0, chained_transient: Some(1.0))],
//! )"#).unwrap();
//! let plan = Plan::new(&c).unwrap();
//! assert_eq!(plan.chains.len(), 2);
//! let second = &plan.chains[0].points[1];
//! assert_eq!(second.id, "phi0.82_u0_gd0.001_N1000_s1");
//! assert_eq!(second.previous.as_deref(), Some("phi0.82_u0_gd0.01_N1000_s1"));
//! assert_eq!((second.config.run.strain, second.config.run.transient), (3.0, 1.0));
//! ```

#![warn(missing_docs)]

mod error;
pub mod plan;
pub mod presets;
pub mod protocol;
mod protocol_sweep;
pub mod protocol_table;
pub mod spec;
pub mod sweep;
pub mod table;

pub use error::CampaignError;
pub use plan::{Chain, Plan, PlannedPoint, StatePoint};
pub use protocol::{Direction, Protocol, ProtocolGrid, ProtocolPoint, Stresses};
pub use protocol_table::ProtocolRow;
pub use rheodisk_table::TableError;
pub use spec::{Campaign, Grid, StrainTier};
pub use sweep::{Monitor, Start, SweepReport};
pub use table::TableRow;
