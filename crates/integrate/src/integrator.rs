//! Time stepping: velocity Verlet under Lees-Edwards shear.

use crate::forces::PairSums;
use crate::kernel::{self, Block, Record, Relaxation, Scratch};
use crate::stripes::{COLOURS, Stripes};
use crate::team::{Handout, Team, Window};
use crate::thermostat::{Thermostat, ThermostatPair, ThermostatSetup, ThermostatStep};
use crate::{IntegrateError, PairDamping, Particles};
use rheodisk_boundary::{Boundary, Vec2};
use rheodisk_neighbour::NeighbourList;
use rheodisk_potential::PairPotential;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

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
    /// Velocity Verlet for the conservative force, the damping split off
    /// and integrated pair by pair: after the second half-kick, a sweep
    /// relaxes each damped pair's normal velocity in turn by the
    /// trapezoidal rule for that pair alone (the factor `(1 - x/2)/(1 + x/2)`,
    /// `x = b (1/m_i + 1/m_j) dt`), conserving momentum, the order reversed
    /// every other step. No solve: its cost does not grow with dt, and at
    /// dt = 0.1-0.3 its energy balance is that of
    /// [`Scheme::ImplicitDamping`]. For slow flows: up to gammadot = 1e-3 at
    /// dt = 0.2 its stress, pressure and contact number agree with the
    /// small-dt values about as well as the implicit scheme's; at 1e-2 and
    /// above its contact number is biased (docs/performance.md). The
    /// damping is not in [`State::force`], which holds the conservative
    /// force.
    PairwiseSplit,
}

impl Scheme {
    /// Every scheme, for the tests and benchmarks that cover them all.
    pub const ALL: [Scheme; 3] = [
        Scheme::ImplicitDamping,
        Scheme::PairwiseSplit,
        Scheme::VelocityVerlet,
    ];
}

/// Everything that evolves: enough to continue a run bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State<B> {
    /// The disks.
    pub particles: Particles,
    /// Total force on each disk from the last evaluation (used by the next
    /// half-kick; the conservative force alone under the pairwise split).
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
    /// Neighbour-list builds (cell searches).
    pub rebuilds: u64,
    /// Conjugate-gradient iterations of the implicit damping solve, summed.
    pub solver_iterations: u64,
    /// Refreshes of the active pairs, builds included.
    #[serde(default)]
    pub refreshes: u64,
    /// Refreshes whose active pairs the pair passes could not split among
    /// threads (one stripe, or a pair that skips a stripe): their steps'
    /// pair passes ran on one thread.
    #[serde(default, alias = "serial_builds")]
    pub serial_refreshes: u64,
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

/// What one stripe keeps between the phases of a step.
#[derive(Debug, Clone, Default)]
struct StripeScratch {
    /// Damped pairs of the last pair pass (the first `count`), for the
    /// implicit solve or (pairwise split) for the damping sweep.
    records: Vec<Record>,
    relaxations: Vec<Relaxation>,
    count: usize,
    /// The pair pass's block scratch.
    block: Box<Block>,
    /// Pair sums of the last observing pair pass.
    sums: PairSums,
    /// Partial sums of the last vector phase.
    partial: [f64; 4],
}

/// The outcome of a solve.
struct Solved {
    iterations: usize,
    /// `|r|^2 / (m scale)` at exit.
    residual2: f64,
    converged: bool,
    /// `sum |c| + |F|` over the result: finite unless something is.
    finite_check: f64,
}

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
    /// Sums, over the steps since the last list build and since the last
    /// refresh of its active pairs, of the largest peculiar step of a disk:
    /// bounds on any disk's displacement since then (the triangle
    /// inequality), for the rebuild and refresh criteria. No per-disk
    /// displacement is kept: in sheared athermal flow the fastest disks
    /// move ballistically over a list's life, and the bound asks for the
    /// same rebuilds as per-disk displacements did (docs/performance.md).
    moved_since_build: f64,
    moved_since_refresh: f64,
    /// The step of the last list build.
    step_at_build: u64,
    /// The box's strain and strain travel ([`Boundary::strain_travel`]) at
    /// the last list build and at the last refresh of its active pairs: under
    /// a drive whose strain is not monotone the list criteria measure the
    /// strain since then by the travel ([`Integrator::list_strains`]).
    strain_marks: [(f64, f64); 2],
    sums: PairSums,
    info: StepInfo,
    /// The units of parallel work, and the order of every sum.
    stripes: Stripes,
    /// Per stripe: damped pairs of the last pair pass, for the implicit
    /// solve (the first `count` are valid), the pass's block scratch, and
    /// partial sums of the last phase.
    per_stripe: Vec<StripeScratch>,
    /// Threads a batch of steps ([`Integrator::run`]) runs on.
    threads: usize,
    scratch: Scratch,
    /// Half the smallest diameter: the largest move a step may make.
    step_limit: f64,
    /// The vector instruction set the kernels run with (detected at run time).
    arch: pulp::Arch,
    /// Velocity Verlet inside a batch of [`Integrator::run`]: the last step
    /// left out its second half-kick, which the next kick-drift pass gives
    /// (one pass over the disks less a step, the same bits). Never true
    /// between calls, so the state the caller sees is always whole.
    pending_kick: bool,
    /// Between rough walls: the indices of the bottom and the top wall's
    /// disks (in the current order; empty without walls).
    wall_disks: [Vec<u32>; 2],
    /// The thermostat acting after each step (`None`: athermal).
    thermostat: Option<Arc<dyn Thermostat>>,
    /// The interacting pairs handed to a pairwise thermostat (scratch).
    thermostat_pairs: Vec<ThermostatPair>,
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
        let walls = state.boundary.walls().copied();
        let tagged = p.wall.iter().any(|&w| w != crate::MOBILE);
        match walls {
            None if tagged => {
                return Err(IntegrateError::BadState {
                    what: "wall disks in a box without walls",
                });
            }
            Some(_) if p.wall.len() != n => {
                return Err(IntegrateError::BadState {
                    what: "a box with walls needs a wall tag for every disk",
                });
            }
            Some(_) if scheme == Scheme::PairwiseSplit => {
                return Err(IntegrateError::BadSetting {
                    name: "integrator.scheme",
                    value: f64::NAN,
                    allowed: "ImplicitDamping or VelocityVerlet between walls (the pairwise split's damping impulses do not enter the force on the walls)",
                });
            }
            _ => {}
        }
        let mut me = Self {
            potential,
            damping,
            scheme,
            dt,
            solve_tolerance: DEFAULT_SOLVE_TOLERANCE,
            state,
            nlist,
            moved_since_build: 0.0,
            moved_since_refresh: 0.0,
            step_at_build: 0,
            strain_marks: [(0.0, 0.0); 2],
            sums: PairSums::default(),
            info: StepInfo::default(),
            stripes: Stripes::new(n),
            per_stripe: Vec::new(),
            threads: 1,
            scratch: Scratch::default(),
            step_limit,
            arch: pulp::Arch::new(),
            pending_kick: false,
            wall_disks: [Vec::new(), Vec::new()],
            thermostat: None,
            thermostat_pairs: Vec::new(),
        };
        me.index_walls();
        if let Some(w) = walls {
            let p = &mut me.state.particles;
            for (side, disks) in me.wall_disks.iter().enumerate() {
                for &i in disks {
                    p.vel[i as usize] = w.velocity(side);
                    p.correction[i as usize] = Vec2::zeros();
                }
            }
        }
        let p = &me.state.particles;
        me.scratch
            .resize(&p.mass, &p.wall, scheme == Scheme::ImplicitDamping);
        me.per_stripe = (0..me.stripes.count())
            .map(|_| StripeScratch::default())
            .collect();
        for p in me.state.particles.pos.iter_mut() {
            me.state.boundary.wrap(p);
        }
        me.rebuild()?;
        if fresh {
            me.evaluate::<true>();
        }
        Ok(me)
    }

    /// Sets the thinnest skin of the active pairs, the pairs the pair passes
    /// evaluate (see [`NeighbourList::pace`]; default
    /// [`rheodisk_neighbour::DEFAULT_ACTIVE_SKIN`]), capped at the list's
    /// skin, and refreshes them with it. A performance setting only: the
    /// forces do not depend on it, bit for bit.
    pub fn with_active_skin(mut self, active_skin: f64) -> Result<Self, IntegrateError> {
        self.nlist
            .set_active_skin(active_skin.min(self.nlist.skin()))?;
        self.refresh();
        Ok(self)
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

    /// Sets the number of threads of [`Integrator::run`] (default 1). The
    /// result is the same, bit for bit, for any number.
    pub fn with_threads(mut self, threads: usize) -> Result<Self, IntegrateError> {
        if threads == 0 {
            return Err(IntegrateError::BadSetting {
                name: "threads",
                value: 0.0,
                allowed: "threads >= 1",
            });
        }
        self.threads = threads;
        Ok(self)
    }

    /// Sets the thermostat that acts once after every step (the `O` part of
    /// the splitting in [`crate::thermostat`]; default none, which leaves
    /// every step as it was, bit for bit). Refuses a thermostat its
    /// [`Thermostat::check`] refuses for this box and these disks.
    pub fn with_thermostat(
        mut self,
        thermostat: Option<Arc<dyn Thermostat>>,
    ) -> Result<Self, IntegrateError> {
        if let Some(t) = &thermostat {
            let p = &self.state.particles;
            t.check(&ThermostatSetup {
                walls: self.state.boundary.walls().is_some(),
                min_range: self.potential.range(p.min_diameter()),
            })?;
        }
        self.thermostat = thermostat;
        Ok(self)
    }

    /// The thermostat, if any.
    pub fn thermostat(&self) -> Option<&dyn Thermostat> {
        self.thermostat.as_deref()
    }

    /// Kinetic and configurational temperature of the current state
    /// ([`crate::thermostat::Temperatures`]), from the list's active pairs.
    pub fn temperatures(&self) -> crate::thermostat::Temperatures {
        crate::thermostat::temperatures(
            &self.state.particles,
            self.nlist.active_pairs(),
            &self.potential,
            &self.state.boundary,
        )
    }

    /// The thermostat's update at the end of a step; with `OBSERVE` its pair
    /// virial joins the dissipative virial of the step's pair sums.
    fn thermostat_step<const OBSERVE: bool>(&mut self) -> Result<(), IntegrateError> {
        let Some(t) = self.thermostat.clone() else {
            return Ok(());
        };
        self.thermostat_pairs.clear();
        if t.pairwise() {
            crate::thermostat::interacting_pairs(
                &self.state.particles,
                self.nlist.active_pairs(),
                &self.potential,
                &self.state.boundary,
                &mut self.thermostat_pairs,
            );
        }
        let p = &mut self.state.particles;
        let virial = t.apply(&mut ThermostatStep {
            vel: &mut p.vel,
            mass: &p.mass,
            id: &p.id,
            step: self.state.step,
            dt: self.dt,
            pairs: &self.thermostat_pairs,
        });
        if OBSERVE {
            for (w, v) in self.sums.virial_dissipative.iter_mut().zip(virial) {
                *w += v;
            }
        }
        if p.vel.iter().any(|c| !(c.x.is_finite() && c.y.is_finite())) {
            return Err(self.non_finite());
        }
        Ok(())
    }

    /// Threads of [`Integrator::run`].
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// The evolving state.
    pub fn state(&self) -> &State<B> {
        &self.state
    }

    /// Consumes the integrator, returning its state.
    pub fn into_state(self) -> State<B> {
        self.state
    }

    /// The rough walls of the box, to change their drive between steps
    /// (`None` without walls).
    pub fn walls_mut(&mut self) -> Option<&mut rheodisk_boundary::Walls> {
        self.state.boundary.walls_mut()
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
    /// current velocities, or for the pairwise split the conservative force
    /// alone), without advancing and without gathering pair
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

    /// Builds the list (and with it the active pairs), its active skin
    /// paced by the last build.
    fn rebuild(&mut self) -> Result<(), IntegrateError> {
        let pot = self.potential;
        let p = &self.state.particles;
        if self.info.rebuilds > 0 {
            self.nlist.pace(
                self.state.step - self.step_at_build,
                self.moved_since_build,
                self.list_strains().0,
            );
        }
        self.step_at_build = self.state.step;
        self.strain_marks[0] = self.strain_mark();
        if p.wall.is_empty() {
            self.nlist
                .build(&p.pos, &p.diameter, &self.state.boundary, |d| pot.range(d))?;
        } else {
            self.nlist.build_excluding_frozen(
                &p.pos,
                &p.diameter,
                &self.state.boundary,
                |d| pot.range(d),
                &p.wall,
            )?;
        }
        self.info.rebuilds += 1;
        self.moved_since_build = 0.0;
        self.assign_active();
        Ok(())
    }

    /// Refreshes the active pairs.
    fn refresh(&mut self) {
        let pot = self.potential;
        let p = &self.state.particles;
        self.nlist
            .refresh(&p.pos, &p.diameter, &self.state.boundary, |d| pot.range(d));
        self.assign_active();
    }

    /// The box's strain and strain travel now.
    fn strain_mark(&self) -> (f64, f64) {
        let b = &self.state.boundary;
        (b.strain(), b.strain_travel().unwrap_or(0.0))
    }

    /// The strains the list's rebuild and refresh criteria compare with the
    /// strain of the last build and refresh: the box strain when it grows
    /// monotonically (a constant rate); otherwise the strain at the mark
    /// plus the strain travel since, times `1 + skin / r_list`. A pair's
    /// separation changes by at most `sum |dgamma_k| |dy_k|`, at most
    /// `travel (r_list + 2 max|D|)`, through the streaming motion, and
    /// `2 max|D| < skin` before a rebuild, so this keeps the criterion's
    /// bound.
    fn list_strains(&self) -> (f64, f64) {
        let b = &self.state.boundary;
        match b.strain_travel() {
            None => (b.strain(), b.strain()),
            Some(t) => {
                let k = 1.0 + self.nlist.skin() / self.nlist.list_range();
                let [(sb, tb), (sr, tr)] = self.strain_marks;
                (sb + k * (t - tb), sr + k * (t - tr))
            }
        }
    }

    /// Cuts the fresh active pairs into stripes.
    fn assign_active(&mut self) {
        let (owners, neighbours) = self.nlist.active();
        self.stripes.assign(owners, neighbours);
        if !self.stripes.colourable() {
            self.info.serial_refreshes += 1;
        }
        self.info.refreshes += 1;
        self.moved_since_refresh = 0.0;
        self.strain_marks[1] = self.strain_mark();
    }

    /// Advances one step of `dt` on the calling thread. With `observe`, the
    /// step also gathers the pair sums (energy, virials, dissipation,
    /// contacts) at its end.
    pub fn step(&mut self, observe: bool) -> Result<(), IntegrateError> {
        Team::scope(1, |team| self.step_on(team, observe, false))
    }

    /// Advances `steps` steps on [`Integrator::threads`] threads; the last
    /// step observes when `observe_last`. Same result as as many
    /// [`Integrator::step`] calls, bit for bit (under velocity Verlet, each
    /// step but the last leaves its second half-kick to the next step's
    /// first pass).
    pub fn run(&mut self, steps: u64, observe_last: bool) -> Result<(), IntegrateError> {
        // One stripe (small N) or one step: nothing to share.
        let threads = if steps > 1 && self.stripes.count() > 1 {
            self.threads
        } else {
            1
        };
        Team::scope(threads, |team| {
            for k in 0..steps {
                let last = k + 1 == steps;
                if let Err(e) = self.step_on(team, observe_last && last, !last) {
                    // A step that failed before its kick-drift pass took
                    // the pending half-kick (in the re-sort's rebuild):
                    // give it here, so the caller sees a whole state.
                    if std::mem::take(&mut self.pending_kick) {
                        self.second_half_kick(team);
                    }
                    return Err(e);
                }
            }
            Ok(())
        })
    }

    /// One step; `defer` lets velocity Verlet leave its second half-kick to
    /// the next step (see `pending_kick`).
    fn step_on(
        &mut self,
        team: &Team<'_>,
        observe: bool,
        defer: bool,
    ) -> Result<(), IntegrateError> {
        if self.state.boundary.controls_stress() {
            // The controlled rate needs the stress of every step, with the
            // step's velocities whole.
            self.step_with::<true>(team, false)?;
            let sigma = self.shear_stress();
            let dt = self.dt;
            self.state.boundary.feed_stress(dt, sigma);
            Ok(())
        } else if observe {
            self.step_with::<true>(team, defer)
        } else {
            self.step_with::<false>(team, defer)
        }
    }

    /// The shear stress `sigma = -P_xy` of the last observed step: the
    /// kinetic part in peculiar velocities plus the conservative and
    /// dissipative pair virials, over the box area (the same sum as
    /// `rheodisk_observe::Sample`'s `sigma`).
    pub fn shear_stress(&self) -> f64 {
        let p = &self.state.particles;
        let kinetic: f64 = p
            .vel
            .iter()
            .zip(&p.mass)
            .enumerate()
            .filter(|&(i, _)| p.is_mobile(i))
            .map(|(_, (c, m))| m * c.x * c.y)
            .sum();
        let w = self.sums.virial_conservative[2] + self.sums.virial_dissipative[2];
        -(kinetic + w) / self.state.boundary.area()
    }

    /// Changes the drive of a Lees-Edwards box (`f` gets the box; nothing
    /// happens for other boxes) and then rebuilds the neighbour list, whose
    /// strain bookkeeping depends on the drive, and the stored forces, whose
    /// damping part depends on the rate. Returns whether the box is
    /// Lees-Edwards.
    pub fn change_shear_drive(
        &mut self,
        f: impl FnOnce(
            &mut rheodisk_boundary::LeesEdwards,
        ) -> Result<(), rheodisk_boundary::BoundaryError>,
    ) -> Result<bool, IntegrateError> {
        let Some(b) = self.state.boundary.lees_edwards_mut() else {
            return Ok(false);
        };
        f(b)?;
        self.rebuild()?;
        self.evaluate::<true>();
        Ok(true)
    }

    fn step_with<const OBSERVE: bool>(
        &mut self,
        team: &Team<'_>,
        defer: bool,
    ) -> Result<(), IntegrateError> {
        if self.state.step.is_multiple_of(SORT_INTERVAL) {
            self.sort()?;
        }
        let dt = self.dt;
        let h = 0.5 * dt;
        // The rate of the drift: the box's strain increment over the step
        // (the constant rate under steady shear).
        let rate = self.state.boundary.drift_rate(dt);
        let implicit = self.scheme == Scheme::ImplicitDamping;
        // First half-kick, drift and wrap, in peculiar velocities: the
        // lab-frame velocity is constant during the drift, so the peculiar
        // velocity changes by -gammadot (dy) x_hat as y moves by dy = c_y dt.
        self.move_walls_with_their_drive();
        let mut after = self.state.boundary;
        after.advance(dt);
        let pending = std::mem::take(&mut self.pending_kick);
        let drift = self.kick_drift(team, &after, rate, implicit, pending);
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
        let moved = drift.max_step2.sqrt();
        self.moved_since_build += moved;
        self.moved_since_refresh += moved;
        let (strain, strain_refresh) = self.list_strains();
        if self.nlist.must_rebuild(self.moved_since_build, strain) {
            self.rebuild()?;
        } else if self
            .nlist
            .must_refresh(self.moved_since_refresh, strain_refresh)
        {
            self.refresh();
        }
        self.state.step += 1;
        self.state.time += dt;
        if implicit {
            // Conservative force plus damping at the predictor, and the
            // damped pairs; then the solve for the end-of-step velocity.
            let sums = self.pair_pass::<OBSERVE, true, false>(team);
            let solved = self.solve(team, drift.norm);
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
                let p = &self.state.particles;
                self.sums.virial_dissipative = [0.0; 3];
                self.sums.dissipation = 0.0;
                for stripe in &self.per_stripe {
                    kernel::damping_sums(
                        &stripe.records[..stripe.count],
                        &p.pos,
                        &p.vel,
                        &self.state.boundary,
                        h,
                        &mut self.sums,
                    );
                }
            }
            if !solved.finite_check.is_finite() {
                return Err(self.non_finite());
            }
            self.end_wall_step(dt);
            self.thermostat_step::<OBSERVE>()?;
        } else {
            // Velocity Verlet: damping from the half-step velocities, then
            // the explicit second half-kick. Pairwise split: the
            // conservative force and the damped pairs, the second half-kick,
            // then the pairwise damping sweep.
            let split = self.scheme == Scheme::PairwiseSplit;
            let sums = if split {
                self.pair_pass::<OBSERVE, true, true>(team)
            } else {
                self.pair_pass::<OBSERVE, false, false>(team)
            };
            std::mem::swap(&mut self.state.force, &mut self.scratch.acc);
            if OBSERVE {
                self.sums = sums;
            }
            self.end_wall_step(dt);
            if defer && !split && self.thermostat.is_none() {
                // The next kick-drift pass gives this half-kick; a force
                // that is not finite shows there as a step that is not.
                // (A thermostat acts after the half-kick: no deferral.)
                self.pending_kick = true;
                return Ok(());
            }
            if !self.second_half_kick(team).is_finite() {
                return Err(self.non_finite());
            }
            if split {
                self.damping_sweep::<OBSERVE>(team);
            }
            self.thermostat_step::<OBSERVE>()?;
        }
        Ok(())
    }

    /// Indexes the wall disks by their tags (after construction and each
    /// re-sort).
    fn index_walls(&mut self) {
        let wall = &self.state.particles.wall;
        for (side, tag) in [crate::BOTTOM_WALL, crate::TOP_WALL]
            .into_iter()
            .enumerate()
        {
            let disks = &mut self.wall_disks[side];
            disks.clear();
            disks.extend(
                wall.iter()
                    .enumerate()
                    .filter(|&(_, &w)| w == tag)
                    .map(|(i, _)| i as u32),
            );
        }
    }

    /// Gives the top wall's disks the wall's velocity (the drive may have
    /// changed it): they drift with it, rigidly, in the kick-drift pass,
    /// where their zero inverse mass leaves the force out.
    fn move_walls_with_their_drive(&mut self) {
        let Some(w) = self.state.boundary.walls() else {
            return;
        };
        let v = w.velocity(1);
        let vel = &mut self.state.particles.vel;
        for &i in &self.wall_disks[1] {
            vel[i as usize] = v;
        }
    }

    /// The end of a step between walls: the force of the mobile disks on
    /// each wall (the sum of `state.force` over its disks: the forces
    /// between two disks of one wall are not in the list) goes to the walls,
    /// which advance their drive ([`rheodisk_boundary::Walls::end_step`]).
    fn end_wall_step(&mut self, dt: f64) {
        if self.wall_disks[0].is_empty() && self.wall_disks[1].is_empty() {
            return;
        }
        let force = &self.state.force;
        let total = |disks: &[u32]| {
            disks
                .iter()
                .fold(Vec2::zeros(), |f, &i| f + force[i as usize])
        };
        let f = [total(&self.wall_disks[0]), total(&self.wall_disks[1])];
        if let Some(w) = self.state.boundary.walls_mut() {
            w.end_step(dt, f);
        }
        self.move_walls_with_their_drive();
    }

    /// The explicit second half-kick `c += h F / m` with `state.force`,
    /// stripe by stripe; returns `sum |c| + |F|` (finite unless something
    /// is).
    fn second_half_kick(&mut self, team: &Team<'_>) -> f64 {
        let h = 0.5 * self.dt;
        let members = team.members();
        let stripes = &self.stripes;
        let arch = self.arch;
        let (force, inv_mass) = (&self.state.force, &self.scratch.inv_mass);
        let work = Handout::new(
            stripes
                .split(&mut self.state.particles.vel)
                .zip(&mut self.per_stripe)
                .map(Some),
        );
        team.run(&|m| {
            for s in stripes.of_member(m, members) {
                let (vel, part) = work.take(s);
                let r = stripes.disks(s);
                part.partial[0] = arch.dispatch(
                    #[inline(always)]
                    || kernel::kick(vel, &force[r.clone()], &inv_mass[r.clone()], h),
                );
            }
        });
        self.per_stripe.iter().map(|s| s.partial[0]).sum::<f64>()
    }

    /// The pairwise damping of the last pair pass's records
    /// ([`kernel::damping_sweep`]), colour by colour; in reverse order (the
    /// colours and each stripe's records) on odd steps, so that two steps
    /// compose symmetrically. With `OBSERVE`, adds the dissipative virial
    /// and the dissipated power to the step's pair sums.
    fn damping_sweep<const OBSERVE: bool>(&mut self, team: &Team<'_>) {
        let reverse = self.state.step % 2 == 1;
        let (inv_mass, pos, boundary) = (
            &self.scratch.inv_mass,
            &self.state.particles.pos,
            &self.state.boundary,
        );
        let dt = self.dt;
        colour_phases(
            team,
            &self.stripes,
            reverse,
            &mut self.state.particles.vel,
            &mut self.per_stripe,
            &|_, part, vel| {
                part.partial = kernel::damping_sweep::<B, OBSERVE>(
                    &part.relaxations[..part.count],
                    reverse,
                    vel,
                    inv_mass,
                    pos,
                    boundary,
                    dt,
                );
            },
        );
        if OBSERVE {
            for part in &self.per_stripe {
                let [xx, yy, xy, power] = part.partial;
                let w = &mut self.sums.virial_dissipative;
                w[0] += xx;
                w[1] += yy;
                w[2] += xy;
                self.sums.dissipation += power;
            }
        }
    }

    /// The kick-drift pass ([`kernel::kick_drift`]) stripe by stripe; the
    /// largest step and the predictor's norm over all stripes.
    fn kick_drift(
        &mut self,
        team: &Team<'_>,
        after: &B,
        rate: f64,
        implicit: bool,
        pending: bool,
    ) -> kernel::Drift {
        let members = team.members();
        let stripes = &self.stripes;
        let arch = self.arch;
        let p = &mut self.state.particles;
        let (force, correction) = (&self.state.force, &p.correction);
        let mass = if self.scratch.weight.is_empty() {
            &p.mass
        } else {
            &self.scratch.weight
        };
        let inv_mass = &self.scratch.inv_mass;
        let dt = self.dt;
        let work = Handout::new(
            stripes
                .split(&mut p.pos)
                .zip(stripes.split(&mut p.vel))
                .zip(stripes.split(&mut self.scratch.acc))
                .zip(&mut self.per_stripe)
                .map(|(((pos, vel), acc), part)| Some((pos, vel, acc, part))),
        );
        team.run(&|m| {
            for s in stripes.of_member(m, members) {
                let (pos, vel, acc, part) = work.take(s);
                let r = stripes.disks(s);
                let d = arch.dispatch(kernel::KickDrift {
                    pos,
                    vel,
                    force: &force[r.clone()],
                    correction: &correction[r.clone()],
                    inv_mass: &inv_mass[r.clone()],
                    mass: &mass[r.clone()],
                    acc,
                    after,
                    rate,
                    dt,
                    predict: implicit,
                    pending,
                });
                part.partial[..2].copy_from_slice(&[d.max_step2, d.norm]);
            }
        });
        let mut total = kernel::Drift {
            max_step2: 0.0,
            norm: 0.0,
        };
        for part in &self.per_stripe {
            let [s2, norm, ..] = part.partial;
            // (A stripe reports a non-finite step as infinite.)
            total.max_step2 = total.max_step2.max(s2);
            total.norm += norm;
        }
        total
    }

    /// The pair pass over the list at the current state into `scratch.acc`
    /// (zeroed by the kick-drift pass), with the half-step `h = dt / 2`,
    /// colour by colour; with `COLLECT`, each stripe's damped pairs go to its
    /// `records` (its `relaxations` with `SPLIT`, which also leaves the
    /// damping out of the force). The pair sums, added stripe by stripe.
    fn pair_pass<const OBSERVE: bool, const COLLECT: bool, const SPLIT: bool>(
        &mut self,
        team: &Team<'_>,
    ) -> PairSums {
        let stripes = &self.stripes;
        let arch = self.arch;
        let p = &self.state.particles;
        let (owners, neighbours) = self.nlist.active();
        let (potential, damping, boundary) = (&self.potential, &self.damping, &self.state.boundary);
        let inv_mass = &self.scratch.inv_mass;
        let h = 0.5 * self.dt;
        let pass = |s: usize, part: &mut StripeScratch, force: &mut Window<'_, Vec2>| {
            let k = stripes.pairs(s);
            let (sums, count) =
                arch.dispatch(kernel::PairPass::<P, D, B, OBSERVE, COLLECT, SPLIT> {
                    pos: &p.pos,
                    vel: &p.vel,
                    inv_mass,
                    diam: &p.diameter,
                    owners: &owners[k.clone()],
                    neighbours: &neighbours[k],
                    potential,
                    damping,
                    boundary,
                    h,
                    force,
                    records: &mut part.records,
                    relaxations: &mut part.relaxations,
                    block: &mut part.block,
                });
            part.sums = sums;
            part.count = count;
        };
        colour_phases(
            team,
            stripes,
            false,
            &mut self.scratch.acc,
            &mut self.per_stripe,
            &pass,
        );
        let mut sums = PairSums::default();
        if OBSERVE {
            for part in &self.per_stripe {
                sums.accumulate(&part.sums);
            }
        }
        sums
    }

    /// The implicit damping solve (see [`kernel::SolveStripe`]), its vector
    /// phases stripe by stripe, its damping products colour by colour.
    /// `scale` is `sum m |g|^2`; the solve stops when
    /// `|r|^2 / m <= tol^2 scale`: the velocity is then right to `tol`
    /// relative, in the kinetic-energy norm.
    fn solve(&mut self, team: &Team<'_>, scale: f64) -> Solved {
        let scale = scale.max(f64::MIN_POSITIVE);
        let target = self.solve_tolerance * self.solve_tolerance * scale;
        let h = 0.5 * self.dt;
        let arch = self.arch;
        let stripes = &self.stripes;
        let p = &mut self.state.particles;
        let sc = &mut self.scratch;
        let total_mass = sc.total_mass;
        let walls = !sc.weight.is_empty();
        let mut arrays = SolveArrays {
            mass: if walls { &sc.weight } else { &p.mass },
            inv_mass: &sc.inv_mass,
            vel: &mut p.vel,
            force: &mut self.state.force,
            correction: &mut p.correction,
            r: &mut sc.acc,
            delta: &mut sc.delta,
            p: &mut sc.p,
            q: &mut sc.q,
        };
        let per_stripe = &mut self.per_stripe;
        // Every phase that changes r also sums it, for the momentum fix of
        // the finish.
        let [mut rz, mut pmp, mx, my] = arrays.phase(team, stripes, per_stripe, &|st| {
            arch.dispatch(
                #[inline(always)]
                || kernel::solve_start(st, h),
            )
        });
        let mut sum_r = Vec2::new(mx, my);
        let mut iterations = 0;
        let mut converged = rz <= target;
        while !converged && iterations < SOLVE_MAX_ITERATIONS {
            // q = h B p, and p.h B p, colour by colour.
            let dir: &[Vec2] = arrays.p;
            colour_phases(team, stripes, false, arrays.q, per_stripe, &|_, part, q| {
                part.partial[0] = kernel::apply_damping(&part.records[..part.count], dir, q);
            });
            let pbp = per_stripe.iter().map(|s| s.partial[0]).sum::<f64>();
            let alpha = rz / (pmp + pbp);
            let [rz_new, mx, my] = arrays.phase(team, stripes, per_stripe, &|st| {
                arch.dispatch(
                    #[inline(always)]
                    || {
                        if iterations == 0 {
                            kernel::solve_update::<true>(st, alpha)
                        } else {
                            kernel::solve_update::<false>(st, alpha)
                        }
                    },
                )
            });
            sum_r = Vec2::new(mx, my);
            iterations += 1;
            converged = rz_new <= target;
            if converged {
                rz = rz_new;
                break;
            }
            let beta = rz_new / rz;
            rz = rz_new;
            [pmp] = arrays.phase(team, stripes, per_stripe, &|st| {
                [arch.dispatch(
                    #[inline(always)]
                    || kernel::solve_direction(st, beta),
                )]
            });
        }
        // Between walls the walls take up momentum: no fix.
        let shift = if walls {
            Vec2::zeros()
        } else {
            sum_r / total_mass
        };
        let [finite] = arrays.phase(team, stripes, per_stripe, &|st| {
            [arch.dispatch(
                #[inline(always)]
                || {
                    if iterations > 0 {
                        kernel::solve_finish::<true>(st, shift, h)
                    } else {
                        kernel::solve_finish::<false>(st, shift, h)
                    }
                },
            )]
        });
        Solved {
            iterations,
            residual2: rz / scale,
            converged,
            finite_check: finite,
        }
    }

    /// Re-sorts the disks into the neighbour list's cell order (for memory
    /// locality) and rebuilds the list. Permutes every per-disk array of the
    /// state together; [`Particles::id`] keeps each disk's identity. The
    /// force accumulator `acc` (zeroed before it is read again) and
    /// `inv_mass` (recomputed) serve as the buffers of the permutation, so
    /// it costs no memory and O(N) (following the permutation's cycles in
    /// place cost 10.7 ms at N = 1e4 after 2000 steps, against 2 ms for the
    /// build). `acc`, because it is the one vector buffer every scheme has.
    fn sort(&mut self) -> Result<(), IntegrateError> {
        let p = &mut self.state.particles;
        let Some(order) = self.nlist.cell_order(&p.pos, &self.state.boundary) else {
            return Ok(());
        };
        let (vectors, scalars) = (&mut self.scratch.acc, &mut self.scratch.inv_mass);
        for v in [
            &mut p.pos,
            &mut p.vel,
            &mut p.correction,
            &mut self.state.force,
        ] {
            gather(order, v, vectors);
        }
        gather(order, &mut p.diameter, scalars);
        gather(order, &mut p.mass, scalars);
        if !p.wall.is_empty() {
            for (x, &k) in scalars.iter_mut().zip(order) {
                *x = f64::from(p.wall[k as usize]);
            }
            for (w, &x) in p.wall.iter_mut().zip(scalars.iter()) {
                *w = x as u8;
            }
        }
        // Through f64 (exact for any u32).
        for (x, &k) in scalars.iter_mut().zip(order) {
            *x = f64::from(p.id[k as usize]);
        }
        for (id, &x) in p.id.iter_mut().zip(scalars.iter()) {
            *id = x as u32;
        }
        self.scratch
            .resize(&p.mass, &p.wall, self.scheme == Scheme::ImplicitDamping);
        self.index_walls();
        self.rebuild()
    }

    /// Forces (conservative plus damping at the current velocities; the
    /// conservative force alone for the pairwise split) into `state.force`,
    /// and with `OBSERVE` the pair sums, at the current state.
    fn evaluate<const OBSERVE: bool>(&mut self) {
        self.scratch.acc.iter_mut().for_each(|f| *f = Vec2::zeros());
        let split = self.scheme == Scheme::PairwiseSplit;
        let sums = Team::scope(1, |team| {
            if split {
                self.pair_pass::<OBSERVE, false, true>(team)
            } else {
                self.pair_pass::<OBSERVE, false, false>(team)
            }
        });
        std::mem::swap(&mut self.state.force, &mut self.scratch.acc);
        if OBSERVE {
            self.sums = sums;
        }
        // The walls record the force; a zero step leaves their drive be.
        self.end_wall_step(0.0);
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

/// The interacting pairs of the current state, from the list's active pairs
/// (see [`crate::forces::visit_pairs`]).
impl<P: PairPotential, D: PairDamping, B: Boundary> crate::PairVisitor for Integrator<P, D, B> {
    fn for_each_pair(&self, f: &mut dyn FnMut(&crate::PairForce)) {
        crate::forces::visit_pairs(
            &self.state.particles,
            self.nlist.active_pairs(),
            &self.potential,
            &self.damping,
            &self.state.boundary,
            f,
        );
    }

    fn temperatures(&self) -> Option<crate::Temperatures> {
        Some(Integrator::temperatures(self))
    }
}

/// The arrays of the implicit solve, cut into stripes phase by phase.
struct SolveArrays<'a> {
    mass: &'a [f64],
    inv_mass: &'a [f64],
    vel: &'a mut [Vec2],
    force: &'a mut [Vec2],
    correction: &'a mut [Vec2],
    r: &'a mut [Vec2],
    delta: &'a mut [Vec2],
    p: &'a mut [Vec2],
    q: &'a mut [Vec2],
}

impl SolveArrays<'_> {
    /// A vector phase: `f` on every stripe's arrays, its `K <= 4` partial
    /// sums added in stripe order.
    fn phase<const K: usize>(
        &mut self,
        team: &Team<'_>,
        stripes: &Stripes,
        per_stripe: &mut [StripeScratch],
        f: &(dyn Fn(kernel::SolveStripe<'_>) -> [f64; K] + Sync),
    ) -> [f64; K] {
        let members = team.members();
        let work = Handout::new(
            stripes
                .split(self.vel)
                .zip(stripes.split(self.force))
                .zip(stripes.split(self.correction))
                .zip(stripes.split(self.r))
                .zip(stripes.split(self.delta))
                .zip(stripes.split(self.p))
                .zip(stripes.split(self.q))
                .zip(per_stripe.iter_mut())
                .enumerate()
                .map(
                    |(s, (((((((vel, force), correction), r), delta), p), q), part))| {
                        let d = stripes.disks(s);
                        Some((
                            kernel::SolveStripe {
                                mass: &self.mass[d.clone()],
                                inv_mass: &self.inv_mass[d],
                                vel,
                                force,
                                correction,
                                r,
                                delta,
                                p,
                                q,
                            },
                            part,
                        ))
                    },
                ),
        );
        team.run(&|m| {
            for s in stripes.of_member(m, members) {
                let (st, part) = work.take(s);
                let out = f(st);
                part.partial[..K].copy_from_slice(&out);
            }
        });
        let mut total = [0.0; K];
        for part in per_stripe.iter() {
            for (t, p) in total.iter_mut().zip(&part.partial) {
                *t += p;
            }
        }
        total
    }
}

/// A pass over the pairs, colour by colour (the last colour first when
/// `reverse`): `pass(s, scratch, window)` for every stripe `s`, writing
/// `per_disk` through `window`. The stripes of one colour run at once when
/// the list is colourable; else one after the other on the leader, in the
/// same order (and so with the same bits).
fn colour_phases<T: Send>(
    team: &Team<'_>,
    stripes: &Stripes,
    reverse: bool,
    per_disk: &mut [T],
    per_stripe: &mut [StripeScratch],
    pass: &(dyn Fn(usize, &mut StripeScratch, &mut Window<'_, T>) + Sync),
) {
    let members = team.members();
    for c in 0..COLOURS {
        let colour = if reverse { COLOURS - 1 - c } else { c };
        if stripes.colourable() && members > 1 {
            let windows = stripes.windows(&mut *per_disk, colour);
            let scratch = Handout::new(per_stripe.iter_mut().map(Some));
            team.run(&|m| {
                for s in stripes.of_colour(colour, m, members) {
                    pass(s, scratch.take(s), &mut windows.take(s));
                }
            });
        } else {
            for s in stripes.of_colour(colour, 0, 1) {
                let mut all = Window::new(&mut *per_disk, 0, &mut [], 0);
                pass(s, &mut per_stripe[s], &mut all);
            }
        }
    }
}

/// Permutes `data` by `order` (afterwards position `k` holds what was at
/// `order[k]`), through `buffer` (as long as `data`; left holding the old
/// order). Copied back rather than swapped, so that every array keeps its
/// own allocation.
fn gather<T: Copy>(order: &[u32], data: &mut [T], buffer: &mut [T]) {
    for (b, &k) in buffer.iter_mut().zip(order) {
        *b = data[k as usize];
    }
    data.swap_with_slice(buffer);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{OverlapDamping, Particles};
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;
    use rheodisk_boundary::LeesEdwards;
    use rheodisk_potential::HarmonicAttractive;
    use std::collections::BTreeSet;

    /// 600 bidisperse disks at random positions (phi = 0.6), sheared at
    /// gammadot = 1e-2 from random velocities, 30 steps in: its memory
    /// order is far from the cell order. The step count starts at 1, so no
    /// step has re-sorted it yet.
    fn sheared(scheme: Scheme) -> Integrator<HarmonicAttractive, OverlapDamping, LeesEdwards> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let n = 600;
        let diameter: Vec<f64> = (0..n).map(|i| [1.0, 1.4][i % 2]).collect();
        let area: f64 = diameter
            .iter()
            .map(|d| 0.25 * std::f64::consts::PI * d * d)
            .sum();
        let l = (area / 0.6).sqrt();
        let pos = (0..n)
            .map(|_| Vec2::new(rng.random::<f64>() * l, rng.random::<f64>() * l))
            .collect();
        let mut particles = Particles::at_rest(pos, diameter);
        for v in &mut particles.vel {
            *v = Vec2::new(rng.random_range(-0.05..0.05), rng.random_range(-0.05..0.05));
        }
        let state = State {
            particles,
            force: Vec::new(),
            boundary: LeesEdwards::new(l, l, 1e-2).unwrap(),
            step: 1,
            time: 0.0,
        };
        let potential = HarmonicAttractive::new(2e-4).unwrap();
        let damping = OverlapDamping { b: 2.0 };
        let mut engine = Integrator::new(potential, damping, scheme, 0.1, 0.5, state).unwrap();
        for _ in 0..30 {
            engine.step(false).unwrap();
        }
        engine
    }

    /// The listed pairs (within the list's range), by the disks' ids.
    fn pairs_by_id<B: Boundary>(
        e: &Integrator<HarmonicAttractive, OverlapDamping, B>,
    ) -> BTreeSet<(u32, u32)> {
        let id = &e.state.particles.id;
        e.nlist
            .pairs()
            .map(|(i, j)| (id[i].min(id[j]), id[i].max(id[j])))
            .collect()
    }

    /// A batch of [`Integrator::run`] (where velocity Verlet hands each
    /// step's second half-kick to the next step's first pass) ends in the
    /// same bits as single steps, across a re-sort and with the last step
    /// observed, and leaves no half-kick pending.
    #[test]
    fn a_batch_gives_the_bits_of_single_steps() {
        for scheme in Scheme::ALL {
            let mut batch = sheared(scheme);
            batch.state.step = SORT_INTERVAL - 10;
            let mut single = batch.clone();
            batch.run(25, true).unwrap();
            for k in 0..25 {
                single.step(k == 24).unwrap();
            }
            assert!(!batch.pending_kick, "{scheme:?}: a half-kick left pending");
            assert!(batch.state == single.state, "{scheme:?}: other state");
            assert!(batch.sums == single.sums, "{scheme:?}: other pair sums");
            assert_eq!(batch.info, single.info, "{scheme:?}");
        }
    }

    #[test]
    fn a_re_sort_only_permutes_the_disks() {
        for scheme in Scheme::ALL {
            let mut e = sheared(scheme);
            // The list as the re-sort's rebuild would make it, in the old order.
            e.rebuild().unwrap();
            let (before, pairs) = (e.state.clone(), pairs_by_id(&e));
            e.sort().unwrap();
            let after = &e.state;
            assert_ne!(
                before.particles.id, after.particles.id,
                "{scheme:?}: no re-order"
            );
            let (b, a) = (&before.particles, &after.particles);
            let mut seen = vec![false; b.len()];
            for k in 0..a.len() {
                // The disk now at k was at `old`.
                let old = a.id[k] as usize;
                assert!(!seen[old], "{scheme:?}: disk {old} twice");
                seen[old] = true;
                assert_eq!(b.id[old], a.id[k]);
                let same = (
                    a.pos[k],
                    a.vel[k],
                    a.correction[k],
                    after.force[k],
                    a.diameter[k],
                    a.mass[k],
                ) == (
                    b.pos[old],
                    b.vel[old],
                    b.correction[old],
                    before.force[old],
                    b.diameter[old],
                    b.mass[old],
                );
                assert!(same, "{scheme:?}: disk {old} changed in the re-sort");
            }
            let listed = pairs_by_id(&e);
            assert!(listed == pairs, "{scheme:?}: other pairs after the re-sort");
            assert!(
                pairs.len() > before.particles.len(),
                "{scheme:?}: too few pairs"
            );
            // The re-sorted engine steps on.
            for _ in 0..5 {
                e.step(true).unwrap();
            }
        }
    }
}
