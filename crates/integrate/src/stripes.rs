//! Stripes: the units of parallel work of a step, and the colouring that
//! lets the pair passes run on several of them at once.
//!
//! The disks, in cell order (rows of cells by `y`), are cut into `S`
//! contiguous index ranges; `S` depends on `N` only, never on the number of
//! threads, and every sum of a step runs stripe by stripe in a fixed order,
//! so a run gives the same bits on any number of threads.
//!
//! A pair pass over stripe `s` (its owners' pairs, `j > i`) writes forces
//! to stripe `s`, to `s + 1` and, for pairs across the periodic `y` edge,
//! from stripe 0 to `S - 1`. With `S` a multiple of 3, stripes of one colour
//! (`s mod 3`) then write disjoint disks and run concurrently; the colours
//! run one after the other. Whether the list keeps to this (disks diffuse
//! between re-sorts) is checked at every build; a list that does not is run
//! one stripe at a time, in the same order and with the same bits.

use crate::team::{Handout, MAX_ITEMS, Window};
use std::ops::Range;

/// Disks per stripe at least: thinner stripes would let pairs skip a stripe.
const MIN_STRIPE: usize = 400;
/// Stripes per colour: a multiple of the common thread counts 2 and 4.
const STRIPES_PER_COLOUR: usize = 4;
/// Colours.
pub(crate) const COLOURS: usize = 3;

/// The stripe partition of the disks and of the neighbour list.
#[derive(Debug, Clone, Default)]
pub(crate) struct Stripes {
    /// `disks[s]..disks[s + 1]` are stripe `s`'s disks.
    disks: Vec<usize>,
    /// `pairs[s]..pairs[s + 1]` are stripe `s`'s pairs in the flat list.
    pairs: Vec<usize>,
    /// True when the list keeps to the colouring (see the module doc).
    colourable: bool,
}

impl Stripes {
    /// The partition of `n` disks: one stripe below `COLOURS *
    /// STRIPES_PER_COLOUR * MIN_STRIPE` disks, else that many stripes.
    pub fn new(n: usize) -> Self {
        let count = if n >= COLOURS * STRIPES_PER_COLOUR * MIN_STRIPE {
            COLOURS * STRIPES_PER_COLOUR
        } else {
            1
        };
        Self {
            disks: (0..=count).map(|s| s * n / count).collect(),
            pairs: vec![0; count + 1],
            colourable: false,
        }
    }

    /// Number of stripes.
    pub fn count(&self) -> usize {
        self.disks.len() - 1
    }

    /// Stripe `s`'s disks.
    pub fn disks(&self, s: usize) -> Range<usize> {
        self.disks[s]..self.disks[s + 1]
    }

    /// Stripe `s`'s pairs in the flat list.
    pub fn pairs(&self, s: usize) -> Range<usize> {
        self.pairs[s]..self.pairs[s + 1]
    }

    /// True when stripes of one colour may run at once.
    pub fn colourable(&self) -> bool {
        self.colourable
    }

    /// The stripe of disk `i`.
    fn of(&self, i: usize) -> usize {
        self.disks.partition_point(|&start| start <= i) - 1
    }

    /// Re-cuts the flat list (`owners` ascending, `neighbours[k] > owners[k]`)
    /// at the stripe bounds and checks the colouring.
    pub fn assign(&mut self, owners: &[u32], neighbours: &[u32]) {
        let count = self.count();
        for s in 0..=count {
            let first = self.disks[s] as u32;
            self.pairs[s] = owners.partition_point(|&i| i < first);
        }
        self.pairs[count] = owners.len();
        self.colourable = count.is_multiple_of(COLOURS)
            && (0..count).all(|s| {
                let own = self.disks(s);
                let allowed = |t: usize| t == s || t == s + 1 || (s == 0 && t == count - 1);
                // Most neighbours sit in the owner's stripe: no search for
                // them.
                self.pairs(s).all(|k| {
                    let j = neighbours[k] as usize;
                    own.contains(&j) || allowed(self.of(j))
                })
            });
    }

    /// The stripes' pieces of the per-disk `slice`, in stripe order.
    pub fn split<'a, T: 'a>(
        &'a self,
        slice: &'a mut [T],
    ) -> impl Iterator<Item = &'a mut [T]> + 'a {
        let mut rest = slice;
        (0..self.count()).map(move |s| {
            let (piece, tail) = std::mem::take(&mut rest).split_at_mut(self.disks(s).len());
            rest = tail;
            piece
        })
    }

    /// The windows of the per-disk `slice` that colour `colour`'s stripes
    /// write in a pair pass: stripes `s` and `s + 1`, and for stripe 0 also
    /// the last stripe. Only for a colourable list.
    pub fn windows<'a, T>(&self, slice: &'a mut [T], colour: usize) -> Handout<Window<'a, T>> {
        assert!(self.colourable && self.count() <= MAX_ITEMS);
        let count = self.count();
        let mut mains: [Option<(&'a mut [T], usize)>; MAX_ITEMS] = std::array::from_fn(|_| None);
        let mut rest = slice;
        let mut offset = 0;
        for s in (colour..count).step_by(COLOURS) {
            let (lo, hi) = (self.disks[s], self.disks[(s + 2).min(count)]);
            let (_, tail) = std::mem::take(&mut rest).split_at_mut(lo - offset);
            let (main, tail) = tail.split_at_mut(hi - lo);
            mains[s] = Some((main, lo));
            rest = tail;
            offset = hi;
        }
        // Colour 0's last window ends where the last stripe begins (count is
        // a multiple of 3): what is left is the last stripe, stripe 0's wrap.
        let mut wrap = if colour == 0 {
            debug_assert_eq!(offset, self.disks[count - 1]);
            Some((rest, offset))
        } else {
            None
        };
        Handout::new(mains.into_iter().take(count).enumerate().map(|(s, main)| {
            main.map(|(main, base)| {
                let (wrap, wrap_base) = if s == 0 {
                    wrap.take().expect("stripe 0 is colour 0")
                } else {
                    (Default::default(), 0)
                };
                Window::new(main, base, wrap, wrap_base)
            })
        }))
    }

    /// The stripes member `member` of `members` owns: a contiguous run, so
    /// that a disk's data stay in one core's cache from phase to phase.
    pub fn of_member(&self, member: usize, members: usize) -> Range<usize> {
        let count = self.count();
        let first = |m: usize| (m * count).div_ceil(members);
        first(member)..first(member + 1)
    }

    /// The stripes of colour `colour` that member `member` of `members`
    /// owns.
    pub fn of_colour(
        &self,
        colour: usize,
        member: usize,
        members: usize,
    ) -> impl Iterator<Item = usize> {
        self.of_member(member, members)
            .filter(move |s| s % COLOURS == colour)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_systems_have_one_stripe_and_large_ones_a_multiple_of_three() {
        assert_eq!(Stripes::new(1000).count(), 1);
        let s = Stripes::new(10_000);
        assert_eq!(s.count() % COLOURS, 0);
        assert_eq!(s.disks(0).start, 0);
        assert_eq!(s.disks(s.count() - 1).end, 10_000);
        assert_eq!(s.of(0), 0);
        assert_eq!(s.of(9_999), s.count() - 1);
        assert_eq!(s.of(s.disks(5).start), 5);
    }

    #[test]
    fn each_colour_phase_covers_its_stripes_once_for_any_team() {
        let s = Stripes::new(10_000);
        for members in 1..=5 {
            let mut seen = vec![0; s.count()];
            for colour in 0..COLOURS {
                for m in 0..members {
                    for t in s.of_colour(colour, m, members) {
                        assert_eq!(t % COLOURS, colour);
                        seen[t] += 1;
                    }
                }
            }
            assert!(seen.iter().all(|&c| c == 1), "{members}: {seen:?}");
            let mut seen = vec![0; s.count()];
            for m in 0..members {
                s.of_member(m, members).for_each(|t| seen[t] += 1);
            }
            assert!(seen.iter().all(|&c| c == 1));
        }
    }

    #[test]
    fn a_pair_that_skips_a_stripe_breaks_the_colouring() {
        let mut s = Stripes::new(10_000);
        let a = s.disks(3).start as u32;
        let next = s.disks(4).start as u32;
        let skip = s.disks(5).start as u32;
        let wrap = s.disks(s.count() - 1).start as u32;
        s.assign(&[0, a, a], &[wrap, a + 1, next]);
        assert!(s.colourable());
        assert_eq!(s.pairs(0), 0..1);
        assert_eq!(s.pairs(3), 1..3);
        s.assign(&[0, a, a], &[wrap, a + 1, skip]);
        assert!(!s.colourable());
        s.assign(&[a], &[wrap]);
        assert!(!s.colourable(), "only stripe 0 may reach the last stripe");
    }
}
