//! Trajectories of a run and configurations from other tools.
//!
//! A run with `run.trajectory: Some((every: 0.05, format: Gsd))` writes a
//! frame every `every` of strain to `DIR/trajectory.gsd` (or `.xyz`): the
//! disks in the order of the initial configuration, positions and lab-frame
//! velocities, the sheared box as a tilt, and the frame's strain, time,
//! stresses, pressure and `z` as logged scalars. Frames are written whole
//! after each stretch of steps; a killed run leaves at most a torn last
//! frame, which readers ignore, and `--resume` cuts the file back to the
//! frames of the checkpoint before it continues.
//!
//! A run starts from a saved state with `start: Some("PATH")`: a run folder
//! (its checkpoint, exactly), a GSD or extended-XYZ trajectory (the frame
//! `start_frame`, the last by default) or a LAMMPS data file (atom style
//! sphere, 2D, triclinic). A configuration from a file carries positions,
//! velocities, diameters, masses and the tilt; the resolved `config.ron`
//! records the file, the frame and the system (`n`, `phi`, `aspect`,
//! `size_ratio`, `small_fraction`) measured from it.

use crate::config::{BoundarySpec, ConfigError, RunConfig};
use crate::{Error, Sample, Snapshot};
use rheodisk_boundary::{LeesEdwards, Vec2};
use rheodisk_integrate::{Particles, State};
use rheodisk_potential::PotentialSpec;
use rheodisk_traj::{Frame, TrajError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A run's trajectory, as written in `run.trajectory`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    /// Strain between frames (rounded to whole samples; at least
    /// `run.sample_every`).
    pub every: f64,
    /// File format.
    #[serde(default)]
    pub format: TrajectoryFormat,
    /// Record each disk's number of interacting neighbours.
    #[serde(default)]
    pub contacts: bool,
}

/// The format of a trajectory file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum TrajectoryFormat {
    /// HOOMD-blue's GSD (`trajectory.gsd`), read by OVITO, freud and the
    /// `gsd` Python package.
    #[default]
    Gsd,
    /// Extended XYZ (`trajectory.xyz`), plain text.
    Xyz,
}

impl TrajectoryFormat {
    /// The file name inside a run folder.
    pub fn file_name(self) -> &'static str {
        match self {
            TrajectoryFormat::Gsd => "trajectory.gsd",
            TrajectoryFormat::Xyz => "trajectory.xyz",
        }
    }
}

/// Bytes a frame takes per disk in the file, bound used by the estimate.
pub const BYTES_PER_DISK_FRAME: f64 = 120.0;

impl TrajectorySpec {
    /// Checks the spec against the run's sampling.
    pub fn validate(&self, sample_every: f64) -> Result<(), ConfigError> {
        if !(self.every.is_finite() && self.every >= sample_every) {
            return Err(ConfigError::out_of_range(
                "run.trajectory.every",
                self.every,
                format!("finite and >= run.sample_every = {sample_every}"),
            ));
        }
        Ok(())
    }
}

/// The relative attraction range of a pair beyond contact, in units of
/// `d_ij` (`2u` for the harmonic-attractive potential, 0 for repulsion
/// only): what pictures use to tell attractive contacts.
pub fn attraction_range(potential: &PotentialSpec) -> f64 {
    2.0 * potential.attraction()
}

/// A frame of the observed step `s`: the configuration
/// ([`configuration_frame`]) and the sample's stresses, pressure, `z` and
/// energy logged.
pub fn frame_of(s: &Snapshot<'_>, config: &RunConfig, strain_origin: f64, contacts: bool) -> Frame {
    let order = initial_order(s.particles);
    let mut frame = ordered_frame(s, config, strain_origin, contacts, &order);
    // What the integrator carries from step to step besides positions and
    // velocities: a run started from the frame continues it exactly.
    let vectors = [
        ("force", s.force),
        ("correction", &s.particles.correction[..]),
    ];
    for (name, v) in vectors {
        if v.len() == order.len() {
            let v = order.iter().map(|&i| [v[i].x, v[i].y]).collect();
            frame.vectors.push((name.to_owned(), v));
        }
    }
    let sample = Sample::from_snapshot(s);
    let observed = [
        ("sigma_xy", sample.sigma),
        ("pressure", sample.pressure),
        ("z", sample.z),
        ("z_contact", sample.z_contact),
        ("energy_potential", sample.energy_potential),
    ];
    frame
        .log
        .extend(observed.iter().map(|&(k, v)| (k.to_owned(), v)));
    if s.walls.is_some() {
        frame
            .log
            .push(("sigma_wall".to_owned(), sample.walls.sigma_wall));
        frame
            .log
            .push(("wall_velocity".to_owned(), sample.walls.velocity));
    }
    frame
}

/// The configuration of `s` as a frame: disks in the order of the initial
/// configuration, lab-frame velocities, the box's tilt, and logged the
/// strain (measured from `strain_origin`, as the time series), the box's
/// strain, time, rate, `phi` and the potential's parameters. With
/// `contacts`, each disk's number of interacting neighbours.
pub fn configuration_frame(
    s: &Snapshot<'_>,
    config: &RunConfig,
    strain_origin: f64,
    contacts: bool,
) -> Frame {
    let order = initial_order(s.particles);
    ordered_frame(s, config, strain_origin, contacts, &order)
}

/// [`configuration_frame`] with the disks' initial order given.
fn ordered_frame(
    s: &Snapshot<'_>,
    config: &RunConfig,
    strain_origin: f64,
    contacts: bool,
    order: &[usize],
) -> Frame {
    let p = s.particles;
    let n = p.len();
    let (lx, ly) = s.box_lengths;
    // Peculiar velocities in a Lees-Edwards box; lab-frame between walls.
    let stream = if s.walls.is_some() { 0.0 } else { s.shear_rate };
    let small = p.diameter.iter().copied().fold(f64::INFINITY, f64::min);
    let mut type_names = vec!["small".to_owned(), "large".to_owned()];
    if !p.wall.is_empty() {
        type_names.push("wall".to_owned());
    }
    let type_of = |i: usize| -> u32 {
        if !p.is_mobile(i) {
            2
        } else if p.diameter[i] > small * (1.0 + 1e-9) {
            1
        } else {
            0
        }
    };
    let mut neighbours = vec![0u32; if contacts { n } else { 0 }];
    if contacts {
        s.pairs.for_each_pair(&mut |f| {
            neighbours[f.i] += 1;
            neighbours[f.j] += 1;
        });
    }
    let mut log = vec![
        ("strain".to_owned(), s.strain - strain_origin),
        ("box_strain".to_owned(), s.strain),
        ("time".to_owned(), s.time),
        ("shear_rate".to_owned(), s.shear_rate),
        ("phi".to_owned(), packing_fraction(&p.diameter, lx, ly)),
        (
            "attraction_range".to_owned(),
            attraction_range(&config.potential),
        ),
    ];
    if let PotentialSpec::HarmonicAttractive { u, .. } = config.potential {
        log.push(("u".to_owned(), u));
    }
    Frame {
        step: s.step,
        box_lengths: (lx, ly),
        tilt: wrapped_tilt(s.strain, lx, ly, s.walls.is_some()),
        pos: order.iter().map(|&i| [p.pos[i].x, p.pos[i].y]).collect(),
        vel: Some(
            order
                .iter()
                .map(|&i| [p.vel[i].x + stream * p.pos[i].y, p.vel[i].y])
                .collect(),
        ),
        diameter: order.iter().map(|&i| p.diameter[i]).collect(),
        mass: order.iter().map(|&i| p.mass[i]).collect(),
        type_id: order.iter().map(|&i| type_of(i)).collect(),
        type_names,
        id: (0..n as u32).collect(),
        contacts: contacts.then(|| order.iter().map(|&i| neighbours[i]).collect()),
        log,
        vectors: Vec::new(),
    }
}

/// The final configuration of the run folder `dir` (its checkpoint's state)
/// as a frame, with each disk's interacting neighbours counted.
pub fn folder_frame(dir: &Path) -> Result<Frame, Error> {
    let path = dir.join(crate::run::CHECKPOINT_FILE);
    let text = std::fs::read_to_string(&path).map_err(|source| Error::Io {
        path: path.clone(),
        source,
    })?;
    let cp: crate::run::Checkpoint = serde_json::from_str(&text).map_err(|e| Error::Format {
        path: path.clone(),
        message: e.to_string(),
    })?;
    let sim = cp.config.simulation(Some(cp.state))?;
    Ok(configuration_frame(
        &sim.dynamics().snapshot(),
        &cp.config,
        cp.strain_origin,
        true,
    ))
}

/// The index of each disk of the initial configuration: disk `k` sits at
/// `order[k]` (the integrator re-sorts the disks into cell order).
fn initial_order(p: &Particles) -> Vec<usize> {
    let n = p.len();
    let mut order: Vec<usize> = (0..n).collect();
    if p.id.len() == n {
        for (i, &id) in p.id.iter().enumerate() {
            order[id as usize] = i;
        }
    }
    order
}

/// The Lees-Edwards offset `strain L_y` wrapped into `[-L_x/2, L_x/2)`
/// (zero between walls).
fn wrapped_tilt(strain: f64, lx: f64, ly: f64, walls: bool) -> f64 {
    use rheodisk_boundary::Boundary;
    if walls {
        return 0.0;
    }
    // The engine's own offset, bit for bit.
    LeesEdwards::at_strain(lx, ly, 0.0, strain).map_or(0.0, |b| b.offset())
}

/// Area fraction of disks of diameters `d` in an `lx` by `ly` box.
fn packing_fraction(d: &[f64], lx: f64, ly: f64) -> f64 {
    d.iter()
        .map(|d| 0.25 * std::f64::consts::PI * d * d)
        .sum::<f64>()
        / (lx * ly)
}

/// What a run starts from, resolved from `config.start`.
pub enum StartFrom {
    /// A run folder's checkpoint state, exactly.
    Folder(PathBuf),
    /// A configuration read from a file: the frame's index and the frame.
    File {
        /// The frame's index in the file (0 for a data file).
        index: usize,
        /// The configuration.
        frame: Box<Frame>,
    },
}

fn format_error(path: &Path, e: TrajError) -> Error {
    Error::Format {
        path: path.to_owned(),
        message: e.to_string(),
    }
}

/// Reads what `start` names: a run folder, or a GSD/XYZ trajectory's frame
/// `frame` (negative counts from the end; default the last), or a LAMMPS
/// data file (its one frame).
pub fn read_start(start: &str, frame: Option<i64>) -> Result<StartFrom, Error> {
    let path = Path::new(start);
    if path.is_dir() {
        if frame.is_some() {
            return Err(ConfigError::out_of_range(
                "start_frame",
                frame.unwrap_or(0) as f64,
                "None when `start` is a run folder (it starts from the folder's final state)",
            )
            .into());
        }
        return Ok(StartFrom::Folder(path.to_owned()));
    }
    if !path.exists() {
        return Err(Error::Io {
            path: path.to_owned(),
            source: std::io::Error::new(
                std::io::ErrorKind::NotFound,
                "start: no run folder (with a checkpoint) or configuration file (GSD, XYZ, LAMMPS data) here",
            ),
        });
    }
    let frames = Frames::open(path, false)?;
    let index = frames.index_of("start_frame", frame.unwrap_or(-1))?;
    Ok(StartFrom::File {
        index,
        frame: Box::new(frames.frame(index)?),
    })
}

/// The system of `config` with the measured `n`, `phi`, `aspect`,
/// `size_ratio` and `small_fraction` of `frame`, and the frame's index
/// recorded in `start_frame`.
pub fn resolve_from_frame(
    config: &RunConfig,
    frame: &Frame,
    index: usize,
) -> Result<RunConfig, Error> {
    if !matches!(config.boundary, BoundarySpec::LeesEdwards) {
        return Err(ConfigError::out_of_range(
            "boundary",
            f64::NAN,
            "LeesEdwards when `start` is a configuration file (walls are cut from a fresh packing or come with a run folder's state)",
        )
        .into());
    }
    let n = frame.len();
    if n < 2 {
        return Err(ConfigError::out_of_range(
            "start",
            n as f64,
            "a configuration of at least 2 disks",
        )
        .into());
    }
    let (lx, ly) = frame.box_lengths;
    let small = frame.diameter.iter().copied().fold(f64::INFINITY, f64::min);
    let large = frame.diameter.iter().copied().fold(0.0, f64::max);
    let n_small = frame
        .diameter
        .iter()
        .filter(|&&d| d <= small * (1.0 + 1e-9))
        .count();
    let mut resolved = config.clone();
    resolved.system.n = n;
    resolved.system.phi = packing_fraction(&frame.diameter, lx, ly);
    resolved.system.aspect = ly / lx;
    resolved.system.size_ratio = large / small;
    resolved.system.small_fraction = n_small as f64 / n as f64;
    if let Some(&m) = frame.mass.first()
        && frame.mass.iter().all(|&x| x == m)
    {
        resolved.system.mass = m;
    }
    resolved.start_frame = Some(index as i64);
    // A fresh packing is not relaxed: the configuration is taken as it is.
    resolved.relax = None;
    resolved.validate()?;
    Ok(resolved)
}

/// The integrator state of `frame` in a Lees-Edwards box sheared at
/// `config.shear_rate`: positions wrapped into the box, peculiar velocities
/// (the lab-frame ones less the streaming `gammadot y`), the offset of the
/// frame's tilt, forces recomputed by the integrator.
pub fn state_of_frame(config: &RunConfig, frame: &Frame) -> Result<serde_json::Value, Error> {
    let (lx, ly) = frame.box_lengths;
    let strain = frame.logged("box_strain").unwrap_or(frame.tilt / ly);
    let boundary =
        LeesEdwards::at_strain(lx, ly, config.shear_rate, strain).map_err(|e| Error::Format {
            path: "start".into(),
            message: e.to_string(),
        })?;
    let n = frame.len();
    let mut pos = Vec::with_capacity(n);
    for &[x, y] in &frame.pos {
        // Into 0 <= y < L_y with the Lees-Edwards shift, then 0 <= x < L_x.
        let k = (y / ly).floor();
        let (x, y) = (x - k * frame.tilt, y - k * ly);
        pos.push(Vec2::new(
            x.rem_euclid(lx),
            y.clamp(0.0, ly * (1.0 - f64::EPSILON)),
        ));
    }
    let g = config.shear_rate;
    let vel = match &frame.vel {
        Some(v) => v
            .iter()
            .zip(&pos)
            .map(|(&[vx, vy], r)| Vec2::new(vx - g * r.y, vy))
            .collect(),
        None => vec![Vec2::zeros(); n],
    };
    let mut particles = Particles::at_rest(pos, frame.diameter.clone());
    particles.vel = vel;
    if frame.mass.len() == n {
        particles.mass = frame.mass.clone();
    }
    // The forces and the solver's correction of a frame written by a run:
    // the state continues exactly; without them the forces are recomputed.
    let vector = |name: &str| -> Vec<Vec2> {
        frame
            .vectors
            .iter()
            .find(|(k, v)| k == name && v.len() == n)
            .map(|(_, v)| v.iter().map(|&[x, y]| Vec2::new(x, y)).collect())
            .unwrap_or_default()
    };
    if let Some(c) = Some(vector("correction")).filter(|c| !c.is_empty()) {
        particles.correction = c;
    }
    let state = State {
        particles,
        force: vector("force"),
        boundary,
        drive: Default::default(),
        step: 0,
        time: 0.0,
        ledger: None,
    };
    Ok(serde_json::to_value(state).expect("the state serialises"))
}

/// The trajectory file of a run folder, open for appending frames.
pub struct TrajectoryFile {
    writer: Writer,
    /// The checksum of the frames written ([`crate::checkpoint::frame_hash`]).
    checksum: crate::checkpoint::Fnv,
}

enum Writer {
    Gsd(rheodisk_traj::GsdWriter),
    Xyz(rheodisk_traj::XyzWriter),
}

impl TrajectoryFile {
    /// Opens `dir`'s trajectory: a new file, or (`keep: Some(k)`, a resumed
    /// run) the existing file cut back to its first `k` frames, the frames
    /// of the checkpoint the run continues from, once their checksum is
    /// found to be `checksum` (the checkpoint's; `None` for a checkpoint
    /// written before it was kept).
    pub fn open(
        dir: &Path,
        spec: &TrajectorySpec,
        keep: Option<u64>,
        checksum: Option<&str>,
    ) -> Result<Self, Error> {
        use rheodisk_traj::{GsdReader, GsdWriter};
        use rheodisk_traj::{XyzWriter, read_xyz};
        let path = dir.join(spec.format.file_name());
        let err = |e| format_error(&path, e);
        let keep = keep.unwrap_or(0) as usize;
        // Frames to keep, read back before the file is made again.
        let kept: Vec<Frame> = if keep == 0 {
            Vec::new()
        } else {
            let frames = match spec.format {
                TrajectoryFormat::Gsd => {
                    let r = GsdReader::open(&path).map_err(err)?;
                    (0..keep.min(r.len()))
                        .map(|i| r.read_frame(i))
                        .collect::<Result<Vec<_>, _>>()
                        .map_err(err)?
                }
                TrajectoryFormat::Xyz => read_xyz(&path).map_err(err)?,
            };
            if frames.len() < keep {
                return Err(Error::Format {
                    path: path.clone(),
                    message: format!(
                        "the checkpoint counts {keep} trajectory frames, the file holds {}",
                        frames.len()
                    ),
                });
            }
            frames.into_iter().take(keep).collect()
        };
        let mut hash = crate::checkpoint::Fnv::default();
        for f in &kept {
            crate::checkpoint::frame_hash(&mut hash, f);
        }
        if let Some(expected) = checksum
            && hash.hex() != expected
        {
            return Err(Error::Format {
                path: path.clone(),
                message: format!(
                    "its first {keep} frames are not those the checkpoint wrote: it is not the trajectory the checkpoint continues (restore it, or start the run again)"
                ),
            });
        }
        let mut writer = match spec.format {
            TrajectoryFormat::Gsd => Writer::Gsd(GsdWriter::create(&path).map_err(err)?),
            TrajectoryFormat::Xyz => Writer::Xyz(XyzWriter::create(&path).map_err(err)?),
        };
        for f in &kept {
            writer.write(f).map_err(err)?;
        }
        Ok(TrajectoryFile {
            writer,
            checksum: hash,
        })
    }

    /// Appends `frame` whole.
    pub fn write(&mut self, frame: &Frame) -> Result<(), Error> {
        let path = self.path();
        self.writer
            .write(frame)
            .map_err(|e| format_error(&path, e))?;
        crate::checkpoint::frame_hash(&mut self.checksum, frame);
        Ok(())
    }

    /// The checksum of the frames written so far.
    pub fn checksum(&self) -> crate::checkpoint::Fnv {
        self.checksum
    }

    /// Frames written.
    pub fn frames(&self) -> u64 {
        match &self.writer {
            Writer::Gsd(w) => w.frames() as u64,
            Writer::Xyz(w) => w.frames() as u64,
        }
    }

    fn path(&self) -> PathBuf {
        match &self.writer {
            Writer::Gsd(w) => w.path().to_owned(),
            Writer::Xyz(_) => PathBuf::from(TrajectoryFormat::Xyz.file_name()),
        }
    }
}

impl Writer {
    fn write(&mut self, frame: &Frame) -> Result<(), TrajError> {
        match self {
            Writer::Gsd(w) => w.write_frame(frame),
            Writer::Xyz(w) => w.write_frame(frame),
        }
    }
}

/// The frames of a file or run folder, read lazily where the format allows.
pub enum Frames {
    /// A GSD trajectory, read frame by frame.
    Gsd(rheodisk_traj::GsdReader),
    /// Frames read whole (extended XYZ, a LAMMPS data file, a run folder's
    /// final state).
    List(Vec<Frame>),
}

impl Frames {
    /// The frames of `path`: a GSD or extended-XYZ trajectory, a LAMMPS data
    /// file, or a run folder (its trajectory when `trajectory` and the
    /// folder has one, else its final state).
    pub fn open(path: &Path, trajectory: bool) -> Result<Self, Error> {
        if path.is_dir() {
            if trajectory {
                for format in [TrajectoryFormat::Gsd, TrajectoryFormat::Xyz] {
                    let file = path.join(format.file_name());
                    if file.exists() {
                        return Self::open(&file, false);
                    }
                }
            }
            return Ok(Frames::List(vec![folder_frame(path)?]));
        }
        let err = |e| format_error(path, e);
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        Ok(match ext.as_str() {
            "gsd" => Frames::Gsd(rheodisk_traj::GsdReader::open(path).map_err(err)?),
            "xyz" | "extxyz" => Frames::List(rheodisk_traj::read_xyz(path).map_err(err)?),
            _ => Frames::List(vec![
                rheodisk_traj::read_lammps_data(path).map_err(err)?.frame,
            ]),
        })
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        match self {
            Frames::Gsd(r) => r.len(),
            Frames::List(v) => v.len(),
        }
    }

    /// True without frames.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The index of frame `k` (negative: from the end), or an error naming
    /// the range.
    pub fn index(&self, k: i64) -> Result<usize, Error> {
        self.index_of("--frame", k)
    }

    /// [`Frames::index`], the error naming `field`.
    pub fn index_of(&self, field: &str, k: i64) -> Result<usize, Error> {
        let n = self.len() as i64;
        let i = if k < 0 { n + k } else { k };
        if (0..n).contains(&i) {
            Ok(i as usize)
        } else {
            Err(ConfigError::out_of_range(
                field,
                k as f64,
                format!("a frame of the {n}: 0..{n} or -{n}..-1"),
            )
            .into())
        }
    }

    /// Frame `i`.
    pub fn frame(&self, i: usize) -> Result<Frame, Error> {
        match self {
            Frames::Gsd(r) => r.read_frame(i).map_err(|e| Error::Format {
                path: "trajectory".into(),
                message: e.to_string(),
            }),
            Frames::List(v) => v.get(i).cloned().ok_or_else(|| {
                ConfigError::out_of_range("--frame", i as f64, format!("0..{}", v.len())).into()
            }),
        }
    }
}
