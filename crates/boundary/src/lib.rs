//! Simulation boxes for 2D disks: [`Periodic`], [`LeesEdwards`] shear, and
//! rough [`Walls`] driven at imposed rate or imposed force.
//!
//! The box is `[0, L_x) x [0, L_y)`. Velocities in rheodisk are *peculiar*
//! velocities `c = v - u(r)` relative to the streaming profile
//! `u(r) = gammadot y x_hat` (origin at `y = 0`). Under Lees-Edwards the image
//! above the box is shifted by `offset` in `x` and moves with
//! `gammadot L_y x_hat`; the peculiar velocity is continuous across that
//! boundary, so wrapping changes positions only.
//!
//! [`Boundary::min_image`] is the one minimum-image routine of the program:
//! forces, damping, neighbour lists and observers all call it.

#![warn(missing_docs)]

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// A position or separation in the plane.
pub type Vec2 = Vector2<f64>;

/// Geometry and driving of the simulation box, as seen by the pair loop and
/// the integrator.
pub trait Boundary: Copy + Send + Sync + std::fmt::Debug {
    /// Box length in `x`.
    fn lx(&self) -> f64;
    /// Box length in `y`.
    fn ly(&self) -> f64;
    /// Box area `L_x L_y`.
    fn area(&self) -> f64 {
        self.lx() * self.ly()
    }
    /// Imposed shear rate `gammadot` (zero for a periodic box). Units 1/time.
    fn shear_rate(&self) -> f64;
    /// Accumulated strain since the start of the run (not wrapped).
    fn strain(&self) -> f64;
    /// `x` shift of the image above the box, kept in `[-L_x/2, L_x/2)`.
    fn offset(&self) -> f64;

    /// Minimum-image form of a separation `dr = r_i - r_j`: the vector
    /// `r_i - r_j'` to the nearest image `j'` of `j`. Exact for `|r_ij'|`
    /// below half of the shorter box length.
    #[inline(always)]
    fn min_image(&self, mut dr: Vec2) -> Vec2 {
        let (lx, ly) = (self.lx(), self.ly());
        // Multiplying by the inverse (hoisted out of pair loops by the
        // compiler) only decides which image is nearest; the separation
        // itself is shifted by exact multiples of the box lengths.
        let n = nearest_integer(dr.y * (1.0 / ly));
        dr.y -= n * ly;
        dr.x -= n * self.offset();
        dr.x -= nearest_integer(dr.x * (1.0 / lx)) * lx;
        dr
    }

    /// Streaming velocity at position `r`: `gammadot y x_hat`.
    #[inline(always)]
    fn streaming_velocity(&self, r: Vec2) -> Vec2 {
        Vec2::new(self.shear_rate() * r.y, 0.0)
    }

    /// Streaming-velocity difference `u(r_i) - u(r_j')` of a pair with
    /// minimum-image separation `dr`: `gammadot dr_y x_hat`. The lab-frame
    /// relative velocity is `c_i - c_j` plus this.
    #[inline(always)]
    fn relative_streaming_velocity(&self, dr: Vec2) -> Vec2 {
        Vec2::new(self.shear_rate() * dr.y, 0.0)
    }

    /// Maps `r` into the primary box. Crossing the top (bottom) edge shifts
    /// `x` by `-offset` (`+offset`). Peculiar velocities are unchanged.
    #[inline(always)]
    fn wrap(&self, r: &mut Vec2) {
        let (lx, ly) = (self.lx(), self.ly());
        let n = floor_select(r.y * (1.0 / ly));
        r.y -= n * ly;
        r.x -= n * self.offset();
        r.x -= floor_select(r.x * (1.0 / lx)) * lx;
        // Round-off can leave a coordinate at exactly the upper edge or just
        // below zero.
        r.x = into_edge(r.x, lx);
        r.y = into_edge(r.y, ly);
    }

    /// Advances the imposed strain by `gammadot dt` (under [`Walls`]: moves
    /// the top wall by `v_w dt`; under an oscillating [`LeesEdwards`] box:
    /// to `gamma(t + dt)`).
    fn advance(&mut self, dt: f64);

    /// The streaming rate the positions drift with over the next step of
    /// `dt`: the strain increment of [`Boundary::advance`] over `dt`, so that
    /// the affine part of the motion follows the box exactly. The constant
    /// [`Boundary::shear_rate`] unless the rate changes in time.
    #[inline(always)]
    fn drift_rate(&self, dt: f64) -> f64 {
        let _ = dt;
        self.shear_rate()
    }

    /// The strain path length `int |dgamma|` since the start of the drive,
    /// for a box whose strain does not grow monotonically (an oscillation,
    /// a controlled rate); `None` when the strain itself is monotone. The
    /// neighbour list's rebuild criterion must use it, not the net strain:
    /// an oscillation returns the strain to where the list was built while
    /// the pairs have been sheared back and forth.
    fn strain_travel(&self) -> Option<f64> {
        None
    }

    /// True when the rate is a dynamical variable held at a target stress:
    /// the integrator then measures the shear stress at the end of every
    /// step and hands it to [`Boundary::feed_stress`].
    fn controls_stress(&self) -> bool {
        false
    }

    /// The end of a step of `dt` whose measured shear stress was `sigma`
    /// (`-P_xy`, kinetic and all pair parts), for a box that controls the
    /// stress; a no-op otherwise.
    fn feed_stress(&mut self, dt: f64, sigma: f64) {
        let _ = (dt, sigma);
    }

    /// The Lees-Edwards box, if this is one.
    fn lees_edwards(&self) -> Option<&LeesEdwards> {
        None
    }

    /// The Lees-Edwards box, to change its drive (`None` for other boxes).
    fn lees_edwards_mut(&mut self) -> Option<&mut LeesEdwards> {
        None
    }

    /// The rough walls of this boundary, if it has any. The integrator
    /// freezes the disks tagged as wall disks, moves them with their wall,
    /// and hands each step's force on the walls to [`Walls::end_step`].
    fn walls(&self) -> Option<&Walls> {
        None
    }

    /// Mutable access to the walls, if any.
    fn walls_mut(&mut self) -> Option<&mut Walls> {
        None
    }
}

/// Nearest integer to `x` (ties to even), for `|x| < 2^51`: adding and
/// removing `1.5 * 2^52` rounds in the floating-point unit, without the libm
/// call that `f64::round` compiles to on baseline x86-64.
#[inline(always)]
pub fn nearest_integer(x: f64) -> f64 {
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    (x + SHIFT) - SHIFT
}

/// `floor(x)` for `|x| < 2^63` through an integer truncation (NaN gives 0),
/// without a libm call.
#[inline(always)]
pub fn floor(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x { t - 1.0 } else { t }
}

/// `floor(x)` for `|x| < 2^51` from [`nearest_integer`] and a select: the
/// same value as [`floor`], in arithmetic that vectorises (no conversion to
/// an integer). NaN stays NaN.
#[inline(always)]
fn floor_select(x: f64) -> f64 {
    let n = nearest_integer(x);
    if n > x { n - 1.0 } else { n }
}

/// Moves a coordinate already within one round-off of `[0, l)` into it.
#[inline(always)]
fn into_edge(mut c: f64, l: f64) -> f64 {
    if c >= l {
        c -= l;
    }
    if c < 0.0 {
        c += l;
    }
    if c >= l { 0.0 } else { c }
}

/// An invalid box or driving parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BoundaryError {
    /// A box given for disks in a box of other lengths.
    #[error("the box is {box_lx} x {box_ly} but the disks are in a box of {lx} x {ly}")]
    LengthMismatch {
        /// The disks' box `L_x`.
        lx: f64,
        /// The disks' box `L_y`.
        ly: f64,
        /// The given box's `L_x`.
        box_lx: f64,
        /// The given box's `L_y`.
        box_ly: f64,
    },
    /// Box lengths must be finite and positive.
    #[error("box length {axis} = {value}: must be finite and > 0")]
    NonPositiveLength {
        /// `"lx"` or `"ly"`.
        axis: &'static str,
        /// The value given.
        value: f64,
    },
    /// The shear rate must be finite.
    #[error("shear_rate = {value}: must be finite")]
    NonFiniteShearRate {
        /// The value given.
        value: f64,
    },
    /// The wall planes must satisfy `0 <= bottom < top < L_y`.
    #[error(
        "wall planes bottom = {bottom}, top = {top}: allowed is 0 <= bottom < top < L_y = {ly}"
    )]
    BadWalls {
        /// Bottom plane.
        bottom: f64,
        /// Top plane.
        top: f64,
        /// Box height.
        ly: f64,
    },
    /// A Lees-Edwards drive parameter out of its range.
    #[error("shear drive {what} = {value}: allowed is {allowed}")]
    BadShearDrive {
        /// The parameter (`"amplitude"`, `"omega"`, `"sigma0"`, `"inertia"`).
        what: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// A wall drive's force must be finite and its mass finite and > 0.
    #[error("wall drive {what} = {value}: force must be finite, mass finite and > 0")]
    BadWallDrive {
        /// `"force"` or `"mass"`.
        what: &'static str,
        /// The value given.
        value: f64,
    },
}

/// `value` of a shear drive's parameter `what`, checked finite and > 0.
fn positive_drive(what: &'static str, value: f64) -> Result<(), BoundaryError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(BoundaryError::BadShearDrive {
            what,
            value,
            allowed: "finite and > 0",
        })
    }
}

fn check_lengths(lx: f64, ly: f64) -> Result<(), BoundaryError> {
    for (axis, value) in [("lx", lx), ("ly", ly)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(BoundaryError::NonPositiveLength { axis, value });
        }
    }
    Ok(())
}

/// A fully periodic, unsheared box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Periodic {
    lx: f64,
    ly: f64,
}

impl Periodic {
    /// A periodic box of lengths `lx`, `ly`.
    pub fn new(lx: f64, ly: f64) -> Result<Self, BoundaryError> {
        check_lengths(lx, ly)?;
        Ok(Self { lx, ly })
    }
}

impl Boundary for Periodic {
    #[inline(always)]
    fn lx(&self) -> f64 {
        self.lx
    }
    #[inline(always)]
    fn ly(&self) -> f64 {
        self.ly
    }
    #[inline(always)]
    fn shear_rate(&self) -> f64 {
        0.0
    }
    fn strain(&self) -> f64 {
        0.0
    }
    #[inline(always)]
    fn offset(&self) -> f64 {
        0.0
    }
    fn advance(&mut self, _dt: f64) {}
}

/// Lees-Edwards sliding-brick boundaries: simple shear at rate `gammadot`
/// with flow along `x` and gradient along `y`.
///
/// The strain accumulates without bound; the image offset
/// `strain L_y` is wrapped into `[-L_x/2, L_x/2)` (a shift by `L_x` is the
/// same lattice).
///
/// ```
/// use rheodisk_boundary::{Boundary, LeesEdwards, Vec2};
/// let mut b = LeesEdwards::new(10.0, 10.0, 0.1).unwrap();
/// b.advance(3.0); // strain 0.3, offset 3.0
/// // A pair straddling the top edge: j at y = 0.2 is seen from y = 9.9 through
/// // the image above, shifted by +3.0 in x.
/// let dr = b.min_image(Vec2::new(5.0, 9.9) - Vec2::new(2.1, 0.2));
/// assert!((dr - Vec2::new(-0.1, -0.3)).norm() < 1e-12);
/// ```
///
/// The rate may change in time through [`LeesEdwards::set_drive`]: an
/// oscillation `gamma(t) = gamma_0 sin(omega t)` (the strain computed from
/// `t` directly, the streaming rate the instantaneous `gamma_0 omega
/// cos(omega t)`), or a rate held at a target stress by the box inertia
/// law of [`ShearDrive::Stress`]. Peculiar velocities stay continuous when
/// the rate changes (docs/protocols.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LeesEdwards {
    lx: f64,
    ly: f64,
    shear_rate: f64,
    strain: f64,
    offset: f64,
    /// How the rate evolves (a constant rate unless a protocol says so;
    /// not written for a constant rate, so steady-shear states serialise as
    /// they always did).
    #[serde(default, skip_serializing_if = "ShearDrive::is_rate")]
    drive: ShearDrive,
    /// Strain path length `int |dgamma|` under a drive other than a
    /// constant rate (see [`Boundary::strain_travel`]).
    #[serde(default, skip_serializing_if = "is_zero")]
    travel: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// How the rate of a [`LeesEdwards`] box evolves in time.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum ShearDrive {
    /// A constant rate: `strain += gammadot dt` every step.
    #[default]
    Rate,
    /// Oscillatory strain `gamma(t) = strain0 + amplitude sin(omega t)`, `t`
    /// the time since the drive began (`steps dt`, so that the strain is a
    /// function of the step count alone and returns to `strain0` after every
    /// whole cycle, to rounding).
    Oscillatory {
        /// Strain amplitude `gamma_0 > 0`.
        amplitude: f64,
        /// Angular frequency `omega > 0` (1/time).
        omega: f64,
        /// Strain when the oscillation began.
        strain0: f64,
        /// Steps since the oscillation began.
        steps: u64,
    },
    /// Stress control: the rate is a dynamical variable with inertia,
    /// `inertia dgammadot/dt = sigma0 - sigma_xy` (the box as a massive
    /// degree of freedom: `mu A dgammadot/dt = (sigma0 - sigma_xy) A`, with
    /// `mu` a mass per area times a length squared, units `m`), integrated
    /// once a step with the stress measured at the step's end
    /// (semi-implicit Euler: the next step drifts with the new rate).
    Stress {
        /// Target shear stress `sigma0` (units `eps / d_s^2`).
        sigma0: f64,
        /// Inertia `mu > 0` of the rate (units `m`; the box's moment of
        /// inertia is `mu A`).
        inertia: f64,
    },
}

impl ShearDrive {
    fn is_rate(&self) -> bool {
        matches!(self, ShearDrive::Rate)
    }
}

impl LeesEdwards {
    /// A box of lengths `lx`, `ly` sheared at `shear_rate`, at zero strain.
    pub fn new(lx: f64, ly: f64, shear_rate: f64) -> Result<Self, BoundaryError> {
        Self::at_strain(lx, ly, shear_rate, 0.0)
    }

    /// The same box already sheared to `strain`.
    pub fn at_strain(
        lx: f64,
        ly: f64,
        shear_rate: f64,
        strain: f64,
    ) -> Result<Self, BoundaryError> {
        check_lengths(lx, ly)?;
        if !shear_rate.is_finite() {
            return Err(BoundaryError::NonFiniteShearRate { value: shear_rate });
        }
        let mut b = Self {
            lx,
            ly,
            shear_rate,
            strain,
            offset: 0.0,
            drive: ShearDrive::Rate,
            travel: 0.0,
        };
        b.offset = b.wrapped_offset();
        Ok(b)
    }

    fn wrapped_offset(&self) -> f64 {
        let s = self.strain * self.ly;
        s - self.lx * (s / self.lx + 0.5).floor()
    }

    /// The drive.
    pub fn drive(&self) -> ShearDrive {
        self.drive
    }

    /// A constant rate `gammadot` from now on.
    pub fn set_rate(&mut self, gammadot: f64) -> Result<(), BoundaryError> {
        if !gammadot.is_finite() {
            return Err(BoundaryError::NonFiniteShearRate { value: gammadot });
        }
        self.shear_rate = gammadot;
        self.drive = ShearDrive::Rate;
        Ok(())
    }

    /// Oscillation `gamma(t) = gamma_now + amplitude sin(omega t)` from now
    /// on (`t = 0` now): the rate jumps to `amplitude omega`.
    pub fn oscillate(&mut self, amplitude: f64, omega: f64) -> Result<(), BoundaryError> {
        positive_drive("amplitude", amplitude)?;
        positive_drive("omega", omega)?;
        self.drive = ShearDrive::Oscillatory {
            amplitude,
            omega,
            strain0: self.strain,
            steps: 0,
        };
        self.shear_rate = amplitude * omega;
        Ok(())
    }

    /// Stress control at `sigma0` with rate inertia `inertia` from now on,
    /// starting from the current rate.
    pub fn hold_stress(&mut self, sigma0: f64, inertia: f64) -> Result<(), BoundaryError> {
        if !sigma0.is_finite() {
            return Err(BoundaryError::BadShearDrive {
                what: "sigma0",
                value: sigma0,
                allowed: "finite",
            });
        }
        positive_drive("inertia", inertia)?;
        self.drive = ShearDrive::Stress { sigma0, inertia };
        Ok(())
    }

    /// Strain and rate of an oscillation `steps` steps of `dt` after it began.
    #[inline]
    fn oscillation_at(amplitude: f64, omega: f64, strain0: f64, steps: u64, dt: f64) -> (f64, f64) {
        let (sin, cos) = (omega * (steps as f64 * dt)).sin_cos();
        (strain0 + amplitude * sin, amplitude * omega * cos)
    }
}

impl Boundary for LeesEdwards {
    #[inline(always)]
    fn lx(&self) -> f64 {
        self.lx
    }
    #[inline(always)]
    fn ly(&self) -> f64 {
        self.ly
    }
    #[inline(always)]
    fn shear_rate(&self) -> f64 {
        self.shear_rate
    }
    fn strain(&self) -> f64 {
        self.strain
    }
    #[inline(always)]
    fn offset(&self) -> f64 {
        self.offset
    }
    fn advance(&mut self, dt: f64) {
        match &mut self.drive {
            ShearDrive::Rate => self.strain += self.shear_rate * dt,
            ShearDrive::Oscillatory {
                amplitude,
                omega,
                strain0,
                steps,
            } => {
                *steps += 1;
                let (strain, rate) = Self::oscillation_at(*amplitude, *omega, *strain0, *steps, dt);
                self.travel += (strain - self.strain).abs();
                self.strain = strain;
                self.shear_rate = rate;
            }
            ShearDrive::Stress { .. } => {
                let d = self.shear_rate * dt;
                self.travel += d.abs();
                self.strain += d;
            }
        }
        self.offset = self.wrapped_offset();
    }
    #[inline(always)]
    fn drift_rate(&self, dt: f64) -> f64 {
        match self.drive {
            ShearDrive::Oscillatory {
                amplitude,
                omega,
                strain0,
                steps,
            } => {
                let (next, _) = Self::oscillation_at(amplitude, omega, strain0, steps + 1, dt);
                (next - self.strain) / dt
            }
            _ => self.shear_rate,
        }
    }
    fn strain_travel(&self) -> Option<f64> {
        (!self.drive.is_rate()).then_some(self.travel)
    }
    fn controls_stress(&self) -> bool {
        matches!(self.drive, ShearDrive::Stress { .. })
    }
    fn feed_stress(&mut self, dt: f64, sigma: f64) {
        if let ShearDrive::Stress { sigma0, inertia } = self.drive {
            self.shear_rate += dt * (sigma0 - sigma) / inertia;
        }
    }
    fn lees_edwards(&self) -> Option<&LeesEdwards> {
        Some(self)
    }
    fn lees_edwards_mut(&mut self) -> Option<&mut LeesEdwards> {
        Some(self)
    }
}

/// How the top wall of [`Walls`] moves along `x` (the bottom wall is fixed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum WallDrive {
    /// Rate control: the top wall moves at the constant velocity
    /// `v_w = gammadot_w l_y`, with `gammadot_w` this rate (1/time).
    Rate(f64),
    /// Stress control: the top wall is a rigid body of mass `mass` pulled
    /// along `x` by the constant force `force` (`F0 = sigma0 L_x`); its
    /// velocity follows `mass dv_w/dt = F0 + F_x`, with `F_x` the force the
    /// mobile disks exert on it.
    Force {
        /// Applied force `F0` (units `eps / d_s`).
        force: f64,
        /// Mass of the wall (units `m`).
        mass: f64,
    },
}

/// Rough walls: periodic in `x`, bounded in `y` by two rigid walls made of
/// frozen disks (marked in [`Walls`]' particles by a wall tag, see the
/// integrator), the bottom one fixed and the top one driven by a
/// [`WallDrive`].
///
/// Velocities are lab-frame velocities: there is no streaming profile
/// (`shear_rate() = 0`). The box is `[0, L_x) x [0, L_y)`, where `L_y`
/// includes an empty gap above the top wall at least one list range wide, so
/// that the periodic image in `y` never interacts: the one minimum-image
/// routine of [`Boundary`] serves unchanged. The walls' planes `y_b` and
/// `y_t` are the heights at which the walls were cut from the packing
/// (the bottom wall's disks have centres below `y_b`, the top wall's above
/// `y_t`); `l_y = y_t - y_b` is the distance between the walls, the height
/// the mobile disks flow in, and `gammadot_w = v_w / l_y`.
///
/// ```
/// use rheodisk_boundary::{Boundary, WallDrive, Walls};
/// let mut w = Walls::new(20.0, 40.0, 3.0, 33.0, WallDrive::Rate(1e-3)).unwrap();
/// assert_eq!(w.l_y(), 30.0);
/// assert!((w.top_velocity() - 0.03).abs() < 1e-15); // v_w = gammadot_w l_y
/// w.advance(10.0);
/// assert!((w.strain() - 1e-2).abs() < 1e-15); // the top wall moved by 0.3
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Walls {
    lx: f64,
    ly: f64,
    bottom: f64,
    top: f64,
    drive: WallDrive,
    velocity: f64,
    displacement: f64,
    force: [Vec2; 2],
}

impl Walls {
    /// Walls in a box of lengths `lx`, `ly` (gap included), with planes at
    /// `bottom < top`, the top wall at rest (stress control) or at its
    /// imposed velocity (rate control).
    pub fn new(
        lx: f64,
        ly: f64,
        bottom: f64,
        top: f64,
        drive: WallDrive,
    ) -> Result<Self, BoundaryError> {
        check_lengths(lx, ly)?;
        if !(bottom.is_finite() && top.is_finite() && 0.0 <= bottom && bottom < top && top < ly) {
            return Err(BoundaryError::BadWalls { bottom, top, ly });
        }
        let mut w = Self {
            lx,
            ly,
            bottom,
            top,
            drive,
            velocity: 0.0,
            displacement: 0.0,
            force: [Vec2::zeros(); 2],
        };
        w.set_drive(drive)?;
        Ok(w)
    }

    /// Changes the drive (a new stage of a protocol). Rate control sets the
    /// top wall's velocity at once; stress control starts from the wall's
    /// current velocity.
    pub fn set_drive(&mut self, drive: WallDrive) -> Result<(), BoundaryError> {
        match drive {
            WallDrive::Rate(rate) => {
                if !rate.is_finite() {
                    return Err(BoundaryError::NonFiniteShearRate { value: rate });
                }
                self.velocity = rate * self.l_y();
            }
            WallDrive::Force { force, mass } => {
                if !force.is_finite() {
                    return Err(BoundaryError::BadWallDrive {
                        what: "force",
                        value: force,
                    });
                }
                if !(mass.is_finite() && mass > 0.0) {
                    return Err(BoundaryError::BadWallDrive {
                        what: "mass",
                        value: mass,
                    });
                }
            }
        }
        self.drive = drive;
        Ok(())
    }

    /// The drive.
    pub fn drive(&self) -> WallDrive {
        self.drive
    }

    /// Height of the bottom wall's plane.
    pub fn bottom(&self) -> f64 {
        self.bottom
    }

    /// Height of the top wall's plane.
    pub fn top(&self) -> f64 {
        self.top
    }

    /// Distance between the walls' planes, `l_y = y_t - y_b`.
    pub fn l_y(&self) -> f64 {
        self.top - self.bottom
    }

    /// Velocity of the top wall along `x`, `v_w`.
    pub fn top_velocity(&self) -> f64 {
        self.velocity
    }

    /// Velocity of wall `w` (0 bottom, 1 top).
    pub fn velocity(&self, w: usize) -> Vec2 {
        if w == 1 {
            Vec2::new(self.velocity, 0.0)
        } else {
            Vec2::zeros()
        }
    }

    /// The wall strain rate `gammadot_w = v_w / l_y`.
    pub fn wall_rate(&self) -> f64 {
        self.velocity / self.l_y()
    }

    /// Displacement of the top wall along `x` since the start.
    pub fn displacement(&self) -> f64 {
        self.displacement
    }

    /// Force of the mobile disks on the bottom and the top wall at the end
    /// of the last step.
    pub fn force(&self) -> [Vec2; 2] {
        self.force
    }

    /// The end of a step of `dt` in which the mobile disks exerted `force`
    /// on the walls (bottom, top): records it and, under stress control,
    /// advances the top wall's velocity, `v_w += dt (F0 + F_x) / mass`
    /// (semi-implicit Euler: the next step's drift uses the new velocity).
    pub fn end_step(&mut self, dt: f64, force: [Vec2; 2]) {
        self.force = force;
        if let WallDrive::Force { force: f0, mass } = self.drive {
            self.velocity += dt * (f0 + force[1].x) / mass;
        }
    }
}

impl Boundary for Walls {
    #[inline(always)]
    fn lx(&self) -> f64 {
        self.lx
    }
    #[inline(always)]
    fn ly(&self) -> f64 {
        self.ly
    }
    #[inline(always)]
    fn shear_rate(&self) -> f64 {
        0.0
    }
    /// The wall strain: the top wall's displacement over `l_y`.
    fn strain(&self) -> f64 {
        self.displacement / self.l_y()
    }
    #[inline(always)]
    fn offset(&self) -> f64 {
        0.0
    }
    fn advance(&mut self, dt: f64) {
        self.displacement += self.velocity * dt;
    }
    fn walls(&self) -> Option<&Walls> {
        Some(self)
    }
    fn walls_mut(&mut self) -> Option<&mut Walls> {
        Some(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_rounding_matches_std() {
        for k in -4000..4000 {
            let x = k as f64 * 0.37 + 0.001;
            assert_eq!(nearest_integer(x), x.round(), "{x}");
            assert_eq!(floor(x), x.floor(), "{x}");
        }
        assert_eq!(floor(-0.0), 0.0);
        assert_eq!(floor(-1e-300), -1.0);
        assert_eq!(nearest_integer(2.5), 2.0); // ties to even
    }

    #[test]
    fn select_floor_matches_std_including_integers_and_ties() {
        for k in -4000..4000 {
            let x = k as f64 * 0.37 + 0.001;
            assert_eq!(floor_select(x), x.floor(), "{x}");
            let half = k as f64 * 0.5; // integers and exact ties
            assert_eq!(floor_select(half), half.floor(), "{half}");
        }
        assert_eq!(floor_select(-1e-300), -1.0);
        assert_eq!(floor_select(1e-300), 0.0);
        assert!(floor_select(f64::NAN).is_nan());
    }

    #[test]
    fn offset_stays_in_half_open_interval_and_wraps() {
        let mut b = LeesEdwards::new(4.0, 3.0, 1.0).unwrap();
        let mut wrapped = 0;
        let mut last = b.offset();
        for _ in 0..1000 {
            b.advance(0.01);
            assert!((-2.0..2.0).contains(&b.offset()), "offset {}", b.offset());
            if b.offset() < last {
                wrapped += 1;
            }
            last = b.offset();
        }
        // strain 10 * ly 3 = 30 = 7.5 box lengths: the offset wraps 7 or 8 times
        assert!((7..=8).contains(&wrapped), "wrapped {wrapped}");
        assert!((b.strain() - 10.0).abs() < 1e-9);
    }

    #[test]
    fn wrap_keeps_image_separations() {
        let mut b = LeesEdwards::new(5.0, 7.0, 0.3).unwrap();
        b.advance(2.0);
        let a = Vec2::new(1.0, 6.5);
        let outside = Vec2::new(4.7, 7.4); // above the box
        let mut inside = outside;
        b.wrap(&mut inside);
        assert!((0.0..5.0).contains(&inside.x) && (0.0..7.0).contains(&inside.y));
        let d1 = b.min_image(a - outside);
        let d2 = b.min_image(a - inside);
        assert!((d1 - d2).norm() < 1e-12, "{d1} vs {d2}");
    }
}
