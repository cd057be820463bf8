//! Criterion benchmarks of the engine: the pair kernel (over the list's
//! active pairs), the neighbour-list build (cell search and refresh), the
//! refresh of the active pairs alone and the whole step, for N = 1e3, 1e4,
//! 1e5 at phi = 0.82 and 0.90, u = 2e-4, gammadot = 1e-4, dt = 0.1, the
//! default skins. Inputs are seeded and prepared (FIRE relaxation, a short
//! sheared warm-up) outside the timing.
//!
//! `cargo bench --bench engine`; `RHEODISK_BENCH_MAX_N=10000` skips N = 1e5.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rheodisk::integrate::{Integrator, State, fire};
use rheodisk::neighbour::DEFAULT_SKIN;
use rheodisk::{
    Boundary, FireParams, HarmonicAttractive, LeesEdwards, OverlapDamping, Packing, PairPotential,
    Scheme,
};
use std::hint::black_box;

type Engine = Integrator<HarmonicAttractive, OverlapDamping, LeesEdwards>;

fn prepared(n: usize, phi: f64, scheme: Scheme) -> Engine {
    let packing = Packing::bidisperse(n, 1.4).phi(phi).seed(7);
    let mut particles = packing.generate();
    let (lx, ly) = packing.box_lengths();
    let boundary = LeesEdwards::new(lx, ly, 1e-4).unwrap();
    let pot = HarmonicAttractive::new(2e-4).unwrap();
    let params = FireParams {
        force_tolerance: 1e-4,
        max_steps: 500,
        dt: 0.05,
    };
    fire::minimise(&mut particles, &boundary, &pot, params).unwrap();
    let state = State {
        particles,
        force: Vec::new(),
        boundary,
        drive: Default::default(),
        step: 0,
        time: 0.0,
        ledger: None,
    };
    let mut engine = Integrator::new(
        pot,
        OverlapDamping { b: 2.0 },
        scheme,
        0.1,
        DEFAULT_SKIN,
        state,
    )
    .unwrap();
    for _ in 0..200 {
        engine.step(false).unwrap();
    }
    engine
}

/// Steps per timed iteration of the whole-step benchmarks.
const STEPS_PER_ITER: usize = 10;

fn sizes() -> Vec<usize> {
    let max: usize = std::env::var("RHEODISK_BENCH_MAX_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000);
    [1_000, 10_000, 100_000]
        .into_iter()
        .filter(|&n| n <= max)
        .collect()
}

fn bench(c: &mut Criterion) {
    for phi in [0.82, 0.90] {
        let mut kernel = c.benchmark_group(format!("pair_kernel/phi={phi}"));
        for n in sizes() {
            let mut engine = prepared(n, phi, Scheme::VelocityVerlet);
            // The pairs the pass evaluates: the list's active pairs.
            let pairs = engine.neighbour_list().active_len() as u64;
            kernel.throughput(Throughput::Elements(pairs));
            kernel.bench_function(BenchmarkId::from_parameter(n), |b| {
                b.iter(|| {
                    engine.recompute_forces();
                    black_box(&engine.state().force);
                })
            });
        }
        kernel.finish();

        let mut rebuild = c.benchmark_group(format!("neighbour_build/phi={phi}"));
        for n in sizes() {
            let engine = prepared(n, phi, Scheme::ImplicitDamping);
            let s = engine.state();
            let pot = *engine.potential();
            let mut list = engine.neighbour_list().clone();
            rebuild.throughput(Throughput::Elements(n as u64));
            rebuild.bench_function(BenchmarkId::from_parameter(n), |b| {
                b.iter(|| {
                    list.build(&s.particles.pos, &s.particles.diameter, &s.boundary, |d| {
                        pot.range(d)
                    })
                    .unwrap();
                    black_box(list.len());
                })
            });
        }
        rebuild.finish();

        // The refresh of the active pairs from the candidates of the
        // engine's list.
        let mut refresh = c.benchmark_group(format!("neighbour_refresh/phi={phi}"));
        for n in sizes() {
            let engine = prepared(n, phi, Scheme::ImplicitDamping);
            let s = engine.state();
            let pot = *engine.potential();
            let mut list = engine.neighbour_list().clone();
            refresh.throughput(Throughput::Elements(n as u64));
            refresh.bench_function(BenchmarkId::from_parameter(n), |b| {
                b.iter(|| {
                    list.refresh(&s.particles.pos, &s.particles.diameter, &s.boundary, |d| {
                        pot.range(d)
                    });
                    black_box(list.active_len());
                })
            });
        }
        refresh.finish();

        // One thread, and all cores: batches of STEPS_PER_ITER steps (the
        // team of threads lives for one batch, as in a run between samples).
        let all = std::thread::available_parallelism().map_or(1, |n| n.get());
        let mut team_sizes = vec![1];
        if all > 1 {
            team_sizes.push(all);
        }
        for scheme in Scheme::ALL {
            for &threads in &team_sizes {
                let mut step =
                    c.benchmark_group(format!("step/{scheme:?}/phi={phi}/threads={threads}"));
                for n in sizes() {
                    let mut engine = prepared(n, phi, scheme).with_threads(threads).unwrap();
                    step.throughput(Throughput::Elements((n * STEPS_PER_ITER) as u64));
                    step.bench_function(BenchmarkId::from_parameter(n), |b| {
                        b.iter(|| engine.run(STEPS_PER_ITER as u64, false).unwrap());
                    });
                    black_box(engine.state().boundary.strain());
                }
                step.finish();
            }
        }
    }
}

criterion_group! {
    name = benches;
    // No plots: the workspace's plotters is built with ab_glyph (for the
    // figures), under which criterion's plotting finds no font and panics.
    config = Criterion::default()
        .sample_size(10)
        .measurement_time(std::time::Duration::from_secs(3))
        .without_plots();
    targets = bench
}
criterion_main!(benches);
