//! Axis scales and their ticks.
//!
//! A logarithmic axis gets a labelled major tick on every power of ten in
//! its range (`10⁻³`, with Unicode superscripts) and unlabelled minor ticks
//! at 2..9 × 10^k. Where the range holds fewer than two powers of ten, the
//! multiples 2 and 5 are labelled too (all of 2..9 below half a decade).
//! Data beyond the outermost labelled tick by more than [`END_GAP`] decades
//! gets a labelled tick at 2, 3 or 5 × 10^k next to it, so that every decade
//! holding data carries a label. A linear axis gets 1-2-5 steps.

use crate::text::superscript;

/// Data farther than this many decades beyond the outermost labelled tick
/// of a log axis get a labelled tick of their own.
pub const END_GAP: f64 = 0.3;

/// One tick: labelled (major) or not (minor).
#[derive(Debug, Clone, PartialEq)]
pub struct Tick {
    /// Where, in data units.
    pub value: f64,
    /// Its label; `None` for a minor tick.
    pub label: Option<String>,
}

/// A scale from data to pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    /// The data range.
    pub lo: f64,
    /// The data range.
    pub hi: f64,
    /// Logarithmic.
    pub log: bool,
    /// The pixel of `lo`.
    pub p0: f64,
    /// The pixel of `hi`.
    pub p1: f64,
}

impl Scale {
    /// The pixel of `v` (not finite for non-positive `v` on a log scale).
    pub fn px(&self, v: f64) -> f64 {
        let f = if self.log {
            (v.log10() - self.lo.log10()) / (self.hi.log10() - self.lo.log10())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        };
        self.p0 + f * (self.p1 - self.p0)
    }

    /// Whether `v` lies in the range.
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite() && v >= self.lo && v <= self.hi && (!self.log || v > 0.0)
    }
}

/// `10^k` with a Unicode superscript exponent.
pub fn decade_label(k: i32) -> String {
    let exp: String = k
        .to_string()
        .chars()
        .filter_map(|c| superscript(if c == '-' { '−' } else { c }))
        .collect();
    format!("10{exp}")
}

/// `m × 10^k` (plain `m × 10^k` as a number for k in 0..=2).
pub fn mantissa_label(m: u32, k: i32) -> String {
    match k {
        0..=2 => format!("{}", u64::from(m) * 10u64.pow(k as u32)),
        _ => format!("{m}×{}", decade_label(k)),
    }
}

/// The ticks of a log axis over `[lo, hi]` for the plotted values `data`.
pub fn log_ticks(lo: f64, hi: f64, data: &[f64]) -> Vec<Tick> {
    let (a, b) = (lo.log10(), hi.log10());
    let (k0, k1) = (a.floor() as i32, b.ceil() as i32);
    let inside = |v: f64| v >= lo * (1.0 - 1e-12) && v <= hi * (1.0 + 1e-12);
    let decades: Vec<i32> = (k0..=k1).filter(|&k| inside(10f64.powi(k))).collect();
    let labelled_multiples: &[u32] = if decades.len() >= 2 {
        &[]
    } else if b - a < 0.5 {
        &[2, 3, 4, 5, 6, 7, 8, 9]
    } else {
        &[2, 5]
    };
    let mut ticks = Vec::new();
    for k in k0..=k1 {
        let p = 10f64.powi(k);
        if inside(p) {
            ticks.push(Tick {
                value: p,
                label: Some(decade_label(k)),
            });
        }
        for m in 2..=9u32 {
            let v = f64::from(m) * p;
            if inside(v) {
                let label = labelled_multiples
                    .contains(&m)
                    .then(|| mantissa_label(m, k));
                ticks.push(Tick { value: v, label });
            }
        }
    }
    // Ends: data well beyond the outermost labels.
    let data: Vec<f64> = data
        .iter()
        .copied()
        .filter(|v| v.is_finite() && *v > 0.0 && inside(*v))
        .collect();
    let labelled: Vec<f64> = ticks
        .iter()
        .filter(|t| t.label.is_some())
        .map(|t| t.value.log10())
        .collect();
    if let (Some(&dmin), Some(&dmax)) = (
        data.iter().min_by(|x, y| x.total_cmp(y)),
        data.iter().max_by(|x, y| x.total_cmp(y)),
    ) {
        let first = labelled.iter().copied().fold(f64::INFINITY, f64::min);
        let last = labelled.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        for (target, beyond) in [(dmin, first), (dmax, last)] {
            let t = target.log10();
            if labelled.is_empty() || (t - beyond).abs() > END_GAP {
                label_nearest(&mut ticks, t, &labelled);
            }
        }
    }
    ticks
}

/// Labels the tick at 2, 3 or 5 × 10^k nearest to `t` (a log10 value) that
/// lies at least a quarter decade from every labelled tick.
fn label_nearest(ticks: &mut [Tick], t: f64, labelled: &[f64]) {
    let best = ticks
        .iter_mut()
        .filter(|tk| tk.label.is_none())
        .filter(|tk| {
            let m = (tk.value / 10f64.powf(tk.value.log10().floor())).round() as u32;
            [2, 3, 5].contains(&m)
        })
        .filter(|tk| {
            labelled
                .iter()
                .all(|l| (l - tk.value.log10()).abs() >= 0.25)
        })
        .min_by(|x, y| {
            (x.value.log10() - t)
                .abs()
                .total_cmp(&(y.value.log10() - t).abs())
        });
    if let Some(tk) = best {
        let k = tk.value.log10().floor() as i32;
        let m = (tk.value / 10f64.powi(k)).round() as u32;
        tk.label = Some(mantissa_label(m, k));
    }
}

/// The ticks of a linear axis over `[lo, hi]`: about six labelled steps of
/// 1, 2 or 5 × 10^k and minor ticks between.
pub fn linear_ticks(lo: f64, hi: f64) -> Vec<Tick> {
    let raw = (hi - lo) / 6.0;
    if !(raw.is_finite() && raw > 0.0) {
        return Vec::new();
    }
    let p = 10f64.powf(raw.log10().floor());
    let (step, minor) = [(1.0, 5.0), (2.0, 4.0), (5.0, 5.0), (10.0, 5.0)]
        .into_iter()
        .find(|(m, _)| m * p >= raw)
        .map_or((10.0 * p, 5.0), |(m, n)| (m * p, n));
    let decimals = (-(step.log10().floor())).max(0.0) as usize;
    let sub = step / minor;
    let first = (lo / sub).ceil() as i64;
    let last = (hi / sub).floor() as i64;
    (first..=last)
        .map(|i| {
            let v = i as f64 * sub;
            let major = (v / step - (v / step).round()).abs() < 1e-6;
            let label = major.then(|| {
                let s = format!(
                    "{:.*}",
                    decimals,
                    if v.abs() < 1e-12 * step { 0.0 } else { v }
                );
                s.replace('-', "−")
            });
            Tick { value: v, label }
        })
        .collect()
}

/// The value a tick label stands for (the inverse of the labels above):
/// `10⁻³`, `2×10⁻⁴`, `0.85`, `−1`.
pub fn parse_label(s: &str) -> Option<f64> {
    let digit = |c: char| match c {
        '⁰' => Some('0'),
        '¹' => Some('1'),
        '²' => Some('2'),
        '³' => Some('3'),
        '⁴' => Some('4'),
        '⁵' => Some('5'),
        '⁶' => Some('6'),
        '⁷' => Some('7'),
        '⁸' => Some('8'),
        '⁹' => Some('9'),
        '⁻' => Some('-'),
        _ => None,
    };
    let s = s.trim().replace('−', "-");
    let (m, rest) = match s.split_once('×') {
        Some((m, rest)) => (m.parse::<f64>().ok()?, rest.to_owned()),
        None => (1.0, s.clone()),
    };
    if let Some(exp) = rest.strip_prefix("10")
        && !exp.is_empty()
        && exp.chars().all(|c| digit(c).is_some())
    {
        let e: String = exp.chars().filter_map(digit).collect();
        return Some(m * 10f64.powi(e.parse().ok()?));
    }
    if s.contains('×') {
        return None;
    }
    s.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(t: &[Tick]) -> Vec<String> {
        t.iter().filter_map(|t| t.label.clone()).collect()
    }

    #[test]
    fn every_decade_is_labelled_and_minors_fill_in() {
        let t = log_ticks(3e-6, 2e-2, &[1e-5, 1e-2]);
        assert_eq!(labels(&t), ["10⁻⁵", "10⁻⁴", "10⁻³", "10⁻²"]);
        assert!(
            t.iter()
                .any(|t| t.label.is_none() && (t.value - 5e-4).abs() < 1e-12)
        );
        assert_eq!(log_ticks(1.0, 10.0, &[]).len(), 10);
    }

    #[test]
    fn data_beyond_the_last_decade_get_a_label() {
        // Data at 2.5e-4 .. 8e-4: one decade tick (1e-3) only, so 2 and 5
        // are labelled.
        let t = log_ticks(2e-4, 1.2e-3, &[2.5e-4, 8e-4]);
        assert_eq!(labels(&t), ["2×10⁻⁴", "5×10⁻⁴", "10⁻³"]);
        // Data far below the first decade label.
        let t = log_ticks(2.2e-5, 3e-2, &[2.5e-5, 2e-2]);
        assert!(
            labels(&t).contains(&"3×10⁻⁵".to_owned()),
            "{:?}",
            labels(&t)
        );
    }

    #[test]
    fn labels_parse_back() {
        for (s, v) in [
            ("10⁻³", 1e-3),
            ("2×10⁻⁴", 2e-4),
            ("10⁰", 1.0),
            ("0.85", 0.85),
            ("−1", -1.0),
            ("300", 300.0),
        ] {
            assert_eq!(parse_label(s), Some(v), "{s}");
        }
        assert_eq!(parse_label("u = 0"), None);
    }

    #[test]
    fn linear_steps() {
        let t = linear_ticks(0.78, 1.02);
        assert_eq!(labels(&t), ["0.80", "0.85", "0.90", "0.95", "1.00"]);
        let t = linear_ticks(-1.0, 11.0);
        assert_eq!(labels(&t), ["0", "2", "4", "6", "8", "10"]);
    }
}
