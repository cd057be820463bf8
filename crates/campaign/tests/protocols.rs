//! Protocol grids: an amplitude sweep plans one point per amplitude with its
//! oscillatory stage; steady-shear campaigns plan as without protocols; a
//! tiny sweep runs end to end, its protocol table holding each point's
//! summary and `oscillation.csv` numbers; a stopped sweep resumes to the
//! same table; an elastic solid's `G'` does not depend on the amplitude.

use rheodisk::config::{Drive, Stage};
use rheodisk_campaign::protocol_table::{self, PROTOCOL_TABLE_FILE, ProtocolRow};
use rheodisk_campaign::sweep::{self, Monitor};
use rheodisk_campaign::{Campaign, Plan, PlannedPoint, ProtocolPoint, presets};
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

fn data(name: &str) -> Campaign {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name);
    Campaign::from_ron(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn fresh_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

const SWEEP: &str = r#"(
    name: "amp",
    base: (potential: HarmonicAttractive(u: 2e-3, eps: 1.0), run: (blocks: 4)),
    protocols: [(phi: [0.82], n: [256], seeds: [1],
        protocol: Amplitude(omega: 0.006283185307179587, amplitudes: [1e-4, 1e-3, 1e-2, 0.1, 1.0]))],
)"#;

#[test]
fn an_amplitude_sweep_plans_one_oscillation_per_amplitude() {
    let plan = Plan::new(&Campaign::from_ron(SWEEP).unwrap()).unwrap();
    let points: Vec<&PlannedPoint> = plan.points().collect();
    assert_eq!(points.len(), 5);
    assert_eq!(plan.chains.len(), 5, "each protocol point is a chain");
    let omega = TAU / 1000.0;
    for (p, amplitude) in points.iter().zip([1e-4, 1e-3, 1e-2, 0.1, 1.0]) {
        assert_eq!(p.previous, None);
        assert_eq!(
            p.protocol,
            Some(ProtocolPoint::Oscillation {
                amplitude,
                omega,
                cycles: 4,
                samples_per_cycle: 64
            })
        );
        let c = &p.config;
        let [
            Stage {
                drive,
                strain: None,
                time: Some(time),
            },
        ] = c.stages[..]
        else {
            panic!("one stage of time: {:?}", c.stages);
        };
        assert_eq!(drive, Drive::Oscillatory { amplitude, omega });
        assert!((time - 4.0 * 1000.0).abs() < 1e-9, "{time}");
        assert_eq!((c.system.phi, c.system.n, c.seed), (0.82, 256, 1));
        // 64 samples a cycle on the clock of shear_rate, 4 cycles in steps.
        let per_cycle = 1000.0 / (c.steps_per_sample() as f64 * c.integrator.dt);
        assert!((per_cycle - 64.0).abs() < 2.0, "{per_cycle}");
        assert_eq!(c.schedule_steps(), 20_000);
        assert_eq!(p.steps(), 20_000);
        let sp = p.statepoint_json();
        assert_eq!(sp["chain"], serde_json::json!(p.id));
        assert_eq!(sp["protocol"]["oscillation"]["amplitude"], amplitude);
    }
    // Ids: readable, unique and the same on every planning.
    assert_eq!(
        points[0].id,
        "phi0.82_u0.002_N256_s1_osc_g1e-4_w0.006283185307179587_c4"
    );
    let again = Plan::new(&Campaign::from_ron(SWEEP).unwrap()).unwrap();
    let ids: Vec<&str> = plan.points().map(|p| p.id.as_str()).collect();
    let ids_again: Vec<&str> = again.points().map(|p| p.id.as_str()).collect();
    assert_eq!(ids, ids_again);
    let mut unique = ids.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), ids.len());
}

#[test]
fn steady_campaigns_plan_as_before_and_protocols_add_their_own_chains() {
    for (name, _) in presets::PRESETS
        .iter()
        .filter(|(n, _)| n.starts_with("paper"))
    {
        let c = presets::preset(name).unwrap();
        assert!(c.protocols.is_empty());
        assert!(!c.to_ron().contains("protocols"), "{name}");
        let plan = Plan::new(&c).unwrap();
        assert!(!plan.has_protocols());
        assert!(plan.points().all(|p| p.protocol.is_none()));
    }
    // A steady grid beside a protocol grid: the steady chains are those of
    // the steady grid alone; a point in two protocol grids runs once.
    let steady = "grids: [(phi: [0.82], u: [0.0], gammadot: [1e-2, 1e-3], n: [100])],";
    let alone = Plan::new(&Campaign::from_ron(&format!("({steady})")).unwrap()).unwrap();
    let mixed = Plan::new(
        &Campaign::from_ron(&format!(
            "({steady} protocols: [
                (phi: [0.82], n: [100], protocol: Amplitude(omega: 0.01, amplitudes: [1e-3, 1e-2])),
                (phi: [0.82], n: [100], protocol: Frequency(amplitude: 1e-2, omegas: [0.01, 0.02])),
            ])"
        ))
        .unwrap(),
    )
    .unwrap();
    assert_eq!(mixed.chains[..alone.chains.len()], alone.chains[..]);
    let protocol_points: Vec<&PlannedPoint> =
        mixed.points().filter(|p| p.protocol.is_some()).collect();
    assert_eq!(protocol_points.len(), 3, "(1e-2, 0.01) is in both grids");
}

#[test]
fn the_rheometer_preset_plans_its_sweeps() {
    let plan = Plan::new(&presets::preset("rheometer-quick").unwrap()).unwrap();
    let count = |name: &str| {
        plan.points()
            .filter(|p| p.protocol.is_some_and(|q| q.name() == name))
            .count()
    };
    // The frequency sweep's (1e-3, 2 pi / 1000) is also a point of the
    // amplitude sweep at u = 2e-3: it runs once.
    assert_eq!(count("oscillation"), 3 * 9 + 6 - 1);
    assert_eq!(count("creep"), 5);
    assert_eq!(count("startup"), 4);
    assert!(
        plan.points()
            .all(|p| p.point.n == 256 && p.point.phi == 0.82)
    );
    // The preset's comment: 41 points, 2.4e8 atom-steps of shear.
    assert_eq!(plan.points().count(), 41);
    let work = plan.work();
    assert!(
        (2.4e8..2.5e8).contains(&work),
        "rheometer-quick work {work:e}"
    );
}

/// Stops the sweep after `stop_after` points.
struct StopAfter {
    stop_after: usize,
    finished: AtomicUsize,
}

impl Monitor for StopAfter {
    fn protocol_point_finished(&self, _: &PlannedPoint, _: &ProtocolRow) {
        self.finished.fetch_add(1, Ordering::SeqCst);
    }
    fn keep_going(&self) -> bool {
        self.finished.load(Ordering::SeqCst) < self.stop_after
    }
}

fn without_wall_time(rows: Vec<ProtocolRow>) -> Vec<ProtocolRow> {
    rows.into_iter()
        .map(|r| ProtocolRow {
            wall_seconds: 0.0,
            ..r
        })
        .collect()
}

/// Mean of column `name` of `oscillation.csv` over the cycles after the first.
fn cycle_mean(dir: &Path, name: &str) -> f64 {
    let text = std::fs::read_to_string(dir.join("oscillation.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == name).unwrap();
    let v: Vec<f64> = lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .skip(1)
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn a_tiny_amplitude_sweep_runs_resumes_and_tables_its_moduli() {
    let plan = Plan::new(&data("tiny_oscillation.ron")).unwrap();
    assert_eq!(plan.points().count(), 3);
    let full = fresh_dir("protocol-full");
    let report = sweep::sweep(&plan, &full, 2, &()).unwrap();
    assert_eq!((report.total, report.ran(), report.fresh), (3, 3, 3));
    // The steady-shear table is there and empty; the protocol table has a
    // row per point, in plan order.
    assert!(
        rheodisk_campaign::table::read(&full.join("table.csv"))
            .unwrap()
            .is_empty()
    );
    let rows = protocol_table::read(&full.join(PROTOCOL_TABLE_FILE)).unwrap();
    let ids: Vec<&str> = rows.iter().map(|r| r.id.as_str()).collect();
    let planned: Vec<&str> = plan.points().map(|p| p.id.as_str()).collect();
    assert_eq!(ids, planned);
    for r in &rows {
        let dir = sweep::point_dir(&full, &r.id);
        let s: rheodisk::run::Summary =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        let o = s.stages[0].oscillation.unwrap();
        assert_eq!(o.cycles, 2);
        assert_eq!(r.protocol, "oscillation");
        assert_eq!(
            (r.amplitude, r.omega, r.cycles),
            (Some(o.amplitude), Some(o.omega), Some(3))
        );
        assert_eq!(r.storage, Some(o.storage.mean));
        assert_eq!(r.storage_err, Some(o.storage.err));
        assert_eq!(r.loss, Some(o.loss.mean));
        assert_eq!(r.loss_err, Some(o.loss.err));
        assert_eq!(r.i3_i1, Some(o.i3_i1.mean));
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
        assert!(
            close(r.storage.unwrap(), cycle_mean(&dir, "storage")),
            "{r:?}"
        );
        assert!(close(r.loss.unwrap(), cycle_mean(&dir, "loss")), "{r:?}");
        assert!(close(r.i3_i1.unwrap(), cycle_mean(&dir, "i3_i1")), "{r:?}");
        // No crossing in the linear regime of a solid.
        assert_eq!(r.yield_strain, None);
    }

    // The physics: a jammed repulsive packing is an elastic solid at these
    // amplitudes: G' the same at every amplitude, G'' much smaller.
    let gp: Vec<f64> = rows.iter().map(|r| r.storage.unwrap()).collect();
    let gpp: Vec<f64> = rows.iter().map(|r| r.loss.unwrap()).collect();
    eprintln!("G' = {gp:?}, G'' = {gpp:?}");
    assert!(gp[0] > 0.0);
    for k in 0..gp.len() {
        let spread = (gp[k] - gp[0]).abs() / gp[0];
        let err = 3.0 * (rows[k].storage_err.unwrap() + rows[0].storage_err.unwrap()) / gp[0];
        assert!(
            spread < 0.02_f64.max(err),
            "G'({}) = {} against G'({}) = {}",
            rows[k].amplitude.unwrap(),
            gp[k],
            rows[0].amplitude.unwrap(),
            gp[0]
        );
        assert!(
            gpp[k] > 0.0 && gpp[k] < 0.1 * gp[k],
            "G'' = {} G' = {}",
            gpp[k],
            gp[k]
        );
        let w = rows[k].work_over_dissipated.unwrap();
        assert!((w - 1.0).abs() < 0.05, "work / dissipated = {w}");
    }

    // Stopped after one point, then continued: the same table, the finished
    // point skipped.
    let stopped = fresh_dir("protocol-stopped");
    let stop = StopAfter {
        stop_after: 1,
        finished: AtomicUsize::new(0),
    };
    let report = sweep::sweep(&plan, &stopped, 1, &stop).unwrap();
    assert_eq!((report.ran(), report.pending), (1, 2));
    assert_eq!(
        protocol_table::read(&stopped.join(PROTOCOL_TABLE_FILE))
            .unwrap()
            .len(),
        1
    );
    let report = sweep::sweep(&plan, &stopped, 1, &()).unwrap();
    assert_eq!((report.ran(), report.skipped), (2, 1));
    assert_eq!(
        without_wall_time(protocol_table::read(&stopped.join(PROTOCOL_TABLE_FILE)).unwrap()),
        without_wall_time(rows)
    );
    // And a third sweep does nothing.
    let report = sweep::sweep(&plan, &stopped, 1, &()).unwrap();
    assert_eq!((report.ran(), report.skipped), (0, 3));
}

#[test]
fn creep_and_start_up_points_table_their_summaries_and_seed_averages() {
    let plan = Plan::new(&data("tiny_creep_startup.ron")).unwrap();
    assert_eq!(plan.points().count(), 2 + 3);
    let dir = fresh_dir("protocol-creep-startup");
    sweep::sweep(&plan, &dir, 2, &()).unwrap();
    let rows = protocol_table::read(&dir.join(PROTOCOL_TABLE_FILE)).unwrap();
    assert_eq!(rows.len(), 5);
    let mut peaks = Vec::new();
    for r in &rows {
        let s: rheodisk::run::Summary = serde_json::from_str(
            &std::fs::read_to_string(sweep::point_dir(&dir, &r.id).join("summary.json")).unwrap(),
        )
        .unwrap();
        let stage = &s.stages[0];
        match r.protocol.as_str() {
            "creep" => {
                let c = stage.creep.unwrap();
                assert_eq!(r.sigma0, Some(c.sigma0));
                assert_eq!(r.creep_strain, Some(c.strain));
                assert_eq!(r.compliance, c.compliance);
                assert_eq!(r.final_rate, Some(c.final_rate));
            }
            "startup" => {
                let o = stage.startup.unwrap();
                assert_eq!(r.gammadot, Some(1e-2));
                assert_eq!(r.peak_stress, Some(o.peak_stress));
                assert_eq!(r.strain_at_peak, Some(o.strain_at_peak));
                assert_eq!(r.seeds, Some(3));
                peaks.push(o.peak_stress);
            }
            other => panic!("unexpected protocol {other}"),
        }
    }
    let mean = peaks.iter().sum::<f64>() / 3.0;
    for r in rows.iter().filter(|r| r.protocol == "startup") {
        assert!((r.peak_stress_mean.unwrap() - mean).abs() <= 1e-14 * mean.abs());
        assert!(r.peak_stress_err.unwrap() > 0.0, "seeds differ");
    }
    // The small stress arrests, the large one flows.
    let creeps: Vec<&ProtocolRow> = rows.iter().filter(|r| r.protocol == "creep").collect();
    eprintln!(
        "creep final rates: {:?}",
        creeps.iter().map(|r| r.final_rate).collect::<Vec<_>>()
    );
    assert!(creeps[0].final_rate.unwrap().abs() < 1e-6);
    assert!(creeps[1].final_rate.unwrap() > 1e-5);
}

// Stress sweeps and creep recovery: a sweep plans one run per direction
// with its stages in order; a tiny sweep of a jammed attractive packing
// arrests at its smallest stress and flows at its largest both ways, its
// table's yield stresses bracketed by the stages' verdicts and its rows the
// run's summary; a creep's recovered strain is the time series' strain
// difference and an arrested creep recovers elastically, a flowing one
// little.

fn summary(dir: &Path, id: &str) -> rheodisk::run::Summary {
    let path = sweep::point_dir(dir, id).join("summary.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

const STRESS_SWEEP: &str = r#"(
    name: "sweep",
    base: (potential: HarmonicAttractive(u: 2e-3, eps: 1.0), box_inertia: Some(2.0),
           run: (blocks: 4)),
    grids: [(phi: [0.82], n: [64], gammadot: [1e-2])],
    protocols: [(phi: [0.82], n: [256], seeds: [1],
        protocol: StressSweep(stresses: [1e-3, 1e-4, 1e-2], time_per_step: 2000.0,
                              samples_per_step: 40))],
)"#;

#[test]
fn a_stress_sweep_plans_one_run_per_direction_with_its_stages_in_order() {
    let plan = Plan::new(&Campaign::from_ron(STRESS_SWEEP).unwrap()).unwrap();
    let sweeps: Vec<&PlannedPoint> = plan.points().filter(|p| p.protocol.is_some()).collect();
    assert_eq!(sweeps.len(), 2, "one run per direction");
    for (p, direction, order) in [
        (
            sweeps[0],
            rheodisk_campaign::Direction::Up,
            [1e-4, 1e-3, 1e-2],
        ),
        (
            sweeps[1],
            rheodisk_campaign::Direction::Down,
            [1e-2, 1e-3, 1e-4],
        ),
    ] {
        assert_eq!(p.previous, None, "each direction from a fresh packing");
        assert_eq!(
            p.protocol,
            Some(ProtocolPoint::StressSweep {
                direction,
                stresses: rheodisk_campaign::protocol::Stresses::new(&order),
                time_per_step: 2000.0,
                samples_per_step: 40,
                flow_threshold: 1e-6,
            })
        );
        let stages: Vec<Stage> = order
            .iter()
            .map(|&s| Stage {
                drive: Drive::Stress(s),
                strain: None,
                time: Some(2000.0),
            })
            .collect();
        assert_eq!(p.config.stages, stages);
        // 3 stages of 2000 / dt steps, 40 samples each.
        let c = &p.config;
        assert_eq!(p.steps(), 3 * (2000.0 / c.integrator.dt).round() as u64);
        let per_stage = 2000.0 / (c.steps_per_sample() as f64 * c.integrator.dt);
        assert!((per_stage - 40.0).abs() < 1.0, "{per_stage}");
        assert_eq!(p.statepoint_json()["chain"], serde_json::json!(p.id));
    }
    assert_eq!(
        sweeps[0].id,
        "phi0.82_u0.002_N256_s1_sweep_up_sig1e-4to0.01_k3_t2000"
    );
    assert_eq!(
        sweeps[1].id,
        "phi0.82_u0.002_N256_s1_sweep_down_sig1e-4to0.01_k3_t2000"
    );
    // The same ids on every planning; the steady-shear grid as without it.
    let again = Plan::new(&Campaign::from_ron(STRESS_SWEEP).unwrap()).unwrap();
    let ids = |p: &Plan| p.points().map(|q| q.id.clone()).collect::<Vec<_>>();
    assert_eq!(ids(&plan), ids(&again));
    let steady = Campaign::from_ron(
        r#"(base: (potential: HarmonicAttractive(u: 2e-3, eps: 1.0), box_inertia: Some(2.0),
                   run: (blocks: 4)),
            grids: [(phi: [0.82], n: [64], gammadot: [1e-2])])"#,
    )
    .unwrap();
    let steady = Plan::new(&steady).unwrap();
    assert_eq!(plan.chains[..1], steady.chains[..]);
    // A creep without recovery plans exactly one stage, with it two.
    let creep = |recovery: &str| {
        let c = Campaign::from_ron(&format!(
            r#"(base: (box_inertia: Some(2.0), run: (blocks: 2)),
                protocols: [(n: [64], protocol: Creep(stresses: [1e-3], time: 1000.0,
                                                      samples: 50{recovery}))])"#
        ))
        .unwrap();
        Plan::new(&c).unwrap().points().next().unwrap().clone()
    };
    let plain = creep("");
    assert_eq!(plain.config.stages.len(), 1);
    assert!(plain.id.ends_with("_creep_sig0.001_t1000"), "{}", plain.id);
    let recovered = creep(", recovery: Some(500.0)");
    assert!(recovered.id.ends_with("_creep_sig0.001_t1000_r500"));
    assert_eq!(
        recovered.config.stages,
        vec![
            Stage {
                drive: Drive::Stress(1e-3),
                strain: None,
                time: Some(1000.0)
            },
            Stage {
                drive: Drive::Stress(0.0),
                strain: None,
                time: Some(500.0)
            },
        ]
    );
}

#[test]
fn a_tiny_stress_sweep_and_creep_recovery_run_and_table_their_stages() {
    let plan = Plan::new(&data("tiny_sweep_recovery.ron")).unwrap();
    assert_eq!(plan.points().count(), 2 + 3);
    let dir = fresh_dir("protocol-sweep-recovery");
    sweep::sweep(&plan, &dir, 2, &()).unwrap();
    let rows = protocol_table::read(&dir.join(PROTOCOL_TABLE_FILE)).unwrap();
    let sweeps: Vec<&ProtocolRow> = rows
        .iter()
        .filter(|r| r.protocol == "stress_sweep")
        .collect();
    assert_eq!(sweeps.len(), 2 * 3, "a row a stage");
    for direction in ["up", "down"] {
        let of: Vec<&&ProtocolRow> = sweeps
            .iter()
            .filter(|r| r.direction.as_deref() == Some(direction))
            .collect();
        let s = summary(&dir, &of[0].id);
        assert_eq!(s.stages.len(), 3);
        // The rows are the run's stages, in the order they ran.
        for (r, st) in of.iter().zip(&s.stages) {
            let c = st.creep.unwrap();
            assert_eq!(r.stage, Some(st.index));
            assert_eq!(r.sigma0, st.sigma0);
            assert_eq!(r.creep_rate, Some(c.rate));
            assert_eq!(r.creep_strain, Some(c.strain));
            assert_eq!(r.sigma, st.sigma);
            assert_eq!(r.flows, Some(c.rate.abs() > 1e-6));
        }
        let sigma: Vec<f64> = of.iter().map(|r| r.sigma0.unwrap()).collect();
        let expected = if direction == "up" {
            [1e-5, 1e-3, 5e-2]
        } else {
            [5e-2, 1e-3, 1e-5]
        };
        assert_eq!(sigma, expected);
        eprintln!(
            "{direction}: rates {:?}, yield {:?}, arrest {:?}",
            of.iter().map(|r| r.creep_rate).collect::<Vec<_>>(),
            of[0].yield_stress,
            of[0].arrest_stress
        );
        // The smallest stress arrests, the largest flows.
        let at = |x: f64| of.iter().find(|r| r.sigma0 == Some(x)).unwrap();
        assert_eq!(at(1e-5).flows, Some(false), "{direction}");
        assert_eq!(at(5e-2).flows, Some(true), "{direction}");
        // The yield stress flows, its bracket arrests, and they are
        // neighbours in stress.
        let y = of[0].yield_stress.expect("a yield stress");
        let a = of[0].arrest_stress.expect("an arrest below it");
        assert!(of.iter().all(|r| r.yield_stress == Some(y)));
        assert!(a < y);
        assert_eq!(at(y).flows, Some(true));
        assert_eq!(at(a).flows, Some(false));
        let mut sorted = sigma.clone();
        sorted.sort_by(f64::total_cmp);
        let k = sorted.iter().position(|&x| x == y).unwrap();
        assert_eq!(sorted[k - 1], a);
        if direction == "up" {
            // Static: every stage from it on flows.
            assert!(
                of.iter()
                    .filter(|r| r.sigma0.unwrap() >= y)
                    .all(|r| r.flows == Some(true))
            );
        } else {
            // Dynamic: every stage before the first arrest flows.
            assert!(
                of.iter()
                    .filter(|r| r.sigma0.unwrap() > a)
                    .all(|r| r.flows == Some(true))
            );
        }
    }
    // Creep recovery: the recovered strain is the strain difference of the
    // time series between the ends of the creep and of the recovery.
    let creeps: Vec<&ProtocolRow> = rows.iter().filter(|r| r.protocol == "creep").collect();
    assert_eq!(creeps.len(), 3);
    for r in &creeps {
        assert_eq!(r.recovery, Some(2000.0));
        let s = summary(&dir, &r.id);
        let samples =
            std::fs::read_to_string(sweep::point_dir(&dir, &r.id).join("timeseries.csv")).unwrap();
        let (end_creep, end_recovery) = strain_at_stage_ends(&samples);
        let recovered = r.recovered_strain.unwrap();
        assert!(
            (recovered - (end_creep - end_recovery)).abs() <= 1e-12 * end_creep.abs().max(1e-12),
            "{recovered} vs {end_creep} - {end_recovery}"
        );
        assert_eq!(r.creep_strain, Some(s.stages[0].creep.unwrap().strain));
        let fraction = r.recoverable_fraction.unwrap();
        assert_eq!(fraction, recovered / r.creep_strain.unwrap());
        eprintln!(
            "creep sigma0 {:?}: strain {:?}, recovered {recovered}, fraction {fraction}",
            r.sigma0, r.creep_strain
        );
    }
    let at = |x: f64| *creeps.iter().find(|r| r.sigma0 == Some(x)).unwrap();
    let (small, arrested, flowing) = (at(5e-4), at(1e-3), at(5e-2));
    assert!(small.final_rate.unwrap().abs() < 1e-6);
    assert!(arrested.final_rate.unwrap().abs() < 1e-6);
    assert!(flowing.final_rate.unwrap() > 1e-5);
    // An arrested creep recovers elastically: the strain it gives back is
    // sigma_0 / G, proportional to sigma_0. (Its creep strain also holds
    // the relaxation of the packing's residual shear stress, so the
    // fraction is near 1 only for sigma_0 well above that stress.)
    let ratio = arrested.recovered_strain.unwrap() / small.recovered_strain.unwrap();
    assert!(small.recovered_strain.unwrap() > 0.0);
    assert!((ratio - 2.0).abs() < 0.3, "elastic recovery ratio {ratio}");
    // A flowing creep recovers little of its strain.
    assert!(
        flowing.recoverable_fraction.unwrap().abs() < 0.1,
        "a flowing creep recovers little"
    );
}

/// The strain of the last sample of stage 0 and of the last sample of the
/// run, from `timeseries.csv` (its `stage` and `strain` columns).
fn strain_at_stage_ends(csv: &str) -> (f64, f64) {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|&h| h == name).unwrap();
    let (stage, strain) = (col("stage"), col("strain"));
    let mut end_creep = f64::NAN;
    let mut last = f64::NAN;
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let g: f64 = f[strain].parse().unwrap();
        if f[stage] == "0" {
            end_creep = g;
        }
        last = g;
    }
    (end_creep, last)
}
