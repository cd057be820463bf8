//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong while writing or reading a configuration.
#[derive(Debug, thiserror::Error)]
pub enum TrajError {
    /// The operating system refused a read or a write.
    #[error("I/O error on {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The file does not start with the GSD magic number.
    #[error("{path} is not a GSD file (first 8 bytes {magic:#018x}, expected 0x65df65df65df65df)")]
    NotGsd {
        /// The file.
        path: PathBuf,
        /// The first 8 bytes read as a little-endian integer (0 when shorter).
        magic: u64,
    },
    /// A GSD file ends before a block its header points to.
    #[error("{path} is truncated: the {what} needs bytes up to {needed} but the file has {len}")]
    Truncated {
        /// The file.
        path: PathBuf,
        /// The block that is cut off (`"header"`, `"index"`, `"name list"`).
        what: &'static str,
        /// The offset one past the block's last byte.
        needed: u64,
        /// The file's length in bytes.
        len: u64,
    },
    /// A GSD file layout version this crate does not read.
    #[error("{path}: GSD file version {major}.{minor} is not supported (2.x is)")]
    UnsupportedGsdVersion {
        /// The file.
        path: PathBuf,
        /// Major version.
        major: u16,
        /// Minor version.
        minor: u16,
    },
    /// A chunk a frame needs is in neither that frame nor frame 0.
    #[error("frame {frame} has no chunk {name} (nor has frame 0)")]
    MissingChunk {
        /// Frame index.
        frame: usize,
        /// Chunk name.
        name: String,
    },
    /// A chunk has the wrong type or shape.
    #[error("chunk {name} in frame {frame} is {found}, expected {expected}")]
    BadChunk {
        /// Frame index.
        frame: usize,
        /// Chunk name.
        name: String,
        /// What was found, e.g. `"type 9, 256 x 3"`.
        found: String,
        /// What the reader needs, e.g. `"float32, N x 3"`.
        expected: &'static str,
    },
    /// A frame index outside the file's complete frames.
    #[error(
        "frame {index} out of range: the file has {frames} complete frames (valid indices 0..{frames}, or -{frames}..-1 from the end)"
    )]
    FrameOutOfRange {
        /// The index asked for.
        index: i64,
        /// Number of complete frames.
        frames: usize,
    },
    /// A per-disk array of a frame does not have one entry per disk.
    #[error("frame field {field} has {len} entries for {n} disks")]
    LengthMismatch {
        /// Field name.
        field: &'static str,
        /// Its length.
        len: usize,
        /// Number of disks (`pos.len()`).
        n: usize,
    },
    /// A disk's type index is not an index into the type names.
    #[error("disk {index} has type {type_id} but there are {types} type names")]
    BadTypeId {
        /// Disk index.
        index: usize,
        /// Its type index.
        type_id: u32,
        /// Number of type names.
        types: usize,
    },
    /// Box lengths that are not finite and positive, or a non-finite tilt.
    #[error("invalid box: lengths ({lx}, {ly}), tilt {tilt}")]
    InvalidBox {
        /// `L_x`.
        lx: f64,
        /// `L_y`.
        ly: f64,
        /// Tilt `xy`.
        tilt: f64,
    },
    /// A non-finite position.
    #[error("disk {index} has a non-finite position ({x}, {y})")]
    NonFinitePosition {
        /// Disk index.
        index: usize,
        /// `x`.
        x: f64,
        /// `y`.
        y: f64,
    },
    /// A name (logged scalar or type) that the format cannot hold.
    #[error("name {name:?} cannot be written: {reason}")]
    BadName {
        /// The name.
        name: String,
        /// Why it is refused.
        reason: &'static str,
    },
    /// Two disks share an id where the format needs unique ids.
    #[error("disk id {id} appears twice")]
    DuplicateId {
        /// The id.
        id: u64,
    },
    /// A text file (XYZ or LAMMPS data) has a line the reader cannot use.
    #[error("line {line}: expected {expected}, found {found:?}")]
    Parse {
        /// Line number, from 1.
        line: usize,
        /// What the reader expected there.
        expected: &'static str,
        /// The offending text.
        found: String,
    },
    /// A LAMMPS data file whose `Atoms` section is not `atom_style sphere`.
    #[error("line {line}: atom style {style:?}, expected sphere (Atoms # sphere)")]
    WrongAtomStyle {
        /// Line number of the `Atoms` line.
        line: usize,
        /// The style named there.
        style: String,
    },
    /// A LAMMPS data file that describes a 3D system.
    #[error("line {line}: not a 2D system: {what}")]
    NotTwoDimensional {
        /// Line number (0 when it concerns the header as a whole).
        line: usize,
        /// What makes it 3D.
        what: &'static str,
    },
    /// A required header line or section is absent.
    #[error("missing {what}")]
    Missing {
        /// The line or section, e.g. `"Atoms section"`.
        what: &'static str,
    },
    /// A section's number of entries does not match the header's count.
    #[error("{what}: {found} entries, expected {expected}")]
    CountMismatch {
        /// The section.
        what: &'static str,
        /// The header's count.
        expected: usize,
        /// Entries found.
        found: usize,
    },
}

/// Shorthand for results of this crate.
pub type Result<T, E = TrajError> = std::result::Result<T, E>;

/// Wraps an I/O error with its path.
pub(crate) fn io_err(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> TrajError + '_ {
    move |source| TrajError::Io {
        path: path.to_path_buf(),
        source,
    }
}
