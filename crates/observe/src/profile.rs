//! Local profiles across the gradient direction, resolved in time, for shear
//! bands.

use crate::band::{Band, FrameBand};
use crate::{Estimate, Observer, Snapshot, block_average};
use serde::{Deserialize, Serialize};

/// Local profiles across `y`, recorded frame by frame.
///
/// # Slabs
///
/// Slab `k` of `slabs` covers `y` in `[y0 + k h, y0 + (k + 1) h)` with
/// `(y0, y1)` the snapshot's [`flow_range`](Snapshot::flow_range) and
/// `h = (y1 - y0) / slabs`; a disk belongs to the slab of its centre (clamped
/// to the first or last slab outside the range). Wall disks
/// ([`Particles::is_mobile`](rheodisk_integrate::Particles::is_mobile) false)
/// belong to no slab.
///
/// # Frames
///
/// Each [`observe`](Observer::observe) adds one observation to the open
/// frame; [`close_frame`](Profile::close_frame) turns the observations since
/// the last close into a [`ProfileFrame`] with, per slab:
///
/// - `disks`: mean number of mobile disks per observation;
/// - `area_fraction`: mean over observations of the disks' area
///   `sum pi d^2 / 4` over the slab area `L_x h`;
/// - `velocity_x`: lab-frame `v_x` (`c_x + gammadot y` under Lees-Edwards),
///   summed over observations and disks, over the number of disks so
///   summed. A slab that held no disk in the frame gets `v_x` by linear
///   interpolation between the nearest slabs that did (periodic with the
///   jump `v_x(y + L_y) = v_x(y) + gammadot L_y` under Lees-Edwards; between
///   walls the nearest value past the last filled slab); 0 everywhere when
///   no slab held a disk;
/// - `shear_rate`: `d v_x / d y` by central differences of the frame's
///   `v_x`. Under Lees-Edwards (no walls) the profile is periodic with the
///   jump above, so central differences apply everywhere and the mean of the
///   slab rates is the frame's reference rate, to rounding. Between walls
///   the first and last slab use one-sided differences (a single slab: 0);
/// - `z`, `z_contact`: neighbours within the interaction range, and
///   overlapping (`r < d_ij`) neighbours, per disk of the slab: a pair adds
///   one to the slab of each of its mobile disks (so a mobile disk's wall
///   neighbour counts once, where [`Sample::z`](crate::Sample::z) counts two
///   ends per pair). 0 for a slab that held no disk;
/// - `sigma`: the local shear stress
///   `-(1 / (L_x h)) [sum m c_x c_y + sum_pairs r_x F_y]`, averaged over
///   observations. The kinetic sum runs over the slab's mobile disks
///   (peculiar velocities under Lees-Edwards, lab-frame between walls); a
///   pair's virial `r_ij,x (F_c + F_d)_y` goes half to each disk's slab,
///   wholly to the mobile disk's slab for a wall-mobile pair; wall-wall
///   pairs are ignored. **Rule:** the slabs have equal height, so the mean
///   of the slab `sigma`s is the global [`Sample::sigma`](crate::Sample::sigma)
///   (area `L_x (y1 - y0)`), to rounding, whenever the pairs include no
///   wall-wall pair.
///
/// The frame's `reference_rate` is the imposed rate: the Lees-Edwards rate
/// under Lees-Edwards, between walls the wall rate `v_w / l_y`, each the mean
/// over the frame's observations.
///
/// # Window
///
/// Frames closed with `in_window` are kept: [`window`](Profile::window)
/// averages them, with block errors over the per-frame series, and
/// [`band`](Profile::band) averages the per-frame band measure
/// ([`FrameBand`]). Everything is serialized, open frame included, so a
/// profile stored in a checkpoint continues bit for bit.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Profile {
    slabs: usize,
    open: OpenFrame,
    window: Vec<ProfileFrame>,
}

/// Sums over the observations of the open frame.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct OpenFrame {
    observations: u64,
    flow_range: (f64, f64),
    periodic: bool,
    /// Sum over observations of the imposed rate.
    rate: f64,
    /// Per slab: disks, area fraction, lab `v_x`, pair ends, overlapping
    /// pair ends and shear stress, each summed over observations.
    disks: Vec<f64>,
    area_fraction: Vec<f64>,
    velocity_x: Vec<f64>,
    ends: Vec<f64>,
    contact_ends: Vec<f64>,
    sigma: Vec<f64>,
}

impl OpenFrame {
    fn new(slabs: usize) -> Self {
        Self {
            observations: 0,
            flow_range: (0.0, 0.0),
            periodic: true,
            rate: 0.0,
            disks: vec![0.0; slabs],
            area_fraction: vec![0.0; slabs],
            velocity_x: vec![0.0; slabs],
            ends: vec![0.0; slabs],
            contact_ends: vec![0.0; slabs],
            sigma: vec![0.0; slabs],
        }
    }
}

/// The local profiles of one frame (see [`Profile`] for each quantity).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProfileFrame {
    /// Strain at the close of the frame.
    pub strain: f64,
    /// Time at the close of the frame.
    pub time: f64,
    /// The imposed rate: the Lees-Edwards rate, or between walls the wall
    /// rate `v_w / l_y`, averaged over the frame's observations.
    pub reference_rate: f64,
    /// The `y` range the slabs split.
    pub flow_range: (f64, f64),
    /// True under Lees-Edwards (the profile is periodic in `y` with a jump),
    /// false between walls.
    pub periodic: bool,
    /// The slabs, bottom to top.
    pub slabs: Vec<SlabValues>,
}

/// One slab of a [`ProfileFrame`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlabValues {
    /// Centre of the slab.
    pub y: f64,
    /// Mean number of mobile disks per observation.
    pub disks: f64,
    /// Mean area fraction of the mobile disks.
    pub area_fraction: f64,
    /// Mean lab-frame `v_x` of the disks.
    pub velocity_x: f64,
    /// Local shear rate `d v_x / d y`.
    pub shear_rate: f64,
    /// Neighbours within the interaction range per disk.
    pub z: f64,
    /// Overlapping neighbours per disk.
    pub z_contact: f64,
    /// Local shear stress `-P_xy`.
    pub sigma: f64,
}

/// One slab of the window average ([`Profile::window`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlabEstimate {
    /// Slab index, from the bottom.
    pub slab: usize,
    /// Centre of the slab (in the first window frame).
    pub y: f64,
    /// Mean number of mobile disks.
    pub disks: Estimate,
    /// Area fraction.
    pub area_fraction: Estimate,
    /// Lab-frame `v_x`.
    pub velocity_x: Estimate,
    /// Local shear rate.
    pub shear_rate: Estimate,
    /// Neighbours within the interaction range per disk.
    pub z: Estimate,
    /// Overlapping neighbours per disk.
    pub z_contact: Estimate,
    /// Local shear stress.
    pub sigma: Estimate,
}

/// Mean over all of `values` with the error of
/// [`block_average`] over `blocks` blocks; when the series is too short for
/// that, `err = 0` and `blocks = 0` (no error estimate).
pub(crate) fn estimate(values: &[f64], blocks: usize) -> Estimate {
    let mean = if values.is_empty() {
        0.0
    } else {
        values.iter().sum::<f64>() / values.len() as f64
    };
    match block_average(values, blocks) {
        Some(b) => Estimate {
            mean,
            err: b.err,
            samples: values.len(),
            blocks: b.blocks,
        },
        None => Estimate {
            mean,
            err: 0.0,
            samples: values.len(),
            blocks: 0,
        },
    }
}

impl ProfileFrame {
    /// Column names of [`csv_rows`](Self::csv_rows).
    pub const CSV_HEADER: &str = "strain,time,slab,y,disks,area_fraction,velocity_x,shear_rate,z,z_contact,sigma,reference_rate";

    /// One CSV line per slab (no header; columns of
    /// [`CSV_HEADER`](Self::CSV_HEADER)).
    pub fn csv_rows(&self) -> String {
        let mut out = String::new();
        for (k, s) in self.slabs.iter().enumerate() {
            out.push_str(&format!(
                "{:e},{:e},{k},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}\n",
                self.strain,
                self.time,
                s.y,
                s.disks,
                s.area_fraction,
                s.velocity_x,
                s.shear_rate,
                s.z,
                s.z_contact,
                s.sigma,
                self.reference_rate
            ));
        }
        out
    }

    /// The band measure of this frame's local rates.
    pub fn band(&self) -> FrameBand {
        let rates: Vec<f64> = self.slabs.iter().map(|s| s.shear_rate).collect();
        FrameBand::from_rates(&rates, self.reference_rate, self.flow_range, self.periodic)
    }
}

impl Profile {
    /// An empty profile of `slabs` slabs (at least one).
    pub fn new(slabs: usize) -> Self {
        let slabs = slabs.max(1);
        Self {
            slabs,
            open: OpenFrame::new(slabs),
            window: Vec::new(),
        }
    }

    /// Number of slabs.
    pub fn slab_count(&self) -> usize {
        self.slabs
    }

    /// Closes the frame of the observations since the last close: returns it
    /// (`None` if it holds no observation) and, when `in_window`, keeps it
    /// for the window average, its block errors and the band measure.
    /// `strain` and `time` label the frame.
    pub fn close_frame(&mut self, strain: f64, time: f64, in_window: bool) -> Option<ProfileFrame> {
        let open = std::mem::replace(&mut self.open, OpenFrame::new(self.slabs));
        if open.observations == 0 {
            return None;
        }
        let frame = frame_of(&open, strain, time);
        if in_window {
            self.window.push(frame.clone());
        }
        Some(frame)
    }

    /// Number of window frames kept.
    pub fn window_frames(&self) -> usize {
        self.window.len()
    }

    /// The window frames, in time order.
    pub fn frames(&self) -> &[ProfileFrame] {
        &self.window
    }

    /// Per slab, the mean over the window frames of each quantity, with the
    /// error of [`block_average`] over the per-frame series in `blocks`
    /// blocks (which uses the last frames that fill the blocks). With fewer
    /// than `2 blocks` frames the error is not estimated: `err = 0`,
    /// `blocks = 0`. Empty with no window frame.
    pub fn window(&self, blocks: usize) -> Vec<SlabEstimate> {
        let Some(first) = self.window.first() else {
            return Vec::new();
        };
        let series = |k: usize, f: fn(&SlabValues) -> f64| {
            let v: Vec<f64> = self.window.iter().map(|w| f(&w.slabs[k])).collect();
            estimate(&v, blocks)
        };
        (0..self.slabs)
            .map(|k| SlabEstimate {
                slab: k,
                y: first.slabs[k].y,
                disks: series(k, |s| s.disks),
                area_fraction: series(k, |s| s.area_fraction),
                velocity_x: series(k, |s| s.velocity_x),
                shear_rate: series(k, |s| s.shear_rate),
                z: series(k, |s| s.z),
                z_contact: series(k, |s| s.z_contact),
                sigma: series(k, |s| s.sigma),
            })
            .collect()
    }

    /// [`window`](Self::window) as CSV text with the header
    /// `slab,y,disks,disks_err,area_fraction,area_fraction_err,velocity_x,velocity_x_err,shear_rate,shear_rate_err,z,z_err,z_contact,z_contact_err,sigma,sigma_err`;
    /// an `_err` column reads `NaN` where the error is not estimated (too
    /// few frames for `blocks` blocks). Only the header with no window frame.
    pub fn window_csv(&self, blocks: usize) -> String {
        let mut out = String::from(
            "slab,y,disks,disks_err,area_fraction,area_fraction_err,velocity_x,velocity_x_err,\
             shear_rate,shear_rate_err,z,z_err,z_contact,z_contact_err,sigma,sigma_err\n",
        );
        let pair = |e: &Estimate| {
            let err = if e.blocks == 0 { f64::NAN } else { e.err };
            format!("{:e},{:e}", e.mean, err)
        };
        for s in self.window(blocks) {
            out.push_str(&format!(
                "{},{:e},{},{},{},{},{},{},{}\n",
                s.slab,
                s.y,
                pair(&s.disks),
                pair(&s.area_fraction),
                pair(&s.velocity_x),
                pair(&s.shear_rate),
                pair(&s.z),
                pair(&s.z_contact),
                pair(&s.sigma)
            ));
        }
        out
    }

    /// The band measure of each window frame averaged over the frames, with
    /// errors from `blocks` blocks (as in [`window`](Self::window)); `None`
    /// with no window frame.
    pub fn band(&self, blocks: usize) -> Option<Band> {
        let first = self.window.first()?;
        let frames: Vec<FrameBand> = self.window.iter().map(ProfileFrame::band).collect();
        Band::from_frames(&frames, first.flow_range, first.periodic, blocks)
    }
}

/// The frame of the observations summed in `open` (at least one).
fn frame_of(open: &OpenFrame, strain: f64, time: f64) -> ProfileFrame {
    let n = open.disks.len();
    let obs = open.observations as f64;
    let (y0, y1) = open.flow_range;
    let length = y1 - y0;
    let h = length / n as f64;
    let reference_rate = open.rate / obs;
    let jump = if open.periodic {
        reference_rate * length
    } else {
        0.0
    };
    let v = velocity_profile(&open.velocity_x, &open.disks, open.periodic, jump);
    let rates = local_rates(&v, h, open.periodic, jump);
    let per_disk = |sum: f64, count: f64| if count > 0.0 { sum / count } else { 0.0 };
    let slabs = (0..n)
        .map(|k| SlabValues {
            y: y0 + (k as f64 + 0.5) * h,
            disks: open.disks[k] / obs,
            area_fraction: open.area_fraction[k] / obs,
            velocity_x: v[k],
            shear_rate: rates[k],
            z: per_disk(open.ends[k], open.disks[k]),
            z_contact: per_disk(open.contact_ends[k], open.disks[k]),
            sigma: open.sigma[k] / obs,
        })
        .collect();
    ProfileFrame {
        strain,
        time,
        reference_rate,
        flow_range: open.flow_range,
        periodic: open.periodic,
        slabs,
    }
}

/// Mean `v_x` per slab from the sums `sum_vx` over `count` disks; empty slabs
/// interpolated linearly between the nearest filled ones (periodic with
/// `v(k + n) = v(k) + jump` when `periodic`, else the nearest filled value
/// beyond the last one); all 0 with no filled slab.
fn velocity_profile(sum_vx: &[f64], count: &[f64], periodic: bool, jump: f64) -> Vec<f64> {
    let n = sum_vx.len();
    let filled: Vec<usize> = (0..n).filter(|&k| count[k] > 0.0).collect();
    if filled.is_empty() {
        return vec![0.0; n];
    }
    let mean = |k: usize| sum_vx[k] / count[k];
    (0..n)
        .map(|k| {
            if count[k] > 0.0 {
                return mean(k);
            }
            // Nearest filled slabs below and above, as (distance, value).
            let below = filled
                .iter()
                .rev()
                .find(|&&j| j < k)
                .map(|&j| (k - j, mean(j)));
            let above = filled.iter().find(|&&j| j > k).map(|&j| (j - k, mean(j)));
            let (below, above) = if periodic {
                let last = *filled.last().expect("a filled slab");
                let first = filled[0];
                (
                    below.or(Some((k + n - last, mean(last) - jump))),
                    above.or(Some((first + n - k, mean(first) + jump))),
                )
            } else {
                (below, above)
            };
            match (below, above) {
                (Some((a, va)), Some((b, vb))) => va + (vb - va) * a as f64 / (a + b) as f64,
                (Some((_, va)), None) => va,
                (None, Some((_, vb))) => vb,
                (None, None) => 0.0,
            }
        })
        .collect()
}

/// `d v / d y` by central differences over slabs of height `h`: periodic
/// with `v(k + n) = v(k) + jump` when `periodic`, else one-sided at the two
/// edges (0 for a single slab).
fn local_rates(v: &[f64], h: f64, periodic: bool, jump: f64) -> Vec<f64> {
    let n = v.len();
    (0..n)
        .map(|k| {
            if periodic {
                let above = if k + 1 < n { v[k + 1] } else { v[0] + jump };
                let below = if k > 0 { v[k - 1] } else { v[n - 1] - jump };
                (above - below) / (2.0 * h)
            } else if n == 1 {
                0.0
            } else if k == 0 {
                (v[1] - v[0]) / h
            } else if k == n - 1 {
                (v[n - 1] - v[n - 2]) / h
            } else {
                (v[k + 1] - v[k - 1]) / (2.0 * h)
            }
        })
        .collect()
}

impl Observer for Profile {
    /// Adds one observation to the open frame. A snapshot with an empty or
    /// non-finite flow range is skipped.
    fn observe(&mut self, s: &Snapshot<'_>) {
        let n = self.slabs;
        let p = s.particles;
        let (y0, y1) = s.flow_range;
        let h = (y1 - y0) / n as f64;
        let slab_area = s.box_lengths.0 * h;
        if !(h > 0.0 && h.is_finite() && slab_area > 0.0 && slab_area.is_finite()) {
            return;
        }
        let slab_of = |y: f64| {
            let k = ((y - y0) / h).floor();
            if k >= 0.0 { (k as usize).min(n - 1) } else { 0 }
        };
        let o = &mut self.open;
        let mut stress = vec![0.0; n];
        for i in 0..p.len() {
            if !p.is_mobile(i) {
                continue;
            }
            let (r, c, m, d) = (p.pos[i], p.vel[i], p.mass[i], p.diameter[i]);
            let k = slab_of(r.y);
            o.disks[k] += 1.0;
            o.area_fraction[k] += std::f64::consts::FRAC_PI_4 * d * d / slab_area;
            o.velocity_x[k] += c.x + s.shear_rate * r.y;
            stress[k] += m * c.x * c.y;
        }
        let (ends, contact_ends) = (&mut o.ends, &mut o.contact_ends);
        s.pairs.for_each_pair(&mut |f| {
            let virial = f.dr.x * f.conservative.y + f.dr.x * f.dissipative.y;
            let contact = if f.dr.norm_squared().sqrt() < f.d_ij {
                1.0
            } else {
                0.0
            };
            let (mi, mj) = (p.is_mobile(f.i), p.is_mobile(f.j));
            let share = if mi && mj { 0.5 } else { 1.0 };
            for (end, mobile) in [(f.i, mi), (f.j, mj)] {
                if mobile {
                    let k = slab_of(p.pos[end].y);
                    stress[k] += share * virial;
                    ends[k] += 1.0;
                    contact_ends[k] += contact;
                }
            }
        });
        for k in 0..n {
            o.sigma[k] += -stress[k] / slab_area;
        }
        o.observations += 1;
        o.flow_range = s.flow_range;
        o.periodic = s.walls.is_none();
        o.rate += match s.walls {
            None => s.shear_rate,
            Some(w) => w.wall_rate(),
        };
    }
}

#[cfg(test)]
mod tests;
