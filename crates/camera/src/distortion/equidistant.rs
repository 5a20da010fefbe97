//! The equidistant fisheye model (Kannala-Brandt, OpenCV `cv::fisheye`).
//!
//! For a ray at angle θ from the optical axis,
//! `θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸)` is the distorted radius on
//! the normalised plane, in the ray's azimuth. θ is computed as
//! `atan2(r, z)` from the ray itself, not from `x/z, y/z`, so rays beyond
//! 90° (z <= 0) project and back-project correctly.

use nalgebra::{Matrix2, Vector2, Vector3};

use crate::UnprojectError;

/// Newton iterations before the θ solve gives up.
const MAX_ITERATIONS: usize = 50;

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Equidistant {
    pub k: [f64; 4],
    /// The largest θ up to which θ_d(θ) increases (at most π): the model's field of view.
    pub theta_max: f64,
}

impl Equidistant {
    pub(crate) fn new(k: [f64; 4]) -> Self {
        let mut m = Self { k, theta_max: std::f64::consts::PI };
        m.theta_max = m.monotonic_limit();
        m
    }

    /// θ_d and dθ_d/dθ.
    pub(crate) fn theta_d(&self, theta: f64) -> (f64, f64) {
        let [k1, k2, k3, k4] = self.k;
        let t2 = theta * theta;
        let poly = 1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)));
        let dpoly = 1.0 + t2 * (3.0 * k1 + t2 * (5.0 * k2 + t2 * (7.0 * k3 + t2 * 9.0 * k4)));
        (theta * poly, dpoly)
    }

    /// The first θ in (0, π] where θ_d stops increasing.
    fn monotonic_limit(&self) -> f64 {
        const STEPS: usize = 4096;
        let pi = std::f64::consts::PI;
        let mut prev = 0.0;
        for i in 1..=STEPS {
            let theta = pi * i as f64 / STEPS as f64;
            if self.theta_d(theta).1 <= 0.0 {
                // Bisect the sign change of the derivative.
                let (mut lo, mut hi) = (prev, theta);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if self.theta_d(mid).1 > 0.0 { lo = mid } else { hi = mid }
                }
                return lo;
            }
            prev = theta;
        }
        pi
    }

    /// The distorted normalised coordinates of a ray, or `None` beyond the field of view.
    pub(crate) fn project_ray(&self, ray: &Vector3<f64>) -> Option<Vector2<f64>> {
        let r = ray.x.hypot(ray.y);
        let theta = r.atan2(ray.z);
        if theta > self.theta_max {
            return None;
        }
        if r <= f64::EPSILON * ray.z.abs() {
            // On the axis (in front; behind was excluded by theta_max < π or is ambiguous).
            return if ray.z > 0.0 { Some(Vector2::new(ray.x / ray.z, ray.y / ray.z)) } else { None };
        }
        let (td, _) = self.theta_d(theta);
        Some(Vector2::new(ray.x, ray.y) * (td / r))
    }

    /// Distortion of normalised coordinates `(x/z, y/z)` of a point in front
    /// of the camera, with the Jacobian (for covariance propagation).
    pub(crate) fn distort_plane(&self, n: Vector2<f64>) -> (Vector2<f64>, Matrix2<f64>) {
        let r = n.norm();
        if r < 1e-9 {
            // s(r) = θ_d / r = 1 + O(r²).
            return (n, Matrix2::identity());
        }
        let theta = r.atan();
        let (td, dtd) = self.theta_d(theta);
        let s = td / r;
        let ds_dr = (dtd / (1.0 + r * r) * r - td) / (r * r);
        let outer = n * n.transpose() * (ds_dr / r);
        (n * s, Matrix2::identity() * s + outer)
    }

    /// The unit ray of distorted normalised coordinates.
    pub(crate) fn unproject(
        &self,
        d: Vector2<f64>,
        focal: f64,
        tolerance_px: f64,
    ) -> Result<Vector3<f64>, UnprojectError> {
        let td = d.norm();
        if td < 1e-15 {
            return Ok(Vector3::z());
        }
        if td > self.theta_d(self.theta_max).0 {
            return Err(UnprojectError::OutsideFov);
        }
        // Newton on θ_d(θ) = td, kept inside [0, θ_max] where θ_d is increasing.
        let mut theta = td.min(self.theta_max);
        let mut residual = f64::INFINITY;
        for _ in 0..MAX_ITERATIONS {
            let (f, df) = self.theta_d(theta);
            residual = (f - td).abs() * focal;
            if residual < tolerance_px {
                let (s, c) = theta.sin_cos();
                return Ok(Vector3::new(d.x / td * s, d.y / td * s, c));
            }
            if df <= 0.0 {
                break;
            }
            theta = (theta - (f - td) / df).clamp(0.0, self.theta_max);
        }
        Err(UnprojectError::NoConvergence { residual_px: residual })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The image_pipeline fisheye sample's coefficients.
    const OST: [f64; 4] = [-0.030464, -0.019695, 0.002098, 0.001030];

    #[test]
    fn round_trips_rays_beyond_ninety_degrees() {
        let m = Equidistant::new(OST);
        assert!(m.theta_max > 100f64.to_radians(), "theta_max {}", m.theta_max.to_degrees());
        for deg in [0.5f64, 30.0, 89.0, 90.0, 95.0, 100.0] {
            let t = deg.to_radians();
            let ray = Vector3::new(t.sin() * 0.6, t.sin() * 0.8, t.cos());
            let d = m.project_ray(&ray).unwrap();
            let back = m.unproject(d, 290.0, 1e-9).unwrap();
            assert!((back - ray).norm() < 1e-10, "{deg} deg: {ray} -> {back}");
            assert!((back.norm() - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn plane_jacobian_matches_finite_differences() {
        let m = Equidistant::new(OST);
        let n = Vector2::new(0.8, -0.5);
        let (_, j) = m.distort_plane(n);
        let h = 1e-6;
        for c in 0..2 {
            let mut e = Vector2::zeros();
            e[c] = h;
            let fd = (m.distort_plane(n + e).0 - m.distort_plane(n - e).0) / (2.0 * h);
            assert!((fd - j.column(c)).amax() < 1e-8);
        }
    }

    #[test]
    fn refuses_beyond_the_field_of_view() {
        // k1 = -0.2 alone: dθ_d/dθ = 1 - 0.6 θ² vanishes at θ = 1.29 rad.
        let m = Equidistant::new([-0.2, 0.0, 0.0, 0.0]);
        assert!((m.theta_max - (1.0f64 / 0.6).sqrt()).abs() < 1e-9);
        let t = 1.4f64;
        assert!(m.project_ray(&Vector3::new(t.sin(), 0.0, t.cos())).is_none());
        assert_eq!(m.unproject(Vector2::new(1.0, 0.0), 300.0, 1e-9), Err(UnprojectError::OutsideFov));
    }
}
