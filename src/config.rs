//! The RON run file.
//!
//! Every field has a default ([`RunConfig::default`] is the built-in default
//! run), unknown fields are errors, and [`RunConfig::validate`] names the
//! field, the value and what is allowed. The resolved configuration, with
//! seed and program version, is written beside every result.

use crate::Packing;
use rheodisk_integrate::Scheme;
use rheodisk_integrate::fire::FireParams;
use rheodisk_potential::PotentialSpec;
use serde::{Deserialize, Serialize};

/// A complete run: system, model, driving, integration and schedule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// The disks and the box.
    pub system: SystemSpec,
    /// The pair potential.
    pub potential: PotentialSpec,
    /// The pair damping.
    pub damping: DampingSpec,
    /// Imposed shear rate `gammadot >= 0` (1/time); Lees-Edwards boundaries.
    pub shear_rate: f64,
    /// Time stepping.
    pub integrator: IntegratorSpec,
    /// FIRE relaxation of the random packing before shearing (`None`: start
    /// from the random positions).
    pub relax: Option<FireParams>,
    /// Strain budget and sampling.
    pub run: RunSpec,
    /// Seed of the random packing.
    pub seed: u64,
    /// Program version that wrote this file (filled in when resolved).
    pub program_version: Option<String>,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            system: SystemSpec::default(),
            potential: PotentialSpec::default(),
            damping: DampingSpec::default(),
            shear_rate: 1e-3,
            integrator: IntegratorSpec::default(),
            relax: Some(FireParams {
                force_tolerance: 1e-6,
                max_steps: 20_000,
                dt: 0.05,
            }),
            run: RunSpec::default(),
            seed: 1,
            program_version: None,
        }
    }
}

/// The disks and the box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SystemSpec {
    /// Number of disks, `>= 2`.
    pub n: usize,
    /// Packing fraction, `0 < phi <= 1.2`.
    pub phi: f64,
    /// Large-to-small diameter ratio (small diameter 1).
    pub size_ratio: f64,
    /// Fraction of small disks.
    pub small_fraction: f64,
    /// Box aspect ratio `L_y / L_x`.
    pub aspect: f64,
    /// Mass of every disk.
    pub mass: f64,
}

impl Default for SystemSpec {
    fn default() -> Self {
        Self {
            n: 1000,
            phi: 0.82,
            size_ratio: 1.4,
            small_fraction: 0.5,
            aspect: 1.0,
            mass: 1.0,
        }
    }
}

/// The pair damping, as written in a run file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum DampingSpec {
    /// `b` while disks overlap (the reference study).
    Overlap {
        /// Damping coefficient `b >= 0`.
        b: f64,
    },
    /// `b` over the whole interaction range.
    FullRange {
        /// Damping coefficient `b >= 0`.
        b: f64,
    },
    /// No damping.
    None,
}

impl Default for DampingSpec {
    fn default() -> Self {
        DampingSpec::Overlap { b: 2.0 }
    }
}

/// Time stepping.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegratorSpec {
    /// Timestep (units of `sqrt(m d_s^2 / eps)`).
    pub dt: f64,
    /// How the damping is integrated.
    pub scheme: Scheme,
    /// Neighbour-list skin (units of `d_s`).
    pub skin: f64,
    /// Thinnest skin of the active pairs, the subset of the list the pair
    /// passes evaluate (units of `d_s`; capped at `skin`). A performance
    /// setting only: the run gives the same bits for any value.
    pub active_skin: f64,
    /// Relative tolerance of the `ImplicitDamping` solve: the end-of-step
    /// velocities are right to this fraction, in the kinetic-energy norm.
    pub solve_tolerance: f64,
    /// Threads each step runs on. A performance setting only: the run gives
    /// the same bits for any number.
    pub threads: usize,
}

impl Default for IntegratorSpec {
    fn default() -> Self {
        Self {
            dt: crate::simulation::DEFAULT_DT,
            scheme: Scheme::default(),
            skin: rheodisk_neighbour::DEFAULT_SKIN,
            active_skin: rheodisk_neighbour::DEFAULT_ACTIVE_SKIN,
            solve_tolerance: rheodisk_integrate::DEFAULT_SOLVE_TOLERANCE,
            threads: 1,
        }
    }
}

/// Strain budget and sampling. Averages are taken over strain
/// `[transient, strain]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunSpec {
    /// Total strain to run.
    pub strain: f64,
    /// Strain discarded as transient before averaging.
    pub transient: f64,
    /// Strain between samples of the time series.
    pub sample_every: f64,
    /// Number of blocks for the block-average errors.
    pub blocks: usize,
    /// Strain between checkpoints.
    pub checkpoint_every: f64,
    /// Number of slabs in `y` for the local profiles of `v_x`, shear rate and
    /// `z` (written to `profile.csv`, averaged over the window); `None`: off.
    pub profile_slabs: Option<usize>,
}

impl Default for RunSpec {
    fn default() -> Self {
        Self {
            strain: 20.0,
            transient: 4.0,
            sample_every: 0.01,
            blocks: 16,
            checkpoint_every: 1.0,
            profile_slabs: None,
        }
    }
}

/// An invalid run file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A value outside what is allowed.
    #[error("{field} = {value}: allowed is {allowed}")]
    OutOfRange {
        /// Run-file path of the field, e.g. `system.phi`.
        field: String,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: String,
    },
    /// The run file is not valid RON for a run configuration.
    #[error("run file does not parse: {message}")]
    Parse {
        /// The parser's message, with position.
        message: String,
    },
}

impl ConfigError {
    /// A field outside its allowed range.
    pub fn out_of_range(field: &str, value: f64, allowed: impl Into<String>) -> Self {
        ConfigError::OutOfRange {
            field: field.to_owned(),
            value,
            allowed: allowed.into(),
        }
    }
}

impl RunConfig {
    /// Parses a RON run file (without validating it).
    pub fn from_ron(text: &str) -> Result<Self, ConfigError> {
        ron::from_str(text).map_err(|e| ConfigError::Parse {
            message: e.to_string(),
        })
    }

    /// The configuration as RON, with this program's version filled in.
    pub fn to_ron(&self) -> String {
        let mut resolved = self.clone();
        resolved.program_version = Some(crate::VERSION.to_owned());
        let pretty = ron::ser::PrettyConfig::new().depth_limit(3);
        ron::ser::to_string_pretty(&resolved, pretty).expect("a run configuration serialises")
    }

    /// The packing recipe of this run.
    pub fn packing(&self) -> Packing {
        Packing {
            n: self.system.n,
            size_ratio: self.system.size_ratio,
            small_fraction: self.system.small_fraction,
            phi: self.system.phi,
            aspect: self.system.aspect,
            seed: self.seed,
        }
    }

    /// Neighbour range of the coordination number as a multiple of `d_ij`:
    /// the potential's range (`1 + 2u` for Eq. 1).
    pub fn range_factor(&self) -> f64 {
        match self.potential {
            PotentialSpec::HarmonicAttractive { u, .. } => 1.0 + 2.0 * u,
            PotentialSpec::Hertzian { .. } => 1.0,
        }
    }

    /// Steps between samples: `sample_every / (gammadot dt)`, at least 1.
    pub fn steps_per_sample(&self) -> u64 {
        steps_for(self.run.sample_every, self.shear_rate, self.integrator.dt)
    }

    /// Total steps of the run.
    pub fn total_steps(&self) -> u64 {
        let per = self.steps_per_sample();
        let samples = (self.run.strain / self.run.sample_every).round() as u64;
        per * samples
    }

    /// Largest stable timestep: `2 / omega_max` with
    /// `omega_max = sqrt(12 k / m)`, `k` the contact stiffness of the
    /// stiffest pair and 12 a bound on the effective stiffness of a disk
    /// with six contacts acting together (`2 k` each, reduced mass).
    pub fn dt_limit(&self) -> f64 {
        let stiffness = match self.potential {
            PotentialSpec::HarmonicAttractive { eps, .. } => 2.0 * eps,
            PotentialSpec::Hertzian { eps } => 1.5 * eps * 0.1_f64.sqrt(),
        };
        2.0 / (12.0 * stiffness / self.system.mass).sqrt()
    }

    /// Largest stable timestep of the explicit damping of
    /// [`Scheme::VelocityVerlet`], `m / (4 b)`; `None` for the implicit
    /// scheme (A-stable in the damping), the pairwise split (whose pair
    /// relaxation is A-stable too) or without damping.
    ///
    /// Damping from half-step velocities is stable while `dt beta < 2`, with
    /// `beta` the largest eigenvalue of `M^-1 B`, `B` the damping matrix of the
    /// contact network. Measured in sheared packings (N = 200, gammadot =
    /// 1e-2; unstable shows as a dissipation 20-2000 times the power input
    /// or a blow-up): stable up to `b dt / m` = 0.3 at phi 0.82, 0.35 at
    /// 0.84, 0.32 at 1.0 and 0.30 at 1.2, unstable from 0.4, 0.4, 0.35 and
    /// 0.32, i.e. `beta` up to 6.7 `b / m`; the bound `beta <= 8 b / m`
    /// keeps a 20 % margin at phi = 1.2.
    pub fn dt_limit_damping(&self) -> Option<f64> {
        let b = match self.damping {
            DampingSpec::Overlap { b } | DampingSpec::FullRange { b } => b,
            DampingSpec::None => 0.0,
        };
        (self.integrator.scheme == Scheme::VelocityVerlet && b > 0.0)
            .then(|| self.system.mass / (4.0 * b))
    }

    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        use ConfigError as E;
        self.packing().validate()?;
        let s = &self.system;
        if !(s.mass.is_finite() && s.mass > 0.0) {
            return Err(E::out_of_range("system.mass", s.mass, "finite and > 0"));
        }
        match self.potential {
            PotentialSpec::HarmonicAttractive { u, eps } => {
                if !(u.is_finite() && u >= 0.0) {
                    return Err(E::out_of_range("potential.u", u, "finite and >= 0"));
                }
                if !(u <= 0.5) {
                    return Err(E::out_of_range(
                        "potential.u",
                        u,
                        "u <= 0.5 (the shell must stay short-ranged)",
                    ));
                }
                check_positive("potential.eps", eps)?;
            }
            PotentialSpec::Hertzian { eps } => check_positive("potential.eps", eps)?,
        }
        match self.damping {
            DampingSpec::Overlap { b } | DampingSpec::FullRange { b } => {
                if !(b.is_finite() && b >= 0.0) {
                    return Err(E::out_of_range("damping.b", b, "finite and >= 0"));
                }
            }
            DampingSpec::None => {}
        }
        if !(self.shear_rate.is_finite() && self.shear_rate > 0.0) {
            return Err(E::out_of_range(
                "shear_rate",
                self.shear_rate,
                "finite and > 0 (a sheared run needs a rate)",
            ));
        }
        let dt = self.integrator.dt;
        check_positive("integrator.dt", dt)?;
        let limit = self.dt_limit();
        if dt > limit {
            return Err(E::out_of_range(
                "integrator.dt",
                dt,
                format!(
                    "0 < dt <= {limit:.4} (stability limit 2/omega_max of the stiffest contact)"
                ),
            ));
        }
        if let Some(limit) = self.dt_limit_damping()
            && dt > limit
        {
            return Err(E::out_of_range(
                "integrator.dt",
                dt,
                format!(
                    "0 < dt <= {limit:.4} with scheme VelocityVerlet: m / (4 b), the stability limit of damping from half-step velocities (ImplicitDamping and PairwiseSplit have none)"
                ),
            ));
        }
        check_positive("integrator.skin", self.integrator.skin)?;
        check_positive("integrator.active_skin", self.integrator.active_skin)?;
        if self.integrator.threads == 0 {
            return Err(E::out_of_range(
                "integrator.threads",
                0.0,
                "threads >= 1".to_owned(),
            ));
        }
        let tol = self.integrator.solve_tolerance;
        let max_tol = rheodisk_integrate::MAX_SOLVE_TOLERANCE;
        if !(tol > 0.0 && tol <= max_tol) {
            return Err(E::out_of_range(
                "integrator.solve_tolerance",
                tol,
                format!("0 < solve_tolerance <= {max_tol}"),
            ));
        }
        let r = &self.run;
        check_positive("run.strain", r.strain)?;
        check_positive("run.sample_every", r.sample_every)?;
        check_positive("run.checkpoint_every", r.checkpoint_every)?;
        if !(r.transient.is_finite() && r.transient >= 0.0 && r.transient < r.strain) {
            return Err(E::out_of_range(
                "run.transient",
                r.transient,
                format!("0 <= transient < run.strain = {}", r.strain),
            ));
        }
        if r.blocks < 2 {
            return Err(E::out_of_range(
                "run.blocks",
                r.blocks as f64,
                "an integer >= 2",
            ));
        }
        let window_samples = ((r.strain - r.transient) / r.sample_every).floor();
        let needed = 2.0 * r.blocks as f64;
        if window_samples < needed {
            return Err(E::out_of_range(
                "run.sample_every",
                r.sample_every,
                format!(
                    "at most (strain - transient) / (2 blocks) = {} so that the averaging window [{}, {}] holds 2 samples per block",
                    (r.strain - r.transient) / needed,
                    r.transient,
                    r.strain
                ),
            ));
        }
        if r.profile_slabs == Some(0) {
            return Err(E::out_of_range(
                "run.profile_slabs",
                0.0,
                "Some(k) with k >= 1, or None",
            ));
        }
        if let Some(f) = &self.relax {
            check_positive("relax.force_tolerance", f.force_tolerance)?;
            check_positive("relax.dt", f.dt)?;
        }
        Ok(())
    }
}

fn check_positive(field: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::out_of_range(field, value, "finite and > 0"))
    }
}

/// Steps for a strain interval at rate `gammadot` and timestep `dt`, at least 1.
pub fn steps_for(strain: f64, shear_rate: f64, dt: f64) -> u64 {
    ((strain / (shear_rate * dt)).round() as u64).max(1)
}
