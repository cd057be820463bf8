//! Running a campaign: the campaign folder (a signac/row workspace), chains
//! run several at once, finished points skipped, unfinished ones resumed,
//! and the table rewritten as points finish.
//!
//! ```text
//! DIR/campaign.ron                          the resolved campaign
//! DIR/workflow.toml                         row workflow: `rheodisk sweep-point` per chain
//! DIR/table.csv                             one row a finished steady-shear point
//! DIR/protocols.csv                         one row a finished protocol point (with protocol grids)
//! DIR/workspace/<id>/signac_statepoint.json the state point (row's value file)
//! DIR/workspace/<id>/config.ron, timeseries.csv, summary.json, checkpoint.json
//! ```

use crate::error::CampaignError;
use crate::plan::{Chain, Plan, PlannedPoint};
use crate::protocol_table::{self, PROTOCOL_TABLE_FILE, ProtocolRow};
use crate::spec::Campaign;
use crate::table::{self, TABLE_FILE, TableRow};
use rheodisk::run::{self, CHECKPOINT_FILE, Checkpoint, Progress, SUMMARY_FILE, Summary};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The resolved campaign in a campaign folder.
pub const CAMPAIGN_FILE: &str = "campaign.ron";
/// The row workflow in a campaign folder.
pub const WORKFLOW_FILE: &str = "workflow.toml";
/// The folder of the state points.
pub const WORKSPACE_DIR: &str = "workspace";
/// The state point file of each point folder (signac's name, row's value file).
pub const STATEPOINT_FILE: &str = "signac_statepoint.json";

/// How a point's run began (or that it was already finished).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Start {
    /// From a fresh packing.
    Fresh,
    /// From the final state of the point with this id.
    FromPrevious(String),
    /// From its own checkpoint.
    Resume,
}

/// Receives what a sweep does; all methods have empty defaults, and `()`
/// is the monitor that does nothing. Called from the worker threads.
pub trait Monitor: Sync {
    /// Before any run: the plan, and the points still to run.
    fn planned(&self, _plan: &Plan, _pending: &[&PlannedPoint]) {}
    /// A point's run begins.
    fn point_started(&self, _point: &PlannedPoint, _start: &Start) {}
    /// A point's run reports progress (after every sample).
    fn point_progress(&self, _point: &PlannedPoint, _progress: Progress) {}
    /// A point finished and the table was rewritten.
    fn point_finished(&self, _point: &PlannedPoint, _row: &TableRow) {}
    /// A protocol point finished and the protocol table was rewritten.
    fn protocol_point_finished(&self, _point: &PlannedPoint, _row: &ProtocolRow) {}
    /// Asked before each point: `false` stops the workers there (a hook
    /// for tests and interactive use; the points left stay pending).
    fn keep_going(&self) -> bool {
        true
    }
}

impl Monitor for () {}

/// What a sweep did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SweepReport {
    /// Points of the campaign.
    pub total: usize,
    /// Points already finished before this sweep (skipped).
    pub skipped: usize,
    /// Points run from a fresh packing.
    pub fresh: usize,
    /// Points run from the previous rate's final state.
    pub chained: usize,
    /// Points resumed from their checkpoints.
    pub resumed: usize,
    /// Transient strain saved by starting from the previous rate's state.
    pub transient_saved: f64,
    /// Points still pending (stopped by the monitor, or after a failure).
    pub pending: usize,
}

impl SweepReport {
    /// Points run (to the end) by this sweep.
    pub fn ran(&self) -> usize {
        self.fresh + self.chained + self.resumed
    }
}

/// The folder of point `id` in campaign folder `dir`.
pub fn point_dir(dir: &Path, id: &str) -> PathBuf {
    dir.join(WORKSPACE_DIR).join(id)
}

/// Whether a point has finished (its summary exists).
pub fn is_finished(dir: &Path, id: &str) -> bool {
    point_dir(dir, id).join(SUMMARY_FILE).exists()
}

/// Reads the campaign of a campaign folder and plans it.
pub fn open(dir: &Path) -> Result<Plan, CampaignError> {
    let path = dir.join(CAMPAIGN_FILE);
    let text = std::fs::read_to_string(&path).map_err(CampaignError::io(&path))?;
    let campaign = Campaign::from_ron(&text).map_err(|e| CampaignError::Format {
        path: path.clone(),
        message: e.to_string(),
    })?;
    Plan::new(&campaign)
}

/// Creates (or checks) the campaign folder: `campaign.ron`, `workflow.toml`
/// and one folder with its `signac_statepoint.json` per state point. Runs
/// nothing. Fails if the folder holds a different campaign.
pub fn prepare(plan: &Plan, dir: &Path) -> Result<(), CampaignError> {
    let path = dir.join(CAMPAIGN_FILE);
    if path.exists() {
        let text = std::fs::read_to_string(&path).map_err(CampaignError::io(&path))?;
        let existing = Campaign::from_ron(&text).map_err(|e| CampaignError::Format {
            path: path.clone(),
            message: e.to_string(),
        })?;
        if existing != plan.campaign {
            return Err(CampaignError::DifferentCampaign {
                dir: dir.to_owned(),
                existing: existing.name,
            });
        }
    }
    std::fs::create_dir_all(dir.join(WORKSPACE_DIR))
        .map_err(CampaignError::io(&dir.join(WORKSPACE_DIR)))?;
    write_if_changed(&path, &plan.campaign.to_ron())?;
    write_if_changed(&dir.join(WORKFLOW_FILE), &workflow_toml(plan))?;
    for p in plan.points() {
        let pdir = point_dir(dir, &p.id);
        std::fs::create_dir_all(&pdir).map_err(CampaignError::io(&pdir))?;
        let sp = serde_json::to_string_pretty(&p.statepoint_json()).expect("serialises");
        write_if_changed(&pdir.join(STATEPOINT_FILE), &(sp + "\n"))?;
    }
    if !dir.join(TABLE_FILE).exists()
        || (plan.has_protocols() && !dir.join(PROTOCOL_TABLE_FILE).exists())
    {
        collect(plan, dir)?;
    }
    Ok(())
}

fn write_if_changed(path: &Path, text: &str) -> Result<(), CampaignError> {
    if std::fs::read_to_string(path).ok().as_deref() == Some(text) {
        return Ok(());
    }
    rheodisk::run::write_atomic(path, text.as_bytes()).map_err(|e| CampaignError::Format {
        path: path.to_owned(),
        message: e.to_string(),
    })
}

/// Seconds per atom-step assumed for the walltime request in
/// `workflow.toml`: a pessimistic cluster core. The default step costs
/// 30-55 ns per atom-step on one core of this project's benchmark machines
/// (docs/performance.md), so this leaves room for slower cores, observing
/// steps and small N.
pub const WALLTIME_SECONDS_PER_ATOM_STEP: f64 = 300e-9;

/// The row workflow of a campaign: one action, `shear`, that runs
/// `rheodisk sweep-point` on the points of one chain (grouped by the state
/// point's `chain`), complete when `summary.json` exists.
pub fn workflow_toml(plan: &Plan) -> String {
    let worst = plan.points().map(PlannedPoint::work).fold(0.0, f64::max);
    // Twice the estimate, at least 10 minutes, whole minutes.
    let minutes = ((2.0 * worst * WALLTIME_SECONDS_PER_ATOM_STEP / 60.0).ceil() as u64).max(10);
    let walltime = format!("{:02}:{:02}:00", minutes / 60, minutes % 60);
    format!(
        r#"# row workflow of the rheodisk campaign "{name}" (written by `rheodisk sweep`).
# Each directory of workspace/ is one state point; its signac_statepoint.json holds
# phi, u, gammadot, N, seed and the chain (phi, u, N, seed) it belongs to.
#
#   row show status          what is done, eligible, submitted
#   row submit               run the eligible chains (here: locally; on a cluster: one job a chain)
#
# `rheodisk sweep-point` runs the points it is given chain by chain, rates from high
# to low, each starting from the previous rate's final state; it skips finished points,
# resumes unfinished ones from their checkpoints and rewrites table.csv. `rheodisk` must
# be on PATH in the job's environment.

[workspace]
path = "{ws}"
value_file = "{sp}"

[[action]]
name = "shear"
command = "rheodisk sweep-point --campaign . {{directories}}"
products = ["{summary}"]

[action.group]
sort_by = ["/chain"]
split_by_sort_key = true

[action.resources]
processes.per_submission = 1
# Estimated from the largest point at {ns:.0} ns per atom-step, times two; edit for your cluster.
walltime.per_directory = "{walltime}"
"#,
        name = plan.campaign.name,
        ws = WORKSPACE_DIR,
        sp = STATEPOINT_FILE,
        summary = SUMMARY_FILE,
        ns = WALLTIME_SECONDS_PER_ATOM_STEP * 1e9,
    )
}

/// Rebuilds the table from the finished steady-shear points' summaries (in
/// plan order) and writes it atomically, and, for a campaign with protocol
/// grids, the protocol table ([`collect_all`]); returns the table's rows.
pub fn collect(plan: &Plan, dir: &Path) -> Result<Vec<TableRow>, CampaignError> {
    collect_all(plan, dir).map(|(rows, _)| rows)
}

/// [`collect`], returning the protocol table's rows too (empty without
/// protocol grids, when `protocols.csv` is not written).
pub fn collect_all(
    plan: &Plan,
    dir: &Path,
) -> Result<(Vec<TableRow>, Vec<ProtocolRow>), CampaignError> {
    let mut rows = Vec::new();
    let mut protocol_rows = Vec::new();
    for p in plan.points() {
        let path = point_dir(dir, &p.id).join(SUMMARY_FILE);
        if !path.exists() {
            continue;
        }
        let text = std::fs::read_to_string(&path).map_err(CampaignError::io(&path))?;
        let s: Summary = serde_json::from_str(&text).map_err(|e| CampaignError::Format {
            path: path.clone(),
            message: e.to_string(),
        })?;
        if p.protocol.is_some() {
            protocol_rows.extend(protocol_table::rows(p, &s));
        } else {
            rows.push(table::row(p, &s));
        }
    }
    table::write(&dir.join(TABLE_FILE), &rows)?;
    if plan.has_protocols() {
        protocol_table::fill_groups(&mut protocol_rows);
        protocol_table::write(&dir.join(PROTOCOL_TABLE_FILE), &protocol_rows)?;
    }
    Ok((rows, protocol_rows))
}

struct Shared<'a> {
    plan: &'a Plan,
    dir: &'a Path,
    monitor: &'a dyn Monitor,
    table_lock: Mutex<()>,
    report: Mutex<SweepReport>,
    failures: Mutex<Vec<String>>,
}

/// Runs every unfinished point of the campaign in `dir` (prepared first),
/// `jobs` chains at once. Each chain runs its rates from high to low; a
/// chain that fails stops there and the others go on. The table is
/// rewritten after every point.
pub fn sweep(
    plan: &Plan,
    dir: &Path,
    jobs: usize,
    monitor: &dyn Monitor,
) -> Result<SweepReport, CampaignError> {
    prepare(plan, dir)?;
    let chains: Vec<&Chain> = plan.chains.iter().collect();
    run_chains(plan, dir, chains, jobs, monitor)
}

/// Runs the given points (ids or paths whose last component is an id) of
/// the campaign in `dir`, chain by chain from high to low rate, one after
/// the other: what `row` calls for each group. A point whose predecessor is
/// neither finished nor among them fails.
pub fn sweep_points(
    plan: &Plan,
    dir: &Path,
    names: &[String],
    monitor: &dyn Monitor,
) -> Result<SweepReport, CampaignError> {
    let mut wanted = Vec::new();
    for name in names {
        let id = Path::new(name)
            .file_name()
            .and_then(|s| s.to_str())
            .unwrap_or(name);
        if plan.point(id).is_none() {
            return Err(CampaignError::UnknownPoint {
                id: id.to_owned(),
                dir: dir.to_owned(),
            });
        }
        wanted.push(id.to_owned());
    }
    let subsets: Vec<Chain> = plan
        .chains
        .iter()
        .filter_map(|c| {
            let points: Vec<PlannedPoint> = c
                .points
                .iter()
                .filter(|p| wanted.contains(&p.id))
                .cloned()
                .collect();
            (!points.is_empty()).then(|| Chain {
                id: c.id.clone(),
                points,
            })
        })
        .collect();
    // Every predecessor must be finished or run before in this call.
    for c in &subsets {
        for (k, p) in c.points.iter().enumerate() {
            if let Some(prev) = &p.previous {
                let earlier = k > 0 && &c.points[k - 1].id == prev;
                if !earlier && !is_finished(dir, prev) {
                    return Err(CampaignError::PreviousUnfinished {
                        id: p.id.clone(),
                        previous: prev.clone(),
                    });
                }
            }
        }
    }
    run_chains(plan, dir, subsets.iter().collect(), 1, monitor)
}

fn run_chains(
    plan: &Plan,
    dir: &Path,
    mut chains: Vec<&Chain>,
    jobs: usize,
    monitor: &dyn Monitor,
) -> Result<SweepReport, CampaignError> {
    let all: Vec<&PlannedPoint> = chains.iter().flat_map(|c| c.points.iter()).collect();
    let pending: Vec<&PlannedPoint> = all
        .iter()
        .copied()
        .filter(|p| !is_finished(dir, &p.id))
        .collect();
    let report = SweepReport {
        total: all.len(),
        skipped: all.len() - pending.len(),
        pending: pending.len(),
        ..SweepReport::default()
    };
    monitor.planned(plan, &pending);
    crate::plan::longest_first(&mut chains);
    let queue = Mutex::new(chains.into_iter().collect::<VecDeque<_>>());
    let shared = Shared {
        plan,
        dir,
        monitor,
        table_lock: Mutex::new(()),
        report: Mutex::new(report),
        failures: Mutex::new(Vec::new()),
    };
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|| {
                while let Some(chain) = shared.queue_pop(&queue) {
                    if let Err(e) = run_chain(&shared, chain) {
                        shared
                            .failures
                            .lock()
                            .expect("not poisoned")
                            .push(format!("chain {}: {e}", chain.id));
                    }
                }
            });
        }
    });
    let _guard = shared.table_lock.lock().expect("not poisoned");
    collect(plan, dir)?;
    let failures = shared.failures.into_inner().expect("not poisoned");
    if !failures.is_empty() {
        return Err(CampaignError::ChainsFailed { failures });
    }
    Ok(shared.report.into_inner().expect("not poisoned"))
}

impl Shared<'_> {
    fn queue_pop<'c>(&self, queue: &Mutex<VecDeque<&'c Chain>>) -> Option<&'c Chain> {
        if !self.monitor.keep_going() {
            return None;
        }
        queue.lock().expect("not poisoned").pop_front()
    }
}

fn run_chain(shared: &Shared<'_>, chain: &Chain) -> Result<(), CampaignError> {
    for point in &chain.points {
        if is_finished(shared.dir, &point.id) {
            continue;
        }
        if !shared.monitor.keep_going() {
            return Ok(());
        }
        let start = run_point(shared.dir, point, shared.monitor)?;
        let (rows, protocol_rows) = {
            let _guard = shared.table_lock.lock().expect("not poisoned");
            collect_all(shared.plan, shared.dir)?
        };
        {
            let mut r = shared.report.lock().expect("not poisoned");
            r.pending -= 1;
            match start {
                Start::Fresh => r.fresh += 1,
                Start::Resume => r.resumed += 1,
                Start::FromPrevious(_) => {
                    r.chained += 1;
                    if let Some(t) = shared.plan.campaign.tier(point.point.gammadot) {
                        r.transient_saved += t.budget(false).1 - t.budget(true).1;
                    }
                }
            }
        }
        match point.protocol {
            None => {
                let row = rows
                    .into_iter()
                    .find(|r| r.id == point.id)
                    .expect("a finished point has a row");
                shared.monitor.point_finished(point, &row);
            }
            Some(_) => {
                let row = protocol_rows
                    .into_iter()
                    .find(|r| r.id == point.id)
                    .expect("a finished protocol point has a row");
                shared.monitor.protocol_point_finished(point, &row);
            }
        }
    }
    Ok(())
}

/// Runs one unfinished point: resumes it from its checkpoint, or starts it
/// from its predecessor's final state, or from a fresh packing.
fn run_point(
    dir: &Path,
    point: &PlannedPoint,
    monitor: &dyn Monitor,
) -> Result<Start, CampaignError> {
    let pdir = point_dir(dir, &point.id);
    let mut progress = |p: Progress| monitor.point_progress(point, p);
    let engine = |source| CampaignError::Run {
        point: point.id.clone(),
        source,
    };
    let start = if pdir.join(CHECKPOINT_FILE).exists() {
        Start::Resume
    } else if let Some(prev) = &point.previous {
        Start::FromPrevious(prev.clone())
    } else {
        Start::Fresh
    };
    monitor.point_started(point, &start);
    match &start {
        Start::Resume => run::resume(&pdir, &mut progress).map_err(engine)?,
        Start::FromPrevious(prev) => {
            let state = final_state(dir, &point.id, prev)?;
            run::start_from_state(&point.config, &pdir, state, &mut progress).map_err(engine)?
        }
        Start::Fresh => run::start(&point.config, &pdir, &mut progress).map_err(engine)?,
    };
    Ok(start)
}

/// The final state of finished point `prev` (the state of its last checkpoint).
fn final_state(dir: &Path, id: &str, prev: &str) -> Result<serde_json::Value, CampaignError> {
    if !is_finished(dir, prev) {
        return Err(CampaignError::PreviousUnfinished {
            id: id.to_owned(),
            previous: prev.to_owned(),
        });
    }
    let path = point_dir(dir, prev).join(CHECKPOINT_FILE);
    let text = std::fs::read_to_string(&path).map_err(CampaignError::io(&path))?;
    let cp: Checkpoint = serde_json::from_str(&text).map_err(|e| CampaignError::Format {
        path: path.clone(),
        message: e.to_string(),
    })?;
    Ok(cp.state)
}
