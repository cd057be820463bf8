//! Neighbour-list bookkeeping: builds, refreshes of the active pairs, the
//! strain marks of their criteria, and the re-sort into cell order.

use super::{Integrator, Scheme};
#[cfg(doc)]
use crate::Particles;
use crate::{IntegrateError, PairDamping};
use rheodisk_boundary::Boundary;
use rheodisk_potential::PairPotential;

impl<P: PairPotential, D: PairDamping, B: Boundary> Integrator<P, D, B> {
    /// Builds the list (and with it the active pairs), its active skin
    /// paced by the last build.
    pub(super) fn rebuild(&mut self) -> Result<(), IntegrateError> {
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
    pub(super) fn refresh(&mut self) {
        let pot = self.potential;
        let p = &self.state.particles;
        self.nlist
            .refresh(&p.pos, &p.diameter, &self.state.boundary, |d| pot.range(d));
        self.assign_active();
    }

    /// The box's strain and strain travel now.
    fn strain_mark(&self) -> (f64, f64) {
        let b = &self.state.boundary;
        (b.strain(), self.state.drive.travel().unwrap_or(0.0))
    }

    /// The strains the list's rebuild and refresh criteria compare with the
    /// strain of the last build and refresh: the box strain when it grows
    /// monotonically (a constant rate); otherwise the strain at the mark
    /// plus the strain travel since, times `1 + skin / r_list`. A pair's
    /// separation changes by at most `sum |dgamma_k| |dy_k|`, at most
    /// `travel (r_list + 2 max|D|)`, through the streaming motion, and
    /// `2 max|D| < skin` before a rebuild, so this keeps the criterion's
    /// bound.
    pub(super) fn list_strains(&self) -> (f64, f64) {
        let b = &self.state.boundary;
        match self.state.drive.travel() {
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

    /// Re-sorts the disks into the neighbour list's cell order (for memory
    /// locality) and rebuilds the list. Permutes every per-disk array of the
    /// state together; [`Particles::id`] keeps each disk's identity. The
    /// force accumulator `acc` (zeroed before it is read again) and
    /// `inv_mass` (recomputed) serve as the buffers of the permutation, so
    /// it costs no memory and O(N) (following the permutation's cycles in
    /// place cost 10.7 ms at N = 1e4 after 2000 steps, against 2 ms for the
    /// build). `acc`, because it is the one vector buffer every scheme has.
    pub(super) fn sort(&mut self) -> Result<(), IntegrateError> {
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
        self.bodies.index(&self.state.particles.wall);
        self.rebuild()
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
