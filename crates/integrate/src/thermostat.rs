//! Thermostats: a finite temperature `T` (units `eps`, `k_B = 1`) for the
//! otherwise athermal dynamics.
//!
//! A thermostat acts once per step, as a velocity update after the
//! deterministic step (the `O` part of a splitting): the step is
//! `B A B O`, the deterministic velocity Verlet step of the scheme (half-kick,
//! drift with the box, forces, second half-kick and the scheme's damping)
//! followed by the thermostat's exact Ornstein-Uhlenbeck update of the
//! velocities. Repeated, `... B A B O B A B O ...` is the `O B A B O` splitting
//! (two half `O` steps compose into one exact full `O` step), whose positions
//! sample the Boltzmann distribution to second order in `dt` for a
//! conservative force. The forces stored for the next half-kick are not
//! recomputed after `O`: with a velocity-dependent pair damping the first
//! half-kick of the next step uses the damping of the pre-`O` velocities (a
//! first-order lag; damping and thermostat together are in any case not an
//! equilibrium).
//!
//! All velocities are peculiar, `c = v - gammadot y x_hat`, so both
//! thermostats leave the imposed Lees-Edwards streaming profile alone:
//!
//! - [`Langevin`]: per disk, `c <- a c + sqrt((1 - a^2) T / m) xi` with
//!   `a = exp(-friction dt)` (the friction is a rate, units 1/time), `xi`
//!   two standard normal numbers. Exact for the Ornstein-Uhlenbeck
//!   process `dc = -friction c dt + sqrt(2 friction T / m) dW`. It assumes the
//!   streaming profile `gammadot y`, which between rough walls is not known in
//!   advance: [`Thermostat::check`] refuses it there.
//! - [`Dpd`]: per pair within the cutoff `r_c`, along the pair's unit vector
//!   `e`, the dissipative force `-gamma w(r)^2 (e . v_ij) e` and the random
//!   force `sigma w(r) theta e`, `w(r) = 1 - r / r_c`, `sigma^2 = 2 gamma T`
//!   (fluctuation-dissipation), `v_ij` the lab-frame relative velocity
//!   (Galilean invariant: the shear profile emerges, it is not imposed). Each
//!   pair's normal relative velocity `u = e . v_ij` is updated in turn by the
//!   exact solution of its Ornstein-Uhlenbeck process,
//!   `u <- a u + sqrt((1 - a^2) T / mu) xi`, `a = exp(-gamma w^2 dt / mu)`,
//!   `mu = m_i m_j / (m_i + m_j)`, the impulse `mu (u' - u) e` going to `i` and
//!   its opposite to `j` (a Shardlow-type sequential pairwise step): total
//!   momentum is conserved to rounding, and the update is stable for any
//!   `gamma dt`. The pairs are taken in the list's order (`i` ascending, then
//!   `j`, by the current index), which depends only on the state. It is
//!   refused between rough walls too: its impulses on wall disks would not
//!   reach the walls' force balance.
//!
//! Random numbers come from a counter-based hash ([`hash`], splitmix64
//! rounds) of the run's seed, the step and the disks' ids
//! ([`crate::Particles::id`], smaller id first for a pair), not from a
//! generator with state: a run gives the same bits on any number of threads,
//! and a run resumed from a checkpoint (whose state holds the step counter
//! and the ids) gives the same bits as one that never stopped.

use crate::{IntegrateError, Particles};
use rheodisk_boundary::{Boundary, Vec2};
use rheodisk_potential::PairPotential;
use serde::{Deserialize, Serialize};

/// One interacting pair as a pairwise thermostat sees it: the pairs with
/// `r < range(d_ij)` at the end of a step, in the list's order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThermostatPair {
    /// First disk (current index).
    pub i: u32,
    /// Second disk (current index).
    pub j: u32,
    /// Minimum-image separation `r_i - r_j'`.
    pub dr: Vec2,
    /// Distance `|dr|`.
    pub r: f64,
    /// The potential's interaction range for this pair, `range(d_ij)`.
    pub range: f64,
    /// Normal component of the streaming-velocity difference,
    /// `e . (gammadot dr_y x_hat)`: the pair's lab-frame normal relative
    /// velocity is `e . (c_i - c_j)` plus this.
    pub stream: f64,
}

/// What a thermostat changes and sees in one step.
#[derive(Debug)]
pub struct ThermostatStep<'a> {
    /// Peculiar velocities, updated in place.
    pub vel: &'a mut [Vec2],
    /// Masses.
    pub mass: &'a [f64],
    /// Disk ids (stable through re-sorts), for the random numbers.
    pub id: &'a [u32],
    /// The step just done (numbered from 1).
    pub step: u64,
    /// Timestep.
    pub dt: f64,
    /// The interacting pairs (empty unless [`Thermostat::pairwise`]).
    pub pairs: &'a [ThermostatPair],
}

/// What a thermostat is checked against when an integrator takes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThermostatSetup {
    /// The box has rough walls.
    pub walls: bool,
    /// The interaction range of the closest pair type, `range(d_min)`: every
    /// pair closer than this is in the neighbour list's active pairs.
    pub min_range: f64,
}

/// A velocity update once per step that holds the system at a temperature.
///
/// Called once per step through a trait object (one dynamic call a step).
/// Implementations must be deterministic functions of their inputs (draw
/// random numbers with [`gaussian`] or [`gaussian_pair`] of a [`hash`] of
/// the step and ids),
/// so that runs are independent of the thread count and resume exactly.
pub trait Thermostat: std::fmt::Debug + Send + Sync {
    /// The target temperature `T` (units `eps`).
    fn temperature(&self) -> f64;
    /// True when [`Thermostat::apply`] needs the interacting pairs.
    fn pairwise(&self) -> bool {
        false
    }
    /// Refuses a setup the thermostat cannot work in.
    fn check(&self, setup: &ThermostatSetup) -> Result<(), IntegrateError>;
    /// The update of one step. Returns the virial `[xx, yy, xy]` of the
    /// pair impulses over `dt` (`sum_pairs dr_a J_b / dt`; zeros for a
    /// thermostat without pair forces).
    fn apply(&self, step: &mut ThermostatStep<'_>) -> [f64; 3];
}

/// Checks a temperature and a friction.
fn check_common(temperature: f64, friction: f64) -> Result<(), IntegrateError> {
    if !(temperature.is_finite() && temperature >= 0.0) {
        return Err(IntegrateError::BadSetting {
            name: "thermostat.temperature",
            value: temperature,
            allowed: "finite and >= 0",
        });
    }
    if !(friction.is_finite() && friction > 0.0) {
        return Err(IntegrateError::BadSetting {
            name: "thermostat.friction",
            value: friction,
            allowed: "finite and > 0",
        });
    }
    Ok(())
}

/// Langevin thermostat on the peculiar velocities.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Langevin {
    /// Temperature `T >= 0` (units `eps`).
    pub temperature: f64,
    /// Friction rate `> 0` (units 1/time): velocities relax as
    /// `exp(-friction t)`.
    pub friction: f64,
    /// Seed of the random numbers.
    pub seed: u64,
}

impl Thermostat for Langevin {
    fn temperature(&self) -> f64 {
        self.temperature
    }

    fn check(&self, setup: &ThermostatSetup) -> Result<(), IntegrateError> {
        check_common(self.temperature, self.friction)?;
        if setup.walls {
            return Err(IntegrateError::BadSetting {
                name: "thermostat",
                value: self.temperature,
                allowed: "no Langevin thermostat between rough walls (it needs the streaming profile, which walls do not impose); use Dpd",
            });
        }
        Ok(())
    }

    fn apply(&self, s: &mut ThermostatStep<'_>) -> [f64; 3] {
        let a = (-self.friction * s.dt).exp();
        let kick = (1.0 - a * a).max(0.0) * self.temperature;
        for ((c, &m), &id) in s.vel.iter_mut().zip(s.mass).zip(s.id) {
            let (gx, gy) = gaussian_pair(hash(self.seed, LANGEVIN_STREAM, s.step, u64::from(id)));
            let width = (kick / m).sqrt();
            *c = *c * a + Vec2::new(gx, gy) * width;
        }
        [0.0; 3]
    }
}

/// Dissipative-particle-dynamics thermostat: pairwise, momentum conserving.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Dpd {
    /// Temperature `T >= 0` (units `eps`).
    pub temperature: f64,
    /// Pair friction `gamma > 0` (units `m / time`); the random force's
    /// amplitude is `sigma = sqrt(2 gamma T)`.
    pub friction: f64,
    /// Cutoff `r_c` of the weight `w(r) = 1 - r / r_c` (units `d_s`);
    /// `None`: each pair's interaction range `range(d_ij)`. A given cutoff
    /// must be at most the closest pair type's range (see
    /// [`ThermostatSetup::min_range`]).
    pub cutoff: Option<f64>,
    /// Seed of the random numbers.
    pub seed: u64,
}

impl Thermostat for Dpd {
    fn temperature(&self) -> f64 {
        self.temperature
    }

    fn pairwise(&self) -> bool {
        true
    }

    fn check(&self, setup: &ThermostatSetup) -> Result<(), IntegrateError> {
        check_common(self.temperature, self.friction)?;
        if let Some(rc) = self.cutoff
            && !(rc > 0.0 && rc <= setup.min_range)
        {
            return Err(IntegrateError::BadSetting {
                name: "thermostat.Dpd.cutoff",
                value: rc,
                allowed: "0 < cutoff <= the interaction range of the closest pair type (the pairs the neighbour list guarantees)",
            });
        }
        if setup.walls {
            return Err(IntegrateError::BadSetting {
                name: "thermostat",
                value: self.temperature,
                allowed: "no thermostat between rough walls yet (the DPD impulses on wall disks would not reach the walls' force balance)",
            });
        }
        Ok(())
    }

    fn apply(&self, s: &mut ThermostatStep<'_>) -> [f64; 3] {
        let mut virial = [0.0; 3];
        let inv_dt = 1.0 / s.dt;
        for p in s.pairs {
            let rc = self.cutoff.unwrap_or(p.range);
            if !(p.r < rc) || p.r == 0.0 {
                continue;
            }
            let (i, j) = (p.i as usize, p.j as usize);
            let e = p.dr / p.r;
            let w = 1.0 - p.r / rc;
            let (mi, mj) = (s.mass[i], s.mass[j]);
            let mu = mi * mj / (mi + mj);
            let u = e.dot(&(s.vel[i] - s.vel[j])) + p.stream;
            let a = (-self.friction * w * w * s.dt / mu).exp();
            let (lo, hi) = {
                let (x, y) = (s.id[i], s.id[j]);
                (x.min(y), x.max(y))
            };
            let key = (u64::from(lo) << 32) | u64::from(hi);
            let xi = gaussian(hash(self.seed, DPD_STREAM, s.step, key));
            let u_new = a * u + ((1.0 - a * a).max(0.0) * self.temperature / mu).sqrt() * xi;
            let impulse = e * (mu * (u_new - u));
            s.vel[i] += impulse / mi;
            s.vel[j] -= impulse / mj;
            let f = impulse * inv_dt;
            virial[0] += p.dr.x * f.x;
            virial[1] += p.dr.y * f.y;
            virial[2] += p.dr.x * f.y;
        }
        virial
    }
}

/// Stream tags keeping the two thermostats' random numbers apart.
const LANGEVIN_STREAM: u64 = 0x4c41_4e47;
const DPD_STREAM: u64 = 0x0044_5044;

/// The splitmix64 finaliser: a bijective mix of 64 bits.
#[inline(always)]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A counter-based hash of `(seed, stream, step, key)`: splitmix64 rounds,
/// each word added to the running hash with the golden-ratio increment
/// before a mix. The random numbers of a thermostat are functions of it.
#[inline]
pub fn hash(seed: u64, stream: u64, step: u64, key: u64) -> u64 {
    const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut h = mix(seed.wrapping_add(GOLDEN));
    for word in [stream, step, key] {
        h = mix(h.wrapping_add(word).wrapping_add(GOLDEN));
    }
    h
}

/// Two independent standard normal numbers from one hash (Box-Muller, on
/// two 53-bit uniforms drawn from `h` and a further mix of it).
#[inline]
pub fn gaussian_pair(h: u64) -> (f64, f64) {
    let (u1, u2) = uniforms(h);
    let radius = (-2.0 * u1.ln()).sqrt();
    let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
    (radius * c, radius * s)
}

/// One standard normal number from one hash (the cosine branch of
/// [`gaussian_pair`]).
#[inline]
pub fn gaussian(h: u64) -> f64 {
    let (u1, u2) = uniforms(h);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Two uniforms from one hash: `u1` in `(0, 1]` from `h`, `u2` in `[0, 1)`
/// from a further mix of it, 53 bits each.
#[inline(always)]
fn uniforms(h: u64) -> (f64, f64) {
    const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
    let h2 = mix(h ^ 0x5851_f42d_4c95_7f2d);
    (((h >> 11) + 1) as f64 * SCALE, (h2 >> 11) as f64 * SCALE)
}

/// Kinetic and configurational temperature of a state.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Temperatures {
    /// `sum_i m_i |c_i - c_cm|^2 / (2 (N - 1))` over the `N` mobile disks,
    /// with the peculiar velocities `c` and their mass-weighted mean `c_cm`:
    /// `2 (N - 1)` degrees of freedom, the mean momentum's two removed (an
    /// unbiased estimate of `T` for Langevin, where the momentum
    /// fluctuates, and for DPD, which conserves it).
    pub kinetic: f64,
    /// `sum_i |F_i|^2 / sum_i lap_i U`, with `F_i` the conservative force
    /// and `U` the potential energy (NaN where the Laplacian sum is zero).
    pub configurational: f64,
}

/// The kinetic temperature of [`Temperatures::kinetic`] (0 for one disk).
pub fn kinetic_temperature(p: &Particles) -> f64 {
    let (mut m_total, mut momentum) = (0.0, Vec2::zeros());
    let mut count = 0usize;
    for i in (0..p.len()).filter(|&i| p.is_mobile(i)) {
        m_total += p.mass[i];
        momentum += p.vel[i] * p.mass[i];
        count += 1;
    }
    if count < 2 {
        return 0.0;
    }
    let mean = momentum / m_total;
    let twice_kinetic: f64 = (0..p.len())
        .filter(|&i| p.is_mobile(i))
        .map(|i| p.mass[i] * (p.vel[i] - mean).norm_squared())
        .sum();
    twice_kinetic / (2.0 * (count as f64 - 1.0))
}

/// The two sums of the configurational temperature over the pairs `pairs`
/// (each once, every pair closer than its range among them):
/// `(sum_i |F_i|^2, sum_i lap_i U)`, the conservative forces gathered into
/// `force` (overwritten). In 2D a pair at distance `r` adds
/// `2 (V''(r) + V'(r) / r)` to the Laplacian sum (`lap` of `V(|r_i - r_j|)`
/// with respect to `r_i` is `V'' + V'/r`, and as much with respect to
/// `r_j`). Wall disks' forces are left out of the force sum, and a pair
/// adds to the Laplacian once for each mobile disk it has.
pub fn configurational_sums<P: PairPotential, B: Boundary>(
    p: &Particles,
    pairs: impl Iterator<Item = (usize, usize)>,
    potential: &P,
    boundary: &B,
    force: &mut Vec<Vec2>,
) -> (f64, f64) {
    force.clear();
    force.resize(p.len(), Vec2::zeros());
    let mut laplacian = 0.0;
    for (i, j) in pairs {
        let dr = boundary.min_image(p.pos[i] - p.pos[j]);
        let r = dr.norm();
        let d_ij = 0.5 * (p.diameter[i] + p.diameter[j]);
        if !(r < potential.range(d_ij)) || r == 0.0 {
            continue;
        }
        let eval = potential.eval(r, d_ij);
        // eval.force = -V'(r) along r_hat.
        let f = dr * (eval.force / r);
        force[i] += f;
        force[j] -= f;
        let lap = potential.curvature(r, d_ij) - eval.force / r;
        let sides = usize::from(p.is_mobile(i)) + usize::from(p.is_mobile(j));
        laplacian += sides as f64 * lap;
    }
    let f2 = (0..p.len())
        .filter(|&i| p.is_mobile(i))
        .map(|i| force[i].norm_squared())
        .sum();
    (f2, laplacian)
}

/// The pairs of `pairs` closer than their interaction range, as
/// [`ThermostatPair`]s, appended to `out` in the order given.
pub fn interacting_pairs<P: PairPotential, B: Boundary>(
    p: &Particles,
    pairs: impl Iterator<Item = (usize, usize)>,
    potential: &P,
    boundary: &B,
    out: &mut Vec<ThermostatPair>,
) {
    for (i, j) in pairs {
        let dr = boundary.min_image(p.pos[i] - p.pos[j]);
        let r2 = dr.norm_squared();
        let range = potential.range(0.5 * (p.diameter[i] + p.diameter[j]));
        if r2 < range * range && r2 > 0.0 {
            let r = r2.sqrt();
            out.push(ThermostatPair {
                i: i as u32,
                j: j as u32,
                dr,
                r,
                range,
                stream: boundary.relative_streaming_velocity(dr).dot(&dr) / r,
            });
        }
    }
}

/// Both temperatures of a state over the pairs `pairs` (each once, every
/// pair closer than its range among them).
pub fn temperatures<P: PairPotential, B: Boundary>(
    p: &Particles,
    pairs: impl Iterator<Item = (usize, usize)>,
    potential: &P,
    boundary: &B,
) -> Temperatures {
    let mut force = Vec::new();
    let (f2, lap) = configurational_sums(p, pairs, potential, boundary, &mut force);
    Temperatures {
        kinetic: kinetic_temperature(p),
        configurational: if lap != 0.0 { f2 / lap } else { f64::NAN },
    }
}
