//! Rheometer protocols as campaign grids: amplitude and frequency sweeps of
//! oscillatory shear, creep series (with recovery), stress sweeps up and
//! down and start-up of steady shear (docs/protocols.md has the drives and
//! their analysis).
//!
//! ```text
//! protocols: [
//!     (phi: [0.82], u: [0.0, 2e-3], n: [256], seeds: [1],
//!      protocol: Amplitude(omega: 0.0062831853, amplitudes: [1e-4, 1e-3, 1e-2, 0.1, 1.0], cycles: 4)),
//!     (phi: [0.82], u: [2e-3], n: [256],
//!      protocol: Frequency(amplitude: 1e-2, omegas: [6.28e-3, 2e-2, 6.28e-2], cycles: 4)),
//!     (phi: [0.82], u: [2e-3], n: [256],
//!      protocol: Creep(stresses: [1e-4, 1e-3], time: 1e4, recovery: Some(5e3))),
//!     (phi: [0.82], u: [2e-3], n: [256],
//!      protocol: StressSweep(stresses: [1e-4, 1e-3, 1e-2], time_per_step: 2e3)),
//!     (phi: [0.82], u: [2e-3], n: [256], seeds: [1, 2, 3],
//!      protocol: Startup(rates: [1e-3], strain: 2.0)),
//! ]
//! ```
//!
//! Each protocol grid is the Cartesian product `phi x u x n x seeds x` its
//! protocol's list (amplitudes, frequencies, stresses or rates; a stress
//! sweep is two points, up and down, each with all its stresses). Every
//! point runs from a fresh (FIRE-relaxed, with the base's `relax`) packing
//! as one stage of its drive (a creep with recovery as two, a stress sweep
//! as one a stress); it is a chain of its own (no point starts from
//! another's state).

use crate::error::CampaignError;
use crate::plan::num;
use crate::spec::Campaign;
use rheodisk::RunConfig;
use rheodisk::config::{BoundarySpec, Drive, Stage};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

pub use crate::protocol_sweep::{Direction, MAX_SWEEP_STRESSES, Stresses};

/// A grid of state points, each run under one rheometer protocol. A missing
/// list takes the base run file's value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProtocolGrid {
    /// Packing fractions.
    #[serde(default)]
    pub phi: Option<Vec<f64>>,
    /// Attraction parameters `u` of Eq. 1.
    #[serde(default)]
    pub u: Option<Vec<f64>>,
    /// Numbers of disks.
    #[serde(default)]
    pub n: Option<Vec<usize>>,
    /// Seeds of the initial packings.
    #[serde(default)]
    pub seeds: Option<Vec<u64>>,
    /// The protocol and its list of drives.
    pub protocol: Protocol,
}

/// A rheometer protocol and the drives it sweeps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Protocol {
    /// Amplitude sweep: oscillatory shear `gamma_0 sin(omega t)` at one
    /// `omega`, a point per amplitude.
    Amplitude {
        /// Angular frequency `omega > 0` (1/time).
        omega: f64,
        /// Strain amplitudes `gamma_0 > 0`.
        amplitudes: Vec<f64>,
        /// Whole cycles per point (the first is left out of the means).
        #[serde(default = "default_cycles")]
        cycles: u32,
        /// Samples per cycle.
        #[serde(default = "default_samples_per_cycle")]
        samples_per_cycle: u32,
    },
    /// Frequency sweep: oscillatory shear at one amplitude, a point per
    /// `omega`.
    Frequency {
        /// Strain amplitude `gamma_0 > 0`.
        amplitude: f64,
        /// Angular frequencies `omega > 0` (1/time).
        omegas: Vec<f64>,
        /// Whole cycles per point (the first is left out of the means).
        #[serde(default = "default_cycles")]
        cycles: u32,
        /// Samples per cycle.
        #[serde(default = "default_samples_per_cycle")]
        samples_per_cycle: u32,
    },
    /// Creep: the shear stress held at `sigma_0` from a quiescent packing
    /// (the base run file needs `box_inertia`), a point per stress.
    Creep {
        /// Imposed stresses `sigma_0 > 0`.
        stresses: Vec<f64>,
        /// Length of each creep in time.
        time: f64,
        /// Samples over the creep.
        #[serde(default = "default_samples")]
        samples: u32,
        /// Length in time of a recovery at `sigma_0 = 0` after the creep
        /// (`None`: no recovery). It is sampled as often as the creep.
        #[serde(default)]
        recovery: Option<f64>,
    },
    /// Stress sweeps up and down (the base run file needs `box_inertia`):
    /// two points, each one run with one `Stress` stage a stress, every
    /// stage continuing from the previous one's state. `up` runs the
    /// stresses in increasing order from a quiescent packing, `down` in
    /// decreasing order, so that it starts by flowing at the largest.
    StressSweep {
        /// Imposed stresses `sigma_0 > 0`, distinct (in any order).
        stresses: Vec<f64>,
        /// Length in time of each stage.
        time_per_step: f64,
        /// Samples per stage.
        #[serde(default = "default_samples_per_step")]
        samples_per_step: u32,
        /// A stage flows when its mean rate over its second half exceeds
        /// this rate (1/time); otherwise it arrests.
        #[serde(default = "default_flow_threshold")]
        flow_threshold: f64,
    },
    /// Start-up of steady shear from a quiescent packing, a point per rate
    /// (and seed: the table has the seed averages).
    Startup {
        /// Shear rates `gammadot > 0`.
        rates: Vec<f64>,
        /// Strain of each start-up.
        strain: f64,
        /// Samples over the strain.
        #[serde(default = "default_samples")]
        samples: u32,
    },
}

fn default_cycles() -> u32 {
    4
}
fn default_samples_per_cycle() -> u32 {
    64
}
fn default_samples() -> u32 {
    400
}
fn default_samples_per_step() -> u32 {
    100
}
fn default_flow_threshold() -> f64 {
    1e-6
}

/// What a protocol point runs (beside its `phi, u, N, seed`; a start-up's
/// rate is the point's `gammadot`).
// A point is a small value passed around by copy; the stress sweep's list
// is inline (at most 32 stresses, 264 bytes).
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProtocolPoint {
    /// Oscillatory shear.
    Oscillation {
        /// Strain amplitude.
        amplitude: f64,
        /// Angular frequency.
        omega: f64,
        /// Whole cycles.
        cycles: u32,
        /// Samples per cycle.
        samples_per_cycle: u32,
    },
    /// Creep at a held stress.
    Creep {
        /// Imposed stress.
        sigma0: f64,
        /// Length in time.
        time: f64,
        /// Samples over the creep.
        samples: u32,
        /// Length of the recovery at `sigma_0 = 0` after it, if any.
        #[serde(default)]
        recovery: Option<f64>,
    },
    /// One direction of a stress sweep: a `Stress` stage per stress.
    StressSweep {
        /// Up or down.
        direction: Direction,
        /// The stresses in the order they run (increasing up, decreasing
        /// down).
        stresses: Stresses,
        /// Length in time of each stage.
        time_per_step: f64,
        /// Samples per stage.
        samples_per_step: u32,
        /// Flow threshold on a stage's mean rate over its second half.
        flow_threshold: f64,
    },
    /// Start-up of steady shear at the point's rate.
    Startup {
        /// Strain of the start-up.
        strain: f64,
        /// Samples over it.
        samples: u32,
    },
}

impl ProtocolPoint {
    /// The protocol's name in the table's `protocol` column.
    pub fn name(&self) -> &'static str {
        match self {
            ProtocolPoint::Oscillation { .. } => "oscillation",
            ProtocolPoint::Creep { .. } => "creep",
            ProtocolPoint::StressSweep { .. } => "stress_sweep",
            ProtocolPoint::Startup { .. } => "startup",
        }
    }

    /// The suffix of the point's id: `osc_g0.01_w0.00628_c4`,
    /// `creep_sig0.001_t10000` (`..._r5000` with a recovery of 5000),
    /// `sweep_up_sig1e-4to0.01_k5_t2000` (lowest and largest stress, their
    /// number, the time per stage), `startup_gd0.001_g2`.
    pub fn id_suffix(&self, gammadot: f64) -> String {
        match self {
            &ProtocolPoint::Oscillation {
                amplitude,
                omega,
                cycles,
                ..
            } => format!("osc_g{}_w{}_c{cycles}", num(amplitude), num(omega)),
            &ProtocolPoint::Creep {
                sigma0,
                time,
                recovery,
                ..
            } => {
                let base = format!("creep_sig{}_t{}", num(sigma0), num(time));
                match recovery {
                    Some(r) => format!("{base}_r{}", num(r)),
                    None => base,
                }
            }
            ProtocolPoint::StressSweep {
                direction,
                stresses,
                time_per_step,
                ..
            } => {
                let lo = stresses.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = stresses.iter().copied().fold(0.0, f64::max);
                format!(
                    "sweep_{}_sig{}to{}_k{}_t{}",
                    direction.name(),
                    num(lo),
                    num(hi),
                    stresses.len(),
                    num(*time_per_step)
                )
            }
            &ProtocolPoint::Startup { strain, .. } => {
                format!("startup_gd{}_g{}", num(gammadot), num(strain))
            }
        }
    }

    /// Orders points of one `(phi, u, N, seed)`: by protocol, then by its
    /// parameters.
    pub(crate) fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        let key = |p: &Self| -> (u8, f64, f64, f64) {
            match p {
                &ProtocolPoint::Oscillation {
                    amplitude, omega, ..
                } => (0, omega, amplitude, 0.0),
                &ProtocolPoint::Creep {
                    sigma0,
                    time,
                    recovery,
                    ..
                } => (1, sigma0, time, recovery.unwrap_or(-1.0)),
                &ProtocolPoint::Startup { strain, .. } => (2, strain, 0.0, 0.0),
                ProtocolPoint::StressSweep {
                    direction,
                    time_per_step,
                    stresses,
                    ..
                } => (
                    3,
                    *time_per_step,
                    stresses.len() as f64,
                    f64::from(*direction as u8),
                ),
            }
        };
        let (a, b) = (key(self), key(other));
        a.0.cmp(&b.0)
            .then(a.1.total_cmp(&b.1))
            .then(a.2.total_cmp(&b.2))
            .then(a.3.total_cmp(&b.3))
    }

    /// The point's run file from `base` (with `phi, n, seed, u` set):
    /// one stage of the protocol's drive, sampled as the protocol asks,
    /// `run.strain` the stage's length on the clock of `shear_rate`.
    pub(crate) fn apply(&self, c: &mut RunConfig, gammadot: f64) {
        let clock = c.shear_rate;
        let stress = |sigma0: f64, time: f64| Stage {
            drive: Drive::Stress(sigma0),
            strain: None,
            time: Some(time),
        };
        let (stages, time) = match self {
            &ProtocolPoint::Oscillation {
                amplitude,
                omega,
                cycles,
                samples_per_cycle,
            } => {
                let period = TAU / omega;
                let time = f64::from(cycles) * period;
                c.run.sample_every = clock * period / f64::from(samples_per_cycle);
                (
                    vec![Stage {
                        drive: Drive::Oscillatory { amplitude, omega },
                        strain: None,
                        time: Some(time),
                    }],
                    time,
                )
            }
            &ProtocolPoint::Creep {
                sigma0,
                time,
                samples,
                recovery,
            } => {
                c.run.sample_every = clock * time / f64::from(samples);
                let mut stages = vec![stress(sigma0, time)];
                if let Some(r) = recovery {
                    stages.push(stress(0.0, r));
                }
                (stages, time + recovery.unwrap_or(0.0))
            }
            ProtocolPoint::StressSweep {
                stresses,
                time_per_step,
                samples_per_step,
                ..
            } => {
                c.run.sample_every = clock * time_per_step / f64::from(*samples_per_step);
                (
                    stresses
                        .iter()
                        .map(|&s| stress(s, *time_per_step))
                        .collect(),
                    time_per_step * stresses.len() as f64,
                )
            }
            &ProtocolPoint::Startup { strain, samples } => {
                c.shear_rate = gammadot;
                c.run.sample_every = strain / f64::from(samples);
                (
                    vec![Stage {
                        drive: Drive::Rate(gammadot),
                        strain: Some(strain),
                        time: None,
                    }],
                    strain / gammadot,
                )
            }
        };
        c.stages = stages;
        c.run.strain = c.shear_rate * time;
        c.run.transient = 0.0;
    }
}

impl Protocol {
    /// The points of the protocol's list: `(gammadot, point)`, `gammadot`
    /// 0 but for a start-up.
    pub fn points(&self) -> Vec<(f64, ProtocolPoint)> {
        match self {
            Protocol::Amplitude {
                omega,
                amplitudes,
                cycles,
                samples_per_cycle,
            } => amplitudes
                .iter()
                .map(|&amplitude| {
                    (
                        0.0,
                        ProtocolPoint::Oscillation {
                            amplitude,
                            omega: *omega,
                            cycles: *cycles,
                            samples_per_cycle: *samples_per_cycle,
                        },
                    )
                })
                .collect(),
            Protocol::Frequency {
                amplitude,
                omegas,
                cycles,
                samples_per_cycle,
            } => omegas
                .iter()
                .map(|&omega| {
                    (
                        0.0,
                        ProtocolPoint::Oscillation {
                            amplitude: *amplitude,
                            omega,
                            cycles: *cycles,
                            samples_per_cycle: *samples_per_cycle,
                        },
                    )
                })
                .collect(),
            Protocol::Creep {
                stresses,
                time,
                samples,
                recovery,
            } => stresses
                .iter()
                .map(|&sigma0| {
                    (
                        0.0,
                        ProtocolPoint::Creep {
                            sigma0,
                            time: *time,
                            samples: *samples,
                            recovery: *recovery,
                        },
                    )
                })
                .collect(),
            Protocol::StressSweep {
                stresses,
                time_per_step,
                samples_per_step,
                flow_threshold,
            } => {
                let mut up = stresses.clone();
                up.sort_by(f64::total_cmp);
                let mut down = up.clone();
                down.reverse();
                let (up, down) = (Stresses::new(&up), Stresses::new(&down));
                [(Direction::Up, up), (Direction::Down, down)]
                    .into_iter()
                    .map(|(direction, stresses)| {
                        (
                            0.0,
                            ProtocolPoint::StressSweep {
                                direction,
                                stresses,
                                time_per_step: *time_per_step,
                                samples_per_step: *samples_per_step,
                                flow_threshold: *flow_threshold,
                            },
                        )
                    })
                    .collect()
            }
            Protocol::Startup {
                rates,
                strain,
                samples,
            } => rates
                .iter()
                .map(|&r| {
                    (
                        r,
                        ProtocolPoint::Startup {
                            strain: *strain,
                            samples: *samples,
                        },
                    )
                })
                .collect(),
        }
    }

    /// Checks the protocol's parameters; `at` is the grid's path
    /// (`protocols[k]`).
    fn validate(&self, at: &str, campaign: &Campaign) -> Result<(), CampaignError> {
        let field = |name: &str| format!("{at}.protocol.{name}");
        let positive = |name: &str, x: f64, what: &str| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(CampaignError::invalid(
                    field(name),
                    x,
                    format!("finite and > 0 ({what})"),
                ))
            }
        };
        let list = |name: &str, values: &[f64], what: &str| {
            if values.is_empty() {
                return Err(CampaignError::invalid(
                    field(name),
                    "[]",
                    format!("at least one value ({what})"),
                ));
            }
            for (i, &x) in values.iter().enumerate() {
                positive(&format!("{name}[{i}]"), x, what)?;
            }
            Ok(())
        };
        let blocks = campaign.base.run.blocks;
        // The summary averages over the stage's second half: 2 samples a block.
        let enough = |name: &str, value: u32, samples: f64, per: &str| {
            if samples / 2.0 >= 2.0 * blocks as f64 {
                Ok(())
            } else {
                Err(CampaignError::invalid(
                    field(name),
                    value,
                    format!(
                        "{per} >= {} so that the second half of a point holds 2 samples per block (base.run.blocks = {blocks})",
                        4 * blocks
                    ),
                ))
            }
        };
        let dt = campaign.base.integrator.dt;
        let every_step = |name: &str, samples: u32, time: f64| {
            if time / f64::from(samples) < dt {
                Err(CampaignError::invalid(
                    field(name),
                    samples,
                    format!(
                        "at most time / dt = {:.0}: a sample at most every step",
                        (time / dt).floor()
                    ),
                ))
            } else {
                Ok(())
            }
        };
        let needs_inertia = |kind: &str| {
            if campaign.base.box_inertia.is_none() {
                Err(CampaignError::invalid(
                    "base.box_inertia",
                    "None",
                    format!(
                        "Some(mu) with {at}.protocol {kind}: the stress-controlled rate needs the box's inertia (docs/protocols.md has its stability limit)"
                    ),
                ))
            } else {
                Ok(())
            }
        };
        match self {
            Protocol::Amplitude {
                omega,
                amplitudes,
                cycles,
                samples_per_cycle,
            }
            | Protocol::Frequency {
                amplitude: omega,
                omegas: amplitudes,
                cycles,
                samples_per_cycle,
            } => {
                let sweep_amplitude = matches!(self, Protocol::Amplitude { .. });
                let (one, many) = if sweep_amplitude {
                    ("omega", "amplitudes")
                } else {
                    ("amplitude", "omegas")
                };
                let (one_what, many_what) = if sweep_amplitude {
                    ("an angular frequency, 1/time", "strain amplitudes gamma_0")
                } else {
                    ("a strain amplitude gamma_0", "angular frequencies, 1/time")
                };
                positive(one, *omega, one_what)?;
                list(many, amplitudes, many_what)?;
                if *cycles < 2 {
                    return Err(CampaignError::invalid(
                        field("cycles"),
                        cycles,
                        "an integer >= 2 (the moduli's errors are over cycles; with 3 or more the first is left out)",
                    ));
                }
                if *samples_per_cycle < 16 {
                    return Err(CampaignError::invalid(
                        field("samples_per_cycle"),
                        samples_per_cycle,
                        "an integer >= 16 (the harmonic fit has 12 coefficients)",
                    ));
                }
                // A sample at most every step, a cycle at least 20 steps.
                let steps = f64::from(*samples_per_cycle).max(20.0);
                let fastest = TAU / (steps * dt);
                let omegas: Vec<f64> = if sweep_amplitude {
                    vec![*omega]
                } else {
                    amplitudes.clone()
                };
                for (i, &w) in omegas.iter().enumerate() {
                    if w > fastest {
                        let name = if sweep_amplitude {
                            "omega".to_owned()
                        } else {
                            format!("omegas[{i}]")
                        };
                        return Err(CampaignError::invalid(
                            field(&name),
                            w,
                            format!(
                                "0 < omega <= 2 pi / (max(samples_per_cycle, 20) dt) = {fastest:.4e}: a cycle of at least max(samples_per_cycle, 20) = {steps} steps at dt = {dt}"
                            ),
                        ));
                    }
                }
                enough(
                    "cycles",
                    *cycles,
                    f64::from(*cycles) * f64::from(*samples_per_cycle),
                    "cycles x samples_per_cycle",
                )?;
            }
            Protocol::Creep {
                stresses,
                time,
                samples,
                recovery,
            } => {
                list("stresses", stresses, "imposed shear stresses sigma_0")?;
                positive("time", *time, "the length of each creep in time")?;
                enough("samples", *samples, f64::from(*samples), "samples")?;
                every_step("samples", *samples, *time)?;
                if let Some(r) = *recovery {
                    if !(r.is_finite() && r > 0.0) {
                        return Err(CampaignError::invalid(
                            field("recovery"),
                            format!("Some({r})"),
                            "None or Some(time) with a finite time > 0 (the length of the recovery at sigma_0 = 0)",
                        ));
                    }
                    // The recovery is sampled as often as the creep.
                    let in_recovery = f64::from(*samples) * r / *time;
                    if in_recovery / 2.0 < 2.0 * blocks as f64 {
                        return Err(CampaignError::invalid(
                            field("recovery"),
                            format!("Some({r})"),
                            format!(
                                "Some(time) with time >= {:.4e} = 4 base.run.blocks time / samples: the recovery, sampled as often as the creep, needs 2 samples per block in its second half (base.run.blocks = {blocks})",
                                4.0 * blocks as f64 * *time / f64::from(*samples)
                            ),
                        ));
                    }
                }
                needs_inertia("Creep")?;
            }
            Protocol::StressSweep {
                stresses,
                time_per_step: time,
                samples_per_step: per_step,
                flow_threshold: threshold,
            } => {
                list("stresses", stresses, "imposed shear stresses sigma_0")?;
                if stresses.len() > MAX_SWEEP_STRESSES {
                    return Err(CampaignError::invalid(
                        field("stresses"),
                        format!("{} stresses", stresses.len()),
                        format!("at most {MAX_SWEEP_STRESSES} stresses (one stage each)"),
                    ));
                }
                let mut sorted = stresses.clone();
                sorted.sort_by(f64::total_cmp);
                if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
                    return Err(CampaignError::invalid(
                        field("stresses"),
                        format!("{stresses:?}"),
                        format!(
                            "distinct stresses (sigma_0 = {} appears twice): each is one stage of the sweep",
                            w[0]
                        ),
                    ));
                }
                positive(
                    "time_per_step",
                    *time,
                    "the length in time of each stage of the sweep",
                )?;
                positive(
                    "flow_threshold",
                    *threshold,
                    "the mean rate over a stage's second half above which it flows, 1/time",
                )?;
                enough(
                    "samples_per_step",
                    *per_step,
                    f64::from(*per_step),
                    "samples_per_step",
                )?;
                every_step("samples_per_step", *per_step, *time)?;
                needs_inertia("StressSweep")?;
            }
            Protocol::Startup {
                rates,
                strain,
                samples,
            } => {
                list("rates", rates, "shear rates gammadot")?;
                positive("strain", *strain, "the strain of each start-up")?;
                enough("samples", *samples, f64::from(*samples), "samples")?;
                let fastest = rates.iter().copied().fold(0.0, f64::max);
                if *strain / f64::from(*samples) < fastest * dt * (1.0 - 1e-9) {
                    return Err(CampaignError::invalid(
                        field("samples"),
                        samples,
                        format!(
                            "at most strain / (gammadot dt) = {:.0} at the fastest rate {fastest:e}: a sample at most every step",
                            (*strain / (fastest * dt)).floor()
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

impl ProtocolGrid {
    /// Checks the grid; `k` is its index in `protocols`.
    pub(crate) fn validate(&self, k: usize, campaign: &Campaign) -> Result<(), CampaignError> {
        let at = format!("protocols[{k}]");
        let b = &campaign.base;
        if !matches!(b.boundary, BoundarySpec::LeesEdwards) {
            return Err(CampaignError::invalid(
                "base.boundary",
                "Walls(..)",
                format!(
                    "LeesEdwards with {at}: the protocol grids run under Lees-Edwards (oscillation, homogeneous stress control)"
                ),
            ));
        }
        if !b.stages.is_empty() {
            return Err(CampaignError::invalid(
                "base.stages",
                format!("{} stages", b.stages.len()),
                format!("[] with {at}: each protocol point's stage is set by its protocol"),
            ));
        }
        if b.start.is_some() {
            return Err(CampaignError::invalid(
                "base.start",
                format!("{:?}", b.start),
                format!("None with {at}: protocol points start from a fresh packing"),
            ));
        }
        let grid = crate::spec::Grid {
            phi: self.phi.clone(),
            u: self.u.clone(),
            gammadot: vec![1.0],
            n: self.n.clone(),
            seeds: self.seeds.clone(),
        };
        grid.validate_lists(&at, campaign)?;
        self.protocol.validate(&at, campaign)
    }
}
