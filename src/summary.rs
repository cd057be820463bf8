//! The steady-state summary of a run (`summary.json`): means with
//! block-average errors over the window, the walls' and the stages'.

use crate::config::{Drive, RunConfig};
use rheodisk_boundary::Walls;
use rheodisk_integrate::StepInfo;
use rheodisk_observe::{Band, Estimate, Sample, WallSample, block_average};
use rheodisk_potential::PotentialSpec;
use serde::{Deserialize, Serialize};

/// Between rough walls: the walls' means over the window.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct WallSummary {
    /// Wall strain rate `gammadot_w = v_w / l_y`.
    pub gammadot_w: Estimate,
    /// Shear stress the walls transmit, `(F_bottom - F_top) / (2 L_x)`.
    pub sigma_wall: Estimate,
    /// `x` force of the disks on the bottom wall.
    pub force_bottom: Estimate,
    /// `x` force of the disks on the top wall.
    pub force_top: Estimate,
    /// Distance between the walls' planes, `l_y`.
    pub l_y: f64,
}

/// One stage of a protocol, as it ran.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StageSummary {
    /// Index in `stages`.
    pub index: usize,
    /// `"rate"` or `"stress"`.
    pub kind: String,
    /// Imposed rate (rate stages).
    pub gammadot: Option<f64>,
    /// Imposed stress (stress stages).
    pub sigma0: Option<f64>,
    /// Time and strain at the stage's first and last sample.
    pub start_time: f64,
    /// See `start_time`.
    pub end_time: f64,
    /// See `start_time`.
    pub start_strain: f64,
    /// See `start_time`.
    pub end_strain: f64,
    /// Mean wall rate over the stage's second half (between walls).
    pub gammadot_w: Option<f64>,
    /// Mean shear stress over the stage's second half.
    pub sigma: f64,
}

/// The steady-state result of a run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// Packing fraction.
    pub phi: f64,
    /// Attraction parameter (0 for purely repulsive potentials).
    pub u: f64,
    /// Imposed shear rate.
    pub gammadot: f64,
    /// Number of disks.
    pub n: usize,
    /// Seed.
    pub seed: u64,
    /// Timestep.
    pub dt: f64,
    /// Averaging window in strain, `[start, end]`.
    pub window: [f64; 2],
    /// Shear stress `sigma = -P_xy`.
    pub sigma: Estimate,
    /// Kinetic part of `sigma`.
    pub sigma_kinetic: Estimate,
    /// Conservative pair part of `sigma`.
    pub sigma_conservative: Estimate,
    /// Dissipative pair part of `sigma`.
    pub sigma_dissipative: Estimate,
    /// Pressure.
    pub pressure: Estimate,
    /// Coordination number (neighbours within the interaction range).
    pub z: Estimate,
    /// Overlapping-contact number.
    pub z_contact: Estimate,
    /// Potential energy per disk.
    pub energy_potential: Estimate,
    /// Kinetic energy per disk.
    pub energy_kinetic: Estimate,
    /// Power in, `sigma gammadot A`.
    pub power_in: Estimate,
    /// Power dissipated by the damping.
    pub dissipation: Estimate,
    /// `mean(power_in) / mean(dissipation)`: 1 in an exact steady state.
    pub energy_balance: f64,
    /// Steps run.
    pub steps: u64,
    /// Neighbour-list builds over the whole run (each resume adds the build
    /// of its start).
    pub rebuilds: u64,
    /// Refreshes of the list's active pairs, builds included, over the
    /// whole run.
    #[serde(default)]
    pub refreshes: u64,
    /// Wall time of the whole run, seconds.
    pub wall_seconds: f64,
    /// Program version.
    pub program_version: String,
    /// Between rough walls: the walls' rate and force.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub walls: Option<WallSummary>,
    /// The stages of a protocol (empty without `stages`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stages: Vec<StageSummary>,
    /// The shear-band measure of the time-resolved profiles (with
    /// `run.profile_slabs`), see [`rheodisk_observe::Band`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub band: Option<Band>,
}

impl Summary {
    /// Steady-state averages over the run's window. `None` if the window holds
    /// too few samples.
    pub fn from_samples(
        config: &RunConfig,
        samples: &[Sample],
        steps: u64,
        info: StepInfo,
        wall_seconds: f64,
    ) -> Option<Self> {
        let window: Vec<&Sample> = samples
            .iter()
            .filter(|s| s.strain >= config.run.transient - 1e-9)
            .collect();
        Self::from_window(config, &window, steps, info, wall_seconds, None)
    }

    /// Steady-state averages over the samples of `window`, with the walls'
    /// means when the run has `walls` (the box at its end).
    pub fn from_window(
        config: &RunConfig,
        window: &[&Sample],
        steps: u64,
        info: StepInfo,
        wall_seconds: f64,
        walls: Option<&Walls>,
    ) -> Option<Self> {
        let blocks = config.run.blocks;
        let est = |f: fn(&Sample) -> f64| {
            let v: Vec<f64> = window.iter().map(|s| f(s)).collect();
            block_average(&v, blocks)
        };
        let power_in = est(|s| s.power_in)?;
        let dissipation = est(|s| s.dissipation)?;
        let u = match config.potential {
            PotentialSpec::HarmonicAttractive { u, .. } => u,
            PotentialSpec::Hertzian { .. } => 0.0,
        };
        let walls = match walls {
            None => None,
            Some(w) => Some(WallSummary {
                gammadot_w: est(|s| s.walls.gammadot_w)?,
                sigma_wall: est(|s| s.walls.sigma_wall)?,
                force_bottom: est(|s| s.walls.force_bottom)?,
                force_top: est(|s| s.walls.force_top)?,
                l_y: w.l_y(),
            }),
        };
        Some(Self {
            phi: config.system.phi,
            u,
            gammadot: walls.map_or(config.shear_rate, |w| w.gammadot_w.mean),
            n: config.system.n,
            seed: config.seed,
            dt: config.integrator.dt,
            window: [window.first()?.strain, window.last()?.strain],
            sigma: est(|s| s.sigma)?,
            sigma_kinetic: est(|s| s.sigma_kinetic)?,
            sigma_conservative: est(|s| s.sigma_conservative)?,
            sigma_dissipative: est(|s| s.sigma_dissipative)?,
            pressure: est(|s| s.pressure)?,
            z: est(|s| s.z)?,
            z_contact: est(|s| s.z_contact)?,
            energy_potential: est(|s| s.energy_potential)?,
            energy_kinetic: est(|s| s.energy_kinetic)?,
            energy_balance: power_in.mean / dissipation.mean,
            power_in,
            dissipation,
            steps,
            rebuilds: info.rebuilds,
            refreshes: info.refreshes,
            wall_seconds,
            program_version: crate::VERSION.to_owned(),
            walls,
            stages: Vec::new(),
            band: None,
        })
    }
}

/// The stages as they ran: their samples' first and last time and strain,
/// and their means over their second halves.
pub(crate) fn stage_summaries(
    schedule: &[crate::protocol::Segment],
    samples: &[Sample],
    stages: &[u32],
    staged: bool,
) -> Vec<StageSummary> {
    if !staged {
        return Vec::new();
    }
    schedule
        .iter()
        .filter_map(|seg| {
            let of: Vec<&Sample> = samples
                .iter()
                .zip(stages)
                .filter(|&(_, &st)| st as usize == seg.index)
                .map(|(s, _)| s)
                .collect();
            let (first, last) = (of.first()?, of.last()?);
            let half = &of[of.len() / 2..];
            let mean =
                |f: fn(&Sample) -> f64| half.iter().map(|s| f(s)).sum::<f64>() / half.len() as f64;
            let (kind, gammadot, sigma0) = match seg.drive {
                Drive::Rate(r) => ("rate", Some(r), None),
                Drive::Stress(s) => ("stress", None, Some(s)),
            };
            let walls = first.walls != WallSample::default() || last.walls != WallSample::default();
            Some(StageSummary {
                index: seg.index,
                kind: kind.to_owned(),
                gammadot,
                sigma0,
                start_time: first.time,
                end_time: last.time,
                start_strain: first.strain,
                end_strain: last.strain,
                gammadot_w: walls.then(|| mean(|s| s.walls.gammadot_w)),
                sigma: mean(|s| s.sigma),
            })
        })
        .collect()
}
