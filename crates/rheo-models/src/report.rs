//! What a fit says about itself: parameters with errors (or why there is
//! none), flags, the information criteria by name, correlations, and a text
//! report laid out like lmfit's `fit_report`.
//!
//! # Flags
//! A [`FitReport`] carries a [`FitFlag`] for each reason not to take the fit
//! at face value:
//! - `chi2_r above threshold`: the errors were known (the covariance is not
//!   rescaled) and the reduced chi-square exceeds [`CHI2_R_FLAG`]. The model
//!   does not describe the data within their errors (or the errors are too
//!   small); the report then also gives every error scaled by
//!   `sqrt(chi2_r)` ([`ParamEstimate::stderr_scaled`]), the error the fit
//!   would have if the misfit were noise. For fits without known errors the
//!   covariance is already scaled by `chi2_r` and no flag is raised.
//! - `at bound: <param>`: the parameter ended on a bound. Its Gaussian error
//!   means nothing there (the likelihood is cut off), so it has none
//!   ([`ParamEstimate::stderr`] is `None`).
//! - `undetermined: <param>`: the Jacobian is rank deficient, the error is
//!   infinite (`None`).
//! - `stalled`: the solver stopped at a point that fails the stationarity
//!   test ([`crate::lsq::Termination::Stalled`]); `not converged`: it hit
//!   the iteration limit.
//!
//! # Information criteria
//! With `n` residuals, `k` free parameters and `chi2` the weighted sum of
//! squares:
//! - known errors (the covariance is not rescaled): `AIC = chi2 + 2k`,
//!   `BIC = chi2 + k ln n`, which is `-2 ln L` of Gaussian errors up to a
//!   constant ([`CriterionKind::KnownErrors`]);
//! - errors unknown (covariance scaled by `chi2_r`): `AIC = n ln(chi2/n) +
//!   2k`, `BIC = n ln(chi2/n) + k ln n`, the Gaussian likelihood with the
//!   variance profiled out ([`CriterionKind::UnknownErrors`]).
//!
//! lmfit always uses the second form; [`InformationCriteria`] gives it as
//! `aic_lmfit`, `bic_lmfit` alongside, so numbers can be compared with an
//! lmfit fit of the same residuals. Compare criteria only between fits of
//! the same points with the same residual kind; lower is better.

use crate::lsq::{FitResult, Termination};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt::{self, Write as _};

/// Reduced chi-square above which a fit with known errors is flagged and
/// its errors are also given scaled by `sqrt(chi2_r)`.
///
/// 10: a misfit ten times the noise variance is visible on a log-log plot
/// of a flow curve; below it the usual cause is errors that are somewhat
/// too small (block averages of correlated samples) rather than a wrong
/// model. `rheodisk-figures` flags its figures at the same value
/// (`FLAG_CHI2_R`).
pub const CHI2_R_FLAG: f64 = 10.0;

/// Correlations whose magnitude is below this are left out of the text
/// report (lmfit's default `min_correl`).
pub const MIN_CORRELATION: f64 = 0.1;

/// A reason not to take a fit at face value (see the module docs). In JSON
/// and text it is the string of its `Display`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FitFlag {
    /// Known errors and `chi2_r > CHI2_R_FLAG`.
    Chi2RAboveThreshold,
    /// The parameter ended on a bound.
    AtBound(String),
    /// Infinite error (rank-deficient Jacobian).
    Undetermined(String),
    /// The solver stalled.
    Stalled,
    /// The solver hit its iteration limit.
    NotConverged,
}

impl fmt::Display for FitFlag {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FitFlag::Chi2RAboveThreshold => f.write_str("chi2_r above threshold"),
            FitFlag::AtBound(p) => write!(f, "at bound: {p}"),
            FitFlag::Undetermined(p) => write!(f, "undetermined: {p}"),
            FitFlag::Stalled => f.write_str("stalled"),
            FitFlag::NotConverged => f.write_str("not converged"),
        }
    }
}

impl std::str::FromStr for FitFlag {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if let Some(p) = s.strip_prefix("at bound: ") {
            return Ok(FitFlag::AtBound(p.to_string()));
        }
        if let Some(p) = s.strip_prefix("undetermined: ") {
            return Ok(FitFlag::Undetermined(p.to_string()));
        }
        match s {
            "chi2_r above threshold" => Ok(FitFlag::Chi2RAboveThreshold),
            "stalled" => Ok(FitFlag::Stalled),
            "not converged" => Ok(FitFlag::NotConverged),
            _ => Err(format!("unknown fit flag `{s}`")),
        }
    }
}

impl Serialize for FitFlag {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for FitFlag {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// Which definition the primary AIC/BIC follow (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CriterionKind {
    /// `chi2 + 2k`, `chi2 + k ln n`.
    #[serde(rename = "chi2 + 2k (known errors)")]
    KnownErrors,
    /// `n ln(chi2/n) + 2k`, `n ln(chi2/n) + k ln n`.
    #[serde(rename = "n ln(chi2/n) + 2k (errors unknown)")]
    UnknownErrors,
}

/// AIC and BIC by the definition named in `aic_kind`, and lmfit's values.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct InformationCriteria {
    /// The definition of `aic` and `bic`.
    pub aic_kind: CriterionKind,
    /// Akaike information criterion.
    pub aic: f64,
    /// Bayesian information criterion.
    pub bic: f64,
    /// `n ln(chi2/n) + 2k` (lmfit's `aic`).
    pub aic_lmfit: f64,
    /// `n ln(chi2/n) + k ln n` (lmfit's `bic`).
    pub bic_lmfit: f64,
}

impl InformationCriteria {
    /// The criteria of a fit with `n` residuals, `k` free parameters, and
    /// known errors or not.
    ///
    /// ```
    /// use rheo_models::report::{CriterionKind, InformationCriteria};
    /// let c = InformationCriteria::new(20.0, 10, 2, true);
    /// assert_eq!(c.aic_kind, CriterionKind::KnownErrors);
    /// assert!((c.aic - 24.0).abs() < 1e-12);
    /// assert!((c.aic_lmfit - (10.0 * 2.0_f64.ln() + 4.0)).abs() < 1e-12);
    /// ```
    #[must_use]
    pub fn new(chi2: f64, n: usize, k: usize, known_errors: bool) -> Self {
        let (nf, kf) = (n as f64, k as f64);
        let l = nf * (chi2 / nf).ln();
        let aic_lmfit = l + 2.0 * kf;
        let bic_lmfit = l + kf * nf.ln();
        if known_errors {
            InformationCriteria {
                aic_kind: CriterionKind::KnownErrors,
                aic: chi2 + 2.0 * kf,
                bic: chi2 + kf * nf.ln(),
                aic_lmfit,
                bic_lmfit,
            }
        } else {
            InformationCriteria {
                aic_kind: CriterionKind::UnknownErrors,
                aic: aic_lmfit,
                bic: bic_lmfit,
                aic_lmfit,
                bic_lmfit,
            }
        }
    }
}

/// One parameter of a fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamEstimate {
    /// Name.
    pub name: String,
    /// Best-fit (or fixed) value.
    pub value: f64,
    /// Standard error; `None` when fixed, at a bound or undetermined.
    pub stderr: Option<f64>,
    /// `stderr * sqrt(chi2_r)` when the fit is flagged
    /// `chi2 above threshold`, else `None`.
    pub stderr_scaled: Option<f64>,
    /// Starting value.
    pub init: Option<f64>,
    /// Held fixed.
    pub fixed: bool,
    /// Ended on a bound.
    pub at_bound: bool,
}

impl ParamEstimate {
    /// `100 stderr / |value|`, if both exist and the value is non-zero.
    #[must_use]
    pub fn percent(&self) -> Option<f64> {
        self.stderr
            .filter(|_| self.value != 0.0)
            .map(|e| 100.0 * e / self.value.abs())
    }
}

/// A fit as reported: statistics, parameters, flags and correlations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Data points (residuals).
    pub n_points: usize,
    /// Free parameters.
    pub n_free: usize,
    /// Weighted sum of squared residuals.
    pub chi2: f64,
    /// Degrees of freedom.
    pub dof: usize,
    /// `chi2 / dof`.
    pub reduced_chi2: f64,
    /// AIC and BIC, named.
    pub information: InformationCriteria,
    /// Whether the covariance was scaled by `chi2_r` (errors unknown).
    pub covariance_scaled: bool,
    /// Whether the stationarity test passed.
    pub converged: bool,
    /// Why the solver stopped.
    pub termination: Termination,
    /// Residual evaluations.
    pub evaluations: usize,
    /// The parameters.
    pub params: Vec<ParamEstimate>,
    /// Correlation matrix (`None` where a parameter has no error).
    pub correlation: Vec<Vec<Option<f64>>>,
    /// Reasons not to take the fit at face value.
    pub flags: Vec<FitFlag>,
}

impl FitReport {
    /// The report of `fit`; `fixed[j]` says parameter `j` was held fixed
    /// (empty: none), `start` the starting values (empty: not known).
    #[must_use]
    pub fn new(fit: &FitResult, fixed: &[bool], start: &[f64]) -> Self {
        let m = fit.params.len();
        let is_fixed = |j: usize| fixed.get(j).copied().unwrap_or(false);
        let n_free = (0..m).filter(|&j| !is_fixed(j)).count();
        let known = !fit.covariance_scaled;
        let mut flags = Vec::new();
        let high = known && fit.reduced_chi2.is_finite() && fit.reduced_chi2 > CHI2_R_FLAG;
        if high {
            flags.push(FitFlag::Chi2RAboveThreshold);
        }
        let scale = fit.reduced_chi2.sqrt();
        let mut params = Vec::with_capacity(m);
        for j in 0..m {
            let name = fit.param_names[j].clone();
            let at_bound = !is_fixed(j) && fit.at_bound.get(j).copied().unwrap_or(false);
            let e = fit.std_errors[j];
            let stderr = if is_fixed(j) || at_bound {
                None
            } else if e.is_finite() {
                Some(e)
            } else {
                flags.push(FitFlag::Undetermined(name.clone()));
                None
            };
            if at_bound {
                flags.push(FitFlag::AtBound(name.clone()));
            }
            params.push(ParamEstimate {
                name,
                value: fit.params[j],
                stderr,
                stderr_scaled: stderr.filter(|_| high).map(|e| e * scale),
                init: start.get(j).copied(),
                fixed: is_fixed(j),
                at_bound,
            });
        }
        match fit.termination {
            Termination::Stalled => flags.push(FitFlag::Stalled),
            Termination::MaxIterations => flags.push(FitFlag::NotConverged),
            _ => {}
        }
        let correlation = (0..m)
            .map(|a| {
                (0..m)
                    .map(|b| {
                        let ok = params[a].stderr.is_some() && params[b].stderr.is_some();
                        let d = (fit.covariance[a][a] * fit.covariance[b][b]).sqrt();
                        (ok && d > 0.0).then(|| (fit.covariance[a][b] / d).clamp(-1.0, 1.0))
                    })
                    .collect()
            })
            .collect();
        FitReport {
            n_points: fit.n_points,
            n_free,
            chi2: fit.chi2,
            dof: fit.dof,
            reduced_chi2: fit.reduced_chi2,
            information: InformationCriteria::new(fit.chi2, fit.n_points, n_free, known),
            covariance_scaled: fit.covariance_scaled,
            converged: fit.converged,
            termination: fit.termination,
            evaluations: fit.evaluations,
            params,
            correlation,
            flags,
        }
    }

    /// Whether some flag is raised.
    #[must_use]
    pub fn is_flagged(&self) -> bool {
        !self.flags.is_empty()
    }

    /// The parameter called `name`.
    #[must_use]
    pub fn param(&self, name: &str) -> Option<&ParamEstimate> {
        self.params.iter().find(|p| p.name == name)
    }

    /// Pairs with `|r| >= MIN_CORRELATION`, largest first.
    #[must_use]
    pub fn strong_correlations(&self) -> Vec<(String, String, f64)> {
        let mut v = Vec::new();
        for a in 0..self.params.len() {
            for b in a + 1..self.params.len() {
                if let Some(r) = self.correlation[a][b]
                    && r.abs() >= MIN_CORRELATION
                {
                    v.push((self.params[a].name.clone(), self.params[b].name.clone(), r));
                }
            }
        }
        v.sort_by(|x, y| y.2.abs().total_cmp(&x.2.abs()));
        v
    }

    /// The text report: `[[Fit Statistics]]`, `[[Variables]]` (value,
    /// `+/-` error and percentage, `(fixed)`, `(at bound)`, the
    /// `sqrt(chi2_r)`-scaled error of a flagged fit, the start),
    /// `[[Correlations]]` (`|r| >= 0.1`) and `[[Flags]]`. `heading` lines
    /// (model, residual kind, ...) go in a `[[Model]]` section first.
    #[must_use]
    pub fn text(&self, heading: &[String]) -> String {
        let mut s = String::new();
        if !heading.is_empty() {
            s.push_str("[[Model]]\n");
            for h in heading {
                let _ = writeln!(s, "    {h}");
            }
        }
        let ic = &self.information;
        let kind = match ic.aic_kind {
            CriterionKind::KnownErrors => "chi2 + 2k, chi2 + k ln n (known errors)",
            CriterionKind::UnknownErrors => "n ln(chi2/n) + 2k, n ln(chi2/n) + k ln n",
        };
        let _ = write!(
            s,
            "[[Fit Statistics]]\n    # fitting method   = Levenberg-Marquardt\n    \
             # function evals   = {}\n    # data points      = {}\n    \
             # variables        = {}\n    chi-square         = {:.6e}\n    \
             reduced chi-square = {:.6}\n    Akaike info crit   = {:.4}\n    \
             Bayesian info crit = {:.4}\n    AIC/BIC kind       = {kind}\n    \
             lmfit AIC, BIC     = {:.4}, {:.4}\n    termination        = {:?} ({})\n    \
             errors             = {}\n",
            self.evaluations,
            self.n_points,
            self.n_free,
            self.chi2,
            self.reduced_chi2,
            ic.aic,
            ic.bic,
            ic.aic_lmfit,
            ic.bic_lmfit,
            self.termination,
            if self.converged {
                "converged"
            } else {
                "NOT converged"
            },
            if self.covariance_scaled {
                "scaled by the reduced chi-square (no known errors)"
            } else {
                "from the given errors"
            },
        );
        s.push_str("[[Variables]]\n");
        let width = self.params.iter().map(|p| p.name.len()).max().unwrap_or(0) + 1;
        for p in &self.params {
            let name = format!("{}:", p.name);
            let _ = write!(s, "    {name:width$} {:<13.6e}", p.value);
            if p.fixed {
                s.push_str(" (fixed)");
            } else if p.at_bound {
                s.push_str(" (at bound: no symmetric error)");
            } else if let Some(e) = p.stderr {
                let _ = write!(s, " +/- {e:.3e}");
                if let Some(pc) = p.percent() {
                    let _ = write!(s, " ({pc:.2}%)");
                }
                if let Some(es) = p.stderr_scaled {
                    let _ = write!(s, " [+/- {es:.3e} scaled by sqrt(chi2_r)]");
                }
            } else {
                s.push_str(" +/- inf (undetermined)");
            }
            if let (Some(i), false) = (p.init, p.fixed) {
                let _ = write!(s, " (init = {i:.6e})");
            }
            s.push('\n');
        }
        let cor = self.strong_correlations();
        if !cor.is_empty() {
            let _ = writeln!(
                s,
                "[[Correlations]] (unreported correlations are < {MIN_CORRELATION:.3})"
            );
            for (a, b, r) in cor {
                let _ = writeln!(s, "    C({a}, {b}) = {r:+.4}");
            }
        }
        if !self.flags.is_empty() {
            s.push_str("[[Flags]]\n");
            for f in &self.flags {
                let _ = writeln!(s, "    {f}");
            }
        }
        s
    }
}

/// The warnings `rheodisk fit` prints for a fit of `model`: one for a
/// stalled or unconverged solver (with the iterations, restarts, scaled
/// gradient and the flat parameters), then one per other flag.
#[must_use]
pub fn warnings(model: &str, fit: &FitResult, report: &FitReport) -> Vec<String> {
    let mut w = Vec::new();
    let flat = fit.flat_params();
    let plateau = if flat.is_empty() {
        String::new()
    } else {
        format!(
            "; {} do not move the residuals (a plateau)",
            flat.join(", ")
        )
    };
    match fit.termination {
        Termination::Stalled => w.push(format!(
            "fit of {model} stalled: the solver stopped improving after {} iterations and {} \
             restarts, the scaled gradient is {:.3e}{plateau}; the parameters are not a minimum",
            fit.iterations, fit.restarts, fit.scaled_gradient
        )),
        Termination::MaxIterations => w.push(format!(
            "fit of {model} hit the iteration limit after {} iterations, the scaled gradient is \
             {:.3e}{plateau}; the parameters are not a minimum",
            fit.iterations, fit.scaled_gradient
        )),
        _ => {}
    }
    for f in &report.flags {
        match f {
            FitFlag::Chi2RAboveThreshold => w.push(format!(
                "{f}: reduced chi-square {:.3} > {CHI2_R_FLAG}; the model misses the data by more \
                 than their errors (errors scaled by sqrt(chi2_r) are given as well)",
                report.reduced_chi2
            )),
            FitFlag::AtBound(p) => w.push(format!("{f}: {p} has no symmetric error")),
            FitFlag::Undetermined(p) => {
                w.push(format!(
                    "{f}: the data do not determine {p} (infinite error)"
                ));
            }
            FitFlag::Stalled | FitFlag::NotConverged => {}
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lsq::{LeastSquaresProblem, LmOptions, levenberg_marquardt};

    /// `y = a exp(-b x)` on `x = 1..10`, data from `a = 3, b = 0.5`.
    struct Exp;

    impl LeastSquaresProblem for Exp {
        fn n_params(&self) -> usize {
            2
        }
        fn n_residuals(&self) -> usize {
            10
        }
        fn residuals(&self, p: &[f64], out: &mut [f64]) {
            for (i, o) in out.iter_mut().enumerate() {
                let x = 1.0 + i as f64;
                *o = p[0] * (-p[1] * x).exp() - 3.0 * (-0.5 * x).exp();
            }
        }
    }

    #[test]
    fn stalled_fit_gets_a_warning_and_a_flag_and_converged_fit_none() {
        // exp(-1000 x) vanishes on the data: without restarts the fit stalls.
        let opts = LmOptions {
            restarts: 0,
            ..LmOptions::default()
        };
        let fit = levenberg_marquardt(&Exp, &[1.0, 1000.0], &[], &opts).unwrap();
        let report = FitReport::new(&fit, &[], &[]);
        assert!(report.flags.contains(&FitFlag::Stalled));
        let w = warnings("exp", &fit, &report);
        let w = &w[0];
        assert!(w.starts_with("fit of exp stalled:"), "{w}");
        assert!(w.contains("the scaled gradient is"), "{w}");
        assert!(w.contains("p0, p1 do not move the residuals"), "{w}");
        assert!(w.ends_with("the parameters are not a minimum"), "{w}");
        let text = report.text(&[]);
        assert!(
            text.contains("[[Flags]]") && text.contains("    stalled\n"),
            "{text}"
        );
        let fit = levenberg_marquardt(&Exp, &[1.0, 0.1], &[], &LmOptions::default()).unwrap();
        assert!(fit.converged);
        let report = FitReport::new(&fit, &[], &[]);
        assert!(warnings("exp", &fit, &report).is_empty());
        assert!(report.flags.is_empty());
    }
}
