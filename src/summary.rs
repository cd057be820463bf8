//! The steady-state summary of a run (`summary.json`): means with
//! block-average errors over the window, the walls' and the stages'.

use crate::config::{Drive, RunConfig};
use rheodisk_boundary::WallState;
use rheodisk_integrate::StepInfo;
use rheodisk_observe::{Band, ClosedBalance, Estimate, Sample, WallSample, block_average};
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
    /// An oscillatory stage's moduli over its whole cycles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub oscillation: Option<OscillationSummary>,
    /// A stress stage under Lees-Edwards: the creep.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub creep: Option<CreepSummary>,
    /// A rate stage under Lees-Edwards: the start-up's stress overshoot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub startup: Option<StartupSummary>,
}

/// A mean over the cycles of an oscillatory stage, with its standard error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CycleEstimate {
    /// Mean over the cycles.
    pub mean: f64,
    /// Standard error (spread over cycles / sqrt(cycles); 0 for one).
    pub err: f64,
}

impl From<rheo_models::oscillatory::CycleMean> for CycleEstimate {
    fn from(m: rheo_models::oscillatory::CycleMean) -> Self {
        Self {
            mean: m.mean,
            err: m.error,
        }
    }
}

/// The moduli of an oscillatory stage: means over its whole cycles after
/// the first (all of them when there are fewer than three); per cycle in
/// `oscillation.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OscillationSummary {
    /// Strain amplitude `gamma_0`.
    pub amplitude: f64,
    /// Angular frequency `omega`.
    pub omega: f64,
    /// Whole cycles analysed (the first left out when there are three or
    /// more).
    pub cycles: usize,
    /// Storage modulus `G'`.
    pub storage: CycleEstimate,
    /// Loss modulus `G''`.
    pub loss: CycleEstimate,
    /// Third to first harmonic, `I3/I1`.
    pub i3_i1: CycleEstimate,
    /// Work done on the disks per cycle, `A oint sigma dgamma = pi gamma_0^2
    /// G'' A`.
    pub work: CycleEstimate,
    /// Energy the damping dissipated per cycle, `int P_diss dt` (the
    /// harmonic fit's mean of the dissipated power times the period).
    pub dissipated: CycleEstimate,
}

/// A creep (a stress stage under Lees-Edwards).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CreepSummary {
    /// Imposed stress.
    pub sigma0: f64,
    /// Strain gained over the stage (first to last sample).
    pub strain: f64,
    /// Creep compliance at the stage's end, `J = strain / sigma0` (`None`
    /// at `sigma0 = 0`, a recovery).
    pub compliance: Option<f64>,
    /// Mean rate over the stage's second half (strain gained over time
    /// taken).
    pub rate: f64,
    /// Mean rate over the stage's last tenth: 0 for an arrest.
    pub final_rate: f64,
}

/// A start-up of steady shear (a rate stage under Lees-Edwards).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StartupSummary {
    /// Largest stress (running mean over 5 samples).
    pub peak_stress: f64,
    /// Strain from the stage's start at the peak.
    pub strain_at_peak: f64,
    /// Mean stress over the stage's second half.
    pub steady_stress: f64,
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
    /// With `run.energy_ledger`: the window's closed energy balance from
    /// the work and dissipation integrated at every step, with its error.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_ledger: Option<ClosedBalance>,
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
    /// With a thermostat: the window's kinetic and configurational
    /// temperature.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature: Option<TemperatureSummary>,
}

/// The temperatures of a thermostatted run over its window (block
/// averages), beside the thermostat's target.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct TemperatureSummary {
    /// The thermostat's temperature `T`.
    pub target: f64,
    /// Kinetic temperature of the peculiar velocities.
    pub kinetic: Estimate,
    /// Configurational temperature `sum |F|^2 / sum lap U`.
    pub configurational: Estimate,
}

/// The window's temperatures: the samples after the transient strain, or
/// (with stages) from step `window_start` on, as the run's other means.
pub fn temperature_summary(
    config: &RunConfig,
    samples: &[Sample],
    temperatures: &[[f64; 2]],
    window_start: u64,
) -> Option<TemperatureSummary> {
    let target = config
        .thermostat
        .runtime(config.seed)
        .map(|t| t.temperature())?;
    let per_sample = config.steps_per_sample();
    let window: Vec<[f64; 2]> = temperatures
        .iter()
        .zip(samples)
        .enumerate()
        .filter(|&(k, (_, s))| {
            if config.stages.is_empty() {
                s.strain >= config.run.transient - 1e-9
            } else {
                (k as u64 + 1) * per_sample > window_start
            }
        })
        .map(|(_, (t, _))| *t)
        .collect();
    let column = |c: usize| window.iter().map(|t| t[c]).collect::<Vec<f64>>();
    Some(TemperatureSummary {
        target,
        kinetic: block_average(&column(0), config.run.blocks)?,
        configurational: block_average(&column(1), config.run.blocks)?,
    })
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
        walls: Option<&WallState>,
    ) -> Option<Self> {
        let blocks = config.run.blocks;
        let est = |f: fn(&Sample) -> f64| {
            let v: Vec<f64> = window.iter().map(|s| f(s)).collect();
            block_average(&v, blocks)
        };
        let power_in = est(|s| s.power_in)?;
        let dissipation = est(|s| s.dissipation)?;
        let u = config.potential.attraction();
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
            energy_ledger: if config.run.energy_ledger {
                ClosedBalance::of_window(window, blocks)
            } else {
                None
            },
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
            temperature: None,
        })
    }
}

/// The stages as they ran: their samples' first and last time and strain,
/// and their means over their second halves.
pub(crate) fn stage_summaries(
    config: &RunConfig,
    schedule: &[crate::protocol::Segment],
    samples: &[Sample],
    stages: &[u32],
    staged: bool,
) -> Vec<StageSummary> {
    if !staged {
        return Vec::new();
    }
    let lees_edwards = matches!(config.boundary, crate::config::BoundarySpec::LeesEdwards);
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
                Drive::Oscillatory { .. } => ("oscillatory", None, None),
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
                oscillation: match seg.drive {
                    Drive::Oscillatory { amplitude, omega } => {
                        oscillation_summary(config, seg, &of, amplitude, omega).map(|o| o.0)
                    }
                    _ => None,
                },
                creep: match seg.drive {
                    Drive::Stress(sigma0) if lees_edwards => Some(creep_summary(&of, sigma0)),
                    _ => None,
                },
                startup: match seg.drive {
                    Drive::Rate(_) if lees_edwards => startup_summary(&of),
                    _ => None,
                },
            })
        })
        .collect()
}

/// One cycle of an oscillatory stage, a row of `oscillation.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleRow {
    /// Stage index.
    pub stage: usize,
    /// Cycle number from the stage's start (0-based).
    pub cycle: usize,
    /// Time of the cycle's first sample from the stage's start.
    pub time: f64,
    /// The harmonic analysis of the cycle's stress.
    pub moduli: rheo_models::oscillatory::CycleModuli,
    /// Work done per cycle, `pi gamma_0^2 G'' A`.
    pub work: f64,
    /// Energy dissipated by the damping over the cycle.
    pub dissipated: f64,
}

/// Header of `oscillation.csv`.
pub const OSCILLATION_COLUMNS: &str =
    "stage,cycle,time,amplitude,omega,storage,loss,i3_i1,mean_stress,work,dissipated,residual";

impl CycleRow {
    /// The row as CSV (without a newline), in the order of
    /// [`OSCILLATION_COLUMNS`].
    pub fn csv(&self, amplitude: f64, omega: f64) -> String {
        let m = &self.moduli;
        format!(
            "{},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            self.stage,
            self.cycle,
            self.time,
            amplitude,
            omega,
            m.storage,
            m.loss,
            m.i3_i1,
            m.mean_stress,
            self.work,
            self.dissipated,
            m.residual
        )
    }
}

/// The cycles of an oscillatory stage from its samples `of` (in order):
/// each whole cycle's harmonic analysis, and the means over them after the
/// first (all of them for fewer than three cycles).
pub(crate) fn oscillation_summary(
    config: &RunConfig,
    seg: &crate::protocol::Segment,
    of: &[&Sample],
    amplitude: f64,
    omega: f64,
) -> Option<(OscillationSummary, Vec<CycleRow>)> {
    use rheo_models::oscillatory::{cycle_mean, cycle_moduli, fit_harmonics, split_cycles};
    let dt = config.integrator.dt;
    let t0 = seg.start as f64 * dt;
    let t: Vec<f64> = of.iter().map(|s| s.time - t0).collect();
    let (lx, ly) = config.packing().box_lengths();
    let area = lx * ly;
    let period = std::f64::consts::TAU / omega;
    let mut rows = Vec::new();
    for (cycle, r) in split_cycles(&t, omega).into_iter().enumerate() {
        let sigma: Vec<f64> = of[r.clone()].iter().map(|s| s.sigma).collect();
        let power: Vec<f64> = of[r.clone()].iter().map(|s| s.dissipation).collect();
        let Ok(moduli) = cycle_moduli(&t[r.clone()], &sigma, amplitude, omega) else {
            continue;
        };
        let Ok(diss) = fit_harmonics(&t[r.clone()], &power, omega) else {
            continue;
        };
        rows.push(CycleRow {
            stage: seg.index,
            cycle,
            time: t[r.start],
            moduli,
            work: moduli.work * area,
            dissipated: diss.mean * period,
        });
    }
    let used = if rows.len() >= 3 {
        &rows[1..]
    } else {
        &rows[..]
    };
    let est = |f: fn(&CycleRow) -> f64| {
        let v: Vec<f64> = used.iter().map(f).collect();
        cycle_mean(&v).map(CycleEstimate::from)
    };
    let summary = OscillationSummary {
        amplitude,
        omega,
        cycles: used.len(),
        storage: est(|r| r.moduli.storage)?,
        loss: est(|r| r.moduli.loss)?,
        i3_i1: est(|r| r.moduli.i3_i1)?,
        work: est(|r| r.work)?,
        dissipated: est(|r| r.dissipated)?,
    };
    Some((summary, rows))
}

/// The creep of a stress stage from its samples.
fn creep_summary(of: &[&Sample], sigma0: f64) -> CreepSummary {
    let rate_over = |part: &[&Sample]| match (part.first(), part.last()) {
        (Some(a), Some(b)) if b.time > a.time => (b.strain - a.strain) / (b.time - a.time),
        _ => 0.0,
    };
    let n = of.len();
    let strain = match (of.first(), of.last()) {
        (Some(a), Some(b)) => b.strain - a.strain,
        _ => 0.0,
    };
    CreepSummary {
        sigma0,
        strain,
        compliance: (sigma0 != 0.0).then(|| strain / sigma0),
        rate: rate_over(&of[n / 2..]),
        final_rate: rate_over(&of[n - (n / 10).max(2).min(n)..]),
    }
}

/// The overshoot of a rate stage from its samples.
fn startup_summary(of: &[&Sample]) -> Option<StartupSummary> {
    let g0 = of.first()?.strain;
    let strain: Vec<f64> = of.iter().map(|s| s.strain - g0).collect();
    let sigma: Vec<f64> = of.iter().map(|s| s.sigma).collect();
    let o = rheo_models::oscillatory::overshoot(&strain, &sigma, 5).ok()?;
    Some(StartupSummary {
        peak_stress: o.peak_stress,
        strain_at_peak: o.strain_at_peak,
        steady_stress: o.steady_stress,
    })
}

/// The rows of `oscillation.csv` (header included) for the oscillatory
/// stages of a run; `None` when it has none.
pub(crate) fn oscillation_csv(
    config: &RunConfig,
    schedule: &[crate::protocol::Segment],
    samples: &[Sample],
    stages: &[u32],
) -> Option<String> {
    let mut out = String::new();
    for seg in schedule {
        let Drive::Oscillatory { amplitude, omega } = seg.drive else {
            continue;
        };
        let of: Vec<&Sample> = samples
            .iter()
            .zip(stages)
            .filter(|&(_, &st)| st as usize == seg.index)
            .map(|(s, _)| s)
            .collect();
        if out.is_empty() {
            out.push_str(OSCILLATION_COLUMNS);
            out.push('\n');
        }
        if let Some((_, rows)) = oscillation_summary(config, seg, &of, amplitude, omega) {
            for r in rows {
                out.push_str(&r.csv(amplitude, omega));
                out.push('\n');
            }
        }
    }
    (!out.is_empty()).then_some(out)
}
