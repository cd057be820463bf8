//! Local profiles across the gradient direction, for shear bands.

use crate::{Observer, Snapshot};
use rheodisk_boundary::{Boundary, LeesEdwards};
use rheodisk_neighbour::NeighbourList;
use serde::{Deserialize, Serialize};

/// Accumulates, per slab of `y`, the number of disks, their mean lab-frame
/// velocity `v_x = c_x + gammadot y` and their coordination number (neighbours
/// within `range_factor d_ij`), over every observation.
///
/// Slab `k` covers `y` in `[k, k + 1) L_y / slabs`. A disk's neighbours are
/// counted for the slab of that disk.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Profile {
    slabs: usize,
    range_factor: f64,
    observations: u64,
    count: Vec<f64>,
    velocity_x: Vec<f64>,
    neighbours: Vec<f64>,
    #[serde(skip)]
    list: Option<NeighbourList>,
    #[serde(skip)]
    per_particle: Vec<u32>,
}

/// One slab of a [`Profile`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Slab {
    /// Centre of the slab.
    pub y: f64,
    /// Mean number of disks in the slab.
    pub disks: f64,
    /// Mean lab-frame `v_x` of those disks.
    pub velocity_x: f64,
    /// Local shear rate `d v_x / d y` (central difference; one-sided at the edges).
    pub shear_rate: f64,
    /// Mean coordination number of those disks.
    pub z: f64,
}

impl Profile {
    /// A profile of `slabs` slabs counting neighbours within `range_factor d_ij`
    /// (`1 + 2u` for Eq. 1).
    pub fn new(slabs: usize, range_factor: f64) -> Self {
        let slabs = slabs.max(1);
        Self {
            slabs,
            range_factor,
            observations: 0,
            count: vec![0.0; slabs],
            velocity_x: vec![0.0; slabs],
            neighbours: vec![0.0; slabs],
            list: None,
            per_particle: Vec::new(),
        }
    }

    /// Observations accumulated.
    pub fn observations(&self) -> u64 {
        self.observations
    }

    /// The slabs of a box of height `ly`, averaged over all observations.
    pub fn slabs(&self, ly: f64) -> Vec<Slab> {
        let h = ly / self.slabs as f64;
        let obs = self.observations.max(1) as f64;
        let v: Vec<f64> = (0..self.slabs)
            .map(|k| self.velocity_x[k] / self.count[k].max(1.0))
            .collect();
        (0..self.slabs)
            .map(|k| {
                let (lo, hi) = (k.saturating_sub(1), (k + 1).min(self.slabs - 1));
                let shear_rate = if hi > lo {
                    (v[hi] - v[lo]) / ((hi - lo) as f64 * h)
                } else {
                    0.0
                };
                Slab {
                    y: (k as f64 + 0.5) * h,
                    disks: self.count[k] / obs,
                    velocity_x: v[k],
                    shear_rate,
                    z: self.neighbours[k] / self.count[k].max(1.0),
                }
            })
            .collect()
    }

    /// The profile as CSV text (`y,disks,velocity_x,shear_rate,z`).
    pub fn to_csv(&self, ly: f64) -> String {
        let mut out = String::from("y,disks,velocity_x,shear_rate,z\n");
        for s in self.slabs(ly) {
            out.push_str(&format!(
                "{:e},{:e},{:e},{:e},{:e}\n",
                s.y, s.disks, s.velocity_x, s.shear_rate, s.z
            ));
        }
        out
    }
}

impl Observer for Profile {
    fn observe(&mut self, s: &Snapshot<'_>) {
        let p = s.particles;
        let (lx, ly) = s.box_lengths;
        let Ok(boundary) = LeesEdwards::at_strain(lx, ly, s.shear_rate, s.strain) else {
            return;
        };
        let factor = self.range_factor;
        let max_cut = factor * p.max_diameter();
        // A tiny skin: the list is rebuilt at every observation.
        let list = self
            .list
            .get_or_insert_with(|| NeighbourList::new(max_cut, 1e-9).expect("positive skin"));
        if list
            .build(&p.pos, &p.diameter, &boundary, |d| factor * d)
            .is_err()
        {
            return;
        }
        self.per_particle.clear();
        self.per_particle.resize(p.len(), 0);
        for (i, j) in list.pairs() {
            let d = 0.5 * (p.diameter[i] + p.diameter[j]);
            if boundary.min_image(p.pos[i] - p.pos[j]).norm() < factor * d {
                self.per_particle[i] += 1;
                self.per_particle[j] += 1;
            }
        }
        let h = ly / self.slabs as f64;
        for i in 0..p.len() {
            let k = ((p.pos[i].y / h) as usize).min(self.slabs - 1);
            self.count[k] += 1.0;
            self.velocity_x[k] += p.vel[i].x + s.shear_rate * p.pos[i].y;
            self.neighbours[k] += f64::from(self.per_particle[i]);
        }
        self.observations += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rheodisk_boundary::Vec2;
    use rheodisk_integrate::{PairSums, Particles};

    #[test]
    fn affine_flow_gives_the_imposed_rate_and_pair_counts() {
        // Four disks in a row along x at y = 1 (slab 0 of 2), touching
        // neighbours 1.0 apart; one disk alone at y = 7 (slab 1). Zero peculiar
        // velocity: the lab velocity is the affine profile gammadot y.
        let pos = vec![
            Vec2::new(1.0, 1.0),
            Vec2::new(2.0, 1.0),
            Vec2::new(3.0, 1.0),
            Vec2::new(4.0, 1.0),
            Vec2::new(4.0, 7.0),
        ];
        let p = Particles::at_rest(pos, vec![1.0; 5]);
        let sums = PairSums::default();
        let snap = Snapshot {
            step: 1,
            time: 1.0,
            strain: 0.3,
            shear_rate: 0.01,
            box_lengths: (10.0, 10.0),
            flow_range: (0.0, 10.0),
            walls: None,
            particles: &p,
            sums: &sums,
            pairs: &(),
        };
        let mut prof = Profile::new(2, 1.0 + 1e-6);
        prof.observe(&snap);
        prof.observe(&snap);
        let s = prof.slabs(10.0);
        assert_eq!(prof.observations(), 2);
        assert_eq!(s[0].disks, 4.0);
        assert_eq!(s[1].disks, 1.0);
        assert!((s[0].velocity_x - 0.01).abs() < 1e-15);
        assert!((s[1].velocity_x - 0.07).abs() < 1e-15);
        assert!((s[0].shear_rate - 0.01 * 6.0 / 5.0).abs() < 1e-12);
        // chain of four: 3 bonds, 6 bond ends over 4 disks
        assert!((s[0].z - 1.5).abs() < 1e-15);
        assert_eq!(s[1].z, 0.0);
    }
}
