//! OpenCV's radial-tangential model: `plumb_bob` and `rational_polynomial`.
//!
//! With `r² = x² + y²` on the normalised image plane,
//! `radial = (1 + k1 r² + k2 r⁴ + k3 r⁶) / (1 + k4 r² + k5 r⁴ + k6 r⁶)`,
//! `x_d = x radial + 2 p1 x y + p2 (r² + 2x²)` and
//! `y_d = y radial + p1 (r² + 2y²) + 2 p2 x y` (OpenCV `projectPoints`).

use nalgebra::{Matrix2, Vector2};

use crate::UnprojectError;

/// `plumb_bob` is this model with k4 = k5 = k6 = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BrownConrady {
    /// k1..k6.
    pub k: [f64; 6],
    /// p1, p2.
    pub p: [f64; 2],
}

/// Newton iterations before undistortion gives up; it converges in under 10
/// wherever the model is invertible.
const MAX_ITERATIONS: usize = 50;

impl BrownConrady {
    pub(crate) fn plumb_bob(c: &[f64; 5]) -> Self {
        Self { k: [c[0], c[1], c[4], 0.0, 0.0, 0.0], p: [c[2], c[3]] }
    }

    pub(crate) fn rational(c: &[f64; 8]) -> Self {
        Self { k: [c[0], c[1], c[4], c[5], c[6], c[7]], p: [c[2], c[3]] }
    }

    /// Distorts normalised coordinates, with the Jacobian `d(x_d, y_d) / d(x, y)`.
    /// `None` where the rational denominator is not positive (no valid image).
    pub(crate) fn distort(&self, n: Vector2<f64>) -> Option<(Vector2<f64>, Matrix2<f64>)> {
        let [k1, k2, k3, k4, k5, k6] = self.k;
        let [p1, p2] = self.p;
        let (x, y) = (n.x, n.y);
        let r2 = x * x + y * y;
        let num = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let den = 1.0 + r2 * (k4 + r2 * (k5 + r2 * k6));
        if den <= 0.0 {
            return None;
        }
        let radial = num / den;
        let dnum = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);
        let dden = k4 + r2 * (2.0 * k5 + 3.0 * k6 * r2);
        let g = (dnum * den - num * dden) / (den * den); // d radial / d r²
        let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
        let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
        let j = Matrix2::new(
            radial + 2.0 * x * x * g + 2.0 * p1 * y + 6.0 * p2 * x,
            2.0 * x * y * g + 2.0 * p1 * x + 2.0 * p2 * y,
            2.0 * x * y * g + 2.0 * p1 * x + 2.0 * p2 * y,
            radial + 2.0 * y * y * g + 6.0 * p1 * y + 2.0 * p2 * x,
        );
        Some((Vector2::new(xd, yd), j))
    }

    /// Inverts [`distort`](Self::distort) by damped Newton iteration until the
    /// residual, scaled to pixels by `focal`, is below `tolerance_px`.
    ///
    /// The answer is accepted only where the Jacobian keeps its orientation
    /// (det > 0): beyond the radius where the model folds back, a pixel has
    /// two preimages and neither can be trusted.
    pub(crate) fn undistort(
        &self,
        target: Vector2<f64>,
        focal: f64,
        tolerance_px: f64,
    ) -> Result<Vector2<f64>, UnprojectError> {
        let mut n = target;
        let Some((mut d, mut j)) = self.distort(n) else {
            return Err(UnprojectError::OutsideFov);
        };
        let mut residual = (d - target).amax() * focal;
        for _ in 0..MAX_ITERATIONS {
            if residual < tolerance_px {
                return if j.determinant() > 0.0 { Ok(n) } else { Err(UnprojectError::OutsideFov) };
            }
            let Some(inv) = j.try_inverse() else { break };
            let step = inv * (d - target);
            // Backtrack while the step makes things worse.
            let mut scale = 1.0;
            loop {
                let candidate = n - step * scale;
                if let Some((cd, cj)) = self.distort(candidate) {
                    let cr = (cd - target).amax() * focal;
                    if cr < residual || scale < 1e-6 {
                        (n, d, j, residual) = (candidate, cd, cj, cr);
                        break;
                    }
                }
                scale *= 0.5;
                if scale < 1e-6 {
                    return Err(UnprojectError::NoConvergence { residual_px: residual });
                }
            }
        }
        if residual < tolerance_px && j.determinant() > 0.0 {
            return Ok(n);
        }
        Err(UnprojectError::NoConvergence { residual_px: residual })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// TUM fr1's coefficients: strong barrel distortion.
    const TUM1: [f64; 5] = [0.262383, -0.953104, -0.005358, 0.002628, 1.163314];

    #[test]
    fn jacobian_matches_finite_differences() {
        let m = BrownConrady::rational(&[0.5, -2.6, 0.0007, -0.0003, 1.5, 0.4, -2.4, 1.4]);
        for n in [Vector2::new(0.3, -0.2), Vector2::new(-0.7, 0.45), Vector2::new(0.01, 0.9)] {
            let (_, j) = m.distort(n).unwrap();
            let h = 1e-6;
            for c in 0..2 {
                let mut e = Vector2::zeros();
                e[c] = h;
                let fd = (m.distort(n + e).unwrap().0 - m.distort(n - e).unwrap().0) / (2.0 * h);
                assert!((fd - j.column(c)).amax() < 1e-8, "{fd} vs {}", j.column(c));
            }
        }
    }

    #[test]
    fn undistort_inverts_distort() {
        let m = BrownConrady::plumb_bob(&TUM1);
        for n in [Vector2::new(0.0, 0.0), Vector2::new(0.6, 0.45), Vector2::new(-0.62, 0.5)] {
            let (d, _) = m.distort(n).unwrap();
            let back = m.undistort(d, 517.0, 1e-9).unwrap();
            assert!((back - n).amax() < 1e-11, "{n} -> {d} -> {back}");
        }
    }

    #[test]
    fn stays_inside_the_fold() {
        // k1 < 0 alone: r_d = r (1 - 0.5 r²) peaks at r = 1/sqrt(1.5), r_d = 0.5443.
        let m = BrownConrady::plumb_bob(&[-0.5, 0.0, 0.0, 0.0, 0.0]);
        let (beyond, jb) = m.distort(Vector2::new(1.2, 0.0)).unwrap();
        assert!(jb.determinant() < 0.0, "1.2 is beyond the fold");
        // Its pixel has a preimage inside the fold, and that is the one returned.
        let n = m.undistort(beyond, 500.0, 1e-9).unwrap();
        assert!(n.norm() < 1.0 / 1.5f64.sqrt());
        assert!((m.distort(n).unwrap().0 - beyond).amax() < 1e-12);
        // A distorted radius the model never reaches has no preimage at all.
        assert!(m.undistort(Vector2::new(0.6, 0.0), 500.0, 1e-9).is_err());
    }
}
