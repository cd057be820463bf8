//! The time-dependent fluidity model: its steady state is Eq. 3 over rates
//! spanning the minimum of the flow curve, and a stress step inside the
//! unstable window runs away or arrests as the steady curve says.

use rheo_models::curve::{CurveModel, log_grid};
use rheo_models::flow::curve_minimum;
use rheo_models::lambert::lambert_w0;
use rheo_models::models::Fluidity;
use rheo_models::ode::{FluidityOde, OdeOptions, ViscousTerm};

const SIGMA_Y: f64 = 1e-3;
const TAU: f64 = 1e4;
const ETA: f64 = 10.0;

fn model() -> FluidityOde {
    FluidityOde::from_steady(SIGMA_Y, TAU, ETA).unwrap()
}

fn minimum() -> (f64, f64) {
    let m = curve_minimum(&Fluidity, &[SIGMA_Y, TAU, ETA], 1e-9, 1.0, 2000).unwrap();
    assert!(m.interior);
    (m.rate, m.sigma)
}

#[test]
fn steady_state_of_the_ode_is_eq3_across_the_minimum() {
    let m = model();
    let (g_min, s_min) = minimum();
    println!("minimum of the flow curve: gammadot = {g_min:e}, sigma = {s_min:e}");
    for g in log_grid(g_min / 300.0, g_min * 100.0, 11) {
        // Start far from the steady state (three times too fluid) and run for
        // many ageing times tau_0 = (x / W(x))^2 at x = gammadot tau.
        let x = g * TAU;
        let tau0 = (x / lambert_w0(x)).powi(2).max(1.0);
        let a0 = 3.0 * m.steady_fluidity(g);
        let tr = m
            .rate_controlled(|_| g, a0, 60.0 * tau0, &OdeOptions::default())
            .unwrap();
        let (_, a, _, sigma) = tr.last().unwrap();
        let eq3 = Fluidity.eval(&[SIGMA_Y, TAU, ETA], g);
        assert!(
            (sigma / eq3 - 1.0).abs() < 1e-7,
            "gammadot {g:e}: ODE {sigma:e} vs Eq. 3 {eq3:e}"
        );
        assert!((a / m.steady_fluidity(g) - 1.0).abs() < 1e-7);
        // The right-hand side vanishes at the analytic steady fluidity.
        let a_star = m.steady_fluidity(g);
        assert!(m.fluidity_rate(a_star, g).abs() < 1e-12 * a_star / tau0.min(1.0));
    }
}

#[test]
fn newtonian_reading_has_eta_gammadot_in_the_steady_state() {
    let m = FluidityOde::new(
        2.0 * TAU / SIGMA_Y,
        1.0 / (SIGMA_Y * SIGMA_Y),
        0.02,
        ViscousTerm::Newtonian,
    )
    .unwrap();
    let g = 1e-3;
    let tr = m
        .rate_controlled(|_| g, 1.0, 1e4, &OdeOptions::default())
        .unwrap();
    let (_, _, _, sigma) = tr.last().unwrap();
    let x = g * TAU;
    let expected = SIGMA_Y * lambert_w0(x) / x + 0.02 * g;
    assert!((sigma / expected - 1.0).abs() < 1e-7, "{sigma} {expected}");
}

/// Holds the steady state at `g0` on the decreasing branch, then steps the
/// stress by the factor `step` at `t = 50`. Returns the final rate and the
/// two steady rates at the new stress.
fn stress_step(g0: f64, step: f64, t_end: f64) -> (f64, Vec<f64>) {
    let m = model();
    let s0 = m.steady_stress(g0);
    let s1 = s0 * step;
    let roots = m.steady_rates_at_stress(s1, 1e-9, 1.0).unwrap();
    let tr = m
        .stress_controlled(
            |t| if t < 50.0 { s0 } else { s1 },
            m.steady_fluidity(g0),
            t_end,
            &OdeOptions {
                max_step: 10.0,
                ..OdeOptions::default()
            },
        )
        .unwrap();
    // Before the step the state stays put (it sits on the steady state).
    let i = tr.t.iter().position(|&t| t >= 40.0).unwrap();
    assert!((tr.gammadot[i] / g0 - 1.0).abs() < 1e-4);
    (tr.last().unwrap().2, roots)
}

#[test]
fn stress_step_up_inside_the_window_runs_away_to_the_high_rate_branch() {
    let (g_min, s_min) = minimum();
    for frac in [0.05, 0.2, 0.5] {
        let g0 = frac * g_min; // on the decreasing branch
        let m = model();
        let s1 = m.steady_stress(g0) * 1.02;
        assert!(s1 > s_min && s1 < SIGMA_Y, "inside the unstable window");
        let (g_end, roots) = stress_step(g0, 1.02, 3e5);
        // Two steady states: unstable on the decreasing branch (below g0,
        // so the state is more fluid than it) and stable above the minimum.
        assert_eq!(roots.len(), 2, "{roots:?}");
        assert!(roots[0] < g0 && roots[1] > g_min);
        assert!(
            (g_end / roots[1] - 1.0).abs() < 1e-6,
            "g0 {g0:e}: ended at {g_end:e}, high branch {:e}",
            roots[1]
        );
    }
}

#[test]
fn stress_step_down_inside_the_window_arrests() {
    let (g_min, s_min) = minimum();
    for frac in [0.05, 0.2, 0.5] {
        let g0 = frac * g_min;
        let m = model();
        let s1 = m.steady_stress(g0) * 0.98;
        assert!(s1 > s_min && s1 < SIGMA_Y);
        let (g_end, roots) = stress_step(g0, 0.98, 3e4);
        // The unstable steady state is now above g0: the state is less
        // fluid than it, so it ages to rest.
        assert_eq!(roots.len(), 2);
        assert!(roots[0] > g0);
        assert!(g_end < 1e-12 * g0, "g0 {g0:e}: ended at {g_end:e}");
    }
}

#[test]
fn above_the_yield_stress_any_state_flows_and_below_the_minimum_all_arrest() {
    let m = model();
    let (_, s_min) = minimum();
    // Above sigma_y: even a nearly arrested state starts to flow.
    let s = 1.1 * SIGMA_Y;
    let tr = m
        .stress_controlled(|_| s, 1e-6, 1e6, &OdeOptions::default())
        .unwrap();
    let roots = m.steady_rates_at_stress(s, 1e-9, 1.0).unwrap();
    assert_eq!(roots.len(), 1);
    assert!((tr.last().unwrap().2 / roots[0] - 1.0).abs() < 1e-6);
    // Below the minimum: even a very fluid state arrests.
    let s = 0.9 * s_min;
    assert!(m.steady_rates_at_stress(s, 1e-9, 1.0).unwrap().is_empty());
    let tr = m
        .stress_controlled(|_| s, 1e3, 1e6, &OdeOptions::default())
        .unwrap();
    assert!(tr.last().unwrap().2 < 1e-12);
}
