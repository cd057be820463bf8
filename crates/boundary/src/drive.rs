//! Drives: the time law of the box or of the top wall.
//!
//! A [`Drive`] is what a protocol's stage asks for: the box sheared at a
//! rate, an oscillation `gamma(t) = gamma_0 + A sin(omega t)`, a rate held at
//! a target stress by the box's inertia, the top wall at a rate or pulled
//! by a force. A [`DriveState`] follows one: it holds everything of the law
//! that evolves (the oscillation's origin and step count, the strain path
//! length, the top wall's velocity, displacement and the force on the
//! walls), is serialisable, and lives in the integrator's state beside the
//! box. It moves the box only through [`Boundary`]'s geometry
//! ([`Boundary::shear_by`], [`Boundary::shear_to`],
//! [`Boundary::set_shear_rate`]), so it follows any box, a user's included,
//! as far as its [`Boundary::motion`] allows; a drive the box cannot follow
//! is a [`BoundaryError::DriveNotFollowed`] naming it.
//!
//! A step of `dt` asks the drive, in this order:
//! 1. [`DriveState::drift_rate`]: the rate the positions drift with;
//! 2. [`DriveState::top_wall_velocity`]: the velocity the top wall's disks
//!    drift with (between walls);
//! 3. [`DriveState::advance`]: the box (or the top wall) to the step's end;
//! 4. [`DriveState::feed`] with the step's [`Feedback`]: the force on the
//!    walls after the forces (between walls), or the step's shear stress at
//!    its end (under stress control, [`DriveState::needs_stress`]).

use crate::{Boundary, BoundaryError, Motion, Vec2};
use serde::{Deserialize, Serialize};

/// A drive as a stage asks for it ([`DriveState::set`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Drive {
    /// The box sheared at the constant rate `gammadot` (1/time): `strain +=
    /// gammadot dt` every step. A box at rest follows a zero rate only.
    Rate(f64),
    /// Oscillatory strain `gamma(t) = gamma_start + amplitude sin(omega t)`
    /// from now on (`t = 0` now, `gamma_start` the strain now; `t` is `steps
    /// dt`, so the strain is a function of the step count alone and returns
    /// to `gamma_start` after every whole cycle, to rounding). The rate jumps
    /// to `amplitude omega`.
    Oscillatory {
        /// Strain amplitude `gamma_0 > 0`.
        amplitude: f64,
        /// Angular frequency `omega > 0` (1/time).
        omega: f64,
    },
    /// Stress control: the rate is a dynamical variable with inertia,
    /// `inertia dgammadot/dt = sigma0 - sigma_xy` (the box as a massive
    /// degree of freedom: `mu A dgammadot/dt = (sigma0 - sigma_xy) A`),
    /// integrated once a step with the stress measured at the step's end
    /// (semi-implicit Euler: the next step drifts with the new rate).
    Stress {
        /// Target shear stress `sigma0` (units `eps / d_s^2`).
        sigma0: f64,
        /// Inertia `mu > 0` of the rate (units `m`; the box's moment of
        /// inertia is `mu A`).
        inertia: f64,
        /// Start the rate from zero (a creep from a quiescent state) rather
        /// than from the box's rate now.
        from_rest: bool,
    },
    /// The top wall of a box between rough walls.
    Wall(WallDrive),
}

impl Drive {
    /// The drive's name, for messages.
    pub fn name(&self) -> &'static str {
        match self {
            Drive::Rate(_) => "Rate",
            Drive::Oscillatory { .. } => "Oscillatory",
            Drive::Stress { .. } => "Stress",
            Drive::Wall(WallDrive::Rate(_)) => "Wall(Rate)",
            Drive::Wall(WallDrive::Force { .. }) => "Wall(Force)",
        }
    }
}

/// How the top wall of [`crate::Walls`] moves along `x` (the bottom wall is
/// fixed).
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

/// The law a [`DriveState`] follows now, with the constants it goes on
/// from. Serialised as the box's drive always was.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum Law {
    /// The box's constant rate ([`Boundary::shear_rate`]): `strain +=
    /// gammadot dt` every step (between walls: the top wall keeps its
    /// velocity).
    #[default]
    Rate,
    /// Oscillatory strain (see [`Drive::Oscillatory`]).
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
    /// Stress control (see [`Drive::Stress`]); the controlled rate is the
    /// box's [`Boundary::shear_rate`].
    Stress {
        /// Target shear stress `sigma0`.
        sigma0: f64,
        /// Inertia `mu > 0` of the rate.
        inertia: f64,
    },
    /// The top wall's drive.
    Wall(WallDrive),
}

impl Law {
    fn is_rate(&self) -> bool {
        matches!(self, Law::Rate)
    }

    /// The law's name, for messages.
    fn name(&self) -> &'static str {
        match self {
            Law::Rate => "Rate",
            Law::Oscillatory { .. } => "Oscillatory",
            Law::Stress { .. } => "Stress",
            Law::Wall(WallDrive::Rate(_)) => "Wall(Rate)",
            Law::Wall(WallDrive::Force { .. }) => "Wall(Force)",
        }
    }

    /// Strain and rate of an oscillation `steps` steps of `dt` after it began.
    #[inline]
    fn oscillation_at(amplitude: f64, omega: f64, strain0: f64, steps: u64, dt: f64) -> (f64, f64) {
        let (sin, cos) = (omega * (steps as f64 * dt)).sin_cos();
        (strain0 + amplitude * sin, amplitude * omega * cos)
    }
}

/// The top wall's motion and the force on the walls (between rough walls;
/// zero otherwise).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WallMotion {
    /// Velocity of the top wall along `x`, `v_w`.
    pub velocity: f64,
    /// Displacement of the top wall along `x` since the start.
    pub displacement: f64,
    /// Force of the mobile disks on the bottom and the top wall at the end
    /// of the last step.
    pub force: [Vec2; 2],
}

impl WallMotion {
    /// True when every field is `+0.0` (so that leaving it out of a state
    /// and reading the default back gives the same bits).
    fn is_zero(&self) -> bool {
        let bits = [
            self.velocity,
            self.displacement,
            self.force[0].x,
            self.force[0].y,
            self.force[1].x,
            self.force[1].y,
        ];
        bits.iter().all(|x| x.to_bits() == 0)
    }
}

/// What a step hands to its drive ([`DriveState::feed`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Feedback {
    /// Between walls, after the step's forces: the force of the mobile
    /// disks on the bottom and the top wall.
    Walls([Vec2; 2]),
    /// At the step's end, for a drive that controls the stress
    /// ([`DriveState::needs_stress`]): the step's shear stress `sigma =
    /// -P_xy` (kinetic and all pair parts).
    Stress(f64),
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// The evolving state of the drive of a box: its [`Law`], the strain path
/// length under a law whose strain is not monotone, and the top wall's
/// motion between walls. The default is the box's constant rate, and is not
/// written, so that a steady-shear state serialises as it always did.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveState {
    /// The law (not written for a constant rate).
    #[serde(default, skip_serializing_if = "Law::is_rate")]
    law: Law,
    /// Strain path length `int |dgamma|` under laws other than a constant
    /// rate (see [`DriveState::travel`]); kept across changes of law.
    #[serde(default, skip_serializing_if = "is_zero")]
    travel: f64,
    /// Between walls: the top wall's motion and the force on the walls.
    #[serde(default, skip_serializing_if = "WallMotion::is_zero")]
    wall: WallMotion,
}

/// The rough walls at one instant: their planes, the top wall's drive and
/// motion, and the force on the walls ([`DriveState::walls`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallState {
    bottom: f64,
    top: f64,
    drive: WallDrive,
    motion: WallMotion,
}

impl WallState {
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

    /// The top wall's drive.
    pub fn drive(&self) -> WallDrive {
        self.drive
    }

    /// Velocity of the top wall along `x`, `v_w`.
    pub fn top_velocity(&self) -> f64 {
        self.motion.velocity
    }

    /// Velocity of wall `w` (0 bottom, 1 top).
    pub fn velocity(&self, w: usize) -> Vec2 {
        wall_velocity(self.motion.velocity, w)
    }

    /// The wall strain rate `gammadot_w = v_w / l_y`.
    pub fn wall_rate(&self) -> f64 {
        self.motion.velocity / self.l_y()
    }

    /// Displacement of the top wall along `x` since the start.
    pub fn displacement(&self) -> f64 {
        self.motion.displacement
    }

    /// Force of the mobile disks on the bottom and the top wall at the end
    /// of the last step.
    pub fn force(&self) -> [Vec2; 2] {
        self.motion.force
    }
}

fn wall_velocity(top: f64, w: usize) -> Vec2 {
    if w == 1 {
        Vec2::new(top, 0.0)
    } else {
        Vec2::zeros()
    }
}

/// `value` of a drive's parameter `what`, checked finite and > 0.
fn positive(what: &'static str, value: f64) -> Result<(), BoundaryError> {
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

impl DriveState {
    /// The drive `drive` set on the box `b` from a fresh state.
    pub fn new<B: Boundary>(drive: Drive, b: &mut B) -> Result<Self, BoundaryError> {
        let mut d = Self::default();
        d.set(drive, b)?;
        Ok(d)
    }

    /// True when nothing of the state is written ([`Law::Rate`], no
    /// travel, no wall motion): the state of a steady shear, read back as
    /// [`DriveState::default`].
    pub fn is_constant_rate(&self) -> bool {
        self.law.is_rate() && is_zero(&self.travel) && self.wall.is_zero()
    }

    /// The law followed now.
    pub fn law(&self) -> Law {
        self.law
    }

    /// The strain path length `int |dgamma|` since the first law other than
    /// a constant rate, for a box whose strain does not grow monotonically
    /// (an oscillation, a controlled rate); `None` when the strain itself is
    /// monotone. The neighbour list's rebuild criterion must use it, not the
    /// net strain: an oscillation returns the strain to where the list was
    /// built while the pairs have been sheared back and forth.
    pub fn travel(&self) -> Option<f64> {
        matches!(self.law, Law::Oscillatory { .. } | Law::Stress { .. }).then_some(self.travel)
    }

    /// True when the rate is held at a target stress: the step then measures
    /// the shear stress at its end and hands it over as
    /// [`Feedback::Stress`].
    pub fn needs_stress(&self) -> bool {
        matches!(self.law, Law::Stress { .. })
    }

    /// The walls at this instant, for a box between rough walls (`None`
    /// otherwise).
    pub fn walls<B: Boundary>(&self, b: &B) -> Option<WallState> {
        match b.motion() {
            Motion::Walls { bottom, top } => Some(WallState {
                bottom,
                top,
                drive: self.wall_drive(),
                motion: self.wall,
            }),
            _ => None,
        }
    }

    /// The top wall's drive (at rest unless a wall drive was set).
    fn wall_drive(&self) -> WallDrive {
        match self.law {
            Law::Wall(d) => d,
            _ => WallDrive::Rate(0.0),
        }
    }

    /// The velocity the top wall's disks move with over the next step.
    pub fn top_wall_velocity(&self) -> Vec2 {
        wall_velocity(self.wall.velocity, 1)
    }

    /// The velocity of wall `w` (0 bottom, 1 top).
    pub fn wall_velocity(&self, w: usize) -> Vec2 {
        wall_velocity(self.wall.velocity, w)
    }

    /// Checks that the box `b` can follow the law held now (a state read
    /// back from a file, or made by hand).
    pub fn check<B: Boundary>(&self, b: &B) -> Result<(), BoundaryError> {
        let motion = b.motion();
        let refuse = |needs| BoundaryError::DriveNotFollowed {
            drive: self.law.name(),
            needs,
            boundary: motion.describe(),
        };
        match (self.law, motion) {
            (Law::Rate, Motion::Rest | Motion::Walls { .. }) if b.shear_rate() != 0.0 => {
                Err(BoundaryError::DriveNotFollowed {
                    drive: "Rate",
                    needs: "a box that shears (a streaming rate on a box that does not)",
                    boundary: motion.describe(),
                })
            }
            (Law::Rate, _) => Ok(()),
            (Law::Oscillatory { .. } | Law::Stress { .. }, Motion::Shear) => Ok(()),
            (Law::Oscillatory { .. } | Law::Stress { .. }, _) => {
                Err(refuse("a box that shears (Lees-Edwards)"))
            }
            (Law::Wall(_), Motion::Walls { .. }) => Ok(()),
            (Law::Wall(_), _) => Err(refuse("a box between rough walls")),
        }
    }

    /// True when the state follows `drive` already on the box `b`: the same
    /// constant rate (to the bit), the same oscillation's amplitude and
    /// frequency, the same target stress and inertia, the same wall drive.
    /// Setting it again would restart what is going on (an oscillation's
    /// clock): a protocol's stage resumed from a checkpoint goes on instead.
    pub fn follows<B: Boundary>(&self, drive: &Drive, b: &B) -> bool {
        match (*drive, self.law) {
            (Drive::Rate(r), Law::Rate) => {
                !matches!(b.motion(), Motion::Walls { .. })
                    && r.to_bits() == b.shear_rate().to_bits()
            }
            (
                Drive::Oscillatory { amplitude, omega },
                Law::Oscillatory {
                    amplitude: a,
                    omega: w,
                    ..
                },
            ) => amplitude.to_bits() == a.to_bits() && omega.to_bits() == w.to_bits(),
            (
                Drive::Stress {
                    sigma0, inertia, ..
                },
                Law::Stress {
                    sigma0: s,
                    inertia: i,
                },
            ) => sigma0.to_bits() == s.to_bits() && inertia.to_bits() == i.to_bits(),
            (Drive::Wall(d), _) => {
                matches!(b.motion(), Motion::Walls { .. }) && self.wall_drive() == d
            }
            _ => false,
        }
    }

    /// Follows `drive` from now on, on the box `b`: a rate sets the box's
    /// rate; an oscillation starts from the strain now; stress control goes
    /// on from the box's rate (or from rest); a wall rate sets the top
    /// wall's velocity at once, a wall force starts from its velocity now.
    /// Refuses, naming it, a drive the box cannot follow, and parameters out
    /// of range; the state is unchanged then.
    pub fn set<B: Boundary>(&mut self, drive: Drive, b: &mut B) -> Result<(), BoundaryError> {
        let motion = b.motion();
        let refuse = |needs| BoundaryError::DriveNotFollowed {
            drive: drive.name(),
            needs,
            boundary: motion.describe(),
        };
        match (drive, motion) {
            (Drive::Rate(rate), Motion::Shear) => {
                if !rate.is_finite() {
                    return Err(BoundaryError::NonFiniteShearRate { value: rate });
                }
                b.set_shear_rate(rate);
                self.law = Law::Rate;
            }
            (Drive::Rate(0.0), Motion::Rest) => {
                self.law = Law::Rate;
            }
            (Drive::Rate(_), Motion::Rest) => {
                return Err(refuse("a box that shears (a nonzero rate)"));
            }
            (Drive::Oscillatory { amplitude, omega }, Motion::Shear) => {
                positive("amplitude", amplitude)?;
                positive("omega", omega)?;
                self.law = Law::Oscillatory {
                    amplitude,
                    omega,
                    strain0: b.strain(),
                    steps: 0,
                };
                b.set_shear_rate(amplitude * omega);
            }
            (
                Drive::Stress {
                    sigma0,
                    inertia,
                    from_rest,
                },
                Motion::Shear,
            ) => {
                if !sigma0.is_finite() {
                    return Err(BoundaryError::BadShearDrive {
                        what: "sigma0",
                        value: sigma0,
                        allowed: "finite",
                    });
                }
                positive("inertia", inertia)?;
                if from_rest {
                    b.set_shear_rate(0.0);
                }
                self.law = Law::Stress { sigma0, inertia };
            }
            (Drive::Rate(_) | Drive::Oscillatory { .. } | Drive::Stress { .. }, _) => {
                return Err(refuse("a box that shears (Lees-Edwards)"));
            }
            (Drive::Wall(d), Motion::Walls { bottom, top }) => {
                match d {
                    WallDrive::Rate(rate) => {
                        if !rate.is_finite() {
                            return Err(BoundaryError::NonFiniteShearRate { value: rate });
                        }
                        self.wall.velocity = rate * (top - bottom);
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
                self.law = Law::Wall(d);
            }
            (Drive::Wall(_), _) => return Err(refuse("a box between rough walls")),
        }
        Ok(())
    }

    /// The streaming rate the positions drift with over the next step of
    /// `dt` on the box `b`: the strain increment of [`DriveState::advance`]
    /// over `dt`, so that the affine part of the motion follows the box
    /// exactly. The box's rate unless an oscillation changes it in time.
    #[inline]
    pub fn drift_rate<B: Boundary>(&self, b: &B, dt: f64) -> f64 {
        match self.law {
            Law::Oscillatory {
                amplitude,
                omega,
                strain0,
                steps,
            } => {
                let (next, _) = Law::oscillation_at(amplitude, omega, strain0, steps + 1, dt);
                (next - b.strain()) / dt
            }
            _ => b.shear_rate(),
        }
    }

    /// Moves the box `b` (or between walls the top wall) over a step of
    /// `dt`: by `gammadot dt` at a constant or controlled rate, to
    /// `gamma(t + dt)` under an oscillation; the top wall by `v_w dt`.
    pub fn advance<B: Boundary>(&mut self, b: &mut B, dt: f64) {
        if let Motion::Walls { bottom, top } = b.motion() {
            self.wall.displacement += self.wall.velocity * dt;
            b.shear_to(self.wall.displacement / (top - bottom));
            return;
        }
        match &mut self.law {
            Law::Rate => b.shear_by(b.shear_rate() * dt),
            Law::Oscillatory {
                amplitude,
                omega,
                strain0,
                steps,
            } => {
                *steps += 1;
                let (strain, rate) = Law::oscillation_at(*amplitude, *omega, *strain0, *steps, dt);
                self.travel += (strain - b.strain()).abs();
                b.shear_to(strain);
                b.set_shear_rate(rate);
            }
            Law::Stress { .. } => {
                let d = b.shear_rate() * dt;
                self.travel += d.abs();
                b.shear_by(d);
            }
            // (Refused on a box without walls.)
            Law::Wall(_) => {}
        }
    }

    /// Hands the drive a step's feedback: between walls the force on the
    /// walls, which it records and which, for a wall pulled by a force,
    /// advances the top wall's velocity, `v_w += dt (F0 + F_x) / mass`;
    /// under stress control the step's shear stress `sigma`, which advances
    /// the box's rate, `gammadot += dt (sigma0 - sigma) / inertia`
    /// (semi-implicit Euler: the next step drifts with the new velocity or
    /// rate). A step of `dt = 0` (a force evaluation) only records.
    pub fn feed<B: Boundary>(&mut self, b: &mut B, dt: f64, feedback: Feedback) {
        match feedback {
            Feedback::Walls(force) => {
                self.wall.force = force;
                if let Law::Wall(WallDrive::Force { force: f0, mass }) = self.law {
                    self.wall.velocity += dt * (f0 + force[1].x) / mass;
                }
            }
            Feedback::Stress(sigma) => {
                if let Law::Stress { sigma0, inertia } = self.law {
                    b.set_shear_rate(b.shear_rate() + dt * (sigma0 - sigma) / inertia);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{LeesEdwards, Periodic, Walls};

    /// The serialised state of a law other than the constant rate, with its
    /// travel and the walls' motion, reads back to the same bits.
    #[test]
    fn the_state_round_trips_through_serde() {
        let mut b = LeesEdwards::at_strain(10.0, 12.0, 1e-3, 0.7).unwrap();
        let mut d = DriveState::new(
            Drive::Oscillatory {
                amplitude: 0.1,
                omega: 0.03,
            },
            &mut b,
        )
        .unwrap();
        for _ in 0..7 {
            d.advance(&mut b, 0.2);
        }
        d.set(
            Drive::Stress {
                sigma0: 1e-3,
                inertia: 2.0,
                from_rest: false,
            },
            &mut b,
        )
        .unwrap();
        d.advance(&mut b, 0.2);
        d.feed(&mut b, 0.2, Feedback::Stress(3e-4));
        let mut w = Walls::new(10.0, 20.0, 2.0, 15.0).unwrap();
        let mut dw = DriveState::new(
            Drive::Wall(WallDrive::Force {
                force: 0.3,
                mass: 40.0,
            }),
            &mut w,
        )
        .unwrap();
        dw.feed(
            &mut w,
            0.2,
            Feedback::Walls([Vec2::new(0.1, -0.2), Vec2::new(-0.05, 0.3)]),
        );
        dw.advance(&mut w, 0.2);
        for state in [d, dw, DriveState::default()] {
            let text = serde_json::to_string(&state).unwrap();
            let back: DriveState = serde_json::from_str(&text).unwrap();
            assert_eq!(back, state, "{text}");
            let bits = |s: &DriveState| {
                let w = s.wall;
                [
                    s.travel.to_bits(),
                    w.velocity.to_bits(),
                    w.displacement.to_bits(),
                    w.force[1].x.to_bits(),
                ]
            };
            assert_eq!(bits(&back), bits(&state));
        }
        assert_eq!(serde_json::to_string(&DriveState::default()).unwrap(), "{}");
        assert!(d.travel().is_some() && d.needs_stress());
        assert_eq!(dw.walls(&w).unwrap().drive(), dw.wall_drive());
    }

    /// A drive a box cannot follow is refused by name, and leaves the state
    /// and the box as they were.
    #[test]
    fn a_drive_the_box_cannot_follow_is_refused_naming_it() {
        let mut le = LeesEdwards::new(10.0, 10.0, 1e-2).unwrap();
        let before = (le, DriveState::default());
        let mut d = DriveState::default();
        let err = d
            .set(Drive::Wall(WallDrive::Rate(1e-3)), &mut le)
            .unwrap_err();
        assert!(
            matches!(
                err,
                BoundaryError::DriveNotFollowed {
                    drive: "Wall(Rate)",
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(err.to_string().contains("Wall(Rate)"), "{err}");
        assert_eq!((le, d), before);
        let mut w = Walls::new(10.0, 20.0, 2.0, 15.0).unwrap();
        for drive in [
            Drive::Rate(1e-3),
            Drive::Oscillatory {
                amplitude: 0.1,
                omega: 0.1,
            },
        ] {
            let err = d.set(drive, &mut w).unwrap_err();
            assert!(err.to_string().contains(drive.name()), "{err}");
        }
        let mut p = Periodic::new(5.0, 5.0).unwrap();
        assert!(d.set(Drive::Rate(0.0), &mut p).is_ok());
        assert!(d.set(Drive::Rate(1e-3), &mut p).is_err());
        // A law read back that the box cannot follow.
        let osc: DriveState = serde_json::from_str(r#"{"law":{"Wall":{"Rate":0.001}}}"#).unwrap();
        assert!(osc.check(&le).is_err() && osc.check(&w).is_ok());
    }

    /// The constant rate adds `gammadot dt` to the strain, the oscillation
    /// sets it from the step count, as the boxes did themselves.
    #[test]
    fn the_laws_move_the_box_as_before() {
        let mut b = LeesEdwards::at_strain(10.0, 10.0, 0.3, 0.1).unwrap();
        let mut d = DriveState::default();
        let s = b.strain();
        d.advance(&mut b, 0.2);
        assert_eq!(b.strain().to_bits(), (s + 0.3 * 0.2).to_bits());
        d.set(
            Drive::Oscillatory {
                amplitude: 0.5,
                omega: 0.25,
            },
            &mut b,
        )
        .unwrap();
        let s0 = b.strain();
        for k in 1..=5u64 {
            let rate = d.drift_rate(&b, 0.2);
            let before = b.strain();
            d.advance(&mut b, 0.2);
            let want = s0 + 0.5 * (0.25 * (k as f64 * 0.2)).sin();
            assert_eq!(b.strain().to_bits(), want.to_bits());
            assert_eq!(rate.to_bits(), ((want - before) / 0.2).to_bits());
        }
    }
}
