//! User errors print as errors: `error: ...` and its causes, exit code 1,
//! no stack backtrace even with `RUST_BACKTRACE=1`; negative numbers parse
//! as option values; `--jobs 0` is refused; `--strain` without `--resume`
//! is refused before any work.

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_rheodisk");

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rheodisk-errors-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn a_bad_run_file_is_one_error_without_a_backtrace() {
    let dir = scratch("bad");
    let file = dir.join("bad.ron");
    std::fs::write(&file, "(system: (phi: -0.5))").unwrap();
    let out = Command::new(BIN)
        .args(["run", file.to_str().unwrap(), "--out"])
        .arg(dir.join("out"))
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.starts_with("error: in "), "{err}");
    assert!(err.contains("system.phi = -0.5"), "{err}");
    assert!(
        !err.contains("backtrace") && !err.contains("stack"),
        "{err}"
    );
    assert!(err.lines().count() <= 3, "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn negative_option_values_reach_validation_and_zero_jobs_are_refused() {
    let out = Command::new(BIN)
        .args(["bench", "--phi", "-0.5", "--n", "100"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("phi = -0.5"), "{err}");
    let dir = scratch("jobs");
    let out = Command::new(BIN)
        .args(["sweep", "paper-quick", "--jobs", "0", "--out"])
        .arg(dir.join("c"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("--jobs 0"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn strain_without_resume_is_refused_before_any_work() {
    let dir = scratch("strain");
    let out = Command::new(BIN)
        .args(["run", "--strain", "5", "--out"])
        .arg(dir.join("run"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("--strain 5") && err.contains("--resume"),
        "{err}"
    );
    assert!(!dir.join("run").exists(), "a run folder was made");
    let _ = std::fs::remove_dir_all(&dir);
}
