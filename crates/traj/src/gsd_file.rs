//! The GSD file layer (file layout version 2.0), written from the format's
//! specification: a 256-byte header, an index of 32-byte entries (one per
//! chunk, sorted by frame then name id, unused entries zero), a name list of
//! NUL-terminated names, and the chunks' data.
//!
//! Layout of a file this module creates: header at 0, the index block right
//! after it, then the name list block, then data. New data always goes to
//! the end of the file. A frame is committed in this order:
//!
//! 1. its new names, into the free space of the name list, or else with the
//!    whole list into a larger block at the end of the file;
//! 2. all its chunk data, in one write at the end;
//! 3. its index entries, in one write into the free space of the index, or
//!    else with the whole index into a larger block at the end;
//! 4. the header, only when a block moved, and a flush.
//!
//! A writer killed before step 3 or 4 completes leaves index entries that
//! point past the end of the file or name ids the header's name list does
//! not have, no new entries at all (the header still names the old blocks),
//! or a frame with fewer entries than its `log/rheodisk/frame/chunks`
//! marker says: all mark a torn frame, which readers skip.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::error::{Result, TrajError, io_err};

pub(crate) const MAGIC: u64 = 0x65DF_65DF_65DF_65DF;
const HEADER_SIZE: u64 = 256;
const ENTRY_SIZE: u64 = 32;
/// The name list is allocated in units of this many bytes.
const NAME_UNIT: u64 = 64;
const INITIAL_INDEX_ENTRIES: u64 = 256;
const INITIAL_NAME_UNITS: u64 = 64;
/// Name of the per-frame marker chunk: the number of chunks in the frame.
pub(crate) const MARKER: &str = "log/rheodisk/frame/chunks";

/// GSD element types.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    U8 = 1,
    U32 = 3,
    U64 = 4,
    I8 = 5,
    F32 = 9,
    F64 = 10,
}

/// Size in bytes of one element of GSD type `t` (0 for unknown types).
pub(crate) fn type_size(t: u8) -> u64 {
    match t {
        1 | 5 | 11 => 1,
        2 | 6 => 2,
        3 | 7 | 9 => 4,
        4 | 8 | 10 => 8,
        _ => 0,
    }
}

/// One index entry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Entry {
    pub frame: u64,
    pub n: u64,
    pub location: u64,
    pub m: u32,
    pub id: u16,
    pub kind: u8,
}

impl Entry {
    pub fn bytes(&self) -> u64 {
        self.n
            .saturating_mul(self.m as u64)
            .saturating_mul(type_size(self.kind))
    }

    fn encode(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.frame.to_le_bytes());
        out.extend_from_slice(&self.n.to_le_bytes());
        out.extend_from_slice(&self.location.to_le_bytes());
        out.extend_from_slice(&self.m.to_le_bytes());
        out.extend_from_slice(&self.id.to_le_bytes());
        out.push(self.kind);
        out.push(0);
    }

    fn decode(b: &[u8]) -> Entry {
        let u64_at = |i: usize| u64::from_le_bytes(b[i..i + 8].try_into().expect("8 bytes"));
        Entry {
            frame: u64_at(0),
            n: u64_at(8),
            location: u64_at(16),
            m: u32::from_le_bytes(b[24..28].try_into().expect("4 bytes")),
            id: u16::from_le_bytes(b[28..30].try_into().expect("2 bytes")),
            kind: b[30],
        }
    }
}

/// A chunk to write: name, element type, shape `n x m`, little-endian data.
pub(crate) struct Chunk {
    pub name: String,
    pub kind: Kind,
    pub n: u64,
    pub m: u32,
    pub data: Vec<u8>,
}

/// An open GSD file with its header, names and the entries of its complete
/// frames.
pub(crate) struct GsdFile {
    pub path: PathBuf,
    /// Behind a lock so that reads through `&self` (seek, then read) from
    /// several threads do not interleave.
    file: Mutex<File>,
    index_location: u64,
    index_allocated: u64,
    namelist_location: u64,
    namelist_allocated: u64,
    /// Bytes of the name list in use.
    names_used: u64,
    pub names: Vec<String>,
    pub application: String,
    pub schema: String,
    pub schema_version: (u16, u16),
    /// Entries of the complete frames, sorted by (frame, id).
    pub entries: Vec<Entry>,
    /// Number of complete frames.
    pub frames: u64,
    /// Where the next data goes.
    end: u64,
}

fn fixed_str(b: &[u8]) -> String {
    let len = b.iter().position(|&c| c == 0).unwrap_or(b.len());
    String::from_utf8_lossy(&b[..len]).into_owned()
}

fn version(major: u16, minor: u16) -> u32 {
    ((major as u32) << 16) | minor as u32
}

impl GsdFile {
    /// Creates (or truncates) `path` as an empty GSD file.
    pub fn create(path: &Path, application: &str, schema: &str, sv: (u16, u16)) -> Result<Self> {
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(true)
            .open(path)
            .map_err(io_err(path))?;
        let index_location = HEADER_SIZE;
        let namelist_location = index_location + INITIAL_INDEX_ENTRIES * ENTRY_SIZE;
        let end = namelist_location + INITIAL_NAME_UNITS * NAME_UNIT;
        let mut g = GsdFile {
            path: path.to_path_buf(),
            file: Mutex::new(file),
            index_location,
            index_allocated: INITIAL_INDEX_ENTRIES,
            namelist_location,
            namelist_allocated: INITIAL_NAME_UNITS,
            names_used: 0,
            names: Vec::new(),
            application: application.to_string(),
            schema: schema.to_string(),
            schema_version: sv,
            entries: Vec::new(),
            frames: 0,
            end,
        };
        let mut buf = g.header_bytes();
        buf.resize(end as usize, 0);
        g.write_at(0, &buf)?;
        g.flush()?;
        Ok(g)
    }

    fn header_bytes(&self) -> Vec<u8> {
        let mut h = Vec::with_capacity(HEADER_SIZE as usize);
        for v in [
            MAGIC,
            self.index_location,
            self.index_allocated,
            self.namelist_location,
            self.namelist_allocated,
        ] {
            h.extend_from_slice(&v.to_le_bytes());
        }
        h.extend_from_slice(&version(self.schema_version.0, self.schema_version.1).to_le_bytes());
        h.extend_from_slice(&version(2, 0).to_le_bytes());
        for s in [&self.application, &self.schema] {
            let mut field = [0u8; 64];
            let b = s.as_bytes();
            let len = b.len().min(63);
            field[..len].copy_from_slice(&b[..len]);
            h.extend_from_slice(&field);
        }
        h.resize(HEADER_SIZE as usize, 0);
        h
    }

    /// Opens an existing GSD file and finds its complete frames. With
    /// `write`, the file is opened for appending and a torn last frame is
    /// cut off (its index entries zeroed, the file truncated after the last
    /// complete frame's data).
    pub fn open(path: &Path, write: bool) -> Result<Self> {
        let mut file = OpenOptions::new()
            .read(true)
            .write(write)
            .open(path)
            .map_err(io_err(path))?;
        let len = file.metadata().map_err(io_err(path))?.len();
        let mut head = vec![0u8; HEADER_SIZE.min(len) as usize];
        file.read_exact(&mut head).map_err(io_err(path))?;
        let magic = if head.len() >= 8 {
            u64::from_le_bytes(head[..8].try_into().expect("8 bytes"))
        } else {
            0
        };
        if magic != MAGIC {
            return Err(TrajError::NotGsd {
                path: path.to_path_buf(),
                magic,
            });
        }
        if len < HEADER_SIZE {
            return Err(TrajError::Truncated {
                path: path.to_path_buf(),
                what: "header",
                needed: HEADER_SIZE,
                len,
            });
        }
        let u64_at = |i: usize| u64::from_le_bytes(head[i..i + 8].try_into().expect("8 bytes"));
        let u32_at = |i: usize| u32::from_le_bytes(head[i..i + 4].try_into().expect("4 bytes"));
        let (index_location, index_allocated) = (u64_at(8), u64_at(16));
        let (namelist_location, namelist_allocated) = (u64_at(24), u64_at(32));
        let sv = u32_at(40);
        let gv = u32_at(44);
        let (major, minor) = ((gv >> 16) as u16, (gv & 0xffff) as u16);
        if major != 2 {
            return Err(TrajError::UnsupportedGsdVersion {
                path: path.to_path_buf(),
                major,
                minor,
            });
        }
        let truncated = |what, needed| TrajError::Truncated {
            path: path.to_path_buf(),
            what,
            needed,
            len,
        };
        let index_end = index_allocated
            .checked_mul(ENTRY_SIZE)
            .and_then(|b| b.checked_add(index_location))
            .unwrap_or(u64::MAX);
        if index_end > len {
            return Err(truncated("index", index_end));
        }
        let names_end = namelist_allocated
            .checked_mul(NAME_UNIT)
            .and_then(|b| b.checked_add(namelist_location))
            .unwrap_or(u64::MAX);
        if names_end > len {
            return Err(truncated("name list", names_end));
        }
        let mut g = GsdFile {
            path: path.to_path_buf(),
            file: Mutex::new(file),
            index_location,
            index_allocated,
            namelist_location,
            namelist_allocated,
            names_used: 0,
            names: Vec::new(),
            application: fixed_str(&head[48..112]),
            schema: fixed_str(&head[112..176]),
            schema_version: ((sv >> 16) as u16, (sv & 0xffff) as u16),
            entries: Vec::new(),
            frames: 0,
            end: index_end.max(names_end),
        };
        let mut nl = vec![0u8; (namelist_allocated * NAME_UNIT) as usize];
        g.read_at(namelist_location, &mut nl)?;
        let mut pos = 0usize;
        while pos < nl.len() && nl[pos] != 0 {
            let l = nl[pos..]
                .iter()
                .position(|&c| c == 0)
                .unwrap_or(nl.len() - pos);
            g.names
                .push(String::from_utf8_lossy(&nl[pos..pos + l]).into_owned());
            pos += l + 1;
        }
        g.names_used = pos as u64;
        let mut ib = vec![0u8; (index_allocated * ENTRY_SIZE) as usize];
        g.read_at(index_location, &mut ib)?;
        let all: Vec<Entry> = ib
            .chunks_exact(ENTRY_SIZE as usize)
            .map(Entry::decode)
            .take_while(|e| e.location != 0)
            .collect();
        let used = all.len();
        g.keep_complete(all, len);
        if write {
            // Zero the index entries of a torn frame and cut its data.
            let kept = g.entries.len();
            if kept < used {
                let zeros = vec![0u8; (used - kept) * ENTRY_SIZE as usize];
                g.write_at(index_location + kept as u64 * ENTRY_SIZE, &zeros)?;
            }
            let end = g.end;
            g.file_mut().set_len(end).map_err(io_err(path))?;
            g.flush()?;
        }
        Ok(g)
    }

    /// Keeps the entries of the leading run of complete frames.
    fn keep_complete(&mut self, all: Vec<Entry>, len: u64) {
        let marker_id = self.names.iter().position(|n| n == MARKER);
        // Files of this crate carry the marker in every frame: without it a
        // frame is torn. Other writers' frames are whole when their entries
        // are.
        let ours = self.application == crate::gsd::APPLICATION;
        let mut kept = 0;
        let mut frame = 0u64;
        let mut i = 0;
        while i < all.len() {
            if all[i].frame != frame {
                break;
            }
            let mut j = i;
            while j < all.len() && all[j].frame == frame {
                j += 1;
            }
            let group = &all[i..j];
            let valid = group.iter().all(|e| {
                (e.id as usize) < self.names.len()
                    && type_size(e.kind) > 0
                    && e.location
                        .checked_add(e.bytes())
                        .is_some_and(|end| end <= len)
            });
            let complete = valid
                && (!ours
                    || marker_id.is_some_and(|id| {
                        group.iter().find(|e| e.id as usize == id).is_some_and(|e| {
                            let mut b = [0u8; 4];
                            e.kind == Kind::U32 as u8
                                && e.n == 1
                                && self.read_at(e.location, &mut b).is_ok()
                                && u32::from_le_bytes(b) as usize == group.len()
                        })
                    }));
            if !complete {
                break;
            }
            for e in group {
                self.end = self.end.max(e.location + e.bytes());
            }
            kept = j;
            frame += 1;
            i = j;
        }
        self.frames = frame;
        let mut all = all;
        all.truncate(kept);
        self.entries = all;
    }

    fn read_at(&self, offset: u64, buf: &mut [u8]) -> Result<()> {
        let mut f = self.file.lock().unwrap_or_else(|e| e.into_inner());
        f.seek(SeekFrom::Start(offset))
            .map_err(io_err(&self.path))?;
        f.read_exact(buf).map_err(io_err(&self.path))
    }

    fn file_mut(&mut self) -> &mut File {
        self.file.get_mut().unwrap_or_else(|e| e.into_inner())
    }

    fn write_at(&mut self, offset: u64, buf: &[u8]) -> Result<()> {
        let path = self.path.clone();
        let f = self.file_mut();
        f.seek(SeekFrom::Start(offset)).map_err(io_err(&path))?;
        f.write_all(buf).map_err(io_err(&path))
    }

    fn flush(&mut self) -> Result<()> {
        let path = self.path.clone();
        self.file_mut().flush().map_err(io_err(&path))
    }

    /// The entry of chunk `name` in `frame`, if any.
    pub fn find(&self, frame: u64, name: &str) -> Option<Entry> {
        let id = self.names.iter().position(|n| n == name)? as u16;
        self.entries
            .binary_search_by(|e| (e.frame, e.id).cmp(&(frame, id)))
            .ok()
            .map(|k| self.entries[k])
    }

    /// The entries of `frame`.
    pub fn frame_entries(&self, frame: u64) -> &[Entry] {
        let lo = self.entries.partition_point(|e| e.frame < frame);
        let hi = self.entries.partition_point(|e| e.frame <= frame);
        &self.entries[lo..hi]
    }

    /// The raw bytes of a chunk.
    pub fn read_entry(&self, e: &Entry) -> Result<Vec<u8>> {
        let mut buf = vec![0u8; e.bytes() as usize];
        self.read_at(e.location, &mut buf)?;
        Ok(buf)
    }

    /// Writes one whole frame (its chunks plus the marker chunk) and flushes.
    pub fn write_frame(&mut self, chunks: Vec<Chunk>) -> Result<()> {
        let frame = self.frames;
        let count = chunks.len() as u32 + 1;
        let mut chunks = chunks;
        chunks.push(Chunk {
            name: MARKER.to_string(),
            kind: Kind::U32,
            n: 1,
            m: 1,
            data: count.to_le_bytes().to_vec(),
        });
        // Name ids, new names last; all checks before the first write.
        let mut new_names: Vec<&str> = Vec::new();
        let mut ids = Vec::with_capacity(chunks.len());
        for c in &chunks {
            let name = c.name.as_str();
            let id = match self.names.iter().position(|n| n == name) {
                Some(id) => id,
                None => {
                    if name.is_empty() || name.contains('\0') {
                        return Err(TrajError::BadName {
                            name: name.to_string(),
                            reason: "GSD chunk names are non-empty and have no NUL",
                        });
                    }
                    if new_names.contains(&name) {
                        return Err(TrajError::BadName {
                            name: name.to_string(),
                            reason: "two chunks of one frame have this name",
                        });
                    }
                    new_names.push(name);
                    self.names.len() + new_names.len() - 1
                }
            };
            if id >= u16::MAX as usize {
                return Err(TrajError::BadName {
                    name: name.to_string(),
                    reason: "a GSD file holds at most 65535 chunk names",
                });
            }
            ids.push(id as u16);
        }
        let mut relocated = false;
        // 1. New names: in place, or the whole list copied to a larger block
        //    at the end (the header moves to it in step 4).
        let mut name_bytes = Vec::new();
        for name in &new_names {
            name_bytes.extend_from_slice(name.as_bytes());
            name_bytes.push(0);
        }
        let used = self.names_used + name_bytes.len() as u64;
        let (mut nl_location, mut nl_allocated) = (self.namelist_location, self.namelist_allocated);
        if !name_bytes.is_empty() {
            // Keep one NUL after the last name so that readers see the end.
            if used < nl_allocated * NAME_UNIT {
                self.write_at(nl_location + self.names_used, &name_bytes)?;
            } else {
                nl_allocated = (2 * nl_allocated).max(used.div_ceil(NAME_UNIT) + 1);
                let mut buf = vec![0u8; self.names_used as usize];
                self.read_at(nl_location, &mut buf)?;
                buf.extend_from_slice(&name_bytes);
                buf.resize((nl_allocated * NAME_UNIT) as usize, 0);
                nl_location = self.end;
                self.write_at(nl_location, &buf)?;
                self.end += buf.len() as u64;
                relocated = true;
            }
        }
        // 2. All chunk data in one write at the end.
        let mut data = Vec::new();
        let mut new = Vec::with_capacity(chunks.len());
        for (c, &id) in chunks.iter().zip(&ids) {
            new.push(Entry {
                frame,
                n: c.n,
                location: self.end + data.len() as u64,
                m: c.m,
                id,
                kind: c.kind as u8,
            });
            data.extend_from_slice(&c.data);
        }
        let at = self.end;
        self.write_at(at, &data)?;
        self.end += data.len() as u64;
        new.sort_by_key(|e| e.id);
        // 3. Index entries: in place, or the whole index copied with them to
        //    a larger block at the end.
        let (mut ix_location, mut ix_allocated) = (self.index_location, self.index_allocated);
        let needed = self.entries.len() as u64 + new.len() as u64;
        let mut buf = Vec::new();
        if needed <= ix_allocated {
            for e in &new {
                e.encode(&mut buf);
            }
            let at = ix_location + self.entries.len() as u64 * ENTRY_SIZE;
            self.write_at(at, &buf)?;
        } else {
            ix_allocated = (2 * ix_allocated).max(needed);
            for e in self.entries.iter().chain(&new) {
                e.encode(&mut buf);
            }
            buf.resize((ix_allocated * ENTRY_SIZE) as usize, 0);
            ix_location = self.end;
            self.write_at(ix_location, &buf)?;
            self.end += buf.len() as u64;
            relocated = true;
        }
        // 4. The header last: before it, a torn frame is invisible.
        self.namelist_location = nl_location;
        self.namelist_allocated = nl_allocated;
        self.index_location = ix_location;
        self.index_allocated = ix_allocated;
        if relocated {
            let h = self.header_bytes();
            self.write_at(0, &h)?;
        }
        self.flush()?;
        self.names_used = used;
        self.names.extend(new_names.iter().map(|n| n.to_string()));
        self.entries.extend(new);
        self.frames += 1;
        Ok(())
    }
}
