//! `GroundTruth`: what a perfect pipeline would have reported for one frame's detections.

use iceoryx2::prelude::ZeroCopySend;

use crate::error::finite;
use crate::{Detections, Header, Pose, WireError};

/// The true surface point behind one detection's pixel.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("reachline.TruthPoint.v3")]
#[repr(C)]
pub struct TruthPoint {
    /// The first surface the detection pixel's ray meets, in the world, m (from the true camera
    /// pose and exact geometry: no depth noise, no extrinsic error).
    pub p_W: [f64; 3],
    /// Which entry of the frame's [`Detections`] it belongs to.
    pub detection_index: u32,
    /// The object hit (its index in the world file), -1 for the ground or a flat plate (a
    /// calibration target), -2 for nothing (then `p_W` is not read).
    pub surface: i32,
}

/// Ground truth for one frame, published by a synthetic source: the true body and camera poses
/// and the true point behind each detection, so the publish stage can score every target.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("reachline.GroundTruth.v3")]
#[repr(C)]
pub struct GroundTruth {
    /// The frame's `seq` and `capture_ns`; `frame` is the world frame.
    pub header: Header,
    /// The body's true pose at capture.
    pub X_WB: Pose,
    /// The camera's true pose at capture.
    pub X_WC: Pose,
    /// How many of `items` are used, 0 to [`Detections::CAPACITY`].
    pub count: u32,
    /// Zero; keeps the layout free of implicit padding.
    pub reserved: u32,
    /// One per detection; entries past `count` are ignored.
    pub items: [TruthPoint; Detections::CAPACITY],
}

#[allow(non_snake_case)]
impl GroundTruth {
    /// No points yet.
    pub fn new(header: Header, X_WB: Pose, X_WC: Pose) -> GroundTruth {
        GroundTruth { header, X_WB, X_WC, count: 0, reserved: 0, items: [TruthPoint::default(); Detections::CAPACITY] }
    }

    /// Appends a point; fails when full.
    pub fn push(&mut self, point: TruthPoint) -> Result<(), WireError> {
        let count = self.count as usize;
        if count >= Detections::CAPACITY {
            return Err(WireError::CountBeyondCapacity {
                field: "truth.count",
                count: count as u64 + 1,
                capacity: Detections::CAPACITY,
            });
        }
        self.items[count] = point;
        self.count += 1;
        Ok(())
    }

    /// The used points (clamped to the capacity: call [`Self::validate`] on a received one).
    pub fn as_slice(&self) -> &[TruthPoint] {
        &self.items[..(self.count as usize).min(Detections::CAPACITY)]
    }

    /// Checks the header, poses, count and every used point.
    pub fn validate(&self) -> Result<(), WireError> {
        self.header.validate()?;
        self.X_WB.validate("truth.X_WB")?;
        self.X_WC.validate("truth.X_WC")?;
        if self.count as usize > Detections::CAPACITY {
            return Err(WireError::CountBeyondCapacity {
                field: "truth.count",
                count: u64::from(self.count),
                capacity: Detections::CAPACITY,
            });
        }
        for point in self.as_slice() {
            if point.detection_index as usize >= Detections::CAPACITY {
                return Err(WireError::OutOfRange {
                    field: "truth.detection_index",
                    value: f64::from(point.detection_index),
                    allowed: "below the detection capacity (128)",
                });
            }
            if point.surface < -2 {
                return Err(WireError::OutOfRange {
                    field: "truth.surface",
                    value: f64::from(point.surface),
                    allowed: ">= -2",
                });
            }
            if point.surface != -2 {
                for value in point.p_W {
                    finite("truth.p_W", value)?;
                }
            }
        }
        Ok(())
    }
}
