//! Cell + Verlet neighbour list with a skin, correct at any Lees-Edwards strain.
//!
//! The list holds every pair `(i, j)`, `i < j`, whose minimum-image distance
//! was below `cutoff(d_ij) + skin` at the last build, stored once (a half
//! list, Newton's third law) and sorted by `i` then `j`. Because of that
//! order, force sums do not depend on *when* the list was built: pairs
//! beyond the cutoff add exact zeros. That makes a resumed run reproduce an
//! uninterrupted one bit for bit.
//!
//! Cells are square-ish bins of side at least the list range. Under shear
//! the rows above and below are searched at `x` shifted by the image offset,
//! per particle, so no pair is lost at any strain or across the wrap of the
//! offset. When the box has fewer than three cells along an axis the build
//! falls back to an all-pairs search.
//!
//! Rebuild on need: with peculiar displacements `D_i` since the build and
//! strain `dg` since then, a pair's separation changed by at most
//! `|D_i| + |D_j| + |dg| r_list`; [`NeighbourList::must_rebuild`] asks for a
//! rebuild when `2 max|D| + |dg| r_list` reaches the skin.
//!
//! Two levels: the cell search stores the *candidates* (within
//! `cutoff + skin`), and [`NeighbourList::refresh`] keeps of them the
//! *active* pairs, within `cutoff + active_skin` (a thinner skin), in the
//! same order. The pair passes run over the active pairs only: at a low
//! rate most candidates sit in the thick skin, and a refresh (one pass over
//! the candidates) is far cheaper than a cell search.
//! [`NeighbourList::must_refresh`] is the same criterion with the active
//! skin and the displacements since the refresh.

#![warn(missing_docs)]

use rheodisk_boundary::{Boundary, Vec2};

/// The list cannot be built for this box.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NeighbourError {
    /// The list range must be below half of the shorter box length for the
    /// minimum image to be unique.
    #[error(
        "box too small: list range {list_range:.4} (largest cutoff + skin) must be below half the shorter box length {half_box:.4}; use more particles or a smaller skin"
    )]
    BoxTooSmall {
        /// Largest cutoff plus skin.
        list_range: f64,
        /// Half of `min(L_x, L_y)`.
        half_box: f64,
    },
    /// The skin must be finite and positive.
    #[error("skin = {skin}: must be finite and > 0")]
    BadSkin {
        /// The value given.
        skin: f64,
    },
    /// The active skin must be positive and at most the skin.
    #[error("active_skin = {active_skin}: must be finite, > 0 and <= skin = {skin}")]
    BadActiveSkin {
        /// The value given.
        active_skin: f64,
        /// The list's skin.
        skin: f64,
    },
}

/// The skin of the candidates by default (units of the small diameter).
/// The pair passes evaluate only the active pairs, so a thicker candidate
/// skin costs little at low rates (26.8 / 26.9 ns a step at 0.3 / 0.5,
/// gammadot = 1e-4) and saves list builds at high rates (65.8 -> 61.1 ns at
/// gammadot = 1e-2, dt = 0.2; docs/performance.md).
pub const DEFAULT_SKIN: f64 = 0.5;

/// The cells of [`NeighbourList::cell_order`] are at least the largest
/// cutoff plus this wide (the list range of the skin 0.3 that was the
/// default before the active pairs, so runs made then keep their order).
const SORT_MARGIN: f64 = 0.3;

/// The thinnest active skin by default, unless the skin is thinner (then
/// the skin): at phi = 0.82, u = 2e-4 it keeps 2.0 pairs a disk of the 2.6
/// candidates of a skin of 0.3 (see docs/performance.md).
pub const DEFAULT_ACTIVE_SKIN: f64 = 0.02;

/// Fewest steps between refreshes that [`NeighbourList::pace`] aims at: a
/// refresh costs about as much as a pair pass over the candidates, so
/// refreshing more often than every few steps costs more than the
/// dropped pairs save.
pub const REFRESH_STEPS: f64 = 20.0;

/// Verlet half list in compressed-row form, plus the cell grid used to build it.
#[derive(Debug, Clone, Default)]
pub struct NeighbourList {
    skin: f64,
    /// The active skin now (see [`NeighbourList::pace`]) and the thinnest
    /// allowed.
    active_skin: f64,
    min_active_skin: f64,
    max_cutoff: f64,
    /// `starts[i]..starts[i+1]` indexes the candidates `j > i` of `i`.
    starts: Vec<u32>,
    neighbours: Vec<u32>,
    /// The active pairs, flattened: pair `k` is
    /// `(active_owners[k], active_neighbours[k])`, so a pair loop needs no
    /// nested loop.
    active_owners: Vec<u32>,
    active_neighbours: Vec<u32>,
    // cell grid scratch (see `Grid`)
    cell_starts: Vec<u32>,
    cell_members: Vec<u32>,
    strain_at_build: f64,
    strain_at_refresh: f64,
    builds: u64,
    refreshes: u64,
}

impl NeighbourList {
    /// An empty list for pairs up to `max_cutoff` (largest interaction range
    /// of any pair type) plus `skin`.
    pub fn new(max_cutoff: f64, skin: f64) -> Result<Self, NeighbourError> {
        if !(skin.is_finite() && skin > 0.0) {
            return Err(NeighbourError::BadSkin { skin });
        }
        Ok(Self {
            skin,
            active_skin: skin.min(DEFAULT_ACTIVE_SKIN),
            min_active_skin: skin.min(DEFAULT_ACTIVE_SKIN),
            max_cutoff,
            ..Self::default()
        })
    }

    /// Sets the thinnest active skin (default the smaller of
    /// [`DEFAULT_ACTIVE_SKIN`] and the skin), and the active skin to it; it
    /// takes effect at the next refresh. `active_skin = skin` makes every
    /// candidate active.
    pub fn set_active_skin(&mut self, active_skin: f64) -> Result<(), NeighbourError> {
        if !(active_skin.is_finite() && active_skin > 0.0 && active_skin <= self.skin) {
            return Err(NeighbourError::BadActiveSkin {
                active_skin,
                skin: self.skin,
            });
        }
        self.active_skin = active_skin;
        self.min_active_skin = active_skin;
        Ok(())
    }

    /// Chooses the active skin for the next build from the pace at which
    /// the last build used up its skin: `steps` since it, with
    /// `max_displacement` and the `strain` now as in
    /// [`NeighbourList::must_rebuild`]. The active skin is what that pace
    /// uses up in [`REFRESH_STEPS`] steps, at least the thinnest allowed;
    /// past half the skin, the whole skin (at high rates every candidate is
    /// active and nothing is refreshed between builds).
    pub fn pace(&mut self, steps: u64, max_displacement: f64, strain: f64) {
        let used = self.skin_used(max_displacement, strain - self.strain_at_build);
        let wanted = REFRESH_STEPS * used / steps.max(1) as f64;
        self.active_skin = if wanted > 0.5 * self.skin {
            self.skin
        } else {
            wanted.max(self.min_active_skin)
        };
    }

    /// The skin of the candidates.
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// The skin of the active pairs.
    pub fn active_skin(&self) -> f64 {
        self.active_skin
    }

    /// Largest list range, `max_cutoff + skin`.
    pub fn list_range(&self) -> f64 {
        self.max_cutoff + self.skin
    }

    /// Number of builds (cell searches) so far.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// Number of refreshes of the active pairs so far, builds included.
    pub fn refreshes(&self) -> u64 {
        self.refreshes
    }

    /// Number of candidate pairs.
    pub fn len(&self) -> usize {
        self.neighbours.len()
    }

    /// True when no candidate pair is stored.
    pub fn is_empty(&self) -> bool {
        self.neighbours.is_empty()
    }

    /// Number of active pairs.
    pub fn active_len(&self) -> usize {
        self.active_neighbours.len()
    }

    /// Candidates `j > i` of particle `i`, ascending.
    #[inline(always)]
    pub fn neighbours_of(&self, i: usize) -> &[u32] {
        &self.neighbours[self.starts[i] as usize..self.starts[i + 1] as usize]
    }

    /// Number of particles the list was built for.
    pub fn particles(&self) -> usize {
        self.starts.len().saturating_sub(1)
    }

    /// The active pairs flattened: pair `k` is `(owners[k], neighbours[k])`,
    /// in list order (`i` ascending, then `j` ascending).
    #[inline]
    pub fn active(&self) -> (&[u32], &[u32]) {
        (&self.active_owners, &self.active_neighbours)
    }

    /// All candidate pairs `(i, j)` in list order.
    pub fn pairs(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        (0..self.particles())
            .flat_map(move |i| self.neighbours_of(i).iter().map(move |&j| (i, j as usize)))
    }

    /// All active pairs `(i, j)` in list order.
    pub fn active_pairs(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.active_owners
            .iter()
            .zip(&self.active_neighbours)
            .map(|(&i, &j)| (i as usize, j as usize))
    }

    /// Checks the box against the list range.
    pub fn check_box<B: Boundary>(&self, boundary: &B) -> Result<(), NeighbourError> {
        let half_box = 0.5 * boundary.lx().min(boundary.ly());
        if self.list_range() >= half_box {
            return Err(NeighbourError::BoxTooSmall {
                list_range: self.list_range(),
                half_box,
            });
        }
        Ok(())
    }

    /// True when particles may have moved far enough that a pair within its
    /// cutoff could be missing: `2 max|D| + |strain - strain_at_build| r_list >= skin`.
    /// `max_displacement` is the largest peculiar displacement since the build.
    #[inline]
    pub fn must_rebuild(&self, max_displacement: f64, strain: f64) -> bool {
        self.skin_used(max_displacement, strain - self.strain_at_build) >= self.skin
    }

    /// The same for the active pairs: `2 max|D| + |strain -
    /// strain_at_refresh| r_list >= active_skin`, with `max_displacement`
    /// the largest peculiar displacement since the refresh.
    #[inline]
    pub fn must_refresh(&self, max_displacement: f64, strain: f64) -> bool {
        self.skin_used(max_displacement, strain - self.strain_at_refresh) >= self.active_skin
    }

    /// How much a pair's separation may have shrunk, `2 max|D| + |dg| r_list`,
    /// after peculiar displacements up to `max_displacement` and a strain
    /// `dg`.
    #[inline]
    fn skin_used(&self, max_displacement: f64, dg: f64) -> f64 {
        2.0 * max_displacement + dg.abs() * self.list_range()
    }

    /// Rebuilds the list. `cutoff(d_ij)` is the interaction range of a pair of
    /// contact distance `d_ij` (at most `max_cutoff`); pairs closer than
    /// `cutoff + skin` are stored, and refreshed ([`NeighbourList::refresh`]).
    /// Positions must be wrapped into the box.
    pub fn build<B: Boundary>(
        &mut self,
        positions: &[Vec2],
        diameters: &[f64],
        boundary: &B,
        cutoff: impl Fn(f64) -> f64,
    ) -> Result<(), NeighbourError> {
        self.build_where(positions, diameters, boundary, cutoff, |_, _| true)
    }

    /// [`build`](Self::build) without the pairs of two frozen particles
    /// (`frozen[i] != 0`, as the disks of a rough wall, which never move
    /// relative to each other): their forces would cancel within the wall
    /// and add only cost, energy and contacts that are not the packing's.
    pub fn build_excluding_frozen<B: Boundary>(
        &mut self,
        positions: &[Vec2],
        diameters: &[f64],
        boundary: &B,
        cutoff: impl Fn(f64) -> f64,
        frozen: &[u8],
    ) -> Result<(), NeighbourError> {
        assert_eq!(frozen.len(), positions.len(), "one tag per particle");
        self.build_where(positions, diameters, boundary, cutoff, |i, j| {
            (frozen[i] == 0) | (frozen[j] == 0)
        })
    }

    /// The build, keeping only the pairs that `keep` accepts.
    fn build_where<B: Boundary>(
        &mut self,
        positions: &[Vec2],
        diameters: &[f64],
        boundary: &B,
        cutoff: impl Fn(f64) -> f64,
        keep: impl Fn(usize, usize) -> bool,
    ) -> Result<(), NeighbourError> {
        self.check_box(boundary)?;
        let n = positions.len();
        let rl = self.list_range();
        self.starts.clear();
        self.neighbours.clear();
        self.starts.reserve(n + 1);
        self.starts.push(0);
        let skin = self.skin;
        let accept = |i: usize, j: usize| {
            let d_ij = 0.5 * (diameters[i] + diameters[j]);
            let r = cutoff(d_ij) + skin;
            (boundary
                .min_image(positions[i] - positions[j])
                .norm_squared()
                < r * r)
                & keep(i, j)
        };
        if let Some(grid) = Grid::new(boundary, rl, n) {
            self.bin(positions, &grid);
            let (ncx, ncy) = (grid.ncx, grid.ncy);
            let wx = boundary.lx() / ncx as f64;
            let offset = boundary.offset();
            for i in 0..n {
                let first = self.neighbours.len();
                let p = positions[i];
                let cy = grid.cell(p) / ncx;
                for dy in [-1i64, 0, 1] {
                    let row = cy as i64 + dy;
                    // The image above is shifted by +offset: its members sit at
                    // x_j + offset, so search around x_i - offset (and the
                    // converse below).
                    let shift = if row >= ncy as i64 {
                        -offset
                    } else if row < 0 {
                        offset
                    } else {
                        0.0
                    };
                    let row = row.rem_euclid(ncy as i64) as usize;
                    let x = p.x + shift;
                    let c_lo = ((x - rl) / wx).floor() as i64;
                    let c_hi = ((x + rl) / wx).floor() as i64;
                    // Cells are stored row by row, so the columns c_lo..=c_hi
                    // of a row are one run of members, or two where the
                    // columns wrap around the box.
                    for (a, b) in column_runs(c_lo, c_hi, ncx) {
                        let lo = self.cell_starts[row * ncx + a] as usize;
                        let hi = self.cell_starts[row * ncx + b + 1] as usize;
                        self.keep_accepted(i, lo..hi, &accept);
                    }
                }
                self.neighbours[first..].sort_unstable();
                self.starts.push(self.neighbours.len() as u32);
            }
        } else {
            for i in 0..n {
                for j in i + 1..n {
                    if accept(i, j) {
                        self.neighbours.push(j as u32);
                    }
                }
                self.starts.push(self.neighbours.len() as u32);
            }
        }
        self.strain_at_build = boundary.strain();
        self.builds += 1;
        self.refresh(positions, diameters, boundary, cutoff);
        Ok(())
    }

    /// Keeps as active the candidates closer than `cutoff + active_skin`, in
    /// list order. The same positions, diameters and box as a build.
    pub fn refresh<B: Boundary>(
        &mut self,
        positions: &[Vec2],
        diameters: &[f64],
        boundary: &B,
        cutoff: impl Fn(f64) -> f64,
    ) {
        let skin = self.active_skin;
        let n = self.particles();
        let (positions, diameters) = (&positions[..n], &diameters[..n]);
        let (owners, active) = (&mut self.active_owners, &mut self.active_neighbours);
        // Every candidate is written and the count advances by the mask (no
        // branch on the distance), into buffers as long as their capacity;
        // they grow by an eighth past the largest count seen, not by
        // doubling (memory per disk is a target).
        owners.resize(owners.capacity(), 0);
        active.resize(active.capacity(), 0);
        let mut kept = 0;
        for i in 0..n {
            let (pi, di) = (positions[i], diameters[i]);
            let run = &self.neighbours[self.starts[i] as usize..self.starts[i + 1] as usize];
            if kept + run.len() > active.len() {
                let want = kept + run.len();
                let len = want + want / 8 + 64;
                for v in [&mut *owners, &mut *active] {
                    v.reserve_exact(len - v.len());
                    v.resize(len, 0);
                }
            }
            let (own, act) = (
                &mut owners[kept..kept + run.len()],
                &mut active[kept..kept + run.len()],
            );
            let mut k = 0;
            for &j in run {
                let r = cutoff(0.5 * (di + diameters[j as usize])) + skin;
                let d = boundary.min_image(pi - positions[j as usize]);
                own[k] = i as u32;
                act[k] = j;
                k += usize::from(d.norm_squared() < r * r);
            }
            kept += k;
        }
        self.active_owners.truncate(kept);
        self.active_neighbours.truncate(kept);
        self.strain_at_refresh = boundary.strain();
        self.refreshes += 1;
    }

    /// The particles in cell order: cells row by row (`y`, then `x`), by
    /// index within a cell. Reordering the particles so makes a pair loop
    /// walk memory almost in order. The cells are at least
    /// `max_cutoff + SORT_MARGIN` wide whatever the skin, so that the order,
    /// and with it the rounding of every sum, does not depend on the skin.
    /// `None` when the box has fewer than three such cells along an axis.
    pub fn cell_order<B: Boundary>(&mut self, positions: &[Vec2], boundary: &B) -> Option<&[u32]> {
        let grid = Grid::new(boundary, self.max_cutoff + SORT_MARGIN, positions.len())?;
        self.bin(positions, &grid);
        Some(&self.cell_members)
    }

    /// Appends to `neighbours` the members `j` of `cell_members[run]` with
    /// `j > i` (by index) and `accept(i, j)`, without a branch on either:
    /// every candidate is written and the count advances by the mask (a run
    /// holds a few disks, and a mispredicted branch costs more than the
    /// test).
    #[inline(always)]
    fn keep_accepted(
        &mut self,
        i: usize,
        run: std::ops::Range<usize>,
        accept: &impl Fn(usize, usize) -> bool,
    ) {
        let base = self.neighbours.len();
        let members = &self.cell_members[run];
        self.neighbours.resize(base + members.len(), 0);
        let out = &mut self.neighbours[base..];
        let mut kept = 0;
        for &j in members {
            out[kept] = j;
            let j = j as usize;
            kept += usize::from((j > i) & accept(i, j));
        }
        self.neighbours.truncate(base + kept);
    }

    /// Counting sort of particles into cells.
    fn bin(&mut self, positions: &[Vec2], grid: &Grid) {
        let ncell = grid.ncx * grid.ncy;
        self.cell_starts.clear();
        self.cell_starts.resize(ncell + 1, 0);
        for &p in positions {
            self.cell_starts[grid.cell(p) + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_starts[c + 1] += self.cell_starts[c];
        }
        self.cell_members.clear();
        self.cell_members.resize(positions.len(), 0);
        // Fill each cell from its end, walking particles backwards, so members
        // end up ascending and `cell_starts` ends up as the cell starts.
        for c in 0..ncell {
            self.cell_starts[c] = self.cell_starts[c + 1];
        }
        for (i, &p) in positions.iter().enumerate().rev() {
            let slot = &mut self.cell_starts[grid.cell(p)];
            *slot -= 1;
            self.cell_members[*slot as usize] = i as u32;
        }
    }
}

/// The columns `c_lo..=c_hi` (a window at most one box wide, possibly
/// beyond either edge) as one or two inclusive runs inside `0..ncx`.
fn column_runs(c_lo: i64, c_hi: i64, ncx: usize) -> impl Iterator<Item = (usize, usize)> {
    let n = ncx as i64;
    debug_assert!(
        c_hi - c_lo < n,
        "window {c_lo}..={c_hi} wider than {n} columns"
    );
    let (a, b) = (c_lo.rem_euclid(n), c_hi.rem_euclid(n));
    let (first, second) = if a <= b {
        ((a, b), None)
    } else {
        ((a, n - 1), Some((0, b)))
    };
    std::iter::once(first)
        .chain(second)
        .map(|(a, b)| (a as usize, b as usize))
}

/// The cell grid: `ncx` by `ncy` cells of sides at least the list range,
/// numbered row by row. A particle's cell is computed from its position
/// where needed rather than stored (4 bytes a particle less).
struct Grid {
    ncx: usize,
    ncy: usize,
    /// Cells per unit length along `x` and `y`.
    sx: f64,
    sy: f64,
}

impl Grid {
    /// The grid of cells at least `range` wide, and no more than about
    /// four cells a particle (a dilute packing gets wider cells, so the
    /// grid's memory stays proportional to the particles whatever the box);
    /// `None` below three cells along an axis (a cell search would then
    /// meet a cell twice).
    fn new<B: Boundary>(boundary: &B, range: f64, particles: usize) -> Option<Self> {
        let most = 4.0 * particles as f64 + 64.0;
        let (fx, fy) = (boundary.lx() / range, boundary.ly() / range);
        let widen = (fx * fy / most).sqrt().max(1.0);
        let ncx = (fx / widen).floor() as usize;
        let ncy = (fy / widen).floor() as usize;
        (ncx >= 3 && ncy >= 3).then(|| Self::with_cells(boundary, ncx, ncy))
    }

    fn with_cells<B: Boundary>(boundary: &B, ncx: usize, ncy: usize) -> Self {
        Self {
            ncx,
            ncy,
            sx: ncx as f64 / boundary.lx(),
            sy: ncy as f64 / boundary.ly(),
        }
    }

    /// The cell of a position inside the box.
    #[inline(always)]
    fn cell(&self, p: Vec2) -> usize {
        let cx = ((p.x * self.sx) as usize).min(self.ncx - 1);
        let cy = ((p.y * self.sy) as usize).min(self.ncy - 1);
        cy * self.ncx + cx
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;
    use rheodisk_boundary::LeesEdwards;

    /// The runs of a column window visit each of its columns, taken modulo
    /// the grid, exactly once, whichever edge the window crosses.
    #[test]
    fn column_runs_cover_the_window_once() {
        for ncx in 3..7usize {
            let n = ncx as i64;
            for c_lo in -n..2 * n {
                for width in 0..3.min(n) {
                    let c_hi = c_lo + width;
                    if c_hi >= 2 * n {
                        continue;
                    }
                    let mut got: Vec<usize> = column_runs(c_lo, c_hi, ncx)
                        .flat_map(|(a, b)| a..=b)
                        .collect();
                    let mut want: Vec<usize> =
                        (c_lo..=c_hi).map(|c| c.rem_euclid(n) as usize).collect();
                    got.sort_unstable();
                    want.sort_unstable();
                    assert_eq!(got, want, "ncx {ncx}, window {c_lo}..={c_hi}");
                }
            }
        }
    }

    fn random_positions(n: usize, lx: f64, ly: f64, seed: u64) -> Vec<Vec2> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        (0..n)
            .map(|_| Vec2::new(rng.random::<f64>() * lx, rng.random::<f64>() * ly))
            .collect()
    }

    #[test]
    fn rejects_bad_skin() {
        for skin in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                NeighbourList::new(1.4, skin),
                Err(NeighbourError::BadSkin { .. })
            ));
        }
    }

    /// `2 max|D| + |dg| r_list >= skin`, with the strain measured from the build.
    #[test]
    fn rebuild_threshold() {
        let b = LeesEdwards::at_strain(20.0, 20.0, 0.1, 3.0).unwrap();
        let mut nl = NeighbourList::new(1.5, 0.5).unwrap();
        nl.build(&[Vec2::new(1.0, 1.0)], &[1.0], &b, |d| d).unwrap();
        assert!(!nl.must_rebuild(0.0, 3.0));
        assert!(!nl.must_rebuild(0.2499, 3.0));
        assert!(nl.must_rebuild(0.25, 3.0));
        // r_list = 2: a strain of 0.25 since the build uses up the skin,
        // in either direction.
        assert!(!nl.must_rebuild(0.0, 3.2499));
        assert!(nl.must_rebuild(0.0, 3.25));
        assert!(nl.must_rebuild(0.0, 2.75));
        assert!(nl.must_rebuild(0.125, 3.125));
        assert_eq!(nl.builds(), 1);
    }

    /// The active skin must lie in `(0, skin]`; the error names the value
    /// and the skin.
    #[test]
    fn rejects_bad_active_skin() {
        let mut nl = NeighbourList::new(1.4, 0.3).unwrap();
        for active_skin in [0.0, -0.1, 0.31, f64::NAN, f64::INFINITY] {
            let err = nl.set_active_skin(active_skin).unwrap_err();
            assert!(matches!(err, NeighbourError::BadActiveSkin { .. }));
            let text = err.to_string();
            assert!(
                text.contains("active_skin") && text.contains("skin = 0.3"),
                "{text}"
            );
        }
        nl.set_active_skin(0.3).unwrap();
        assert_eq!(nl.active_skin(), 0.3);
    }

    /// `2 max|D| + |dg| r_list >= active_skin`, with the strain measured
    /// from the refresh (here the build's own).
    #[test]
    fn refresh_threshold() {
        let b = LeesEdwards::at_strain(20.0, 20.0, 0.1, 3.0).unwrap();
        let mut nl = NeighbourList::new(1.5, 0.5).unwrap();
        nl.set_active_skin(0.1).unwrap();
        nl.build(&[Vec2::new(1.0, 1.0)], &[1.0], &b, |d| d).unwrap();
        assert!(!nl.must_refresh(0.0499, 3.0));
        assert!(nl.must_refresh(0.05, 3.0));
        // r_list = 2: a strain of 0.05 uses up the active skin.
        assert!(!nl.must_refresh(0.0, 3.0499));
        assert!(nl.must_refresh(0.0, 2.9499));
        assert!(!nl.must_rebuild(0.05, 3.05));
        assert_eq!((nl.builds(), nl.refreshes()), (1, 1));
    }

    /// The active skin is what the last build's pace uses up in
    /// `REFRESH_STEPS` steps, at least the thinnest allowed, and the whole
    /// skin past half of it.
    #[test]
    fn pace_follows_the_use_of_the_skin() {
        let b = LeesEdwards::at_strain(20.0, 20.0, 0.1, 0.0).unwrap();
        let mut nl = NeighbourList::new(1.5, 0.5).unwrap();
        nl.build(&[Vec2::new(1.0, 1.0)], &[1.0], &b, |d| d).unwrap();
        assert_eq!(nl.active_skin(), DEFAULT_ACTIVE_SKIN);
        // 2 * 0.25 of the skin used up in 1000 steps: 5e-4 a step.
        nl.pace(1000, 0.25, 0.0);
        assert_eq!(nl.active_skin(), DEFAULT_ACTIVE_SKIN);
        nl.pace(100, 0.25, 0.0);
        assert!((nl.active_skin() - REFRESH_STEPS * 5e-3).abs() < 1e-12);
        // The strain term counts too: 0.05 * r_list = 0.1 in 100 steps.
        nl.pace(100, 0.0, 0.05);
        assert!((nl.active_skin() - REFRESH_STEPS * 1e-3).abs() < 1e-12);
        // Used up in 30 steps: 20 of them would need more than half the
        // skin, so every candidate stays active.
        nl.pace(30, 0.25, 0.0);
        assert_eq!(nl.active_skin(), 0.5);
        nl.pace(0, 0.0, 0.0);
        assert_eq!(nl.active_skin(), DEFAULT_ACTIVE_SKIN);
    }

    /// The binning puts every particle in the cell of its position, with
    /// members ascending in each cell.
    #[test]
    fn binning() {
        let (lx, ly) = (17.0, 11.0);
        let pos = random_positions(500, lx, ly, 3);
        let b = LeesEdwards::at_strain(lx, ly, 0.0, 0.4).unwrap();
        let mut nl = NeighbourList::new(1.4, 0.3).unwrap();
        let (ncx, ncy) = (10, 6);
        nl.bin(&pos, &Grid::with_cells(&b, ncx, ncy));
        assert_eq!(nl.cell_starts[ncx * ncy] as usize, pos.len());
        let mut seen = vec![false; pos.len()];
        for c in 0..ncx * ncy {
            let members =
                &nl.cell_members[nl.cell_starts[c] as usize..nl.cell_starts[c + 1] as usize];
            assert!(
                members.windows(2).all(|w| w[0] < w[1]),
                "cell {c} not ascending"
            );
            for &i in members {
                let p = pos[i as usize];
                assert_eq!((p.x / lx * ncx as f64) as usize, c % ncx);
                assert_eq!((p.y / ly * ncy as f64) as usize, c / ncx);
                seen[i as usize] = true;
            }
        }
        assert!(seen.iter().all(|&s| s));
    }

    /// The cell path against all pairs with the same minimum image, at
    /// strains on both sides of the offset wrap; lists sorted, `j > i`.
    #[test]
    fn a_dilute_box_gets_at_most_four_cells_a_particle() {
        // phi = 1e-12 for 100 unit disks: a box of side 9e6.
        let (lx, ly) = (8.9e6, 8.9e6);
        let b = LeesEdwards::at_strain(lx, ly, 0.0, 0.0).unwrap();
        let grid = Grid::new(&b, 1.5, 100).unwrap();
        assert!(
            grid.ncx * grid.ncy <= 4 * 100 + 64,
            "{} cells",
            grid.ncx * grid.ncy
        );
        let pos = random_positions(100, lx, ly, 2);
        let mut nl = NeighbourList::new(1.0, 0.5).unwrap();
        nl.build(&pos, &[1.0; 100], &b, |d| d).unwrap();
        assert_eq!(nl.len(), 0);
        // A dense packing keeps its cells of the list range.
        let dense = Grid::new(
            &LeesEdwards::at_strain(40.0, 40.0, 0.0, 0.0).unwrap(),
            1.5,
            1100,
        )
        .unwrap();
        assert_eq!((dense.ncx, dense.ncy), (26, 26));
    }

    #[test]
    fn frozen_pairs_are_left_out_and_no_other() {
        let (lx, ly) = (14.0, 12.0);
        let pos = random_positions(300, lx, ly, 9);
        let diam = vec![1.0; 300];
        let frozen: Vec<u8> = (0..300).map(|i| u8::from(pos[i].y < 3.0)).collect();
        let b = LeesEdwards::at_strain(lx, ly, 0.0, 0.0).unwrap();
        let mut all = NeighbourList::new(1.0, 0.35).unwrap();
        all.build(&pos, &diam, &b, |d| d).unwrap();
        let mut some = NeighbourList::new(1.0, 0.35).unwrap();
        some.build_excluding_frozen(&pos, &diam, &b, |d| d, &frozen)
            .unwrap();
        let want: Vec<(usize, usize)> = all
            .pairs()
            .filter(|&(i, j)| frozen[i] == 0 || frozen[j] == 0)
            .collect();
        assert!(want.len() < all.len(), "the test needs frozen pairs");
        assert_eq!(some.pairs().collect::<Vec<_>>(), want);
    }

    #[test]
    fn cell_path_equals_all_pairs() {
        let (lx, ly) = (14.0, 12.0);
        let pos = random_positions(300, lx, ly, 5);
        let diam: Vec<f64> = (0..300)
            .map(|i| if i % 3 == 0 { 1.4 } else { 1.0 })
            .collect();
        let cutoff = |d: f64| 1.01 * d;
        for strain in [0.0, 0.4, 0.5 * lx / ly - 1e-12, 0.5 * lx / ly, -7.3, 31.0] {
            let b = LeesEdwards::at_strain(lx, ly, 0.0, strain).unwrap();
            let mut nl = NeighbourList::new(1.01 * 1.4, 0.35).unwrap();
            nl.build(&pos, &diam, &b, cutoff).unwrap();
            let rl = nl.list_range();
            assert!(
                lx / rl >= 3.0 && ly / rl >= 3.0,
                "the cell path must be taken"
            );
            let mut want = Vec::new();
            for i in 0..pos.len() {
                for j in i + 1..pos.len() {
                    let r = cutoff(0.5 * (diam[i] + diam[j])) + nl.skin();
                    if b.min_image(pos[i] - pos[j]).norm() < r {
                        want.push((i, j));
                    }
                }
            }
            let got: Vec<(usize, usize)> = nl.pairs().collect();
            assert_eq!(got, want, "strain {strain}");
            assert_eq!(nl.len(), want.len());
            assert_eq!(nl.particles(), pos.len());
        }
    }
}
