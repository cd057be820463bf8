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
    /// A thermostat (`None`, the default, leaves the run athermal and out of
    /// the resolved file; see [`crate::thermostat::ThermostatSpec`]).
    #[serde(skip_serializing_if = "crate::thermostat::ThermostatSpec::is_none")]
    pub thermostat: crate::thermostat::ThermostatSpec,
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
    /// The box: Lees-Edwards (default) or rough walls.
    pub boundary: BoundarySpec,
    /// A protocol of stages, each with its drive and length, run one after
    /// the other with the state carried over exactly (empty: one stage at
    /// `shear_rate` for `run.strain`). Samples and checkpoints keep the
    /// clock of `shear_rate` and `run.sample_every`: a sample every
    /// `sample_every / shear_rate` in time, in every stage.
    pub stages: Vec<Stage>,
    /// Start from the final state of another run folder (its checkpoint)
    /// instead of a fresh packing; the folder is recorded here as given.
    pub start: Option<String>,
    /// The frame of a trajectory `start` begins from (negative: from the
    /// end; `None`: the last); the resolved file records the index.
    pub start_frame: Option<i64>,
    /// Inertia `mu` of the Lees-Edwards box's rate under a `Stress` stage
    /// (units `m`): the rate obeys `mu dgammadot/dt = sigma0 - sigma_xy`
    /// (docs/protocols.md). Stable for `mu >=`
    /// [`RunConfig::box_inertia_limit`]; required by a stress stage under
    /// Lees-Edwards.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub box_inertia: Option<f64>,
    /// Extensions of the run (`rheodisk run --resume DIR --strain S`), in
    /// order: the strain it had before each.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub history: Vec<Extension>,
    /// Program version that wrote this file (filled in when resolved).
    pub program_version: Option<String>,
}

impl RunConfig {
    /// This run lengthened to the total strain `strain`: `run.strain`
    /// becomes `strain` and the extension is recorded in `history`.
    pub fn extended(&self, strain: f64) -> RunConfig {
        let mut config = self.clone();
        config.run.strain = strain;
        config.history.push(Extension {
            strain: self.run.strain,
            to_strain: strain,
            program_version: crate::VERSION.to_owned(),
        });
        config
    }
}

/// One extension of a run to a longer strain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Extension {
    /// `run.strain` before the extension.
    pub strain: f64,
    /// `run.strain` after it.
    pub to_strain: f64,
    /// Program version that extended the run.
    pub program_version: String,
}

/// The box of a run.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum BoundarySpec {
    /// Lees-Edwards at the imposed rate (the study's flow curves).
    #[default]
    LeesEdwards,
    /// Periodic in `x`, between two rough walls cut from the relaxed
    /// packing (see [`crate::walls`]): the bottom wall fixed, the top one
    /// driven by the stage's drive. `system.n` counts the wall disks too.
    Walls {
        /// Thickness of each wall (units of `d_s`), at least the largest
        /// interaction range.
        thickness: f64,
        /// Mass of the top wall under a stress drive (`None`: the mass of
        /// its disks).
        mass: Option<f64>,
    },
}

/// One stage of a protocol.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stage {
    /// What drives the flow.
    pub drive: Drive,
    /// Length in strain (rate drives only).
    #[serde(default)]
    pub strain: Option<f64>,
    /// Length in time.
    #[serde(default)]
    pub time: Option<f64>,
}

/// The drive of a stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Drive {
    /// Imposed rate `gammadot` (Lees-Edwards, or the top wall at
    /// `v_w = gammadot l_y`).
    Rate(f64),
    /// Imposed shear stress `sigma0`: between walls the top wall pulled by
    /// `F0 = sigma0 L_x`; under Lees-Edwards the rate as a dynamical variable,
    /// `mu dgammadot/dt = sigma0 - sigma_xy` with `mu` the run's
    /// `box_inertia` (creep, recovery at `Stress(0.0)`, stress sweeps).
    Stress(f64),
    /// Oscillatory strain `gamma(t) = gamma_start + amplitude sin(omega t)`
    /// (Lees-Edwards only), `t` from the stage's start; its length is given
    /// in time (`cycles 2 pi / omega` for whole cycles). The moduli per cycle
    /// go to `oscillation.csv` and the summary.
    Oscillatory {
        /// Strain amplitude `gamma_0 > 0`.
        amplitude: f64,
        /// Angular frequency `omega > 0` (1/time).
        omega: f64,
    },
}

/// Fewest steps a cycle of an oscillatory stage may have.
pub const MIN_STEPS_PER_CYCLE: f64 = 20.0;
/// Fewest samples a cycle of an oscillatory stage may have (the harmonic
/// fit of [`rheo_models::oscillatory`] has 12 coefficients).
pub const MIN_SAMPLES_PER_CYCLE: f64 = 16.0;
/// Largest coordination number the stability bound of the stress
/// controller assumes ([`RunConfig::box_inertia_limit`]).
pub const CONTROL_MAX_CONTACTS: f64 = 8.0;

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            system: SystemSpec::default(),
            potential: PotentialSpec::default(),
            damping: DampingSpec::default(),
            thermostat: crate::thermostat::ThermostatSpec::None,
            shear_rate: 1e-3,
            integrator: IntegratorSpec::default(),
            relax: Some(FireParams {
                force_tolerance: 1e-6,
                max_steps: 20_000,
                dt: 0.05,
            }),
            run: RunSpec::default(),
            seed: 1,
            boundary: BoundarySpec::LeesEdwards,
            stages: Vec::new(),
            start: None,
            start_frame: None,
            box_inertia: None,
            history: Vec::new(),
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

impl DampingSpec {
    /// The damping coefficient `b` of a pair in contact (0 without damping).
    pub fn coefficient(&self) -> f64 {
        match *self {
            DampingSpec::Overlap { b } | DampingSpec::FullRange { b } => b,
            DampingSpec::None => 0.0,
        }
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
    /// Strain between the time-resolved profiles of `profiles.csv`
    /// (`None`: a quarter of `checkpoint_every`); at least `sample_every`.
    pub profile_every: Option<f64>,
    /// A trajectory file of frames every `every` of strain
    /// (`Some((every: 0.05, format: Gsd))`; see [`crate::trajectory`]).
    pub trajectory: Option<crate::trajectory::TrajectorySpec>,
    /// Integrate the work of the drive, the dissipated energy and a
    /// thermostat's heat at every step (the energy ledger,
    /// docs/energy-ledger.md): the time series gains the columns `work_in`,
    /// `dissipated` and `heat_in`, the summary the closed balance
    /// `energy_ledger`. Costs about an eighth of a step; the trajectory is the
    /// same, bit for bit.
    pub energy_ledger: bool,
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
            profile_every: None,
            trajectory: None,
            energy_ledger: false,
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
        // A UTF-8 byte-order mark (some editors write one) is not RON.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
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
        self.potential.range_factor().unwrap_or(f64::NAN)
    }

    /// Steps between samples: `sample_every / (gammadot dt)`, at least 1.
    pub fn steps_per_sample(&self) -> u64 {
        steps_for(self.run.sample_every, self.shear_rate, self.integrator.dt)
    }

    /// Total steps of the run: `strain / (gammadot dt)` rounded to a whole
    /// number of samples, so the run's strain is `run.strain` to within half
    /// a sample whatever the rounding of `sample_every` to whole steps.
    pub fn total_steps(&self) -> u64 {
        let per = self.steps_per_sample() as f64;
        let steps = self.run.strain / (self.shear_rate * self.integrator.dt);
        (per * (steps / per).round().max(1.0)) as u64
    }

    /// The strain between samples once rounded to whole steps.
    pub fn sample_strain(&self) -> f64 {
        self.steps_per_sample() as f64 * self.shear_rate * self.integrator.dt
    }

    /// What the run will cost, estimated before anything is allocated:
    /// memory (about [`BYTES_PER_DISK`] a disk), steps, samples kept.
    pub fn estimate(&self) -> Estimate {
        let steps = if self.stages.is_empty() {
            self.total_steps()
        } else {
            self.schedule_steps()
        };
        let strain = steps as f64 * self.shear_rate * self.integrator.dt;
        let trajectory_bytes = self.run.trajectory.map_or(0.0, |t| {
            (strain / t.every).floor()
                * self.system.n as f64
                * crate::trajectory::BYTES_PER_DISK_FRAME
        });
        Estimate {
            memory_bytes: self.system.n as f64 * BYTES_PER_DISK,
            steps,
            samples: steps / self.steps_per_sample().max(1),
            core_hours: steps as f64 * self.system.n as f64 * 40e-9 / 3600.0,
            trajectory_bytes,
        }
    }

    /// Largest stable timestep: `2 / omega_max` with
    /// `omega_max = sqrt(12 k / m)`, `k` the contact stiffness of the
    /// stiffest pair and 12 a bound on the effective stiffness of a disk
    /// with six contacts acting together (`2 k` each, reduced mass).
    pub fn dt_limit(&self) -> f64 {
        let stiffness = self.potential.contact_stiffness().unwrap_or(f64::NAN);
        contact_dt_limit(stiffness, self.system.mass)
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
        let b = self.damping.coefficient();
        (self.integrator.scheme == Scheme::VelocityVerlet)
            .then(|| damping_dt_limit(b, self.system.mass))
            .flatten()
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
        check_dt(dt, self.dt_limit(), self.dt_limit_damping())?;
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
        let step_strain = self.shear_rate * dt;
        if r.sample_every < step_strain * (1.0 - 1e-9) {
            return Err(E::out_of_range(
                "run.sample_every",
                r.sample_every,
                format!(
                    "at least one step, shear_rate dt = {step_strain:e} (samples fall on whole steps)"
                ),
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
        if let Some(k) = r.profile_slabs
            && !(2..=MAX_PROFILE_SLABS).contains(&k)
        {
            return Err(E::out_of_range(
                "run.profile_slabs",
                k as f64,
                format!("Some(k) with 2 <= k <= {MAX_PROFILE_SLABS}, or None"),
            ));
        }
        if let Some(every) = r.profile_every
            && !(every.is_finite() && every >= r.sample_every)
        {
            return Err(E::out_of_range(
                "run.profile_every",
                every,
                format!("finite and >= run.sample_every = {}", r.sample_every),
            ));
        }
        if let Some(t) = &r.trajectory {
            t.validate(r.sample_every)?;
        }
        self.thermostat.validate(self)?;
        self.validate_protocol()?;
        self.validate_resources()?;
        if let Some(f) = &self.relax {
            check_positive("relax.force_tolerance", f.force_tolerance)?;
            check_positive("relax.dt", f.dt)?;
        }
        Ok(())
    }
}

/// Most slabs a profile may have.
pub const MAX_PROFILE_SLABS: usize = 10_000;
/// Memory a run needs per disk, bytes: a bound on the peak resident set of
/// `rheodisk bench` (about 400 B a disk at N = 1e4) with room for the
/// observers and the checkpoint's copy of the state.
pub const BYTES_PER_DISK: f64 = 2000.0;
/// Most steps a run may have (1e12: 11 core-years at N = 1000).
pub const MAX_STEPS: u64 = 1_000_000_000_000;
/// Most samples a run may keep (the time series lives in the checkpoint).
pub const MAX_SAMPLES: u64 = 2_000_000;
/// Largest trajectory file a run may write, bytes (100 GB).
pub const MAX_TRAJECTORY_BYTES: f64 = 1e11;

/// The cost of a run, estimated from its configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Memory, bytes.
    pub memory_bytes: f64,
    /// Steps.
    pub steps: u64,
    /// Samples of the time series.
    pub samples: u64,
    /// Core-hours at 40 ns per atom-step (the default scheme on an AMD
    /// EPYC Zen 1 core).
    pub core_hours: f64,
    /// Size of the trajectory file, bytes (0 without one).
    pub trajectory_bytes: f64,
}

/// Memory available to a new process (Linux `MemAvailable`), bytes.
fn available_memory() -> Option<f64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

impl RunConfig {
    /// The largest interaction range of a pair (the large disks').
    pub fn max_range(&self) -> f64 {
        self.range_factor() * self.system.size_ratio
    }

    /// Checks that the run fits the machine and the documented limits,
    /// from the estimate, before anything is allocated.
    fn validate_resources(&self) -> Result<(), ConfigError> {
        use ConfigError as E;
        let e = self.estimate();
        if let Some(free) = available_memory()
            && e.memory_bytes > free
        {
            return Err(E::out_of_range(
                "system.n",
                self.system.n as f64,
                format!(
                    "a run that fits in memory: about {:.1} GB needed ({BYTES_PER_DISK} B a disk), {:.1} GB available",
                    e.memory_bytes / 1e9,
                    free / 1e9
                ),
            ));
        }
        if e.steps > MAX_STEPS {
            return Err(E::out_of_range(
                "run.strain",
                self.run.strain,
                format!(
                    "a run of at most {MAX_STEPS:e} steps: this one is {:.3e} steps (strain / (shear_rate dt)), about {:.2e} core-hours",
                    e.steps as f64, e.core_hours
                ),
            ));
        }
        if e.samples > MAX_SAMPLES {
            return Err(E::out_of_range(
                "run.sample_every",
                self.run.sample_every,
                format!(
                    "at most {MAX_SAMPLES} samples in a run (the time series lives in the checkpoint): this one takes {}",
                    e.samples
                ),
            ));
        }
        if let Some(t) = &self.run.trajectory
            && e.trajectory_bytes > MAX_TRAJECTORY_BYTES
        {
            return Err(E::out_of_range(
                "run.trajectory.every",
                t.every,
                format!(
                    "a trajectory of at most {:.0} GB: this one is about {:.1} GB ({} B a disk and frame)",
                    MAX_TRAJECTORY_BYTES / 1e9,
                    e.trajectory_bytes / 1e9,
                    crate::trajectory::BYTES_PER_DISK_FRAME
                ),
            ));
        }
        Ok(())
    }

    /// Checks the boundary and the stages.
    fn validate_protocol(&self) -> Result<(), ConfigError> {
        use ConfigError as E;
        let walls = match self.boundary {
            BoundarySpec::LeesEdwards => false,
            BoundarySpec::Walls { thickness, mass } => {
                let range = self.max_range();
                if !(thickness.is_finite() && thickness >= range) {
                    return Err(E::out_of_range(
                        "boundary.Walls.thickness",
                        thickness,
                        format!(
                            "finite and at least the largest interaction range, size_ratio (1 + 2u) = {range:.4}"
                        ),
                    ));
                }
                if let Some(m) = mass
                    && !(m.is_finite() && m > 0.0)
                {
                    return Err(E::out_of_range(
                        "boundary.Walls.mass",
                        m,
                        "finite and > 0 (or None: the mass of the wall's disks)",
                    ));
                }
                if self.integrator.scheme == Scheme::PairwiseSplit {
                    return Err(E::out_of_range(
                        "integrator.scheme",
                        f64::NAN,
                        "ImplicitDamping or VelocityVerlet between walls (PairwiseSplit's damping impulses do not enter the wall force)",
                    ));
                }
                true
            }
        };
        for (k, stage) in self.stages.iter().enumerate() {
            let field = |name: &str| format!("stages[{k}].{name}");
            match stage.drive {
                Drive::Rate(rate) => {
                    if !(rate.is_finite() && rate >= 0.0) {
                        return Err(E::out_of_range(
                            &field("drive.Rate"),
                            rate,
                            "finite and >= 0",
                        ));
                    }
                    if !walls && rate.to_bits() != self.shear_rate.to_bits() {
                        return Err(E::out_of_range(
                            &field("drive.Rate"),
                            rate,
                            format!(
                                "the run's shear_rate = {} under Lees-Edwards (a rate step is a new run: `start` from this one), any rate between walls",
                                self.shear_rate
                            ),
                        ));
                    }
                }
                Drive::Stress(sigma0) => {
                    if !sigma0.is_finite() {
                        return Err(E::out_of_range(&field("drive.Stress"), sigma0, "finite"));
                    }
                    if !walls {
                        self.validate_box_inertia(&field("drive.Stress"), sigma0)?;
                    }
                }
                Drive::Oscillatory { amplitude, omega } => {
                    if walls {
                        return Err(E::out_of_range(
                            &field("drive.Oscillatory.amplitude"),
                            amplitude,
                            "an oscillatory drive under boundary: LeesEdwards (walls take Rate or Stress)",
                        ));
                    }
                    self.validate_oscillation(k, amplitude, omega, stage.time)?;
                }
            }
            match (stage.strain, stage.time, stage.drive) {
                (None, None, _) => {
                    return Err(E::out_of_range(
                        &field("strain"),
                        f64::NAN,
                        "a length: strain: Some(..) (rate drives) or time: Some(..)",
                    ));
                }
                (Some(_), Some(t), _) => {
                    return Err(E::out_of_range(
                        &field("time"),
                        t,
                        "None when strain is given (one length per stage)",
                    ));
                }
                (Some(g), None, Drive::Stress(_)) => {
                    return Err(E::out_of_range(
                        &field("strain"),
                        g,
                        "None under a stress drive, whose strain is not known ahead: give time",
                    ));
                }
                (Some(g), None, Drive::Oscillatory { .. }) => {
                    return Err(E::out_of_range(
                        &field("strain"),
                        g,
                        "None under an oscillatory drive: give time (cycles 2 pi / omega)",
                    ));
                }
                (Some(g), None, Drive::Rate(r)) => {
                    check_positive(&field("strain"), g)?;
                    if r == 0.0 {
                        return Err(E::out_of_range(
                            &field("strain"),
                            g,
                            "None at rate 0: give time",
                        ));
                    }
                }
                (None, Some(t), _) => check_positive(&field("time"), t)?,
            }
        }
        if walls && self.stages.is_empty() {
            return Err(E::out_of_range(
                "stages",
                0.0,
                "at least one stage between walls, e.g. stages: [(drive: Rate(1e-4), strain: Some(10.0))]",
            ));
        }
        Ok(())
    }
}

impl RunConfig {
    /// The smallest stable inertia of the stress-controlled Lees-Edwards
    /// rate, `mu_min = max(dt eta_max / 2, dt^2 G_max / 4)`.
    ///
    /// The controller `gammadot_{n+1} = gammadot_n + dt (sigma0 - sigma_n) /
    /// mu` acts on a stress that answers the rate at once through the
    /// damping, `sigma ~ eta gammadot`, and the strain through the contacts,
    /// `sigma ~ G gamma`: the map is stable while `dt eta / mu < 2` and `dt
    /// sqrt(G / mu) < 2`. The bounds take every disk with
    /// [`CONTROL_MAX_CONTACTS`] contacts of the largest disks sheared
    /// affinely: `eta_max = b z rho d_l^2 / 8` and `G_max = k z rho / 8`, with
    /// `rho = N / A` and `k` the contact stiffness (`2 eps` for Eq. 1).
    pub fn box_inertia_limit(&self) -> f64 {
        let (lx, ly) = self.packing().box_lengths();
        let rho = self.system.n as f64 / (lx * ly);
        let z = CONTROL_MAX_CONTACTS;
        let b = self.damping.coefficient();
        let d = self.system.size_ratio.max(1.0) * self.range_factor();
        let stiffness = self.potential.contact_stiffness().unwrap_or(f64::NAN);
        let dt = self.integrator.dt;
        let eta = b * z * rho * d * d / 8.0;
        let g = stiffness * z * rho / 8.0;
        (0.5 * dt * eta).max(0.25 * dt * dt * g)
    }

    fn validate_box_inertia(&self, field: &str, sigma0: f64) -> Result<(), ConfigError> {
        let limit = self.box_inertia_limit();
        match self.box_inertia {
            None => Err(ConfigError::out_of_range(
                field,
                sigma0,
                format!(
                    "a stress drive under Lees-Edwards needs the box inertia of its rate: box_inertia: Some(mu) with mu >= {limit:.4e} (or boundary: Walls(..))"
                ),
            )),
            Some(mu) if !(mu.is_finite() && mu >= limit) => Err(ConfigError::out_of_range(
                "box_inertia",
                mu,
                format!(
                    "finite and >= {limit:.4e}: the stability limit max(dt eta_max / 2, dt^2 G_max / 4) of mu dgammadot/dt = sigma0 - sigma_xy at this dt, damping and density"
                ),
            )),
            Some(_) => Ok(()),
        }
    }

    fn validate_oscillation(
        &self,
        k: usize,
        amplitude: f64,
        omega: f64,
        time: Option<f64>,
    ) -> Result<(), ConfigError> {
        use ConfigError as E;
        let field = |name: &str| format!("stages[{k}].{name}");
        if !(amplitude.is_finite() && amplitude > 0.0) {
            return Err(E::out_of_range(
                &field("drive.Oscillatory.amplitude"),
                amplitude,
                "finite and > 0",
            ));
        }
        if !(omega.is_finite() && omega > 0.0) {
            return Err(E::out_of_range(
                &field("drive.Oscillatory.omega"),
                omega,
                "finite and > 0",
            ));
        }
        let dt = self.integrator.dt;
        let period = std::f64::consts::TAU / omega;
        if period < MIN_STEPS_PER_CYCLE * dt {
            return Err(E::out_of_range(
                &field("drive.Oscillatory.omega"),
                omega,
                format!(
                    "0 < omega <= 2 pi / ({MIN_STEPS_PER_CYCLE} dt) = {:.4e}: a cycle of at least {MIN_STEPS_PER_CYCLE} steps",
                    std::f64::consts::TAU / (MIN_STEPS_PER_CYCLE * dt)
                ),
            ));
        }
        let sample_time = self.steps_per_sample() as f64 * dt;
        if period < MIN_SAMPLES_PER_CYCLE * sample_time {
            return Err(E::out_of_range(
                "run.sample_every",
                self.run.sample_every,
                format!(
                    "at most {:.4e} so that a cycle of stages[{k}] (period {period:.4e}) holds {MIN_SAMPLES_PER_CYCLE} samples: samples come every sample_every / shear_rate in time",
                    self.run.sample_every * period / (MIN_SAMPLES_PER_CYCLE * sample_time)
                ),
            ));
        }
        if let Some(t) = time
            && t < period * (1.0 - 1e-9)
        {
            return Err(E::out_of_range(
                &field("time"),
                t,
                format!("at least one cycle, 2 pi / omega = {period:.4e}"),
            ));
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

/// Largest stable timestep for a contact of stiffness `stiffness` between
/// disks of mass `mass`: `2 / omega_max` with `omega_max = sqrt(12 k / m)`,
/// 12 a bound on the effective stiffness of a disk with six contacts acting
/// together (`2 k` each, reduced mass).
pub fn contact_dt_limit(stiffness: f64, mass: f64) -> f64 {
    2.0 / (12.0 * stiffness / mass).sqrt()
}

/// Largest stable timestep of damping `b` evaluated from half-step
/// velocities (velocity Verlet), `m / (4 b)`; `None` without damping. See
/// [`RunConfig::dt_limit_damping`].
pub fn damping_dt_limit(b: f64, mass: f64) -> Option<f64> {
    (b > 0.0).then(|| mass / (4.0 * b))
}

/// Checks `integrator.dt` against the contact's stability limit and, with
/// velocity Verlet, the damping's: the one check of the run file
/// ([`RunConfig::validate`]) and of the builder
/// ([`crate::SimulationBuilder::build`]), with one message.
pub fn check_dt(dt: f64, contact: f64, damping: Option<f64>) -> Result<(), ConfigError> {
    check_positive("integrator.dt", dt)?;
    if dt > contact {
        return Err(ConfigError::out_of_range(
            "integrator.dt",
            dt,
            format!("0 < dt <= {contact:.4} (stability limit 2/omega_max of the stiffest contact)"),
        ));
    }
    if let Some(limit) = damping
        && dt > limit
    {
        return Err(ConfigError::out_of_range(
            "integrator.dt",
            dt,
            format!(
                "0 < dt <= {limit:.4} with scheme VelocityVerlet: m / (4 b), the stability limit of damping from half-step velocities (ImplicitDamping and PairwiseSplit have none)"
            ),
        ));
    }
    Ok(())
}

/// Steps for a strain interval at rate `gammadot` and timestep `dt`, at least 1.
pub fn steps_for(strain: f64, shear_rate: f64, dt: f64) -> u64 {
    ((strain / (shear_rate * dt)).round() as u64).max(1)
}
