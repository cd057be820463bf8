//! GSD trajectories in HOOMD-blue's `hoomd` schema, read by HOOMD, OVITO,
//! freud and the `gsd` Python package.
//!
//! # Chunks of a frame
//!
//! | chunk | type, shape | content |
//! |---|---|---|
//! | `configuration/step` | uint64, 1 | [`Frame::step`] |
//! | `configuration/dimensions` | uint8, 1 | 2 (frame 0 only) |
//! | `configuration/box` | float32, 6 | `[L_x, L_y, 1, xy/L_y, 0, 0]` (HOOMD's tilt factor is dimensionless) |
//! | `particles/N` | uint32, 1 | number of disks |
//! | `particles/types` | int8, types x (longest + 1) | NUL-padded type names |
//! | `particles/typeid`, `particles/diameter`, `particles/mass` | uint32 / float32, N | |
//! | `particles/position` | float32, N x 3 | centred on the box (`[-L/2, L/2)`), wrapped into the tilted cell, `z = 0` |
//! | `particles/velocity` | float32, N x 3 | when [`Frame::vel`] is `Some` |
//! | `log/particles/rheodisk/position` | float64, N x 2 | exact lab-frame positions, as in the frame (not centred, not wrapped) |
//! | `log/particles/rheodisk/velocity` | float64, N x 2 | exact velocities, when `Some` |
//! | `log/particles/rheodisk/diameter`, `.../mass` | float64, N | only when float32 would round them |
//! | `log/particles/rheodisk/id`, `.../contacts` | uint32, N | ids; contacts when `Some` |
//! | `log/rheodisk/<name>` | float64, 1 x 1 | each logged scalar of [`Frame::log`] |
//! | `log/rheodisk/frame/box_lengths`, `.../tilt` | float64, 2 and 1 x 1 | exact box |
//! | `log/rheodisk/frame/log_names` | uint8 | names of the logged scalars in order, each NUL-terminated |
//! | `log/particles/rheodisk/vector/<name>` | float64, N x 2 | each per-disk vector of [`Frame::vectors`] |
//! | `log/rheodisk/frame/vector_names` | uint8 | their names in order, each NUL-terminated |
//! | `log/rheodisk/frame/optional` | uint8, 2 | whether velocities and contacts are present |
//! | `log/rheodisk/frame/chunks` | uint32, 1 | number of chunks in the frame: a frame with fewer is torn |
//!
//! Per-disk chunks are left out of frames without disks. Logged scalar names
//! must be non-empty, free of NUL, and not start with `frame/`. A scalar
//! logged in an earlier frame but not in this one is written as NaN (the
//! `gsd` Python package fails on a frame that lacks a log chunk frame 0 also
//! lacks); `log_names` keeps the true set. For that package, log the same
//! names in every frame from frame 0 on, and keep velocities and contacts
//! present from frame 0 on if any frame has them.
//!
//! # Reading
//!
//! A chunk missing from frame `i` is taken from frame 0, as the GSD and
//! HOOMD conventions say, and failing that HOOMD's default (step 0, diameter
//! and mass 1, type `A`). The float64 copies are preferred to the float32
//! chunks of the same frame, so files of this crate come back exactly; files
//! of other writers come back from the float32 chunks, with positions moved
//! from the centred box to the corner origin of [`Frame`].

use std::path::Path;

use crate::Frame;
use crate::error::{Result, TrajError};
use crate::gsd_file::{Chunk, Entry, GsdFile, Kind};

/// The application name written into the header.
pub(crate) const APPLICATION: &str = "rheodisk";
const SCHEMA: &str = "hoomd";
const SCHEMA_VERSION: (u16, u16) = (1, 4);
const LOG_PREFIX: &str = "log/rheodisk/";
/// Prefix of the per-disk vectors of [`Frame::vectors`].
const VECTOR_PREFIX: &str = "log/particles/rheodisk/vector/";
const RESERVED_PREFIX: &str = "frame/";
const FRAME_PREFIX: &str = "log/rheodisk/frame/";

/// Writes frames to a GSD file, each frame whole and flushed.
pub struct GsdWriter {
    file: GsdFile,
}

impl std::fmt::Debug for GsdWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GsdWriter")
            .field("path", &self.file.path)
            .field("frames", &self.file.frames)
            .finish()
    }
}

fn f64s(v: impl IntoIterator<Item = f64>) -> Vec<u8> {
    v.into_iter().flat_map(f64::to_le_bytes).collect()
}

fn f32s(v: impl IntoIterator<Item = f32>) -> Vec<u8> {
    v.into_iter().flat_map(f32::to_le_bytes).collect()
}

fn u32s(v: impl IntoIterator<Item = u32>) -> Vec<u8> {
    v.into_iter().flat_map(u32::to_le_bytes).collect()
}

fn chunk(name: &str, kind: Kind, n: usize, m: u32, data: Vec<u8>) -> Chunk {
    Chunk {
        name: name.to_string(),
        kind,
        n: n as u64,
        m,
        data,
    }
}

/// True when every value survives a round trip through float32.
fn f32_exact(v: &[f64]) -> bool {
    v.iter().all(|&x| (x as f32) as f64 == x)
}

/// HOOMD position of a lab-frame position: wrapped into the cell, centred,
/// rounded to float32 without landing on the upper faces.
fn hoomd_position(frame: &Frame, p: [f64; 2]) -> [f32; 3] {
    let (lx, ly) = frame.box_lengths;
    let xy = frame.tilt;
    let [x, y] = frame.wrap_into_cell(p);
    let mut xc = x - 0.5 * (lx + xy);
    let mut y32 = (y - 0.5 * ly) as f32;
    if y32 as f64 >= 0.5 * ly {
        y32 = (-0.5 * ly) as f32;
        xc -= xy;
    }
    let mut x32 = xc as f32;
    let s = (x32 as f64 - y32 as f64 / ly * xy) / lx;
    if s >= 0.5 {
        x32 = (xc - lx) as f32;
    } else if s < -0.5 {
        x32 = (xc + lx) as f32;
    }
    [x32, y32, 0.0]
}

fn check_log_names(frame: &Frame) -> Result<()> {
    for (i, (name, _)) in frame.log.iter().enumerate() {
        let reason = if name.is_empty() {
            Some("empty")
        } else if name.contains('\0') {
            Some("contains NUL")
        } else if name.starts_with(RESERVED_PREFIX) {
            Some("names under frame/ are reserved for the exact state")
        } else if frame.log[..i].iter().any(|(k, _)| k == name) {
            Some("logged twice in one frame")
        } else {
            None
        };
        if let Some(reason) = reason {
            return Err(TrajError::BadName {
                name: name.clone(),
                reason,
            });
        }
    }
    Ok(())
}

/// The chunks of one frame, in the order of the module table.
fn frame_chunks(frame: &Frame, first: bool) -> Result<Vec<Chunk>> {
    frame.check()?;
    check_log_names(frame)?;
    for name in &frame.type_names {
        if name.contains('\0') {
            return Err(TrajError::BadName {
                name: name.clone(),
                reason: "type names have no NUL",
            });
        }
    }
    let n = frame.len();
    let (lx, ly) = frame.box_lengths;
    let mut c = vec![chunk(
        "configuration/step",
        Kind::U64,
        1,
        1,
        frame.step.to_le_bytes().to_vec(),
    )];
    if first {
        c.push(chunk("configuration/dimensions", Kind::U8, 1, 1, vec![2]));
    }
    let hoomd_box = [lx, ly, 1.0, frame.tilt / ly, 0.0, 0.0].map(|v| v as f32);
    c.push(chunk("configuration/box", Kind::F32, 6, 1, f32s(hoomd_box)));
    c.push(chunk("particles/N", Kind::U32, 1, 1, u32s([n as u32])));
    if !frame.type_names.is_empty() {
        let width = frame.type_names.iter().map(String::len).max().unwrap_or(0) + 1;
        let mut data = vec![0u8; width * frame.type_names.len()];
        for (k, name) in frame.type_names.iter().enumerate() {
            data[k * width..k * width + name.len()].copy_from_slice(name.as_bytes());
        }
        let types = frame.type_names.len();
        c.push(chunk(
            "particles/types",
            Kind::I8,
            types,
            width as u32,
            data,
        ));
    }
    if n > 0 {
        let pos = frame.pos.iter().flat_map(|&p| hoomd_position(frame, p));
        c.push(chunk("particles/position", Kind::F32, n, 3, f32s(pos)));
        let typeid = u32s(frame.type_id.iter().copied());
        c.push(chunk("particles/typeid", Kind::U32, n, 1, typeid));
        let diameter = f32s(frame.diameter.iter().map(|&d| d as f32));
        c.push(chunk("particles/diameter", Kind::F32, n, 1, diameter));
        let mass = f32s(frame.mass.iter().map(|&m| m as f32));
        c.push(chunk("particles/mass", Kind::F32, n, 1, mass));
        if let Some(vel) = &frame.vel {
            let v32 = vel.iter().flat_map(|&[vx, vy]| [vx as f32, vy as f32, 0.0]);
            c.push(chunk("particles/velocity", Kind::F32, n, 3, f32s(v32)));
        }
        let pos64 = f64s(frame.pos.iter().flatten().copied());
        c.push(chunk(
            "log/particles/rheodisk/position",
            Kind::F64,
            n,
            2,
            pos64,
        ));
        if let Some(vel) = &frame.vel {
            let v64 = f64s(vel.iter().flatten().copied());
            c.push(chunk(
                "log/particles/rheodisk/velocity",
                Kind::F64,
                n,
                2,
                v64,
            ));
        }
        if !f32_exact(&frame.diameter) {
            let d = f64s(frame.diameter.iter().copied());
            c.push(chunk("log/particles/rheodisk/diameter", Kind::F64, n, 1, d));
        }
        if !f32_exact(&frame.mass) {
            let m = f64s(frame.mass.iter().copied());
            c.push(chunk("log/particles/rheodisk/mass", Kind::F64, n, 1, m));
        }
        let id = u32s(frame.id.iter().copied());
        c.push(chunk("log/particles/rheodisk/id", Kind::U32, n, 1, id));
        if let Some(z) = &frame.contacts {
            let z = u32s(z.iter().copied());
            c.push(chunk("log/particles/rheodisk/contacts", Kind::U32, n, 1, z));
        }
    }
    for (name, v) in &frame.log {
        let full = format!("{LOG_PREFIX}{name}");
        c.push(chunk(&full, Kind::F64, 1, 1, f64s([*v])));
    }
    c.push(chunk(
        "log/rheodisk/frame/box_lengths",
        Kind::F64,
        2,
        1,
        f64s([lx, ly]),
    ));
    c.push(chunk(
        "log/rheodisk/frame/tilt",
        Kind::F64,
        1,
        1,
        f64s([frame.tilt]),
    ));
    let mut names = Vec::new();
    for (name, _) in &frame.log {
        names.extend_from_slice(name.as_bytes());
        names.push(0);
    }
    if names.is_empty() {
        names.push(0);
    }
    let len = names.len();
    c.push(chunk(
        "log/rheodisk/frame/log_names",
        Kind::U8,
        len,
        1,
        names,
    ));
    let mut names = Vec::new();
    for (name, v) in &frame.vectors {
        if name.is_empty() || name.contains('\0') || name.contains('/') {
            return Err(TrajError::BadName {
                name: name.clone(),
                reason: "vector names are non-empty, without NUL or '/'",
            });
        }
        if v.len() != n {
            return Err(TrajError::LengthMismatch {
                field: "vectors",
                len: v.len(),
                n,
            });
        }
        names.extend_from_slice(name.as_bytes());
        names.push(0);
        let data = f64s(v.iter().flatten().copied());
        c.push(chunk(
            &format!("{VECTOR_PREFIX}{name}"),
            Kind::F64,
            n,
            2,
            data,
        ));
    }
    if names.is_empty() {
        names.push(0);
    }
    let len = names.len();
    c.push(chunk(
        "log/rheodisk/frame/vector_names",
        Kind::U8,
        len,
        1,
        names,
    ));
    let optional = vec![frame.vel.is_some() as u8, frame.contacts.is_some() as u8];
    c.push(chunk(
        "log/rheodisk/frame/optional",
        Kind::U8,
        2,
        1,
        optional,
    ));
    Ok(c)
}

impl GsdWriter {
    /// Creates `path` (replacing any file there) as an empty GSD file of
    /// application `rheodisk`, schema `hoomd` 1.4.
    pub fn create(path: impl AsRef<Path>) -> Result<Self> {
        let file = GsdFile::create(path.as_ref(), APPLICATION, SCHEMA, SCHEMA_VERSION)?;
        Ok(GsdWriter { file })
    }

    /// Opens an existing GSD file to write more frames after its last
    /// complete frame. A torn last frame (left by a killed writer) is
    /// dropped from the file first.
    pub fn append(path: impl AsRef<Path>) -> Result<Self> {
        let file = GsdFile::open(path.as_ref(), true)?;
        Ok(GsdWriter { file })
    }

    /// Writes `frame` as the next frame: all its data, then its index
    /// entries, then a flush, so that a kill leaves at most this one frame
    /// torn. Fails before writing anything if the frame is inconsistent
    /// (see [`Frame::check`]) or a name cannot be stored.
    pub fn write_frame(&mut self, frame: &Frame) -> Result<()> {
        let mut chunks = frame_chunks(frame, self.file.frames == 0)?;
        // gsd.hoomd fails on a frame that lacks a log chunk which frame 0
        // lacks too: give every scalar logged before a NaN stand-in. The
        // log_names chunk keeps the frame's true set for this reader.
        let missing: Vec<String> = self
            .file
            .names
            .iter()
            .filter(|n| n.starts_with(LOG_PREFIX) && !n.starts_with(FRAME_PREFIX))
            .filter(|n| !chunks.iter().any(|c| &c.name == *n))
            .cloned()
            .collect();
        for name in missing {
            chunks.push(chunk(&name, Kind::F64, 1, 1, f64s([f64::NAN])));
        }
        self.file.write_frame(chunks)
    }

    /// Number of complete frames in the file.
    pub fn frames(&self) -> usize {
        self.file.frames as usize
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.file.path
    }
}

/// Reads frames of a GSD file in the `hoomd` schema.
pub struct GsdReader {
    file: GsdFile,
}

impl std::fmt::Debug for GsdReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GsdReader")
            .field("path", &self.file.path)
            .field("frames", &self.file.frames)
            .finish()
    }
}

/// Elements of a chunk widened to `f64`, with the chunk's shape.
struct Values {
    v: Vec<f64>,
    n: u64,
    m: u32,
}

impl GsdReader {
    /// Opens a GSD file and finds its complete frames (a torn last frame is
    /// not counted).
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        let file = GsdFile::open(path.as_ref(), false)?;
        Ok(GsdReader { file })
    }

    /// Number of complete frames.
    pub fn len(&self) -> usize {
        self.file.frames as usize
    }

    /// True for a file without complete frames.
    pub fn is_empty(&self) -> bool {
        self.file.frames == 0
    }

    /// The application that created the file.
    pub fn application(&self) -> &str {
        &self.file.application
    }

    /// The schema name and version, e.g. `("hoomd", (1, 4))`.
    pub fn schema(&self) -> (&str, (u16, u16)) {
        (&self.file.schema, self.file.schema_version)
    }

    /// Names of the chunks stored in frame `i` (without those taken from
    /// frame 0).
    pub fn chunk_names(&self, i: usize) -> Vec<&str> {
        self.file
            .frame_entries(i as u64)
            .iter()
            .map(|e| self.file.names[e.id as usize].as_str())
            .collect()
    }

    /// Index of frame `i`, counting from the end when negative (`-1` is the
    /// last frame).
    pub fn frame_index(&self, i: i64) -> Result<usize> {
        let frames = self.len();
        let k = if i < 0 { frames as i64 + i } else { i };
        if k < 0 || k >= frames as i64 {
            return Err(TrajError::FrameOutOfRange { index: i, frames });
        }
        Ok(k as usize)
    }

    /// The last complete frame.
    pub fn last_frame(&self) -> Result<Frame> {
        self.read_frame(self.frame_index(-1)?)
    }

    /// Looks up `name` in frame `i`, then in frame 0.
    fn find(&self, i: usize, name: &str) -> Option<Entry> {
        self.file
            .find(i as u64, name)
            .or_else(|| self.file.find(0, name))
    }

    /// The first of `names` found in frame `i`, else the first in frame 0.
    fn pick(&self, i: usize, names: &[&'static str]) -> Option<(Entry, &'static str)> {
        for frame in [i as u64, 0] {
            for &name in names {
                if let Some(e) = self.file.find(frame, name) {
                    return Some((e, name));
                }
            }
        }
        None
    }

    fn values(&self, i: usize, name: &str, e: &Entry) -> Result<Values> {
        let raw = self.file.read_entry(e)?;
        let v: Vec<f64> = match e.kind {
            1 => raw.iter().map(|&b| b as f64).collect(),
            3 => raw
                .chunks_exact(4)
                .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")) as f64)
                .collect(),
            4 => raw
                .chunks_exact(8)
                .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")) as f64)
                .collect(),
            7 => raw
                .chunks_exact(4)
                .map(|b| i32::from_le_bytes(b.try_into().expect("4 bytes")) as f64)
                .collect(),
            9 => raw
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes(b.try_into().expect("4 bytes")) as f64)
                .collect(),
            10 => raw
                .chunks_exact(8)
                .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
                .collect(),
            _ => {
                return Err(TrajError::BadChunk {
                    frame: i,
                    name: name.to_string(),
                    found: format!("GSD type {}", e.kind),
                    expected: "a numeric type (uint8, uint32, uint64, int32, float32, float64)",
                });
            }
        };
        Ok(Values { v, n: e.n, m: e.m })
    }

    /// A per-disk chunk: `n` rows of at least `cols` columns (extra columns
    /// dropped).
    fn rows(
        &self,
        i: usize,
        name: &str,
        e: &Entry,
        n: usize,
        cols: u32,
        expected: &'static str,
    ) -> Result<Vec<f64>> {
        let vals = self.values(i, name, e)?;
        if vals.n != n as u64 || vals.m < cols {
            return Err(TrajError::BadChunk {
                frame: i,
                name: name.to_string(),
                found: format!("{} x {}", vals.n, vals.m),
                expected,
            });
        }
        let m = vals.m as usize;
        let cols = cols as usize;
        Ok((0..n)
            .flat_map(|r| vals.v[r * m..r * m + cols].iter().copied())
            .collect())
    }

    fn scalar(&self, i: usize, name: &str, e: &Entry) -> Result<f64> {
        let vals = self.values(i, name, e)?;
        match vals.v.first() {
            Some(&v) if vals.n * vals.m as u64 == 1 => Ok(v),
            _ => Err(TrajError::BadChunk {
                frame: i,
                name: name.to_string(),
                found: format!("{} x {}", vals.n, vals.m),
                expected: "one value",
            }),
        }
    }

    fn required(&self, i: usize, name: &str) -> Result<Entry> {
        self.find(i, name).ok_or_else(|| TrajError::MissingChunk {
            frame: i,
            name: name.to_string(),
        })
    }

    /// Reads frame `i` (see [`GsdReader::frame_index`] for negative
    /// indices).
    pub fn read_frame(&self, i: usize) -> Result<Frame> {
        if i >= self.len() {
            return Err(TrajError::FrameOutOfRange {
                index: i as i64,
                frames: self.len(),
            });
        }
        let mut f = Frame::default();
        if let Some(e) = self.find(i, "configuration/step") {
            let raw = self.file.read_entry(&e)?;
            if e.kind != Kind::U64 as u8 || raw.len() != 8 {
                return Err(TrajError::BadChunk {
                    frame: i,
                    name: "configuration/step".into(),
                    found: format!("GSD type {}, {} x {}", e.kind, e.n, e.m),
                    expected: "uint64, 1 x 1",
                });
            }
            f.step = u64::from_le_bytes(raw.try_into().expect("8 bytes"));
        }
        let lengths = self.find(i, "log/rheodisk/frame/box_lengths");
        let tilt = self.find(i, "log/rheodisk/frame/tilt");
        if let (Some(l), Some(t)) = (lengths, tilt) {
            let name = "log/rheodisk/frame/box_lengths";
            let l = self.rows(i, name, &l, 2, 1, "float64, 2 x 1")?;
            f.box_lengths = (l[0], l[1]);
            f.tilt = self.scalar(i, "log/rheodisk/frame/tilt", &t)?;
        } else {
            let name = "configuration/box";
            let e = self.required(i, name)?;
            let b = self.rows(i, name, &e, 6, 1, "6 values")?;
            f.box_lengths = (b[0], b[1]);
            f.tilt = b[3] * b[1];
        }
        let n_entry = self.required(i, "particles/N")?;
        let n = self.scalar(i, "particles/N", &n_entry)? as usize;
        f.type_names = match self.find(i, "particles/types") {
            Some(e) => {
                let raw = self.file.read_entry(&e)?;
                let m = (e.m as usize).max(1);
                raw.chunks(m)
                    .map(|row| {
                        let len = row.iter().position(|&c| c == 0).unwrap_or(row.len());
                        String::from_utf8_lossy(&row[..len]).into_owned()
                    })
                    .collect()
            }
            None => vec!["A".to_string()],
        };
        if n > 0 {
            self.read_disks(i, n, &mut f)?;
        } else if let Some((vel, contacts)) = self.optional_flags(i)? {
            f.vel = vel.then(Vec::new);
            f.contacts = contacts.then(Vec::new);
        }
        f.log = self.read_log(i)?;
        f.vectors = self.read_vectors(i, n)?;
        Ok(f)
    }

    /// The per-disk vectors `log/rheodisk/frame/vector_names` lists.
    fn read_vectors(&self, i: usize, n: usize) -> Result<Vec<(String, Vec<[f64; 2]>)>> {
        let mut out = Vec::new();
        let Some(e) = self.find(i, "log/rheodisk/frame/vector_names") else {
            return Ok(out);
        };
        let raw = self.file.read_entry(&e)?;
        for name in raw.split(|&c| c == 0).filter(|s| !s.is_empty()) {
            let name = String::from_utf8_lossy(name).into_owned();
            let full = format!("{VECTOR_PREFIX}{name}");
            let e = self.required(i, &full)?;
            let v = self.rows(i, &full, &e, n, 2, "float64, N x 2")?;
            out.push((name, v.chunks_exact(2).map(|r| [r[0], r[1]]).collect()));
        }
        Ok(out)
    }

    /// Whether velocities and contacts are present, for files of this crate.
    fn optional_flags(&self, i: usize) -> Result<Option<(bool, bool)>> {
        let name = "log/rheodisk/frame/optional";
        match self.find(i, name) {
            Some(e) => {
                let v = self.rows(i, name, &e, 2, 1, "2 flags")?;
                Ok(Some((v[0] != 0.0, v[1] != 0.0)))
            }
            None => Ok(None),
        }
    }

    fn read_disks(&self, i: usize, n: usize, f: &mut Frame) -> Result<()> {
        let to_u32 = |v: Vec<f64>| v.into_iter().map(|x| x as u32).collect::<Vec<u32>>();
        let names = ["log/particles/rheodisk/position", "particles/position"];
        let (e, name) = self
            .pick(i, &names)
            .ok_or_else(|| TrajError::MissingChunk {
                frame: i,
                name: names[1].to_string(),
            })?;
        if name == names[0] {
            let p = self.rows(i, name, &e, n, 2, "float64, N x 2")?;
            f.pos = p.chunks_exact(2).map(|r| [r[0], r[1]]).collect();
        } else {
            // Centred float32 positions of other writers.
            let p = self.rows(i, name, &e, n, 3, "N x 3 positions")?;
            let (lx, ly) = f.box_lengths;
            let (x0, y0) = (0.5 * (lx + f.tilt), 0.5 * ly);
            f.pos = p.chunks_exact(3).map(|r| [r[0] + x0, r[1] + y0]).collect();
        }
        f.diameter = match self.pick(
            i,
            &["log/particles/rheodisk/diameter", "particles/diameter"],
        ) {
            Some((e, name)) => self.rows(i, name, &e, n, 1, "N values")?,
            None => vec![1.0; n],
        };
        f.mass = match self.pick(i, &["log/particles/rheodisk/mass", "particles/mass"]) {
            Some((e, name)) => self.rows(i, name, &e, n, 1, "N values")?,
            None => vec![1.0; n],
        };
        f.type_id = match self.pick(i, &["particles/typeid"]) {
            Some((e, name)) => to_u32(self.rows(i, name, &e, n, 1, "N values")?),
            None => vec![0; n],
        };
        f.id = match self.pick(i, &["log/particles/rheodisk/id"]) {
            Some((e, name)) => to_u32(self.rows(i, name, &e, n, 1, "N values")?),
            None => (0..n as u32).collect(),
        };
        let flags = self.optional_flags(i)?;
        let (want_vel, want_contacts) = flags.unwrap_or((true, true));
        if want_vel {
            let names = ["log/particles/rheodisk/velocity", "particles/velocity"];
            if let Some((e, name)) = self.pick(i, &names) {
                let cols = if name == names[0] { 2 } else { 3 };
                let v = self.rows(i, name, &e, n, cols, "N x 2 (float64) or N x 3")?;
                let m = cols as usize;
                f.vel = Some(v.chunks_exact(m).map(|r| [r[0], r[1]]).collect());
            } else if flags.is_some() {
                return Err(TrajError::MissingChunk {
                    frame: i,
                    name: names[0].to_string(),
                });
            }
        }
        if want_contacts {
            let name = "log/particles/rheodisk/contacts";
            if let Some((e, name)) = self.pick(i, &[name]) {
                f.contacts = Some(to_u32(self.rows(i, name, &e, n, 1, "N values")?));
            } else if flags.is_some() {
                return Err(TrajError::MissingChunk {
                    frame: i,
                    name: name.to_string(),
                });
            }
        }
        Ok(())
    }

    fn read_log(&self, i: usize) -> Result<Vec<(String, f64)>> {
        let mut log = Vec::new();
        if let Some(e) = self.find(i, "log/rheodisk/frame/log_names") {
            let raw = self.file.read_entry(&e)?;
            for name in raw.split(|&c| c == 0).filter(|s| !s.is_empty()) {
                let name = String::from_utf8_lossy(name).into_owned();
                let full = format!("{LOG_PREFIX}{name}");
                let e = self.required(i, &full)?;
                log.push((name, self.scalar(i, &full, &e)?));
            }
            return Ok(log);
        }
        // Other writers: every scalar under log/ outside log/particles/.
        for (id, full) in self.file.names.iter().enumerate() {
            if !full.starts_with("log/") || full.starts_with("log/particles/") {
                continue;
            }
            let Some(e) = self.find(i, full) else {
                continue;
            };
            if e.n * e.m as u64 != 1 || !(e.kind == 9 || e.kind == 10) {
                continue;
            }
            // A name listed twice (the file's name list is not checked for
            // duplicates) finds the entry of its first listing: read it once.
            if e.id as usize != id {
                continue;
            }
            let name = full
                .strip_prefix(LOG_PREFIX)
                .or_else(|| full.strip_prefix("log/"))
                .unwrap_or(full);
            log.push((name.to_string(), self.scalar(i, full, &e)?));
        }
        Ok(log)
    }
}
