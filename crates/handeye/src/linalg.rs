//! The dense solves, on faer: SVD null spaces, least squares, SPD systems.

use faer::Mat;
use faer::linalg::solvers::{Solve, SolveLstsq};

/// A row-major matrix being assembled, handed to faer whole.
pub(crate) struct Rows {
    pub ncols: usize,
    pub data: Vec<f64>,
}

impl Rows {
    pub fn new(ncols: usize) -> Self {
        Self { ncols, data: Vec::new() }
    }

    pub fn push(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.ncols);
        self.data.extend_from_slice(row);
    }

    pub fn nrows(&self) -> usize {
        self.data.len() / self.ncols
    }

    fn mat(&self) -> Mat<f64> {
        Mat::from_fn(self.nrows(), self.ncols, |i, j| self.data[i * self.ncols + j])
    }
}

/// The right singular vector of the smallest singular value, and all singular
/// values (descending). `None` if the SVD fails to converge.
pub(crate) fn null_vector(a: &Rows) -> Option<(Vec<f64>, Vec<f64>)> {
    let svd = a.mat().thin_svd().ok()?;
    let n = a.ncols;
    let s: Vec<f64> = (0..n.min(a.nrows())).map(|i| svd.S().column_vector()[i]).collect();
    let v = svd.V();
    Some(((0..n).map(|i| v[(i, n - 1)]).collect(), s))
}

/// The right singular vectors of the `k` smallest singular values (last first).
pub(crate) fn smallest_right_vectors(a: &Rows, k: usize) -> Option<Vec<Vec<f64>>> {
    let svd = a.mat().thin_svd().ok()?;
    let n = a.ncols;
    let v = svd.V();
    Some((0..k).map(|c| (0..n).map(|i| v[(i, n - 1 - c)]).collect()).collect())
}

/// Singular values of a matrix, descending.
pub(crate) fn singular_values(a: &Rows) -> Option<Vec<f64>> {
    a.mat().singular_values().ok()
}

/// The minimum-norm least-squares solution of `A x = b` (SVD pseudo-inverse,
/// singular values below 1e-12 of the largest treated as zero), so a
/// direction the equations do not constrain comes out as zero, not as noise
/// amplified without bound. Falls back to Householder QR if the SVD fails.
pub(crate) fn lstsq(a: &Rows, b: &[f64]) -> Vec<f64> {
    let m = a.mat();
    let rhs = Mat::from_fn(b.len(), 1, |i, _| b[i]);
    let Ok(svd) = m.thin_svd() else {
        let x = m.qr().solve_lstsq(&rhs);
        return (0..a.ncols).map(|i| x[(i, 0)]).collect();
    };
    let (u, s, v) = (svd.U(), svd.S().column_vector(), svd.V());
    let k = s.nrows();
    let smax = (0..k).map(|i| s[i]).fold(0.0, f64::max);
    let mut x = vec![0.0; a.ncols];
    for c in 0..k {
        if s[c] <= 1e-12 * smax {
            continue;
        }
        let coef = (0..b.len()).map(|i| u[(i, c)] * b[i]).sum::<f64>() / s[c];
        for (j, xj) in x.iter_mut().enumerate() {
            *xj += coef * v[(j, c)];
        }
    }
    x
}

/// Solves the symmetric positive definite `H x = g` (Cholesky); `None` if not SPD.
pub(crate) fn solve_spd(h: &[f64], n: usize, g: &[f64]) -> Option<Vec<f64>> {
    let m = Mat::from_fn(n, n, |i, j| h[i * n + j]);
    let llt = m.llt(faer::Side::Lower).ok()?;
    let rhs = Mat::from_fn(n, 1, |i, _| g[i]);
    let x = llt.solve(&rhs);
    Some((0..n).map(|i| x[(i, 0)]).collect())
}

/// Eigenvalues (ascending) and eigenvectors (columns, row-major `n x n`) of a symmetric matrix.
pub(crate) fn symmetric_eigen(h: &[f64], n: usize) -> Option<(Vec<f64>, Vec<f64>)> {
    let m = Mat::from_fn(n, n, |i, j| h[i * n + j]);
    let e = m.self_adjoint_eigen(faer::Side::Lower).ok()?;
    let (vals, vecs) = (e.S().column_vector(), e.U());
    Some(((0..n).map(|i| vals[i]).collect(), (0..n * n).map(|k| vecs[(k / n, k % n)]).collect()))
}

/// The inverse of a symmetric positive definite matrix; `None` if not SPD.
pub(crate) fn inverse_spd(h: &[f64], n: usize) -> Option<Vec<f64>> {
    let m = Mat::from_fn(n, n, |i, j| h[i * n + j]);
    let llt = m.llt(faer::Side::Lower).ok()?;
    let inv = llt.solve(Mat::<f64>::identity(n, n));
    Some((0..n * n).map(|k| inv[(k / n, k % n)]).collect())
}
