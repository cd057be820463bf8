//! `rheodisk bench` as a user (and `benches/compare-lammps.sh`) runs it: one
//! line whose fields agree with each other, and a clear error for a bad
//! option value. Costs are never asserted (STYLE.md: no timed tests).

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_rheodisk");

/// The number just before `unit` in `line`.
fn field(line: &str, unit: &str) -> f64 {
    let end = line
        .find(unit)
        .unwrap_or_else(|| panic!("no '{unit}' in: {line}"));
    let start = line[..end]
        .trim_end()
        .rfind([' ', '('])
        .map_or(0, |k| k + 1);
    line[start..end]
        .trim()
        .parse()
        .unwrap_or_else(|e| panic!("'{unit}' in {line}: {e}"))
}

/// The one line `rheodisk bench ARGS` prints; fails unless it succeeds and
/// prints exactly one line.
fn bench_line(args: &[&str]) -> String {
    let out = Command::new(BIN).arg("bench").args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1, "one line to paste: {text}");
    lines[0].to_string()
}

#[test]
fn bench_prints_one_consistent_line() {
    let line = &bench_line(&[
        "--n",
        "300",
        "--steps",
        "40",
        "--warmup",
        "10",
        "--gammadot",
        "1e-3",
        "--dt",
        "0.2",
    ]);
    assert!(line.starts_with("rheodisk bench: N=300 phi=0.82"), "{line}");
    let ns = field(line, " ns/atom-step");
    let per_strain = field(line, " ns/atom per unit strain");
    let steps_per_s = field(line, " steps/s");
    assert!(ns > 0.0 && ns.is_finite(), "{line}");
    // A step is gammadot dt = 2e-4 of strain.
    let expected = ns / 2e-4;
    assert!(
        (per_strain / expected - 1.0).abs() < 0.01,
        "{per_strain} ns per strain, {ns} ns a step: {line}"
    );
    // steps/s and ns/atom-step are the same clock.
    let from_rate = 1e9 / (steps_per_s * 300.0);
    assert!(
        (from_rate / ns - 1.0).abs() < 0.02,
        "{steps_per_s} steps/s against {ns} ns/atom-step: {line}"
    );
    assert!(field(line, " solver iterations/step") >= 1.0, "{line}");
}

#[test]
fn bench_names_a_bad_scheme_and_the_allowed_ones() {
    let out = Command::new(BIN)
        .args([
            "bench", "--n", "300", "--steps", "1", "--scheme", "leapfrog",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--scheme leapfrog") && err.contains("implicit") && err.contains("verlet"),
        "{err}"
    );
}

#[test]
fn bench_repeat_reports_the_fastest_segment_and_the_median() {
    let line = &bench_line(&[
        "--n", "300", "--steps", "20", "--warmup", "5", "--repeat", "3",
    ]);
    let fastest = field(line, " ns/atom-step (");
    let median = field(line, " ns/atom-step)");
    assert!(line.contains("fastest of 3 segments"), "{line}");
    assert!(fastest > 0.0 && median >= fastest, "{line}");
    // steps/s is the fastest segment's rate.
    let from_rate = 1e9 / (field(line, " steps/s") * 300.0);
    assert!((from_rate / fastest - 1.0).abs() < 0.02, "{line}");
}

#[test]
fn bench_names_a_zero_repeat() {
    let out = Command::new(BIN)
        .args(["bench", "--n", "300", "--steps", "1", "--repeat", "0"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--repeat 0") && err.contains(">= 1"), "{err}");
}
