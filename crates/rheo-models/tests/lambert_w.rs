//! The Lambert W function against 25-digit mpmath values
//! (`tests/data/lambertw/gen_reference.py`), the defining identity over
//! many decades, known values, and monotonicity and continuity near the
//! branch point.

use proptest::prelude::*;
use rheo_models::lambert::{BRANCH_POINT, lambert_w0, lambert_wm1, w0_over_x};
use std::f64::consts::E;
use std::path::PathBuf;

fn ulps(a: f64, b: f64) -> f64 {
    if a == b {
        return 0.0;
    }
    ((a - b) / (f64::EPSILON * b.abs().max(f64::MIN_POSITIVE))).abs()
}

#[test]
fn ulps_helper_can_fail() {
    assert!(ulps(1.0 + 8.0 * f64::EPSILON, 1.0) > 7.0);
    assert_eq!(ulps(2.0, 2.0), 0.0);
}

#[test]
fn matches_mpmath_reference_to_a_few_ulps() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/lambertw/reference.csv");
    let text = std::fs::read_to_string(path).unwrap();
    let mut worst = [(0.0, 0.0); 2];
    let mut count = [0; 2];
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let branch: i32 = f[0].parse().unwrap();
        let x: f64 = f[1].parse().unwrap();
        let w_ref: f64 = f[2].parse().unwrap();
        let (w, i) = if branch == 0 {
            (lambert_w0(x), 0)
        } else {
            (lambert_wm1(x), 1)
        };
        count[i] += 1;
        let u = ulps(w, w_ref);
        if u > worst[i].0 {
            worst[i] = (u, x);
        }
    }
    println!(
        "W0: {} points, worst {:?}; W-1: {} points, worst {:?}",
        count[0], worst[0], count[1], worst[1]
    );
    assert!(count[0] > 1000 && count[1] > 700);
    assert!(worst[0].0 <= 3.0 && worst[1].0 <= 3.0, "{worst:?}");
}

#[test]
fn known_values() {
    assert_eq!(lambert_w0(1.0), 0.567_143_290_409_783_8);
    assert_eq!(lambert_w0(E), 1.0);
    assert_eq!(lambert_w0(-1.0 / E), -1.0);
    assert_eq!(lambert_wm1(-1.0 / E), -1.0);
    assert_eq!(lambert_w0(0.0), 0.0);
    // W0(2 e^2) = 2, W-1(-2 e^-2) = -2, W0(-ln2 / 2) = -ln 2.
    assert!(ulps(lambert_w0(2.0 * E * E), 2.0) <= 2.0);
    assert!(ulps(lambert_wm1(-2.0 / (E * E)), -2.0) <= 2.0);
    assert!(
        ulps(
            lambert_w0(-std::f64::consts::LN_2 / 2.0),
            -std::f64::consts::LN_2
        ) <= 2.0
    );
}

/// `W e^W = x`. Rounding `W` to a double moves `W e^W` by a relative
/// `(1 + W) eps` (for large `x` that is hundreds of ulps of `x`), so the
/// product form is checked to that conditioning; the log form
/// `ln W + W = ln x` is well conditioned and checked to ~1e-15.
#[test]
fn identity_over_many_decades() {
    let mut worst_prod: f64 = 0.0;
    let mut worst_log: f64 = 0.0;
    for k in -300..=300 {
        for m in [1.0, 3.0, 7.0] {
            let x = m * 10f64.powi(k);
            let w = lambert_w0(x);
            let prod = (w * w.exp() - x).abs() / x / (1.0 + w);
            if w.exp().is_finite() {
                worst_prod = worst_prod.max(prod);
            }
            if w > 0.0 {
                let lhs = w.ln() + w;
                worst_log = worst_log.max(((lhs - x.ln()) / x.ln().abs().max(1.0)).abs());
            }
        }
    }
    println!("worst product error / (1 + W): {worst_prod:e}, worst log form: {worst_log:e}");
    assert!(worst_prod < 1e-15, "{worst_prod}");
    assert!(worst_log < 1e-15, "{worst_log}");
    // Both branches on [-1/e, 0): the identity to 1e-15 relative.
    for i in 1..2000 {
        let x = BRANCH_POINT * i as f64 / 2000.0;
        for w in [lambert_w0(x), lambert_wm1(x)] {
            let rel = (w * w.exp() - x).abs() / x.abs();
            assert!(rel < 2e-15 * (1.0 + w.abs()), "x = {x}, w = {w}, rel {rel}");
        }
    }
}

#[test]
fn monotone_and_continuous_near_branch_point() {
    // Walk away from -1/e in steps of 1 + e x from 1e-18 to 1e-1: W0
    // increases, W-1 decreases, both stay on their side of -1 and approach
    // -1 like +-sqrt(2 (1 + e x)).
    let mut prev0 = -1.0;
    let mut prevm = -1.0;
    for j in 0..=1700 {
        let c = 10f64.powf(-18.0 + j as f64 / 100.0);
        let x = (c - 1.0) / E;
        let (w0, wm) = (lambert_w0(x), lambert_wm1(x));
        assert!(w0 >= prev0 && w0 >= -1.0, "W0 not monotone at x = {x}");
        assert!(wm <= prevm && wm <= -1.0, "W-1 not monotone at x = {x}");
        // 1 + e x of the double x, to ~1e-32 (e = E + 1.4456e-16).
        let c_x = x.mul_add(E, 1.0) + x * 1.445_646_891_729_250_2e-16;
        let p = (2.0 * c_x.max(0.0)).sqrt();
        if c < 1e-6 {
            assert!((w0 + 1.0 - p).abs() <= 0.5 * p * p + 1e-16, "{x}");
            assert!((wm + 1.0 + p).abs() <= 0.5 * p * p + 1e-16, "{x}");
        }
        prev0 = w0;
        prevm = wm;
    }
    // Continuity across the switch between the branch-point solver and the
    // general iteration at x = -0.25.
    for x in [-0.25f64, -0.25 - 1e-15, -0.25 + 1e-15] {
        let w = lambert_w0(x);
        assert!((w * w.exp() - x).abs() < 1e-16, "{x}");
        let w = lambert_wm1(x);
        assert!((w * w.exp() - x).abs() < 1e-16, "{x}");
    }
    // And of the series switch of W0 near zero.
    let a = lambert_w0(1e-4 * (1.0 - 1e-15));
    let b = lambert_w0(1e-4);
    assert!(b >= a && (b - a) < 1e-18);
    assert!(ulps(w0_over_x(1e-4 * (1.0 - f64::EPSILON)), w0_over_x(1e-4)) <= 2.0);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn w0_inverts_w_exp_w(w in -1.0f64..700.0) {
        let x = w * w.exp();
        let back = lambert_w0(x);
        // W is ill-conditioned only near the branch point: allow its condition number.
        let cond = (x / (back * (1.0 + back))).abs().max(1.0);
        prop_assert!((back - w).abs() <= 4.0 * f64::EPSILON * cond * w.abs().max(1e-300) + 1e-300);
    }

    #[test]
    fn wm1_inverts_w_exp_w(w in -700.0f64..-1.0) {
        let x = w * w.exp();
        prop_assume!(x != 0.0);
        let back = lambert_wm1(x);
        let cond = (x / (back * (1.0 + back))).abs().max(1.0);
        prop_assert!((back - w).abs() <= 4.0 * f64::EPSILON * cond * w.abs());
    }

    #[test]
    fn w0_is_monotone(a in -0.3678f64..1e6, b in -0.3678f64..1e6) {
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        prop_assert!(lambert_w0(lo) <= lambert_w0(hi));
    }
}
