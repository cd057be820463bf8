//! A shear-band measure from the local shear rates of profile frames.
//!
//! The measure is taken on each frame (a short stretch of the run, see
//! [`Profile::close_frame`](crate::Profile::close_frame)) and then averaged
//! over the frames, so a band that drifts across the gap is still seen; the
//! same measure on the time-averaged profile smears a drifting band into a
//! homogeneous-looking flow.
//!
//! # Noise level
//!
//! A slab is *slow* when `|gammadot_loc| < 0.1 |gammadot|` ([`SLOW_THRESHOLD`]).
//! For a homogeneous flow whose local rate fluctuates by `delta` about
//! `gammadot`, the slow fraction is the probability that one fluctuation
//! reaches `|gammadot_loc| < 0.1 gammadot`: about
//! `Phi((0.1 gammadot - gammadot) / delta) - Phi((-0.1 gammadot - gammadot) / delta)`
//! for Gaussian noise. `delta` comes from the noise of the slab velocities:
//! with thermal spread `s_v` of `v_x`, `n` disks per slab and `M`
//! uncorrelated observations per frame, the central difference gives
//! `delta ~ s_v / (h sqrt(2 n M))` for slabs of height `h`. So the noise
//! floor of the slow fraction depends on the slab thickness and the frame
//! length: thin slabs and short frames report spurious slow slabs. A slow
//! fraction well above that floor, with a `rate_ratio` well above 1, marks a
//! band.

use crate::Estimate;
use crate::profile::estimate;
use serde::{Deserialize, Serialize};

/// A slab is slow when `|local rate| < SLOW_THRESHOLD |reference rate|`.
pub const SLOW_THRESHOLD: f64 = 0.1;

/// Floor of the slowest smoothed rate in [`FrameBand::rate_ratio`], as a
/// fraction of the rate scale.
pub const RATIO_FLOOR: f64 = 0.01;

/// The largest contiguous run of slow slabs of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlowRun {
    /// `y` of the middle of the run (wrapped into the flow range under
    /// Lees-Edwards, where a run may cross `y = 0`).
    pub centre: f64,
    /// Height of the run: its slab count times the slab height.
    pub width: f64,
    /// Number of slabs in the run.
    pub slabs: usize,
}

/// The band measure of one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrameBand {
    /// Fraction of the slabs whose `|local rate| < 0.1 |reference rate|`
    /// (0 when the reference rate is 0).
    pub slow_fraction: f64,
    /// Fastest over slowest smoothed local rate: the rates averaged over each
    /// slab and its two neighbours (periodic under Lees-Edwards; between
    /// walls the edge slabs average over the two available), then
    /// `max |s_k| / max(min |s_k|, 0.01 max(|reference|, mean |s_k|))`;
    /// 1 when every smoothed rate is 0. Exactly 1 for a homogeneous flow;
    /// noise raises it (about 2 for a local-rate scatter of 0.4 times the
    /// reference rate); a band at rest gives up to about
    /// `100 max |s_k| / |reference|`.
    pub rate_ratio: f64,
    /// The largest contiguous run of slow slabs (the lowest one on ties;
    /// periodic-aware under Lees-Edwards); `None` with no slow slab.
    pub slow_run: Option<SlowRun>,
}

impl FrameBand {
    /// The measure of the local rates `rates` (one per slab, slabs of equal
    /// height splitting `flow_range`) against the imposed `reference_rate`;
    /// `periodic` under Lees-Edwards.
    ///
    /// ```
    /// use rheodisk_observe::FrameBand;
    /// // Ten slabs over y in [0, 10): slabs 2, 3, 4 stand still.
    /// let rates = [1.3, 1.3, 0.0, 0.0, 0.0, 1.3, 1.3, 1.3, 1.3, 1.3];
    /// let b = FrameBand::from_rates(&rates, 1.0, (0.0, 10.0), true);
    /// assert_eq!(b.slow_fraction, 0.3);
    /// let run = b.slow_run.unwrap();
    /// assert_eq!((run.centre, run.width, run.slabs), (3.5, 3.0, 3));
    /// ```
    pub fn from_rates(
        rates: &[f64],
        reference_rate: f64,
        flow_range: (f64, f64),
        periodic: bool,
    ) -> Self {
        let n = rates.len();
        if n == 0 {
            return Self {
                slow_fraction: 0.0,
                rate_ratio: 1.0,
                slow_run: None,
            };
        }
        let threshold = SLOW_THRESHOLD * reference_rate.abs();
        let slow: Vec<bool> = rates.iter().map(|r| r.abs() < threshold).collect();
        let slow_count = slow.iter().filter(|&&s| s).count();
        let h = (flow_range.1 - flow_range.0) / n as f64;
        let slow_run = largest_run(&slow, periodic).map(|(start, len)| {
            let mut centre = flow_range.0 + h * (start as f64 + 0.5 * len as f64);
            if periodic {
                let l = flow_range.1 - flow_range.0;
                centre = flow_range.0 + (centre - flow_range.0).rem_euclid(l);
            }
            SlowRun {
                centre,
                width: h * len as f64,
                slabs: len,
            }
        });
        Self {
            slow_fraction: slow_count as f64 / n as f64,
            rate_ratio: rate_ratio(rates, reference_rate, periodic),
            slow_run,
        }
    }
}

/// `max |s_k| / max(min |s_k|, 0.01 max(|reference|, mean |s_k|))` of the
/// three-slab smoothed rates `s_k`; 1 when every `s_k` is 0.
fn rate_ratio(rates: &[f64], reference: f64, periodic: bool) -> f64 {
    let n = rates.len();
    let smoothed: Vec<f64> = (0..n)
        .map(|k| {
            let (mut sum, mut count) = (rates[k], 1.0);
            if n > 1 {
                for j in [k.wrapping_sub(1), k + 1] {
                    let j = if periodic { j.wrapping_add(n) % n } else { j };
                    if j < n && j != k {
                        sum += rates[j];
                        count += 1.0;
                    }
                }
            }
            (sum / count).abs()
        })
        .collect();
    let max = smoothed.iter().cloned().fold(0.0, f64::max);
    if !(max > 0.0) {
        return 1.0;
    }
    let min = smoothed.iter().cloned().fold(f64::INFINITY, f64::min);
    let mean = smoothed.iter().sum::<f64>() / n as f64;
    max / min.max(RATIO_FLOOR * reference.abs().max(mean))
}

/// `(start, length)` of the largest run of `true`, the lowest start on
/// ties; under `periodic` a run may continue from the last entry to the
/// first.
fn largest_run(flags: &[bool], periodic: bool) -> Option<(usize, usize)> {
    let n = flags.len();
    if n > 0 && flags.iter().all(|&f| f) {
        return Some((0, n));
    }
    // Periodic: scan from just after a `false` entry, so that a run across
    // the end is seen whole.
    let first = if periodic {
        flags.iter().position(|&f| !f).map_or(0, |k| k + 1)
    } else {
        0
    };
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut open = false;
    for step in 0..n {
        let k = (first + step) % n;
        match (flags[k], open) {
            (true, true) => runs.last_mut().expect("an open run").1 += 1,
            (true, false) => runs.push((k, 1)),
            (false, _) => {}
        }
        open = flags[k];
    }
    let longest = runs.iter().map(|r| r.1).max()?;
    runs.into_iter()
        .filter(|r| r.1 == longest)
        .min_by_key(|r| r.0)
}

/// The band measure averaged over the window frames of a
/// [`Profile`](crate::Profile): each field is the mean over frames of the
/// per-frame [`FrameBand`], with a block error over frames (see
/// [`Profile::window`](crate::Profile::window) for the rule).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Band {
    /// Window frames measured.
    pub frames: usize,
    /// Frames with at least one slow slab.
    pub frames_with_band: usize,
    /// [`FrameBand::slow_fraction`] over all frames (0 for a homogeneous
    /// flow, up to its noise floor; see the module docs).
    pub slow_fraction: Estimate,
    /// [`FrameBand::rate_ratio`] over all frames (about 1 for a homogeneous
    /// flow, large for a band).
    pub rate_ratio: Estimate,
    /// Centre of the largest slow run, over the frames that have one
    /// (`None` if none does). Under Lees-Edwards the centres are unwrapped
    /// frame to frame (each to the image nearest the previous one) before
    /// averaging, and the mean is wrapped back into the flow range.
    pub band_centre: Option<Estimate>,
    /// Height of the largest slow run, over the frames that have one.
    pub band_width: Option<Estimate>,
}

impl Band {
    /// The average of the per-frame measures `frames` (in time order) of a
    /// profile over `flow_range`, `periodic` under Lees-Edwards, with
    /// `blocks` blocks for the errors; `None` with no frame.
    pub fn from_frames(
        frames: &[FrameBand],
        flow_range: (f64, f64),
        periodic: bool,
        blocks: usize,
    ) -> Option<Self> {
        if frames.is_empty() {
            return None;
        }
        let slow: Vec<f64> = frames.iter().map(|f| f.slow_fraction).collect();
        let ratio: Vec<f64> = frames.iter().map(|f| f.rate_ratio).collect();
        let runs: Vec<SlowRun> = frames.iter().filter_map(|f| f.slow_run).collect();
        let l = flow_range.1 - flow_range.0;
        let mut centres: Vec<f64> = Vec::with_capacity(runs.len());
        for r in &runs {
            let c = match centres.last() {
                Some(&prev) if periodic && l > 0.0 => {
                    r.centre - l * ((r.centre - prev) / l).round()
                }
                _ => r.centre,
            };
            centres.push(c);
        }
        let widths: Vec<f64> = runs.iter().map(|r| r.width).collect();
        let band_centre = (!centres.is_empty()).then(|| {
            let mut e = estimate(&centres, blocks);
            if periodic && l > 0.0 {
                e.mean = flow_range.0 + (e.mean - flow_range.0).rem_euclid(l);
            }
            e
        });
        Some(Self {
            frames: frames.len(),
            frames_with_band: runs.len(),
            slow_fraction: estimate(&slow, blocks),
            rate_ratio: estimate(&ratio, blocks),
            band_centre,
            band_width: (!widths.is_empty()).then(|| estimate(&widths, blocks)),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn largest_run_is_periodic_aware_and_lowest_on_ties() {
        let f = |s: &str| s.chars().map(|c| c == '1').collect::<Vec<_>>();
        assert_eq!(largest_run(&f("1100111"), false), Some((4, 3)));
        // Periodic: slabs 4, 5, 6, 0, 1 form one run of five.
        assert_eq!(largest_run(&f("1100111"), true), Some((4, 5)));
        assert_eq!(largest_run(&f("0110110"), false), Some((1, 2)));
        assert_eq!(largest_run(&f("0110110"), true), Some((1, 2)));
        assert_eq!(largest_run(&f("0000"), true), None);
        assert_eq!(largest_run(&f("1111"), true), Some((0, 4)));
        assert_eq!(largest_run(&[], false), None);
    }

    #[test]
    fn homogeneous_rates_have_no_band_and_unit_ratio() {
        let b = FrameBand::from_rates(&[2.0; 8], 2.0, (0.0, 8.0), false);
        assert_eq!(b.slow_fraction, 0.0);
        assert_eq!(b.rate_ratio, 1.0);
        assert_eq!(b.slow_run, None);
        let still = FrameBand::from_rates(&[0.0; 8], 0.0, (0.0, 8.0), true);
        assert_eq!((still.slow_fraction, still.rate_ratio), (0.0, 1.0));
    }

    #[test]
    fn a_run_across_the_lees_edwards_seam_has_its_centre_wrapped() {
        // Slabs 8, 9, 0 of ten over [0, 10) are slow: the middle is y = 9.5.
        let mut rates = [1.0; 10];
        for k in [8, 9, 0] {
            rates[k] = 0.0;
        }
        let run = FrameBand::from_rates(&rates, 1.0, (0.0, 10.0), true)
            .slow_run
            .unwrap();
        assert_eq!((run.centre, run.slabs), (9.5, 3));
        // Between walls the same flags are two runs; the larger is 8, 9.
        let run = FrameBand::from_rates(&rates, 1.0, (0.0, 10.0), false)
            .slow_run
            .unwrap();
        assert_eq!((run.centre, run.slabs), (9.0, 2));
    }
}
