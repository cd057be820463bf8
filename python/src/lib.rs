//! `rheodisk._rheodisk`: the engine behind the Python package `rheodisk`.
//!
//! A thin layer over the Rust crates (no second engine): a run file is a
//! [`RunConfig`] (passed as JSON text, the Python side keeps it as a dict),
//! a simulation is the [`Simulation`] that `rheodisk run` builds from it,
//! and the time series is the run's own [`Sample`]s. Long calls release the
//! interpreter lock. The Python package (`python/rheodisk/__init__.py`)
//! adds the user-facing classes, numpy/pandas conversion and progress.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rheodisk::config::steps_for;
use rheodisk::observe::{LedgerSample, WallSample};
use rheodisk::run::Run;
use rheodisk::{Error, RunConfig, Sample};
use std::path::PathBuf;
use std::sync::Mutex;

create_exception!(
    _rheodisk,
    ConfigError,
    PyValueError,
    "A run file or option that is not allowed: the message names the field, the value and what is allowed."
);
create_exception!(
    _rheodisk,
    RunError,
    PyRuntimeError,
    "A run that could not go on (a file that cannot be read or written, an unstable step)."
);

/// The error as the command line prints it, as a Python exception.
fn py_err(e: Error) -> PyErr {
    match &e {
        Error::Config(_) | Error::Potential(_) | Error::Boundary(_) => {
            ConfigError::new_err(e.to_string())
        }
        Error::Interrupted { .. } => pyo3::exceptions::PyKeyboardInterrupt::new_err(e.to_string()),
        _ => RunError::new_err(e.to_string()),
    }
}

fn parse_config(config_json: &str) -> PyResult<RunConfig> {
    let config: RunConfig = serde_json::from_str(config_json)
        .map_err(|e| ConfigError::new_err(format!("run file: {e}")))?;
    config
        .validate()
        .map_err(|e| ConfigError::new_err(e.to_string()))?;
    Ok(config)
}

/// A simulation of one run file, built on first use: the library's
/// [`Run`] of it (stages, start file, outputs), in memory or in a folder.
#[pyclass(module = "rheodisk._rheodisk")]
struct Engine {
    config: RunConfig,
    state: Option<serde_json::Value>,
    out: Option<PathBuf>,
    built: Mutex<Option<Run>>,
}

impl Engine {
    fn with_built<T>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&mut Run) -> PyResult<T> + Send,
    ) -> PyResult<T>
    where
        T: Send,
    {
        let (config, state, out) = (&self.config, &self.state, self.out.as_deref());
        let built = &self.built;
        py.detach(|| {
            let mut guard = built.lock().map_err(|_| {
                RunError::new_err("the simulation was poisoned by an earlier panic")
            })?;
            if guard.is_none() {
                let run = match state {
                    Some(s) => Run::continuing(config, out, s.clone()),
                    None => Run::start(config, out),
                }
                .map_err(py_err)?;
                *guard = Some(run);
            }
            f(guard.as_mut().expect("built above"))
        })
    }
}

/// Order of the disks by their id (the initial order).
fn by_id(id: &[u32]) -> Vec<usize> {
    let mut order = vec![0; id.len()];
    for (i, &k) in id.iter().enumerate() {
        order[k as usize] = i;
    }
    order
}

fn pairs<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray2<f64>> {
    let n = v.len() / 2;
    Array2::from_shape_vec((n, 2), v)
        .expect("two components a disk")
        .into_pyarray(py)
}

#[pymethods]
impl Engine {
    /// A simulation of `config_json` (a run file as JSON), from a fresh
    /// packing or what its `start` names or, with `state_json`, from a saved
    /// state (a run folder's checkpoint state or `Engine.state_json()`),
    /// which it continues exactly. With `out`, it writes the run folder
    /// `rheodisk run` writes there.
    #[new]
    #[pyo3(signature = (config_json, state_json = None, out = None))]
    fn new(config_json: &str, state_json: Option<&str>, out: Option<PathBuf>) -> PyResult<Self> {
        let config = parse_config(config_json)?;
        let state = state_json
            .map(serde_json::from_str)
            .transpose()
            .map_err(|e| ConfigError::new_err(format!("state: {e}")))?;
        if state.is_some() && config.start.is_some() {
            return Err(ConfigError::new_err(
                "start: a run starts from `start` or from `state`, not both",
            ));
        }
        Ok(Engine {
            config,
            state,
            out,
            built: Mutex::new(None),
        })
    }

    /// Builds the packing (relaxed by FIRE if the run file says so);
    /// returns FIRE's steps and final max force, or `None` without FIRE.
    fn build(&self, py: Python<'_>) -> PyResult<Option<(u64, f64)>> {
        self.with_built(py, |r| {
            Ok(r.simulation()
                .relaxation()
                .map(|r| (r.steps, r.max_force)))
        })
    }

    /// Advances `steps` steps with the interpreter lock released, stage by
    /// stage, with the run's outputs; returns the samples recorded. A run
    /// without stages is lengthened as it goes (`run.strain`); one with
    /// stages ends with its last stage.
    fn advance(&self, py: Python<'_>, steps: u64) -> PyResult<usize> {
        self.with_built(py, |r| {
            let before = r.samples().len();
            let target = r.steps() + steps;
            if target > r.total_steps() {
                if !r.config().stages.is_empty() {
                    return Err(ConfigError::new_err(format!(
                        "stages: the protocol ends at step {} (this simulation is at step {}): {steps} more steps run past its last stage",
                        r.total_steps(),
                        r.steps()
                    )));
                }
                // One sample past the target: the run's length is whole samples.
                let c = r.config();
                let step_strain = c.shear_rate * c.integrator.dt;
                let strain = (target + c.steps_per_sample()) as f64 * step_strain;
                r.extend(strain).map_err(py_err)?;
            }
            r.advance(steps, &mut |_| {}, &mut || false)
                .map_err(py_err)?;
            Ok(r.samples().len() - before)
        })
    }

    /// The summary of the samples so far, as JSON (with an output folder
    /// also written to `summary.json`).
    fn finish(&self, py: Python<'_>) -> PyResult<String> {
        self.with_built(py, |r| {
            let outcome = r.finish().map_err(py_err)?;
            Ok(serde_json::to_string(&outcome.summary).expect("a summary serialises"))
        })
    }

    /// Steps for `strain` at the run file's rate and timestep (at least 1).
    fn steps_for_strain(&self, strain: f64) -> PyResult<u64> {
        if !(strain.is_finite() && strain > 0.0) {
            return Err(ConfigError::new_err(format!(
                "strain = {strain}: must be finite and > 0"
            )));
        }
        Ok(steps_for(
            strain,
            self.config.shear_rate,
            self.config.integrator.dt,
        ))
    }

    /// Steps between samples.
    fn steps_per_sample(&self) -> u64 {
        self.config.steps_per_sample()
    }

    /// Steps done.
    fn steps(&self, py: Python<'_>) -> PyResult<u64> {
        self.with_built(py, |r| Ok(r.steps()))
    }

    /// Steps of the run's schedule (its stages, or `run.strain`).
    fn total_steps(&self, py: Python<'_>) -> PyResult<u64> {
        self.with_built(py, |r| Ok(r.total_steps()))
    }

    /// The box strain.
    fn strain(&self, py: Python<'_>) -> PyResult<f64> {
        self.with_built(py, |r| Ok(r.simulation().dynamics().strain()))
    }

    /// Kinetic and configurational temperature of the current state,
    /// `(t_kin, t_conf)` (docs/thermostat.md).
    fn temperatures(&self, py: Python<'_>) -> PyResult<(f64, f64)> {
        self.with_built(py, |b| {
            let t = b
                .simulation()
                .dynamics()
                .snapshot()
                .pairs
                .temperatures()
                .expect("the engine's pair visitor knows the temperatures");
            Ok((t.kinetic, t.configurational))
        })
    }

    /// The time series as `rheodisk run` writes it (`timeseries.csv`).
    fn timeseries_csv(&self, py: Python<'_>) -> PyResult<String> {
        self.with_built(py, |r| Ok(r.timeseries_csv().to_owned()))
    }

    /// The time series as columns: `(name, array)` in the order of
    /// `timeseries.csv` (between walls the walls' columns, with
    /// `run.energy_ledger` the ledger's, with stages the stage of each
    /// sample).
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Vec<(String, Bound<'py, PyArray1<f64>>)>> {
        let ledger = self.config.run.energy_ledger;
        let walls = matches!(self.config.boundary, rheodisk::config::BoundarySpec::Walls { .. });
        let staged = !self.config.stages.is_empty();
        let mut names: Vec<&str> = Sample::COLUMNS.to_vec();
        if walls {
            names.extend(WallSample::COLUMNS);
        }
        if ledger {
            names.extend(LedgerSample::COLUMNS);
        }
        if staged {
            names.push("stage");
        }
        let cols: Vec<Vec<f64>> = self.with_built(py, |r| {
            let samples = r.samples();
            let mut cols = vec![Vec::with_capacity(samples.len()); names.len()];
            for (k, s) in samples.iter().enumerate() {
                let mut values: Vec<f64> = s.values().to_vec();
                if walls {
                    values.extend(s.walls.values());
                }
                if ledger {
                    values.extend(s.ledger.values());
                }
                if staged {
                    values.push(f64::from(r.sample_stages()[k]));
                }
                for (c, v) in cols.iter_mut().zip(values) {
                    c.push(v);
                }
            }
            Ok(cols)
        })?;
        Ok(names
            .iter()
            .zip(cols)
            .map(|(name, c)| ((*name).to_owned(), c.into_pyarray(py)))
            .collect())
    }

    /// The disks in their initial order: `pos` (N, 2) in the box,
    /// `velocity` (N, 2) peculiar (lab minus the streaming velocity),
    /// `velocity_lab` (N, 2), `force` (N, 2), `diameter`, `mass` (N,), and
    /// `box` `(L_x, L_y, offset)`. Copies, not views.
    fn arrays<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        type Flat = (
            Vec<f64>,
            Vec<f64>,
            Vec<f64>,
            Vec<f64>,
            Vec<f64>,
            Vec<f64>,
            [f64; 3],
        );
        let (pos, vel, lab, force, diameter, mass, bx): Flat = self.with_built(py, |b| {
            let snap = b.simulation().dynamics().snapshot();
            let p = snap.particles;
            let order = by_id(&p.id);
            let n = order.len();
            let (mut pos, mut vel, mut lab, mut force) = (
                Vec::with_capacity(2 * n),
                Vec::with_capacity(2 * n),
                Vec::with_capacity(2 * n),
                Vec::with_capacity(2 * n),
            );
            let (lx, ly) = snap.box_lengths;
            let boundary = rheodisk::LeesEdwards::at_strain(lx, ly, snap.shear_rate, snap.strain)
                .map_err(|e| RunError::new_err(e.to_string()))?;
            use rheodisk::Boundary as _;
            for &i in &order {
                let (r, c, f) = (p.pos[i], p.vel[i], snap.force[i]);
                let v = c + boundary.streaming_velocity(r);
                pos.extend([r.x, r.y]);
                vel.extend([c.x, c.y]);
                lab.extend([v.x, v.y]);
                force.extend([f.x, f.y]);
            }
            let diameter = order.iter().map(|&i| p.diameter[i]).collect();
            let mass = order.iter().map(|&i| p.mass[i]).collect();
            Ok((
                pos,
                vel,
                lab,
                force,
                diameter,
                mass,
                [lx, ly, boundary.offset()],
            ))
        })?;
        let d = PyDict::new(py);
        d.set_item("pos", pairs(py, pos))?;
        d.set_item("velocity", pairs(py, vel))?;
        d.set_item("velocity_lab", pairs(py, lab))?;
        d.set_item("force", pairs(py, force))?;
        d.set_item("diameter", diameter.into_pyarray(py))?;
        d.set_item("mass", mass.into_pyarray(py))?;
        d.set_item("box", bx)?;
        Ok(d)
    }

    /// Positions (N, 2) in the box, in the disks' initial order; a copy.
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat = self.with_built(py, |b| {
            let p = b.simulation().dynamics().particles();
            let mut flat = vec![0.0; 2 * p.pos.len()];
            for (r, &k) in p.pos.iter().zip(&p.id) {
                let k = 2 * k as usize;
                flat[k] = r.x;
                flat[k + 1] = r.y;
            }
            Ok(flat)
        })?;
        Ok(pairs(py, flat))
    }

    /// The state a checkpoint holds, as JSON text: `Engine(config, state)`
    /// continues it bit for bit.
    fn state_json(&self, py: Python<'_>) -> PyResult<String> {
        self.with_built(py, |b| Ok(b.simulation().dynamics().state_json().to_string()))
    }

    /// The run file as JSON text.
    fn config_json(&self) -> String {
        serde_json::to_string(&self.config).expect("a run file serialises")
    }
}

/// The default run file (what `rheodisk run` runs without a file) as JSON.
#[pyfunction]
fn default_config_json() -> String {
    serde_json::to_string(&RunConfig::default()).expect("a run file serialises")
}

/// A run file in RON to JSON (validated).
#[pyfunction]
fn ron_to_json(text: &str) -> PyResult<String> {
    let config = RunConfig::from_ron(text).map_err(|e| ConfigError::new_err(e.to_string()))?;
    config
        .validate()
        .map_err(|e| ConfigError::new_err(e.to_string()))?;
    Ok(serde_json::to_string(&config).expect("a run file serialises"))
}

/// A run file in JSON to RON (validated), as `rheodisk run` writes
/// `config.ron`.
#[pyfunction]
fn json_to_ron(config_json: &str) -> PyResult<String> {
    Ok(parse_config(config_json)?.to_ron())
}

/// Whether Ctrl-C (or another signal with a Python handler that raises)
/// is pending: asked by the runs of [`run_folder`] and [`resume_folder`]
/// between batches of steps.
fn interrupt_pending() -> bool {
    Python::attach(|py| py.check_signals().is_err())
}

/// Runs the run file `config_json` into the folder `out` as `rheodisk run`
/// does (checkpoints, `summary.json`); returns the summary as JSON.
#[pyfunction]
fn run_folder(py: Python<'_>, config_json: &str, out: PathBuf) -> PyResult<String> {
    let config = parse_config(config_json)?;
    let outcome = py
        .detach(|| rheodisk::run::start_until(&config, &out, &mut |_| {}, &mut interrupt_pending))
        .map_err(py_err)?;
    Ok(serde_json::to_string(&outcome.summary).expect("a summary serialises"))
}

/// Continues the run in `dir` from its checkpoint, as `rheodisk run
/// --resume`; returns the summary as JSON.
#[pyfunction]
fn resume_folder(py: Python<'_>, dir: PathBuf) -> PyResult<String> {
    let outcome = py
        .detach(|| rheodisk::run::resume_until(&dir, &mut |_| {}, &mut interrupt_pending))
        .map_err(py_err)?;
    Ok(serde_json::to_string(&outcome.summary).expect("a summary serialises"))
}

/// Fits `model` to a flow curve through the path of `rheodisk fit` and
/// `rheodisk figures` (log residuals of seed averages by default); returns
/// the report as JSON (parameters, errors, flags, AIC/BIC).
#[pyfunction]
#[pyo3(signature = (gammadot, sigma, err = None, model = "herschel-bulkley", residual = "log", seeds = "average"))]
fn fit_flow(
    gammadot: Vec<f64>,
    sigma: Vec<f64>,
    err: Option<Vec<f64>>,
    model: &str,
    residual: &str,
    seeds: &str,
) -> PyResult<String> {
    use rheo_models::{FlowFitOptions, FlowPoint};
    if gammadot.len() != sigma.len() || err.as_ref().is_some_and(|e| e.len() != sigma.len()) {
        return Err(ConfigError::new_err(format!(
            "gammadot, sigma and err need one value a point: {} rates, {} stresses, {} errors",
            gammadot.len(),
            sigma.len(),
            err.as_ref().map_or(sigma.len(), Vec::len)
        )));
    }
    let m = rheo_models::models::model_by_name(model)
        .map_err(|e| ConfigError::new_err(format!("model `{model}`: {e}")))?;
    let opts = FlowFitOptions {
        residual: residual
            .parse()
            .map_err(|e: String| ConfigError::new_err(format!("residual: {e}")))?,
        seeds: seeds
            .parse()
            .map_err(|e: String| ConfigError::new_err(format!("seeds: {e}")))?,
        ..FlowFitOptions::default()
    };
    let points: Vec<FlowPoint> = (0..sigma.len())
        .map(|i| FlowPoint {
            gammadot: gammadot[i],
            sigma: sigma[i],
            err: err.as_ref().map(|e| e[i]),
            seed: None,
        })
        .collect();
    // A fit takes milliseconds: it keeps the interpreter lock.
    let fit = rheo_models::fit_flow_curve(m.as_ref(), &points, &opts)
        .map_err(|e| RunError::new_err(format!("fit of {model}: {e}")))?;
    Ok(serde_json::json!({
        "model": fit.model,
        "residual": residual,
        "seeds": seeds,
        "errors_used": fit.errors_used,
        "n_input_points": fit.n_input_points,
        "report": fit.report,
    })
    .to_string())
}

/// Stops a sweep between points when Python has a signal pending (Ctrl-C),
/// and counts the points done.
struct SweepMonitor {
    done: std::sync::atomic::AtomicUsize,
    interrupted: std::sync::atomic::AtomicBool,
    progress: bool,
    total: std::sync::atomic::AtomicUsize,
}

impl rheodisk_campaign::sweep::Monitor for SweepMonitor {
    fn planned(
        &self,
        _plan: &rheodisk_campaign::Plan,
        pending: &[&rheodisk_campaign::PlannedPoint],
    ) {
        self.total
            .store(pending.len(), std::sync::atomic::Ordering::Relaxed);
    }

    fn point_finished(
        &self,
        point: &rheodisk_campaign::PlannedPoint,
        _row: &rheodisk_campaign::TableRow,
    ) {
        let done = self.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if self.progress {
            eprintln!(
                "rheodisk sweep: {done}/{} points, {} done",
                self.total.load(std::sync::atomic::Ordering::Relaxed),
                point.id
            );
        }
    }

    fn keep_going(&self) -> bool {
        let pending = Python::attach(|py| py.check_signals().is_err());
        if pending {
            self.interrupted
                .store(true, std::sync::atomic::Ordering::Relaxed);
        }
        !pending && !self.interrupted.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// Runs a campaign (a preset name, a campaign file's path, RON text, or an
/// existing campaign folder, which runs in place) into `out` with `jobs`
/// chains at once, as `rheodisk sweep`; returns the path of `table.csv`.
/// Ctrl-C stops it between points (finished points are kept; calling it
/// again continues).
#[pyfunction]
#[pyo3(signature = (campaign, out, jobs = 1, progress = true))]
fn sweep(
    py: Python<'_>,
    campaign: &str,
    out: PathBuf,
    jobs: usize,
    progress: bool,
) -> PyResult<String> {
    use rheodisk_campaign::{Campaign, Plan, presets};
    let cfg = |e: rheodisk_campaign::CampaignError| ConfigError::new_err(e.to_string());
    if jobs == 0 {
        return Err(ConfigError::new_err(
            "jobs = 0: allowed is 1 or more chains at once",
        ));
    }
    let path = std::path::Path::new(campaign);
    let (plan, dir) = if path.is_dir() {
        (
            rheodisk_campaign::sweep::open(path).map_err(cfg)?,
            path.to_owned(),
        )
    } else {
        let text = if path.is_file() {
            std::fs::read_to_string(path)
                .map_err(|e| RunError::new_err(format!("{}: {e}", path.display())))?
        } else if let Some(text) = presets::preset_text(campaign) {
            text.to_owned()
        } else if campaign.contains('(') {
            campaign.to_owned()
        } else {
            let known: Vec<&str> = presets::PRESETS.iter().map(|(n, _)| *n).collect();
            return Err(ConfigError::new_err(format!(
                "campaign = {campaign:?}: neither a campaign file, a campaign folder, RON text nor a preset; presets are {}",
                known.join(", ")
            )));
        };
        let c = Campaign::from_ron(&text).map_err(cfg)?;
        (Plan::new(&c).map_err(cfg)?, out)
    };
    let monitor = SweepMonitor {
        done: 0.into(),
        interrupted: false.into(),
        progress,
        total: 0.into(),
    };
    let report = py.detach(|| rheodisk_campaign::sweep::sweep(&plan, &dir, jobs, &monitor));
    if monitor
        .interrupted
        .load(std::sync::atomic::Ordering::Relaxed)
    {
        return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(format!(
            "sweep of {} stopped between points: {} finished now; call sweep again to continue",
            dir.display(),
            monitor.done.load(std::sync::atomic::Ordering::Relaxed)
        )));
    }
    report.map_err(|e| RunError::new_err(e.to_string()))?;
    Ok(dir
        .join(rheodisk_campaign::table::TABLE_FILE)
        .to_string_lossy()
        .into_owned())
}

/// The campaign table at `table` (a `table.csv` or its folder).
fn read_rows(table: &std::path::Path) -> PyResult<Vec<rheodisk_table::TableRow>> {
    let path = if table.is_dir() {
        table.join(rheodisk_table::TABLE_FILE)
    } else {
        table.to_owned()
    };
    rheodisk_table::table::read(&path).map_err(|e| ConfigError::new_err(e.to_string()))
}

/// The fits and the validation table of a campaign table, as `rheodisk
/// figures` writes them to `fits.json` and `validation.json`, without
/// drawing; returns `(fits, validation, validation_md)` with the first two
/// as JSON text.
#[pyfunction]
fn analyse_table(table: PathBuf) -> PyResult<(String, String, String)> {
    let a = rheodisk_figures::analyse(&read_rows(&table)?);
    Ok((
        a.fits.to_string(),
        a.validation.to_string(),
        a.validation_md,
    ))
}

/// Draws the figures of a campaign table into `out`, as `rheodisk
/// figures`; returns the files written.
#[pyfunction]
fn draw_figures(py: Python<'_>, table: PathBuf, out: PathBuf) -> PyResult<Vec<String>> {
    let rows = read_rows(&table)?;
    let report = py
        .detach(|| rheodisk_figures::draw_figures(&rows, &out))
        .map_err(|e| RunError::new_err(e.to_string()))?;
    let mut files: Vec<String> = report
        .drawn
        .iter()
        .flat_map(|d| d.files.iter().map(|f| f.to_string_lossy().into_owned()))
        .collect();
    files.push(report.fits.to_string_lossy().into_owned());
    Ok(files)
}

#[pymodule]
fn _rheodisk(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Engine>()?;
    m.add_function(wrap_pyfunction!(default_config_json, m)?)?;
    m.add_function(wrap_pyfunction!(ron_to_json, m)?)?;
    m.add_function(wrap_pyfunction!(json_to_ron, m)?)?;
    m.add_function(wrap_pyfunction!(run_folder, m)?)?;
    m.add_function(wrap_pyfunction!(resume_folder, m)?)?;
    m.add_function(wrap_pyfunction!(fit_flow, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(analyse_table, m)?)?;
    m.add_function(wrap_pyfunction!(draw_figures, m)?)?;
    m.add("ConfigError", m.py().get_type::<ConfigError>())?;
    m.add("RunError", m.py().get_type::<RunError>())?;
    m.add("VERSION", rheodisk::VERSION)?;
    Ok(())
}
