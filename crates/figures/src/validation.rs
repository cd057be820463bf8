//! The study's numbers against rheodisk's: `validation.md` and
//! `validation.json`, written by [`crate::draw_figures`] beside the figures.
//!
//! Each row gives a number the study quotes, its value there, rheodisk's
//! value with its standard error and the fit's reduced chi-square, the
//! deviation in units of the error, and how the value was obtained (which
//! points, which law, which weights), all read from the fits of figures 2,
//! 3c, 4a and 4b. A number whose fit was skipped says why.

use crate::analysis::LowRate;
use serde_json::{Value, json};

/// The numbers the study quotes (Irani, Chaudhuri & Heussinger, PRL 112,
/// 188303 (2014)): `(key, name, value, where)`.
pub const STUDY: [(&str, &str, f64, &str); 8] = [
    (
        "phi_J",
        "phi_J (yield-stress law)",
        0.843,
        "sigma_y = A (phi - phi_J)^alpha, u = 0 (figure 2)",
    ),
    (
        "alpha",
        "alpha",
        1.04,
        "sigma_y = A (phi - phi_J)^alpha, u = 0 (figure 2)",
    ),
    (
        "alpha_near_jamming",
        "alpha near jamming",
        1.04,
        "sigma_y = A (phi - phi_J)^alpha, u = 0 (figure 2), fitted again close to phi_J",
    ),
    (
        "zeta_0",
        "zeta_0",
        3.78,
        "z_0 - 4 = zeta_0 (phi - phi_J)^(1/2), u = 0 (figure 3)",
    ),
    (
        "phi_J_contacts",
        "phi_J (contact law)",
        0.843,
        "z_0 - 4 = zeta_0 (phi - phi_J)^(1/2), u = 0 (figure 3)",
    ),
    (
        "z0_attractive",
        "z_0 below jamming, u > 0",
        4.0,
        "z_0 near z_iso = 4 for attractive packings below phi_J (figure 3)",
    ),
    (
        "c_a",
        "c_a (tau_a = c_a / u)",
        0.5,
        "the connectivity collapse z_0 - z against gammadot tau_a (figure 4b)",
    ),
    (
        "b_tau_a",
        "b (tau_a ~ u^-b)",
        1.0,
        "tau_a = c_a / u: the collapse of figure 4b by shifts along the rate",
    ),
];

/// Deviation (in errors) beyond which a row says the numbers disagree.
pub const DISAGREE_SIGMAS: f64 = 3.0;

/// One row of the table.
#[derive(Debug, Clone, PartialEq)]
struct Row {
    key: &'static str,
    name: &'static str,
    study: f64,
    value: Option<f64>,
    err: Option<f64>,
    chi2_r: Option<f64>,
    how: String,
}

impl Row {
    /// Whether the fit's reduced chi-square is above
    /// [`rheo_models::CHI2_R_FLAG`]: the error is then scaled by
    /// `sqrt(chi2_r)`.
    fn flagged(&self) -> bool {
        self.chi2_r.is_some_and(|c| c > rheo_models::CHI2_R_FLAG)
    }

    /// The error the deviation is measured in: the fit's, scaled by
    /// `sqrt(chi2_r)` when the fit is flagged.
    fn error(&self) -> Option<f64> {
        let e = self.err?;
        Some(if self.flagged() {
            e * self.chi2_r.unwrap_or(1.0).sqrt()
        } else {
            e
        })
    }

    fn deviation(&self) -> Option<f64> {
        match (self.value, self.error()) {
            (Some(v), Some(e)) if e > 0.0 && e.is_finite() => Some((v - self.study) / e),
            _ => None,
        }
    }

    fn verdict(&self) -> &'static str {
        match (self.value, self.deviation()) {
            (None, _) => "not measured",
            (Some(_), None) => "no error",
            (Some(_), Some(d)) if d.abs() <= 2.0 => "agrees",
            (Some(_), Some(d)) if d.abs() <= DISAGREE_SIGMAS => "marginal",
            _ => "disagrees",
        }
    }
}

fn num(v: Option<f64>) -> String {
    v.map_or("—".into(), |x| {
        if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e4) {
            format!("{x:.3e}")
        } else {
            format!("{x:.4}")
        }
    })
}

fn skipped(v: &Value) -> Option<String> {
    v.get("skipped").and_then(Value::as_str).map(str::to_owned)
}

/// A law's parameter from a fit summary's JSON (`params`, `errors`,
/// `reduced_chi2`), with the source description.
fn law_param(fit: &Value, name: &str) -> (Option<f64>, Option<f64>, Option<f64>) {
    (
        fit["params"][name].as_f64(),
        fit["errors"][name].as_f64(),
        fit["reduced_chi2"].as_f64(),
    )
}

fn rows(fits: &Value, lows: &[LowRate]) -> Vec<Row> {
    let mut out = Vec::new();
    let row = |key: &'static str| {
        let (_, name, study, _) = *STUDY.iter().find(|s| s.0 == key).expect("a study number");
        Row {
            key,
            name,
            study,
            value: None,
            err: None,
            chi2_r: None,
            how: String::new(),
        }
    };
    // Figure 2: the repulsive yield-stress law.
    let law = &fits["fig2_yield_stress"]["repulsive_law"];
    for (key, param) in [("phi_J", "phi_J"), ("alpha", "alpha")] {
        let mut r = row(key);
        match skipped(law).or_else(|| skipped(&fits["fig2_yield_stress"])) {
            Some(why) => r.how = format!("not fitted: {why}"),
            None => {
                (r.value, r.err, r.chi2_r) = law_param(law, param);
                r.how = format!(
                    "{} fitted to sigma_y of the {} packing fractions of u = {} with a plateau at the lowest rate (slope below {}), weights 1/err^2{}",
                    law["law"].as_str().unwrap_or("the law"),
                    law["n_points"].as_u64().unwrap_or(0),
                    law["fitted_on_u"].as_f64().unwrap_or(f64::NAN),
                    fits["fig2_yield_stress"]["yield_slope_threshold"]
                        .as_f64()
                        .unwrap_or(f64::NAN),
                    law["note"]
                        .as_str()
                        .map_or(String::new(), |n| format!("; {n}"))
                );
                if param == "alpha" && r.err == Some(0.0) {
                    r.err = None;
                }
            }
        }
        out.push(r);
    }
    // The same law close to jamming.
    let mut r = row("alpha_near_jamming");
    let near = &law["near_jamming"];
    match skipped(near).or_else(|| skipped(law)) {
        Some(why) => r.how = format!("not fitted: {why}"),
        None if near.is_null() => {
            r.how = "not fitted: fewer jammed packing fractions than the window needs".into();
        }
        None => {
            (r.value, r.err, r.chi2_r) = law_param(near, "alpha");
            r.how = format!(
                "the same law fitted to the {} packing fractions up to phi_J + {} = {} (phi_J from the fit to all), weights 1/err^2",
                near["n_points"].as_u64().unwrap_or(0),
                near["window"].as_f64().unwrap_or(f64::NAN),
                num(near["phi_max"].as_f64()),
            );
        }
    }
    out.push(r);
    // Figure 3c: the contact law.
    let contact = &fits["fig3c_z0_vs_phi"]["contact_law"];
    for (key, param) in [("zeta_0", "zeta_0"), ("phi_J_contacts", "phi_J")] {
        let mut r = row(key);
        match skipped(contact).or_else(|| skipped(&fits["fig3c_z0_vs_phi"])) {
            Some(why) => r.how = format!("not fitted: {why}"),
            None => {
                let fit = &contact["fit"];
                (r.value, r.err, r.chi2_r) = law_param(fit, param);
                r.how = format!(
                    "z_0 - 4 = zeta_0 (phi - phi_J)^(1/2) fitted to z at the lowest rate of the {} packing fractions of u = {} with z_0 > 4, weights 1/err^2",
                    fit["n_points"].as_u64().unwrap_or(0),
                    contact["fitted_on_u"].as_f64().unwrap_or(f64::NAN)
                );
            }
        }
        out.push(r);
    }
    // z_0 of attractive packings below jamming.
    let mut r = row("z0_attractive");
    let phi_j = out[0].value.unwrap_or(0.843);
    let below: Vec<&LowRate> = lows
        .iter()
        .filter(|l| l.u > 0.0 && l.phi < phi_j && l.z0.is_finite())
        .collect();
    if below.len() >= 2 {
        let k = below.len() as f64;
        let mean = below.iter().map(|l| l.z0).sum::<f64>() / k;
        let var = below.iter().map(|l| (l.z0 - mean).powi(2)).sum::<f64>() / (k - 1.0);
        r.value = Some(mean);
        r.err = Some((var / k).sqrt());
        let (lo, hi) = below
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, l| {
                (a.0.min(l.z0), a.1.max(l.z0))
            });
        let rates = below.iter().map(|l| l.rate).fold(f64::INFINITY, f64::min);
        r.how = format!(
            "mean of z at the lowest rate over the {} curves with u > 0 and phi < phi_J = {:.4} (range {lo:.3} ... {hi:.3}; lowest rate {rates:e}); error: standard error of that mean",
            below.len(),
            phi_j
        );
    } else {
        r.how = "not measured: fewer than 2 curves with u > 0 below phi_J".into();
    }
    out.push(r);
    // Figure 4b: the connectivity collapse.
    let fig4b = &fits["fig4b_connectivity_collapse"];
    let range = |k: &str| {
        fig4b[k].as_array().map_or("?".into(), |v| {
            format!(
                "{:.2e} ... {:.2e}",
                v[0].as_f64().unwrap_or(f64::NAN),
                v[1].as_f64().unwrap_or(f64::NAN)
            )
        })
    };
    let mut r = row("c_a");
    let mut b = row("b_tau_a");
    match skipped(fig4b) {
        Some(why) => {
            r.how = format!("not fitted: {why}");
            b.how = r.how.clone();
        }
        None => {
            r.value = fig4b["c_a"].as_f64();
            r.err = fig4b["c_a_err"].as_f64();
            r.chi2_r = fig4b["reduced_chi2"].as_f64();
            let curves = fig4b["crossings"].as_array().map_or(0, Vec::len);
            r.how = format!(
                "{}; {curves} curves, u = {}, drawn over gammadot tau_a = {}",
                fig4b["law"].as_str().unwrap_or("crossing rates"),
                range("u_range"),
                range("gammadot_tau_a_range")
            );
            let linear = &fig4b["linear_law"];
            if let Some(c) = linear["c_a"].as_f64() {
                r.how.push_str(&format!(
                    "; the straight line through the linear part gives c_a = {} with chi2_r = {}",
                    num(Some(c)),
                    num(linear["fit"]["reduced_chi2"].as_f64())
                ));
            }
            let e = &fig4b["exponent"];
            if e.is_null() {
                b.how = format!("not fitted: {curves} crossing curves, at least 3 needed");
            } else {
                b.value = e["b"].as_f64();
                b.err = e["b_err"].as_f64();
                b.chi2_r = e["reduced_chi2"].as_f64();
                b.how = format!(
                    "ln tau_a = ln C - b ln u, weighted straight line through the {curves} crossing rates of figure 4b (u = {})",
                    range("u_range")
                );
            }
        }
    }
    out.push(r);
    out.push(b);
    out
}

/// The validation table of `fits` (the content of `fits.json`) and the
/// low-rate points, as Markdown and as JSON.
pub fn validation(fits: &Value, lows: &[LowRate]) -> (String, Value) {
    let rows = rows(fits, lows);
    let mut md = String::from(
        "# The study's numbers, measured\n\n\
         Irani, Chaudhuri & Heussinger, PRL 112, 188303 (2014), against this campaign \
         (`rheodisk figures`). Errors are standard errors of the fits (seed averages \
         carry the larger of the between-seed scatter and the propagated errors); \
         a fit whose reduced chi-square is above {flag} has its error scaled by \
         sqrt(chi2_r) (marked *). `dev` is (rheodisk - study) / error; a row agrees \
         within 2 errors, is marginal within 3, and disagrees beyond.\n\n\
         | number | study | rheodisk | error | chi2_r | dev | verdict | how |\n\
         |---|---|---|---|---|---|---|---|\n",
    )
    .replace("{flag}", &rheo_models::CHI2_R_FLAG.to_string());
    let mut json_rows = Vec::new();
    for r in &rows {
        let mark = if r.flagged() { " *" } else { "" };
        let error_text = num(r.error()) + mark;
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.name,
            r.study,
            num(r.value),
            error_text,
            r.chi2_r.map_or("—".into(), |c| format!("{c:.2}")),
            r.deviation().map_or("—".into(), |d| format!("{d:+.1}")),
            r.verdict(),
            r.how
        ));
        json_rows.push(json!({
            "key": r.key, "name": r.name, "study": r.study, "value": r.value,
            "error": r.err, "error_scaled": r.flagged().then(|| r.error()).flatten(),
            "reduced_chi2": r.chi2_r, "deviation": r.deviation(),
            "verdict": r.verdict(), "how": r.how,
        }));
    }
    let wheres: Vec<String> = STUDY
        .iter()
        .map(|(_, name, v, w)| format!("- {name} = {v}: {w}"))
        .collect();
    md.push_str(&format!(
        "\nWhere the study's numbers come from:\n\n{}\n",
        wheres.join("\n")
    ));
    let plateau = &fits["fig4a_yield_stress_collapse"];
    if skipped(plateau).is_none() && !plateau.is_null() {
        md.push_str(&format!(
            "\nEq. 2 collapse (figure 4a): repulsive plateau A = {}, attractive slope-1 prefactor {}, {} points, with phi_J and alpha from {}.\n",
            num(plateau["plateau_A"].as_f64()),
            num(plateau["slope1_prefactor"].as_f64()),
            plateau["points"].as_array().map_or(0, Vec::len),
            plateau["source"].as_str().unwrap_or("the yield-stress law")
        ));
    }
    (
        md,
        json!({ "study": "Irani, Chaudhuri & Heussinger, PRL 112, 188303 (2014)",
                "disagree_sigmas": DISAGREE_SIGMAS, "rows": json_rows }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fits(phi_j: f64, err: f64) -> Value {
        json!({
            "fig2_yield_stress": {
                "yield_slope_threshold": 0.1,
                "repulsive_law": { "law": "A (phi - phi_J)^alpha", "fitted_on_u": 0.0,
                    "params": { "A": 0.1, "phi_J": phi_j, "alpha": 1.1 },
                    "errors": { "A": 0.01, "phi_J": err, "alpha": 0.05 },
                    "reduced_chi2": 1.2, "n_points": 7 }
            },
            "fig3c_z0_vs_phi": { "contact_law": { "skipped": "no u with 3 or more packing fractions where z_0 > 4" } },
            "fig4b_connectivity_collapse": { "skipped": "no weak attraction" },
        })
    }

    #[test]
    fn rows_say_agree_disagree_or_why_not_measured() {
        let (md, v) = validation(&fits(0.8435, 0.001), &[]);
        let rows = v["rows"].as_array().unwrap();
        assert_eq!(rows.len(), STUDY.len());
        assert_eq!(rows[0]["verdict"], "agrees");
        // alpha = 1.1 +- 0.05 against 1.04: 1.2 errors.
        assert_eq!(rows[1]["verdict"], "agrees");
        assert!((rows[1]["deviation"].as_f64().unwrap() - 1.2).abs() < 1e-9);
        assert_eq!(rows[2]["verdict"], "not measured");
        assert_eq!(rows[3]["verdict"], "not measured");
        assert!(rows[3]["how"].as_str().unwrap().contains("z_0 > 4"));
        assert!(
            rows[6]["how"]
                .as_str()
                .unwrap()
                .contains("no weak attraction")
        );
        assert!(
            md.contains("| phi_J (yield-stress law) | 0.843 | 0.8435 |"),
            "{md}"
        );
        let (_, v) = validation(&fits(0.90, 0.01), &[]);
        assert_eq!(v["rows"][0]["verdict"], "disagrees");
        // chi2_r = 40 > 10: the error of phi_J = 0.87 +- 0.01 is scaled by
        // sqrt(40) = 6.3, and 2.7 errors become 0.43.
        let mut f = fits(0.87, 0.01);
        f["fig2_yield_stress"]["repulsive_law"]["reduced_chi2"] = json!(40.0);
        let (md, v) = validation(&f, &[]);
        assert_eq!(v["rows"][0]["verdict"], "agrees");
        let scaled = v["rows"][0]["error_scaled"].as_f64().unwrap();
        assert!((scaled - 0.01 * 40f64.sqrt()).abs() < 1e-12);
        assert!(md.contains(" *"), "{md}");
    }

    #[test]
    fn the_near_jamming_alpha_and_the_crossing_rows_read_their_fits() {
        let mut f = fits(0.8435, 0.001);
        f["fig2_yield_stress"]["repulsive_law"]["near_jamming"] = json!({
            "window": 0.06, "phi_max": 0.9, "params": { "A": 0.04, "phi_J": 0.843, "alpha": 0.98 },
            "errors": { "A": 0.01, "phi_J": 0.002, "alpha": 0.08 }, "reduced_chi2": 1.0, "n_points": 5 });
        f["fig4b_connectivity_collapse"] = json!({
            "law": "tau_a = D / gammadot_D", "c_a": 0.36, "c_a_err": 0.02, "reduced_chi2": 4.0,
            "exponent": { "b": 0.8, "b_err": 0.05, "reduced_chi2": 2.0 },
            "u_range": [2e-5, 2e-4], "gammadot_tau_a_range": [1e-3, 10.0],
            "crossings": [{}, {}, {}, {}],
            "linear_law": { "c_a": 0.02, "fit": { "reduced_chi2": 12000.0 } } });
        let (md, v) = validation(&f, &[]);
        let row = |key: &str| {
            v["rows"]
                .as_array()
                .unwrap()
                .iter()
                .find(|r| r["key"] == key)
                .unwrap()
                .clone()
        };
        // (0.98 - 1.04) / 0.08 = -0.75.
        assert_eq!(row("alpha_near_jamming")["verdict"], "agrees");
        assert!((row("alpha_near_jamming")["deviation"].as_f64().unwrap() + 0.75).abs() < 1e-9);
        // (0.36 - 0.5) / 0.02 = -7: chi2_r = 4 is below the flag, unscaled.
        assert_eq!(row("c_a")["verdict"], "disagrees");
        assert!(row("c_a")["error_scaled"].is_null());
        assert!(
            row("c_a")["how"]
                .as_str()
                .unwrap()
                .contains("chi2_r = 1.200e4")
        );
        // (0.8 - 1) / 0.05 = -4.
        assert_eq!(row("b_tau_a")["verdict"], "disagrees");
        assert!(
            md.contains("| b (tau_a ~ u^-b) | 1 | 0.8000 | 0.0500 |"),
            "{md}"
        );
    }
}
