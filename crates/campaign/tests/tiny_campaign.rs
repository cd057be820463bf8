//! The tiny campaign (`tests/data/tiny.ron`: 2 chains of 3 rates, N = 200):
//! the table has every point, a second sweep does no work, a sweep stopped
//! after a few points and restarted ends with the same table as one never
//! stopped, and two jobs give the table of one.

use rheodisk_campaign::sweep::{self, Monitor};
use rheodisk_campaign::table::{self, TABLE_FILE, TableRow};
use rheodisk_campaign::{Campaign, Plan, PlannedPoint, Start};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

fn tiny() -> Plan {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/tiny.ron");
    Plan::new(&Campaign::from_ron(&std::fs::read_to_string(path).unwrap()).unwrap()).unwrap()
}

fn fresh_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Every column but the wall time.
fn without_wall_time(rows: &[TableRow]) -> Vec<TableRow> {
    rows.iter()
        .map(|r| TableRow {
            wall_seconds: 0.0,
            ..r.clone()
        })
        .collect()
}

#[derive(Default)]
struct Recorder {
    starts: Mutex<Vec<(String, Start)>>,
    stop_after: Option<usize>,
    finished: AtomicUsize,
}

impl Monitor for Recorder {
    fn point_started(&self, point: &PlannedPoint, start: &Start) {
        self.starts
            .lock()
            .unwrap()
            .push((point.id.clone(), start.clone()));
    }
    fn point_finished(&self, _: &PlannedPoint, _: &TableRow) {
        self.finished.fetch_add(1, Ordering::SeqCst);
    }
    fn keep_going(&self) -> bool {
        self.stop_after
            .is_none_or(|k| self.finished.load(Ordering::SeqCst) < k)
    }
}

#[test]
fn tiny_campaign_runs_skips_and_restarts_to_the_same_table() {
    let plan = tiny();
    assert_eq!(plan.points().count(), 6);

    // Uninterrupted, two chains at once.
    let full = fresh_dir("tiny-full");
    let rec = Recorder::default();
    let report = sweep::sweep(&plan, &full, 2, &rec).unwrap();
    assert_eq!((report.total, report.ran(), report.skipped), (6, 6, 0));
    assert_eq!((report.fresh, report.chained), (2, 4));
    assert!((report.transient_saved - 4.0 * 0.5).abs() < 1e-12);
    let rows = table::read(&full.join(TABLE_FILE)).unwrap();
    let ids: Vec<&str> = rows.iter().map(|r| r.id.as_str()).collect();
    let planned: Vec<&str> = plan.points().map(|p| p.id.as_str()).collect();
    assert_eq!(ids, planned, "one row a point, in plan order");
    for r in &rows {
        assert!(r.sigma.is_finite() && r.sigma_err > 0.0, "{r:?}");
        assert!(r.z > 0.0 && r.pressure > 0.0, "{r:?}");
        assert!(
            (r.strain_end - r.strain_start) > 0.9,
            "window of {}: {r:?}",
            r.id
        );
    }
    // Chains run high to low, each point from the previous rate's state.
    let starts = rec.starts.lock().unwrap().clone();
    for p in plan.points() {
        let (_, how) = starts.iter().find(|(id, _)| *id == p.id).unwrap();
        match &p.previous {
            Some(prev) => assert_eq!(how, &Start::FromPrevious(prev.clone())),
            None => assert_eq!(how, &Start::Fresh),
        }
    }
    assert_eq!(rows[1].started_from, rows[0].id);
    assert_eq!(rows[0].started_from, "packing");

    // A second sweep does no work and leaves every file as it was.
    let summary = sweep::point_dir(&full, &plan.chains[0].points[2].id).join("summary.json");
    let before = std::fs::metadata(&summary).unwrap().modified().unwrap();
    let again = Recorder::default();
    let report = sweep::sweep(&plan, &full, 2, &again).unwrap();
    assert_eq!((report.ran(), report.skipped), (0, 6));
    assert!(again.starts.lock().unwrap().is_empty());
    assert_eq!(
        std::fs::metadata(&summary).unwrap().modified().unwrap(),
        before
    );
    assert_eq!(table::read(&full.join(TABLE_FILE)).unwrap(), rows);

    // Stopped after 3 points (one job), then restarted: the same numbers.
    let stopped = fresh_dir("tiny-stopped");
    let first = Recorder {
        stop_after: Some(3),
        ..Recorder::default()
    };
    let report = sweep::sweep(&plan, &stopped, 1, &first).unwrap();
    assert_eq!((report.ran(), report.pending), (3, 3));
    assert_eq!(table::read(&stopped.join(TABLE_FILE)).unwrap().len(), 3);
    let report = sweep::sweep(&plan, &stopped, 1, &()).unwrap();
    assert_eq!((report.ran(), report.skipped), (3, 3));
    let restarted = table::read(&stopped.join(TABLE_FILE)).unwrap();
    assert_eq!(without_wall_time(&restarted), without_wall_time(&rows));
}

#[test]
fn a_point_killed_mid_run_resumes_to_the_same_numbers() {
    // As after a kill: a chain's third point left with a checkpoint from the
    // middle of its run and no summary.
    let plan = tiny();
    let reference = fresh_dir("tiny-kill-reference");
    sweep::sweep(&plan, &reference, 1, &()).unwrap();
    let killed = fresh_dir("tiny-kill");
    let first = Recorder {
        stop_after: Some(2),
        ..Recorder::default()
    };
    sweep::sweep(&plan, &killed, 1, &first).unwrap();
    let rows = table::read(&killed.join(TABLE_FILE)).unwrap();
    let done: Vec<&str> = rows.iter().map(|r| r.id.as_str()).collect();
    let chain = plan
        .chains
        .iter()
        .find(|c| done.contains(&c.points[1].id.as_str()))
        .unwrap();
    let victim = &chain.points[2];
    // Run the victim to its middle: a checkpoint of a complete run, cut back.
    let scratch = fresh_dir("tiny-kill-scratch");
    std::fs::create_dir_all(&scratch).unwrap();
    let state: rheodisk::run::Checkpoint = serde_json::from_str(
        &std::fs::read_to_string(
            sweep::point_dir(&killed, &chain.points[1].id).join("checkpoint.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let mut half = victim.config.clone();
    half.run.strain = 0.9;
    half.run.transient = 0.5;
    half.run.blocks = 2;
    let vdir = sweep::point_dir(&killed, &victim.id);
    rheodisk::run::start_from_state(&half, &scratch, state.state, &mut |_| {}).unwrap();
    let mut cp: rheodisk::run::Checkpoint =
        serde_json::from_str(&std::fs::read_to_string(scratch.join("checkpoint.json")).unwrap())
            .unwrap();
    cp.config = victim.config.clone();
    std::fs::write(vdir.join("checkpoint.json"), cp.to_json()).unwrap();
    let rec = Recorder::default();
    sweep::sweep(&plan, &killed, 1, &rec).unwrap();
    let starts = rec.starts.lock().unwrap().clone();
    assert!(
        starts.contains(&(victim.id.clone(), Start::Resume)),
        "{starts:?}"
    );
    assert_eq!(
        without_wall_time(&table::read(&killed.join(TABLE_FILE)).unwrap()),
        without_wall_time(&table::read(&reference.join(TABLE_FILE)).unwrap())
    );
}
