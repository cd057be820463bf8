//! LAMMPS data files for `atom_style sphere` in 2D (`dimension 2`), with a
//! triclinic box for the shear tilt.
//!
//! Written layout:
//!
//! ```text
//! rheodisk frame step=100 types=small,large strain=0.25
//!
//! 2 atoms
//! 2 atom types
//!
//! 0 10.0 xlo xhi
//! 0 8.0 ylo yhi
//! -0.5 0.5 zlo zhi
//! 3.0 0 0 xy xz yz
//!
//! Atoms # sphere
//!
//! 1 1 1.0 1.9098593171027443 1.0 2.0 0 0 0 0
//!
//! Velocities
//!
//! 1 0.1 0.0 0 0 0 0
//! ```
//!
//! * Atom lines are `id type diameter density x y z ix iy iz`, ids are
//!   [`Frame::id`] + 1 and types [`Frame::type_id`] + 1. The density
//!   follows LAMMPS's sphere convention `mass = density pi d^3 / 6`
//!   (evaluated as `density * (PI / 6 * d * d * d)`); the writer picks, among
//!   the densities within a few ulps of `mass / volume`, one for which that
//!   product gives the mass back exactly (there nearly always is one).
//! * Positions are wrapped into the tilted cell with image flags 0; a tilt
//!   outside LAMMPS's range `|xy| <= L_x/2` is first moved into it by a
//!   multiple of `L_x` (the same lattice).
//! * The title line keeps the step, the type names and the logged scalars;
//!   the contact numbers are not stored.
//!
//! The reader takes any 2D sphere data file. Positions are unwrapped with
//! their image flags (`x + ix L_x + iy xy`, `y + iy L_y`), taken relative to
//! `(xlo, ylo)`, and then moved by whole `b = (xy, L_y)` vectors into
//! `0 <= y < L_y` (so `x` shifts by the tilt for each crossing); the image
//! flags read are returned beside the frame. Without a `types=` title, two
//! types are named `small` and `large` by their mean diameters, other counts
//! `1`, `2`, … .

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;

use crate::Frame;
use crate::error::{Result, TrajError, io_err};

/// A configuration read from a LAMMPS data file.
#[derive(Debug, Clone, PartialEq)]
pub struct LammpsData {
    /// The configuration (contacts `None`; velocities when the file has a
    /// `Velocities` section).
    pub frame: Frame,
    /// Image flags `(ix, iy)` of each atom as read.
    pub images: Vec<[i64; 2]>,
    /// The title (first) line.
    pub title: String,
}

fn sphere_volume(d: f64) -> f64 {
    PI / 6.0 * d * d * d
}

/// A density that gives `mass` back through [`sphere_volume`].
fn density_for(mass: f64, d: f64) -> f64 {
    let vol = sphere_volume(d);
    let rho = mass / vol;
    let (mut up, mut down) = (rho, rho);
    for _ in 0..16 {
        if up * vol == mass {
            return up;
        }
        if down * vol == mass {
            return down;
        }
        up = up.next_up();
        down = down.next_down();
    }
    rho
}

fn check_title_name(name: &str) -> Result<()> {
    if name.is_empty()
        || name
            .chars()
            .any(|c| c.is_whitespace() || c == '=' || c == ',' || c == '#')
    {
        return Err(TrajError::BadName {
            name: name.to_string(),
            reason: "LAMMPS title names are non-empty, without whitespace, '=', ',' or '#'",
        });
    }
    Ok(())
}

/// The text of a LAMMPS data file holding `frame`.
pub fn format_lammps_data(frame: &Frame) -> Result<String> {
    frame.check()?;
    for name in frame
        .type_names
        .iter()
        .chain(frame.log.iter().map(|(k, _)| k))
    {
        check_title_name(name)?;
    }
    let mut seen = std::collections::HashSet::new();
    for &id in &frame.id {
        if !seen.insert(id) {
            return Err(TrajError::DuplicateId { id: id as u64 });
        }
    }
    let (lx, ly) = frame.box_lengths;
    let mut f = frame.clone();
    if f.tilt.abs() > 0.5 * lx {
        f.tilt -= (f.tilt / lx).round() * lx;
    }
    let mut s = String::new();
    let _ = write!(
        s,
        "rheodisk frame step={} types={}",
        f.step,
        f.type_names.join(",")
    );
    for (k, v) in &f.log {
        let _ = write!(s, " {k}={v:?}");
    }
    let _ = write!(
        s,
        "\n\n{} atoms\n{} atom types\n\n0 {lx:?} xlo xhi\n0 {ly:?} ylo yhi\n-0.5 0.5 zlo zhi\n{:?} 0 0 xy xz yz\n\nAtoms # sphere\n\n",
        f.len(),
        f.type_names.len().max(1),
        f.tilt
    );
    for k in 0..f.len() {
        let [x, y] = f.wrap_into_cell(f.pos[k]);
        let d = f.diameter[k];
        let _ = writeln!(
            s,
            "{} {} {d:?} {:?} {x:?} {y:?} 0 0 0 0",
            f.id[k] as u64 + 1,
            f.type_id[k] + 1,
            density_for(f.mass[k], d)
        );
    }
    if let Some(vel) = &f.vel {
        s.push_str("\nVelocities\n\n");
        for k in 0..f.len() {
            let _ = writeln!(
                s,
                "{} {:?} {:?} 0 0 0 0",
                f.id[k] as u64 + 1,
                vel[k][0],
                vel[k][1]
            );
        }
    }
    Ok(s)
}

/// Writes `frame` as a LAMMPS data file (see the module docs).
pub fn write_lammps_data(path: impl AsRef<Path>, frame: &Frame) -> Result<()> {
    let path = path.as_ref();
    let text = format_lammps_data(frame)?;
    std::fs::write(path, text).map_err(io_err(path))
}

/// Reads a LAMMPS data file (see the module docs).
pub fn read_lammps_data(path: impl AsRef<Path>) -> Result<LammpsData> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(io_err(path))?;
    parse_lammps_data(&text)
}

fn num<T: std::str::FromStr>(s: &str, line: usize, expected: &'static str) -> Result<T> {
    s.parse().map_err(|_| TrajError::Parse {
        line,
        expected,
        found: s.to_string(),
    })
}

/// The section keywords of LAMMPS data files.
const SECTIONS: [&str; 20] = [
    "Atoms",
    "Velocities",
    "Masses",
    "Ellipsoids",
    "Lines",
    "Triangles",
    "Bodies",
    "Bonds",
    "Angles",
    "Dihedrals",
    "Impropers",
    "Pair Coeffs",
    "PairIJ Coeffs",
    "Bond Coeffs",
    "Angle Coeffs",
    "Dihedral Coeffs",
    "Improper Coeffs",
    "Atom Type Labels",
    "Bond Type Labels",
    "Angle Type Labels",
];

fn section_of(line: &str) -> Option<&'static str> {
    let head = line.split('#').next().unwrap_or("").trim();
    SECTIONS.iter().copied().find(|&s| head == s)
}

/// Parses the text of a LAMMPS data file (see the module docs).
pub fn parse_lammps_data(text: &str) -> Result<LammpsData> {
    let lines: Vec<&str> = text.lines().collect();
    let title = lines.first().copied().unwrap_or("").to_string();
    let mut atoms = None;
    let mut types = None;
    let (mut xb, mut yb, mut zb, mut tilts) = (None, None, None, [0.0; 3]);
    let mut l = 1;
    // Header: until the first section keyword.
    while l < lines.len() && section_of(lines[l]).is_none() {
        let ln = l + 1;
        let body = lines[l].split('#').next().unwrap_or("").trim();
        let t: Vec<&str> = body.split_whitespace().collect();
        let tail = |k: usize| t[k..].join(" ");
        match t.len() {
            0 => {}
            _ if tail(1) == "atoms" => atoms = Some(num::<usize>(t[0], ln, "an atom count")?),
            _ if tail(1) == "atom types" => {
                types = Some(num::<usize>(t[0], ln, "an atom type count")?)
            }
            _ if t.len() == 4 && ["xlo xhi", "ylo yhi", "zlo zhi"].contains(&tail(2).as_str()) => {
                let lo: f64 = num(t[0], ln, "a box bound")?;
                let hi: f64 = num(t[1], ln, "a box bound")?;
                match t[2] {
                    "xlo" => xb = Some((lo, hi)),
                    "ylo" => yb = Some((lo, hi)),
                    _ => zb = Some((lo, hi, ln)),
                }
            }
            _ if t.len() == 6 && tail(3) == "xy xz yz" => {
                for k in 0..3 {
                    tilts[k] = num(t[k], ln, "a tilt factor")?;
                }
                if tilts[1] != 0.0 || tilts[2] != 0.0 {
                    return Err(TrajError::NotTwoDimensional {
                        line: ln,
                        what: "nonzero xz or yz tilt",
                    });
                }
            }
            _ => {}
        }
        l += 1;
    }
    let n = atoms.ok_or(TrajError::Missing {
        what: "\"N atoms\" header line",
    })?;
    let ntypes = types.ok_or(TrajError::Missing {
        what: "\"K atom types\" header line",
    })?;
    let (xlo, xhi) = xb.ok_or(TrajError::Missing {
        what: "\"xlo xhi\" header line",
    })?;
    let (ylo, yhi) = yb.ok_or(TrajError::Missing {
        what: "\"ylo yhi\" header line",
    })?;
    let (lx, ly) = (xhi - xlo, yhi - ylo);
    if let Some((zlo, zhi, ln)) = zb
        && (!(zlo < 0.0 && zhi > 0.0) || zhi - zlo > lx.max(ly))
    {
        return Err(TrajError::NotTwoDimensional {
            line: ln,
            what: "the z extent does not straddle z = 0 thinly (expected e.g. -0.5 0.5)",
        });
    }
    let tilt = tilts[0];
    // Sections.
    let mut atom_rows: Option<Vec<(usize, Vec<&str>)>> = None;
    let mut vel_rows: Option<Vec<(usize, Vec<&str>)>> = None;
    while l < lines.len() {
        let ln = l + 1;
        let Some(section) = section_of(lines[l]) else {
            let body = lines[l].split('#').next().unwrap_or("").trim();
            if body.is_empty() {
                l += 1;
                continue;
            }
            return Err(TrajError::Parse {
                line: ln,
                expected: "a section keyword (Atoms, Velocities, ...)",
                found: lines[l].to_string(),
            });
        };
        if section == "Atoms" {
            let style = lines[l]
                .split_once('#')
                .map(|(_, s)| s.trim())
                .unwrap_or("");
            if !style.is_empty() && style != "sphere" {
                return Err(TrajError::WrongAtomStyle {
                    line: ln,
                    style: style.to_string(),
                });
            }
        }
        l += 1;
        let mut rows = Vec::new();
        while l < lines.len() && section_of(lines[l]).is_none() {
            let body = lines[l].split('#').next().unwrap_or("").trim();
            if !body.is_empty() {
                rows.push((l + 1, body.split_whitespace().collect()));
            }
            l += 1;
        }
        match section {
            "Atoms" => atom_rows = Some(rows),
            "Velocities" => vel_rows = Some(rows),
            _ => {}
        }
    }
    let atom_rows = atom_rows.ok_or(TrajError::Missing {
        what: "Atoms section",
    })?;
    if atom_rows.len() != n {
        return Err(TrajError::CountMismatch {
            what: "Atoms section",
            expected: n,
            found: atom_rows.len(),
        });
    }
    let mut f = Frame {
        box_lengths: (lx, ly),
        tilt,
        ..Frame::default()
    };
    let mut images = Vec::with_capacity(n);
    let mut index = std::collections::HashMap::with_capacity(n);
    for (k, (ln, t)) in atom_rows.iter().enumerate() {
        let ln = *ln;
        if t.len() != 7 && t.len() != 10 {
            return Err(TrajError::Parse {
                line: ln,
                expected: "7 or 10 columns: id type diameter density x y z [ix iy iz]",
                found: t.join(" "),
            });
        }
        let id: u64 = num(t[0], ln, "an integer atom id")?;
        let ty: usize = num(t[1], ln, "an integer atom type")?;
        if id == 0 || id > u32::MAX as u64 + 1 {
            return Err(TrajError::Parse {
                line: ln,
                expected: "an atom id from 1 to 2^32",
                found: t[0].to_string(),
            });
        }
        if ty == 0 || ty > ntypes {
            return Err(TrajError::Parse {
                line: ln,
                expected: "an atom type from 1 to the number of atom types",
                found: t[1].to_string(),
            });
        }
        let d: f64 = num(t[2], ln, "a diameter")?;
        let rho: f64 = num(t[3], ln, "a density")?;
        let x: f64 = num(t[4], ln, "an x coordinate")?;
        let y: f64 = num(t[5], ln, "a y coordinate")?;
        let z: f64 = num(t[6], ln, "a z coordinate")?;
        let im = if t.len() == 10 {
            [
                num::<i64>(t[7], ln, "an integer image flag")?,
                num::<i64>(t[8], ln, "an integer image flag")?,
                num::<i64>(t[9], ln, "an integer image flag")?,
            ]
        } else {
            [0; 3]
        };
        if z != 0.0 || im[2] != 0 {
            return Err(TrajError::NotTwoDimensional {
                line: ln,
                what: "an atom with z != 0 or image flag iz != 0",
            });
        }
        if index.insert(id, k).is_some() {
            return Err(TrajError::DuplicateId { id });
        }
        let (ix, iy) = (im[0] as f64, im[1] as f64);
        let mut p = [x - xlo + ix * lx + iy * tilt, y - ylo + iy * ly];
        let shift = (p[1] / ly).floor();
        if shift != 0.0 {
            p = [p[0] - shift * tilt, p[1] - shift * ly];
        }
        f.pos.push(p);
        f.id.push((id - 1) as u32);
        f.type_id.push((ty - 1) as u32);
        f.diameter.push(d);
        f.mass.push(rho * sphere_volume(d));
        images.push([im[0], im[1]]);
    }
    if let Some(rows) = vel_rows {
        if rows.len() != n {
            return Err(TrajError::CountMismatch {
                what: "Velocities section",
                expected: n,
                found: rows.len(),
            });
        }
        let mut vel = vec![[0.0; 2]; n];
        let mut seen = vec![false; n];
        for (ln, t) in rows {
            if t.len() != 7 && t.len() != 4 {
                return Err(TrajError::Parse {
                    line: ln,
                    expected: "7 columns: id vx vy vz wx wy wz",
                    found: t.join(" "),
                });
            }
            let id: u64 = num(t[0], ln, "an integer atom id")?;
            let k = *index.get(&id).ok_or_else(|| TrajError::Parse {
                line: ln,
                expected: "the id of an atom of the Atoms section",
                found: t[0].to_string(),
            })?;
            let vz: f64 = num(t[3], ln, "a velocity")?;
            if vz != 0.0 {
                return Err(TrajError::NotTwoDimensional {
                    line: ln,
                    what: "an atom with vz != 0",
                });
            }
            if std::mem::replace(&mut seen[k], true) {
                return Err(TrajError::DuplicateId { id });
            }
            vel[k] = [num(t[1], ln, "a velocity")?, num(t[2], ln, "a velocity")?];
        }
        f.vel = Some(vel);
    }
    f.type_names = type_names(&title, ntypes, &f);
    f.step = 0;
    if let Some(rest) = title.strip_prefix("rheodisk frame") {
        for token in rest.split_whitespace() {
            let Some((k, v)) = token.split_once('=') else {
                continue;
            };
            match k {
                "step" => f.step = num(v, 1, "an integer step in the title")?,
                "types" => {}
                _ => f
                    .log
                    .push((k.to_string(), num(v, 1, "a number in the title")?)),
            }
        }
    }
    Ok(LammpsData {
        frame: f,
        images,
        title,
    })
}

fn type_names(title: &str, ntypes: usize, f: &Frame) -> Vec<String> {
    if let Some(rest) = title.strip_prefix("rheodisk frame") {
        for token in rest.split_whitespace() {
            if let Some(list) = token.strip_prefix("types=") {
                let names: Vec<String> = list
                    .split(',')
                    .filter(|s| !s.is_empty())
                    .map(String::from)
                    .collect();
                if names.len() == ntypes {
                    return names;
                }
            }
        }
    }
    if ntypes == 2 {
        let mean = |t: u32| {
            let (sum, count) = f
                .type_id
                .iter()
                .zip(&f.diameter)
                .filter(|&(&ty, _)| ty == t)
                .fold((0.0, 0), |(s, c), (_, &d)| (s + d, c + 1));
            if count == 0 {
                f64::NAN
            } else {
                sum / count as f64
            }
        };
        if mean(1) < mean(0) {
            return vec!["large".into(), "small".into()];
        }
        return vec!["small".into(), "large".into()];
    }
    (1..=ntypes).map(|t| t.to_string()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_gives_mass_back() {
        for d in [1.0, 1.4, 0.3, 2.7] {
            for m in [1.0, 0.5, 3.3] {
                assert_eq!(density_for(m, d) * sphere_volume(d), m, "d {d} m {m}");
            }
        }
    }
}
