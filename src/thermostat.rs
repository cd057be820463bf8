//! The thermostat of a run file: what a user writes, its checks, and the
//! runtime thermostat it becomes (see `rheodisk_integrate::thermostat` and
//! docs/thermostat.md).

use crate::config::{BoundarySpec, ConfigError, RunConfig};
use rheodisk_integrate::{Dpd, Langevin, Thermostat};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The thermostat, as written in a run file (`thermostat: ...`; absent:
/// `None`). Temperatures in units of `eps` (`k_B = 1`); the random numbers
/// follow the run's `seed`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ThermostatSpec {
    /// Athermal (the reference study): no thermostat.
    #[default]
    None,
    /// Langevin on the peculiar velocities:
    /// `Langevin(temperature: 0.01, friction: 1.0)`.
    Langevin {
        /// Temperature `T >= 0`.
        temperature: f64,
        /// Friction rate `> 0` (1/time).
        friction: f64,
    },
    /// Pairwise DPD thermostat:
    /// `Dpd(temperature: 0.01, friction: 1.0, cutoff: Some(1.0))`.
    Dpd {
        /// Temperature `T >= 0`.
        temperature: f64,
        /// Pair friction `gamma > 0` (`m / time`).
        friction: f64,
        /// Cutoff of the weight `1 - r / r_c` (`None`: each pair's
        /// interaction range).
        #[serde(default)]
        cutoff: Option<f64>,
    },
}

impl ThermostatSpec {
    /// True for `None` (then the resolved run file leaves the field out).
    pub fn is_none(&self) -> bool {
        matches!(self, ThermostatSpec::None)
    }

    /// The runtime thermostat with the run's seed (`None` for `None`).
    pub fn runtime(&self, seed: u64) -> Option<Arc<dyn Thermostat>> {
        match *self {
            ThermostatSpec::None => None,
            ThermostatSpec::Langevin {
                temperature,
                friction,
            } => Some(Arc::new(Langevin {
                temperature,
                friction,
                seed,
            })),
            ThermostatSpec::Dpd {
                temperature,
                friction,
                cutoff,
            } => Some(Arc::new(Dpd {
                temperature,
                friction,
                cutoff,
                seed,
            })),
        }
    }

    /// Checks the thermostat of `config`, naming the first bad field.
    pub fn validate(&self, config: &RunConfig) -> Result<(), ConfigError> {
        use ConfigError as E;
        let (kind, temperature, friction) = match *self {
            ThermostatSpec::None => return Ok(()),
            ThermostatSpec::Langevin {
                temperature,
                friction,
            } => ("Langevin", temperature, friction),
            ThermostatSpec::Dpd {
                temperature,
                friction,
                ..
            } => ("Dpd", temperature, friction),
        };
        if !(temperature.is_finite() && temperature >= 0.0) {
            return Err(E::out_of_range(
                &format!("thermostat.{kind}.temperature"),
                temperature,
                "finite and >= 0 (units of eps, k_B = 1)",
            ));
        }
        if !(friction.is_finite() && friction > 0.0) {
            return Err(E::out_of_range(
                &format!("thermostat.{kind}.friction"),
                friction,
                "finite and > 0",
            ));
        }
        if let ThermostatSpec::Dpd {
            cutoff: Some(rc), ..
        } = *self
        {
            // Every pair closer than its own range is in the neighbour
            // list; the closest pair type's range bounds a common cutoff.
            let small = config.system.size_ratio.min(1.0);
            let limit = config.range_factor() * small;
            if !(rc > 0.0 && rc <= limit) {
                return Err(E::out_of_range(
                    "thermostat.Dpd.cutoff",
                    rc,
                    format!(
                        "Some(r_c) with 0 < r_c <= {limit:.6}, the interaction range of the smallest pair (the pairs the neighbour list holds), or None (each pair's range)"
                    ),
                ));
            }
        }
        if matches!(config.boundary, BoundarySpec::Walls { .. }) {
            let why = match self {
                ThermostatSpec::Langevin { .. } => {
                    "no Langevin thermostat between rough walls: it acts on the velocity relative to the streaming profile gammadot y, which walls do not impose (use boundary: LeesEdwards)"
                }
                _ => {
                    "no DPD thermostat between rough walls: its impulses on wall disks would not enter the walls' force balance (use boundary: LeesEdwards)"
                }
            };
            return Err(E::out_of_range(
                &format!("thermostat.{kind}.temperature"),
                temperature,
                why,
            ));
        }
        Ok(())
    }
}
