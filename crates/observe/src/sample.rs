//! One row of the time series and the observer that records them.

use crate::{LedgerSample, Observer, Snapshot};
use serde::{Deserialize, Serialize};

/// Instantaneous observables of one observed step. Stresses and pressures in
/// units of `eps / d_s^2`; `sigma = -P_xy`, `p = (P_xx + P_yy) / 2`, with the
/// pressure tensor `P = (1/A)[sum m c c + sum_pairs r_ij F_ij]` (peculiar
/// velocities, all pair forces).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Sample {
    /// Accumulated strain.
    pub strain: f64,
    /// Time.
    pub time: f64,
    /// Total shear stress.
    pub sigma: f64,
    /// Kinetic part of the shear stress.
    pub sigma_kinetic: f64,
    /// Conservative pair part of the shear stress.
    pub sigma_conservative: f64,
    /// Dissipative pair part of the shear stress.
    pub sigma_dissipative: f64,
    /// Total pressure.
    pub pressure: f64,
    /// Kinetic part of the pressure.
    pub pressure_kinetic: f64,
    /// Conservative pair part of the pressure.
    pub pressure_conservative: f64,
    /// Dissipative pair part of the pressure.
    pub pressure_dissipative: f64,
    /// Coordination number: neighbours within the interaction range per particle.
    pub z: f64,
    /// Overlapping contacts (`r < d_ij`) per particle.
    pub z_contact: f64,
    /// Potential energy per particle.
    pub energy_potential: f64,
    /// Peculiar kinetic energy per particle.
    pub energy_kinetic: f64,
    /// Power put in by the shear, `sigma gammadot A`.
    pub power_in: f64,
    /// Power dissipated by the pair damping.
    pub dissipation: f64,
    /// Between rough walls: the walls' state (zero otherwise).
    #[serde(default)]
    pub walls: WallSample,
    /// With the energy ledger: its running totals (zero otherwise).
    #[serde(default)]
    pub ledger: LedgerSample,
}

/// The rough walls at one sample: the top wall's motion and the force the
/// mobile disks exert on each wall (along `x`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WallSample {
    /// Wall strain rate `gammadot_w = v_w / l_y`.
    pub gammadot_w: f64,
    /// Top wall velocity `v_w`.
    pub velocity: f64,
    /// Top wall displacement since the start.
    pub displacement: f64,
    /// `x` force of the disks on the bottom wall.
    pub force_bottom: f64,
    /// `x` force of the disks on the top wall.
    pub force_top: f64,
    /// Shear stress the walls transmit, `(F_bottom - F_top) / (2 L_x)`.
    pub sigma_wall: f64,
}

impl WallSample {
    /// Column names, in the order of [`WallSample::values`].
    pub const COLUMNS: [&'static str; 6] = [
        "gammadot_w",
        "wall_velocity",
        "wall_displacement",
        "wall_force_bottom",
        "wall_force_top",
        "sigma_wall",
    ];

    /// The values, in the order of [`WallSample::COLUMNS`].
    pub fn values(&self) -> [f64; 6] {
        [
            self.gammadot_w,
            self.velocity,
            self.displacement,
            self.force_bottom,
            self.force_top,
            self.sigma_wall,
        ]
    }
}

impl Sample {
    /// Column names, in the order of [`Sample::values`].
    pub const COLUMNS: [&'static str; 16] = [
        "strain",
        "time",
        "sigma",
        "sigma_kinetic",
        "sigma_conservative",
        "sigma_dissipative",
        "pressure",
        "pressure_kinetic",
        "pressure_conservative",
        "pressure_dissipative",
        "z",
        "z_contact",
        "energy_potential",
        "energy_kinetic",
        "power_in",
        "dissipation",
    ];

    /// The values, in the order of [`Sample::COLUMNS`].
    pub fn values(&self) -> [f64; 16] {
        [
            self.strain,
            self.time,
            self.sigma,
            self.sigma_kinetic,
            self.sigma_conservative,
            self.sigma_dissipative,
            self.pressure,
            self.pressure_kinetic,
            self.pressure_conservative,
            self.pressure_dissipative,
            self.z,
            self.z_contact,
            self.energy_potential,
            self.energy_kinetic,
            self.power_in,
            self.dissipation,
        ]
    }

    /// The observables of a snapshot.
    pub fn from_snapshot(s: &Snapshot<'_>) -> Self {
        let area = s.area();
        let p = s.particles;
        let mut kin = [0.0; 3];
        let mut ekin = 0.0;
        for (i, (c, m)) in p.vel.iter().zip(&p.mass).enumerate() {
            if !p.is_mobile(i) {
                continue;
            }
            kin[0] += m * c.x * c.x;
            kin[1] += m * c.y * c.y;
            kin[2] += m * c.x * c.y;
            ekin += 0.5 * m * c.norm_squared();
        }
        let wc = s.sums.virial_conservative;
        let wd = s.sums.virial_dissipative;
        let sigma_kinetic = -kin[2] / area;
        let sigma_conservative = -wc[2] / area;
        let sigma_dissipative = -wd[2] / area;
        let pressure_of = |w: [f64; 3]| 0.5 * (w[0] + w[1]) / area;
        let sigma = sigma_kinetic + sigma_conservative + sigma_dissipative;
        let (pk, pc, pd) = (pressure_of(kin), pressure_of(wc), pressure_of(wd));
        // Power in: the imposed shear under Lees-Edwards; between walls,
        // the work of the walls on the disks, -(F_b . v_b + F_t . v_t).
        let (power_in, walls) = match s.walls {
            None => (sigma * s.shear_rate * area, WallSample::default()),
            Some(w) => {
                let [fb, ft] = w.force();
                let power = -(fb.dot(&w.velocity(0)) + ft.dot(&w.velocity(1)));
                let sample = WallSample {
                    gammadot_w: w.wall_rate(),
                    velocity: w.top_velocity(),
                    displacement: w.displacement(),
                    force_bottom: fb.x,
                    force_top: ft.x,
                    sigma_wall: (fb.x - ft.x) / (2.0 * s.box_lengths.0),
                };
                (power, sample)
            }
        };
        let n = p.mobile_count() as f64;
        let ledger = s.ledger.map_or(LedgerSample::default(), |l| LedgerSample {
            work_in: l.work / n,
            dissipated: l.dissipated / n,
            heat_in: l.heat / n,
        });
        Self {
            strain: s.strain,
            time: s.time,
            sigma,
            sigma_kinetic,
            sigma_conservative,
            sigma_dissipative,
            pressure: pk + pc + pd,
            pressure_kinetic: pk,
            pressure_conservative: pc,
            pressure_dissipative: pd,
            z: 2.0 * s.sums.interacting as f64 / n,
            z_contact: 2.0 * s.sums.overlapping as f64 / n,
            energy_potential: s.sums.energy / n,
            energy_kinetic: ekin / n,
            power_in,
            dissipation: s.sums.dissipation,
            walls,
            ledger,
        }
    }
}

/// Records a [`Sample`] at every observed step.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Thermo {
    /// The samples, in time order.
    pub samples: Vec<Sample>,
}

impl Observer for Thermo {
    fn observe(&mut self, snapshot: &Snapshot<'_>) {
        self.samples.push(Sample::from_snapshot(snapshot));
    }
}
