//! The particle arrays.

use rheodisk_boundary::Vec2;
use serde::{Deserialize, Serialize};

/// Positions, peculiar velocities, diameters and masses of all disks.
///
/// Structure of arrays; index `i` is one disk across the arrays. The
/// integrator re-sorts the disks into cell order every few thousand steps
/// (at step counts fixed in advance, so a resumed run sorts at the same
/// steps) for memory locality; [`Particles::id`] follows each disk through
/// the re-sorts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Particles {
    /// Positions, wrapped into the box `[0, L_x) x [0, L_y)`.
    pub pos: Vec<Vec2>,
    /// Peculiar velocities `c = v - gammadot y x_hat`.
    pub vel: Vec<Vec2>,
    /// Diameters (units of `d_s`).
    pub diameter: Vec<f64>,
    /// Masses (units of `m`).
    pub mass: Vec<f64>,
    /// The disk's index in the initial configuration (what outputs that
    /// follow single disks map back to). Empty in files written before
    /// re-sorting existed: then the current order is taken as the initial one.
    #[serde(default)]
    pub id: Vec<u32>,
    /// The velocity correction of the last implicit damping solve (the
    /// end-of-step velocity minus the solve's predictor), which the next
    /// solve's predictor reuses. Evolving state of
    /// `Scheme::ImplicitDamping`, kept here so that a resumed run continues
    /// bit for bit; empty reads as zero.
    #[serde(default)]
    pub correction: Vec<Vec2>,
    /// Wall membership of each disk between rough walls
    /// (`rheodisk_boundary::Walls`): [`MOBILE`], [`BOTTOM_WALL`] or
    /// [`TOP_WALL`]. Empty (the default) when every disk is mobile. Wall
    /// disks are frozen: they move rigidly with their wall.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub wall: Vec<u8>,
}

/// Tag of a mobile disk in [`Particles::wall`].
pub const MOBILE: u8 = 0;
/// Tag of a disk of the bottom (fixed) wall.
pub const BOTTOM_WALL: u8 = 1;
/// Tag of a disk of the top (driven) wall.
pub const TOP_WALL: u8 = 2;

impl Particles {
    /// Disks at rest at `pos` with the given diameters and unit masses.
    pub fn at_rest(pos: Vec<Vec2>, diameter: Vec<f64>) -> Self {
        let n = pos.len();
        assert_eq!(diameter.len(), n, "one diameter per position");
        Self {
            pos,
            vel: vec![Vec2::zeros(); n],
            diameter,
            mass: vec![1.0; n],
            id: (0..n as u32).collect(),
            correction: vec![Vec2::zeros(); n],
            wall: Vec::new(),
        }
    }

    /// True when disk `i` is mobile (not part of a wall).
    #[inline]
    pub fn is_mobile(&self, i: usize) -> bool {
        self.wall.get(i).is_none_or(|&w| w == MOBILE)
    }

    /// Number of mobile disks.
    pub fn mobile_count(&self) -> usize {
        if self.wall.is_empty() {
            self.len()
        } else {
            self.wall.iter().filter(|&&w| w == MOBILE).count()
        }
    }

    /// Kinetic energy `sum m |c|^2 / 2` of the mobile disks.
    pub fn mobile_kinetic_energy(&self) -> f64 {
        self.mobile_sum(|c| c.norm_squared()) * 0.5
    }

    /// `sum m c_x c_y` over the mobile disks: the kinetic part of the virial
    /// of the shear stress.
    pub fn mobile_kinetic_xy(&self) -> f64 {
        self.mobile_sum(|c| c.x * c.y)
    }

    /// `sum m f(c)` over the mobile disks, in a fixed order (four partial
    /// sums over the disks by index modulo 4, then combined pairwise).
    fn mobile_sum(&self, f: impl Fn(Vec2) -> f64) -> f64 {
        let mut lanes = [0.0; 4];
        let n = self.vel.len().min(self.mass.len());
        let (vel, mass) = (&self.vel[..n], &self.mass[..n]);
        if self.wall.is_empty() {
            let (vc, mc) = (vel.chunks_exact(4), mass.chunks_exact(4));
            let (vr, mr) = (vc.remainder(), mc.remainder());
            for (v, m) in vc.zip(mc) {
                for l in 0..4 {
                    lanes[l] += m[l] * f(v[l]);
                }
            }
            for (l, (v, m)) in vr.iter().zip(mr).enumerate() {
                lanes[l] += m * f(*v);
            }
        } else {
            for (i, (c, m)) in vel.iter().zip(mass).enumerate() {
                let w = if self.wall[i] == MOBILE { *m } else { 0.0 };
                lanes[i & 3] += w * f(*c);
            }
        }
        (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
    }

    /// Number of disks.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there are no disks.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Total disk area `sum pi d_i^2 / 4`.
    pub fn disk_area(&self) -> f64 {
        self.diameter
            .iter()
            .map(|d| std::f64::consts::FRAC_PI_4 * d * d)
            .sum()
    }

    /// Total peculiar momentum `sum m_i c_i`.
    pub fn momentum(&self) -> Vec2 {
        self.vel.iter().zip(&self.mass).map(|(c, m)| c * *m).sum()
    }

    /// Largest diameter.
    pub fn max_diameter(&self) -> f64 {
        self.diameter.iter().cloned().fold(0.0, f64::max)
    }

    /// Smallest diameter.
    pub fn min_diameter(&self) -> f64 {
        self.diameter.iter().cloned().fold(f64::INFINITY, f64::min)
    }
}
