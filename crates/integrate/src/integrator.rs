//! Time stepping: velocity Verlet under Lees-Edwards shear.

use crate::forces::PairSums;
use crate::kernel::{self, Record, Scratch};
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

/// Default relative residual at which the implicit damping solve stops:
/// `|r|_{M^-1} <= tolerance |c|_M` (see [`Integrator::with_solve_tolerance`]).
pub const DEFAULT_SOLVE_TOLERANCE: f64 = 1e-3;
/// Largest solve tolerance accepted.
pub const MAX_SOLVE_TOLERANCE: f64 = 0.1;
/// Steps between re-sorts of the disks into cell order. The re-sort happens
/// at the start of every step whose count is a multiple of this, so a
/// resumed run re-sorts at the same steps as one that never stopped.
const SORT_INTERVAL: u64 = 2000;
/// Iteration limit of the implicit damping solve.
const SOLVE_MAX_ITERATIONS: usize = 200;

/// Velocity Verlet for disks under shear, generic over potential, damping and box.
#[derive(Debug, Clone)]
pub struct Integrator<P, D, B> {
    potential: P,
    damping: D,
    scheme: Scheme,
    dt: f64,
    /// Relative tolerance of the implicit damping solve.
    solve_tolerance: f64,
    state: State<B>,
    nlist: NeighbourList,
    /// Peculiar displacement since the last list build.
    displacement: Vec<Vec2>,
    sums: PairSums,
    info: StepInfo,
    /// Damped pairs of the last pair pass, for the implicit solve.
    records: Vec<Record>,
    scratch: Scratch,
    /// Half the smallest diameter: the largest move a step may make.
    step_limit: f64,
    /// The vector instruction set the kernels run with (detected at run time).
    arch: pulp::Arch,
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
        let step_limit = 0.5 * p.min_diameter();
        let fresh = state.force.len() != n;
        if fresh {
            state.force = vec![Vec2::zeros(); n];
        }
        let p = &mut state.particles;
        if p.id.len() != n {
            p.id = (0..n as u32).collect();
        }
        if p.correction.len() != n {
            p.correction = vec![Vec2::zeros(); n];
        }
        let mut me = Self {
            potential,
            damping,
            scheme,
            dt,
            solve_tolerance: DEFAULT_SOLVE_TOLERANCE,
            state,
            nlist,
            displacement: vec![Vec2::zeros(); n],
            sums: PairSums::default(),
            info: StepInfo::default(),
            records: Vec::new(),
            scratch: Scratch::default(),
            step_limit,
            arch: pulp::Arch::new(),
        };
        me.scratch.resize(&me.state.particles.mass);
        for p in me.state.particles.pos.iter_mut() {
            me.state.boundary.wrap(p);
        }
        me.rebuild()?;
        if fresh {
            me.evaluate::<true>();
        }
        Ok(me)
    }

    /// Sets the relative tolerance of the implicit damping solve (default
    /// [`DEFAULT_SOLVE_TOLERANCE`]): the solve stops when the residual's
    /// `M^-1` norm is at most `tolerance` times the velocity's `M` norm.
    /// `VelocityVerlet` has no solve and ignores it.
    pub fn with_solve_tolerance(mut self, tolerance: f64) -> Result<Self, IntegrateError> {
        if !(tolerance > 0.0 && tolerance <= MAX_SOLVE_TOLERANCE) {
            return Err(IntegrateError::BadSetting {
                name: "solve_tolerance",
                value: tolerance,
                allowed: "0 < solve_tolerance <= MAX_SOLVE_TOLERANCE (0.1)",
            });
        }
        self.solve_tolerance = tolerance;
        Ok(self)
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

    /// Recomputes the forces at the current positions and velocities with
    /// the step's own pair pass (conservative force plus the damping at the
    /// current velocities), without advancing and without gathering pair
    /// sums: the kernel alone, for benchmarks.
    pub fn recompute_forces(&mut self) {
        self.evaluate::<false>();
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
        if observe {
            self.step_with::<true>()
        } else {
            self.step_with::<false>()
        }
    }

    fn step_with<const OBSERVE: bool>(&mut self) -> Result<(), IntegrateError> {
        if self.state.step.is_multiple_of(SORT_INTERVAL) {
            self.sort()?;
        }
        let dt = self.dt;
        let h = 0.5 * dt;
        let rate = self.state.boundary.shear_rate();
        let implicit = self.scheme == Scheme::ImplicitDamping;
        // First half-kick, drift and wrap, in peculiar velocities: the
        // lab-frame velocity is constant during the drift, so the peculiar
        // velocity changes by -gammadot (dy) x_hat as y moves by dy = c_y dt.
        let mut after = self.state.boundary;
        after.advance(dt);
        let p = &mut self.state.particles;
        let drift = self.arch.dispatch(kernel::KickDrift {
            pos: &mut p.pos,
            vel: &mut p.vel,
            force: &self.state.force,
            correction: &p.correction,
            inv_mass: &self.scratch.inv_mass,
            mass: &p.mass,
            disp: &mut self.displacement,
            acc: &mut self.scratch.acc,
            after: &after,
            rate,
            dt,
            predict: implicit,
        });
        self.state.boundary = after;
        let limit = self.step_limit;
        if !(drift.max_step2 < limit * limit) {
            let p = &self.state.particles;
            let (worst, moved) = kernel::farthest_step(
                &p.vel,
                &self.state.force,
                &p.correction,
                &self.scratch.inv_mass,
                rate,
                dt,
                implicit,
            );
            return Err(self.blow_up(worst, moved, limit));
        }
        if self
            .nlist
            .must_rebuild(drift.max_disp2.sqrt(), self.state.boundary.strain())
        {
            self.rebuild()?;
        }
        self.state.step += 1;
        self.state.time += dt;
        if implicit {
            // Conservative force plus damping at the predictor, and the
            // damped pairs; then the solve for the end-of-step velocity.
            let (sums, count) = self.pair_pass::<OBSERVE, true>();
            let p = &mut self.state.particles;
            let records = &self.records[..count];
            let solved = self.arch.dispatch(kernel::Solve {
                records,
                mass: &p.mass,
                correction: &mut p.correction,
                scratch: &mut self.scratch,
                vel: &mut p.vel,
                force: &mut self.state.force,
                h,
                scale: drift.norm,
                tol: self.solve_tolerance,
                max_iterations: SOLVE_MAX_ITERATIONS,
            });
            self.info.solver_iterations += solved.iterations as u64;
            if !solved.converged {
                return Err(IntegrateError::NotConverged {
                    step: self.state.step,
                    iterations: solved.iterations,
                    residual: solved.residual2.sqrt(),
                });
            }
            if OBSERVE {
                self.sums = sums;
                kernel::damping_sums(
                    records,
                    &p.pos,
                    &p.vel,
                    &self.state.boundary,
                    h,
                    &mut self.sums,
                );
            }
            if !solved.finite_check.is_finite() {
                return Err(self.non_finite());
            }
        } else {
            // Damping from the half-step velocities, then the explicit
            // second half-kick.
            let (sums, _) = self.pair_pass::<OBSERVE, false>();
            let p = &mut self.state.particles;
            std::mem::swap(&mut self.state.force, &mut self.scratch.acc);
            if OBSERVE {
                self.sums = sums;
            }
            let mut finite = 0.0;
            for ((c, f), im) in p
                .vel
                .iter_mut()
                .zip(&self.state.force)
                .zip(&self.scratch.inv_mass)
            {
                *c += f * (h * im);
                finite += c.x.abs() + c.y.abs() + f.x.abs() + f.y.abs();
            }
            if !finite.is_finite() {
                return Err(self.non_finite());
            }
        }
        Ok(())
    }

    /// The pair pass over the list at the current state into `scratch.acc`
    /// (zeroed by the kick-drift pass), with the half-step `h = dt / 2`;
    /// with `COLLECT`, the damped pairs go to `records` (their number is
    /// returned).
    fn pair_pass<const OBSERVE: bool, const COLLECT: bool>(&mut self) -> (PairSums, usize) {
        let p = &self.state.particles;
        let (owners, neighbours) = self.nlist.flat();
        self.arch
            .dispatch(kernel::PairPass::<P, D, B, OBSERVE, COLLECT> {
                pos: &p.pos,
                vel: &p.vel,
                diam: &p.diameter,
                owners,
                neighbours,
                potential: &self.potential,
                damping: &self.damping,
                boundary: &self.state.boundary,
                h: 0.5 * self.dt,
                force: &mut self.scratch.acc,
                records: &mut self.records,
                block: &mut self.scratch.block,
            })
    }

    /// Re-sorts the disks into the neighbour list's cell order (for memory
    /// locality) and rebuilds the list. Permutes every per-disk array of the
    /// state together; [`Particles::id`] keeps each disk's identity.
    fn sort(&mut self) -> Result<(), IntegrateError> {
        let p = &mut self.state.particles;
        let Some(order) = self.nlist.cell_order(&p.pos, &self.state.boundary) else {
            return Ok(());
        };
        let force = &mut self.state.force;
        permute(order, |a, b| {
            p.pos.swap(a, b);
            p.vel.swap(a, b);
            p.diameter.swap(a, b);
            p.mass.swap(a, b);
            p.id.swap(a, b);
            p.correction.swap(a, b);
            force.swap(a, b);
        });
        self.scratch.resize(&p.mass);
        self.rebuild()
    }

    /// Forces (conservative plus damping at the current velocities) into
    /// `state.force`, and with `OBSERVE` the pair sums, at the current state.
    fn evaluate<const OBSERVE: bool>(&mut self) {
        self.scratch.acc.iter_mut().for_each(|f| *f = Vec2::zeros());
        let (sums, _) = self.pair_pass::<OBSERVE, false>();
        std::mem::swap(&mut self.state.force, &mut self.scratch.acc);
        if OBSERVE {
            self.sums = sums;
        }
    }

    /// The error for a state that has turned non-finite: the first
    /// particle with a non-finite force, velocity or position.
    fn non_finite(&self) -> IntegrateError {
        let p = &self.state.particles;
        let strain = self.state.boundary.strain();
        let step = self.state.step;
        for i in 0..p.len() {
            for (quantity, v) in [
                ("force", self.state.force[i]),
                ("velocity", p.vel[i]),
                ("position", p.pos[i]),
            ] {
                if !(v.x.is_finite() && v.y.is_finite()) {
                    return IntegrateError::NonFinite {
                        quantity,
                        particle: i,
                        step,
                        strain,
                    };
                }
            }
        }
        IntegrateError::NonFinite {
            quantity: "force",
            particle: 0,
            step,
            strain,
        }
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

/// Applies the permutation `order` in place, through `swap(a, b)` calls:
/// afterwards position `k` holds what was at `order[k]`. For each position
/// the chain of earlier swaps is followed to where its element went; a
/// nearly sorted order (a re-sort of sorted disks) costs O(n).
fn permute(order: &[u32], mut swap: impl FnMut(usize, usize)) {
    for i in 0..order.len() {
        let mut j = order[i] as usize;
        while j < i {
            j = order[j] as usize;
        }
        if j != i {
            swap(i, j);
        }
    }
}
