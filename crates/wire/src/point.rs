//! `CameraPoint` / `Points`: the back-projected detections of one frame, in one named frame.

use iceoryx2::prelude::ZeroCopySend;

use crate::covariance::validate_covariance;
use crate::error::finite;
use crate::{Detections, Header, Pose, WireError};

/// Whether a point could be placed, and if not, why ([`CameraPoint::status`]).
///
/// The names match the `status` column of `reachline unproject`, plus the frame-tree failure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum PointStatus {
    /// The point is valid.
    Ok = 1,
    /// Depth at the pixel was zero, NaN, negative or out of range.
    InvalidDepth = 2,
    /// The pixel is outside the image.
    OutsideImage = 3,
    /// Undistortion did not converge.
    NoConvergence = 4,
    /// A fisheye ray beyond 90 degrees, which a z-depth cannot place.
    BehindCamera = 5,
    /// Beyond where the lens model is invertible.
    OutsideFov = 6,
    /// The transform into the message's frame was missing or stale at capture time.
    UnresolvedTransform = 7,
}

impl PointStatus {
    /// Every status, in code order.
    pub const ALL: [PointStatus; 7] = [
        PointStatus::Ok,
        PointStatus::InvalidDepth,
        PointStatus::OutsideImage,
        PointStatus::NoConvergence,
        PointStatus::BehindCamera,
        PointStatus::OutsideFov,
        PointStatus::UnresolvedTransform,
    ];

    /// The code stored in [`CameraPoint::status`].
    pub fn code(self) -> u32 {
        self as u32
    }

    /// The status for a code; `None` for an unknown one (0 is never a code).
    pub fn from_code(code: u32) -> Option<PointStatus> {
        Self::ALL.into_iter().find(|s| s.code() == code)
    }

    /// The snake_case name (`ok`, `invalid_depth`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            PointStatus::Ok => "ok",
            PointStatus::InvalidDepth => "invalid_depth",
            PointStatus::OutsideImage => "outside_image",
            PointStatus::NoConvergence => "no_convergence",
            PointStatus::BehindCamera => "behind_camera",
            PointStatus::OutsideFov => "outside_fov",
            PointStatus::UnresolvedTransform => "unresolved_transform",
        }
    }
}

/// A detection's 3D point with its covariance, in the frame named by the message header.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("reachline.CameraPoint.v3")]
#[repr(C)]
pub struct CameraPoint {
    /// The point `(x, y, z)`, m, in the header's frame. Read only when `status` is ok.
    pub p: [f64; 3],
    /// The point's covariance, row-major 3x3, m^2. Read only when `status` is ok.
    pub covariance: [f64; 9],
    /// A [`PointStatus`] code.
    pub status: u32,
    /// Which entry of the frame's [`Detections`] this point comes from.
    pub detection_index: u32,
    /// The detection's score, 0 to 1, carried for the target's provenance.
    pub score: f32,
    /// The detection's class id.
    pub class: u16,
    /// Zero; keeps the layout free of implicit padding.
    pub reserved: u16,
}

impl CameraPoint {
    /// The status, or the error for an unknown code.
    pub fn status(&self) -> Result<PointStatus, WireError> {
        PointStatus::from_code(self.status).ok_or(WireError::UnknownCode { field: "point.status", code: self.status })
    }

    /// Checks the status code, the detection index, the score (0 to 1), and, for an ok point, that the point is
    /// finite and the covariance finite, symmetric and non-negative on its diagonal.
    pub fn validate(&self) -> Result<(), WireError> {
        let status = self.status()?;
        if self.detection_index as usize >= Detections::CAPACITY {
            return Err(WireError::OutOfRange {
                field: "point.detection_index",
                value: f64::from(self.detection_index),
                allowed: "below the detection capacity (128)",
            });
        }
        let score = finite("point.score", f64::from(self.score))?;
        if !(0.0..=1.0).contains(&score) {
            return Err(WireError::OutOfRange { field: "point.score", value: score, allowed: "0 to 1" });
        }
        if status == PointStatus::Ok {
            for value in self.p {
                finite("point.p", value)?;
            }
            validate_covariance("point.covariance", &self.covariance)?;
        }
        Ok(())
    }
}

/// The points of one frame's detections, all in the header's frame (camera optical, body or
/// world: backproject publishes each on its own boundary).
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("reachline.Points.v3")]
#[repr(C)]
pub struct Points {
    /// The frame's sequence and capture time, the frame the points are in, the latency trail.
    pub header: Header,
    /// How many of `items` are used, 0 to [`Points::CAPACITY`].
    pub count: u32,
    /// Zero; keeps the layout free of implicit padding.
    pub reserved: u32,
    /// The points; entries past `count` are ignored.
    pub items: [CameraPoint; Points::CAPACITY],
    /// The world-to-body pose `X_WB` backproject used (the robot state at capture time); the
    /// identity when the points are in the camera frame.
    pub X_WB: Pose,
    /// The [`crate::Extrinsic::version`] that placed the points in the body frame (0 for points
    /// in the camera frame).
    pub extrinsic_version: u32,
    /// Zero; keeps the layout free of implicit padding.
    pub reserved2: u32,
}

impl Points {
    /// The most points one message holds (one per detection).
    pub const CAPACITY: usize = Detections::CAPACITY;

    /// No points yet.
    pub fn new(header: Header) -> Points {
        Points {
            header,
            count: 0,
            reserved: 0,
            items: [CameraPoint::default(); Self::CAPACITY],
            X_WB: Pose::IDENTITY,
            extrinsic_version: 0,
            reserved2: 0,
        }
    }

    /// Appends a point; fails when the message is full.
    pub fn push(&mut self, point: CameraPoint) -> Result<(), WireError> {
        let count = self.count as usize;
        if count >= Self::CAPACITY {
            return Err(WireError::CountBeyondCapacity {
                field: "points.count",
                count: count as u64 + 1,
                capacity: Self::CAPACITY,
            });
        }
        self.items[count] = point;
        self.count += 1;
        Ok(())
    }

    /// The used points (clamped to the capacity: call [`Self::validate`] on a received one).
    pub fn as_slice(&self) -> &[CameraPoint] {
        &self.items[..(self.count as usize).min(Self::CAPACITY)]
    }

    /// Checks the header, the count, the pose and every used point.
    pub fn validate(&self) -> Result<(), WireError> {
        self.header.validate()?;
        self.X_WB.validate("points.X_WB")?;
        if self.count as usize > Self::CAPACITY {
            return Err(WireError::CountBeyondCapacity {
                field: "points.count",
                count: u64::from(self.count),
                capacity: Self::CAPACITY,
            });
        }
        self.as_slice().iter().try_for_each(CameraPoint::validate)
    }
}

impl Default for Points {
    fn default() -> Points {
        Points::new(Header::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FrameName;

    fn ok_point() -> CameraPoint {
        CameraPoint {
            p: [0.2, -0.1, 2.0],
            covariance: [1e-4, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 4e-4],
            status: PointStatus::Ok.code(),
            detection_index: 0,
            score: 0.5,
            class: 1,
            reserved: 0,
        }
    }

    #[test]
    fn ok_and_failed_points_validate() {
        let mut points = Points::new(Header::new(1, 5, FrameName::new("camera_optical").unwrap()));
        points.push(ok_point()).unwrap();
        let failed = CameraPoint { p: [f64::NAN; 3], status: PointStatus::InvalidDepth.code(), ..ok_point() };
        points.push(failed).unwrap();
        points.validate().unwrap();
        assert_eq!(points.as_slice()[1].status().unwrap().as_str(), "invalid_depth");
    }

    #[test]
    fn rejects_nan_bad_codes_indices_and_counts() {
        let nan = CameraPoint { p: [0.0, f64::NAN, 1.0], ..ok_point() };
        assert!(matches!(nan.validate(), Err(WireError::NonFinite { field: "point.p", .. })));
        let zeroed = CameraPoint::default();
        assert_eq!(zeroed.validate(), Err(WireError::UnknownCode { field: "point.status", code: 0 }));
        let score = CameraPoint { score: 1.5, ..ok_point() };
        assert!(matches!(score.validate(), Err(WireError::OutOfRange { field: "point.score", .. })));
        assert_eq!(CameraPoint { score: f32::NAN, ..ok_point() }.validate().unwrap_err().label(), "non_finite");
        let index = CameraPoint { detection_index: 128, ..ok_point() };
        assert!(matches!(index.validate(), Err(WireError::OutOfRange { field: "point.detection_index", .. })));
        let mut points = Points::new(Header::new(1, 5, FrameName::new("camera_optical").unwrap()));
        points.count = u32::MAX;
        assert!(matches!(points.validate(), Err(WireError::CountBeyondCapacity { .. })));
        for code in 1..=7 {
            assert_eq!(PointStatus::from_code(code).unwrap().code(), code);
        }
        assert_eq!(PointStatus::from_code(8), None);
    }
}
