//! The energy balance of the default scheme (`ImplicitDamping`) at slow
//! rates and large timesteps: the closed balance
//! `(int P dt - [E(T) - E(0)]) / int D dt = 1 - gap` from every-step
//! samples (the estimator of tests/energy_balance.rs), at gammadot = 1e-4
//! and 1e-5.
//! The gap is the scheme's own discretisation error, second order in dt
//! (plus, at small dt and the slowest rates, the solve tolerance's share);
//! it is what keeps slow campaign tiers at dt = 0.2 (docs/timestep.md).
//!
//! `cargo test --release -p rheodisk --test main -- timestep_balance:: --ignored --nocapture`
//! prints the table of docs/timestep.md (several state points, dt 0.05 to
//! 0.4); the test that always runs checks the state point where the gap is
//! largest.

use rheodisk::{FireParams, HarmonicAttractive, OverlapDamping, Packing, Sample, Simulation};

const N: usize = 400;
const B: f64 = 2.0;
const BLOCKS: usize = 16;
/// A steady state at gammadot = 1e-4: a relaxed random packing sheared
/// with the default scheme at dt = 0.2 through `transient` strain.
fn steady_state(phi: f64, u: f64, seed: u64, transient: f64) -> serde_json::Value {
    let mut sim = Simulation::builder()
        .packing(Packing::bidisperse(N, 1.4).phi(phi).seed(seed))
        .potential(HarmonicAttractive::new(u).unwrap())
        .damping(OverlapDamping { b: B })
        .shear_rate(1e-4)
        .dt(0.2)
        .relax(Some(FireParams {
            force_tolerance: 1e-6,
            max_steps: 20_000,
            dt: 0.05,
        }))
        .build()
        .unwrap();
    sim.run_for_strain(transient).unwrap();
    sim.dynamics().state_json()
}

/// `state` sheared on at `rate` (dt = 0.2) through `strain`.
fn slowed(state: &serde_json::Value, u: f64, rate: f64, strain: f64) -> serde_json::Value {
    let mut sim = Simulation::builder()
        .potential(HarmonicAttractive::new(u).unwrap())
        .damping(OverlapDamping { b: B })
        .shear_rate(rate)
        .dt(0.2)
        .state(state.clone())
        .build()
        .unwrap();
    sim.run_for_strain(strain).unwrap();
    sim.dynamics().state_json()
}

/// The closed balance of one window and its block error.
#[derive(Debug, Clone, Copy)]
struct Closed {
    value: f64,
    err: f64,
}

/// Runs `strain` from `state` at `rate` and `dt`, sampling every step.
fn closed_balance(state: &serde_json::Value, u: f64, rate: f64, dt: f64, strain: f64) -> Closed {
    let mut sim = Simulation::builder()
        .potential(HarmonicAttractive::new(u).unwrap())
        .damping(OverlapDamping { b: B })
        .shear_rate(rate)
        .dt(dt)
        .sample_every_steps(1)
        .state(state.clone())
        .build()
        .unwrap();
    let steps = (strain / (rate * dt)).round() as u64;
    let mut series: Vec<[f64; 3]> = Vec::with_capacity(steps as usize);
    sim.advance(steps, &mut |snap| {
        let s = Sample::from_snapshot(snap);
        series.push([
            s.power_in,
            s.dissipation,
            (s.energy_potential + s.energy_kinetic) * N as f64,
        ]);
    })
    .unwrap();
    // Trapezoidal integrals over [lo, hi]; blocks share their end points.
    let closed = |lo: usize, hi: usize| {
        let (mut ip, mut id) = (0.0, 0.0);
        for k in lo + 1..=hi {
            ip += 0.5 * dt * (series[k][0] + series[k - 1][0]);
            id += 0.5 * dt * (series[k][1] + series[k - 1][1]);
        }
        (ip - (series[hi][2] - series[lo][2])) / id
    };
    let len = (series.len() - 1) / BLOCKS;
    let per: Vec<f64> = (0..BLOCKS)
        .map(|b| closed(b * len, (b + 1) * len))
        .collect();
    let mean = per.iter().sum::<f64>() / BLOCKS as f64;
    let var = per.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (BLOCKS - 1) as f64;
    Closed {
        value: closed(0, BLOCKS * len),
        err: (var / BLOCKS as f64).sqrt(),
    }
}

/// Why slow tiers keep dt = 0.2: at phi = 0.82, u = 0 (repulsive, below
/// jamming, the dissipation in short collisions) and gammadot = 1e-4 the gap
/// is within 2 % at dt = 0.2 and past it from dt = 0.3, growing as dt^2
/// (measured, N = 400, seed 1, strain 0.4 after 0.6: -1.07 %, -2.54 % and
/// -4.62 % at dt 0.2, 0.3 and 0.4; docs/timestep.md).
#[test]
fn closed_balance_at_slow_rate_leaves_2_percent_past_dt_0_2() {
    let state = steady_state(0.82, 0.0, 1, 0.6);
    let gap = |dt: f64| {
        let c = closed_balance(&state, 0.0, 1e-4, dt, 0.4);
        eprintln!(
            "dt {dt}: closed balance {:.4} +- {:.4}, gap {:+.4}",
            c.value,
            c.err,
            1.0 - c.value
        );
        (1.0 - c.value, c.err)
    };
    let (g2, e2) = gap(0.2);
    let (g3, e3) = gap(0.3);
    let (g4, e4) = gap(0.4);
    // The scheme dissipates too little (closed balance above 1).
    for (dt, g, e) in [(0.2, g2, e2), (0.3, g3, e3), (0.4, g4, e4)] {
        assert!(g < 0.0, "dt {dt}: gap {g:+.4} +- {e:.4} has the wrong sign");
    }
    // Within 2 % (three block errors inside) at the default dt = 0.2 ...
    assert!(
        g2.abs() + 3.0 * e2 <= 0.02,
        "dt 0.2: gap {g2:+.4} +- {e2:.4}"
    );
    // ... and outside it (three block errors outside) at 0.3 and 0.4.
    assert!(
        g3.abs() - 3.0 * e3 > 0.02,
        "dt 0.3: gap {g3:+.4} +- {e3:.4}"
    );
    assert!(
        g4.abs() - 3.0 * e4 > 0.02,
        "dt 0.4: gap {g4:+.4} +- {e4:.4}"
    );
    // Second order: (0.3 / 0.2)^2 = 2.25 and (0.4 / 0.2)^2 = 4, within 25 %.
    for (r, want) in [(g3 / g2, 2.25), (g4 / g2, 4.0)] {
        assert!(
            (r / want - 1.0).abs() < 0.25,
            "gap ratio {r:.2}, second order gives {want}"
        );
    }
}

/// The table of docs/timestep.md: the closed balance at several state
/// points, dt = 0.05 to 0.4, at gammadot = 1e-4 (window strain 0.4 after
/// 0.6) and 1e-5 (window 0.1 after 0.6 at 1e-4 and 0.05 at 1e-5).
#[test]
#[ignore = "a measurement (several CPU minutes): run with --ignored --nocapture"]
fn closed_balance_table_at_slow_rates() {
    let points = [
        (0.75, 2e-3),
        (0.82, 0.0),
        (0.82, 2e-4),
        (0.82, 2e-2),
        (0.86, 2e-3),
        (0.90, 2e-2),
    ];
    let dts = [0.05, 0.1, 0.2, 0.3, 0.4];
    eprintln!("| gammadot | phi | u | gap at dt 0.05 | 0.1 | 0.2 | 0.3 | 0.4 |");
    eprintln!("|---|---|---|---|---|---|---|---|");
    for (phi, u) in points {
        let state = steady_state(phi, u, 1, 0.6);
        for (rate, state, strain) in [
            (1e-4, state.clone(), 0.4),
            (1e-5, slowed(&state, u, 1e-5, 0.05), 0.1),
        ] {
            let cells: Vec<String> = dts
                .iter()
                .map(|&dt| {
                    let c = closed_balance(&state, u, rate, dt, strain);
                    assert!(c.value.is_finite());
                    format!("{:+.2} +- {:.2} %", 100.0 * (1.0 - c.value), 100.0 * c.err)
                })
                .collect();
            eprintln!("| {rate:e} | {phi} | {u} | {} |", cells.join(" | "));
        }
    }
}
