//! A run folder: the resolved configuration, the time series, the summary and
//! a checkpoint, all written to a temporary name and renamed.
//!
//! ```text
//! DIR/config.ron        resolved run file (seed and program version included)
//! DIR/timeseries.csv    one row per sample (see `Sample::COLUMNS`)
//! DIR/summary.json      steady-state means with block-average errors
//! DIR/profile.csv       local profiles in y (when `run.profile_slabs` is set)
//! DIR/checkpoint.json   exact state; `resume` continues bit for bit
//! ```

use crate::config::{DampingSpec, RunConfig};
use crate::{Error, Simulation, SimulationBuilder};
use rheodisk_integrate::{FullRangeDamping, NoDamping, OverlapDamping, PairDamping, StepInfo};
use rheodisk_observe::{Estimate, Observer, Profile, Sample, Snapshot, block_average};
use rheodisk_potential::{HarmonicAttractive, Hertzian, PairPotential, PotentialSpec};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// File names inside a run folder.
pub const CONFIG_FILE: &str = "config.ron";
/// Time series file.
pub const TIMESERIES_FILE: &str = "timeseries.csv";
/// Summary file.
pub const SUMMARY_FILE: &str = "summary.json";
/// Checkpoint file.
pub const CHECKPOINT_FILE: &str = "checkpoint.json";
/// Profile file.
pub const PROFILE_FILE: &str = "profile.csv";

impl RunConfig {
    /// Validates the configuration and builds its simulation, from a fresh
    /// packing or from a serialised state.
    pub fn simulation(&self, state: Option<serde_json::Value>) -> Result<Simulation, Error> {
        self.validate()?;
        let mut b = Simulation::builder()
            .packing(self.packing())
            .shear_rate(self.shear_rate)
            .dt(self.integrator.dt)
            .scheme(self.integrator.scheme)
            .skin(self.integrator.skin)
            .active_skin(self.integrator.active_skin)
            .solve_tolerance(self.integrator.solve_tolerance)
            .threads(self.integrator.threads)
            .relax(self.relax)
            .mass(self.system.mass)
            .sample_every_steps(self.steps_per_sample());
        if let Some(s) = state {
            b = b.state(s);
        }
        match self.potential {
            PotentialSpec::HarmonicAttractive { u, eps } => with_damping(
                b.potential(HarmonicAttractive::with_eps(u, eps)?),
                self.damping,
            ),
            PotentialSpec::Hertzian { eps } => {
                with_damping(b.potential(Hertzian::new(eps)?), self.damping)
            }
        }
    }
}

fn with_damping<P: PairPotential + 'static, D: PairDamping + 'static>(
    b: SimulationBuilder<P, D>,
    spec: DampingSpec,
) -> Result<Simulation, Error> {
    match spec {
        DampingSpec::Overlap { b: c } => b.damping(OverlapDamping { b: c }).build(),
        DampingSpec::FullRange { b: c } => b.damping(FullRangeDamping { b: c }).build(),
        DampingSpec::None => b.damping(NoDamping).build(),
    }
}

/// Everything needed to continue a run exactly.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The resolved configuration.
    pub config: RunConfig,
    /// The integrator state.
    pub state: serde_json::Value,
    /// Samples so far.
    pub samples: Vec<Sample>,
    /// Wall time spent so far, seconds.
    pub wall_seconds: f64,
    /// Local profiles accumulated so far over the window.
    #[serde(default)]
    pub profile: Option<Profile>,
    /// Box strain of the state the run started from ([`start_from_state`]);
    /// sample strains and the averaging window are measured from it.
    #[serde(default)]
    pub strain_origin: f64,
}

/// The steady-state result of a run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// Packing fraction.
    pub phi: f64,
    /// Attraction parameter (0 for purely repulsive potentials).
    pub u: f64,
    /// Imposed shear rate.
    pub gammadot: f64,
    /// Number of disks.
    pub n: usize,
    /// Seed.
    pub seed: u64,
    /// Timestep.
    pub dt: f64,
    /// Averaging window in strain, `[start, end]`.
    pub window: [f64; 2],
    /// Shear stress `sigma = -P_xy`.
    pub sigma: Estimate,
    /// Kinetic part of `sigma`.
    pub sigma_kinetic: Estimate,
    /// Conservative pair part of `sigma`.
    pub sigma_conservative: Estimate,
    /// Dissipative pair part of `sigma`.
    pub sigma_dissipative: Estimate,
    /// Pressure.
    pub pressure: Estimate,
    /// Coordination number (neighbours within the interaction range).
    pub z: Estimate,
    /// Overlapping-contact number.
    pub z_contact: Estimate,
    /// Potential energy per disk.
    pub energy_potential: Estimate,
    /// Kinetic energy per disk.
    pub energy_kinetic: Estimate,
    /// Power in, `sigma gammadot A`.
    pub power_in: Estimate,
    /// Power dissipated by the damping.
    pub dissipation: Estimate,
    /// `mean(power_in) / mean(dissipation)`: 1 in an exact steady state.
    pub energy_balance: f64,
    /// Steps run.
    pub steps: u64,
    /// Neighbour-list builds (this session of the run).
    pub rebuilds: u64,
    /// Refreshes of the list's active pairs, builds included (this session).
    #[serde(default)]
    pub refreshes: u64,
    /// Wall time of the whole run, seconds.
    pub wall_seconds: f64,
    /// Program version.
    pub program_version: String,
}

impl Summary {
    /// Steady-state averages over the run's window. `None` if the window holds
    /// too few samples.
    pub fn from_samples(
        config: &RunConfig,
        samples: &[Sample],
        steps: u64,
        info: StepInfo,
        wall_seconds: f64,
    ) -> Option<Self> {
        let window: Vec<&Sample> = samples
            .iter()
            .filter(|s| s.strain >= config.run.transient - 1e-9)
            .collect();
        let blocks = config.run.blocks;
        let est = |f: fn(&Sample) -> f64| {
            let v: Vec<f64> = window.iter().map(|s| f(s)).collect();
            block_average(&v, blocks)
        };
        let power_in = est(|s| s.power_in)?;
        let dissipation = est(|s| s.dissipation)?;
        let u = match config.potential {
            PotentialSpec::HarmonicAttractive { u, .. } => u,
            PotentialSpec::Hertzian { .. } => 0.0,
        };
        Some(Self {
            phi: config.system.phi,
            u,
            gammadot: config.shear_rate,
            n: config.system.n,
            seed: config.seed,
            dt: config.integrator.dt,
            window: [window.first()?.strain, window.last()?.strain],
            sigma: est(|s| s.sigma)?,
            sigma_kinetic: est(|s| s.sigma_kinetic)?,
            sigma_conservative: est(|s| s.sigma_conservative)?,
            sigma_dissipative: est(|s| s.sigma_dissipative)?,
            pressure: est(|s| s.pressure)?,
            z: est(|s| s.z)?,
            z_contact: est(|s| s.z_contact)?,
            energy_potential: est(|s| s.energy_potential)?,
            energy_kinetic: est(|s| s.energy_kinetic)?,
            energy_balance: power_in.mean / dissipation.mean,
            power_in,
            dissipation,
            steps,
            rebuilds: info.rebuilds,
            refreshes: info.refreshes,
            wall_seconds,
            program_version: crate::VERSION.to_owned(),
        })
    }
}

/// Progress of a run, reported after every sample.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// Steps done.
    pub step: u64,
    /// Steps of the whole run.
    pub total_steps: u64,
    /// Strain done.
    pub strain: f64,
    /// Strain of the whole run.
    pub total_strain: f64,
}

/// Writes `contents` to `path` through a temporary file and a rename, so a
/// killed run never leaves a torn file.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), Error> {
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    let io = |source| Error::Io {
        path: path.to_owned(),
        source,
    };
    std::fs::write(&tmp, contents).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

fn read(path: &Path) -> Result<String, Error> {
    std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })
}

/// The time series as CSV text.
pub fn timeseries_csv(samples: &[Sample]) -> String {
    let mut out = Sample::COLUMNS.join(",");
    out.push('\n');
    for s in samples {
        let row: Vec<String> = s.values().iter().map(|v| format!("{v:e}")).collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// A run folder and what was computed in it.
#[derive(Debug)]
pub struct RunOutcome {
    /// The folder.
    pub dir: PathBuf,
    /// Its summary.
    pub summary: Summary,
    /// All samples.
    pub samples: Vec<Sample>,
}

/// Starts a run of `config` in `dir` (created if needed) and runs it to the end.
pub fn start(
    config: &RunConfig,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<RunOutcome, Error> {
    let resolved = prepare(config, dir)?;
    let sim = resolved.simulation(None)?;
    let profile = fresh_profile(&resolved);
    execute(resolved, sim, Vec::new(), profile, 0.0, 0.0, dir, progress)
}

/// Validates `config`, creates `dir` and writes the resolved run file
/// (stamped with the program version) into it.
fn prepare(config: &RunConfig, dir: &Path) -> Result<RunConfig, Error> {
    config.validate()?;
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_owned(),
        source,
    })?;
    let mut resolved = config.clone();
    resolved.program_version = Some(crate::VERSION.to_owned());
    write_atomic(&dir.join(CONFIG_FILE), resolved.to_ron().as_bytes())?;
    Ok(resolved)
}

/// The empty local profile a run accumulates, if it asks for one.
fn fresh_profile(config: &RunConfig) -> Option<Profile> {
    config
        .run
        .profile_slabs
        .map(|k| Profile::new(k, config.range_factor()))
}

/// Starts a run of `config` in `dir` from a serialised state (for example the
/// `state` of another run's [`Checkpoint`]: a rate sweep continues from the
/// previous rate's final configuration) instead of a fresh packing.
///
/// The state's positions, velocities and box strain are kept (the strain
/// fixes the Lees-Edwards offset); its step and time start again at zero, and
/// the run's strains (samples, `run.transient`, `run.strain`, the summary's
/// window) are measured from the state's strain. A rate that differs from
/// the state's takes over at once (see [`SimulationBuilder::state`]). The
/// state's box and disks must match `config.system`'s.
pub fn start_from_state(
    config: &RunConfig,
    dir: &Path,
    mut state: serde_json::Value,
    progress: &mut dyn FnMut(Progress),
) -> Result<RunOutcome, Error> {
    config.validate()?;
    for (key, zero) in [
        ("step", serde_json::json!(0)),
        ("time", serde_json::json!(0.0)),
    ] {
        match state.get_mut(key) {
            Some(v) => *v = zero,
            None => {
                return Err(Error::Format {
                    path: dir.to_owned(),
                    message: format!("the initial state has no `{key}`"),
                });
            }
        }
    }
    let resolved = prepare(config, dir)?;
    let sim = resolved.simulation(Some(state))?;
    let origin = sim.dynamics().strain();
    let profile = fresh_profile(&resolved);
    execute(
        resolved,
        sim,
        Vec::new(),
        profile,
        0.0,
        origin,
        dir,
        progress,
    )
}

/// Continues the run in `dir` from its checkpoint.
pub fn resume(dir: &Path, progress: &mut dyn FnMut(Progress)) -> Result<RunOutcome, Error> {
    let path = dir.join(CHECKPOINT_FILE);
    let cp: Checkpoint = serde_json::from_str(&read(&path)?).map_err(|e| Error::Format {
        path: path.clone(),
        message: e.to_string(),
    })?;
    let sim = cp.config.simulation(Some(cp.state))?;
    execute(
        cp.config,
        sim,
        cp.samples,
        cp.profile,
        cp.wall_seconds,
        cp.strain_origin,
        dir,
        progress,
    )
}

#[allow(clippy::too_many_arguments)]
fn execute(
    config: RunConfig,
    mut sim: Simulation,
    mut samples: Vec<Sample>,
    mut profile: Option<Profile>,
    wall_before: f64,
    strain_origin: f64,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<RunOutcome, Error> {
    let clock = Instant::now();
    let total = config.total_steps();
    let per_sample = config.steps_per_sample();
    let samples_per_checkpoint =
        ((config.run.checkpoint_every / config.run.sample_every).round() as u64).max(1);
    let total_strain = total as f64 * config.shear_rate * config.integrator.dt;
    let ly = sim.dynamics().snapshot().box_lengths.1;
    let save = |sim: &Simulation,
                samples: &[Sample],
                profile: &Option<Profile>,
                wall: f64|
     -> Result<(), Error> {
        if let Some(p) = profile {
            write_atomic(&dir.join(PROFILE_FILE), p.to_csv(ly).as_bytes())?;
        }
        let cp = Checkpoint {
            config: config.clone(),
            state: sim.dynamics().state_json(),
            samples: samples.to_vec(),
            wall_seconds: wall,
            profile: profile.clone(),
            strain_origin,
        };
        write_atomic(
            &dir.join(CHECKPOINT_FILE),
            serde_json::to_string(&cp).expect("serialises").as_bytes(),
        )?;
        write_atomic(
            &dir.join(TIMESERIES_FILE),
            timeseries_csv(samples).as_bytes(),
        )
    };
    while sim.dynamics().steps() < total {
        let chunk = (per_sample * samples_per_checkpoint).min(total - sim.dynamics().steps());
        let transient = config.run.transient;
        let mut on_sample = |s: &Snapshot<'_>| {
            let mut sample = Sample::from_snapshot(s);
            sample.strain -= strain_origin;
            samples.push(sample);
            let strain = sample.strain;
            if let Some(p) = profile.as_mut().filter(|_| strain >= transient - 1e-9) {
                p.observe(s);
            }
            progress(Progress {
                step: s.step,
                total_steps: total,
                strain,
                total_strain,
            });
        };
        if let Err(e) = sim.advance(chunk, &mut on_sample) {
            // Keep what was computed: the time series up to the failure.
            write_atomic(
                &dir.join(TIMESERIES_FILE),
                timeseries_csv(&samples).as_bytes(),
            )?;
            return Err(e);
        }
        save(
            &sim,
            &samples,
            &profile,
            wall_before + clock.elapsed().as_secs_f64(),
        )?;
    }
    let wall = wall_before + clock.elapsed().as_secs_f64();
    let summary = Summary::from_samples(
        &config,
        &samples,
        sim.dynamics().steps(),
        sim.dynamics().info(),
        wall,
    )
    .ok_or_else(|| {
        crate::config::ConfigError::out_of_range(
            "run.sample_every",
            config.run.sample_every,
            "small enough for two samples per block in the window",
        )
    })?;
    write_atomic(
        &dir.join(SUMMARY_FILE),
        serde_json::to_string_pretty(&summary)
            .expect("serialises")
            .as_bytes(),
    )?;
    Ok(RunOutcome {
        dir: dir.to_owned(),
        summary,
        samples,
    })
}
