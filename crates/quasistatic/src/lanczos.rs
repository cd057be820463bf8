//! The lowest vibrational modes of a large network by shift-invert Lanczos
//! on its sparse Hessian, for packings beyond the dense limit.
//!
//! The operator is the pseudo-inverse `H^+` on the subspace orthogonal to
//! the two uniform translations (the exact zero modes): for `b` orthogonal
//! to them, the system with the first network disk pinned (the same sparse
//! Cholesky factor as [`Hessian::moduli`]) has a solution `x` with that
//! disk's displacement zero; the pinned disk's own rows hold as well, since
//! `H x` and `b` both have zero total force. Projecting `x` orthogonal to the
//! translations gives `H^+ b`. The largest eigenvalues `theta` of `H^+` are
//! `1 / lambda` of the lowest modes of `H`, found by Lanczos with full
//! reorthogonalisation; a Ritz pair counts as converged when its residual
//! `|H^+ y - theta y|` is below `tolerance theta`.

use crate::QuasistaticError;
use crate::hessian::Hessian;
use faer::linalg::solvers::Solve;
use faer::sparse::SparseColMat;
use faer::{Mat, Side};
use serde::{Deserialize, Serialize};

/// Relative residual at which a Ritz pair is converged.
pub const LANCZOS_TOLERANCE: f64 = 1e-10;

/// The lowest `k` modes of the network's Hessian (unit masses: the
/// eigenvalues are `omega^2`), translations excluded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LowModes {
    /// The lowest eigenvalues, ascending.
    pub eigenvalues: Vec<f64>,
    /// The participation ratio of each mode (as [`crate::Modes`]).
    pub participation: Vec<f64>,
    /// Relative residual `|H^+ y - theta y| / theta` of each Ritz pair.
    pub residuals: Vec<f64>,
    /// Lanczos vectors built.
    pub iterations: usize,
}

impl LowModes {
    /// The `k` lowest modes of `hessian`'s rigid network.
    pub fn lanczos(hessian: &Hessian, k: usize) -> Result<Self, QuasistaticError> {
        let net = hessian.network();
        if net.mobile < 2 {
            return Err(QuasistaticError::NoNetwork {
                n: hessian.particles(),
            });
        }
        let dof = 2 * net.mobile;
        if k == 0 || k + 2 > dof {
            return Err(QuasistaticError::OutOfRange {
                field: "modes.lowest",
                value: k as f64,
                allowed: "at least 1 and at most the network's degrees of freedom minus the two translations",
            });
        }
        let pinned = dof - 2;
        let h = SparseColMat::<usize, f64>::try_new_from_triplets(
            pinned,
            pinned,
            &hessian.triplets(&net, 2),
        )
        .expect("indices within the matrix");
        let llt = h
            .sp_cholesky(Side::Lower)
            .map_err(|_| QuasistaticError::NotPositiveDefinite { mobile: net.mobile })?;
        // H^+ b for b orthogonal to the translations.
        let apply = |b: &[f64]| -> Vec<f64> {
            let rhs = Mat::from_fn(pinned, 1, |r, _| b[r + 2]);
            let x = llt.solve(&rhs);
            let mut out = vec![0.0; dof];
            for r in 0..pinned {
                out[r + 2] = x[(r, 0)];
            }
            project(&mut out);
            out
        };
        let max_steps = (dof - 2).min(4 * k + 200);
        let mut basis: Vec<Vec<f64>> = Vec::new();
        let (mut alpha, mut beta) = (Vec::<f64>::new(), Vec::<f64>::new());
        // A deterministic start with weight on every mode.
        let mut v: Vec<f64> = (0..dof)
            .map(|i| ((i as f64 + 1.0) * 0.618_033_988_749_895).fract() - 0.5)
            .collect();
        project(&mut v);
        normalise(&mut v);
        loop {
            let mut w = apply(&v);
            let a = dot(&w, &v);
            axpy(&mut w, -a, &v);
            if let (Some(prev), Some(&b)) = (basis.last(), beta.last()) {
                axpy(&mut w, -b, prev);
            }
            basis.push(v);
            alpha.push(a);
            // Full reorthogonalisation, twice.
            for _ in 0..2 {
                for q in &basis {
                    let c = dot(&w, q);
                    axpy(&mut w, -c, q);
                }
            }
            let b = dot(&w, &w).sqrt();
            let m = basis.len();
            // An invariant subspace or the last vector ends the run; the
            // Ritz pairs are checked every 10 vectors from k + 10 on.
            let last = m == max_steps || b <= 1e-14 * alpha[0].abs();
            if last || (m >= k + 10 && m.is_multiple_of(10)) {
                let (theta, s) = tridiagonal_eigen(&alpha, &beta)?;
                // Ritz residual |beta_m s_{m,i}| for the k largest theta.
                let top: Vec<usize> = (0..m).rev().take(k).collect();
                let residual: Vec<f64> = top
                    .iter()
                    .map(|&i| (b * s[(m - 1, i)]).abs() / theta[i].abs())
                    .collect();
                let done = top.len() == k && residual.iter().all(|&r| r < LANCZOS_TOLERANCE);
                if done || last {
                    if !done {
                        return Err(QuasistaticError::Eigen);
                    }
                    let mut eigenvalues = Vec::with_capacity(k);
                    let mut participation = Vec::with_capacity(k);
                    for &i in &top {
                        let mut y = vec![0.0; dof];
                        for (j, q) in basis.iter().enumerate() {
                            axpy(&mut y, s[(j, i)], q);
                        }
                        normalise(&mut y);
                        eigenvalues.push(1.0 / theta[i]);
                        let s4: f64 = (0..net.mobile)
                            .map(|d| (y[2 * d].powi(2) + y[2 * d + 1].powi(2)).powi(2))
                            .sum();
                        participation.push(1.0 / (net.mobile as f64 * s4));
                    }
                    return Ok(Self {
                        eigenvalues,
                        participation,
                        residuals: residual,
                        iterations: m,
                    });
                }
            }
            beta.push(b);
            v = w;
            v.iter_mut().for_each(|x| *x /= b);
        }
    }
}

/// Eigenvalues (ascending) and eigenvectors of the symmetric tridiagonal
/// matrix with diagonal `alpha` and off-diagonal `beta`.
fn tridiagonal_eigen(
    alpha: &[f64],
    beta: &[f64],
) -> Result<(Vec<f64>, Mat<f64>), QuasistaticError> {
    let m = alpha.len();
    let t = Mat::from_fn(m, m, |r, c| {
        if r == c {
            alpha[r]
        } else if r + 1 == c {
            beta[r]
        } else if c + 1 == r {
            beta[c]
        } else {
            0.0
        }
    });
    let eig = t
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| QuasistaticError::Eigen)?;
    let s = eig.S().column_vector();
    let theta = (0..m).map(|i| s[i]).collect();
    Ok((theta, eig.U().to_owned()))
}

/// Removes the uniform translations (the mean x and mean y displacement).
fn project(v: &mut [f64]) {
    let n = (v.len() / 2) as f64;
    let (mx, my) = v
        .chunks_exact(2)
        .fold((0.0, 0.0), |(x, y), c| (x + c[0], y + c[1]));
    for c in v.chunks_exact_mut(2) {
        c[0] -= mx / n;
        c[1] -= my / n;
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    y.iter_mut().zip(x).for_each(|(y, x)| *y += a * x);
}

fn normalise(v: &mut [f64]) {
    let n = dot(v, v).sqrt();
    v.iter_mut().for_each(|x| *x /= n);
}
