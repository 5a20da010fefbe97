//! How sure a back-projected point is: its 3x3 covariance.
//!
//! With `p = z (x_n, y_n, 1)`, where `(x_n, y_n)` are the undistorted plane
//! coordinates of pixel `(u, v)`, first-order propagation gives
//! `Σ_p = J diag(σ_u², σ_v², σ_z²) Jᵀ` with
//! `J = [[z ∂n/∂(u,v), n], [0 0, 1]]`. `∂n/∂(u,v)` is the inverse of the
//! projection's Jacobian, so distortion (which stretches pixels near the
//! image edge) is accounted for.

use nalgebra::{Matrix3, Vector3};
use reachline_frames::CameraOptical;
use thiserror::Error;

use crate::depth::{DepthRange, validate_depth};
use crate::{Camera, Pixel, UnprojectError};

/// Depth noise growing with range: `σ_z = a + b z²` (structured light and
/// stereo sensors: error grows with the square of distance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthNoise {
    /// Constant term, metres.
    pub a_m: f64,
    /// Quadratic term, 1/metres.
    pub b_per_m: f64,
}

/// Pixel and depth noise of a detection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel {
    /// Standard deviation of the detected pixel, each axis, pixels.
    pub pixel_sigma_px: f64,
    /// Depth noise.
    pub depth: DepthNoise,
}

/// Why a noise model was refused.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[error("noise parameter {name} = {value} must be finite and >= 0")]
pub struct NoiseError {
    /// Which parameter.
    pub name: &'static str,
    /// Its value.
    pub value: f64,
}

impl NoiseModel {
    /// A noise model, refused for negative or non-finite parameters.
    pub fn new(pixel_sigma_px: f64, depth: DepthNoise) -> Result<Self, NoiseError> {
        for (name, value) in [("pixel_sigma_px", pixel_sigma_px), ("a_m", depth.a_m), ("b_per_m", depth.b_per_m)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(NoiseError { name, value });
            }
        }
        Ok(Self { pixel_sigma_px, depth })
    }

    /// `σ_z` at depth z.
    pub fn depth_sigma(&self, z: f64) -> f64 {
        self.depth.a_m + self.depth.b_per_m * z * z
    }
}

/// A back-projected point and its covariance (m²), in the optical frame.
#[derive(Debug, Clone, Copy)]
pub struct UncertainPoint {
    /// The point.
    pub p_C: reachline_frames::Point<CameraOptical>,
    /// Its covariance, m².
    pub covariance: Matrix3<f64>,
}

impl Camera {
    /// Back-projects a pixel with depth and propagates the noise model to the point.
    pub fn unproject_with_covariance(
        &self,
        px: Pixel,
        depth_m: f64,
        range: &DepthRange,
        noise: &NoiseModel,
    ) -> Result<UncertainPoint, UnprojectError> {
        let z = validate_depth(depth_m, range).map_err(UnprojectError::InvalidDepth)?;
        let (n, dn_dpx) = self.plane_with_jacobian(px)?;
        let mut j = Matrix3::zeros();
        j.fixed_view_mut::<2, 2>(0, 0).copy_from(&(dn_dpx * z));
        j[(0, 2)] = n.x;
        j[(1, 2)] = n.y;
        j[(2, 2)] = 1.0;
        let s2 = noise.pixel_sigma_px * noise.pixel_sigma_px;
        let sz = noise.depth_sigma(z);
        let sigma = Matrix3::from_diagonal(&Vector3::new(s2, s2, sz * sz));
        let p = Vector3::new(n.x * z, n.y * z, z);
        Ok(UncertainPoint {
            p_C: reachline_frames::Point::from_nalgebra(p.into()),
            covariance: j * sigma * j.transpose(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Distortion, Intrinsics};

    #[test]
    fn centre_pixel_covariance_is_diagonal_and_scales_with_depth() {
        let cam = Camera::new(640, 480, Intrinsics::new(600.0, 600.0, 320.0, 240.0), Distortion::None).unwrap();
        let noise = NoiseModel::new(0.5, DepthNoise { a_m: 0.001, b_per_m: 0.002 }).unwrap();
        let u = cam.unproject_with_covariance(Pixel::new(320.0, 240.0), 2.0, &DepthRange::ANY, &noise).unwrap();
        // Lateral: sigma = z * 0.5 / 600; depth: 0.001 + 0.002 * 4.
        let lateral = 2.0 * 0.5 / 600.0;
        assert!((u.covariance[(0, 0)] - lateral * lateral).abs() < 1e-15);
        assert!((u.covariance[(2, 2)] - 0.009f64.powi(2)).abs() < 1e-15);
        assert!(u.covariance[(0, 2)].abs() < 1e-18);
    }

    #[test]
    fn covariance_matches_finite_differences() {
        // J from the model equals finite differences of unproject_depth.
        let cam = Camera::new(
            640,
            480,
            Intrinsics::new(517.3, 516.5, 318.6, 255.3),
            Distortion::PlumbBob([0.262383, -0.953104, -0.005358, 0.002628, 1.163314]),
        )
        .unwrap();
        let (px, z) = (Pixel::new(600.0, 30.0), 3.0);
        let noise = NoiseModel::new(1.0, DepthNoise { a_m: 0.0, b_per_m: 0.0 }).unwrap();
        let cov = cam.unproject_with_covariance(px, z, &DepthRange::ANY, &noise).unwrap().covariance;
        let h = 1e-4;
        let p = |du: f64, dv: f64| -> Vector3<f64> {
            cam.unproject_depth::<CameraOptical>(Pixel::new(px.u + du, px.v + dv), z).unwrap().coords().coords
        };
        let ju = (p(h, 0.0) - p(-h, 0.0)) / (2.0 * h);
        let jv = (p(0.0, h) - p(0.0, -h)) / (2.0 * h);
        let fd = ju * ju.transpose() + jv * jv.transpose();
        assert!((fd - cov).abs().max() < 1e-9 * cov.abs().max().max(1e-12), "{fd} vs {cov}");
    }
}
