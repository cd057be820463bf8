//! The implicit damping solve: preconditioned conjugate gradients over the
//! damped pairs, its vector phases stripe by stripe.

use super::step::colour_phases;
use super::{Integrator, StripeScratch};
use crate::PairDamping;
use crate::kernel;
use crate::stripes::Stripes;
use crate::team::{Handout, Team};
use rheodisk_boundary::{Boundary, Vec2};
use rheodisk_potential::PairPotential;

/// Iteration limit of the implicit damping solve.
const SOLVE_MAX_ITERATIONS: usize = 200;

/// The outcome of a solve.
pub(super) struct Solved {
    pub(super) iterations: usize,
    /// `|r|^2 / (m scale)` at exit.
    pub(super) residual2: f64,
    pub(super) converged: bool,
    /// `sum |c| + |F|` over the result: finite unless something is.
    pub(super) finite_check: f64,
}

impl<P: PairPotential, D: PairDamping, B: Boundary> Integrator<P, D, B> {
    /// The implicit damping solve (see [`kernel::SolveStripe`]), its vector
    /// phases stripe by stripe, its damping products colour by colour.
    /// `scale` is `sum m |g|^2`; the solve stops when
    /// `|r|^2 / m <= tol^2 scale`: the velocity is then right to `tol`
    /// relative, in the kinetic-energy norm.
    pub(super) fn solve(&mut self, team: &Team<'_>, scale: f64) -> Solved {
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
