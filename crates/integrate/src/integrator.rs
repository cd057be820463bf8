//! Time stepping: velocity Verlet under Lees-Edwards shear.

use crate::forces::{DampedPair, PairSums, apply_damping, pair_loop};
use crate::{IntegrateError, PairDamping, Particles};
use rheodisk_boundary::{Boundary, Vec2};
use rheodisk_neighbour::NeighbourList;
use rheodisk_potential::PairPotential;
use serde::{Deserialize, Serialize};

/// How the damping force enters the velocity Verlet step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Scheme {
    /// Plain velocity Verlet, damping evaluated with the half-step
    /// velocities, as LAMMPS does. Its energy balance is off by `O(dt)`
    /// (about 10 % at `dt = 0.1` for `b = 2`).
    VelocityVerlet,
    /// Velocity Verlet whose second half-kick solves for the end-of-step
    /// velocity with the damping at that velocity (the damping is linear,
    /// so this is one SPD linear solve, done by preconditioned conjugate
    /// gradients over the damped pairs). The damping is then integrated by
    /// the trapezoidal rule: A-stable and second order, and stress,
    /// dissipation and kinetic energy refer to one instant.
    #[default]
    ImplicitDamping,
}

/// Everything that evolves: enough to continue a run bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State<B> {
    /// The disks.
    pub particles: Particles,
    /// Total force on each disk from the last evaluation (used by the next half-kick).
    pub force: Vec<Vec2>,
    /// The box with its accumulated strain.
    pub boundary: B,
    /// Steps done.
    pub step: u64,
    /// Time simulated.
    pub time: f64,
}

/// Counters of work done, for benchmarks and progress displays.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StepInfo {
    /// Neighbour-list builds.
    pub rebuilds: u64,
    /// Conjugate-gradient iterations of the implicit damping solve, summed.
    pub solver_iterations: u64,
}

/// Relative residual at which the implicit damping solve stops.
const SOLVE_TOLERANCE: f64 = 1e-9;
/// Iteration limit of the implicit damping solve.
const SOLVE_MAX_ITERATIONS: usize = 200;

/// Velocity Verlet for disks under shear, generic over potential, damping and box.
#[derive(Debug, Clone)]
pub struct Integrator<P, D, B> {
    potential: P,
    damping: D,
    scheme: Scheme,
    dt: f64,
    state: State<B>,
    nlist: NeighbourList,
    /// Peculiar displacement since the last list build.
    displacement: Vec<Vec2>,
    sums: PairSums,
    info: StepInfo,
    damped: Vec<DampedPair>,
    solver: SolverScratch,
}

#[derive(Debug, Clone, Default)]
struct SolverScratch {
    rhs: Vec<Vec2>,
    res: Vec<Vec2>,
    z: Vec<Vec2>,
    p: Vec<Vec2>,
    ap: Vec<Vec2>,
    /// Block-diagonal preconditioner: `[a, b, c]` of the symmetric 2x2 `[[a, c], [c, b]]`.
    diag: Vec<[f64; 3]>,
    damp_force: Vec<Vec2>,
}

impl<P: PairPotential, D: PairDamping, B: Boundary> Integrator<P, D, B> {
    /// An integrator for `state`, with timestep `dt` and list skin `skin`.
    /// Builds the list and evaluates forces unless `state.force` already holds
    /// them (a resumed checkpoint).
    pub fn new(
        potential: P,
        damping: D,
        scheme: Scheme,
        dt: f64,
        skin: f64,
        mut state: State<B>,
    ) -> Result<Self, IntegrateError> {
        let n = state.particles.len();
        let p = &state.particles;
        if n == 0 {
            return Err(IntegrateError::BadState {
                what: "no particles",
            });
        }
        if p.vel.len() != n || p.diameter.len() != n || p.mass.len() != n {
            return Err(IntegrateError::BadState {
                what: "positions, velocities, diameters and masses differ in length",
            });
        }
        let max_cutoff = potential.range(p.max_diameter());
        let nlist = NeighbourList::new(max_cutoff, skin)?;
        nlist.check_box(&state.boundary)?;
        let fresh = state.force.len() != n;
        if fresh {
            state.force = vec![Vec2::zeros(); n];
        }
        let mut me = Self {
            potential,
            damping,
            scheme,
            dt,
            state,
            nlist,
            displacement: vec![Vec2::zeros(); n],
            sums: PairSums::default(),
            info: StepInfo::default(),
            damped: Vec::new(),
            solver: SolverScratch::default(),
        };
        for p in me.state.particles.pos.iter_mut() {
            me.state.boundary.wrap(p);
        }
        me.rebuild()?;
        if fresh {
            me.evaluate::<true>(None)?;
        }
        Ok(me)
    }

    /// The evolving state.
    pub fn state(&self) -> &State<B> {
        &self.state
    }

    /// Consumes the integrator, returning its state.
    pub fn into_state(self) -> State<B> {
        self.state
    }

    /// Timestep.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The potential.
    pub fn potential(&self) -> &P {
        &self.potential
    }

    /// The damping.
    pub fn damping(&self) -> &D {
        &self.damping
    }

    /// The scheme.
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }

    /// The neighbour list.
    pub fn neighbour_list(&self) -> &NeighbourList {
        &self.nlist
    }

    /// Work counters.
    pub fn info(&self) -> StepInfo {
        self.info
    }

    /// Pair sums of the last step that observed (or of construction).
    pub fn pair_sums(&self) -> &PairSums {
        &self.sums
    }

    fn rebuild(&mut self) -> Result<(), IntegrateError> {
        let pot = self.potential;
        let p = &self.state.particles;
        self.nlist
            .build(&p.pos, &p.diameter, &self.state.boundary, |d| pot.range(d))?;
        self.displacement
            .iter_mut()
            .for_each(|d| *d = Vec2::zeros());
        self.info.rebuilds += 1;
        Ok(())
    }

    /// Advances one step of `dt`. With `observe`, the step also gathers the
    /// pair sums (energy, virials, dissipation, contacts) at its end.
    pub fn step(&mut self, observe: bool) -> Result<(), IntegrateError> {
        let dt = self.dt;
        let h = 0.5 * dt;
        let rate = self.state.boundary.shear_rate();
        // First half-kick and drift, in peculiar velocities: the lab-frame
        // velocity is constant during the drift, so the peculiar velocity
        // changes by -gammadot (dy) x_hat as y moves by dy = c_y dt.
        let mut max_disp2: f64 = 0.0;
        let mut max_step2: f64 = 0.0;
        let mut worst = 0usize;
        {
            let p = &mut self.state.particles;
            for i in 0..p.pos.len() {
                let c = p.vel[i] + self.state.force[i] * (h / p.mass[i]);
                let step = c * dt;
                let r = &mut p.pos[i];
                r.x += step.x + rate * r.y * dt;
                r.y += step.y;
                p.vel[i] = Vec2::new(c.x - rate * step.y, c.y);
                let d = &mut self.displacement[i];
                *d += step;
                max_disp2 = max_disp2.max(d.norm_squared());
                let s2 = step.norm_squared();
                if s2 > max_step2 {
                    max_step2 = s2;
                    worst = i;
                }
            }
        }
        self.state.boundary.advance(dt);
        let limit = 0.5 * self.state.particles.min_diameter();
        if !(max_step2 < limit * limit) {
            return Err(self.blow_up(worst, max_step2.sqrt(), limit));
        }
        for r in self.state.particles.pos.iter_mut() {
            self.state.boundary.wrap(r);
        }
        if self
            .nlist
            .must_rebuild(max_disp2.sqrt(), self.state.boundary.strain())
        {
            self.rebuild()?;
        }
        self.state.step += 1;
        self.state.time += dt;
        match self.scheme {
            Scheme::VelocityVerlet => {
                if observe {
                    self.evaluate::<true>(None)?;
                } else {
                    self.evaluate::<false>(None)?;
                }
                self.second_kick();
            }
            Scheme::ImplicitDamping => {
                if observe {
                    self.evaluate::<true>(Some(h))?;
                } else {
                    self.evaluate::<false>(Some(h))?;
                }
            }
        }
        self.check_finite()
    }

    /// Explicit second half-kick `c += F dt / 2m`.
    fn second_kick(&mut self) {
        let h = 0.5 * self.dt;
        let p = &mut self.state.particles;
        for ((c, f), m) in p.vel.iter_mut().zip(&self.state.force).zip(&p.mass) {
            *c += f * (h / m);
        }
    }

    /// Evaluates the forces at the current state. With `implicit = Some(h)`,
    /// first solves `(M + h B) c = M c + h (F_c - f_stream)` for the
    /// end-of-step velocities and stores them.
    fn evaluate<const OBSERVE: bool>(
        &mut self,
        implicit: Option<f64>,
    ) -> Result<(), IntegrateError> {
        let sums = if implicit.is_some() {
            pair_loop::<P, D, B, OBSERVE, true>(
                &self.state.particles,
                &self.nlist,
                &self.potential,
                &self.damping,
                &self.state.boundary,
                &mut self.state.force,
                &mut self.damped,
            )
        } else {
            pair_loop::<P, D, B, OBSERVE, false>(
                &self.state.particles,
                &self.nlist,
                &self.potential,
                &self.damping,
                &self.state.boundary,
                &mut self.state.force,
                &mut self.damped,
            )
        };
        if OBSERVE {
            self.sums = sums;
        }
        if let Some(h) = implicit {
            self.solve_damping(h)?;
            let sums = if OBSERVE { Some(&mut self.sums) } else { None };
            apply_damping(
                &self.damped,
                &self.state.particles.vel,
                &mut self.state.force,
                sums,
            );
        }
        Ok(())
    }

    /// Preconditioned conjugate gradients for `(M + h B) c = M c* + h (F_c - f_s)`,
    /// `B` the damping matrix of the recorded pairs and `f_s` their streaming
    /// part; on entry `vel` holds `c*`, on exit the solution.
    fn solve_damping(&mut self, h: f64) -> Result<(), IntegrateError> {
        let n = self.state.particles.len();
        let s = &mut self.solver;
        for v in [
            &mut s.rhs,
            &mut s.res,
            &mut s.z,
            &mut s.p,
            &mut s.ap,
            &mut s.damp_force,
        ] {
            v.resize(n, Vec2::zeros());
        }
        s.diag.resize(n, [0.0; 3]);
        let p = &mut self.state.particles;
        let fc = &self.state.force;
        for i in 0..n {
            s.rhs[i] = p.vel[i] * p.mass[i] + fc[i] * h;
            s.diag[i] = [p.mass[i], p.mass[i], 0.0];
        }
        for d in &self.damped {
            let (i, j) = (d.i as usize, d.j as usize);
            let fs = d.n * (d.b * d.stream * h);
            s.rhs[i] -= fs;
            s.rhs[j] += fs;
            let (a, b, c) = (
                h * d.b * d.n.x * d.n.x,
                h * d.b * d.n.y * d.n.y,
                h * d.b * d.n.x * d.n.y,
            );
            for k in [i, j] {
                s.diag[k][0] += a;
                s.diag[k][1] += b;
                s.diag[k][2] += c;
            }
        }
        // Residual of the initial guess c* (the half-kicked velocity).
        apply_operator(&self.damped, &p.mass, h, &p.vel, &mut s.ap);
        let mut rhs_norm2 = 0.0;
        for i in 0..n {
            s.res[i] = s.rhs[i] - s.ap[i];
            rhs_norm2 += s.rhs[i].norm_squared();
        }
        let target2 = SOLVE_TOLERANCE * SOLVE_TOLERANCE * rhs_norm2.max(f64::MIN_POSITIVE);
        precondition(&s.diag, &s.res, &mut s.z);
        s.p.copy_from_slice(&s.z);
        let mut rz: f64 = s.res.iter().zip(&s.z).map(|(r, z)| r.dot(z)).sum();
        let mut res2: f64 = s.res.iter().map(|r| r.norm_squared()).sum();
        let mut iterations = 0;
        while res2 > target2 {
            if iterations == SOLVE_MAX_ITERATIONS {
                return Err(IntegrateError::NotConverged {
                    step: self.state.step,
                    iterations,
                    residual: (res2 / rhs_norm2).sqrt(),
                });
            }
            apply_operator(&self.damped, &p.mass, h, &s.p, &mut s.ap);
            let pap: f64 = s.p.iter().zip(&s.ap).map(|(a, b)| a.dot(b)).sum();
            let alpha = rz / pap;
            res2 = 0.0;
            for i in 0..n {
                p.vel[i] += s.p[i] * alpha;
                s.res[i] -= s.ap[i] * alpha;
                res2 += s.res[i].norm_squared();
            }
            precondition(&s.diag, &s.res, &mut s.z);
            let rz_new: f64 = s.res.iter().zip(&s.z).map(|(r, z)| r.dot(z)).sum();
            let beta = rz_new / rz;
            rz = rz_new;
            for i in 0..n {
                s.p[i] = s.z[i] + s.p[i] * beta;
            }
            iterations += 1;
        }
        // The damping matrix annihilates uniform velocities, so the exact
        // solution carries the momentum of the right-hand side, sum(rhs);
        // CG meets that only to its tolerance, and the error would add up
        // step after step. Restore it with a uniform shift: this makes the
        // solve conserve momentum to round-off and only lowers the error
        // in the energy norm.
        let mut excess = Vec2::zeros();
        let mut total_mass = 0.0;
        for i in 0..n {
            excess += s.rhs[i] - p.vel[i] * p.mass[i];
            total_mass += p.mass[i];
        }
        let shift = excess / total_mass;
        for c in p.vel.iter_mut() {
            *c += shift;
        }
        self.info.solver_iterations += iterations as u64;
        Ok(())
    }

    fn check_finite(&self) -> Result<(), IntegrateError> {
        let p = &self.state.particles;
        let total: f64 = p
            .vel
            .iter()
            .zip(&self.state.force)
            .map(|(c, f)| c.x.abs() + c.y.abs() + f.x.abs() + f.y.abs())
            .sum();
        if total.is_finite() {
            return Ok(());
        }
        let strain = self.state.boundary.strain();
        let step = self.state.step;
        for i in 0..p.len() {
            for (quantity, v) in [
                ("force", self.state.force[i]),
                ("velocity", p.vel[i]),
                ("position", p.pos[i]),
            ] {
                if !(v.x.is_finite() && v.y.is_finite()) {
                    return Err(IntegrateError::NonFinite {
                        quantity,
                        particle: i,
                        step,
                        strain,
                    });
                }
            }
        }
        Err(IntegrateError::NonFinite {
            quantity: "force",
            particle: 0,
            step,
            strain,
        })
    }

    /// The error for a step (numbered from 1) that moved a particle too far.
    fn blow_up(&self, particle: usize, displacement: f64, limit: f64) -> IntegrateError {
        let strain = self.state.boundary.strain();
        let step = self.state.step + 1;
        if !displacement.is_finite() {
            IntegrateError::NonFinite {
                quantity: "velocity",
                particle,
                step,
                strain,
            }
        } else {
            IntegrateError::Exploded {
                particle,
                displacement,
                limit,
                step,
                strain,
            }
        }
    }
}

/// `out = (M + h B) v`.
fn apply_operator(damped: &[DampedPair], mass: &[f64], h: f64, v: &[Vec2], out: &mut [Vec2]) {
    for ((o, x), m) in out.iter_mut().zip(v).zip(mass) {
        *o = x * *m;
    }
    for d in damped {
        let (i, j) = (d.i as usize, d.j as usize);
        let f = d.n * (h * d.b * (v[i] - v[j]).dot(&d.n));
        out[i] += f;
        out[j] -= f;
    }
}

/// `z = P^-1 r` with the 2x2 block-diagonal preconditioner.
fn precondition(diag: &[[f64; 3]], r: &[Vec2], z: &mut [Vec2]) {
    for ((z, r), &[a, b, c]) in z.iter_mut().zip(r).zip(diag) {
        let det = a * b - c * c;
        *z = Vec2::new(b * r.x - c * r.y, a * r.y - c * r.x) / det;
    }
}
