//! `TargetPoints`: the points of a calibration target found in one frame, the input of a
//! hand-eye refinement from image points.

use iceoryx2::prelude::ZeroCopySend;

use crate::error::finite;
use crate::{FrameName, Header, WireError};

/// One target point seen in the image: its id on the target and its pixel.
///
/// Pixels follow OpenCV: centres at integer coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("reachline.ImagePoint.v3")]
#[repr(C)]
pub struct ImagePoint {
    /// Column, px.
    pub u: f64,
    /// Row, px.
    pub v: f64,
    /// The point's id on the target (Kalibr's numbering for an AprilGrid).
    pub point: u32,
    /// Zero; keeps the layout free of implicit padding.
    pub reserved: u32,
}

/// The target points found in one frame (possibly none, when the target was not seen): the
/// header's `seq` and `capture_ns` are the frame's, its `frame` the camera's optical frame.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("reachline.TargetPoints.v3")]
#[repr(C)]
pub struct TargetPoints {
    /// The frame's sequence and capture time, the optical frame, the latency trail.
    pub header: Header,
    /// The target's frame name (e.g. `calibration_target`).
    pub target: FrameName,
    /// How many of `points` are used, 0 to [`TargetPoints::CAPACITY`].
    pub count: u32,
    /// Zero; keeps the layout free of implicit padding.
    pub reserved: u32,
    /// The points; entries past `count` are ignored.
    pub points: [ImagePoint; TargetPoints::CAPACITY],
}

impl TargetPoints {
    /// The most points one message holds (a 16 x 16 AprilGrid has 1,024).
    pub const CAPACITY: usize = 1024;

    /// No points yet.
    pub fn new(header: Header, target: FrameName) -> TargetPoints {
        TargetPoints { header, target, count: 0, reserved: 0, points: [ImagePoint::default(); Self::CAPACITY] }
    }

    /// Appends a point; fails when the message is full.
    pub fn push(&mut self, point: ImagePoint) -> Result<(), WireError> {
        let count = self.count as usize;
        if count >= Self::CAPACITY {
            return Err(WireError::CountBeyondCapacity {
                field: "target_points.count",
                count: count as u64 + 1,
                capacity: Self::CAPACITY,
            });
        }
        self.points[count] = point;
        self.count += 1;
        Ok(())
    }

    /// The used points (clamped to the capacity: call [`Self::validate`] on a received one).
    pub fn as_slice(&self) -> &[ImagePoint] {
        &self.points[..(self.count as usize).min(Self::CAPACITY)]
    }

    /// Checks the header, the target's name, the count and that every used pixel is finite.
    /// Whether a point id exists on the target is for the reader, who knows the target.
    pub fn validate(&self) -> Result<(), WireError> {
        self.header.validate()?;
        self.target.validate()?;
        if self.count as usize > Self::CAPACITY {
            return Err(WireError::CountBeyondCapacity {
                field: "target_points.count",
                count: u64::from(self.count),
                capacity: Self::CAPACITY,
            });
        }
        for p in self.as_slice() {
            finite("target_points.u", p.u)?;
            finite("target_points.v", p.v)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_zeroed_or_overfull_message_or_a_nan_pixel_is_refused() {
        let header = Header::new(1, 5, FrameName::new("camera_optical").unwrap());
        let mut m = TargetPoints::new(header, FrameName::new("calibration_target").unwrap());
        m.push(ImagePoint { u: 10.0, v: 20.0, point: 3, reserved: 0 }).unwrap();
        m.validate().unwrap();
        assert_eq!(m.as_slice().len(), 1);
        let mut nan = m;
        nan.points[0].v = f64::NAN;
        assert!(nan.validate().unwrap_err().to_string().contains("target_points.v"));
        let mut over = m;
        over.count = TargetPoints::CAPACITY as u32 + 1;
        assert!(over.validate().unwrap_err().to_string().contains("target_points.count"));
        let mut full = m;
        for _ in 1..TargetPoints::CAPACITY {
            full.push(ImagePoint::default()).unwrap();
        }
        assert!(full.push(ImagePoint::default()).is_err());
        let mut zeroed = m;
        zeroed.target = FrameName { bytes: [0; 32] };
        assert!(zeroed.validate().is_err());
    }
}
