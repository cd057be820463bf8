//! Readers for the files of a `rheodisk run` folder: `profile.csv`,
//! `profiles.csv`, `timeseries.csv` and `summary.json`.
//!
//! The CSV files are read by column name (the order of the columns does not
//! matter, extra columns are ignored); an empty field or `NaN` reads as NaN.
//! Only the columns a figure needs are required.

use crate::FigureError;
use serde::Deserialize;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Window-averaged profile file.
pub const PROFILE_FILE: &str = "profile.csv";
/// Time-resolved profile file.
pub const PROFILES_FILE: &str = "profiles.csv";
/// Time series file.
pub const TIMESERIES_FILE: &str = "timeseries.csv";
/// Summary file (absent while a run is still going).
pub const SUMMARY_FILE: &str = "summary.json";

/// A CSV file of numbers with a header, columns looked up by name.
#[derive(Debug, Clone)]
pub struct Csv {
    /// The file.
    pub path: PathBuf,
    /// Column names, in file order.
    pub header: Vec<String>,
    /// The rows, one value per column.
    pub rows: Vec<Vec<f64>>,
}

impl Csv {
    /// Reads `path`: a header line, then rows of numbers with as many fields.
    /// Blank lines are skipped.
    pub fn read(path: &Path) -> Result<Csv, FigureError> {
        let text = std::fs::read_to_string(path).map_err(|source| FigureError::Io {
            path: path.to_owned(),
            source,
        })?;
        Csv::parse(path, &text)
    }

    /// Parses `text` as the contents of `path` (named in errors).
    pub fn parse(path: &Path, text: &str) -> Result<Csv, FigureError> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let header: Vec<String> = match lines.next() {
            Some((_, l)) => l.split(',').map(|s| s.trim().to_owned()).collect(),
            None => {
                return Err(FigureError::Missing {
                    path: path.to_owned(),
                    needed: "a header line".into(),
                });
            }
        };
        let mut rows = Vec::new();
        for (k, line) in lines {
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if fields.len() != header.len() {
                return Err(FigureError::BadRow {
                    path: path.to_owned(),
                    line: k + 1,
                    fields: fields.len(),
                    expected: header.len(),
                });
            }
            let row = fields
                .iter()
                .zip(&header)
                .map(|(f, name)| {
                    if f.is_empty() {
                        Ok(f64::NAN)
                    } else {
                        f.parse::<f64>().map_err(|_| FigureError::BadNumber {
                            path: path.to_owned(),
                            line: k + 1,
                            column: name.clone(),
                            text: (*f).to_owned(),
                        })
                    }
                })
                .collect::<Result<Vec<f64>, _>>()?;
            rows.push(row);
        }
        Ok(Csv {
            path: path.to_owned(),
            header,
            rows,
        })
    }

    /// Index of column `name`, if present.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The values of column `name`, if present.
    pub fn optional(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.index(name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }

    /// The values of column `name`; an error naming the file and the column
    /// if it is absent.
    pub fn column(&self, name: &str) -> Result<Vec<f64>, FigureError> {
        self.optional(name)
            .ok_or_else(|| FigureError::MissingColumn {
                path: self.path.clone(),
                column: name.to_owned(),
            })
    }
}

/// One slab of `profile.csv` (window averages with their errors).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlabAverage {
    /// Slab centre.
    pub y: f64,
    /// Disks in the slab (NaN if the column is absent).
    pub disks: f64,
    /// Mean velocity along x and its error.
    pub velocity_x: (f64, f64),
    /// Local shear rate `d v_x / d y` and its error.
    pub shear_rate: (f64, f64),
    /// Local coordination number and its error.
    pub z: (f64, f64),
}

/// Reads `profile.csv` (needs `y`, `velocity_x`, `shear_rate`, `z` and
/// their `_err` columns), rows sorted by `y`.
pub fn read_profile(path: &Path) -> Result<Vec<SlabAverage>, FigureError> {
    let csv = Csv::read(path)?;
    let y = csv.column("y")?;
    let pair = |name: &str| -> Result<Vec<(f64, f64)>, FigureError> {
        let v = csv.column(name)?;
        let e = csv.column(&format!("{name}_err"))?;
        Ok(v.into_iter().zip(e).collect())
    };
    let (v, g, z) = (pair("velocity_x")?, pair("shear_rate")?, pair("z")?);
    let disks = csv
        .optional("disks")
        .unwrap_or_else(|| vec![f64::NAN; y.len()]);
    let mut slabs: Vec<SlabAverage> = (0..y.len())
        .map(|k| SlabAverage {
            y: y[k],
            disks: disks[k],
            velocity_x: v[k],
            shear_rate: g[k],
            z: z[k],
        })
        .collect();
    slabs.sort_by(|a, b| a.y.total_cmp(&b.y));
    Ok(slabs)
}

/// One frame of `profiles.csv`: the local shear rate per slab at one strain.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Strain of the frame.
    pub strain: f64,
    /// The frame's imposed rate (`reference_rate` of `profiles.csv`), if
    /// the file has it.
    pub reference: Option<f64>,
    /// `(y, shear_rate)` per slab, sorted by `y`.
    pub slabs: Vec<(f64, f64)>,
}

/// Reads `profiles.csv` (needs `strain`, `y`, `shear_rate`; reads
/// `reference_rate` when there is one): consecutive rows with one strain
/// make a frame.
pub fn read_frames(path: &Path) -> Result<Vec<Frame>, FigureError> {
    let csv = Csv::read(path)?;
    let strain = csv.column("strain")?;
    let y = csv.column("y")?;
    let rate = csv.column("shear_rate")?;
    let reference = csv.optional("reference_rate");
    let mut frames: Vec<Frame> = Vec::new();
    for k in 0..strain.len() {
        match frames.last_mut() {
            Some(f) if f.strain == strain[k] => f.slabs.push((y[k], rate[k])),
            _ => frames.push(Frame {
                strain: strain[k],
                reference: reference.as_ref().map(|r| r[k]),
                slabs: vec![(y[k], rate[k])],
            }),
        }
    }
    for f in &mut frames {
        f.slabs.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    Ok(frames)
}

/// The columns of `timeseries.csv` the figures use.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeSeries {
    /// The file.
    pub path: PathBuf,
    /// Strain.
    pub strain: Vec<f64>,
    /// Time.
    pub time: Vec<f64>,
    /// Coordination number, if present.
    pub z: Option<Vec<f64>>,
    /// The walls' strain rate `v_w / l_y` (wall runs only).
    pub gammadot_w: Option<Vec<f64>>,
    /// Stage index, 0-based (staged runs only).
    pub stage: Option<Vec<f64>>,
}

/// Reads `timeseries.csv` (needs `strain` and `time`).
pub fn read_timeseries(path: &Path) -> Result<TimeSeries, FigureError> {
    let csv = Csv::read(path)?;
    Ok(TimeSeries {
        path: path.to_owned(),
        strain: csv.column("strain")?,
        time: csv.column("time")?,
        z: csv.optional("z"),
        gammadot_w: csv.optional("gammadot_w"),
        stage: csv.optional("stage"),
    })
}

/// A mean with its standard error (the shape of the engine's `Estimate`;
/// its other fields are ignored).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct Estimate {
    /// Mean.
    pub mean: f64,
    /// Standard error.
    pub err: f64,
}

/// What drives a stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StageKind {
    /// Imposed shear rate.
    Rate,
    /// Imposed stress (force on the top wall).
    Stress,
    /// A kind these figures do not know.
    #[serde(other)]
    Other,
}

/// One stage of a staged run, from `summary.json`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct Stage {
    /// 0-based index (the `stage` column of the time series).
    pub index: usize,
    /// Rate or stress.
    pub kind: StageKind,
    /// Imposed rate of a rate stage.
    #[serde(default)]
    pub gammadot: Option<f64>,
    /// Imposed stress of a stress stage.
    #[serde(default)]
    pub sigma0: Option<f64>,
    /// Time at the start of the stage.
    pub start_time: f64,
    /// Time at its end.
    #[serde(default)]
    pub end_time: Option<f64>,
    /// Strain at its start.
    #[serde(default)]
    pub start_strain: Option<f64>,
    /// Strain at its end.
    #[serde(default)]
    pub end_strain: Option<f64>,
}

/// The fields of `summary.json` the figures use.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct RunSummary {
    /// Packing fraction.
    pub phi: f64,
    /// Attraction parameter.
    pub u: f64,
    /// Imposed shear rate.
    pub gammadot: f64,
    /// Number of disks.
    pub n: usize,
    /// Seed.
    #[serde(default)]
    pub seed: Option<u64>,
    /// Averaging window in strain, `[start, end]`.
    #[serde(default)]
    pub window: Option<[f64; 2]>,
    /// Global coordination number over the window.
    #[serde(default)]
    pub z: Option<Estimate>,
    /// Stages (empty for a single-stage run).
    #[serde(default)]
    pub stages: Vec<Stage>,
    /// Shear-band measures (`slow_fraction`, `rate_ratio`, ...), if any.
    #[serde(default)]
    pub band: Option<Value>,
}

impl RunSummary {
    /// The first stage driven by stress.
    pub fn stress_stage(&self) -> Option<&Stage> {
        self.stages.iter().find(|s| s.kind == StageKind::Stress)
    }

    /// The entries of `band` that are estimates (`{"mean", "err", ...}`),
    /// sorted by name.
    pub fn band_estimates(&self) -> Vec<(String, Estimate)> {
        let Some(Value::Object(map)) = &self.band else {
            return Vec::new();
        };
        let mut v: Vec<(String, Estimate)> = map
            .iter()
            .filter_map(|(k, v)| Some((k.clone(), Estimate::deserialize(v).ok()?)))
            .collect();
        v.sort_by(|a, b| a.0.cmp(&b.0));
        v
    }
}

/// Reads `summary.json`.
pub fn read_summary(path: &Path) -> Result<RunSummary, FigureError> {
    let text = std::fs::read_to_string(path).map_err(|source| FigureError::Io {
        path: path.to_owned(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|source| FigureError::Json {
        path: path.to_owned(),
        source,
    })
}

/// The files of one run folder that exist (each read if present).
#[derive(Debug, Clone)]
pub struct Run {
    /// The folder.
    pub dir: PathBuf,
    /// `summary.json` (absent while the run is going).
    pub summary: Option<RunSummary>,
    /// `timeseries.csv`.
    pub timeseries: Option<TimeSeries>,
    /// `profile.csv`.
    pub profile: Option<Vec<SlabAverage>>,
    /// `profiles.csv`.
    pub frames: Option<Vec<Frame>>,
}

impl Run {
    /// Reads every file of `dir` that exists; a file that exists but does not
    /// parse is an error.
    pub fn read(dir: &Path) -> Result<Run, FigureError> {
        if !dir.is_dir() {
            return Err(FigureError::Missing {
                path: dir.to_owned(),
                needed: "a run folder".into(),
            });
        }
        fn maybe<T>(
            p: PathBuf,
            f: impl Fn(&Path) -> Result<T, FigureError>,
        ) -> Result<Option<T>, FigureError> {
            if p.is_file() {
                f(&p).map(Some)
            } else {
                Ok(None)
            }
        }
        Ok(Run {
            dir: dir.to_owned(),
            summary: maybe(dir.join(SUMMARY_FILE), read_summary)?,
            timeseries: maybe(dir.join(TIMESERIES_FILE), read_timeseries)?,
            profile: maybe(dir.join(PROFILE_FILE), read_profile)?,
            frames: maybe(dir.join(PROFILES_FILE), read_frames)?,
        })
    }

    /// The averaging window in strain: the summary's, or else the second
    /// half of the time series' strain range.
    pub fn window(&self) -> Option<(f64, f64)> {
        if let Some([a, b]) = self.summary.as_ref().and_then(|s| s.window) {
            return Some((a, b));
        }
        let s = &self.timeseries.as_ref()?.strain;
        let (lo, hi) = (*s.first()?, *s.last()?);
        Some((0.5 * (lo + hi), hi))
    }

    /// The folder's last path component, for labels.
    pub fn name(&self) -> String {
        self.dir.file_name().map_or_else(
            || self.dir.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        )
    }
}

/// Mean of the finite values of `v` at the rows whose strain lies in
/// `[lo, hi]`; `None` if there are none.
pub fn window_mean(strain: &[f64], v: &[f64], (lo, hi): (f64, f64)) -> Option<f64> {
    let (sum, n) = strain
        .iter()
        .zip(v)
        .filter(|&(&s, &x)| s >= lo && s <= hi && x.is_finite())
        .fold((0.0, 0usize), |(a, n), (_, &x)| (a + x, n + 1));
    (n > 0).then(|| sum / n as f64)
}
