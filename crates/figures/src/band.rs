//! Figure 5 of the study, the shear-banded state, from one run folder.
//!
//! - `fig5_shear_band` (from `profile.csv`): three panels against the height
//!   `y`: (a) the local shear rate over the reference rate, with error bars
//!   and the uniform-shear value 1; (b) the local `z` with the global `z`
//!   (dashed) and `z_iso = 4`; (c) the velocity `v_x`.
//! - `fig5_space_time` (from `profiles.csv`): one cell per (frame, slab),
//!   strain across, `y` up, coloured by the local shear rate over the
//!   reference rate on a log scale from [`COLOR_RANGE`]`.0` to `.1` (values
//!   below, negative ones included, take the lowest colour, values above the
//!   highest; NaN cells are grey).
//!
//! The reference rate ([`reference_rate`]) is, in order of preference: the
//! walls' strain rate `gammadot_w` averaged over the window (wall runs), the
//! imposed `gammadot` of `summary.json`, or the mean local shear rate of the
//! profile. The axis labels say which one was used. The global `z` is the
//! summary's, else the time series' mean over the window, else the profile's
//! disk-weighted mean.

use crate::plot::{self, Formats, Line, Paint, Plot, Series, Stroke, tick};
use crate::runs::{Frame, Run, RunSummary, SlabAverage, TimeSeries, window_mean};
use crate::{Drawn, FigureError, Report, Skipped, num};
use plotters::coord::Shift;
use plotters::prelude::*;
use rheo_models::scaling::Z_ISO;
use serde_json::{Value, json};
use std::path::Path;

/// Stems of the band figures, in order.
pub const FIGURES: [&str; 2] = ["fig5_shear_band", "fig5_space_time"];

/// File with the numbers behind the band figures, beside them.
pub const BAND_FILE: &str = "band.json";

/// Above this many cells the space-time plot is written as PNG only.
pub const SVG_MAX_CELLS: usize = 40_000;

/// The colour scale of the space-time plot: local over reference rate.
pub const COLOR_RANGE: (f64, f64) = (1e-2, 1e1);

const FONT: &str = "sans-serif";
const HEIGHT: &str = "height y (d_s)";

/// The rate the local shear rates are divided by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reference {
    /// Mean of the walls' strain rate `gammadot_w` over the window.
    Wall(f64),
    /// The imposed rate of `summary.json`.
    Imposed(f64),
    /// The mean local shear rate of the profile (no other source).
    ProfileMean(f64),
}

impl Reference {
    /// The rate.
    pub fn rate(self) -> f64 {
        match self {
            Reference::Wall(g) | Reference::Imposed(g) | Reference::ProfileMean(g) => g,
        }
    }

    /// Axis label of the local rate divided by this reference.
    pub fn axis_label(self) -> String {
        let g = num(self.rate());
        match self {
            Reference::Wall(_) => format!("γ̇(y) / ⟨γ̇_w⟩ (wall rate, window mean {g})"),
            Reference::Imposed(_) => format!("γ̇(y) / γ̇ (imposed γ̇ = {g})"),
            Reference::ProfileMean(_) => format!("γ̇(y) / ⟨γ̇(y)⟩ (profile mean {g})"),
        }
    }

    /// A name for the JSON file.
    pub fn kind(self) -> &'static str {
        match self {
            Reference::Wall(_) => "wall_window_mean",
            Reference::Imposed(_) => "imposed",
            Reference::ProfileMean(_) => "profile_mean",
        }
    }
}

/// The reference rate: the window mean of `gammadot_w` when the time series
/// has that column, else the summary's imposed rate, else the mean of the
/// finite `local` rates; the first of them that is positive and finite.
pub fn reference_rate(
    summary: Option<&RunSummary>,
    timeseries: Option<&TimeSeries>,
    window: Option<(f64, f64)>,
    local: &[f64],
) -> Option<Reference> {
    let ok = |g: f64| g.is_finite() && g > 0.0;
    let wall = timeseries
        .and_then(|ts| window_mean(&ts.strain, ts.gammadot_w.as_ref()?, window?))
        .filter(|&g| ok(g));
    if let Some(g) = wall {
        return Some(Reference::Wall(g));
    }
    if let Some(g) = summary.map(|s| s.gammadot).filter(|&g| ok(g)) {
        return Some(Reference::Imposed(g));
    }
    let finite: Vec<f64> = local.iter().copied().filter(|g| g.is_finite()).collect();
    let mean = finite.iter().sum::<f64>() / finite.len() as f64;
    ok(mean).then_some(Reference::ProfileMean(mean))
}

/// The global `z` and where it came from (see the module docs).
pub fn global_z(run: &Run) -> Option<(f64, &'static str)> {
    if let Some(z) = run.summary.as_ref().and_then(|s| s.z) {
        return Some((z.mean, "summary"));
    }
    let from_series = run
        .timeseries
        .as_ref()
        .and_then(|ts| window_mean(&ts.strain, ts.z.as_ref()?, run.window()?));
    if let Some(z) = from_series {
        return Some((z, "time-series window mean"));
    }
    let (sum, w) = run
        .profile
        .as_ref()?
        .iter()
        .filter(|s| s.z.0.is_finite() && s.disks.is_finite() && s.disks > 0.0)
        .fold((0.0, 0.0), |(a, w), s| (a + s.z.0 * s.disks, w + s.disks));
    (w > 0.0).then(|| (sum / w, "profile, disk-weighted mean"))
}

/// Cell edges around sorted `centres`: midpoints between neighbours, and
/// half a spacing beyond the ends (a lone centre gets a width of 1).
pub fn cell_edges(centres: &[f64]) -> Vec<f64> {
    match centres {
        [] => Vec::new(),
        [c] => vec![c - 0.5, c + 0.5],
        _ => {
            let n = centres.len();
            let mut e = Vec::with_capacity(n + 1);
            e.push(centres[0] - 0.5 * (centres[1] - centres[0]));
            e.extend(centres.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            e.push(centres[n - 1] + 0.5 * (centres[n - 1] - centres[n - 2]));
            e
        }
    }
}

/// Position of a rate ratio on the colour scale, 0 to 1 on a log scale over
/// [`COLOR_RANGE`], clamped (ratios at or below 0 give 0); `None` for NaN.
pub fn color_fraction(ratio: f64) -> Option<f64> {
    if ratio.is_nan() {
        return None;
    }
    if ratio <= 0.0 {
        return Some(0.0);
    }
    let (lo, hi) = (COLOR_RANGE.0.log10(), COLOR_RANGE.1.log10());
    Some(((ratio.log10() - lo) / (hi - lo)).clamp(0.0, 1.0))
}

/// The viridis colour map at `t` in `[0, 1]` (linear between 9 anchors).
pub fn viridis(t: f64) -> RGBColor {
    const V: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let x = t.clamp(0.0, 1.0) * (V.len() - 1) as f64;
    let k = (x.floor() as usize).min(V.len() - 2);
    let f = x - k as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (V[k], V[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Draws `fig5_shear_band` (needs `profile.csv`) and `fig5_space_time`
/// (needs `profiles.csv`) from the run folder `run_dir` into `out` (created
/// if needed), and writes [`BAND_FILE`] there. A figure whose file is absent
/// is skipped; a folder with neither file is an error.
pub fn draw_band_figures(run_dir: &Path, out: &Path) -> Result<Report, FigureError> {
    let run = Run::read(run_dir)?;
    if run.profile.is_none() && run.frames.is_none() {
        return Err(FigureError::Missing {
            path: run_dir.to_owned(),
            needed: format!(
                "{} or {}",
                crate::runs::PROFILE_FILE,
                crate::runs::PROFILES_FILE
            ),
        });
    }
    std::fs::create_dir_all(out).map_err(|source| FigureError::Io {
        path: out.to_owned(),
        source,
    })?;
    // The window's local rates, or (a run still in its transient, whose
    // window average is empty) those of every frame so far.
    let window_rates: Vec<f64> = run
        .profile
        .iter()
        .flatten()
        .map(|s| s.shear_rate.0)
        .filter(|g| g.is_finite())
        .collect();
    let local: Vec<f64> = if window_rates.is_empty() {
        run.frames
            .iter()
            .flatten()
            .flat_map(|f| f.slabs.iter().map(|s| s.1))
            .collect()
    } else {
        window_rates
    };
    let reference = reference_rate(
        run.summary.as_ref(),
        run.timeseries.as_ref(),
        run.window(),
        &local,
    );
    let z = global_z(&run);
    let title = describe(&run);
    let mut notes = vec![match reference {
        Some(r) => format!("reference rate: {} = {}", r.kind(), num(r.rate())),
        None => "no reference rate: no positive gammadot_w, imposed or mean local rate".into(),
    }];
    let band = run
        .summary
        .as_ref()
        .map(RunSummary::band_estimates)
        .unwrap_or_default();
    if !band.is_empty() {
        let parts: Vec<String> = band
            .iter()
            .map(|(k, e)| format!("{k} = {} ± {}", num(e.mean), num(e.err)))
            .collect();
        notes.push(format!("band (summary.json): {}", parts.join(", ")));
    }
    let mut drawn = Vec::new();
    let mut skipped = Vec::new();
    let mut cells = 0;
    match (&run.profile, reference) {
        (None, _) => skipped.push(Skipped {
            name: FIGURES[0],
            reason: format!("{} absent", crate::runs::PROFILE_FILE),
        }),
        (Some(_), None) => skipped.push(Skipped {
            name: FIGURES[0],
            reason: "no reference rate".into(),
        }),
        (Some(p), Some(_)) if !p.iter().any(|s| s.shear_rate.0.is_finite()) => {
            skipped.push(Skipped {
                name: FIGURES[0],
                reason: format!(
                    "{} holds no window frame yet (a run still in its transient)",
                    crate::runs::PROFILE_FILE
                ),
            })
        }
        (Some(p), Some(r)) => {
            let panels = band_panels(p, r, z);
            let title = format!("Shear band: {title}");
            let stem = out.join(FIGURES[0]);
            let mut files = plot::render_panels(&title, &panels, (620, 560), &stem)?;
            files.extend(crate::export::write_panels(&title, &panels, &stem)?);
            drawn.push(Drawn {
                name: FIGURES[0],
                title,
                files,
            });
        }
    }
    match (&run.frames, reference) {
        (None, _) => skipped.push(Skipped {
            name: FIGURES[1],
            reason: format!("{} absent", crate::runs::PROFILES_FILE),
        }),
        (Some(_), None) => skipped.push(Skipped {
            name: FIGURES[1],
            reason: "no reference rate".into(),
        }),
        (Some(f), _) if f.iter().all(|f| f.slabs.is_empty()) || f.is_empty() => {
            skipped.push(Skipped {
                name: FIGURES[1],
                reason: format!("{} has no rows", crate::runs::PROFILES_FILE),
            });
        }
        (Some(f), Some(r)) => {
            cells = f.iter().map(|f| f.slabs.len()).sum();
            let formats = if cells <= SVG_MAX_CELLS {
                Formats::PngSvg
            } else {
                notes.push(format!(
                    "{}: {cells} cells, PNG only (SVG up to {SVG_MAX_CELLS})",
                    FIGURES[1]
                ));
                Formats::Png
            };
            let st = SpaceTime {
                title: format!("Space-time plot of the local shear rate: {title}"),
                frames: f,
                reference: r,
            };
            let files = plot::render_paint(&st, &out.join(FIGURES[1]), (1100, 640), formats)?;
            drawn.push(Drawn {
                name: FIGURES[1],
                title: st.title.clone(),
                files,
            });
        }
    }
    let s = run.summary.as_ref();
    let value = json!({
        "run": run.dir,
        "phi": s.map(|s| s.phi), "u": s.map(|s| s.u), "gammadot": s.map(|s| s.gammadot),
        "N": s.map(|s| s.n), "window": run.window().map(|w| [w.0, w.1]),
        "reference_rate": reference.map(|r| json!({ "kind": r.kind(), "value": r.rate() })),
        "global_z": z.map(|(v, from)| json!({ "value": v, "source": from })),
        "z_iso": Z_ISO,
        "slabs": run.profile.as_ref().map(Vec::len),
        "frames": run.frames.as_ref().map(Vec::len),
        "space_time_cells": cells,
        "color_range": [COLOR_RANGE.0, COLOR_RANGE.1],
        "band": band.iter().map(|(k, e)| (k.clone(), json!({ "mean": e.mean, "err": e.err })))
            .collect::<serde_json::Map<String, Value>>(),
    });
    let path = crate::write_json(&out.join(BAND_FILE), &value)?;
    Ok(Report {
        drawn,
        skipped,
        fits: path,
        notes,
    })
}

/// `φ = 0.82, u = 2e-5, γ̇ = 5e-6, N = 20000`, or the folder name.
fn describe(run: &Run) -> String {
    match &run.summary {
        Some(s) => format!(
            "φ = {}, u = {}, γ̇ = {}, N = {}",
            num(s.phi),
            num(s.u),
            num(s.gammadot),
            s.n
        ),
        None => format!("run {}", run.name()),
    }
}

fn band_panels(p: &[SlabAverage], r: Reference, z: Option<(f64, &str)>) -> [Plot; 3] {
    let g = r.rate();
    let ys: Vec<f64> = p.iter().map(|s| s.y).filter(|y| y.is_finite()).collect();
    let (lo, hi) = (
        ys.iter().copied().fold(f64::INFINITY, f64::min),
        ys.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let across = |v: f64| vec![(lo, v), (hi, v)];
    let series = |label: &str, color: usize, f: &dyn Fn(&SlabAverage) -> (f64, f64)| Series {
        label: label.into(),
        color,
        points: p
            .iter()
            .map(|s| {
                let (v, e) = f(s);
                (s.y, v, e)
            })
            .filter(|&(y, v, _)| y.is_finite() && v.is_finite())
            .collect(),
    };
    let rate = Plot {
        title: "(a) local shear rate".into(),
        x_label: HEIGHT.into(),
        y_label: r.axis_label(),
        x_log: false,
        y_log: false,
        series: vec![series("window mean per slab", 0, &|s| {
            (s.shear_rate.0 / g, s.shear_rate.1 / g)
        })],
        lines: vec![Line {
            label: Some("uniform shear".into()),
            color: None,
            stroke: Stroke::Dashed,
            points: across(1.0),
            ..Line::default()
        }],
        ..Plot::default()
    };
    let mut z_lines = Vec::new();
    if let Some((z, from)) = z {
        z_lines.push(Line {
            label: Some(format!("global z = {} ({from})", num(z))),
            color: None,
            stroke: Stroke::Dashed,
            points: across(z),
            ..Line::default()
        });
    }
    z_lines.push(Line {
        label: Some("z_{iso} = 4".into()),
        color: Some(7),
        stroke: Stroke::Solid,
        points: across(Z_ISO),
        ..Line::default()
    });
    let zp = Plot {
        title: "(b) coordination number".into(),
        x_label: HEIGHT.into(),
        y_label: "local coordination number z(y)".into(),
        x_log: false,
        y_log: false,
        series: vec![series("window mean per slab", 1, &|s| s.z)],
        lines: z_lines,
        ..Plot::default()
    };
    let vp = Plot {
        title: "(c) velocity profile".into(),
        x_label: HEIGHT.into(),
        y_label: "velocity v_x (d_s / t_0)".into(),
        x_log: false,
        y_log: false,
        series: vec![series("window mean per slab", 2, &|s| s.velocity_x)],
        lines: Vec::new(),
        ..Plot::default()
    };
    [rate, zp, vp]
}

/// The space-time plot and its colour bar.
struct SpaceTime<'a> {
    title: String,
    frames: &'a [Frame],
    reference: Reference,
}

impl Paint for SpaceTime<'_> {
    fn paint<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _raster: bool,
    ) -> Result<(), String> {
        let e = |e: plotters::drawing::DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let area = root.titled(&self.title, (FONT, 22)).map_err(e)?;
        let (w, _) = area.dim_in_pixel();
        let (main, bar) = area.split_horizontally(w.saturating_sub(150));
        let strains: Vec<f64> = self.frames.iter().map(|f| f.strain).collect();
        let x_edges = cell_edges(&strains);
        let mut cells = Vec::new();
        let (mut ylo, mut yhi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (k, f) in self.frames.iter().enumerate() {
            // Each frame against its own imposed rate (a protocol's stages
            // impose different ones), else against the run's.
            let g = f
                .reference
                .filter(|r| r.is_finite() && *r > 0.0)
                .unwrap_or(self.reference.rate());
            let ys: Vec<f64> = f.slabs.iter().map(|s| s.0).collect();
            let y_edges = cell_edges(&ys);
            for (j, &(_, rate)) in f.slabs.iter().enumerate() {
                let (y0, y1) = (y_edges[j], y_edges[j + 1]);
                ylo = ylo.min(y0);
                yhi = yhi.max(y1);
                let color = color_fraction(rate / g).map_or(RGBColor(200, 200, 200), viridis);
                cells.push(Rectangle::new(
                    [(x_edges[k], y0), (x_edges[k + 1], y1)],
                    color.filled(),
                ));
            }
        }
        let (x0, x1) = (x_edges[0], x_edges[x_edges.len() - 1]);
        let mut chart = ChartBuilder::on(&main)
            .margin(16)
            .x_label_area_size(52)
            .y_label_area_size(84)
            .build_cartesian_2d(x0..x1, ylo..yhi)
            .map_err(e)?;
        chart.draw_series(cells).map_err(e)?;
        let fmt = |v: &f64| tick(*v);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("strain γ")
            .y_desc(HEIGHT)
            .axis_desc_style((FONT, 20))
            .label_style((FONT, 15))
            .x_label_formatter(&fmt)
            .y_label_formatter(&fmt)
            .draw()
            .map_err(e)?;
        // The colour bar: a log axis on the right.
        let (lo, hi) = COLOR_RANGE;
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(16)
            .margin_bottom(68)
            .margin_left(10)
            .margin_right(4)
            .set_label_area_size(LabelAreaPosition::Right, 80)
            // A hair wider than the scale, so that both end decades get a label.
            .build_cartesian_2d(0f64..1f64, (lo * 0.999..hi * 1.001).log_scale())
            .map_err(e)?;
        let steps = 120;
        let (a, b) = (lo.log10(), hi.log10());
        cb.draw_series((0..steps).map(|k| {
            let t0 = k as f64 / steps as f64;
            let t1 = (k + 1) as f64 / steps as f64;
            Rectangle::new(
                [
                    (0.0, 10f64.powf(a + t0 * (b - a))),
                    (1.0, 10f64.powf(a + t1 * (b - a))),
                ],
                viridis(0.5 * (t0 + t1)).filled(),
            )
        }))
        .map_err(e)?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(
                if self
                    .frames
                    .iter()
                    .all(|f| f.reference.is_some_and(|r| r > 0.0))
                {
                    "γ̇(y) / the frame's imposed γ̇".to_owned()
                } else {
                    self.reference.axis_label()
                },
            )
            .axis_desc_style((FONT, 15))
            .label_style((FONT, 15))
            .y_label_formatter(&fmt)
            .draw()
            .map_err(e)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_fall_between_centres() {
        assert_eq!(cell_edges(&[1.0, 2.0, 4.0]), vec![0.5, 1.5, 3.0, 5.0]);
        assert_eq!(cell_edges(&[3.0]), vec![2.5, 3.5]);
        assert!(cell_edges(&[]).is_empty());
    }

    #[test]
    fn colour_scale_is_log_and_clamped() {
        assert_eq!(color_fraction(1e-2), Some(0.0));
        assert_eq!(color_fraction(-3.0), Some(0.0));
        assert_eq!(color_fraction(1e3), Some(1.0));
        assert!((color_fraction(1.0).unwrap() - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(color_fraction(f64::NAN), None);
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
    }
}
