//! The definitions of figures 1-4 from the flow curves of a campaign table:
//! [`flow`] (figures 1 and 3a, 3b: curves against the rate) and [`scaling`]
//! (figures 2, 3c, 4a, 4b: the low-rate values and the collapses).

pub(crate) mod flow;
pub(crate) mod scaling;

use crate::analysis::FitSummary;
use crate::num;
use crate::plot::Plot;
use serde_json::Value;

/// A figure and the numbers behind it, or why it was skipped.
pub(crate) type Figure = Result<(Plot, Value), String>;

/// Axis label of the shear rate, in units of `sqrt(ε / m d_s²)`.
pub(crate) const RATE: &str = "shear rate γ̇ / (ε / m d_s^2)^{1/2}";
/// Axis label of the shear stress.
pub(crate) const STRESS: &str = "shear stress σ / (ε / d_s^2)";
/// Axis label of the yield stress.
pub(crate) const YIELD: &str = "yield stress σ_y / (ε / d_s^2)";
/// Axis label of the packing fraction.
pub(crate) const PHI: &str = "packing fraction φ";
/// Axis label of the coordination number.
pub(crate) const Z: &str = "coordination number z";

/// Points of a fitted curve's fine grid (log-spaced over the data range).
pub const FIT_GRID: usize = 400;

/// Reduced chi-square above which a fit is flagged in the figures (drawn
/// dashed grey, the reason in the legend).
pub const FLAG_CHI2_R: f64 = rheo_models::CHI2_R_FLAG;

/// Why a fit is not to be trusted, if it is not: the solver did not
/// converge, a parameter ended on a bound, or the reduced chi-square exceeds
/// [`FLAG_CHI2_R`]. In the figures' markup (`χ^2_r`).
pub fn fit_flag(s: &FitSummary) -> Option<String> {
    let mut why = Vec::new();
    if !s.converged {
        why.push("not converged".to_owned());
    }
    if !s.at_bound.is_empty() {
        let names: Vec<String> = s.at_bound.iter().map(|n| param_markup(n)).collect();
        why.push(format!("{} at bound", names.join(", ")));
    }
    if s.reduced_chi2.is_finite() && s.reduced_chi2 > FLAG_CHI2_R {
        why.push(format!(
            "χ^2_r = {} > {}",
            significant(s.reduced_chi2),
            label_num(FLAG_CHI2_R)
        ));
    }
    (!why.is_empty()).then(|| why.join("; "))
}

/// `x` to about three significant digits (`597`, `35.4`, `1.23`).
pub(crate) fn significant(x: f64) -> String {
    let digits = (2 - x.abs().log10().floor() as i32).clamp(0, 6) as usize;
    format!("{x:.digits$}")
}

/// A parameter name in the figures' markup: `phi_J` as `φ_J`, `zeta_0` as
/// `ζ_0`, `tau` as `τ`.
pub fn param_markup(name: &str) -> String {
    let (head, sub) = name.split_once('_').unwrap_or((name, ""));
    let head = match head {
        "phi" => "φ",
        "zeta" => "ζ",
        "tau" => "τ",
        "sigma" => "σ",
        "eta" => "η",
        "alpha" => "α",
        "gammadot" => "γ̇",
        other => other,
    };
    if sub.is_empty() {
        head.to_owned()
    } else {
        format!("{head}_{{{sub}}}")
    }
}

/// A number for figure text: as [`num`] for moderate numbers, else
/// `2×10^{-4}` (a real superscript when drawn).
pub fn label_num(x: f64) -> String {
    if x == 0.0 || (1e-2..1e4).contains(&x.abs()) || !x.is_finite() {
        return num(x);
    }
    let s = format!("{x:.2e}");
    let (m, e) = s.split_once('e').expect("exponent form");
    let m = m.trim_end_matches('0').trim_end_matches('.');
    let e: i32 = e.parse().expect("an integer exponent");
    if m == "1" {
        format!("10^{{{e}}}")
    } else {
        format!("{m}×10^{{{e}}}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_names_in_markup() {
        assert_eq!(label_num(2e-4), "2×10^{-4}");
        assert_eq!(label_num(1e-5), "10^{-5}");
        assert_eq!(label_num(0.82), "0.82");
        assert_eq!(param_markup("phi_J"), "φ_{J}");
        assert_eq!(param_markup("zeta_0"), "ζ_{0}");
    }
}
