//! Dense linear algebra of the solver: the thin SVD, the damped steps from
//! it, column norms and the covariance.

use super::Bound;
use faer::Mat;

/// Thin SVD `A = U diag(s) V^T`, sequential (no thread pool for the small
/// matrices of a fit).
fn thin_svd(a: faer::MatRef<'_, f64>) -> (Mat<f64>, Vec<f64>, Mat<f64>) {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::svd::{ComputeSvdVectors, svd, svd_scratch};
    let (n, m) = a.shape();
    let k = n.min(m);
    let mut u = Mat::<f64>::zeros(n, k);
    let mut v = Mat::<f64>::zeros(m, k);
    let mut s = faer::diag::Diag::<f64>::zeros(k);
    let par = faer::Par::Seq;
    let mut buf = MemBuffer::new(svd_scratch::<f64>(
        n,
        m,
        ComputeSvdVectors::Thin,
        ComputeSvdVectors::Thin,
        par,
        Default::default(),
    ));
    let ok = svd(
        a,
        s.as_mut(),
        Some(u.as_mut()),
        Some(v.as_mut()),
        par,
        MemStack::new(&mut buf),
        Default::default(),
    );
    if ok.is_err() {
        // The SVD did not converge (only for non-finite input): signal by NaN.
        return (u, vec![f64::NAN; k], v);
    }
    let sv = (0..k).map(|i| s.column_vector()[i]).collect();
    (u, sv, v)
}

pub(super) fn sum_sq(r: &[f64]) -> f64 {
    // Two-pass scaled sum keeps tiny residuals (NIST Lanczos1) from
    // underflow and huge ones from overflow.
    let scale = r.iter().fold(0.0_f64, |a, &x| a.max(x.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return if r.iter().all(|x| x.is_finite()) {
            0.0
        } else {
            f64::NAN
        };
    }
    let s: f64 = r.iter().map(|&x| (x / scale) * (x / scale)).sum();
    s * scale * scale
}

pub(super) fn column_norms(jac: &Mat<f64>) -> Vec<f64> {
    (0..jac.ncols())
        .map(|j| {
            (0..jac.nrows())
                .map(|i| jac[(i, j)] * jac[(i, j)])
                .sum::<f64>()
                .sqrt()
        })
        .collect()
}

pub(super) fn scaled_norm(x: &[f64], diag: &[f64]) -> f64 {
    x.iter()
        .zip(diag)
        .map(|(x, d)| (x * d) * (x * d))
        .sum::<f64>()
        .sqrt()
}

/// The damped steps of one iteration, from one SVD of the scaled Jacobian
/// of the free parameters.
pub(super) struct StepSolver {
    free: Vec<usize>,
    s: Vec<f64>,
    v: Mat<f64>,
    pub(super) ut_r: Vec<f64>,
    pub(super) s_max: f64,
}

impl StepSolver {
    pub(super) fn new(jac: &Mat<f64>, r: &[f64], free: Vec<usize>, diag: &[f64]) -> Option<Self> {
        let n = jac.nrows();
        let js = Mat::<f64>::from_fn(n, free.len(), |i, c| jac[(i, free[c])] / diag[free[c]]);
        let (u, s, v) = thin_svd(js.as_ref());
        if s.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let s_max = s.iter().fold(0.0_f64, |a, &b| a.max(b));
        let ut_r = (0..s.len())
            .map(|c| (0..n).map(|i| u[(i, c)] * r[i]).sum())
            .collect();
        Some(StepSolver {
            free,
            s,
            v,
            ut_r,
            s_max,
        })
    }

    /// Smallest damping used: keeps the step finite for a rank-deficient
    /// Jacobian.
    pub(super) fn lambda_floor(&self) -> f64 {
        f64::EPSILON * self.s_max * self.s_max
    }

    /// The trial point `clamp(p + delta(lambda))` into `out`.
    pub(super) fn trial(
        &self,
        lambda: f64,
        p: &[f64],
        bounds: &[Bound],
        diag: &[f64],
        out: &mut [f64],
    ) {
        let coef: Vec<f64> = self
            .s
            .iter()
            .zip(&self.ut_r)
            .map(|(&sk, &uk)| {
                if sk > 0.0 {
                    -sk * uk / (sk * sk + lambda)
                } else {
                    0.0
                }
            })
            .collect();
        out.copy_from_slice(p);
        for (c, &j) in self.free.iter().enumerate() {
            let ds: f64 = (0..coef.len()).map(|q| self.v[(c, q)] * coef[q]).sum();
            out[j] = bounds[j].clamp(p[j] + ds / diag[j]);
        }
    }
}

/// `(J^T J)^+` from the SVD of the column-scaled `J`, and the numerical rank.
pub(super) fn covariance_from_jacobian(jac: &Mat<f64>) -> (Vec<Vec<f64>>, usize) {
    let (n, m) = (jac.nrows(), jac.ncols());
    let d: Vec<f64> = (0..m)
        .map(|j| {
            let s = (0..n)
                .map(|i| jac[(i, j)] * jac[(i, j)])
                .sum::<f64>()
                .sqrt();
            if s > 0.0 && s.is_finite() { s } else { 1.0 }
        })
        .collect();
    let js = Mat::<f64>::from_fn(n, m, |i, j| jac[(i, j)] / d[j]);
    let (_, s, v) = thin_svd(js.as_ref());
    let s_max = s.iter().fold(0.0_f64, |a, &b| a.max(b));
    let cut = s_max * f64::EPSILON * n.max(m) as f64;
    let kept: Vec<usize> = (0..s.len()).filter(|&q| s[q] > cut).collect();
    let cov = (0..m)
        .map(|a| {
            (0..m)
                .map(|b| {
                    let c: f64 = kept
                        .iter()
                        .map(|&q| v[(a, q)] * v[(b, q)] / (s[q] * s[q]))
                        .sum();
                    c / (d[a] * d[b])
                })
                .collect()
        })
        .collect();
    (cov, kept.len())
}
