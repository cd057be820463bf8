//! The contact network: pairs closer than `(1 + range) d_ij`, found with a
//! cell list under the Lees-Edwards minimum image.

use rheodisk_traj::Frame;

/// Kind of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactKind {
    /// Overlap, `r < d_ij`.
    Repulsive,
    /// Inside the attractive shell, `d_ij <= r < (1 + range) d_ij`.
    Attractive,
}

/// One contact between disks `i < j`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// First disk.
    pub i: usize,
    /// Second disk (`j > i`).
    pub j: usize,
    /// Minimum-image separation from `i` to `j`.
    pub delta: [f64; 2],
    /// `x = r / d_ij` with `d_ij = (d_i + d_j) / 2`.
    pub x: f64,
    /// Repulsive or attractive.
    pub kind: ContactKind,
}

/// The periodic geometry of a frame: box, tilt, wrapped positions.
pub(crate) struct Cell {
    pub lx: f64,
    pub ly: f64,
    pub tilt: f64,
}

impl Cell {
    pub fn of(frame: &Frame) -> Cell {
        Cell {
            lx: frame.box_lengths.0,
            ly: frame.box_lengths.1,
            tilt: frame.tilt,
        }
    }

    /// `p` mapped into `[0, L_x) x [0, L_y)`: `y` by the lattice vector
    /// `b = (xy, L_y)`, then `x` by `a = (L_x, 0)`.
    pub fn wrap(&self, p: [f64; 2]) -> [f64; 2] {
        let k = (p[1] / self.ly).floor();
        let mut y = p[1] - k * self.ly;
        let mut x = (p[0] - k * self.tilt).rem_euclid(self.lx);
        if y >= self.ly {
            y -= self.ly;
            x = (x - self.tilt).rem_euclid(self.lx);
        }
        if x >= self.lx {
            x = 0.0;
        }
        [x, y]
    }

    /// Minimum-image separation from `a` to `b`: crossing the `y` edge
    /// shifts `x` by the tilt.
    #[inline]
    pub fn min_image(&self, a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        let mut dy = b[1] - a[1];
        let k = (dy / self.ly).round();
        dy -= k * self.ly;
        let mut dx = b[0] - a[0] - k * self.tilt;
        dx -= (dx / self.lx).round() * self.lx;
        [dx, dy]
    }
}

fn classify(x: f64, range: f64) -> Option<ContactKind> {
    if x < 1.0 {
        Some(ContactKind::Repulsive)
    } else if x < 1.0 + range {
        Some(ContactKind::Attractive)
    } else {
        None
    }
}

fn test_pair(
    cell: &Cell,
    pos: &[[f64; 2]],
    diameter: &[f64],
    range: f64,
    i: usize,
    j: usize,
) -> Option<Contact> {
    let delta = cell.min_image(pos[i], pos[j]);
    let dij = 0.5 * (diameter[i] + diameter[j]);
    let cut = dij * (1.0 + range);
    let r2 = delta[0] * delta[0] + delta[1] * delta[1];
    if r2 >= cut * cut {
        return None;
    }
    let x = r2.sqrt() / dij;
    classify(x, range).map(|kind| Contact {
        i,
        j,
        delta,
        x,
        kind,
    })
}

/// A range the search can use: negative or non-finite ranges count as 0.
fn usable_range(range: f64) -> f64 {
    if range.is_finite() {
        range.max(0.0)
    } else {
        0.0
    }
}

/// Every contact of `frame` with the relative attraction range `range`
/// (`0`: overlaps only), sorted by `(i, j)`. Uses a cell list (linear in
/// the number of disks); boxes too small for three cells a side fall back
/// to [`find_contacts_all_pairs`]. Disks without a diameter are ignored.
pub fn find_contacts(frame: &Frame, range: f64) -> Vec<Contact> {
    let range = usable_range(range);
    let cell = Cell::of(frame);
    let n = frame.pos.len().min(frame.diameter.len());
    if n < 2 {
        return Vec::new();
    }
    let dmax = frame.diameter[..n].iter().copied().fold(0.0, f64::max);
    let cut = dmax * (1.0 + range);
    if !(cut > 0.0) {
        return Vec::new();
    }
    // Cells at least `cut` wide, at most about 4 per disk a side.
    let cap = ((4 * n) as f64).sqrt().ceil().max(3.0);
    let nx = (cell.lx / cut).floor().min(cap) as usize;
    let ny = (cell.ly / cut).floor().min(cap) as usize;
    if nx < 3 || ny < 3 {
        return find_contacts_all_pairs(frame, range);
    }
    let pos: Vec<[f64; 2]> = frame.pos[..n].iter().map(|&p| cell.wrap(p)).collect();
    let cw = cell.lx / nx as f64;
    let ch = cell.ly / ny as f64;
    let column = |x: f64| ((x.rem_euclid(cell.lx) / cw) as usize).min(nx - 1);
    let row = |y: f64| ((y / ch) as usize).min(ny - 1);
    // Counting sort of the disks by cell.
    let cell_of: Vec<usize> = pos.iter().map(|p| row(p[1]) * nx + column(p[0])).collect();
    let mut start = vec![0usize; nx * ny + 1];
    for &c in &cell_of {
        start[c + 1] += 1;
    }
    for c in 0..nx * ny {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut order = vec![0usize; n];
    for (i, &c) in cell_of.iter().enumerate() {
        order[fill[c]] = i;
        fill[c] += 1;
    }
    let mut out = Vec::new();
    for i in 0..n {
        let cy = row(pos[i][1]) as isize;
        for dr in -1isize..=1 {
            let mut r = cy + dr;
            // The row below the box holds images at (x - xy, y - L_y), the
            // row above at (x + xy, y + L_y): look where the x matches.
            let mut shift = 0.0;
            if r < 0 {
                r += ny as isize;
                shift = cell.tilt;
            } else if r >= ny as isize {
                r -= ny as isize;
                shift = -cell.tilt;
            }
            let c0 = column(pos[i][0] + shift) as isize;
            for dc in -1isize..=1 {
                let c = (c0 + dc).rem_euclid(nx as isize) as usize;
                let k = r as usize * nx + c;
                for &j in &order[start[k]..start[k + 1]] {
                    if j > i
                        && let Some(contact) = test_pair(&cell, &pos, &frame.diameter, range, i, j)
                    {
                        out.push(contact);
                    }
                }
            }
        }
    }
    out.sort_unstable_by_key(|c| (c.i, c.j));
    out
}

/// The same contacts as [`find_contacts`], by testing every pair: the slow
/// reference (quadratic in the number of disks).
pub fn find_contacts_all_pairs(frame: &Frame, range: f64) -> Vec<Contact> {
    let range = usable_range(range);
    let cell = Cell::of(frame);
    let n = frame.pos.len().min(frame.diameter.len());
    let mut out = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            if let Some(c) = test_pair(&cell, &frame.pos, &frame.diameter, range, i, j) {
                out.push(c);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn random_frame(n: usize, l: f64, tilt: f64, seed: u64) -> Frame {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let pos = (0..n)
            .map(|_| [rng.random::<f64>() * l, rng.random::<f64>() * l])
            .collect();
        let diameter = (0..n).map(|k| if k % 2 == 0 { 1.0 } else { 1.4 }).collect();
        Frame {
            box_lengths: (l, l),
            tilt,
            pos,
            diameter,
            ..Frame::default()
        }
    }

    #[test]
    fn cell_list_matches_all_pairs_across_the_sheared_edge() {
        for (seed, tilt) in [(1, 0.0), (2, 3.7), (3, -7.9), (4, 7.99)] {
            let f = random_frame(400, 16.0, tilt, seed);
            let fast = find_contacts(&f, 0.1);
            let mut slow = find_contacts_all_pairs(&f, 0.1);
            slow.sort_by_key(|c| (c.i, c.j));
            assert!(fast.len() > 100, "{}", fast.len());
            assert_eq!(fast.len(), slow.len(), "tilt {tilt}");
            for (a, b) in fast.iter().zip(&slow) {
                assert_eq!((a.i, a.j, a.kind), (b.i, b.j, b.kind));
                assert!((a.x - b.x).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn minimum_image_shifts_x_by_the_tilt() {
        let c = Cell {
            lx: 10.0,
            ly: 10.0,
            tilt: 3.0,
        };
        // b's image below the box sits at (9.5 - 3, -0.2).
        let d = c.min_image([6.4, 0.3], [9.5, 9.8]);
        assert!(
            (d[0] - 0.1).abs() < 1e-12 && (d[1] + 0.5).abs() < 1e-12,
            "{d:?}"
        );
        let w = c.wrap([1.0, 10.5]);
        assert!(
            (w[0] - 8.0).abs() < 1e-12 && (w[1] - 0.5).abs() < 1e-12,
            "{w:?}"
        );
    }
}
