//! The potential-energy landscape of a packing: energy, forces and virial at
//! given positions, with a neighbour list kept valid as the minimisers move
//! the disks and the strain advances.

use crate::QuasistaticError;
use rheodisk_boundary::{Boundary, Vec2};
use rheodisk_integrate::forces::pair_forces;
use rheodisk_integrate::{NoDamping, Particles};
use rheodisk_neighbour::NeighbourList;
use rheodisk_potential::PairPotential;
use serde::{Deserialize, Serialize};

/// Skin of the landscape's neighbour list (units of `d_s`).
const SKIN: f64 = 0.3;

/// Energy, virial and contacts of one force evaluation.
///
/// Conventions are those of `rheodisk_integrate::PairSums` and
/// `rheodisk_observe::Sample`: virial `W_ab = sum_pairs r_ij,a F_ij,b`,
/// shear stress `sigma = -W_xy / A`, pressure `p = (W_xx + W_yy) / 2A`,
/// `z = 2 (pairs within range) / N`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ForceEval {
    /// Total potential energy `sum_pairs V`.
    pub energy: f64,
    /// Conservative virial `[xx, yy, xy]`.
    pub virial: [f64; 3],
    /// Pairs within the interaction range.
    pub interacting: u64,
    /// Largest force on a disk, `max_i |F_i|` (units `eps / d_s`).
    pub max_force: f64,
    /// The disk it acts on.
    pub max_force_particle: usize,
}

impl ForceEval {
    /// Shear stress `sigma = -W_xy / A` (units `eps / d_s^2`).
    pub fn sigma(&self, area: f64) -> f64 {
        -self.virial[2] / area
    }

    /// Pressure `p = (W_xx + W_yy) / 2A`.
    pub fn pressure(&self, area: f64) -> f64 {
        0.5 * (self.virial[0] + self.virial[1]) / area
    }

    /// Coordination number `z = 2 (pairs within range) / N`.
    pub fn z(&self, n: usize) -> f64 {
        2.0 * self.interacting as f64 / n as f64
    }
}

/// Forces of a potential on a packing, with a neighbour list rebuilt on need.
///
/// The disks are moved through [`Landscape::displace`] (which counts the
/// peculiar displacements the list needs) or by the caller followed by
/// [`Landscape::invalidate`]; a change of strain is seen through the
/// boundary. The list is the integrator's (`rheodisk_neighbour`), the force
/// loop its plain slow path (`rheodisk_integrate::forces::pair_forces`),
/// so the stresses are those of a run.
#[derive(Debug, Clone)]
pub struct Landscape<P: PairPotential> {
    potential: P,
    nlist: NeighbourList,
    disp: Vec<Vec2>,
    max_disp: f64,
    built: bool,
    evaluations: u64,
}

impl<P: PairPotential> Landscape<P> {
    /// A landscape of `potential` for disks up to `max_diameter`.
    pub fn new(potential: P, max_diameter: f64) -> Result<Self, QuasistaticError> {
        if !(max_diameter.is_finite() && max_diameter > 0.0) {
            return Err(QuasistaticError::OutOfRange {
                field: "max_diameter",
                value: max_diameter,
                allowed: "finite and > 0",
            });
        }
        Ok(Self {
            nlist: NeighbourList::new(potential.range(max_diameter), SKIN)?,
            potential,
            disp: Vec::new(),
            max_disp: 0.0,
            built: false,
            evaluations: 0,
        })
    }

    /// The potential.
    pub fn potential(&self) -> &P {
        &self.potential
    }

    /// Force evaluations so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Forgets the list: the next evaluation rebuilds it (call after moving
    /// disks other than through [`Landscape::displace`]).
    pub fn invalidate(&mut self) {
        self.built = false;
    }

    /// Moves every disk by `scale * dir[i]` and wraps it into the box.
    pub fn displace<B: Boundary>(
        &mut self,
        particles: &mut Particles,
        boundary: &B,
        dir: &[Vec2],
        scale: f64,
    ) {
        let mut max_d2: f64 = 0.0;
        if self.disp.len() != particles.len() {
            self.disp = vec![Vec2::zeros(); particles.len()];
            self.built = false;
        }
        for ((r, d), acc) in particles.pos.iter_mut().zip(dir).zip(&mut self.disp) {
            let step = d * scale;
            *r += step;
            boundary.wrap(r);
            *acc += step;
            max_d2 = max_d2.max(acc.norm_squared());
        }
        self.max_disp = max_d2.sqrt();
    }

    /// The neighbour list, valid for the current positions and strain.
    pub fn list<B: Boundary>(
        &mut self,
        particles: &Particles,
        boundary: &B,
    ) -> Result<&NeighbourList, QuasistaticError> {
        if !self.built
            || self.disp.len() != particles.len()
            || self.nlist.must_rebuild(self.max_disp, boundary.strain())
        {
            let pot = self.potential;
            self.nlist
                .build(&particles.pos, &particles.diameter, boundary, |d| {
                    pot.range(d)
                })?;
            self.disp = vec![Vec2::zeros(); particles.len()];
            self.max_disp = 0.0;
            self.built = true;
        }
        Ok(&self.nlist)
    }

    /// Forces at the current positions into `force` (overwritten), with the
    /// energy, virial and contacts.
    pub fn forces<B: Boundary>(
        &mut self,
        particles: &Particles,
        boundary: &B,
        force: &mut [Vec2],
    ) -> Result<ForceEval, QuasistaticError> {
        let pot = self.potential;
        let nlist = self.list(particles, boundary)?;
        let sums = pair_forces(particles, nlist, &pot, &NoDamping, boundary, force);
        self.evaluations += 1;
        let (mut max_f2, mut arg): (f64, usize) = (0.0, 0);
        for (i, f) in force.iter().enumerate() {
            let f2 = f.norm_squared();
            if !(f2 <= max_f2) {
                max_f2 = f2;
                arg = i;
            }
        }
        if !(sums.energy.is_finite() && max_f2.is_finite()) {
            return Err(QuasistaticError::NonFinite {
                quantity: "force",
                strain: boundary.strain(),
            });
        }
        Ok(ForceEval {
            energy: sums.energy,
            virial: sums.virial_conservative,
            interacting: sums.interacting,
            max_force: max_f2.sqrt(),
            max_force_particle: arg,
        })
    }
}
