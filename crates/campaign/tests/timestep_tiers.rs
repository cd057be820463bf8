//! A strain tier's `dt`: what a point's run file gets, the default that keeps
//! every campaign without it as it was, the round trip through RON, and the
//! errors for a timestep that cannot run.

use rheodisk::RunConfig;
use rheodisk_campaign::{Campaign, CampaignError, Plan, PlannedPoint};

/// Two tiers, neither with a `dt`, as every campaign file before tiers had
/// one.
const WITHOUT_DT: &str = r#"(
    name: "tiers",
    base: (integrator: (dt: 0.1), run: (sample_every: 0.01, blocks: 8)),
    grids: [(phi: [0.82], u: [0.0, 2e-3], gammadot: [1e-2, 1e-3, 1e-4, 1e-5], n: [200], seeds: [1, 2])],
    strain: [
        (min_rate: 1e-3, strain: 4.0, transient: 2.0, chained_transient: 1.0),
        (min_rate: 0.0, strain: 2.0, transient: 1.0, chained_transient: 0.5),
    ],
)"#;

fn with_tier_dts(fast: &str, slow: &str) -> String {
    WITHOUT_DT
        .replace(
            "chained_transient: 1.0)",
            &format!("chained_transient: 1.0{fast})"),
        )
        .replace(
            "chained_transient: 0.5)",
            &format!("chained_transient: 0.5{slow})"),
        )
}

/// The point's steps cover its strain at timestep `dt`: `strain / (gammadot
/// dt)`, rounded to whole samples.
fn assert_runs_its_strain_at(p: &PlannedPoint, dt: f64) {
    let run = p.steps() as f64 * p.point.gammadot * dt;
    let sample = p.config.steps_per_sample() as f64 * p.point.gammadot * dt;
    assert!(
        (run - p.config.run.strain).abs() <= 0.5 * sample + 1e-9,
        "{}: {} steps at dt {dt} run strain {run}, not {}",
        p.id,
        p.steps(),
        p.config.run.strain
    );
}

fn plan(text: &str) -> Result<Plan, CampaignError> {
    Campaign::from_ron(text).and_then(|c| Plan::new(&c))
}

#[test]
fn a_tier_without_dt_gives_every_point_the_base_dt_and_the_same_run_file() {
    let old = plan(WITHOUT_DT).unwrap();
    assert!(old.campaign.strain.iter().all(|t| t.dt.is_none()));
    assert_eq!(old.points().count(), 16);
    for p in old.points() {
        assert_eq!(p.config.integrator.dt, 0.1, "{}", p.id);
        assert_runs_its_strain_at(p, 0.1);
    }
    // Writing the base dt into every tier changes no point's run file.
    let explicit = plan(&with_tier_dts(", dt: 0.1", ", dt: 0.1")).unwrap();
    let a: Vec<(&str, &RunConfig)> = old.points().map(|p| (p.id.as_str(), &p.config)).collect();
    let b: Vec<(&str, &RunConfig)> = explicit
        .points()
        .map(|p| (p.id.as_str(), &p.config))
        .collect();
    assert_eq!(a, b);
    // The default budget (no `strain` list at all) takes the base dt too.
    let default_tiers =
        plan("(base: (integrator: (dt: 0.15)), grids: [(gammadot: [1e-3])])").unwrap();
    assert!(default_tiers.campaign.strain[0].dt.is_none());
    assert!(
        default_tiers
            .points()
            .all(|p| p.config.integrator.dt == 0.15)
    );
}

#[test]
fn a_campaign_without_tier_dts_is_written_out_as_before() {
    // The campaign folder's campaign.ron is `to_ron()`: a tier without a dt
    // writes no `dt` field, so the file of an existing campaign is unchanged.
    let c = Campaign::from_ron(WITHOUT_DT).unwrap();
    let text = c.to_ron();
    let tiers = &text[text.find("strain: [").unwrap()..];
    assert!(!tiers.contains("dt"), "{tiers}");
    assert_eq!(Campaign::from_ron(&text).unwrap(), c);
}

#[test]
fn a_tier_dt_round_trips_through_ron() {
    let c = Campaign::from_ron(&with_tier_dts("", ", dt: 0.3")).unwrap();
    assert_eq!(c.strain[0].dt, None);
    assert_eq!(c.strain[1].dt, Some(0.3));
    let text = c.to_ron();
    let back = Campaign::from_ron(&text).unwrap();
    assert_eq!(back, c);
    assert_eq!(back.strain[1].dt, Some(0.3));
    // `Some(..)` is accepted as well as the bare value.
    let some = Campaign::from_ron(&with_tier_dts("", ", dt: Some(0.3)")).unwrap();
    assert_eq!(some, c);
}

#[test]
fn a_tier_dt_is_what_the_points_of_its_rates_run_with() {
    let p = plan(&with_tier_dts(", dt: 0.2", ", dt: 0.35")).unwrap();
    for q in p.points() {
        let dt = if q.point.gammadot >= 1e-3 { 0.2 } else { 0.35 };
        assert_eq!(q.config.integrator.dt, dt, "{}", q.id);
        // The step count follows the tier's dt.
        assert_runs_its_strain_at(q, dt);
    }
    // A tier's dt changes nothing else in a point's run file.
    let base = plan(WITHOUT_DT).unwrap();
    for (a, b) in base.points().zip(p.points()) {
        let mut b = b.config.clone();
        b.integrator.dt = a.config.integrator.dt;
        assert_eq!(a.config, b);
    }
    // The work of the plan drops with the larger slow-tier dt: 1e-4 and
    // 1e-5 points run 0.1 / 0.35 of the steps they ran at dt 0.1.
    let slow = |plan: &Plan| -> u64 {
        plan.points()
            .filter(|q| q.point.gammadot < 1e-3)
            .map(|q| q.steps())
            .sum()
    };
    let ratio = slow(&p) as f64 / slow(&base) as f64;
    assert!((ratio - 0.1 / 0.35).abs() < 1e-3, "{ratio}");
}

#[test]
fn a_tier_dt_that_cannot_run_is_a_clear_error() {
    let limit = RunConfig::default().dt_limit();
    assert!((limit - 2.0 / 24f64.sqrt()).abs() < 1e-12);
    for (dt, value) in [
        ("0.0", "0"),
        ("-0.1", "-0.1"),
        ("0.5", "0.5"),
        ("inf", "inf"),
    ] {
        let err = plan(&with_tier_dts("", &format!(", dt: {dt}")))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(&format!(
                "strain[1].dt = {value}: allowed is 0 < dt <= 0.4082"
            )),
            "dt {dt}: {err}"
        );
        assert!(err.contains("base.integrator.dt = 0.1"), "dt {dt}: {err}");
    }
    // Just inside the limit is accepted.
    let inside = plan(&with_tier_dts("", ", dt: 0.408")).unwrap();
    assert!(inside.points().any(|p| p.config.integrator.dt == 0.408));
    // NaN (built directly: RON writes it as `NaN`).
    let mut c = Campaign::from_ron(WITHOUT_DT).unwrap();
    c.strain[0].dt = Some(f64::NAN);
    let err = Plan::new(&c).unwrap_err().to_string();
    assert!(
        err.contains("strain[0].dt = NaN: allowed is 0 < dt <="),
        "{err}"
    );
    // The explicit damping of VelocityVerlet has its own, lower limit.
    let verlet = WITHOUT_DT.replace("(dt: 0.1)", "(dt: 0.02, scheme: VelocityVerlet)");
    let verlet = verlet.replace(
        "chained_transient: 0.5)",
        "chained_transient: 0.5, dt: 0.2)",
    );
    let err = plan(&verlet).unwrap_err().to_string();
    assert!(
        err.contains("strain[1].dt = 0.2: allowed is 0 < dt <= 0.1250 with base.integrator.scheme VelocityVerlet"),
        "{err}"
    );
}
