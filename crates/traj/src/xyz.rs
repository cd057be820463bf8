//! Extended XYZ trajectories, as OVITO and ASE read them.
//!
//! Each frame is the disk count, a comment line of `key=value` pairs, and one
//! line per disk:
//!
//! ```text
//! 2
//! Lattice="10.0 0.0 0.0 3.0 8.0 0.0 0.0 0.0 1.0" Properties=species:S:1:pos:R:3:radius:R:1:diameter:R:1:mass:R:1:id:I:1:velo:R:3:contacts:I:1 pbc="T T F" step=100 type_names="small large" strain=0.25
//! small 1.0 2.0 0.0 0.5 1.0 1.0 0 0.1 0.0 0.0 3
//! large 4.0 5.0 0.0 0.7 1.4 1.0 1 0.0 0.2 0.0 2
//! ```
//!
//! The lattice is 3D with a unit `c` vector, as OVITO expects; positions
//! have `z = 0` and are written wrapped into the tilted cell (a position
//! already inside is written unchanged). `velo` and `contacts` columns are
//! present when the frame has them. Every logged scalar is a `key=value`
//! pair; numbers are written in the shortest form that reads back exactly.
//! Log and type names must be non-empty and free of whitespace, `"` and `=`,
//! and logged names cannot be `Lattice`, `Properties`, `pbc`, `Origin`,
//! `step` or `type_names`.
//!
//! A frame is written whole with one write and flushed; the reader ignores a
//! torn last frame (fewer lines than announced, or a last line without its
//! newline).

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::Frame;
use crate::error::{Result, TrajError, io_err};

const RESERVED: [&str; 6] = [
    "Lattice",
    "Properties",
    "pbc",
    "Origin",
    "step",
    "type_names",
];

/// Writes frames to an extended XYZ file, each frame whole and flushed.
#[derive(Debug)]
pub struct XyzWriter {
    path: PathBuf,
    file: File,
    frames: usize,
}

fn check_name(name: &str, log: bool) -> Result<()> {
    let reason = if name.is_empty() {
        Some("empty")
    } else if name
        .chars()
        .any(|c| c.is_whitespace() || c == '"' || c == '=')
    {
        Some("extended XYZ names have no whitespace, '\"' or '='")
    } else if log && RESERVED.contains(&name) {
        Some("reserved key of the extended XYZ comment line")
    } else {
        None
    };
    match reason {
        Some(reason) => Err(TrajError::BadName {
            name: name.to_string(),
            reason,
        }),
        None => Ok(()),
    }
}

/// The text of one frame.
fn format_frame(f: &Frame) -> Result<String> {
    use std::fmt::Write as _;
    f.check()?;
    for name in &f.type_names {
        check_name(name, false)?;
    }
    for (name, _) in &f.log {
        check_name(name, true)?;
    }
    let (lx, ly) = f.box_lengths;
    let mut props = String::from("species:S:1:pos:R:3:radius:R:1:diameter:R:1:mass:R:1:id:I:1");
    if f.vel.is_some() {
        props.push_str(":velo:R:3");
    }
    if f.contacts.is_some() {
        props.push_str(":contacts:I:1");
    }
    let mut s = String::new();
    let _ = writeln!(s, "{}", f.len());
    let _ = write!(
        s,
        "Lattice=\"{lx:?} 0.0 0.0 {:?} {ly:?} 0.0 0.0 0.0 1.0\" Properties={props} pbc=\"T T F\" step={} type_names=\"{}\"",
        f.tilt,
        f.step,
        f.type_names.join(" ")
    );
    for (name, v) in &f.log {
        let _ = write!(s, " {name}={v:?}");
    }
    s.push('\n');
    for k in 0..f.len() {
        let [x, y] = f.wrap_into_cell(f.pos[k]);
        let d = f.diameter[k];
        let species = &f.type_names[f.type_id[k] as usize];
        let _ = write!(
            s,
            "{species} {x:?} {y:?} 0.0 {:?} {d:?} {:?} {}",
            d / 2.0,
            f.mass[k],
            f.id[k]
        );
        if let Some(v) = &f.vel {
            let _ = write!(s, " {:?} {:?} 0.0", v[k][0], v[k][1]);
        }
        if let Some(z) = &f.contacts {
            let _ = write!(s, " {}", z[k]);
        }
        s.push('\n');
    }
    Ok(s)
}

impl XyzWriter {
    /// Creates `path` (replacing any file there) as an empty trajectory.
    pub fn create(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref().to_path_buf();
        let file = File::create(&path).map_err(io_err(&path))?;
        Ok(XyzWriter {
            path,
            file,
            frames: 0,
        })
    }

    /// Opens an existing trajectory to write more frames after its last
    /// complete frame; a torn last frame is cut off first.
    pub fn append(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref().to_path_buf();
        let bytes = std::fs::read(&path).map_err(io_err(&path))?;
        let (frames, end) = scan(&bytes)?;
        let file = OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(io_err(&path))?;
        file.set_len(end as u64).map_err(io_err(&path))?;
        Ok(XyzWriter {
            path,
            file,
            frames: frames.len(),
        })
    }

    /// Appends `frame` with one write, then flushes.
    pub fn write_frame(&mut self, frame: &Frame) -> Result<()> {
        let text = format_frame(frame)?;
        self.file
            .write_all(text.as_bytes())
            .and_then(|()| self.file.flush())
            .map_err(io_err(&self.path))?;
        self.frames += 1;
        Ok(())
    }

    /// Number of complete frames in the file.
    pub fn frames(&self) -> usize {
        self.frames
    }
}

/// Reads every complete frame of an extended XYZ file.
pub fn read_xyz(path: impl AsRef<Path>) -> Result<Vec<Frame>> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    Ok(scan(&bytes)?.0)
}

/// Parses the complete frames of extended XYZ text (a torn last frame is
/// ignored).
pub fn parse_xyz(text: &str) -> Result<Vec<Frame>> {
    Ok(scan(text.as_bytes())?.0)
}

/// Complete frames and the byte offset where they end.
fn scan(bytes: &[u8]) -> Result<(Vec<Frame>, usize)> {
    // Invalid UTF-8 can only be a torn tail: keep the valid prefix.
    let text = match std::str::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => std::str::from_utf8(&bytes[..e.valid_up_to()]).expect("valid prefix"),
    };
    // Newline-terminated lines with their start offsets.
    let mut lines = Vec::new();
    let mut start = 0;
    while let Some(k) = text[start..].find('\n') {
        lines.push((start, &text[start..start + k]));
        start += k + 1;
    }
    let mut frames = Vec::new();
    let mut end = 0;
    let mut l = 0;
    while l < lines.len() {
        if lines[l].1.trim().is_empty() {
            l += 1;
            continue;
        }
        let count = lines[l].1.trim();
        let n: usize = count.parse().map_err(|_| TrajError::Parse {
            line: l + 1,
            expected: "the number of disks",
            found: count.to_string(),
        })?;
        if l + n + 2 > lines.len() {
            break;
        }
        frames.push(parse_frame(&lines[l..l + n + 2], l + 1, n)?);
        l += n + 2;
        end = lines[l - 1].0 + lines[l - 1].1.len() + 1;
    }
    Ok((frames, end))
}

/// Splits a comment line into `key=value` pairs (values may be quoted).
fn pairs(line: &str, line_no: usize) -> Result<Vec<(String, String)>> {
    let mut out = Vec::new();
    let mut rest = line.trim_start();
    while !rest.is_empty() {
        let eq = rest.find('=').ok_or_else(|| TrajError::Parse {
            line: line_no,
            expected: "key=value pairs",
            found: rest.to_string(),
        })?;
        let key = rest[..eq].trim().to_string();
        rest = &rest[eq + 1..];
        let value;
        if let Some(r) = rest.strip_prefix('"') {
            let close = r.find('"').ok_or_else(|| TrajError::Parse {
                line: line_no,
                expected: "a closing quote",
                found: rest.to_string(),
            })?;
            value = r[..close].to_string();
            rest = &r[close + 1..];
        } else {
            let stop = rest.find(char::is_whitespace).unwrap_or(rest.len());
            value = rest[..stop].to_string();
            rest = &rest[stop..];
        }
        out.push((key, value));
        rest = rest.trim_start();
    }
    Ok(out)
}

fn number<T: std::str::FromStr>(s: &str, line: usize, expected: &'static str) -> Result<T> {
    s.parse().map_err(|_| TrajError::Parse {
        line,
        expected,
        found: s.to_string(),
    })
}

/// One column group of `Properties`: name, first column, count.
struct Column {
    name: String,
    at: usize,
    count: usize,
}

fn parse_frame(lines: &[(usize, &str)], first: usize, n: usize) -> Result<Frame> {
    let cl = first + 1;
    let mut f = Frame::default();
    let mut lattice = None;
    let mut columns = Vec::new();
    let mut width = 0;
    let mut type_names = None;
    for (key, value) in pairs(lines[1].1, cl)? {
        match key.as_str() {
            "Lattice" => {
                let v: Vec<f64> = value
                    .split_whitespace()
                    .map(|s| number(s, cl, "a number in Lattice"))
                    .collect::<Result<_>>()?;
                if v.len() != 9 || v[1] != 0.0 || v[2] != 0.0 || v[5] != 0.0 {
                    return Err(TrajError::Parse {
                        line: cl,
                        expected: "a 2D lattice \"Lx 0 0 xy Ly 0 cx cy cz\"",
                        found: value,
                    });
                }
                lattice = Some((v[0], v[4], v[3]));
            }
            "Properties" => {
                let parts: Vec<&str> = value.split(':').collect();
                if !parts.len().is_multiple_of(3) {
                    return Err(TrajError::Parse {
                        line: cl,
                        expected: "Properties as name:type:count triples",
                        found: value,
                    });
                }
                for p in parts.chunks(3) {
                    let count: usize = number(p[2], cl, "a column count in Properties")?;
                    // Every column has a value on each line (a count of 0
                    // would point the next column's readers past the line).
                    if count == 0 {
                        return Err(TrajError::Parse {
                            line: cl,
                            expected: "a column count of at least 1 in Properties",
                            found: value,
                        });
                    }
                    columns.push(Column {
                        name: p[0].to_string(),
                        at: width,
                        count,
                    });
                    width += count;
                }
            }
            "step" => f.step = number(&value, cl, "an integer step")?,
            "type_names" => {
                type_names = Some(value.split_whitespace().map(String::from).collect());
            }
            "pbc" | "Origin" => {}
            _ => {
                if let Ok(v) = value.parse::<f64>() {
                    f.log.push((key, v));
                }
            }
        }
    }
    let (lx, ly, tilt) = lattice.ok_or_else(|| TrajError::Parse {
        line: cl,
        expected: "a Lattice=\"...\" key",
        found: lines[1].1.to_string(),
    })?;
    f.box_lengths = (lx, ly);
    f.tilt = tilt;
    let col = |name: &str| columns.iter().find(|c| c.name == name);
    let species = col("species").ok_or_else(|| TrajError::Parse {
        line: cl,
        expected: "a species column in Properties",
        found: lines[1].1.to_string(),
    })?;
    let pos = col("pos")
        .filter(|c| c.count >= 2)
        .ok_or_else(|| TrajError::Parse {
            line: cl,
            expected: "a pos:R:2 or pos:R:3 column in Properties",
            found: lines[1].1.to_string(),
        })?;
    let vel = col("velo").or_else(|| col("vel")).filter(|c| c.count >= 2);
    let mut names: Vec<String> = type_names.unwrap_or_default();
    let mut vels = Vec::new();
    let mut contacts = Vec::new();
    for (k, &(_, line)) in lines[2..].iter().enumerate() {
        let ln = first + 2 + k;
        let t: Vec<&str> = line.split_whitespace().collect();
        if t.len() != width {
            return Err(TrajError::Parse {
                line: ln,
                expected: "one value per column of Properties",
                found: line.to_string(),
            });
        }
        let real = |c: &Column, j: usize| number::<f64>(t[c.at + j], ln, "a number");
        let s = t[species.at];
        let type_id = match names.iter().position(|x| x == s) {
            Some(p) => p,
            None => {
                names.push(s.to_string());
                names.len() - 1
            }
        };
        f.type_id.push(type_id as u32);
        f.pos.push([real(pos, 0)?, real(pos, 1)?]);
        f.diameter.push(match (col("diameter"), col("radius")) {
            (Some(c), _) => real(c, 0)?,
            (None, Some(c)) => 2.0 * real(c, 0)?,
            (None, None) => 1.0,
        });
        f.mass.push(match col("mass") {
            Some(c) => real(c, 0)?,
            None => 1.0,
        });
        f.id.push(match col("id") {
            Some(c) => number(t[c.at], ln, "an integer id")?,
            None => k as u32,
        });
        if let Some(c) = vel {
            vels.push([real(c, 0)?, real(c, 1)?]);
        }
        if let Some(c) = col("contacts") {
            contacts.push(number(t[c.at], ln, "an integer contact number")?);
        }
    }
    debug_assert_eq!(f.pos.len(), n);
    f.type_names = names;
    f.vel = vel.map(|_| vels);
    f.contacts = col("contacts").map(|_| contacts);
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comment_pairs_keep_quoted_values() {
        let p = pairs("a=1 Lattice=\"1 2 3\" b=x", 2).unwrap();
        assert_eq!(p[1], ("Lattice".to_string(), "1 2 3".to_string()));
        assert_eq!(p[2], ("b".to_string(), "x".to_string()));
        assert!(matches!(
            pairs("a=\"1 2", 2),
            Err(TrajError::Parse { line: 2, .. })
        ));
    }
}
