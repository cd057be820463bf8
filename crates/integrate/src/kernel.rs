//! The fast path of a step: the fused kick-drift-wrap pass, the pair pass in
//! blocks the compiler vectorises, and the implicit damping solve.
//!
//! Every loop here is branch-free in the data: a pair beyond its range or
//! outside the overlap multiplies by zero instead of being skipped, so that
//! the block loop vectorises and pairs in the skin add exact zeros (the
//! determinism argument of the neighbour list). Sums run in a fixed order.

use crate::PairDamping;
use crate::forces::PairSums;
use crate::team::Window;
use rheodisk_boundary::{Boundary, Vec2};
use rheodisk_potential::PairPotential;

/// Pairs per block of the pair pass: the block's arrays (about 20 kB) stay
/// in the L1 cache.
pub(crate) const BLOCK: usize = 128;

/// A damped pair as the implicit solve needs it. With `g = sqrt(h b) n`
/// (`n` the unit vector from `j'` to `i`, `h = dt/2`), the damping matrix
/// times `h` is `sum g g^T (e_i - e_j)(e_i - e_j)^T`.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Record {
    pub i: u32,
    pub j: u32,
    pub g: Vec2,
}

/// A damped pair as the pairwise sweep needs it (see [`damping_sweep`]):
/// `g = sqrt(mu a) n` and `s = g . (gammadot dy_ij x_hat)`, the streaming
/// part of the relative velocity. A type of its own, because the solve's
/// records lost 8 % of the implicit step when they carried `s` too.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Relaxation {
    pub i: u32,
    pub j: u32,
    pub g: Vec2,
    pub s: f64,
}

/// What the energy ledger needs of a damped pair of the implicit scheme,
/// beside its [`Record`] (in a list of its own, so that the solve's records
/// stay small): `ax = dx g_y` and `s = g . (gammadot dy x_hat)`, the
/// streaming part of `g . v_ij`. The pair's force on `i` at velocities `c`
/// is `-q g / h` with `q = g . (c_i - c_j) + s`: its `xy` virial is
/// `-ax q / h` and its dissipated power `q^2 / h`.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct LedgerPair {
    pub ax: f64,
    pub s: f64,
}

/// The structure-of-arrays scratch of one block of pairs.
#[derive(Clone)]
pub(crate) struct Block {
    // inputs
    dx: [f64; BLOCK],
    dy: [f64; BLOCK],
    dvx: [f64; BLOCK],
    dvy: [f64; BLOCK],
    /// `1/m_i + 1/m_j` (pairwise split only, which needs no velocities).
    wsum: [f64; BLOCK],
    dsum: [f64; BLOCK],
    // intermediates: the distance and 1 / (r d_ij)
    r: [f64; BLOCK],
    inv_rd: [f64; BLOCK],
    // outputs
    fx: [f64; BLOCK],
    fy: [f64; BLOCK],
    gx: [f64; BLOCK],
    gy: [f64; BLOCK],
    gs: [f64; BLOCK],
    b: [f64; BLOCK],
    /// With the ledger: `dx g_y` of a damped pair (see [`LedgerPair`]).
    ax: [f64; BLOCK],
    // outputs when observing
    energy: [f64; BLOCK],
    fcx: [f64; BLOCK],
    fcy: [f64; BLOCK],
    dissipation: [f64; BLOCK],
    inside: [f64; BLOCK],
    overlap: [f64; BLOCK],
    /// Damped pairs of the block, compacted (for the solve, or the sweep).
    staged: [Record; BLOCK],
    staged_relaxations: [Relaxation; BLOCK],
    staged_ledger: [LedgerPair; BLOCK],
}

impl Block {
    pub fn new() -> Box<Self> {
        Box::new(Self {
            dx: [0.0; BLOCK],
            dy: [0.0; BLOCK],
            dvx: [0.0; BLOCK],
            dvy: [0.0; BLOCK],
            wsum: [0.0; BLOCK],
            dsum: [0.0; BLOCK],
            r: [0.0; BLOCK],
            inv_rd: [0.0; BLOCK],
            fx: [0.0; BLOCK],
            fy: [0.0; BLOCK],
            gx: [0.0; BLOCK],
            gy: [0.0; BLOCK],
            gs: [0.0; BLOCK],
            b: [0.0; BLOCK],
            staged: [Record::default(); BLOCK],
            staged_relaxations: [Relaxation::default(); BLOCK],
            staged_ledger: [LedgerPair::default(); BLOCK],
            ax: [0.0; BLOCK],
            energy: [0.0; BLOCK],
            fcx: [0.0; BLOCK],
            fcy: [0.0; BLOCK],
            dissipation: [0.0; BLOCK],
            inside: [0.0; BLOCK],
            overlap: [0.0; BLOCK],
        })
    }
}

/// Reusable buffers of the pair pass and of the solve.
#[derive(Debug, Clone, Default)]
pub(crate) struct Scratch {
    /// Force accumulator of the pair pass; the solve turns it into its
    /// residual `r`.
    pub acc: Vec<Vec2>,
    /// Solve: velocity correction, search direction and `h B p`. Empty
    /// unless the scheme solves: the other schemes save their 48 bytes a
    /// disk.
    pub delta: Vec<Vec2>,
    pub p: Vec<Vec2>,
    pub q: Vec<Vec2>,
    /// `1 / m_i`; 0 for the frozen disks of a wall, which the forces do
    /// not move.
    pub inv_mass: Vec<f64>,
    /// Between walls: `m_i` of the mobile disks and 0 for the wall disks,
    /// the weights of the solve's norms and the predictor's norm (so that
    /// the solve acts on the mobile disks alone). Empty without walls,
    /// where the weights are the masses themselves.
    pub weight: Vec<f64>,
    /// `sum m_i`.
    pub total_mass: f64,
}

impl Scratch {
    /// Sizes the buffers for the disks of `mass` (with the wall tags `wall`
    /// of [`crate::Particles::wall`], empty without walls); the solve's only
    /// when `solve`.
    pub fn resize(&mut self, mass: &[f64], wall: &[u8], solve: bool) {
        let n = mass.len();
        self.acc.resize(n, Vec2::zeros());
        for v in [&mut self.delta, &mut self.p, &mut self.q] {
            v.resize(if solve { n } else { 0 }, Vec2::zeros());
        }
        self.inv_mass.clear();
        self.inv_mass.extend(mass.iter().map(|m| 1.0 / m));
        self.weight.clear();
        if !wall.is_empty() {
            self.weight.extend_from_slice(mass);
            for ((w, im), &tag) in self.weight.iter_mut().zip(&mut self.inv_mass).zip(wall) {
                if tag != crate::MOBILE {
                    *w = 0.0;
                    *im = 0.0;
                }
            }
        }
        let mut total = Lanes::default();
        for_lanes(n, |i, l| total.0[l] += mass[i]);
        self.total_mass = total.total();
    }
}

/// Four partial sums combined in a fixed order: a reduction that keeps its
/// bits whatever the vector width, and breaks the latency chain.
#[derive(Clone, Copy, Default)]
pub(crate) struct Lanes(pub [f64; 4]);

impl Lanes {
    #[inline(always)]
    pub fn total(self) -> f64 {
        (self.0[0] + self.0[1]) + (self.0[2] + self.0[3])
    }
}

/// Calls `f(i, i % 4)` for `i` in `0..n`, four at a time: four per-lane
/// partial sums break the latency chain of one running sum.
#[inline(always)]
pub(crate) fn for_lanes(n: usize, mut f: impl FnMut(usize, usize)) {
    let full = n & !3;
    let mut i = 0;
    while i < full {
        for l in 0..4 {
            f(i + l, l);
        }
        i += 4;
    }
    while i < n {
        f(i, i & 3);
        i += 1;
    }
}

impl Default for Box<Block> {
    fn default() -> Self {
        Block::new()
    }
}

impl std::fmt::Debug for Block {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Block")
    }
}

/// What the kick-drift pass reports.
pub(crate) struct Drift {
    /// Largest squared peculiar displacement of a disk in this step.
    pub max_step2: f64,
    /// `sum m |c|^2` of the velocities left in `vel`, the implicit solve's
    /// scale (0 without `predict`).
    pub norm: f64,
}

/// The arguments of [`kick_drift`], for `pulp` dispatch (see [`PairPass`]).
pub(crate) struct KickDrift<'a, B> {
    pub pos: &'a mut [Vec2],
    pub vel: &'a mut [Vec2],
    pub force: &'a [Vec2],
    pub correction: &'a [Vec2],
    pub inv_mass: &'a [f64],
    pub mass: &'a [f64],
    pub acc: &'a mut [Vec2],
    pub after: &'a B,
    pub rate: f64,
    pub dt: f64,
    pub predict: bool,
    /// The last step's second half-kick is still to be given (velocity
    /// Verlet inside a batch).
    pub pending: bool,
}

impl<B: Boundary> pulp::WithSimd for KickDrift<'_, B> {
    type Output = Drift;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Drift {
        // A loop of its own for the pending half-kick: as a flag in the
        // loop it cost the other schemes 3 %.
        if self.pending {
            self.pass::<true>()
        } else {
            self.pass::<false>()
        }
    }
}

impl<B: Boundary> KickDrift<'_, B> {
    /// [`kick_drift`] with these arguments.
    #[inline(always)]
    fn pass<const PENDING: bool>(self) -> Drift {
        kick_drift::<B, PENDING>(
            self.pos,
            self.vel,
            self.force,
            self.correction,
            self.inv_mass,
            self.mass,
            self.acc,
            self.after,
            self.rate,
            self.dt,
            self.predict,
        )
    }
}

/// First half-kick, drift and wrap in one pass. Leaves in `vel` the
/// half-kicked, drifted peculiar velocity `c*`; when `predict`, adds the
/// predictor of the implicit solve: `h F / m` (a full kick with the old
/// force) plus the last solve's `correction`. With `PENDING`, first gives
/// the last step's second half-kick `h F / m`, which that step left out
/// (the same arithmetic as [`kick`], so the same bits). Zeroes `acc`.
/// `after` is the box already advanced by `dt`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn kick_drift<B: Boundary, const PENDING: bool>(
    pos: &mut [Vec2],
    vel: &mut [Vec2],
    force: &[Vec2],
    correction: &[Vec2],
    inv_mass: &[f64],
    mass: &[f64],
    acc: &mut [Vec2],
    after: &B,
    rate: f64,
    dt: f64,
    predict: bool,
) -> Drift {
    let h = 0.5 * dt;
    let n = pos.len();
    let after = *after;
    let (lx, ly) = (after.lx(), after.ly());
    let correction = if predict {
        &correction[..n]
    } else {
        correction
    };
    let (vel, force, inv_mass, mass, acc) = (
        &mut vel[..n],
        &force[..n],
        &inv_mass[..n],
        &mass[..n],
        &mut acc[..n],
    );
    let (mut max_step2, mut norm) = (Lanes::default(), Lanes::default());
    // No data-dependent branch in the loop: maxima by selection, a NaN or
    // infinite step and a disk outside the box as flags.
    let (mut not_finite, mut outside) = (false, false);
    for_lanes(
        n,
        #[inline(always)]
        |i, l| {
            let hm = h * inv_mass[i];
            let f = force[i];
            let v = if PENDING { vel[i] + f * hm } else { vel[i] };
            let c = v + f * hm;
            let step = c * dt;
            let mut r = pos[i];
            r.x += step.x + rate * r.y * dt;
            r.y += step.y;
            let cs = Vec2::new(c.x - rate * step.y, c.y);
            let g = if predict {
                cs + f * hm + correction[i]
            } else {
                cs
            };
            vel[i] = g;
            let s2 = step.norm_squared();
            let m = max_step2.0[l];
            max_step2.0[l] = if s2 > m { s2 } else { m };
            not_finite |= !(s2 <= f64::MAX);
            outside |= !(r.x >= 0.0 && r.x < lx && r.y >= 0.0 && r.y < ly);
            pos[i] = r;
            acc[i] = Vec2::zeros();
            if predict {
                norm.0[l] += mass[i] * g.norm_squared();
            }
        },
    );
    // Few disks cross an edge in a step; the wrap leaves a position inside
    // the box as it is.
    if outside {
        for r in pos.iter_mut() {
            if !(r.x >= 0.0 && r.x < lx && r.y >= 0.0 && r.y < ly) {
                after.wrap(r);
            }
        }
    }
    let max = |a: Lanes| a.0.iter().fold(0.0_f64, |m, &x| m.max(x));
    Drift {
        // NaN or infinite steps count as too large.
        max_step2: if not_finite {
            f64::INFINITY
        } else {
            max(max_step2)
        },
        norm: norm.total(),
    }
}

/// The particle that moved farthest in the step that [`kick_drift`] just
/// made, recovered from its velocity and the force that kicked it (the slow
/// path of a blow-up report).
pub(crate) fn farthest_step(
    vel: &[Vec2],
    force: &[Vec2],
    correction: &[Vec2],
    inv_mass: &[f64],
    rate: f64,
    dt: f64,
    predict: bool,
) -> (usize, f64) {
    let h = 0.5 * dt;
    let mut worst = (0, 0.0);
    for i in 0..vel.len() {
        let hm = h * inv_mass[i];
        let g = vel[i];
        let cs = if predict {
            g - force[i] * hm - correction[i]
        } else {
            g
        };
        // cs = (c_x - rate c_y dt, c_y)
        let c = Vec2::new(cs.x + rate * cs.y * dt, cs.y);
        let s = (c * dt).norm();
        if !(s <= worst.1) {
            worst = (i, s);
        }
    }
    worst
}

/// The arguments of [`pair_pass`], as a value that `pulp` can dispatch:
/// `arch.dispatch(PairPass { .. })` compiles the pass for the best vector
/// instruction set the CPU offers (AVX2 or AVX-512 on x86-64, detected at run
/// time; the baseline SSE2 otherwise), with no `-C target-cpu` needed.
pub(crate) struct PairPass<
    'a,
    'w,
    P,
    D,
    B,
    const OBSERVE: bool,
    const COLLECT: bool,
    const SPLIT: bool,
    const LEDGER: bool,
> {
    pub pos: &'a [Vec2],
    pub vel: &'a [Vec2],
    pub inv_mass: &'a [f64],
    pub diam: &'a [f64],
    pub owners: &'a [u32],
    pub neighbours: &'a [u32],
    pub potential: &'a P,
    pub damping: &'a D,
    pub boundary: &'a B,
    pub h: f64,
    /// The force accumulator at the pairs' disks.
    pub force: &'a mut Window<'w, Vec2>,
    pub records: &'a mut Vec<Record>,
    pub relaxations: &'a mut Vec<Relaxation>,
    /// With `LEDGER` and `COLLECT` but not `SPLIT`: the records' ledger
    /// data, in the records' order.
    pub ledger: &'a mut Vec<LedgerPair>,
    pub block: &'a mut Block,
}

impl<P, D, B, const OBSERVE: bool, const COLLECT: bool, const SPLIT: bool, const LEDGER: bool>
    pulp::WithSimd for PairPass<'_, '_, P, D, B, OBSERVE, COLLECT, SPLIT, LEDGER>
where
    P: PairPotential,
    D: PairDamping,
    B: Boundary,
{
    type Output = (PairSums, usize);

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        pair_pass::<P, D, B, OBSERVE, COLLECT, SPLIT, LEDGER>(
            self.pos,
            self.vel,
            self.inv_mass,
            self.diam,
            self.owners,
            self.neighbours,
            self.potential,
            self.damping,
            self.boundary,
            self.h,
            self.force,
            self.records,
            self.relaxations,
            self.ledger,
            self.block,
        )
    }
}

/// The pair pass: adds to `force` the conservative force plus the damping
/// force at the velocities `vel`, for every listed pair (`owners[k]`,
/// `neighbours[k]`). With `COLLECT`, also writes the damped pairs to
/// `records`, or with `SPLIT` to `relaxations` (growing it when needed),
/// and returns their number. With
/// `OBSERVE`, returns the pair sums (the dissipative ones at `vel`). With
/// `SPLIT` (the pairwise split), the force is the conservative one alone,
/// `vel` is not read; the dissipative sums are then the sweep's to add.
/// With `LEDGER` and not `OBSERVE`, returns only the light sums of the
/// energy ledger and of stress control: the `xy` virials and (without
/// `COLLECT`) the dissipated power, with the full sums' bits.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn pair_pass<
    P,
    D,
    B,
    const OBSERVE: bool,
    const COLLECT: bool,
    const SPLIT: bool,
    const LEDGER: bool,
>(
    pos: &[Vec2],
    vel: &[Vec2],
    inv_mass: &[f64],
    diam: &[f64],
    owners: &[u32],
    neighbours: &[u32],
    potential: &P,
    damping: &D,
    boundary: &B,
    h: f64,
    force: &mut Window<'_, Vec2>,
    records: &mut Vec<Record>,
    relaxations: &mut Vec<Relaxation>,
    ledger: &mut Vec<LedgerPair>,
    blk: &mut Block,
) -> (PairSums, usize)
where
    P: PairPotential,
    D: PairDamping,
    B: Boundary,
{
    let (potential, damping, boundary) = (*potential, *damping, *boundary);
    let mut sums = PairSums::default();
    let mut count = 0usize;
    let total = neighbours.len().min(owners.len());
    let np = pos.len();
    let (vel, diam, inv_mass) = (&vel[..np], &diam[..np], &inv_mass[..np]);
    let mut k0 = 0;
    while k0 < total {
        let m = (total - k0).min(BLOCK);
        let own = &owners[k0..k0 + m];
        let nbr = &neighbours[k0..k0 + m];
        for k in 0..m {
            let (i, j) = (own[k] as usize, nbr[k] as usize);
            let d = pos[i] - pos[j];
            blk.dx[k] = d.x;
            blk.dy[k] = d.y;
            if SPLIT {
                blk.wsum[k] = inv_mass[i] + inv_mass[j];
            } else {
                let v = vel[i] - vel[j];
                blk.dvx[k] = v.x;
                blk.dvy[k] = v.y;
            }
            blk.dsum[k] = diam[i] + diam[j];
        }
        compute::<P, D, B, OBSERVE, COLLECT, SPLIT, LEDGER>(
            blk, m, &potential, &damping, &boundary, h,
        );
        let mut staged = 0usize;
        for k in 0..m {
            let (i, j) = (own[k] as usize, nbr[k] as usize);
            let f = Vec2::new(blk.fx[k], blk.fy[k]);
            *force.at(i) += f;
            *force.at(j) -= f;
            if COLLECT {
                // staged <= k < BLOCK: the mask only shows the compiler so.
                let (slot, g) = (staged & (BLOCK - 1), Vec2::new(blk.gx[k], blk.gy[k]));
                let (i, j) = (own[k], nbr[k]);
                if SPLIT {
                    let s = blk.gs[k];
                    blk.staged_relaxations[slot] = Relaxation { i, j, g, s };
                } else {
                    blk.staged[slot] = Record { i, j, g };
                    if LEDGER {
                        let (ax, s) = (blk.ax[k], blk.gs[k]);
                        blk.staged_ledger[slot] = LedgerPair { ax, s };
                    }
                }
                staged += usize::from(blk.b[k] > 0.0);
            }
            if OBSERVE {
                let dr = Vec2::new(blk.dx[k], blk.dy[k]);
                sums.energy += blk.energy[k];
                let fc = Vec2::new(blk.fcx[k], blk.fcy[k]);
                PairSums::add_virial(&mut sums.virial_conservative, dr, fc);
                if !COLLECT {
                    PairSums::add_virial(&mut sums.virial_dissipative, dr, f - fc);
                    sums.dissipation += blk.dissipation[k];
                }
                sums.interacting += blk.inside[k] as u64;
                sums.overlapping += blk.overlap[k] as u64;
            } else if LEDGER {
                // The xy parts of the virials above, in the same order and
                // so with the same bits.
                let (x, fcy) = (blk.dx[k], blk.fcy[k]);
                sums.virial_conservative[2] += x * fcy;
                if !COLLECT {
                    sums.virial_dissipative[2] += x * (f.y - fcy);
                    sums.dissipation += blk.dissipation[k];
                }
            }
        }
        if COLLECT {
            let staged = staged.min(BLOCK);
            if SPLIT {
                append(relaxations, count, &blk.staged_relaxations[..staged]);
            } else {
                append(records, count, &blk.staged[..staged]);
                if LEDGER {
                    append(ledger, count, &blk.staged_ledger[..staged]);
                }
            }
            count += staged;
        }
        k0 += m;
    }
    (sums, count)
}

/// Writes `staged` at `count` in `records`, growing it only past the
/// largest count so far, with headroom.
#[inline(always)]
fn append<R: Copy + Default>(records: &mut Vec<R>, count: usize, staged: &[R]) {
    if count + staged.len() > records.len() {
        let want = count + staged.len();
        records.resize(want + want / 8 + BLOCK, R::default());
    }
    records[count..count + staged.len()].copy_from_slice(staged);
}

/// The arithmetic of one block: every pair, in range or not, masked.
#[inline(always)]
fn compute<
    P,
    D,
    B,
    const OBSERVE: bool,
    const COLLECT: bool,
    const SPLIT: bool,
    const LEDGER: bool,
>(
    blk: &mut Block,
    m: usize,
    potential: &P,
    damping: &D,
    boundary: &B,
    h: f64,
) where
    P: PairPotential,
    D: PairDamping,
    B: Boundary,
{
    // Local copies: the block's stores cannot alias them, so the box's
    // lengths and inverses stay in registers and the loop vectorises.
    let (potential, damping, boundary) = (*potential, *damping, *boundary);
    let m = m.min(BLOCK);
    // Two loops: the first is the long chain of latencies (image, square
    // root, division), the second the rest; in one loop the chain alone
    // filled the out-of-order window.
    for k in 0..m {
        let dr = boundary.min_image(Vec2::new(blk.dx[k], blk.dy[k]));
        let r = (dr.x * dr.x + dr.y * dr.y).sqrt();
        let d_ij = 0.5 * blk.dsum[k];
        // One division gives both inverses (a division costs as much as
        // the rest of the pair's arithmetic).
        blk.inv_rd[k] = 1.0 / (r * d_ij);
        blk.dx[k] = dr.x;
        blk.dy[k] = dr.y;
        blk.r[k] = r;
    }
    for k in 0..m {
        let dr = Vec2::new(blk.dx[k], blk.dy[k]);
        // r2 and d_ij again, the same bits: three operations cost less than
        // two more arrays through the block.
        let r2 = dr.x * dr.x + dr.y * dr.y;
        let d_ij = 0.5 * blk.dsum[k];
        let range = potential.range(d_ij);
        let inside = r2 < range * range;
        let (r, inv_rd) = (blk.r[k], blk.inv_rd[k]);
        let n = dr * (d_ij * inv_rd);
        let e = potential.eval_with_inverse(r, d_ij, r * inv_rd);
        let b = if inside {
            damping.coefficient(r, d_ij, range)
        } else {
            0.0
        };
        let fc = if inside { e.force } else { 0.0 };
        let stream = boundary.relative_streaming_velocity(dr).dot(&n);
        // The split leaves the damping to its sweep: w = 0 drops it here.
        let w = if SPLIT {
            0.0
        } else {
            blk.dvx[k] * n.x + blk.dvy[k] * n.y + stream
        };
        let fm = fc - b * w;
        blk.fx[k] = fm * n.x;
        blk.fy[k] = fm * n.y;
        if COLLECT {
            let q = if SPLIT {
                // sqrt(mu a) = sqrt(b dt (a / x)), with x = b dt (1/m_i + 1/m_j).
                let bdt = 2.0 * h * b;
                (bdt * relaxed_fraction_over_x(bdt * blk.wsum[k])).sqrt()
            } else {
                (h * b).sqrt()
            };
            blk.gx[k] = q * n.x;
            blk.gy[k] = q * n.y;
            if SPLIT || LEDGER {
                blk.gs[k] = q * stream;
            }
            if LEDGER && !SPLIT {
                blk.ax[k] = dr.x * q * n.y;
            }
            blk.b[k] = b;
        }
        if OBSERVE {
            blk.energy[k] = if inside { e.energy } else { 0.0 };
            blk.fcx[k] = fc * n.x;
            blk.fcy[k] = fc * n.y;
            blk.dissipation[k] = b * w * w;
            blk.inside[k] = if inside { 1.0 } else { 0.0 };
            blk.overlap[k] = if r < d_ij { 1.0 } else { 0.0 };
        } else if LEDGER {
            blk.fcy[k] = fc * n.y;
            if !COLLECT {
                blk.dissipation[k] = b * w * w;
            }
        }
    }
}

/// The phases of the implicit damping solve, each over one stripe: conjugate
/// gradients for the damping of the second half-kick,
/// `(M + h B) c = M c* + h (F_c - f_s)`, preconditioned by `M`.
///
/// The predictor is `g = g0 + e`: `g0 = c* + h F_old / m` (a full kick with
/// the old force) plus `e`, the last solve's correction `c - g0` (in
/// `correction`), so that what the last solve had to fix carries over. On
/// entry `vel` holds `g` and `acc` the pair-pass force at it,
/// `F(g) = F_c + F_d(g)`; as `M g0 = M c* + h F_old`, the residual of `g`
/// is `r0 = h (F(g) - F_old) - M e`. At the end `vel` holds the solution
/// `c` (its total momentum restored exactly, see [`solve_finish`]), `force`
/// the force at it, `F_old + (r + M (c - g0)) / h = F_c + F_d(c)`, and
/// `correction` the new `c - g0`.
pub(crate) struct SolveStripe<'a> {
    pub mass: &'a [f64],
    pub inv_mass: &'a [f64],
    pub vel: &'a mut [Vec2],
    pub force: &'a mut [Vec2],
    pub correction: &'a mut [Vec2],
    /// The residual (the pair pass's force accumulator on entry).
    pub r: &'a mut [Vec2],
    pub delta: &'a mut [Vec2],
    pub p: &'a mut [Vec2],
    pub q: &'a mut [Vec2],
}

/// Start: `r0 = h (F(g) - F_old) - M e`, `p0 = r0 / m`. `delta` starts
/// at `e` itself: the first [`solve_update`] (and a [`solve_finish`] after
/// none) reads it from `correction`, so it is never copied. `q` is zero on
/// entry: every [`solve_update`] clears it after use. Returns
/// `[r.z, p.M p, sum r_x, sum r_y]`.
#[inline(always)]
pub(crate) fn solve_start(s: SolveStripe<'_>, h: f64) -> [f64; 4] {
    let n = s.r.len();
    let (r, force, prev, mass, inv_mass) = (
        &mut s.r[..n],
        &s.force[..n],
        &s.correction[..n],
        &s.mass[..n],
        &s.inv_mass[..n],
    );
    let p = &mut s.p[..n];
    debug_assert!(s.q.iter().all(|q| *q == Vec2::zeros()));
    let (mut rz, mut pmp) = (Lanes::default(), Lanes::default());
    let (mut mx, mut my) = (Lanes::default(), Lanes::default());
    for_lanes(
        n,
        #[inline(always)]
        |i, l| {
            let ri = (r[i] - force[i]) * h - prev[i] * mass[i];
            r[i] = ri;
            let zi = ri * inv_mass[i];
            p[i] = zi;
            rz.0[l] += ri.dot(&zi);
            pmp.0[l] += mass[i] * zi.norm_squared();
            mx.0[l] += ri.x;
            my.0[l] += ri.y;
        },
    );
    [rz.total(), pmp.total(), mx.total(), my.total()]
}

/// `q += h B p` over a stripe's damped pairs; returns their `p.h B p`.
#[inline(always)]
pub(crate) fn apply_damping(records: &[Record], p: &[Vec2], q: &mut Window<'_, Vec2>) -> f64 {
    let mut pbp = 0.0;
    for d in records {
        let (i, j) = (d.i as usize, d.j as usize);
        let t = d.g.dot(&(p[i] - p[j]));
        let f = d.g * t;
        *q.at(i) += f;
        *q.at(j) -= f;
        pbp += t * t;
    }
    pbp
}

/// `delta += alpha p` (from `delta = correction` when `FIRST`),
/// `r -= alpha (M p + q)`, `q = 0`; returns the new `[r.z, sum r_x, sum r_y]`.
#[inline(always)]
pub(crate) fn solve_update<const FIRST: bool>(s: SolveStripe<'_>, alpha: f64) -> [f64; 3] {
    let n = s.r.len();
    let (r, delta, prev, p, q, mass, inv_mass) = (
        &mut s.r[..n],
        &mut s.delta[..n],
        &s.correction[..n],
        &s.p[..n],
        &mut s.q[..n],
        &s.mass[..n],
        &s.inv_mass[..n],
    );
    let (mut rz, mut mx, mut my) = (Lanes::default(), Lanes::default(), Lanes::default());
    for_lanes(
        n,
        #[inline(always)]
        |i, l| {
            let d = if FIRST { prev[i] } else { delta[i] };
            delta[i] = d + p[i] * alpha;
            let ri = r[i] - (p[i] * mass[i] + q[i]) * alpha;
            r[i] = ri;
            q[i] = Vec2::zeros();
            rz.0[l] += ri.norm_squared() * inv_mass[i];
            mx.0[l] += ri.x;
            my.0[l] += ri.y;
        },
    );
    [rz.total(), mx.total(), my.total()]
}

/// `p = r / m + beta p`; returns the new `p.M p`.
#[inline(always)]
pub(crate) fn solve_direction(s: SolveStripe<'_>, beta: f64) -> f64 {
    let n = s.r.len();
    let (r, p, mass, inv_mass) = (&s.r[..n], &mut s.p[..n], &s.mass[..n], &s.inv_mass[..n]);
    let mut pmp = Lanes::default();
    for_lanes(
        n,
        #[inline(always)]
        |i, l| {
            let pi = r[i] * inv_mass[i] + p[i] * beta;
            p[i] = pi;
            pmp.0[l] += mass[i] * pi.norm_squared();
        },
    );
    pmp.total()
}

/// The end of the solve: velocities, correction and force from `delta` and
/// `r`. The damping matrix annihilates uniform velocities, so the exact
/// solution carries the momentum of the right-hand side; CG meets that
/// only to its tolerance, and the error would add up step after step. A
/// uniform `shift = sum(r) / sum(m)` restores it (and leaves the damping
/// force unchanged). `UPDATED` is false when the start had converged
/// already: `delta` is then still `correction`. Returns `sum |c| + |F|`:
/// finite unless something is.
#[inline(always)]
pub(crate) fn solve_finish<const UPDATED: bool>(s: SolveStripe<'_>, shift: Vec2, h: f64) -> f64 {
    let n = s.r.len();
    let (vel, force, prev, r, delta, mass) = (
        &mut s.vel[..n],
        &mut s.force[..n],
        &mut s.correction[..n],
        &s.r[..n],
        &s.delta[..n],
        &s.mass[..n],
    );
    let inv_h = 1.0 / h;
    let mut finite = Lanes::default();
    for_lanes(
        n,
        #[inline(always)]
        |i, l| {
            let d = if UPDATED { delta[i] } else { prev[i] };
            let c = vel[i] + d - prev[i] + shift;
            prev[i] = d + shift;
            vel[i] = c;
            let f = force[i] + (r[i] + d * mass[i]) * inv_h;
            force[i] = f;
            finite.0[l] += c.x.abs() + c.y.abs() + f.x.abs() + f.y.abs();
        },
    );
    finite.total()
}

/// The explicit second half-kick `c += h F / m`; returns `sum |c| + |F|`.
#[inline(always)]
pub(crate) fn kick(vel: &mut [Vec2], force: &[Vec2], inv_mass: &[f64], h: f64) -> f64 {
    let n = vel.len();
    let (force, inv_mass) = (&force[..n], &inv_mass[..n]);
    let mut finite = Lanes::default();
    for_lanes(
        n,
        #[inline(always)]
        |i, l| {
            let c = vel[i] + force[i] * (h * inv_mass[i]);
            vel[i] = c;
            let f = force[i];
            finite.0[l] += c.x.abs() + c.y.abs() + f.x.abs() + f.y.abs();
        },
    );
    finite.total()
}

/// Adds to `sums` the dissipative virial and dissipated power of the
/// recorded pairs at the velocities `vel` (the implicit scheme's
/// end-of-step velocities).
#[inline(always)]
pub(crate) fn damping_sums<B: Boundary>(
    records: &[Record],
    pos: &[Vec2],
    vel: &[Vec2],
    boundary: &B,
    h: f64,
    sums: &mut PairSums,
) {
    let inv_h = 1.0 / h;
    let mut virial = sums.virial_dissipative;
    let mut dissipation = sums.dissipation;
    for d in records {
        let (i, j) = (d.i as usize, d.j as usize);
        let dr = boundary.min_image(pos[i] - pos[j]);
        // q = sqrt(h b) (v_ij . n), the streaming part included: the force
        // is -b (v_ij . n) n = -q g / h.
        let stream = boundary.relative_streaming_velocity(dr);
        let q = d.g.dot(&(vel[i] - vel[j] + stream));
        let f = d.g * (-q * inv_h);
        PairSums::add_virial(&mut virial, dr, f);
        dissipation += q * q * inv_h;
    }
    sums.virial_dissipative = virial;
    sums.dissipation = dissipation;
}

/// The energy ledger's part of [`damping_sums`]: the `xy` dissipative
/// virial and the dissipated power of the recorded pairs (with their
/// ledger data `ledger`) at the velocities `vel`, as `[xy, power]`. Four
/// partial sums each.
#[inline(always)]
pub(crate) fn ledger_damping_sums(
    records: &[Record],
    ledger: &[LedgerPair],
    vel: &[Vec2],
    h: f64,
) -> [f64; 2] {
    let n = records.len().min(ledger.len());
    let (records, ledger) = (&records[..n], &ledger[..n]);
    let (mut xy, mut power) = (Lanes::default(), Lanes::default());
    for_lanes(
        n,
        #[inline(always)]
        |k, l| {
            let (d, e) = (&records[k], &ledger[k]);
            let q = d.g.dot(&(vel[d.i as usize] - vel[d.j as usize])) + e.s;
            xy.0[l] += e.ax * q;
            power.0[l] += q * q;
        },
    );
    let inv_h = 1.0 / h;
    [-xy.total() * inv_h, power.total() * inv_h]
}

/// Chains of the damping sweep: the records are visited as this many
/// interleaved runs, so that consecutive updates rarely share a disk and the
/// processor overlaps them.
const SWEEP_CHAINS: usize = 4;

/// The pairwise damping of [`crate::Scheme::PairwiseSplit`] over one
/// stripe's damped pairs: each pair in turn relaxes its lab-frame normal
/// velocity `u` by the factor `1 - a` of its record (see [`relaxed_fraction_over_x`]),
/// an impulse `J = -mu a u n` on `i` and `-J` on `j` (`mu` the reduced mass),
/// which conserves momentum and dissipates `mu u^2 a (2 - a) / 2`. Visits the
/// records in a fixed order, or its exact reverse when `reverse` (steps
/// alternate, so that two steps compose symmetrically). With `OBSERVE`,
/// returns the dissipative virial `sum dr J^T / dt` (`[xx, yy, xy]`) and the
/// dissipated power, `sum` of the energies above over `dt`; zeros otherwise.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn damping_sweep<B: Boundary, const OBSERVE: bool>(
    records: &[Relaxation],
    reverse: bool,
    vel: &mut Window<'_, Vec2>,
    inv_mass: &[f64],
    pos: &[Vec2],
    boundary: &B,
    dt: f64,
) -> [f64; 4] {
    let (mut virial, mut power) = ([0.0; 3], 0.0);
    let inv_dt = 1.0 / dt;
    let n = records.len();
    let run = n.div_ceil(SWEEP_CHAINS);
    let visits = run * SWEEP_CHAINS;
    for v in 0..visits {
        let v = if reverse { visits - 1 - v } else { v };
        // Visit v takes the (v / SWEEP_CHAINS)-th record of run v % SWEEP_CHAINS.
        let k = (v % SWEEP_CHAINS) * run + v / SWEEP_CHAINS;
        if k < n {
            let d = &records[k];
            relax_pair::<B, OBSERVE>(
                d,
                vel,
                inv_mass,
                pos,
                boundary,
                inv_dt,
                &mut virial,
                &mut power,
            );
        }
    }
    [virial[0], virial[1], virial[2], power]
}

/// One pair of [`damping_sweep`]. The record's `g = sqrt(mu a) n` and
/// `s = g . (streaming velocity difference)`, so `t = g . v_ij = sqrt(mu a) u`
/// and the impulse is `-t g`. With `OBSERVE`, adds to `virial` and `power`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn relax_pair<B: Boundary, const OBSERVE: bool>(
    d: &Relaxation,
    vel: &mut Window<'_, Vec2>,
    inv_mass: &[f64],
    pos: &[Vec2],
    boundary: &B,
    inv_dt: f64,
    virial: &mut [f64; 3],
    power: &mut f64,
) {
    let (i, j) = (d.i as usize, d.j as usize);
    let (ci, cj) = (*vel.at(i), *vel.at(j));
    let t = d.g.dot(&(ci - cj)) + d.s;
    let (wi, wj) = (inv_mass[i], inv_mass[j]);
    let impulse = d.g * -t;
    *vel.at(i) = ci + impulse * wi;
    *vel.at(j) = cj - impulse * wj;
    if OBSERVE {
        let dr = boundary.min_image(pos[i] - pos[j]);
        PairSums::add_virial(virial, dr, impulse * inv_dt);
        // t^2 = mu a u^2 and a = (1/m_i + 1/m_j) |g|^2.
        let a = (wi + wj) * d.g.norm_squared();
        *power += 0.5 * t * t * (2.0 - a) * inv_dt;
    }
}

/// The fraction `a` by which a lone damped pair's normal velocity relaxes
/// in a step, for `x = b (1/m_i + 1/m_j) dt`: the trapezoidal rule's
/// `a = x / (1 + x/2)`, second order in `x` and A-stable (`|1 - a| < 1`).
/// Of the factors tried it is the one that keeps a steadily driven contact
/// at its exact terminal velocity: in a step of half-kick, half-kick and
/// relaxation, a pair under a constant force `F` drifts at `F / b`, as the
/// implicit scheme's does, while the exact exponential gives
/// `(F / b) (x/2) coth(x/2)` (5 % fast at `x = 0.8`, the default dt = 0.2
/// with `b = 2`, `m = 1`), part of the bias the exponential-like factors
/// showed in fast flows (docs/performance.md). Returned as `a / x`, finite
/// at `x = 0`.
#[inline(always)]
pub(crate) fn relaxed_fraction_over_x(x: f64) -> f64 {
    1.0 / (1.0 + 0.5 * x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::OverlapDamping;
    use rheodisk_boundary::LeesEdwards;
    use rheodisk_potential::HarmonicAttractive;

    /// The sweep's records for the listed pairs, from the pair pass itself.
    fn split_records(
        pos: &[Vec2],
        diam: &[f64],
        inv_mass: &[f64],
        pairs: &[(u32, u32)],
        boundary: &LeesEdwards,
        b: f64,
        dt: f64,
    ) -> Vec<Relaxation> {
        let (owners, neighbours): (Vec<u32>, Vec<u32>) = pairs.iter().copied().unzip();
        let mut force = vec![Vec2::zeros(); pos.len()];
        let mut window = Window::new(&mut force, 0, &mut [], 0);
        let mut relaxations = Vec::new();
        let vel = vec![Vec2::zeros(); pos.len()];
        let (_, count) = pair_pass::<_, _, _, false, true, true, false>(
            pos,
            &vel,
            inv_mass,
            diam,
            &owners,
            &neighbours,
            &HarmonicAttractive::new(1e-3).unwrap(),
            &OverlapDamping { b },
            boundary,
            0.5 * dt,
            &mut window,
            &mut Vec::new(),
            &mut relaxations,
            &mut Vec::new(),
            &mut Block::new(),
        );
        relaxations.truncate(count);
        relaxations
    }

    fn sweep(
        records: &[Relaxation],
        vel: &mut [Vec2],
        inv_mass: &[f64],
        pos: &[Vec2],
        boundary: &LeesEdwards,
        dt: f64,
        reverse: bool,
    ) -> [f64; 4] {
        let mut window = Window::new(vel, 0, &mut [], 0);
        damping_sweep::<_, true>(records, reverse, &mut window, inv_mass, pos, boundary, dt)
    }

    /// A lone overlapping pair of unequal masses under shear: the sweep
    /// relaxes the lab-frame normal velocity by nearly `exp(-x)` (second
    /// order: within `x^3 / 12`), stays stable however stiff, keeps the
    /// tangential velocity and the momentum, and reports as dissipated
    /// exactly the lab-frame kinetic energy it removed, and as virial
    /// `dr J^T / dt` of the impulse `J` it gave.
    #[test]
    fn a_lone_pair_relaxes_as_its_exponential() {
        let boundary = LeesEdwards::new(10.0, 10.0, 0.03).unwrap();
        let pos = [Vec2::new(5.3, 5.6), Vec2::new(4.5, 5.0)];
        let diam = [1.0, 1.4];
        let mass = [1.0, 1.96];
        let inv_mass = [1.0 / mass[0], 1.0 / mass[1]];
        let lab = |c: Vec2, p: Vec2| c + Vec2::new(boundary.shear_rate() * p.y, 0.0);
        let dr = boundary.min_image(pos[0] - pos[1]);
        let n = dr / dr.norm();
        let tangent = Vec2::new(-n.y, n.x);
        for (b, dt) in [
            (2.0, 0.05),
            (2.0, 0.1),
            (2.0, 0.2),
            (2.0, 0.3),
            (500.0, 0.2),
        ] {
            let records = split_records(&pos, &diam, &inv_mass, &[(0, 1)], &boundary, b, dt);
            assert_eq!(records.len(), 1);
            let c0 = [Vec2::new(0.3, -0.2), Vec2::new(-0.1, 0.25)];
            let mut c = c0;
            let sums = sweep(&records, &mut c, &inv_mass, &pos, &boundary, dt, false);
            let rel = |c: &[Vec2; 2]| lab(c[0], pos[0]) - lab(c[1], pos[1]);
            let (u0, u1) = (rel(&c0).dot(&n), rel(&c).dot(&n));
            let x = b * dt * (inv_mass[0] + inv_mass[1]);
            let ratio = u1 / u0;
            if x <= 1.0 {
                assert!(
                    (ratio - (-x).exp()).abs() <= x.powi(3) / 12.0,
                    "x = {x}: ratio {ratio} against exp(-x) = {}",
                    (-x).exp()
                );
            }
            assert!(ratio.abs() < 1.0, "x = {x}: ratio {ratio}");
            assert!((rel(&c) - rel(&c0)).dot(&tangent).abs() < 1e-15);
            let p = |c: &[Vec2; 2]| c[0] * mass[0] + c[1] * mass[1];
            assert!((p(&c) - p(&c0)).norm() < 1e-15);
            let ke = |c: &[Vec2; 2]| {
                (0..2)
                    .map(|k| 0.5 * mass[k] * lab(c[k], pos[k]).norm_squared())
                    .sum::<f64>()
            };
            let removed = ke(&c0) - ke(&c);
            assert!(removed > 0.0);
            assert!(
                (sums[3] * dt - removed).abs() <= 1e-14,
                "dissipated {} against {removed}",
                sums[3] * dt
            );
            let impulse = (c[0] - c0[0]) * mass[0];
            for (k, want) in [dr.x * impulse.x, dr.y * impulse.y, dr.x * impulse.y]
                .into_iter()
                .enumerate()
            {
                assert!((sums[k] * dt - want).abs() <= 1e-15, "virial {k}");
            }
        }
    }

    /// A pair pushed apart by a steady force `F` (on `i`, `-F` on `j`, along
    /// the line of centres) reaches, in the scheme's steps (half-kick, half-kick,
    /// sweep), the drift velocity of the exact dynamics, `F / b`, at any dt and
    /// however stiff. Relaxing each pair by the exact exponential would make it
    /// `(F / b) (x / 2) coth(x / 2)`, 5 % too fast at x = 0.8 (as it was
    /// with the Pade factor this scheme first had).
    #[test]
    fn a_steadily_driven_pair_drifts_at_its_exact_terminal_velocity() {
        let boundary = LeesEdwards::new(10.0, 10.0, 0.0).unwrap();
        let pos = [Vec2::new(5.3, 5.6), Vec2::new(4.5, 5.0)];
        let (diam, mass) = ([1.0, 1.4], [1.0, 1.96]);
        let inv_mass = [1.0 / mass[0], 1.0 / mass[1]];
        let dr = boundary.min_image(pos[0] - pos[1]);
        let n = dr / dr.norm();
        let force = n * 3e-3;
        // (b = 50: x = 15, where the relaxation factor is -0.77, so that 400
        // steps converge; the factor tends to -1 as x grows.)
        for (b, dt) in [(2.0, 0.1), (2.0, 0.2), (2.0, 0.3), (50.0, 0.2)] {
            let records = split_records(&pos, &diam, &inv_mass, &[(0, 1)], &boundary, b, dt);
            let h = 0.5 * dt;
            let kick = |c: &mut [Vec2; 2]| {
                c[0] += force * (h * inv_mass[0]);
                c[1] -= force * (h * inv_mass[1]);
            };
            let mut c = [Vec2::zeros(); 2];
            for _ in 0..400 {
                kick(&mut c);
                kick(&mut c);
                sweep(&records, &mut c, &inv_mass, &pos, &boundary, dt, false);
            }
            // The drift velocity: the stored velocity after the next half-kick.
            kick(&mut c);
            let drift = (c[0] - c[1]).dot(&n);
            let want = force.norm() / b;
            assert!(
                (drift - want).abs() <= 1e-12 * want,
                "b = {b}, dt = {dt}: drift {drift:e} against F / b = {want:e}"
            );
        }
    }

    /// Each pair's update is self-adjoint in the mass inner product, so a
    /// sweep followed by its reverse is too (two steps compose symmetrically),
    /// while a sweep repeated in the same order is not. A chain of five
    /// disks (four damped pairs sharing disks), no shear.
    #[test]
    fn a_sweep_and_its_reverse_compose_symmetrically() {
        let boundary = LeesEdwards::new(20.0, 20.0, 0.0).unwrap();
        let pos: Vec<Vec2> = (0..5)
            .map(|k| Vec2::new(5.0 + 0.9 * k as f64, 5.0 + 0.3 * (k % 2) as f64))
            .collect();
        let diam = [1.0; 5];
        let mass = [1.0, 2.0, 0.5, 1.5, 1.0];
        let inv_mass: Vec<f64> = mass.iter().map(|m| 1.0 / m).collect();
        let pairs = [(0, 1), (1, 2), (2, 3), (3, 4)];
        let records = split_records(&pos, &diam, &inv_mass, &pairs, &boundary, 2.0, 0.2);
        assert_eq!(records.len(), 4);
        let apply = |v: &[Vec2], second_reversed: bool| {
            let mut v = v.to_vec();
            sweep(&records, &mut v, &inv_mass, &pos, &boundary, 0.2, false);
            sweep(
                &records,
                &mut v,
                &inv_mass,
                &pos,
                &boundary,
                0.2,
                second_reversed,
            );
            v
        };
        let dot = |a: &[Vec2], b: &[Vec2]| (0..5).map(|k| mass[k] * a[k].dot(&b[k])).sum::<f64>();
        let u: Vec<Vec2> = (0..5)
            .map(|k| Vec2::new(0.1 * k as f64, 0.2 - 0.07 * k as f64))
            .collect();
        let w: Vec<Vec2> = (0..5)
            .map(|k| Vec2::new(0.3 - 0.1 * k as f64, 0.05 * (k * k) as f64))
            .collect();
        let asymmetry =
            |reversed: bool| dot(&u, &apply(&w, reversed)) - dot(&apply(&u, reversed), &w);
        assert!(asymmetry(true).abs() < 1e-15, "{}", asymmetry(true));
        // (3.4e-5 here: far above the rounding of the symmetric case.)
        assert!(asymmetry(false).abs() > 1e-6, "{}", asymmetry(false));
    }
}
