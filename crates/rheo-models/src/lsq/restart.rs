//! Deterministic restart points for a descent that stalled.
//!
//! Restart `k = 1, 2, ...` moves each parameter by a factor `10^(s_j d_k)`
//! (a parameter at zero moves to `s_j 10^(d_k - 1)`), with signs `s_j = +-1`
//! from a fixed hash of `(k, j)`, the pattern mirrored on every second
//! restart, and `d_k = ceil(k / 2)` decades for flat parameters (an
//! exponential rate far outside the data needs decades, and both
//! directions are tried at each size). When some parameters are flat the
//! others stay put (they are fitted already); when none is, every parameter
//! moves by `0.1 d_k` decades times a hashed magnitude in `[0.5, 1]`.
//! A move that leaves the bounds is mirrored, then clamped.

use super::Bound;

/// SplitMix64 finaliser: a fixed, platform-independent hash.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The `k`-th restart point (`k >= 1`) around `p`, given which parameters
/// are flat.
pub(super) fn restart_point(p: &[f64], flat: &[bool], k: usize, bounds: &[Bound]) -> Vec<f64> {
    let any_flat = flat.contains(&true);
    let pair = k.div_ceil(2);
    let decades = pair as f64;
    p.iter()
        .enumerate()
        .map(|(j, &x)| {
            if any_flat && !flat[j] {
                return x;
            }
            let h = mix(((pair as u64) << 32) ^ j as u64);
            let mut sign = if h & 1 == 0 { 1.0 } else { -1.0 };
            if k.is_multiple_of(2) {
                sign = -sign;
            }
            let size = if any_flat {
                decades
            } else {
                // Magnitude in [0.5, 1] from the upper bits.
                let u = (h >> 11) as f64 / (1u64 << 53) as f64;
                0.1 * decades * (0.5 + 0.5 * u)
            };
            let moved = |s: f64| {
                if x == 0.0 {
                    s * 10f64.powf(size - 1.0)
                } else {
                    x * 10f64.powf(s * size)
                }
            };
            let b = bounds[j];
            let mut y = moved(sign);
            if !b.contains(y) {
                y = moved(-sign);
            }
            b.clamp(y)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_parameters_move_by_decades_both_ways() {
        let p = [2.0, 1000.0];
        let flat = [false, true];
        let b = [Bound::FREE; 2];
        let a = restart_point(&p, &flat, 1, &b);
        let c = restart_point(&p, &flat, 2, &b);
        assert_eq!(a[0], 2.0);
        let ratios = [a[1] / 1000.0, c[1] / 1000.0];
        assert!(
            ratios.iter().any(|&r| (r - 10.0).abs() < 1e-9),
            "{ratios:?}"
        );
        assert!(
            ratios.iter().any(|&r| (r - 0.1).abs() < 1e-12),
            "{ratios:?}"
        );
        let e = restart_point(&p, &flat, 3, &b);
        assert!((e[1] / 1000.0 - 100.0).abs() < 1e-6 || (e[1] / 1000.0 - 0.01).abs() < 1e-12);
    }

    #[test]
    fn bounds_are_respected() {
        let p = [0.0, 1.0];
        let b = [Bound::NON_NEGATIVE, Bound::new(0.5, 2.0)];
        for k in 1..10 {
            let q = restart_point(&p, &[true, true], k, &b);
            assert!(b[0].contains(q[0]) && b[1].contains(q[1]), "{q:?}");
        }
    }
}
