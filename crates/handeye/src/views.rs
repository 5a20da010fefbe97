//! What the camera saw at one robot pose: numbered target points at sub-pixel positions.

use nalgebra::{Isometry3, Matrix2, Point3};
use reachline_camera::{Camera, Pixel};
use reachline_frames::{Base, Gripper, Transform};

use crate::board::Board;
use crate::pnp;

/// One detected target point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corner {
    /// The point's id on the board ([`Board::point`]).
    pub point: u32,
    /// Where it was seen, pixels.
    pub px: Pixel,
}

/// One robot pose and the target points seen there.
#[derive(Debug, Clone)]
pub struct View {
    /// The view's id, as given in the input (used in every report).
    pub id: String,
    /// `X_BG`: the gripper in the robot base, from forward kinematics.
    pub X_BG: Transform<Base, Gripper>,
    /// The detected points.
    pub corners: Vec<Corner>,
}

/// A view left out, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct SkippedView {
    /// The view's id.
    pub id: String,
    /// What was wrong, with the numbers.
    pub reason: String,
}

/// Fewer points than this do not fix a pose with any redundancy (4 fix it exactly).
pub const MIN_POINTS: usize = 6;
/// The detected points must cover at least this share of the image (their bounding box):
/// smaller, the target is too far or too small for its pose to mean much.
pub const MIN_COVERAGE: f64 = 0.01;
/// A target seen more obliquely than this (its normal against the line of sight) is refused:
/// its corners are foreshortened past what a detector localises well.
pub const MAX_OBLIQUITY_DEG: f64 = 75.0;

/// A view checked against the board and the image, with the target pose PnP gives it.
#[derive(Debug, Clone)]
pub(crate) struct Prepared {
    /// Index into the input views.
    pub index: usize,
    pub board: Vec<Point3<f64>>,
    pub px: Vec<Pixel>,
    pub X_CT: Isometry3<f64>,
    pub pnp_rms_px: f64,
}

/// Checks a view and solves its PnP; the error says why it cannot be used.
pub(crate) fn prepare(index: usize, view: &View, board: &Board, camera: &Camera) -> Result<Prepared, String> {
    let mut seen = vec![false; board.len()];
    let mut points = Vec::with_capacity(view.corners.len());
    let mut px = Vec::with_capacity(view.corners.len());
    for c in &view.corners {
        let p = board.point(c.point).ok_or_else(|| {
            format!("point {} is not on the target ({} has ids 0..{})", c.point, board.describe(), board.len() - 1)
        })?;
        if std::mem::replace(&mut seen[c.point as usize], true) {
            return Err(format!("point {} is given twice", c.point));
        }
        if !(c.px.u.is_finite() && c.px.v.is_finite() && camera.contains(c.px)) {
            return Err(format!(
                "point {} at ({}, {}) is not on the {}x{} image",
                c.point,
                c.px.u,
                c.px.v,
                camera.width(),
                camera.height()
            ));
        }
        points.push(p);
        px.push(c.px);
    }
    if points.len() < MIN_POINTS {
        return Err(format!("{} points: a view needs at least {MIN_POINTS}", points.len()));
    }
    // Spread on the board: points all on one line fix no plane.
    let n = points.len() as f64;
    let mean = points.iter().fold(Point3::origin(), |m, p| m + p.coords / n);
    let spread = points.iter().fold(Matrix2::zeros(), |s, p| {
        let d = (p - mean).xy();
        s + d * d.transpose() / n
    });
    let extent = spread.symmetric_eigenvalues();
    let (lo, hi) = (extent.min(), extent.max());
    if lo <= 1e-6 * hi {
        return Err("the points lie on one line of the target".into());
    }
    // Spread in the image.
    let (mut u0, mut v0, mut u1, mut v1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in &px {
        (u0, v0, u1, v1) = (u0.min(p.u), v0.min(p.v), u1.max(p.u), v1.max(p.v));
    }
    let coverage = (u1 - u0) * (v1 - v0) / (f64::from(camera.width()) * f64::from(camera.height()));
    if coverage < MIN_COVERAGE {
        return Err(format!(
            "the points cover {:.2}% of the image (at least {}% needed): the target is too far or too small",
            coverage * 100.0,
            MIN_COVERAGE * 100.0
        ));
    }
    let (X_CT, pnp_rms_px) = pnp::solve(camera, &points, &px)?;
    let centre = X_CT * mean;
    let normal = X_CT.rotation * nalgebra::Vector3::z();
    let obliquity = normal.dot(&centre.coords).abs().min(centre.coords.norm()) / centre.coords.norm();
    let obliquity = obliquity.acos().to_degrees();
    if obliquity > MAX_OBLIQUITY_DEG {
        return Err(format!(
            "the target is seen {obliquity:.0}° from face-on (at most {MAX_OBLIQUITY_DEG}°): nearly edge-on"
        ));
    }
    Ok(Prepared { index, board: points, px, X_CT, pnp_rms_px })
}
