//! A malformed campaign fails with a clear error before any run starts: each
//! `tests/bad/*.ron` opens with `// error: TEXT`, a part of the message it must give.

use rheodisk_campaign::{Campaign, Plan, sweep};
use std::path::Path;

fn check(path: &Path) -> Result<(), String> {
    let text = std::fs::read_to_string(path).unwrap();
    let expected = text
        .lines()
        .next()
        .and_then(|l| l.strip_prefix("// error: "))
        .ok_or_else(|| format!("{} must open with `// error: TEXT`", path.display()))?;
    let err = match Campaign::from_ron(&text).and_then(|c| Plan::new(&c)) {
        Ok(_) => return Err(format!("{}: accepted", path.display())),
        Err(e) => e.to_string(),
    };
    if err.contains(expected) {
        Ok(())
    } else {
        Err(format!(
            "{}: error\n  {err}\ndoes not contain\n  {expected}",
            path.display()
        ))
    }
}

#[test]
fn every_bad_campaign_fails_with_its_message() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "bad campaigns: {files:?}");
    let failures: Vec<String> = files.iter().filter_map(|p| check(p).err()).collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_checker_can_fail() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("malformed-checker");
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("good.ron");
    std::fs::write(&good, "// error: anything\n(grids: [(gammadot: [1e-2])])\n").unwrap();
    assert!(check(&good).unwrap_err().contains("accepted"));
    let wrong = dir.join("wrong.ron");
    std::fs::write(&wrong, "// error: not this\n(grids: [])\n").unwrap();
    assert!(check(&wrong).unwrap_err().contains("does not contain"));
}

#[test]
fn a_bad_campaign_leaves_no_folder() {
    // What `rheodisk sweep` does: plan (which validates every point) before
    // the folder is touched.
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("malformed-no-folder");
    let _ = std::fs::remove_dir_all(&out);
    let c = Campaign::from_ron("(grids: [(gammadot: [1e-2, -1.0])])").unwrap();
    let planned = Plan::new(&c).and_then(|p| sweep::sweep(&p, &out, 1, &()));
    assert!(planned.is_err());
    assert!(!out.exists());
}
