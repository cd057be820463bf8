//! Supplemental figure 1 of the study, stress-controlled flow between rough
//! walls, from run folders (`timeseries.csv` with `gammadot_w`, and
//! `summary.json` for the stages when the run has finished).
//!
//! `figS1_stress_control`: panel (a) the walls' strain rate `gammadot_w`
//! against the time since the stress was imposed, one curve per run,
//! labelled with its `sigma_0`, on a log axis where values at or below
//! [`RATE_FLOOR`] (zero and negative ones included) are drawn at the floor,
//! which the axis label states; panel (b), when a campaign table is given,
//! the flow curve `sigma(gammadot)` at the runs' `(phi, u)` with each
//! `sigma_0` as a dashed horizontal line in its run's colour.
//!
//! The time origin ([`stress_series`]) is the start of the first stage of
//! kind `stress` in `summary.json`; without stage information (no summary,
//! no stages, no stress stage) it is the first row of the time series, and
//! the whole series is drawn.

use crate::plot::{self, Line, Plot, Series, Stroke};
use crate::runs::{Run, Stage, TimeSeries};
use crate::{Drawn, FigureError, Report, num};
use rheodisk_table::TableRow;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// Stems of the stress-control figures.
pub const FIGURES: [&str; 1] = ["figS1_stress_control"];

/// File with the numbers behind the figure, beside it.
pub const STRESS_FILE: &str = "stress_control.json";

/// Wall strain rates at or below this are drawn at it on the log axis.
pub const RATE_FLOOR: f64 = 1e-8;

/// `(t - t_0, gammadot_w)` for the rows of the stress stage: with `stage`
/// given, the rows from its start (by the `stage` column when the series has
/// one, else by time), `t_0` its `start_time`; without, every row, `t_0` the
/// first time. Rows with a non-finite rate are left out. An error if the
/// series has no `gammadot_w`.
pub fn stress_series(
    ts: &TimeSeries,
    stage: Option<&Stage>,
) -> Result<Vec<(f64, f64)>, FigureError> {
    let g = ts
        .gammadot_w
        .as_ref()
        .ok_or_else(|| FigureError::MissingColumn {
            path: ts.path.clone(),
            column: "gammadot_w".into(),
        })?;
    let t0 = match stage {
        Some(s) => s.start_time,
        None => ts.time.first().copied().unwrap_or(0.0),
    };
    let keep = |k: usize| match (stage, &ts.stage) {
        (None, _) => true,
        (Some(s), Some(col)) => col[k] >= s.index as f64,
        (Some(s), None) => ts.time[k] >= s.start_time,
    };
    Ok((0..ts.time.len())
        .filter(|&k| keep(k) && g[k].is_finite() && ts.time[k].is_finite())
        .map(|k| (ts.time[k] - t0, g[k]))
        .collect())
}

/// `gammadot` raised to [`RATE_FLOOR`] if at or below it.
pub fn floored(gammadot: f64) -> f64 {
    gammadot.max(RATE_FLOOR)
}

/// One run of the figure.
struct StressRun {
    run: Run,
    stage: Option<Stage>,
    points: Vec<(f64, f64)>,
}

impl StressRun {
    fn sigma0(&self) -> Option<f64> {
        self.stage.and_then(|s| s.sigma0)
    }

    fn label(&self) -> String {
        match self.sigma0() {
            Some(s) => format!("σ_0 = {}", num(s)),
            None => format!("run {}", self.run.name()),
        }
    }

    /// Mean `gammadot_w` over the last tenth of the rows.
    fn final_rate(&self) -> Option<f64> {
        let n = self.points.len();
        let tail = &self.points[n - n.div_ceil(10).min(n)..];
        (!tail.is_empty()).then(|| tail.iter().map(|p| p.1).sum::<f64>() / tail.len() as f64)
    }
}

/// Two values agree to a relative `1e-9` (state points read back from files).
fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// Draws `figS1_stress_control` from the run folders `runs` (each needs a
/// `timeseries.csv` with `gammadot_w`), with the flow curve from
/// `flow_curve` rows at the runs' `(phi, u)` if given, into `out` (created
/// if needed); writes [`STRESS_FILE`] there.
pub fn draw_stress_control(
    runs: &[PathBuf],
    flow_curve: Option<&[TableRow]>,
    out: &Path,
) -> Result<Report, FigureError> {
    let mut set = Vec::new();
    for dir in runs {
        let run = Run::read(dir)?;
        let ts = run
            .timeseries
            .as_ref()
            .ok_or_else(|| FigureError::Missing {
                path: dir.clone(),
                needed: crate::runs::TIMESERIES_FILE.into(),
            })?;
        let stage = run.summary.as_ref().and_then(|s| s.stress_stage()).copied();
        let points = stress_series(ts, stage.as_ref())?;
        if points.is_empty() {
            return Err(FigureError::Missing {
                path: ts.path.clone(),
                needed: "rows with a finite gammadot_w in the stress stage".into(),
            });
        }
        set.push(StressRun { run, stage, points });
    }
    if set.is_empty() {
        return Err(FigureError::Missing {
            path: out.to_owned(),
            needed: "one or more run folders".into(),
        });
    }
    std::fs::create_dir_all(out).map_err(|source| FigureError::Io {
        path: out.to_owned(),
        source,
    })?;
    set.sort_by(|a, b| match (a.sigma0(), b.sigma0()) {
        (Some(x), Some(y)) => x.total_cmp(&y),
        (Some(_), None) => std::cmp::Ordering::Less,
        (None, Some(_)) => std::cmp::Ordering::Greater,
        (None, None) => a.run.dir.cmp(&b.run.dir),
    });
    let mut notes = Vec::new();
    for r in &set {
        if r.stage.is_none() {
            notes.push(format!(
                "{}: no stress stage in summary.json, whole series from its first row",
                r.run.dir.display()
            ));
        }
    }
    let rates = Plot {
        title: "(a) wall strain rate under imposed stress".into(),
        x_label: "time since σ_0 was imposed, t (t_0)".into(),
        y_label: format!(
            "wall strain rate γ̇_w (1/t_0), ≤ {} drawn at {}",
            num(RATE_FLOOR),
            num(RATE_FLOOR)
        ),
        x_log: false,
        y_log: true,
        series: Vec::new(),
        lines: set
            .iter()
            .enumerate()
            .map(|(i, r)| Line {
                label: Some(r.label()),
                color: Some(i),
                stroke: Stroke::Solid,
                points: r.points.iter().map(|&(t, g)| (t, floored(g))).collect(),
                ..Line::default()
            })
            .collect(),
        ..Plot::default()
    };
    let mut panels = vec![rates];
    let mut used_rows = 0;
    match flow_curve {
        None => notes.push("no campaign table: panel (b) not drawn".into()),
        Some(rows) => match flow_panel(&set, rows) {
            Ok((p, n)) => {
                used_rows = n;
                panels.push(p);
            }
            Err(reason) => notes.push(format!("panel (b) not drawn: {reason}")),
        },
    }
    let points: Vec<(f64, f64, usize)> = set
        .iter()
        .filter_map(|r| r.run.summary.as_ref().map(|s| (s.phi, s.u, s.n)))
        .collect();
    let title = match points.first() {
        Some(&(phi, u, n))
            if points
                .iter()
                .all(|p| same(p.0, phi) && same(p.1, u) && p.2 == n) =>
        {
            format!(
                "Stress control between rough walls: φ = {}, u = {}, N = {n}",
                num(phi),
                num(u)
            )
        }
        _ => "Stress control between rough walls".into(),
    };
    let stem = out.join(FIGURES[0]);
    let mut files = plot::render_panels(&title, &panels, (760, 600), &stem)?;
    files.extend(crate::export::write_panels(&title, &panels, &stem)?);
    let per_run: Vec<Value> = set
        .iter()
        .map(|r| {
            json!({
                "run": r.run.dir, "sigma0": r.sigma0(),
                "stage": r.stage.map(|s| s.index), "t0": r.stage.map(|s| s.start_time),
                "samples": r.points.len(), "final_gammadot_w": r.final_rate(),
            })
        })
        .collect();
    let value = json!({
        "rate_floor": RATE_FLOOR, "runs": per_run, "flow_curve_rows": used_rows,
    });
    let path = crate::write_json(&out.join(STRESS_FILE), &value)?;
    Ok(Report {
        drawn: vec![Drawn {
            name: FIGURES[0],
            title,
            files,
        }],
        skipped: Vec::new(),
        fits: path,
        notes,
    })
}

/// Panel (b): the table rows at each distinct `(phi, u)` of the runs (at
/// the runs' `N` when the table has it, else every `N`), and the `sigma_0`
/// lines; with the number of rows drawn.
fn flow_panel(set: &[StressRun], rows: &[TableRow]) -> Result<(Plot, usize), String> {
    let mut states: Vec<(f64, f64, usize)> = Vec::new();
    for r in set {
        if let Some(s) = &r.run.summary
            && !states
                .iter()
                .any(|t| same(t.0, s.phi) && same(t.1, s.u) && t.2 == s.n)
        {
            states.push((s.phi, s.u, s.n));
        }
    }
    if states.is_empty() {
        return Err("no run has a summary.json with its phi and u".into());
    }
    let mut series = Vec::new();
    let mut used = 0;
    for (j, &(phi, u, n)) in states.iter().enumerate() {
        let at: Vec<&TableRow> = rows
            .iter()
            .filter(|r| same(r.phi, phi) && same(r.u, u) && r.gammadot > 0.0)
            .collect();
        let same_n: Vec<&TableRow> = at.iter().copied().filter(|r| r.n == n).collect();
        let mut chosen = if same_n.is_empty() { at } else { same_n };
        chosen.sort_by(|a, b| a.gammadot.total_cmp(&b.gammadot));
        if chosen.is_empty() {
            continue;
        }
        used += chosen.len();
        let sizes: Vec<usize> = {
            let mut v: Vec<usize> = chosen.iter().map(|r| r.n).collect();
            v.dedup();
            v
        };
        let size = match sizes.as_slice() {
            [one] => format!(", N = {one}"),
            _ => String::new(),
        };
        series.push(Series {
            label: format!("flow curve φ = {}, u = {}{size}", num(phi), num(u)),
            color: set.len() + j,
            points: chosen
                .iter()
                .map(|r| (r.gammadot, r.sigma, r.sigma_err))
                .collect(),
        });
    }
    if series.is_empty() {
        return Err("the table has no rows at the runs' (phi, u)".into());
    }
    let xs: Vec<f64> = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .collect();
    let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = xs.iter().copied().fold(0.0, f64::max);
    let lines = set
        .iter()
        .enumerate()
        .filter_map(|(i, r)| {
            let s0 = r.sigma0()?;
            Some(Line {
                label: None,
                color: Some(i),
                stroke: Stroke::Dashed,
                points: vec![(lo / 1.5, s0), (lo, s0), (hi, s0), (hi * 1.5, s0)],
                ..Line::default()
            })
        })
        .collect();
    Ok((
        Plot {
            title: "(b) flow curve, dashed: each σ_0".into(),
            x_label: "shear rate γ̇ (1/t_0)".into(),
            y_label: "shear stress σ (ε / d_s²)".into(),
            x_log: true,
            y_log: true,
            series,
            lines,
            ..Plot::default()
        },
        used,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runs::StageKind;

    fn series(stage: Option<Vec<f64>>) -> TimeSeries {
        TimeSeries {
            path: "timeseries.csv".into(),
            strain: vec![0.0, 0.1, 0.2, 0.3, 0.4],
            time: vec![0.0, 10.0, 20.0, 30.0, 40.0],
            z: None,
            gammadot_w: Some(vec![1e-3, 1e-3, 2e-3, -1e-9, 4e-3]),
            stage,
        }
    }

    fn stress(index: usize, start_time: f64) -> Stage {
        Stage {
            index,
            kind: StageKind::Stress,
            gammadot: None,
            sigma0: Some(1.5e-6),
            start_time,
            end_time: None,
            start_strain: None,
            end_strain: None,
        }
    }

    #[test]
    fn time_starts_at_the_stress_stage() {
        // By the stage column: rows 2.. belong to stage 1, which starts at t = 15.
        let ts = series(Some(vec![0.0, 0.0, 1.0, 1.0, 1.0]));
        let p = stress_series(&ts, Some(&stress(1, 15.0))).unwrap();
        assert_eq!(p, vec![(5.0, 2e-3), (15.0, -1e-9), (25.0, 4e-3)]);
        // By time when there is no stage column.
        let p = stress_series(&series(None), Some(&stress(1, 20.0))).unwrap();
        assert_eq!(p, vec![(0.0, 2e-3), (10.0, -1e-9), (20.0, 4e-3)]);
        // No stage: the whole series from its first time.
        let mut ts = series(None);
        ts.time.iter_mut().for_each(|t| *t += 100.0);
        let p = stress_series(&ts, None).unwrap();
        assert_eq!(p.len(), 5);
        assert_eq!(p[0], (0.0, 1e-3));
        assert_eq!(p[4].0, 40.0);
    }

    #[test]
    fn a_series_without_wall_rate_is_an_error_naming_it() {
        let mut ts = series(None);
        ts.gammadot_w = None;
        let e = stress_series(&ts, None).unwrap_err().to_string();
        assert!(
            e.contains("gammadot_w") && e.contains("timeseries.csv"),
            "{e}"
        );
    }

    #[test]
    fn rates_are_floored() {
        assert_eq!(floored(-1e-3), RATE_FLOOR);
        assert_eq!(floored(0.0), RATE_FLOOR);
        assert_eq!(floored(1e-4), 1e-4);
    }
}
