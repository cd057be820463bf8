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

use crate::config::{BoundarySpec, Drive, RunConfig};
use crate::{Error, Simulation};
use rheodisk_boundary::{Motion, WallState};
use rheodisk_integrate::{Particles, StepInfo};
use rheodisk_observe::{Observer, Profile, ProfileFrame, Sample, Snapshot};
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
use crate::checkpoint::{verify_checkpoint, verify_checkpoint_allowing};
use crate::records::Records;
pub use crate::records::{temperature_csv, timeseries_csv, timeseries_csv_with};
use crate::summary::stage_summaries;
pub use crate::summary::{
    CreepSummary, CycleEstimate, OscillationSummary, StageSummary, StartupSummary, Summary,
    WallSummary,
};
use crate::trajectory::{StartFrom, TrajectoryFile};

/// Atom-steps of one batch of a run (about 0.4 s on one core at the default
/// scheme): a run checks whether to stop (see [`start_until`]) between
/// batches.
pub const BATCH_ATOM_STEPS: f64 = 1e7;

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
    if let Some(from) = &config.start {
        config.validate()?;
        return match crate::trajectory::read_start(from, config.start_frame)? {
            StartFrom::Folder(folder) => {
                let state = final_state(&folder)?;
                start_from_state_until(config, dir, state, progress, stop)
            }
            StartFrom::File { index, frame } => {
                let resolved = crate::trajectory::resolve_from_frame(config, &frame, index)?;
                let state = crate::trajectory::state_of_frame(&resolved, &frame)?;
                start_from_state_until(&resolved, dir, state, progress, stop)
            }
        };
    }
    let resolved = prepare(config, dir)?;
    let sim = resolved.simulation(None)?;
    let profile = fresh_profile(&resolved);
    execute(
        resolved,
        sim,
        Resumed::default(),
        profile,
        dir,
        progress,
        stop,
    )
}

/// The final state of the run folder `from` (its checkpoint's).
fn final_state(from: &Path) -> Result<serde_json::Value, Error> {
    let path = from.join(CHECKPOINT_FILE);
    let cp: Checkpoint = serde_json::from_str(&read(&path).map_err(|_| Error::Format {
        path: path.clone(),
        message:
            "start: no checkpoint here to start from (the folder of a run, finished or not)".into(),
    })?)
    .map_err(|e| Error::Format {
        path: path.clone(),
        message: e.to_string(),
    })?;
    Ok(cp.state)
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
    config.run.profile_slabs.map(Profile::new)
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
    mut state: serde_json::Value,
    progress: &mut dyn FnMut(Progress),
    stop: &mut dyn FnMut() -> bool,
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
        Resumed {
            strain_origin: origin,
            ..Resumed::default()
        },
        profile,
        dir,
        progress,
        stop,
    )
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
    let path = dir.join(CHECKPOINT_FILE);
    let mut cp: Checkpoint = serde_json::from_str(&read(&path)?).map_err(|e| Error::Format {
        path: path.clone(),
        message: e.to_string(),
    })?;
    verify_checkpoint(dir, &cp)?;
    // The performance fields of config.ron take effect.
    if let Ok(written) =
        read(&dir.join(CONFIG_FILE)).and_then(|t| RunConfig::from_ron(&t).map_err(Error::Config))
    {
        cp.config.integrator.threads = written.integrator.threads;
        cp.config.integrator.skin = written.integrator.skin;
        cp.config.integrator.active_skin = written.integrator.active_skin;
    }
    let sim = cp.config.simulation(Some(cp.state))?;
    execute(
        cp.config,
        sim,
        Resumed {
            samples: cp.samples,
            sample_stages: cp.sample_stages,
            strain_origin: cp.strain_origin,
            profiles_bytes: Some(cp.profiles_bytes),
            counters_before: cp.counters_before,
            trajectory_frames: Some(cp.trajectory_frames),
            wall_seconds: cp.wall_seconds,
            temperatures: cp.temperatures,
        },
        cp.profile,
        dir,
        progress,
        stop,
    )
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
    let mut cp: Checkpoint = serde_json::from_str(&read(&path)?).map_err(|e| Error::Format {
        path: path.clone(),
        message: e.to_string(),
    })?;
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
    let mut config = cp.config.clone();
    if !repeated {
        config.run.strain = strain;
        config.history.push(crate::config::Extension {
            strain: before,
            to_strain: strain,
            program_version: crate::VERSION.to_owned(),
        });
    }
    config.validate()?;
    // The checkpoint first, then config.ron (a kill between the two is
    // mended by extending again).
    cp.config = config.clone();
    write_atomic(
        &path,
        serde_json::to_string(&cp).expect("serialises").as_bytes(),
    )?;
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

/// What a run continues from (nothing for a fresh one).
#[derive(Default)]
struct Resumed {
    samples: Vec<Sample>,
    sample_stages: Vec<u32>,
    strain_origin: f64,
    /// The length `profiles.csv` had at the checkpoint (`None`: a fresh
    /// file).
    profiles_bytes: Option<u64>,
    /// Work counters of the earlier segments.
    counters_before: StepInfo,
    /// Frames the trajectory had at the checkpoint (`None`: a fresh file).
    trajectory_frames: Option<u64>,
    /// Wall seconds of the earlier segments.
    wall_seconds: f64,
    /// The samples' temperatures (with a thermostat).
    temperatures: Vec<[f64; 2]>,
}

/// Sets the drive of the box to `drive` (a stage's; a no-op when it has it
/// already, so that a resumed stage goes on where it stopped).
fn apply_drive(config: &RunConfig, sim: &mut Simulation, drive: Drive) -> Result<(), Error> {
    let dynamics = sim.dynamics();
    let typed = match dynamics.motion() {
        Motion::Shear => apply_shear_drive(config, sim, drive),
        Motion::Walls { .. } => rheodisk_boundary::Drive::Wall(config.wall_drive(
            drive,
            dynamics.snapshot().box_lengths.0,
            dynamics.particles(),
        )),
        Motion::Rest => return Ok(()),
    };
    sim.dynamics_mut().set_drive(typed)?;
    Ok(())
}

/// The Lees-Edwards form of [`apply_drive`]: a constant rate, an
/// oscillation from the current strain, or the stress-controlled rate with
/// the run's `box_inertia`.
fn apply_shear_drive(config: &RunConfig, sim: &Simulation, drive: Drive) -> rheodisk_boundary::Drive {
    match drive {
        Drive::Rate(r) => rheodisk_boundary::Drive::Rate(r),
        Drive::Oscillatory { amplitude, omega } => {
            rheodisk_boundary::Drive::Oscillatory { amplitude, omega }
        }
        // A fresh packing held at a stress from the first step starts at
        // rest (a creep from a quiescent state); otherwise the rate goes on
        // from the box's.
        Drive::Stress(sigma0) => rheodisk_boundary::Drive::Stress {
            sigma0,
            inertia: config.box_inertia.unwrap_or(f64::NAN),
            from_rest: sim.dynamics().steps() == 0 && config.start.is_none(),
        },
    }
}

/// Opens `profiles.csv` for appending: a fresh file with its header, or the
/// file of a resumed run cut back to its length at the checkpoint.
fn open_profiles(path: &Path, resumed_bytes: Option<u64>) -> Result<u64, Error> {
    let io = |source| Error::Io {
        path: path.to_owned(),
        source,
    };
    match resumed_bytes {
        Some(len) if len > 0 => {
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .map_err(io)?;
            f.set_len(len).map_err(io)?;
            Ok(len)
        }
        _ => {
            let header = format!("{}\n", ProfileFrame::CSV_HEADER);
            std::fs::write(path, &header).map_err(io)?;
            Ok(header.len() as u64)
        }
    }
}

fn append(path: &Path, text: &str) -> Result<(), Error> {
    use std::io::Write;
    let io = |source| Error::Io {
        path: path.to_owned(),
        source,
    };
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(io)?;
    f.write_all(text.as_bytes()).map_err(io)?;
    f.sync_data().map_err(io)
}

fn execute(
    config: RunConfig,
    mut sim: Simulation,
    resumed: Resumed,
    mut profile: Option<Profile>,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
    stop: &mut dyn FnMut() -> bool,
) -> Result<RunOutcome, Error> {
    let clock = Instant::now();
    let Resumed {
        mut samples,
        mut sample_stages,
        strain_origin,
        profiles_bytes,
        counters_before,
        trajectory_frames,
        wall_seconds: wall_before,
        mut temperatures,
    } = resumed;
    let thermal = !config.thermostat.is_none();
    // Work counters over the whole run, earlier segments included.
    let counters = |sim: &Simulation| {
        let now = sim.dynamics().info();
        StepInfo {
            rebuilds: counters_before.rebuilds + now.rebuilds,
            solver_iterations: counters_before.solver_iterations + now.solver_iterations,
            refreshes: counters_before.refreshes + now.refreshes,
            serial_refreshes: counters_before.serial_refreshes + now.serial_refreshes,
        }
    };
    let schedule = config.schedule();
    let staged = !config.stages.is_empty();
    let walls = matches!(config.boundary, BoundarySpec::Walls { .. });
    let total = config.schedule_steps();
    let per_sample = config.steps_per_sample();
    let samples_per_checkpoint =
        ((config.run.checkpoint_every / config.run.sample_every).round() as u64).max(1);
    let frame_samples = config
        .run
        .profile_every
        .unwrap_or(0.25 * config.run.checkpoint_every)
        .max(config.run.sample_every)
        / config.run.sample_every;
    let frame_steps = per_sample * (frame_samples.round() as u64).max(1);
    let dt = config.integrator.dt;
    let total_strain = total as f64 * config.shear_rate * dt;
    // The first step of the steady-state window: after the transient, or
    // the last stage's second half.
    let window_start = if staged {
        schedule.last().map_or(0, |s| s.half())
    } else {
        (config.run.transient / (config.shear_rate * dt)).round() as u64
    };
    let profiles_path = dir.join(PROFILES_FILE);
    let mut profiles_len = match &profile {
        Some(_) => open_profiles(&profiles_path, profiles_bytes)?,
        None => 0,
    };
    let mut trajectory = match &config.run.trajectory {
        Some(spec) => Some((
            TrajectoryFile::open(dir, spec, trajectory_frames)?,
            per_sample * ((spec.every / config.run.sample_every).round() as u64).max(1),
            spec.contacts,
        )),
        None => None,
    };
    let blocks = config.run.blocks;
    let mut records = Records::new(
        &samples,
        &sample_stages,
        &temperatures,
        walls,
        config.run.energy_ledger,
        staged,
    );
    let save = |sim: &Simulation,
                records: &Records,
                temperatures: &[[f64; 2]],
                stages: &[u32],
                profile: &Option<Profile>,
                profiles_len: u64,
                trajectory_frames: u64,
                wall: f64|
     -> Result<(), Error> {
        if let Some(p) = profile {
            write_atomic(&dir.join(PROFILE_FILE), p.window_csv(blocks).as_bytes())?;
        }
        let state = sim.dynamics().state_json();
        let cp = Checkpoint {
            config: config.clone(),
            state_checksum: Some(state_checksum(&state)),
            counters_before: counters(sim),
            state,
            samples: Vec::new(),
            wall_seconds: wall,
            profile: profile.clone(),
            strain_origin,
            sample_stages: stages.to_vec(),
            profiles_bytes: profiles_len,
            trajectory_frames,
            temperatures: temperatures.to_vec(),
        };
        if thermal {
            write_atomic(
                &dir.join(TEMPERATURE_FILE),
                records.temperatures().as_bytes(),
            )?;
        }
        write_atomic(
            &dir.join(CHECKPOINT_FILE),
            records.checkpoint_json(&cp).as_bytes(),
        )?;
        write_atomic(&dir.join(TIMESERIES_FILE), records.timeseries().as_bytes())
    };
    let checkpoint_steps = per_sample * samples_per_checkpoint;
    // Steps of one batch: whole samples, about BATCH_ATOM_STEPS atom-steps.
    let batch_steps = per_sample
        * (BATCH_ATOM_STEPS / (per_sample as f64 * sim.dynamics().particles().len() as f64))
            .floor()
            .max(1.0) as u64;
    let mut since_save = 0;
    while sim.dynamics().steps() < total {
        let now = sim.dynamics().steps();
        let stage = schedule
            .iter()
            .find(|s| s.holds(now + 1))
            .copied()
            .expect("a step inside the schedule");
        apply_drive(&config, &mut sim, stage.drive)?;
        // Checkpoints come every `checkpoint_steps` and at each stage's end,
        // as whole batches or less (the steps do not depend on the batches).
        let chunk = (checkpoint_steps - since_save)
            .min(stage.end - now)
            .min(batch_steps);
        let transient = config.run.transient;
        let mut rows = String::new();
        let mut written: Result<(), Error> = Ok(());
        let mut on_sample = |s: &Snapshot<'_>| {
            if let Some((file, every, contacts)) = trajectory.as_mut()
                && s.step.is_multiple_of(*every)
                && written.is_ok()
            {
                let frame = crate::trajectory::frame_of(s, &config, strain_origin, *contacts);
                written = file.write(&frame);
            }
            let mut sample = Sample::from_snapshot(s);
            sample.strain -= strain_origin;
            samples.push(sample);
            let temperature = if thermal {
                s.pairs
                    .temperatures()
                    .map(|t| [t.kinetic, t.configurational])
            } else {
                None
            };
            if let Some(t) = temperature {
                temperatures.push(t);
            }
            if staged {
                sample_stages.push(stage.index as u32);
            }
            records.push(&sample, Some(stage.index as u32), temperature);
            let strain = sample.strain;
            if let Some(p) = profile.as_mut() {
                p.observe(s);
                if s.step.is_multiple_of(frame_steps) {
                    let in_window = if staged {
                        s.step - frame_steps >= window_start
                    } else {
                        strain >= transient - 1e-9
                            && s.step.saturating_sub(frame_steps) >= window_start
                    };
                    if let Some(frame) = p.close_frame(strain, s.time, in_window) {
                        rows.push_str(&frame.csv_rows());
                    }
                }
            }
            progress(Progress {
                step: s.step,
                total_steps: total,
                strain,
                total_strain,
            });
        };
        let outcome = sim.advance(chunk, &mut on_sample);
        if !rows.is_empty() {
            append(&profiles_path, &rows)?;
            profiles_len += rows.len() as u64;
        }
        let outcome = outcome.and(written);
        if let Err(e) = outcome {
            // Keep what was computed: the time series up to the failure.
            write_atomic(&dir.join(TIMESERIES_FILE), records.timeseries().as_bytes())?;
            return Err(e);
        }
        if let Some(w) = sim.dynamics().snapshot().walls {
            check_confined(sim.dynamics().particles(), &w)?;
        }
        since_save += chunk;
        let steps = sim.dynamics().steps();
        let stopping = steps < total && stop();
        if since_save == checkpoint_steps || steps == stage.end || stopping {
            save(
                &sim,
                &records,
                &temperatures,
                &sample_stages,
                &profile,
                profiles_len,
                trajectory.as_ref().map_or(0, |t| t.0.frames()),
                wall_before + clock.elapsed().as_secs_f64(),
            )?;
            since_save = 0;
        }
        if stopping {
            return Err(Error::Interrupted {
                dir: dir.to_owned(),
                step: steps,
                total,
            });
        }
    }
    let wall = wall_before + clock.elapsed().as_secs_f64();
    let steps = sim.dynamics().steps();
    let info = counters(&sim);
    let mut summary = if staged {
        let window: Vec<&Sample> = samples
            .iter()
            .zip(&sample_stages)
            .enumerate()
            .filter(|&(k, (_, &st))| {
                st as usize + 1 == schedule.len() && (k as u64 + 1) * per_sample > window_start
            })
            .map(|(_, (s, _))| s)
            .collect();
        let walls = sim.dynamics().snapshot().walls;
        Summary::from_window(&config, &window, steps, info, wall, walls.as_ref())
    } else {
        Summary::from_samples(&config, &samples, steps, info, wall)
    }
    .ok_or_else(|| {
        crate::config::ConfigError::out_of_range(
            "run.sample_every",
            config.run.sample_every,
            "small enough for two samples per block in the window (the last stage's second half in a run with stages)",
        )
    })?;
    summary.stages = stage_summaries(&config, &schedule, &samples, &sample_stages, staged);
    if staged
        && let Some(csv) =
            crate::summary::oscillation_csv(&config, &schedule, &samples, &sample_stages)
    {
        write_atomic(&dir.join(OSCILLATION_FILE), csv.as_bytes())?;
    }
    summary.band = profile.as_ref().and_then(|p| p.band(blocks));
    if thermal {
        summary.temperature =
            crate::summary::temperature_summary(&config, &samples, &temperatures, window_start);
    }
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

/// Checks that every mobile disk is still between the walls' outer faces
/// (`y_b - t` to `y_t + t`: inside a wall layer at most).
fn check_confined(p: &Particles, w: &WallState) -> Result<(), Error> {
    let t = w.bottom();
    for (i, r) in p.pos.iter().enumerate() {
        if p.is_mobile(i) && !(r.y > w.bottom() - t && r.y < w.top() + t) {
            return Err(Error::Format {
                path: "walls".into(),
                message: format!(
                    "disk {i} at y = {:.4} left the channel between the walls ({:.4}, {:.4}): thicker walls (boundary.Walls.thickness) or a smaller dt",
                    r.y,
                    w.bottom(),
                    w.top()
                ),
            });
        }
    }
    Ok(())
}
