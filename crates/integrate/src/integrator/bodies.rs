//! The walls' bodies: the frozen disks of the bottom and the top wall.
//!
//! Between rough walls each wall is a rigid body made of disks tagged in
//! [`Particles::wall`]. The step calls this twice: before the drift, the
//! top wall's disks get the wall's velocity (they drift with it, rigidly,
//! in the kick-drift pass, where their zero inverse mass leaves the force
//! out); after the forces, the force on each wall (the sum of the stored
//! force over its disks: the forces between two disks of one wall are not
//! in the list) goes to the drive. The wall's velocity, displacement and
//! the force are the drive's state ([`rheodisk_boundary::WallMotion`]);
//! this holds only which disks are whose.

use crate::{BOTTOM_WALL, Particles, TOP_WALL};
use rheodisk_boundary::Vec2;

/// The indices of the bottom and the top wall's disks, in the current
/// order (empty without walls).
#[derive(Debug, Clone, Default)]
pub(super) struct WallBodies {
    disks: [Vec<u32>; 2],
}

impl WallBodies {
    /// Indexes the wall disks by their tags (after construction and each
    /// re-sort).
    pub(super) fn index(&mut self, wall: &[u8]) {
        for (side, tag) in [BOTTOM_WALL, TOP_WALL].into_iter().enumerate() {
            let disks = &mut self.disks[side];
            disks.clear();
            disks.extend(
                wall.iter()
                    .enumerate()
                    .filter(|&(_, &w)| w == tag)
                    .map(|(i, _)| i as u32),
            );
        }
    }

    /// True without wall disks.
    pub(super) fn is_empty(&self) -> bool {
        self.disks[0].is_empty() && self.disks[1].is_empty()
    }

    /// At the start: every wall disk moves with its wall (`velocity(side)`,
    /// 0 bottom, 1 top), without a solve correction.
    pub(super) fn start(&self, p: &mut Particles, velocity: impl Fn(usize) -> Vec2) {
        for (side, disks) in self.disks.iter().enumerate() {
            for &i in disks {
                p.vel[i as usize] = velocity(side);
                p.correction[i as usize] = Vec2::zeros();
            }
        }
    }

    /// Gives the top wall's disks the velocity `v`.
    pub(super) fn move_top(&self, vel: &mut [Vec2], v: Vec2) {
        for &i in &self.disks[1] {
            vel[i as usize] = v;
        }
    }

    /// The force on the bottom and the top wall: the sum of `force` over
    /// each wall's disks.
    pub(super) fn forces(&self, force: &[Vec2]) -> [Vec2; 2] {
        let total = |disks: &[u32]| {
            disks
                .iter()
                .fold(Vec2::zeros(), |f, &i| f + force[i as usize])
        };
        [total(&self.disks[0]), total(&self.disks[1])]
    }
}
