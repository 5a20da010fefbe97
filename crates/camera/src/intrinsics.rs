//! The pinhole matrix K.

use nalgebra::{Matrix2, Vector2};

/// Focal lengths and principal point, in pixels (OpenCV's K without skew).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
}

impl Intrinsics {
    /// K from its four entries. [`Camera::new`](crate::Camera::new) validates them.
    pub const fn new(fx: f64, fy: f64, cx: f64, cy: f64) -> Self {
        Self { fx, fy, cx, cy }
    }

    /// Normalised image coordinates of a pixel: `((u - cx) / fx, (v - cy) / fy)`.
    pub(crate) fn normalise(&self, u: f64, v: f64) -> Vector2<f64> {
        Vector2::new((u - self.cx) / self.fx, (v - self.cy) / self.fy)
    }

    /// The pixel of normalised coordinates.
    pub(crate) fn pixel_of(&self, n: Vector2<f64>) -> Vector2<f64> {
        Vector2::new(self.fx * n.x + self.cx, self.fy * n.y + self.cy)
    }

    /// `diag(fx, fy)`: d(pixel) / d(normalised).
    pub(crate) fn scale(&self) -> Matrix2<f64> {
        Matrix2::new(self.fx, 0.0, 0.0, self.fy)
    }

    /// The larger focal length: converts a normalised-plane error into pixels.
    pub(crate) fn max_focal(&self) -> f64 {
        self.fx.max(self.fy)
    }
}
