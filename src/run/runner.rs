//! [`Run`]: a run file's protocol and outputs, run by the library.
//!
//! A `Run` is what `rheodisk run`, `rheodisk sweep-point`, Python's
//! `Simulation` and `run_file` all execute: the simulation built from the
//! run file (a fresh packing, a start file or a saved state), its stages
//! with their drives, and its outputs (the time series, the profiles and
//! their frames, the trajectory, the temperatures, the energy ledger's
//! columns, the checkpoints and, at the end, the summary). With a folder it
//! writes the run folder as [`crate::run`] describes; without one it keeps
//! the same records in memory and refuses the outputs that are files only
//! (`run.trajectory`), naming the field.

use super::{
    CHECKPOINT_FILE, CONFIG_FILE, OSCILLATION_FILE, PROFILE_FILE, PROFILES_FILE, Progress,
    RunOutcome, SUMMARY_FILE, TEMPERATURE_FILE, TIMESERIES_FILE, write_atomic,
};
use crate::checkpoint::{Checkpoint, Fnv, state_checksum};
use crate::config::{BoundarySpec, ConfigError, RunConfig};
use crate::protocol::Segment;
use crate::records::Records;
use crate::summary::{Summary, stage_summaries};
use crate::trajectory::{StartFrom, TrajectoryFile};
use crate::{Error, Simulation};
use rheodisk_boundary::WallState;
use rheodisk_integrate::{Particles, StepInfo};
use rheodisk_observe::{Observer, Profile, Sample, Snapshot, Trigger};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::clock::Clock;
use super::drive::apply_drive;
use super::files::{append, check_profiles, open_profiles};

/// Atom-steps of one batch of a run (about 0.4 s on one core at the default
/// scheme): a run checks whether to stop between batches.
pub const BATCH_ATOM_STEPS: f64 = 1e7;

/// What a run continues from (nothing for a fresh one).
#[derive(Default)]
pub(super) struct Resumed {
    pub(super) samples: Vec<Sample>,
    pub(super) sample_stages: Vec<u32>,
    pub(super) strain_origin: f64,
    /// The length `profiles.csv` had at the checkpoint (`None`: a fresh
    /// file).
    pub(super) profiles_bytes: Option<u64>,
    /// Work counters of the earlier segments.
    pub(super) counters_before: StepInfo,
    /// Frames the trajectory had at the checkpoint (`None`: a fresh file).
    pub(super) trajectory_frames: Option<u64>,
    /// Wall seconds of the earlier segments.
    pub(super) wall_seconds: f64,
    /// The samples' temperatures (with a thermostat).
    pub(super) temperatures: Vec<[f64; 2]>,
    /// Local profiles accumulated so far (with `run.profile_slabs`).
    pub(super) profile: Option<Profile>,
    /// The attached observers' parts of the checkpoint, by name.
    pub(super) observers: BTreeMap<String, String>,
    /// The checksums of `profiles.csv` and of the trajectory's frames at
    /// the checkpoint (`None` for a fresh run, or a checkpoint written
    /// before they were kept).
    pub(super) profiles_fnv: Option<String>,
    pub(super) trajectory_fnv: Option<String>,
}

impl Resumed {
    /// Nothing to continue: the records of a fresh run of `config`.
    fn fresh(config: &RunConfig, strain_origin: f64) -> Self {
        Resumed {
            strain_origin,
            profile: config.run.profile_slabs.map(Profile::new),
            ..Resumed::default()
        }
    }
}

/// An observer attached to a run ([`Run::attach`]).
struct Attached {
    name: String,
    /// Steps between firings.
    every: u64,
    observer: Box<dyn Observer>,
}

/// The trajectory output: its file, the steps between frames and whether
/// frames carry the contacts.
struct TrajectoryOutput {
    file: TrajectoryFile,
    every: u64,
    contacts: bool,
}

/// A run of one run file: its simulation, its stages and its outputs.
///
/// ```no_run
/// use rheodisk::{RunConfig, run::Run};
/// // Steady shear, then oscillatory shear of amplitude 0.01 and period 100.
/// let config = RunConfig::from_ron("(shear_rate: 1e-3, stages: [\
///     (drive: Rate(1e-3), strain: Some(1.0)),\
///     (drive: Oscillatory(amplitude: 0.01, omega: 0.0628), time: Some(200.0))])").unwrap();
/// let mut run = Run::start(&config, Some(std::path::Path::new("runs/shear-then-oscillate"))).unwrap();
/// let outcome = run.run_to_end(&mut |_| {}, &mut || false).unwrap();
/// println!("sigma = {}", outcome.summary.sigma.mean);
/// ```
pub struct Run {
    config: RunConfig,
    sim: Simulation,
    dir: Option<PathBuf>,
    schedule: Vec<Segment>,
    /// The segment of the schedule that holds the next step.
    stage: usize,
    clock: Clock,
    samples: Vec<Sample>,
    sample_stages: Vec<u32>,
    temperatures: Vec<[f64; 2]>,
    strain_origin: f64,
    profile: Option<Profile>,
    profiles_len: u64,
    /// The checksum of `profiles.csv` as written so far.
    profiles_fnv: Fnv,
    trajectory: Option<TrajectoryOutput>,
    records: Records,
    counters_before: StepInfo,
    wall_before: f64,
    started: Instant,
    since_save: u64,
    attached: Vec<Attached>,
    /// Parts of observers the checkpoint holds that are not attached (yet).
    saved_observers: BTreeMap<String, String>,
}

impl std::fmt::Debug for Run {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Run")
            .field("dir", &self.dir)
            .field("step", &self.steps())
            .field("total_steps", &self.clock.total)
            .field("stage", &self.stage)
            .finish()
    }
}

impl Run {
    /// A run of `config`, in the folder `dir` when given (created if needed,
    /// `config.ron` written at once) or in memory: from what `config.start`
    /// names if it is set (the final state of a run folder, or a frame of a
    /// trajectory or a LAMMPS data file, [`crate::trajectory::read_start`]),
    /// else from a fresh packing.
    pub fn start(config: &RunConfig, dir: Option<&Path>) -> Result<Run, Error> {
        config.validate()?;
        if let Some(from) = &config.start {
            return match crate::trajectory::read_start(from, config.start_frame)? {
                StartFrom::Folder(folder) => {
                    let state = super::final_state(&folder)?;
                    Run::from_state(config, dir, state)
                }
                StartFrom::File { index, frame } => {
                    let resolved = crate::trajectory::resolve_from_frame(config, &frame, index)?;
                    let state = crate::trajectory::state_of_frame(&resolved, &frame)?;
                    Run::from_state(&resolved, dir, state)
                }
            };
        }
        let resolved = prepare(config, dir)?;
        let sim = resolved.simulation(None)?;
        let fresh = Resumed::fresh(&resolved, 0.0);
        Run::assemble(resolved, sim, dir, fresh)
    }

    /// A run of `config` from a serialised state (the `state` of another
    /// run's [`Checkpoint`]: a rate sweep continues from the previous rate's
    /// final configuration) instead of a fresh packing; see
    /// [`super::start_from_state`].
    pub fn from_state(
        config: &RunConfig,
        dir: Option<&Path>,
        mut state: serde_json::Value,
    ) -> Result<Run, Error> {
        config.validate()?;
        for (key, zero) in [
            ("step", serde_json::json!(0)),
            ("time", serde_json::json!(0.0)),
        ] {
            match state.get_mut(key) {
                Some(v) => *v = zero,
                None => {
                    return Err(Error::Format {
                        path: dir.map_or_else(|| "state".into(), Path::to_owned),
                        message: format!("the initial state has no `{key}`"),
                    });
                }
            }
        }
        let resolved = prepare(config, dir)?;
        let sim = resolved.simulation(Some(state))?;
        let fresh = Resumed::fresh(&resolved, sim.dynamics().strain());
        Run::assemble(resolved, sim, dir, fresh)
    }

    /// A run of `config` that continues a saved state exactly, its step and
    /// time included (what Python's `Simulation(config, state=...)` does):
    /// the steps the state has done count as done in the schedule, and the
    /// records start empty, with sample strains measured from the state's
    /// origin as the state's own run measured them.
    pub fn continuing(
        config: &RunConfig,
        dir: Option<&Path>,
        state: serde_json::Value,
    ) -> Result<Run, Error> {
        let resolved = prepare(config, dir)?;
        let sim = resolved.simulation(Some(state))?;
        let fresh = Resumed::fresh(&resolved, 0.0);
        Run::assemble(resolved, sim, dir, fresh)
    }

    /// The run of a checkpoint, continued (`resumed` holds its records).
    pub(super) fn continued(
        config: RunConfig,
        state: serde_json::Value,
        dir: &Path,
        resumed: Resumed,
    ) -> Result<Run, Error> {
        let sim = config.simulation(Some(state))?;
        Run::assemble(config, sim, Some(dir), resumed)
    }

    fn assemble(
        config: RunConfig,
        sim: Simulation,
        dir: Option<&Path>,
        resumed: Resumed,
    ) -> Result<Run, Error> {
        let schedule = config.schedule();
        let clock = Clock::of(&config, &schedule, sim.dynamics().particles().len());
        let staged = !config.stages.is_empty();
        let walls = matches!(config.boundary, BoundarySpec::Walls { .. });
        let Resumed {
            samples,
            sample_stages,
            strain_origin,
            profiles_bytes,
            counters_before,
            trajectory_frames,
            wall_seconds,
            temperatures,
            profile,
            observers,
            profiles_fnv,
            trajectory_fnv,
        } = resumed;
        // Every file a resume continues is checked before any is changed.
        let profiles_path = dir.map(|d| d.join(PROFILES_FILE));
        let profiles_checked = match (&profile, &profiles_path, profiles_bytes) {
            (Some(_), Some(path), Some(len)) if len > 0 => {
                Some(check_profiles(path, len, profiles_fnv.as_deref())?)
            }
            _ => None,
        };
        let trajectory = match (&config.run.trajectory, dir) {
            (Some(spec), Some(dir)) => Some(TrajectoryOutput {
                file: TrajectoryFile::open(
                    dir,
                    spec,
                    trajectory_frames,
                    trajectory_fnv.as_deref(),
                )?,
                every: clock.per_sample
                    * ((spec.every / config.run.sample_every).round() as u64).max(1),
                contacts: spec.contacts,
            }),
            (Some(spec), None) => {
                return Err(ConfigError::out_of_range(
                    "run.trajectory.every",
                    spec.every,
                    "a run with a folder to write trajectory.gsd or .xyz into (give the run an output folder)",
                )
                .into());
            }
            (None, _) => None,
        };
        let (profiles_len, profiles_fnv) = match (&profile, &profiles_path) {
            (Some(_), Some(path)) => open_profiles(path, profiles_bytes, profiles_checked)?,
            _ => (0, Fnv::default()),
        };
        let records = Records::new(
            &samples,
            &sample_stages,
            &temperatures,
            walls,
            config.run.energy_ledger,
            staged,
        );
        let now = sim.dynamics().steps();
        let stage = schedule
            .iter()
            .position(|s| s.holds(now + 1))
            .unwrap_or(schedule.len().saturating_sub(1));
        Ok(Run {
            config,
            sim,
            dir: dir.map(Path::to_owned),
            schedule,
            stage,
            clock,
            samples,
            sample_stages,
            temperatures,
            strain_origin,
            profile,
            profiles_len,
            profiles_fnv,
            trajectory,
            records,
            counters_before,
            wall_before: wall_seconds,
            started: Instant::now(),
            since_save: 0,
            attached: Vec::new(),
            saved_observers: observers,
        })
    }

    /// The resolved run file.
    pub fn config(&self) -> &RunConfig {
        &self.config
    }

    /// The simulation.
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// The run folder, if the run writes one.
    pub fn dir(&self) -> Option<&Path> {
        self.dir.as_deref()
    }

    /// The samples so far (strains measured from the run's start).
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// The stage of each sample (empty for a run without stages).
    pub fn sample_stages(&self) -> &[u32] {
        &self.sample_stages
    }

    /// The kinetic and configurational temperature of each sample (with a
    /// thermostat; empty without).
    pub fn temperatures(&self) -> &[[f64; 2]] {
        &self.temperatures
    }

    /// The time series as `timeseries.csv` holds it.
    pub fn timeseries_csv(&self) -> &str {
        self.records.timeseries()
    }

    /// Steps done.
    pub fn steps(&self) -> u64 {
        self.sim.dynamics().steps()
    }

    /// Steps of the whole schedule.
    pub fn total_steps(&self) -> u64 {
        self.clock.total
    }

    /// True once every stage has run.
    pub fn is_done(&self) -> bool {
        self.steps() >= self.clock.total
    }

    /// The index (in `stages`) of the stage the next step belongs to.
    pub fn stage(&self) -> usize {
        self.schedule[self.stage].index
    }

    /// Work counters over the whole run, earlier segments included.
    pub fn counters(&self) -> StepInfo {
        let now = self.sim.dynamics().info();
        let before = self.counters_before;
        StepInfo {
            rebuilds: before.rebuilds + now.rebuilds,
            solver_iterations: before.solver_iterations + now.solver_iterations,
            refreshes: before.refreshes + now.refreshes,
            serial_refreshes: before.serial_refreshes + now.serial_refreshes,
        }
    }

    /// Attaches `observer` under `name`: it sees the observed steps that
    /// `trigger` picks from now on (the trigger's interval rounded to whole
    /// samples of `run.sample_every`), its [`Observer::save`] goes into every
    /// checkpoint, and [`Run::finish`] calls its [`Observer::finish`]. A run
    /// resumed from a checkpoint that holds a part saved under `name` hands
    /// it to [`Observer::restore`] first, so that the observer goes on as if
    /// the run had never stopped: attach the same observers, under the same
    /// names, before advancing a resumed run.
    pub fn attach(
        &mut self,
        name: &str,
        trigger: Trigger,
        mut observer: Box<dyn Observer>,
    ) -> Result<(), Error> {
        let c = &self.config;
        let every = trigger
            .steps(self.clock.per_sample, c.shear_rate, c.integrator.dt)
            .ok_or_else(|| {
                let (value, allowed) = match trigger {
                    Trigger::Steps(k) => (
                        k as f64,
                        format!(
                            "a multiple of the steps between samples, {}",
                            self.clock.per_sample
                        ),
                    ),
                    Trigger::Strain(v) | Trigger::Time(v) => (v, "finite and > 0".to_owned()),
                };
                ConfigError::out_of_range(&format!("observer `{name}`: trigger"), value, allowed)
            })?;
        if self.attached.iter().any(|a| a.name == name) {
            return Err(ConfigError::out_of_range(
                &format!("observer `{name}`"),
                self.attached.len() as f64,
                "a name no other observer of the run has",
            )
            .into());
        }
        if let Some(saved) = self.saved_observers.remove(name) {
            observer.restore(&saved).map_err(|e| Error::Format {
                path: self
                    .dir
                    .as_ref()
                    .map_or_else(|| CHECKPOINT_FILE.into(), |d| d.join(CHECKPOINT_FILE)),
                message: format!("observer `{name}` could not take back its part: {e}"),
            })?;
        }
        self.attached.push(Attached {
            name: name.to_owned(),
            every,
            observer,
        });
        Ok(())
    }

    /// Lengthens a run without stages to the total strain `strain` (at
    /// least its present length): `run.strain` becomes `strain`, the
    /// extension is recorded in `history` (and `config.ron` written again
    /// with a folder), and the run goes on exactly as one started with the
    /// longer strain (the steps do not depend on the strain budget).
    pub fn extend(&mut self, strain: f64) -> Result<(), Error> {
        let before = self.config.run.strain;
        if !self.config.stages.is_empty() {
            return Err(ConfigError::out_of_range(
                "stages",
                self.clock.total as f64,
                "the end of the protocol: a run with stages lasts as its stages do (start a new run from this one's state)",
            )
            .into());
        }
        if !(strain.is_finite() && strain >= before) {
            return Err(ConfigError::out_of_range(
                "run.strain",
                strain,
                format!("finite and at least the run's strain, {before}"),
            )
            .into());
        }
        if strain == before {
            return Ok(());
        }
        let config = self.config.extended(strain);
        config.validate()?;
        if let Some(dir) = &self.dir {
            write_atomic(&dir.join(CONFIG_FILE), config.to_ron().as_bytes())?;
        }
        self.schedule = config.schedule();
        self.clock = Clock::of(
            &config,
            &self.schedule,
            self.sim.dynamics().particles().len(),
        );
        self.config = config;
        Ok(())
    }

    /// Runs to the end of the schedule and finishes ([`Run::finish`]).
    /// `stop` is asked between batches of steps (about
    /// [`BATCH_ATOM_STEPS`] atom-steps each) whether to stop: when it
    /// answers true, the run writes its checkpoint and returns
    /// [`Error::Interrupted`], and [`super::resume`] continues it bit for
    /// bit.
    pub fn run_to_end(
        &mut self,
        progress: &mut dyn FnMut(Progress),
        stop: &mut dyn FnMut() -> bool,
    ) -> Result<RunOutcome, Error> {
        let left = self.clock.total.saturating_sub(self.steps());
        self.advance(left, progress, stop)?;
        self.finish()
    }

    /// Advances `steps` steps of the schedule (at most to its end), stage by
    /// stage, with every output: samples, profile frames, trajectory frames
    /// and, with a folder, a checkpoint every `run.checkpoint_every` and at
    /// each stage's end. `stop` as in [`Run::run_to_end`].
    pub fn advance(
        &mut self,
        steps: u64,
        progress: &mut dyn FnMut(Progress),
        stop: &mut dyn FnMut() -> bool,
    ) -> Result<(), Error> {
        let end = (self.steps() + steps).min(self.clock.total);
        while self.steps() < end {
            self.batch(end, progress, stop)?;
        }
        Ok(())
    }

    /// One batch: up to the next checkpoint, the stage's end, `end` or
    /// [`BATCH_ATOM_STEPS`], whichever comes first (the steps do not depend
    /// on the batches).
    fn batch(
        &mut self,
        end: u64,
        progress: &mut dyn FnMut(Progress),
        stop: &mut dyn FnMut() -> bool,
    ) -> Result<(), Error> {
        let now = self.steps();
        while !self.schedule[self.stage].holds(now + 1) {
            self.stage += 1;
        }
        let stage = self.schedule[self.stage];
        apply_drive(&self.config, &mut self.sim, stage.drive)?;
        let clock = self.clock;
        let chunk = (clock.checkpoint_steps - self.since_save)
            .min(stage.end - now)
            .min(clock.batch_steps)
            .min(end - now);
        let staged = !self.config.stages.is_empty();
        let thermal = !self.config.thermostat.is_none();
        let transient = self.config.run.transient;
        let strain_origin = self.strain_origin;
        let mut rows = String::new();
        let mut written: Result<(), Error> = Ok(());
        let Run {
            config,
            sim,
            samples,
            sample_stages,
            temperatures,
            profile,
            trajectory,
            records,
            attached,
            ..
        } = self;
        let mut on_sample = |s: &Snapshot<'_>| {
            for a in attached.iter_mut() {
                if s.step.is_multiple_of(a.every) {
                    a.observer.observe(s);
                }
            }
            if let Some(t) = trajectory.as_mut()
                && s.step.is_multiple_of(t.every)
                && written.is_ok()
            {
                let frame = crate::trajectory::frame_of(s, config, strain_origin, t.contacts);
                written = t.file.write(&frame);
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
                if s.step.is_multiple_of(clock.frame_steps) {
                    let in_window = if staged {
                        s.step - clock.frame_steps >= clock.window_start
                    } else {
                        strain >= transient - 1e-9
                            && s.step.saturating_sub(clock.frame_steps) >= clock.window_start
                    };
                    if let Some(frame) = p.close_frame(strain, s.time, in_window) {
                        rows.push_str(&frame.csv_rows());
                    }
                }
            }
            progress(Progress {
                step: s.step,
                total_steps: clock.total,
                strain,
                total_strain: clock.total_strain,
            });
        };
        let outcome = sim.advance(chunk, &mut on_sample);
        if !rows.is_empty()
            && let Some(dir) = &self.dir
        {
            append(&dir.join(PROFILES_FILE), &rows)?;
            self.profiles_len += rows.len() as u64;
            self.profiles_fnv.update(rows.as_bytes());
        }
        if let Err(e) = outcome.and(written) {
            // Keep what was computed: the time series up to the failure.
            if let Some(dir) = &self.dir {
                write_atomic(
                    &dir.join(TIMESERIES_FILE),
                    self.records.timeseries().as_bytes(),
                )?;
            }
            return Err(e);
        }
        if let Some(w) = self.sim.dynamics().snapshot().walls {
            check_confined(self.sim.dynamics().particles(), &w)?;
        }
        self.since_save += chunk;
        let steps = self.steps();
        let stopping = steps < clock.total && stop();
        if self.since_save == clock.checkpoint_steps || steps == stage.end || stopping {
            self.save()?;
            self.since_save = 0;
        }
        if stopping {
            return Err(Error::Interrupted {
                dir: self.dir.clone().unwrap_or_default(),
                step: steps,
                total: clock.total,
            });
        }
        Ok(())
    }

    /// Writes the checkpoint with the records it continues (and the window
    /// profile, the temperatures); nothing without a folder.
    fn save(&self) -> Result<(), Error> {
        let Some(dir) = &self.dir else {
            return Ok(());
        };
        if let Some(p) = &self.profile {
            write_atomic(
                &dir.join(PROFILE_FILE),
                p.window_csv(self.config.run.blocks).as_bytes(),
            )?;
        }
        let state = self.sim.dynamics().state_json();
        let cp = Checkpoint {
            config: self.config.clone(),
            state_checksum: Some(state_checksum(&state)),
            counters_before: self.counters(),
            state,
            samples: Vec::new(),
            wall_seconds: self.wall_seconds(),
            profile: self.profile.clone(),
            strain_origin: self.strain_origin,
            sample_stages: self.sample_stages.clone(),
            profiles_bytes: self.profiles_len,
            trajectory_frames: self.trajectory.as_ref().map_or(0, |t| t.file.frames()),
            temperatures: self.temperatures.clone(),
            observers: self.observer_parts(),
            profiles_fnv: (self.profile.is_some()).then(|| self.profiles_fnv.hex()),
            trajectory_fnv: self.trajectory.as_ref().map(|t| t.file.checksum().hex()),
            checksum: crate::checkpoint::unsealed(),
        };
        if !self.config.thermostat.is_none() {
            write_atomic(
                &dir.join(TEMPERATURE_FILE),
                self.records.temperatures().as_bytes(),
            )?;
        }
        write_atomic(
            &dir.join(CHECKPOINT_FILE),
            crate::checkpoint::seal(self.records.checkpoint_json(&cp)).as_bytes(),
        )?;
        write_atomic(
            &dir.join(TIMESERIES_FILE),
            self.records.timeseries().as_bytes(),
        )
    }

    /// The attached observers' parts of a checkpoint, with the parts of
    /// any not attached again since the run resumed (kept, not lost).
    fn observer_parts(&self) -> BTreeMap<String, String> {
        let mut parts = self.saved_observers.clone();
        for a in &self.attached {
            if let Some(part) = a.observer.save() {
                parts.insert(a.name.clone(), part);
            }
        }
        parts
    }

    /// Wall seconds of the run so far, earlier segments included.
    fn wall_seconds(&self) -> f64 {
        self.wall_before + self.started.elapsed().as_secs_f64()
    }

    /// The summary of the samples so far over the steady-state window
    /// (`[run.transient, strain]`, or the last stage's second half), with
    /// the stages' summaries, the band measure and the temperatures; with a
    /// folder also `summary.json` (and `oscillation.csv` for oscillatory
    /// stages). A run that has not reached its end can be summarised too
    /// (its window ends where it is).
    pub fn finish(&mut self) -> Result<RunOutcome, Error> {
        let config = &self.config;
        let wall = self.wall_seconds();
        let steps = self.steps();
        let info = self.counters();
        let staged = !config.stages.is_empty();
        let clock = self.clock;
        let schedule = &self.schedule;
        let samples = &self.samples;
        let mut summary = if staged {
            let window: Vec<&Sample> = samples
                .iter()
                .zip(&self.sample_stages)
                .enumerate()
                .filter(|&(k, (_, &st))| {
                    st as usize + 1 == schedule.len()
                        && (k as u64 + 1) * clock.per_sample > clock.window_start
                })
                .map(|(_, (s, _))| s)
                .collect();
            let walls = self.sim.dynamics().snapshot().walls;
            Summary::from_window(config, &window, steps, info, wall, walls.as_ref())
        } else {
            Summary::from_samples(config, samples, steps, info, wall)
        }
        .ok_or_else(|| {
            ConfigError::out_of_range(
                "run.sample_every",
                config.run.sample_every,
                "small enough for two samples per block in the window (the last stage's second half in a run with stages)",
            )
        })?;
        summary.stages = stage_summaries(config, schedule, samples, &self.sample_stages, staged);
        if staged
            && let Some(dir) = &self.dir
            && let Some(csv) =
                crate::summary::oscillation_csv(config, schedule, samples, &self.sample_stages)
        {
            write_atomic(&dir.join(OSCILLATION_FILE), csv.as_bytes())?;
        }
        summary.band = self
            .profile
            .as_ref()
            .and_then(|p| p.band(config.run.blocks));
        if !config.thermostat.is_none() {
            summary.temperature = crate::summary::temperature_summary(
                config,
                samples,
                &self.temperatures,
                clock.window_start,
            );
        }
        for a in &mut self.attached {
            a.observer.finish().map_err(|e| Error::Format {
                path: self.dir.clone().unwrap_or_default(),
                message: format!("observer `{}` could not finish: {e}", a.name),
            })?;
        }
        if let Some(dir) = &self.dir {
            write_atomic(
                &dir.join(SUMMARY_FILE),
                serde_json::to_string_pretty(&summary)
                    .expect("serialises")
                    .as_bytes(),
            )?;
        }
        Ok(RunOutcome {
            dir: self.dir.clone().unwrap_or_default(),
            summary,
            samples: self.samples.clone(),
        })
    }
}

/// Validates `config` and, with a folder, creates it and writes the
/// resolved run file (stamped with the program version) into it.
fn prepare(config: &RunConfig, dir: Option<&Path>) -> Result<RunConfig, Error> {
    config.validate()?;
    let mut resolved = config.clone();
    resolved.program_version = Some(crate::VERSION.to_owned());
    if let Some(dir) = dir {
        std::fs::create_dir_all(dir).map_err(|source| Error::Io {
            path: dir.to_owned(),
            source,
        })?;
        write_atomic(&dir.join(CONFIG_FILE), resolved.to_ron().as_bytes())?;
    }
    Ok(resolved)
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
