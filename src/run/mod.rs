//! A run folder: the resolved configuration, the time series, the summary and
//! a checkpoint, all written to a temporary name and renamed.
//!
//! ```text
//! DIR/config.ron        resolved run file (seed and program version included)
//! DIR/timeseries.csv    one row per sample (see `Sample::COLUMNS`)
//! DIR/summary.json      steady-state means with block-average errors
//! DIR/profile.csv       local profiles in y, the window's average with block
//!                       errors (when `run.profile_slabs` is set)
//! DIR/profiles.csv      the same per frame of `run.profile_every`, appended
//!                       as they come (long format: strain, slab, fields)
//! DIR/trajectory.gsd    frames every `run.trajectory.every` (or
//!                       trajectory.xyz; see `crate::trajectory`)
//! DIR/oscillation.csv   moduli per cycle of the oscillatory stages (G', G'',
//!                       I3/I1, work in, energy dissipated; docs/protocols.md)
//! DIR/checkpoint.json   exact state; `resume` continues bit for bit
//! ```

use crate::Error;
use crate::config::RunConfig;
use rheodisk_observe::Sample;
use std::path::{Path, PathBuf};

mod clock;
mod drive;
mod files;
mod runner;
use runner::Resumed;
pub use runner::{BATCH_ATOM_STEPS, Run};

/// File names inside a run folder.
pub const CONFIG_FILE: &str = "config.ron";
/// Time series file.
pub const TIMESERIES_FILE: &str = "timeseries.csv";
/// Summary file.
pub const SUMMARY_FILE: &str = "summary.json";
/// Checkpoint file.
pub const CHECKPOINT_FILE: &str = "checkpoint.json";
/// Profile file (the window average).
pub const PROFILE_FILE: &str = "profile.csv";
/// Time-resolved profiles, one frame every `run.profile_every`.
pub const PROFILES_FILE: &str = "profiles.csv";
/// Moduli per cycle of the oscillatory stages.
pub const OSCILLATION_FILE: &str = "oscillation.csv";
/// With a thermostat: the kinetic and configurational temperature of every
/// sample (`strain,time,t_kin,t_conf`).
pub const TEMPERATURE_FILE: &str = "temperature.csv";

pub use crate::checkpoint::{Checkpoint, PERFORMANCE_FIELDS, migrate_state, state_checksum};
use crate::checkpoint::{
    read_checkpoint, verify_checkpoint, verify_checkpoint_allowing, verify_state,
};
pub use crate::records::{temperature_csv, timeseries_csv, timeseries_csv_with};
pub use crate::summary::{
    CreepSummary, CycleEstimate, OscillationSummary, StageSummary, StartupSummary, Summary,
    WallSummary,
};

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

/// Starts a run of `config` in `dir` (created if needed) and runs it to the
/// end; from what `config.start` names if it is set: the final state of a
/// run folder (as [`start_from_state`]), or a frame of a trajectory or a
/// LAMMPS data file ([`crate::trajectory::read_start`]).
pub fn start(
    config: &RunConfig,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<RunOutcome, Error> {
    start_until(config, dir, progress, &mut || false)
}

/// [`start`] that asks `stop` between batches of steps (about
/// [`BATCH_ATOM_STEPS`] atom-steps each) whether to stop: when it answers
/// true, the run writes its checkpoint and returns [`Error::Interrupted`],
/// and [`resume`] continues it bit for bit.
pub fn start_until(
    config: &RunConfig,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
    stop: &mut dyn FnMut() -> bool,
) -> Result<RunOutcome, Error> {
    Run::start(config, Some(dir))?.run_to_end(progress, stop)
}

/// The final state of the run folder `from` (its checkpoint's).
pub(crate) fn final_state(from: &Path) -> Result<serde_json::Value, Error> {
    let path = from.join(CHECKPOINT_FILE);
    if !path.exists() {
        return Err(Error::Format {
            path,
            message:
                "start: no checkpoint here to start from (the folder of a run, finished or not)"
                    .into(),
        });
    }
    let cp = read_checkpoint(&path)?;
    verify_state(&path, &cp)?;
    Ok(cp.state)
}

/// Starts a run of `config` in `dir` from a serialised state (for example the
/// `state` of another run's [`Checkpoint`]: a rate sweep continues from the
/// previous rate's final configuration) instead of a fresh packing.
///
/// The state's positions, velocities and box strain are kept (the strain
/// fixes the Lees-Edwards offset); its step and time start again at zero, and
/// the run's strains (samples, `run.transient`, `run.strain`, the summary's
/// window) are measured from the state's strain. A rate that differs from
/// the state's takes over at once (see [`crate::SimulationBuilder::state`]). The
/// state's box and disks must match `config.system`'s.
pub fn start_from_state(
    config: &RunConfig,
    dir: &Path,
    state: serde_json::Value,
    progress: &mut dyn FnMut(Progress),
) -> Result<RunOutcome, Error> {
    start_from_state_until(config, dir, state, progress, &mut || false)
}

/// [`start_from_state`] with the `stop` of [`start_until`].
fn start_from_state_until(
    config: &RunConfig,
    dir: &Path,
    state: serde_json::Value,
    progress: &mut dyn FnMut(Progress),
    stop: &mut dyn FnMut() -> bool,
) -> Result<RunOutcome, Error> {
    Run::from_state(config, Some(dir), state)?.run_to_end(progress, stop)
}

/// Continues the run in `dir` from its checkpoint.
pub fn resume(dir: &Path, progress: &mut dyn FnMut(Progress)) -> Result<RunOutcome, Error> {
    resume_until(dir, progress, &mut || false)
}

/// [`resume`] with the `stop` of [`start_until`].
pub fn resume_until(
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
    stop: &mut dyn FnMut() -> bool,
) -> Result<RunOutcome, Error> {
    Run::resume(dir)?.run_to_end(progress, stop)
}

impl Run {
    /// The run in the folder `dir`, continued from its checkpoint (verified
    /// against the folder first): attach its observers again
    /// ([`Run::attach`]), then advance it; it goes on bit for bit.
    pub fn resume(dir: &Path) -> Result<Run, Error> {
        let mut cp = read_checkpoint(&dir.join(CHECKPOINT_FILE))?;
        verify_checkpoint(dir, &cp)?;
        // The performance fields of config.ron take effect.
        if let Ok(written) = read(&dir.join(CONFIG_FILE))
            .and_then(|t| RunConfig::from_ron(&t).map_err(Error::Config))
        {
            cp.config.integrator.threads = written.integrator.threads;
            cp.config.integrator.skin = written.integrator.skin;
            cp.config.integrator.active_skin = written.integrator.active_skin;
        }
        let resumed = Resumed {
            samples: cp.samples,
            sample_stages: cp.sample_stages,
            strain_origin: cp.strain_origin,
            profiles_bytes: Some(cp.profiles_bytes),
            counters_before: cp.counters_before,
            trajectory_frames: Some(cp.trajectory_frames),
            wall_seconds: cp.wall_seconds,
            temperatures: cp.temperatures,
            profile: cp.profile,
            observers: cp.observers,
            profiles_fnv: cp.profiles_fnv,
            trajectory_fnv: cp.trajectory_fnv,
        };
        Run::continued(cp.config, cp.state, dir, resumed)
    }
}

/// Extends the run in `dir` (finished or not) to the total strain
/// `strain` and continues it from its checkpoint: `run.strain` becomes
/// `strain` in `config.ron` and the checkpoint, the extension is recorded in
/// `history`, and the steady-state window becomes `[run.transient,
/// strain]`. The samples so far are kept; the run goes on exactly as one
/// started with the longer strain would have (the steps do not depend on
/// the strain budget). Runs with `stages` are not extended this way.
pub fn extend(
    dir: &Path,
    strain: f64,
    progress: &mut dyn FnMut(Progress),
) -> Result<RunOutcome, Error> {
    use crate::config::ConfigError;
    let path = dir.join(CHECKPOINT_FILE);
    let mut cp = read_checkpoint(&path)?;
    // An extension killed between its two writes left run.strain and
    // history apart: both are written again here.
    verify_checkpoint_allowing(dir, &cp, &["run.strain", "history"])?;
    let before = cp.config.run.strain;
    if !cp.config.stages.is_empty() {
        return Err(ConfigError::out_of_range(
            "--strain",
            strain,
            "a run without stages (a protocol's length is its stages'; start a new run from this one with `start`)",
        )
        .into());
    }
    let repeated = strain == before
        && cp
            .config
            .history
            .last()
            .is_some_and(|h| h.to_strain == strain);
    if !(repeated || strain.is_finite() && strain > before) {
        return Err(ConfigError::out_of_range(
            "--strain",
            strain,
            format!("finite and larger than the run's strain, {before}"),
        )
        .into());
    }
    let config = if repeated {
        cp.config.clone()
    } else {
        cp.config.extended(strain)
    };
    config.validate()?;
    // The checkpoint first, then config.ron (a kill between the two is
    // mended by extending again).
    cp.config = config.clone();
    write_atomic(&path, cp.to_json().as_bytes())?;
    let mut written = config;
    if let Ok(text) = read(&dir.join(CONFIG_FILE))
        && let Ok(old) = RunConfig::from_ron(&text)
    {
        // Keep the performance fields as the folder has them.
        written.integrator = old.integrator;
        written.program_version = old.program_version;
    }
    write_atomic(&dir.join(CONFIG_FILE), written.to_ron().as_bytes())?;
    resume(dir, progress)
}
