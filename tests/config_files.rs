//! Run files as data (STYLE.md, Tests): every `tests/data/config/good/*.ron`
//! parses, validates and builds; every `tests/data/config/bad/*.ron` opens
//! with `// expect: <text>` and fails, while parsing or validating, with an
//! error whose message contains that text (the field, the value and what is
//! allowed).
//!
//! RON 0.12 reads `NaN`, `inf` and `-inf` as floats, so non-finite values are
//! expressible in a run file and are tested as validation errors.

use rheodisk::RunConfig;
use std::path::{Path, PathBuf};

fn data_dir(kind: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/config")
        .join(kind)
}

/// The `.ron` files of a directory, sorted, with their text.
fn ron_files(dir: &Path) -> Vec<(PathBuf, String)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p, text)
        })
        .collect()
}

/// Parses and validates; the error message of the first failure.
fn load(text: &str) -> Result<RunConfig, String> {
    let config = RunConfig::from_ron(text).map_err(|e| e.to_string())?;
    config.validate().map_err(|e| e.to_string())?;
    Ok(config)
}

/// Checks one bad file: `Ok` if it fails with its stated error, else why not.
fn check_bad(text: &str) -> Result<(), String> {
    let first = text.lines().next().unwrap_or("");
    let expect = first
        .strip_prefix("// expect:")
        .map(str::trim)
        .filter(|e| !e.is_empty())
        .ok_or_else(|| format!("first line {first:?} is not `// expect: <text>`"))?;
    match load(text) {
        Ok(_) => Err(format!("accepted, expected an error containing {expect:?}")),
        Err(message) if message.contains(expect) => Ok(()),
        Err(message) => Err(format!("error {message:?} does not contain {expect:?}")),
    }
}

#[test]
fn good_files_parse_validate_and_build() {
    let files = ron_files(&data_dir("good"));
    assert!(files.len() >= 6, "good files: {}", files.len());
    for (path, text) in files {
        let name = path.file_name().unwrap().to_string_lossy();
        let config = load(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        // Every good file builds; the small ones also take a few steps.
        let mut sim = config
            .simulation(None)
            .unwrap_or_else(|e| panic!("{name}: does not build: {e}"));
        if config.system.n <= 200 {
            let mut sigma = Vec::new();
            sim.advance(2 * config.steps_per_sample(), &mut |s| {
                sigma.push(rheodisk::Sample::from_snapshot(s).sigma)
            })
            .unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(sigma.len(), 2, "{name}");
            assert!(sigma.iter().all(|s| s.is_finite()), "{name}: {sigma:?}");
        }
    }
}

#[test]
fn empty_file_is_the_built_in_default() {
    let (_, text) = ron_files(&data_dir("good"))
        .into_iter()
        .find(|(p, _)| p.ends_with("empty.ron"))
        .expect("good/empty.ron");
    assert_eq!(RunConfig::from_ron(&text).unwrap(), RunConfig::default());
    assert_eq!(RunConfig::from_ron("()").unwrap(), RunConfig::default());
}

#[test]
fn bad_files_fail_with_their_stated_error() {
    let files = ron_files(&data_dir("bad"));
    assert!(files.len() >= 20, "bad files: {}", files.len());
    let failures: Vec<String> = files
        .iter()
        .filter_map(|(path, text)| {
            let name = path.file_name().unwrap().to_string_lossy();
            check_bad(text).err().map(|why| format!("{name}: {why}"))
        })
        .collect();
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// The checker itself can fail: on a good file, on a wrong expectation and
/// on a missing `// expect:` line.
#[test]
fn bad_file_checker_can_fail() {
    assert!(check_bad("// expect: system.phi\n()").is_err());
    assert!(check_bad("// expect: system.n = 1\n(system: (phi: 0.0))").is_err());
    assert!(check_bad("(system: (phi: 0.0))").is_err());
    assert!(check_bad("// expect:\n(system: (phi: 0.0))").is_err());
    assert!(check_bad("// expect: system.phi = 0\n(system: (phi: 0.0))").is_ok());
}

/// `examples/default.ron` (the commented built-in default) is exactly the
/// built-in default, and the resolved configuration round-trips through RON.
#[test]
fn commented_default_and_round_trip() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/default.ron");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut parsed = RunConfig::from_ron(&text).unwrap();
    parsed.validate().unwrap();
    parsed.program_version = None;
    assert_eq!(parsed, RunConfig::default());

    for (path, text) in ron_files(&data_dir("good")) {
        let config = RunConfig::from_ron(&text).unwrap();
        let again = RunConfig::from_ron(&config.to_ron()).unwrap();
        assert_eq!(
            again.program_version.as_deref(),
            Some(rheodisk::VERSION),
            "{}",
            path.display()
        );
        assert_eq!(
            RunConfig {
                program_version: None,
                ..again
            },
            config,
            "{}",
            path.display()
        );
    }
}
