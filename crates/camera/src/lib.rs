//! Camera models: pixels to rays and rays to pixels, with honest failure.
//!
//! Pinhole cameras with OpenCV's `plumb_bob` (k1, k2, p1, p2, k3) and
//! `rational_polynomial` (k1..k6, p1, p2) distortion, and the equidistant
//! (Kannala-Brandt) fisheye model (k1..k4), with the same coefficient order
//! and pixel convention as OpenCV: pixel centres sit at integer coordinates,
//! so the image spans `[-0.5, width - 0.5)`.
//!
//! Back-projection follows the RGB-D convention: depth is the z coordinate
//! along the optical axis, not the range along the ray. Undistortion
//! iterates (Newton's method) until the re-projected pixel matches to
//! 1e-9 px and otherwise reports [`UnprojectError::NoConvergence`] rather
//! than a wrong ray. Rays are unit vectors, so a fisheye ray beyond 90° is
//! still right.
//!
//! ```
//! use reachline_camera::{Camera, Distortion, Intrinsics, Pixel};
//! use reachline_frames::{CameraOptical, Point};
//!
//! // The reference chapter's worked example.
//! let camera = Camera::new(640, 480, Intrinsics::new(600.0, 600.0, 320.0, 240.0), Distortion::None)?;
//! let p_C: Point<CameraOptical> = camera.unproject_depth(Pixel::new(380.0, 210.0), 2.0)?;
//! assert!((p_C.coords() - nalgebra::Point3::new(0.2, -0.1, 2.0)).norm() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![allow(non_snake_case)] // monogram names (p_C) are the point

mod camera;
pub mod covariance;
pub mod depth;
mod distortion;
mod error;
pub mod file;
mod intrinsics;
mod ray_table;

pub use camera::{Camera, Pixel};
pub use depth::{DepthError, DepthImage, DepthRange, DepthScale, RobustDepth};
pub use distortion::{Distortion, ModelName};
pub use error::{CameraError, ProjectError, UnprojectError};
pub use intrinsics::Intrinsics;
pub use ray_table::RayTable;

/// Undistortion stops when the re-projected pixel is this close (pixels).
pub const UNDISTORT_TOLERANCE_PX: f64 = 1e-9;
