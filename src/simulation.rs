//! The pipeline builder and the running simulation.

use crate::{Error, Packing};
use rheodisk_boundary::{Boundary, Drive, DriveState, LeesEdwards, Motion, Periodic};
use rheodisk_integrate::Thermostat;
use rheodisk_integrate::fire::{self, FireInfo, FireParams};
use rheodisk_integrate::{
    IntegrateError, Integrator, OverlapDamping, PairDamping, Particles, Scheme, State, StepInfo,
};
use rheodisk_observe::{Observer, Snapshot};
use rheodisk_potential::{HarmonicAttractive, PairPotential};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::sync::Arc;

/// A running simulation behind one dynamic call per batch of steps: the
/// concrete potential, damping and box are fixed when it is built, and the
/// step under this trait is fully monomorphised.
pub trait Dynamics: Send {
    /// Advances `steps` steps, the last one gathering the pair sums at its
    /// end when `observe_last` (a batch: the integrator's threads stay up
    /// through it).
    fn run(&mut self, steps: u64, observe_last: bool) -> Result<(), IntegrateError>;
    /// The current state for observers (pair sums of the last observed step).
    fn snapshot(&self) -> Snapshot<'_>;
    /// The evolving state, serialised exactly (for checkpoints).
    fn state_json(&self) -> serde_json::Value;
    /// Work counters.
    fn info(&self) -> StepInfo;
    /// Pairs the pair passes evaluate now (the neighbour list's active
    /// pairs).
    fn active_pairs(&self) -> usize;
    /// Steps done.
    fn steps(&self) -> u64;
    /// Accumulated strain.
    fn strain(&self) -> f64;
    /// The disks.
    fn particles(&self) -> &Particles;
    /// What a drive may move in the box ([`Boundary::motion`]).
    fn motion(&self) -> Motion;
    /// The drive's state: the law the box (or the top wall) follows now.
    fn drive(&self) -> DriveState;
    /// Follows `drive` from the next step on, on any box that can follow it
    /// (see [`Integrator::set_drive`]): a no-op returning `false` when the
    /// box follows it already; a drive the box cannot follow is an error
    /// naming it.
    fn set_drive(&mut self, drive: Drive) -> Result<bool, IntegrateError>;
}

impl<P, D, B> Dynamics for Integrator<P, D, B>
where
    P: PairPotential + 'static,
    D: PairDamping + 'static,
    B: Boundary + Serialize + 'static,
{
    fn run(&mut self, steps: u64, observe_last: bool) -> Result<(), IntegrateError> {
        Integrator::run(self, steps, observe_last)
    }

    fn snapshot(&self) -> Snapshot<'_> {
        let s = self.state();
        let walls = s.drive.walls(&s.boundary);
        Snapshot {
            step: s.step,
            time: s.time,
            strain: s.boundary.strain(),
            shear_rate: s.boundary.shear_rate(),
            box_lengths: (s.boundary.lx(), s.boundary.ly()),
            flow_range: walls.map_or((0.0, s.boundary.ly()), |w| (w.bottom(), w.top())),
            walls,
            particles: &s.particles,
            force: &s.force,
            sums: self.pair_sums(),
            pairs: self,
            ledger: self.energy_ledger().copied(),
        }
    }

    fn state_json(&self) -> serde_json::Value {
        serde_json::to_value(self.state()).expect("the state serialises")
    }

    fn info(&self) -> StepInfo {
        Integrator::info(self)
    }

    fn active_pairs(&self) -> usize {
        self.neighbour_list().active_len()
    }

    fn steps(&self) -> u64 {
        self.state().step
    }

    fn strain(&self) -> f64 {
        self.state().boundary.strain()
    }

    fn particles(&self) -> &Particles {
        &self.state().particles
    }

    fn motion(&self) -> Motion {
        self.state().boundary.motion()
    }

    fn drive(&self) -> DriveState {
        *Integrator::drive(self)
    }

    fn set_drive(&mut self, drive: Drive) -> Result<bool, IntegrateError> {
        Integrator::set_drive(self, drive)
    }
}

/// A simulation: the dynamics plus the observers that sample it.
pub struct Simulation {
    dynamics: Box<dyn Dynamics>,
    observers: Vec<Box<dyn Observer>>,
    steps_per_sample: u64,
    shear_rate: f64,
    dt: f64,
    relaxation: Option<FireInfo>,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("steps", &self.dynamics.steps())
            .field("strain", &self.dynamics.strain())
            .field("steps_per_sample", &self.steps_per_sample)
            .finish()
    }
}

/// The default timestep, units `sqrt(m d_s^2 / eps)`. With the implicit
/// damping the steady-state stress, pressure and contact number at dt = 0.2
/// agree with dt = 0.05 as closely as those at dt = 0.1 do (17 state points,
/// phi = 0.75-1.0, u = 2e-4-5e-2, gammadot = 1e-4-1e-1, two seeds each), and
/// the closed energy balance is off by 0.8 % (0.2 % at dt = 0.1, 1.7 % at
/// 0.3: it grows as dt^2); per unit strain it costs 1.7 times less than
/// dt = 0.1 (docs/performance.md). Velocity Verlet needs dt <= m / 4b.
pub const DEFAULT_DT: f64 = 0.2;

impl Simulation {
    /// A builder with the reference study's defaults: `u = 2e-4`, `b = 2`,
    /// [`DEFAULT_DT`], implicit damping, skin
    /// [`rheodisk_neighbour::DEFAULT_SKIN`].
    pub fn builder() -> SimulationBuilder<HarmonicAttractive, OverlapDamping> {
        SimulationBuilder {
            packing: None,
            particles: None,
            potential: HarmonicAttractive::new(2e-4).expect("valid default"),
            damping: OverlapDamping { b: 2.0 },
            shear_rate: None,
            dt: DEFAULT_DT,
            scheme: Scheme::default(),
            skin: rheodisk_neighbour::DEFAULT_SKIN,
            active_skin: rheodisk_neighbour::DEFAULT_ACTIVE_SKIN,
            solve_tolerance: rheodisk_integrate::DEFAULT_SOLVE_TOLERANCE,
            threads: 1,
            relax: None,
            mass: 1.0,
            steps_per_sample: 100,
            observers: Vec::new(),
            state: None,
            boundary: AutoBoundary,
            drive: None,
            thermostat: None,
            energy_ledger: false,
        }
    }

    /// The dynamics.
    pub fn dynamics(&self) -> &dyn Dynamics {
        self.dynamics.as_ref()
    }

    /// The dynamics, to change the drive between steps.
    pub fn dynamics_mut(&mut self) -> &mut dyn Dynamics {
        self.dynamics.as_mut()
    }

    /// Steps between observations.
    pub fn steps_per_sample(&self) -> u64 {
        self.steps_per_sample
    }

    /// Imposed shear rate.
    pub fn shear_rate(&self) -> f64 {
        self.shear_rate
    }

    /// Timestep.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// What the FIRE relaxation reached, if one ran.
    pub fn relaxation(&self) -> Option<FireInfo> {
        self.relaxation
    }

    /// Advances `steps` steps, calling the observers (and then `on_sample`)
    /// after every step whose count is a multiple of the sampling interval.
    pub fn advance(
        &mut self,
        steps: u64,
        on_sample: &mut dyn FnMut(&Snapshot<'_>),
    ) -> Result<(), Error> {
        let mut left = steps;
        while left > 0 {
            // Up to and including the next observed step, in one batch.
            let to_sample = self.steps_per_sample - self.dynamics.steps() % self.steps_per_sample;
            let batch = to_sample.min(left);
            let observe = batch == to_sample;
            self.dynamics.run(batch, observe)?;
            left -= batch;
            if observe {
                let snap = self.dynamics.snapshot();
                for o in &mut self.observers {
                    o.observe(&snap);
                }
                on_sample(&snap);
            }
        }
        Ok(())
    }

    /// The rate the box is sheared at now: the Lees-Edwards rate, or
    /// between rough walls the wall rate `v_w / l_y`.
    pub fn drive_rate(&self) -> f64 {
        let s = self.dynamics.snapshot();
        s.walls.map_or(s.shear_rate, |w| w.wall_rate())
    }

    /// Advances by `strain` at the current [`drive_rate`](Self::drive_rate)
    /// (rounded to whole steps, at least one) without a callback. A box at
    /// rest (no rate: a periodic box, walls pulled by a force that have not
    /// moved yet) has no strain clock: advance it by steps.
    pub fn run_for_strain(&mut self, strain: f64) -> Result<(), Error> {
        let rate = self.drive_rate().abs();
        if !(strain.is_finite() && strain >= 0.0) {
            return Err(crate::config::ConfigError::out_of_range(
                "strain",
                strain,
                "finite and >= 0",
            )
            .into());
        }
        if !(rate.is_finite() && rate > 0.0) {
            return Err(crate::config::ConfigError::out_of_range(
                "strain",
                strain,
                format!(
                    "a box sheared at a rate (this one's is {rate:e}: advance it by steps instead)"
                ),
            )
            .into());
        }
        let steps = crate::config::steps_for(strain, rate, self.dt);
        self.advance(steps, &mut |_| {})
    }
}

/// Composes a [`Simulation`]: packing, potential, damping, boundary,
/// integration and observers. Validates the whole setup in [`build`](Self::build).
#[must_use]
pub struct SimulationBuilder<P, D, K = AutoBoundary> {
    packing: Option<Packing>,
    particles: Option<(Particles, (f64, f64))>,
    potential: P,
    damping: D,
    shear_rate: Option<f64>,
    dt: f64,
    scheme: Scheme,
    skin: f64,
    active_skin: f64,
    solve_tolerance: f64,
    threads: usize,
    relax: Option<FireParams>,
    mass: f64,
    steps_per_sample: u64,
    observers: Vec<Box<dyn Observer>>,
    state: Option<serde_json::Value>,
    boundary: K,
    drive: Option<Drive>,
    thermostat: Option<Arc<dyn Thermostat>>,
    energy_ledger: bool,
}

/// The box a builder makes unless given one: Lees-Edwards at
/// [`SimulationBuilder::shear_rate`], or without a rate a periodic box at
/// rest.
#[derive(Debug, Clone, Copy, Default)]
pub struct AutoBoundary;

/// A box given to [`SimulationBuilder::boundary`].
#[derive(Debug, Clone, Copy)]
pub struct GivenBoundary<B>(pub B);

/// How a builder gets its box: [`AutoBoundary`] or [`GivenBoundary`].
pub trait BoundaryChoice: Sized {
    /// Builds the simulation of `builder` with this box.
    fn build<P: PairPotential + 'static, D: PairDamping + 'static>(
        builder: SimulationBuilder<P, D, Self>,
    ) -> Result<Simulation, Error>;
}

impl BoundaryChoice for AutoBoundary {
    fn build<P: PairPotential + 'static, D: PairDamping + 'static>(
        b: SimulationBuilder<P, D, Self>,
    ) -> Result<Simulation, Error> {
        match b.shear_rate {
            Some(rate) => {
                b.finish(move |lx, ly, strain| LeesEdwards::at_strain(lx, ly, rate, strain))
            }
            None => b.finish(|lx, ly, _| Periodic::new(lx, ly)),
        }
    }
}

impl<B> BoundaryChoice for GivenBoundary<B>
where
    B: Boundary + Serialize + DeserializeOwned + 'static,
{
    fn build<P: PairPotential + 'static, D: PairDamping + 'static>(
        b: SimulationBuilder<P, D, Self>,
    ) -> Result<Simulation, Error> {
        let given = b.boundary.0;
        b.finish(move |lx, ly, _| {
            if lx.to_bits() != given.lx().to_bits() || ly.to_bits() != given.ly().to_bits() {
                return Err(rheodisk_boundary::BoundaryError::LengthMismatch {
                    lx,
                    ly,
                    box_lx: given.lx(),
                    box_ly: given.ly(),
                });
            }
            Ok(given)
        })
    }
}

impl<P: PairPotential + 'static, D: PairDamping + 'static, K: BoundaryChoice>
    SimulationBuilder<P, D, K>
{
    /// Start from a random packing.
    pub fn packing(mut self, packing: Packing) -> Self {
        self.packing = Some(packing);
        self
    }

    /// Start from given disks in a box of lengths `(L_x, L_y)`.
    pub fn particles(mut self, particles: Particles, box_lengths: (f64, f64)) -> Self {
        self.particles = Some((particles, box_lengths));
        self
    }

    /// The pair potential (any type implementing [`PairPotential`]).
    pub fn potential<Q: PairPotential + 'static>(self, potential: Q) -> SimulationBuilder<Q, D, K> {
        self.with(|_, d, k| (potential, d, k))
    }

    /// The pair damping.
    pub fn damping<E: PairDamping + 'static>(self, damping: E) -> SimulationBuilder<P, E, K> {
        self.with(|p, _, k| (p, damping, k))
    }

    /// The box, any type implementing [`Boundary`] (rough
    /// [`Walls`](rheodisk_boundary::Walls), or one written in user code):
    /// it replaces the Lees-Edwards or periodic box of
    /// [`shear_rate`](Self::shear_rate). Its lengths must be those of the
    /// [`particles`](Self::particles) (or the packing); a box with walls
    /// needs the disks' wall tags ([`Particles::wall`]).
    pub fn boundary<C>(self, boundary: C) -> SimulationBuilder<P, D, GivenBoundary<C>>
    where
        C: Boundary + Serialize + DeserializeOwned + 'static,
    {
        self.with(|p, d, _| (p, d, GivenBoundary(boundary)))
    }

    fn with<Q, E, L>(self, f: impl FnOnce(P, D, K) -> (Q, E, L)) -> SimulationBuilder<Q, E, L> {
        let (potential, damping, boundary) = f(self.potential, self.damping, self.boundary);
        SimulationBuilder {
            packing: self.packing,
            particles: self.particles,
            potential,
            damping,
            shear_rate: self.shear_rate,
            dt: self.dt,
            scheme: self.scheme,
            skin: self.skin,
            active_skin: self.active_skin,
            solve_tolerance: self.solve_tolerance,
            threads: self.threads,
            relax: self.relax,
            mass: self.mass,
            steps_per_sample: self.steps_per_sample,
            observers: self.observers,
            state: self.state,
            boundary,
            drive: self.drive,
            thermostat: self.thermostat,
            energy_ledger: self.energy_ledger,
        }
    }

    /// Lees-Edwards shear at rate `gammadot` (without it: a periodic box at rest).
    pub fn shear_rate(mut self, gammadot: f64) -> Self {
        self.shear_rate = Some(gammadot);
        self
    }

    /// The drive a fresh packing or given disks start with (default: the
    /// box's constant rate, between walls the walls at rest); a drive the
    /// box cannot follow is an error of [`build`](Self::build). A saved
    /// [`state`](Self::state) keeps its own drive.
    pub fn drive(mut self, drive: Drive) -> Self {
        self.drive = Some(drive);
        self
    }

    /// Timestep.
    pub fn dt(mut self, dt: f64) -> Self {
        self.dt = dt;
        self
    }

    /// Integration scheme.
    pub fn scheme(mut self, scheme: Scheme) -> Self {
        self.scheme = scheme;
        self
    }

    /// Neighbour-list skin.
    pub fn skin(mut self, skin: f64) -> Self {
        self.skin = skin;
        self
    }

    /// Thinnest skin of the list's active pairs (see
    /// [`Integrator::with_active_skin`]; capped at the skin).
    pub fn active_skin(mut self, active_skin: f64) -> Self {
        self.active_skin = active_skin;
        self
    }

    /// Threads the steps run on (default 1); the result is the same for
    /// any number, bit for bit.
    pub fn threads(mut self, threads: usize) -> Self {
        self.threads = threads;
        self
    }

    /// Relative tolerance of the implicit damping solve (see
    /// [`Integrator::with_solve_tolerance`]).
    pub fn solve_tolerance(mut self, tolerance: f64) -> Self {
        self.solve_tolerance = tolerance;
        self
    }

    /// A thermostat acting after every step (default none; see
    /// `rheodisk_integrate::thermostat`).
    pub fn thermostat(mut self, thermostat: Option<Arc<dyn Thermostat>>) -> Self {
        self.thermostat = thermostat;
        self
    }

    /// Integrates the work, the dissipation and the heat at every step
    /// (default off; see [`Integrator::with_energy_ledger`]): snapshots
    /// then carry the ledger, and samples its running totals.
    pub fn energy_ledger(mut self, on: bool) -> Self {
        self.energy_ledger = on;
        self
    }

    /// Relax the initial packing with FIRE.
    pub fn relax(mut self, params: Option<FireParams>) -> Self {
        self.relax = params;
        self
    }

    /// Mass of every disk (for packings).
    pub fn mass(mut self, mass: f64) -> Self {
        self.mass = mass;
        self
    }

    /// Observe every `steps` steps.
    pub fn sample_every_steps(mut self, steps: u64) -> Self {
        self.steps_per_sample = steps.max(1);
        self
    }

    /// Adds an observer.
    pub fn observe(mut self, observer: impl Observer + 'static) -> Self {
        self.observers.push(Box::new(observer));
        self
    }

    /// Continue from a serialised [`State`] (a checkpoint) instead of a packing.
    /// A [`shear_rate`](Self::shear_rate) that differs from the state's takes
    /// over from the state's strain on (a rate step); the stored forces, whose
    /// damping part depends on the rate, are then recomputed.
    /// A state written in an earlier layout (the drive inside the box) is
    /// read in the layout of now ([`crate::run::migrate_state`]).
    pub fn state(mut self, state: serde_json::Value) -> Self {
        self.state = Some(crate::checkpoint::migrate_state(state));
        self
    }

    /// Validates the setup and builds the simulation. The timestep is
    /// checked against the stability limit of the potential's stiffest
    /// contact, with the message a run file gets
    /// ([`crate::config::check_dt`]).
    pub fn build(self) -> Result<Simulation, Error> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(crate::config::ConfigError::out_of_range(
                "integrator.dt",
                self.dt,
                "finite and > 0",
            )
            .into());
        }
        K::build(self)
    }

    fn finish<B>(
        self,
        make_box: impl FnOnce(f64, f64, f64) -> Result<B, rheodisk_boundary::BoundaryError>,
    ) -> Result<Simulation, Error>
    where
        B: Boundary + Serialize + DeserializeOwned + 'static,
    {
        let mut relaxation = None;
        let state: State<B> = if let Some(json) = self.state {
            let mut state: State<B> = serde_json::from_value(json).map_err(|e| Error::Format {
                path: "checkpoint".into(),
                message: format!("state does not match this configuration: {e}"),
            })?;
            let rate = state.boundary.shear_rate();
            // A box whose rate evolves (an oscillation, stress control) keeps
            // its drive: the run's stages set the next one.
            let constant = state.drive.travel().is_none();
            if constant
                && self
                    .shear_rate
                    .is_some_and(|r| r.to_bits() != rate.to_bits())
            {
                let b = &state.boundary;
                state.boundary = make_box(b.lx(), b.ly(), b.strain())?;
                state.drive = DriveState::default();
                state.force.clear();
            }
            state
        } else {
            let (mut particles, (lx, ly)) = match (self.particles, self.packing) {
                (Some(given), _) => given,
                (None, Some(packing)) => {
                    packing.validate()?;
                    let mut p = packing.generate();
                    p.mass.iter_mut().for_each(|m| *m = self.mass);
                    (p, packing.box_lengths())
                }
                (None, None) => {
                    return Err(Error::Missing {
                        what: "packing or particles",
                    });
                }
            };
            let mut boundary = make_box(lx, ly, 0.0)?;
            if let Some(params) = self.relax {
                relaxation = Some(fire::minimise(
                    &mut particles,
                    &boundary,
                    &self.potential,
                    params,
                )?);
            }
            let drive = match self.drive {
                Some(d) => DriveState::new(d, &mut boundary)?,
                None => DriveState::default(),
            };
            State {
                particles,
                force: Vec::new(),
                boundary,
                drive,
                step: 0,
                time: 0.0,
                ledger: None,
            }
        };
        check_dt(self.dt, &self.potential, &state.particles)?;
        let shear_rate = state.boundary.shear_rate();
        let integrator = Integrator::new(
            self.potential,
            self.damping,
            self.scheme,
            self.dt,
            self.skin,
            state,
        )?
        .with_active_skin(self.active_skin)?
        .with_solve_tolerance(self.solve_tolerance)?
        .with_threads(self.threads)?
        .with_thermostat(self.thermostat)?
        .with_energy_ledger(self.energy_ledger);
        Ok(Simulation {
            dynamics: Box::new(integrator),
            observers: self.observers,
            steps_per_sample: self.steps_per_sample,
            shear_rate,
            dt: self.dt,
            relaxation,
        })
    }
}

/// The timestep checked against the stability limit of the potential's
/// stiffest contact between the lightest mobile disks of the smallest
/// diameter (the limit and the message of [`crate::config::check_dt`]). The
/// run file also checks the measured limit of velocity Verlet's damping
/// (`RunConfig::dt_limit_damping`), a bound with a margin that builder users
/// studying the scheme may go past.
fn check_dt<P: PairPotential>(dt: f64, potential: &P, particles: &Particles) -> Result<(), Error> {
    let mass = (0..particles.len())
        .filter(|&i| particles.is_mobile(i))
        .map(|i| particles.mass[i])
        .fold(f64::INFINITY, f64::min);
    let d = particles.min_diameter();
    crate::config::check_dt(
        dt,
        crate::config::contact_dt_limit(potential.stiffness(d), mass),
        None,
    )?;
    Ok(())
}
