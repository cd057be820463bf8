//! Rheology models for sheared soft disks, and the fits that go with them.
//!
//! Depends on nothing of the simulator: use it on flow curves from rheodisk,
//! from LAMMPS or from a rheometer.
//!
//! - [`lambert`]: the Lambert W function (both real branches, a few ulps).
//! - [`lsq`]: weighted nonlinear least squares (Levenberg-Marquardt on faer's
//!   SVD) with bounds, covariance, reduced chi-square, AIC/BIC.
//! - [`curve`]: one-variable curve fits: data, residual kinds (absolute,
//!   log, relative), the [`curve::CurveModel`] trait, [`curve::fit_curve`].
//! - [`models`]: flow curves `sigma(gammadot)`: Herschel-Bulkley, Bingham,
//!   power law, Bagnold and the Lambert-W fluidity model (Eq. 3 of Irani,
//!   Chaudhuri, Heussinger, PRL 112, 188303 (2014)).
//! - [`flow_fit`]: the one fitting path for flow curves (seed averages,
//!   residual kind, start/fixed/bounds by name), used by `rheodisk fit` and
//!   `rheodisk figures`: [`flow_fit::fit_flow_curve`],
//!   [`flow_fit::fit_flow_joint`].
//! - [`report`]: parameters with errors or "at bound", flags, AIC/BIC by
//!   name, correlations, an lmfit-style text report.
//! - [`params`]: start values, fixed values and bounds by parameter name.
//! - [`connectivity`]: the connectivity collapse fitted where the law
//!   applies (weak attraction, linear part).
//! - [`joint`]: the fluidity model fitted to several curves with
//!   `tau = c / u` and a shared `c`.
//! - [`scaling`]: the jamming scaling laws and the collapse coordinates.
//! - [`flow`]: yield stress from the lowest rates, non-monotonic branches,
//!   the minimum of a fitted curve.
//! - [`ode`]: the time-dependent fluidity model under imposed rate or stress.
//! - [`oscillatory`]: moduli per cycle of oscillatory shear, higher
//!   harmonics, the yield strain of an amplitude sweep, the start-up
//!   overshoot, the creep compliance, static and dynamic yield stresses.
//!
//! ```
//! use rheo_models::curve::{CurveData, FitOptions, ResidualKind, fit_curve, log_grid};
//! use rheo_models::models::{Fluidity, model_by_name};
//! use rheo_models::curve::CurveModel;
//! let x = log_grid(1e-6, 1e-1, 30);
//! let y = x.iter().map(|&g| Fluidity.eval(&[1e-3, 1e4, 10.0], g)).collect();
//! let data = CurveData::new(x, y, None).unwrap();
//! let model = model_by_name("fluidity").unwrap();
//! let fit = fit_curve(model.as_ref(), &data, &FitOptions::with_residuals(ResidualKind::Log)).unwrap();
//! assert!((fit.params[1] / 1e4 - 1.0).abs() < 1e-9);
//! ```
#![warn(missing_docs)]

pub mod connectivity;
pub mod curve;
pub mod error;
pub mod flow;
pub mod flow_fit;
pub mod joint;
pub mod lambert;
pub mod lsq;
pub mod models;
pub mod ode;
pub mod oscillatory;
pub mod params;
pub mod report;
pub mod scaling;

pub use curve::{CurveData, CurveModel, FitOptions, ResidualKind, fit_curve};
pub use error::{ModelError, Result};
pub use flow_fit::{FlowFit, FlowFitOptions, FlowPoint, SeedTreatment, fit_flow_curve};
pub use lsq::{Bound, FitResult, LeastSquaresProblem, LmOptions, levenberg_marquardt};
pub use report::{CHI2_R_FLAG, FitFlag, FitReport};
