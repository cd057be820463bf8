//! Time stepping: velocity Verlet under Lees-Edwards shear.

use crate::forces::PairSums;
use crate::kernel::{Block, LedgerPair, Record, Relaxation, Scratch};
use crate::ledger::EnergyLedger;
use crate::stripes::Stripes;
use crate::team::Team;
use crate::thermostat::{Thermostat, ThermostatPair, ThermostatSetup};
use crate::{IntegrateError, PairDamping, Particles};
use rheodisk_boundary::{Boundary, Drive, DriveState, Motion, Vec2};
use rheodisk_neighbour::NeighbourList;
use rheodisk_potential::PairPotential;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

mod bodies;
mod list;
mod solve;
mod step;

use bodies::WallBodies;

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
    /// The drive's evolving state: how the box (or the top wall) moves in
    /// time (not written for the box's constant rate).
    #[serde(default, skip_serializing_if = "DriveState::is_constant_rate")]
    pub drive: DriveState,
    /// Steps done.
    pub step: u64,
    /// Time simulated.
    pub time: f64,
    /// The energy ledger, when open ([`Integrator::with_energy_ledger`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ledger: Option<EnergyLedger>,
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

/// What one stripe keeps between the phases of a step.
#[derive(Debug, Clone, Default)]
struct StripeScratch {
    /// Damped pairs of the last pair pass (the first `count`), for the
    /// implicit solve or (pairwise split) for the damping sweep.
    records: Vec<Record>,
    relaxations: Vec<Relaxation>,
    /// With the energy ledger, the implicit scheme's records' ledger data.
    ledger: Vec<LedgerPair>,
    count: usize,
    /// The pair pass's block scratch.
    block: Box<Block>,
    /// Pair sums of the last observing pair pass.
    sums: PairSums,
    /// Partial sums of the last vector phase.
    partial: [f64; 4],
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
    /// The box's strain and strain travel ([`DriveState::travel`]) at
    /// the last list build and at the last refresh of its active pairs: under
    /// a drive whose strain is not monotone the list criteria measure the
    /// strain since then by the travel ([`Integrator::list_strains`]).
    strain_marks: [(f64, f64); 2],
    sums: PairSums,
    /// The last step's sums before the thermostat's, for the energy ledger
    /// (the light sums of [`step::Integrator::step_with`] between
    /// observations).
    ledger_sums: PairSums,
    /// The `xy` virial of the last thermostat update's pair impulses.
    thermostat_virial_xy: f64,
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
    /// Between rough walls: the walls' disks.
    bodies: WallBodies,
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
        state.drive.check(&state.boundary)?;
        let walls = matches!(state.boundary.motion(), Motion::Walls { .. });
        let tagged = p.wall.iter().any(|&w| w != crate::MOBILE);
        if walls && p.wall.len() != n {
            return Err(IntegrateError::BadState {
                what: "a box with walls needs a wall tag for every disk",
            });
        }
        if !walls && tagged {
            return Err(IntegrateError::BadState {
                what: "wall disks in a box without walls",
            });
        }
        if walls && scheme == Scheme::PairwiseSplit {
            return Err(IntegrateError::BadSetting {
                name: "integrator.scheme",
                value: f64::NAN,
                allowed: "ImplicitDamping or VelocityVerlet between walls (the pairwise split's damping impulses do not enter the force on the walls)",
            });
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
            ledger_sums: PairSums::default(),
            thermostat_virial_xy: 0.0,
            info: StepInfo::default(),
            stripes: Stripes::new(n),
            per_stripe: Vec::new(),
            threads: 1,
            scratch: Scratch::default(),
            step_limit,
            arch: pulp::Arch::new(),
            pending_kick: false,
            bodies: WallBodies::default(),
            thermostat: None,
            thermostat_pairs: Vec::new(),
        };
        me.bodies.index(&me.state.particles.wall);
        if walls {
            let drive = &me.state.drive;
            me.bodies
                .start(&mut me.state.particles, |side| drive.wall_velocity(side));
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
                walls: matches!(self.state.boundary.motion(), Motion::Walls { .. }),
                min_range: self.potential.range(p.min_diameter()),
            })?;
        }
        self.thermostat = thermostat;
        Ok(self)
    }

    /// With `on`, opens the energy ledger ([`EnergyLedger`]) unless the
    /// state carries one already (a resumed checkpoint), which then goes on;
    /// without, closes any the state carries. With the ledger, every step
    /// adds its work, dissipation and heat, for about an eighth of the cost
    /// of an unobserved step (docs/energy-ledger.md); the trajectory is the
    /// same, bit for bit.
    ///
    /// The first trapezoid starts from the pair sums of construction (a
    /// fresh state) or, for a state that came with forces but without a
    /// ledger, from a pair pass at that state which leaves the stored
    /// forces be.
    pub fn with_energy_ledger(mut self, on: bool) -> Self {
        if !on {
            self.state.ledger = None;
        } else if self.state.ledger.is_none() {
            let sums = if self.sums == PairSums::default() {
                self.sums_now()
            } else {
                self.sums
            };
            let power = self.ledger_power_at(&sums);
            self.state.ledger = Some(EnergyLedger::open(power));
        }
        self
    }

    /// The energy ledger, when open.
    pub fn energy_ledger(&self) -> Option<&EnergyLedger> {
        self.state.ledger.as_ref()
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

    /// The rough walls at this instant (`None` without walls).
    pub fn walls(&self) -> Option<rheodisk_boundary::WallState> {
        self.state.drive.walls(&self.state.boundary)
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
        if self.state.drive.needs_stress() || self.state.ledger.is_some() {
            // The controlled rate needs the stress of every step, the
            // ledger its power and dissipation.
            self.step_with_light_sums(team, observe)
        } else if observe {
            self.step_with::<true, false>(team, defer).map(drop)
        } else {
            self.step_with::<false, false>(team, defer).map(drop)
        }
    }

    /// The shear stress `sigma = -P_xy` of the last observed step: the
    /// kinetic part in peculiar velocities plus the conservative and
    /// dissipative pair virials, over the box area (the same sum as
    /// `rheodisk_observe::Sample`'s `sigma`).
    pub fn shear_stress(&self) -> f64 {
        self.stress_of(&self.sums)
    }

    /// The shear stress of the current velocities and the pair sums `sums`.
    fn stress_of(&self, sums: &PairSums) -> f64 {
        let p = &self.state.particles;
        let kinetic: f64 = p
            .vel
            .iter()
            .zip(&p.mass)
            .enumerate()
            .filter(|&(i, _)| p.is_mobile(i))
            .map(|(_, (c, m))| m * c.x * c.y)
            .sum();
        let w = sums.virial_conservative[2] + sums.virial_dissipative[2];
        -(kinetic + w) / self.state.boundary.area()
    }

    /// Follows `drive` from the next step on ([`DriveState::set`]), on any
    /// box that can follow it: a drive the box cannot follow (a wall drive
    /// on a Lees-Edwards box) is refused by name. The drive it follows
    /// already ([`DriveState::follows`]) changes nothing, so that a stage
    /// resumed from a checkpoint goes on where it stopped; returns whether
    /// the drive changed. A new law for the box rebuilds the neighbour list,
    /// whose strain bookkeeping depends on the law, and the stored forces,
    /// whose damping part depends on the rate; a new wall drive moves the
    /// top wall's disks from the next step on.
    pub fn set_drive(&mut self, drive: Drive) -> Result<bool, IntegrateError> {
        if self.state.drive.follows(&drive, &self.state.boundary) {
            return Ok(false);
        }
        self.state.drive.set(drive, &mut self.state.boundary)?;
        if !matches!(drive, Drive::Wall(_)) {
            self.rebuild()?;
            self.evaluate::<true>();
        }
        Ok(true)
    }

    /// The drive's state.
    pub fn drive(&self) -> &DriveState {
        &self.state.drive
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
            drive: DriveState::default(),
            step: 1,
            time: 0.0,
            ledger: None,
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
