//! `rheodisk sweep` and `rheodisk sweep-point` as a user (or row) runs them,
//! on the tiny campaign of `crates/campaign/tests/data/tiny.ron`: a sweep
//! killed in the middle and restarted ends with the table of one never
//! killed; a second sweep does no work; `row` drives the campaign folder to
//! the same table; a malformed campaign fails before any run starts.

use rheodisk_campaign::TableRow;
use rheodisk_campaign::table;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_rheodisk");

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tiny() -> PathBuf {
    root().join("crates/campaign/tests/data/tiny.ron")
}

fn fresh_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn rheodisk(args: &[&str]) -> Output {
    let out = Command::new(BIN).args(args).output().unwrap();
    if !out.status.success() {
        panic!(
            "rheodisk {args:?} failed:\n{}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    out
}

fn without_wall_time(rows: Vec<TableRow>) -> Vec<TableRow> {
    rows.into_iter()
        .map(|r| TableRow {
            wall_seconds: 0.0,
            ..r
        })
        .collect()
}

fn table_of(dir: &Path) -> Vec<TableRow> {
    without_wall_time(table::read(&dir.join("table.csv")).unwrap())
}

/// The table of one uninterrupted sweep (made once for all tests here).
fn reference() -> &'static [TableRow] {
    static REFERENCE: OnceLock<Vec<TableRow>> = OnceLock::new();
    REFERENCE.get_or_init(|| {
        let dir = fresh_dir("cli-reference");
        let t = tiny();
        rheodisk(&[
            "sweep",
            t.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--quiet",
        ]);
        let rows = table_of(&dir);
        assert_eq!(rows.len(), 6);
        // A second sweep does no work.
        let again = rheodisk(&["sweep", dir.to_str().unwrap(), "--quiet"]);
        let text = String::from_utf8_lossy(&again.stdout);
        assert!(text.contains("0 of 6 state points run"), "{text}");
        assert!(text.contains("6 were already done"), "{text}");
        assert_eq!(table_of(&dir), rows);
        rows
    })
}

fn finished(dir: &Path) -> usize {
    table::read(&dir.join("table.csv")).map_or(0, |r| r.len())
}

/// A point folder with a checkpoint and no summary: a run in its middle.
fn run_in_progress(dir: &Path) -> bool {
    std::fs::read_dir(dir.join("workspace"))
        .map(|entries| {
            entries.filter_map(Result::ok).any(|e| {
                e.path().join("checkpoint.json").exists() && !e.path().join("summary.json").exists()
            })
        })
        .unwrap_or(false)
}

#[test]
fn a_sweep_killed_mid_run_restarts_to_the_same_table() {
    let expected = reference();
    let dir = fresh_dir("cli-killed");
    let t = tiny();
    let mut child = Command::new(BIN)
        .args([
            "sweep",
            t.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--jobs",
            "1",
            "--quiet",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        if finished(&dir) >= 2 && run_in_progress(&dir) {
            break;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!(
                "the sweep ended ({status}) before it could be killed mid-run; make tiny.ron longer"
            );
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "the sweep hangs"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    child.wait().unwrap();
    let done = finished(&dir);
    assert!(
        (2..6).contains(&done),
        "{done} points finished before the kill"
    );
    assert!(run_in_progress(&dir));
    let again = rheodisk(&[
        "sweep",
        t.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--jobs",
        "2",
        "--quiet",
    ]);
    let text = String::from_utf8_lossy(&again.stdout);
    assert!(text.contains("1 resumed from checkpoints"), "{text}");
    assert_eq!(
        table_of(&dir),
        expected,
        "killed and restarted vs never killed"
    );
}

/// `row`: on PATH, else in `target/tools` of the workspace, where this test
/// installs it with `cargo install` on first use (about a minute, once), so that
/// `cargo test --workspace` needs nothing installed by hand.
fn row_binary() -> PathBuf {
    if let Some(path) = std::env::var_os("PATH") {
        for d in std::env::split_paths(&path) {
            if d.join("row").is_file() {
                return d.join("row");
            }
        }
    }
    let tools = root().join("target/tools");
    let local = tools.join("bin/row");
    if !local.is_file() {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let status = Command::new(cargo)
            .args(["install", "row", "--version", "1.1.0", "--locked", "--root"])
            .arg(&tools)
            .status()
            .expect("could not start `cargo install row`");
        assert!(
            status.success() && local.is_file(),
            "this test needs the `row` workflow tool (https://row.readthedocs.io); \
             `cargo install row --version 1.1.0 --locked --root {}` failed",
            tools.display()
        );
    }
    local
}

#[test]
fn row_drives_the_campaign_to_the_same_table() {
    let row = row_binary();
    let expected = reference();
    let dir = fresh_dir("cli-row");
    let t = tiny();
    rheodisk(&[
        "sweep",
        t.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--prepare-only",
    ]);
    assert!(dir.join("workflow.toml").is_file());
    assert_eq!(finished(&dir), 0);
    let bin_dir = Path::new(BIN).parent().unwrap();
    let path = std::env::join_paths(std::iter::once(bin_dir.to_owned()).chain(
        std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()),
    ))
    .unwrap();
    let row_cmd = |args: &[&str]| {
        let out = Command::new(&row)
            .args(args)
            .current_dir(&dir)
            .env("PATH", &path)
            .env("ROW_CLUSTER", "none")
            .env("ROW_NO_PROGRESS", "true")
            .env("ROW_COLOR", "never")
            .output()
            .unwrap();
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(out.status.success(), "row {args:?} failed:\n{text}");
        text
    };
    let status = row_cmd(&["show", "status"]);
    assert!(status.contains("shear"), "{status}");
    // The groups row forms: one a chain, a chain's rates high to low.
    let groups = row_cmd(&["submit", "--dry-run"]);
    assert_eq!(
        groups.matches("rheodisk sweep-point").count(),
        2,
        "{groups}"
    );
    row_cmd(&["submit", "--yes"]);
    assert_eq!(table_of(&dir), expected, "row vs rheodisk sweep");
    let status = row_cmd(&["show", "status"]);
    assert!(
        status
            .lines()
            .any(|l| l.starts_with("shear") && l.contains('6')),
        "{status}"
    );
    // Nothing left to submit.
    let again = row_cmd(&["submit", "--yes"]);
    assert!(!again.contains("sweep-point"), "{again}");
}

#[test]
fn a_malformed_campaign_fails_before_any_run() {
    let dir = fresh_dir("cli-malformed");
    let bad = root().join("crates/campaign/tests/bad/budget_shorter_than_transient.ron");
    let out = Command::new(BIN)
        .args([
            "sweep",
            bad.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("strain[1].strain = 1"), "{err}");
    assert!(err.contains("longer than the transient"), "{err}");
    assert!(
        !dir.exists(),
        "nothing may be written before the campaign is valid"
    );
    let out = Command::new(BIN)
        .args(["sweep", "paper-medium"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("paper-quick"));
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// The number just before `unit` on the line of `text` that starts with
/// `line`.
fn number_before(text: &str, line: &str, unit: &str) -> f64 {
    let l = text
        .lines()
        .find(|l| l.starts_with(line))
        .unwrap_or_else(|| panic!("no line {line:?} in\n{text}"));
    let head = &l[..l
        .find(unit)
        .unwrap_or_else(|| panic!("no {unit:?} in {l:?}"))];
    head.trim_end()
        .rsplit(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap_or_else(|e| panic!("{l:?}: {e}"))
}

/// `--plan` on a campaign folder reports what its finished points cost, from
/// their summaries' run times, and the work left at that cost.
#[test]
fn the_plan_of_a_campaign_folder_reports_its_measured_cost() {
    reference();
    let dir = fresh_dir("cli-plan-measured");
    copy_dir(
        &Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-reference"),
        &dir,
    );
    let rows = table::read(&dir.join("table.csv")).unwrap();
    let work = |r: &TableRow| (r.steps * r.n as u64) as f64;
    let plan = |dir: &Path| {
        let out = rheodisk(&["sweep", dir.to_str().unwrap(), "--plan"]);
        String::from_utf8_lossy(&out.stdout).into_owned()
    };

    let text = plan(&dir);
    assert!(text.contains("measured: 6 finished points"), "{text}");
    let (w, s) = rows
        .iter()
        .fold((0.0, 0.0), |(w, s), r| (w + work(r), s + r.wall_seconds));
    let ns = number_before(&text, "measured:", "ns per atom-step");
    assert!(
        (ns - s / w * 1e9).abs() <= 0.05 + 1e-3 * ns,
        "{ns} against {}",
        s / w * 1e9
    );
    assert!(!text.contains("left:"), "nothing is left: {text}");

    // The last point unfinished: it is the work left, at the others' cost.
    let last = rows.last().unwrap();
    std::fs::remove_file(dir.join("workspace").join(&last.id).join("summary.json")).unwrap();
    let text = plan(&dir);
    assert!(text.contains("measured: 5 finished points"), "{text}");
    let left = number_before(&text, "left:", "atom-steps");
    assert!(
        (left - work(last)).abs() <= 1e-3 * work(last),
        "{left} against {}",
        work(last)
    );
}
