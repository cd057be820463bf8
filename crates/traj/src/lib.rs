//! Configurations and trajectories of sheared disks, in the formats other
//! tools read: GSD (HOOMD-blue's format, read by OVITO, freud and the `gsd`
//! Python package), extended XYZ, and LAMMPS data files (atom style sphere).
//!
//! Everything goes through one plain type, [`Frame`]: a 2D configuration in a
//! box sheared by a tilt, with the quantities logged beside it. The crate
//! knows nothing of the engine; the run loop fills frames and the readers give
//! them back.
//!
//! | format | write | read | exact round trip |
//! |---|---|---|---|
//! | GSD (`hoomd` schema) | [`GsdWriter`] (create, append) | [`GsdReader`] | yes, through float64 copies beside HOOMD's float32 chunks |
//! | extended XYZ | [`XyzWriter`] (create, append) | [`read_xyz`], [`parse_xyz`] | yes for positions inside the cell (others are written wrapped) |
//! | LAMMPS data, `atom_style sphere` | [`write_lammps_data`], [`format_lammps_data`] | [`read_lammps_data`], [`parse_lammps_data`] | positions inside the cell, velocities, box, ids, types, step and log; masses through the density column (see [`format_lammps_data`]); no contacts |
//!
//! Trajectory writers write each frame whole and flush it, and their readers
//! ignore a torn last frame left by a killed writer; `append` cuts it off
//! before continuing.
//!
//! ```
//! use rheodisk_traj::{Frame, GsdReader, GsdWriter};
//!
//! let frame = Frame {
//!     step: 10,
//!     box_lengths: (4.0, 4.0),
//!     tilt: 0.4,
//!     pos: vec![[1.0, 1.0], [3.0, 2.5]],
//!     diameter: vec![1.0, 1.4],
//!     mass: vec![1.0, 1.0],
//!     type_id: vec![0, 1],
//!     type_names: vec!["small".into(), "large".into()],
//!     id: vec![0, 1],
//!     log: vec![("strain".into(), 0.1)],
//!     ..Frame::default()
//! };
//! let path = std::env::temp_dir().join(format!("doc-{}.gsd", std::process::id()));
//! let mut w = GsdWriter::create(&path)?;
//! w.write_frame(&frame)?;
//! let r = GsdReader::open(&path)?;
//! assert_eq!(r.len(), 1);
//! assert_eq!(r.read_frame(r.frame_index(-1)?)?, frame);
//! # std::fs::remove_file(&path).ok();
//! # Ok::<(), rheodisk_traj::TrajError>(())
//! ```

#![warn(missing_docs)]

mod error;
mod gsd;
mod gsd_file;
mod lammps;
mod xyz;

pub use error::{Result, TrajError};
pub use gsd::{GsdReader, GsdWriter};
pub use lammps::{
    LammpsData, format_lammps_data, parse_lammps_data, read_lammps_data, write_lammps_data,
};
pub use xyz::{XyzWriter, parse_xyz, read_xyz};

/// One configuration of disks in a sheared periodic box.
///
/// The box is the Lees-Edwards cell at strain `gamma`: lattice vectors
/// `a = (L_x, 0)` and `b = (xy, L_y)` with `xy = gamma L_y` wrapped into
/// `[-L_x/2, L_x/2)`, as LAMMPS and HOOMD draw a sheared cell. Positions are
/// in the lab frame with the origin at the box's lower-left corner:
/// `0 <= y < L_y`, and `x` anywhere (writers map it into the format's cell).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Frame {
    /// Steps done when the frame was taken.
    pub step: u64,
    /// Box lengths `(L_x, L_y)`.
    pub box_lengths: (f64, f64),
    /// Tilt `xy` (the Lees-Edwards offset of the top image, wrapped into
    /// `[-L_x/2, L_x/2)`).
    pub tilt: f64,
    /// Positions `(x, y)`, lab frame, `0 <= y < L_y`.
    pub pos: Vec<[f64; 2]>,
    /// Lab-frame velocities, the streaming velocity `gammadot y` with `y`
    /// from the box's bottom edge included (`None` when the source has
    /// none).
    pub vel: Option<Vec<[f64; 2]>>,
    /// Diameters (units of `d_s`).
    pub diameter: Vec<f64>,
    /// Masses.
    pub mass: Vec<f64>,
    /// Type index of each disk into [`Frame::type_names`].
    pub type_id: Vec<u32>,
    /// Type names (`["small", "large"]` for the bidisperse mixture; walls
    /// add `"wall"`).
    pub type_names: Vec<String>,
    /// Identity of each disk (its index in the initial configuration), so
    /// that frames can be matched disk by disk.
    pub id: Vec<u32>,
    /// Per-disk contact number (`None` when not recorded).
    pub contacts: Option<Vec<u32>>,
    /// Scalars logged with the frame, in order: `strain`, `time`, stresses,
    /// pressure, `z`, the model's parameters.
    pub log: Vec<(String, f64)>,
    /// Per-disk 2-vectors logged with the frame, by name (the engine's
    /// forces and solver state, so that a run started from the frame
    /// continues it exactly). GSD keeps them; XYZ and LAMMPS data files
    /// do not.
    pub vectors: Vec<(String, Vec<[f64; 2]>)>,
}

impl Frame {
    /// Number of disks.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True for a frame without disks.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// The logged scalar `name`, if present.
    pub fn logged(&self, name: &str) -> Option<f64> {
        self.log.iter().find(|(k, _)| k == name).map(|&(_, v)| v)
    }
}

impl Frame {
    /// Checks that the frame can be written: one entry per disk in every
    /// per-disk array, type indices in range, a finite positive box and finite
    /// positions.
    pub fn check(&self) -> Result<()> {
        let n = self.pos.len();
        let lens = [
            ("diameter", self.diameter.len()),
            ("mass", self.mass.len()),
            ("type_id", self.type_id.len()),
            ("id", self.id.len()),
            ("vel", self.vel.as_ref().map_or(n, Vec::len)),
            ("contacts", self.contacts.as_ref().map_or(n, Vec::len)),
        ];
        for (field, len) in lens {
            if len != n {
                return Err(TrajError::LengthMismatch { field, len, n });
            }
        }
        let (lx, ly) = self.box_lengths;
        if !(lx > 0.0 && ly > 0.0 && lx.is_finite() && ly.is_finite() && self.tilt.is_finite()) {
            return Err(TrajError::InvalidBox {
                lx,
                ly,
                tilt: self.tilt,
            });
        }
        for (index, &t) in self.type_id.iter().enumerate() {
            if t as usize >= self.type_names.len() {
                return Err(TrajError::BadTypeId {
                    index,
                    type_id: t,
                    types: self.type_names.len(),
                });
            }
        }
        for (index, &[x, y]) in self.pos.iter().enumerate() {
            if !(x.is_finite() && y.is_finite()) {
                return Err(TrajError::NonFinitePosition { index, x, y });
            }
        }
        Ok(())
    }

    /// Position `p` moved by whole lattice vectors into the cell
    /// `{s a + t b : s, t in [0, 1)}` with `a = (L_x, 0)`, `b = (xy, L_y)`.
    /// A position already inside comes back bit for bit.
    pub fn wrap_into_cell(&self, p: [f64; 2]) -> [f64; 2] {
        let (lx, ly) = self.box_lengths;
        let [mut x, mut y] = p;
        let t = (y / ly).floor();
        if !(0.0..ly).contains(&y) && t != 0.0 {
            y -= t * ly;
            x -= t * self.tilt;
        }
        // Rounding can leave y == ly after the shift.
        if y >= ly {
            y -= ly;
            x -= self.tilt;
        } else if y < 0.0 {
            y += ly;
            x += self.tilt;
        }
        let s = ((x - y / ly * self.tilt) / lx).floor();
        if s != 0.0 {
            x -= s * lx;
        }
        let s = (x - y / ly * self.tilt) / lx;
        if s >= 1.0 {
            x -= lx;
        } else if s < 0.0 {
            x += lx;
        }
        [x, y]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> Frame {
        Frame {
            box_lengths: (10.0, 8.0),
            tilt: 3.0,
            ..Frame::default()
        }
    }

    #[test]
    fn wrap_keeps_inside_points_and_moves_outside_ones_by_lattice_vectors() {
        let f = frame();
        for p in [[0.0, 0.0], [12.9, 7.99], [1.0, 4.0], [3.0, 7.5]] {
            let w = f.wrap_into_cell(p);
            let s = (w[0] - w[1] / 8.0 * 3.0) / 10.0;
            assert!(
                (0.0..1.0).contains(&s) && (0.0..8.0).contains(&w[1]),
                "{p:?} -> {w:?}"
            );
        }
        assert_eq!(f.wrap_into_cell([2.0, 4.0]), [2.0, 4.0]);
        assert_eq!(f.wrap_into_cell([-8.0, 4.0]), [2.0, 4.0]);
        assert_eq!(f.wrap_into_cell([5.0, 12.0]), [2.0, 4.0]);
        assert_eq!(f.wrap_into_cell([-2.0, -4.0]), [11.0, 4.0]);
    }

    #[test]
    fn check_names_the_bad_field() {
        let mut f = frame();
        f.pos = vec![[0.0, 0.0]];
        f.diameter = vec![1.0];
        f.mass = vec![1.0];
        f.type_id = vec![0];
        f.type_names = vec!["small".into()];
        f.id = vec![0];
        assert!(f.check().is_ok());
        f.vel = Some(vec![]);
        assert!(matches!(
            f.check(),
            Err(TrajError::LengthMismatch { field: "vel", .. })
        ));
        f.vel = None;
        f.type_id = vec![1];
        assert!(matches!(f.check(), Err(TrajError::BadTypeId { .. })));
    }
}
