//! The tables of a rheodisk campaign, as CSV that pandas reads as it is:
//!
//! - [`table`]: the campaign table, `table.csv`, one row a finished
//!   steady-shear point;
//! - [`protocol_table`]: the protocol table, `protocols.csv`, one row a
//!   finished rheometer protocol point (a stage for a stress sweep), with
//!   the columns computed over several rows ([`protocol_table::fill_groups`]).
//!
//! Only the rows, their columns and their CSV: nothing here depends on the
//! simulator, so what reads a table (the figures, the fits) builds without
//! it. The rows of a finished run are made by `rheodisk-campaign`, which
//! re-exports this crate's items where they were before.
//!
//! ```
//! use rheodisk_table::table::{self, TableRow};
//! let text = table::to_csv(&[]);
//! assert!(text.starts_with("phi,u,gammadot,N,seed,sigma,"));
//! assert_eq!(table::from_csv(&text).unwrap(), Vec::<TableRow>::new());
//! ```

#![warn(missing_docs)]

mod error;
pub mod protocol_table;
pub mod table;

pub use error::TableError;
pub use protocol_table::{PROTOCOL_TABLE_FILE, ProtocolRow};
pub use table::{TABLE_FILE, TableRow};
