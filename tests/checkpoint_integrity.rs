//! A checkpoint knows what it belongs to: resuming it refuses an edited
//! `config.ron`, a hand-edited state and another run's checkpoint, naming
//! what differs, and takes an edited performance field (threads); the work
//! counters of a resumed run cover the whole run.

use crate::common;

use common::TempDir;
use rheodisk::RunConfig;
use rheodisk::config::{RunSpec, SystemSpec};
use rheodisk::run::{self, CHECKPOINT_FILE, CONFIG_FILE};

fn config(n: usize, seed: u64) -> RunConfig {
    RunConfig {
        system: SystemSpec {
            n,
            ..SystemSpec::default()
        },
        shear_rate: 1e-2,
        run: RunSpec {
            strain: 2.0,
            transient: 0.5,
            sample_every: 0.01,
            blocks: 4,
            checkpoint_every: 0.5,
            ..RunSpec::default()
        },
        seed,
        ..RunConfig::default()
    }
}

/// A run of `cfg` in `dir` whose checkpoint at half the strain is kept in
/// `half` (with the folder's config.ron).
fn half_run(cfg: &RunConfig, dir: &TempDir, half: &TempDir) -> run::RunOutcome {
    std::fs::create_dir_all(&half.0).unwrap();
    let mut copied = false;
    let out = run::start(cfg, &dir.0, &mut |p| {
        if !copied && p.strain > 1.0 + 1e-9 {
            for f in [CHECKPOINT_FILE, CONFIG_FILE] {
                std::fs::copy(dir.0.join(f), half.0.join(f)).unwrap();
            }
            copied = true;
        }
    })
    .unwrap();
    assert!(copied);
    out
}

#[test]
fn resume_refuses_what_does_not_belong_and_counts_the_whole_run() {
    let (a, half) = (
        TempDir::new("integrity", "a"),
        TempDir::new("integrity", "half"),
    );
    let full = half_run(&config(200, 1), &a, &half);

    // An edited config.ron: the resume names the field and both values.
    let edited = TempDir::new("integrity", "edited");
    std::fs::create_dir_all(&edited.0).unwrap();
    std::fs::copy(half.0.join(CHECKPOINT_FILE), edited.0.join(CHECKPOINT_FILE)).unwrap();
    let text = std::fs::read_to_string(half.0.join(CONFIG_FILE)).unwrap();
    std::fs::write(edited.0.join(CONFIG_FILE), text.replace("n: 200", "n: 300")).unwrap();
    let err = run::resume(&edited.0, &mut |_| {}).unwrap_err().to_string();
    assert!(
        err.contains("system.n = 300 in config.ron, 200 in the checkpoint"),
        "{err}"
    );

    // A hand-edited state fails its checksum.
    let tampered = TempDir::new("integrity", "tampered");
    std::fs::create_dir_all(&tampered.0).unwrap();
    std::fs::copy(half.0.join(CONFIG_FILE), tampered.0.join(CONFIG_FILE)).unwrap();
    let mut cp: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(half.0.join(CHECKPOINT_FILE)).unwrap())
            .unwrap();
    let x = &mut cp["state"]["particles"]["pos"][0][0];
    *x = serde_json::json!(x.as_f64().unwrap() + 1e-3);
    std::fs::write(tampered.0.join(CHECKPOINT_FILE), cp.to_string()).unwrap();
    let err = run::resume(&tampered.0, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(err.contains("checksum"), "{err}");

    // Another run's checkpoint in this folder: config.ron says what differs.
    let (b, other_half) = (
        TempDir::new("integrity", "b"),
        TempDir::new("integrity", "other"),
    );
    half_run(&config(200, 2), &b, &other_half);
    std::fs::copy(
        other_half.0.join(CHECKPOINT_FILE),
        half.0.join("other.json"),
    )
    .unwrap();
    let mixed = TempDir::new("integrity", "mixed");
    std::fs::create_dir_all(&mixed.0).unwrap();
    std::fs::copy(half.0.join(CONFIG_FILE), mixed.0.join(CONFIG_FILE)).unwrap();
    std::fs::copy(half.0.join("other.json"), mixed.0.join(CHECKPOINT_FILE)).unwrap();
    let err = run::resume(&mixed.0, &mut |_| {}).unwrap_err().to_string();
    assert!(
        err.contains("seed = 1 in config.ron, 2 in the checkpoint"),
        "{err}"
    );

    // The copy resumes, with a performance field edited (the same bits for
    // any number of threads), and its counters cover the whole run.
    let text = std::fs::read_to_string(half.0.join(CONFIG_FILE)).unwrap();
    assert!(text.contains("threads: 1,"));
    std::fs::write(
        half.0.join(CONFIG_FILE),
        text.replace("threads: 1,", "threads: 2,"),
    )
    .unwrap();
    let resumed = run::resume(&half.0, &mut |_| {}).unwrap();
    assert_eq!(
        std::fs::read(half.0.join(run::TIMESERIES_FILE)).unwrap(),
        std::fs::read(a.0.join(run::TIMESERIES_FILE)).unwrap(),
        "two threads after the resume give other bits"
    );
    assert_eq!(resumed.summary.steps, full.summary.steps);
    assert!(
        resumed.summary.rebuilds >= full.summary.rebuilds
            && resumed.summary.refreshes >= full.summary.refreshes,
        "resumed counters {} / {} against the whole run's {} / {}",
        resumed.summary.rebuilds,
        resumed.summary.refreshes,
        full.summary.rebuilds,
        full.summary.refreshes
    );
}

/// `rheodisk run --resume DIR --strain S`: a finished run extended to a
/// longer strain gives the bits of a run started with that strain, and
/// records the extension in `config.ron`; a shorter strain is refused.
#[test]
fn a_finished_run_extended_gives_the_longer_run() {
    let (a, b) = (
        TempDir::new("checkpoint", "extend-a"),
        TempDir::new("checkpoint", "extend-b"),
    );
    let short = config(100, 5);
    let mut long = short.clone();
    long.run.strain = 3.0;
    run::start(&short, &a.0, &mut |_| {}).unwrap();
    let e = run::extend(&a.0, 1.5, &mut |_| {}).unwrap_err().to_string();
    assert!(e.contains("--strain") && e.contains("larger"), "{e}");
    let extended = run::extend(&a.0, 3.0, &mut |_| {}).unwrap();
    let direct = run::start(&long, &b.0, &mut |_| {}).unwrap();
    assert_eq!(extended.samples.len(), direct.samples.len());
    for (k, (x, y)) in extended.samples.iter().zip(&direct.samples).enumerate() {
        assert_eq!(
            x.values().map(f64::to_bits),
            y.values().map(f64::to_bits),
            "sample {k}"
        );
    }
    assert_eq!(extended.summary.sigma, direct.summary.sigma);
    assert_eq!(extended.summary.window, direct.summary.window);
    let written =
        RunConfig::from_ron(&std::fs::read_to_string(a.0.join(CONFIG_FILE)).unwrap()).unwrap();
    assert_eq!(written.run.strain, 3.0);
    assert_eq!(written.history.len(), 1);
    assert_eq!(
        (written.history[0].strain, written.history[0].to_strain),
        (2.0, 3.0)
    );
    // The extended folder resumes as any other.
    run::resume(&a.0, &mut |_| {}).unwrap();
}

/// A run asked to stop writes its checkpoint where it stopped and says so;
/// resuming it gives the bits of the run that was never stopped.
#[test]
fn a_run_asked_to_stop_resumes_to_the_same_bits() {
    let cfg = config(256, 5);
    let (full, stopped) = (
        TempDir::new("integrity", "stop-full"),
        TempDir::new("integrity", "stop-part"),
    );
    run::start(&cfg, &full.0, &mut |_| {}).unwrap();
    let mut asked = 0;
    let err = run::start_until(&cfg, &stopped.0, &mut |_| {}, &mut || {
        asked += 1;
        asked == 2
    })
    .unwrap_err();
    // Strain 2 at gammadot 1e-2 and dt 0.2 is 1000 steps, checkpoints
    // every 250: the second batch ends at step 500.
    match err {
        rheodisk::Error::Interrupted { step, total, .. } => {
            assert_eq!((step, total), (500, 1000));
        }
        other => panic!("expected an interruption, got {other}"),
    }
    assert!(!stopped.0.join(run::SUMMARY_FILE).exists());
    let series = std::fs::read_to_string(stopped.0.join(run::TIMESERIES_FILE)).unwrap();
    assert_eq!(
        series.lines().count(),
        1 + 100,
        "the samples up to step 500"
    );
    run::resume_until(&stopped.0, &mut |_| {}, &mut || false).unwrap();
    assert_eq!(
        std::fs::read(stopped.0.join(run::TIMESERIES_FILE)).unwrap(),
        std::fs::read(full.0.join(run::TIMESERIES_FILE)).unwrap(),
        "the resumed run gives other bits"
    );
}
