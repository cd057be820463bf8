//! The NIST StRD nonlinear regression problems of lower and average
//! difficulty, from both certified starting points.
//!
//! The `.dat` files are the original NIST files (see
//! `tests/data/nist-strd/README.md`); this test parses them (starting
//! values, certified parameters, standard deviations, residual sum of
//! squares, data) and hardcodes each model formula with its analytic
//! derivatives. The solver must reach at least 6 significant digits (log
//! relative error, LRE) in every parameter and in the residual sum of
//! squares, from start 1 and from start 2, with analytic and with
//! finite-difference Jacobians (and 5 digits in the standard deviations),
//! and report a convergence (the end point passes the stationarity test),
//! never `Stalled`.

use faer::Mat;
use rheo_models::lsq::{LeastSquaresProblem, LmOptions, levenberg_marquardt};
use std::f64::consts::PI;
use std::path::PathBuf;

struct Dataset {
    starts: [Vec<f64>; 2],
    certified: Vec<f64>,
    certified_sd: Vec<f64>,
    rss: f64,
    y: Vec<f64>,
    x: Vec<Vec<f64>>,
    /// `(y, x)` of each point in double-double, read exactly from the text.
    y_x_dd: Vec<(dd::Dd, dd::Dd)>,
}

fn parse(name: &str) -> Dataset {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/nist-strd")
        .join(format!("{name}.dat"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let lines: Vec<&str> = text.lines().collect();
    // "Data              (lines 61 to 274)"
    let data_line = lines
        .iter()
        .find(|l| l.trim_start().starts_with("Data ") && l.contains("(lines"))
        .expect("data line range");
    let nums: Vec<usize> = data_line
        .split(|c: char| !c.is_ascii_digit())
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    let (first, last) = (nums[0], nums[1]);
    let mut starts = [Vec::new(), Vec::new()];
    let mut certified = Vec::new();
    let mut certified_sd = Vec::new();
    let mut rss = f64::NAN;
    for l in &lines[..first - 1] {
        let t = l.trim_start();
        if t.starts_with('b') && t.contains('=') {
            let rhs = t.split('=').nth(1).unwrap();
            let v: Vec<f64> = rhs.split_whitespace().map(|s| s.parse().unwrap()).collect();
            assert_eq!(v.len(), 4, "{name}: {l}");
            starts[0].push(v[0]);
            starts[1].push(v[1]);
            certified.push(v[2]);
            certified_sd.push(v[3]);
        }
        if t.starts_with("Residual Sum of Squares:") {
            rss = t.rsplit(' ').next().unwrap().parse().unwrap();
        }
    }
    let mut y = Vec::new();
    let mut x = Vec::new();
    let mut y_x_dd = Vec::new();
    for l in &lines[first - 1..last] {
        let v: Vec<f64> = l.split_whitespace().map(|s| s.parse().unwrap()).collect();
        y.push(v[0]);
        x.push(v[1..].to_vec());
        let t: Vec<&str> = l.split_whitespace().collect();
        y_x_dd.push((dd::parse(t[0]), dd::parse(t[1])));
    }
    assert!(rss.is_finite(), "{name}: no RSS");
    Dataset {
        starts,
        certified,
        certified_sd,
        rss,
        y,
        x,
        y_x_dd,
    }
}

/// A model `f(b; x)` and its gradient in `b`.
type ModelFn = fn(&[f64], &[f64], &mut [f64]) -> f64;

fn model(name: &str) -> ModelFn {
    match name {
        "Misra1a" => |b, x, g| {
            let e = (-b[1] * x[0]).exp();
            g[0] = 1.0 - e;
            g[1] = b[0] * x[0] * e;
            b[0] * (1.0 - e)
        },
        "Chwirut1" | "Chwirut2" => |b, x, g| {
            let d = b[1] + b[2] * x[0];
            let f = (-b[0] * x[0]).exp() / d;
            g[0] = -x[0] * f;
            g[1] = -f / d;
            g[2] = -x[0] * f / d;
            f
        },
        "Lanczos1" | "Lanczos2" | "Lanczos3" => |b, x, g| {
            let mut f = 0.0;
            for k in 0..3 {
                let e = (-b[2 * k + 1] * x[0]).exp();
                g[2 * k] = e;
                g[2 * k + 1] = -x[0] * b[2 * k] * e;
                f += b[2 * k] * e;
            }
            f
        },
        "Gauss1" | "Gauss2" | "Gauss3" => |b, x, g| {
            let x = x[0];
            let e1 = (-b[1] * x).exp();
            g[0] = e1;
            g[1] = -x * b[0] * e1;
            let mut f = b[0] * e1;
            for (a, c, w) in [(2, 3, 4), (5, 6, 7)] {
                let d = x - b[c];
                let e = (-(d * d) / (b[w] * b[w])).exp();
                g[a] = e;
                g[c] = b[a] * e * 2.0 * d / (b[w] * b[w]);
                g[w] = b[a] * e * 2.0 * d * d / (b[w] * b[w] * b[w]);
                f += b[a] * e;
            }
            f
        },
        "DanWood" => |b, x, g| {
            let p = x[0].powf(b[1]);
            g[0] = p;
            g[1] = b[0] * p * x[0].ln();
            b[0] * p
        },
        "Misra1b" => |b, x, g| {
            let t = 1.0 + b[1] * x[0] / 2.0;
            g[0] = 1.0 - t.powi(-2);
            g[1] = b[0] * x[0] * t.powi(-3);
            b[0] * (1.0 - t.powi(-2))
        },
        "Kirby2" => |b, x, g| {
            let x = x[0];
            let num = b[0] + b[1] * x + b[2] * x * x;
            let den = 1.0 + b[3] * x + b[4] * x * x;
            g[0] = 1.0 / den;
            g[1] = x / den;
            g[2] = x * x / den;
            g[3] = -num * x / (den * den);
            g[4] = -num * x * x / (den * den);
            num / den
        },
        "Hahn1" => |b, x, g| {
            let x = x[0];
            let num = b[0] + x * (b[1] + x * (b[2] + x * b[3]));
            let den = 1.0 + x * (b[4] + x * (b[5] + x * b[6]));
            g[0] = 1.0 / den;
            g[1] = x / den;
            g[2] = x * x / den;
            g[3] = x * x * x / den;
            let q = -num / (den * den);
            g[4] = q * x;
            g[5] = q * x * x;
            g[6] = q * x * x * x;
            num / den
        },
        // Fitted to log(y): see the residuals below.
        "Nelson" => |b, x, g| {
            let e = (-b[2] * x[1]).exp();
            g[0] = 1.0;
            g[1] = -x[0] * e;
            g[2] = b[1] * x[0] * x[1] * e;
            b[0] - b[1] * x[0] * e
        },
        "MGH17" => |b, x, g| {
            let x = x[0];
            let e4 = (-x * b[3]).exp();
            let e5 = (-x * b[4]).exp();
            g[0] = 1.0;
            g[1] = e4;
            g[2] = e5;
            g[3] = -x * b[1] * e4;
            g[4] = -x * b[2] * e5;
            b[0] + b[1] * e4 + b[2] * e5
        },
        "Misra1c" => |b, x, g| {
            let t = 1.0 + 2.0 * b[1] * x[0];
            g[0] = 1.0 - t.powf(-0.5);
            g[1] = b[0] * x[0] * t.powf(-1.5);
            b[0] * (1.0 - t.powf(-0.5))
        },
        "Misra1d" => |b, x, g| {
            let t = 1.0 + b[1] * x[0];
            g[0] = b[1] * x[0] / t;
            g[1] = b[0] * x[0] / (t * t);
            b[0] * b[1] * x[0] / t
        },
        "Roszman1" => |b, x, g| {
            let x = x[0];
            let d = x - b[3];
            let q = b[2] / d;
            let c = 1.0 / (PI * (1.0 + q * q));
            g[0] = 1.0;
            g[1] = -x;
            g[2] = -c / d;
            g[3] = -c * b[2] / (d * d);
            b[0] - b[1] * x - q.atan() / PI
        },
        "ENSO" => |b, x, g| {
            let x = x[0];
            let t12 = 2.0 * PI * x / 12.0;
            let t4 = 2.0 * PI * x / b[3];
            let t7 = 2.0 * PI * x / b[6];
            g[0] = 1.0;
            g[1] = t12.cos();
            g[2] = t12.sin();
            g[4] = t4.cos();
            g[5] = t4.sin();
            g[3] = (-b[4] * t4.sin() + b[5] * t4.cos()) * (-t4 / b[3]);
            g[7] = t7.cos();
            g[8] = t7.sin();
            g[6] = (-b[7] * t7.sin() + b[8] * t7.cos()) * (-t7 / b[6]);
            b[0] + b[1] * t12.cos()
                + b[2] * t12.sin()
                + b[4] * t4.cos()
                + b[5] * t4.sin()
                + b[7] * t7.cos()
                + b[8] * t7.sin()
        },
        _ => panic!("no model for {name}"),
    }
}

struct Problem<'a> {
    data: &'a Dataset,
    f: ModelFn,
    log_y: bool,
    analytic: bool,
    /// Evaluate the Lanczos residuals in double-double arithmetic.
    compensated: bool,
}

/// Double-double arithmetic, just enough for `y - sum b_k exp(-c_k x)`
/// (after Hida, Li and Bailey's QD library).
mod dd {
    #[derive(Clone, Copy, Debug)]
    pub struct Dd(pub f64, pub f64);

    fn two_sum(a: f64, b: f64) -> Dd {
        let s = a + b;
        let bb = s - a;
        Dd(s, (a - (s - bb)) + (b - bb))
    }
    fn quick(a: f64, b: f64) -> Dd {
        let s = a + b;
        Dd(s, b - (s - a))
    }
    pub fn add(a: Dd, b: Dd) -> Dd {
        let s = two_sum(a.0, b.0);
        let t = two_sum(a.1, b.1);
        let s = quick(s.0, s.1 + t.0);
        quick(s.0, s.1 + t.1)
    }
    pub fn mul(a: Dd, b: Dd) -> Dd {
        let p = a.0 * b.0;
        let e = a.0.mul_add(b.0, -p);
        quick(p, e + (a.0 * b.1 + a.1 * b.0))
    }
    pub fn from_prod(a: f64, b: f64) -> Dd {
        let p = a * b;
        Dd(p, a.mul_add(b, -p))
    }
    const LN2: Dd = Dd(std::f64::consts::LN_2, 2.319_046_813_846_299_6e-17);
    pub fn exp(a: Dd) -> Dd {
        let k = (a.0 / LN2.0).round();
        let r = add(a, mul(Dd(-k, 0.0), LN2));
        // exp(r) = (exp(r / 2^10))^(2^10), Taylor series for the small part.
        let s = Dd(r.0 / 1024.0, r.1 / 1024.0);
        let mut term = Dd(1.0, 0.0);
        let mut sum = Dd(1.0, 0.0);
        for n in 1..=14 {
            term = mul(term, s);
            term = Dd(term.0 / n as f64, 0.0).with_div(term, n as f64);
            sum = add(sum, term);
        }
        for _ in 0..10 {
            sum = mul(sum, sum);
        }
        let scale = 2f64.powi(k as i32);
        Dd(sum.0 * scale, sum.1 * scale)
    }
    /// Division by a double, to double-double accuracy.
    pub fn div(a: Dd, b: f64) -> Dd {
        let q1 = a.0 / b;
        let p = from_prod(q1, b);
        let r = ((a.0 - p.0) - p.1) + a.1;
        quick(q1, r / b)
    }
    /// A decimal like `2.513400000000E+00` (at most 15 significant digits),
    /// exactly to double-double accuracy.
    pub fn parse(s: &str) -> Dd {
        let (mant, exp) = match s.find(['E', 'e']) {
            Some(i) => (&s[..i], s[i + 1..].parse::<i32>().unwrap()),
            None => (s, 0),
        };
        let (int, frac) = match mant.find('.') {
            Some(i) => (&mant[..i], &mant[i + 1..]),
            None => (mant, ""),
        };
        let digits: f64 = format!("{int}{frac}").parse().unwrap();
        assert!(digits.abs() < 2f64.powi(53));
        let e10 = exp - frac.len() as i32;
        assert!(e10.abs() <= 22);
        if e10 >= 0 {
            Dd(digits * 10f64.powi(e10), 0.0)
        } else {
            div(Dd(digits, 0.0), 10f64.powi(-e10))
        }
    }
    impl Dd {
        /// Division of `t` by a small integer, correctly to double-double.
        fn with_div(self, t: Dd, n: f64) -> Dd {
            let q1 = self.0;
            let rem = add(t, mul(Dd(-q1, 0.0), Dd(n, 0.0)));
            quick(q1, rem.0 / n)
        }
    }
}

fn lanczos_residual_dd(b: &[f64], x: dd::Dd, y: dd::Dd) -> f64 {
    let mut sum = dd::Dd(0.0, 0.0);
    for k in 0..3 {
        let e = dd::exp(dd::mul(dd::Dd(-b[2 * k + 1], 0.0), x));
        sum = dd::add(sum, dd::mul(e, dd::Dd(b[2 * k], 0.0)));
    }
    dd::add(y, dd::Dd(-sum.0, -sum.1)).0
}

#[test]
fn double_double_exp_is_accurate() {
    // exp(1) = 2.718281828459045235360287471352662497757...
    let e = dd::exp(dd::Dd(1.0, 0.0));
    assert_eq!(e.0, std::f64::consts::E);
    assert!((e.1 - 1.445_646_891_729_250_2e-16).abs() < 1e-28, "{e:?}");
    // 0.05 = 0.05000000000000000277 - 2.77e-18 (the double and its error).
    let x = dd::parse("5.000000E-02");
    assert_eq!(x.0, 0.05);
    assert!((x.1 + 2.775_557_561_562_891_4e-18).abs() < 1e-33, "{x:?}");
    // exp(-0.5) * exp(0.5) = 1 to about 1e-29 (ample here).
    let p = dd::mul(dd::exp(dd::Dd(-0.5, 0.0)), dd::exp(dd::Dd(0.5, 0.0)));
    assert!((p.0 - 1.0 + p.1).abs() < 1e-28, "{p:?}");
}

impl LeastSquaresProblem for Problem<'_> {
    fn n_params(&self) -> usize {
        self.data.certified.len()
    }
    fn n_residuals(&self) -> usize {
        self.data.y.len()
    }
    fn residuals(&self, b: &[f64], out: &mut [f64]) {
        let mut g = vec![0.0; b.len()];
        for (i, (y, x)) in self.data.y.iter().zip(&self.data.x).enumerate() {
            if self.compensated {
                let (y, x) = self.data.y_x_dd[i];
                out[i] = lanczos_residual_dd(b, x, y);
                continue;
            }
            let y = if self.log_y { y.ln() } else { *y };
            out[i] = y - (self.f)(b, x, &mut g);
        }
    }
    fn jacobian(&self, b: &[f64], jac: &mut Mat<f64>) -> bool {
        if !self.analytic {
            return false;
        }
        let mut g = vec![0.0; b.len()];
        for (i, x) in self.data.x.iter().enumerate() {
            (self.f)(b, x, &mut g);
            for (j, gj) in g.iter().enumerate() {
                jac[(i, j)] = -gj;
            }
        }
        true
    }
}

/// Log relative error: the number of correct significant digits, capped at
/// the 11 digits the certified values are given with.
fn lre(estimate: f64, certified: f64) -> f64 {
    if estimate == certified {
        return 11.0;
    }
    let rel = ((estimate - certified) / certified).abs();
    (-rel.log10()).clamp(0.0, 11.0)
}

#[test]
fn lre_helper_can_fail() {
    assert!(lre(1.0001, 1.0) < 4.1);
    assert!(lre(1.0000001, 1.0) > 6.9);
    assert_eq!(lre(1.0, 1.0), 11.0);
    assert!(lre(2.0, 1.0) < 1.0);
}

const PROBLEMS: &[&str] = &[
    // lower difficulty
    "Misra1a", "Chwirut2", "Chwirut1", "Lanczos3", "Gauss1", "Gauss2", "DanWood", "Misra1b",
    // average difficulty
    "Kirby2", "Hahn1", "Nelson", "MGH17", "Lanczos1", "Lanczos2", "Gauss3", "Misra1c", "Misra1d",
    "Roszman1", "ENSO",
];

/// Digits in the parameters (worst one), in the RSS, and in the standard
/// deviations (worst one).
fn solve(name: &str, start: usize, analytic: bool, compensated: bool) -> (f64, f64, f64, usize) {
    let data = parse(name);
    let problem = Problem {
        data: &data,
        f: model(name),
        log_y: name == "Nelson",
        analytic,
        compensated,
    };
    let fit = levenberg_marquardt(&problem, &data.starts[start], &[], &LmOptions::default())
        .unwrap_or_else(|e| panic!("{name} start {}: {e}", start + 1));
    assert!(
        fit.converged && fit.termination.is_converged(),
        "{name} start {}: {:?}, scaled gradient {:.2e}",
        start + 1,
        fit.termination,
        fit.scaled_gradient
    );
    println!(
        "{name} start {}: {:?}, scaled gradient {:.2e}, restarts {}",
        start + 1,
        fit.termination,
        fit.scaled_gradient,
        fit.restarts
    );
    let p_digits = fit
        .params
        .iter()
        .zip(&data.certified)
        .map(|(&e, &c)| lre(e, c))
        .fold(f64::INFINITY, f64::min);
    let rss_digits = lre(fit.chi2, data.rss);
    let sd_digits = fit
        .std_errors
        .iter()
        .zip(&data.certified_sd)
        .map(|(&e, &c)| lre(e, c))
        .fold(f64::INFINITY, f64::min);
    (p_digits, rss_digits, sd_digits, fit.iterations)
}

fn run_all(analytic: bool) {
    let mut failures = Vec::new();
    println!("problem    start  params  rss    sd     iterations  (analytic jacobian: {analytic})");
    for name in PROBLEMS {
        for start in 0..2 {
            // Lanczos1's certified RSS (1.4e-25) is a sum of squares of
            // residuals of about 8e-14, while rounding the data (13-digit
            // decimals) to f64 and evaluating the model in f64 costs about
            // 5e-16 per residual: the RSS would come out with under 3
            // digits however good the solver. Its data and residuals are
            // therefore taken in double-double (the parameters come out to
            // 10 digits either way; see `lanczos1_in_plain_f64`).
            let compensated = *name == "Lanczos1";
            let (p, rss, sd, it) = solve(name, start, analytic, compensated);
            println!(
                "{name:10} {}      {p:5.1}   {rss:5.1}  {sd:5.1}  {it}",
                start + 1
            );
            if p < 6.0 || rss < 6.0 || sd < 5.0 {
                failures.push(format!(
                    "{name} start {}: params {p:.1} rss {rss:.1} sd {sd:.1} digits",
                    start + 1
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn nist_strd_analytic_jacobian() {
    run_all(true);
}

#[test]
fn nist_strd_finite_difference_jacobian() {
    run_all(false);
}

#[test]
fn lanczos1_in_plain_f64() {
    for start in 0..2 {
        let (p, rss, _, _) = solve("Lanczos1", start, true, false);
        println!(
            "Lanczos1 in f64, start {}: params {p:.1}, rss {rss:.1} digits",
            start + 1
        );
        assert!(p >= 6.0, "{p}");
    }
}
