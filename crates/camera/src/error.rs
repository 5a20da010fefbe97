//! Errors of building a camera and of projecting through it.

use thiserror::Error;

use crate::DepthError;

/// Why a camera model was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CameraError {
    /// Width or height is zero.
    #[error("image size {width}x{height} must be positive")]
    ImageSize {
        /// Width, pixels.
        width: u32,
        /// Height, pixels.
        height: u32,
    },
    /// A focal length is not a positive finite number.
    #[error("{name} = {value} must be a positive finite number of pixels")]
    FocalLength {
        /// `fx` or `fy`.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// The principal point is not finite.
    #[error("{name} = {value} must be finite")]
    PrincipalPoint {
        /// `cx` or `cy`.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A distortion coefficient is not finite.
    #[error("distortion coefficient {name} = {value} must be finite")]
    Coefficient {
        /// The coefficient's name (`k1`, `p2`, ...).
        name: &'static str,
        /// The value given.
        value: f64,
    },
}

/// Why a point could not be projected.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum ProjectError {
    /// A coordinate is NaN or infinite.
    #[error("point has a non-finite coordinate")]
    InvalidInput,
    /// A pinhole camera cannot see a point with z <= 0.
    #[error("point is behind the camera (z <= 0)")]
    BehindCamera,
    /// The distortion model folds over beyond this angle: no unique pixel.
    #[error("point is outside the distortion model's valid field of view")]
    OutsideFov,
}

/// Why a pixel could not be back-projected.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum UnprojectError {
    /// The pixel lies outside `[-0.5, width - 0.5) x [-0.5, height - 0.5)`, or is not finite.
    #[error("pixel is outside the image")]
    OutsideImage,
    /// The depth is zero, NaN, negative or out of range.
    #[error("invalid depth: {0}")]
    InvalidDepth(DepthError),
    /// Undistortion did not reach the tolerance; the best residual is given.
    #[error("undistortion did not converge (residual {residual_px:.3e} px)")]
    NoConvergence {
        /// The re-projection residual at the last iterate, pixels.
        residual_px: f64,
    },
    /// The pixel lies beyond the lens model's valid field of view.
    #[error("pixel is outside the lens model's field of view")]
    OutsideFov,
    /// The ray points sideways or backwards (fisheye beyond 90°): a z-depth cannot place it.
    #[error("ray has z <= 0, so a z-depth cannot place a point on it")]
    BehindCamera,
}

impl UnprojectError {
    /// The snake_case status the command line prints.
    pub fn status(&self) -> &'static str {
        match self {
            Self::OutsideImage => "outside_image",
            Self::InvalidDepth(_) => "invalid_depth",
            Self::NoConvergence { .. } => "no_convergence",
            Self::OutsideFov => "outside_fov",
            Self::BehindCamera => "behind_camera",
        }
    }
}

impl ProjectError {
    /// The snake_case status the command line prints.
    pub fn status(&self) -> &'static str {
        match self {
            Self::InvalidInput => "invalid_input",
            Self::BehindCamera => "behind_camera",
            Self::OutsideFov => "outside_fov",
        }
    }
}
