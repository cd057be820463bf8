//! Energy balance in steady shear (PHYSICS.md, "Energy balance"): the power
//! put in by the shear, `sigma gammadot A` (`Sample::power_in`), equals the
//! power dissipated by the pair damping (`Sample::dissipation`).
//!
//! Model: phi = 0.82, u = 2e-4, b = 2, N = 400 (the balance is per particle,
//! so a small system suffices), at gammadot = 1e-2 and 1e-3.
//!
//! # How the balance is measured
//!
//! Exactly, `dE/dt = P - D` with `E` the potential plus peculiar kinetic
//! energy, `P = sigma gammadot A` and `D` the dissipated power. Over a window
//! of length `T` therefore
//!
//! ```text
//! mean(P) / mean(D) = 1 + [E(T) - E(0)] / (T mean(D)) - gap
//! ```
//!
//! where `gap` is the integrator's own discretisation error (what this file
//! is about) and the middle term is the change of stored energy: zero on
//! average, but a boundary term that only decays as `1 / T`. Two numbers are
//! computed from every-step samples (so the time integrals are quadratures,
//! not noisy sub-samples):
//!
//! - `ratio`: the plain ratio of means `mean(P) / mean(D)`, what a user reads
//!   as `energy_balance` in `summary.json`. Its statistical noise is the
//!   boundary term, estimated as `sqrt(2) std(E) / (T mean(D))`.
//! - `closed`: the finite-window balance with the stored energy accounted
//!   for, `(int P dt - [E(T) - E(0)]) / int D dt = 1 - gap`. It has no
//!   boundary term; its standard error comes from the scatter of the same
//!   quantity over 16 contiguous blocks (`block_err`), and is tiny (a few
//!   1e-4), so the dt dependence of the gap is resolved cleanly.
//!
//! All variants at one rate start from one pre-sheared steady state, built
//! once (with the default scheme) and shared through a `OnceLock`.
//!
//! Measured (N = 400, seed 3; `cargo test -p rheodisk --test main -- energy_balance:: --nocapture`
//! prints this table; errors are the block errors of `closed`, below 5e-5
//! where shown as 0.0000):
//!
//! ```text
//! gammadot  scheme           dt     ratio (noise)    closed           gap
//! 1e-2      ImplicitDamping  0.1    1.0005 (0.0018)  1.0018 +- 0.0000 -0.18 %
//! 1e-3      ImplicitDamping  0.1    1.0013 (0.0026)  1.0020 +- 0.0000 -0.20 %
//! 1e-2      ImplicitDamping  0.2    1.0081 (0.0023)  1.0075 +- 0.0001 -0.75 %
//! 1e-3      ImplicitDamping  0.2    1.0062 (0.0031)  1.0079 +- 0.0001 -0.79 %
//! 1e-2      PairwiseSplit    0.1    1.0041 (0.0019)  1.0019 +- 0.0001 -0.19 %
//! 1e-2      PairwiseSplit    0.2    1.0133 (0.0023)  1.0078 +- 0.0002 -0.78 %
//! 1e-3      PairwiseSplit    0.1    1.0001 (0.0022)  1.0020 +- 0.0001 -0.20 %
//! 1e-3      PairwiseSplit    0.2    1.0098 (0.0023)  1.0078 +- 0.0001 -0.78 %
//! 1e-2      VelocityVerlet   0.1    0.9091 (0.0017)  0.9090 +- 0.0006  9.10 %
//! 1e-2      VelocityVerlet   0.05   0.9569 (0.0017)  0.9586 +- 0.0002  4.14 %
//! 1e-2      VelocityVerlet   0.025  0.9813 (0.0021)  0.9803 +- 0.0002  1.97 %
//! 1e-2      VelocityVerlet   0.02   0.9825 (0.0021)  0.9844 +- 0.0001  1.56 %
//! 1e-3      VelocityVerlet   0.1    0.8997 (0.0083)  0.8993 +- 0.0012 10.07 %
//! 1e-3      VelocityVerlet   0.05   0.9653 (0.0081)  0.9542 +- 0.0007  4.58 %
//! 1e-3      VelocityVerlet   0.02   1.0045 (0.0109)  0.9827 +- 0.0003  1.73 %
//! ```
//!
//! (An earlier engine revision, different in the last bits, gave closed
//! balances within 0.1 % of these and plain ratios within their noise.)
//!
//! The implicit scheme's small excess (0.2 % at dt = 0.1, 0.8 % at the
//! default dt = 0.2, the same at both rates) is its own discretisation
//! error, second order in dt; the pairwise split's is the same to 0.02 %,
//! and did not move when each pair was relaxed by the exact exponential or
//! a Pade factor instead of the trapezoidal one; the Verlet gap is `~ 0.9 dt` and
//! extrapolates to -0.1 % at dt = 0. The Verlet runs at gammadot = 1e-3 use a
//! short window (strain 1.5): their plain ratios are noisy (0.7-1 %), the
//! closed balance is not, and only the latter is asserted for them.

use rheodisk::DEFAULT_DT;
use rheodisk::integrate::DEFAULT_SOLVE_TOLERANCE;
use rheodisk::{
    FireParams, HarmonicAttractive, OverlapDamping, Packing, Sample, Scheme, Simulation,
};
use std::sync::OnceLock;

const N: usize = 400;
const PHI: f64 = 0.82;
const U: f64 = 2e-4;
const B: f64 = 2.0;
const BLOCKS: usize = 16;

/// A steady state at `rate`: a relaxed random packing sheared with the
/// default scheme at dt = 0.1 through `transient` strain.
fn steady_state(rate: f64, transient: f64) -> serde_json::Value {
    let mut sim = Simulation::builder()
        .packing(Packing::bidisperse(N, 1.4).phi(PHI).seed(3))
        .potential(HarmonicAttractive::new(U).unwrap())
        .damping(OverlapDamping { b: B })
        .shear_rate(rate)
        .dt(0.1)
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

/// Steady state at gammadot = 1e-2 (transient strain 2, about 0.3 s).
fn state_fast() -> &'static serde_json::Value {
    static S: OnceLock<serde_json::Value> = OnceLock::new();
    S.get_or_init(|| steady_state(1e-2, 2.0))
}

/// Steady state at gammadot = 1e-3 (transient strain 1.5, about 1.5 s).
fn state_slow() -> &'static serde_json::Value {
    static S: OnceLock<serde_json::Value> = OnceLock::new();
    S.get_or_init(|| steady_state(1e-3, 1.5))
}

/// The energy balance of one window.
#[derive(Debug, Clone, Copy)]
struct Balance {
    /// `mean(P) / mean(D)`.
    ratio: f64,
    /// Expected noise of `ratio`: `sqrt(2) std(E) / (T mean(D))`.
    ratio_noise: f64,
    /// `(int P - Delta E) / int D`, i.e. `1 - gap`.
    closed: f64,
    /// Block-average standard error of `closed`.
    block_err: f64,
}

impl Balance {
    fn gap(&self) -> f64 {
        1.0 - self.closed
    }
}

/// Runs `strain` from `state` with `scheme` and `dt`, sampling every step.
fn measure(state: &serde_json::Value, rate: f64, scheme: Scheme, dt: f64, strain: f64) -> Balance {
    measure_with_tolerance(state, rate, scheme, dt, strain, DEFAULT_SOLVE_TOLERANCE)
}

/// [`measure`] with the implicit solve's tolerance given.
fn measure_with_tolerance(
    state: &serde_json::Value,
    rate: f64,
    scheme: Scheme,
    dt: f64,
    strain: f64,
    tolerance: f64,
) -> Balance {
    let mut sim = Simulation::builder()
        .solve_tolerance(tolerance)
        .potential(HarmonicAttractive::new(U).unwrap())
        .damping(OverlapDamping { b: B })
        .shear_rate(rate)
        .dt(dt)
        .scheme(scheme)
        .sample_every_steps(1)
        .state(state.clone())
        .build()
        .unwrap();
    let steps = (strain / (rate * dt)).round() as u64;
    // (P, D, E_total) at every step.
    let mut series: Vec<[f64; 3]> = Vec::with_capacity(steps as usize);
    sim.advance(steps, &mut |snap| {
        let s = Sample::from_snapshot(snap);
        let e = (s.energy_potential + s.energy_kinetic) * N as f64;
        series.push([s.power_in, s.dissipation, e]);
    })
    .unwrap();
    balance(&series, dt)
}

/// The numbers of [`Balance`] from every-step samples `(P, D, E)`.
fn balance(series: &[[f64; 3]], dt: f64) -> Balance {
    let n = series.len();
    let mean = |k: usize| series.iter().map(|s| s[k]).sum::<f64>() / n as f64;
    let (p, d, e) = (mean(0), mean(1), mean(2));
    let std_e = (series.iter().map(|s| (s[2] - e).powi(2)).sum::<f64>() / n as f64).sqrt();
    let t = dt * n as f64;
    // `closed` over [lo, hi] by the trapezoidal rule; blocks share their end
    // points, so the whole window telescopes exactly over the blocks.
    let closed = |lo: usize, hi: usize| {
        let (mut ip, mut id) = (0.0, 0.0);
        for k in lo + 1..=hi {
            ip += 0.5 * dt * (series[k][0] + series[k - 1][0]);
            id += 0.5 * dt * (series[k][1] + series[k - 1][1]);
        }
        (ip - (series[hi][2] - series[lo][2])) / id
    };
    let len = (n - 1) / BLOCKS;
    let per_block: Vec<f64> = (0..BLOCKS)
        .map(|b| closed(b * len, (b + 1) * len))
        .collect();
    let bm = per_block.iter().sum::<f64>() / BLOCKS as f64;
    let var = per_block.iter().map(|x| (x - bm).powi(2)).sum::<f64>() / (BLOCKS - 1) as f64;
    Balance {
        ratio: p / d,
        ratio_noise: 2f64.sqrt() * std_e / (t * d),
        closed: closed(0, BLOCKS * len),
        block_err: (var / BLOCKS as f64).sqrt(),
    }
}

fn report(label: &str, b: &Balance) {
    eprintln!(
        "{label}: ratio of means {:.4} (noise {:.4}), closed balance {:.4} +- {:.4}, gap {:+.4}",
        b.ratio,
        b.ratio_noise,
        b.closed,
        b.block_err,
        b.gap()
    );
}

/// Part (a) at one rate: `scheme` (the default one, or the pairwise split)
/// at `dt` balances within 2 %. Returns the balance for the second-order
/// check.
fn balances_within_2_percent(
    state: &serde_json::Value,
    rate: f64,
    strain: f64,
    scheme: Scheme,
    dt: f64,
) -> Balance {
    let b = measure(state, rate, scheme, dt, strain);
    report(&format!("gammadot {rate:e} {scheme:?} dt {dt}"), &b);
    // The window must be long enough that the plain ratio's noise is at most
    // a quarter of the 2 % tolerance: then a correct engine fails the
    // ratio-of-means check only in a >3 sigma fluctuation (its systematic gap
    // is 0.2 % at dt = 0.1 and 0.8 % at dt = 0.2, so the margin is at least
    // 1.2 % >= 2.4 noise). If this fires, lengthen the window rather than
    // loosen the tolerance.
    assert!(
        b.ratio_noise <= 0.005,
        "window too short: noise of the ratio of means {:.4}",
        b.ratio_noise
    );
    assert!(
        (0.98..=1.02).contains(&b.ratio),
        "{scheme:?} at dt = {dt}, gammadot = {rate:e}: mean(P)/mean(D) = {:.4} outside [0.98, 1.02]",
        b.ratio
    );
    // The closed balance (no boundary term) carries only its block error:
    // its 3-sigma interval must lie inside the same 2 % band.
    assert!(
        (b.closed - 1.0).abs() + 3.0 * b.block_err <= 0.02,
        "{scheme:?} at dt = {dt}, gammadot = {rate:e}: closed balance {:.4} +- {:.4}",
        b.closed,
        b.block_err
    );
    b
}

/// The energy error of the implicit scheme and of the pairwise split is
/// second order in dt: the closed
/// balance gap at `dt2` is `(dt2 / dt1)^2` times that at `dt1`, within 25 %
/// (for dt = 0.1 and 0.2: a ratio in [3, 5], where a first-order error
/// would give 2).
fn assert_second_order(rate: f64, (dt1, b1): (f64, Balance), (dt2, b2): (f64, Balance)) {
    let (g1, g2) = (b1.gap(), b2.gap());
    let (ratio, want) = (g2 / g1, (dt2 / dt1).powi(2));
    assert!(
        (0.75 * want..=1.25 * want).contains(&ratio),
        "gammadot = {rate:e}: gap {g1:.5} at dt = {dt1}, {g2:.5} at dt = {dt2}: ratio {ratio:.2}, second order wants {want:.2}"
    );
}

/// (a) gammadot = 1e-2, window strain 10 (T = 1000), at dt = 0.1 and at the
/// default dt = 0.2, and the second order of the gap. Measured: ratio
/// 1.0042 / 1.0081 (noise 0.0022 / 0.0023), closed 1.0019 / 1.0075 +- 0.0001:
/// gaps -0.19 % and -0.75 % (and -1.71 % at dt = 0.3: ratios 3.9 and 2.3,
/// against 4 and 2.25 for dt^2).
#[test]
fn implicit_damping_balances_at_default_dt_gammadot_1e_2() {
    let implicit = Scheme::ImplicitDamping;
    let coarse = balances_within_2_percent(state_fast(), 1e-2, 10.0, implicit, 0.1);
    let default = balances_within_2_percent(state_fast(), 1e-2, 10.0, implicit, DEFAULT_DT);
    assert_second_order(1e-2, (0.1, coarse), (DEFAULT_DT, default));
}

/// (a) gammadot = 1e-3, window strain 6 (T = 6000), at dt = 0.1 and 0.2, and
/// the second order of the gap. Measured: ratio 1.0011 / 1.0062 (noise
/// 0.0025 / 0.0031), closed 1.0021 / 1.0079 +- 0.0001 (gap ratio 3.8).
#[test]
fn implicit_damping_balances_at_default_dt_gammadot_1e_3() {
    let implicit = Scheme::ImplicitDamping;
    let coarse = balances_within_2_percent(state_slow(), 1e-3, 6.0, implicit, 0.1);
    let default = balances_within_2_percent(state_slow(), 1e-3, 6.0, implicit, DEFAULT_DT);
    assert_second_order(1e-3, (0.1, coarse), (DEFAULT_DT, default));
}

/// The pairwise split, same windows as the implicit scheme's tests: within
/// 2 % at dt = 0.1 and 0.2, gap second order. Measured: closed 1.0019 /
/// 1.0078 +- 0.0002 at gammadot = 1e-2 and 1.0020 / 1.0078 +- 0.0001 at
/// 1e-3 (gap ratios 4.1 and 3.9), as the implicit scheme's.
#[test]
fn pairwise_split_balances_at_dt_0_1_and_0_2() {
    let split = Scheme::PairwiseSplit;
    for (rate, state, strain) in [(1e-2, state_fast(), 10.0), (1e-3, state_slow(), 6.0)] {
        let coarse = balances_within_2_percent(state, rate, strain, split, 0.1);
        let fine = balances_within_2_percent(state, rate, strain, split, 0.2);
        assert_second_order(rate, (0.1, coarse), (0.2, fine));
    }
}

/// The default solve tolerance is tight enough: the closed balance at
/// gammadot = 1e-2 moves by less than 0.05 % against a solve a thousand
/// times tighter, while a solve stopped at 10 % moves it by more.
/// Measured: 1.0019 at 1e-3, 1.0018 at 1e-6, 0.827 at 0.1.
#[test]
fn default_solve_tolerance_does_not_move_the_balance() {
    let at = |tol: f64| {
        let b = measure_with_tolerance(state_fast(), 1e-2, Scheme::ImplicitDamping, 0.1, 3.0, tol);
        report(
            &format!("gammadot 1e-2 ImplicitDamping dt 0.1 solve tolerance {tol:e}"),
            &b,
        );
        b.closed
    };
    let (default, tight, loose) = (at(DEFAULT_SOLVE_TOLERANCE), at(1e-6), at(0.1));
    assert!(
        (default - tight).abs() <= 5e-4,
        "closed balance {default:.5} at the default tolerance, {tight:.5} at 1e-6"
    );
    assert!(
        (loose - tight).abs() > 5e-4,
        "a 10 % solve should show: closed balance {loose:.5} at 0.1, {tight:.5} at 1e-6"
    );
}

/// Checks the Velocity Verlet gap over a dt ladder: several % at dt = 0.1,
/// shrinking linearly, within 2 % at dt = 0.02 (the last entry).
fn verlet_gap_closes_linearly(rate: f64, ladder: &[f64], strain: f64) {
    let state = if rate > 5e-3 {
        state_fast()
    } else {
        state_slow()
    };
    let gaps: Vec<(f64, Balance)> = ladder
        .iter()
        .map(|&dt| {
            let b = measure(state, rate, Scheme::VelocityVerlet, dt, strain);
            report(&format!("gammadot {rate:e} VelocityVerlet dt {dt}"), &b);
            (dt, b)
        })
        .collect();
    let (dt0, first) = gaps[0];
    assert_eq!(dt0, 0.1);
    // "Several %": the issue expects about 10 % at dt = 0.1 for b = 2 (the
    // leading error is ~ b dt / 2m). Measured 9.1 % (1e-2) and 10.1 % (1e-3),
    // block errors at most 0.1 %; the band [5, 15] % only asks for the size.
    assert!(
        (0.05..=0.15).contains(&first.gap()),
        "gap at dt = 0.1: {:.4}",
        first.gap()
    );
    for w in gaps.windows(2) {
        let ((dt1, b1), (dt2, b2)) = (w[0], w[1]);
        // Linear shrinking: gap(dt1)/gap(dt2) = dt1/dt2. The block errors
        // make the measured factor uncertain by at most 2 %; the 25 %
        // allowance is for the O(dt^2) term (the measured factors sit 1-10 %
        // above linear) and still rejects a quadratic (factor 4 per halving)
        // or a stalled (factor 1) gap.
        let shrink = b1.gap() / b2.gap();
        let linear = dt1 / dt2;
        assert!(
            (shrink / linear - 1.0).abs() <= 0.25,
            "gap shrinks by {shrink:.3} from dt {dt1} to {dt2}; linear would be {linear}"
        );
    }
    let (dt_last, last) = gaps[gaps.len() - 1];
    assert_eq!(dt_last, 0.02);
    // Within 2 % at dt = 0.02, with its 3-sigma upper bound (measured
    // 1.6-1.8 % +- 0.02 %).
    assert!(
        last.gap() + 3.0 * last.block_err <= 0.02,
        "gap at dt = 0.02: {:.4} +- {:.4}",
        last.gap(),
        last.block_err
    );
    // The gap is a pure discretisation error: extrapolated linearly from the
    // two smallest dt to dt = 0 it vanishes. Measured -0.1 %; the 0.5 %
    // allowance covers the residual O(dt^2) curvature of the extrapolation
    // (errors of the inputs add < 0.1 %).
    let (dt_a, a) = gaps[gaps.len() - 2];
    let g0 = last.gap() - (a.gap() - last.gap()) * dt_last / (dt_a - dt_last);
    assert!(g0.abs() <= 0.005, "gap extrapolated to dt = 0: {g0:.4}");
}

/// (b) gammadot = 1e-2: dt = 0.1, 0.05, 0.025, 0.02, window strain 10 each.
#[test]
fn velocity_verlet_gap_closes_linearly_gammadot_1e_2() {
    verlet_gap_closes_linearly(1e-2, &[0.1, 0.05, 0.025, 0.02], 10.0);
}

/// (b) gammadot = 1e-3: dt = 0.1, 0.05, 0.02, window strain 1.5 each (the
/// closed balance needs no long window).
#[test]
fn velocity_verlet_gap_closes_linearly_gammadot_1e_3() {
    verlet_gap_closes_linearly(1e-3, &[0.1, 0.05, 0.02], 1.5);
}

/// The estimator of the closed balance is exact on a synthetic series that
/// obeys `dE/dt = P - D`, and reads 1.05 when the stored energy says 5 %
/// more was dissipated than `D` reports: the helper can fail.
#[test]
fn closed_balance_estimator_is_exact_and_can_fail() {
    let dt = 0.1;
    // P = 1 + 0.5 sin(0.3 t), D = 1 + 0.2 cos(0.7 t), and
    // E = int_0^t (P - (1 + leak) D) dt in closed form.
    let series = |leak: f64| -> Vec<[f64; 3]> {
        (0..=16_000)
            .map(|k| {
                let t = k as f64 * dt;
                let p = 1.0 + 0.5 * (0.3 * t).sin();
                let d = 1.0 + 0.2 * (0.7 * t).cos();
                let int_p = t + 0.5 * (1.0 - (0.3 * t).cos()) / 0.3;
                let int_d = t + 0.2 * (0.7 * t).sin() / 0.7;
                [p, d, int_p - (1.0 + leak) * int_d]
            })
            .collect()
    };
    // The trapezoidal rule errs by O(dt^2 f'') ~ 1e-4 relative at dt = 0.1.
    let exact = balance(&series(0.0), dt);
    assert!((exact.closed - 1.0).abs() < 1e-4, "{exact:?}");
    assert!(exact.block_err < 1e-4, "{exact:?}");
    let leaky = balance(&series(0.05), dt);
    assert!((leaky.closed - 1.05).abs() < 1e-4, "{leaky:?}");
    // The plain ratio of means cannot see the leak here: P and D have equal
    // means, the missing 5 % went into E.
    assert!((leaky.ratio - 1.0).abs() < 2e-3, "{leaky:?}");
}
