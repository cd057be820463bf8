//! The analysis of a rheometer's protocols: oscillatory shear (moduli per
//! cycle, higher harmonics, the yield strain of an amplitude sweep),
//! start-up (the stress overshoot), creep (the compliance) and stress
//! sweeps (the static and dynamic yield stresses).
//!
//! Conventions: the strain is `gamma(t) = gamma_0 sin(omega t)` and the
//! stress is written `sigma(t) = sigma_m + sum_k [a_k sin(k omega t) + b_k
//! cos(k omega t)]`; the storage and loss moduli are the first harmonic's
//! parts in phase with the strain and with the rate,
//! `G' = a_1 / gamma_0 = (2 / (gamma_0 T)) int sigma sin(omega t) dt` and
//! `G'' = b_1 / gamma_0 = (2 / (gamma_0 T)) int sigma cos(omega t) dt` over a
//! whole cycle. The harmonics are fitted by linear least squares over each
//! cycle's samples (a mean, a linear drift and the first [`HARMONICS`]
//! harmonics), which is exact for a signal made of those terms at any
//! sampling of the cycle. The drift term keeps a stress that relaxes or ages
//! through the cycle out of the moduli: a linear trend over a cycle projects
//! onto `sin(omega t)` and would show as a spurious (negative) `G'`.
//!
//! ```
//! use rheo_models::oscillatory::cycle_moduli;
//! let (g0, w) = (0.01, 0.5);
//! let t: Vec<f64> = (0..40).map(|k| k as f64 * std::f64::consts::TAU / (40.0 * w)).collect();
//! // G' = 2, G'' = 0.5, a third harmonic of 10 % of the first's amplitude.
//! let s: Vec<f64> = t
//!     .iter()
//!     .map(|&t| g0 * (2.0 * (w * t).sin() + 0.5 * (w * t).cos()) + 0.1 * g0 * 2.0615528 * (3.0 * w * t).sin())
//!     .collect();
//! let m = cycle_moduli(&t, &s, g0, w).unwrap();
//! assert!((m.storage - 2.0).abs() < 1e-12 && (m.loss - 0.5).abs() < 1e-12);
//! assert!((m.i3_i1 - 0.1).abs() < 1e-7);
//! ```

use crate::error::{ModelError, Result};

/// Harmonics fitted per cycle (with the mean and the drift: `2 HARMONICS +
/// 2` coefficients).
pub const HARMONICS: usize = 5;

/// A signal over a cycle as a mean and harmonics of `omega`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonics {
    /// Mean `sigma_m` (the fitted line's value at the middle of the samples'
    /// time span).
    pub mean: f64,
    /// Drift: the slope of the linear term, per unit time.
    pub drift: f64,
    /// `a_k`, the coefficients of `sin(k omega t)`, `k = 1..=HARMONICS`.
    pub sin: [f64; HARMONICS],
    /// `b_k`, the coefficients of `cos(k omega t)`.
    pub cos: [f64; HARMONICS],
    /// Root-mean-square residual of the fit.
    pub residual: f64,
}

impl Harmonics {
    /// Amplitude of harmonic `k` (1-based), `sqrt(a_k^2 + b_k^2)`.
    pub fn amplitude(&self, k: usize) -> f64 {
        self.sin[k - 1].hypot(self.cos[k - 1])
    }
}

fn check_series(t: &[f64], y: &[f64], field: &'static str) -> Result<()> {
    if t.len() != y.len() {
        return Err(ModelError::LengthMismatch {
            field,
            expected: t.len(),
            found: y.len(),
        });
    }
    for (index, (a, b)) in t.iter().zip(y).enumerate() {
        if !a.is_finite() {
            return Err(ModelError::NonFinite {
                index,
                field: "time",
            });
        }
        if !b.is_finite() {
            return Err(ModelError::NonFinite { index, field });
        }
    }
    Ok(())
}

fn check_positive(value: f64, field: &'static str) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ModelError::NonPositive {
            index: 0,
            field,
            value,
        })
    }
}

/// Least-squares fit of `y(t)` by a mean, a linear drift and the first
/// [`HARMONICS`] harmonics of `omega`. Needs more samples than coefficients.
pub fn fit_harmonics(t: &[f64], y: &[f64], omega: f64) -> Result<Harmonics> {
    const M: usize = 2 * HARMONICS + 2;
    check_series(t, y, "signal")?;
    check_positive(omega, "omega")?;
    if t.len() <= M {
        return Err(ModelError::TooFewPoints {
            points: t.len(),
            params: M,
        });
    }
    // The drift term centred on the samples' time span and scaled by the
    // period, so that the basis stays well conditioned.
    let period = std::f64::consts::TAU / omega;
    let centre = 0.5 * (t[0] + t[t.len() - 1]);
    let basis = |t: f64| {
        let mut row = [0.0; M];
        row[0] = 1.0;
        row[M - 1] = (t - centre) / period;
        for k in 1..=HARMONICS {
            let (s, c) = (k as f64 * omega * t).sin_cos();
            row[2 * k - 1] = s;
            row[2 * k] = c;
        }
        row
    };
    // Normal equations: over a cycle the harmonics are close to orthogonal
    // and the drift is a ramp, so they are well conditioned.
    let mut a = [[0.0; M]; M];
    let mut rhs = [0.0; M];
    for (&ti, &yi) in t.iter().zip(y) {
        let row = basis(ti);
        for i in 0..M {
            rhs[i] += row[i] * yi;
            for j in 0..M {
                a[i][j] += row[i] * row[j];
            }
        }
    }
    let x = solve(a, rhs).ok_or(ModelError::TooFewDistinct {
        distinct: t.len(),
        params: M,
    })?;
    let mut sq = 0.0;
    for (&ti, &yi) in t.iter().zip(y) {
        let row = basis(ti);
        let fit: f64 = row.iter().zip(&x).map(|(r, c)| r * c).sum();
        sq += (yi - fit) * (yi - fit);
    }
    let mut h = Harmonics {
        mean: x[0],
        drift: x[M - 1] / period,
        sin: [0.0; HARMONICS],
        cos: [0.0; HARMONICS],
        residual: (sq / t.len() as f64).sqrt(),
    };
    for k in 1..=HARMONICS {
        h.sin[k - 1] = x[2 * k - 1];
        h.cos[k - 1] = x[2 * k];
    }
    Ok(h)
}

/// Gaussian elimination with partial pivoting; `None` if singular.
fn solve<const M: usize>(mut a: [[f64; M]; M], mut b: [f64; M]) -> Option<[f64; M]> {
    let scale = a
        .iter()
        .map(|r| r.iter().fold(0.0_f64, |m, v| m.max(v.abs())))
        .fold(0.0, f64::max);
    for col in 0..M {
        let pivot = (col..M).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if !(a[pivot][col].abs() > 1e-12 * scale) {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..M {
            let f = a[row][col] / a[col][col];
            for k in col..M {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; M];
    for row in (0..M).rev() {
        let s: f64 = (row + 1..M).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    Some(x)
}

/// The moduli of one cycle of oscillatory shear.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleModuli {
    /// Storage modulus `G' = a_1 / gamma_0`.
    pub storage: f64,
    /// Loss modulus `G'' = b_1 / gamma_0`.
    pub loss: f64,
    /// Ratio of the third to the first harmonic's amplitude, `I3/I1`.
    pub i3_i1: f64,
    /// Mean stress over the cycle.
    pub mean_stress: f64,
    /// Work per unit area done on the material over the cycle,
    /// `oint sigma dgamma = pi gamma_0^2 G''` (only the first harmonic does
    /// work against `gamma_0 sin(omega t)`).
    pub work: f64,
    /// Root-mean-square residual of the harmonic fit, relative to the
    /// first harmonic's amplitude.
    pub residual: f64,
}

/// The moduli of one cycle from its stress samples `sigma` at times `t`
/// (from the start of the oscillation `gamma_0 sin(omega t)`).
pub fn cycle_moduli(t: &[f64], sigma: &[f64], amplitude: f64, omega: f64) -> Result<CycleModuli> {
    check_positive(amplitude, "gamma_0")?;
    let h = fit_harmonics(t, sigma, omega)?;
    let i1 = h.amplitude(1);
    let loss = h.cos[0] / amplitude;
    Ok(CycleModuli {
        storage: h.sin[0] / amplitude,
        loss,
        i3_i1: h.amplitude(3) / i1,
        mean_stress: h.mean,
        work: std::f64::consts::PI * amplitude * amplitude * loss,
        residual: h.residual / i1,
    })
}

/// The whole cycles of a series sampled at times `t` (ascending, from the
/// oscillation's start): the index ranges of the samples with `t` in `[n T,
/// (n + 1) T)`, `T = 2 pi / omega`, for every `n` the data covers to its
/// end (a sample at or past `(n + 1) T - spacing`).
pub fn split_cycles(t: &[f64], omega: f64) -> Vec<std::ops::Range<usize>> {
    let period = std::f64::consts::TAU / omega;
    let Some(&last) = t.last() else {
        return Vec::new();
    };
    let spacing = if t.len() > 1 {
        (last - t[0]) / (t.len() - 1) as f64
    } else {
        period
    };
    let cycle_of = |x: f64| (x / period + 1e-9).floor();
    let mut out = Vec::new();
    let mut start = 0;
    while start < t.len() {
        let n = cycle_of(t[start]);
        let end = start + t[start..].iter().take_while(|&&x| cycle_of(x) == n).count();
        if last >= (n + 1.0) * period - spacing * (1.0 + 1e-9) && n >= 0.0 {
            out.push(start..end);
        }
        start = end;
    }
    out
}

/// A mean over cycles with its standard error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleMean {
    /// Mean.
    pub mean: f64,
    /// Standard error of the mean (the spread over cycles over
    /// `sqrt(cycles)`; 0 for one cycle).
    pub error: f64,
}

/// Mean and standard error of `values` (empty: `None`).
pub fn cycle_mean(values: &[f64]) -> Option<CycleMean> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let error = if n > 1 {
        let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1) as f64;
        (var / n as f64).sqrt()
    } else {
        0.0
    };
    Some(CycleMean { mean, error })
}

/// The yield strain of an amplitude sweep: the amplitude at which `G'`
/// falls below `G''`, interpolated linearly in `log gamma_0` between the
/// last amplitude with `G' > G''` and the first with `G' <= G''` (the first
/// such crossing in ascending amplitude); `None` without a crossing.
pub fn yield_strain(amplitude: &[f64], storage: &[f64], loss: &[f64]) -> Option<f64> {
    let n = amplitude.len().min(storage.len()).min(loss.len());
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| amplitude[i].total_cmp(&amplitude[j]));
    for w in order.windows(2) {
        let (i, j) = (w[0], w[1]);
        let (di, dj) = (storage[i] - loss[i], storage[j] - loss[j]);
        if di > 0.0 && dj <= 0.0 {
            let f = di / (di - dj);
            let (li, lj) = (amplitude[i].ln(), amplitude[j].ln());
            return Some((li + f * (lj - li)).exp());
        }
    }
    None
}

/// The stress overshoot of a start-up of steady shear.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Overshoot {
    /// Largest stress (after a running mean over `smooth` samples).
    pub peak_stress: f64,
    /// Strain at the peak.
    pub strain_at_peak: f64,
    /// Mean stress over the last half of the strain: the steady state the
    /// start-up reaches.
    pub steady_stress: f64,
}

/// The overshoot of `sigma(strain)` from a start-up, the stress smoothed by
/// a centred running mean over `smooth` samples (1: none).
pub fn overshoot(strain: &[f64], sigma: &[f64], smooth: usize) -> Result<Overshoot> {
    check_series(strain, sigma, "sigma")?;
    if sigma.is_empty() {
        return Err(ModelError::Empty);
    }
    let w = smooth.max(1);
    let n = sigma.len();
    let mut best = (f64::NEG_INFINITY, 0.0);
    for k in 0..n {
        let lo = k.saturating_sub(w / 2);
        let hi = (lo + w).min(n);
        let m = sigma[lo..hi].iter().sum::<f64>() / (hi - lo) as f64;
        if m > best.0 {
            best = (m, strain[k]);
        }
    }
    let half = &sigma[n / 2..];
    Ok(Overshoot {
        peak_stress: best.0,
        strain_at_peak: best.1,
        steady_stress: half.iter().sum::<f64>() / half.len() as f64,
    })
}

/// The creep compliance `J(t) = (gamma(t) - gamma(0)) / sigma_0` of a
/// creep at stress `sigma0`, for each sample.
pub fn creep_compliance(strain: &[f64], sigma0: f64) -> Result<Vec<f64>> {
    if !(sigma0.is_finite() && sigma0 != 0.0) {
        return Err(ModelError::NonPositive {
            index: 0,
            field: "sigma0",
            value: sigma0,
        });
    }
    let Some(&first) = strain.first() else {
        return Err(ModelError::Empty);
    };
    Ok(strain.iter().map(|g| (g - first) / sigma0).collect())
}

/// One step of a stress sweep: the imposed stress and the mean rate over
/// the step's second half.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepStep {
    /// Imposed stress `sigma_0`.
    pub sigma0: f64,
    /// Mean shear rate over the step's second half.
    pub rate: f64,
}

/// The static and dynamic yield stresses of a stress sweep up then down.
///
/// The rules: a step *flows* when its mean rate exceeds `threshold`. The
/// static yield stress is the lowest stress of the upward sweep from which
/// on every step flows (the stress that sets an arrested state flowing); the
/// dynamic yield stress is the lowest stress of the downward sweep that
/// still flows (below it the flow arrests). `None` for a sweep that never
/// flows (static) or never arrests on the way down (dynamic: then it is below
/// the lowest stress probed).
pub fn yield_stresses(
    up: &[SweepStep],
    down: &[SweepStep],
    threshold: f64,
) -> (Option<f64>, Option<f64>) {
    let flows = |s: &SweepStep| s.rate.abs() > threshold;
    let mut static_yield = None;
    for s in up.iter().rev() {
        if flows(s) {
            static_yield = Some(s.sigma0);
        } else {
            break;
        }
    }
    let mut dynamic_yield = None;
    let mut arrested = false;
    for s in down {
        if flows(s) {
            dynamic_yield = Some(s.sigma0);
        } else {
            arrested = true;
            break;
        }
    }
    (static_yield, if arrested { dynamic_yield } else { None })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// A signal with known mean, drift and harmonics, sampled unevenly over
    /// a cycle, is recovered to rounding.
    #[test]
    fn harmonics_of_a_synthetic_signal_are_exact() {
        let w = 0.37;
        let period = TAU / w;
        let t: Vec<f64> = (0..31)
            .map(|k| period * (k as f64 + 0.3 * ((k * 7 % 5) as f64 / 5.0)) / 31.0)
            .collect();
        let (t0, t1) = (t[0], t[t.len() - 1]);
        let (a, b) = ([1.5, 0.0, -0.3, 0.0, 0.05], [0.7, 0.2, 0.1, -0.02, 0.0]);
        let y: Vec<f64> = t
            .iter()
            .map(|&t| {
                0.25 + 0.004 * (t - 0.5 * (t0 + t1))
                    + (1..=5)
                        .map(|k| {
                            let x = k as f64 * w * t;
                            a[k - 1] * x.sin() + b[k - 1] * x.cos()
                        })
                        .sum::<f64>()
            })
            .collect();
        let h = fit_harmonics(&t, &y, w).unwrap();
        assert!((h.mean - 0.25).abs() < 1e-13, "{}", h.mean);
        assert!((h.drift - 0.004).abs() < 1e-15, "{}", h.drift);
        for k in 0..5 {
            assert!((h.sin[k] - a[k]).abs() < 1e-13, "a{}: {}", k + 1, h.sin[k]);
            assert!((h.cos[k] - b[k]).abs() < 1e-13, "b{}: {}", k + 1, h.cos[k]);
        }
        let m = cycle_moduli(&t, &y, 0.5, w).unwrap();
        assert!((m.storage - 3.0).abs() < 1e-12 && (m.loss - 1.4).abs() < 1e-12);
        assert!((m.i3_i1 - 0.1f64.hypot(0.3) / 1.5f64.hypot(0.7)).abs() < 1e-12);
        assert!((m.work - std::f64::consts::PI * 0.25 * 1.4).abs() < 1e-12);
    }

    /// The work from the loss modulus equals `oint sigma dgamma` summed by
    /// the trapezoid rule over a finely sampled cycle.
    #[test]
    fn the_work_is_the_area_of_the_lissajous_loop() {
        let (g0, w) = (0.02, 1.3);
        let n = 4000;
        let t: Vec<f64> = (0..=n).map(|k| TAU / w * k as f64 / n as f64).collect();
        let gamma: Vec<f64> = t.iter().map(|&t| g0 * (w * t).sin()).collect();
        let sigma: Vec<f64> = t
            .iter()
            .map(|&t| {
                0.8 * g0 * (w * t).sin() + 0.3 * g0 * (w * t).cos() + 0.01 * (3.0 * w * t).cos()
            })
            .collect();
        let area: f64 = (0..n)
            .map(|k| 0.5 * (sigma[k] + sigma[k + 1]) * (gamma[k + 1] - gamma[k]))
            .sum();
        let m = cycle_moduli(&t[..n], &sigma[..n], g0, w).unwrap();
        assert!(
            (m.work - area).abs() < 1e-6 * area.abs(),
            "{} vs {area}",
            m.work
        );
    }

    #[test]
    fn cycles_are_whole_and_in_order() {
        let w = TAU / 10.0; // T = 10
        let t: Vec<f64> = (0..=35).map(|k| k as f64).collect();
        let c = split_cycles(&t, w);
        assert_eq!(c, vec![0..10, 10..20, 20..30]);
        // Data ending one spacing short of a cycle's end still closes it.
        let t: Vec<f64> = (0..30).map(|k| k as f64).collect();
        assert_eq!(split_cycles(&t, w).len(), 3);
    }

    #[test]
    fn the_yield_strain_is_where_the_moduli_cross() {
        let g0 = [1e-3, 1e-2, 1e-1, 1.0];
        let gp = [10.0, 8.0, 1.0, 0.1];
        let gpp = [1.0, 2.0, 4.0, 2.0];
        let y = yield_strain(&g0, &gp, &gpp).unwrap();
        // Between 1e-2 (G' - G'' = 6) and 1e-1 (-3): 2/3 of the way in log.
        assert!((y.log10() - (-2.0 + 2.0 / 3.0)).abs() < 1e-12, "{y}");
        assert_eq!(yield_strain(&g0, &gpp, &gp), None);
    }

    #[test]
    fn the_overshoot_and_the_compliance() {
        let strain: Vec<f64> = (0..200).map(|k| k as f64 * 0.01).collect();
        let sigma: Vec<f64> = strain
            .iter()
            .map(|&g| 1.0 + 0.5 * (g / 0.1) * (1.0 - g / 0.1).exp())
            .collect();
        let o = overshoot(&strain, &sigma, 1).unwrap();
        assert!((o.strain_at_peak - 0.1).abs() < 1e-12 && (o.peak_stress - 1.5).abs() < 1e-12);
        assert!((o.steady_stress - 1.0).abs() < 1e-3);
        let j = creep_compliance(&[0.5, 0.7, 1.1], 0.2).unwrap();
        assert!((j[1] - 1.0).abs() < 1e-12 && (j[2] - 3.0).abs() < 1e-12);
        assert!(creep_compliance(&[0.0], 0.0).is_err());
    }

    #[test]
    fn yield_stresses_follow_their_rules() {
        let step = |sigma0, rate| SweepStep { sigma0, rate };
        let up = [
            step(1.0, 0.0),
            step(2.0, 1e-9),
            step(3.0, 1e-3),
            step(4.0, 1e-2),
        ];
        let down = [
            step(4.0, 1e-2),
            step(3.0, 1e-3),
            step(2.0, 1e-4),
            step(1.0, 0.0),
        ];
        assert_eq!(yield_stresses(&up, &down, 1e-6), (Some(3.0), Some(2.0)));
        let never = [step(1.0, 0.0), step(2.0, 0.0)];
        assert_eq!(yield_stresses(&never, &down[..3], 1e-6), (None, None));
    }
}
