//! The energy ledger in the time series: its running totals at each
//! sample, and the closed energy balance of a window.

use crate::Sample;
use serde::{Deserialize, Serialize};

/// The energy ledger's running totals at one sample
/// ([`rheodisk_integrate::EnergyLedger`]), per mobile disk, from the step
/// the ledger opened: differences between two samples are the energies of
/// the interval between them, integrated at every step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LedgerSample {
    /// Work of the drive, `int P dt`, per disk.
    pub work_in: f64,
    /// Energy dissipated by the damping, `int D dt`, per disk.
    pub dissipated: f64,
    /// Energy a thermostat added, per disk.
    pub heat_in: f64,
}

impl LedgerSample {
    /// Column names, in the order of [`LedgerSample::values`].
    pub const COLUMNS: [&'static str; 3] = ["work_in", "dissipated", "heat_in"];

    /// The values, in the order of [`LedgerSample::COLUMNS`].
    pub fn values(&self) -> [f64; 3] {
        [self.work_in, self.dissipated, self.heat_in]
    }

    /// The stored energy per disk of a sample, potential plus kinetic: what
    /// the ledger's work, heat and dissipation change.
    pub fn stored(sample: &Sample) -> f64 {
        sample.energy_potential + sample.energy_kinetic
    }
}

/// The closed energy balance of a window of samples with the ledger:
/// `(work_in + heat_in - [E]) / dissipated`, with `[E]` the change of the
/// stored energy between the window's first and last sample. It is `1 - gap`
/// with `gap` the scheme's discretisation error, free of the boundary term
/// `[E] / (T mean D)` that makes `mean(power_in) / mean(dissipation)` noisy
/// in slow flows; its error is the standard error over contiguous blocks
/// (the same identity over each block, the blocks sharing their ends).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ClosedBalance {
    /// `(work_in + heat_in - [E]) / dissipated` over the window.
    pub closed: f64,
    /// Standard error of `closed` over the blocks.
    pub error: f64,
    /// Blocks the error is from.
    pub blocks: usize,
    /// Work of the drive over the window, per disk.
    pub work_in: f64,
    /// Energy dissipated over the window, per disk.
    pub dissipated: f64,
    /// Heat a thermostat added over the window, per disk.
    pub heat_in: f64,
    /// Change of the stored energy over the window, per disk.
    pub stored_change: f64,
}

impl ClosedBalance {
    /// The balance of `window` (samples in time order, all with the
    /// ledger), with the error over `blocks` blocks; `None` for fewer than
    /// `2 blocks + 1` samples or no dissipation.
    pub fn of_window(window: &[&Sample], blocks: usize) -> Option<Self> {
        let blocks = blocks.max(2);
        let n = window.len();
        if n < 2 * blocks + 1 {
            return None;
        }
        let between = |a: &Sample, b: &Sample| {
            let (la, lb) = (a.ledger, b.ledger);
            let work_in = lb.work_in - la.work_in;
            let dissipated = lb.dissipated - la.dissipated;
            let heat_in = lb.heat_in - la.heat_in;
            let stored_change = LedgerSample::stored(b) - LedgerSample::stored(a);
            (work_in, dissipated, heat_in, stored_change)
        };
        let ratio = |(w, d, h, e): (f64, f64, f64, f64)| (w + h - e) / d;
        let whole = between(window[0], window[n - 1]);
        if !(whole.1 > 0.0) {
            return None;
        }
        // Blocks of equal sample counts (the last takes the remainder),
        // each from its first sample to the next block's first.
        let len = (n - 1) / blocks;
        let per_block: Vec<f64> = (0..blocks)
            .map(|b| {
                let hi = if b + 1 == blocks {
                    n - 1
                } else {
                    (b + 1) * len
                };
                ratio(between(window[b * len], window[hi]))
            })
            .collect();
        let mean = per_block.iter().sum::<f64>() / blocks as f64;
        let var = per_block.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (blocks - 1) as f64;
        Some(Self {
            closed: ratio(whole),
            error: (var / blocks as f64).sqrt(),
            blocks,
            work_in: whole.0,
            dissipated: whole.1,
            heat_in: whole.2,
            stored_change: whole.3,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sample with the ledger totals `(w, d, h)` and stored energy `e`.
    fn sample(w: f64, d: f64, h: f64, e: f64) -> Sample {
        Sample {
            energy_potential: e,
            ledger: LedgerSample {
                work_in: w,
                dissipated: d,
                heat_in: h,
            },
            ..Sample::default()
        }
    }

    #[test]
    fn a_ledger_that_balances_gives_one_with_no_scatter() {
        // E = sin(t) stored, work = dissipated + [E] - heat at every sample.
        let samples: Vec<Sample> = (0..41)
            .map(|k| {
                let t = k as f64 * 0.1;
                let (d, h) = (2.0 * t, 0.3 * t);
                sample(d + t.sin() - h, d, h, t.sin())
            })
            .collect();
        let window: Vec<&Sample> = samples.iter().collect();
        let b = ClosedBalance::of_window(&window, 4).unwrap();
        assert!((b.closed - 1.0).abs() < 1e-12, "{b:?}");
        assert!(b.error < 1e-12, "{b:?}");
        assert!((b.dissipated - 8.0).abs() < 1e-12);
        assert!((b.stored_change - 4f64.sin()).abs() < 1e-12);
    }

    #[test]
    fn a_gap_shows_as_its_fraction_and_too_few_samples_give_none() {
        // 2 % of the dissipation unaccounted for: closed = 0.98.
        let samples: Vec<Sample> = (0..21)
            .map(|k| {
                let d = k as f64;
                sample(0.98 * d, d, 0.0, 0.0)
            })
            .collect();
        let window: Vec<&Sample> = samples.iter().collect();
        let b = ClosedBalance::of_window(&window, 4).unwrap();
        assert!((b.closed - 0.98).abs() < 1e-12, "{b:?}");
        assert!(ClosedBalance::of_window(&window[..8], 4).is_none());
    }
}
