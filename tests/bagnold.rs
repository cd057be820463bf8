//! Bagnold scaling of the repulsive system below jamming (PHYSICS.md,
//! "Analysis"): at u = 0, phi = 0.80 (below phi_J ~ 0.843), N = 1000, the
//! steady shear stress follows `sigma = eta gammadot^2`, so its log-slope
//! between gammadot = 3e-4 and 3e-3 is 2.
//!
//! Scheme: `Scheme::VelocityVerlet` at the default dt = 0.1, because the
//! low rate needs 3.7e5 steps of N = 1000 and the implicit scheme costs
//! about 3 times as much per step. The choice does not bias the slope: with
//! harmonic contacts and linear damping the restitution of a collision does
//! not depend on the impact speed, so a timestep error changes `eta` by the
//! same factor at both rates (checked with windows of strain 8: VV at
//! dt = 0.1 and 0.2, and the implicit scheme at dt = 0.2, gave slopes
//! 1.982, 2.001 and 1.958, each +- 0.017).
//!
//! Protocol: FIRE-relaxed random packing (seed 5), sheared at 3e-3 through a
//! transient of strain 2; from that state, in two threads, 3e-3 for a
//! window of strain 20 and 3e-4 for a transient of 1 and a window of 10
//! (the rate step relaxes within strain ~0.3). Samples every strain 0.01,
//! errors from 10 blocks.
//!
//! Measured (this protocol): sigma(3e-3) = 1.540e-4 +- 1.5 %,
//! sigma(3e-4) = 1.613e-6 +- 1.1 %, slope 1.980 +- 0.008; the kinetic
//! energy per disk scales with slope 1.97 +- 0.03. The stress is
//! collisional: the conservative pair part is 96-97 % of it, the kinetic
//! part 0.2-0.3 %, the dissipative part 2-4 %. A longer survey with the same protocol
//! (windows of 12-30 strain) gave local slopes 1.98 over [3e-4, 1e-3], 2.005
//! over [1e-3, 3e-3] and 1.68 over [3e-3, 1e-2]: above 3e-3 the softness of
//! the disks bends the flow curve, as the issue says.

use rheodisk::observe::{Estimate, block_average};
use rheodisk::{
    FireParams, HarmonicAttractive, OverlapDamping, Packing, Sample, Scheme, Simulation,
};

const N: usize = 1000;
const PHI: f64 = 0.80;
const DT: f64 = 0.1;
const BLOCKS: usize = 10;
const SAMPLE_EVERY: f64 = 0.01;

fn builder(rate: f64) -> rheodisk::SimulationBuilder<HarmonicAttractive, OverlapDamping> {
    Simulation::builder()
        .potential(HarmonicAttractive::new(0.0).unwrap())
        .damping(OverlapDamping { b: 2.0 })
        .shear_rate(rate)
        .dt(DT)
        .scheme(Scheme::VelocityVerlet)
        .sample_every_steps(((SAMPLE_EVERY / (rate * DT)).round() as u64).max(1))
}

/// Steady-state means at `rate`, starting from `state`: a transient, then a
/// window, both in strain.
struct Steady {
    rate: f64,
    sigma: Estimate,
    energy_kinetic: Estimate,
    parts: [f64; 3],
    z: f64,
}

fn steady(state: &serde_json::Value, rate: f64, transient: f64, window: f64) -> Steady {
    let mut sim = builder(rate).state(state.clone()).build().unwrap();
    sim.run_for_strain(transient).unwrap();
    let steps = rheodisk::config::steps_for(window, rate, DT);
    let mut samples = Vec::new();
    sim.advance(steps, &mut |s| samples.push(Sample::from_snapshot(s)))
        .unwrap();
    let est = |f: fn(&Sample) -> f64| {
        let v: Vec<f64> = samples.iter().map(f).collect();
        block_average(&v, BLOCKS).unwrap()
    };
    let out = Steady {
        rate,
        sigma: est(|s| s.sigma),
        energy_kinetic: est(|s| s.energy_kinetic),
        parts: [
            est(|s| s.sigma_kinetic).mean,
            est(|s| s.sigma_conservative).mean,
            est(|s| s.sigma_dissipative).mean,
        ],
        z: est(|s| s.z).mean,
    };
    eprintln!(
        "gammadot {rate:e}: sigma {:.4e} +- {:.2e} (kinetic {:.3e}, conservative {:.3e}, dissipative {:.3e}), e_kin {:.3e} +- {:.1e}, z {:.3}, {} samples",
        out.sigma.mean,
        out.sigma.err,
        out.parts[0],
        out.parts[1],
        out.parts[2],
        out.energy_kinetic.mean,
        out.energy_kinetic.err,
        out.z,
        out.sigma.samples
    );
    out
}

/// Log-slope between two estimates at two rates, with the propagated error
/// `sqrt((e1/s1)^2 + (e2/s2)^2) / ln(r2/r1)` (independent runs).
fn log_slope(low: (f64, Estimate), high: (f64, Estimate)) -> (f64, f64) {
    let ((r1, e1), (r2, e2)) = (low, high);
    let span = (r2 / r1).ln();
    let slope = (e2.mean / e1.mean).ln() / span;
    let err = ((e1.err / e1.mean).powi(2) + (e2.err / e2.mean).powi(2)).sqrt() / span;
    (slope, err)
}

/// Systematic allowance on the slope, on top of 3 standard errors. Within
/// [3e-4, 3e-3] the softness bending measured by the survey above is below
/// 0.02 (local slope 2.005 +- 0.012 over [1e-3, 3e-3]); what schemes and
/// timesteps leave between the rates is of the same order (the three
/// slopes quoted above spread by 0.04, within their combined errors of
/// 0.024). 0.03 covers both without hiding a real departure.
const SYSTEMATIC: f64 = 0.03;

/// The statistical error of the slope must be small enough for the test to
/// have teeth: 3 sigma + allowance stays below 0.1, so a slope of 1.9
/// (e.g. a viscous contribution) or less fails.
const MAX_SLOPE_ERR: f64 = 0.02;

#[test]
fn repulsive_stress_follows_bagnold_between_3e_4_and_3e_3() {
    let mut sim = builder(3e-3)
        .packing(Packing::bidisperse(N, 1.4).phi(PHI).seed(5))
        .relax(Some(FireParams {
            force_tolerance: 1e-6,
            max_steps: 20_000,
            dt: 0.05,
        }))
        .build()
        .unwrap();
    sim.run_for_strain(2.0).unwrap();
    let state = sim.dynamics().state_json();
    let (high, low) = std::thread::scope(|s| {
        let high = s.spawn(|| steady(&state, 3e-3, 0.0, 20.0));
        let low = steady(&state, 3e-4, 1.0, 10.0);
        (high.join().unwrap(), low)
    });

    let (slope, err) = log_slope((low.rate, low.sigma), (high.rate, high.sigma));
    eprintln!("log-slope of sigma: {slope:.4} +- {err:.4}");
    assert!(err <= MAX_SLOPE_ERR, "slope error {err:.4} too large");
    assert!(
        (slope - 2.0).abs() <= 3.0 * err + SYSTEMATIC,
        "Bagnold: log-slope of sigma {slope:.4} +- {err:.4}, expected 2 within {:.4}",
        3.0 * err + SYSTEMATIC
    );

    // In the Bagnold regime the only time scale is 1/gammadot, so the
    // granular temperature scales as gammadot^2 too (measured slope 1.98).
    let (t_slope, t_err) = log_slope(
        (low.rate, low.energy_kinetic),
        (high.rate, high.energy_kinetic),
    );
    eprintln!("log-slope of e_kin: {t_slope:.4} +- {t_err:.4}");
    assert!(
        (t_slope - 2.0).abs() <= 3.0 * t_err + SYSTEMATIC,
        "Bagnold: log-slope of the kinetic energy {t_slope:.4} +- {t_err:.4}"
    );

    // The stress is collisional (contact forces), not kinetic: the regime
    // Bagnold scaling is about (measured: conservative part 96-97 %).
    for s in [&low, &high] {
        assert!(
            s.parts[1] > 0.8 * s.sigma.mean,
            "gammadot {:e}: conservative part {:.3e} of sigma {:.3e}",
            s.rate,
            s.parts[1],
            s.sigma.mean
        );
    }
}

/// The slope helper on exact power laws, and it can fail.
#[test]
fn log_slope_recovers_known_exponents() {
    let est = |mean: f64, rel: f64| Estimate {
        mean,
        err: rel * mean,
        samples: 100,
        blocks: 10,
    };
    let (s, e) = log_slope((3e-4, est(2.0 * 9e-8, 0.03)), (3e-3, est(2.0 * 9e-6, 0.04)));
    assert!((s - 2.0).abs() < 1e-12, "{s}");
    assert!((e - 0.05 / 10f64.ln()).abs() < 1e-12, "{e}");
    let (s, _) = log_slope((3e-4, est(3e-4, 0.0)), (3e-3, est(3e-3, 0.0)));
    assert!((s - 1.0).abs() < 1e-12 && (s - 2.0).abs() > 0.5, "{s}");
}
