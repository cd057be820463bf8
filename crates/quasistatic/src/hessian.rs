//! The Hessian of the total energy of a packing under Lees-Edwards, its
//! mixed strain derivatives, the rattlers, the linear moduli and the modes.
//!
//! For a pair at minimum-image separation `r_ij = r_i - r_j'` (distance `r`,
//! unit vector `n`), the block of the Hessian is
//!
//! ```text
//! K = d^2 V / dr_i dr_i = (V'' - V'/r) n n^T + (V'/r) I,
//! ```
//!
//! entering `H_ii` and `H_jj` with `+K` and `H_ij`, `H_ji` with `-K`; `V'` is
//! minus the pair force, `V''` is [`PairPotential::curvature`]. A homogeneous
//! deformation changes `r_ij` by `delta_ij` per unit strain (`dy_ij x_hat` in
//! simple shear `x += gamma y`, `r_ij` in the compression `r -> (1 + eps) r`),
//! so the mixed derivative is `Xi_i = d^2 U / dgamma dr_i = sum_j K delta_ij`
//! (minus that on `j`) and the affine (Born) term `d^2 U / dgamma^2 = sum
//! delta^T K delta`. Relaxing the disks at each strain gives the linear
//! moduli (Maloney & Lemaitre, PRE 74, 016118 (2006)):
//!
//! ```text
//! G = (1/A) [ sum delta^T K delta - Xi^T H^+ Xi ]          (delta = dy x_hat)
//! K_bulk = (1/4A) [ sum V'' r^2 - Xi_c^T H^+ Xi_c ] + p / 2  (delta = r)
//! ```
//!
//! `G = d sigma / d gamma` along the minimum and `K_bulk = -A dp/dA`, with
//! `sigma = -W_xy / A` and `p` as in `rheodisk_observe`.

use crate::{ForceEval, Landscape, QuasistaticError};
use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use rheodisk_boundary::{Boundary, Vec2};
use rheodisk_integrate::Particles;
use rheodisk_potential::PairPotential;
use serde::{Deserialize, Serialize};

/// Fewest contacts of a disk of the rigid network in 2D (`d + 1`).
pub const MIN_CONTACTS: usize = 3;

/// Largest number of degrees of freedom [`Modes::dense`] accepts
/// (2 x 2000 disks: 32 MB for the matrix, about a minute on one core).
pub const DENSE_LIMIT: usize = 4000;

/// One interacting pair and its Hessian block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairBlock {
    /// First disk.
    pub i: usize,
    /// Second disk.
    pub j: usize,
    /// Minimum-image separation `r_i - r_j'`.
    pub dr: Vec2,
    /// The block `K` as `[xx, yy, xy]`.
    pub k: [f64; 3],
}

impl PairBlock {
    #[inline]
    fn apply(&self, v: Vec2) -> Vec2 {
        Vec2::new(
            self.k[0] * v.x + self.k[2] * v.y,
            self.k[2] * v.x + self.k[1] * v.y,
        )
    }
}

/// The Hessian of a packing: its pair blocks, the state it was taken at and
/// the mixed strain derivatives.
#[derive(Debug, Clone)]
pub struct Hessian {
    n: usize,
    area: f64,
    pairs: Vec<PairBlock>,
    eval: ForceEval,
}

impl Hessian {
    /// The Hessian of a minimised packing. A packing whose largest force
    /// `|F_i|` is not below `force_tolerance` is refused with
    /// [`QuasistaticError::NotMinimised`] (the Hessian of a packing off its
    /// minimum has no meaning as a stiffness).
    pub fn at_minimum<P: PairPotential, B: Boundary>(
        particles: &Particles,
        boundary: &B,
        potential: &P,
        force_tolerance: f64,
    ) -> Result<Self, QuasistaticError> {
        if !(force_tolerance.is_finite() && force_tolerance > 0.0) {
            return Err(QuasistaticError::OutOfRange {
                field: "force_tolerance",
                value: force_tolerance,
                allowed: "finite and > 0",
            });
        }
        let h = Self::anywhere(particles, boundary, potential)?;
        if !(h.eval.max_force < force_tolerance) {
            return Err(QuasistaticError::NotMinimised {
                max_force: h.eval.max_force,
                particle: h.eval.max_force_particle,
                tolerance: force_tolerance,
            });
        }
        Ok(h)
    }

    /// The Hessian at any configuration (the second derivatives of the
    /// energy, whether or not the forces vanish).
    pub fn anywhere<P: PairPotential, B: Boundary>(
        particles: &Particles,
        boundary: &B,
        potential: &P,
    ) -> Result<Self, QuasistaticError> {
        let mut landscape = Landscape::new(*potential, particles.max_diameter())?;
        let mut force = vec![Vec2::zeros(); particles.len()];
        let eval = landscape.forces(particles, boundary, &mut force)?;
        let nlist = landscape.list(particles, boundary)?;
        let (pos, diam) = (&particles.pos, &particles.diameter);
        let mut pairs = Vec::with_capacity(nlist.len());
        for (i, j) in nlist.pairs() {
            let dr = boundary.min_image(pos[i] - pos[j]);
            let d_ij = 0.5 * (diam[i] + diam[j]);
            let range = potential.range(d_ij);
            let r2 = dr.norm_squared();
            if r2 >= range * range {
                continue;
            }
            let r = r2.sqrt();
            let n = dr / r;
            let dv = -potential.eval(r, d_ij).force;
            let d2v = potential.curvature(r, d_ij);
            let (a, b) = (d2v - dv / r, dv / r);
            pairs.push(PairBlock {
                i,
                j,
                dr,
                k: [a * n.x * n.x + b, a * n.y * n.y + b, a * n.x * n.y],
            });
        }
        Ok(Self {
            n: particles.len(),
            area: boundary.area(),
            pairs,
            eval,
        })
    }

    /// Number of disks.
    pub fn particles(&self) -> usize {
        self.n
    }

    /// The interacting pairs and their blocks.
    pub fn pairs(&self) -> &[PairBlock] {
        &self.pairs
    }

    /// Energy, virial and forces of the state.
    pub fn eval(&self) -> &ForceEval {
        &self.eval
    }

    /// Box area.
    pub fn area(&self) -> f64 {
        self.area
    }

    /// `out = H v` over all `2N` coordinates, ordered `(x_0, y_0, x_1, ...)`.
    pub fn apply(&self, v: &[f64], out: &mut [f64]) {
        assert_eq!(v.len(), 2 * self.n, "one value per coordinate");
        assert_eq!(out.len(), 2 * self.n, "one value per coordinate");
        out.iter_mut().for_each(|o| *o = 0.0);
        for p in &self.pairs {
            let dv = Vec2::new(v[2 * p.i] - v[2 * p.j], v[2 * p.i + 1] - v[2 * p.j + 1]);
            let f = p.apply(dv);
            out[2 * p.i] += f.x;
            out[2 * p.i + 1] += f.y;
            out[2 * p.j] -= f.x;
            out[2 * p.j + 1] -= f.y;
        }
    }

    /// The affine (Born) moduli `(G_affine, K_affine)` of all pairs, rattlers
    /// included: `d sigma / d gamma` and `-A dp/dA` when every disk follows
    /// the deformation (defined at any configuration).
    pub fn affine_moduli(&self) -> (f64, f64) {
        let net = Network {
            index: (0..self.n).collect(),
            mobile: self.n,
            rattlers: 0,
            z: 0.0,
        };
        let (_, affine) = self.strain_derivatives(&net);
        let m = self.assemble_moduli(&net, affine, [0.0; 2]);
        (m.shear_affine, m.bulk_affine)
    }

    /// The rigid network: rattlers (fewer than [`MIN_CONTACTS`] contacts,
    /// pairs within range, counted among the remaining disks) removed
    /// until none is left.
    pub fn network(&self) -> Network {
        let mut keep = vec![true; self.n];
        loop {
            let mut contacts = vec![0usize; self.n];
            for p in &self.pairs {
                if keep[p.i] && keep[p.j] {
                    contacts[p.i] += 1;
                    contacts[p.j] += 1;
                }
            }
            let mut changed = false;
            for i in 0..self.n {
                if keep[i] && contacts[i] < MIN_CONTACTS {
                    keep[i] = false;
                    changed = true;
                }
            }
            if !changed {
                let mut index = vec![usize::MAX; self.n];
                let mut m = 0;
                for i in 0..self.n {
                    if keep[i] {
                        index[i] = m;
                        m += 1;
                    }
                }
                let contacts = contacts.iter().zip(&keep).filter(|(_, k)| **k);
                let sum: usize = contacts.map(|(c, _)| c).sum();
                return Network {
                    index,
                    mobile: m,
                    rattlers: self.n - m,
                    z: if m > 0 { sum as f64 / m as f64 } else { 0.0 },
                };
            }
        }
    }

    fn network_pairs<'a>(
        &'a self,
        net: &'a Network,
    ) -> impl Iterator<Item = (usize, usize, &'a PairBlock)> + 'a {
        self.pairs.iter().filter_map(move |p| {
            let (a, b) = (net.index[p.i], net.index[p.j]);
            (a != usize::MAX && b != usize::MAX).then_some((a, b, p))
        })
    }

    /// The mixed derivatives `Xi` (shear and compression) on the network's
    /// coordinates, and the affine terms `sum delta^T K delta` of both.
    fn strain_derivatives(&self, net: &Network) -> ([Vec<f64>; 2], [f64; 2]) {
        let mut xi = [vec![0.0; 2 * net.mobile], vec![0.0; 2 * net.mobile]];
        let mut affine = [0.0; 2];
        for (a, b, p) in self.network_pairs(net) {
            for (k, delta) in [Vec2::new(p.dr.y, 0.0), p.dr].into_iter().enumerate() {
                let f = p.apply(delta);
                affine[k] += delta.dot(&f);
                xi[k][2 * a] += f.x;
                xi[k][2 * a + 1] += f.y;
                xi[k][2 * b] -= f.x;
                xi[k][2 * b + 1] -= f.y;
            }
        }
        (xi, affine)
    }

    /// Triplets of the Hessian on the network's coordinates, without the
    /// coordinates below `skip` (a pinned disk removes the translations).
    pub(crate) fn triplets(&self, net: &Network, skip: usize) -> Vec<Triplet<usize, usize, f64>> {
        let mut t = Vec::with_capacity(16 * self.pairs.len());
        for (a, b, p) in self.network_pairs(net) {
            let block = [[p.k[0], p.k[2]], [p.k[2], p.k[1]]];
            for (u, v, sign) in [(a, a, 1.0), (b, b, 1.0), (a, b, -1.0), (b, a, -1.0)] {
                for r in 0..2 {
                    for c in 0..2 {
                        let (row, col) = (2 * u + r, 2 * v + c);
                        if row >= skip && col >= skip {
                            t.push(Triplet::new(row - skip, col - skip, sign * block[r][c]));
                        }
                    }
                }
            }
        }
        t
    }

    /// The linear moduli from the sparse Cholesky factorisation of the
    /// network's Hessian with its first disk pinned (which removes the two
    /// translations; `Xi` is orthogonal to them, so `Xi^T H^+ Xi` is
    /// unchanged).
    pub fn moduli(&self) -> Result<Moduli, QuasistaticError> {
        let net = self.network();
        if net.mobile < 2 {
            return Err(QuasistaticError::NoNetwork { n: self.n });
        }
        let (xi, affine) = self.strain_derivatives(&net);
        let dof = 2 * net.mobile - 2;
        let h =
            SparseColMat::<usize, f64>::try_new_from_triplets(dof, dof, &self.triplets(&net, 2))
                .expect("indices within the matrix");
        let llt = h
            .sp_cholesky(Side::Lower)
            .map_err(|_| QuasistaticError::NotPositiveDefinite { mobile: net.mobile })?;
        let rhs = Mat::from_fn(dof, 2, |r, c| xi[c][r + 2]);
        let x = llt.solve(&rhs);
        let nonaffine: [f64; 2] =
            std::array::from_fn(|c| (0..dof).map(|r| rhs[(r, c)] * x[(r, c)]).sum());
        Ok(self.assemble_moduli(&net, affine, nonaffine))
    }

    fn assemble_moduli(&self, net: &Network, affine: [f64; 2], nonaffine: [f64; 2]) -> Moduli {
        let a = self.area;
        let p = self.eval.pressure(a);
        Moduli {
            shear: (affine[0] - nonaffine[0]) / a,
            shear_affine: affine[0] / a,
            bulk: (affine[1] - nonaffine[1]) / (4.0 * a) + 0.5 * p,
            bulk_affine: affine[1] / (4.0 * a) + 0.5 * p,
            pressure: p,
            sigma: self.eval.sigma(a),
            rattlers: net.rattlers,
            mobile: net.mobile,
            z_network: net.z,
        }
    }

    /// The dense Hessian of the network, with `shift` added along the two
    /// (normalised) uniform translations, which are its exact zero modes.
    fn dense(&self, net: &Network, shift: f64) -> Result<Mat<f64>, QuasistaticError> {
        let dof = 2 * net.mobile;
        if dof > DENSE_LIMIT {
            return Err(QuasistaticError::TooLargeForDense {
                dof,
                limit: DENSE_LIMIT,
            });
        }
        let c = shift / net.mobile as f64;
        let mut m = Mat::from_fn(dof, dof, |r, s| if r % 2 == s % 2 { c } else { 0.0 });
        for t in self.triplets(net, 0) {
            m[(t.row, t.col)] += t.val;
        }
        Ok(m)
    }
}

/// The rigid network of a packing: which disks are rattlers.
#[derive(Debug, Clone, PartialEq)]
pub struct Network {
    /// Index of each disk among the network's disks (`usize::MAX`: a rattler).
    pub index: Vec<usize>,
    /// Disks of the network.
    pub mobile: usize,
    /// Rattlers removed.
    pub rattlers: usize,
    /// Mean contacts of a network disk.
    pub z: f64,
}

/// Linear elastic moduli of a minimised packing (units `eps / d_s^2`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Moduli {
    /// Shear modulus `G = d sigma / d gamma` with the non-affine relaxation.
    pub shear: f64,
    /// Affine (Born) shear modulus, `d sigma / d gamma` without relaxation.
    pub shear_affine: f64,
    /// Bulk modulus `-A dp/dA` with relaxation.
    pub bulk: f64,
    /// Affine bulk modulus.
    pub bulk_affine: f64,
    /// Pressure of the state.
    pub pressure: f64,
    /// Shear stress of the state.
    pub sigma: f64,
    /// Rattlers removed.
    pub rattlers: usize,
    /// Disks of the rigid network.
    pub mobile: usize,
    /// Mean contacts of a network disk (`z` without rattlers).
    pub z_network: f64,
}

/// The vibrational modes of the rigid network (unit masses: the
/// eigenvalues are `omega^2`), translations removed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Modes {
    /// Eigenvalues `omega^2` in ascending order, the two translations left out.
    pub eigenvalues: Vec<f64>,
    /// Participation ratio `(sum |e_i|^2)^2 / (N sum |e_i|^4)` of each mode
    /// (1: every disk moves equally; ~1/N: one disk), same order.
    pub participation: Vec<f64>,
    /// The moduli from the spectral sum `Xi^T H^+ Xi = sum (Xi . e)^2 / lambda`
    /// over the modes with `lambda > 1e-10 lambda_max` (a pseudo-inverse,
    /// defined also when the Cholesky path finds floppy modes).
    pub moduli: Moduli,
}

impl Modes {
    /// The dense eigen-decomposition of the network's Hessian (at most
    /// [`DENSE_LIMIT`] degrees of freedom).
    pub fn dense(hessian: &Hessian) -> Result<Self, QuasistaticError> {
        let net = hessian.network();
        if net.mobile < 2 {
            return Err(QuasistaticError::NoNetwork { n: hessian.n });
        }
        // Gershgorin bound on the largest eigenvalue: the translations are
        // shifted above it and dropped as the two largest.
        let mut row = vec![0.0; 2 * net.mobile];
        for t in hessian.triplets(&net, 0) {
            row[t.row] += t.val.abs();
        }
        let shift = 2.0 * row.iter().cloned().fold(0.0, f64::max) + 1.0;
        let m = hessian.dense(&net, shift)?;
        let eig = m
            .self_adjoint_eigen(Side::Lower)
            .map_err(|_| QuasistaticError::Eigen)?;
        let (u, s) = (eig.U(), eig.S().column_vector());
        let dof = 2 * net.mobile;
        let keep = dof - 2;
        let eigenvalues: Vec<f64> = (0..keep).map(|k| s[k]).collect();
        let participation = (0..keep)
            .map(|k| {
                let mut s4 = 0.0;
                for i in 0..net.mobile {
                    let a2 = u[(2 * i, k)].powi(2) + u[(2 * i + 1, k)].powi(2);
                    s4 += a2 * a2;
                }
                1.0 / (net.mobile as f64 * s4)
            })
            .collect();
        let (xi, affine) = hessian.strain_derivatives(&net);
        let lmax = eigenvalues.last().cloned().unwrap_or(0.0);
        let mut nonaffine = [0.0; 2];
        for k in 0..keep {
            if eigenvalues[k] > 1e-10 * lmax {
                for c in 0..2 {
                    let proj: f64 = (0..dof).map(|r| xi[c][r] * u[(r, k)]).sum();
                    nonaffine[c] += proj * proj / eigenvalues[k];
                }
            }
        }
        Ok(Self {
            eigenvalues,
            participation,
            moduli: hessian.assemble_moduli(&net, affine, nonaffine),
        })
    }

    /// Lowest eigenvalue (translations excluded).
    pub fn lowest(&self) -> f64 {
        self.eigenvalues.first().cloned().unwrap_or(f64::NAN)
    }

    /// Density of states `D(omega)` in `bins` equal bins of `omega =
    /// sqrt(lambda)` from 0 to the largest: `(omega_centre, D)` with `sum D
    /// d_omega = 1` over the positive modes (negative eigenvalues, if any,
    /// are left out).
    pub fn density_of_states(&self, bins: usize) -> Vec<(f64, f64)> {
        let omega: Vec<f64> = self
            .eigenvalues
            .iter()
            .filter(|&&l| l > 0.0)
            .map(|l| l.sqrt())
            .collect();
        let top = omega.iter().cloned().fold(0.0, f64::max);
        if bins == 0 || omega.is_empty() || top == 0.0 {
            return Vec::new();
        }
        let w = top / bins as f64;
        let mut count = vec![0usize; bins];
        for o in &omega {
            count[((o / w) as usize).min(bins - 1)] += 1;
        }
        let norm = omega.len() as f64 * w;
        count
            .iter()
            .enumerate()
            .map(|(b, &c)| ((b as f64 + 0.5) * w, c as f64 / norm))
            .collect()
    }
}
