//! The pair loop: conservative and damping forces in one pass over the half list.

use crate::{PairDamping, Particles};
use rheodisk_boundary::{Boundary, Vec2};
use rheodisk_neighbour::NeighbourList;
use rheodisk_potential::PairPotential;
use serde::{Deserialize, Serialize};

/// Sums over pairs gathered by a force evaluation that was asked to observe.
///
/// Virials are `W_ab = sum_pairs r_ij,a F_ij,b` with `r_ij = r_i - r_j'` and
/// `F_ij` the force on `i` (each pair once); the pressure tensor's pair part is
/// `W / A`, and the shear stress is `sigma = -P_xy`. Stored as `[xx, yy, xy]`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PairSums {
    /// Total pair potential energy `sum_pairs V`.
    pub energy: f64,
    /// Virial of the conservative pair forces, `[xx, yy, xy]`.
    pub virial_conservative: [f64; 3],
    /// Virial of the dissipative pair forces, `[xx, yy, xy]`.
    pub virial_dissipative: [f64; 3],
    /// Power dissipated by the pair damping, `sum_pairs b (v_ij . r_hat)^2`.
    pub dissipation: f64,
    /// Pairs within the interaction range, `r < range(d_ij)`.
    pub interacting: u64,
    /// Overlapping pairs, `r < d_ij`.
    pub overlapping: u64,
}

impl PairSums {
    /// Adds `other`'s sums to these.
    pub(crate) fn accumulate(&mut self, other: &PairSums) {
        self.energy += other.energy;
        for k in 0..3 {
            self.virial_conservative[k] += other.virial_conservative[k];
            self.virial_dissipative[k] += other.virial_dissipative[k];
        }
        self.dissipation += other.dissipation;
        self.interacting += other.interacting;
        self.overlapping += other.overlapping;
    }

    #[inline(always)]
    pub(crate) fn add_virial(w: &mut [f64; 3], r: Vec2, f: Vec2) {
        w[0] += r.x * f.x;
        w[1] += r.y * f.y;
        w[2] += r.x * f.y;
    }
}

/// Forces from the potential and the damping at the current positions and
/// peculiar velocities, written into `force` (overwritten), and the pair sums.
///
/// The slow-path entry point for tests, minimisers and observers: the plain
/// loop, which skips pairs beyond their range. The integrator runs the
/// blocked, masked kernel of the same arithmetic (`kernel::pair_pass`).
pub fn pair_forces<P, D, B>(
    particles: &Particles,
    nlist: &NeighbourList,
    potential: &P,
    damping: &D,
    boundary: &B,
    force: &mut [Vec2],
) -> PairSums
where
    P: PairPotential,
    D: PairDamping,
    B: Boundary,
{
    let pos = &particles.pos;
    let vel = &particles.vel;
    let diam = &particles.diameter;
    let mut sums = PairSums::default();
    force.iter_mut().for_each(|f| *f = Vec2::zeros());
    for i in 0..pos.len() {
        let (pi, ci, di) = (pos[i], vel[i], diam[i]);
        let mut fi = Vec2::zeros();
        for &j in nlist.neighbours_of(i) {
            let j = j as usize;
            let dr = boundary.min_image(pi - pos[j]);
            let r2 = dr.norm_squared();
            let d_ij = 0.5 * (di + diam[j]);
            let range = potential.range(d_ij);
            if r2 >= range * range {
                continue;
            }
            let r = r2.sqrt();
            let n = dr / r;
            let e = potential.eval(r, d_ij);
            let fc = n * e.force;
            let b = damping.coefficient(r, d_ij, range);
            let w = (ci - vel[j] + boundary.relative_streaming_velocity(dr)).dot(&n);
            let fd = n * (-b * w);
            let f = fc + fd;
            fi += f;
            force[j] -= f;
            sums.energy += e.energy;
            PairSums::add_virial(&mut sums.virial_conservative, dr, fc);
            PairSums::add_virial(&mut sums.virial_dissipative, dr, fd);
            sums.dissipation += b * w * w;
            sums.interacting += 1;
            sums.overlapping += u64::from(r < d_ij);
        }
        force[i] += fi;
    }
    sums
}

/// One interacting pair (`r < range(d_ij)`) at an observed step: what an
/// observer that resolves the stress in space needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairForce {
    /// First disk.
    pub i: usize,
    /// Second disk.
    pub j: usize,
    /// Minimum-image separation `r_i - r_j'`.
    pub dr: Vec2,
    /// Contact distance `d_ij`.
    pub d_ij: f64,
    /// Conservative force on `i` (the opposite on `j`).
    pub conservative: Vec2,
    /// Damping force on `i` at the current velocities (the opposite on `j`).
    pub dissipative: Vec2,
}

/// The interacting pairs of a state, one call per observation.
///
/// The conservative forces are those of the step. The damping is evaluated
/// at the current (end-of-step) velocities: exactly what the pair sums of
/// `Scheme::ImplicitDamping` use; `VelocityVerlet`'s damping used the
/// half-step velocities and the pairwise split's is a sweep of impulses, so
/// for those the dissipative parts differ from the pair sums at `O(dt)`.
pub trait PairVisitor {
    /// Calls `f` on every interacting pair, each once.
    fn for_each_pair(&self, f: &mut dyn FnMut(&PairForce));

    /// Kinetic and configurational temperature of the state, when the
    /// visitor knows the potential's second derivative (the integrator
    /// does); `None` by default.
    fn temperatures(&self) -> Option<crate::Temperatures> {
        None
    }
}

/// No pairs (for snapshots made by hand).
impl PairVisitor for () {
    fn for_each_pair(&self, _f: &mut dyn FnMut(&PairForce)) {}
}

/// Visits the interacting pairs among `pairs` (candidates `(i, j)`, each
/// once) with the plain arithmetic of [`pair_forces`].
pub fn visit_pairs<P, D, B>(
    particles: &Particles,
    pairs: impl Iterator<Item = (usize, usize)>,
    potential: &P,
    damping: &D,
    boundary: &B,
    f: &mut dyn FnMut(&PairForce),
) where
    P: PairPotential,
    D: PairDamping,
    B: Boundary,
{
    let (pos, vel, diam) = (&particles.pos, &particles.vel, &particles.diameter);
    for (i, j) in pairs {
        let dr = boundary.min_image(pos[i] - pos[j]);
        let r2 = dr.norm_squared();
        let d_ij = 0.5 * (diam[i] + diam[j]);
        let range = potential.range(d_ij);
        if r2 >= range * range {
            continue;
        }
        let r = r2.sqrt();
        let n = dr / r;
        let e = potential.eval(r, d_ij);
        let b = damping.coefficient(r, d_ij, range);
        let w = (vel[i] - vel[j] + boundary.relative_streaming_velocity(dr)).dot(&n);
        f(&PairForce {
            i,
            j,
            dr,
            d_ij,
            conservative: n * e.force,
            dissipative: n * (-b * w),
        });
    }
}
