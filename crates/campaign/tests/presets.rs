//! The shipped presets parse, plan, and are sized as their comments say.

use rheodisk_campaign::{Plan, presets};

#[test]
fn presets_plan_and_are_sized_as_documented() {
    for (name, _) in presets::PRESETS {
        let plan = Plan::new(&presets::preset(name).unwrap()).unwrap();
        let mut ids: Vec<&str> = plan.points().map(|p| p.id.as_str()).collect();
        let n = ids.len();
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), n, "{name}: ids are unique");
        let steps: f64 = plan.points().map(|p| p.steps() as f64).sum();
        eprintln!(
            "{name}: {} chains, {} points, {:.3e} steps, {:.3e} atom-steps",
            plan.chains.len(),
            n,
            steps,
            plan.work()
        );
    }
    let quick = Plan::new(&presets::preset("paper-quick").unwrap()).unwrap();
    assert!(quick.points().all(|p| p.point.n == 1000));
    let lowest = quick.points().map(|p| p.point.gammadot).fold(1.0, f64::min);
    assert_eq!(lowest, 1e-5);
    // The preset's comment: 1.56e10 atom-steps, about 6 minutes on 2 cores.
    let work = quick.work();
    assert!(
        (1.5e10..1.6e10).contains(&work),
        "paper-quick work {work:e}"
    );
    let full = Plan::new(&presets::preset("paper-full").unwrap()).unwrap();
    // And paper-full's: 5.2e12 atom-steps.
    let work = full.work();
    assert!((5.1e12..5.3e12).contains(&work), "paper-full work {work:e}");
    let lowest = full.points().map(|p| p.point.gammadot).fold(1.0, f64::min);
    assert_eq!(lowest, 1e-7);
}

#[test]
fn unknown_preset_lists_the_known_ones() {
    let e = presets::preset("paper-medium").unwrap_err().to_string();
    assert!(e.contains("paper-quick") && e.contains("paper-full"), "{e}");
}
