//! [`Camera`]: intrinsics, distortion and image size, validated once.

use nalgebra::{Matrix2, Vector2, Vector3};
use reachline_frames::{OpticalFrame, Point, Vector};

use crate::depth::{DepthRange, validate_depth};
use crate::distortion::{BrownConrady, Equidistant};
use crate::{CameraError, Distortion, Intrinsics, ProjectError, UNDISTORT_TOLERANCE_PX, UnprojectError};

/// A pixel position `(u, v)`: u to the right, v down, centre of the top-left pixel at (0, 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pixel {
    /// Column coordinate, pixels.
    pub u: f64,
    /// Row coordinate, pixels.
    pub v: f64,
}

impl Pixel {
    /// A pixel from its coordinates.
    pub const fn new(u: f64, v: f64) -> Self {
        Self { u, v }
    }
}

/// The distortion in the form the math uses.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Lens {
    Pinhole(BrownConrady),
    Fisheye(Equidistant),
}

/// A calibrated camera: image size, K and a distortion model.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    width: u32,
    height: u32,
    k: Intrinsics,
    distortion: Distortion,
    lens: Lens,
}

impl Camera {
    /// A camera, refused if any value is invalid (non-positive or non-finite
    /// focal length, non-finite principal point or coefficient, empty image).
    pub fn new(width: u32, height: u32, k: Intrinsics, distortion: Distortion) -> Result<Self, CameraError> {
        if width == 0 || height == 0 {
            return Err(CameraError::ImageSize { width, height });
        }
        for (name, value) in [("fx", k.fx), ("fy", k.fy)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(CameraError::FocalLength { name, value });
            }
        }
        for (name, value) in [("cx", k.cx), ("cy", k.cy)] {
            if !value.is_finite() {
                return Err(CameraError::PrincipalPoint { name, value });
            }
        }
        for (name, value) in distortion.coefficients() {
            if !value.is_finite() {
                return Err(CameraError::Coefficient { name, value });
            }
        }
        let lens = match &distortion {
            Distortion::None => Lens::Pinhole(BrownConrady { k: [0.0; 6], p: [0.0; 2] }),
            Distortion::PlumbBob(c) => Lens::Pinhole(BrownConrady::plumb_bob(c)),
            Distortion::RationalPolynomial(c) => Lens::Pinhole(BrownConrady::rational(c)),
            Distortion::Equidistant(c) => Lens::Fisheye(Equidistant::new(*c)),
        };
        Ok(Self { width, height, k, distortion, lens })
    }

    /// Image width, pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height, pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The pinhole matrix entries.
    pub fn intrinsics(&self) -> &Intrinsics {
        &self.k
    }

    /// The distortion model and coefficients.
    pub fn distortion(&self) -> &Distortion {
        &self.distortion
    }

    /// The largest angle from the optical axis the model can represent
    /// (fisheye: where θ_d stops increasing; pinhole: just under 90°).
    pub fn max_angle_rad(&self) -> f64 {
        match &self.lens {
            Lens::Pinhole(_) => std::f64::consts::FRAC_PI_2,
            Lens::Fisheye(f) => f.theta_max,
        }
    }

    /// True when the pixel lies on the image: `[-0.5, width - 0.5) x [-0.5, height - 0.5)`.
    pub fn contains(&self, px: Pixel) -> bool {
        px.u >= -0.5 && px.u < self.width as f64 - 0.5 && px.v >= -0.5 && px.v < self.height as f64 - 0.5
    }

    /// The pixel a point of the optical frame projects to. The pixel may lie
    /// outside the image; check with [`contains`](Self::contains).
    pub fn project<C: OpticalFrame>(&self, p_C: &Point<C>) -> Result<Pixel, ProjectError> {
        let p = p_C.coords();
        if !p_C.is_finite() {
            return Err(ProjectError::InvalidInput);
        }
        let d = match &self.lens {
            Lens::Pinhole(m) => {
                if p.z <= 0.0 {
                    return Err(ProjectError::BehindCamera);
                }
                let (d, j) = m.distort(Vector2::new(p.x / p.z, p.y / p.z)).ok_or(ProjectError::OutsideFov)?;
                if j.determinant() <= 0.0 {
                    return Err(ProjectError::OutsideFov);
                }
                d
            }
            Lens::Fisheye(m) => {
                if p.coords.norm() == 0.0 {
                    return Err(ProjectError::BehindCamera);
                }
                m.project_ray(&p.coords).ok_or(ProjectError::OutsideFov)?
            }
        };
        let px = self.k.pixel_of(d);
        Ok(Pixel::new(px.x, px.y))
    }

    /// The unit ray through a pixel, in the optical frame.
    pub fn unproject_ray<C: OpticalFrame>(&self, px: Pixel) -> Result<Vector<C>, UnprojectError> {
        if !self.contains(px) {
            return Err(UnprojectError::OutsideImage);
        }
        let d = self.k.normalise(px.u, px.v);
        let focal = self.k.max_focal();
        let ray = match &self.lens {
            Lens::Pinhole(m) => {
                let n = m.undistort(d, focal, UNDISTORT_TOLERANCE_PX)?;
                Vector3::new(n.x, n.y, 1.0).normalize()
            }
            Lens::Fisheye(m) => m.unproject(d, focal, UNDISTORT_TOLERANCE_PX)?,
        };
        Ok(Vector::from_nalgebra(ray))
    }

    /// The point at a pixel with depth `depth_m` (z along the optical axis,
    /// metres), refused for zero, NaN, negative or out-of-range depth.
    pub fn unproject_depth<C: OpticalFrame>(&self, px: Pixel, depth_m: f64) -> Result<Point<C>, UnprojectError> {
        self.unproject_depth_in(px, depth_m, &DepthRange::ANY)
    }

    /// [`unproject_depth`](Self::unproject_depth) with a sensor's valid depth range.
    pub fn unproject_depth_in<C: OpticalFrame>(
        &self,
        px: Pixel,
        depth_m: f64,
        range: &DepthRange,
    ) -> Result<Point<C>, UnprojectError> {
        let z = validate_depth(depth_m, range).map_err(UnprojectError::InvalidDepth)?;
        let ray: Vector<C> = self.unproject_ray(px)?;
        let r = ray.coords();
        if r.z <= 1e-12 {
            return Err(UnprojectError::BehindCamera);
        }
        Ok(Point::from_nalgebra((r * (z / r.z)).into()))
    }

    /// Normalised plane coordinates `(x/z, y/z)` of a pixel, and the Jacobian
    /// `d(x/z, y/z) / d(u, v)`, for points in front of the camera.
    pub(crate) fn plane_with_jacobian(&self, px: Pixel) -> Result<(Vector2<f64>, Matrix2<f64>), UnprojectError> {
        let ray: Vector<reachline_frames::CameraOptical> = self.unproject_ray(px)?;
        let r = ray.coords();
        if r.z <= 1e-12 {
            return Err(UnprojectError::BehindCamera);
        }
        let n = Vector2::new(r.x / r.z, r.y / r.z);
        let j_dist = match &self.lens {
            Lens::Pinhole(m) => m.distort(n).ok_or(UnprojectError::OutsideFov)?.1,
            Lens::Fisheye(m) => m.distort_plane(n).1,
        };
        // d(pixel)/d(plane) = K_scale * J_dist; invert it.
        let inv = (self.k.scale() * j_dist).try_inverse().ok_or(UnprojectError::OutsideFov)?;
        Ok((n, inv))
    }
}
