//! The run file made into a simulation: the potential, the damping and the
//! box it names, from a fresh packing (cut into a channel between rough
//! walls if it asks for walls) or from a saved state.

use crate::config::{BoundarySpec, DampingSpec, Drive, RunConfig};
use crate::{BoundaryChoice, Error, Simulation, SimulationBuilder};
use rheodisk_boundary::{Boundary, Periodic, WallDrive, Walls};
use rheodisk_integrate::fire;
use rheodisk_integrate::{
    FullRangeDamping, MOBILE, NoDamping, OverlapDamping, Particles, TOP_WALL,
};
use rheodisk_potential::{PairPotential, WithKernel};

impl RunConfig {
    /// Validates the configuration and builds its simulation, from a fresh
    /// packing (cut into a channel between rough walls if the boundary says
    /// so) or from a serialised state.
    pub fn simulation(&self, state: Option<serde_json::Value>) -> Result<Simulation, Error> {
        self.validate()?;
        let state = state.map(crate::checkpoint::migrate_state);
        struct Assemble<'a>(&'a RunConfig, Option<serde_json::Value>);
        impl WithKernel for Assemble<'_> {
            type Output = Result<Simulation, Error>;
            fn with<P: PairPotential + 'static>(self, kernel: P) -> Self::Output {
                self.0.with_box(kernel, self.1)
            }
        }
        self.potential.dispatch(Assemble(self, state))?
    }

    fn with_box<P: PairPotential + 'static>(
        &self,
        potential: P,
        state: Option<serde_json::Value>,
    ) -> Result<Simulation, Error> {
        let b = Simulation::builder()
            .potential(potential)
            .dt(self.integrator.dt)
            .scheme(self.integrator.scheme)
            .skin(self.integrator.skin)
            .active_skin(self.integrator.active_skin)
            .solve_tolerance(self.integrator.solve_tolerance)
            .threads(self.integrator.threads)
            .thermostat(self.thermostat.runtime(self.seed))
            .energy_ledger(self.run.energy_ledger)
            .mass(self.system.mass)
            .sample_every_steps(self.steps_per_sample());
        match (self.boundary, state) {
            (BoundarySpec::LeesEdwards, state) => {
                let mut b = b
                    .packing(self.packing())
                    .shear_rate(self.shear_rate)
                    .relax(self.relax);
                if let Some(s) = state {
                    b = b.state(s);
                }
                with_damping(b, self.damping)
            }
            (BoundarySpec::Walls { .. }, Some(state)) => {
                let walls: Walls = state
                    .get("boundary")
                    .cloned()
                    .and_then(|v| serde_json::from_value(v).ok())
                    .ok_or_else(|| Error::Format {
                        path: "checkpoint".into(),
                        message: "the state has no rough walls (boundary: Walls needs a state saved between walls)".into(),
                    })?;
                with_damping(b.boundary(walls).state(state), self.damping)
            }
            (BoundarySpec::Walls { thickness, .. }, None) => {
                let (particles, walls, drive) = self.channel(&potential, thickness)?;
                let lengths = (walls.lx(), walls.ly());
                with_damping(
                    b.particles(particles, lengths)
                        .boundary(walls)
                        .drive(rheodisk_boundary::Drive::Wall(drive)),
                    self.damping,
                )
            }
        }
    }

    /// The random packing, relaxed in its periodic box, cut into a channel
    /// between rough walls ([`crate::walls::cut_channel`]), and the first
    /// stage's drive of its top wall.
    fn channel<P: PairPotential>(
        &self,
        potential: &P,
        thickness: f64,
    ) -> Result<(Particles, Walls, WallDrive), Error> {
        let packing = self.packing();
        packing.validate()?;
        let mut particles = packing.generate();
        particles
            .mass
            .iter_mut()
            .for_each(|m| *m = self.system.mass);
        let (lx, h) = packing.box_lengths();
        if let Some(params) = self.relax {
            fire::minimise(&mut particles, &Periodic::new(lx, h)?, potential, params)?;
        }
        let gap = self.max_range() + self.integrator.skin + 1.0;
        let (particles, walls) =
            crate::walls::cut_channel(particles, (lx, h), thickness, self.max_range(), gap)?;
        let first = self.schedule()[0].drive;
        let drive = self.wall_drive(first, walls.lx(), &particles);
        let mut particles = particles;
        if let Drive::Rate(rate) = first {
            // Start from the steady profile of uniform shear rather than at
            // rest: the flow need not wait for momentum to diffuse in from
            // the wall.
            let (bottom, top) = (walls.bottom(), walls.top());
            for (i, (r, v)) in particles.pos.iter().zip(&mut particles.vel).enumerate() {
                v.x = match particles.wall[i] {
                    MOBILE => rate * (r.y - bottom),
                    TOP_WALL => rate * (top - bottom),
                    _ => 0.0,
                };
            }
        }
        Ok((particles, walls, drive))
    }

    /// The walls' drive for a stage in a box of length `lx`: rate, or the
    /// force `sigma0 L_x` on a top wall of mass `boundary.Walls.mass` (the
    /// mass of its disks by default).
    pub fn wall_drive(&self, drive: Drive, lx: f64, particles: &Particles) -> WallDrive {
        match drive {
            Drive::Rate(r) => WallDrive::Rate(r),
            // Walls do not oscillate (`validate` says so): at rest.
            Drive::Oscillatory { .. } => WallDrive::Rate(0.0),
            Drive::Stress(sigma0) => {
                let given = match self.boundary {
                    BoundarySpec::Walls { mass, .. } => mass,
                    BoundarySpec::LeesEdwards => None,
                };
                let mass = given.unwrap_or_else(|| {
                    particles
                        .wall
                        .iter()
                        .zip(&particles.mass)
                        .filter(|&(&w, _)| w == TOP_WALL)
                        .map(|(_, m)| m)
                        .sum()
                });
                WallDrive::Force {
                    force: sigma0 * lx,
                    mass,
                }
            }
        }
    }
}

fn with_damping<P, K>(
    b: SimulationBuilder<P, OverlapDamping, K>,
    spec: DampingSpec,
) -> Result<Simulation, Error>
where
    P: PairPotential + 'static,
    K: BoundaryChoice,
{
    match spec {
        DampingSpec::Overlap { b: c } => b.damping(OverlapDamping { b: c }).build(),
        DampingSpec::FullRange { b: c } => b.damping(FullRangeDamping { b: c }).build(),
        DampingSpec::None => b.damping(NoDamping).build(),
    }
}
