//! `rheodisk sweep` (a whole campaign) and `rheodisk sweep-point` (some of
//! its state points: what row's workflow action runs).

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rheodisk::run::{Progress, SUMMARY_FILE, Summary};
use rheodisk_campaign::protocol_table::PROTOCOL_TABLE_FILE;
use rheodisk_campaign::sweep::{self, Monitor};
use rheodisk_campaign::table::TABLE_FILE;
use rheodisk_campaign::{
    Campaign, Chain, Plan, PlannedPoint, ProtocolPoint, ProtocolRow, Start, SweepReport, TableRow,
    presets,
};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Seconds per atom-step assumed for the cost estimate of `--plan`, about
/// what campaigns at N = 1000 measure with sampling and checkpoints
/// included (README, "Time to result": paper-quick 47 ns, the chains of
/// paper-fig1a 37-51 ns).
const SECONDS_PER_ATOM_STEP: f64 = 50e-9;

/// Options of `rheodisk sweep`.
#[derive(Args, Debug)]
pub struct SweepArgs {
    /// The campaign: a preset (paper-quick, paper-full, paper-validate,
    /// rheometer-quick), a campaign RON file, or a campaign folder to
    /// continue.
    pub campaign: String,
    /// Campaign folder (default: campaigns/<name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Chains run at once, one core each (default: the campaign's `jobs`).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Write the campaign folder (workspace, workflow.toml for row, empty
    /// table) and run nothing.
    #[arg(long)]
    pub prepare_only: bool,
    /// Rebuild table.csv from the finished points and run nothing.
    #[arg(long, conflicts_with = "prepare_only")]
    pub collect: bool,
    /// Print the plan (chains, points, estimated cost) and exit.
    #[arg(long, conflicts_with_all = ["prepare_only", "collect"])]
    pub plan: bool,
    /// No progress display.
    #[arg(long)]
    pub quiet: bool,
}

/// Options of `rheodisk sweep-point`.
#[derive(Args, Debug)]
pub struct SweepPointArgs {
    /// State points: their ids (directory names under workspace/) or paths.
    /// They run chain by chain, rates from high to low.
    #[arg(required = true)]
    pub points: Vec<String>,
    /// The campaign folder (with campaign.ron and workspace/).
    #[arg(long, default_value = ".")]
    pub campaign: PathBuf,
    /// No progress display.
    #[arg(long)]
    pub quiet: bool,
}

/// `rheodisk sweep`.
pub fn run(args: &SweepArgs) -> Result<()> {
    let (plan, dir) = resolve(args)?;
    if args.plan {
        print_plan(&plan, &dir);
        return Ok(());
    }
    if args.collect {
        let (rows, protocol_rows) = sweep::collect_all(&plan, &dir)?;
        println!(
            "{}: {} of {} points finished",
            dir.join(TABLE_FILE).display(),
            rows.len(),
            plan.points().filter(|p| p.protocol.is_none()).count()
        );
        if plan.has_protocols() {
            println!(
                "{}: {} of {} protocol points finished",
                dir.join(PROTOCOL_TABLE_FILE).display(),
                protocol_rows.len(),
                plan.points().filter(|p| p.protocol.is_some()).count()
            );
        }
        return Ok(());
    }
    if args.prepare_only {
        sweep::prepare(&plan, &dir)?;
        println!(
            "campaign folder {} prepared: {} state points in {} chains; run them with \
             `rheodisk sweep {}` or with row (`cd {} && row submit`)",
            dir.display(),
            plan.points().count(),
            plan.chains.len(),
            dir.display(),
            dir.display()
        );
        return Ok(());
    }
    let jobs = args.jobs.unwrap_or(plan.campaign.jobs);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if jobs == 0 {
        bail!("--jobs 0 (or the campaign's jobs: 0): allowed is 1 or more chains at once");
    }
    if jobs > cores {
        eprintln!(
            "note: {jobs} chains at once on {cores} cores: they share the cores (each runs one thread)"
        );
    }
    eprintln!(
        "campaign {}: {} state points in {} chains, {} at once, in {}",
        plan.campaign.name,
        plan.points().count(),
        plan.chains.len(),
        jobs,
        dir.display()
    );
    let monitor = CampaignBar::new(args.quiet);
    let outcome = sweep::sweep(&plan, &dir, jobs, &monitor);
    monitor.finish();
    let report = outcome.with_context(|| {
        format!(
            "sweeping {} (finished points are kept; rerun to continue)",
            dir.display()
        )
    })?;
    print_report(&report, &dir);
    Ok(())
}

/// `rheodisk sweep-point`.
pub fn run_point(args: &SweepPointArgs) -> Result<()> {
    let dir = &args.campaign;
    let plan = sweep::open(dir).with_context(|| {
        format!(
            "reading the campaign of {} (run `rheodisk sweep-point` in a campaign folder, or pass --campaign)",
            dir.display()
        )
    })?;
    let monitor = CampaignBar::new(args.quiet);
    let outcome = sweep::sweep_points(&plan, dir, &args.points, &monitor);
    monitor.finish();
    let report = outcome.with_context(|| format!("in campaign {}", dir.display()))?;
    print_report(&report, dir);
    Ok(())
}

fn resolve(args: &SweepArgs) -> Result<(Plan, PathBuf)> {
    let path = Path::new(&args.campaign);
    if path.is_dir() {
        let plan = sweep::open(path)
            .with_context(|| format!("reading the campaign folder {}", path.display()))?;
        if let Some(out) = &args.out
            && out != path
        {
            bail!(
                "{} is a campaign folder; it runs in place (drop --out {})",
                path.display(),
                out.display()
            );
        }
        return Ok((plan, path.to_owned()));
    }
    let campaign = if path.is_file() {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        Campaign::from_ron(&text).with_context(|| format!("in {}", path.display()))?
    } else if let Some(text) = presets::preset_text(&args.campaign) {
        Campaign::from_ron(text).with_context(|| format!("in preset {}", args.campaign))?
    } else {
        let known: Vec<&str> = presets::PRESETS.iter().map(|(n, _)| *n).collect();
        bail!(
            "{} is neither a campaign file, a campaign folder nor a preset; presets are {}",
            args.campaign,
            known.join(", ")
        );
    };
    let plan = Plan::new(&campaign).with_context(|| format!("in campaign {}", args.campaign))?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("campaigns").join(&campaign.name));
    Ok((plan, dir))
}

fn print_plan(plan: &Plan, dir: &Path) {
    let c = &plan.campaign;
    println!("campaign {}: {}", c.name, c.description);
    println!("folder {}", dir.display());
    let steady = !c.grids.is_empty();
    if steady {
        println!("strain tiers (a rate takes the first with gammadot >= min_rate):");
    }
    for t in c.strain.iter().filter(|_| steady) {
        let chained = t
            .chained_transient
            .map_or(String::new(), |x| format!(", chained transient {x}"));
        let dt = t.dt_or(c.base.integrator.dt);
        let from = if t.dt.is_some() { "tier" } else { "base" };
        let rate = if t.min_rate == 0.0 {
            "0".to_owned()
        } else {
            format!("{:e}", t.min_rate)
        };
        println!(
            "  gammadot >= {rate}: strain {} (transient {}{chained}), dt {dt} ({from})",
            t.strain, t.transient
        );
    }
    for chain in &plan.chains {
        if let [point] = chain.points.as_slice()
            && let Some(proto) = &point.protocol
        {
            let done = if sweep::is_finished(dir, &point.id) {
                "done"
            } else {
                "to run"
            };
            println!(
                "  {:<56} {} ({done}), {} steps, {:.2e} atom-steps",
                point.id,
                describe(proto, point),
                point.steps(),
                point.work()
            );
            continue;
        }
        let rates: Vec<String> = chain
            .points
            .iter()
            .map(|p| format!("{:e}", p.point.gammadot))
            .collect();
        let done = chain
            .points
            .iter()
            .filter(|p| sweep::is_finished(dir, &p.id))
            .count();
        println!(
            "  {:<32} rates {} ({} of {} done), {:.2e} atom-steps",
            chain.id,
            rates.join(" "),
            done,
            chain.points.len(),
            chain.work()
        );
    }
    let cpu = plan.work() * SECONDS_PER_ATOM_STEP;
    let wall = plan.makespan(c.jobs, Chain::work) * SECONDS_PER_ATOM_STEP;
    println!(
        "{} points in {} chains, {:.3e} atom-steps: about {:.1} core-hours at {:.0} ns per atom-step \
         ({:.0} minutes with --jobs {}, longest chains first)",
        plan.points().count(),
        plan.chains.len(),
        plan.work(),
        cpu / 3600.0,
        SECONDS_PER_ATOM_STEP * 1e9,
        wall / 60.0,
        c.jobs
    );
    if let Some(m) = Measured::read(plan, dir) {
        let per = m.seconds / m.work;
        let left = |chain: &Chain| {
            chain
                .points
                .iter()
                .filter(|p| !sweep::is_finished(dir, &p.id))
                .map(PlannedPoint::work)
                .sum::<f64>()
        };
        let rest: f64 = plan.chains.iter().map(left).sum();
        println!(
            "measured: {} finished points, {:.3e} atom-steps in {:.0} s of their runs, {:.1} ns per atom-step",
            m.points,
            m.work,
            m.seconds,
            per * 1e9
        );
        if rest > 0.0 {
            println!(
                "left: {:.3e} atom-steps, about {:.1} core-hours at the measured cost ({:.0} minutes with --jobs {})",
                rest,
                rest * per / 3600.0,
                plan.makespan(c.jobs, left) * per / 60.0,
                c.jobs
            );
        }
    }
}

/// What the finished points of a campaign folder cost: their planned work
/// and the run time their summaries record.
struct Measured {
    points: usize,
    work: f64,
    seconds: f64,
}

impl Measured {
    /// `None` when no point has finished (or none recorded its time). A
    /// summary that cannot be read is left out of the sums: the plan only
    /// reports, and `sweep --collect` names such a file.
    fn read(plan: &Plan, dir: &Path) -> Option<Self> {
        let mut m = Self {
            points: 0,
            work: 0.0,
            seconds: 0.0,
        };
        for p in plan.points() {
            let path = sweep::point_dir(dir, &p.id).join(SUMMARY_FILE);
            let Ok(text) = std::fs::read_to_string(&path) else {
                continue;
            };
            let Ok(summary) = serde_json::from_str::<Summary>(&text) else {
                continue;
            };
            let s = summary.wall_seconds;
            if s.is_finite() && s >= 0.0 {
                m.points += 1;
                m.work += p.work();
                m.seconds += s;
            }
        }
        (m.points > 0 && m.work > 0.0).then_some(m)
    }
}

/// One line on what a protocol point runs.
fn describe(proto: &ProtocolPoint, point: &PlannedPoint) -> String {
    match proto {
        &ProtocolPoint::Oscillation {
            amplitude,
            omega,
            cycles,
            samples_per_cycle,
        } => format!(
            "oscillation gamma_0 = {amplitude:e}, omega = {omega:.4e} (period {:.4e}), {cycles} cycles of {samples_per_cycle} samples",
            std::f64::consts::TAU / omega
        ),
        &ProtocolPoint::Creep {
            sigma0,
            time,
            recovery,
            ..
        } => match recovery {
            Some(r) => format!(
                "creep sigma_0 = {sigma0:e} for time {time:e}, recovery at sigma_0 = 0 for time {r:e}"
            ),
            None => format!("creep sigma_0 = {sigma0:e} for time {time:e}"),
        },
        ProtocolPoint::StressSweep {
            direction,
            stresses,
            time_per_step,
            ..
        } => format!(
            "stress sweep {} over {} stresses {:e} .. {:e}, time {time_per_step:e} each",
            direction.name(),
            stresses.len(),
            stresses.first().copied().unwrap_or(0.0),
            stresses.last().copied().unwrap_or(0.0)
        ),
        ProtocolPoint::Startup { strain, .. } => format!(
            "start-up at gammadot = {:e} to strain {strain}",
            point.point.gammadot
        ),
    }
}

fn print_report(report: &SweepReport, dir: &Path) {
    println!(
        "{} of {} state points run: {} from a fresh packing, {} from the previous rate's final \
         state (saving {:.3} strain units of transient), {} resumed from checkpoints; {} were already done",
        report.ran(),
        report.total,
        report.fresh,
        report.chained,
        report.transient_saved,
        report.resumed,
        report.skipped
    );
    if report.pending > 0 {
        println!("{} points still to run", report.pending);
    }
    println!("table: {}", dir.join(TABLE_FILE).display());
    if dir.join(PROTOCOL_TABLE_FILE).exists() {
        println!(
            "protocol table: {}",
            dir.join(PROTOCOL_TABLE_FILE).display()
        );
    }
}

/// One progress bar for the whole campaign: work done (atom-steps) of the
/// pending points, points done of total, ETA.
struct CampaignBar {
    bar: Option<ProgressBar>,
    state: Mutex<BarState>,
}

#[derive(Default)]
struct BarState {
    done_work: f64,
    running: HashMap<String, f64>,
    done_points: usize,
    total_points: usize,
    skipped: usize,
}

impl CampaignBar {
    fn new(quiet: bool) -> Self {
        Self {
            bar: (!quiet).then(|| {
                let b = ProgressBar::new(1);
                b.set_style(
                    ProgressStyle::with_template(
                        "campaign [{bar:30}] {msg} | {elapsed_precise} elapsed, ETA {eta_precise}",
                    )
                    .expect("valid template")
                    .progress_chars("=> "),
                );
                b
            }),
            state: Mutex::new(BarState::default()),
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }

    fn update(&self, s: &BarState) {
        if let Some(b) = &self.bar {
            let work = s.done_work + s.running.values().sum::<f64>();
            b.set_position(work as u64);
            b.set_message(format!(
                "points {}/{} ({} running)",
                s.done_points + s.skipped,
                s.total_points,
                s.running.len()
            ));
        }
    }

    fn say(&self, line: String) {
        match &self.bar {
            Some(b) if !b.is_hidden() => b.println(line),
            Some(_) => eprintln!("{line}"),
            None => {}
        }
    }
}

impl Monitor for CampaignBar {
    fn planned(&self, plan: &Plan, pending: &[&PlannedPoint]) {
        let mut s = self.state.lock().expect("not poisoned");
        s.total_points = plan.points().count();
        s.skipped = s.total_points - pending.len();
        if let Some(b) = &self.bar {
            let work: f64 = pending.iter().map(|p| p.work()).sum();
            b.set_length((work as u64).max(1));
        }
        self.update(&s);
    }

    fn point_started(&self, point: &PlannedPoint, start: &Start) {
        let how = match start {
            Start::Fresh => "from a fresh packing".to_owned(),
            Start::FromPrevious(p) => format!("from the final state of {p}"),
            Start::Resume => "resuming from its checkpoint".to_owned(),
        };
        self.say(format!("start {} {how}", point.id));
        let mut s = self.state.lock().expect("not poisoned");
        s.running.insert(point.id.clone(), 0.0);
        self.update(&s);
    }

    fn point_progress(&self, point: &PlannedPoint, p: Progress) {
        let mut s = self.state.lock().expect("not poisoned");
        let fraction = p.step as f64 / p.total_steps.max(1) as f64;
        s.running.insert(point.id.clone(), fraction * point.work());
        self.update(&s);
    }

    fn point_finished(&self, point: &PlannedPoint, row: &TableRow) {
        self.say(format!(
            "done  {}: sigma = {:.4e} +- {:.1e}, z = {:.3}, {:.1} s",
            point.id, row.sigma, row.sigma_err, row.z, row.wall_seconds
        ));
        self.done(point);
    }

    fn protocol_point_finished(&self, point: &PlannedPoint, row: &ProtocolRow) {
        let what = match (row.storage, row.loss, row.creep_rate, row.peak_stress) {
            (Some(gp), Some(gpp), _, _) => format!("G' = {gp:.4e}, G'' = {gpp:.4e}"),
            (_, _, Some(rate), _) => format!(
                "creep strain = {:.4e}, rate = {rate:.2e}, final rate = {:.2e}",
                row.creep_strain.unwrap_or(f64::NAN),
                row.final_rate.unwrap_or(f64::NAN)
            ),
            (_, _, _, Some(peak)) => format!(
                "peak stress = {peak:.4e} at strain {:.3}",
                row.strain_at_peak.unwrap_or(f64::NAN)
            ),
            _ => format!("sigma = {:.4e}", row.sigma),
        };
        self.say(format!(
            "done  {}: {what}, {:.1} s",
            point.id, row.wall_seconds
        ));
        self.done(point);
    }
}

impl CampaignBar {
    fn done(&self, point: &PlannedPoint) {
        let mut s = self.state.lock().expect("not poisoned");
        s.running.remove(&point.id);
        s.done_work += point.work();
        s.done_points += 1;
        self.update(&s);
    }
}
