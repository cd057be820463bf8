//! Figure R6, the stress sweeps: the mean rate over each stage's second
//! half against its stress, up and down (log-log), arrested stages at a
//! floor, the static and dynamic yield stresses marked, and the campaign's
//! rate-controlled flow curve at the same `(phi, u)` in the same axes.

use crate::figures::label_num;
use crate::plot::{Line, LineKind, Plot, Series, Stroke};
use crate::rheometer::{PanelFigure, same};
use rheodisk_table::{ProtocolRow, TableRow};
use serde_json::json;

/// Stem of the stress-sweep figure (drawn only when the table has stress
/// sweeps).
pub const SWEEP_FIGURE: &str = "figR6_stress_sweeps";

/// Where arrested stages are drawn: this fraction of the smallest flowing
/// rate (or of the flow threshold when none flows).
pub const FLOOR_FRACTION: f64 = 0.1;

/// Figure R6 for the sweep rows of the `(phi, u, N, seed)` of the first
/// stress-sweep row; `flow_curve` the campaign's steady-shear rows (the
/// ones at the same `(phi, u)` are drawn as `sigma` against `gammadot`).
pub(crate) fn stress_sweeps(rows: &[ProtocolRow], flow_curve: &[TableRow]) -> PanelFigure {
    let first = rows
        .iter()
        .find(|r| r.protocol == "stress_sweep")
        .ok_or("needs stress sweeps (a protocol grid StressSweep(..))")?;
    let set: Vec<&ProtocolRow> = rows
        .iter()
        .filter(|q| q.protocol == "stress_sweep" && q.same_state(first))
        .collect();
    let flowing_min = set
        .iter()
        .filter(|r| r.flows == Some(true))
        .filter_map(|r| r.creep_rate)
        .fold(f64::INFINITY, f64::min);
    let floor = if flowing_min.is_finite() {
        FLOOR_FRACTION * flowing_min
    } else {
        FLOOR_FRACTION * crate::rheometer::FLOW_RATE
    };
    let mut series = Vec::new();
    let mut lines = Vec::new();
    let mut numbers = Vec::new();
    let mut top = floor;
    for (k, direction) in ["up", "down"].into_iter().enumerate() {
        let of: Vec<&&ProtocolRow> = set
            .iter()
            .filter(|r| r.direction.as_deref() == Some(direction))
            .collect();
        if of.is_empty() {
            continue;
        }
        let point = |r: &&&ProtocolRow| (r.sigma0.unwrap_or(f64::NAN), r.creep_rate.unwrap_or(0.0));
        let flowing: Vec<(f64, f64, f64)> = of
            .iter()
            .filter(|r| r.flows == Some(true))
            .map(|r| {
                let (s, g) = point(r);
                (s, g, 0.0)
            })
            .collect();
        let arrested: Vec<(f64, f64, f64)> = of
            .iter()
            .filter(|r| r.flows != Some(true))
            .map(|r| (point(r).0, floor, 0.0))
            .collect();
        top = flowing.iter().map(|p| p.1).fold(top, f64::max);
        series.push(Series {
            label: format!("{direction}: flows"),
            color: 2 * k,
            points: flowing,
        });
        series.push(Series {
            label: format!("{direction}: arrests (drawn at the floor)"),
            color: 2 * k + 1,
            points: arrested,
        });
        let (y, a) = (of[0].yield_stress, of[0].arrest_stress);
        numbers.push(json!({
            "direction": direction, "id": of[0].id, "yield_stress": y, "arrest_stress": a,
            "stages": of.iter().map(|r| json!({ "sigma0": r.sigma0, "rate": r.creep_rate,
                                              "flows": r.flows })).collect::<Vec<_>>(),
        }));
    }
    let curve: Vec<(f64, f64, f64)> = flow_curve
        .iter()
        .filter(|r| same(r.phi, first.phi) && same(r.u, first.u) && r.sigma > 0.0)
        .map(|r| (r.sigma, r.gammadot, 0.0))
        .collect();
    if !curve.is_empty() {
        top = curve.iter().map(|p| p.1).fold(top, f64::max);
        series.push(Series {
            label: "flow curve σ(γ̇) (rate-controlled)".into(),
            color: 4,
            points: curve,
        });
    }
    for (k, (name, value)) in numbers
        .iter()
        .map(|v| {
            let name = if v["direction"] == "up" {
                "static"
            } else {
                "dynamic"
            };
            (name, v["yield_stress"].as_f64())
        })
        .enumerate()
    {
        if let Some(y) = value {
            lines.push(Line {
                label: Some(format!("{name} yield stress {}", label_num(y))),
                color: Some(2 * k),
                stroke: if k == 0 {
                    Stroke::Dashed
                } else {
                    Stroke::Dotted
                },
                points: vec![(y, floor), (y, top)],
                name: format!("{name} yield stress"),
                kind: LineKind::Guide,
                flag: None,
            });
        }
    }
    let plot = Plot {
        title: format!(
            "flows: mean rate over a stage's second half above the threshold; floor {}",
            label_num(floor)
        ),
        x_label: "shear stress σ_0 / (ε / d_s^2)".into(),
        y_label: "shear rate γ̇ / (ε / m d_s^2)^{1/2}".into(),
        x_log: true,
        y_log: true,
        series,
        lines,
        ..Plot::default()
    };
    Ok((
        format!(
            "Stress sweeps: φ = {}, u = {}, N = {}",
            label_num(first.phi),
            label_num(first.u),
            first.n
        ),
        vec![plot],
        json!({ "floor": floor, "sweeps": numbers }),
    ))
}
