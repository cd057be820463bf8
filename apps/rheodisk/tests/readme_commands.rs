//! Every command the README shows exists: each `rheodisk <command>` line of
//! README.md (and docs/*.md) names a subcommand whose `--help` succeeds and
//! lists each `--option` the line uses; each run or campaign file the
//! README and docs name parses and validates.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_rheodisk");

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The documents whose commands are checked.
fn documents() -> Vec<PathBuf> {
    let mut docs = vec![root().join("README.md")];
    let mut more: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    more.sort();
    docs.extend(more);
    docs
}

/// `(document, subcommand, options used)` of every indented line that runs
/// `rheodisk` (as `rheodisk ...` or `cargo run ... -- ...`).
fn commands() -> Vec<(String, String, Vec<String>)> {
    let mut out = Vec::new();
    for doc in documents() {
        let text = std::fs::read_to_string(&doc).unwrap();
        let name = doc.file_name().unwrap().to_string_lossy().into_owned();
        for line in text.lines() {
            let code = line.trim_start();
            if !line.starts_with("    ") {
                continue;
            }
            let words: Vec<&str> = code.split_whitespace().collect();
            let rest: &[&str] = if words.first() == Some(&"rheodisk") {
                &words[1..]
            } else if let Some(k) = words.iter().position(|w| *w == "--")
                && words.starts_with(&["cargo", "run"])
                && words.contains(&"rheodisk")
            {
                &words[k + 1..]
            } else {
                continue;
            };
            let Some(sub) = rest.first() else { continue };
            if !sub.chars().all(|c| c.is_ascii_lowercase() || c == '-') || sub.starts_with('-') {
                continue;
            }
            let options = rest
                .iter()
                .take_while(|w| !w.starts_with('#') && !w.starts_with("//"))
                .filter(|w| w.starts_with("--") && w.len() > 2)
                .map(|w| {
                    w.trim_start_matches('[')
                        .split(['=', ']', ','])
                        .next()
                        .unwrap()
                        .to_owned()
                })
                .collect();
            out.push((name.clone(), (*sub).to_owned(), options));
        }
    }
    out
}

#[test]
fn every_command_the_docs_show_exists_with_its_options() {
    let commands = commands();
    assert!(
        commands.len() > 20,
        "only {} commands found in the docs",
        commands.len()
    );
    let subs: BTreeSet<&str> = commands.iter().map(|(_, s, _)| s.as_str()).collect();
    for needed in [
        "run", "sweep", "figures", "fit", "bench", "render", "movie", "export",
    ] {
        assert!(
            subs.contains(needed),
            "the README shows no `rheodisk {needed}`"
        );
    }
    let mut helps = std::collections::BTreeMap::new();
    for sub in &subs {
        let out = Command::new(BIN).args([sub, "--help"]).output().unwrap();
        assert!(
            out.status.success(),
            "`rheodisk {sub} --help` failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        helps.insert(*sub, String::from_utf8_lossy(&out.stdout).into_owned());
    }
    for (doc, sub, options) in &commands {
        let help = &helps[sub.as_str()];
        for o in options {
            assert!(
                help.contains(&format!("{o} "))
                    || help.contains(&format!("{o}\n"))
                    || help.contains(&format!("{o}="))
                    || help.contains(&format!("{o} <")),
                "{doc}: `rheodisk {sub} {o}`: `rheodisk {sub} --help` has no {o}"
            );
        }
    }
}

#[test]
fn every_run_file_the_docs_name_validates() {
    let mut files = BTreeSet::new();
    for doc in documents() {
        let text = std::fs::read_to_string(&doc).unwrap();
        for word in text.split(|c: char| c.is_whitespace() || "`()[],".contains(c)) {
            if word.starts_with("examples/") && word.ends_with(".ron") {
                files.insert(word.to_owned());
            }
        }
    }
    assert!(files.len() >= 4, "run files named: {files:?}");
    for f in &files {
        let path = root().join(f);
        assert!(path.exists(), "the docs name {f}, which does not exist");
        let run = Command::new(BIN)
            .args(["run", path.to_str().unwrap(), "--print-config"])
            .output()
            .unwrap();
        if run.status.success() {
            continue;
        }
        // Not a run file: then a campaign file.
        let plan = Command::new(BIN)
            .args(["sweep", path.to_str().unwrap(), "--plan", "--out"])
            .arg(std::env::temp_dir().join(format!("rheodisk-readme-{}", std::process::id())))
            .output()
            .unwrap();
        assert!(
            plan.status.success(),
            "{f} is neither a run file ({}) nor a campaign ({})",
            String::from_utf8_lossy(&run.stderr),
            String::from_utf8_lossy(&plan.stderr)
        );
    }
}
