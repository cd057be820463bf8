//! The time-dependent fluidity model, whose steady state is the flow curve
//! of [`crate::models::Fluidity`] (Eq. 3 of Irani, Chaudhuri, Heussinger,
//! PRL 112, 188303 (2014)).
//!
//! # The model
//! The stress is a viscous part plus a structural part `sigma_s`, carried by
//! the attractive network, whose fluidity `a` (rate per structural stress)
//! evolves by ageing and shear rejuvenation:
//!
//! - `sigma = eta gammadot^2 + sigma_s` (Bagnold viscous term, the default
//!   [`ViscousTerm::Bagnold`]; see "Reading PHYSICS.md" below),
//! - `sigma_s = gammadot / a`,
//! - `da/dt = -a / tau_0 + r_1 sigma_s gammadot`,
//! - `1 / tau_0 = exp(-r_0 sigma_s gammadot)`.
//!
//! Units: `a` is `1 / ([sigma] [t])`; `r_1` is `1/[sigma]^2` (so that
//! `r_1 sigma_s gammadot` is a rate of `a`); `r_0` is `[t]/[sigma]`
//! (`r_0 sigma_s gammadot` is dimensionless); the ageing time `tau_0` is in
//! units of the microscopic time (the model's time unit is that of the
//! simulation, 1 here).
//!
//! # Steady state (derivation)
//! `da/dt = 0` gives `a exp(-r_0 sigma_s gammadot) = r_1 sigma_s gammadot`;
//! with `a = gammadot / sigma_s`, `exp(-r_0 sigma_s gammadot) = r_1 sigma_s^2`.
//! Write `sigma_s = sigma_y s` with `sigma_y = 1 / sqrt(r_1)`: `s^2 =
//! exp(-r_0 sigma_y gammadot s)`, i.e. `s = exp(-x s)` with
//! `x = gammadot tau`, `tau = r_0 sigma_y / 2 = r_0 / (2 sqrt(r_1))`. Then
//! `(x s) e^(x s) = x`, so `x s = W(x)` (principal branch, as `x s > 0`) and
//!
//! `sigma_s = sigma_y W(gammadot tau) / (gammadot tau)`,
//!
//! unique for every rate. Adding the viscous term gives Eq. 3,
//! `sigma = sigma_y W(gammadot tau)/(gammadot tau) + eta gammadot^2`.
//!
//! # Reading PHYSICS.md
//! PHYSICS.md writes the total stress as `sigma = eta gammadot + sigma_s`
//! but Eq. 3 has `eta gammadot^2`. The viscous term does not enter the
//! fluidity equation, so the derivation above fixes only `sigma_s`; the two
//! statements agree only if the viscous stress is Bagnold-like,
//! `eta gammadot^2` (as for the dissipative repulsive disks below jamming,
//! whose flow is Bagnold). That is the default here, so that the steady
//! state is Eq. 3 exactly; [`ViscousTerm::Newtonian`] gives the literal
//! `eta gammadot` reading, whose steady state is Eq. 3 with `eta gammadot`
//! in place of `eta gammadot^2`.
//!
//! # Imposed stress
//! Under an imposed stress `sigma` the state is one number, `a`, and
//! `d ln a / dt = r_1 sigma_s gammadot / a - exp(-r_0 sigma_s gammadot)`
//! with `gammadot` solving `sigma = eta gammadot^2 + gammadot / a`. As
//! `a -> 0`, `d ln a / dt -> r_1 sigma^2 - 1`: below the yield stress the
//! arrested state `a = 0` attracts. If the steady flow curve is
//! non-monotonic and `sigma_min < sigma < sigma_y`, the steady state on the
//! decreasing branch is unstable: a fluidity above it runs away to the
//! steady state on the high-rate (increasing) branch, a fluidity below it
//! decays to arrest. [`FluidityOde::steady_rates_at_stress`] gives those
//! steady states.
//!
//! The integrator is the adaptive Dormand-Prince 5(4) Runge-Kutta scheme on
//! `ln a` (which keeps `a > 0` and turns the exponential approach to arrest
//! into a straight line).

use crate::curve::log_grid;
use crate::error::{ModelError, Result};
use crate::lambert::w0_over_x;
use serde::{Deserialize, Serialize};

/// The viscous (non-structural) part of the stress.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ViscousTerm {
    /// `eta gammadot |gammadot|` (Bagnold): steady state is Eq. 3.
    #[default]
    Bagnold,
    /// `eta gammadot` (Newtonian).
    Newtonian,
}

/// Parameters of the time-dependent fluidity model (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FluidityOde {
    /// Ageing exponent `r_0`, `[t]/[sigma]`.
    pub r0: f64,
    /// Rejuvenation rate `r_1`, `1/[sigma]^2`.
    pub r1: f64,
    /// Viscous coefficient (`[sigma] [t]^2` for Bagnold, `[sigma] [t]` for Newtonian).
    pub eta: f64,
    /// Form of the viscous term.
    pub viscous: ViscousTerm,
}

/// Integrator settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct OdeOptions {
    /// Relative tolerance on `ln a`.
    pub rtol: f64,
    /// Absolute tolerance on `ln a` (that is, relative on `a`).
    pub atol: f64,
    /// First trial step.
    pub initial_step: f64,
    /// Largest step (make it shorter than any feature of an imposed
    /// rate or stress history that the error control should not step over).
    pub max_step: f64,
    /// Step budget.
    pub max_steps: usize,
}

impl Default for OdeOptions {
    fn default() -> Self {
        OdeOptions {
            rtol: 1e-9,
            atol: 1e-10,
            initial_step: 1e-3,
            max_step: f64::INFINITY,
            max_steps: 1_000_000,
        }
    }
}

/// A trajectory: one entry per accepted step (the initial state first).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Times.
    pub t: Vec<f64>,
    /// Fluidity `a`.
    pub fluidity: Vec<f64>,
    /// Shear rate.
    pub gammadot: Vec<f64>,
    /// Total stress.
    pub sigma: Vec<f64>,
}

impl Trajectory {
    /// The last state `(t, a, gammadot, sigma)`.
    #[must_use]
    pub fn last(&self) -> Option<(f64, f64, f64, f64)> {
        let i = self.t.len().checked_sub(1)?;
        Some((self.t[i], self.fluidity[i], self.gammadot[i], self.sigma[i]))
    }
}

impl FluidityOde {
    /// Checks `r0 > 0`, `r1 > 0`, `eta >= 0`.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`].
    pub fn new(r0: f64, r1: f64, eta: f64, viscous: ViscousTerm) -> Result<Self> {
        for (name, v, ok) in [
            ("r0", r0, r0 > 0.0),
            ("r1", r1, r1 > 0.0),
            ("eta", eta, eta >= 0.0),
        ] {
            if !(ok && v.is_finite()) {
                return Err(ModelError::InvalidParameter { name, value: v });
            }
        }
        Ok(FluidityOde {
            r0,
            r1,
            eta,
            viscous,
        })
    }

    /// The model whose steady state is Eq. 3 with the given `sigma_y`,
    /// `tau`, `eta`: `r_1 = 1/sigma_y^2`, `r_0 = 2 tau / sigma_y`, Bagnold.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] for non-positive `sigma_y` or `tau`,
    /// negative `eta`.
    ///
    /// ```
    /// use rheo_models::curve::CurveModel;
    /// use rheo_models::models::Fluidity;
    /// use rheo_models::ode::FluidityOde;
    /// let m = FluidityOde::from_steady(1e-3, 1e4, 10.0).unwrap();
    /// assert!((m.sigma_y() - 1e-3).abs() < 1e-18 && (m.tau() - 1e4).abs() < 1e-9);
    /// let g = 3e-4;
    /// assert!((m.steady_stress(g) - Fluidity.eval(&[1e-3, 1e4, 10.0], g)).abs() < 1e-18);
    /// // The right-hand side vanishes at the steady fluidity.
    /// assert!(m.fluidity_rate(m.steady_fluidity(g), g).abs() < 1e-9 * m.steady_fluidity(g));
    /// ```
    pub fn from_steady(sigma_y: f64, tau: f64, eta: f64) -> Result<Self> {
        if !(sigma_y > 0.0 && sigma_y.is_finite()) {
            return Err(ModelError::InvalidParameter {
                name: "sigma_y",
                value: sigma_y,
            });
        }
        if !(tau > 0.0 && tau.is_finite()) {
            return Err(ModelError::InvalidParameter {
                name: "tau",
                value: tau,
            });
        }
        Self::new(
            2.0 * tau / sigma_y,
            1.0 / (sigma_y * sigma_y),
            eta,
            ViscousTerm::Bagnold,
        )
    }

    /// Steady yield stress `1 / sqrt(r_1)`.
    #[must_use]
    pub fn sigma_y(&self) -> f64 {
        1.0 / self.r1.sqrt()
    }

    /// Steady restructuring time `r_0 / (2 sqrt(r_1))`.
    #[must_use]
    pub fn tau(&self) -> f64 {
        self.r0 / (2.0 * self.r1.sqrt())
    }

    /// Viscous stress at rate `g`.
    #[must_use]
    pub fn viscous_stress(&self, g: f64) -> f64 {
        match self.viscous {
            ViscousTerm::Bagnold => self.eta * g * g.abs(),
            ViscousTerm::Newtonian => self.eta * g,
        }
    }

    /// Steady structural stress `sigma_y W(g tau)/(g tau)` (for `g >= 0`).
    #[must_use]
    pub fn steady_structural_stress(&self, g: f64) -> f64 {
        self.sigma_y() * w0_over_x(g * self.tau())
    }

    /// Steady total stress: Eq. 3 for the Bagnold viscous term.
    #[must_use]
    pub fn steady_stress(&self, g: f64) -> f64 {
        self.steady_structural_stress(g) + self.viscous_stress(g)
    }

    /// Steady fluidity `g / sigma_s(g)`.
    #[must_use]
    pub fn steady_fluidity(&self, g: f64) -> f64 {
        g / self.steady_structural_stress(g)
    }

    /// `da/dt` at fluidity `a` and rate `g`.
    #[must_use]
    pub fn fluidity_rate(&self, a: f64, g: f64) -> f64 {
        a * self.log_rate(g / a, g)
    }

    /// `d ln a / dt = r_1 sigma_s gammadot / a - exp(-r_0 sigma_s gammadot)`,
    /// written with `gammadot / a = sigma_s` as
    /// `r_1 sigma_s^2 - exp(-r_0 sigma_s gammadot)`, finite even when `a`
    /// underflows in an arrest.
    fn log_rate(&self, sigma_s: f64, g: f64) -> f64 {
        self.r1 * sigma_s * sigma_s - (-self.r0 * sigma_s * g).exp()
    }

    /// The rate at which the total stress is `sigma` for fluidity `a`:
    /// the root of `sigma = viscous(g) + g / a` (odd in `sigma`).
    #[must_use]
    pub fn rate_from_stress(&self, a: f64, sigma: f64) -> f64 {
        let s = sigma.abs();
        let g = match self.viscous {
            // eta g^2 + g/a - s = 0, in the form without cancellation.
            ViscousTerm::Bagnold => {
                let b = 1.0 / a;
                2.0 * s / (b + (b * b + 4.0 * self.eta * s).sqrt())
            }
            ViscousTerm::Newtonian => s / (self.eta + 1.0 / a),
        };
        g.copysign(sigma)
    }

    /// The steady rates at which the steady stress equals `sigma`, in
    /// increasing order, searched on `[rate_min, rate_max]` (log grid and
    /// bisection). For `sigma_min < sigma < sigma_y` of a non-monotonic
    /// curve there are two: the unstable one on the decreasing branch and
    /// the stable one on the increasing branch.
    ///
    /// # Errors
    /// [`ModelError::InvalidInterval`] unless `0 < rate_min < rate_max`.
    pub fn steady_rates_at_stress(
        &self,
        sigma: f64,
        rate_min: f64,
        rate_max: f64,
    ) -> Result<Vec<f64>> {
        if !(rate_min > 0.0 && rate_max > rate_min && rate_max.is_finite()) {
            return Err(ModelError::InvalidInterval {
                lower: rate_min,
                upper: rate_max,
            });
        }
        let grid = log_grid(rate_min, rate_max, 2000);
        let f = |g: f64| self.steady_stress(g) - sigma;
        let mut roots = Vec::new();
        for w in grid.windows(2) {
            let (mut lo, mut hi) = (w[0], w[1]);
            let (flo, fhi) = (f(lo), f(hi));
            if flo == 0.0 {
                roots.push(lo);
                continue;
            }
            if flo * fhi >= 0.0 {
                continue;
            }
            let s_lo = flo.signum();
            for _ in 0..200 {
                let mid = (lo * hi).sqrt();
                if mid <= lo || mid >= hi {
                    break;
                }
                if f(mid).signum() == s_lo {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            roots.push((lo * hi).sqrt());
        }
        Ok(roots)
    }

    /// Integrates under an imposed rate history `gammadot(t)` from fluidity
    /// `a0 > 0` at `t = 0` to `t_end`.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] for `a0 <= 0` or `t_end < 0`, and
    /// the integrator's errors ([`ModelError::StepSizeUnderflow`],
    /// [`ModelError::TooManySteps`], [`ModelError::OdeNonFinite`]).
    ///
    /// ```
    /// use rheo_models::ode::{FluidityOde, OdeOptions};
    /// // Start-up at constant rate from a nearly arrested state: the stress
    /// // overshoots, then relaxes to the steady value of Eq. 3.
    /// let m = FluidityOde::from_steady(1e-3, 1e4, 10.0).unwrap();
    /// let g = 1e-3;
    /// let tr = m.rate_controlled(|_| g, 1e-3, 2e5, &OdeOptions::default()).unwrap();
    /// let peak = tr.sigma.iter().cloned().fold(0.0, f64::max);
    /// let (_, _, _, s_end) = tr.last().unwrap();
    /// assert!(peak > 1.2 * s_end);
    /// assert!((s_end / m.steady_stress(g) - 1.0).abs() < 1e-6);
    /// ```
    pub fn rate_controlled(
        &self,
        gammadot: impl Fn(f64) -> f64,
        a0: f64,
        t_end: f64,
        opts: &OdeOptions,
    ) -> Result<Trajectory> {
        let state = |a: f64, t: f64| {
            let g = gammadot(t);
            (g, g / a)
        };
        self.integrate(&state, a0, t_end, opts)
    }

    /// Integrates under an imposed stress history `sigma(t)` from fluidity
    /// `a0 > 0` at `t = 0` to `t_end`. The rate follows from the stress and
    /// the fluidity at every instant ([`FluidityOde::rate_from_stress`]).
    ///
    /// # Errors
    /// As [`FluidityOde::rate_controlled`].
    pub fn stress_controlled(
        &self,
        sigma: impl Fn(f64) -> f64,
        a0: f64,
        t_end: f64,
        opts: &OdeOptions,
    ) -> Result<Trajectory> {
        let state = |a: f64, t: f64| {
            let s = sigma(t);
            let g = self.rate_from_stress(a, s);
            (g, s - self.viscous_stress(g))
        };
        self.integrate(&state, a0, t_end, opts)
    }

    /// `state(a, t)` gives the rate and the structural stress.
    fn integrate(
        &self,
        state: &dyn Fn(f64, f64) -> (f64, f64),
        a0: f64,
        t_end: f64,
        opts: &OdeOptions,
    ) -> Result<Trajectory> {
        if !(a0 > 0.0 && a0.is_finite()) {
            return Err(ModelError::InvalidParameter {
                name: "a0",
                value: a0,
            });
        }
        if !(t_end >= 0.0 && t_end.is_finite()) {
            return Err(ModelError::InvalidParameter {
                name: "t_end",
                value: t_end,
            });
        }
        let rhs = |t: f64, y: f64| -> f64 {
            let (g, ss) = state(y.exp(), t);
            self.log_rate(ss, g)
        };
        let mut tr = Trajectory::default();
        let mut record = |t: f64, y: f64| {
            let a = y.exp();
            let (g, ss) = state(a, t);
            tr.t.push(t);
            tr.fluidity.push(a);
            tr.gammadot.push(g);
            tr.sigma.push(self.viscous_stress(g) + ss);
        };
        let mut t = 0.0;
        let mut y = a0.ln();
        record(t, y);
        let mut h = opts
            .initial_step
            .min(opts.max_step)
            .min(t_end.max(f64::MIN_POSITIVE));
        let mut steps = 0;
        let mut k1 = rhs(t, y);
        while t < t_end {
            if steps >= opts.max_steps {
                return Err(ModelError::TooManySteps { steps, t });
            }
            h = h.min(t_end - t).min(opts.max_step);
            if h <= 1e-14 * t.abs().max(1e-300) {
                return Err(ModelError::StepSizeUnderflow { t, step: h });
            }
            let (y_new, err, k7) = dopri_step(&rhs, t, y, h, k1);
            let scale = opts.atol + opts.rtol * y.abs().max(y_new.abs());
            let e = (err / scale).abs();
            if !y_new.is_finite() || !e.is_finite() {
                if h <= 1e-12 * t.abs().max(1.0) {
                    return Err(ModelError::OdeNonFinite { t });
                }
                h *= 0.1;
                continue;
            }
            if e <= 1.0 {
                t += h;
                y = y_new;
                k1 = k7;
                steps += 1;
                record(t, y);
            }
            let factor = if e == 0.0 {
                5.0
            } else {
                (0.9 * e.powf(-0.2)).clamp(0.2, 5.0)
            };
            h *= factor;
        }
        Ok(tr)
    }
}

/// One Dormand-Prince 5(4) step (FSAL): new state, error estimate, and the
/// derivative at the new point.
fn dopri_step(f: &dyn Fn(f64, f64) -> f64, t: f64, y: f64, h: f64, k1: f64) -> (f64, f64, f64) {
    const C2: f64 = 1.0 / 5.0;
    const C3: f64 = 3.0 / 10.0;
    const C4: f64 = 4.0 / 5.0;
    const C5: f64 = 8.0 / 9.0;
    let k2 = f(t + C2 * h, y + h * (k1 / 5.0));
    let k3 = f(t + C3 * h, y + h * (3.0 / 40.0 * k1 + 9.0 / 40.0 * k2));
    let k4 = f(
        t + C4 * h,
        y + h * (44.0 / 45.0 * k1 - 56.0 / 15.0 * k2 + 32.0 / 9.0 * k3),
    );
    let k5 = f(
        t + C5 * h,
        y + h
            * (19372.0 / 6561.0 * k1 - 25360.0 / 2187.0 * k2 + 64448.0 / 6561.0 * k3
                - 212.0 / 729.0 * k4),
    );
    let k6 = f(
        t + h,
        y + h
            * (9017.0 / 3168.0 * k1 - 355.0 / 33.0 * k2
                + 46732.0 / 5247.0 * k3
                + 49.0 / 176.0 * k4
                - 5103.0 / 18656.0 * k5),
    );
    let y5 = y + h
        * (35.0 / 384.0 * k1 + 500.0 / 1113.0 * k3 + 125.0 / 192.0 * k4 - 2187.0 / 6784.0 * k5
            + 11.0 / 84.0 * k6);
    let k7 = f(t + h, y5);
    let err = h
        * (71.0 / 57600.0 * k1 - 71.0 / 16695.0 * k3 + 71.0 / 1920.0 * k4
            - 17253.0 / 339200.0 * k5
            + 22.0 / 525.0 * k6
            - 1.0 / 40.0 * k7);
    (y5, err, k7)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dopri_integrates_exponential_decay() {
        // d ln a/dt = -1 with the rate-controlled model at zero rate (ageing).
        let m = FluidityOde::new(1.0, 1.0, 0.0, ViscousTerm::Bagnold).unwrap();
        let tr = m
            .rate_controlled(|_| 0.0, 1.0, 10.0, &OdeOptions::default())
            .unwrap();
        let (t, a, _, _) = tr.last().unwrap();
        assert_eq!(t, 10.0);
        assert!((a - (-10.0f64).exp()).abs() < 1e-12);
    }

    #[test]
    fn rate_from_stress_inverts_the_stress() {
        for visc in [ViscousTerm::Bagnold, ViscousTerm::Newtonian] {
            let m = FluidityOde::new(2e7, 1e6, 10.0, visc).unwrap();
            for &(a, s) in &[(1.0, 1e-3), (1e-4, 5e-4), (50.0, 2e-2)] {
                let g = m.rate_from_stress(a, s);
                let back = m.viscous_stress(g) + g / a;
                assert!((back - s).abs() < 1e-14 * s, "{visc:?} {a} {s}");
            }
        }
    }
}
