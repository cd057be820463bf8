//! The schemes' step: kick-drift, the pair pass, the damping sweep and the
//! second half-kick, the walls' part of a step, the thermostat's update, the
//! force evaluation, and the errors of a step that fails.

use super::{Integrator, SORT_INTERVAL, Scheme, StripeScratch};
use crate::forces::PairSums;
use crate::kernel;
use crate::stripes::{COLOURS, Stripes};
use crate::team::{Handout, Team, Window};
use crate::thermostat::ThermostatStep;
use crate::{IntegrateError, PairDamping};
use rheodisk_boundary::{Boundary, Feedback, Vec2};
use rheodisk_potential::PairPotential;

impl<P: PairPotential, D: PairDamping, B: Boundary> Integrator<P, D, B> {
    /// The thermostat's update at the end of a step; with `OBSERVE` its pair
    /// virial joins the dissipative virial of the step's pair sums. Returns
    /// the kinetic energy it added to the mobile disks when the energy
    /// ledger is open (0 otherwise, and without a thermostat).
    fn thermostat_step<const OBSERVE: bool>(&mut self) -> Result<f64, IntegrateError> {
        let Some(t) = self.thermostat.clone() else {
            return Ok(0.0);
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
        let ledger = self.state.ledger.is_some();
        let before = if ledger {
            self.state.particles.mobile_kinetic_energy()
        } else {
            0.0
        };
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
        self.thermostat_virial_xy = virial[2];
        if p.vel.iter().any(|c| !(c.x.is_finite() && c.y.is_finite())) {
            return Err(self.non_finite());
        }
        Ok(if ledger {
            self.state.particles.mobile_kinetic_energy() - before
        } else {
            0.0
        })
    }

    /// The power in and the dissipated power at the end of a step, from the
    /// step's pair sums (before the thermostat's): what a sample of the
    /// step shows as `power_in` and `dissipation`, but for the thermostat's
    /// pair virial, which the ledger counts as heat.
    pub(super) fn ledger_power_at(&self, sums: &PairSums) -> [f64; 2] {
        let b = &self.state.boundary;
        let power_in = match self.state.drive.walls(b) {
            Some(w) => {
                let [fb, ft] = w.force();
                -(fb.dot(&w.velocity(0)) + ft.dot(&w.velocity(1)))
            }
            None => {
                let kinetic = self.state.particles.mobile_kinetic_xy();
                let w = sums.virial_conservative[2] + sums.virial_dissipative[2];
                -(kinetic + w) * b.shear_rate()
            }
        };
        [power_in, sums.dissipation]
    }

    /// One step that needs the light sums of every step (the energy
    /// ledger, or a stress-controlled box): the step (observing when
    /// `observe`), then the ledger's trapezoid and the stress fed to the
    /// drive. The velocities end whole (no deferred half-kick): the kinetic
    /// stress needs them.
    pub(super) fn step_with_light_sums(
        &mut self,
        team: &Team<'_>,
        observe: bool,
    ) -> Result<(), IntegrateError> {
        let heat = if observe {
            self.step_with::<true, false>(team, false)?
        } else {
            self.step_with::<false, true>(team, false)?
        };
        let dt = self.dt;
        if self.state.ledger.is_some() {
            let power = self.ledger_power_at(&self.ledger_sums);
            if let Some(l) = &mut self.state.ledger {
                l.add_step(dt, power, heat);
            }
        }
        if self.state.drive.needs_stress() {
            // The stress of the step, the thermostat's pair virial included:
            // the full sums' bits, from the light ones.
            let mut sums = self.ledger_sums;
            if self.thermostat.is_some() {
                sums.virial_dissipative[2] += self.thermostat_virial_xy;
            }
            let sigma = self.stress_of(&sums);
            let s = &mut self.state;
            s.drive.feed(&mut s.boundary, dt, Feedback::Stress(sigma));
        }
        Ok(())
    }

    /// One step. With `OBSERVE`, the full pair sums go to `sums`; with
    /// `OBSERVE` or `LEDGER` (the energy ledger's light sums: the `xy`
    /// virials and the dissipated power), the step's sums before the
    /// thermostat's go to `ledger_sums`. Returns the thermostat's heat when
    /// the ledger is open.
    pub(super) fn step_with<const OBSERVE: bool, const LEDGER: bool>(
        &mut self,
        team: &Team<'_>,
        defer: bool,
    ) -> Result<f64, IntegrateError> {
        if self.state.step.is_multiple_of(SORT_INTERVAL) {
            self.sort()?;
        }
        let dt = self.dt;
        let h = 0.5 * dt;
        // The rate of the drift: the box's strain increment over the step
        // (the constant rate under steady shear).
        let rate = self.state.drive.drift_rate(&self.state.boundary, dt);
        let implicit = self.scheme == Scheme::ImplicitDamping;
        // First half-kick, drift and wrap, in peculiar velocities: the
        // lab-frame velocity is constant during the drift, so the peculiar
        // velocity changes by -gammadot (dy) x_hat as y moves by dy = c_y dt.
        self.move_walls_with_their_drive();
        let mut after = self.state.boundary;
        self.state.drive.advance(&mut after, dt);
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
            let sums = self.pair_pass::<OBSERVE, true, false, LEDGER>(team);
            let solved = self.solve(team, drift.norm);
            self.info.solver_iterations += solved.iterations as u64;
            if !solved.converged {
                return Err(IntegrateError::NotConverged {
                    step: self.state.step,
                    iterations: solved.iterations,
                    residual: solved.residual2.sqrt(),
                });
            }
            if LEDGER && !OBSERVE && !self.state.drive.needs_stress() {
                let [xy, power] = self.ledger_damping(team);
                self.ledger_sums = sums;
                self.ledger_sums.virial_dissipative[2] = xy;
                self.ledger_sums.dissipation = power;
            }
            // Observing, or controlling the stress (which needs the bits
            // of the full sums): the damped pairs' sums at the solved
            // velocities.
            if OBSERVE || (LEDGER && self.state.drive.needs_stress()) {
                let mut sums = sums;
                let p = &self.state.particles;
                sums.virial_dissipative = [0.0; 3];
                sums.dissipation = 0.0;
                for stripe in &self.per_stripe {
                    kernel::damping_sums(
                        &stripe.records[..stripe.count],
                        &p.pos,
                        &p.vel,
                        &self.state.boundary,
                        h,
                        &mut sums,
                    );
                }
                self.ledger_sums = sums;
                if OBSERVE {
                    self.sums = sums;
                }
            }
            if !solved.finite_check.is_finite() {
                return Err(self.non_finite());
            }
            self.end_wall_step(dt);
            self.thermostat_step::<OBSERVE>()
        } else {
            // Velocity Verlet: damping from the half-step velocities, then
            // the explicit second half-kick. Pairwise split: the
            // conservative force and the damped pairs, the second half-kick,
            // then the pairwise damping sweep.
            let split = self.scheme == Scheme::PairwiseSplit;
            let sums = if split {
                self.pair_pass::<OBSERVE, true, true, LEDGER>(team)
            } else {
                self.pair_pass::<OBSERVE, false, false, LEDGER>(team)
            };
            std::mem::swap(&mut self.state.force, &mut self.scratch.acc);
            if OBSERVE {
                self.sums = sums;
            }
            if OBSERVE || LEDGER {
                self.ledger_sums = sums;
            }
            self.end_wall_step(dt);
            if defer && !split && self.thermostat.is_none() {
                // The next kick-drift pass gives this half-kick; a force
                // that is not finite shows there as a step that is not.
                // (A thermostat acts after the half-kick: no deferral.)
                self.pending_kick = true;
                return Ok(0.0);
            }
            if !self.second_half_kick(team).is_finite() {
                return Err(self.non_finite());
            }
            if split {
                self.damping_sweep::<OBSERVE, LEDGER>(team);
            }
            self.thermostat_step::<OBSERVE>()
        }
    }

    /// Gives the top wall's disks the wall's velocity (the drive may have
    /// changed it): they drift with it, rigidly, in the kick-drift pass,
    /// where their zero inverse mass leaves the force out.
    fn move_walls_with_their_drive(&mut self) {
        if self.state.drive.walls(&self.state.boundary).is_none() {
            return;
        }
        let v = self.state.drive.top_wall_velocity();
        self.bodies.move_top(&mut self.state.particles.vel, v);
    }

    /// The end of a step between walls: the force of the mobile disks on
    /// each wall goes to the drive ([`Feedback::Walls`]), which records it
    /// and advances a wall pulled by a force; the top wall's disks take the
    /// new velocity.
    fn end_wall_step(&mut self, dt: f64) {
        if self.bodies.is_empty() {
            return;
        }
        let f = self.bodies.forces(&self.state.force);
        let s = &mut self.state;
        s.drive.feed(&mut s.boundary, dt, Feedback::Walls(f));
        self.move_walls_with_their_drive();
    }

    /// The explicit second half-kick `c += h F / m` with `state.force`,
    /// stripe by stripe; returns `sum |c| + |F|` (finite unless something
    /// is).
    pub(super) fn second_half_kick(&mut self, team: &Team<'_>) -> f64 {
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
    fn damping_sweep<const OBSERVE: bool, const LEDGER: bool>(&mut self, team: &Team<'_>) {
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
                let records = &part.relaxations[..part.count];
                part.partial = if OBSERVE || LEDGER {
                    kernel::damping_sweep::<B, true>(
                        records, reverse, vel, inv_mass, pos, boundary, dt,
                    )
                } else {
                    kernel::damping_sweep::<B, false>(
                        records, reverse, vel, inv_mass, pos, boundary, dt,
                    )
                };
            },
        );
        if OBSERVE || LEDGER {
            for part in &self.per_stripe {
                let [xx, yy, xy, power] = part.partial;
                let w = &mut self.ledger_sums.virial_dissipative;
                w[0] += xx;
                w[1] += yy;
                w[2] += xy;
                self.ledger_sums.dissipation += power;
            }
            if OBSERVE {
                self.sums = self.ledger_sums;
            }
        }
    }

    /// The energy ledger's dissipative `xy` virial and dissipated power of
    /// the implicit scheme's damped pairs at the solved velocities
    /// ([`kernel::ledger_damping_sums`]), stripe by stripe on the team
    /// (the records are only read), summed in stripe order.
    fn ledger_damping(&mut self, team: &Team<'_>) -> [f64; 2] {
        let members = team.members();
        let (stripes, arch, h) = (&self.stripes, self.arch, 0.5 * self.dt);
        let vel = &self.state.particles.vel;
        let work = Handout::new(self.per_stripe.iter_mut().map(Some));
        team.run(&|m| {
            for s in stripes.of_member(m, members) {
                let part = work.take(s);
                let (records, ledger) = (&part.records[..part.count], &part.ledger[..part.count]);
                let [xy, power] = arch.dispatch(
                    #[inline(always)]
                    || kernel::ledger_damping_sums(records, ledger, vel, h),
                );
                part.partial[..2].copy_from_slice(&[xy, power]);
            }
        });
        self.per_stripe.iter().fold([0.0; 2], |[xy, power], part| {
            [xy + part.partial[0], power + part.partial[1]]
        })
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
    fn pair_pass<
        const OBSERVE: bool,
        const COLLECT: bool,
        const SPLIT: bool,
        const LEDGER: bool,
    >(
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
                arch.dispatch(
                    kernel::PairPass::<P, D, B, OBSERVE, COLLECT, SPLIT, LEDGER> {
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
                        ledger: &mut part.ledger,
                        block: &mut part.block,
                    },
                );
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
        if OBSERVE || LEDGER {
            for part in &self.per_stripe {
                sums.accumulate(&part.sums);
            }
        }
        sums
    }

    /// Forces (conservative plus damping at the current velocities; the
    /// conservative force alone for the pairwise split) into `state.force`,
    /// and with `OBSERVE` the pair sums, at the current state.
    pub(super) fn evaluate<const OBSERVE: bool>(&mut self) {
        self.scratch.acc.iter_mut().for_each(|f| *f = Vec2::zeros());
        let split = self.scheme == Scheme::PairwiseSplit;
        let sums = Team::scope(1, |team| {
            if split {
                self.pair_pass::<OBSERVE, false, true, false>(team)
            } else {
                self.pair_pass::<OBSERVE, false, false, false>(team)
            }
        });
        std::mem::swap(&mut self.state.force, &mut self.scratch.acc);
        if OBSERVE {
            self.sums = sums;
        }
        // The walls record the force; a zero step leaves their drive be.
        self.end_wall_step(0.0);
    }

    /// The pair sums at the current state, from a pair pass into the
    /// scratch accumulator: the stored forces stay as they are.
    pub(super) fn sums_now(&mut self) -> PairSums {
        self.scratch.acc.iter_mut().for_each(|f| *f = Vec2::zeros());
        let split = self.scheme == Scheme::PairwiseSplit;
        Team::scope(1, |team| {
            if split {
                self.pair_pass::<true, false, true, false>(team)
            } else {
                self.pair_pass::<true, false, false, false>(team)
            }
        })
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

/// A pass over the pairs, colour by colour (the last colour first when
/// `reverse`): `pass(s, scratch, window)` for every stripe `s`, writing
/// `per_disk` through `window`. The stripes of one colour run at once when
/// the list is colourable; else one after the other on the leader, in the
/// same order (and so with the same bits).
pub(super) fn colour_phases<T: Send>(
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
