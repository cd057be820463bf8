//! The rheometer figures drawn from the points' time series
//! (`workspace/<id>/timeseries.csv`): Lissajous curves, creep compliance
//! and the seed-averaged start-up ([`crate::rheometer`] lists them).

use crate::figures::label_num;
use crate::num;
use crate::plot::{Line, LineKind, Plot, Series, Stroke};
use crate::rheometer::{PanelFigure, same, sig, sweeps, timeseries};
use rheodisk_table::ProtocolRow;
use serde_json::json;
use std::f64::consts::TAU;
use std::path::Path;

/// A creep whose mean rate over its last tenth exceeds this flows; at or
/// below it, it arrests (the flow threshold of the stress sweeps'
/// yield-stress rule, `rheo_models::oscillatory::yield_stresses`).
pub const FLOW_RATE: f64 = 1e-6;

/// Amplitudes of one sweep drawn in the Lissajous figure (at most).
pub const LISSAJOUS_CURVES: usize = 4;

/// Up to `k` indices of `0..n` spread evenly, the first and last included.
pub(crate) fn spread(n: usize, k: usize) -> Vec<usize> {
    if n <= k {
        return (0..n).collect();
    }
    let mut v: Vec<usize> = (0..k)
        .map(|j| ((j * (n - 1)) as f64 / (k - 1) as f64).round() as usize)
        .collect();
    v.dedup();
    v
}

/// A cycle's `(gamma / gamma_0, gammadot / (gamma_0 omega), stress)` per sample.
pub type CyclePoints = Vec<(f64, f64, f64)>;

/// The last whole cycle of an oscillation point's time series:
/// `(gamma / gamma_0, gammadot / (gamma_0 omega), (sigma - <sigma>) /
/// max|sigma - <sigma>|)` per sample, with `<sigma>` the cycle's mean stress
/// (a residual stress of the packing, not part of the loop), time from the
/// point's start (a fresh run: the stage starts at 0); and `max|sigma -
/// <sigma>|`.
pub fn last_cycle(
    time: &[f64],
    strain: &[f64],
    sigma: &[f64],
    amplitude: f64,
    omega: f64,
    cycles: u32,
) -> Option<(CyclePoints, f64)> {
    let period = TAU / omega;
    let start = period * f64::from(cycles.max(1) - 1);
    let end = period * f64::from(cycles.max(1));
    let keep: Vec<usize> = (0..time.len())
        .filter(|&k| time[k] > start + 1e-9 * period && time[k] <= end + 1e-9 * period)
        .filter(|&k| strain[k].is_finite() && sigma[k].is_finite())
        .collect();
    if keep.len() < 8 {
        return None;
    }
    let mean = keep.iter().map(|&k| sigma[k]).sum::<f64>() / keep.len() as f64;
    let scale = keep
        .iter()
        .map(|&k| (sigma[k] - mean).abs())
        .fold(0.0, f64::max);
    if !(scale > 0.0) {
        return None;
    }
    let points = keep
        .iter()
        .map(|&k| {
            (
                strain[k] / amplitude,
                (omega * time[k]).cos(),
                (sigma[k] - mean) / scale,
            )
        })
        .collect();
    Some((points, scale))
}

/// Figure R3: the amplitude sweep with the most amplitudes, up to
/// [`LISSAJOUS_CURVES`] of them spread over the sweep.
pub(crate) fn lissajous(rows: &[ProtocolRow], workspace: &Path) -> PanelFigure {
    let all = sweeps(rows, true);
    let sweep = all
        .iter()
        .max_by_key(|s| s.rows.len())
        .ok_or("needs an amplitude sweep (2 or more amplitudes at one omega)")?;
    let omega = sweep.fixed;
    let mut elastic = Vec::new();
    let mut viscous = Vec::new();
    let mut used = Vec::new();
    for (i, &k) in spread(sweep.rows.len(), LISSAJOUS_CURVES)
        .iter()
        .enumerate()
    {
        let (amplitude, row) = sweep.rows[k];
        let ts = timeseries(workspace, &row.id)?;
        let col = |name: &str| ts.column(name).map_err(|e| e.to_string());
        let (t, g, s) = (col("time")?, col("strain")?, col("sigma")?);
        let cycles = row.cycles.unwrap_or(1);
        let Some((points, scale)) = last_cycle(&t, &g, &s, amplitude, omega, cycles) else {
            return Err(format!(
                "{}: fewer than 8 samples in its last cycle",
                row.id
            ));
        };
        let label = format!(
            "γ_0 = {} (max|σ - <σ>| = {})",
            label_num(amplitude),
            sig(scale)
        );
        let closed = |f: fn(&(f64, f64, f64)) -> (f64, f64)| -> Vec<(f64, f64)> {
            points.iter().chain(points.first()).map(f).collect()
        };
        elastic.push((
            Series {
                label: label.clone(),
                color: i,
                points: points.iter().map(|p| (p.0, p.2, f64::NAN)).collect(),
            },
            closed(|p| (p.0, p.2)),
        ));
        viscous.push((
            Series {
                label,
                color: i,
                points: points.iter().map(|p| (p.1, p.2, f64::NAN)).collect(),
            },
            closed(|p| (p.1, p.2)),
        ));
        used.push(
            json!({ "id": row.id, "amplitude": amplitude, "max_abs_sigma": scale,
                          "samples": points.len() }),
        );
    }
    let y_label = "shear stress (σ - <σ>) / max|σ - <σ>|";
    let panel = |title: &str, x_label: &str, curves: Vec<(Series, Vec<(f64, f64)>)>| {
        let lines = curves
            .iter()
            .map(|(s, loop_points)| Line {
                label: None,
                color: Some(s.color),
                stroke: Stroke::Solid,
                points: loop_points.clone(),
                name: format!("{} loop", crate::text::plain(&s.label)),
                kind: LineKind::Trace,
                flag: None,
            })
            .collect();
        Plot {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: curves.into_iter().map(|c| c.0).collect(),
            lines,
            ..Plot::default()
        }
    };
    let panels = vec![
        panel(
            "(a) elastic: stress against strain",
            "strain γ / γ_0",
            elastic,
        ),
        panel(
            "(b) viscous: stress against rate",
            "strain rate γ̇ / (γ_0 ω)",
            viscous,
        ),
    ];
    Ok((
        format!(
            "Lissajous curves, last cycle: {}, ω = {}",
            sweep.label(),
            label_num(omega)
        ),
        panels,
        json!({ "omega": omega, "state": sweep.state, "curves": used }),
    ))
}

/// Figure R4: the creep rows of the `(phi, u, N, seed)` with the most
/// stresses; `J(t) = gamma(t) / sigma_0`; with recoveries a second panel,
/// the strain of each creep-and-recovery point over its strain at the end
/// of the creep against time (1 at the end of the creep, `1 -
/// recoverable_fraction` at the end of the recovery).
pub(crate) fn creep(rows: &[ProtocolRow], workspace: &Path) -> PanelFigure {
    let creeps: Vec<&ProtocolRow> = rows
        .iter()
        .filter(|r| r.protocol == "creep" && r.sigma0.is_some_and(|s| s > 0.0))
        .collect();
    let first = creeps
        .iter()
        .max_by_key(|r| {
            creeps
                .iter()
                .filter(|q| same(q.phi, r.phi) && same(q.u, r.u) && q.n == r.n && q.seed == r.seed)
                .count()
        })
        .ok_or("needs creep points (a protocol grid Creep(..))")?;
    let mut set: Vec<&ProtocolRow> = creeps
        .iter()
        .copied()
        .filter(|q| {
            same(q.phi, first.phi) && same(q.u, first.u) && q.n == first.n && q.seed == first.seed
        })
        .collect();
    set.sort_by(|a, b| a.sigma0.unwrap_or(0.0).total_cmp(&b.sigma0.unwrap_or(0.0)));
    let mut lines = Vec::new();
    let mut numbers = Vec::new();
    for (i, r) in set.iter().enumerate() {
        let sigma0 = r.sigma0.unwrap_or(f64::NAN);
        let ts = timeseries(workspace, &r.id)?;
        let col = |name: &str| ts.column(name).map_err(|e| e.to_string());
        let (t, g) = (col("time")?, col("strain")?);
        let g0 = g.first().copied().unwrap_or(0.0);
        let flows = r.final_rate.is_some_and(|f| f > FLOW_RATE);
        let fate = if flows { "flows" } else { "arrests" };
        lines.push(Line {
            label: Some(format!("σ_0 = {}: {fate}", label_num(sigma0))),
            color: Some(i),
            stroke: Stroke::Solid,
            points: t
                .iter()
                .zip(&g)
                .map(|(&t, &g)| (t, (g - g0) / sigma0))
                .collect(),
            name: format!("sigma0 = {}", num(sigma0)),
            kind: LineKind::Trace,
            flag: None,
        });
        numbers.push(
            json!({ "id": r.id, "sigma0": sigma0, "compliance": r.compliance,
                             "final_rate": r.final_rate, "flows": flows }),
        );
    }
    let arrest = set
        .iter()
        .filter(|r| !r.final_rate.is_some_and(|f| f > FLOW_RATE))
        .filter_map(|r| r.sigma0)
        .fold(None, |m: Option<f64>, s| Some(m.map_or(s, |m| m.max(s))));
    let flow = set
        .iter()
        .filter(|r| r.final_rate.is_some_and(|f| f > FLOW_RATE))
        .filter_map(|r| r.sigma0)
        .fold(None, |m: Option<f64>, s| Some(m.map_or(s, |m| m.min(s))));
    let mut recovery_lines = Vec::new();
    for (i, r) in set.iter().enumerate() {
        if r.recovery.is_none() {
            continue;
        }
        let ts = timeseries(workspace, &r.id)?;
        let col = |name: &str| ts.column(name).map_err(|e| e.to_string());
        let (t, g, stage) = (col("time")?, col("strain")?, col("stage")?);
        let g0 = g.first().copied().unwrap_or(0.0);
        // Strain at the creep's (stage 0's) last sample.
        let end = g
            .iter()
            .zip(&stage)
            .filter(|&(_, &st)| st == 0.0)
            .map(|(&g, _)| g)
            .next_back()
            .unwrap_or(g0);
        if end == g0 {
            continue;
        }
        recovery_lines.push(Line {
            label: Some(format!(
                "σ_0 = {}: recovers {}",
                label_num(r.sigma0.unwrap_or(f64::NAN)),
                r.recoverable_fraction.map_or("?".into(), sig)
            )),
            color: Some(i),
            stroke: Stroke::Solid,
            points: t
                .iter()
                .zip(&g)
                .map(|(&t, &g)| (t, (g - g0) / (end - g0)))
                .collect(),
            name: format!("recovery sigma0 = {}", num(r.sigma0.unwrap_or(f64::NAN))),
            kind: LineKind::Trace,
            flag: None,
        });
    }
    let plot = Plot {
        title: format!("flow: final rate > {}", label_num(FLOW_RATE)),
        x_label: "time t / (m d_s^2 / ε)^{1/2}".into(),
        y_label: "creep compliance J = γ(t) / σ_0 / (d_s^2 / ε)".into(),
        x_log: true,
        y_log: true,
        lines,
        ..Plot::default()
    };
    Ok((
        format!(
            "Creep: φ = {}, u = {}, N = {}",
            label_num(first.phi),
            label_num(first.u),
            first.n
        ),
        if recovery_lines.is_empty() {
            vec![plot]
        } else {
            let recovery = Plot {
                title: "creep then recovery at σ_0 = 0".into(),
                x_label: "time t / (m d_s^2 / ε)^{1/2}".into(),
                y_label: "strain over the creep's, (γ(t) − γ(0)) / (γ(t_c) − γ(0))".into(),
                lines: recovery_lines,
                ..Plot::default()
            };
            vec![plot, recovery]
        },
        json!({ "flow_rate": FLOW_RATE, "creeps": numbers,
                "largest_arresting_sigma0": arrest, "smallest_flowing_sigma0": flow }),
    ))
}

/// The mean over seeds, sample by sample, of `(strain, sigma)` series (cut
/// to the shortest).
pub fn seed_mean(series: &[(Vec<f64>, Vec<f64>)]) -> Vec<(f64, f64)> {
    let n = series
        .iter()
        .map(|s| s.0.len().min(s.1.len()))
        .min()
        .unwrap_or(0);
    let k = series.len() as f64;
    (0..n)
        .map(|i| {
            let x = series.iter().map(|s| s.0[i]).sum::<f64>() / k;
            let y = series.iter().map(|s| s.1[i]).sum::<f64>() / k;
            (x, y)
        })
        .collect()
}

/// Colour index of the start-up peaks (black).
const PEAK_COLOR: usize = 6;

/// Figure R5: each start-up `(phi, u, N, gammadot)`, the stress against
/// strain averaged over its seeds, its seed-averaged peak (error bar the
/// standard error over seeds) and its steady stress (dashed).
pub(crate) fn startup(rows: &[ProtocolRow], workspace: &Path) -> PanelFigure {
    let starts: Vec<&ProtocolRow> = rows
        .iter()
        .filter(|r| r.protocol == "startup" && r.gammadot.is_some())
        .collect();
    let mut groups: Vec<Vec<&ProtocolRow>> = Vec::new();
    for r in starts {
        match groups.iter_mut().find(|g| {
            let q = g[0];
            same(q.phi, r.phi) && same(q.u, r.u) && q.n == r.n && q.gammadot == r.gammadot
        }) {
            Some(g) => g.push(r),
            None => groups.push(vec![r]),
        }
    }
    if groups.is_empty() {
        return Err("needs start-up points (a protocol grid Startup(..))".into());
    }
    let mut plot = Plot {
        title: "black: the peak, mean ± standard error over seeds; dashed: steady stress".into(),
        x_label: "strain γ".into(),
        y_label: "shear stress σ / (ε / d_s^2)".into(),
        ..Plot::default()
    };
    let mut numbers = Vec::new();
    for (i, g) in groups.iter().enumerate() {
        let mut series = Vec::new();
        for r in g {
            let ts = timeseries(workspace, &r.id)?;
            let col = |name: &str| ts.column(name).map_err(|e| e.to_string());
            let (strain, sigma) = (col("strain")?, col("sigma")?);
            let g0 = strain.first().copied().unwrap_or(0.0);
            series.push((strain.iter().map(|s| s - g0).collect(), sigma));
        }
        let mean = seed_mean(&series);
        let q = g[0];
        let rate = q.gammadot.unwrap_or(f64::NAN);
        let name = format!(
            "φ = {}, u = {}, γ̇ = {}, {} seeds",
            label_num(q.phi),
            label_num(q.u),
            label_num(rate),
            g.len()
        );
        let (peak, peak_err, at) = (
            q.peak_stress_mean.unwrap_or(f64::NAN),
            q.peak_stress_err.unwrap_or(f64::NAN),
            q.strain_at_peak_mean.unwrap_or(f64::NAN),
        );
        let steady: Vec<f64> = g.iter().filter_map(|r| r.steady_stress).collect();
        let steady = steady.iter().sum::<f64>() / steady.len().max(1) as f64;
        let (lo, hi) = (
            mean.first().map_or(0.0, |p| p.0),
            mean.last().map_or(1.0, |p| p.0),
        );
        plot.series.push(Series {
            label: name.clone(),
            color: i,
            points: mean.iter().map(|&(x, y)| (x, y, f64::NAN)).collect(),
        });
        plot.series.push(Series {
            label: format!("{name}: peak"),
            color: PEAK_COLOR,
            points: vec![(at, peak, peak_err)],
        });
        plot.lines.push(Line {
            label: None,
            color: Some(i),
            stroke: Stroke::Dashed,
            points: vec![(lo, steady), (hi, steady)],
            name: format!("{} steady", crate::text::plain(&name)),
            kind: LineKind::Guide,
            flag: None,
        });
        numbers.push(json!({
            "phi": q.phi, "u": q.u, "N": q.n, "gammadot": rate, "seeds": g.len(),
            "peak_stress_mean": peak, "peak_stress_err": peak_err,
            "strain_at_peak_mean": at, "strain_at_peak_err": q.strain_at_peak_err,
            "steady_stress": steady,
            "ids": g.iter().map(|r| r.id.clone()).collect::<Vec<_>>(),
        }));
    }
    Ok((
        "Start-up of steady shear, averaged over seeds".into(),
        vec![plot],
        json!({ "startups": numbers }),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_keeps_the_ends() {
        assert_eq!(spread(9, 4), vec![0, 3, 5, 8]);
        assert_eq!(spread(3, 4), vec![0, 1, 2]);
    }

    #[test]
    fn the_last_cycle_of_a_pure_sine_is_an_ellipse_of_unit_size() {
        let omega = TAU / 100.0;
        let g0 = 0.01;
        let t: Vec<f64> = (1..=300).map(f64::from).collect();
        let strain: Vec<f64> = t.iter().map(|t| g0 * (omega * t).sin()).collect();
        // G' = 2, G'' = 1: sigma = g0 (2 sin + cos).
        let sigma: Vec<f64> = t
            .iter()
            .map(|t| g0 * (2.0 * (omega * t).sin() + (omega * t).cos()))
            .collect();
        let (p, scale) = last_cycle(&t, &strain, &sigma, g0, omega, 3).unwrap();
        assert_eq!(p.len(), 100);
        // The mean over a whole cycle is 0: the scale is the amplitude.
        assert!((scale - g0 * 5f64.sqrt()).abs() < 1e-3 * scale);
        for &(x, r, y) in &p {
            assert!((x * x + r * r - 1.0).abs() < 1e-12);
            assert!((y * scale - g0 * (2.0 * x + r)).abs() < 1e-12);
        }
    }

    #[test]
    fn seed_means_are_per_sample() {
        let a = (vec![0.0, 1.0, 2.0], vec![1.0, 3.0, 5.0]);
        let b = (vec![0.0, 1.0], vec![3.0, 5.0]);
        assert_eq!(seed_mean(&[a, b]), vec![(0.0, 2.0), (1.0, 4.0)]);
    }
}
