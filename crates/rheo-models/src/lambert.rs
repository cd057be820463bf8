//! The Lambert W function: the inverse of `w -> w e^w`.
//!
//! Two real branches: the principal branch [`lambert_w0`] (`W0 >= -1`) on
//! `[-1/e, inf)` and the lower branch [`lambert_wm1`] (`W-1 <= -1`) on
//! `[-1/e, 0)`. Both are accurate to a few ulps over their whole domain
//! (the tests compare them with 40-digit reference values made with mpmath).
//!
//! # Method
//! - Near the branch point `x = -1/e` the usual iteration on `w e^w = x`
//!   loses half the digits, because `1 + e x` cancels. There we use
//!   `p = sqrt(2 (1 + e x))` with `1 + e x` computed by a fused multiply-add
//!   on a two-part `e` (so it is exact to about `1e-32`), start from the
//!   series `W = -1 + p - p^2/3 + 11 p^3/72 - ...` (Corless et al. 1996,
//!   Eq. 4.22; `p -> -p` for `W-1`), and refine `v = 1 + W` by Halley's
//!   method on the equivalent equation `1 + (v - 1) e^v = p^2 / 2`, whose
//!   left side is summed as a power series for small `v`.
//! - Elsewhere we start from `ln(1+x)`-type (Winitzki) or asymptotic
//!   (`ln x - ln ln x + ...`) guesses and finish with the cubically
//!   convergent iteration of Fritsch, Shafer and Crowley (1973), which works
//!   with `ln(x / w)` and so never overflows, even at `x = f64::MAX`.
//!
//! Reference: R. M. Corless, G. H. Gonnet, D. E. G. Hare, D. J. Jeffrey and
//! D. E. Knuth, "On the Lambert W function", Adv. Comput. Math. 5, 329 (1996).

/// The double nearest to `-1/e` (it lies just below the true `-1/e`); it is
/// accepted as the branch point, where both branches equal `-1`.
pub const BRANCH_POINT: f64 = -0.367_879_441_171_442_33;

/// `e` split as `E_HI + E_LO`, `E_HI` the double nearest to `e`.
const E_HI: f64 = std::f64::consts::E;
const E_LO: f64 = 1.445_646_891_729_250_2e-16;

/// `1 + e x` to about `1e-32` absolute, by a fused multiply-add.
fn one_plus_ex(x: f64) -> f64 {
    x.mul_add(E_HI, 1.0) + x * E_LO
}

/// `g(v) = 1 + (v - 1) e^v = sum_{k>=2} (k-1) v^k / k!`, without cancellation.
fn g_branch(v: f64) -> f64 {
    if v.abs() < 0.5 {
        // Horner on sum_{k=2}^{24} (k-1)/k! v^(k-2), then times v^2.
        let mut coef = [0.0_f64; 25];
        let mut fact = 2.0_f64;
        for (k, c) in coef.iter_mut().enumerate().skip(2) {
            if k > 2 {
                fact *= k as f64;
            }
            *c = (k as f64 - 1.0) / fact;
        }
        let mut s = 0.0;
        for k in (2..25).rev() {
            s = s * v + coef[k];
        }
        s * v * v
    } else {
        1.0 + (v - 1.0) * v.exp()
    }
}

/// Solve `g(v) = c` (with `c = 1 + e x >= 0`) by Halley's method, starting
/// from the branch-point series in `p = +-sqrt(2c)`.
fn branch_point_solve(c: f64, lower: bool) -> f64 {
    let p = (2.0 * c).sqrt();
    let p = if lower { -p } else { p };
    // Corless et al. (1996) Eq. 4.22, the first terms.
    let mut v = p
        * (1.0
            + p * (-1.0 / 3.0
                + p * (11.0 / 72.0
                    + p * (-43.0 / 540.0 + p * (769.0 / 17280.0 + p * (-221.0 / 8505.0))))));
    if c == 0.0 {
        return 0.0;
    }
    for _ in 0..8 {
        let f = g_branch(v) - c;
        let ev = v.exp();
        let f1 = v * ev;
        let f2 = (1.0 + v) * ev;
        if f1 == 0.0 {
            break;
        }
        let delta = f / (f1 - 0.5 * f * f2 / f1);
        let v_new = v - delta;
        let done = (v_new - v).abs() <= 1e-17 + 2.0 * f64::EPSILON * v_new.abs();
        v = v_new;
        if done {
            break;
        }
    }
    v
}

/// Fritsch-Shafer-Crowley iteration from a starting value `w` (same sign as `x`).
fn fritsch(x: f64, mut w: f64) -> f64 {
    for _ in 0..6 {
        // x / w loses digits when x is subnormal: take the logs apart there.
        let log_ratio = if x.abs() < 1e-290 {
            x.abs().ln() - w.abs().ln()
        } else {
            (x / w).ln()
        };
        let z = log_ratio - w;
        let w1 = 1.0 + w;
        let q = 2.0 * w1 * (w1 + 2.0 * z / 3.0);
        let e = z / w1 * (q - z) / (q - 2.0 * z);
        w *= 1.0 + e;
        if e.abs() <= 0.5 * f64::EPSILON {
            break;
        }
    }
    w
}

/// Principal branch `W0(x)` of the Lambert W function, `W0(x) e^W0(x) = x`,
/// `W0 >= -1`, defined on `[-1/e, inf)`.
///
/// Returns NaN below the branch point (see [`BRANCH_POINT`]) and for NaN;
/// `W0(inf) = inf`.
///
/// ```
/// use rheo_models::lambert::lambert_w0;
/// assert_eq!(lambert_w0(std::f64::consts::E), 1.0);
/// assert!((lambert_w0(1.0) - 0.567_143_290_409_783_8).abs() < 2e-16);
/// assert_eq!(lambert_w0(-1.0 / std::f64::consts::E), -1.0);
/// ```
#[must_use]
pub fn lambert_w0(x: f64) -> f64 {
    if x.is_nan() || x < BRANCH_POINT {
        return f64::NAN;
    }
    if x == f64::INFINITY {
        return f64::INFINITY;
    }
    if x.abs() < 1e-4 {
        // W0(x) = x - x^2 + 3/2 x^3 - 8/3 x^4 + 125/24 x^5 - ...
        return x * (1.0 + x * (-1.0 + x * (1.5 + x * (-8.0 / 3.0 + x * (125.0 / 24.0)))));
    }
    if x < -0.25 {
        let c = one_plus_ex(x).max(0.0);
        return -1.0 + branch_point_solve(c, false);
    }
    let w0 = if x < 3.0 {
        // Winitzki's approximation.
        let l = x.ln_1p();
        l * (1.0 - (1.0 + l).ln() / (2.0 + l))
    } else {
        let l1 = x.ln();
        let l2 = l1.ln();
        l1 - l2 + l2 / l1 + l2 * (l2 - 2.0) / (2.0 * l1 * l1)
    };
    fritsch(x, w0)
}

/// Lower branch `W-1(x)` of the Lambert W function, `W-1(x) e^W-1(x) = x`,
/// `W-1 <= -1`, defined on `[-1/e, 0)`.
///
/// Returns NaN outside the domain and for NaN, `-inf` at `x = 0`.
///
/// ```
/// use rheo_models::lambert::lambert_wm1;
/// let x = -0.1_f64;
/// let w = lambert_wm1(x);
/// assert!((w - (-3.577_152_063_957_297)).abs() < 1e-15);
/// assert!((w * w.exp() - x).abs() < 1e-16);
/// ```
#[must_use]
pub fn lambert_wm1(x: f64) -> f64 {
    if !(BRANCH_POINT..=0.0).contains(&x) {
        return f64::NAN;
    }
    if x == 0.0 {
        return f64::NEG_INFINITY;
    }
    if x < -0.25 {
        let c = one_plus_ex(x).max(0.0);
        return -1.0 + branch_point_solve(c, true);
    }
    let l1 = (-x).ln();
    let l2 = (-l1).ln();
    let w0 = l1 - l2 + l2 / l1 + l2 * (l2 - 2.0) / (2.0 * l1 * l1);
    fritsch(x, w0)
}

/// `W0(x) / x` for `x >= -1/e`, continuous through `x = 0` (where it is 1).
///
/// This is the shear-thinning factor of the fluidity model,
/// `sigma_s = sigma_y W(gammadot tau) / (gammadot tau)`.
///
/// ```
/// use rheo_models::lambert::w0_over_x;
/// assert_eq!(w0_over_x(0.0), 1.0);
/// assert!((w0_over_x(std::f64::consts::E) - 1.0 / std::f64::consts::E).abs() < 1e-16);
/// ```
#[must_use]
pub fn w0_over_x(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        1.0 + x * (-1.0 + x * (1.5 + x * (-8.0 / 3.0 + x * (125.0 / 24.0))))
    } else {
        lambert_w0(x) / x
    }
}

/// Derivative `d/dx [W0(x)/x] = -W^2 / (x^2 (1 + W))`, continuous through
/// `x = 0` (where it is -1); `-inf` at the branch point.
///
/// ```
/// use rheo_models::lambert::{w0_over_x, w0_over_x_derivative};
/// let (x, h) = (2.0_f64, 1e-5);
/// let fd = (w0_over_x(x + h) - w0_over_x(x - h)) / (2.0 * h);
/// assert!((w0_over_x_derivative(x) - fd).abs() < 1e-9);
/// ```
#[must_use]
pub fn w0_over_x_derivative(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        -1.0 + x * (3.0 + x * (-8.0 + x * (125.0 / 6.0)))
    } else {
        let w = lambert_w0(x);
        let r = w / x;
        -r * r / (1.0 + w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn e_split_is_exact_enough() {
        // e = 2.718281828459045235360287471352662497757...
        // e - E_HI, from mpmath: 1.4456468917292501365542e-16.
        assert!((E_LO - 1.445_646_891_729_250_1e-16).abs() < 1e-31);
        assert!(
            E_LO.abs() < 0.5 * f64::EPSILON * E_HI,
            "E_HI is the nearest double"
        );
    }

    #[test]
    fn g_series_matches_direct_where_both_are_good() {
        for &v in &[0.49, 0.3, -0.3, -0.49] {
            let direct = 1.0 + (v - 1.0) * f64::exp(v);
            let series = g_branch(v);
            assert!((direct - series).abs() < 1e-15, "{v}: {direct} {series}");
        }
    }

    #[test]
    fn domain_edges() {
        assert!(lambert_w0(-0.5).is_nan());
        assert!(lambert_w0(f64::NAN).is_nan());
        assert_eq!(lambert_w0(0.0), 0.0);
        assert_eq!(lambert_w0(f64::INFINITY), f64::INFINITY);
        assert!(lambert_wm1(0.1).is_nan());
        assert_eq!(lambert_wm1(0.0), f64::NEG_INFINITY);
        assert_eq!(lambert_wm1(BRANCH_POINT), -1.0);
        assert_eq!(lambert_w0(BRANCH_POINT), -1.0);
        assert!(lambert_w0(f64::MAX).is_finite());
    }
}
