//! Simulation boxes for 2D disks: [`Periodic`], [`LeesEdwards`] shear, and
//! rough [`Walls`]; and their drives ([`drive`]): the time law of the box or
//! of the top wall (a rate, an oscillation, a stress held by the box's
//! inertia, a wall at a rate or pulled by a force), which follows any box
//! through the geometry of [`Boundary`].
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

pub mod drive;

pub use drive::{Drive, DriveState, Feedback, Law, WallDrive, WallMotion, WallState};

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// A position or separation in the plane.
pub type Vec2 = Vector2<f64>;

/// Geometry of the simulation box, as seen by the pair loop and the
/// integrator: lengths, strain and offset, the streaming rate, the minimum
/// image and the wrap, and the moves a drive makes ([`Boundary::shear_to`],
/// [`Boundary::shear_by`], [`Boundary::set_shear_rate`]). How the box moves
/// in time is not the box's business: that is the [`DriveState`]'s, which
/// follows any box through these methods.
pub trait Boundary: Copy + Send + Sync + std::fmt::Debug {
    /// Box length in `x`.
    fn lx(&self) -> f64;
    /// Box length in `y`.
    fn ly(&self) -> f64;
    /// Box area `L_x L_y`.
    fn area(&self) -> f64 {
        self.lx() * self.ly()
    }
    /// Streaming rate `gammadot` of the profile `u = gammadot y x_hat` the
    /// pair loop and the drift use (zero for a periodic box and between
    /// walls). Units 1/time.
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

    /// What a drive may move in this box: nothing ([`Motion::Rest`]), the
    /// box's strain ([`Motion::Shear`]), or the top one of two rough walls
    /// ([`Motion::Walls`]). [`DriveState`] refuses, by name, a drive the box
    /// cannot follow.
    fn motion(&self) -> Motion;

    /// Moves the box to the strain `strain` (the offset with it): the
    /// oscillation sets the strain from its step count. Between rough walls
    /// the strain is the top wall's displacement over `l_y`; a box at rest
    /// ignores it.
    fn shear_to(&mut self, strain: f64);

    /// Moves the box's strain by the increment `dstrain`: `strain +=
    /// dstrain` (a constant or controlled rate adds `gammadot dt` a step).
    #[inline]
    fn shear_by(&mut self, dstrain: f64) {
        self.shear_to(self.strain() + dstrain);
    }

    /// Sets the streaming rate `gammadot` of [`Boundary::shear_rate`] (a
    /// drive's new rate; a box without a streaming profile ignores it).
    fn set_shear_rate(&mut self, rate: f64);
}

/// What a drive may move in a box ([`Boundary::motion`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Motion {
    /// Nothing: a box at rest (a periodic box). It follows a zero rate only.
    Rest,
    /// The box itself shears: its strain and its streaming rate follow a
    /// rate, an oscillation or a rate held at a stress (Lees-Edwards, or a
    /// user's box of that kind).
    Shear,
    /// Rough walls bound the flow between the planes `bottom < top`: the
    /// top wall moves (at a rate or pulled by a force), the box does not.
    Walls {
        /// Height of the bottom wall's plane `y_b`.
        bottom: f64,
        /// Height of the top wall's plane `y_t`.
        top: f64,
    },
}

impl Motion {
    /// What the box is, for messages.
    pub fn describe(&self) -> &'static str {
        match self {
            Motion::Rest => "a box at rest",
            Motion::Shear => "a sheared box (Lees-Edwards)",
            Motion::Walls { .. } => "a box between rough walls",
        }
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
    /// A drive the box cannot follow (a wall drive on a Lees-Edwards box,
    /// an oscillation between walls, a rate on a box at rest).
    #[error("the drive {drive} needs {needs}; this is {boundary}")]
    DriveNotFollowed {
        /// The drive (`"Rate"`, `"Oscillatory"`, `"Stress"`,
        /// `"Wall(Rate)"`, `"Wall(Force)"`).
        drive: &'static str,
        /// The box it needs.
        needs: &'static str,
        /// The box it was given ([`Motion::describe`]).
        boundary: &'static str,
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
    fn motion(&self) -> Motion {
        Motion::Rest
    }
    /// At rest: nothing moves.
    fn shear_to(&mut self, _strain: f64) {}
    /// At rest: no streaming profile.
    fn set_shear_rate(&mut self, _rate: f64) {}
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
/// b.shear_by(0.1 * 3.0); // strain 0.3, offset 3.0
/// // A pair straddling the top edge: j at y = 0.2 is seen from y = 9.9 through
/// // the image above, shifted by +3.0 in x.
/// let dr = b.min_image(Vec2::new(5.0, 9.9) - Vec2::new(2.1, 0.2));
/// assert!((dr - Vec2::new(-0.1, -0.3)).norm() < 1e-12);
/// ```
///
/// The box is geometry: how its strain and rate move in time (a constant
/// rate, an oscillation, a rate held at a target stress) is the drive's
/// ([`DriveState`], docs/protocols.md). Peculiar velocities stay continuous
/// when the rate changes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeesEdwards {
    lx: f64,
    ly: f64,
    shear_rate: f64,
    strain: f64,
    offset: f64,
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
        };
        b.offset = b.wrapped_offset();
        Ok(b)
    }

    fn wrapped_offset(&self) -> f64 {
        let s = self.strain * self.ly;
        s - self.lx * (s / self.lx + 0.5).floor()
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
    fn motion(&self) -> Motion {
        Motion::Shear
    }
    fn shear_to(&mut self, strain: f64) {
        self.strain = strain;
        self.offset = self.wrapped_offset();
    }
    fn shear_by(&mut self, dstrain: f64) {
        self.strain += dstrain;
        self.offset = self.wrapped_offset();
    }
    fn set_shear_rate(&mut self, rate: f64) {
        self.shear_rate = rate;
    }
}

/// Rough walls: periodic in `x`, bounded in `y` by two rigid walls made of
/// frozen disks (marked in the particles by a wall tag, see the
/// integrator), the bottom one fixed and the top one moved by a
/// [`WallDrive`] (the walls' motion is the drive's, [`DriveState`]).
///
/// Velocities are lab-frame velocities: there is no streaming profile
/// (`shear_rate() = 0`). The box is `[0, L_x) x [0, L_y)`, where `L_y`
/// includes an empty gap above the top wall at least one list range wide, so
/// that the periodic image in `y` never interacts: the one minimum-image
/// routine of [`Boundary`] serves unchanged. The walls' planes `y_b` and
/// `y_t` are the heights at which the walls were cut from the packing
/// (the bottom wall's disks have centres below `y_b`, the top wall's above
/// `y_t`); `l_y = y_t - y_b` is the distance between the walls, the height
/// the mobile disks flow in, and `gammadot_w = v_w / l_y`. The strain is
/// the wall strain, the top wall's displacement over `l_y`, which the drive
/// sets ([`Boundary::shear_to`]); the images are never shifted.
///
/// ```
/// use rheodisk_boundary::{Boundary, Drive, DriveState, WallDrive, Walls};
/// let mut w = Walls::new(20.0, 40.0, 3.0, 33.0).unwrap();
/// assert_eq!(w.l_y(), 30.0);
/// let mut drive = DriveState::default();
/// drive.set(Drive::Wall(WallDrive::Rate(1e-3)), &mut w).unwrap();
/// let walls = drive.walls(&w).unwrap();
/// assert!((walls.top_velocity() - 0.03).abs() < 1e-15); // v_w = gammadot_w l_y
/// drive.advance(&mut w, 10.0);
/// assert!((w.strain() - 1e-2).abs() < 1e-15); // the top wall moved by 0.3
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Walls {
    lx: f64,
    ly: f64,
    bottom: f64,
    top: f64,
    /// The wall strain (the top wall's displacement over `l_y`).
    #[serde(default)]
    strain: f64,
}

impl Walls {
    /// Walls in a box of lengths `lx`, `ly` (gap included), with planes at
    /// `bottom < top`, at zero wall strain.
    pub fn new(lx: f64, ly: f64, bottom: f64, top: f64) -> Result<Self, BoundaryError> {
        check_lengths(lx, ly)?;
        if !(bottom.is_finite() && top.is_finite() && 0.0 <= bottom && bottom < top && top < ly) {
            return Err(BoundaryError::BadWalls { bottom, top, ly });
        }
        Ok(Self {
            lx,
            ly,
            bottom,
            top,
            strain: 0.0,
        })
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
        self.strain
    }
    #[inline(always)]
    fn offset(&self) -> f64 {
        0.0
    }
    fn motion(&self) -> Motion {
        Motion::Walls {
            bottom: self.bottom,
            top: self.top,
        }
    }
    fn shear_to(&mut self, strain: f64) {
        self.strain = strain;
    }
    /// Between walls: no streaming profile.
    fn set_shear_rate(&mut self, _rate: f64) {}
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
            b.shear_by(1.0 * 0.01);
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
        b.shear_by(0.3 * 2.0);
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
