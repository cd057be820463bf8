//! The checkpoint of a run folder and the checks that it belongs there.

use crate::Error;
use crate::config::RunConfig;
use crate::run::{CHECKPOINT_FILE, CONFIG_FILE};
use rheodisk_integrate::StepInfo;
use rheodisk_observe::{Profile, Sample};
use serde::{Deserialize, Serialize};
use std::path::Path;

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
    /// Box strain of the state the run started from ([`crate::run::start_from_state`]);
    /// sample strains and the averaging window are measured from it.
    #[serde(default)]
    pub strain_origin: f64,
    /// The stage of each sample (empty for a run without stages).
    #[serde(default)]
    pub sample_stages: Vec<u32>,
    /// Length of `profiles.csv` in bytes when the checkpoint was written:
    /// a resumed run cuts the file back to it.
    #[serde(default)]
    pub profiles_bytes: u64,
    /// Checksum of `state` ([`state_checksum`]), verified on resume.
    #[serde(default)]
    pub state_checksum: Option<String>,
    /// Work counters of the run's earlier segments (before the last resume).
    #[serde(default)]
    pub counters_before: StepInfo,
    /// Frames in the trajectory file when the checkpoint was written: a
    /// resumed run cuts the file back to them.
    #[serde(default)]
    pub trajectory_frames: u64,
    /// With a thermostat: the kinetic and configurational temperature of
    /// each sample (empty without one).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub temperatures: Vec<[f64; 2]>,
    /// The parts of the attached observers ([`rheodisk_observe::Observer::save`]),
    /// by the names they were attached with.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub observers: std::collections::BTreeMap<String, String>,
    /// FNV-1a of the first `profiles_bytes` bytes of `profiles.csv`: a
    /// resume refuses a file that is not the one this checkpoint continues.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profiles_fnv: Option<String>,
    /// FNV-1a of the trajectory's first `trajectory_frames` frames
    /// ([`frame_hash`]): a resume refuses another run's trajectory.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory_fnv: Option<String>,
    /// FNV-1a of the whole file with this field's value zeroed ([`seal`]),
    /// verified on resume: an edited sample, count or field is refused. The
    /// last field, so that it is the last `"checksum"` of the text.
    #[serde(default)]
    pub checksum: Option<String>,
}

impl Checkpoint {
    /// The checkpoint as a run writes it: its JSON text with the checksum of
    /// the whole text ([`Checkpoint::checksum`]).
    pub fn to_json(&self) -> String {
        let mut cp = self.clone();
        cp.checksum = unsealed();
        seal(serde_json::to_string(&cp).expect("a checkpoint serialises"))
    }
}

/// FNV-1a, 64 bit: the checksum of checkpoints and of the files a resume
/// continues, computed as they grow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fnv(pub u64);

impl Default for Fnv {
    fn default() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    /// Adds `bytes`.
    pub fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// The hash of `bytes` from the start.
    pub fn of(bytes: &[u8]) -> Self {
        let mut h = Fnv::default();
        h.update(bytes);
        h
    }

    /// As 16 hex digits.
    pub fn hex(self) -> String {
        format!("{:016x}", self.0)
    }
}

/// Adds a trajectory frame's content (step, box, positions as the files
/// keep them, in the cell, velocities, diameters, ids, contacts) to `h`:
/// what a resume compares the kept frames of the file with.
pub fn frame_hash(h: &mut Fnv, frame: &rheodisk_traj::Frame) {
    h.update(&frame.step.to_le_bytes());
    for v in [frame.box_lengths.0, frame.box_lengths.1, frame.tilt] {
        h.update(&v.to_bits().to_le_bytes());
    }
    let cell: Vec<[f64; 2]> = frame.pos.iter().map(|&p| frame.wrap_into_cell(p)).collect();
    let pairs = cell.iter().chain(frame.vel.iter().flatten());
    for p in pairs {
        h.update(&p[0].to_bits().to_le_bytes());
        h.update(&p[1].to_bits().to_le_bytes());
    }
    for d in &frame.diameter {
        h.update(&d.to_bits().to_le_bytes());
    }
    for k in frame.id.iter().chain(frame.contacts.iter().flatten()) {
        h.update(&k.to_le_bytes());
    }
}

/// The placeholder of `checksum` while the text is hashed.
const UNSEALED: &str = "\"checksum\":\"0000000000000000\"";

/// The checkpoint's JSON text `text`, serialised with `checksum:
/// Some("0000000000000000")`, with the checksum of the whole text put in its
/// place.
pub(crate) fn seal(mut text: String) -> String {
    let at = text
        .rfind(UNSEALED)
        .expect("a checkpoint serialised with its checksum placeholder");
    let sum = Fnv::of(text.as_bytes()).hex();
    text.replace_range(at..at + UNSEALED.len(), &format!("\"checksum\":\"{sum}\""));
    text
}

/// The placeholder a checkpoint is serialised with before [`seal`].
pub(crate) fn unsealed() -> Option<String> {
    Some("0".repeat(16))
}

/// Reads the checkpoint at `path` and checks it is whole: its checksum
/// matches its text (checkpoints written before the whole-file checksum
/// carry the state's only, which is checked instead); one with neither is
/// refused.
pub(crate) fn read_checkpoint(path: &Path) -> Result<Checkpoint, Error> {
    let format = |message: String| Error::Format {
        path: path.to_owned(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })?;
    let cp: Checkpoint = serde_json::from_str(&text).map_err(|e| format(e.to_string()))?;
    match (&cp.checksum, &cp.state_checksum) {
        (Some(sum), _) => {
            let field = format!("\"checksum\":\"{sum}\"");
            let whole = text.rfind(&field).map(|at| {
                let mut t = text.clone();
                t.replace_range(at..at + field.len(), UNSEALED);
                Fnv::of(t.as_bytes()).hex()
            });
            if whole.as_deref() != Some(sum.as_str()) {
                return Err(format(
                    "the file does not match its checksum: the checkpoint was edited or damaged since it was written (start the run again, or from an earlier copy)".into(),
                ));
            }
        }
        (None, Some(_)) => {}
        (None, None) => {
            return Err(format(
                "the checkpoint carries no checksum (`checksum`, `state_checksum`): it cannot be told from an edited or damaged one (start the run again)".into(),
            ));
        }
    }
    Ok(cp)
}

/// FNV-1a (64 bit) of the state's JSON text, as hex: tells a checkpoint
/// edited or damaged since it was written.
pub fn state_checksum(state: &serde_json::Value) -> String {
    let text = serde_json::to_string(state).expect("a state serialises");
    Fnv::of(text.as_bytes()).hex()
}

/// Checks the checkpoint's state against its checksum.
pub(crate) fn verify_state(path: &Path, cp: &Checkpoint) -> Result<(), Error> {
    if let Some(sum) = &cp.state_checksum
        && *sum != state_checksum(&cp.state)
    {
        return Err(Error::Format {
            path: path.to_owned(),
            message: "the state does not match its checksum: the checkpoint was edited or damaged since it was written (start the run again)".into(),
        });
    }
    Ok(())
}

/// A state in the layout of now. Before the drive had its own place in the
/// state (`State::drive`), the box carried it: a Lees-Edwards box its
/// `drive` (the law, left out for a constant rate) and strain `travel`, a
/// box between walls its `drive` (the wall drive), the top wall's
/// `velocity` and `displacement` and the `force` on the walls. These move
/// into `drive` (`law`, `travel`, `wall`), and the walls' box gets the wall
/// strain `displacement / l_y` it used to compute. A state in the layout of
/// now (or of a steady shear, the same in both) is returned as it is. The
/// checksum of a checkpoint is that of the state as stored: verify it
/// before migrating.
pub fn migrate_state(mut state: serde_json::Value) -> serde_json::Value {
    use serde_json::{Map, Value};
    let Some(top) = state.as_object_mut() else {
        return state;
    };
    if top.contains_key("drive") {
        return state;
    }
    let Some(Value::Object(b)) = top.get_mut("boundary") else {
        return state;
    };
    let mut drive = Map::new();
    let walls = ["bottom", "top", "velocity", "displacement"]
        .iter()
        .all(|k| b.contains_key(*k));
    if walls {
        let number = |b: &Map<String, Value>, k: &str| b.get(k).and_then(Value::as_f64);
        let (Some(bottom), Some(top), Some(displacement)) = (
            number(b, "bottom"),
            number(b, "top"),
            number(b, "displacement"),
        ) else {
            return state;
        };
        b.insert(
            "strain".into(),
            serde_json::json!(displacement / (top - bottom)),
        );
        if let Some(law) = b.remove("drive") {
            drive.insert("law".into(), serde_json::json!({ "Wall": law }));
        }
        let mut wall = Map::new();
        for k in ["velocity", "displacement", "force"] {
            if let Some(v) = b.remove(k) {
                wall.insert(k.into(), v);
            }
        }
        drive.insert("wall".into(), Value::Object(wall));
    } else if b.contains_key("shear_rate") {
        for (old, new) in [("drive", "law"), ("travel", "travel")] {
            if let Some(v) = b.remove(old) {
                drive.insert(new.into(), v);
            }
        }
    }
    if !drive.is_empty() {
        top.insert("drive".into(), Value::Object(drive));
    }
    state
}

/// The paths where two JSON values differ, with both values (`a` first).
fn differences(path: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys: std::collections::BTreeSet<&String> = x.keys().chain(y.keys()).collect();
            for k in keys {
                let null = Value::Null;
                let sub = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                differences(
                    &sub,
                    x.get(k).unwrap_or(&null),
                    y.get(k).unwrap_or(&null),
                    out,
                );
            }
        }
        _ if a != b => out.push(format!("{path} = {a} in config.ron, {b} in the checkpoint")),
        _ => {}
    }
}

/// Fields of `config.ron` that may be edited between a checkpoint and its
/// resume: they change how fast a run goes, never its bits.
pub const PERFORMANCE_FIELDS: [&str; 3] = [
    "integrator.threads",
    "integrator.skin",
    "integrator.active_skin",
];

/// Checks that a checkpoint belongs to the folder it is in: its state
/// matches its checksum, and the folder's `config.ron` is the run it holds.
pub(crate) fn verify_checkpoint(dir: &Path, cp: &Checkpoint) -> Result<(), Error> {
    verify_checkpoint_allowing(dir, cp, &[])
}

/// [`verify_checkpoint`], with the fields `allowed` (besides
/// [`PERFORMANCE_FIELDS`]) free to differ.
pub(crate) fn verify_checkpoint_allowing(
    dir: &Path,
    cp: &Checkpoint,
    allowed: &[&str],
) -> Result<(), Error> {
    verify_state(&dir.join(CHECKPOINT_FILE), cp)?;
    let config_path = dir.join(CONFIG_FILE);
    if let Ok(text) = std::fs::read_to_string(&config_path) {
        let written = RunConfig::from_ron(&text).map_err(|e| Error::Format {
            path: config_path.clone(),
            message: e.to_string(),
        })?;
        let strip = |c: &RunConfig| {
            let mut c = c.clone();
            c.program_version = None;
            serde_json::to_value(c).expect("a configuration serialises")
        };
        let mut diff = Vec::new();
        differences("", &strip(&written), &strip(&cp.config), &mut diff);
        diff.retain(|d| {
            !PERFORMANCE_FIELDS
                .iter()
                .chain(allowed)
                .any(|f| d.starts_with(&format!("{f} =")) || d.starts_with(&format!("{f}.")))
        });
        if !diff.is_empty() {
            return Err(Error::Format {
                path: config_path,
                message: format!(
                    "differs from the run its checkpoint holds: {} (undo the edit to resume, or start a new run in another folder)",
                    diff.join("; ")
                ),
            });
        }
    }
    Ok(())
}
