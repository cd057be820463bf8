//! Slow, obviously-right twins shared by the physics tests: a brute-force
//! image search written from the lattice vectors (not from
//! `Boundary::min_image`), the model of `PHYSICS.md` written out from its
//! formulas, and seeded random configurations.
#![allow(dead_code)]

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rheodisk::{Particles, Vec2};

/// The sheared lattice, spelled out: images of `j` sit at
/// `r_j + m (lx, 0) + n (strain ly, ly)` and move with `v_j + n gammadot ly x_hat`.
/// The shift uses the *unwrapped* strain, so it checks the engine's wrapped offset.
#[derive(Debug, Clone, Copy)]
pub struct Lattice {
    pub lx: f64,
    pub ly: f64,
    pub strain: f64,
    pub rate: f64,
}

impl Lattice {
    /// `x` shift of the image row `n`.
    pub fn shift(&self, n: i64) -> f64 {
        n as f64 * self.strain * self.ly
    }

    /// Every image `(dr = r_i - r_j', n)` of `j` closer to `i` than `range`
    /// (strictly). Looks at the rows `n = -1, 0, 1` and in each row at the
    /// three columns around the nearest one: nine images in all.
    pub fn images_within(&self, ri: Vec2, rj: Vec2, range: f64) -> Vec<(Vec2, i64)> {
        let mut out = Vec::new();
        for n in -1i64..=1 {
            let dy = ri.y - rj.y - n as f64 * self.ly;
            let dx0 = ri.x - rj.x - self.shift(n);
            let m0 = (dx0 / self.lx).round() as i64;
            for m in m0 - 1..=m0 + 1 {
                let dr = Vec2::new(dx0 - m as f64 * self.lx, dy);
                if dr.norm() < range {
                    out.push((dr, n));
                }
            }
        }
        out
    }

    /// The nearest image of `j` seen from `i`: `(dr, n)`.
    pub fn nearest(&self, ri: Vec2, rj: Vec2) -> (Vec2, i64) {
        let mut best = (Vec2::new(f64::INFINITY, 0.0), 0);
        for n in -1i64..=1 {
            let dy = ri.y - rj.y - n as f64 * self.ly;
            let dx0 = ri.x - rj.x - self.shift(n);
            let m0 = (dx0 / self.lx).round() as i64;
            for m in m0 - 1..=m0 + 1 {
                let dr = Vec2::new(dx0 - m as f64 * self.lx, dy);
                if dr.norm() < best.0.norm() {
                    best = (dr, n);
                }
            }
        }
        best
    }
}

/// Eq. 1 of PHYSICS.md, written out independently of the engine:
/// `(energy, force along r_hat with + = repulsive)` at `r` for contact distance `d`.
pub fn ich_pair(r: f64, d: f64, u: f64) -> (f64, f64) {
    let x = r / d;
    if x < 1.0 + u {
        ((1.0 - x).powi(2) - 2.0 * u * u, 2.0 / d * (1.0 - x))
    } else if x < 1.0 + 2.0 * u {
        (-(1.0 + 2.0 * u - x).powi(2), -2.0 / d * (1.0 + 2.0 * u - x))
    } else {
        (0.0, 0.0)
    }
}

/// A seeded RNG.
pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

/// `n` disks, diameters 1 or 1.4 at random (at least one of each when
/// `n >= 2`), uniformly random positions in `[0, lx) x [0, ly)` sized for
/// packing fraction `phi` with aspect `ly / lx = aspect`.
pub fn random_disks(rng: &mut StdRng, n: usize, phi: f64, aspect: f64) -> (Particles, f64, f64) {
    let diameter: Vec<f64> = (0..n)
        .map(|i| match i {
            0 => 1.0,
            1 => 1.4,
            _ => {
                if rng.random::<bool>() {
                    1.0
                } else {
                    1.4
                }
            }
        })
        .collect();
    let area: f64 = diameter
        .iter()
        .map(|d| std::f64::consts::FRAC_PI_4 * d * d)
        .sum::<f64>()
        / phi;
    let lx = (area / aspect).sqrt();
    let ly = lx * aspect;
    let pos = (0..n)
        .map(|_| Vec2::new(rng.random::<f64>() * lx, rng.random::<f64>() * ly))
        .collect();
    (Particles::at_rest(pos, diameter), lx, ly)
}

/// Random peculiar velocities, uniform in `[-amp, amp]` per component.
pub fn random_velocities(rng: &mut StdRng, n: usize, amp: f64) -> Vec<Vec2> {
    if amp == 0.0 {
        return vec![Vec2::zeros(); n];
    }
    (0..n)
        .map(|_| Vec2::new(rng.random_range(-amp..amp), rng.random_range(-amp..amp)))
        .collect()
}

/// Relative difference `|a - b| / max(|a|, |b|, floor)`.
pub fn rel(a: f64, b: f64, floor: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(floor)
}

/// A temporary folder, removed on drop (also when the test fails), named
/// after the test file's `prefix`, the process and `name`.
pub struct TempDir(pub std::path::PathBuf);

impl TempDir {
    pub fn new(prefix: &str, name: &str) -> Self {
        let path =
            std::env::temp_dir().join(format!("rheodisk-{prefix}-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        Self(path)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
