//! The campaign file (RON): a base run file, grids of state points, the
//! strain budget per rate, and how many chains run at once.
//!
//! ```text
//! (
//!     name: "flow-curves",
//!     base: (run: (sample_every: 0.01, checkpoint_every: 0.5)),  // a run file; the grid sets the rest
//!     grids: [
//!         (phi: [0.82], u: [0.0, 2e-4], gammadot: [1e-2, 1e-3, 1e-4], n: [1000], seeds: [1]),
//!     ],
//!     strain: [
//!         (min_rate: 1e-3, strain: 6.0, transient: 2.0, chained_transient: 1.0),
//!         (min_rate: 0.0,  strain: 3.0, transient: 1.0, chained_transient: 0.5, dt: 0.3),
//!     ],
//!     chain_rates: true,
//!     jobs: 2,
//! )
//! ```
//!
//! Beside `grids`, `protocols: [..]` lists grids of rheometer protocols
//! (amplitude and frequency sweeps, creep and recovery, stress sweeps,
//! start-up; [`crate::protocol`]);
//! a campaign may have either or both.
//!
//! The state points are the union of the grids (each grid a Cartesian
//! product `phi x u x gammadot x n x seeds`; a point in two grids is run
//! once). Points sharing `(phi, u, n, seed)` form a *chain*: its rates run
//! from high to low, each point starting from the final state of the one
//! before (with `chain_rates: true`), so that it needs a shorter transient.

use crate::error::CampaignError;
use crate::protocol::ProtocolGrid;
use rheodisk::RunConfig;
use rheodisk::potential::PotentialSpec;
use serde::{Deserialize, Serialize};

/// A campaign: everything needed to run all its state points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Campaign {
    /// Name (default folder `campaigns/<name>`).
    #[serde(default = "default_name")]
    pub name: String,
    /// One line on what the campaign is for.
    #[serde(default)]
    pub description: String,
    /// The run file every point starts from. The grid sets `system.phi`,
    /// `system.n`, the `u` of `potential`, `shear_rate` and `seed`; the strain
    /// budget sets `run.strain` and `run.transient`. Leave those at their
    /// defaults here. A tier with a `dt` sets `integrator.dt` of its points;
    /// the others run with the base's.
    #[serde(default)]
    pub base: RunConfig,
    /// The grids of steady-shear state points (at least one, unless there
    /// are protocol grids).
    #[serde(default)]
    pub grids: Vec<Grid>,
    /// The grids of rheometer protocols: amplitude and frequency sweeps,
    /// creep series, start-ups ([`crate::protocol`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub protocols: Vec<ProtocolGrid>,
    /// Strain budget by rate: the first tier (in order of decreasing
    /// `min_rate`) with `gammadot >= min_rate` applies.
    #[serde(default = "default_tiers")]
    pub strain: Vec<StrainTier>,
    /// Start every point of a chain after the first from the final state of
    /// the previous (higher) rate.
    #[serde(default = "yes")]
    pub chain_rates: bool,
    /// Chains run at once (each on one core); `rheodisk sweep --jobs`
    /// overrides it.
    #[serde(default = "one")]
    pub jobs: usize,
}

fn default_name() -> String {
    "campaign".to_owned()
}
fn default_tiers() -> Vec<StrainTier> {
    vec![StrainTier {
        min_rate: 0.0,
        strain: 20.0,
        transient: 4.0,
        chained_transient: None,
        dt: None,
    }]
}
fn yes() -> bool {
    true
}
fn one() -> usize {
    1
}

/// A Cartesian product of state-point parameters. A missing list takes the
/// base run file's value; `gammadot` must be given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// Packing fractions.
    #[serde(default)]
    pub phi: Option<Vec<f64>>,
    /// Attraction parameters `u` of Eq. 1 (`0`: purely repulsive).
    #[serde(default)]
    pub u: Option<Vec<f64>>,
    /// Shear rates (any order; each chain runs them high to low).
    pub gammadot: Vec<f64>,
    /// Numbers of disks.
    #[serde(default)]
    pub n: Option<Vec<usize>>,
    /// Seeds of the initial packings.
    #[serde(default)]
    pub seeds: Option<Vec<u64>>,
}

/// The strain budget of the rates `gammadot >= min_rate` (down to the next
/// tier).
///
/// A point started from a fresh packing runs `strain` and averages over
/// `[transient, strain]`. A point started from the previous rate's final
/// state runs `chained_transient + (strain - transient)`: the same averaging
/// window after a shorter transient. The tier's points run with timestep
/// `dt`, if given, else with the base run file's `integrator.dt`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrainTier {
    /// Smallest rate of the tier (`>= 0`).
    pub min_rate: f64,
    /// Total strain of a fresh point.
    pub strain: f64,
    /// Strain discarded before averaging, fresh point.
    pub transient: f64,
    /// Strain discarded before averaging when starting from the previous
    /// rate's state (default: `transient`).
    #[serde(default)]
    pub chained_transient: Option<f64>,
    /// Timestep of the tier's points (default: the base run file's
    /// `integrator.dt`). docs/timestep.md has which timesteps hold at slow
    /// rates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
}

impl StrainTier {
    /// `(strain, transient)` of a point, fresh or chained.
    pub fn budget(&self, chained: bool) -> (f64, f64) {
        let window = self.strain - self.transient;
        match (chained, self.chained_transient) {
            (true, Some(t)) => (t + window, t),
            _ => (self.strain, self.transient),
        }
    }

    /// Timestep of the tier's points, the base run file's `base_dt` unless
    /// the tier sets one.
    pub fn dt_or(&self, base_dt: f64) -> f64 {
        self.dt.unwrap_or(base_dt)
    }
}

impl Campaign {
    /// Parses a campaign file (without validating it). Optional fields take
    /// a bare value (`chained_transient: 1.0`, `phi: [0.82]`) as well as
    /// `Some(..)`.
    pub fn from_ron(text: &str) -> Result<Self, CampaignError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .from_str(text)
            .map_err(|e| CampaignError::Parse {
                message: e.to_string(),
            })
    }

    /// The campaign as RON (all defaults written out).
    pub fn to_ron(&self) -> String {
        let pretty = ron::ser::PrettyConfig::new().depth_limit(4);
        ron::ser::to_string_pretty(self, pretty).expect("a campaign serialises")
    }

    /// The strain tier of rate `gammadot`.
    pub fn tier(&self, gammadot: f64) -> Option<&StrainTier> {
        self.strain.iter().find(|t| gammadot >= t.min_rate)
    }

    /// Checks the campaign itself (grids, budget, base). The run files of the
    /// points are checked by [`crate::plan`].
    pub fn validate(&self) -> Result<(), CampaignError> {
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        {
            return Err(CampaignError::invalid(
                "name",
                format!("{:?}", self.name),
                "a non-empty name of letters, digits, '-', '_' and '.'",
            ));
        }
        if self.jobs == 0 {
            return Err(CampaignError::invalid("jobs", "0", "an integer >= 1"));
        }
        self.validate_base()?;
        if self.grids.is_empty() && self.protocols.is_empty() {
            return Err(CampaignError::invalid(
                "grids",
                "[]",
                "at least one grid, e.g. grids: [(phi: [0.82], u: [2e-4], gammadot: [1e-3, 1e-4])]",
            ));
        }
        for (g, grid) in self.grids.iter().enumerate() {
            grid.validate(g, self)?;
        }
        for (k, grid) in self.protocols.iter().enumerate() {
            grid.validate(k, self)?;
        }
        self.validate_tiers()?;
        Ok(())
    }

    fn validate_base(&self) -> Result<(), CampaignError> {
        let d = RunConfig::default();
        let b = &self.base;
        let set_by_grid = |field: &str, value: String, by: &str| {
            Err(CampaignError::invalid(
                field,
                value,
                format!("the default: the grid sets it per point ({by}); remove it from base"),
            ))
        };
        if b.system.phi != d.system.phi {
            return set_by_grid("base.system.phi", b.system.phi.to_string(), "grids[].phi");
        }
        if b.system.n != d.system.n {
            return set_by_grid("base.system.n", b.system.n.to_string(), "grids[].n");
        }
        if b.shear_rate != d.shear_rate {
            return set_by_grid(
                "base.shear_rate",
                b.shear_rate.to_string(),
                "grids[].gammadot",
            );
        }
        if b.seed != d.seed {
            return set_by_grid("base.seed", b.seed.to_string(), "grids[].seeds");
        }
        if b.run.strain != d.run.strain {
            return set_by_grid(
                "base.run.strain",
                b.run.strain.to_string(),
                "strain[].strain",
            );
        }
        if b.run.transient != d.run.transient {
            return set_by_grid(
                "base.run.transient",
                b.run.transient.to_string(),
                "strain[].transient",
            );
        }
        Ok(())
    }

    fn validate_tiers(&self) -> Result<(), CampaignError> {
        if self.strain.is_empty() {
            return Err(CampaignError::invalid(
                "strain",
                "[]",
                "at least one tier, e.g. strain: [(min_rate: 0.0, strain: 10.0, transient: 3.0)]",
            ));
        }
        let mut previous: Option<f64> = None;
        for (k, t) in self.strain.iter().enumerate() {
            let field = |name: &str| format!("strain[{k}].{name}");
            if !(t.min_rate.is_finite() && t.min_rate >= 0.0) {
                return Err(CampaignError::invalid(
                    field("min_rate"),
                    t.min_rate,
                    "finite and >= 0",
                ));
            }
            if let Some(p) = previous
                && !(t.min_rate < p)
            {
                return Err(CampaignError::invalid(
                    field("min_rate"),
                    t.min_rate,
                    format!("< {p} (the previous tier's): tiers go from high to low rates"),
                ));
            }
            previous = Some(t.min_rate);
            if !(t.transient.is_finite() && t.transient >= 0.0) {
                return Err(CampaignError::invalid(
                    field("transient"),
                    t.transient,
                    "finite and >= 0",
                ));
            }
            if !(t.strain.is_finite() && t.strain > t.transient) {
                return Err(CampaignError::invalid(
                    field("strain"),
                    t.strain,
                    format!(
                        "> transient = {}: the budget must be longer than the transient to leave an averaging window",
                        t.transient
                    ),
                ));
            }
            if let Some(c) = t.chained_transient
                && !(c.is_finite() && c >= 0.0 && c <= t.transient)
            {
                return Err(CampaignError::invalid(
                    field("chained_transient"),
                    c,
                    format!("0 <= chained_transient <= transient = {}", t.transient),
                ));
            }
            if let Some(dt) = t.dt {
                self.validate_tier_dt(&field("dt"), dt)?;
            }
        }
        for (g, grid) in self.grids.iter().enumerate() {
            for (i, &rate) in grid.gammadot.iter().enumerate() {
                if self.tier(rate).is_none() {
                    let lowest = self.strain.last().map_or(0.0, |t| t.min_rate);
                    return Err(CampaignError::invalid(
                        format!("grids[{g}].gammadot[{i}]"),
                        rate,
                        format!(
                            "a rate covered by a strain tier: the lowest tier starts at min_rate = {lowest}; add a tier with min_rate <= {rate}"
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

impl Campaign {
    /// A tier's timestep: positive and finite, within the stability limit of
    /// the base's potential and mass (`RunConfig::dt_limit`; the grid's `u`
    /// does not change it) and, for `VelocityVerlet`, within its damping
    /// limit.
    fn validate_tier_dt(&self, field: &str, dt: f64) -> Result<(), CampaignError> {
        let limit = self.base.dt_limit();
        if !(dt.is_finite() && dt > 0.0 && dt <= limit) {
            return Err(CampaignError::invalid(
                field,
                dt,
                format!(
                    "0 < dt <= {limit:.4} (the stability limit 2/omega_max of the base potential's stiffest contact), or no dt to use base.integrator.dt = {}",
                    self.base.integrator.dt
                ),
            ));
        }
        if let Some(limit) = self.base.dt_limit_damping()
            && dt > limit
        {
            return Err(CampaignError::invalid(
                field,
                dt,
                format!(
                    "0 < dt <= {limit:.4} with base.integrator.scheme VelocityVerlet: m / (4 b), the stability limit of damping from half-step velocities"
                ),
            ));
        }
        Ok(())
    }
}

impl Grid {
    fn validate(&self, g: usize, campaign: &Campaign) -> Result<(), CampaignError> {
        let at = format!("grids[{g}]");
        check_list(
            &at,
            "gammadot",
            &self.gammadot,
            |r| r.is_finite() && r > 0.0,
            "finite and > 0 (a sheared run needs a positive rate)",
        )?;
        self.validate_lists(&at, campaign)
    }

    /// Checks the lists `phi`, `u`, `n`, `seeds` of the grid at path `at`.
    pub(crate) fn validate_lists(
        &self,
        at: &str,
        campaign: &Campaign,
    ) -> Result<(), CampaignError> {
        if let Some(phi) = &self.phi {
            check_list(
                at,
                "phi",
                phi,
                |p| p.is_finite() && p > 0.0 && p <= 1.2,
                "0 < phi <= 1.2",
            )?;
        }
        if let Some(u) = &self.u {
            if !u.is_empty()
                && !matches!(
                    campaign.base.potential,
                    PotentialSpec::HarmonicAttractive { .. }
                )
            {
                return Err(CampaignError::invalid(
                    format!("{at}.u"),
                    format!("{u:?}"),
                    "no u list unless base.potential is HarmonicAttractive (the only potential with a u)",
                ));
            }
            check_list(
                at,
                "u",
                u,
                |x| x.is_finite() && (0.0..=0.5).contains(&x),
                "0 <= u <= 0.5",
            )?;
        }
        if let Some(n) = &self.n {
            check_list(at, "n", n, |x| x >= 2, "an integer >= 2")?;
        }
        if let Some(s) = &self.seeds {
            check_list(at, "seeds", s, |_| true, "")?;
        }
        Ok(())
    }
}

/// Checks the list `AT.name` (`at` e.g. `grids[0]`): at least one value,
/// each `ok` (else the error names the element, its value and `allowed`).
fn check_list<T: Copy + std::fmt::Display>(
    at: &str,
    name: &str,
    values: &[T],
    ok: impl Fn(T) -> bool,
    allowed: &str,
) -> Result<(), CampaignError> {
    if values.is_empty() {
        return Err(CampaignError::invalid(
            format!("{at}.{name}"),
            "[]",
            "at least one value",
        ));
    }
    match values.iter().position(|&x| !ok(x)) {
        Some(i) => Err(CampaignError::invalid(
            format!("{at}.{name}[{i}]"),
            values[i],
            allowed,
        )),
        None => Ok(()),
    }
}
